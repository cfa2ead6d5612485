"""The drawing kit every vbgen plot uses: figures without pyplot, readable units, line styles
that stay distinct for many lines, legends that fit, and the vehicle's position on a time axis.

Figures are :class:`matplotlib.figure.Figure` objects drawn on their own Agg canvas, never
through ``matplotlib.pyplot``, and nothing here calls ``matplotlib.use``: a notebook keeps its
backend, and a Dask worker thread can plot while another does (pyplot's figure manager is
global state; a bare Figure is not). docs/plots.md describes the plots.
"""

from __future__ import annotations

import io
import math
import re

import numpy as np

__all__ = [
    "deck_times",
    "legend",
    "line_style",
    "mark_deck",
    "new_figure",
    "png_bytes",
    "position_axis",
    "pretty_unit",
    "sci_y",
    "series",
    "stack_layout",
    "units_of_columns",
]

#: Line styles cycled after the ten colours of tab10 (tab10's colours are the most distinct
#: of matplotlib's qualitative maps; tab20 pairs light and dark shades of one hue).
_DASHES = ("-", "--", ":", "-.")
_TAB10 = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
          "#7f7f7f", "#bcbd22", "#17becf")

_SUPERSCRIPT = str.maketrans("0123456789-", "⁰¹²³⁴⁵⁶⁷⁸⁹⁻")
_TOKEN = re.compile(r"^([A-Za-z]+)(-?\d+)?$")


def new_figure(width: float = 8.0, height: float = 4.5, *, stacked: bool = False):
    """A Figure on an Agg canvas, made without pyplot. Its layout is matplotlib's constrained
    layout (legends outside the axes keep their room); with ``stacked`` it has none, and the
    figure is laid out by :func:`stack_layout` once it is drawn up."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), layout=None if stacked else "constrained")
    FigureCanvasAgg(fig)
    return fig


#: Room (points) kept between what an axes draws outside itself and its neighbour or the edge.
_PAD_POINTS = 5.0


def stack_layout(fig) -> None:
    """Lay out a figure of axes stacked in one column with a shared x axis (the time
    histories of a run), under an optional figure title, once everything is on it.

    It measures what each axes draws outside its frame and sets the figure's margins and the
    gap between the axes so that all of it fits with :data:`_PAD_POINTS` to spare: on the
    left the y tick labels and the y label; above each axes its titles and the power of ten
    of its y axis (above the first also the position axis on top and the titles over it); on
    the right a legend beside the axes and the last tick labels; below the last axes its x
    tick labels and label. The margins are fractions of the figure, so they hold at any dpi.

    Why not constrained layout: it finds the same room by walking every artist of every axes,
    and a figure with a layout engine is drawn twice by ``savefig`` (once to lay it out). In
    the ten axes of a contact-force figure that was more than half of the time it took to
    write (docs/performance.md, "Fixed costs of a run"). Titles of all but the first axes are
    set at ``y=1.0`` by the figures that use this (matplotlib would move them clear of a top
    axis that only the first one has, comparing every pair of axes at every draw).
    """
    axes = [ax for ax in fig.axes if ax.get_visible()]
    # twice: the first margins change the axes' sizes, so their ticks and tick labels
    for _ in range(2):
        if axes:
            _stack_once(fig, axes)


def _stack_once(fig, axes) -> None:
    """One measuring and placing of :func:`stack_layout`, from the axes' present places."""
    renderer = fig.canvas.get_renderer()
    pad = _PAD_POINTS * fig.dpi / 72.0
    width, height = fig.bbox.width, fig.bbox.height
    left = right = gap = above_first = 0.0
    for i, ax in enumerate(axes):
        frame = ax.get_window_extent(renderer)
        ybox = ax.yaxis.get_tightbbox(renderer)
        if ybox is not None:
            left = max(left, frame.x0 - ybox.x0)
        if i == 0:      # the whole first axes: its top axis, the titles placed above it
            whole = ax.get_tightbbox(renderer)
            above_first = whole.y1 - frame.y1
            right = max(right, whole.x1 - frame.x1)
        else:
            tops = [ybox.y1 if ybox is not None else frame.y1]
            tops += [t.get_window_extent(renderer).y1 for t in _titles(ax)]
            gap = max(gap, max(tops) - frame.y1)
        legend = ax.get_legend()
        if legend is not None:
            right = max(right, legend.get_window_extent(renderer).x1 - frame.x1)
    last = axes[-1]
    frame = last.get_window_extent(renderer)
    xbox = last.xaxis.get_tightbbox(renderer)
    below = frame.y0 - xbox.y0 if xbox is not None else 0.0
    if xbox is not None:
        right = max(right, xbox.x1 - frame.x1)
    # matplotlib keeps the figure title's Text only here (get_suptitle gives its string)
    title = getattr(fig, "_suptitle", None)
    title_height = 0.0
    if title is not None and title.get_text():
        title.set_y(1.0 - pad / height)
        title.set_verticalalignment("top")
        title_height = title.get_window_extent(renderer).height + pad
    top = height - pad - title_height - above_first
    bottom = below + pad
    n = len(axes)
    each = (top - bottom - (n - 1) * (gap + pad)) / n     # each axes' height (pixels)
    if each <= 0:       # too little height for the decorations: leave matplotlib's margins
        return
    fig.subplots_adjust(left=(left + pad) / width, right=1.0 - (right + pad) / width,
                        bottom=bottom / height, top=top / height, hspace=(gap + pad) / each)


def _titles(ax) -> list:
    """The axes' non-empty title texts (centre, left, right)."""
    # matplotlib keeps the left and right titles' Text objects only in these attributes
    texts = (ax.title, getattr(ax, "_left_title", None), getattr(ax, "_right_title", None))
    return [t for t in texts if t is not None and t.get_text()]


def png_bytes(fig, dpi: int = 110) -> bytes:
    """The figure as PNG bytes (written atomically by the caller)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def pretty_unit(unit) -> str:
    """A UDUNITS unit string as an axis label shows it: "m s-2" → "m/s²", "N m" → "N·m",
    "m-1" → "1/m", "1" → "" (dimensionless). A string that is not a product of powers of
    symbols ("m/s²", "m or rad") is returned unchanged."""
    text = str(unit).strip()
    if text in ("", "1"):
        return ""
    if " or " in text:     # an older dataset's "m or rad": words, not a product
        return text
    num, den = [], []
    for tok in text.split():
        m = _TOKEN.match(tok)
        if m is None:
            return text
        sym, power = m.group(1), int(m.group(2) or 1)
        if power == 0:
            continue
        side, p = (num, power) if power > 0 else (den, -power)
        side.append(sym + (str(p).translate(_SUPERSCRIPT) if p != 1 else ""))
    top = "·".join(num) or "1"
    return top + ("/" + "·".join(den) if den else "")


def line_style(i: int) -> dict:
    """Colour and dash of the i-th line of an axes: tab10's ten colours, then again dashed,
    dotted, dash-dotted (40 distinct lines before a repeat)."""
    return {"color": _TAB10[i % 10], "ls": _DASHES[(i // 10) % len(_DASHES)]}


def sci_y(ax) -> None:
    """Tick labels of the y axis with a common power of ten (×10⁻⁴ over the axis) for values
    below 10⁻³ or above 10⁴, so a displacement in m reads 1.5 rather than 0.00015."""
    ax.ticklabel_format(axis="y", style="sci", scilimits=(-3, 4), useMathText=True)
    # the power of ten sits above the y axis, right-aligned, clear of a top position axis
    ax.yaxis.get_offset_text().set_horizontalalignment("right")
    ax.yaxis.get_offset_text().set_x(-0.01)


def legend(ax, n: int) -> None:
    """A legend that stays readable: inside for up to six lines, else outside to the right of
    the axes in columns of at most 18 entries, small font."""
    if n <= 0:
        return
    if n <= 6:
        ax.legend(fontsize=7, loc="best")
        return
    ax.legend(fontsize=6.5, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0,
              ncol=math.ceil(n / 18), frameon=False, handlelength=2.5)


# -- reading the dataset ------------------------------------------------------------------------

_RATE = {"velocity": " s-1", "angular_velocity": " s-1", "acceleration": " s-2",
         "angular_acceleration": " s-2"}


def _rate_suffix(var: str) -> str:
    """" s-1" / " s-2" for a velocity / acceleration variable, "" otherwise."""
    for key in ("angular_acceleration", "angular_velocity", "acceleration", "velocity"):
        if var.endswith(key):
            return _RATE[key]
    return ""


def units_of_columns(ds, var: str) -> list[str]:
    """The unit of every column of the 2-D variable ``var`` (time, dim): its ``units``; for a
    variable of several units (no ``units``, docs/netcdf.md) the ``<dim>_unit`` coordinate; for
    one that mixes units in its ``units`` ("m or rad", datasets before CF-1.10) the base unit of
    the column from ``<dim>_unit`` with the variable's rate (velocity s-1, acceleration s-2)."""
    da = ds[var]
    dim = next(d for d in da.dims if d != "time")
    unit = da.attrs.get("units")
    n = da.sizes[dim]
    if unit is not None and " or " not in str(unit):
        return [str(unit)] * n
    coord = f"{dim}_unit"
    if coord in ds.coords or coord in ds:
        base = [str(u) for u in ds[coord].values]
        if unit is None:    # columns of several units: each column's own is in the coordinate
            return base
    else:   # the old mixed variables over vehicle_dof: a rotation ends in roll/pitch/yaw
        from .netcdf import is_rotation_dof
        base = ["rad" if is_rotation_dof(lab) else "m" for lab in da[dim].values]
    return [b + _rate_suffix(var) for b in base]


def series(ds, variables, label: str):
    """The history of ``label`` from the first of ``variables`` (2-D, over time and one
    labelled dimension) that has it; None if none has."""
    for var in variables:
        if var not in ds:
            continue
        da = ds[var]
        dim = next(d for d in da.dims if d != "time")
        if label in [str(v) for v in da[dim].values]:
            return np.asarray(da.transpose("time", dim).sel({dim: label}).values, dtype=float)
    return None


# -- the vehicle's position on a time axis -------------------------------------------------------

def _reference(ds):
    """(vehicle index, its positions) of the first vehicle that moves, or None."""
    if "vehicle_position" not in ds or ds["vehicle_position"].sizes.get("vehicle", 0) == 0:
        return None
    pos = np.asarray(ds["vehicle_position"].transpose("time", "vehicle").values, dtype=float)
    for i in range(pos.shape[1]):
        p = pos[:, i]
        d = np.diff(p)
        # the axis needs a one-to-one map from time to position: monotonic and moving
        if np.all(np.isfinite(p)) and p.size > 1 and (np.all(d >= 0) or np.all(d <= 0)) \
                and abs(p[-1] - p[0]) > 0:
            return i, p
    return None


def position_axis(ax, ds):
    """A secondary x axis on top of ``ax`` with the lane station (m) of the first moving
    vehicle's front contact (``vehicle_position``); None if the dataset has no positions."""
    ref = _reference(ds)
    if ref is None:
        return None
    i, p = ref
    t = np.asarray(ds["time"].values, dtype=float)
    tp, pp = (t, p) if p[-1] > p[0] else (t[::-1], p[::-1])

    def forward(x):
        return np.interp(x, t, p)

    def inverse(s):
        return np.interp(s, pp, tp)

    ax.set_xlim(t[0], t[-1])   # the map is known on the run's times only
    sec = ax.secondary_xaxis("top", functions=(forward, inverse))
    name = str(ds["vehicle"].values[i])
    # ticks only inside the stations the run covers: outside, the inverse map is clamped and
    # every tick beyond the end would be drawn on the axis's last point
    from matplotlib.ticker import MaxNLocator
    lo, hi = float(np.min(p)), float(np.max(p))
    sec.set_xticks([s for s in MaxNLocator(nbins=10).tick_values(lo, hi) if lo <= s <= hi])
    sec.set_xlabel(f"{name}: front contact at lane station s (m)", fontsize=8)
    sec.tick_params(labelsize=7)
    return sec


def deck_times(ds) -> list[tuple[str, float]]:
    """[("enters", t), ("leaves", t)] of the reference vehicle (:func:`position_axis`): when its
    front contact reaches the deck and when its last contact leaves it, interpolated in the
    recorded positions; a moment outside the run is left out."""
    ref = _reference(ds)
    if ref is None:
        return []
    i, p = ref
    t = np.asarray(ds["time"].values, dtype=float)
    start = float(ds["deck_start"].values[i]) if "deck_start" in ds else math.nan
    end = float(ds["deck_end"].values[i]) if "deck_end" in ds else math.nan
    span = float(ds["vehicle_contact_span"].values[i]) if "vehicle_contact_span" in ds else 0.0
    forward = p[-1] > p[0]
    # travelling against the lane's s the vehicle enters at the deck end
    enter, leave = (start, end + span) if forward else (end, start - span)
    tp, pp = (t, p) if forward else (t[::-1], p[::-1])
    out = []
    for what, s in (("enters", enter), ("leaves", leave)):
        if math.isfinite(s) and pp[0] <= s <= pp[-1]:
            out.append((what, float(np.interp(s, pp, tp))))
    return out


def mark_deck(ax, ds, *, text: bool = True) -> None:
    """Vertical lines where the reference vehicle enters the deck (front contact on it) and
    leaves it (last contact off it); each line's gid is "deck_enters" / "deck_leaves"."""
    from matplotlib.transforms import blended_transform_factory

    trans = blended_transform_factory(ax.transData, ax.transAxes)
    for what, tt in deck_times(ds):
        ax.axvline(tt, color="0.35", lw=0.8, ls=(0, (4, 2)), gid=f"deck_{what}", zorder=0.5)
        if text:
            ax.text(tt, 0.98, f" {what}\n deck", transform=trans, fontsize=6.5, va="top",
                    ha="left", color="0.3")
