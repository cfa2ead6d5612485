"""Hostile Matrix Market imports: every bad matrix, table or file is an InputError naming the
file (and the line or entry where known) and a fix; the CLI exits 2 and writes nothing.

The base model is the 119-DOF ss_beam_3d example exported by vbgen; each case changes one
file of a copy of the export.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
import scipy.io
import scipy.linalg as sla
import scipy.sparse as sp

from vbgen.bridge import export_matrix_market, load_bridge
from vbgen.bridge.mtx import SYMMETRY_TOL
from vbgen.cli import main
from vbgen.errors import InputError

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """The ss_beam_3d example exported once (M.mtx, K.mtx, dofs.csv, nodes.csv, deck_nodes.txt)."""
    d = tmp_path_factory.mktemp("export")
    export_matrix_market(load_bridge(EXAMPLES / "ss_beam_3d" / "bridge.yaml"), d)
    return d


@pytest.fixture
def model_dir(exported, tmp_path):
    """A fresh copy of the export to spoil."""
    d = tmp_path / "m"
    shutil.copytree(exported, d)
    return d


def refused(d: Path, name: str, line: int | None = None, words: str = "") -> InputError:
    """Load ``d``; assert an InputError whose first problem names the file ``name`` (and the line
    and words, if given) and carries a fix."""
    with pytest.raises(InputError) as exc:
        load_bridge(d / "bridge.yaml")
    p = exc.value.problems[0]
    assert Path(p.file).name == name, str(exc.value)
    assert p.fix, str(p)
    if line is not None:
        assert p.line == line, str(p)
    assert words in str(p), str(p)
    return exc.value


def read(d: Path, name: str) -> sp.lil_matrix:
    return sp.lil_matrix(scipy.io.mmread(d / name))


def write(d: Path, name: str, A, symmetry: str = "general") -> None:
    scipy.io.mmwrite(d / name, sp.coo_matrix(A), symmetry=symmetry, precision=17)


def put(d: Path, name: str, data: bytes | str) -> None:
    (d / name).write_bytes(data if isinstance(data, bytes) else data.encode("utf-8"))


def replace(d: Path, name: str, old: str, new: str) -> None:
    text = (d / name).read_text(encoding="utf-8")
    assert old in text
    put(d, name, text.replace(old, new, 1))


def add_transform(d: Path, text: str) -> None:
    put(d, "T.mtx", text)
    put(d, "bridge.yaml", (d / "bridge.yaml").read_text() + "transform: T.mtx\n")


# -- class 1: asymmetric matrices ---------------------------------------------------------------

def _coupled_pair(A) -> tuple[int, int]:
    """An off-diagonal entry of A that is not zero."""
    C = sp.triu(sp.csr_matrix(A), 1).tocoo()
    return int(C.row[3]), int(C.col[3])


@pytest.mark.parametrize("name", ["K.mtx", "M.mtx"])
@pytest.mark.parametrize("rel", [1e-6, 0.5, -2.0, 100.0])
def test_asymmetric_matrix_is_refused_naming_the_largest_entry(model_dir, name, rel):
    A = read(model_dir, name)
    i, j = _coupled_pair(A)
    A[i, j] = A[i, j] * (1 + rel)
    write(model_dir, name, A)
    err = refused(model_dir, name, words="not symmetric")
    p = err.problems[0]
    assert p.key == f"entry ({i + 1}, {j + 1})"
    assert repr(float(A[i, j])) in p.message and repr(float(A[j, i])) in p.message


def test_the_largest_of_several_asymmetries_is_named(model_dir):
    K = read(model_dir, "K.mtx")
    C = sp.triu(sp.csr_matrix(K), 1).tocoo()
    (i1, j1), (i2, j2) = (C.row[2], C.col[2]), (C.row[7], C.col[7])
    K[i1, j1] *= 1 + 1e-5
    K[i2, j2] *= 1 + 1e-3
    write(model_dir, "K.mtx", K)
    assert refused(model_dir, "K.mtx").problems[0].key == f"entry ({i2 + 1}, {j2 + 1})"


def test_round_off_asymmetry_within_the_tolerance_is_accepted(model_dir):
    K = read(model_dir, "K.mtx")
    i, j = _coupled_pair(K)
    K[i, j] *= 1 + 0.01 * SYMMETRY_TOL      # far below the tolerance: averaged
    write(model_dir, "K.mtx", K)
    load_bridge(model_dir / "bridge.yaml")


def test_a_symmetric_file_listing_both_triangles_is_refused(model_dir):
    """Mirroring both triangles would double every off-diagonal entry silently."""
    K = read(model_dir, "K.mtx")
    write(model_dir, "K.mtx", K)
    replace(model_dir, "K.mtx", "coordinate real general", "coordinate real symmetric")
    refused(model_dir, "K.mtx", words="both sides of the diagonal")


# -- class 2: definiteness, NaN and Inf ---------------------------------------------------------

def _lowest_eigenvalue(A) -> float:
    return float(sla.eigvalsh(A.toarray())[0])


@pytest.mark.parametrize("change", [
    lambda K: K - 1.01 * _lowest_eigenvalue(K) * sp.identity(K.shape[0]),   # one mode with ω² < 0
    lambda K: K - 1e9 * sp.identity(K.shape[0]),                            # several
    lambda K: -K,                                                           # negative definite
    lambda K: K - sp.diags(np.eye(1, K.shape[0], 7).ravel() * 2.2 * K[7, 7]),  # one negative diagonal
], ids=["one-negative-mode", "several", "negated", "negative-diagonal"])
def test_indefinite_stiffness_is_refused(model_dir, change):
    K = sp.lil_matrix(change(read(model_dir, "K.mtx").tocsc()))
    write(model_dir, "K.mtx", K, "symmetric")
    err = refused(model_dir, "K.mtx", words="not positive semi-definite")
    assert "negative pivot" in err.problems[0].message and err.problems[0].key.startswith("row ")


def test_a_mechanism_in_imported_stiffness_names_the_stiffness_file(model_dir):
    """Remove every stiffness coupling of one node's uy: no rigid motion, yet K x = 0 for a
    combination that the restrained example does not have. Simplest: scale a DOF's row and
    column to make K singular (K e = 0 on a 2-DOF block)."""
    K = read(model_dir, "K.mtx").toarray()
    K[:, 3] = K[:, 4]
    K[3, :] = K[4, :]                        # rows 3 and 4 equal: singular, still PSD
    write(model_dir, "K.mtx", sp.lil_matrix(K), "symmetric")
    refused(model_dir, "K.mtx", words="mechanism")


@pytest.mark.parametrize("change,words", [
    (lambda M: -M, "< 0"),
    (lambda M: 0 * M, "no mass"),
    (lambda M: M - sp.diags(np.eye(1, M.shape[0], 5).ravel() * 1.5 * M[5, 5]), "< 0"),
    (lambda M: M + 3.0 * _offdiag_pair(M), "not positive definite"),
    (lambda M: M - 1.0001 * _lowest_eigenvalue(M) * sp.identity(M.shape[0]), "not positive definite"),
], ids=["negated", "zero", "negative-diagonal", "indefinite-coupling", "singular"])
def test_mass_that_is_not_positive_definite_is_refused(model_dir, change, words):
    M = sp.lil_matrix(change(read(model_dir, "M.mtx").tocsc()))
    write(model_dir, "M.mtx", M, "symmetric")
    refused(model_dir, "M.mtx", words=words)


def _offdiag_pair(M) -> sp.csc_matrix:
    """A symmetric matrix with sqrt(m_ii m_jj) at (i, j) and (j, i) for two coupled DOFs."""
    i, j = 4, 10
    v = np.sqrt(M[i, i] * M[j, j])
    return sp.csc_matrix(([v, v], ([i, j], [j, i])), shape=M.shape)


def test_massless_dofs_of_a_lumped_mass_model_are_accepted(tmp_path):
    """Lumped-mass beams have no rotary inertia about y', z': zero rows of M are allowed."""
    text = (EXAMPLES / "ss_beam_3d" / "bridge.yaml").read_text().replace(
        "mass_matrix: consistent", "mass_matrix: lumped")
    (tmp_path / "b.yaml").write_text(text)
    m = load_bridge(tmp_path / "b.yaml")
    assert m.n_mass_modes() < m.ndof
    export_matrix_market(m, tmp_path / "x")
    m2 = load_bridge(tmp_path / "x" / "bridge.yaml")
    np.testing.assert_allclose(m2.modal(3).frequencies, m.modal(3).frequencies, rtol=1e-10)


def test_a_massless_dof_coupled_to_mass_is_refused(model_dir):
    M = read(model_dir, "M.mtx")
    M[6, 6] = 0.0                            # DOF 6 keeps its off-diagonal mass: indefinite
    write(model_dir, "M.mtx", M, "symmetric")
    refused(model_dir, "M.mtx", words="M[7,7] = 0")


@pytest.mark.parametrize("name", ["K.mtx", "M.mtx"])
@pytest.mark.parametrize("text", ["nan", "inf", "-inf", "NaN", "1e999", "1e200"])
def test_non_finite_or_huge_entry_is_refused_naming_row_and_column(model_dir, name, text):
    lines = (model_dir / name).read_text().splitlines()
    r, c, _ = lines[5].split()
    lines[5] = f"{r} {c} {text}"
    put(model_dir, name, "\n".join(lines) + "\n")
    refused(model_dir, name, line=6, words=f"entry (row {r}, column {c})")


def set_line(d: Path, name: str, k: int, text: str) -> None:
    """Replace line ``k`` (1-based) of a text file."""
    lines = (d / name).read_text(encoding="utf-8").splitlines()
    lines[k - 1] = text
    put(d, name, "\n".join(lines) + "\n")


@pytest.mark.parametrize("row", ["3,nan,0.0,0.0", "3,inf,0.0,0.0", "3,4.5,-inf,0.0", "3,4.5,0.0,1e999",
                                 "3,4.5,0.0,NaN", "3,-Infinity,0,0"])
def test_non_finite_node_coordinate_is_refused(model_dir, row):
    set_line(model_dir, "nodes.csv", 5, row)
    refused(model_dir, "nodes.csv", line=5, words="not finite")


@pytest.mark.parametrize("entry", ["nan", "inf", "-1e999"])
def test_non_finite_transform_entry_is_refused(model_dir, entry):
    add_transform(model_dir, f"%%MatrixMarket matrix coordinate real general\n126 119 1\n1 1 {entry}\n")
    refused(model_dir, "T.mtx", line=3, words="entry (row 1, column 1)")


@pytest.mark.parametrize("deck", ["nan\n", "inf\n0\n", "# nothing\n\n"])
def test_deck_nodes_that_are_no_nodes_are_refused(model_dir, deck):
    put(model_dir, "deck_nodes.txt", deck)
    refused(model_dir, "deck_nodes.txt")


# -- class 3: unreadable, non-UTF-8, empty, garbage files and wrong shapes ----------------------

COMPANIONS = ["M.mtx", "K.mtx", "dofs.csv", "nodes.csv", "deck_nodes.txt"]


@pytest.mark.parametrize("name", COMPANIONS)
@pytest.mark.parametrize("spoil", ["latin-1", "empty", "blank", "binary", "nul", "garbage-text"])
def test_bad_companion_file_is_refused_naming_it(model_dir, name, spoil):
    data = (model_dir / name).read_bytes()
    put(model_dir, name, {
        "latin-1": data[:70] + "é".encode("latin-1") + data[70:],
        "empty": b"",
        "blank": b"\n  \n\t\n",
        "binary": bytes(range(256)) * 8,
        "nul": data[:-1] + b"\x00",
        "garbage-text": b"hello, world\nthis is no table\n",
    }[spoil])
    refused(model_dir, name)


@pytest.mark.parametrize("name", COMPANIONS)
def test_unreadable_companion_file_is_refused_naming_it(model_dir, name, monkeypatch):
    """Permission denied (simulated: the tests may run as root, who reads any file)."""
    target = (model_dir / name).resolve()
    real_open = open

    def deny(file, *args, **kwargs):
        if Path(file).resolve() == target:
            raise PermissionError(13, "Permission denied", str(file))
        return real_open(file, *args, **kwargs)

    monkeypatch.setattr("builtins.open", deny)
    monkeypatch.setattr(Path, "read_bytes", lambda self: deny(self, "rb").read())
    err = refused(model_dir, name, words="cannot read the file (Permission denied)")
    assert str(model_dir.parent) not in err.problems[0].message      # no path in the message text


@pytest.mark.parametrize("name", COMPANIONS)
def test_a_directory_instead_of_a_file_is_refused(model_dir, name):
    (model_dir / name).unlink()
    (model_dir / name).mkdir()
    with pytest.raises(InputError) as exc:
        load_bridge(model_dir / "bridge.yaml")
    assert name in str(exc.value)


@pytest.mark.parametrize("old,new,line,words", [
    ("\n1 1 ", "\n1 1 1.0.", 4, "bad entry line"),                  # scipy's reader takes it as 1.0
    ("\n1 1 ", "\n1.5 1 ", 4, "bad entry line"),
    ("\n1 1 ", "\n0 1 ", 4, "not within"),
    ("\n1 1 ", "\n999 1 ", 4, "not within"),
    ("\n1 1 ", "\n-3 1 ", 4, "not within"),
    ("\n1 1 ", "\n1 1 7 ", 4, "bad entry line"),                     # an extra column
    ("\n1 1 ", "\n1 ", 4, "bad entry line"),                        # a missing column
    ("\n1 1 ", "\nx y ", 4, "bad entry line"),
    ("119 119 340", "119 119 341", 3, "declares 341 entries"),       # one entry missing
    ("119 119 340", "119 119 339", None, ""),                        # one entry too many
    ("119 119 340", "119 x 340", 3, "bad size line"),
    ("119 119 340", "119 118 340", 3, "must be square"),
    ("119 119 340", "0 0 0", 3, "empty"),
    ("119 119 340", "119 119 99999999", 3, "cannot fit"),
    ("119 119 340", "90000000 90000000 340", 3, "beyond the limit"),
    ("real symmetric", "complex symmetric", 1, "not supported"),
    ("real symmetric", "pattern symmetric", 1, "not supported"),
    ("real symmetric", "real skew-symmetric", 1, "not supported"),
    ("real symmetric", "real hermitian", 1, "not supported"),
    ("%%MatrixMarket matrix", "%%MatrixMarket tensor", 1, "banner"),
])
def test_garbage_matrix_market_file_is_refused(model_dir, old, new, line, words):
    replace(model_dir, "K.mtx", old, new)
    refused(model_dir, "K.mtx", line=line, words=words)


@pytest.mark.parametrize("tail", [b"\x97", b"\x00", b"e", b" x", b"\x15"])
def test_inputs_that_crash_scipys_reader_are_refused(model_dir, tail):
    """scipy's Matrix Market reader dies of a segmentation fault on a number followed by such
    bytes at the end of the file; vbgen's own reader reports the line."""
    put(model_dir, "K.mtx", (model_dir / "K.mtx").read_bytes().rstrip(b"\n") + tail)
    refused(model_dir, "K.mtx")


def test_truncated_matrix_file_is_refused(model_dir):
    put(model_dir, "K.mtx", (model_dir / "K.mtx").read_bytes()[:-300])
    refused(model_dir, "K.mtx", line=3, words="declares 340 entries")


def test_a_dense_array_header_allocates_nothing(model_dir):
    """A size line of 10⁵ × 10⁵ in a three-line file is refused before any dense allocation."""
    put(model_dir, "M.mtx", "%%MatrixMarket matrix array real general\n100000 100000\n1.0\n")
    refused(model_dir, "M.mtx", line=2, words="declares 10000000000 entries")


def test_array_format_is_read_like_coordinate_format(model_dir):
    M = read(model_dir, "M.mtx").toarray()
    scipy.io.mmwrite(model_dir / "M.mtx", M, symmetry="symmetric", precision=17)
    assert "array" in (model_dir / "M.mtx").read_text().splitlines()[0]
    np.testing.assert_array_equal(load_bridge(model_dir / "bridge.yaml").M.toarray(), M)


@pytest.mark.parametrize("old,new,words", [
    ("index,node,direction", "idx,node,dir", "header"),
    ("1,0,rz", "1,0,rw", "unknown direction"),
    ("1,0,rz", "1,nope,rz", "not in nodes.csv"),
    ("1,0,rz", "x,0,rz", "bad row"),
    ("1,0,rz", "1,0", "bad row"),
    ("1,0,rz", "1.0,0,rz", "bad row"),
    ("1,0,rz", "1,0,ry", "listed twice"),                    # (node, direction) twice
    ("1,0,rz", "0,0,rz", "listed twice"),                    # index twice
    ("1,0,rz", "119,0,rz", "outside 0..118"),
    ("1,0,rz", "-1,0,rz", "outside 0..118"),
    ("1,0,rz", '1,"0,rz', "bad row"),                         # an unclosed quote eats the rest
])
def test_bad_dof_map_row_is_refused_with_its_line(model_dir, old, new, words):
    replace(model_dir, "dofs.csv", old, new)
    err = refused(model_dir, "dofs.csv", words=words)
    assert err.problems[0].line in (1, 3)


@pytest.mark.parametrize("k,row,words", [
    (1, "name,x,y,z", "header"),
    (5, "3,four,0,0", "bad node row"),
    (5, "3", "bad node row"),
    (5, ",4.5,0,0", "bad node row"),
    (5, "2,4.5,0,0", "repeated"),
    (5, '3,"4.5,0,0', "bad node row"),                        # an unclosed quote eats the rest
])
def test_bad_node_row_is_refused_with_its_line(model_dir, k, row, words):
    set_line(model_dir, "nodes.csv", k, row)
    refused(model_dir, "nodes.csv", line=k, words=words)


def test_many_bad_rows_are_reported_up_to_a_cap(model_dir):
    lines = (model_dir / "dofs.csv").read_text().splitlines()
    put(model_dir, "dofs.csv", "\n".join([lines[0]] + [ln.replace(",", ";") for ln in lines[1:]]) + "\n")
    err = refused(model_dir, "dofs.csv", line=2)
    assert len(err.problems) == 21 and "more problem(s) in this file" in err.problems[-1].message


@pytest.mark.parametrize("case", ["K-smaller", "M-smaller", "K-not-square", "dofs-short", "dofs-long",
                                  "T-wrong-shape", "T-transposed"])
def test_wrong_shapes_are_refused(model_dir, case):
    if case in ("K-smaller", "M-smaller"):
        name = case[0] + ".mtx"
        write(model_dir, name, read(model_dir, name)[:118, :118], "symmetric")
        refused(model_dir, "K.mtx", words="M is")
    elif case == "K-not-square":
        write(model_dir, "K.mtx", read(model_dir, "K.mtx")[:, :118])
        refused(model_dir, "K.mtx", words="119×118")
    elif case == "dofs-short":
        put(model_dir, "dofs.csv", "\n".join((model_dir / "dofs.csv").read_text().splitlines()[:-2]) + "\n")
        refused(model_dir, "dofs.csv", words="2 matrix rows have no row")
    elif case == "dofs-long":
        put(model_dir, "dofs.csv", (model_dir / "dofs.csv").read_text() + "119,20,rz\n")
        refused(model_dir, "dofs.csv", words="outside 0..118")
    else:
        shape = "5 5" if case == "T-wrong-shape" else "119 126"
        add_transform(model_dir, f"%%MatrixMarket matrix coordinate real general\n{shape} 0\n")
        refused(model_dir, "T.mtx", words="expected 126×119")


def test_a_transform_that_contradicts_the_dof_map_is_refused(model_dir):
    add_transform(model_dir, "%%MatrixMarket matrix coordinate real general\n126 119 1\n1 1 1.0\n")
    refused(model_dir, "T.mtx", words="unit row of free DOF 0")


@pytest.mark.parametrize("spoil", ["asymmetric", "indefinite", "nan", "garbage", "latin-1"])
def test_cli_exits_2_without_traceback_and_writes_nothing(model_dir, tmp_path, capsys, spoil):
    K = read(model_dir, "K.mtx")
    if spoil == "asymmetric":
        K[5, 4] += 1e3 * abs(K[5, 4]) + 1e9
        write(model_dir, "K.mtx", K)
    elif spoil == "indefinite":
        write(model_dir, "K.mtx", K - 1e10 * sp.identity(K.shape[0]), "symmetric")
    elif spoil == "nan":
        replace(model_dir, "K.mtx", "\n1 1 ", "\n1 1 nan %")
    elif spoil == "garbage":
        put(model_dir, "K.mtx", (model_dir / "K.mtx").read_bytes()[:-1] + b"\x97")
    else:
        put(model_dir, "dofs.csv", (model_dir / "dofs.csv").read_bytes() + b"\xff\xfe\n")
    out = tmp_path / "out"
    assert main(["modes", str(model_dir / "bridge.yaml"), "-n", "3", "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and ("K.mtx" in err or "dofs.csv" in err) and "Fix:" in err
    assert not out.exists()
