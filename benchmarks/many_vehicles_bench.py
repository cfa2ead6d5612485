"""Many vehicles on one deck: the coupled step against the bridge-alone step, and where the
step's vehicle work goes as the vehicles multiply (issue 17, "10 vehicles at most 1.5×, 100 at
most 3×").

    python benchmarks/many_vehicles_bench.py                    # 1, 10 and 30 trucks
    python benchmarks/many_vehicles_bench.py --trucks 10 --lanes 1 --threads 2
    python benchmarks/many_vehicles_bench.py --trucks 100 --steps 60
    python benchmarks/many_vehicles_bench.py --decay     # how fast G falls off along the deck
    python benchmarks/many_vehicles_bench.py --trucks 10 30 100 --accuracy 40   # GMRES's digits

The deck is benchmarks/solve_bench.py's grillage (five girders 2.5 m apart, a cross beam at
every 2 m station, 668 m continuous over spans of 40 m; 9 845 free DOFs) with a lane on each
girder, lanes 1, 3, 5 one way and 2, 4 the other. ``--trucks`` tractor–trailers
(vehicles/tractor_trailer.yaml: 17 DOFs, 10 tyres) are dealt to the first ``--lanes`` lanes in
turn, rows 30 m apart, at 80 km/h on a smooth road; Wilson-θ, dt = 5 ms, the fast solver.

Printed per case, side by side in one process: the coupled step with the fast solver's own
choice of correction (direct or GMRES, vbgen.solve.krylov), the same with the direct one
always, and the bridge-alone step (the same factorisation, history products and update;
solve_bench's loop), each as the difference of a run of n and of n/3 steps over the extra
steps (so the solver's set-up is not in it), alternated ``--repeat`` times, with the ratio of
each round; then, from one step's
data, the pieces of the exact Woodbury correction each on its own: the contacts' low-rank
system, gathering G_UU, forming I + Qf G_UU Lf, and its LU solve. docs/performance.md,
"Many vehicles on one deck".
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
import warnings
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numba                                                     # noqa: E402
import numpy as np                                               # noqa: E402

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from solve_bench import bridge_alone_step, grillage_yaml, scenario_for   # noqa: E402
from vbgen.coupled.coupling import CoupledSystem, run            # noqa: E402
from vbgen.solve import solvers                                  # noqa: E402
from vbgen.study.scenario import load_scenario                   # noqa: E402

N_STATIONS = 334
STRIDE = 10000                  # grillage_yaml's node numbering: girder g's nodes g·STRIDE + i
DT = 5e-3
ROW_GAP = 30.0                  # m between rows of trucks
FIRST = 600.0                   # start of the first row (m along the lane, approach included)


def deck_with_lanes(folder: Path, lanes: int) -> None:
    """The grillage with a lane on each of the first ``lanes`` girders (alternate ways)."""
    text = grillage_yaml(n_st=N_STATIONS).split("lanes:")[0]
    rows = ["lanes:"]
    for g in range(lanes):
        way = 1 if g % 2 == 0 else -1
        rows.append(f"  - {{name: lane{g + 1}, chain: [{g * STRIDE + 1}, {g * STRIDE + N_STATIONS}], "
                    f"offset: 0.0, direction: {way}, approach: 30.0, exit: 30.0, overhang: 3.0}}")
    (folder / "bridge.yaml").write_text(text + "\n".join(rows) + "\n", encoding="utf-8")


def scenario(folder: Path, trucks: int, lanes: int, steps: int, dt: float = DT):
    """The loaded scenario: ``trucks`` tractor–trailers dealt to the lanes in turn."""
    deck_with_lanes(folder, lanes)
    vs = [{"module": "vbgen_generated.tractor_trailer", "name": f"truck{k + 1}",
           "lane": f"lane{k % lanes + 1}", "start": FIRST - ROW_GAP * (k // lanes),
           "speed_kmh": 80} for k in range(trucks)]
    if FIRST - ROW_GAP * ((trucks - 1) // lanes) < 0.0:
        raise SystemExit(f"{trucks} trucks on {lanes} lane(s) do not fit on the deck: "
                         "give more --lanes")
    sc = scenario_for("bridge.yaml", vs, dt, steps)
    sc["end"] = {"time": dt * steps * 1.2}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return load_scenario(sc, base_dir=folder)


COUNTS = ("compiled_steps", "overlapped_steps", "iterative_steps", "krylov_products",
          "krylov_fallbacks")


def coupled_step(sc, n: int, correction: str = "auto") -> tuple[float, dict]:
    """Seconds per coupled step (difference of runs of n and n // 3 steps) with the fast
    solver's ``correction`` ("auto": its own choice, "direct", "iterative"), and the longer
    run's counts (compiled, overlapped and GMRES-corrected steps, GMRES's products)."""
    br, integ = sc.bridge, sc.integrator
    walls = []
    for steps in (max(n // 3, 1), n):
        log = run(CoupledSystem(br.M, br.C, br.K, sc.vehicles), integ,
                  solvers.make_solver("fast", correction=correction), steps)
        walls.append((log.timers["loop"], log.steps_done))
    (w1, s1), (w2, s2) = walls
    return (w2 - w1) / max(s2 - s1, 1), {k: log.timers[k] for k in COUNTS}


def alone_step(sc, factor, n: int) -> float:
    """Seconds per bridge-alone Wilson-θ step with the coupled run's factorisation."""
    return bridge_alone_step(sc.bridge, sc.integrator, factor, n, np.ones(sc.bridge.ndof))


@numba.njit
def _gather_only(G, p, Gu):
    """solvers._gather_G, which only kernels may call (it has no Python wrapper)."""
    solvers._gather_G(G, p, Gu)


def pieces(sc) -> dict:
    """The Woodbury correction's pieces, timed each on its own with one step's data (taken
    from a short run of the stage-by-stage path, which calls them one by one)."""
    br, integ = sc.bridge, sc.integrator
    seen = {}
    lowrank, woodbury = solvers._lowrank_system, solvers._woodbury_lowrank

    def keep_lowrank(*a):
        seen["lowrank"] = [x.copy() if isinstance(x, np.ndarray) else x for x in a]
        return lowrank(*a)

    def keep_woodbury(*a):
        seen["woodbury"] = a
        return woodbury(*a)

    solvers._lowrank_system, solvers._woodbury_lowrank = keep_lowrank, keep_woodbury
    try:
        run(CoupledSystem(br.M, br.C, br.K, sc.vehicles), integ, solvers.make_solver("fast"),
            10, compiled_step=False)
    finally:
        solvers._lowrank_system, solvers._woodbury_lowrank = lowrank, woodbury
    G, p, Lf, Qf, yU, m_sz, k_sz, loc = seen["woodbury"]
    A, Gu = solvers._woodbury_system(G, p, Lf, Qf, m_sz, k_sz, loc)
    b = solvers._woodbury_rhs(Qf, yU, m_sz, k_sz, loc)

    def per_call(f, *args, repeat=20):
        f(*args)
        t0 = time.perf_counter()
        for _ in range(repeat):
            f(*args)
        return (time.perf_counter() - t0) / repeat

    return {"touched DOFs": Lf.shape[0], "contact columns": Lf.shape[1], "G DOFs": G.shape[0],
            "low-rank system": per_call(lowrank, *seen["lowrank"]),
            "gather G_UU": per_call(_gather_only, G, p, Gu),
            "I + Qf G_UU Lf": per_call(solvers._woodbury_matrix, Gu, Lf, Qf, m_sz, k_sz, loc),
            "LU solve": per_call(solvers._dense_solve, A, b),
            "whole correction": per_call(woodbury, *seen["woodbury"])}


def accuracy(sc, steps: int) -> dict:
    """Whole runs of ``steps`` steps with the correction forced to GMRES, forced direct, and
    the reference solver: the largest displacement difference of each pair over the run,
    relative to the reference run's largest displacement, and the GMRES run's counts."""
    br = sc.bridge
    runs = {}
    for name, solver in (("iterative", solvers.FastSolver(correction="iterative")),
                         ("direct", solvers.FastSolver(correction="direct")),
                         ("reference", solvers.make_solver("reference"))):
        us = []
        log = run(CoupledSystem(br.M, br.C, br.K, sc.vehicles), sc.integrator, solver, steps,
                  record=lambda k, state, forces: us.append(state.u.copy()))
        runs[name] = (np.array(us), log.timers)
    ref = runs["reference"][0]
    scale = np.abs(ref).max()
    t = runs["iterative"][1]
    return {"GMRES against direct": np.abs(runs["iterative"][0] - runs["direct"][0]).max() / scale,
            "GMRES against reference": np.abs(runs["iterative"][0] - ref).max() / scale,
            "direct against reference": np.abs(runs["direct"][0] - ref).max() / scale,
            "GMRES steps": t["iterative_steps"], "products": t["krylov_products"],
            "fallbacks": t["krylov_fallbacks"]}


def decay(folder: Path) -> None:
    """How fast the deck's responses fall off along it: |G| = |A_b⁻¹| between the vertical DOF
    of the middle girder at mid-length and the vertical DOFs of three girders further along,
    relative to its own entry, for Wilson-θ's A_b at dt = 5 and 20 ms."""
    import scipy.sparse.linalg as spla

    mid = N_STATIONS // 2
    print("| dt (ms) | distance (m) | girder 3 (the loaded one) | girder 4 | girder 5 |")
    print("|---|---|---|---|---|")
    for dt in (5e-3, 2e-2):
        sc = scenario(folder, 1, 1, 1, dt)
        br, integ = sc.bridge, sc.integrator
        A = (integ.coefficients[0] * br.M + integ.coefficients[1] * br.C + br.K).tocsc()
        index = {br.free_dof_label(i): i for i in range(br.ndof)}
        load = index[(2 * STRIDE + mid, "uz")]
        e = np.zeros(br.ndof)
        e[load] = 1.0
        g = spla.splu(A).solve(e)
        for stations in (0, 5, 10, 20, 40, 60, 80, 120, 160):
            rel = [abs(g[index[(girder * STRIDE + mid + stations, "uz")]]) / abs(g[load])
                   for girder in (2, 3, 4)]
            print(f"| {1e3 * dt:g} | {2 * stations} | " + " | ".join(f"{r:.1e}" for r in rel)
                  + " |")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trucks", type=int, nargs="+", default=[1, 10, 30])
    ap.add_argument("--lanes", type=int, default=5, help="lanes used, 1-5 (default 5)")
    ap.add_argument("--steps", type=int, default=600, help="n of the longer run (default 600)")
    ap.add_argument("--repeat", type=int, default=3, help="alternated pairs (default 3)")
    ap.add_argument("--decay", action="store_true",
                    help="only print how fast the deck's responses G fall off along it")
    ap.add_argument("--threads", type=int, default=1,
                    help="numba threads (default 1; 2 lets a one-lane step overlap its parts)")
    ap.add_argument("--accuracy", type=int, default=0, metavar="STEPS",
                    help="only compare whole runs of STEPS steps: GMRES, direct, reference")
    args = ap.parse_args(argv)
    if not 1 <= args.lanes <= 5:
        ap.error("--lanes must be 1 to 5")
    numba.set_num_threads(min(args.threads, numba.config.NUMBA_NUM_THREADS))
    if args.decay:
        with tempfile.TemporaryDirectory() as tmp:
            decay(Path(tmp))
        return 0
    if args.accuracy:
        print("| trucks | GMRES against direct | GMRES against reference | direct against "
              "reference | GMRES steps | products | fallbacks |")
        print("|---|---|---|---|---|---|---|")
        with tempfile.TemporaryDirectory() as tmp:
            for n in args.trucks:
                folder = Path(tmp) / f"t{n}"
                folder.mkdir()
                a = accuracy(scenario(folder, n, min(args.lanes, n), args.accuracy),
                             args.accuracy)
                print(f"| {n} | " + " | ".join(f"{a[k]:.1e}" for k in list(a)[:3]) + " | "
                      + " | ".join(str(a[k]) for k in list(a)[3:]) + " |", flush=True)
        return 0
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in args.trucks:
            folder = Path(tmp) / f"t{n}"
            folder.mkdir()
            sc = scenario(folder, n, min(args.lanes, n), args.steps)
            br = sc.bridge
            run(CoupledSystem(br.M, br.C, br.K, sc.vehicles), sc.integrator,
                solvers.make_solver("fast"), 3)                   # numba's kernels loaded
            warm = solvers.make_solver("fast")
            run(CoupledSystem(br.M, br.C, br.K, sc.vehicles), sc.integrator, warm, 2)
            rounds = []
            for _ in range(args.repeat):
                tc, counts = coupled_step(sc, args.steps)
                td, _ = coupled_step(sc, args.steps, "direct")
                rounds.append((tc, td, alone_step(sc, warm.factor, args.steps)))
            rows.append((n, min(args.lanes, n), br.ndof, rounds, counts, pieces(sc)))
            print(f"{n} truck(s) done", flush=True)
    print(f"\nnumba threads {numba.get_num_threads()}; steps {args.steps} (and {args.steps // 3}); "
          f"medians of {args.repeat} alternated rounds; the coupled step with the solver's own "
          "choice of correction (GMRES or direct) and with the direct one always\n")
    print("| trucks | lanes | bridge DOFs | coupled step (ms) | its direct-only step (ms) "
          "| bridge alone (ms) | ratio | direct-only ratio | round ratios "
          "| compiled / overlapped / GMRES steps | GMRES products a step |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for n, lanes, ndof, rounds, counts, _ in rows:
        tc, td, ta = (statistics.median(r[i] for r in rounds) for i in range(3))
        per = counts["krylov_products"] / max(counts["iterative_steps"], 1)
        print(f"| {n} | {lanes} | {ndof} | {1e3 * tc:.3f} | {1e3 * td:.3f} | {1e3 * ta:.3f} | "
              f"{tc / ta:.2f} | {td / ta:.2f} | " + ", ".join(f"{c / a:.2f}" for c, _, a in rounds)
              + f" | {counts['compiled_steps']} / {counts['overlapped_steps']} / "
              f"{counts['iterative_steps']} | {per:.1f} |")
    print("\nThe exact correction's pieces, each alone on one step's data (ms per call):\n")
    keys = [k for k in rows[0][5] if k not in ("touched DOFs", "contact columns", "G DOFs")]
    print("| trucks | touched DOFs | contact columns | G DOFs | " + " | ".join(keys) + " |")
    print("|---|---|---|---|" + "---|" * len(keys))
    for n, _, _, _, _, pc in rows:
        print(f"| {n} | {pc['touched DOFs']} | {pc['contact columns']} | {pc['G DOFs']} | "
              + " | ".join(f"{1e3 * pc[k]:.3f}" for k in keys) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
