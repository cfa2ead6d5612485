"""Cold start: where the first run's numba compilation goes (issue 17, "Cold start").

    python benchmarks/cold_start_bench.py                                   # the sprung mass
    python benchmarks/cold_start_bench.py examples/truck_3d_beam/scenario.yaml

Runs ``vbgen.simulate`` on the scenario in a fresh process with an empty numba cache (a new
``NUMBA_CACHE_DIR``, so nothing compiled before is found and nothing of the project's cache is
touched), listens to numba's compile events and prints the run's wall time and CPU time (on
the 2-core machine the two agreed to a few per cent even when the host was slow: a slower host
shows in both), the compilation's share of it, and the compiled functions by their exclusive
time (their own compilation, the functions they call excluded) and inclusive time (with them),
and how much of the compiling was LLVM's (numba's ``numba:llvm_lock`` events). docs/performance.md, "Cold start: where the
first compile goes".
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = ROOT / "examples" / "sprung_mass_beam" / "scenario.yaml"


def profile(scenario: str) -> dict:
    """In this process (its numba cache already pointed at an empty folder): the run's wall
    time and the exclusive and inclusive compile time of every compiled function."""
    from numba.core import event

    exclusive = collections.defaultdict(float)
    inclusive = collections.defaultdict(float)
    counts = collections.Counter()
    stack: list = []

    class Listener(event.Listener):
        def on_start(self, ev):
            stack.append([time.perf_counter(), 0.0])

        def on_end(self, ev):
            t0, inner = stack.pop()
            f = ev.data["dispatcher"].py_func
            name = f"{f.__module__}.{f.__qualname__}"
            dt = time.perf_counter() - t0
            inclusive[name] += dt
            exclusive[name] += dt - inner      # the callees compiled meanwhile are theirs
            counts[name] += 1
            if stack:
                stack[-1][1] += dt

    llvm = {"seconds": 0.0, "depth": 0, "since": 0.0}   # time holding LLVM's lock (outermost)

    class LLVMListener(event.Listener):
        def on_start(self, ev):
            if llvm["depth"] == 0:
                llvm["since"] = time.perf_counter()
            llvm["depth"] += 1

        def on_end(self, ev):
            llvm["depth"] -= 1
            if llvm["depth"] == 0:
                llvm["seconds"] += time.perf_counter() - llvm["since"]

    event.register("numba:compile", Listener())
    event.register("numba:llvm_lock", LLVMListener())
    t0, c0 = time.perf_counter(), time.process_time()
    from vbgen import simulate
    simulate(scenario, progress=False)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    rows = sorted(exclusive, key=exclusive.get, reverse=True)
    return {"wall": wall, "cpu": cpu, "compile": sum(exclusive.values()), "functions": len(rows),
            "llvm": llvm["seconds"],
            "rows": [(n, exclusive[n], inclusive[n], counts[n]) for n in rows]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario", nargs="?", default=str(DEFAULT))
    ap.add_argument("--top", type=int, default=15, help="functions listed (default 15)")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        print(json.dumps(profile(args.scenario)))
        return 0
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        out = subprocess.run([sys.executable, __file__, "--child", args.scenario], env=env,
                             check=True, capture_output=True, text=True)
    r = json.loads(out.stdout.strip().splitlines()[-1])
    print(f"{args.scenario}: first run {r['wall']:.1f} s ({r['cpu']:.1f} s of CPU), of it "
          f"numba compiling "
          f"{r['compile']:.1f} s in {r['functions']} functions, of it {r['llvm']:.1f} s in "
          f"LLVM (optimising and emitting machine code; the rest is numba's typing and lowering)")
    print()
    print("| function | exclusive (s) | inclusive (s) | compilations |")
    print("|---|---|---|---|")
    for name, exc, inc, n in r["rows"][: args.top]:
        print(f"| `{name}` | {exc:.2f} | {inc:.2f} | {n} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
