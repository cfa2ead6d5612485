"""Ride comfort after ISO 2631-1:1997: frequency weightings Wk and Wd, weighted RMS, VDV, MTVV.

The weightings are the standard's analog filter definition (its Annex A, parameters of its
Table 3): a product of four transfer functions in s = j·2πf,

    band limiting  H_h(s) = s² / (s² + ω1·s/Q1 + ω1²)            (high pass, f1, Q1 = 1/√2)
                   H_l(s) = ω2² / (s² + ω2·s/Q2 + ω2²)           (low pass,  f2, Q2 = 1/√2)
    a–v transition H_t(s) = (1 + s/ω3) / (1 + s/(Q4·ω4) + s²/ω4²)
    upward step    H_s(s) = (s² + ω5·s/Q5 + ω5²) / (s² + ω6·s/Q6 + ω6²)

with ωi = 2π·fi; Wd has no upward step (f5 = f6 = ∞, H_s = 1). The weighted acceleration
a_w(t) of a sampled a(t) is computed one of two ways:

* ``method="fft"`` (default): the record is zero-padded until the filter's impulse response has
  decayed to 1e-15, transformed, multiplied by the exact analog H(j·2πf) at every bin and
  transformed back. Magnitude and phase are exact at every frequency up to Nyquist; what is
  lost is only what no method can recover, the signal's content above Nyquist.
* ``method="bilinear"``: each second-order section is mapped to z by the bilinear transform
  with its own corner frequencies pre-warped (scipy.signal.bilinear), then run as a causal
  IIR filter (scipy.signal.sosfilt). Every corner frequency lands exactly, but frequency warping
  between and above them grows towards Nyquist. Largest magnitude error over the band
  0.1–80 Hz: 2.7 dB at fs = 250 Hz, 0.52 dB at 500 Hz, 0.13 dB at 1 kHz, 0.03 dB at 2 kHz
  (Wk and Wd alike; below 0.2 dB up to fs/20 at any fs ≥ 250 Hz, 0.2–0.9 dB up to fs/10).
  docs/comfort.md has the table; :func:`bilinear_error_db` computes it for any fs. It needs
  fs > 2·f2 = 200 Hz.

From a_w the metrics of ISO 2631-1 clause 6 follow: the weighted RMS (eq. 1), the running RMS
with integration time τ (eq. 2 linear, or eq. 3 exponential), MTVV = max of the running RMS with
τ = 1 s (eq. 4), VDV = (∫a_w⁴ dt)^¼ (eq. 5), the crest factor max|a_w| / a_w,rms, and the two
ratios of clause 6.3.3 that tell whether the basic method suffices (MTVV/a_w > 1.5 or
VDV/(a_w·T^¼) > 1.75 call for the additional methods).

:func:`body_point_acceleration` builds the acceleration of any point on a vehicle body from a
run's dataset (variables in docs/architecture.md). The point is given in the vehicle frame
(``at``, like every ``at`` of a vehicle file; the body's CG comes from the dataset) or by its
offset from the body's CG (``offset_from_cg``); with r = at − cg the small-rotation kinematics
of docs/conventions.md give a = ü + θ̈ × r, e.g. vertical a_z = z̈ + y·roll̈ − x·pitcḧ.

The ``comfort:`` points of a sweep file and of a scenario are read by :func:`parse_comfort`;
a scenario's are resolved on its vehicles by :func:`resolve_comfort` and evaluated after every
run of vbgen.simulate by :func:`comfort_outputs` (summary and dataset, docs/comfort.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import Problem
from ..validate import unknown_keys, vector
from ..yamlio import Node

from .netcdf import dof_table

#: ISO 2631-1:1997 Table 3 parameters (Hz) of the principal weightings used here: Wk for
#: vertical (z) seat acceleration, Wd for horizontal (x, y). f5 = f6 = None: no upward step.
WEIGHTINGS: dict[str, dict[str, float | None]] = {
    "Wk": {"f1": 0.4, "f2": 100.0, "f3": 12.5, "f4": 12.5, "Q4": 0.63,
           "f5": 2.37, "Q5": 0.91, "f6": 3.35, "Q6": 0.91},
    "Wd": {"f1": 0.4, "f2": 100.0, "f3": 2.0, "f4": 2.0, "Q4": 0.63,
           "f5": None, "Q5": None, "f6": None, "Q6": None},
}
#: Q of both band-limiting (Butterworth) sections.
Q_BAND = 1.0 / math.sqrt(2.0)

#: Which weighting applies to an acceleration along each vehicle-frame axis (ISO 2631-1 Table 1,
#: seated person, comfort): z vertical → Wk, x and y horizontal → Wd.
AXIS_WEIGHTING = {"z": "Wk", "x": "Wd", "y": "Wd"}


def _params(weighting: str) -> dict[str, float | None]:
    try:
        return WEIGHTINGS[weighting]
    except KeyError:
        raise ValueError(f"unknown weighting {weighting!r}; use one of {sorted(WEIGHTINGS)}") from None


def _sections(weighting: str) -> list[tuple[str, np.ndarray, np.ndarray, tuple[float, ...]]]:
    """Analog sections (name, b, a in descending powers of s, corner frequencies in Hz)."""
    p = _params(weighting)
    w = lambda f: 2.0 * math.pi * f  # noqa: E731 - a short local helper
    w1, w2, w3, w4 = w(p["f1"]), w(p["f2"]), w(p["f3"]), w(p["f4"])
    sections = [
        ("high-pass", np.array([1.0, 0.0, 0.0]), np.array([1.0, w1 / Q_BAND, w1 * w1]), (p["f1"],)),
        ("low-pass", np.array([w2 * w2]), np.array([1.0, w2 / Q_BAND, w2 * w2]), (p["f2"],)),
        ("a-v transition", np.array([1.0 / w3, 1.0]),
         np.array([1.0 / (w4 * w4), 1.0 / (p["Q4"] * w4), 1.0]), (p["f3"], p["f4"])),
    ]
    if p["f5"] is not None:
        w5, w6 = w(p["f5"]), w(p["f6"])
        sections.append(("upward step", np.array([1.0, w5 / p["Q5"], w5 * w5]),
                         np.array([1.0, w6 / p["Q6"], w6 * w6]), (p["f5"], p["f6"])))
    return sections


def weighting_response(f: Any, weighting: str = "Wk") -> np.ndarray:
    """Complex analog frequency response H(j·2πf) of an ISO 2631-1 weighting at f (Hz)."""
    s = 2j * math.pi * np.asarray(f, dtype=float)
    h = np.ones_like(s)
    for _, b, a, _ in _sections(weighting):
        h = h * np.polyval(b, s) / np.polyval(a, s)
    return h


def _slowest_decay_rate(weighting: str) -> float:
    """Smallest |Re| of the analog poles (1/s): how slowly the impulse response dies out."""
    rates = [np.min(np.abs(np.roots(a).real)) for _, _, a, _ in _sections(weighting)]
    return float(min(rates))


def _prewarp(f: float, fs: float) -> float:
    """Analog corner (rad/s) that the bilinear transform at fs maps onto f exactly."""
    return 2.0 * fs * math.tan(math.pi * f / fs)


def weighting_sos(weighting: str, fs: float) -> np.ndarray:
    """Digital second-order sections of a weighting at sample rate fs (Hz).

    Bilinear transform of each analog section with its own corner frequencies pre-warped, so
    each corner maps exactly. Needs fs > 2·f2 (the 100 Hz band limit must lie below Nyquist).
    """
    from scipy import signal

    p = _params(weighting)
    if not fs > 2.0 * p["f2"]:
        raise ValueError(f"the bilinear {weighting} filter needs a sample rate above "
                         f"{2 * p['f2']:g} Hz (got {fs:g} Hz); use method='fft'")
    rows = []
    pw = {name: _prewarp(p[name], fs) for name in ("f1", "f2", "f3", "f4", "f5", "f6")
          if p[name] is not None}
    w1, w2, w3, w4 = pw["f1"], pw["f2"], pw["f3"], pw["f4"]
    analog = [
        (np.array([1.0, 0.0, 0.0]), np.array([1.0, w1 / Q_BAND, w1 * w1])),
        (np.array([w2 * w2]), np.array([1.0, w2 / Q_BAND, w2 * w2])),
        (np.array([1.0 / w3, 1.0]), np.array([1.0 / (w4 * w4), 1.0 / (p["Q4"] * w4), 1.0])),
    ]
    if p["f5"] is not None:
        w5, w6 = pw["f5"], pw["f6"]
        analog.append((np.array([1.0, w5 / p["Q5"], w5 * w5]),
                       np.array([1.0, w6 / p["Q6"], w6 * w6])))
    for b, a in analog:
        bz, az = signal.bilinear(b, a, fs=fs)
        bz = np.concatenate([np.zeros(3 - len(bz)), bz]) if len(bz) < 3 else bz
        az = np.concatenate([np.zeros(3 - len(az)), az]) if len(az) < 3 else az
        rows.append(np.concatenate([bz / az[0], az / az[0]]))
    return np.array(rows)


def bilinear_error_db(f: Any, weighting: str, fs: float) -> np.ndarray:
    """Magnitude error (dB) of the bilinear filter against the analog weighting at f (Hz)."""
    from scipy import signal

    f = np.asarray(f, dtype=float)
    _, hd = signal.sosfreqz(weighting_sos(weighting, fs), worN=f, fs=fs)
    return 20.0 * np.log10(np.abs(hd) / np.abs(weighting_response(f, weighting)))


def weight(a: Any, fs: float, weighting: str = "Wk", method: str = "fft") -> np.ndarray:
    """The frequency-weighted acceleration a_w(t) of a(t) sampled at fs (Hz).

    The filter starts at rest: a(t) is taken as zero before the first sample (a vehicle that
    starts at static equilibrium starts with zero acceleration, so this is the natural reading).
    """
    x = np.asarray(a, dtype=float)
    if x.ndim != 1:
        raise ValueError("a must be a one-dimensional time history")
    if not (fs > 0 and math.isfinite(fs)):
        raise ValueError(f"sample rate must be positive and finite (got {fs!r})")
    if method == "bilinear":
        from scipy import signal

        return signal.sosfilt(weighting_sos(weighting, fs), x)
    if method != "fft":
        raise ValueError(f"unknown method {method!r}; use 'fft' or 'bilinear'")
    from scipy import fft as sfft

    # Zero padding long enough that the impulse response (slowest pole decays as e^(-σt))
    # falls below 1e-15 of its start before it wraps around: ln(1e15) ≈ 34.5.
    pad = int(math.ceil(34.6 / _slowest_decay_rate(weighting) * fs))
    n = sfft.next_fast_len(len(x) + pad, real=True)
    spectrum = sfft.rfft(x, n)
    spectrum *= weighting_response(sfft.rfftfreq(n, 1.0 / fs), weighting)
    return sfft.irfft(spectrum, n)[: len(x)]


def running_rms(x: Any, fs: float, tau: float = 1.0, mode: str = "linear") -> np.ndarray:
    """Running RMS of x (already weighted) with integration time tau (s), at every sample.

    ``mode="linear"`` is ISO 2631-1 eq. (2): the RMS over the preceding tau (the signal is zero
    before its first sample, so early values are ∫₀ᵗ x² dt / tau). ``mode="exponential"`` is
    eq. (3), exact for x² constant over each sample interval.
    """
    x2 = np.asarray(x, dtype=float) ** 2
    dt = 1.0 / fs
    if mode == "linear":
        m = max(1, int(round(tau * fs)))
        c = np.concatenate([[0.0], np.cumsum(x2)])
        i = np.arange(1, len(x2) + 1)
        window = c[i] - c[np.maximum(i - m, 0)]
        return np.sqrt(np.maximum(window, 0.0) / m)
    if mode == "exponential":
        from scipy import signal

        decay = math.exp(-dt / tau)
        return np.sqrt(np.maximum(signal.lfilter([1.0 - decay], [1.0, -decay], x2), 0.0))
    raise ValueError(f"unknown running-RMS mode {mode!r}; use 'linear' or 'exponential'")


def vdv(x: Any, fs: float) -> float:
    """Fourth-power vibration dose value (m/s^1.75) of a weighted x: (∫x⁴ dt)^(1/4), eq. (5)."""
    x = np.asarray(x, dtype=float)
    return float((np.sum(x ** 4) / fs) ** 0.25)


@dataclass(frozen=True)
class ComfortMetrics:
    """ISO 2631-1 metrics of one weighted acceleration history.

    rms (m/s²) weighted RMS over the record, eq. (1); vdv (m/s^1.75), eq. (5); mtvv (m/s²) the
    largest running RMS with τ = 1 s (linear), eq. (4); peak = max |a_w| (m/s²);
    crest_factor = peak / rms; mtvv_ratio = mtvv / rms and vdv_ratio = vdv / (rms·T^¼), the
    clause 6.3.3 indicators (> 1.5 and > 1.75: use the additional methods); duration T (s).
    """

    weighting: str
    fs: float
    duration: float
    rms: float
    vdv: float
    mtvv: float
    peak: float
    crest_factor: float
    mtvv_ratio: float
    vdv_ratio: float

    def as_dict(self) -> dict[str, float | str]:
        """Plain dict (JSON-able)."""
        return dict(self.__dict__)


def comfort_metrics(a: Any, fs: float, weighting: str = "Wk", *, method: str = "fft",
                    tau: float = 1.0, k: float = 1.0) -> ComfortMetrics:
    """Weighted RMS, VDV, MTVV and crest factor of an acceleration a(t) (m/s²) sampled at fs.

    ``k`` is the multiplying factor of ISO 2631-1 clause 8/9 (1 for the seat surface in
    comfort assessments), applied to the weighted signal; ``tau`` the running-RMS time of MTVV.
    """
    aw = k * weight(a, fs, weighting, method)
    n = len(aw)
    if n == 0:
        raise ValueError("empty acceleration history")
    duration = n / fs
    rms = float(np.sqrt(np.mean(aw ** 2)))
    value = vdv(aw, fs)
    mtvv = float(np.max(running_rms(aw, fs, tau)))
    peak = float(np.max(np.abs(aw)))
    ratio = lambda num, den: float(num / den) if den > 0 else float("nan")  # noqa: E731
    return ComfortMetrics(weighting=weighting, fs=float(fs), duration=duration, rms=rms,
                          vdv=value, mtvv=mtvv, peak=peak, crest_factor=ratio(peak, rms),
                          mtvv_ratio=ratio(mtvv, rms),
                          vdv_ratio=ratio(value, rms * duration ** 0.25))


# -- points on a vehicle body, from a run's dataset ---------------------------------------------

#: Rotational DOF kind about each axis and the lever-arm terms of θ̈ × r per translation axis:
#: a_axis = ü_axis + Σ sign · θ̈_rot · r_component  (θ × r with θ = (roll, pitch, yaw)).
_LEVER = {
    "x": (("pitch", +1, "z"), ("yaw", -1, "y")),
    "y": (("yaw", +1, "x"), ("roll", -1, "z")),
    "z": (("roll", +1, "y"), ("pitch", -1, "x")),
}


def _vehicle_of(labels: list[str], vehicle: str | None, what: str) -> str:
    vehicles = sorted({lab.split("/", 1)[0] for lab in labels if "/" in lab})
    if vehicle is None:
        if len(vehicles) != 1:
            raise ValueError(f"the dataset holds {what} of vehicles {vehicles}; name one with vehicle=")
        return vehicles[0]
    if vehicle not in vehicles:
        raise ValueError(f"no vehicle {vehicle!r} in the dataset {what} (there are {vehicles})")
    return vehicle


def _point(value: Any, what: str) -> np.ndarray:
    """A point or offset (x, y, z) in m as a float array (ValueError otherwise)."""
    v = np.asarray(value, dtype=float)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise ValueError(f"{what} must be (x, y, z) in m, got {value!r}")
    return v


def body_cg(dataset: Any, body: str, vehicle: str) -> np.ndarray:
    """The CG (x, y, z) of ``body`` of ``vehicle`` in the vehicle frame (m), from the dataset
    variable ``body_cg`` (docs/architecture.md), which vbgen.simulate writes at the run's
    parameters. ValueError if the dataset lacks it."""
    label = f"{vehicle}/{body}"
    if "body_cg" not in dataset or label not in [str(b) for b in dataset["body"].values]:
        raise ValueError(f"the dataset has no body_cg of {label!r} (a dataset written by an older "
                         "vbgen, or built by hand), which a point given by at= (vehicle frame) "
                         "needs; give the point as offset_from_cg=(dx, dy, dz) from the body's CG")
    cg = dataset["body_cg"].sel(body=label, xyz=["x", "y", "z"])
    return np.asarray(cg.values, dtype=float)


def body_point_acceleration(dataset: Any, body: str, *, at: Any = None,
                            offset_from_cg: Any = None, axis: str = "z",
                            vehicle: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(time, acceleration) along ``axis`` of a point on a vehicle body, from a run's dataset.

    The point is given by exactly one of

    * ``at`` = (x, y, z): the point in the vehicle frame (m, x forward, y left, z up), the frame
      of every ``at`` of a vehicle file and of body points in a scenario. The body's CG comes
      from the dataset's ``body_cg`` (written by vbgen.simulate at the run's parameters);
    * ``offset_from_cg`` = (dx, dy, dz): the point's offset from the body's CG (m, same axes).

    Reads the variables ``vehicle_acceleration`` over coordinate ``vehicle_dof`` and
    ``vehicle_angular_acceleration`` over ``vehicle_rotation_dof`` (if there), labelled
    "<vehicle>/<body>.<dof>" (docs/architecture.md). Small rotations (docs/conventions.md):
    a = ü + θ̈ × r with r = at − cg, so for the vertical
    a_z = z̈ + y·roll̈ − x·pitcḧ. A DOF the body does not have counts as zero. A dataset of
    vbgen.simulate (it has the coordinate ``vehicle_dof_kind``) lists every body DOF, the ones
    constraints eliminate included, so a rotation missing there is one the body does not have;
    in any other dataset a rotation with a nonzero lever arm must be present (else the answer
    could silently be wrong, e.g. for a constrained DOF left out): a ValueError names it.
    """
    if axis not in _LEVER:
        raise ValueError(f"axis must be 'x', 'y' or 'z' (got {axis!r})")
    if (at is None) == (offset_from_cg is None):
        raise ValueError("give the point either as at=(x, y, z) in the vehicle frame (m) or as "
                         "offset_from_cg=(dx, dy, dz) from the body's CG (m), "
                         + ("not both" if at is not None else "one of them"))
    if "vehicle_acceleration" not in dataset:
        raise ValueError("the dataset has no 'vehicle_acceleration' variable (docs/architecture.md)")
    acc = dataset["vehicle_acceleration"]
    # vbgen.simulate keeps the rotations (roll, pitch, yaw) apart, in
    # vehicle_angular_acceleration (docs/netcdf.md); dof_table reads both
    labels, values = dof_table(dataset, "acceleration")
    vehicle = _vehicle_of(labels, vehicle, "accelerations")
    known = [lab for lab in labels if lab.startswith(f"{vehicle}/{body}.")]
    if not known:
        raise ValueError(f"vehicle {vehicle!r} has no body {body!r} in the dataset")
    if at is not None:
        offset = _point(at, "at") - body_cg(dataset, body, vehicle)
    else:
        offset = _point(offset_from_cg, "offset_from_cg")
    every_dof = "vehicle_dof_kind" in acc.coords
    r = dict(zip("xyz", (float(v) for v in offset)))
    index = {lab: i for i, lab in enumerate(labels)}

    def dof(kind: str) -> np.ndarray | None:
        i = index.get(f"{vehicle}/{body}.{kind}")
        return None if i is None else values[:, i]

    out = dof(axis)
    out = np.zeros(values.shape[0]) if out is None else out.copy()
    for kind, sign, component in _LEVER[axis]:
        lever = r[component]
        if lever == 0.0:
            continue
        rot = dof(kind)
        if rot is None:
            if every_dof:
                continue          # every body DOF is recorded: the body has no such rotation
            raise ValueError(f"{vehicle}/{body}.{kind} is not in the dataset but the point's "
                             f"{component} offset {lever:g} m from the CG needs it (a "
                             "constrained DOF?)")
        out += sign * lever * rot
    return np.asarray(acc["time"].values, dtype=float), out


def point_comfort(dataset: Any, body: str, *, at: Any = None, offset_from_cg: Any = None,
                  axis: str = "z", vehicle: str | None = None, method: str = "fft",
                  k: float = 1.0) -> ComfortMetrics:
    """ISO 2631-1 metrics at a point on a vehicle body (Wk for z, Wd for x and y).

    The point is ``at`` (vehicle frame) or ``offset_from_cg`` (from the body's CG), exactly one,
    as in :func:`body_point_acceleration`. The time step of the dataset must be uniform (to
    1e-6 relative): the weightings are applied to uniformly sampled signals.
    """
    t, a = body_point_acceleration(dataset, body, at=at, offset_from_cg=offset_from_cg,
                                   axis=axis, vehicle=vehicle)
    if len(t) < 2:
        raise ValueError("need at least two samples")
    dt = np.diff(t)
    if np.max(np.abs(dt - dt[0])) > 1e-6 * abs(dt[0]):
        raise ValueError("the time step is not uniform; resample before weighting")
    return comfort_metrics(a, 1.0 / float(dt[0]), AXIS_WEIGHTING[axis], method=method, k=k)


# -- comfort points of a sweep or a scenario (``comfort:``) -------------------------------------

#: Keys of a comfort point (``comfort:`` entries of a sweep file or a scenario).
COMFORT_KEYS = ("name", "body", "at", "offset_from_cg", "axis", "vehicle")


@dataclass(frozen=True)
class ComfortPoint:
    """A point on a vehicle body whose ISO 2631-1 metrics a run reports: ``at`` in the
    vehicle frame or ``offset_from_cg`` from the body's CG (m), exactly one of them. ``axis``
    None (a scenario point without ``axis:``) means all three axes; ``line`` and ``path`` are
    where the point is written, for messages."""

    name: str
    body: str
    at: tuple[float, float, float] | None = None
    axis: str | None = "z"
    vehicle: str | None = None
    offset_from_cg: tuple[float, float, float] | None = None
    line: int | None = field(default=None, compare=False)
    path: str = field(default="", compare=False)


def parse_comfort(node: Node, problems: list[Problem], *,
                  default_axis: str | None = "z") -> list[ComfortPoint]:
    """The points of a ``comfort:`` list (sweep file or scenario), every problem appended to
    ``problems`` with its line. ``default_axis`` is the axis of a point without ``axis:``: z
    in a sweep, None (x, y and z) in a scenario."""
    points: list[ComfortPoint] = []
    if not node.is_list():
        problems.append(node.problem(
            "comfort must be a list of points",
            "write e.g. comfort: [{name: driver, body: tractor, at: [0.8, 0.5, 1.9]}]"))
        return points
    names = set()
    for item in node.elements():
        if not item.is_map():
            problems.append(item.problem(
                "a comfort point must be a mapping",
                "give name, body, at (or offset_from_cg) and optionally axis, vehicle"))
            continue
        point = _comfort_point(item, names, problems, default_axis)
        if point is not None:
            names.add(point.name)
            points.append(point)
    return points


def comfort_section(root: Node, problems: list[Problem]) -> list[ComfortPoint]:
    """The points of a scenario's top-level ``comfort:`` (none without it); a point without
    ``axis`` is evaluated along every axis its body moves it."""
    node = root.get("comfort")
    return [] if node is None else parse_comfort(node, problems, default_axis=None)


def _comfort_point(item: Node, names: set, problems: list[Problem],
                   default_axis: str | None) -> ComfortPoint | None:
    """One ``comfort:`` entry, or None after problems."""
    value = item.plain()
    unknown_keys(item, COMFORT_KEYS, problems, "a comfort point")
    name, body, vehicle = value.get("name"), value.get("body"), value.get("vehicle")
    axis = value.get("axis", default_axis)
    ok = True
    if not isinstance(name, str) or not name or name in names:
        problems.append(item.problem("each comfort point needs a unique name",
                                     "add name: driver (letters, digits, _)"))
        ok = False
    if not isinstance(body, str) or not body:
        problems.append(item.problem("a comfort point needs the body it sits on",
                                     "add body: NAME (a body of the vehicle file)"))
        ok = False
    # the point: at (vehicle frame, like every 'at' of a vehicle file) or offset_from_cg
    keys = [k for k in ("at", "offset_from_cg") if k in value]
    xyz = None
    if len(keys) != 1:
        both = len(keys) == 2
        problems.append(item.problem(
            "a comfort point has both 'at' and 'offset_from_cg'" if both else
            "a comfort point has no position",
            ("keep one: " if both else "add one: ") + "at: [x, y, z] is the point "
            "in the vehicle frame (m, like every 'at' of the vehicle file); "
            "offset_from_cg: [dx, dy, dz] is its offset from the body's CG",
            key="offset_from_cg" if both else None))
        ok = False
    else:
        child = item.get(keys[0])
        if isinstance(child.value, tuple):     # a scenario given as a Python dict
            child = Node(child.file, list(child.value), child.path, child.line)
        xyz = vector(child, 3, problems, f"'{keys[0]}'",
                     example=f"[x, y, z] in m, e.g. {keys[0]}: [0.8, 0.5, 1.9]")
        ok = ok and xyz is not None
    if "axis" in value and axis not in ("x", "y", "z"):
        problems.append(item.problem(f"axis must be x, y or z (got {axis!r})",
                                     "z is vertical (Wk); x, y horizontal (Wd)", key="axis"))
        ok = False
    if vehicle is not None and (not isinstance(vehicle, str) or not vehicle):
        problems.append(item.problem(f"'vehicle' must be a vehicle's name, got {vehicle!r}",
                                     "write vehicle: NAME (the name: of a vehicle)",
                                     key="vehicle"))
        ok = False
    if not ok:
        return None
    # plain str (not a YAML reader's subclass): the points are pickled to a sweep's workers
    return ComfortPoint(str(name), str(body), axis=None if axis is None else str(axis),
                        vehicle=None if vehicle is None else str(vehicle), line=item.line,
                        path=item.path, **{keys[0]: xyz})


# -- comfort in every run of vbgen simulate ------------------------------------------------------

#: ISO 2631-1:1997 Annex C (C.2.3): likely reactions to the overall vibration total value a_v
#: (m/s²) in public transport; the ranges overlap, as in the standard.
COMFORT_REACTIONS = (
    (0.0, 0.315, "not uncomfortable"),
    (0.315, 0.63, "a little uncomfortable"),
    (0.5, 1.0, "fairly uncomfortable"),
    (0.8, 1.6, "uncomfortable"),
    (1.25, 2.5, "very uncomfortable"),
    (2.0, math.inf, "extremely uncomfortable"),
)
#: Crest factor above which the basic (weighted RMS) method may underestimate (clause 6.2.1).
CREST_LIMIT = 9.0
#: Shortest record (s) whose metrics the comfort outputs report without a warning: one period
#: of the 0.4 Hz band limit f1 of both weightings (2.5 s), longer than MTVV's τ = 1 s.
MIN_DURATION = 1.0 / 0.4
#: The upper edge (Hz) of the band the standard weights (0.5–80 Hz, clause 6.4): Nyquist below
#: it drops part of the band.
TOP_FREQUENCY = 80.0


class ComfortWarning(UserWarning):
    """A comfort point's metrics are computed but a condition of ISO 2631-1 is not met (too
    short a record, too coarse a time step)."""


def comfort_category(av: float) -> str:
    """The comfort reaction words of ISO 2631-1 Annex C for a_v (m/s²); in an overlap of two
    ranges both, joined with " / " (e.g. "a little uncomfortable / fairly uncomfortable")."""
    if not math.isfinite(av):
        return ""
    words = [w for lo, hi, w in COMFORT_REACTIONS
             if (lo <= av < hi if lo == 0.0 else lo <= av <= hi)]
    return " / ".join(words)


@dataclass
class RunComfortPoint:
    """A scenario's comfort point resolved on its vehicle: the vehicle's index, the axes to
    evaluate and per axis the coefficients over the vehicle's independent DOFs (the point's
    acceleration along the axis is coeffs · q̈)."""

    point: ComfortPoint
    vehicle: int
    vehicle_name: str
    coeffs: dict


def resolve_comfort(points: list[ComfortPoint], vehicles: list, problems: list[Problem],
                    file: str, root_line: int | None = None) -> list[RunComfortPoint]:
    """The scenario's comfort points on its vehicles (the vehicle, the body, its CG for ``at``),
    each mistake appended to ``problems`` at the point's line.

    With r = at − cg (the CG at the vehicle's parameters) the point moves by u + θ × r over the
    body's DOFs, the ones constraints eliminate included (q_full = T q), as a scenario's body
    points do. Without ``axis`` the axes along which the body can move the point are taken
    (a point of a vertical-only model has z only)."""
    if points and not vehicles:
        problems.append(Problem(file, root_line, "comfort", "comfort points need a vehicle",
                                "add vehicles: (docs/scenario-format.md) or remove comfort:"))
        return []
    by_name = {v.name: i for i, v in enumerate(vehicles)}
    resolved = (_resolve_point(p, vehicles, by_name, problems, file) for p in points)
    return [rp for rp in resolved if rp is not None]


def _resolve_point(p: ComfortPoint, vehicles: list, by_name: dict, problems: list[Problem],
                   file: str) -> RunComfortPoint | None:
    """One comfort point of :func:`resolve_comfort`, or None after a problem."""
    def bad(message: str, fix: str, key: str = "") -> None:
        problems.append(Problem(file, p.line, p.path + (f".{key}" if key else ""),
                                f"comfort point {p.name!r}: {message}", fix))

    if p.vehicle is None and len(vehicles) > 1:
        return bad(f"the scenario has several vehicles ({', '.join(by_name)})",
                   "add vehicle: NAME, the vehicle the point is on")
    vi = by_name.get(p.vehicle, -1) if p.vehicle is not None else 0
    if vi < 0:
        return bad(f"no vehicle {p.vehicle!r}", f"use one of {', '.join(by_name)}", "vehicle")
    veh = vehicles[vi]
    bodies = (list(veh.body_cg) if veh.body_cg is not None else
              list(dict.fromkeys(d.rsplit(".", 1)[0] for d in veh.full_dof_names if "." in d)))
    if p.body not in bodies:
        return bad(f"vehicle {veh.name!r} has no body {p.body!r}",
                   f"use one of {', '.join(bodies) or '(none)'}", "body")
    if p.at is not None and veh.body_cg is None:
        return bad(f"the module of vehicle {veh.name!r} gives no body CG positions, which "
                   "'at' (vehicle frame) needs", "recompile the module with this vbgen (vbgen "
                   "compile <its vehicle file>), or give the point as offset_from_cg: "
                   "[dx, dy, dz]", "at")
    r = (np.asarray(p.at) - veh.body_cg[p.body] if p.at is not None
         else np.asarray(p.offset_from_cg, dtype=float))
    coeffs = {}
    for axis in ((p.axis,) if p.axis is not None else ("x", "y", "z")):
        full = _point_row(veh.full_dof_names, p.body, r, axis)
        if np.any(full != 0.0):
            coeffs[axis] = full @ veh.T
    if not coeffs:
        return bad(f"body {p.body!r} has no DOF that moves the point along "
                   f"{p.axis or 'x, y or z'}", "give an axis the body moves along (a vertical "
                   "model has z only)", "axis" if p.axis is not None else "")
    return RunComfortPoint(p, vi, veh.name, coeffs)


def _point_row(full_dof_names, body: str, r: np.ndarray, axis: str) -> np.ndarray:
    """Coefficients over a vehicle's full DOFs of the motion along ``axis`` of the point at
    offset r from the CG of ``body``: u_axis + Σ sign·θ·r (small rotations, :data:`_LEVER`)."""
    index = {d: i for i, d in enumerate(full_dof_names)}
    full = np.zeros(len(full_dof_names))
    if f"{body}.{axis}" in index:
        full[index[f"{body}.{axis}"]] += 1.0
    arm = dict(zip("xyz", (float(v) for v in r)))
    for kind, sign, component in _LEVER[axis]:
        if f"{body}.{kind}" in index:
            full[index[f"{body}.{kind}"]] += sign * arm[component]
    return full


def comfort_outputs(sc: Any, arr: dict, ds: Any, summary: dict) -> Any:
    """Add the ISO 2631-1 metrics of the scenario's comfort points to a run: the entry
    ``summary["comfort"][name]`` of each point and the ``comfort_*`` variables of the dataset
    (over ``comfort_point`` and ``comfort_axis``, docs/comfort.md). Returns the dataset.

    The accelerations come from the recorded vehicle DOF accelerations ``arr["va"]`` (time ×
    the vehicles' independent DOFs, as the time loop records them) through each point's
    coefficients, so they do not depend on how the dataset lays its variables out. A run that
    stopped early reports no metrics: its entries say ``complete: false`` and why. Conditions
    the standard's filters need and the run misses (a record shorter than 2.5 s, Nyquist below
    80 Hz) are ComfortWarnings naming the scenario's file and line, also kept in
    ``summary["warnings"]``.
    """
    points = getattr(sc, "comfort", None) or []
    if not points:
        return ds
    import warnings as _warnings

    fs = 1.0 / float(sc.integrator.dt)
    offsets = np.cumsum([0] + [v.nv for v in sc.vehicles])
    complete = bool(summary.get("complete", True))
    entries, messages = {}, []
    for rp in points:
        q = arr["va"][:, offsets[rp.vehicle]: offsets[rp.vehicle + 1]]
        acc = {axis: q @ c for axis, c in rp.coeffs.items()}
        entries[rp.point.name], found = _point_entry(rp, acc, fs, complete, sc.file, summary)
        messages += found
    summary["comfort"] = entries
    for msg in messages:
        _warnings.warn(msg, ComfortWarning, stacklevel=3)
    summary.setdefault("warnings", []).extend(messages)
    return comfort_dataset(ds, points, entries)


def _point_entry(rp: RunComfortPoint, acc: dict, fs: float, complete: bool, file: str,
                 summary: dict) -> tuple[dict, list[str]]:
    """(summary entry, warnings) of one comfort point of a run."""
    p = rp.point
    entry: dict[str, Any] = {"vehicle": rp.vehicle_name, "body": p.body}
    entry.update({"at": list(p.at)} if p.at is not None else
                 {"offset_from_cg": list(p.offset_from_cg)})
    entry["complete"] = complete

    def warning(message: str, fix: str) -> str:
        return str(Problem(file, p.line, p.path, f"comfort point {p.name!r}: {message}", fix))

    n = len(next(iter(acc.values())))
    if not complete or n < 2 or not all(np.all(np.isfinite(a)) for a in acc.values()):
        entry["complete"] = False
        entry["reason"] = (
            f"the run stopped at t = {summary.get('t_end', 0.0):g} s of the planned "
            f"{summary.get('t_end_planned', 0.0):g} s ({summary.get('error', 'incomplete')}); "
            "ISO 2631-1 metrics of part of a run are not the run's comfort" if not complete
            else "the record has fewer than two finite samples")
        return entry, ([] if not complete else [warning(entry["reason"], "lengthen the run")])
    found = []
    if n / fs < MIN_DURATION:
        found.append(warning(
            f"the run is {n / fs:.3g} s long, shorter than {MIN_DURATION:g} s (one period of "
            "the 0.4 Hz band limit of the weightings; MTVV integrates over 1 s): the metrics "
            "describe the start-up of the filters as much as the ride",
            "lengthen the run (end: {tail: ...}) for a comfort assessment"))
    if fs / 2.0 < TOP_FREQUENCY:
        found.append(warning(
            f"the time step {1 / fs:g} s puts Nyquist at {fs / 2:g} Hz, below the "
            f"{TOP_FREQUENCY:g} Hz top of the band ISO 2631-1 weights: content above it is "
            "missing from the metrics", f"give integrator: {{dt: {1 / (2 * TOP_FREQUENCY):g}}} "
            "or less"))
    axes = {axis: comfort_metrics(a, fs, AXIS_WEIGHTING[axis]) for axis, a in acc.items()}
    # comfort on the seat surface: multiplying factors k = 1 on x, y and z (clause 8.2)
    av = math.sqrt(sum(m.rms ** 2 for m in axes.values()))
    crest = [m.crest_factor for m in axes.values() if math.isfinite(m.crest_factor)]
    entry.update({
        "axes": {axis: m.as_dict() for axis, m in axes.items()},
        "av": av,
        # VDV⁴ = ∫a_w⁴ dt adds over the axes like a dose does
        "vdv_total": sum(m.vdv ** 4 for m in axes.values()) ** 0.25,
        "category": comfort_category(av),
        "crest_factor_max": max(crest) if crest else math.nan,
        "crest_factor_above_9": bool(crest and max(crest) > CREST_LIMIT),
        "additional_methods_needed": any(
            m.crest_factor > CREST_LIMIT or m.mtvv_ratio > 1.5 or m.vdv_ratio > 1.75
            for m in axes.values()),
        "units": {"rms": "m/s²", "av": "m/s²", "mtvv": "m/s²", "peak": "m/s²",
                  "vdv": "m/s^1.75", "vdv_total": "m/s^1.75"},
    })
    return entry, found


#: The dataset variables of the comfort points: name → (dims, summary key, units, long_name).
_COMFORT_VARS = {
    "comfort_weighted_rms": ("axis", "rms", "m s-2",
                             "ISO 2631-1 frequency-weighted RMS acceleration a_w, eq. (1)"),
    "comfort_vdv": ("axis", "vdv", "m s-1.75", "ISO 2631-1 fourth-power vibration dose value, "
                    "eq. (5)"),
    "comfort_mtvv": ("axis", "mtvv", "m s-2", "ISO 2631-1 maximum transient vibration value "
                     "(running RMS, tau = 1 s), eq. (4)"),
    "comfort_peak": ("axis", "peak", "m s-2", "largest absolute weighted acceleration"),
    "comfort_crest_factor": ("axis", "crest_factor", "1", "crest factor: peak / weighted RMS"),
    "comfort_av": ("point", "av", "m s-2", "ISO 2631-1 overall vibration total value "
                   "a_v = (a_wx² + a_wy² + a_wz²)^½"),
    "comfort_vdv_total": ("point", "vdv_total", "m s-1.75",
                          "vibration dose value of the axes together, (sum of VDV⁴)^¼"),
}


def comfort_dataset(ds: Any, points: list[RunComfortPoint], entries: dict) -> Any:
    """``ds`` with the comfort variables of ``entries`` (:func:`comfort_outputs`): NaN for an
    axis a point does not evaluate and for a point without metrics (an incomplete run)."""
    names = [rp.point.name for rp in points]
    axes = ("x", "y", "z")
    coords = {"comfort_point": ("comfort_point", names),
              "comfort_axis": ("comfort_axis", list(axes)),
              "comfort_weighting": ("comfort_axis", [AXIS_WEIGHTING[a] for a in axes]),
              "comfort_vehicle": ("comfort_point", [rp.vehicle_name for rp in points]),
              "comfort_body": ("comfort_point", [rp.point.body for rp in points])}
    data = {}
    for var, (over, key, units, long_name) in _COMFORT_VARS.items():
        if over == "axis":
            values = np.array([[entries[n].get("axes", {}).get(a, {}).get(key, math.nan)
                                for a in axes] for n in names], dtype=float)
            dims = ("comfort_point", "comfort_axis")
        else:
            values = np.array([entries[n].get(key, math.nan) for n in names], dtype=float)
            dims = ("comfort_point",)
        data[var] = (dims, values, {"units": units, "long_name": long_name})
    data["comfort_category"] = (("comfort_point",),
                                [entries[n].get("category", "") for n in names],
                                {"long_name": "ISO 2631-1 Annex C comfort reaction to a_v "
                                 "(empty: not computed)"})
    flags = {"comfort_complete": ("complete", "1: the metrics cover the whole run"),
             "comfort_crest_factor_above_9": ("crest_factor_above_9", "1: a crest factor "
                                              "exceeds 9, VDV and MTVV are the measures to use")}
    for var, (key, long_name) in flags.items():
        data[var] = (("comfort_point",), np.array([int(bool(entries[n].get(key, False)))
                                                   for n in names], dtype=np.int8),
                     {"long_name": long_name, "flag_values": np.array([0, 1], dtype=np.int8),
                      "flag_meanings": "no yes"})
    return ds.assign_coords(coords).assign(data)
