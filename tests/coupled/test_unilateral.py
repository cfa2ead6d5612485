"""Unilateral tyre contact (docs/contact.md): a wheel that hops off a road bump.

References written here, independently of vbgen's code: an event-driven integration
(``scipy.integrate.solve_ivp``, events at the tyre force = 0 and at the force's first peak
after landing) of a quarter car on a rigid road and of a quarter car + the lowest modes
φ_n(x) = sin(nπx/L) of a simply supported beam. vbgen runs the same car (the MatrixVehicle of
_vbfakes) over the same bump, on the ground and on the Hermite beam of _vbfakes.
"""

import math

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.integrate import solve_ivp

from _vbfakes import BeamLane, quarter_car
from vbgen.coupled.coupling import CoupledSystem, GroundLane, SpeedLaw, Vehicle, run
from vbgen.errors import InputError
from vbgen.solve.integrators import make_integrator
from vbgen.solve.solvers import make_solver

G = 9.81
MS, MU, KS, CS, KT = 250.0, 37.5, 15825.0, 1500.0, 163250.0    # the Golden Car, ms = 250 kg
FST = (MS + MU) * G
V = 20.0                     # m/s
H, LB, S0 = 0.05, 1.0, 4.0   # bump height, length (m) and where it starts (from the car's start)
# the beam: a light, flexible span (f1 ≈ 1.8 Hz), so that it takes part in the hop
LBEAM, EI, MUB = 20.0, 1.0e8, 500.0
T_END = 0.33                 # the hop: off at 0.24 s, back at 0.29 s, the peak after


class Bump:
    """r(s) = H/2 (1 − cos 2π(s − s0)/LB) on [s0, s0 + LB], 0 elsewhere, with exact r′, r″
    (the roughness ``evaluate`` interface)."""

    smooth = False

    def __init__(self, s0):
        self.s0 = float(s0)
        self.length = math.inf

    def evaluate(self, s, track=None):
        s = np.atleast_1d(np.asarray(s, float))
        x = s - self.s0
        on = (x >= 0.0) & (x <= LB)
        k = 2.0 * math.pi / LB
        r = np.where(on, 0.5 * H * (1.0 - np.cos(k * x)), 0.0)
        dr = np.where(on, 0.5 * H * k * np.sin(k * x), 0.0)
        d2r = np.where(on, 0.5 * H * k * k * np.cos(k * x), 0.0)
        return r, dr, d2r


def _road(x):
    """(r, r′) of the bump at distance x from the car's start (scalar)."""
    r, dr, _ = Bump(S0).evaluate(x)
    return float(r[0]), float(dr[0])


def reference(n_modes: int):
    """(separation time, landing time, peak landing force, closing speed of the tyre at the
    landing) of the first hop, by solve_ivp with events; ``n_modes`` = 0: rigid road; else the
    car starts at the beam's left support."""
    om = np.array([(n * math.pi / LBEAM) ** 2 * math.sqrt(EI / MUB) for n in range(1, n_modes + 1)])
    mmod = MUB * LBEAM / 2.0

    n = np.arange(1, n_modes + 1)

    def kin(t, y):
        """(Z, Ż, φ(x)) of the road under the tyre: the bump plus the beam."""
        x = V * t
        r, dr = _road(x)
        eta, etad = y[4: 4 + n_modes], y[4 + n_modes:]
        phi = np.sin(n * math.pi * x / LBEAM)
        dphi = n * math.pi / LBEAM * np.cos(n * math.pi * x / LBEAM)
        return r + phi @ eta, V * dr + phi @ etad + V * (dphi @ eta), phi

    def force(t, y):          # total tyre force (no tyre damping in the Golden Car)
        return FST - KT * (y[2] - kin(t, y)[0])

    def rhs(t, y, air):
        zs, vs, zw, vw = y[:4]
        F = 0.0 if air else force(t, y)
        fs = KS * (zs - zw) + CS * (vs - vw)
        out = np.empty_like(y)
        out[0], out[2] = vs, vw
        out[1] = -fs / MS
        out[3] = (fs + F - FST) / MU
        phi = kin(t, y)[2]
        out[4: 4 + n_modes] = y[4 + n_modes:]
        # the beam carries F at the contact (downwards); u = 0 is the unloaded beam
        out[4 + n_modes:] = -om ** 2 * y[4: 4 + n_modes] - F * phi / mmod
        return out

    def phase(t0, y0, air, events, t1=T_END + 0.1):
        return solve_ivp(rhs, (t0, t1), y0, args=(air,), events=events, method="DOP853",
                         rtol=1e-11, atol=1e-13, max_step=2e-4)

    def leaves(t, y, air):
        return force(t, y)
    leaves.terminal, leaves.direction = True, -1

    def lands(t, y, air):
        return force(t, y)
    lands.terminal, lands.direction = True, 1

    def peak(t, y, air):      # dF/dt = kt (Ż − ż_w) = 0 after landing: the first maximum
        return KT * (kin(t, y)[1] - y[3])
    peak.terminal, peak.direction = True, -1

    y0 = np.zeros(4 + 2 * n_modes)
    a = phase(0.0, y0, False, [leaves])
    t_sep = float(a.t_events[0][0])
    b = phase(t_sep, a.y_events[0][0], True, [lands])
    t_land, y_land = float(b.t_events[0][0]), b.y_events[0][0]
    c = phase(t_land, y_land, False, [peak])
    t_pk, y_pk = float(c.t_events[0][0]), c.y_events[0][0]
    return t_sep, t_land, force(t_pk, y_pk), abs(kin(t_land, y_land)[1] - y_land[3])


def vbgen_hop(dt, beam: bool, solver="fast", method="wilson", **kw):
    """vbgen's run: the car over the bump with contact: unilateral; returns (log, forces)."""
    if beam:
        lane = BeamLane(LBEAM, EI, MUB, n_el=40, approach=10.0, exit=20.0)
        start = lane.bridge_start
        M, K = lane.M, lane.K
        C = 0 * M
    else:
        lane, start = GroundLane(), 0.0
        M, C, K = sp.identity(1), sp.csc_matrix((1, 1)), sp.identity(1)
    veh = Vehicle("qc", quarter_car(MS, MU, KS, CS, KT, 0.0), lane, Bump(start + S0),
                  start=start, speed=SpeedLaw.constant(V))
    system = CoupledSystem(M, C, K, [veh])
    F = []
    log = run(system, make_integrator(method, dt), make_solver(solver),
              int(round(T_END / dt)), record=lambda k, st, f: F.append(f[0][0]),
              contact="unilateral", **kw)
    return log, np.array(F)


def first_hop(log):
    ev = log.contact["events"]
    sep = next(e for e in ev if e["kind"] == "separation")
    land = next(e for e in ev if e["kind"] == "landing")
    return sep["t"], land["t"], land["landing_force"], land["flight_time"]


@pytest.mark.parametrize("beam, method", [(False, "wilson"), (True, "wilson"),
                                          (False, "newmark")],
                         ids=["rigid_road", "ss_beam", "rigid_road_newmark"])
def test_hop_matches_event_driven_reference(beam, method):
    """Flight time, landing time and peak landing force within 1 % of the event-driven
    reference; the errors fall as Δt halves (first order: the event is located to a step).
    With Wilson-θ (checked at t_n + θΔt, the event kept in the step whose set it changed) an
    event time is off by up to (θ − 1)Δt, so there each event lies within Δt of the reference
    and the peak force's error falls as Δt halves. Recorded forces: never tensile with Newmark (checked at t_{n+1}); with Wilson-θ (checked
    at t_n + θΔt) a tensile record only within (θ − 1)Δt of a landing, of at most
    k_t·(θ − 1)Δt·(the reference's closing speed at the landing), +5 % (docs/contact.md)."""
    t_sep, t_land, f_peak, v_close = reference(20 if beam else 0)
    wilson = method == "wilson"
    flight = t_land - t_sep
    errs = []
    for dt in (4e-4, 2e-4, 1e-4):
        log, F = vbgen_hop(dt, beam, method=method)
        assert log.complete, log.stop_reason
        s, l, fp, fl = first_hop(log)
        if not wilson:
            assert F.min() >= 0.0                   # never tensile
        else:
            assert F.min() >= -1.05 * KT * 0.4 * dt * v_close, (F.min(), dt)
            assert abs(s - t_sep) <= dt and abs(l - t_land) <= dt, (s, t_sep, l, t_land, dt)
        e = (abs(fl - flight) / flight, abs(l - t_land) / t_land, abs(fp - f_peak) / f_peak)
        print(f"dt = {dt:g}: flight {fl:.5f} (ref {flight:.5f}), landing {l:.5f} "
              f"(ref {t_land:.5f}), peak {fp:.1f} N (ref {f_peak:.1f} N), rel. errors {e}")
        errs.append(e)
    errs = np.array(errs)
    assert np.all(errs[-1] < 0.01), errs[-1]
    ratio = errs[0, 2] / errs[-1, 2] if wilson else errs[0].sum() / errs[-1].sum()
    print("error ratio over two halvings:", ratio)
    assert ratio > 2.0


def test_fast_and_reference_solvers_agree_through_a_hop():
    """The fast solver (vehicle inverse replaced, bridge factorisation kept) and the reference
    solver (whole system assembled each step) give the same hop on the beam, to 1e-9."""
    lf, Ff = vbgen_hop(4e-4, True)
    lr, Fr = vbgen_hop(4e-4, True, solver="reference")
    assert lf.contact["separations"] == lr.contact["separations"] >= 1
    assert np.max(np.abs(Ff - Fr)) < 1e-9 * FST


@pytest.mark.parametrize("method", ["wilson", "newmark"])
def test_quiet_steps_equal_the_general_loop(monkeypatch, method):
    """A step with every tyre on the road takes a short path (UnilateralContact._quiet_step;
    Wilson-θ's check at t + θΔt and the update in one compiled call). With it
    switched off every step goes through the general loop. Both give the same hop (events,
    recorded forces), and the short path took every step it could."""
    from vbgen.coupled.contact import UnilateralContact
    calls = {"quiet": 0, "declined": 0}
    original = UnilateralContact._quiet_step

    def counted(self, *a):
        new = original(self, *a)
        calls["quiet" if new is not None else "declined"] += 1
        return new

    monkeypatch.setattr(UnilateralContact, "_quiet_step", counted)
    fast_log, fast_F = vbgen_hop(4e-4, True, method=method)
    n_steps = len(fast_F)
    monkeypatch.setattr(UnilateralContact, "_quiet_step", lambda self, *a: None)
    slow_log, slow_F = vbgen_hop(4e-4, True, method=method)
    # declined: only the steps whose check lifts a tyre; the flights and the landings up to
    # their force peaks go around it (≈ 200 of the 826 steps here)
    assert calls["declined"] == fast_log.contact["separations"] >= 1
    assert calls["quiet"] > 0.7 * n_steps
    np.testing.assert_allclose(fast_F, slow_F, rtol=0, atol=1e-9 * FST)
    assert fast_log.contact["min_recorded_force_N"] == pytest.approx(
        slow_log.contact["min_recorded_force_N"], rel=1e-9, abs=1e-6)
    for a, b in zip(fast_log.contact["events"], slow_log.contact["events"], strict=True):
        assert a.keys() == b.keys()
        for k in a:
            if isinstance(a[k], float):
                assert abs(a[k] - b[k]) <= 1e-9 * max(abs(b[k]), 1.0), (k, a[k], b[k])
            else:
                assert a[k] == b[k]


def test_iterations_settle_and_a_limit_of_one_stops_the_run():
    """A hop needs a second solve at its separation and at its landing (and at no other
    step); with max_iterations = 1 the run stops at the separation, marked incomplete."""
    log, F = vbgen_hop(4e-4, False)
    it = log.contact["iterations"]
    assert log.complete and it["max"] <= it["limit"] == 20
    assert it["steps_iterated"] == log.contact["separations"] + log.contact["landings"] >= 2
    assert it["max"] == 2
    stop, _ = vbgen_hop(4e-4, False, max_iterations=1)
    assert not stop.complete
    assert "did not settle in 1 iterations" in stop.stop_reason and "qc/tyre" in stop.stop_reason
    t_sep = first_hop(log)[0]
    # stopped in the separation's step: the one whose check, at t_n + θΔt (Wilson-θ, θ = 1.4),
    # is the first after the separation
    assert stop.steps_done == int((t_sep - 0.4 * 4e-4) / 4e-4)


EXAMPLE = __import__("pathlib").Path(__file__).resolve().parents[2] / "examples" / "sprung_mass_beam"


def _scenario(tmp_path, contact_text: str):
    """The sprung-mass example with a ``contact:`` line, as a file in tmp_path (its line is
    the file's last)."""
    text = (EXAMPLE / "scenario.yaml").read_text()
    text = text.replace("bridge: bridge.yaml", f"bridge: {EXAMPLE / 'bridge.yaml'}")
    text = text.replace("../../vehicles/", f"{EXAMPLE.parents[1] / 'vehicles'}/")
    path = tmp_path / "scenario.yaml"
    path.write_text(text + "\n" + contact_text + "\n")
    return path, len(path.read_text().splitlines())


def test_unilateral_without_separation_equals_linear(tmp_path):
    """No tyre leaves the road on the sprung-mass example: every recorded history of the
    unilateral run equals the linear run's to 1e-12 (relative to its largest value)."""
    from vbgen import simulate
    runs = {}
    for model in ("linear", "unilateral"):
        path, _ = _scenario(tmp_path, f"contact: {model}")
        runs[model] = simulate(path, progress=False)
    lin, uni = runs["linear"], runs["unilateral"]
    assert uni.summary["contact"]["separations"] == 0 and lin.summary["contact"] == {"model": "linear"}
    assert uni.summary["contact"]["iterations"]["max"] == 1
    for name, var in lin.dataset.data_vars.items():
        if var.dtype.kind == "f":
            a, b = var.values, uni.dataset[name].values
            scale = max(float(np.max(np.abs(a))), 1e-300)
            assert np.max(np.abs(a - b)) <= 1e-12 * scale, name


@pytest.mark.parametrize("text, what", [
    ("contact: elastic", "unknown contact model 'elastic'"),
    ("contact: 3", "unknown contact model 3"),
    ("contact: {model: unilateral, max_iterations: 0}", "max_iterations"),
    ("contact: {model: unilateral, tolerance: 1}", "unknown key 'tolerance'"),
])
def test_bad_contact_values_are_refused_with_file_and_line(tmp_path, text, what):
    path, line = _scenario(tmp_path, text)
    from vbgen.study.scenario import load_scenario
    with pytest.raises(InputError) as err:
        load_scenario(path)
    msg = str(err.value)
    assert what in msg and f"{path}:{line}" in msg and "Fix:" in msg, msg


TING_KAU = EXAMPLE.parent / "ting_kau"


def _ting_kau_80(method: str):
    """The Ting Kau case-study run at 80 km/h, roughness seed 1 (study.yaml's axis values),
    with contact: unilateral, shortened to its first two trucks and 2.5 s; summary.json's
    contact entry and completeness."""
    from vbgen import simulate
    from vbgen.yamlio import load_yaml
    d = load_yaml(TING_KAU / "scenario.yaml").plain()
    d["bridge"] = str(TING_KAU / "bridge.yaml")
    d["vehicles"] = d["vehicles"][:2]
    for v in d["vehicles"]:
        v["vehicle"] = str((TING_KAU / v["vehicle"]).resolve())
        v["speed_kmh"] = 80
    d["roughness"]["seed"] = 1
    d["contact"] = "unilateral"
    d["end"] = {"time": 2.5}
    d["outputs"] = {"points": d["outputs"]["points"], "contact_forces": True}
    d["integrator"] = ({"method": "wilson", "theta": 1.4, "dt": 0.02} if method == "wilson"
                       else {"method": "newmark", "dt": 0.02})
    res = simulate(d, base_dir=TING_KAU, progress=False)
    _check_tensile_record_is_said(res)
    s = res.summary
    return s["complete"], s.get("error"), s["contact"]


def _check_tensile_record_is_said(res):
    """The smallest recorded force of the contact histories (read here from the dataset) is
    the summary's min_recorded_force_N when below zero, and then the run warns with it; a run
    whose record never turns tensile (Newmark) reports 0 and does not warn."""
    low = min(0.0, float(np.min(res.dataset["contact_force"].values)))
    c = res.summary["contact"]
    assert c["min_recorded_force_N"] == pytest.approx(low, rel=1e-12, abs=1e-9)
    said = [w for w in res.summary["warnings"] if "unilateral contact under Wilson-theta" in w]
    assert bool(said) == (low < 0.0), (low, said)


def test_wilson_grazing_tyre_settles_on_the_ting_kau_run():
    """Regression (Wilson-θ checked at t_{n+1} cycled here: truck2's front tyres flipped at
    every solve and the run stopped at t = 1.92 s). Checked where the step solves, every step
    settles in at most two solves, and the rear-axle hop of truck1 near t = 0.97 s is found
    within one step (0.02 s) of a second integrator's (Newmark, checked at t_{n+1})."""
    done, err, c = _ting_kau_80("wilson")
    assert done, err
    assert c["iterations"]["max"] <= 2
    ok_n, err_n, cn = _ting_kau_80("newmark")
    assert ok_n, err_n

    def first(events):
        return next(e["t"] for e in events if e["kind"] == "separation"
                    and e["vehicle"] == "truck1" and e["tyre"] == "contact5_left")
    assert abs(first(c["events"]) - first(cn["events"])) <= 0.02
