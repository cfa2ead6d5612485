"""``vbgen.study.netcdf.netcdf4_bytes`` writes the same file as xarray's own
``Dataset.to_netcdf(engine="h5netcdf")``.

The oracle is xarray's public writer itself: on random datasets (float, integer and string
variables, string and float coordinates, attributes of several types, coordinates without a
fill value as vbgen writes them, NaN in data) both must give the same bytes, and the file
must read back to the dataset. A chunked dataset is handed to ``to_netcdf``.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
import xarray as xr
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from vbgen.study.netcdf import netcdf4_bytes

NAMES = st.from_regex(r"[a-z][a-z0-9_]{0,8}", fullmatch=True)
LABELS = st.text(alphabet="abcxyz/._-0123456789", min_size=1, max_size=12)
ATTR_VALUES = st.one_of(st.integers(-2**31, 2**31 - 1), st.floats(allow_nan=False, width=64),
                        st.text(alphabet="abc xyz-/éø", max_size=20))


@st.composite
def datasets(draw):
    """A dataset over (time, item): a float time coordinate, string item labels, a few 2-D
    and 1-D variables of float / integer / string values, and global and variable attrs."""
    n_time = draw(st.integers(1, 30))
    labels = draw(st.lists(LABELS, min_size=1, max_size=6, unique=True))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    coords = {"time": ("time", np.cumsum(rng.random(n_time)), {"units": "s"}),
              "item": ("item", np.array(labels, dtype=object))}
    data_vars = {}
    for name in draw(st.lists(NAMES, min_size=1, max_size=4, unique=True)):
        if name in coords:
            continue
        kind = draw(st.sampled_from(["float2d", "float1d", "int1d", "str1d"]))
        attrs = draw(st.dictionaries(NAMES, ATTR_VALUES, max_size=3))
        if kind == "float2d":
            values = rng.standard_normal((n_time, len(labels))) * 10.0 ** rng.integers(-8, 8)
            if draw(st.booleans()):
                values[rng.integers(0, n_time), 0] = np.nan
            data_vars[name] = (("time", "item"), values, attrs)
        elif kind == "float1d":
            data_vars[name] = ("time", rng.standard_normal(n_time), attrs)
        elif kind == "int1d":
            data_vars[name] = ("item", rng.integers(-1000, 1000, len(labels)), attrs)
        else:
            data_vars[name] = ("item", np.array([s[::-1] for s in labels], dtype=object), attrs)
    ds = xr.Dataset(data_vars, coords=coords,
                    attrs=draw(st.dictionaries(NAMES, ATTR_VALUES, max_size=4)))
    if draw(st.booleans()):     # as vbgen.study.netcdf.cf_variables writes coordinates
        for name in ds.coords:
            ds.variables[name].encoding["_FillValue"] = None
    unlimited = draw(st.sampled_from([None, "time", ["time"], ("time", "item")]))
    if unlimited is not None:   # as a dataset read back from a file with unlimited dims has
        ds.encoding["unlimited_dims"] = unlimited
    if draw(st.integers(0, 9)) == 0:    # attributes to_netcdf refuses
        ds.attrs[draw(st.sampled_from(["", "bad"]))] = draw(st.sampled_from([{"a": 1}, None,
                                                                              "ok"]))
    return ds


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(datasets())
def test_same_bytes_as_xarrays_writer(ds):
    try:
        want = bytes(ds.to_netcdf(engine="h5netcdf"))
    except (TypeError, ValueError) as refused:    # then refused the same way, same message
        with pytest.raises(type(refused)) as err:
            netcdf4_bytes(ds)
        assert str(err.value) == str(refused)
        return
    written = netcdf4_bytes(ds)
    assert written == want
    back = xr.load_dataset(written, engine="h5netcdf")
    xr.testing.assert_identical(back, xr.load_dataset(ds.to_netcdf(engine="h5netcdf"),
                                                      engine="h5netcdf"))
    np.testing.assert_array_equal(back["time"].values, ds["time"].values)


def test_a_chunked_dataset_goes_through_to_netcdf():
    ds = xr.Dataset({"a": (("time",), np.arange(10.0))}).chunk({"time": 5})
    assert netcdf4_bytes(ds) == bytes(ds.to_netcdf(engine="h5netcdf"))


def test_writing_does_not_import_dask_distributed():
    """The point of the function: a fresh process that writes a dataset has not imported
    dask.distributed (to_netcdf imports it to choose its lock when dask is installed)."""
    code = ("import sys, numpy as np, xarray as xr\n"
            "from vbgen.study.netcdf import netcdf4_bytes\n"
            "ds = xr.Dataset({'a': ('t', np.arange(3.0))})\n"
            "netcdf4_bytes(ds)\n"
            "print('distributed' in sys.modules)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"
