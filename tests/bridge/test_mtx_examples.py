"""Matrix Market round trip and the shipped examples."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from vbgen.bridge import export_matrix_market, load_bridge
from vbgen.cli import main

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_round_trip_gives_the_same_frequencies(tmp_path):
    """Export the cable-stayed example (rigid links, cables) and read it back."""
    m = load_bridge(EXAMPLES / "cable_stayed_small" / "bridge.yaml")
    f0 = m.modal(12)
    export_matrix_market(m, tmp_path)
    assert (tmp_path / "T.mtx").exists()           # rigid links: slave motion kept
    m2 = load_bridge(tmp_path / "bridge.yaml")
    assert m2.ndof == m.ndof and len(m2.elements) == 0
    f2 = m2.modal(12)
    np.testing.assert_allclose(f2.frequencies, f0.frequencies, rtol=1e-10)
    assert f2.types == f0.types
    np.testing.assert_allclose(m2.rayleigh_coefficients, m.rayleigh_coefficients, rtol=1e-15)
    # slave nodes move as in the element model
    i = m.node_index("D90L")
    np.testing.assert_allclose(m2.T.toarray()[6 * i:6 * i + 6], m.T.toarray()[6 * i:6 * i + 6], rtol=1e-15)


def test_import_without_transform_and_dof_map_errors(tmp_path):
    m = load_bridge(EXAMPLES / "ss_beam_3d" / "bridge.yaml")
    export_matrix_market(m, tmp_path)
    assert not (tmp_path / "T.mtx").exists()
    m2 = load_bridge(tmp_path / "bridge.yaml")
    np.testing.assert_allclose(m2.modal(5).frequencies, m.modal(5).frequencies, rtol=1e-10)
    # a DOF map row naming an unknown node is reported with the CSV's file and line
    text = (tmp_path / "dofs.csv").read_text().splitlines()
    text[3] = "2,nope,ux"
    (tmp_path / "dofs.csv").write_text("\n".join(text) + "\n")
    from vbgen.errors import InputError
    with pytest.raises(InputError) as exc:
        load_bridge(tmp_path / "bridge.yaml")
    p = exc.value.problems[0]
    assert p.file.endswith("dofs.csv") and p.line == 4 and "nope" in p.message


def test_missing_matrix_file_is_named(tmp_path, capsys):
    (tmp_path / "b.yaml").write_text("type: matrix_market\nmass: M.mtx\nstiffness: K.mtx\ndof_map: d.csv\nnodes: n.csv\n")
    assert main(["modes", str(tmp_path / "b.yaml")]) == 2
    err = capsys.readouterr().err
    assert "b.yaml:2: [mass] file 'M.mtx' not found" in err


@pytest.mark.parametrize("name", ["ss_beam_2d", "ss_beam_3d", "cable_stayed_small"])
def test_examples_run_through_the_cli(name, capsys):
    assert main(["modes", str(EXAMPLES / name / "bridge.yaml"), "-n", "5"]) == 0
    out = capsys.readouterr().out
    assert "mode" in out and "vertical" in out


def test_ss_beam_example_matches_closed_form():
    m = load_bridge(EXAMPLES / "ss_beam_2d" / "bridge.yaml")
    f1 = m.modal(1).frequencies[0]
    ref = (np.pi / 30.0) ** 2 * np.sqrt(3.5e10 * 1.6 / 9600.0) / (2 * np.pi)
    assert abs(f1 / ref - 1) < 1e-3


def test_cable_stayed_example_is_sane():
    """Self-weight deflection of the deck is small against the span (the stays carry it), and
    the stays are in the designed state: σ = 500 MPa, Ernst factor close to 1 (short stays)."""
    m = load_bridge(EXAMPLES / "cable_stayed_small" / "bridge.yaml")
    u = m.to_full(m.static(m.gravity_load()))
    deck = [m.node_index(i) for i in range(1, 50)]
    w = u[6 * np.array(deck) + 2]
    assert np.abs(w).max() < 120.0 / 250
    cab = m.elements.of_kind("cable")
    assert len(cab) == 16
    sigma = m.elements.props["tension"][cab] / m.elements.props["A"][cab]
    assert np.all(np.abs(sigma / 5e8 - 1) < 0.02)       # areas rounded to 1 cm²
    ratio = m.elements.props["E_eff"][cab] / m.elements.props["E"][cab]
    assert np.all((ratio > 0.99) & (ratio < 1.0))


def test_the_complete_example_of_the_format_page_loads(tmp_path):
    """docs/bridge-format.md's complete example is a valid bridge (the page and code agree)."""
    page = (EXAMPLES.parent / "docs" / "bridge-format.md").read_text(encoding="utf-8")
    block = page.split("## Complete example", 1)[1].split("```yaml", 1)[1].split("```", 1)[0]
    (tmp_path / "demo.yaml").write_text(block, encoding="utf-8")
    m = load_bridge(tmp_path / "demo.yaml")
    res = m.modal(4)
    assert np.all(res.frequencies > 0)
    assert set(m.elements.kind) == {"beam", "spring", "cable"}
    assert m.elements.timoshenko[list(m.elements.ids).index("pier.1")]


def test_cli_export_writes_a_readable_model(tmp_path, capsys):
    out = tmp_path / "exp"
    assert main(["modes", str(EXAMPLES / "ss_beam_2d" / "bridge.yaml"), "-n", "3", "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "first vertical mode 1" in text and "exported" in text
    assert main(["modes", str(out / "bridge.yaml"), "-n", "3"]) == 0
    again = capsys.readouterr().out
    rows = lambda t: [line.split()[1] for line in t.splitlines() if line.strip()[:1].isdigit()]  # noqa: E731
    assert rows(text) == rows(again)
