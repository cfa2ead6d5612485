"""Where the vehicles are: each vehicle's position along its lane at the recorded times, the
deck's ends on its lane, and what the contacts are (axle, static force), for response.nc.

The plots (:mod:`vbgen.study.plots`) put the position on a second time axis and mark where
the vehicle enters and leaves the deck; a reader of response.nc can do the same. The position
is the lane station s of the vehicle's front contact (the one furthest forward in its frame),
s = start + dir·(d(t) + x_front), d(t) from its speed law (the kinematics of
:meth:`vbgen.coupled.coupling.Vehicle._positions`, docs/scenario-format.md).
"""

from __future__ import annotations

import numpy as np

__all__ = ["axle_labels", "position_data", "travelled"]

#: Contacts of one vehicle whose longitudinal positions differ by less than this (m) are on
#: one axle.
AXLE_TOLERANCE = 1e-6


def travelled(law, t: np.ndarray) -> np.ndarray:
    """The distance d(t) of a :class:`~vbgen.coupled.coupling.SpeedLaw` at every time of ``t``
    (piecewise constant acceleration from t = 0; constant speed after the last break)."""
    t = np.asarray(t, dtype=float)
    tb = np.asarray(law.t_breaks, dtype=float)
    k = np.clip(np.searchsorted(tb, t, side="right") - 1, 0, len(tb) - 1)
    acc = np.concatenate([np.asarray(law.accel, dtype=float), [0.0]])
    a = acc[np.minimum(k, len(acc) - 1)]
    tau = t - tb[k]
    return (np.asarray(law.d_breaks, float)[k] + np.asarray(law.u_breaks, float)[k] * tau
            + 0.5 * a * tau * tau)


def axle_labels(name: str, cx: np.ndarray) -> list[str]:
    """"<vehicle>/axle<k>" of every contact: contacts at one longitudinal position x form an
    axle, numbered from the front (largest x) as 1."""
    xs: list[float] = []
    for x in sorted(cx, reverse=True):
        if not xs or abs(xs[-1] - x) > AXLE_TOLERANCE:
            xs.append(float(x))
    return [f"{name}/axle{1 + min(range(len(xs)), key=lambda j: abs(xs[j] - x))}" for x in cx]


def position_data(sc, times, data: dict, coords: dict) -> None:
    """Add to a run's dataset (``data``, ``coords`` of :func:`vbgen.study.simulate._dataset`):
    ``vehicle_position`` (time, vehicle), the lane station of each vehicle's front contact (m);
    per vehicle its lane, direction, ``deck_start`` / ``deck_end`` (the stations of the deck's
    ends on its lane, NaN for a lane that does not say) and ``vehicle_contact_span`` (front to
    last contact, m); per contact ``contact_x`` (vehicle frame), ``contact_axle`` and
    ``contact_static_force`` (N, the static contact force the static companion applies)."""
    vehicles = list(sc.vehicles)
    if not vehicles:
        return
    t = np.asarray(times, dtype=float)
    pos = np.empty((len(t), len(vehicles)))
    for i, v in enumerate(vehicles):
        front = float(np.max(v.cx)) if len(v.cx) else 0.0
        pos[:, i] = v.start + v.direction * (travelled(v.speed, t) + front)
    names = [v.name for v in vehicles]

    def lane_end(v, attr):
        x = getattr(v.lane, attr, None)
        return float(x) if x is not None else np.nan

    m = {"units": "m"}
    coords["vehicle"] = ("vehicle", names, {"long_name": "vehicle of the run"})
    coords["vehicle_lane"] = ("vehicle", [str(getattr(v.lane, "name", "")) for v in vehicles],
                              {"long_name": "lane the vehicle travels on"})
    coords["vehicle_direction"] = ("vehicle", np.array([v.direction for v in vehicles], np.int8),
                                   {"long_name": "travel direction: +1 along the lane's s, -1 "
                                                 "against it"})
    coords["deck_start"] = ("vehicle", [lane_end(v, "bridge_start") for v in vehicles],
                            {**m, "long_name": "lane station where the vehicle's lane enters "
                                               "the deck"})
    coords["deck_end"] = ("vehicle", [lane_end(v, "bridge_end") for v in vehicles],
                          {**m, "long_name": "lane station where the vehicle's lane leaves "
                                             "the deck"})
    coords["vehicle_contact_span"] = (
        "vehicle", [float(np.ptp(v.cx)) if len(v.cx) else 0.0 for v in vehicles],
        {**m, "long_name": "distance from the vehicle's front contact to its last contact"})
    data["vehicle_position"] = (("time", "vehicle"), pos, {
        **m, "long_name": "lane station s of the vehicle's front contact (largest x of its "
                          "contacts)"})
    _contact_data(vehicles, data, coords)


def _contact_data(vehicles, data: dict, coords: dict) -> None:
    """``contact_x``, ``contact_axle`` and ``contact_static_force`` over ``contact`` (the
    contacts in the order of the dataset's ``contact``: vehicle by vehicle, as compiled)."""
    cx = np.concatenate([np.asarray(v.cx, float) for v in vehicles])
    if cx.size == 0:
        return
    coords["contact_x"] = ("contact", cx, {
        "units": "m", "long_name": "longitudinal position of the contact in its vehicle's frame "
                                   "(x forward)"})
    coords["contact_axle"] = ("contact", [a for v in vehicles for a in axle_labels(v.name, v.cx)],
                              {"long_name": "axle of the contact, <vehicle>/axle<k> from the "
                                            "front"})
    if "contact_static_force" not in data:
        data["contact_static_force"] = ("contact", np.concatenate(
            [np.asarray(v.Fst, float) for v in vehicles]), {
            "units": "N", "long_name": "static contact force, positive pressing on the road "
                                       "(the static companion run's load)"})
