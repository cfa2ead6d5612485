"""Run a result again from its output folder alone: vbgen rerun OUTDIR -o NEWDIR.

OUTDIR is a folder of ``vbgen simulate`` (or one run of a sweep or a case study,
OUTDIR/runs/<id>/): its summary.json records the provenance of the run and its inputs/ folder
holds copies of every input file the run read (docs/provenance.md). The copies are checked
against the SHA-256 the provenance records first (a missing or changed copy is bad input,
named); then the run is made again from them, with the solver it was made with, and written to
NEWDIR as ``vbgen simulate`` writes a run (NEWDIR is checked as simulate checks its -o).

Then every variable of the new response.nc is compared with the old one: the largest absolute
difference of each is printed, NaN at the same places counting as equal. The results are equal
when every difference is at most --atol + --rtol x (largest absolute old value); both default
to 0 (the same machine and versions give identical numbers).

Exit status: 0 the results are equal; 1 they differ (or the new run stopped early); 2 bad input
(nothing written); 130 interrupted.
"""

from __future__ import annotations

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``vbgen rerun``."""
    parser.add_argument("folder", metavar="OUTDIR",
                        help="output folder of the run to make again (summary.json, inputs/)")
    parser.add_argument("-o", "--outdir", required=True, metavar="NEWDIR",
                        help="folder for the new run (not OUTDIR nor inside it)")
    parser.add_argument("--atol", type=float, default=0.0, metavar="A",
                        help="absolute tolerance of the comparison (default 0)")
    parser.add_argument("--rtol", type=float, default=0.0, metavar="R",
                        help="tolerance relative to each variable's largest old value "
                             "(default 0)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace NEWDIR if it holds an earlier vbgen run")


def run(args) -> int:
    """Check the copies, run again, write NEWDIR, compare; the exit status."""
    import sys
    import warnings
    from pathlib import Path

    from ..errors import InputError, Problem
    from ..outdir import check
    from ..study.provenance import checked_inputs

    folder = Path(args.folder)
    prov = _provenance(folder)
    for name, value in (("--atol", args.atol), ("--rtol", args.rtol)):
        if not value >= 0:      # also NaN
            raise InputError(Problem("command line", None, name, f"{name} = {value} is not a "
                                     "tolerance", f"give {name} 0 or a positive number"))
    _refuse_inside(folder, Path(args.outdir))
    manifest = checked_inputs(folder, prov)
    source = folder / manifest["scenario"]
    check(args.outdir, "-o", "simulate", source=source, overwrite=args.overwrite)
    old = _old_dataset(folder)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        results = _run_again(folder, prov, manifest, False if args.no_progress else None)
    for w in caught:
        print(f"warning: {w.message}", file=sys.stderr)
    _mark_rerun(results, folder, prov)
    results.write(args.outdir, overwrite=args.overwrite, option="-o")
    diffs = compare(old, results.dataset)
    equal = _report(diffs, old, args.atol, args.rtol, args.outdir)
    if not results.complete:
        print(f"error: {results.summary.get('error')}", file=sys.stderr)
        return 130 if results.interrupted else 1
    return 0 if equal else 1


def _provenance(folder):
    """The provenance summary.json records (InputError naming the file if there is none)."""
    import json

    from ..errors import InputError, Problem

    path = folder / "summary.json"
    fix = ("give the output folder of a vbgen simulate run (or OUTDIR/runs/<id> of a sweep) "
           "made by a vbgen that records provenance")
    try:
        summary = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise InputError(Problem(str(path), None, "", f"cannot read the run's summary ({exc})",
                                 fix)) from None
    prov = summary.get("provenance") if isinstance(summary, dict) else None
    if not isinstance(prov, dict) or not isinstance(prov.get("scenario"), dict):
        raise InputError(Problem(str(path), None, "provenance", "the summary records no "
                                 "provenance", fix))
    return prov


def _refuse_inside(folder, newdir) -> None:
    """NEWDIR may not be OUTDIR or inside it: the run compared with would be replaced."""
    from ..errors import InputError, Problem

    old, new = folder.resolve(), newdir.resolve()
    if new == old or old in new.parents:
        raise InputError(Problem("command line", None, "-o", f"the new folder {newdir} is the "
                                 f"run's folder {folder} or inside it",
                                 "give a folder outside OUTDIR"))


def _old_dataset(folder):
    """The old run's dataset, loaded, without a sweep run's ``run`` dimension."""
    import xarray as xr

    from ..errors import InputError, Problem
    from ..study.provenance import without_run

    path = folder / "response.nc"
    try:
        with xr.open_dataset(path) as ds:
            return without_run(ds.load())
    except (OSError, ValueError) as exc:
        raise InputError(Problem(str(path), None, "", f"cannot read the run's histories "
                                 f"({exc})", "give a folder whose response.nc vbgen wrote")) \
            from None


def _run_again(folder, prov: dict, manifest: dict, progress):
    """The run made again from the copies, by the run function the provenance names."""
    import json

    from ..errors import InputError, Problem
    from ..study.provenance import RUN_FUNCTIONS
    from ..study.results import Results

    sc = prov["scenario"]
    solver = sc.get("solver_override")
    how = prov.get("run_function", RUN_FUNCTIONS[0])
    if how not in RUN_FUNCTIONS:
        raise InputError(Problem(str(folder / "summary.json"), None, "provenance.run_function",
                                 f"the run was made by {how}, not by one of vbgen's run "
                                 "functions", "run it again as it was made (vbgen sweep "
                                 "--run-fn ...)"))
    base = folder / manifest["base_copy"]
    if manifest.get("given_as") == "file" and how == RUN_FUNCTIONS[0]:
        from ..study.simulate import simulate
        return simulate(folder / manifest["scenario"], solver=solver, progress=progress)
    mapping = json.loads((folder / manifest["scenario"]).read_text(encoding="utf-8"))
    if how == RUN_FUNCTIONS[2]:
        from ..study.casestudy import run_scenario
        res = run_scenario(mapping, base, file=str(base / "scenario.yaml"), solver=solver)
        return Results(res.dataset, res.summary, list(res.summary.get("warnings", [])))
    from ..study.simulate import simulate
    return simulate(mapping, base_dir=base, solver=solver, progress=progress)


def _mark_rerun(results, folder, prov: dict) -> None:
    """The new run's provenance says which run it repeats."""
    from ..study.provenance import set_attrs

    new = results.summary.get("provenance")
    if isinstance(new, dict):
        new["rerun_of"] = {"folder": str(folder.resolve()), "created": prov.get("created"),
                           "sweep": prov.get("sweep")}
        set_attrs(results.dataset, new)


def compare(old, new) -> dict[str, tuple[float, str]]:
    """Per variable (data variables and coordinates) of either dataset: (largest absolute
    difference, what differs: "" when comparable). NaN at the same places are equal; a
    variable in one only, or of another shape, differs (difference inf)."""
    import numpy as np

    out = {}
    names = sorted(set(old.variables) | set(new.variables))
    for name in names:
        if name not in old.variables or name not in new.variables:
            out[name] = (float("inf"), "only in the " + ("new" if name in new.variables
                                                         else "old") + " run")
            continue
        a, b = np.asarray(old[name].values), np.asarray(new[name].values)
        if a.shape != b.shape:
            out[name] = (float("inf"), f"shape {a.shape} became {b.shape}")
        elif a.dtype.kind in "fiucb" and b.dtype.kind in "fiucb":
            a, b = a.astype(float), b.astype(float)
            same_nan = np.isnan(a) == np.isnan(b)
            if not same_nan.all():
                out[name] = (float("inf"), "NaN at other places")
                continue
            d = np.abs(a - b)[~np.isnan(a)]
            out[name] = (float(d.max()) if d.size else 0.0, "")
        else:
            equal = bool(np.array_equal(a.astype(str), b.astype(str)))
            out[name] = (0.0 if equal else float("inf"), "" if equal else "labels differ")
    return out


def _report(diffs: dict, old, atol: float, rtol: float, newdir) -> bool:
    """Print the largest difference of every variable; True if all are within tolerance."""
    import numpy as np

    bad = []
    for name, (d, why) in diffs.items():
        scale = 0.0
        if name in old.variables and old[name].dtype.kind in "fiu" and old[name].size:
            scale = float(np.nanmax(np.abs(old[name].values), initial=0.0))
        ok = d <= atol + rtol * scale
        print(f"  {name:<32} max |new - old| = {d:.3g}" + (f" ({why})" if why else "")
              + ("" if ok else "   DIFFERS"))
        if not ok:
            bad.append(name)
    if bad:
        print(f"vbgen rerun: wrote {newdir}; {len(bad)} of {len(diffs)} variables differ "
              f"({', '.join(bad[:5])}{', ...' if len(bad) > 5 else ''})")
    else:
        print(f"vbgen rerun: wrote {newdir}; the results equal the old ones "
              f"({len(diffs)} variables, atol {atol:g}, rtol {rtol:g})")
    return not bad
