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

What is called from Python instead, and why: the generated ``stamp_many`` kernels (a cached
kernel here must not call a generated module's kernel: STYLE.md's cache trap), the integrator's
history and update and the bridge products M·hM + C·hC (the work a bridge-alone step does too,
left identical to it), and the rare cases: a DOF outside the precomputed G (it is extended, then the step takes
the packed path), and a non-finite load or block (the run stops).

The kernels called here live in other files, so this module records their sources' digest
(:mod:`vbgen.runtime.jitdeps`): with a stale digest it compiles without numba's cache.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from vbgen.runtime import jitdeps
from vbgen.runtime.fleet import _finite, _fleet_fill, _fleet_positions, _fleet_step
from vbgen.runtime.lanes import _shape_kernel
from vbgen.runtime.roughness import _hermite5_eval
from vbgen.runtime.solvers import FastSolver, _lowrank_system, _vehicle_back, _woodbury_lowrank
from vbgen.runtime.sparse_lu import (_back_full, _back_partial, _forward_full, _forward_sparse,
                                     _reach, _tree_reach)

__all__ = ["CoupledStep", "FleetKinematics", "OK", "NON_FINITE", "EXTEND"]

#: sha256 of the sources of the modules whose kernels are called here (jitdeps.CALLERS);
#: refresh with ``python -m vbgen.runtime.jitdeps --write``.
DEPENDENCIES_SHA256 = "7ff65a5d40293cb620258b674f26a4c708e2f4bb5d8aa5f48c673749d65a1cba"

_CACHE = jitdeps.cache_allowed(__name__, DEPENDENCIES_SHA256)

#: Status codes of :func:`_coupled_step`.
OK, NON_FINITE, EXTEND = 0, 1, 2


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
    nact = 0
    for i in range(nveh):
        if meta[i, 0] > 0:
            nact += 1
    vidx = np.empty(nact, np.int64)
    m_sz = np.empty(nact, np.int64)
    k_sz = np.empty(nact, np.int64)
    a = 0
    for i in range(nveh):
        if meta[i, 0] > 0:
            vidx[a] = i
            m_sz[a] = meta[i, 0]
            k_sz[a] = meta[i, 1]
            a += 1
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
        x[nb:] = _vehicle_back(ainv, ainv_off, nv, rv_off, vidx, m_sz, U, Cs, rv, xb)
        return OK, U, vals
    U2, lc, Lf, Qf, keff = _lowrank_system(ainv, ainv_off, nv, rv_off, vidx, m_sz, k_sz, U,
                                           Ds, Bs, Cs, Ls, rv, rhs, where)
    mU = U2.shape[0]
    pU = np.empty(mU, np.int64)
    for i in range(mU):
        pU[i] = pos[U2[i]]
    _forward_full(Lp, Li, Lx, pr, rhs, c)
    same = nkey[0] == mU
    if same:
        for i in range(mU):
            if key[i] != U2[i]:
                same = False
                break
    if not same:                 # the contacts moved to other elements: a new reach
        seeds = np.empty(2 * mU, np.int64)
        for i in range(mU):
            seeds[i] = pc[U2[i]]
            seeds[mU + i] = pr[U2[i]]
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
            key[i] = U2[i]
        nkey[0] = mU
    nr = nreach[0]
    cols = reach[:nr]
    yU = _back_partial(Up, Ui, Ux, diag, pc, c, rows[:nr], U2, z)
    w = _woodbury_lowrank(G, pU, Lf, Qf, yU, m_sz, keff, lc)
    _forward_sparse(Lp, Li, Lx, pr, c, cols, U2, w, z)
    _back_full(Up, Ui, Ux, diag, pc, c, xb)
    x[nb:] = _vehicle_back(ainv, ainv_off, nv, rv_off, vidx, m_sz, U, Cs, rv, xb)
    return OK, U, vals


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
    for a vbgen :class:`~vbgen.runtime.lanes.Lane` and
    :class:`~vbgen.runtime.roughness.RoughnessProfile`; see :meth:`usable`."""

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
        from vbgen.runtime.lanes import Lane
        from vbgen.runtime.roughness import RoughnessProfile
        v = fleet.vehicles[0]
        return type(v.lane) is Lane and type(v.roughness) is RoughnessProfile

    def __call__(self, t: float, k: int) -> int:
        """Kinematics at t into slot k; 0 on success (else see :func:`_fleet_kinematics`)."""
        return _fleet_kinematics(t, k, *self._head)


class CoupledStep:
    """Binds a fleet (every vehicle of the system, in order) and a :class:`FastSolver` in
    "partial" mode to :func:`_coupled_step`; :meth:`__call__` runs one step's coupled-only
    work. Built by ``coupling.run`` after the solver's set-up; see :meth:`usable`."""

    def __init__(self, fleet, solver, size: int, loc: np.ndarray):
        f, s = fleet, solver
        lu = s.factor
        n = lu.n
        self.fleet, self.solver, self.n = f, s, n
        self.x = np.zeros(size)
        self.out = np.zeros(size)       # the step's M·hM + C·hC (+ K·hK) and load, reused
        self.P = np.zeros(size)
        self._c = np.empty(n)
        self._key = np.empty(n, np.int64)
        self._nkey = np.full(1, -1, np.int64)
        self._reach = np.empty(n, np.int64)
        self._rows = np.empty(n, np.int64)
        self._nreach = np.zeros(1, np.int64)
        self._head = (f.coff, f.dofs_e0, f.N0, f.cc, f.ccoff, f.vc, f.vcoff, f.mbb, f.cbb,
                      f.kbb, f.cbv, f.kbv, f.cvb, f.kvb, f.pb, f.pv, f.nvoff, f.Mv, f.Cv, f.Kv,
                      f.mvoff, loc, f.scratch, f.meta, f.sec)
        self._factor_args = (lu._L[0], lu._L[1], lu._L[2], lu.perm_r, lu._U[0], lu._U[1],
                             lu._U[2], lu._diag, lu.perm_c, bool(lu._tree), lu._parent,
                             lu._graph[0], lu._graph[1], lu._mark, lu._tag, lu._stack, lu._z,
                             self._c, self._key, self._nkey, self._reach, self._rows,
                             self._nreach, self.x)

    @staticmethod
    def usable(solver, fleets, nveh: int) -> bool:
        """True for the fast solver in "partial" mode with one fleet of every vehicle."""
        return (isinstance(solver, FastSolver) and solver.mode == "partial"
                and len(fleets) == 1 and fleets[0].index == list(range(nveh)))

    def __call__(self, coefficients, skip_k, hK, hC, hM, out, P, wload):
        """The coupled-only work of one step (blocks at the fleet's slot 0, already stamped).
        Returns (status, U, vals); with OK, ``self.x`` holds the solution."""
        s = self.solver
        cM, cC, cK = coefficients
        st, U, vals = _coupled_step(*self._head, cM, cC, cK, skip_k, self.fleet.voff, hK, hC,
                                    hM, out, P, wload, self.n, s._ainv_flat, s._ainv_off, s._nv,
                                    s._rv_off, s._scratch, s.pos, s.G, *self._factor_args)
        self.fleet.vals = vals
        if st == OK:
            s.timers.steps += 1
        return st, U, vals
