"""response.nc follows the CF conventions (docs/netcdf.md): UDUNITS units, one unit per
variable (translations and rotations apart), ``long_name`` everywhere, no ``_FillValue`` on
coordinates, the global attributes ``Conventions``, ``title``, ``history`` and ``source``.

References, independent of the code under test:

* the attributes are read back from the written file with h5py (xarray hides ``_FillValue``
  and adds its own on reading);
* the units are parsed by cf_units, a UDUNITS-2 parser (skipped when not installed), and
  compared with the physical dimension each variable must have;
* the rotation variables are compared with the run's raw histories (the rows the time loop
  recorded, caught on their way to the dataset) re-split here by hand from the vehicle
  module's DOF order, and the DOFs the pivots eliminate with the pivot relations written
  from the geometry (θ₁ = (z₁ − z_t − L8·θ_t)/L9, θ₂ = (z₂ − z₁ − L10·θ₁)/L11, as in
  test_body_outputs.py).
"""

from __future__ import annotations

import datetime as dt
import io
import warnings
from pathlib import Path
from types import SimpleNamespace

import h5py
import numpy as np
import pytest
from ruamel.yaml import YAML

import vbgen
from vbgen.study import simulate as sim

ROOT = Path(__file__).resolve().parents[2]
TRUCK = ROOT / "examples" / "truck_3d_beam"
ROTATIONS = ("roll", "pitch", "yaw")


@pytest.fixture(scope="module")
def truck(tmp_path_factory):
    """The shipped truck example (pitch and roll DOFs, an rx bridge output), on the deck for
    0.05 s, written to a folder; with the raw histories the time loop recorded."""
    sc = YAML(typ="safe").load((TRUCK / "scenario.yaml").read_text())
    sc["end"] = {"time": 0.05}
    sc["vehicles"][0]["start"] = 70.0      # on the deck (lane approach 50 m), so it bends and twists
    raw = {}
    original = sim._dataset

    def spy(scn, times, arr, log):
        raw.update({k: np.array(v) for k, v in arr.items() if not k.startswith("_")})
        return original(scn, times, arr, log)

    mp = pytest.MonkeyPatch()
    mp.setattr(sim, "_dataset", spy)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = vbgen.simulate(sc, base_dir=TRUCK, progress=False)
    finally:
        mp.undo()
    out = tmp_path_factory.mktemp("truck") / "run"
    res.write(out)
    return SimpleNamespace(res=res, raw=raw, path=out / "response.nc", scenario=sc)


def _variables(path):
    """{name: attrs} of every NetCDF variable of the file (dimension-only scales left out)."""
    out = {}
    with h5py.File(path, "r") as f:
        for name, obj in f.items():
            if not isinstance(obj, h5py.Dataset):
                continue
            attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in obj.attrs.items()}
            if str(attrs.get("NAME", "")).startswith("This is a netCDF dimension but not"):
                continue
            out[name] = attrs
    return out


def test_every_variable_has_a_long_name(truck):
    variables = _variables(truck.path)
    assert {"time", "vehicle_rotation", "bridge_rotation", "vehicle_dof_kind"} <= set(variables)
    missing = [n for n, a in variables.items() if not str(a.get("long_name", "")).strip()]
    assert not missing, missing


def test_units_parse_as_udunits_and_have_the_right_dimension(truck):
    cf_units = pytest.importorskip("cf_units")
    variables = _variables(truck.path)
    for name, attrs in variables.items():
        if "units" in attrs:
            cf_units.Unit(str(attrs["units"]))         # raises on "m or rad", "m/s² or rad/s²"
    expect = {"time": "s", "bridge_displacement": "m", "bridge_velocity": "m/s",
              "bridge_acceleration": "m/s^2", "bridge_rotation": "radian",
              "bridge_angular_velocity": "radian/s", "bridge_angular_acceleration": "radian/s^2",
              "bridge_static_rotation": "radian", "vehicle_displacement": "m",
              "vehicle_velocity": "m/s", "vehicle_acceleration": "m/s^2",
              "vehicle_rotation": "radian", "vehicle_angular_velocity": "radian/s",
              "vehicle_angular_acceleration": "radian/s^2", "contact_force": "kg m s^-2",
              "point_acceleration": "m/s^2", "body_cg": "m"}
    for name, ref in expect.items():
        got = cf_units.Unit(str(variables[name]["units"]))
        assert got == cf_units.Unit(ref), (name, str(got), ref)


def test_no_fill_value_on_coordinates(truck):
    import xarray as xr

    with xr.open_dataset(truck.path, engine="h5netcdf") as ds:
        coords = [str(c) for c in ds.coords]
        data = [str(v) for v in ds.data_vars]
    variables = _variables(truck.path)
    assert "time" in coords and variables["time"]["units"] == "s"
    on_coords = [c for c in coords if "_FillValue" in variables[c]]
    assert not on_coords, on_coords
    # the float histories keep theirs (NaN: not recorded), so the check can see one
    assert "_FillValue" in variables[data[0]]


def test_global_attributes(truck):
    with h5py.File(truck.path, "r") as f:
        attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}
    assert attrs["Conventions"] == "CF-1.10"
    assert attrs["source"] == f"vbgen {vbgen.__version__}"
    assert truck.scenario["description"] in attrs["title"]
    stamp, writer = str(attrs["history"]).split(" ", 1)
    when = dt.datetime.fromisoformat(stamp.replace("Z", "+00:00"))
    assert abs((dt.datetime.now(dt.timezone.utc) - when).total_seconds()) < 24 * 3600
    assert writer.startswith("vbgen.simulate")
    # the run's own attributes are kept; vbgen's sign note no longer takes CF's name
    assert attrs["complete"] == 1 and attrs["solver"] == "fast"
    assert "conventions" not in attrs and "docs/conventions.md" in attrs["sign_conventions"]


def test_rotations_are_in_the_rotation_variables_with_the_raw_values(truck):
    import vbgen_generated.tractor_trailer as tt
    import xarray as xr

    p = dict(zip(tt.PARAM_NAMES, (float(v) for v in tt.PARAM_DEFAULTS)))
    names = list(tt.DOF_NAMES)
    raw = truck.raw
    with xr.open_dataset(truck.path, engine="h5netcdf") as ds:
        tr = [str(v) for v in ds["vehicle_dof"].values]
        rot = [str(v) for v in ds["vehicle_rotation_dof"].values]
        assert not [d for d in tr if d.split(".")[-1] in ROTATIONS]
        indep = [f"truck1/{d}" for d in names if d.split(".")[-1] in ROTATIONS]
        assert set(rot) == set(indep) | {"truck1/trailer1.pitch", "truck1/trailer2.pitch"}
        assert list(ds["vehicle_rotation_dof_unit"].values) == ["rad"] * len(rot)
        # the translations: every one of the module's, unchanged
        assert tr == [f"truck1/{d}" for d in names if d.split(".")[-1] not in ROTATIONS]
        for label in tr:
            np.testing.assert_array_equal(ds["vehicle_acceleration"].sel(vehicle_dof=label).values,
                                          raw["va"][:, names.index(label.split("/", 1)[1])])
        for var, key in (("vehicle_rotation", "vd"), ("vehicle_angular_velocity", "vv"),
                         ("vehicle_angular_acceleration", "va")):
            for label in indep:
                col = names.index(label.split("/", 1)[1])
                np.testing.assert_array_equal(
                    ds[var].sel(vehicle_rotation_dof=label).values, raw[key][:, col])
            q = {d: raw[key][:, names.index(d)] for d in ("tractor.z", "tractor.pitch",
                                                           "trailer1.z", "trailer2.z")}
            th1 = (q["trailer1.z"] - q["tractor.z"] - p["L8"] * q["tractor.pitch"]) / p["L9"]
            th2 = (q["trailer2.z"] - q["trailer1.z"] - p["L10"] * th1) / p["L11"]
            for label, ref in (("truck1/trailer1.pitch", th1), ("truck1/trailer2.pitch", th2)):
                got = ds[var].sel(vehicle_rotation_dof=label).values
                assert np.max(np.abs(ref)) > 0
                np.testing.assert_allclose(got, ref, rtol=0, atol=1e-10 * np.max(np.abs(ref)))


def test_bridge_rotation_outputs_are_apart_with_the_raw_values(truck):
    import xarray as xr

    order = [o["name"] for o in truck.scenario["outputs"]["bridge"]]   # the recorded columns
    raw = truck.raw
    with xr.open_dataset(truck.path, engine="h5netcdf") as ds:
        assert list(ds["bridge_output"].values) == ["midspan", "midspan_lane1"]
        assert list(ds["bridge_rotation_output"].values) == ["midspan_rx"]
        j = order.index("midspan_rx")
        for var, key in (("bridge_rotation", "bd"), ("bridge_angular_velocity", "bv"),
                         ("bridge_angular_acceleration", "ba"), ("bridge_static_rotation", "bs")):
            assert ds[var].attrs["units"].startswith("rad")
            np.testing.assert_array_equal(ds[var].sel(bridge_rotation_output="midspan_rx").values,
                                          raw[key][:, j])
        for name in ("midspan", "midspan_lane1"):
            np.testing.assert_array_equal(ds["bridge_displacement"].sel(bridge_output=name).values,
                                          raw["bd"][:, order.index(name)])
        assert np.max(np.abs(raw["bd"][:, j])) > 0


def test_udunits_spellings_mean_what_vbgen_means():
    """Every readable unit vbgen maps (study/netcdf.py) is the same unit in cf_units as its
    UDUNITS spelling."""
    cf_units = pytest.importorskip("cf_units")
    from vbgen.study.netcdf import udunits

    for readable, parsed_as in (("m/s", "m/s"), ("m/s²", "m/s^2"), ("rad/s²", "radian/s^2"),
                                ("N·m", "kg m^2 s^-2"), ("1/m", "m^-1"), ("N", "newton")):
        assert cf_units.Unit(udunits(readable)) == cf_units.Unit(parsed_as), readable


def test_case_study_dataset_keeps_rotations_apart():
    """The case study's own response.nc: section rotations and rx over rotation_output (rad),
    the vehicle's pitch over vehicle_rotation_dof, every variable with a long_name and no
    _FillValue on coordinates (read with h5py)."""
    from vbgen.study import casestudy as cs

    t = np.linspace(0.0, 0.1, 5)
    names = ["A.uz", "A.uz_south", "A.section_rotation", "A.rx"]
    rng = np.random.default_rng(3)
    d, a, s = (rng.normal(size=(5, 4)) for _ in range(3))
    vd, va = rng.normal(size=(5, 2)), rng.normal(size=(5, 2))
    h = cs._Histories(t, names, d, a, s, ["tr/tractor.z", "tr/tractor.pitch"], vd, va,
                      ["tr/c1"], rng.normal(size=(5, 1)))
    ds = cs._case_dataset(h, SimpleNamespace(contact_forces=True))
    assert list(ds["output"].values) == ["A.uz", "A.uz_south"]
    assert list(ds["rotation_output"].values) == ["A.section_rotation", "A.rx"]
    np.testing.assert_array_equal(ds["static_rotation"].values, s[:, 2:])
    np.testing.assert_array_equal(ds["bridge_angular_acceleration"].values, a[:, 2:])
    np.testing.assert_array_equal(ds["bridge_displacement"].values, d[:, :2])
    np.testing.assert_array_equal(ds["vehicle_rotation"].values, vd[:, 1:])
    np.testing.assert_array_equal(ds["vehicle_acceleration"].values, va[:, :1])
    assert ds["bridge_rotation"].attrs["units"] == "rad"
    assert ds["bridge_angular_acceleration"].attrs["units"] == "rad s-2"
    assert ds.attrs["Conventions"] == "CF-1.10"
    with h5py.File(io.BytesIO(bytes(ds.to_netcdf(engine="h5netcdf"))), "r") as f:
        for name in ("time", "output", "rotation_output", "vehicle_dof", "contact"):
            assert "_FillValue" not in f[name].attrs, name
        for name, obj in f.items():
            assert "long_name" in obj.attrs, name
