"""A lane's shape coefficients on a model of very many free DOFs: the (element, free DOF) keys
of the lane's assembly must not overflow 32-bit integers (a deck of a million free DOFs has
keys beyond 2³¹; the bug showed as a negative index while the lanes were built)."""

from types import SimpleNamespace

import numpy as np
import scipy.sparse as sp

from vbgen.road.lanes import _girder_data

N_EL = 400


def _model(n_free: int, stride: int):
    """N_EL + 1 nodes along x (elements of 2 m, no element table: imported axes), full DOF k
    mapped to free DOF stride·k of n_free."""
    xyz = np.zeros((N_EL + 1, 3))
    xyz[:, 0] = 2.0 * np.arange(N_EL + 1)
    n_full = 6 * (N_EL + 1)
    T = sp.csr_matrix((np.ones(n_full), (np.arange(n_full), stride * np.arange(n_full, dtype=np.int64))),
                      shape=(n_full, n_free))
    return SimpleNamespace(nodes=SimpleNamespace(xyz=xyz), elements=[], T=T)


def test_girder_columns_beyond_32_bit_keys():
    nodes, els = list(range(N_EL + 1)), [-1] * N_EL
    n_full = 6 * (N_EL + 1)
    small = _girder_data(_model(n_full, 1), nodes, els)
    stride = 2400                      # 2 400 · 2 406 free DOFs: keys of the last elements > 2³¹
    n_free = stride * n_full
    assert (N_EL - 1) * n_free > 2 ** 31
    big = _girder_data(_model(n_free, stride), nodes, els)
    used = small.cols >= 0
    assert used.any() and np.array_equal(big.cols >= 0, used)
    assert np.array_equal(big.cols[used], small.cols[used] * stride)
    assert np.array_equal(big.A, small.A) and np.array_equal(big.D, small.D)
