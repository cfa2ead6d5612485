"""Results of a run: summary (maxima with units, impact factors), NetCDF dataset, PNG plots.

:class:`Results` holds the time histories as an ``xarray.Dataset`` with labelled coordinates
(variable names in docs/architecture.md and docs/scenario-format.md) and the JSON-able summary;
:meth:`Results.write` writes ``summary.json``, ``response.nc`` (engine h5netcdf) and PNG plots
(:mod:`vbgen.study.plots`) as one folder, whole or not at all (:mod:`vbgen.outdir`).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..atomic import write_atomic
from .plots import write_plots  # Results.write calls it here (tests patch this name)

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
    #: Further files of the run folder, name → text (a traffic run's ``traffic.csv``, its
    #: realised stream, and ``rainflow.csv``: docs/traffic.md)
    files: dict = field(default_factory=dict)

    @property
    def complete(self) -> bool:
        """False if the run stopped early (NaN/Inf); the histories up to then are kept."""
        return bool(self.summary.get("complete", True))

    @property
    def interrupted(self) -> bool:
        """True if the run was stopped by Ctrl-C or SIGTERM (incomplete, the histories kept)."""
        return was_interrupted(self.summary)

    def to_dataframe(self, variable: str | None = None):
        """A tidy ``pandas.DataFrame`` of one variable of the dataset: a column per dimension,
        its companion coordinates, ``value`` and ``unit``; one row per element (docs/netcdf.md).
        ``variable`` may be left out only when the dataset has one; otherwise a ValueError
        names them (the product of every dimension is not built)."""
        from .views import variable_frame

        return variable_frame(self.dataset, variable)

    def __repr__(self) -> str:
        from .views import results_text

        return results_text(self)

    def _repr_html_(self) -> str:
        from .views import results_html

        return results_html(self)

    def write(self, outdir, *, overwrite: bool = False, option: str = "outdir",
              plots: bool = True) -> list[Path]:
        """Write summary.json, response.nc and PNG plots (none with ``plots=False``) as the
        folder ``outdir``; returns the paths.

        The files go to a new folder beside ``outdir`` that then takes its place
        (:func:`vbgen.outdir.write_run`), so the folder holds this run only, and an error or
        an interrupt while writing leaves it as it was. A folder with an earlier run is
        replaced only with ``overwrite``; a non-empty folder vbgen did not write, never
        (InputError naming ``option``).
        """
        from ..outdir import write_run

        return write_run(outdir, "simulate", lambda out: self._write_into(out, plots),
                         source=self.summary.get("scenario"), overwrite=overwrite,
                         option=option)

    def _write_into(self, out: Path, plots: bool = True) -> list[Path]:
        """Write the files into the (new, empty) folder ``out``: summary.json, response.nc,
        the plots (if ``plots``), and the copies of the inputs with their manifest
        (``inputs/``, which ``vbgen rerun`` runs again: docs/provenance.md)."""
        from .netcdf import netcdf4_bytes
        from .provenance import ATTR, copy_inputs, set_attrs

        paths = [out / "summary.json", out / "response.nc"]
        prov = self.summary.get("provenance")
        # first: an input that changed since the run was read is refused before anything
        copy_inputs(prov, out)
        write_atomic(paths[0], json.dumps(_jsonable(self.summary), indent=2) + "\n")
        ds = self.dataset
        if prov and ATTR not in ds.attrs:   # a summary given its provenance after the run
            ds = ds.copy()
            set_attrs(ds, prov)
        write_atomic(paths[1], netcdf4_bytes(ds))
        if plots:
            paths.extend(write_plots(self.dataset, out))
        for name, text in self.files.items():
            write_atomic(out / name, text)
            paths.append(out / name)
        return paths        # the copies of the inputs are listed in inputs/manifest.json


def was_interrupted(summary: dict) -> bool:
    """True if a run's summary says it was interrupted (Ctrl-C or SIGTERM in the time loop):
    ``complete`` false and an ``error`` that starts with "interrupted"."""
    return (summary.get("complete") is False
            and str(summary.get("error") or "").lower().startswith("interrupted"))


def _jsonable(x):
    """summary.json's values (NaN/Inf → null): :func:`vbgen.study.jsonable.plain_json`."""
    from .jsonable import plain_json
    return plain_json(x)
