"""A run that diverges stops, marked incomplete; so does an interrupted one; and the bound on the
coupled model's highest frequency holds.

References: the exact eigenvalues (scipy.linalg.eig, dense) of the coupled K(t), M(t) assembled
here from the blocks of every vehicle at many positions, for the bound; a deliberately unstable
integrator (Newmark β = 0.1, γ = 0.5 at Δt = 0.01 s, built directly, past the scenario check)
for the divergence guard — without the guard it runs on to 10⁵⁰ and more with complete True.
"""

import math

import numpy as np
import pytest
import scipy.linalg as sla

from _vbfakes import BeamLane, quarter_car, sprung_mass, two_axle
from vbgen.coupled.coupling import (CoupledSystem, SinusoidalRoad, SpeedLaw, Vehicle,
                                    divergence_limits, highest_frequency_bound, run)
from vbgen.road.roughness import smooth_profile
from vbgen.solve.integrators import make_integrator
from vbgen.solve.solvers import make_solver
from vbgen.solve.spectrum import highest_eigenvalue_bound

L, EI, MU = 25.0, 2.943e10 * 2.9, 2303.0      # Yang & Yau's beam


def coupled_matrices(system, t):
    """Dense M(t), K(t) of the coupled system, from the vehicles' blocks at time t."""
    n, nb = system.size, system.nb
    M, K = np.zeros((n, n)), np.zeros((n, n))
    M[:nb, :nb], K[:nb, :nb] = system.Mb.toarray(), system.Kb.toarray()
    for st, off, veh in zip(system.blocks(t), system.offsets, system.vehicles):
        d, vs = np.asarray(st.dofs), slice(off, off + veh.nv)
        M[np.ix_(d, d)] += st.M
        K[np.ix_(d, d)] += st.K
        K[d, vs] += st.Kbv
        K[vs, d] += st.Kvb
        M[vs, vs] += veh.Mv
        K[vs, vs] += veh.Kv
    return M, K


CASES = {
    # a real-looking bridge and car: the bridge's own top mode decides
    "quarter car on the Yang-Yau beam": (
        dict(L=L, EI=EI, mu=MU, n_el=10, approach=5.0, exit=5.0),
        lambda: quarter_car(4000.0, 400.0, 4e5, 1e4, 1.6e6, 2e3), 3.0, 12.0),
    # a very light, flexible bridge under stiff tyres: the contact terms decide
    "stiff tyre on a light beam": (
        dict(L=10.0, EI=1e6, mu=50.0, n_el=4, approach=2.0, exit=2.0),
        lambda: quarter_car(400.0, 40.0, 4e5, 1e3, 5e7, 2e4), 1.0, 5.0),
    "two axles, contact masses and dashpots": (
        dict(L=10.0, EI=1e6, mu=50.0, n_el=4, approach=2.0, exit=2.0),
        lambda: two_axle(m=900.0, J=2e3, k1=1e7, k2=1.3e7, c1=2e4, c2=1.5e4, a=1.2, b=1.8,
                         mc=30.0), 2.0, 8.0),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_highest_frequency_bound_is_above_the_coupled_eigenvalues(case):
    """At every position across the bridge (and on the approach and exit) every eigenvalue
    λ = ω² of the coupled K(t) x = λ M(t) x has Re λ ≤ the bound (ω_bound²)."""
    lane_args, make, start, speed = CASES[case]
    lane = BeamLane(**lane_args)
    veh = Vehicle("v", make(), lane, smooth_profile(), start=start,
                  speed=SpeedLaw.constant(speed))
    system = CoupledSystem(lane.M, 0 * lane.M, lane.K, [veh])
    lam_bound = (2 * math.pi * highest_frequency_bound(lane.M, lane.K, [veh])) ** 2
    t_cross = (lane.length - start) / speed
    worst = max(sla.eig(*coupled_matrices(system, t)[::-1], right=False).real.max()
                for t in np.linspace(0.0, t_cross, 241))
    assert worst <= lam_bound
    assert lam_bound <= 6.0 * worst          # conservative, not useless
    if case == "stiff tyre on a light beam":
        # the bridge alone would not do: the tyres raise the highest frequency above it
        assert worst > highest_eigenvalue_bound(lane.K, lane.M)[0]


def beam_system(module=None, start=3.0, speed=27.78, roughness=None):
    lane = BeamLane(L, EI, MU, n_el=20, approach=5.0, exit=5.0)
    veh = Vehicle("mass", module or sprung_mass(5750.0, 1.595e6), lane,
                  roughness or smooth_profile(), start=start, speed=SpeedLaw.constant(speed))
    return CoupledSystem(lane.M, 0 * lane.M, lane.K, [veh]), lane


def recorded_run(system, integ, n_steps, **kw):
    rec = []

    def record(k, st, F):
        rec.append(np.concatenate([st.u, st.v, st.a, F[0]]))
    log = run(system, integ, make_solver("fast"), n_steps, record=record, **kw)
    return log, np.array(rec)


@pytest.mark.parametrize("compiled", [True, False], ids=["fast_step", "reference_step"])
def test_an_unstable_integrator_stops_before_the_values_run_away(compiled):
    system, _ = beam_system()
    log, rec = recorded_run(system, make_integrator("newmark", 0.01, beta=0.1, gamma=0.5), 200,
                            compiled_step=compiled)
    assert not log.complete
    k = log.steps_done
    assert 0 < k < 200 and len(rec) == k + 1
    assert np.abs(rec).max() < 1e10                       # stopped early, all kept finite
    assert log.stop_reason.startswith(f"diverging response at step {k + 1}, t = ")
    assert "bridge DOF" in log.stop_reason or "vehicle 'mass'" in log.stop_reason
    assert "kept and marked incomplete" in log.stop_reason
    assert (log.timers["compiled_steps"] > 0) == compiled


def test_a_normal_run_is_not_stopped():
    """Wilson-θ at a coarse step, a quarter car near its axle-hop resonance on a rough road
    (1 cm, 2 m waves): complete, and u, v, a stay below 1 % of their limits."""
    system, _ = beam_system(quarter_car(4000.0, 400.0, 4e5, 1e4, 1.6e6, 2e3), start=0.0,
                            roughness=SinusoidalRoad(0.01, 2.0))
    dt = 0.01
    log, rec = recorded_run(system, make_integrator("wilson", dt), 300)
    assert log.complete and log.steps_done == 300 and log.stop_reason == ""
    n = system.size
    for part, lim in zip(range(3), divergence_limits(system, dt)):
        assert np.abs(rec[:, part * n:(part + 1) * n]).max() < 0.01 * lim


def test_divergence_limits_scale_with_the_bridge_and_the_step():
    system, _ = beam_system()
    assert divergence_limits(system, 0.01) == pytest.approx((L, 10 * L / 0.01, 100 * L / 1e-4))
    assert divergence_limits(system, 0.01, size_limit=2.0)[0] == 2.0
    # a tiny size limit stops a normal run at once, naming the displacement
    log, _ = recorded_run(system, make_integrator("wilson", 0.002), 100, size_limit=1e-9)
    assert not log.complete and "displacement" in log.stop_reason


@pytest.mark.parametrize("compiled", [True, False], ids=["fast_step", "reference_step"])
def test_keyboard_interrupt_returns_an_incomplete_log_with_the_results_so_far(compiled):
    system, _ = beam_system()
    dt, k = 0.002, 7

    def progress(step, n):
        if step == k:
            raise KeyboardInterrupt
    log, rec = recorded_run(system, make_integrator("wilson", dt), 50, progress=progress,
                            compiled_step=compiled)
    assert not log.complete and log.steps_done == k and len(rec) == k + 1
    assert log.stop_reason.startswith("interrupted")
    assert f"step {k}" in log.stop_reason and f"t = {k * dt:.6g} s" in log.stop_reason
    assert "loop" in log.timers


def test_an_interrupt_inside_record_drops_that_row():
    """steps_done counts the rows recorded in full: an interrupt inside record(k) leaves k − 1."""
    system, _ = beam_system()
    rows = []

    def record(step, st, F):
        if step == 5:
            raise KeyboardInterrupt
        rows.append(step)
    log = run(system, make_integrator("wilson", 0.002), make_solver("fast"), 50, record=record)
    assert not log.complete and log.stop_reason.startswith("interrupted")
    assert log.steps_done == 4 and rows == [0, 1, 2, 3, 4]


def test_an_interrupt_wrapped_in_a_system_error_is_an_interrupt_and_others_are_not():
    """A signal landing while numba's compiled code calls back into Python arrives as a
    SystemError caused by the KeyboardInterrupt: that is the same interrupt; a SystemError of
    another cause is a bug and propagates."""
    system, _ = beam_system()

    def wrapped(step, n):
        if step == 3:
            try:
                raise KeyboardInterrupt
            except KeyboardInterrupt as exc:
                raise SystemError("error return without exception set") from exc
    log, _ = recorded_run(system, make_integrator("wilson", 0.002), 20, progress=wrapped)
    assert not log.complete and log.stop_reason.startswith("interrupted") and log.steps_done == 3

    def other(step, n):
        if step == 3:
            raise SystemError("something else")
    with pytest.raises(SystemError):
        recorded_run(system, make_integrator("wilson", 0.002), 20, progress=other)
