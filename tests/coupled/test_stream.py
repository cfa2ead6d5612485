"""A stream of vehicles joining and leaving the run (vbgen.coupled.stream).

References: the same vehicles in one ordinary run (vbgen.coupled.coupling.run) that keeps every
vehicle from t = 0 to the end. Off the deck a vehicle and the bridge do not interact, so the
bridge's response must be the same to round-off: for vehicles leaving, on a rough road; for
vehicles joining, on a smooth road (where a vehicle waiting on the approach in static
equilibrium stays there) with the ordinary run's lane given a longer approach so that the
vehicle is on it from t = 0. And the reference solver, an independent path, on the stream.
"""

import numpy as np
import pytest

from _vbfakes import BeamLane, quarter_car, sprung_mass, two_axle
from vbgen.coupled.coupling import CoupledSystem, SinusoidalRoad, SpeedLaw, Vehicle, run
from vbgen.coupled.stream import plan_stream, run_stream
from vbgen.solve.integrators import make_integrator
from vbgen.solve.solvers import make_solver

DT = 5e-3
SPAN, EXIT = 30.0, 25.0


class _Flat:
    """A smooth road with the RoughnessProfile ``evaluate`` interface."""

    smooth = True

    def evaluate(self, s, track):
        z = np.zeros(np.shape(s))
        return z, z.copy(), z.copy()


def _vehicles(lane, road, starts, speeds):
    kinds = [lambda: two_axle(6000.0, 9000.0, 4e5, 5e5, 8e3, 9e3, 1.6, 2.4, mc=40.0),
             lambda: quarter_car(900.0, 80.0, 6e4, 2e3, 5e5, 300.0),
             lambda: sprung_mass(1500.0, 3e5, 1e3)]
    return [Vehicle(f"v{i}", kinds[i % 3](), lane, road, start=s, speed=SpeedLaw.constant(u))
            for i, (s, u) in enumerate(zip(starts, speeds))]


def _ordinary(lane, vehicles, n, solver="fast", method="wilson"):
    C = 2e-4 * lane.K + 0.3 * lane.M
    system = CoupledSystem(lane.M, C, lane.K, vehicles)
    U = np.full((n + 1, lane.ndof), np.nan)

    def record(k, st, F):
        U[k] = st.u[: lane.ndof]

    log = run(system, make_integrator(method, DT), make_solver(solver), n, record=record)
    assert log.complete
    return U


def _stream(lane, vehicles, n, solver="fast", method="wilson", compiled=True):
    C = 2e-4 * lane.K + 0.3 * lane.M
    members = plan_stream(vehicles, DT, n)
    U = np.full((n + 1, lane.ndof), np.nan)
    counts = []

    def recorder(system, active):
        counts.append(len(active))

        def record(k, st, F):
            assert np.isnan(U[k, 0])          # every step recorded once
            assert len(F) == len(active)
            U[k] = st.u[: lane.ndof]
        return record

    if isinstance(solver, str):
        solver = make_solver(solver)
    log = run_stream(lane.M, C, lane.K, members, make_integrator(method, DT),
                     solver, n, recorder=recorder, compiled_step=compiled)
    assert log.complete and log.steps_done == n
    assert not np.isnan(U).any()
    return U, log, members, counts


def _close(A, B, tol=1e-8):
    scale = np.max(np.abs(B))
    assert scale > 0
    assert np.max(np.abs(A - B)) <= tol * scale, np.max(np.abs(A - B)) / scale


@pytest.mark.parametrize("method", ["wilson", "newmark"])
def test_vehicles_leaving_change_nothing_on_a_rough_road(method):
    lane = BeamLane(SPAN, 2.0e9, 4000.0, n_el=12, approach=10.0, exit=EXIT)
    road = SinusoidalRoad(0.003, 3.1, phase=0.2)
    n = 800        # 4 s: the vehicles cross at different speeds and leave one after another
    args = ([6.0, 3.0, 1.0], [16.0, 13.0, 11.0])
    U_ref = _ordinary(lane, _vehicles(lane, road, *args), n, method=method)
    U, log, members, counts = _stream(lane, _vehicles(lane, road, *args), n, method=method)
    assert all(m.join == 0 for m in members) and all(m.leave <= n for m in members)
    assert counts[0] == 3 and counts[-1] == 0 and log.stretches == 4
    _close(U, U_ref)


def test_vehicles_joining_on_the_approach_change_nothing_on_a_smooth_road():
    shift = 40.0
    lane = BeamLane(SPAN, 2.0e9, 4000.0, n_el=12, approach=10.0, exit=EXIT)
    long_lane = BeamLane(SPAN, 2.0e9, 4000.0, n_el=12, approach=10.0 + shift, exit=EXIT)
    road = _Flat()
    starts, speeds = [4.0, -8.0, -30.0], [14.0, 14.0, 15.0]
    n = 900
    U_ref = _ordinary(long_lane, _vehicles(long_lane, road, [s + shift for s in starts], speeds), n)
    U, log, members, counts = _stream(lane, _vehicles(lane, road, starts, speeds), n)
    assert [m.join > 0 for m in members] == [False, True, True]
    assert max(counts) <= 3 and log.stretches >= 5
    _close(U, U_ref)


@pytest.mark.parametrize("compiled", [True, False])
def test_the_stream_agrees_with_the_reference_solver(compiled):
    lane = BeamLane(SPAN, 2.0e9, 4000.0, n_el=12, approach=10.0, exit=EXIT)
    road = SinusoidalRoad(0.002, 4.3, phase=0.7)
    starts, speeds = [2.0, -12.0, -25.0, -41.0], [15.0, 12.0, 16.0, 13.0]
    n = 900
    U_fast, log, _, _ = _stream(lane, _vehicles(lane, road, starts, speeds), n,
                                compiled=compiled)
    U_ref, _, _, _ = _stream(lane, _vehicles(lane, road, starts, speeds), n, solver="reference")
    _close(U_fast, U_ref)
    if compiled:
        assert log.timers["compiled_steps"] > 0


@pytest.mark.parametrize("compiled", [True, False])
def test_a_stream_with_G_over_a_moving_window_agrees_with_the_reference_solver(compiled):
    """No memory for the whole G: it covers a window (one graph step around the contacts) that
    moves as the vehicles cross, joins and leave; the answer must not change."""
    lane = BeamLane(SPAN, 2.0e9, 4000.0, n_el=12, approach=10.0, exit=EXIT)
    road = SinusoidalRoad(0.002, 4.3, phase=0.7)
    starts, speeds = [2.0, -12.0, -25.0, -41.0], [15.0, 12.0, 16.0, 13.0]
    n = 900
    solver = make_solver("fast", memory_limit=0, window_hops=1)
    U_fast, log, _, _ = _stream(lane, _vehicles(lane, road, starts, speeds), n, solver=solver,
                                compiled=compiled)
    U_ref, _, _, _ = _stream(lane, _vehicles(lane, road, starts, speeds), n, solver="reference")
    _close(U_fast, U_ref)
    assert solver.windowed and solver.timers.window_moves > 3
    assert len(solver.D) < lane.ndof


def test_a_vehicle_that_would_join_on_the_deck_is_refused():
    lane = BeamLane(SPAN, 2.0e9, 4000.0, n_el=12, approach=3.0, exit=EXIT)
    veh = _vehicles(lane, _Flat(), [-20.0], [15.0])[0]     # a 4 m wheelbase, a 3 m approach
    with pytest.raises(ValueError, match="join on the deck"):
        plan_stream([veh], DT, 1000)


def test_a_vehicle_that_would_run_off_the_lane_is_refused():
    lane = BeamLane(SPAN, 2.0e9, 4000.0, n_el=12, approach=10.0, exit=2.0)
    veh = _vehicles(lane, _Flat(), [6.0], [15.0])[0]
    with pytest.raises(ValueError, match="run off lane"):
        plan_stream([veh], DT, 1000)


@pytest.mark.parametrize("method", ["wilson", "newmark"])
def test_vehicles_on_two_lanes_take_the_compiled_step(method, monkeypatch):
    """Two lanes (two lane objects over one beam, the second with a longer approach): one
    fleet over both lanes' fleets (coupling.MERGE_LANES) takes the compiled step; the same run
    with a fleet per lane takes the stage-by-stage path. They agree to round-off, and the
    reference solver agrees with both."""
    from vbgen.coupled import coupling
    lane_a = BeamLane(SPAN, 2.0e9, 4000.0, n_el=12, approach=10.0, exit=EXIT)
    lane_b = BeamLane(SPAN, 2.0e9, 4000.0, n_el=12, approach=16.0, exit=EXIT)
    road = SinusoidalRoad(0.003, 3.1, phase=0.2)
    n = 700

    def fleet_run(merge, solver="fast"):
        monkeypatch.setattr(coupling, "MERGE_LANES", merge)
        vs = (_vehicles(lane_a, road, [6.0, 1.0], [16.0, 12.0])
              + _vehicles(lane_b, road, [9.0], [14.0]))
        C = 2e-4 * lane_a.K + 0.3 * lane_a.M
        system = CoupledSystem(lane_a.M, C, lane_a.K, [vs[0], vs[2], vs[1]])
        U = []
        log = run(system, make_integrator(method, DT), make_solver(solver), n,
                  record=lambda k, st, F: U.append(np.concatenate([st.u, np.concatenate(F)])))
        assert log.complete
        return np.array(U), log

    U_merged, log_m = fleet_run(True)
    U_lanes, log_l = fleet_run(False)
    U_ref, _ = fleet_run(True, "reference")
    assert log_m.timers["compiled_steps"] == n and log_l.timers["compiled_steps"] == 0
    _close(U_merged, U_lanes, 1e-11)
    _close(U_merged, U_ref)


from hypothesis import assume, given, settings, strategies as st  # noqa: E402


@settings(max_examples=12, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 2), st.floats(-60.0, 8.0), st.floats(8.0, 25.0)),
                min_size=1, max_size=5),
       st.sampled_from(["wilson", "newmark"]), st.booleans())
def test_random_streams_are_the_run_that_keeps_every_vehicle(spec, method, compiled):
    """Any stream (vehicle kinds, places on or before the approach, speeds, either integrator,
    either path): on a smooth road, the bridge's response equals the ordinary run whose lane
    has an approach long enough to hold every vehicle from t = 0, to 1e-8."""
    shift = 70.0
    kinds = [k for k, _, _ in spec]
    starts = [s for _, s, _ in spec]
    speeds = [u for _, _, u in spec]
    lane = BeamLane(SPAN, 2.0e9, 4000.0, n_el=12, approach=10.0, exit=EXIT)
    long_lane = BeamLane(SPAN, 2.0e9, 4000.0, n_el=12, approach=10.0 + shift, exit=EXIT + 60.0)

    def vehicles(on, offset):
        makers = [lambda: two_axle(6000.0, 9000.0, 4e5, 5e5, 8e3, 9e3, 1.6, 2.4, mc=40.0),
                  lambda: quarter_car(900.0, 80.0, 6e4, 2e3, 5e5, 300.0),
                  lambda: sprung_mass(1500.0, 3e5, 1e3)]
        return [Vehicle(f"v{i}", makers[k](), on, _Flat(), start=s + offset,
                        speed=SpeedLaw.constant(u))
                for i, (k, s, u) in enumerate(zip(kinds, starts, speeds))]

    n = 500
    # a contact on a deck end at a step time (within round-off) is on the deck in one frame
    # and off it in the other (s = start + d differs by round-off with the shift), and the
    # shape values jump there (eqs. 29-31): such a coincidence is no test of the stream
    for veh in vehicles(lane, 0.0):
        s = veh.start + veh.speed.at(0.0)[1] * DT * np.arange(n + 2)[:, None] + veh.cx[None, :]
        assume(np.min(np.abs(s - lane.bridge_start)) > 1e-6)
        assume(np.min(np.abs(s - lane.bridge_end)) > 1e-6)
    U_ref = _ordinary(long_lane, vehicles(long_lane, shift), n, method=method)
    U, log, members, _ = _stream(lane, vehicles(lane, 0.0), n, method=method,
                                 compiled=compiled)
    if np.max(np.abs(U_ref)) == 0.0:         # nobody reached the deck in the run
        assert np.max(np.abs(U)) == 0.0
        return
    _close(U, U_ref)


class _DeckBumps:
    """Bumps r(s) = h/2 (1 − cos 2π(s − s0)/λ) on [s0, s0 + n·λ] (the deck), level road
    elsewhere, with exact r′, r″: a vehicle waiting on the approach stays in static
    equilibrium, and on the deck a quarter car hops."""

    smooth = False

    def __init__(self, s0, h=0.03, wavelength=2.0, n=12):
        self.s0, self.h, self.wl, self.n = float(s0), h, wavelength, n
        self.length = np.inf

    def evaluate(self, s, track=None):
        s = np.atleast_1d(np.asarray(s, float))
        x = s - self.s0
        on = (x >= 0.0) & (x <= self.n * self.wl)
        k = 2.0 * np.pi / self.wl
        r = np.where(on, 0.5 * self.h * (1.0 - np.cos(k * x)), 0.0)
        dr = np.where(on, 0.5 * self.h * k * np.sin(k * x), 0.0)
        d2r = np.where(on, 0.5 * self.h * k * k * np.cos(k * x), 0.0)
        return r, dr, d2r


def _hoppers(lane, starts, speeds, offset=0.0):
    """Golden-car quarter cars (one tyre each, no contact mass: unilateral contact applies)
    over bumps on the deck of ``lane``."""
    road = _DeckBumps(lane.bridge_start + 4.0)
    return [Vehicle(f"q{i}", quarter_car(250.0 + 40.0 * i, 37.5, 15825.0, 1500.0, 163250.0, 0.0),
                    lane, road, start=s + offset, speed=SpeedLaw.constant(u))
            for i, (s, u) in enumerate(zip(starts, speeds))]


def _unilateral_pair(method, compiled, shift, starts, speeds, n, window=False):
    """The stream of quarter cars with contact: unilateral, and the ordinary run that keeps
    every car from t = 0 on a lane whose approach is ``shift`` longer (the bumps with the deck)."""
    lane = BeamLane(SPAN, 2.0e9, 4000.0, n_el=12, approach=10.0, exit=EXIT)
    long_lane = BeamLane(SPAN, 2.0e9, 4000.0, n_el=12, approach=10.0 + shift, exit=EXIT)
    C = 2e-4 * lane.K + 0.3 * lane.M
    integ = make_integrator(method, DT)
    U_ref, U = np.full((n + 1, lane.ndof), np.nan), np.full((n + 1, lane.ndof), np.nan)

    def rec_ref(k, st, F):
        U_ref[k] = st.u[: lane.ndof]

    ref = run(CoupledSystem(long_lane.M, C, long_lane.K,
                            _hoppers(long_lane, starts, speeds, shift)),
              integ, make_solver("fast"), n, record=rec_ref, contact="unilateral")
    members = plan_stream(_hoppers(lane, starts, speeds), DT, n)

    def recorder(system, active):
        def record(k, st, F):
            U[k] = st.u[: lane.ndof]
        return record

    # window: no memory for the whole G, a window of one graph step that moves with the cars
    solver = (make_solver("fast", memory_limit=0, window_hops=1) if window
              else make_solver("fast"))
    log = run_stream(lane.M, C, lane.K, members, integ, solver, n,
                     recorder=recorder, compiled_step=compiled, contact="unilateral")
    assert ref.complete and log.complete and not np.isnan(U).any()
    if window:
        assert solver.windowed and solver.timers.window_moves > 3
    return U, U_ref, log, ref, members


def _flights(events):
    """(vehicle, tyre, separation time, landing time) of every flight, in order."""
    out, up = [], {}
    for e in events:
        key = (e["vehicle"], e["tyre"])
        if e["kind"] == "separation":
            up[key] = e["t"]
        else:
            out.append((*key, up.pop(key), e["t"]))
    return sorted(out)


@pytest.mark.parametrize("method, compiled, window", [
    ("wilson", True, False), ("wilson", False, False), ("newmark", True, False),
    ("newmark", False, False), ("wilson", True, True), ("newmark", True, True)])
def test_unilateral_contact_carries_over_the_cuts(method, compiled, window):
    """Quarter cars that hop over bumps on the deck, joining from the approach and leaving one
    after another, with contact: unilateral: the stream equals the ordinary run that keeps every
    car (response to 1e-8; the same flights, to 1e-9 s), and some car is in the air at a cut, so
    that its tyre's set, flight and landing are carried from one stretch into the next; also
    with G over a moving window."""
    shift, n = 40.0, 900
    starts, speeds = [6.0, -2.0, -14.0], [19.0, 21.0, 20.0]
    U, U_ref, log, ref, members = _unilateral_pair(method, compiled, shift, starts, speeds, n,
                                                   window)
    _close(U, U_ref)
    got, want = _flights(log.contact["events"]), _flights(ref.contact["events"])
    assert len(want) >= 3 and [g[:2] for g in got] == [w[:2] for w in want]
    assert np.allclose([g[2:] for g in got], [w[2:] for w in want], rtol=0.0, atol=1e-9)
    assert log.contact["separations"] == ref.contact["separations"]
    assert log.contact["largest_landing_force_N"] == pytest.approx(
        ref.contact["largest_landing_force_N"], rel=1e-8)
    cuts = sorted({m.join * DT for m in members} | {m.leave * DT for m in members}) 
    assert any(a < c < b for _, _, a, b in got for c in cuts if 0 < c < n * DT), (got, cuts)
    assert log.stretches >= 4
