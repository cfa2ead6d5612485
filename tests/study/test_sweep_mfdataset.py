"""A sweep's runs opened together: ``xarray.open_mfdataset`` over OUTDIR/runs/*/response.nc
gives a ``run`` dimension labelled by run id, with the axis values as coordinates along it
(vbgen.study.provenance.label_run, docs/provenance.md); each run's provenance names its sweep.

Two runs of the shipped sprung-mass example (90 and 120 km/h, zipped with two suspension
stiffnesses), on a one-worker cluster in this process."""

from __future__ import annotations

import glob
import hashlib
import json
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from vbgen.study import sweep as sw

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "examples" / "sprung_mass_beam" / "scenario.yaml"
#: What the runs' datasets are opened with (docs/provenance.md): outer join on time, as runs
#: at other speeds last other times.
OPEN = {"join": "outer", "data_vars": "minimal", "coords": "different", "compat": "equals"}


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    """(sweep file, report) of the two-run sweep."""
    from distributed import Client

    from vbgen.coupled import fused

    tmp = tmp_path_factory.mktemp("mf")
    path = tmp / "sweep.yaml"
    path.write_text(f"scenario: {SCENARIO}\naxes:\n  speeds_kmh: [90, 120]\n"
                    "  vehicles[0].parameters.kv: [1595.0e3, 3190.0e3]\n"
                    "zip: [[speeds_kmh, 'vehicles[0].parameters.kv']]\n")
    overlap = fused.OVERLAP_ALLOWED     # a worker in this process sets it for its runs
    try:
        with Client(processes=False, n_workers=1, threads_per_worker=1,
                    dashboard_address=None) as client:
            report = sw.run_sweep(path, tmp / "out", client=client, progress=False, plots=False)
    finally:
        fused.OVERLAP_ALLOWED = overlap
    assert report.ok, [r.get("error") for r in report.failed]
    return path, report


@pytest.mark.parametrize("combine", [{"combine": "by_coords"},
                                     {"combine": "nested", "concat_dim": "run"}])
def test_open_mfdataset_gives_a_labelled_run_dimension(swept, combine):
    _, report = swept
    files = sorted(glob.glob(str(report.outdir / "runs" / "*" / "response.nc")))
    by_id = {r["run_id"]: r for r in report.records}
    assert len(files) == 2 == len(by_id)
    with xr.open_mfdataset(files, **combine, **OPEN) as ds:
        ds = ds.load()
    assert ds["bridge_displacement"].dims[0] == "run"
    assert sorted(ds["run"].values.tolist()) == sorted(by_id)
    for rid in ds["run"].values.tolist():
        rec = by_id[rid]
        one = ds.sel(run=rid)
        assert float(one["speed_kmh"]) == rec["inputs"]["speed_kmh"]
        assert float(one["vehicles[0].parameters.kv"]) == rec["inputs"]["vehicles[0].parameters.kv"]
        assert int(one["run_index"]) == rec["index"]
        # the combined histories are each run's own, NaN after its end (runs last other times)
        with xr.open_dataset(report.outdir / "runs" / rid / "response.nc") as own:
            ref = own["bridge_displacement"].isel(run=0).values
        got = one["bridge_displacement"].values
        np.testing.assert_array_equal(got[: len(ref)], ref)
        assert np.isnan(got[len(ref):]).all()
        # the maxima the sweep's table lists, from the combined dataset
        mid = one["bridge_displacement"].sel(bridge_output="midspan").values
        assert np.nanmax(np.abs(mid)) == rec["summary"]["outputs"]["midspan"]["max_abs"]
    assert ds.sizes["time"] == max(ds.sel(run=r)["bridge_displacement"].notnull().any(
        "bridge_output").sum().item() for r in by_id)


def test_each_run_records_its_sweep_in_its_provenance(swept):
    path, report = swept
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    base = hashlib.sha256(SCENARIO.read_bytes()).hexdigest()
    for rec in report.records:
        folder = report.outdir / "runs" / rec["run_id"]
        prov = json.loads((folder / "summary.json").read_text())["provenance"]
        assert prov["sweep"]["run_id"] == rec["run_id"] and prov["sweep"]["sha256"] == digest
        assert prov["sweep"]["base_file_sha256"] == base
        assert prov["sweep"]["inputs"] == rec["inputs"]
        assert prov["scenario"]["mapping"] == json.loads((folder / "scenario.json").read_text())
        with xr.open_dataset(folder / "response.nc") as ds:
            assert json.loads(ds.attrs["vbgen_provenance"]) == prov
