"""The time loop's fleet path (vbgen.coupled.fleet.Fleet, simulate's compiled recording) against the
per-vehicle path.

Reference: the public per-vehicle methods of the coupling — ``CoupledSystem.blocks`` (each
vehicle's ``step_blocks``), ``.load``, ``.apply``, ``.solver_blocks`` and
``Vehicle.contact_forces`` — a second implementation of the same arithmetic, and a time loop
written here from them (the loop ``run`` had before the fleet path). The fleet path does the
same operations in the same order, so the tolerances are a few ulps (1e-13 relative), far
below the 1e-12 the change was held to. One exception: the test vehicles here are
``MatrixVehicle`` objects, which a fleet stamps by a compiled kernel
(vbgen.coupled.matrix_stamp) whose few matrix–vector sums NumPy's ``@`` may order otherwise
(tests/coupled/test_matrix_stamp.py: NumPy's BLAS may fuse a multiply and an add where the
kernel rounds each). Over a whole run of 400 steps those ulps grew to at most 3.7e-13 of the
largest value in the displacements, 8.6e-14 in the contact forces and 1.9e-12 in the
accelerations (Newmark's, with the reference solver), so whole runs are held to 1e-12
(RUN_RTOL) and their accelerations to 1e-11 (RUN_RTOL_ACC).
"""

import math

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from _vbfakes import BeamLane, quarter_car, sprung_mass, two_axle
from vbgen.errors import SimulationError
from vbgen.coupled import coupling
from vbgen.coupled.coupling import (CoupledSystem, GroundLane, MatrixVehicle, SinusoidalRoad,
                                    SpeedLaw, State, Vehicle, _lane_dofs, run)
from vbgen.solve.integrators import make_integrator
from vbgen.study.simulate import _record_rows, _static_add
from vbgen.solve.solvers import make_solver

RTOL = 1e-13
RUN_RTOL = 1e-12
RUN_RTOL_ACC = 1e-11


def _system(two_lanes=False):
    """Five vehicles of four kinds on a 30 m beam with 10 m approaches: different speeds, one
    accelerating (with contact masses, so its acceleration enters the blocks), one against the lane from the far end, one starting on the approach; with
    ``two_lanes`` the last two run on a second lane object over the same beam (two fleets that
    share bridge DOFs)."""
    lane = BeamLane(30.0, 2.0e9, 4000.0, n_el=12, approach=10.0, exit=10.0)
    lane_b = BeamLane(30.0, 2.0e9, 4000.0, n_el=12, approach=10.0, exit=10.0) if two_lanes else lane
    road = SinusoidalRoad(0.004, 3.7, phase=0.3)
    C = 2e-4 * lane.K + 0.3 * lane.M
    vs = [
        Vehicle("a", two_axle(6000.0, 9000.0, 4e5, 5e5, 8e3, 9e3, 1.6, 2.4, mc=40.0), lane, road,
                start=12.0, speed=SpeedLaw.piecewise(9.0, [(0.4, 3.0), (0.5, -2.0)])),
        Vehicle("b", quarter_car(900.0, 80.0, 6e4, 2e3, 5e5, 300.0), lane, road,
                start=8.0, speed=SpeedLaw.constant(14.0)),
        Vehicle("c", sprung_mass(1500.0, 3e5, 1e3), lane, road, start=20.0,
                speed=SpeedLaw.constant(11.0)),
        Vehicle("d", two_axle(5000.0, 7000.0, 3e5, 3e5, 6e3, 6e3, 1.2, 1.8), lane_b, road,
                start=lane.bridge_end - 3.0, speed=SpeedLaw.constant(10.0), direction=-1),
        Vehicle("e", quarter_car(700.0, 60.0, 5e4, 1.5e3, 4e5, 0.0), lane_b, road,
                start=2.0, speed=SpeedLaw.constant(16.0)),
    ]
    if two_lanes:   # and a moving force (no vehicle DOFs) among the second lane's vehicles
        vs.append(Vehicle("f", MatrixVehicle.moving_force(2e4), lane_b, road, start=6.0,
                          speed=SpeedLaw.constant(12.0)))
    return CoupledSystem(lane.M, C, lane.K, vs)


def _close(a, b, what, rtol=RTOL):
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert a.shape == b.shape, what
    scale = max(float(np.abs(b).max(initial=0.0)), 1e-300)
    assert np.allclose(a, b, rtol=0.0, atol=rtol * scale), (what, float(np.abs(a - b).max()))


@pytest.mark.parametrize("two_lanes,merge", [(False, True), (True, True), (True, False)])
@pytest.mark.parametrize("method", [("wilson", {}), ("hht", {"alpha": -0.1})])
def test_fleet_blocks_and_rhs_equal_the_per_vehicle_path(two_lanes, merge, method, monkeypatch):
    """Two lanes with a moving force among them: one fleet over both lanes (merge, the
    default), or a fleet per lane."""
    monkeypatch.setattr(coupling, "MERGE_LANES", merge)
    system = _system(two_lanes)
    integ = make_integrator(method[0], 2e-3, **method[1])
    coeffs = integ.coefficients
    fleets = system.fleets()
    assert len(fleets) == (2 if two_lanes and not merge else 1)
    assert (fleets[0].parts is not None) == (two_lanes and merge)
    rng = np.random.default_rng(3)
    skip_k = not integ.needs_hK
    on_deck = set()
    for t in (0.0, 0.31, 0.4, 0.77, 0.9, 1.4, 2.05):   # 0.4, 0.9: speed-law breaks
        hM, hC = rng.standard_normal(system.size), rng.standard_normal(system.size)
        hK = rng.standard_normal(system.size) if not skip_k else np.zeros(system.size)
        steps = system.blocks(t)
        ref = system.solver_blocks(steps, coeffs)
        ref_rhs = system.load(steps) + system.apply(steps, None if skip_k else hK, hC, hM)
        out = np.zeros(system.size)
        out[: system.nb] = system.Mb @ hM[: system.nb] + system.Cb @ hC[: system.nb]
        if not skip_k:
            out[: system.nb] += system.Kb @ hK[: system.nb]
        P = np.zeros(system.size)
        blocks = [None] * len(system.vehicles)
        for f in fleets:
            f.blocks(t, coeffs, skip_k, hK, hC, hM, out, P, system._loc, blocks)
        _close(P + out, ref_rhs, f"rhs at t={t}")
        assert [len(b.dofs) > 0 for b in blocks] == [len(b.dofs) > 0 for b in ref]
        on_deck |= {i for i, b in enumerate(ref) if len(b.dofs)}
        for i, (a, b) in enumerate(zip(blocks, ref)):
            assert np.array_equal(a.dofs, b.dofs), (t, i)
            for name in ("D", "B", "C"):
                _close(getattr(a, name), getattr(b, name), f"{name} of vehicle {i} at t={t}")
            assert (a.L is None) == (b.L is None)
            if a.L is not None:
                _close(a.L, b.L, f"L of vehicle {i} at t={t}")
    assert on_deck == set(range(len(system.vehicles)))   # every vehicle was on the deck


@settings(max_examples=25, deadline=None)
@given(t0=st.floats(0.0, 2.5), two_lanes=st.booleans(), shift=st.floats(-6.0, 6.0))
def test_initial_state_by_the_fleets_equals_the_per_vehicle_one(t0, two_lanes, shift):
    """The static start (what every run without a given state begins from), formed through
    the fleets, against the per-vehicle methods: any start time, vehicles moved along their
    lanes (some on the approach, some on the deck, one against the lane, a moving force)."""
    system = _system(two_lanes)
    for v in system.vehicles:
        v.start += shift
    fleet_state = system.initial_state(t0)
    ref = _system(two_lanes)                # its own vehicles: nothing cached is shared
    for v in ref.vehicles:
        v.start += shift
    ref_state = ref.initial_state_by_vehicle(t0)
    assert fleet_state.t == ref_state.t == t0
    for name in ("u", "v", "a"):
        _close(getattr(fleet_state, name), getattr(ref_state, name), f"{name} at t0={t0}")


def test_fleet_forces_and_contacts_equal_the_per_vehicle_path():
    system = _system(two_lanes=True)
    rng = np.random.default_rng(5)
    for t in (0.0, 0.5, 1.1, 1.9):
        st = State(t, 1e-3 * rng.standard_normal(system.size),
                   1e-2 * rng.standard_normal(system.size), rng.standard_normal(system.size))
        nb = system.nb
        shapes = system.contact_shapes(t)
        for f, (dofs, N, fst) in zip(system.fleets(), shapes):
            F, _ = f.forces(st)
            at = 0
            for v, off in zip(f.vehicles, f.voff):
                cs = v.contact_state(t)
                want = v.contact_forces(cs, st.u[:nb], st.v[:nb], st.a[:nb],
                                        st.u[off: off + v.nv], st.v[off: off + v.nv])
                _close(F[at: at + v.nc], want, f"forces of {v.name} at t={t}")
                # the contacts the static companion reads: the lane's own values at t
                dofs2, N2 = f.contacts(t)
                assert np.array_equal(dofs2[at: at + v.nc], cs.dofs)
                assert np.array_equal(N2[at: at + v.nc], cs.N)
                assert np.array_equal(fst[at: at + v.nc], v.Fst)
                at += v.nc


def _reference_loop(system, integ, solver, n_steps):
    """The time loop written with the per-vehicle methods (the loop before the fleet path)."""
    coeffs = integ.coefficients
    solver.setup(system.Mb, system.Cb, system.Kb, coeffs,
                 system.effective_vehicle_matrices(coeffs))
    lane_dofs = _lane_dofs(system)
    if lane_dofs is not None:          # as run() does: the fast solver's precomputation
        solver.prepare(lane_dofs)
    damp = solver.bridge_damping
    state = system.initial_state_by_vehicle(0.0, damp)
    nb = system.nb
    rec = []

    def forces(state):
        ub, vb, ab = state.u[:nb], state.v[:nb], state.a[:nb]
        return np.concatenate([v.contact_forces(v.contact_state(state.t), ub, vb, ab,
                                                state.u[o: o + v.nv], state.v[o: o + v.nv])
                               for v, o in zip(system.vehicles, system.offsets)])

    rec.append((state.u.copy(), state.a.copy(), forces(state)))
    for step in range(n_steps):
        plan = integ.plan(step * integ.dt)
        steps = system.blocks(plan.t_eval)
        P = sum(w * system.load(steps if ti == plan.t_eval else system.blocks(ti))
                for ti, w in zip(plan.load_times, plan.load_weights))
        hM, hC, hK = integ.history(state)
        rhs = P + system.apply(steps, hK if integ.needs_hK else None, hC, hM, damp)
        x_b, x_v = solver.solve(system.solver_blocks(steps, coeffs), rhs[:nb],
                                [rhs[o: o + v.nv] for o, v in zip(system.offsets, system.vehicles)])
        state = integ.update(state, np.concatenate([x_b] + list(x_v)))
        state = State((step + 1) * integ.dt, state.u, state.v, state.a)
        rec.append((state.u.copy(), state.a.copy(), forces(state)))
    return rec


@pytest.mark.parametrize("solver,two_lanes", [("fast", False), ("reference", False),
                                              ("fast", True)])
@pytest.mark.parametrize("method", [("wilson", {}), ("newmark", {}),
                                    ("hht", {"alpha": -0.1, "load": "interpolated"})])
def test_run_equals_the_per_vehicle_loop(method, solver, two_lanes):
    """One fleet hands the solver packed blocks (solve_packed), two fleets CouplingBlocks."""
    n = 400
    integ = make_integrator(method[0], 5e-3, **method[1])
    ref_system = _system(two_lanes)
    ref = _reference_loop(ref_system, integ, make_solver(solver), n)
    system = _system(two_lanes)
    got = []
    log = run(system, integ, make_solver(solver), n,
              record=lambda k, st, F: got.append((st.u.copy(), st.a.copy(), np.concatenate(F))))
    assert log.complete and len(got) == len(ref) == n + 1
    U = np.array([g[0] for g in got])
    A = np.array([g[1] for g in got])
    F = np.array([g[2] for g in got])
    _close(U, np.array([r[0] for r in ref]), "displacements", RUN_RTOL)
    _close(A, np.array([r[1] for r in ref]), "accelerations", RUN_RTOL_ACC)
    _close(F, np.array([r[2] for r in ref]), "contact forces", RUN_RTOL)
    # the run did cross the deck: vehicles entered and left
    assert np.ptp(U[:, : system.nb]) > 0


def test_lift_off_once_per_episode_in_time_and_vehicle_order():
    """Two light quarter cars on one rough road (one fleet): every event is a contact whose
    recorded force has just turned negative, listed by time, then vehicle."""
    road, lane = SinusoidalRoad(0.03, 1.5), GroundLane()
    vs = [Vehicle(name, quarter_car(100.0, 40.0, 3e4, 500.0, 4e5, 0.0), lane, road,
                  start=s0, speed=SpeedLaw.constant(u)) for name, s0, u in
          (("p", 0.0, 20.0), ("q", 0.4, 17.0))]
    system = CoupledSystem(sp.identity(1), sp.csc_matrix((1, 1)), sp.identity(1), vs)
    assert len(system.fleets()) == 1 and system.fleets()[0].batched
    forces, msgs = [], []
    log = run(system, make_integrator("wilson", 2e-4), make_solver("fast"), 3000,
              record=lambda k, st, F: forces.append([F[0][0], F[1][0]]), warn=msgs.append)
    forces = np.array(forces)
    expected = []
    for k in range(len(forces)):
        for vi, name in enumerate(("p", "q")):
            if forces[k, vi] < 0 and (k == 0 or forces[k - 1, vi] >= 0):
                expected.append((k, name))
    assert len(expected) >= 4 and {n for _, n in expected} == {"p", "q"}
    assert [(round(t / 2e-4), v) for t, v, _, _ in log.lift_off] == expected
    assert all(c == "tyre" and f < 0 for _, _, c, f in log.lift_off)
    assert len(msgs) == len(expected)


class _ShortRoad(SinusoidalRoad):
    """A profile that ends at s = 14 m (raises beyond it, like a too-short RoughnessProfile)."""

    def evaluate(self, s, track="left"):
        s = np.atleast_1d(np.asarray(s, float))
        if np.any(s > 14.0):
            raise SimulationError(f"roughness profile ends at 14 m, asked for {s.max():.3f} m")
        return super().evaluate(s, track)


def test_an_error_in_the_batched_evaluation_is_raised_not_swallowed():
    lane = BeamLane(30.0, 2.0e9, 4000.0, n_el=12, approach=10.0, exit=10.0)
    road = _ShortRoad(0.001, 4.0)
    vs = [Vehicle(n, sprung_mass(1000.0, 2e5), lane, road, start=s0,
                  speed=SpeedLaw.constant(10.0)) for n, s0 in (("x", 4.0), ("y", 1.0))]
    system = CoupledSystem(lane.M, 0 * lane.M, lane.K, vs)
    steps = []
    with pytest.raises(SimulationError, match="ends at 14 m"):
        run(system, make_integrator("wilson", 1e-2), make_solver("fast"), 200,
            record=lambda k, st, F: steps.append(st.t))
    # the front vehicle reaches 14 m at t = 1 s; every step before it was recorded
    assert 0.95 <= steps[-1] <= 1.0


def test_compiled_recording_equals_the_sparse_products_and_the_static_sum():
    rng = np.random.default_rng(11)
    nb, nv = 40, 3
    Cout = sp.random(5, nb, density=0.2, format="csr", random_state=rng)
    u, v, a = (rng.standard_normal(nb + nv) for _ in range(3))
    bd, bv, ba = (np.full((4, 5), np.nan) for _ in range(3))
    vd, vv, va = (np.full((4, nv), np.nan) for _ in range(3))
    _record_rows(2, u, v, a, nb, Cout.indptr.astype(np.int64), Cout.indices.astype(np.int64),
                 Cout.data, bd, bv, ba, vd, vv, va)
    assert np.array_equal(bd[2], Cout @ u[:nb]) and np.array_equal(bv[2], Cout @ v[:nb])
    assert np.array_equal(ba[2], Cout @ a[:nb]) and np.array_equal(vd[2], u[nb:])
    assert np.array_equal(vv[2], v[nb:]) and np.array_equal(va[2], a[nb:])
    assert np.isnan(bd[[0, 1, 3]]).all()
    # static companion: Σ_contacts −N·Fst·W[dofs] against the load vector formed explicitly
    W = rng.standard_normal((nb, 5))
    dofs = np.array([[3, 4, -1], [-1, -1, -1], [10, 11, 39]], np.int64)
    N = rng.standard_normal((3, 3))
    fst = np.array([1e4, 2e4, 3e4])
    f = np.zeros(nb)
    for i in range(3):
        for k in range(3):
            if dofs[i, k] >= 0:
                f[dofs[i, k]] -= N[i, k] * fst[i]
    out = np.zeros(5)
    _static_add(dofs, N, fst, W, out)
    assert np.allclose(out, W.T @ f, rtol=1e-13, atol=0.0)
    assert math.isfinite(out.sum())


class _NaNRoad(SinusoidalRoad):
    """r = NaN beyond s = 20 m (a fault in the inputs, not in the solver)."""

    def evaluate(self, s, track="left"):
        r, dr, d2r = super().evaluate(s, track)
        return np.where(np.asarray(s) > 20.0, np.nan, r), dr, d2r


@pytest.mark.parametrize("solver", ["fast", "reference"])
def test_a_non_finite_load_stops_the_run_before_the_solver(solver):
    """NaN in a fleet's load: the run stops at that step (named, with its time) and keeps every
    recorded step, whichever solver (the fast solver's dense kernels refuse NaN input)."""
    lane = BeamLane(30.0, 2.0e9, 4000.0, n_el=12, approach=10.0, exit=10.0)
    road = _NaNRoad(0.002, 4.0)
    vs = [Vehicle(n, sprung_mass(1000.0, 2e5), lane, road, start=s0,
                  speed=SpeedLaw.constant(10.0)) for n, s0 in (("x", 12.0), ("y", 9.0))]
    system = CoupledSystem(lane.M, 0 * lane.M, lane.K, vs)
    rec = []
    log = run(system, make_integrator("wilson", 1e-2), make_solver(solver), 300,
              record=lambda k, st, F: rec.append((st.t, st.u.copy())))
    assert not log.complete
    bad = log.steps_done + 1
    assert f"at step {bad}, t = {bad * 1e-2:.6g} s" in log.stop_reason
    # vehicle x's contact passes 20 m at t = 0.8 s; the step whose t_eval = t_n + 1.4 dt is
    # beyond it is the first that cannot be solved
    assert bad == 80 and len(rec) == log.steps_done + 1
    assert all(np.all(np.isfinite(u)) for _, u in rec)
