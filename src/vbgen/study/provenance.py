"""Provenance of a run: what produced it, and the copies of its inputs that reproduce it.

Every result records (docs/provenance.md):

* the versions of vbgen, numpy, scipy, numba, sympy and xarray, the Python and the platform;
* the seeds used: the roughness ``seed`` (its two phase streams are spawned from it, left and
  right track) and the fixed seed of the Lanczos start vector of the time-step bound;
* every input file the scenario load read (:attr:`vbgen.study.scenario.Scenario.inputs`), with
  its SHA-256 and size, and where its copy goes in the output folder (``inputs/...``);
* the scenario as read (a mapping, aliases expanded, paths as written) and what vbgen chose for
  it (dt, steps, end time, integrator, solver).

:func:`record` puts it into a run's summary (key ``provenance``) and dataset (attribute
``vbgen_provenance``, JSON text, with the versions as short attributes beside it).
:func:`copy_inputs` copies the input files into ``OUTDIR/inputs/`` (keeping their layout
relative to each other, so the scenario's relative paths still hold) with a manifest, so that
``vbgen rerun OUTDIR`` (:mod:`vbgen.commands.rerun`) needs nothing outside the folder.
:func:`label_run` gives a sweep run's dataset its ``run`` dimension.
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
import time
from pathlib import Path
from typing import Any

#: Packages whose versions every result records.
PACKAGES = ("vbgen", "numpy", "scipy", "numba", "sympy", "xarray")
#: Version of the provenance record's layout (bumped when a key changes meaning).
FORMAT = 1
#: The folder of a run's output that holds the copies of its inputs, and their manifest.
INPUTS = "inputs"
MANIFEST = "manifest.json"
#: Name of the copy of a scenario given as a mapping (no file of its own), in the copied
#: scenario folder.
MAPPING_COPY = "scenario.resolved.json"
#: The dataset's attribute holding the provenance (JSON text).
ATTR = "vbgen_provenance"
#: vbgen's run functions a rerun may call, by the name the provenance records.
RUN_FUNCTIONS = ("vbgen.study.simulate:simulate", "vbgen.study.sweep:simulate_run",
                 "vbgen.study.casestudy:case_run")


def versions() -> dict[str, str]:
    """Installed version of each of :data:`PACKAGES` ("not installed" when missing)."""
    from importlib import metadata

    out = {}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def sha256_file(path: str | Path) -> tuple[str, int]:
    """(SHA-256 hex digest, size in bytes) of a file, read in blocks (a bridge can be big)."""
    h = hashlib.sha256()
    size = 0
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
            size += len(block)
    return h.hexdigest(), size


def _layout(paths: list[str]) -> str:
    """The folder all ``paths`` are under: their copies keep their paths relative to it."""
    folders = [os.path.dirname(p) for p in paths]
    return os.path.commonpath(folders) if folders else os.getcwd()


def _copy_name(path: str, top: str) -> str:
    """Where the copy of ``path`` goes in the output folder (POSIX separators)."""
    return "/".join((INPUTS,) + Path(os.path.relpath(path, top)).parts)


def seeds(sc) -> dict[str, Any]:
    """The seeds a run used: the roughness seed (None for a smooth road) and the fixed seed of
    the Lanczos start vector (:mod:`vbgen.solve.spectrum`)."""
    from ..solve.spectrum import _SEED

    spec = getattr(sc.roughness, "spec", None)
    rough = None
    if spec is not None and spec.psd != "smooth" and "roughness" in sc.inputs.get("mapping", {}):
        rough = int(spec.seed)
    return {"roughness": rough,
            "roughness_streams": "numpy.random.SeedSequence(roughness).spawn(2): left, right",
            "lanczos_start": _SEED}


def _modules(sc) -> list[dict]:
    """Each vehicle's generated module: its name and the SHA-256 of its file (imported by name,
    not copied: docs/provenance.md)."""
    out = []
    for veh in sc.vehicles:
        module = veh.module
        name = getattr(module, "__name__", type(module).__name__)
        entry = {"vehicle": veh.name, "module": name}
        file = getattr(module, "__file__", None)
        if file and os.path.isfile(file):
            entry["sha256"] = sha256_file(file)[0]
        out.append(entry)
    return out


def collect(sc, *, solver: str | None = None, run_function: str = RUN_FUNCTIONS[0]) -> dict:
    """The provenance of a run of the loaded scenario ``sc`` (JSON-able).

    ``solver``: the override the run was given (None: the scenario's); ``run_function``: one of
    :data:`RUN_FUNCTIONS`, the function a rerun calls.
    """
    inputs = sc.inputs or {}
    files = list(inputs.get("files") or [])
    base = inputs.get("base_dir") or os.getcwd()
    top = _layout([p for _, p in files] + [os.path.join(base, MAPPING_COPY)])
    listed = []
    for role, path in files:
        digest, size = sha256_file(path)
        listed.append({"role": role, "path": os.path.relpath(path, base), "resolved": path,
                       "sha256": digest, "size": size, "copy": _copy_name(path, top)})
    scenario_file = next((f for f in listed if f["role"] == "scenario"), None)
    integ = sc.integrator
    return {
        "format": FORMAT,
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "versions": versions(),
        "python": f"{platform.python_version()} ({platform.python_implementation()})",
        "platform": platform.platform(),
        "machine": platform.machine(),
        "seeds": seeds(sc),
        "run_function": run_function,
        "inputs": listed,
        "scenario": {
            "file": scenario_file["copy"] if scenario_file else None,
            "given_as": "file" if scenario_file else "mapping",
            "base_dir": base,
            "base_copy": _copy_name(os.path.join(base, MAPPING_COPY), top).rsplit("/", 1)[0],
            "solver_override": solver,
            "mapping": _jsonable(inputs.get("mapping") or {}),
        },
        "resolved": {"method": sc.method, "integrator": _jsonable(dict(integ.params)),
                     "dt": float(integ.dt), "n_steps": int(sc.n_steps), "t_end": float(sc.t_end),
                     "solver": sc.solver, "solver_options": _jsonable(dict(sc.solver_options)),
                     "static_run": bool(sc.static_run)},
        "modules": _modules(sc),
    }


def _jsonable(x: Any) -> Any:
    """Plain JSON values that keep every value: non-finite floats as text ("inf", "nan")
    (:func:`vbgen.study.jsonable.plain_json`)."""
    from .jsonable import plain_json
    return plain_json(x, nonfinite_as_text=True)


def record(prov: dict, summary: dict, dataset) -> None:
    """Put ``prov`` into a run's ``summary`` (key ``provenance``) and ``dataset`` (attribute
    :data:`ATTR`, JSON text, and ``<package>_version`` for each package)."""
    summary["provenance"] = prov
    if dataset is not None:
        set_attrs(dataset, prov)


def set_attrs(dataset, prov: dict) -> None:
    """The provenance attributes of a dataset (in place)."""
    dataset.attrs[ATTR] = json.dumps(prov, sort_keys=True, allow_nan=False)
    for name, version in prov.get("versions", {}).items():
        dataset.attrs[f"{name}_version"] = version


def from_attrs(dataset) -> dict | None:
    """The provenance a dataset's attribute holds (None without one)."""
    text = dataset.attrs.get(ATTR)
    return json.loads(text) if isinstance(text, str) else None


# ----------------------------------------------------------------------------------------------
# copies of the inputs
# ----------------------------------------------------------------------------------------------
def copy_inputs(prov: dict | None, out: Path) -> list[Path]:
    """Copy the input files ``prov`` lists into ``out/inputs/`` and write the manifest; returns
    the paths written. A scenario given as a mapping is written there as JSON
    (:data:`MAPPING_COPY`). Each copy is hashed as it is read: a file that changed since the
    run read it is refused (VbgenError naming it), as its copy would not be what ran.
    """
    from ..atomic import write_atomic
    from ..errors import VbgenError

    if not prov or "inputs" not in prov:
        return []
    out = Path(out)
    written, manifest = [], []
    for f in prov["inputs"]:
        data = Path(f["resolved"]).read_bytes()
        digest = hashlib.sha256(data).hexdigest()
        if digest != f["sha256"]:
            raise VbgenError(f"the input file {f['resolved']} changed while the run was "
                             "made (its SHA-256 is not the one the run read); run it again")
        write_atomic(out / f["copy"], data)
        written.append(out / f["copy"])
        manifest.append({k: f[k] for k in ("role", "path", "copy", "sha256", "size")})
    sc = prov["scenario"]
    if sc["given_as"] == "mapping":
        text = json.dumps(sc["mapping"], indent=2, sort_keys=True, allow_nan=False) + "\n"
        name = f"{sc['base_copy']}/{MAPPING_COPY}"
        write_atomic(out / name, text)
        written.append(out / name)
        manifest.append({"role": "scenario", "path": None, "copy": name,
                         "sha256": hashlib.sha256(text.encode()).hexdigest(),
                         "size": len(text.encode())})
    head = {"format": FORMAT, "scenario": sc["file"] or f"{sc['base_copy']}/{MAPPING_COPY}",
            "given_as": sc["given_as"], "base_copy": sc["base_copy"], "files": manifest}
    write_atomic(out / INPUTS / MANIFEST, json.dumps(head, indent=2) + "\n")
    written.append(out / INPUTS / MANIFEST)
    return written


def checked_inputs(folder: Path, prov: dict) -> dict:
    """The manifest of ``folder/inputs``, every copy checked against the SHA-256 the
    provenance (and the manifest) record; an InputError names each copy that is missing or
    changed."""
    from ..errors import InputError, Problem

    folder = Path(folder)
    mpath = folder / INPUTS / MANIFEST
    fix = ("put back the copy the run wrote (or run vbgen simulate again on the original "
           "inputs: a rerun reproduces only the inputs it recorded)")
    try:
        manifest = json.loads(mpath.read_text(encoding="utf-8"))
        files = list(manifest["files"])
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise InputError(Problem(str(mpath), None, "inputs", f"no readable manifest of the "
                                 f"copied inputs ({exc})", fix)) from None
    recorded = {f["copy"]: f["sha256"] for f in prov.get("inputs", [])}
    problems = []
    for f in files:
        copy = str(f.get("copy", ""))
        want = recorded.get(copy, f.get("sha256"))
        path = folder / copy
        if Path(copy).is_absolute() or ".." in Path(copy).parts:
            problems.append(Problem(str(mpath), None, "files", f"the copy {copy!r} is not "
                                    "inside the folder", fix))
        elif not path.is_file():
            problems.append(Problem(str(path), None, f.get("role", ""), "the copied input is "
                                    "missing", fix))
        elif sha256_file(path)[0] != want or f.get("sha256") != want:
            problems.append(Problem(str(path), None, f.get("role", ""),
                                    f"the copied input changed since the run (its SHA-256 is "
                                    f"not the recorded {want})", fix))
    missing = sorted(set(recorded) - {f.get("copy") for f in files})
    problems += [Problem(str(folder / c), None, "inputs", "the manifest does not list this "
                         "input the run read", fix) for c in missing]
    if problems:
        raise InputError(problems)
    return manifest


# ----------------------------------------------------------------------------------------------
# sweep runs
# ----------------------------------------------------------------------------------------------
def axis_coordinate_name(label: str, taken) -> str:
    """The coordinate name of a sweep axis: its label (``speed_kmh``,
    ``vehicles[0].parameters.kv``), "/" replaced (HDF5 names cannot hold it), prefixed
    ``axis_`` when the dataset already has a variable of that name."""
    name = str(label).replace("/", "_")
    return f"axis_{name}" if name in taken or name == "run" else name


def _coord_value(value: Any):
    """An axis value as a one-element NetCDF coordinate: an int32 (NetCDF3 holds no 64-bit
    integers, and a sweep writes NetCDF3 when it can: :func:`vbgen.study.sweep.dataset_bytes`),
    a float, or a text (JSON for a list or mapping)."""
    import numpy as np

    if isinstance(value, (bool, int)) and -2**31 <= int(value) < 2**31:
        return np.array([int(value)], dtype=np.int32)
    if isinstance(value, (int, float)):
        return np.array([float(value)])
    if isinstance(value, str):
        return np.array([value])
    return np.array([json.dumps(_jsonable(value), sort_keys=True)])


def label_run(dataset, run_id: str, inputs: dict, index: int | None = None):
    """``dataset`` with a length-1 ``run`` dimension on every data variable, its coordinate
    the run id, and each axis value as a coordinate along ``run`` (``speed_kmh(run)``), so
    ``xarray.open_mfdataset`` over a sweep's runs gives a labelled ``run`` dimension."""
    ds = dataset.expand_dims(run=[str(run_id)])
    ds["run"].attrs["long_name"] = "sweep run id (runs/<id>/)"
    taken = set(ds.variables)
    coords = {}
    for label, value in inputs.items():
        name = axis_coordinate_name(label, taken)
        coords[name] = ("run", _coord_value(value), {"long_name": f"sweep axis {label}"})
    if index is not None:
        coords[axis_coordinate_name("run_index", taken)] = (
            "run", _coord_value(int(index)), {"long_name": "position of the run in the sweep"})
    ds = ds.assign_coords(coords)
    ds.attrs.update(dataset.attrs)
    # the run coordinates arrive after the dataset's CF pass: give them theirs (no _FillValue)
    from .netcdf import cf_variables
    return cf_variables(ds)


def without_run(dataset):
    """A run's dataset without the ``run`` dimension :func:`label_run` gave it (unchanged if
    it has none)."""
    if "run" not in dataset.dims:
        return dataset
    return dataset.isel(run=0, drop=True)


def sweep_info(file: str | None, run_id: str, index: int, inputs: dict, *,
               base_file: str | None = None) -> dict:
    """The sweep part of a run's provenance: the sweep file and the base scenario file it
    names, each with its SHA-256 and size (the run itself reads the expanded scenario, a
    mapping), the run's id, position and axis values."""
    info: dict[str, Any] = {"file": file, "run_id": run_id, "index": int(index),
                            "inputs": _jsonable(inputs), "base_file": base_file}
    for key, path in (("", file), ("base_file_", base_file)):
        if path and os.path.isfile(path):
            info[f"{key}sha256"], info[f"{key}size"] = sha256_file(path)
    return info
