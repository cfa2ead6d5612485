"""The compiled coupled step (vbgen.coupled.fused) and the cache guard of its kernels
(vbgen.solve.jitdeps).

References: the same run stage by stage (``run(..., compiled_step=False)``: the fleet's blocks,
then ``FastSolver.solve_packed``'s separate kernels with Python between them), and the
reference solver (assemble and factorise the whole coupled matrix every step), an independent
path. test_loop_overhead.py also checks ``run`` with the fast solver against a time loop
written from the per-vehicle methods.
"""

import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from _vbfakes import BeamLane, quarter_car, sprung_mass, two_axle
from vbgen.errors import SimulationError
from vbgen.coupled import fused
from vbgen.solve import jitdeps
from vbgen.coupled.coupling import (CoupledSystem, MatrixVehicle, SinusoidalRoad, SpeedLaw,
                                    Vehicle, run)
from vbgen.solve.integrators import make_integrator
from vbgen.study.scenario import load_scenario
from vbgen.solve.solvers import FastSolver, make_solver


def _system():
    """Four vehicles on a 30 m beam with 10 m approaches: all start on the approach or the
    deck, cross it and leave (so the touched DOFs change, and steps with no vehicle on the
    deck occur at the end)."""
    lane = BeamLane(30.0, 2.0e9, 4000.0, n_el=12, approach=10.0, exit=10.0)
    road = SinusoidalRoad(0.003, 3.1, phase=0.2)
    C = 2e-4 * lane.K + 0.3 * lane.M
    vs = [
        Vehicle("a", two_axle(6000.0, 9000.0, 4e5, 5e5, 8e3, 9e3, 1.6, 2.4, mc=40.0), lane,
                road, start=14.0, speed=SpeedLaw.piecewise(12.0, [(0.4, 3.0), (0.5, -2.0)])),
        Vehicle("b", quarter_car(900.0, 80.0, 6e4, 2e3, 5e5, 300.0), lane, road,
                start=9.0, speed=SpeedLaw.constant(15.0)),
        Vehicle("c", sprung_mass(1500.0, 3e5, 1e3), lane, road, start=5.0,
                speed=SpeedLaw.constant(13.0)),
        Vehicle("d", two_axle(5000.0, 7000.0, 3e5, 3e5, 6e3, 6e3, 1.2, 1.8), lane, road,
                start=1.0, speed=SpeedLaw.constant(14.0)),
    ]
    return CoupledSystem(lane.M, C, lane.K, vs)


def _run(solver, n, method=("wilson", {}), **kw):
    system = _system()
    rec = []
    log = run(system, make_integrator(method[0], 5e-3, **method[1]), solver, n,
              record=lambda k, st, F: rec.append((st.u.copy(), np.concatenate(F))), **kw)
    assert log.complete and len(rec) == n + 1
    return log, np.array([r[0] for r in rec]), np.array([r[1] for r in rec]), system


@pytest.fixture(params=["serial", "overlap"])
def step_mode(request, monkeypatch):
    """The compiled step serial, or with the bridge's and the vehicles' parts side by side
    (forced: by default only a bridge of ≥ OVERLAP_MIN_NNZ factor non-zeros overlaps)."""
    monkeypatch.setattr(fused, "_overlap_default", lambda lu: request.param == "overlap")
    return request.param


def _check_overlapped(log, mode, n):
    """Overlap mode: most steps overlapped, and the steps with no vehicle on the deck (at the
    end) or a DOF outside G took the serial step inside the same call. Serial mode: none."""
    k = log.timers["overlapped_steps"]
    if mode == "overlap":
        assert 0 < k < n
    else:
        assert k == 0


@pytest.mark.parametrize("method", [("wilson", {}), ("newmark", {}), ("hht", {"alpha": -0.1})])
def test_compiled_step_equals_the_stage_by_stage_path(method, step_mode):
    n = 700    # 3.5 s: every vehicle enters, crosses and has left by the end
    log, U, F, system = _run(make_solver("fast"), n, method)
    assert log.timers["compiled_steps"] == n
    _check_overlapped(log, step_mode, n)
    log2, U2, F2, _ = _run(make_solver("fast"), n, method, compiled_step=False)
    assert log2.timers["compiled_steps"] == 0
    # the same kernels in the same order: equal to round-off
    scale = np.abs(U2).max()
    assert np.abs(U - U2).max() <= 1e-12 * scale
    assert np.abs(F - F2).max() <= 1e-12 * np.abs(F2).max()
    nb = system.nb
    # the run did what it claims: the deck moved, and at the end no vehicle is on it
    assert np.ptp(U[:, :nb]) > 0
    assert not any(v.contact_state(n * 5e-3).on_bridge.any() for v in system.vehicles)


def test_compiled_step_agrees_with_the_reference_solver_and_extends_G(step_mode):
    """With no memory for a precomputed G, G covers a window that moves with the vehicle: a
    contact reaching a DOF outside it makes the compiled step hand the step to the packed path
    (which moves the window): the run must still agree with the reference solver, as the
    issue requires of (a) and (b) (1e-8 relative)."""
    n = 500
    solver = FastSolver(memory_limit=0, window_hops=2)
    log, U, F, _ = _run(solver, n)
    extended = n - log.timers["compiled_steps"]
    assert 0 < extended < n
    _check_overlapped(log, step_mode, n)
    assert solver.windowed and log.timers["solver"]["window_moves"] == extended
    assert 0 < len(solver.D) < solver.n
    # G is Fortran-ordered from the first step on (an empty G would be typed C-ordered and
    # compile the coupled step twice): every specialisation compiled has an F-ordered G
    import inspect
    for kernel in (fused._coupled_step, fused._coupled_step_overlap):
        at = list(inspect.signature(kernel.py_func).parameters).index("G")
        assert all(sig[at].layout == "F" for sig in kernel.signatures), kernel.signatures
    _, Ur, Fr, _ = _run(make_solver("reference"), n)
    assert np.abs(U - Ur).max() <= 1e-8 * np.abs(Ur).max()
    assert np.abs(F - Fr).max() <= 1e-8 * np.abs(Fr).max()


def test_gmres_steps_need_no_window_and_agree_with_the_window_moves():
    """The same run with the correction by GMRES (``correction="iterative"``): a step does not
    read G, so no step hands over to the packed path and the window never moves, and the run
    agrees with the reference solver (1e-8 relative) and with the direct correction's run over
    the moving window (1e-10)."""
    n = 500
    log, U, F, _ = _run(FastSolver(memory_limit=0, window_hops=2, correction="iterative"), n)
    timers = log.timers
    assert timers["compiled_steps"] == n and timers["krylov_fallbacks"] == 0
    assert timers["iterative_steps"] > 0 and timers["solver"]["window_moves"] == 0
    _, Ur, Fr, _ = _run(make_solver("reference"), n)
    assert np.abs(U - Ur).max() <= 1e-8 * np.abs(Ur).max()
    assert np.abs(F - Fr).max() <= 1e-8 * np.abs(Fr).max()
    dlog, Ud, Fd, _ = _run(FastSolver(memory_limit=0, window_hops=2, correction="direct"), n)
    assert dlog.timers["solver"]["window_moves"] > 0
    assert np.abs(U - Ud).max() <= 1e-10 * np.abs(Ud).max()
    assert np.abs(F - Fd).max() <= 1e-10 * np.abs(Fd).max()


def test_only_the_fast_solver_in_partial_mode_takes_the_compiled_step():
    for solver in (make_solver("reference"), FastSolver(mode="resolve"),
                   make_solver("modal", n_modes=6)):
        log, *_ = _run(solver, 20)
        assert log.timers["compiled_steps"] == 0, solver.name


def test_the_overlapped_step_gives_the_same_numbers_on_one_thread_and_two(monkeypatch):
    """The two parts write disjoint outputs and the remainder is serial: the thread count
    cannot change a digit (with one thread numba runs the two tasks one after the other)."""
    import numba
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("numba has a single thread here")
    monkeypatch.setattr(fused, "_overlap_default", lambda lu: True)
    n = 400
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        log1, U1, F1, _ = _run(make_solver("fast"), n)
        numba.set_num_threads(2)
        log2, U2, F2, _ = _run(make_solver("fast"), n)
    finally:
        numba.set_num_threads(before)
    assert log1.timers["overlapped_steps"] == log2.timers["overlapped_steps"] > 0
    assert np.array_equal(U1, U2) and np.array_equal(F1, F2)


def test_a_non_finite_load_stops_the_overlapped_step_as_the_serial_one(monkeypatch):
    """NaN in the roughness under one vehicle: the overlapped step hands the step to the
    serial one, which refuses it before any solve, and the run stops at that step as before."""
    class NaNRoad(SinusoidalRoad):
        def evaluate(self, s, track="left"):
            r, dr, d2r = super().evaluate(s, track)
            return np.where(np.asarray(s) > 20.0, np.nan, r), dr, d2r

    monkeypatch.setattr(fused, "_overlap_default", lambda lu: True)
    lane = BeamLane(30.0, 2.0e9, 4000.0, n_el=12, approach=10.0, exit=10.0)
    road = NaNRoad(0.002, 4.0)
    vs = [Vehicle(n, sprung_mass(1000.0, 2e5), lane, road, start=s0,
                  speed=SpeedLaw.constant(10.0)) for n, s0 in (("x", 12.0), ("y", 9.0))]
    system = CoupledSystem(lane.M, 0 * lane.M, lane.K, vs)
    log = run(system, make_integrator("wilson", 1e-2), make_solver("fast"), 300)
    assert not log.complete and log.steps_done == 79
    assert "at step 80, t = 0.8 s" in log.stop_reason
    assert log.timers["overlapped_steps"] == 79


def test_the_small_lu_of_the_overlapped_step_against_numpy():
    """_lu_factor/_lu_solve (the overlapped step's LU, which must not raise): numpy's solve on
    random and pivoting-dependent matrices, and a singular matrix reported, not divided by
    (tests/solve/test_dense_kernels.py: random sizes, NaN and Inf)."""
    from vbgen.solve.solvers import _lu_factor, _lu_solve
    rng = np.random.default_rng(3)
    for n in (2, 7, 50):
        A = rng.normal(size=(n, n))
        A[0, 0] = 0.0                    # the first pivot must come from another row
        b = rng.normal(size=n)
        LU, piv = A.copy(), np.zeros(n, np.int64)
        assert _lu_factor(LU, piv)
        x = _lu_solve(LU, piv, b)
        ref = np.linalg.solve(A, b)
        assert np.abs(x - ref).max() <= 1e-10 * np.abs(ref).max()
    S = rng.normal(size=(5, 5))
    S[3] = 2.0 * S[1]                    # rank 4
    S[:, 2] = 0.0
    assert not _lu_factor(S.copy(), np.zeros(5, np.int64))


def test_a_single_vehicle_takes_the_compiled_step():
    lane = BeamLane(20.0, 2.0e9, 4000.0, n_el=10, approach=5.0, exit=5.0)
    v = Vehicle("s", sprung_mass(1200.0, 2.5e5, 800.0), lane, SinusoidalRoad(0.002, 2.0),
                start=3.0, speed=SpeedLaw.constant(12.0))
    system = CoupledSystem(lane.M, 1e-4 * lane.K, lane.K, [v])
    integ = make_integrator("wilson", 2e-3)
    rec = []
    log = run(system, integ, make_solver("fast"), 600,
              record=lambda k, st, F: rec.append(st.u.copy()))
    assert log.timers["compiled_steps"] == 600
    rec2 = []
    system2 = CoupledSystem(lane.M, 1e-4 * lane.K, lane.K, [
        Vehicle("s", sprung_mass(1200.0, 2.5e5, 800.0), lane, SinusoidalRoad(0.002, 2.0),
                start=3.0, speed=SpeedLaw.constant(12.0))])
    run(system2, integ, make_solver("reference"), 600,
        record=lambda k, st, F: rec2.append(st.u.copy()))
    U, U2 = np.array(rec), np.array(rec2)
    assert np.abs(U - U2).max() <= 1e-8 * np.abs(U2).max()


def test_the_recorded_kernel_digest_is_current():
    """If this fails, a file whose kernels vbgen.coupled.fused (or another module of
    jitdeps.CALLERS) calls has changed: run ``python -m vbgen.solve.jitdeps --write`` (until
    then that module compiles uncached)."""
    import importlib
    assert {"vbgen.coupled.fused", "vbgen.coupled.contact"} <= set(jitdeps.CALLERS)
    for caller, deps in jitdeps.CALLERS.items():
        recorded = importlib.import_module(caller).DEPENDENCIES_SHA256
        assert recorded == jitdeps.sources_digest(deps), caller
        assert jitdeps.cache_allowed(caller, recorded), caller
    assert fused._CACHE
    out = subprocess.run([sys.executable, "-m", "vbgen.solve.jitdeps"], capture_output=True,
                         text=True)
    assert out.returncode == 0, out.stdout + out.stderr


def test_a_stale_digest_turns_the_cache_off(tmp_path, monkeypatch):
    assert not jitdeps.cache_allowed("vbgen.coupled.fused", "0" * 64)
    # the digest follows the bytes of every dependency (a module of our own here)
    mod = tmp_path / "jd_probe.py"
    mod.write_text("X = 1\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    d1 = jitdeps.sources_digest(["jd_probe"])
    mod.write_text("X = 2\n")
    assert jitdeps.sources_digest(["jd_probe"]) != d1


# -- compiled kinematics (FleetKinematics) with vbgen's own lane and roughness ----------------

ROOT = Path(__file__).resolve().parents[2]


def _truck_system(n_trucks=3, rough=None):
    """Tractor–trailers of the truck_3d_beam example on its 3D beam and rough road; the first
    starts on the deck, the last on the approach."""
    sc = {"bridge": "../ss_beam_3d/bridge.yaml",
          "vehicles": [{"name": f"t{k}", "module": "vbgen_generated.tractor_trailer",
                        "lane": "lane1", "start": 60.0 - 20.0 * k, "speed_kmh": 72}
                       for k in range(n_trucks)],
          "roughness": rough or {"psd": "iso8608", "class": "B", "length": 256,
                                 "points": 4096, "seed": 3, "tracks": "independent"},
          "integrator": {"method": "wilson", "dt": 4e-3}, "end": {"time": 1.0},
          "solver": "fast", "bridge_modes": 0, "static_run": False}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = load_scenario(sc, base_dir=ROOT / "examples" / "truck_3d_beam")
    br = s.bridge
    return CoupledSystem(br.M, br.C, br.K, s.vehicles), s.integrator


@pytest.mark.parametrize("n_trucks,rough", [(3, None), (1, None),
                                            (2, {"psd": "smooth", "length": 256})])
def test_compiled_kinematics_equal_the_python_path(n_trucks, rough, monkeypatch):
    system, integ = _truck_system(n_trucks, rough)
    f = system.fleets()[0]
    assert f.kinematics is not None
    got = []
    for t in np.linspace(0.0, 1.2, 7):
        f.evaluate(t, 0, t + 1e-3)
        assert f.tag == [t, t + 1e-3]
        got.append([x.copy() for x in f.whole] + [f.uv.copy(), f.av.copy()])
    # the same fleet data through the lane's and the roughness's Python methods
    monkeypatch.setattr(fused.FleetKinematics, "usable", staticmethod(lambda fleet: False))
    system2, _ = _truck_system(n_trucks, rough)
    f2 = system2.fleets()[0]
    assert f2.kinematics is None
    for t, g in zip(np.linspace(0.0, 1.2, 7), got):
        f2.evaluate(t, 0)
        f2.evaluate(t + 1e-3, 1)
        for a, b in zip(g, [x for x in f2.whole] + [f2.uv, f2.av]):
            np.testing.assert_array_equal(a, b)
    # and a whole run: compiled kinematics and compiled step against the reference solver
    rec, rec2 = [], []
    run(system, integ, make_solver("fast"), 200,
        record=lambda k, st, F: rec.append(np.concatenate([st.u] + F)))
    run(system2, integ, make_solver("reference"), 200,
        record=lambda k, st, F: rec2.append(np.concatenate([st.u] + F)))
    A, B = np.array(rec), np.array(rec2)
    nb = system.nb
    assert np.abs(A[:, :nb] - B[:, :nb]).max() <= 1e-8 * np.abs(B[:, :nb]).max()
    assert np.abs(A[:, nb:] - B[:, nb:]).max() <= 1e-8 * np.abs(B[:, nb:]).max()


@pytest.mark.parametrize("record", [True, False])
def test_the_overlapped_step_looks_the_kinematics_ahead(record, monkeypatch):
    """The overlapped step computes the next step's kinematics beside its back substitution:
    the fleet then finds them in slot 0 and makes no slot-0 call of its own after the first
    step, and the run equals the stage-by-stage one to round-off."""
    monkeypatch.setattr(fused, "_overlap_default", lambda lu: True)
    calls = []
    compiled = fused.FleetKinematics.__call__

    def counted(self, t, k):
        calls.append((k, t))
        return compiled(self, t, k)

    monkeypatch.setattr(fused.FleetKinematics, "__call__", counted)
    n = 250
    system, integ = _truck_system(3)
    rec = []
    cb = (lambda k, st, F: rec.append(np.concatenate([st.u] + F))) if record else None
    steps = []
    build = fused.CoupledStep.__init__

    def kept(self, *a, **kw):
        build(self, *a, **kw)
        steps.append(self)

    monkeypatch.setattr(fused.CoupledStep, "__init__", kept)
    log = run(system, integ, make_solver("fast"), n, record=cb)
    k = log.timers["overlapped_steps"]
    assert k == log.timers["compiled_steps"] == n
    # slot 0 evaluated from Python only for the static start (t = 0) and the first step:
    # every later one was looked ahead, and found its touched DOFs and G_UU prepared
    slot0 = [t for slot, t in calls if slot == 0]
    assert len(slot0) == 2 and slot0[0] == 0.0 and slot0[1] > 0.0
    assert steps[0].prepared == n - 1
    if record:
        system2, _ = _truck_system(3)
        rec2 = []
        run(system2, integ, make_solver("fast"), n, compiled_step=False,
            record=lambda k, st, F: rec2.append(np.concatenate([st.u] + F)))
        A, B = np.array(rec), np.array(rec2)
        assert np.abs(A - B).max() <= 1e-12 * np.abs(B).max()


def test_compiled_kinematics_leave_errors_to_the_python_path():
    """A contact beyond the roughness profile: the compiled call refuses, and the error is the
    Python path's, naming the fix."""
    system, _ = _truck_system(1)
    f = system.fleets()[0]
    with pytest.raises(SimulationError, match="outside the profile"):
        f.evaluate(60.0, 0)      # 20 m/s × 60 s: far beyond the 256 m profile
    f.evaluate(0.5, 0)           # and the fleet still works afterwards
    assert f.tag[0] == 0.5


@settings(max_examples=10, deadline=None)
@given(data=st.data())
def test_moving_forces_among_vehicles_on_two_lanes_take_the_compiled_step(data):
    """Random mixes of moving forces and vehicles (with DOFs) on two lanes over one beam, in
    both directions: one fleet over both lanes holds them all, every step takes the compiled
    step (before, one moving force sent the whole run to the per-vehicle path), and the run
    agrees with the reference solver to 1e-8 (issue 17's bound for every new path)."""
    lane_a = BeamLane(30.0, 2.0e9, 4000.0, n_el=12, approach=10.0, exit=10.0)
    lane_b = BeamLane(30.0, 2.0e9, 4000.0, n_el=12, approach=10.0, exit=10.0)
    road = SinusoidalRoad(0.002, 2.9, phase=0.4)
    kinds = data.draw(st.lists(st.sampled_from(["force", "quarter", "sprung", "two_axle"]),
                               min_size=2, max_size=5))
    if "force" not in kinds:
        kinds[0] = "force"
    spec = [(k, data.draw(st.booleans()), data.draw(st.floats(0.0, 15.0)),
             data.draw(st.floats(8.0, 20.0))) for k in kinds]

    def module(kind):
        return {"force": lambda: MatrixVehicle.moving_force(4e4),
                "quarter": lambda: quarter_car(900.0, 80.0, 6e4, 2e3, 5e5, 300.0),
                "sprung": lambda: sprung_mass(1500.0, 3e5, 1e3),
                "two_axle": lambda: two_axle(5000.0, 7000.0, 3e5, 3e5, 6e3, 6e3, 1.2, 1.8)}[kind]()

    def go(solver):
        vs = [Vehicle(f"v{i}", module(kind), lane_b if other else lane_a, road,
                      start=(lane_a.length - s0) if other else s0, direction=-1 if other else 1,
                      speed=SpeedLaw.constant(u)) for i, (kind, other, s0, u) in enumerate(spec)]
        system = CoupledSystem(lane_a.M, 2e-4 * lane_a.K + 0.3 * lane_a.M, lane_a.K, vs)
        rec = []
        log = run(system, make_integrator("wilson", 5e-3), make_solver(solver), 300,
                  record=lambda k, s, F: rec.append((s.u.copy(), np.concatenate(F))))
        assert log.complete
        return system, log, np.array([r[0] for r in rec]), np.array([r[1] for r in rec])

    system, log, U, F = go("fast")
    assert len(system.fleets()) == 1
    assert log.timers["compiled_steps"] == 300
    _, _, Ur, Fr = go("reference")
    assert np.abs(Ur).max() > 0.0
    assert np.abs(U - Ur).max() <= 1e-8 * np.abs(Ur).max()
    assert np.abs(F - Fr).max() <= 1e-8 * np.abs(Fr).max()
