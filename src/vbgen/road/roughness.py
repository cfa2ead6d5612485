"""Road surface roughness: PSD forms, generation by eq. (6), and r, r', r'' at any s (eq. 28).

Paper section 2.3 (Guo & Xu 2001). The road elevation r(s) (m, positive up, see
``docs/conventions.md``) is a zero-mean stationary Gaussian process with a one-sided PSD S(φ)
(m³/cycle) of the spatial frequency φ (cycle/m). A realisation is the harmonic sum of eq. (6)

    r(s) = Σ_k √(2 S(φ_k) Δφ) cos(2π φ_k s + θ_k),     θ_k uniform on [0, 2π),

over the frequencies φ_k = k/L of a regular grid of length L in the band [φ_lo, φ_hi]; the sum
is done by one inverse real FFT. Its derivatives r' and r'' are the same sum with the factors
(2πiφ_k) and (2πiφ_k)², also by FFT, so they are exact on the grid. Between grid points r, r',
r'' come from a quintic Hermite interpolant of the exact (r, r', r'') on a grid refined
``oversample`` times by zero-padding the spectrum; :meth:`RoughnessProfile.error_bound` gives a
strict (triangle-inequality) bound of its error, harmonic by harmonic. See ``docs/roughness.md``.

Public API::

    spec = parse_roughness(node)            # Node of a ``roughness:`` block -> RoughnessSpec
    profile = build_profile(spec)           # -> RoughnessProfile
    r, dr, d2r = profile.evaluate(s, "left")   # or a per-contact track array
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Sequence

import numpy as np
from numba import njit

from ..errors import InputError, Problem, SimulationError
from ..validate import is_number, number, unknown_keys
from ..yamlio import Node

#: Discontinuity frequency φ0 of eqs. (3)–(5): 1/(2π) cycle/m.
PHI0 = 1.0 / (2.0 * math.pi)

#: ISO 8608 reference spatial frequency n0 (cycle/m).
ISO_N0 = 0.1

#: ISO 8608 road classes: geometric mean of Gd(n0) at n0 = 0.1 cycle/m, in m³ (= m²/(cycle/m)),
#: with waviness w = 2. Each class is 4× the one before (class A: 16·10⁻⁶ m³).
ISO_CLASSES: dict[str, float] = {c: 16e-6 * 4.0**i for i, c in enumerate("ABCDEFGH")}

#: ISO 8608 waviness (PSD slope) of the class definitions.
ISO_W = 2.0

#: Default generation band (cycle/m): the band over which ISO 8608 classifies roads
#: (wavelengths 0.35 m to 90 m). Clipped to what the grid resolves.
DEFAULT_BAND = (0.011, 2.83)

PSD_KINDS = ("iso8608", "eq5", "power", "dodds_robson", "smooth")
TRACK_MODES = ("identical", "independent", "coherent")
COHERENCE_MODELS = ("exponential", "rational")
_TRACK_INDEX = {"left": 0, "right": 1}


def iso_gd_to_ar(gd_n0: float, w: float = ISO_W) -> float:
    """A_r of eqs. (3)–(5) from an ISO 8608 Gd(n0) (both in m³/cycle).

    Equating A_r (φ/φ0)^-w with Gd(n0) (φ/n0)^-w for all φ gives A_r = Gd(n0)·(n0/φ0)^w; with
    n0 = 0.1 and φ0 = 1/2π, A_r = 0.3948·Gd(n0) for w = 2.
    """
    return gd_n0 * (ISO_N0 / PHI0) ** w


def ar_to_iso_gd(ar: float, w: float = ISO_W) -> float:
    """Inverse of :func:`iso_gd_to_ar`: Gd(n0) = A_r·(φ0/n0)^w."""
    return ar * (PHI0 / ISO_N0) ** w


# ---------------------------------------------------------------------------------------------
# Specification
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Coherence:
    """Coherence γ(n) between the left and right tracks (the cross-spectrum is γ·S).

    ``exponential``: γ(n) = exp(−ρ·n·B); ``rational``: γ(n) = 1 / (1 + (n·B/ν)^p), B the track
    gauge (m), n in cycle/m. Both are among the model families compared by Kropáč & Múčka,
    "Model of coherence function of road unevenness in parallel tracks for vehicle simulation";
    their parameters depend on the road and must be given. The magnitude-squared coherence
    that a spectral estimator measures is γ².
    """

    model: str
    rho: float = 0.0
    nu: float = 1.0
    p: float = 1.0

    def __call__(self, n: np.ndarray, gauge: float) -> np.ndarray:
        """γ(n) for frequencies n (cycle/m) and track gauge (m)."""
        n = np.asarray(n, dtype=float)
        if self.model == "exponential":
            return np.exp(-self.rho * n * gauge)
        return 1.0 / (1.0 + (n * gauge / self.nu) ** self.p)


@dataclass(frozen=True)
class RoughnessSpec:
    """A validated ``roughness:`` block (see ``docs/roughness.md``). Lengths in m, A_r in m³/cycle.

    ``psd``: ``iso8608`` (``Ar`` derived from the class), ``eq5`` (w = 2), ``power`` (one slope
    ``w``, eqs. 3/4 with w1 = w2), ``dodds_robson`` (w1 below φ0, w2 above) or ``smooth``
    (r ≡ 0).
    """

    psd: str = "eq5"
    Ar: float = 20e-6
    w1: float = 2.0
    w2: float = 2.0
    iso_class: str | None = None
    length: float = 2048.0
    points: int = 16384
    seed: int = 0
    band: tuple[float, float] | None = None
    tracks: str = "identical"
    gauge: float | None = None
    coherence: Coherence | None = None
    patch_length: float = 0.0
    average_of: int = 1
    oversample: int = 4
    #: (file, line, key) of the block, for errors found later (e.g. a profile too short)
    where: tuple | None = field(default=None, compare=False)
    #: deterministic events (:class:`vbgen.road.profiles.Event`), added to the random part
    events: tuple = ()
    #: a measured profile (:class:`vbgen.road.profiles.MeasuredProfile`), or None
    measured: Any = None
    #: where the random and measured parts act: everywhere, deck or approaches
    limit_to: str = "everywhere"
    #: smoothing length (m) of event edges and of the ``limit_to`` window
    transition: float | None = None

    @property
    def composed(self) -> bool:
        """True when the block has events, a measured file or a ``limit_to`` window."""
        return bool(self.events) or self.measured is not None or self.limit_to != "everywhere"

    def psd_value(self, n: np.ndarray) -> np.ndarray:
        """Target one-sided PSD S(n) (m³/cycle) of one realisation, before the tyre filter."""
        n = np.asarray(n, dtype=float)
        if self.psd == "smooth":
            return np.zeros_like(n)
        with np.errstate(divide="ignore"):
            ratio = n / PHI0
            return np.where(n <= PHI0, self.Ar * ratio ** (-self.w1), self.Ar * ratio ** (-self.w2))

    def generated_band(self) -> tuple[float, float]:
        """The band actually generated: the requested one (or the default) clipped to
        [1/L, Nyquist)."""
        lo, hi = self.band if self.band is not None else DEFAULT_BAND
        nyq = self.points / (2.0 * self.length)
        if self.band is None:
            lo = max(lo, 1.0 / self.length)
            hi = min(hi, nyq)
        return lo, hi


#: Units named in the fixes of the block's numeric keys (the others have none).
_UNITS = {"Gd": "m³/cycle", "Ar": "m³/cycle", "length": "m", "gauge": "m", "patch_length": "m"}


def _positive(node: Node, key: str, problems: list[Problem], *, integer: bool = False,
              allow_zero: bool = False) -> Any:
    """The number under ``key`` (None if absent or wrong): > 0, or ≥ 0 with ``allow_zero``."""
    return number(node, key, problems, positive=not allow_zero, nonneg=allow_zero,
                  integer=integer, unit=_UNITS.get(key, "no unit"))


_ALLOWED_KEYS = {
    "iso8608": {"class", "Gd"},
    "eq5": {"Ar"},
    "power": {"Ar", "w"},
    "dodds_robson": {"Ar", "w1", "w2"},
    "smooth": set(),
}
_COMMON_KEYS = {"psd", "length", "points", "seed", "band", "tracks", "gauge", "coherence",
                "patch_length", "average_of", "oversample", "file", "events", "limit_to",
                "transition"}


def parse_roughness(node: Node, base_dir=None) -> RoughnessSpec:
    """Validate a ``roughness:`` YAML block into a :class:`RoughnessSpec`.

    Every mistake of the block becomes one :class:`~vbgen.errors.Problem` (file, line, key, fix);
    they are raised together as one :class:`~vbgen.errors.InputError`. A measured ``file:`` is
    read now, relative to ``base_dir`` (default: the folder of ``node.file``).
    """
    problems: list[Problem] = []
    if not node.is_map():
        raise InputError(node.problem("the roughness block must be a mapping",
                                      "write e.g. 'roughness: {psd: iso8608, class: B}'"))
    psd = _parse_psd_kind(node, problems)
    _check_block_keys(node, psd, problems)
    kw: dict[str, Any] = {}
    if psd:
        kw["psd"] = psd
    if psd == "iso8608":
        _parse_iso_class(node, problems, kw)
    elif psd in ("eq5", "power", "dodds_robson"):
        _parse_power_law(node, psd, problems, kw)
    _parse_grid(node, problems, kw)
    _parse_band(node, problems, kw)
    _parse_tracks(node, problems, kw)
    _parse_road_parts(node, base_dir, problems, kw)
    kw["where"] = (node.file, node.key_line("length") if node.has("length") else node.line,
                   node.child_path("length"))
    spec = RoughnessSpec(**kw)
    _check_size(node, spec, problems)
    if not problems and spec.psd != "smooth":
        _check_band_fits_grid(node, spec, problems)
    if problems:
        raise InputError(problems)
    return spec


def _parse_psd_kind(node: Node, problems: list[Problem]) -> str | None:
    """The ``psd`` form (default eq5); None if unknown."""
    psd_node = node.get("psd")
    # a block of only events or a measured file has no random part (older blocks: eq5)
    default = "smooth" if node.has("events") or node.has("file") else "eq5"
    psd = default if psd_node is None else psd_node.value
    if psd not in PSD_KINDS:
        problems.append(node.problem(f"unknown psd {psd!r}",
                                     f"use one of {', '.join(PSD_KINDS)}", key="psd"))
        return None
    return psd


def _check_block_keys(node: Node, psd: str | None, problems: list[Problem]) -> None:
    """Unknown keys of the block; a key of another PSD form is told which keys ``psd`` takes."""
    allowed = _COMMON_KEYS | (_ALLOWED_KEYS[psd] if psd else set().union(*_ALLOWED_KEYS.values()))
    psd_keys = set().union(*_ALLOWED_KEYS.values())
    unknown = [key for key in node.keys() if str(key) not in allowed]
    for key, problem in zip(unknown, node.unknown_keys(allowed, "the roughness block")):
        if psd and key in psd_keys:
            takes = ", ".join(sorted(_ALLOWED_KEYS[psd])) or "no PSD keys"
            problem = replace(problem, fix=f"remove it; psd '{psd}' takes {takes}")
        problems.append(problem)


def _parse_iso_class(node: Node, problems: list[Problem], kw: dict[str, Any]) -> None:
    """A_r and w of ``psd: iso8608`` from the road ``class`` (A–H) or ``Gd`` (m³/cycle)."""
    cls = node.get("class")
    gd = _positive(node, "Gd", problems)
    if cls is not None and gd is not None:
        problems.append(node.problem("give either 'class' or 'Gd', not both",
                                     "remove one of them", key="Gd"))
    if cls is None and gd is None:
        problems.append(node.problem("psd iso8608 needs a road 'class' (A–H) or 'Gd' (m³)",
                                     "add e.g. 'class: B'"))
    if cls is not None:
        letter = str(cls.value).strip().upper()
        if letter not in ISO_CLASSES:
            problems.append(node.problem(
                f"ISO 8608 road class {cls.value!r} does not exist",
                "use one of the classes A, B, C, D, E, F, G, H", key="class"))
        else:
            kw["iso_class"] = letter
            gd = ISO_CLASSES[letter]
    if gd is not None:
        kw["Ar"] = iso_gd_to_ar(gd)
        kw["w1"] = kw["w2"] = ISO_W


def _parse_power_law(node: Node, psd: str, problems: list[Problem], kw: dict[str, Any]) -> None:
    """A_r and the slopes of ``psd: eq5`` (w = 2), ``power`` (``w``) or ``dodds_robson``
    (``w1``, ``w2``)."""
    if node.get("Ar") is None:
        problems.append(node.problem(f"psd {psd} needs the roughness coefficient 'Ar' (m³/cycle)",
                                     "add e.g. 'Ar: 20e-6' (the paper's good road)"))
    else:
        ar = _positive(node, "Ar", problems)
        if ar is not None:
            kw["Ar"] = ar
    if psd == "power":
        if node.get("w") is None:
            problems.append(node.problem("psd power needs the slope 'w'", "add e.g. 'w: 2'"))
        w = _positive(node, "w", problems)
        if w is not None:
            kw["w1"] = kw["w2"] = w
    elif psd == "dodds_robson":
        for key in ("w1", "w2"):
            if node.get(key) is None:
                problems.append(node.problem(f"psd dodds_robson needs '{key}'",
                                             f"add e.g. '{key}: 2' (1.36 to 2.28 in Dodds & Robson)"))
            value = _positive(node, key, problems)
            if value is not None:
                kw[key] = value


def _parse_road_parts(node: Node, base_dir, problems: list[Problem], kw: dict[str, Any]) -> None:
    """``events``, ``file``, ``limit_to`` and ``transition`` (:mod:`vbgen.road.profiles`)."""
    from pathlib import Path

    from . import profiles
    patch = kw.get("patch_length", 0.0)
    transition = _positive(node, "transition", problems)
    if transition is not None:
        kw["transition"] = transition
    default_a = transition or patch or profiles.DEFAULT_TRANSITION
    kw["events"] = profiles.parse_events(node.get("events"), default_a, problems)
    if base_dir is None:
        folder = Path(node.file).parent
        base_dir = folder if Path(node.file).is_file() else Path.cwd()
    kw["measured"] = profiles.parse_measured(node.get("file"), Path(base_dir), patch, problems)
    limit = node.get("limit_to")
    if limit is not None:
        if limit.value not in profiles.LIMITS_TO:
            problems.append(node.problem(f"unknown limit_to {limit.value!r}",
                                         f"use one of {', '.join(profiles.LIMITS_TO)}",
                                         key="limit_to"))
        else:
            kw["limit_to"] = limit.value


def _check_size(node: Node, spec: RoughnessSpec, problems: list[Problem]) -> None:
    """The grid a profile is made on (points × oversample, and points × average_of
    realisations) within :mod:`vbgen.limits`, before any of it is allocated."""
    from .. import limits
    for factor, name in ((spec.oversample, "oversample"), (spec.average_of, "average_of")):
        # at the factor's key when the block gives it (it is the likely typo), else 'points'
        key = name if node.has(name) else "points" if node.has("points") else ""
        where = dict(file=node.file, line=node.key_line(key) if key else node.line,
                     key=node.child_path(key) if key else node.path)
        problem = limits.exceeded("points", spec.points * factor,
                                  what=f"points {spec.points} × {name} {factor}", **where)
        if problem is not None:
            problems.append(problem)
            return


def _parse_grid(node: Node, problems: list[Problem], kw: dict[str, Any]) -> None:
    """Length, points, seed, averaging, oversampling, tyre patch and gauge."""
    length = _positive(node, "length", problems)
    if length is not None:
        kw["length"] = length
    points = _positive(node, "points", problems, integer=True)
    if points is not None:
        if points < 16 or points % 2:
            problems.append(node.problem(f"'points' must be an even integer ≥ 16, got {points}",
                                         "use a power of two such as 16384", key="points"))
        else:
            kw["points"] = points
    seed = _positive(node, "seed", problems, integer=True, allow_zero=True)
    if seed is not None:
        kw["seed"] = seed
    for key in ("average_of", "oversample"):
        value = _positive(node, key, problems, integer=True)
        if value is not None:
            kw[key] = value
    patch = _positive(node, "patch_length", problems, allow_zero=True)
    if patch is not None and "length" in kw and patch >= kw["length"]:
        problems.append(node.problem(f"patch_length {patch:g} m is not shorter than the road "
                                     f"({kw['length']:g} m)", "give the tyre patch's length, "
                                     "about 0.2 m", key="patch_length"))
        patch = None
    if patch is not None:
        kw["patch_length"] = patch
    gauge = _positive(node, "gauge", problems)
    if gauge is not None:
        kw["gauge"] = gauge


def _parse_band(node: Node, problems: list[Problem], kw: dict[str, Any]) -> None:
    """The generated band ``[n_lo, n_hi]`` (cycle/m), if given."""
    band_node = node.get("band")
    if band_node is None:
        return
    v = band_node.value
    ok = (isinstance(v, list) and len(v) == 2
          and all(is_number(x) for x in v) and 0 < v[0] < v[1])
    if not ok:
        problems.append(node.problem(f"'band' must be [n_lo, n_hi] with 0 < n_lo < n_hi (cycle/m), got {v!r}",
                                     "write e.g. 'band: [0.011, 2.83]'", key="band"))
    else:
        kw["band"] = (float(v[0]), float(v[1]))


def _parse_tracks(node: Node, problems: list[Problem], kw: dict[str, Any]) -> None:
    """The ``tracks`` mode, and the gauge and coherence model that ``coherent`` needs."""
    tracks_node = node.get("tracks")
    if tracks_node is not None:
        if tracks_node.value not in TRACK_MODES:
            problems.append(node.problem(f"unknown tracks mode {tracks_node.value!r}",
                                         f"use one of {', '.join(TRACK_MODES)}", key="tracks"))
        else:
            kw["tracks"] = tracks_node.value
    coh_node = node.get("coherence")
    if kw.get("tracks") == "coherent":
        if "gauge" not in kw and node.get("gauge") is None:
            problems.append(node.problem("tracks: coherent needs the track 'gauge' B (m)",
                                         "add e.g. 'gauge: 1.8'", key="tracks"))
        if coh_node is None:
            problems.append(node.problem(
                "tracks: coherent needs a 'coherence' model with its parameters",
                "add e.g. 'coherence: {model: exponential, rho: 2.0}' or "
                "'coherence: {model: rational, nu: 0.5, p: 2}'", key="tracks"))
        else:
            coh = _parse_coherence(coh_node, problems)
            if coh is not None:
                kw["coherence"] = coh
    elif coh_node is not None:
        problems.append(node.problem("'coherence' is used only with 'tracks: coherent'",
                                     "remove it or set 'tracks: coherent'", key="coherence"))


def _check_band_fits_grid(node: Node, spec: RoughnessSpec, problems: list[Problem]) -> None:
    """Checks that need several keys together: the band within [1/length, Nyquist) and at
    least one grid frequency in it."""
    nyq = spec.points / (2.0 * spec.length)
    lo, hi = spec.generated_band()
    if spec.band is not None and hi >= nyq:
        problems.append(node.problem(
            f"band upper limit {hi} cycle/m is not below the Nyquist frequency "
            f"points/(2·length) = {nyq:g} cycle/m", "lower band[1] or give more 'points'",
            key="band"))
    if spec.band is not None and lo < 1.0 / spec.length:
        problems.append(node.problem(
            f"band lower limit {lo} cycle/m is below 1/length = {1 / spec.length:g} cycle/m, "
            "the lowest frequency the profile can hold", "raise band[0] or the 'length'",
            key="band"))
    if hi <= lo:
        problems.append(node.problem(
            f"the grid resolves no frequency in the band [{lo:g}, {hi:g}] cycle/m",
            "give more 'points' or a longer 'length'", key="points"))


def _parse_coherence(node: Node, problems: list[Problem]) -> Coherence | None:
    """The ``coherence:`` mapping of coherent tracks: a model and its parameters (> 0)."""
    if not node.is_map():
        problems.append(node.problem("'coherence' must be a mapping",
                                     "write e.g. 'coherence: {model: exponential, rho: 2.0}'"))
        return None
    model = node.get("model")
    if model is None or model.value not in COHERENCE_MODELS:
        problems.append(node.problem(f"unknown coherence model {None if model is None else model.value!r}",
                                     f"use 'model:' one of {', '.join(COHERENCE_MODELS)}", key="model"))
        return None
    needed = ("rho",) if model.value == "exponential" else ("nu", "p")
    values: dict[str, float] = {}
    unknown_keys(node, {"model", *needed}, problems, f"coherence model {model.value}")
    for key in needed:
        if node.get(key) is None:
            problems.append(node.problem(f"coherence model {model.value} needs '{key}'",
                                         f"add '{key}:' (a number > 0)"))
            continue
        value = _positive(node, key, problems)
        if value is not None:
            values[key] = value
    if len(values) != len(needed):
        return None
    return Coherence(model.value, **values)


def roughness_spec_from_dict(data: dict, name: str = "<roughness>") -> RoughnessSpec:
    """Validate a plain dict (e.g. built from command-line options) as a roughness block."""
    return parse_roughness(Node(name, data, "roughness", None))


# ---------------------------------------------------------------------------------------------
# Profile
# ---------------------------------------------------------------------------------------------

# Quintic Hermite basis on t ∈ [0, 1] for (f0, h·f0', h²·f0'', f1, h·f1', h²·f1''), as
# polynomial coefficients in t⁰..t⁵ (one row per basis function). Derived by solving the six
# end conditions; tests check the interpolant against the exact harmonic series.
_HERMITE5 = np.array([
    [1, 0, 0, -10, 15, -6],
    [0, 1, 0, -6, 8, -3],
    [0, 0, 0.5, -1.5, 1.5, -0.5],
    [0, 0, 0, 10, -15, 6],
    [0, 0, 0, -4, 7, -3],
    [0, 0, 0, 0.5, -1, 0.5],
], dtype=float)


def _hermite_basis(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Basis values and their first two t-derivatives at t, each shaped (6, len(t))."""
    powers = np.vstack([t**k for k in range(6)])                 # (6, n)
    d1 = np.vstack([k * t ** max(k - 1, 0) if k else 0 * t for k in range(6)])
    d2 = np.vstack([k * (k - 1) * t ** max(k - 2, 0) if k > 1 else 0 * t for k in range(6)])
    return _HERMITE5 @ powers, _HERMITE5 @ d1, _HERMITE5 @ d2


@njit(cache=True)
def _hermite5_eval(table, h, length, s, tix):  # pragma: no cover - compiled
    """Quintic Hermite interpolation of the (r, r', r'') table at s; returns r, dr, d2r and
    the index of the first s outside [0, length] (−1 if none; its values are left at 0).

    A compiled loop, range check included, because the runtime calls this every time step
    for ~50 contacts and a numpy expression of this many small operations costs ~0.3 ms.
    """
    n = s.shape[0]
    r = np.zeros(n)
    dr = np.zeros(n)
    d2r = np.zeros(n)
    bad = -1
    last = table.shape[1] - 2
    for i in range(n):
        if not (s[i] >= 0.0 and s[i] <= length):
            if bad < 0:
                bad = i
            continue
        x = s[i] / h
        j = min(int(x), last)
        t = x - j
        tr = tix[i]
        f0 = table[tr, j, 0]
        f1 = h * table[tr, j, 1]
        f2 = h * h * table[tr, j, 2]
        g0 = table[tr, j + 1, 0]
        g1 = h * table[tr, j + 1, 1]
        g2 = h * h * table[tr, j + 1, 2]
        t2 = t * t
        t3 = t2 * t
        t4 = t3 * t
        t5 = t4 * t
        r[i] = (f0 * (1 - 10 * t3 + 15 * t4 - 6 * t5) + f1 * (t - 6 * t3 + 8 * t4 - 3 * t5)
                + f2 * 0.5 * (t2 - 3 * t3 + 3 * t4 - t5) + g0 * (10 * t3 - 15 * t4 + 6 * t5)
                + g1 * (-4 * t3 + 7 * t4 - 3 * t5) + g2 * 0.5 * (t3 - 2 * t4 + t5))
        dr[i] = (f0 * (-30 * t2 + 60 * t3 - 30 * t4) + f1 * (1 - 18 * t2 + 32 * t3 - 15 * t4)
                 + f2 * 0.5 * (2 * t - 9 * t2 + 12 * t3 - 5 * t4) + g0 * (30 * t2 - 60 * t3 + 30 * t4)
                 + g1 * (-12 * t2 + 28 * t3 - 15 * t4) + g2 * 0.5 * (3 * t2 - 8 * t3 + 5 * t4)) / h
        d2r[i] = (f0 * (-60 * t + 180 * t2 - 120 * t3) + f1 * (-36 * t + 96 * t2 - 60 * t3)
                  + f2 * 0.5 * (2 - 18 * t + 36 * t2 - 20 * t3) + g0 * (60 * t - 180 * t2 + 120 * t3)
                  + g1 * (-24 * t + 84 * t2 - 60 * t3) + g2 * 0.5 * (6 * t - 24 * t2 + 20 * t3)) / (h * h)
    return r, dr, d2r, bad


def harmonic_errors(omega: np.ndarray, h: float, samples: int = 65
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Max over an interval of the quintic Hermite interpolation error of (r, r', r'') for the
    unit harmonic exp(iωs) at grid spacing h, one value per ω (the max taken on ``samples``
    points of t): the interpolant is exact up to these for a harmonic of amplitude 1."""
    t = np.linspace(0.0, 1.0, samples)
    B, D, E = _hermite_basis(t)                            # (6, T)
    wh = np.asarray(omega, dtype=float) * h                # (K,)
    iwh = 1j * wh[:, None]
    ex = np.exp(iwh * t[None, :])                          # exact harmonic at t (K, T)
    e1 = np.exp(iwh)
    data = [np.ones_like(wh) + 0j, 1j * wh, -(wh**2) + 0j, e1[:, 0], 1j * wh * e1[:, 0],
            -(wh**2) * e1[:, 0]]
    p0 = sum(np.outer(data[i], B[i]) for i in range(6))
    p1 = sum(np.outer(data[i], D[i]) for i in range(6))
    p2 = sum(np.outer(data[i], E[i]) for i in range(6))
    err0 = np.abs(p0 - ex).max(axis=1)
    err1 = np.abs(p1 - iwh * ex).max(axis=1) / h
    err2 = np.abs(p2 - (iwh**2) * ex).max(axis=1) / h**2
    return err0, err1, err2


@dataclass
class RoughnessProfile:
    """A generated roughness profile over [0, length] for the left and right tracks.

    ``freqs`` (K,) are the generated frequencies φ_k (cycle/m) and ``coeffs`` (2, K) the complex
    amplitudes c_k (left, right) with r(s) = Re Σ_k c_k exp(2πiφ_k s); the profile is periodic
    with period ``length``. ``table`` (2, n+1, 3) holds exact r, r', r'' on the refined grid of
    spacing ``h``. ``target_psd(n)`` is the PSD the profile was generated for (after the tyre
    filter and the averaging of ``average_of`` realisations).
    """

    spec: RoughnessSpec
    freqs: np.ndarray
    coeffs: np.ndarray
    h: float
    table: np.ndarray = field(repr=False)
    #: the events, measured part and window of a composed block (:class:`Composition`)
    parts: Any = field(default=None, repr=False)
    #: the length it covers when shorter than the table (a measured file ends earlier)
    extent: float | None = None

    @property
    def length(self) -> float:
        """Length of the profile (m); evaluation is allowed on [0, length]."""
        return self.spec.length if self.extent is None else self.extent

    @property
    def smooth(self) -> bool:
        """True for the smooth road (r ≡ 0)."""
        return self.spec.psd == "smooth" and self.parts is None

    @property
    def measured(self):
        """The measured part (:class:`vbgen.road.profiles.MeasuredProfile`), or None."""
        return self.spec.measured

    # -- evaluation ---------------------------------------------------------------------------
    def evaluate(self, s: np.ndarray | float, track: str | Sequence[str] | np.ndarray = "left"
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """r, ∂r/∂s, ∂²r/∂s² at positions s (m) along a track.

        ``track`` is ``"left"``/``"right"``, or one entry per position (strings, or 0 = left,
        1 = right). A position outside [0, length] raises :class:`~vbgen.errors.SimulationError`
        (the profile is too short for the run).
        """
        s = np.asarray(s, dtype=np.float64)
        if s.ndim != 1:
            s = np.atleast_1d(s).reshape(-1)
        if isinstance(track, str):
            if track not in _TRACK_INDEX:
                raise ValueError(f"track must be 'left' or 'right', got {track!r}")
            tix = np.full(s.shape, _TRACK_INDEX[track], dtype=np.int64)
        elif isinstance(track, np.ndarray) and track.dtype == np.int64:
            tix = track
        else:
            tix = np.asarray([_TRACK_INDEX[t] if isinstance(t, str) else int(t) for t in track],
                             dtype=np.int64)
        if tix.shape != s.shape:
            raise ValueError(f"track has {tix.size} entries for {s.size} positions")
        if self.smooth:
            self._check_range(s)
            z = np.zeros_like(s)
            return z, z.copy(), z.copy()
        r, dr, d2r, bad = _hermite5_eval(self.table, self.h, self.length, s, tix)
        if bad >= 0:
            self._check_range(s)
        return r, dr, d2r

    def check_covers(self, length: float, what: str = "the run") -> None:
        """Raise :class:`InputError` (at the block's ``length`` key) unless the profile covers
        [0, length], e.g. a lane's approach + bridge + exit."""
        if self.smooth or length <= self.length:
            return
        m = self.spec.measured
        if m is not None and m.end <= self.spec.length:
            file, line, key = m.where
            raise InputError(Problem(
                file, line, key, f"the measured profile ends at lane station {m.end:g} m "
                f"(its last line, less half the tyre patch) but {what} needs {length:g} m",
                "give a longer measured profile, or end the run earlier"))
        file, line, key = self.spec.where or ("<roughness>", None, "roughness.length")
        raise InputError(Problem(
            file, line, key,
            f"the roughness profile is {self.length:g} m long but {what} needs {length:g} m",
            f"set length ≥ {math.ceil(length)} (and scale 'points' to keep the spacing)"))

    def _check_range(self, s: np.ndarray) -> None:
        if s.size and not (np.all(s >= 0.0) and np.all(s <= self.length)):
            bad = s[~((s >= 0) & (s <= self.length))]
            raise SimulationError(
                f"roughness requested at s = {bad[0]:g} m, outside the profile [0, {self.length:g}] m. "
                "Fix: make 'roughness.length' cover approach + bridge + exit of every lane")

    def exact(self, s: np.ndarray | float, track: str = "left"
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """r, r', r'' by direct summation of the harmonic series (slow; for checks)."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        if self.smooth:
            z = np.zeros_like(s)
            return z, z.copy(), z.copy()
        if self.parts is not None:
            return self.parts.exact(self, s, _TRACK_INDEX[track])
        return self.random_exact(s, track)

    def random_exact(self, s: np.ndarray, track: str = "left"
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """r, r', r'' of the random part alone (no window), by direct summation."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        if self.freqs.size == 0:
            z = np.zeros_like(s)
            return z, z.copy(), z.copy()
        c = self.coeffs[_TRACK_INDEX[track]]
        iw = 2j * np.pi * self.freqs
        out = []
        for order in range(3):
            total = np.zeros(s.shape)
            for chunk in range(0, s.size, 64):
                ss = s[chunk:chunk + 64]
                e = np.exp(np.outer(ss, iw))
                total[chunk:chunk + 64] = (e @ (c * iw**order)).real
            out.append(total)
        return out[0], out[1], out[2]

    def error_bound(self, samples: int = 65) -> tuple[float, float, float]:
        """Strict bound of the interpolation error of (r, r', r'') over the whole profile.

        The interpolant is linear in the data, so its error is the sum over harmonics of the
        error for exp(iωs), whose magnitude depends only on ωh and t; bound = Σ_k |c_k|·
        max_t |E_j(ω_k h, t)| (triangle inequality), the max taken on ``samples`` points of t.
        """
        if self.smooth:
            return 0.0, 0.0, 0.0
        if self.parts is not None:
            return self.parts.error_bound(self, samples)
        return self.random_error_bound(samples)

    def random_error_bound(self, samples: int = 65) -> tuple[float, float, float]:
        """The bound of :meth:`error_bound` for the random part alone (0 without one)."""
        if self.freqs.size == 0:
            return 0.0, 0.0, 0.0
        err0, err1, err2 = harmonic_errors(2.0 * np.pi * self.freqs, self.h, samples)
        amp = np.abs(self.coeffs).max(axis=0)
        return float(amp @ err0), float(amp @ err1), float(amp @ err2)

    # -- grid and spectra ---------------------------------------------------------------------
    def grid(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(s, left, right) on the generation grid of ``points`` samples (s = 0 … length − Δs);
        for a composed block, on every table node within [0, length]."""
        if self.parts is not None:
            n = int(math.floor(self.length / self.h + 1e-9)) + 1
            return np.arange(n) * self.h, self.table[0, :n, 0].copy(), self.table[1, :n, 0].copy()
        n = self.spec.points
        step = self.spec.oversample
        s = np.arange(n) * (self.length / n)
        if self.smooth:
            return s, np.zeros(n), np.zeros(n)
        return s, self.table[0, :-1:step, 0].copy(), self.table[1, :-1:step, 0].copy()

    def target_psd(self, n: np.ndarray) -> np.ndarray:
        """PSD (m³/cycle) this profile follows: S(n)·sinc²(n·ℓ)/average_of within the band,
        0 outside (ℓ the tyre-patch length)."""
        n = np.asarray(n, dtype=float)
        lo, hi = self.spec.generated_band()
        filt = np.sinc(n * self.spec.patch_length) ** 2
        inside = (n >= lo) & (n <= hi)
        return np.where(inside, self.spec.psd_value(n) * filt / self.spec.average_of, 0.0)

    def variance(self) -> float:
        """Variance of the profile: Σ_k |c_k|²/2 (Parseval) for the left track."""
        return float(0.5 * np.sum(np.abs(self.coeffs[0]) ** 2))


def build_profile(spec: RoughnessSpec, deck: tuple[float, float] | None = None
                  ) -> RoughnessProfile:
    """Generate the profile of a :class:`RoughnessSpec` (eq. 6, seeded and reproducible).

    A block with events, a measured file or ``limit_to`` is composed on a finer table
    (:func:`build_composed`; ``deck`` = the lane stations of the bridge start and end, for
    ``from_bridge_end`` and ``limit_to``); any other block takes the random path below,
    unchanged.
    """
    if spec.composed:
        return build_composed(spec, deck)
    return _build_random(spec)


def _build_random(spec: RoughnessSpec) -> RoughnessProfile:
    """The random profile of eq. (6).

    Phases are drawn from ``numpy.random.Generator`` streams spawned from ``spec.seed``: one for
    the left track and one for the independent part of the right track, so the left track does
    not depend on the ``tracks`` mode. With ``average_of`` = m, the profile is the mean of m
    independent realisations (the paper's Figure 4 uses m = 5); its variance and PSD are 1/m of
    one realisation's.
    """
    n = spec.points
    m = spec.oversample
    h = spec.length / (n * m)
    if spec.psd == "smooth":
        return RoughnessProfile(spec, np.zeros(0), np.zeros((2, 0), complex), h,
                                np.zeros((2, n * m + 1, 3)))
    lo, hi = spec.generated_band()
    k_all = np.arange(1, n // 2)                  # the Nyquist bin is left out (no phase there)
    phi_all = k_all / spec.length
    keep = (phi_all >= lo) & (phi_all <= hi)
    k = k_all[keep]
    phi = phi_all[keep]
    dphi = 1.0 / spec.length
    amp = np.sqrt(2.0 * spec.psd_value(phi) * dphi)             # eq. (6)
    amp = amp * np.sinc(phi * spec.patch_length)                # moving average over the patch

    left_ss, right_ss = np.random.SeedSequence(spec.seed).spawn(2)
    rng_left = np.random.default_rng(left_ss)
    rng_right = np.random.default_rng(right_ss)
    cl = np.zeros(phi.size, complex)
    cr = np.zeros(phi.size, complex)
    for _ in range(spec.average_of):
        zl = np.exp(1j * rng_left.uniform(0.0, 2.0 * np.pi, phi.size))
        zi = np.exp(1j * rng_right.uniform(0.0, 2.0 * np.pi, phi.size))
        if spec.tracks == "identical":
            zr = zl
        elif spec.tracks == "independent":
            zr = zi
        else:
            g = spec.coherence(phi, spec.gauge)
            zr = g * zl + np.sqrt(1.0 - g * g) * zi
        cl += amp * zl
        cr += amp * zr
    coeffs = np.vstack([cl, cr]) / spec.average_of

    # Exact r, r', r'' on the refined grid by inverse FFT of the zero-padded spectrum.
    nf = n * m
    table = np.empty((2, nf + 1, 3))
    iw = 2j * np.pi * phi
    for track in range(2):
        for order in range(3):
            spectrum = np.zeros(nf // 2 + 1, complex)
            # irfft(X)[j] = (1/nf)(X0 + 2 Re Σ X_k e^{2πi kj/nf}) → X_k = nf·c_k/2
            spectrum[k] = 0.5 * nf * coeffs[track] * iw**order
            values = np.fft.irfft(spectrum, nf)
            table[track, :nf, order] = values
            table[track, nf, order] = values[0]         # periodic: r(L) = r(0)
    return RoughnessProfile(spec, phi, coeffs, h, table)


def smooth_profile(length: float = math.inf) -> RoughnessProfile:
    """A smooth road (r ≡ 0) over [0, length]."""
    spec = RoughnessSpec(psd="smooth", length=length, points=16, oversample=1)
    return RoughnessProfile(spec, np.zeros(0), np.zeros((2, 0), complex), 1.0, np.zeros((2, 2, 3)))


def with_length(spec: RoughnessSpec, length: float, points: int | None = None) -> RoughnessSpec:
    """A copy of ``spec`` with another length (and number of points)."""
    return replace(spec, length=float(length), points=int(points or spec.points))


# ---------------------------------------------------------------------------------------------
# Composed profiles: random part + measured file + events (docs/roughness.md, "Road profiles")
# ---------------------------------------------------------------------------------------------

#: Table nodes per shortest length of an event (its transition, a cosine bump's length, a
#: sine's wavelength) or of the ``limit_to`` window: sets the table spacing of a composed
#: profile; docs/roughness.md gives the interpolation error this leaves.
NODES_PER_SCALE = 32

#: Table nodes per data interval of a measured file.
NODES_PER_SAMPLE = 4

#: Points per table interval on which the error of an event or a window edge is measured, and
#: the margin put on that measured max for the points between them (a kink of r‴ inside an
#: interval puts the max between two points; 257 points leave it within a few per cent).
EVENT_SAMPLES = 257
ERROR_MARGIN = 1.1


def build_composed(spec: RoughnessSpec, deck: tuple[float, float] | None = None
                   ) -> RoughnessProfile:
    """The profile of a block with events, a measured file or ``limit_to``.

    r, r', r'' of every part are exact at the table nodes (the random part by FFT as in
    :func:`build_profile`, on a grid refined by an integer factor so its coefficients are the
    same; the window, the measured spline and the events by their closed forms); between nodes
    the quintic Hermite interpolant is used, as for a random profile, so the compiled contact
    kinematics are unchanged. The table spacing is at most 1/:data:`NODES_PER_SCALE` of the
    shortest event length; :meth:`RoughnessProfile.error_bound` gives the error between nodes.
    """
    from . import profiles
    placed = tuple((ev, ev.station(deck)) for ev in spec.events)
    if spec.limit_to != "everywhere" and deck is None:
        file, line, _ = spec.where or ("<roughness>", None, "")
        raise InputError(Problem(file, line, "roughness.limit_to",
                                 f"limit_to: {spec.limit_to} needs a bridge, and there is none here",
                                 "remove limit_to, or give the deck's stations "
                                 "(vbgen roughness --deck START END)"))
    a_window = spec.transition or spec.patch_length or profiles.DEFAULT_TRANSITION
    scales = [ev.scale() for ev in spec.events]
    if spec.limit_to != "everywhere":
        scales.append(a_window)
    h_target = min(scales) / NODES_PER_SCALE if scales else math.inf
    m = spec.measured
    if m is not None:
        h_target = min(h_target, m.spacing / NODES_PER_SAMPLE)
    random = spec.psd != "smooth"
    length = spec.length if random or m is None else m.end
    if random:
        h0 = spec.length / (spec.points * spec.oversample)
        q = max(1, math.ceil(h0 / h_target - 1e-9))
        _check_nodes(spec, spec.points * spec.oversample * q)
        base = _build_random(replace(spec, oversample=spec.oversample * q, events=(),
                                     measured=None, limit_to="everywhere"))
        freqs, coeffs, h, table = base.freqs, base.coeffs, base.h, base.table
    else:
        nodes = max(16, math.ceil(length / h_target - 1e-9))
        _check_nodes(spec, nodes)
        h = length / nodes
        freqs, coeffs, table = np.zeros(0), np.zeros((2, 0), complex), np.zeros((2, nodes + 1, 3))
    # the window's error is measured against the random part's own interpolant (whose error
    # is the strict random bound), so that part of the table is kept when there is a window
    keep = table.copy() if random and spec.limit_to != "everywhere" else None
    parts = Composition(placed, m, spec.limit_to, deck, a_window, random, keep)
    parts.apply(table, np.arange(table.shape[1]) * h)
    extent = min(length, m.end) if m is not None else None
    return RoughnessProfile(spec, freqs, coeffs, h, table, parts=parts, extent=extent)


def _check_nodes(spec: RoughnessSpec, nodes: int) -> None:
    """The refined table of a composed profile within :mod:`vbgen.limits`."""
    from .. import limits
    file, line, key = spec.where or ("<roughness>", None, "roughness")
    problem = limits.exceeded("points", nodes, file=file, line=line, key=key,
                              what=f"a table of {nodes} nodes, fine enough for the events")
    if problem is not None:
        raise InputError(problem)


@dataclass(frozen=True)
class Composition:
    """The deterministic parts of a composed profile and how they add up, track by track:
    r = W·(r_random + r_measured) + Σ events, W the ``limit_to`` window (1 for everywhere)."""

    events: tuple            # ((Event, station), ...)
    measured: Any
    limit_to: str
    deck: tuple | None
    transition: float        # of the window
    random: bool
    random_table: Any = field(default=None, repr=False, compare=False)

    def _window(self, s: np.ndarray):
        from .profiles import deck_window
        return deck_window(s, self.deck, self.transition, self.limit_to)

    def _events(self, s: np.ndarray, track: int) -> list[np.ndarray]:
        total = [np.zeros_like(s) for _ in range(3)]
        for ev, x0 in self.events:
            if ev.tracks in ("both", ("left", "right")[track]):
                for acc, v in zip(total, ev.evaluate(s, x0)):
                    acc += v
        return total

    def apply(self, table: np.ndarray, s: np.ndarray) -> None:
        """Add the parts to ``table`` (2, n, 3), which holds the random part (or zeros)."""
        from .profiles import _product
        w = self._window(s)
        for track in range(2):
            rough = [table[track, :, k].copy() for k in range(3)]
            if self.measured is not None:
                rough = [a + b for a, b in zip(rough, self.measured.evaluate(s, track))]
            if self.limit_to != "everywhere":
                rough = list(_product(rough, w))
            for k, ev in enumerate(self._events(s, track)):
                table[track, :, k] = rough[k] + ev

    def exact(self, profile: RoughnessProfile, s: np.ndarray, track: int
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """r, r', r'' by the closed forms (and the random part's direct sum): for checks."""
        from .profiles import _product
        rough = list(profile.random_exact(s, ("left", "right")[track]))
        if self.measured is not None:
            rough = [a + b for a, b in zip(rough, self.measured.evaluate(s, track))]
        if self.limit_to != "everywhere":
            rough = list(_product(rough, self._window(s)))
        ev = self._events(s, track)
        return rough[0] + ev[0], rough[1] + ev[1], rough[2] + ev[2]

    def error_bound(self, profile: RoughnessProfile, samples: int = 65
                    ) -> tuple[float, float, float]:
        """Bound of the interpolation error of (r, r', r''): the random part's strict bound
        plus, part by part (the interpolant is linear in the data), the error of each event,
        of the measured part and of the windowed random part near the window's edges (against
        the window times the random part's interpolant, whose own error is the random
        bound), each the
        max over the points of every table interval where the part varies (:data:`EVENT_SAMPLES`
        points for events and window edges, ``samples`` for a measured part) times
        :data:`ERROR_MARGIN`; a whole-road sine by :func:`harmonic_errors`. Only the
        random part's share is strict; the rest is a measured max with a margin."""
        total = np.array(profile.random_error_bound(samples))
        h, length = profile.h, profile.length
        for ev, x0 in self.events:
            if ev.kind == "sine" and ev.p("length") is None:
                w = 2.0 * math.pi / ev.p("wavelength")
                total += ERROR_MARGIN * ev.p("amplitude") * np.array(
                    [e[0] for e in harmonic_errors(np.array([w]), h, EVENT_SAMPLES)])
                continue
            lo, hi = ev.extent(x0, length)
            total += _sampled_error(lambda s, e=ev, x=x0: e.evaluate(s, x), lo, hi, h, length,
                                    EVENT_SAMPLES)
        for track in range(2):
            if self.measured is not None:
                def part(s, tr=track):
                    vals = self.measured.evaluate(s, tr)
                    if self.limit_to == "everywhere":
                        return vals
                    from .profiles import _product
                    return _product(vals, self._window(s))
                total += _sampled_error(part, 0.0, length, h, length, samples)
            if self.random and self.limit_to != "everywhere":
                from .profiles import _product

                table = self.random_table
                top = (table.shape[1] - 1) * h

                def windowed(s, tr=track):
                    tix = np.full(s.shape, tr, dtype=np.int64)
                    rand = _hermite5_eval(table, h, top, np.clip(s, 0.0, top), tix)[:3]
                    return _product(rand, self._window(s))
                for end in self.deck:
                    total += _sampled_error(windowed, end - self.transition / 2,
                                            end + self.transition / 2, h, length, 129)
        return float(total[0]), float(total[1]), float(total[2])


def _sampled_error(f, lo: float, hi: float, h: float, length: float, samples: int) -> np.ndarray:
    """Max |interpolant − f| of (r, r', r'') over the table intervals meeting [lo, hi], on
    ``samples`` points of each interval; f(s) → (r, r', r'') is evaluated at the nodes too."""
    n_all = int(math.floor(length / h + 1e-9))
    j0 = max(int(math.floor(max(lo, 0.0) / h)) - 1, 0)
    j1 = min(int(math.ceil(min(hi, length) / h)) + 1, n_all)
    if j1 <= j0:
        return np.zeros(3)
    worst = np.zeros(3)
    t = np.linspace(0.0, 1.0, samples)
    chunk = max(1, 65536 // samples)
    for a in range(j0, j1, chunk):
        b = min(a + chunk, j1)
        nodes = np.arange(a, b + 1) * h
        local = np.empty((1, b - a + 1, 3))
        for k, v in enumerate(f(nodes)):
            local[0, :, k] = v
        s = ((np.arange(a, b)[:, None] + t[None, :]) * h).reshape(-1)
        x = s - a * h
        got = _hermite5_eval(local, h, (b - a) * h, np.clip(x, 0.0, (b - a) * h),
                             np.zeros(x.size, np.int64))
        for k, v in enumerate(f(s)):
            worst[k] = max(worst[k], float(np.max(np.abs(got[k] - v))))
    return ERROR_MARGIN * worst
