"""The layout of vbgen's NetCDF results: CF-1.10 attributes, UDUNITS units, and reading back
the DOF histories that are split into translations and rotations (docs/netcdf.md).

Writing side: :func:`cf_finish` gives a dataset the global attributes ``Conventions``,
``title``, ``history`` and ``source``, a ``long_name`` on every variable, units in UDUNITS
form, and no ``_FillValue`` on its coordinates. Reading side: a vehicle DOF or bridge output
lives in the translational variable (``vehicle_displacement`` over ``vehicle_dof``, unit m) or
in the rotational one (``vehicle_rotation`` over ``vehicle_rotation_dof``, unit rad);
:func:`dof_history` and :func:`dof_table` find it in either.
"""

from __future__ import annotations

import datetime as _dt
import io
import threading

import numpy as np

__all__ = ["CONVENTIONS", "ROTATION_DOFS", "RATE_UNITS", "VEHICLE_VARIABLES", "BRIDGE_VARIABLES",
           "udunits", "column_units", "is_rotation_dof", "cf_finish", "cf_variables",
           "dof_history", "dof_table", "netcdf4_bytes"]

CONVENTIONS = "CF-1.10"

#: The last part of a vehicle DOF name that makes it a rotation (rad).
ROTATION_DOFS = frozenset({"roll", "pitch", "yaw"})

#: Base unit → (displacement, velocity, acceleration) units in UDUNITS form.
RATE_UNITS = {"m": ("m", "m s-1", "m s-2"), "rad": ("rad", "rad s-1", "rad s-2")}

#: vbgen's readable unit strings (summary.json, scenario files) → UDUNITS form.
_UDUNITS = {"m/s": "m s-1", "m/s²": "m s-2", "m/s^2": "m s-2", "rad/s": "rad s-1",
            "rad/s²": "rad s-2", "rad/s^2": "rad s-2", "N·m": "N m", "N*m": "N m", "Nm": "N m",
            "1/m": "m-1", "m²": "m2", "m³": "m3", "kg·m²": "kg m2", "": "1"}

#: Quantity → (translational variable, rotational variable) over (vehicle_dof,
#: vehicle_rotation_dof).
VEHICLE_VARIABLES = {"displacement": ("vehicle_displacement", "vehicle_rotation"),
                     "velocity": ("vehicle_velocity", "vehicle_angular_velocity"),
                     "acceleration": ("vehicle_acceleration", "vehicle_angular_acceleration")}
#: Quantity → (translational, rotational) variables over (bridge_output, bridge_rotation_output).
BRIDGE_VARIABLES = {"displacement": ("bridge_displacement", "bridge_rotation"),
                    "velocity": ("bridge_velocity", "bridge_angular_velocity"),
                    "acceleration": ("bridge_acceleration", "bridge_angular_acceleration"),
                    "static": ("bridge_static_displacement", "bridge_static_rotation")}

#: long_name of the variables a run writes that do not set their own.
_LONG_NAMES = {
    "time": "time",
    "bridge_output": "bridge output (translation)",
    "bridge_output_unit": "unit of the bridge output",
    "bridge_output_location": "where the bridge output is",
    "bridge_rotation_output": "bridge output (rotation)",
    "bridge_rotation_output_unit": "unit of the rotational bridge output",
    "bridge_rotation_output_location": "where the rotational bridge output is",
    "vehicle_dof": "vehicle translational degree of freedom, <vehicle>/<DOF>",
    "vehicle_dof_unit": "unit of the vehicle degree of freedom",
    "vehicle_dof_kind": "independent or eliminated by a constraint (constrained)",
    "vehicle_rotation_dof": "vehicle rotational degree of freedom, <vehicle>/<DOF>",
    "vehicle_rotation_dof_unit": "unit of the vehicle rotational degree of freedom",
    "vehicle_rotation_dof_kind": "independent or eliminated by a constraint (constrained)",
    "contact": "tyre contact, <vehicle>/<contact>",
    "body_point": "body point of a vehicle",
    "body": "vehicle body, <vehicle>/<body>",
    "xyz": "axis of the vehicle frame",
    "output": "section point output (translation)",
    "rotation_output": "section point output (rotation)",
    "comfort_point": "ride comfort point (outputs.comfort)",
    "comfort_axis": "axis of the comfort point's acceleration",
    "comfort_weighting": "ISO 2631-1 frequency weighting of the axis",
    "comfort_vehicle": "vehicle of the comfort point",
    "comfort_body": "body of the comfort point",
    "force_output": "force output",
    "force_output_unit": "unit of the force output",
    "force_output_kind": "kind of the force output",
    "force_output_location": "where the force output is",
    "bridge_displacement": "bridge displacement",
    "bridge_velocity": "bridge velocity",
    "bridge_acceleration": "bridge acceleration",
    "bridge_rotation": "bridge rotation",
    "bridge_angular_velocity": "bridge angular velocity",
    "bridge_angular_acceleration": "bridge angular acceleration",
    "bridge_static_displacement": "static companion run: bridge displacement",
    "bridge_static_rotation": "static companion run: bridge rotation",
    "static_displacement": "static companion run: bridge displacement",
    "static_rotation": "static companion run: bridge rotation",
    "vehicle_displacement": "vehicle displacement (translational DOFs)",
    "vehicle_velocity": "vehicle velocity (translational DOFs)",
    "vehicle_acceleration": "vehicle acceleration (translational DOFs)",
    "vehicle_rotation": "vehicle rotation (roll, pitch, yaw DOFs)",
    "vehicle_angular_velocity": "vehicle angular velocity (roll, pitch, yaw DOFs)",
    "vehicle_angular_acceleration": "vehicle angular acceleration (roll, pitch, yaw DOFs)",
    "point_displacement": "displacement of the body point along its axis",
    "point_acceleration": "acceleration of the body point along its axis",
}


def udunits(unit: str) -> str:
    """``unit`` in UDUNITS form ("m/s²" → "m s-2", "N·m" → "N m"); a string already in that
    form, or one not known here, is returned as it is."""
    return _UDUNITS.get(str(unit), str(unit))


def column_units(units, coord: str) -> dict:
    """The unit attributes of a variable whose columns have the units ``units``: ``{"units":
    u}`` in UDUNITS form when they all have the unit u; for columns of several units (N and
    N m) no ``units`` (CF has no per-column unit, and a made-up string would not parse) but a
    ``comment`` naming the coordinate ``coord`` that holds each column's."""
    units = {udunits(u) for u in units}
    if len(units) == 1:
        return {"units": next(iter(units))}
    return {"comment": f"columns of different units: each column's unit is in {coord}"}


def is_rotation_dof(label: str) -> bool:
    """True for a rotational vehicle DOF ("truck1/tractor.pitch"): its last part is roll, pitch
    or yaw."""
    return str(label).split(".")[-1] in ROTATION_DOFS


def cf_finish(ds, *, title: str, writer: str):
    """Make ``ds`` (changed in place and returned) a CF-1.10 dataset: global ``Conventions``,
    ``title``, ``history`` (UTC time and ``writer``, the function or command that made it,
    before any earlier history) and ``source`` (vbgen's version); vbgen's own sign-convention
    note moves from ``conventions`` (CF's name, case aside) to ``sign_conventions``; every
    variable gets a ``long_name`` (its own, or a default) and its units in UDUNITS form; and
    coordinates are written without ``_FillValue`` (xarray puts NaN on float ones otherwise:
    CF does not allow missing values in coordinates)."""
    from .. import __version__

    if "conventions" in ds.attrs:
        ds.attrs["sign_conventions"] = ds.attrs.pop("conventions")
    stamp = _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    earlier = ds.attrs.get("history")
    ds.attrs.update({"Conventions": CONVENTIONS, "title": title,
                     "history": f"{stamp} {writer}" + (f"\n{earlier}" if earlier else ""),
                     "source": f"vbgen {__version__}"})
    return cf_variables(ds)


def cf_variables(ds):
    """The per-variable part of :func:`cf_finish` (``ds`` changed in place and returned):
    a ``long_name`` on every variable, units in UDUNITS form, no ``_FillValue`` on the
    coordinates. For coordinates added after :func:`cf_finish` (a sweep's ``run``)."""
    for name, var in ds.variables.items():
        if "units" in var.attrs:
            var.attrs["units"] = udunits(var.attrs["units"])
        if not var.attrs.get("long_name"):
            var.attrs["long_name"] = _LONG_NAMES.get(str(name), str(name).replace("_", " "))
    for name in ds.coords:
        ds.variables[name].encoding["_FillValue"] = None
    return ds


def netcdf4_bytes(ds) -> bytes:
    """The NetCDF4 file of ``ds`` as bytes: the same bytes as ``ds.to_netcdf(engine="h5netcdf")``
    (tests/study/test_netcdf_bytes.py compares them on random datasets), without its question
    to dask.

    ``to_netcdf`` asks dask which scheduler is running, to choose its file lock, and that
    imports ``dask.distributed``: 0.4–0.7 s in a process that has not imported it yet (every
    ``vbgen simulate``), for an in-memory dataset that no scheduler writes. Here the dataset
    goes into xarray's h5netcdf store through ``Dataset.dump_to_store`` with a local lock,
    which is what ``to_netcdf`` does after choosing, after the same checks of names and
    attributes and with the same unlimited dimensions. A dataset held in dask chunks, or an
    xarray without those checks where this looks for them, is left to ``to_netcdf``.
    """
    try:     # to_netcdf's own checks, so that what it refuses is refused with its message
        from xarray.backends.writers import _validate_attrs, _validate_dataset_names
    except ImportError:
        return bytes(ds.to_netcdf(engine="h5netcdf"))
    if any(var.chunks is not None for var in ds.variables.values()):
        return bytes(ds.to_netcdf(engine="h5netcdf"))
    from xarray.backends import H5NetCDFStore

    _validate_dataset_names(ds)
    _validate_attrs(ds, "h5netcdf")
    unlimited = ds.encoding.get("unlimited_dims")       # as to_netcdf reads them
    if unlimited is not None:
        # a set, as to_netcdf makes it (the order it is read in changes the file's layout)
        unlimited = {unlimited} if isinstance(unlimited, str) else set(unlimited)
        if unlimited - set(ds.dims):            # to_netcdf's error for a stale encoding
            return bytes(ds.to_netcdf(engine="h5netcdf"))
    buffer = io.BytesIO()
    store = H5NetCDFStore.open(buffer, mode="w", lock=threading.Lock())
    try:
        ds.dump_to_store(store, unlimited_dims=unlimited)
    finally:
        store.close()
    return buffer.getvalue()


def dof_history(ds, quantity: str, label: str, *, bridge: bool = False) -> np.ndarray:
    """The history (over time) of one vehicle DOF ("truck1/tractor.pitch") or, with ``bridge``,
    one bridge output, from whichever of its translational and rotational variables holds it;
    ``quantity``: displacement, velocity, acceleration (or static, bridge only). KeyError if
    neither has it."""
    table = BRIDGE_VARIABLES if bridge else VEHICLE_VARIABLES
    for var in table[quantity]:
        if var in ds:
            da = ds[var]
            dim = next(d for d in da.dims if d != "time")
            if label in [str(v) for v in da[dim].values]:
                return np.asarray(da.transpose("time", dim).sel({dim: label}).values)
    raise KeyError(f"no {'bridge output' if bridge else 'vehicle DOF'} {label!r} in "
                   f"{' or '.join(table[quantity])}")


def dof_table(ds, quantity: str, *, bridge: bool = False,
              names: tuple[str, str] | None = None) -> tuple[list[str], np.ndarray]:
    """(labels, (time, label) array): every vehicle DOF (or bridge output, with ``bridge``) of
    ``quantity``, the translational ones then the rotational ones. ``names`` replaces the pair
    of variable names (the case study's ``static_displacement``, ``static_rotation``)."""
    pair = names or (BRIDGE_VARIABLES if bridge else VEHICLE_VARIABLES)[quantity]
    labels, cols = [], []
    for var in pair:
        if var not in ds:
            continue
        da = ds[var]
        dim = next(d for d in da.dims if d != "time")
        labels += [str(v) for v in da[dim].values]
        cols.append(np.asarray(da.transpose("time", dim).values, dtype=float))
    n = ds.sizes.get("time", 0)
    return labels, (np.hstack(cols) if cols else np.zeros((n, 0)))
