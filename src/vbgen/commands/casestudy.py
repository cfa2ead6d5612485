"""Run the paper's case study (Guo & Xu 2001, section 4): Table 2, Figures 4-9, impact factors.

    vbgen casestudy [STUDY.yaml] -o/--outdir OUTDIR [--solver fast|reference] [--quiet]

STUDY.yaml is a sweep file (docs/sweeps.md) over a scenario in the format of ``vbgen simulate``
(docs/scenario-format.md; default: the shipped examples/ting_kau/study.yaml, which
`vbgen examples DIR` copies out for editing). OUTDIR then holds
the runs (OUTDIR/runs/<id>/), figure4_road_profile.png ... figure9_tractor_vertical.png,
table2.csv, table2.md, impact_factors.csv and summary.json; an interrupted study resumes where
it stopped. docs/case_study.md explains the setting and the comparison with the paper.

OUTDIR is the study's own: checked before anything runs, it must be new, empty, or the folder
of this study (resumed); a folder of another vbgen output is replaced only with --overwrite
(which also starts the study afresh), a non-empty folder vbgen did not write never.

Before the first run, the scenarios of a covering set of the runs (every axis value once) are
checked as a sweep checks them (docs/sweeps.md, "Checks before the runs").

Exit status: 0 every run complete; 1 some run stopped early; 2 bad input; 130 interrupted
(Ctrl-C or SIGTERM): the runs done so far are kept, the one interrupted is stored with its
results so far (marked incomplete) and run again by the next call, which resumes the study.
"""
# This module parses the arguments and prints; the study itself (reading it, the runs, the
# tables and figures) is vbgen.study.casestudy.

from __future__ import annotations

import sys
from pathlib import Path


def add_arguments(parser) -> None:
    """Arguments of ``vbgen casestudy``."""
    parser.add_argument("study", nargs="?", default=None,
                        help="study (sweep) file; default: the shipped examples/ting_kau/study.yaml")
    parser.add_argument("-o", "--outdir", required=True, metavar="OUTDIR",
                        help="folder for the runs, tables and figures (created)")
    parser.add_argument("--solver", choices=("fast", "reference"), default=None,
                        help="linear solver of every run (default: the scenario's, else fast)")
    parser.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    parser.add_argument("--overwrite", action="store_true",
                        help="start afresh: delete OUTDIR's runs (or an earlier vbgen output "
                             "there) instead of resuming")


def default_study() -> Path:
    """The shipped study file, examples/ting_kau/study.yaml, in the installed package or the
    source tree (:func:`vbgen.paths.find_shipped`; InputError if it is missing)."""
    from ..paths import find_shipped

    return find_shipped("examples/ting_kau/study.yaml")


def run(args) -> int:
    """Run the study, write the tables, figures and summary; 0 if every run completed."""
    from ..errors import InputError, Problem
    from ..outdir import check

    study = Path(args.study) if args.study else default_study()
    problems = []
    if not study.is_file():
        problems.append(Problem(str(study), None, "", "no such study file",
                                "give the path of a study file, e.g. examples/ting_kau/study.yaml"))
    try:   # before the study is read and anything runs
        check(args.outdir, "-o", "casestudy", source=study, overwrite=args.overwrite)
    except InputError as exc:
        problems.extend(exc.problems)
    if problems:
        raise InputError(problems)
    from ..study.casestudy import run_study

    say = (lambda msg: None) if args.quiet else (lambda msg: print(msg, file=sys.stderr, flush=True))
    report = run_study(study, Path(args.outdir), solver=args.solver, say=say,
                       overwrite=args.overwrite)
    print(f"vbgen casestudy: {report['runs_complete']} of {report['runs_total']} runs complete; "
          f"wall time {report['wall_time_s']:.0f} s; results in {args.outdir}")
    for line in report.get("table2_text", "").splitlines():
        print(line)
    return 0 if report["runs_complete"] == report["runs_total"] else 1
