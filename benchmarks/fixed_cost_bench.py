"""Fixed costs of a run: what `vbgen simulate` spends besides its time loop (issue 17).

    python benchmarks/fixed_cost_bench.py [--repeat N]

The scenario is the OpenSees comparison's case (b) (benchmarks/opensees_deck_bench.py): two
tractor–trailers on the two lanes of the 9 976-DOF twin-girder deck, written as a bridge YAML
directly (no OpenSees needed), 840 steps. After one untimed run that fills numba's cache, each
round runs, alternated:

* the command ``vbgen simulate SCENARIO -o OUT`` in a new process: its wall time, and from its
  summary.json the time loop and the scenario's reading;
* the same command ending with Python's own exit (its teardown of every module) instead of
  the console script's quick exit;
* the same command with ``--no-plots`` (the data files alone);
* the same in one new Python process, stage by stage: the imports, ``vbgen.simulate`` (the
  scenario, the set-up, the loop, the dataset), then writing summary.json, response.nc and the
  inputs without the plots, then the plots; what the process took besides these (Python's
  start and exit) is "the rest".

It prints the medians; the target is a process at most 1 s longer than its time loop.
docs/performance.md, "Fixed costs of a run".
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
from pathlib import Path

HERE = Path(__file__).resolve().parent


def write_case(folder: Path) -> Path:
    """The deck's bridge YAML and case (b)'s scenario in ``folder``; the scenario's path."""
    sys.path.insert(0, str(HERE))
    import opensees_deck_bench as deck

    deck.deck_yaml_without_opensees(folder)
    path = folder / "scenario.yaml"
    path.write_text(json.dumps(deck.scenario("b", folder, deck.FULL_STEPS), indent=1),
                    encoding="utf-8")
    return path


def stages(scenario: str, out: str) -> dict:
    """In this (new) process: the time of each stage of a run (seconds), and its CPU time."""
    clock = []

    def mark():
        clock.append((time.perf_counter(), time.process_time()))

    mark()
    import warnings

    import vbgen.study.plots as plots
    import vbgen.study.results as results
    from vbgen import simulate
    mark()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = simulate(scenario, progress=False)
    mark()
    keep = results.write_plots
    results.write_plots = lambda ds, folder: []       # the data files alone
    try:
        res.write(out)
    finally:
        results.write_plots = keep
    mark()
    plots.write_plots(res.dataset, Path(out))
    mark()
    timers = res.summary["timers"]
    names = ("imports", "simulate", "data files", "plots")
    found = {name: clock[i + 1][0] - clock[i][0] for i, name in enumerate(names)}
    found.update({"scenario": timers["scenario"], "loop": timers["loop"]})
    found.update({f"{name}, CPU": clock[i + 1][1] - clock[i][1] for i, name in enumerate(names)})
    return found


#: The same command with Python's own exit (its teardown of every module) instead of the
#: console script's quick one (vbgen.cli.console_main): the "before" of that change.
NORMAL_EXIT = "import sys; from vbgen.cli import main; sys.argv[0] = 'vbgen'; sys.exit(main())"

#: The children's environment: Python's byte-code cache on, as a user's shell has it (some
#: CI machines turn it off with PYTHONDONTWRITEBYTECODE, and every import then compiles
#: vbgen's sources again: a few tenths of a second that no user pays).
ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}


def command(scenario: Path, out: Path, quick_exit: bool = True, *options: str) -> dict:
    """`vbgen simulate` (with ``options``) in a new process: its wall time, its CPU time (user
    and system: less swayed than the wall time by other work on a shared machine), loop and
    scenario times."""
    start = ["-m", "vbgen"] if quick_exit else ["-c", NORMAL_EXIT]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, *start, "simulate", str(scenario), "-o", str(out),
                    "--no-progress", *options], check=True, capture_output=True, text=True,
                   env=ENV)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    timers = json.loads((out / "summary.json").read_text(encoding="utf-8"))["timers"]
    return {"process": wall, "cpu": cpu, "loop": timers["loop"], "scenario": timers["scenario"]}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="rounds (default 3)")
    ap.add_argument("--child", nargs=2, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        print(json.dumps(stages(*args.child)))
        return 0
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        scenario = write_case(folder)
        command(scenario, folder / "warm-up")          # numba's cache filled, not timed
        cli, normal, plain, staged = [], [], [], []
        for r in range(args.repeat):
            cli.append(command(scenario, folder / f"cli-{r}"))
            normal.append(command(scenario, folder / f"normal-{r}", False))
            plain.append(command(scenario, folder / f"plain-{r}", True, "--no-plots"))
            t0 = time.perf_counter()
            out = subprocess.run([sys.executable, __file__, "--child", str(scenario),
                                  str(folder / f"staged-{r}")], check=True, capture_output=True,
                                 text=True, env=ENV).stdout
            wall = time.perf_counter() - t0
            staged.append(json.loads(out.strip().splitlines()[-1]))
            staged[-1]["the rest: start, exit"] = wall - sum(
                staged[-1][k] for k in ("imports", "simulate", "data files", "plots"))
    med = {k: statistics.median(c[k] for c in cli) for k in cli[0]}
    print(f"`vbgen simulate` of the deck's case (b), {args.repeat} rounds (medians):")
    print(f"  process {med['process']:.2f} s, time loop {med['loop']:.2f} s: "
          f"{med['process'] - med['loop']:.2f} s over the loop (target: at most 1 s)")
    for label, rounds in (("the command", cli),
                          ("with Python's own exit instead of the quick one", normal),
                          ("with --no-plots", plain)):
        print(f"  {label}, over the loop in each round: "
              + ", ".join(f"{c['process'] - c['loop']:.2f}" for c in rounds) + " s; CPU: "
              + ", ".join(f"{c['cpu']:.2f}" for c in rounds) + " s")
    print("\n| stage | median (s) | rounds (s) |")
    print("|---|---|---|")
    for key in staged[0]:
        vals = [s[key] for s in staged]
        print(f"| {key} | {statistics.median(vals):.2f} | "
              f"{', '.join(f'{v:.2f}' for v in vals)} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
