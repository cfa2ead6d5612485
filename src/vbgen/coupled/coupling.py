"""Coupling: vehicles on lanes over the bridge, assembled step by step into eq. (7)/(36).

Pipeline of one evaluation time t (docs/architecture.md, "Coupled step and linear solvers"):

1. speed law → travelled distance d(t), speed u(t), acceleration a(t) (exact, piecewise
   constant acceleration, the ``a`` of eq. 28);
2. contact positions along the lane: s_c = s_ref(t) + dir·x_c, lateral e_c = offset + dir·y_c;
3. ``lane.shape(s_c, e_c)`` → bridge DOFs and N, N', N'' (N = 0 for a contact on the ground, so
   eqs. 29–31 follow automatically); roughness ``evaluate`` per track → r, r', r'';
4. the generated ``stamp`` kernel → coupled blocks of the vehicle (pair-structured);
5. scatter onto the vehicle's unique bridge DOFs → :class:`VehicleStep` (dense local blocks).

:class:`CoupledSystem` turns the :class:`VehicleStep` of every vehicle plus the bridge matrices
into the integrator's right-hand side and the solver's :class:`~vbgen.solve.solvers.CouplingBlock`;
:func:`run` is the time loop (integrator × solver), with NaN/Inf detection, lift-off warnings
and recording through callbacks. The loop itself does steps 1–5, the right-hand side and the
contact forces per *fleet* (the vehicles sharing a lane and a profile,
:class:`~vbgen.coupled.fleet.Fleet`) in a few compiled calls over flat buffers; the per-vehicle
methods above are the same arithmetic for everything else (initial state, other load times,
tests).

Travel direction ``dir`` = +1 along the lane's s, −1 against it. Derivatives passed to the
stamp are with respect to the vehicle's own travel coordinate ξ (ds = dir·dξ): N'_ξ = dir·N'_s,
r'_ξ = dir·r'_s; second derivatives are unchanged. A vehicle travelling against the lane runs its
left wheels on the lane's right track.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numba import njit

from ..errors import SimulationError
from ..solve import jitdeps
from .contact import MAX_ITERATIONS, MODELS, UnilateralContact
from .fleet import Fleet, _contact_forces, _finite, _sorted_copy
from .fused import EXTEND, NON_FINITE, CoupledStep, FleetKinematics
from ..solve.integrators import HistoryProducts, State
from ..solve.solvers import CouplingBlock, LinearSolver

__all__ = ["SpeedLaw", "Vehicle", "VehicleStep", "CoupledSystem", "run", "RunLog",
           "MatrixVehicle", "numpy_stamp", "divergence_limits", "highest_frequency_bound"]

#: sha256 of the sources of the modules whose kernels are called here (jitdeps.CALLERS: the
#: local blocks sort with fleet's ``_sorted_copy``); refresh with
#: ``python -m vbgen.solve.jitdeps --write``.
DEPENDENCIES_SHA256 = "6e479ffb627816ec668bb06a7312925a9b869d682c6c76e00af0a1fcecc9e002"

_CACHE = jitdeps.cache_allowed(__name__, DEPENDENCIES_SHA256)


# ---------------------------------------------------------------------------------------------
# Speed laws
# ---------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class SpeedLaw:
    """Piecewise constant acceleration from t = 0: u(t), a(t) and the distance d(t), exact.

    ``t_breaks`` (K+1,) starts at 0; segment k on [t_k, t_{k+1}) has acceleration ``accel[k]``;
    after the last break the speed is constant. ``u_breaks`` and ``d_breaks`` are u and d at
    the breaks. Build with :meth:`constant` or :meth:`piecewise`.
    """

    t_breaks: np.ndarray
    accel: np.ndarray
    u_breaks: np.ndarray
    d_breaks: np.ndarray

    @classmethod
    def constant(cls, u: float) -> "SpeedLaw":
        """Constant speed u (m/s)."""
        return cls(np.array([0.0]), np.zeros(0), np.array([float(u)]), np.array([0.0]))

    @classmethod
    def piecewise(cls, u0: float, segments: Sequence[tuple[float, float]]) -> "SpeedLaw":
        """Initial speed u0 then segments of (duration s, acceleration m/s²), in order.

        Raises ValueError if the speed would turn negative (vehicles do not reverse).
        """
        t, u, d = [0.0], [float(u0)], [0.0]
        acc = []
        for dur, a in segments:
            dur, a = float(dur), float(a)
            u1 = u[-1] + a * dur
            if u1 < -1e-12:
                raise ValueError(f"speed would turn negative ({u1:.4g} m/s) at t = {t[-1] + dur:g} s")
            d.append(d[-1] + u[-1] * dur + 0.5 * a * dur * dur)
            u.append(max(u1, 0.0))
            t.append(t[-1] + dur)
            acc.append(a)
        return cls(np.array(t), np.array(acc), np.array(u), np.array(d))

    def at(self, t: float) -> tuple[float, float, float]:
        """(d, u, a) at time t ≥ 0: distance travelled, speed, acceleration."""
        if len(self.t_breaks) == 1:  # constant speed: skip the search (called every step)
            k = 0
        else:
            k = int(np.searchsorted(self.t_breaks, t, side="right") - 1)
            k = max(k, 0)
        tau = t - self.t_breaks[k]
        a = float(self.accel[k]) if k < len(self.accel) else 0.0
        u0, d0 = float(self.u_breaks[k]), float(self.d_breaks[k])
        return d0 + u0 * tau + 0.5 * a * tau * tau, u0 + a * tau, a

    def time_to(self, distance: float) -> float:
        """Earliest time at which d(t) = distance (inf if never reached)."""
        for k in range(len(self.t_breaks)):
            d0, u0 = self.d_breaks[k], self.u_breaks[k]
            a = self.accel[k] if k < len(self.accel) else 0.0
            end = self.d_breaks[k + 1] if k + 1 < len(self.d_breaks) else math.inf
            if distance <= end:
                rem = distance - d0
                if abs(a) < 1e-15:
                    return self.t_breaks[k] + (rem / u0 if u0 > 0 else (0.0 if rem <= 0 else math.inf))
                disc = u0 * u0 + 2.0 * a * rem
                return self.t_breaks[k] + (-u0 + math.sqrt(max(disc, 0.0))) / a
        return math.inf


# ---------------------------------------------------------------------------------------------
# One vehicle
# ---------------------------------------------------------------------------------------------

@dataclass
class ContactState:
    """Kinematics of one vehicle's contacts at one time (derivatives w.r.t. travel ξ)."""

    t: float
    u: float
    a: float
    s: np.ndarray       # lane coordinate of each contact
    e: np.ndarray       # lateral offset (left of lane travel positive)
    dofs: np.ndarray    # (Nc, w) int64, −1 unused / on the ground
    N: np.ndarray
    dN: np.ndarray
    d2N: np.ndarray
    r: np.ndarray
    dr: np.ndarray
    d2r: np.ndarray

    @property
    def on_bridge(self) -> np.ndarray:
        """(Nc,) True for a contact on the bridge."""
        return np.any(self.dofs >= 0, axis=1)


@dataclass
class VehicleStep:
    """One vehicle's coupled blocks at one time, on its unique bridge DOFs ``dofs`` (m,).

    ``M, C, K`` (m, m) add to the bridge matrices; ``Cbv, Kbv`` (m, nv) bridge rows, vehicle
    columns; ``Cvb, Kvb`` (nv, m); ``pb`` (m,) and ``pv`` (nv,) the loads (gravity + roughness).
    """

    dofs: np.ndarray
    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    Cbv: np.ndarray
    Kbv: np.ndarray
    Cvb: np.ndarray
    Kvb: np.ndarray
    pb: np.ndarray
    pv: np.ndarray
    contacts: ContactState
    L: np.ndarray | None = None   # (m, k) scattered Nᵀ of the k contacts on the bridge


# no_cpython_wrapper: a kernel only other kernels call (docs/architecture.md, "Kernels
# only kernels call"); calling it from Python would crash, tests/test_kernel_only.py.
@njit(cache=_CACHE, no_cpython_wrapper=True)
def _scatter(dofs, loc, cc_pairs, vc_pairs, mbb, cbb, kbb, cbv, kbv, cvb, kvb, pb,
             M, C, K, Cbv, Kbv, Cvb, Kvb, pbl):  # pragma: no cover - compiled
    """Scatter the stamp's pair-structured outputs onto the local dense blocks.

    ``loc`` maps a bridge DOF to its local index (−1: not touched). Kept in this module and
    cached: it calls no generated kernel, so numba's cross-file cache trap does not apply.
    """
    nc, w = dofs.shape
    for k in range(cc_pairs.shape[0]):
        i = cc_pairs[k, 0]
        j = cc_pairs[k, 1]
        for a in range(w):
            da = dofs[i, a]
            if da < 0:
                continue
            la = loc[da]
            for b in range(w):
                db = dofs[j, b]
                if db < 0:
                    continue
                lb = loc[db]
                M[la, lb] += mbb[k, a, b]
                C[la, lb] += cbb[k, a, b]
                K[la, lb] += kbb[k, a, b]
    for m in range(vc_pairs.shape[0]):
        kv = vc_pairs[m, 0]
        j = vc_pairs[m, 1]
        for a in range(w):
            da = dofs[j, a]
            if da < 0:
                continue
            la = loc[da]
            Cbv[la, kv] += cbv[m, a]
            Kbv[la, kv] += kbv[m, a]
            Cvb[kv, la] += cvb[m, a]
            Kvb[kv, la] += kvb[m, a]
    for i in range(nc):
        for a in range(w):
            da = dofs[i, a]
            if da >= 0:
                pbl[loc[da]] += pb[i, a]


@njit(cache=_CACHE)
def _local_blocks(dofs, N, loc, cc_pairs, vc_pairs, mbb, cbb, kbb, cbv, kbv, cvb, kvb, pb,
                  nv):  # pragma: no cover - compiled
    """The vehicle's unique bridge DOFs U (sorted), its local dense blocks and L, in one call.

    Returns (U, M, C, K, Cbv, Kbv, Cvb, Kvb, pb_local, L) with L (m, k) the scattered shape
    values Nᵀ of the k contacts that touch a DOF (columns in contact order). ``loc`` (all −1 on
    entry and on return) is scratch for the DOF → local index map. Calls no generated kernel.
    """
    nc, w = dofs.shape
    flat = np.empty(nc * w, np.int64)
    n = 0
    k = 0
    for i in range(nc):
        touched = False
        for a in range(w):
            if dofs[i, a] >= 0:
                flat[n] = dofs[i, a]
                n += 1
                touched = True
        if touched:
            k += 1
    srt = _sorted_copy(flat[:n])
    m = 0
    for q in range(n):
        if q == 0 or srt[q] != srt[q - 1]:
            srt[m] = srt[q]
            m += 1
    U = srt[:m].copy()
    M = np.zeros((m, m))
    C = np.zeros((m, m))
    K = np.zeros((m, m))
    Cbv = np.zeros((m, nv))
    Kbv = np.zeros((m, nv))
    Cvb = np.zeros((nv, m))
    Kvb = np.zeros((nv, m))
    pbl = np.zeros(m)
    L = np.zeros((m, k))
    if m:
        for q in range(m):
            loc[U[q]] = q
        _scatter(dofs, loc, cc_pairs, vc_pairs, mbb, cbb, kbb, cbv, kbv, cvb, kvb, pb,
                 M, C, K, Cbv, Kbv, Cvb, Kvb, pbl)
        j = 0
        for i in range(nc):
            touched = False
            for a in range(w):
                d = dofs[i, a]
                if d >= 0:
                    L[loc[d], j] += N[i, a]
                    touched = True
            if touched:
                j += 1
        for q in range(m):
            loc[U[q]] = -1
    return U, M, C, K, Cbv, Kbv, Cvb, Kvb, pbl, L


@njit(cache=_CACHE)
def _apply_vehicle(out, off, d, M, C, K, Cbv, Kbv, Cvb, Kvb, Mv, Cv, Kv, u, v, a
                   ):  # pragma: no cover - compiled
    """out += one vehicle's part of M·a + C·v + K·u: its own rows (offset ``off``) and the
    coupling terms on its bridge DOFs ``d`` (unique). Plain loops: the blocks are small."""
    m = d.shape[0]
    nv = Mv.shape[0]
    for r in range(m):
        acc = 0.0
        for c in range(m):
            dc = d[c]
            acc += M[r, c] * a[dc] + C[r, c] * v[dc] + K[r, c] * u[dc]
        for c in range(nv):
            acc += Cbv[r, c] * v[off + c] + Kbv[r, c] * u[off + c]
        out[d[r]] += acc
    for r in range(nv):
        acc = 0.0
        for c in range(nv):
            acc += Mv[r, c] * a[off + c] + Cv[r, c] * v[off + c] + Kv[r, c] * u[off + c]
        for c in range(m):
            dc = d[c]
            acc += Cvb[r, c] * v[dc] + Kvb[r, c] * u[dc]
        out[off + r] += acc


@njit(cache=_CACHE)
def _zero(mbb, cbb, kbb, cbv, kbv, cvb, kvb, pb, pv):  # pragma: no cover - compiled
    """Zero the stamp's output buffers (one call instead of nine)."""
    mbb[...] = 0.0
    cbb[...] = 0.0
    kbb[...] = 0.0
    cbv[...] = 0.0
    kbv[...] = 0.0
    cvb[...] = 0.0
    kvb[...] = 0.0
    pb[...] = 0.0
    pv[...] = 0.0


def _c64(x) -> np.ndarray:
    return np.ascontiguousarray(x, dtype=np.float64)


def elimination(module, p) -> tuple[tuple[str, ...], np.ndarray]:
    """(FULL_DOF_NAMES, T) of a vehicle module at parameters ``p``: q_full = T q.

    A module without constraints and without ``elimination_matrix`` (an older one, or a
    hand-made stand-in) gets T = I over its DOF_NAMES. A module with constraints needs the
    generated ``elimination_matrix``; without it a ValueError says to recompile it.
    """
    dofs = tuple(module.DOF_NAMES)
    full = tuple(getattr(module, "FULL_DOF_NAMES", dofs))
    make = getattr(module, "elimination_matrix", None)
    if make is not None:
        T = np.array(make(p), dtype=float).reshape(len(full), len(dofs))
        return full, T
    if full == dofs:
        return full, np.eye(len(dofs))
    name = getattr(module, "__name__", "the vehicle module")
    source = getattr(module, "__file__", None) or name
    raise ValueError(f"module {name!r} has constrained DOFs but no elimination_matrix: it was "
                     f"generated by an older vbgen; recompile it (vbgen compile <its vehicle "
                     f"file>, see the header of {source})")


def body_cgs(module, p) -> dict[str, np.ndarray] | None:
    """Body name → CG (x, y, z) in the vehicle frame (m) at parameters ``p``, from the module's
    ``BODY_NAMES`` and ``body_cgs``; None when the module has no ``body_cgs`` (an older one)."""
    make = getattr(module, "body_cgs", None)
    names = getattr(module, "BODY_NAMES", None)
    if make is None or names is None:
        return None
    cg = np.array(make(p), dtype=float).reshape(len(names), 3)
    return {str(n): cg[i].copy() for i, n in enumerate(names)}


class Vehicle:
    """A vehicle in a run: generated module + parameters + lane + start + speed law + direction.

    ``module`` is an imported generated module (API in docs/architecture.md). ``start`` is the
    lane coordinate s of the vehicle-frame origin at t = 0 (it may be on the approach).
    """

    def __init__(self, name: str, module, lane, roughness, *, start: float, speed: SpeedLaw,
                 direction: int = 1, offset: float = 0.0, params: dict | None = None):
        self.name = name
        self.module = module
        self.lane = lane
        self.roughness = roughness
        self.start = float(start)
        self.speed = speed
        self.direction = 1 if direction >= 0 else -1
        self.offset = float(offset)
        p = np.array(module.PARAM_DEFAULTS, dtype=float)
        for key, value in (params or {}).items():
            if key not in module.PARAM_NAMES:
                raise KeyError(f"vehicle {name}: no parameter {key!r}")
            p[module.PARAM_NAMES.index(key)] = float(value)
        self.p = p
        self.nv, self.nc = int(module.NV), int(module.NC)
        self.dof_names = tuple(module.DOF_NAMES)
        self.contact_names = tuple(module.CONTACT_NAMES)
        #: Every body DOF, the ones eliminated by constraints included, and T (nfull × nv)
        #: with q_full = T q at this vehicle's parameters.
        self.full_dof_names, self.T = elimination(module, p)
        #: Body name → CG (x, y, z) in the vehicle frame (m) at this vehicle's parameters;
        #: None for a module generated without ``body_cgs`` (an older vbgen).
        self.body_cg = body_cgs(module, p)
        self.Mv, self.Cv, self.Kv = (np.array(m, dtype=float) for m in module.vehicle_matrices(p))
        cm = module.contact_matrices(p)
        self.Kvc, self.Cvc = np.array(cm["Kvc"], float), np.array(cm["Cvc"], float)
        self.Kcc, self.Ccc = np.array(cm["Kcc"], float), np.array(cm["Ccc"], float)
        self.Mc = np.array(cm["Mc"], float)
        self.Fst = np.array(module.static_contact_forces(p), float)
        cx, cy = module.contact_positions(p)
        self.cx, self.cy = np.array(cx, float), np.array(cy, float)
        tracks = np.array([0 if t == "left" else 1 for t in module.CONTACT_TRACK], np.int64)
        self.track = tracks if self.direction > 0 else 1 - tracks
        self.cc_pairs = np.ascontiguousarray(module.CC_PAIRS, dtype=np.int64).reshape(-1, 2)
        self.vc_pairs = np.ascontiguousarray(module.VC_PAIRS, dtype=np.int64).reshape(-1, 2)
        w = int(lane.width)
        self.w = w
        npair, nvc = len(self.cc_pairs), len(self.vc_pairs)
        self._buf = dict(mbb=np.zeros((npair, w, w)), cbb=np.zeros((npair, w, w)),
                         kbb=np.zeros((npair, w, w)), cbv=np.zeros((nvc, w)),
                         kbv=np.zeros((nvc, w)), cvb=np.zeros((nvc, w)), kvb=np.zeros((nvc, w)),
                         pb=np.zeros((self.nc, w)), pv=np.zeros(self.nv))
        self.kernel_time = 0.0
        self._cs_cache: list = []

    # -- kinematics ---------------------------------------------------------------------------
    def s_ref(self, t: float) -> tuple[float, float, float]:
        """(s of the vehicle origin, u, a) at time t."""
        d, u, a = self.speed.at(t)
        return self.start + self.direction * d, u, a

    def contact_state(self, t: float) -> ContactState:
        """Contact positions, lane shape values and roughness at time t (the last two
        evaluations are cached: a step asks for t_eval and then t_{n+1}, which may coincide)."""
        for key, cs in self._cs_cache:
            if key == t:
                return cs
        return self._remember(t, self._contact_state(t))

    def _remember(self, t: float, cs: ContactState) -> ContactState:
        self._cs_cache = [(t, cs), self._cs_cache[0]] if self._cs_cache else [(t, cs)]
        return cs

    def _has_state(self, t: float) -> bool:
        return any(key == t for key, _ in self._cs_cache)

    def _positions(self, t: float):
        """(s, e, u, a) of the contacts at time t."""
        s0, u, a = self.s_ref(t)
        sgn = self.direction
        return s0 + sgn * self.cx, self.offset + sgn * self.cy, u, a

    def _contact_state(self, t: float, shape=None, rough=None, pos=None) -> ContactState:
        s, e, u, a = self._positions(t) if pos is None else pos
        sgn = self.direction
        dofs, N, dN, d2N = self.lane.shape(s, e) if shape is None else shape
        dofs = np.ascontiguousarray(dofs, dtype=np.int64)
        N = np.ascontiguousarray(N, dtype=float)
        dN = np.ascontiguousarray(dN, dtype=float) * sgn
        d2N = np.ascontiguousarray(d2N, dtype=float)
        r, dr, d2r = self.roughness.evaluate(s, self.track) if rough is None else rough
        return ContactState(t, u, a, s, e, dofs, N, dN, d2N, np.asarray(r, float),
                            np.asarray(dr, float) * sgn, np.asarray(d2r, float))

    def step_blocks(self, t: float, loc: np.ndarray) -> VehicleStep:
        """The vehicle's coupled blocks at time t (``loc``: scratch DOF map, all −1)."""
        cs = self.contact_state(t)
        b = self._buf
        _zero(b["mbb"], b["cbb"], b["kbb"], b["cbv"], b["kbv"], b["cvb"], b["kvb"], b["pb"],
              b["pv"])
        # Slots whose shape values are all zero (e.g. the axial and lateral DOFs of a deck beam
        # under a vertical contact) contribute nothing: drop them, so the solver's correction
        # works on fewer DOFs.
        dofs = np.where((cs.dofs >= 0) & ((cs.N != 0.0) | (cs.dN != 0.0) | (cs.d2N != 0.0)),
                        cs.dofs, -1)
        t0 = time.perf_counter()
        self.module.stamp(self.p, dofs, cs.N, cs.dN, cs.d2N, float(cs.u), float(cs.a),
                          cs.r, cs.dr, cs.d2r, b["mbb"], b["cbb"], b["kbb"], b["cbv"], b["kbv"],
                          b["cvb"], b["kvb"], b["pb"], b["pv"])
        self.kernel_time += time.perf_counter() - t0
        # One compiled call: unique DOFs, local dense blocks and the contacts' factor L.
        U, M, C, K, Cbv, Kbv, Cvb, Kvb, pbl, L = _local_blocks(
            dofs, cs.N, loc, self.cc_pairs, self.vc_pairs, b["mbb"], b["cbb"], b["kbb"],
            b["cbv"], b["kbv"], b["cvb"], b["kvb"], b["pb"], self.nv)
        if len(U) == 0:
            L = None
        return VehicleStep(U, M, C, K, Cbv, Kbv, Cvb, Kvb, pbl, b["pv"].copy(), cs, L)

    def contact_forces(self, cs: ContactState, ub, vb, ab, q, qd) -> np.ndarray:
        """Total contact forces F (Nc,) at the state: positive pressing down on the road.

        F = Fst + Kvcᵀq + Cvcᵀq̇ + Kcc·Zc + Ccc·Żc + Mc·Z̈c, with Zc, Żc, Z̈c of eqs. (25)–(31).
        """
        if np.ndim(self.Mc) == 1:  # compiled: the same sums, without ~20 small array ops
            return _contact_forces(cs.dofs, cs.N, cs.dN, cs.d2N, cs.r, cs.dr, cs.d2r,
                                   float(cs.u), float(cs.a), ub, vb, ab, _c64(q), _c64(qd),
                                   self.Fst, self.Kvc, self.Cvc, self.Kcc, self.Ccc, self.Mc)
        d = np.where(cs.dofs >= 0, cs.dofs, 0)
        mask = cs.dofs >= 0
        gu = np.where(mask, ub[d], 0.0)
        gv = np.where(mask, vb[d], 0.0)
        ga = np.where(mask, ab[d], 0.0)
        u, a = cs.u, cs.a
        Z = np.sum(cs.N * gu, axis=1) + cs.r
        Zd = np.sum(cs.N * gv + u * cs.dN * gu, axis=1) + u * cs.dr
        Zdd = (np.sum(cs.N * ga + 2 * u * cs.dN * gv + (u * u * cs.d2N + a * cs.dN) * gu, axis=1)
               + a * cs.dr + u * u * cs.d2r)
        return (self.Fst + self.Kvc.T @ q + self.Cvc.T @ qd + self.Kcc @ Z + self.Ccc @ Zd
                + self.Mc * Zdd)

    def travel_bounds(self) -> tuple[float, float]:
        """(rearmost, foremost) contact offset along the travel direction (m)."""
        return float(self.cx.min()), float(self.cx.max())

    def static_state(self, cs: ContactState) -> tuple[np.ndarray, np.ndarray]:
        """Vehicle DOFs and velocities of static equilibrium on the rough road at rest bridge.

        Kv q = −Kvc r (q measured from equilibrium on level rigid ground); the velocity is the
        quasi-static q̇ = −Kv⁻¹ Kvc u r' so the vehicle starts following the road.
        """
        return self.static_solution(float(cs.u), cs.r, cs.dr)

    def static_solution(self, u: float, r: np.ndarray, dr: np.ndarray
                        ) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`static_state` from the speed u and the road's profile r and slope r' under
        the contacts (dr: the slope along the travel direction, as ContactState holds it)."""
        q = np.linalg.solve(self.Kv, -self.Kvc @ r)
        qd = np.linalg.solve(self.Kv, -self.Kvc @ (u * dr))
        return q, qd


# ---------------------------------------------------------------------------------------------
# The coupled system
# ---------------------------------------------------------------------------------------------

#: Vehicles on several lanes (or profiles) in one fleet over the lanes' own fleets (False:
#: one fleet per lane and profile, the stage-by-stage path; tests compare the two).
MERGE_LANES = True


class CoupledSystem:
    """Bridge (sparse Mb, Cb, Kb over free DOFs) + vehicles, in one vector [x_b, x_v1, …]."""

    def __init__(self, Mb, Cb, Kb, vehicles: list[Vehicle]):
        self.Mb, self.Cb, self.Kb = (sp.csr_matrix(m) for m in (Mb, Cb, Kb))
        self.nb = self.Mb.shape[0]
        self.vehicles = list(vehicles)
        self.offsets = []
        off = self.nb
        for v in self.vehicles:
            self.offsets.append(off)
            off += v.nv
        self.size = off
        self._loc = np.full(self.nb, -1, np.int64)
        self._fleets = None

    def fleets(self) -> list:
        """The vehicles grouped by (lane, roughness profile), for the time loop's fast path
        (built on first use; a fleet's buffers hold its contacts at its last evaluated time)."""
        if self._fleets is None:
            groups: dict = {}
            for i, v in enumerate(self.vehicles):
                groups.setdefault((id(v.lane), id(v.roughness)), []).append(i)
            self._fleets = [Fleet([self.vehicles[i] for i in idx], idx,
                                   [self.offsets[i] for i in idx], self.nb)
                            for idx in groups.values()]
            for fleet in self._fleets:   # vbgen's own lane and roughness: compiled kinematics
                if FleetKinematics.usable(fleet):
                    fleet.kinematics = FleetKinematics(fleet)
            if MERGE_LANES and len(self._fleets) > 1:
                # one fleet of every vehicle, in order, over the lanes' own fleets: the packed
                # blocks and the compiled step then take every scenario (docs/architecture.md);
                # moving forces too, and lanes of different shape widths (the widest is the
                # fleet's, the others' slots padded with empty ones)
                whole = Fleet(self.vehicles, list(range(len(self.vehicles))), self.offsets,
                              self.nb)
                whole.join_parts([(f, f.index) for f in self._fleets])
                self._fleets = [whole]
        return self._fleets

    def contact_shapes(self, t: float) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """(dofs, N, Fst) of every contact at time t, one triple per fleet (vehicles sharing a
        lane and a profile): dofs and N (n, w) as ``lane.shape`` gives them, Fst (n,) the
        static contact forces (N, positive pressing down). For the static companion run."""
        out = []
        for f in self.fleets():
            dofs, N = f.contacts(t)
            out.append((dofs, N, f.Fst))
        return out

    def split(self, x: np.ndarray):
        """(x_b, [x_v]) views of a full vector."""
        return x[: self.nb], [x[o: o + v.nv] for o, v in zip(self.offsets, self.vehicles)]

    def blocks(self, t: float) -> list[VehicleStep]:
        """Every vehicle's blocks at time t."""
        self.prefetch(t)
        return [v.step_blocks(t, self._loc) for v in self.vehicles]

    def prefetch(self, t: float) -> None:
        """Contact states at time t of all vehicles that share a lane and a roughness profile,
        with one ``lane.shape`` and one ``roughness.evaluate`` call per group (the per-call
        overhead, not the arithmetic, is what a step pays). Results go to each vehicle's cache;
        on any error nothing is stored, so the per-vehicle call reports it with its own context.
        """
        groups: dict = {}
        for v in self.vehicles:
            if not v._has_state(t):
                groups.setdefault((id(v.lane), id(v.roughness)), []).append(v)
        for vs in groups.values():
            if len(vs) < 2:
                continue
            try:
                pos = [v._positions(t) for v in vs]
                s = np.concatenate([p[0] for p in pos])
                e = np.concatenate([p[1] for p in pos])
                track = np.concatenate([v.track for v in vs])
                shp = [np.asarray(x) for x in vs[0].lane.shape(s, e)]
                rgh = [np.asarray(x) for x in vs[0].roughness.evaluate(s, track)]
            except Exception:  # noqa: BLE001 - the per-vehicle path raises it with context
                continue
            at = 0
            for v, p in zip(vs, pos):
                a, b = at, at + v.nc
                at = b
                v._remember(t, v._contact_state(t, [x[a:b] for x in shp],
                                                [x[a:b] for x in rgh], p))

    def load(self, steps: list[VehicleStep]) -> np.ndarray:
        """The full load vector P(t) of these blocks."""
        P = np.zeros(self.size)
        for st, off, v in zip(steps, self.offsets, self.vehicles):
            P[st.dofs] += st.pb  # unique per vehicle
            P[off: off + v.nv] += st.pv
        return P

    def apply(self, steps, u, v, a, bridge_damping: Callable | None = None) -> np.ndarray:
        """M·a + C·v + K·u of the coupled system at these blocks (full vectors; ``u`` may be
        None for u = 0, which skips the bridge K product — Wilson-θ and Newmark have hK = 0)."""
        skip_k = u is None
        if skip_k:
            u = _ZERO(self.size)
        ub, uv = self.split(u)
        vb, vv = self.split(v)
        ab, av = self.split(a)
        out = np.zeros(self.size)
        Cb = bridge_damping or (lambda x: self.Cb @ x)
        out[: self.nb] = self.Mb @ ab + Cb(vb)
        if not skip_k:
            out[: self.nb] += self.Kb @ ub
        for st, off, veh in zip(steps, self.offsets, self.vehicles):
            # compiled: the vehicle rows and its coupling terms on its (unique) bridge DOFs
            _apply_vehicle(out, off, np.asarray(st.dofs, np.int64), st.M, st.C, st.K, st.Cbv,
                           st.Kbv, st.Cvb, st.Kvb, veh.Mv, veh.Cv, veh.Kv, u, v, a)
        return out

    def solver_blocks(self, steps, coefficients) -> list[CouplingBlock]:
        """The effective blocks cM·M + cC·C + cK·K for the linear solver."""
        cM, cC, cK = coefficients
        return [CouplingBlock(st.dofs, cM * st.M + cC * st.C + cK * st.K,
                              cC * st.Cbv + cK * st.Kbv, cC * st.Cvb + cK * st.Kvb, st.L)
                for st in steps]

    def effective_vehicle_matrices(self, coefficients) -> list[np.ndarray]:
        """A_vv = cM·Mv + cC·Cv + cK·Kv per vehicle."""
        cM, cC, cK = coefficients
        return [cM * v.Mv + cC * v.Cv + cK * v.Kv for v in self.vehicles]

    def initial_state(self, t0: float = 0.0, bridge_damping=None) -> State:
        """Vehicles in static equilibrium on the road at their start, the bridge at rest;
        a0 from the coupled equation of motion at t0 (M a0 = P0 − C v0 − K u0).

        Formed through the fleets (:meth:`fleets`), the kernels the time loop runs anyway,
        so a first run compiles no per-vehicle kernel for it; :meth:`initial_state_by_vehicle`
        is the same arithmetic vehicle by vehicle (the tests compare the two). The bridge is
        at rest, so its damping (``bridge_damping``, used by the per-vehicle form) adds
        nothing here."""
        u = np.zeros(self.size)
        v = np.zeros(self.size)
        fleets = self.fleets()
        for f in fleets:
            f.evaluate(t0, 0)
            _, _, _, _, _, r, dr, _ = f.slot[0]
            for i, veh in enumerate(f.vehicles):
                c0, c1 = int(f.coff[i]), int(f.coff[i + 1])
                off = int(f.voff[i])
                u[off: off + veh.nv], v[off: off + veh.nv] = veh.static_solution(
                    float(f.uv[0, i]), r[c0:c1], dr[c0:c1])
        applied = np.zeros(self.size)     # the vehicles' terms of M·a + C·v + K·u (a = 0)
        P = np.zeros(self.size)
        blocks: list = [None] * len(self.vehicles)
        for f in fleets:
            f.blocks(t0, (1.0, 0.0, 0.0), False, u, v, np.zeros(self.size), applied, P,
                     self._loc, blocks)
        # the bridge's own M·a + C·v + K·u is zero: it is at rest
        rhs = P - applied
        return self._initial_accelerations(t0, u, v, rhs,
                                           [(b.dofs, b.D) for b in blocks if len(b.dofs)])

    def initial_state_by_vehicle(self, t0: float = 0.0, bridge_damping=None) -> State:
        """:meth:`initial_state` by the per-vehicle methods (``blocks``, ``load``, ``apply``)."""
        steps = self.blocks(t0)
        u = np.zeros(self.size)
        v = np.zeros(self.size)
        for st, off, veh in zip(steps, self.offsets, self.vehicles):
            q, qd = veh.static_state(st.contacts)
            u[off: off + veh.nv] = q
            v[off: off + veh.nv] = qd
        rhs = self.load(steps) - self.apply(steps, u, v, np.zeros(self.size), bridge_damping)
        return self._initial_accelerations(t0, u, v, rhs,
                                           [(st.dofs, st.M) for st in steps if len(st.dofs)])

    def _initial_accelerations(self, t0, u, v, rhs, mass_blocks) -> State:
        """The state at t0 from its u, v and the right-hand side P0 − C v0 − K u0: the bridge's
        accelerations from its mass matrix with the vehicles' contact masses (``mass_blocks``:
        (DOFs, block)) added, each vehicle's from its own."""
        a = np.zeros(self.size)
        rb = rhs[: self.nb]
        if np.any(rb != 0.0) or mass_blocks:
            Mfull = sp.csc_matrix(self.Mb)
            if mass_blocks:   # summed as COO triplets (a LIL copy of a large deck: tens of ms)
                rows = np.concatenate([np.repeat(d, len(d)) for d, _ in mass_blocks])
                cols = np.concatenate([np.tile(d, len(d)) for d, _ in mass_blocks])
                vals = np.concatenate([np.asarray(Mc, float).ravel() for _, Mc in mass_blocks])
                Mfull = Mfull + sp.csc_matrix((vals, (rows, cols)), shape=Mfull.shape)
            try:
                lu = spla.splu(Mfull)
                a[: self.nb] = lu.solve(rb)
            except RuntimeError as exc:
                raise SimulationError(
                    f"cannot start with a vehicle on the bridge: the bridge mass matrix is "
                    f"singular ({exc}). Fix: start the vehicles on the approach, or use a "
                    "consistent mass matrix") from None
        for off, veh in zip(self.offsets, self.vehicles):
            a[off: off + veh.nv] = np.linalg.solve(veh.Mv, rhs[off: off + veh.nv])
        return State(t0, u, v, a)


# ---------------------------------------------------------------------------------------------
# Time loop
# ---------------------------------------------------------------------------------------------

@dataclass
class RunLog:
    """What happened in a run: completion, stop reason, lift-off events and the time split."""

    complete: bool = True
    stop_reason: str = ""
    steps_done: int = 0
    lift_off: list = field(default_factory=list)  # (t, vehicle, contact, force N)
    timers: dict = field(default_factory=dict)
    #: The unilateral contact's summary (docs/contact.md; empty for the linear model)
    contact: dict = field(default_factory=dict)
    #: The last state reached (at the last step done): a traffic stream goes on from it with
    #: another set of vehicles (vbgen.coupled.stream)
    state: Any = None
    #: The run's UnilateralContact (None for the linear model): a stream's next stretch takes
    #: its tyres' set over from it (``run(..., contact_from=)``)
    unilateral: Any = None


def run(system: CoupledSystem, integ, solver, n_steps: int, *, t0: float = 0.0,
        record: Callable | None = None, progress: Callable | None = None,
        warn: Callable | None = None, compiled_step: bool = True,
        size_limit: float | None = None, contact: str = "linear",
        max_iterations: int = MAX_ITERATIONS, initial: State | None = None,
        solver_ready: bool = False, contact_from=None) -> RunLog:
    """Integrate the coupled system ``n_steps`` steps of ``integ.dt`` from t0.

    ``solver`` is set up here with the integrator's coefficients (and told the lane DOFs).
    ``record(step, state, forces)`` is called at t0 and after each step with
    the contact forces of every vehicle (list of (Nc,) arrays). The run stops early, with
    ``RunLog.complete`` False and ``stop_reason`` naming the step and time, on a non-finite
    state, on a diverging one (:func:`divergence_limits`: a displacement beyond ``size_limit``
    (m; default the length of the bridge the lanes cross), or a velocity or acceleration that
    no step of that size can come from), and on KeyboardInterrupt (the reason starts with
    "interrupted"); the results recorded so far stay (``steps_done`` counts the recorded
    steps). A tyre whose total force turns tensile is reported once per episode through
    ``warn(message)`` and in ``RunLog.lift_off``.

    A step's blocks and solve take one of two paths, both kept. The *reference path* is
    :meth:`_Loop.reference_step`, stage by stage: the fleets' blocks, then the solver's own
    ``solve``/``solve_packed`` (any solver, any integrator, any number of fleets; the solver's
    timers split its work). The *fast path* is :meth:`_Loop.fast_step`: the stamps, then
    :class:`vbgen.coupled.fused.CoupledStep`, the step's coupled-only work as one compiled call
    (one fleet of every vehicle, the fast solver in "partial" mode, the load at t_eval only).
    The fast path is taken whenever it applies; ``compiled_step=False`` forces the reference
    path. The two give the same numbers to round-off:
    ``tests/coupled/test_fused.py::test_compiled_step_equals_the_stage_by_stage_path``
    compares them. (Not to be confused with the *reference solver* (a), ``make_solver
    ("reference")``, which either path can be checked against.)

    Timers (s): ``loop`` the whole time loop (after the set-up and the first record),
    ``blocks`` the vehicles' blocks and their part of the right-hand side (contact
    kinematics, stamps, local and effective blocks, load and coupling terms), ``rhs`` the
    integrator history and the bridge's M·hM + C·hC (+ K·hK), ``solve`` the linear solver,
    ``update`` the integrator update, ``record`` the contact forces at t_{n+1} and ``record``.
    On the fast path the step's work after the stamps is in ``solve`` (the number of such
    steps in ``compiled_steps``). On a large bridge that call runs the bridge's part of the
    step (its history products M·hM + C·hC, whose time is then in ``solve`` too, and its
    substitutions) and the vehicles' part on two threads (``overlapped_steps`` counts those
    steps), and the next step's contact kinematics beside its back substitution (their time is
    then in ``solve`` as well).

    ``contact``: "linear" (the paper's, the default) or "unilateral": a tyre whose total force
    would turn tensile leaves the road and lands again when it penetrates, each step solved
    again until its set of tyres in contact settles (at most ``max_iterations`` solves, else
    the run stops incomplete); ``RunLog.contact`` then holds the events and iteration counts
    (vbgen.coupled.contact, docs/contact.md). ``initial``, ``solver_ready``: see _set_up;
    ``contact_from``: a RunLog.unilateral whose vehicles keep their tyres' set (a stream)."""
    log = RunLog()
    state, products, fleets = _set_up(system, integ, solver, t0, initial, solver_ready)
    plan = integ.plan(t0)
    uni = _unilateral(contact, system, solver, fleets, integ, plan, max_iterations, contact_from)
    log.unilateral = uni
    forces_at = _forces_recorder(system, fleets, log, None if uni else warn, uni)
    if record:
        record(0, state, forces_at(state, plan.t_eval))
    acc = [0.0, 0.0, 0.0]       # the rhs, update and record timers, kept by an interrupt
    t_loop = time.perf_counter()
    loop = _Loop(system, integ, solver, fleets, products, t0, n_steps,
                 compiled_step and plan.load_times == (plan.t_eval,))
    loop.contact = uni
    limits = divergence_limits(system, integ.dt, size_limit)
    try:
        _steps(loop, state, plan, log, limits, record, forces_at, progress, acc)
    except KeyboardInterrupt:
        # Ctrl-C (or a SIGTERM handler that raises it): a clean, incomplete log, so that the
        # caller can write what was recorded
        _stop_interrupted(log, t0, integ.dt)
    except SystemError as exc:
        # a signal that lands while numba's compiled code calls back into Python reaches here
        # as a SystemError whose cause is the KeyboardInterrupt: the same interrupt
        if not _caused_by_interrupt(exc):
            raise
        _stop_interrupted(log, t0, integ.dt)
    log.timers, log.state = loop.timers(time.perf_counter() - t_loop, *acc), loop.last_state
    if uni is not None:
        log.contact = uni.summary()
        log.timers["contact_check"] = uni.t_check
    return log


def _unilateral(contact: str, system, solver, fleets, integ, plan, max_iterations,
                carry=None):
    """The run's :class:`~vbgen.coupled.contact.UnilateralContact`, or None for "linear"."""
    if contact == "linear":
        return None
    if contact != "unilateral":
        raise ValueError(f"contact must be one of {', '.join(MODELS)}, not {contact!r}")
    if plan.load_times != (plan.t_eval,):
        raise ValueError("contact: unilateral needs the load at the evaluation time only "
                         "(an integrator load interpolated between times is not supported)")
    if max_iterations < 1:
        raise ValueError(f"max_iterations must be at least 1, got {max_iterations}")
    return UnilateralContact(system, solver, fleets, integ.coefficients, max_iterations, carry)


def _steps(loop: "_Loop", state: State, plan, log: RunLog, limits, record, forces_at,
           progress, acc: list) -> None:
    """The time loop of :func:`run` from ``state`` (``plan`` that of its first step): steps,
    stops (in ``log``) and records; ``acc`` collects the rhs, update and record timers."""
    integ, t0, n_steps, dt = loop.integ, loop.t0, loop.n_steps, loop.integ.dt
    take_step = loop.reference_step if loop.fused is None else loop.fast_step
    lu, lv, la = limits
    next_plan = plan
    uni = loop.contact
    loop.last_state = state
    for step in range(n_steps):
        plan = next_plan
        c0 = time.perf_counter()
        hM, hC, hK = integ.history(state)
        # the bridge's products (c1 after them), the next step's plan, blocks and solve (to c3)
        if uni is None:
            x, ok, next_plan, c1, c3 = take_step(step, plan, hM, hC, hK)
            status = "ok" if ok else "non-finite"
        else:        # solved again until the tyres' contact set settles (update included)
            x, status, next_plan, c1, c3 = uni.step(loop, step, plan, state, hM, hC, hK)
        if status != "ok":
            _stop_step(log, status, uni, step, t0 + (step + 1) * dt, dt)
            return
        if uni is None:
            state = integ.update(state, x)
            state = State(t0 + (step + 1) * dt, state.u, state.v, state.a)
        else:
            state = x
        c4 = time.perf_counter()
        acc[0] += c1 - c0
        acc[1] += c4 - c3
        # one compiled pass: finite, and no displacement, velocity or acceleration beyond its
        # limit (a NaN fails every comparison, so this is also the NaN/Inf check)
        if not _bounded(state.u, state.v, state.a, lu, lv, la):
            _stop_unbounded(log, step, state, dt, limits, loop.system)
            return
        if record:
            c5 = time.perf_counter()
            # t_{n+1} for the record and the next step's t_eval in one evaluation
            record(step + 1, state,
                   forces_at(state, next_plan.t_eval if step + 1 < n_steps else None))
            acc[2] += time.perf_counter() - c5
        log.steps_done = step + 1      # after the record: an interrupt inside it drops the row
        loop.last_state = state
        if progress:
            progress(step + 1, n_steps)


def _set_up(system: CoupledSystem, integ, solver, t0: float, initial=None,
            solver_ready: bool = False):
    """The solver set up with the integrator's coefficients (and told the lane DOFs; only
    given the vehicles (``set_vehicles``) when ``solver_ready``: it was set up by an earlier
    run, as a traffic stream's stretches are, vbgen.coupled.stream), the initial state
    (``initial``, a state at t0, else the static equilibrium on a bridge at rest), the bridge's history products M·hM + C·hC (+ K·hK) as one compiled
    pass (None when the solver uses a damping of its own, the modal solver's) and fresh fleets
    (no kinematics or lift-off flags from an earlier run). Returns (state, products, fleets)."""
    coeffs = integ.coefficients
    if solver_ready:
        solver.set_vehicles(system.effective_vehicle_matrices(coeffs))
    else:
        solver.setup(system.Mb, system.Cb, system.Kb, coeffs,
                     system.effective_vehicle_matrices(coeffs))
        lane_dofs = _lane_dofs(system)
        if lane_dofs is not None:
            solver.prepare(lane_dofs)
    system._fleets = None       # fresh fleets: no kinematics or lift-off flags of an earlier run
    if initial is not None:
        if len(initial.u) != system.size:
            raise ValueError(f"initial state of {len(initial.u)} DOFs for a system of "
                             f"{system.size}")
        state = initial
    else:                       # through the run's fleets (they keep t0's kinematics)
        state = system.initial_state(t0, solver.bridge_damping)
    products = None
    if (type(solver).bridge_damping is LinearSolver.bridge_damping
            and HistoryProducts.usable(system.Mb, solver._Cb_csr, system.Kb)):
        products = HistoryProducts(system.Mb, solver._Cb_csr,
                                   None if not integ.needs_hK else system.Kb)
    return state, products, system.fleets()


def _forces_recorder(system: CoupledSystem, fleets, log: RunLog, warn: Callable | None,
                     uni=None):
    """``forces_at(state, t_next)``: the contact forces of every vehicle at the state (list
    by vehicle), with ``t_next`` (the next step's t_eval) evaluated in the same call; a contact
    turning tensile goes to ``log.lift_off`` and ``warn``. With unilateral contact ``uni`` the
    forces of its last check of this state (the tyres in the air at zero), no lift-off."""
    nveh = len(system.vehicles)
    names = [(v.name, v.contact_names) for v in system.vehicles]

    def forces_at(state, t_next):
        if uni is not None:
            out = uni.forces(state, t_next)
            if out is not None:
                return out
        out = [None] * nveh
        events = []
        for f in fleets:
            F, new = f.forces(state, t_next)
            if uni is not None:      # a quiet step's record: every tyre on the road
                uni.recorded(F, new)
            events.extend(new)
            for vi, sl in f.cslices:
                out[vi] = F[sl]
        for vi, j, Fj in (sorted(events) if uni is None else ()):
            name, cnames = names[vi]
            log.lift_off.append((state.t, name, cnames[j], Fj))
            if warn:
                warn(f"lift-off at t = {state.t:.4f} s: vehicle {name}, contact "
                     f"{cnames[j]} (total contact force {Fj:.4g} N is tensile; "
                     "the linear contact model no longer holds)")
        return out

    return forces_at


class _Loop:
    """The time loop's per-run constants, its two ways of taking a step and their timers.

    :meth:`reference_step` is the reference path (stage by stage), :meth:`fast_step` the fast
    path (:class:`~vbgen.coupled.fused.CoupledStep`); see :func:`run`. Each takes (step, plan,
    hM, hC, hK) and returns (x, ok, next_plan, c1, c3): the solution (None when not ok: a
    non-finite load or block, nothing solved), the next step's plan, and the times after the
    bridge's products and after the solve. Both add to ``t_blocks`` and ``t_solve``.
    """

    __slots__ = ("system", "integ", "solver", "fleets", "products", "t0", "n_steps", "coeffs",
                 "damp", "nb", "size", "Mb", "Kb", "skip_k", "vsl", "loc", "nveh", "packed",
                 "fused", "t_blocks", "t_solve", "n_compiled", "contact", "last_state")

    def __init__(self, system, integ, solver, fleets, products, t0, n_steps, compiled):
        self.system, self.integ, self.solver, self.fleets = system, integ, solver, fleets
        self.products, self.t0, self.n_steps = products, t0, n_steps
        self.coeffs = integ.coefficients
        self.damp = solver.bridge_damping
        self.nb, self.size = system.nb, system.size
        self.Mb, self.Kb = system.Mb, system.Kb
        self.skip_k = not integ.needs_hK
        self.vsl = [slice(o, o + v.nv) for o, v in zip(system.offsets, system.vehicles)]
        self.loc = system._loc
        nveh = self.nveh = len(system.vehicles)
        # one fleet holding every vehicle in order (vehicles in line on one lane, or every
        # lane's in one fleet): its blocks go to the solver packed, with no per-vehicle
        # objects; moving forces too (no DOFs: their contacts' Q = 0 gives them no rank)
        self.packed = (hasattr(solver, "solve_packed") and len(fleets) == 1
                       and fleets[0].index == list(range(nveh)))
        # ... and with the fast solver's default mode (and the load at t_eval only), the fast
        # path: the coupled-only work of a step is one compiled call after the stamps
        self.fused = None
        if compiled and self.packed and CoupledStep.usable(solver, fleets, nveh):
            # the overlapped step looks one lane's kinematics ahead inside its compiled call;
            # a fleet over several lanes takes the serial step
            self.fused = CoupledStep(fleets[0], solver, self.size, self.loc, products=products,
                                     overlap=False if fleets[0].parts is not None else None)
        self.t_blocks = self.t_solve = 0.0
        self.n_compiled = 0
        self.contact = None     # the run's UnilateralContact, if any (set by run)
        self.last_state = None  # the state after the last step taken (set by _steps)

    def timers(self, t_loop, t_rhs, t_update, t_record) -> dict:
        """``RunLog.timers`` of the run (see :func:`run`)."""
        fused = self.fused
        return {"loop": t_loop, "blocks": self.t_blocks, "rhs": t_rhs, "solve": self.t_solve,
                "update": t_update,
                "record": t_record, "kernel": sum(v.kernel_time for v in self.system.vehicles),
                "solver": self.solver.timers.as_dict(), "compiled_steps": self.n_compiled,
                "overlapped_steps": fused.overlapped if fused is not None else 0,
                # compiled steps whose correction GMRES solved, its products, and its solves
                # that did not converge (those steps took the direct correction)
                "iterative_steps": int(fused.krylov[0]) if fused is not None else 0,
                "krylov_products": int(fused.krylov[1]) if fused is not None else 0,
                "krylov_fallbacks": int(fused.krylov[2]) if fused is not None else 0}

    def bridge_products(self, hM, hC, hK):
        """The bridge's M·hM + C·hC (+ K·hK)."""
        if self.products is not None:
            return self.products(hM, hC, None if self.skip_k else hK)
        nb = self.nb
        rb = self.Mb @ hM[:nb]
        rb += self.damp(hC[:nb])
        if not self.skip_k:
            rb += self.Kb @ hK[:nb]
        return rb

    def reference_step(self, step, plan, hM, hC, hK):
        """The reference path of a step, stage by stage: the fleets' blocks with the vehicles'
        part of the right-hand side, the right-hand side, a finite check, the solver."""
        nb, size = self.nb, self.size
        out, P = np.zeros(size), np.zeros(size)
        out[:nb] = self.bridge_products(hM, hC, hK)
        c1 = time.perf_counter()
        integ = self.integ
        # the next step's plan depends on time alone
        next_plan = integ.plan(self.t0 + (step + 1) * integ.dt)
        t_eval, fleets, coeffs, skip_k = plan.t_eval, self.fleets, self.coeffs, self.skip_k
        if self.packed:
            blocks = fleets[0].blocks(t_eval, coeffs, skip_k, hK, hC, hM, out, P, self.loc,
                                      None, packed=True)
        else:
            blocks = [None] * self.nveh
            for f in fleets:
                f.blocks(t_eval, coeffs, skip_k, hK, hC, hM, out, P, self.loc, blocks)
        # rhs = P̃ + M·hM + C·hC + K·hK; the load at t_eval came with the blocks, a load at
        # other times (HHT-α with an interpolated load) comes through the general path
        if plan.load_times == (t_eval,):
            P *= plan.load_weights[0]
            P += out
            rhs = P
        else:
            system = self.system
            rhs = sum(w * (P if ti == t_eval else system.load(system.blocks(ti)))
                      for ti, w in zip(plan.load_times, plan.load_weights)) + out
        c2 = time.perf_counter()
        # a NaN/Inf load or block makes x non-finite whatever the solver does (and some
        # solvers' dense kernels refuse such input): stop here, as for a non-finite state
        ok = _finite(rhs) and all(_finite(f.vals) for f in fleets)
        x = None
        if ok:
            if self.packed:
                x_b, x_v = self.solver.solve_packed(blocks, rhs[:nb], rhs[nb:])
            else:
                x_b, x_v = self.solver.solve(blocks, rhs[:nb], [rhs[s] for s in self.vsl])
            x = np.concatenate([x_b] + list(x_v))
        c3 = time.perf_counter()
        self.t_blocks += c2 - c1
        self.t_solve += c3 - c2
        return x, ok, next_plan, c1, c3

    def fast_step(self, step, plan, hM, hC, hK):
        """The fast path of a step: the stamps, then one compiled call
        (:class:`~vbgen.coupled.fused.CoupledStep`, which may look the kinematics ahead to the
        next step's t_eval). A touched DOF outside the solver's precomputed G is added to it,
        and that step is solved by the packed path (``P`` then holds the right-hand side)."""
        fused, nb = self.fused, self.nb
        out, P = fused.out, fused.P     # its buffers, reused (nothing keeps them past the step)
        out[nb:] = 0.0
        P[:] = 0.0
        if not fused.forms_products:
            out[:nb] = self.bridge_products(hM, hC, hK)
        c1 = time.perf_counter()
        integ = self.integ
        # the next step's plan depends on time alone; the overlapped step uses its t_eval to
        # look the fleet's kinematics ahead
        next_plan = integ.plan(self.t0 + (step + 1) * integ.dt)
        f = fused.fleet
        c2 = time.perf_counter()
        f.stamp(plan.t_eval)
        t_stamp = time.perf_counter() - c2
        status, U, vals = fused(self.coeffs, self.skip_k, hK, hC, hM, out, P,
                                plan.load_weights[0],
                                next_plan.t_eval if step + 1 < self.n_steps else None,
                                plan.t_eval)
        ok = status != NON_FINITE
        x = None
        if status == EXTEND:
            x_b, x_v = self.solver.solve_packed(f.packed(U, vals), P[:nb], P[nb:])
            x = np.concatenate([x_b] + list(x_v))
        elif ok:
            x = fused.x
            self.n_compiled += 1
        c3 = time.perf_counter()
        self.t_blocks += t_stamp
        self.t_solve += c3 - c1 - t_stamp
        return x, ok, next_plan, c1, c3


def _stop_step(log: RunLog, status: str, uni, step: int, t: float, dt: float) -> None:
    """Mark the run stopped in step ``step`` + 1: a non-finite load or block, or a tyre
    contact set that did not settle (``uni.unsettled`` says where)."""
    if status == "unsettled":
        log.complete = False
        log.stop_reason = uni.unsettled
        return
    _stop_non_finite(log, step, t, dt)


def _stop_non_finite(log: RunLog, step: int, t: float, dt: float) -> None:
    """Mark the run stopped by a NaN/Inf at step ``step`` + 1 (time t)."""
    log.complete = False
    log.stop_reason = (f"non-finite response (NaN or Inf) at step {step + 1}, "
                       f"t = {t:.6g} s; results up to t = {t - dt:.6g} s "
                       "are kept and marked incomplete")


def _caused_by_interrupt(exc: BaseException) -> bool:
    """True if a KeyboardInterrupt is in the chain of causes of ``exc``."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False


def _stop_interrupted(log: RunLog, t0: float, dt: float) -> None:
    """Mark the run interrupted after its last recorded step."""
    k = log.steps_done
    log.complete = False
    log.stop_reason = (f"interrupted (KeyboardInterrupt) after step {k}, t = {t0 + k * dt:.6g} s; "
                       f"results up to t = {t0 + k * dt:.6g} s are kept and marked incomplete")


#: Margins on |v|·Δt and |a|·Δt² against the size limit (see :func:`divergence_limits`).
VELOCITY_MARGIN, ACCELERATION_MARGIN = 10.0, 100.0
#: The size limit (m) of a run whose lanes cross no bridge of known length.
DEFAULT_SIZE_LIMIT = 1000.0


def divergence_limits(system: CoupledSystem, dt: float, size_limit: float | None = None
                      ) -> tuple[float, float, float]:
    """(|u|, |v|, |a|) limits of a run: beyond any of them the response is diverging.

    L = ``size_limit`` (m), by default the longest bridge part of the vehicles' lanes (at least
    1 m; :data:`DEFAULT_SIZE_LIMIT` if no lane crosses a bridge of known length): a linear,
    small-displacement model never deflects by the length of its bridge (nor rotates by L rad),
    so |u| ≤ L. The velocity and acceleration of every integrator here are differences of
    displacements over Δt and Δt² (Newmark's a_{n+1} = (u_{n+1} − u_n − Δt v_n)/(βΔt²) − …), so
    for a bounded response |v|·Δt and |a|·Δt² stay of the order of the displacements; the limits
    |v| ≤ 10 L/Δt and |a| ≤ 100 L/Δt² leave room for Wilson-θ's overshoot of its first steps and
    catch a growth that hides in v and a (a DOF without mass, whose u equilibrium fixes).
    """
    if size_limit is None:
        spans = [lane.bridge_end - lane.bridge_start for lane in {id(v.lane): v.lane
                                                                   for v in system.vehicles}.values()
                 if getattr(lane, "bridge_start", None) is not None
                 and getattr(lane, "bridge_end", None) is not None]
        size_limit = max(max(spans), 1.0) if spans else DEFAULT_SIZE_LIMIT
    L = float(size_limit)
    if not L > 0.0:
        raise ValueError(f"size_limit must be positive, got {size_limit!r}")
    return L, VELOCITY_MARGIN * L / dt, ACCELERATION_MARGIN * L / (dt * dt)


@njit(cache=_CACHE, no_cpython_wrapper=True)
def _below(x, lim):  # pragma: no cover - compiled
    """True when |x_i| ≤ lim for every entry (False for a NaN: it fails the comparison). An
    integer OR over the entries without a branch, which the compiler vectorises."""
    bad = np.uint8(0)
    for i in range(x.shape[0]):
        bad |= np.uint8(not (abs(x[i]) <= lim))
    return bad == 0


@njit(cache=_CACHE)
def _bounded(u, v, a, lu, lv, la):  # pragma: no cover - compiled
    """The state check of a step: u, v, a finite and within their limits."""
    return _below(u, lu) and _below(v, lv) and _below(a, la)


def _stop_unbounded(log: RunLog, step: int, state: State, dt: float, limits,
                    system: CoupledSystem) -> None:
    """Mark the run stopped at step ``step`` + 1: a NaN/Inf, or the largest excess over the
    divergence limits, named with its DOF (the slow scan runs once, at the stop)."""
    vecs = (state.u, state.v, state.a)
    if not all(np.all(np.isfinite(x)) for x in vecs):
        _stop_non_finite(log, step, state.t, dt)
        return
    ratios = [float(np.max(np.abs(x))) / lim if x.size else 0.0 for x, lim in zip(vecs, limits)]
    k = int(np.argmax(ratios))
    x, lim = vecs[k], limits[k]
    i = int(np.argmax(np.abs(x)))
    what = ("displacement", "velocity", "acceleration")[k]
    unit = ("m (rad)", "m/s (rad/s)", "m/s² (rad/s²)")[k]
    bound = ("L", f"{VELOCITY_MARGIN:g} L/Δt", f"{ACCELERATION_MARGIN:g} L/Δt²")[k]
    log.complete = False
    log.stop_reason = (
        f"diverging response at step {step + 1}, t = {state.t:.6g} s: {what} {x[i]:.4g} {unit} "
        f"at {_dof_label(system, i)} exceeds {bound} = {lim:.4g} "
        f"(L = {limits[0]:.4g} m, the size limit: by default the bridge's length); the time "
        "step is beyond the stability limit of the integrator, or the model is wrong; results "
        f"up to t = {state.t - dt:.6g} s are kept and marked incomplete")


def _dof_label(system: CoupledSystem, i: int) -> str:
    """"bridge DOF i" or "vehicle 'name' DOF dof" of an index of the coupled state."""
    if i < system.nb:
        return f"bridge DOF {i}"
    for off, veh in zip(system.offsets, system.vehicles):
        if off <= i < off + veh.nv:
            return f"vehicle {veh.name!r} DOF {veh.dof_names[i - off]}"
    return f"DOF {i}"


def _ZERO(n, _cache={}):
    """A shared zero vector of length n (for the skipped K·hK term)."""
    z = _cache.get(n)
    if z is None:
        z = _cache[n] = np.zeros(n)
    return z


def _lane_dofs(system: CoupledSystem):
    """Every bridge DOF the vehicles' lanes can touch (for the fast solver's precomputation).

    Uses ``lane.dofs`` when the lane provides it; otherwise samples the lane shape along the
    bridge at every contact's lateral offset.
    """
    out = []
    sampled: dict = {}   # lane id → lateral offsets already sampled (vehicles in line share them)
    for veh in system.vehicles:
        lane = veh.lane
        if hasattr(lane, "dofs"):
            out.append(np.asarray(lane.dofs, np.int64).ravel())
            continue
        lo, hi = getattr(lane, "bridge_start", None), getattr(lane, "bridge_end", None)
        if lo is None or hi is None:
            return None
        s = np.linspace(lo, hi, max(int((hi - lo) / 0.05), 2))
        done = sampled.setdefault(id(lane), set())
        for e in np.unique(veh.offset + veh.direction * veh.cy):
            if float(e) in done:
                continue
            done.add(float(e))
            dofs, *_ = lane.shape(s, np.full(s.shape, e))
            d = np.asarray(dofs, np.int64).ravel()
            out.append(np.unique(d[d >= 0]))
    if not out:
        return np.zeros(0, np.int64)
    d = np.unique(np.concatenate(out))
    return d[d >= 0]


# ---------------------------------------------------------------------------------------------
# The highest frequency of the coupled model (the stability limit of a conditionally stable
# integrator; derivation in docs/integrators.md, "Stability limit")
# ---------------------------------------------------------------------------------------------

#: Spacing (m) of the lane positions at which the contacts' shape vectors are sampled.
SAMPLE_STEP = 0.02


def highest_frequency_bound(Mb, Kb, vehicles: Sequence[Vehicle]) -> float:
    """An upper bound (Hz) on the highest natural frequency of the coupled system at any time:
    the bridge (free-DOF ``Mb``, ``Kb``; None for none) with every vehicle anywhere on its lane,
    its tyre and contact terms included, up to the vehicle's top speed and acceleration.

    Each vehicle's coupling is split by Young's inequality into a bridge part (a diagonal κ on
    the DOFs its contacts can touch) and a vehicle part (its Kv plus the tyre terms), so that
    ω_max² ≤ max(λ_max(Kb + diag κ, Mb), max over vehicles λ_max(K̃v, Mv)) for every position;
    each λ_max comes from :func:`vbgen.solve.spectrum.highest_eigenvalue_bound` (its safety
    factor included). The convective terms (u·Ccc·N', Mc(u²N'' + a·N'), u·Cvc·N') enter through
    their symmetric part, which bounds the real part of ω². inf when a mass matrix is singular.
    """
    from ..solve.spectrum import highest_eigenvalue_bound
    nb = 0 if Mb is None else Mb.shape[0]
    kappa = np.zeros(nb)
    mdiag = np.asarray(Mb.diagonal(), dtype=float) if nb else np.zeros(0)
    if nb and not np.all(mdiag > 0.0):
        return math.inf          # a bridge DOF without mass: an infinite frequency
    samples: dict = {}
    lam = 0.0
    for veh in vehicles:
        Kt = _contact_bound(veh, kappa, mdiag, samples)
        if veh.nv:
            lam = max(lam, highest_eigenvalue_bound(Kt, veh.Mv)[0])
    if nb:
        lam = max(lam, highest_eigenvalue_bound(Kb, Mb, kappa)[0])
    return math.sqrt(lam) / (2.0 * math.pi)


def _contact_bound(veh: Vehicle, kappa: np.ndarray, mdiag: np.ndarray, samples: dict
                   ) -> np.ndarray:
    """Add one vehicle's bridge part to ``kappa`` and return its vehicle part K̃v.

    Z_c = n_cᵀx_b (n_c the contact's shape vector on the DOFs S it touches), with D = diag(Mb)
    and X_c = Σ_{i∈S} D_ii x_i²: (n_cᵀx)² ≤ G0_c² X_c (Cauchy–Schwarz in the D-norm,
    G0_c² = max over the lane of Σ_i n_i²/D_ii), likewise G1 for n', G2 for n''. Then
    Zᵀ Kcc Z ≤ Σ_c (Σ_j |Kcc_cj|) Z_c²; the cross term 2 Z_c k_cᵀq (k_c = Kvc[:, c]) ≤
    α_c Z_c² + (k_cᵀq)²/α_c with α_c = Kcc_cc (for a tyre spring this is the tyre's own share
    of Kv: K̃v has the tyre twice, the bridge side 2 k_t); u·(Cvc_cᵀq)(n_c'ᵀx) ≤
    ½u(|Cvc_c|·(n_c'ᵀx)² + (Cvc_cᵀq)²/|Cvc_c|); a bridge-bridge convective term
    (n_cᵀx)(b_cjᵀx) ≤ ½ G0_c B_cj (X_c + X_j), B_cj = u|Ccc_cj|G1_j + |Mc_cj|(u²G2_j + a G1_j).
    The coefficients of X_c add D_ii × coefficient to κ_i on the DOFs S of contact c.
    """
    nv, nc = veh.nv, veh.nc
    Kt = 0.5 * (veh.Kv + veh.Kv.T) if nv else np.zeros((0, 0))
    u = float(np.max(np.abs(veh.speed.u_breaks)))
    acc = float(np.max(np.abs(veh.speed.accel), initial=0.0))
    e = veh.offset + veh.direction * veh.cy
    lane = [_lane_norms(veh.lane, float(ec), mdiag, samples) for ec in e]
    Kcc = 0.5 * (veh.Kcc + veh.Kcc.T)
    Mcm = np.diag(veh.Mc) if np.ndim(veh.Mc) == 1 else np.asarray(veh.Mc, float)
    w = np.zeros(nc)       # coefficient of X_c
    for c in range(nc):
        if lane[c] is None:                 # never on the bridge: no coupling
            continue
        _, g0, g1, _ = lane[c]
        kc = veh.Kvc[:, c] if nv else np.zeros(0)
        w[c] += float(np.abs(Kcc[c]).sum()) * g0 * g0
        if np.any(kc):
            alpha = Kcc[c, c] if Kcc[c, c] > 0.0 else float(np.linalg.norm(kc))
            Kt = Kt + np.outer(kc, kc) / alpha
            w[c] += alpha * g0 * g0
        cv = veh.Cvc[:, c] if nv else np.zeros(0)
        ncv = float(np.linalg.norm(cv))
        if ncv > 0.0 and u > 0.0:
            Kt = Kt + 0.5 * u * np.outer(cv, cv) / ncv
            w[c] += 0.5 * u * ncv * g1 * g1
        for j in range(nc):
            if lane[j] is None:
                continue
            _, _, h1, h2 = lane[j]
            beta = u * abs(veh.Ccc[c, j]) * h1 + abs(Mcm[c, j]) * (u * u * h2 + acc * h1)
            w[c] += 0.5 * g0 * beta
            w[j] += 0.5 * g0 * beta
    for c in range(nc):
        if lane[c] is not None and w[c] > 0.0:
            dofs = lane[c][0]
            kappa[dofs] += w[c] * mdiag[dofs]
    return Kt


def _lane_norms(lane, e: float, mdiag: np.ndarray, samples: dict):
    """(DOFs touched, G0, G1, G2) of a contact at lateral offset e on ``lane``: the largest
    D-norms √(Σ_i N_i²/D_ii) of N, N', N'' over the bridge (D = ``mdiag``), sampled every
    :data:`SAMPLE_STEP` and padded by what a norm can change between samples (h × the next
    derivative's bound; N'' × 1.1, its own derivative being unknown here); None if the lane
    crosses no bridge. Shared by the contacts at one offset on one lane (``samples``)."""
    key = (id(lane), e)
    if key in samples:
        return samples[key]
    lo, hi = getattr(lane, "bridge_start", None), getattr(lane, "bridge_end", None)
    out = None
    if lo is not None and hi is not None and hi > lo and mdiag.size:
        n = int(math.ceil((hi - lo) / SAMPLE_STEP)) + 1
        s = np.linspace(lo, hi, n)
        h = (hi - lo) / (n - 1)
        dofs, N, dN, d2N = (np.asarray(x) for x in lane.shape(s, np.full(n, e)))
        on = dofs >= 0
        if on.any():
            inv = np.where(on, 1.0 / mdiag[np.where(on, dofs, 0)], 0.0)
            top = lambda A: math.sqrt(float(np.max(np.sum(np.where(on, A * A, 0.0) * inv, 1))))
            g2 = 1.1 * top(d2N)
            g1 = top(dN) + h * g2
            g0 = top(N) + h * g1
            out = (np.unique(dofs[on]), g0, g1, g2)
    samples[key] = out
    return out


# ---------------------------------------------------------------------------------------------
# A vehicle given by its matrices (moving force, tests of generated stamps)
# ---------------------------------------------------------------------------------------------

def numpy_stamp(Kvc, Cvc, Kcc, Ccc, Mc, Fst, cc_pairs, vc_pairs, dofs, N, dN, d2N, u, a, r, dr,
                d2r, mbb, cbb, kbb, cbv, kbv, cvb, kvb, pb, pv) -> None:
    """Plain-NumPy evaluation of the stamp contract of docs/architecture.md (eqs. 7, 25–28).

    Same outputs as a generated ``stamp`` (written in place), from the numeric contact matrices;
    an independent second implementation for tests and the body of :class:`MatrixVehicle`.
    """
    Mcm = np.diag(Mc) if np.ndim(Mc) == 1 else np.asarray(Mc)
    for k, (i, j) in enumerate(cc_pairs):
        mbb[k] = np.outer(N[i], Mcm[i, j] * N[j])
        cbb[k] = np.outer(N[i], Ccc[i, j] * N[j] + 2 * u * Mcm[i, j] * dN[j])
        kbb[k] = np.outer(N[i], Kcc[i, j] * N[j] + u * Ccc[i, j] * dN[j]
                          + Mcm[i, j] * (u * u * d2N[j] + a * dN[j]))
    for m, (kv, j) in enumerate(vc_pairs):
        cbv[m] = N[j] * Cvc[kv, j]
        kbv[m] = N[j] * Kvc[kv, j]
        cvb[m] = Cvc[kv, j] * N[j]
        kvb[m] = Kvc[kv, j] * N[j] + u * Cvc[kv, j] * dN[j]
    load = Fst + Kcc @ r + Ccc @ (u * dr) + Mcm @ (a * dr + u * u * d2r)
    pb[:] = -N * load[:, None]
    pv[:] = -(Kvc @ r + Cvc @ (u * dr))


class MatrixVehicle:
    """A vehicle given directly by numeric matrices, with the generated-module API.

    For cases that need no compiled vehicle: a moving constant force (:meth:`moving_force`,
    Frýba's problem), or hand-made test vehicles. ``stamp`` is :func:`numpy_stamp`; parameters
    are not used (``PARAM_NAMES`` is empty). It has no constraints: its full DOFs are its DOFs
    (T = I). ``body_cg`` (optional, body name → (x, y, z) in the vehicle frame, m) gives body
    points in the vehicle frame something to refer to; without it a body point needs
    ``offset_from_cg``. DOF names of the form ``"<body>.<dof>"`` make body points possible.
    """

    PARAM_NAMES: tuple = ()
    PARAM_DEFAULTS = np.zeros(0)

    def __init__(self, name, M, C, K, Kvc, Cvc, Kcc, Ccc, Mc, Fst, contact_x, contact_y=None,
                 tracks=None, dof_names=None, contact_names=None, body_cg=None):
        self.__name__ = name
        self.M, self.C, self.K = (np.atleast_2d(np.array(x, float)) if np.size(x) else
                                  np.zeros((0, 0)) for x in (M, C, K))
        self.NV = self.M.shape[0]
        self.CONTACT_X = np.atleast_1d(np.array(contact_x, float))
        self.NC = len(self.CONTACT_X)
        self.CONTACT_Y = (np.zeros(self.NC) if contact_y is None
                          else np.atleast_1d(np.array(contact_y, float)))
        shape_vc = (self.NV, self.NC)
        self.Kvc = np.array(Kvc, float).reshape(shape_vc)
        self.Cvc = np.array(Cvc, float).reshape(shape_vc)
        self.Kcc = np.array(Kcc, float).reshape(self.NC, self.NC)
        self.Ccc = np.array(Ccc, float).reshape(self.NC, self.NC)
        self.Mc = np.array(Mc, float).reshape(self.NC)
        self.Fst = np.array(Fst, float).reshape(self.NC)
        self.CONTACT_TRACK = tuple(tracks or ["left"] * self.NC)
        self.DOF_NAMES = tuple(dof_names or [f"q{k}" for k in range(self.NV)])
        self.CONTACT_NAMES = tuple(contact_names or [f"c{j}" for j in range(self.NC)])
        cc = (self.Kcc != 0) | (self.Ccc != 0) | np.diag(self.Mc != 0)
        self.CC_PAIRS = np.argwhere(cc).astype(np.int64).reshape(-1, 2)
        self.VC_PAIRS = np.argwhere((self.Kvc != 0) | (self.Cvc != 0)).astype(np.int64).reshape(-1, 2)
        self.SOURCE_HASH = ""
        self.FULL_DOF_NAMES, self.NFULL = self.DOF_NAMES, self.NV
        cg = dict(body_cg or {})
        self.BODY_NAMES = tuple(cg)
        self.NBODY = len(cg)
        self.BODY_CG = np.array([np.asarray(v, float).reshape(3) for v in cg.values()],
                                dtype=float).reshape(-1, 3)

    @classmethod
    def moving_force(cls, force: float, name: str = "moving_force") -> "MatrixVehicle":
        """A constant vertical force (N, positive pressing down) moving with the vehicle origin."""
        z = np.zeros((0, 1))
        return cls(name, np.zeros((0, 0)), np.zeros((0, 0)), np.zeros((0, 0)), z, z,
                   np.zeros((1, 1)), np.zeros((1, 1)), [0.0], [force], [0.0],
                   contact_names=["force"])

    def vehicle_matrices(self, p=None):
        """(M, C, K), contacts held fixed."""
        return self.M.copy(), self.C.copy(), self.K.copy()

    def contact_matrices(self, p=None):
        """Kvc, Cvc, Kcc, Ccc, Mc."""
        return {"Kvc": self.Kvc.copy(), "Cvc": self.Cvc.copy(), "Kcc": self.Kcc.copy(),
                "Ccc": self.Ccc.copy(), "Mc": self.Mc.copy()}

    def static_contact_forces(self, p=None):
        """Static contact forces (N), positive pressing down."""
        return self.Fst.copy()

    def contact_positions(self, p=None):
        """(x, y) of the contacts in the vehicle frame."""
        return self.CONTACT_X.copy(), self.CONTACT_Y.copy()

    def elimination_matrix(self, p=None):
        """T = I (NV × NV): no constraints."""
        return np.eye(self.NV)

    def body_cgs(self, p=None):
        """(NBODY, 3) CGs of BODY_NAMES in the vehicle frame (m), as given."""
        return self.BODY_CG.copy()

    def stamps_by_matrices(self) -> bool:
        """True while ``stamp`` is this class's :func:`numpy_stamp` of the matrices: a fleet
        then stamps this vehicle by the compiled equivalent
        (:mod:`vbgen.coupled.matrix_stamp`). A subclass with a stamp of its own keeps it."""
        return type(self).stamp is MatrixVehicle.stamp

    def stamp(self, p, dofs, N, dN, d2N, u, a, r, dr, d2r, mbb, cbb, kbb, cbv, kbv, cvb, kvb,
              pb, pv):
        """The coupled blocks (see :func:`numpy_stamp`)."""
        numpy_stamp(self.Kvc, self.Cvc, self.Kcc, self.Ccc, self.Mc, self.Fst, self.CC_PAIRS,
                    self.VC_PAIRS, dofs, N, dN, d2N, u, a, r, dr, d2r, mbb, cbb, kbb, cbv, kbv,
                    cvb, kvb, pb, pv)


# ---------------------------------------------------------------------------------------------
# A rigid road and a sinusoidal profile (verification of vehicles without a bridge)
# ---------------------------------------------------------------------------------------------

class GroundLane:
    """A lane that never reaches a bridge: every contact is on the ground (eqs. 29–31)."""

    width = 1
    bridge_start = bridge_end = None
    dofs = np.zeros(0, np.int64)

    def __init__(self, length: float = math.inf):
        self.length = float(length)

    def shape(self, s, e):
        """dofs −1 and N = 0 for every position."""
        n = np.size(s)
        z = np.zeros((n, 1))
        return np.full((n, 1), -1, np.int64), z, z.copy(), z.copy()

    def on_bridge(self, s):
        """Always False."""
        return np.zeros(np.shape(s), bool)


class SinusoidalRoad:
    """r(s) = A·sin(2πs/λ + φ) on both tracks, with exact r' and r'' (a roughness stand-in
    with the :class:`~vbgen.road.roughness.RoughnessProfile` ``evaluate`` interface)."""

    smooth = False

    def __init__(self, amplitude: float, wavelength: float, phase: float = 0.0,
                 length: float = math.inf):
        self.amplitude, self.wavelength, self.phase = float(amplitude), float(wavelength), float(phase)
        self.length = float(length)

    def evaluate(self, s, track="left"):
        """(r, r', r'') at positions s (m)."""
        s = np.atleast_1d(np.asarray(s, float))
        k = 2.0 * math.pi / self.wavelength
        arg = k * s + self.phase
        A = self.amplitude
        return A * np.sin(arg), A * k * np.cos(arg), -A * k * k * np.sin(arg)
