"""Run a coupled vehicle–bridge simulation of a scenario file and write the response.

    vbgen simulate SCENARIO.yaml -o/--outdir OUTDIR [--solver fast|reference|modal] [--no-plots]

Writes OUTDIR/summary.json (maximum of every output with units, impact factors of eq. 37),
OUTDIR/response.nc (every time history, NetCDF via xarray) and PNG plots (none with
--no-plots). Scenario format: docs/scenario-format.md.

OUTDIR is checked before anything is computed: a new folder, an empty one, or (with
--overwrite) one that holds an earlier vbgen run; the run is written beside it and renamed into
place, so OUTDIR holds exactly one run, and an interrupt while writing leaves it as it was
(docs/scenario-format.md, "Output folders").

Exit status: 0 ok; 1 the run stopped early (NaN/Inf; the results so far are written and marked
incomplete); 2 bad input (nothing written); 130 interrupted by Ctrl-C or SIGTERM: during the time
loop the results so far are written and marked incomplete (summary.json "complete": false, its
"error" says interrupted), before it or while writing nothing is written.
"""

from __future__ import annotations

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``vbgen simulate``."""
    parser.add_argument("scenario", help="scenario YAML file")
    parser.add_argument("-o", "--outdir", required=True, metavar="OUTDIR",
                        help="folder for summary.json, response.nc and plots")
    parser.add_argument("--solver", choices=("fast", "reference", "modal"), default=None,
                        help="linear solver (default: the scenario's, else fast)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--no-plots", action="store_true",
                        help="write no PNG plots, only summary.json, response.nc and the "
                             "inputs (for runs in a batch: drawing the plots is most of a "
                             "short run's time besides its time loop; docs/plots.md says "
                             "how to draw them later from response.nc)")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace OUTDIR if it holds an earlier vbgen run")


def run(args) -> int:
    """Run the scenario and write the results."""
    import sys
    import warnings

    from ..outdir import check

    # before the scenario is read and anything computed: a bad OUTDIR is known at once
    check(args.outdir, "-o", "simulate", source=args.scenario, overwrite=args.overwrite)
    from ..study.simulate import simulate

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        results = simulate(args.scenario, solver=args.solver,
                           progress=False if args.no_progress else None)
    for w in caught:
        print(f"warning: {w.message}", file=sys.stderr)
    paths = results.write(args.outdir, overwrite=args.overwrite, option="-o",
                          plots=not args.no_plots)
    s = results.summary
    print(f"vbgen simulate: {s['steps']} steps of {s['dt']:.4g} s to t = {s['t_end']:.4g} s "
          f"({s['integrator']['method']}, solver {s['solver']}, {s['timers']['wall']:.1f} s)")
    for name, out in s["outputs"].items():
        if "dead" in out and not name.endswith(".static") and "max" in out:
            # a force output: its range over the run (dead load included) and the DAF
            imp = s["impact_factors"].get(name)
            extra = f"   impact factor {imp:.4f}" if imp is not None and imp == imp else ""
            print(f"  {name:<24} {out['min']:.6g} … {out['max']:.6g} {out['unit']} "
                  f"(dead {out['dead']:.6g}){extra}")
            continue
        if "." in name or "/" in name:
            continue
        extra = f"   impact factor {s['impact_factors'][name]:.4f}" if name in s["impact_factors"] else ""
        print(f"  {name:<24} max |{out['quantity']}| = {out['max_abs']:.6g} {out['unit']}{extra}")
    for env, item in (s.get("envelopes") or {}).items():
        for comp, c in item["components"].items():
            daf = f", DAF there {c['daf_at_critical']:.4f}" if "daf_at_critical" in c else ""
            print(f"  envelope {env} {comp:<4} most loaded at x = {c['x_critical']:.6g} m: "
                  f"{c['min']:.6g} … {c['max']:.6g} {c['unit']}{daf}")
    n_plots = sum(p.suffix == ".png" for p in paths)
    print(f"wrote {', '.join(str(p) for p in paths[:2])} and {n_plots} plot(s)")
    if not results.complete:
        print(f"error: {s['error']}", file=sys.stderr)
        return 130 if results.interrupted else 1
    return 0
