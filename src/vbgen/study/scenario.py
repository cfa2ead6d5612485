"""The scenario file of ``vbgen simulate`` (format: docs/scenario-format.md).

:func:`load_scenario` reads a scenario YAML (or the same content as a dict), validates every
key and collects every mistake as a :class:`~vbgen.errors.Problem` (file, line, key, fix),
raised together as one :class:`~vbgen.errors.InputError`. Then it builds what a run needs:
the bridge model and its lanes, each vehicle (a generated module — compiled on demand from a
vehicle YAML and cached by the file's hash — with parameters, lane, start, speed law and
direction), the roughness profile, the integrator with a checked time step, the end time and
the output requests. The result is a :class:`Scenario`.

Vehicle YAML files are compiled into a cache package ``vbgen_cache`` (modules ``v_<hash>``) in
the folder ``$VBGEN_CACHE_DIR`` (default ``~/.cache/vbgen``) and loaded by dotted name (numba's
cache needs that; docs/architecture.md). Which modules may load and how they are checked and
repaired: :mod:`vbgen.study.modules`.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError, Problem
from ..validate import boolean, is_number, label, number, travel_direction, unknown_keys, vector
from ..yamlio import Node, load_yaml
from ..coupled.coupling import SpeedLaw, Vehicle
# the vehicle modules a scenario may load, and the cache (moved there; imported here for the
# functions below and for callers of the old names)
from .modules import (_cache_root, _imported_module, _selfcheck_cached, compiled_module,  # noqa: F401
                      entry_module)
from .comfort import comfort_section, resolve_comfort

TOP_KEYS = {"description", "bridge", "damping", "vehicles", "roughness", "integrator", "solver",
            "end", "outputs", "bridge_modes", "static_run", "comfort", "contact", "traffic"}
VEHICLE_KEYS = {"name", "vehicle", "module", "force", "parameters", "lane", "start", "offset",
                "speed", "speed_kmh", "acceleration", "direction"}
INTEGRATOR_KEYS = {"method", "dt", "theta", "beta", "gamma", "alpha", "load"}
END_KEYS = {"time", "last_axle_past_bridge_end", "tail"}
OUTPUT_KEYS = {"bridge", "points", "vehicle", "body_points", "contact_forces", "sections",
               "reactions", "members", "links", "envelopes", "field"}
SOLVER_NAMES = ("fast", "reference", "modal")

#: The most bridge modes ``bridge_modes`` may ask the time step to resolve (each costs three
#: modes of the modal solve).
MAX_BRIDGE_MODES = 1000

#: Steps per period of the highest vehicle / bridge frequency of interest when dt is not given
#: (Wilson-θ: 1 % period error at about T/21, docs/integrators.md).
DEFAULT_ACCURACY = 0.01


@dataclass
class BridgeOutput:
    """A bridge output: a linear functional ``row`` (sparse 1 × ndof) of the free DOFs."""

    name: str
    row: Any
    unit: str
    label: str
    static: bool = True     # has a static companion (vertical/rotational displacement)


@dataclass
class PointOutput:
    """A point on a vehicle body: its motion along x, y or z from the body's DOFs (the ones
    constraints eliminate included, through q_full = T q), as coefficients over the vehicle's
    independent DOFs."""

    name: str
    vehicle: int
    coeffs: np.ndarray      # (nv,) such that value = coeffs · q
    unit: str = "m"


@dataclass
class Scenario:
    """Everything a run needs, built from a validated scenario file."""

    file: str
    base_dir: Path
    description: str
    bridge: Any
    lanes: dict
    vehicles: list
    roughness: Any
    integrator: Any
    method: str
    solver: str
    solver_options: dict
    n_steps: int
    t_end: float
    bridge_outputs: list
    point_outputs: list
    vehicle_outputs: list      # (vehicle index, index in the vehicle's full_dof_names, name)
    contact_forces: bool
    static_run: bool
    dt_check: Any = None
    warnings: list = field(default_factory=list)
    frequencies: dict = field(default_factory=dict)
    #: Section forces, reactions, member and link forces (a ForceSet, or None): docs/section-forces.md
    forces: Any = None
    #: The stations of the girder-line envelopes (a ForceSet, or None) and their Envelopes
    envelope_forces: Any = None
    envelopes: list = field(default_factory=list)
    #: ``outputs.field``: the nodal displacement field at an interval (study/field_record.py)
    field_output: Any = None
    #: What the scenario was read from, for the run's provenance (docs/provenance.md):
    #: {"mapping": the scenario as read, "base_dir": its folder, "files": [(role, path)] of
    #: every input file the load read}; see :func:`_input_record`
    inputs: dict = field(default_factory=dict)
    #: ``comfort:``: the ISO 2631-1 comfort points, resolved on their vehicles
    #: (vbgen.study.comfort.RunComfortPoint; docs/comfort.md)
    comfort: list = field(default_factory=list)
    #: ``contact:``: the tyre contact model, "linear" (the paper's) or "unilateral", and the
    #: solves a step may take before its contact set settles (docs/contact.md)
    contact: str = "linear"
    contact_max_iterations: int = 20
    #: ``traffic:``: the realised stream of vehicles (vbgen.study.traffic_run.TrafficRun), whose
    #: vehicles join and leave during the run; ``vehicles`` is then empty (docs/traffic.md)
    traffic: Any = None


# ---------------------------------------------------------------------------------------------

#: Bridge models loaded in this process, by (resolved path, SHA-256 of the file's bytes): a large
#: bridge YAML takes seconds to read, and a study or an in-process sweep runs one file many
#: times. Only models without a scenario ``damping:`` override are shared (that override sets
#: C on the model); a Scenario's bridge must therefore be treated as read-only.
_BRIDGE_CACHE: dict[tuple[str, str], Any] = {}
_BRIDGE_CACHE_SIZE = 2


#: What a scenario derives from its bridge model alone (the lanes, the lowest modes), kept with
#: the model while it lives: a study runs many scenarios on one loaded model.
_DERIVED: "weakref.WeakKeyDictionary[Any, dict]" = weakref.WeakKeyDictionary()


def shared_bridge(path: str | Path):
    """The bridge model of ``path``, loaded once per process while the file is unchanged.

    The same object is returned to every caller: do not modify it (copy it, or load it with
    :func:`vbgen.bridge.load_bridge`, to change its damping).
    """
    from ..bridge import load_bridge
    from ..yamlio import file_hash

    key = (str(Path(path).resolve()), file_hash(path))
    model = _BRIDGE_CACHE.get(key)
    if model is None:
        model = load_bridge(path)       # problems of the bridge file are its own InputError
        while len(_BRIDGE_CACHE) >= _BRIDGE_CACHE_SIZE:
            _BRIDGE_CACHE.pop(next(iter(_BRIDGE_CACHE)))
        _BRIDGE_CACHE[key] = model
    return model


def load_scenario(scenario, *, base_dir=None, solver: str | None = None) -> Scenario:
    """Validate and build a scenario (path to a YAML file, or a dict with the same content).

    Paths in the scenario are relative to the file's folder (or ``base_dir`` for a dict).
    ``solver`` overrides the file's choice. Raises :class:`InputError` with every problem.

    Three rounds, each raising every problem it found before the next starts (a later round
    needs what the earlier one built): the file's sections → the vehicles on their lanes → the
    time step, the end time and the outputs.
    """
    root, file, base = _read_root(scenario, base_dir)
    problems: list[Problem] = []
    warnings: list[str] = []
    unknown_keys(root, TOP_KEYS, problems, "the scenario")

    # -- read every section (the order is the order the problems are reported in) ------------
    bridge, lanes = _bridge_section(root, base, problems)
    rnode, rspec = _roughness_section(root, base, problems)
    tspec = _traffic_section(root, base, lanes, bridge is not None, problems)
    vehicle_specs = ([] if _has(root, "traffic")
                     else _vehicles_section(root, base, lanes, bridge is not None, problems))
    inode, method, iparams, dt = _integrator_section(root, problems)
    solver_name, solver_options = _solver_section(root, problems)
    if solver is not None and solver != solver_name:
        # another solver than the file's: the file's options are those of its own solver
        solver_name, solver_options = solver, {}
    end = _end_section(root, problems)
    bridge_modes = number(root, "bridge_modes", problems, integer=True, nonneg=True, default=3,
                          unit="the number of bridge modes the time step must resolve")
    if bridge_modes > MAX_BRIDGE_MODES:
        problems.append(root.problem(f"bridge_modes = {bridge_modes} is more modes than a time "
                                     f"step needs to resolve (at most {MAX_BRIDGE_MODES})",
                                     "give the few lowest modes that matter, e.g. bridge_modes: 3",
                                     key="bridge_modes"))
        bridge_modes = 3
    _description_problems(root, problems)
    contact = _contact_section(root, problems)
    onode = _outputs_node(root, problems)
    comfort_points = comfort_section(root, problems)
    if problems:
        raise InputError(problems)

    # -- build the vehicles on their lanes and the road ---------------------------------------
    roughness = _build_roughness(rnode, rspec, lanes)
    vehicles = _build_vehicles(vehicle_specs, lanes, roughness, file, problems)
    traffic = _build_traffic(tspec, lanes, roughness, problems)
    if problems:
        raise InputError(problems)

    # -- time step, end time, outputs ----------------------------------------------------------
    freqs, bridge_f, integ, chk, dt, t_end, n_steps = _run_length(
        vehicles, traffic, roughness, bridge, bridge_modes, end, (method, iparams, dt, inode),
        root, warnings)
    (bridge_outputs, point_outputs, vehicle_outputs, contact_forces, forces, envelope_forces,
     envelopes) = _outputs(onode, bridge, lanes, vehicles, problems)
    from .field_record import parse_field
    field_output = parse_field(onode, bridge, dt, n_steps, problems)
    comfort = resolve_comfort(comfort_points, vehicles, problems, file, root.key_line("comfort"))
    static_run = (boolean(root, "static_run", problems, default=traffic is None)
                  if root.is_map() else True)
    if onode is not None and not problems:
        problems.extend(_summary_key_problems(onode, bridge_outputs, point_outputs,
                                              vehicle_outputs, vehicles, contact_forces, forces))
        n_forces = len(forces.quantities) if forces is not None else 0
        _check_steps(t_end, dt, vehicles, root, inode, n_outputs=len(bridge_outputs) + n_forces)
    if problems:
        raise InputError(problems)
    desc = root.value.get("description", "") if root.is_map() else ""
    sc = Scenario(file, base, str(desc or ""), bridge, lanes, vehicles, roughness, integ, method,
                  solver_name, solver_options, n_steps, n_steps * dt, bridge_outputs,
                  point_outputs, vehicle_outputs, contact_forces, static_run, chk, warnings,
                  {"vehicles_hz": freqs, "bridge_hz": bridge_f}, forces, envelope_forces,
                  envelopes)
    sc.field_output = field_output
    sc.traffic = traffic
    sc.inputs = _input_record(scenario, root, base, bridge)
    sc.comfort = comfort
    sc.contact, sc.contact_max_iterations = _contact_vehicles(contact, vehicles, root, file,
                                                              traffic)
    return sc


def _run_length(vehicles: list, traffic, roughness, bridge, bridge_modes: int, end: dict,
                integrator: tuple, root: Node, warnings: list) -> tuple:
    """The frequencies of interest, the integrator and its step, the end time and the steps
    (freqs, bridge_f, integ, chk, dt, t_end, n_steps), every vehicle checked to stay on its
    lane (a stream's: to join on its lane's approach and leave it past the deck)."""
    method, iparams, dt, inode = integrator
    moving = vehicles if traffic is None else traffic.vehicles
    freqs, bridge_f = _frequencies(moving, bridge, bridge_modes)
    _check_damping(bridge, bridge_f, root)
    t_end = _end_time(end, moving, root)
    if traffic is not None:        # a stream's vehicles: the highest frequency of each type
        from .traffic_run import type_frequencies
        freqs = type_frequencies(traffic, freqs)
    if dt is not None:        # a dt of 1e-300 is refused before an integrator is made of it
        _check_steps(t_end, dt, vehicles, root, inode)
    integ, chk, dt = _time_step(freqs, bridge_f, method, iparams, dt, inode, root, warnings)
    _check_steps(t_end, dt, vehicles, root, inode)
    n_steps = max(int(math.ceil(t_end / dt - 1e-9)), 1)
    if traffic is None:
        _check_runs_stay_on_lane(vehicles, roughness, n_steps, dt, t_end, root)
    else:
        from .traffic_run import plan
        plan(traffic, dt, n_steps, root.get("traffic"))
    return freqs, bridge_f, integ, chk, dt, t_end, n_steps


def _has(root: Node, key: str) -> bool:
    return root.is_map() and root.has(key)


def _traffic_section(root: Node, base: Path, lanes: dict, have_bridge: bool, problems):
    """``traffic:`` → its TrafficSpec (vbgen.study.traffic), or None; with it, ``vehicles:``
    and the features a stream does not take are problems."""
    if not _has(root, "traffic"):
        return None
    from .traffic import parse_traffic
    from .traffic_run import unsupported_problems
    if root.has("vehicles"):
        problems.append(root.problem("both 'vehicles' and 'traffic'",
                                     "give the vehicles either as a list (vehicles:) or as a "
                                     "stream (traffic:), not both", key="vehicles"))
    unsupported_problems(root, problems)
    return parse_traffic(root, base, lanes, have_bridge, problems)


def _build_traffic(tspec, lanes: dict, roughness, problems):
    """The realised stream of ``tspec`` (vbgen.study.traffic_run.TrafficRun), or None."""
    if tspec is None:
        return None
    from .traffic import realise
    from .traffic_run import TrafficRun, stream_vehicles
    rows = realise(tspec, lanes, problems)
    if not rows:
        return None
    return TrafficRun(tspec, rows, stream_vehicles(rows, tspec, lanes, roughness))


def _description_problems(root: Node, problems) -> None:
    """``description:`` must be a text."""
    if root.has("description") and not isinstance(root.value["description"], (str, type(None))):
        problems.append(root.problem("'description' must be a text",
                                     "write description: \"what this run is for\"",
                                     key="description"))


def _contact_section(root: Node, problems) -> tuple[str, int]:
    """``contact:`` (``linear`` | ``unilateral``, or {model, max_iterations}) → (model, the
    solves a step may take); docs/scenario-format.md, docs/contact.md."""
    from ..coupled.contact import MAX_ITERATIONS, MODELS
    cnode = root.get("contact") if root.is_map() else None
    if cnode is None:
        return "linear", MAX_ITERATIONS
    model, limit = cnode.value, MAX_ITERATIONS
    if cnode.is_map():
        unknown_keys(cnode, {"model", "max_iterations"}, problems, "contact")
        model = cnode.value.get("model", "linear")
        got = number(cnode, "max_iterations", problems, integer=True, positive=True,
                     unit="the solves one step may take until its tyre contact set settles")
        limit = MAX_ITERATIONS if got is None else int(got)
    if not isinstance(model, str) or model not in MODELS:
        node = cnode.get("model") if cnode.is_map() and cnode.has("model") else cnode
        problems.append(node.problem(f"unknown contact model {model!r}",
                                     f"use one of {', '.join(MODELS)} (contact: unilateral lets "
                                     "a tyre leave the road; docs/contact.md)"))
        model = "linear"
    return model, limit


def _contact_vehicles(contact: tuple[str, int], vehicles: list, root: Node, file: str,
                      traffic=None):
    """The scenario's contact model after checking that ``unilateral`` can take every
    vehicle's contacts (each one tyre: docs/contact.md); of a traffic stream, one realised
    vehicle of each type of its mix."""
    from ..coupled.contact import tyre_problems
    model, limit = contact
    if model == "unilateral":
        bad = [p for v in vehicles for p in tyre_problems(v)]
        if traffic is not None:
            first = {}
            for row, veh in zip(traffic.rows, traffic.vehicles):
                first.setdefault(row.type, veh)
            bad += [f"traffic type {name!r}: {p}" for name, veh in first.items()
                    for p in tyre_problems(veh)]
        if bad:
            raise InputError([Problem(file, root.key_line("contact"), "contact",
                                      "contact: unilateral needs every contact to be one tyre "
                                      "(a spring, and a dashpot, between a vehicle point and "
                                      "the road): " + "; ".join(bad),
                                      "use contact: linear for these vehicles")])
    return model, limit


def _input_record(scenario, root: Node, base: Path, bridge) -> dict:
    """Every file this load read, for the run's provenance: the scenario file (when given as
    one), the bridge file and the files it names (Matrix Market import), each vehicle file and
    each vehicle module file of a ``module: {name, path}``, as (role, absolute path). Paths are
    made absolute without resolving symbolic links, so their layout relative to each other is
    the one the scenario's relative paths name. Called after every check passed."""
    import os

    def absolute(p) -> str:
        return os.path.normpath(os.path.abspath(os.fspath(p)))

    files: list[tuple[str, str]] = []
    if isinstance(scenario, (str, Path)):
        files.append(("scenario", absolute(scenario)))
    bpath = absolute(base / str(root.value["bridge"]))
    files.append(("bridge", bpath))
    spec = getattr(bridge, "spec", None)
    for attr in ("mass_path", "stiffness_path", "dof_map_path", "nodes_path", "deck_nodes_path",
                 "transform_path"):
        p = getattr(spec, attr, None) if spec is not None else None
        if p is not None:      # relative to the bridge file, as the bridge file names it
            rel = os.path.relpath(p, spec.base_dir)
            files.append((f"bridge.{attr[:-5]}", absolute(Path(bpath).parent / rel)))
    for k, item in enumerate(root.value.get("vehicles") or []):
        if not isinstance(item, dict):
            continue
        if isinstance(item.get("vehicle"), str):
            files.append((f"vehicles[{k}].vehicle", absolute(base / item["vehicle"])))
        mod = item.get("module")
        if isinstance(mod, dict) and isinstance(mod.get("path"), str):
            files.append((f"vehicles[{k}].module",
                          absolute(base / mod["path"] / f"{mod.get('name')}.py")))
    return {"mapping": root.plain(), "base_dir": absolute(base), "files": files}


def _outputs(onode: Node | None, bridge, lanes: dict, vehicles: list, problems) -> tuple:
    """Every output the ``outputs:`` mapping asks for: (bridge outputs, body points, vehicle
    DOFs, contact forces on/off, force ForceSet or None, envelope ForceSet or None, envelopes)."""
    bridge_outputs, point_outputs, vehicle_outputs = [], [], []
    if onode is None:
        return bridge_outputs, point_outputs, vehicle_outputs, True, None, None, []
    _parse_outputs(onode, bridge, lanes, vehicles, bridge_outputs, point_outputs,
                   vehicle_outputs, problems)
    contact_forces = boolean(onode, "contact_forces", problems, default=True)
    from .force_outputs import parse_envelopes, parse_force_outputs
    taken = {o.name for o in bridge_outputs}
    forces = parse_force_outputs(onode, bridge, lanes, problems, taken)
    envelope_forces, envelopes = parse_envelopes(onode, bridge, lanes, problems, taken)
    return (bridge_outputs, point_outputs, vehicle_outputs, contact_forces, forces,
            envelope_forces, envelopes)


# -- the sections of the file ----------------------------------------------------------------

def _read_root(scenario, base_dir) -> tuple[Node, str, Path]:
    """(root node, file name for messages, folder paths are relative to) of a scenario given
    as a path or a dict; an InputError at once if it is not a mapping (nothing else can be
    checked then)."""
    if isinstance(scenario, (str, Path)):
        root = load_yaml(scenario)
        file = str(scenario)
        base = Path(base_dir) if base_dir is not None else Path(scenario).resolve().parent
    elif isinstance(scenario, dict):
        file = "<scenario>"
        root = Node(file, scenario, "", None)
        base = Path(base_dir) if base_dir is not None else Path.cwd()
    else:
        raise TypeError("scenario must be a path or a dict")
    if not root.is_map():
        raise InputError(root.problem("a scenario must be a mapping",
                                      "write keys bridge:, vehicles:, ... (docs/scenario-format.md)"))
    return root, file, base


def _bridge_section(root: Node, base: Path, problems) -> tuple[Any, dict]:
    """``bridge:`` (and ``damping:``) → (bridge model or None after a problem, its lanes by
    name)."""
    bnode = root.get("bridge")
    if bnode is None:
        problems.append(root.problem("no bridge file", "add bridge: path/to/bridge.yaml"))
        return None, {}
    if not isinstance(bnode.value, str):
        problems.append(bnode.problem("'bridge' must be a file path", "write bridge: bridge.yaml"))
        return None, {}
    bpath = base / bnode.value
    if not bpath.is_file():
        problems.append(bnode.problem(f"bridge file {bnode.value!r} not found (looked in {base})",
                                      "check the path; it is relative to the scenario file"))
        return None, {}
    from ..bridge import load_bridge
    from ..road.lanes import build_lanes
    # problems of the bridge file are its own InputError; a damping override changes the
    # model, so that one gets a model of its own
    dnode = root.get("damping")
    bridge = shared_bridge(bpath) if dnode is None else load_bridge(bpath)
    lanes = _DERIVED.setdefault(bridge, {}).get("lanes")
    if lanes is None:          # built once per model: they depend on the bridge only
        lanes = _DERIVED[bridge]["lanes"] = {lane.name: lane for lane in build_lanes(bridge)}
    _damping_override(dnode, bridge, problems)
    return bridge, lanes


def _roughness_section(root: Node, base: Path, problems) -> tuple[Node | None, Any]:
    """``roughness:`` → (its node, its parsed spec), both None when the road is smooth; a
    measured ``file:`` in it is read relative to ``base``."""
    rnode = root.get("roughness")
    rspec = None
    if rnode is not None:
        from ..road.roughness import parse_roughness
        try:
            rspec = parse_roughness(rnode, base)
        except InputError as exc:
            problems.extend(exc.problems)
    return rnode, rspec


def _vehicles_section(root: Node, base: Path, lanes: dict, have_bridge: bool,
                      problems) -> list[dict]:
    """``vehicles:`` → one spec per valid entry (:func:`_parse_vehicle`), names unique."""
    vnode = root.get("vehicles")
    if vnode is None or not vnode.is_list() or not vnode.value:
        problems.append((vnode or root).problem("no vehicles", "add vehicles: [{vehicle: car.yaml, "
                                                "lane: lane1, start: 0.0, speed: 20.0}]"))
        return []
    from .. import limits
    too_many = limits.exceeded("vehicles", len(vnode.value), file=vnode.file, line=vnode.line,
                               key=vnode.path)
    if too_many is not None:
        problems.append(too_many)
        return []
    specs, names = [], set()
    for k, item in enumerate(vnode.elements()):
        spec = _parse_vehicle(item, k, base, lanes, have_bridge, problems)
        if spec is None:
            continue
        if spec["name"] in names:
            problems.append(item.problem(f"vehicle name {spec['name']!r} is used twice",
                                         "give every vehicle a unique name", key="name"))
        names.add(spec["name"])
        specs.append(spec)
    return specs


def _integrator_section(root: Node, problems) -> tuple[Node | None, str, dict, float | None]:
    """``integrator:`` → (its node, method, its parameters, dt or None to choose one)."""
    inode = root.get("integrator")
    method, iparams, dt = "wilson", {}, None
    if inode is None:
        return inode, method, iparams, dt
    if not inode.is_map():
        problems.append(inode.problem("'integrator' must be a mapping",
                                      "write integrator: {method: wilson, theta: 1.4, dt: 0.005}"))
        return inode, method, iparams, dt
    unknown_keys(inode, INTEGRATOR_KEYS, problems, "integrator")
    m = inode.get("method")
    method = str(m.value) if m is not None else "wilson"
    dt = number(inode, "dt", problems, positive=True)
    iparams = {k: inode.value[k] for k in inode.keys() if k not in ("method", "dt")}
    from ..solve.integrators import parameter_problems
    for key, msg, fix in parameter_problems(method, iparams):
        problems.append(inode.problem(msg, fix, key=key if inode.has(key) else None))
    return inode, method, iparams, dt


#: ``solver: {name: fast, correction: ...}``: the fast solver's Woodbury correction
#: (solvers.FastSolver; docs/scenario-format.md).
CORRECTIONS = ("auto", "direct", "iterative")


def _solver_section(root: Node, problems) -> tuple[str, dict]:
    """``solver:`` (a name, {name: modal, modes} or {name: fast, correction}) → (solver name,
    its options)."""
    solver_name, solver_options = "fast", {}
    snode = root.get("solver")
    if snode is None:
        return solver_name, solver_options
    if isinstance(snode.value, str):
        solver_name = snode.value
    elif snode.is_map():
        unknown_keys(snode, {"name", "modes", "correction"}, problems, "solver")
        solver_name = snode.value.get("name", "fast")
        modes = number(snode, "modes", problems, integer=True, positive=True,
                       unit="the number of bridge modes of the modal solver")
        if modes is not None:
            if solver_name == "modal":
                solver_options["n_modes"] = modes
            else:
                problems.append(snode.get("modes").problem(
                    f"'modes' is an option of the modal solver, not of {solver_name!r}",
                    "remove it, or set name: modal"))
        cnode = snode.get("correction")
        if cnode is not None:
            if solver_name != "fast":
                problems.append(cnode.problem(
                    f"'correction' is an option of the fast solver, not of {solver_name!r}",
                    "remove it, or set name: fast"))
            elif not isinstance(cnode.value, str) or cnode.value not in CORRECTIONS:
                problems.append(cnode.problem(
                    f"unknown correction {cnode.value!r}",
                    f"use one of {', '.join(CORRECTIONS)} (auto: the solver chooses)"))
            else:
                solver_options["correction"] = cnode.value
    else:
        solver_name = snode.value
    if not isinstance(solver_name, str) or solver_name not in SOLVER_NAMES:
        problems.append(snode.problem(f"unknown solver {solver_name!r}",
                                      f"use one of {', '.join(SOLVER_NAMES)}"))
    return solver_name, solver_options


def _end_section(root: Node, problems) -> dict:
    """``end:`` → the end conditions given ({time, last_axle_past_bridge_end, tail}, s or m)."""
    enode = root.get("end")
    end = {}
    if enode is None:
        return end
    if not enode.is_map():
        problems.append(enode.problem("'end' must be a mapping", "write end: {time: 3.0} or "
                                      "end: {tail: 1.0}"))
        return end
    unknown_keys(enode, END_KEYS, problems, "end")
    for key in END_KEYS:
        val = number(enode, key, problems, nonneg=key != "time", positive=key == "time")
        if val is not None:
            end[key] = val
    if "time" in end and len(end) > 1:
        problems.append(enode.problem("'time' with 'last_axle_past_bridge_end' or 'tail': the "
                                      "run would end at 'time' and ignore the others",
                                      "give end: {time: T} alone, or the vehicles' exit "
                                      "(last_axle_past_bridge_end, tail) without 'time'"))
    return end


def _outputs_node(root: Node, problems) -> Node | None:
    """The ``outputs:`` mapping (None if absent or not a mapping); its keys checked here, its
    entries once the vehicles exist (:func:`_parse_outputs`)."""
    onode = root.get("outputs")
    if onode is not None and not onode.is_map():
        problems.append(onode.problem("'outputs' must be a mapping",
                                      "write outputs: {bridge: [...], contact_forces: true}"))
        onode = None
    if onode is not None:
        unknown_keys(onode, OUTPUT_KEYS, problems, "outputs")
    return onode


# -- building the run --------------------------------------------------------------------------

def _build_roughness(rnode: Node | None, rspec, lanes: dict):
    """The roughness profile: smooth without ``roughness:``; a random one without its own
    ``length`` is made as long as the longest lane (same spacing), so no contact runs off it;
    events alone cover the longest lane. Events placed at a bridge end and ``limit_to`` take
    the deck's stations from the lanes (:func:`_deck_stations`)."""
    from ..road.roughness import build_profile, smooth_profile, with_length
    max_len = max(lane.length for lane in lanes.values()) if lanes else 0.0
    if rspec is None:
        return smooth_profile(math.inf)
    if not rnode.has("length") and rspec.psd != "smooth" and rspec.length < max_len:
        spacing = rspec.length / rspec.points
        n = int(math.ceil(max_len / spacing / 2.0)) * 2
        rspec = with_length(rspec, n * spacing, n)
    elif not rnode.has("length") and rspec.psd == "smooth" and rspec.events and max_len > 0:
        rspec = with_length(rspec, max_len)
    return build_profile(rspec, _deck_stations(rnode, rspec, lanes))


def _deck_stations(rnode: Node, rspec, lanes: dict) -> tuple[float, float] | None:
    """(bridge start, bridge end) lane stations for the roughness block: the lanes must agree
    when an event is placed from a bridge end or the block has ``limit_to`` (one profile
    serves every lane)."""
    needs = rspec.limit_to != "everywhere" or any(ev.bridge_end for ev in rspec.events)
    ends = {(lane.bridge_start, lane.bridge_end) for lane in lanes.values()}
    if not needs or not ends:
        return None
    if len(ends) > 1:
        raise InputError(rnode.problem(
            "the lanes put the bridge ends at different stations "
            f"({', '.join(f'{a:g}–{b:g} m' for a, b in sorted(ends))}), so a bridge end or "
            "limit_to means different places on one profile",
            "give the lanes the same 'approach', or place the events with 'at:'"))
    return ends.pop()


def _build_vehicles(specs: list[dict], lanes: dict, roughness, file: str, problems) -> list:
    """Each vehicle spec → a :class:`Vehicle` on its lane, its contacts checked to start on the
    lane and inside the lane's offsets."""
    vehicles = []
    for spec in specs:
        lane = lanes[spec["lane"]]
        veh = _make_vehicle(spec, lane, roughness, problems)
        if veh is None:
            continue
        _check_start(veh, lane, spec["node"], problems)
        try:
            lane.check_offsets(veh.offset + veh.direction * veh.cy)
        except InputError as exc:
            problems.extend(Problem(file, spec["node"].key_line("lane"),
                                    spec["node"].child_path("lane"), p.message, p.fix)
                            for p in exc.problems)
        vehicles.append(veh)
    return vehicles


def _make_vehicle(spec: dict, lane, roughness, problems) -> Vehicle | None:
    """The :class:`Vehicle` of one spec, or None after a problem (an unknown parameter, a
    module too old for this runtime)."""
    try:
        return Vehicle(spec["name"], spec["module"], lane, roughness, start=spec["start"],
                       speed=spec["speed"], direction=spec["direction"],
                       offset=lane.offset + spec["offset"], params=spec["parameters"])
    except KeyError as exc:
        problems.append(spec["node"].problem(str(exc).strip("'\""),
                                             f"use parameters of {spec['module'].__name__}: "
                                             f"{', '.join(spec['module'].PARAM_NAMES)}",
                                             key="parameters"))
    except ValueError as exc:          # a module too old for this runtime
        node = spec["node"]
        problems.append(node.problem(str(exc), "recompile the vehicle module with this "
                                     "vbgen, or give the vehicle file (vehicle: FILE.yaml) "
                                     "without 'module'",
                                     key="module" if node.has("module") else None))
    return None


def _check_start(veh, lane, node: Node, problems) -> None:
    """Every contact of ``veh`` must start on its lane (the approach counts)."""
    lo, hi = veh.travel_bounds()
    s_back = veh.start + veh.direction * (lo if veh.direction > 0 else hi)
    s_front = veh.start + veh.direction * (hi if veh.direction > 0 else lo)
    if min(s_back, s_front) < 0 or max(s_back, s_front) > lane.length:
        problems.append(node.problem(
            f"vehicle {veh.name!r} starts with contacts at s = {min(s_back, s_front):g} … "
            f"{max(s_back, s_front):g} m, outside lane {lane.name!r} (0 … {lane.length:g} m)",
            "move 'start' so that every axle is on the lane (the approach counts)", key="start"))


def _frequencies(vehicles: list, bridge, bridge_modes: int) -> tuple[dict, list]:
    """The frequencies of interest (Hz) the time step must resolve: each vehicle's highest
    and the bridge's lowest ``bridge_modes`` vertical or torsional ones."""
    freqs = {}
    for veh in vehicles:
        if veh.nv:
            import scipy.linalg
            w2 = scipy.linalg.eigh(veh.Kv, veh.Mv, eigvals_only=True)
            freqs[veh.name] = float(np.sqrt(max(w2.max(), 0.0)) / (2 * math.pi))
    from ..coupled.coupling import highest_frequency_bound
    from ..solve.spectrum import FrequencyList
    # with them, a bound on the highest frequency of the whole model (bridge and vehicles,
    # tyres included), computed only if _time_step asks: for a conditionally stable method
    highest = lambda: highest_frequency_bound(getattr(bridge, "M", None),  # noqa: E731
                                              getattr(bridge, "K", None), vehicles)
    return freqs, FrequencyList(_bridge_frequencies(bridge, bridge_modes), highest=highest)


def _bridge_frequencies(bridge, bridge_modes: int) -> list[float]:
    """The lowest ``bridge_modes`` vertical or torsional frequencies (Hz) of the bridge (the
    modes a vertical load excites); [] if there are none or the modal solve fails."""
    if bridge_modes <= 0:
        return []
    try:
        n_modes = min(3 * bridge_modes, bridge.ndof - 1)
        if n_modes < 1:           # a one-DOF bridge: no modal solve to make (eigsh needs k < n)
            return []
        derived = _DERIVED.setdefault(bridge, {})
        res = derived.get(("modes", n_modes))
        if res is None:           # the same for every scenario on this model
            res = derived[("modes", n_modes)] = bridge.modal(n_modes)
        f_all = np.asarray(res.omega) / (2 * math.pi)
        keep = [k for k, ty in enumerate(res.types) if ty in ("vertical", "torsional")]
        return [float(f_all[k]) for k in (keep or range(len(f_all)))[:bridge_modes]]
    except (ArithmeticError, np.linalg.LinAlgError, RuntimeError):
        # the eigen solver did not converge (ARPACK's error is a RuntimeError): the vehicle
        # frequencies decide the step; a bad model (a mechanism, a limit) is an InputError
        # and propagates
        return []


def _time_step(freqs: dict, bridge_f: list, method: str, iparams: dict, dt: float | None,
               inode: Node | None, root: Node, warnings: list[str]):
    """(integrator, dt check, dt) for the given dt, or the largest accurate (and stable) one
    when dt is not given. An unstable step, or one beyond 1/(2 f_max), is an InputError at
    ``integrator.dt``; a step beyond the 1 % period-error limit only adds a warning.

    Accuracy is judged at the frequencies of interest; stability, for a conditionally stable
    method, at the highest frequency of the whole model (``bridge_f.highest_hz()``, a bound
    from :func:`vbgen.coupled.coupling.highest_frequency_bound`): the stiff modes nobody looks
    at grow all the same. An unconditionally stable method skips the bound and its cost."""
    from ..errors import SimulationError
    from ..solve.integrators import (check_dt, conditionally_stable, make_integrator,
                                     unconditional_fix)
    interest = [f for f in list(freqs.values()) + bridge_f if f > 0]
    if not interest:
        interest = [1.0]
    fmax = max(interest)
    dt_node = inode if inode is not None and inode.has("dt") else root
    f_model = None
    if conditionally_stable(method, **iparams):
        fix = f"use {unconditional_fix(method, **iparams)}"
        m_node = inode if inode is not None else root
        try:
            f_model = bridge_f.highest_hz() if hasattr(bridge_f, "highest_hz") else None
        except SimulationError as exc:
            raise InputError(m_node.problem(f"{exc}; the time step of a conditionally stable "
                                            "method cannot be checked", fix)) from None
        if f_model is not None and not math.isfinite(f_model):
            raise InputError(m_node.problem(
                f"integrator {method} ({', '.join(f'{k} = {v}' for k, v in iparams.items())}) is "
                "only conditionally stable, and the model has DOFs without mass (an infinite "
                "natural frequency, e.g. rotations of a lumped mass matrix): no time step is "
                "stable", fix, key="method" if m_node is inode and inode.has("method") else None))
        f_model = None if f_model is None else max(f_model, fmax)
    chk = check_dt(math.inf if dt is None else dt, interest, method, DEFAULT_ACCURACY, f_model,
                   **iparams)
    if dt is None:
        dt = chk.dt_limit
        chk = check_dt(dt, interest, method, DEFAULT_ACCURACY, f_model, **iparams)
    if chk.unstable:
        raise InputError(dt_node.problem(
            chk.message, f"use dt ≤ {chk.dt_stability:.4g} s, or "
            f"{unconditional_fix(method, **iparams)}", key="dt" if dt_node is inode else None))
    nyquist = 1.0 / (2.0 * fmax)
    if dt > nyquist:
        raise InputError(dt_node.problem(
            f"time step {dt:g} s exceeds the accuracy limit {nyquist:.4g} s = 1/(2·f_max): the "
            f"highest frequency of interest ({fmax:.4g} Hz) cannot be represented at all",
            f"use dt ≤ {chk.dt_accuracy:.4g} s (1 % period error) or at least below {nyquist:.4g} s",
            key="dt" if dt_node is inode else None))
    if chk.too_coarse:
        warnings.append(f"{chk.message}; the run goes on (dt ≤ {chk.dt_accuracy:.4g} s recommended)")
    return make_integrator(method, dt, **iparams), chk, dt


def _end_time(end: dict, vehicles: list, root: Node) -> float:
    """``end.time``, else the time the last axle of the last vehicle is
    ``last_axle_past_bridge_end`` metres past the bridge end, plus ``tail`` seconds."""
    if "time" in end:
        return end["time"]
    past = end.get("last_axle_past_bridge_end", 0.0)
    t_end = 0.0
    for veh in vehicles:
        lane = veh.lane
        lo, hi = veh.travel_bounds()
        if veh.direction > 0:
            dist = lane.bridge_end + past - (veh.start + lo)
        else:            # the rearmost contact (at s = start − d − lo) is the last off
            dist = (veh.start - lo) - (lane.bridge_start - past)
        t_leave = veh.speed.time_to(max(dist, 0.0))
        if not math.isfinite(t_leave):
            raise InputError(root.problem(f"vehicle {veh.name!r} never leaves the bridge "
                                          "(it stops)", "give end: {time: ...}"))
        t_end = max(t_end, t_leave)
    return t_end + end.get("tail", 0.0)


def _check_steps(t_end: float, dt: float, vehicles: list, root: Node, inode: Node | None,
                 n_outputs: int = 0) -> None:
    """The number of steps and of recorded values (steps × (the vehicles' DOFs and contacts,
    and four histories of each of ``n_outputs`` bridge outputs)) within :mod:`vbgen.limits`,
    before any allocation."""
    from .. import limits
    steps = t_end / dt
    enode = root.get("end") or root
    where = dict(file=root.file, line=enode.line, key=enode.path)
    what = f"t_end = {t_end:g} s at dt = {dt:g} s"
    problem = limits.exceeded("steps", steps, what=what, **where)
    if problem is None:
        width = sum(3 * v.nv + v.nc for v in vehicles) + 4 * max(n_outputs, 1)
        problem = limits.exceeded("history_values", steps * width, what=f"{what}, {width} "
                                  "recorded columns", **where)
    if problem is not None:
        raise InputError(problem)


def _check_damping(bridge, bridge_f: list, root: Node) -> None:
    """The bridge's Rayleigh damping ζ(ω) = α/(2ω) + βω/2 must stay below critical (ζ < 1) at
    the lowest modes a run resolves: an α or β a thousand times too large (a unit slip) would
    damp the response away and report a tiny deflection as complete. The high modes are left
    alone: Rayleigh damping always over-damps them."""
    alpha, beta = getattr(bridge, "rayleigh_coefficients", (0.0, 0.0)) or (0.0, 0.0)
    for f in bridge_f:
        w = 2 * math.pi * f
        zeta = alpha / (2 * w) + beta * w / 2 if w > 0 else 0.0
        if zeta >= 1.0:
            dnode = root.get("damping")
            where = (dnode.problem if dnode is not None else root.problem)
            raise InputError(where(
                f"the bridge's damping (alpha = {alpha:g} 1/s, beta = {beta:g} s) gives the "
                f"mode at {f:.4g} Hz a damping ratio of {zeta:.3g} (critical is 1): the bridge "
                "would barely move", "check alpha and beta (a few percent of critical, e.g. "
                "damping: {frequencies: [f1, f2], ratios: [0.02, 0.02]}) in the scenario's "
                f"damping: or the bridge file {bridge.file}"))


def _check_runs_stay_on_lane(vehicles: list, roughness, n_steps: int, dt: float, t_end: float,
                             root: Node) -> None:
    """Every contact must stay on its lane and on the roughness profile for the whole run
    (one step beyond the last, which the integrator looks at)."""
    for veh in vehicles:
        d_end = veh.speed.at(n_steps * dt + dt)[0]
        lo, hi = veh.travel_bounds()
        far = veh.start + veh.direction * (d_end + (hi if veh.direction > 0 else -lo))
        if not roughness.smooth and far > roughness.length and getattr(roughness, "measured", None):
            roughness.check_covers(far, f"vehicle {veh.name!r}")   # at the file's last line
        if far > veh.lane.length + 1e-9 or far < -1e-9 or (
                not roughness.smooth and far > roughness.length):
            raise InputError(root.problem(
                f"vehicle {veh.name!r} runs off lane {veh.lane.name!r} (or the roughness profile) "
                f"before the end t = {t_end:g} s (a contact reaches s = {far:g} m)",
                "lengthen the lane's 'exit' in the bridge file, or end earlier (end: {time: ...})"))


def _damping_override(node: Node | None, bridge, problems) -> None:
    """``damping:`` replaces the bridge file's Rayleigh damping (eq. 1): {alpha, beta} or
    {frequencies: [f1, f2] (Hz), ratios: [ζ1, ζ2]}."""
    if node is None:
        return
    if not node.is_map():
        problems.append(node.problem("'damping' must be a mapping",
                                     "write damping: {frequencies: [4, 40], ratios: [0.02, 0.02]}"))
        return
    unknown_keys(node, {"alpha", "beta", "frequencies", "ratios"}, problems, "damping")
    if node.has("frequencies") or node.has("ratios"):
        f, z = node.value.get("frequencies"), node.value.get("ratios")
        ok = all(isinstance(x, list) and len(x) == 2 and all(is_number(v) and v > 0 for v in x)
                 for x in (f, z))
        if not ok or f[0] == f[1] or max(z) >= 1:
            problems.append(node.problem("frequencies must be two different positive numbers "
                                         "(Hz) and ratios two numbers in (0, 1)",
                                         "write frequencies: [4.0, 40.0], ratios: [0.02, 0.02]"))
            return
        try:
            bridge.rayleigh(frequencies=tuple(f), ratios=tuple(z),
                            where=(node.file, node.line, node.path))
        except InputError as exc:      # e.g. ratios that would make α or β negative
            problems.extend(exc.problems)
    else:
        a = number(node, "alpha", problems, nonneg=True, default=0.0)
        b = number(node, "beta", problems, nonneg=True, default=0.0)
        if a is not None and b is not None:
            bridge.rayleigh(a, b, where=(node.file, node.line, node.path))


# -- one vehicle -------------------------------------------------------------------------------

def _parse_vehicle(item: Node, k: int, base: Path, lanes: dict, have_bridge: bool, problems):
    """One ``vehicles:`` entry → dict (module imported/compiled), or None after problems."""
    if not item.is_map():
        problems.append(item.problem("a vehicle must be a mapping",
                                     "write {vehicle: car.yaml, lane: lane1, start: 0, speed: 20}"))
        return None
    n0 = len(problems)
    unknown_keys(item, VEHICLE_KEYS, problems, "a vehicle")
    name = label(item, "name", f"vehicle{k + 1}", problems)
    module = _vehicle_module(item, base, problems)
    lnode = item.get("lane")
    if lnode is None:
        problems.append(item.problem("no lane", "add lane: <a lane name of the bridge file>"))
    elif not isinstance(lnode.value, (str, int)) or isinstance(lnode.value, bool):
        problems.append(lnode.problem(f"'lane' must be a lane name, got {lnode.value!r}",
                                      "write lane: <a lane name of the bridge file>"))
    elif have_bridge and str(lnode.value) not in lanes:
        problems.append(lnode.problem(f"no lane {lnode.value!r} in the bridge file",
                                      f"use one of: {', '.join(lanes) or '(the bridge has no lanes:)'}"))
    start = number(item, "start", problems)
    if start is None and not item.has("start"):
        problems.append(item.problem("no start position", "add start: <s of the vehicle origin "
                                     "along the lane at t = 0, m>"))
    offset = number(item, "offset", problems, default=0.0)
    speed = _vehicle_speed(item, problems)
    direction = travel_direction(item, problems)
    params = _vehicle_parameters(item, module, problems)
    if len(problems) == n0 and module is not None and len(module.PARAM_DEFAULTS):
        problems.extend(_physical_problems(item, base, module, params, name))
    if len(problems) > n0 or module is None:
        return None
    return {"name": name, "module": module, "lane": str(lnode.value), "start": start,
            "offset": offset, "speed": speed, "direction": direction, "parameters": params,
            "node": item}


def _vehicle_module(item: Node, base: Path, problems):
    """The vehicle of an entry: a moving force (``force``), the module compiled from its
    ``vehicle`` file, or its generated ``module`` (checked against the file when both are
    given); None after a problem."""
    mnode, ynode = item.get("module"), item.get("vehicle")
    if item.has("force"):  # a moving constant force (N, pressing down), e.g. Frýba's problem
        force = number(item, "force", problems)
        if mnode is not None or ynode is not None:
            problems.append(item.problem("'force' with 'vehicle' or 'module'",
                                         "give either a moving force or a vehicle", key="force"))
            return entry_module(item, base, problems, "")
        if force is not None:
            from ..coupled.coupling import MatrixVehicle
            return MatrixVehicle.moving_force(force)
        return None
    return entry_module(item, base, problems, "add vehicle: path/to/vehicle.yaml, "
                        "module: vbgen_generated.<name> or force: <N>")


def _physical_problems(item: Node, base: Path, module, params: dict, name: str) -> list:
    """The vehicle at the scenario's parameters must be physical: the vehicle file's own checks
    with the overrides (when the entry gives the file), then the assembled matrices
    (:mod:`vbgen.study.vehicle_checks`)."""
    from .vehicle_checks import file_problems, matrix_problems
    pnode = item.get("parameters") or item
    ynode = item.get("vehicle")
    if params and ynode is not None and (base / str(ynode.value)).is_file():
        found = file_problems(base / str(ynode.value), params, pnode)
        if found:
            return found
    p = np.array(module.PARAM_DEFAULTS, dtype=float)
    for key, value in params.items():
        p[list(module.PARAM_NAMES).index(key)] = value
    return matrix_problems(module, p, pnode, name)


def _vehicle_speed(item: Node, problems) -> SpeedLaw | None:
    """The speed law of an entry: ``speed`` (m/s) or ``speed_kmh``, then the ``acceleration``
    segments; None if the speed would turn negative."""
    u = number(item, "speed", problems, nonneg=True)
    ukmh = number(item, "speed_kmh", problems, nonneg=True)
    if u is not None and ukmh is not None:
        problems.append(item.problem("both 'speed' and 'speed_kmh'", "give one of them",
                                     key="speed_kmh"))
    if u is None and ukmh is None and not (item.has("speed") or item.has("speed_kmh")):
        problems.append(item.problem("no speed", "add speed: <m/s> or speed_kmh: <km/h>"))
    u = u if u is not None else (ukmh / 3.6 if ukmh is not None else 0.0)
    segments = []
    anode = item.get("acceleration")
    if anode is not None:
        if not anode.is_list():
            problems.append(anode.problem("'acceleration' must be a list of segments",
                                          "write acceleration: [{duration: 2.0, a: 1.5}]"))
        else:
            for seg in anode.elements():
                if not seg.is_map() or set(seg.keys()) != {"duration", "a"}:
                    problems.append(seg.problem("a segment needs exactly 'duration' (s) and 'a' (m/s²)",
                                                "write {duration: 2.0, a: 1.5}"))
                    continue
                dur = number(seg, "duration", problems, positive=True)
                a = number(seg, "a", problems)
                if dur is not None and a is not None:
                    segments.append((dur, a))
    try:
        return SpeedLaw.piecewise(u, segments) if segments else SpeedLaw.constant(u)
    except ValueError as exc:
        problems.append((anode or item).problem(str(exc), "the speed must stay ≥ 0: shorten the "
                                                "braking segment or lower |a|"))
        return None


def _vehicle_parameters(item: Node, module, problems) -> dict[str, float]:
    """``parameters``: numbers overriding the vehicle's own, each one the module declares."""
    pnode = item.get("parameters")
    params: dict[str, float] = {}
    if pnode is None:
        return params
    if not pnode.is_map():
        problems.append(pnode.problem("'parameters' must be a mapping", "write parameters: {kv: 1.6e6}"))
        return params
    for key in pnode.keys():
        value = number(pnode, key, problems)
        if value is not None:
            params[key] = value
    if module is not None:
        for key in params:
            if key not in module.PARAM_NAMES:
                problems.append(pnode.problem(
                    f"vehicle has no parameter {key!r}",
                    f"use one of {', '.join(module.PARAM_NAMES)}", key=key))
    return params


_TRANSLATIONS = ("ux", "uy", "uz")
_DIRS = ("ux", "uy", "uz", "rx", "ry", "rz")


def _node_row(bridge, node: Node, key: str, problems):
    value = node.value.get(key)
    if not isinstance(value, (str, int)) or isinstance(value, bool):
        problems.append(node.problem(f"'{key}' must be a node id, got {value!r}",
                                     "give a node id of the bridge file", key=key))
        return None
    try:
        return bridge.node_index(value)
    except KeyError:
        problems.append(node.problem(f"no node {value!r} in the bridge", "give a node id of the "
                                     "bridge file", key=key))
        return None


def _parse_outputs(onode, bridge, lanes, vehicles, bridge_outputs, point_outputs,
                   vehicle_outputs, problems):
    """Bridge points (node + DOF, lane position, section pairs), vehicle DOFs, body points."""
    T = bridge.T.tocsr()
    names = set()

    def add(out):
        # bridge outputs of every kind share one namespace: they are columns of one array
        if out.name in names:
            problems.append(onode.problem(f"output name {out.name!r} used twice",
                                          "give every output a unique name"))
        names.add(out.name)
        bridge_outputs.append(out)

    for key in ("bridge", "points", "body_points"):
        node = onode.get(key)
        if node is not None and not node.is_list():
            problems.append(onode.problem(f"outputs.{key} must be a list of outputs, got "
                                          f"{type(node.value).__name__}",
                                          f"write {key}: [{{name: ..., ...}}, ...]", key=key))
            return
    vnode = onode.get("vehicle")
    if vnode is not None and not (vnode.is_list() or vnode.is_map()):
        problems.append(onode.problem("outputs.vehicle must be an output or a list of them",
                                      "write vehicle: {name: truck1, dof: tractor.z}",
                                      key="vehicle"))
        return
    bnode = onode.get("bridge")
    for k, item in enumerate(bnode.elements() if bnode is not None else []):
        _bridge_output(item, k, bridge, T, lanes, add, problems)
    pnode = onode.get("points")
    for item in (pnode.elements() if pnode is not None else []):
        _section_point(item, bridge, T, add, problems)
    by_name = {v.name: i for i, v in enumerate(vehicles)}
    items = [] if vnode is None else ([vnode] if vnode.is_map() else list(vnode.elements()))
    for item in items:
        vehicle_outputs.extend(_vehicle_output(item, vehicles, by_name, problems))
    bpnode = onode.get("body_points")
    for k, item in enumerate(bpnode.elements() if bpnode is not None else []):
        out = _body_point(item, k, vehicles, by_name, problems)
        if out is not None:
            point_outputs.append(out)


def summary_keys(bridge_outputs, point_outputs, vehicle_outputs, vehicles,
                 contact_forces: bool, forces=None) -> list[tuple[str, str]]:
    """(key, the output it belongs to) of every entry a run writes into summary.json's
    ``outputs`` (study/simulate.py writes exactly these keys)."""
    keys = []
    for q in (forces.quantities if forces is not None else []):
        keys += [(k, f"force output {q.name!r}") for k in (q.name, f"{q.name}.static")]
    for o in bridge_outputs:
        keys += [(k, f"bridge output {o.name!r}")
                 for k in (o.name, f"{o.name}.acceleration", f"{o.name}.static")]
    for _, _, lab in vehicle_outputs:
        keys += [(k, f"vehicle output {lab!r}") for k in (lab, f"{lab}.acceleration")]
    for p in point_outputs:
        keys += [(k, f"body point {p.name!r}") for k in (p.name, f"{p.name}.acceleration")]
    if contact_forces:
        keys += [(f"{v.name}/{c}", f"the contact force of {v.name!r}") for v in vehicles
                 for c in v.contact_names]
    return keys


def _summary_key_problems(onode: Node, bridge_outputs, point_outputs, vehicle_outputs, vehicles,
                          contact_forces: bool, forces=None) -> list[Problem]:
    """Two outputs whose entries in summary.json would have the same key (one would overwrite
    the other): a problem for each collision."""
    owner: dict[str, str] = {}
    out = []
    for key, who in summary_keys(bridge_outputs, point_outputs, vehicle_outputs, vehicles,
                                 contact_forces, forces):
        if key in owner and owner[key] != who:
            out.append(onode.problem(f"{who} and {owner[key]} both write {key!r} in "
                                     "summary.json", "give the outputs different names"))
        elif key in owner:
            out.append(onode.problem(f"{who} is asked for twice", "list each output once"))
        owner.setdefault(key, who)
    return out


def _bridge_output(item: Node, k: int, bridge, T, lanes: dict, add, problems) -> None:
    """One ``outputs.bridge`` entry: a node's DOF, or the deck under a lane position (the
    lane's shape functions at s and the lateral offset), passed to ``add``."""
    if not item.is_map():
        problems.append(item.problem("a bridge output must be a mapping",
                                     "write {name: mid, node: 10, dof: uz}"))
        return
    unknown_keys(item, {"name", "node", "dof", "lane", "s", "offset"}, problems, "a bridge output")
    name = label(item, "name", f"bridge{k + 1}", problems)
    if item.has("node") and item.has("lane"):
        problems.append(item.problem("a bridge output with both 'node' and 'lane'",
                                     "give either node (+ dof) or lane + s", key="lane"))
        return
    if item.has("node"):
        dof = item.value.get("dof", "uz")
        if dof not in _DIRS:
            problems.append(item.problem(f"unknown dof {dof!r}", f"use one of {', '.join(_DIRS)}",
                                         key="dof"))
            return
        row = _node_row(bridge, item, "node", problems)
        if row is None:
            return
        r = T[bridge.full_dof(row, dof)]
        add(BridgeOutput(name, r, "m" if dof in _TRANSLATIONS else "rad",
                         f"node {item.value['node']} {dof}"))
    elif item.has("lane"):
        _lane_output(item, name, bridge, lanes, add, problems)
    else:
        problems.append(item.problem("a bridge output needs 'node' (+ 'dof') or 'lane' + 's'",
                                     "write {name: mid, node: 10, dof: uz} or "
                                     "{name: mid, lane: lane1, s: 65.0}"))


def _lane_output(item: Node, name: str, bridge, lanes: dict, add, problems) -> None:
    """A bridge output at ``s`` along a lane (``offset`` from its line): the deck's vertical
    displacement there, through the lane's shape functions."""
    from .force_outputs import lane_point_row
    got = lane_point_row(item, lanes, bridge.ndof, problems)
    if got is not None:
        add(BridgeOutput(name, got[0], "m", got[1]))


def _section_point(item: Node, bridge, T, add, problems) -> None:
    """One ``outputs.points`` entry: a node (its uz and rx), or a section's north and south
    girder nodes (their mean uz, each uz, the section rotation (w_N − w_S)/Δy and rx)."""
    if not item.is_map() or not item.has("name"):
        problems.append(item.problem("a section point needs name and node, or north and south",
                                     "write {name: A, north: N60, south: S60}"))
        return
    unknown_keys(item, {"name", "node", "north", "south"}, problems, "a section point")
    name = label(item, "name", "point", problems)
    if item.has("node"):
        row = _node_row(bridge, item, "node", problems)
        if row is not None:
            add(BridgeOutput(name, T[bridge.full_dof(row, "uz")], "m", f"node {item.value['node']} uz"))
            add(BridgeOutput(f"{name}_rx", T[bridge.full_dof(row, "rx")], "rad",
                             f"node {item.value['node']} rx"))
        return
    rn, rs = _node_row(bridge, item, "north", problems), _node_row(bridge, item, "south", problems)
    if rn is None or rs is None:
        return
    wn, ws = T[bridge.full_dof(rn, "uz")], T[bridge.full_dof(rs, "uz")]
    dy = bridge.nodes.xyz[rn, 1] - bridge.nodes.xyz[rs, 1]
    if dy == 0:
        problems.append(item.problem("north and south nodes have the same y",
                                     "pick two girder nodes of one section", key="south"))
        return
    north, south = item.value["north"], item.value["south"]
    add(BridgeOutput(name, 0.5 * (wn + ws), "m", f"mean uz of {north}, {south}"))
    add(BridgeOutput(f"{name}_north", wn, "m", f"node {north} uz"))
    add(BridgeOutput(f"{name}_south", ws, "m", f"node {south} uz"))
    add(BridgeOutput(f"{name}_torsion", (wn - ws) / dy, "rad",
                     f"(uz {north} − uz {south}) / Δy"))
    add(BridgeOutput(f"{name}_rx", T[bridge.full_dof(rn, "rx")], "rad", f"node {north} rx"))


def _vehicle_output(item: Node, vehicles: list, by_name: dict, problems) -> list[tuple]:
    """One ``outputs.vehicle`` entry → (vehicle index, index in its full_dof_names, label)
    for each DOF it asks for (every body DOF when it gives none)."""
    if not item.is_map() or not item.has("name"):
        problems.append(item.problem("a vehicle output needs name (the vehicle) and dof",
                                     "write {name: truck1, dof: tractor.z}"))
        return []
    unknown_keys(item, {"name", "dof"}, problems, "a vehicle output")
    vname = item.value["name"]
    if not isinstance(vname, str) or vname not in by_name:
        problems.append(item.problem(f"no vehicle {vname!r}", f"use one of {', '.join(by_name)}",
                                     key="name"))
        return []
    veh = vehicles[by_name[vname]]
    # every body DOF, the ones constraints eliminate included (q_full = T q)
    every = recorded_dofs(veh)
    dofs = item.value.get("dof")
    dofs = [dofs] if isinstance(dofs, str) else (every if dofs is None else dofs)
    if not isinstance(dofs, (list, tuple)) or not all(isinstance(d, str) for d in dofs):
        problems.append(item.problem(f"'dof' must be a DOF name or a list of them, got "
                                     f"{item.value.get('dof')!r}",
                                     f"write dof: {every[0] if every else 'body.z'} or "
                                     f"dof: [{', '.join(every[:2])}]", key="dof"))
        return []
    out = []
    for d in dofs:
        if d not in veh.full_dof_names:
            problems.append(item.problem(f"vehicle {vname!r} has no DOF {d!r}",
                                         f"use one of {', '.join(every)}", key="dof"))
        else:
            out.append((by_name[vname], veh.full_dof_names.index(d), f"{vname}/{d}"))
    return out


#: The keys of a body point (outputs.body_points).
BODY_POINT_KEYS = {"name", "vehicle", "body", "at", "offset_from_cg", "axis"}


def recorded_dofs(veh) -> tuple[str, ...]:
    """Every body DOF of a vehicle in the order the results record them: its independent DOFs
    (DOF_NAMES), then the ones constraints eliminate, in FULL_DOF_NAMES order."""
    ind = set(veh.dof_names)
    return tuple(veh.dof_names) + tuple(d for d in veh.full_dof_names if d not in ind)


def _triple(item: Node, key: str, problems) -> np.ndarray | None:
    """The list ``[x, y, z]`` (m) under ``key``, or None after a problem."""
    node = item.get(key)
    if node is not None and isinstance(node.value, tuple):
        # a scenario given as a Python dict may hold a tuple where YAML has a list
        node = Node(node.file, list(node.value), node.path, node.line)
    xyz = vector(node, 3, problems, f"'{key}'",
                 example=f"[x, y, z] in m, e.g. {key}: [1.0, 0.5, 1.9]")
    return None if xyz is None else np.array(xyz)


def _body_point(item: Node, k: int, vehicles, by_name, problems) -> PointOutput | None:
    """One ``body_points`` entry: the point's displacement along ``axis`` as coefficients over
    the vehicle's independent DOFs, or None after problems.

    The point is ``at`` (vehicle frame, like every ``at`` of a vehicle file) or
    ``offset_from_cg`` (from the body's CG), exactly one of them. With the lever arm
    r = at − cg (the CG at the vehicle's parameters, scenario overrides included), small
    rotations give u = u_cg + θ × r over the body's DOFs, the eliminated ones included
    (q_full = T q); a DOF the body does not have does not move it.
    """
    from .comfort import _LEVER

    example = "{name: seat, vehicle: truck1, body: tractor, at: [0.8, 0.5, 1.9]}"
    if not item.is_map() or not all(item.has(x) for x in ("vehicle", "body")):
        problems.append(item.problem("a body point needs vehicle, body and at: [x, y, z]",
                                     f"write {example}"))
        return None
    n0 = len(problems)
    unknown_keys(item, BODY_POINT_KEYS, problems, "a body point")
    name = label(item, "name", f"point{k + 1}", problems)
    has_at, has_off = item.has("at"), item.has("offset_from_cg")
    if has_at and has_off:
        problems.append(item.problem(
            f"body point {name!r} has both 'at' and 'offset_from_cg'",
            "keep one: at: [x, y, z] is the point in the vehicle frame (m, like every 'at' of "
            "the vehicle file); offset_from_cg: [dx, dy, dz] is its offset from the body's CG",
            key="offset_from_cg"))
    elif not has_at and not has_off:
        problems.append(item.problem(
            f"body point {name!r} has no position",
            "add at: [x, y, z] (m, the point in the vehicle frame, like every 'at' of the "
            "vehicle file) or offset_from_cg: [dx, dy, dz] (m, from the body's CG)"))
    key = "at" if has_at else "offset_from_cg"
    point = _triple(item, key, problems) if has_at != has_off else None
    axis = item.value.get("axis", "z")
    if not isinstance(axis, str) or axis not in _LEVER:
        problems.append(item.problem(f"axis must be x, y or z, got {axis!r}", "write axis: z",
                                     key="axis"))
    vname = item.value["vehicle"]
    if not isinstance(vname, str) or vname not in by_name:
        problems.append(item.problem(f"no vehicle {vname!r}", f"use one of {', '.join(by_name)}",
                                     key="vehicle"))
        return None
    veh = vehicles[by_name[vname]]
    body = item.value["body"]
    bodies = (list(veh.body_cg) if veh.body_cg is not None else
              list(dict.fromkeys(d.rsplit(".", 1)[0] for d in veh.full_dof_names if "." in d)))
    if not isinstance(body, str) or body not in bodies:
        problems.append(item.problem(f"vehicle {vname!r} has no body {body!r}",
                                     f"use one of {', '.join(bodies) or '(none)'}", key="body"))
        return None
    if len(problems) > n0:
        return None
    if has_at:
        if veh.body_cg is None:
            module = getattr(veh.module, "__name__", "the vehicle module")
            problems.append(item.problem(
                f"the module {module!r} of vehicle {vname!r} gives no body CG positions "
                "(body_cgs), which 'at' (vehicle frame) needs",
                "recompile the module with this vbgen (vbgen compile <its vehicle file>), or "
                "give the point as offset_from_cg: [dx, dy, dz]", key="at"))
            return None
        r = point - veh.body_cg[body]
    else:
        r = point
    index = {d: i for i, d in enumerate(veh.full_dof_names)}
    full = np.zeros(len(veh.full_dof_names))
    if f"{body}.{axis}" in index:
        full[index[f"{body}.{axis}"]] += 1.0
    arm = dict(zip("xyz", r))
    for kind, sign, component in _LEVER[axis]:
        if f"{body}.{kind}" in index:
            full[index[f"{body}.{kind}"]] += sign * arm[component]
    return PointOutput(name, by_name[vname], full @ veh.T)
