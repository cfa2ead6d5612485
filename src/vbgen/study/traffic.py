"""A stream of vehicles on several lanes: the ``traffic:`` block of a scenario (docs/traffic.md).

:func:`parse_traffic` reads and validates the block (every mistake a
:class:`~vbgen.errors.Problem` naming the file, line and key, with a fix, all collected);
:func:`realise` turns the spec into the realised stream, a list of :class:`StreamVehicle`
sorted by entry time: per lane, vehicles drawn from the mix with their headways, parameters and
speeds, then placed so that no vehicle overtakes or comes closer than ``min_gap`` to the one
ahead (the entry is delayed, or the speed lowered). :func:`write_stream` writes the stream as a
CSV file that :func:`read_stream` reads back exactly (``replay:``), so a run can be repeated bit
for bit or with another bridge. :func:`stream_statistics` summarises a stream.

The randomness is numpy's ``default_rng``, one generator per lane entry spawned from
``SeedSequence(seed)`` in the order of ``lanes:``, and each vehicle draws in a fixed order
(headway, type, parameters in the module's PARAM order, speed): a seed gives one stream, on
every machine, and a lane's vehicles do not change when a lane is added after it.

No user text is evaluated: the distributions are numbers and names, the CSV is read with the
csv module and its parameter column with :func:`json.loads`.
"""

from __future__ import annotations

import bisect
import csv
import io
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from .. import limits
from ..atomic import write_atomic
from ..errors import InputError, Problem, suggest
from ..validate import is_number, label, number, travel_direction, unknown_keys
from ..yamlio import Node

TRAFFIC_KEYS = {"seed", "duration", "vehicles", "mix", "lanes", "replay"}
MIX_KEYS = {"name", "vehicle", "module", "share", "parameters"}
LANE_KEYS = {"lane", "direction", "offset", "shares", "headway", "speed", "speed_kmh",
             "min_gap"}
_NORMAL_KEYS = {"distribution", "mean", "sd", "min", "max"}
DISTRIBUTION_KEYS = {"normal": _NORMAL_KEYS, "lognormal": _NORMAL_KEYS,
                     "uniform": {"distribution", "min", "max"},
                     "exponential": {"distribution", "flow_per_hour", "mean", "min"}}
#: The distributions each quantity may have (exponential: a headway's, Poisson arrivals).
KINDS = {"headway": ("normal", "lognormal", "uniform", "exponential"),
         "speed": ("normal", "lognormal", "uniform"),
         "parameter": ("normal", "lognormal", "uniform")}
_EXAMPLES = {"headway": "{distribution: exponential, flow_per_hour: 600, min: 1.5}",
             "speed": "{distribution: normal, mean: 80, sd: 8, min: 50, max: 100}",
             "parameter": "{distribution: normal, mean: 20000, sd: 5000, min: 1000, max: 30000}"}

#: A truncated distribution is drawn by resampling: below this probability of [min, max] a
#: value would take more than 1000 draws on average, which is a mistake, not a distribution.
MIN_PROBABILITY = 1e-3
#: Draws of one value before giving up (at the least probability above, e^-100 to fail).
MAX_DRAWS = 100_000
DEFAULT_MIN_GAP = 5.0
#: Unphysical vehicles reported one by one per mix type (then one line for the rest).
MAX_REPORTED = 5
#: Entry rules of a replayed stream: overlaps below this (m) are round-off, not a collision.
OVERLAP_TOLERANCE = 1e-6

COLUMNS = ("id", "type", "lane", "direction", "offset_m", "entry_time_s", "speed_m_s",
           "gross_weight_N", "slowed", "delayed", "parameters")


# -- the spec -------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Distribution:
    """One random quantity: ``kind`` is fixed, normal, lognormal, uniform or exponential.

    fixed: ``loc`` is the value. normal: ``loc``/``scale`` are the mean and sd, truncated to
    [lo, hi] by resampling. lognormal: ``loc``/``scale`` are mu/sigma of ln X (converted from
    the mean and sd of X), truncated to [lo, hi] on X. uniform: on [lo, hi). exponential:
    ``lo`` + an exponential of mean ``scale``. ``mean`` is the mean of the values drawn (after
    the truncation).
    """

    kind: str
    loc: float = 0.0
    scale: float = 0.0
    lo: float = -math.inf
    hi: float = math.inf
    mean: float = 0.0
    node: Node | None = field(default=None, compare=False, repr=False)

    def draw(self, rng: np.random.Generator) -> float:
        """One value (a fixed one uses no randomness); :class:`_Exhausted` after MAX_DRAWS."""
        if self.kind == "fixed":
            return self.loc
        if self.kind == "uniform":
            return float(rng.uniform(self.lo, self.hi))
        if self.kind == "exponential":
            return self.lo + float(rng.exponential(self.scale))
        sample = rng.normal if self.kind == "normal" else rng.lognormal
        for _ in range(MAX_DRAWS):
            x = float(sample(self.loc, self.scale))
            if self.lo <= x <= self.hi:
                return x
        raise _Exhausted(self)


class _Exhausted(Exception):
    """A truncated distribution gave no value inside its bounds in MAX_DRAWS draws."""

    def __init__(self, dist: Distribution):
        super().__init__(dist.kind)
        self.dist = dist


@dataclass
class MixType:
    """One ``mix:`` entry: its ``name``, imported vehicle ``module``, normalised ``share`` (0
    in a replay, where no share is needed), ``parameters`` (name → :class:`Distribution`, in
    the module's PARAM order, which is the order of the draws) and its ``node``."""

    name: str
    module: Any
    share: float
    parameters: dict
    node: Node

    @property
    def defaults(self) -> np.ndarray:
        """The module's own parameter values (the ones the mix entry does not set)."""
        return np.array(self.module.PARAM_DEFAULTS, dtype=float)


@dataclass(frozen=True)
class TrafficLane:
    """One ``lanes:`` entry of the block.

    ``name`` (a lane of the bridge file), ``direction`` (+1 forward, −1 reverse), ``offset``
    (m, lateral in the lane), ``shares`` (every mix name → its normalised share in this lane,
    0 for the names the entry leaves out), ``headway`` and ``speed`` (:class:`Distribution`;
    the speed in km/h when ``kmh``, else m/s), ``min_gap`` (m) and the entry's ``node``.
    """

    name: str
    direction: int
    offset: float
    shares: dict
    headway: Distribution
    speed: Distribution
    kmh: bool
    min_gap: float
    node: Node = field(compare=False, repr=False)


@dataclass
class TrafficSpec:
    """The validated ``traffic:`` block (:func:`parse_traffic`)."""

    types: dict             # mix name -> imported vehicle module
    type_nodes: dict        # mix name -> its Node (for error locations)
    lanes: list             # TrafficLane per lanes: entry, in file order ([] with replay)
    seed: int | None
    duration: float | None
    n_vehicles: int | None
    replay: Path | None
    node: Node              # the traffic node
    mix: dict = field(default_factory=dict)     # mix name -> MixType, in file order


@dataclass(frozen=True)
class StreamVehicle:
    """One vehicle of a realised stream (the fields are the CSV columns, docs/traffic.md)."""

    id: int               # 0, 1, 2 … in order of entry time over all lanes (ties: lane order)
    type: str             # a mix name
    lane: str
    direction: int        # +1 forward, -1 reverse
    offset: float         # m, the lane entry's offset
    entry_time: float     # s: the front-most contact reaches the start of the lane
    speed: float          # m/s (after the no-overtaking rule)
    parameters: dict      # name -> float: the parameters the type's entry sets (drawn values)
    gross_weight: float   # N: sum of module.static_contact_forces(p) at its parameters
    slowed: bool
    delayed: bool


# -- parsing --------------------------------------------------------------------------------------

def parse_traffic(root: Node, base: Path, lanes: dict, have_bridge: bool,
                  problems: list) -> TrafficSpec | None:
    """The ``traffic:`` block of the scenario root mapping ``root`` (paths relative to
    ``base``; lane names checked against ``lanes`` when ``have_bridge``).

    None when there is no ``traffic`` key, or after problems (appended to ``problems``, all of
    them: a mistake does not stop the reading of the rest)."""
    tnode = root.get("traffic") if root.is_map() else None
    if tnode is None:
        return None
    if not tnode.is_map():
        problems.append(tnode.problem("'traffic' must be a mapping",
                                      "write traffic: {seed: 42, duration: 600, mix: [...], "
                                      "lanes: [...]} (docs/traffic.md)"))
        return None
    n0 = len(problems)
    unknown_keys(tnode, TRAFFIC_KEYS, problems, "the traffic block")
    replay = _replay_path(tnode, base, problems)
    mix, names = _parse_mix(tnode, base, tnode.has("replay"), problems)
    seed = duration = n_vehicles = None
    entries: list[TrafficLane] = []
    if tnode.has("replay"):
        for key in ("seed", "duration", "vehicles", "lanes"):
            if tnode.has(key):
                problems.append(tnode.problem(
                    f"'{key}' with 'replay'", f"the replay file fixes the stream: remove "
                    f"'{key}', or remove 'replay' to generate a new stream", key=key))
    else:
        seed = _seed(tnode, problems)
        duration, n_vehicles = _amount(tnode, problems)
        entries = _parse_lanes(tnode, mix, names, lanes, have_bridge, problems)
    if len(problems) > n0:
        return None
    return TrafficSpec({t.name: t.module for t in mix}, {t.name: t.node for t in mix}, entries,
                       seed, duration, n_vehicles, replay, tnode, {t.name: t for t in mix})


def _replay_path(tnode: Node, base: Path, problems) -> Path | None:
    """``replay:`` → the stream file (relative to the scenario file), or None."""
    rnode = tnode.get("replay")
    if rnode is None:
        return None
    if not isinstance(rnode.value, str) or not rnode.value:
        problems.append(rnode.problem(f"'replay' must be a file path, got {rnode.value!r}",
                                      "write replay: traffic.csv (a file written by a run)"))
        return None
    path = base / rnode.value
    if not path.is_file():      # a folder, a device or a pipe is no stream file either
        problems.append(rnode.problem(f"replay file {rnode.value!r} not found (looked in {base})",
                                      "check the path; it is relative to the scenario file"))
        return None
    return path


def _seed(tnode: Node, problems) -> int | None:
    """``seed``: an integer ≥ 0 (any size: SeedSequence takes big integers)."""
    snode = tnode.get("seed")
    if snode is None:
        problems.append(tnode.problem("missing key 'seed'", "add seed: 42 (an integer ≥ 0; "
                                      "the same seed gives the same stream)"))
        return None
    v = snode.value
    if isinstance(v, int) and not isinstance(v, bool):
        if v >= 0:
            return v        # float() of a huge integer would overflow in validate.number
        problems.append(tnode.problem(f"'seed' must be ≥ 0, got {v}", "give seed: 42",
                                      key="seed"))
        return None
    return number(tnode, "seed", problems, integer=True, nonneg=True,
                  fix="give seed as a whole number ≥ 0, e.g. seed: 42")


def _amount(tnode: Node, problems) -> tuple[float | None, int | None]:
    """Exactly one of ``duration`` (s) and ``vehicles`` (the total number)."""
    duration = number(tnode, "duration", problems, positive=True, unit="s")
    count = number(tnode, "vehicles", problems, integer=True, positive=True,
                   unit="the number of vehicles over all lanes")
    if tnode.has("duration") and tnode.has("vehicles"):
        problems.append(tnode.problem("both 'duration' and 'vehicles'",
                                      "give one: duration (s, vehicles enter during "
                                      "[0, duration)) or vehicles (the total number)",
                                      key="vehicles"))
    elif not (tnode.has("duration") or tnode.has("vehicles")):
        problems.append(tnode.problem("neither 'duration' nor 'vehicles'",
                                      "add duration: 600.0 (s) or vehicles: 200"))
    if count is not None:
        too_many = limits.exceeded("vehicles", count, file=tnode.file,
                                   line=tnode.key_line("vehicles"),
                                   key=tnode.child_path("vehicles"))
        if too_many is not None:
            problems.append(too_many)
            count = None
    return duration, count


def _parse_mix(tnode: Node, base: Path, replay: bool, problems) -> tuple[list[MixType], list]:
    """``mix:`` → (the valid types, every name declared: a lane's shares may name a type whose
    vehicle had a problem without a second problem)."""
    mnode = tnode.get("mix")
    if mnode is None or not mnode.is_list() or not mnode.value:
        problems.append((mnode or tnode).problem(
            "no vehicle types ('mix' must be a non-empty list)",
            "add mix: [{name: truck, module: vbgen_generated.tractor_trailer, share: 1.0}]"))
        return [], []
    types, names = [], []
    for item in mnode.elements():
        entry = _parse_mix_entry(item, base, replay, problems)
        if entry is None:
            continue
        name, mix_type = entry
        if name in names:
            problems.append(item.problem(f"mix name {name!r} is used twice",
                                         "give every vehicle type a unique name", key="name"))
            continue
        names.append(name)
        if mix_type is not None:
            types.append(mix_type)
    total = sum(t.share for t in types)
    for t in types:         # the shares are relative: normalised to sum 1
        t.share = t.share / total if total > 0 else 0.0
    return types, names


def _parse_mix_entry(item: Node, base: Path, replay: bool, problems):
    """One ``mix:`` entry → (name, MixType or None after a problem), or None without a name."""
    if not item.is_map():
        problems.append(item.problem("a mix entry must be a mapping",
                                     "write {name: truck, vehicle: truck.yaml, share: 0.3}"))
        return None
    n0 = len(problems)
    unknown_keys(item, MIX_KEYS, problems, "a mix entry")
    if not item.has("name"):
        problems.append(item.problem("no name", "add name: truck (the lanes' shares and the "
                                     "stream file name the types by it)"))
        name = None
    else:
        name = label(item, "name", "", problems) or None
    module = _mix_module(item, base, problems)
    share = number(item, "share", problems, positive=True, required=not replay,
                   fix="give share: <a number > 0> (relative: the shares are normalised to "
                       "sum 1)")
    parameters = _mix_parameters(item, module, problems)
    if name is None:
        return None
    if len(problems) > n0 or module is None:
        return name, None
    return name, MixType(name, module, share or 0.0, parameters, item)


def _mix_module(item: Node, base: Path, problems):
    """The generated vehicle module of a mix entry, as for a scenario vehicle
    (:func:`vbgen.study.modules.entry_module`; a moving force is no traffic type)."""
    from .modules import entry_module
    return entry_module(item, base, problems, "add vehicle: path/to/vehicle.yaml or module: "
                        "vbgen_generated.<name>")


def _mix_parameters(item: Node, module, problems) -> dict[str, Distribution]:
    """``parameters:`` of a mix entry: name → a number or a distribution, each a parameter of
    the module; in the module's PARAM order (the order of the draws)."""
    pnode = item.get("parameters")
    if pnode is None:
        return {}
    if not pnode.is_map():
        problems.append(pnode.problem("'parameters' must be a mapping",
                                      "write parameters: {Mv2: 29000.0, Ku2: "
                                      "{distribution: uniform, min: 6.0e6, max: 1.0e7}}"))
        return {}
    names = list(module.PARAM_NAMES) if module is not None else None
    out = {}
    for key in pnode.keys():
        if names is not None and str(key) not in names:
            problems.append(pnode.problem(
                f"vehicle {module.__name__} has no parameter {key!r}",
                f"{suggest(str(key), names)}use one of: {', '.join(names)}", key=key))
            continue
        dist = _distribution(pnode, key, problems, "parameter")
        if dist is not None:
            out[str(key)] = dist
    return {n: out[n] for n in names if n in out} if names is not None else out


def _parse_lanes(tnode: Node, mix: list[MixType], names: list, lanes: dict, have_bridge: bool,
                 problems) -> list[TrafficLane]:
    """``lanes:`` → one TrafficLane per valid entry, each lane of the bridge at most once."""
    lnode = tnode.get("lanes")
    if lnode is None or not lnode.is_list() or not lnode.value:
        problems.append((lnode or tnode).problem(
            "no lanes ('lanes' must be a non-empty list)",
            f"add lanes: [{{lane: lane1, direction: forward, headway: {_EXAMPLES['headway']}, "
            "speed_kmh: 80}]"))
        return []
    shares = {t.name: t.share for t in mix}
    out, seen = [], set()
    for item in lnode.elements():
        entry = _parse_lane_entry(item, shares, names, lanes, have_bridge, problems)
        if entry is None:
            continue
        if entry.name in seen:
            problems.append(item.problem(f"lane {entry.name!r} is given twice",
                                         "give each lane once (one stream per lane)", key="lane"))
            continue
        seen.add(entry.name)
        out.append(entry)
    return out


def _parse_lane_entry(item: Node, shares: dict, names: list, lanes: dict, have_bridge: bool,
                      problems) -> TrafficLane | None:
    """One ``lanes:`` entry, or None after problems."""
    if not item.is_map():
        problems.append(item.problem("a traffic lane must be a mapping",
                                     f"write {{lane: lane1, headway: {_EXAMPLES['headway']}, "
                                     "speed_kmh: 80}"))
        return None
    n0 = len(problems)
    unknown_keys(item, LANE_KEYS, problems, "a traffic lane")
    name = _lane_name(item, lanes, have_bridge, problems)
    direction = travel_direction(item, problems)
    offset = number(item, "offset", problems, default=0.0, unit="m")
    min_gap = number(item, "min_gap", problems, nonneg=True, default=DEFAULT_MIN_GAP, unit="m")
    lane_shares = _lane_shares(item, shares, names, problems)
    headway = _distribution(item, "headway", problems, "headway")
    if headway is None and not item.has("headway"):
        problems.append(item.problem("missing key 'headway'", f"add headway: "
                                     f"{_EXAMPLES['headway']} (s, front to front)"))
    speed, kmh = _lane_speed(item, problems)
    lane = lanes.get(name) if name is not None else None
    if lane is not None and min_gap is not None and not min_gap < lane.length:
        problems.append(item.problem(f"min_gap = {min_gap:g} m is not shorter than lane "
                                     f"{name!r} ({lane.length:g} m)",
                                     "give a min_gap of a few metres", key="min_gap"))
    if len(problems) > n0 or None in (name, headway, speed, lane_shares):
        return None
    return TrafficLane(name, direction, float(offset), lane_shares, headway, speed, kmh,
                       float(min_gap), item)


def _lane_name(item: Node, lanes: dict, have_bridge: bool, problems) -> str | None:
    """``lane``: a lane name of the bridge file."""
    lnode = item.get("lane")
    if lnode is None:
        problems.append(item.problem("no lane", "add lane: <a lane name of the bridge file>"))
        return None
    if not isinstance(lnode.value, (str, int)) or isinstance(lnode.value, bool):
        problems.append(lnode.problem(f"'lane' must be a lane name, got {lnode.value!r}",
                                      "write lane: <a lane name of the bridge file>"))
        return None
    name = str(lnode.value)
    if have_bridge and name not in lanes:
        problems.append(lnode.problem(f"no lane {name!r} in the bridge file",
                                      f"{suggest(name, lanes)}use one of: "
                                      f"{', '.join(lanes) or '(the bridge has no lanes:)'}"))
        return None
    return name


def _lane_shares(item: Node, shares: dict, names: list, problems) -> dict | None:
    """The lane's shares (normalised; the mix's when the entry gives none); None after a
    problem."""
    snode = item.get("shares")
    if snode is None:
        return dict(shares)
    if not snode.is_map() or not snode.value:
        problems.append(snode.problem("'shares' must be a mapping of mix names to numbers",
                                      "write shares: {truck: 0.5, car: 0.5}"))
        return None
    n0 = len(problems)
    own = {}
    for key in snode.keys():
        if str(key) not in names:
            problems.append(snode.problem(f"share of {key!r}, which is not a mix name",
                                          f"{suggest(str(key), names)}use the names of "
                                          f"mix: {', '.join(names)}", key=key))
            continue
        value = number(snode, key, problems, nonneg=True, fix=f"give {key}: <share ≥ 0>")
        if value is not None:
            own[str(key)] = value
    total = sum(own.values())
    if len(problems) == n0 and not total > 0:
        problems.append(snode.problem("the lane's shares add up to 0",
                                      "give at least one type a share > 0"))
    if len(problems) > n0:
        return None
    return {name: own.get(name, 0.0) / total for name in shares}


def _lane_speed(item: Node, problems) -> tuple[Distribution | None, bool]:
    """Exactly one of ``speed`` (m/s) and ``speed_kmh``, each a number or a distribution."""
    if item.has("speed") and item.has("speed_kmh"):
        problems.append(item.problem("both 'speed' and 'speed_kmh'", "give one of them",
                                     key="speed_kmh"))
        return None, False
    key = "speed_kmh" if item.has("speed_kmh") else "speed"
    if not item.has(key):
        problems.append(item.problem("no speed", f"add speed_kmh: {_EXAMPLES['speed']} or "
                                     "speed: <m/s>"))
        return None, False
    return _distribution(item, key, problems, "speed"), key == "speed_kmh"


# -- distributions --------------------------------------------------------------------------------

def _distribution(parent: Node, key, problems, role: str) -> Distribution | None:
    """``parent[key]``: a number (a fixed value) or a mapping with ``distribution:``, of the
    kinds ``role`` allows (:data:`KINDS`); a headway or a speed must come out > 0."""
    node = parent[key]
    if is_number(node.value):
        value = float(node.value)
        if role != "parameter" and not value > 0:
            problems.append(parent.problem(f"'{key}' must be > 0, got {value:g}",
                                           f"give a {role} > 0, or a distribution such as "
                                           f"{_EXAMPLES[role]}", key=key))
            return None
        return Distribution("fixed", loc=value, mean=value, node=node)
    kinds = KINDS[role]
    kind = node.value.get("distribution") if node.is_map() else None
    if kind not in kinds:
        got = (f"distribution {kind!r}" if node.is_map() and node.has("distribution")
               else f"{node.plain()!r}")
        problems.append(node.problem(
            f"'{key}' must be a number or a distribution ({', '.join(kinds)}), got {got}",
            f"{suggest(str(kind), kinds) if isinstance(kind, str) else ''}write {key}: "
            f"{_EXAMPLES[role]}"))
        return None
    n0 = len(problems)
    unknown_keys(node, DISTRIBUTION_KEYS[kind], problems, f"a {kind} distribution")
    if kind == "uniform":
        dist = _uniform(node, problems)
    elif kind == "exponential":
        dist = _exponential(node, problems)
    else:
        dist = _normal(node, problems, kind == "lognormal")
    if dist is None or len(problems) > n0:
        return None
    if role != "parameter" and not _positive(dist, node, key, role, problems):
        return None
    return dist


def _bounds(node: Node, problems) -> tuple[float, float] | None:
    """Optional ``min`` ≤ ``max`` (−inf/inf when absent); None after a problem."""
    n0 = len(problems)
    lo = number(node, "min", problems, default=-math.inf)
    hi = number(node, "max", problems, default=math.inf)
    if len(problems) > n0:
        return None
    if lo > hi:
        problems.append(node.problem(f"min = {lo:g} is above max = {hi:g}",
                                     "swap them, or correct one", key="min"))
        return None
    return lo, hi


def _normal(node: Node, problems, log: bool) -> Distribution | None:
    """normal or lognormal: ``mean``, ``sd`` (of the variable itself), optional min/max."""
    kind = "lognormal" if log else "normal"
    mean = number(node, "mean", problems, required=True, positive=log,
                  fix=f"give the mean of the {kind} variable" + (" (> 0)" if log else ""))
    sd = number(node, "sd", problems, required=True, nonneg=True,
                fix=f"give sd: <the standard deviation of the {kind} variable, ≥ 0>")
    bounds = _bounds(node, problems)
    if mean is None or sd is None or bounds is None:
        return None
    lo, hi = bounds
    if log:     # mean and sd of X → mu and sigma of ln X
        sigma = math.sqrt(math.log1p((sd / mean) ** 2))
        loc, scale = math.log(mean) - 0.5 * sigma * sigma, sigma
        zlo = (math.log(lo) - loc) / scale if lo > 0 and scale > 0 else -math.inf
        zhi = (math.log(hi) - loc) / scale if scale > 0 and hi < math.inf else math.inf
    else:
        loc, scale = mean, sd
        zlo = (lo - mean) / sd if sd > 0 else -math.inf
        zhi = (hi - mean) / sd if sd > 0 else math.inf
    if scale == 0:      # a fixed value in a distribution's clothes (exp(log(m)) is not m)
        prob, tmean = (1.0 if lo <= mean <= hi else 0.0), mean
    else:
        prob = _probability(zlo, zhi)
        tmean = _truncated_mean(log, loc, scale, zlo, zhi, prob)
    if prob < MIN_PROBABILITY:
        problems.append(node.problem(
            f"the {kind} distribution (mean {mean:g}, sd {sd:g}) lies in min … max = "
            f"{lo:g} … {hi:g} with probability {prob:.3g}: a value would take more than "
            f"{1 / MIN_PROBABILITY:.0f} draws", "widen min … max or move the mean into it",
            key="min" if node.has("min") else ("max" if node.has("max") else None)))
        return None
    if scale == 0:
        return Distribution("fixed", loc=mean, mean=mean, node=node)
    return Distribution(kind, loc, scale, lo, hi, tmean, node)


def _cdf(z: float) -> float:
    """The standard normal distribution function."""
    return 0.5 * math.erfc(-z / math.sqrt(2.0))


def _pdf(z: float) -> float:
    return 0.0 if math.isinf(z) else math.exp(-0.5 * z * z) / math.sqrt(2.0 * math.pi)


def _probability(a: float, b: float) -> float:
    """P(a ≤ Z ≤ b) of a standard normal Z, from the nearer tail (no cancellation there)."""
    return _cdf(-a) - _cdf(-b) if a > 0 else _cdf(b) - _cdf(a)


def _truncated_mean(log: bool, loc: float, scale: float, a: float, b: float,
                    prob: float) -> float:
    """Mean of a normal (mean loc, sd scale) or lognormal (ln X: mu loc, sigma scale)
    truncated to the standardised interval [a, b] of probability ``prob``."""
    if not log:
        return loc + scale * (_pdf(a) - _pdf(b)) / prob
    return math.exp(loc + 0.5 * scale * scale) * _probability(a - scale, b - scale) / prob


def _uniform(node: Node, problems) -> Distribution | None:
    """uniform: ``min`` < ``max``, both required."""
    lo = number(node, "min", problems, required=True)
    hi = number(node, "max", problems, required=True)
    if lo is None or hi is None:
        return None
    if not lo < hi:
        problems.append(node.problem(f"min = {lo:g} is not below max = {hi:g}",
                                     "give min < max (or a plain number for a fixed value)",
                                     key="min"))
        return None
    return Distribution("uniform", lo=lo, hi=hi, mean=0.5 * (lo + hi), node=node)


def _exponential(node: Node, problems) -> Distribution | None:
    """exponential (headways): ``flow_per_hour`` or ``mean``, optional shift ``min`` ≥ 0:
    h = min + Exp of mean (mean − min), so the mean headway is 3600/flow (or ``mean``)."""
    flow = number(node, "flow_per_hour", problems, positive=True, unit="vehicles per hour")
    mean = number(node, "mean", problems, positive=True, unit="s")
    shift = number(node, "min", problems, nonneg=True, default=0.0, unit="s")
    if node.has("flow_per_hour") and node.has("mean"):
        problems.append(node.problem("both 'flow_per_hour' and 'mean'",
                                     "give one: flow_per_hour (vehicles/h) or mean (s)",
                                     key="mean"))
        return None
    if not (node.has("flow_per_hour") or node.has("mean")):
        problems.append(node.problem("an exponential headway needs 'flow_per_hour' or 'mean'",
                                     "add flow_per_hour: 600 (vehicles/h) or mean: 6.0 (s)"))
        return None
    if (flow is None and mean is None) or shift is None:
        return None
    mean = 3600.0 / flow if flow is not None else mean
    if not mean > shift:
        problems.append(node.problem(
            f"the mean headway {mean:g} s does not exceed min = {shift:g} s (h = min + an "
            "exponential of mean (mean − min))", "lower min, or the flow", key="min"
            if node.has("min") else None))
        return None
    return Distribution("exponential", scale=mean - shift, lo=shift, mean=mean, node=node)


def _positive(dist: Distribution, node: Node, key, role: str, problems) -> bool:
    """A headway or a speed must come out > 0: the distribution's values must all be."""
    if dist.kind in ("lognormal", "exponential") or dist.lo > 0:
        return True
    if dist.kind == "fixed" and dist.loc > 0:      # a normal with sd 0
        return True
    if dist.kind == "fixed":
        problems.append(node.problem(f"the {role} '{key}' is {dist.loc:g}, not > 0",
                                     f"give a mean > 0 ({role})", key="mean"))
        return False
    problems.append(node.problem(f"the {role} '{key}' can come out ≤ 0 (min "
                                 f"{dist.lo:g})", f"give min: <a {role} > 0>",
                                 key="min" if node.has("min") else None))
    return False


# -- the realised stream --------------------------------------------------------------------------

@dataclass
class _Draw:
    """What one vehicle draws, before it is placed behind the one ahead."""

    headway: float
    mix: MixType
    params: dict
    p: np.ndarray
    speed: float            # m/s, as drawn
    front: float            # the largest contact x (vehicle frame)
    length: float           # max − min contact x: the span of the contacts


@dataclass
class _Placed:
    """A drawn vehicle placed on its lane by the entry rules."""

    draw: _Draw
    entry: TrafficLane
    t: float
    speed: float
    slowed: bool
    delayed: bool


def realise(spec: TrafficSpec, lanes: dict, problems: list) -> list[StreamVehicle]:
    """The realised stream of ``spec`` on ``lanes`` (generated, or read from the replay file
    with :func:`read_stream`), sorted by entry time, ids 0, 1, … in that order.

    Problems are appended (an unphysical draw, a vehicle off the deck, an empty stream); after
    any, the rows are not fit to run."""
    if spec.replay is not None:
        return read_stream(spec.replay, spec, lanes, spec.node.get("replay") or spec.node,
                           problems)
    n0 = len(problems)
    counts = (_lane_counts(spec) if spec.n_vehicles is not None
              else [None] * len(spec.lanes))
    children = np.random.SeedSequence(spec.seed).spawn(len(spec.lanes))
    placed = []
    for k, (entry, child) in enumerate(zip(spec.lanes, children)):
        stream = _lane_stream(spec, entry, lanes[entry.name], np.random.default_rng(child),
                              counts[k], problems)
        placed.extend((v.t, k, j, v) for j, v in enumerate(stream))
    placed.sort(key=lambda item: item[:3])      # entry time; ties: lane order, then lane queue
    rows = [_row(i, v) for i, (_, _, _, v) in enumerate(placed)]
    if not rows and len(problems) == n0:
        problems.append(spec.node.problem(
            f"no vehicle enters in the duration ({spec.duration:g} s)",
            "lengthen 'duration', or shorten the headways (a higher flow)", key="duration"))
    where_of: dict = {}     # one pair of nodes per (type, lane entry), not per vehicle
    wheres = [where_of.setdefault((v.draw.mix.name, k), _where(v)) for _, k, _, v in placed]
    problems.extend(_vehicle_problems(rows, [v.draw.p for *_, v in placed], spec, lanes,
                                      wheres))
    return rows


def _row(i: int, v: _Placed) -> StreamVehicle:
    return StreamVehicle(i, v.draw.mix.name, v.entry.name, v.entry.direction, v.entry.offset,
                         v.t, v.speed, dict(v.draw.params), _gross_weight(v.draw.mix.module,
                                                                          v.draw.p),
                         v.slowed, v.delayed)


def _where(v: _Placed) -> tuple[Node, Node]:
    """Where a drawn vehicle's problems are reported: an unphysical one at its mix entry's
    parameters, one off the deck at its lane entry's offset."""
    mix, lane = v.draw.mix.node, v.entry.node
    return (mix.get("parameters") or mix,
            lane.get("offset") or lane.get("lane") or lane)


def _gross_weight(module, p: np.ndarray) -> float:
    return float(np.sum(np.asarray(module.static_contact_forces(p), dtype=float)))


def _lane_counts(spec: TrafficSpec) -> list[int]:
    """``vehicles: n`` over the lanes in proportion to their mean flows (1 / the mean drawn
    headway), rounded by largest remainder (ties to the earlier lane)."""
    n = spec.n_vehicles
    flows = [1.0 / entry.headway.mean for entry in spec.lanes]
    quotas = [n * f / sum(flows) for f in flows]
    counts = [int(math.floor(q)) for q in quotas]
    order = sorted(range(len(counts)), key=lambda k: (-(quotas[k] - counts[k]), k))
    for k in order[: n - sum(counts)]:
        counts[k] += 1
    return counts


def _draws(spec: TrafficSpec, entry: TrafficLane, rng: np.random.Generator) -> Iterator[_Draw]:
    """The vehicles of one lane entry as drawn, without end. Each draws, in this order: its
    headway, one uniform number for its type (against the lane's cumulative shares in mix
    order), its parameters in the module's PARAM order, its speed."""
    types = list(spec.mix.values())
    cumulative = np.cumsum([entry.shares[t.name] for t in types])
    cumulative = list(cumulative / cumulative[-1])
    cumulative[-1] = 1.0        # so that a uniform number in [0, 1) always finds a type
    index = {t.name: {n: i for i, n in enumerate(t.module.PARAM_NAMES)} for t in types}
    defaults = {t.name: t.defaults for t in types}
    while True:
        headway = entry.headway.draw(rng)
        mix = types[bisect.bisect_right(cumulative, float(rng.random()))]
        p = defaults[mix.name].copy()
        params = {}
        for name, dist in mix.parameters.items():
            params[name] = p[index[mix.name][name]] = dist.draw(rng)
        speed = entry.speed.draw(rng)
        x = np.asarray(mix.module.contact_positions(p)[0], dtype=float)
        yield _Draw(headway, mix, params, p, speed / 3.6 if entry.kmh else speed,
                    float(x.max()), float(x.max() - x.min()))


def _lane_stream(spec: TrafficSpec, entry: TrafficLane, lane, rng, count: int | None,
                 problems) -> list[_Placed]:
    """One lane's vehicles in entry order: ``count`` of them, or those entering before the
    duration."""
    out: list[_Placed] = []
    cap = limits.limit("vehicles")
    draws = _draws(spec, entry, rng)
    while count is None or len(out) < count:
        try:
            draw = next(draws)
        except _Exhausted as exc:
            problems.append(exc.dist.node.problem(
                f"no value within min … max in {MAX_DRAWS} draws (lane {entry.name!r})",
                "widen min … max or move the mean into it"))
            return out
        bad = _bad_draw(draw, entry)
        if bad is not None:
            problems.append(bad)
            return out
        placed = _place(draw, out[-1] if out else None, entry, lane.length)
        if count is None and not placed.t < spec.duration:
            break
        if len(out) >= cap:
            problems.append(limits.exceeded("vehicles", len(out) + 1, file=spec.node.file,
                                            line=entry.node.line, key=entry.node.path))
            return out
        out.append(placed)
    return out


def _bad_draw(draw: _Draw, entry: TrafficLane) -> Problem | None:
    """A headway or speed that came out ≤ 0 or not finite (the parsing excludes it but for an
    exponential draw of exactly 0, or an overflow)."""
    for key, value in (("headway", draw.headway), ("speed", draw.speed)):
        if not (math.isfinite(value) and value > 0):
            return entry.node.problem(f"a {key} came out as {value!r}",
                                      f"give the {key} a distribution with values > 0",
                                      key=key if entry.node.has(key) else "speed_kmh")
    return None


def _place(draw: _Draw, leader: _Placed | None, entry: TrafficLane, length: float) -> _Placed:
    """The entry rules (docs/traffic.md): (1) delay the entry until the leader's rear contact
    is ``min_gap`` beyond the lane start; (2) a follower faster than its leader is slowed to
    the speed that leaves ``min_gap`` when the leader's rear contact leaves the lane end
    (the gap shrinks linearly in time, so that is its least value while both are on the
    lane)."""
    if leader is None:
        return _Placed(draw, entry, draw.headway, draw.speed, False, False)
    gap = entry.min_gap
    ahead = leader.draw
    t_nominal = leader.t + draw.headway
    t_clear = leader.t + (ahead.length + gap) / leader.speed
    t = max(t_nominal, t_clear)
    speed, slowed = draw.speed, False
    t_out = leader.t + (length + ahead.length) / leader.speed   # the leader's rear leaves
    if speed > leader.speed and t_out > t:
        # the largest speed with the gap ≥ min_gap at t_out; never below the leader's (it is
        # not, but for round-off: an equal speed keeps the gap of the entry)
        cap = max((length - gap) / (t_out - t), leader.speed)
        if cap < speed:
            speed, slowed = cap, True
    return _Placed(draw, entry, t, speed, slowed, t_clear > t_nominal)


def _vehicle_problems(rows: list[StreamVehicle], ps: list, spec: TrafficSpec, lanes: dict,
                      wheres: list[tuple[Node, Node]]) -> list[Problem]:
    """Every realised vehicle physical (vehicle_checks.matrix_problems, at ``wheres[i][0]``)
    and its contacts on the deck (at ``wheres[i][1]``): each distinct (type, parameters) is
    checked once (the check costs about a millisecond), and the first MAX_REPORTED bad
    vehicles of a type are reported, then their number."""
    from .vehicle_checks import matrix_problems
    out: list[Problem] = []
    checked: dict = {}
    bad: dict[str, int] = {}
    for row, p, (where, at_offset) in zip(rows, ps, wheres):
        module = spec.types[row.type]
        key = (row.type, p.tobytes())
        if key not in checked:
            checked[key] = matrix_problems(module, p, where, row.type)
        found = checked[key] + _deck_problems(row, module, p, lanes, at_offset)
        if not found:
            continue
        bad[row.type] = bad.get(row.type, 0) + 1
        if bad[row.type] > MAX_REPORTED:
            continue
        values = ", ".join(f"{k} = {v:.6g}" for k, v in row.parameters.items()) or "its own"
        out.extend(Problem(f.file, f.line, f.key, f"traffic vehicle {row.id} (type "
                           f"{row.type!r}, lane {row.lane!r}, parameters {values}): "
                           f"{f.message}", f"narrow the distributions of mix entry "
                           f"{row.type!r} (min, max) so that every vehicle is physical; "
                           f"{f.fix}") for f in found)
    for name, n in bad.items():
        if n > MAX_REPORTED:
            where = spec.type_nodes.get(name) or spec.node
            out.append(where.problem(f"and {n - MAX_REPORTED} more vehicles of type {name!r} "
                                     "like those", "see the problems above"))
    return out


def _deck_problems(row: StreamVehicle, module, p: np.ndarray, lanes: dict,
                   where: Node) -> list[Problem]:
    """The vehicle's contacts must stay on the deck at its lateral offset (as a scenario
    vehicle's: lane.check_offsets)."""
    lane = lanes[row.lane]
    y = np.asarray(module.contact_positions(p)[1], dtype=float)
    try:
        lane.check_offsets(lane.offset + row.offset + row.direction * y)
    except InputError as exc:
        return [Problem(where.file, where.line, where.path, f.message,
                        f"{f.fix}; or give the lane entry another 'offset'")
                for f in exc.problems]
    return []


# -- the stream file ------------------------------------------------------------------------------

def write_stream(path, rows: list[StreamVehicle]) -> None:
    """Write ``rows`` to the CSV file ``path`` (atomically; the text of :func:`stream_text`)."""
    write_atomic(path, stream_text(rows))


def stream_text(rows: list[StreamVehicle]) -> str:
    """The CSV text of ``rows`` (columns :data:`COLUMNS`). Floats are written with ``repr``,
    the shortest text that reads back as the same float, so a replay reproduces the run bit
    for bit; ``parameters`` is a JSON object, keys sorted."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(COLUMNS)
    for r in rows:
        writer.writerow([r.id, r.type, r.lane, "forward" if r.direction > 0 else "reverse",
                         repr(float(r.offset)), repr(float(r.entry_time)),
                         repr(float(r.speed)), repr(float(r.gross_weight)),
                         "true" if r.slowed else "false", "true" if r.delayed else "false",
                         json.dumps({k: float(v) for k, v in r.parameters.items()},
                                    sort_keys=True)])
    return buf.getvalue()


def read_stream(path, spec: TrafficSpec, lanes: dict, node: Node,
                problems: list) -> list[StreamVehicle]:
    """The stream of the CSV file ``path`` (as :func:`write_stream` writes it). Every bad row
    or field is a problem naming the file, the row's line and the column (``node``, the
    ``replay`` key, for a file that cannot be read); types must be mix names, lanes lanes of
    the bridge, parameters the type's module's; the gross weight is recomputed from the module
    (a value in the file must agree with it, an empty one is filled in); the rows must be in
    order of entry time, one direction per lane, and no vehicle may overlap the one ahead."""
    name = str(path)
    try:
        if not Path(path).is_file():
            raise FileNotFoundError(name)
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        problems.append(node.problem(f"cannot read the stream file {name} ({exc})",
                                     "give a stream file a run wrote (traffic CSV)"))
        return []
    n0 = len(problems)
    reader = csv.reader(io.StringIO(text, newline=""))
    rows, ps, lines = [], [], []
    k = 0       # the data row's index, the id it must carry (a bad row still counts)
    try:
        header = next(reader, None)
        if header != list(COLUMNS):
            got = "the file is empty" if header is None else f"the header is {header!r}"
            problems.append(Problem(name, 1, "header", got,
                                    f"the first line must be {','.join(COLUMNS)}"))
            return []
        for fields in reader:
            if not fields:
                continue
            if k >= limits.limit("vehicles"):
                problems.append(limits.exceeded("vehicles", k + 1, file=name,
                                                line=reader.line_num))
                return []
            got = _read_row(fields, name, reader.line_num, k, spec, lanes, problems)
            k += 1
            if got is not None:
                rows.append(got[0])
                ps.append(got[1])
                lines.append(reader.line_num)
    except csv.Error as exc:
        problems.append(Problem(name, reader.line_num, "", f"not a CSV file ({exc})",
                                "give a stream file a run wrote (traffic CSV)"))
        return []
    if len(problems) > n0:
        return rows
    problems.extend(_replay_order_problems(rows, ps, lines, spec, lanes, name))
    wheres = [(Node(name, None, "parameters", line), Node(name, None, "offset_m", line))
              for line in lines]
    problems.extend(_vehicle_problems(rows, ps, spec, lanes, wheres))
    return rows


def _read_row(fields: list[str], name: str, line: int, k: int, spec: TrafficSpec, lanes: dict,
              problems) -> tuple[StreamVehicle, np.ndarray] | None:
    """One CSV row → (StreamVehicle, its parameter vector), or None after problems."""
    n0 = len(problems)

    def bad(column: str, message: str, fix: str) -> None:
        problems.append(Problem(name, line, column, message, fix))

    if len(fields) != len(COLUMNS):
        bad("", f"the row has {len(fields)} fields, not {len(COLUMNS)}",
            f"give {','.join(COLUMNS)} (the parameters column is quoted JSON)")
        return None
    f = dict(zip(COLUMNS, fields))
    ident = _int_text(f["id"])
    if ident != k:
        bad("id", f"id {f['id']!r} where {k} comes (the ids count the rows from 0)",
            f"write id {k}: restore the row as the run wrote it")
    module = spec.types.get(f["type"])
    if module is None:
        bad("type", f"{f['type']!r} is not a mix name",
            f"{suggest(f['type'], spec.types)}use one of: {', '.join(spec.types)}")
    if f["lane"] not in lanes:
        bad("lane", f"no lane {f['lane']!r} in the bridge file",
            f"{suggest(f['lane'], lanes)}use one of: {', '.join(lanes) or '(none)'}")
    direction = {"forward": 1, "reverse": -1}.get(f["direction"])
    if direction is None:
        bad("direction", f"direction {f['direction']!r}", "write forward or reverse")
    offset = _float_field(f, "offset_m", bad, "m")
    entry = _float_field(f, "entry_time_s", bad, "s", nonneg=True)
    speed = _float_field(f, "speed_m_s", bad, "m/s", positive=True)
    flags = [_flag(f, key, bad) for key in ("slowed", "delayed")]
    params = _params_field(f["parameters"], module, bad)
    if len(problems) > n0:
        return None
    p = np.array(module.PARAM_DEFAULTS, dtype=float)
    index = {n: i for i, n in enumerate(module.PARAM_NAMES)}
    for key, value in params.items():
        p[index[key]] = value
    weight = _gross_weight(module, p)
    if f["gross_weight_N"].strip():
        given = _float_field(f, "gross_weight_N", bad, "N")
        if given is None:
            return None
        # rel_tol, not ==: the module's static forces may differ in the last bits on another
        # machine; a real difference is a vehicle changed since the stream was written
        if not math.isclose(given, weight, rel_tol=1e-9):
            bad("gross_weight_N", f"gross weight {given!r} N, where type {f['type']!r} at "
                f"these parameters weighs {weight!r} N", "the vehicle changed since the "
                "stream was written: write the stream again, or leave the field empty")
            return None
    return StreamVehicle(k, f["type"], f["lane"], direction, offset, entry, speed, params,
                         weight, flags[0], flags[1]), p


def _int_text(text: str) -> int | None:
    try:
        return int(text)
    except ValueError:
        return None


def _float_field(f: dict, column: str, bad, unit: str, *, nonneg: bool = False,
                 positive: bool = False) -> float | None:
    """A finite number (``float`` reads what ``repr`` wrote, bit for bit)."""
    try:
        value = float(f[column])
    except ValueError:
        value = math.nan
    if not math.isfinite(value) or (nonneg and value < 0) or (positive and not value > 0):
        want = "> 0" if positive else ("≥ 0" if nonneg else "finite")
        bad(column, f"{column} {f[column]!r} is not a number {want}",
            f"give a number {want} ({unit}): restore the value the run wrote")
        return None
    return value


def _flag(f: dict, column: str, bad) -> bool:
    if f[column] not in ("true", "false"):
        bad(column, f"{column} {f[column]!r}", "write true or false")
    return f[column] == "true"


def _reject_constant(text: str):
    raise ValueError(f"{text} is not a finite number")


def _params_field(text: str, module, bad) -> dict[str, float]:
    """The ``parameters`` column: a JSON object of the module's parameter names to finite
    numbers (NaN and Infinity refused)."""
    try:
        value = json.loads(text, parse_constant=_reject_constant)
    except (ValueError, RecursionError) as exc:
        bad("parameters", f"not a JSON object ({exc})",
            'write a JSON object, e.g. {"Mv2": 29006.0} (or {})')
        return {}
    if not isinstance(value, dict):
        bad("parameters", f"{text!r} is not a JSON object", 'write e.g. {"Mv2": 29006.0}')
        return {}
    out = {}
    names = list(module.PARAM_NAMES) if module is not None else None
    for key, v in value.items():
        if names is not None and key not in names:
            bad("parameters", f"the vehicle has no parameter {key!r}",
                f"{suggest(key, names)}use one of: {', '.join(names)}")
        elif not (isinstance(v, (int, float)) and not isinstance(v, bool) and _finite(v)):
            bad("parameters", f"parameter {key!r} = {v!r} is not a finite number",
                "restore the value the run wrote")
        else:
            out[key] = float(v)
    return out


def _finite(v) -> bool:
    try:
        return math.isfinite(float(v))
    except OverflowError:       # a JSON integer beyond a float
        return False


def _replay_order_problems(rows: list[StreamVehicle], ps: list, lines: list, spec: TrafficSpec,
                           lanes: dict, name: str) -> list[Problem]:
    """A replayed stream must be one the rules could have made: rows in order of entry time,
    one direction per lane, and no vehicle's front past the rear contact of the one ahead
    while both are on the lane (the gap is linear in time: its ends are checked)."""
    out = []
    leaders: dict[str, tuple] = {}
    for k, (row, p, line) in enumerate(zip(rows, ps, lines)):
        x = np.asarray(spec.types[row.type].contact_positions(p)[0], dtype=float)
        ahead = leaders.get(row.lane)
        leaders[row.lane] = (row, float(x.max() - x.min()))
        if k and row.entry_time < rows[k - 1].entry_time:
            # out of order: "the one ahead" means nothing, so no gap is reported for it
            out.append(Problem(name, line, "entry_time_s", f"entry time {row.entry_time!r} s "
                               f"before the row above's ({rows[k - 1].entry_time!r} s)",
                               "keep the rows in order of entry time, as the run wrote them"))
            continue
        if ahead is None:
            continue
        lead, lead_len = ahead
        if lead.direction != row.direction:
            out.append(Problem(name, line, "direction", f"lane {row.lane!r} has vehicles in "
                               "both directions", "give every vehicle of a lane one direction"))
            continue
        t_out = lead.entry_time + (lanes[row.lane].length + lead_len) / lead.speed
        ends = [row.entry_time, max(t_out, row.entry_time)]
        gap = min(lead.speed * (t - lead.entry_time) - lead_len - row.speed * (t - row.entry_time)
                  for t in ends)
        if gap < -OVERLAP_TOLERANCE:
            out.append(Problem(name, line, "entry_time_s", f"vehicle {row.id} runs into vehicle "
                               f"{lead.id} ahead on lane {row.lane!r} (gap {gap:.4g} m)",
                               "restore the entry times and speeds the run wrote, or "
                               "generate a new stream"))
    return out


# -- summary --------------------------------------------------------------------------------------

def stream_statistics(rows: list[StreamVehicle]) -> dict:
    """Counts, mean headway (s, front to front, from the vehicle ahead in the same lane), mean
    speed (m/s) and mean gross weight (N) of a stream: over all, per lane and per type (with
    the counts of slowed and delayed vehicles); JSON-able (None for a mean of nothing)."""
    headway: dict[int, float] = {}
    last: dict[str, StreamVehicle] = {}
    for r in rows:
        if r.lane in last:
            headway[r.id] = r.entry_time - last[r.lane].entry_time
        last[r.lane] = r

    def summary(group: list[StreamVehicle]) -> dict:
        def mean(values: list) -> float | None:
            return float(np.mean(values)) if values else None
        return {"count": len(group),
                "mean_headway_s": mean([headway[r.id] for r in group if r.id in headway]),
                "mean_speed_m_s": mean([r.speed for r in group]),
                "mean_gross_weight_N": mean([r.gross_weight for r in group]),
                "slowed": sum(r.slowed for r in group), "delayed": sum(r.delayed for r in group)}

    def by(attr: str) -> dict:
        groups: dict[str, list] = {}
        for r in rows:
            groups.setdefault(getattr(r, attr), []).append(r)
        return {key: summary(group) for key, group in groups.items()}

    lanes = by("lane")
    for name, entry in lanes.items():
        entry["types"] = _type_counts(rows, name)
    return {"all": summary(rows), "lanes": lanes, "types": by("type")}


def _type_counts(rows: list[StreamVehicle], lane: str) -> dict[str, int]:
    counts: dict[str, int] = {}
    for r in rows:
        if r.lane == lane:
            counts[r.type] = counts.get(r.type, 0) + 1
    return counts
