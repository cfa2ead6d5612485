"""vbgen sweep: sweep files, expansion and run ids, Dask runs with a killed worker, resume.

Until vbgen.simulate lands, the runs use :func:`quarter_car_run` below: a real (small,
deterministic) numerical model — a quarter car on a seeded rough road crossing a beam in its
first mode, integrated by scipy.signal.lsim — so the sweep machinery is tested on genuine results.
"""

from __future__ import annotations

import json
import math
import os
import sys
import uuid
from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

import cloudpickle
import numpy as np
import pandas as pd
import pytest
import xarray as xr

from vbgen.cli import main
from vbgen.errors import InputError
from vbgen.study import sweep as sw

# Workers are separate processes that may not import this test module by name: ship its
# functions by value.
cloudpickle.register_pickle_by_value(sys.modules[__name__])

G = 9.81


@dataclass
class FakeResults:
    """Results-like: what a run function returns (docs/architecture.md)."""

    summary: dict
    dataset: xr.Dataset


def quarter_car_run(scenario: dict, base_dir: str) -> FakeResults:
    """A quarter car (mass m on spring k, damper c) on road r(x) = A·Σ sin(2πx/λ_i + φ_i)
    (phases from the roughness seed) crosses a simply supported beam; the beam's first mode
    q̈ + 2ζωq̇ + ω²q = 2F(t)·sin(πx/L)/(μL) is driven by the contact force F = m(g + z̈)
    (moving-force model, one-way). Static companion: q_s = 2mg·sin(πx/L)/(μLω²). Both are
    linear time-invariant systems with known inputs, integrated exactly for piecewise-linear
    inputs by scipy.signal.lsim."""
    from scipy import signal

    b, rough, veh = scenario["bridge"], scenario["roughness"], scenario["vehicles"][0]
    if veh["speed"] > 100:
        raise ValueError(f"speed {veh['speed']} m/s is beyond this model")
    L, mu, zeta = b["length"], b["mass_per_length"], b["damping"]
    w_b = 2 * math.pi * b["f1"]
    m, c = veh["mass"], veh["c"]
    k = veh.get("parameters", {}).get("k_susp", 2.0e5)
    v, dt = veh["speed"], scenario["dt"]
    rng = np.random.default_rng(rough["seed"])
    lam = np.array([1.0, 2.5, 6.0])[:, None]
    phase = rng.uniform(0, 2 * np.pi, lam.shape)
    approach = 5.0
    t = np.arange(int(round((approach + L) / v / dt)) + 1) * dt
    x = -approach + v * t
    arg = 2 * np.pi * x / lam + phase
    r = rough["amplitude"] * np.sin(arg).sum(0)
    rd = rough["amplitude"] * (2 * np.pi * v / lam * np.cos(arg)).sum(0)
    car = signal.StateSpace([[0, 1], [-k / m, -c / m]], [[0, 0], [k / m, c / m]],
                            [[-k / m, -c / m]], [[k / m, c / m]])
    _, zdd, _ = signal.lsim(car, np.column_stack([r, rd]), t)
    f = m * (G + zdd)
    on = (x >= 0) & (x <= L)
    shape = np.where(on, np.sin(np.pi * np.clip(x, 0, L) / L), 0.0)
    beam = signal.StateSpace([[0, 1], [-w_b ** 2, -2 * zeta * w_b]], [[0], [1]], [[1, 0]], [[0]])
    _, q, _ = signal.lsim(beam, 2 * f * shape / (mu * L), t)
    q_static = 2 * m * G * shape / (mu * L * w_b ** 2)
    ds = xr.Dataset(
        {"vehicle_acceleration": (("time", "vehicle_dof"), zdd[:, None]),
         "contact_force": (("time", "contact"), f[:, None]),
         "midspan": ("time", q)},
        coords={"time": t, "vehicle_dof": ["car/body.z"], "contact": ["car/wheel"]})
    summary = {"outputs": {"midspan": {"max_abs": float(np.max(np.abs(q))), "unit": "m"},
                           "body_acc": {"max_abs": float(np.max(np.abs(zdd))), "unit": "m/s2"}},
               "impact_factors": {"midspan": float(np.max(np.abs(q)) / np.max(q_static) - 1)},
               "complete": True}
    return FakeResults(summary, ds)


def dying_run(scenario: dict, base_dir: str) -> FakeResults:
    """Kills its worker process on the first attempt of a run whose seed is in ``die_once``,
    and on every attempt of one whose seed is in ``die_always`` (below 100 m/s); otherwise
    :func:`quarter_car_run`."""
    marks = scenario.get("test", {})
    if scenario["roughness"]["seed"] in marks.get("die_always", []) and \
            scenario["vehicles"][0]["speed"] < 100:
        os._exit(17)
    if scenario["roughness"]["seed"] in marks.get("die_once", []):
        marker = Path(marks["marker_dir"]) / f"died-{scenario['roughness']['seed']}"
        if not marker.exists():
            marker.write_text("killed once\n")
            os._exit(17)
    return quarter_car_run(scenario, base_dir)


def given_up_run(scenario: dict, base_dir: str) -> FakeResults:
    """Raises KilledWorker (what Dask reports for a run whose workers died) on the first call
    of a run whose seed is in ``given_up_once`` and on every call of one in
    ``given_up_always``, leaving one file per call; otherwise :func:`quarter_car_run`."""
    from distributed import KilledWorker

    marks = scenario["test"]
    seed = scenario["roughness"]["seed"]
    (Path(marks["calls_dir"]) / uuid.uuid4().hex).write_text(json.dumps({"seed": seed}))
    marker = Path(marks["marker_dir"]) / f"given-up-{seed}"
    if seed in marks["given_up_always"] or (seed in marks["given_up_once"]
                                             and not marker.exists()):
        marker.write_text("given up\n")
        # the scheduler's record of the worker: only its address is read
        raise KilledWorker(f"vbgen-run-{seed}", SimpleNamespace(address="tcp://127.0.0.1:1"),
                           allowed_failures=1)
    return quarter_car_run(scenario, base_dir)


def stopping_run(scenario: dict, base_dir: str) -> FakeResults:
    """:func:`quarter_car_run`, but the run with seed 2 reports that it stopped early, and
    every run warns (twice, the same text)."""
    import warnings

    for _ in range(2):
        warnings.warn(f"test warning of seed {scenario['roughness']['seed']}", UserWarning)
    res = quarter_car_run(scenario, base_dir)
    if scenario["roughness"]["seed"] == 2:
        res.summary["complete"] = False
        res.summary["error"] = "NaN at step 17 (t = 0.085 s)"
    return res


def silent_run(scenario: dict, base_dir: str) -> FakeResults:
    """:func:`quarter_car_run`, but the run with seed 2 leaves "complete" out of its summary."""
    res = quarter_car_run(scenario, base_dir)
    if scenario["roughness"]["seed"] == 2:
        del res.summary["complete"]
    return res


def counting_run(scenario: dict, base_dir: str) -> FakeResults:
    """:func:`dying_run`, leaving one file per call so the test can count calls across processes."""
    (Path(scenario["test"]["calls_dir"]) / uuid.uuid4().hex).write_text(
        json.dumps({"seed": scenario["roughness"]["seed"],
                    "speed": scenario["vehicles"][0]["speed"]}))
    return dying_run(scenario, base_dir)


BASE = {
    "bridge": {"length": 20.0, "f1": 4.0, "mass_per_length": 4000.0, "damping": 0.02},
    "roughness": {"seed": 0, "amplitude": 0.004},
    "vehicles": [{"name": "car", "mass": 1500.0, "c": 4.0e3, "speed": 10.0,
                  "parameters": {"k_susp": 2.0e5}}],
    "dt": 0.005,
}


def _write_sweep(folder: Path, text: str, base: dict | None = None) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "scenario.yaml").write_text(json.dumps(base or BASE))  # JSON is YAML
    path = folder / "sweep.yaml"
    path.write_text(text)
    return path


def _scenario(**changes) -> dict:
    s = json.loads(json.dumps(BASE))
    for key, value in changes.items():
        if key == "speed":
            s["vehicles"][0]["speed"] = value
        elif key == "seed":
            s["roughness"]["seed"] = value
        else:
            raise KeyError(key)
    return s


# ---------------------------------------------------------------------------------------------
# the sweep file (no cluster)
# ---------------------------------------------------------------------------------------------
def test_parse_path():
    assert sw.parse_path("vehicles[0].parameters.k_tyre") == ("vehicles", 0, "parameters", "k_tyre")
    assert sw.parse_path("vehicles[*].speed") == ("vehicles", "*", "speed")
    assert sw.format_path(("vehicles", 2, "speed")) == "vehicles[2].speed"
    for bad in ("vehicles[0", "a..b", "0abc", "a[x]"):
        with pytest.raises(ValueError):
            sw.parse_path(bad)


def test_expand_product_zip_and_ids(tmp_path):
    path = _write_sweep(tmp_path, """
scenario: scenario.yaml
axes:
  speeds: [10.0, 15.0, 20.0]
  seeds: {start: 1, count: 3}
  vehicles[0].parameters.k_susp: [1.5e5, 2.5e5]
zip: [[speeds, seeds]]
""")
    spec = sw.load_sweep(path)
    runs = sw.expand(spec)
    assert len(runs) == 3 * 2                       # (speeds ⨉ seeds zipped) × k_susp
    assert {(r.inputs["speed"], r.inputs["seed"]) for r in runs} == {(10.0, 1), (15.0, 2), (20.0, 3)}
    r = runs[0]
    assert r.scenario["vehicles"][0]["speed"] == r.inputs["speed"]
    assert r.scenario["roughness"]["seed"] == r.inputs["seed"]
    assert r.scenario["vehicles"][0]["parameters"]["k_susp"] == r.inputs["vehicles[0].parameters.k_susp"]
    assert len({r.run_id for r in runs}) == len(runs)
    # same inputs, same ids (resume depends on it)
    assert [r.run_id for r in sw.expand(sw.load_sweep(path))] == [r.run_id for r in runs]
    # a file the scenario names is part of the id
    s = dict(runs[0].scenario, road_file="road.csv")
    (Path(spec.base_dir) / "road.csv").write_text("1\n")
    id1 = sw.run_id(s, spec.base_dir)
    (Path(spec.base_dir) / "road.csv").write_text("2\n")
    assert sw.run_id(s, spec.base_dir) != id1


def test_inline_scenario_paths_are_relative_to_base_dir(tmp_path):
    (tmp_path / "case").mkdir()
    (tmp_path / "case" / "bridge.yaml").write_text("span: 20\n")
    path = tmp_path / "sweep.yaml"
    path.write_text("""
scenario:
  bridge: bridge.yaml
  roughness: {seed: 0}
  vehicles: [{name: car, speed: 10.0}]
base_dir: case
axes:
  seeds: [1, 2]
""")
    spec = sw.load_sweep(path)
    assert Path(spec.base_dir) == (tmp_path / "case").resolve()
    ids = [r.run_id for r in sw.expand(spec)]
    (tmp_path / "case" / "bridge.yaml").write_text("span: 25\n")   # the bridge file changed
    assert [r.run_id for r in sw.expand(sw.load_sweep(path))] != ids


def test_speed_shortcuts_replace_the_other_unit(tmp_path):
    base = json.loads(json.dumps(BASE))
    base["vehicles"][0].pop("speed")
    base["vehicles"][0]["speed_kmh"] = 36.0
    base["vehicles"].append(dict(base["vehicles"][0], name="car2"))
    spec = sw.load_sweep(_write_sweep(tmp_path, "scenario: scenario.yaml\naxes:\n  speeds: [12.5]\n", base))
    (run,) = sw.expand(spec)
    for veh in run.scenario["vehicles"]:
        assert veh["speed"] == 12.5 and "speed_kmh" not in veh


def test_bad_sweep_files_report_every_problem(tmp_path):
    path = _write_sweep(tmp_path, """\
scenario: scenario.yaml
axes:
  vehicles[0].mass_typo: [1, 2]
  speeds: []
  bridge.length: [10.0, 10.0]
  vehicles[3].speed: [1.0]
  "vehicles[0": [1]
zip: [[speeds, nonexistent]]
retries: -1
colour: blue
""")
    with pytest.raises(InputError) as info:
        sw.load_sweep(path)
    text = str(info.value)
    problems = info.value.problems
    assert any("mass_typo" in p.message and p.line == 3 for p in problems), text
    assert any("empty" in p.message and p.line == 4 for p in problems), text
    assert any("repeats" in p.message for p in problems), text
    assert any("no index 3" in p.message for p in problems), text
    assert any("bad field path" in p.message for p in problems), text
    assert any("nonexistent" in p.message for p in problems), text
    assert any(p.key == "retries" for p in problems), text
    assert any(p.key == "colour" for p in problems), text
    assert all(p.file == str(path) for p in problems)


def test_seeds_need_roughness_and_parameters_are_checked(tmp_path):
    base = {k: v for k, v in BASE.items() if k != "roughness"}
    base["vehicles"] = [dict(BASE["vehicles"][0], file="car.yaml")]
    (tmp_path / "car.yaml").write_text("parameters:\n  k_susp: 2.0e5\n  m_body: 1500\n")
    path = _write_sweep(tmp_path, """\
scenario: scenario.yaml
axes:
  seeds: [1, 2]
  vehicles[0].parameters.k_tyre: [1.0e6]
  vehicles[0].parameters.m_body: [1400, 1600]
""", base)
    with pytest.raises(InputError) as info:
        sw.load_sweep(path)
    messages = [p.message for p in info.value.problems]
    assert len(messages) == 2, messages
    assert "no roughness block" in messages[0]
    assert "no parameter 'k_tyre'" in messages[1] and "m_body" in messages[1]


def test_cli_bad_input_exits_2_and_writes_nothing(tmp_path, capsys):
    path = _write_sweep(tmp_path / "in", "scenario: scenario.yaml\naxes:\n  nothing.here: [1]\n")
    out = tmp_path / "out"
    assert main(["sweep", str(path), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "not in the base scenario" in err and "nothing" in err
    path = _write_sweep(tmp_path / "in2", "scenario: missing.yaml\naxes:\n  seeds: [1]\n")
    assert main(["sweep", str(path), "-o", str(out)]) == 2
    assert "file not found" in capsys.readouterr().err
    assert not out.exists()


def test_unreachable_scheduler_exits_2(tmp_path, capsys):
    path = _write_sweep(tmp_path / "in", "scenario: scenario.yaml\naxes:\n  seeds: [1]\n")
    out = tmp_path / "out"
    code = main(["sweep", str(path), "-o", str(out), "--scheduler", "tcp://127.0.0.1:9",
                 "--connect-timeout", "1", "--run-fn", f"{__name__}:quarter_car_run"])
    assert code == 2
    err = capsys.readouterr().err
    assert "cannot reach a Dask scheduler" in err and "--scheduler" in err
    assert not out.exists()


def test_dataset_bytes_round_trip_in_either_format():
    import io

    t = np.arange(5) * 0.1
    plain = xr.Dataset({"contact_force": (("time", "contact"), np.ones((5, 2)))},
                       coords={"time": t, "contact": ["v/a", "v/b"]}, attrs={"complete": 1})
    wide_int = plain.assign(count=("time", np.array([2 ** 40] * 5, dtype=np.int64)))
    for ds, fmt in ((plain, "NETCDF3_64BIT"), (wide_int, "NETCDF4")):
        data, got = sw.dataset_bytes(ds)
        assert got == fmt
        with xr.open_dataset(io.BytesIO(data)) as back:
            assert back.identical(ds)


def test_progress_bar_draws_only_when_enabled():
    import io

    stream = io.StringIO()
    bar = sw._Progress(4, 1, True, stream)
    bar.update(failed=False)
    bar.update(failed=True)
    bar.close()
    text = stream.getvalue()
    assert "1/4" in text and "3/4, 1 failed" in text and text.endswith("\n")
    quiet = io.StringIO()
    sw._Progress(4, 0, False, quiet).update(failed=False)
    assert quiet.getvalue() == ""


# ---------------------------------------------------------------------------------------------
# on a cluster
# ---------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def client():
    """One 2-worker LocalCluster (processes, 1 thread each) shared by the Dask tests; a run may
    kill its worker once and is retried; the second death reports it (allowed-failures = 1)."""
    with sw.dask_client(workers=2, allowed_failures=1) as c:
        yield c


class _Probe:
    """A run result that says whether the coupled step may overlap where it ran."""

    def __init__(self):
        from vbgen.coupled import fused
        self.summary = {"overlap_allowed": fused.OVERLAP_ALLOWED}
        self.dataset = None


def _probe_run(scenario, base_dir):
    return _Probe()


def test_runs_on_workers_keep_the_coupled_step_on_one_thread(client):
    """One scenario per core on the cluster: there the coupled step must not overlap on a
    second thread; in this process (a synchronous sweep) it still may."""
    from vbgen.coupled import fused
    out = client.submit(sw.execute_run, _probe_run, {}, ".", pure=False).result()
    assert out["summary"]["overlap_allowed"] is False
    assert sw.execute_run(_probe_run, {}, ".")["summary"]["overlap_allowed"] is True
    assert fused.OVERLAP_ALLOWED


def test_small_sweep_matches_direct_runs(tmp_path, client):
    path = _write_sweep(tmp_path, """
scenario: scenario.yaml
axes:
  speeds: [8.0, 16.0]
  seeds: [1, 2, 3]
""")
    out = tmp_path / "out"
    report = sw.run_sweep(path, out, run_fn=quarter_car_run, client=client, progress=False)
    assert report.ok and len(report.records) == 6 and report.ran == 6
    table = pd.read_csv(out / sw.TABLE_NAME)
    assert len(table) == 6 and set(table["status"]) == {"complete"}
    # independent reference: the same run function called directly, no Dask, no storage
    direct = {}
    for speed in (8.0, 16.0):
        for seed in (1, 2, 3):
            direct[(speed, seed)] = quarter_car_run(_scenario(speed=speed, seed=seed), ".")
    for _, row in table.iterrows():
        ref = direct[(row["speed"], row["seed"])]
        assert row["max_abs.midspan"] == ref.summary["outputs"]["midspan"]["max_abs"]
        assert row["impact_factor.midspan"] == ref.summary["impact_factors"]["midspan"]
        f = ref.dataset["contact_force"].values[:, 0]
        assert row["contact_min.car/wheel"] == f.min()
        with xr.open_dataset(out / "runs" / row["run_id"] / "response.nc") as ds:
            # a length-1 run dimension labelled by the run id (docs/provenance.md)
            np.testing.assert_array_equal(ds["midspan"].sel(run=row["run_id"]).values,
                                          ref.dataset["midspan"].values)
            assert float(ds["speed"].sel(run=row["run_id"])) == row["speed"]
    stats = json.loads((out / "statistics.json").read_text())
    daf = np.array([1 + r.summary["impact_factors"]["midspan"] for r in direct.values()])
    got = stats["daf"]["midspan"]
    assert got["n"] == 6
    assert got["mean"] == pytest.approx(daf.mean(), rel=1e-12)
    assert got["std"] == pytest.approx(daf.std(ddof=1), rel=1e-12)
    assert got["p95"] == pytest.approx(np.percentile(daf, 95), rel=1e-12)
    mvs = stats["max_vs_speed"]["body_acc"]
    assert mvs["speeds"] == [8.0, 16.0]
    assert mvs["max"][1] == max(direct[(16.0, s)].summary["outputs"]["body_acc"]["max_abs"]
                                for s in (1, 2, 3))
    assert (out / "plots" / "daf.png").stat().st_size > 0
    assert (out / "plots" / "max_vs_speed.png").exists()
    assert (out / "max_vs_speed.csv").exists() and (out / "contact_envelopes.csv").exists()
    wide = pd.read_csv(out / "max_vs_speed_table.csv").set_index("output")
    assert list(wide.columns) == ["unit", "speed=8.0", "speed=16.0"]
    assert wide.loc["body_acc", "speed=16.0"] == mvs["max"][1]


def test_liftoff_counts_and_comfort_per_run(tmp_path, client):
    base = json.loads(json.dumps(BASE))
    base["roughness"]["amplitude"] = 0.03   # rough enough for the wheel to leave the road
    path = _write_sweep(tmp_path, """
scenario: scenario.yaml
axes:
  speeds: [15.0, 25.0]
comfort:
  - {name: seat, body: body, offset_from_cg: [0.0, 0.0, 0.0]}
""", base)
    out = tmp_path / "out"
    report = sw.run_sweep(path, out, run_fn=quarter_car_run, client=client, progress=False)
    assert report.ok
    from vbgen.study.comfort import comfort_metrics

    total = 0
    for rec in report.records:
        scen = json.loads(json.dumps(base))
        scen["vehicles"][0]["speed"] = rec["inputs"]["speed"]
        ref = quarter_car_run(scen, ".")
        f = ref.dataset["contact_force"].values[:, 0]
        # independent count: starts of the stretches where the force is tensile
        events = int(np.sum(np.diff(np.concatenate([[0], (f < 0).astype(int)])) == 1))
        assert rec["contacts"]["car/wheel"]["liftoff_events"] == events
        total += events
        m = comfort_metrics(ref.dataset["vehicle_acceleration"].values[:, 0], 1 / scen["dt"], "Wk")
        assert rec["comfort"]["seat"]["rms"] == pytest.approx(m.rms, rel=1e-12)
    assert total > 0, "the test needs a case with lift-off"
    env = json.loads((out / "statistics.json").read_text())["contact_envelopes"]["car/wheel"]
    assert env["liftoff_events"] == total and env["min"] < 0


def test_incomplete_runs_are_kept_listed_and_not_rerun(tmp_path, client):
    path = _write_sweep(tmp_path, "scenario: scenario.yaml\naxes:\n  seeds: [1, 2]\n")
    out = tmp_path / "out"
    report = sw.run_sweep(path, out, run_fn=stopping_run, client=client, progress=False,
                          plots=False)
    assert not report.ok and len(report.incomplete) == 1 and not report.failed
    (rec,) = report.incomplete
    assert rec["inputs"]["seed"] == 2 and "NaN at step 17" in rec["error"]
    assert (out / "runs" / rec["run_id"] / "response.nc").exists()       # results so far kept
    errors = json.loads((out / "errors.json").read_text())
    assert [e["run_id"] for e in errors] == [rec["run_id"]]
    stats = json.loads((out / "statistics.json").read_text())
    assert stats["runs"] == {"total": 2, "complete": 1, "incomplete": 1, "failed": 0}
    assert stats["daf"]["midspan"]["n"] == 1                             # complete runs only
    # warnings: collected once each into the record and the table
    assert all(r["warnings"] == [f"UserWarning: test warning of seed {r['inputs']['seed']}"]
               for r in report.records)
    table = pd.read_csv(out / sw.TABLE_NAME)
    assert list(table["warnings"]) == ["UserWarning: test warning of seed 1",
                                       "UserWarning: test warning of seed 2"]
    again = sw.run_sweep(path, out, run_fn=stopping_run, client=client, progress=False,
                         plots=False)
    assert again.skipped == 2 and again.ran == 0


def test_a_cluster_without_workers_fails_the_runs_instead_of_hanging(tmp_path):
    from distributed import Client, LocalCluster

    path = _write_sweep(tmp_path, "scenario: scenario.yaml\naxes:\n  seeds: [1, 2]\n")
    with LocalCluster(n_workers=0, processes=False, dashboard_address=":0") as cluster, \
            Client(cluster, set_as_default=False) as empty:
        report = sw.run_sweep(path, tmp_path / "out", run_fn=quarter_car_run, client=empty,
                              progress=False, plots=False, no_worker_timeout=1.0)
    assert len(report.failed) == 2
    assert all("no workers" in r["error"] for r in report.failed)
    assert len(json.loads((tmp_path / "out" / "errors.json").read_text())) == 2


def _marked_base(tmp_path, **marks):
    """(BASE with ``test`` marks for the run functions above, the marker folder, the calls
    folder): the folders where a run leaves what it did, made empty."""
    markers, calls = tmp_path / "markers", tmp_path / "calls"
    markers.mkdir()
    calls.mkdir()
    base = json.loads(json.dumps(BASE))
    base["test"] = {**marks, "marker_dir": str(markers), "calls_dir": str(calls)}
    return base, markers, calls


def test_killed_worker_and_failing_runs_are_retried_or_reported_then_resumed(tmp_path, client):
    """8 runs (seeds 1–4 × speeds 10, 150 m/s). Seed 2 kills its worker on its first try
    (retried: completes); seed 4 at 10 m/s kills its worker on every try (reported as
    KilledWorker); every run at 150 m/s raises (retried, then reported). Nothing is lost, and
    a rerun runs only the five failed runs again."""
    base, markers, calls = _marked_base(tmp_path, die_once=[2], die_always=[4])
    path = _write_sweep(tmp_path, """
scenario: scenario.yaml
axes:
  seeds: [1, 2, 3, 4]
  vehicles[0].speed: [10.0, 150.0]
""", base)
    out = tmp_path / "out"
    report = sw.run_sweep(path, out, run_fn=counting_run, client=client, progress=False,
                          retries=1)
    expected_ids = {r.run_id for r in sw.expand(sw.load_sweep(path))}
    table = pd.read_csv(out / sw.TABLE_NAME)
    assert set(table["run_id"]) == expected_ids and len(table) == 8      # nothing lost
    assert (markers / "died-2").exists()                                 # the kill happened
    by_inputs = {(r["inputs"]["seed"], r["inputs"]["vehicles[0].speed"]): r for r in report.records}
    assert {k for k, r in by_inputs.items() if r["status"] == "complete"} == \
        {(1, 10.0), (2, 10.0), (3, 10.0)}
    assert "KilledWorker" in by_inputs[(4, 10.0)]["error"]
    for seed in (1, 2, 3, 4):
        assert by_inputs[(seed, 150.0)]["status"] == "failed"
        assert "beyond this model" in by_inputs[(seed, 150.0)]["error"]
    errors = json.loads((out / "errors.json").read_text())
    assert {e["run_id"] for e in errors} == {r["run_id"] for r in report.failed}
    assert len(errors) == 5 and all(e["error"] for e in errors)
    assert set(table.loc[table["status"] == "failed", "run_id"]) == {e["run_id"] for e in errors}

    # resume: only the failed runs are called again
    for f in calls.iterdir():
        f.unlink()
    again = sw.run_sweep(path, out, run_fn=counting_run, client=client, progress=False, retries=0)
    assert again.skipped == 3 and again.ran == 5
    called = {tuple(json.loads(f.read_text()).values()) for f in calls.iterdir()}
    assert called == {(1, 150.0), (2, 150.0), (3, 150.0), (4, 150.0), (4, 10.0)}
    assert len(pd.read_csv(out / sw.TABLE_NAME)) == 8


def test_a_run_given_up_as_killed_worker_is_tried_once_more_before_it_is_reported(tmp_path,
                                                                                 client):
    """Dask gives up a run beside a crashing one as KilledWorker too: such a run is submitted
    once more, and completes (seed 2); a run given up again is reported (seed 3), after two
    calls; the others run once."""
    base, _, calls = _marked_base(tmp_path, given_up_once=[2], given_up_always=[3])
    path = _write_sweep(tmp_path, "scenario: scenario.yaml\naxes:\n  seeds: [1, 2, 3]\n", base)
    report = sw.run_sweep(path, tmp_path / "out", run_fn=given_up_run, client=client,
                          progress=False, plots=False, retries=0)
    status = {r["inputs"]["seed"]: r["status"] for r in report.records}
    assert status == {1: "complete", 2: "complete", 3: "failed"}
    (failed,) = report.failed
    assert "KilledWorker" in failed["error"] and "died each time" in failed["error"]
    seeds = sorted(json.loads(f.read_text())["seed"] for f in calls.iterdir())
    assert seeds == [1, 2, 2, 3, 3]


def test_default_run_function_is_vbgen_simulate(tmp_path, client):
    """The shipped sprung-mass example through the default run function (vbgen.simulate) at
    two speeds: each run's maxima equal those of a direct vbgen.simulate call (to 1e-9: the
    workers' BLAS is single-threaded, this process's need not be)."""
    import vbgen
    from vbgen.yamlio import load_yaml

    scen = Path(__file__).resolve().parents[2] / "examples" / "sprung_mass_beam" / "scenario.yaml"
    path = tmp_path / "sweep.yaml"
    path.write_text(f"scenario: {scen}\naxes:\n  speeds_kmh: [90, 120]\n"
                    "comfort:\n  - {name: m, body: mass, at: [0.0, 0.0, 1.0]}\n")
    report = sw.run_sweep(path, tmp_path / "out", client=client, progress=False, plots=False)
    assert report.ok, [r.get("error") for r in report.failed]
    rec = next(r for r in report.records if r["inputs"]["speed_kmh"] == 120)
    scenario = sw._plain(load_yaml(scen).value)
    scenario["vehicles"][0]["speed_kmh"] = 120
    direct = vbgen.simulate(scenario, base_dir=str(scen.parent), progress=False)
    assert set(rec["summary"]["outputs"]) == set(direct.summary["outputs"])
    for name, out in direct.summary["outputs"].items():
        assert rec["summary"]["outputs"][name]["max_abs"] == pytest.approx(out["max_abs"], rel=1e-9)
    assert rec["summary"]["impact_factors"]["midspan"] == pytest.approx(
        direct.summary["impact_factors"]["midspan"], rel=1e-9)
    assert rec["contacts"]["mass/wheel"]["liftoff_events"] == 0
    assert rec["comfort"]["m"]["rms"] > 0


def test_cli_on_an_existing_scheduler(tmp_path, capsys, client):
    """``--scheduler ADDRESS``: the CLI runs on an existing cluster (here the fixture's; the
    command's own LocalCluster is the same :func:`sweep.dask_client` the fixture uses)."""
    path = _write_sweep(tmp_path / "in", "scenario: scenario.yaml\naxes:\n  seeds: [1, 2]\n"
                        "  speeds: [10.0]\n")
    out = tmp_path / "out"
    code = main(["sweep", str(path), "-o", str(out), "--scheduler", client.scheduler.address,
                 "--run-fn", f"{__name__}:quarter_car_run"])
    printed = capsys.readouterr().out
    assert code == 0, printed
    assert "2 runs: 2 complete" in printed
    assert len(pd.read_csv(out / sw.TABLE_NAME)) == 2
    # rerun: nothing to do, so no cluster is even started
    assert main(["sweep", str(path), "-o", str(out), "--run-fn",
                 f"{__name__}:quarter_car_run"]) == 0
    assert "(2 already done, 0 run now)" in capsys.readouterr().out
    # a run function that does not exist
    assert main(["sweep", str(path), "-o", str(out), "--run-fn", f"{__name__}:nope"]) == 2


def test_a_run_that_does_not_say_complete_is_not_reported_complete(tmp_path, client):
    """A summary without complete: true (a user's run function that leaves it out) is an
    incomplete run, listed with the reason, never counted as complete."""
    path = _write_sweep(tmp_path, "scenario: scenario.yaml\naxes:\n  seeds: [1, 2]\n")
    report = sw.run_sweep(path, tmp_path / "out", run_fn=silent_run, client=client,
                          progress=False, plots=False)
    assert not report.ok and len(report.incomplete) == 1
    (rec,) = report.incomplete
    assert rec["inputs"]["seed"] == 2 and "does not say complete: true" in rec["error"]


def test_a_sweep_over_traffic_seeds_keeps_each_realised_stream(tmp_path, client):
    """traffic.seed is an axis like any field; each run's folder holds its realised stream
    (traffic.csv, replayable), the one a direct run of that seed writes."""
    from vbgen import simulate
    bridge = Path(__file__).resolve().parents[2] / "examples" / "cable_stayed_small" / "bridge.yaml"
    scenario = {
        "bridge": str(bridge), "integrator": {"method": "wilson", "dt": 0.01},
        "end": {"time": 8.0}, "outputs": {"bridge": [{"name": "mid", "node": 25, "dof": "uz"}]},
        "traffic": {"seed": 1, "duration": 5.0,
                    "mix": [{"name": "truck", "module": "vbgen_generated.two_axle_truck",
                             "share": 1.0}],
                    "lanes": [{"lane": "east", "speed_kmh": 70,
                               "headway": {"distribution": "uniform", "min": 1.5, "max": 3.0}},
                              {"lane": "west", "speed_kmh": 60,
                               "headway": {"distribution": "uniform", "min": 1.5, "max": 3.0}}]}}
    path = tmp_path / "sweep.yaml"
    path.write_text(json.dumps({"scenario": scenario, "axes": {"traffic.seed": [1, 2]}}))
    out = tmp_path / "out"
    report = sw.run_sweep(path, out, client=client, progress=False)
    assert report.ok and report.ran == 2
    table = pd.read_csv(out / sw.TABLE_NAME)
    for seed, rid in zip(table["traffic.seed"], table["run_id"]):
        direct = simulate({**scenario, "traffic": {**scenario["traffic"], "seed": int(seed)}},
                          progress=False)
        assert (out / "runs" / rid / "traffic.csv").read_text() == direct.files["traffic.csv"]
    texts = {(out / "runs" / rid / "traffic.csv").read_text() for rid in table["run_id"]}
    assert len(texts) == 2
