"""Views of a run's results for notebooks and pandas: a tidy table of one variable
(:func:`variable_frame`, behind ``Results.to_dataframe``) and the text and HTML reprs of
:class:`~vbgen.study.results.Results` (docs/netcdf.md, "Tables and notebooks").
"""

from __future__ import annotations

import html
import math

__all__ = ["variable_frame", "results_text", "results_html"]


def _product(ds, names) -> int:
    """Rows of the product of the dimensions of the variables ``names``."""
    dims = {d for n in names for d in ds[n].dims}
    return math.prod(int(ds.sizes[d]) for d in dims)


def variable_frame(ds, variable: str | None = None):
    """A tidy ``pandas.DataFrame`` of one data variable of ``ds``: one row per element, with a
    column per dimension (its coordinate labels), the companion coordinates along those
    dimensions (``vehicle_dof_kind``, ``bridge_output_unit``, ...), ``value`` and ``unit``
    (the variable's ``units``, or each row's from a ``<dim>_unit`` coordinate when its columns
    have different units). ``variable`` None takes the only data variable; with several it
    is a ValueError naming them: the product of every dimension of a run (time × outputs ×
    DOFs × contacts × ...) is mostly empty pairs, and can be millions of rows."""
    names = [str(n) for n in ds.data_vars]
    if variable is None:
        if len(names) == 1:
            variable = names[0]
        else:
            raise ValueError(
                f"to_dataframe makes a table of one variable; give variable= one of: "
                f"{', '.join(names)} (all of them together would be the product of every "
                f"dimension, {_product(ds, names):,} rows, mostly of pairs that mean nothing)")
    if variable not in names:
        raise ValueError(f"no data variable {variable!r}; the dataset has: {', '.join(names)}")
    da = ds[variable]
    frame = da.to_dataframe(name="value").reset_index()
    unit_coord = next((f"{d}_unit" for d in da.dims if f"{d}_unit" in da.coords), None)
    if "units" in da.attrs:
        frame["unit"] = str(da.attrs["units"])
    elif unit_coord is not None:
        frame["unit"] = frame[unit_coord].astype(str)
    else:
        frame["unit"] = ""
    return frame


def _status(summary: dict) -> str:
    done = "complete" if summary.get("complete", True) else "INCOMPLETE"
    t_end, steps = summary.get("t_end"), summary.get("steps")
    span = f", {t_end:.4g} s in {steps} steps" if t_end is not None else ""
    how = ", ".join(str(summary[k]) for k in ("solver",) if summary.get(k))
    return f"{done}{span}" + (f", solver {how}" if how else "")


def _variables(ds) -> list[tuple[str, str, str, str]]:
    """(name, dims with sizes, units, long_name) of each data variable."""
    rows = []
    for name, da in ds.data_vars.items():
        dims = " × ".join(f"{d} {ds.sizes[d]}" for d in da.dims)
        per = [f"{d}_unit" for d in da.dims if f"{d}_unit" in da.coords]
        units = str(da.attrs.get("units", f"per {', '.join(per)}" if per else ""))
        rows.append((str(name), dims, units, str(da.attrs.get("long_name", ""))))
    return rows


def results_text(res) -> str:
    """``repr(Results)``: the run's status, scenario and one line per variable."""
    s = res.summary
    lines = [f"Results({_status(s)}; scenario {s.get('scenario', '?')})"]
    if res.dataset is not None:
        lines += [f"  {n} ({dims}) [{u}]" for n, dims, u, _ in _variables(res.dataset)]
    if res.warnings:
        lines.append(f"  {len(res.warnings)} warning(s): Results.warnings")
    if s.get("error"):
        lines.append(f"  stopped: {s['error']}")
    return "\n".join(lines)


def results_html(res) -> str:
    """``Results._repr_html_``: the status, the largest impact factors and a table of the
    variables (name, dimensions, units, description), for a notebook."""
    e = html.escape
    s = res.summary
    parts = [f"<div><b>vbgen Results</b>: {e(_status(s))}; scenario "
             f"<code>{e(str(s.get('scenario', '?')))}</code>"]
    if s.get("error"):
        parts.append(f"<br>stopped: {e(str(s['error']))}")
    impact = {k: v for k, v in (s.get("impact_factors") or {}).items()
              if isinstance(v, float) and math.isfinite(v)}
    if impact:
        parts.append("<br>impact factors: " + ", ".join(
            f"{e(k)} {v:.3f}" for k, v in sorted(impact.items(), key=lambda kv: -kv[1])[:5]))
    if res.warnings:
        parts.append(f"<br>{len(res.warnings)} warning(s) (<code>Results.warnings</code>)")
    if res.dataset is not None:
        rows = "".join(f"<tr><td><code>{e(n)}</code></td><td>{e(d)}</td><td>{e(u)}</td>"
                       f"<td>{e(ln)}</td></tr>" for n, d, u, ln in _variables(res.dataset))
        parts.append("<table><tr><th>variable</th><th>dimensions</th><th>units</th>"
                     f"<th>description</th></tr>{rows}</table>")
    return "".join(parts) + "</div>"
