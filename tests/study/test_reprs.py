"""``Results.to_dataframe`` (a tidy table of one variable) and the notebook reprs of Results,
BridgeModel and a compiled vehicle (docs/netcdf.md, "Tables and notebooks").

References: the table is compared element by element with the variable's array, looked up by
its labels (``.sel``), and its length with the product of the variable's dimensions; the
bridge's counts with the YAML written by hand (21 nodes along a 20-element 2D beam: 3 DOFs
per node less the 3 the supports fix = 60 free DOFs); the vehicle's frequency with
f = √(k/m)/2π of the sprung mass's own parameters.
"""

from __future__ import annotations

import math
import re
import warnings
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from ruamel.yaml import YAML

import vbgen
from vbgen.study.results import Results

ROOT = Path(__file__).resolve().parents[2]
SM = ROOT / "examples" / "sprung_mass_beam"


@pytest.fixture(scope="module")
def run():
    sc = YAML(typ="safe").load((SM / "scenario.yaml").read_text())
    sc["end"] = {"time": 0.05}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return vbgen.simulate(sc, base_dir=SM, progress=False)


def test_to_dataframe_is_the_variable_row_by_row(run):
    ds = run.dataset
    for var in ("bridge_displacement", "vehicle_acceleration", "contact_force"):
        da = ds[var]
        df = run.to_dataframe(var)
        assert len(df) == math.prod(da.shape) == math.prod(ds.sizes[d] for d in da.dims)
        assert list(df.columns[:len(da.dims)]) == list(da.dims)
        assert {"value", "unit"} <= set(df.columns)
        assert set(df["unit"]) == {da.attrs["units"]}
        np.testing.assert_array_equal(df["value"].to_numpy(), da.values.ravel())
        for _, row in df.sample(n=min(20, len(df)), random_state=1).iterrows():
            where = {d: row[d] for d in da.dims}
            assert float(da.sel(where)) == row["value"] or (np.isnan(row["value"])
                                                            and np.isnan(float(da.sel(where))))
    # the companion coordinates come along
    assert "vehicle_dof_kind" in run.to_dataframe("vehicle_displacement").columns


def test_to_dataframe_refuses_the_product_of_every_dimension(run):
    with pytest.raises(ValueError) as exc:
        run.to_dataframe()
    text = str(exc.value)
    for var in run.dataset.data_vars:
        assert str(var) in text
    rows = math.prod(int(n) for n in run.dataset.sizes.values())
    assert f"{rows:,}" in text
    with pytest.raises(ValueError, match="no data variable 'bridge_displacment'"):
        run.to_dataframe("bridge_displacment")
    one = Results(run.dataset[["contact_force"]], run.summary)
    assert len(one.to_dataframe()) == run.dataset["contact_force"].size


def test_to_dataframe_takes_each_rows_unit_when_columns_differ():
    ds = xr.Dataset({"force": (("time", "force_output"), [[1.0, 2.0], [3.0, 4.0]])},
                    coords={"time": [0.0, 0.1], "force_output": ["a.N", "a.My"],
                            "force_output_unit": ("force_output", ["N", "N m"])})
    df = Results(ds, {}).to_dataframe("force")
    assert list(df["unit"]) == ["N", "N m", "N", "N m"]
    assert list(df["value"]) == [1.0, 2.0, 3.0, 4.0]


def test_results_reprs_list_the_variables_and_escape_html(run):
    text = repr(run)
    assert text.startswith("Results(complete")
    for var, da in run.dataset.data_vars.items():
        assert f"{var} (" in text and f"[{da.attrs['units']}]" in text
    page = run._repr_html_()
    assert page.startswith("<div>") and page.endswith("</div>")
    assert page.count("<tr>") == 1 + len(run.dataset.data_vars)
    assert run.summary["scenario"] == "<scenario>"      # a scenario given as a dict
    assert "&lt;scenario&gt;" in page and "<scenario>" not in page


def test_bridge_model_repr():
    from vbgen.bridge.build import load_bridge

    b = load_bridge(SM / "bridge.yaml")
    text = repr(b)
    assert "BridgeModel('yang_yau_beam', 2D" in text
    assert "21 nodes" in text and "20 elements" in text and "60 free DOFs" in text
    page = b._repr_html_()
    assert "20 (20 beam)" in page and page.count("<tr>") == 7


def test_compiled_vehicle_repr():
    from vbgen.vehicle.compiler import compile_file

    spec = YAML(typ="safe").load((ROOT / "vehicles" / "sprung_mass.yaml").read_text())
    k, m = float(spec["parameters"]["kv"]), float(spec["parameters"]["Mv"])
    f = math.sqrt(k / m) / (2 * math.pi)
    res = compile_file(ROOT / "vehicles" / "sprung_mass.yaml")
    text = repr(res)
    assert text.startswith("CompileResult(vehicle 'sprung_mass'")
    assert "1 DOFs, 1 contacts, 3 parameters" in text
    got = float(re.search(r"f = ([0-9.eE+-]+) Hz", text).group(1))
    assert got == pytest.approx(f, rel=1e-3)             # printed to 3 significant digits
    page = res._repr_html_()
    assert "mass.z" in page and "wheel (left)" in page and "kv = 1.595e+06" in page
