"""The small dense kernels of the Woodbury correction, against numpy written out here.

``_dense_solve`` calls LAPACK's dgesv the way numba's np.linalg.solve does, without its slow
compile; ``_woodbury_matrix`` forms I + Qf G_UU Lf vehicle by vehicle with loops instead of a
matmul; ``_put`` replaces slice assignments in the compiled step; ``_lu_factor`` and
``_lu_solve`` (LAPACK's dgetrf on the row-major buffer, i.e. the factors of Aᵀ, and the
triangular solves with them) are the overlapped step's LU, which reports a singular or
non-finite matrix instead of raising.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vbgen.solve.solvers import (_dense_solve, _lu_factor, _lu_factor_loops, _lu_solve,
                                 _lu_solve_loops, _put, _woodbury_matrix)


@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 40), seed=st.integers(0, 2**32 - 1), scale=st.floats(1e-6, 1e6))
def test_dense_solve_is_numpys_solve(n, seed, scale):
    rng = np.random.default_rng(seed)
    # non-symmetric, pivoting needed (a small leading entry), condition kept moderate
    A = scale * (np.eye(n) * rng.uniform(0.5, 2.0, n) + 0.3 * rng.standard_normal((n, n)))
    A[0, 0] *= 1e-3
    b = scale * rng.standard_normal(n)
    keep = A.copy()
    x = _dense_solve(A, b)
    ref = np.linalg.solve(A, b)
    assert np.array_equal(A, keep)                     # the matrix is not overwritten
    # backward stable (LU with partial pivoting), and numpy's answer to the condition number
    assert np.linalg.norm(A @ x - b) <= 1e-13 * np.linalg.norm(A) * np.linalg.norm(x)
    assert np.linalg.norm(x - ref) <= 1e-13 * np.linalg.cond(A) * np.linalg.norm(ref)


def test_dense_solve_of_a_fortran_or_strided_input_and_of_nothing():
    rng = np.random.default_rng(3)
    A = np.asfortranarray(np.eye(5) + 0.2 * rng.standard_normal((5, 5)))
    b = rng.standard_normal(10)[::2]           # every other entry: a strided view
    ref = np.linalg.solve(A, b)
    for a_in, b_in in ((A, b), (np.ascontiguousarray(A), np.ascontiguousarray(b))):
        assert np.allclose(_dense_solve(a_in, b_in), ref, rtol=1e-13, atol=0)
    assert _dense_solve(np.zeros((0, 0)), np.zeros(0)).shape == (0,)


def test_a_singular_matrix_raises_as_numpy_does():
    A = np.array([[1.0, 2.0], [2.0, 4.0]])
    with pytest.raises(np.linalg.LinAlgError):
        np.linalg.solve(A, np.ones(2))
    with pytest.raises(np.linalg.LinAlgError, match="singular"):
        _dense_solve(A, np.ones(2))


LU_PAIRS = [(_lu_factor, _lu_solve), (_lu_factor_loops, _lu_solve_loops)]


@pytest.mark.parametrize("factor, solve", LU_PAIRS, ids=["lapack", "loops"])
@settings(max_examples=40, deadline=None)
@given(n=st.integers(1, 130), seed=st.integers(0, 2**32 - 1), scale=st.floats(1e-6, 1e6))
def test_lu_factor_and_solve_are_numpys_solve(factor, solve, n, seed, scale):
    """Factor once, solve two right-hand sides: numpy's answer to the condition number, and
    backward stable; the exchanges are 0-based row numbers. Both the LAPACK form and the
    loops kept for a numba without dgetrf."""
    rng = np.random.default_rng(seed)
    A = scale * (np.eye(n) * rng.uniform(0.5, 2.0, n) + 0.3 * rng.standard_normal((n, n)))
    if n > 1:
        A[0, 0] = 0.0                  # the first pivot must come from another row
    LU, piv = A.copy(), np.full(n, -7, np.int64)
    assert factor(LU, piv)
    assert ((piv >= 0) & (piv < n)).all()
    for _ in range(2):
        b = scale * rng.standard_normal(n)
        keep = b.copy()
        x = solve(LU, piv, b)
        assert np.array_equal(b, keep)
        ref = np.linalg.solve(A, b)
        assert np.linalg.norm(A @ x - b) <= 1e-13 * np.linalg.norm(A) * np.linalg.norm(x)
        assert np.linalg.norm(x - ref) <= 1e-13 * np.linalg.cond(A) * np.linalg.norm(ref)


@pytest.mark.parametrize("factor, solve", LU_PAIRS, ids=["lapack", "loops"])
def test_lu_factor_reports_singular_and_non_finite_matrices(factor, solve):
    rng = np.random.default_rng(3)
    S = rng.standard_normal((5, 5))
    S[3] = 2.0 * S[1]                  # rank 4
    S[:, 2] = 0.0                      # an exactly zero pivot
    assert not factor(S.copy(), np.zeros(5, np.int64))
    for bad in (np.nan, np.inf):
        A = np.eye(4) + 0.1 * rng.standard_normal((4, 4))
        A[2, 1] = bad
        assert not factor(A, np.zeros(4, np.int64))
    assert factor(np.zeros((0, 0)), np.zeros(0, np.int64))
    assert solve(np.zeros((0, 0)), np.zeros(0, np.int64), np.zeros(0)).shape == (0,)


def test_put_copies_into_place_and_nothing_else():
    dst = np.arange(10, dtype=np.int64)
    _put(dst, 3, np.array([-1, -2, -3], np.int64))
    assert dst.tolist() == [0, 1, 2, -1, -2, -3, 6, 7, 8, 9]
    f = np.zeros(4)
    _put(f, 0, np.array([1.5, 2.5]))
    _put(f, 4, np.zeros(0))
    assert f.tolist() == [1.5, 2.5, 0.0, 0.0]


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), nveh=st.integers(1, 5), mU=st.integers(1, 30))
def test_woodbury_matrix_is_identity_plus_qf_g_lf(seed, nveh, mU):
    """Vehicles with m_i DOF slots (``loc``: indices into the touched DOFs, shared between
    vehicles when they stand on one element) and k_i low-rank columns; Qf's rows of vehicle i
    are non-zero on its own slots only. Oracle: I + Qf G_UU Lf, with Gu[a, q] = G_UU[q, a]."""
    rng = np.random.default_rng(seed)
    m_sz = rng.integers(1, min(12, mU) + 1, nveh)
    k_sz = np.array([rng.integers(1, m + 1) for m in m_sz])
    # a vehicle's slots are distinct touched DOFs; two vehicles may share some
    loc = np.concatenate([rng.choice(mU, size=m, replace=False) for m in m_sz]).astype(np.int64)
    K = int(k_sz.sum())
    G_UU = rng.standard_normal((mU, mU))
    Lf = rng.standard_normal((mU, K))
    Qf = np.zeros((K, mU))
    at = col = 0
    for m, k in zip(m_sz, k_sz):
        for r in range(m):
            Qf[col: col + k, loc[at + r]] = rng.standard_normal(k)
        at += m
        col += k
    A = _woodbury_matrix(np.ascontiguousarray(G_UU.T), Lf, Qf, m_sz.astype(np.int64),
                         k_sz.astype(np.int64), loc)
    assert np.allclose(A, np.eye(K) + Qf @ G_UU @ Lf, rtol=1e-12, atol=1e-12)
