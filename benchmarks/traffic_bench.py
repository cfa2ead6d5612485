"""Traffic streams: what a stream of vehicles costs against the bridge alone, side by side.

Runs the shipped example ``examples/ting_kau/traffic.yaml`` (two-way traffic on the Ting
Kau-like bridge) with its entries over ``--duration`` seconds, then the same bridge alone in
vbgen's time loop (no vehicle, the same integrator, step and fast solver) for
``--alone-steps`` steps, alternated ``--repeat`` times, and prints per run: the stream
(vehicles, steps, stretches, the most vehicles at once, compiled steps, the steps whose
correction GMRES solved), the loop's time per step, the bridge-alone step and their ratio, the
process's peak memory. ``--correction`` runs the stream with each of the fast solver's
corrections in every round (auto, direct, iterative). docs/performance.md, "Traffic streams".

    python benchmarks/traffic_bench.py --duration 600 --repeat 1
    python benchmarks/traffic_bench.py --duration 120 --repeat 2 --correction direct iterative
"""

from __future__ import annotations

import argparse
import copy
import resource
import statistics
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "ting_kau" / "traffic.yaml"


def stream_run(duration: float, correction: str = "auto") -> dict:
    """The example with entries over ``duration`` s, the fast solver's ``correction`` (auto,
    direct or iterative: docs/scenario-format.md, "Solvers"): its summary's figures."""
    from vbgen import simulate
    from vbgen.yamlio import load_yaml, to_plain

    data = copy.deepcopy(to_plain(load_yaml(EXAMPLE).value))
    data["traffic"]["duration"] = float(duration)
    if correction != "auto":
        data["solver"] = {"name": "fast", "correction": correction}
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")       # the case study's coarse step, lift-off: known
        res = simulate(data, base_dir=EXAMPLE.parent, progress=False)
    wall = time.perf_counter() - t0
    s = res.summary
    t = s["timers"]
    solver = t.get("solver", {})
    setup = solver.get("factor", 0.0) + solver.get("precompute", 0.0)
    return {"wall": wall, "complete": s["complete"], "steps": s["steps"],
            "vehicles": s["traffic"]["vehicles"], "stretches": s["traffic"]["stretches"],
            "most": s["traffic"]["most_vehicles_at_once"], "compiled": t["compiled_steps"],
            "loop": t["loop"], "step": (t["loop"] - setup) / s["steps"], "solve": t["solve"],
            "record": t["record"], "cuts": t.get("stream_cuts", 0.0),
            # the steps whose correction GMRES solved (vbgen.solve.krylov), its products
            "gmres": t.get("iterative_steps", 0), "products": t.get("krylov_products", 0)}


def alone_run(n_steps: int) -> float:
    """The bridge alone, the example's integrator and step: time per step (s), without the
    solver's set-up."""
    from vbgen.coupled.coupling import CoupledSystem, run
    from vbgen.solve.integrators import make_integrator
    from vbgen.solve.solvers import make_solver
    from vbgen.study.scenario import shared_bridge
    from vbgen.yamlio import load_yaml, to_plain

    data = to_plain(load_yaml(EXAMPLE).value)
    model = shared_bridge(EXAMPLE.parent / data["bridge"])
    integ = data["integrator"]
    system = CoupledSystem(model.M, model.C, model.K, [])
    log = run(system, make_integrator(integ["method"], integ["dt"], theta=integ["theta"]),
              make_solver("fast"), n_steps)
    solver = log.timers.get("solver", {})
    return (log.timers["loop"] - solver.get("factor", 0.0)
            - solver.get("precompute", 0.0)) / n_steps


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=600.0, help="s of entries (default 600)")
    ap.add_argument("--alone-steps", type=int, default=5000, help="steps of the bridge alone")
    ap.add_argument("--repeat", type=int, default=1, help="rounds (default 1)")
    ap.add_argument("--correction", nargs="+", default=["auto"],
                    choices=("auto", "direct", "iterative"),
                    help="the fast solver's correction(s), each run in every round (default auto)")
    args = ap.parse_args()
    from threadpoolctl import threadpool_limits

    rows = []
    with threadpool_limits(1):
        alone_run(50)                      # untimed: numba's kernels loaded, the model read
        for r in range(args.repeat):
            for correction in args.correction:
                s = stream_run(args.duration, correction)
                s["correction"] = correction
                a = alone_run(args.alone_steps)
                rows.append((s, a))
            print(f"round {r + 1}/{args.repeat} done", flush=True)
    print("\n| correction | entries (s) | vehicles | steps | stretches | most at once | compiled steps "
          "| GMRES steps (products a step) | loop (s) "
          "| stream step (ms) | bridge alone (ms) | ratio | solve (s) | record (s) | cuts (s) "
          "| whole run (s) | complete |")
    print("|" + "---|" * 17)
    for s, a in rows:
        per = s["products"] / max(s["gmres"], 1)
        print(f"| {s['correction']} | {args.duration:g} | {s['vehicles']} | {s['steps']} | {s['stretches']} | "
              f"{s['most']} | {s['compiled']} | {s['gmres']} ({per:.1f}) | {s['loop']:.1f} | "
              f"{s['step'] * 1e3:.3f} | "
              f"{a * 1e3:.3f} | {s['step'] / a:.2f} | {s['solve']:.1f} | {s['record']:.1f} | "
              f"{s['cuts']:.1f} | {s['wall']:.1f} | {s['complete']} |")
    for correction in args.correction:
        ratios = [s["step"] / a for s, a in rows if s["correction"] == correction]
        if len(ratios) > 1:
            print(f"\nmedian ratio ({correction}) {statistics.median(ratios):.2f}")
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"peak memory of the process (maxrss): {peak:.0f} MB")


if __name__ == "__main__":
    main()
