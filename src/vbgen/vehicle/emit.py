"""Stage 5 of the vehicle compiler: the generated module's text.

Input: :class:`~vbgen.vehicle.extract.VehicleBlocks`. Output: Python source (numpy + numba only)
rendered from ``templates/vehicle_module.py.jinja``.

Steps:

1. Flatten every output into fixed sparsity patterns (module constants ``FF_PAIRS``,
   ``T_PAIRS``, ``VC_PAIRS``, ``CC_PAIRS``): kernels write flat values, which numba compiles
   2–5× faster than 2-D matrix writes (measured when the template was designed).
2. The vehicle matrices are emitted in factored form: the sparse full-DOF blocks Mf, Cf, Kf and
   the elimination T, multiplied numerically (M = Tᵀ Mf T) in ``vehicle_matrices``. This keeps
   the generated code linear in the number of bodies even when a chain of pivots makes T dense.
   The contact coupling Kvc = Tᵀ Kvcf is sparse and written out.
3. One ``sympy.cse`` over all outputs at once; each kernel then gets the common terms it needs.
4. The static contact forces need the static equilibrium: the constrained full-DOF system
   ``[[Kf + ρ Gcᵀ Gc, Gcᵀ], [Gc, 0]] [q; λ] = [Gf; 0]`` (augmented: the same solution, a
   positive definite leading block, see ``_augment``) is solved by a sparse LDLᵀ factorisation
   unrolled into straight-line code (no allocation). Its pivot order is minimum degree among the
   pivots that are clearly nonzero at the default parameters, the DOFs before the multipliers.
5. Each parameter is printed as a slot of the flat ``p`` array; every set is ordered, so the
   same input gives byte-identical text.
6. The bodies' CG positions (``BODY_NAMES``, ``body_cgs``) get a cse of their own, printed as a
   plain-Python function (called once per vehicle and run): the other kernels' text does not
   depend on them. ``elimination_matrix`` reuses the T values of the full-DOF kernel.
"""

from __future__ import annotations

import hashlib
import heapq
import re
from dataclasses import dataclass
from importlib import resources

import jinja2
import numpy as np
import sympy as sp
from sympy.printing.numpy import NumPyPrinter
from sympy.printing.precedence import precedence

from .. import __version__
from ..errors import DerivationError, Problem
from .extract import VehicleBlocks
from .write import DIGEST_PLACEHOLDER, DIGEST_PREFIX, stamp_digest

TEMPLATE = "vehicle_module.py.jinja"


def template_digest() -> str:
    """sha256 over the templates a generated module is rendered from (part of the cache key of
    vehicles compiled on demand: a template change recompiles them)."""
    h = hashlib.sha256()
    folder = resources.files("vbgen.templates")
    for entry in sorted(folder.iterdir(), key=lambda e: e.name):
        if entry.name.endswith(".jinja"):
            h.update(entry.name.encode() + b"\0" + entry.read_bytes() + b"\0")
    return h.hexdigest()
#: A binary arithmetic operator in printed code (``**`` counts once; a leading minus of a
#: number or name counts too, as a negation).
_OPERATOR = re.compile(r"\*\*|[-+*/]")


class _Printer(NumPyPrinter):
    """Prints parameters as ``p[i]`` and everything else as numba-friendly Python."""

    def __init__(self, slots: dict[sp.Symbol, str]):
        # order="none": print the arguments in sympy's canonical order (sorted at construction
        # by Basic.compare, not by hash), which is deterministic and much faster than sorting
        # every Add again while printing.
        super().__init__({"fully_qualified_modules": True, "inline": True, "order": "none"})
        self._slots = slots

    def _print_Symbol(self, expr):
        if expr in self._slots:
            return self._slots[expr]
        return super()._print_Symbol(expr)

    def _print_Pow(self, expr, rational=False):
        # Integer powers stay integer (x**2, 1.0/x**2): the numpy printer would give x**(-2.0).
        if expr.exp.is_Integer:
            base = self.parenthesize(expr.base, precedence(expr), strict=True)
            n = int(expr.exp)
            if n > 0:
                return f"{base}**{n}"
            return f"1.0/{base}" if n == -1 else f"1.0/{base}**{-n}"
        return super()._print_Pow(expr, rational=rational)

    def _print_Float(self, expr):
        return repr(float(expr))

    def _print_Rational(self, expr):
        return f"({expr.p}/{expr.q})" if expr.q != 1 else f"{expr.p}.0"

    def _print_Integer(self, expr):
        return f"{int(expr)}.0"


@dataclass(frozen=True)
class Kernel:
    """One kernel body: common-term assignments and named output expressions (printed)."""

    assigns: tuple[tuple[str, str], ...]
    outputs: tuple[str, ...]


def _pattern(mats, rows: int, cols: int, extra=()) -> list[tuple[int, int]]:
    """Row-major (i, j) positions where any of ``mats`` is nonzero (plus ``extra``)."""
    nz = set(extra)
    for m in mats:
        nz.update(k for k, v in m.todok().items() if v != 0)
    return sorted(nz)


def _ldl_program(A: dict, b: list[sp.Expr], An: np.ndarray, fresh,
                 file: str = "<vehicle>", first: int | None = None) -> tuple[list, list]:
    """Straight-line LDLᵀ solve of the symmetric system A x = b (A: {(i, j): expr}, both
    triangles). The pivot order is minimum degree among the pivots whose value at the default
    parameters (``An``, dense) is clearly nonzero, ties by index: deterministic; the rows
    ``0 … first−1`` are all eliminated before any later one (for a saddle-point system whose
    leading block is positive definite, the later block's Schur complement is then definite
    too, so no pivot can vanish). Returns the assignments (symbol, expression) and the
    solution entries."""
    n = len(b)
    A = {k: v for k, v in A.items() if v != 0}
    An = np.array(An, dtype=float)
    # Symmetric scaling for the pivot test only (the program is exact): unit diagonal where
    # there is one, and rows without a diagonal (constraint multipliers) scaled to unit
    # largest coupling, so that a Schur complement of order (G²/k) is not mistaken for zero.
    d = np.abs(np.diag(An)).copy()
    sc = np.where(d > 0, 1.0 / np.sqrt(np.where(d > 0, d, 1.0)), 1.0)
    for i in np.flatnonzero(d == 0):
        big = np.abs(An[i] * sc).max() if An.size else 0.0
        sc[i] = 1.0 / big if big > 0 else 1.0
    An = An * np.outer(sc, sc)
    scale = 1.0
    prog: list[tuple[sp.Symbol, sp.Expr]] = []

    def bind(expr):
        if expr == 0 or expr.is_Symbol or expr.is_Number:
            return expr
        s = fresh()
        prog.append((s, expr))
        return s

    left = set(range(n))
    nbr = {i: set() for i in range(n)}
    for i, j in A:
        if i != j:
            nbr[i].add(j)
    order: list[int] = []
    L: dict[tuple[int, int], sp.Expr] = {}
    D: dict[int, sp.Expr] = {}
    first = n if first is None else first
    while left:
        phase = [k for k in left if k < first] or sorted(left)
        cands = [k for k in phase if abs(An[k, k]) > 1e-10 * scale]
        if not cands:
            raise DerivationError(Problem(file, None, "constraints",
                                          "the static equilibrium cannot be factorised with "
                                          "1×1 pivots", "report this vehicle to the vbgen "
                                          "maintainers"))
        k = min(cands, key=lambda v: (len(nbr[v] & left), v))
        left.remove(k)
        rest = sorted(nbr[k] & left)
        D[k] = bind(A.get((k, k), sp.S.Zero))
        for i in rest:
            L[(i, k)] = bind(A[(i, k)] / D[k])
        for ii, i in enumerate(rest):
            for j in rest[: ii + 1]:
                upd = A.get((i, j), sp.S.Zero) - L[(i, k)] * A[(j, k)]
                A[(i, j)] = bind(upd)
                if i != j:
                    A[(j, i)] = A[(i, j)]
                    nbr[i].add(j)
                    nbr[j].add(i)
        if rest:
            col = An[rest, k].copy()
            An[np.ix_(rest, rest)] -= np.outer(col, col) / An[k, k]
        order.append(k)
    pos = {k: t for t, k in enumerate(order)}
    y = {}
    for k in order:  # forward: L y = b
        acc = b[k] - sp.Add(*[L[(k, j)] * y[j] for j in order[: pos[k]] if (k, j) in L])
        y[k] = bind(acc)
    x = {}
    for k in reversed(order):  # backward: D Lᵀ x = y
        acc = y[k] / D[k] - sp.Add(*[L[(i, k)] * x[i] for i in order[pos[k] + 1:] if (i, k) in L])
        x[k] = bind(acc)
    return prog, [x[i] for i in range(n)]


def _dependence_order(assigns: list[tuple[sp.Symbol, sp.Expr]], *, file: str = "<vehicle>",
                      what: str = "a kernel") -> list[tuple[sp.Symbol, sp.Expr]]:
    """``assigns`` reordered so that every symbol is defined before it is used.

    A stable topological sort: among the assignments whose inputs are all defined, the one that
    comes first in ``assigns`` goes next, so a list that is already in dependence order is left
    as it is (the emitted text does not change) and the result is deterministic. The order does
    not depend on what ``sympy.cse`` happens to extract: a common term that multiplies a symbol
    of the static program (``f…``) is placed after that symbol's definition. A cycle cannot come
    from the stages before this one; it is reported as a compiler error all the same.
    """
    index = {s: i for i, (s, _) in enumerate(assigns)}
    waits_on = [{index[t] for t in e.free_symbols if t in index} for _, e in assigns]
    users: dict[int, list[int]] = {}
    for i, deps in enumerate(waits_on):
        for d in deps:
            users.setdefault(d, []).append(i)
    pending = [len(d) for d in waits_on]
    ready = [i for i, n in enumerate(pending) if n == 0]
    heapq.heapify(ready)
    order: list[int] = []
    while ready:
        i = heapq.heappop(ready)
        order.append(i)
        for u in users.get(i, ()):
            pending[u] -= 1
            if pending[u] == 0:
                heapq.heappush(ready, u)
    if len(order) != len(assigns):
        stuck = sorted(str(assigns[i][0]) for i in range(len(assigns)) if pending[i])
        raise DerivationError(Problem(file, None, "emit",
                                      f"the definitions of {what} depend on each other in a "
                                      f"cycle ({', '.join(stuck[:6])})",
                                      "report this vehicle file to the vbgen maintainers"))
    return [assigns[i] for i in order]


def _needed(outputs: list[sp.Expr], replacements) -> list[tuple[sp.Symbol, sp.Expr]]:
    """The definitions of ``replacements`` that ``outputs`` use, directly or through others."""
    defs = dict(replacements)
    need: set[sp.Symbol] = set()
    stack = [s for e in outputs for s in e.free_symbols if s in defs]
    while stack:
        s = stack.pop()
        if s in need:
            continue
        need.add(s)
        stack.extend(t for t in defs[s].free_symbols if t in defs and t not in need)
    return [(s, e) for s, e in replacements if s in need]


def _check_defined(assigns, outputs, inputs: set[sp.Symbol], file: str, what: str) -> None:
    """Every symbol a kernel reads is a parameter or defined above its use (else a compiler
    error naming the symbol: generated code must never fail with an undefined name)."""
    known = set(inputs)
    steps = [(f"{s} uses", e, s) for s, e in assigns] + [("an output uses", e, None)
                                                         for e in outputs]
    for who, e, defines in steps:
        missing = sorted(str(t) for t in e.free_symbols if t not in known)
        if missing:
            raise DerivationError(Problem(file, None, "emit",
                                          f"in {what}, {who} {', '.join(missing[:6])} before "
                                          "it is defined", "report this vehicle file to the "
                                          "vbgen maintainers"))
        if defines is not None:
            known.add(defines)


def _augment(A: dict, An: np.ndarray, cname: dict, nf: int) -> None:
    """Make the leading block of the static saddle-point system positive definite, in place.

    The system [[Kf, Gcᵀ], [Gc, 0]] [q; λ] = [Gf; 0] has a Kf that is only positive definite
    on the constraints' null space: a DOF held by a constraint alone (a linear constraint
    fixing a surge, a pivot carrying a body) has no stiffness of its own, and 1×1 pivots then
    meet zeros. Adding ρ·Gcᵀ Gc to Kf changes nothing of the solution (Gc q = 0 there) and makes
    the block positive definite, so every DOF pivot is positive and, eliminated first, leaves
    the multipliers a negative definite Schur complement (the augmented Lagrangian). ρ is a
    power of ten of the size of Kf's diagonal over Gc's squared rows at the defaults: it only
    sets the scaling, not the answer.
    """
    if not cname:
        return
    nr = 1 + max(r for r, _ in cname)
    Gn = np.zeros((nr, nf))
    for (r, i) in cname:
        Gn[r, i] = An[nf + r, i]
    kdiag = np.abs(np.diag(An)[:nf]).max(initial=0.0)
    gsq = (Gn ** 2).sum(axis=1).max(initial=0.0)
    ratio = kdiag / gsq if kdiag > 0 and gsq > 0 else 1.0
    rho = 10.0 ** round(float(np.log10(ratio)))
    An[:nf, :nf] += rho * Gn.T @ Gn
    rows: dict[int, list[tuple[int, sp.Symbol]]] = {}
    for (r, i), sym in sorted(cname.items()):
        rows.setdefault(r, []).append((i, sym))
    weight = sp.Float(rho)
    for r in sorted(rows):
        for i, si in rows[r]:
            for j, sj in rows[r]:
                A[(i, j)] = A.get((i, j), sp.S.Zero) + weight * si * sj


def _kernel(outputs: list[sp.Expr], assigns, printer) -> Kernel:
    """A kernel body from its (dependence-ordered) assignments and its outputs, printed."""
    return Kernel(tuple((printer.doprint(s), printer.doprint(e)) for s, e in assigns),
                  tuple(printer.doprint(e) for e in outputs))


def _num(x: float) -> str:
    return repr(float(x))


def _cg_kernel(blocks: VehicleBlocks, printer, params_set: set[sp.Symbol]) -> Kernel:
    """The body CG positions (x, y, z per body, flat, in ``blocks.body_cg`` order) as a kernel
    of their own: a separate cse, so that adding them leaves the other kernels' text as it
    was. The CGs are plain expressions of the parameters (derived parameters substituted)."""
    flat = [sp.sympify(v) for _, cg in blocks.body_cg for v in cg]
    replacements, reduced = sp.cse(flat, symbols=sp.numbered_symbols("x"), order="canonical")
    src = blocks.source_path
    what = "the body CG positions"
    assigns = _dependence_order(list(replacements), file=src, what=what)
    _check_defined(assigns, reduced, params_set, src, what)
    return _kernel(reduced, assigns, printer)


@dataclass(frozen=True)
class _Patterns:
    """The fixed sparsity patterns of the outputs (row-major (i, j) positions) and the terms of
    the contact coupling products Kvc = Tᵀ Kvcf, Cvc = Tᵀ Cvcf at each position of ``vc``."""

    ff: list[tuple[int, int]]  # full-DOF blocks Mf, Cf, Kf
    tp: list[tuple[int, int]]  # elimination T
    vc: list[tuple[int, int]]  # vehicle–contact coupling Kvc, Cvc
    cc: list[tuple[int, int]]  # contact–contact Kcc, Ccc, Mcc
    kvc: dict[tuple[int, int], list]
    cvc: dict[tuple[int, int], list]


def _patterns(blocks: VehicleBlocks) -> _Patterns:
    """Step 1: the sparsity patterns, and the sparse products Tᵀ Kvcf, Tᵀ Cvcf (with the
    elimination symbols)."""
    nf, nv, nc = len(blocks.full_dofs), blocks.nv, blocks.nc
    T = blocks.T
    ff = _pattern((blocks.Mf, blocks.Cf, blocks.Kf), nf, nf)
    tp = _pattern((T,), nf, nv)
    t_rows: dict[int, list[tuple[int, sp.Expr]]] = {}
    for i, j in tp:
        t_rows.setdefault(i, []).append((j, T[i, j]))
    kvc: dict[tuple[int, int], list] = {}
    cvc: dict[tuple[int, int], list] = {}
    for src, dst in ((blocks.Kvcf, kvc), (blocks.Cvcf, cvc)):
        for (i, j), v in sorted(src.todok().items()):
            for k, t in t_rows.get(i, []):
                dst.setdefault((k, j), []).append(t * v)
    vc = sorted(set(kvc) | set(cvc))
    cc = _pattern((blocks.Kcc, blocks.Ccc), nc, nc,
                  extra=[(i, i) for i in range(nc) if blocks.Mc[i] != 0])
    return _Patterns(ff, tp, vc, cc, kvc, cvc)


@dataclass(frozen=True)
class _Static:
    """The static equilibrium as a straight-line program over symbols standing for the entries
    of Kf (``kname``), Gc (``cname``) and Gf (``gname``), which the shared cse block defines;
    ``prog`` is the LDLᵀ program and ``qf`` the full-DOF solution."""

    kname: dict[tuple[int, int], sp.Symbol]
    cname: dict[tuple[int, int], sp.Symbol]
    gname: dict[int, sp.Symbol]
    prog: list[tuple[sp.Symbol, sp.Expr]]
    qf: list[sp.Expr]


def _static_program(blocks: VehicleBlocks, ff: list[tuple[int, int]]) -> _Static:
    """Step 4: the augmented saddle-point system of the static equilibrium (``_augment``) and
    its LDLᵀ solve, unrolled (pivot order chosen on the numbers at the default parameters)."""
    nf = len(blocks.full_dofs)
    nr = blocks.Gc.shape[0]
    kname = {(i, j): sp.Symbol(f"K_{i}_{j}") for i, j in ff if blocks.Kf[i, j] != 0}
    cname = {(r, i): sp.Symbol(f"Gc_{r}_{i}") for (r, i), v in sorted(blocks.Gc.todok().items())
             if v != 0}
    gname = {i: sp.Symbol(f"G_{i}") for (i, _), v in sorted(blocks.Gf.todok().items()) if v != 0}
    A: dict = dict(kname)
    for (r, i), sym in cname.items():
        A[(nf + r, i)] = sym
        A[(i, nf + r)] = sym
    num = blocks.numeric()
    defaults = _defaults(blocks)
    An = np.zeros((nf + nr, nf + nr))
    An[:nf, :nf] = num["Kf"]
    for (r, i) in cname:
        An[nf + r, i] = An[i, nf + r] = float(blocks.Gc[r, i].xreplace(defaults))
    _augment(A, An, cname, nf)
    counter = iter(range(10**9))
    prog, sol = _ldl_program(A, [gname.get(i, sp.S.Zero) for i in range(nf)] + [sp.S.Zero] * nr,
                             An, lambda: sp.Symbol(f"f{next(counter)}"), blocks.source_path,
                             first=nf)
    return _Static(kname, cname, gname, prog, sol[:nf])


def _defaults(blocks: VehicleBlocks) -> dict[sp.Symbol, float]:
    """Each parameter symbol's default value."""
    return {s: v for s, v in zip(blocks.param_symbols, blocks.param_defaults)}


def _output_groups(blocks: VehicleBlocks, pat: _Patterns,
                   static: _Static) -> dict[str, list[sp.Expr]]:
    """Every output of the module, flattened along its pattern, by group (in the order the
    shared cse sees them: the order fixes the text)."""
    T = blocks.T
    kvcf = blocks.Kvcf.todok()
    qf = static.qf
    return {
        "Mf": [blocks.Mf[i, j] for i, j in pat.ff], "Cf": [blocks.Cf[i, j] for i, j in pat.ff],
        "Kf": [blocks.Kf[i, j] for i, j in pat.ff], "T": [T[i, j] for i, j in pat.tp],
        "Kvc": [sp.Add(*pat.kvc.get(key, [])) for key in pat.vc],
        "Cvc": [sp.Add(*pat.cvc.get(key, [])) for key in pat.vc],
        "Kcc": [blocks.Kcc[i, j] for i, j in pat.cc], "Ccc": [blocks.Ccc[i, j] for i, j in pat.cc],
        "Mcc": [blocks.Mc[i] if i == j else sp.S.Zero for i, j in pat.cc],
        "Kent": [blocks.Kf[i, j] for (i, j) in static.kname],
        "Gcent": [blocks.Gc[r, i] for (r, i) in static.cname],
        "Gent": [blocks.Gf[i] for i in static.gname],
        "Fst": [blocks.Mc[j] * blocks.gravity
                + sp.Add(*[v * qf[i] for (i, jj), v in sorted(kvcf.items()) if jj == j])
                for j in range(blocks.nc)],
        "x": list(blocks.contact_x), "y": list(blocks.contact_y),
    }


def _kernels(blocks: VehicleBlocks, groups: dict[str, list[sp.Expr]], static: _Static,
             printer: _Printer) -> dict[str, Kernel]:
    """Steps 3 and 6: one cse over every output at once, then each kernel with the common terms
    it needs (sorted by dependence and checked, whatever cse found). Keys: ``full``,
    ``contact``, ``positions``, ``static`` and ``cg`` (the CGs have a cse of their own)."""
    order = list(groups)
    flat = [sp.sympify(e) for key in order for e in groups[key]]
    # One cse over every output at once (the default cse left the fewest operations, fewer and
    # faster than optimizations='basic', when this was measured at 20 DOF). The
    # static program's symbols (f*, K_*, G_*) are opaque to it.
    replacements, reduced = sp.cse(flat, symbols=sp.numbered_symbols("x"), order="canonical")
    red: dict[str, list[sp.Expr]] = {}
    pos = 0
    for key in order:
        red[key] = reduced[pos: pos + len(groups[key])]
        pos += len(groups[key])

    # The elimination's coefficients come first: the cse terms may use them.
    replacements = list(blocks.tdefs) + list(replacements)
    params_set = set(blocks.param_symbols)
    src = blocks.source_path

    def kernel(outputs, what, extra=()):
        extra = list(extra)
        used = list(outputs) + [e for _, e in extra]
        assigns = _dependence_order(_needed(used, replacements) + extra, file=src, what=what)
        _check_defined(assigns, outputs, params_set, src, what)
        return _kernel(outputs, assigns, printer)

    out = {
        "full": kernel(red["Mf"] + red["Cf"] + red["Kf"] + red["T"], "the full-DOF matrices"),
        "contact": kernel(red["Kvc"] + red["Cvc"] + red["Kcc"] + red["Ccc"] + red["Mcc"],
                          "the contact matrices"),
        "positions": kernel(red["x"] + red["y"], "the contact positions"),
    }
    ent = dict(zip(list(static.kname.values()) + list(static.cname.values())
                   + list(static.gname.values()), red["Kent"] + red["Gcent"] + red["Gent"]))
    # The static forces: the entries of Kf, Gc and Gf, the LDLᵀ program over them, and the
    # forces from its solution. cse sees the program's symbols as opaque, so a common term of
    # the forces may multiply one (f30·kt): it must come after the program defines f30. One
    # dependence order over all three places every definition after the ones it reads.
    out["static"] = kernel(red["Fst"], "the static contact forces",
                           extra=list(ent.items()) + list(static.prog))
    out["cg"] = _cg_kernel(blocks, printer, params_set)
    return out


def _operation_count(kernels) -> int:
    """Operation count of the generated arithmetic (each +, -, *, /, ** of every kernel once)."""
    printed = [rhs for k in kernels for _, rhs in k.assigns]
    printed += [e for k in kernels for e in k.outputs]
    return sum(len(_OPERATOR.findall(text)) for text in printed)


def _render_template(blocks: VehicleBlocks, pat: _Patterns, kernels: dict[str, Kernel],
                     source_path: str) -> str:
    """The module text from the jinja2 template (constants, patterns, kernels), with
    ``source_path`` in its header."""
    defaults = _defaults(blocks)
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(resources.files("vbgen.templates"))),
        keep_trailing_newline=True, trim_blocks=True, lstrip_blocks=True,
        undefined=jinja2.StrictUndefined, autoescape=False)
    template = env.get_template(TEMPLATE)
    ops = _operation_count([kernels[k] for k in ("full", "contact", "positions", "static", "cg")])
    return template.render(
        template_name=TEMPLATE,
        vbgen_version=__version__,
        sympy_version=sp.__version__,
        source_path=source_path.replace("\\", "/"),
        source_hash=blocks.source_hash,
        digest_line=DIGEST_PREFIX + DIGEST_PLACEHOLDER,
        ops=int(ops),
        name=blocks.name,
        dof_names=blocks.dof_names,
        full_dofs=blocks.full_dofs,
        contact_names=blocks.contact_names,
        contact_track=blocks.contact_track,
        param_names=blocks.param_names,
        param_defaults=[_num(v) for v in blocks.param_defaults],
        contact_x=[_num(sp.sympify(e).xreplace(defaults)) for e in blocks.contact_x],
        contact_y=[_num(sp.sympify(e).xreplace(defaults)) for e in blocks.contact_y],
        nv=blocks.nv, nc=blocks.nc, nf=len(blocks.full_dofs),
        ff=pat.ff, tp=pat.tp, vc=pat.vc, cc=pat.cc,
        k_full=kernels["full"], k_contact=kernels["contact"], k_positions=kernels["positions"],
        k_static=kernels["static"],
        nff=len(pat.ff), nt=len(pat.tp), nvc=len(pat.vc), ncc=len(pat.cc),
        body_names=[name for name, _ in blocks.body_cg],
        body_cg=[[_num(sp.sympify(v).xreplace(defaults)) for v in cg] for _, cg in blocks.body_cg],
        k_cg=kernels["cg"],
    )


def render(blocks: VehicleBlocks, *, source_path: str | None = None) -> str:
    """Stage 5: the generated module's text for ``blocks`` (deterministic): the patterns, the
    static program, the shared cse and the kernels, then the template, then the digest of the
    text in its header (:func:`~vbgen.vehicle.write.stamp_digest`)."""
    pat = _patterns(blocks)
    static = _static_program(blocks, pat.ff)
    groups = _output_groups(blocks, pat, static)
    printer = _Printer({s: f"p[{i}]" for i, s in enumerate(blocks.param_symbols)})
    kernels = _kernels(blocks, groups, static, printer)
    header_source = source_path if source_path is not None else blocks.source_path
    # the header's digest covers the whole text, so it is filled in last
    return stamp_digest(_render_template(blocks, pat, kernels, header_source))


def text_hash(text: str) -> str:
    """SHA-256 of a generated text (for tests and the cache key)."""
    return hashlib.sha256(text.encode("utf-8")).hexdigest()
