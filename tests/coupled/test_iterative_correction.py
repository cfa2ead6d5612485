"""Whole runs with the fast solver's correction by GMRES (vbgen.solve.krylov) against the same
runs with the direct correction and against the reference solver.

Random mixes of vehicles (generated tractor–trailers, quarter cars and half cars, moving
forces) on the two lanes of a twin-girder deck, in both directions, entering and leaving;
every compiled step forced to GMRES. References: the direct correction (the K×K Woodbury
matrix and its LU), to 1e-11 of the largest response, and the reference solver (the whole
coupled matrix assembled and factorised every step), to 1e-8, the issue's bound for every
path of the fast solver."""

import warnings

import numpy as np
from hypothesis import given, settings, strategies as st

from vbgen.coupled.coupling import CoupledSystem, run
from vbgen.solve.solvers import FastSolver, make_solver
from vbgen.study.scenario import load_scenario

from _twin_girders import twin_girder_deck

BRIDGE = twin_girder_deck(25, 48, [13, 25]) + """\
lanes:
  - {name: north, chain: [1, 25], offset: 0.4, approach: 20, exit: 20}
  - {name: south, chain: [101, 125], offset: -0.4, direction: -1, approach: 20, exit: 20}
"""

KINDS = ("tractor_trailer", "quarter_car", "half_car", "force")
DT = 0.004
STEPS = 250


def _scenario(tmp_path, vehicles):
    (tmp_path / "bridge.yaml").write_text(BRIDGE, encoding="utf-8")
    vs = []
    for i, (kind, lane, start, speed) in enumerate(vehicles):
        v = {"name": f"v{i}", "lane": lane, "start": start, "speed": speed}
        if kind == "force":
            v["force"] = 8.0e4
        else:
            v["module"] = f"vbgen_generated.{kind}"
        vs.append(v)
    sc = {"bridge": "bridge.yaml", "vehicles": vs,
          "integrator": {"method": "newmark", "dt": DT}, "static_run": False,
          "end": {"time": DT * STEPS}}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")          # coarse-step advice for the stiff tyres
        return load_scenario(sc, base_dir=tmp_path)


def _run(sc, solver):
    u, forces = [], []

    def record(k, state, f):
        u.append(state.u[: sc.bridge.ndof].copy())
        forces.append(np.concatenate([np.asarray(x, float) for x in f]))

    br = sc.bridge
    log = run(CoupledSystem(br.M, br.C, br.K, sc.vehicles), sc.integrator, solver, STEPS,
              record=record)
    assert log.complete and log.steps_done == STEPS
    return log.timers, np.array(u), np.array(forces)


vehicle = st.tuples(st.sampled_from(KINDS), st.sampled_from(["north", "south"]),
                    st.floats(16.0, 36.0), st.floats(8.0, 30.0))   # every axle on the lane


@settings(max_examples=6, deadline=None)
@given(vehicles=st.lists(vehicle, min_size=4, max_size=9))
def test_gmres_runs_equal_the_direct_and_the_reference_runs(tmp_path_factory, vehicles):
    sc = _scenario(tmp_path_factory.mktemp("gmres"), vehicles)
    t_it, U_it, F_it = _run(sc, FastSolver(correction="iterative"))
    t_di, U_di, F_di = _run(sc, FastSolver(correction="direct"))
    _, U_re, F_re = _run(sc, make_solver("reference"))
    # every step with a vehicle on the deck (the others have nothing to correct)
    assert 0 < t_it["iterative_steps"] <= t_it["compiled_steps"] == STEPS
    assert t_it["krylov_fallbacks"] == 0
    assert t_di["iterative_steps"] == 0 == t_di["krylov_products"]
    scale, fscale = np.abs(U_re).max(), np.abs(F_re).max()
    assert scale > 0
    assert np.abs(U_it - U_di).max() <= 1e-11 * scale
    assert np.abs(F_it - F_di).max() <= 1e-11 * fscale
    assert np.abs(U_it - U_re).max() <= 1e-8 * scale
    assert np.abs(F_it - F_re).max() <= 1e-8 * fscale


def _crowd(tmp_path):
    """Eight vehicles, four a lane, entering in turn."""
    return _scenario(tmp_path, [(k, lane, 36.0 - 5.0 * i, 20.0 + i)
                                for i, k in enumerate(KINDS)
                                for lane in ("north", "south")])


def test_gmres_needs_no_window_move_of_G(tmp_path):
    """With G over a window of the lanes (a small memory limit), a step that GMRES corrects
    needs no G at its touched DOFs: the window never moves, and the run is the direct one's,
    whose window moves with the vehicles."""
    sc = _crowd(tmp_path)
    small = dict(memory_limit=1 << 10, window_hops=4)
    it = FastSolver(correction="iterative", **small)
    t_it, U_it, F_it = _run(sc, it)
    di = FastSolver(correction="direct", **small)
    t_di, U_di, F_di = _run(sc, di)
    assert di.windowed and di.timers.window_moves > 0
    assert it.timers.window_moves == 0 and t_it["iterative_steps"] > 0
    assert t_it["compiled_steps"] == STEPS and t_it["krylov_fallbacks"] == 0
    scale, fscale = np.abs(U_di).max(), np.abs(F_di).max()
    assert np.abs(U_it - U_di).max() <= 1e-11 * scale
    assert np.abs(F_it - F_di).max() <= 1e-11 * fscale


def test_a_gmres_solve_that_does_not_converge_takes_the_direct_correction(tmp_path):
    """One product allowed: no solve converges, every step falls back, and the run is the
    direct one to the last digit, with G whole and with G over a moving window (where the
    fallback hands the step, right-hand side restored, to the packed path that moves it)."""
    sc = _crowd(tmp_path)
    for options in ({}, dict(memory_limit=1 << 10, window_hops=4)):
        t_fb, U_fb, F_fb = _run(sc, FastSolver(correction="iterative", krylov_max_products=1,
                                               **options))
        _, U_di, F_di = _run(sc, FastSolver(correction="direct", **options))
        assert t_fb["iterative_steps"] == 0 and t_fb["krylov_fallbacks"] > 0
        assert np.array_equal(U_fb, U_di) and np.array_equal(F_fb, F_di)


def test_auto_keeps_the_direct_correction_for_a_few_vehicles(tmp_path):
    """The default choice: a few vehicles on a small deck take the direct correction (bit for
    bit the direct run)."""
    sc = _crowd(tmp_path)
    t_au, U_au, _ = _run(sc, FastSolver())
    _, U_di, _ = _run(sc, FastSolver(correction="direct"))
    assert t_au["iterative_steps"] == 0 and t_au["compiled_steps"] > 0
    assert np.array_equal(U_au, U_di)


def test_the_scenario_chooses_the_correction(tmp_path):
    """``solver: {name: fast, correction: ...}`` reaches the solver (summary.json's timers count
    the GMRES steps); ``--solver reference`` over such a file drops the fast solver's option."""
    from vbgen import simulate

    (tmp_path / "bridge.yaml").write_text(BRIDGE, encoding="utf-8")
    vs = [{"name": f"v{i}", "module": "vbgen_generated.quarter_car", "lane": lane,
           "start": 30.0 - 4.0 * i, "speed": 15.0}
          for i, lane in enumerate(("north", "south", "north", "south"))]
    runs = {}
    for correction in ("iterative", "direct", None):
        sc = {"bridge": "bridge.yaml", "vehicles": vs, "static_run": False,
              "integrator": {"method": "newmark", "dt": DT}, "end": {"time": 0.2},
              "solver": {"name": "fast", "correction": correction or "iterative"}}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = simulate(sc, base_dir=tmp_path, progress=False,
                           **({} if correction else {"solver": "reference"}))
        assert res.summary["complete"]
        runs[correction] = (res.summary["timers"],
                            np.asarray(res.dataset["contact_force"].values, float))
    assert runs["iterative"][0]["iterative_steps"] > 0
    assert runs["direct"][0]["iterative_steps"] == 0
    assert runs[None][0]["compiled_steps"] == 0          # the reference solver's run
    F_ref = runs[None][1]
    assert np.abs(runs["iterative"][1] - F_ref).max() <= 1e-8 * np.abs(F_ref).max()
