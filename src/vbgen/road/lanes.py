"""Lanes: paths over the deck, and the moving-contact shape functions of eqs. (25)–(31).

A lane runs over one or more deck girder lines (node paths joined by beam elements), with
lengths of ground before (``approach``) and after (``exit``) the bridge. Its coordinate s
(m) increases in the direction of travel, s = 0 at the start of the approach
(``docs/conventions.md``). For a contact at s with lateral offset e (left of travel positive,
measured from the lane's first girder line), :meth:`Lane.shape` gives the free bridge DOFs and
the shape vector N with w = N·v_b (the vertical deck displacement under the contact), and its
s-derivatives N', N'' for eqs. (27)–(28). Off the bridge the contact is on the ground
(eqs. 29–31): dofs = −1 and N = 0.

Per element (two nodes P → Q in the direction of travel, length L, ξ = distance from P / L):

* the axis displacement in the element's own axes (x', y', z'): u_x' linear, u_y' and u_z'
  Hermite cubics with the end slopes du_z'/dx' = −θ_y', du_y'/dx' = +θ_z' (Euler–Bernoulli
  kinematics; a Timoshenko element's own shear-deformable cubics, with Φ = 12EI/(G A_s L²));
* its vertical component w_axis = Z·(x' u_x' + y' u_y' + z' u_z');
* torsion: the section rotation, interpolated linearly, moves a point at lateral offset y (left
  of travel) by y·θ·m vertically, m = ((Z × t) × Z)/|Z × t| (t the travel direction); for a
  horizontal element m = t, so w = w_axis + y·θ·t, i.e. +y·rx for travel in +X and −y·rx in −X
  (docs/conventions.md "Lanes and contacts").

The 12 nodal DOFs go to free DOFs through the element's rows of ``model.T`` (restraints and
rigid links), so N is a cubic polynomial in ξ (linear in y) whose coefficients are
precomputed per element. For several girder lines (a three-girder or twin-spine deck) the
contact takes the two girder lines that bracket it, weighted linearly in y, each with its own
torsion term at the offset from it (exact for a rigid cross-section rotation); beyond the
outermost line (up to ``overhang``) the outermost line alone. Duplicate free DOFs (girders
joined by rigid links) are combined.

Public API::

    lanes = build_lanes(model)                 # from model.lanes_node (the bridge's lanes: block)
    dofs, N, dN, d2N = lane.shape(s, e)        # (n, w) each; lane.width == w
    lane.on_bridge(s)                          # bool array
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from numba import njit

from ..errors import InputError, Problem
from ..validate import number, unknown_keys
from ..yamlio import Node

#: Default for how far (m) a contact may be beyond the outermost girder line of its lane.
DEFAULT_OVERHANG = 2.0

_Z = np.array([0.0, 0.0, 1.0])
_LANE_KEYS = {"name", "girders", "nodes", "chain", "elements", "offset", "direction",
              "approach", "exit", "overhang"}
_GIRDER_KEYS = {"nodes", "chain", "elements"}


@dataclass
class _Girder:
    """One girder line of a lane, in the direction of travel (precomputed data)."""

    rows: np.ndarray        # node rows along travel (n+1,)
    elements: list          # element index per segment (−1: imported model, no element)
    stations: np.ndarray    # cumulative length along the line (n+1,), from its first node
    y: float = 0.0          # lateral position (m, left of travel) relative to the first line
    shift: float = 0.0      # longitudinal position of its first node along the first line
    A: np.ndarray = field(default=None, repr=False)      # (n, 4, k) N coefficients of ξ^0..ξ^3
    D: np.ndarray = field(default=None, repr=False)      # (n, 2, k) torsion coefficients of y·ξ^0..1
    cols: np.ndarray = field(default=None, repr=False)   # (n, k) free DOFs, −1 padded
    full: tuple = field(default=None, repr=False)        # (C, Dt) over the 12 full DOFs, p, q


class Lane:
    """A lane over the deck: geometry, shape functions and the ground before and after.

    Attributes: ``name``, ``offset`` (m, lane centre from the first girder line, left of travel
    positive), ``direction`` (+1 along the node order, −1 against it), ``approach``, ``exit``,
    ``bridge_length`` (m along the first girder line), ``length`` (approach + bridge + exit),
    ``width`` (w, columns of the shape arrays), ``overhang``, ``where`` (file, line, key).
    """

    def __init__(self, *, name: str, girders: list[_Girder], offset: float, direction: int,
                 approach: float, exit: float, overhang: float, where: tuple[str, int | None, str]):
        self.name = name
        self.offset = float(offset)
        self.direction = int(direction)
        self.approach = float(approach)
        self.exit = float(exit)
        self.overhang = float(overhang)
        self.where = where
        self.bridge_length = float(girders[0].stations[-1])
        self.length = self.approach + self.bridge_length + self.exit
        order = np.argsort([g.y for g in girders], kind="stable")
        self._girders = [girders[i] for i in order]
        self.girder_y = np.array([g.y for g in self._girders])
        kmax = max(g.cols.shape[1] for g in self._girders)
        self.width = kmax * (2 if len(self._girders) > 1 else 1)
        # flat arrays over all girders for the compiled kernel
        ne = [len(g.rows) - 1 for g in self._girders]
        self._first = np.concatenate([[0], np.cumsum(ne)]).astype(np.int64)
        self._st = np.concatenate([g.stations[:-1] for g in self._girders])
        self._len = np.concatenate([np.diff(g.stations) for g in self._girders])
        self._shift = np.array([g.shift for g in self._girders])
        pad = lambda a, k: np.pad(a, [(0, 0)] * (a.ndim - 1) + [(0, k - a.shape[-1])],  # noqa: E731
                                  constant_values=-1 if a.dtype.kind == "i" else 0)
        self._A = np.ascontiguousarray(np.concatenate([pad(g.A, kmax) for g in self._girders]))
        self._D = np.ascontiguousarray(np.concatenate([pad(g.D, kmax) for g in self._girders]))
        self._cols = np.ascontiguousarray(np.concatenate([pad(g.cols, kmax) for g in self._girders]))
        self._lo = self.girder_y[0] - self.overhang
        self._hi = self.girder_y[-1] + self.overhang
        #: Per segment of the flat girder arrays (the index :meth:`placements` returns): its
        #: element (−1 for an imported model) and its two node rows in the direction of travel.
        self.segment_element = np.concatenate(
            [np.asarray(g.elements, dtype=np.int64) for g in self._girders])
        self.segment_nodes = np.concatenate(
            [np.stack([g.rows[:-1], g.rows[1:]], axis=1) for g in self._girders]).astype(np.int64)

    def __repr__(self) -> str:
        return (f"Lane({self.name!r}, {len(self._girders)} girder line(s), bridge {self.bridge_length:g} m, "
                f"approach {self.approach:g} m, exit {self.exit:g} m, offset {self.offset:g} m, w={self.width})")

    @property
    def girders(self) -> tuple:
        """The girder lines (sorted by lateral position y; the lane's first line has y = 0):
        each with ``rows`` (node rows in travel order), ``elements``, ``stations`` (m along
        it), ``y`` and ``shift``."""
        return tuple(self._girders)

    @property
    def bridge_start(self) -> float:
        """s (m) where the lane enters the bridge."""
        return self.approach

    @property
    def bridge_end(self) -> float:
        """s (m) where the lane leaves the bridge."""
        return self.approach + self.bridge_length

    def on_bridge(self, s: np.ndarray | float) -> np.ndarray:
        """True where s lies between the bridge's ends (inclusive)."""
        x = np.asarray(s, dtype=float) - self.approach   # as in the kernel, so both agree at the ends
        return (x >= 0.0) & (x <= self.bridge_length)

    def check_offsets(self, e: np.ndarray | float) -> None:
        """Raise :class:`InputError` if a lateral offset e (m) is beyond the outermost girder
        line by more than ``overhang`` (the contact would leave the deck)."""
        e = np.atleast_1d(np.asarray(e, dtype=float))
        bad = e[(e < self._lo) | (e > self._hi) | ~np.isfinite(e)]
        if bad.size:
            f, line, key = self.where
            raise InputError(Problem(
                f, line, key,
                f"lane {self.name!r}: a contact at lateral offset e = {bad[0]:g} m leaves the deck "
                f"(girder lines at {self.girder_y.min():g} … {self.girder_y.max():g} m, overhang "
                f"{self.overhang:g} m)",
                "move the lane ('offset') over the deck, or raise 'overhang' if the deck is wider"))

    def shape(self, s: np.ndarray, e: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Free-DOF indices and shape values at contacts (s, e).

        ``s`` (n,) lane coordinates (m); ``e`` (n,) lateral offsets (m) from the first girder
        line, left of travel positive (lane offset + the contact's vehicle-frame y). Returns
        ``dofs`` (n, w) int64 (−1 = unused), ``N``, ``dN`` = ∂N/∂s, ``d2N`` = ∂²N/∂s² (n, w)
        float64. A contact off the bridge has dofs −1 and N = 0 (it is on the ground).
        """
        s = np.asarray(s, dtype=np.float64)
        e = np.asarray(e, dtype=np.float64)
        if s.ndim != 1 or e.shape != s.shape:
            s = np.ascontiguousarray(s).reshape(-1)
            e = np.ascontiguousarray(np.broadcast_to(e, s.shape))
        dofs, N, dN, d2N, bad = _shape_kernel(
            s, e, self.approach, self.bridge_length, self._lo, self._hi, self.width, self.girder_y,
            self._first, self._st, self._len, self._shift, self._A, self._D, self._cols)
        if bad >= 0:
            if not np.isfinite(s[bad]):
                raise ValueError(f"lane {self.name!r}: contact {bad} has position s = {s[bad]}")
            self.check_offsets(e[bad])
        return dofs, N, dN, d2N

    def placements(self, s: np.ndarray, e: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Where contacts (s, e) load the deck: up to two girder segments each.

        Returns ``seg`` (n, 2) int64 (index into :attr:`segment_element` and
        :attr:`segment_nodes`; −1 unused or on the ground), ``xi`` (n, 2) the position along
        the segment from its first node in the direction of travel (0…1), ``lam`` (n, 2) the
        share of the contact's force the segment carries (the linear weights in y of the two
        girder lines that bracket the contact; they sum to 1) and ``arm`` (n, 2) the lateral
        offset of the contact from that girder line (m, left of travel), whose torque the
        segment carries. The same search as :meth:`shape`, so both place a contact alike.
        """
        s = np.ascontiguousarray(np.asarray(s, dtype=np.float64).reshape(-1))
        e = np.ascontiguousarray(np.broadcast_to(np.asarray(e, dtype=np.float64), s.shape))
        return _placement_kernel(s, e, self.approach, self.bridge_length, self._lo, self._hi,
                                 self.girder_y, self._first, self._st, self._len, self._shift)

    def segment_shapes(self) -> tuple[np.ndarray, ...]:
        """Per segment (the order of :meth:`placements`): the shape coefficients over the 12
        full DOFs of its two nodes in travel order, C (nseg, 4, 12) of ξ^0..ξ^3 and Dt
        (nseg, 2, 12) of y·ξ^0..1 (before restraints and links: a load's share on a support
        DOF is there), its first node's position (nseg, 3), the vector to its second (nseg, 3)
        and the horizontal unit m (nseg, 3) whose rotation moves an offset point vertically."""
        C = np.concatenate([g.full[0] for g in self._girders])
        Dt = np.concatenate([g.full[1] for g in self._girders])
        p = np.concatenate([g.full[2] for g in self._girders])
        vec = np.concatenate([g.full[3] for g in self._girders]) - p
        zt = np.cross(_Z, vec)
        m = np.cross(zt, _Z) / np.linalg.norm(zt, axis=1)[:, None]
        return C, Dt, p, vec, m

    def displacement(self, s: np.ndarray, e: np.ndarray, u_free: np.ndarray
                     ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Deck displacement under contacts and its s-derivatives for bridge displacements
        ``u_free``: (N·u, N'·u, N''·u), zero on the ground."""
        dofs, N, dN, d2N = self.shape(s, e)
        u = np.where(dofs >= 0, np.asarray(u_free)[np.maximum(dofs, 0)], 0.0)
        return (N * u).sum(1), (dN * u).sum(1), (d2N * u).sum(1)


# no_cpython_wrapper: a kernel only other kernels call (docs/architecture.md, "Kernels
# only kernels call"); calling it from Python would crash, tests/test_kernel_only.py.
@njit(cache=True, no_cpython_wrapper=True)
def _bracket(yc, gy):  # pragma: no cover - compiled
    """The girder lines (ga, gb) that bracket the lateral position yc and the weight of ga
    (linear in y); one line (ga = gb, weight 1) beyond the outermost ones or on a single line."""
    ng = gy.shape[0]
    if ng == 1 or yc <= gy[0]:
        return 0, 0, 1.0
    if yc >= gy[ng - 1]:
        return ng - 1, ng - 1, 1.0
    gb = 1
    while gy[gb] < yc:
        gb += 1
    ga = gb - 1
    return ga, gb, (gy[gb] - yc) / (gy[gb] - gy[ga])


@njit(cache=True, no_cpython_wrapper=True)
def _segment(xg, lo, hi, st, ln):  # pragma: no cover - compiled
    """(segment, ξ) of distance xg along a girder line whose segments are lo..hi−1: the last
    station ≤ xg (binary search), ξ clamped to the girder's ends."""
    a, b = lo, hi
    while b - a > 1:
        mid = (a + b) // 2
        if st[mid] <= xg:
            a = mid
        else:
            b = mid
    xi = (xg - st[a]) / ln[a]
    if xi < 0.0:
        xi = 0.0
    elif xi > 1.0:
        xi = 1.0
    return a, xi


# Long (~90 lines) on purpose: the per-step contact kernel (also called from coupled/fused.py
# every time step). Its stages (the bracketing girder lines, the element search, the N, N', N''
# sums into de-duplicated DOF slots) share per-contact state (weights, slot count), so one
# compiled loop runs them with no call per stage; splitting it into several kernels would
# also change the sources that fused.py's numba cache depends on (solve/jitdeps).
@njit(cache=True)
def _shape_kernel(s, e, approach, blen, lo_e, hi_e, w, gy, first, st, ln, shift, A, D, cols):  # pragma: no cover
    """dofs, N, dN, d2N for every contact, and the index of the first contact on the bridge
    whose offset is outside [lo_e, hi_e] (−1 if none).

    Compiled, checks included: the runtime calls it every time step for ~50 contacts, and each
    numpy operation on such small arrays costs microseconds.
    """
    n = s.shape[0]
    dofs = np.full((n, w), -1, np.int64)
    N = np.zeros((n, w))
    dN = np.zeros((n, w))
    d2N = np.zeros((n, w))
    bad = -1
    k = cols.shape[1]
    for i in range(n):
        x_i = s[i] - approach
        if x_i != x_i:
            if bad < 0:
                bad = i
            continue
        if not (x_i >= 0.0 and x_i <= blen):
            continue                      # on the ground (eqs. 29–31)
        yc = e[i]
        if not (yc >= lo_e and yc <= hi_e):
            if bad < 0:
                bad = i
            continue
        # the girder lines that bracket yc and their weights (linear in y)
        ga, gb, lam_a = _bracket(yc, gy)
        count = 0
        for pick in range(2):
            if pick == 0:
                g, lam = ga, lam_a
            else:
                if gb == ga:
                    break
                g, lam = gb, 1.0 - lam_a
            if lam == 0.0:
                continue
            j, xi = _segment(x_i - shift[g], first[g], first[g + 1], st, ln)
            L = ln[j]
            yy = yc - gy[g]
            xi2 = xi * xi
            for q in range(k):
                col = cols[j, q]
                if col < 0:
                    break
                n0 = A[j, 0, q] + xi * A[j, 1, q] + xi2 * A[j, 2, q] + xi2 * xi * A[j, 3, q] \
                    + yy * (D[j, 0, q] + xi * D[j, 1, q])
                n1 = (A[j, 1, q] + 2.0 * xi * A[j, 2, q] + 3.0 * xi2 * A[j, 3, q] + yy * D[j, 1, q]) / L
                n2 = (2.0 * A[j, 2, q] + 6.0 * xi * A[j, 3, q]) / (L * L)
                slot = -1
                for p in range(count):
                    if dofs[i, p] == col:
                        slot = p
                        break
                if slot < 0:
                    slot = count
                    dofs[i, slot] = col
                    count += 1
                N[i, slot] += lam * n0
                dN[i, slot] += lam * n1
                d2N[i, slot] += lam * n2
    return dofs, N, dN, d2N, bad


@njit(cache=True)
def _placement_kernel(s, e, approach, blen, lo_e, hi_e, gy, first, st, ln, shift
                      ):  # pragma: no cover - compiled
    """seg, xi, lam, arm of every contact (see :meth:`Lane.placements`); the bracketing
    lines and the element search are those of :func:`_shape_kernel`."""
    n = s.shape[0]
    seg = np.full((n, 2), -1, np.int64)
    xis = np.zeros((n, 2))
    lams = np.zeros((n, 2))
    arms = np.zeros((n, 2))
    for i in range(n):
        x_i = s[i] - approach
        if not (x_i >= 0.0 and x_i <= blen):
            continue
        yc = e[i]
        if not (yc >= lo_e and yc <= hi_e):
            continue
        ga, gb, lam_a = _bracket(yc, gy)
        for pick in range(2):
            if pick == 0:
                g, lam = ga, lam_a
            else:
                if gb == ga:
                    break
                g, lam = gb, 1.0 - lam_a
            if lam == 0.0:
                continue
            a, xi = _segment(x_i - shift[g], first[g], first[g + 1], st, ln)
            seg[i, pick] = a
            xis[i, pick] = xi
            lams[i, pick] = lam
            arms[i, pick] = yc - gy[g]
    return seg, xis, lams, arms


# ---------------------------------------------------------------------------------------------
# Construction
# ---------------------------------------------------------------------------------------------


def _bending_basis(phi: np.ndarray) -> tuple[np.ndarray, ...]:
    """Monomial coefficients (ne, 4) in ξ of the four bending shape functions (end values and
    end slopes/L) of a beam whose shear parameter is Φ = 12EI/(G A_s L²): the homogeneous
    solution of Timoshenko's beam, the cubic Hermite functions at Φ = 0 (Euler–Bernoulli)."""
    phi = np.asarray(phi, float)[:, None]
    d = 1.0 + phi
    one = np.ones_like(phi)
    zero = np.zeros_like(phi)
    H1 = np.concatenate([1.0 + phi, -phi, -3.0 * one, 2.0 * one], axis=1) / d
    H2 = np.concatenate([zero, 1.0 + phi / 2, -2.0 - phi / 2, one], axis=1) / d
    H3 = np.concatenate([zero, phi, 3.0 * one, -2.0 * one], axis=1) / d
    H4 = np.concatenate([zero, -phi / 2, -1.0 + phi / 2, one], axis=1) / d
    return H1, H2, H3, H4


def _element_coefficients(p: np.ndarray, q: np.ndarray, axes: np.ndarray,
                          phi_y: np.ndarray | None = None, phi_z: np.ndarray | None = None
                          ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Coefficients of w(ξ, y) in the 12 full DOFs (u_P, θ_P, u_Q, θ_Q) of each element.

    ``p``, ``q`` (ne, 3) the travel-order node positions, ``axes`` (ne, 3, 3) rows x', y', z' of
    each element (its own orientation; x' may point against travel); ``phi_y``, ``phi_z`` the
    shear parameters of bending in x'–y' and x'–z' (zero, the default: Euler–Bernoulli), so
    a Timoshenko element's load and kinematics use its own displacement field. Returns C
    (ne, 4, 12) for ξ^0..ξ^3, Dt (ne, 2, 12) for y·ξ^0..1, and L (ne,).
    """
    d = q - p
    L = np.linalg.norm(d, axis=1)
    t = d / L[:, None]
    ex, ey, ez = axes[:, 0], axes[:, 1], axes[:, 2]
    sign = np.where(np.einsum("ij,ij->i", ex, t) > 0, 1.0, -1.0)   # d/d(travel) = sign · d/dx'
    a, b, c = ex[:, 2], ey[:, 2], ez[:, 2]                            # Z in local axes
    # bending bases in ξ as monomial coefficients (ξ^0..ξ^3), per element, and the linear pair
    ne = len(L)
    Hy = _bending_basis(np.zeros(ne) if phi_y is None else phi_y)
    Hz = _bending_basis(np.zeros(ne) if phi_z is None else phi_z)
    l0 = np.array([1.0, -1.0, 0.0, 0.0])
    l1 = np.array([0.0, 1.0, 0.0, 0.0])
    o = lambda f, h, v: f[:, None, None] * h[None, :, None] * v[:, None, :]  # noqa: E731
    oe = lambda f, h, v: f[:, None, None] * h[:, :, None] * v[:, None, :]  # noqa: E731  (h per element)
    sl = sign * L
    C = np.zeros((ne, 4, 12))
    # axial component, linear
    C[:, :, 0:3] += o(a, l0, ex)
    C[:, :, 6:9] += o(a, l1, ex)
    # u_y' (bending in x'–y'), slope along travel = sign·θ_z'
    C[:, :, 0:3] += oe(b, Hy[0], ey)
    C[:, :, 3:6] += oe(b * sl, Hy[1], ez)
    C[:, :, 6:9] += oe(b, Hy[2], ey)
    C[:, :, 9:12] += oe(b * sl, Hy[3], ez)
    # u_z' (bending in x'–z'), slope along travel = −sign·θ_y'
    C[:, :, 0:3] += oe(c, Hz[0], ez)
    C[:, :, 3:6] -= oe(c * sl, Hz[1], ey)
    C[:, :, 6:9] += oe(c, Hz[2], ez)
    C[:, :, 9:12] -= oe(c * sl, Hz[3], ey)
    # torsion: w = y·θ(ξ)·m, θ linear, m = ((Z × t) × Z)/|Z × t|
    zt = np.cross(_Z, t)
    m = np.cross(zt, _Z) / np.linalg.norm(zt, axis=1)[:, None]
    Dt = np.zeros((len(L), 2, 12))
    Dt[:, 0, 3:6] = m
    Dt[:, 1, 3:6] = -m
    Dt[:, 1, 9:12] = m
    return C, Dt, L


def _default_axes(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Axes (ne, 3, 3) of segments without an element (imported model): x' along, y' horizontal."""
    ex = (q - p) / np.linalg.norm(q - p, axis=1)[:, None]
    ey = np.cross(_Z, ex)
    ey /= np.linalg.norm(ey, axis=1)[:, None]
    return np.stack([ex, ey, np.cross(ex, ey)], axis=1)


def L_of(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Lengths of the segments p → q."""
    return np.linalg.norm(q - p, axis=1)


def _shear_parameters(model, els: np.ndarray, L: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Φ_y = 12 E Iz/(G Ay L²) and Φ_z = 12 E Iy/(G Az L²) of the girder's elements (zero for
    Euler–Bernoulli beams and for imported models), as the element matrices use them."""
    ne = len(els)
    phi_y, phi_z = np.zeros(ne), np.zeros(ne)
    table = model.elements
    if len(table) == 0 or not hasattr(table, "timoshenko"):
        return phi_y, phi_z
    e = np.maximum(els, 0)
    pr = table.props
    timo = (els >= 0) & np.asarray(table.timoshenko, bool)[e]
    if not timo.any() or not all(k in pr for k in ("E", "G", "Iy", "Iz", "Ay", "Az")):
        return phi_y, phi_z
    E, G, Iy, Iz, Ay, Az = (np.asarray(pr[k], float)[e] for k in ("E", "G", "Iy", "Iz", "Ay", "Az"))
    with np.errstate(divide="ignore", invalid="ignore"):
        py = np.where(timo & (Iz > 0) & (Ay > 0), 12 * E * Iz / (G * Ay * L**2), 0.0)
        pz = np.where(timo & (Iy > 0) & (Az > 0), 12 * E * Iy / (G * Az * L**2), 0.0)
    return np.nan_to_num(py), np.nan_to_num(pz)


def _girder_data(model, rows: list[int], elements: list[int]) -> _Girder:
    """Per-element shape coefficients of one girder line over the free DOFs (vectorised)."""
    xyz = model.nodes.xyz
    rows_a = np.asarray(rows, dtype=np.int64)
    els = np.asarray(elements, dtype=np.int64)
    p, q = xyz[rows_a[:-1]], xyz[rows_a[1:]]
    ne = len(els)
    axes = model.elements.axes[np.maximum(els, 0)] if len(model.elements) else np.zeros((ne, 3, 3))
    if np.any(els < 0):
        axes = np.where((els < 0)[:, None, None], _default_axes(p, q), axes)
    C, Dt, L = _element_coefficients(p, q, axes, *_shear_parameters(model, els, L_of(p, q)))
    # coefficients over full DOFs → over free DOFs, all elements at once: S (6·ne, 6n) @ T
    full = np.concatenate([6 * rows_a[:-1, None] + np.arange(6), 6 * rows_a[1:, None] + np.arange(6)], axis=1)
    coef = np.concatenate([C, Dt], axis=1)                           # (ne, 6, 12)
    r_idx = np.broadcast_to(np.arange(6 * ne).reshape(ne, 6, 1), coef.shape)
    c_idx = np.broadcast_to(full[:, None, :], coef.shape)
    S = sp.csr_matrix((coef.ravel(), (r_idx.ravel(), c_idx.ravel())), shape=(6 * ne, model.T.shape[0]))
    R = (S @ model.T).tocoo()
    # 64-bit: scipy's 32-bit indices would overflow the (element, column) keys below on a
    # model of a million free DOFs
    row, col, val = R.row.astype(np.int64), R.col.astype(np.int64), R.data
    elem, part = row // 6, row % 6
    # drop free DOFs that do not move the contact vertically (e.g. ux, uy, rz of a level
    # deck): they would only widen every per-step block
    scale = np.zeros(ne)
    np.maximum.at(scale, elem, np.abs(val))
    key = elem * model.T.shape[1] + col
    big = np.abs(val) > 1e-13 * scale[elem]
    kept_keys = np.unique(key[big])                                  # sorted by (elem, col)
    k_elem = kept_keys // model.T.shape[1]
    first = np.searchsorted(k_elem, np.arange(ne))
    slot_of_key = np.arange(len(kept_keys)) - first[k_elem]
    kmax = max(1, int(slot_of_key.max(initial=-1)) + 1)
    cols = np.full((ne, kmax), -1, np.int64)
    cols[k_elem, slot_of_key] = kept_keys % model.T.shape[1]
    pos = np.searchsorted(kept_keys, key)
    ok = (pos < len(kept_keys)) & (kept_keys[np.minimum(pos, len(kept_keys) - 1)] == key)
    coef_free = np.zeros((ne, 6, kmax))
    np.add.at(coef_free, (elem[ok], part[ok], slot_of_key[pos[ok]]), val[ok])
    stations = np.concatenate([[0.0], np.cumsum(L)])
    return _Girder(rows=rows_a, elements=list(elements), stations=stations,
                   A=coef_free[:, :4], D=coef_free[:, 4:], cols=cols, full=(C, Dt, p, q))


def build_lanes(model, node: Node | None = None) -> list[Lane]:
    """The lanes of a bridge model, from ``node`` or the model's ``lanes:`` block.

    Every mistake (unknown node, nodes not joined by a deck beam, a lane offset beyond the
    outermost girder, non-parallel girder lines, bad values) is one Problem (file, line, key,
    fix); all are raised together as an :class:`InputError`. No ``lanes:`` block → ``[]``.
    """
    node = node if node is not None else getattr(model, "lanes_node", None)
    if node is None:
        return []
    problems: list[Problem] = []
    if not node.is_list():
        raise InputError(node.problem("'lanes' must be a list of lanes",
                                      "write lanes: [{name: lane1, nodes: [1, 2, 3], offset: 0.0}]"))
    segments = _segment_index(model)
    lanes: list[Lane] = []
    names: set[str] = set()
    for item in node.elements():
        lane = _parse_lane(item, model, segments, problems)
        if lane is not None:
            if lane.name in names:
                problems.append(item.problem(f"lane name {lane.name!r} is used twice",
                                             "give every lane a unique name", key="name"))
            names.add(lane.name)
            lanes.append(lane)
    if problems:
        raise InputError(problems)
    return lanes


def lane_by_name(lanes: list[Lane], name: str) -> Lane:
    """The lane called ``name`` (KeyError listing the names otherwise)."""
    for lane in lanes:
        if lane.name == name:
            return lane
    raise KeyError(f"no lane {name!r}; lanes: {', '.join(l.name for l in lanes) or '(none)'}")


def _segment_index(model) -> dict[tuple[int, int], int]:
    """(node row a, node row b) → beam element index, both orders; for imported models {}."""
    els = model.elements
    out: dict[tuple[int, int], int] = {}
    if len(els) == 0:
        return out
    beams = np.nonzero(els.kind == "beam")[0]
    deck_flagged = bool(np.any(els.deck[beams])) if len(beams) else False
    for e in beams:
        if deck_flagged and not els.deck[e]:
            out.setdefault(("nondeck",) + tuple(sorted(map(int, els.nodes[e]))), int(e))
            continue
        a, b = map(int, els.nodes[e])
        out.setdefault((a, b), int(e))
        out.setdefault((b, a), int(e))
    return out


def _path_rows(spec: Node, key_node: Node, model, segments, problems: list[Problem]
               ) -> tuple[list[int], list[int]] | None:
    """Node rows and element indices of one girder line given by nodes / chain / elements."""
    keys = [k for k in ("nodes", "chain", "elements") if spec.has(k)]
    if len(keys) != 1:
        problems.append(key_node.problem(
            "a girder line needs exactly one of 'nodes', 'chain' or 'elements'",
            "write nodes: [1, 2, 3] (node ids in order), chain: [1, 21] or elements: <element id>"))
        return None
    key = keys[0]
    sub = spec[key]
    imported = len(model.elements) == 0
    if key == "elements":
        rows = _rows_of_elements(sub, model, imported, problems)
    else:
        rows = _rows_of_nodes(key, sub, model, problems)
    if rows is None:
        return None
    elements = _path_elements(rows, sub, model, segments, imported, problems)
    if elements is None:
        return None
    return rows, elements


def _rows_of_elements(sub: Node, model, imported: bool, problems: list[Problem]) -> list[int] | None:
    """Node rows, in path order, of the element list ``elements: <id>`` (ids ``<id>``,
    ``<id>.1``, ``<id>.2``…), which must form one path."""
    if imported:
        problems.append(sub.problem("an imported model has no elements to name",
                                    "give the girder line as nodes: [ids in order]"))
        return None
    name = str(sub.value)
    ids = model.elements.ids
    idx = [i for i, eid in enumerate(ids) if eid == name or str(eid).startswith(name + ".")]
    if not idx:
        problems.append(sub.problem(f"no element {name!r} (nor {name}.1, {name}.2, …)",
                                    "give the id of the deck element list in 'elements:'"))
        return None
    nodes = model.elements.nodes
    rows = [int(nodes[idx[0], 0]), int(nodes[idx[0], 1])]
    for n_e, i in enumerate(idx[1:], 1):
        a, b = map(int, nodes[i])
        if a == rows[-1]:
            rows.append(b)
        elif b == rows[-1]:
            rows.append(a)
        elif n_e == 1 and a == rows[0] or n_e == 1 and b == rows[0]:
            rows = [rows[1], rows[0], b if a == rows[0] else a]
        else:
            problems.append(sub.problem(f"the elements of {name!r} do not form one path "
                                        f"(element {ids[i]} does not continue it)",
                                        "list the girder line's nodes in order with 'nodes:'"))
            return None
    return rows


def _rows_of_nodes(key: str, sub: Node, model, problems: list[Problem]) -> list[int] | None:
    """Node rows of ``nodes: [ids in order]`` or ``chain: [first, last]`` (integer ids)."""
    v = sub.value
    if key == "chain":
        if not (isinstance(v, list) and len(v) == 2 and all(isinstance(x, int) and not isinstance(x, bool)
                                                            for x in v) and v[0] != v[1]):
            problems.append(sub.problem("'chain' must be [first, last] integer node ids",
                                        "write chain: [1, 21]"))
            return None
        step = 1 if v[1] > v[0] else -1
        if abs(v[1] - v[0]) + 1 > model.n_nodes:   # checked before the range is made
            problems.append(sub.problem(
                f"'chain' [{v[0]}, {v[1]}] names {abs(v[1] - v[0]) + 1:g} node ids, but the "
                f"model has {model.n_nodes} nodes", "give the first and last node ids of the "
                "girder line (every id between them must be a node)"))
            return None
        ids_ = list(range(v[0], v[1] + step, step))
    else:
        if not (isinstance(v, list) and len(v) >= 2
                and all((isinstance(x, (int, str)) and not isinstance(x, bool)) for x in v)):
            problems.append(sub.problem("'nodes' must be a list of at least 2 node ids in order",
                                        "write nodes: [1, 2, 3]"))
            return None
        ids_ = list(v)
    rows = []
    for nid in ids_:
        try:
            rows.append(model.node_index(nid))
        except KeyError:
            problems.append(sub.problem(f"node {nid!r} is not defined in the bridge",
                                        "use node ids from the bridge's 'nodes:'"))
            return None
    return rows


def _path_elements(rows: list[int], sub: Node, model, segments, imported: bool,
                   problems: list[Problem]) -> list[int] | None:
    """The deck beam joining each consecutive pair of ``rows`` (−1 for an imported model,
    which only needs the nodes distinct)."""
    elements: list[int] = []
    for a, b in zip(rows[:-1], rows[1:]):
        if imported:
            elements.append(-1)
            if a == b:
                problems.append(sub.problem("consecutive nodes of a girder line coincide",
                                            "list distinct nodes"))
                return None
            continue
        e = segments.get((a, b))
        if e is None:
            ida, idb = model.nodes.ids[a], model.nodes.ids[b]
            flagged = ("nondeck",) + tuple(sorted((a, b))) in segments
            why = "is not a deck element" if flagged else "no beam element joins them"
            fix = ("mark that beam 'deck: true' in the bridge file" if flagged
                   else "list consecutive deck nodes joined by beam elements")
            problems.append(sub.problem(f"the lane leaves the deck between nodes {ida!r} and {idb!r}: {why}", fix))
            return None
        elements.append(e)
    return elements


def _parse_lane(item: Node, model, segments, problems: list[Problem]) -> Lane | None:
    """One entry of ``lanes:`` → a :class:`Lane` (None after a problem, which is recorded)."""
    if not item.is_map():
        problems.append(item.problem("a lane must be a mapping",
                                     "write {name: lane1, nodes: [1, 2, 3], offset: 0.0}"))
        return None
    n_before = len(problems)
    unknown_keys(item, _LANE_KEYS, problems, "a lane")
    name_node = item.get("name")
    if name_node is None or not isinstance(name_node.value, (str, int)) or isinstance(name_node.value, bool):
        problems.append(item.problem("a lane needs a 'name'", "add name: lane1"))
        name = None
    else:
        name = str(name_node.value)
    offset = number(item, "offset", problems, default=0.0, unit="m")
    approach = number(item, "approach", problems, nonneg=True, default=0.0, unit="m")
    exit_ = number(item, "exit", problems, nonneg=True, default=0.0, unit="m")
    overhang = number(item, "overhang", problems, nonneg=True, default=DEFAULT_OVERHANG, unit="m")
    direction = _lane_direction(item, problems)
    paths = []
    for spec, where in _girder_lines(item, problems):
        res = _path_rows(spec, where, model, segments, problems)
        if res is not None:
            rows, els = res
            if direction < 0:
                rows, els = rows[::-1], els[::-1]
            paths.append((rows, els, where))
    if len(problems) > n_before or not paths:
        return None
    girders = [_girder_data(model, rows, els) for rows, els, _ in paths]
    if not _place_girders(model, girders, [where for _, _, where in paths], problems):
        return None
    if not _offset_on_deck(item, girders, offset, overhang, problems):
        return None
    return Lane(name=name, girders=girders, offset=offset, direction=direction, approach=approach,
                exit=exit_, overhang=overhang, where=(item.file, item.line, item.path))


def _lane_direction(item: Node, problems: list[Problem]) -> int:
    """+1 (travel along the node order, the default) or −1 (against it)."""
    dnode = item.get("direction")
    if dnode is None:
        return 1
    if dnode.value not in (1, -1) or isinstance(dnode.value, bool):
        problems.append(item.problem(f"'direction' must be 1 or -1, got {dnode.value!r}",
                                     "write direction: 1 (along the node order) or -1 (against it)",
                                     key="direction"))
        return 1
    return int(dnode.value)


def _girder_lines(item: Node, problems: list[Problem]) -> list[tuple[Node, Node]]:
    """(mapping with nodes/chain/elements, node to report at) of each girder line of a lane:
    the entries of ``girders:``, or the lane itself."""
    direct = [k for k in _GIRDER_KEYS if item.has(k)]
    lines: list[tuple[Node, Node]] = []
    if item.has("girders"):
        if direct:
            problems.append(item.problem("give either 'girders' or one of nodes/chain/elements",
                                         "move the node list into 'girders:'", key="girders"))
        g = item["girders"]
        if not g.is_list() or not g.value:
            problems.append(g.problem("'girders' must be a non-empty list of girder lines",
                                      "write girders: [{chain: [1, 21]}, {chain: [101, 121]}]"))
        else:
            for gl in g.elements():
                if not gl.is_map():
                    problems.append(gl.problem("a girder line must be a mapping",
                                               "write {nodes: [1, 2, 3]} or {chain: [1, 21]}"))
                    continue
                unknown_keys(gl, _GIRDER_KEYS, problems, "a girder line")
                lines.append((gl, gl))
    elif direct:
        lines.append((item, item))
    else:
        problems.append(item.problem("a lane needs the deck girder line(s) it runs over",
                                     "add nodes: [ids in order], chain: [first, last], elements: <id> "
                                     "or girders: [...]"))
    return lines


def _place_girders(model, girders: list[_Girder], wheres: list[Node], problems: list[Problem]) -> bool:
    """Set the lateral position ``y`` and longitudinal ``shift`` of each girder line after the
    first, relative to the first at its first node; False (a problem recorded) unless the
    lines are straight, parallel and span the same stretch of deck."""
    xyz = model.nodes.xyz
    ref = girders[0]
    p0 = xyz[ref.rows[0]]
    t0 = xyz[ref.rows[1]] - p0
    t0[2] = 0.0
    t0 /= np.linalg.norm(t0)
    n0 = np.cross(_Z, t0)
    tol = 1e-6 * max(1.0, ref.stations[-1])
    for g, where in zip(girders[1:], wheres[1:]):
        pts = xyz[g.rows] - p0
        g.y = float(pts[0] @ n0)
        g.shift = float(pts[0] @ t0)
        along = pts @ t0
        lat = pts @ n0
        straight = np.allclose(lat, g.y, atol=1e-3 * max(1.0, abs(g.y)) + tol) and \
            np.allclose(along - g.shift, g.stations, atol=tol + 1e-6 * g.stations[-1])
        ends = abs(g.shift) <= 1e-3 * ref.stations[-1] + 1e-6 and \
            abs(g.shift + g.stations[-1] - ref.stations[-1]) <= 1e-3 * ref.stations[-1] + 1e-6
        ref_pts = xyz[ref.rows] - p0
        ref_straight = np.allclose(ref_pts @ n0, 0.0, atol=tol + 1e-3)
        if not (straight and ref_straight):
            problems.append(where.problem(
                "the girder lines of a multi-girder lane must be straight and parallel",
                "give one lane per straight stretch, or a single girder line (torsion carries the offset)"))
            return False
        if not ends:
            problems.append(where.problem(
                "this girder line does not start and end with the lane's first girder line",
                "give girder lines that span the same stretch of deck"))
            return False
    return True


def _offset_on_deck(item: Node, girders: list[_Girder], offset: float, overhang: float,
                    problems: list[Problem]) -> bool:
    """False (a problem recorded) if two girder lines share a lateral position or the lane's
    offset lies beyond the outermost line by more than ``overhang``."""
    ys = [g.y for g in girders]
    if len(set(round(y, 9) for y in ys)) != len(ys):
        problems.append(item.problem("two girder lines of the lane lie at the same lateral position",
                                     "list each girder line once", key="girders"))
        return False
    if not (min(ys) - overhang <= offset <= max(ys) + overhang):
        problems.append(item.problem(
            f"lane offset {offset:g} m is beyond the outermost girder line ({min(ys):g} … {max(ys):g} m "
            f"from the first line) by more than overhang = {overhang:g} m: the lane leaves the deck",
            "give an offset over the deck (left of travel positive) or raise 'overhang'", key="offset"))
        return False
    return True
