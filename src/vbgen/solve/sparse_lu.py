"""A sparse LU factorisation solved by compiled triangular solves, whole or over a few DOFs.

SuperLU (``scipy.sparse.linalg.splu``) factorises; this module keeps its factors and solves with
them in numba kernels, because the coupled step needs what ``SuperLU.solve`` cannot give: the
forward and backward halves separately, and each of them restricted to the *reach* of a few
DOFs (docs/architecture.md, "Coupled step and linear solvers").

With ``Pr A Pc = L U`` (L unit lower, U upper) and x = A⁻¹ b:

* ``forward(b)``: c = L⁻¹ Pr b, the whole forward substitution (permuted space);
* ``back(c)``: x = Pc U⁻¹ c, the whole back substitution (original DOF order);
* ``back_at(c, dofs)``: x[dofs] only. z_j of U z = c needs the z_k of row j (k > j), and so on:
  the rows reached from ``dofs`` in the graph of U's rows. For a deck those are the DOFs under
  the vehicles and their elimination-tree ancestors, a small part of U;
* ``forward_sparse_update(c, dofs, w)``: c ← c − L⁻¹ Pr E w for a load w at ``dofs`` only,
  over the columns of L reached from them.

A symmetric matrix (the bridge's effective matrix cM·M + cC·C + cK·K) is factorised with
SuperLU's symmetric mode (minimum degree on Aᵀ + A, diagonal pivots): Pr = Pcᵀ, less fill and a
faster solve than the default column ordering with partial pivoting; if that factorisation
fails or meets a tiny pivot, the default one is used.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numba import njit

__all__ = ["SparseLU", "is_symmetric"]


def is_symmetric(A, rtol: float = 1e-13) -> bool:
    """True if sparse A equals its transpose to round-off."""
    A = sp.csr_matrix(A)
    diff = abs(A - A.T)
    scale = abs(A).max() if A.nnz else 1.0
    return diff.nnz == 0 or diff.max() <= rtol * scale


class SparseLU:
    """SuperLU factors of a square sparse matrix with compiled full and partial solves.

    ``symmetric``: None (default) checks the matrix; True/False forces the choice of SuperLU
    options (symmetric mode or the default). ``superlu`` keeps the SuperLU object (for
    multi-column solves at set-up, ``solve_many``).
    """

    def __init__(self, A, symmetric: bool | None = None):
        A = sp.csc_matrix(A, dtype=float)
        n = A.shape[0]
        if A.shape != (n, n):
            raise ValueError(f"SparseLU needs a square matrix, got {A.shape}")
        self.n = n
        if symmetric is None:
            symmetric = is_symmetric(A)
        lu = None
        if symmetric:
            try:
                lu = spla.splu(A, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                               options=dict(SymmetricMode=True))
            except RuntimeError:  # singular with diagonal pivots: fall back to pivoting
                lu = None
            if lu is not None and not _pivots_sound(lu):
                lu = None
        self.symmetric_mode = lu is not None
        if lu is None:
            lu = spla.splu(A)
        self.superlu = lu
        self.perm_r = np.ascontiguousarray(lu.perm_r, dtype=np.int64)
        self.perm_c = np.ascontiguousarray(lu.perm_c, dtype=np.int64)
        L = sp.csc_matrix(lu.L)
        U = sp.csc_matrix(lu.U)
        # strictly lower L by columns (its unit diagonal is implicit)
        Ls = sp.tril(L, k=-1, format="csc")
        Ls.sort_indices()
        # strictly upper U by rows (back substitution row by row, also over a subset of rows)
        Us = sp.triu(U, k=1, format="csr")
        Us.sort_indices()
        # unsigned 32-bit indices where they fit: numba then adds no negative-index wraparound
        # test to c[Li[k]], and the index traffic halves (the solves ran 1.5× faster so)
        idx = np.uint32 if max(Ls.nnz, Us.nnz, n) < 2**32 else np.int64
        self._L = (Ls.indptr.astype(idx), Ls.indices.astype(idx), Ls.data.copy())
        self._U = (Us.indptr.astype(idx), Us.indices.astype(idx), Us.data.copy())
        self._diag = np.ascontiguousarray(U.diagonal(), dtype=float)
        # One graph for both partial solves: j → struct(L[:, j]) ∪ struct(U[j, :]). A set closed
        # under it is closed under each, so one search serves the back and forward parts.
        both = (abs(Ls) + abs(Us.T)).tocsc()
        both.sort_indices()
        self._graph = (both.indptr.astype(np.int64), both.indices.astype(np.int64))
        # With the symmetric-mode factorisation a reach is taken as the union of paths to the
        # root in the elimination tree of that (lower-triangular) pattern made symmetric: the
        # pattern lies in the tree's filled graph, so every column's structure are ancestors
        # of it and the union is closed — found in |reach| steps, not |edges|. (After a
        # factorisation with row pivoting L and U differ too much for that; search the graph.)
        self._tree = self.symmetric_mode
        upper = both.T.tocsc()
        upper.sort_indices()
        self._parent = _elimination_tree(upper.indptr.astype(np.int64),
                                         upper.indices.astype(np.int64))
        self.nnz = int(Ls.nnz + Us.nnz + n)
        # scratch for the reach searches and partial solves (reused: nothing allocates per call
        # beyond the returned arrays)
        self._mark = np.zeros(n, np.int64)
        self._tag = np.zeros(1, np.int64)
        self._stack = np.empty(n, np.int64)
        self._z = np.zeros(n)

    # -- whole solves ---------------------------------------------------------------------------
    def solve(self, b: np.ndarray, out: np.ndarray | None = None,
              work: np.ndarray | None = None) -> np.ndarray:
        """x = A⁻¹ b (b of shape (n,)); into ``out`` if given, with ``work`` (n,) for the
        forward half (a loop that solves every step reuses both instead of allocating)."""
        c = self.forward(b, work)
        return self.back(c, out)

    def solve_many(self, B: np.ndarray) -> np.ndarray:
        """A⁻¹ B for a block of right-hand sides (n, k), through SuperLU's blocked solve."""
        return self.superlu.solve(np.asarray(B, dtype=float))

    def forward(self, b: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """c = L⁻¹ Pr b (in the permuted order; a new array, or ``out``)."""
        c = np.empty(self.n) if out is None else out
        _forward_full(self._L[0], self._L[1], self._L[2], self.perm_r,
                      np.ascontiguousarray(b, dtype=float), c)
        return c

    def back(self, c: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """x = Pc U⁻¹ c (in the original order; a new array, or ``out``; ``c`` is
        overwritten)."""
        x = np.empty(self.n) if out is None else out
        _back_full(self._U[0], self._U[1], self._U[2], self._diag, self.perm_c, c, x)
        return x

    # -- partial solves -------------------------------------------------------------------------
    def reach(self, dofs: np.ndarray) -> np.ndarray:
        """Positions (ascending, permuted order) that the partial solves for ``dofs`` need:
        everything reachable from them in L's column graph and U's row graph."""
        dofs = np.asarray(dofs, np.int64)
        seeds = np.concatenate([self.perm_c[dofs], self.perm_r[dofs]])
        if self._tree:
            return _tree_reach(self._parent, seeds, self._mark, self._tag)
        return _reach(self._graph[0], self._graph[1], seeds, self._mark, self._tag, self._stack)

    def back_rows(self, dofs: np.ndarray) -> np.ndarray:
        """Rows of U that ``back_at`` needs for x[dofs], in the order to process them."""
        return self.reach(dofs)[::-1].copy()

    def forward_columns(self, dofs: np.ndarray) -> np.ndarray:
        """Columns of L that ``forward_sparse_update`` touches for a load at ``dofs``, in order."""
        return self.reach(dofs)

    def back_at(self, c: np.ndarray, dofs: np.ndarray, rows: np.ndarray | None = None) -> np.ndarray:
        """x[dofs] of x = Pc U⁻¹ c, by back substitution over ``rows`` only (``back_rows``)."""
        dofs = np.asarray(dofs, np.int64)
        if rows is None:
            rows = self.back_rows(dofs)
        return _back_partial(self._U[0], self._U[1], self._U[2], self._diag, self.perm_c,
                             c, rows, dofs, self._z)

    def inverse_block(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """(A⁻¹)[rows, cols] (len(rows), len(cols)), one column at a time by a forward and a
        back substitution over only the positions that ``rows`` and ``cols`` reach: for the
        lane DOFs of a deck a fraction of two whole solves per column."""
        rows = np.asarray(rows, np.int64)
        cols = np.asarray(cols, np.int64)
        if len(rows) == 0 or len(cols) == 0:
            return np.zeros((len(rows), len(cols)))
        reach = self.reach(np.concatenate([rows, cols]))
        return _inverse_block(self._L[0], self._L[1], self._L[2], self._U[0], self._U[1],
                              self._U[2], self._diag, self.perm_r, self.perm_c, reach, rows,
                              cols)

    def forward_sparse_update(self, c: np.ndarray, dofs: np.ndarray, w: np.ndarray,
                              columns: np.ndarray | None = None) -> None:
        """c ← c − L⁻¹ Pr E w in place, E the unit columns of ``dofs`` (unique)."""
        dofs = np.asarray(dofs, np.int64)
        if columns is None:
            columns = self.forward_columns(dofs)
        _forward_sparse(self._L[0], self._L[1], self._L[2], self.perm_r, c, columns, dofs,
                        np.ascontiguousarray(w, dtype=float), self._z)


def _pivots_sound(lu, rtol: float = 1e-12) -> bool:
    """No pivot of U is zero, non-finite or negligible against the largest (diagonal pivoting
    without a threshold may meet one on a matrix that is symmetric but not definite)."""
    d = np.abs(lu.U.diagonal())
    return bool(np.all(np.isfinite(d)) and d.size and d.min() > rtol * d.max())


@njit(cache=True)
def _forward_full(Lp, Li, Lx, pr, b, c):  # pragma: no cover - compiled
    """c = L⁻¹ Pr b with L strictly lower by columns (unit diagonal implicit)."""
    n = b.shape[0]
    for i in range(n):
        c[pr[i]] = b[i]
    for j in range(n):
        cj = c[j]
        if cj != 0.0:
            for k in range(Lp[j], Lp[j + 1]):
                c[Li[k]] -= Lx[k] * cj


@njit(cache=True)
def _back_full(Up, Ui, Ux, d, pc, c, x):  # pragma: no cover - compiled
    """x = Pc U⁻¹ c with U = diag(d) + strictly upper by rows; ``c`` holds z on return."""
    n = c.shape[0]
    for j in range(n - 1, -1, -1):
        acc = c[j]
        for k in range(Up[j], Up[j + 1]):
            acc -= Ux[k] * c[Ui[k]]
        c[j] = acc / d[j]
    for i in range(n):
        x[i] = c[pc[i]]


@njit(cache=True)
def _reach(indptr, indices, seeds, mark, tag, stack):  # pragma: no cover - compiled
    """Nodes reachable from ``seeds`` in the graph j → indices[indptr[j]:indptr[j+1]],
    ascending. ``mark``/``tag`` avoid clearing; the marks are read back in one scan (cheaper
    than sorting the visit order)."""
    tag[0] += 1
    t = tag[0]
    top = 0
    count = 0
    lo = mark.shape[0]
    hi = -1
    for s in seeds:
        if mark[s] != t:
            mark[s] = t
            stack[top] = s
            top += 1
    while top > 0:
        top -= 1
        j = stack[top]
        count += 1
        lo = min(lo, j)
        hi = max(hi, j)
        for k in range(indptr[j], indptr[j + 1]):
            i = indices[k]
            if mark[i] != t:
                mark[i] = t
                stack[top] = i
                top += 1
    return _marked(mark, t, lo, hi, count)


@njit(cache=True)
def _marked(mark, t, lo, hi, count):  # pragma: no cover - compiled
    """The ``count`` positions in lo … hi with mark == t, ascending (one scan: cheaper than
    sorting a visit order)."""
    out = np.empty(count, np.int64)
    at = 0
    for j in range(lo, hi + 1):
        if mark[j] == t:
            out[at] = j
            at += 1
    return out


@njit(cache=True)
def _elimination_tree(indptr, indices):  # pragma: no cover - compiled
    """Elimination tree (parent, −1 at roots) of a symmetric pattern given by its upper
    triangle by columns (rows i < k of column k): Liu's algorithm with path compression."""
    n = indptr.shape[0] - 1
    parent = np.full(n, -1, np.int64)
    ancestor = np.full(n, -1, np.int64)
    for k in range(n):
        for q in range(indptr[k], indptr[k + 1]):
            i = indices[q]
            while i != -1 and i < k:
                nxt = ancestor[i]
                ancestor[i] = k
                if nxt == -1:
                    parent[i] = k
                i = nxt
    return parent


@njit(cache=True)
def _tree_reach(parent, seeds, mark, tag):  # pragma: no cover - compiled
    """Union of the elimination-tree paths from ``seeds`` to the root, ascending."""
    tag[0] += 1
    t = tag[0]
    count = 0
    lo = mark.shape[0]
    hi = -1
    for s in seeds:
        j = s
        while j >= 0 and mark[j] != t:
            mark[j] = t
            count += 1
            lo = min(lo, j)
            hi = max(hi, j)
            j = parent[j]
    return _marked(mark, t, lo, hi, count)


@njit(cache=True)
def _inverse_block(Lp, Li, Lx, Up, Ui, Ux, d, pr, pc, reach, rows, cols):  # pragma: no cover
    """(A⁻¹)[rows, cols]: per column j, c = L⁻¹ Pr e_j and z = U⁻¹ c over ``reach`` only
    (ascending, closed under both graphs and containing rows and cols, so nothing outside it
    is ever non-zero or needed)."""
    n = d.shape[0]
    z = np.zeros(n)
    out = np.empty((rows.shape[0], cols.shape[0]))
    nr = reach.shape[0]
    for q in range(cols.shape[0]):
        for a in range(nr):
            z[reach[a]] = 0.0
        z[pr[cols[q]]] = 1.0
        for a in range(nr):                      # forward, ascending
            j = reach[a]
            zj = z[j]
            if zj != 0.0:
                for k in range(Lp[j], Lp[j + 1]):
                    z[Li[k]] -= Lx[k] * zj
        for a in range(nr - 1, -1, -1):          # back, descending
            j = reach[a]
            acc = z[j]
            for k in range(Up[j], Up[j + 1]):
                acc -= Ux[k] * z[Ui[k]]
            z[j] = acc / d[j]
        for b in range(rows.shape[0]):
            out[b, q] = z[pc[rows[b]]]
    return out


@njit(cache=True)
def _back_partial(Up, Ui, Ux, d, pc, c, rows, dofs, z):  # pragma: no cover - compiled
    """x[dofs] of x = Pc U⁻¹ c, solving only the ``rows`` (descending, closed under U's row
    graph); ``z`` is scratch of length n."""
    for j in rows:
        acc = c[j]
        for k in range(Up[j], Up[j + 1]):
            acc -= Ux[k] * z[Ui[k]]
        z[j] = acc / d[j]
    out = np.empty(dofs.shape[0])
    for a in range(dofs.shape[0]):
        out[a] = z[pc[dofs[a]]]
    return out


@njit(cache=True)
def _forward_sparse(Lp, Li, Lx, pr, c, columns, dofs, w, z):  # pragma: no cover - compiled
    """c −= L⁻¹ Pr E w over ``columns`` (ascending, closed under L's column graph); ``z`` is
    scratch of length n, left zero on those columns."""
    for j in columns:
        z[j] = 0.0
    for a in range(dofs.shape[0]):
        z[pr[dofs[a]]] += w[a]
    for j in columns:
        zj = z[j]
        if zj != 0.0:
            for k in range(Lp[j], Lp[j + 1]):
                z[Li[k]] -= Lx[k] * zj
    for j in columns:
        c[j] -= z[j]
        z[j] = 0.0
