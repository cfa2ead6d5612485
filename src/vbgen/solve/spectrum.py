"""Upper bounds on the highest natural frequency of a model, for the stability limit of a
conditionally stable integrator (Newmark with β < γ/2, Wilson-θ with θ < 1.366, HHT-α with
other β, γ than its own).

The stability limit ωΔt ≤ Ω_crit of such a method must hold for the *highest* frequency of the
model (a mode that the results need not resolve still grows if it is unstable), so the time
step check needs ω_max, not the frequencies of interest. :func:`highest_eigenvalue_bound`
bounds λ_max = ω_max² of the pencil (K + diag(κ), M):

* M diagonal (lumped): Gershgorin on D^(-1/2)(K + diag κ)D^(-1/2), a rigorous bound;
* small models (≤ :data:`DENSE_MAX` DOFs): the exact largest eigenvalue (LAPACK);
* otherwise: a Lanczos estimate (ARPACK, the largest eigenvalue of M⁻¹(K + diag κ), relative
  tolerance :data:`LANCZOS_TOL`, a seeded random start so that no symmetry of the mesh hides
  the top mode), which lies below λ_max, within the tolerance once converged.

Each is multiplied by :data:`SAFETY_FACTOR` = 1.1 (ω × 1.049): the step allowed is then at most
1/√1.1 = 95.3 % of the critical step at the exact ω_max, where a method is only marginally
stable, and the Lanczos tolerance is covered a hundred times over. A DOF with stiffness and no
mass has an infinite frequency: the bound is then ``inf`` (a conditionally stable method is
unstable at every step).

:class:`FrequencyList` carries a lazily evaluated bound with the bridge frequencies of interest,
so that the (costly) bound is only computed for a conditionally stable method.
docs/integrators.md, "Stability limit", states the bound of the coupled model.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import SimulationError

__all__ = ["SAFETY_FACTOR", "LANCZOS_TOL", "DENSE_MAX", "highest_eigenvalue_bound",
           "FrequencyList"]

#: Factor on every estimate of λ_max = ω_max² (ω_max × 1.049, the step × 0.953).
SAFETY_FACTOR = 1.1
#: Relative residual tolerance of the Lanczos iteration (ARPACK ``tol``).
LANCZOS_TOL = 1e-3
#: Up to this many DOFs the exact largest eigenvalue is computed densely.
DENSE_MAX = 200
#: Seed of the Lanczos start vector (a fixed seed: the same model gives the same bound).
_SEED = 20240601


def highest_eigenvalue_bound(K, M, extra_diag=None) -> tuple[float, str]:
    """(upper bound on λ_max of K x = λ M x with K + diag(extra_diag), how it was found).

    ``K``, ``M`` symmetric (dense or scipy.sparse), M positive semi-definite, ``extra_diag``
    (n,) ≥ 0 or None. ``how`` is "gershgorin" (M diagonal), "dense", "lanczos", or "massless"
    when M is singular or not positive definite (then the bound is ``inf``: a DOF with stiffness
    and no mass has an infinite frequency). The bound includes :data:`SAFETY_FACTOR`.
    """
    n = K.shape[0]
    if n == 0:
        return 0.0, "dense"
    Ks = sp.csr_matrix(K, dtype=float)
    if extra_diag is not None and np.any(extra_diag):
        Ks = Ks + sp.diags(np.asarray(extra_diag, dtype=float))
    Ms = sp.csr_matrix(M, dtype=float)
    d = Ms.diagonal()
    if not np.all(d > 0.0):
        return math.inf, "massless"
    off = Ms - sp.diags(d)
    off.eliminate_zeros()
    if off.nnz == 0:
        return SAFETY_FACTOR * _gershgorin(Ks, d), "gershgorin"
    if n <= DENSE_MAX:
        try:
            lam = scipy.linalg.eigh(Ks.toarray(), Ms.toarray(), eigvals_only=True,
                                    subset_by_index=[n - 1, n - 1])[0]
        except np.linalg.LinAlgError:      # M not positive definite
            return math.inf, "massless"
        return SAFETY_FACTOR * max(float(lam), 0.0), "dense"
    lam = _lanczos_top(Ks, Ms)
    return (math.inf, "massless") if lam is None else (SAFETY_FACTOR * max(lam, 0.0), "lanczos")


def _gershgorin(K: sp.csr_matrix, d: np.ndarray) -> float:
    """max_i Σ_j |K_ij| / √(d_i d_j): the Gershgorin bound of D^(-1/2) K D^(-1/2), whose
    eigenvalues are those of K x = λ D x."""
    s = 1.0 / np.sqrt(d)
    A = abs(sp.diags(s) @ K @ sp.diags(s))
    return float(np.asarray(A.sum(axis=1)).max())


def _lanczos_top(K: sp.csr_matrix, M: sp.csr_matrix) -> float | None:
    """The largest eigenvalue of K x = λ M x by ARPACK (None when M is not positive definite).

    M is factorised once (symmetric ordering, diagonal pivots: for a symmetric positive
    definite M the pivots are those of its LDLᵀ, all positive)."""
    Mc = sp.csc_matrix(M)
    try:
        lu = spla.splu(Mc, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                       options={"SymmetricMode": True})
    except RuntimeError:                   # exactly singular
        return None
    piv = lu.U.diagonal()
    if not np.all(piv > 0.0) or not np.all(np.isfinite(piv)):
        return None
    n = K.shape[0]
    Minv = spla.LinearOperator((n, n), matvec=lu.solve, dtype=float)
    v0 = np.random.default_rng(_SEED).standard_normal(n)
    for ncv in (min(n - 1, 24), min(n - 1, 64)):
        try:
            lam = spla.eigsh(K, k=1, M=Mc, Minv=Minv, which="LA", tol=LANCZOS_TOL, v0=v0,
                             ncv=ncv, maxiter=40 * n, return_eigenvectors=False)
            return float(lam[0])
        except spla.ArpackNoConvergence:
            continue
    raise SimulationError(f"the highest frequency of the model ({n} DOFs) could not be bounded: "
                          "the Lanczos iteration did not converge")


class FrequencyList(list):
    """Frequencies (Hz) that also know a bound on the highest frequency of the model they come
    from: :meth:`highest_hz` calls ``highest()`` (given at construction) on first use and
    remembers the value. Compares, prints, copies and pickles as a plain list (the bound is
    not carried along: it refers to the model)."""

    def __init__(self, values=(), highest: Callable[[], float] | None = None):
        super().__init__(values)
        self._highest = highest
        self._value: float | None = None

    def highest_hz(self) -> float | None:
        """The bound (Hz; inf for a model with massless DOFs), or None if none was given."""
        if self._value is None and self._highest is not None:
            self._value = float(self._highest())
        return self._value

    def __reduce__(self):
        return (list, (list(self),))
