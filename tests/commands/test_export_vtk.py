"""``vbgen export-vtk`` and the scenario output ``outputs.field`` it animates.

References: a bridge output's own history (a second method: the output row of the recorded
outputs against the full DOF vector mapped to the nodes, at the times both have); the run's
dataset for the exported files; the bridge model's modal solve for the mode files; for the bad
inputs, what the message must name (the key, the value, the fix).
"""

from __future__ import annotations

import argparse
import json
import shutil
import warnings
import xml.etree.ElementTree as ET
from pathlib import Path

import meshio
import numpy as np
import pytest
import xarray as xr

import vbgen
from vbgen.bridge import load_bridge
from vbgen.commands import export_vtk
from vbgen.errors import InputError
from vbgen.study import field_record

ROOT = Path(__file__).resolve().parents[2]
SM = ROOT / "examples" / "sprung_mass_beam"
BEAM3D = ROOT / "examples" / "ss_beam_3d" / "bridge.yaml"


def export(*argv) -> int:
    """Run the command as ``vbgen export-vtk ARGV`` would (its own parser)."""
    parser = argparse.ArgumentParser()
    export_vtk.add_arguments(parser)
    return export_vtk.run(parser.parse_args([str(a) for a in argv]))


def scenario(field=None, **changes):
    sc = {"bridge": "bridge.yaml",
          "vehicles": [{"name": "mass", "module": "vbgen_generated.sprung_mass", "lane": "lane1",
                        "start": 5.0, "speed_kmh": 100}],
          "integrator": {"method": "wilson", "dt": 0.002}, "end": {"time": 0.4},
          "outputs": {"bridge": [{"name": "midspan", "node": 10, "dof": "uz"},
                                 {"name": "rot5", "node": 5, "dof": "ry"}]}}
    if field is not None:
        sc["outputs"]["field"] = field
    sc.update(changes)
    return sc


def simulate(sc):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return vbgen.simulate(sc, base_dir=SM, progress=False)


def messages(exc) -> str:
    return "\n".join(str(p) for p in exc.value.problems)


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    """A short run with the field every 0.01 s (5 steps), written as a run folder."""
    out = tmp_path_factory.mktemp("run") / "out"
    res = simulate(scenario({"every": 0.01}))
    res.write(out)
    return out, res


def _history(ds, name):
    """A bridge output's history from whichever variable holds it (translation or rotation)."""
    for var in ("bridge_displacement", "bridge_rotation"):
        if var in ds:
            dim = next(d for d in ds[var].dims if d != "time")
            if name in [str(v) for v in ds[var][dim].values]:
                return ds[var].sel({dim: name})
    raise KeyError(name)


def test_field_equals_the_recorded_outputs_at_the_common_times(run_dir):
    _, res = run_dir
    ds = res.dataset
    fd, fr = ds["field_displacement"], ds["field_rotation"]
    assert fd.attrs["units"] == "m" and fr.attrs["units"] == "rad"
    assert fd.sizes == {"field_time": 41, "node": 21, "component": 3}   # 0.4 s / 0.01 s + 1
    ft = fd["field_time"].values
    assert np.array_equal(ft, ds["time"].values[::5])                    # the run's own times
    for name, node, var, comp in (("midspan", "10", fd, "z"), ("rot5", "5", fr, "y")):
        hist = _history(ds, name).sel(time=ft).values
        got = var.sel(node=node, component=comp).values
        assert np.abs(hist).max() > 0
        assert np.abs(got - hist).max() <= 1e-12 * np.abs(hist).max(), name
    # supports hold: uz at both ends is zero in every frame
    assert np.all(fd.sel(node=["0", "20"], component="z").values == 0.0)


def test_export_of_a_run_writes_the_dataset_as_a_series(run_dir, tmp_path):
    out, res = run_dir
    assert export(out, "-o", tmp_path / "vtk") == 0
    ds = xr.open_dataset(out / "response.nc", engine="h5netcdf")
    sets = ET.parse(tmp_path / "vtk" / "displacement.pvd").getroot().find("Collection").findall("DataSet")
    ft = ds["field_time"].values
    assert [float(s.get("timestep")) for s in sets] == ft.tolist()
    for k in (0, 17, len(sets) - 1):
        mesh = meshio.read(tmp_path / "vtk" / sets[k].get("file"))
        assert np.array_equal(mesh.point_data["displacement"], ds["field_displacement"].values[k])
        assert np.array_equal(mesh.point_data["rotation"], ds["field_rotation"].values[k])
    model = load_bridge(SM / "bridge.yaml")
    mesh = meshio.read(tmp_path / "vtk" / "mesh.vtu")
    assert np.array_equal(mesh.points, model.nodes.xyz)
    assert np.array_equal(mesh.cells[0].data, model.elements.nodes)
    ds.close()


def test_bridge_export_writes_mesh_and_modes(tmp_path):
    assert export(BEAM3D, "-o", tmp_path / "vtk", "--modes", "3") == 0
    model = load_bridge(BEAM3D)
    ref = model.modal(3)                              # a second solve of the same problem
    sets = ET.parse(tmp_path / "vtk" / "modes.pvd").getroot().find("Collection").findall("DataSet")
    assert len(sets) == 3
    for j, s in enumerate(sets):
        mesh = meshio.read(tmp_path / "vtk" / s.get("file"))
        assert float(s.get("timestep")) == j + 1
        assert mesh.field_data["frequency_hz"][0] == pytest.approx(ref.frequencies[j], rel=1e-9)
        want = (model.T @ ref.shapes[:, j]).reshape(-1, 6)
        got = np.hstack([mesh.point_data["displacement"], mesh.point_data["rotation"]])
        sign = np.sign(np.sum(got * want))
        assert np.abs(got - sign * want).max() <= 1e-7 * np.abs(want).max()
    # written whole, and not over an earlier export without --overwrite
    with pytest.raises(InputError) as exc:
        export(BEAM3D, "-o", tmp_path / "vtk", "--modes", "1")
    assert "--overwrite" in messages(exc)
    assert export(BEAM3D, "-o", tmp_path / "vtk", "--modes", "1", "--overwrite") == 0
    assert not (tmp_path / "vtk" / "mode_002.vtu").exists()


def test_run_without_field_is_refused_naming_its_outputs(tmp_path):
    out = tmp_path / "out"
    simulate(scenario(end={"time": 0.02})).write(out)
    with pytest.raises(InputError) as exc:
        export(out, "-o", tmp_path / "vtk")
    text = messages(exc)
    assert "no displacement field" in text and "midspan" in text and "rot5" in text
    assert "outputs: {field: {every:" in text
    assert not (tmp_path / "vtk").exists()


def test_bridge_file_of_another_model_is_refused(run_dir, tmp_path):
    out, _ = run_dir
    with pytest.raises(InputError) as exc:
        export(out, "-o", tmp_path / "vtk", "--bridge", BEAM3D)
    assert "not the one the run" in messages(exc)


def test_run_folder_moved_away_from_its_inputs_finds_the_copy_or_asks(run_dir, tmp_path):
    out, _ = run_dir
    moved = tmp_path / "moved"
    shutil.copytree(out, moved)
    # the field's bridge_file attribute points at the example; hide every way but --bridge
    with xr.open_dataset(moved / "response.nc", engine="h5netcdf") as ds:
        ds = ds.load()
    ds["field_displacement"].attrs["bridge_file"] = str(tmp_path / "gone.yaml")
    (moved / "response.nc").unlink()
    ds.to_netcdf(moved / "response.nc", engine="h5netcdf")
    summary = json.loads((moved / "summary.json").read_text())
    summary["scenario"] = "<scenario>"
    (moved / "summary.json").write_text(json.dumps(summary))
    shutil.rmtree(moved / "inputs", ignore_errors=True)
    with pytest.raises(InputError) as exc:
        export(moved, "-o", tmp_path / "vtk")
    assert "--bridge" in messages(exc)
    assert export(moved, "-o", tmp_path / "vtk", "--bridge", SM / "bridge.yaml") == 0


@pytest.mark.parametrize("field, key, words", [
    ({"every": 0}, "outputs.field.every", "must be > 0"),
    ({"every": -0.1}, "outputs.field.every", "must be > 0"),
    ({"every": 0.001}, "outputs.field.every", "shorter than the time step dt = 0.002"),
    ({"every_steps": 0}, "outputs.field.every_steps", "must be > 0"),
    ({"every_steps": 2.5}, "outputs.field.every_steps", "whole number"),
    ({"every": 0.1, "every_steps": 3}, "outputs.field", "exactly one"),
    ({}, "outputs.field", "exactly one"),
    ({"evry": 0.1}, "outputs.field.evry", "unknown key"),
    (0.1, "outputs.field", "must be a mapping"),
])
def test_bad_field_interval_is_refused(field, key, words):
    with pytest.raises(InputError) as exc:
        simulate(scenario(field))
    text = messages(exc)
    assert f"[{key}]" in text and words in text and "Fix:" in text, text


def test_field_beyond_the_size_limit_is_refused_with_an_interval_that_fits(monkeypatch):
    # 0.4 s at dt 0.002 s: 200 steps; 21 nodes × 6 = 126 values a frame
    monkeypatch.setattr(field_record, "MAX_FIELD_VALUES", 126 * 11)     # 11 frames at most
    with pytest.raises(InputError) as exc:
        simulate(scenario({"every_steps": 1}))
    text = messages(exc)
    assert "[outputs.field.every_steps]" in text and "201 frames" in text
    assert "larger interval" in text
    suggested = float(text.split("every ≥ ")[1].split(" s")[0])
    assert suggested == pytest.approx(0.04)          # 200 steps / 10 frames after t = 0
    from vbgen.study.scenario import load_scenario
    sc = load_scenario(scenario({"every": suggested}), base_dir=SM)
    assert sc.field_output.n_frames * 126 <= 126 * 11
