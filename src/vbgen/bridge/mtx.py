"""Matrix Market import and export of a bridge's free-DOF M and K.

A model made in ANSYS, OpenSees or Abaqus is brought in as (paths relative to the YAML file):

* ``mass``, ``stiffness``: Matrix Market files (ndof × ndof, symmetric or general);
* ``dof_map``: CSV with header ``index,node,direction``: free-DOF index (0-based) → node id and
  direction (ux uy uz rx ry rz);
* ``nodes``: CSV with header ``id,x,y,z`` (m);
* ``deck_nodes`` (optional): one deck node id per line (default: every node);
* ``transform`` (optional): Matrix Market (6·n_nodes × ndof) ``T``, written by vbgen's export
  when the model has rigid links, so slave nodes keep their exact motion.

Without ``transform`` the map ``T`` has a single 1 per free DOF (row 6·node + direction). The
imported model has no element table. :func:`export_matrix_market` writes the same files and a
``bridge.yaml`` that reads them back.

Checks on import (each failure is an :class:`~vbgen.errors.InputError` naming the file, the
line or matrix entry, and the fix; docs/bridge-format.md lists them):

* every file is readable UTF-8 text, not empty; a Matrix Market file is read by a strict parser
  here (a ``coordinate`` or ``array`` file, field ``real``/``integer``, ``general`` or
  ``symmetric``; every entry line complete, indices whole numbers within the size);
* every matrix entry and node coordinate is finite, and no entry is beyond :data:`MAX_ENTRY`;
* M and K are square and of one size; the dof map has one row per matrix row, each naming a
  known node and a distinct (node, direction); T is (6·n_nodes × ndof) and maps each free DOF
  to its own (node, direction);
* M and K are symmetric: |a_ij − a_ji| ≤ :data:`SYMMETRY_TOL`·sqrt(|a_ii|·|a_jj|) (the largest
  offender is named);
* M is positive definite over the DOFs that carry mass (a DOF whose row of M is zero is
  massless, as the rotations of lumped-mass beams): every LDLᵀ pivot > :data:`MASS_PIVOT_MIN`
  times its diagonal entry;
* K is positive definite, from the LDLᵀ factorisation that the modal analysis and static
  solves reuse (:func:`vbgen.bridge.modal.check_mechanism`): a mechanism names its DOFs, a
  negative pivot (a mode with ω² < 0) the DOF of the most negative one.
"""

from __future__ import annotations

import csv
import io
import math
import re
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.io
import scipy.sparse as sp

from .. import limits
from ..atomic import write_atomic
from ..errors import InputError, Problem
from .modal import ldlt_pivots
from .model import BridgeModel, NodeTable, _check_zero_stiffness, _empty_elements
from .spec import DIRS, BridgeSpec, Where

__all__ = ["export_matrix_market", "build_imported", "SYMMETRY_TOL", "MAX_ENTRY", "MASS_PIVOT_MIN"]

#: Relative asymmetry allowed in M and K: |a_ij − a_ji| ≤ SYMMETRY_TOL·sqrt(|a_ii|·|a_jj|).
#: sqrt(|a_ii a_jj|) is the natural size of entry ij (a positive semi-definite matrix has
#: |a_ij| ≤ sqrt(a_ii a_jj)), whatever the units of DOFs i and j (m or rad), so a small entry
#: is not measured against the largest one. Exporters write 15 to 17 significant digits and
#: form Tᵀ K T in floating point: their asymmetry is 1e-13 or less; 1e-9 leaves four orders of
#: margin above that and is far below any asymmetry that would change a response.
SYMMETRY_TOL = 1e-9
#: Largest |entry| of an imported matrix. No SI mass (kg, kg·m²), stiffness (N/m, N/rad,
#: N·m/rad) or rigid offset (m) comes near; beyond it the products vbgen forms (T K Tᵀ, K u,
#: αM + βK) could overflow double precision.
MAX_ENTRY = 1e100
#: Smallest LDLᵀ pivot of M relative to its diagonal entry (the same level at which
#: :data:`vbgen.bridge.modal.PIVOT_TRIGGER` suspects a singular K).
MASS_PIVOT_MIN = 1e-10
#: Problems reported per companion file; the rest are counted, so a wrong 10⁵-row file gives a
#: report one can read.
MAX_PROBLEMS_PER_FILE = 20


# -- export -------------------------------------------------------------------------------------

def _mm_text(A: sp.spmatrix, symmetric: bool) -> str:
    buf = io.BytesIO()
    scipy.io.mmwrite(buf, sp.coo_matrix(A), symmetry="symmetric" if symmetric else "general", precision=17)
    return buf.getvalue().decode("ascii")


def _csv_text(header: list[str], rows) -> str:
    """CSV text through the csv module: an id with a comma or a quote is quoted, not split."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    return buf.getvalue()


def export_matrix_market(model, directory: str | Path) -> list[Path]:
    """Write M.mtx, K.mtx, dofs.csv, nodes.csv, deck_nodes.txt (and T.mtx if needed), bridge.yaml.

    Returns the paths written. Every file is written atomically, and only after every text is
    made: a node id that the files cannot carry back (leading or trailing blanks, a line break,
    a leading ``#``) is an InputError and nothing is written. ``bridge.yaml`` is emitted by a
    YAML dumper, so the model name (``<name>-export``) reads back as exactly that string.
    """
    _check_exportable_ids(model)
    sym = lambda A: 0.5 * A + 0.5 * A.T  # noqa: E731  (round-off asymmetry from Tᵀ A T)
    texts = {"M.mtx": _mm_text(sym(model.M), True), "K.mtx": _mm_text(sym(model.K), True)}
    texts["dofs.csv"] = _csv_text(["index", "node", "direction"],
                                  ([i, *model.free_dof_label(i)] for i in range(model.ndof)))
    texts["nodes.csv"] = _csv_text(["id", "x", "y", "z"],
                                   ([nid, repr(x), repr(y), repr(z)] for nid, (x, y, z) in
                                    zip(model.nodes.ids, model.nodes.xyz.tolist())))
    texts["deck_nodes.txt"] = "".join(f"{model.nodes.ids[r]}\n" for r in model.deck_nodes)
    simple = _is_selection(model.T)
    if not simple:
        texts["T.mtx"] = _mm_text(model.T, False)
    texts["bridge.yaml"] = _bridge_yaml(model, simple)
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    for name, text in texts.items():
        write_atomic(d / name, text)
        written.append(d / name)
    return written


def _bridge_yaml(model, simple: bool) -> str:
    """The exported ``bridge.yaml``: a comment line, then a mapping dumped by ruamel.yaml (every
    string quoted or escaped as YAML needs, so no name can add or change a key). The text is
    read back before it is used: it must give the same mapping."""
    from ruamel.yaml import YAML

    from ..yamlio import load_yaml_text

    doc: dict = {"type": "matrix_market", "name": f"{model.name}-export", "mass": "M.mtx",
                 "stiffness": "K.mtx", "dof_map": "dofs.csv", "nodes": "nodes.csv",
                 "deck_nodes": "deck_nodes.txt"}
    if not simple:
        doc["transform"] = "T.mtx"
    a, b = model.rayleigh_coefficients
    if a or b:
        doc["damping"] = {"alpha": float(a), "beta": float(b)}
    # the source name goes into a comment: every character that could end it is replaced
    source = "".join(c if c.isprintable() else "?" for c in Path(str(model.file)).name)
    # readable non-ASCII first; ruamel writes a raw NEL (U+0085) into a quoted string, which
    # YAML reads as a line break, so if the text does not read back, every non-ASCII
    # character is escaped
    for readable in (True, False):
        yaml = YAML(typ="safe", pure=True)
        yaml.default_flow_style = False
        yaml.representer.sort_base_mapping_type_on_output = False   # keys in the order above
        yaml.allow_unicode = readable
        yaml.width = 1 << 16                # no folding of a long name
        buf = io.StringIO()
        yaml.dump(doc, buf)
        text = f"# exported by vbgen from {source}\n" + buf.getvalue()
        if load_yaml_text(text, "bridge.yaml").plain() == doc:
            return text
    raise InputError(Problem(model.file, None, "name", f"the model name {str(model.name)[:40]!r} cannot be "
                             "written to YAML and read back unchanged", "give the model a plain name"))


#: Characters str.splitlines() breaks a line at: no node id of the exported files may hold one.
_LINE_BREAKS = "\n\r\x0b\x0c\x1c\x1d\x1e\x85\u2028\u2029"


def _check_exportable_ids(model) -> None:
    """Refuse node ids that the exported CSV and deck-node files cannot give back unchanged."""
    def bad(s: str) -> bool:
        return s != s.strip() or not s or s.startswith("#") or any(c in s for c in _LINE_BREAKS)

    wrong = [i for i in model.nodes.ids if bad(str(i))]
    if wrong:
        w = model._node_where.get(str(wrong[0]))
        raise InputError(Problem(model.file, w.line if w else None, w.key if w else "nodes",
                                 f"node id {str(wrong[0])!r} cannot be exported ({len(wrong)} such id(s)): "
                                 "the node files are read without blanks around an id, one id a "
                                 "line, and a line starting with # is a comment",
                                 "rename the node without leading or trailing blanks, line breaks "
                                 "or a leading #"))


def _is_selection(T: sp.spmatrix) -> bool:
    """True if T has one entry 1.0 per column and at most one per row."""
    T = sp.csc_matrix(T)
    return (T.nnz == T.shape[1] and np.all(T.data == 1.0) and np.all(np.diff(T.indptr) == 1)
            and len(np.unique(T.indices)) == T.nnz)


# -- reading the companion files ----------------------------------------------------------------

class _Problems(list):
    """The problems of one import, at most :data:`MAX_PROBLEMS_PER_FILE` per file; the rest are
    counted in one closing problem per file."""

    def __init__(self):
        super().__init__()
        self.count: dict[str, int] = {}

    def add(self, path, line: int | None, message: str, fix: str, key: str = "") -> None:
        """Record one problem of ``path``."""
        k = str(path)
        self.count[k] = self.count.get(k, 0) + 1
        if self.count[k] <= MAX_PROBLEMS_PER_FILE:
            self.append(Problem(k, line, key, message, fix))

    def raise_if_any(self) -> None:
        """Raise one InputError with every problem recorded so far, if there is any."""
        if self:
            more = [Problem(k, None, "", f"{n - MAX_PROBLEMS_PER_FILE} more problem(s) in this file",
                            "correct the ones above; the rest are likely of the same kind")
                    for k, n in self.count.items() if n > MAX_PROBLEMS_PER_FILE]
            raise InputError(list(self) + more)


def _read_text(path: Path, problems: _Problems) -> str | None:
    """The text of a companion file (UTF-8, a byte-order mark allowed, line ends made ``\\n``),
    or None after a problem: unreadable (permissions, a directory), not UTF-8, NUL bytes, empty."""
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        problems.add(path, None, f"cannot read the file ({exc.strerror or type(exc).__name__})",
                     "give a readable regular file (check the path and its permissions)")
        return None
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        problems.add(path, data.count(b"\n", 0, exc.start) + 1,
                     f"not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start})",
                     "save the file as UTF-8 (or plain ASCII) text")
        return None
    if "\x00" in text:
        problems.add(path, text.count("\n", 0, text.index("\x00")) + 1, "the file holds NUL bytes (a binary file?)",
                     "give the text file the format asks for")
        return None
    if not text.strip():
        problems.add(path, 1, "the file is empty", "export the data into it again")
        return None
    if "\r" in text:
        text = text.replace("\r\n", "\n").replace("\r", "\n")
    return text


def _read_csv(path: Path, header: list[str], problems: _Problems) -> str | None:
    """The text of a CSV file whose first line is ``header`` (more columns allowed), or None
    after a problem (see :func:`_read_text`, a wrong header)."""
    text = _read_text(path, problems)
    if text is None:
        return None
    try:
        head = [h.strip() for h in next(csv.reader([text.split("\n", 1)[0]]))]
    except (csv.Error, StopIteration):
        head = []
    if head[:len(header)] != header:
        problems.add(path, 1, f"header must be {','.join(header)}, got {','.join(head)[:80]!r}",
                     f"write the header line {','.join(header)}")
        return None
    return text


def _csv_rows(path: Path, text: str, problems: _Problems) -> list[tuple[int, list[str]]]:
    """(line, stripped cells) of the data rows, by the csv module (quotes, a quoted line break);
    blank rows skipped."""
    reader = csv.reader(io.StringIO(text))
    rows = []
    start = 1
    try:
        width = len(next(reader))
        while True:
            start = reader.line_num + 1      # a quoted line break makes a row span lines
            r = next(reader, None)
            if r is None:
                break
            cells = [c.strip() for c in r]
            if len(cells) > width and any(cells[width:]):
                # a cell with no column: a shifted or merged row, whose values would be misread
                problems.add(path, start, f"the row has {len(cells)} cells, the header "
                             f"{width} columns", "give each row exactly the header's columns")
            elif any(cells):
                rows.append((start, cells))
    except csv.Error as exc:
        problems.add(path, start, f"not a readable CSV file ({exc})", "write plain comma-separated rows")
    return rows


def _csv_fast(text: str, ncols: int) -> tuple[np.ndarray, np.ndarray] | None:
    """(lines, cells (rows, ≥ ncols) of str) of a plain CSV text, by numpy's C reader; None if
    the text has a quote, a blank line or rows of unequal length: :func:`_csv_rows` then reads it
    row by row, with a message for each bad row. For a 10⁵-row file it is about 3× faster."""
    body = text.split("\n", 1)[1].rstrip("\n") if "\n" in text else ""
    if not body or '"' in body or "\n\n" in body:
        return None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            cells = np.loadtxt(io.StringIO(body), dtype=str, delimiter=",", comments=None, ndmin=2)
    except ValueError:
        return None
    if cells.shape[1] < ncols or len(cells) != body.count("\n") + 1:
        return None
    return np.arange(2, len(cells) + 2), np.char.strip(cells)


# -- Matrix Market ------------------------------------------------------------------------------

@dataclass(frozen=True)
class _MMHeader:
    """The banner and size line of a Matrix Market file."""

    fmt: str            # coordinate | array
    symmetric: bool
    nrows: int
    ncols: int
    entries: int        # entry lines the file must have
    skip: int           # lines before the first entry line
    size_line: int


_MM_BANNER = "%%MatrixMarket matrix coordinate real general (or symmetric)"
_WHOLE = re.compile(r"[0-9]+\Z")


def _mm_header(path: Path, problems: _Problems) -> _MMHeader | None:
    """Parse the banner and the size line (reading only those lines); None after a problem."""
    try:
        with open(path, "rb") as fh:
            return _mm_header_lines(path, fh, problems)
    except OSError as exc:
        problems.add(path, None, f"cannot read the file ({exc.strerror or type(exc).__name__})",
                     "give a readable regular file (check the path and its permissions)")
        return None


def _mm_header_lines(path: Path, fh, problems: _Problems) -> _MMHeader | None:
    """:func:`_mm_header` on an open binary file."""
    def line(k: int) -> str | None:
        raw = fh.readline(1 << 16)
        try:
            return raw.decode("utf-8-sig" if k == 1 else "utf-8")
        except UnicodeDecodeError:
            problems.add(path, k, "not UTF-8 text", "save the file as UTF-8 (or plain ASCII) text")
            return None

    first = line(1)
    if first is None:
        return None
    if not first.strip():
        problems.add(path, 1, "the file is empty (no Matrix Market banner)",
                     f"export the matrix in Matrix Market format: first line {_MM_BANNER}")
        return None
    banner = first.split()
    low = [t.lower() for t in banner]
    if len(low) != 5 or low[0] != "%%matrixmarket" or low[1] != "matrix" or low[2] not in ("coordinate", "array"):
        problems.add(path, 1, "not a Matrix Market matrix file (no '%%MatrixMarket matrix ...' banner)",
                     f"export the matrix in Matrix Market format: first line {_MM_BANNER}")
        return None
    if low[3] not in ("real", "double", "integer") or low[4] not in ("general", "symmetric"):
        problems.add(path, 1, f"'{banner[3]} {banner[4]}' matrices are not supported: M, K and T are "
                     "real, general or symmetric", f"export a real matrix: first line {_MM_BANNER}")
        return None
    k = 1
    while True:                             # comment and blank lines, then the size line
        k += 1
        raw = line(k)
        if raw is None:
            return None
        if not raw:
            problems.add(path, None, "no size line after the banner", "give 'rows columns entries' after the banner")
            return None
        if raw.split("%", 1)[0].strip():
            break
    return _mm_size(path, raw, k, low[2], low[4] == "symmetric", problems)


def _mm_size(path: Path, raw: str, k: int, fmt: str, sym: bool, problems: _Problems) -> _MMHeader | None:
    """The size line ``raw`` (line ``k``) checked: whole numbers, a non-empty matrix, a square
    symmetric one, no more entries than places, within the DOF limit."""
    size = raw.split("%", 1)[0].split()
    want = 3 if fmt == "coordinate" else 2
    if len(size) != want or not all(_WHOLE.match(t) for t in size):
        problems.add(path, k, f"bad size line {raw.strip()[:60]!r}",
                     "give 'rows columns entries' (coordinate) or 'rows columns' (array) as whole numbers")
        return None
    nr, nc = int(size[0]), int(size[1])
    places = nr * (nr + 1) // 2 if sym else nr * nc
    entries = int(size[2]) if want == 3 else places
    why = ("a symmetric matrix must be square" if sym and nr != nc else
           "the matrix is empty" if nr == 0 or nc == 0 else
           f"{entries} entries cannot fit in a {nr}×{nc} matrix" if entries > places else "")
    if why:
        problems.add(path, k, f"bad size line {raw.strip()[:60]!r}: {why}", "export the whole matrix again")
        return None
    over = limits.exceeded("dofs", max(nr, nc), file=str(path), line=k, what="matrix size")
    if over is not None:
        problems.append(over)
        return None
    return _MMHeader(fmt, sym, nr, nc, entries, k, k)


def _data_lines(text: str, skip: int):
    """(line number, text) of the entry lines after the header (comments and blanks skipped)."""
    for k, raw in enumerate(text.split("\n")[skip:], start=skip + 1):
        if raw.split("%", 1)[0].strip():
            yield k, raw


def _entry_line(path: Path, skip: int, n: int) -> int | None:
    """Line number of the n-th (0-based) entry line (read again: only for a message)."""
    text = _read_text(path, _Problems())
    for j, (k, _) in enumerate(_data_lines(text or "", skip)):
        if j == n:
            return k
    return None


_NUMBER = re.compile(r"[+-]?((\d+\.?\d*|\.\d+)([eE][+-]?\d+)?|nan|inf|infinity)\Z", re.IGNORECASE)
_INDEX = re.compile(r"[+-]?[0-9]+\Z")


def _mm_values(path: Path, head: _MMHeader, problems: _Problems) -> tuple | None:
    """The entries as arrays (rows, columns, values) — 1-based whole indices as int64 — or
    (None, None, values) for an array file; parsed strictly by numpy's C reader (scipy's reader
    takes '1.0.5' for 1.0 and crashes on some garbage). None after a problem."""
    coord = head.fmt == "coordinate"
    # integer columns parse faster than floats, and refuse '1.5' as an index by themselves
    dtype = [("i", np.int64), ("j", np.int64), ("v", np.float64)] if coord else np.float64
    try:
        with open(path, encoding="utf-8-sig") as fh, warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)     # "input contained no data"
            vals = np.loadtxt(fh, comments="%", skiprows=head.skip, ndmin=1 if coord else 2, dtype=dtype)
    except (ValueError, OverflowError, OSError):
        _mm_bad_line(path, head, problems)
        return None
    if not coord and len(vals) and vals.shape[1] != 1:
        problems.add(path, head.skip + 1, f"entry lines have {vals.shape[1]} numbers, an array file has "
                     "one", "write one value a line, column by column")
        return None
    if len(vals) != head.entries:
        problems.add(path, head.size_line, f"the size line declares {head.entries} entries, the file has "
                     f"{len(vals)}", "export the matrix again (the file may be truncated)")
        return None
    if coord:
        return vals["i"], vals["j"], vals["v"]
    return None, None, vals[:, 0]


def _mm_bad_line(path: Path, head: _MMHeader, problems: _Problems) -> None:
    """Name the first entry line numpy could not read (its own message counts rows its own way)."""
    text = _read_text(path, problems)      # a problem of its own if not UTF-8 or with NUL bytes
    if text is None:
        return
    coord = head.fmt == "coordinate"
    for k, raw in _data_lines(text, head.skip):
        toks = raw.split("%", 1)[0].split()
        if (len(toks) != (3 if coord else 1) or not _NUMBER.match(toks[-1])
                or (coord and not all(_INDEX.match(t) and abs(int(t)) < 2 ** 63 for t in toks[:2]))):
            problems.add(path, k, f"bad entry line {raw.strip()[:60]!r}",
                         "write one entry a line: 'row column value' with whole 1-based indices "
                         "(coordinate) or 'value' (array)")
            return
    problems.add(path, None, "not a readable Matrix Market file", "export the matrix again")


def _read_mm(path: Path, problems: _Problems) -> sp.csc_matrix | None:
    """A Matrix Market file as a CSC matrix (duplicate entries summed), every entry checked:
    whole indices within the size, finite values no larger than :data:`MAX_ENTRY`. None after
    a problem."""
    head = _mm_header(path, problems)
    got = _mm_values(path, head, problems) if head is not None else None
    if got is None:
        return None
    i, j, v = got
    if head.fmt == "coordinate":
        bad = (i < 1) | (j < 1) | (i > head.nrows) | (j > head.ncols)
        if bad.any():
            n = int(np.argmax(bad))
            problems.add(path, _entry_line(path, head.skip, n), f"entry index ({i[n]}, {j[n]}) is not "
                         f"within 1..{head.nrows} × 1..{head.ncols}", "give 1-based row and column indices")
            return None
        i, j = i - 1, j - 1
    elif head.symmetric:    # column-major; a symmetric array file holds the lower triangle
        j, i = np.triu_indices(head.nrows)
    else:
        j, i = np.divmod(np.arange(len(v)), head.nrows)
    bad = ~np.isfinite(v) | (np.abs(v) > MAX_ENTRY)
    if bad.any():
        n = int(np.argmax(bad))
        problems.add(path, _entry_line(path, head.skip, n), f"entry (row {i[n] + 1}, column {j[n] + 1}) is "
                     f"{float(v[n])!r}" + ("" if not np.isfinite(v[n]) else f", beyond ±{MAX_ENTRY:g}"),
                     "give finite values in SI units (kg, kg·m², N/m, N·m/rad)")
        return None
    if head.symmetric:
        if np.any(i < j) and np.any(i > j):
            n = int(np.argmax(i < j))
            problems.add(path, _entry_line(path, head.skip, n), f"a symmetric file holds one triangle, this "
                         f"one has entries on both sides of the diagonal (row {i[n] + 1}, column {j[n] + 1})",
                         "write the lower triangle only (row ≥ column), or declare the file 'general'")
            return None
        off = i != j
        i, j, v = np.concatenate([i, j[off]]), np.concatenate([j, i[off]]), np.concatenate([v, v[off]])
    A = sp.csc_matrix((v, (i, j)), shape=(head.nrows, head.ncols))
    A.sum_duplicates()
    A.eliminate_zeros()
    return A


# -- building the imported model ----------------------------------------------------------------

@dataclass
class _Files:
    """What the companion files hold once read (None: the file had a problem)."""

    M: sp.csc_matrix | None
    K: sp.csc_matrix | None
    nodes: tuple | None          # (ids, xyz, where)
    dof_text: str | None
    deck_text: str | None
    T: sp.csc_matrix | None


def build_imported(spec: BridgeSpec):
    """BridgeModel from Matrix Market files (see the module docstring for the checks)."""
    problems = _Problems()
    got = _read_files(spec, problems)
    problems.raise_if_any()
    M, K, T = got.M, got.K, got.T
    ids, xyz, where = got.nodes
    index = {k: i for i, k in enumerate(ids)}
    ndof = M.shape[0]
    for A, p in ((M, spec.mass_path), (K, spec.stiffness_path)):
        if A.shape != (ndof, ndof):
            problems.add(p, None, f"matrix is {A.shape[0]}×{A.shape[1]}, M is {M.shape[0]}×{M.shape[1]}",
                         "give square M and K of the same size (the free DOFs)")
    problems.raise_if_any()
    free_full, dof_lines = _free_dof_map(spec, got.dof_text, index, ndof, problems)
    deck = np.arange(len(ids))
    if spec.deck_nodes_path is not None:
        deck = _read_deck_nodes(spec.deck_nodes_path, got.deck_text, index, problems)
    if T is not None and T.shape != (6 * len(ids), ndof):
        problems.add(spec.transform_path, None, f"T is {T.shape[0]}×{T.shape[1]}, expected "
                     f"{6 * len(ids)}×{ndof} (6 per node × free DOFs)",
                     "export T over all node DOFs (6 per node) × free DOFs")
    problems.raise_if_any()
    label = _dof_labeller(spec, ids, free_full, dof_lines)
    if T is None:
        T = sp.csc_matrix((np.ones(ndof), (free_full, np.arange(ndof))), shape=(6 * len(ids), ndof))
    else:
        _check_transform(spec.transform_path, T, free_full, label, problems)
    for A, p in ((M, spec.mass_path), (K, spec.stiffness_path)):
        _check_symmetric(A, p, label, problems)
    problems.raise_if_any()
    M = sp.csc_matrix(0.5 * M + 0.5 * M.T)     # exact for a symmetric file; halves never overflow
    K = sp.csc_matrix(0.5 * K + 0.5 * K.T)
    M.eliminate_zeros()
    K.eliminate_zeros()
    model = BridgeModel(file=spec.file, name=spec.name, dimension=3,
                        nodes=NodeTable(ids=tuple(ids), xyz=xyz),
                        elements=_empty_elements(), T=T, M=M, K=K,
                        M_full=sp.csc_matrix(T @ M @ T.T), K_full=sp.csc_matrix(T @ K @ T.T),
                        deck_nodes=deck, lanes_node=spec.lanes_node, spec=spec, node_where=where,
                        free_full=free_full,
                        matrix_files={"mass": str(spec.mass_path), "stiffness": str(spec.stiffness_path),
                                      "dof_map": str(spec.dof_map_path)})
    _check_zero_stiffness(model)
    # K positive definite (no mechanism, no negative pivot); the LU is kept for the modal
    # analysis and static solves, so this is the one factorisation of K they would make anyway
    lu = model.factor_K()
    _check_mass(M, spec.mass_path, label, problems, order=lu.perm_c)   # K's ordering serves M
    problems.raise_if_any()
    return model


def _read_files(spec: BridgeSpec, problems: _Problems) -> _Files:
    """Read every companion file, recording the problems of each."""
    nodes = _read_nodes(spec.nodes_path, problems)
    deck_text = None
    if spec.deck_nodes_path is not None:
        deck_text = _read_text(spec.deck_nodes_path, problems)
    return _Files(M=_read_mm(spec.mass_path, problems), K=_read_mm(spec.stiffness_path, problems),
                  nodes=nodes, dof_text=_read_csv(spec.dof_map_path, ["index", "node", "direction"], problems),
                  deck_text=deck_text,
                  T=_read_mm(spec.transform_path, problems) if spec.transform_path is not None else None)


def _dof_labeller(spec: BridgeSpec, ids: list[str], free_full: np.ndarray, dof_lines: np.ndarray):
    """``label(i)``: 'row i+1 (node n uz, dofs.csv line k)' for messages about matrix row i."""
    name = spec.dof_map_path.name

    def label(i: int) -> str:
        full = int(free_full[i])
        return f"row {i + 1} (node {ids[full // 6]} {DIRS[full % 6]}, {name} line {int(dof_lines[i])})"

    return label


def _read_nodes(path: Path, problems: _Problems):
    """(ids, coordinates, rows for messages) of the ``nodes`` CSV (id,x,y,z, m); None after a
    problem with the file itself."""
    text = _read_csv(path, ["id", "x", "y", "z"], problems)
    if text is None:
        return None
    fast = _csv_fast(text, 4)
    if fast is not None:
        lines, cells = fast
        ids = cells[:, 0]
        try:
            xyz = cells[:, 1:4].astype(float)
        except ValueError:
            xyz = None
        if xyz is not None and np.all(np.isfinite(xyz)) and np.all(np.char.str_len(ids) > 0):
            ids = ids.tolist()
            where = {k: Where(int(n), f"{path.name}:{k}") for k, n in zip(ids, lines.tolist())}
            if len(where) == len(ids):           # no id repeated
                return ids, xyz, where
    ids, xyz, where = [], [], {}
    for line, r in _csv_rows(path, text, problems):
        try:
            x, y, z = (float(v) for v in r[1:4])
        except ValueError:
            x = None
        if x is None or len(r) < 4 or not r[0]:
            problems.add(path, line, f"bad node row {','.join(r)[:80]!r}", "write id,x,y,z with numbers (m)")
        elif not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
            problems.add(path, line, f"node {r[0]} has a coordinate that is not finite ({','.join(r[1:4])})",
                         "give finite coordinates in m")
        elif r[0] in where:
            problems.add(path, line, f"node id {r[0]} repeated (line {where[r[0]].line} too)", "give unique node ids")
        else:
            ids.append(r[0])
            xyz.append((x, y, z))
            where[r[0]] = Where(line, f"{path.name}:{r[0]}")
    if not ids and not problems.count.get(str(path)):
        problems.add(path, None, "the file lists no node", "give one row id,x,y,z per node")
    return ids, np.array(xyz, float).reshape(-1, 3), where


def _free_dof_map(spec: BridgeSpec, text: str, index: dict[str, int], ndof: int,
                  problems: _Problems) -> tuple[np.ndarray, np.ndarray]:
    """free DOF → full DOF (6·node row + direction), and the CSV line of each, from the
    ``dof_map`` text; every matrix row must have exactly one, and no two the same (node,
    direction)."""
    fast = _dof_map_fast(text, index, ndof)
    if fast is not None:
        return fast
    path = spec.dof_map_path
    free_full = np.full(ndof, -1, dtype=np.int64)
    lines = np.zeros(ndof, dtype=np.int64)
    seen: dict[int, int] = {}
    for line, r in _csv_rows(path, text, problems):
        try:
            i = int(r[0])
            nid, d = r[1], r[2]
        except (ValueError, IndexError):
            problems.add(path, line, f"bad row {','.join(r)[:80]!r}", "write index,node,direction")
            continue
        why = (f"node {nid[:40]} is not in {spec.nodes_path.name}" if nid not in index else
               f"unknown direction {d[:20]!r}" if d not in DIRS else
               f"DOF index {i} outside 0..{ndof - 1}" if not 0 <= i < ndof else
               f"DOF index {i} listed twice (line {lines[i]} too)" if free_full[i] >= 0 else "")
        if not why and (full := 6 * index[nid] + DIRS.index(d)) in seen:
            why = f"node {nid} {d} is listed twice (line {seen[full]} too)"
        if why:
            problems.add(path, line, why, "give one row index,node,direction per matrix row (0-based "
                         f"index, a node of {spec.nodes_path.name}, one of {' '.join(DIRS)}), each once")
            continue
        free_full[i], lines[i], seen[full] = full, line, line
    if not problems.count.get(str(path)) and np.any(free_full < 0):
        miss = np.nonzero(free_full < 0)[0]
        problems.add(path, None, f"{len(miss)} matrix rows have no row here (0-based indices "
                     f"{', '.join(map(str, miss[:10]))}{', …' if len(miss) > 10 else ''}); the matrices "
                     f"have {ndof} rows", "give one row per matrix row")
    return free_full, lines


def _dof_map_fast(text: str, index: dict[str, int], ndof: int) -> tuple[np.ndarray, np.ndarray] | None:
    """The dof map by whole-column operations, or None if any row is wrong (the row-by-row
    reading then names it)."""
    fast = _csv_fast(text, 3)
    if fast is None or len(fast[0]) != ndof:
        return None
    lines, cells = fast
    try:
        i = cells[:, 0].astype(np.int64)
    except (ValueError, OverflowError):
        return None
    node = np.array([index.get(k, -1) for k in cells[:, 1].tolist()], dtype=np.int64)
    code = {d: k for k, d in enumerate(DIRS)}
    d = np.array([code.get(k, -1) for k in cells[:, 2].tolist()], dtype=np.int64)
    if node.min() < 0 or d.min() < 0 or i.min() < 0 or i.max() >= ndof:
        return None
    full = 6 * node + d
    # each index once and each (node, direction) once: counts by bincount, O(n)
    if np.bincount(i, minlength=ndof).max() > 1 or np.bincount(full).max() > 1:
        return None
    free_full = np.empty(ndof, dtype=np.int64)
    dof_lines = np.empty(ndof, dtype=np.int64)
    free_full[i], dof_lines[i] = full, lines
    return free_full, dof_lines


def _read_deck_nodes(path: Path, text: str, index: dict[str, int], problems: _Problems) -> np.ndarray:
    """Sorted node rows of the ``deck_nodes`` file (one id a line; blank and # lines skipped)."""
    rows = []
    for line, raw in enumerate(text.split("\n"), start=1):
        t = raw.strip()
        if not t or t.startswith("#"):
            continue
        if t not in index:
            problems.add(path, line, f"deck node {t[:40]} is not in the nodes file",
                         "list only node ids of the nodes file")
            continue
        rows.append(index[t])
    if not rows and not problems.count.get(str(path)):
        problems.add(path, None, "the file lists no deck node", "list the deck node ids, one a line "
                     "(or leave deck_nodes out: every node is then a deck node)")
    return np.array(sorted(set(rows)), dtype=np.int64)


# -- matrix checks ------------------------------------------------------------------------------

def _check_transform(path: Path, T: sp.csc_matrix, free_full: np.ndarray, label, problems: _Problems) -> None:
    """Row 6·node + direction of free DOF i must be the unit row e_iᵀ: the DOF is that node's
    motion (a T from vbgen's export always is; any other row would contradict the dof map)."""
    R = T.tocsr()
    n = len(free_full)
    cnt = np.diff(R.indptr)[free_full]
    first = R.indptr[free_full]
    ok = cnt == 1
    ok[ok] = (R.indices[first[ok]] == np.nonzero(ok)[0]) & (np.abs(R.data[first[ok]] - 1.0) <= 1e-12)
    if not ok.all():
        i = int(np.argmin(ok))
        problems.add(path, None, f"row {free_full[i] + 1} of T must be the unit row of free DOF {i} "
                     f"({label(i)}): 1 in column {i + 1}, 0 elsewhere ({n} free DOFs)",
                     "export T with the dof map of the same model")


def _check_symmetric(A: sp.csc_matrix, path: Path, label, problems: _Problems) -> None:
    """|a_ij − a_ji| ≤ SYMMETRY_TOL·sqrt(|a_ii|·|a_jj|); the largest offender is named."""
    s = np.sqrt(np.abs(A.diagonal()))
    D = (0.5 * A - 0.5 * A.T).tocoo()       # halves: no overflow even at MAX_ENTRY
    D.sum_duplicates()
    r, c, v = D.row, D.col, 2.0 * np.abs(D.data)
    scale = s[r] * s[c]
    bad = v > SYMMETRY_TOL * scale
    if not bad.any():
        return
    with np.errstate(divide="ignore", invalid="ignore"):
        rel = np.where(scale > 0, v / scale, np.inf)
    k = int(np.argmax(np.where(bad, rel, -1.0)))
    i, j = int(r[k]), int(c[k])
    problems.add(path, None, f"the matrix is not symmetric: entry ({i + 1}, {j + 1}) = {float(A[i, j])!r} but "
                 f"({j + 1}, {i + 1}) = {float(A[j, i])!r}; |difference|/sqrt(|a_ii·a_jj|) = {rel[k]:.3g} > "
                 f"{SYMMETRY_TOL:g} ({int(bad.sum()) // 2 or 1} such pair(s); {label(i)})",
                 "export the symmetric M or K of the model (a non-symmetric matrix is no mass or "
                 "stiffness of a linear elastic bridge)", key=f"entry ({i + 1}, {j + 1})")


def _check_mass(M: sp.csc_matrix, path: Path, label, problems: _Problems,
                order: np.ndarray | None = None) -> None:
    """M positive definite over the DOFs with mass (zero rows allowed: massless DOFs). ``order``:
    a fill-reducing ordering to factorise M with (K's: M has K's pattern or less)."""
    diag = M.diagonal()
    fix = "export the mass matrix of the model in kg and kg·m²: symmetric, positive definite"
    if np.any(diag < 0):
        i = int(np.argmin(diag))
        problems.add(path, None, f"M[{i + 1},{i + 1}] = {float(diag[i])!r} < 0: a mass matrix has no negative "
                     f"diagonal entry ({label(i)})", fix, key=f"entry ({i + 1}, {i + 1})")
        return
    massless = diag == 0
    if massless.all():
        problems.add(path, None, "M is zero: the model has no mass", fix)
        return
    cols = np.nonzero(massless & (np.diff(M.indptr) > 0))[0]
    if len(cols):
        j = int(cols[0])
        i = int(M.indices[M.indptr[j]])
        problems.add(path, None, f"M[{j + 1},{j + 1}] = 0 but M[{i + 1},{j + 1}] = {float(M[i, j])!r}: a DOF without "
                     f"mass couples no mass, else M is indefinite ({label(j)})", fix, key=f"entry ({i + 1}, {j + 1})")
        return
    if M.nnz == np.count_nonzero(diag):
        return                               # diagonal (lumped) M: positive on the DOFs with mass
    # a massless DOF has an empty row: a 1 on its diagonal leaves the other pivots as they are
    A = (M + sp.diags(massless.astype(float))).tocsc()
    _, piv = ldlt_pivots(A, order)
    if piv is None:
        problems.add(path, None, "M is not positive definite: its LDLᵀ factorisation met a zero pivot", fix)
        return
    ratio = piv / A.diagonal()
    i = int(np.argmin(ratio))
    if not ratio[i] > MASS_PIVOT_MIN:
        kind = "indefinite" if ratio[i] < 0 else "singular"
        problems.add(path, None, f"M is not positive definite ({kind}): {int(np.sum(ratio < 0))} negative "
                     f"LDLᵀ pivot(s); the smallest, {piv[i]:.6g}, is {ratio[i]:.3g} times its diagonal "
                     f"entry, at {label(i)} (at least {MASS_PIVOT_MIN:g} is needed)", fix, key=f"row {i + 1}")
