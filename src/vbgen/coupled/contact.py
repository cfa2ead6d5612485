"""Unilateral tyre contact: a tyre whose total force would turn tensile leaves the road.

The derivation and the rules are in docs/contact.md. In short: the coupled system is written
about the vehicles' static equilibrium on level rigid ground, and each contact j of a vehicle
is one tyre, a spring k_j (and a dashpot c_j) between the vehicle point w_j = b_jᵀq and the
road under it, so that Kvc[:, j] = −k_j b_j, Kcc[j, j] = k_j (Cvc, Ccc alike) and the tyre's
share of the vehicle matrices is Kt_j = Kvc_j Kvc_jᵀ / k_j, Ct_j = Cvc_j Cvc_jᵀ / c_j. A tyre in
the air carries no force: its blocks (bridge rows, coupling, road load) are dropped, its share
Kt_j, Ct_j leaves the vehicle's K and C, and the vehicle gets the load −b_j·Fst_j =
Kvc_j·Fst_j/k_j (the static tyre force no longer holds the vehicle up: gravity is no longer
balanced there).

Each step is exact for its active set: :meth:`UnilateralContact.step` solves the step with
the current set, reads every tyre's total force (in contact) or penetration (in the air) at
the time where the step imposes equilibrium (t_{n+1}; t_n + θΔt for Wilson-θ, whose solved
state that is), updates the set and solves the step again from the same start state until the
set no longer changes (at most ``max_iterations`` solves; else the run stops, incomplete).

The bridge's factorisation is never touched: a tyre in the air is masked out of the fleet's
contact slots before the stamps (``Fleet.stamp`` calls :meth:`UnilateralContact.before_stamp`
and :meth:`UnilateralContact.after_stamp`), so it simply drops out of the fast solver's
low-rank correction; only the vehicle's small dense A_vv is replaced
(``LinearSolver.set_vehicle_matrix``).
"""

from __future__ import annotations

import time

import numpy as np
from numba import njit

from ..solve import jitdeps
from ..solve.integrators import State, WilsonTheta, _wilson_update
from .fleet import _fleet_forces_wilson, _wilson_rate

__all__ = ["MODELS", "MAX_ITERATIONS", "UnilateralContact", "collocation_state",
           "tyre_problems"]

#: sha256 of the sources of the modules whose kernels are called here (jitdeps.CALLERS);
#: refresh with ``python -m vbgen.solve.jitdeps --write``.
DEPENDENCIES_SHA256 = "418c8ca1bec4692395e5e554d4cc556e8045cf06af117c240742bb0d423e0321"

_CACHE = jitdeps.cache_allowed(__name__, DEPENDENCIES_SHA256)

#: The contact models of a scenario's ``contact:`` key (docs/scenario-format.md).
MODELS = ("linear", "unilateral")
#: Solves of one step before a run whose active set does not settle is stopped.
MAX_ITERATIONS = 20


def tyre_problems(veh) -> list[str]:
    """Why the unilateral model cannot take this vehicle's contacts (empty: it can).

    Each contact must be one tyre: no contact mass (Mc), no coupling between contacts in Kcc
    or Ccc, a positive tyre stiffness Kcc[j, j], and a tyre damping Cvc[:, j] only with a
    Ccc[j, j] (one dashpot between a vehicle point and the road)."""
    out = []
    Kcc, Ccc = (np.atleast_2d(np.asarray(x, float)) for x in (veh.Kcc, veh.Ccc))
    Mc = np.asarray(veh.Mc, float)
    for j, name in enumerate(veh.contact_names):
        why = []
        if np.any(Mc[j] != 0.0) or (Mc.ndim == 2 and np.any(Mc[:, j] != 0.0)):
            why.append("it has a contact mass (Mc)")
        off = np.delete(np.arange(veh.nc), j)
        if np.any(Kcc[j, off] != 0) or np.any(Kcc[off, j] != 0) or np.any(Ccc[j, off] != 0) \
                or np.any(Ccc[off, j] != 0):
            why.append("it is coupled to another contact in Kcc or Ccc")
        if not Kcc[j, j] > 0.0:
            why.append("its tyre stiffness Kcc[j, j] is not positive")
        if Ccc[j, j] == 0.0 and np.any(veh.Cvc[:, j] != 0.0):
            why.append("it has a vehicle damping Cvc without a Ccc")
        if why:
            out.append(f"vehicle {veh.name!r}, contact {name!r}: " + "; ".join(why))
    return out


def collocation_state(integ, plan, state: State, x, out=None) -> State | None:
    """The state a Wilson-θ step solves, at τ = plan.t_eval = t_n + θΔt, from its solution
    x = u(τ) and its start ``state`` (the step's own relations, solve/integrators.py); None for
    the other methods, whose x is the state at t_{n+1}, where they are checked. The contact is
    checked there because the step's equations hold there, not at the interpolated t_{n+1}
    (docs/contact.md, "Where the check is made"). ``out``: two arrays for its velocity and
    acceleration (reused by the caller from step to step)."""
    if not isinstance(integ, WilsonTheta):
        return None
    x = np.ascontiguousarray(x, dtype=np.float64)
    if out is None:
        out = (np.empty_like(x), np.empty_like(x))
    v, a = out
    _wilson_rates(x, state.u, state.v, state.a, integ.theta * integ.dt, v, a)
    return State(plan.t_eval, x, v, a)


@njit(cache=_CACHE)
def _wilson_rates(x, u, v, a, T, v_out, a_out):  # pragma: no cover - compiled
    """Wilson-θ's velocity and acceleration at τ = t + T from u(τ) = x, every DOF
    (fleet._wilson_rate), in one pass without temporaries (numpy's five temporaries of the
    full state were a fifth of the check's time)."""
    for i in range(x.shape[0]):
        _wilson_rate(i, x, u, v, a, T, v_out, a_out)


def _smallest(F: np.ndarray) -> float:
    """min(F, 0): through a list for the few contacts of most runs (numpy's reduction costs
    2 µs a call, the list a fraction of that), numpy's for many."""
    if F.shape[0] <= 64:
        return min(0.0, *F.tolist())
    return float(F.min(initial=0.0))


@njit(cache=_CACHE)
def _wilson_quiet_step(ints, floats, dofs2, shapes, profile, speeds, k, x, u0, v0, a0, T, rates,
                       F, c0, c1, th, hdt, dt, k6, u1, v1, a1):  # pragma: no cover - compiled
    """A Wilson-θ step's check and update in one call: the contact forces at τ = t + T into F
    (fleet._fleet_forces_wilson) and, when none is tensile, the state at t_{n+1} into u1, v1,
    a1 (integrators._wilson_update, the integrator's own update: the same numbers). Returns
    min(F, 0); below zero the update is not made."""
    low = _fleet_forces_wilson(ints, floats, dofs2, shapes, profile, speeds, k, x, u0, v0, a0,
                               T, rates, F)
    if low >= 0.0:
        _wilson_update(x, u0, v0, a0, c0, c1, th, hdt, dt, k6, u1, v1, a1)
    return low


class _Tyres:
    """One vehicle's tyre shares: Kt[j], Ct[j] (nv × nv) and the load g[j] (nv,) of a tyre in
    the air, and its base matrices (A_vv of all tyres in contact, bitwise kept)."""

    def __init__(self, veh, A_vv):
        self.Kt, self.Ct, self.g = [], [], []
        for j in range(veh.nc):
            kvc, cvc = veh.Kvc[:, j], veh.Cvc[:, j]
            k, c = float(veh.Kcc[j, j]), float(veh.Ccc[j, j])
            self.Kt.append(np.outer(kvc, kvc) / k)
            self.Ct.append(np.outer(cvc, cvc) / c if c != 0.0 else np.zeros((veh.nv, veh.nv)))
            self.g.append(kvc * (float(veh.Fst[j]) / k))
        self.A0 = np.array(A_vv, float)
        self.Cv0 = np.ascontiguousarray(veh.Cv, float).ravel().copy()
        self.Kv0 = np.ascontiguousarray(veh.Kv, float).ravel().copy()


class UnilateralContact:
    """The active set of every tyre of a run and its bookkeeping (events, iterations).

    Built by ``coupling.run`` after the solver's set-up, with the run's fresh fleets; every
    tyre starts in contact (the vehicles start in static equilibrium on the road), unless
    ``carry`` is the contact of the stretch before in a traffic stream (vbgen.coupled.stream):
    then each vehicle that goes on keeps its tyres' set, flights and landings followed, and
    the events and iteration counts go on in the same lists (:meth:`_carry_over`)."""

    def __init__(self, system, solver, fleets, coefficients, max_iterations: int = MAX_ITERATIONS,
                 carry: "UnilateralContact | None" = None):
        bad = [p for v in system.vehicles for p in tyre_problems(v)]
        if bad:
            raise ValueError("contact: unilateral needs every contact to be one tyre: "
                             + "; ".join(bad) + " (docs/contact.md); use contact: linear")
        self.system, self.solver, self.fleets = system, solver, fleets
        self.coefficients = coefficients
        self.max_iterations = int(max_iterations)
        A = system.effective_vehicle_matrices(coefficients)
        self.tyres = [_Tyres(v, A[i]) for i, v in enumerate(system.vehicles)]
        self.air = [np.zeros(f.nct, bool) for f in fleets]     # the set the next solve uses
        self.n_air = 0                   # tyres in the air in that set
        self._stepped = False            # the set changed in this step
        self._fid = {id(f): k for k, f in enumerate(fleets)}
        for f in fleets:
            f.airborne = self
        self.events: list[dict] = []
        self._flight: dict = {}          # (vehicle index, contact) → separation time
        self._peak: dict = {}            # (vehicle index, contact) → (event, last force)
        self.iterations = np.zeros(0, np.int64)
        self._its: list[int] = []
        self._cached = None              # (state, t_next, forces by vehicle)
        # per fleet: each tyre's total force (in contact) or spring force (in the air) at the
        # last settled state, and the trial value that first flipped a tyre in this step
        self._val = [None] * len(fleets)
        self._prev = [None] * len(fleets)
        self._t_val = self._t_prev = None    # the times of _val and _prev (the check times)
        self._flip: dict = {}
        self.t_check = 0.0
        #: the smallest force recorded at t_{n+1} of a tyre in contact: below zero only under
        #: Wilson-θ, whose record is extrapolated from t + θΔt (docs/contact.md)
        self.min_recorded = 0.0
        # collocation_state's velocity and acceleration at t + θΔt, reused from step to step
        self._rates = np.empty((2, system.size))
        self._n_quiet = 0       # steps that took _quiet_step (one solve each; not in _its)
        self._search_records = True     # see recorded()
        # two force arrays that the quiet Wilson-θ check writes in turn (its values become
        # _prev at the commit, read by the next step's event times); the compiled step that
        # takes quiet steps has one fleet
        self._buffers = (np.empty(fleets[0].nct), np.empty(fleets[0].nct)) if fleets else ()
        if carry is not None:
            self._carry_over(carry)

    def _carry_over(self, old: "UnilateralContact") -> None:
        """Take over what the run before (``old``, over other fleets and vehicle indices) knew
        of each vehicle that goes on: its tyres in the air (their matrices set again), their
        separation times, the landings whose peak force is still followed and each tyre's
        value at the last check (for the time of an event in the first step); and the run's
        events, iteration counts and smallest recorded force, which go on accumulating."""
        self.events, self._its = old.events, old._its
        self._n_quiet, self.min_recorded = old._n_quiet, old.min_recorded
        self._t_prev = old._t_prev
        where = {}                        # id(vehicle) → (old index, its old fleet, its slots)
        for k, f in enumerate(old.fleets):
            for i, vi in enumerate(f.index):
                where[id(old.system.vehicles[vi])] = (vi, k, int(f.coff[i]), int(f.coff[i + 1]))
        for k, f in enumerate(self.fleets):
            air = self.air[k].copy()
            prev = np.full(f.nct, np.nan)      # a vehicle that joins has no last check
            for i, vi in enumerate(f.index):
                got = where.get(id(self.system.vehicles[vi]))
                if got is None:
                    continue
                vo, ko, a, b = got
                c0, c1 = int(f.coff[i]), int(f.coff[i + 1])
                air[c0:c1] = old.air[ko][a:b]
                if old._prev[ko] is not None:
                    prev[c0:c1] = old._prev[ko][a:b]
                for j in range(c1 - c0):
                    if (vo, j) in old._flight:
                        self._flight[(vi, j)] = old._flight[(vo, j)]
                    if (vo, j) in old._peak:
                        self._peak[(vi, j)] = old._peak[(vo, j)]
            self._prev[k] = prev
            if air.any():
                self._set(k, air)

    # -- the set ----------------------------------------------------------------------------
    def any_air(self) -> bool:
        """True when some tyre is in the air for the next solve."""
        return self.n_air > 0

    def _set(self, k: int, new: np.ndarray) -> None:
        """Make ``new`` fleet k's set: the vehicles whose tyres changed get their C, K (the
        fleet's flat copies) and A_vv (the solver) for their tyres in the air."""
        f, old = self.fleets[k], self.air[k]
        for i in range(len(f.vehicles)):
            a, b = int(f.coff[i]), int(f.coff[i + 1])
            if np.array_equal(old[a:b], new[a:b]):
                continue
            vi = f.index[i]
            ty = self.tyres[vi]
            up = np.flatnonzero(new[a:b])
            mo, mz = int(f.mvoff[i]), int(f.mvoff[i + 1])
            if len(up) == 0:        # every tyre back on the road: the matrices, bitwise
                f.Cv[mo:mz], f.Kv[mo:mz] = ty.Cv0, ty.Kv0
                self.solver.set_vehicle_matrix(vi, ty.A0)
                continue
            Ct = sum(ty.Ct[j] for j in up)
            Kt = sum(ty.Kt[j] for j in up)
            cM, cC, cK = self.coefficients
            f.Cv[mo:mz] = ty.Cv0 - Ct.ravel()
            f.Kv[mo:mz] = ty.Kv0 - Kt.ravel()
            self.solver.set_vehicle_matrix(vi, ty.A0 - cC * Ct - cK * Kt)
        self.air[k] = new
        self.n_air = sum(int(a.sum()) for a in self.air)
        self._stepped = True

    # -- hooks of Fleet.stamp ---------------------------------------------------------------
    def before_stamp(self, fleet) -> None:
        """Mask the tyres in the air out of the fleet's slot 0 (their bridge blocks, road load
        and low-rank column vanish); the slot is then re-evaluated at its next use."""
        if self.n_air == 0:      # the usual step: every tyre on the road, nothing to mask
            return
        air = self.air[self._fid[id(fleet)]]
        if air.any():
            fleet.dofs_e0[air] = -1
            fleet.tag[0] = None

    def after_stamp(self, fleet) -> None:
        """The vehicle load of the tyres in the air: remove the road terms the stamp wrote
        (pv = −Σ_j Kvc_j r_j + Cvc_j u r'_j) and add Kvc_j·Fst_j/k_j (docs/contact.md)."""
        if self.n_air == 0:
            return
        air = self.air[self._fid[id(fleet)]]
        if not air.any():
            return
        _, _, _, _, _, r, dr, _ = fleet.slot[0]
        for c in np.flatnonzero(air).tolist():
            vi, j = fleet.owner[c]
            i = fleet.index.index(vi)
            veh, ty = fleet.vehicles[i], self.tyres[vi]
            a, b = int(fleet.nvoff[i]), int(fleet.nvoff[i + 1])
            fleet.pv[a:b] += (veh.Kvc[:, j] * r[c] + veh.Cvc[:, j] * (fleet.uv[0, i] * dr[c])
                              + ty.g[j])

    # -- one step ---------------------------------------------------------------------------
    def step(self, loop, step: int, plan, state, hM, hC, hK):
        """Solve one step until its active set settles. Returns (state at t_{n+1} or None,
        status, next_plan, c1, c3) with status "ok", "non-finite" or "unsettled" (the set
        still changing after ``max_iterations`` solves: the message is ``self.unsettled``)."""
        integ = loop.integ
        t1 = loop.t0 + (step + 1) * integ.dt
        first = None
        if self.n_air == 0 and not self._peak and loop.fused is not None:
            # the usual step (every tyre on the road, no landing force to follow): the
            # compiled step and one check; its solve serves the general loop if a tyre lifts
            first = loop.fast_step(step, plan, hM, hC, hK)
            x, ok, next_plan, c1, c3 = first
            if not ok:
                return None, "non-finite", next_plan, c1, c3
            new = self._quiet_step(integ, plan, state, x, t1,
                                   next_plan.t_eval if step + 1 < loop.n_steps else None)
            if new is not None:
                return new, "ok", next_plan, c1, c3
        start = list(self.air)     # _set replaces the arrays, never writes them
        self._search_records = True
        if self._flip:
            self._flip = {}
        self._stepped = False
        for it in range(1, self.max_iterations + 1):
            take = (loop.fast_step if loop.fused is not None and not self.any_air()
                    else loop.reference_step)
            if first is not None:
                x, ok, next_plan, c1, c3 = first
                first = None
            else:
                x, ok, next_plan, c1, c3 = take(step, plan, hM, hC, hK)
            if not ok:
                return None, "non-finite", next_plan, c1, c3
            new = integ.update(state, x)
            new = State(t1, new.u, new.v, new.a)
            t_next = next_plan.t_eval if step + 1 < loop.n_steps else None
            c = time.perf_counter()
            # checked where the step's equations hold (Wilson-θ: t_n + θΔt, not the
            # extrapolated t_{n+1}, where a grazing tyre had no self-consistent set)
            if isinstance(integ, WilsonTheta):
                changed = self._check(collocation_state(integ, plan, state, x, self._rates),
                                      None)
                if not changed:
                    self._record(new, t_next)
            else:
                changed = self._check(new, t_next)
            self.t_check += time.perf_counter() - c
            if not changed:
                self._its.append(it)
                self._commit(start, state.t, integ.dt)
                return new, "ok", next_plan, c1, c3
        flips = self._flipping()
        self.unsettled = (f"the tyre contact set did not settle in {self.max_iterations} "
                          f"iterations at step {step + 1}, t = {t1:.6g} s (still changing: "
                          f"{flips}); results up to t = {state.t:.6g} s are kept and marked "
                          "incomplete; a smaller time step helps (docs/contact.md)")
        self._its.append(self.max_iterations)
        return None, "unsettled", next_plan, c1, c3

    def _quiet_step(self, integ, plan, state, x, t1: float, t_next) -> State | None:
        """The state at t_{n+1} of a step whose set stays as it is, with no more bookkeeping
        than it needs (this runs every step: the general loop cost a fifth of a step on a
        small bridge); None when some tyre would leave the road, which :meth:`step` then
        decides the general way. The compiled step it follows has one fleet. Wilson-θ: the
        check at t + θΔt and the update are one compiled call (:func:`_wilson_quiet_step`),
        and the record computes its forces as in a linear run (:meth:`recorded` follows their
        smallest). Newmark: the check at t_{n+1}, with the forces the record then reuses."""
        c = time.perf_counter()
        f = self.fleets[0]
        if isinstance(integ, WilsonTheta):
            args = f.collocation_args(plan.t_eval)
            if args is None:
                self.t_check += time.perf_counter() - c
                return None
            pair = self._buffers
            buf = pair[1] if self._prev[0] is pair[0] else pair[0]    # _prev is still read
            n = state.u.shape[0]
            u1, v1, a1 = np.empty(n), np.empty(n), np.empty(n)
            low = _wilson_quiet_step(*args, x, state.u, state.v, state.a,
                                     integ.theta * integ.dt, self._rates, buf,
                                     *integ.update_constants, u1, v1, a1)
            if low < 0.0:
                self.t_check += time.perf_counter() - c
                return None
            new = State(t1, u1, v1, a1)
            self._val[0] = buf
            self._t_val = plan.t_eval
        else:
            new = integ.update(state, x)
            new = State(t1, new.u, new.v, new.a)
            F, _ = f.forces(new, t_next)
            if _smallest(F) < 0.0:
                self.t_check += time.perf_counter() - c
                return None
            out = [None] * len(self.system.vehicles)
            for vi, sl in f.cslices:
                out[vi] = F[sl]
            self._val[0] = F
            self._t_val = t1
            self._cached = (new, t_next, out)
        self._last_change = []
        self._n_quiet += 1
        self._prev, self._t_prev = list(self._val), self._t_val      # _commit of a quiet step
        self.t_check += time.perf_counter() - c
        return new

    def recorded(self, F, new) -> None:
        """Follow the smallest force recorded at t_{n+1} (``F``: one fleet's forces, computed
        by the record of a quiet Wilson-θ step, every tyre on the road; ``new``: the contacts
        whose force has just turned tensile, Fleet.forces). A tensile record is rare, so F is
        only searched while one may be there: after a force turned tensile, until a record
        without one, and after every step of the general loop (its own records are searched,
        but the lift-off flags of Fleet.forces then follow other times)."""
        if not (new or self._search_records):
            return
        low = _smallest(F)
        self._search_records = low < 0.0
        if low < self.min_recorded:
            self.min_recorded = low

    def _check(self, state, t_next) -> bool:
        """Every tyre at the trial state: in contact it stays while its total force is ≥ 0;
        in the air it lands when it penetrates (its spring force is positive) and its total
        force would be ≥ 0. Updates the set; True if it changed. Keeps the forces (the ones
        in the air zero) for the record of this state."""
        nveh = len(self.system.vehicles)
        out = [None] * nveh
        self._last_change = []
        self._t_val = state.t
        changed = False
        for k, f in enumerate(self.fleets):
            F, _ = f.forces(state, t_next)
            air = self.air[k]
            val = F
            if self.n_air == 0 and F.min(initial=0.0) >= 0.0:    # the usual step: no change
                self._val[k] = F
                for vi, sl in f.cslices:
                    out[vi] = F[sl]
                continue
            if air.any():
                spring = self._spring(f, state, np.flatnonzero(air))
                land = np.zeros_like(air)
                land[air] = (spring > 0.0) & (F[air] >= 0.0)
                new = np.where(air, ~land, F < 0.0)
                val = F.copy()
                val[air] = spring
            else:
                new = F < 0.0
            self._val[k] = val
            if not np.array_equal(new, air):
                changed = True
                for c in np.flatnonzero(new != air).tolist():
                    self._last_change.append(f.owner[c])
                    self._flip.setdefault((k, c), float(val[c]))
                self._set(k, new)
            F = np.where(self.air[k], 0.0, F)
            for vi, sl in f.cslices:
                out[vi] = F[sl]
        self._cached = (state, t_next, out)
        return changed

    def _record(self, state, t_next) -> None:
        """The forces to record at t_{n+1} when the check was at another time (Wilson-θ): each
        tyre's total force at the state, the tyres in the air at zero (docs/contact.md)."""
        out = [None] * len(self.system.vehicles)
        for k, f in enumerate(self.fleets):
            F, _ = f.forces(state, t_next)
            if self.n_air:
                F = np.where(self.air[k], 0.0, F)
            self.min_recorded = min(self.min_recorded, float(F.min(initial=0.0)))
            for vi, sl in f.cslices:
                out[vi] = F[sl]
        self._cached = (state, t_next, out)

    def _spring(self, f, state, cs) -> np.ndarray:
        """The tyre spring force Fst_j + Kvc_jᵀq + k_j Z_j of contacts ``cs`` at the state
        (slot 1 of the fleet holds their kinematics): positive when the tyre penetrates."""
        dofs, _, N, _, _, r, _, _ = f.slot[1]
        out = np.empty(len(cs))
        for n, c in enumerate(cs.tolist()):
            vi, j = f.owner[c]
            veh = self.system.vehicles[vi]
            off = self.system.offsets[vi]
            d = dofs[c]
            Z = float(np.sum(np.where(d >= 0, N[c] * state.u[np.where(d >= 0, d, 0)], 0.0))
                      + r[c])
            q = state.u[off: off + veh.nv]
            out[n] = float(veh.Fst[j]) + float(veh.Kvc[:, j] @ q) + float(veh.Kcc[j, j]) * Z
        return out

    def _flipping(self) -> str:
        names = [(v.name, v.contact_names) for v in self.system.vehicles]
        got = sorted(set(self._last_change))
        return ", ".join(f"{names[vi][0]}/{names[vi][1][j]}" for vi, j in got) or "none"

    def _event_time(self, k: int, c: int, t0: float, dt: float) -> float:
        """When in the step [t0, t0 + dt] the tyre's state changed: the zero of the line
        through its value at the previous check (force in contact, spring force in the air;
        at t0, or t0 + (θ−1)Δt for Wilson-θ) and the trial value that flipped it at this
        check (t0 + dt, or t0 + θΔt), kept inside the step (the set holds over the step and
        its record at t0 + dt); t0 when the first is not known."""
        prev, flip = self._prev[k], self._flip.get((k, c))
        if prev is None or flip is None or not np.isfinite(prev[c]) or prev[c] == flip:
            return t0
        s = min(max(prev[c] / (prev[c] - flip), 0.0), 1.0)
        ta, tb = self._t_prev, self._t_val
        if ta is None or tb is None or not tb > ta:
            ta, tb = t0, t0 + dt
        return min(ta + (tb - ta) * s, t0 + dt)

    def _commit(self, start, t0: float, dt: float) -> None:
        """Log the separations and landings of the step [t0, t0 + dt] that just settled (the
        set holds over the whole step; the event time is interpolated, :meth:`_event_time`)
        and follow each landing's force to its first peak (its landing force)."""
        if not self._stepped and not self._peak:     # nothing happened, nothing to follow
            self._prev, self._t_prev = list(self._val), self._t_val
            return
        names = [(v.name, v.contact_names) for v in self.system.vehicles]
        forces = self._cached[2]
        for key in list(self._peak):
            ev, last = self._peak[key]
            vi, j = key
            F = float(forces[vi][j])
            if F < last or F == 0.0:     # past the peak, or in the air again
                del self._peak[key]
            else:
                ev["landing_force"] = F
                self._peak[key] = (ev, F)
        for k, f in enumerate(self.fleets):
            for c in np.flatnonzero(start[k] != self.air[k]).tolist():
                vi, j = f.owner[c]
                te = self._event_time(k, c, t0, dt)
                ev = {"t": te, "vehicle": names[vi][0], "tyre": names[vi][1][j]}
                if self.air[k][c]:
                    ev["kind"] = "separation"
                    self._flight[(vi, j)] = te
                else:
                    F = float(forces[vi][j])
                    ev.update(kind="landing", flight_time=te - self._flight.pop((vi, j), te),
                              landing_force=F)
                    self._peak[(vi, j)] = (ev, F)
                self.events.append(ev)
        self._prev = list(self._val)     # fresh arrays of each check, not written again
        self._t_prev = self._t_val

    def forces(self, state, t_next):
        """The recorded forces of this state (those of the last check, the tyres in the air
        at zero), or None when the last check was of another state."""
        c = self._cached
        if c is not None and c[0] is state and c[1] == t_next:
            return c[2]
        return None

    def summary(self) -> dict:
        """summary.json's ``contact`` entry (docs/contact.md)."""
        its = np.concatenate([np.array(self._its, np.int64), np.ones(self._n_quiet, np.int64)])
        sep = [e for e in self.events if e["kind"] == "separation"]
        land = [e for e in self.events if e["kind"] == "landing"]
        return {"model": "unilateral", "separations": len(sep), "landings": len(land),
                "longest_flight_s": max((e["flight_time"] for e in land), default=0.0),
                "largest_landing_force_N": max((e["landing_force"] for e in land), default=0.0),
                "iterations": {"max": int(its.max()) if its.size else 0,
                               "mean": float(its.mean()) if its.size else 0.0,
                               "steps_iterated": int(np.sum(its > 1)),
                               "limit": self.max_iterations},
                "min_recorded_force_N": self.min_recorded,
                "events": list(self.events)}
