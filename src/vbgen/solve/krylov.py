"""The Woodbury correction of many contacts by GMRES, with no dense K×K matrix.

The fast solver's step (docs/architecture.md, "Coupled step and linear solvers") corrects the
bridge's solution for the vehicles through the contacts' low-rank system

    (I + Qf G_UU Lf) z = Qf y_U,        w = Lf z,

K rows (one per contact of full rank), with G_UU = (A_b⁻¹)_UU over the touched DOFs U. The
direct way (``solvers._woodbury_lowrank``) gathers G_UU, forms the K×K matrix and factorises
it: |U|² + |U|·K·(contacts' DOFs) + K³/3 operations, the cube and the square of the number of
vehicles. With tens of vehicles on the deck that is most of a step.

Here the system is solved by GMRES instead, and the matrix is never formed: a product
(I + Qf G_UU Lf) v needs G_UU u for u = Lf v, and that is (A_b⁻¹ E_U u)_U, the partial forward
and back substitutions over the reach of U that the step runs anyway (``sparse_lu``). So a
product costs two sparse solves over the reach and the contacts' own blocks, linear in the
vehicles. The system is close to the identity (Qf G_UU Lf is the tyres' stiffness times the
deck's flexibility at the contacts: its entries were below 1e-2 on the decks measured,
docs/performance.md, "The correction by GMRES"), so GMRES needs few products.

Convergence is judged on the true residual ‖b − A z‖ ≤ tol·‖b‖ (recomputed by a product after
every restart cycle, not GMRES's running estimate). A solve that does not get there within
``maxit`` products (the fast solver's ``krylov_max_products``, default
``solvers.KRYLOV_MAX_PRODUCTS``) says so, and the caller takes the direct correction for that
step.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from vbgen.solve import jitdeps
from vbgen.solve.solvers import _woodbury_rhs
from vbgen.solve.sparse_lu import _back_partial, _forward_sparse

__all__ = ["TOLERANCE", "RESTART", "MIN_CONTACTS"]

#: sha256 of the sources of the modules whose kernels are called here (jitdeps.CALLERS);
#: refresh with ``python -m vbgen.solve.jitdeps --write``.
DEPENDENCIES_SHA256 = "65e7c8acc59bc90a67e6b938ae1c6b6479e4b7fb355d352ec248cb02e43772d5"

_CACHE = jitdeps.cache_allowed(__name__, DEPENDENCIES_SHA256)

#: Relative true residual at which GMRES stops. The system's condition number was 1.01–1.04
#: on the decks measured, so the correction is then exact to about this relative accuracy,
#: far inside the fast solver's agreement with the reference solver (1e-8).
TOLERANCE = 1e-13
#: Krylov vectors kept before a restart.
RESTART = 40
#: Contacts of a fleet (all its vehicles' together) below which the solver's own choice
#: ("auto") never takes GMRES, so that such runs do not compile it (about 2.5 s): with 100
#: contacts on the deck (ten trucks on the 9 845-DOF grillage) the direct correction was the
#: cheaper, and the cost estimate chose it (docs/performance.md, "The correction by GMRES").
MIN_CONTACTS = 150


@njit(cache=_CACHE, no_cpython_wrapper=True)
def _lf_blocks(Lf, v, m_sz, k_sz, loc, u):  # pragma: no cover - compiled
    """u = Lf v over each vehicle's own rows and columns of Lf (``loc``); vehicles sharing a
    DOF add into its row."""
    for r in range(u.shape[0]):
        u[r] = 0.0
    at = 0
    col = 0
    for i in range(m_sz.shape[0]):
        m = m_sz[i]
        k = k_sz[i]
        for r in range(m):
            lr = loc[at + r]
            acc = 0.0
            for j in range(k):
                acc += Lf[lr, col + j] * v[col + j]
            u[lr] += acc
        at += m
        col += k


@njit(cache=_CACHE, no_cpython_wrapper=True)
def _contact_product(v, out, u, Lf, Qf, m_sz, k_sz, loc, Lp, Li, Lx, pr, Up, Ui, Ux, diag,
                     pc, cols, rows, U2, z, cw):  # pragma: no cover - compiled
    """out = (I + Qf G_UU Lf) v with G_UU u = (A_b⁻¹ E_U u)_U by the partial solves over the
    reach (``cols`` ascending, ``rows`` descending). Lf and Qf are read over each vehicle's
    own rows and columns only (``loc``, as ``solvers._woodbury_rhs``). ``u`` is |U| scratch;
    ``z`` and ``cw`` are n-long scratch, ``cw`` zero on ``cols`` before and after."""
    _lf_blocks(Lf, v, m_sz, k_sz, loc, u)
    # cw = −L⁻¹ Pr E_U u over the reach, then y = (Pc U⁻¹ cw)_U = −G_UU u
    _forward_sparse(Lp, Li, Lx, pr, cw, cols, U2, u, z)
    y = _back_partial(Up, Ui, Ux, diag, pc, cw, rows, U2, z)
    for j in cols:
        cw[j] = 0.0
    qy = _woodbury_rhs(Qf, y, m_sz, k_sz, loc)       # Qf y over each vehicle's block
    for e in range(out.shape[0]):
        out[e] = v[e] - qy[e]


@njit(cache=_CACHE, no_cpython_wrapper=True)
def _norm(x):  # pragma: no cover - compiled
    """‖x‖₂, scaled by the largest entry so that tiny or huge entries neither underflow nor
    overflow in the squares (as BLAS's dnrm2); NaN if an entry is."""
    big = 0.0
    for i in range(x.shape[0]):
        a = abs(x[i])
        if a > big or a != a:
            big = a
    if big == 0.0 or not np.isfinite(big):
        return big
    s = 0.0
    for i in range(x.shape[0]):
        t = x[i] / big
        s += t * t
    return big * np.sqrt(s)


# Long on purpose (≈95 lines): restarted GMRES as one kernel; the Arnoldi loop, its Givens
# rotations and the true residual share their workspaces, which pieces would each take.
@njit(cache=_CACHE, no_cpython_wrapper=True)
def _gmres_correction(Lf, Qf, yU, m_sz, k_sz, loc, Lp, Li, Lx, pr, Up, Ui, Ux, diag, pc,
                      cols, rows, U2, z, cw, tol, maxit, restart):  # pragma: no cover - compiled
    """w = Lf z of (I + Qf G_UU Lf) z = Qf y_U by restarted GMRES (no preconditioner: the
    matrix is close to the identity), the products by :func:`_contact_product`.

    Returns (w, products, converged): converged is True when the true residual is at most
    ``tol`` times ‖Qf y_U‖ (w is then the correction), False after ``maxit`` products without
    that, or on a non-finite residual (w is then not to be used)."""
    K = Lf.shape[1]
    mU = Lf.shape[0]
    u = np.empty(mU)
    b = _woodbury_rhs(Qf, yU, m_sz, k_sz, loc)        # Qf y_U over each vehicle's block
    x = np.zeros(K)
    w = np.zeros(mU)
    bnorm = _norm(b)
    if bnorm == 0.0:
        return w, 0, True
    if not np.isfinite(bnorm):
        return w, 0, False
    mr = min(restart, K) if K > 0 else 1
    V = np.empty((mr + 1, K))
    H = np.zeros((mr + 1, mr))
    cs = np.empty(mr)
    sn = np.empty(mr)
    g = np.empty(mr + 1)
    yk = np.empty(mr)
    r = np.empty(K)
    for i in range(K):
        r[i] = b[i]
    beta = bnorm                      # x = 0: the residual is b
    products = 0
    converged = False
    while True:
        if beta <= tol * bnorm:
            converged = True
            break
        if products >= maxit or not np.isfinite(beta):
            break
        for i in range(K):
            V[0, i] = r[i] / beta
        g[0] = beta
        for i in range(1, mr + 1):
            g[i] = 0.0
        jend = 0
        for j in range(mr):
            wj = V[j + 1]
            _contact_product(V[j], wj, u, Lf, Qf, m_sz, k_sz, loc, Lp, Li, Lx, pr, Up, Ui,
                             Ux, diag, pc, cols, rows, U2, z, cw)
            products += 1
            for i in range(j + 1):        # modified Gram–Schmidt
                h = 0.0
                for e in range(K):
                    h += wj[e] * V[i, e]
                H[i, j] = h
                for e in range(K):
                    wj[e] -= h * V[i, e]
            hn = _norm(wj)
            H[j + 1, j] = hn
            for i in range(j):            # the earlier rotations on the new column
                t = cs[i] * H[i, j] + sn[i] * H[i + 1, j]
                H[i + 1, j] = -sn[i] * H[i, j] + cs[i] * H[i + 1, j]
                H[i, j] = t
            den = np.sqrt(H[j, j] * H[j, j] + hn * hn)
            if den == 0.0 or not np.isfinite(den):
                break
            cs[j] = H[j, j] / den
            sn[j] = hn / den
            H[j, j] = den
            H[j + 1, j] = 0.0
            g[j + 1] = -sn[j] * g[j]
            g[j] = cs[j] * g[j]
            jend = j + 1
            if abs(g[j + 1]) <= tol * bnorm or hn == 0.0 or products >= maxit:
                break
            for e in range(K):
                wj[e] /= hn
        if jend == 0:
            break
        for i in range(jend - 1, -1, -1):  # H y = g, upper triangular
            acc = g[i]
            for q in range(i + 1, jend):
                acc -= H[i, q] * yk[q]
            yk[i] = acc / H[i, i]
        for i in range(jend):
            for e in range(K):
                x[e] += yk[i] * V[i, e]
        # the true residual b − A x, by one more product (GMRES's estimate is not trusted)
        _contact_product(x, r, u, Lf, Qf, m_sz, k_sz, loc, Lp, Li, Lx, pr, Up, Ui, Ux, diag,
                         pc, cols, rows, U2, z, cw)
        products += 1
        for i in range(K):
            r[i] = b[i] - r[i]
        beta = _norm(r)
    if converged:
        _lf_blocks(Lf, x, m_sz, k_sz, loc, w)
    return w, products, converged


#: Products GMRES is assumed to take, in the choice between it and the direct correction (it
#: took 4–7 to 1e-13 on the decks measured, the true residual's product included).
EXPECTED_PRODUCTS = 8
#: How much slower an operation of the sparse solves runs than one of the direct correction's
#: dense loops (on the 9 845-DOF grillage with ten trucks, docs/performance.md, "Many vehicles
#: on one deck": a partial solve did some 45 000 multiply-adds in 0.07 ms, the direct
#: correction some 1.4 million in 0.5 ms, 0.6 against 2.8 per ns; the sparse solves wait on
#: memory, the dense loops stream through it).
SPARSE_WEIGHT = 4.0


@njit(cache=_CACHE, no_cpython_wrapper=True)
def _iterative_cheaper(Lp, Up, cols, mU, m_sz, k_sz):  # pragma: no cover - compiled
    """True when GMRES is expected to cost less than the direct correction: the direct one
    takes |U|² (gathering G_UU) + (|U| + K)·Σ m_i k_i (forming I + Qf G_UU Lf) + K³/3 (its
    LU), GMRES :data:`EXPECTED_PRODUCTS` products of two sparse solves over the reach (their
    factor entries) and the contacts' blocks, weighted by :data:`SPARSE_WEIGHT`."""
    K = 0
    blocks = 0
    for i in range(m_sz.shape[0]):
        K += k_sz[i]
        blocks += m_sz[i] * k_sz[i]
    direct = float(mU) * mU + float(mU + K) * blocks + float(K) * K * K / 3.0
    reach = 0
    for j in cols:
        reach += (Lp[j + 1] - Lp[j]) + (Up[j + 1] - Up[j]) + 2
    product = 2.0 * reach + 2.0 * blocks + 6.0 * K      # + Gram–Schmidt's few K-vectors
    return EXPECTED_PRODUCTS * SPARSE_WEIGHT * product < direct
