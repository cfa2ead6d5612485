"""Shared field checks of vbgen's YAML readers, so every file kind gives the same messages.

Every reader (vehicle, bridge, scenario, sweep, roughness, lanes) records problems instead of
raising on the spot, so a user sees all the mistakes of a file at once; each names the file, the
line and the key path, and says how to fix it. The checks here are the ones every reader needs:

* :func:`unknown_keys`: keys a mapping may not have, each with the nearest allowed one;
* :func:`number`: a numeric field (finite, not a boolean), optionally positive, non-negative or
  whole, with a default when it is absent;
* :func:`vector`: a list of n numbers;
* :func:`boolean`: ``true`` or ``false`` and nothing else (the text ``'no'`` or ``'false'``
  is not a boolean: Python would read it as true);
* :func:`label`: a name that becomes part of a key of the results (a vehicle, an output).

They take the mapping :class:`~vbgen.yamlio.Node` and a list of
:class:`~vbgen.errors.Problem` to append to (a :class:`~vbgen.errors.ProblemCollector`'s
``problems`` list works too), and locate each problem at the offending key.
"""

from __future__ import annotations

import math
import re
from typing import Any, Iterable

from .errors import Problem
from .yamlio import Node

__all__ = ["unknown_keys", "number", "vector", "boolean", "is_number", "label",
           "travel_direction"]

#: A name in the results: letters, digits, ``_``, ``-`` and ``+`` (``.`` and ``/`` join the
#: parts of a summary key, e.g. ``mid.acceleration`` or ``truck1/wheel``).
_LABEL = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_+\-]{0,63}\Z")


def is_number(value: Any) -> bool:
    """True for a finite int or float that is not a boolean (YAML's ``true`` is no number).
    An integer beyond the float range (``10**400``) is not finite either."""
    if not isinstance(value, (int, float)) or isinstance(value, bool):
        return False
    try:
        return math.isfinite(float(value))
    except OverflowError:
        return False


def unknown_keys(node: Node, allowed: Iterable[str], problems: list[Problem],
                 what: str) -> bool:
    """Append one problem per key of the mapping ``node`` not in ``allowed`` (naming the
    nearest allowed key); True if there was none."""
    found = node.unknown_keys(allowed, what)
    problems.extend(found)
    return not found


def number(node: Node | None, key: str, problems: list[Problem], *, required: bool = False,
           positive: bool = False, nonneg: bool = False, integer: bool = False,
           default: Any = None, unit: str = "SI units", fix: str | None = None) -> Any:
    """The numeric child ``key`` of the mapping ``node`` (float, or int with ``integer``).

    Absent: ``default`` (a problem if ``required``). Not a finite number, a boolean, not whole
    (``integer``), not > 0 (``positive``) or negative (``nonneg``): a problem at the key, and
    ``default``.
    """
    child = node.get(key) if node is not None else None
    if child is None:
        if required and node is not None:
            problems.append(node.problem(f"missing key '{key}'",
                                         fix or f"add '{key}: <number>' ({unit})"))
        return default
    v = child.value
    if not is_number(v) or (integer and not float(v).is_integer()):
        want = "a whole number" if integer else "a number"
        problems.append(node.problem(f"'{key}' must be {want}, got {v!r}",
                                     fix or f"give '{key}' as {want} ({unit})", key=key))
        return default
    if positive and not v > 0:
        problems.append(node.problem(f"'{key}' must be > 0, got {v:g}",
                                     fix or f"give '{key}' > 0 ({unit})", key=key))
        return default
    if nonneg and v < 0:
        problems.append(node.problem(f"'{key}' must be ≥ 0, got {v:g}",
                                     fix or f"give '{key}' ≥ 0 ({unit})", key=key))
        return default
    return int(v) if integer else float(v)


def vector(node: Node | None, n: int, problems: list[Problem], what: str,
           example: str | None = None) -> tuple[float, ...] | None:
    """The list of ``n`` numbers at ``node`` (None if absent, or after a problem)."""
    if node is None:
        return None
    v = node.value
    if not (isinstance(v, list) and len(v) == n and all(is_number(x) for x in v)):
        got = node.plain() if hasattr(node, "plain") else v
        problems.append(node.problem(f"{what} must be a list of {n} numbers, got {got!r}",
                                     f"write it as {example or '[' + ', '.join(['0.0'] * n) + ']'}"))
        return None
    return tuple(float(x) for x in v)


def boolean(node: Node | None, key: str, problems: list[Problem], *, default: bool,
            fix: str | None = None) -> bool:
    """The boolean child ``key`` of the mapping ``node`` (``default`` when absent). Anything but
    YAML's ``true``/``false`` (the text ``'no'``, ``0``, ``null``) is a problem, and
    ``default``: ``bool('no')`` is True, so a text must never be taken for a flag."""
    child = node.get(key) if node is not None else None
    if child is None:
        return default
    if not isinstance(child.value, bool):
        problems.append(node.problem(f"'{key}' must be true or false, got {child.value!r}",
                                     fix or f"write {key}: true or {key}: false (unquoted)",
                                     key=key))
        return default
    return bool(child.value)


def label(node: Node | None, key: str, default: str, problems: list[Problem]) -> str:
    """The name at ``node[key]`` (``default`` when absent): a text of letters, digits, ``_``,
    ``-`` or ``+``, at most 64 long. An integer is taken as its digits. Anything else (a list,
    a boolean, a ``.`` or ``/``, which join the parts of a result's key, spaces) is a problem,
    and ``default``."""
    child = node.get(key) if node is not None else None
    if child is None:
        return default
    v = child.value
    if isinstance(v, int) and not isinstance(v, bool):
        v = str(v)
    if not isinstance(v, str) or not _LABEL.match(v):
        problems.append(node.problem(
            f"'{key}' must be a name of letters, digits, '_', '-' or '+' (at most 64), got {v!r}",
            f"write {key}: {default} (no '.', '/' or spaces: they join the parts of the keys "
            "of summary.json)", key=key))
        return default
    return v


def travel_direction(node: Node, problems: list[Problem]) -> int:
    """``direction`` of a mapping (a scenario vehicle, a traffic lane): +1 ``forward`` along
    the lane's s (the default) or −1 ``reverse``; anything else a problem at the key."""
    dnode = node.get("direction")
    if dnode is None:
        return 1
    value = None if isinstance(dnode.value, bool) else dnode.value   # True == 1 in Python
    if value in ("forward", 1, "+1"):
        return 1
    if value in ("reverse", -1, "-1"):
        return -1
    problems.append(dnode.problem(f"direction must be forward or reverse, got {dnode.value!r}",
                                  "write direction: forward (along the lane) or reverse"))
    return 1
