"""Fleets: the vehicles of one lane and one roughness profile, evaluated together each step.

The per-step fast path of ``coupling.run``. A step pays mostly per-call overhead on small
arrays (a numpy operation or a compiled call costs microseconds whatever its size, and a
compiled function returning an array pays about 1 µs to box it). So a :class:`Fleet` keeps
flat, preallocated buffers for all its vehicles and does each stage in one compiled call:
positions and speeds, then the contact kinematics (one compiled call per time for vbgen's own
lane and roughness, :class:`vbgen.coupled.fused.FleetKinematics`; else one lane-shape and one
roughness call and a signed copy), then, after one generated ``stamp_many`` per vehicle module
(called from Python: a cached caller would keep an old generated kernel, docs/architecture.md),
the local blocks, the solver's effective
blocks and the vehicles' part of the right-hand side of every vehicle at once; at t_{n+1} the
contact forces of every vehicle at once. The arithmetic is the one of ``Vehicle.step_blocks``,
``CoupledSystem.load/apply/solver_blocks`` and ``Vehicle.contact_forces`` in
:mod:`vbgen.coupled.coupling` (same operations in the same order;
tests/coupled/test_loop_overhead.py compares them).

The contact kinematics kernel (eqs. 25–28) lives here with the force kernels of both paths, so
that no cached kernel calls a kernel of another file.
"""

from __future__ import annotations

import time

import numpy as np
from numba import njit

from ..solve.solvers import CouplingBlock, PackedBlocks
from . import matrix_stamp

__all__ = ["Fleet"]


# no_cpython_wrapper: a kernel only other kernels call (docs/architecture.md, "Kernels
# only kernels call"); calling it from Python would crash, tests/test_kernel_only.py.
@njit(cache=True, no_cpython_wrapper=True)
def _contact_kinematics(dofs, N, dN, d2N, r, dr, d2r, u, a, xu, xv, xa, c0, nc):  # pragma: no cover
    """Z, Ż, Z̈ of contacts c0 … c0+nc−1 (eqs. 25–28): the bridge displacement, velocity and
    acceleration at the contact through N, N′, N″ at speed u and acceleration a, plus the
    road profile r, r′u, r′a + r″u²."""
    w = dofs.shape[1]
    Z = np.empty(nc)
    Zd = np.empty(nc)
    Zdd = np.empty(nc)
    for ii in range(nc):
        c = c0 + ii
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        for kk in range(w):
            dk = dofs[c, kk]
            if dk >= 0:
                gu, gv, ga = xu[dk], xv[dk], xa[dk]
                s0 += N[c, kk] * gu
                s1 += N[c, kk] * gv + u * dN[c, kk] * gu
                s2 += (N[c, kk] * ga + 2 * u * dN[c, kk] * gv
                       + (u * u * d2N[c, kk] + a * dN[c, kk]) * gu)
        Z[ii] = s0 + r[c]
        Zd[ii] = s1 + u * dr[c]
        Zdd[ii] = s2 + a * dr[c] + u * u * d2r[c]
    return Z, Zd, Zdd


@njit(cache=True)
def _contact_forces(dofs, N, dN, d2N, r, dr, d2r, u, a, ub, vb, ab, q, qd, Fst, Kvc, Cvc, Kcc,
                    Ccc, Mc):  # pragma: no cover - compiled
    """F = Fst + Kvcᵀq + Cvcᵀq̇ + Kcc·Zc + Ccc·Żc + Mc·Z̈c (see Vehicle.contact_forces)."""
    nc = dofs.shape[0]
    Z, Zd, Zdd = _contact_kinematics(dofs, N, dN, d2N, r, dr, d2r, u, a, ub, vb, ab, 0, nc)
    nv = q.shape[0]
    F = np.empty(nc)
    for j in range(nc):
        acc = Fst[j]
        for k in range(nv):
            acc += Kvc[k, j] * q[k] + Cvc[k, j] * qd[k]
        for i in range(nc):
            acc += Kcc[j, i] * Z[i] + Ccc[j, i] * Zd[i]
        F[j] = acc + Mc[j] * Zdd[j]
    return F



@njit(cache=True)
def _fleet_positions(t, start, direction, tb, acc, ub, db, lo, ao, sgncx, coff, s, uv, av
                     ):  # pragma: no cover - compiled
    """SpeedLaw.at and Vehicle._positions of every vehicle at t: contact positions ``s`` (in
    place), speeds ``uv`` and accelerations ``av``. Speed law i: breaks tb[lo[i]:lo[i+1]]
    (with u, d at them in ub, db), accelerations acc[ao[i]:ao[i+1]]."""
    for i in range(start.shape[0]):
        b0 = lo[i]
        cnt = 0
        for j in range(lo[i + 1] - b0):     # searchsorted(t_breaks, t, side="right")
            if tb[b0 + j] <= t:
                cnt += 1
            else:
                break
        k = cnt - 1 if cnt > 0 else 0
        tau = t - tb[b0 + k]
        a = acc[ao[i] + k] if k < ao[i + 1] - ao[i] else 0.0
        u0 = ub[b0 + k]
        d0 = db[b0 + k]
        d = d0 + u0 * tau + 0.5 * a * tau * tau
        uv[i] = u0 + a * tau
        av[i] = a
        s0 = start[i] + direction[i] * d
        for c in range(coff[i], coff[i + 1]):
            s[c] = s0 + sgncx[c]


@njit(cache=True)
def _fleet_fill(sgn, dofs_in, N_in, dN_in, d2N_in, r_in, dr_in, d2r_in, dofs, dofs_e, N, dN,
                d2N, r, dr, d2r):  # pragma: no cover - compiled
    """Copy lane-shape and roughness values into the fleet's buffers with the travel sign
    ``sgn`` (per contact) on the first derivatives; ``dofs_e`` drops the slots whose shape
    values are all zero (as Vehicle.step_blocks does)."""
    n, w = dofs.shape
    for i in range(n):
        g = sgn[i]
        for a in range(w):
            d = dofs_in[i, a]
            x = N_in[i, a]
            y = dN_in[i, a] * g
            z = d2N_in[i, a]
            dofs[i, a] = d
            N[i, a] = x
            dN[i, a] = y
            d2N[i, a] = z
            dofs_e[i, a] = d if (d >= 0 and (x != 0.0 or y != 0.0 or z != 0.0)) else -1
        r[i] = r_in[i]
        dr[i] = dr_in[i] * g
        d2r[i] = d2r_in[i]


#: Shell sort's gaps (Ciura's), largest first: a vehicle's touched DOFs are a few hundred at most.
_GAPS = np.array([701, 301, 132, 57, 23, 10, 4, 1], np.int64)


@njit(cache=True)
def _sorted_copy(a):  # pragma: no cover - compiled
    """np.sort(a) for a short 1-D array, by Shell sort: numba compiles np.sort for about 2 s
    per process, this in a fraction of that, and for a few hundred entries it is as fast."""
    out = a.copy()
    n = out.shape[0]
    for g in _GAPS:
        for i in range(g, n):
            v = out[i]
            j = i
            while j >= g and out[j - g] > v:
                out[j] = out[j - g]
                j -= g
            out[j] = v
    return out


@njit(cache=True)
def _join_part(k, cidx, vidx, p_dofs, p_dofs_e, p_shapes, p_profile, p_s, p_speeds, dofs,
               dofs_e, shapes, profile, s, speeds):  # pragma: no cover - compiled
    """Slot k of a part (the fleet of one lane) into slot k of the fleet over several lanes:
    its contacts to rows ``cidx`` and its vehicles to ``vidx`` of this fleet (the buffers of
    ``Fleet._init_contact_buffers``: rows [0, n) slot 0, [n, 2n) slot 1). The fleet's shape
    width is the widest of its lanes': a narrower lane's slots fill the first columns and the
    rest are empty slots (DOF −1, shape values 0), which every kernel skips."""
    pn = p_s.shape[0] // 2
    n = s.shape[0] // 2
    w = dofs.shape[1]
    pw = p_dofs.shape[1]
    for a in range(cidx.shape[0]):
        src = k * pn + a
        dst = k * n + cidx[a]
        for j in range(pw):
            dofs[dst, j] = p_dofs[src, j]
            dofs_e[dst, j] = p_dofs_e[src, j]
            for q in range(3):
                shapes[q, dst, j] = p_shapes[q, src, j]
        for j in range(pw, w):
            dofs[dst, j] = -1
            dofs_e[dst, j] = -1
            for q in range(3):
                shapes[q, dst, j] = 0.0
        for q in range(3):
            profile[q, dst] = p_profile[q, src]
        s[dst] = p_s[src]
    for a in range(vidx.shape[0]):
        speeds[0, k, vidx[a]] = p_speeds[0, k, a]
        speeds[1, k, vidx[a]] = p_speeds[1, k, a]


@njit(cache=True)
def _fleet_dofs(coff, dofs_e):  # pragma: no cover - compiled
    """Every vehicle's touched bridge DOFs, sorted and unique per vehicle, concatenated in
    vehicle order: (U, mstart, kc) with vehicle i's DOFs at U[mstart[i]:mstart[i+1]] and kc[i]
    its contacts that touch the deck (a function of the contact kinematics alone)."""
    nveh = coff.shape[0] - 1
    nct, w = dofs_e.shape
    ubuf = np.empty(nct * w, np.int64)
    mstart = np.zeros(nveh + 1, np.int64)
    kc = np.zeros(nveh, np.int64)
    for i in range(nveh):
        base = mstart[i]
        n = 0
        k = 0
        for c in range(coff[i], coff[i + 1]):
            touched = False
            for a in range(w):
                d = dofs_e[c, a]
                if d >= 0:
                    ubuf[base + n] = d
                    n += 1
                    touched = True
            if touched:
                k += 1
        seg = _sorted_copy(ubuf[base: base + n])
        m = 0
        for q in range(n):
            if q == 0 or seg[q] != seg[q - 1]:
                ubuf[base + m] = seg[q]
                m += 1
        kc[i] = k
        mstart[i + 1] = base + m
    return ubuf[: mstart[nveh]].copy(), mstart, kc


@njit(cache=True)
def _fleet_step(coff, dofs_e, N, cc, ccoff, vc, vcoff, mbb, cbb, kbb, cbv, kbv, cvb, kvb, pb,
                pv, nvoff, Mv, Cv, Kv, mvoff, loc, scratch, meta, sec, cM, cC, cK, skip_k, voff,
                hK, hC, hM, out, P):  # pragma: no cover - compiled
    """Every vehicle's blocks after its stamp (:func:`_fleet_step_at` on the touched DOFs of
    :func:`_fleet_dofs`)."""
    U, mstart, kc = _fleet_dofs(coff, dofs_e)
    return _fleet_step_at(U, mstart, kc, coff, dofs_e, N, cc, ccoff, vc, vcoff, mbb, cbb, kbb,
                          cbv, kbv, cvb, kvb, pb, pv, nvoff, Mv, Cv, Kv, mvoff, loc, scratch,
                          meta, sec, cM, cC, cK, skip_k, voff, hK, hC, hM, out, P)


# Long on purpose (≈170 lines): every vehicle's blocks in one compiled call per step (through
# :func:`_fleet_step` on the reference path, inside the compiled step on the fast path; a
# compiled call from Python pays microseconds of unboxing for its ~35 arguments, more than the
# arithmetic on these small blocks, so the stages are not entry points of their own). Its three
# stages per vehicle (stamp outputs scattered into the local blocks, the solver's effective
# blocks, the right-hand-side terms) share that vehicle's state: the local blocks as views of
# one scratch buffer, the used-slot lists, ``loc`` (reset to −1 after each vehicle) and the
# cursors into ``vals`` that run across vehicles; sub-kernels would each take a dozen of them
# and hand the cursors back. One loop body also keeps every sum visibly in the
# order of the per-vehicle NumPy path it must equal (tests/coupled/test_loop_overhead.py).
@njit(cache=True, no_cpython_wrapper=True)
def _fleet_step_at(U, mstart, kc, coff, dofs_e, N, cc, ccoff, vc, vcoff, mbb, cbb, kbb, cbv, kbv,
                   cvb, kvb, pb, pv, nvoff, Mv, Cv, Kv, mvoff, loc, scratch, meta, sec, cM, cC,
                   cK, skip_k, voff, hK, hC, hM, out, P):  # pragma: no cover - compiled
    """Every vehicle's blocks after its stamp, in one call (calls no generated kernel), on
    the touched DOFs (U, mstart, kc) of :func:`_fleet_dofs` for these kinematics.

    Per vehicle i (contacts coff[i]:coff[i+1], stamp outputs at its pair offsets): the unique
    bridge DOFs U (sorted), the local M, C, K, Cbv, Kbv, Cvb, Kvb, pb, L as _local_blocks
    builds them, then the solver's D = cM·M + cC·C + cK·K, B = cC·Cbv + cK·Kbv,
    C = cC·Cvb + cK·Kvb and L into ``vals`` (row-major; ``vals`` holds every vehicle's D, then
    every B, every C, every L — the layout of solvers.PackedBlocks — with the section sizes
    written to ``sec``); its terms of
    M·hM + C·hC + K·hK added into ``out`` (the K terms skipped when ``skip_k``) and its load
    (pb, pv) into ``P``, kept apart as CoupledSystem.apply and .load do (so the sums are the
    same). Returns (U of all vehicles, vals) and writes meta[i] = (m, k).

    The stamp buffers are not zeroed: every stamp (the template's, numpy_stamp) assigns each
    entry of its outputs, and only entries at used slots, written by this step's stamp, are
    read here.
    """
    nveh = coff.shape[0] - 1
    w = dofs_e.shape[1]
    tD = 0
    tB = 0
    tL = 0
    for i in range(nveh):
        m = mstart[i + 1] - mstart[i]
        meta[i, 0] = m
        meta[i, 1] = kc[i]
        nv = nvoff[i + 1] - nvoff[i]
        tD += m * m
        tB += m * nv
        tL += m * kc[i]
    vals = np.empty(tD + 2 * tB + tL)
    sec[0] = tD
    sec[1] = tB
    sec[2] = tB
    sec[3] = tL
    pD = 0
    pB = tD
    pC = tD + tB
    pL = tD + 2 * tB
    ncmax = 0
    for i in range(nveh):
        ncmax = max(ncmax, coff[i + 1] - coff[i])
    sl_n = np.empty(ncmax, np.int64)
    sl_a = np.empty((ncmax, w), np.int64)
    sl_l = np.empty((ncmax, w), np.int64)
    for i in range(nveh):
        m = meta[i, 0]
        k = meta[i, 1]
        nv = nvoff[i + 1] - nvoff[i]
        c0 = coff[i]
        off = voff[i]
        u0 = mstart[i]
        # local blocks in the preallocated scratch (zeroed here)
        need = 3 * m * m + 4 * m * nv + m + m * k
        for j in range(need):
            scratch[j] = 0.0
        M = scratch[0: m * m].reshape((m, m))
        C = scratch[m * m: 2 * m * m].reshape((m, m))
        K = scratch[2 * m * m: 3 * m * m].reshape((m, m))
        q0 = 3 * m * m
        Cbv = scratch[q0: q0 + m * nv].reshape((m, nv))
        Kbv = scratch[q0 + m * nv: q0 + 2 * m * nv].reshape((m, nv))
        Cvb = scratch[q0 + 2 * m * nv: q0 + 3 * m * nv].reshape((nv, m))
        Kvb = scratch[q0 + 3 * m * nv: q0 + 4 * m * nv].reshape((nv, m))
        q1 = q0 + 4 * m * nv
        pbl = scratch[q1: q1 + m]
        L = scratch[q1 + m: q1 + m + m * k].reshape((m, k))
        for q in range(m):
            loc[U[u0 + q]] = q
        # each contact's used slots (in slot order, so the sums run as in _scatter) and their
        # local indices: the pair loops then visit only those
        nc = coff[i + 1] - c0
        for ii in range(nc):
            n = 0
            for a in range(w):
                d = dofs_e[c0 + ii, a]
                if d >= 0:
                    sl_a[ii, n] = a
                    sl_l[ii, n] = loc[d]
                    n += 1
            sl_n[ii] = n
        for kp in range(ccoff[i], ccoff[i + 1]):
            ii = cc[kp, 0]
            jj = cc[kp, 1]
            for x in range(sl_n[ii]):
                a = sl_a[ii, x]
                la = sl_l[ii, x]
                for y in range(sl_n[jj]):
                    b = sl_a[jj, y]
                    lb = sl_l[jj, y]
                    M[la, lb] += mbb[kp, a, b]
                    C[la, lb] += cbb[kp, a, b]
                    K[la, lb] += kbb[kp, a, b]
        for mp in range(vcoff[i], vcoff[i + 1]):
            kv = vc[mp, 0]
            jj = vc[mp, 1]
            for y in range(sl_n[jj]):
                a = sl_a[jj, y]
                la = sl_l[jj, y]
                Cbv[la, kv] += cbv[mp, a]
                Kbv[la, kv] += kbv[mp, a]
                Cvb[kv, la] += cvb[mp, a]
                Kvb[kv, la] += kvb[mp, a]
        j = 0
        for c in range(c0, coff[i + 1]):
            touched = False
            for a in range(w):
                d = dofs_e[c, a]
                if d >= 0:
                    pbl[loc[d]] += pb[c, a]
                    L[loc[d], j] += N[c, a]
                    touched = True
            if touched:
                j += 1
        for q in range(m):
            loc[U[u0 + q]] = -1
        # the solver's effective blocks
        for r in range(m):
            for c in range(m):
                vals[pD] = cM * M[r, c] + cC * C[r, c] + cK * K[r, c]
                pD += 1
        for r in range(m):
            for c in range(nv):
                vals[pB] = cC * Cbv[r, c] + cK * Kbv[r, c]
                pB += 1
        for r in range(nv):
            for c in range(m):
                vals[pC] = cC * Cvb[r, c] + cK * Kvb[r, c]
                pC += 1
        for r in range(m):
            for c in range(k):
                vals[pL] = L[r, c]
                pL += 1
        # right-hand side: the vehicle's load and its rows/columns of M·hM + C·hC + K·hK
        for r in range(m):
            acc = 0.0
            for c in range(m):
                dc = U[u0 + c]
                if skip_k:
                    acc += M[r, c] * hM[dc] + C[r, c] * hC[dc]
                else:
                    acc += M[r, c] * hM[dc] + C[r, c] * hC[dc] + K[r, c] * hK[dc]
            for c in range(nv):
                if skip_k:
                    acc += Cbv[r, c] * hC[off + c]
                else:
                    acc += Cbv[r, c] * hC[off + c] + Kbv[r, c] * hK[off + c]
            out[U[u0 + r]] += acc
            P[U[u0 + r]] += pbl[r]
        mo = mvoff[i]
        po = nvoff[i]
        for r in range(nv):
            acc = 0.0
            for c in range(nv):
                e = mo + r * nv + c
                if skip_k:
                    acc += Mv[e] * hM[off + c] + Cv[e] * hC[off + c]
                else:
                    acc += Mv[e] * hM[off + c] + Cv[e] * hC[off + c] + Kv[e] * hK[off + c]
            for c in range(m):
                dc = U[u0 + c]
                if skip_k:
                    acc += Cvb[r, c] * hC[dc]
                else:
                    acc += Cvb[r, c] * hC[dc] + Kvb[r, c] * hK[dc]
            out[off + r] += acc
            P[off + r] += pv[po + r]
    return U, vals


@njit(cache=True)
def _fleet_forces(coff, dofs, N, dN, d2N, r, dr, d2r, uv, av, xu, xv, xa, voff, nvs, Fst, Kvc,
                  Cvc, kvoff, Kcc, Ccc, kcoff, Mc, F, lifted, new):  # pragma: no cover - compiled
    """Contact forces of every vehicle into F (see Vehicle.contact_forces / _contact_forces):
    F = Fst + Kvcᵀq + Cvcᵀq̇ + Kcc·Zc + Ccc·Żc + Mc·Z̈c, with q, q̇ at voff[i] of xu, xv and
    the bridge at the contacts from xu, xv, xa. ``lifted`` (per contact) becomes F < 0; the
    contacts where it has just turned True go to ``new``; returns how many."""
    _fleet_force_values(coff, dofs, N, dN, d2N, r, dr, d2r, uv, av, xu, xv, xa, voff, nvs, Fst,
                        Kvc, Cvc, kvoff, Kcc, Ccc, kcoff, Mc, F)
    n_new = 0
    for c in range(F.shape[0]):
        neg = F[c] < 0.0
        if neg and not lifted[c]:
            new[n_new] = c
            n_new += 1
        lifted[c] = neg
    return n_new


@njit(cache=True, no_cpython_wrapper=True)
def _fleet_force_values(coff, dofs, N, dN, d2N, r, dr, d2r, uv, av, xu, xv, xa, voff, nvs, Fst,
                        Kvc, Cvc, kvoff, Kcc, Ccc, kcoff, Mc, F):  # pragma: no cover - compiled
    """The forces of :func:`_fleet_forces` into F, nothing else."""
    for i in range(coff.shape[0] - 1):
        c0 = coff[i]
        nc = coff[i + 1] - c0
        u = uv[i]
        a = av[i]
        off = voff[i]
        nv = nvs[i]
        Z, Zd, Zdd = _contact_kinematics(dofs, N, dN, d2N, r, dr, d2r, u, a, xu, xv, xa, c0, nc)
        kv0 = kvoff[i]
        kc0 = kcoff[i]
        for j in range(nc):
            acc = Fst[c0 + j]
            for kk in range(nv):
                acc += Kvc[kv0 + kk * nc + j] * xu[off + kk] + Cvc[kv0 + kk * nc + j] * xv[off + kk]
            for ii in range(nc):
                acc += Kcc[kc0 + j * nc + ii] * Z[ii] + Ccc[kc0 + j * nc + ii] * Zd[ii]
            F[c0 + j] = acc + Mc[c0 + j] * Zdd[j]


@njit(cache=True, no_cpython_wrapper=True)
def _wilson_rate(i, x, u0, v0, a0, T, vt, at):  # pragma: no cover - compiled
    """Wilson-θ's velocity and acceleration at τ = t + T of DOF i, from u(τ) = x[i]:
    u̇(τ) = 3/T·(x − u) − 2v − T/2·a, ü(τ) = 6/T²·(x − u) − 6/T·v − 2a."""
    du = x[i] - u0[i]
    vt[i] = 3.0 / T * du - 2.0 * v0[i] - 0.5 * T * a0[i]
    at[i] = 6.0 / (T * T) * du - 6.0 / T * v0[i] - 2.0 * a0[i]


@njit(cache=True, no_cpython_wrapper=True)
def _fleet_forces_wilson(ints, floats, dofs2, shapes, profile, speeds, k, x, u0, v0, a0, T,
                         rates, F):  # pragma: no cover - compiled
    """:func:`_fleet_force_values` at a Wilson-θ step's collocation time τ = t + T, from slot k
    of the fleet's kinematics (the rows k·nct … of ``dofs2``, ``shapes`` = N, N′, N″ and
    ``profile`` = r, r′, r″; ``speeds`` = the vehicles' speed and acceleration per slot), the
    step's solution x = u(τ) and its start state (u0, v0, a0). The whole state at τ is not
    formed: its velocity and acceleration (the step's relations, contact.collocation_state) go
    into rates[0], rates[1] only at the DOFs the forces read (the contacts' bridge DOFs and
    the vehicles' own). The fleet's constant arrays come packed in ``ints`` and ``floats``
    (Fleet._pack_forces): this runs every step, and each argument costs the call about 0.1 µs.
    Returns min(F, 0)."""
    coff, voff, nvs = ints[ints[0]:ints[1]], ints[ints[1]:ints[2]], ints[ints[2]:ints[3]]
    kvoff, kcoff = ints[ints[3]:ints[4]], ints[ints[4]:ints[5]]
    Fst, Kvc, Cvc = floats[ints[6]:ints[7]], floats[ints[7]:ints[8]], floats[ints[8]:ints[9]]
    Kcc, Ccc, Mc = floats[ints[9]:ints[10]], floats[ints[10]:ints[11]], floats[ints[11]:ints[12]]
    nct = dofs2.shape[0] // 2
    rows = slice(k * nct, (k + 1) * nct)
    dofs = dofs2[rows]
    vt = rates[0]
    at = rates[1]
    for c in range(dofs.shape[0]):
        for m in range(dofs.shape[1]):
            if dofs[c, m] >= 0:
                _wilson_rate(dofs[c, m], x, u0, v0, a0, T, vt, at)
    for m in range(voff.shape[0]):
        for kk in range(nvs[m]):
            _wilson_rate(voff[m] + kk, x, u0, v0, a0, T, vt, at)
    _fleet_force_values(coff, dofs, shapes[0, rows], shapes[1, rows], shapes[2, rows],
                        profile[0, rows], profile[1, rows], profile[2, rows], speeds[0, k],
                        speeds[1, k], x, vt, at, voff, nvs, Fst, Kvc, Cvc, kvoff, Kcc, Ccc,
                        kcoff, Mc, F)
    low = 0.0
    for c in range(F.shape[0]):
        if F[c] < low:
            low = F[c]
    return low


@njit(cache=True)
def _finite(x):  # pragma: no cover - compiled
    """True when every entry of the 1-D array x is finite: no entry has the all-ones exponent
    of Inf and NaN. An integer OR over the bits, without a branch per entry, which the
    compiler vectorises (an early-exit loop over np.isfinite cost 4× more)."""
    bits = x.view(np.uint64)
    bad = np.uint64(0)
    exp = np.uint64(0x7FF0000000000000)
    for i in range(bits.shape[0]):
        bad |= np.uint64((bits[i] & exp) == exp)
    return bad == 0


def _offsets(sizes) -> np.ndarray:
    return np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)


class Fleet:
    """Vehicles sharing one lane and one roughness profile, evaluated together each step.

    ``index`` are the vehicles' positions in the system. The contact kinematics live in two
    slots of the fleet's buffers, each tagged with its time until it is evaluated again:
    slot 0 at the times the blocks are evaluated (the stamps read its rows), slot 1 at the
    recorded times (contact forces, static companion). The time loop evaluates both in one
    lane-shape and one roughness call: t_{n+1} for the record together with the next step's
    t_eval.
    """

    def __init__(self, vehicles, index, state_offsets, nb: int):
        vs = self.vehicles = list(vehicles)
        self.nb = int(nb)
        self.index = list(index)
        self.batched = len(vs) >= 2   # one vehicle: its own contact_state (same values)
        self.w = max(v.w for v in vs)      # one lane's width; over several, the widest
        ncs = [v.nc for v in vs]
        nvs = [v.nv for v in vs]
        self.nvs_list = nvs
        self.coff = _offsets(ncs)
        self.nct = int(self.coff[-1])
        self.cslices = [(vi, slice(int(self.coff[i]), int(self.coff[i + 1])))
                        for i, vi in enumerate(self.index)]
        self.owner = [(vi, j) for vi, v in zip(self.index, vs) for j in range(v.nc)]
        self.nvs = np.array(nvs, np.int64)
        self.nvoff = _offsets(nvs)
        self.voff = np.array(state_offsets, np.int64)
        self._init_speed_laws(vs)
        self._init_contact_buffers(vs)
        self._init_stamp_buffers(vs)
        self._init_force_data(vs)       # before the stamp calls: the matrix stamps read it
        self._init_stamp_calls(vs)
        #: The kinematics in one compiled call per time, for vbgen's own lane and roughness:
        #: :class:`vbgen.coupled.fused.FleetKinematics`, attached by the coupled system that
        #: builds the fleet (it imports both modules; this one imports neither of them); None
        #: takes the per-lane Python path below.
        self.kinematics = None
        #: The run's unilateral contact (:class:`vbgen.coupled.contact.UnilateralContact`),
        #: attached by the time loop: it masks the tyres in the air around the stamps; None
        #: for the linear contact model.
        self.airborne = None
        #: For a fleet over several lanes (or profiles): its parts, one fleet per (lane,
        #: profile) with the positions of their contacts and vehicles in this one
        #: (:meth:`join_parts`); None for a fleet of one lane.
        self.parts = None

    def join_parts(self, parts) -> None:
        """Make this fleet (of vehicles on several lanes) take its contact kinematics from
        ``parts``: one fleet per (lane, profile) of some of its vehicles, given as (fleet,
        the positions of that fleet's vehicles in this one). Everything after the kinematics
        (stamps, blocks, forces, the compiled step) then works on this fleet's buffers as for
        one lane."""
        self.parts = []
        for part, where in parts:
            cidx = np.concatenate([np.arange(self.coff[i], self.coff[i + 1]) for i in where])
            self.parts.append((part, cidx.astype(np.int64), np.asarray(where, np.int64)))

    def _init_speed_laws(self, vs) -> None:
        """Start positions, directions and the speed laws of every vehicle, flat (the input
        of :func:`_fleet_positions`)."""
        self.start = np.array([v.start for v in vs], float)
        self.direction = np.array([float(v.direction) for v in vs])
        law = [v.speed for v in vs]
        self.tb = np.concatenate([np.asarray(s.t_breaks, float) for s in law])
        self.ub = np.concatenate([np.asarray(s.u_breaks, float) for s in law])
        self.db = np.concatenate([np.asarray(s.d_breaks, float) for s in law])
        self.acc = np.concatenate([np.asarray(s.accel, float) for s in law] + [np.zeros(0)])
        self.lo = _offsets([len(s.t_breaks) for s in law])
        self.ao = _offsets([len(s.accel) for s in law])

    def _init_contact_buffers(self, vs) -> None:
        """The contacts' offsets, tracks and signs, and the two slots of contact kinematics
        (rows [0, nct) slot 0, [nct, 2 nct) slot 1) with their views."""
        nct, w = self.nct, self.w
        # the same expressions as Vehicle._positions, twice (both slots in one call)
        self.sgncx = np.concatenate([v.direction * v.cx for v in vs])
        e = np.concatenate([v.offset + v.direction * v.cy for v in vs])
        track = np.concatenate([v.track for v in vs]).astype(np.int64)
        sgn = np.concatenate([np.full(v.nc, float(v.direction)) for v in vs])
        self.e2, self.track2, self.sgn2 = (np.concatenate([x, x]) for x in (e, track, sgn))
        self.e1, self.track1, self.sgn1 = e, track, sgn
        self.ones = [np.ones(v.nc) for v in vs]
        self.dofs = np.full((2 * nct, w), -1, np.int64)
        self.dofs_e = np.full((2 * nct, w), -1, np.int64)
        # N, N′, N″ (and r, r′, r″) as the rows of one array each, so that a compiled call
        # can take them as one argument (collocation_args); every user sees the views
        self.shapes = np.zeros((3, 2 * nct, w))
        self.N, self.dN, self.d2N = self.shapes
        self.profile = np.zeros((3, 2 * nct))
        self.r, self.dr, self.d2r = self.profile
        self.s = np.zeros(2 * nct)
        self.speeds = np.zeros((2, 2, len(vs)))     # [0]: speed, [1]: acceleration, per slot
        self.uv, self.av = self.speeds
        self.tag = [None, None]
        arrays = (self.dofs, self.dofs_e, self.N, self.dN, self.d2N, self.r, self.dr, self.d2r)
        self.slot = [tuple(x[k * nct: (k + 1) * nct] for x in arrays) for k in range(2)]
        self.whole = arrays
        self.s_slot = [self.s[:nct], self.s[nct:]]
        self.dofs_e0, self.N0 = self.slot[0][1], self.slot[0][2]

    def _init_stamp_buffers(self, vs) -> None:
        """The stamp outputs of all vehicles, concatenated (each vehicle's stamp writes its
        views), the vehicles' own matrices, flat, and the compiled step's scratch and sizes."""
        w, nvs = self.w, self.nvs_list
        npair = [len(v.cc_pairs) for v in vs]
        nvc = [len(v.vc_pairs) for v in vs]
        self.ccoff, self.vcoff = _offsets(npair), _offsets(nvc)
        self.cc = np.ascontiguousarray(np.concatenate([v.cc_pairs for v in vs]), np.int64)
        self.vc = np.ascontiguousarray(np.concatenate([v.vc_pairs for v in vs]), np.int64)
        P, Q = int(self.ccoff[-1]), int(self.vcoff[-1])
        self.mbb, self.cbb, self.kbb = (np.zeros((P, w, w)) for _ in range(3))
        self.cbv, self.kbv, self.cvb, self.kvb = (np.zeros((Q, w)) for _ in range(4))
        self.pb = np.zeros((self.nct, w))
        self.pv = np.zeros(int(self.nvoff[-1]))
        self.Mv, self.Cv, self.Kv = (np.concatenate([np.ascontiguousarray(getattr(v, n), float)
                                                     .ravel() for v in vs] + [np.zeros(0)])
                                     for n in ("Mv", "Cv", "Kv"))
        self.mvoff = _offsets([n * n for n in nvs])
        # scratch of the compiled step: local M, C, K, Cbv, Kbv, Cvb, Kvb, pb, L of one vehicle
        self.scratch = np.zeros(max([3 * (v.nc * w) ** 2 + 4 * v.nc * w * v.nv + v.nc * w
                                     + v.nc * w * v.nc for v in vs] + [1]))
        self.meta = np.zeros((len(vs), 2), np.int64)
        self.sec = np.zeros(4, np.int64)
        self.vals = np.zeros(0)      # the last step's block values (checked for NaN/Inf)
        self.empty = [(np.zeros(0, np.int64), np.zeros((0, 0)), np.zeros((0, n)), np.zeros((n, 0)))
                      for n in nvs]

    def _init_stamp_calls(self, vs) -> None:
        """The stamp calls with their arguments bound: vehicles of one generated module are
        stamped by its ``stamp_many`` in one call, and the vehicles given by their matrices
        (moving forces; :mod:`vbgen.coupled.matrix_stamp`) by one compiled call
        (``stamp_groups``); the others (hand-made modules with a stamp of their own, modules
        generated before stamp_many) one by one (``stamp_args``)."""
        _, de0, N0, dN0, d2N0, r0, dr0, d2r0 = self.slot[0]
        self.stamp_groups = []
        groups = {}
        by_matrices = []
        for i, v in enumerate(vs):
            if hasattr(v.module, "stamp_many"):
                groups.setdefault(id(v.module), (v.module, []))[1].append(i)
            elif self.fast_forces and matrix_stamp.takes(v):
                by_matrices.append(i)
        grouped = set(by_matrices)
        for module, sel in groups.values():
            grouped.update(sel)
            P = np.ascontiguousarray(np.array([vs[i].p for i in sel], dtype=float))
            args = (P, np.array(sel, np.int64), self.coff, self.ccoff, self.vcoff, self.nvoff,
                    de0, N0, dN0, d2N0, self.uv[0], self.av[0], r0, dr0, d2r0, self.mbb,
                    self.cbb, self.kbb, self.cbv, self.kbv, self.cvb, self.kvb, self.pb,
                    self.pv)
            self.stamp_groups.append(([vs[i] for i in sel], module.stamp_many, args))
        if by_matrices:        # their matrices: the contact-force data's flat copies
            args = (np.array(by_matrices, np.int64), self.coff, self.ccoff, self.vcoff,
                    self.nvoff, self.cc, self.vc, self.kcoff, self.kvoff, self.Kcc, self.Ccc,
                    self.Mc, self.Fst, self.Kvc, self.Cvc, N0, dN0, d2N0, self.uv[0],
                    self.av[0], r0, dr0, d2r0, self.mbb, self.cbb, self.kbb, self.cbv,
                    self.kbv, self.cvb, self.kvb, self.pb, self.pv)
            self.stamp_groups.append(([vs[i] for i in by_matrices],
                                      matrix_stamp.matrix_stamp_many, args))
        self.stamp_args = []
        for i, v in enumerate(vs):
            if i in grouped:
                continue
            a, b = int(self.coff[i]), int(self.coff[i + 1])
            pa, pz = int(self.ccoff[i]), int(self.ccoff[i + 1])
            qa, qz = int(self.vcoff[i]), int(self.vcoff[i + 1])
            va, vz = int(self.nvoff[i]), int(self.nvoff[i + 1])
            head = (v.p, de0[a:b], N0[a:b], dN0[a:b], d2N0[a:b])
            tail = (r0[a:b], dr0[a:b], d2r0[a:b], self.mbb[pa:pz], self.cbb[pa:pz],
                    self.kbb[pa:pz], self.cbv[qa:qz], self.kbv[qa:qz], self.cvb[qa:qz],
                    self.kvb[qa:qz], self.pb[a:b], self.pv[va:vz])
            self.stamp_args.append((i, v, v.module.stamp, head, tail))

    def _init_force_data(self, vs) -> None:
        """The contact-force data, flat (the compiled path when every Mc is a vector, as
        generated modules give), and the lift-off flags."""
        self.fast_forces = all(np.ndim(v.Mc) == 1 for v in vs)
        self.Fst = np.concatenate([np.asarray(v.Fst, float) for v in vs])
        if self.fast_forces:
            self.Mc = np.concatenate([np.asarray(v.Mc, float) for v in vs])
            self.Kvc, self.Cvc = (np.concatenate([np.ascontiguousarray(getattr(v, n), float)
                                                  .ravel() for v in vs] + [np.zeros(0)])
                                  for n in ("Kvc", "Cvc"))
            self.Kcc, self.Ccc = (np.concatenate([np.ascontiguousarray(getattr(v, n), float)
                                                  .ravel() for v in vs]) for n in ("Kcc", "Ccc"))
            self.kvoff = _offsets([v.nv * v.nc for v in vs])
            self.kcoff = _offsets([v.nc * v.nc for v in vs])
        self.lifted = np.zeros(self.nct, bool)
        self.new_lift = np.zeros(self.nct, np.int64)
        self._packed_forces = None       # collocation_args, per slot, built once

    # -- contact kinematics -----------------------------------------------------------------
    def evaluate(self, t: float, slot: int, t_other: float | None = None) -> None:
        """Contact kinematics of every vehicle at t into ``slot`` (nothing if already there);
        with ``t_other``, the other slot at that time in the same lane-shape and roughness
        call. If a batched call raises, each vehicle's own ``contact_state`` is used instead,
        which raises with that vehicle's context."""
        if self.parts is not None:
            self._evaluate_parts(t, slot, t_other)
            return
        want = [None, None]
        if self.tag[slot] != t:
            want[slot] = t
        if t_other is not None and self.batched and self.tag[1 - slot] != t_other:
            want[1 - slot] = t_other
        if want[0] is None and want[1] is None:
            return
        if self.kinematics is not None:
            if t_other is not None and self.tag[1 - slot] != t_other:
                want[1 - slot] = t_other     # one compiled call per time, any fleet size
            done = True
            for k in (0, 1):
                if want[k] is not None:
                    self.tag[k] = None
                    if self.kinematics(want[k], k):
                        done = False      # refused: the Python path raises with context
                        break
                    self.tag[k] = want[k]
            if done:
                return
            want = [w if self.tag[k] != w else None for k, w in enumerate(want)]
        if self.batched:
            try:
                self._batched(want)
                return
            except Exception:  # noqa: BLE001 - the per-vehicle path raises it with context
                pass
        # the other slot is left for when it is needed, so an error surfaces where it would
        # without the look-ahead
        if want[slot] is not None:
            self._per_vehicle(want[slot], slot)

    def _evaluate_parts(self, t: float, slot: int, t_other: float | None) -> None:
        """:meth:`evaluate` of a fleet over several lanes: each part evaluates its own
        kinematics (one compiled call per lane and time for vbgen's lanes), copied into this
        fleet's slots at the part's contacts and vehicles."""
        todo = {slot: t}
        if t_other is not None:
            todo[1 - slot] = t_other
        todo = {k: tk for k, tk in todo.items() if self.tag[k] != tk}
        if not todo:
            return
        for k in todo:
            self.tag[k] = None
        for part, cidx, vidx in self.parts:
            part.evaluate(t, slot, t_other)
            for k, tk in todo.items():
                if part.tag[k] != tk:      # a part of one vehicle evaluates one slot a call
                    part.evaluate(tk, k)
                # one compiled copy: the eleven fancy-index assignments it replaces cost
                # Python about 30 µs per part and slot, most of a two-lane step's record
                _join_part(k, cidx, vidx, part.dofs, part.dofs_e, part.shapes, part.profile,
                           part.s, part.speeds, self.dofs, self.dofs_e, self.shapes,
                           self.profile, self.s, self.speeds)
        for k, tk in todo.items():
            self.tag[k] = tk

    def _batched(self, want) -> None:
        both = want[0] is not None and want[1] is not None
        for k in (0, 1):
            if want[k] is not None:
                self.tag[k] = None
                _fleet_positions(want[k], self.start, self.direction, self.tb, self.acc,
                                 self.ub, self.db, self.lo, self.ao, self.sgncx, self.coff,
                                 self.s_slot[k], self.uv[k], self.av[k])
        if both:
            s, e, track, sgn, dest = self.s, self.e2, self.track2, self.sgn2, self.whole
        else:
            k = 0 if want[0] is not None else 1
            s, e, track, sgn, dest = self.s_slot[k], self.e1, self.track1, self.sgn1, self.slot[k]
        lane, rough = self.vehicles[0].lane, self.vehicles[0].roughness
        dofs, N, dN, d2N = lane.shape(s, e)
        r, dr, d2r = rough.evaluate(s, track)
        _fleet_fill(sgn, np.asarray(dofs), np.asarray(N), np.asarray(dN), np.asarray(d2N),
                    np.asarray(r, float), np.asarray(dr, float), np.asarray(d2r, float), *dest)
        for k in (0, 1):
            if want[k] is not None:
                self.tag[k] = want[k]

    def _per_vehicle(self, t: float, k: int) -> None:
        self.tag[k] = None
        dofs, dofs_e, N, dN, d2N, r, dr, d2r = self.slot[k]
        a = 0
        for i, v in enumerate(self.vehicles):
            cs = v.contact_state(t)
            b = a + v.nc
            _fleet_fill(self.ones[i], np.asarray(cs.dofs), np.asarray(cs.N), np.asarray(cs.dN),
                        np.asarray(cs.d2N), np.asarray(cs.r, float), np.asarray(cs.dr, float),
                        np.asarray(cs.d2r, float), dofs[a:b], dofs_e[a:b], N[a:b], dN[a:b],
                        d2N[a:b], r[a:b], dr[a:b], d2r[a:b])
            self.uv[k, i] = cs.u
            self.av[k, i] = cs.a
            a = b
        self.tag[k] = t

    def contacts(self, t: float):
        """(dofs, N) of every contact at t (the slot that holds t, else slot 1 evaluated)."""
        k = 1 if self.tag[1] == t else (0 if self.tag[0] == t else None)
        if k is None:
            k = 1
            self.evaluate(t, 1)
        return self.slot[k][0], self.slot[k][2]

    # -- one step ---------------------------------------------------------------------------
    def stamp(self, t: float) -> None:
        """Contact kinematics at t in slot 0, then every vehicle's generated ``stamp`` (one
        ``stamp_many`` call per generated module)."""
        self.evaluate(t, 0)
        air = self.airborne
        if air is not None:
            air.before_stamp(self)
        pc = time.perf_counter
        for vs, many, args in self.stamp_groups:
            c0 = pc()
            many(*args)
            share = (pc() - c0) / len(vs)
            for v in vs:
                v.kernel_time += share
        if self.stamp_args:
            uv, av = self.uv[0].tolist(), self.av[0].tolist()
            for i, v, stamp, head, tail in self.stamp_args:
                c0 = pc()
                stamp(*head, uv[i], av[i], *tail)
                v.kernel_time += pc() - c0
        if air is not None:
            air.after_stamp(self)

    def packed(self, U, vals) -> PackedBlocks:
        """The blocks of the last ``_fleet_step`` (its U and vals, with ``meta``/``sec``) as
        :class:`~vbgen.solve.solvers.PackedBlocks`."""
        tD, tB, _, tL = self.sec.tolist()
        meta = self.meta
        act = meta[:, 0] > 0
        return PackedBlocks(np.flatnonzero(act).astype(np.int64), meta[act, 0], meta[act, 1],
                            U, vals[:tD], vals[tD: tD + tB], vals[tD + tB: tD + 2 * tB],
                            vals[tD + 2 * tB:])

    def blocks(self, t, coefficients, skip_k, hK, hC, hM, apply_out, P, loc, out,
               packed: bool = False):
        """Solver blocks of every vehicle at t into ``out`` (by system index), or with
        ``packed`` returned as one :class:`~vbgen.solve.solvers.PackedBlocks` (vehicle indices
        local to the fleet); adds the vehicles' terms of M·hM + C·hC + K·hK into ``apply_out``
        and their load into ``P``."""
        self.stamp(t)
        cM, cC, cK = coefficients
        U, vals = _fleet_step(self.coff, self.dofs_e0, self.N0, self.cc, self.ccoff, self.vc,
                              self.vcoff, self.mbb, self.cbb, self.kbb, self.cbv, self.kbv,
                              self.cvb, self.kvb, self.pb, self.pv, self.nvoff, self.Mv, self.Cv,
                              self.Kv, self.mvoff, loc, self.scratch, self.meta, self.sec, cM, cC,
                              cK, skip_k, self.voff, hK, hC, hM, apply_out, P)
        self.vals = vals
        if packed:
            return self.packed(U, vals)
        tD, tB, _, tL = self.sec.tolist()
        Ds, Bs, Cs = vals[:tD], vals[tD: tD + tB], vals[tD + tB: tD + 2 * tB]
        Ls = vals[tD + 2 * tB:]
        uo = oD = oB = oL = 0
        index, nvs = self.index, self.nvs_list
        for i, (m, k) in enumerate(self.meta.tolist()):
            if not m:   # on the ground: the empty blocks (nothing in vals)
                out[index[i]] = CouplingBlock(*self.empty[i], None)
                continue
            nv = nvs[i]
            out[index[i]] = CouplingBlock(U[uo: uo + m], Ds[oD: oD + m * m].reshape(m, m),
                                          Bs[oB: oB + m * nv].reshape(m, nv),
                                          Cs[oB: oB + nv * m].reshape(nv, m),
                                          Ls[oL: oL + m * k].reshape(m, k))
            uo += m
            oD += m * m
            oB += m * nv
            oL += m * k
        return None

    def forces(self, state, t_next: float | None = None) -> tuple[np.ndarray, list]:
        """Contact forces (all contacts,) of the fleet's vehicles at the state (state.t) and
        the contacts whose force has just turned tensile, as (vehicle index, contact, force).

        ``t_next``: the next step's t_eval, evaluated in the same lane and roughness call.
        Without it, a time whose kinematics the stamps left in slot 0 is read from there
        (Wilson-θ's unilateral contact check at t + θΔt: not evaluated twice)."""
        k = 1
        if t_next is None and self.tag[1] != state.t and self.tag[0] == state.t:
            k = 0
        else:
            self.evaluate(state.t, 1, t_next)
        if self.fast_forces:
            nct = self.nct
            F = np.empty(nct)
            d, _, N, dN, d2N, r, dr, d2r = self.slot[k]
            n_new = _fleet_forces(self.coff, d, N, dN, d2N, r, dr, d2r, self.uv[k],
                                  self.av[k], state.u, state.v, state.a, self.voff, self.nvs,
                                  self.Fst, self.Kvc, self.Cvc, self.kvoff, self.Kcc, self.Ccc,
                                  self.kcoff, self.Mc, F, self.lifted, self.new_lift)
            new = ([self.owner[c] + (float(F[c]),) for c in self.new_lift[:n_new].tolist()]
                   if n_new else [])
            return F, new
        F = self._forces_per_vehicle(state)
        neg = F < 0.0
        new = [self.owner[c] + (float(F[c]),)
               for c in np.flatnonzero(neg & ~self.lifted).tolist()]
        self.lifted[:] = neg
        return F, new

    def collocation_args(self, tau: float):
        """The first arguments of :func:`_fleet_forces_wilson` for the contact forces at a
        Wilson-θ step's τ (the fleet's packed constants and kinematics, and the slot that
        holds τ: the one :meth:`forces` would read), or None when no slot holds τ or a
        vehicle has a contact mass matrix (then :meth:`forces` must be used). The unilateral
        check of every step (contact.py); the tuples are built once."""
        k = 1 if self.tag[1] == tau else 0 if self.tag[0] == tau else None
        if not self.fast_forces or k is None:
            return None
        if self._packed_forces is None:
            ints, floats = self._pack_forces()
            self._packed_forces = tuple((ints, floats, self.dofs, self.shapes, self.profile,
                                         self.speeds, slot) for slot in (0, 1))
        return self._packed_forces[k]

    def _pack_forces(self) -> tuple[np.ndarray, np.ndarray]:
        """The constant force data in two arrays, as :func:`_fleet_forces_wilson` reads them:
        ints = [13 offsets, coff, voff, nvs, kvoff, kcoff] (the 6 offsets of the five int
        parts, then the 7 of the six float parts), floats = [Fst, Kvc, Cvc, Kcc, Ccc, Mc]."""
        iparts = [self.coff, self.voff, self.nvs, self.kvoff, self.kcoff]
        fparts = [self.Fst, self.Kvc, self.Cvc, self.Kcc, self.Ccc, self.Mc]
        head = 13
        ioffs = head + np.concatenate([[0], np.cumsum([len(a) for a in iparts])])
        foffs = np.concatenate([[0], np.cumsum([len(a) for a in fparts])])
        ints = np.concatenate([ioffs, foffs] + iparts).astype(np.int64)
        return ints, np.concatenate(fparts).astype(np.float64)

    def _forces_per_vehicle(self, state) -> np.ndarray:
        out = []
        nb = self.nb
        for v, off in zip(self.vehicles, self.voff.tolist()):
            cs = v.contact_state(state.t)
            out.append(v.contact_forces(cs, state.u[:nb], state.v[:nb], state.a[:nb],
                                        state.u[off: off + v.nv], state.v[off: off + v.nv]))
        return np.concatenate(out) if out else np.zeros(0)
