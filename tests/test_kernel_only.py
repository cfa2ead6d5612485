"""Kernels compiled without numba's Python wrapper (``no_cpython_wrapper=True``) are called
only by other kernels: a call from Python would crash the process (numba has no entry point
to call), not raise. docs/architecture.md, "Kernels only kernels call".

Checked by reading the code (``ast``): every call of such a kernel by name, in the package,
the generated modules, the tests and the benchmarks, sits inside a function that is itself
compiled by numba. And at run time: each such dispatcher really has the option, and the
kernels that call them compile and run (tests/coupled/ runs them all against references).
"""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest
from numba.core.registry import CPUDispatcher

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "vbgen"
READ = [*sorted(PACKAGE.rglob("*.py")), *sorted((ROOT / "generated").glob("*.py")),
        *sorted((ROOT / "tests").rglob("*.py")), *sorted((ROOT / "benchmarks").glob("*.py"))]


def _decorator_name(dec) -> str:
    target = dec.func if isinstance(dec, ast.Call) else dec
    return target.attr if isinstance(target, ast.Attribute) else getattr(target, "id", "")


def _is_compiled(fn: ast.FunctionDef) -> bool:
    return any(_decorator_name(d) in ("njit", "jit") for d in fn.decorator_list)


def _kernel_only(fn: ast.FunctionDef) -> bool:
    """Decorated ``@njit(..., no_cpython_wrapper=True)``."""
    for dec in fn.decorator_list:
        if isinstance(dec, ast.Call) and _decorator_name(dec) in ("njit", "jit"):
            for kw in dec.keywords:
                if (kw.arg == "no_cpython_wrapper" and isinstance(kw.value, ast.Constant)
                        and kw.value.value is True):
                    return True
    return False


def _kernel_only_names() -> dict[str, str]:
    """{kernel name: module} of every kernel-only kernel of the package."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.FunctionDef) and _kernel_only(node):
                rel = path.relative_to(PACKAGE.parent).with_suffix("")
                out[node.name] = ".".join(rel.parts)
    return out


def _calls_from_python(source: str, names: set[str]) -> list[tuple[int, str]]:
    """(line, name) of each call of one of ``names`` (plain or as an attribute) made outside
    a compiled function; a compiled function's nested functions count as compiled."""
    found = []

    def visit(node, compiled: bool) -> None:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            compiled = compiled or _is_compiled(node)
        if isinstance(node, ast.Call) and not compiled:
            fn = node.func
            name = fn.attr if isinstance(fn, ast.Attribute) else getattr(fn, "id", None)
            if name in names:
                found.append((node.lineno, name))
        for child in ast.iter_child_nodes(node):
            visit(child, compiled)

    visit(ast.parse(source), False)
    return found


KERNEL_ONLY = _kernel_only_names()


def test_there_are_kernel_only_kernels():
    """The set read from the source is what the rest checks (not empty by a broken reader)."""
    assert {"_fleet_step_at", "_update_reach", "_gather_G"} <= set(KERNEL_ONLY)


@pytest.mark.parametrize("path", READ, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_python_code_calls_a_kernel_only_kernel(path):
    calls = _calls_from_python(path.read_text(encoding="utf-8"), set(KERNEL_ONLY))
    assert not calls, (f"{path.relative_to(ROOT)} calls kernel-only kernels from Python "
                       f"(line, name): {calls}; call them from a compiled function, or drop "
                       "no_cpython_wrapper")


def test_the_reader_finds_a_call_from_python():
    """The checker itself: a Python call is found, a compiled one is not, nor one inside a
    function nested in a compiled one."""
    source = '''
from numba import njit

def python_side(a):
    return _update_reach(a) + obj._gather_G(a)

@njit(cache=True)
def kernel(a):
    def inner(b):
        return _update_reach(b)
    return _update_reach(a)
'''
    assert _calls_from_python(source, {"_update_reach", "_gather_G"}) == [
        (5, "_update_reach"), (5, "_gather_G")]


@pytest.mark.parametrize("name", sorted(KERNEL_ONLY))
def test_each_is_a_dispatcher_without_the_python_wrapper(name):
    kernel = getattr(importlib.import_module(KERNEL_ONLY[name]), name)
    assert isinstance(kernel, CPUDispatcher)
    assert kernel.targetoptions.get("no_cpython_wrapper") is True
