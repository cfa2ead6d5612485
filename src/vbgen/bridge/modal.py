"""Stage 5 of the bridge model: mechanism check, modal analysis, mode classification, Rayleigh.

* :func:`check_mechanism` factorises K (SuperLU, symmetric mode) and looks at the pivots. A
  pivot that is zero, or tiny against its diagonal entry, triggers a small eigen solve of
  K x = λ·diag(K)·x near 0; the eigenvectors with λ ≈ 0 are the mechanisms, and the DOFs that
  move in them are named in the error (node id and direction), instead of a singular-matrix
  traceback. A negative pivot means K is indefinite (by Sylvester's law of inertia the number
  of negative pivots of the symmetric factorisation is the number of modes with ω² < 0): an
  unstable model, refused with the DOF of the most negative pivot named.
* :func:`ldlt_pivots` is that factorisation with the pivots returned per DOF; the Matrix Market
  import uses it to check that M is positive definite.
* :func:`modal_analysis` solves K φ = ω² M φ for the lowest N modes by shift-invert ``eigsh``
  about σ = 0, reusing the LU of K that the mechanism check has shown to be regular (or about a
  given σ < 0, for which K − σM is positive definite),
  mass-normalises the modes and classifies each one by the deck's kinetic-energy shares.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import InputError

__all__ = ["ModalResult", "check_mechanism", "factorize", "ldlt_pivots", "modal_analysis",
           "classify_modes", "rayleigh_coefficients", "MODE_TYPES"]

MODE_TYPES = ("vertical", "lateral", "torsional", "longitudinal")

#: Pivot / diagonal ratio below which the LU pivots are examined by an eigen solve.
PIVOT_TRIGGER = 1e-10
#: Eigenvalue of K x = λ diag(K) x below which a vector is a mechanism (round-off level).
MECHANISM_LAMBDA = 1e-11
#: Models up to this many free DOFs are solved densely (faster than Lanczos at this size).
DENSE_MODAL_MAX = 120


def factorize(A: sp.spmatrix):
    """SuperLU factorisation of a symmetric matrix (symmetric ordering, diagonal pivots)."""
    return spla.splu(sp.csc_matrix(A), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                     options={"SymmetricMode": True})


def ldlt_pivots(A: sp.spmatrix, order: np.ndarray | None = None):
    """(LU, pivots) of the symmetric ``A`` factorised by :func:`factorize`.

    ``pivots[i]`` is the diagonal entry of U (the D of A = L D Lᵀ) that belongs to DOF i, with
    its sign: by Sylvester's law of inertia the signs are those of A's eigenvalues, so A is
    positive definite iff every pivot is > 0. With the diagonal-pivot threshold 0 SuperLU keeps
    the symmetric ordering unless a pivot is exactly zero; it then takes an off-diagonal pivot
    (``perm_r != perm_c``), which never happens for a positive definite A, and the pivots are
    None. ``(None, None)`` if SuperLU found A exactly singular.

    ``order`` (a permutation, e.g. the ``perm_c`` of K's LU for an M of the same pattern) is
    used instead of computing a fill-reducing ordering: the minimum-degree ordering is about a
    third of the factorisation time. The LU returned is then that of the permuted matrix.
    """
    try:
        if order is None:
            lu = factorize(A)
        else:
            q = np.empty_like(order)
            q[order] = np.arange(len(order))   # q[k]: the DOF at position k
            lu = spla.splu(sp.csc_matrix(A)[q][:, q].tocsc(), permc_spec="NATURAL", diag_pivot_thresh=0.0,
                           options={"SymmetricMode": True})
    except RuntimeError:                     # "Factor is exactly singular"
        return None, None
    if not np.array_equal(lu.perm_r, lu.perm_c):
        return lu, None
    piv = np.asarray(lu.U.diagonal())[lu.perm_c]   # U[k, k] belongs to column i with perm_c[i] = k
    if order is not None:
        piv_dof = np.empty_like(piv)
        piv_dof[q] = piv                    # column k of the permuted matrix is DOF q[k]
        piv = piv_dof
    return lu, piv


def check_mechanism(model):
    """Factorise ``model.K``; raise InputError naming the DOFs of any mechanism, or the DOF of the
    most negative pivot if K is indefinite. Returns the LU."""
    K = model.K
    n = K.shape[0]
    if n == 0:
        raise InputError(model.mechanism_problem([], "every DOF is restrained; nothing can move"))
    diag = np.abs(K.diagonal())
    lu, piv = ldlt_pivots(K)
    ratio = None if piv is None else piv / np.where(diag > 0, diag, 1.0)
    suspicious = ratio is None or not np.all(np.isfinite(ratio)) or bool(np.abs(ratio).min() < PIVOT_TRIGGER)
    if suspicious:
        labels, count = _mechanism_dofs(K, diag)
        if count:
            raise InputError(model.mechanism_problem(
                labels_to_names(model, labels), f"{count} independent rigid-body/mechanism motion(s)"))
    if lu is None:  # singular yet no small eigenvalue found: still refuse, naming nothing better
        raise InputError(model.mechanism_problem([], "the stiffness matrix is singular"))
    if ratio is None or not np.all(np.isfinite(ratio)) or np.any(ratio < 0):
        # a positive definite K has positive pivots only; the loads of an indefinite one would
        # be resisted by negative stiffness and a run would grow without bound
        raise InputError(model.indefinite_problem(ratio, piv))
    return lu


def labels_to_names(model, dofs: np.ndarray) -> list:
    """Free-DOF indices → (node id, direction)."""
    return [model.free_dof_label(int(i)) for i in dofs]


def _mechanism_dofs(K: sp.spmatrix, diag: np.ndarray) -> tuple[np.ndarray, int]:
    """Free DOFs that move in the (near-)null space of K, and the null-space dimension."""
    n = K.shape[0]
    d = np.where(diag > 0, diag, diag.max() if diag.max() > 0 else 1.0)
    k = min(8, n - 1)
    if n <= DENSE_MODAL_MAX or k < 1:
        Dm = 1.0 / np.sqrt(d)
        Ks = (K.toarray() * Dm[:, None]) * Dm[None, :]
        lam, X = sla.eigh(0.5 * (Ks + Ks.T))
        lam, X = lam[: max(k, 1)], X[:, : max(k, 1)]
    else:
        # shift-invert about a small negative σ: K + 1e-6·D is positive definite
        try:
            _, Y = spla.eigsh(K, k=k, M=sp.diags(d), sigma=-1e-6, which="LM")
        except (spla.ArpackError, RuntimeError):
            # no converged vectors (or K + 1e-6·D singular, K indefinite): name no DOF here;
            # the caller still refuses a singular or indefinite K from its pivots
            return np.zeros(0, dtype=np.int64), 0
        # Rayleigh quotients recomputed from the vectors: accurate near 0 whatever the shift
        lam = np.einsum("ij,ij->j", Y, K @ Y) / np.einsum("ij,ij->j", Y, d[:, None] * Y)
        X = Y * np.sqrt(d)[:, None]          # scaled, so translations and rotations compare
    # |λ| ≈ 0 only: a clearly negative λ is no mechanism but an indefinite K (negative pivots)
    mech = np.nonzero(np.abs(lam) < MECHANISM_LAMBDA)[0]
    if not len(mech):
        return np.zeros(0, dtype=np.int64), 0
    mags = np.abs(X[:, mech]).max(axis=1)
    moving = np.nonzero(mags > 0.05 * mags.max())[0]
    return moving, len(mech)


@dataclass
class ModalResult:
    """Lowest modes of a bridge. ``shapes`` (ndof, n) are mass-normalised (φᵀMφ = 1)."""

    omega: np.ndarray            # rad/s
    shapes: np.ndarray           # (ndof, n)
    types: tuple[str, ...]       # one of MODE_TYPES per mode
    shares: np.ndarray           # (n, 4) deck kinetic-energy shares, columns as MODE_TYPES
    deck_fraction: np.ndarray    # (n,) deck kinetic energy / total kinetic energy

    @property
    def frequencies(self) -> np.ndarray:
        """Natural frequencies (Hz)."""
        return self.omega / (2 * np.pi)

    @property
    def periods(self) -> np.ndarray:
        """Natural periods (s)."""
        return 2 * np.pi / self.omega

    def first_of(self, kind: str) -> int | None:
        """0-based index of the first mode of type ``kind``, or None."""
        for i, t in enumerate(self.types):
            if t == kind:
                return i
        return None


def modal_analysis(model, n: int, sigma: float | None = None) -> ModalResult:
    """Lowest ``n`` modes of K φ = ω² M φ over the free DOFs, classified.

    ``sigma`` is the shift (rad²/s²) of the shift-invert solve. By default σ = 0 and the
    factorisation of K made by the mechanism check is reused (K is then known to be
    non-singular); a given σ < 0 factorises K − σM afresh (positive definite for any stable
    model). Models with at most
    ``DENSE_MODAL_MAX`` DOFs (or asking for nearly all modes) are solved densely as M φ = μ K φ, μ = 1/ω², which also
    copes with a singular lumped M.
    """
    model.factor_K()  # mechanism check with a named error before any eigen solve
    K, M = model.K, model.M
    ndof = K.shape[0]
    if n < 1:
        raise ValueError("n must be >= 1")
    n = min(n, ndof)
    from .. import limits
    # before any eigen solve: nearly every mode of a large model is a dense solve of ndof²
    dense = ndof > DENSE_MODAL_MAX and n >= ndof - 1
    # Lanczos keeps ncv = min(ndof, max(2n + 1, 20)) vectors of ndof values (ARPACK's default)
    vectors = ndof if dense else min(ndof, max(2 * n + 1, 20))
    limits.check("mode_values", float(ndof) * vectors, file=model.file, key="modes",
                 what=f"{n} modes of {ndof} DOFs, " + ("a dense solve" if dense else
                                                         f"{vectors} Lanczos vectors"))
    if ndof <= DENSE_MODAL_MAX or n >= ndof - 1:
        Kd = K.toarray()
        Md = M.toarray()
        mu, X = sla.eigh(0.5 * (Md + Md.T), 0.5 * (Kd + Kd.T), subset_by_index=[ndof - n, ndof - 1])
        order = np.argsort(mu)[::-1][:n]
        mu, X = mu[order], X[:, order]
        w2 = 1.0 / np.where(mu > 0, mu, np.nan)
    elif sigma is None:
        # σ = 0 with the LU of K already made (and checked non-singular) by the mechanism check:
        # one factorisation serves both
        lu = model.factor_K()
        op = spla.LinearOperator(K.shape, matvec=lu.solve, dtype=float)
        w2, X = spla.eigsh(K, k=n, M=M, sigma=0.0, which="LM", OPinv=op)
        order = np.argsort(w2)
        w2, X = w2[order], X[:, order]
    else:
        w2, X = spla.eigsh(K, k=n, M=M, sigma=float(sigma), which="LM")
        order = np.argsort(w2)
        w2, X = w2[order], X[:, order]
    norms = np.sqrt(np.einsum("ij,ij->j", X, M @ X))
    X = X / np.where(norms > 0, norms, 1.0)[None, :]
    omega = np.sqrt(np.clip(w2, 0.0, None))
    types, shares, frac = classify_modes(model, X)
    return ModalResult(omega=omega, shapes=X, types=types, shares=shares, deck_fraction=frac)


def classify_modes(model, X: np.ndarray) -> tuple[tuple[str, ...], np.ndarray, np.ndarray]:
    """Deck kinetic-energy shares (vertical, lateral, torsional, longitudinal) of mode shapes.

    Deck DOFs are those of ``model.deck_nodes``. Deck nodes are grouped into stations by their
    x coordinate; at a station the mass-weighted mean vertical motion z̄ is *vertical* and the
    remainder z − z̄ (differential motion across several girders), with rx, is *torsional*;
    ux is *longitudinal*; uy and rz are *lateral*; ry goes with *vertical*. Each share is the
    kinetic energy uᵀ M_full u of the corresponding part of the mode, normalised by their sum.
    The type is the largest share.
    """
    Mf = model.M_full
    U = model.T @ X                                    # (6n, nm)
    rows = model.deck_nodes
    nm = X.shape[1]
    xyz = model.nodes.xyz[rows]
    extent = max(float(np.ptp(model.nodes.xyz[:, 0])) if len(model.nodes) else 1.0, 1.0)
    station = np.round(xyz[:, 0] / (1e-6 * extent)).astype(np.int64)
    _, grp = np.unique(station, return_inverse=True)
    w = np.asarray(Mf.diagonal())[6 * rows + 2]
    w = np.where(w > 0, w, 1.0)
    uz = U[6 * rows + 2]                               # (nd, nm)
    wsum = np.bincount(grp, weights=w)
    zbar = np.stack([np.bincount(grp, weights=w * uz[:, j]) for j in range(nm)], axis=1) / wsum[:, None]
    zmean = zbar[grp]

    def part(entries: list[tuple[int, np.ndarray]]) -> np.ndarray:
        V = np.zeros_like(U)
        for d, vals in entries:
            V[6 * rows + d] = vals
        return np.einsum("ij,ij->j", V, Mf @ V)

    e_v = part([(2, zmean), (4, U[6 * rows + 4])])
    e_l = part([(1, U[6 * rows + 1]), (5, U[6 * rows + 5])])
    e_t = part([(2, uz - zmean), (3, U[6 * rows + 3])])
    e_x = part([(0, U[6 * rows + 0])])
    E = np.stack([e_v, e_l, e_t, e_x], axis=1)
    E = np.clip(E, 0.0, None)
    tot = E.sum(axis=1)
    shares = E / np.where(tot > 0, tot, 1.0)[:, None]
    full = np.einsum("ij,ij->j", U, Mf @ U)
    frac = tot / np.where(full > 0, full, 1.0)
    types = tuple(MODE_TYPES[int(i)] for i in np.argmax(shares, axis=1))
    return types, shares, frac


def rayleigh_coefficients(frequencies, ratios) -> tuple[float, float]:
    """(α, β) of C = αM + βK with damping ratios ζ_i = α/(2ω_i) + βω_i/2 at two frequencies (Hz)."""
    w1, w2 = 2 * np.pi * np.asarray(frequencies, float)
    z1, z2 = np.asarray(ratios, float)
    A = np.array([[1 / (2 * w1), w1 / 2], [1 / (2 * w2), w2 / 2]])
    alpha, beta = np.linalg.solve(A, [z1, z2])
    return float(alpha), float(beta)
