"""A run folder's recorded displacement field read back, with the bridge file it belongs to.

For ``vbgen export-vtk RUNDIR`` (docs/vtk-export.md): :func:`read_field` takes
``field_displacement`` and ``field_rotation`` from RUNDIR/response.nc (written by
:mod:`vbgen.study.field_record`); :func:`bridge_file_of_run` finds the run's bridge file;
:func:`check_same_nodes` refuses a bridge file whose nodes are not the run's (a file edited
since the run, or another bridge).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ..errors import InputError, Problem

__all__ = ["read_field", "bridge_file_of_run", "check_same_nodes"]

_FIX_FIELD = ("add outputs: {field: {every: 0.05}} (seconds; or every_steps: N) to the scenario "
              "and run vbgen simulate again (docs/vtk-export.md)")


def _scenario_of(rundir: Path) -> str | None:
    """The scenario path summary.json records (None if it has none)."""
    try:
        summary = json.loads((rundir / "summary.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    sc = summary.get("scenario") if isinstance(summary, dict) else None
    return sc if isinstance(sc, str) and sc and not sc.startswith("<") else None


def read_field(rundir) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str], np.ndarray, dict]:
    """(field_time (nt,), displacement (nt, n, 3) m, rotation (nt, n, 3) rad, node ids, node
    coordinates (n, 3), the displacement's attributes) of the run in ``rundir``.

    An InputError if the folder holds no response.nc, or a run that recorded no field: it
    then names the bridge outputs the run has (histories at a few points, not a shape).
    """
    import xarray as xr

    rundir = Path(rundir)
    path = rundir / "response.nc"
    if not path.is_file():
        raise InputError(Problem(str(rundir), None, "RUNDIR", "the folder holds no response.nc: "
                                 "it is not the output of vbgen simulate",
                                 "give a folder written by vbgen simulate -o, or a bridge YAML file"))
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        if "field_displacement" not in ds or "field_rotation" not in ds:
            # translations and rotations may be apart (docs/netcdf.md): name both
            outs = [str(v) for c in ("bridge_output", "bridge_rotation_output") if c in ds.coords
                    for v in ds[c].values]
            have = (f"only the histories of {len(outs)} bridge output(s) ({', '.join(outs[:8])}"
                    f"{', …' if len(outs) > 8 else ''}), not the displaced shape" if outs else
                    "no bridge displacement at all")
            scen = _scenario_of(rundir)
            raise InputError(Problem(str(path), None, "field_displacement",
                                     f"the run recorded no displacement field: it holds {have}",
                                     _FIX_FIELD + (f"; the scenario was {scen}" if scen else "")))
        disp = np.asarray(ds["field_displacement"].transpose("field_time", "node", "component").values, float)
        rot = np.asarray(ds["field_rotation"].transpose("field_time", "node", "component").values, float)
        times = np.asarray(ds["field_time"].values, float)
        nodes = [str(v) for v in ds["node"].values]
        xyz = (np.asarray(ds["node_coordinates"].transpose("node", "component").values, float)
               if "node_coordinates" in ds else None)
        attrs = dict(ds["field_displacement"].attrs)
    return times, disp, rot, nodes, xyz, attrs


def _copied_bridge(rundir: Path) -> Path | None:
    """The copy of the run's bridge file in RUNDIR/inputs (the run's provenance), if any."""
    from .provenance import INPUTS, MANIFEST

    try:
        manifest = json.loads((rundir / INPUTS / MANIFEST).read_text(encoding="utf-8"))
        files = list(manifest["files"])
    except (OSError, ValueError, KeyError, TypeError):
        return None
    for f in files:
        if isinstance(f, dict) and f.get("role") == "bridge" and isinstance(f.get("copy"), str):
            path = rundir / f["copy"]
            if ".." not in Path(f["copy"]).parts and path.is_file():
                return path
    return None


def _scenario_bridge(rundir: Path) -> Path | None:
    """The bridge file named by the scenario summary.json records (relative to the scenario
    file's folder, the scenario taken as given or relative to RUNDIR's parent)."""
    from ..yamlio import load_yaml

    scen = _scenario_of(rundir)
    if scen is None:
        return None
    for cand in (Path(scen), rundir.parent / scen):
        if cand.is_file():
            try:
                b = load_yaml(cand).value.get("bridge")
            except (InputError, OSError, AttributeError):   # unreadable: not found this way
                return None
            path = cand.resolve().parent / str(b) if isinstance(b, str) else None
            return path if path is not None and path.is_file() else None
    return None


def bridge_file_of_run(rundir, attrs: dict, given: str | None) -> Path:
    """The bridge file of the run in ``rundir``: ``given`` (--bridge) if set; else the copy in
    RUNDIR/inputs; else the file response.nc names (``bridge_file``); else the scenario's
    ``bridge:`` (from summary.json). An InputError if none is found."""
    rundir = Path(rundir)
    if given is not None:
        if not Path(given).is_file():
            raise InputError(Problem("command line", None, "--bridge", f"no bridge file {given!r}",
                                     "give the bridge YAML file the run used"))
        return Path(given)
    named = attrs.get("bridge_file")
    for cand in (_copied_bridge(rundir), Path(named) if isinstance(named, str) and named else None,
                 _scenario_bridge(rundir)):
        if cand is not None and cand.is_file():
            return cand
    raise InputError(Problem(str(rundir), None, "bridge", "the run's bridge file was not found "
                             f"(not copied into {rundir / 'inputs'}, not at {named!r}, not "
                             "named by the scenario in summary.json)",
                             "give it with --bridge BRIDGE.yaml"))


def check_same_nodes(model, node_ids: list[str], xyz, bridge_path, rundir) -> None:
    """An InputError unless ``model`` has the run's nodes, in its order, at its coordinates
    (within 1e-9 of the largest coordinate)."""
    ids = [str(i) for i in model.nodes.ids]
    why = None
    if ids != list(node_ids):
        why = f"it has {len(ids)} nodes, the run {len(node_ids)}" if len(ids) != len(node_ids) else \
            "its node ids differ from the run's"
    elif xyz is not None:
        scale = max(float(np.abs(xyz).max()) if xyz.size else 0.0, 1.0)
        err = np.abs(np.asarray(model.nodes.xyz, float) - xyz).max() if xyz.size else 0.0
        if err > 1e-9 * scale:
            row = int(np.argmax(np.abs(np.asarray(model.nodes.xyz, float) - xyz).max(axis=1)))
            why = f"node {ids[row]} is {err:.3g} m from where it was in the run"
    if why is not None:
        raise InputError(Problem(str(bridge_path), None, "nodes",
                                 f"this bridge file is not the one the run in {rundir} used: {why}",
                                 "give the bridge file the run used with --bridge (its copy is "
                                 "in RUNDIR/inputs when the run recorded its inputs)"))
