"""ISO 2631-1 comfort in every ``vbgen simulate`` run (the scenario's ``comfort:`` points).

References:

* the Python comfort API (``point_comfort`` on the run's dataset: the body's DOF accelerations
  of ``vehicle_acceleration`` and its CG from ``body_cg``), a second method for what the run
  computes from the recorded independent DOFs through the point's coefficients;
* closed forms: a_v = (Σ a_w²)^½, VDV_total = (Σ VDV⁴)^¼, and for a sine of amplitude A at f the
  weighted RMS |W(f)|·A/√2 with |W(f)| the one-third-octave factor of the standard's Table 3
  (written here); the API's own sine check over every weighting is
  tests/study/test_comfort.py::test_weighted_rms_of_a_sine, so here only the plumbing
  (lever arms, axes, weightings per axis) is checked;
* the comfort reaction ranges of ISO 2631-1 Annex C, written here by hand.
"""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import vbgen
from vbgen.cli import main
from vbgen.errors import InputError
from vbgen.study import comfort
from vbgen.study.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
SM = ROOT / "examples" / "sprung_mass_beam"
TRUCK = ROOT / "examples" / "truck_3d_beam"
SEAT = [0.8, 0.5, 1.9]          # the truck example's driver seat, vehicle frame (m)
#: ISO 2631-1 Annex C, m/s²: (lower, upper, words); the ranges overlap as in the standard.
ANNEX_C = [(0.0, 0.315, "not uncomfortable"), (0.315, 0.63, "a little uncomfortable"),
           (0.5, 1.0, "fairly uncomfortable"), (0.8, 1.6, "uncomfortable"),
           (1.25, 2.5, "very uncomfortable"), (2.0, 1e9, "extremely uncomfortable")]


def quiet(fn, *a, **k):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return fn(*a, **k)


def truck(time: float, points: list) -> dict:
    return {"bridge": "../ss_beam_3d/bridge.yaml",
            "vehicles": [{"name": "truck1", "module": "vbgen_generated.tractor_trailer",
                          "lane": "lane1", "start": 20.0, "speed_kmh": 60}],
            "roughness": {"psd": "iso8608", "class": "A", "length": 256, "points": 4096,
                          "seed": 7},
            "integrator": {"method": "wilson", "theta": 1.4, "dt": 0.002},
            "end": {"time": time}, "static_run": False,
            "outputs": {"bridge": [{"name": "midspan", "node": 10, "dof": "uz"}]},
            "comfort": points}


SM_TEXT = """bridge: bridge.yaml
vehicles:
  - {name: mass, module: vbgen_generated.sprung_mass, lane: lane1, start: 5.0, speed_kmh: 100}
integrator: {method: wilson, dt: 0.002}
bridge_modes: 1
end: {time: END}
outputs:
  bridge: [{name: midspan, node: 10, dof: uz}]
comfort:
"""


def sm_file(tmp_path: Path, points: str, end: float = 0.5) -> Path:
    """The sprung-mass example as a file (its bridge beside it) with the comfort lines given."""
    (tmp_path / "bridge.yaml").write_text((SM / "bridge.yaml").read_text())
    path = tmp_path / "scenario.yaml"
    path.write_text(SM_TEXT.replace("END", str(end)) + points)
    return path


def line_of(path: Path, text: str) -> int:
    return next(i for i, line in enumerate(path.read_text().splitlines(), 1) if text in line)


@pytest.fixture(scope="module")
def truck_run():
    return quiet(vbgen.simulate, truck(1.5, [{"name": "driver", "body": "tractor", "at": SEAT}]),
                 base_dir=TRUCK, progress=False)


def test_summary_equals_the_python_api_on_the_runs_dataset(truck_run):
    entry = truck_run.summary["comfort"]["driver"]
    assert entry["complete"] is True and sorted(entry["axes"]) == ["x", "y", "z"]
    for axis in "xyz":
        ref = comfort.point_comfort(truck_run.dataset, "tractor", at=SEAT, axis=axis)
        got = entry["axes"][axis]
        assert got["weighting"] == ("Wk" if axis == "z" else "Wd")
        for key in ("rms", "vdv", "mtvv", "peak", "crest_factor", "mtvv_ratio", "vdv_ratio"):
            assert got[key] == pytest.approx(getattr(ref, key), rel=1e-9), (axis, key)
    rms = [entry["axes"][a]["rms"] for a in "xyz"]
    assert entry["av"] == pytest.approx(math.sqrt(sum(r * r for r in rms)), rel=1e-12)
    assert entry["vdv_total"] == pytest.approx(
        sum(entry["axes"][a]["vdv"] ** 4 for a in "xyz") ** 0.25, rel=1e-12)
    words = [w for lo, hi, w in ANNEX_C if lo <= entry["av"] <= hi]
    assert entry["category"] == " / ".join(words)
    crest = max(entry["axes"][a]["crest_factor"] for a in "xyz")
    assert entry["crest_factor_above_9"] is (crest > 9)


def test_netcdf_holds_the_values_with_units(truck_run, tmp_path):
    import xarray as xr
    truck_run.write(tmp_path / "run")
    entry = json.loads((tmp_path / "run" / "summary.json").read_text())["comfort"]["driver"]
    with xr.open_dataset(tmp_path / "run" / "response.nc", engine="h5netcdf") as ds:
        for var, key, units in (("comfort_weighted_rms", "rms", "m s-2"),
                                ("comfort_vdv", "vdv", "m s-1.75"),
                                ("comfort_mtvv", "mtvv", "m s-2")):
            assert ds[var].attrs["units"] == units and ds[var].attrs["long_name"]
            got = ds[var].sel(comfort_point="driver").values
            assert np.allclose(got, [entry["axes"][a][key] for a in "xyz"], rtol=1e-12, atol=0)
        assert ds["comfort_av"].attrs["units"] == "m s-2"
        assert float(ds["comfort_av"].sel(comfort_point="driver")) == pytest.approx(entry["av"])
        assert str(ds["comfort_category"].sel(comfort_point="driver").values) == entry["category"]
        assert list(ds["comfort_weighting"].values) == ["Wd", "Wd", "Wk"]
        assert int(ds["comfort_complete"].sel(comfort_point="driver")) == 1


def test_weighted_rms_of_a_sine_through_the_run_path():
    """A pitch acceleration A·sin(2πft) of the tractor and nothing else: the seat at
    r = at − cg = (0.8, 0.5, 0.9) m feels a_x = r_z·θ̈ (Wd) and a_z = −r_x·θ̈ (Wk), so the
    weighted RMS are r·A·|W(f)|/√2 with Table 3's factors at 4 Hz: Wk 0.967, Wd 0.512
    (rounded to 3 digits: 0.6 % tolerance; the filters' start-up transient over 120 s is
    < 0.2 %, tests/study/test_comfort.py)."""
    sc = quiet(load_scenario, truck(0.1, [{"name": "driver", "body": "tractor", "at": SEAT}]),
               base_dir=TRUCK)
    veh = sc.vehicles[0]
    cg = veh.body_cg["tractor"]
    r = np.asarray(SEAT) - cg
    fs, f0, amp, duration = 500.0, 4.0, 0.3, 120.0
    t = np.arange(int(duration * fs)) / fs
    va = np.zeros((len(t), veh.nv))
    va[:, veh.dof_names.index("tractor.pitch")] = amp * np.sin(2 * np.pi * f0 * t)
    run = SimpleNamespace(comfort=sc.comfort, vehicles=sc.vehicles, file=sc.file,
                          integrator=SimpleNamespace(dt=1.0 / fs))
    summary = {"complete": True}
    import xarray as xr
    ds = comfort.comfort_outputs(run, {"va": va}, xr.Dataset(), summary)
    axes = summary["comfort"]["driver"]["axes"]
    assert axes["x"]["rms"] == pytest.approx(abs(r[2]) * amp * 0.512 / math.sqrt(2), rel=6e-3)
    assert axes["z"]["rms"] == pytest.approx(abs(r[0]) * amp * 0.967 / math.sqrt(2), rel=6e-3)
    assert axes["y"]["rms"] == 0.0          # roll moves y, and roll is still
    assert float(ds["comfort_weighted_rms"].sel(comfort_point="driver", comfort_axis="z")) \
        == axes["z"]["rms"]


def test_a_vertical_model_reports_z_only_and_a_short_run_warns(tmp_path):
    path = sm_file(tmp_path, "  - {name: seat, body: mass, offset_from_cg: [0.0, 0.0, 0.5]}\n")
    with pytest.warns(comfort.ComfortWarning) as caught:
        res = vbgen.simulate(path, progress=False)
    msgs = [str(w.message) for w in caught if issubclass(w.category, comfort.ComfortWarning)]
    assert any(f"{path}:{line_of(path, 'name: seat')}:" in m and "shorter than 2.5 s" in m
               for m in msgs), msgs
    assert any("shorter than 2.5 s" in m for m in res.summary["warnings"])
    entry = res.summary["comfort"]["seat"]
    assert list(entry["axes"]) == ["z"]          # the sprung mass has a vertical DOF only
    ref = comfort.point_comfort(res.dataset, "mass", offset_from_cg=(0.0, 0.0, 0.5))
    assert entry["axes"]["z"]["rms"] == pytest.approx(ref.rms, rel=1e-9)
    assert entry["av"] == pytest.approx(ref.rms, rel=1e-12)
    rms = res.dataset["comfort_weighted_rms"].sel(comfort_point="seat").values
    assert np.isnan(rms[0]) and np.isnan(rms[1]) and rms[2] == pytest.approx(ref.rms, rel=1e-9)


@pytest.mark.parametrize("point, where, words", [
    ("{name: seat, body: chassis, at: [0.0, 0.0, 1.0]}", "comfort[0].body",
     "vehicle 'mass' has no body 'chassis'"),
    ("{name: seat, body: mass, vehicle: truck9, at: [0.0, 0.0, 1.0]}", "comfort[0].vehicle",
     "no vehicle 'truck9'"),
    ("{name: seat, body: mass, seat_height: 1.0, at: [0.0, 0.0, 1.0]}", "comfort[0].seat_height",
     "unknown key 'seat_height'"),
    ("{name: seat, body: mass}", "comfort[0]", "has no position"),
    ("{name: seat, body: mass, at: [0.0, 1.0]}", "comfort[0].at", "list of 3 numbers"),
    ("{name: seat, body: mass, at: [0.0, 0.0, 1.0], axis: w}", "comfort[0].axis",
     "axis must be x, y or z"),
    ("{name: seat, body: mass, at: [0.0, 0.0, 1.0], axis: x}", "comfort[0].axis",
     "no DOF that moves the point along x"),
])
def test_bad_comfort_points_name_file_line_and_key(tmp_path, point, where, words):
    path = sm_file(tmp_path, f"  - {point}\n")
    with pytest.raises(InputError) as exc:
        quiet(load_scenario, path)
    msg = "\n".join(str(p) for p in exc.value.problems)
    assert f"{path}:{line_of(path, 'name: seat')}: [{where}]" in msg and words in msg, msg
    assert "Fix:" in msg


def test_comfort_must_be_a_list_and_names_unique_and_several_vehicles_need_a_name(tmp_path):
    path = sm_file(tmp_path, "")
    path.write_text(path.read_text().replace("comfort:\n", "comfort: {name: seat}\n"))
    with pytest.raises(InputError, match=r"scenario.yaml:\d+: \[comfort\] comfort must be a list"):
        quiet(load_scenario, path)
    path = sm_file(tmp_path, "  - {name: s, body: mass, at: [0, 0, 1]}\n"
                             "  - {name: s, body: mass, at: [0, 0, 1]}\n")
    with pytest.raises(InputError, match=r"\[comfort\[1\]\] each comfort point needs a unique"):
        quiet(load_scenario, path)
    path = sm_file(tmp_path, "  - {name: seat, body: mass, at: [0, 0, 1]}\n")
    path.write_text(path.read_text().replace(
        "  - {name: mass,", "  - {name: other, module: vbgen_generated.sprung_mass, lane: lane1, "
        "start: 0.0, speed_kmh: 100}\n  - {name: mass,"))
    with pytest.raises(InputError) as exc:
        quiet(load_scenario, path)
    assert "several vehicles (other, mass)" in str(exc.value) and "add vehicle:" in str(exc.value)


def test_an_incomplete_run_reports_no_comfort_as_if_complete(nan_after_02s, tmp_path):
    """The NaN fault of tests/study/test_simulate.py at t > 0.2 s: the entry says incomplete
    and why, the dataset holds NaN and comfort_complete = 0."""
    path = sm_file(tmp_path, "  - {name: seat, body: mass, at: [0.0, 0.0, 1.0]}\n")
    res = quiet(vbgen.simulate, path, progress=False)
    assert not res.complete
    entry = res.summary["comfort"]["seat"]
    assert entry["complete"] is False and "stopped" in entry["reason"]
    assert "axes" not in entry and "av" not in entry and "category" not in entry
    assert np.all(np.isnan(res.dataset["comfort_weighted_rms"].values))
    assert int(res.dataset["comfort_complete"].sel(comfort_point="seat")) == 0


def test_cli_simulate_writes_comfort(tmp_path):
    import xarray as xr
    path = sm_file(tmp_path, "  - {name: seat, body: mass, at: [0.0, 0.0, 1.0]}\n", end=0.3)
    out = tmp_path / "out"
    assert quiet(main, ["simulate", str(path), "-o", str(out)]) == 0
    entry = json.loads((out / "summary.json").read_text())["comfort"]["seat"]
    with xr.open_dataset(out / "response.nc", engine="h5netcdf") as ds:
        ref = comfort.point_comfort(ds, "mass", at=(0.0, 0.0, 1.0))
        assert float(ds["comfort_av"].sel(comfort_point="seat")) == pytest.approx(entry["av"])
    assert entry["axes"]["z"]["rms"] == pytest.approx(ref.rms, rel=1e-9)
    assert entry["axes"]["z"]["vdv"] == pytest.approx(ref.vdv, rel=1e-9)


def test_category_words_against_annex_c():
    for av in (0.1, 0.315, 0.4, 0.55, 0.7, 0.9, 1.3, 1.7, 2.2, 3.0):
        words = [w for lo, hi, w in ANNEX_C if (lo <= av < hi if lo == 0.0 else lo <= av <= hi)]
        assert comfort.comfort_category(av) == " / ".join(words), av
    assert comfort.comfort_category(0.55) == "a little uncomfortable / fairly uncomfortable"
    assert comfort.comfort_category(math.nan) == ""
