"""Run a parameter sweep of scenarios in parallel (Dask) and tabulate the runs.

    vbgen sweep SWEEP.yaml -o/--outdir OUTDIR [--workers N | --scheduler ADDRESS]

The sweep file names a base scenario and the axes to vary (any scenario field by its path,
seeds, speeds, vehicle parameters); every combination is one run. Runs go to a local cluster
started here (one process per core, one thread each) or, with --scheduler, to an existing one.
Each run is stored in OUTDIR/runs/<id>/ as it finishes, with one combined table OUTDIR/runs.csv;
running the same sweep again skips the runs already complete. Failed runs are retried, then
listed in runs.csv and OUTDIR/errors.json. See docs/sweeps.md.

OUTDIR is the sweep's own: checked before anything runs, it must be new, empty, or the folder
of this sweep (resumed); a folder of another vbgen output is replaced only with --overwrite
(which also starts this sweep afresh), a non-empty folder vbgen did not write never.

Before the cluster starts, the scenarios of a covering set of runs (every axis value once) and
the comfort points are checked (vbgen.study.sweep.check_runs); --workers is at most
max(64, 8 x cores) unless --lift-limits.

Exit status: 0 every run complete; 1 some runs failed or stopped early; 2 bad input; 130
interrupted (Ctrl-C or SIGTERM): the runs stored so far are kept and the next call resumes.
"""

from __future__ import annotations

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``vbgen sweep``."""
    parser.add_argument("sweep", metavar="SWEEP.yaml", help="the sweep file")
    parser.add_argument("-o", "--outdir", required=True, metavar="OUTDIR",
                        help="folder for the runs, the table, statistics and plots")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="address of a running Dask scheduler (tcp://HOST:PORT); default: "
                             "start a local cluster")
    parser.add_argument("--workers", type=int, metavar="N",
                        help="worker processes of the local cluster (default: one per core; at "
                             "most 8 per core, at least 64, unless --lift-limits)")
    parser.add_argument("--retries", type=int, metavar="N",
                        help="retries of a failed run (default: the sweep file's, else 2)")
    parser.add_argument("--connect-timeout", type=float, default=5.0, metavar="S",
                        help="seconds to wait for --scheduler (default 5)")
    parser.add_argument("--run-fn", metavar="MODULE:FUNCTION",
                        help="run function instead of vbgen.simulate: FUNCTION(scenario_dict, "
                             "base_dir) returning an object with .summary and .dataset")
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress bar (there is none anyway when stderr is not a terminal)")
    parser.add_argument("--overwrite", action="store_true",
                        help="start afresh: delete OUTDIR's runs (or an earlier vbgen output "
                             "there) instead of resuming")


def _import_run_fn(text: str):
    """The function ``--run-fn MODULE:FUNCTION`` names.

    Importing a module runs its code, so the module is found first, without running anything:
    MODULE must be an absolute dotted name of identifiers that the import system finds (no
    parent package is imported to look), and not in the working directory unless the user put
    that folder on PYTHONPATH (``python -m vbgen`` takes the working directory off the path, so
    a stray file there is never imported by accident). A module already imported is used.
    """
    import importlib
    import sys

    from ..errors import InputError, Problem
    from ..study.modules import dotted_name_problem, locate_spec

    fix = ("give MODULE:FUNCTION of an installed module or of a folder on PYTHONPATH, e.g. "
           "mypkg.runs:quarter_car")

    def refuse(message: str):
        return InputError(Problem("command line", None, "--run-fn", message, fix))

    module_name, sep, func_name = text.partition(":")
    if not sep or not func_name.isidentifier():
        raise refuse(f"{text!r} is not MODULE:FUNCTION")
    why = dotted_name_problem(module_name)
    if why is not None:
        raise refuse(why)
    if module_name not in sys.modules:
        if locate_spec(module_name) is None:
            raise refuse(f"cannot import {module_name!r} (No module named {module_name!r})")
        if _found_in_working_directory(locate_spec(module_name.split(".")[0])):
            raise refuse(f"{module_name!r} was found in the working directory, which vbgen "
                         "does not import from (a stray file there would run)")
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise refuse(f"cannot import {module_name!r} ({exc})") from None
    func = getattr(module, func_name, None)
    if not callable(func):
        raise refuse(f"{module_name} has no function {func_name!r}")
    if not module_name.startswith("vbgen"):
        import cloudpickle

        # Ship the function's code to the workers, which need not be able to import a
        # user's module by name (another folder on sys.path, or another machine).
        cloudpickle.register_pickle_by_value(module)
    return func


def _found_in_working_directory(spec) -> bool:
    """True if the top-level module or package ``spec`` lies directly in the working directory
    and the user did not name that folder in PYTHONPATH."""
    import os
    from pathlib import Path

    if spec.submodule_search_locations:       # a package: the folders holding it
        folders = [Path(p).parent for p in spec.submodule_search_locations]
    elif spec.origin and spec.has_location:
        folders = [Path(spec.origin).parent]
    else:
        return False                           # built in or frozen
    cwd = Path.cwd().resolve()
    named = {Path(p).resolve() for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p}
    return any(f.resolve() == cwd for f in folders) and cwd not in named


def run(args: argparse.Namespace) -> int:
    """Run the sweep; print where the results are and which runs failed."""
    from ..errors import InputError, Problem
    from ..outdir import check

    problems = []
    try:   # before the sweep file is read and anything runs
        check(args.outdir, "-o", "sweep", source=args.sweep, overwrite=args.overwrite)
    except InputError as exc:
        problems.extend(exc.problems)
    from ..study.sweep import workers_problem

    if workers_problem(args.workers) is not None:   # below 1, or beyond 8 per core
        problems.append(workers_problem(args.workers))
    if args.workers is not None and args.scheduler:
        problems.append(Problem("command line", None, "--workers",
                                "--workers applies to the local cluster only",
                                "leave --workers out with --scheduler (the cluster has its own)"))
    from ..study.sweep import MAX_RETRIES
    if args.retries is not None and not 0 <= args.retries <= MAX_RETRIES:
        problems.append(Problem("command line", None, "--retries",
                                f"--retries must be between 0 and {MAX_RETRIES}",
                                "give e.g. --retries 2"))
    if args.scheduler is not None and not args.scheduler.strip():
        problems.append(Problem("command line", None, "--scheduler", "--scheduler is empty",
                                "give the scheduler's address, tcp://HOST:PORT, or leave "
                                "--scheduler out for a local cluster"))
    if not 0 < args.connect_timeout < 86400:
        problems.append(Problem("command line", None, "--connect-timeout",
                                "--connect-timeout must be positive", "give e.g. 5"))
    if problems:
        raise InputError(problems)
    from ..study.sweep import TABLE_NAME, load_sweep, run_sweep

    spec = load_sweep(args.sweep)
    run_fn = _import_run_fn(args.run_fn) if args.run_fn else None
    report = run_sweep(spec, args.outdir, run_fn=run_fn, scheduler=args.scheduler,
                       workers=args.workers, retries=args.retries,
                       connect_timeout=args.connect_timeout,
                       progress=False if args.no_progress else None,
                       overwrite=args.overwrite)
    total = len(report.records)
    done = total - len(report.failed) - len(report.incomplete)
    print(f"vbgen sweep: {total} runs: {done} complete ({report.skipped} already done, "
          f"{report.ran} run now), {len(report.incomplete)} incomplete, "
          f"{len(report.failed)} failed")
    print(f"  table: {report.outdir / TABLE_NAME}; statistics: {report.outdir / 'statistics.json'}")
    warned = [rec for rec in report.records if rec.get("warnings")]
    if warned:
        print(f"  {len(warned)} run(s) with warnings (column 'warnings' of the table), e.g. "
              f"run {warned[0]['index']}: {warned[0]['warnings'][0]}")
    for rec in report.failed + report.incomplete:
        print(f"  {rec['status']}: run {rec['index']} ({rec['run_id']}) {rec['inputs']}: "
              f"{rec.get('error')}")
    if not report.ok:
        print(f"  details: {report.outdir / 'errors.json'}")
        return 1
    return 0
