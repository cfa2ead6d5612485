"""examples/bump_at_joint: the tractor-trailer over a settled approach slab and a stepped
expansion joint, unilateral contact, and the sweep over the joint's height difference h.

A reduced version of the example: the sweep file's runs at the smallest and the largest h
(through the sweep loader and its expansion, so the axis path into the events list is the one
shipped), each cut at T_END, plus the h = 0 road without the slab against the smooth road.
Six short runs of the 17-DOF truck on the 30 m 3D beam.
"""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pytest

import vbgen
from vbgen.study.scenario import load_scenario
from vbgen.study.sweep import expand, load_sweep

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "bump_at_joint"
AXIS = "roughness.events[1].step"
#: s: past the midspan maxima of the full example's dynamic (1.78 s) and static (1.90 s) runs
#: and past every separation of its largest h (the last landing at 1.66 s)
T_END = 2.0
#: lane stations (m) of the deck of examples/ss_beam_3d on lane1 (approach 50 m, span 30 m)
DECK = (50.0, 80.0)


def _shortened(scenario: dict) -> dict:
    out = copy.deepcopy(scenario)
    out["end"] = {"time": T_END}
    return out


@pytest.fixture(scope="module")
def spec():
    """The example's sweep file, loaded with the sweep loader."""
    return load_sweep(EXAMPLE / "sweep.yaml")


@pytest.fixture(scope="module")
def runs(spec):
    """h → (the run's scenario dict, its Results) at the sweep's smallest and largest h."""
    by_h = {r.inputs[AXIS]: r for r in expand(spec)}
    out = {}
    for h in (min(by_h), max(by_h)):
        sc = _shortened(by_h[h].scenario)
        out[h] = (sc, vbgen.simulate(sc, base_dir=spec.base_dir, progress=False))
    return out


def test_example_files_load(spec):
    """The scenario and the sweep load; the sweep varies the joint's step from 0 to ≥ 30 mm,
    and every run of it is a valid scenario with that step (the rest unchanged)."""
    sc = load_scenario(EXAMPLE / "scenario.yaml")
    assert sc.t_end > 3.0 and not sc.roughness.smooth
    runs = expand(spec)
    heights = [r.inputs[AXIS] for r in runs]
    assert len(runs) == 6 and min(heights) == 0.0 and max(heights) >= 0.03
    for r in runs:
        events = r.scenario["roughness"]["events"]
        assert events[1]["type"] == "joint" and events[1]["step"] == r.inputs[AXIS]
        assert r.scenario["contact"] == "unilateral"


# -- the analytic road of docs/roughness.md ("Events"), written here from the table ------------

def _S(x):
    """S(x) = 10x³ − 15x⁴ + 6x⁵ on [0, 1], 0 below, 1 above."""
    x = np.clip(x, 0.0, 1.0)
    return 10 * x**3 - 15 * x**4 + 6 * x**5


def _I(x):
    """I = ∫₀ˣ S: 0 below 0, 5x⁴/2 − 3x⁵ + x⁶ on [0, 1], x − 1/2 above 1."""
    xc = np.clip(x, 0.0, 1.0)
    return np.where(x > 1.0, x - 0.5, 2.5 * xc**4 - 3 * xc**5 + xc**6)


def _E(s, c, a):
    return _S((s - c) / a + 0.5)


def _ramp(s, start, length, a):
    """The unit ramp over [start, start + length] with corners rounded over a."""
    return a / length * (_I((s - start) / a + 0.5) - _I((s - start - length) / a + 0.5))


def _joint(s, c, a, gap, step, radius):
    depth = gap**2 / (8.0 * radius)
    return step * _E(s, c, a) - depth * _S(1.0 - 2.0 * np.abs(s - c) / max(gap, a))


def _settlement_start(s, c, a, d, length):
    return -d * (_ramp(s, c - length, length, a) - _E(s, c, a))


def _road(block: dict, s: np.ndarray) -> np.ndarray:
    """r(s) of the example's three events (slab at the deck start, two joints)."""
    a = block["transition"]
    slab, j1, j2 = block["events"]
    assert (slab["type"], j1["type"], j2["type"]) == ("settlement", "joint", "joint")
    return (_settlement_start(s, DECK[0], a, slab["depth"], slab["length"])
            + _joint(s, DECK[0] + j1["offset"], a, j1["gap"], j1["step"], j1["tyre_radius"])
            + _joint(s, DECK[1] + j2["offset"], a, j2["gap"], j2["step"], j2["tyre_radius"]))


def test_contacts_see_the_analytic_joint_and_slab(runs, spec):
    """(a) The road under every tyre, at the stations the run recorded (front-contact station
    minus the contact's distance behind it), over the slab and both joints: the table the
    contact kinematics read equals the closed forms of docs/roughness.md within 1e-10 m (its
    error_bound() is 7e-15 m for these events, whose edges fall on table nodes; the joint's
    dip is 0.9 mm)."""
    h = max(runs)
    scenario, res = runs[h]
    ds = res.dataset
    front = ds["vehicle_position"].values[:, 0]
    cx = ds["contact_x"].values
    names = [str(c) for c in ds["contact"].values]
    s = front[:, None] - (cx.max() - cx)[None, :]
    sc = load_scenario(scenario, base_dir=spec.base_dir)
    road = sc.vehicles[0].roughness
    checked = 0
    for j, name in enumerate(names):
        sj = s[:, j]
        near = sj[(sj > DECK[0] - 7.0) & (sj < DECK[0] + 1.0) | (np.abs(sj - DECK[1]) < 1.0)]
        track = "left" if name.endswith("_left") else "right"
        got = road.evaluate(near, track)[0]
        np.testing.assert_allclose(got, _road(scenario["roughness"], near), rtol=0, atol=1e-10)
        checked += near.size
    assert checked > 1000
    # by hand: level before the slab; h on the deck a little past the joint (the slab's step
    # back up cancels its sag there); at the end joint, h less its dip g²/(8R) = 0.9 mm
    j2 = scenario["roughness"]["events"][2]
    r = road.evaluate(np.array([DECK[0] - 7.0, DECK[0] + 0.2, DECK[1]]), "right")[0]
    np.testing.assert_allclose(r, [0.0, h, h - j2["gap"] ** 2 / (8 * j2["tyre_radius"])],
                               rtol=0, atol=1e-9)


def test_level_joint_without_slab_is_the_smooth_road(spec):
    """(b) h = 0 and no slab (the joints' dips set to 0): the run equals the scenario without a
    roughness block, to 1e-12 of each history's largest value."""
    base = _shortened(spec.base)
    level = copy.deepcopy(base)
    j1, j2 = level["roughness"]["events"][1:]
    level["roughness"]["events"] = [dict(j1, step=0.0, depth=0.0), dict(j2, step=0.0, depth=0.0)]
    smooth = copy.deepcopy(base)
    del smooth["roughness"]
    a = vbgen.simulate(level, base_dir=spec.base_dir, progress=False).dataset
    b = vbgen.simulate(smooth, base_dir=spec.base_dir, progress=False).dataset
    for var in ("bridge_displacement", "bridge_static_displacement", "vehicle_displacement",
                "vehicle_acceleration", "contact_force", "force"):
        x, y = a[var].values, b[var].values
        assert x.shape == y.shape and x.size > 0
        np.testing.assert_allclose(x, y, rtol=0, atol=1e-12 * np.abs(y).max(), err_msg=var)


def _impact(res, output: str) -> float:
    """Eq. (37) from the histories: max |dynamic| / max |static| − 1 (vehicles' part)."""
    ds = res.dataset
    if output in [str(b) for b in ds["bridge_output"].values]:
        dyn = ds["bridge_displacement"].sel(bridge_output=output).values
        sta = ds["bridge_static_displacement"].sel(bridge_output=output).values
        return np.abs(dyn).max() / np.abs(sta).max() - 1.0
    dead = float(ds["force_dead"].sel(force_output=output))
    dyn = ds["force"].sel(force_output=output).values - dead
    sta = ds["force_static"].sel(force_output=output).values - dead
    return np.abs(dyn).max() / np.abs(sta).max() - 1.0


def test_impact_factor_grows_with_the_joint_step(runs):
    """(c) The impact factor of the midspan deflection and moment grows from h = 0 to the
    largest h, and the summary's value is eq. (37) recomputed from the histories (1e-12)."""
    lo, hi = min(runs), max(runs)
    for out in ("midspan", "M_mid.My"):
        i_lo, i_hi = (runs[h][1].summary["impact_factors"][out] for h in (lo, hi))
        for h, i in ((lo, i_lo), (hi, i_hi)):
            assert i == pytest.approx(_impact(runs[h][1], out), abs=1e-12)
        assert 0.0 < i_lo < i_hi, (out, i_lo, i_hi)
        # the step adds to the slab's 10 mm: far more than rounding apart
        assert i_hi > i_lo + 0.2, (out, i_lo, i_hi)


def test_largest_step_lifts_tyres_off(runs):
    """(d) At the largest h the run is complete and its contact block reports separations, each
    landed again; every recorded tyre force is ≥ 0 (unilateral: no tension), and each tyre
    that separated carries exactly zero force at a sample between its separation and landing."""
    res = runs[max(runs)][1]
    summ = res.summary
    assert summ["complete"] is True
    c = summ["contact"]
    assert c["model"] == "unilateral" and c["separations"] >= 2
    assert c["landings"] == c["separations"] and c["longest_flight_s"] > 0.0
    ds = res.dataset
    t = ds["time"].values
    force = ds["contact_force"]
    assert float(force.min()) >= 0.0
    assert float(force.min()) < 1e-12 * float(force.max())       # some tyre is off the road
    open_flight: dict[str, float] = {}
    flights = 0
    for ev in c["events"]:
        key = f"{ev['vehicle']}/{ev['tyre']}"
        if ev["kind"] == "separation":
            open_flight[key] = ev["t"]
            continue
        t0, t1 = open_flight.pop(key), ev["t"]
        inside = (t > t0) & (t < t1)
        if inside.any():
            f = force.sel(contact=key).values[inside]
            assert np.all(f == 0.0), (key, t0, t1, f.max())
            flights += 1
    assert not open_flight and flights >= 1
    # the static tyre forces hold the truck (Table 1's 682.53 kN; g = 9.80 m/s²)
    assert float(ds["contact_static_force"].sum()) == pytest.approx(682.53e3, rel=1e-4)
    assert math.isfinite(summ["outputs"]["truck1/tractor.z.acceleration"]["max_abs"])


def test_sweep_counts_unilateral_lift_offs_as_separations(runs):
    """The sweep's contact statistics (runs.csv's ``contact_liftoff_events.*``) count a
    unilateral tyre's separations; read as tensile samples they would all be 0 (a tyre in the
    air carries no force, never a tensile one)."""
    from vbgen.study.sweep import contact_statistics
    res = runs[max(runs)][1]
    c = res.summary["contact"]
    per_tyre: dict[str, int] = {}
    for ev in c["events"]:
        if ev["kind"] == "separation":
            key = f"{ev['vehicle']}/{ev['tyre']}"
            per_tyre[key] = per_tyre.get(key, 0) + 1
    stats = contact_statistics(res.dataset, c)
    assert {k: v["liftoff_events"] for k, v in stats.items() if v["liftoff_events"]} == per_tyre
    assert sum(v["liftoff_events"] for v in stats.values()) == c["separations"] >= 2
    as_tensile = contact_statistics(res.dataset)
    assert all(v["liftoff_events"] == 0 for v in as_tensile.values())
