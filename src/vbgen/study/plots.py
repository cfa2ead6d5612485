"""The PNG plots of a run (``vbgen simulate``): what :func:`figures` draws from response.nc's
dataset, and :func:`write_plots` writes one file per figure.

Every axes holds one unit (translations and rotations on separate axes, each labelled
"quantity (unit)"); every time history has the reference vehicle's position on a second x axis
on top and dashed lines where it enters and leaves the deck; many lines get distinct colours
and dashes and a legend beside the axes; contact forces get one axes per axle with each
contact's static force dashed and lift-off (force < 0) shaded and counted. No pyplot and no
``matplotlib.use`` (:mod:`vbgen.study.plotkit`). docs/plots.md shows what each file holds.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from ..atomic import write_atomic
from .plotkit import (
    legend,
    line_style,
    mark_deck,
    new_figure,
    png_bytes,
    position_axis,
    pretty_unit,
    sci_y,
    stack_layout,
    units_of_columns,
)

__all__ = ["contact_groups", "figures", "lift_off_spans", "write_plots"]

#: File stem → (title, [(variable, its static companion or None), ...]); the translational and
#: rotational variables of one quantity share a figure, on separate axes.
HISTORIES = {
    "bridge_displacement": ("bridge displacement",
                            [("bridge_displacement", "bridge_static_displacement"),
                             ("bridge_rotation", "bridge_static_rotation")]),
    "bridge_acceleration": ("bridge acceleration",
                            [("bridge_acceleration", None),
                             ("bridge_angular_acceleration", None)]),
    "vehicle_acceleration": ("vehicle acceleration",
                             [("vehicle_acceleration", None),
                              ("vehicle_angular_acceleration", None)]),
    "point_acceleration": ("body point acceleration", [("point_acceleration", None)]),
}

_QUANTITY = {"bridge_displacement": "displacement", "bridge_rotation": "rotation",
             "bridge_acceleration": "acceleration",
             "bridge_angular_acceleration": "angular acceleration",
             "vehicle_acceleration": "acceleration",
             "vehicle_angular_acceleration": "angular acceleration",
             "point_acceleration": "acceleration"}


def write_plots(ds, out: Path) -> list[Path]:
    """Write every figure of :func:`figures` as ``<name>.png`` into ``out`` (each file whole or
    not at all); returns the paths."""
    paths = []
    for name, fig in figures(ds).items():
        path = Path(out) / f"{name}.png"
        write_atomic(path, png_bytes(fig))
        paths.append(path)
    return paths


def figures(ds) -> dict:
    """The run's figures by file stem: bridge displacement (static companion dashed) and
    acceleration, contact forces per axle, vehicle and body-point accelerations, then the
    force outputs and envelopes (:mod:`vbgen.study.force_results`). A figure whose variables
    the dataset lacks (or holds with no column) is left out."""
    from .force_results import plot_envelopes, plot_forces

    out = {}
    for name, (title, parts) in HISTORIES.items():
        fig = history_figure(ds, title, parts)
        if fig is not None:
            out[name] = fig
        if name == "bridge_acceleration":   # the order of the files since the first release
            fig = contact_figure(ds)
            if fig is not None:
                out["contact_force"] = fig
    out.update(plot_forces(ds))
    out.update(plot_envelopes(ds))
    return out


def _title_place(ax, axes) -> dict:
    """set_title's placement in a stacked figure (plotkit.stack_layout): right on the axes
    for all but the first, which matplotlib moves clear of its position axis on top."""
    return {} if ax is axes[0] else {"y": 1.0}


def _suffix(ds) -> str:
    return "" if ds.attrs.get("complete", 1) else " (incomplete run)"


def _panels(ds, parts):
    """[(variable, column indices, unit, static variable)]: the columns of each variable
    grouped by unit, in order."""
    panels = []
    for var, static in parts:
        if var not in ds or ds[var].ndim != 2 or "time" not in ds[var].dims:
            continue
        units = units_of_columns(ds, var)
        for unit in dict.fromkeys(units):
            panels.append((var, [j for j, u in enumerate(units) if u == unit], unit,
                           static if static in ds else None))
    return panels


def history_figure(ds, title: str, parts):
    """One figure of time histories: an axes per (variable, unit), every column drawn, the
    static companion thin dashed in the line's colour, the reference vehicle's position on top
    and the deck marked; None if no variable has a column."""
    panels = [p for p in _panels(ds, parts) if p[1]]
    if not panels:
        return None
    t = np.asarray(ds["time"].values, dtype=float)
    nmax = max(len(cols) for _, cols, _, _ in panels)
    fig = new_figure(9.0 if nmax > 6 else 8.0, 1.0 + 3.0 * len(panels), stacked=True)
    axes = fig.subplots(len(panels), 1, sharex=True, squeeze=False)[:, 0]
    for ax, (var, cols, unit, static) in zip(axes, panels):
        da = ds[var]
        dim = next(d for d in da.dims if d != "time")
        values = np.asarray(da.transpose("time", dim).values, dtype=float)
        labels = [str(v) for v in da[dim].values]
        st = (np.asarray(ds[static].transpose("time", dim).values, dtype=float)
              if static is not None and ds[static].dims == da.dims else None)
        for i, j in enumerate(cols):
            style = line_style(i)
            ax.plot(t, values[:, j], lw=0.8, label=labels[j], **style)
            if st is not None:
                ax.plot(t, st[:, j], lw=0.7, color=style["color"], ls=(0, (5, 3)), alpha=0.8)
        quantity = _QUANTITY.get(var, var.replace("_", " "))
        ax.set_ylabel(f"{quantity} ({pretty_unit(unit)})")
        sci_y(ax)
        ax.grid(True, lw=0.3)
        mark_deck(ax, ds, text=ax is axes[0])
        legend(ax, len(cols))
        if st is not None:
            ax.set_title("thin dashed: static companion run", fontsize=8, loc="right",
                         **_title_place(ax, axes))
    axes[-1].set_xlabel("time (s)")
    position_axis(axes[0], ds)
    fig.suptitle(title + _suffix(ds), fontsize=11)
    stack_layout(fig)
    return fig


# -- contact forces -----------------------------------------------------------------------------

_SIDE = re.compile(r"(?:[_.-](?:left|right|l|r)|left|right)$", re.IGNORECASE)


def contact_groups(ds) -> dict[str, list[int]]:
    """Axle → indices of its contacts: by ``contact_axle`` (contacts at one longitudinal
    position of their vehicle), else by the name less a trailing left/right
    ("truck/tyre1_left" and "truck/tyre1_right" → "truck/tyre1")."""
    names = [str(c) for c in ds["contact"].values]
    if "contact_axle" in ds.coords or "contact_axle" in ds:
        keys = [str(a) for a in ds["contact_axle"].values]
    else:
        keys = [_SIDE.sub("", n) or n for n in names]
    groups: dict[str, list[int]] = {}
    for i, k in enumerate(keys):
        groups.setdefault(k, []).append(i)
    return groups


def lift_off_spans(t: np.ndarray, f: np.ndarray) -> list[tuple[float, float]]:
    """The time spans where the force f < 0 (lift-off: the tyre would pull on the road), each
    run of recorded samples widened by half a step on each side (clipped to the run)."""
    neg = np.asarray(f) < 0
    if not neg.any():
        return []
    edges = np.diff(np.concatenate([[0], neg.astype(np.int8), [0]]))
    first, last = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    half = 0.5 * (float(t[1] - t[0]) if len(t) > 1 else 0.0)
    return [(max(float(t[a]) - half, float(t[0])), min(float(t[b]) + half, float(t[-1])))
            for a, b in zip(first, last)]


def contact_figure(ds):
    """contact_force: one axes per axle, its contacts' forces, each contact's static force
    (``contact_static_force``) as a dashed line, lift-off shaded and counted in the title;
    None without contacts."""
    if "contact_force" not in ds or ds["contact_force"].sizes.get("contact", 0) == 0:
        return None
    t = np.asarray(ds["time"].values, dtype=float)
    f = np.asarray(ds["contact_force"].transpose("time", "contact").values, dtype=float)
    names = [str(c) for c in ds["contact"].values]
    static = (np.asarray(ds["contact_static_force"].values, dtype=float)
              if "contact_static_force" in ds else None)
    unit = pretty_unit(ds["contact_force"].attrs.get("units", "N"))
    groups = contact_groups(ds)
    fig = new_figure(8.5, 0.9 + 2.2 * len(groups), stacked=True)
    axes = fig.subplots(len(groups), 1, sharex=True, squeeze=False)[:, 0]
    for ax, (axle, idx) in zip(axes, groups.items()):
        episodes = 0
        for i, c in enumerate(idx):
            style = line_style(i)
            ax.plot(t, f[:, c], lw=0.8, label=names[c].split("/", 1)[-1], **style)
            if static is not None:
                ax.axhline(static[c], color=style["color"], lw=0.8, ls=(0, (5, 3)),
                           gid="static", label=None)
            spans = lift_off_spans(t, f[:, c])
            episodes += len(spans)
            for a, b in spans:
                ax.axvspan(a, b, color="red", alpha=0.2, lw=0, gid="lift_off")
        if episodes:
            ax.axhline(0.0, color="k", lw=0.5)
        ax.set_title(f"{axle}" + (f": lift-off {episodes}×" if episodes else ": no lift-off"),
                     fontsize=8, loc="left", color="red" if episodes else "black",
                     **_title_place(ax, axes))
        ax.set_ylabel(f"contact force ({unit})")
        ax.grid(True, lw=0.3)
        mark_deck(ax, ds, text=ax is axes[0])
        legend(ax, len(idx))
    axes[-1].set_xlabel("time (s)")
    position_axis(axes[0], ds)
    note = "dashed: static force; red: lift-off (force < 0)" if static is not None else \
        "red: lift-off (force < 0)"
    fig.suptitle(f"contact forces per axle, + pressing on the road{_suffix(ds)}\n{note}",
                 fontsize=10)
    stack_layout(fig)
    return fig
