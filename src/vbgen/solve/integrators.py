"""Implicit time integrators for M(t)ü + C(t)u̇ + K(t)u = P(t): Wilson-θ, Newmark, HHT-α.

The integrators know nothing of vehicles or bridges (the OpenSees split of integrator, linear
system and solver). One step from t_n, as the runtime drives it::

    plan = integ.plan(t_n)              # plan.t_eval: where M, C, K are evaluated
                                        # plan.load_times/load_weights: P̃ = Σ w_i P(t_i)
    cM, cC, cK = integ.coefficients     # K_eff = cM·M + cC·C + cK·K (constant for a fixed dt)
    hM, hC, hK = integ.history(state)   # rhs = P̃ + M·hM + C·hC + K·hK  (hK ≡ 0 unless needs_hK)
    x = solve(K_eff, rhs)
    state = integ.update(state, x)      # (t, u, v, a) at t_{n+1}

The unknown x is the displacement at ``plan.t_eval`` for Wilson-θ (u(t_n + θΔt)) and the
displacement at t_{n+1} for Newmark and HHT-α. The exact formulas, where the coupled matrices
are evaluated, and the accuracy and stability limits are in ``docs/integrators.md``.

Besides the stepping objects this module has

* :func:`make_integrator` / :func:`parameter_problems` — build one by name, check parameters;
* :func:`initial_acceleration` — a0 = M⁻¹(P0 − C v0 − K u0) through any solver;
* :func:`integrate` — a complete dense/sparse run (tests, bridge-alone runs), factorising once
  when the matrices are constant;
* :func:`spectral_properties`, :func:`stability_limit`, :func:`recommend_dt`, :func:`check_dt` —
  the accuracy (period error, algorithmic damping) and stability of a method as a function of
  ωΔt, computed from the amplification matrix of the integrator code itself;
  :func:`conditionally_stable` and :func:`unconditional_fix` — whether a step must be checked
  against the highest frequency of the model (bounded by :mod:`vbgen.solve.spectrum`), and
  what to write instead.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np
import scipy.linalg
import scipy.linalg.lapack
import scipy.sparse
import scipy.sparse.linalg
from numba import njit

from ..errors import SimulationError

__all__ = [
    "State", "StepPlan", "WilsonTheta", "Newmark", "HHTAlpha", "METHODS",
    "make_integrator", "parameter_problems", "initial_acceleration", "integrate", "History",
    "spectral_properties", "stability_limit", "recommend_dt", "check_dt", "DtCheck",
    "HistoryProducts", "conditionally_stable", "unconditional_fix",
]

#: Wilson-θ is unconditionally stable for θ ≥ (1 + √3)/2 ≈ 1.366 (Bathe & Wilson 1973).
WILSON_UNCONDITIONAL_THETA = (1.0 + math.sqrt(3.0)) / 2.0


@dataclass(frozen=True)
class State:
    """Displacement, velocity and acceleration at time t (arrays of one length)."""

    t: float
    u: np.ndarray
    v: np.ndarray
    a: np.ndarray


@dataclass(frozen=True)
class StepPlan:
    """Where one step evaluates the system.

    ``t_eval`` is the time at which M, C, K (for VBI: the vehicle positions) are evaluated;
    the load of the step is P̃ = Σ_i load_weights[i]·P(load_times[i]); ``t_next`` = t_n + Δt.
    """

    t_n: float
    t_eval: float
    load_times: tuple[float, ...]
    load_weights: tuple[float, ...]
    t_next: float


class _Integrator:
    """Common parts: fixed Δt, the coefficient triple and the effective matrix."""

    name = "?"
    #: True when the history has a K term (HHT-α); the runtime may skip K·hK otherwise.
    needs_hK = False

    def __init__(self, dt: float):
        dt = float(dt)
        if not (dt > 0.0 and math.isfinite(dt)):
            raise ValueError(f"time step must be a positive finite number, got {dt!r}")
        self.dt = dt

    @property
    def coefficients(self) -> tuple[float, float, float]:
        """(cM, cC, cK) with K_eff = cM·M + cC·C + cK·K."""
        return self._coef

    def effective_matrix(self, M, C, K):
        """K_eff = cM·M + cC·C + cK·K (dense or sparse, C may be None)."""
        cM, cC, cK = self._coef
        out = cM * M + cK * K
        if C is not None:
            out = out + cC * C
        return out

    def with_dt(self, dt: float) -> "_Integrator":
        """The same method with another time step."""
        return type(self)(dt, **self.params)

    def __repr__(self) -> str:
        par = ", ".join(f"{k}={v!r}" for k, v in self.params.items())
        return f"{type(self).__name__}(dt={self.dt!r}{', ' if par else ''}{par})"


class WilsonTheta(_Integrator):
    """Wilson-θ: linear acceleration over [t_n, t_n + θΔt], equilibrium imposed at τ = t_n + θΔt.

    With T = θΔt and the unknown x = u(τ)::

        ü(τ) = 6/T²·(x − u_n) − 6/T·v_n − 2a_n
        u̇(τ) = 3/T·(x − u_n) − 2v_n − T/2·a_n
        M(τ)ü(τ) + C(τ)u̇(τ) + K(τ)x = P(τ)

    so cM = 6/T², cC = 3/T, cK = 1, hM = 6/T²·u_n + 6/T·v_n + 2a_n, hC = 3/T·u_n + 2v_n + T/2·a_n.
    The matrices and the load are evaluated at τ (for a load linear in time P(τ) equals the
    classical P_n + θ(P_{n+1} − P_n)). Then, with a_{n+1} = a_n + (ü(τ) − a_n)/θ, the linear
    acceleration update gives v_{n+1} = v_n + Δt/2·(a_n + a_{n+1}) and
    u_{n+1} = u_n + Δt·v_n + Δt²/6·(a_{n+1} + 2a_n).

    Reference: Wilson, Farhoomand & Bathe (1973), Earthq. Eng. Struct. Dyn. 1, 241–252;
    Bathe, *Finite Element Procedures* (1996), §9.2.3. Unconditionally stable for θ ≥ 1.366.
    """

    name = "wilson"

    def __init__(self, dt: float, theta: float = 1.4):
        super().__init__(dt)
        theta = float(theta)
        if not theta >= 1.0:
            raise ValueError(f"Wilson theta must be >= 1, got {theta!r}")
        self.theta = theta
        self.params = {"theta": theta}
        T = theta * self.dt
        self._T = T
        self._coef = (6.0 / T**2, 3.0 / T, 1.0)
        dt = self.dt
        #: the constants of :func:`_wilson_update` after its arrays x, u, v, a (also read by
        #: the unilateral contact's compiled step, coupled/contact.py)
        self.update_constants = (6.0 / T**2, 6.0 / T, theta, 0.5 * dt, dt, dt * dt / 6.0)

    def plan(self, t_n: float) -> StepPlan:
        """Matrices and load both at τ = t_n + θΔt."""
        tau = t_n + self._T
        return StepPlan(t_n, tau, (tau,), (1.0,), t_n + self.dt)

    def history(self, s: State):
        """(hM, hC, hK) of the step from state s (hK is zero)."""
        T = self._T
        if _flat(s.u, s.v, s.a):
            hM, hC = np.empty(s.u.shape[0]), np.empty(s.u.shape[0])
            _wilson_history(s.u, s.v, s.a, 6.0 / T**2, 6.0 / T, 3.0 / T, 0.5 * T, hM, hC)
            return hM, hC, np.zeros_like(s.u)
        hM = (6.0 / T**2) * s.u + (6.0 / T) * s.v + 2.0 * s.a
        hC = (3.0 / T) * s.u + 2.0 * s.v + (0.5 * T) * s.a
        return hM, hC, np.zeros_like(s.u)

    def update(self, s: State, x) -> State:
        """State at t_{n+1} from x = u(t_n + θΔt)."""
        T, dt, th = self._T, self.dt, self.theta
        if _flat(s.u, s.v, s.a, x):
            n = s.u.shape[0]
            u1, v1, a1 = np.empty(n), np.empty(n), np.empty(n)
            _wilson_update(x, s.u, s.v, s.a, *self.update_constants, u1, v1, a1)
            return State(s.t + dt, u1, v1, a1)
        a_tau = (6.0 / T**2) * (x - s.u) - (6.0 / T) * s.v - 2.0 * s.a
        a1 = s.a + (a_tau - s.a) / th
        v1 = s.v + 0.5 * dt * (s.a + a1)
        u1 = s.u + dt * s.v + (dt * dt / 6.0) * (a1 + 2.0 * s.a)
        return State(s.t + dt, u1, v1, a1)


class HHTAlpha(_Integrator):
    """Hilber–Hughes–Taylor α (α ∈ [−1/3, 0]); α = 0 with free β, γ is Newmark.

    With the Newmark relations at t_{n+1} for the unknown x = u_{n+1}::

        a_{n+1} = a0·(x − u_n) − a2·v_n − a3·a_n,   a0 = 1/(βΔt²), a2 = 1/(βΔt), a3 = 1/(2β) − 1
        v_{n+1} = a1·(x − u_n) − a4·v_n − a5·a_n,   a1 = γ/(βΔt), a4 = γ/β − 1, a5 = Δt(γ/2β − 1)

    the equilibrium is M a_{n+1} + C[(1+α)v_{n+1} − αv_n] + K[(1+α)u_{n+1} − αu_n] = P(τ),
    with the matrices evaluated at τ = t_{n+1} + αΔt = t_n + (1+α)Δt. So cM = a0,
    cC = (1+α)a1, cK = 1+α; hM = a0·u_n + a2·v_n + a3·a_n,
    hC = (1+α)(a1·u_n + a4·v_n + a5·a_n) + α·v_n, hK = α·u_n.

    Load: ``load="tau"`` (default) evaluates P at τ, once per step like the matrices (for VBI the
    vehicle loads come from the same stamp call); ``load="interpolated"`` uses the classical
    (1+α)P_{n+1} − αP_n. Both agree for a load linear in time.
    Defaults β = (1−α)²/4, γ = 1/2 − α (second order, unconditionally stable).

    Reference: Hilber, Hughes & Taylor (1977), Earthq. Eng. Struct. Dyn. 5, 283–292.
    """

    name = "hht"

    def __init__(self, dt: float, alpha: float = -0.05, beta: float | None = None,
                 gamma: float | None = None, load: str = "tau"):
        super().__init__(dt)
        alpha = float(alpha)
        if not -1.0 / 3.0 - 1e-12 <= alpha <= 0.0:
            raise ValueError(f"HHT alpha must lie in [-1/3, 0], got {alpha!r}")
        beta = (1.0 - alpha) ** 2 / 4.0 if beta is None else float(beta)
        gamma = 0.5 - alpha if gamma is None else float(gamma)
        if not beta > 0.0:
            raise ValueError(f"Newmark beta must be > 0 (displacement form), got {beta!r}")
        if not gamma >= 0.5:
            raise ValueError(f"Newmark gamma must be >= 1/2 (gamma < 1/2 grows), got {gamma!r}")
        if load not in ("tau", "interpolated"):
            raise ValueError(f"load must be 'tau' or 'interpolated', got {load!r}")
        self.alpha, self.beta, self.gamma, self.load = alpha, beta, gamma, load
        self.params = self._params()
        dt = self.dt
        self._a = (1.0 / (beta * dt * dt), gamma / (beta * dt), 1.0 / (beta * dt),
                   0.5 / beta - 1.0, gamma / beta - 1.0, dt * (0.5 * gamma / beta - 1.0))
        a0, a1 = self._a[0], self._a[1]
        self._coef = (a0, (1.0 + alpha) * a1, 1.0 + alpha)
        self.needs_hK = alpha != 0.0

    def _params(self) -> dict:
        return {"alpha": self.alpha, "beta": self.beta, "gamma": self.gamma, "load": self.load}

    def plan(self, t_n: float) -> StepPlan:
        """Matrices at τ = t_n + (1+α)Δt; load at τ or interpolated between t_n and t_{n+1}."""
        t1 = t_n + self.dt
        tau = t_n + (1.0 + self.alpha) * self.dt
        if self.load == "interpolated" and self.alpha != 0.0:
            return StepPlan(t_n, tau, (t_n, t1), (-self.alpha, 1.0 + self.alpha), t1)
        return StepPlan(t_n, tau, (tau,), (1.0,), t1)

    def history(self, s: State):
        """(hM, hC, hK) of the step from state s."""
        a0, a1, a2, a3, a4, a5 = self._a
        al = self.alpha
        if _flat(s.u, s.v, s.a):
            n = s.u.shape[0]
            hM, hC, hK = np.empty(n), np.empty(n), np.empty(n)
            _hht_history(s.u, s.v, s.a, a0, a1, a2, a3, a4, a5, al, hM, hC, hK)
            return hM, hC, hK
        hM = a0 * s.u + a2 * s.v + a3 * s.a
        hC = (1.0 + al) * (a1 * s.u + a4 * s.v + a5 * s.a) + al * s.v
        hK = al * s.u if al != 0.0 else np.zeros_like(s.u)
        return hM, hC, hK

    def update(self, s: State, x) -> State:
        """State at t_{n+1} from x = u_{n+1}."""
        a0, a1, a2, a3, a4, a5 = self._a
        if _flat(s.u, s.v, s.a, x):
            n = s.u.shape[0]
            u1, v1, a_1 = np.empty(n), np.empty(n), np.empty(n)
            _hht_update(x, s.u, s.v, s.a, a0, a1, a2, a3, a4, a5, u1, v1, a_1)
            return State(s.t + self.dt, u1, v1, a_1)
        du = x - s.u
        a_new = a0 * du - a2 * s.v - a3 * s.a
        v_new = a1 * du - a4 * s.v - a5 * s.a
        return State(s.t + self.dt, np.array(x, copy=True), v_new, a_new)


class Newmark(HHTAlpha):
    """Newmark-β (β, γ settable; default average acceleration β = 1/4, γ = 1/2).

    HHT-α with α = 0: equilibrium, matrices and load at t_{n+1}; cM = 1/(βΔt²),
    cC = γ/(βΔt), cK = 1. Unconditionally stable for 2β ≥ γ ≥ 1/2, otherwise stable for
    ωΔt ≤ 1/√(γ/2 − β). Second order only for γ = 1/2.

    Reference: Newmark (1959), J. Eng. Mech. Div. ASCE 85, 67–94.
    """

    name = "newmark"

    def __init__(self, dt: float, beta: float = 0.25, gamma: float = 0.5):
        super().__init__(dt, alpha=0.0, beta=beta, gamma=gamma)

    def _params(self) -> dict:
        return {"beta": self.beta, "gamma": self.gamma}


#: Method names accepted by :func:`make_integrator` (aliases map to the same class).
METHODS = {"wilson": WilsonTheta, "wilson-theta": WilsonTheta, "newmark": Newmark,
           "hht": HHTAlpha, "hht-alpha": HHTAlpha}
_PARAMS = {WilsonTheta: ("theta",), Newmark: ("beta", "gamma"),
           HHTAlpha: ("alpha", "beta", "gamma", "load")}


def parameter_problems(method: str, params: dict) -> list[tuple[str, str, str]]:
    """Every problem with an integrator name and its parameters, as (key, message, fix).

    For the scenario reader, which turns each into a :class:`vbgen.errors.Problem` with the
    file and line. An empty list means :func:`make_integrator` will accept them.
    """
    out: list[tuple[str, str, str]] = []
    cls = METHODS.get(str(method).lower())
    if cls is None:
        out.append(("method", f"unknown integrator {method!r}",
                    "use one of: wilson (default, theta = 1.4), newmark, hht"))
        return out
    for key in params:
        if key not in _PARAMS[cls]:
            out.append((key, f"{cls.name} has no parameter {key!r}",
                        f"use only {', '.join(_PARAMS[cls])}"))
    for key, val in params.items():
        if key == "load":
            if val not in ("tau", "interpolated"):
                out.append((key, f"load must be 'tau' or 'interpolated', got {val!r}",
                            "write load: tau (default) or load: interpolated"))
            continue
        if key in _PARAMS[cls] and (isinstance(val, bool) or not isinstance(val, (int, float))
                                    or not math.isfinite(val)):
            out.append((key, f"{key} must be a number, got {val!r}", f"give {key} as a number"))
    if out:
        return out
    if cls is WilsonTheta and params.get("theta", 1.4) < 1.0:
        out.append(("theta", f"theta = {params['theta']} < 1 is not Wilson-θ",
                    f"use theta >= {WILSON_UNCONDITIONAL_THETA:.3f} (unconditionally stable; "
                    "1.4 is the default)"))
    if cls is HHTAlpha and not -1 / 3 - 1e-12 <= params.get("alpha", -0.05) <= 0.0:
        out.append(("alpha", f"alpha = {params['alpha']} is outside [-1/3, 0]",
                    "choose alpha between -1/3 and 0 (e.g. -0.05)"))
    if "beta" in params and not params["beta"] > 0:
        out.append(("beta", f"beta = {params['beta']} must be > 0",
                    "use beta = 0.25 (average acceleration)"))
    if "gamma" in params and not params["gamma"] >= 0.5:
        out.append(("gamma", f"gamma = {params['gamma']} < 1/2 makes the solution grow",
                    "use gamma = 0.5"))
    return out


# --------------------------------------------------------------- compiled history and update
# One pass over the arrays instead of a dozen numpy temporaries per step (which cost more than
# the arithmetic for small models). The operations and their order are those of the numpy
# expressions they replace (kept for other array shapes), so the results are the same.

def _flat(*arrays) -> bool:
    """True when every array is a 1-D C-contiguous float64 array of one length."""
    n = arrays[0].shape[0] if isinstance(arrays[0], np.ndarray) else -1
    return all(isinstance(x, np.ndarray) and x.ndim == 1 and x.dtype == np.float64
               and x.flags.c_contiguous and x.shape[0] == n for x in arrays)


@njit(cache=True)
def _wilson_history(u, v, a, c0, c1, c2, c3, hM, hC):  # pragma: no cover - compiled
    """hM = c0·u + c1·v + 2a, hC = c2·u + 2v + c3·a (WilsonTheta.history)."""
    for i in range(u.shape[0]):
        hM[i] = c0 * u[i] + c1 * v[i] + 2.0 * a[i]
        hC[i] = c2 * u[i] + 2.0 * v[i] + c3 * a[i]


@njit(cache=True)
def _wilson_update(x, u, v, a, c0, c1, th, hdt, dt, k6, u1, v1, a1):  # pragma: no cover
    """WilsonTheta.update: a_τ, then a, v, u at t_{n+1}."""
    for i in range(u.shape[0]):
        a_tau = c0 * (x[i] - u[i]) - c1 * v[i] - 2.0 * a[i]
        an = a[i] + (a_tau - a[i]) / th
        a1[i] = an
        v1[i] = v[i] + hdt * (a[i] + an)
        u1[i] = u[i] + dt * v[i] + k6 * (an + 2.0 * a[i])


@njit(cache=True)
def _hht_history(u, v, a, a0, a1, a2, a3, a4, a5, al, hM, hC, hK):  # pragma: no cover
    """HHTAlpha.history (hK = α·u, zero for α = 0)."""
    c = 1.0 + al
    for i in range(u.shape[0]):
        hM[i] = a0 * u[i] + a2 * v[i] + a3 * a[i]
        hC[i] = c * (a1 * u[i] + a4 * v[i] + a5 * a[i]) + al * v[i]
        hK[i] = al * u[i] if al != 0.0 else 0.0


@njit(cache=True)
def _hht_update(x, u, v, a, a0, a1, a2, a3, a4, a5, u1, v1, an):  # pragma: no cover
    """HHTAlpha.update: u_{n+1} = x, then a and v from the Newmark relations."""
    for i in range(u.shape[0]):
        du = x[i] - u[i]
        an[i] = a0 * du - a2 * v[i] - a3 * a[i]
        v1[i] = a1 * du - a4 * v[i] - a5 * a[i]
        u1[i] = x[i]


class HistoryProducts:
    """M·hM + C·hC (+ K·hK) for sparse M, C, K in one compiled pass over their CSR rows.

    The step's right-hand side needs these products every step; through scipy's ``@`` each
    costs several microseconds of call overhead, more than the arithmetic on a small bridge.
    Row by row the sums run as scipy's CSR product sums them (M·hM, then + C·hC, then
    + K·hK), so the result equals ``M @ hM + C @ hC`` of CSR matrices. The vectors may be
    longer than the matrices (the coupled state: bridge DOFs first); only their first
    ``n`` entries are read. ``C`` or ``K`` may be None.
    """

    def __init__(self, M, C=None, K=None):
        self.n = M.shape[0]
        self._mats = []
        # unsigned 32-bit indices: half the index traffic of int64 (the products are
        # memory-bound on a large bridge), and numba adds no negative-index wraparound test to
        # x[i] for an unsigned i — with signed indices the loop ran at half scipy's speed
        for A in (M, C, K):
            if A is None:
                self._mats.append((np.zeros(1, np.uint32), np.zeros(0, np.uint32), np.zeros(0)))
                continue
            A = scipy.sparse.csr_matrix(A, dtype=float)
            if A.nnz >= 2**32 or A.shape[1] >= 2**32:
                raise ValueError("HistoryProducts: more than 2**32 non-zeros or columns")
            self._mats.append((A.indptr.astype(np.uint32), A.indices.astype(np.uint32),
                               np.ascontiguousarray(A.data, dtype=float)))
        self._use = (C is not None, K is not None)

    @staticmethod
    def usable(*mats) -> bool:
        """True when every matrix given is scipy.sparse (dense ones keep numpy's product)."""
        return all(A is None or scipy.sparse.issparse(A) for A in mats)

    def __call__(self, hM, hC=None, hK=None, out=None) -> np.ndarray:
        """The sum of the products (length n; a new array, or ``out``); a product whose vector
        is None is left out."""
        (Mp, Mi, Mx), (Cp, Ci, Cx), (Kp, Ki, Kx) = self._mats
        useC = self._use[0] and hC is not None
        useK = self._use[1] and hK is not None
        z = hM
        if out is None:
            out = np.empty(self.n)
        _history_products(Mp, Mi, Mx, hM, Cp, Ci, Cx, hC if useC else z, Kp, Ki, Kx,
                          hK if useK else z, useC, useK, out)
        return out


@njit(cache=True)
def _history_products(Mp, Mi, Mx, hM, Cp, Ci, Cx, hC, Kp, Ki, Kx, hK, useC, useK, out
                      ):  # pragma: no cover - compiled
    """out = M·hM (+ C·hC) (+ K·hK), each row summed as scipy's csr_matvec sums it."""
    for i in range(out.shape[0]):
        s = 0.0
        for k in range(Mp[i], Mp[i + 1]):
            s += Mx[k] * hM[Mi[k]]
        if useC:
            t = 0.0
            for k in range(Cp[i], Cp[i + 1]):
                t += Cx[k] * hC[Ci[k]]
            s = s + t
        if useK:
            t = 0.0
            for k in range(Kp[i], Kp[i + 1]):
                t += Kx[k] * hK[Ki[k]]
            s = s + t
        out[i] = s


def make_integrator(method: str = "wilson", dt: float = 0.01, **params) -> _Integrator:
    """Build an integrator by name (``wilson``, ``newmark``, ``hht``) with its parameters."""
    problems = parameter_problems(method, params)
    if problems:
        raise ValueError("; ".join(f"{k}: {m} (fix: {f})" for k, m, f in problems))
    return METHODS[str(method).lower()](dt, **params)


# ----------------------------------------------------------------------------- linear algebra

def _default_solve(A, b):
    if scipy.sparse.issparse(A):
        return scipy.sparse.linalg.spsolve(scipy.sparse.csc_matrix(A), b)
    return np.linalg.solve(np.asarray(A), b)


class _Factor:
    """Factorise once, solve many times (dense LU or sparse SuperLU)."""

    def __init__(self, A):
        self.sparse = scipy.sparse.issparse(A)
        if self.sparse:
            # the same factorisation and compiled solves as the coupled fast solver, so a
            # bridge-alone run and a coupled run are timed on equal terms
            from .sparse_lu import SparseLU
            self._lu = SparseLU(A)
            self.solve = self._lu.solve
        else:
            lu, piv = scipy.linalg.lu_factor(np.asarray(A, dtype=float), check_finite=True)
            getrs = scipy.linalg.lapack.dgetrs
            # LAPACK directly: scipy.linalg.lu_solve's argument checks cost more than the solve
            # for the small systems of the tests.
            self.solve = lambda b: getrs(lu, piv, b)[0]


def initial_acceleration(M, C, K, P0, u0, v0, solve: Callable | None = None) -> np.ndarray:
    """a0 = M⁻¹(P0 − C·v0 − K·u0): equilibrium at t0.

    ``solve(A, b)`` is any linear solver (the runtime passes its own); by default a dense or
    sparse direct solve. Raises :class:`SimulationError` if M is singular (e.g. massless DOFs):
    then give a0 yourself (zero when starting from static equilibrium at rest).
    """
    rhs = np.asarray(P0, dtype=float) - K @ np.asarray(u0, dtype=float)
    if C is not None:
        rhs = rhs - C @ np.asarray(v0, dtype=float)
    solve = solve or _default_solve
    try:
        a0 = np.asarray(solve(M, rhs), dtype=float)
    except (np.linalg.LinAlgError, RuntimeError) as exc:
        raise SimulationError(f"initial acceleration: the mass matrix is singular ({exc}); "
                              "pass a0 explicitly") from exc
    if not np.all(np.isfinite(a0)):
        raise SimulationError("initial acceleration is not finite: the mass matrix is singular; "
                              "pass a0 explicitly")
    return a0


@dataclass
class History:
    """Result of :func:`integrate`: times (n+1,) and u, v, a (n+1, ndof) at the kept DOFs."""

    t: np.ndarray
    u: np.ndarray
    v: np.ndarray
    a: np.ndarray
    method: str = ""
    params: dict = field(default_factory=dict)


def _load_function(P, n, t0, dt, n_steps):
    """P(t) from None, a constant vector, samples at t0 + k·dt, or a callable."""
    if P is None:
        zero = np.zeros(n)
        return lambda t: zero
    if callable(P):
        return lambda t: np.asarray(P(t), dtype=float)
    P = np.asarray(P, dtype=float)
    if P.ndim == 1:
        return lambda t: P
    if P.shape != (n_steps + 1, n):
        raise ValueError(f"sampled load must have shape (n_steps+1, ndof) = {(n_steps + 1, n)}, "
                         f"got {P.shape}")

    def sampled(t):
        # Linear in time between samples; past the last sample (Wilson's τ of the last step)
        # the last interval is extrapolated, which is the classical P_n + θ(P_{n+1} − P_n).
        s = (t - t0) / dt
        k = min(max(int(math.floor(s + 1e-9)), 0), n_steps - 1)
        f = s - k
        return (1.0 - f) * P[k] + f * P[k + 1]
    return sampled


def integrate(M, C=None, K=None, P=None, u0=None, v0=None, dt: float = None,
              n_steps: int = None, method: str | _Integrator = "wilson", *, t0: float = 0.0,
              a0=None, keep: Sequence[int] | None = None, **params) -> History:
    """Integrate M(t)ü + C(t)u̇ + K(t)u = P(t) for n_steps steps of dt from (u0, v0) at t0.

    Either constant matrices ``M, C, K`` (dense or scipy.sparse; C may be None) with a load ``P``
    that is None, a constant vector, a callable P(t), or samples (n_steps+1, ndof) at
    t0 + k·dt (linear between samples) — then K_eff is factorised once; or ``M`` is a callable
    ``system(t) -> (M, C, K, P)`` (C, K, P None) for time-varying coefficients — then K_eff is
    assembled and solved every step at the plan's evaluation time.

    ``method`` is a name for :func:`make_integrator` (with ``params``) or an integrator object.
    ``a0`` defaults to equilibrium at t0 (:func:`initial_acceleration`). ``keep`` selects DOFs
    to record. Raises :class:`SimulationError` on a non-finite state, naming the step and time.
    """
    if dt is None or n_steps is None or u0 is None:
        raise TypeError("integrate needs u0, v0, dt and n_steps")
    integ = method if isinstance(method, _Integrator) else make_integrator(method, dt, **params)
    if isinstance(method, _Integrator) and abs(integ.dt - dt) > 1e-15 * dt:
        integ = integ.with_dt(dt)
    n_steps = int(n_steps)
    u = np.array(u0, dtype=float)
    v = np.zeros_like(u) if v0 is None else np.array(v0, dtype=float)
    n = u.size
    keep = np.arange(n) if keep is None else np.asarray(keep, dtype=int)

    if callable(M) and C is None and K is None and P is None:
        system = M

        def at(t):
            Mt, Ct, Kt, Pt = system(t)
            return Mt, Ct, Kt, np.asarray(Pt, dtype=float)
        constant = False
        M0, C0, K0, P0 = at(t0)
    else:
        constant = True
        load = _load_function(P, n, t0, dt, n_steps)
        M0, C0, K0, P0 = M, C, K, load(t0)

    if a0 is None:
        a0 = initial_acceleration(M0, C0, K0, P0, u, v)
    state = State(float(t0), u, v, np.array(a0, dtype=float))

    t_out = np.empty(n_steps + 1)
    U = np.empty((n_steps + 1, keep.size))
    V = np.empty_like(U)
    A = np.empty_like(U)
    t_out[0], U[0], V[0], A[0] = state.t, u[keep], v[keep], state.a[keep]

    products = bufs = None
    if constant:
        factor = _Factor(integ.effective_matrix(M, C, K))
        if HistoryProducts.usable(M, C, K):
            products = HistoryProducts(M, C, K if integ.needs_hK else None)
            if factor.sparse:   # the step's right-hand side, forward half and x, reused
                bufs = (np.empty(n), np.empty(n), np.empty(n))
    # Overflow is detected below and reported with the step; numpy's warnings would only repeat it.
    with np.errstate(over="ignore", invalid="ignore"):
        for step in range(n_steps):
            state = _step(integ, state, step, t0, dt, constant, factor if constant else None,
                          (M, C, K, load) if constant else at, products, bufs)
            t_out[step + 1] = state.t
            U[step + 1], V[step + 1], A[step + 1] = state.u[keep], state.v[keep], state.a[keep]
    return History(t_out, U, V, A, integ.name, dict(integ.params))


def _step(integ, state, step, t0, dt, constant, factor, system, products=None, bufs=None):
    """One step of :func:`integrate`; ``system`` is (M, C, K, load) or the callable at(t);
    ``products`` a :class:`HistoryProducts` of the constant matrices, if sparse; ``bufs``
    (right-hand side, forward half, x) reused by the sparse solve instead of new arrays (the
    integrator's update keeps no reference to x)."""
    # Times from the step index, so that round-off does not accumulate over 10⁴ steps.
    plan = integ.plan(t0 + step * dt)
    hM, hC, hK = integ.history(state)
    if constant:
        Mt, Ct, Kt, load = system
        Pt = sum(w * load(ti) for ti, w in zip(plan.load_times, plan.load_weights))
    else:
        Mt, Ct, Kt, P_eval = system(plan.t_eval)
        if plan.load_times == (plan.t_eval,):
            Pt = plan.load_weights[0] * P_eval
        else:
            Pt = sum(w * system(ti)[3] for ti, w in zip(plan.load_times, plan.load_weights))
    if products is not None and bufs is not None:
        rhs = products(hM, hC, hK if integ.needs_hK else None, out=bufs[0])
        rhs += Pt
    elif products is not None:
        rhs = Pt + products(hM, hC, hK if integ.needs_hK else None)
    else:
        rhs = Pt + Mt @ hM
        if Ct is not None:
            rhs = rhs + Ct @ hC
        if integ.needs_hK:
            rhs = rhs + Kt @ hK
    if constant and bufs is not None:
        x = factor.solve(rhs, out=bufs[2], work=bufs[1])
    elif constant:
        x = factor.solve(rhs)
    else:
        x = _default_solve(integ.effective_matrix(Mt, Ct, Kt), rhs)
    new = integ.update(state, x)
    new = State(t0 + (step + 1) * dt, new.u, new.v, new.a)
    # One reduction instead of two element-wise checks: any NaN/Inf makes the sum non-finite.
    if not math.isfinite(float(new.u.sum() + new.a.sum())):
        raise SimulationError(f"non-finite response at step {step + 1}, t = {new.t:.6g} s")
    return new


# ------------------------------------------------------------------ accuracy and stability

def amplification_matrix(method: str = "wilson", omega_dt: float = 0.1, xi: float = 0.0,
                         **params) -> np.ndarray:
    """The 3×3 map (u_n, Δt·v_n, Δt²·a_n) → (u_{n+1}, Δt·v_{n+1}, Δt²·a_{n+1}) of one step.

    Built by stepping the integrator code itself on an SDOF system (m = 1, k = Ω², c = 2ξΩ,
    Δt = 1, no load) from each unit state, so it describes exactly what the code does.
    """
    integ = make_integrator(method, 1.0, **params)
    Om = float(omega_dt)
    m, c, k = 1.0, 2.0 * xi * Om, Om * Om
    cM, cC, cK = integ.coefficients
    keff = cM * m + cC * c + cK * k
    G = np.empty((3, 3))
    for j in range(3):
        e = np.zeros(3)
        e[j] = 1.0
        s = State(0.0, np.array([e[0]]), np.array([e[1]]), np.array([e[2]]))
        hM, hC, hK = integ.history(s)
        x = (m * hM + c * hC + k * hK) / keff
        s1 = integ.update(s, x)
        G[:, j] = (s1.u[0], s1.v[0], s1.a[0])
    return G


def spectral_properties(method: str = "wilson", omega_dt: float = 0.1, xi: float = 0.0,
                        **params) -> dict:
    """Spectral radius, period error and algorithmic damping of a method at Ω = ωΔt.

    From the principal (complex) eigenvalue pair λ = exp(Ω̄(−ξ̄ ± i)) of the amplification
    matrix: ``period_error`` = T̄/T − 1 = Ω/arg λ − 1; ``damping_ratio`` ξ̄ = −ln|λ|/arg λ;
    ``amplitude_decay`` = 1 − exp(−2πξ̄), the relative loss of amplitude per cycle;
    ``spectral_radius`` = max |eig| (> 1: the step grows). With xi > 0 the physical damping is
    included and ``damping_ratio`` is the total. Period error is inf when the numerical roots
    are real (no oscillation left).
    """
    lam = np.linalg.eigvals(amplification_matrix(method, omega_dt, xi, **params))
    rho = float(np.max(np.abs(lam)))
    cplx = lam[lam.imag > 1e-14]
    if cplx.size == 0:
        return {"omega_dt": omega_dt, "spectral_radius": rho, "period_error": math.inf,
                "damping_ratio": math.nan, "amplitude_decay": 1.0}
    lp = cplx[np.argmax(np.abs(cplx))]
    arg = float(np.angle(lp))
    xib = -math.log(abs(lp)) / arg
    return {"omega_dt": omega_dt, "spectral_radius": rho, "period_error": omega_dt / arg - 1.0,
            "damping_ratio": xib, "amplitude_decay": 1.0 - math.exp(-2.0 * math.pi * xib)}


def stability_limit(method: str = "wilson", **params) -> float:
    """Largest ωΔt for which the undamped step does not grow (inf: unconditionally stable).

    Newmark/HHT have the closed form 1/√(γ/2 − β) when β < γ/2; Wilson-θ is found from the
    spectral radius of :func:`amplification_matrix` (unconditional for θ ≥ 1.366).
    """
    return _memo(_stability_limit, method, **params)


def _memo(fn, *args, **params):
    """fn(*args, **params), remembered per process: the limits below are pure functions of the
    method and its parameters, found by scans of the spectral radius that every scenario's
    time-step check would otherwise repeat."""
    key = (fn.__name__, args, tuple(sorted((k, repr(v)) for k, v in params.items())))
    if key not in _MEMO:
        _MEMO[key] = fn(*args, **params)
    return _MEMO[key]


_MEMO: dict = {}


def _stability_limit(method: str = "wilson", **params) -> float:
    """The scans behind :func:`stability_limit` (not remembered)."""
    integ = make_integrator(method, 1.0, **params)
    if isinstance(integ, HHTAlpha):
        g, b = integ.gamma, integ.beta
        if integ.alpha == 0.0:
            return math.inf if 2.0 * b >= g else 1.0 / math.sqrt(g / 2.0 - b)
    elif integ.theta >= WILSON_UNCONDITIONAL_THETA:
        return math.inf
    # Numerical: first Ω on a log scan where ρ > 1, then bisection.
    grows = lambda Om: spectral_properties(method, Om, **params)["spectral_radius"] > 1.0 + 1e-10
    grid = np.logspace(-2, 5, 400)
    bad = [Om for Om in grid if grows(Om)]
    if not bad:
        return math.inf
    hi = bad[0]
    lo = grid[max(np.searchsorted(grid, hi) - 1, 0)]
    for _ in range(60):
        mid = math.sqrt(lo * hi)
        lo, hi = (lo, mid) if grows(mid) else (mid, hi)
    return lo


def conditionally_stable(method: str = "wilson", **params) -> bool:
    """True when the method with these parameters has a finite stability limit (Newmark with
    2β < γ, Wilson-θ with θ < 1.366, HHT-α with a β, γ that break its unconditional range):
    its time step must then be checked against the highest frequency of the model."""
    return math.isfinite(stability_limit(method, **params))


def unconditional_fix(method: str = "wilson", **params) -> str:
    """What to write instead of a conditionally stable parameter set (for a Problem's fix)."""
    integ = make_integrator(method, 1.0, **params)
    if isinstance(integ, WilsonTheta):
        return (f"theta ≥ {WILSON_UNCONDITIONAL_THETA:.3f} (unconditionally stable; 1.4 is the "
                "default)")
    if isinstance(integ, Newmark):
        if integ.gamma == 0.5:
            return "beta ≥ gamma/2 (unconditionally stable), e.g. beta: 0.25 (average acceleration)"
        return (f"beta ≥ gamma/2 (unconditionally stable), e.g. beta: {integ.gamma / 2:g} with "
                f"gamma: {integ.gamma:g}, or beta: 0.25, gamma: 0.5 (average acceleration)")
    return ("HHT-α's own beta = (1 − alpha)²/4, gamma = 1/2 − alpha (leave beta and gamma out: "
            "unconditionally stable for alpha in [-1/3, 0])")


def _omega_for_period_error(method, accuracy, **params) -> float:
    """Largest Ω with period error ≤ accuracy (period error grows monotonically with Ω)."""
    return _memo(_omega_for_period_error_scan, method, accuracy, **params)


def _omega_for_period_error_scan(method, accuracy, **params) -> float:
    """The bisection behind :func:`_omega_for_period_error` (not remembered)."""
    pe = lambda Om: spectral_properties(method, Om, **params)["period_error"]
    lo, hi = 1e-4, 0.1
    while pe(hi) < accuracy and hi < 1e3:
        lo, hi = hi, hi * 2.0
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if pe(mid) <= accuracy else (lo, mid)
    return lo


def _describe(method, params) -> str:
    integ = make_integrator(method, 1.0, **params)
    if isinstance(integ, WilsonTheta):
        return f"Wilson-θ (θ = {integ.theta:g})"
    if isinstance(integ, Newmark):
        return f"Newmark (β = {integ.beta:g}, γ = {integ.gamma:g})"
    return f"HHT-α (α = {integ.alpha:g})"


def recommend_dt(frequencies_hz, accuracy: float = 0.01, method: str = "wilson",
                 max_frequency_hz: float | None = None, **params) -> float:
    """The largest Δt giving at most ``accuracy`` relative period error at the highest of
    ``frequencies_hz`` (the vehicle frequencies and the bridge modes of interest), and within
    the stability limit at ``max_frequency_hz`` (default: that same highest frequency) for a
    conditionally stable method.

    For Wilson-θ (θ = 1.4) 1 % period error is Δt ≈ T_min/21; see docs/integrators.md.
    """
    return check_dt(math.inf, frequencies_hz, method, accuracy, max_frequency_hz,
                    **params).dt_limit


@dataclass(frozen=True)
class DtCheck:
    """Outcome of :func:`check_dt`. ``message`` names the limit that is exceeded."""

    dt: float
    dt_accuracy: float          # largest Δt for the requested period error
    dt_stability: float         # largest stable Δt (inf for unconditionally stable methods)
    f_accuracy_hz: float        # the frequency that sets dt_accuracy
    too_coarse: bool
    unstable: bool
    period_error: float         # at the given dt and f_accuracy_hz
    amplitude_decay: float      # per cycle, at the given dt and f_accuracy_hz
    message: str

    @property
    def dt_limit(self) -> float:
        """min(dt_accuracy, dt_stability)."""
        return min(self.dt_accuracy, self.dt_stability)

    @property
    def ok(self) -> bool:
        """Neither too coarse nor unstable."""
        return not (self.too_coarse or self.unstable)


def check_dt(dt: float, frequencies_hz, method: str = "wilson", accuracy: float = 0.01,
             max_frequency_hz: float | None = None, **params) -> DtCheck:
    """Is ``dt`` fine enough for the frequencies of interest, and stable?

    ``frequencies_hz``: the frequencies the results must resolve (vehicle and bridge modes of
    interest); ``accuracy``: the relative period error allowed at the highest of them;
    ``max_frequency_hz``: the highest frequency present in the model, for the stability limit
    of a conditionally stable method (default the highest of ``frequencies_hz``). The runtime
    warns when ``too_coarse`` and refuses when ``unstable``; ``message`` names the limit.
    """
    f = np.asarray(frequencies_hz, dtype=float).ravel()
    if f.size == 0 or not np.all(np.isfinite(f)) or np.any(f <= 0):
        raise ValueError(f"frequencies must be positive and finite, got {frequencies_hz!r}")
    fmax = float(f.max())
    fstab = fmax if max_frequency_hz is None else float(max_frequency_hz)
    w = 2.0 * math.pi * fmax
    dt_acc = _omega_for_period_error(method, accuracy, **params) / w
    om_stab = stability_limit(method, **params)
    dt_stab = om_stab / (2.0 * math.pi * fstab)
    name = _describe(method, params)
    if math.isfinite(dt):
        props = spectral_properties(method, w * dt, **params)
        pe, ad = props["period_error"], props["amplitude_decay"]
    else:
        pe = ad = math.nan
    too_coarse = dt > dt_acc * (1.0 + 1e-9)
    unstable = dt > dt_stab * (1.0 + 1e-9)
    parts = []
    if unstable:
        where = ("the highest frequency of the model" if max_frequency_hz is not None
                 else "the highest frequency given")
        parts.append(f"time step {dt:.6g} s exceeds the stability limit {dt_stab:.6g} s of "
                     f"{name} (ωΔt ≤ {om_stab:.4g} at {fstab:.6g} Hz, {where}; a conditionally "
                     "stable method must be stable for every mode, not only those of interest)")
    if too_coarse:
        parts.append(f"time step {dt:.6g} s exceeds the accuracy limit {dt_acc:.6g} s "
                     f"({accuracy:.3g} relative period error at {fmax:.6g} Hz with {name}; "
                     f"this step gives {pe:.3g})")
    msg = "; ".join(parts) if parts else (
        f"time step {dt:.6g} s within the limits (accuracy {dt_acc:.6g} s, "
        f"stability {dt_stab:.6g} s)" if math.isfinite(dt) else
        f"limits: accuracy {dt_acc:.6g} s, stability {dt_stab:.6g} s")
    return DtCheck(dt, dt_acc, dt_stab, fmax, too_coarse, unstable, pe, ad, msg)


def accuracy_table(dt_over_T=(0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0),
                   methods=(("wilson", {"theta": 1.4}), ("newmark", {}),
                            ("hht", {"alpha": -0.05}), ("hht", {"alpha": -0.3}))) -> str:
    """A Markdown table of period error and amplitude decay per cycle (%) against Δt/T, and of
    the steps per period needed for 0.5/1/2/5 % period error — computed by
    :func:`spectral_properties` (the numbers in docs/integrators.md)."""
    names = [_describe(m, p) for m, p in methods]
    lines = ["| Δt/T | ωΔt | " + " | ".join(f"{n}: PE %, AD %" for n in names) + " |",
             "|---|---|" + "---|" * len(methods)]
    for r in dt_over_T:
        Om = 2.0 * math.pi * r
        cells = []
        for m, p in methods:
            sp = spectral_properties(m, Om, **p)
            pe = "—" if not math.isfinite(sp["period_error"]) else f"{100 * sp['period_error']:.3g}"
            ad = sp["amplitude_decay"]
            cells.append(f"{pe}, {0.0 if abs(ad) < 1e-9 else 100 * ad:.3g}")
        lines.append(f"| {r:g} | {Om:.4g} | " + " | ".join(cells) + " |")
    lines += ["", "| period error | " + " | ".join(names) + " |",
              "|---|" + "---|" * len(methods)]
    for acc in (0.005, 0.01, 0.02, 0.05):
        cells = []
        for m, p in methods:
            Om = _omega_for_period_error(m, acc, **p)
            ad = spectral_properties(m, Om, **p)["amplitude_decay"]
            ad = 0.0 if abs(ad) < 1e-9 else ad
            cells.append(f"Δt ≤ T/{2 * math.pi / Om:.1f} (AD {100 * ad:.2g} %)")
        lines.append(f"| {100 * acc:g} % | " + " | ".join(cells) + " |")
    return "\n".join(lines)


if __name__ == "__main__":  # python -m vbgen.solve.integrators: the table of the docs
    print(accuracy_table())
    for th in (1.0, 1.1, 1.2, 1.3, 1.35, 1.366, 1.37, 1.4):
        print(f"Wilson θ = {th}: stable for ωΔt ≤ {stability_limit('wilson', theta=th):.4g}")
