"""The Matrix Market export's bridge.yaml is written by a YAML dumper: a crafted model name (or
source file name, or node id) reads back exactly and changes nothing else of the model."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from vbgen.bridge import export_matrix_market, load_bridge
from vbgen.cli import main
from vbgen.errors import InputError
from vbgen.yamlio import load_yaml

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"

HOSTILE_NAMES = [
    "x\ndamping: {alpha: 1.0e6, beta: 0.0}",       # a new line and a key
    "x\r\ndamping: {alpha: 5.0, beta: 0.0}",
    "x\n  alpha: 3.0",
    "a\n---\nb",                                    # a second document
    "x\n...\n",
    "a: b", "- x", "[1, 2]", "{a: 1}", "? x", "&anchor", "*alias", "!!python/object:os.system",
    "%TAG ! x", "@x", "`x", "#x", "x #y", "'q", '"dq', "\\n",
    "null", "~", "true", "no", "on", "123", "1e3", "0x1F", ".inf", "-.nan", "2001-12-14", "<<", "",
    " lead", "trail ", "\t", "é ü 中文", "\U0001F600", "\u2028x", "a\u2029b", "\x85x", "\x07bell",
    "\x1b[31m", "x\x00y", "\ufeffbom", "\ud800", "x" * 20000,
]


@pytest.fixture(scope="module")
def model():
    return load_bridge(EXAMPLES / "ss_beam_2d" / "bridge.yaml")


def _exported_yaml_keys(d: Path) -> dict:
    return load_yaml(d / "bridge.yaml").plain()


@pytest.mark.parametrize("name", HOSTILE_NAMES, ids=range(len(HOSTILE_NAMES)))
def test_hostile_name_round_trips_and_changes_nothing_else(model, tmp_path, name):
    old_name = model.name
    model.name = name
    try:
        export_matrix_market(model, tmp_path)
    finally:
        model.name = old_name
    doc = _exported_yaml_keys(tmp_path)
    assert doc["name"] == name + "-export"
    assert set(doc) == {"type", "name", "mass", "stiffness", "dof_map", "nodes", "deck_nodes", "damping"}
    assert doc["damping"] == {"alpha": model.rayleigh_coefficients[0], "beta": model.rayleigh_coefficients[1]}
    m2 = load_bridge(tmp_path / "bridge.yaml")
    assert m2.name == name + "-export"
    assert m2.rayleigh_coefficients == model.rayleigh_coefficients
    assert m2.ndof == model.ndof and m2.n_nodes == model.n_nodes


@pytest.mark.parametrize("source", ["evil\ndamping: {alpha: 7.0, beta: 0.0}\n.yaml", "a\rb.yaml", "x\u2028y.yaml"])
def test_hostile_source_file_name_stays_in_the_comment(model, tmp_path, source):
    old_file = model.file
    model.file = str(Path(old_file).parent / source)
    try:
        export_matrix_market(model, tmp_path)
    finally:
        model.file = old_file
    text = (tmp_path / "bridge.yaml").read_text(encoding="utf-8")
    assert text.startswith("# exported by vbgen from ") and text.splitlines()[1] == "type: matrix_market"
    assert load_bridge(tmp_path / "bridge.yaml").rayleigh_coefficients == model.rayleigh_coefficients


@pytest.mark.parametrize("yaml_name", ['"x\\ndamping: {alpha: 1.0e6, beta: 0.0}"', "'a: b'", "'123'", "null-ish"])
def test_cli_export_of_a_hostile_name_round_trips(tmp_path, capsys, yaml_name):
    """The name as a user writes it in the bridge file, through ``vbgen modes -o``."""
    text = (EXAMPLES / "ss_beam_2d" / "bridge.yaml").read_text()
    text = text.replace("name: ss_beam_2d", f"name: {yaml_name}", 1)
    assert f"name: {yaml_name}" in text
    (tmp_path / "b.yaml").write_text(text)
    src = load_bridge(tmp_path / "b.yaml")
    assert main(["modes", str(tmp_path / "b.yaml"), "-n", "2", "-o", str(tmp_path / "out")]) == 0
    m2 = load_bridge(tmp_path / "out" / "bridge.yaml")
    assert m2.name == src.name + "-export"
    assert m2.rayleigh_coefficients == src.rayleigh_coefficients


@pytest.mark.parametrize("nid", ["a,b", 'q"uote', "x;y", "semi,colon,s", "é"])
def test_node_ids_with_csv_characters_round_trip(tmp_path, nid):
    m = _model_with_node_id(tmp_path, nid)
    export_matrix_market(m, tmp_path / "out")
    m2 = load_bridge(tmp_path / "out" / "bridge.yaml")
    assert nid in m2.nodes.ids
    np.testing.assert_allclose(m2.modal(2).frequencies, m.modal(2).frequencies, rtol=1e-10)


@pytest.mark.parametrize("nid", [" lead", "trail ", "two\nlines", "#hash", "x\u2028y"])
def test_node_ids_the_files_cannot_carry_are_refused_and_nothing_is_written(tmp_path, nid):
    m = _model_with_node_id(tmp_path, nid)
    with pytest.raises(InputError) as exc:
        export_matrix_market(m, tmp_path / "out")
    p = exc.value.problems[0]
    assert p.file == m.file and "cannot be exported" in p.message and p.fix
    assert not (tmp_path / "out").exists()


def _model_with_node_id(tmp_path: Path, nid: str):
    """A two-element beam whose middle node has the id ``nid``."""
    import json
    q = json.dumps(nid)                      # a JSON string is a YAML double-quoted string
    (tmp_path / "b.yaml").write_text(f"""\
materials:
  steel: {{E: 2.0e11, nu: 0.3, density: 7850.0}}
sections:
  s: {{material: steel, A: 0.02, Iy: 3.0e-4, Iz: 5.0e-4, J: 2.0e-4}}
nodes:
  - [1, 0.0, 0.0, 0.0]
  - [{q}, 5.0, 0.0, 0.0]
  - [3, 10.0, 0.0, 0.0]
elements:
  - {{id: a, nodes: [1, {q}], section: s}}
  - {{id: b, nodes: [{q}, 3], section: s}}
supports:
  - {{node: 1, fix: [ux, uy, uz, rx]}}
  - {{node: 3, fix: [uy, uz]}}
""", encoding="utf-8")
    return load_bridge(tmp_path / "b.yaml")
