"""Recording force quantities during a run: section forces, reactions, member forces, envelopes.

:class:`ForceRecorder` evaluates a :class:`~vbgen.bridge.forces.ForceSet` at a recorded step:
the state's rows (one compiled CSR pass over [u, v, a]), the dead-load values, and the contact
forces' own part (per lane: the contacts' positions, their placements on the girder segments,
the load table; three compiled calls). The static companion of the same quantities uses the
vehicles' static contact forces at the same positions and u_s = K⁻¹ f_s through
W = K⁻¹ R_uᵀ (one solve per quantity, made once) or, when W would be large, one solve per step.

:class:`EnvelopeRecorder` keeps only each station's running maximum and minimum (no history).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..coupled.fleet import _fleet_positions

__all__ = ["ForceRecorder", "EnvelopeRecorder", "W_BYTES_LIMIT"]

#: Above this size W = K⁻¹ R_uᵀ is not formed; the static companion solves K u_s = f_s per step.
W_BYTES_LIMIT = 256 * 2**20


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
        self.W = None
        self._lu = None
        if static:
            bytes_w = 8 * self.nb * self.nq
            if bytes_w <= W_BYTES_LIMIT:
                W = np.asarray(bridge.factor_K().solve(np.asarray(forces.Ru.T.toarray(), float)))
                self.W = np.ascontiguousarray(W.reshape(self.nb, self.nq))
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
            out.append(g)
        return out

    def evaluate(self, t, u, v, a, forces_by_vehicle, out, out_static=None) -> None:
        """Fill ``out`` (nq,) with the quantities at the state (u, v, a: the system's full
        vectors; ``forces_by_vehicle`` the contact forces of each vehicle) and, with
        ``out_static``, their static companion."""
        _rows3(self.ptr, self.idx, self.val, u, v, a, self.nb, self.dead, out)
        want_static = out_static is not None and self.static
        if want_static:
            out_static[:] = self.dead
            if self.W is not None:
                for dofs, N, fst in self.system.contact_shapes(t):
                    _static_add(dofs, N, fst, self.W, out_static)
            else:
                f = np.zeros(self.nb)
                for dofs, N, fst in self.system.contact_shapes(t):
                    ok = dofs >= 0
                    np.add.at(f, dofs[ok], -(N * fst[:, None])[ok])
                out_static += self._Ru @ self._lu.solve(f)
        for g in self._lanes:
            _fleet_positions(t, g["start"], g["direction"], g["tb"], g["acc"], g["ub"], g["db"],
                             g["lo"], g["ao"], g["sgncx"], g["coff"], g["s"], g["uv"], g["av"])
            seg, xi, lam, arm = g["lane"].placements(g["s"], g["e"])
            F = np.concatenate([forces_by_vehicle[i] for i in g["index"]])
            if want_static:
                g["table"].add(seg, xi, lam, arm, F, out, g["Fst"], out_static)
            else:
                g["table"].add(seg, xi, lam, arm, F, out)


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
