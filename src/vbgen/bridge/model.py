"""The bridge model object: node and element tables and :class:`BridgeModel`.

:class:`BridgeModel` is the object the rest of vbgen uses (docs/architecture.md, "Bridge
model"). It is built by :mod:`vbgen.bridge.build` (element models) or :mod:`vbgen.bridge.mtx`
(Matrix Market imports); this module imports neither, so the two builders can import it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp

from ..errors import InputError, Problem
from .spec import DIRS, BridgeSpec

__all__ = ["NodeTable", "ElementTable", "BridgeModel", "DIRS", "MAX_DAMPING_MODE"]

#: Highest mode number Rayleigh damping may be fitted to. The modes that matter in a crossing
#: are the first tens; fitting to mode k needs a Lanczos solve with about 2k vectors of the size
#: of the model (1000 modes of a 10⁵-DOF model: 1.6 GB), so a larger number is a typo.
MAX_DAMPING_MODE = 1000


@dataclass(frozen=True)
class NodeTable:
    """Node ids (as given in the file) and coordinates (n, 3), m."""

    ids: tuple
    xyz: np.ndarray

    def __len__(self) -> int:
        return len(self.ids)


@dataclass(frozen=True)
class ElementTable:
    """All line elements (beams, trusses, cables, two-node springs), one row each.

    ``axes[e]`` rows are the local x', y', z' unit vectors in global axes (for trusses/cables
    and springs y', z' are completed with the beam rule, so they are only informative).
    ``props`` holds per-element arrays E, G, A, Iy, Iz, J, m (kg/m), im (kg·m²/m),
    tension (N), E_eff (Pa: the Ernst modulus for cables, else E).
    """

    ids: tuple[str, ...]
    kind: np.ndarray          # (ne,) str: beam | truss | cable | spring
    nodes: np.ndarray         # (ne, 2) node rows
    length: np.ndarray        # (ne,)
    axes: np.ndarray          # (ne, 3, 3)
    section: tuple
    deck: np.ndarray          # (ne,) bool
    timoshenko: np.ndarray    # (ne,) bool
    props: dict[str, np.ndarray] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.ids)

    def of_kind(self, *kinds: str) -> np.ndarray:
        """Indices of the elements of the given kinds."""
        return np.nonzero(np.isin(self.kind, kinds))[0]

    def deck_beams(self) -> np.ndarray:
        """Indices of beam elements flagged ``deck: true``."""
        return np.nonzero((self.kind == "beam") & self.deck)[0]


def _empty_elements() -> ElementTable:
    return ElementTable(ids=(), kind=np.zeros(0, dtype="<U6"), nodes=np.zeros((0, 2), dtype=np.int64),
                        length=np.zeros(0), axes=np.zeros((0, 3, 3)), section=(), deck=np.zeros(0, bool),
                        timoshenko=np.zeros(0, bool), props={})


class BridgeModel:
    """A bridge's free-DOF matrices and everything needed to interpret them.

    Main attributes: ``nodes`` (NodeTable), ``elements`` (ElementTable; empty for an imported
    model), ``ndof``, ``T`` (6·n_nodes × ndof, u_full = T @ u_free), ``M``, ``K``, ``C`` (CSC,
    free DOFs), ``M_full``, ``K_full`` (6·n_nodes square, before reduction; for an imported model
    T M Tᵀ), ``deck_nodes`` (node rows), ``lanes_node`` (the YAML ``lanes`` block or None),
    ``rayleigh_coefficients`` (α, β), ``timings`` (s per stage).
    """

    def __init__(self, *, file: str, name: str, dimension: int, nodes: NodeTable, elements: ElementTable,
                 T: sp.csc_matrix, M: sp.csc_matrix, K: sp.csc_matrix, M_full: sp.csc_matrix | None,
                 K_full: sp.csc_matrix | None, deck_nodes: np.ndarray, lanes_node=None, spec: BridgeSpec | None = None,
                 node_where: dict | None = None, gravity: float = 9.81, free_full: np.ndarray | None = None,
                 matrix_files: dict[str, str] | None = None):
        self.file = file
        self.name = name
        self.dimension = dimension
        self.nodes = nodes
        self.elements = elements
        self.T = T.tocsc()
        self.M = M
        self.K = K
        self.M_full = M_full
        self.K_full = K_full
        self.deck_nodes = np.asarray(deck_nodes, dtype=np.int64)
        self.lanes_node = lanes_node
        self.roughness_node = spec.roughness_node if spec is not None else None
        self.spec = spec
        self.gravity = gravity
        self.rayleigh_coefficients = (0.0, 0.0)
        self.C = sp.csc_matrix(K.shape)
        self.timings: dict[str, float] = {}
        self._index = {str(i): r for r, i in enumerate(nodes.ids)}
        self._node_where = node_where or {}
        self._T_csr = self.T.tocsr()
        self._lu = None
        self._mechanism_checked = False
        # free DOF i is the full DOF free_full[i] of a node (a master node, never a slave)
        self.free_full = np.asarray(free_full, dtype=np.int64) if free_full is not None else \
            np.full(self.ndof, -1, dtype=np.int64)
        # an imported model: the files its matrices came from ("mass", "stiffness", "dof_map"),
        # so a problem found in K later (a mechanism, an indefinite K) names K's file
        self.matrix_files = dict(matrix_files) if matrix_files else None

    # -- notebook views ---------------------------------------------------------------------
    def _facts(self) -> list[tuple[str, str]]:
        """(label, value) pairs of :meth:`__repr__` and :meth:`_repr_html_`."""
        kinds, counts = np.unique(np.asarray(self.elements.kind, dtype=str), return_counts=True)
        elements = (f"{len(self.elements)} (" + ", ".join(f"{n} {k}" for k, n in zip(kinds, counts))
                    + ")") if len(self.elements) else "none (matrices imported)"
        a, b = self.rayleigh_coefficients
        return [("file", str(self.file)), ("dimension", f"{self.dimension}D"),
                ("nodes", str(self.n_nodes)), ("elements", elements),
                ("free DOFs", str(self.ndof)), ("deck nodes", str(len(self.deck_nodes))),
                ("Rayleigh damping", f"alpha = {a:.4g} 1/s, beta = {b:.4g} s")]

    def __repr__(self) -> str:
        f = dict(self._facts())
        return (f"BridgeModel({self.name!r}, {f['dimension']}, {f['nodes']} nodes, "
                f"{len(self.elements)} elements, {f['free DOFs']} free DOFs, file {f['file']!r})")

    def _repr_html_(self) -> str:
        import html
        rows = "".join(f"<tr><th style='text-align:left'>{html.escape(k)}</th>"
                       f"<td>{html.escape(v)}</td></tr>" for k, v in self._facts())
        return f"<div><b>BridgeModel</b> {html.escape(str(self.name))}<table>{rows}</table></div>"

    # -- indexing -------------------------------------------------------------------------
    @property
    def ndof(self) -> int:
        """Number of free DOFs."""
        return self.T.shape[1]

    @property
    def n_nodes(self) -> int:
        """Number of nodes."""
        return len(self.nodes)

    def node_index(self, node_id: Any) -> int:
        """Row of node ``node_id`` in ``nodes.xyz`` (ids compare as text: 1 == '1')."""
        try:
            return self._index[str(node_id)]
        except KeyError:
            raise KeyError(f"no node {node_id!r} in {self.file}") from None

    @staticmethod
    def full_dof(node_row: int, direction: str | int) -> int:
        """Full DOF index 6·row + position of ``direction`` in (ux uy uz rx ry rz)."""
        d = DIRS.index(direction) if isinstance(direction, str) else int(direction)
        return 6 * int(node_row) + d

    def node_T(self, node_row: int) -> tuple[np.ndarray, np.ndarray]:
        """Free DOFs a node depends on and the (6, k) block of ``T``: u_node = B @ u_free[cols]."""
        block = self._T_csr[6 * node_row:6 * node_row + 6]
        cols = np.unique(block.indices)
        return cols, block[:, cols].toarray()

    def free_dof_label(self, i: int) -> tuple[Any, str]:
        """(node id, direction) of free DOF ``i``."""
        full = int(self.free_full[i])
        if full < 0:
            return ("?", "?")
        return self.nodes.ids[full // 6], DIRS[full % 6]

    def to_free(self, f_full: np.ndarray) -> np.ndarray:
        """Full-DOF load vector(s) (6n[, k]) → free-DOF loads Tᵀ f (virtual work)."""
        return self.T.T @ f_full

    def to_full(self, u_free: np.ndarray) -> np.ndarray:
        """Free-DOF displacements → all node DOFs (6n[, k]) = T u."""
        return self.T @ u_free

    def nodal_load(self, loads: list[tuple[Any, str, float]]) -> np.ndarray:
        """Free-DOF load vector from (node id, direction, value) triples (N or N·m)."""
        f = np.zeros(6 * self.n_nodes)
        for node_id, d, v in loads:
            f[self.full_dof(self.node_index(node_id), d)] += v
        return self.to_free(f)

    def gravity_load(self) -> np.ndarray:
        """Self-weight as free-DOF loads: M (rigid translation −g·Z); exact for consistent mass."""
        if self.M_full is None:
            raise ValueError("gravity_load needs the full mass matrix")
        a = np.zeros(6 * self.n_nodes)
        a[2::6] = -self.gravity
        return self.to_free(self.M_full @ a)

    # -- damping --------------------------------------------------------------------------
    def rayleigh(self, alpha: float | None = None, beta: float | None = None, *,
                 frequencies: tuple[float, float] | None = None, modes: tuple[int, int] | None = None,
                 ratios: tuple[float, float] | None = None,
                 where: tuple[str, int | None, str] | None = None) -> tuple[float, float]:
        """Set C = αM + βK (eq. 1) and return (α, β).

        Give α, β directly; or two frequencies (Hz) or two 1-based mode numbers with their
        damping ratios ζ1, ζ2, from ζ_i = α/(2ω_i) + βω_i/2. A request that cannot be met is an
        :class:`InputError` located at ``where`` = (file, line, key), by default the ``damping``
        block of the bridge file: a mode number that is not a whole number in 1..the number of
        modes with mass (at most :data:`MAX_DAMPING_MODE`), two equal frequencies, or ratios
        that give α < 0 or β < 0 (negative damping of the lowest or the highest modes).
        """
        from .modal import rayleigh_coefficients
        place = where or self._damping_where()
        if frequencies is not None or modes is not None:
            if ratios is None:
                raise ValueError("ratios are needed with frequencies or modes")
            if modes is not None:
                frequencies = self._mode_frequencies(modes, place)
            f, z = _check_fit(frequencies, ratios, place)
            alpha, beta = rayleigh_coefficients(f, z)
            alpha, beta = max(alpha, 0.0), max(beta, 0.0)   # round-off below 0 (checked: ≥ 0)
        for v, name in ((alpha, "alpha"), (beta, "beta")):
            if v is not None and not (np.isfinite(v) and v >= 0):
                raise InputError(Problem(*place, f"Rayleigh {name} = {v!r} is not a finite number ≥ 0",
                                         f"give {name} ≥ 0 ({'1/s' if name == 'alpha' else 's'})"))
        alpha = float(alpha or 0.0)
        beta = float(beta or 0.0)
        self.rayleigh_coefficients = (alpha, beta)
        self.C = (alpha * self.M + beta * self.K).tocsc()
        return alpha, beta

    def _damping_where(self) -> tuple[str, int | None, str]:
        """(file, line, key) of the bridge file's damping block (for problems with it)."""
        d = self.spec.damping if self.spec is not None else None
        if d is not None:
            return self.file, d.where.line, d.where.key
        return self.file, None, "damping"

    def n_mass_modes(self) -> int:
        """Number of modes with a finite frequency: the free DOFs less the massless ones (a
        zero diagonal of M, e.g. the rotations of lumped-mass beams)."""
        return int(self.ndof - np.count_nonzero(self.M.diagonal() == 0))

    def _mode_frequencies(self, modes, place) -> tuple[float, float]:
        """Frequencies (Hz) of two 1-based mode numbers, checked against the modes there are."""
        file, line, key = place
        avail = min(self.n_mass_modes(), MAX_DAMPING_MODE)
        whole = (isinstance(modes, (tuple, list)) and len(modes) == 2
                 and all(isinstance(k, (int, np.integer)) and not isinstance(k, bool) for k in modes))
        if not whole or modes[0] == modes[1] or min(modes) < 1 or max(modes) > avail:
            have = (f"the model has {self.ndof} free DOFs and {self.n_mass_modes()} modes with mass"
                    + (f"; Rayleigh damping is fitted to modes 1..{MAX_DAMPING_MODE} at most"
                       if self.n_mass_modes() > MAX_DAMPING_MODE else ""))
            raise InputError(Problem(file, line, f"{key}.modes",
                                     f"damping modes {_show(modes)} must be two distinct whole mode "
                                     f"numbers in 1..{avail} ({have})",
                                     f"choose two modes between 1 and {avail}, e.g. modes: [1, {min(avail, 5)}]"
                                     if avail >= 2 else "give the damping by alpha and beta instead"))
        res = self.modal(int(max(modes)))
        f = [float(res.frequencies[int(k) - 1]) for k in modes]
        for k, fk in zip(modes, f):
            if not (np.isfinite(fk) and fk > 0):
                raise InputError(Problem(file, line, f"{key}.modes", f"mode {k} has no finite positive "
                                         f"frequency ({fk!r} Hz)", "choose a lower mode number"))
        return f[0], f[1]

    # -- solves ---------------------------------------------------------------------------
    def factor_K(self):
        """Sparse LU of K (cached). A mechanism is reported as an InputError naming DOFs."""
        if self._lu is None:
            from .modal import check_mechanism
            self._lu = check_mechanism(self)
        return self._lu

    def static(self, f_free: np.ndarray) -> np.ndarray:
        """Static displacements K u = f over the free DOFs (f: (ndof,) or (ndof, k))."""
        lu = self.factor_K()
        return lu.solve(np.asarray(f_free, dtype=float))

    def modal(self, n: int, sigma: float | None = None):
        """Lowest ``n`` modes (see :func:`vbgen.bridge.modal.modal_analysis`)."""
        from .modal import modal_analysis
        return modal_analysis(self, n, sigma=sigma)

    def mechanism_problem(self, labels: list[tuple[Any, str]], why: str) -> Problem:
        """A Problem naming the free DOFs of a mechanism, located at the first node's line."""
        nodes_seen: dict[str, list[str]] = {}
        for nid, d in labels:
            nodes_seen.setdefault(str(nid), []).append(d)
        # nodes with the same moving directions are summarised together
        groups: dict[str, list[str]] = {}
        for nid, ds in nodes_seen.items():
            groups.setdefault("/".join(ds), []).append(nid)
        parts = []
        for ds, nids in groups.items():
            if len(nids) <= 8:
                parts.extend(f"node {nid} {ds}" for nid in nids)
            else:
                parts.append(f"{ds} at {len(nids)} nodes ({', '.join(nids[:4])}, …, {nids[-1]})")
        more = ""
        if len(parts) > 16:
            more = f" and {len(parts) - 16} more"
            parts = parts[:16]
        message = f"the model is a mechanism ({why}): free DOFs {', '.join(parts)}{more}"
        if self.matrix_files:
            return Problem(self.matrix_files["stiffness"], None, "", message,
                           "restrain these DOFs in the program that made K (leave them out of M, K "
                           "and the dof map), or give the stiffness that holds them")
        first = next(iter(nodes_seen), None)
        w = self._node_where.get(first)
        return Problem(self.file, w.line if w else None, w.key if w else "supports", message,
                       "add supports (fix or spring) or elements that restrain these DOFs")

    def indefinite_problem(self, ratio: np.ndarray | None, pivots: np.ndarray | None) -> Problem:
        """A Problem for a stiffness matrix that is not positive definite: ``pivots`` are its
        LDLᵀ pivots per DOF and ``ratio`` the pivots over |K_ii| (None if the factorisation had to
        leave the diagonal, which a positive definite matrix never makes it do)."""
        if ratio is None or pivots is None:
            detail = "its LDLᵀ factorisation met a zero pivot (a positive definite K never does)"
            i = None
        else:
            bad = ~np.isfinite(ratio) | (ratio < 0)
            i = int(np.argmin(np.where(np.isfinite(ratio), ratio, -np.inf)))
            nid, d = self.free_dof_label(i)
            detail = (f"its LDLᵀ factorisation has {int(bad.sum())} negative pivot(s), i.e. as many "
                      f"modes with ω² < 0; the most negative, {pivots[i]:.6g}, is at free DOF {i} "
                      f"(node {nid} {d}; K[{i + 1},{i + 1}] = {self.K[i, i]:.6g})")
        message = f"the stiffness matrix is not positive semi-definite: {detail}"
        fix = ("check the sign and units of K; an unstable model (members compressed beyond "
               "buckling, negative springs) cannot be simulated")
        if self.matrix_files:
            key = f"row {i + 1}" if i is not None else ""
            return Problem(self.matrix_files["stiffness"], None, key, message, fix)
        nid = self.free_dof_label(i)[0] if i is not None else None
        w = self._node_where.get(str(nid)) if nid is not None else None
        return Problem(self.file, w.line if w else None, w.key if w else "elements", message, fix)


def _check_zero_stiffness(model: BridgeModel) -> None:
    """Free DOFs with no stiffness at all (a node with nothing attached in that direction)."""
    diag = model.K.diagonal()
    scale = np.abs(diag).max() if len(diag) else 0.0
    zero = np.nonzero(np.abs(diag) <= 1e-14 * max(scale, 1e-300))[0]
    if len(zero):
        labels = [model.free_dof_label(i) for i in zero]
        raise InputError(model.mechanism_problem(labels, "these DOFs have no stiffness"))


def _show(v: Any) -> str:
    """A short text of a user value for a message (a list, or its repr cut to 40 characters)."""
    text = repr(list(v)) if isinstance(v, (tuple, list)) else repr(v)
    return text if len(text) <= 40 else text[:37] + "..."


def _check_fit(frequencies, ratios, place) -> tuple[np.ndarray, np.ndarray]:
    """Two distinct positive frequencies (Hz) and two ratios in [0, 1) that give α, β ≥ 0.

    With ω1 < ω2, β ≥ 0 iff ζ2·ω2 ≥ ζ1·ω1 and α ≥ 0 iff ζ1·ω2 ≥ ζ2·ω1: ζ2/ζ1 between
    f1/f2 and f2/f1. Outside, C = αM + βK has a negative part and a run gains energy.
    """
    f = np.asarray(frequencies, dtype=float).ravel()
    z = np.asarray(ratios, dtype=float).ravel()
    if f.shape != (2,) or not np.all(np.isfinite(f)) or f.min() <= 0:
        raise InputError(Problem(*place, f"damping frequencies {_show(frequencies)} are not two positive "
                                 "numbers (Hz)", "give two frequencies in Hz, e.g. [0.5, 5.0]"))
    if z.shape != (2,) or not np.all(np.isfinite(z)) or z.min() < 0 or z.max() >= 1:
        raise InputError(Problem(*place, f"damping ratios {_show(ratios)} are not two numbers in [0, 1)",
                                 "give e.g. ratios: [0.01, 0.01] for 1 %"))
    if abs(f[1] - f[0]) <= 1e-9 * f.max():
        raise InputError(Problem(*place, f"the two damping frequencies are equal ({f[0]:.6g} Hz); "
                                 "Rayleigh damping needs two different ones",
                                 "choose two modes (or frequencies) of different frequency"))
    lo, hi = (0, 1) if f[0] < f[1] else (1, 0)
    slack = 1e-12 * z.max()
    if z[hi] * f[hi] < z[lo] * f[lo] - slack or z[lo] * f[hi] < z[hi] * f[lo] - slack:
        raise InputError(Problem(*place, f"ratios {_show(ratios)} at {f[0]:.6g} Hz and {f[1]:.6g} Hz give "
                                 "α < 0 or β < 0: C = αM + βK would feed energy into the lowest or "
                                 "the highest modes",
                                 "give ratios whose quotient ζ2/ζ1 lies between f1/f2 and f2/f1 "
                                 "(equal ratios always do)"))
    return f, z
