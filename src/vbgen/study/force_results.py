"""The force outputs in a run's results: NetCDF variables, summary entries, impact factors and
the envelopes along girder lines (docs/section-forces.md, "Results").

Every force quantity's history is its dead-load value plus the vehicles' part; the impact
factor of eq. (37) is taken on the vehicles' part, I = (max|q_d − q_dead| − max|q_s − q_dead|)
/ max|q_s − q_dead| (the dead load is not amplified).
"""

from __future__ import annotations

import math

import numpy as np

from .netcdf import column_units, udunits

__all__ = ["force_data", "force_summary", "envelope_data", "envelope_summary",
           "live_impact_factor", "plot_forces", "plot_envelopes"]


def live_impact_factor(dynamic, static, dead: float) -> float:
    """Eq. (37) on the vehicles' part: (R_d − R_s)/R_s, R = max |q − dead| (NaN if R_s = 0)."""
    d = np.asarray(dynamic, float) - dead
    s = np.asarray(static, float) - dead
    d, s = d[np.isfinite(d)], s[np.isfinite(s)]
    if d.size == 0 or s.size == 0:
        return math.nan
    rd, rs = float(np.max(np.abs(d))), float(np.max(np.abs(s)))
    return (rd - rs) / rs if rs > 0 else math.nan


def force_data(sc, arr, data: dict, coords: dict) -> None:
    """Add the force histories (``force``, ``force_static``, ``force_dead``) to a run's dataset."""
    fs = sc.forces
    if fs is None:
        return
    qs = fs.quantities
    coords["force_output"] = ("force_output", [q.name for q in qs])
    coords["force_output_unit"] = ("force_output", [udunits(q.unit) for q in qs])
    coords["force_output_kind"] = ("force_output", [q.kind for q in qs])
    coords["force_output_location"] = ("force_output", [q.label for q in qs])
    unit = column_units({q.unit for q in qs}, "force_output_unit")
    data["force"] = (("time", "force_output"), arr["fo"],
                     {**unit, "long_name": "force output: dead load + vehicles "
                      "(docs/conventions.md, section forces and reactions)"})
    data["force_dead"] = (("force_output",), np.asarray(fs.dead, float),
                          {**unit, "long_name": "dead-load value (self-weight and stay tensions)"})
    if sc.static_run:
        data["force_static"] = (("time", "force_output"), arr["fs"],
                                {**unit, "long_name": "static companion: dead load + the "
                                 "vehicles' static contact forces"})


def force_summary(sc, times, arr, outputs: dict, impact: dict, entry) -> None:
    """Summary entries of the force outputs (max, min, range, dead, time at max) and their
    impact factors."""
    fs = sc.forces
    if fs is None:
        return
    for j, q in enumerate(fs.quantities):
        e = entry(arr["fo"][:, j], q.unit, q.kind)
        e["dead"] = float(fs.dead[j])
        if "max" in e:
            e["range"] = e["max"] - e["min"]
        e["location"] = q.label
        outputs[q.name] = e
        if sc.static_run:
            es = entry(arr["fs"][:, j], q.unit, f"static {q.kind}")
            es["dead"] = float(fs.dead[j])
            outputs[f"{q.name}.static"] = es
            impact[q.name] = live_impact_factor(arr["fo"][:, j], arr["fs"][:, j], fs.dead[j])
            e["daf"] = 1.0 + impact[q.name]          # the DAF of eq. (37): one line per output


def _grid(sc, erec):
    """Per envelope: (Envelope, index array (stations, components))."""
    return [(env, np.asarray(env.extra["index"], np.int64)) for env in sc.envelopes]


def envelope_data(sc, erec, data: dict, coords: dict) -> None:
    """Add each envelope's stations and extremes to the dataset: dims ``<name>_station`` and
    ``<name>_component``; variables ``<name>_max``, ``_min`` (dynamic), ``_static_max``,
    ``_static_min``, ``_dead`` and ``_daf`` (max |dynamic − dead| / max |static − dead|)."""
    if erec is None:
        return
    from ..bridge.forces import UNIT_OF
    dead = erec.rec.dead
    for env, idx in _grid(sc, erec):
        st, cp = f"{env.name}_station", f"{env.name}_component"
        coords[st] = (st, env.x, {"units": "m", "long_name": f"distance along girder line {env.line}"})
        coords[f"{env.name}_element"] = (st, [str(sc.bridge.elements.ids[e]) for e in env.elements])
        coords[f"{env.name}_xi"] = (st, env.xi, {"units": "1", "long_name":
                                              "position in the element (0 first node)"})
        coords[cp] = (cp, list(env.components))
        coords[f"{env.name}_unit"] = (cp, [udunits(UNIT_OF[c]) for c in env.components])
        attrs = column_units({UNIT_OF[c] for c in env.components}, f"{env.name}_unit")
        for suffix, values in (("max", erec.max), ("min", erec.min), ("t_max", erec.t_max),
                               ("t_min", erec.t_min), ("dead", dead)):
            a = dict(attrs) if not suffix.startswith("t_") else {"units": "s"}
            data[f"{env.name}_{suffix}"] = ((st, cp), values[idx], a)
        if erec.static:
            data[f"{env.name}_static_max"] = ((st, cp), erec.smax[idx], dict(attrs))
            data[f"{env.name}_static_min"] = ((st, cp), erec.smin[idx], dict(attrs))
            # where the static part is round-off (the moment at a pinned end) the ratio is noise:
            # NaN below 1e-6 of the component's largest static part along the line
            sl = erec.slive_max[idx]
            floor = 1e-6 * np.max(sl, axis=0, initial=0.0)
            with np.errstate(divide="ignore", invalid="ignore"):
                daf = np.where((sl > floor) & (sl > 0), erec.live_max[idx] / sl, np.nan)
            data[f"{env.name}_daf"] = ((st, cp), daf, {"units": "1", "long_name":
                                       "dynamic amplification: max |dynamic − dead| / max |static − dead|"})


def envelope_summary(sc, erec) -> dict:
    """Per envelope and component: the most loaded station (largest |vehicle part|), its
    value, the static one there and the DAF there, and the largest DAF along the line."""
    if erec is None:
        return {}
    out = {}
    from ..bridge.forces import UNIT_OF
    for env, idx in _grid(sc, erec):
        comps = {}
        for j, c in enumerate(env.components):
            k = idx[:, j]
            live = erec.live_max[k]
            if not np.any(np.isfinite(live)) or live.size == 0:
                continue
            i = int(np.nanargmax(live))
            item = {"unit": UNIT_OF[c], "x_critical": float(env.x[i]),
                    "element": str(sc.bridge.elements.ids[env.elements[i]]),
                    "max": float(erec.max[k[i]]), "min": float(erec.min[k[i]]),
                    "dead": float(erec.rec.dead[k[i]]), "vehicle_part_max_abs": float(live[i])}
            if erec.static:
                sl = erec.slive_max[k]
                item["static_vehicle_part_max_abs"] = float(sl[i])
                item["daf_at_critical"] = float(live[i] / sl[i]) if sl[i] > 0 else math.nan
                # where the static part is small the ratio means little: the largest DAF is
                # taken where the static part is at least 10 % of its largest value
                ok = sl >= 0.1 * sl.max() if sl.max() > 0 else np.zeros_like(sl, bool)
                if ok.any():
                    ratio = np.where(ok, live / np.where(sl > 0, sl, 1.0), -np.inf)
                    m = int(np.argmax(ratio))
                    item["daf_max"] = float(ratio[m])
                    item["x_daf_max"] = float(env.x[m])
            comps[c] = item
        out[env.name] = {"line": env.line, "stations": int(len(env.x)), "components": comps}
    return out


def plot_forces(ds) -> dict:
    """{"force": Figure}: every force history, one axes per unit, the static companion dashed
    in the line's colour, the reference vehicle's position on top and the deck marked
    (:mod:`vbgen.study.plotkit`); {} without force outputs."""
    if "force" not in ds or ds["force"].sizes.get("force_output", 0) == 0:
        return {}
    from .plotkit import (legend, line_style, mark_deck, new_figure, position_axis, pretty_unit,
                          sci_y, stack_layout)
    da = ds["force"].transpose("time", "force_output")
    labels = [str(v) for v in da["force_output"].values]
    units = [str(v) for v in ds["force_output_unit"].values]
    t = np.asarray(ds["time"].values)
    static = (np.asarray(ds["force_static"].transpose("time", "force_output").values)
              if "force_static" in ds else None)
    groups: dict[str, list[int]] = {}
    for i, u in enumerate(units):
        groups.setdefault(u, []).append(i)
    fig = new_figure(9.0, 1.0 + 3.0 * len(groups), stacked=True)
    axes = fig.subplots(len(groups), 1, sharex=True, squeeze=False)[:, 0]
    values = np.asarray(da.values)
    for ax, (unit, cols) in zip(axes, groups.items()):
        for n, i in enumerate(cols):
            style = line_style(n)
            ax.plot(t, values[:, i], lw=0.8, label=labels[i], **style)
            if static is not None:
                ax.plot(t, static[:, i], lw=0.7, ls=(0, (5, 3)), color=style["color"])
        ax.set_ylabel(f"force output ({pretty_unit(unit)})")
        sci_y(ax)
        ax.grid(True, lw=0.3)
        mark_deck(ax, ds, text=ax is axes[0])
        legend(ax, len(cols))
    axes[-1].set_xlabel("time (s)")
    position_axis(axes[0], ds)
    fig.suptitle("force outputs (thin dashed: static companion)"
                 + ("" if ds.attrs.get("complete", 1) else " (incomplete run)"), fontsize=11)
    stack_layout(fig)
    return {"force": fig}


def plot_envelopes(ds) -> dict:
    """{"<name>_envelope": Figure} per envelope: the vehicles' part (max and min less the dead
    load) along the line, dynamic (solid) and static (dashed) per component, one axes each,
    and the DAF along the line. The dead load is a constant per station; the NetCDF has it and
    the totals."""
    from .plotkit import legend, line_style, new_figure, pretty_unit
    out = {}
    # an envelope is a pair of dimensions <name>_station and <name>_component (its names are
    # checked not to clash with the run's own, docs/section-forces.md)
    names = [str(d)[:-len("_station")] for d in ds.dims if str(d).endswith("_station")
             and f"{str(d)[:-len('_station')]}_component" in ds.dims
             and f"{str(d)[:-len('_station')]}_max" in ds]
    for name in names:
        x = np.asarray(ds[f"{name}_station"].values)
        comps = [str(c) for c in ds[f"{name}_component"].values]
        units = [str(u) for u in ds[f"{name}_unit"].values]
        daf = f"{name}_daf" in ds
        n = len(comps) + (1 if daf else 0)
        fig = new_figure(8.0, 0.8 + 2.4 * n)
        axes = fig.subplots(n, 1, sharex=True, squeeze=False)[:, 0]
        dead = ds[f"{name}_dead"].values
        for j, c in enumerate(comps):
            ax = axes[j]
            ax.plot(x, ds[f"{name}_max"].values[:, j] - dead[:, j], color="C0", lw=1.0,
                    label="dynamic max/min")
            ax.plot(x, ds[f"{name}_min"].values[:, j] - dead[:, j], color="C0", lw=1.0)
            if f"{name}_static_max" in ds:
                ax.plot(x, ds[f"{name}_static_max"].values[:, j] - dead[:, j], color="C1", lw=1.0,
                        ls="--", label="static max/min")
                ax.plot(x, ds[f"{name}_static_min"].values[:, j] - dead[:, j], color="C1", lw=1.0,
                        ls="--")
            ax.set_ylabel(f"{c} ({pretty_unit(units[j])})")
            ax.grid(True, lw=0.3)
            if j == 0:
                ax.legend(fontsize=7, loc="best")
        if daf:
            ax = axes[-1]
            for j, c in enumerate(comps):
                ax.plot(x, ds[f"{name}_daf"].values[:, j], lw=0.8, label=c, **line_style(j))
            ax.set_ylabel("DAF (1)")
            ax.grid(True, lw=0.3)
            legend(ax, len(comps))
        axes[-1].set_xlabel("distance along the girder line (m)")
        fig.suptitle(f"envelope {name}: vehicles' part (dead load removed)"
                     + ("" if ds.attrs.get("complete", 1) else " (incomplete run)"), fontsize=11)
        out[f"{name}_envelope"] = fig
    return out
