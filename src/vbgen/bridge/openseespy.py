"""Import of an OpenSees model: a live OpenSeesPy domain, or its JSON model print → BridgeModel.

The model is translated into the same document a bridge YAML file gives (docs/bridge-format.md)
and then validated and built by the ordinary stages (``spec.py`` → ``build.py``), so an imported
model is checked like any other and can be written out as a bridge YAML file. What is read and
what is refused: docs/openseespy.md.

Two sources, because neither alone is complete:

* the JSON print (``printModel -JSON``) names every element's type, nodes, transformation,
  releases and materials, but writes numbers with 6 significant digits and leaves out the
  ``fix`` and ``equalDOF``/``rigidLink`` commands and the ``-cMass`` flag;
* the live domain answers, exactly, for node coordinates and masses (``nodeCoord``,
  ``nodeMass``), fixities, multi-point constraints, an element's E, A, I, G, J (parameters),
  its local axes (``eleResponse yaxis``), a spring's material tangent, and the element mass
  (the inertia force under a unit node acceleration, which also tells ``-cMass`` apart).

So from a live domain the JSON print gives the structure and the queries the numbers; from a
file the caller passes the fixities (and which beams use ``-cMass``).
"""

from __future__ import annotations

import json
import math
import re
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np

from ..errors import InputError, Problem
from ..validate import is_number
from .model import BridgeModel

__all__ = ["from_openseespy", "import_openseespy", "SUPPORTED_ELEMENTS"]

#: OpenSees element classes (as the JSON print names them) that vbgen reads.
SUPPORTED_ELEMENTS = ("ElasticBeam3d", "ElasticBeam2d", "ZeroLength")
_SUPPORTED_TEXT = ("elasticBeamColumn (ElasticBeam3d, ElasticBeam2d) with geomTransf Linear and "
                   "no releases, zeroLength (ZeroLength) with Elastic materials")
_LINEAR = {3: "LinearCrdTransf3d", 2: "LinearCrdTransf2d"}
#: zeroLength direction names of the JSON print → vbgen directions (the 2D model lies in X–Z)
_ZL_DIRS = {3: {"P": "ux", "Vy": "uy", "Vz": "uz", "T": "rx", "My": "ry", "Mz": "rz"},
            2: {"P": "ux", "Vy": "uz", "Mz": "ry"}}
#: OpenSees DOF order of a node → vbgen directions (2D: OpenSees y is vbgen Z)
_NODE_DIRS = {3: ("ux", "uy", "uz", "rx", "ry", "rz"), 2: ("ux", "uz", "ry")}
_LIVE = "OpenSees domain"


def import_openseespy():
    """Import and return ``openseespy.opensees``.

    The Linux wheel (package ``openseespylinux``) ships ``lib/libblas.so.3`` beside a
    ``liblapack`` that has no RUNPATH, so on a machine without a system BLAS the import fails
    with "libblas.so.3: cannot open shared object file". Loading the shipped BLAS first, into
    the global symbol namespace, lets the dynamic loader find it when LAPACK asks for it.
    """
    import ctypes
    import importlib.util

    found = importlib.util.find_spec("openseespylinux")
    if found is not None and found.origin:
        lib = Path(found.origin).parent / "lib" / "libblas.so.3"
        if lib.is_file():
            ctypes.CDLL(str(lib), mode=ctypes.RTLD_GLOBAL)
    import openseespy.opensees as ops
    return ops


@dataclass
class _OsModel:
    """An OpenSees model as read: OpenSees tags and DOF order, values in SI."""

    file: str
    ndm: int = 3
    crd: dict[int, list[float]] = field(default_factory=dict)
    mass: dict[int, list[float]] = field(default_factory=dict)
    beams: list[dict] = field(default_factory=list)
    springs: list[dict] = field(default_factory=list)
    fix: dict[int, list[int]] = field(default_factory=dict)       # node → 0/1 per OpenSees DOF
    links: list[tuple[int, int]] = field(default_factory=list)    # (retained, constrained)
    lines: dict[tuple[str, int], int] = field(default_factory=dict)
    problems: list[Problem] = field(default_factory=list)

    def where(self, what: str, tag: int) -> int | None:
        """Line of node/element ``tag`` in the print file (None for a live domain)."""
        return self.lines.get((what, tag))

    def refuse(self, what: str, tag: Any, message: str, fix: str) -> None:
        """Record a problem at node/element ``tag``."""
        line = self.where(what, tag) if isinstance(tag, int) else None
        self.problems.append(Problem(self.file, line, f"{what} {tag}", message, fix))


def from_openseespy(source: str | Path | None = None, *, fix: Mapping[int, Iterable[int]] | None = None,
                    cmass: Iterable[int] | bool = (), links: Iterable[tuple[int, int]] = (),
                    name: str | None = None, yaml_path: str | Path | None = None) -> BridgeModel:
    """Build a :class:`BridgeModel` from an OpenSees model.

    ``source`` None: the live OpenSeesPy domain (printed to a temporary JSON file, numbers then
    read exactly from the domain). A path: a file written by ``printModel("-JSON", "-file",
    path)``; such a file has no ``fix`` commands, so ``fix`` maps node tag → OpenSees 0/1 flags
    (as the ``fix`` command takes them), and ``cmass`` lists the tags of the beams built with
    ``-cMass`` (True: all of them), ``links`` the (retained, constrained) node pairs of its
    ``equalDOF``/``rigidLink`` commands of all DOFs between coincident nodes. ``name`` is the model name (default: the file stem, or
    ``opensees``). ``yaml_path``: also write the bridge YAML there (and build from that file, so
    any later message names it). Unsupported content raises :class:`InputError` naming the
    element tag and type.
    """
    if source is None:
        if fix is not None or cmass not in ((), False) or tuple(links):
            raise InputError(Problem(_LIVE, None, "fix", "'fix', 'cmass' and 'links' are for a JSON print file only",
                                     "leave them out: the live domain's own fix, -cMass and equalDOF are read"))
        osm = _from_live()
    else:
        path = Path(source)
        osm = _parse_print(_read_json(path), str(path), _line_map(path.read_text(encoding="utf-8")))
        _apply_file_options(osm, fix, cmass, links)
    if osm.problems:
        raise InputError(osm.problems)
    label = name or (Path(source).stem if source is not None else "opensees")
    return _build(_bridge_doc(osm, label), yaml_path, osm.file)


# -- reading the JSON print ---------------------------------------------------------------------

def _read_json(path: Path) -> dict:
    """The parsed print file; an unreadable or non-JSON file is an InputError."""
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(Problem(str(path), None, "", f"cannot read the OpenSees print ({exc})",
                                 'write it with ops.printModel("-JSON", "-file", path)')) from None
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError(Problem(str(path), exc.lineno, "", f"not a JSON file ({exc.msg})",
                                 'write it with ops.printModel("-JSON", "-file", path)')) from None
    return doc


def _line_map(text: str) -> dict[tuple[str, int], int]:
    """Line of each node and element of a print: each is one line ``{"name": tag, "ndf"|"type"``."""
    out: dict[tuple[str, int], int] = {}
    pat = re.compile(r'^\s*\{"name": (-?\d+), "(ndf|type)"')
    for i, line in enumerate(text.splitlines(), 1):
        m = pat.match(line)
        if m:
            out.setdefault(("node" if m.group(2) == "ndf" else "element", int(m.group(1))), i)
    return out


def _parse_print(doc: Any, file: str, lines: dict) -> _OsModel:
    """The JSON print → :class:`_OsModel` (problems recorded, not raised)."""
    osm = _OsModel(file=file, lines=lines)
    sam = doc.get("StructuralAnalysisModel") if isinstance(doc, dict) else None
    geo = sam.get("geometry") if isinstance(sam, dict) else None
    props = sam.get("properties", {}) if isinstance(sam, dict) else {}
    if not isinstance(geo, dict) or not isinstance(geo.get("nodes"), list) or not isinstance(props, dict):
        raise InputError(Problem(file, None, "StructuralAnalysisModel", "not an OpenSees JSON model print",
                                 'write it with ops.printModel("-JSON", "-file", path)'))
    _parse_nodes(osm, geo["nodes"])
    transf = {str(t.get("name")): t for t in props.get("crdTransformations", []) if isinstance(t, dict)}
    mats = {str(m.get("name")): m for m in props.get("uniaxialMaterials", []) if isinstance(m, dict)}
    for e in geo.get("elements", []):
        tag, kind = (e.get("name"), e.get("type")) if isinstance(e, dict) else (None, None)
        if not isinstance(tag, int) or not isinstance(e.get("nodes"), list) or len(e["nodes"]) != 2:
            osm.refuse("element", tag if tag is not None else "?", f"element of type {kind!r} is not a two-node element",
                       f"vbgen reads {_SUPPORTED_TEXT}")
        elif kind in ("ElasticBeam3d", "ElasticBeam2d"):
            _parse_beam(osm, e, transf)
        elif kind == "ZeroLength":
            _parse_zero_length(osm, e, mats)
        else:
            osm.refuse("element", tag, f"element {tag} is an OpenSees {kind}, which vbgen does not read",
                       f"vbgen reads {_SUPPORTED_TEXT}; model it with those, or export M and K as Matrix "
                       "Market files (docs/bridge-format.md, 'Imported matrices')")
    return osm


def _parse_nodes(osm: _OsModel, nodes: list) -> None:
    """Coordinates and nodal masses; the model dimension from the first node."""
    for k, n in enumerate(nodes):
        tag = n.get("name") if isinstance(n, dict) else None
        crd = n.get("crd") if isinstance(n, dict) else None
        if not isinstance(tag, int) or not isinstance(crd, list) or not all(is_number(c) for c in crd):
            osm.refuse("node", f"#{k + 1}", "a node without an integer tag and numeric coordinates",
                       "print the model again with printModel -JSON")
            continue
        if k == 0:
            osm.ndm = len(crd)
        ndf = n.get("ndf")
        if (len(crd), ndf) not in ((3, 6), (2, 3)) or len(crd) != osm.ndm:
            osm.refuse("node", tag, f"node {tag} has {len(crd)} coordinates and {ndf} DOFs",
                       "vbgen reads models built with ndm 3 ndf 6 (space frames) or ndm 2 ndf 3 (plane "
                       "frames), one of them for every node")
            continue
        osm.crd[tag] = [float(c) for c in crd]
        m = n.get("mass")
        if m is not None:
            osm.mass[tag] = [float(v) for v in m]


def _parse_beam(osm: _OsModel, e: dict, transf: dict) -> None:
    """An elasticBeamColumn: section values, mass per length, the local y axis (3D)."""
    tag, kind = e["name"], e["type"]
    dim = 3 if kind.endswith("3d") else 2
    t = transf.get(str(e.get("crdTransformation")))
    ttype = t.get("type") if t else None
    bad = []
    if dim != osm.ndm:
        bad.append(f"is a {dim}D element in a {osm.ndm}D model")
    if ttype != _LINEAR[dim]:
        bad.append(f"uses the transformation {ttype} (vbgen's beams are linear: no P-Delta or "
                   "corotational geometric stiffness)")
    if t and any(k in t for k in ("iOffset", "jOffset")):
        bad.append("has rigid joint offsets (-jntOffset)")
    if any(e.get(k, 0) != 0 for k in ("release", "releasez", "releasey")):
        bad.append("has end releases")
    names = ("E", "G", "A", "Jx", "Iy", "Iz", "massperlength") if dim == 3 else ("E", "A", "Iz", "massperlength")
    if not all(is_number(e.get(k)) for k in names):
        bad.append(f"lacks one of {', '.join(names)}")
    if bad:
        osm.refuse("element", tag, f"element {tag} ({kind}) " + "; ".join(bad),
                   "use geomTransf Linear without -jntOffset and no releases (model offsets and hinges "
                   "with extra nodes), or leave the element out")
        return
    b = {k: float(e[k]) for k in names}
    b.update(tag=tag, kind=kind, nodes=list(e["nodes"]), cmass=False)
    if dim == 3:
        vxz = t.get("vecInLocXZPlane")
        b["yaxis"] = _local_y(osm, tag, b["nodes"], vxz)
        if b["yaxis"] is None:
            return
    osm.beams.append(b)


def _local_y(osm: _OsModel, tag: int, nodes: list, vxz: Any) -> list[float] | None:
    """OpenSees' local y = vecxz × x (normalised): vbgen's orientation vector for the same axes."""
    p = [osm.crd.get(n) for n in nodes]
    if None in p or not isinstance(vxz, list) or len(vxz) != 3:
        osm.refuse("element", tag, f"element {tag}: unknown nodes {nodes} or transformation vector",
                   "print the model again with printModel -JSON")
        return None
    x = np.subtract(p[1], p[0])
    y = np.cross(np.asarray(vxz, float), x)
    ny = float(np.linalg.norm(y))
    if ny <= 1e-9 * float(np.linalg.norm(x)) * float(np.linalg.norm(vxz)):
        osm.refuse("element", tag, f"element {tag}: vecxz {vxz} is parallel to the element axis",
                   "give geomTransf a vecxz not parallel to the element")
        return None
    return [float(v) for v in y / ny]


def _parse_zero_length(osm: _OsModel, e: dict, mats: dict) -> None:
    """A zeroLength element in the global axes with Elastic materials → rates per direction."""
    tag = e["name"]
    try:
        tm = np.asarray(e.get("transMatrix", np.eye(3)), float)
    except (TypeError, ValueError):
        tm = np.zeros(0)
    bad = []
    if tm.shape != (3, 3) or np.abs(tm - np.eye(3)).max() > 1e-12:
        bad.append("has an -orient other than the global axes")
    k: dict[str, float] = {}
    dmap = _ZL_DIRS[osm.ndm]
    for mname, dname in zip(e.get("materials", []), e.get("dof", [])):
        m = mats.get(str(mname), {})
        if m.get("type") != "ElasticMaterial" or m.get("eta", 0) != 0 or m.get("Epos") != m.get("Eneg") \
                or not is_number(m.get("Epos")) or m["Epos"] < 0:
            bad.append(f"uses material {mname} ({m.get('type')}), not an Elastic material with E >= 0, "
                       "eta = 0 and Eneg = E")
            continue
        if dname not in dmap:
            bad.append(f"acts in direction {dname}, which a {osm.ndm}D model does not have")
            continue
        k[dmap[dname]] = k.get(dmap[dname], 0.0) + float(m["Epos"])
    if bad:
        osm.refuse("element", tag, f"element {tag} (ZeroLength) " + "; ".join(bad),
                   "use uniaxialMaterial Elastic (no damping) in the global directions; model dashpots "
                   "with the bridge's Rayleigh damping")
        return
    osm.springs.append({"tag": tag, "nodes": list(e["nodes"]), "k": k,
                        "mats": list(e.get("materials", [])), "dofs": list(e.get("dof", []))})


def _apply_file_options(osm: _OsModel, fix: Mapping | None, cmass, links) -> None:
    """The caller's fixities, -cMass tags and rigid links, which a print file does not hold."""
    for pair in links:
        r, c = (tuple(pair) + (None, None))[:2]
        if len(tuple(pair)) != 2 or r not in osm.crd or c not in osm.crd or osm.crd[r] != osm.crd[c]:
            osm.problems.append(Problem(osm.file, None, "links", f"link {tuple(pair)!r}",
                                        "give (retained, constrained) tags of two coincident nodes"))
        else:
            osm.links.append((r, c))
    ndf = 6 if osm.ndm == 3 else 3
    if fix is None:
        osm.problems.append(Problem(osm.file, None, "fix", "a JSON model print has no fix commands",
                                    "pass fix={node tag: (1, 1, 1, 0, 0, 0), ...} as the fix commands of "
                                    "the model, or import the live domain (source=None)"))
        return
    for tag, flags in fix.items():
        flags = list(flags)
        if tag not in osm.crd or len(flags) != ndf or any(f not in (0, 1) for f in flags):
            osm.problems.append(Problem(osm.file, None, f"fix[{tag!r}]", f"fix of node {tag!r}: {flags}",
                                        f"give a node tag of the model and {ndf} flags 0/1"))
            continue
        osm.fix[tag] = flags
    tags = {b["tag"] for b in osm.beams}
    chosen = tags if cmass is True else set(cmass or ())
    for t in sorted(chosen - tags, key=str):
        osm.problems.append(Problem(osm.file, None, "cmass", f"element {t!r} is not a beam of the model",
                                    "list the tags of the elasticBeamColumn elements built with -cMass"))
    for b in osm.beams:
        b["cmass"] = b["tag"] in chosen


# -- the live domain ----------------------------------------------------------------------------

def _from_live() -> _OsModel:
    """Print the live domain, parse the print, then replace its numbers by exact queries."""
    try:
        ops = import_openseespy()
    except ImportError as exc:
        raise InputError(Problem(_LIVE, None, "", f"openseespy cannot be imported ({exc})",
                                 "install openseespy, or pass the path of a JSON model print")) from None
    if not ops.getNodeTags():
        raise InputError(Problem(_LIVE, None, "", "the OpenSees domain has no nodes",
                                 "build the model in OpenSeesPy before importing it"))
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "model.json"
        ops.printModel("-JSON", "-file", str(p))
        osm = _parse_print(_read_json(p), _LIVE, {})
    if osm.problems:
        return osm
    ndf = 6 if osm.ndm == 3 else 3
    for tag in osm.crd:
        osm.crd[tag] = [float(c) for c in ops.nodeCoord(tag)]
        m = [float(v) for v in ops.nodeMass(tag)]
        if any(m):
            osm.mass[tag] = m
    for tag in ops.getFixedNodes():
        flags = [0] * ndf
        for d in ops.getFixedDOFs(tag):
            flags[int(d) - 1] = 1
        osm.fix[tag] = flags
    _live_links(osm, ops, ndf)
    for b in osm.beams:
        _live_beam(ops, b, osm.ndm)
    for s in osm.springs:
        _live_spring(ops, s, osm.ndm)
    return osm


def _live_links(osm: _OsModel, ops, ndf: int) -> None:
    """equalDOF/rigidLink constraints: all DOFs between coincident nodes is a rigid link; any
    other is refused (the domain does not tell an equalDOF from a rigidLink beam apart)."""
    for r in ops.getRetainedNodes():
        for c in ops.getConstrainedNodes(r):
            rd, cd = list(ops.getRetainedDOFs(r, c)), list(ops.getConstrainedDOFs(c, r))
            full = list(range(1, ndf + 1))
            if sorted(rd) == full and sorted(cd) == full and osm.crd[r] == osm.crd[c]:
                osm.links.append((r, c))
            else:
                osm.refuse("constraint", f"{r}-{c}", f"the constraint of node {c} to node {r} (DOFs {cd} to {rd})",
                           "vbgen reads an equalDOF or rigidLink of all DOFs between coincident nodes; join "
                           "other nodes with a stiff elastic beam or write a bridge YAML with rigid_links")


def _exact(printed: float, live: float) -> float:
    """The live value where it is the printed one to the print's 6 digits, else the printed one
    (a query that did not reach the value, e.g. a parameter the element does not know)."""
    return float(live if abs(live - printed) <= 1e-5 * abs(printed) else printed)


def _param(ops, tag: int, name: str) -> float:
    """Value of element ``tag``'s parameter ``name``, through a temporary parameter."""
    ptag = max(ops.getParamTags() or [0]) + 1
    ops.parameter(ptag, "element", tag, name)
    try:
        return float(ops.getParamValue(ptag))
    finally:
        ops.remove("parameter", ptag)


def _live_beam(ops, b: dict, ndm: int) -> None:
    """Exact section values, local y axis and mass (per length, and whether -cMass) of a beam."""
    names = {"E": "E", "A": "A", "Iz": "Iz", "Iy": "Iy", "G": "G", "Jx": "J"} if ndm == 3 else \
        {"E": "E", "A": "A", "Iz": "I"}
    for key, pname in names.items():
        b[key] = _exact(b[key], _param(ops, b["tag"], pname))
    if ndm == 3:
        b["yaxis"] = _live_yaxis(ops, b)
    if b["massperlength"] > 0:
        L = float(np.linalg.norm(np.subtract(ops.nodeCoord(b["nodes"][1]), ops.nodeCoord(b["nodes"][0]))))
        f1, f2 = (_inertia_column(ops, b["tag"], n) for n in b["nodes"])
        h = len(f1) // 2
        total = f1[0] + f1[h] + f2[0] + f2[h]       # rigid unit translation: the element's mass m·L
        b["massperlength"] = _exact(b["massperlength"], total / L)
        # a lumped mass couples no DOFs of the two nodes; the consistent one does
        b["cmass"] = bool(np.abs(f1[h:h + ndm]).max() > 1e-9 * abs(total))


def _live_yaxis(ops, b: dict) -> list[float]:
    """The beam's local y axis as OpenSees computed it (``eleResponse yaxis``), when that is a
    unit vector normal to the element axis of the exact node coordinates and near the axis the
    print gave; else the print's (from the 6-digit vecxz). The print's axis is only a check:
    its coordinates and vecxz are rounded, which on a short element far from the origin moves
    it by more than 1e-5, so it must not be what decides between the two."""
    y = np.asarray(ops.eleResponse(b["tag"], "yaxis"), float)
    x = np.subtract(ops.nodeCoord(b["nodes"][1]), ops.nodeCoord(b["nodes"][0]))
    x = x / np.linalg.norm(x)
    if (y.shape == (3,) and abs(np.linalg.norm(y) - 1.0) <= 1e-9 and abs(float(y @ x)) <= 1e-9
            and np.abs(y - b["yaxis"]).max() <= 1e-2):
        return [float(v) for v in y]
    return b["yaxis"]


def _inertia_column(ops, tag: int, node: int) -> np.ndarray:
    """Column ux of ``node`` of element ``tag``'s mass matrix: the change of its inertia force
    under a unit acceleration of that DOF (the node's acceleration is restored)."""
    a0 = float(ops.nodeAccel(node, 1))
    base = np.asarray(ops.eleDynamicalForce(tag), float)
    ops.setNodeAccel(node, 1, a0 + 1.0, "-commit")
    try:
        return np.asarray(ops.eleDynamicalForce(tag), float) - base
    finally:
        ops.setNodeAccel(node, 1, a0, "-commit")


def _live_spring(ops, s: dict, ndm: int) -> None:
    """Exact rates of a zeroLength: each material's tangent."""
    dmap = _ZL_DIRS[ndm]
    exact: dict[str, float] = {}
    for i, dname in enumerate(s["dofs"], 1):
        exact[dmap[dname]] = exact.get(dmap[dname], 0.0) + float(ops.eleResponse(s["tag"], "material", i, "tangent")[0])
    s["k"] = {d: _exact(v, exact.get(d, v)) for d, v in s["k"].items()}


# -- the bridge document ------------------------------------------------------------------------

def _bridge_doc(osm: _OsModel, name: str) -> dict:
    """The bridge YAML document (docs/bridge-format.md) of the model."""
    dim = osm.ndm
    dirs = _NODE_DIRS[dim]
    doc: dict = {"name": name, "dimension": dim, "materials": {}, "sections": {}}
    doc["nodes"] = [[t, *c] if dim == 3 else [t, c[0], c[1]] for t, c in osm.crd.items()]
    doc["elements"] = [_beam_entry(b, dim, doc) for b in osm.beams]
    doc["elements"] += [{"id": s["tag"], "type": "spring", "nodes": s["nodes"], "k": s["k"]} for s in osm.springs]
    doc["supports"] = [{"node": t, "fix": [d for d, f in zip(dirs, flags) if f]}
                       for t, flags in osm.fix.items() if any(flags)]
    doc["rigid_links"] = [{"master": r, "slave": c} for r, c in osm.links]
    doc["masses"] = [_mass_entry(osm, t, m) for t, m in osm.mass.items() if any(m)]
    for key in ("elements", "supports", "rigid_links", "masses", "materials", "sections"):
        if not doc[key]:
            del doc[key]
    if osm.problems:
        raise InputError(osm.problems)
    return doc


def _beam_entry(b: dict, dim: int, doc: dict) -> dict:
    """A beam element; its material and section (shared by beams with equal values) go to ``doc``."""
    rho = b["massperlength"]
    if dim == 3:
        # OpenSees' consistent mass has torsional inertia ρ·J/A per length, its lumped mass none
        im = rho * b["Jx"] / b["A"] if b["cmass"] else 0.0
        mat = {"E": b["E"], "G": b["G"]}
        sec = {"A": b["A"], "Iy": b["Iy"], "Iz": b["Iz"], "J": b["Jx"], "mass_per_length": rho,
               "polar_mass_per_length": im}
    else:
        mat = {"E": b["E"]}
        sec = {"A": b["A"], "I": b["Iz"], "mass_per_length": rho}
    mname = _shared(doc["materials"], mat, "m")
    sname = _shared(doc["sections"], {"material": mname, **sec}, "s")
    entry = {"id": b["tag"], "nodes": b["nodes"], "section": sname,
             "mass": "consistent" if b["cmass"] else "lumped"}
    if dim == 3:
        entry["orientation"] = b["yaxis"]
    return entry


def _shared(table: dict, values: dict, prefix: str) -> str:
    """Name of ``values`` in ``table`` (added as ``<prefix><n>`` when new)."""
    for k, v in table.items():
        if v == values:
            return k
    k = f"{prefix}{len(table) + 1}"
    table[k] = values
    return k


def _mass_entry(osm: _OsModel, tag: int, m: list[float]) -> dict:
    """A lumped mass; vbgen's act alike in ux, uy, uz, so unequal translational masses are refused."""
    trans = m[:3] if osm.ndm == 3 else m[:2]
    inertia = m[3:6] if osm.ndm == 3 else [0.0, m[2], 0.0]
    if any(v != trans[0] for v in trans) or min(m) < 0:
        osm.refuse("node", tag, f"node {tag} has the masses {m}: unequal translational masses (or a "
                   "negative one)", "give one mass in every translation (mass tag m m m Ixx Iyy Izz; 2D: "
                   "m m Izz)")
    return {"node": tag, "mass": float(trans[0]), "inertia": [float(v) for v in inertia]}


# A string written bare in a flow item: a letter or underscore, then letters, digits or
# underscores, and none of the words a YAML reader takes for something else
_BARE = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
_NOT_BARE = {"true", "false", "null", "yes", "no", "on", "off", "y", "n"}


def _bare(value) -> bool:
    """True for a scalar :func:`_flow` writes exactly as YAML reads it back."""
    if type(value) is bool or type(value) is int:
        return True
    if type(value) is float:
        return math.isfinite(value)
    if type(value) is str:
        return bool(_BARE.match(value)) and value.lower() not in _NOT_BARE
    return False


def _flowable(value) -> bool:
    """A bare scalar, or a list or mapping (bare keys) of flowable values."""
    if isinstance(value, dict):
        return all(type(k) is str and _bare(k) and _flowable(v) for k, v in value.items())
    if isinstance(value, list):
        return all(_flowable(v) for v in value)
    return _bare(value)


def _one_per_line(value) -> bool:
    """A list of lists or mappings that :func:`_flow` can write, one item per line."""
    return (isinstance(value, list) and bool(value)
            and all(isinstance(v, (list, dict)) and _flowable(v) for v in value))


def _flow(value) -> str:
    """One flow item of :func:`_flowable` values (floats as ``repr``: exact)."""
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k}: {_flow(v)}" for k, v in value.items()) + "}"
    if isinstance(value, list):
        return "[" + ", ".join(_flow(v) for v in value) + "]"
    if type(value) is bool:
        return "true" if value else "false"
    return repr(value) if type(value) is float else str(value)


def bridge_yaml_text(doc: dict) -> str:
    """A bridge document (plain dicts, lists and scalars, in the order of the keys) as bridge
    YAML: the lists of nodes, elements, supports … one item per line, the form vbgen's reader
    takes in one fast pass (docs/performance.md, "Reading a big bridge file"; a YAML dumper
    writes a mapping with a list in it over several lines, which reads 10–60 times slower);
    everything else, and any list with a string that is not a bare word, by a YAML dumper."""
    import io

    from ruamel.yaml import YAML

    yaml = YAML(typ="safe", pure=True)
    yaml.default_flow_style = None          # short lists and mappings on one line
    yaml.representer.sort_base_mapping_type_on_output = False
    block = YAML(typ="safe", pure=True)     # a top-level scalar: "key: value", not "{key: value}"
    block.default_flow_style = False
    for dumper in (yaml, block):
        dumper.width = 1 << 16              # no folding of a long string
        # non-ASCII escaped: ruamel writes a raw NEL (U+0085) into a quoted string, which a
        # YAML reader takes for a line break
        dumper.allow_unicode = False
    buf = io.StringIO()
    for key, value in doc.items():
        if not isinstance(value, (dict, list)):
            block.dump({key: value}, buf)
        elif _one_per_line(value):
            buf.write(f"{key}:\n")
            buf.writelines(f"- {_flow(item)}\n" for item in value)
        else:
            yaml.dump({key: value}, buf)
    return buf.getvalue()


def _build(doc: dict, yaml_path: str | Path | None, source: str) -> BridgeModel:
    """Dump the document as YAML and build it by the ordinary stages (validation included)."""
    from ..atomic import write_atomic
    from ..yamlio import load_yaml_text
    from .build import build_bridge, load_bridge
    from .spec import parse_spec

    # the source name goes into a comment: every character that could end it is replaced
    shown = "".join(c if c.isprintable() else "?" for c in Path(source).name)
    text = (f"# bridge model imported by vbgen from an OpenSees model ({shown})\n"
            + bridge_yaml_text(doc))
    if yaml_path is not None:
        write_atomic(yaml_path, text)
        return load_bridge(yaml_path)
    spec = parse_spec(load_yaml_text(text, f"<{source}, as bridge YAML>"), Path.cwd())
    return build_bridge(spec)
