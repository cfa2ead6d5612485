"""The coupled-only part of a time step as one compiled call (fleet blocks → solved x), and a
fleet's contact kinematics as one compiled call per time (:class:`FleetKinematics`).

``coupling.run`` with one fleet holding every vehicle and the fast solver in its default
"partial" mode would otherwise make about ten compiled calls per step with Python between them
(the fleet's blocks, packing, the low-rank system, the forward substitution, the reach of the
touched DOFs, the partial back substitution, the Woodbury system, the sparse forward update,
the back substitution, the vehicles' back substitution). On a small bridge that glue costs
more than the arithmetic. :class:`CoupledStep` makes them one call of :func:`_coupled_step`,
which runs the *same* kernels in the same order on the same data (so it gives the numbers of
the packed path, ``FastSolver.solve_packed``, which the tests compare it with).

On a large bridge (:data:`OVERLAP_MIN_NNZ`) :func:`_coupled_step_overlap` takes the step
instead: the bridge's part (its history products M·hM + C·hC, the forward substitution, y_U)
and the vehicles' part (blocks, condensation, the Woodbury matrix and its LU) on two threads,
exact by linearity, then the correction and the back substitution beside the next step's
kinematics (docs/architecture.md, "Coupled step and linear solvers").

What is called from Python instead, and why: the generated ``stamp_many`` kernels (a cached
kernel here must not call a generated module's kernel: numba would keep the old kernel in its
cache after the module is regenerated), the integrator's
history and update (the work a bridge-alone step does too, left identical to it; on a small
bridge the bridge products as well), and the rare cases: a DOF outside the precomputed G (it is
extended, then the step takes the packed path), and a non-finite load or block (the run stops).

The kernels called here live in other files, so this module records their sources' digest
(:mod:`vbgen.solve.jitdeps`): with a stale digest it compiles without numba's cache.
"""

from __future__ import annotations

import numpy as np
import numba
from numba import njit, prange

from vbgen.solve import jitdeps
from vbgen.coupled.fleet import (_finite, _fleet_dofs, _fleet_fill, _fleet_positions,
                                 _fleet_step, _fleet_step_at)
from vbgen.solve.integrators import _history_products
from vbgen.road.lanes import _shape_kernel
from vbgen.road.roughness import _hermite5_eval
from vbgen.solve.solvers import (FastSolver, _first_unique, _gather_G, _lf_times,
                                   _lowrank_system, _lu_factor, _lu_solve, _put, _vehicle_back,
                                   _woodbury_lowrank, _woodbury_matrix, _woodbury_rhs)
from vbgen.solve.sparse_lu import (_back_full, _back_partial, _forward_full, _forward_sparse,
                                     _reach, _tree_reach)
from vbgen.solve.krylov import (MIN_CONTACTS, RESTART, TOLERANCE, _gmres_correction,
                                _iterative_cheaper)

__all__ = ["CoupledStep", "FleetKinematics", "OK", "NON_FINITE", "EXTEND"]

#: sha256 of the sources of the modules whose kernels are called here (jitdeps.CALLERS);
#: refresh with ``python -m vbgen.solve.jitdeps --write``.
DEPENDENCIES_SHA256 = "3a9fd81d3eb73a981c135e76e0f730a6ccb71a9c2ddcadce20c1b5d03365d064"

_CACHE = jitdeps.cache_allowed(__name__, DEPENDENCIES_SHA256)

#: Status codes of :func:`_coupled_step`.
OK, NON_FINITE, EXTEND = 0, 1, 2

#: ``FastSolver.correction`` → :func:`_coupled_step_krylov`'s ``correction`` code.
_CORRECTIONS = {"auto": 0, "direct": 1, "iterative": 2}


# no_cpython_wrapper: a kernel only other kernels call (docs/architecture.md, "Kernels
# only kernels call"); calling it from Python would crash, tests/test_kernel_only.py.
@njit(cache=_CACHE, no_cpython_wrapper=True)
def _active_vehicles(meta, vidx, m_sz, k_sz):  # pragma: no cover - compiled
    """The vehicles on the deck (meta[i, 0] > 0, as ``_fleet_step`` writes it): their index,
    touched DOFs and contacts into the first entries of vidx, m_sz, k_sz; returns how many."""
    a = 0
    for i in range(meta.shape[0]):
        if meta[i, 0] > 0:
            vidx[a] = i
            m_sz[a] = meta[i, 0]
            k_sz[a] = meta[i, 1]
            a += 1
    return a


@njit(cache=_CACHE)
def _coupled_step(coff, dofs_e, N, cc, ccoff, vc, vcoff, mbb, cbb, kbb, cbv, kbv, cvb, kvb, pb,
                  pv, nvoff, Mv, Cv, Kv, mvoff, loc, scratch, meta, sec, cM, cC, cK, skip_k,
                  voff, hK, hC, hM, out, P, wload, nb, ainv, ainv_off, nv, rv_off, where, pos,
                  G, Lp, Li, Lx, pr, Up, Ui, Ux, diag, pc, tree, parent, gptr, gind, mark, tag,
                  stack, z, c, key, nkey, reach, rows, nreach, x):  # pragma: no cover - compiled
    """One step's coupled-only work, in the order of ``run`` + ``FastSolver._packed_step``.

    1. ``_fleet_step``: every vehicle's effective blocks, its terms of M·hM + C·hC (+ K·hK)
       into ``out`` and its load into ``P``;
    2. the right-hand side P ← wload·P + out, checked finite with the blocks (else
       NON_FINITE, before any solve);
    3. every touched DOF must have its rows in G (else EXTEND: ``P`` then holds the
       right-hand side and ``meta``/``sec`` the blocks, for the packed path);
    4. the low-rank system, the whole forward substitution, the reach of the touched DOFs
       (kept in ``key``/``reach``/``rows`` while they are unchanged), y_U by the partial back
       substitution, the Woodbury correction w, the sparse forward update, the whole back
       substitution into x[:nb] and the vehicles' back substitution into x[nb:].

    Returns (status, U, vals): the fleet's touched DOFs and block values (as _fleet_step).
    """
    U, vals = _fleet_step(coff, dofs_e, N, cc, ccoff, vc, vcoff, mbb, cbb, kbb, cbv, kbv, cvb,
                          kvb, pb, pv, nvoff, Mv, Cv, Kv, mvoff, loc, scratch, meta, sec, cM, cC,
                          cK, skip_k, voff, hK, hC, hM, out, P)
    for i in range(P.shape[0]):
        P[i] = P[i] * wload + out[i]
    if not (_finite(P) and _finite(vals)):
        return NON_FINITE, U, vals
    for i in range(U.shape[0]):
        if pos[U[i]] < 0:
            return EXTEND, U, vals
    # the packed blocks (PackedBlocks' layout) straight from the fleet's vals
    nveh = meta.shape[0]
    vidx = np.empty(nveh, np.int64)
    m_sz = np.empty(nveh, np.int64)
    k_sz = np.empty(nveh, np.int64)
    nact = _active_vehicles(meta, vidx, m_sz, k_sz)
    vidx, m_sz, k_sz = vidx[:nact], m_sz[:nact], k_sz[:nact]
    tD = sec[0]
    tB = sec[1]
    Ds = vals[:tD]
    Bs = vals[tD: tD + tB]
    Cs = vals[tD + tB: tD + 2 * tB]
    Ls = vals[tD + 2 * tB:]
    rhs = P[:nb]                 # a view: P is not read again after the checks above
    rv = P[nb:]
    xb = x[:nb]
    if nact == 0:
        _forward_full(Lp, Li, Lx, pr, rhs, c)
        _back_full(Up, Ui, Ux, diag, pc, c, xb)
        _put(x, nb, _vehicle_back(ainv, ainv_off, nv, rv_off, vidx, m_sz, U, Cs, rv, xb))
        return OK, U, vals
    U2, lc, Lf, Qf, keff = _lowrank_system(ainv, ainv_off, nv, rv_off, vidx, m_sz, k_sz, U,
                                           Ds, Bs, Cs, Ls, rv, rhs, where)
    mU = U2.shape[0]
    pU = np.empty(mU, np.int64)
    for i in range(mU):
        pU[i] = pos[U2[i]]
    _forward_full(Lp, Li, Lx, pr, rhs, c)
    _update_reach(U2, pc, pr, tree, parent, gptr, gind, mark, tag, stack, key, nkey, reach,
                  rows, nreach)
    nr = nreach[0]
    cols = reach[:nr]
    yU = _back_partial(Up, Ui, Ux, diag, pc, c, rows[:nr], U2, z)
    w = _woodbury_lowrank(G, pU, Lf, Qf, yU, m_sz, keff, lc)
    _forward_sparse(Lp, Li, Lx, pr, c, cols, U2, w, z)
    _back_full(Up, Ui, Ux, diag, pc, c, xb)
    _put(x, nb, _vehicle_back(ainv, ainv_off, nv, rv_off, vidx, m_sz, U, Cs, rv, xb))
    return OK, U, vals


# Long on purpose (≈90 lines): the one compiled call of a step from Python, as _coupled_step,
# whose body it repeats but for the correction (its docstring says why not a shared kernel).
@njit(cache=_CACHE)
def _coupled_step_krylov(coff, dofs_e, N, cc, ccoff, vc, vcoff, mbb, cbb, kbb, cbv, kbv, cvb,
                         kvb, pb, pv, nvoff, Mv, Cv, Kv, mvoff, loc, scratch, meta, sec, cM, cC,
                         cK, skip_k, voff, hK, hC, hM, out, P, wload, nb, ainv, ainv_off, nv,
                         rv_off, where, pos, G, Lp, Li, Lx, pr, Up, Ui, Ux, diag, pc, tree,
                         parent, gptr, gind, mark, tag, stack, z, c, key, nkey, reach, rows,
                         nreach, x, correction, kstats, cw, kmax):  # pragma: no cover - compiled
    """:func:`_coupled_step` whose Woodbury correction may be solved by GMRES, with the partial
    solves as its products (:mod:`vbgen.solve.krylov`): ``correction`` 0 takes it where
    :func:`~vbgen.solve.krylov._iterative_cheaper` expects it to cost less than the direct
    one, 2 always; a solve that does not converge within ``kmax`` products takes the direct
    correction. ``kstats`` counts the steps corrected by GMRES, its products and the solves
    that did not converge; ``cw`` is n-long scratch of zeros. G need not cover the touched DOFs
    of a step that GMRES corrects (no window move); a step that needs the direct correction and
    is not covered returns EXTEND with P as the packed path needs it.

    Its body repeats :func:`_coupled_step`'s but for the correction, on purpose: a kernel of
    its own, so that a run that never takes GMRES does not compile it (about 2.5 s, in every
    first run); the shared first half as a kernel of its own cost more compiling than it saves
    (a call of 70 arguments returning 14: the three kernels took 13.9 s of their own against
    4.6 s for the one body, in one run of benchmarks/cold_start_bench.py each), and numba
    cannot inline it (Python passes more than 30 arguments as a tuple, which numba's inliner
    refuses). tests/coupled/test_iterative_correction.py runs it with GMRES and with every solve
    falling back to the direct correction, equal to :func:`_coupled_step`'s runs.
    """
    U, vals = _fleet_step(coff, dofs_e, N, cc, ccoff, vc, vcoff, mbb, cbb, kbb, cbv, kbv, cvb,
                          kvb, pb, pv, nvoff, Mv, Cv, Kv, mvoff, loc, scratch, meta, sec, cM, cC,
                          cK, skip_k, voff, hK, hC, hM, out, P)
    for i in range(P.shape[0]):
        P[i] = P[i] * wload + out[i]
    if not (_finite(P) and _finite(vals)):
        return NON_FINITE, U, vals
    # G must cover every touched DOF for the direct correction only (GMRES does not read G)
    covered = True
    for i in range(U.shape[0]):
        if pos[U[i]] < 0:
            covered = False
            break
    # the packed blocks (PackedBlocks' layout) straight from the fleet's vals
    nveh = meta.shape[0]
    vidx = np.empty(nveh, np.int64)
    m_sz = np.empty(nveh, np.int64)
    k_sz = np.empty(nveh, np.int64)
    nact = _active_vehicles(meta, vidx, m_sz, k_sz)
    vidx, m_sz, k_sz = vidx[:nact], m_sz[:nact], k_sz[:nact]
    tD = sec[0]
    tB = sec[1]
    Ds = vals[:tD]
    Bs = vals[tD: tD + tB]
    Cs = vals[tD + tB: tD + 2 * tB]
    Ls = vals[tD + 2 * tB:]
    rhs = P[:nb]                 # a view: P is not read again after the checks above
    rv = P[nb:]
    xb = x[:nb]
    if nact == 0:
        _forward_full(Lp, Li, Lx, pr, rhs, c)
        _back_full(Up, Ui, Ux, diag, pc, c, xb)
        _put(x, nb, _vehicle_back(ainv, ainv_off, nv, rv_off, vidx, m_sz, U, Cs, rv, xb))
        return OK, U, vals
    # the right-hand side as it is now, for the packed path if the step must hand back
    saved = rhs[:0].copy() if covered else rhs.copy()
    U2, lc, Lf, Qf, keff = _lowrank_system(ainv, ainv_off, nv, rv_off, vidx, m_sz, k_sz, U,
                                           Ds, Bs, Cs, Ls, rv, rhs, where)
    mU = U2.shape[0]
    pU = np.empty(mU, np.int64)
    for i in range(mU):
        pU[i] = pos[U2[i]]
    _forward_full(Lp, Li, Lx, pr, rhs, c)
    _update_reach(U2, pc, pr, tree, parent, gptr, gind, mark, tag, stack, key, nkey, reach,
                  rows, nreach)
    nr = nreach[0]
    cols = reach[:nr]
    yU = _back_partial(Up, Ui, Ux, diag, pc, c, rows[:nr], U2, z)
    solved = False
    if correction == 2 or _iterative_cheaper(Lp, Up, cols, mU, m_sz, keff):
        w, products, solved = _gmres_correction(Lf, Qf, yU, m_sz, keff, lc, Lp, Li, Lx, pr, Up,
                                                Ui, Ux, diag, pc, cols, rows[:nr], U2, z, cw,
                                                TOLERANCE, kmax, RESTART)
        kstats[0] += solved
        kstats[1] += products
        kstats[2] += not solved
    if not solved:
        if not covered:          # as before the low-rank system: the packed path extends G
            _put(rhs, 0, saved)
            return EXTEND, U, vals
        w = _woodbury_lowrank(G, pU, Lf, Qf, yU, m_sz, keff, lc)
    _forward_sparse(Lp, Li, Lx, pr, c, cols, U2, w, z)
    _back_full(Up, Ui, Ux, diag, pc, c, xb)
    _put(x, nb, _vehicle_back(ainv, ainv_off, nv, rv_off, vidx, m_sz, U, Cs, rv, xb))
    return OK, U, vals


# -- the step with the vehicles' work beside the bridge's -----------------------------------------
#
# The coupled-only work of a step splits in two parts that need nothing of each other until the
# Woodbury correction: the bridge's (the whole forward substitution of the bridge's own
# right-hand side and y_U of it by the partial back substitution) and the vehicles' (their
# blocks, condensation, the k×k Woodbury matrix and its LU factors). By linearity
#     y_U = (A_b⁻¹ (r_A + E_U r_B))_U = (A_b⁻¹ r_A)_U + G_UU r_B,
# with r_A the bridge's right-hand side and r_B the vehicles' load on the touched DOFs, and
#     x_b = A_b⁻¹ (r_A + E_U (r_B − w)),
# so the one sparse forward update carries both r_B and the correction w. The two parts run on
# two threads (numba's prange over two tasks), and the serial remainder is the Woodbury solve,
# the sparse forward update and the whole back substitution. With one thread the two tasks run
# one after the other: the same arithmetic, so the same numbers.


@njit(cache=_CACHE, no_cpython_wrapper=True)
def _bridge_task(P, out, wload, nb, rA, Lp, Li, Lx, pr, c, Up, Ui, Ux, diag, pc, rows, U2, z,
                 yA, products, Mp, Mi, Mx, Cp, Ci, Cx, Kp, Ki, Kx, useC, useK, hM, hC,
                 hK):  # pragma: no cover - compiled
    """With ``products``, out[:nb] = M·hM + C·hC (+ K·hK) (else the caller put them there);
    then r_A = wload·P + out (the bridge rows), c = L⁻¹ Pr r_A, y_A = (A_b⁻¹ r_A)_U into yA."""
    if products:
        _history_products(Mp, Mi, Mx, hM, Cp, Ci, Cx, hC, Kp, Ki, Kx, hK, useC, useK, out[:nb])
    for i in range(nb):
        rA[i] = P[i] * wload + out[i]
    if not _finite(rA):
        return NON_FINITE
    _forward_full(Lp, Li, Lx, pr, rA, c)
    y = _back_partial(Up, Ui, Ux, diag, pc, c, rows, U2, z)
    for i in range(y.shape[0]):
        yA[i] = y[i]
    return OK


# Long on purpose (≈80 lines): the body of one thread of :func:`_two_tasks`' prange. A prange
# iteration cannot hand arrays back (what it assigns is private to the iteration), so everything
# the serial remainder needs (U, lc, vals, Lf, Qf, the LU factors, r_B, G_UU r_B and the sizes)
# is copied into the caller's preallocated ``ws_*`` workspaces here, and a failure comes back as
# a status (NON_FINITE, a zero pivot) for the serial step to take, not as an exception raised
# inside the thread.
@njit(cache=_CACHE, no_cpython_wrapper=True)
def _vehicle_task(coff, dofs_e, N, cc, ccoff, vc, vcoff, mbb, cbb, kbb, cbv, kbv, cvb, kvb, pb,
                  pv, nvoff, Mv, Cv, Kv, mvoff, loc, scratch, meta, sec, cM, cC, cK, skip_k,
                  voff, hK, hC, hM, out, P, wload, nb, ainv, ainv_off, nv, rv_off, where, G, U2,
                  pU, outv, Pv, sbv, ws_U, ws_lc, ws_vals, ws_Lf, ws_Qf, ws_LU, ws_piv, ws_gB,
                  ws_rB, ws_rv, ws_i, sizes, Uf0, mstart0, kc0, have_gu,
                  pre_Gu):  # pragma: no cover - compiled
    """The vehicles' part: ``_fleet_step`` into the zeroed buffers ``outv``/``Pv``, their
    right-hand side r_v, the touched DOFs' load r_B (minus the condensed B A_vv⁻¹ r_v), the
    low-rank system, I + Qf G_UU Lf in LU factors and G_UU r_B, all into the ``ws_*``
    workspaces (their sizes in ``sizes``). (Uf0, mstart0, kc0) are ``_fleet_dofs`` of these
    kinematics; with ``have_gu`` G_UU is already gathered in ``pre_Gu``. Leaves outv, Pv and
    sbv zero. Returns OK, or NON_FINITE / a zero pivot (2) for the caller's serial path."""
    U, vals = _fleet_step_at(Uf0, mstart0, kc0, coff, dofs_e, N, cc, ccoff, vc, vcoff, mbb, cbb,
                             kbb, cbv, kbv, cvb, kvb, pb, pv, nvoff, Mv, Cv, Kv, mvoff, loc,
                             scratch, meta, sec, cM, cC, cK, skip_k, voff, hK, hC, hM, outv, Pv)
    nveh = meta.shape[0]
    nvt = rv_off[nveh]
    rv = ws_rv[:nvt]
    finite = True
    for j in range(nvt):
        e = nb + j
        rv[j] = (P[e] + Pv[e]) * wload + (out[e] + outv[e])
        Pv[e] = 0.0
        outv[e] = 0.0
        if not (rv[j] - rv[j] == 0.0):
            finite = False
    mU = U2.shape[0]
    for a in range(mU):
        d = U2[a]
        sbv[d] = Pv[d] * wload + outv[d]
        Pv[d] = 0.0
        outv[d] = 0.0
        if not (sbv[d] - sbv[d] == 0.0):
            finite = False
    if not (finite and _finite(vals)):
        for a in range(mU):
            sbv[U2[a]] = 0.0
        return NON_FINITE
    k_sz = np.empty(nveh, np.int64)
    nact = _active_vehicles(meta, ws_i[0:nveh], ws_i[nveh: 2 * nveh], k_sz)
    vidx = ws_i[0:nact]
    m_sz = ws_i[nveh: nveh + nact]
    k_sz = k_sz[:nact]
    tD = sec[0]
    tB = sec[1]
    _, lc, Lf, Qf, keff = _lowrank_system(ainv, ainv_off, nv, rv_off, vidx, m_sz, k_sz, U,
                                          vals[:tD], vals[tD: tD + tB],
                                          vals[tD + tB: tD + 2 * tB], vals[tD + 2 * tB:], rv,
                                          sbv, where)
    rB = ws_rB[:mU]
    for a in range(mU):
        rB[a] = sbv[U2[a]]
        sbv[U2[a]] = 0.0
    if have_gu:                  # gathered beside the last step's back substitution
        Gu = pre_Gu[:mU * mU].reshape((mU, mU))
    else:
        Gu = np.empty((mU, mU))
        _gather_G(G, pU, Gu)
    A = _woodbury_matrix(Gu, Lf, Qf, m_sz, keff, lc)
    K = A.shape[0]
    gB = ws_gB[:mU]
    for q in range(mU):
        gB[q] = 0.0
    for a in range(mU):          # G_UU r_B, with Gu[a, q] = G[U_q, U_a]
        ra = rB[a]
        if ra != 0.0:
            for q in range(mU):
                gB[q] += Gu[a, q] * ra
    LU = ws_LU[:K * K].reshape((K, K))
    for r in range(K):
        for q in range(K):
            LU[r, q] = A[r, q]
    if not _lu_factor(LU, ws_piv[:K]):
        return 2
    for r in range(mU):          # Lf (mU, K) and Qf (K, mU) row by row, as their ravel()
        for q in range(K):
            ws_Lf[r * K + q] = Lf[r, q]
            ws_Qf[q * mU + r] = Qf[q, r]
    _put(ws_U, 0, U)
    _put(ws_lc, 0, lc)
    _put(ws_vals, 0, vals)
    _put(ws_i, 2 * nveh, keff)
    sizes[0] = U.shape[0]
    sizes[1] = vals.shape[0]
    sizes[2] = nact
    sizes[3] = K
    return OK


@njit(parallel=True, cache=_CACHE)
def _two_tasks(P, out, wload, nb, rA, Lp, Li, Lx, pr, c, Up, Ui, Ux, diag, pc, rows, U2, z, yA,
               coff, dofs_e, N, cc, ccoff, vc, vcoff, mbb, cbb, kbb, cbv, kbv, cvb, kvb, pb, pv,
               nvoff, Mv, Cv, Kv, mvoff, loc, scratch, meta, sec, cM, cC, cK, skip_k, voff, hK,
               hC, hM, ainv, ainv_off, nv, rv_off, where, G, pU, outv, Pv, sbv, ws_U, ws_lc,
               ws_vals, ws_Lf, ws_Qf, ws_LU, ws_piv, ws_gB, ws_rB, ws_rv, ws_i, sizes, flags,
               products, Mp, Mi, Mx, Cp, Ci, Cx, Kp, Ki, Kx, useC, useK, Uf0, mstart0, kc0,
               have_gu, pre_Gu):  # pragma: no cover - compiled
    """:func:`_bridge_task` and :func:`_vehicle_task` side by side (one thread each)."""
    for t in prange(2):
        if t == 0:
            flags[0] = _bridge_task(P, out, wload, nb, rA, Lp, Li, Lx, pr, c, Up, Ui, Ux, diag,
                                    pc, rows, U2, z, yA, products, Mp, Mi, Mx, Cp, Ci, Cx, Kp,
                                    Ki, Kx, useC, useK, hM, hC, hK)
        else:
            flags[1] = _vehicle_task(coff, dofs_e, N, cc, ccoff, vc, vcoff, mbb, cbb, kbb, cbv,
                                     kbv, cvb, kvb, pb, pv, nvoff, Mv, Cv, Kv, mvoff, loc,
                                     scratch, meta, sec, cM, cC, cK, skip_k, voff, hK, hC, hM,
                                     out, P, wload, nb, ainv, ainv_off, nv, rv_off, where, G,
                                     U2, pU, outv, Pv, sbv, ws_U, ws_lc, ws_vals, ws_Lf, ws_Qf,
                                     ws_LU, ws_piv, ws_gB, ws_rB, ws_rv, ws_i, sizes, Uf0,
                                     mstart0, kc0, have_gu, pre_Gu)


# Long on purpose (≈100 lines): the one compiled call of an overlapped step from Python (one
# call per step instead of about ten is this module's point: on a small bridge the Python glue
# between the calls cost more than the arithmetic, and each call from Python unboxes its
# arguments, ~110 here). So it holds the glue between its two parallel regions (:func:`_two_tasks`
# and :func:`_two_tail`, functions of their own so that ``parallel=True`` applies to them alone
# and not to the serial glue; they hand results back only through the workspaces): the touched
# DOFs, prepared by the last step or found here, the fallback to :func:`_coupled_step`, and the
# serial Woodbury solve between the two regions.
@njit(cache=_CACHE)
def _coupled_step_overlap(coff, dofs_e, N, cc, ccoff, vc, vcoff, mbb, cbb, kbb, cbv, kbv, cvb,
                          kvb, pb, pv, nvoff, Mv, Cv, Kv, mvoff, loc, scratch, meta, sec, cM, cC,
                          cK, skip_k, voff, hK, hC, hM, out, P, wload, nb, ainv, ainv_off, nv,
                          rv_off, where, pos, G, Lp, Li, Lx, pr, Up, Ui, Ux, diag, pc, tree,
                          parent, gptr, gind, mark, tag, stack, z, c, key, nkey, reach, rows,
                          nreach, x, outv, Pv, sbv, rA, yA, ws_U, ws_lc, ws_vals, ws_Lf, ws_Qf,
                          ws_LU, ws_piv, ws_gB, ws_rB, ws_rv, ws_i, sizes, flags, products, Mp,
                          Mi, Mx, Cp, Ci, Cx, Kp, Ki, Kx, useC, useK, t_next, kin, look,
                          pre_ok, pre_n, pre_Uf, pre_mstart, pre_kc, pre_U2, pre_pU,
                          pre_Gu):  # pragma: no cover - compiled
    """:func:`_coupled_step` with the bridge's and the vehicles' parts on two threads.

    With ``products`` the bridge's history products M·hM + C·hC (+ K·hK) are formed here, in
    the bridge's part (:class:`~vbgen.solve.integrators.HistoryProducts`' kernel, CSR arrays
    Mp … Kx); otherwise the caller has put them in out[:nb]. With ``kin`` (the
    :class:`FleetKinematics` arguments; None for none) and ``look`` the next step's contact
    kinematics at ``t_next`` go into the fleet's slot 0 beside the back substitution (nothing reads that slot
    after the vehicles' part): flags[2] = 0 then, else the kinematics' refusal code, or −1 when
    they did not run. With them come that step's touched DOFs, their positions in G and G_UU
    gathered (the ``pre_*`` workspaces, :func:`_prepare_next`); ``pre_ok`` says they belong to
    this step (the caller knows that the fleet's slot 0 still holds those kinematics).

    The touched DOFs U follow from the contact kinematics alone (``_fleet_dofs``), so the
    reach is known before either part starts. Any step off the common path — no vehicle on
    the deck, a DOF outside G, a non-finite load or block, a singular Woodbury matrix — is
    taken by :func:`_coupled_step` from the start (neither part changes ``out`` or ``P``), so
    its statuses and errors are those of the serial step. Returns (status, U, vals) as it does;
    U and vals are views of the workspaces, valid until the next step.
    """
    flags[0] = -1                # stays so unless both parts run (``CoupledStep.overlapped``)
    flags[1] = -1
    flags[2] = -1
    have_gu = pre_ok and pre_n[1] > 0
    if have_gu:                  # prepared beside the last step's back substitution
        Uf0 = pre_Uf[:pre_n[0]]
        mstart0 = pre_mstart
        kc0 = pre_kc
        U2 = pre_U2[:pre_n[1]]
        pU = pre_pU[:pre_n[1]]
        mU = U2.shape[0]
        ok = True
    else:
        Uf0, mstart0, kc0 = _fleet_dofs(coff, dofs_e)
        U2, _ = _first_unique(Uf0, where)
        mU = U2.shape[0]
        ok = mU > 0
        pU = np.empty(mU, np.int64)
        for i in range(mU):
            pU[i] = pos[U2[i]]
            if pU[i] < 0:
                ok = False
    if ok:
        _update_reach(U2, pc, pr, tree, parent, gptr, gind, mark, tag, stack, key, nkey, reach,
                      rows, nreach)
        nr = nreach[0]
        _two_tasks(P, out, wload, nb, rA, Lp, Li, Lx, pr, c, Up, Ui, Ux, diag, pc, rows[:nr],
                   U2, z, yA, coff, dofs_e, N, cc, ccoff, vc, vcoff, mbb, cbb, kbb, cbv, kbv,
                   cvb, kvb, pb, pv, nvoff, Mv, Cv, Kv, mvoff, loc, scratch, meta, sec, cM, cC,
                   cK, skip_k, voff, hK, hC, hM, ainv, ainv_off, nv, rv_off, where, G, pU, outv,
                   Pv, sbv, ws_U, ws_lc, ws_vals, ws_Lf, ws_Qf, ws_LU, ws_piv, ws_gB, ws_rB,
                   ws_rv, ws_i, sizes, flags, products, Mp, Mi, Mx, Cp, Ci, Cx, Kp, Ki, Kx,
                   useC, useK, Uf0, mstart0, kc0, have_gu, pre_Gu)
        ok = flags[0] == OK and flags[1] == OK
    elif products:               # the serial step below expects the products in out[:nb]
        _history_products(Mp, Mi, Mx, hM, Cp, Ci, Cx, hC, Kp, Ki, Kx, hK, useC, useK, out[:nb])
    if not ok:
        return _coupled_step(coff, dofs_e, N, cc, ccoff, vc, vcoff, mbb, cbb, kbb, cbv, kbv, cvb,
                             kvb, pb, pv, nvoff, Mv, Cv, Kv, mvoff, loc, scratch, meta, sec, cM,
                             cC, cK, skip_k, voff, hK, hC, hM, out, P, wload, nb, ainv, ainv_off,
                             nv, rv_off, where, pos, G, Lp, Li, Lx, pr, Up, Ui, Ux, diag, pc,
                             tree, parent, gptr, gind, mark, tag, stack, z, c, key, nkey, reach,
                             rows, nreach, x)
    # the serial remainder: the Woodbury solve, the sparse forward update, the back substitution
    nU, nvals, nact, K = sizes[0], sizes[1], sizes[2], sizes[3]
    nveh = meta.shape[0]
    U = ws_U[:nU]
    vals = ws_vals[:nvals]
    vidx = ws_i[0:nact]
    m_sz = ws_i[nveh: nveh + nact]
    keff = ws_i[2 * nveh: 2 * nveh + nact]
    Lf = ws_Lf[:mU * K].reshape((mU, K))
    Qf = ws_Qf[:K * mU].reshape((K, mU))
    y = np.empty(mU)
    for a in range(mU):
        y[a] = yA[a] + ws_gB[a]
    b = _woodbury_rhs(Qf, y, m_sz, keff, ws_lc[:nU])
    wk = _lu_solve(ws_LU[:K * K].reshape((K, K)), ws_piv[:K], b)
    w = _lf_times(Lf, wk)
    for a in range(mU):
        w[a] -= ws_rB[a]
    if have_gu:                  # pre_U2 is rewritten for the next step beside the tail
        U2 = U2.copy()
    _two_tail(Lp, Li, Lx, pr, c, reach[:nreach[0]], U2, w, z, Up, Ui, Ux, diag, pc, x, nb, ainv,
              ainv_off, nv, rv_off, vidx, m_sz, U, vals[sec[0] + sec[1]: sec[0] + 2 * sec[1]],
              ws_rv, t_next, kin, look, flags, coff, dofs_e, where, pos, G, pre_n, pre_Uf,
              pre_mstart, pre_kc, pre_U2, pre_pU, pre_Gu)
    return OK, U, vals


@njit(cache=_CACHE, no_cpython_wrapper=True)
def _lookahead(t_next, kin, look):  # pragma: no cover - compiled
    """The fleet's kinematics at t_next into slot 0 (:func:`_fleet_kinematics`), or −1 when
    ``kin`` is None (numba prunes the call for a None argument) or ``look`` is False (the last
    step: a flag, not a None ``kin``, so that step needs no second compilation)."""
    if kin is None:
        return -1
    if not look:
        return -1
    return _fleet_kinematics(t_next, 0, *kin)


@njit(cache=_CACHE, no_cpython_wrapper=True)
def _prepare_next(t_next, kin, look, coff, dofs_e, where, pos, G, pre_n, pre_Uf, pre_mstart,
                  pre_kc, pre_U2, pre_pU, pre_Gu):  # pragma: no cover - compiled
    """The next step's kinematics (:func:`_lookahead`) and what follows from them alone: its
    touched DOFs (``_fleet_dofs``, ``_first_unique``), their positions in G and G_UU gathered,
    into the ``pre_*`` workspaces; pre_n = (their counts), with pre_n[1] ≤ 0 when there is
    nothing to prepare (no vehicle on the deck, a DOF outside G). Returns the kinematics'
    status."""
    pre_n[1] = -1
    st = _lookahead(t_next, kin, look)
    if st != 0:
        return st
    Uf, mstart, kc = _fleet_dofs(coff, dofs_e)
    U2, _ = _first_unique(Uf, where)
    mU = U2.shape[0]
    if mU == 0:
        return st
    for i in range(mU):
        if pos[U2[i]] < 0:
            return st
        pre_pU[i] = pos[U2[i]]
        pre_U2[i] = U2[i]
    _put(pre_Uf, 0, Uf)
    _put(pre_mstart, 0, mstart)
    _put(pre_kc, 0, kc)
    _gather_G(G, pre_pU[:mU], pre_Gu[:mU * mU].reshape((mU, mU)))
    pre_n[0] = Uf.shape[0]
    pre_n[1] = mU
    return st


@njit(parallel=True, cache=_CACHE)
def _two_tail(Lp, Li, Lx, pr, c, cols, U2, w, z, Up, Ui, Ux, diag, pc, x, nb, ainv, ainv_off, nv,
              rv_off, vidx, m_sz, U, Cs, rv, t_next, kin, look, flags, coff, dofs_e, where, pos,
              G, pre_n, pre_Uf, pre_mstart, pre_kc, pre_U2, pre_pU,
              pre_Gu):  # pragma: no cover - compiled
    """The overlapped step's remainder — c ← c − L⁻¹ Pr E_U w over the reach, x_b by the whole
    back substitution, the vehicles' back substitution — beside the next step's kinematics and
    what follows from them alone (:func:`_prepare_next`)."""
    for t in prange(2):
        if t == 0:
            _forward_sparse(Lp, Li, Lx, pr, c, cols, U2, w, z)
            xb = x[:nb]
            _back_full(Up, Ui, Ux, diag, pc, c, xb)
            _put(x, nb, _vehicle_back(ainv, ainv_off, nv, rv_off, vidx, m_sz, U, Cs, rv, xb))
        else:
            flags[2] = _prepare_next(t_next, kin, look, coff, dofs_e, where, pos, G, pre_n,
                                     pre_Uf, pre_mstart, pre_kc, pre_U2, pre_pU, pre_Gu)


@njit(cache=_CACHE, no_cpython_wrapper=True)
def _update_reach(U, pc, pr, tree, parent, gptr, gind, mark, tag, stack, key, nkey, reach, rows,
                  nreach):  # pragma: no cover - compiled
    """The reach of the touched DOFs U (ascending in ``reach``, descending in ``rows``, its
    size in ``nreach``), searched again only when U differs from the last step's (``key``):
    the contacts stay on the same elements for several steps."""
    mU = U.shape[0]
    same = nkey[0] == mU
    if same:
        for i in range(mU):
            if key[i] != U[i]:
                same = False
                break
    if same:
        return
    seeds = np.empty(2 * mU, np.int64)
    for i in range(mU):
        seeds[i] = pc[U[i]]
        seeds[mU + i] = pr[U[i]]
    if tree:
        r = _tree_reach(parent, seeds, mark, tag)
    else:
        r = _reach(gptr, gind, seeds, mark, tag, stack)
    nr = r.shape[0]
    for i in range(nr):
        reach[i] = r[i]
        rows[nr - 1 - i] = r[i]
    nreach[0] = nr
    for i in range(mU):
        key[i] = U[i]
    nkey[0] = mU


@njit(cache=_CACHE)
def _fleet_kinematics(t, k, start, direction, tb, acc, ub, db, lo, ao, sgncx, coff, s, uv, av, e,
                      track, sgn, approach, blen, lo_e, hi_e, width, gy, first, st, ln, shift,
                      A, D, cols, smooth, table, h, length, dofs, dofs_e, N, dN, d2N, r, dr,
                      d2r):  # pragma: no cover - compiled
    """The fleet's contact kinematics at t into slot k, as ``Fleet._batched`` does them:
    positions and speeds, the lane's shape values, the roughness, the signed copy into the
    slot. Returns 0, or 1 for a contact the lane refuses (off the deck, non-finite s), 2 for a
    position outside the roughness profile: the caller then takes the Python path, which
    raises the error with its context."""
    nct = e.shape[0]
    a = k * nct
    b = a + nct
    sk = s[a:b]
    _fleet_positions(t, start, direction, tb, acc, ub, db, lo, ao, sgncx, coff, sk, uv[k],
                     av[k])
    dofs_in, N_in, dN_in, d2N_in, bad = _shape_kernel(sk, e, approach, blen, lo_e, hi_e, width,
                                                      gy, first, st, ln, shift, A, D, cols)
    if bad >= 0:
        return 1
    if smooth:
        for i in range(nct):
            if not (sk[i] >= 0.0 and sk[i] <= length):
                return 2
        r_in = np.zeros(nct)
        dr_in = np.zeros(nct)
        d2r_in = np.zeros(nct)
    else:
        r_in, dr_in, d2r_in, bad = _hermite5_eval(table, h, length, sk, track)
        if bad >= 0:
            return 2
    _fleet_fill(sgn, dofs_in, N_in, dN_in, d2N_in, r_in, dr_in, d2r_in, dofs[a:b], dofs_e[a:b],
                N[a:b], dN[a:b], d2N[a:b], r[a:b], dr[a:b], d2r[a:b])
    return 0


class FleetKinematics:
    """A fleet's contact kinematics in one compiled call per time (:func:`_fleet_kinematics`),
    for a vbgen :class:`~vbgen.road.lanes.Lane` and
    :class:`~vbgen.road.roughness.RoughnessProfile`; see :meth:`usable`."""

    def __init__(self, fleet):
        f = self.fleet = fleet
        lane, rough = f.vehicles[0].lane, f.vehicles[0].roughness
        # a smooth road has no table; any (2, n, 3) array types the unused branch
        table = (np.zeros((2, 2, 3)) if rough.smooth
                 else np.ascontiguousarray(rough.table, dtype=float))
        self._head = (f.start, f.direction, f.tb, f.acc, f.ub, f.db, f.lo, f.ao, f.sgncx, f.coff,
                      f.s, f.uv, f.av, f.e1, f.track1, f.sgn1, float(lane.approach),
                      float(lane.bridge_length), float(lane._lo), float(lane._hi),
                      int(lane.width), lane.girder_y, lane._first, lane._st, lane._len,
                      lane._shift, lane._A, lane._D, lane._cols, bool(rough.smooth), table,
                      float(rough.h), float(rough.length)) + tuple(f.whole)

    @staticmethod
    def usable(fleet) -> bool:
        """True when the fleet's lane and roughness are vbgen's own classes (whose compiled
        kernels this calls); anything else (test doubles, a user's own) takes the Python path."""
        from vbgen.road.lanes import Lane
        from vbgen.road.roughness import RoughnessProfile
        v = fleet.vehicles[0]
        return type(v.lane) is Lane and type(v.roughness) is RoughnessProfile

    def __call__(self, t: float, k: int) -> int:
        """Kinematics at t into slot k; 0 on success (else see :func:`_fleet_kinematics`)."""
        return _fleet_kinematics(t, k, *self._head)


#: The overlapped step is used when the bridge's factors have at least this many non-zeros:
#: below it the bridge's part of a step is too short for a second thread to pay (starting the
#: two tasks costs a few microseconds, and on the 60- and 119-DOF verification beams the step
#: measured slower with it).
OVERLAP_MIN_NNZ = 50_000

#: False keeps every coupled step on one thread: ``vbgen sweep`` sets it on its Dask workers,
#: where the cluster already runs one scenario per core.
OVERLAP_ALLOWED = True


def _overlap_default(lu) -> bool:
    """Whether :class:`CoupledStep` overlaps by default: allowed (:data:`OVERLAP_ALLOWED`), a
    bridge whose factors have at least :data:`OVERLAP_MIN_NNZ` non-zeros, and numba allowed
    two threads (read from its configuration, which starts no thread)."""
    return (OVERLAP_ALLOWED and lu.nnz >= OVERLAP_MIN_NNZ
            and numba.config.NUMBA_NUM_THREADS >= 2)


class CoupledStep:
    """Binds a fleet (every vehicle of the system, in order) and a :class:`FastSolver` in
    "partial" mode to :func:`_coupled_step_overlap` or the serial :func:`_coupled_step`;
    :meth:`__call__` runs one step's coupled-only work. Built by ``coupling.run`` after the
    solver's set-up; see :meth:`usable`.

    ``overlap``: None (default) decides by :func:`_overlap_default`; True or False forces the
    choice. ``products``: the run's :class:`~vbgen.solve.integrators.HistoryProducts`,
    formed in the overlapped step's bridge part (``forms_products``)."""

    def __init__(self, fleet, solver, size: int, loc: np.ndarray, overlap: bool | None = None,
                 products=None):
        f, s = fleet, solver
        lu = s.factor
        n = lu.n
        self.fleet, self.solver, self.n = f, s, n
        # the step that may correct by GMRES (its own kernel: runs that never take GMRES do
        # not compile it): forced, or by the solver's choice for a fleet of many contacts
        self.krylov_step = (s.correction == "iterative"
                            or (s.correction == "auto" and int(f.coff[-1]) >= MIN_CONTACTS))
        if overlap is None:      # the overlapped step keeps the direct correction
            overlap = _overlap_default(lu) and not self.krylov_step
        self.overlap = bool(overlap)
        self.overlapped = 0      # steps whose two parts ran side by side
        # two tasks: more threads would only wait at the barrier (read once: the call that
        # reads it starts numba's threads, and costs ~10 µs)
        self._threads = numba.get_num_threads() if self.overlap else 1
        self._kin = fleet.kinematics._head if fleet.kinematics is not None else None
        self.x = np.zeros(size)
        self.out = np.zeros(size)       # the step's M·hM + C·hC (+ K·hK) and load, reused
        self.P = np.zeros(size)
        self._c = np.empty(n)
        self._key = np.empty(n, np.int64)
        self._nkey = np.full(1, -1, np.int64)
        self._reach = np.empty(n, np.int64)
        self._rows = np.empty(n, np.int64)
        self._nreach = np.zeros(1, np.int64)
        # steps corrected by GMRES, its products, its solves that did not converge
        self.krylov = np.zeros(3, np.int64)
        self._head = (f.coff, f.dofs_e0, f.N0, f.cc, f.ccoff, f.vc, f.vcoff, f.mbb, f.cbb,
                      f.kbb, f.cbv, f.kbv, f.cvb, f.kvb, f.pb, f.pv, f.nvoff, f.Mv, f.Cv, f.Kv,
                      f.mvoff, loc, f.scratch, f.meta, f.sec)
        self._factor_args = (lu._L[0], lu._L[1], lu._L[2], lu.perm_r, lu._U[0], lu._U[1],
                             lu._U[2], lu._diag, lu.perm_c, bool(lu._tree), lu._parent,
                             lu._graph[0], lu._graph[1], lu._mark, lu._tag, lu._stack, lu._z,
                             self._c, self._key, self._nkey, self._reach, self._rows,
                             self._nreach, self.x)
        self._krylov_args = (_CORRECTIONS[s.correction], self.krylov, np.zeros(n),
                             int(s.krylov_max_products))
        # workspaces of the overlapped step, at their largest: every contact slot a distinct
        # DOF (m_i ≤ w·nc_i) and every contact of full rank (k_i ≤ nc_i)
        nc = np.diff(f.coff)
        nvs = np.asarray(f.nvs, np.int64)
        m_cap = f.w * nc
        cap_u, cap_k = int(m_cap.sum()), int(nc.sum())
        cap_vals = int((m_cap * m_cap + 2 * m_cap * nvs + m_cap * nc).sum())
        nveh = len(nc)
        self._work = (np.zeros(size), np.zeros(size), np.zeros(size), np.empty(n),
                      np.empty(cap_u), np.empty(cap_u, np.int64), np.empty(cap_u, np.int64),
                      np.empty(cap_vals), np.empty(cap_u * cap_k), np.empty(cap_k * cap_u),
                      np.empty(cap_k * cap_k), np.empty(cap_k, np.int64), np.empty(cap_u),
                      np.empty(cap_u), np.empty(int(nvs.sum())), np.empty(3 * nveh, np.int64),
                      np.zeros(4, np.int64), np.full(3, -1, np.int64))
        # the next step's touched DOFs and G_UU, prepared beside the back substitution
        self._pre = (np.zeros(2, np.int64), np.empty(cap_u, np.int64),
                     np.empty(nveh + 1, np.int64), np.empty(nveh, np.int64),
                     np.empty(cap_u, np.int64), np.empty(cap_u, np.int64),
                     np.empty(cap_u * cap_u))
        self._pre_t = None       # the evaluation time they were prepared for
        self.prepared = 0        # steps that found them prepared
        # the bridge's history products (a HistoryProducts) formed in the bridge's part of the
        # overlapped step; without them the caller forms them (``forms_products``)
        self.forms_products = self.overlap and products is not None
        if self.forms_products:
            (Mp, Mi, Mx), (Cp, Ci, Cx), (Kp, Ki, Kx) = products._mats
            self._products = (True, Mp, Mi, Mx, Cp, Ci, Cx, Kp, Ki, Kx, *products._use)
        else:
            z32, z = np.zeros(1, np.uint32), np.zeros(0)
            self._products = (False, z32, z32[:0], z, z32, z32[:0], z, z32, z32[:0], z, False,
                              False)

    @staticmethod
    def usable(solver, fleets, nveh: int) -> bool:
        """True for the fast solver in "partial" mode with one fleet of every vehicle."""
        return (isinstance(solver, FastSolver) and solver.mode == "partial"
                and len(fleets) == 1 and fleets[0].index == list(range(nveh)))

    def __call__(self, coefficients, skip_k, hK, hC, hM, out, P, wload, t_next=None,
                 t_eval=None):
        """The coupled-only work of one step at ``t_eval`` (blocks at the fleet's slot 0,
        already stamped; out[:nb] holding the bridge's history products unless
        ``forms_products``). With ``t_next`` (the next step's evaluation time) an overlapped
        step also computes the fleet's kinematics there (:meth:`Fleet.evaluate` then finds
        them in slot 0) and what follows from them alone.
        Returns (status, U, vals); with OK, ``self.x`` holds the solution."""
        s = self.solver
        cM, cC, cK = coefficients
        args = (*self._head, cM, cC, cK, skip_k, self.fleet.voff, hK, hC, hM, out, P, wload,
                self.n, s._ainv_flat, s._ainv_off, s._nv, s._rv_off, s._scratch, s.pos, s.G,
                *self._factor_args)
        if self.overlap:
            threads = self._threads
            if threads > 2:
                numba.set_num_threads(2)
            kin, look = self._kin, t_next is not None
            # what the last step prepared holds while slot 0 still has its kinematics
            pre_ok = (self._pre_t is not None and t_eval == self._pre_t
                      and self.fleet.tag[0] == t_eval)
            self.prepared += pre_ok
            try:
                st, U, vals = _coupled_step_overlap(*args, *self._work, *self._products,
                                                    0.0 if t_next is None else float(t_next), kin,
                                                    look, pre_ok, *self._pre)
            finally:
                if threads > 2:
                    numba.set_num_threads(threads)
            flags = self._work[-1]
            if flags[0] == OK and flags[1] == OK:
                self.overlapped += 1
            self._pre_t = None
            if flags[2] == 0:
                self.fleet.tag[0] = t_next
                self._pre_t = t_next
        elif self.krylov_step:
            st, U, vals = _coupled_step_krylov(*args, *self._krylov_args)
        else:
            st, U, vals = _coupled_step(*args)
        self.fleet.vals = vals
        if st == OK:
            s.timers.steps += 1
        return st, U, vals
