"""The Woodbury correction by GMRES (vbgen.solve.krylov) against the direct one written here
with numpy: w = Lf (I + Qf G_UU Lf)⁻¹ Qf y_U with G_UU taken from the dense inverse of A.

The products inside GMRES use the partial solves over the reach of U; the reference uses
neither them nor GMRES, only numpy's dense inverse and solve."""

import numpy as np
import scipy.sparse as sp
from hypothesis import given, settings, strategies as st
from numba import njit

from vbgen.solve import krylov
from vbgen.solve.solvers import KRYLOV_MAX_PRODUCTS
from vbgen.solve.sparse_lu import SparseLU


@njit
def _gmres(Lf, Qf, yU, m_sz, k_sz, loc, Lp, Li, Lx, pr, Up, Ui, Ux, diag, pc, cols, rows, U,
           z, cw, tol, maxit, restart):
    # the kernel has no Python wrapper (only kernels call it): called through this one
    return krylov._gmres_correction(Lf, Qf, yU, m_sz, k_sz, loc, Lp, Li, Lx, pr, Up, Ui, Ux,
                                    diag, pc, cols, rows, U, z, cw, tol, maxit, restart)


@njit
def _cheaper(Lp, Up, cols, mU, m_sz, k_sz):
    return krylov._iterative_cheaper(Lp, Up, cols, mU, m_sz, k_sz)


def _matrix(kind, n, rng):
    if kind == "spd":        # a 2D five-point operator with a mass-like shift (SPD)
        nx = max(n // 6, 2)
        ny = max(n // nx, 2)
        T = sp.diags([-1.0, 2.0, -1.0], [-1, 0, 1], shape=(nx, nx))
        S = sp.diags([-1.0, 2.0, -1.0], [-1, 0, 1], shape=(ny, ny))
        return sp.csc_matrix(sp.kron(sp.eye(ny), T) + sp.kron(S, sp.eye(nx)) + 0.3 * sp.eye(nx * ny))
    A = sp.random(n, n, density=0.08, random_state=rng) + 4.0 * sp.eye(n)
    return sp.csc_matrix(A)


def _contacts(rng, n, nveh, scale, A):
    """Vehicles' blocks as the compiled step lays them out: each vehicle's distinct touched
    DOFs (vehicles may share some), their index in U (first appearance), Lf and Qf non-zero
    only on each vehicle's rows and columns, scaled so that ‖Qf G_UU Lf‖₂ = ``scale``."""
    dofs, m_sz, k_sz = [], [], []
    for _ in range(nveh):
        m = int(rng.integers(2, 9))
        dofs.append(rng.choice(n, size=m, replace=False))
        m_sz.append(m)
        k_sz.append(int(rng.integers(1, m + 1)))
    allv = np.concatenate(dofs)
    U, first = [], {}
    loc = np.empty(len(allv), np.int64)
    for a, d in enumerate(allv):
        if d not in first:
            first[d] = len(U)
            U.append(d)
        loc[a] = first[d]
    U = np.array(U, np.int64)
    K = sum(k_sz)
    Lf, Qf = np.zeros((len(U), K)), np.zeros((K, len(U)))
    at = col = 0
    for m, k in zip(m_sz, k_sz):
        rows = loc[at: at + m]
        Lf[rows, col: col + k] = rng.normal(size=(m, k))
        Qf[col: col + k, rows] = rng.normal(size=(k, m))
        at += m
        col += k
    G = np.linalg.inv(A.toarray())[np.ix_(U, U)]
    norm = np.linalg.norm(Qf @ G @ Lf, 2)
    if norm > 0:
        Qf *= scale / norm
    return U, loc, Lf, Qf, np.array(m_sz, np.int64), np.array(k_sz, np.int64), G


def _call(F, U, loc, Lf, Qf, m_sz, k_sz, yU, maxit=KRYLOV_MAX_PRODUCTS, cw=None):
    n = F.n
    cols = np.ascontiguousarray(F.reach(U), np.int64)
    rows = cols[::-1].copy()
    cw = np.zeros(n) if cw is None else cw
    w, products, ok = _gmres(Lf, Qf, yU, m_sz, k_sz, loc, F._L[0], F._L[1], F._L[2], F.perm_r,
                             F._U[0], F._U[1], F._U[2], F._diag, F.perm_c, cols, rows, U,
                             np.zeros(n), cw, krylov.TOLERANCE, maxit, krylov.RESTART)
    return w, products, ok, cw


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), kind=st.sampled_from(["spd", "nonsymmetric"]),
       n=st.integers(30, 120), nveh=st.integers(1, 6),
       scale=st.one_of(st.just(0.0), st.floats(1e-6, 0.9)))
def test_gmres_correction_equals_the_direct_one(seed, kind, n, nveh, scale):
    rng = np.random.default_rng(seed)
    A = _matrix(kind, n, rng)
    F = SparseLU(A)
    U, loc, Lf, Qf, m_sz, k_sz, G = _contacts(rng, F.n, nveh, scale, A)
    yU = rng.normal(size=len(U))
    K = Lf.shape[1]
    z = np.linalg.solve(np.eye(K) + Qf @ G @ Lf, Qf @ yU)
    w_ref = Lf @ z
    w, products, ok, cw = _call(F, U, loc, Lf, Qf, m_sz, k_sz, yU)
    assert ok
    # condition number at most (1 + 0.9)/(1 − 0.9) = 19: the residual's 1e-13 gives ~2e-12
    tol = 1e-11 * max(np.abs(w_ref).max(), np.abs(Lf).max() * np.abs(Qf @ yU).max(), 1e-300)
    assert np.abs(w - w_ref).max() <= tol
    # GMRES converges in at most K steps (and restarts every RESTART), each restart cycle
    # ending with the true residual's product
    if np.any(Qf @ yU):
        assert 0 < products <= K + 1 + 2 * (K // krylov.RESTART + 1)
    else:
        assert products == 0 and not w.any()
    assert not cw.any()        # its scratch left zero, as the step's next use needs


def test_a_zero_load_needs_no_product():
    rng = np.random.default_rng(3)
    A = _matrix("spd", 60, rng)
    F = SparseLU(A)
    U, loc, Lf, Qf, m_sz, k_sz, _ = _contacts(rng, F.n, 3, 0.5, A)
    w, products, ok, _ = _call(F, U, loc, Lf, Qf, m_sz, k_sz, np.zeros(len(U)))
    assert ok and products == 0 and not w.any()


def test_no_convergence_and_non_finite_input_are_reported():
    """Too few products for the residual, or a NaN in y_U: not converged (the step then takes
    the direct correction), never a wrong w reported as converged."""
    rng = np.random.default_rng(4)
    A = _matrix("nonsymmetric", 90, rng)
    F = SparseLU(A)
    U, loc, Lf, Qf, m_sz, k_sz, _ = _contacts(rng, F.n, 5, 0.9, A)
    yU = rng.normal(size=len(U))
    _, products, ok, _ = _call(F, U, loc, Lf, Qf, m_sz, k_sz, yU, maxit=1)
    assert not ok and products == 2          # the one product and the residual's check
    yU[0] = np.nan
    _, _, ok, _ = _call(F, U, loc, Lf, Qf, m_sz, k_sz, yU)
    assert not ok


def test_the_choice_follows_the_counts():
    """Few contacts: the direct correction; many contacts over a small reach: GMRES."""
    n = 400
    Lp = np.arange(0, 3 * n + 1, 3, dtype=np.int64)      # three entries a column of L
    Up = Lp.copy()
    cols = np.arange(100, dtype=np.int64)
    few_m, few_k = np.array([26, 26], np.int64), np.array([10, 10], np.int64)
    many_m, many_k = np.full(60, 26, np.int64), np.full(60, 10, np.int64)
    assert not _cheaper(Lp, Up, cols, 52, few_m, few_k)
    assert _cheaper(Lp, Up, cols, 1560, many_m, many_k)
    # the same many contacts over a reach so large that the sparse solves cost more
    big = np.arange(n, dtype=np.int64)
    Lp_big = np.arange(0, 4000 * n + 1, 4000, dtype=np.int64)
    assert not _cheaper(Lp_big, Lp_big, big, 60, np.full(6, 10, np.int64),
                        np.full(6, 10, np.int64))
