"""A sweep (and a case study) checks its base scenario, its axis values and its comfort points
before any run starts: every hostile case is exit 2 from ``vbgen.cli.main``, stderr names the
sweep file (and the base scenario's file and line where the problem is there), OUTDIR is not
created and no Dask cluster is started. ``--workers`` is bounded. A case study with section
point A only writes its tables and figures.

The workspace is the corpus's base (tests/corpus/base: scenario.yaml, bridge.yaml, with
vehicles/sprung_mass.yaml), 150 steps a run; the sweep over it varies the speed.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from vbgen import limits
from vbgen.cli import main
from vbgen.errors import InputError
from vbgen.study import sweep as sw

ROOT = Path(__file__).resolve().parents[2]
BASE = ROOT / "tests" / "corpus" / "base"
SWEEP = "description: test sweep\nscenario: scenario.yaml\naxes:\n  speeds: [15.0, 20.0]\nretries: 0\n"


@pytest.fixture
def ws(tmp_path: Path) -> Path:
    """The corpus's valid base inputs in tmp_path/ws, and a sweep.yaml over them."""
    ws = tmp_path / "ws"
    ws.mkdir()
    for name in ("scenario.yaml", "bridge.yaml", "study.yaml", "study_scenario.yaml",
                 "bridge3d.yaml"):
        shutil.copy2(BASE / name, ws / name)
    shutil.copy2(ROOT / "vehicles" / "sprung_mass.yaml", ws / "sprung_mass.yaml")
    (ws / "sweep.yaml").write_text(SWEEP)
    return ws


@pytest.fixture
def no_cluster(monkeypatch):
    """Any attempt to start or reach a Dask cluster fails the test."""
    def never(*args, **kwargs):
        raise AssertionError("a Dask cluster was started")

    monkeypatch.setattr(sw, "dask_client", never)
    monkeypatch.setattr("distributed.LocalCluster", never)
    monkeypatch.setattr("distributed.Client", never)


def edit(path: Path, old: str, new: str) -> None:
    text = path.read_text()
    assert old in text, old
    path.write_text(text.replace(old, new, 1))


def line_of(path: Path, text: str) -> int:
    return next(i for i, t in enumerate(path.read_text().splitlines(), 1) if text in t)


def sweep_fails(ws: Path, capsys, *extra: str) -> str:
    """Run the sweep; it must exit 2, write nothing, and print no traceback. Its stderr."""
    code = main(["sweep", str(ws / "sweep.yaml"), "-o", str(ws / "out"), "--workers", "1",
                 "--no-progress", *extra])
    err = capsys.readouterr().err
    assert code == 2, err
    assert not (ws / "out").exists()
    assert "Traceback" not in err and "nothing was written" in err
    return err


# ---------------------------------------------------------------------------------------------
# axis values
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("axis, values, value, words", [
    ("vehicles[0].parameters.kv", "[abc, 1.0e6]", "'abc'", "'kv' must be a number"),
    ("vehicles[0].parameters.kv", "[-1.0e6, 1.0e6]", "-1000000.0", "coefficient k is -1e+06"),
    ("vehicles[0].parameters.Mv", "[0.0, 5750.0]", "0.0", "the mass is 0 kg"),
    ("vehicles[0].parameters.Mv", "[5750.0, 0.0]", "0.0", "the mass is 0 kg"),   # not the first
    ("integrator.dt", "[-0.002, 0.002]", "-0.002", "'dt' must be > 0"),
    ("integrator.dt", "[0.002, fine]", "'fine'", "'dt' must be a number"),
])
def test_a_bad_axis_value_is_refused_at_its_axis(ws, capsys, no_cluster, axis, values, value,
                                                 words):
    sweep = ws / "sweep.yaml"
    sweep.write_text(SWEEP.replace("retries: 0", f"  {axis}: {values}\nretries: 0"))
    err = sweep_fails(ws, capsys)
    line = line_of(sweep, axis)
    problems = [ln for ln in err.splitlines() if ln.startswith("error:")]
    assert len(problems) == 1, err
    assert f"{sweep}:{line}: [axes.{axis}] with {axis} = {value} " in problems[0]
    assert words in problems[0]


def test_a_zipped_axis_value_is_refused_at_the_axis_it_is_on(ws, capsys, no_cluster):
    """In a zip group the problem is at the axis whose field it is about, with that value."""
    sweep = ws / "sweep.yaml"
    sweep.write_text(SWEEP.replace("retries: 0", "  integrator.dt: [0.002, -0.001]\n"
                                   "zip: [[speeds, integrator.dt]]\nretries: 0"))
    err = sweep_fails(ws, capsys)
    assert f"{sweep}:{line_of(sweep, 'integrator.dt:')}: [axes.integrator.dt] with " \
           "integrator.dt = -0.001 the run's scenario is invalid" in err


def test_every_bad_value_of_a_product_is_reported_once(ws, capsys, no_cluster):
    """Two axes, a bad first value on one of them: reported once (not once per run of the
    other axis), and a bad later value of the other axis too."""
    sweep = ws / "sweep.yaml"
    sweep.write_text(SWEEP.replace("speeds: [15.0, 20.0]", "speeds: [15.0, 20.0, 25.0]")
                     .replace("retries: 0", "  vehicles[0].parameters.kv: [-1.0e6, 1.0e6, abc]\n"
                              "retries: 0"))
    err = sweep_fails(ws, capsys)
    problems = [ln for ln in err.splitlines() if ln.startswith("error:")]
    assert len(problems) == 2, err
    assert "kv = -1000000.0" in problems[0] and "kv = 'abc'" in problems[1]


# ---------------------------------------------------------------------------------------------
# the base scenario
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("old, new, key, words", [
    ("dt: 0.002", "dt: -0.002", "integrator.dt", "'dt' must be > 0"),
    ("outputs:", "outptus:", "outptus", "unknown key 'outptus'"),
    ("vehicle: sprung_mass.yaml,", "module: this,", "vehicles[0].module",
     "is not a generated vehicle module"),
])
def test_a_bad_base_scenario_is_refused_at_its_own_line(ws, capsys, no_cluster, old, new, key,
                                                        words):
    scenario = ws / "scenario.yaml"
    edit(scenario, old, new)
    err = sweep_fails(ws, capsys)
    line = line_of(scenario, new)
    assert f"{scenario}:{line}: [{key}] " in err and words in err
    assert f"the base scenario of {ws / 'sweep.yaml'}" in err
    assert "Beautiful is better than ugly" not in err      # module: this was never imported


def test_a_bad_vehicle_of_the_base_scenario_is_refused_at_the_vehicle_file(ws, capsys,
                                                                           no_cluster):
    vehicle = ws / "sprung_mass.yaml"
    edit(vehicle, "mass: Mv,", "mass: -5750,")
    err = sweep_fails(ws, capsys)
    assert f"{vehicle}:{line_of(vehicle, 'mass: -5750')}: [bodies[0].mass]" in err
    assert "the mass is -5750 kg" in err
    assert str(ws / "sweep.yaml") in err


def test_a_bad_inline_base_scenario_is_refused_in_the_sweep_file(ws, capsys, no_cluster):
    scenario = json.loads(json.dumps(_plain_yaml(ws / "scenario.yaml")))
    scenario["integrator"]["dt"] = -0.002
    sweep = ws / "sweep.yaml"
    sweep.write_text(SWEEP.replace("scenario: scenario.yaml", "scenario: " + json.dumps(scenario)))
    err = sweep_fails(ws, capsys)
    assert f"{sweep}:{line_of(sweep, 'scenario:')}: [scenario.integrator.dt]" in err


def _plain_yaml(path: Path):
    from vbgen.yamlio import load_yaml
    return load_yaml(path).plain()


# ---------------------------------------------------------------------------------------------
# comfort points
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("point, words", [
    ("{name: seat, body: chassis, at: [0.0, 0.0, 1.0]}", "has no body 'chassis'"),
    ("{name: seat, body: mass, vehicle: truck, at: [0.0, 0.0, 1.0]}", "no vehicle 'truck'"),
])
def test_a_comfort_point_the_vehicle_cannot_have_is_refused(ws, capsys, no_cluster, point, words):
    sweep = ws / "sweep.yaml"
    sweep.write_text(SWEEP + f"comfort:\n  - {point}\n")
    err = sweep_fails(ws, capsys)
    assert f"{sweep}:{line_of(sweep, 'name: seat')}: [comfort[0]] comfort point 'seat'" in err
    assert words in err and "mass: mass" in err          # the bodies there are


# ---------------------------------------------------------------------------------------------
# the covering set and its cost
# ---------------------------------------------------------------------------------------------
def test_the_covering_set_has_every_value_once_not_the_product(ws, monkeypatch):
    """3 speeds × 4 stiffnesses (zipped with 4 start positions): 1 + 2 + 3 = 6 scenarios
    checked, not 12, and every value of every axis is among them."""
    sweep = ws / "sweep.yaml"
    sweep.write_text(SWEEP.replace("speeds: [15.0, 20.0]", "speeds: [15.0, 20.0, 25.0]")
                     .replace("retries: 0", "  vehicles[0].parameters.kv: [1.0e6, 2.0e6, 3.0e6, 4.0e6]\n"
                              "  vehicles[0].start: [3.0, 3.5, 4.0, 4.5]\n"
                              'zip: [["vehicles[0].parameters.kv", "vehicles[0].start"]]\nretries: 0'))
    spec = sw.load_sweep(sweep)
    runs = sw.expand(spec)
    cover = sw.covering_runs(spec, runs)
    assert len(runs) == 12 and len(cover) == 6
    for axis in spec.axes:
        assert {json.dumps(r.inputs[axis.label]) for r, _ in cover} == \
               {json.dumps(v) for v in axis.values}
    import vbgen.study.scenario as scenario_module
    loaded = []
    real = scenario_module.load_scenario

    def counting(scenario, **kw):
        loaded.append(scenario)
        return real(scenario, **kw)

    monkeypatch.setattr(scenario_module, "load_scenario", counting)
    sw.check_runs(spec, runs)
    assert len(loaded) == 6


def test_a_run_function_of_the_users_is_not_checked(ws, tmp_path):
    """The check is for vbgen's run functions only: a user's may read any scenario dict."""
    assert sw._reads_vbgen_scenarios(sw.simulate_run)
    assert not sw._reads_vbgen_scenarios(lambda scenario, base_dir: None)


# ---------------------------------------------------------------------------------------------
# --workers
# ---------------------------------------------------------------------------------------------
@pytest.mark.parametrize("n", ["0", "-3", "1000000"])
def test_workers_out_of_bounds_are_refused(ws, capsys, no_cluster, n):
    code = main(["sweep", str(ws / "sweep.yaml"), "-o", str(ws / "out"), "--workers", n])
    err = capsys.readouterr().err
    assert code == 2 and "[--workers]" in err and "Traceback" not in err
    assert not (ws / "out").exists()
    if n == "1000000":
        assert str(sw.max_workers()) in err and "--lift-limits" in err


def test_lift_limits_lifts_the_workers_bound(ws, capsys, monkeypatch):
    """With --lift-limits a million workers is asked of the cluster (here a stand-in that
    records the number and stops)."""
    asked = []
    real_client = sw.dask_client

    def fake_client(scheduler=None, workers=None, **kw):
        asked.append(workers)
        raise InputError(sw.Problem("command line", None, "--workers", "stand-in", "none"))

    monkeypatch.setattr(sw, "dask_client", fake_client)
    try:
        code = main(["sweep", str(ws / "sweep.yaml"), "-o", str(ws / "out"), "--workers",
                     "1000000", "--no-progress", "--lift-limits"])
    finally:
        limits.lift(False)
    assert code == 2 and asked == [1_000_000], capsys.readouterr().err
    assert sw.workers_problem(1_000_000) is not None and sw.workers_problem(2) is None
    with pytest.raises(InputError, match="--workers"):
        with real_client(workers=10 ** 6):
            pass


# ---------------------------------------------------------------------------------------------
# valid inputs still run
# ---------------------------------------------------------------------------------------------
def test_a_valid_sweep_still_runs(tmp_path, capsys):
    """examples/sweep_small with reduced axes (2 runs) on a local cluster of one worker."""
    scen = ROOT / "examples" / "sprung_mass_beam" / "scenario.yaml"
    path = tmp_path / "sweep.yaml"
    path.write_text(f"scenario: {scen}\naxes:\n  speeds_kmh: [140]\n"
                    "  vehicles[0].parameters.kv: [1595.0e3, 3190.0e3]\nretries: 0\n"
                    "comfort:\n  - {name: sprung_mass, body: mass, at: [0.0, 0.0, 1.0], axis: z}\n")
    code = main(["sweep", str(path), "-o", str(tmp_path / "out"), "--workers", "1",
                 "--no-progress"])
    out = capsys.readouterr()
    assert code == 0, out.err + out.out
    assert "2 runs: 2 complete" in out.out


def test_a_bad_study_axis_is_refused_before_any_run(ws, capsys):
    study = ws / "study.yaml"
    edit(study, "retries: 0", "  integrator.dt: [0.005, -0.005]\nretries: 0")
    code = main(["casestudy", str(study), "-o", str(ws / "out"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 2 and not (ws / "out").exists(), err
    assert f"{study}:{line_of(study, 'integrator.dt')}: [axes.integrator.dt] with " \
           "integrator.dt = -0.005" in err


def test_a_case_study_with_point_a_only_writes_its_tables(ws, capsys):
    """No section point B: Table 2 takes A, the impact factors are A's (the paper's are at B,
    so no comparison), the figures of B are left out."""
    edit(ws / "study_scenario.yaml", "    - {name: B, north: 2, south: 12}\n", "")
    edit(ws / "study.yaml", "speeds_kmh: [40, 60]", "speeds_kmh: [60]")
    out = ws / "out"
    code = main(["casestudy", str(ws / "study.yaml"), "-o", str(out), "--quiet"])
    printed = capsys.readouterr()
    assert code == 0, printed.err
    impact = (out / "impact_factors.csv").read_text().splitlines()
    assert impact[0].startswith("point,") and {r.split(",")[0] for r in impact[1:]} == {"A"}
    assert "| A | 60 |" in (out / "table2.md").read_text()
    assert (out / "figure5_point_A_vertical.png").is_file()
    assert not (out / "figure6_point_B_vertical.png").exists()
