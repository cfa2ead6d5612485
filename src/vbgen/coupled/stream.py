"""A stream of vehicles: each joins the run on the approach and leaves it past the bridge.

A traffic stream has hundreds of vehicles over an hour, but only a few are on or near the
bridge at any time. The run is therefore cut at the steps where the set of vehicles changes:
between two such steps it is an ordinary coupled run (:func:`vbgen.coupled.coupling.run`, with
its compiled step where that applies) of the vehicles present, started from the state the
stretch before it reached. The solver is set up once, for the bridge alone (its factorisation
and the precomputed deck responses G are kept); each stretch only gives it its vehicles
(:meth:`~vbgen.solve.solvers.LinearSolver.set_vehicles`).

Where a vehicle joins and leaves (:func:`plan_stream`):

* it **joins** at the first step boundary at which all its contacts are on the lane (the lane's
  approach), in static equilibrium on the road there with the quasi-static velocity, the same
  start as any scenario vehicle (docs/scenario-format.md); every contact must then still be off
  the deck, so the bridge feels nothing of the join;
* it **leaves** at the first step boundary at which every contact has passed the far end of the
  deck; its contacts must then still be on the lane.

Off the deck a contact's shape values are zero (eqs. 29–31): the vehicle and the bridge do not
interact there, so joining and leaving change nothing of the bridge's response. Until it joins
a vehicle is only its entry time and speed law; after it leaves it costs nothing.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from .contact import MAX_ITERATIONS
from .coupling import CoupledSystem, RunLog, Vehicle, _lane_dofs, divergence_limits, run
from ..solve.integrators import State


@dataclass
class StreamMember:
    """One vehicle of a stream and the steps at which it joins and leaves the run.

    It is in the run for the steps ``join`` … ``leave − 1`` (the state at t = join·Δt is its
    first; ``leave`` beyond the run's last step: it is still there at the end)."""

    vehicle: Vehicle
    join: int
    leave: int


@dataclass
class StreamLog(RunLog):
    """A :class:`~vbgen.coupled.coupling.RunLog` of the whole stream, and how it was cut
    (``stretches``: the runs between changes of the vehicle set; ``most_vehicles``: the most
    vehicles in the run at once)."""

    stretches: int = 0
    most_vehicles: int = 0


def _travel(veh: Vehicle) -> tuple[float, float, float]:
    """The distances along the vehicle's travel (m) from its position at t = 0 after which:
    its last contact is on the lane, its last contact has passed the deck, its first contact
    leaves the lane."""
    lane, lo, hi = veh.lane, float(np.min(veh.cx)), float(np.max(veh.cx))
    if veh.direction > 0:       # contacts at s = start + d + cx
        return (-veh.start - lo, lane.bridge_end - veh.start - lo,
                lane.length - veh.start - hi)
    return (veh.start - lo - lane.length, veh.start - lo - lane.bridge_start, veh.start - hi)


def _off_deck(veh: Vehicle, t: float) -> bool:
    """True when no contact of ``veh`` touches the deck at time t (all shape values zero)."""
    s, e, _, _ = veh._positions(t)
    dofs, N, dN, d2N = veh.lane.shape(s, e)
    return not (np.any(np.asarray(N) != 0.0) or np.any(np.asarray(dN) != 0.0)
                or np.any(np.asarray(d2N) != 0.0))


def plan_stream(vehicles, dt: float, n_steps: int) -> list[StreamMember]:
    """The join and leave steps of each vehicle (see the module docstring), for a run of
    ``n_steps`` steps of ``dt``; vehicles that join after the last step are left out.

    Raises ValueError when a vehicle would join on the deck (the lane's approach is shorter
    than the vehicle) or leave the lane before it has passed the deck (the exit approach is
    shorter than the vehicle), naming the vehicle and the lane."""
    members = []
    for veh in vehicles:
        d_on, d_off, d_end = _travel(veh)
        t_on = veh.speed.time_to(max(d_on, 0.0))
        if not math.isfinite(t_on) or t_on > n_steps * dt + 1e-12:
            continue
        join = max(int(math.ceil(t_on / dt - 1e-9)), 0)
        while _travel_done(veh, join * dt) < d_on - 1e-9:
            join += 1      # round-off of t_on/dt: the first step with the contacts on the lane
        if not _off_deck(veh, join * dt):
            raise ValueError(
                f"vehicle {veh.name!r} would join on the deck of lane {_lane_name(veh)}: its "
                f"contacts span {np.ptp(veh.cx):.3g} m, more than the lane's approach before "
                "the deck; give the lane a longer approach")
        t_off = veh.speed.time_to(max(d_off, 0.0))
        leave = (int(math.floor(t_off / dt + 1e-9)) + 1 if math.isfinite(t_off)
                 else n_steps + 1)
        leave = max(leave, join + 1)
        if leave <= n_steps:
            while not _off_deck(veh, leave * dt):
                leave += 1     # a contact exactly at the deck's end: one step further
            if _travel_done(veh, leave * dt) > d_end + 1e-9:
                raise ValueError(
                    f"vehicle {veh.name!r} would run off lane {_lane_name(veh)} before its "
                    "last contact has passed the deck; give the lane a longer approach after "
                    f"the deck (at least {np.ptp(veh.cx) + veh.speed.at(leave * dt)[1] * dt:.3g}"
                    " m)")
        members.append(StreamMember(veh, join, leave))
    return members


def _travel_done(veh: Vehicle, t: float) -> float:
    """The distance d(t) the vehicle has travelled since t = 0 (m)."""
    return veh.speed.at(t)[0]


def _boundaries(members: list[StreamMember], n_steps: int) -> list[int]:
    """The steps at which the vehicle set changes, with 0 and ``n_steps``."""
    cuts = {0, n_steps}
    for m in members:
        cuts.update(k for k in (m.join, m.leave) if 0 < k < n_steps)
    return sorted(cuts)


def _joined_state(t: float, prev: State | None, prev_active, active, Mb, Cb, Kb,
                  damping, nb: int) -> State:
    """The state at time t of the stretch with vehicles ``active``: the bridge and the
    vehicles that stay as the stretch before left them (``prev``, over ``prev_active``), the
    vehicles that join in static equilibrium on the road (their acceleration from their own
    equation: off the deck nothing couples them to the bridge)."""
    size = nb + sum(m.vehicle.nv for m in active)
    u, v, a = np.zeros(size), np.zeros(size), np.zeros(size)
    where = {}
    if prev is not None:
        u[:nb], v[:nb], a[:nb] = prev.u[:nb], prev.v[:nb], prev.a[:nb]
        off = nb
        for m in prev_active:
            where[id(m)] = off
            off += m.vehicle.nv
    new = [m.vehicle for m in active if id(m) not in where]
    if new:
        fresh = CoupledSystem(Mb, Cb, Kb, new).initial_state(t, damping)
    off, k_new = nb, nb
    for m in active:
        n = m.vehicle.nv
        if id(m) in where:
            src = where[id(m)]
            for dst, x in ((u, prev.u), (v, prev.v), (a, prev.a)):
                dst[off: off + n] = x[src: src + n]
        else:
            for dst, x in ((u, fresh.u), (v, fresh.v), (a, fresh.a)):
                dst[off: off + n] = x[k_new: k_new + n]
            k_new += n
        off += n
    return State(t, u, v, a)


def run_stream(Mb, Cb, Kb, members: list[StreamMember], integ, solver, n_steps: int, *,
               recorder=None, progress=None, warn=None, compiled_step: bool = True,
               size_limit: float | None = None, contact: str = "linear",
               max_iterations: int = MAX_ITERATIONS) -> StreamLog:
    """Integrate the bridge with a stream of vehicles for ``n_steps`` steps of ``integ.dt``
    from t = 0 (the bridge at rest; the module docstring says how vehicles join and leave).

    ``recorder(system, active)`` is called at the start of every stretch with its
    :class:`CoupledSystem` and its members (in the system's order) and returns that stretch's
    ``record(step, state, forces)`` (``step`` counted from the start of the whole run; the
    state at a cut is recorded once, by the stretch that reached it). ``progress(step,
    n_steps)`` and ``warn(message)`` as for :func:`~vbgen.coupled.coupling.run`. The run stops
    at the first stretch that stops (a non-finite or diverging state, an interrupt, a tyre
    set that does not settle), with ``complete`` False and its reason. ``contact`` and
    ``max_iterations`` as for ``run``: with "unilateral" every stretch takes over the tyres in
    the air, their flights and the events so far from the stretch before, and the stream's
    ``contact`` summary is that of the whole run."""
    dt = integ.dt
    members = sorted(members, key=lambda m: (m.join, id(m)))
    solver.setup(Mb, Cb, Kb, integ.coefficients, [])
    everyone = CoupledSystem(Mb, Cb, Kb, [m.vehicle for m in members])
    lane_dofs = _lane_dofs(everyone)
    if lane_dofs is not None:
        solver.prepare(lane_dofs)
    if size_limit is None:
        size_limit = divergence_limits(everyone, dt)[0]
    log = StreamLog()
    cuts = _boundaries(members, n_steps)
    state, prev_active, uni = None, [], None
    t_cut = 0.0
    for a, b in zip(cuts[:-1], cuts[1:]):
        c0 = time.perf_counter()
        active = [m for m in members if m.join <= a < m.leave]
        system = CoupledSystem(Mb, Cb, Kb, [m.vehicle for m in active])
        initial = _joined_state(a * dt, state, prev_active, active, Mb, Cb, Kb,
                                solver.bridge_damping, system.nb)
        record = _stretch_record(recorder, system, active, a)
        t_cut += time.perf_counter() - c0
        part = run(system, integ, solver, b - a, t0=a * dt, record=record,
                   progress=(None if progress is None
                             else (lambda k, _n, a=a: progress(a + k, n_steps))),
                   warn=warn, compiled_step=compiled_step, size_limit=size_limit,
                   initial=initial, solver_ready=True, contact=contact,
                   max_iterations=max_iterations, contact_from=uni)
        _add(log, part, a)
        uni = part.unilateral
        log.most_vehicles = max(log.most_vehicles, len(active))
        if not part.complete:
            break
        state, prev_active = part.state, active
    log.timers["stream_cuts"] = t_cut
    # a vehicle's stamp time accumulates over the stretches it is in: counted once
    log.timers["kernel"] = sum(m.vehicle.kernel_time for m in members)
    return log


def _stretch_record(recorder, system, active, a: int):
    """The stretch's record callback, its steps counted from the run's start (its first state
    was recorded by the stretch before)."""
    if recorder is None:
        return None
    inner = recorder(system, active)

    def record(k, state, forces):
        if k == 0 and a > 0:
            return
        inner(a + k, state, forces)

    return record


def _add(log: StreamLog, part, a: int) -> None:
    """Add a stretch's RunLog (its steps from step ``a``) to the stream's log."""
    log.stretches += 1
    log.steps_done = a + part.steps_done
    log.state = part.state
    log.lift_off.extend(part.lift_off)
    if part.contact:             # the unilateral contact's summary: of the run so far
        log.contact = part.contact
    if not part.complete:
        log.complete, log.stop_reason = False, part.stop_reason
    for key, value in part.timers.items():
        if key == "solver":     # the one solver's own timers: already summed over the stretches
            log.timers[key] = dict(value)
        elif isinstance(value, dict):
            into = log.timers.setdefault(key, {})
            for k2, v2 in value.items():
                into[k2] = into.get(k2, 0) + v2
        else:
            log.timers[key] = log.timers.get(key, 0) + value


def _lane_name(veh: Vehicle) -> str:
    """The vehicle's lane, quoted, for a message (a test lane may have no name)."""
    return repr(getattr(veh.lane, "name", "of the vehicle"))
