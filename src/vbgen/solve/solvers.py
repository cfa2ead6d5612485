"""Linear solvers for the coupled vehicle–bridge system of one time step.

Every step of the integrator solves (docs/architecture.md, "Coupled step and linear solvers")::

    [ A_b + Σ P_i D_i P_iᵀ    P_i B_i ] [x_b  ]   [r_b  ]
    [ C_i P_iᵀ               A_vv,i  ] [x_v,i] = [r_v,i]      for every vehicle i

with ``A_b = cM·Mb + cC·Cb + cK·Kb`` (sparse, constant for a fixed step), ``A_vv,i`` the dense
effective matrix of vehicle i (constant), and per step the small dense blocks ``D_i`` (ΔA_bb),
``B_i`` (A_bv) and ``C_i`` (A_vb) on the bridge DOFs ``dofs_i`` under the vehicle's contacts
(``P_i`` scatters them). A :class:`CouplingBlock` carries one vehicle's blocks.

Three solvers share one interface (:class:`LinearSolver`: ``setup`` once, ``solve`` per step):

(a) :class:`ReferenceSolver` assembles the whole sparse matrix every step (COO → CSC) and
    factorises it with SuperLU. Simple and obviously right; the yardstick for the others.
(b) :class:`FastSolver` (default) factorises A_b once. Each vehicle is condensed exactly
    (A_vv is constant, its inverse precomputed), which leaves a correction of the bridge matrix
    ``P S Pᵀ`` supported on the m contact DOFs (S = Σ D_i − B_i A_vv⁻¹ C_i, rank ≤ m). By
    Woodbury, with y = A_b⁻¹ r̃ and G = (A_b⁻¹)_UU::

        (I + S G) w = S y_U,      x_b = A_b⁻¹ (r̃ − P w)

    with G = (A_b⁻¹)_DD precomputed once for the DOFs D a lane can touch. The correction never
    needs a second solve: with A_b's LU factors (:mod:`vbgen.solve.sparse_lu`) y_U comes from
    a back substitution over the rows U reaches, and the load −P w enters the forward
    substitution over the columns U reaches, before the one whole back substitution. A step
    costs one triangular solve pair, two partial ones and a k×k dense solve (k = contacts).
(c) :class:`ModalSolver` reduces the bridge to its lowest N mass-normalised modes Φ (Galerkin:
    x_b = Φ η) and couples the vehicles through Φ[dofs_i]; it converges to (a) as N grows.

The solvers know nothing of vehicles, lanes or integrators (OpenSees style): they see sparse
matrices, dense blocks and right-hand sides. Each keeps a split of its time (``timers``) for
the benchmark.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numba import njit

from .sparse_lu import SparseLU, is_symmetric

__all__ = [
    "CouplingBlock",
    "PackedBlocks",
    "LinearSolver",
    "ReferenceSolver",
    "FastSolver",
    "ModalSolver",
    "make_solver",
    "SOLVERS",
]


@dataclass
class CouplingBlock:
    """One vehicle's coupled blocks for one step, on its bridge DOFs ``dofs`` (unique, int64).

    ``D`` (m, m) adds to the bridge matrix (ΔA_bb), ``B`` (m, nv) is the bridge–vehicle block
    A_bv and ``C`` (nv, m) the vehicle–bridge block A_vb. A vehicle with every contact on the
    ground has m = 0.
    """

    dofs: np.ndarray
    D: np.ndarray
    B: np.ndarray
    C: np.ndarray
    #: Optional (m, k) factor with D and B in its column space (D = L·Dq, B = L·Bq): the
    #: contacts' scattered shape vectors Nᵀ, k = contacts on the bridge. With it the fast solver
    #: works with a k×k (not m×m) Woodbury system: the correction has rank ≤ contacts.
    L: np.ndarray | None = None

    @classmethod
    def empty(cls, nv: int) -> "CouplingBlock":
        """A block for a vehicle that touches no bridge DOF."""
        return cls(np.zeros(0, np.int64), np.zeros((0, 0)), np.zeros((0, nv)), np.zeros((nv, 0)))


@dataclass
class PackedBlocks:
    """The active vehicles' :class:`CouplingBlock` data in flat arrays, for
    :meth:`LinearSolver.solve_packed` (one compiled pass over all vehicles instead of one object
    per vehicle). ``vidx`` are the active vehicles' indices (ascending), ``m_sz``/``k_sz`` their
    numbers of bridge DOFs and contacts on the bridge; ``dofs`` (Σm) and the C-ordered
    ``D`` (Σm²), ``B`` (Σm·nv), ``C`` (Σnv·m), ``L`` (Σm·k) are concatenated in that order."""

    vidx: np.ndarray
    m_sz: np.ndarray
    k_sz: np.ndarray
    dofs: np.ndarray
    D: np.ndarray
    B: np.ndarray
    C: np.ndarray
    L: np.ndarray

    @classmethod
    def from_blocks(cls, blocks, active=None) -> "PackedBlocks":
        """Pack the blocks of vehicles ``active`` (default: those touching the bridge; each
        must carry its factor L)."""
        if active is None:
            active = [i for i, b in enumerate(blocks) if len(b.dofs)]
        blk = [blocks[i] for i in active]
        if not blk:
            z = np.zeros(0)
            e = np.zeros(0, np.int64)
            return cls(e, e, e, e, z, z, z, z)
        return cls(np.asarray(active, np.int64),
                   np.array([len(b.dofs) for b in blk], np.int64),
                   np.array([b.L.shape[1] for b in blk], np.int64),
                   np.concatenate([np.asarray(b.dofs, np.int64) for b in blk]),
                   np.concatenate([_c(b.D).ravel() for b in blk]),
                   np.concatenate([_c(b.B).ravel() for b in blk]),
                   np.concatenate([_c(b.C).ravel() for b in blk]),
                   np.concatenate([_c(b.L).ravel() for b in blk]))

    def blocks(self, nv) -> list:
        """Back to one :class:`CouplingBlock` per vehicle (``nv``: every vehicle's DOF count)."""
        out = [CouplingBlock.empty(int(n)) for n in nv]
        at = oD = oB = oC = oL = 0
        for i, m, k in zip(self.vidx, self.m_sz, self.k_sz):
            n = int(nv[i])
            out[i] = CouplingBlock(self.dofs[at: at + m],
                                   self.D[oD: oD + m * m].reshape(m, m),
                                   self.B[oB: oB + m * n].reshape(m, n),
                                   self.C[oC: oC + n * m].reshape(n, m),
                                   self.L[oL: oL + m * k].reshape(m, k))
            at += m
            oD += m * m
            oB += m * n
            oC += n * m
            oL += m * k
        return out


@dataclass
class Timers:
    """Wall-clock split of a solver's work (seconds) and how many steps it solved."""

    factor: float = 0.0
    solve: float = 0.0
    dense: float = 0.0
    assemble: float = 0.0
    precompute: float = 0.0     # G at set-up (``prepare``)
    moves: float = 0.0          # G during the steps: its window moved, or DOFs added to it
    partial: float = 0.0
    steps: int = 0
    second_solves: int = 0
    window_moves: int = 0

    def as_dict(self) -> dict:
        """The timers as a plain dict."""
        return dict(self.__dict__)


class LinearSolver:
    """The interface: ``setup`` once per (matrices, step size), then ``solve`` every step.

    ``setup(Mb, Cb, Kb, coefficients, vehicle_matrices)`` receives the bridge's sparse M, C, K,
    the integrator's (cM, cC, cK) and one dense effective matrix A_vv per vehicle. ``solve``
    takes one :class:`CouplingBlock` per vehicle, the bridge right-hand side and one vehicle
    right-hand side per vehicle, and returns (x_b, [x_v]).
    """

    name = "abstract"

    def __init__(self) -> None:
        self.timers = Timers()
        self.n = 0
        self.A_vv: list[np.ndarray] = []

    # -- shared set-up ----------------------------------------------------------------------
    def setup(self, Mb, Cb, Kb, coefficients, vehicle_matrices) -> None:
        """Store the bridge matrices and vehicle effective matrices; form A_b."""
        cM, cC, cK = (float(c) for c in coefficients)
        self.Mb, self.Cb, self.Kb = (sp.csc_matrix(m) for m in (Mb, Cb, Kb))
        self.coefficients = (cM, cC, cK)
        self.n = self.Mb.shape[0]
        self.A_b = sp.csc_matrix(cM * self.Mb + cC * self.Cb + cK * self.Kb)
        self.A_vv = [np.array(a, dtype=float) for a in vehicle_matrices]
        self._Cb_csr = self.Cb.tocsr()  # row-major: the faster mat-vec for the history product
        self._setup()

    def _setup(self) -> None:  # pragma: no cover - overridden
        raise NotImplementedError

    def set_vehicle_matrix(self, i: int, A) -> None:
        """Replace vehicle i's effective matrix A_vv (a tyre leaving or touching the road,
        docs/contact.md). The bridge's factorisation and its precomputed G are kept; only the
        vehicle's own small dense matrix (and its inverse) change."""
        self.A_vv[i] = np.array(A, dtype=float)
        self._vehicle_changed(i)

    def _vehicle_changed(self, i: int) -> None:
        """Update what the solver derived from A_vv[i] (its inverse, by default)."""
        self.Ainv[i] = np.linalg.inv(self.A_vv[i])

    def set_vehicles(self, vehicle_matrices) -> None:
        """Replace the whole set of vehicles (one effective A_vv each) after :meth:`setup`:
        a vehicle of a traffic stream joins or leaves the run (vbgen.coupled.stream). What the
        solver built from the bridge alone (its factorisation, the precomputed G, the modes) is
        kept; only what it derived from the vehicles is formed again."""
        self.A_vv = [np.array(a, dtype=float) for a in vehicle_matrices]
        self._vehicles_set()

    def _vehicles_set(self) -> None:
        """Form again what the solver derived from A_vv (their inverses, by default)."""
        self.Ainv = [np.linalg.inv(A) for A in self.A_vv]

    def prepare(self, dofs) -> None:
        """Announce the bridge DOFs that contacts may touch (lanes), for precomputation."""

    def bridge_damping(self, v: np.ndarray) -> np.ndarray:
        """Cb @ v: the bridge damping the integrator history must use with this solver."""
        return self._Cb_csr @ v

    def solve(self, blocks, r_b, r_v):  # pragma: no cover - overridden
        """Solve one step's coupled system."""
        raise NotImplementedError

    def solve_packed(self, packed: "PackedBlocks", r_b, r_v_flat):
        """:meth:`solve` with the blocks packed (:class:`PackedBlocks`) and the vehicles'
        right-hand sides concatenated; solvers without a packed path unpack."""
        nv = [A.shape[0] for A in self.A_vv]
        off = np.concatenate([[0], np.cumsum(nv)]).astype(int)
        r_v = [np.asarray(r_v_flat[a:b], float) for a, b in zip(off[:-1], off[1:])]
        return self.solve(packed.blocks(nv), r_b, r_v)

    # -- helpers ----------------------------------------------------------------------------
    def _check(self, blocks, r_v) -> None:
        if len(blocks) != len(self.A_vv) or len(r_v) != len(self.A_vv):
            raise ValueError(f"{self.name} solver: expected {len(self.A_vv)} vehicles, got "
                             f"{len(blocks)} blocks and {len(r_v)} right-hand sides")

    @staticmethod
    def _condense(Ainv, blk):
        """S_i = D_i − B_i A_vv⁻¹ C_i and the factor B_i A_vv⁻¹ for the right-hand side."""
        BA = blk.B @ Ainv
        return blk.D - BA @ blk.C, BA


class ReferenceSolver(LinearSolver):
    """(a) Assemble the whole coupled sparse matrix every step and factorise it (SuperLU)."""

    name = "reference"

    def _setup(self) -> None:
        self._vehicles_set()

    def _vehicles_set(self) -> None:
        coo = self.A_b.tocoo()
        rows, cols, vals = [coo.row], [coo.col], [coo.data]
        self.offsets = []
        off = self.n
        for A in self.A_vv:
            nv = A.shape[0]
            self.offsets.append(off)
            r, c = np.meshgrid(np.arange(nv), np.arange(nv), indexing="ij")
            rows.append((r + off).ravel())
            cols.append((c + off).ravel())
            vals.append(A.ravel())
            off += nv
        self.size = off
        self._base = (np.concatenate(rows).astype(np.int64), np.concatenate(cols).astype(np.int64),
                      np.concatenate(vals))
        # where each vehicle's A_vv sits in the values (set_vehicle_matrix writes there)
        self._vals_at = np.cumsum([len(coo.data)] + [A.size for A in self.A_vv]).astype(np.int64)

    def _vehicle_changed(self, i: int) -> None:
        a = int(self._vals_at[i])
        self._base[2][a: a + self.A_vv[i].size] = self.A_vv[i].ravel()

    def solve(self, blocks, r_b, r_v):
        """Assemble, factorise and solve the full system of this step."""
        self._check(blocks, r_v)
        t0 = time.perf_counter()
        rows, cols, vals = [self._base[0]], [self._base[1]], [self._base[2]]
        for blk, off in zip(blocks, self.offsets):
            d = np.asarray(blk.dofs, np.int64)
            m, nv = blk.B.shape
            if m == 0:
                continue
            vidx = np.arange(nv) + off
            for R, C, V in ((d, d, blk.D), (d, vidx, blk.B), (vidx, d, blk.C)):
                rr, cc = np.meshgrid(R, C, indexing="ij")
                rows.append(rr.ravel())
                cols.append(cc.ravel())
                vals.append(np.asarray(V, float).ravel())
        A = sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                          shape=(self.size, self.size)).tocsc()
        rhs = np.concatenate([np.asarray(r_b, float)] + [np.asarray(r, float) for r in r_v])
        t1 = time.perf_counter()
        lu = spla.splu(A)
        t2 = time.perf_counter()
        x = lu.solve(rhs)
        t3 = time.perf_counter()
        self.timers.assemble += t1 - t0
        self.timers.factor += t2 - t1
        self.timers.solve += t3 - t2
        self.timers.steps += 1
        x_b = x[: self.n]
        x_v = [x[off: off + A_vv.shape[0]] for off, A_vv in zip(self.offsets, self.A_vv)]
        return x_b, x_v


# The whole G = (A_b⁻¹)_DD over the lane DOFs D is kept up to this size (2 896 lane DOFs: the
# four lanes of the Ting Kau-like model fit). It grows with the square of the lanes' DOFs
# (0.74 GB for the 9 853 of a 6.7 km grillage lane) and is precomputed before the first step
# (0.5 s for the 3 828 of a 320 m twin-girder deck), so beyond it G covers a window of the
# lanes that moves with the vehicles (FastSolver, docs/architecture.md).
FULL_G_BYTES = 64 << 20
# How far (in steps of the bridge matrix's graph, i.e. elements along the lane) the window
# reaches beyond the DOFs the contacts touch: the vehicles move that far before it moves again.
# A move takes one step off the compiled path; on the 320 m twin-girder deck (0.5 m elements)
# 16 made 38 moves in 840 steps and a step 0.41 ms, 64 made 10 moves and 0.33 ms, the whole
# G's step (docs/performance.md), with a window of 908 DOFs (6.6 MB).
WINDOW_HOPS = 64


# GMRES's matrix–vector products (each two sparse solves over the reach, vbgen.solve.krylov)
# before a solve gives up and the step takes the direct correction.
KRYLOV_MAX_PRODUCTS = 120


def _column_major(k: int) -> np.ndarray:
    """A k×k Fortran-ordered G, at least 2×2 (rows and columns past k unused: pos never points
    there). numba types an array that is C- and F-contiguous at once (an empty one, a 1×1) as
    C-ordered: a G of either kind would compile the coupled step a second time."""
    m = max(k, 2)
    return np.zeros((m, m), order="F")


def _memory_budget() -> int:
    """Bytes the whole precomputed G = (A_b⁻¹)_DD may take: a quarter of the available memory,
    at most :data:`FULL_G_BYTES`."""
    avail = None
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    avail = int(line.split()[1]) * 1024
                    break
    except OSError:
        pass
    if avail is None:
        avail = 4 << 30
    return int(min(avail // 4, FULL_G_BYTES))


class FastSolver(LinearSolver):
    """(b) Fixed factorisation of A_b, exact vehicle condensation and a Woodbury correction
    applied inside the one triangular solve pair.

    With Pr A_b Pc = L U (:class:`~vbgen.solve.sparse_lu.SparseLU`) a step is: the whole
    forward substitution c = L⁻¹ Pr r̃; y_U = (A_b⁻¹ r̃)_U by back substitution over the rows
    that the touched DOFs U reach in U's graph only; the k×k (or m×m) Woodbury system for the
    correction load w on U; c ← c − L⁻¹ Pr E_U w over the columns of L that U reaches; the
    whole back substitution x_b = Pc U⁻¹ c. That is one solve pair plus two partial ones (for a
    deck, the DOFs under the vehicles and their elimination-tree ancestors).

    G = (A_b⁻¹)_DD for the DOFs D a lane can touch is precomputed at ``prepare`` (blocked
    solves) and extended lazily for any other DOF a contact reaches, while it takes at most
    ``memory_limit`` bytes (default: :data:`FULL_G_BYTES`, or a quarter of the available memory
    if less). Beyond that G covers a window instead: the DOFs the contacts touch and the lane
    DOFs within ``window_hops`` steps of the bridge matrix's graph from them. When a contact
    reaches a DOF outside it, the window moves (``timers.window_moves``): the entries of the
    DOFs it keeps are kept, those of the DOFs it leaves are dropped, the new DOFs' columns are
    solved for. G is then exact for every step as before, and its size is set by the vehicles'
    spread, not by the lane's length; where the vehicles are spread so far that the window
    would take more than ``window_limit`` bytes, it reaches half as far, and so on (at the
    least it is the DOFs touched). ``mode`` = "partial" (default) or "resolve": the correction
    by a second whole solve (an independent path for tests).

    ``correction`` (the compiled step's, :mod:`vbgen.coupled.fused`): "auto" (default) solves
    the contacts' low-rank system directly or by GMRES (:mod:`vbgen.solve.krylov`), whichever
    is expected to cost less (GMRES from some tens of vehicles on the deck); "direct" or
    "iterative" forces one (a GMRES solve that does not converge within
    ``krylov_max_products`` products takes the direct one)."""

    name = "fast"

    def __init__(self, memory_limit: int | None = None, mode: str = "partial", block: int = 256,
                 window_hops: int = WINDOW_HOPS, window_limit: int = FULL_G_BYTES,
                 correction: str = "auto", krylov_max_products: int = KRYLOV_MAX_PRODUCTS):
        super().__init__()
        if mode not in ("partial", "resolve"):
            raise ValueError(f"FastSolver mode must be partial or resolve, not {mode!r}")
        if correction not in ("auto", "direct", "iterative"):
            raise ValueError("FastSolver correction must be auto, direct or iterative, not "
                             f"{correction!r}")
        self.correction = correction
        if int(krylov_max_products) < 1:
            raise ValueError("FastSolver krylov_max_products must be at least 1, not "
                             f"{krylov_max_products!r}")
        self.krylov_max_products = int(krylov_max_products)
        self.memory_limit = _memory_budget() if memory_limit is None else int(memory_limit)
        self.mode = mode
        self.block = int(block)
        self.window_hops = int(window_hops)
        self.window_limit = int(window_limit)

    def _setup(self) -> None:
        t0 = time.perf_counter()
        self.factor = SparseLU(self.A_b)
        self.timers.factor += time.perf_counter() - t0
        self.D = np.zeros(0, np.int64)           # DOFs with known columns of A_b⁻¹
        self.pos = np.full(self.n, -1, np.int64)  # global DOF → index in D
        self.G = _column_major(0)                 # (A_b⁻¹)[D, D]
        self._symmetric = is_symmetric(self.A_b)
        self._reach_key = None                    # U of the last step, with its reach sets
        self._rows = self._cols = None
        self._scratch = np.full(self.n, -1, np.int64)   # DOF → index in U (reset after use)
        self.windowed = False                     # G over a moving window, not every lane DOF
        self._graph = None                        # the window's graph (lane DOFs, CSR)
        self._lane = None                         # its DOFs (None: every DOF of the bridge)
        self._lane_pos = None                     # global DOF → index in _lane
        self._vehicles_set()

    def _vehicles_set(self) -> None:
        self.Ainv = [np.linalg.inv(A) for A in self.A_vv]
        # the vehicles' constant A_vv⁻¹, packed for the compiled per-step kernels
        self._nv = np.array([a.shape[0] for a in self.Ainv], np.int64)
        self._rv_off = np.concatenate([[0], np.cumsum(self._nv)]).astype(np.int64)
        self._ainv_off = np.concatenate([[0], np.cumsum(self._nv ** 2)]).astype(np.int64)
        self._ainv_flat = (np.concatenate([np.ascontiguousarray(a).ravel() for a in self.Ainv])
                           if self.Ainv else np.zeros(0))

    def _vehicle_changed(self, i: int) -> None:
        # in place: the compiled step holds the packed inverses
        self.Ainv[i] = np.linalg.inv(self.A_vv[i])
        a = int(self._ainv_off[i])
        self._ainv_flat[a: int(self._ainv_off[i + 1])] = self.Ainv[i].ravel()

    def prepare(self, dofs) -> None:
        """Precompute G for every DOF a lane can touch (in column blocks), if it fits in
        ``memory_limit``; otherwise G will cover a window of these DOFs that moves with the
        vehicles."""
        dofs = np.unique(np.asarray(dofs, np.int64))
        dofs = dofs[(dofs >= 0) & (dofs < self.n)]
        if 8 * (len(self.D) + len(dofs)) ** 2 > self.memory_limit:
            self._use_window(dofs)
            return
        t0 = time.perf_counter()
        self._extend(dofs)
        self.timers.precompute += time.perf_counter() - t0

    def _use_window(self, lane) -> None:
        """From now on G covers a window over ``lane`` (global DOFs; None: every DOF), whose
        neighbourhoods follow the sparsity graph of A_b restricted to it."""
        pattern = sp.csr_matrix(self.A_b, copy=True)
        pattern.data = np.ones_like(pattern.data)
        pattern = (pattern + pattern.T).tocsr()
        if lane is not None and len(lane):
            lane = np.asarray(lane, np.int64)
            self._lane_pos = np.full(self.n, -1, np.int64)
            self._lane_pos[lane] = np.arange(len(lane))
            pattern = pattern[lane][:, lane].tocsr()
        else:
            lane = None
        self.windowed, self._lane, self._graph = True, lane, pattern

    def _window_around(self, U, hops: int) -> np.ndarray:
        """U and the lane DOFs within ``hops`` steps of U in the window's graph."""
        U = np.unique(np.asarray(U, np.int64))
        if self._lane is not None:
            local = self._lane_pos[U]
            extra, seeds = U[local < 0], local[local >= 0]
        else:
            extra, seeds = np.zeros(0, np.int64), U
        graph = self._graph
        inside = np.zeros(graph.shape[0], bool)
        inside[seeds] = True
        frontier = seeds
        for _ in range(hops):
            if len(frontier) == 0:
                break
            near = graph[frontier].indices
            frontier = np.unique(near[~inside[near]])
            inside[frontier] = True
        found = np.flatnonzero(inside)
        if self._lane is not None:
            found = self._lane[found]
        return np.union1d(found, extra)

    def _cover(self, U) -> None:
        """Make G cover every DOF of U: add the missing ones (while the whole G fits), or move
        the window to U's neighbourhood."""
        missing = U[self.pos[U] < 0]
        if len(missing) == 0:
            return
        t0 = time.perf_counter()
        if not self.windowed and 8 * (len(self.D) + len(missing)) ** 2 <= self.memory_limit:
            self._extend(missing)
            self.timers.moves += time.perf_counter() - t0
            return
        if not self.windowed:
            self._use_window(None)
        hops = self.window_hops
        window = self._window_around(U, hops)
        while hops > 0 and 8 * len(window) ** 2 > self.window_limit:
            hops //= 2                    # vehicles far apart: each one's window shorter
            window = self._window_around(U, hops)
        keep = self.D[np.isin(self.D, window)]
        self._fill(keep, np.setdiff1d(window, keep))
        self.timers.window_moves += 1
        self.timers.moves += time.perf_counter() - t0

    def _extend(self, new) -> None:
        """Add DOFs ``new`` to D: columns of A_b⁻¹ (and of A_b⁻ᵀ for the rows of G)."""
        new = np.setdiff1d(np.asarray(new, np.int64), self.D)
        if len(new) == 0:
            return
        self._fill(self.D, new)

    def _fill(self, keep, new) -> None:
        """G over D = keep + new (in that order): the entries among ``keep`` (DOFs of the current
        D) copied, the rest solved for; the DOFs of the current D not kept leave it."""
        k_old, k_new = len(keep), len(new)
        D = np.concatenate([keep, new]).astype(np.int64)
        at = self.pos[keep]
        G = _column_major(k_old + k_new)          # columns contiguous: gathered per contact
        G[:k_old, :k_old] = self.G[np.ix_(at, at)]
        if k_new and self._symmetric:
            # (A_b⁻¹)[D, new] by partial solves over what D reaches (a fraction of two whole
            # solves per column); the rows of the kept DOFs follow by symmetry
            Gn = self.factor.inverse_block(D, new)
            G[:, k_old:] = Gn
            G[k_old:, :k_old] = Gn[:k_old].T
        else:
            for start in range(0, k_new, self.block):
                cols = new[start: start + self.block]
                E = np.zeros((self.n, len(cols)))
                E[cols, np.arange(len(cols))] = 1.0
                Zb = self.factor.solve_many(E)               # A_b⁻¹ E: columns of A_b⁻¹
                G[:, k_old + start: k_old + start + len(cols)] = Zb[D]
                Wb = self.factor.superlu.solve(E, trans="T")  # rows of A_b⁻¹ from A_b⁻ᵀ
                G[k_old + start: k_old + start + len(cols), :k_old] = Wb[keep].T
        self.pos[self.D] = -1
        self.pos[D] = np.arange(len(D))
        self.D, self.G = D, G

    def _reach(self, U):
        """Rows of U and columns of L that the touched DOFs reach (kept while U is unchanged:
        the contacts stay on the same elements for several steps)."""
        key = self._reach_key
        if key is None or len(key) != len(U) or not np.array_equal(key, U):
            self._cols = self.factor.reach(U)       # ascending: the forward part
            self._rows = self._cols[::-1].copy()    # descending: the back part
            self._reach_key = U.copy()
        return self._rows, self._cols

    def solve(self, blocks, r_b, r_v):
        """Condense the vehicles, solve with the fixed factorisation and correct (Woodbury).

        With every active block carrying its factor L the step takes the packed low-rank path
        (:meth:`solve_packed`: S = Σ F_i Q_i, a system of the size of the contacts); otherwise
        (I + S G) w = S y_U of the size of the touched DOFs.
        """
        self._check(blocks, r_v)
        t0 = time.perf_counter()
        rhs = np.array(r_b, dtype=float)
        active = [i for i, b in enumerate(blocks) if len(b.dofs)]
        U = None
        lowrank = bool(active) and all(blocks[i].L is not None for i in active)
        if lowrank:
            return self._solve_packed(blocks, active, rhs, r_v, t0)
        if active:
            if len(active) == 1:  # one vehicle: its DOFs are already unique
                U = np.asarray(blocks[active[0]].dofs, np.int64)
                inv = np.arange(len(U))
            else:
                allidx = np.concatenate([np.asarray(blocks[i].dofs, np.int64) for i in active])
                U, inv = np.unique(allidx, return_inverse=True)
            m = len(U)
            S = np.zeros((m, m))
            at = 0
            for i in active:
                blk = blocks[i]
                mi = len(blk.dofs)
                loc = inv[at: at + mi]
                at += mi
                Si, BA = self._condense(self.Ainv[i], blk)
                S[np.ix_(loc, loc)] += Si
                rhs[blk.dofs] -= BA @ np.asarray(r_v[i], float)  # dofs unique per vehicle
            self._cover(U)
        t1 = time.perf_counter()
        c = self.factor.forward(rhs)
        t2 = time.perf_counter()
        t_part = 0.0
        if active:
            p = self.pos[U]
            if self.mode == "partial":
                rows, cols = self._reach(U)
                yU = self.factor.back_at(c, U, rows)
            else:
                y = self.factor.back(c)
                yU = y[U]
            t_a = time.perf_counter()
            GU = self.G[np.ix_(p, p)]
            w = np.linalg.solve(np.eye(m) + S @ GU, S @ yU)
            t_b = time.perf_counter()
            if self.mode == "partial":
                # the correction load −E_U w enters the forward substitution over the columns
                # U reaches; the one back substitution below then gives x_b directly
                self.factor.forward_sparse_update(c, U, w, cols)
                t_part = (t_a - t2) + (time.perf_counter() - t_b)
            else:
                e = np.zeros(self.n)
                e[U] = w
                x_b = y - self.factor.solve(e)
                self.timers.second_solves += 1
                t_part = (t_a - t2) + (time.perf_counter() - t_b)
        t3 = time.perf_counter()
        if not active or self.mode == "partial":
            x_b = self.factor.back(c)
        t4 = time.perf_counter()
        x_v = []
        for i, blk in enumerate(blocks):
            rv = np.asarray(r_v[i], float)
            if len(blk.dofs):
                rv = rv - blk.C @ x_b[blk.dofs]
            x_v.append(self.Ainv[i] @ rv)
        t5 = time.perf_counter()
        self.timers.assemble += t1 - t0
        self.timers.solve += (t2 - t1) + (t4 - t3)
        self.timers.partial += t_part
        self.timers.dense += (t3 - t2) - t_part + (t5 - t4)
        self.timers.steps += 1
        return x_b, x_v

    def _solve_packed(self, blocks, active, rhs, r_v, t0):
        """The usual step (every active vehicle with its contact factor L): pack the blocks
        and take :meth:`solve_packed`'s path."""
        packed = PackedBlocks.from_blocks(blocks, active)
        rv = np.concatenate([np.asarray(r, float) for r in r_v]) if r_v else np.zeros(0)
        return self._packed_step(packed, rhs, rv, t0)

    def solve_packed(self, packed: "PackedBlocks", r_b, r_v_flat):
        """:meth:`solve` for blocks already packed (:class:`PackedBlocks`) and the vehicles'
        right-hand sides concatenated in vehicle order: three compiled calls over all vehicles
        at once (the low-rank system, the Woodbury correction, the vehicles' back
        substitution), between them the one solve pair and the partial ones."""
        t0 = time.perf_counter()
        rhs = np.array(r_b, dtype=float)
        if len(packed.vidx) == 0:
            x_b = self.factor.solve(rhs)
            rv = np.asarray(r_v_flat, float)
            x_v = [self.Ainv[i] @ rv[o: o + n]
                   for i, (o, n) in enumerate(zip(self._rv_off[:-1], self._nv))]
            self.timers.solve += time.perf_counter() - t0
            self.timers.steps += 1
            return x_b, x_v
        return self._packed_step(packed, rhs, np.asarray(r_v_flat, float), t0)

    def _packed_step(self, packed, rhs, rv, t0):
        vidx, m_sz, k_sz, dofs = packed.vidx, packed.m_sz, packed.k_sz, packed.dofs
        Dflat, Bflat, Cflat, Lflat = packed.D, packed.B, packed.C, packed.L
        U, loc, Lf, Qf, keff = _lowrank_system(self._ainv_flat, self._ainv_off, self._nv,
                                               self._rv_off, vidx, m_sz, k_sz, dofs, Dflat,
                                               Bflat, Cflat, Lflat, rv, rhs, self._scratch)
        pU = self.pos[U]
        if pU.min() < 0:                 # a DOF outside the precomputed G: extend or move it
            self._cover(U)
            pU = self.pos[U]
        t1 = time.perf_counter()
        c = self.factor.forward(rhs)
        t2 = time.perf_counter()
        partial = self.mode == "partial"
        if partial:
            rows, cols = self._reach(U)
            yU = self.factor.back_at(c, U, rows)
        else:                            # "resolve": whole back substitution, second solve
            y = self.factor.back(c)
            yU = y[U]
        t3 = time.perf_counter()
        w = _woodbury_lowrank(self.G, pU, Lf, Qf, yU, m_sz, keff, loc)
        t4 = time.perf_counter()
        if partial:
            self.factor.forward_sparse_update(c, U, w, cols)
            t5 = time.perf_counter()
            x_b = self.factor.back(c)
        else:
            t5 = time.perf_counter()
            e = np.zeros(self.n)
            e[U] = w
            x_b = y - self.factor.solve(e)
            self.timers.second_solves += 1
        t6 = time.perf_counter()
        xv = _vehicle_back(self._ainv_flat, self._ainv_off, self._nv, self._rv_off, vidx, m_sz,
                           dofs, Cflat, rv, x_b)
        x_v = [xv[o: o + n] for o, n in zip(self._rv_off[:-1], self._nv)]
        t7 = time.perf_counter()
        tm = self.timers
        tm.assemble += t1 - t0
        tm.solve += (t2 - t1) + (t6 - t5)
        tm.partial += (t3 - t2) + (t5 - t4)
        tm.dense += (t4 - t3) + (t7 - t6)
        tm.steps += 1
        return x_b, x_v


def _c(a) -> np.ndarray:
    """``a`` as a C-contiguous float64 array (what the compiled kernels take)."""
    return np.ascontiguousarray(a, dtype=np.float64)


@njit(cache=True)
def _condense_lowrank(Ainv, D, B, C, L, rv):  # pragma: no cover - compiled
    """(F, Q, B A_vv⁻¹ r_v) of one vehicle with S = D − B A_vv⁻¹ C = F Q exactly (S's columns
    lie in range L): F (m, k) spans range L and Q = F⁺ S (k, m).

    F = L and F⁺ = L⁺ = R⁻¹Qᵀ (Gram–Schmidt) when L has full column rank, keeping L's few
    non-zeros for the Woodbury products. When it has not — more axles on one element than the
    element has DOFs, or left and right wheels with the same shape vector on a 2D beam — or is
    close to it, F is an orthonormal basis of range L (the dependent columns dropped, F⁺ = Fᵀ,
    no conditioning lost) padded with zero columns to k. Q is evaluated as
    F⁺D − ((F⁺B) A_vv⁻¹) C: half the operations of forming S first.
    """
    m, k = L.shape
    nv = Ainv.shape[0]
    F, Pinv = _range_factor(L)
    # explicit loops, inner index contiguous: for these sizes (k ≈ 10, m ≈ 30, nv ≈ 17) they
    # beat BLAS calls, whose fixed cost is most of the time
    PB = np.zeros((k, nv))
    Q = np.zeros((k, m))
    for i in range(k):
        for r in range(m):
            pr = Pinv[i, r]
            if pr != 0.0:
                for c in range(m):
                    Q[i, c] += pr * D[r, c]
                for c in range(nv):
                    PB[i, c] += pr * B[r, c]
    T = np.zeros((k, nv))
    for i in range(k):
        for r in range(nv):
            v = PB[i, r]
            if v != 0.0:
                for c in range(nv):
                    T[i, c] += v * Ainv[r, c]
    for i in range(k):
        for r in range(nv):
            v = T[i, r]
            if v != 0.0:
                for c in range(m):
                    Q[i, c] -= v * C[r, c]
    ar = np.zeros(nv)
    for r in range(nv):
        acc = 0.0
        for c in range(nv):
            acc += Ainv[r, c] * rv[c]
        ar[r] = acc
    br = np.zeros(m)
    for r in range(m):
        acc = 0.0
        for c in range(nv):
            acc += B[r, c] * ar[c]
        br[r] = acc
    return F, Q, br


@njit(cache=True)
def _range_factor(L):  # pragma: no cover - compiled
    """(F, F⁺) for ``_condense_lowrank``: (L, L⁺) when L (m, k) has full column rank and is
    not close to losing it (Gram–Schmidt's R diagonal above 1e-4 of its largest, so L⁺
    amplifies round-off by at most ~1e4); otherwise an orthonormal basis of range L padded
    with zero columns to k, and its transpose (columns whose residual falls below 1e-10 of
    their own norm are dependent and dropped). Gram–Schmidt runs twice per column, which keeps
    the basis orthonormal to round-off."""
    m, k = L.shape
    Qm = np.zeros((k, m))                # rows: orthonormal columns of the basis
    R = np.zeros((k, k))
    v = np.empty(m)
    kept = 0
    full = m >= k
    dmax = 0.0
    dmin = np.inf
    for j in range(k):
        cn = 0.0
        for r in range(m):
            v[r] = L[r, j]
            cn += v[r] * v[r]
        cn = np.sqrt(cn)
        for _ in range(2):
            for i in range(kept):
                acc = 0.0
                for r in range(m):
                    acc += Qm[i, r] * v[r]
                R[i, j] += acc
                for r in range(m):
                    v[r] -= acc * Qm[i, r]
        nrm = 0.0
        for r in range(m):
            nrm += v[r] * v[r]
        nrm = np.sqrt(nrm)
        if nrm > 1e-10 * cn and nrm > 0.0:
            R[kept, j] = nrm
            for r in range(m):
                Qm[kept, r] = v[r] / nrm
            dmax = max(dmax, nrm)
            dmin = min(dmin, nrm)
            kept += 1
        else:
            full = False
    if full and kept == k and dmin > 1e-4 * dmax:
        # L⁺ = R⁻¹ Qᵀ by back substitution (R upper triangular, k × k)
        P = Qm.copy()
        for i in range(k - 1, -1, -1):
            for c in range(i + 1, k):
                rc = R[i, c]
                if rc != 0.0:
                    for r in range(m):
                        P[i, r] -= rc * P[c, r]
            for r in range(m):
                P[i, r] /= R[i, i]
        return L.copy(), P
    F = np.zeros((m, k))
    for i in range(kept):
        for r in range(m):
            F[r, i] = Qm[i, r]
    return F, Qm                         # rows ≥ kept of Qm are zero: padding


@njit(cache=True)
def _lowrank_system(ainv, ainv_off, nv, rv_off, vidx, m_sz, k_sz, dofs, Dflat, Bflat, Cflat,
                    Lflat, rv, rhs, where):  # pragma: no cover - compiled
    """All active vehicles' share of the low-rank system at once: the touched DOFs U (in
    order of first appearance), each block entry's index in U (``loc``), Lf (|U|, K) with the
    contacts' factors F_i, Qf (K, |U|) with Q_i = F_i⁺ S_i, the rank of each F_i (K is their
    sum), and rhs[dofs] −= B_i A_vv⁻¹ r_v,i.
    ``where`` is a DOF-sized scratch of −1 (left so)."""
    nact = vidx.shape[0]
    U, loc = _first_unique(dofs, where)
    mU = U.shape[0]
    K = 0
    for i in range(nact):
        K += k_sz[i]
    Lf = np.zeros((mU, K))
    Qf = np.zeros((K, mU))
    keff = np.empty(nact, np.int64)
    at = 0
    col = 0
    oD = oB = oC = oL = 0
    for i in range(nact):
        v = vidx[i]
        m = m_sz[i]
        k = k_sz[i]
        n = nv[v]
        Ainv = ainv[ainv_off[v]: ainv_off[v + 1]].reshape((n, n))
        D = Dflat[oD: oD + m * m].reshape((m, m))
        B = Bflat[oB: oB + m * n].reshape((m, n))
        C = Cflat[oC: oC + n * m].reshape((n, m))
        L = Lflat[oL: oL + m * k].reshape((m, k))
        oD += m * m
        oB += m * n
        oC += n * m
        oL += m * k
        F, Q, br = _condense_lowrank(Ainv, D, B, C, L, rv[rv_off[v]: rv_off[v + 1]])
        # a rank-deficient L gives zero padding columns at the end of F, and a vehicle whose
        # contacts carry no stiffness, damping or mass (a moving force) gives Q = 0: F Q = S
        # loses nothing when such trailing pairs (a zero column of F or a zero row of Q) are
        # left out, so the Woodbury system has the size of the rank (its cost is cubic in it)
        rank = k
        while rank > 0:
            zero_f = True
            zero_q = True
            for r in range(m):
                if F[r, rank - 1] != 0.0:
                    zero_f = False
                if Q[rank - 1, r] != 0.0:
                    zero_q = False
            if not (zero_f or zero_q):
                break
            rank -= 1
        keff[i] = rank
        for r in range(m):
            lr = loc[at + r]
            for j in range(rank):
                Lf[lr, col + j] = F[r, j]
                Qf[col + j, lr] = Q[j, r]
            rhs[dofs[at + r]] -= br[r]
        at += m
        col += rank
    if col == K:                          # every factor of full rank: no padding to drop
        return U, loc, Lf, Qf, keff
    return U, loc, Lf[:, :col].copy(), Qf[:col].copy(), keff


@njit(cache=True)
def _first_unique(dofs, where):  # pragma: no cover - compiled
    """(U, loc): the distinct entries of ``dofs`` in order of first appearance and each
    entry's index in U. ``where`` is a DOF-sized scratch of −1 (left so)."""
    ntot = dofs.shape[0]
    loc = np.empty(ntot, np.int64)
    U = np.empty(ntot, np.int64)
    mU = 0
    for a in range(ntot):
        d = dofs[a]
        if where[d] < 0:
            where[d] = mU
            U[mU] = d
            mU += 1
        loc[a] = where[d]
    for a in range(mU):
        where[U[a]] = -1
    return U[:mU].copy(), loc


@njit(cache=True)
def _woodbury_lowrank(G, p, Lf, Qf, yU, m_sz, k_sz, loc):  # pragma: no cover - compiled
    """w = Lf (I + Qf G_UU Lf)⁻¹ Qf y_U (:func:`_woodbury_system`, :func:`_woodbury_rhs`)."""
    A, _ = _woodbury_system(G, p, Lf, Qf, m_sz, k_sz, loc)
    b = _woodbury_rhs(Qf, yU, m_sz, k_sz, loc)
    wk = _dense_solve(A, b)
    return _lf_times(Lf, wk)


# LAPACK's dgesv as numba's own np.linalg.solve calls it: through the symbol numba_xgesv of
# numba's helper library (which finds SciPy's LAPACK), so a kernel calling it stays cacheable.
# np.linalg.solve itself costs 5–8 s of compiling per process (its generic copies are slice
# assignments, which numba compiles slowly); this call and its explicit loops cost 0.3 s.
# numba's documented API has no such call: if its name moves, np.linalg.solve is used.
try:
    from numba import types as _nbtypes
    from numba.np.linalg import F_INT_nbtype as _F_INT_NB, F_INT_nptype as _F_INT_NP
    _xgesv = _nbtypes.ExternalFunction("numba_xgesv", _nbtypes.intc(
        _nbtypes.char, _nbtypes.intp, _nbtypes.intp, _nbtypes.CPointer(_nbtypes.float64),
        _nbtypes.intp, _nbtypes.CPointer(_F_INT_NB), _nbtypes.CPointer(_nbtypes.float64),
        _nbtypes.intp))
except (ImportError, AttributeError):  # pragma: no cover - another numba
    _xgesv = None

if _xgesv is not None:
    @njit(cache=True)
    def _dense_solve(A, b):  # pragma: no cover - compiled
        """x of A x = b for a dense square A (row-major; not changed), by LAPACK's LU with
        partial pivoting; np.linalg.LinAlgError if A is singular (a zero pivot)."""
        n = A.shape[0]
        a = np.empty((n, n)).T            # column-major, as LAPACK reads it
        for i in range(n):
            for j in range(n):
                a[i, j] = A[i, j]
        x = np.empty(n)
        for i in range(n):
            x[i] = b[i]
        if n == 0:
            return x
        piv = np.empty(n, _F_INT_NP)
        info = _xgesv(100, n, 1, a.ctypes, n, piv.ctypes, x.ctypes, n)   # 100: 'd', float64
        if info > 0:
            raise np.linalg.LinAlgError("Matrix is singular to machine precision.")
        return x
else:  # pragma: no cover - another numba
    @njit(cache=True)
    def _dense_solve(A, b):
        """x of A x = b (np.linalg.solve)."""
        return np.linalg.solve(A, b)


@njit(cache=True)
def _put(dst, at, src):  # pragma: no cover - compiled
    """dst[at: at + len(src)] = src, 1-D, by a loop (numba compiles each slice assignment's
    array types for seconds; a loop costs nothing)."""
    for i in range(src.shape[0]):
        dst[at + i] = src[i]


@njit(cache=True)
def _woodbury_system(G, p, Lf, Qf, m_sz, k_sz, loc):  # pragma: no cover - compiled
    """(I + Qf G_UU Lf, G_UU gathered) for the Woodbury correction, using the block structure:
    contact column c of Lf and row c of Qf are non-zero only on their vehicle's DOFs
    (``loc``). G is column-major; the gathered copy is Gu[a, q] = G[U_q, U_a]."""
    Gu = np.empty((p.shape[0], p.shape[0]))
    _gather_G(G, p, Gu)
    return _woodbury_matrix(Gu, Lf, Qf, m_sz, k_sz, loc), Gu


# no_cpython_wrapper: a kernel only other kernels call (docs/architecture.md, "Kernels
# only kernels call"); calling it from Python would crash, tests/test_kernel_only.py.
@njit(cache=True, no_cpython_wrapper=True)
def _gather_G(G, p, Gu):  # pragma: no cover - compiled
    """Gu[a, q] = G[p_q, p_a]: G_UU gathered once from the column-major G."""
    mU = p.shape[0]
    for a in range(mU):
        ga = p[a]
        for q in range(mU):
            Gu[a, q] = G[p[q], ga]


@njit(cache=True)
def _woodbury_matrix(Gu, Lf, Qf, m_sz, k_sz, loc):  # pragma: no cover - compiled
    """I + Qf G_UU Lf from the gathered Gu (:func:`_gather_G`)."""
    mU = Lf.shape[0]
    K = Lf.shape[1]
    HT = np.zeros((K, mU))                # (G_UU Lf)ᵀ, rows contiguous
    for r in range(mU):
        for c in range(K):
            val = Lf[r, c]
            if val != 0.0:
                for q in range(mU):
                    HT[c, q] += Gu[r, q] * val
    A = np.zeros((K, K))
    for e in range(K):                    # the identity (np.eye costs numba 0.6 s to compile)
        A[e, e] = 1.0
    at = 0
    col = 0
    for i in range(m_sz.shape[0]):
        m = m_sz[i]
        k = k_sz[i]
        # this vehicle's rows of Qf and columns of HT, gathered once; their product by loops
        # (for these sizes as fast as a BLAS call, and no seconds of compiling a matmul)
        Hv = np.empty((m, K))
        Qv = np.empty((k, m))
        for r in range(m):
            lr = loc[at + r]
            for e in range(K):
                Hv[r, e] = HT[e, lr]
            for j in range(k):
                Qv[j, r] = Qf[col + j, lr]
        for j in range(k):                # A[col + j, :] += Qv[j] · Hv, inner index contiguous
            for r in range(m):
                q = Qv[j, r]
                if q != 0.0:
                    for e in range(K):
                        A[col + j, e] += q * Hv[r, e]
        at += m
        col += k
    return A


@njit(cache=True)
def _woodbury_rhs(Qf, yU, m_sz, k_sz, loc):  # pragma: no cover - compiled
    """Qf y_U over each vehicle's block of Qf."""
    K = Qf.shape[0]
    b = np.zeros(K)
    at = 0
    col = 0
    for i in range(m_sz.shape[0]):
        m = m_sz[i]
        k = k_sz[i]
        for j in range(k):
            acc = 0.0
            for r in range(m):
                lr = loc[at + r]
                acc += Qf[col + j, lr] * yU[lr]
            b[col + j] = acc
        at += m
        col += k
    return b


@njit(cache=True)
def _lf_times(Lf, wk):  # pragma: no cover - compiled
    """Lf wk, row by row."""
    mU = Lf.shape[0]
    K = Lf.shape[1]
    w = np.zeros(mU)
    for r in range(mU):
        acc = 0.0
        for e in range(K):
            acc += Lf[r, e] * wk[e]
        w[r] = acc
    return w


@njit(cache=True)
def _lu_factor_loops(A, piv):  # pragma: no cover - compiled
    """A = P L U in place (Gaussian elimination with partial pivoting by loops, row-major; the
    row exchanges in ``piv``). Returns False at a zero or non-finite pivot (the matrix is
    singular to working precision), leaving A partly factorised. The overlapped step's LU
    where numba's helper library has no dgetrf (and the benchmark's "before")."""
    n = A.shape[0]
    for k in range(n):
        p = k
        big = abs(A[k, k])
        for i in range(k + 1, n):
            v = abs(A[i, k])
            if v > big:
                big = v
                p = i
        piv[k] = p
        if not (big > 0.0 and big < np.inf):
            return False
        if p != k:
            for j in range(n):
                t = A[k, j]
                A[k, j] = A[p, j]
                A[p, j] = t
        d = A[k, k]
        for i in range(k + 1, n):
            f = A[i, k] / d
            A[i, k] = f
            if f != 0.0:
                for j in range(k + 1, n):
                    A[i, j] -= f * A[k, j]
    return True


@njit(cache=True)
def _lu_solve_loops(LU, piv, b):  # pragma: no cover - compiled
    """x of A x = b from :func:`_lu_factor_loops`'s LU and ``piv`` (b is left unchanged)."""
    n = LU.shape[0]
    x = b.copy()
    for k in range(n):
        p = piv[k]
        if p != k:
            t = x[k]
            x[k] = x[p]
            x[p] = t
    for i in range(n):
        acc = x[i]
        for j in range(i):
            acc -= LU[i, j] * x[j]
        x[i] = acc
    for i in range(n - 1, -1, -1):
        acc = x[i]
        for j in range(i + 1, n):
            acc -= LU[i, j] * x[j]
        x[i] = acc / LU[i, i]
    return x


# LAPACK's dgetrf through numba's helper library, as _dense_solve calls dgesv: the overlapped
# step factorises its Woodbury matrix inside one of its two tasks and solves with it later, so
# it needs the factors (not a solve) and a status it can act on (not an exception). With 100
# contacts LAPACK takes about a quarter of the loops' time (docs/performance.md, "Many
# vehicles on one deck").
try:
    _xxgetrf = _nbtypes.ExternalFunction("numba_xxgetrf", _nbtypes.intc(
        _nbtypes.char, _nbtypes.intp, _nbtypes.intp, _nbtypes.CPointer(_nbtypes.float64),
        _nbtypes.intp, _nbtypes.CPointer(_F_INT_NB)))
except NameError:  # pragma: no cover - another numba (no _xgesv either)
    _xxgetrf = None

if _xxgetrf is not None:
    @njit(cache=True)
    def _lu_factor(A, piv):  # pragma: no cover - compiled
        """LU factors with partial pivoting of the dense square row-major A, in place, for
        :func:`_lu_solve`; ``piv`` (int64) gets the row exchanges. Returns False when a pivot
        is zero or not finite (the matrix is singular to working precision, or holds NaN or
        Inf), raising nothing: used inside the overlapped step (``fused``), whose caller then
        takes the serial path.

        LAPACK reads the row-major buffer as column-major, i.e. it factorises Aᵀ = P L U;
        :func:`_lu_solve` solves with that (A = Uᵀ Lᵀ Pᵀ), so nothing is transposed."""
        n = A.shape[0]
        if n == 0:
            return True
        ip = np.empty(n, _F_INT_NP)
        info = _xxgetrf(100, n, n, A.ctypes, n, ip.ctypes)     # 100: 'd', float64
        if info < 0:
            return False
        ok = info == 0
        for i in range(n):
            piv[i] = ip[i] - 1           # LAPACK's row numbers start at 1
            d = A[i, i]
            if not (d != 0.0 and abs(d) < np.inf):
                ok = False
        return ok

    @njit(cache=True)
    def _lu_solve(LU, piv, b):  # pragma: no cover - compiled
        """x of A x = b from :func:`_lu_factor`'s factors of Aᵀ = P L U (b is left unchanged).

        A = Uᵀ Lᵀ Pᵀ, so with x = P y: Uᵀ z = b (lower), Lᵀ y = z (upper, unit diagonal), then
        the row exchanges in reverse order. Entry (r, c) of the factors is LU[c, r]."""
        n = LU.shape[0]
        x = b.copy()
        for i in range(n):
            acc = x[i]
            for j in range(i):
                acc -= LU[i, j] * x[j]
            x[i] = acc / LU[i, i]
        for i in range(n - 1, -1, -1):
            acc = x[i]
            for j in range(i + 1, n):
                acc -= LU[i, j] * x[j]
            x[i] = acc
        for i in range(n - 1, -1, -1):
            p = piv[i]
            if p != i:
                t = x[i]
                x[i] = x[p]
                x[p] = t
        return x
else:  # pragma: no cover - another numba
    _lu_factor, _lu_solve = _lu_factor_loops, _lu_solve_loops


@njit(cache=True)
def _vehicle_back(ainv, ainv_off, nv, rv_off, vidx, m_sz, dofs, Cflat, rv, x_b):  # pragma: no cover
    """x_v,i = A_vv,i⁻¹ (r_v,i − C_i x_b[dofs_i]) for every vehicle (inactive: C_i = 0)."""
    nveh = nv.shape[0]
    out = np.empty(rv_off[nveh])
    active = np.empty(nveh, np.int64)
    for v in range(nveh):
        active[v] = -1
    for i in range(vidx.shape[0]):
        active[vidx[i]] = i
    starts = np.zeros(vidx.shape[0] + 1, np.int64)
    cst = np.zeros(vidx.shape[0] + 1, np.int64)
    for i in range(vidx.shape[0]):
        starts[i + 1] = starts[i] + m_sz[i]
        cst[i + 1] = cst[i] + m_sz[i] * nv[vidx[i]]
    for v in range(nveh):
        n = nv[v]
        r = rv[rv_off[v]: rv_off[v + 1]].copy()
        i = active[v]
        if i >= 0:
            m = m_sz[i]
            C = Cflat[cst[i]: cst[i + 1]].reshape((n, m))
            for a in range(n):
                acc = 0.0
                for b in range(m):
                    acc += C[a, b] * x_b[dofs[starts[i] + b]]
                r[a] -= acc
        Ainv = ainv[ainv_off[v]: ainv_off[v + 1]].reshape((n, n))
        for a in range(n):
            acc = 0.0
            for b in range(n):
                acc += Ainv[a, b] * r[b]
            out[rv_off[v] + a] = acc
    return out


class ModalSolver(LinearSolver):
    """(c) The bridge in its lowest N modes, the vehicles coupled through Φ[dofs].

    ``modes``: optional precomputed (Φ (n, N) mass-normalised, ω (N,) rad/s); otherwise they are
    found by shift-invert ``eigsh`` at setup. ``zeta``: optional modal damping ratio (scalar or
    per mode); without it the bridge damping is the projection ΦᵀCΦ of the bridge's own C
    (diagonal for Rayleigh damping). With ``zeta`` the damping operator the integrator history
    must use is returned by :meth:`bridge_damping`, so the run stays consistent.
    """

    name = "modal"

    def __init__(self, n_modes: int = 20, modes=None, zeta=None):
        super().__init__()
        self.n_modes = int(n_modes)
        self.modes = modes
        self.zeta = zeta

    def _setup(self) -> None:
        t0 = time.perf_counter()
        if self.modes is None:
            self.Phi, self.omega = lowest_modes(self.Kb, self.Mb, self.n_modes)
        else:
            Phi, omega = self.modes
            self.Phi = np.asarray(Phi, float)[:, : self.n_modes]
            self.omega = np.asarray(omega, float)[: self.n_modes]
        cM, cC, cK = self.coefficients
        N = self.Phi.shape[1]
        self.MPhi = np.asarray(self.Mb @ self.Phi)
        if self.zeta is None:
            Cm = self.Phi.T @ np.asarray(self.Cb @ self.Phi)
        else:
            zeta = np.broadcast_to(np.asarray(self.zeta, float), (N,))
            Cm = np.diag(2.0 * zeta * self.omega)
            self._zeta_diag = np.diag(Cm).copy()
        Km = self.Phi.T @ np.asarray(self.Kb @ self.Phi)
        Mm = self.Phi.T @ self.MPhi
        self.A_m = cM * Mm + cC * Cm + cK * Km
        self._vehicles_set()
        self.timers.factor += time.perf_counter() - t0

    def bridge_damping(self, v: np.ndarray) -> np.ndarray:
        """C v with the damping this modal model uses (Rayleigh C, or M Φ diag(2ζω) Φᵀ M)."""
        if self.zeta is None:
            return self.Cb @ v
        return self.MPhi @ (self._zeta_diag * (self.MPhi.T @ v))

    def solve(self, blocks, r_b, r_v):
        """Galerkin solve in the modal subspace with the vehicles condensed."""
        self._check(blocks, r_v)
        t0 = time.perf_counter()
        A = self.A_m.copy()
        rhs = np.array(r_b, dtype=float)
        for i, blk in enumerate(blocks):
            if len(blk.dofs) == 0:
                continue
            Si, BA = self._condense(self.Ainv[i], blk)
            Ph = self.Phi[blk.dofs]
            A += Ph.T @ Si @ Ph
            np.subtract.at(rhs, blk.dofs, BA @ np.asarray(r_v[i], float))
        eta = sla.solve(A, self.Phi.T @ rhs)
        x_b = self.Phi @ eta
        x_v = []
        for i, blk in enumerate(blocks):
            rv = np.asarray(r_v[i], float)
            if len(blk.dofs):
                rv = rv - blk.C @ x_b[blk.dofs]
            x_v.append(self.Ainv[i] @ rv)
        self.timers.dense += time.perf_counter() - t0
        self.timers.steps += 1
        return x_b, x_v


def lowest_modes(K, M, n: int):
    """Lowest ``n`` modes of (K, M): mass-normalised Φ (ndof, n) and ω (n,) in rad/s.

    Dense ``eigh`` for small models (or when n is close to the size), shift-invert ``eigsh``
    about zero otherwise.
    """
    ndof = K.shape[0]
    n = min(int(n), ndof)
    if ndof <= 600 or n >= ndof - 1:
        w2, Phi = sla.eigh(K.toarray() if sp.issparse(K) else K,
                           M.toarray() if sp.issparse(M) else M)
        w2, Phi = w2[:n], Phi[:, :n]
    else:
        w2, Phi = spla.eigsh(sp.csc_matrix(K), k=n, M=sp.csc_matrix(M), sigma=0.0, which="LM")
        order = np.argsort(w2)
        w2, Phi = w2[order], Phi[:, order]
    # Mass-normalise explicitly (eigsh already does, up to round-off).
    scale = np.sqrt(np.einsum("ij,ij->j", Phi, np.asarray(M @ Phi)))
    Phi = Phi / scale
    return Phi, np.sqrt(np.clip(w2, 0.0, None))


SOLVERS = {"reference": ReferenceSolver, "fast": FastSolver, "modal": ModalSolver}


def make_solver(name: str, **options) -> LinearSolver:
    """A solver by name: ``reference``, ``fast`` (default in runs) or ``modal``."""
    try:
        cls = SOLVERS[name]
    except KeyError:
        raise ValueError(f"unknown solver {name!r}; choose one of {', '.join(SOLVERS)}") from None
    return cls(**options)
