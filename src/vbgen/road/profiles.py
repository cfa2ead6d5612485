"""Deterministic road events and measured profiles: the parts of a ``roughness:`` block that are
not random (``events:``, ``file:``, ``limit_to:``; see ``docs/roughness.md``, "Road profiles").

Every event is a closed-form function of the lane station s with closed-form r, r' and r''
(:meth:`Event.evaluate`); a jump is never a true discontinuity but a quintic smoothstep
S(x) = 10x³ − 15x⁴ + 6x⁵ over a stated ``transition`` length (default: the tyre-patch length,
0.2 m when none is given), which is what a tyre of patch length a makes of a jump. S is C²,
so r, r' and r'' of every event but the cosine bump are continuous (the cosine bump is the
textbook (1 − cos) shape, whose r'' jumps at its two ends).

A measured profile (:class:`MeasuredProfile`) is read from a CSV or whitespace text file with
line numbers for every refusal, detrended if asked, fitted with an interpolating spline
(cubic or quintic, scipy), and optionally averaged over the tyre patch exactly through the
spline's antiderivative.

The composition (random part × window + measured × window + events, on the Hermite table of
:class:`~vbgen.road.roughness.RoughnessProfile`) is done in :mod:`vbgen.road.roughness`; this
module only defines and reads the parts.
"""

from __future__ import annotations

import csv
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError, Problem
from ..validate import number
from ..yamlio import Node

#: Transition length (m) of smoothed edges when neither the event, the block's ``transition``
#: nor its ``patch_length`` gives one: a passenger-car tyre patch.
DEFAULT_TRANSITION = 0.2

#: Tyre radius (m) whose dip into an expansion-joint gap is the default joint depth.
DEFAULT_TYRE_RADIUS = 0.3

EVENT_TYPES = ("sine", "step", "ramp", "cosine_bump", "pothole", "plank", "joint", "settlement")
EVENT_TRACKS = ("both", "left", "right")
LIMITS_TO = ("everywhere", "deck", "approaches")
RESAMPLE = ("cubic", "quintic")
DETREND = ("none", "mean", "linear")

#: Shape keys of each event type: (key, required, sign rule) with sign rule "signed" (≠ 0),
#: "positive" (> 0) or "nonneg" (≥ 0).
_SHAPE_KEYS: dict[str, tuple[tuple[str, bool, str], ...]] = {
    "sine": (("amplitude", True, "positive"), ("wavelength", True, "positive"),
             ("phase", False, "any"), ("length", False, "positive")),
    "step": (("height", True, "signed"),),
    "ramp": (("height", True, "signed"), ("length", True, "positive")),
    "cosine_bump": (("height", True, "signed"), ("length", True, "positive")),
    "pothole": (("depth", True, "positive"), ("length", True, "positive")),
    "plank": (("thickness", True, "positive"), ("length", True, "positive")),
    "joint": (("gap", True, "positive"), ("step", False, "any"), ("depth", False, "nonneg"),
              ("tyre_radius", False, "positive")),
    "settlement": (("depth", True, "positive"), ("length", True, "positive")),
}
_PLACE_KEYS = {"type", "at", "from_bridge_end", "offset", "tracks", "transition"}


# ---------------------------------------------------------------------------------------------
# Closed-form building blocks, each returning (f, f', f'') in s
# ---------------------------------------------------------------------------------------------

def _smoothstep(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """S(x) = 10x³ − 15x⁴ + 6x⁵ on [0, 1], 0 below, 1 above; and S', S'' in x."""
    x = np.clip(x, 0.0, 1.0)
    return (x**3 * (10.0 + x * (-15.0 + 6.0 * x)), 30.0 * x**2 * (1.0 - x) ** 2,
            60.0 * x * (1.0 - x) * (1.0 - 2.0 * x))


def _smoothstep_integral(x: np.ndarray) -> np.ndarray:
    """∫₀ˣ S: 0 below 0, 2.5x⁴ − 3x⁵ + x⁶ on [0, 1], x − 1/2 above 1."""
    xc = np.clip(x, 0.0, 1.0)
    inner = xc**4 * (2.5 + xc * (-3.0 + xc))
    return np.where(x > 1.0, x - 0.5, inner)


def edge(s: np.ndarray, centre: float, a: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A unit rise over [centre − a/2, centre + a/2]: S((s − centre)/a + 1/2)."""
    f, d1, d2 = _smoothstep((s - centre) / a + 0.5)
    return f, d1 / a, d2 / (a * a)


def box(s: np.ndarray, centre: float, length: float, a: float
        ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """1 on a plateau of ``length`` − a centred at ``centre``, 0 outside, smoothed edges of a."""
    up = edge(s, centre - 0.5 * length, a)
    down = edge(s, centre + 0.5 * length, a)
    return up[0] - down[0], up[1] - down[1], up[2] - down[2]


def rounded_ramp(s: np.ndarray, start: float, length: float, a: float
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """0 before ``start``, (s − start)/length between, 1 after, its two corners rounded over a:
    the integral of a smoothed box of slope 1/length, so the straight part is exactly linear."""
    x1 = (s - start) / a + 0.5
    x2 = (s - start - length) / a + 0.5
    f = (a / length) * (_smoothstep_integral(x1) - _smoothstep_integral(x2))
    s1, s2 = _smoothstep(x1), _smoothstep(x2)
    return f, (s1[0] - s2[0]) / length, (s1[1] - s2[1]) / (length * a)


def quintic_bump(s: np.ndarray, centre: float, width: float
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A C² bump of height 1 and base ``width``: S(1 − 2|s − centre|/width)."""
    x = (s - centre) / width
    sign = np.where(x >= 0.0, 1.0, -1.0)
    f, d1, d2 = _smoothstep(1.0 - 2.0 * np.abs(x))
    return f, -2.0 * sign * d1 / width, 4.0 * d2 / (width * width)


# ---------------------------------------------------------------------------------------------
# Events
# ---------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Event:
    """One deterministic road event of ``roughness.events`` (lengths in m, phase in rad).

    Placed at lane station ``at``, or at a bridge end (``bridge_end`` "start"/"end") plus
    ``offset``; ``tracks`` is "both", "left" or "right"; ``params`` the shape keys;
    ``transition`` the smoothing length of its edges.
    """

    kind: str
    params: tuple[tuple[str, float], ...]
    transition: float
    tracks: str = "both"
    at: float | None = None
    bridge_end: str | None = None
    offset: float = 0.0
    where: tuple = field(default=("<roughness>", None, "roughness.events"), compare=False)

    def p(self, key: str, default: float | None = None) -> float:
        """The shape parameter ``key`` (``default`` if the event does not give it)."""
        return dict(self.params).get(key, default)

    def station(self, deck: tuple[float, float] | None) -> float:
        """The lane station (m) the event is placed at; ``deck`` = (bridge start, bridge end)."""
        if self.bridge_end is None:
            return float(self.at)
        if deck is None:
            file, line, key = self.where
            raise InputError(Problem(file, line, key + ".from_bridge_end",
                                     "from_bridge_end needs a bridge, and there is none here",
                                     "place the event with 'at: <lane station in m>', or give "
                                     "the deck's stations (vbgen roughness --deck START END)"))
        return deck[0 if self.bridge_end == "start" else 1] + self.offset

    def joint_depth(self) -> float:
        """Depth of the dip a tyre makes into the gap: given, or the sagitta g²/(8R)."""
        g = self.p("gap")
        return self.p("depth", g * g / (8.0 * self.p("tyre_radius", DEFAULT_TYRE_RADIUS)))

    def evaluate(self, s: np.ndarray, x0: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """r, r', r'' of the event placed at station ``x0``, at stations s (closed forms)."""
        s = np.asarray(s, dtype=float)
        a, k = self.transition, self.kind
        if k == "sine":
            return self._sine(s, x0)
        if k == "step":
            return _scaled(edge(s, x0, a), self.p("height"))
        if k == "ramp":
            return _scaled(rounded_ramp(s, x0, self.p("length"), a), self.p("height"))
        if k == "cosine_bump":
            return self._cosine_bump(s, x0)
        if k in ("pothole", "plank"):
            height = -self.p("depth") if k == "pothole" else self.p("thickness")
            return _scaled(box(s, x0, self.p("length"), a), height)
        if k == "joint":
            step = _scaled(edge(s, x0, a), self.p("step", 0.0))
            dip = _scaled(quintic_bump(s, x0, max(self.p("gap"), a)), -self.joint_depth())
            return tuple(u + v for u, v in zip(step, dip))
        return self._settlement(s, x0)

    def _sine(self, s: np.ndarray, x0: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        amp, lam, ph = self.p("amplitude"), self.p("wavelength"), self.p("phase", 0.0)
        w = 2.0 * math.pi / lam
        arg = w * (s - x0) + ph
        f = (amp * np.sin(arg), amp * w * np.cos(arg), -amp * w * w * np.sin(arg))
        length = self.p("length")
        if length is None:
            return f
        g = box(s, x0 + 0.5 * length, length, self.transition)
        return _product(f, g)

    def _cosine_bump(self, s: np.ndarray, x0: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        height, length = self.p("height"), self.p("length")
        w = 2.0 * math.pi / length
        inside = np.abs(s - x0) <= 0.5 * length
        arg = w * (s - x0)
        return (np.where(inside, 0.5 * height * (1.0 + np.cos(arg)), 0.0),
                np.where(inside, -0.5 * height * w * np.sin(arg), 0.0),
                np.where(inside, -0.5 * height * w * w * np.cos(arg), 0.0))

    def _settlement(self, s: np.ndarray, x0: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        # the slab sags linearly (hinged at its far end) to −depth at the abutment x0, where
        # the road steps back up by depth to the deck over the transition
        d, length, a = self.p("depth"), self.p("length"), self.transition
        if self.bridge_end == "start":
            sag = rounded_ramp(s, x0 - length, length, a)
            step = edge(s, x0, a)
            parts = [(-d) * (u - v) for u, v in zip(sag, step)]
        else:
            sag = rounded_ramp(s, x0, length, a)
            step = edge(s, x0, a)
            parts = [(-d) * (v - u) for u, v in zip(sag, step)]
        return parts[0], parts[1], parts[2]

    def extent(self, x0: float, length: float) -> tuple[float, float]:
        """The stations [lo, hi] outside which r of the event is constant (for marks, error
        estimates and the grid); a whole-road sine covers [0, length]."""
        a, k = self.transition, self.kind
        if k == "sine":
            if self.p("length") is None:
                return 0.0, length
            return x0 - a / 2, x0 + self.p("length") + a / 2
        if k == "step":
            return x0 - a / 2, x0 + a / 2
        if k == "ramp":
            return x0 - a / 2, x0 + self.p("length") + a / 2
        if k == "joint":
            half = max(0.5 * max(self.p("gap"), a), a / 2)
            return x0 - half, x0 + half
        if k == "settlement":
            slab = self.p("length") + a / 2
            return (x0 - slab, x0 + a / 2) if self.bridge_end == "start" else (x0 - a / 2, x0 + slab)
        return x0 - self.p("length") / 2 - a / 2, x0 + self.p("length") / 2 + a / 2

    def scale(self) -> float:
        """The shortest length of the shape (m): the table spacing is a fraction of it."""
        if self.kind == "sine":
            return min(self.p("wavelength"), self.transition if self.p("length") else math.inf)
        if self.kind == "cosine_bump":
            return self.p("length")
        if self.kind == "joint":
            return max(self.p("gap"), self.transition) if self.joint_depth() else self.transition
        return self.transition

    def label(self) -> str:
        """Short text for plots and summaries."""
        side = "" if self.tracks == "both" else f" ({self.tracks})"
        return f"{self.kind}{side}"


def _scaled(f: tuple, c: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return c * f[0], c * f[1], c * f[2]


def _product(f: tuple, g: tuple) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(fg, (fg)', (fg)'') by the product rule."""
    return (f[0] * g[0], f[1] * g[0] + f[0] * g[1],
            f[2] * g[0] + 2.0 * f[1] * g[1] + f[0] * g[2])


def deck_window(s: np.ndarray, deck: tuple[float, float], a: float, limit_to: str
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The window of ``limit_to``: 1 on the deck (``deck``) or on the approaches, the edges
    smoothed over a centred on the deck ends; (1, 0, 0) for ``everywhere``."""
    s = np.asarray(s, dtype=float)
    if limit_to == "everywhere":
        return np.ones_like(s), np.zeros_like(s), np.zeros_like(s)
    up = edge(s, deck[0], a)
    down = edge(s, deck[1], a)
    on = (up[0] - down[0], up[1] - down[1], up[2] - down[2])
    if limit_to == "deck":
        return on
    return 1.0 - on[0], -on[1], -on[2]


def parse_events(node: Node | None, transition: float, problems: list[Problem]) -> tuple:
    """``roughness.events`` → a tuple of :class:`Event` (problems appended, bad items left out)."""
    if node is None:
        return ()
    if not node.is_list():
        problems.append(node.problem("'events' must be a list of events",
                                     "write e.g. 'events: [{type: step, at: 30, height: 0.02}]'"))
        return ()
    return tuple(ev for ev in (_parse_event(item, transition, problems)
                               for item in node.elements()) if ev is not None)


def _parse_event(item: Node, transition: float, problems: list[Problem]) -> Event | None:
    """One item of ``events``: its type, placement, tracks and shape keys."""
    if not item.is_map():
        problems.append(item.problem("an event must be a mapping",
                                     "write e.g. {type: pothole, at: 40, depth: 0.03, length: 0.5}"))
        return None
    kind_node = item.get("type")
    kind = None if kind_node is None else kind_node.value
    if kind not in EVENT_TYPES:
        problems.append(item.problem(f"unknown event type {kind!r}",
                                     f"use 'type:' one of {', '.join(EVENT_TYPES)}",
                                     key="type" if kind_node is not None else None))
        return None
    before = len(problems)
    shape = _SHAPE_KEYS[kind]
    problems.extend(item.unknown_keys(_PLACE_KEYS | {k for k, _, _ in shape}, f"a {kind} event"))
    params = _shape_params(item, kind, shape, problems)
    a = number(item, "transition", problems, positive=True, default=transition, unit="m")
    place = _placement(item, kind, problems)
    tracks = item.get("tracks")
    tr = "both" if tracks is None else tracks.value
    if tr not in EVENT_TRACKS:
        problems.append(item.problem(f"unknown tracks {tr!r}", "use both, left or right",
                                     key="tracks"))
    if len(problems) > before:
        return None
    ev = Event(kind, params, a, tr, *place, where=(item.file, item.line, item.path))
    _check_shape(item, ev, problems)
    return None if len(problems) > before else ev


def _shape_params(item: Node, kind: str, shape, problems: list[Problem]) -> tuple:
    params = []
    for key, required, rule in shape:
        value = number(item, key, problems, required=required, positive=rule == "positive",
                       nonneg=rule == "nonneg", unit="rad" if key == "phase" else "m")
        if value is not None and rule == "signed" and value == 0:
            problems.append(item.problem(f"'{key}' of a {kind} must not be 0",
                                         f"give '{key}' in m, positive up, negative down", key=key))
        if value is not None:
            params.append((key, value))
    return tuple(params)


def _placement(item: Node, kind: str, problems: list[Problem]) -> tuple:
    """(at, bridge_end, offset): a lane station, or a bridge end plus an offset."""
    at = number(item, "at", problems, unit="m (lane station)")
    end_node = item.get("from_bridge_end")
    end = None if end_node is None else end_node.value
    offset = number(item, "offset", problems, default=0.0, unit="m along the lane")
    if end is not None and end not in ("start", "end"):
        problems.append(item.problem(f"from_bridge_end must be start or end, got {end!r}",
                                     "write from_bridge_end: start (or end)", key="from_bridge_end"))
    if kind == "settlement":
        if at is not None or end is None:
            problems.append(item.problem("a settlement is placed at a bridge end",
                                         "write from_bridge_end: start (or end) instead of 'at'"))
    elif kind == "sine" and at is None and end is None:
        at = 0.0                  # a sine without a place: phase origin at s = 0
    elif (at is None) == (end is None):
        problems.append(item.problem("an event needs exactly one of 'at' (a lane station, m) "
                                     "and 'from_bridge_end' (start or end)",
                                     "write e.g. at: 35.0, or from_bridge_end: start"))
    if item.has("offset") and end is None:
        problems.append(item.problem("'offset' goes with from_bridge_end",
                                     "remove it, or add the station to 'at'", key="offset"))
    return at, end, offset


def _check_shape(item: Node, ev: Event, problems: list[Problem]) -> None:
    """Lengths that the smoothed edges need: a plateau at least one transition long."""
    length = ev.p("length")
    if ev.kind in ("ramp", "pothole", "plank", "settlement") and length < ev.transition:
        problems.append(item.problem(
            f"the {ev.kind}'s length {length:g} m is shorter than its transition "
            f"{ev.transition:g} m", "lengthen it, or give a shorter 'transition:'", key="length"))
    if ev.kind == "sine" and length is not None and length < 2 * ev.transition:
        problems.append(item.problem(
            f"the sine's length {length:g} m is shorter than its two tapers "
            f"(2 × transition {ev.transition:g} m)", "lengthen it, or give a shorter "
            "'transition:'", key="length"))


# ---------------------------------------------------------------------------------------------
# Measured profiles
# ---------------------------------------------------------------------------------------------

#: Units accepted for a measured file's columns (factor to m).
UNITS = {"m": 1.0, "mm": 1e-3, "cm": 1e-2, "km": 1e3, "um": 1e-6, "µm": 1e-6}
_HEADER_UNIT = re.compile(r"^\s*([^\[\(]*?)\s*(?:[\[\(]\s*([^\]\)]*)\s*[\]\)])?\s*$")
_FILE_KEYS = {"path", "columns", "units", "offset", "resample", "detrend", "patch_length"}


@dataclass(eq=False)
class MeasuredProfile:
    """A measured profile: splines of the (detrended) left and right elevations (m) over the
    lane stations s (m), with the tyre-patch average applied through the antiderivative.

    ``start``/``end``: the lane stations it covers (after the offset and the patch average);
    ``last_line``: the data file's last data line, for the refusal of a run it does not cover.
    """

    path: str
    s: np.ndarray
    z: np.ndarray                                   # (2, n) left, right, in m
    splines: tuple
    resample: str
    detrend: str
    patch_length: float
    start: float
    end: float
    last_line: int
    spacing: float
    where: tuple

    def evaluate(self, s: np.ndarray, track: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """r, r', r'' of ``track`` (0 left, 1 right) at lane stations s; 0 outside [start, end]."""
        s = np.asarray(s, dtype=float)
        inside = (s >= self.start) & (s <= self.end)
        x = np.where(inside, s, self.start)
        sp = self.splines[track]
        ell = self.patch_length
        if ell > 0:
            # moving average over [s − ℓ/2, s + ℓ/2], exactly: (R(s+ℓ/2) − R(s−ℓ/2))/ℓ
            lo, hi = x - 0.5 * ell, x + 0.5 * ell
            anti = sp.antiderivative()
            vals = ((anti(hi) - anti(lo)) / ell, (sp(hi) - sp(lo)) / ell,
                    (sp(hi, 1) - sp(lo, 1)) / ell)
        else:
            vals = (sp(x), sp(x, 1), sp(x, 2))
        return tuple(np.where(inside, v, 0.0) for v in vals)


def parse_measured(node: Node | None, base_dir: Path, patch_default: float,
                   problems: list[Problem]) -> MeasuredProfile | None:
    """``roughness.file`` (a path, or a mapping with ``path`` and options) → the profile read
    and fitted; every refusal is a problem naming the data file and its line."""
    if node is None:
        return None
    opts = _file_options(node, patch_default, problems)
    if opts is None:
        return None
    path = Path(opts["path"])
    full = path if path.is_absolute() else base_dir / path
    if not full.is_file():
        problems.append(Problem(node.file, node.line, opts["key"],
                                f"the measured profile {str(path)!r} does not exist",
                                "give the file's path relative to the scenario's folder"))
        return None
    try:
        return _read_measured(full, str(path), opts, node)
    except InputError as exc:
        problems.extend(exc.problems)
        return None


def _file_options(node: Node, patch_default: float, problems: list[Problem]) -> dict | None:
    """The options of ``file:``, defaults filled in; None after a problem."""
    if isinstance(node.value, str):
        return {"path": node.value, "key": node.path, "columns": None, "units": None,
                "offset": 0.0, "resample": "cubic", "detrend": "none", "patch": patch_default}
    if not node.is_map() or not isinstance(node.value.get("path"), str):
        problems.append(node.problem("'file' must be a path or a mapping with 'path'",
                                     "write file: road.csv, or file: {path: road.csv, units: mm}"))
        return None
    before = len(problems)
    problems.extend(node.unknown_keys(_FILE_KEYS, "the file block"))
    opts: dict[str, Any] = {"path": node.value["path"], "key": node.child_path("path")}
    for key, choices, default in (("resample", RESAMPLE, "cubic"), ("detrend", DETREND, "none")):
        value = node.value.get(key, default)
        if value not in choices:
            problems.append(node.problem(f"unknown {key} {value!r}",
                                         f"use one of {', '.join(choices)}", key=key))
        opts[key] = value
    opts["offset"] = number(node, "offset", problems, default=0.0, unit="m")
    opts["patch"] = number(node, "patch_length", problems, nonneg=True, default=patch_default,
                           unit="m")
    opts["columns"] = _columns_option(node, problems)
    units = node.value.get("units")
    if units is not None and not (units in UNITS or isinstance(units, dict) and set(units) <= {
            "s", "elevation"} and all(u in UNITS for u in units.values())):
        problems.append(node.problem(f"units {units!r} are not understood",
                                     f"give the elevation's unit ({', '.join(UNITS)}) or "
                                     "{s: m, elevation: mm}", key="units"))
    opts["units"] = units
    return None if len(problems) > before else opts


def _columns_option(node: Node, problems: list[Problem]) -> dict | None:
    """``columns: {s: NAME, left: NAME, right: NAME}`` or ``{s: NAME, elevation: NAME}``
    (names of the header, or 0-based indices)."""
    cols = node.value.get("columns")
    if cols is None:
        return None
    keys = set(cols) if isinstance(cols, dict) else set()
    ok = keys in ({"s", "elevation"}, {"s", "left", "right"}) and all(
        isinstance(v, (str, int)) and not isinstance(v, bool) for v in cols.values())
    if not ok:
        problems.append(node.problem(f"columns {cols!r} are not understood",
                                     "write columns: {s: s, elevation: z} or "
                                     "{s: s, left: zl, right: zr} (header names or indices)",
                                     key="columns"))
        return None
    return dict(cols)


def _read_rows(full: Path, shown: str) -> tuple[list[str] | None, int | None, list, str]:
    """(header or None, its line, [(line, fields)], delimiter) of a CSV or whitespace file;
    '#' starts a comment."""
    text = full.read_text(encoding="utf-8", errors="replace")
    lines = [(i + 1, ln) for i, ln in enumerate(text.splitlines())
             if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise InputError(Problem(shown, None, "", "the measured profile has no data",
                                 "write one line per station: s, elevation (or s, left, right)"))
    delim = "," if "," in lines[0][1] else ";" if ";" in lines[0][1] else None
    rows = []
    for number_, ln in lines:
        fields = next(csv.reader([ln], delimiter=delim)) if delim else ln.split()
        rows.append((number_, [f.strip() for f in fields]))
    header, hline = None, None
    if not all(_is_float(f) for f in rows[0][1]):
        hline, header = rows[0][0], rows[0][1]
        rows = rows[1:]
    return header, hline, rows, delim or "whitespace"


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _read_measured(full: Path, shown: str, opts: dict, node: Node) -> MeasuredProfile:
    """Read, check, convert, detrend and fit the file (refusals at the file's line)."""
    header, hline, rows, _ = _read_rows(full, shown)
    names, units = _header_names(header)
    idx = _column_indices(names, opts["columns"], rows, shown, hline)
    data, dlines = _numbers(rows, idx, shown)
    s_unit, z_unit = _units(opts["units"], units, idx, shown, hline)
    s = data[:, 0] * s_unit
    z = data[:, 1:] * z_unit
    if z.shape[1] == 1:
        z = np.hstack([z, z])
    _check_stations(s, dlines, shown)
    z = _detrend(s, z.T, opts["detrend"])
    from scipy.interpolate import CubicSpline, make_interp_spline
    if opts["resample"] == "cubic":
        splines = tuple(CubicSpline(s, zz, bc_type="not-a-knot") for zz in z)
    else:
        splines = tuple(make_interp_spline(s, zz, k=5) for zz in z)
    ell = opts["patch"]
    if ell >= 0.5 * (s[-1] - s[0]):
        raise InputError(Problem(node.file, node.line, node.path, f"patch_length {ell:g} m is "
                                 f"not short against the file's {s[-1] - s[0]:g} m",
                                 "give the tyre patch's length, about 0.2 m"))
    off = opts["offset"]
    # the splines are in the file's s; shift them to lane stations through a wrapper
    splines = tuple(_Shifted(sp, off) for sp in splines)
    start, end = s[0] + off + 0.5 * ell, s[-1] + off - 0.5 * ell
    if start > 1e-9:
        raise InputError(Problem(shown, dlines[0], "s", f"the measured profile starts at lane "
                                 f"station {start:g} m; the lane starts at 0",
                                 "give data from s = 0 (after 'offset' and half the patch "
                                 "length), or a negative 'offset'"))
    where = (shown, dlines[-1], "s")
    return MeasuredProfile(shown, s + off, z, splines, opts["resample"], opts["detrend"], ell,
                           0.0, end, dlines[-1], float(np.min(np.diff(s))), where)


@dataclass(frozen=True)
class _Shifted:
    """A scipy spline of the file's s, called with lane stations (s_lane = s_file + offset)."""

    spline: Any
    offset: float

    def __call__(self, s, nu: int = 0):
        return self.spline(np.asarray(s) - self.offset, nu)

    def antiderivative(self) -> "_Shifted":
        return _Shifted(self.spline.antiderivative(), self.offset)


def _header_names(header: list[str] | None) -> tuple[list[str] | None, list[str | None]]:
    """Column names and units of a header like ``s [m], left (mm), right (mm)``."""
    if header is None:
        return None, []
    names, units = [], []
    for h in header:
        m = _HEADER_UNIT.match(h)
        names.append((m.group(1) if m else h).strip())
        units.append(m.group(2).strip() if m and m.group(2) else None)
    return names, units


def _column_indices(names, columns, rows, shown: str, hline) -> list[int]:
    """Indices of s and the elevation column(s) (one, or left and right)."""
    width = len(rows[0][1]) if rows else 0
    if columns is None:
        if names is not None:
            lower = [n.lower() for n in names]
            if "s" in lower and "left" in lower and "right" in lower:
                return [lower.index("s"), lower.index("left"), lower.index("right")]
            if len(names) == 2:
                return [0, 1]
        elif width in (2, 3):
            return list(range(width))
        raise InputError(Problem(shown, hline or (rows[0][0] if rows else None), "columns",
                                 f"cannot tell the columns of {width} field(s)"
                                 + (f" {names}" if names else ""),
                                 "give two columns (s, elevation), three (s, left, right) or "
                                 "'columns: {s: ..., left: ..., right: ...}' in the block"))
    order = ["s", "elevation"] if "elevation" in columns else ["s", "left", "right"]
    out = []
    for key in order:
        want = columns[key]
        if isinstance(want, int):
            if not 0 <= want < width:
                raise InputError(Problem(shown, rows[0][0], key, f"column {want} does not exist "
                                         f"(the file has {width})", "give an index from 0"))
            out.append(want)
        elif names is None or want not in names:
            raise InputError(Problem(shown, hline or rows[0][0], key,
                                     f"no column {want!r}" + (f" (the header has {names})"
                                                              if names else " (no header)"),
                                     "name a column of the header, or give an index"))
        else:
            out.append(names.index(want))
    return out


def _numbers(rows, idx: list[int], shown: str) -> tuple[np.ndarray, list[int]]:
    """The chosen columns as floats; a short row, a non-number or a NaN is refused at its line."""
    data, lines = [], []
    for line, fields in rows:
        if len(fields) <= max(idx):
            raise InputError(Problem(shown, line, "", f"the line has {len(fields)} field(s), "
                                     f"{max(idx) + 1} needed", "give every line all columns"))
        vals = []
        for i in idx:
            try:
                v = float(fields[i])
            except ValueError:
                v = math.nan
            if not math.isfinite(v):
                raise InputError(Problem(shown, line, "", f"{fields[i]!r} is not a finite number",
                                         "give numbers only (no NaN, no gaps)"))
            vals.append(v)
        data.append(vals)
        lines.append(line)
    if len(data) < 6:
        raise InputError(Problem(shown, lines[-1] if lines else None, "",
                                 f"the measured profile has {len(data)} data line(s)",
                                 "give at least 6 stations (a spline needs them)"))
    return np.asarray(data, dtype=float), lines


def _units(given, header_units, idx, shown, hline) -> tuple[float, float]:
    """Factors to m of s and of the elevation: the block's ``units`` wins, then the header."""
    s_unit = z_unit = None
    if isinstance(given, str):
        z_unit = given
    elif isinstance(given, dict):
        s_unit, z_unit = given.get("s"), given.get("elevation")
    hu = [header_units[i] if header_units and i < len(header_units) else None for i in idx]
    s_unit = s_unit or hu[0] or "m"
    z_units = {z_unit} if z_unit else {u or "m" for u in hu[1:]}
    for u in {s_unit} | z_units:
        if u not in UNITS:
            raise InputError(Problem(shown, hline, "units", f"unit {u!r} is not understood",
                                     f"use one of {', '.join(UNITS)}"))
    if len(z_units) > 1:
        raise InputError(Problem(shown, hline, "units", f"the tracks have different units "
                                 f"{sorted(z_units)}", "give both tracks in one unit"))
    return UNITS[s_unit], UNITS[z_units.pop()]


def _check_stations(s: np.ndarray, lines: list[int], shown: str) -> None:
    """s must increase strictly (a repeated or decreasing station is refused at its line)."""
    bad = np.nonzero(np.diff(s) <= 0)[0]
    if bad.size:
        i = int(bad[0]) + 1
        raise InputError(Problem(shown, lines[i], "s", f"s = {s[i]:g} m does not increase "
                                 f"(the line before has {s[i - 1]:g} m)",
                                 "sort the file by s and remove repeated stations"))


def _detrend(s: np.ndarray, z: np.ndarray, how: str) -> np.ndarray:
    """Remove nothing, the mean, or the least-squares line of each track."""
    if how == "none":
        return z
    if how == "mean":
        return z - z.mean(axis=1, keepdims=True)
    A = np.column_stack([np.ones_like(s), s - s.mean()])
    coef, *_ = np.linalg.lstsq(A, z.T, rcond=None)
    return z - (A @ coef).T
