"""Stage 1 of the bridge model: bridge YAML → validated :class:`BridgeSpec`.

Every mistake in the file is collected (file, line, key, fix) and raised together as one
:class:`~vbgen.errors.InputError`. The keys are documented in docs/bridge-format.md.

Top-level keys of other owners are kept, not checked: ``lanes`` (the lane code reads
``BridgeSpec.lanes_node``) and ``roughness`` (``BridgeSpec.roughness_node``). Any other unknown
key is an error.
"""

from __future__ import annotations

import operator
from collections.abc import Mapping
from dataclasses import MISSING, dataclass, field, fields
from pathlib import Path
from typing import Any, Iterator, NamedTuple

import numpy as np

from .. import limits
from ..errors import ProblemCollector
from ..validate import boolean, is_number, number, unknown_keys, vector
from ..yamlio import Node, gc_paused, load_yaml

DIRS = ("ux", "uy", "uz", "rx", "ry", "rz")

TOP_KEYS_FRAME = {"name", "description", "type", "dimension", "mass_matrix", "gravity",
                  "materials", "sections", "nodes", "elements", "rigid_links", "supports",
                  "masses", "damping", "deck", "lanes", "roughness"}
TOP_KEYS_MM = {"name", "description", "type", "mass", "stiffness", "dof_map", "nodes",
               "deck_nodes", "transform", "damping", "lanes", "roughness"}
ELEMENT_TYPES = ("beam", "truss", "cable", "spring")


class Where(NamedTuple):
    """Location of an item in the file, for error messages raised by later stages (a named
    tuple, not a frozen dataclass: a big model makes one per element entry, and a tuple is
    made in 0.6 of the time)."""

    line: int | None
    key: str


@dataclass
class ElementSpec:
    """One line element (or two-node spring) after validation; values in SI."""

    id: str
    kind: str                      # beam | truss | cable | spring
    nodes: tuple[str, str]         # node id keys (str)
    section: str | None
    where: Where
    deck: bool = False
    orientation: tuple[float, float, float] | None = None
    timoshenko: bool = False
    lumped: bool = False
    # resolved section/material values
    E: float = 0.0
    G: float = 0.0
    A: float = 0.0
    Iy: float = 0.0
    Iz: float = 0.0
    J: float = 0.0
    Ay: float = 0.0
    Az: float = 0.0
    m: float = 0.0                 # mass per length (kg/m)
    im: float = 0.0                # polar mass moment per length (kg·m²/m)
    gamma: float = 0.0             # weight per volume (N/m³), cables
    tension: float | None = None   # N
    stress: float | None = None    # Pa
    ernst: bool = False
    k: tuple[float, ...] = ()      # spring rates per direction (6)


@dataclass
class DampingSpec:
    """Rayleigh damping request (eq. 1): direct α, β; or two frequencies/modes with ratios."""

    alpha: float | None = None
    beta: float | None = None
    frequencies: tuple[float, float] | None = None
    modes: tuple[int, int] | None = None
    ratios: tuple[float, float] | None = None
    where: Where = Where(None, "damping")


@dataclass
class BridgeSpec:
    """A validated bridge file (element model or imported matrices)."""

    file: str
    base_dir: Path
    kind: str                                  # "frame" | "matrix_market"
    name: str = ""
    dimension: int = 3
    gravity: float = 9.81
    node_ids: tuple = ()
    node_keys: tuple[str, ...] = ()
    xyz: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    node_where: dict[str, Where] = field(default_factory=dict)
    elements: list[ElementSpec] = field(default_factory=list)
    rigid_links: list[tuple[str, str, Where]] = field(default_factory=list)   # (master, slave)
    restraints: dict[str, set[str]] = field(default_factory=dict)
    restraint_where: dict[str, Where] = field(default_factory=dict)
    ground_springs: list[tuple[str, tuple[float, ...], Where]] = field(default_factory=list)
    masses: list[tuple[str, float, tuple[float, float, float], Where]] = field(default_factory=list)
    deck_group: tuple[str, ...] = ()
    damping: DampingSpec | None = None
    lanes_node: Node | None = None
    roughness_node: Node | None = None
    # matrix-market import
    mass_path: Path | None = None
    stiffness_path: Path | None = None
    dof_map_path: Path | None = None
    nodes_path: Path | None = None
    deck_nodes_path: Path | None = None
    transform_path: Path | None = None


# -- small validators (the shared ones: vbgen.validate) -----------------------------------------

def _key(v: Any) -> str:
    """Node and element ids are compared as text, so 1 and '1' name the same node."""
    return str(v)


def _is_int(v: Any) -> bool:
    """True for an int that is not a boolean (YAML's ``true`` is no node id)."""
    return isinstance(v, int) and not isinstance(v, bool)


def _is_id(v: Any) -> bool:
    """A node id is an integer or a non-empty string."""
    return _is_int(v) or (isinstance(v, str) and v != "")


# -- parsing ------------------------------------------------------------------------------------

def load_spec(path: str | Path) -> BridgeSpec:
    """Read and validate a bridge YAML file; raise :class:`InputError` with every problem."""
    # no cyclic garbage collection while reading: the document and the spec are millions of
    # containers and no cycles for a big model, and each full pass over them found nothing
    with gc_paused():
        root = load_yaml(path)
        return parse_spec(root, Path(path).resolve().parent)


def parse_spec(root: Node, base_dir: Path) -> BridgeSpec:
    """Validate a loaded bridge document (see :func:`load_spec`)."""
    pc = ProblemCollector(root.file)
    if not root.is_map():
        pc.problems.append(root.problem("a bridge file must be a mapping of keys",
                                        "start from the example in docs/bridge-format.md"))
        pc.raise_if_any()
    kind_node = root.get("type")
    kind = "frame" if kind_node is None else kind_node.value
    if kind not in ("frame", "matrix_market"):
        pc.problems.append(kind_node.problem(f"unknown bridge type {kind!r}",
                                             "use 'frame' (elements) or 'matrix_market' (imported M, K)"))
        pc.raise_if_any()
    spec = BridgeSpec(file=root.file, base_dir=base_dir, kind=kind)
    name = root.get("name")
    if name is not None and not isinstance(name.value, (str, int)) or (
            name is not None and isinstance(name.value, bool)):
        pc.problems.append(root.problem(f"'name' must be a text, got {name.value!r}",
                                        "write name: my_bridge", key="name"))
    spec.name = str(name.value) if name is not None else Path(root.file).parent.name
    spec.lanes_node = root.get("lanes")
    spec.roughness_node = root.get("roughness")
    if kind == "matrix_market":
        unknown_keys(root, TOP_KEYS_MM, pc.problems, "a matrix_market bridge file")
        _parse_mm(root, spec, pc)
    else:
        unknown_keys(root, TOP_KEYS_FRAME, pc.problems, "a bridge file")
        _parse_frame(root, spec, pc)
    spec.damping = _parse_damping(root.get("damping"), pc)
    pc.raise_if_any()
    return spec


def _parse_mm(root: Node, spec: BridgeSpec, pc: ProblemCollector) -> None:
    for key, attr, required in (("mass", "mass_path", True), ("stiffness", "stiffness_path", True),
                                ("dof_map", "dof_map_path", True), ("nodes", "nodes_path", True),
                                ("deck_nodes", "deck_nodes_path", False),
                                ("transform", "transform_path", False)):
        node = root.get(key)
        if node is None:
            if required:
                pc.problems.append(root.problem(f"missing key '{key}'",
                                                f"add '{key}: <file>' (path relative to this YAML file)"))
            continue
        if not isinstance(node.value, str):
            pc.problems.append(node.problem(f"'{key}' must be a file path", "give a path relative to the YAML file"))
            continue
        p = (spec.base_dir / node.value)
        if not p.is_file():
            pc.problems.append(node.problem(f"file '{node.value}' not found (looked in {spec.base_dir})",
                                            "give a path relative to the YAML file"))
            continue
        setattr(spec, attr, p)


def _parse_frame(root: Node, spec: BridgeSpec, pc: ProblemCollector) -> None:
    dim = root.get("dimension")
    if dim is not None:
        if dim.value not in (2, 3):
            pc.problems.append(dim.problem(f"dimension must be 2 or 3, got {dim.value!r}",
                                           "use 3 (space frame) or 2 (beams in the X–Z plane)"))
        else:
            spec.dimension = int(dim.value)
    g = number(root, "gravity", pc.problems, positive=True, default=9.81)
    spec.gravity = g if g is not None else 9.81
    mm = root.get("mass_matrix")
    lumped_default = False
    if mm is not None:
        if mm.value not in ("consistent", "lumped"):
            pc.problems.append(mm.problem(f"mass_matrix must be 'consistent' or 'lumped', got {mm.value!r}",
                                          "write mass_matrix: consistent"))
        lumped_default = mm.value == "lumped"

    materials = _parse_materials(root.get("materials"), pc)
    sections = _parse_sections(root.get("sections"), materials, spec.dimension, pc)
    known = _parse_nodes(root.get("nodes"), spec, pc)    # node key → row
    if root.get("nodes") is None:
        pc.problems.append(root.problem("missing key 'nodes'", "add a 'nodes:' list of [id, x, y, z]"))
    els = root.get("elements")
    if els is not None:   # optional: a model of lumped masses on springs needs none
        _parse_elements(els, spec, sections, materials, known, lumped_default, pc)
    _parse_links(root.get("rigid_links"), spec, known, pc)
    _parse_supports(root.get("supports"), spec, known, pc)
    _parse_masses(root.get("masses"), spec, known, pc)
    deck = root.get("deck")
    if deck is not None:
        if not deck.is_map():
            pc.problems.append(deck.problem("'deck' must be a mapping", "write deck: {nodes: [id, ...]}"))
        else:
            unknown_keys(deck, {"nodes"}, pc.problems, "deck")
            dn = deck.get("nodes")
            ids = _id_list(dn, pc, "deck.nodes") if dn is not None else []
            _check_listed(len(ids), deck, "ids in 'deck.nodes'", pc)
            for i in ids:
                if _key(i) not in known:
                    pc.problems.append(dn.problem(f"deck node {i!r} is not defined in 'nodes'",
                                                  "list only defined node ids"))
            spec.deck_group = tuple(_key(i) for i in ids)


def _parse_materials(node: Node | None, pc: ProblemCollector) -> dict[str, dict]:
    out: dict[str, dict] = {}
    if node is None:
        return out
    if not node.is_map():
        pc.problems.append(node.problem("'materials' must be a mapping name → properties",
                                        "write materials: {steel: {E: 2.05e11, nu: 0.3, density: 7850}}"))
        return out
    for name, m in node.items():
        if not m.is_map():
            pc.problems.append(m.problem("a material must be a mapping", "give E, G or nu, density"))
            continue
        unknown_keys(m, {"E", "G", "nu", "density", "unit_weight"}, pc.problems, f"material '{name}'")
        E = number(m, "E", pc.problems, required=True, positive=True, fix="give Young's modulus E > 0 in Pa")
        G = number(m, "G", pc.problems, positive=True, fix="give the shear modulus G > 0 in Pa")
        nu = number(m, "nu", pc.problems, fix="give Poisson's ratio nu (−1 < nu < 0.5)")
        if nu is not None and not (-1.0 < nu < 0.5):
            pc.problems.append(m.problem(f"nu must lie in (−1, 0.5), got {nu:g}", "give a physical Poisson's ratio", key="nu"))
            nu = None
        if G is None and nu is not None and E is not None:
            G = E / (2.0 * (1.0 + nu))
        rho = number(m, "density", pc.problems, positive=True, fix="give the density > 0 in kg/m³ (or a section mass_per_length)")
        gam = number(m, "unit_weight", pc.problems, positive=True, fix="give the weight per volume > 0 in N/m³")
        out[str(name)] = {"E": E, "G": G, "density": rho, "unit_weight": gam, "node": m}
    return out


_SECTION_KEYS = {"material", "A", "Iy", "Iz", "I", "J", "Ay", "Az", "mass_per_length",
                 "polar_mass_per_length", "theory"}


def _parse_sections(node: Node | None, materials: dict, dim: int, pc: ProblemCollector) -> dict[str, dict]:
    out: dict[str, dict] = {}
    if node is None:
        return out
    if not node.is_map():
        pc.problems.append(node.problem("'sections' must be a mapping name → properties",
                                        "write sections: {deck: {material: steel, A: 0.5, Iy: 0.2, Iz: 3.0, J: 0.05}}"))
        return out
    for name, s in node.items():
        if not s.is_map():
            pc.problems.append(s.problem("a section must be a mapping", "give material, A, Iy, Iz, J"))
            continue
        unknown_keys(s, _SECTION_KEYS, pc.problems, f"section '{name}'")
        d: dict[str, Any] = {"node": s}
        mat = s.get("material")
        if mat is None:
            pc.problems.append(s.problem("missing key 'material'", f"add 'material: <name>' (one of: {', '.join(materials) or 'none defined'})"))
            d["material"] = None
        elif str(mat.value) not in materials:
            pc.problems.append(mat.problem(f"material {mat.value!r} is not defined",
                                           f"use one of: {', '.join(materials) or '(define materials first)'}"))
            d["material"] = None
        else:
            d["material"] = str(mat.value)
        for k in ("A", "Iy", "Iz", "J", "Ay", "Az", "I"):
            d[k] = number(s, k, pc.problems, positive=True, fix=f"give {k} > 0 in SI units (m², m⁴)")
        if d["I"] is not None:
            if d["Iy"] is not None:
                pc.problems.append(s.problem("give either I (2D) or Iy, not both", "remove one of them", key="I"))
            d["Iy"] = d["I"]
        d["mass_per_length"] = number(s, "mass_per_length", pc.problems, nonneg=True, fix="give the mass per length >= 0 in kg/m")
        d["polar_mass_per_length"] = number(s, "polar_mass_per_length", pc.problems, nonneg=True,
                                             fix="give the polar mass moment per length >= 0 in kg·m²/m")
        th = s.get("theory")
        d["theory"] = None
        if th is not None:
            if th.value not in ("euler_bernoulli", "timoshenko"):
                pc.problems.append(th.problem(f"unknown beam theory {th.value!r}", "use euler_bernoulli or timoshenko"))
            else:
                d["theory"] = th.value
        out[str(name)] = d
    return out


def _id_list(node: Node, pc: ProblemCollector, what: str) -> list:
    if not node.is_list() or not all(_is_id(v) for v in node.value):
        pc.problems.append(node.problem(f"{what} must be a list of node ids", "write e.g. [1, 2, 3]"))
        return []
    return list(node.value)


def _parse_nodes(node: Node | None, spec: BridgeSpec, pc: ProblemCollector) -> dict[str, int]:
    """The ``nodes:`` list → ``spec.node_ids``, ``node_keys``, ``xyz``, ``node_where``; the
    map node key → row (the last row of a repeated id, which is reported)."""
    if node is None:
        return {}
    if not node.is_list():
        pc.problems.append(node.problem("'nodes' must be a list", "write nodes: [[1, 0.0, 0.0, 0.0], ...]"))
        return {}
    rows = _node_rows_fast(node.value, spec.dimension)
    if rows is None:
        rows = _node_rows(node, spec, pc)
    ids, xyz, row_item = rows
    problem = limits.exceeded("nodes", len(ids), file=node.file, line=node.line, key=node.path)
    if problem is not None:   # rows written out, each within the limit of the YAML reader
        pc.problems.append(problem)
        pc.raise_if_any()
    keys = list(map(_key, ids))
    index = {k: i for i, k in enumerate(keys)}
    lines = getattr(node.value, "item_lines", None)
    if lines is None:
        lines = [node.item_line(i) for i in range(len(node.value))]
    spec.node_where = _NodeWhere(lines, node.path, row_item, index)
    if len(index) != len(keys):
        seen: set[str] = set()
        for i, k in zip(ids, keys):
            if k in seen:
                w = spec.node_where[k]
                pc.add(w.line, w.key, f"node id {i!r} is defined more than once", "give every node a unique id")
            seen.add(k)
    spec.node_ids = tuple(ids)
    spec.node_keys = tuple(keys)
    spec.xyz = xyz
    if spec.dimension == 2 and len(ids):
        ys = spec.xyz[:, 1]
        if np.ptp(ys) > 1e-9 * max(1.0, np.abs(spec.xyz).max()):
            pc.problems.append(node.problem("a 2D model must lie in one X–Z plane (all y equal)",
                                            "give every node the same y, or use dimension: 3"))
    return index


class _NodeWhere(Mapping):
    """node key → :class:`Where` of the item that defines it, made when asked for: a big
    model has 10⁵ nodes and a message names a few (a read-only mapping, like the dict it
    stands for)."""

    def __init__(self, lines: list, path: str, row_item: list[int] | None, index: dict[str, int]):
        self._lines, self._path, self._row_item, self._index = lines, path, row_item, index

    def __getitem__(self, key: str) -> Where:
        row = self._index[key]
        item = row if self._row_item is None else self._row_item[row]
        return Where(self._lines[item], f"{self._path}[{item}]")

    def __iter__(self) -> Iterator[str]:
        return iter(self._index)

    def __len__(self) -> int:
        return len(self._index)


_NUMBER_TYPES = frozenset({int, float})


def _node_rows_fast(values: list, dim: int) -> tuple[list, np.ndarray, None] | None:
    """(ids, xyz, None) if every item is ``[id, x, y, z]`` (or ``[id, x, z]`` in 2D) of plain
    ints, floats and texts with finite coordinates; else None (then :func:`_node_rows`
    checks item by item). One pass and one array instead of a cursor per value."""
    num = _NUMBER_TYPES
    if dim == 3:
        for v in values:
            if not (type(v) is list and len(v) == 4 and type(v[1]) in num and type(v[2]) in num
                    and type(v[3]) in num and (type(v[0]) is int or (type(v[0]) is str and v[0]))):
                return None
        xyz = np.array([v[1:] for v in values], float).reshape(-1, 3)
    else:
        for v in values:
            if not (type(v) is list and len(v) in (3, 4) and all(type(x) in num for x in v[1:])
                    and (type(v[0]) is int or (type(v[0]) is str and v[0]))):
                return None
        xyz = np.array([v[1:] if len(v) == 4 else (v[1], 0.0, v[2]) for v in values],
                       float).reshape(-1, 3)
    if not np.isfinite(xyz).all():
        return None
    return [v[0] for v in values], xyz, None


def _node_rows(node: Node, spec: BridgeSpec, pc: ProblemCollector) -> tuple[list, np.ndarray, list[int]]:
    """(ids, xyz, item of each row) of a ``nodes:`` list, item by item: rows, generators, and
    a problem for anything else."""
    ids: list = []
    coords: list = []
    row_item: list[int] = []
    for n_item, item in enumerate(node.elements()):
        v = item.value
        if isinstance(v, list):
            ok = len(v) in ((4,) if spec.dimension == 3 else (3, 4)) and _is_id(v[0]) and all(is_number(x) for x in v[1:])
            if not ok:
                fix = "write [id, x, y, z]" if spec.dimension == 3 else "write [id, x, z] or [id, x, y, z]"
                pc.problems.append(item.problem(f"a node must be [id, coordinates...], got {item.plain()!r}", fix))
                continue
            xyz = [float(x) for x in v[1:]]
            if len(xyz) == 2:
                xyz = [xyz[0], 0.0, xyz[1]]
            ids.append(v[0])
            coords.append(xyz)
            row_item.append(n_item)
        elif isinstance(v, dict):
            pts = _node_generator(item, len(ids), pc)
            if pts is not None:
                first, pts = pts
                ids.extend(range(first, first + len(pts)))
                coords.extend(pts.tolist())
                row_item.extend([n_item] * len(pts))
        else:
            pc.problems.append(item.problem(f"a node must be [id, x, y, z], got {item.plain()!r}",
                                            "write [id, x, y, z]"))
    return ids, np.array(coords, float).reshape(-1, 3), row_item


def _node_generator(item: Node, so_far: int, pc: ProblemCollector) -> tuple[int, np.ndarray] | None:
    """(first id, points) of a node generator ``{id_range: [first, last], from:, to:}`` after
    ``so_far`` nodes, or None after a problem (one is a model beyond the ``nodes`` limit)."""
    unknown_keys(item, {"id_range", "from", "to"}, pc.problems, "a node generator")
    rng = item.get("id_range")
    a = vector(item.get("from"), 3, pc.problems, "'from'")
    b = vector(item.get("to"), 3, pc.problems, "'to'")
    if rng is None or not (isinstance(rng.value, list) and len(rng.value) == 2
                           and all(_is_int(x) for x in rng.value)
                           and rng.value[1] > rng.value[0]):
        pc.problems.append(item.problem("a node generator needs id_range: [first, last] (integers, last > first)",
                                        "write {id_range: [1, 21], from: [0, 0, 0], to: [20, 0, 0]}"))
        return None
    if a is None or b is None:
        if item.get("from") is None or item.get("to") is None:
            pc.problems.append(item.problem("a node generator needs 'from' and 'to' points",
                                            "write from: [x, y, z], to: [x, y, z]"))
        return None
    first, last = rng.value
    # the size is checked before anything of that size exists: id_range [1, 2e8] is 14 bytes
    before = f", after {so_far} nodes before it" if so_far else ""
    problem = limits.exceeded("nodes", so_far + last - first + 1, file=item.file, line=rng.line,
                              key=rng.path, what=f"ids {first} to {last}{before}")
    if problem is not None:   # nothing else of the file matters then
        pc.problems.append(problem)
        pc.raise_if_any()
    t = np.linspace(0.0, 1.0, last - first + 1)
    return first, np.asarray(a)[None] + t[:, None] * (np.asarray(b) - np.asarray(a))[None]


_ELEMENT_KEYS = {"id", "type", "nodes", "chain", "section", "orientation", "theory", "mass",
                 "deck", "tension", "stress", "ernst", "k"}


@dataclass
class _ElementContext:
    """What every entry of ``elements:`` is checked against, and the ids used so far."""

    spec: BridgeSpec
    sections: dict
    materials: dict
    known: dict
    lumped_default: bool
    pc: ProblemCollector
    index: dict[str, int] = field(default_factory=dict)
    seen_ids: set[str] = field(default_factory=set)
    planned: int = 0        # elements the entries read so far make (the ``elements`` limit)


def _parse_elements(node: Node, spec: BridgeSpec, sections: dict, materials: dict, known: dict,
                    lumped_default: bool, pc: ProblemCollector) -> None:
    """The ``elements:`` list → ``spec.elements`` (one ElementSpec per consecutive node pair).

    An entry is checked in full by :func:`_parse_element`. A big model repeats a few kinds of
    entry that differ only in ``id`` and ``nodes``: once an entry of a kind (its other keys
    and values, with their types) passed without a problem, the next ones of that kind reuse
    its checked values, and only their ids and nodes are checked, in one vectorised pass
    (:class:`_Batch`), with the same messages in the same order.
    """
    if not node.is_list():
        pc.problems.append(node.problem("'elements' must be a list", "write elements: [{type: beam, nodes: [1, 2], section: deck}]"))
        return
    ctx = _ElementContext(spec, sections, materials, known, lumped_default, pc, index=known)
    batch = _Batch(node, ctx)
    checked: dict[tuple, tuple] = {}
    getters: dict[tuple, Any] = {}
    for n_item, item in enumerate(node.value):
        kind = _entry_kind(item, getters)
        common = checked.get(kind) if kind is not None else None
        if common is not None:
            batch.add(n_item, item, common)
            continue
        batch.flush()   # keeps the file order of elements and messages
        before = len(pc.problems)
        entry = Node(node.file, item, node.child_path(n_item), node.item_line(n_item))
        common = _parse_element(entry, n_item, ctx)
        if kind is not None and common is not None and len(pc.problems) == before:
            checked[kind] = common
    batch.flush()


_PLAIN_TYPES = frozenset({str, int, float, bool, type(None)})


def _entry_kind(item: Any, getters: dict) -> tuple | None:
    """What an element entry is apart from its ``id`` and ``nodes``: its other keys with their
    values and types (``true`` and ``1`` differ), or None for an entry :class:`_Batch` does
    not take (no ``nodes``, a chain, a spring, a value that is not a plain scalar or a list of
    them). ``getters``: entry keys → a getter of the other values (kept by the caller)."""
    if not isinstance(item, dict) or "nodes" not in item or "chain" in item or item.get("type") == "spring":
        return None
    keys = tuple(item)
    getter = getters.get(keys)
    if getter is None:
        # "nodes" twice first, then cut: an itemgetter of one key gives a value, not a tuple
        others = [k for k in keys if k != "id" and k != "nodes"]
        getter = getters[keys] = operator.itemgetter("nodes", "nodes", *others)
    values = getter(item)[2:]
    types = tuple(map(type, values))
    if not _PLAIN_TYPES.issuperset(types):
        if not all(t in _PLAIN_TYPES or t is list for t in types):
            return None
        inner = tuple(tuple(map(type, v)) for v in values if type(v) is list)
        if not all(_PLAIN_TYPES.issuperset(t) for t in inner):
            return None
        values = tuple(_exact(v) if type(v) is list else v for v in values)
        types = (types, inner)
    if float in types:
        values = tuple(v.hex() if type(v) is float else v for v in values)
    return keys, types, values


def _exact(values: list) -> tuple:
    """A list as a key that tells -0.0 from 0.0 (equal, yet kept as given)."""
    return tuple(v.hex() if type(v) is float else v for v in values)


def _parse_element(item: Node, n_item: int, ctx: _ElementContext) -> tuple[dict, Any] | None:
    """One entry of ``elements:``; a list of nodes or a chain gives ids ``<id>.1``, ``<id>.2``….
    Returns the checked values its elements share and its orientation vector (for
    :class:`_Batch`), or None for an entry that ended early or is a spring."""
    pc, spec = ctx.pc, ctx.spec
    if not item.is_map():
        pc.problems.append(item.problem("an element must be a mapping", "write {type: beam, nodes: [1, 2], section: deck}"))
        return
    unknown_keys(item, _ELEMENT_KEYS, pc.problems, "an element")
    where = Where(item.line, item.path)
    t = item.get("type")
    kind = "beam" if t is None else t.value
    if kind not in ELEMENT_TYPES:
        pc.problems.append(t.problem(f"unknown element type {kind!r}", f"use one of: {', '.join(ELEMENT_TYPES)}"))
        return
    eid = item.get("id")
    if eid is not None and not _is_id(eid.value):
        pc.problems.append(item.problem(f"an element id must be a text or a whole number, got "
                                        f"{eid.value!r}", "write id: girder1", key="id"))
        return
    base_id = _key(eid.value) if eid is not None else f"e{n_item + 1}"
    found = _element_pairs(item, kind, ctx)
    if found is None:
        return None
    pairs, ref = found
    deck = _flag(item, "deck", False, pc, "write deck: true")
    if kind == "spring":
        ks = _parse_spring_k(item, pc)
        e = ElementSpec(id=base_id, kind="spring", nodes=(_key(pairs[0][0]), _key(pairs[0][1])),
                        section=None, where=where, k=ks or (0.0,) * 6)
        _add_element(spec, e, ctx.seen_ids, pc)
        return None
    resolved = _element_section(item, kind, ctx)
    if resolved is None:
        return None
    sname, sec, mat, vals = resolved
    beam = _beam_options(item, kind, sec, mat, sname, spec.dimension, pc)
    if beam is None:
        return None
    orient, timo = beam
    lumped = _mass_option(item, ctx.lumped_default, pc)
    prestress = _prestress(item, kind, vals, pc)
    if prestress is None:
        return None
    tension, stress, ernst = prestress
    common = dict(kind=kind, section=sname, where=where, deck=deck, timoshenko=bool(timo),
                  lumped=lumped, tension=tension, stress=stress, ernst=ernst, **vals)
    _add_segments(item, ref, base_id, pairs, orient, common, ctx)
    return common, orient


def _element_pairs(item: Node, kind: str, ctx: _ElementContext
                   ) -> tuple[list[tuple[Any, Any]], Node] | None:
    """The node pairs of an element entry and the node that gave them: ``nodes: [a, b]`` (a
    longer list → a chain) or ``chain: [first, last]`` of integer ids; None after a problem
    that ends the entry (a bad id list leaves no pairs but lets the entry's other keys be
    checked). A chain beyond the ``elements`` limit ends the reading, before it is made."""
    known, pc = ctx.known, ctx.pc
    nn, ch = item.get("nodes"), item.get("chain")
    if (nn is None) == (ch is None):
        pc.problems.append(item.problem("an element needs exactly one of 'nodes' or 'chain'",
                                        "write nodes: [1, 2] (or chain: [1, 21] for consecutive integer ids)"))
        return None
    if nn is not None:
        lst = _id_list(nn, pc, "'nodes'")
        if lst and len(lst) < 2:
            pc.problems.append(nn.problem("an element needs at least 2 nodes", "write nodes: [1, 2]"))
        if kind == "spring" and len(lst) != 2:
            if len(lst) >= 2:
                pc.problems.append(nn.problem("a spring element joins exactly 2 nodes", "write nodes: [a, b]"))
            return None
        pairs = list(zip(lst[:-1], lst[1:]))
        _check_planned(ctx, len(pairs), nn, f"a list of {len(lst)} nodes")
        ref = nn
    else:
        v = ch.value
        if not (isinstance(v, list) and len(v) == 2 and all(_is_int(x) for x in v)
                and v[1] != v[0]):
            pc.problems.append(ch.problem("'chain' must be [first, last] integer node ids", "write chain: [1, 21]"))
            return None
        _check_planned(ctx, abs(v[1] - v[0]), ch, f"chain {v[0]} to {v[1]}")
        step = 1 if v[1] > v[0] else -1
        seq = list(range(v[0], v[1] + step, step))
        pairs = list(zip(seq[:-1], seq[1:]))
        ref = ch
    missing = sorted({_key(x) for p in pairs for x in p if _key(x) not in known})
    if missing:
        pc.problems.append(ref.problem(f"node(s) {', '.join(missing)} not defined in 'nodes'",
                                       "define the node(s) or correct the id(s)"))
        return None
    return pairs, ref


def _check_planned(ctx: _ElementContext, more: int, where: Node, what: str) -> None:
    """Count ``more`` elements; beyond the ``elements`` limit, raise (with the problems so
    far) before any of them is made."""
    ctx.planned += more
    before = f", after {ctx.planned - more} elements before it" if ctx.planned > more else ""
    problem = limits.exceeded("elements", ctx.planned, file=where.file, line=where.line,
                              key=where.path, what=f"{what}{before}")
    if problem is not None:
        ctx.pc.problems.append(problem)
        ctx.pc.raise_if_any()


class _Batch:
    """Entries of ``elements:`` whose other keys were checked on an earlier entry of the same
    kind (:func:`_entry_kind`): their ids and node lists are checked one by one, the lengths
    and orientations of all their segments at once (numpy), and the messages and elements
    come out in file order, as :func:`_parse_element` would give them."""

    def __init__(self, node: Node, ctx: _ElementContext):
        self.node, self.ctx = node, ctx
        self.entries: list[tuple[int, tuple[dict, Any]]] = []
        self.pairs: list[tuple] = []        # (entry position, segment id, a, b, key a, key b)
        self.problems: dict[int, object] = {}   # entry position → message about its nodes

    def add(self, n_item: int, item: dict, common: tuple[dict, Any]) -> None:
        """Queue entry ``n_item`` (``common``: the checked values of its kind) and its
        segments (a wrong node list: its message, as :func:`_element_pairs` words it)."""
        pos = len(self.entries)
        self.entries.append((n_item, common))
        lst = item["nodes"]
        base = _key(item["id"]) if "id" in item else f"e{n_item + 1}"
        if type(lst) is list and len(lst) == 2:     # the usual entry, without a loop
            a, b = lst
            ka, kb = str(a), str(b)
            known = self.ctx.known
            if ((type(a) is int or (type(a) is str and a)) and (type(b) is int or (type(b) is str and b))
                    and ka in known and kb in known):
                self.pairs.append((pos, base, a, b, ka, kb))
                return
        problem, segments = self._entry_pairs(n_item, lst, base)
        if problem is not None:
            self.problems[pos] = problem
        self.pairs.extend((pos, *segment) for segment in segments)

    def entry(self, n_item: int) -> Node:
        """The cursor of entry ``n_item``, for a message."""
        return Node(self.node.file, self.node.value[n_item], self.node.child_path(n_item),
                    self.node.item_line(n_item))

    def flush(self) -> None:
        """Check the queued entries and add their elements."""
        if not self.entries:
            return
        entries, pairs, problems = self.entries, self.pairs, self.problems
        self.entries, self.pairs, self.problems = [], [], {}
        _check_planned(self.ctx, len(pairs), self.node, "entries of 'elements'")
        geometry = self._geometry(pairs, entries)
        self._emit(entries, pairs, problems, geometry)

    def _entry_pairs(self, n_item: int, lst: Any, base: str) -> tuple[object, list]:
        """(the message about a node list, or None; its segments) of one entry."""
        known = self.ctx.known
        if not isinstance(lst, list) or not all(_is_id(v) for v in lst):
            return self.entry(n_item)["nodes"].problem("'nodes' must be a list of node ids",
                                                       "write e.g. [1, 2, 3]"), []
        problem = None
        if len(lst) == 1:
            problem = self.entry(n_item)["nodes"].problem("an element needs at least 2 nodes",
                                                          "write nodes: [1, 2]")
        missing = sorted({_key(x) for x in lst if _key(x) not in known}) if len(lst) > 1 else []
        if missing:
            return self.entry(n_item)["nodes"].problem(
                f"node(s) {', '.join(missing)} not defined in 'nodes'",
                "define the node(s) or correct the id(s)"), []
        multi = len(lst) > 2
        return problem, [(f"{base}.{j + 1}" if multi else base, a, b, _key(a), _key(b))
                         for j, (a, b) in enumerate(zip(lst[:-1], lst[1:]))]

    def _geometry(self, pairs: list, entries: list) -> tuple[np.ndarray, np.ndarray, list]:
        """Per segment: zero length?, orientation parallel to the axis?, the orientation
        vector (as :func:`_add_segments` and :func:`_orientation` decide them)."""
        spec, index = self.ctx.spec, self.ctx.index
        n = len(pairs)
        if not n:
            return np.zeros(0, bool), np.zeros(0, bool), []
        ia = np.fromiter(map(index.__getitem__, [p[4] for p in pairs]), np.intp, n)
        ib = np.fromiter(map(index.__getitem__, [p[5] for p in pairs]), np.intp, n)
        scale = max(1.0, float(np.abs(spec.xyz).max()))
        d = spec.xyz[ib] - spec.xyz[ia]
        length = np.sqrt(np.einsum("ij,ij->i", d, d))
        zero = (ia == ib) | (length <= 1e-9 * scale)
        ex = d / np.where(zero, 1.0, length)[:, None]
        given = [entries[p[0]][1][1] for p in pairs]
        beam = np.array([entries[p[0]][1][0]["kind"] == "beam" for p in pairs], bool)
        v = np.zeros((n, 3))
        v[:, 1] = 1.0
        if spec.dimension == 3:
            along_y = np.abs(ex[:, 1]) > 1.0 - 1e-9
            v[along_y] = (-1.0, 0.0, 0.0)
            has = np.array([g is not None for g in given], bool)
            if has.any():
                v[has] = np.array([g for g in given if g is not None], float)
        c = np.cross(ex, v)
        nv = np.sqrt(np.einsum("ij,ij->i", v, v))
        parallel = beam & ~zero & ((nv == 0) | (np.sqrt(np.einsum("ij,ij->i", c, c)) <= 1e-6 * nv))
        vectors = [tuple(row) if b else g for row, b, g in zip(v.tolist(), beam.tolist(), given)]
        return zero, parallel, vectors

    def _emit(self, entries: list, pairs: list, problems: dict, geometry: tuple) -> None:
        """Messages and elements in file order."""
        spec, pc, seen = self.ctx.spec, self.ctx.pc, self.ctx.seen_ids
        zero, parallel, vectors = geometry
        bad = (zero | parallel).tolist()
        zero = zero.tolist()
        lines = getattr(self.node.value, "item_lines", None)
        path = self.node.path
        protos: dict[int, dict] = {}
        at = 0
        for pos, (n_item, (common, _)) in enumerate(entries):
            if pos in problems:
                pc.problems.append(problems[pos])
            proto = protos.get(id(common))
            if proto is None:
                proto = protos[id(common)] = {**_ELEMENT_DEFAULTS, **common}
            where = Where(lines[n_item] if lines is not None else self.node.item_line(n_item),
                          f"{path}[{n_item}]")
            while at < len(pairs) and pairs[at][0] == pos:
                _, eid, a, b, ka, kb = pairs[at]
                if bad[at]:
                    self._segment_problem(n_item, eid, a, b, zero[at])
                else:
                    e = object.__new__(ElementSpec)   # see _ELEMENT_DEFAULTS
                    e.__dict__.update(proto)
                    e.id, e.nodes, e.orientation, e.where = eid, (ka, kb), vectors[at], where
                    if eid in seen:
                        pc.add(where.line, where.key, f"element id {eid!r} is used more than once",
                               "give every element a unique id")
                    seen.add(eid)
                    spec.elements.append(e)
                at += 1

    def _segment_problem(self, n_item: int, eid: str, a: Any, b: Any, zero: bool) -> None:
        """The message of a zero-length segment, or of an orientation along the segment."""
        if zero:
            self.ctx.pc.problems.append(self.entry(n_item)["nodes"].problem(
                f"element {eid} has zero length (nodes {a!r} and {b!r} coincide)",
                "join two distinct points (use a rigid link or a spring for coincident nodes)"))
        else:
            self.ctx.pc.problems.append(self.entry(n_item).problem(
                f"element {eid}: the orientation vector is parallel to the element axis",
                "give an orientation vector (local y axis) not parallel to the element",
                key="orientation"))


def _flag(item: Node, key: str, default: bool, pc: ProblemCollector, fix: str) -> bool:
    """The boolean child ``key`` of ``item`` (``default`` if absent or not a boolean)."""
    return boolean(item, key, pc.problems, default=default, fix=fix)


def _element_section(item: Node, kind: str, ctx: _ElementContext
                     ) -> tuple[str, dict, dict, dict] | None:
    """The section an element names, its material and the resolved values (see
    :func:`_resolve_section`); None if any is missing (reported here or at the section)."""
    pc, sections = ctx.pc, ctx.sections
    sec_node = item.get("section")
    if sec_node is None:
        pc.problems.append(item.problem("missing key 'section'", f"add 'section: <name>' (one of: {', '.join(sections) or 'none defined'})"))
        return None
    sname = str(sec_node.value)
    if sname not in sections:
        pc.problems.append(sec_node.problem(f"section {sname!r} is not defined",
                                            f"use one of: {', '.join(sections) or '(define sections first)'}"))
        return None
    sec = sections[sname]
    mat = ctx.materials.get(sec["material"]) if sec["material"] else None
    if mat is None:
        return None  # reported at the section
    vals = _resolve_section(kind, sec, mat, ctx.spec, item, sname, pc)
    if vals is None:
        return None
    return sname, sec, mat, vals


def _beam_options(item: Node, kind: str, sec: dict, mat: dict, sname: str, dim: int,
                  pc: ProblemCollector) -> tuple[tuple[float, ...] | None, bool] | None:
    """(orientation vector or None, Timoshenko?) of an element; None if a Timoshenko beam
    lacks its shear areas or shear modulus."""
    orient = vector(item.get("orientation"), 3, pc.problems, "'orientation'") if kind == "beam" else None
    if kind != "beam" and item.get("orientation") is not None:
        pc.problems.append(item.problem("'orientation' applies to beams only", "remove it", key="orientation"))
    if dim == 2 and item.get("orientation") is not None:
        pc.problems.append(item.problem("a 2D beam's orientation is fixed (local y' = global Y)",
                                        "remove 'orientation' or use dimension: 3", key="orientation"))
    theory = sec["theory"]
    th = item.get("theory")
    if th is not None:
        if th.value not in ("euler_bernoulli", "timoshenko"):
            pc.problems.append(th.problem(f"unknown beam theory {th.value!r}", "use euler_bernoulli or timoshenko"))
        else:
            theory = th.value
    timo = kind == "beam" and theory == "timoshenko"
    if timo:
        ok = True
        for k in ("Ay", "Az") if dim == 3 else ("Az",):
            if sec[k] is None:
                pc.problems.append(sec["node"].problem(
                    f"a Timoshenko beam needs the shear area {k} (section '{sname}')",
                    f"add '{k}: <m²>' (e.g. 5/6·A for a rectangle) or use theory: euler_bernoulli"))
                ok = False
        if mat["G"] is None:
            pc.problems.append(mat["node"].problem(
                "a Timoshenko beam needs the shear modulus (give G or nu)", "add 'G: <Pa>' or 'nu: 0.3'"))
            ok = False
        if not ok:
            return None
    return orient, timo


def _mass_option(item: Node, lumped_default: bool, pc: ProblemCollector) -> bool:
    """True for a lumped mass matrix: the element's ``mass:``, else the file's default."""
    mn = item.get("mass")
    if mn is None:
        return lumped_default
    if mn.value not in ("consistent", "lumped"):
        pc.problems.append(mn.problem(f"'mass' must be 'consistent' or 'lumped', got {mn.value!r}", "write mass: lumped"))
        return lumped_default
    return mn.value == "lumped"


def _prestress(item: Node, kind: str, vals: dict, pc: ProblemCollector
               ) -> tuple[float | None, float | None, bool] | None:
    """(tension, stress, Ernst modulus?) of a truss or cable (other kinds may give none);
    None for an Ernst cable without a prestress."""
    if kind not in ("truss", "cable"):
        for k in ("tension", "stress", "ernst"):
            if item.get(k) is not None:
                pc.problems.append(item.problem(f"'{k}' applies to truss/cable elements only", "remove it", key=k))
        return None, None, kind == "cable"
    tension = number(item, "tension", pc.problems, nonneg=True, fix="give the tension >= 0 in N")
    stress = number(item, "stress", pc.problems, nonneg=True, fix="give the stress >= 0 in Pa")
    if tension is not None and stress is not None:
        pc.problems.append(item.problem("give either 'tension' or 'stress', not both", "remove one", key="stress"))
    ernst = _flag(item, "ernst", kind == "cable", pc, "write ernst: false")
    if ernst:
        sigma = stress if stress is not None else (tension / vals["A"] if tension is not None else None)
        if not sigma:
            pc.problems.append(item.problem(
                "a cable with the Ernst modulus needs a prestress (tension or stress > 0)",
                "add 'tension: <N>' or 'stress: <Pa>', or write ernst: false"))
            return None
    return tension, stress, ernst


def _add_segments(item: Node, ref: Node, base_id: str, pairs: list[tuple[Any, Any]],
                  orient: tuple[float, ...] | None, common: dict, ctx: _ElementContext) -> None:
    """One ElementSpec per node pair (``common``: the fields they share); a zero-length pair
    or a beam orientation parallel to its axis is a problem."""
    spec, pc = ctx.spec, ctx.pc
    kind = common["kind"]
    multi = len(pairs) > 1
    scale = max(1.0, float(np.abs(spec.xyz).max())) if pairs else 1.0
    for j, (a, b) in enumerate(pairs):
        ka, kb = _key(a), _key(b)
        eid_j = f"{base_id}.{j + 1}" if multi else base_id
        pa, pb = spec.xyz[ctx.index[ka]], spec.xyz[ctx.index[kb]]
        d = pb - pa
        L = float(np.linalg.norm(d))
        if ka == kb or L <= 1e-9 * scale:
            pc.problems.append(ref.problem(f"element {eid_j} has zero length (nodes {a!r} and {b!r} coincide)",
                                           "join two distinct points (use a rigid link or a spring for coincident nodes)"))
            continue
        o = orient
        if kind == "beam":
            o = _orientation(d / L, orient, spec.dimension)
            if o is None:
                pc.problems.append(item.problem(f"element {eid_j}: the orientation vector is parallel to the element axis",
                                                "give an orientation vector (local y axis) not parallel to the element",
                                                key="orientation"))
                continue
        e = ElementSpec(id=eid_j, nodes=(ka, kb), orientation=o, **common)
        _add_element(spec, e, ctx.seen_ids, pc)


#: the fields of ElementSpec with a default. _Batch makes its elements without the dataclass
#: __init__ (which takes twice as long with its 28 keywords): these, then the fields of a
#: checked entry (every field without a default), then id, nodes, orientation and where.
_ELEMENT_DEFAULTS = {f.name: f.default for f in fields(ElementSpec) if f.default is not MISSING}


def _add_element(spec: BridgeSpec, e: ElementSpec, seen: set, pc: ProblemCollector) -> None:
    if e.id in seen:
        pc.add(e.where.line, e.where.key, f"element id {e.id!r} is used more than once", "give every element a unique id")
    seen.add(e.id)
    spec.elements.append(e)


def _orientation(ex: np.ndarray, given, dim: int):
    """Orientation vector (local y') of a beam: the given one, else global Y (−X for a beam along Y)."""
    if dim == 2:
        v = np.array([0.0, 1.0, 0.0])
    elif given is not None:
        v = np.asarray(given, float)
    elif abs(ex[1]) > 1.0 - 1e-9:
        v = np.array([-1.0, 0.0, 0.0])
    else:
        v = np.array([0.0, 1.0, 0.0])
    c = np.cross(ex, v)
    nv = np.linalg.norm(v)
    if nv == 0 or np.linalg.norm(c) <= 1e-6 * nv:
        return None
    return tuple(float(x) for x in v)


def _resolve_section(kind, sec, mat, spec, item, sname, pc) -> dict | None:
    """Section + material values an element of ``kind`` needs; missing ones reported."""
    snode = sec["node"]
    ok = True

    def need(k, fix):
        nonlocal ok
        if sec[k] is None:
            pc.problems.append(snode.problem(f"section '{sname}' used by a {kind} needs '{k}'", fix))
            ok = False
        return sec[k] or 0.0

    A = need("A", "add 'A: <m²>' (> 0)")
    E = mat["E"] or 0.0
    if mat["E"] is None:
        ok = False
    vals = {"E": E, "A": A, "G": mat["G"] or 0.0}
    if kind == "beam":
        if spec.dimension == 3:
            vals["Iy"] = need("Iy", "add 'Iy: <m⁴>' (> 0), bending about local y")
            vals["Iz"] = need("Iz", "add 'Iz: <m⁴>' (> 0), bending about local z")
            vals["J"] = need("J", "add 'J: <m⁴>' (> 0), torsion constant")
            if mat["G"] is None:
                pc.problems.append(mat["node"].problem("a 3D beam needs the shear modulus (give G or nu)",
                                                       "add 'G: <Pa>' or 'nu: 0.3'"))
                ok = False
        else:
            if sec["Iy"] is None:
                pc.problems.append(snode.problem(f"section '{sname}' used by a 2D beam needs 'I'", "add 'I: <m⁴>' (> 0)"))
                ok = False
            vals["Iy"] = sec["Iy"] or 0.0
            vals["Iz"] = 0.0
            vals["J"] = 0.0
        vals["Ay"] = sec["Ay"] or 0.0
        vals["Az"] = sec["Az"] or 0.0
    rho = mat["density"]
    m = sec["mass_per_length"]
    if m is None:
        if rho is None:
            pc.problems.append(snode.problem(f"section '{sname}' has no mass",
                                             "give the material a density (kg/m³) or the section a mass_per_length (kg/m)"))
            ok = False
            m = 0.0
        else:
            m = rho * A
    vals["m"] = m
    if kind == "beam":
        im = sec["polar_mass_per_length"]
        if im is None:
            # ρ·Ip with Ip = Iy + Iz; with a smeared mass only, scale by m/A (same radius of gyration)
            im = (m / A) * ((sec["Iy"] or 0.0) + (sec["Iz"] or 0.0)) if A else 0.0
            if spec.dimension == 2:
                im = 0.0
        vals["im"] = im
    if kind in ("truss", "cable"):
        gam = mat["unit_weight"]
        if gam is None:
            gam = (m / A) * spec.gravity if A else 0.0
        vals["gamma"] = gam
    return vals if ok else None


def _parse_spring_k(item: Node, pc: ProblemCollector, key: str = "k") -> tuple[float, ...] | None:
    """Spring rates per direction from the mapping under ``key`` (missing directions: 0)."""
    kn = item.get(key)
    if kn is None or not kn.is_map():
        pc.problems.append(item.problem(f"a spring needs '{key}': a mapping direction → rate",
                                        f"write {key}: {{uz: 1.0e9, rx: 1.0e10}} (N/m, N·m/rad)"))
        return None
    ks = [0.0] * 6
    for d, v in kn.items():
        if d not in DIRS:
            pc.problems.append(kn.problem(f"unknown direction '{d}'", f"use one of: {' '.join(DIRS)}", key=d))
            continue
        if not is_number(v.value) or v.value < 0:
            pc.problems.append(v.problem(f"spring rate '{d}' must be a number >= 0", "give N/m or N·m/rad"))
            continue
        ks[DIRS.index(d)] = float(v.value)
    return tuple(ks)


def _check_listed(count: int, where: Node, what: str, pc: ProblemCollector) -> None:
    """Refuse (with the problems so far) ``count`` node ids in lists beyond the ``nodes``
    limit: an alias repeats a list at no cost in the file, and each id costs a check, an
    entry and perhaps a message."""
    problem = limits.exceeded("nodes", count, file=where.file, line=where.line, key=where.path,
                              what=what)
    if problem is not None:
        pc.problems.append(problem)
        pc.raise_if_any()


def _parse_links(node: Node | None, spec: BridgeSpec, known: set, pc: ProblemCollector) -> None:
    if node is None:
        return
    if not node.is_list():
        pc.problems.append(node.problem("'rigid_links' must be a list", "write rigid_links: [{master: 1, slaves: [2, 3]}]"))
        return
    listed = 0
    for item in node.elements():
        if not item.is_map():
            pc.problems.append(item.problem("a rigid link must be a mapping", "write {master: 1, slaves: [2, 3]}"))
            continue
        unknown_keys(item, {"master", "slave", "slaves"}, pc.problems, "a rigid link")
        m = item.get("master")
        slaves: list = []
        if item.get("slave") is not None:
            v = item["slave"].value
            if _is_id(v):
                slaves.append(v)
        if item.get("slaves") is not None:
            slaves += _id_list(item["slaves"], pc, "'slaves'")
        if m is None or not _is_id(m.value) or not slaves:
            pc.problems.append(item.problem("a rigid link needs 'master' and 'slave' or 'slaves'",
                                            "write {master: 1, slaves: [2, 3]}"))
            continue
        listed += len(slaves)
        _check_listed(listed, item, "slaves of rigid links (a node is the slave of one link)", pc)
        for n in [m.value] + slaves:
            if _key(n) not in known:
                pc.problems.append(item.problem(f"node {n!r} is not defined in 'nodes'", "define it or correct the id"))
        for s in slaves:
            if _key(s) == _key(m.value):
                pc.problems.append(item.problem(f"node {s!r} cannot be its own master", "remove it from the slaves"))
                continue
            spec.rigid_links.append((_key(m.value), _key(s), Where(item.line, item.path)))


def _parse_supports(node: Node | None, spec: BridgeSpec, known: set, pc: ProblemCollector) -> None:
    if node is None:
        return
    if not node.is_list():
        pc.problems.append(node.problem("'supports' must be a list", "write supports: [{node: 1, fix: [ux, uy, uz]}]"))
        return
    listed = 0
    for item in node.elements():
        if not item.is_map():
            pc.problems.append(item.problem("a support must be a mapping", "write {node: 1, fix: [ux, uz]}"))
            continue
        unknown_keys(item, {"node", "nodes", "fix", "spring"}, pc.problems, "a support")
        ids: list = []
        if item.get("node") is not None and _is_id(item["node"].value):
            ids.append(item["node"].value)
        if item.get("nodes") is not None:
            ids += _id_list(item["nodes"], pc, "'nodes'")
        if not ids:
            pc.problems.append(item.problem("a support needs 'node' (or 'nodes')", "write node: <id>"))
            continue
        listed += len(ids)
        _check_listed(listed, item, "node ids listed in 'supports'", pc)
        bad = [i for i in ids if _key(i) not in known]
        for i in bad:
            pc.problems.append(item.problem(f"support node {i!r} is not defined in 'nodes'", "define it or correct the id"))
        ids = [i for i in ids if _key(i) in known]
        where = Where(item.line, item.path)
        fx = item.get("fix")
        dirs: set[str] = set()
        if fx is not None:
            v = fx.value
            if v == "all":
                dirs = set(DIRS)
            elif isinstance(v, list) and all(isinstance(d, str) for d in v):
                for d in v:
                    if d not in DIRS:
                        pc.problems.append(fx.problem(f"unknown direction '{d}'", f"use 'all' or directions from: {' '.join(DIRS)}"))
                    else:
                        dirs.add(d)
            else:
                pc.problems.append(fx.problem("'fix' must be 'all' or a list of directions", "write fix: [ux, uy, uz]"))
        sp = None
        if item.get("spring") is not None:
            sp = _parse_spring_k(item, pc, key="spring")
        if fx is None and item.get("spring") is None:
            pc.problems.append(item.problem("a support needs 'fix' and/or 'spring'",
                                            "write fix: [ux, uy, uz] or spring: {uz: 1.0e9}"))
        for i in ids:
            k = _key(i)
            if dirs:
                spec.restraints.setdefault(k, set()).update(dirs)
                spec.restraint_where.setdefault(k, where)
            if sp is not None:
                spec.ground_springs.append((k, sp, where))


def _parse_masses(node: Node | None, spec: BridgeSpec, known: set, pc: ProblemCollector) -> None:
    if node is None:
        return
    if not node.is_list():
        pc.problems.append(node.problem("'masses' must be a list", "write masses: [{node: 3, mass: 1000.0}]"))
        return
    for item in node.elements():
        if not item.is_map():
            pc.problems.append(item.problem("a lumped mass must be a mapping", "write {node: 3, mass: 1000.0}"))
            continue
        unknown_keys(item, {"node", "mass", "inertia"}, pc.problems, "a lumped mass")
        n = item.get("node")
        if n is None or _key(n.value) not in known:
            pc.problems.append(item.problem("a lumped mass needs 'node': a defined node id", "write node: <id>"))
            continue
        m = number(item, "mass", pc.problems, nonneg=True, default=0.0, fix="give the mass >= 0 in kg")
        inertia = (0.0, 0.0, 0.0)
        if item.get("inertia") is not None:
            v = vector(item["inertia"], 3, pc.problems, "'inertia' [Ixx, Iyy, Izz] (kg·m²)")
            if v is not None:
                if min(v) < 0:
                    pc.problems.append(item["inertia"].problem("rotary inertias must be >= 0", "give kg·m² >= 0"))
                else:
                    inertia = v
        spec.masses.append((_key(n.value), m or 0.0, inertia, Where(item.line, item.path)))


def _parse_damping(node: Node | None, pc: ProblemCollector) -> DampingSpec | None:
    if node is None:
        return None
    if not node.is_map():
        pc.problems.append(node.problem("'damping' must be a mapping",
                                        "write damping: {frequencies: [0.2, 2.0], ratios: [0.01, 0.01]}"))
        return None
    unknown_keys(node, {"alpha", "beta", "frequencies", "modes", "ratios", "ratio"}, pc.problems, "damping")
    d = DampingSpec(where=Where(node.line, node.path))
    has_ab = node.get("alpha") is not None or node.get("beta") is not None
    has_f = node.get("frequencies") is not None
    has_m = node.get("modes") is not None
    if has_ab + has_f + has_m != 1:
        pc.problems.append(node.problem("damping needs exactly one of: alpha/beta, frequencies, modes",
                                        "write frequencies: [f1, f2] (Hz) with ratios: [z1, z2]"))
        return None
    if has_ab:
        d.alpha = number(node, "alpha", pc.problems, nonneg=True, default=0.0)
        d.beta = number(node, "beta", pc.problems, nonneg=True, default=0.0)
        return d
    ratios = None
    if node.get("ratios") is not None:
        ratios = vector(node["ratios"], 2, pc.problems, "'ratios'")
    elif node.get("ratio") is not None:
        r = number(node, "ratio", pc.problems, nonneg=True)
        ratios = (r, r) if r is not None else None
    else:
        pc.problems.append(node.problem("missing 'ratios' (or 'ratio')", "add ratios: [0.01, 0.01]"))
    if ratios is not None and (min(ratios) < 0 or max(ratios) >= 1):
        pc.problems.append(node.problem("damping ratios must lie in [0, 1)", "give e.g. 0.01 for 1 %", key="ratios"))
        ratios = None
    d.ratios = ratios
    if has_f:
        f = vector(node["frequencies"], 2, pc.problems, "'frequencies' (Hz)")
        if f is not None and (min(f) <= 0 or f[0] == f[1]):
            pc.problems.append(node["frequencies"].problem("two distinct positive frequencies are needed", "give [f1, f2] in Hz, f1 != f2"))
            f = None
        d.frequencies = f
    else:
        mv = node["modes"].value
        if not (isinstance(mv, list) and len(mv) == 2 and all(_is_int(x) and x >= 1 for x in mv)
                and mv[0] != mv[1]):
            pc.problems.append(node["modes"].problem("'modes' must be two distinct mode numbers (1-based)", "write modes: [1, 5]"))
        else:
            d.modes = (int(mv[0]), int(mv[1]))
    if d.ratios is None or (d.frequencies is None and d.modes is None):
        return None
    return d
