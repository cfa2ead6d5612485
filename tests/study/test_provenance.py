"""Provenance of a run (vbgen.study.provenance, docs/provenance.md): versions, seeds, the
SHA-256 of every input file, the scenario as read, in summary.json and in response.nc, and the
copies of the inputs in OUTDIR/inputs/.

One short run of the shipped sprung-mass example, copied first to a folder of the test's own
(with a seeded rough road and a 0.3 s end, so the seeds have something to record)."""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]


def copy_example(dest: Path) -> Path:
    """examples/sprung_mass_beam/ and the vehicle file it names, with their relative layout,
    into ``dest``; the scenario with a rough road (seed 7) and a 0.3 s end. Returns the
    scenario file."""
    shutil.copytree(ROOT / "examples" / "sprung_mass_beam", dest / "examples" / "sprung_mass_beam")
    (dest / "vehicles").mkdir(parents=True)
    shutil.copy(ROOT / "vehicles" / "sprung_mass.yaml", dest / "vehicles" / "sprung_mass.yaml")
    scen = dest / "examples" / "sprung_mass_beam" / "scenario.yaml"
    text = scen.read_text().replace("end: {tail: 0.5}", "end: {time: 0.3}")
    assert "end: {time: 0.3}" in text
    scen.write_text(text + "roughness: {psd: iso8608, class: A, seed: 7, length: 64, "
                           "points: 1024}\n")
    return scen


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """(scenario file, the written folder, the results, sha256 of each input by hashlib)."""
    import vbgen

    tmp = tmp_path_factory.mktemp("prov")
    scen = copy_example(tmp / "src")
    files = {"scenario": scen, "bridge": scen.parent / "bridge.yaml",
             "vehicles[0].vehicle": tmp / "src" / "vehicles" / "sprung_mass.yaml"}
    digests = {role: hashlib.sha256(p.read_bytes()).hexdigest() for role, p in files.items()}
    res = vbgen.simulate(scen, progress=False)
    out = tmp / "out"
    res.write(out)
    return scen, out, res, digests


def test_summary_records_versions_seeds_and_input_hashes(run):
    import numba
    import numpy
    import scipy
    import sympy

    import vbgen

    scen, out, _, digests = run
    prov = json.loads((out / "summary.json").read_text())["provenance"]
    # the versions by importlib.metadata, against each module's own __version__
    assert prov["versions"]["vbgen"] == vbgen.__version__
    for mod in (numpy, scipy, numba, sympy):
        assert prov["versions"][mod.__name__] == mod.__version__
    assert prov["seeds"]["roughness"] == 7
    assert {f["role"]: f["sha256"] for f in prov["inputs"]} == digests
    sizes = {f["role"]: f["size"] for f in prov["inputs"]}
    assert sizes["bridge"] == (scen.parent / "bridge.yaml").stat().st_size
    # the scenario as read equals the file read by another YAML reader
    assert prov["scenario"]["mapping"] == yaml.safe_load(scen.read_text())
    assert prov["scenario"]["given_as"] == "file"
    assert prov["resolved"]["dt"] == 0.001 and prov["resolved"]["n_steps"] == 300


def test_netcdf_holds_the_same_provenance(run):
    import numpy
    import xarray as xr

    _, out, _, _ = run
    summary = json.loads((out / "summary.json").read_text())["provenance"]
    with xr.open_dataset(out / "response.nc", engine="h5netcdf") as ds:
        attrs = dict(ds.attrs)
    assert json.loads(attrs["vbgen_provenance"]) == summary
    assert attrs["numpy_version"] == numpy.__version__


def test_inputs_are_copied_with_their_layout_and_a_manifest(run):
    scen, out, _, digests = run
    manifest = json.loads((out / "inputs" / "manifest.json").read_text())
    copies = {f["role"]: out / f["copy"] for f in manifest["files"]}
    for role, digest in digests.items():
        assert hashlib.sha256(copies[role].read_bytes()).hexdigest() == digest
    # the scenario's relative paths hold between the copies as between the originals
    assert copies["bridge"].parent == copies["scenario"].parent
    vehicle = yaml.safe_load(scen.read_text())["vehicles"][0]["vehicle"]
    assert (copies["scenario"].parent / vehicle).resolve() == copies["vehicles[0].vehicle"].resolve()
    assert out / manifest["scenario"] == copies["scenario"]


def test_an_input_changed_after_the_run_is_not_copied(run, tmp_path):
    """A copy must be what ran: an input edited between the run and the write is refused."""
    from vbgen.errors import VbgenError

    scen, _, res, _ = run
    bridge = scen.parent / "bridge.yaml"
    original = bridge.read_bytes()
    try:
        bridge.write_bytes(original + b"# edited\n")
        with pytest.raises(VbgenError, match="bridge.yaml changed"):
            res.write(tmp_path / "again")
    finally:
        bridge.write_bytes(original)
    assert not (tmp_path / "again").exists()
