"""Smoke checks of the case-study path (`vbgen casestudy`, examples/ting_kau/scenario.yaml).

Short runs only (a few seconds of simulated time), each against an independent reference:

* the static companion (outputs by reciprocity, K⁻¹ applied to the output selectors) against a
  direct `model.static` solve of the same tyre loads, read back through the full-DOF map `T`;
* the force outputs of the same run: the carriageway moment at A (the sum of its three
  girders) against the influence line of the moment (a unit load through the lane's shape
  functions, by reciprocity) evaluated at every tyre, and the static reactions of every support
  (end piers, tower foundations) against the weight of the trucks on the deck (global vertical
  equilibrium), their dead-load values against the bridge's self-weight M g;
* the Table 1 vehicle weight (hand sum of the masses × 9.80 m/s²) against the total contact
  force of a vehicle at rest on smooth ground, and a bridge that stays exactly at rest while
  nothing is on it;
* the whole command on a one-vehicle, two-second study: every table and figure written; the
  force table's impact factors against eq. (37) evaluated here on the histories in the run's
  response.nc, the stay table's ranges against those histories and its ranking against every
  stay's range in the run's summary.json;
* every mistake of a bad scenario reported together with its line, and the same messages from
  `vbgen simulate` and `vbgen casestudy` (the case study runs through vbgen.simulate and its
  scenario loader; it has no reader of its own).
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from vbgen.cli import main
from vbgen.study import casestudy as cs
from vbgen.errors import InputError
from vbgen.yamlio import load_yaml

ROOT = Path(__file__).resolve().parents[2]
EX = ROOT / "examples" / "ting_kau"

# Table 1: tractor, two trailers, and 2 × (Ms1..Ms5) axle-side masses (kg); g = 9.80 m/s².
TABLE1_MASS = 9060 + 29006 + 24460 + 2 * (445 + 890 + 890 + 445 + 890)
TABLE1_WEIGHT = TABLE1_MASS * 9.80            # 682.53 kN, the paper's figure


def base_scenario() -> dict:
    """The shipped scenario as a plain dict, with absolute paths (usable from any folder)."""
    d = load_yaml(EX / "scenario.yaml").plain()
    d["bridge"] = str(EX / "bridge.yaml")
    for v in d["vehicles"]:
        v["vehicle"] = str((EX / v["vehicle"]).resolve())
    return d


def test_table1_weight_is_the_papers():
    assert TABLE1_WEIGHT == pytest.approx(682.53e3, abs=5.0)


def test_static_companion_matches_a_direct_static_solve():
    """Convoy placed on the deck at t = 0 (trucks 1-3 on the left main span): the companion's
    deflections and section rotations at t = 0 and one step later equal K u = f solved
    directly (relative 1e-8)."""
    d = base_scenario()
    d["vehicles"] = d["vehicles"][:3]
    for i, v in enumerate(d["vehicles"]):
        v["start"] = 200.0 + 127.0 + 200.0 - 26.0 * i        # on the 448 m span, near A
        v["speed_kmh"] = 40
    d["roughness"] = {"psd": "smooth"}
    d["end"] = {"time": 0.02}
    res = cs.run_scenario(d, EX, file="scenario.yaml")
    for k in (0, 1):
        _check_static_at(res, d, k)
        _check_static_forces_at(res, d, k)
    # the loaded span goes down under three trucks near A
    assert float(res.dataset["static_displacement"].isel(time=0).sel(output="A.uz")) < -0.05
    _check_dead_reactions(res)


def _force(ds, name, var="force_static"):
    """A force output's history (or dead value) in a case-study dataset."""
    return ds[var].sel(force_output=name).values


def _check_static_forces_at(res, d, k):
    """At record k (trucks moved k·dt·u): the static companion of the carriageway moment at A
    (GNC + GNI + GNO) equals Σ over the tyres of F_st × the moment's influence line at the
    tyre (vbgen.bridge.forces.ForceSet.influence: unit loads, by reciprocity); the static
    vehicles' part of every support's Fz sums to the trucks' weight (all on the deck)."""
    from vbgen.bridge.forces import ForceSet
    from vbgen.road.lanes import build_lanes, lane_by_name
    from vbgen.study.force_outputs import girder_line
    import vbgen_generated.tractor_trailer as tt

    ds = res.dataset
    moved = float(ds["time"][k]) * 40 / 3.6
    model = cs.load_model(str(EX / "bridge.yaml"))
    lane = lane_by_name(build_lanes(model), "lane2")
    fs = ForceSet(model)
    for g in ("GNC", "GNI", "GNO"):
        e, xi = girder_line(model, g).locate(351.0)
        fs.add_section(g, e, xi, ["My"], f"{g} at A")
    Fst = tt.static_contact_forces()
    cx, cy = tt.contact_positions()
    expect = sum(Fst[c] * fs.influence(lane, np.array([v["start"] + moved + cx[c]]),
                                       lane.offset + cy[c])[0].sum()
                 for v in d["vehicles"] for c in range(len(Fst)))
    terms = cs.FORCE_ROWS["moment_A"][3]
    assert [n for n, _ in terms] == ["A_GNC.My", "A_GNI.My", "A_GNO.My"]
    got = sum(_force(ds, n)[k] - _force(ds, n, "force_dead") for n, _ in terms)
    assert got == pytest.approx(expect, rel=1e-8)
    assert expect < -1e5          # trucks 20-75 m before A: A is in the hogging lobe
    supports = [n for n in ds["force_output"].values if str(n).startswith(("end", "base"))]
    assert len(supports) == 7     # 4 end-pier bearings, 3 tower foundations
    live = sum(_force(ds, n)[k] - _force(ds, n, "force_dead") for n in supports)
    assert live == pytest.approx(len(d["vehicles"]) * TABLE1_WEIGHT, rel=1e-9)


def _check_dead_reactions(res):
    """The supports' dead-load Fz sum to the bridge's self-weight g·Σm (the stay tensions T0
    are internal), and the run's summary holds every force row and stay."""
    model = cs.load_model(str(EX / "bridge.yaml"))
    ds = res.dataset
    ez = np.zeros(model.M_full.shape[0])
    ez[2::6] = 1.0
    weight = model.gravity * float(ez @ (model.M_full @ ez))
    dead = sum(float(_force(ds, str(n), "force_dead")) for n in ds["force_output"].values
               if str(n).startswith(("end", "base")))
    assert dead == pytest.approx(weight, rel=1e-9)
    forces = res.summary["forces"]
    assert set(forces["rows"]) == set(cs.FORCE_ROWS)
    assert len(forces["stays"]) == 384


def _check_static_at(res, d, k):
    """Static companion at record k against a direct solve with the trucks moved k·dt·u."""
    from vbgen.road.lanes import build_lanes, lane_by_name
    import vbgen_generated.tractor_trailer as tt

    st = res.dataset["static_displacement"].isel(time=k)
    moved = float(res.dataset["time"][k]) * 40 / 3.6
    # direct: full load vector of the tyre loads, one static solve, read the nodes through T
    model = cs.load_model(str(EX / "bridge.yaml"))
    lane = lane_by_name(build_lanes(model), "lane2")
    Fst = tt.static_contact_forces()
    cx, cy = tt.contact_positions()
    f = np.zeros(model.ndof)
    for v in d["vehicles"]:
        dofs, N, _, _ = lane.shape(v["start"] + moved + cx, lane.offset + cy)
        for c in range(len(Fst)):
            ok = dofs[c] >= 0
            np.add.at(f, dofs[c][ok], -Fst[c] * N[c][ok])
    u_full = model.to_full(model.static(f))
    for p, north, south in (("A", "DNC060", "DSC060"), ("B", "DNC136", "DSC136")):
        rn, rs = model.node_index(north), model.node_index(south)
        wn, ws = u_full[6 * rn + 2], u_full[6 * rs + 2]
        dy = model.nodes.xyz[rn, 1] - model.nodes.xyz[rs, 1]
        assert float(st.sel(output=f"{p}.uz")) == pytest.approx(wn, rel=1e-8, abs=1e-12)
        assert float(st.sel(output=f"{p}.uz_south")) == pytest.approx(ws, rel=1e-8, abs=1e-12)
        # the rotations (rad) are kept apart, over rotation_output (docs/netcdf.md)
        sr = res.dataset["static_rotation"].isel(time=k)
        assert float(sr.sel(rotation_output=f"{p}.section_rotation")) == pytest.approx(
            (wn - ws) / dy, rel=1e-8, abs=1e-14)
        assert float(sr.sel(rotation_output=f"{p}.rx")) == pytest.approx(
            u_full[6 * rn + 3], rel=1e-8, abs=1e-14)


def test_vehicle_on_smooth_ground_weighs_table1_and_bridge_stays_at_rest():
    """One truck on the approach, smooth road, 1 s: it stays in static equilibrium (tyre force
    sum = its weight, to 1e-9) and the bridge does not move (exact zeros)."""
    d = base_scenario()
    d["vehicles"] = d["vehicles"][:1]
    d["vehicles"][0]["start"] = 100.0           # front axle at 101.6 m, bridge from 200 m
    d["roughness"] = {"psd": "smooth"}
    d["end"] = {"time": 1.0}
    res = cs.run_scenario(d, EX, file="scenario.yaml")
    total = res.dataset["contact_force"].sum("contact").values
    assert np.allclose(total, TABLE1_WEIGHT, rtol=1e-9)
    assert np.all(res.dataset["bridge_displacement"].values == 0.0)
    assert np.all(res.dataset["static_displacement"].values == 0.0)
    assert np.all(res.dataset["bridge_rotation"].values == 0.0)
    assert np.all(res.dataset["static_rotation"].values == 0.0)
    assert res.summary["complete"] and res.summary["steps"] == 50
    # the paper's dt is coarse for the vehicle (its highest mode, 23.5 Hz): the run says so
    assert any("exceeds the accuracy limit" in w for w in res.summary["warnings"])


def test_casestudy_command_writes_tables_and_figures(tmp_path):
    d = base_scenario()
    d["vehicles"] = d["vehicles"][:1]
    d["vehicles"][0]["start"] = 190.0
    d["end"] = {"time": 2.0}
    (tmp_path / "scenario.json").write_text(json.dumps(d))
    study = tmp_path / "study.yaml"
    study.write_text("scenario: " + json.dumps(d) + "\naxes:\n  speeds_kmh: [40]\n  seeds: [1]\n")
    out = tmp_path / "out"
    assert main(["casestudy", str(study), "-o", str(out), "--quiet"]) == 0
    for name in ("figure4_road_profile.png", "figure5_point_A_vertical.png",
                 "figure6_point_B_vertical.png", "figure7_section_A_torsion.png",
                 "figure8_section_B_torsion.png", "figure9_tractor_vertical.png", "table2.csv",
                 "table2.md", "impact_factors.csv", "summary.json"):
        assert (out / name).is_file(), name
    rows = list(csv.DictReader((out / "table2.csv").open()))
    row = next(r for r in rows if r["key"] == "deck_vertical_displacement" and r["speed_kmh"] == "40")
    summ = json.loads((out / "summary.json").read_text())
    run = summ["runs"][0]
    stored = json.loads((out / "runs" / run["run_id"] / "summary.json").read_text())
    expect = max(stored["outputs"]["A.uz"]["max_abs"], stored["outputs"]["B.uz"]["max_abs"])
    assert float(row["mean"]) == pytest.approx(expect, rel=1e-12)
    assert float(row["paper"]) == 0.281
    _check_force_tables(out, summ, stored)
    assert not (out / "contact_models.csv").exists()      # no also: run sets
    # a second call finds the run complete and does not rerun it
    assert main(["casestudy", str(study), "-o", str(out), "--quiet"]) == 0


def _short_lift_off_study(tmp_path) -> Path:
    """One truck for 2 s at 80 km/h on a rough road (A_r = 80e-6, where its tyres turn
    tensile under the linear contact), Newmark: the study's own run is linear, its ``also:``
    run set the same with unilateral contact."""
    d = base_scenario()
    d["vehicles"] = d["vehicles"][:1]
    d["vehicles"][0]["start"] = 190.0
    d["end"] = {"time": 2.0}
    d["roughness"]["Ar"] = 80e-6
    d["integrator"] = {"method": "newmark", "dt": 0.02}
    study = tmp_path / "study.yaml"
    study.write_text("scenario: " + json.dumps(d) + "\naxes:\n  speeds_kmh: [80]\n  seeds: [1]\n"
                     "also:\n  - set: {contact: unilateral}\n    axes:\n      speeds_kmh: [80]\n"
                     "      seeds: [1]\n")
    return study


def test_casestudy_contact_models_table_against_the_runs(tmp_path):
    """contact_models.csv of a linear and a unilateral run: every value against the run's own
    response.nc (maxima of the histories, eq. (37) computed here from the dynamic and static
    uz) and summary.json (the unilateral events); the unilateral run's tyre forces are never
    tensile, the linear run's smallest is at or below every lift-off its summary lists, and each
    listed lift-off force is the recorded force at that time. Table 2 has the linear run only."""
    import xarray as xr

    from vbgen.study.provenance import without_run

    study = _short_lift_off_study(tmp_path)
    out = tmp_path / "out"
    assert main(["casestudy", str(study), "-o", str(out), "--quiet"]) == 0
    summ = json.loads((out / "summary.json").read_text())
    assert [r["contact"] for r in summ["runs"]] == ["linear", "unilateral"]
    rows = list(csv.DictReader((out / "contact_models.csv").open()))
    assert {r["contact"] for r in rows} == {"linear", "unilateral"}
    assert {r["integrator"] for r in rows} == {"newmark, Δt = 0.02 s"}
    t2 = next(r for r in csv.DictReader((out / "table2.csv").open())
              if r["key"] == "deck_vertical_displacement" and r["speed_kmh"] == "80")
    assert t2["n"] == "1"             # the also: run is not in Table 2
    for run in summ["runs"]:
        folder = out / "runs" / run["run_id"]
        stored = json.loads((folder / "summary.json").read_text())
        with xr.open_dataset(folder / "response.nc", engine="h5netcdf") as ds:
            ds = without_run(ds.load())
        expect = _contact_expect(ds, stored)
        got = {r["key"]: r for r in rows if r["contact"] == run["contact"]}
        assert set(got) == set(expect)
        for key, value in expect.items():
            if value is None:
                assert got[key]["n"] == "0", key
            else:
                assert got[key]["n"] == "1" and float(got[key]["mean"]) == pytest.approx(
                    value, rel=1e-9, abs=1e-12), key
        cf = ds["contact_force"]
        if run["contact"] == "unilateral":
            assert float(cf.min()) >= 0.0 and float(cf.min()) == 0.0    # some tyre in the air
            assert stored["contact"]["separations"] > 0 and stored["lift_off"] == []
        else:
            lift = stored["lift_off"]
            assert lift and len(lift) == stored["lift_off_events"]
            assert float(cf.min()) <= min(e["force_N"] for e in lift) < 0.0
            for e in lift:
                f = cf.sel(contact=f"{e['vehicle']}/{e['contact']}").sel(time=e["t"], method="nearest")
                assert float(f) == pytest.approx(e["force_N"], rel=1e-9)
    assert "## Tyre contact models (not in the paper)" in (out / "table2.md").read_text()
    assert [r["key"] for r in summ["contact_models"]["rows"]] == [r["key"] for r in rows]


def test_bad_run_set_is_reported_with_its_line(tmp_path):
    """The shipped study with two mistakes in its second ``also:`` run set (an unknown key, a
    negative speed): both reported at once, each at its line in the copy (counted here)."""
    text = (EX / "study.yaml").read_text().replace("scenario: scenario.yaml",
                                                   f"scenario: {EX / 'scenario.yaml'}")
    head, sep, tail = text.rpartition("  - set: {contact: unilateral")
    assert sep
    tail = tail.replace("speeds_kmh: [60, 80]", "speeds_kmh: [-60, 80]", 1)
    study = tmp_path / "study.yaml"
    study.write_text(head + sep + tail.replace("    axes:", "    axis: {}\n    axes:", 1))
    lines = study.read_text().splitlines()
    with pytest.raises(InputError) as err:
        cs.load_study(study)
    got = {(p.line, p.key, p.message) for p in err.value.problems}
    assert got == {(next(i for i, s in enumerate(lines, 1) if "axis: {}" in s), "also[1].axis",
                    "unknown key 'axis' in a run set"),
                   (next(i for i, s in enumerate(lines, 1) if "[-60, 80]" in s),
                    "also[1].axes.speeds_kmh", "speeds_kmh must be positive numbers")}, got


def _contact_expect(ds, stored) -> dict:
    """The contact-model table's values of one run, computed here from its response.nc and,
    for the unilateral events, its summary.json (None: the run has no such value)."""
    out = {}
    for p in ("A", "B"):
        uz = ds["bridge_displacement"].sel(output=f"{p}.uz").values
        us = ds["static_displacement"].sel(output=f"{p}.uz").values
        rot = {"rotation_output": f"{p}.section_rotation"}
        out[f"{p}.uz"] = np.max(np.abs(uz))
        out[f"{p}.uz.acceleration"] = np.max(np.abs(ds["bridge_acceleration"].sel(output=f"{p}.uz").values))
        out[f"{p}.section_rotation"] = np.max(np.abs(ds["bridge_rotation"].sel(rot).values))
        out[f"{p}.section_rotation.acceleration"] = np.max(np.abs(
            ds["bridge_angular_acceleration"].sel(rot).values))
        out[f"I_{p}"] = (np.max(np.abs(uz)) - np.max(np.abs(us))) / np.max(np.abs(us))
    dof = {"vehicle_dof": "truck1/tractor.z"}
    out["vehicle.z"] = np.max(np.abs(ds["vehicle_displacement"].sel(dof).values))
    out["vehicle.z.acceleration"] = np.max(np.abs(ds["vehicle_acceleration"].sel(dof).values))
    cf = ds["contact_force"].values
    out["contact_force_max"], out["contact_force_min"] = cf.max(), cf.min()
    out["lift_off_events"] = len(stored["lift_off"])
    events = stored["contact"].get("events")
    uni = stored["contact"]["model"] == "unilateral"
    land = [e for e in events or [] if e["kind"] == "landing"]
    out["separations"] = sum(e["kind"] == "separation" for e in events) if uni else None
    out["landings"] = len(land) if uni else None
    out["longest_flight_s"] = max(e["flight_time"] for e in land) if uni else None
    out["largest_landing_force_N"] = max(e["landing_force"] for e in land) if uni else None
    return out


def _eq37(q, qs, dead):
    """Eq. (37) on the vehicles' part, computed here: (max|q − dead| − max|q_s − dead|) / the
    latter."""
    rd, rs = np.max(np.abs(q - dead)), np.max(np.abs(qs - dead))
    return (rd - rs) / rs


def _check_force_tables(out, summ, stored):
    """forces.csv, stay_ranges.csv, table2.md and summary.json of a one-run study: every force
    row's R_d, R_s and I against the histories of response.nc summed by the row's terms; the
    listed stays against their histories and against the ranking of every stay's range."""
    import xarray as xr

    run_id = summ["runs"][0]["run_id"]
    from vbgen.study.provenance import without_run

    with xr.open_dataset(out / "runs" / run_id / "response.nc", engine="h5netcdf") as ds:
        ds = without_run(ds.load())     # a sweep run's file has a length-1 run dimension
    assert ds.attrs["Conventions"].startswith("CF-")
    # the figures' position axis: the first truck's front contact moves at the run's speed
    pos = ds["vehicle_position"].isel(vehicle=0).values
    speed = np.diff(pos) / np.diff(ds["time"].values)
    np.testing.assert_allclose(speed, 40 / 3.6, rtol=1e-9)
    rows = list(csv.DictReader((out / "forces.csv").open()))
    assert [r["key"] for r in rows] == list(cs.FORCE_ROWS)
    for r in rows:
        assert r["speed_kmh"] == "40" and r["n"] == "1" and r["paper"] == ""
        terms = cs.FORCE_ROWS[r["key"]][3]
        q = sum(c * _force(ds, n, "force") for n, c in terms)
        qs = sum(c * _force(ds, n) for n, c in terms)
        dead = sum(c * float(_force(ds, n, "force_dead")) for n, c in terms)
        assert float(r["dead"]) == pytest.approx(dead, rel=1e-12)
        assert float(r["R_d_mean"]) == pytest.approx(np.max(np.abs(q - dead)), rel=1e-9)
        assert float(r["R_s"]) == pytest.approx(np.max(np.abs(qs - dead)), rel=1e-9)
        assert float(r["I_mean"]) == pytest.approx(_eq37(q, qs, dead), rel=1e-9, abs=1e-12)
    # the bearings are compressed by the dead load: a positive upward reaction on the deck
    bearing = next(r for r in rows if r["key"] == "bearings_T1")
    assert float(bearing["dead"]) > 0
    stays = list(csv.DictReader((out / "stay_ranges.csv").open()))
    assert len(stays) == cs.STAYS_LISTED
    every = stored["forces"]["stays"]
    assert len(every) == 384
    largest = sorted(every, key=lambda e: -every[e]["range"])[:cs.STAYS_LISTED]
    assert [r["stay"] for r in stays] == largest
    for r in stays:
        name = f"{cs.STAY_MEMBER}:{r['stay']}.N"
        q, qs = _force(ds, name, "force"), _force(ds, name)
        dead = float(_force(ds, name, "force_dead"))
        assert float(r["range_mean"]) == pytest.approx(q.max() - q.min(), rel=1e-9)
        assert float(r["static_range"]) == pytest.approx(qs.max() - qs.min(), rel=1e-9)
        assert float(r["I_mean"]) == pytest.approx(_eq37(q, qs, dead), rel=1e-9, abs=1e-12)
        assert r["where"] and float(r["T0"]) > 0
    # response.nc keeps the histories of the stays with the largest ranges only
    kept = [str(n) for n in ds["force_output"].values if str(n).startswith(cs.STAY_MEMBER + ":")]
    assert len(kept) == cs.STAY_HISTORIES_KEPT
    md = (out / "table2.md").read_text()
    assert "Section forces, reactions and stay ranges (not in the paper)" in md
    assert "Guo & Xu (2001) give no section forces" in md
    assert "not in the paper" in summ["forces"]["note"]
    assert [r["key"] for r in summ["forces"]["rows"]] == list(cs.FORCE_ROWS)


def _bad_copy(tmp_path: Path, *mistakes: tuple[str, str]) -> Path:
    """A copy of the shipped scenario in tmp_path with absolute file paths (the lines stay where
    they are) and the given (old, new) text replacements."""
    text = (EX / "scenario.yaml").read_text()
    text = text.replace("bridge: bridge.yaml", f"bridge: {EX / 'bridge.yaml'}")
    text = text.replace("../../vehicles/tractor_trailer.yaml",
                        str((ROOT / "vehicles" / "tractor_trailer.yaml").resolve()))
    for old, new in mistakes:
        assert old in text, old
        text = text.replace(old, new, 1)
    path = tmp_path / "scenario.yaml"
    path.write_text(text)
    return path


def test_bad_scenario_reports_every_problem_with_lines(tmp_path):
    """Three mistakes in a copy of the shipped scenario (an unknown top-level key, a negative
    speed, θ < 1): the study reader reports all three at once, each with the line it is on in
    the copy (counted here from the text), as the scenario loader of vbgen simulate does."""
    path = _bad_copy(tmp_path, ("description:", "speedd: 3\ndescription:"),
                     ("start: 122.4, speed_kmh: 40", "start: 122.4, speed_kmh: -40"),
                     ("theta: 1.4", "theta: 0.9"))
    lines = path.read_text().splitlines()
    expect = {"speedd": next(i for i, t in enumerate(lines, 1) if t.startswith("speedd:")),
              "vehicles[1].speed_kmh": next(i for i, t in enumerate(lines, 1) if "speed_kmh: -40" in t),
              "integrator.theta": next(i for i, t in enumerate(lines, 1) if "theta: 0.9" in t)}
    study = tmp_path / "study.yaml"
    study.write_text("scenario: scenario.yaml\naxes:\n  speeds_kmh: [40]\n")
    with pytest.raises(InputError) as err:
        cs.load_study(study)
    got = {p.key: p.line for p in err.value.problems}
    assert got == expect
    assert all(p.file == str(path) and p.fix for p in err.value.problems)


def test_same_mistake_same_message_from_simulate_and_casestudy(tmp_path, capsys):
    """A copy of the shipped scenario with an unknown key: `vbgen simulate` on it and
    `vbgen casestudy` on a study over it print the same problems (one validation path), exit 2
    and write nothing."""
    path = _bad_copy(tmp_path, ("roughness: {psd: eq5,", "roughnes: {psd: eq5,"))
    (tmp_path / "study.yaml").write_text("scenario: scenario.yaml\naxes:\n  speeds_kmh: [40, 60]\n")
    assert main(["simulate", str(path), "-o", str(tmp_path / "sim"), "--no-progress"]) == 2
    sim = capsys.readouterr().err
    assert main(["casestudy", str(tmp_path / "study.yaml"), "-o", str(tmp_path / "cs"),
                 "--quiet"]) == 2
    case = capsys.readouterr().err
    problems = [ln for ln in sim.splitlines() if ln.startswith("error:")]
    assert problems and "unknown key 'roughnes'" in problems[0] and f"{path}:" in problems[0]
    assert [ln for ln in case.splitlines() if ln.startswith("error:")] == problems
    assert not (tmp_path / "sim").exists() and not (tmp_path / "cs").exists()


def test_stale_vehicle_module_is_refused(tmp_path):
    """`module:` with a `vehicle:` file it was not compiled from (a copy with one more comment
    line: other bytes, other SHA-256) is a problem naming the vehicle entry."""
    vfile = tmp_path / "tractor_trailer.yaml"
    vfile.write_text((ROOT / "vehicles" / "tractor_trailer.yaml").read_text() + "# edited\n")
    path = _bad_copy(tmp_path, (str((ROOT / "vehicles" / "tractor_trailer.yaml").resolve()), str(vfile)))
    from vbgen.study.scenario import load_scenario
    with pytest.raises(InputError) as err:
        load_scenario(path)
    probs = err.value.problems
    assert len(probs) == 1 and probs[0].key == "vehicles[0].module"
    assert "not compiled from the current" in probs[0].message


def test_damping_override_does_not_change_the_shared_bridge(tmp_path):
    """A scenario with `damping:` gets its own model; the shared (cached) one keeps the bridge
    file's Rayleigh pair, and a scenario without override gets the shared one."""
    from vbgen.study.scenario import load_scenario, shared_bridge

    shared = shared_bridge(EX / "bridge.yaml")
    ab = shared.rayleigh_coefficients
    path = _bad_copy(tmp_path, ("solver: fast", "solver: fast\ndamping: {alpha: 0.05, beta: 0.0}"),
                     ("end: {last_axle_past_bridge_end: 20.0}", "end: {time: 0.04}"))
    sc = load_scenario(path)
    assert sc.bridge is not shared and sc.bridge.rayleigh_coefficients == (0.05, 0.0)
    assert shared.rayleigh_coefficients == ab and ab[0] > 0 and ab[1] > 0
    assert load_scenario(EX / "scenario.yaml").bridge is shared


def test_the_traffic_example_loads_and_plans_its_stream():
    """examples/ting_kau/traffic.yaml: its stream realised and planned (no run): vehicles on
    the four lanes of both carriageways, each joining off the deck and after it entered, the
    two directions of travel over the deck, the shipped modules' own contacts."""
    from vbgen.study.scenario import load_scenario
    sc = load_scenario(EX / "traffic.yaml")
    assert any("exceeds the accuracy limit" in w for w in sc.warnings)   # the coarse step, said
    tr = sc.traffic
    assert sc.vehicles == [] and len(tr.rows) > 200
    assert {r.lane for r in tr.rows} == {"lane1", "lane2", "lane4", "lane5"}
    assert {r.type for r in tr.rows} == {"car", "truck", "semi"}
    assert all(r.entry_time < 600.0 for r in tr.rows)
    dt = sc.integrator.dt
    assert len(tr.members) == len(tr.rows)
    for m in tr.members:
        veh = m.vehicle
        s0 = veh.s_ref(m.join * dt)[0]
        contacts = s0 + veh.direction * veh.cx
        lane = veh.lane
        assert np.all(contacts >= 0.0) and np.all(contacts <= lane.length)
        assert np.all((contacts < lane.bridge_start) | (contacts > lane.bridge_end))
    west = [m.vehicle for m in tr.members if m.vehicle.lane.name in ("lane4", "lane5")]
    assert west and all(v.lane.direction == -1 and v.direction == 1 for v in west)
