"""vbgen simulate end to end: scenario validation, faults, results files, solver agreement.

References: solver (a) for solver (b) on every example scenario; hand-computed expectations
for the static companion (K⁻¹ of the moving static loads, computed here with the bridge's own
matrices) and for what a bad scenario must report.
"""

import json
import shutil
import warnings
import math
from pathlib import Path

import numpy as np
import pytest

import vbgen
from vbgen.cli import main
from vbgen.errors import InputError

ROOT = Path(__file__).resolve().parents[2]
SM = ROOT / "examples" / "sprung_mass_beam"
TRUCK = ROOT / "examples" / "truck_3d_beam"


def sm_scenario(**changes):
    sc = {"bridge": "bridge.yaml",
          "vehicles": [{"name": "mass", "module": "vbgen_generated.sprung_mass", "lane": "lane1",
                        "start": 5.0, "speed_kmh": 100}],
          "integrator": {"method": "wilson", "dt": 0.002}, "end": {"time": 0.5},
          "outputs": {"bridge": [{"name": "midspan", "node": 10, "dof": "uz"}],
                      "vehicle": {"name": "mass", "dof": "mass.z"}}}
    sc.update(changes)
    return sc


def quiet(fn, *a, **k):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return fn(*a, **k)


def problems_of(exc):
    return [str(p) for p in exc.value.problems]


def test_missing_lane_and_vehicle_file_reported_together(tmp_path):
    shutil.copy(SM / "bridge.yaml", tmp_path / "bridge.yaml")
    text = (SM / "scenario.yaml").read_text().replace("lane: lane1", "lane: lane9").replace(
        "module: vbgen_generated.sprung_mass,", "").replace("../../vehicles/sprung_mass.yaml",
                                                             "nowhere/car.yaml")
    path = tmp_path / "scenario.yaml"
    path.write_text(text)
    with pytest.raises(InputError) as exc:
        vbgen.simulate(path, progress=False)
    msgs = problems_of(exc)
    assert any("lane9" in m and "lane1" in m and "scenario.yaml:" in m for m in msgs)
    assert any("nowhere/car.yaml" in m and "not found" in m for m in msgs)
    assert all("Fix:" in m for m in msgs)
    # and through the CLI: exit 2, nothing written
    out = tmp_path / "out"
    assert main(["simulate", str(path), "-o", str(out)]) == 2
    assert not out.exists()


def test_bad_values_each_reported_with_key():
    sc = sm_scenario(vehicles=[{"name": "m", "module": "vbgen_generated.sprung_mass", "lane": "lane1",
                                "start": 5.0, "speed": -3, "colour": "red",
                                "parameters": {"kz": 1.0}}],
                     integrator={"method": "wilson", "theta": 0.9, "dt": 0.002}, solver="cholesky")
    with pytest.raises(InputError) as exc:
        vbgen.simulate(sc, base_dir=SM, progress=False)
    msgs = "\n".join(problems_of(exc))
    for key in ("vehicles[0].speed", "vehicles[0].colour", "vehicles[0].parameters.kz",
                "integrator.theta", "solver"):
        assert key in msgs, (key, msgs)


def test_time_step_beyond_limit_is_refused_naming_it():
    with pytest.raises(InputError) as exc:
        vbgen.simulate(sm_scenario(integrator={"method": "wilson", "dt": 0.5}), base_dir=SM,
                       progress=False)
    msg = problems_of(exc)[0]
    assert "accuracy limit" in msg and "integrator.dt" in msg
    # conditionally stable Newmark (β = 0.05): the stability limit is named
    with pytest.raises(InputError) as exc:
        vbgen.simulate(sm_scenario(integrator={"method": "newmark", "beta": 0.05, "gamma": 0.5,
                                               "dt": 0.02}), base_dir=SM, progress=False)
    assert "stability limit" in problems_of(exc)[0]


def test_coarse_step_warns_and_default_step_is_fine():
    with pytest.warns(UserWarning, match="accuracy limit"):
        res = vbgen.simulate(sm_scenario(integrator={"method": "wilson", "dt": 0.004},
                                         bridge_modes=1), base_dir=SM, progress=False)
    assert res.complete
    with warnings.catch_warnings():
        warnings.simplefilter("error")        # no warning with the default step
        res = vbgen.simulate(sm_scenario(integrator={"method": "wilson"}, bridge_modes=1),
                             base_dir=SM, progress=False)
    f1 = res.summary["frequencies_hz"]["bridge_hz"][0]       # 15.3 Hz, the highest of interest
    assert 1 / (40 * f1) < res.summary["dt"] <= 1 / (20 * f1)  # Wilson: 1 % period error ≈ T/21


def test_nan_during_run_keeps_results_marked_incomplete(tmp_path, nan_after_02s):
    """A fault (NaN) in the middle of a run: stop, name step and time, keep what was done."""
    res = quiet(vbgen.simulate, sm_scenario(), base_dir=SM, progress=False)
    assert not res.complete and "step" in res.summary["error"] and "t = " in res.summary["error"]
    t = res.dataset["time"].values
    assert 0.19 < t[-1] <= 0.2 and np.all(np.isfinite(res.dataset["bridge_displacement"].values))
    paths = res.write(tmp_path)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["complete"] is False and (tmp_path / "response.nc").exists()
    assert len(paths) >= 3


def test_cli_writes_summary_netcdf_and_plots(tmp_path, capsys):
    import xarray as xr
    out = tmp_path / "run"
    assert quiet(main, ["simulate", str(SM / "scenario.yaml"), "-o", str(out)]) == 0
    s = json.loads((out / "summary.json").read_text())
    assert s["complete"] and s["outputs"]["midspan"]["unit"] == "m"
    assert s["outputs"]["midspan.acceleration"]["unit"] == "m/s²"
    assert 0.0 < s["impact_factors"]["midspan"] < 0.2
    ds = xr.open_dataset(out / "response.nc", engine="h5netcdf")
    assert list(ds["bridge_output"].values) == ["midspan", "quarter"]
    assert "mass/mass.z" in list(ds["vehicle_dof"].values)
    assert list(ds["contact"].values) == ["mass/wheel"]
    assert ds["time"].attrs["units"] == "s"
    assert np.isclose(s["outputs"]["midspan"]["max_abs"],
                      float(np.abs(ds["bridge_displacement"].sel(bridge_output="midspan")).max()))
    ds.close()
    assert list(out.glob("*.png"))
    assert "simulate [" not in capsys.readouterr().err  # no progress bar when not a TTY


def test_static_companion_equals_moving_static_loads():
    """R_s(t) = c·K⁻¹·f(t) with f the static wheel load at the vehicle's position: at midspan
    under a point load at x the classical influence line −P·a(3L² − 4a²)/(48EI)."""
    from vbgen.verify import references as R
    res = quiet(vbgen.simulate, sm_scenario(end={"time": 0.9}), base_dir=SM, progress=False)
    ds = res.dataset
    t = ds["time"].values
    Y = R.YANG_YAU_1997
    x = np.clip(Y["speed"] * t, 0, Y["length"])
    want = R.static_influence_midspan(Y["Mv"] * 9.81, Y["length"], Y["E"] * Y["I"], x)
    got = ds["bridge_static_displacement"].sel(bridge_output="midspan").values
    assert np.allclose(got, want, rtol=1e-6, atol=1e-12)
    I = res.summary["impact_factors"]["midspan"]
    assert I == pytest.approx((np.abs(ds["bridge_displacement"].sel(bridge_output="midspan")).max()
                               - np.abs(got).max()) / np.abs(got).max())


@pytest.mark.parametrize("path,end", [(SM / "scenario.yaml", 0.6), (TRUCK / "scenario.yaml", 1.2)])
def test_fast_equals_reference_on_example_scenarios(path, end):
    from vbgen.yamlio import load_yaml
    sc = load_yaml(path).plain()
    sc["end"] = {"time": end}      # enough to have every axle of the truck on the deck
    runs = [quiet(vbgen.simulate, sc, base_dir=path.parent, progress=False, solver=s)
            for s in ("reference", "fast")]
    for var in ("bridge_displacement", "vehicle_displacement", "contact_force"):
        a, b = runs[0].dataset[var].values, runs[1].dataset[var].values
        assert np.linalg.norm(b - a) <= 1e-8 * np.linalg.norm(a), var


def test_modal_solver_through_the_scenario():
    res_ref = quiet(vbgen.simulate, sm_scenario(), base_dir=SM, progress=False, solver="reference")
    sc = sm_scenario(solver={"name": "modal", "modes": 12})
    res = quiet(vbgen.simulate, sc, base_dir=SM, progress=False)
    a = res_ref.dataset["bridge_displacement"].values
    b = res.dataset["bridge_displacement"].values
    err = np.linalg.norm(b - a) / np.linalg.norm(a)
    print("modal (12 modes) vs reference, midspan history:", err)
    assert err < 0.02


def test_vehicle_yaml_is_compiled_on_demand_and_cached(tmp_path, monkeypatch):
    monkeypatch.setenv("VBGEN_CACHE_DIR", str(tmp_path / "cache"))
    sc = sm_scenario(vehicles=[{"name": "mass", "vehicle": str(ROOT / "vehicles" / "sprung_mass.yaml"),
                                "lane": "lane1", "start": 5.0, "speed_kmh": 100}])
    res = quiet(vbgen.simulate, sc, base_dir=SM, progress=False)
    files = list((tmp_path / "cache" / "vbgen_cache").glob("v_*.py"))
    assert len(files) == 1
    ref = quiet(vbgen.simulate, sm_scenario(), base_dir=SM, progress=False)
    assert np.allclose(res.dataset["bridge_displacement"].values,
                       ref.dataset["bridge_displacement"].values, rtol=1e-12, atol=0)
    mtime = files[0].stat().st_mtime_ns
    quiet(vbgen.simulate, sc, base_dir=SM, progress=False)   # second run: from the cache
    assert files[0].stat().st_mtime_ns == mtime


def test_speed_law_and_reverse_direction_in_scenario():
    """A braking vehicle runs; one that would reverse is refused; a vehicle driving against the
    lane from the far end gives the same midspan peak as the forward run (symmetric beam)."""
    veh = {"name": "mass", "module": "vbgen_generated.sprung_mass", "lane": "lane1"}
    sc = sm_scenario(vehicles=[{**veh, "start": 5.0, "speed": 20.0,
                                "acceleration": [{"duration": 0.5, "a": -4.0}]}],
                     end={"time": 0.8})
    assert quiet(vbgen.simulate, sc, base_dir=SM, progress=False).complete
    bad = sm_scenario(vehicles=[{**veh, "start": 5.0, "speed": 2.0,
                                 "acceleration": [{"duration": 5.0, "a": -4.0}]}])
    with pytest.raises(InputError, match="speed would turn negative"):
        vbgen.simulate(bad, base_dir=SM, progress=False)
    fwd = quiet(vbgen.simulate, sm_scenario(end={"time": 0.9}), base_dir=SM, progress=False)
    rev = quiet(vbgen.simulate, sm_scenario(vehicles=[{**veh, "start": 30.0, "speed_kmh": 100,
                                                       "direction": "reverse"}], end={"time": 0.9}),
                base_dir=SM, progress=False)
    a = fwd.summary["outputs"]["midspan"]["max_abs"]
    b = rev.summary["outputs"]["midspan"]["max_abs"]
    assert b == pytest.approx(a, rel=1e-6)


def test_the_default_end_waits_for_the_last_axle_in_either_direction():
    """end: {last_axle_past_bridge_end, tail} (docs/scenario-format.md): the run ends when the
    vehicle's rearmost contact is that far past the deck, forward or reverse; the end time
    written here from the two-axle truck's own contact positions and the lane's deck ends."""
    from vbgen.study.scenario import load_scenario
    import vbgen_generated.two_axle_truck as mod
    cx, _ = mod.contact_positions(np.array(mod.PARAM_DEFAULTS, float))
    bridge = str(Path(__file__).resolve().parents[2] / "examples" / "cable_stayed_small"
                 / "bridge.yaml")
    u, past, tail = 20.0, 5.0, 0.5
    for direction, start in (("forward", 60.0), ("reverse", 380.0)):
        sc = load_scenario({"bridge": bridge, "static_run": False,
                            "vehicles": [{"module": "vbgen_generated.two_axle_truck",
                                          "lane": "east", "start": start, "speed": u,
                                          "direction": direction}],
                            "integrator": {"method": "wilson", "dt": 0.01},
                            "end": {"last_axle_past_bridge_end": past, "tail": tail}})
        lane = sc.lanes["east"]
        if direction == "forward":      # rearmost contact at s = start + d + min(cx)
            d = lane.bridge_end + past - (start + cx.min())
        else:                           # rearmost contact at s = start − d − min(cx)
            d = start - cx.min() - (lane.bridge_start - past)
        assert sc.n_steps == math.ceil((d / u + tail) / 0.01 - 1e-9)


def test_on_demand_module_that_fails_its_selfcheck_is_a_compiler_error(tmp_path, monkeypatch):
    """A vehicle compiled on demand is imported and each function called once before the run
    uses it (the compiler's stage 7). A broken module (an undefined name injected into its
    static forces, the bug of issue 12) is a clear compiler error, and the cached file is
    removed so the next run compiles again."""
    from vbgen.vehicle import compiler

    monkeypatch.setenv("VBGEN_CACHE_DIR", str(tmp_path / "cache"))
    text = (ROOT / "vehicles" / "sprung_mass.yaml").read_text()
    vfile = tmp_path / "broken_mass.yaml"
    vfile.write_text(text + "\n# a copy with its own cache key\n")
    real = compiler.render

    def broken(blocks, **kw):
        out = real(blocks, **kw)
        head, tail = out.split("def _static_forces(p):\n", 1)
        doc_end = tail.index('"""', tail.index('"""') + 3) + 3
        return head + "def _static_forces(p):\n" + tail[:doc_end] + "\n    f9 = f8 * 2.0" \
            + tail[doc_end:]

    monkeypatch.setattr(compiler, "render", broken)
    sc = sm_scenario(vehicles=[{"name": "mass", "vehicle": str(vfile), "lane": "lane1",
                                "start": 5.0, "speed_kmh": 100}])
    with pytest.raises(InputError) as info:
        vbgen.simulate(sc, base_dir=SM, progress=False)
    msg = str(info.value)
    assert "failed its self-check in static_contact_forces()" in msg
    assert "f8" in msg and "please report" in msg
    assert list((tmp_path / "cache" / "vbgen_cache").glob("v_*.py")) == []


def test_text_flags_are_refused_not_read_as_true():
    """static_run: 'no' and contact_forces: 'false' are texts, which Python reads as true: they
    are refused with the key named, never run as if the user had said yes."""
    sc = sm_scenario(static_run="no")
    sc["outputs"] = dict(sc["outputs"], contact_forces="false")
    with pytest.raises(InputError) as info:
        vbgen.simulate(sc, base_dir=SM, progress=False)
    msg = str(info.value)
    assert "[static_run] 'static_run' must be true or false, got 'no'" in msg
    assert "[outputs.contact_forces] 'contact_forces' must be true or false, got 'false'" in msg
