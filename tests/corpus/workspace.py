"""The corpus's workspace: valid base inputs, and the edits a case makes to them.

:func:`build_template` lays out one folder of valid inputs (tests/corpus/base/, the shipped
vehicles/sprung_mass.yaml and vehicles/half_car.yaml, a Matrix Market export of the base
bridge in mtx/, a file taken.txt for the output-place cases). Each case copies it, applies
its edits (:class:`Edit`: set a YAML path, replace text, write bytes, remove a file) and runs
one command in it.
"""

from __future__ import annotations

import io
import re
import shutil
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
BASE = HERE / "base"
#: Shipped inputs copied into the workspace as they are.
SHIPPED = {"sprung_mass.yaml": ROOT / "vehicles" / "sprung_mass.yaml",
           "half_car.yaml": ROOT / "vehicles" / "half_car.yaml"}
#: An existing file that the output-place cases point -o at.
TAKEN = "taken.txt"
TAKEN_TEXT = "this file must be left as it is\n"


def build_template(dest: Path) -> Path:
    """Write the valid base inputs into ``dest`` (created) and return it."""
    dest.mkdir(parents=True, exist_ok=True)
    for f in BASE.iterdir():
        if f.is_file():
            shutil.copy2(f, dest / f.name)
    for name, src in SHIPPED.items():
        shutil.copy2(src, dest / name)
    (dest / TAKEN).write_text(TAKEN_TEXT, encoding="utf-8")
    from vbgen.bridge import export_matrix_market, load_bridge
    export_matrix_market(load_bridge(dest / "bridge.yaml"), dest / "mtx")
    return dest


# ------------------------------------------------------------------------------------------
# edits
# ------------------------------------------------------------------------------------------

class _Delete:
    def __repr__(self) -> str:
        return "DELETE"


#: Value of :func:`yset` that removes the key.
DELETE = _Delete()

_TOKEN = re.compile(r"([^.\[\]]+)|\[(\d+)\]")


def _tokens(path: str) -> list:
    return [int(i) if i else k for k, i in _TOKEN.findall(path)]


def _yaml():
    from ruamel.yaml import YAML
    y = YAML(typ="rt")
    y.width = 4096
    return y


def _set(doc: Any, path: str, value: Any) -> None:
    toks = _tokens(path)
    node = doc
    for tok in toks[:-1]:
        if isinstance(tok, str) and tok not in node:
            node[tok] = {}
        node = node[tok]
    last = toks[-1]
    if value is DELETE:
        del node[last]
    elif isinstance(last, int) and last == len(node):
        node.append(value)
    else:
        node[last] = value


@dataclass(frozen=True)
class Edit:
    """One change to the workspace: ``apply(ws)``; ``what`` says it in words."""

    what: str
    fn: Callable[[Path], None]

    def apply(self, ws: Path) -> None:
        self.fn(ws)


def yset(name: str, changes: dict[str, Any]) -> Edit:
    """Set (or, with :data:`DELETE`, remove) each dotted path (``vehicles[0].speed``) of the
    YAML file ``name``, keeping the rest of the file as it was."""
    def fn(ws: Path) -> None:
        y = _yaml()
        path = ws / name
        doc = y.load(path.read_text(encoding="utf-8"))
        for key, value in changes.items():
            _set(doc, key, value)
        buf = io.StringIO()
        y.dump(doc, buf)
        path.write_text(buf.getvalue(), encoding="utf-8")
    return Edit(f"{name}: set {changes!r}", fn)


def sub(name: str, old: str, new: str, count: int = 1) -> Edit:
    """Replace the text ``old`` (it must be there) by ``new`` in the file ``name``."""
    def fn(ws: Path) -> None:
        path = ws / name
        text = path.read_text(encoding="utf-8")
        if old not in text:
            raise AssertionError(f"corpus edit: {old!r} is not in {name}")
        path.write_text(text.replace(old, new, count), encoding="utf-8")
    return Edit(f"{name}: {old!r} -> {new!r}", fn)


def write(name: str, content: str | bytes) -> Edit:
    """Write ``content`` (text as UTF-8, or raw bytes) to the file ``name``."""
    def fn(ws: Path) -> None:
        path = ws / name
        path.parent.mkdir(parents=True, exist_ok=True)
        data = content.encode("utf-8") if isinstance(content, str) else content
        path.write_bytes(data)
    return Edit(f"{name}: write {len(content)} {'chars' if isinstance(content, str) else 'bytes'}", fn)


def remove(name: str) -> Edit:
    """Remove the file ``name``."""
    return Edit(f"{name}: removed", lambda ws: (ws / name).unlink())


def prepend_bytes(name: str, data: bytes) -> Edit:
    """Put raw bytes (e.g. bytes that are not UTF-8) in front of the file ``name``."""
    def fn(ws: Path) -> None:
        path = ws / name
        path.write_bytes(data + path.read_bytes())
    return Edit(f"{name}: prepend {data!r}", fn)


def transform(name: str, fn_text: Callable[[str], str], what: str) -> Edit:
    """Rewrite the text of the file ``name`` with ``fn_text``."""
    def fn(ws: Path) -> None:
        path = ws / name
        path.write_text(fn_text(path.read_text(encoding="utf-8")), encoding="utf-8")
    return Edit(f"{name}: {what}", fn)


def matrix(name: str, change: Callable[[Any], Any], what: str, field: str = "real",
           symmetry: str | None = None) -> Edit:
    """Read the Matrix Market file ``name`` as a dense array, change it, write it back (as
    ``symmetry``: 'general' or 'symmetric'; default: symmetric when it still is)."""
    def fn(ws: Path) -> None:
        import numpy as np
        import scipy.io
        path = ws / name
        A = np.asarray(scipy.io.mmread(str(path)).toarray(), dtype=float)
        B = change(A)
        sym = symmetry or ("symmetric" if np.array_equal(B, B.T, equal_nan=True) else "general")
        buf = io.BytesIO()
        scipy.io.mmwrite(buf, np.asarray(B), field=field, symmetry=sym, precision=17)
        path.write_bytes(buf.getvalue())
    return Edit(f"{name}: {what}", fn)


def pattern_matrix(name: str) -> Edit:
    """Rewrite the Matrix Market file ``name`` in the 'pattern' field: the places of its
    entries without their values (scipy's writer cannot write a dense array so; it writes a
    real file instead)."""
    def fn(ws: Path) -> None:
        import scipy.io
        import scipy.sparse as sp
        path = ws / name
        A = sp.coo_matrix(scipy.io.mmread(str(path)))
        lines = ["%%MatrixMarket matrix coordinate pattern general",
                 f"{A.shape[0]} {A.shape[1]} {A.nnz}"]
        lines += [f"{i + 1} {j + 1}" for i, j in zip(A.row, A.col)]
        path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return Edit(f"{name}: pattern field (places without values)", fn)


def alias_bomb(levels: int = 9, width: int = 9, indent: str = "  ") -> str:
    """A YAML block sequence whose aliases expand to width**levels strings ("billion
    laughs"): nine levels of nine make 387 420 489."""
    lines = [f"{indent}- &l0 [" + ", ".join(["lol"] * width) + "]"]
    for i in range(1, levels):
        lines.append(f"{indent}- &l{i} [" + ", ".join([f"*l{i - 1}"] * width) + "]")
    return "\n".join(lines)


def nested(levels: int, kind: str = "seq", inner: str = "1") -> str:
    """A flow value nested ``levels`` deep: ``[[[...1...]]]`` (kind 'seq') or
    ``{a: {a: ... 1}}`` (kind 'map')."""
    if kind == "seq":
        return "[" * levels + inner + "]" * levels
    return "{a: " * levels + inner + "}" * levels


def mtx_lines(name: str, fn_lines: Callable[[list[str]], list[str]], what: str) -> Edit:
    """Rewrite the Matrix Market file ``name`` line by line: ``fn_lines`` gets the lines
    (without their ends) and returns the new ones; written back with LF line ends."""
    def fn(ws: Path) -> None:
        path = ws / name
        lines = path.read_text(encoding="utf-8").split("\n")
        if lines and lines[-1] == "":
            lines = lines[:-1]
        path.write_text("\n".join(fn_lines(lines)) + "\n", encoding="utf-8")
    return Edit(f"{name}: {what}", fn)
