"""Peak memory of a coupled run against the bridge alone, on a large grillage (issue 17, "Memory").

    python benchmarks/memory_bench.py                  # ≈ 98 500 DOFs, 10 tractor–trailers
    python benchmarks/memory_bench.py --stations 334   # the ≈ 10 000-DOF grillage
    python benchmarks/memory_bench.py --stations 33400 --steps 200   # ≈ 1 000 000 DOFs

The deck is benchmarks/solve_bench.py's grillage (five girders, a cross beam at every station,
continuous over spans of 20 stations) with ``--stations`` stations 2 m apart. Each case runs in
a child process of its own, so that each peak (ru_maxrss) is that case's alone; the cases
alternate ``--repeat`` times:

* the bridge alone: vbgen's time loop with no vehicle (Wilson-θ, the fast solver);
* ``--vehicles`` tractor–trailers on the middle girder's lane, 30 m apart, at 80 km/h, on a
  smooth road, the same integrator and solver, for ``--steps`` steps.

Printed per case: the peak memory, the time loop, the solver's work on its factors and G
(the factorisation, G at set-up and G's window moves during the steps), the number of DOFs of
G and the ratio of the peaks.
docs/performance.md, "Memory on a large deck".
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))


def child(stations: int, n_vehicles: int, steps: int, dt: float) -> dict:
    """One case in this process: its peak memory and times."""
    from solve_bench import grillage_yaml

    from vbgen.coupled.coupling import CoupledSystem, run
    from vbgen.solve.solvers import make_solver
    from vbgen.study.scenario import load_scenario

    tmp = Path(tempfile.mkdtemp())
    (tmp / "bridge.yaml").write_text(grillage_yaml(n_st=stations))
    length = 2.0 * (stations - 1)
    # the first truck ends the run 50 m before the deck's end; the others follow 30 m apart
    first = max(20.0 + 30.0 * n_vehicles, length - 50.0 - 80 / 3.6 * dt * steps)
    trucks = [{"module": "vbgen_generated.tractor_trailer", "name": f"truck{k + 1}",
               "lane": "lane1", "start": first - 30.0 * k, "speed_kmh": 80}
              for k in range(max(n_vehicles, 1))]
    sc = {"bridge": "bridge.yaml", "vehicles": trucks,
          "integrator": {"method": "wilson", "dt": dt}, "end": {"time": dt * steps},
          "bridge_modes": 0, "static_run": False}
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scenario = load_scenario(sc, base_dir=tmp)
    t_load = time.perf_counter() - t0
    br = scenario.bridge
    vehicles = scenario.vehicles if n_vehicles else []
    solver = make_solver("fast")
    log = run(CoupledSystem(br.M, br.C, br.K, vehicles), scenario.integrator, solver, steps)
    t = log.timers
    return {"ndof": br.ndof, "vehicles": len(vehicles), "steps": log.steps_done,
            "complete": log.complete, "load": t_load, "loop": t["loop"],
            "setup": (t["solver"].get("factor", 0.0) + t["solver"].get("precompute", 0.0)
                      + t["solver"].get("moves", 0.0)),
            "precompute": t["solver"].get("precompute", 0.0),
            "G_dofs": int(len(solver.D)), "G_mb": solver.G.nbytes / 2 ** 20,
            "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def run_child(args, n_vehicles: int) -> dict:
    cmd = [sys.executable, __file__, "--child", str(n_vehicles), "--stations",
           str(args.stations), "--steps", str(args.steps), "--dt", str(args.dt)]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--stations", type=int, default=3340, help="grillage stations (6·5 DOFs each)")
    ap.add_argument("--vehicles", type=int, default=10)
    ap.add_argument("--steps", type=int, default=600)
    ap.add_argument("--dt", type=float, default=0.01)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--child", type=int, default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child is not None:
        print(json.dumps(child(args.stations, args.child, args.steps, args.dt)))
        return 0
    rows = {0: [], args.vehicles: []}
    for _ in range(args.repeat):
        for nveh in rows:
            r = run_child(args, nveh)
            rows[nveh].append(r)
            print(json.dumps(r), flush=True)
    alone = statistics.median(r["peak_mb"] for r in rows[0])
    print()
    print("| case | bridge DOFs | steps | peak memory (MB), median | × the bridge alone | "
          "time loop (s) | solver set-up and G's moves (s) | DOFs of G | G (MB) | complete |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for nveh, rs in rows.items():
        peak = statistics.median(r["peak_mb"] for r in rs)
        r = rs[-1]
        name = "the bridge alone" if nveh == 0 else f"{nveh} tractor–trailers"
        print(f"| {name} | {r['ndof']} | {r['steps']} | {peak:.0f} | {peak / alone:.2f} | "
              f"{statistics.median(x['loop'] for x in rs):.2f} | "
              f"{statistics.median(x['setup'] for x in rs):.2f} | {r['G_dofs']} | "
              f"{r['G_mb']:.1f} | {r['complete']} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
