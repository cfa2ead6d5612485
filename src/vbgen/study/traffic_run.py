"""A scenario's traffic stream in the run: its vehicles on their lanes, the run, the results.

``vbgen.study.traffic`` reads the ``traffic:`` block and realises the stream (entry times,
lanes, vehicle types, parameters, speeds). This module turns each realised vehicle into a
:class:`~vbgen.coupled.coupling.Vehicle` whose front contact reaches the lane's start at its
entry time, plans when it joins and leaves the run (:func:`vbgen.coupled.stream.plan_stream`),
runs the stream and records what a traffic study reads: the bridge outputs and force outputs
of every step, and each vehicle's contact-force extremes. docs/traffic.md.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..coupled.coupling import SpeedLaw, Vehicle

#: Scenario features a traffic stream does not take (yet), with the fix each message gives.
UNSUPPORTED = {
    "static_run": "leave static_run out (a stream has no static companion run)",
    "comfort": "leave comfort out: ride comfort is per vehicle; run the vehicle as a "
               "scenario vehicle",
}
UNSUPPORTED_OUTPUTS = {
    "vehicle": "leave outputs.vehicle out: a stream records each vehicle's contact-force "
               "extremes in traffic.csv",
    "body_points": "leave outputs.body_points out (per-vehicle histories are not kept)",
    "envelopes": "leave outputs.envelopes out; give the sections as outputs.sections",
}


@dataclass
class TrafficRun:
    """A scenario's realised stream: ``rows`` (vbgen.study.traffic.StreamVehicle), their
    vehicles (same order) and, once the time step is known, the join/leave plan ``members``
    (vbgen.coupled.stream.StreamMember, the vehicles that join before the end)."""

    spec: object
    rows: list
    vehicles: list
    members: list = field(default_factory=list)


def unsupported_problems(root, problems: list) -> None:
    """A problem for every scenario key a traffic stream cannot honour (file, line, key)."""
    for key, fix in UNSUPPORTED.items():
        if root.has(key) and not (key == "static_run" and root.value[key] is False):
            problems.append(root.problem(f"'{key}' is not available with 'traffic'", fix,
                                         key=key))
    onode = root.get("outputs")
    if onode is not None and onode.is_map():
        for key, fix in UNSUPPORTED_OUTPUTS.items():
            if onode.has(key):
                problems.append(onode.problem(f"outputs.{key} is not available with "
                                              "'traffic'", fix, key=key))


def stream_vehicles(rows, spec, lanes: dict, roughness) -> list[Vehicle]:
    """A :class:`Vehicle` per realised row: constant speed, its front contact (largest
    vehicle-frame x) at the lane's start (s = 0 forward, s = lane length reverse) at the
    row's entry time."""
    out = []
    for row in rows:
        module = spec.types[row.type]
        lane = lanes[row.lane]
        veh = Vehicle(f"{row.type}{row.id}", module, lane, roughness, start=0.0,
                      speed=SpeedLaw.constant(row.speed), direction=row.direction,
                      offset=lane.offset + row.offset, params=row.parameters)
        front = float(np.max(veh.cx))
        if veh.direction > 0:      # start + u·t_e + front = 0
            veh.start = -front - row.speed * row.entry_time
        else:                      # start − u·t_e − front = L
            veh.start = lane.length + front + row.speed * row.entry_time
        out.append(veh)
    return out


def type_frequencies(traffic: TrafficRun, freqs: dict) -> dict:
    """The highest natural frequency (Hz) on rigid ground of each vehicle type of the stream,
    over its realised vehicles (``freqs``: per vehicle name, as the scenario computes them)."""
    out: dict = {}
    for row, veh in zip(traffic.rows, traffic.vehicles):
        if veh.name in freqs:
            out[row.type] = max(out.get(row.type, 0.0), freqs[veh.name])
    return out


def plan(traffic: TrafficRun, dt: float, n_steps: int, node) -> None:
    """Fill ``traffic.members``; a lane too short at either end for a vehicle is a problem at
    the ``traffic`` block (with the lane's name and the length it needs)."""
    from ..coupled.stream import plan_stream
    try:
        traffic.members = plan_stream(traffic.vehicles, dt, n_steps)
    except ValueError as exc:
        raise InputError(node.problem(str(exc), "lengthen the lane's approach (bridge file, "
                                      "lanes: approach / exit)")) from None
    if not traffic.members:
        raise InputError(node.problem("no vehicle of the stream joins the run before it ends",
                                      "end later (end: {time: ...}) or let vehicles enter "
                                      "earlier"))


class ContactExtremes:
    """The least and the largest total contact force (N) of each stream vehicle over the
    steps it was in the run (any contact; positive pressing down)."""

    def __init__(self, n: int):
        self.low = np.full(n, np.inf)
        self.high = np.full(n, -np.inf)

    def record(self, index: np.ndarray, starts: np.ndarray, forces: list) -> None:
        """Fold one step's forces (one array per vehicle of the stretch, in ``index`` order;
        ``starts``: where each vehicle's contacts begin in their concatenation)."""
        if not len(index):
            return
        F = np.concatenate(forces)
        np.minimum.at(self.low, index, np.minimum.reduceat(F, starts))
        np.maximum.at(self.high, index, np.maximum.reduceat(F, starts))


def run_traffic(sc, arr, record_rows, frec_factory, lin, progress, warn):
    """Run the scenario's stream (``sc.traffic``) with the linear solver ``lin``,
    ``record_rows(k, state)`` (the bridge outputs and fields of step k) and
    ``frec_factory(system)`` (a stretch's force recorder, or None). Returns (StreamLog,
    ContactExtremes)."""
    from ..coupled.stream import run_stream
    traffic = sc.traffic
    row_of = {id(v): k for k, v in enumerate(traffic.vehicles)}
    extremes = ContactExtremes(len(traffic.rows))

    def recorder(system, active):
        index = np.array([row_of[id(m.vehicle)] for m in active], np.int64)
        starts = np.cumsum([0] + [m.vehicle.nc for m in active[:-1]]).astype(np.int64)
        frec = frec_factory(system)

        def record(k, state, forces):
            record_rows(k, state)
            extremes.record(index, starts, forces)
            if frec is not None:
                frec.evaluate(state.t, state.u, state.v, state.a, forces, arr["fo"][k], None)
        return record

    bridge = sc.bridge
    log = run_stream(bridge.M, bridge.C, bridge.K, traffic.members, sc.integrator, lin,
                     sc.n_steps, recorder=recorder, progress=progress, warn=warn,
                     contact=sc.contact, max_iterations=sc.contact_max_iterations)
    return log, extremes


#: Bins of each response's rainflow histogram in rainflow.csv.
RAINFLOW_BINS = 64


def _responses(sc, arr) -> list[tuple[str, str, np.ndarray]]:
    """(name, unit, history) of each response a traffic study reads: the bridge outputs'
    displacements and the force outputs (section forces, reactions, member and stay forces)."""
    from .results import UNITS
    out = [(o.name, UNITS[o.unit][0], arr["bd"][:, j]) for j, o in enumerate(sc.bridge_outputs)]
    if sc.forces is not None:
        out.extend((q.name, q.unit, arr["fo"][:, j]) for j, q in enumerate(sc.forces.quantities))
    return out


def _csv(header: list, rows) -> str:
    import csv
    import io
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    return buf.getvalue()


def _vehicles_csv(traffic: TrafficRun, extremes: ContactExtremes, dt: float) -> str:
    """Each stream vehicle in the run: when it joined and left, its contact-force extremes."""
    member = {id(m.vehicle): m for m in traffic.members}
    rows = []
    for k, (row, veh) in enumerate(zip(traffic.rows, traffic.vehicles)):
        m = member.get(id(veh))
        lo, hi = extremes.low[k], extremes.high[k]
        rows.append([row.id, row.type, row.lane, repr(row.entry_time),
                     "" if m is None else repr(m.join * dt), "" if m is None else repr(m.leave * dt),
                     repr(float(lo)) if np.isfinite(lo) else "",
                     repr(float(hi)) if np.isfinite(hi) else ""])
    return _csv(["id", "type", "lane", "entry_time_s", "joined_s", "left_s",
                 "min_contact_force_N", "max_contact_force_N"], rows)


def traffic_results(sc, times, arr, log, extremes: ContactExtremes, summary: dict) -> dict:
    """Add ``summary["traffic"]`` (the stream's statistics, how the run was cut, and each
    response's distribution and rainflow figures) and return the run's further files:
    ``traffic.csv`` (the realised stream, replayable), ``traffic_vehicles.csv`` and
    ``rainflow.csv`` (each response's rainflow histogram). docs/traffic.md."""
    from .fatigue import binned, distribution, fatigue_summary, rainflow_cycles
    from .traffic import stream_statistics, stream_text
    traffic = sc.traffic
    responses, hist = {}, []
    for name, unit, x in _responses(sc, arr):
        responses[name] = {"unit": unit, "distribution": distribution(x),
                           "rainflow": fatigue_summary(x)}
        edges, counts = binned(*rainflow_cycles(x), RAINFLOW_BINS)
        hist.extend([name, unit, repr(float(e)), repr(float(c))] for e, c in zip(edges, counts))
    low = extremes.low[np.isfinite(extremes.low)]
    summary["traffic"] = {
        "vehicles": len(traffic.rows), "in_run": len(traffic.members),
        "stretches": log.stretches, "most_vehicles_at_once": log.most_vehicles,
        "min_contact_force_N": float(low.min()) if low.size else None,
        "statistics": stream_statistics(traffic.rows), "responses": responses}
    return {"traffic.csv": stream_text(traffic.rows),
            "traffic_vehicles.csv": _vehicles_csv(traffic, extremes, sc.integrator.dt),
            "rainflow.csv": _csv(["response", "unit", "range_bin_upper_edge", "cycles"], hist)}
