"""Section forces, support reactions and member forces of a bridge model, as linear operators.

Every force quantity q of a run (a bending moment at a station, a reaction component, the
axial force of a stay, …) is linear in the bridge's state and in the contact forces:

    q(t) = q_dead + R_u·u + R_v·v + R_a·a + Σ_contacts λ F g(segment, ξ, arm),

u, v, a the free-DOF displacements, velocities and accelerations measured from the dead-load
state, F the contact forces. This module builds those pieces for a requested set of
quantities (:class:`ForceSet`); the runtime evaluates them every recorded step and the
influence-line command evaluates them for a unit load (docs/section-forces.md).

Two kinds of quantity, each recovered by equilibrium (never by differentiating the
displacement field, which is wrong under a load inside an element):

* **Element stations** (section forces of beams, the axial force of trusses and cables, the
  deflection of a girder): the element's end forces at its first node,
  p1 = [k u_e + m ã_e − f_e]₁ (k, m the element's own stiffness and consistent mass; f_e the
  consistent nodal loads of the contacts on it), moved to the station, plus the contact forces
  and the distributed inertia between the first node and the station. Exact for a point load
  anywhere in a beam (statics: the Hermite element is exact at its nodes, and equilibrium is
  exact in between).
* **Nodal residuals** (support reactions, rigid-link forces): w·(K_full u_full + C_full v_full
  + M_full a_full − f_full), the force a support (or a link) must supply so that the nodes it
  holds are in equilibrium. w is a column of the unrestrained free-DOF map, so a support under
  a rigid-link master collects the forces of its slaves.

Damping is Rayleigh's C = αM + βK (the bridge's ``rayleigh_coefficients``): the stiffness part
acts with the strain rate, the mass part with the mass, so the rows act on ũ = u + βv and
ã = a + αv.

The dead-load state is one linear static analysis of the model: self-weight (M g) plus the
given cable and truss tensions T0 acting on their end nodes. Its values are ``dead``; every
quantity's history is dead + the vehicles' part.

Sign conventions: docs/conventions.md, "Section forces and reactions".
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from numba import njit

from . import elements as el
from .constraints import build_free_dof_map, resolve_masters

__all__ = ["SECTION_COMPONENTS", "PLANE_SECTION_COMPONENTS", "NODAL_COMPONENTS",
           "DEFLECTION_COMPONENTS", "Quantity", "ForceSet", "LaneLoads", "UNIT_OF",
           "section_sign"]

#: Section force components of a 3D beam, in the element's local axes (x' along the member).
SECTION_COMPONENTS = ("N", "Vy", "Vz", "T", "My", "Mz")
#: The components a 2D beam (X–Z plane) has.
PLANE_SECTION_COMPONENTS = ("N", "Vz", "My")
#: Reaction, rigid-link and spring force components, in global axes.
NODAL_COMPONENTS = ("Fx", "Fy", "Fz", "Mx", "My", "Mz")
#: Displacement of a girder station (global axes).
DEFLECTION_COMPONENTS = ("ux", "uy", "uz")

UNIT_OF = {"N": "N", "Vy": "N", "Vz": "N", "T": "N·m", "My": "N·m", "Mz": "N·m",
           "Fx": "N", "Fy": "N", "Fz": "N", "Mx": "N·m",
           "ux": "m", "uy": "m", "uz": "m"}

# From the force and moment that the part beyond the station exerts on the part before it
# (local components Fx' Fy' Fz' Mx' My' Mz' on the face whose outward normal is +x') to the
# reported N Vy Vz T My Mz: N tension positive, T right-handed about x', and the bending pairs
# chosen so that dMy/dx' = Vz and dMz/dx' = Vy, with My positive when the fibres at −z' are
# in tension (sagging of a deck whose z' is up) and Mz positive when those at −y' are
# (docs/conventions.md).
_SECTION_SIGN = np.array([1.0, -1.0, -1.0, 1.0, -1.0, 1.0])


def section_sign(component: str) -> tuple[int, float]:
    """(row of the local face vector, sign) of a section force component."""
    i = SECTION_COMPONENTS.index(component)
    return i, float(_SECTION_SIGN[i])


@dataclass(frozen=True)
class Quantity:
    """One scalar output: ``name`` (``"<output>.<component>"``), ``kind`` (section,
    deflection, axial, spring, reaction, link), ``unit``, ``label`` (where it is, in words)."""

    name: str
    kind: str
    unit: str
    label: str


# -- small geometry ------------------------------------------------------------------------------

def _skew(a: np.ndarray) -> np.ndarray:
    """[a]× with [a]× b = a × b."""
    return np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])


def _transport(frm: np.ndarray, to: np.ndarray) -> np.ndarray:
    """6×6 map of (force, moment about ``frm``) to (force, moment about ``to``)."""
    t = np.eye(6)
    t[3:, :3] = _skew(np.asarray(frm, float) - np.asarray(to, float))
    return t


def _shear_parameters(p: dict, L: float, timoshenko: bool) -> tuple[float, float]:
    """(Φ_y, Φ_z) of one beam as its matrices have them (elements.beam_matrices)."""
    if not timoshenko:
        return 0.0, 0.0
    E, G = float(p["E"][0]), float(p["G"][0])
    Iy, Iz, Ay, Az = (float(p[k][0]) for k in ("Iy", "Iz", "Ay", "Az"))
    phi_y = 12 * E * Iz / (G * Ay * L**2) if Iz > 0 and Ay > 0 else 0.0
    phi_z = 12 * E * Iy / (G * Az * L**2) if Iy > 0 and Az > 0 else 0.0
    return phi_y, phi_z


def _block(lam: np.ndarray, n: int) -> np.ndarray:
    """blockdiag(Λ, …) with n blocks."""
    out = np.zeros((3 * n, 3 * n))
    for k in range(n):
        out[3 * k:3 * k + 3, 3 * k:3 * k + 3] = lam
    return out


def _bending(xi: float, L: float, phi: float) -> tuple[float, float, float, float]:
    """The four bending shape functions at ξ of a beam with shear parameter Φ (Φ = 0: the cubic
    Hermite functions), for the end displacements and end rotations."""
    d = 1.0 + phi
    h1 = (1 - 3 * xi**2 + 2 * xi**3 + phi * (1 - xi)) / d
    h2 = L * (xi - 2 * xi**2 + xi**3 + phi / 2 * (xi - xi**2)) / d
    h3 = (3 * xi**2 - 2 * xi**3 + phi * xi) / d
    h4 = L * (-xi**2 + xi**3 + phi / 2 * (xi**2 - xi)) / d
    return h1, h2, h3, h4


def _interpolation(xi: float, L: float, phi_y: float = 0.0, phi_z: float = 0.0) -> np.ndarray:
    """4×12 local field at ξ from the 12 local DOFs: rows u_x', u_y', u_z', θ_x' (axial and
    torsion linear; bending by the element's own shape functions, Φ_y for u_y' with θ_z',
    Φ_z for u_z' with −θ_y', as the element's stiffness and consistent mass have them)."""
    Nm = np.zeros((4, 12))
    Nm[0, 0], Nm[0, 6] = 1 - xi, xi
    y1, y2, y3, y4 = _bending(xi, L, phi_y)
    z1, z2, z3, z4 = _bending(xi, L, phi_z)
    Nm[1, 1], Nm[1, 5], Nm[1, 7], Nm[1, 11] = y1, y2, y3, y4
    Nm[2, 2], Nm[2, 4], Nm[2, 8], Nm[2, 10] = z1, -z2, z3, -z4
    Nm[3, 3], Nm[3, 9] = 1 - xi, xi
    return Nm


_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(4)   # exact to degree 7


def _inertia_to_station(xs: float, L: float, m: float, im: float, phi=(0.0, 0.0)) -> np.ndarray:
    """6×12 local map from the element's local accelerations to the face vector at x' = xs
    of the distributed inertia between the first node and xs: force ∫ m a dx', moment about
    the station ∫ (x' − xs) e_x × m a dx' + ∫ i_m θ̈_x e_x dx'."""
    D = np.zeros((6, 12))
    if xs <= 0.0:
        return D
    for gx, gw in zip(_GAUSS_X, _GAUSS_W):
        x = 0.5 * xs * (gx + 1.0)
        w = 0.5 * xs * gw
        Nm = _interpolation(x / L, L, *phi)
        D[0:3] += w * m * Nm[0:3]
        D[3] += w * im * Nm[3]
        D[4] += -w * m * (x - xs) * Nm[2]
        D[5] += w * m * (x - xs) * Nm[1]
    return D


# -- the force set -------------------------------------------------------------------------------

@dataclass
class _ElementLoad:
    """How a contact on element ``element`` enters quantity ``q``: ``r`` (12,) over the
    element's full DOFs in element order (the quantity per unit consistent nodal load is −r);
    for a station quantity also the direct part of the loads before the station."""

    q: int
    element: int
    r: np.ndarray
    direct: bool = False
    rho: np.ndarray | None = None     # (6,) quantity per unit (force, moment about station), global
    station: np.ndarray | None = None  # (3,) station position
    xi_station: float = 0.0            # station as ξ from the element's first node


@dataclass
class ForceSet:
    """A set of force quantities of one bridge model, built one request at a time.

    ``add_section``, ``add_deflection``, ``add_axial``, ``add_spring``, ``add_reaction``,
    ``add_link`` append quantities; :meth:`finish` makes the operators (rows over [u, v, a],
    the rows over u alone for the static companion, the dead-load values) and
    :meth:`lane_loads` the load table of a lane.
    """

    model: object
    quantities: list = field(default_factory=list)
    _bu: list = field(default_factory=list)       # per quantity: (full DOF indices, values)
    _ba: list = field(default_factory=list)
    _w: dict = field(default_factory=dict)        # residual quantities: q → (indices, values)
    _q0: dict = field(default_factory=dict)       # constant parts (cable tension T0)
    _loads: list = field(default_factory=list)    # _ElementLoad entries
    finished: bool = False

    # -- requests ------------------------------------------------------------------------------
    def _append(self, quantity: Quantity, bu, ba=None) -> int:
        self.quantities.append(quantity)
        self._bu.append(bu)
        self._ba.append(ba if ba is not None else (np.zeros(0, np.int64), np.zeros(0)))
        return len(self.quantities) - 1

    def _element_data(self, e: int):
        """(full DOFs (12,), Λ (3, 3), L, node-1 position, k_g, m_g (global, 12×12), lumped,
        (Φ_y, Φ_z)), made once per element (an envelope asks for several stations of each)."""
        cache = self.__dict__.setdefault("_element_cache", {})
        if e not in cache:
            cache[e] = self._make_element_data(e)
        return cache[e]

    def _make_element_data(self, e: int):
        model = self.model
        els = model.elements
        n1, n2 = (int(x) for x in els.nodes[e])
        xyz = model.nodes.xyz
        dofs = np.concatenate([6 * n1 + np.arange(6), 6 * n2 + np.arange(6)])
        lam = els.axes[e]
        L = float(els.length[e])
        p = {k: np.array([v[e]]) for k, v in els.props.items()}
        lumped = bool(model.spec.elements[e].lumped) if model.spec is not None else False
        if els.kind[e] == "beam":
            phi = _shear_parameters(p, L, bool(els.timoshenko[e]))
            orient = np.array([lam[1]])
            Kg, Mg, _, _ = el.beam_matrices(xyz[[n1]], xyz[[n2]], orient, p["E"], p["G"], p["A"],
                                            p["Iy"], p["Iz"], p["J"], p["Ay"], p["Az"], p["m"],
                                            p["im"], np.array([bool(els.timoshenko[e])]),
                                            np.array([lumped]))
            return dofs, lam, L, xyz[n1], Kg[0], Mg[0], lumped, phi
        return dofs, lam, L, xyz[n1], None, None, lumped, (0.0, 0.0)

    def add_section(self, name: str, e: int, xi: float, components, label: str) -> list[int]:
        """Section forces of beam ``e`` at ξ = ``xi`` (0 at its first node, 1 at its second)."""
        dofs, lam, L, X1, Kg, Mg, lumped, phi = self._element_data(e)
        els = self.model.elements
        xs = xi * L
        Xs = X1 + xs * lam[0]
        lam6 = _block(lam, 2)
        A = lam6 @ _transport(X1, Xs)                    # global node-1 vector → local face
        D = np.zeros((6, 12)) if lumped else _inertia_to_station(
            xs, L, float(els.props["m"][e]), float(els.props["im"][e]), phi) @ _block(lam, 4)
        out = []
        for comp in components:
            i, sgn = section_sign(comp)
            r = np.zeros(12)
            r[:6] = -sgn * A[i]                          # S = −p1 moved to the station
            bu = r @ Kg
            ba = (np.zeros(12) if lumped else r @ Mg) + sgn * D[i]
            q = self._append(Quantity(f"{name}.{comp}", "section", UNIT_OF[comp], label),
                             (dofs, bu), (dofs, ba))
            rho = sgn * lam6[i]                          # direct loads: q −= ρ·[F; M about Xs]
            self._loads.append(_ElementLoad(q, e, r, True, rho, Xs, xi))
            out.append(q)
        return out

    def add_deflection(self, name: str, e: int, xi: float, components, label: str) -> list[int]:
        """Displacement (global ux, uy, uz) of the axis of beam ``e`` at ξ = ``xi``."""
        dofs, lam, L, _, _, _, _, phi = self._element_data(e)
        field_ = lam.T @ _interpolation(xi, L, *phi)[0:3] @ _block(lam, 4)   # (3, 12) global
        out = []
        for comp in components:
            row = field_[DEFLECTION_COMPONENTS.index(comp)]
            out.append(self._append(Quantity(f"{name}.{comp}", "deflection", "m", label),
                                    (dofs, row)))
        return out

    def add_axial(self, name: str, e: int, label: str) -> int:
        """Axial force N (tension positive) of truss or cable ``e``: T0 + E_eff·A/L·Δ."""
        els = self.model.elements
        n1, n2 = (int(x) for x in els.nodes[e])
        ex = els.axes[e][0]
        k = float(els.props["E_eff"][e] * els.props["A"][e] / els.length[e])
        dofs = np.concatenate([6 * n1 + np.arange(3), 6 * n2 + np.arange(3)])
        q = self._append(Quantity(f"{name}.N", "axial", "N", label), (dofs, k * np.concatenate([-ex, ex])))
        self._q0[q] = float(els.props["tension"][e])
        return q

    def add_spring(self, name: str, e: int, components, rates, label: str) -> list[int]:
        """Forces k_d (u_d(b) − u_d(a)) of two-node spring ``e`` (global directions)."""
        els = self.model.elements
        n1, n2 = (int(x) for x in els.nodes[e])
        out = []
        for comp in components:
            d = NODAL_COMPONENTS.index(comp)
            out.append(self._append(Quantity(f"{name}.{comp}", "spring", UNIT_OF[comp], label),
                                    (np.array([6 * n1 + d, 6 * n2 + d]), rates[d] * np.array([-1.0, 1.0]))))
        return out

    def _residual(self, quantity: Quantity, w_idx: np.ndarray, w_val: np.ndarray) -> int:
        model = self.model
        wv = sp.csr_matrix((w_val, (np.zeros(len(w_idx), int), w_idx)), shape=(1, 6 * model.n_nodes))
        bu = wv @ model.K_full
        ba = wv @ model.M_full
        q = self._append(quantity, (bu.indices.astype(np.int64), bu.data.copy()),
                         (ba.indices.astype(np.int64), ba.data.copy()))
        self._w[q] = (np.asarray(w_idx, np.int64), np.asarray(w_val, float))
        return q

    def add_reaction(self, name: str, row: int, components, fixed, springs, label: str) -> list[int]:
        """Support reactions (force and moment the support exerts on the bridge, global axes)
        at node ``row``: a restrained direction by the nodal residual, a spring direction as
        −k·u."""
        out = []
        T_all = self._unrestrained_map()
        for comp in components:
            d = NODAL_COMPONENTS.index(comp)
            q_name = Quantity(f"{name}.{comp}", "reaction", UNIT_OF[comp], label)
            if fixed[d]:
                col = T_all.getcol(self._unrestrained_col(row, d)).tocoo()
                out.append(self._residual(q_name, col.row.astype(np.int64), col.data))
            else:
                out.append(self._append(q_name, (np.array([6 * row + d]), np.array([-springs[d]]))))
        return out

    def add_link(self, name: str, slave: int, components, label: str) -> list[int]:
        """Force and moment a rigid link exerts on its slave node (global axes, about the
        slave), the links hanging on that slave included."""
        model = self.model
        xyz = model.nodes.xyz
        children = self._link_children()
        tree, stack = [], [slave]
        while stack:
            n = stack.pop()
            tree.append(n)
            stack.extend(children.get(n, []))
        out = []
        for comp in components:
            d = NODAL_COMPONENTS.index(comp)
            idx, val = [], []
            for n in tree:
                row6 = _transport(xyz[n], xyz[slave])[d]       # node n's 6 rows moved to the slave
                nz = np.nonzero(row6)[0]
                idx.extend(6 * n + nz)
                val.extend(row6[nz])
            out.append(self._residual(Quantity(f"{name}.{comp}", "link", UNIT_OF[comp], label),
                                      np.array(idx, np.int64), np.array(val, float)))
        return out

    def stations(self) -> list[tuple[int, float]]:
        """(element row, ξ from its first node) of every section station, in request order,
        each once."""
        seen = dict.fromkeys((ld.element, ld.xi_station) for ld in self._loads if ld.direct)
        return list(seen)

    # -- model helpers ---------------------------------------------------------------------------
    def _link_children(self) -> dict[int, list[int]]:
        spec = self.model.spec
        out: dict[int, list[int]] = {}
        for m, s, _ in spec.rigid_links:
            out.setdefault(self.model.node_index(m), []).append(self.model.node_index(s))
        return out

    def _unrestrained_map(self):
        cached = getattr(self, "_T_all", None)
        if cached is None:
            spec, model = self.model.spec, self.model
            n = model.n_nodes
            links = [(model.node_index(m), model.node_index(s)) for m, s, _ in spec.rigid_links]
            root, _ = resolve_masters(n, links)
            fdm = build_free_dof_map(model.nodes.xyz, np.zeros((n, 6), bool), root)
            col_of = -np.ones(6 * n, np.int64)
            col_of[fdm.free_full] = np.arange(len(fdm.free_full))
            self._T_all, self._col_of = fdm.T.tocsc(), col_of
            cached = self._T_all
        return cached

    def _unrestrained_col(self, row: int, d: int) -> int:
        return int(self._col_of[6 * row + d])

    # -- operators -------------------------------------------------------------------------------
    def finish(self) -> None:
        """Build ``R`` (nq × 3·ndof CSR over [u, v, a]), ``Ru`` (nq × ndof, over u alone: the
        static companion) and ``dead`` (nq,)."""
        model = self.model
        nq, nfull = len(self.quantities), 6 * model.n_nodes
        alpha, beta = model.rayleigh_coefficients

        def rows(parts):
            r = [np.full(len(i), k, np.int64) for k, (i, _) in enumerate(parts)]
            c = [np.asarray(i, np.int64) for i, _ in parts]
            v = [np.asarray(x, float) for _, x in parts]
            if not r:
                return sp.csr_matrix((nq, nfull))
            return sp.csr_matrix((np.concatenate(v), (np.concatenate(r), np.concatenate(c))),
                                 shape=(nq, nfull))

        Bu, Ba = rows(self._bu), rows(self._ba)
        T = model.T.tocsc()
        Ru, Ra = (Bu @ T).tocsr(), (Ba @ T).tocsr()
        self.Ru = Ru
        # damping forces belong to forces only: a displacement (deflection) has no velocity part
        is_force = sp.diags([0.0 if q.kind == "deflection" else 1.0 for q in self.quantities])
        Rv = is_force @ (beta * Ru + alpha * Ra)
        self.R = sp.hstack([Ru, Rv, Ra]).tocsr()
        self.R.eliminate_zeros()
        self.dead = self._dead(Bu, Ba)
        self.finished = True

    def _dead(self, Bu, Ba) -> np.ndarray:
        """Dead-load values: one static solve of self-weight plus the tensions T0 at the ends
        of the trusses and cables that carry them."""
        model = self.model
        n = model.n_nodes
        g_full = np.zeros(6 * n)
        g_full[2::6] = model.gravity                     # the self-weight acts as inertia of +g Z
        f_t0 = np.zeros(6 * n)
        els = model.elements
        for e in np.nonzero(np.isin(els.kind, ("truss", "cable")) & (els.props["tension"] > 0))[0]:
            n1, n2 = (int(x) for x in els.nodes[e])
            t = els.props["tension"][e] * els.axes[e][0]
            f_t0[6 * n1:6 * n1 + 3] += t                 # the stay pulls its ends together
            f_t0[6 * n2:6 * n2 + 3] -= t
        f_free = model.to_free(-(model.M_full @ g_full) + f_t0)
        u_dead = model.to_full(model.static(f_free))
        dead = Bu @ u_dead + Ba @ g_full
        for q, (idx, val) in self._w.items():
            dead[q] -= val @ f_t0[idx]
        for q, t0 in self._q0.items():
            dead[q] += t0
        self.u_dead_full = u_dead
        return np.asarray(dead, float)

    def lane_loads(self, lane) -> "LaneLoads":
        """The load table of ``lane``: for each of its segments the quantities a contact
        there enters, with their coefficients (12 over the segment's DOFs in travel order)."""
        model = self.model
        seg_el = np.asarray(lane.segment_element)
        seg_nodes = np.asarray(lane.segment_nodes)
        nseg = len(seg_el)
        C, Dt, start, vec, mvec = lane.segment_shapes()
        full = np.concatenate([6 * seg_nodes[:, :1] + np.arange(6), 6 * seg_nodes[:, 1:] + np.arange(6)], axis=1)
        per_seg: list[list] = [[] for _ in range(nseg)]
        by_element: dict[int, list[int]] = {}
        for j, e in enumerate(seg_el.tolist()):
            by_element.setdefault(e, []).append(j)
        els = model.elements
        for ld in self._loads:
            for j in by_element.get(ld.element, []):
                same = int(els.nodes[ld.element, 0]) == int(seg_nodes[j, 0])
                coef = ld.r if same else np.concatenate([ld.r[6:], ld.r[:6]])
                before = 1.0 if same else -1.0
                xi_tr = ld.xi_station if same else 1.0 - ld.xi_station
                per_seg[j].append((ld.q, coef, ld.direct, before, xi_tr, ld.rho, ld.station))
        # residual quantities: every segment whose DOFs the weight touches
        for qi, (idx, val) in self._w.items():
            wmap = dict(zip(idx.tolist(), val.tolist()))
            for j in range(nseg):
                coef = np.array([wmap.get(int(k), 0.0) for k in full[j]])
                if np.any(coef):
                    per_seg[j].append((qi, coef, False, 0.0, 0.0, None, None))
        return LaneLoads.build(per_seg, C, Dt, start, vec, mvec)

    def influence(self, lane, s: np.ndarray, offset: float = 0.0) -> np.ndarray:
        """Influence lines (len(s), nq): each quantity's vehicle part under a unit downward
        force at lane position s and lateral offset ``offset`` from the lane's first girder
        line, by reciprocity: one solve K W = R_uᵀ for all quantities, then
        q(s) = −N(s)·W + the unit load's own part (loads in the station's element, loads
        straight into a support)."""
        if not self.finished:
            self.finish()
        s = np.asarray(s, float).reshape(-1)
        W = np.asarray(_static_one_thread(self.model, np.asarray(self.Ru.T.toarray(), float)))
        W = W.reshape(self.model.ndof, -1)
        e = np.full(len(s), float(offset))
        dofs, N, _, _ = lane.shape(s, e)
        Wd = np.where((dofs >= 0)[:, :, None], W[np.maximum(dofs, 0)], 0.0)   # (n, w, nq)
        out = -np.einsum("nw,nwq->nq", N, Wd)
        table = self.lane_loads(lane)
        if not table.empty:
            seg, xi, lam, arm = lane.placements(s, e)
            one = np.ones(1)
            for i in range(len(s)):
                table.add(seg[i:i + 1], xi[i:i + 1], lam[i:i + 1], arm[i:i + 1], one, out[i])
        return out


def _static_one_thread(model, rhs: np.ndarray) -> np.ndarray:
    """model.static(rhs) with one BLAS thread: a solve with hundreds of right-hand sides was
    measured 1-20× slower with two BLAS threads on a busy two-core machine (docs/performance.md,
    "Force outputs"); threadpoolctl is optional, without it the solve is the same."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        return model.static(rhs)
    with threadpool_limits(limits=1, user_api="blas"):
        return model.static(rhs)


@dataclass
class LaneLoads:
    """The load table of one lane (CSR by segment) for :func:`add_contact_loads`."""

    ptr: np.ndarray
    q: np.ndarray
    coef: np.ndarray
    direct: np.ndarray
    before: np.ndarray
    xi_station: np.ndarray
    rho: np.ndarray
    station: np.ndarray
    C: np.ndarray
    Dt: np.ndarray
    start: np.ndarray
    vec: np.ndarray
    mvec: np.ndarray

    @classmethod
    def build(cls, per_seg, C, Dt, start, vec, mvec) -> "LaneLoads":
        ptr = np.zeros(len(per_seg) + 1, np.int64)
        ptr[1:] = np.cumsum([len(x) for x in per_seg])
        flat = [x for lst in per_seg for x in lst]
        n = len(flat)
        return cls(ptr=ptr,
                   q=np.array([x[0] for x in flat], np.int64).reshape(n),
                   coef=np.array([x[1] for x in flat], float).reshape(n, 12),
                   direct=np.array([x[2] for x in flat], np.bool_).reshape(n),
                   before=np.array([x[3] for x in flat], float).reshape(n),
                   xi_station=np.array([x[4] for x in flat], float).reshape(n),
                   rho=np.array([x[5] if x[5] is not None else np.zeros(6) for x in flat], float).reshape(n, 6),
                   station=np.array([x[6] if x[6] is not None else np.zeros(3) for x in flat], float).reshape(n, 3),
                   C=np.ascontiguousarray(C), Dt=np.ascontiguousarray(Dt),
                   start=np.ascontiguousarray(start), vec=np.ascontiguousarray(vec),
                   mvec=np.ascontiguousarray(mvec))

    @property
    def empty(self) -> bool:
        """True if no quantity depends on loads on this lane."""
        return len(self.q) == 0

    def add(self, seg, xi, lam, arm, F, out, F2=None, out2=None) -> None:
        """out[q] += the part of each quantity from contact forces F at placements (seg, xi,
        lam, arm) (:meth:`vbgen.road.lanes.Lane.placements`); with F2, out2 the same for a
        second set of forces at the same places (the static companion's)."""
        two = F2 is not None
        _add_contact_loads(seg, xi, lam, arm, np.asarray(F, float), out,
                           np.asarray(F2, float) if two else np.asarray(F, float),
                           out2 if two else out, two, self.ptr, self.q, self.coef, self.direct,
                           self.before, self.xi_station, self.rho, self.station, self.C,
                           self.Dt, self.start, self.vec, self.mvec)


@njit(cache=True)
def _add_contact_loads(seg, xi, lam, arm, F, out, F2, out2, two, ptr, qix, coef, direct, before,
                       xi_st, rho, station, C, Dt, start, vec, mvec):  # pragma: no cover - compiled
    """The contact forces' part of every quantity: for a unit downward force the consistent
    part λ·coef·n12(ξ, arm) plus, for a station the load has passed, −λ·ρ·(F, M about the
    station) of the point force −Z and its torque −arm·m."""
    n12 = np.empty(12)
    for i in range(seg.shape[0]):
        for p in range(seg.shape[1]):
            j = seg[i, p]
            if j < 0:
                continue
            if ptr[j + 1] == ptr[j]:
                continue
            x = xi[i, p]
            y = arm[i, p]
            w = lam[i, p]
            for c in range(12):
                n12[c] = (C[j, 0, c] + x * (C[j, 1, c] + x * (C[j, 2, c] + x * C[j, 3, c]))
                          + y * (Dt[j, 0, c] + x * Dt[j, 1, c]))
            px = start[j, 0] + x * vec[j, 0]
            py = start[j, 1] + x * vec[j, 1]
            for k in range(ptr[j], ptr[j + 1]):
                s = 0.0
                for c in range(12):
                    s += coef[k, c] * n12[c]
                val = w * s
                if direct[k] and before[k] * (xi_st[k] - x) > 0.0:
                    # unit point force (0, 0, −1)·w at P and torque −w·arm·m; moments about
                    # the station: M = −w·arm·m + (P − S) × (0, 0, −w)
                    dx = px - station[k, 0]
                    dy = py - station[k, 1]
                    mx = -w * y * mvec[j, 0] + dy * (-w)
                    my = -w * y * mvec[j, 1] - dx * (-w)
                    mz = -w * y * mvec[j, 2]
                    val -= rho[k, 2] * (-w) + rho[k, 3] * mx + rho[k, 4] * my + rho[k, 5] * mz
                q = qix[k]
                out[q] += val * F[i]
                if two:
                    out2[q] += val * F2[i]
