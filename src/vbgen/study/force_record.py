"""Recording force quantities during a run: section forces, reactions, member forces, envelopes.

:class:`ForceRecorder` evaluates a :class:`~vbgen.bridge.forces.ForceSet` at a recorded step:
the state's rows (one compiled CSR pass over [u, v, a]), the dead-load values, and the contact
forces' own part (per lane: the contacts' positions, their placements on the girder segments,
the load table; three compiled calls). The static companion of the same quantities uses the
vehicles' static contact forces at the same positions and u_s = K⁻¹ f_s through
W = K⁻¹ R_uᵀ (one solve per quantity, made once; per step the contacts' loads are summed per
DOF and one row of W is taken per DOF, in the same compiled call as the rows) or, when W would
be large, one solve per step. Timings: docs/performance.md, "Force outputs".

:class:`EnvelopeRecorder` keeps only each station's running maximum and minimum (no history).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..coupled.fleet import _fleet_positions
from ..road.lanes import Lane, _placement_kernel

__all__ = ["ForceRecorder", "EnvelopeRecorder", "W_BYTES_LIMIT"]

#: Above this size W = K⁻¹ R_uᵀ is not formed; the static companion solves K u_s = f_s per step.
W_BYTES_LIMIT = 256 * 2**20


def _one_blas_thread():
    """threadpoolctl's limit to one BLAS thread, or a no-op when it is not installed."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # optional: only speed depends on it
        import contextlib
        return contextlib.nullcontext()
    return threadpool_limits(limits=1, user_api="blas")


class ForceRecorder:
    """Evaluate ``forces`` (finished ForceSet) for the vehicles of ``system`` at a state."""

    def __init__(self, forces, system, bridge, static: bool):
        if not forces.finished:
            forces.finish()
        self.forces = forces
        self.system = system
        self.nb = system.nb
        self.nq = len(forces.quantities)
        R = forces.R
        self.ptr = R.indptr.astype(np.int64)
        self.idx = R.indices.astype(np.int64)
        self.val = R.data.astype(np.float64)
        self.dead = np.ascontiguousarray(forces.dead, dtype=np.float64)
        self.static = static
        self._lanes = self._lane_groups(forces)
        # per lane, for evaluate: (speed-law arguments, contact positions (filled by them),
        # the placement call and its arguments after (s, e), e, vehicle indices, F buffer,
        # load table, static forces)
        self._steps = [(g["pos"], g["s"], *_placement_call(g["lane"]), g["e"], g["index"],
                        g["F"], g["table"], g["Fst"]) for g in self._lanes]
        self.W = None
        self._lu = None
        if static:
            bytes_w = 8 * self.nb * self.nq
            if bytes_w <= W_BYTES_LIMIT:
                # one BLAS thread: SuperLU's solve of many columns is BLAS-bound, and OpenBLAS's
                # threads on two shared cores made it 0.5-11 s instead of 0.4-0.7 s for an
                # envelope's 1245 columns (docs/performance.md, "Force outputs"); the same
                # numbers, bit for bit.
                with _one_blas_thread():
                    W = np.asarray(bridge.factor_K().solve(np.asarray(forces.Ru.T.toarray(), float)))
                self.W = np.ascontiguousarray(W.reshape(self.nb, self.nq))
                # scratch of the static companion: the contacts' loads summed per DOF
                self._fbuf = np.zeros(self.nb)
                self._mark = np.zeros(self.nb, np.bool_)
                self._touched = np.zeros(self.nb, np.int64)
            else:
                self._lu = bridge.factor_K()
                self._Ru = forces.Ru.tocsr()

    def _lane_groups(self, forces):
        """Per lane: its vehicles (system indices), the contacts' lateral offsets and static
        forces, the speed-law arrays of :func:`_fleet_positions` and the lane's load table."""
        groups: dict = {}
        for i, v in enumerate(self.system.vehicles):
            groups.setdefault(id(v.lane), []).append(i)
        out = []
        for idx in groups.values():
            vs = [self.system.vehicles[i] for i in idx]
            table = forces.lane_loads(vs[0].lane)
            if table.empty:
                continue
            laws = [v.speed for v in vs]
            ncs = [v.nc for v in vs]
            g = {
                "index": idx, "lane": vs[0].lane, "table": table,
                "e": np.concatenate([v.offset + v.direction * v.cy for v in vs]).astype(float),
                "Fst": np.concatenate([v.Fst for v in vs]).astype(float),
                "start": np.array([v.start for v in vs], float),
                "direction": np.array([float(v.direction) for v in vs]),
                "tb": np.concatenate([np.asarray(s.t_breaks, float) for s in laws]),
                "ub": np.concatenate([np.asarray(s.u_breaks, float) for s in laws]),
                "db": np.concatenate([np.asarray(s.d_breaks, float) for s in laws]),
                "acc": np.concatenate([np.asarray(s.accel, float) for s in laws] + [np.zeros(0)]),
                "lo": np.concatenate([[0], np.cumsum([len(s.t_breaks) for s in laws])]).astype(np.int64),
                "ao": np.concatenate([[0], np.cumsum([len(s.accel) for s in laws])]).astype(np.int64),
                "sgncx": np.concatenate([v.direction * v.cx for v in vs]).astype(float),
                "coff": np.concatenate([[0], np.cumsum(ncs)]).astype(np.int64),
            }
            nct = int(g["coff"][-1])
            g["s"] = np.zeros(nct)
            g["uv"] = np.zeros(len(vs))
            g["av"] = np.zeros(len(vs))
            g["F"] = np.zeros(nct)       # the contact forces of the lane's vehicles, in order
            # what a step needs, bound once: the arguments of _fleet_positions after t
            g["pos"] = tuple(g[k] for k in ("start", "direction", "tb", "acc", "ub", "db", "lo",
                                            "ao", "sgncx", "coff", "s", "uv", "av"))
            out.append(g)
        return out

    def evaluate(self, t, u, v, a, forces_by_vehicle, out, out_static=None) -> None:
        """Fill ``out`` (nq,) with the quantities at the state (u, v, a: the system's full
        vectors; ``forces_by_vehicle`` the contact forces of each vehicle) and, with
        ``out_static``, their static companion."""
        want_static = out_static is not None and self.static
        if want_static and self.W is not None:
            # the state's rows and the static companion in one compiled call: the contacts'
            # static loads summed per DOF first (a few hundred slots on a few dozen DOFs),
            # then one row of W per DOF, out_static = dead + Σ_d f[d]·W[d]
            shapes = self.system.contact_shapes(t)
            m = 0
            for dofs, N, fst in shapes[:-1]:
                m = _static_scatter(dofs, N, fst, self._fbuf, self._mark, self._touched, m)
            dofs, N, fst = shapes[-1] if shapes else _NO_CONTACTS
            _rows_static(self.ptr, self.idx, self.val, u, v, a, self.nb, self.dead, out,
                         dofs, N, fst, self.W, self._fbuf, self._mark, self._touched, m,
                         out_static)
        else:
            _rows3(self.ptr, self.idx, self.val, u, v, a, self.nb, self.dead, out)
            if want_static:
                out_static[:] = self.dead
                f = np.zeros(self.nb)
                for dofs, N, fst in self.system.contact_shapes(t):
                    ok = dofs >= 0
                    np.add.at(f, dofs[ok], -(N * fst[:, None])[ok])
                out_static += self._Ru @ self._lu.solve(f)
        for pos, s, place, pargs, e, index, F, table, Fst in self._steps:
            _fleet_positions(t, *pos)
            seg, xi, lam, arm = place(s, e, *pargs)
            np.concatenate([forces_by_vehicle[i] for i in index], out=F)
            if want_static:
                table.add(seg, xi, lam, arm, F, out, Fst, out_static)
            else:
                table.add(seg, xi, lam, arm, F, out)


def _placement_call(lane):
    """(function, arguments after s and e) giving ``lane.placements(s, e)`` for contiguous
    float64 s and e of one shape, as the recorder's are. For a deck lane the compiled kernel
    itself with the lane's constants bound once (as vbgen.coupled.fused binds the lane's shape
    kernel): ``Lane.placements`` broadcasts e to s's shape on every call, and numpy's
    broadcast_to cost about as much as the kernel does (≈ 10 µs a step in the time loop)."""
    if type(lane) is Lane:
        return _placement_kernel, (float(lane.approach), float(lane.bridge_length),
                                   float(lane._lo), float(lane._hi), lane.girder_y, lane._first,
                                   lane._st, lane._len, lane._shift)
    return (lambda s, e: lane.placements(s, e)), ()


class EnvelopeRecorder:
    """Running maxima and minima (dynamic and static) of an envelope ForceSet's quantities."""

    def __init__(self, forces, system, bridge, static: bool):
        self.rec = ForceRecorder(forces, system, bridge, static)
        n = self.rec.nq
        self.q = np.zeros(n)
        self.qs = np.zeros(n)
        self.max = np.full(n, -np.inf)
        self.min = np.full(n, np.inf)
        self.t_max = np.full(n, np.nan)
        self.t_min = np.full(n, np.nan)
        self.smax = np.full(n, -np.inf)
        self.smin = np.full(n, np.inf)
        self.live_max = np.zeros(n)       # max |q − dead|, dynamic and static
        self.slive_max = np.zeros(n)
        self.static = static

    def record(self, t, u, v, a, forces_by_vehicle) -> None:
        """Update the extremes with the state at time t."""
        self.rec.evaluate(t, u, v, a, forces_by_vehicle, self.q, self.qs if self.static else None)
        _extremes(t, self.q, self.rec.dead, self.max, self.min, self.t_max, self.t_min, self.live_max)
        if self.static:
            _extremes(t, self.qs, self.rec.dead, self.smax, self.smin, self.t_max[:0],
                      self.t_min[:0], self.slive_max)


@njit(cache=True)
def _rows3(ptr, idx, val, u, v, a, nb, dead, out):  # pragma: no cover - compiled
    """out = dead + R·[u_b; v_b; a_b] (R's columns: u in [0, nb), v in [nb, 2nb), a above)."""
    for i in range(ptr.shape[0] - 1):
        s = dead[i]
        for jj in range(ptr[i], ptr[i + 1]):
            j = idx[jj]
            if j < nb:
                s += val[jj] * u[j]
            elif j < 2 * nb:
                s += val[jj] * v[j - nb]
            else:
                s += val[jj] * a[j - 2 * nb]
        out[i] = s


#: (dofs, N, Fst) of no contact, for :func:`_rows_static` when no vehicle has contacts.
_NO_CONTACTS = (np.zeros((0, 1), np.int64), np.zeros((0, 1)), np.zeros(0))


@njit(cache=True)
def _rows_static(ptr, idx, val, u, v, a, nb, dead, out, dofs, N, fst, W, f, mark, touched, m,
                 out_static):  # pragma: no cover - compiled
    """:func:`_rows3` into ``out``, then the static companion into ``out_static``: the
    contacts (dofs, N, fst) scattered onto f (:func:`_static_scatter`, after the m DOFs
    already there) and applied through W (:func:`_static_apply`)."""
    _rows3(ptr, idx, val, u, v, a, nb, dead, out)
    m = _static_scatter(dofs, N, fst, f, mark, touched, m)
    _static_apply(W, f, mark, touched, m, dead, out_static)


@njit(cache=True)
def _extremes(t, q, dead, qmax, qmin, tmax, tmin, live):  # pragma: no cover - compiled
    """Running max/min of q (with their times when tmax/tmin have room) and of |q − dead|."""
    timed = tmax.shape[0] == q.shape[0]
    for i in range(q.shape[0]):
        x = q[i]
        if x > qmax[i]:
            qmax[i] = x
            if timed:
                tmax[i] = t
        if x < qmin[i]:
            qmin[i] = x
            if timed:
                tmin[i] = t
        d = abs(x - dead[i])
        if d > live[i]:
            live[i] = d


@njit(cache=True)
def _static_scatter(dofs, N, fst, f, mark, touched, m):  # pragma: no cover - compiled
    """f[d] += the static contact loads −N·Fst of the contacts on the bridge, DOF by DOF;
    every DOF met for the first time is marked and appended to touched[m:]. Returns the new
    count m. f and mark are zero/False outside touched[:m] (:func:`_static_apply` resets)."""
    n, w = dofs.shape
    for i in range(n):
        for a in range(w):
            d = dofs[i, a]
            if d >= 0:
                if not mark[d]:
                    mark[d] = True
                    touched[m] = d
                    m += 1
                f[d] += -(N[i, a] * fst[i])
    return m


# no_cpython_wrapper: a kernel only other kernels call (docs/architecture.md, "Kernels
# only kernels call"); calling it from Python would crash, tests/test_kernel_only.py.
@njit(cache=True, no_cpython_wrapper=True)
def _static_apply(W, f, mark, touched, m, dead, out):  # pragma: no cover - compiled
    """out = dead + Σ over the touched DOFs d of f[d]·W[d] (W = K⁻¹ R_uᵀ: the static
    companion R_u·K⁻¹·f without forming K⁻¹ f); f and mark reset to zero on the way."""
    no = W.shape[1]
    for o in range(no):
        out[o] = dead[o]
    for k in range(m):
        d = touched[k]
        x = f[d]
        for o in range(no):
            out[o] += x * W[d, o]
        f[d] = 0.0
        mark[d] = False


@njit(cache=True)
def _static_add(dofs, N, fst, W, out):  # pragma: no cover - compiled
    """out += Σ over contacts on the bridge of the static contact load −N·Fst times the rows
    W[dofs] (W = K⁻¹ cᵀ): the static companion R_s = c·K⁻¹·f(t) without forming f."""
    n, w = dofs.shape
    no = W.shape[1]
    for i in range(n):
        for a in range(w):
            d = dofs[i, a]
            if d >= 0:
                f = -(N[i, a] * fst[i])
                for o in range(no):
                    out[o] += f * W[d, o]
