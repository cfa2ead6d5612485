"""The stamp of vehicles given by their matrices, compiled: moving forces and hand-made vehicles.

A :class:`~vbgen.coupled.coupling.MatrixVehicle` (a moving constant force, or a vehicle given
directly by numeric matrices) stamps its blocks with
:func:`~vbgen.coupled.coupling.numpy_stamp`, in NumPy, one call per vehicle and step: about
20 µs each, which for ten moving axle loads was a third of a step on a 10 000-DOF deck
(docs/performance.md, "Moving forces on the compiled step"). A
:class:`~vbgen.coupled.fleet.Fleet` stamps all its matrix vehicles with one call of
:func:`matrix_stamp_many` instead: the same stamp contract (docs/architecture.md, eqs. 7 and
25–28) and the same expressions, term for term, as ``numpy_stamp``; only its few
matrix–vector sums may round otherwise than NumPy's ``@``, whose BLAS may fuse a multiply and an
add (tests/coupled/test_matrix_stamp.py compares the two).

Called from Python only, as the generated ``stamp_many`` kernels are, so no cached kernel of
another file depends on it.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["matrix_stamp_many", "takes"]


@njit(cache=True)
def matrix_stamp_many(sel, coff, ccoff, vcoff, nvoff, cc, vc, kcoff, kvoff, Kcc, Ccc, Mc, Fst,
                      Kvc, Cvc, N, dN, d2N, u, a, r, dr, d2r, mbb, cbb, kbb, cbv, kbv, cvb, kvb,
                      pb, pv):  # pragma: no cover - compiled
    """The stamp of every vehicle sel[ii] of a fleet in one call.

    Fleet layout (as a generated ``stamp_many``): vehicle i has its contacts at rows
    coff[i]:coff[i+1] of N, dN, d2N, r, dr, d2r and pb, its contact pairs (local indices) at
    rows ccoff[i]: of ``cc`` and of (mbb, cbb, kbb), its (DOF, contact) pairs at rows vcoff[i]:
    of ``vc`` and of (cbv, kbv, cvb, kvb), its rows of pv at nvoff[i]:, speed and acceleration
    u[i], a[i]. Its matrices, row-major and flat in fleet order (the fleet's contact-force
    data, ``Fleet._init_force_data``): Kcc and Ccc (nc × nc) at kcoff[i], Mc (the diagonal
    contact masses) and Fst at coff[i], Kvc and Cvc (nv × nc) at kvoff[i]."""
    w = N.shape[1]
    for ii in range(sel.shape[0]):
        i = sel[ii]
        c0 = coff[i]
        nc = coff[i + 1] - c0
        nv = nvoff[i + 1] - nvoff[i]
        m0 = kcoff[i]
        q0 = c0
        v0 = kvoff[i]
        ui = u[i]
        ai = a[i]
        for kp in range(ccoff[i], ccoff[i + 1]):
            ci = c0 + cc[kp, 0]
            cj = c0 + cc[kp, 1]
            kij = Kcc[m0 + cc[kp, 0] * nc + cc[kp, 1]]
            cij = Ccc[m0 + cc[kp, 0] * nc + cc[kp, 1]]
            mij = Mc[q0 + cc[kp, 0]] if cc[kp, 0] == cc[kp, 1] else 0.0
            s_c = 2.0 * ui * mij
            s_k = ui * cij
            for x in range(w):
                nx = N[ci, x]
                for y in range(w):
                    mbb[kp, x, y] = nx * (mij * N[cj, y])
                    cbb[kp, x, y] = nx * (cij * N[cj, y] + s_c * dN[cj, y])
                    kbb[kp, x, y] = nx * (kij * N[cj, y] + s_k * dN[cj, y]
                                          + mij * (ui * ui * d2N[cj, y] + ai * dN[cj, y]))
        for mp in range(vcoff[i], vcoff[i + 1]):
            kv = vc[mp, 0]
            cj = c0 + vc[mp, 1]
            kvj = Kvc[v0 + kv * nc + vc[mp, 1]]
            cvj = Cvc[v0 + kv * nc + vc[mp, 1]]
            s_k = ui * cvj
            for y in range(w):
                cbv[mp, y] = N[cj, y] * cvj
                kbv[mp, y] = N[cj, y] * kvj
                cvb[mp, y] = cvj * N[cj, y]
                kvb[mp, y] = kvj * N[cj, y] + s_k * dN[cj, y]
        # load = Fst + Kcc r + Ccc (u r′) + Mc (a r′ + u² r″), the contacts' forces on the road
        for p in range(nc):
            kr, cr = _row_times_profile(Kcc, Ccc, m0 + p * nc, nc, r, dr, c0, ui)
            mr = Mc[q0 + p] * (ai * dr[c0 + p] + ui * ui * d2r[c0 + p])
            load = Fst[q0 + p] + kr + cr + mr
            for x in range(w):
                pb[c0 + p, x] = -N[c0 + p, x] * load
        o = nvoff[i]
        for kv in range(nv):                     # pv = −(Kvc r + Cvc (u r′))
            kr, cr = _row_times_profile(Kvc, Cvc, v0 + kv * nc, nc, r, dr, c0, ui)
            pv[o + kv] = -(kr + cr)


@njit(cache=True)
def _row_times_profile(K, C, at, nc, r, dr, c0, u):  # pragma: no cover - compiled
    """(K_row · r, C_row · (u r′)) for the row of nc entries at ``at`` of the flat K and C and
    the contacts c0 … c0+nc−1, summed in the contacts' order."""
    kr = 0.0
    cr = 0.0
    for q in range(nc):
        kr += K[at + q] * r[c0 + q]
        cr += C[at + q] * (u * dr[c0 + q])
    return kr, cr


def takes(vehicle) -> bool:
    """True for a vehicle whose module stamps by ``numpy_stamp`` from its own matrices with
    diagonal contact masses (``stamps_by_matrices``), which :func:`matrix_stamp_many`
    reproduces; a module with a stamp of its own is left to it."""
    by_matrices = getattr(vehicle.module, "stamps_by_matrices", None)
    return (by_matrices is not None and bool(by_matrices()) and np.ndim(vehicle.Mc) == 1
            and np.shape(vehicle.Kcc) == (vehicle.nc, vehicle.nc)
            and np.shape(vehicle.Kvc) == (vehicle.nv, vehicle.nc))
