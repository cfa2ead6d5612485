"""Results of a run: summary (maxima with units, impact factors), NetCDF dataset, PNG plots.

:class:`Results` holds the time histories as an ``xarray.Dataset`` with labelled coordinates
(variable names in docs/architecture.md and docs/scenario-format.md) and the JSON-able summary;
:meth:`Results.write` writes ``summary.json``, ``response.nc`` (engine h5netcdf) and PNG plots
(matplotlib, Agg backend) as one folder, whole or not at all (:mod:`vbgen.outdir`).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..atomic import write_atomic

UNITS = {"m": ("m", "m/s", "m/s²"), "rad": ("rad", "rad/s", "rad/s²")}


def impact_factor(dynamic: np.ndarray, static: np.ndarray) -> float:
    """Eq. (37): I = (R_d − R_s)/R_s with R the maximum absolute response (NaN if R_s = 0)."""
    rd, rs = float(np.max(np.abs(dynamic))), float(np.max(np.abs(static)))
    return (rd - rs) / rs if rs > 0 else math.nan


@dataclass
class Results:
    """A run's histories (``dataset``) and its ``summary`` (docs/architecture.md)."""

    dataset: Any
    summary: dict
    warnings: list = field(default_factory=list)

    @property
    def complete(self) -> bool:
        """False if the run stopped early (NaN/Inf); the histories up to then are kept."""
        return bool(self.summary.get("complete", True))

    @property
    def interrupted(self) -> bool:
        """True if the run was stopped by Ctrl-C or SIGTERM (incomplete, the histories kept)."""
        return was_interrupted(self.summary)

    def write(self, outdir, *, overwrite: bool = False, option: str = "outdir") -> list[Path]:
        """Write summary.json, response.nc and PNG plots as the folder ``outdir``; returns the
        paths.

        The files go to a new folder beside ``outdir`` that then takes its place
        (:func:`vbgen.outdir.write_run`), so the folder holds this run only, and an error or
        an interrupt while writing leaves it as it was. A folder with an earlier run is
        replaced only with ``overwrite``; a non-empty folder vbgen did not write, never
        (InputError naming ``option``).
        """
        from ..outdir import write_run

        return write_run(outdir, "simulate", self._write_into,
                         source=self.summary.get("scenario"), overwrite=overwrite,
                         option=option)

    def _write_into(self, out: Path) -> list[Path]:
        """Write the files into the (new, empty) folder ``out``."""
        paths = [out / "summary.json", out / "response.nc"]
        write_atomic(paths[0], json.dumps(_jsonable(self.summary), indent=2) + "\n")
        data = self.dataset.to_netcdf(engine="h5netcdf")
        write_atomic(paths[1], bytes(data))
        paths.extend(write_plots(self.dataset, out))
        return paths


def was_interrupted(summary: dict) -> bool:
    """True if a run's summary says it was interrupted (Ctrl-C or SIGTERM in the time loop):
    ``complete`` false and an ``error`` that starts with "interrupted"."""
    return (summary.get("complete") is False
            and str(summary.get("error") or "").lower().startswith("interrupted"))


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, (np.floating, float)):
        v = float(x)
        return v if math.isfinite(v) else None
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x


def write_plots(ds, out: Path) -> list[Path]:
    """One PNG per group of histories (bridge displacement/acceleration, contact forces, vehicle
    accelerations, body points)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    groups = [("bridge_displacement", "bridge_output", "bridge displacement"),
              ("bridge_acceleration", "bridge_output", "bridge acceleration"),
              ("contact_force", "contact", "contact force"),
              ("vehicle_acceleration", "vehicle_dof", "vehicle acceleration"),
              ("point_acceleration", "body_point", "body point acceleration")]
    paths = []
    t = np.asarray(ds["time"].values)
    for var, dim, title in groups:
        if var not in ds or ds[var].sizes.get(dim, 0) == 0:
            continue
        da = ds[var]
        labels = [str(v) for v in da[dim].values]
        fig, ax = plt.subplots(figsize=(8, 4.5))
        for i, lab in enumerate(labels[:12]):
            ax.plot(t, da.isel({dim: i}).values, lw=0.8, label=lab)
        if var == "bridge_displacement" and "bridge_static_displacement" in ds:
            st = ds["bridge_static_displacement"]
            for i, lab in enumerate(labels[:12]):
                ax.plot(t, st.isel({dim: i}).values, lw=0.8, ls="--", color="0.4",
                        label="static" if i == 0 else None)
        ax.set_xlabel("time (s)")
        ax.set_ylabel(f"{title} ({da.attrs.get('units', '')})")
        ax.set_title(title + ("" if ds.attrs.get("complete", 1) else " (incomplete run)"))
        ax.grid(True, lw=0.3)
        if len(labels) <= 12:
            ax.legend(fontsize=7, loc="best")
        path = out / f"{var}.png"
        fig.tight_layout()
        import io
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=110)
        plt.close(fig)
        write_atomic(path, buf.getvalue())
        paths.append(path)
    from .force_results import plot_envelopes, plot_forces

    def write(fig, path):
        import io
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=110)
        plt.close(fig)
        write_atomic(path, buf.getvalue())
        return path

    paths += plot_forces(ds, out, write)
    paths += plot_envelopes(ds, out, write)
    return paths
