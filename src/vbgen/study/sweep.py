"""Parameter sweeps of vbgen runs on Dask distributed (``vbgen sweep``), and their statistics.

Stages, one function each:

1. :func:`load_sweep`: SWEEP.yaml → :class:`SweepSpec` (base scenario + axes), every problem of
   the file collected and raised together (file, line, key, fix).
2. :func:`expand`: spec → list of :class:`RunSpec` (product of the axes, zipped groups varying
   together), each with its resolved scenario and its run id (a hash of the resolved scenario
   and of the bytes of every file it names, :func:`run_id`).
   :func:`check_runs`: the scenarios of a covering set of runs (every axis value once,
   :func:`covering_runs`) through the scenario loader, and the comfort points, before any run.
3. :func:`run_sweep`: runs the runs not yet complete in OUTDIR on a Dask cluster (a
   LocalCluster it starts — processes, one thread each — or an existing scheduler), stores each
   run as it finishes (``runs/<id>/response.nc``, ``summary.json``, then ``run.json`` last, all
   atomic: ``run.json`` marks a complete run, so an interrupted sweep resumes where it stopped),
   retries failed runs and runs whose worker died, and reports every run that still fails.
4. :func:`write_tables`, :func:`sweep_statistics`, :func:`write_plots`: the combined table
   ``runs.csv`` (one row per run: inputs, status, summary maxima, impact factors, contact-force
   extremes, lift-off counts, comfort), ``errors.json``, ``statistics.json`` (DAF distribution
   per output point, maximum responses against speed, contact-force envelopes), CSVs and PNGs.

The run function is injectable: ``run_fn(scenario_dict, base_dir) -> Results-like`` with
``.summary`` (dict, docs/architecture.md) and ``.dataset`` (xarray.Dataset or None); the
default :func:`simulate_run` calls ``vbgen.simulate``. What a sweep reads from a run's dataset
is listed in docs/architecture.md ("Dataset variables read by sweeps and ride comfort").
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import re
import sys
import time
import traceback
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator

from ..atomic import write_atomic
from ..errors import InputError, Problem, ProblemCollector, VbgenError
from ..outdir import check, open_resumable, staged
from ..validate import is_number, number, unknown_keys
from ..yamlio import Node, load_yaml
# comfort points are read the same way in a sweep and in a scenario (vbgen.study.comfort)
from .comfort import COMFORT_KEYS, ComfortPoint, parse_comfort  # noqa: F401

#: Top-level keys of a sweep file.
SWEEP_KEYS = ("description", "scenario", "base_dir", "axes", "zip", "retries", "comfort")
#: Shortcut axes and the scenario field each one sets (docs/sweeps.md). ``speeds`` is in m/s
#: and removes a vehicle's ``speed_kmh``; ``speeds_kmh`` the other way round.
SHORTCUTS = {
    "seeds": ("seed", "roughness.seed"),
    "speeds": ("speed", "vehicles[*].speed"),
    "speeds_kmh": ("speed_kmh", "vehicles[*].speed_kmh"),
}
#: Name of the combined table. CSV, not Parquet: it needs no optional dependency and opens
#: anywhere; pandas.read_csv(OUTDIR / "runs.csv") reads it back.
TABLE_NAME = "runs.csv"
DEFAULT_RETRIES = 2
#: The most retries of a failed run (a run that fails ten times fails for a reason).
MAX_RETRIES = 10

RunFn = Callable[[dict, str], Any]


# ----------------------------------------------------------------------------------------------
# field paths: "vehicles[0].parameters.k_tyre", "vehicles[*].speed"
# ----------------------------------------------------------------------------------------------
_SEGMENT = re.compile(r"([A-Za-z_][A-Za-z0-9_\-]*)((?:\[(?:\d+|\*)\])*)")
_INDEX = re.compile(r"\[(\d+|\*)\]")

Token = str | int  # a key, an index, or "*" (every element)


def parse_path(text: str) -> tuple[Token, ...]:
    """``"vehicles[0].parameters.k_tyre"`` → ``("vehicles", 0, "parameters", "k_tyre")``.

    ``[*]`` stands for every element of a list. Raises ValueError on bad syntax.
    """
    tokens: list[Token] = []
    for part in text.split("."):
        m = _SEGMENT.fullmatch(part)
        if not m:
            raise ValueError(f"bad field path {text!r} (near {part!r})")
        tokens.append(m.group(1))
        for idx in _INDEX.findall(m.group(2)):
            tokens.append("*" if idx == "*" else int(idx))
    return tuple(tokens)


def format_path(tokens: tuple[Token, ...]) -> str:
    """Inverse of :func:`parse_path` for concrete paths."""
    out = ""
    for tok in tokens:
        if isinstance(tok, int) or tok == "*":
            out += f"[{tok}]"
        else:
            out += f".{tok}" if out else tok
    return out


def _expand_path(doc: Any, tokens: tuple[Token, ...], *, may_be_new: int = 0
                 ) -> tuple[list[tuple[Token, ...]], str | None]:
    """Concrete paths matched by ``tokens`` in ``doc``, or an explanation of the first miss.

    Every token must exist, except the last ``may_be_new`` keys (a vehicle's
    ``parameters.NAME``: an override that the base scenario does not give yet); where those
    exist they must be mappings.
    """
    strict = len(tokens) - may_be_new
    paths: list[tuple[Token, ...]] = [()]
    nodes: list[Any] = [doc]
    for depth, tok in enumerate(tokens):
        next_paths, next_nodes = [], []
        for path, node in zip(paths, nodes):
            where = format_path(path) or "the scenario"
            if depth >= strict:
                if node is not None and not isinstance(node, dict):
                    return [], f"{where} is not a mapping"
                next_paths.append(path + (tok,))
                next_nodes.append(None if node is None else node.get(tok))
            elif tok == "*":
                if not isinstance(node, list) or not node:
                    return [], f"{where} is not a non-empty list"
                next_paths += [path + (i,) for i in range(len(node))]
                next_nodes += list(node)
            elif isinstance(tok, int):
                if not isinstance(node, list):
                    return [], f"{where} is not a list"
                if tok >= len(node):
                    return [], f"{where} has {len(node)} element(s), no index {tok}"
                next_paths.append(path + (tok,))
                next_nodes.append(node[tok])
            else:
                if not isinstance(node, dict):
                    return [], f"{where} is not a mapping"
                if tok not in node:
                    keys = ", ".join(map(str, node)) or "none"
                    return [], f"{where} has no key {tok!r} (its keys: {keys})"
                next_paths.append(path + (tok,))
                next_nodes.append(node[tok])
        paths, nodes = next_paths, next_nodes
    return paths, None


def set_path(doc: Any, path: tuple[Token, ...], value: Any) -> None:
    """Set ``doc[path] = value`` in place, creating a missing final mapping level."""
    node = doc
    for tok in path[:-1]:
        if isinstance(node, dict) and node.get(tok) is None:
            node[tok] = {}
        node = node[tok]
    node[path[-1]] = value


def _plain(value: Any) -> Any:
    """Built-in types only (ruamel scalars are subclasses; keep hashing and pickling plain)."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, bool) or value is None:
        return value if value is None else bool(value)
    if isinstance(value, int):
        return int(value)
    if isinstance(value, float):
        return float(value)
    if isinstance(value, str):
        return str(value)
    return value


# ----------------------------------------------------------------------------------------------
# the sweep file
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Axis:
    """One axis: its label (table column), the concrete scenario paths it sets, its values."""

    key: str                       # as written under ``axes:``
    label: str                     # column name: "seed", "speed", or the path
    paths: tuple[tuple[Token, ...], ...]
    values: tuple[Any, ...]
    remove: tuple[tuple[Token, ...], ...] = ()   # paths deleted when set (speed vs speed_kmh)


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep: base scenario, its folder, axes, zip groups, retries, comfort points."""

    file: str
    base: dict
    base_dir: str
    axes: tuple[Axis, ...]
    groups: tuple[tuple[int, ...], ...]   # indices into axes; each group varies together
    retries: int = DEFAULT_RETRIES
    comfort: tuple[ComfortPoint, ...] = ()
    description: str = ""
    #: the base scenario's file when ``scenario:`` names one (None: inline)
    base_file: str | None = None
    #: lines of the sweep file, for messages: "scenario", "axes", "axes.<key>", "comfort[i]"
    lines: dict = field(default_factory=dict, compare=False)


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: its position, its axis values, the resolved scenario and its id."""

    index: int
    inputs: dict
    scenario: dict
    run_id: str


def _too_many(runs: float, node: Node, problems: ProblemCollector, what: str = "") -> bool:
    """True (and a problem) if ``runs`` is beyond the sweep-size limit of
    :mod:`vbgen.limits`; checked before any list of that size is made."""
    from .. import limits
    problem = limits.exceeded("runs", runs, file=node.file, line=node.line, key=node.path,
                              what=what or "values of one axis")
    if problem is not None:
        problems.extend([problem])
    return problem is not None


def _axis_values(node: Node, problems: ProblemCollector) -> list[Any] | None:
    """The values of one axis: a list, {start, stop, num} or {start, count[, step]}."""
    if node.is_list():
        values = [_plain(v) for v in node.value]
        if not values:
            problems.add(node.line, node.path, "the axis is empty",
                         "give at least one value, e.g. [10, 20, 30]")
            return None
        return values
    if node.is_map():
        spec = _plain(node.value)
        keys = set(spec)
        numeric = all(is_number(v) for v in spec.values())
        if not numeric:
            problems.add(node.line, node.path, "range values must be numbers",
                         "write e.g. {start: 10, stop: 30, num: 5}")
            return None
        if keys == {"start", "stop", "num"}:
            num = spec["num"]
            if not (isinstance(num, int) and num >= 1):
                problems.add(node.line, node.path, f"num must be an integer >= 1 (got {num})",
                             "give the number of values, e.g. num: 5")
                return None
            if _too_many(num, node, problems):
                return None
            if num == 1:
                return [spec["start"]]
            step = (spec["stop"] - spec["start"]) / (num - 1)
            return [spec["start"] + i * step for i in range(num)]
        if keys in ({"start", "count"}, {"start", "count", "step"}):
            count = spec["count"]
            if not (isinstance(count, int) and count >= 1):
                problems.add(node.line, node.path, f"count must be an integer >= 1 (got {count})",
                             "give the number of values, e.g. count: 10")
                return None
            if _too_many(count, node, problems):
                return None
            step = spec.get("step", 1)
            return [spec["start"] + i * step for i in range(count)]
        problems.add(node.line, node.path, f"unknown range form with keys {sorted(keys)}",
                     "use a list, {start, stop, num} or {start, count[, step]}")
        return None
    problems.add(node.line, node.path, "an axis must be a list of values or a range",
                 "write e.g. [10, 20, 30] or {start: 10, stop: 30, num: 3}")
    return None


def _vehicle_parameter_names(vehicle: Any, base_dir: Path) -> set[str] | None:
    """Parameter names declared by a scenario vehicle's YAML file, if that file can be found."""
    if not isinstance(vehicle, dict):
        return None
    for value in vehicle.values():
        if isinstance(value, str) and value.endswith((".yaml", ".yml")):
            path = (base_dir / value)
            if path.is_file():
                try:
                    node = load_yaml(path)
                except InputError:
                    return None
                params = node.get("parameters")
                if params is not None and params.is_map():
                    return set(params.keys())
    return None


def _check_parameter_axis(tokens, paths, base, base_dir, node, problems) -> None:
    """A ``vehicles[i].parameters.NAME`` axis: NAME must be a parameter of that vehicle."""
    if not (len(tokens) >= 4 and tokens[0] == "vehicles" and tokens[-2] == "parameters"):
        return
    for path in paths:
        names = _vehicle_parameter_names(base["vehicles"][path[1]], Path(base_dir))
        if names is not None and path[-1] not in names:
            problems.add(node.line, node.path,
                         f"{format_path(path[:2])} has no parameter {path[-1]!r} "
                         f"(its vehicle file declares: {', '.join(sorted(names)) or 'none'})",
                         "use one of the vehicle's parameter names")


def _parse_axis(key: str, node: Node, base: dict, base_dir: str,
                problems: ProblemCollector) -> Axis | None:
    values = _axis_values(node, problems)
    if key in SHORTCUTS:
        label = SHORTCUTS[key][0]
        if key == "seeds":
            if not isinstance(base.get("roughness"), dict):
                problems.add(node.line, node.path,
                             "the base scenario has no roughness block for a seeds axis to vary",
                             "add a roughness: block to the scenario, or remove the seeds axis")
                return None
            if values and not all(isinstance(v, int) and not isinstance(v, bool) and v >= 0
                                  for v in values):
                problems.add(node.line, node.path, "seeds must be integers >= 0",
                             "write e.g. seeds: [1, 2, 3] or seeds: {start: 1, count: 10}")
                return None
            paths = [("roughness", "seed")]
            remove: list = []
        else:
            vehicles = base.get("vehicles")
            if not isinstance(vehicles, list) or not vehicles or \
                    not all(isinstance(v, dict) for v in vehicles):
                problems.add(node.line, node.path,
                             f"the base scenario has no vehicles list for a {key} axis to vary",
                             "add vehicles: to the scenario, or remove the axis")
                return None
            if values and not all(is_number(v) and v > 0 for v in values):
                problems.add(node.line, node.path, f"{key} must be positive numbers",
                             "write e.g. speeds: [10.0, 20.0] (m/s) or speeds_kmh: [40, 60, 80]")
                return None
            paths = [("vehicles", i, label) for i in range(len(vehicles))]
            other = "speed_kmh" if label == "speed" else "speed"
            remove = [("vehicles", i, other) for i in range(len(vehicles)) if other in vehicles[i]]
        if values is None:
            return None
        return Axis(key, label, tuple(paths), tuple(values), tuple(remove))
    try:
        tokens = parse_path(key)
    except ValueError as exc:
        problems.add(node.line, node.path, str(exc),
                     "write a field path like vehicles[0].parameters.k_tyre or bridge_damping, "
                     "or one of the shortcuts " + ", ".join(SHORTCUTS))
        return None
    is_parameter = (len(tokens) >= 4 and tokens[0] == "vehicles" and tokens[-2] == "parameters"
                    and isinstance(tokens[-1], str))
    paths, miss = _expand_path(base, tokens, may_be_new=2 if is_parameter else 0)
    if miss:
        problems.add(node.line, node.path,
                     f"the axis names a field that is not in the base scenario: {miss}",
                     "give the path of an existing scenario field (docs/sweeps.md)")
        return None
    _check_parameter_axis(tokens, paths, base, base_dir, node, problems)
    if values is None:
        return None
    return Axis(key, key, tuple(paths), tuple(values))


def _parse_comfort(node: Node, problems: ProblemCollector) -> list[ComfortPoint]:
    """The sweep's ``comfort:`` points (:func:`vbgen.study.comfort.parse_comfort`; a point
    without ``axis`` is vertical)."""
    return parse_comfort(node, problems.problems, default_axis="z")


def load_sweep(path: str | Path, extra_keys: tuple[str, ...] = ()) -> SweepSpec:
    """Read and validate a sweep file; every problem is raised together as one InputError.
    ``extra_keys``: top-level keys a caller reads itself (the case study's ``also:``)."""
    path = Path(path)
    root = load_yaml(path)
    problems = ProblemCollector(str(path))
    if not root.is_map():
        problems.add(1, "", "a sweep file must be a mapping",
                     "give scenario: and axes: at the top level")
        problems.raise_if_any()
    unknown_keys(root, SWEEP_KEYS + tuple(extra_keys), problems.problems, "the sweep file")
    base, base_dir = _base_scenario(root, path, problems)
    retries = number(root, "retries", problems.problems, nonneg=True, integer=True,
                     default=DEFAULT_RETRIES, fix="write e.g. retries: 2")
    if retries > MAX_RETRIES:
        problems.add(root.key_line("retries"), "retries", f"retries: {retries} is more than a "
                     f"failing run is worth (at most {MAX_RETRIES})", "write e.g. retries: 2")
        retries = DEFAULT_RETRIES
    desc = root.get("description")
    if desc is not None and not isinstance(desc.value, (str, type(None))):
        problems.add(desc.line, "description", f"'description' must be a text, got "
                     f"{type(desc.value).__name__}", "write description: \"what it is for\"")
    description = str(desc.value or "") if desc is not None else ""
    axes = _parse_axes(root, base, base_dir, problems)
    groups = _zip_groups(root, axes, problems)
    if not problems:
        n_runs = math.prod(len(axes[g[0]].values) for g in groups if g)
        _too_many(n_runs, root.get("axes") or root, problems,
                  what="the product of the axes' lengths")
    comfort: list[ComfortPoint] = []
    cn = root.get("comfort")
    if cn is not None:
        comfort = _parse_comfort(cn, problems)

    problems.raise_if_any()
    assert base is not None
    scen = root.get("scenario")
    base_file = str(path.parent / scen.value) if isinstance(scen.value, str) else None
    return SweepSpec(str(path), base, str(Path(base_dir).resolve()), tuple(axes), tuple(groups),
                     retries, tuple(comfort), description, base_file, _sweep_lines(root))


def _sweep_lines(root: Node) -> dict[str, int | None]:
    """Lines of the sweep file's ``scenario``, ``axes``, each axis and each comfort point, for
    the messages of :func:`check_runs`."""
    lines: dict[str, int | None] = {key: root.key_line(key) for key in ("scenario", "axes")}
    an, cn = root.get("axes"), root.get("comfort")
    for key, node in (an.items() if an is not None else ()):
        lines[f"axes.{key}"] = node.line
    for i, item in enumerate(cn.elements() if cn is not None else ()):
        lines[f"comfort[{i}]"] = item.line
    return lines


def _base_scenario(root: Node, path: Path, problems: ProblemCollector
                   ) -> tuple[dict | None, Path]:
    """``scenario:`` (a file, relative to the sweep file, or an inline mapping) and
    ``base_dir:`` → (the base scenario as plain data or None after a problem, the folder its
    paths are relative to: the scenario file's, the sweep file's for an inline one, or
    ``base_dir``)."""
    base: dict | None = None
    base_dir = path.parent
    scen = root.get("scenario")
    if scen is None:
        problems.add(1, "scenario", "no base scenario",
                     "add scenario: PATH/TO/scenario.yaml (relative to this file) or an inline mapping")
    elif isinstance(scen.value, str):
        spath = (path.parent / scen.value)
        try:
            snode = load_yaml(spath)
        except InputError as exc:
            # the scenario file's own problems, reported at the sweep's scenario: key
            for p in exc.problems:
                where = f"{p.file}:{p.line}" if p.line else p.file
                fix = ("check the path (relative to the sweep file)"
                       if p.message == "file not found" else p.fix)
                problems.add(scen.line, "scenario",
                             f"cannot load the base scenario ({where}: {p.message})", fix)
        else:
            if not snode.is_map():
                problems.add(scen.line, "scenario", f"{spath} is not a mapping",
                             "give a scenario file")
            else:
                base = _plain(snode.value)
                base_dir = spath.parent
    elif scen.is_map():
        base = _plain(scen.value)
    else:
        problems.add(scen.line, "scenario", "scenario must be a path or a mapping",
                     "write scenario: ../my_case/scenario.yaml")
    bd = root.get("base_dir")
    if bd is not None:
        if isinstance(bd.value, str):
            base_dir = path.parent / bd.value
            if not base_dir.is_dir():
                problems.add(bd.line, "base_dir", f"{base_dir} is not a folder",
                             "give the folder that scenario paths are relative to")
        else:
            problems.add(bd.line, "base_dir", "base_dir must be a path", "write base_dir: ../case")
    return base, base_dir


def _parse_axes(root: Node, base: dict | None, base_dir: Path,
                problems: ProblemCollector) -> list[Axis]:
    """``axes:`` → the axes (:func:`_parse_axis`), each value once and each scenario field
    set by one axis only. Checked against the base scenario, so none without one."""
    axes: list[Axis] = []
    an = root.get("axes")
    if an is None:
        problems.add(1, "axes", "no axes", "add axes: with at least one axis, e.g. speeds: [10, 20]")
        return axes
    if not an.is_map() or not an.keys():
        problems.add(an.line, "axes", "axes must be a non-empty mapping of axis → values",
                     "write e.g. axes: {speeds: [10, 20], seeds: [1, 2, 3]}")
        return axes
    if base is None:
        return axes
    for key, node in an.items():
        axis = _parse_axis(str(key), node, base, str(base_dir), problems)
        if axis is not None:
            if len(set(map(_canonical, axis.values))) != len(axis.values):
                problems.add(node.line, node.path, "the axis repeats a value",
                             "list each value once (a repeated value is the same run)")
            axes.append(axis)
    seen: dict[tuple, str] = {}
    for axis in axes:
        for p in axis.paths:
            if p in seen:
                problems.add(an.key_line(axis.key), f"axes.{axis.key}",
                             f"{format_path(p)} is also set by axis {seen[p]!r}",
                             "vary each field on one axis only")
            seen[p] = axis.key
    return axes


def _zip_groups(root: Node, axes: list[Axis], problems: ProblemCollector
                ) -> list[tuple[int, ...]]:
    """``zip:`` → groups of axis indices that vary together (equal lengths, each axis in one
    group at most); every other axis is a group of its own. Sorted by first axis, so the
    product runs in the order the axes are written."""
    groups: list[tuple[int, ...]] = []
    index = {a.key: i for i, a in enumerate(axes)}
    zn = root.get("zip")
    if zn is not None and axes:
        raw = _plain(zn.value)
        if raw == "all":
            raw = [[a.key for a in axes]]
        if not (isinstance(raw, list) and all(isinstance(g, list) and g for g in raw)):
            problems.add(zn.line, "zip", "zip must be a list of groups of axis names, or all",
                         "write e.g. zip: [[speeds, seeds]]")
        else:
            used: set[str] = set()
            for g in raw:
                bad = [n for n in g if n not in index]
                if bad:
                    problems.add(zn.line, "zip", f"zip names no such axis: {bad}",
                                 "use the axis names as written under axes:")
                    continue
                if used & set(g):
                    problems.add(zn.line, "zip", f"axes {sorted(used & set(g))} are in two zip groups",
                                 "put each axis in at most one group")
                    continue
                lengths = {n: len(axes[index[n]].values) for n in g}
                if len(set(lengths.values())) != 1:
                    problems.add(zn.line, "zip", f"zipped axes differ in length: {lengths}",
                                 "give zipped axes the same number of values")
                    continue
                used |= set(g)
                groups.append(tuple(index[n] for n in g))
    grouped = {i for g in groups for i in g}
    groups += [(i,) for i in range(len(axes)) if i not in grouped]
    groups.sort(key=min)
    return groups


# ----------------------------------------------------------------------------------------------
# expansion and run ids
# ----------------------------------------------------------------------------------------------
def _canonical(obj: Any) -> str:
    return json.dumps(_plain(obj), sort_keys=True, separators=(",", ":"), default=str)


def _referenced_files(scenario: Any, base_dir: Path) -> dict[str, str]:
    """SHA-256 of every file the scenario names (a string that is a path to an existing file)."""
    found: dict[str, str] = {}

    def walk(v: Any) -> None:
        if isinstance(v, dict):
            for x in v.values():
                walk(x)
        elif isinstance(v, list):
            for x in v:
                walk(x)
        elif isinstance(v, str) and 0 < len(v) < 4096:
            try:
                p = base_dir / v
                if p.is_file():
                    found[v] = hashlib.sha256(p.read_bytes()).hexdigest()
            except (OSError, ValueError):
                pass

    walk(scenario)
    return found


def run_id(scenario: dict, base_dir: str | Path) -> str:
    """Run id: hash of the resolved scenario and of the bytes of every file it names.

    Equal inputs give equal ids (so a rerun finds its finished runs); editing the bridge or a
    vehicle file changes the ids of the runs that use it.
    """
    payload = {"scenario": scenario, "files": _referenced_files(scenario, Path(base_dir))}
    return hashlib.sha256(_canonical(payload).encode()).hexdigest()[:16]


def expand(spec: SweepSpec) -> list[RunSpec]:
    """Every run of a sweep: the product over groups, axes inside a group zipped."""
    import itertools

    group_values = [list(zip(*(spec.axes[i].values for i in g))) for g in spec.groups]
    runs: list[RunSpec] = []
    seen: dict[str, int] = {}
    for index, combo in enumerate(itertools.product(*group_values)):
        scenario = copy.deepcopy(spec.base)
        inputs: dict[str, Any] = {}
        for g, values in zip(spec.groups, combo):
            for i, value in zip(g, values):
                axis = spec.axes[i]
                inputs[axis.label] = value
                for p in axis.remove:
                    del scenario[p[0]][p[1]][p[2]]
                for p in axis.paths:
                    set_path(scenario, p, copy.deepcopy(value))
        rid = run_id(scenario, spec.base_dir)
        if rid in seen:
            raise InputError(Problem(spec.file, None, "axes",
                                     f"runs {seen[rid]} and {index} have identical inputs",
                                     "remove the duplicated values"))
        seen[rid] = index
        runs.append(RunSpec(index, inputs, scenario, rid))
    return runs


# ----------------------------------------------------------------------------------------------
# the runs' scenarios, checked before any run starts
# ----------------------------------------------------------------------------------------------
def covering_runs(spec: SweepSpec, runs: list[RunSpec]) -> list[tuple[RunSpec, tuple[int, ...]]]:
    """Runs in which every value of every axis appears at least once: the first run (every zip
    group at its first value), then per group and per value after its first the run with that
    group at that value and every other group at its first, so 1 + Σ (group size − 1) runs,
    not their product. Each with the axes it is there for: every axis for the first run, the
    group's axes for the others. ``runs`` is :func:`expand`'s list, in its order."""
    every = tuple(range(len(spec.axes)))
    sizes = [len(spec.axes[g[0]].values) for g in spec.groups]
    if not runs or math.prod(sizes) != len(runs):
        return [(r, every) for r in runs[:1]]
    cover = [(runs[0], every)]
    stride = len(runs)
    for group, size in zip(spec.groups, sizes):
        stride //= size          # expand's product: the last group varies fastest
        cover += [(runs[j * stride], group) for j in range(1, size)]
    return cover


def check_runs(spec: SweepSpec, runs: list[RunSpec], *, name_sweep: bool = True) -> None:
    """Check the scenarios of :func:`covering_runs` in this process, before any run starts, with
    the loader each run calls (``load_scenario(run.scenario, base_dir=...)``, as
    ``vbgen.simulate`` does: it compiles the vehicles into the cache and loads the bridge once,
    so the runs after the first cost little), and the comfort points against the vehicles of the
    first run. InputError with every problem: one of the base scenario itself at the base
    scenario's file and line; one that an axis value brings at that axis in the sweep file,
    naming the value, with the scenario's message. A problem that only one combination of
    values of two groups has is not seen here: that run fails as it runs (docs/sweeps.md).
    ``name_sweep=False``: the base scenario's problems exactly as ``vbgen simulate`` prints
    them (``vbgen casestudy``), without saying they are the base of the sweep file."""
    from .scenario import load_scenario

    cover = covering_runs(spec, runs)
    problems: list[Problem] = []
    seen: set[tuple] = set()
    first = None
    for run, varied in cover:
        try:
            scenario = load_scenario(run.scenario, base_dir=spec.base_dir)
        except InputError as exc:
            if run is cover[0][0]:
                _raise_if_base_is_wrong(spec, name_sweep)
            for p in exc.problems:
                if (p.file, p.key, p.message) not in seen:   # the same first value again
                    seen.add((p.file, p.key, p.message))
                    problems.append(_axis_problem(spec, run, varied, p))
            continue
        if run is cover[0][0]:
            first = scenario
    if first is not None and spec.comfort:
        problems += _comfort_problems(spec, first)
    if problems:
        raise InputError(problems)


def _raise_if_base_is_wrong(spec: SweepSpec, name_sweep: bool = True) -> None:
    """InputError with the base scenario's own problems, at its file and lines (an inline one
    at the sweep file's ``scenario:``), if the base scenario alone is invalid."""
    from .scenario import load_scenario

    try:
        load_scenario(spec.base_file or spec.base, base_dir=spec.base_dir)
    except InputError as exc:
        out = []
        for p in exc.problems:
            if p.file == "<scenario>":      # inline: in the sweep file
                out.append(Problem(spec.file, spec.lines.get("scenario"),
                                   f"scenario.{p.key}" if p.key else "scenario",
                                   f"{p.message} (in the base scenario)", p.fix))
            elif not name_sweep:
                out.append(p)
            else:
                what = ("" if p.file == spec.base_file else
                        f"read for {spec.base_file or 'the scenario'}, ")
                out.append(Problem(p.file, p.line, p.key,
                                   f"{p.message} ({what}the base scenario of {spec.file})", p.fix))
        raise InputError(out) from None


def _related(path: str, key: str) -> bool:
    """True if the field paths ``path`` and ``key`` are equal or one lies inside the other."""
    short, long = sorted((path, key), key=len)
    return bool(short) and (long == short or long.startswith((short + ".", short + "[")))


def _axis_problem(spec: SweepSpec, run: RunSpec, varied: tuple[int, ...], p: Problem) -> Problem:
    """A problem of a run's scenario, at the sweep file's line of the axis that brings it: among
    the axes the run is there for (``varied``), the ones whose field the problem is about, else
    all of them; the text names their values and gives the scenario's own message."""
    hit = [i for i in varied if any(_related(format_path(path), p.key)
                                    for path in spec.axes[i].paths)]
    named = hit or list(varied)
    axis = spec.axes[named[0]]
    values = ", ".join(f"{spec.axes[i].key} = {run.inputs[spec.axes[i].label]!r}" for i in named)
    where = p.file
    if where == "<scenario>":
        base = spec.base_file or f"the scenario of {spec.file}"
        where = f"{base} (with the axis values)"
    if p.line is not None:
        where += f":{p.line}"
    key = f" [{p.key}]" if p.key else ""
    return Problem(spec.file, spec.lines.get(f"axes.{axis.key}", spec.lines.get("axes")),
                   f"axes.{axis.key}",
                   f"with {values} the run's scenario is invalid: {where}:{key} {p.message}",
                   p.fix)


def _comfort_problems(spec: SweepSpec, scenario: Any) -> list[Problem]:
    """The comfort points checked against the scenario's vehicles as each run's comfort is
    computed from ``vbgen.simulate``'s dataset (:func:`vbgen.study.comfort.body_point_acceleration`:
    the vehicle, a body with recorded DOFs, its CG for ``at``), without making a dataset."""
    from .comfort import _vehicle_of
    from .scenario import recorded_dofs

    labels = [f"{v.name}/{d}" for v in scenario.vehicles for d in recorded_dofs(v)]
    cgs = {f"{v.name}/{b}" for v in scenario.vehicles for b in (v.body_cg or {})}
    have = "; ".join(f"{v.name}: " + ", ".join(sorted({d.split(".")[0] for d in recorded_dofs(v)}))
                     for v in scenario.vehicles)
    problems = []
    for i, point in enumerate(spec.comfort):
        try:
            vehicle = _vehicle_of(labels, point.vehicle, "accelerations")
            if not any(lab.startswith(f"{vehicle}/{point.body}.") for lab in labels):
                raise ValueError(f"vehicle {vehicle!r} has no body {point.body!r}")
            if point.at is not None and f"{vehicle}/{point.body}" not in cgs:
                raise ValueError(f"the vehicle module gives no CG of {vehicle}/{point.body} for "
                                 "'at' (an older generated module: compile it again, or give "
                                 "offset_from_cg)")
        except ValueError as exc:
            problems.append(Problem(
                spec.file, spec.lines.get(f"comfort[{i}]"), f"comfort[{i}]",
                f"comfort point {point.name!r}: {exc} (the vehicles of the first run and their "
                f"bodies: {have})",
                "give body: a body of the vehicle, and vehicle: its name when the scenario has "
                "several"))
    return problems


# ----------------------------------------------------------------------------------------------
# one run (on a worker)
# ----------------------------------------------------------------------------------------------
def simulate_run(scenario: dict, base_dir: str) -> Any:
    """The default run function: ``vbgen.simulate(scenario, base_dir=base_dir)`` (no progress
    bar: a worker has no terminal)."""
    import vbgen

    return vbgen.simulate(scenario, base_dir=base_dir, progress=False)


def _reads_vbgen_scenarios(run_fn: RunFn) -> bool:
    """True for vbgen's own run functions (:func:`simulate_run`, ``casestudy.case_run``): they
    read the run's scenario with ``load_scenario``, so :func:`check_runs` checks what they
    read. A run function of the user's may take any scenario dict: not checked."""
    return str(getattr(run_fn, "__module__", "") or "").startswith("vbgen.")


def _check_default_run_fn() -> None:
    import vbgen

    try:
        getattr(vbgen, "simulate")
    except (AttributeError, ImportError):
        raise VbgenError("vbgen.simulate is not available in this installation, so a sweep "
                         "cannot run scenarios yet; give a run function (--run-fn MODULE:FUNC)") \
            from None


def contact_statistics(dataset: Any,
                       contact: dict | None = None) -> dict[str, dict[str, float | int]]:
    """Per contact: min and max total contact force (N) and the number of lift-off events.

    With the linear contact model (the paper's) a lift-off event is a sample where the force
    (positive pressing on the road, docs/conventions.md) turns negative, i.e. is < 0 while the
    previous sample was ≥ 0 (or it is negative at the first sample). With unilateral contact
    (``contact``: the run summary's ``contact`` block, model "unilateral") a tyre that lifts
    off leaves the road and carries no force, so its lift-off events are its separations, as
    the run logged them (docs/contact.md).
    """
    import numpy as np

    if dataset is None or "contact_force" not in dataset:
        return {}
    cf = dataset["contact_force"].transpose("time", "contact")
    values = np.asarray(cf.values, dtype=float)
    separations = None
    if isinstance(contact, dict) and contact.get("model") == "unilateral":
        separations = {}
        for e in contact.get("events") or ():
            if e.get("kind") == "separation":
                key = f"{e.get('vehicle')}/{e.get('tyre')}"
                separations[key] = separations.get(key, 0) + 1
    out = {}
    for j, name in enumerate(str(c) for c in cf["contact"].values):
        f = values[:, j]
        if separations is None:
            tensile = f < 0
            events = int(tensile[0]) + int(np.count_nonzero(tensile[1:] & ~tensile[:-1]))
        else:
            events = separations.get(name, 0)
        out[name] = {"min": float(np.nanmin(f)), "max": float(np.nanmax(f)),
                     "liftoff_events": events}
    return out


def _comfort_of(dataset: Any, points: tuple[ComfortPoint, ...]) -> dict[str, dict]:
    from .comfort import point_comfort

    out: dict[str, dict] = {}
    for p in points:
        try:
            m = point_comfort(dataset, p.body, at=p.at, offset_from_cg=p.offset_from_cg,
                              axis=p.axis, vehicle=p.vehicle)
            out[p.name] = {"rms": m.rms, "vdv": m.vdv, "mtvv": m.mtvv,
                           "crest_factor": m.crest_factor, "weighting": m.weighting}
        except (ValueError, KeyError) as exc:
            out[p.name] = {"error": str(exc)}
    return out


def _one_thread_on_workers() -> None:
    """On a Dask worker, keep each coupled step on one thread (``fused.OVERLAP_ALLOWED``):
    the cluster runs one scenario per core already, and a second thread per run would only
    compete with the other workers. Elsewhere (a synchronous sweep in this process) nothing
    changes."""
    try:
        from distributed import get_worker
        get_worker()
    except (ImportError, ValueError):
        return
    from vbgen.coupled import fused
    fused.OVERLAP_ALLOWED = False


def execute_run(run_fn: RunFn, scenario: dict, base_dir: str,
                comfort_points: tuple[ComfortPoint, ...] = (), run_info: dict | None = None
                ) -> dict:
    """Run one scenario and return what the client stores: summary, NetCDF bytes, extracts.

    Runs on a worker. Exceptions propagate, so Dask retries the run and finally reports it.
    Warnings the run raises (a coarse time step, lift-off) are collected, once each, into the
    run's record instead of being printed by every worker. ``run_info`` (the sweep part of the
    provenance, :func:`vbgen.study.provenance.sweep_info`) labels the stored dataset with its
    ``run`` dimension and goes into the run's provenance (:func:`_label_run`).
    """
    import warnings

    _one_thread_on_workers()
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        results = run_fn(copy.deepcopy(scenario), base_dir)
    elapsed = time.perf_counter() - t0
    messages = list(dict.fromkeys(f"{w.category.__name__}: {w.message}" for w in caught))
    summary = _plain(getattr(results, "summary", None) or {})
    dataset = getattr(results, "dataset", None)
    contacts = contact_statistics(dataset, summary.get("contact"))
    comfort = (_comfort_of(dataset, comfort_points) if dataset is not None and comfort_points
               else {})
    if run_info is not None:
        dataset = _label_run(run_fn, summary, dataset, run_info)
    netcdf = netcdf_format = None
    if dataset is not None:
        netcdf, netcdf_format = dataset_bytes(dataset)
    # a traffic run's further files (its realised stream, replayable; docs/traffic.md)
    files = {str(k): str(v) for k, v in (getattr(results, "files", None) or {}).items()}
    return {"summary": summary, "netcdf": netcdf, "contacts": contacts, "comfort": comfort,
            "elapsed_s": elapsed, "warnings": messages, "netcdf_format": netcdf_format,
            "files": files}


def _label_run(run_fn: RunFn, summary: dict, dataset: Any, run_info: dict) -> Any:
    """The run's provenance (in ``summary``, in place) given the sweep's part and the run
    function, and its dataset given the ``run`` dimension with its id and axis values
    (docs/provenance.md)."""
    from .provenance import RUN_FUNCTIONS, label_run, set_attrs

    prov = summary.get("provenance")
    if isinstance(prov, dict):
        prov["sweep"] = run_info
        name = f"{getattr(run_fn, '__module__', '')}:{getattr(run_fn, '__qualname__', '')}"
        prov["run_function"] = name if name in RUN_FUNCTIONS else f"{name} (not vbgen's)"
    if dataset is None:
        return None
    dataset = label_run(dataset, run_info["run_id"], run_info["inputs"], run_info["index"])
    if isinstance(prov, dict):
        set_attrs(dataset, prov)
    return dataset


def _fits_netcdf3(dataset: Any) -> bool:
    """True if every variable is float, a string, or an integer of at most 32 bits."""
    for var in dataset.variables.values():
        kind, size = var.dtype.kind, var.dtype.itemsize
        if not (kind in "fUSO" or (kind == "i" and size <= 4)):
            return False
    return True


def dataset_bytes(dataset: Any) -> tuple[bytes, str]:
    """A run's dataset as NetCDF bytes, and the format used.

    NetCDF3 (64-bit offset, xarray's scipy engine) when every variable fits it — float and
    string histories, as vbgen writes — because it is written about 45 times faster than
    NetCDF4 through h5netcdf (4 ms against 200 ms for the sprung-mass example: 8 variables),
    which would otherwise be most of a sweep's overhead per run; NetCDF4 (h5netcdf) otherwise.
    ``xarray.open_dataset(path)`` reads either without naming an engine.
    """
    import dask

    # On a worker, xarray would pick a distributed lock named after the target (here an
    # in-memory buffer the scheduler cannot know); writing is local, so a local lock is right.
    with dask.config.set(scheduler="synchronous"):
        if _fits_netcdf3(dataset):
            try:
                return bytes(dataset.to_netcdf(engine="scipy")), "NETCDF3_64BIT"
            except (ValueError, TypeError, OverflowError):
                pass  # e.g. an attribute NetCDF3 cannot hold
        return bytes(dataset.to_netcdf(engine="h5netcdf")), "NETCDF4"


# ----------------------------------------------------------------------------------------------
# storing runs
# ----------------------------------------------------------------------------------------------
def _json_safe(obj: Any) -> Any:
    """NaN/Inf → None, numpy scalars → Python, so the JSON files are strict JSON
    (:func:`vbgen.study.jsonable.plain_json`)."""
    from .jsonable import plain_json
    return plain_json(obj)


def _write_json(path: Path, obj: Any) -> None:
    write_atomic(path, json.dumps(_json_safe(obj), indent=2, sort_keys=False, allow_nan=False) + "\n")


def run_dir(outdir: Path, rid: str) -> Path:
    """Folder of one run's files."""
    return Path(outdir) / "runs" / rid


def load_record(outdir: Path, rid: str) -> dict | None:
    """The stored record of a finished run (complete or incomplete), or None."""
    path = run_dir(outdir, rid) / "run.json"
    try:
        rec = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if rec.get("run_id") != rid or rec.get("status") not in ("complete", "incomplete"):
        return None
    from .results import was_interrupted

    if was_interrupted(rec.get("summary") or {}):
        return None   # stopped by Ctrl-C or SIGTERM, not by the run itself: run it again
    return rec


def _store_run(outdir: Path, run: RunSpec, payload: dict) -> dict:
    # the run's folder is written beside runs/<id>/ and renamed into place (replacing what an
    # older vbgen left half-written there), so runs/<id>/ is always one whole run
    with staged(run_dir(outdir, run.run_id)) as folder:
        return _write_run_files(folder, run, payload)


#: The files of a run's folder that the sweep itself writes (a run's own files may not
#: take their names).
_RUN_FILES = {"response.nc", "summary.json", "scenario.json", "run.json"}


def _write_run_files(folder: Path, run: RunSpec, payload: dict) -> dict:
    from .provenance import copy_inputs

    summary = payload.get("summary") or {}
    copy_inputs(summary.get("provenance"), folder)   # inputs/: what `vbgen rerun` runs again
    if payload.get("netcdf") is not None:
        write_atomic(folder / "response.nc", payload["netcdf"])
    for name, text in (payload.get("files") or {}).items():
        # plain file names only (a run function of the user's could return anything)
        if re.fullmatch(r"[A-Za-z0-9_][A-Za-z0-9_.\-]{0,63}", name) and name not in _RUN_FILES:
            write_atomic(folder / name, text)
    _write_json(folder / "summary.json", summary)
    # complete only when the run says so: a summary without "complete": true (a run function
    # of the user's that does not say) is never reported as a complete run
    status = "complete" if summary.get("complete") is True else "incomplete"
    record = {"run_id": run.run_id, "index": run.index, "status": status, "inputs": run.inputs,
              "elapsed_s": payload.get("elapsed_s"), "summary": summary,
              "contacts": payload.get("contacts") or {}, "comfort": payload.get("comfort") or {},
              "warnings": payload.get("warnings") or [],
              "netcdf_format": payload.get("netcdf_format"), "scenario": run.scenario}
    if status == "incomplete":
        record["error"] = summary.get("error") or (
            "the run stopped early (summary: complete = false)" if "complete" in summary
            else "the run's summary does not say complete: true")
    _write_json(folder / "scenario.json", run.scenario)
    _write_json(folder / "run.json", record)   # last: its presence marks the run as done
    return record


def _failure_record(run: RunSpec, exc: BaseException | None, tb: Any, status: str) -> dict:
    from distributed import KilledWorker

    if isinstance(exc, KilledWorker):
        message = ("the worker running it died each time it was tried (KilledWorker: "
                   f"{exc}); a crash in native code or running out of memory are usual causes")
    elif exc is None:
        message = f"the run was {status}"
    else:
        message = f"{type(exc).__name__}: {exc}"
    text = "".join(traceback.format_tb(tb)) if tb is not None else ""
    return {"run_id": run.run_id, "index": run.index, "status": "failed", "inputs": run.inputs,
            "error": message, "traceback": text}


# ----------------------------------------------------------------------------------------------
# progress bar (TTY only)
# ----------------------------------------------------------------------------------------------
class _Progress:
    """A one-line progress bar on a terminal; silent otherwise."""

    def __init__(self, total: int, done: int, enabled: bool, stream=None):
        self.total, self.done, self.failed = total, done, 0
        self.stream = stream or sys.stderr
        self.enabled = enabled
        self.t0 = time.monotonic()
        self._draw()

    def update(self, failed: bool) -> None:
        self.done += 1
        self.failed += int(failed)
        self._draw()

    def _draw(self) -> None:
        if not self.enabled:
            return
        width = 30
        frac = self.done / self.total if self.total else 1.0
        bar = "#" * int(round(frac * width))
        secs = int(time.monotonic() - self.t0)
        failed = f", {self.failed} failed" if self.failed else ""
        self.stream.write(f"\rsweep [{bar:<{width}}] {self.done}/{self.total}{failed} "
                          f"{secs // 60:d}:{secs % 60:02d}")
        self.stream.flush()

    def close(self) -> None:
        if self.enabled:
            self.stream.write("\n")
            self.stream.flush()


# ----------------------------------------------------------------------------------------------
# cluster
# ----------------------------------------------------------------------------------------------
def max_workers() -> int:
    """The most worker processes a local cluster may start: 8 per core, at least 64 (more
    only share the cores and each takes its own memory); ``--lift-limits`` lifts it."""
    import os

    return max(64, 8 * (os.cpu_count() or 1))


def workers_problem(workers: int | None) -> Problem | None:
    """The problem with a number of local workers (``--workers``), or None: below 1, or
    beyond :func:`max_workers` unless the limits are lifted (:mod:`vbgen.limits`)."""
    from .. import limits

    if workers is None:
        return None
    if workers < 1:
        return Problem("command line", None, "--workers", f"--workers must be >= 1 (got {workers})",
                       "give the number of worker processes, e.g. --workers 2")
    if workers > max_workers() and not limits.lifted():
        import os

        return Problem("command line", None, "--workers",
                       f"--workers {workers} is beyond {max_workers()} worker processes (8 per "
                       f"core of this machine's {os.cpu_count() or 1}, at least 64): each is a "
                       "process with its own memory, sharing the same cores",
                       f"give at most {max_workers()} (the default is one per core); to start "
                       "that many on purpose, give --lift-limits")
    return None


@contextmanager
def dask_client(scheduler: str | None = None, workers: int | None = None, *,
                connect_timeout: float = 5.0, allowed_failures: int = DEFAULT_RETRIES
                ) -> Iterator[Any]:
    """A Dask client: on an existing scheduler, or on a LocalCluster of ``workers`` processes
    with one thread each (the runs are CPU-bound numpy/numba: threads would share the GIL).

    ``allowed_failures`` is how many worker deaths one run may cause before it is reported
    (local cluster only; an existing scheduler keeps its own setting).
    """
    import logging
    import os

    import dask
    from distributed import Client, LocalCluster

    if scheduler:
        try:
            client = Client(scheduler, timeout=connect_timeout, set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(Problem(
                "command line", None, "--scheduler",
                f"cannot reach a Dask scheduler at {scheduler!r} within {connect_timeout:g} s "
                f"({type(exc).__name__}: {exc})",
                "start it (dask scheduler; dask worker ADDRESS) and give its address as "
                "tcp://HOST:PORT, or leave --scheduler out to run on a local cluster")) from None
        try:
            yield client
        finally:
            client.close()
        return
    problem = workers_problem(workers)
    if problem is not None:
        raise InputError(problem)
    n = workers or os.cpu_count() or 1
    # worker-saturation 1.0: a worker holds only the run it executes. With Dask's default
    # (1.1, so two runs on a one-thread worker) a run queued on a worker that another run
    # crashes is counted as a suspect too, and could be reported as KilledWorker unfairly.
    with dask.config.set({"distributed.scheduler.allowed-failures": int(allowed_failures),
                          "distributed.scheduler.worker-saturation": 1.0}):
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=":0", silence_logs=logging.CRITICAL)
    client = Client(cluster, set_as_default=False)
    try:
        yield client
    finally:
        client.close()
        cluster.close()


# ----------------------------------------------------------------------------------------------
# the sweep
# ----------------------------------------------------------------------------------------------
@dataclass
class SweepReport:
    """What a sweep did: its runs' records, how many ran now, which were skipped or failed."""

    outdir: Path
    records: list[dict]
    skipped: int = 0
    ran: int = 0
    failed: list[dict] = field(default_factory=list)
    incomplete: list[dict] = field(default_factory=list)
    #: wall-clock seconds: "check" (the scenarios checked before any run, :func:`check_runs`),
    #: "cluster" (start or connect), "runs" (first submit to last run stored), "statistics"
    #: (tables, statistics and plots)
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """True when every run is complete."""
        return not self.failed and not self.incomplete


def run_sweep(sweep: SweepSpec | str | Path, outdir: str | Path, *, run_fn: RunFn | None = None,
              scheduler: str | None = None, workers: int | None = None, client: Any = None,
              progress: bool | None = None, connect_timeout: float = 5.0,
              retries: int | None = None, plots: bool = True,
              no_worker_timeout: float = 120.0, overwrite: bool = False) -> SweepReport:
    """Run a sweep into ``outdir``; runs already complete there are skipped.

    ``outdir`` is the sweep's own (:func:`vbgen.outdir.open_resumable`): new, empty, or this
    sweep's folder, resumed; ``overwrite`` starts afresh (deletes it first) and is needed to
    replace another vbgen output; a non-empty folder vbgen did not write is refused
    (InputError), before anything runs.

    With vbgen's own run function the runs' scenarios are checked first (:func:`check_runs`:
    InputError before the cluster starts and anything is written).

    ``run_fn(scenario_dict, base_dir)`` defaults to :func:`simulate_run`. ``client`` is an
    existing distributed.Client (then ``scheduler``/``workers`` are not used). A run that
    raises is retried ``retries`` times (default: the sweep file's, 2), and so is a run whose
    worker dies; a run that still fails is in the table with status ``failed`` and in
    ``errors.json`` with its error and traceback. ``progress``: a progress bar on stderr
    (default: when stderr is a terminal). ``plots=False`` skips the PNG plots. If the cluster
    has no worker at all for ``no_worker_timeout`` s, the pending runs are reported as failed
    instead of waiting forever.
    """
    spec = sweep if isinstance(sweep, SweepSpec) else load_sweep(sweep)
    if run_fn is None:
        _check_default_run_fn()
        run_fn = simulate_run
    retries = spec.retries if retries is None else int(retries)
    runs = expand(spec)
    outdir = Path(outdir)
    check(outdir, "outdir", "sweep", source=spec.file, overwrite=overwrite)
    records: dict[str, dict] = {}
    for r in [] if overwrite else runs:
        rec = load_record(outdir, r.run_id)
        if rec is not None:
            records[r.run_id] = rec
    skipped = len(records)
    todo = [r for r in runs if r.run_id not in records]
    timings: dict[str, float] = {}
    if todo and _reads_vbgen_scenarios(run_fn):
        t_check = time.perf_counter()
        check_runs(spec, runs)      # before the cluster starts and anything is written
        timings["check"] = time.perf_counter() - t_check
    # Connect (or start the local cluster) before writing anything, so a bad --scheduler
    # leaves OUTDIR as it was.
    manager = (_nullcontext(client) if client is not None or not todo else
               dask_client(scheduler, workers, connect_timeout=connect_timeout,
                           allowed_failures=retries))
    t0 = time.perf_counter()
    with manager as cl:
        t1 = time.perf_counter()
        timings["cluster"] = t1 - t0
        open_resumable(outdir, "sweep", source=spec.file, overwrite=overwrite)
        (outdir / "runs").mkdir(parents=True, exist_ok=True)
        _write_sweep_json(outdir, spec, runs)
        bar = _Progress(len(runs), skipped,
                        sys.stderr.isatty() if progress is None else bool(progress))
        try:
            if todo:
                _run_all(cl, todo, spec, run_fn, retries, outdir, records, bar, runs,
                         no_worker_timeout)
        finally:
            bar.close()
            timings["runs"] = time.perf_counter() - t1
            ordered = [records[r.run_id] for r in runs if r.run_id in records]
            write_tables(outdir, spec, ordered)
    t2 = time.perf_counter()
    report = SweepReport(outdir, ordered, skipped=skipped, ran=len(todo),
                         failed=[r for r in ordered if r["status"] == "failed"],
                         incomplete=[r for r in ordered if r["status"] == "incomplete"],
                         timings=timings)
    stats = sweep_statistics(spec, ordered)
    _write_json(outdir / "statistics.json", stats)
    _write_stat_tables(outdir, stats)
    if plots:
        write_plots(outdir, stats)
    timings["statistics"] = time.perf_counter() - t2
    return report


def _write_sweep_json(outdir: Path, spec: SweepSpec, runs: list[RunSpec]) -> None:
    import platform

    from .provenance import sweep_info, versions

    # what made the sweep (each run's own provenance is in its summary.json)
    made = {k: v for k, v in sweep_info(spec.file, "", 0, {}, base_file=spec.base_file).items()
            if k not in ("run_id", "index", "inputs")}
    made.update(versions=versions(), python=platform.python_version(),
                platform=platform.platform())
    _write_json(outdir / "sweep.json", {
        "file": spec.file, "description": spec.description, "base_dir": spec.base_dir,
        "provenance": made,
        "axes": [{"key": a.key, "label": a.label, "values": list(a.values),
                  "paths": [format_path(p) for p in a.paths]} for a in spec.axes],
        "zip": [[spec.axes[i].key for i in g] for g in spec.groups if len(g) > 1],
        "runs": [{"index": r.index, "run_id": r.run_id, "inputs": r.inputs} for r in runs]})


@contextmanager
def _nullcontext(value: Any) -> Iterator[Any]:
    yield value


def _run_all(client, todo, spec, run_fn, retries, outdir, records, bar, runs,
             no_worker_timeout: float = 120.0) -> None:
    """Submit the runs, store each as it finishes, and never wait forever on a dead cluster.

    If the cluster has had no worker at all for ``no_worker_timeout`` seconds (its workers
    died and nothing replaced them), the runs still pending are cancelled and reported as
    failed with that reason, so a rerun retries them.

    A run that Dask gives up as KilledWorker is submitted once more before it is reported:
    Dask counts a worker's death against every run the worker held, so a run beside the one
    that crashed it can be given up with it. The run that crashes its workers is given up
    again, and reported.
    """
    from distributed import KilledWorker, wait

    from .provenance import sweep_info

    futures = {}

    def submit(r):
        info = sweep_info(spec.file, r.run_id, r.index, r.inputs, base_file=spec.base_file)
        fut = client.submit(execute_run, run_fn, r.scenario, spec.base_dir, spec.comfort, info,
                            key=f"vbgen-run-{r.run_id}-{time.time_ns()}", retries=retries,
                            pure=False)
        futures[fut] = r
        return fut

    for r in todo:
        submit(r)
    tried_again: set[str] = set()       # the runs given up as KilledWorker once already
    last_table = time.monotonic()
    ordered_ids = [r.run_id for r in runs]
    pending = set(futures)
    no_workers_since: float | None = None
    while pending:
        try:
            with client.as_current():  # wait() finds its client there, not as a global default
                done, pending = wait(pending, timeout=2.0, return_when="FIRST_COMPLETED")
        except TimeoutError:
            done = set()
        if not done:
            if client.nthreads():
                no_workers_since = None
            elif no_workers_since is None:
                no_workers_since = time.monotonic()
            elif time.monotonic() - no_workers_since > no_worker_timeout:
                reason = (f"the cluster had no workers for {no_worker_timeout:g} s (they died "
                          "and none replaced them); rerun the sweep to run this again")
                for fut in pending:
                    fut.cancel()
                    records[futures[fut].run_id] = _failure_record(
                        futures[fut], RuntimeError(reason), None, "cancelled")
                    bar.update(True)
                pending = set()
            continue
        for fut in done:
            r = futures.pop(fut)
            if fut.status == "finished":
                try:
                    record = _store_run(outdir, r, fut.result())
                except Exception as exc:  # storing failed (disk full, a NetCDF it cannot hold)
                    record = _failure_record(r, exc, exc.__traceback__, "error")
            else:
                try:
                    exc, tb = fut.exception(), fut.traceback()
                except Exception as err:  # cancelled futures raise here
                    exc, tb = err, None
                if isinstance(exc, KilledWorker) and r.run_id not in tried_again:
                    tried_again.add(r.run_id)
                    fut.release()
                    pending.add(submit(r))
                    continue
                record = _failure_record(r, exc, tb, fut.status)
            records[r.run_id] = record
            fut.release()
            bar.update(record["status"] == "failed")
        # Keep the table current during long sweeps, without rewriting it for every run.
        if time.monotonic() - last_table > 5.0:
            write_tables(outdir, spec, [records[i] for i in ordered_ids if i in records])
            last_table = time.monotonic()


# ----------------------------------------------------------------------------------------------
# tables
# ----------------------------------------------------------------------------------------------
def table_rows(spec: SweepSpec, records: list[dict]) -> tuple[list[str], list[dict]]:
    """Columns and rows of the combined table (one row per run)."""
    fixed = ["run_id", "index", "status"] + [a.label for a in spec.axes] + ["elapsed_s"]
    rows, extra = [], []

    def add(col: str) -> None:
        if col not in extra:
            extra.append(col)

    for rec in records:
        row = {"run_id": rec["run_id"], "index": rec["index"], "status": rec["status"],
               "elapsed_s": rec.get("elapsed_s")}
        row.update(rec.get("inputs") or {})
        summary = rec.get("summary") or {}
        for name, out in (summary.get("outputs") or {}).items():
            if isinstance(out, dict) and "max_abs" in out:
                add(f"max_abs.{name}")
                row[f"max_abs.{name}"] = out["max_abs"]
        for name, value in (summary.get("impact_factors") or {}).items():
            add(f"impact_factor.{name}")
            row[f"impact_factor.{name}"] = value
        for name, c in (rec.get("contacts") or {}).items():
            for k in ("min", "max", "liftoff_events"):
                add(f"contact_{k}.{name}")
                row[f"contact_{k}.{name}"] = c.get(k)
        for name, c in (rec.get("comfort") or {}).items():
            for k in ("rms", "vdv", "mtvv"):
                add(f"comfort_{k}.{name}")
                row[f"comfort_{k}.{name}"] = c.get(k)
        if rec.get("warnings"):
            row["warnings"] = " | ".join(rec["warnings"])
        if rec.get("error"):
            row["error"] = rec["error"]
        rows.append(row)
    return fixed + extra + ["warnings", "error"], rows


def write_tables(outdir: Path, spec: SweepSpec, records: list[dict]) -> None:
    """``runs.csv`` (every run) and ``errors.json`` (failed and incomplete runs), atomically."""
    import csv
    import io

    columns, rows = table_rows(spec, records)
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=columns, extrasaction="ignore", lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: _cell(row.get(k)) for k in columns})
    write_atomic(Path(outdir) / TABLE_NAME, buf.getvalue())
    errors = [{k: rec.get(k) for k in ("run_id", "index", "status", "inputs", "error", "traceback")}
              for rec in records if rec["status"] in ("failed", "incomplete")]
    _write_json(Path(outdir) / "errors.json", errors)


def _cell(value: Any) -> Any:
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ""
    if isinstance(value, (dict, list)):
        return json.dumps(value, sort_keys=True)
    return value


# ----------------------------------------------------------------------------------------------
# statistics
# ----------------------------------------------------------------------------------------------
def speed_axis(spec: SweepSpec) -> tuple[str, str] | None:
    """(column, unit) of the axis that sets the vehicles' speed, if the sweep has one."""
    for a in spec.axes:
        if a.label == "speed":
            return "speed", "m/s"
        if a.label == "speed_kmh":
            return "speed_kmh", "km/h"
    for a in spec.axes:
        last = a.paths[0][-1] if a.paths else None
        if last in ("speed", "speed_kmh"):
            return a.label, "m/s" if last == "speed" else "km/h"
    return None


def _describe(values: list[float]) -> dict[str, float | int | None]:
    """n, mean, std (sample, ddof = 1), 95th percentile (linear interpolation), min, max."""
    import numpy as np

    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=float)
    if v.size == 0:
        return {"n": 0, "mean": None, "std": None, "p95": None, "min": None, "max": None}
    return {"n": int(v.size), "mean": float(v.mean()),
            "std": float(v.std(ddof=1)) if v.size > 1 else None,
            "p95": float(np.percentile(v, 95)), "min": float(v.min()), "max": float(v.max())}


def sweep_statistics(spec: SweepSpec, records: list[dict]) -> dict:
    """Statistics over the complete runs.

    ``daf``: per output point, the distribution of DAF = 1 + I (I = impact factor of eq. 37,
    the summary's ``impact_factors``): n, mean, std, p95, min, max (and per speed).
    ``max_vs_speed``: per output, its max_abs over the runs at each speed (mean, max, min).
    ``contact_envelopes``: per contact, the lowest and highest contact force over all runs,
    the lift-off events summed and the number of runs with any (overall and per speed).
    """
    done = [r for r in records if r["status"] == "complete"]
    sp = speed_axis(spec)
    stats: dict[str, Any] = {
        "runs": {"total": len(records), "complete": len(done),
                 "incomplete": sum(r["status"] == "incomplete" for r in records),
                 "failed": sum(r["status"] == "failed" for r in records)},
        "speed_axis": {"column": sp[0], "unit": sp[1]} if sp else None,
    }

    def speed_of(rec):
        return rec["inputs"].get(sp[0]) if sp else None

    speeds = sorted({speed_of(r) for r in done}) if sp else []

    dafs: dict[str, list[tuple[Any, float]]] = {}
    for rec in done:
        for name, value in ((rec.get("summary") or {}).get("impact_factors") or {}).items():
            # an output whose static part is zero (an axial force of an unloaded member) has
            # no impact factor (NaN): it is left out, not averaged in
            if value is not None and math.isfinite(float(value)):
                dafs.setdefault(name, []).append((speed_of(rec), 1.0 + float(value)))
    stats["daf"] = {}
    for name, pairs in dafs.items():
        entry = _describe([v for _, v in pairs])
        if sp:
            entry["by_speed"] = {str(s): _describe([v for q, v in pairs if q == s]) for s in speeds}
        stats["daf"][name] = entry

    maxima: dict[str, dict] = {}
    if sp:
        for rec in done:
            for name, out in ((rec.get("summary") or {}).get("outputs") or {}).items():
                if isinstance(out, dict) and out.get("max_abs") is not None:
                    m = maxima.setdefault(name, {"unit": out.get("unit", ""), "values": {}})
                    m["values"].setdefault(speed_of(rec), []).append(float(out["max_abs"]))
    stats["max_vs_speed"] = {
        name: {"unit": m["unit"], "speeds": speeds,
               **{k: [(_describe(m["values"].get(s, []))[k]) for s in speeds]
                  for k in ("n", "mean", "max", "min")}}
        for name, m in maxima.items()}

    env: dict[str, dict] = {}
    for rec in done:
        for name, c in (rec.get("contacts") or {}).items():
            e = env.setdefault(name, {"all": [], "by_speed": {}})
            e["all"].append(c)
            e["by_speed"].setdefault(speed_of(rec), []).append(c)

    def envelope(items: list[dict]) -> dict:
        return {"min": min(c["min"] for c in items), "max": max(c["max"] for c in items),
                "liftoff_events": sum(int(c["liftoff_events"]) for c in items),
                "runs_with_liftoff": sum(int(c["liftoff_events"]) > 0 for c in items),
                "runs": len(items)}

    stats["contact_envelopes"] = {
        name: {**envelope(e["all"]),
               **({"by_speed": {str(s): envelope(e["by_speed"][s]) for s in speeds
                                if s in e["by_speed"]}} if sp else {})}
        for name, e in env.items()}

    comfort: dict[str, dict] = {}
    for rec in done:
        for name, c in (rec.get("comfort") or {}).items():
            for k in ("rms", "vdv", "mtvv"):
                if c.get(k) is not None:
                    comfort.setdefault(name, {}).setdefault(k, []).append(float(c[k]))
    stats["comfort"] = {name: {k: _describe(v) for k, v in d.items()} for name, d in comfort.items()}
    return stats


def _write_stat_tables(outdir: Path, stats: dict) -> None:
    """``max_vs_speed.csv`` (long form), ``max_vs_speed_table.csv`` (wide, like the paper's
    Table 2: outputs × speeds) and ``contact_envelopes.csv``."""
    import csv
    import io

    sp = stats.get("speed_axis")
    if stats["max_vs_speed"]:
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["output", "unit", sp["column"], "n", "mean_max_abs", "max_max_abs",
                    "min_max_abs"])
        for name, m in stats["max_vs_speed"].items():
            for i, s in enumerate(m["speeds"]):
                w.writerow([name, m["unit"], _cell(s), m["n"][i], _cell(m["mean"][i]),
                            _cell(m["max"][i]), _cell(m["min"][i])])
        write_atomic(Path(outdir) / "max_vs_speed.csv", buf.getvalue())
        # The same as the paper's Table 2: one row per output, one column per speed (the
        # largest max_abs over the runs at that speed).
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        speeds = next(iter(stats["max_vs_speed"].values()))["speeds"]
        w.writerow(["output", "unit"] + [f"{sp['column']}={_cell(s)}" for s in speeds])
        for name, m in stats["max_vs_speed"].items():
            w.writerow([name, m["unit"]] + [_cell(v) for v in m["max"]])
        write_atomic(Path(outdir) / "max_vs_speed_table.csv", buf.getvalue())
    if stats["contact_envelopes"]:
        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["contact", "speed", "runs", "min_force_N", "max_force_N", "liftoff_events",
                    "runs_with_liftoff"])
        for name, e in stats["contact_envelopes"].items():
            groups = [("all", e)] + list((e.get("by_speed") or {}).items())
            for s, g in groups:
                w.writerow([name, s, g["runs"], _cell(g["min"]), _cell(g["max"]),
                            g["liftoff_events"], g["runs_with_liftoff"]])
        write_atomic(Path(outdir) / "contact_envelopes.csv", buf.getvalue())


def write_plots(outdir: Path, stats: dict) -> list[Path]:
    """PNG plots of the statistics, written atomically; returns their paths. Drawn without
    pyplot and without touching the backend (:mod:`vbgen.study.plotkit`), so a notebook keeps
    its own and Dask workers may plot."""
    from .plotkit import legend, line_style, new_figure, png_bytes, pretty_unit, sci_y

    written: list[Path] = []
    folder = Path(outdir) / "plots"

    def save(fig, name: str) -> None:
        write_atomic(folder / name, png_bytes(fig))
        written.append(folder / name)

    sp = stats.get("speed_axis")
    if stats["daf"]:
        names = list(stats["daf"])
        fig = new_figure(max(5, 1.2 * len(names) + 2), 4)
        ax = fig.subplots()
        means = [stats["daf"][n]["mean"] for n in names]
        stds = [stats["daf"][n]["std"] or 0.0 for n in names]
        p95 = [stats["daf"][n]["p95"] for n in names]
        x = range(len(names))
        ax.errorbar(x, means, yerr=stds, fmt="o", capsize=4, label="mean ± std")
        ax.plot(x, p95, "v", label="95th percentile")
        ax.set_xticks(list(x), names, rotation=30, ha="right")
        ax.set_ylabel("DAF = 1 + I (eq. 37)")
        ax.set_title("Dynamic amplification per output point")
        ax.legend()
        save(fig, "daf.png")
    if stats["max_vs_speed"] and sp:
        names = list(stats["max_vs_speed"])
        fig = new_figure(6, 0.4 + 2.4 * len(names))
        axes = fig.subplots(len(names), 1, squeeze=False)
        for ax, name in zip(axes[:, 0], names):
            m = stats["max_vs_speed"][name]
            ax.plot(m["speeds"], m["mean"], "o-", label="mean over runs")
            ax.fill_between(m["speeds"], m["min"], m["max"], alpha=0.25, label="min–max")
            ax.set_ylabel(f"max |{name}| ({pretty_unit(m['unit'])})")
            sci_y(ax)
        axes[-1, 0].set_xlabel(f"{sp['column']} ({pretty_unit(sp['unit'])})")
        axes[0, 0].legend()
        save(fig, "max_vs_speed.png")
    if stats["contact_envelopes"] and sp:
        envelopes = stats["contact_envelopes"]
        fig = new_figure(6 if len(envelopes) <= 6 else 8.5, 4)
        ax = fig.subplots()
        # one colour per contact (tab10, then dashed ...): max ▲ solid, min ▼ thin
        for i, (name, e) in enumerate(envelopes.items()):
            by = e.get("by_speed") or {}
            s = [float(k) for k in by]
            style = line_style(i)
            ax.plot(s, [by[k]["max"] for k in by], marker="^", label=f"{name}", **style)
            ax.plot(s, [by[k]["min"] for k in by], marker="v", lw=0.8, color=style["color"],
                    ls=style["ls"])
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set_xlabel(f"{sp['column']} ({pretty_unit(sp['unit'])})")
        ax.set_ylabel("contact force (N)")
        ax.set_title("Contact-force envelopes, + pressing (▲ max, ▼ min; below 0: lift-off)",
                     fontsize=9)
        legend(ax, len(envelopes))
        save(fig, "contact_envelope.png")
    return written
