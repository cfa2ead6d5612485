"""The paper's case study (Guo & Xu 2001, section 4): Table 2, Figures 4-9, impact factors.

A study file is a sweep file (docs/sweeps.md) over a scenario in the format of ``vbgen
simulate`` (docs/scenario-format.md; the shipped examples/ting_kau/study.yaml: five
tractor-trailers on lane 2 of the Ting Kau-like bridge, 40/60/80 km/h x five road realisations,
15 runs). Every run is ``vbgen.simulate`` on the run's scenario, made separately, in this
process, one after the other, and stored as it finishes (OUTDIR/runs/<id>/: response.nc,
summary.json, scenario.json, run.json last, as a sweep stores them), so an interrupted study
resumes where it stopped. Each run carries simulate's static companion: the same vehicles, at
the same positions, as static loads (their static tyre forces through the lane's shape
functions) on the same bridge, solved exactly, which gives R_s of eq. (37).

OUTDIR then holds figure4_road_profile.png ... figure9_tractor_vertical.png, table2.csv,
table2.md, impact_factors.csv, forces.csv, stay_ranges.csv and summary.json. Beside Table 2
(which the paper gives) the study tabulates what it does not give: the bending moments at A and
B, the vertical reactions at the towers and the end piers and the ranges of the most loaded
stays, each with its static companion and its impact factor (:data:`FORCE_ROWS`, the
scenario's ``outputs.sections / reactions / members``; docs/section-forces.md).
docs/case_study.md explains the setting, every modelling choice and the comparison with the
paper. The command ``vbgen casestudy``
(:mod:`vbgen.commands.casestudy`) parses its arguments, calls :func:`run_study` and prints.

Stages (one function each): read the study (:func:`load_study`: sweep file → runs, the base
scenario validated by :func:`vbgen.study.scenario.load_scenario` with every problem reported
together, exactly as ``vbgen simulate`` reports it) → run each (:func:`run_scenario`:
``vbgen.simulate`` → the section points' north-girder uz, section rotation and rx with their
static companion, the vehicle output, the force rows and every stay's range
(:func:`_case_forces`) → :class:`CaseResults`) → tables (:func:`table2`,
:func:`impact_factors`, :func:`force_table`, :func:`stay_table`) → figures
(:func:`write_figures`).
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

#: The paper's Table 2 (maximum responses) and its impact factors at B (section 4.6.1).
PAPER_SPEEDS_KMH = (40, 60, 80)
PAPER_TABLE2 = {
    "deck_vertical_displacement": ("Deck vertical displacement", "m", (0.281, 0.289, 0.292)),
    "deck_vertical_acceleration": ("Deck vertical acceleration", "m/s²", (0.162, 0.310, 0.176)),
    "deck_torsional_displacement": ("Deck torsional displacement", "rad", (0.00447, 0.00451, 0.00452)),
    "deck_torsional_acceleration": ("Deck torsional acceleration", "rad/s²", (0.00544, 0.0104, 0.00575)),
    "vehicle_vertical_displacement": ("Vehicle vertical displacement", "m", (0.218, 0.216, 0.221)),
    "vehicle_vertical_acceleration": ("Vehicle vertical acceleration", "m/s²", (3.117, 4.455, 5.216)),
}
PAPER_IMPACT_B = (0.0203, 0.0482, 0.0595)

#: The towers of examples/ting_kau/bridge.yaml: (index, name, x in m).
_TOWERS = ((0, "Ting Kau", 127.0), (1, "central", 575.0), (2, "Tsing Yi", 1050.0))
#: Points A and B (x in m) and the loaded (north) carriageway's girders there.
_POINTS_X = (("A", 351.0), ("B", 812.5))
_NORTH_GIRDERS = (("GNC", "north central girder GNC"), ("GNI", "north inner side girder GNI"),
                  ("GNO", "north outer side girder GNO"))


def _force_rows() -> dict:
    """The rows of :data:`FORCE_ROWS`, in their order."""
    rows = {}
    for p, x in _POINTS_X:
        rows[f"moment_{p}"] = ("Bending moment My, north carriageway (GNC + GNI + GNO)", "N·m",
                               f"{p}, x = {x:g} m",
                               tuple((f"{p}_{g}.My", 1.0) for g, _ in _NORTH_GIRDERS))
    for p, x in _POINTS_X:
        for g, what in _NORTH_GIRDERS:
            rows[f"moment_{p}_{g}"] = (f"Bending moment My, {what}", "N·m", f"{p}, x = {x:g} m",
                                       ((f"{p}_{g}.My", 1.0),))
    for t, name, x in _TOWERS:
        label = f"Vertical bearing reaction, deck on the {name} tower (4 bearings)"
        rows[f"bearings_T{t}"] = (label, "N", f"tower {t}, x = {x:g} m",
                                  tuple((f"bearings_T{t}:BR{t}{b}.Fz", -1.0)
                                        for b in ("NI", "NO", "SI", "SO")))
    rows["end_0"] = ("Vertical reaction, Ting Kau end pier (2 hold-down bearings)", "N",
                     "x = 0 m", (("end0_N.Fz", 1.0), ("end0_S.Fz", 1.0)))
    rows["end_1"] = ("Vertical reaction, Tsing Yi end pier (2 hold-down bearings)", "N",
                     "x = 1177 m", (("end1_N.Fz", 1.0), ("end1_S.Fz", 1.0)))
    for t, name, x in _TOWERS:
        label = f"Vertical reaction, {name} tower foundation (deck bearings and stays)"
        rows[f"base_T{t}"] = (label, "N", f"tower {t}, x = {x:g} m", ((f"base_T{t}.Fz", 1.0),))
    return rows


#: The force rows the case study tabulates beside Table 2 (the paper gives none of them):
#: key → (quantity, unit, where, terms). A row is the sum Σ c·q of the scenario's force
#: outputs q (examples/ting_kau/scenario.yaml, ``outputs.sections / reactions / members``;
#: quantity names as docs/section-forces.md: ``<name>.<component>``, and
#: ``<name>:<element>.<component>`` for a list of elements). Its history, static companion and
#: dead-load value are the same sums; its impact factor is eq. (37) on the sum's vehicles'
#: part. A row whose quantities the run lacks is left out. Signs: moments sagging positive
#: (docs/conventions.md); reactions upward on the deck or the tower positive (a bearing
#: spring's Fz = k (u_deck − u_seat) is negative in compression, hence c = −1). Moments:
#: the carriageway's is the sum of its three girders' (all at z = 70 m), each girder's own
#: row beside it (docs/case_study.md says why the central girder alone is not the moment).
FORCE_ROWS = _force_rows()
#: The rows of :data:`FORCE_ROWS` that table2.md shows (forces.csv and summary.json have all).
FORCE_ROWS_SHOWN = ("moment_A", "moment_B", "bearings_T0", "bearings_T1", "bearings_T2",
                    "end_0", "end_1", "base_T0", "base_T1", "base_T2")
#: The ``outputs.members`` entry whose axial forces are the stays (quantities ``stays:<id>.N``).
STAY_MEMBER = "stays"
#: Stays listed per speed (largest mean range over the realisations first).
STAYS_LISTED = 5
#: Stays whose histories a run's response.nc keeps (largest range in that run first); every
#: stay's range, static range and impact factor is in the run's summary.json.
STAY_HISTORIES_KEPT = 20



# ----------------------------------------------------------------------------------------------
# stage 1: the study and its scenario
# ----------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class StudyBase:
    """What the tables and figures take from the study's base scenario.

    The scenario itself is read and validated by :func:`vbgen.study.scenario.load_scenario`,
    the loader of ``vbgen simulate`` (docs/scenario-format.md); this is only the case study's
    reading of its ``outputs`` and ``roughness``.
    """

    file: str
    points: tuple[tuple[str, str, str], ...]     # (name, north node, south node)
    vehicle_output: tuple[str, str]              # (vehicle name, DOF name) or ("", "")
    roughness: dict
    contact_forces: bool = True
    #: the runs of the study's own axes come first, then those of its ``also:`` run sets
    #: (:func:`_run_sets`); None: every run is the study's own. Table 2 and the force tables
    #: are of the study's own runs; the run sets add the contact-model table.
    main_runs: int | None = None


def study_outputs(data: dict, file: str) -> StudyBase:
    """The section points (``outputs.points`` with ``north`` and ``south``: A, B), the vehicle
    output (the first DOF of the first ``outputs.vehicle`` entry) and the roughness block of a
    scenario that ``load_scenario`` has accepted. InputError if the scenario lacks what the
    tables need: a section point and the static companion."""
    from ..errors import InputError, Problem

    outputs = data.get("outputs") or {}
    points = tuple((str(p["name"]), str(p["north"]), str(p["south"]))
                   for p in (outputs.get("points") or [])
                   if isinstance(p, dict) and all(k in p for k in ("name", "north", "south")))
    problems = []
    if not points:
        problems.append(Problem(file, None, "outputs.points",
                                "the case study needs at least one section point with north and south nodes",
                                "add outputs: {points: [{name: A, north: DNC060, south: DSC060}]}"))
    if data.get("static_run", True) is False:
        problems.append(Problem(file, None, "static_run",
                                "the case study needs the static companion (impact factors, eq. 37)",
                                "remove static_run: false"))
    if problems:
        raise InputError(problems)
    vo = outputs.get("vehicle")
    vo = vo[0] if isinstance(vo, list) and vo else vo
    vout = ("", "")
    if isinstance(vo, dict) and vo.get("name") is not None and vo.get("dof"):
        dof = vo["dof"][0] if isinstance(vo["dof"], list) else vo["dof"]
        vout = (str(vo["name"]), str(dof))
    rough = data.get("roughness") or {"psd": "smooth"}
    return StudyBase(file, points, vout, dict(rough), bool(outputs.get("contact_forces", True)))


def load_study(path: str | Path):
    """(sweep spec, runs, :class:`StudyBase`) of a study file; InputError with every problem.

    The study file is read by :func:`vbgen.study.sweep.load_sweep`; the scenarios of its runs
    are checked as a sweep checks them before any run (:func:`vbgen.study.sweep.check_runs`:
    every axis value once, by :func:`vbgen.study.scenario.load_scenario` as ``vbgen simulate``
    reads them; a problem of the base scenario at its own file and lines, one an axis value
    brings at that axis of the study file).
    """
    from . import sweep

    spec = sweep.load_sweep(path, extra_keys=STUDY_KEYS)
    runs = sweep.expand(spec)
    sweep.check_runs(spec, runs, name_sweep=False)   # problems worded as vbgen simulate's
    base = study_outputs(spec.base, spec.base_file or str(path))
    extra = _run_sets(Path(path), spec, runs)
    if extra:      # after the study's own runs, whose ids (resumable folders) stay as they were
        import dataclasses
        base = dataclasses.replace(base, main_runs=len(runs))
    return spec, runs + extra, base


#: The study file's keys beside a sweep file's (:data:`vbgen.study.sweep.SWEEP_KEYS`).
STUDY_KEYS = ("also",)
#: The keys of one ``also:`` run set.
RUN_SET_KEYS = ("description", "set", "axes", "zip")


def _run_sets(path: Path, spec, runs: list) -> list:
    """The runs of the study file's ``also:`` run sets, numbered after ``runs``.

    A run set is ``{set: {FIELD: VALUE, ...}, axes: {...}, zip: ...}``: the base scenario with
    the ``set`` fields (field paths as a sweep axis writes them; the last key may be new, e.g.
    ``contact``), then its own axes over it, expanded and checked as the sweep's axes are
    (:func:`vbgen.study.sweep.expand`, :func:`~vbgen.study.sweep.check_runs`). A run's inputs
    are the ``set`` fields and its axis values. InputError with every problem of the sets.
    """
    import dataclasses

    from ..errors import InputError, Problem, ProblemCollector
    from ..validate import unknown_keys
    from ..yamlio import load_yaml
    from . import sweep

    node = load_yaml(path).get("also")
    if node is None:
        return []
    problems = ProblemCollector(str(path))
    fix = "write also: [{set: {contact: unilateral}, axes: {speeds_kmh: [60, 80]}}]"
    if not node.is_list() or not node.value:
        problems.add(node.line, "also", "also must be a non-empty list of run sets", fix)
        problems.raise_if_any()
    subs = []
    for item in node.elements():
        if not item.is_map():
            problems.add(item.line, item.path, "a run set must be a mapping", fix)
            continue
        unknown_keys(item, RUN_SET_KEYS, problems.problems, "a run set")
        base, fields = _set_base(spec.base, item, problems)
        axes = sweep._parse_axes(item, base, Path(spec.base_dir), problems)
        groups = sweep._zip_groups(item, axes, problems)
        if axes and not problems:
            sweep._too_many(math.prod(len(axes[g[0]].values) for g in groups), item, problems,
                            what="the product of the run set's axes' lengths")
        subs.append((fields, dataclasses.replace(spec, base=base, axes=tuple(axes),
                                                 groups=tuple(groups),
                                                 lines=sweep._sweep_lines(item))))
    problems.raise_if_any()
    out, seen = [], {r.run_id: r.index for r in runs}
    for fields, sub in subs:
        sub_runs = sweep.expand(sub)
        sweep.check_runs(sub, sub_runs, name_sweep=False)
        for r in sub_runs:
            index = len(runs) + len(out)
            if r.run_id in seen:
                raise InputError(Problem(str(path), node.line, "also",
                                         f"runs {seen[r.run_id]} and {index} have identical inputs",
                                         "remove the run set's values that the study already runs"))
            seen[r.run_id] = index
            out.append(sweep.RunSpec(index, {**fields, **r.inputs}, r.scenario, r.run_id))
    return out


def _set_base(base: dict, item, problems) -> tuple[dict, dict]:
    """(a copy of the base scenario with a run set's ``set`` fields, those fields as inputs)."""
    import copy

    from . import sweep

    out, fields = copy.deepcopy(base), {}
    sn = item.get("set")
    if sn is None:
        return out, fields
    if not sn.is_map():
        problems.add(sn.line, sn.path, "set must be a mapping of field path → value",
                     "write set: {contact: unilateral}")
        return out, fields
    for key, vnode in sn.items():
        try:
            tokens = sweep.parse_path(str(key))
        except ValueError as exc:
            problems.add(vnode.line, vnode.path, str(exc), "write a field path like contact "
                         "or integrator.dt")
            continue
        paths, miss = sweep._expand_path(out, tokens, may_be_new=1)
        if miss:
            problems.add(vnode.line, vnode.path, f"set names a field the base scenario cannot "
                         f"take: {miss}", "give a scenario field (docs/scenario-format.md)")
            continue
        value = sweep._plain(vnode.value)
        for p in paths:
            sweep.set_path(out, p, copy.deepcopy(value))
        fields[str(key)] = value
    return out, fields


# ----------------------------------------------------------------------------------------------
# stage 2: one run
# ----------------------------------------------------------------------------------------------
def load_model(path: str):
    """The bridge model of ``path``, loaded once per process (the scenario loader's shared
    model, :func:`vbgen.study.scenario.shared_bridge`); read-only."""
    from .scenario import shared_bridge

    return shared_bridge(path)


@dataclass
class CaseResults:
    """One run: ``summary`` (JSON-able, docs/architecture.md form) and ``dataset`` (xarray)."""

    summary: dict
    dataset: Any
    timings: dict = field(default_factory=dict)


#: Case-study output of a section point P ← the ``vbgen simulate`` output it is read from
#: (docs/scenario-format.md: a point with north and south gives P, P_north, P_south, P_torsion,
#: P_rx). uz is the loaded north girder's, not the deck-centreline mean P.
_POINT_OUTPUTS = (("uz", "_north"), ("uz_south", "_south"), ("section_rotation", "_torsion"),
                  ("rx", "_rx"))


def run_scenario(data: dict, base_dir: str | Path, *, file: str = "<scenario>",
                 solver: str | None = None, progress=None) -> CaseResults:
    """Run one case-study scenario (plain dict, paths relative to ``base_dir``).

    The run is ``vbgen.simulate`` (the same loader, validation, coupled Wilson-theta run and
    static companion as ``vbgen simulate``); its section-point outputs are then labelled as the
    case study's tables and figures read them (``A.uz``, ``A.section_rotation``, ...).
    ``progress(step, n_steps)`` is called at most every 10 s and at the end. The force
    outputs of the scenario give the rows of :data:`FORCE_ROWS` and every stay's range
    (``summary["forces"]``, :func:`_case_forces`); response.nc keeps the force histories but
    those of the stays beyond the :data:`STAY_HISTORIES_KEPT` with the largest range.
    """
    base = study_outputs(data, file)
    res = _simulate_quietly(data, base_dir, solver, progress)
    s = res.summary
    h = _case_histories(res.dataset, base)
    v0 = data["vehicles"][0]
    speed = float(v0["speed"]) if "speed" in v0 else float(v0["speed_kmh"]) / 3.6
    seed = int(base.roughness.get("seed", 0))
    forces = _force_histories(res.dataset)
    force_rows, stays = _case_forces(forces, _member_info(data, base_dir))
    ds = _case_dataset(h, base, _kept_forces(forces, stays))
    ds.attrs.update({"scenario": file, "description": str(data.get("description", "")),
                     "speed_ms": speed, "seed": seed, "dt": s["dt"],
                     "theta": float(s["integrator"].get("theta", math.nan)),
                     "sign_conventions": "docs/conventions.md; section_rotation = (w_N - w_S)/(y_N - y_S)"})
    outputs, impact = _case_outputs(h, base)
    tm = s["timers"]
    n_steps = int(round(s["t_end_planned"] / s["dt"]))
    timings = {"model": tm.get("scenario", 0.0), "setup": tm.get("setup", 0.0),
               "run": tm.get("loop", 0.0),
               "static_companion": 0.0,     # recorded at every step, inside the loop
               "steps": n_steps, "solver_timers": tm}
    cf = h.contact_force
    summary = {"outputs": outputs, "impact_factors": impact, "complete": bool(s["complete"]),
               "stop_reason": res.dataset.attrs.get("stop_reason", ""), "steps": n_steps,
               "dt": s["dt"], "duration_s": n_steps * s["dt"], "speed_kmh": speed * 3.6,
               "seed": seed, "solver": s["solver"], "warnings": list(s.get("warnings", []))[:20],
               "lift_off_events": len(s.get("lift_off", [])),
               "lift_off": list(s.get("lift_off", [])),      # linear contact: each tensile turn
               "min_contact_force_N": float(np.nanmin(cf)) if base.contact_forces and cf.size else None,
               "max_contact_force_N": float(np.nanmax(cf)) if base.contact_forces and cf.size else None,
               # the tyre contact model; unilateral: separations, landings, events (contact.md)
               "contact": dict(s.get("contact") or {"model": "linear"}),
               "forces": {"rows": force_rows, "stays": stays},
               "timings": timings}
    if "provenance" in s:     # simulate's, the run function a rerun calls named (provenance.md)
        from .provenance import set_attrs
        summary["provenance"] = {**s["provenance"], "run_function": "vbgen.study.casestudy:case_run"}
        set_attrs(ds, summary["provenance"])
    return CaseResults(summary, ds, timings)


def _simulate_quietly(data: dict, base_dir, solver, progress):
    """``vbgen.simulate`` of the scenario, its warnings silenced (the summary lists them: a
    coarse dt, lift-off) and ``progress`` called at most every 10 s and at the end."""
    import warnings

    from .simulate import simulate

    last = [time.perf_counter()]

    def prog(k, n):
        if progress and (time.perf_counter() - last[0] > 10.0 or k == n):
            last[0] = time.perf_counter()
            progress(k, n)

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return simulate(data, base_dir=base_dir, solver=solver, progress=prog)


@dataclass
class _Histories:
    """What the case study reads from a run's dataset: the section points' outputs under the
    case study's names (``A.uz``, ...), the vehicle DOFs and the contact forces."""

    time: Any
    names: list            # "<point>.<component>", columns of the three bridge arrays
    displacement: Any
    acceleration: Any
    static: Any
    vehicle_dofs: list
    vehicle_displacement: Any
    vehicle_acceleration: Any
    contacts: list
    contact_force: Any
    #: the vehicles' lane positions and the deck's ends (``vehicle_position`` with its
    #: coordinates, :mod:`vbgen.study.positions`), for the figures' position axis; None if absent
    positions: Any = None


def _case_histories(src, base: StudyBase) -> _Histories:
    """The columns of ``vbgen simulate``'s dataset the case study uses, by
    :data:`_POINT_OUTPUTS` (``load_scenario`` made every one of them)."""
    from .netcdf import dof_table

    # the translations and the rotations side by side (vbgen.simulate keeps them apart)
    have, bd = dof_table(src, "displacement", bridge=True)
    ba, bs = (dof_table(src, q, bridge=True)[1] for q in ("acceleration", "static"))
    vdofs, vd = dof_table(src, "displacement")
    names, cols = [], []
    for p, _, _ in base.points:
        for comp, suffix in _POINT_OUTPUTS:
            names.append(f"{p}.{comp}")
            cols.append(have.index(f"{p}{suffix}"))
    return _Histories(
        np.asarray(src["time"].values), names, bd[:, cols], ba[:, cols], bs[:, cols],
        vdofs, vd, dof_table(src, "acceleration")[1],
        [str(x) for x in src["contact"].values],
        np.asarray(src["contact_force"].values),
        src[["vehicle_position"]] if "vehicle_position" in src else None)


def _case_dataset(h: _Histories, base: StudyBase, forces: _Forces | None = None):
    """The run's dataset as the case study stores it (response.nc), with units; ``forces``
    as ``vbgen simulate`` stores them (``force``, ``force_static``, ``force_dead`` over
    ``force_output``, docs/section-forces.md)."""
    import xarray as xr

    from .netcdf import RATE_UNITS, cf_finish, is_rotation_dof

    ds = xr.Dataset(coords={"time": ("time", h.time, {"units": "s"}), "contact": h.contacts})
    # one unit per variable (CF): translations over output and vehicle_dof, rotations over
    # rotation_output and vehicle_rotation_dof (docs/netcdf.md)
    brot = [nm.split(".", 1)[-1] in _ROTATION_COMPONENTS for nm in h.names]
    vrot = [is_rotation_dof(d) for d in h.vehicle_dofs]
    groups = (
        (brot, h.names, "output", "rotation_output",
         (h.displacement, h.acceleration, h.static),
         (("bridge_displacement", "bridge_acceleration", "static_displacement"),
          ("bridge_rotation", "bridge_angular_acceleration", "static_rotation"))),
        (vrot, h.vehicle_dofs, "vehicle_dof", "vehicle_rotation_dof",
         (h.vehicle_displacement, h.vehicle_acceleration),
         (("vehicle_displacement", "vehicle_acceleration"),
          ("vehicle_rotation", "vehicle_angular_acceleration"))))
    for rot, labels, dim, rdim, arrays, names in groups:
        for is_rot, d, var_names, unit in ((False, dim, names[0], "m"),
                                           (True, rdim, names[1], "rad")):
            cols = [i for i, r in enumerate(rot) if r == is_rot]
            if is_rot and not cols:
                continue
            ds.coords[d] = (d, [labels[i] for i in cols])
            units = (unit, RATE_UNITS[unit][2], unit)
            for var, a, u in zip(var_names, arrays, units):
                ds[var] = (("time", d), np.asarray(a)[:, cols], {"units": u})
    if base.contact_forces:
        ds["contact_force"] = (("time", "contact"), h.contact_force, {"units": "N"})
    if h.positions is not None:      # the figures' position axis and deck lines
        ds = ds.merge(h.positions.drop_vars(["contact_x", "contact_axle"], errors="ignore"))
    return cf_finish(_with_forces(ds, forces), title="vbgen case study run",
                     writer="vbgen.study.casestudy.run_scenario")


#: The section point outputs that are rotations (rad): see :data:`_POINT_OUTPUTS`.
_ROTATION_COMPONENTS = ("section_rotation", "rx")


def _with_forces(ds, forces: _Forces | None):
    """``ds`` with the force histories as ``vbgen simulate`` stores them."""
    if forces is None or not forces.names:
        return ds
    from .netcdf import column_units, udunits

    ds = ds.assign_coords(force_output=forces.names,
                          force_output_unit=("force_output", [udunits(u) for u in forces.units]),
                          force_output_kind=("force_output", forces.kinds),
                          force_output_location=("force_output", forces.labels))
    unit = column_units(forces.units, "force_output_unit")
    ds["force"] = (("time", "force_output"), forces.dynamic,
                   {**unit, "long_name": "force output: dead load + vehicles"})
    ds["force_static"] = (("time", "force_output"), forces.static,
                          {**unit, "long_name": "static companion: dead load + the vehicles' "
                           "static contact forces"})
    ds["force_dead"] = (("force_output",), forces.dead,
                        {**unit, "long_name": "dead-load value (self-weight and stay tensions)"})
    ds.attrs["force_rows"] = ("summed as casestudy.FORCE_ROWS; the stays beyond the "
                              f"{STAY_HISTORIES_KEPT} with the largest range are in "
                              "summary.json only")
    return ds


def _peak(series, t, unit: str, what: str) -> dict:
    """The largest |value| of a history, signed, with its time (NaN if it has no finite
    value)."""
    series = np.asarray(series)
    if not np.any(np.isfinite(series)):
        return {"max_abs": math.nan, "unit": unit, "what": what}
    k = int(np.nanargmax(np.abs(series)))
    return {"max_abs": float(abs(series[k])), "signed": float(series[k]),
            "time": float(t[k]), "unit": unit, "what": what}


def _case_outputs(h: _Histories, base: StudyBase) -> tuple[dict, dict]:
    """(peaks of every section-point output, its acceleration and static companion, and of
    the vehicle output; impact factors of eq. (37) per point from its uz)."""
    outputs: dict[str, dict] = {}
    impact = {}
    for i, nm in enumerate(h.names):
        pnt, comp = nm.split(".")
        unit, aunit = ("rad", "rad/s²") if comp in ("rx", "section_rotation") else ("m", "m/s²")
        outputs[f"{nm}"] = _peak(h.displacement[:, i], h.time, unit, f"{comp} at {pnt}")
        outputs[f"{nm}.acceleration"] = _peak(h.acceleration[:, i], h.time, aunit,
                                              f"{comp} acceleration at {pnt}")
        outputs[f"{nm}.static"] = _peak(h.static[:, i], h.time, unit,
                                        f"static companion {comp} at {pnt}")
        rs = outputs[f"{nm}.static"]["max_abs"]
        if comp == "uz" and rs > 0:
            impact[pnt] = (outputs[nm]["max_abs"] - rs) / rs
    vout_name, vout_dof = base.vehicle_output
    if vout_name:
        j = h.vehicle_dofs.index(f"{vout_name}/{vout_dof}")     # load_scenario checked name and DOF
        outputs["vehicle.z"] = _peak(h.vehicle_displacement[:, j], h.time, "m",
                                     f"{vout_name} {vout_dof}")
        outputs["vehicle.z.acceleration"] = _peak(h.vehicle_acceleration[:, j], h.time, "m/s²",
                                                  f"{vout_name} {vout_dof} acceleration")
    return outputs, impact


@dataclass
class _Forces:
    """The force outputs of a run (``vbgen simulate``'s ``force``, ``force_static`` and
    ``force_dead``): one column per quantity ``<name>.<component>``."""

    time: Any
    names: list
    units: list
    kinds: list
    labels: list
    dynamic: Any        # (time, quantity): dead load + vehicles
    static: Any         # the static companion, the same form
    dead: Any           # (quantity,)

    def column(self, name: str) -> int:
        return self.names.index(name)

    def subset(self, cols) -> _Forces:
        cols = list(cols)
        return _Forces(self.time, [self.names[j] for j in cols], [self.units[j] for j in cols],
                       [self.kinds[j] for j in cols], [self.labels[j] for j in cols],
                       self.dynamic[:, cols], self.static[:, cols], self.dead[cols])


def _force_histories(src) -> _Forces | None:
    """The force outputs of ``vbgen simulate``'s dataset (None if the scenario has none; the
    case study always has the static companion)."""
    if "force" not in src or "force_static" not in src:
        return None
    return _Forces(np.asarray(src["time"].values), [str(x) for x in src["force_output"].values],
                   [str(x) for x in src["force_output_unit"].values],
                   [str(x) for x in src["force_output_kind"].values],
                   [str(x) for x in src["force_output_location"].values],
                   np.asarray(src["force"].values), np.asarray(src["force_static"].values),
                   np.asarray(src["force_dead"].values, float))


def _member_info(data: dict, base_dir) -> dict:
    """Per stay (element id of the ``stays`` member output): its given tension T0 (N) and the
    x (m) of its deck end (the lower node), from the bridge model the run used (shared, already
    loaded); {} if the bridge cannot be read here."""
    from ..errors import InputError

    try:
        model = load_model(str(Path(base_dir) / str(data["bridge"])))
    except (InputError, OSError, KeyError, TypeError):   # only labels: the run has read it
        return {}
    members = (data.get("outputs") or {}).get("members") or []
    ids = [str(e) for m in members if isinstance(m, dict) and m.get("name") == STAY_MEMBER
           for e in (m.get("elements") or [])]
    index = {str(k): i for i, k in enumerate(model.elements.ids)}
    info = {}
    for eid in ids:
        e = index.get(eid)
        if e is None:
            continue
        n1, n2 = (int(n) for n in model.elements.nodes[e])
        low = n1 if model.nodes.xyz[n1, 2] < model.nodes.xyz[n2, 2] else n2
        info[eid] = {"T0": float(model.elements.props["tension"][e]),
                     "deck_x": float(model.nodes.xyz[low, 0])}
    return info


def _force_entry(q, qs, dead: float, t) -> dict:
    """A force quantity over the run: the dead-load value; the dynamic history's max, min and
    range (max − min, the range of the vehicles' part); the vehicles' part's extremes and
    R_d = max |q − dead| with its time; the same of the static companion (R_s); and the impact
    factor of eq. (37) on the vehicles' part, I = (R_d − R_s)/R_s
    (:func:`vbgen.study.force_results.live_impact_factor`)."""
    from .force_results import live_impact_factor

    q, qs = np.asarray(q, float), np.asarray(qs, float)
    ok, oks = np.isfinite(q), np.isfinite(qs)
    if not ok.any() or not oks.any():
        return {"dead": float(dead), "R_d": math.nan, "R_s": math.nan, "I": math.nan}
    live, slive = q[ok] - dead, qs[oks] - dead
    k = int(np.argmax(np.abs(live)))
    return {"dead": float(dead), "max": float(q[ok].max()), "min": float(q[ok].min()),
            "range": float(q[ok].max() - q[ok].min()),
            "live_max": float(live.max()), "live_min": float(live.min()),
            "R_d": float(abs(live[k])), "t_at_R_d": float(np.asarray(t)[ok][k]),
            "static_max": float(qs[oks].max()), "static_min": float(qs[oks].min()),
            "static_range": float(qs[oks].max() - qs[oks].min()),
            "static_live_max": float(slive.max()), "static_live_min": float(slive.min()),
            "R_s": float(np.max(np.abs(slive))), "I": live_impact_factor(q, qs, dead)}


def force_row_history(forces: _Forces, terms) -> tuple | None:
    """(dynamic, static, dead) of the sum Σ c·q of a :data:`FORCE_ROWS` row; None if a
    quantity is missing."""
    try:
        cols = [(forces.column(name), c) for name, c in terms]
    except ValueError:
        return None
    q = sum(c * forces.dynamic[:, j] for j, c in cols)
    qs = sum(c * forces.static[:, j] for j, c in cols)
    return q, qs, float(sum(c * forces.dead[j] for j, c in cols))


def _case_forces(forces: _Forces | None, info: dict) -> tuple[dict, dict]:
    """(per row of :data:`FORCE_ROWS` the run has: :func:`_force_entry` with its quantity,
    unit and place; per stay of the ``stays`` member output: the same, with T0 and the deck
    anchor's x)."""
    if forces is None:
        return {}, {}
    rows = {}
    for key, (label, unit, where, terms) in FORCE_ROWS.items():
        hist = force_row_history(forces, terms)
        if hist is not None:
            rows[key] = {"quantity": label, "unit": unit, "where": where,
                         **_force_entry(*hist, forces.time)}
    stays = {}
    prefix = f"{STAY_MEMBER}:"
    for j, name in enumerate(forces.names):
        if name.startswith(prefix) and name.endswith(".N"):
            eid = name[len(prefix):-2]
            stays[eid] = {**info.get(eid, {}),
                          **_force_entry(forces.dynamic[:, j], forces.static[:, j],
                                         forces.dead[j], forces.time)}
    return rows, stays


def _kept_forces(forces: _Forces | None, stays: dict) -> _Forces | None:
    """The force histories response.nc keeps: every quantity but the stays beyond the
    :data:`STAY_HISTORIES_KEPT` with the largest range."""
    if forces is None:
        return None
    ranked = sorted(stays, key=lambda e: -np.nan_to_num(stays[e].get("range", math.nan),
                                                         nan=-1.0))
    kept = {f"{STAY_MEMBER}:{e}.N" for e in ranked[:STAY_HISTORIES_KEPT]}
    stay_names = {f"{STAY_MEMBER}:{e}.N" for e in stays}
    return forces.subset(j for j, n in enumerate(forces.names) if n not in stay_names or n in kept)


def case_run(scenario: dict, base_dir: str) -> CaseResults:
    """Run function of the form a sweep takes (``vbgen sweep --run-fn
    vbgen.study.casestudy:case_run``)."""
    return run_scenario(scenario, base_dir, file=str(Path(base_dir) / "scenario.yaml"))


# ----------------------------------------------------------------------------------------------
# stage 3: the study, tables
# ----------------------------------------------------------------------------------------------
def _store(outdir: Path, run, res: CaseResults, elapsed: float) -> dict:
    from ..outdir import staged
    from .sweep import run_dir

    # written beside runs/<id>/ and renamed into place: runs/<id>/ is always one whole run
    with staged(run_dir(outdir, run.run_id)) as folder:
        return _write_run_files(folder, run, res, elapsed)


def _write_run_files(folder: Path, run, res: CaseResults, elapsed: float) -> dict:
    from ..atomic import write_atomic
    from .netcdf import netcdf4_bytes
    from .provenance import copy_inputs, label_run
    from .sweep import _json_safe

    copy_inputs(res.summary.get("provenance"), folder)   # inputs/: what `vbgen rerun` runs
    # a length-1 run dimension, labelled by run id and axis values (docs/provenance.md)
    ds = label_run(res.dataset, run.run_id, run.inputs, run.index)
    write_atomic(folder / "response.nc", netcdf4_bytes(ds))
    write_atomic(folder / "summary.json", json.dumps(_json_safe(res.summary), indent=2) + "\n")
    write_atomic(folder / "scenario.json", json.dumps(_json_safe(run.scenario), indent=2) + "\n")
    status = "complete" if res.summary.get("complete") else "incomplete"
    record = {"run_id": run.run_id, "index": run.index, "status": status, "inputs": run.inputs,
              "elapsed_s": elapsed, "summary": res.summary}
    write_atomic(folder / "run.json", json.dumps(_json_safe(record), indent=2) + "\n")
    return record


def run_study(study: Path, outdir: Path, *, solver: str | None = None, say=print,
              overwrite: bool = False) -> dict:
    """Run every run of the study not yet complete in ``outdir``, then tables and figures.

    ``outdir`` is the study's own (:func:`vbgen.outdir.open_resumable`: new, empty, or this
    study's folder, resumed); ``overwrite`` starts afresh. A run interrupted by Ctrl-C or
    SIGTERM is stored with its results so far (marked incomplete; the next call runs it
    again) and the KeyboardInterrupt goes on: the study stops there.
    """
    from ..outdir import check, open_resumable
    from .results import was_interrupted
    from .sweep import load_record

    t0 = time.perf_counter()
    check(outdir, "outdir", "casestudy", source=study, overwrite=overwrite)
    spec, runs, base = load_study(study)
    outdir = open_resumable(outdir, "casestudy", source=study, overwrite=overwrite)
    records = []
    for r in runs:
        rec = load_record(outdir, r.run_id)
        if rec is not None and solver and rec["summary"].get("solver") != solver:
            rec = None   # stored with another solver: run it again with the one asked for
        if rec is None:
            label = ", ".join(f"{k} {v}" for k, v in r.inputs.items())
            say(f"run {r.index + 1}/{len(runs)} ({label}) ...")
            t1 = time.perf_counter()

            def progress(k, n, _t=t1):
                say(f"  step {k}/{n} ({time.perf_counter() - _t:.0f} s)")

            res = run_scenario(r.scenario, spec.base_dir, file=base.file, solver=solver,
                               progress=progress)
            if "provenance" in res.summary:
                from .provenance import set_attrs, sweep_info
                res.summary["provenance"]["sweep"] = sweep_info(
                    str(study), r.run_id, r.index, r.inputs, base_file=spec.base_file)
                set_attrs(res.dataset, res.summary["provenance"])
            rec = _store(outdir, r, res, time.perf_counter() - t1)
            if was_interrupted(res.summary):
                raise KeyboardInterrupt
            say(f"  done in {rec['elapsed_s']:.1f} s")
        records.append(rec)
    datasets = {}
    import xarray as xr

    from .provenance import without_run
    from .sweep import run_dir
    for r, rec in zip(runs, records):
        with xr.open_dataset(run_dir(outdir, r.run_id) / "response.nc", engine="h5netcdf") as ds:
            datasets[r.run_id] = without_run(ds.load())
    report = write_outputs(outdir, spec, runs, records, datasets, base)
    report["wall_time_s"] = time.perf_counter() - t0
    report["runs_total"] = len(runs)
    report["runs_complete"] = sum(rec["status"] == "complete" for rec in records)
    from ..atomic import write_atomic
    from .sweep import _json_safe
    write_atomic(outdir / "summary.json", json.dumps(_json_safe(
        {k: v for k, v in report.items() if k != "table2_text"}), indent=2) + "\n")
    return report


def _stats(values):
    import numpy as np

    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], float)
    if v.size == 0:
        return {"n": 0, "mean": math.nan, "std": math.nan, "min": math.nan, "max": math.nan}
    return {"n": int(v.size), "mean": float(v.mean()),
            "std": float(v.std(ddof=1)) if v.size > 1 else 0.0,
            "min": float(v.min()), "max": float(v.max())}


#: Table 2 row → how one run gives it: the larger of points A and B (the paper lists one value
#: per row for "the bridge responses at points A and B").
_ROW_OUTPUTS = {
    "deck_vertical_displacement": ("uz", ""),
    "deck_vertical_acceleration": ("uz", ".acceleration"),
    "deck_torsional_displacement": ("section_rotation", ""),
    "deck_torsional_acceleration": ("section_rotation", ".acceleration"),
}


def _speed_kmh(rec: dict) -> int | None:
    """A run's speed in whole km/h: its summary's (:func:`run_scenario` writes it whatever the
    axis was: speeds, speeds_kmh, or none), else its speed_kmh input; None if neither."""
    speed = rec["summary"].get("speed_kmh", rec["inputs"].get("speed_kmh"))
    try:
        return int(round(float(speed)))
    except (TypeError, ValueError, OverflowError):
        return None


def table2(records: list[dict], points: list[str]) -> list[dict]:
    """Table 2 rows: per response and speed, mean / std / min / max over the realisations,
    the paper's value and the ratio mean/paper; also the carriageway rx for reference."""
    rows = []
    by_speed: dict[int, list[dict]] = {}
    for rec in records:
        if rec["status"] != "complete":
            continue
        by_speed.setdefault(_speed_kmh(rec), []).append(rec["summary"]["outputs"])
    rows_def = dict(PAPER_TABLE2)
    rows_def["carriageway_rx"] = ("Carriageway rotation rx (not in the paper)", "rad", (None,) * 3)
    rows_def["carriageway_rx_acceleration"] = ("Carriageway rx acceleration (not in the paper)",
                                               "rad/s²", (None,) * 3)
    for key, (label, unit, paper) in rows_def.items():
        for k, speed in enumerate(PAPER_SPEEDS_KMH):
            outs = by_speed.get(speed, [])
            vals, where = [], []
            for o in outs:
                if key.startswith("vehicle"):
                    name = "vehicle.z" + (".acceleration" if "acceleration" in key else "")
                    vals.append(o.get(name, {}).get("max_abs"))
                    continue
                if key.startswith("carriageway"):
                    comp, suffix = "rx", (".acceleration" if "acceleration" in key else "")
                else:
                    comp, suffix = _ROW_OUTPUTS[key]
                cand = [(o.get(f"{p}.{comp}{suffix}", {}).get("max_abs", math.nan), p) for p in points]
                best = max(cand, key=lambda c: c[0])
                vals.append(best[0])
                where.append(best[1])
            st = _stats(vals)
            ref = paper[k]
            rows.append({"response": label, "key": key, "unit": unit, "speed_kmh": speed,
                         "n": st["n"], "mean": st["mean"], "std": st["std"], "min": st["min"],
                         "max": st["max"], "paper": ref,
                         "ratio": (st["mean"] / ref) if ref else None,
                         "at": "/".join(sorted(set(where))) if where else ""})
    return rows


def impact_factors(records: list[dict], point: str = "B") -> list[dict]:
    """Eq. (37) per speed at ``point``: R_d, R_s, I per run → mean/std, beside the paper's."""
    rows = []
    for k, speed in enumerate(PAPER_SPEEDS_KMH):
        recs = [r for r in records if r["status"] == "complete"
                and _speed_kmh(r) == speed]
        rd = [r["summary"]["outputs"][f"{point}.uz"]["max_abs"] for r in recs]
        rs = [r["summary"]["outputs"][f"{point}.uz.static"]["max_abs"] for r in recs]
        ii = [(a - b) / b for a, b in zip(rd, rs)]
        s_rd, s_rs, s_i = _stats(rd), _stats(rs), _stats(ii)
        rows.append({"point": point, "speed_kmh": speed, "n": s_i["n"], "R_d_mean": s_rd["mean"],
                     "R_d_std": s_rd["std"], "R_s": s_rs["mean"], "I_mean": s_i["mean"],
                     "I_std": s_i["std"], "I_min": s_i["min"], "I_max": s_i["max"],
                     "I_paper": PAPER_IMPACT_B[k] if point == "B" else None,
                     "I_difference": (s_i["mean"] - PAPER_IMPACT_B[k]) if point == "B" else None})
    return rows


def _complete_by_speed(records: list[dict]) -> dict[int, list[dict]]:
    """The complete runs' summaries by speed (km/h), speeds ascending."""
    by_speed: dict[int, list[dict]] = {}
    for rec in records:
        if rec["status"] == "complete" and _speed_kmh(rec) is not None:
            by_speed.setdefault(_speed_kmh(rec), []).append(rec["summary"])
    return dict(sorted(by_speed.items()))


def force_table(records: list[dict]) -> list[dict]:
    """The force rows beside Table 2: per :data:`FORCE_ROWS` row and speed, over the
    realisations, R_s (the static companion's largest vehicles' part), R_d (the dynamic one)
    and I of eq. (37) as mean / std / min / max, the mean extremes of the vehicles' part and
    the dead-load value. The paper gives none of them (``paper`` is None)."""
    rows = []
    for key in FORCE_ROWS:
        for speed, sums in _complete_by_speed(records).items():
            runs = [s["forces"]["rows"][key] for s in sums
                    if key in (s.get("forces") or {}).get("rows", {})]
            if not runs:
                continue
            rd, rs, ii = (_stats([r.get(k) for r in runs]) for k in ("R_d", "R_s", "I"))
            mean = {k: _stats([r.get(k) for r in runs])["mean"]
                    for k in ("dead", "live_max", "live_min", "static_live_max", "static_live_min")}
            rows.append({"key": key, "quantity": runs[0]["quantity"], "where": runs[0]["where"],
                         "unit": runs[0]["unit"], "speed_kmh": speed, "n": ii["n"],
                         "dead": mean["dead"], "R_s": rs["mean"], "R_d_mean": rd["mean"],
                         "R_d_std": rd["std"], "R_d_min": rd["min"], "R_d_max": rd["max"],
                         "live_max_mean": mean["live_max"], "live_min_mean": mean["live_min"],
                         "static_live_max": mean["static_live_max"],
                         "static_live_min": mean["static_live_min"],
                         "I_mean": ii["mean"], "I_std": ii["std"], "I_min": ii["min"],
                         "I_max": ii["max"], "paper": None})
    return rows


#: The spans on either side of each tower, for the stay ids of examples/ting_kau/bridge.yaml
#: (S<tower><W|E side of it><N|S carriageway><I|O cable plane><k, 00 nearest the tower>).
_SPANS = {("0", "W"): "Ting Kau side span", ("0", "E"): "448 m span", ("1", "W"): "448 m span",
          ("1", "E"): "475 m span", ("2", "W"): "475 m span", ("2", "E"): "Tsing Yi side span"}


def _stay_words(eid: str) -> str:
    """Where a stay is, in words ('' for an id of another form)."""
    import re

    m = re.fullmatch(r"S([012])([WE])([NS])([IO])(\d\d)", eid)
    if m is None:
        return ""
    t, side, cw, plane, k = m.groups()
    return (f"{_TOWERS[int(t)][1]} tower, {_SPANS[(t, side)]}, {'north' if cw == 'N' else 'south'} "
            f"{'inner' if plane == 'I' else 'outer'} plane, no. {int(k) + 1} from the tower")


def stay_table(records: list[dict], listed: int = STAYS_LISTED) -> list[dict]:
    """Per speed, the ``listed`` stays with the largest mean range (max − min of the axial
    force over the run) over the realisations: the range's mean / std / min / max, the static
    companion's range, their ratio, and I of eq. (37), with T0, the dead-load tension and the
    deck anchor's x."""
    rows = []
    for speed, sums in _complete_by_speed(records).items():
        per = [s.get("forces", {}).get("stays", {}) for s in sums]
        ids = sorted(set().union(*per)) if per else []
        mean_range = {e: _stats([p.get(e, {}).get("range") for p in per])["mean"] for e in ids}
        ranked = sorted((e for e in ids if math.isfinite(mean_range[e])),
                        key=lambda e: -mean_range[e])
        for rank, eid in enumerate(ranked[:listed], 1):
            runs = [p[eid] for p in per if eid in p]
            rg, srg, ii = (_stats([r.get(k) for r in runs]) for k in ("range", "static_range", "I"))
            dead = _stats([r.get("dead") for r in runs])["mean"]
            rows.append({"speed_kmh": speed, "rank": rank, "stay": eid, "where": _stay_words(eid),
                         "deck_x": runs[0].get("deck_x"), "T0": runs[0].get("T0"), "dead": dead,
                         "n": rg["n"], "range_mean": rg["mean"], "range_std": rg["std"],
                         "range_min": rg["min"], "range_max": rg["max"],
                         "static_range": srg["mean"],
                         "range_ratio": rg["mean"] / srg["mean"] if srg["mean"] else None,
                         "I_mean": ii["mean"], "I_std": ii["std"], "I_min": ii["min"],
                         "I_max": ii["max"], "paper": None})
    return rows


def _fmt(x, digits=4):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "—"
    return f"{x:.{digits}g}"


def _write_csv(path: Path, rows: list[dict]) -> None:
    import csv
    import io

    from ..atomic import write_atomic

    buf = io.StringIO()
    if rows:
        w = csv.DictWriter(buf, fieldnames=list(rows[0]), lineterminator="\n")
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if v is None else v) for k, v in r.items()})
    write_atomic(path, buf.getvalue())


def table2_markdown(rows: list[dict], impact: list[dict]) -> str:
    """Table 2 and the impact factors as Markdown: vbgen mean ± std (min–max) beside the paper."""
    lines = ["| response | unit | speed (km/h) | vbgen mean ± std (min – max), n | paper | vbgen/paper |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['response']} | {r['unit']} | {r['speed_kmh']} | "
                     f"{_fmt(r['mean'])} ± {_fmt(r['std'], 2)} ({_fmt(r['min'])} – {_fmt(r['max'])}), "
                     f"{r['n']}{' at ' + r['at'] if r['at'] else ''} | {_fmt(r['paper'])} | "
                     f"{_fmt(r['ratio'], 3)} |")
    lines += ["", "| point (impact factor I, eq. 37) | speed (km/h) | R_s (m) | R_d (m) | vbgen I mean ± std "
              "(min – max) | paper | difference |", "|---|---|---|---|---|---|---|"]
    for r in impact:
        lines.append(f"| {r['point']} | {r['speed_kmh']} | {_fmt(r['R_s'])} | {_fmt(r['R_d_mean'])} | "
                     f"{_fmt(r['I_mean'], 3)} ± {_fmt(r['I_std'], 2)} ({_fmt(r['I_min'], 3)} – "
                     f"{_fmt(r['I_max'], 3)}) | {_fmt(r['I_paper'], 3)} | {_fmt(r['I_difference'], 2)} |")
    return "\n".join(lines) + "\n"


#: How table2.md shows a force unit (forces.csv and summary.json keep N and N·m).
_SHOWN_UNIT = {"N·m": ("MN·m", 1e-6), "N": ("kN", 1e-3)}


def forces_markdown(rows: list[dict], stays: list[dict]) -> str:
    """The force rows (:data:`FORCE_ROWS_SHOWN`) and the stay ranges as Markdown, with the
    statement that the paper gives none of them."""
    if not rows and not stays:
        return ""
    intro = ("Guo & Xu (2001) give no section forces, reactions or stay forces: there is no "
             "paper value to compare these with (the paper column is empty). vbgen: mean ± std "
             "(min – max) over the realisations, n runs. Only the vehicles' part (the dead load "
             "is not amplified): R_s is the static companion's largest absolute vehicles' part "
             "over the passage, R_d the dynamic run's, I = (R_d − R_s)/R_s (eq. 37). Moments "
             "sagging positive; reactions upward on the deck (bearings, end piers) or on the "
             "tower (foundations) positive. Every girder's moment, the dead-load values and the "
             "signed extremes: forces.csv; the stays: stay_ranges.csv.")
    header = ("| quantity | where | speed (km/h) | R_s | R_d mean ± std (min – max), n | vehicles' "
              "part min … max (mean) | I mean ± std (min – max) | paper |")
    lines = ["## Section forces, reactions and stay ranges (not in the paper)", "", intro, "",
             header, "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if r["key"] not in FORCE_ROWS_SHOWN:
            continue
        unit, f = _SHOWN_UNIT.get(r["unit"], (r["unit"], 1.0))
        lines.append(
            f"| {r['quantity']} ({unit}) | {r['where']} | {r['speed_kmh']} | {_fmt(r['R_s'] * f)} | "
            f"{_fmt(r['R_d_mean'] * f)} ± {_fmt(r['R_d_std'] * f, 2)} ({_fmt(r['R_d_min'] * f)} – "
            f"{_fmt(r['R_d_max'] * f)}), {r['n']} | {_fmt(r['live_min_mean'] * f)} … "
            f"{_fmt(r['live_max_mean'] * f)} | {_fmt(r['I_mean'], 3)} ± {_fmt(r['I_std'], 2)} "
            f"({_fmt(r['I_min'], 3)} – {_fmt(r['I_max'], 3)}) | — |")
    if stays:
        intro = (f"Stays with the largest range of the axial force (max − min over the run, kN), "
                 f"the {STAYS_LISTED} largest per speed by their mean over the realisations; the "
                 "static companion's range, the ratio of the two, and I of eq. (37) on the stay's "
                 "vehicles' part. T0: the stay's given tension (bridge.yaml).")
        header = ("| speed (km/h) | rank | stay | where | deck x (m) | T0 (kN) | range mean ± std "
                  "(min – max), n | static range | ratio | I mean ± std (min – max) | paper |")
        lines += ["", intro, "", header, "|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in stays:
            t0 = r["T0"] * 1e-3 if r["T0"] is not None else None
            lines.append(
                f"| {r['speed_kmh']} | {r['rank']} | {r['stay']} | {r['where']} | {_fmt(r['deck_x'], 5)} | "
                f"{_fmt(t0)} | {_fmt(r['range_mean'] * 1e-3)} ± {_fmt(r['range_std'] * 1e-3, 2)} "
                f"({_fmt(r['range_min'] * 1e-3)} – {_fmt(r['range_max'] * 1e-3)}), {r['n']} | "
                f"{_fmt(r['static_range'] * 1e-3)} | {_fmt(r['range_ratio'], 4)} | "
                f"{_fmt(r['I_mean'], 3)} ± {_fmt(r['I_std'], 2)} ({_fmt(r['I_min'], 3)} – "
                f"{_fmt(r['I_max'], 3)}) | — |")
    return "\n".join(lines) + "\n"


def write_force_tables(outdir: Path, records: list[dict]) -> tuple[dict, str]:
    """forces.csv and stay_ranges.csv (:func:`force_table`, :func:`stay_table`); returns the
    study report's ``forces`` entry and the Markdown that table2.md appends ({} and '' when the
    runs have no force outputs: nothing is written)."""
    frows, srows = force_table(records), stay_table(records)
    if not frows and not srows:
        return {}, ""
    _write_csv(outdir / "forces.csv", frows)
    _write_csv(outdir / "stay_ranges.csv", srows)
    report = {"note": "not in the paper: Guo & Xu (2001) give no section forces, reactions or "
                      "stay forces", "rows": frows, "stays": srows,
              "definitions": {k: {"quantity": v[0], "unit": v[1], "where": v[2],
                                  "terms": [list(t) for t in v[3]]}
                              for k, v in FORCE_ROWS.items()}}
    return report, "\n" + forces_markdown(frows, srows)


def _force_impacts(summary: dict) -> dict:
    """A run's impact factor per force row ({} without force outputs)."""
    return {k: v.get("I") for k, v in (summary.get("forces") or {}).get("rows", {}).items()}


def write_outputs(outdir: Path, spec, all_runs, all_records, datasets, base: StudyBase) -> dict:
    """Tables, figures and the study report (returned; ``run_study`` writes summary.json).
    Table 2, the impact factors, the force tables and the figures are of the study's own runs;
    with ``also:`` run sets the contact-model table compares them (:func:`write_contact_tables`)."""
    from ..atomic import write_atomic

    n_main = len(all_runs) if base.main_runs is None else base.main_runs
    runs, records = all_runs[:n_main], all_records[:n_main]
    points = [p[0] for p in base.points]
    rows = table2(records, points)
    # every section point of the scenario, B first (the paper gives its impact factors at B);
    # Table 2's text shows the first
    order = sorted(points, key=lambda p: p != "B")
    imp = [row for p in order for row in impact_factors(records, p)]
    _write_csv(outdir / "table2.csv", rows)
    _write_csv(outdir / "impact_factors.csv", imp)
    md = table2_markdown(rows, [r for r in imp if r["point"] == order[0]])
    lifts = [(r.inputs, rec["summary"].get("lift_off_events", 0)) for r, rec in zip(runs, records)
             if rec["status"] == "complete" and rec["summary"].get("lift_off_events")]
    if lifts:
        md += ("\nLift-off (a tyre's total contact force turned tensile; the linear contact model "
               "no longer holds there): " + "; ".join(
                   f"{', '.join(f'{k} {v}' for k, v in inp.items())}: {n} events"
                   for inp, n in lifts) + "\n")
    forces, forces_md = write_force_tables(outdir, records)
    md += forces_md
    contact, contact_md = write_contact_tables(outdir, all_runs, all_records, base)
    md += contact_md
    write_atomic(outdir / "table2.md", "# Table 2: maximum responses (vbgen vs Guo & Xu 2001)\n\n" + md)
    figs, profile_stats = write_figures(outdir, runs, records, datasets, base)
    return {"study": spec.file, "table2": rows, "impact_factors": imp, "forces": forces,
            **({"contact_models": contact} if contact else {}),
            "figures": figs, "road_profiles": profile_stats,
            "runs": [{"run_id": r.run_id, "inputs": r.inputs, "status": rec["status"],
                      "contact": _variant(r.scenario)[0], "set": "study" if i < n_main else "also",
                      "elapsed_s": rec.get("elapsed_s"),
                      "impact_factors": rec["summary"].get("impact_factors"),
                      "force_impact_factors": _force_impacts(rec["summary"]),
                      "lift_off_events": rec["summary"].get("lift_off_events"),
                      "min_contact_force_N": rec["summary"].get("min_contact_force_N"),
                      "warnings": rec["summary"].get("warnings", [])[:3]}
                     for i, (r, rec) in enumerate(zip(all_runs, all_records))],
            "table2_text": md}


def _variant(scenario: dict) -> tuple[str, str]:
    """(tyre contact model, integrator as 'method, Δt = dt s') of a run's scenario; the
    scenario loader's defaults where it gives none (linear, Wilson-θ)."""
    c = scenario.get("contact", "linear")
    model = str(c.get("model", "linear") if isinstance(c, dict) else c)
    integ = scenario.get("integrator") if isinstance(scenario.get("integrator"), dict) else {}
    dt, method = integ.get("dt"), str(integ.get("method", "wilson"))
    return model, (f"{method}, Δt = {float(dt):g} s"
                   if isinstance(dt, (int, float)) and not isinstance(dt, bool) else method)


def _contact_quantities(base: StudyBase) -> list[tuple[str, str, str]]:
    """The rows of contact_models.csv: (key, quantity, unit). Deck maxima at every section
    point as Table 2 reads them, eq. (37) there, the vehicle output, the tyre forces' extremes
    over the whole run and the contact events."""
    rows = []
    for p in (b[0] for b in base.points):
        rows += [(f"{p}.uz", f"deck vertical displacement at {p}", "m"),
                 (f"{p}.uz.acceleration", f"deck vertical acceleration at {p}", "m/s²"),
                 (f"{p}.section_rotation", f"deck torsional displacement at {p}", "rad"),
                 (f"{p}.section_rotation.acceleration", f"deck torsional acceleration at {p}",
                  "rad/s²"),
                 (f"I_{p}", f"impact factor at {p}, eq. (37)", "1")]
    name, dof = base.vehicle_output
    if name:
        rows += [("vehicle.z", f"vehicle vertical displacement ({name} {dof})", "m"),
                 ("vehicle.z.acceleration", f"vehicle vertical acceleration ({name} {dof})", "m/s²")]
    return rows + [
        ("contact_force_max", "largest tyre contact force (every tyre, whole run)", "N"),
        ("contact_force_min", "smallest tyre contact force (every tyre, whole run)", "N"),
        ("lift_off_events", "tyre forces turning tensile (linear: lift-off warnings)", "1"),
        ("separations", "separations (unilateral: a tyre leaves the road)", "1"),
        ("landings", "landings (unilateral)", "1"),
        ("longest_flight_s", "longest flight of a tyre (unilateral)", "s"),
        ("largest_landing_force_N", "largest landing force, first peak (unilateral)", "N")]


def _contact_values(summary: dict) -> dict:
    """One run's values of :func:`_contact_quantities`, from its summary (None where the run
    has none: the unilateral events of a linear run)."""
    out = {k: v.get("max_abs") for k, v in summary.get("outputs", {}).items()}
    out.update({f"I_{p}": v for p, v in summary.get("impact_factors", {}).items()})
    out["contact_force_max"] = summary.get("max_contact_force_N")
    out["contact_force_min"] = summary.get("min_contact_force_N")
    out["lift_off_events"] = summary.get("lift_off_events")
    c = summary.get("contact") or {}
    if c.get("model") == "unilateral":
        out.update({k: c.get(k) for k in ("separations", "landings", "longest_flight_s",
                                          "largest_landing_force_N")})
    return out


def contact_table(runs, records, base: StudyBase) -> list[dict]:
    """Per quantity (:func:`_contact_quantities`), speed of the ``also:`` runs and variant
    (tyre contact model and integrator, :func:`_variant`): mean / std / min / max over the
    complete runs, the study's own runs at that speed included. [] without ``also:`` runs."""
    n_main = len(runs) if base.main_runs is None else base.main_runs
    speeds = sorted({_speed_kmh(rec) for rec in records[n_main:]} - {None})
    groups: dict[tuple, list[dict]] = {}
    for r, rec in zip(runs, records):
        if rec["status"] == "complete" and _speed_kmh(rec) in speeds:
            vals = _contact_values(rec["summary"])
            groups.setdefault((_speed_kmh(rec), *_variant(r.scenario)), []).append(vals)
    variants = list(dict.fromkeys(_variant(r.scenario) for r in runs))
    rows = []
    for key, label, unit in _contact_quantities(base):
        for speed in speeds:
            for model, integ in variants:
                vals = groups.get((speed, model, integ))
                if vals is None:
                    continue
                st = _stats([v.get(key) for v in vals])
                rows.append({"key": key, "quantity": label, "unit": unit, "speed_kmh": speed,
                             "contact": model, "integrator": integ, "runs": len(vals), **st})
    return rows


def contact_markdown(rows: list[dict]) -> str:
    """The contact-model table as Markdown: one column per variant, forces in kN."""
    variants = list(dict.fromkeys((r["contact"], r["integrator"]) for r in rows))
    cells: dict[tuple, dict] = {(r["key"], r["speed_kmh"], r["contact"], r["integrator"]): r
                                for r in rows}
    intro = ("The study's `also:` runs beside its own at the same speeds (not in the paper; "
             "docs/contact.md, docs/case_study.md). Per variant (tyre contact model, "
             "integrator): mean ± std (min – max), n over the complete runs; — where a "
             "variant has no such value (the unilateral events of a linear run).")
    lines = ["## Tyre contact models (not in the paper)", "", intro, "",
             "| quantity | speed (km/h) | " + " | ".join(f"{m} contact, {i}" for m, i in variants) + " |",
             "|---|---|" + "---|" * len(variants)]
    for key, speed in dict.fromkeys((r["key"], r["speed_kmh"]) for r in rows):
        first = next(r for r in rows if r["key"] == key)
        unit, f = _SHOWN_UNIT.get(first["unit"], (first["unit"], 1.0))
        shown = []
        for m, i in variants:
            c = cells.get((key, speed, m, i))
            shown.append("" if c is None else "—" if not c["n"] else
                         f"{_fmt(c['mean'] * f)} ± {_fmt(c['std'] * f, 2)} ({_fmt(c['min'] * f)} – "
                         f"{_fmt(c['max'] * f)}), {c['n']}")
        lines.append(f"| {first['quantity']} ({unit}) | {speed} | " + " | ".join(shown) + " |")
    return "\n".join(lines) + "\n"


def write_contact_tables(outdir: Path, runs, records, base: StudyBase) -> tuple[dict, str]:
    """contact_models.csv (:func:`contact_table`); the study report's ``contact_models`` entry
    and the Markdown table2.md appends ({} and '' without ``also:`` runs: nothing written)."""
    rows = contact_table(runs, records, base)
    if not rows:
        return {}, ""
    _write_csv(outdir / "contact_models.csv", rows)
    report = {"note": "not in the paper: the study's also: runs (another tyre contact model) "
                      "beside its own at the same speeds", "rows": rows,
              "quantities": {k: {"quantity": q, "unit": u} for k, q, u in _contact_quantities(base)}}
    return report, "\n" + contact_markdown(rows)


# ----------------------------------------------------------------------------------------------
# stage 4: figures
# ----------------------------------------------------------------------------------------------
def _figure_run(runs, records, speed=40):
    """The run the time-history figures show: the given speed, lowest seed, complete."""
    cand = [(r.inputs.get("seed", 0), r, rec) for r, rec in zip(runs, records)
            if rec["status"] == "complete" and int(round(r.inputs.get("speed_kmh", -1))) == speed]
    if not cand:
        cand = [(r.inputs.get("seed", 0), r, rec) for r, rec in zip(runs, records)
                if rec["status"] == "complete"]
    return min(cand, key=lambda c: c[0])[1] if cand else None


def write_figures(outdir: Path, runs, records, datasets, base: StudyBase):
    """Figures 4-9 (PNG) and the statistics of the road profiles shown in Figure 4 (drawn
    without pyplot, the backend untouched: :mod:`vbgen.study.plotkit`)."""
    from ..atomic import write_atomic
    from .plotkit import new_figure, png_bytes

    written = []

    def save(fig, name):
        write_atomic(outdir / name, png_bytes(fig))   # whole or not at all, mode per umask
        written.append(name)

    stats = _figure4_road_profiles(new_figure, save, runs, base)
    fr = _figure_run(runs, records)
    if fr is None:
        return written, stats
    ds = datasets[fr.run_id]
    label = f"{fr.inputs.get('speed_kmh')} km/h, seed {fr.inputs.get('seed')}"

    def two(name, disp, acc, dlab, alab, title, static=None):
        _two_panel_figure(new_figure, save, ds["time"].values, label, name, disp, acc, dlab,
                          alab, title, static, ds=ds)

    bd, ba, st = ds["bridge_displacement"], ds["bridge_acceleration"], ds["static_displacement"]
    for p, fig_name, torsion_name in (("A", "figure5_point_A_vertical.png", "figure7_section_A_torsion.png"),
                                      ("B", "figure6_point_B_vertical.png", "figure8_section_B_torsion.png")):
        if f"{p}.uz" not in list(ds["output"].values):
            continue
        two(fig_name, bd.sel(output=f"{p}.uz"), ba.sel(output=f"{p}.uz"), "w (m)", "ẅ (m/s²)",
            f"Vertical response of the deck at point {p}", st.sel(output=f"{p}.uz"))
        # the rotations are over rotation_output (_case_dataset)
        rot = {"rotation_output": f"{p}.section_rotation"}
        two(torsion_name, ds["bridge_rotation"].sel(rot),
            ds["bridge_angular_acceleration"].sel(rot), "θ (rad)", "θ̈ (rad/s²)",
            f"Torsion of section {p}, (w_N − w_S)/(y_N − y_S)", ds["static_rotation"].sel(rot))
    name, dof = base.vehicle_output
    from .netcdf import dof_history
    try:
        z, zdd = (dof_history(ds, q, f"{name}/{dof}") for q in ("displacement", "acceleration"))
    except KeyError:
        z = zdd = None
    if name and z is not None:
        two("figure9_tractor_vertical.png", z, zdd, "z (m)", "z̈ (m/s²)",
            f"Vertical response of the tractor of {name}")
    return written, stats


def _figure4_road_profiles(new_figure, save, runs, base: StudyBase) -> dict:
    """Figure 4: the profile of every distinct roughness block of the runs (five seeds in
    study.yaml) and, when there are several, their average (what the paper's Fig. 4 shows);
    returns their statistics (standard deviations, variance ratio of the average)."""
    from ..road.roughness import build_profile, roughness_spec_from_dict

    blocks = []
    for r in runs:
        blk = r.scenario.get("roughness") or base.roughness
        if blk not in blocks:
            blocks.append(blk)
    profs, labels = [], []
    for blk in blocks:
        s, left, _ = build_profile(roughness_spec_from_dict(dict(blk), "roughness")).grid()
        profs.append(left)
        avg_of = int(blk.get("average_of", 1))
        labels.append(f"seed {blk.get('seed', 0)}" + (f", mean of {avg_of}" if avg_of > 1 else ""))
    profs = np.array(profs)
    avg = profs.mean(axis=0)
    stats = {"profiles": labels, "std_each_m": [float(p.std()) for p in profs],
             "std_average_m": float(avg.std()),
             "variance_ratio_average_to_mean_single": float(avg.var() / np.mean(profs.var(axis=1)))}
    several = len(profs) > 1
    fig = new_figure(9, 6 if several else 3.5)
    ax = fig.subplots(2 if several else 1, 1, sharex=True, squeeze=False)[:, 0]
    for lab, p in zip(labels, profs):
        ax[0].plot(s, p * 1e3, lw=0.5, label=f"{lab} (σ = {p.std() * 1e3:.2f} mm)")
    ax[0].set_ylabel("r (mm)")
    ax[0].set_title(f"Road profile{'s' if several else ''} run, eq. (5), "
                    f"A_r = {float(base.roughness.get('Ar', 0)):.3g} m³/cycle")
    ax[0].legend(fontsize=7, ncol=2)
    if several:
        ax[1].plot(s, avg * 1e3, lw=0.6, color="k")
        ax[1].set_title(f"Their average (as the paper's Fig. 4): σ = {avg.std() * 1e3:.2f} mm, "
                        f"variance {stats['variance_ratio_average_to_mean_single']:.2f} × one "
                        f"realisation's (1/{len(profs)} expected)")
        ax[1].set_ylabel("r (mm)")
    ax[-1].set_xlabel("s (m)")
    save(fig, "figure4_road_profile.png")
    return stats


def _two_panel_figure(new_figure, save, t, label, name, disp, acc, dlab, alab, title,
                      static=None, ds=None):
    """One of Figures 5-9: (a) displacement (with the static companion when given) over
    (b) acceleration against time; with the run's vehicle positions in ``ds`` its front
    contact's station on top and the deck's entry and exit marked."""
    from .plotkit import mark_deck, position_axis, sci_y

    fig = new_figure(9, 6)
    ax = fig.subplots(2, 1, sharex=True)
    ax[0].plot(t, disp, lw=0.7, label="dynamic")
    if static is not None:
        ax[0].plot(t, static, lw=0.7, ls="--", label="static companion")
        ax[0].legend(fontsize=8)
    ax[0].set_ylabel(dlab)
    ax[0].set_title(f"{title} ({label}): (a) displacement")
    ax[1].plot(t, acc, lw=0.5)
    ax[1].set_ylabel(alab)
    ax[1].set_xlabel("time (s)")
    ax[1].set_title("(b) acceleration")
    if ds is not None:
        for a in ax:
            mark_deck(a, ds, text=a is ax[0])
        position_axis(ax[0], ds)
    sci_y(ax[0])
    save(fig, name)
