"""A scenario's traffic stream run end to end (vbgen.study.traffic_run, docs/traffic.md).

References: an ordinary scenario run of the same vehicle (vbgen.study.simulate without
traffic), which must give the stream's bridge response shifted by the vehicle's join time (a
smooth road: the vehicle waits on the approach in static equilibrium either way); the
reference solver on the same stream (assemble and factorise the whole system every step); and
the replay of the run's own traffic.csv, which must give the same histories bit for bit.
"""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from vbgen.errors import InputError
from vbgen.study.simulate import simulate

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
BRIDGE = str(EXAMPLES / "cable_stayed_small" / "bridge.yaml")
TRUCK = "vbgen_generated.two_axle_truck"
TRAILER = "vbgen_generated.tractor_trailer"
OUTPUTS = {"bridge": [{"name": "mid", "node": 25, "dof": "uz"},
                      {"name": "quarter", "lane": "east", "s": 130.0}],
           "members": [{"name": "stay", "element": "stay_T1s52R", "components": ["N"]}]}


def _traffic(seed=3, duration=14.0):
    return {"seed": seed, "duration": duration,
            "mix": [{"name": "truck", "module": TRUCK, "share": 0.6},
                    {"name": "semi", "module": TRAILER, "share": 0.4}],
            "lanes": [{"lane": "east", "direction": "forward",
                       "headway": {"distribution": "exponential", "mean": 4.0, "min": 1.5},
                       "speed_kmh": {"distribution": "normal", "mean": 70, "sd": 8,
                                     "min": 50, "max": 90}},
                      {"lane": "west", "direction": "reverse",
                       "headway": {"distribution": "uniform", "min": 3.0, "max": 6.0},
                       "speed_kmh": 60}]}


def _scenario(tmp_path, traffic, end=None, **extra):
    sc = {"bridge": BRIDGE, "traffic": traffic, "integrator": {"method": "wilson", "dt": 0.01},
          "end": end or {"time": 20.0}, "outputs": OUTPUTS, **extra}
    return sc


def test_a_two_way_stream_runs_and_says_what_happened(tmp_path):
    res = simulate(_scenario(tmp_path, _traffic()), base_dir=tmp_path, progress=False)
    s = res.summary
    assert s["complete"] is True
    t = s["traffic"]
    assert t["vehicles"] >= 4 and t["in_run"] == t["vehicles"]
    assert t["stretches"] > 2 and 1 <= t["most_vehicles_at_once"] <= t["vehicles"]
    assert set(res.files) == {"traffic.csv", "traffic_vehicles.csv", "rainflow.csv"}
    mid = res.dataset["bridge_displacement"].sel(bridge_output="mid").values
    dist = t["responses"]["mid"]["distribution"]
    assert dist["min"] == pytest.approx(np.min(mid)) and dist["max"] == pytest.approx(np.max(mid))
    assert dist["percentiles"]["p50"] == pytest.approx(np.median(mid))
    assert t["responses"]["stay.N"]["rainflow"]["max_range"] <= (
        s["outputs"]["stay.N"]["range"] * (1 + 1e-12))
    written = res.write(tmp_path / "out")
    assert (tmp_path / "out" / "traffic.csv") in written
    lines = (tmp_path / "out" / "traffic_vehicles.csv").read_text().splitlines()
    assert len(lines) == t["vehicles"] + 1
    json.loads((tmp_path / "out" / "summary.json").read_text())


def test_the_stream_agrees_with_the_reference_solver(tmp_path):
    sc = _scenario(tmp_path, _traffic(seed=5, duration=8.0), end={"time": 12.0})
    fast = simulate(sc, base_dir=tmp_path, progress=False)
    ref = simulate(sc, base_dir=tmp_path, progress=False, solver="reference")
    for var in ("bridge_displacement", "bridge_acceleration"):
        a, b = fast.dataset[var].values, ref.dataset[var].values
        assert np.max(np.abs(a - b)) <= 1e-8 * np.max(np.abs(b))
    a = fast.dataset["force"].values - fast.dataset["force_dead"].values
    b = ref.dataset["force"].values - ref.dataset["force_dead"].values
    assert np.max(np.abs(a - b)) <= 1e-8 * np.max(np.abs(b))


def test_a_replayed_stream_is_the_same_run(tmp_path):
    first = simulate(_scenario(tmp_path, _traffic()), base_dir=tmp_path, progress=False)
    (tmp_path / "stream.csv").write_text(first.files["traffic.csv"])
    replay = {"mix": _traffic()["mix"], "replay": "stream.csv"}
    again = simulate(_scenario(tmp_path, replay), base_dir=tmp_path, progress=False)
    assert again.files["traffic.csv"] == first.files["traffic.csv"]
    np.testing.assert_array_equal(again.dataset["bridge_displacement"].values,
                                  first.dataset["bridge_displacement"].values)


def test_one_vehicle_of_a_stream_is_the_ordinary_run_shifted_by_its_join_time(tmp_path):
    import vbgen_generated.two_axle_truck as mod
    cx, _ = mod.contact_positions(np.array(mod.PARAM_DEFAULTS, float))
    front, span = float(np.max(cx)), float(np.ptp(cx))
    u, t_e, dt = 20.0, 0.37, 0.01
    # written by hand: the replay format of docs/traffic.md
    (tmp_path / "one.csv").write_text(
        "id,type,lane,direction,offset_m,entry_time_s,speed_m_s,gross_weight_N,slowed,"
        f"delayed,parameters\n0,truck,east,forward,0.0,{t_e!r},{u!r},,false,false,{{}}\n")
    mix = [{"name": "truck", "module": TRUCK, "share": 1.0}]
    outputs = {"bridge": OUTPUTS["bridge"]}
    stream = simulate({"bridge": BRIDGE, "traffic": {"mix": mix, "replay": "one.csv"},
                       "integrator": {"method": "wilson", "dt": dt}, "end": {"time": 16.0},
                       "outputs": outputs}, base_dir=tmp_path, progress=False)
    join = math.ceil((t_e + span / u) / dt - 1e-9)       # the rear contact on the lane
    start = -front + u * (join * dt - t_e)               # the vehicle origin then
    n = 1600 - join
    ordinary = simulate({"bridge": BRIDGE, "static_run": False,
                         "vehicles": [{"module": TRUCK, "lane": "east", "start": start,
                                       "speed": u}],
                         "integrator": {"method": "wilson", "dt": dt}, "end": {"time": n * dt},
                         "outputs": outputs}, base_dir=tmp_path, progress=False)
    a = stream.dataset["bridge_displacement"].values
    b = ordinary.dataset["bridge_displacement"].values
    assert b.shape[0] == n + 1
    assert np.max(np.abs(b)) > 1e-4                           # the truck crossed the deck
    assert np.all(a[:join + 1] == 0.0)                        # nothing before it joined
    assert np.max(np.abs(a[join:] - b)) <= 1e-8 * np.max(np.abs(b))


def test_what_a_stream_cannot_take_is_refused_with_the_place(tmp_path):
    sc = _scenario(tmp_path, _traffic(), static_run=True,
                   vehicles=[{"module": TRUCK, "lane": "east", "start": 5.0, "speed": 10.0}])
    sc["outputs"] = {**OUTPUTS, "vehicle": {"name": "x"}}
    with pytest.raises(InputError) as exc:
        simulate(sc, base_dir=tmp_path, progress=False)
    text = str(exc.value)
    for words in ("both 'vehicles' and 'traffic'", "'static_run' is not available",
                  "outputs.vehicle is not available"):
        assert words in text


def test_a_stream_with_unilateral_contact_agrees_with_the_reference_solver(tmp_path):
    """Trucks and tractor–trailers hopping on a class D road in a two-way stream with
    contact: unilateral: the fast solver (its compiled step while every tyre is down) and the
    reference solver give the same run (1e-8), and the summary counts the whole stream's
    separations and landings."""
    sc = _scenario(tmp_path, _traffic(seed=5, duration=8.0), end={"time": 12.0},
                   contact="unilateral",
                   roughness={"psd": "iso8608", "class": "D", "length": 1024, "points": 8192,
                              "seed": 2})
    fast = simulate(sc, base_dir=tmp_path, progress=False)
    ref = simulate(sc, base_dir=tmp_path, progress=False, solver="reference")
    assert fast.summary["complete"] and ref.summary["complete"]
    assert fast.summary["traffic"]["stretches"] > 2
    for var in ("bridge_displacement", "bridge_acceleration"):
        a, b = fast.dataset[var].values, ref.dataset[var].values
        assert np.max(np.abs(a - b)) <= 1e-8 * np.max(np.abs(b))
    c, cr = fast.summary["contact"], ref.summary["contact"]
    assert c["model"] == "unilateral" and c["separations"] > 10
    assert (c["separations"], c["landings"]) == (cr["separations"], cr["landings"])
    assert len(c["events"]) == c["separations"] + c["landings"]
    # a tyre in the air carries nothing: no recorded tensile force beyond the Wilson-θ
    # extrapolation the summary states
    low = fast.summary["traffic"]["min_contact_force_N"]
    assert low >= c["min_recorded_force_N"] - 1e-6 * abs(c["min_recorded_force_N"])


def test_unilateral_contact_checks_each_type_of_a_stream(tmp_path):
    """contact: unilateral on a stream whose mix has a vehicle with a contact mass is refused,
    naming the type (one realised vehicle of each type is checked)."""
    from types import SimpleNamespace

    from vbgen.study.scenario import _contact_vehicles
    from vbgen.yamlio import load_yaml_text

    def vehicle(name, mc):
        return SimpleNamespace(name=name, contact_names=["front"], nc=1, Kcc=[[5e5]],
                               Ccc=[[1e3]], Mc=[mc], Cvc=np.array([[-1e3]]))

    traffic = SimpleNamespace(rows=[SimpleNamespace(type=t) for t in ("car", "van", "van")],
                              vehicles=[vehicle("car_0", 0.0), vehicle("van_1", 40.0),
                                        vehicle("van_2", 40.0)])
    root = load_yaml_text("bridge: b.yaml\ncontact: unilateral\n", "sc.yaml")
    with pytest.raises(InputError) as exc:
        _contact_vehicles(("unilateral", 20), [], root, "sc.yaml", traffic)
    text = str(exc.value)
    assert "sc.yaml:2" in text and "traffic type 'van'" in text and "contact mass" in text
    assert "'car'" not in text and text.count("traffic type") == 1
    assert _contact_vehicles(("linear", 20), [], root, "sc.yaml", traffic) == ("linear", 20)


def test_a_stream_on_two_lanes_takes_the_compiled_step(tmp_path, monkeypatch):
    """vbgen's own lanes (compiled kinematics per lane) in one fleet: the compiled step, the
    same numbers as one fleet per lane on the stage-by-stage path."""
    from vbgen.coupled import coupling
    sc = _scenario(tmp_path, _traffic(seed=3, duration=14.0), end={"time": 20.0})
    merged = simulate(sc, base_dir=tmp_path, progress=False)
    monkeypatch.setattr(coupling, "MERGE_LANES", False)
    lanes = simulate(sc, base_dir=tmp_path, progress=False)
    from vbgen.study.scenario import load_scenario
    members = load_scenario(sc, base_dir=tmp_path).traffic.members
    busy = sum(any(m.join <= k < m.leave for m in members)
               for k in range(merged.summary["steps"]))
    lanes_at_once = sum(len({m.vehicle.lane.name for m in members if m.join <= k < m.leave}) > 1
                        for k in range(merged.summary["steps"]))
    assert lanes_at_once > 100            # the two lanes are loaded together for a while
    assert merged.summary["timers"]["compiled_steps"] == busy     # every step with a vehicle
    assert lanes.summary["timers"]["compiled_steps"] == busy - lanes_at_once
    for var in ("bridge_displacement", "bridge_acceleration", "force"):
        a, b = merged.dataset[var].values, lanes.dataset[var].values
        assert np.max(np.abs(a - b)) <= 1e-9 * np.max(np.abs(b))
