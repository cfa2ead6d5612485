"""The force outputs of a scenario: ``outputs.sections``, ``reactions``, ``members``, ``links``
and ``envelopes`` (format: docs/section-forces.md).

:func:`parse_force_outputs` checks every entry against the bridge model (an element, node,
girder line or lane that does not exist is refused with the nearest valid name; a station off
its element; a component the member does not have) and fills a
:class:`~vbgen.bridge.forces.ForceSet` with the quantities; :func:`parse_envelopes` does the
same for the girder-line envelopes, whose stations are a ForceSet of their own.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass, field

import numpy as np

from ..bridge.forces import (DEFLECTION_COMPONENTS, NODAL_COMPONENTS, PLANE_SECTION_COMPONENTS,
                             SECTION_COMPONENTS, ForceSet)
from ..bridge.spec import DIRS
from ..validate import label, number, unknown_keys

__all__ = ["FORCE_KEYS", "parse_force_outputs", "parse_envelopes", "Envelope", "GirderLine",
           "girder_line"]

#: The keys of ``outputs:`` this module reads.
FORCE_KEYS = ("sections", "reactions", "members", "links", "envelopes")

_SECTION_KEYS = {"name", "element", "at", "x", "line", "lane", "s", "components"}
_REACTION_KEYS = {"name", "node", "components"}
_MEMBER_KEYS = {"name", "element", "elements", "type", "components"}
#: The member kinds ``members: [{type: ...}]`` selects all of.
_MEMBER_TYPES = ("cable", "truss", "spring")
_LINK_KEYS = {"name", "slave", "components"}
_ENVELOPE_KEYS = {"name", "line", "lane", "components", "per_element"}

#: Envelope components when none are given: deflection, bending moment and shear.
DEFAULT_ENVELOPE = ("uz", "My", "Vz")
#: Most stations per element of an envelope.
MAX_PER_ELEMENT = 50
#: Most stations of all the envelopes of one run together (a 2 km deck in 1 m elements at 10
#: per element); ``--lift-limits`` lifts it. Each station costs its element's matrices when
#: the outputs are read and a row of the force recovery at every step, so 50 per element of an
#: 8 000-element line (400 001 stations) would take many minutes before the run starts.
MAX_ENVELOPE_STATIONS = 20_000
#: The suffixes of an envelope's names in response.nc (study/force_results.py, envelope_data).
_ENVELOPE_SUFFIXES = ("station", "element", "xi", "component", "unit", "max", "min", "t_max",
                      "t_min", "dead", "static_max", "static_min", "daf")
#: The names a run's response.nc holds besides the envelopes' (study/simulate.py, _dataset;
#: study/force_results.py, force_data; the case study's dataset): no name of an envelope may
#: be one of them, or it would replace it (``force`` would write ``force_dead``).
_RUN_NAMES = frozenset({
    "time", "bridge_output", "bridge_output_unit", "bridge_output_location", "vehicle_dof",
    "vehicle_dof_unit", "vehicle_dof_kind", "contact", "bridge_displacement", "bridge_velocity",
    "bridge_acceleration", "vehicle_displacement", "vehicle_velocity", "vehicle_acceleration",
    "contact_force", "bridge_static_displacement", "body_point", "point_displacement",
    "point_acceleration", "body", "xyz", "body_cg", "force_output", "force_output_unit",
    "force_output_kind", "force_output_location", "force", "force_dead", "force_static",
    "output", "static_displacement",
    # outputs.field (study/field_record.py, FIELD_NAMES)
    "field_time", "node", "component", "field_displacement", "field_rotation", "node_coordinates",
    # the rotations, kept apart from the translations (study/netcdf.py)
    "bridge_rotation_output", "bridge_rotation_output_unit", "bridge_rotation_output_location",
    "bridge_rotation", "bridge_angular_velocity", "bridge_angular_acceleration",
    "bridge_static_rotation", "vehicle_rotation_dof", "vehicle_rotation_dof_unit",
    "vehicle_rotation_dof_kind", "vehicle_rotation", "vehicle_angular_velocity",
    "vehicle_angular_acceleration", "rotation_output", "static_rotation",
    # the vehicles' positions and the deck's ends, for the plots (study/positions.py)
    "vehicle", "vehicle_position", "vehicle_lane", "vehicle_direction", "deck_start", "deck_end",
    "vehicle_contact_span", "contact_x", "contact_axle", "contact_static_force",
    # comfort: (study/comfort.py, comfort_dataset)
    "comfort_point", "comfort_axis", "comfort_weighting", "comfort_vehicle", "comfort_body",
    "comfort_weighted_rms", "comfort_vdv", "comfort_mtvv", "comfort_peak", "comfort_crest_factor",
    "comfort_av", "comfort_vdv_total", "comfort_category", "comfort_complete",
    "comfort_crest_factor_above_9",
    # a sweep run's label (study/provenance.py, label_run)
    "run", "run_index"})


def _nearest(value, choices) -> str:
    """' (nearest: X)' for the closest valid name, or ''. Compared without regard to case
    (a 't0' for the node 'T0'), so a short id that shares one character does not win."""
    pool: dict[str, str] = {}
    for c in choices:
        pool.setdefault(str(c).lower(), str(c))
    hit = difflib.get_close_matches(str(value).lower(), list(pool), n=1, cutoff=0.0) if pool else []
    return f" (nearest: {pool[hit[0]]!r})" if hit else ""


def _element_index(model, node, key: str, problems, kinds=None, pool=None) -> int | None:
    """Row of the element named at ``node[key]``, of one of ``kinds``; None after a problem.
    The nearest name of an unknown id is one of ``pool`` (default: the elements of ``kinds``,
    else every element)."""
    ids = model.elements.ids
    want = node.value.get(key)
    index = _element_ids(model)
    e = index.get(str(want)) if isinstance(want, (str, int)) and not isinstance(want, bool) else None
    if e is None and (isinstance(want, bool) or not isinstance(want, (str, int))):
        problems.append(node.problem(f"'{key}' must be an element id (a text), got {want!r}",
                                     "give the id of an element of the bridge file (a chain's "
                                     "elements are <id>.1, <id>.2, …)", key=key))
        return None
    if e is None:
        if pool is None:
            pool = ids if kinds is None else _ids_of_kinds(model, kinds)
        near = _nearest(want, pool or ids)
        problems.append(node.problem(f"no element {want!r} in the bridge{near}",
                                     "give the id of an element of the bridge file (a chain's "
                                     "elements are <id>.1, <id>.2, …)", key=key))
        return None
    if kinds is not None and model.elements.kind[e] not in kinds:
        problems.append(node.problem(
            f"element {want!r} is a {model.elements.kind[e]}, not a {' or '.join(kinds)}",
            "section forces are of beams; the axial force of trusses and cables and the forces "
            "of springs are 'members' outputs", key=key))
        return None
    return e


def _ids_of_kinds(model, kinds) -> list:
    """The ids of the elements of one of ``kinds``."""
    return [i for i, k in zip(model.elements.ids, model.elements.kind) if k in kinds]


def _element_ids(model) -> dict[str, int]:
    cache = getattr(model, "_element_id_index", None)
    if cache is None:
        cache = {str(k): i for i, k in enumerate(model.elements.ids)}
        model._element_id_index = cache
    return cache


def _components(node, allowed, default, problems, what: str) -> list[str] | None:
    """The ``components`` list (default ``default``), each one of ``allowed``."""
    child = node.get("components")
    if child is None:
        return list(default)
    v = child.value
    v = [v] if isinstance(v, str) else v
    if not isinstance(v, list) or not v or not all(isinstance(c, str) for c in v):
        problems.append(node.problem(f"'components' must be a list of names, got {child.value!r}",
                                     f"write components: [{', '.join(default)}]", key="components"))
        return None
    bad = [c for c in v if c not in allowed]
    if bad:
        problems.append(node.problem(
            f"{what} has no component {bad[0]!r}{_nearest(bad[0], allowed)}",
            f"use some of {', '.join(allowed)}", key="components"))
        return None
    if len(set(v)) != len(v):
        problems.append(node.problem("a component is listed twice", "list each component once",
                                     key="components"))
        return None
    return list(v)


def _section_components(model) -> tuple[str, ...]:
    return PLANE_SECTION_COMPONENTS if model.dimension == 2 else SECTION_COMPONENTS


def _needs_elements(model, node, what: str, problems) -> bool:
    if len(model.elements) == 0 or model.spec is None or getattr(model.spec, "kind", "frame") != "frame":
        problems.append(node.problem(
            f"{what} need an element model; this bridge is imported matrices (no elements, "
            "supports or links to recover forces from)",
            "give the bridge as a frame model (docs/bridge-format.md), or ask for displacements"))
        return False
    return True


# -- girder lines ---------------------------------------------------------------------------------

@dataclass
class GirderLine:
    """An ordered chain of beams: element rows, whether each runs against the line, and the
    distance along the line (m) of each element's start (``starts``) and the line's length."""

    name: str
    elements: list
    reversed_: list
    starts: np.ndarray
    length: float

    def locate(self, x: float) -> tuple[int, float]:
        """(element row, ξ from the element's first node) at distance x along the line; at a
        node between two elements, the element that starts there (the last one at the end)."""
        k = int(np.searchsorted(self.starts, x, side="right") - 1)
        k = min(max(k, 0), len(self.elements) - 1)
        L = (self.starts[k + 1] if k + 1 < len(self.starts) else self.length) - self.starts[k]
        t = min(max((x - self.starts[k]) / L, 0.0), 1.0)
        return self.elements[k], (1.0 - t) if self.reversed_[k] else t


def girder_line(model, name: str) -> GirderLine | str:
    """The girder line of element id ``name`` (the element itself, or the chain ``name.1``,
    ``name.2``, …): a :class:`GirderLine`, or the text of what is wrong."""
    ids = [str(i) for i in model.elements.ids]
    idx = [i for i, eid in enumerate(ids) if eid == name or eid.startswith(name + ".")]
    idx = [i for i in idx if model.elements.kind[i] == "beam"]
    if not idx:
        chains = sorted({eid.rsplit(".", 1)[0] for eid in ids if "." in eid})
        return f"no girder line {name!r} (no beam {name!r} nor {name}.1, {name}.2, …){_nearest(name, chains or ids)}"
    nodes = model.elements.nodes
    order, rev = [idx[0]], [False]
    head = int(nodes[idx[0], 1])
    if len(idx) > 1 and head not in (int(nodes[idx[1], 0]), int(nodes[idx[1], 1])):
        rev[0] = True
        head = int(nodes[idx[0], 0])
    for i in idx[1:]:
        a, b = int(nodes[i, 0]), int(nodes[i, 1])
        if a == head:
            order.append(i)
            rev.append(False)
            head = b
        elif b == head:
            order.append(i)
            rev.append(True)
            head = a
        else:
            return (f"the beams of {name!r} do not form one line (element {ids[i]} does not "
                    "continue it)")
    lengths = model.elements.length[order]
    starts = np.concatenate([[0.0], np.cumsum(lengths)[:-1]])
    return GirderLine(name, order, rev, starts, float(lengths.sum()))


def _lane_line(lane) -> GirderLine:
    """The lane's first girder line (the one its offsets are measured from) in travel order."""
    g = next(g for g in lane.girders if g.y == 0.0)
    els = list(g.elements)
    starts = np.asarray(g.stations[:-1], float)
    nodes = g.rows
    return GirderLine(lane.name, els, [None] * len(els), starts, float(g.stations[-1])), nodes


def _line_or_lane(item, model, lanes, problems, x_key: str):
    """(GirderLine, travel node rows or None) named by ``line:`` or ``lane:``; None after a
    problem."""
    if item.has("line") == item.has("lane"):
        problems.append(item.problem("give the girder line as exactly one of 'line' (an element "
                                     "chain id) or 'lane' (its first girder line)",
                                     "write line: girder or lane: lane1"))
        return None
    if item.has("line"):
        name = item.value["line"]
        gl = girder_line(model, str(name)) if isinstance(name, (str, int)) and not isinstance(name, bool) else f"'line' must be an element chain id, got {name!r}"
        if isinstance(gl, str):
            problems.append(item.problem(gl, "give the id of a chain of deck beams (elements "
                                         "<id>.1, <id>.2, …)", key="line"))
            return None
        return gl, None
    name = item.value["lane"]
    if not isinstance(name, str) or name not in lanes:
        problems.append(item.problem(f"no lane {name!r}{_nearest(name, lanes)}",
                                     f"use one of {', '.join(lanes) or '(none)'}", key="lane"))
        return None
    gl, rows = _lane_line(lanes[name])
    if any(e < 0 for e in gl.elements):
        problems.append(item.problem("the lane runs over imported matrices: no elements",
                                     "section forces need an element model", key="lane"))
        return None
    # orientation of each element against travel
    els = model.elements.nodes
    gl.reversed_ = [int(els[e, 0]) != int(rows[k]) for k, e in enumerate(gl.elements)]
    return gl, rows


# -- a point of the deck under a lane ----------------------------------------------------------------

def lane_point_row(item, lanes: dict, ndof: int, problems):
    """(row (1 × ndof sparse), text) of the deck's vertical displacement under ``item``'s lane
    position (``lane``, ``s`` m along it, ``offset`` m from the lane centre), through the lane's
    shape functions; None after a problem (an unknown lane with the nearest name, no ``s``, a
    position off the deck or an offset beyond it)."""
    import scipy.sparse as sp
    lname = item.value["lane"]
    if not isinstance(lname, str) or lname not in lanes:
        problems.append(item.problem(f"no lane {lname!r}{_nearest(lname, lanes)}",
                                     f"use one of {', '.join(lanes) or '(none)'}", key="lane"))
        return None
    lane = lanes[lname]
    s = number(item, "s", problems, required=True, unit="m along the lane")
    off = number(item, "offset", problems, default=0.0, unit="m from the lane centre")
    if s is None or off is None:
        return None
    if not bool(lane.on_bridge(s)):
        problems.append(item.problem(f"s = {s:g} m is not on the bridge (lane {lname!r}: "
                                     f"{lane.bridge_start:g} … {lane.bridge_end:g} m)",
                                     "give a position on the deck", key="s"))
        return None
    from ..errors import InputError
    try:
        dofs, N, _, _ = lane.shape(np.array([s]), np.array([lane.offset + off]))
    except InputError:
        problems.append(item.problem(f"offset = {off:g} m is off the deck of lane {lname!r}",
                                     "give an offset over the deck", key="offset"))
        return None
    keep = dofs[0] >= 0
    row = sp.csr_matrix((N[0][keep], (np.zeros(int(keep.sum()), int), dofs[0][keep])),
                        shape=(1, ndof))
    return row, f"lane {lname} s={s:g} m offset={off:g} m"


# -- the entries ----------------------------------------------------------------------------------

def _entries(onode, key: str, problems):
    node = onode.get(key)
    if node is None:
        return []
    if not node.is_list():
        problems.append(onode.problem(f"outputs.{key} must be a list", f"write {key}: [{{name: ..., ...}}]",
                                      key=key))
        return []
    out = []
    for item in node.elements():
        if not item.is_map():
            problems.append(item.problem(f"an entry of outputs.{key} must be a mapping",
                                         "write {name: A, ...} (docs/section-forces.md)"))
            continue
        out.append(item)
    return out


def parse_force_outputs(onode, model, lanes, problems, taken: set) -> ForceSet | None:
    """The ForceSet of ``outputs.sections/reactions/members/links`` (None if none asked).
    ``taken``: output names already used (each name is added)."""
    groups = {k: _entries(onode, k, problems) for k in ("sections", "reactions", "members", "links")}
    if not any(groups.values()):
        return None
    if not _needs_elements(model, onode, "section forces, reactions and member forces", problems):
        return None
    fs = ForceSet(model)
    n0 = len(problems)

    def name_of(item, k, prefix):
        name = label(item, "name", f"{prefix}{k + 1}", problems)
        if name in taken:
            problems.append(item.problem(f"output name {name!r} is used twice",
                                         "give every output a unique name", key="name"))
        taken.add(name)
        return name

    for k, item in enumerate(groups["sections"]):
        unknown_keys(item, _SECTION_KEYS, problems, "a section output")
        name = name_of(item, k, "section")
        where = _station(item, model, lanes, problems)
        if where is None:
            continue
        e, xi, text = where
        comps = _components(item, _section_components(model), _section_components(model), problems,
                            "a 2D beam" if model.dimension == 2 else "a beam")
        if comps is not None:
            fs.add_section(name, e, xi, comps, text)
    for k, item in enumerate(groups["reactions"]):
        unknown_keys(item, _REACTION_KEYS, problems, "a reaction output")
        name = name_of(item, k, "reaction")
        _reaction(item, name, model, fs, problems)
    for k, item in enumerate(groups["members"]):
        unknown_keys(item, _MEMBER_KEYS, problems, "a member output")
        name = name_of(item, k, "member")
        _member(item, name, model, fs, problems)
    for k, item in enumerate(groups["links"]):
        unknown_keys(item, _LINK_KEYS, problems, "a rigid-link output")
        name = name_of(item, k, "link")
        _link(item, name, model, fs, problems)
    if len(problems) > n0 or not fs.quantities:
        return None
    return fs


def _station(item, model, lanes, problems) -> tuple[int, float, str] | None:
    """(beam row, ξ, text) of a section entry: element + at/x, line + x, or lane + s."""
    given = [k for k in ("element", "line", "lane") if item.has(k)]
    if len(given) != 1:
        problems.append(item.problem("a section output needs exactly one of 'element' (+ 'at' "
                                     "or 'x'), 'line' (+ 'x') or 'lane' (+ 's')",
                                     "write {name: A, element: girder.10, at: 0.5}"))
        return None
    # a station key of another form would be ignored: the station would not be the one meant
    foreign, meaning = {"element": ("s", "a lane position"), "line": ("s", "a lane position"),
                        "lane": ("x", "a distance along an element or a girder line")}[given[0]]
    if item.has(foreign):
        right = {"element": "'at' (a fraction of the element) or 'x' (m from its first node)",
                 "line": "'x' (m along the line)", "lane": "'s' (m along the lane)"}[given[0]]
        problems.append(item.problem(f"'{foreign}' is {meaning}; a station on {given[0]} "
                                     f"{item.value[given[0]]!r} is given by {right}",
                                     f"remove '{foreign}', or give the station as " +
                                     ("lane + s" if foreign == "s" else "element + x or line + x"),
                                     key=foreign))
        return None
    if given[0] == "element":
        e = _element_index(model, item, "element", problems, kinds=("beam",))
        if e is None:
            return None
        L = float(model.elements.length[e])
        if item.has("at") and item.has("x"):
            problems.append(item.problem("give the station as 'at' (a fraction of the element) "
                                         "or 'x' (m from its first node), not both", "keep one", key="x"))
            return None
        if item.has("x"):
            x = number(item, "x", problems, unit="m from the element's first node")
            if x is None:
                return None
            if not 0.0 <= x <= L:
                problems.append(item.problem(f"x = {x:g} m is outside element "
                                             f"{model.elements.ids[e]!r} (0 … {L:g} m from its first node)",
                                             f"give 0 ≤ x ≤ {L:g}, or the station along a girder line (line + x)",
                                             key="x"))
                return None
            xi = x / L
        else:
            xi = number(item, "at", problems, default=0.5,
                        unit="a fraction of the element: 0 at its first node, 1 at its second")
            if xi is None:
                return None
            if not 0.0 <= xi <= 1.0:
                problems.append(item.problem(f"at = {xi:g} is outside the element (0 at its first "
                                             "node, 1 at its second)", "give 0 ≤ at ≤ 1", key="at"))
                return None
        return e, float(xi), f"element {model.elements.ids[e]} at {xi:g} of its length"
    key = "x" if given[0] == "line" else "s"
    if item.has("at"):
        problems.append(item.problem(f"'at' is a fraction of one element; along a "
                                     f"{given[0]} give '{key}' (m)", f"write {key}: <m>", key="at"))
        return None
    res = _line_or_lane(item, model, lanes, problems, key)
    if res is None:
        return None
    gl, _ = res
    pos = number(item, key, problems, unit="m along the line" if key == "x" else "m along the lane")
    if pos is None:
        problems.append(item.problem(f"no position '{key}'", f"add {key}: <m>"))
        return None
    if given[0] == "lane":
        lane = lanes[item.value["lane"]]
        if not bool(lane.on_bridge(pos)):
            problems.append(item.problem(f"s = {pos:g} m is not on the bridge (lane "
                                         f"{lane.name!r}: {lane.bridge_start:g} … {lane.bridge_end:g} m)",
                                         "give a position on the deck", key="s"))
            return None
        x = pos - lane.bridge_start
    else:
        x = pos
        if not 0.0 <= x <= gl.length:
            problems.append(item.problem(f"x = {x:g} m is outside girder line {gl.name!r} "
                                         f"(0 … {gl.length:g} m)", f"give 0 ≤ x ≤ {gl.length:g}",
                                         key="x"))
            return None
    e, xi = gl.locate(x)
    return e, xi, f"{given[0]} {gl.name} {key}={pos:g} m (element {model.elements.ids[e]} at {xi:.6g})"


def _node(item, key: str, model, problems, pool=None,
          what: str = "a node id of the bridge file") -> int | None:
    """Row of the node at ``item[key]``; None after a problem. The nearest name of an unknown
    id is one of ``pool`` (the nodes valid there, e.g. the supported ones), else any node."""
    v = item.value.get(key)
    try:
        return model.node_index(v)
    except (KeyError, TypeError):
        near = _nearest(v, pool) if pool else _nearest(v, model.nodes.ids)
        problems.append(item.problem(f"no node {v!r} in the bridge{near}", f"give {what}", key=key))
        return None


def _supported_nodes(model) -> list:
    """Ids of the nodes with a support (a fixed direction or a spring to the ground)."""
    spec = model.spec
    keys = list(spec.restraints) + [k for k, _, _ in spec.ground_springs]
    return list(dict.fromkeys(model.nodes.ids[model.node_index(k)] for k in keys))


def _slave_nodes(model) -> list:
    """Ids of the slave nodes of the rigid links."""
    return list(dict.fromkeys(model.nodes.ids[model.node_index(s)]
                              for _, s, _ in model.spec.rigid_links))


def _reaction(item, name, model, fs: ForceSet, problems) -> None:
    if not item.has("node"):
        problems.append(item.problem("a reaction output needs 'node'", "write {name: left, node: 1}"))
        return
    row = _node(item, "node", model, problems, pool=_supported_nodes(model),
                what="a node of the bridge's 'supports:'")
    if row is None:
        return
    spec = model.spec
    key = spec.node_keys[row]
    fixed = [d in spec.restraints.get(key, ()) for d in DIRS]
    springs = np.zeros(6)
    for k, v, _ in spec.ground_springs:
        if k == key:
            springs += np.asarray(v, float)
    supported = [c for c, d, f, s in zip(NODAL_COMPONENTS, DIRS, fixed, springs) if f or s]
    if model.dimension == 2:
        supported = [c for c in supported if c in ("Fx", "Fz", "My")]
    nid = item.value["node"]
    if not supported and row in {model.node_index(s) for _, s, _ in spec.rigid_links}:
        problems.append(item.problem(f"node {nid!r} is the slave of a rigid link: it has no "
                                     "support of its own (a slave cannot be restrained; its "
                                     "master carries what it brings)",
                                     f"ask for the force of the link on it: links: [{{name: ..., "
                                     f"slave: {nid}}}], or give a node of the bridge's 'supports:'",
                                     key="node"))
        return
    if not supported:
        problems.append(item.problem(f"node {nid!r} has no support (no fixed direction, no spring "
                                     f"to the ground){_nearest(nid, _supported_nodes(model))}",
                                     "give a node of the bridge's 'supports:'", key="node"))
        return
    comps = _components(item, supported, supported, problems, f"the support at node {nid!r}")
    if comps is not None:
        fs.add_reaction(name, row, comps, fixed, springs, f"support at node {nid}")


def _member(item, name, model, fs: ForceSet, problems) -> None:
    given = [k for k in ("element", "elements", "type") if item.has(k)]
    if len(given) != 1:
        problems.append(item.problem("a member output needs exactly one of 'element' (one id), "
                                     "'elements' (a list of ids) or 'type' (every cable, truss "
                                     "or spring)", "write {name: stay1, element: C12} or "
                                     "{name: stays, type: cable}"))
        return
    key = given[0]
    members = _ids_of_kinds(model, _MEMBER_TYPES)
    if item.has("type"):
        kind = item.value["type"]
        if not isinstance(kind, str) or kind not in _MEMBER_TYPES:
            problems.append(item.problem(f"'type' must be one of {', '.join(_MEMBER_TYPES)}, got "
                                         f"{kind!r}{_nearest(kind, _MEMBER_TYPES)}",
                                         "write type: cable", key="type"))
            return
        rows = [int(e) for e in np.nonzero(model.elements.kind == kind)[0]]
        if not rows:
            problems.append(item.problem(f"the bridge has no {kind} element",
                                         f"use one of the kinds it has: "
                                         f"{', '.join(sorted(set(model.elements.kind.tolist())))}",
                                         key="type"))
            return
        names = [f"{name}:{model.elements.ids[e]}" for e in rows]
    elif item.has("element"):
        rows = [_element_index(model, item, "element", problems, pool=members)]
        names = [name]
    else:
        ids = item.value["elements"]
        if not isinstance(ids, list) or not ids:
            problems.append(item.problem("'elements' must be a non-empty list of element ids",
                                         "write elements: [C1, C2]", key="elements"))
            return
        index = _element_ids(model)
        rows, names, seen = [], [], set()
        for eid in ids:
            e = index.get(str(eid)) if isinstance(eid, (str, int)) and not isinstance(eid, bool) else None
            if e is None:
                problems.append(item.problem(f"no element {eid!r} in the bridge"
                                             f"{_nearest(eid, members or model.elements.ids)}",
                                             "give ids of elements of the bridge file", key="elements"))
                return
            if e in seen:      # the same quantity twice (and 10⁶ copies of one id are no job)
                problems.append(item.problem(f"element {eid!r} is listed twice in 'elements'",
                                             "list each element once", key="elements"))
                return
            seen.add(e)
            rows.append(e)
            names.append(f"{name}:{eid}")
    for e, qname in zip(rows, names):
        if e is None:
            return
        kind = model.elements.kind[e]
        eid = model.elements.ids[e]
        if kind in ("truss", "cable"):
            comps = _components(item, ("N",), ("N",), problems, f"a {kind}")
            if comps is not None:
                fs.add_axial(qname, e, f"{kind} {eid}")
        elif kind == "spring":
            rates = np.asarray(model.spec.elements[e].k, float)
            have = [c for c, k in zip(NODAL_COMPONENTS, rates) if k != 0]
            comps = _components(item, have, have, problems, f"spring {eid!r}")
            if comps is not None:
                fs.add_spring(qname, e, comps, rates, f"spring {eid}")
        else:
            problems.append(item.problem(f"element {eid!r} is a beam: its forces are a "
                                         "'sections' output", "write sections: [{name: ..., "
                                         f"element: {eid}, at: 0.5}}]", key=key))
            return


def _link(item, name, model, fs: ForceSet, problems) -> None:
    if not item.has("slave"):
        problems.append(item.problem("a rigid-link output needs 'slave' (the link's slave node)",
                                     "write {name: anchor, slave: A1}"))
        return
    row = _node(item, "slave", model, problems, pool=_slave_nodes(model),
                what="the slave node of a link of the bridge's 'rigid_links:'")
    if row is None:
        return
    slaves = {model.node_index(s): s for _, s, _ in model.spec.rigid_links}
    if row not in slaves:
        sid = item.value["slave"]
        problems.append(item.problem(f"node {sid!r} is not the slave of a rigid link"
                                     f"{_nearest(sid, _slave_nodes(model))}",
                                     "give the slave node of a link of the bridge's 'rigid_links:'",
                                     key="slave"))
        return
    allowed = ("Fx", "Fz", "My") if model.dimension == 2 else NODAL_COMPONENTS
    comps = _components(item, allowed, allowed, problems, "a rigid link")
    if comps is not None:
        fs.add_link(name, row, comps, f"rigid link to node {item.value['slave']}")


# -- envelopes ------------------------------------------------------------------------------------

def _envelope_clash(name: str, stored: dict) -> str | None:
    """What is wrong with the names envelope ``name`` would write into response.nc
    (``<name>_<suffix>``): one the run itself writes, or one of an earlier envelope (the
    variables of 'deck_static' are 'deck_static_max', … and 'deck' writes 'deck_static_max'
    too); None if they are free."""
    for s in _ENVELOPE_SUFFIXES:
        var = f"{name}_{s}"
        if var in _RUN_NAMES:
            return (f"envelope {name!r} would write {var!r} into response.nc, where the run "
                    f"writes its own {var!r}")
        if var in stored:
            return (f"envelope {name!r} would write {var!r} into response.nc, which envelope "
                    f"{stored[var]!r} writes too")
    return None


@dataclass
class Envelope:
    """The stations of one envelope: girder line, x (m along it), element and ξ of each, the
    components; quantities ``[station × component]`` live in :attr:`forces` from ``offset``."""

    name: str
    line: str
    x: np.ndarray
    elements: list
    xi: np.ndarray
    components: list
    offset: int = 0
    extra: dict = field(default_factory=dict)


def _envelope_stations(fs: ForceSet, model, name: str, gl: GirderLine, per: int, comps) -> Envelope:
    """The stations of one envelope (``per`` evenly spaced from each element's first node, and
    the line's end), their quantities added to ``fs``."""
    xs, es, xis = [], [], []
    for j, e in enumerate(gl.elements):
        L = float(model.elements.length[e])
        for i in range(per):
            t = i / per
            xs.append(gl.starts[j] + t * L)
            es.append(e)
            xis.append(1.0 - t if gl.reversed_[j] else t)
    xs.append(gl.length)
    es.append(gl.elements[-1])
    xis.append(0.0 if gl.reversed_[-1] else 1.0)
    env = Envelope(name, gl.name, np.array(xs), es, np.array(xis), comps, offset=len(fs.quantities))
    sec = [c for c in comps if c in SECTION_COMPONENTS]
    dfl = [c for c in comps if c in DEFLECTION_COMPONENTS]
    for x, e, xi in zip(xs, es, xis):
        tag = f"{name}@{x:.6g}"
        got = {}
        if sec:
            got.update(zip(sec, fs.add_section(tag, e, xi, sec, f"{gl.name} x={x:g} m")))
        if dfl:
            got.update(zip(dfl, fs.add_deflection(tag, e, xi, dfl, f"{gl.name} x={x:g} m")))
        env.extra.setdefault("index", []).append([got[c] for c in comps])
    return env


def parse_envelopes(onode, model, lanes, problems, taken: set) -> tuple[ForceSet | None, list]:
    """(ForceSet of every envelope's stations, [Envelope]) of ``outputs.envelopes``."""
    items = _entries(onode, "envelopes", problems)
    if not items:
        return None, []
    if not _needs_elements(model, onode, "envelopes along a girder line", problems):
        return None, []
    from .. import limits
    fs = ForceSet(model)
    envs = []
    n0 = len(problems)
    stored: dict[str, str] = {}      # a name in response.nc → the envelope that writes it
    stations = 0                     # of the envelopes so far
    cap = float("inf") if limits.lifted() else MAX_ENVELOPE_STATIONS
    allowed = tuple(DEFLECTION_COMPONENTS if model.dimension == 3 else ("ux", "uz")) + _section_components(model)
    for k, item in enumerate(items):
        unknown_keys(item, _ENVELOPE_KEYS, problems, "an envelope")
        name = label(item, "name", f"envelope{k + 1}", problems)
        if name in taken:
            problems.append(item.problem(f"output name {name!r} is used twice",
                                         "give every output a unique name", key="name"))
        taken.add(name)
        clash = _envelope_clash(name, stored)
        if clash is not None:
            problems.append(item.problem(clash, "give the envelope another name (its variables "
                                         "in response.nc are <name>_max, <name>_static_max, "
                                         "<name>_t_max, <name>_dead, …)", key="name"))
        stored.update((f"{name}_{s}", name) for s in _ENVELOPE_SUFFIXES)
        res = _line_or_lane(item, model, lanes, problems, "x")
        comps = _components(item, allowed, DEFAULT_ENVELOPE, problems, "an envelope")
        per = number(item, "per_element", problems, integer=True, positive=True, default=2,
                     unit="stations per element, e.g. 2")
        if per is not None and per > MAX_PER_ELEMENT:
            problems.append(item.problem(f"per_element = {per} is more stations than an "
                                         f"envelope needs (at most {MAX_PER_ELEMENT})",
                                         "give per_element: 2 … 10", key="per_element"))
            continue
        if res is None or comps is None or per is None:
            continue
        gl, _ = res
        # counted before any station is made: each one costs its element's matrices
        stations += per * len(gl.elements) + 1
        if stations > cap:
            before = ", with the envelopes before it" if envs else ""
            problems.append(item.problem(
                f"{stations} envelope stations ({per} per element of the {len(gl.elements)} "
                f"elements of {gl.name!r} and its end{before}) "
                f"is beyond the limit {MAX_ENVELOPE_STATIONS} (a 2 km deck in 1 m elements at 10 "
                "per element)", "give a smaller per_element (the critical station needs a few per "
                "element), or a shorter line; to run it on purpose, give --lift-limits",
                key="per_element"))
            continue
        envs.append(_envelope_stations(fs, model, name, gl, per, comps))
    if len(problems) > n0 or not envs:
        return None, []
    return fs, envs
