"""vbgen rerun OUTDIR -o NEWDIR (vbgen.commands.rerun, docs/provenance.md): a run made again
from its output folder alone, its inputs deleted; copies checked against their SHA-256.

The run is the shipped sprung-mass example, copied to a folder of the test's own, shortened to
0.3 s and run from there; that folder is deleted before every rerun."""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from vbgen.cli import main

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    """(the run's folder, {role: sha256 of the original input, by hashlib}); the originals
    are deleted."""
    import vbgen

    tmp = tmp_path_factory.mktemp("rerun")
    src = tmp / "src"
    shutil.copytree(ROOT / "examples" / "sprung_mass_beam", src / "examples" / "sprung_mass_beam")
    (src / "vehicles").mkdir()
    shutil.copy(ROOT / "vehicles" / "sprung_mass.yaml", src / "vehicles" / "sprung_mass.yaml")
    scen = src / "examples" / "sprung_mass_beam" / "scenario.yaml"
    scen.write_text(scen.read_text().replace("end: {tail: 0.5}", "end: {time: 0.3}"))
    digests = {role: hashlib.sha256(p.read_bytes()).hexdigest() for role, p in
               (("scenario", scen), ("bridge", scen.parent / "bridge.yaml"),
                ("vehicles[0].vehicle", src / "vehicles" / "sprung_mass.yaml"))}
    out = tmp / "out"
    vbgen.simulate(scen, progress=False).write(out)
    shutil.rmtree(src)      # from here on, only the output folder
    return out, digests


def _copy_of(out: Path, dest: Path) -> Path:
    shutil.copytree(out, dest)
    return dest


def _variables(path: Path) -> dict:
    import xarray as xr

    with xr.open_dataset(path, engine="h5netcdf") as ds:
        return {name: ds[name].values.copy() for name in ds.variables}


def test_rerun_from_the_folder_alone_reproduces_the_results(made, tmp_path, capsys):
    out, digests = made
    new = tmp_path / "new"
    assert main(["rerun", str(out), "-o", str(new), "--no-progress"]) == 0
    assert "the results equal the old ones" in capsys.readouterr().out
    # independent of the command's own comparison: every variable, element by element
    old_vars, new_vars = _variables(out / "response.nc"), _variables(new / "response.nc")
    assert set(old_vars) == set(new_vars) and "bridge_displacement" in old_vars
    for name, value in old_vars.items():
        np.testing.assert_array_equal(new_vars[name], value, err_msg=name)
    prov = json.loads((new / "summary.json").read_text())["provenance"]
    assert {f["role"]: f["sha256"] for f in prov["inputs"]} == digests
    assert prov["rerun_of"]["folder"] == str(out.resolve())
    # the new folder can be run again in turn: it holds its own copies
    assert (new / "inputs" / "manifest.json").is_file()


def test_results_that_differ_exit_1_and_name_the_variable(made, tmp_path, capsys):
    """The old histories changed by a known amount: the rerun reports that amount."""
    import xarray as xr

    out = _copy_of(made[0], tmp_path / "old")
    with xr.open_dataset(out / "response.nc", engine="h5netcdf") as ds:
        ds = ds.load()
    ds["contact_force"] = ds["contact_force"] + 2.5
    ds.to_netcdf(out / "response.nc", engine="h5netcdf")
    assert main(["rerun", str(out), "-o", str(tmp_path / "new"), "--no-progress"]) == 1
    lines = capsys.readouterr().out.splitlines()
    line = next(x for x in lines if x.split()[0] == "contact_force")
    assert "DIFFERS" in line and float(line.split("=")[1].split()[0]) == pytest.approx(2.5)
    assert not any("DIFFERS" in x for x in lines if x.split()[0] == "bridge_displacement")
    # a tolerance above the change accepts it
    assert main(["rerun", str(out), "-o", str(tmp_path / "new2"), "--atol", "3",
                 "--no-progress"]) == 0


@pytest.mark.parametrize("how", ["edit", "delete"])
def test_a_changed_or_missing_copy_is_bad_input_naming_it(made, tmp_path, capsys, how):
    out = _copy_of(made[0], tmp_path / "old")
    manifest = json.loads((out / "inputs" / "manifest.json").read_text())
    copy = out / next(f["copy"] for f in manifest["files"] if f["role"] == "bridge")
    if how == "edit":
        copy.write_text(copy.read_text().replace("2.943e10", "2.9e10", 1) + "\n")
    else:
        copy.unlink()
    new = tmp_path / "new"
    assert main(["rerun", str(out), "-o", str(new)]) == 2
    err = capsys.readouterr().err
    assert str(copy) in err and ("changed" in err if how == "edit" else "missing" in err)
    assert not new.exists()


def test_a_folder_without_provenance_is_bad_input(tmp_path, capsys):
    (tmp_path / "old").mkdir()
    (tmp_path / "old" / "summary.json").write_text(json.dumps({"complete": True}))
    assert main(["rerun", str(tmp_path / "old"), "-o", str(tmp_path / "new")]) == 2
    assert "records no provenance" in capsys.readouterr().err
