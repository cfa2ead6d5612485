"""Static influence lines of force and displacement outputs along a lane (docs/influence-lines.md).

The influence line η(s) of a quantity q is its value under a unit downward force (1 N) at the
position s of a lane, at a lateral position in the lane; q = Σ P_i η(s_i) for axle loads P_i and
∫ p η ds for a distributed load p (N/m). Every ordinate is found by reciprocity, one static solve
per quantity for all positions:

* force quantities (section forces, reactions, member and rigid-link forces) through
  :meth:`vbgen.bridge.forces.ForceSet.influence` (exact for a point load anywhere in a beam:
  the section forces are recovered by equilibrium, docs/section-forces.md);
* a node displacement u = r·u_free (r a row of the free-to-full map T): with K W = rᵀ,
  η(s) = −N(s)·W, N(s) the lane's shape vector (a downward unit force is the load −Nᵀ).

The outputs are the scenario's ``outputs:`` entries (``sections``, ``reactions``, ``members``,
``links`` and the node and lane displacements of ``bridge``), given as a mapping or as short
text forms (``section:girder.10@0.5:My``, :func:`parse_output_text`). Positions: the lane's deck
from ``lane.bridge_start`` to ``lane.bridge_end`` (on the approach and the exit the load is on
the ground and every ordinate is zero): every node of the lane's girder lines, every section
station on them (and a point a hair before it, where a shear line jumps), and
``points_per_element`` points per element of the first line or a uniform ``step``.

Public API::

    lines = influence_lines("bridge.yaml", "lane1", ["section:girder.10@0.5:My", "reaction:0"])
    s, table, quantities = lines            # (n,), (n, nq), [InfluenceQuantity]
    lines.summary(); lines.csv_text(); lines.plot_png()
"""

from __future__ import annotations

import difflib
import io
import math
import os
import re
import stat
import warnings
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from .. import __version__, limits
from ..errors import InputError, Problem, suggest
from ..yamlio import Node, load_yaml

__all__ = [
    "DEFAULT_POINTS_PER_ELEMENT",
    "MAX_POINTS_PER_ELEMENT",
    "MAX_POSITIONS",
    "OUTPUT_FORMS",
    "InfluenceLines",
    "InfluenceQuantity",
    "influence_lines",
    "parse_output_text",
]

#: Points per element of the lane's first girder line when no step is given.
DEFAULT_POINTS_PER_ELEMENT = 20
#: Most points per element (more resolves nothing: the lines are cubics between nodes).
MAX_POINTS_PER_ELEMENT = 1000
#: Most load positions of one call (a 2 km deck at 1 cm); ``--lift-limits`` lifts it. The
#: reciprocity step holds (positions × shape width × quantities) values at once.
MAX_POSITIONS = 200_000

#: The text forms of an output, for help texts and messages.
OUTPUT_FORMS = ("section:ELEMENT@AT[:COMPONENTS]", "section:LINE+X[:COMPONENTS]",
                "reaction:NODE[:COMPONENTS]", "member:ELEMENT[:COMPONENTS]",
                "link:SLAVE[:COMPONENTS]", "node:NODE[:DOFS]")

# text kind → the outputs: group its entry joins ("nodes" is this module's own: displacements)
_KINDS = {"section": "sections", "reaction": "reactions", "member": "members", "link": "links",
          "node": "nodes"}
_FORCE_GROUPS = ("sections", "reactions", "members", "links")
# keys of a scenario's outputs: that are results of a run, not quantities with an influence line
_RUN_ONLY = ("points", "vehicle", "body_points", "contact_forces", "envelopes")
_BRIDGE_KEYS = {"name", "node", "dof", "lane", "s", "offset"}
_DOFS = ("ux", "uy", "uz", "rx", "ry", "rz")
_PLANE_DOFS = ("ux", "uz", "ry")          # what a node of a 2D (X–Z) model can do
_LABEL = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_+\-]{0,63}\Z")   # as vbgen.validate.label
_EXAMPLE = "section:girder.10@0.5:My"

# quantity unit → (its ordinate per unit load, the area's unit, the plot's axis label)
_PER_UNIT_LOAD = {
    "N·m": ("m", "m²", "moment per unit load (N·m/N = m)"),
    "N": ("1", "m", "force per unit load (N/N)"),
    "m": ("m/N", "m²/N", "displacement per unit load (m/N)"),
    "rad": ("rad/N", "rad·m/N", "rotation per unit load (rad/N)"),
}


@dataclass(frozen=True)
class InfluenceQuantity:
    """One influence line: ``name`` (``<output>.<component>``), ``kind`` (section, axial,
    spring, reaction, link, displacement), ``unit`` of its ordinates (per newton of load: ``m``
    for a moment, ``1`` for a force, ``m/N`` for a displacement, ``rad/N`` for a rotation),
    ``quantity_unit`` (the quantity's own: N·m, N, m, rad), ``label`` (where, in words) and
    ``source`` (the text form, or the file and line it was asked for at)."""

    name: str
    kind: str
    unit: str
    quantity_unit: str
    label: str
    source: str

    @property
    def column(self) -> str:
        """The CSV column: ``<name> (<unit>)``."""
        return f"{self.name} ({self.unit})"

    @property
    def area_unit(self) -> str:
        """Unit of the area under the line (ordinate × m); numerically the quantity, in its
        own unit, under a uniform load of 1 N/m."""
        return _PER_UNIT_LOAD[self.quantity_unit][1]


@dataclass
class InfluenceLines:
    """Influence lines along one lane: ``s`` (n,) lane positions (m), ``x`` (n,) their distance
    from the bridge start (m), ``table`` (n, nq) the ordinates, ``quantities``
    [:class:`InfluenceQuantity`]; ``bridge`` (file), ``bridge_name``, ``lane``, ``offset`` (m,
    from the lane centre, left of travel positive), ``e`` (m, the same from the lane's first
    girder line), ``bridge_start``, ``bridge_end`` (s of the deck's ends, m).

    Unpacks as ``s, table, quantities``.
    """

    s: np.ndarray
    x: np.ndarray
    table: np.ndarray
    quantities: list
    bridge: str
    bridge_name: str
    lane: str
    offset: float
    e: float
    bridge_start: float
    bridge_end: float
    notes: list = field(default_factory=list)

    def __iter__(self):
        return iter((self.s, self.table, self.quantities))

    def column(self, name: str) -> np.ndarray:
        """The ordinates of quantity ``name`` (``<output>.<component>``)."""
        for k, q in enumerate(self.quantities):
            if q.name == name:
                return self.table[:, k]
        raise KeyError(f"no influence line {name!r}; there are "
                       f"{', '.join(q.name for q in self.quantities)}")

    # -- results ---------------------------------------------------------------------------
    def summary(self) -> dict:
        """What influence.json holds: the run's data and, per quantity, the largest and smallest
        ordinate and where, and the areas of the positive and the negative parts."""
        out = {}
        for k, q in enumerate(self.quantities):
            eta = self.table[:, k]
            i_max, i_min = int(np.argmax(eta)), int(np.argmin(eta))
            pos, neg = _signed_areas(self.s, eta)
            out[q.name] = {
                "kind": q.kind, "unit": q.unit, "location": q.label, "source": q.source,
                "max": {"value": float(eta[i_max]), "s_m": float(self.s[i_max]),
                        "x_m": float(self.x[i_max])},
                "min": {"value": float(eta[i_min]), "s_m": float(self.s[i_min]),
                        "x_m": float(self.x[i_min])},
                "area_positive": pos, "area_negative": neg, "area": pos + neg,
                "area_unit": q.area_unit,
                "uniform_load_effect_unit": f"{q.quantity_unit} per N/m",
            }
        return {
            "vbgen": __version__,
            "bridge": self.bridge, "bridge_name": self.bridge_name, "lane": self.lane,
            "offset_m": self.offset, "lateral_position_m": self.e,
            "bridge_start_s_m": self.bridge_start, "bridge_end_s_m": self.bridge_end,
            "positions": len(self.s),
            "load": "a unit downward force (1 N) at s; zero on the approach and the exit",
            "areas": "trapezoidal rule on the positions, split where the line crosses zero; "
                     "numerically the quantity under a uniform load of 1 N/m over the part",
            "quantities": out,
        }

    def csv_text(self) -> str:
        """influence.csv: s_m, x_m, then one column per quantity ``<name> (<unit>)``."""
        import csv

        buf = io.StringIO()
        w = csv.writer(buf, lineterminator="\n")
        w.writerow(["s_m", "x_m"] + [q.column for q in self.quantities])
        # 15 significant digits: the ordinates are exact to round-off, and so is the file
        for i in range(len(self.s)):
            w.writerow([f"{self.s[i]:.15g}", f"{self.x[i]:.15g}"]
                       + [f"{v:.15g}" for v in self.table[i]])
        return buf.getvalue()

    def plot_png(self) -> bytes:
        """influence.png: one panel per unit, every line against x (m from the bridge start),
        distinct colours and dashes, the legend beside the axes when long. Drawn without pyplot
        and without touching the backend (:mod:`vbgen.study.plotkit`)."""
        from .plotkit import legend, line_style, new_figure, png_bytes

        groups: dict[str, list[int]] = {}
        for k, q in enumerate(self.quantities):
            groups.setdefault(q.quantity_unit, []).append(k)
        wide = max(len(c) for c in groups.values()) > 6
        fig = new_figure(9.5 if wide else 8, 3.0 * len(groups) + 0.6)
        axes = fig.subplots(len(groups), 1, sharex=True, squeeze=False)
        for ax, (unit, cols) in zip(axes[:, 0], groups.items()):
            for i, k in enumerate(cols):
                ax.plot(self.x, self.table[:, k], lw=1.0, label=self.quantities[k].name,
                        **line_style(i))
            ax.axhline(0.0, color="0.3", lw=0.5)
            ax.set_ylabel(_PER_UNIT_LOAD[unit][2])
            ax.grid(True, lw=0.3)
            legend(ax, len(cols))
        axes[-1, 0].set_xlabel(f"x (m from the bridge start; s = x + {self.bridge_start:g} m)")
        axes[0, 0].set_title(f"influence lines: {self.bridge_name}, lane {self.lane}, "
                             f"offset {self.offset:g} m (unit downward load)")
        return png_bytes(fig)


def _signed_areas(s: np.ndarray, eta: np.ndarray) -> tuple[float, float]:
    """(∫ max(η, 0) ds, ∫ min(η, 0) ds) of the piecewise-linear line through the points, each
    interval split where it crosses zero (so a sign change costs no accuracy of its own)."""
    if len(s) < 2:
        return 0.0, 0.0
    h = np.diff(s)
    a, b = eta[:-1], eta[1:]
    both_pos = (a >= 0) & (b >= 0)
    both_neg = (a <= 0) & (b <= 0)
    trap = 0.5 * h * (a + b)
    pos = float(np.sum(np.where(both_pos, trap, 0.0)))
    neg = float(np.sum(np.where(both_neg & ~both_pos, trap, 0.0)))
    cross = ~both_pos & ~both_neg
    if np.any(cross):
        ac, bc, hc = a[cross], b[cross], h[cross]
        t = ac / (ac - bc)                   # where the line is zero, as a fraction of h
        up = 0.5 * hc * np.where(ac > 0, ac * t, bc * (1 - t))
        down = 0.5 * hc * np.where(ac < 0, ac * t, bc * (1 - t))
        pos += float(np.sum(up))
        neg += float(np.sum(down))
    return pos, neg


# -- the text forms -----------------------------------------------------------------------------

class _Bad(Exception):
    """A text form that cannot be read: (message, fix)."""


def _number(text: str, what: str, fix: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise _Bad(f"{what} {text!r} is not a number", fix) from None
    if not math.isfinite(v):
        raise _Bad(f"{what} {text!r} is not a finite number", fix)
    return v


def parse_output_text(text: str) -> tuple[str, dict]:
    """(group, entry) of a text form: ``[NAME=]KIND:PLACE[:COMPONENTS]``.

    ``section:ELEMENT@AT`` (AT the station as a fraction of the element, 0 … 1),
    ``section:LINE+X`` (X m along the girder line LINE), ``reaction:NODE``, ``member:ELEMENT``,
    ``link:SLAVE``, ``node:NODE`` (DOFS default uz); COMPONENTS a comma-separated list (default:
    every component the member has). The entry is a scenario ``outputs:`` entry of the group
    (``sections``, ``reactions``, ``members``, ``links``; ``nodes`` for a displacement, whose
    ``dof`` is a list). Raises :class:`ValueError` (message, fix) for a text it cannot read;
    the names are checked against the bridge later.
    """
    try:
        return _parse_text(text)
    except _Bad as exc:
        raise ValueError(*exc.args) from None


def _parse_text(text: str) -> tuple[str, dict]:
    raw = str(text).strip()
    forms = "one of " + ", ".join(OUTPUT_FORMS) + f", e.g. {_EXAMPLE}"
    if not raw:
        raise _Bad("the output is empty", f"give {forms}")
    head, sep, rest = raw.partition(":")
    name = None
    if "=" in head:                       # NAME=kind:…
        name, head = (p.strip() for p in head.split("=", 1))
        if not _LABEL.match(name):
            raise _Bad(f"the name {name!r} must be letters, digits, '_', '-' or '+' (at most 64)",
                       "give a name without '.', '/', ':' or spaces, e.g. M_mid=section:girder.10@0.5")
    kind = head.strip()
    if kind not in _KINDS:
        if not sep:
            raise _Bad(f"{raw!r} is not an output (no KIND: before the place)", f"give {forms}")
        raise _Bad(f"unknown output kind {kind!r}",
                   f"{suggest(kind, _KINDS)}use one of {', '.join(_KINDS)}: {forms}")
    parts = rest.split(":")
    if not sep or not parts[0].strip():
        raise _Bad(f"{kind!r} needs a place after ':'",
                   f"write {next(f for f in OUTPUT_FORMS if f.startswith(kind + ':'))}")
    if len(parts) > 2:
        raise _Bad(f"too many ':' in {raw!r} (KIND:PLACE:COMPONENTS)",
                   "separate the components by commas, e.g. section:girder.10@0.5:My,Vz; an id "
                   "with ':' in it needs an --outputs file")
    place = parts[0].strip()
    comps = None
    if len(parts) == 2:
        comps = [c.strip() for c in parts[1].split(",")]
        if not parts[1].strip():
            raise _Bad(f"nothing after the last ':' in {raw!r}",
                       "list the components after ':' separated by commas (e.g. :My,Vz), or "
                       "leave out the ':' for all of them")
        if not all(comps):
            raise _Bad(f"an empty component in {parts[1]!r}",
                       "list the components after ':' separated by commas, e.g. :My,Vz")
    entry: dict = {} if name is None else {"name": name}
    if kind == "section":
        entry.update(_section_place(place))
    elif kind in ("reaction", "node"):
        entry["node"] = place
    elif kind == "member":
        entry["element"] = place
    else:
        entry["slave"] = place
    if comps is not None:
        entry["dof" if kind == "node" else "components"] = comps
    elif kind == "node":
        entry["dof"] = ["uz"]
    return _KINDS[kind], entry


def _section_place(place: str) -> dict:
    """{element, at} of ELEMENT@AT or {line, x} of LINE+X."""
    if "@" in place:
        element, at = place.rsplit("@", 1)
        if not element.strip():
            raise _Bad(f"no element before '@' in {place!r}", "write section:ELEMENT@AT, e.g. "
                       + _EXAMPLE)
        return {"element": element.strip(),
                "at": _number(at.strip(), "the station AT", "give AT as a fraction of the "
                              "element, 0 at its first node … 1 at its second, e.g. girder.10@0.5")}
    # LINE+X: the first '+' whose right side is a number (a line id may hold a '+')
    for k, ch in enumerate(place):
        if ch == "+" and k > 0:
            try:
                x = float(place[k + 1:])
            except ValueError:
                continue
            if not math.isfinite(x):
                break
            return {"line": place[:k].strip(), "x": x}
    if "+" in place:
        raise _Bad(f"no station X (m) after '+' in {place!r}",
                   "write section:LINE+X with X in m along the girder line, e.g. girder+15")
    raise _Bad(f"{place!r} is no section station",
               "give ELEMENT@AT (AT 0 … 1 of the element, e.g. girder.10@0.5) or LINE+X (X m "
               "along a girder line, e.g. girder+15)")


# -- the computation ----------------------------------------------------------------------------

def _nearest(value, choices) -> str:
    """' (nearest: X)' for the closest valid name, or ''; compared without regard to case."""
    pool: dict[str, str] = {}
    for c in choices:
        pool.setdefault(str(c).lower(), str(c))
    hit = difflib.get_close_matches(str(value).lower(), list(pool), n=1, cutoff=0.0) if pool else []
    return f" (nearest: {pool[hit[0]]!r})" if hit else ""


def _not_a_regular_file(path) -> str | None:
    """Why ``path`` must not be read at all (a device such as /dev/zero never ends, a pipe may
    never be written), or None: a regular file, a folder or a missing path, of which the
    reader says what is wrong."""
    try:
        mode = os.stat(os.fspath(path)).st_mode
    except (OSError, TypeError, ValueError):
        return None
    if stat.S_ISREG(mode) or stat.S_ISDIR(mode):
        return None
    return "is not a regular file (a device, a pipe or a socket), so it is not read"


def _cli(key: str, message: str, fix: str) -> Problem:
    """A problem of a command-line argument (the Python API names its arguments the same)."""
    return Problem("command line", None, key, message, fix)


@dataclass
class _Request:
    """What was asked: force sets (with the source of each), displacement rows."""

    forces: list = field(default_factory=list)         # [(ForceSet, source)]
    rows: list = field(default_factory=list)           # [(InfluenceQuantity, sparse 1 × ndof)]
    order: list = field(default_factory=list)          # [("force", i) | ("rows", i)]


def influence_lines(bridge, lane: str, outputs=(), *, outputs_file=None, step: float | None = None,
                    points_per_element: int | None = None, offset: float = 0.0) -> InfluenceLines:
    """Static influence lines along ``lane`` of the ``outputs`` of ``bridge``.

    ``bridge``: a bridge YAML file (or a built model); ``lane``: a lane name of it; ``outputs``:
    text forms (:func:`parse_output_text`) and/or one ``outputs:`` mapping (scenario format,
    docs/section-forces.md); ``outputs_file``: a YAML file with such a mapping (``outputs:``,
    or the mapping itself). Positions: every node of the lane's first girder line and every
    section station on it, plus ``points_per_element`` (default 20) evenly spaced points per
    element, or a uniform ``step`` (m) from the bridge start; ``offset``: the load's lateral
    position from the lane centre (m, left of travel positive).

    Every mistake is a :class:`Problem`, raised together as one :class:`InputError`, named as
    the command's arguments (``--lane``, ``--output <text>``) or by file and line. Outputs of a
    file that have no influence line (envelopes, vehicle outputs) are skipped with a warning.
    """
    from ..bridge.build import load_bridge
    from ..road.lanes import build_lanes

    problems: list[Problem] = []
    step, ppe, offset = _check_arguments(step, points_per_element, offset, problems)
    built = hasattr(bridge, "T") and hasattr(bridge, "static")
    odd = None if built else _not_a_regular_file(bridge)
    if odd is not None:                  # /dev/zero would be read until the memory is gone
        raise InputError(problems + [Problem(str(bridge), None, "", odd,
                                             "give the bridge YAML file")])
    try:
        model = bridge if built else load_bridge(bridge)
        lanes = {ln.name: ln for ln in build_lanes(model)}
    except InputError as exc:            # reported with the arguments' own problems
        raise InputError(problems + exc.problems) from None
    bridge_file = str(getattr(model, "file", bridge))
    the_lane = lanes.get(lane) if isinstance(lane, str) else None
    if the_lane is None:
        problems.append(_cli("--lane", f"no lane {lane!r} in {bridge_file}{_nearest(lane, lanes)}",
                             f"give one of its lanes: {', '.join(lanes)}" if lanes else
                             "add a 'lanes:' block to the bridge file (docs/lanes.md)"))
    else:
        e = the_lane.offset + float(offset)
        lo = float(the_lane.girder_y.min()) - the_lane.overhang
        hi = float(the_lane.girder_y.max()) + the_lane.overhang
        if not lo <= e <= hi:
            problems.append(_cli("--offset", f"--offset {offset:g} m puts the load at {e:g} m "
                                 f"from the first girder line of lane {lane!r}, off the deck "
                                 f"({lo:g} … {hi:g} m with its overhang)",
                                 f"give --offset between {lo - the_lane.offset:g} and "
                                 f"{hi - the_lane.offset:g} (m from the lane centre)"))
    request = _read_outputs(model, lanes, outputs, outputs_file, problems)
    if not problems and not request.order:
        problems.append(_cli("--output", "no output asked for",
                             f"give --output {_EXAMPLE} (forms: {', '.join(OUTPUT_FORMS)}), "
                             "or --outputs FILE.yaml"))
    if not problems:
        s = _positions(model, the_lane, step, ppe, request, problems)
    if problems:
        raise InputError(problems)
    table, quantities = _evaluate(model, the_lane, s, the_lane.offset + float(offset), request)
    return InfluenceLines(s=s, x=s - the_lane.bridge_start, table=table, quantities=quantities,
                          bridge=bridge_file, bridge_name=str(model.name), lane=the_lane.name,
                          offset=float(offset), e=float(the_lane.offset + float(offset)),
                          bridge_start=float(the_lane.bridge_start),
                          bridge_end=float(the_lane.bridge_end))


def _check_arguments(step, points_per_element, offset, problems) -> tuple:
    """(step, points per element, offset) checked; a bad one is a problem and its default."""
    if step is not None and points_per_element is not None:
        problems.append(_cli("--step", "both --step and --points-per-element are given",
                             "give one of them: the positions are a uniform step or a number "
                             "of points per element"))
    if step is not None and not (_finite(step) and step > 0):
        problems.append(_cli("--step", f"--step must be a length > 0 (m), got {step!r}",
                             "give e.g. --step 0.25"))
        step = None
    ppe = DEFAULT_POINTS_PER_ELEMENT if points_per_element is None else points_per_element
    if not (isinstance(ppe, (int, np.integer)) and not isinstance(ppe, bool)
            and 1 <= ppe <= MAX_POINTS_PER_ELEMENT):
        problems.append(_cli("--points-per-element", f"--points-per-element must be a whole "
                             f"number in 1 … {MAX_POINTS_PER_ELEMENT}, got {ppe!r}",
                             f"give e.g. --points-per-element {DEFAULT_POINTS_PER_ELEMENT}"))
        ppe = DEFAULT_POINTS_PER_ELEMENT
    if not _finite(offset):
        problems.append(_cli("--offset", f"--offset must be a number (m), got {offset!r}",
                             "give the lateral position from the lane centre, e.g. --offset 0"))
        offset = 0.0
    return step, ppe, offset


def _finite(v) -> bool:
    return (isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)
            and math.isfinite(float(v)))


def _file_mappings(outputs_file, problems) -> list:
    """The ``outputs:`` mapping of an ``--outputs`` file (a list of one, or none after a
    problem): a regular YAML file whose ``outputs:`` (or whose top level) lists outputs."""
    mappings: list = []
    odd = _not_a_regular_file(outputs_file) if outputs_file is not None else None
    try:
        if odd is not None:              # /dev/zero would be read until the memory is gone
            raise InputError(Problem(str(outputs_file), None, "", odd,
                                     "give --outputs a YAML file with an 'outputs:' mapping"))
        root = load_yaml(outputs_file) if outputs_file is not None else None
    except InputError as exc:            # reported with the other problems
        problems.extend(exc.problems)
        root = None
    if root is not None:
        if root.has("outputs"):
            mappings.append(root["outputs"])
        elif root.is_map() and any(root.has(k) for k in ("nodes", "elements", "materials")):
            # a bridge file has 'sections:' too (of the beams): not an outputs mapping
            problems.append(root.problem("this is a bridge file (nodes:, elements:), not a file of "
                                         "outputs", "give --outputs a YAML file with an 'outputs:' "
                                         "mapping, e.g. outputs: {sections: [{name: M, line: "
                                         "girder, x: 15.0}]} (docs/influence-lines.md)"))
        elif root.is_map() and any(root.has(k) for k in _FORCE_GROUPS + ("bridge",)):
            mappings.append(Node(root.file, root.value, "outputs", root.line))
        else:
            problems.append(root.problem("no 'outputs:' mapping in the file",
                                         "write outputs: {sections: [{name: M, line: girder, x: "
                                         "15.0}]} (docs/section-forces.md)"))
    return mappings


def _read_outputs(model, lanes, outputs, outputs_file, problems) -> _Request:
    """The request of an outputs file, an outputs mapping and the text forms, in that order."""
    from .force_outputs import parse_force_outputs

    req = _Request()
    taken: set = set()

    def add_forces(fs, source):
        if fs is not None:
            req.forces.append((fs, source))
            req.order.append(("force", len(req.forces) - 1))

    mappings = _file_mappings(outputs_file, problems)
    if isinstance(outputs, (str, os.PathLike, dict, Node)):   # one output, not a list of them
        outputs = [outputs]
    texts = []
    for item in outputs or ():
        if isinstance(item, Node):
            mappings.append(item)
        elif isinstance(item, dict):
            mappings.append(Node("<outputs>", item, "outputs", None))
        else:
            texts.append(item)
    for onode in mappings:
        if not onode.is_map():
            problems.append(onode.problem("'outputs' must be a mapping",
                                          "write outputs: {sections: [...], reactions: [...]}"))
            continue
        for key in onode.keys():   # noqa: SIM118 - a Node is no dict
            if key in _RUN_ONLY:
                warnings.warn(f"{onode.file}:{onode.key_line(key) or '?'}: outputs.{key} are "
                              "results of a run, with no static influence line: skipped")
        problems.extend(onode.unknown_keys(_FORCE_GROUPS + ("bridge",) + _RUN_ONLY, "outputs"))
        add_forces(parse_force_outputs(onode, model, lanes, problems, taken), onode.file)
        bnode = onode.get("bridge")
        if bnode is not None:
            if not bnode.is_list():
                problems.append(onode.problem("outputs.bridge must be a list",
                                              "write bridge: [{name: mid, node: 10, dof: uz}]",
                                              key="bridge"))
            else:
                for k, item in enumerate(bnode.elements()):
                    _displacement(item, f"bridge{k + 1}", model, lanes, taken, req, problems,
                                  f"{item.file}:{item.line}")
    for text in texts:
        key = f"--output {text}"
        try:
            group, entry = _parse_text(text)
        except _Bad as exc:
            problems.append(_cli(key, *exc.args))
            continue
        if "name" not in entry:
            entry["name"] = _default_name(text, taken)
        mine: list[Problem] = []
        if group == "nodes":
            _displacement(Node("--output", entry, "", None), entry["name"], model, lanes, taken,
                          req, mine, text)
        else:
            onode = Node("--output", {group: [entry]}, "outputs", None)
            add_forces(parse_force_outputs(onode, model, lanes, mine, taken), text)
        problems.extend(_cli(key, p.message, _text_fix(group, entry, p)) for p in mine)
    return req


def _default_name(text: str, taken: set) -> str:
    """The name of a text form without NAME=: its kind and place in the letters a name may
    have (``reaction_0``, ``section_girder-10_at_0-5``, ``section_girder+15``), made unique
    with -2, -3, …"""
    kind, _, rest = str(text).strip().partition(":")
    place = rest.split(":")[0].strip().replace("@", "_at_")
    base = (kind.strip() + "_" + re.sub(r"[^A-Za-z0-9_+\-]", "-", place))[:60]
    name, k = base, 1
    while name in taken:
        k += 1
        name = f"{base}-{k}"
    return name


def _text_fix(group: str, entry: dict, p: Problem) -> str:
    """The fix of a problem found in a text form, in the text form's words where the scenario
    format's would be YAML."""
    if group == "members" and "is a beam" in p.message:
        return f"ask for its section forces: --output section:{entry.get('element')}@0.5"
    return p.fix


def _displacement(item: Node, default: str, model, lanes, taken: set, req: _Request, problems,
                  source: str) -> None:
    """One displacement: ``{name, node, dof}`` (dof a name or a list, default uz) or
    ``{name, lane, s, offset}`` (the deck under a lane position, offset from its centre)."""
    from ..validate import label

    if not item.is_map():
        problems.append(item.problem("a bridge output must be a mapping",
                                     "write {name: mid, node: 10, dof: uz}"))
        return
    problems.extend(item.unknown_keys(_BRIDGE_KEYS, "a bridge output"))
    name = label(item, "name", default, problems)
    if name in taken:
        problems.append(item.problem(f"output name {name!r} is used twice",
                                     "give every output a unique name", key="name"))
    taken.add(name)
    if item.has("node") == item.has("lane"):
        problems.append(item.problem("a bridge output needs 'node' (+ 'dof') or 'lane' + 's'",
                                     "write {name: mid, node: 10, dof: uz} or "
                                     "{name: mid, lane: lane1, s: 65.0}"))
        return
    if item.has("lane"):
        _lane_displacement(item, name, model, lanes, req, problems, source)
    else:
        _node_displacement(item, name, model, req, problems, source)


def _lane_displacement(item: Node, name: str, model, lanes, req: _Request, problems,
                       source: str) -> None:
    """The deck's vertical displacement under a lane position (its shape functions there)."""
    from .force_outputs import lane_point_row
    got = lane_point_row(item, lanes, model.ndof, problems)
    if got is None:
        return
    row, where = got
    _add_row(req, InfluenceQuantity(f"{name}.w", "displacement", "m/N", "m", f"deck under {where}",
                                    source), row)


def _node_displacement(item: Node, name: str, model, req: _Request, problems, source: str) -> None:
    """A node's DOFs through the free-to-full map T (a rigid-link slave works too)."""
    nid = item.value["node"]
    try:
        r = model.node_index(nid)
    except (KeyError, TypeError):
        problems.append(item.problem(f"no node {nid!r} in the bridge{_nearest(nid, model.nodes.ids)}",
                                     "give a node id of the bridge file", key="node"))
        return
    dof = item.value.get("dof", "uz")
    dofs_ = [dof] if isinstance(dof, str) else dof
    allowed = _PLANE_DOFS if model.dimension == 2 else _DOFS
    if not isinstance(dofs_, list) or not dofs_ or not all(isinstance(d, str) for d in dofs_):
        problems.append(item.problem(f"'dof' must be a DOF name or a list of them, got {dof!r}",
                                     f"use some of {', '.join(allowed)}", key="dof"))
        return
    for d in dofs_:
        if d not in allowed:
            what = "a node of a 2D (X–Z) bridge" if model.dimension == 2 and d in _DOFS else "a node"
            problems.append(item.problem(f"{what} has no DOF {d!r}{_nearest(d, allowed)}",
                                         f"use some of {', '.join(allowed)}", key="dof"))
            return
    if len(set(dofs_)) != len(dofs_):
        problems.append(item.problem("a DOF is listed twice", "list each DOF once", key="dof"))
        return
    T = model.T.tocsr()
    for d in dofs_:
        unit = "m" if d.startswith("u") else "rad"
        _add_row(req, InfluenceQuantity(f"{name}.{d}", "displacement", _PER_UNIT_LOAD[unit][0],
                                        unit, f"node {nid} {d}", source),
                 T[model.full_dof(r, d)])


def _add_row(req: _Request, q: InfluenceQuantity, row) -> None:
    req.rows.append((q, row))
    req.order.append(("rows", len(req.rows) - 1))


def _first_line(lane):
    """The lane's first girder line (the one its offsets are measured from)."""
    return next(g for g in lane.girders if g.y == 0.0)


def _positions(model, lane, step, ppe, req: _Request, problems) -> np.ndarray | None:
    """Load positions s over the deck: the nodes of the lane's girder lines, the section
    stations on them, and ppe points per element of the first line or a uniform step; sorted,
    duplicates merged onto the exact node and station positions."""
    st = np.asarray(_first_line(lane).stations, float)
    length = float(st[-1])
    exact = []
    # section stations: the kink of a moment line and the jump of a shear line are there, so
    # the largest ordinate is found exactly. A load at the station counts as beyond it
    # (docs/conventions.md); the value just before the jump is taken a hair (delta) before
    # the station, so the extremes and the areas see both sides of it.
    delta = 1e-9 * max(length, 1.0)
    where = {}                     # element → (girder line, its segment) along the lane
    for g in lane.girders:
        exact.append(g.shift + np.asarray(g.stations, float))
        where.update({int(e): (g, k) for k, e in enumerate(g.elements) if e >= 0})
    nodes = model.elements.nodes if len(model.elements) else None
    for fs, _ in req.forces:
        for element, xi_station in fs.stations():
            gk = where.get(int(element))
            if gk is None:
                continue
            g, k = gk
            a, b = float(g.stations[k]), float(g.stations[k + 1])
            forward = int(nodes[element, 0]) == int(g.rows[k])   # element along travel
            xs = g.shift + a + (xi_station if forward else 1.0 - xi_station) * (b - a)
            exact.append(np.array([xs, xs - delta] if xs - delta > 0.0 else [xs]))
    exact = np.unique(np.clip(np.concatenate(exact), 0.0, length))
    per = length / step if step is not None else ppe * (len(st) - 1)
    count = per + 1 + len(exact)          # a float: a tiny step must not overflow an int
    if not count <= (float("inf") if limits.lifted() else MAX_POSITIONS):
        problems.append(_cli("--step" if step is not None else "--points-per-element",
                             f"{count:.4g} load positions over the {length:g} m deck is beyond "
                             f"the limit {MAX_POSITIONS} (a 2 km deck at 1 cm)",
                             "give a larger --step or fewer --points-per-element; to run it on "
                             "purpose, give --lift-limits"))
        return None
    if step is not None:
        grid = np.arange(math.floor(length / step) + 1) * step
    else:
        t = np.arange(ppe) / ppe
        grid = (st[:-1, None] + t[None, :] * np.diff(st)[:, None]).ravel()
    grid = grid[(grid >= 0.0) & (grid <= length)]
    # snap grid points that round-off put next to an exact position onto it, so that no two
    # positions a hair apart stand for one
    tol = 1e-9 * max(length, 1.0)
    j = np.clip(np.searchsorted(exact, grid), 1, len(exact) - 1)   # exact has both deck ends
    near = np.where(exact[j] - grid < grid - exact[j - 1], exact[j], exact[j - 1])
    grid = np.where(np.abs(near - grid) <= tol, near, grid)
    x = np.unique(np.concatenate([exact, grid]))
    return lane.bridge_start + x


def _evaluate(model, lane, s, e, req: _Request) -> tuple[np.ndarray, list]:
    """(table (n, nq), quantities) in the order asked."""
    parts = {}
    for i, (fs, source) in enumerate(req.forces):
        parts[("force", i)] = (fs.influence(lane, s, e),
                               [InfluenceQuantity(q.name, q.kind, _PER_UNIT_LOAD[q.unit][0], q.unit,
                                                  q.label, source) for q in fs.quantities])
    if req.rows:
        R = sp.vstack([row for _, row in req.rows]).tocsr()
        # K W = Rᵀ: W holds the free-DOF displacements under a unit force at each output; by
        # Maxwell's reciprocity the output under a unit downward force at s is −N(s)·W
        W = np.asarray(model.static(np.asarray(R.T.toarray(), float))).reshape(model.ndof, -1)
        dofs, N, _, _ = lane.shape(s, np.full(len(s), float(e)))
        Wd = np.where((dofs >= 0)[:, :, None], W[np.maximum(dofs, 0)], 0.0)
        eta = -np.einsum("nw,nwq->nq", N, Wd)
        for i, (q, _) in enumerate(req.rows):
            parts[("rows", i)] = (eta[:, i:i + 1], [q])
    cols, quantities = [], []
    for key in req.order:
        block, qs = parts[key]
        cols.append(np.asarray(block, float).reshape(len(s), -1))
        quantities.extend(qs)
    # + 0.0: no −0 in the files (a zero ordinate has no sign)
    return np.hstack(cols) + 0.0, quantities
