"""Stage 1 of the vehicle compiler: the validated vehicle specification.

Input: a vehicle YAML file (see ``docs/vehicle-format.md``). Output: a frozen
:class:`VehicleSpec` in which every number is a sympy expression of parameter symbols (or a
plain number), every name is a validated identifier and every reference resolves.

The data classes below are the contract between the loader (this module) and the later stages
(``model`` → ``derive`` → ``extract`` → ``emit`` → ``write``). Positions are in the vehicle frame
of ``docs/conventions.md`` (x forward, y left, z up).
"""

from __future__ import annotations

import graphlib
import hashlib
import keyword
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable

import sympy as sp

from ..errors import InputError, Problem, ProblemCollector
from ..expr import (RESERVED_NAMES, check_magnitude, number_from_float, parse_expression,
                    suggest)
from ..validate import unknown_keys
from ..yamlio import Node, file_hash, load_yaml, load_yaml_text

#: The six rigid-body DOFs a body may have, in this order.
DOF_KINDS: tuple[str, ...] = ("x", "y", "z", "roll", "pitch", "yaw")

#: Vector = tuple of three sympy expressions (x, y, z) in the vehicle frame.
Vector = tuple[sp.Expr, sp.Expr, sp.Expr]


@dataclass(frozen=True)
class Parameter:
    """A named number. Its sympy symbol is ``sympy.Symbol(name, real=True)``."""

    name: str
    value: float
    line: int | None = None


@dataclass(frozen=True)
class Body:
    """A rigid body: mass (kg), inertia tensor about its CG (kg·m²), CG position and DOFs.

    ``inertia`` is the symmetric 3×3 tensor as a row-major 9-tuple, built from Jxx, Jyy, Jzz and
    the optional products Jxy, Jxz, Jyz (as given, tensor convention: off-diagonals are the
    entries of the tensor, i.e. −∫xy dm). ``dofs`` is a sub-sequence of :data:`DOF_KINDS` in that
    order.
    """

    name: str
    mass: sp.Expr
    inertia: tuple[sp.Expr, ...]
    cg: Vector
    dofs: tuple[str, ...]
    line: int | None = None


@dataclass(frozen=True)
class End:
    """One end of a spring or damper.

    kind ``"body"``: attached to body ``name`` at ``point`` (vehicle frame; the CG if omitted in
    the file). kind ``"contact"``: attached to the contact point ``name``. kind ``"ground"``:
    fixed (``name`` is None, ``point`` may be None).
    """

    kind: str
    name: str | None
    point: Vector | None


@dataclass(frozen=True)
class Element:
    """A linear spring (N/m) or viscous damper (N·s/m) along a unit ``direction``.

    Deformation = direction · (u(end_a) − u(end_b)); its virtual work is
    δΔ·k·Δ (spring) or δΔ·c·Δ̇ (damper).
    """

    kind: str  # "spring" | "damper"
    name: str
    coefficient: sp.Expr
    end_a: End
    end_b: End
    direction: Vector
    line: int | None = None


@dataclass(frozen=True)
class Contact:
    """A tyre contact point on the road: position (vehicle frame, road level), the mass lumped
    there (kg, may be 0; the M_bbv and P_bvr1 terms of eq. 7) and its wheel track."""

    name: str
    position: Vector
    mass: sp.Expr
    track: str  # "left" | "right"
    line: int | None = None


@dataclass(frozen=True)
class Pivot:
    """Two bodies share the displacement of ``point`` in each of ``directions`` (a sub-set of
    "x", "y", "z"): a frictionless pivot such as a fifth wheel."""

    name: str
    body_a: str
    body_b: str
    point: Vector
    directions: tuple[str, ...]
    line: int | None = None


@dataclass(frozen=True)
class LinearConstraint:
    """Σ coefficient · DOF = 0 over DOFs named ``"body.dof"``."""

    name: str
    terms: tuple[tuple[str, sp.Expr], ...]
    line: int | None = None


@dataclass(frozen=True)
class DerivedParameter:
    """A parameter defined by an expression of other parameters (``Ku4: Ku1``).

    It is not a free parameter of the generated module: wherever it is used, ``expression``
    (in the symbols of the free parameters) stands in its place, so it follows them when they
    change. ``value`` is its value with the default parameter values.
    """

    name: str
    expression: sp.Expr
    value: float
    line: int | None = None


@dataclass(frozen=True)
class VehicleSpec:
    """A validated vehicle. ``source_hash`` is the SHA-256 of the YAML file's bytes."""

    name: str
    source_path: str
    source_hash: str
    description: str
    parameters: tuple[Parameter, ...]
    bodies: tuple[Body, ...]
    springs: tuple[Element, ...]
    dampers: tuple[Element, ...]
    contacts: tuple[Contact, ...]
    pivots: tuple[Pivot, ...] = ()
    linear_constraints: tuple[LinearConstraint, ...] = ()
    #: DOFs (``"body.dof"``) the user wants kept when constraints are eliminated, or None.
    keep_dofs: tuple[str, ...] | None = None
    #: Gravity (m/s², positive number) as an expression of parameters.
    gravity: sp.Expr = field(default_factory=lambda: sp.Float(9.81))
    #: Parameters defined by expressions of others (already substituted everywhere).
    derived_parameters: tuple[DerivedParameter, ...] = ()
    #: ``allow_tensile: true``: keep a vehicle whose static tyre force is tensile or zero (it
    #: would tip over or lift a wheel on level ground); refused by the compiler otherwise.
    allow_tensile: bool = False

    def symbol(self, parameter: str) -> sp.Symbol:
        """The sympy symbol of a parameter."""
        return sp.Symbol(parameter, real=True)

    @property
    def parameter_values(self) -> dict[str, float]:
        """Default values of all parameters, by name."""
        return {p.name: p.value for p in self.parameters}


def dof_name(body: str, dof: str) -> str:
    """The public name of a body DOF, e.g. ``tractor.z`` (as in ``DOF_NAMES``)."""
    return f"{body}.{dof}"


# =============================================================================================
# Loading and validation: YAML file → VehicleSpec
# =============================================================================================
#
# Every problem found is recorded (never raised on the spot), so a user sees all the mistakes of
# a file at once; each names the file, the line, the key path (``bodies[2].mass``) and a fix.
# Checks that need numbers (a positive mass, a non-zero direction) use the default parameter
# values. What needs the assembled model (redundant constraints, a singular K) is checked by
# the later stages.

#: Keys of the top-level mapping, in the order the documentation lists them.
TOP_KEYS = ("name", "description", "parameters", "gravity", "bodies", "springs", "dampers",
            "spring_dampers", "contacts", "constraints", "keep_dofs", "allow_tensile")
BODY_KEYS = ("name", "mass", "inertia", "cg", "dofs")
INERTIA_KEYS = ("Jxx", "Jyy", "Jzz", "Jxy", "Jxz", "Jyz")
SPRING_KEYS = ("name", "k", "ends", "direction")
DAMPER_KEYS = ("name", "c", "ends", "direction")
SPRING_DAMPER_KEYS = ("name", "k", "c", "ends", "direction")
CONTACT_KEYS = ("name", "at", "mass", "track")
PIVOT_KEYS = ("pivot", "bodies", "at", "directions")
LINEAR_KEYS = ("linear", "terms")
BODY_END_KEYS = ("body", "at")
CONTACT_END_KEYS = ("contact",)
#: The rotational DOFs and the diagonal inertia each needs.
ROTATION_INERTIA = {"roll": "Jxx", "pitch": "Jyy", "yaw": "Jzz"}
TRACKS = ("left", "right")
AXES = ("x", "y", "z")
#: Suffixes of the spring and the damper made from one ``spring_dampers`` entry.
SPRING_SUFFIX, DAMPER_SUFFIX = "_k", "_c"
#: Names that cannot name a body or contact, because an end or a DOF uses them.
RESERVED_OBJECT_NAMES = frozenset({"ground"})
DEFAULT_GRAVITY = 9.81

_IDENTIFIER = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
_UNIT_VECTORS: dict[str, Vector] = {
    "x": (sp.Integer(1), sp.Integer(0), sp.Integer(0)),
    "y": (sp.Integer(0), sp.Integer(1), sp.Integer(0)),
    "z": (sp.Integer(0), sp.Integer(0), sp.Integer(1)),
}


def load_vehicle(path: str | Path, overrides: dict[str, float] | None = None) -> VehicleSpec:
    """Read and validate a vehicle file (format: ``docs/vehicle-format.md``).

    Raises :class:`~vbgen.errors.InputError` carrying every problem of the file, each naming
    the file, line and key and how to fix it. Nothing in the file is executed.
    ``overrides`` (parameter name → value) replace the file's values of those (free)
    parameters for every check, so a scenario's overrides pass the same checks as the file.
    """
    _check_file_name(str(path))
    path = Path(path)
    root = load_yaml(path)
    return _Loader(root, source_path=str(path), source_hash=file_hash(path),
                   stem=path.stem, overrides=overrides).spec()


def load_vehicle_text(text: str, name: str = "<string>") -> VehicleSpec:
    """Read and validate a vehicle given as YAML text; ``name`` stands for the file name in
    messages (and its stem is the default vehicle name)."""
    _check_file_name(name)
    root = load_yaml_text(text, name)
    digest = hashlib.sha256(text.encode("utf-8")).hexdigest()
    return _Loader(root, source_path=name, source_hash=digest, stem=Path(name).stem).spec()


def _check_file_name(name: str) -> None:
    """Refuse a file name with control characters: the name is written into the header
    comment of the generated module, where a newline would start a line of code."""
    if any(ord(c) < 32 or ord(c) == 127 for c in name):
        shown = name.encode("unicode_escape").decode("ascii")
        raise InputError(Problem(shown, None, "", "the file name contains a control character "
                                 "(such as a newline)", "rename the file"))


def nearest(word: str, choices: Iterable[str]) -> str:
    """'did you mean …?' text for the closest of ``choices`` to ``word``, or ''."""
    return suggest(str(word), choices)


def _describe(value: Any) -> str:
    """A value's type in a user's words."""
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, (int, float)):
        return "a number"
    if isinstance(value, str):
        return "text"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, dict):
        return "a mapping"
    if value is None:
        return "nothing"
    return type(value).__name__


class _Loader:
    """One pass over one vehicle document, collecting problems as it goes."""

    def __init__(self, root: Node, *, source_path: str, source_hash: str, stem: str,
                 overrides: dict[str, float] | None = None):
        self.root = root
        #: free parameter name → the value to check with instead of the file's
        self.overrides = dict(overrides or {})
        self.file = root.file
        self.source_path = source_path
        self.source_hash = source_hash
        self.stem = stem
        self.problems = ProblemCollector(self.file)
        #: parameter name → what it stands for (free: its symbol; derived: its expression)
        self.known: dict[str, sp.Expr] = {}
        #: free parameter symbol → exact default value, for the numeric checks
        self.values: dict[sp.Symbol, sp.Expr] = {}
        #: every body/contact/element/constraint name → (what it is, its line), for duplicates
        self.names: dict[str, tuple[str, int | None]] = {}
        self.bodies: dict[str, Body] = {}
        #: every body name seen, with its DOFs and CG (None where they had a problem), so a
        #: reference to a body with a problem of its own is still checked, not reported again
        self.body_info: dict[str, tuple[tuple[str, ...] | None, Vector | None]] = {}
        self.body_nodes: dict[str, Node] = {}
        self.contacts: dict[str, Contact] = {}
        self.contact_nodes: dict[str, Node] = {}
        self.attached_contacts: set[str] = set()
        #: names refused as identifiers: a later reference to one is not reported again
        self.invalid_names: set[str] = set()
        #: set when an element end did not resolve (then "contact attached to nothing" is
        #: likely a consequence, not a mistake of its own)
        self.unresolved_end = False

    # -- recording problems ---------------------------------------------------------------
    def add(self, node: Node, message: str, fix: str, key: str | None = None) -> None:
        """Record a problem at ``node`` (or at its child ``key``)."""
        self.problems.extend([node.problem(message, fix, key=key)])

    def check_keys(self, node: Node, allowed: Iterable[str], required: Iterable[str] = (),
                   what: str = "this entry") -> bool:
        """Unknown keys (:func:`vbgen.validate.unknown_keys`: each with the nearest allowed
        one) and missing required keys. False if ``node`` is not a mapping at all."""
        allowed = tuple(allowed)
        if not node.is_map():
            self.add(node, f"expected a mapping for {what}, got {_describe(node.value)}",
                     f"give {what} as 'key: value' lines with keys {', '.join(allowed)}")
            return False
        # The unknown keys get the message every reader of vbgen's files gives.
        unknown_keys(node, allowed, self.problems.problems, what)
        misspelt: set[str] = set()
        for key in node.keys():
            hint = suggest(str(key), allowed) if str(key) not in allowed else ""
            if hint:
                misspelt.add(hint.split("'")[1])
        for key in required:
            # A misspelt key is one mistake: 'mas' is reported above, not also a missing 'mass'.
            if not node.has(key) and key not in misspelt:
                self.add(node, f"{what} has no '{key}'", f"add '{key}:' to {what}")
        return True

    def list_of(self, key: str, required: bool = False) -> list[Node]:
        """The entries of a top-level list (empty if absent or not a list, with a problem)."""
        node = self.root.get(key)
        if node is None or node.value is None:
            if required:
                self.problems.add(self.root.line, key, f"the vehicle has no '{key}'",
                                  f"add a '{key}:' list")
            return []
        if not node.is_list():
            self.add(node, f"'{key}' must be a list, got {_describe(node.value)}",
                     f"write '{key}:' followed by lines starting with '- '")
            return []
        return list(node.elements())

    # -- values ---------------------------------------------------------------------------
    def expr(self, node: Node | None, default: sp.Expr | None = None) -> sp.Expr | None:
        """The sympy expression of a numeric field (None after a problem, or ``default`` if
        the field is absent)."""
        if node is None:
            return default
        try:
            result = parse_expression(node.value, self.known, where=node)
        except InputError as exc:
            self.problems.extend(exc.problems)
            return None
        value = self.evaluate(result)
        if value is not None and not math.isfinite(value):
            self.add(node, f"'{node.value}' has no finite real value with the default "
                     f"parameter values", "check for a division by zero or a negative sqrt")
            return None
        return result

    def evaluate(self, expr: sp.Expr | None) -> float | None:
        """The value with the default parameter values; None if unknown (an earlier problem);
        NaN if it is not a finite real number."""
        if expr is None:
            return None
        value = expr.xreplace(self.values)
        if value.free_symbols:
            return None  # depends on a parameter that failed its own check
        try:
            number = complex(sp.N(value))
        except (TypeError, ValueError, ZeroDivisionError, OverflowError):
            return math.nan
        if not (math.isfinite(number.real) and math.isfinite(number.imag)):
            return math.nan
        if abs(number.imag) > 1e-12 * max(1.0, abs(number.real)):
            return math.nan
        return number.real

    def positive(self, node: Node | None, what: str, unit: str, allow_zero: bool = False,
                 default: sp.Expr | None = None) -> sp.Expr | None:
        """A numeric field that must be > 0 (or ≥ 0) with the default parameter values."""
        result = self.expr(node, default)
        if node is None or result is None:
            return result
        value = self.evaluate(result)
        if value is None:
            return result
        if value < 0 or (value == 0 and not allow_zero):
            bound = "zero or positive" if allow_zero else "positive"
            self.add(node, f"{what} is {value:g} {unit}; it must be {bound}",
                     f"make {what} {bound} (in {unit})")
            return None
        return result

    def vector(self, node: Node | None, size: int, what: str) -> tuple[sp.Expr, ...] | None:
        """A list of ``size`` numeric fields, e.g. a position ``[x, y, z]`` in m."""
        if node is None:
            return None
        if not node.is_list() or len(node.value) != size:
            names = "[x, y]" if size == 2 else "[x, y, z]"
            got = (f"a list of {len(node.value)}" if node.is_list()
                   else _describe(node.value))
            self.add(node, f"{what} must be a list of {size} numbers {names}, got {got}",
                     f"write it as {names} (m, vehicle frame: x forward, y left, z up)")
            return None
        parts = [self.expr(item) for item in node.elements()]
        if any(part is None for part in parts):
            return None
        return tuple(parts)  # type: ignore[arg-type]

    def identifier(self, node: Node | None, what: str, owner: Node,
                   reserved: Iterable[str] = ()) -> str | None:
        """A name that may become an identifier in generated code."""
        if node is None:
            self.add(owner, f"{what} has no name", "add 'name: NAME' (letters, digits, '_')")
            return None
        name = node.value
        if not isinstance(name, str):
            self.add(node, f"the name of {what} must be text, got {_describe(name)}",
                     "give a name made of letters, digits and '_', starting with a letter")
            return None
        problem = identifier_problem(name, reserved)
        if problem:
            self.invalid_names.add(name)
            self.add(node, f"'{_short(name)}' cannot name {what}: {problem}",
                     "give a name made of ASCII letters, digits and '_', starting with a "
                     "letter (it becomes an identifier in generated code)")
            return None
        return name

    def register(self, name: str | None, what: str, node: Node) -> None:
        """Record an object name; a second use of one name is a problem."""
        if name is None:
            return
        if name in self.names:
            other, line = self.names[name]
            at = f" at line {line}" if line is not None else ""
            self.add(node, f"the name '{name}' is already used by the {other}{at}",
                     "give every body, contact, spring, damper and constraint its own name")
            return
        self.names[name] = (what, node.line)

    # -- sections -------------------------------------------------------------------------
    def spec(self) -> VehicleSpec:
        """Read every section and return the validated spec, or raise every problem."""
        if not self.root.is_map():
            self.problems.add(self.root.line, "", "a vehicle file must be a mapping of keys "
                              f"(got {_describe(self.root.value)})",
                              "start from the example in docs/vehicle-format.md")
            self.problems.raise_if_any()
        self.check_keys(self.root, TOP_KEYS, what="the vehicle file")
        name = self.vehicle_name()
        description = self.description()
        parameters, derived = self.parameters()
        gravity = self.positive(self.root.get("gravity"), "gravity", "m/s²",
                                default=number_from_float(DEFAULT_GRAVITY))
        bodies = self.read_bodies()
        contacts = self.read_contacts()
        springs, dampers = self.read_elements()
        pivots, linear = self.read_constraints()
        keep = self.keep_dofs()
        allow_tensile = self.allow_tensile()
        for cname, contact in self.contacts.items():
            if self.unresolved_end:
                break
            if cname not in self.attached_contacts and self.evaluate(contact.mass) == 0:
                self.add(self.contact_nodes[cname], f"contact '{cname}' is not attached to any "
                         "spring or damper and has no mass", "attach a tyre element "
                         "(ends: [AXLE, CONTACT]) or remove the contact")
        # Report in file order (sections are read in dependency order, not file order).
        self.problems.problems.sort(key=lambda p: (p.line is None, p.line or 0))
        self.problems.raise_if_any()
        return VehicleSpec(
            name=name or "", source_path=self.source_path, source_hash=self.source_hash,
            description=description, parameters=parameters, bodies=bodies,
            springs=springs, dampers=dampers, contacts=contacts, pivots=pivots,
            linear_constraints=linear, keep_dofs=keep, gravity=gravity,  # type: ignore[arg-type]
            derived_parameters=derived, allow_tensile=allow_tensile)

    def vehicle_name(self) -> str | None:
        """The vehicle's name: as given, else the file stem (if it is an identifier)."""
        node = self.root.get("name")
        if node is None:
            problem = identifier_problem(self.stem)
            if problem:
                self.problems.add(self.root.line, "name", f"the vehicle has no 'name' and the "
                                  f"file name '{_short(self.stem)}' cannot stand for it: "
                                  f"{problem}", "add 'name: NAME' (letters, digits, '_')")
                return None
            return self.stem
        return self.identifier(node, "the vehicle", self.root)

    def allow_tensile(self) -> bool:
        """``allow_tensile``: a YAML boolean (default false)."""
        node = self.root.get("allow_tensile")
        if node is None or node.value is None:
            return False
        if not isinstance(node.value, bool):
            self.add(node, f"'allow_tensile' must be true or false, got "
                     f"{_describe(node.value)} {node.value!r}",
                     "write allow_tensile: true to keep a vehicle whose static tyre force is "
                     "tensile, or remove the key")
            return False
        return bool(node.value)

    def description(self) -> str:
        """The one-line description (empty if absent)."""
        node = self.root.get("description")
        if node is None or node.value is None:
            return ""
        if not isinstance(node.value, str):
            self.add(node, f"'description' must be text, got {_describe(node.value)}",
                     "write the description as text (quote it if it starts with a digit)")
            return ""
        return str(node.value).strip()

    def parameters(self) -> tuple[tuple[Parameter, ...], tuple[DerivedParameter, ...]]:
        """Parameters: free ones (numbers) and derived ones (expressions of others), resolved
        in dependency order; a cycle is a problem naming every member."""
        node = self.root.get("parameters")
        if node is None or node.value is None:
            return (), ()
        if not node.is_map():
            self.add(node, f"'parameters' must be a mapping, got {_describe(node.value)}",
                     "write one 'NAME: value' line per parameter under 'parameters:'")
            return (), ()
        placeholders: dict[str, sp.Symbol] = {}
        nodes: dict[str, Node] = {}
        for key, child in node.items():
            name = self.identifier(Node(child.file, key, child.path, child.line),
                                   "a parameter", node, reserved=RESERVED_NAMES)
            if name is not None:
                placeholders[name] = sp.Symbol(name, real=True)
                nodes[name] = child
        raw: dict[str, sp.Expr] = {}
        for name, child in nodes.items():
            try:
                raw[name] = parse_expression(child.value, placeholders, where=child)
            except InputError as exc:
                self.problems.extend(exc.problems)
        deps = {name: {s.name for s in expr.free_symbols} for name, expr in raw.items()}
        order, cyclic = _resolve_order(deps)
        position = {name: i for i, name in enumerate(nodes)}
        for cycle in cyclic:
            start = min(range(len(cycle)), key=lambda i: position[cycle[i]])
            cycle = cycle[start:] + cycle[:start]  # from the member first in the file
            first = nodes[cycle[0]]
            chain = " → ".join(cycle + [cycle[0]])
            self.add(first, f"parameters form a cycle: {chain}",
                     "define at least one of them by a number")
        free: list[Parameter] = []
        derived: list[DerivedParameter] = []
        resolved: dict[sp.Symbol, sp.Expr] = {}
        for name in order:
            expr = raw[name]
            if any(dep not in self.known for dep in deps[name]):
                continue  # depends on a parameter with a problem: reported there
            child = nodes[name]
            if not expr.free_symbols:
                if name in self.overrides:
                    expr = sp.Float(self.overrides[name])
                value = self.evaluate(expr)
                if value is None or not math.isfinite(value):
                    self.add(child, f"parameter '{name}' has no finite real value",
                             "check for a division by zero or a negative sqrt")
                    continue
                symbol = sp.Symbol(name, real=True)
                self.known[name] = symbol
                self.values[symbol] = expr
                resolved[placeholders[name]] = symbol
                free.append(Parameter(name, float(value), child.line))
            else:
                full = expr.xreplace(resolved)
                try:
                    check_magnitude(full, where=child)
                except InputError as exc:
                    self.problems.extend(exc.problems)
                    continue
                value = self.evaluate(full)
                if value is not None and not math.isfinite(value):
                    self.add(child, f"parameter '{name}' has no finite real value with the "
                             "default parameter values",
                             "check for a division by zero or a negative sqrt")
                    continue
                self.known[name] = full
                resolved[placeholders[name]] = full
                derived.append(DerivedParameter(name, full, float(value or 0.0), child.line))
        # A parameter with a problem stands for an unknown symbol from here on, so fields that
        # use it are not reported again (and their numeric checks are skipped).
        for name in nodes:
            self.known.setdefault(name, sp.Symbol(name, real=True))
        # Keep the file's order (order[] is the dependency order).
        free.sort(key=lambda p: position[p.name])
        derived.sort(key=lambda p: position[p.name])
        return tuple(free), tuple(derived)

    def read_bodies(self) -> tuple[Body, ...]:
        """The ``bodies`` list: name, mass, inertia, CG and DOFs of each."""
        entries = self.list_of("bodies", required=True)
        if self.root.get("bodies") is not None and not entries and self.root["bodies"].is_list():
            self.add(self.root["bodies"], "the vehicle has no bodies",
                     "add at least one body with mass, cg and dofs")
        bodies: list[Body] = []
        for node in entries:
            if not self.check_keys(node, BODY_KEYS, ("name", "mass", "cg", "dofs"), what="a body"):
                continue
            name = self.identifier(node.get("name"), "a body", node, RESERVED_OBJECT_NAMES)
            self.register(name, "body", node)
            mass = self.positive(node.get("mass"), "the mass", "kg")
            cg = self.vector(node.get("cg"), 3, "the centre of gravity 'cg'")
            dofs = self.dof_list(node.get("dofs"), node)
            inertia = self.inertia(node, dofs or ())
            if name is not None and name not in self.body_info:
                self.body_info[name] = (dofs, cg)  # type: ignore[assignment]
            if None in (name, mass, cg, dofs, inertia):
                continue
            body = Body(name, mass, inertia, cg, dofs, node.line)  # type: ignore[arg-type]
            if name not in self.bodies:
                self.bodies[name] = body  # type: ignore[index]
                self.body_nodes[name] = node  # type: ignore[index]
            bodies.append(body)
        return tuple(bodies)

    def dof_list(self, node: Node | None, owner: Node) -> tuple[str, ...] | None:
        """A body's DOFs, put in the order of DOF_KINDS."""
        if node is None:
            return None
        if not node.is_list():
            self.add(node, f"'dofs' must be a list, got {_describe(node.value)}",
                     "write e.g. dofs: [z, pitch, roll] (from x, y, z, roll, pitch, yaw)")
            return None
        chosen: list[str] = []
        ok = True
        for item in node.elements():
            dof = item.value
            if not isinstance(dof, str) or dof not in DOF_KINDS:
                self.add(item, f"unknown DOF '{_short(dof)}'",
                         f"{nearest(str(dof), DOF_KINDS)}use x, y, z, roll, pitch or yaw")
                ok = False
            elif dof in chosen:
                self.add(item, f"DOF '{dof}' is listed twice", "list each DOF once")
                ok = False
            else:
                chosen.append(dof)
        if ok and not chosen:
            self.add(node, "the body has no DOF",
                     "give at least one DOF, e.g. dofs: [z], or remove the body")
            return None
        return tuple(d for d in DOF_KINDS if d in chosen) if ok else None

    def inertia(self, node: Node, dofs: tuple[str, ...]) -> tuple[sp.Expr, ...] | None:
        """The 3×3 inertia tensor (row-major 9-tuple); each rotational DOF needs its diagonal
        term, and the tensor restricted to the body's rotations must be positive definite."""
        block = node.get("inertia")
        needed = [ROTATION_INERTIA[d] for d in dofs if d in ROTATION_INERTIA]
        parts: dict[str, sp.Expr] = {}
        if block is not None:
            if not self.check_keys(block, INERTIA_KEYS, what="'inertia'"):
                return None
            for key in INERTIA_KEYS:
                child = block.get(key)
                if child is None:
                    continue
                if key in ("Jxx", "Jyy", "Jzz"):
                    value = self.positive(child, key, "kg·m²", allow_zero=key not in needed)
                else:
                    value = self.expr(child)
                if value is None:
                    return None
                parts[key] = value
        missing = [key for key in needed if key not in parts]
        for key in missing:
            dof = next(d for d, k in ROTATION_INERTIA.items() if k == key)
            where = block if block is not None else node
            self.add(where, f"the body has the rotational DOF '{dof}' but no inertia {key}",
                     f"add '{key}: VALUE' (kg·m², about the CG) under 'inertia:'" if block
                     is not None else f"add 'inertia: {{{key}: VALUE}}' (kg·m², about the CG)")
        if missing:
            return None
        zero = sp.Integer(0)
        g = {key: parts.get(key, zero) for key in INERTIA_KEYS}
        tensor = (g["Jxx"], g["Jxy"], g["Jxz"],
                  g["Jxy"], g["Jyy"], g["Jyz"],
                  g["Jxz"], g["Jyz"], g["Jzz"])
        axes = [i for i, d in enumerate(("roll", "pitch", "yaw")) if d in dofs]
        if len(axes) > 1:
            values = [self.evaluate(e) for e in tensor]
            if all(v is not None for v in values):
                sub = [[values[3 * i + j] for j in axes] for i in axes]
                if not _positive_definite(sub):
                    self.add(block or node, "the inertia tensor over the body's rotations is "
                             "not positive definite", "check the products of inertia "
                             "Jxy, Jxz, Jyz (tensor entries, i.e. −∫xy dm)")
                    return None
        return tensor

    def read_contacts(self) -> tuple[Contact, ...]:
        """The ``contacts`` list: name, position, lumped mass and track of each."""
        contacts: list[Contact] = []
        for node in self.list_of("contacts"):
            if not self.check_keys(node, CONTACT_KEYS, ("name", "at"), what="a contact"):
                continue
            name = self.identifier(node.get("name"), "a contact", node, RESERVED_OBJECT_NAMES)
            self.register(name, "contact", node)
            at = self.vector(node.get("at"), 2, "the contact position 'at'")
            mass = self.positive(node.get("mass"), "the contact mass", "kg", allow_zero=True,
                                 default=sp.Integer(0))
            track = self.track(node, at)
            if None in (name, at, mass, track):
                continue
            position = (at[0], at[1], sp.Integer(0))  # type: ignore[index]
            contact = Contact(name, position, mass, track, node.line)  # type: ignore[arg-type]
            if name not in self.contacts and name not in self.bodies:
                self.contacts[name] = contact  # type: ignore[index]
                self.contact_nodes[name] = node  # type: ignore[index]
            contacts.append(contact)
        return tuple(contacts)

    def track(self, node: Node, at: tuple[sp.Expr, ...] | None) -> str | None:
        """The wheel track: as given, else from the side of y (y ≥ 0 left, y < 0 right)."""
        child = node.get("track")
        if child is not None:
            if child.value not in TRACKS:
                self.add(child, f"unknown track '{_short(child.value)}'",
                         f"{nearest(str(child.value), TRACKS)}use left or right")
                return None
            return str(child.value)
        if at is None:
            return None
        y = self.evaluate(at[1])
        if y is None or not math.isfinite(y):
            return None
        return "left" if y >= 0 else "right"

    def read_elements(self) -> tuple[tuple[Element, ...], tuple[Element, ...]]:
        """``springs``, ``dampers`` and ``spring_dampers`` → (springs, dampers)."""
        springs: list[Element] = []
        dampers: list[Element] = []
        sections = {
            "springs": (SPRING_KEYS, "spring", {"k": "spring"}),
            "dampers": (DAMPER_KEYS, "damper", {"c": "damper"}),
            "spring_dampers": (SPRING_DAMPER_KEYS, "spring-damper",
                               {"k": "spring", "c": "damper"}),
        }
        # In file order, so a duplicate name is reported at its second appearance.
        for section in [key for key in self.root.keys() if key in sections]:
            keys, what, coefficients = sections[section]
            for node in self.list_of(section):
                for el in self.element(node, keys, what, coefficients):
                    (springs if el.kind == "spring" else dampers).append(el)
        return tuple(springs), tuple(dampers)

    def element(self, node: Node, keys: tuple[str, ...], what: str,
                coefficients: dict[str, str]) -> list[Element]:
        """One spring, damper or spring-damper entry → its Element(s)."""
        if not self.check_keys(node, keys, ("name", *coefficients, "ends"), what=f"a {what}"):
            return []
        name = self.identifier(node.get("name"), f"a {what}", node)
        units = {"k": "N/m", "c": "N·s/m"}
        values = {key: self.positive(node.get(key), f"the coefficient {key}", units[key],
                                     allow_zero=True) for key in coefficients}
        direction = self.direction(node.get("direction"))
        ends = self.ends(node, direction)
        made: list[Element] = []
        names: dict[str, str] = {}
        if name is not None:
            if len(coefficients) == 1:
                names = {key: name for key in coefficients}
            else:
                # The user's name, and the names of the spring and the damper made from it.
                self.register(name, what, node)
                names = {"k": name + SPRING_SUFFIX, "c": name + DAMPER_SUFFIX}
            for key, kind in coefficients.items():
                self.register(names[key], kind, node)
        if name is None or direction is None or ends is None or None in values.values():
            return []
        for key, kind in coefficients.items():
            made.append(Element(kind, names[key], values[key], ends[0], ends[1],  # type: ignore
                                direction, node.line))
        return made

    def direction(self, node: Node | None) -> Vector | None:
        """'x', 'y', 'z' (default) or a vector [dx, dy, dz], normalised to unit length."""
        if node is None:
            return _UNIT_VECTORS["z"]
        if isinstance(node.value, str):
            if node.value in _UNIT_VECTORS:
                return _UNIT_VECTORS[node.value]
            self.add(node, f"unknown direction '{_short(node.value)}'",
                     f"{nearest(node.value, AXES)}use x, y, z or a vector [dx, dy, dz]")
            return None
        vec = self.vector(node, 3, "the direction")
        if vec is None:
            return None
        length2 = sum(c * c for c in vec)
        size = self.evaluate(length2)
        if size is not None and size <= 0:
            self.add(node, "the direction vector has zero length",
                     "give a non-zero vector [dx, dy, dz] (it is normalised)")
            return None
        length = sp.sqrt(length2)
        return tuple(c / length for c in vec)  # type: ignore[return-value]

    def ends(self, node: Node, direction: Vector | None) -> tuple[End, End] | None:
        """The two ends of an element, checked together (same body, no body, contact in z)."""
        child = node.get("ends")
        if child is None:
            return None
        if not child.is_list() or len(child.value) != 2:
            got = f"a list of {len(child.value)}" if child.is_list() else _describe(child.value)
            self.add(child, f"'ends' must be a list of two ends, got {got}",
                     "write ends: [A, B] with A, B a body name, {body: NAME, at: [x, y, z]}, "
                     "a contact name or ground")
            return None
        ends = [self.end(item) for item in child.elements()]
        if None in ends:
            self.unresolved_end = True
            return None
        a, b = ends  # type: ignore[misc]
        if a.kind != "body" and b.kind != "body":
            if a.kind == b.kind == "ground":
                message = "both ends are on the ground"
            else:
                message = "neither end is on a body"
            self.add(child, message + ", so the element acts on no DOF",
                     "attach at least one end to a body")
            return None
        if a.kind == b.kind == "body" and a.name == b.name:
            self.add(child, f"both ends are on the same body '{a.name}', so the element "
                     "never deforms", "attach the ends to two different bodies (or a body and "
                     "a contact or the ground)")
            return None
        if direction is not None and "contact" in (a.kind, b.kind):
            if direction[0] != 0 or direction[1] != 0:
                self.add(node, "an element with a contact end must act in z",
                         "remove 'direction' (z is the default) or attach the element to a "
                         "body instead of a contact", key="direction"
                         if node.has("direction") else None)
                return None
        return a, b  # type: ignore[return-value]

    def end(self, node: Node) -> End | None:
        """A body name, a contact name, 'ground', {body: NAME, at: [...]} or {contact: NAME}."""
        value = node.value
        if isinstance(value, str):
            if value == "ground":
                return End("ground", None, None)
            return self.named_end(node, value, at=None)
        if node.is_map():
            if node.has("body"):
                if not self.check_keys(node, BODY_END_KEYS, what="a body end"):
                    return None
                body = node["body"].value
                if not isinstance(body, str):
                    self.add(node["body"], f"a body name must be text, got {_describe(body)}",
                             "write {body: NAME, at: [x, y, z]}")
                    return None
                if body not in self.body_info:
                    self.unknown(node["body"], body, "body", self.body_info)
                    return None
                return self.named_end(node["body"], body, at=node.get("at"))
            if node.has("contact"):
                if not self.check_keys(node, CONTACT_END_KEYS, what="a contact end"):
                    return None
                contact = node["contact"].value
                if not isinstance(contact, str) or contact not in self.contacts:
                    self.unknown(node["contact"], contact, "contact", self.contacts)
                    return None
                return self.named_end(node["contact"], contact, at=None)
        self.add(node, f"an end must be a name or a mapping, got {_describe(value)}",
                 "write a body name, {body: NAME, at: [x, y, z]}, a contact name or ground")
        return None

    def named_end(self, node: Node, name: str, at: Node | None) -> End | None:
        """The end on body or contact ``name`` (the body's CG unless ``at`` is given)."""
        if name in self.body_info:
            cg = self.body_info[name][1]
            point = self.vector(at, 3, "the attachment point 'at'") if at is not None else cg
            if point is None:
                return None
            return End("body", name, point)
        if name in self.contacts:
            self.attached_contacts.add(name)
            return End("contact", name, self.contacts[name].position)
        if self.names.get(name, ("",))[0] in ("body", "contact"):
            return None  # a body or contact of that name has a problem of its own
        self.unknown(node, name, "body or contact", [*self.body_info, *self.contacts])
        return None

    def unknown(self, node: Node, name: Any, what: str, choices: Iterable[str]) -> None:
        """Report a reference to a name that does not exist."""
        if isinstance(name, str) and (self.names.get(name, ("",))[0] in what.split(" or ")
                                      or name in self.invalid_names):
            return  # the object exists but has a problem of its own, reported there
        choices = list(choices)
        self.add(node, f"unknown {what} '{_short(name)}'",
                 f"{nearest(str(name), choices)}use one of: {', '.join(choices) or '(none)'}"
                 if choices else f"define the {what} first")

    def read_constraints(self) -> tuple[tuple[Pivot, ...], tuple[LinearConstraint, ...]]:
        """The ``constraints`` list, split into pivots and linear constraints."""
        pivots: list[Pivot] = []
        linear: list[LinearConstraint] = []
        for node in self.list_of("constraints"):
            if node.has("pivot"):
                pivot = self.pivot(node)
                if pivot is not None:
                    pivots.append(pivot)
            elif node.has("linear"):
                constraint = self.linear(node)
                if constraint is not None:
                    linear.append(constraint)
            else:
                got = ", ".join(map(str, node.keys())) if node.is_map() else _describe(node.value)
                self.add(node, f"a constraint must start with 'pivot:' or 'linear:' (got {got})",
                         "write {pivot: NAME, bodies: [A, B], at: [x, y, z]} or "
                         "{linear: NAME, terms: {'A.z': 1, 'B.pitch': -2.0}}")
        return tuple(pivots), tuple(linear)

    def pivot(self, node: Node) -> Pivot | None:
        """One ``{pivot: NAME, bodies: [A, B], at: [x, y, z], directions: [...]}``."""
        if not self.check_keys(node, PIVOT_KEYS, ("pivot", "bodies", "at"), what="a pivot"):
            return None
        name = self.identifier(node.get("pivot"), "a pivot", node)
        self.register(name, "pivot", node)
        at = self.vector(node.get("at"), 3, "the pivot point 'at'")
        pair = self.body_pair(node.get("bodies"))
        directions = self.pivot_directions(node.get("directions"), pair, node)
        if None in (name, at, pair, directions):
            return None
        return Pivot(name, pair[0], pair[1], at, directions, node.line)  # type: ignore

    def body_pair(self, node: Node | None) -> tuple[str, str] | None:
        """The two different, existing bodies a pivot joins."""
        if node is None:
            return None
        if not node.is_list() or len(node.value) != 2:
            self.add(node, "'bodies' of a pivot must list two bodies",
                     "write bodies: [A, B] (a pivot joins two bodies)")
            return None
        names = []
        for item in node.elements():
            if not isinstance(item.value, str) or item.value not in self.body_info:
                self.unknown(item, item.value, "body", self.body_info)
                names.append(None)
            else:
                names.append(item.value)
        if None in names:
            return None
        if names[0] == names[1]:
            self.add(node, f"the pivot joins body '{names[0]}' to itself",
                     "name two different bodies")
            return None
        return names[0], names[1]  # type: ignore[return-value]

    def pivot_directions(self, node: Node | None, pair: tuple[str, str] | None,
                         owner: Node) -> tuple[str, ...] | None:
        """The directions a pivot ties; default: those of x, y, z that either body has."""
        if node is None:
            if pair is None:
                return None
            have = set(self.body_info[pair[0]][0] or DOF_KINDS) | set(
                self.body_info[pair[1]][0] or DOF_KINDS)
            chosen = tuple(a for a in AXES if a in have)
            if not chosen:
                self.add(owner, f"the pivot between '{pair[0]}' and '{pair[1]}' has no "
                         "default direction (neither body has an x, y or z DOF)",
                         "give 'directions:' explicitly, e.g. directions: [z]")
                return None
            return chosen
        if not node.is_list() or not node.value:
            self.add(node, "'directions' must be a non-empty list of x, y, z",
                     "write e.g. directions: [z]")
            return None
        chosen_list: list[str] = []
        for item in node.elements():
            if item.value not in AXES:
                self.add(item, f"unknown pivot direction '{_short(item.value)}'",
                         f"{nearest(str(item.value), AXES)}use x, y or z")
                return None
            if item.value in chosen_list:
                self.add(item, f"direction '{item.value}' is listed twice", "list it once")
                return None
            chosen_list.append(item.value)
        return tuple(a for a in AXES if a in chosen_list)

    def linear(self, node: Node) -> LinearConstraint | None:
        """One ``{linear: NAME, terms: {BODY.DOF: coefficient, ...}}``."""
        if not self.check_keys(node, LINEAR_KEYS, ("linear", "terms"), what="a linear "
                               "constraint"):
            return None
        name = self.identifier(node.get("linear"), "a linear constraint", node)
        self.register(name, "linear constraint", node)
        terms_node = node.get("terms")
        if terms_node is None:
            return None
        if not terms_node.is_map() or not terms_node.value:
            self.add(terms_node, "'terms' must be a non-empty mapping 'BODY.DOF: coefficient'",
                     "write e.g. terms: {'tractor.z': 1, 'trailer.pitch': -L9}")
            return None
        terms: list[tuple[str, sp.Expr]] = []
        ok = True
        for key, child in terms_node.items():
            dof = self.dof_reference(Node(child.file, key, child.path, child.line))
            value = self.expr(child)
            if dof is None or value is None:
                ok = False
                continue
            terms.append((dof, value))
        if not ok or name is None:
            return None
        return LinearConstraint(name, tuple(terms), node.line)

    def dof_reference(self, node: Node) -> str | None:
        """A ``"body.dof"`` reference to an existing DOF."""
        text = node.value
        if not isinstance(text, str) or text.count(".") != 1:
            self.add(node, f"'{_short(text)}' is not a DOF reference",
                     "write BODY.DOF, e.g. tractor.pitch")
            return None
        body, dof = text.split(".")
        if body not in self.body_info:
            self.unknown(node, body, "body", self.body_info)
            return None
        have = self.body_info[body][0]
        if have is None:
            return text  # the body's DOFs have a problem of their own
        if dof not in have:
            self.add(node, f"body '{body}' has no DOF '{_short(dof)}'",
                     f"{nearest(dof, have)}use one of {', '.join(have)}, or add "
                     f"'{dof}' to the body's dofs")
            return None
        return text

    def keep_dofs(self) -> tuple[str, ...] | None:
        """``keep_dofs``: existing, distinct ``BODY.DOF`` references, in the order given."""
        node = self.root.get("keep_dofs")
        if node is None or node.value is None:
            return None
        if not node.is_list() or not node.value:
            self.add(node, f"'keep_dofs' must be a non-empty list, got {_describe(node.value)}",
                     "write keep_dofs: [tractor.z, tractor.pitch, ...] or remove it")
            return None
        kept: list[str] = []
        ok = True
        for item in node.elements():
            ref = self.dof_reference(item)
            if ref is None:
                ok = False
            elif ref in kept:
                self.add(item, f"'{ref}' is listed twice", "list each DOF once")
                ok = False
            else:
                kept.append(ref)
        return tuple(kept) if ok else None


def identifier_problem(name: str, reserved: Iterable[str] = ()) -> str:
    """Why ``name`` cannot become an identifier in generated code ('' if it can)."""
    if not _IDENTIFIER.match(name):
        return "use only ASCII letters, digits and '_', starting with a letter or '_'"
    if keyword.iskeyword(name) or keyword.issoftkeyword(name):
        return "it is a Python keyword"
    if name.startswith("__"):
        return "names starting with '__' are reserved"
    if name in reserved:
        return "the name is reserved"
    return ""


def _short(value: Any, limit: int = 40) -> str:
    """A value as shown in a message: one line, at most ``limit`` characters."""
    text = " ".join(str(value).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _positive_definite(matrix: list[list[float]]) -> bool:
    """True if a small symmetric matrix is positive definite (Cholesky without numpy)."""
    n = len(matrix)
    low = [[0.0] * n for _ in range(n)]
    for i in range(n):
        for j in range(i + 1):
            s = matrix[i][j] - sum(low[i][k] * low[j][k] for k in range(j))
            if i == j:
                if s <= 0:
                    return False
                low[i][i] = math.sqrt(s)
            else:
                low[i][j] = s / low[j][j]
    return True


def _resolve_order(deps: dict[str, set[str]]) -> tuple[list[str], list[list[str]]]:
    """Dependency order of parameters, and the cycles (each once, as a list of names).

    Dependencies that are not keys of ``deps`` (parameters that failed their own check) are
    ignored here; the caller skips whatever depends on them. Members of a cycle are left out
    of the order.
    """
    remaining = {name: {d for d in ds if d in deps} for name, ds in deps.items()}
    cycles: list[list[str]] = []
    while True:
        sorter = graphlib.TopologicalSorter(remaining)
        try:
            return list(sorter.static_order()), cycles
        except graphlib.CycleError as exc:
            cycle = list(exc.args[1][:-1])[::-1]  # graphlib lists it against the arrows
            cycles.append(cycle)
            for name in cycle:
                remaining.pop(name, None)
            remaining = {n: ds - set(cycle) for n, ds in remaining.items()}
