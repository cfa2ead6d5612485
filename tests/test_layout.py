"""The house rules of ``src/vbgen``: which room may import which, and no import cycles.

Each subpackage's ``__init__`` says what it owns, what it may import and what it must never
import; this test reads every ``import`` statement of the package (module level and inside
functions alike, without importing anything) and holds the code to those words, so the layout
stays the one ``docs/architecture.md`` draws.
"""

from __future__ import annotations

import ast
import functools
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "vbgen"

#: Rooms (subpackages of vbgen) and the rooms and third-party packages each must never import.
#: Top-level modules (errors, yamlio, expr, atomic, paths, limits, validate, cli) are the shared ground floor.
NEVER = {
    "vehicle": {"bridge", "road", "coupled", "solve", "study", "verify", "commands"},
    "bridge": {"vehicle", "road", "coupled", "solve", "study", "verify", "commands", "sympy",
               "jinja2"},
    "solve": {"vehicle", "bridge", "road", "coupled", "study", "verify", "commands", "sympy",
              "jinja2"},
    "road": {"vehicle", "bridge", "coupled", "study", "verify", "commands", "sympy", "jinja2"},
    "coupled": {"vehicle", "bridge", "study", "verify", "commands", "sympy", "jinja2"},
    "study": {"verify", "commands"},
    "verify": {"commands"},
    "commands": set(),
}
#: The ground floor imports no room (``__init__``, ``__main__`` and ``cli`` are the doors).
GROUND_NEVER = set(NEVER) | {"jinja2"}
DOORS = {"__init__", "__main__", "cli"}


def _module_name(path: Path) -> str:
    rel = path.relative_to(SRC.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _imports(path: Path) -> list[tuple[int, str]]:
    """(line, absolute dotted name) of every import in ``path``."""
    name = _module_name(path)
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    out = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out.extend((node.lineno, a.name) for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            # ``from . import x`` names submodule x, ``from .m import f`` a name of module m
            known = _modules()
            subs = [f"{mod}.{a.name}" for a in node.names if f"{mod}.{a.name}" in known]
            out.extend((node.lineno, s) for s in subs)
            if len(subs) < len(node.names):
                out.append((node.lineno, mod))
    return out


@functools.cache
def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in sorted(SRC.rglob("*.py"))}


def _room(module: str) -> str | None:
    parts = module.split(".")
    if len(parts) >= 2 and parts[0] == "vbgen" and parts[1] in NEVER:
        return parts[1]
    return None


def _top(module: str) -> str:
    """The room (``vbgen.road`` → ``road``) or third-party package (``sympy.x`` → ``sympy``)."""
    room = _room(module)
    return room if room is not None else module.split(".")[0]


def test_every_room_has_its_rules_written_in_its_init():
    for room in NEVER:
        init = SRC / room / "__init__.py"
        assert init.is_file(), f"src/vbgen/{room}/ has no __init__.py"
        doc = (ast.get_docstring(ast.parse(init.read_text(encoding="utf-8"))) or "").lower()
        assert "may import" in doc and "never import" in doc, \
            f"src/vbgen/{room}/__init__.py must say what it may and must never import"


@pytest.mark.parametrize("module", sorted(_modules()), ids=str)
def test_imports_follow_the_house_rules(module):
    path = _modules()[module]
    room = _room(module)
    if room is not None:
        banned = NEVER[room]
    elif module.rsplit(".", 1)[-1] in DOORS or module == "vbgen":
        return
    else:
        banned = GROUND_NEVER
    bad = [f"{path.relative_to(SRC.parent)}:{line} imports {name}"
           for line, name in _imports(path) if _top(name) in banned and _top(name) != room]
    assert not bad, "\n".join(bad)


def test_no_import_cycles():
    """No cycle among vbgen's modules (the package ``vbgen`` itself, a facade that re-exports
    the public API, is left out: ``from .. import __version__`` is not a dependency on it)."""
    modules = _modules()
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        deps = set()
        for _, target in _imports(path):
            while target and target not in modules:
                target = target.rpartition(".")[0]
            if target and target != name and target != "vbgen":
                deps.add(target)
        graph[name] = deps
    # Tarjan's strongly connected components: any component of two or more is a cycle.
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    cycles: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                cycles.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    # a package's __init__ importing its own submodules is not a cycle unless they import it
    assert not cycles, "import cycles: " + "; ".join(" ↔ ".join(c) for c in cycles)


#: The longest a function may be (lines, decorators excluded), except a compiled kernel whose
#: length has a stated reason: a comment right above its decorator.
MAX_FUNCTION_LINES = 80


def _is_kernel(fn: ast.FunctionDef) -> bool:
    for d in fn.decorator_list:
        target = d.func if isinstance(d, ast.Call) else d
        name = target.attr if isinstance(target, ast.Attribute) else getattr(target, "id", "")
        if name in ("njit", "jit"):
            return True
    return False


def test_no_function_is_longer_than_a_screen():
    """No function of the package runs past MAX_FUNCTION_LINES lines; a compiled kernel may,
    if the comment above it says why (one compiled call per step, shared per-contact state)."""
    long = []
    for name, path in _modules().items():
        lines = path.read_text(encoding="utf-8").splitlines()
        for fn in ast.walk(ast.parse("\n".join(lines))):
            if not isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            length = fn.end_lineno - fn.lineno + 1
            if length <= MAX_FUNCTION_LINES:
                continue
            first = min([d.lineno for d in fn.decorator_list] + [fn.lineno])
            reason = first >= 2 and lines[first - 2].lstrip().startswith("#")
            if not (_is_kernel(fn) and reason):
                long.append(f"{path.relative_to(SRC.parent)}:{fn.lineno} {fn.name} "
                            f"({length} lines)")
    assert not long, "functions longer than a screen (split them, or for a compiled " \
                     "kernel say why above it):\n" + "\n".join(long)
