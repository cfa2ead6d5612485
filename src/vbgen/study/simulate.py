"""``vbgen.simulate``: one coupled vehicle–bridge run from a scenario, with its static companion.

Stages: scenario (validated and built, :mod:`~vbgen.study.scenario`) → coupled system
(:mod:`~vbgen.coupled.coupling`) → time loop with the chosen solver (:mod:`~vbgen.solve.solvers`)
and integrator → recorded histories → :class:`~vbgen.study.results.Results`.

The static companion run is the quasi-static response to the same vehicles: their static
contact forces at their positions at each recorded time on the bridge alone,
R_s(t) = c·K_b⁻¹·f(t), for every bridge displacement output c. It gives the impact factor
I = (R_d − R_s)/R_s of eq. (37) at each output point (maxima of absolute values).
"""

from __future__ import annotations

import math
import sys
import time
import warnings as _warnings

import numpy as np
import scipy.sparse as sp
from numba import njit

from .force_record import _one_blas_thread, _static_add
from .netcdf import RATE_UNITS, VEHICLE_VARIABLES
from .results import UNITS, Results, impact_factor

__all__ = ["simulate", "LiftOffWarning", "CoarseStepWarning"]


class LiftOffWarning(UserWarning):
    """A tyre's total contact force turned tensile: the linear contact model no longer holds."""


class CoarseStepWarning(UserWarning):
    """The time step is coarser than the 1 % period-error limit of the frequencies of interest."""


class _Progress:
    """A one-line progress bar on stderr (only used on a terminal)."""

    def __init__(self, total_steps: int, dt: float):
        self.total, self.dt, self.last = total_steps, dt, -1
        self.t0 = time.perf_counter()

    def __call__(self, step: int, total: int) -> None:
        pct = int(100 * step / max(total, 1))
        if pct == self.last and step != total:
            return
        self.last = pct
        bar = "#" * (pct // 4) + "." * (25 - pct // 4)
        el = time.perf_counter() - self.t0
        sys.stderr.write(f"\rsimulate [{bar}] {pct:3d}%  t = {step * self.dt:.3f} s  ({el:.1f} s)")
        if step == total:
            sys.stderr.write("\n")
        sys.stderr.flush()


def simulate(scenario, *, base_dir=None, progress=None, solver: str | None = None) -> Results:
    """Run a scenario (path to a YAML file, or its content as a dict) and return the Results.

    ``progress``: None = a progress bar only when stderr is a terminal; False = never; True =
    always; a callable ``progress(step, n_steps)`` is called after every step instead. ``solver`` overrides the scenario's (``fast``, ``reference``, ``modal``).
    A run that meets NaN/Inf stops; its Results hold the histories so far with
    ``summary["complete"] = False`` and the reason in ``summary["error"]``.
    """
    from ..coupled.coupling import CoupledSystem, run
    from .scenario import load_scenario

    t_start = time.perf_counter()
    sc = load_scenario(scenario, base_dir=base_dir, solver=solver)
    t_scenario = time.perf_counter()
    for w in sc.warnings:
        _warnings.warn(w, CoarseStepWarning, stacklevel=2)
    bridge = sc.bridge
    arr = _history_arrays(sc)
    times = np.arange(sc.n_steps + 1) * sc.integrator.dt
    lin = _linear_solver(sc)
    if sc.traffic is None:
        system = CoupledSystem(bridge.M, bridge.C, bridge.K, sc.vehicles)
        record = _recorder(sc, system, arr)

    lift_msgs = []

    def warn(msg):
        lift_msgs.append(msg)
        _warnings.warn(msg, LiftOffWarning, stacklevel=3)

    bar = _progress_bar(progress, sc)
    t_setup = time.perf_counter()
    # One BLAS thread for the time loop: its dense work is a few hundred rows per step, where a
    # multi-threaded BLAS on a few shared cores was measured 5–10× slower (docs/performance.md).
    with _one_blas_thread():
        if sc.traffic is None:
            log = run(system, sc.integrator, lin, sc.n_steps, record=record, progress=bar,
                      warn=warn, contact=sc.contact, max_iterations=sc.contact_max_iterations)
        else:      # vehicles join and leave: docs/traffic.md
            from .traffic_run import run_traffic
            log, extremes = run_traffic(sc, arr, _rows_recorder(sc, bridge.ndof, arr),
                                        _stretch_forces(sc), lin, bar, warn)
    t_loop = time.perf_counter()
    if isinstance(bar, _Progress) and not log.complete:
        sys.stderr.write("\n")
    n_done = log.steps_done + 1        # a run stopped early keeps the histories so far
    for key in arr:
        if not key.startswith("_"):
            arr[key] = arr[key][:n_done]
    times = times[:n_done]
    ds = _dataset(sc, times, arr, log)
    summary = _summary(sc, times, arr, log, lin, time.perf_counter() - t_start)
    # where the wall time went: reading and building the scenario, setting up the outputs and
    # the static companion's K⁻¹ cᵀ, the time loop (solver setup, steps and recording)
    summary["timers"].update({"scenario": t_scenario - t_start, "setup": t_setup - t_scenario,
                              "loop": t_loop - t_setup})
    summary["warnings"] = list(sc.warnings) + lift_msgs + _tensile_record_warning(log)
    from .comfort import comfort_outputs
    ds = comfort_outputs(sc, arr, ds, summary)        # ISO 2631-1, docs/comfort.md
    from .netcdf import cf_variables
    ds = cf_variables(ds)     # the comfort variables came after _dataset's CF pass
    from .provenance import collect, record
    record(collect(sc, solver=solver), summary, ds)   # docs/provenance.md
    files = {}
    if sc.traffic is not None:       # the realised stream, replayable, and its statistics
        from .traffic_run import traffic_results
        files = traffic_results(sc, times, arr, log, extremes, summary)
    return Results(ds, summary, summary["warnings"], files)


def _stretch_forces(sc):
    """``make(system)``: a stretch's force recorder (no static companion), or None."""
    if sc.forces is None:
        return lambda system: None
    from .force_record import ForceRecorder
    return lambda system: ForceRecorder(sc.forces, system, sc.bridge, False)


def _tensile_record_warning(log) -> list[str]:
    """Unilateral contact under Wilson-θ decides the contact at t + θΔt, where the step solves
    equilibrium; the recorded state at t + Δt is extrapolated from there, and a tyre in contact
    can show a tensile force in it. Said, with its size, rather than hidden."""
    low = (log.contact or {}).get("min_recorded_force_N", 0.0)
    if not low < 0.0:
        return []
    msg = (f"unilateral contact under Wilson-theta: a recorded tyre force reaches {low:.4g} N "
           "(the contact is decided at t + theta*dt, where the step solves equilibrium; the "
           "recorded state at t + dt is extrapolated from it). Newmark records none; a smaller "
           "dt shrinks it (docs/contact.md)")
    _warnings.warn(msg, LiftOffWarning, stacklevel=3)
    return [msg]


def _linear_solver(sc):
    """The scenario's linear solver; the modal one gets the bridge's lowest modes."""
    from ..solve.solvers import make_solver

    bridge = sc.bridge
    opts = dict(sc.solver_options)
    if sc.solver == "modal":
        n = opts.get("n_modes", 20)
        res = bridge.modal(min(n, bridge.ndof - 1))
        opts["modes"] = (np.asarray(res.shapes), np.asarray(res.omega))
        opts["n_modes"] = len(res.omega)
    return make_solver(sc.solver, **opts)


def _history_arrays(sc) -> dict[str, np.ndarray]:
    """The recorded histories, NaN until recorded (rows: the n_steps + 1 times): bridge
    outputs bd, bv, ba and the static companion bs; vehicle DOFs vd, vv, va; contact forces
    cf."""
    nrec = sc.n_steps + 1
    nout = len(sc.bridge_outputs)
    nvt = sum(v.nv for v in sc.vehicles)
    nct = sum(v.nc for v in sc.vehicles)
    arr = {k: np.full((nrec, nout), np.nan) for k in ("bd", "bv", "ba", "bs")}
    arr.update({k: np.full((nrec, nvt), np.nan) for k in ("vd", "vv", "va")})
    arr["cf"] = np.full((nrec, nct), np.nan)
    nq = len(sc.forces.quantities) if sc.forces is not None else 0
    arr["fo"] = np.full((nrec, nq), np.nan)
    arr["fs"] = np.full((nrec, nq), np.nan)
    return arr


def _recorder(sc, system, arr):
    """``record(k, state, forces)`` for the time loop: fills row k of ``arr``.

    Two compiled calls per step: the output rows (the CSR products of Cout, in scipy's
    summation order) with the vehicle DOFs, and the static companion gathered from every
    contact at once (W = K⁻¹ cᵀ, factored once here: K is symmetric).
    """
    outs = sc.bridge_outputs
    bridge = sc.bridge
    Cout = _output_matrix(sc, system.nb)
    W = None
    if sc.static_run and outs:
        lu = bridge.factor_K()
        W = np.asarray(lu.solve(np.asarray(Cout.T.toarray(), float)))   # K⁻¹ cᵀ (K symmetric)
        if W.ndim == 1:
            W = W[:, None]
    nct = sum(v.nc for v in sc.vehicles)
    record_rows = _rows_recorder(sc, system.nb, arr)
    if W is not None:
        W = np.ascontiguousarray(W, dtype=np.float64)
    from .force_record import EnvelopeRecorder, ForceRecorder
    frec = ForceRecorder(sc.forces, system, bridge, sc.static_run) if sc.forces is not None else None
    erec = (EnvelopeRecorder(sc.envelope_forces, system, bridge, sc.static_run)
            if sc.envelope_forces is not None else None)
    record_forces = None
    if frec is not None or erec is not None:
        def record_forces(k, state, forces):
            u, v, a = state.u, state.v, state.a
            if frec is not None:
                frec.evaluate(state.t, u, v, a, forces, arr["fo"][k],
                              arr["fs"][k] if sc.static_run else None)
            if erec is not None:
                erec.record(state.t, u, v, a, forces)
    arr["_envelopes"] = erec

    def record(k, state, forces):
        record_rows(k, state)
        if W is not None:
            rs = arr["bs"][k]
            rs[:] = 0.0
            for dofs, N, fst in system.contact_shapes(state.t):
                _static_add(dofs, N, fst, W, rs)
        if nct:
            arr["cf"][k] = np.concatenate(forces)
        if record_forces is not None:
            record_forces(k, state, forces)

    return record


def _output_matrix(sc, nb: int):
    """The bridge outputs' rows over the free DOFs (CSR, one row per output)."""
    outs = sc.bridge_outputs
    return sp.vstack([o.row for o in outs]).tocsr() if outs else sp.csr_matrix((0, nb))


def _rows_recorder(sc, nb: int, arr):
    """``record_rows(k, state)``: row k of the bridge outputs and the vehicle DOFs (one
    compiled call: the CSR products of the outputs' rows, in scipy's summation order) and of
    the displacement field (``outputs.field``)."""
    Cout = _output_matrix(sc, nb)
    c_ptr, c_idx, c_val = (np.ascontiguousarray(x) for x in (Cout.indptr, Cout.indices, Cout.data))
    c_ptr, c_idx = c_ptr.astype(np.int64), c_idx.astype(np.int64)
    c_val = c_val.astype(np.float64)
    from .field_record import field_recorder
    record_field = field_recorder(sc, nb, arr)     # outputs.field, else None

    def record_rows(k, state):
        _record_rows(k, state.u, state.v, state.a, nb, c_ptr, c_idx, c_val, arr["bd"],
                     arr["bv"], arr["ba"], arr["vd"], arr["vv"], arr["va"])
        if record_field is not None:
            record_field(k, state.u)

    return record_rows


def _progress_bar(progress, sc):
    """The progress callback of the time loop: the caller's, a :class:`_Progress` bar (by
    default only on a terminal), or None."""
    if progress is None:
        progress = sys.stderr.isatty()
    if callable(progress):
        return progress
    return _Progress(sc.n_steps, sc.integrator.dt) if progress else None


def _dof_unit(dof: str) -> str:
    """"rad" for a rotation DOF ("tractor.pitch"), else "m"."""
    from .netcdf import is_rotation_dof
    return "rad" if is_rotation_dof(dof) else "m"


def vehicle_histories(sc, arr) -> tuple[list[str], list[str], dict[str, np.ndarray]]:
    """Every body DOF of every vehicle: (labels "<vehicle>/<DOF>", kinds, {"vd", "vv", "va":
    (time, label) histories}). Per vehicle its independent DOFs as recorded, then the DOFs its
    constraints eliminate, from q_full = T q (the same T for velocities and accelerations)."""
    from .scenario import recorded_dofs

    labels, kinds = [], []
    cols: dict[str, list[np.ndarray]] = {k: [] for k in ("vd", "vv", "va")}
    off = 0
    for veh in sc.vehicles:
        ind = set(veh.dof_names)
        extra = [i for i, d in enumerate(veh.full_dof_names) if d not in ind]
        labels += [f"{veh.name}/{d}" for d in recorded_dofs(veh)]
        kinds += ["independent"] * veh.nv + ["constrained"] * len(extra)
        for key in cols:
            q = arr[key][:, off: off + veh.nv]
            cols[key] += [q, q @ veh.T[extra].T]
        off += veh.nv
    n = arr["vd"].shape[0]
    hist = {key: np.column_stack(c) if c else np.zeros((n, 0)) for key, c in cols.items()}
    return labels, kinds, hist


def _dataset(sc, times, arr, log):
    import xarray as xr
    coords = {"time": ("time", times, {"units": "s", "long_name": "time"})}
    data: dict = {}
    _bridge_variables(sc, arr, data, coords)
    _vehicle_variables(sc, arr, data, coords)
    coords["contact"] = ("contact", [f"{v.name}/{c}" for v in sc.vehicles for c in v.contact_names])
    data["contact_force"] = (("time", "contact"), arr["cf"], {
        "units": "N", "long_name": "total contact force, positive pressing on the road"})
    if sc.point_outputs:
        pts = sc.point_outputs
        voff = np.cumsum([0] + [v.nv for v in sc.vehicles])
        def proj(a):
            return np.column_stack([a[:, voff[p.vehicle]: voff[p.vehicle + 1]] @ p.coeffs for p in pts])
        coords["body_point"] = ("body_point", [p.name for p in pts])
        data["point_displacement"] = (("time", "body_point"), proj(arr["vd"]), {"units": "m"})
        data["point_acceleration"] = (("time", "body_point"), proj(arr["va"]), {"units": "m/s²"})
    cg = [(f"{v.name}/{b}", xyz) for v in sc.vehicles for b, xyz in (v.body_cg or {}).items()]
    if cg:
        coords["body"] = ("body", [b for b, _ in cg])
        coords["xyz"] = ("xyz", ["x", "y", "z"])
        data["body_cg"] = (("body", "xyz"), np.array([xyz for _, xyz in cg], dtype=float),
                           {"units": "m", "long_name": "centre of gravity of each body in its "
                            "vehicle's frame, at the run's parameters"})
    from .force_results import envelope_data, force_data
    force_data(sc, arr, data, coords)
    envelope_data(sc, arr.get("_envelopes"), data, coords)
    from .positions import position_data
    position_data(sc, times, data, coords)   # vehicle positions, deck ends, static contact forces
    from .field_record import field_data
    field_data(sc, arr, data, coords)   # outputs.field: the nodal displacement field
    ds = xr.Dataset(data, coords=coords)
    ds.attrs.update({"complete": int(log.complete), "stop_reason": log.stop_reason,
                     "scenario": sc.file, "integrator": sc.method, "dt": sc.integrator.dt,
                     "solver": sc.solver, "conventions": "vbgen docs/conventions.md (Z up, SI)"})
    from .netcdf import cf_finish
    return cf_finish(ds, title=f"vbgen run: {sc.description or sc.file}",
                     writer=f"vbgen.simulate({sc.file})")


def _split(n: int, rotation: list[bool]) -> tuple[np.ndarray, np.ndarray]:
    """(columns of the translations, columns of the rotations) of n labels."""
    rot = np.asarray(rotation, dtype=bool).reshape(n)
    return np.flatnonzero(~rot), np.flatnonzero(rot)


def _bridge_variables(sc, arr, data: dict, coords: dict) -> None:
    """Bridge outputs in m over ``bridge_output`` (always there, maybe empty) and in rad over
    ``bridge_rotation_output`` (only when some are rotations): one unit per variable, as CF
    wants (docs/netcdf.md)."""
    outs = sc.bridge_outputs
    tr, rot = _split(len(outs), [o.unit == "rad" for o in outs])
    for cols, dim, unit, names in (
            (tr, "bridge_output", "m", ("bridge_displacement", "bridge_velocity",
                                        "bridge_acceleration", "bridge_static_displacement")),
            (rot, "bridge_rotation_output", "rad", ("bridge_rotation", "bridge_angular_velocity",
                                                    "bridge_angular_acceleration",
                                                    "bridge_static_rotation"))):
        if dim != "bridge_output" and not len(cols):
            continue
        coords[dim] = (dim, [outs[j].name for j in cols])
        coords[f"{dim}_unit"] = (dim, [outs[j].unit for j in cols])
        coords[f"{dim}_location"] = (dim, [outs[j].label for j in cols])
        units = (unit, *RATE_UNITS[unit][1:], unit)
        for var, key, u in zip(names, ("bd", "bv", "ba", "bs"), units):
            if key == "bs" and not (sc.static_run and len(cols)):
                continue
            data[var] = (("time", dim), arr[key][:, cols], {"units": u})


def _vehicle_variables(sc, arr, data: dict, coords: dict) -> None:
    """Every body DOF (:func:`vehicle_histories`): translations in m over ``vehicle_dof``
    (always there), rotations (roll, pitch, yaw) in rad over ``vehicle_rotation_dof`` (only
    when a vehicle has some), each with its ``_unit`` and ``_kind`` coordinates."""
    vdof, vkind, vhist = vehicle_histories(sc, arr)
    tr, rot = _split(len(vdof), [_dof_unit(d) == "rad" for d in vdof])
    for cols, dim, unit in ((tr, "vehicle_dof", "m"), (rot, "vehicle_rotation_dof", "rad")):
        if dim != "vehicle_dof" and not len(cols):
            continue
        coords[dim] = (dim, [vdof[j] for j in cols])
        coords[f"{dim}_unit"] = (dim, [unit] * len(cols))
        coords[f"{dim}_kind"] = (dim, [vkind[j] for j in cols])
        for q, key, u in zip(("displacement", "velocity", "acceleration"), ("vd", "vv", "va"),
                             RATE_UNITS[unit]):
            var = VEHICLE_VARIABLES[q][0 if unit == "m" else 1]
            data[var] = (("time", dim), vhist[key][:, cols], {"units": u})


def _summary(sc, times, arr, log, lin, wall):
    outputs, impact = {}, {}

    def entry(values, unit, quantity):
        v = np.asarray(values)
        finite = v[np.isfinite(v)]
        if finite.size == 0:
            return {"max_abs": math.nan, "unit": unit, "quantity": quantity}
        i = int(np.nanargmax(np.abs(v)))
        return {"max_abs": float(np.abs(v[i])), "t_at_max": float(times[i]), "min": float(finite.min()),
                "max": float(finite.max()), "unit": unit, "quantity": quantity}

    for j, o in enumerate(sc.bridge_outputs):
        u = UNITS[o.unit]
        outputs[o.name] = entry(arr["bd"][:, j], u[0], "displacement")
        outputs[f"{o.name}.acceleration"] = entry(arr["ba"][:, j], u[2], "acceleration")
        if sc.static_run:
            outputs[f"{o.name}.static"] = entry(arr["bs"][:, j], u[0], "static displacement")
            impact[o.name] = impact_factor(arr["bd"][:, j], arr["bs"][:, j])
    voff = np.cumsum([0] + [v.nv for v in sc.vehicles])
    vdof, _, vhist = vehicle_histories(sc, arr) if sc.vehicle_outputs else ([], [], {})
    column = {label: j for j, label in enumerate(vdof)}
    for vi, di, name in sc.vehicle_outputs:
        unit = UNITS[_dof_unit(name)]
        col = column[name]
        outputs[name] = entry(vhist["vd"][:, col], unit[0], "displacement")
        outputs[f"{name}.acceleration"] = entry(vhist["va"][:, col], unit[2], "acceleration")
    for p in sc.point_outputs:
        sl = slice(voff[p.vehicle], voff[p.vehicle + 1])
        outputs[p.name] = entry(arr["vd"][:, sl] @ p.coeffs, "m", "displacement")
        outputs[f"{p.name}.acceleration"] = entry(arr["va"][:, sl] @ p.coeffs, "m/s²", "acceleration")
    if sc.contact_forces:
        c = 0
        for veh in sc.vehicles:
            for cname in veh.contact_names:
                outputs[f"{veh.name}/{cname}"] = entry(arr["cf"][:, c], "N", "contact force")
                c += 1
    from .force_results import envelope_summary, force_summary
    force_summary(sc, times, arr, outputs, impact, entry)
    envelopes = envelope_summary(sc, arr.get("_envelopes"))
    summary = {
        "scenario": sc.file, "description": sc.description, "complete": bool(log.complete),
        "t_end": float(times[-1]) if len(times) else 0.0, "t_end_planned": sc.t_end,
        "dt": sc.integrator.dt, "steps": log.steps_done,
        "integrator": {"method": sc.method, **sc.integrator.params}, "solver": sc.solver,
        "outputs": outputs, "impact_factors": impact,
        **({"envelopes": envelopes} if envelopes else {}),
        "lift_off": [{"t": t, "vehicle": v, "contact": c, "force_N": f} for t, v, c, f in log.lift_off],
        # the tyre contact model; unilateral: its events and iterations (docs/contact.md)
        "contact": log.contact or {"model": "linear"},
        "frequencies_hz": sc.frequencies,
        "dt_check": sc.dt_check.message if sc.dt_check is not None else "",
        "timers": {**{k: v for k, v in log.timers.items() if k != "solver"},
                   "solver": log.timers.get("solver", {}), "wall": wall},
    }
    if not log.complete:
        summary["error"] = log.stop_reason
    return summary


@njit(cache=True)
def _record_rows(k, u, v, a, nb, ptr, idx, val, bd, bv, ba, vd, vv, va
                 ):  # pragma: no cover - compiled
    """Row k of the recorded histories: Cout·u_b, Cout·v_b, Cout·a_b (CSR, summed in index
    order like scipy's product) and the vehicle DOFs u[nb:], v[nb:], a[nb:] (as many as vd
    has columns: a traffic stream's vehicles, which change, are not recorded)."""
    for i in range(ptr.shape[0] - 1):
        su = 0.0
        sv = 0.0
        sa = 0.0
        for jj in range(ptr[i], ptr[i + 1]):
            j = idx[jj]
            c = val[jj]
            su += c * u[j]
            sv += c * v[j]
            sa += c * a[j]
        bd[k, i] = su
        bv[k, i] = sv
        ba[k, i] = sa
    for j in range(min(vd.shape[1], u.shape[0] - nb)):
        vd[k, j] = u[nb + j]
        vv[k, j] = v[nb + j]
        va[k, j] = a[nb + j]
