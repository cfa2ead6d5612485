"""Rayleigh damping that cannot be met is an InputError at the damping block: a mode number
outside the modes the model has, two modes of one frequency, ratios that give negative damping."""

from __future__ import annotations

from pathlib import Path

import pytest

from vbgen.bridge import export_matrix_market, load_bridge
from vbgen.cli import main
from vbgen.errors import InputError

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
SS3 = (EXAMPLES / "ss_beam_3d" / "bridge.yaml").read_text()
DAMPING = "damping: {frequencies: [4.0, 40.0], ratios: [0.02, 0.02]}"
LINE = SS3.splitlines().index(DAMPING) + 1           # the damping block's line (119 free DOFs)


def with_damping(tmp_path: Path, block: str, text: str = SS3, name: str = "b.yaml") -> Path:
    assert DAMPING in text
    path = tmp_path / name
    path.write_text(text.replace(DAMPING, block), encoding="utf-8")
    return path


def refused(path: Path, key: str = "damping.modes", words: str = "") -> InputError:
    with pytest.raises(InputError) as exc:
        load_bridge(path)
    p = exc.value.problems[0]
    assert p.file == str(path) and p.line == LINE and p.key == key, str(p)
    assert words in p.message and p.fix, str(p)
    return exc.value


@pytest.mark.parametrize("modes", ["[1, 500]", "[1, 120]", "[500, 1]", "[119, 1000000000000]", "[2, 1001]"])
def test_mode_beyond_the_model_is_refused_with_the_number_of_modes(tmp_path, modes):
    err = refused(with_damping(tmp_path, f"damping: {{modes: {modes}, ratio: 0.02}}"))
    assert "119 free DOFs" in err.problems[0].message and "1..119" in err.problems[0].message


@pytest.mark.parametrize("modes", ["[1, 2.5]", "[0, 3]", "[1, true]", "['1', 2]", "[1, 1]", "[1]", "5",
                                   "[1.0, 2]", "[-1, 2]"])
def test_mode_that_is_no_whole_mode_number_is_refused(tmp_path, modes):
    refused(with_damping(tmp_path, f"damping: {{modes: {modes}, ratio: 0.02}}"))


def test_all_modes_of_the_model_can_be_used(tmp_path):
    m = load_bridge(with_damping(tmp_path, "damping: {modes: [1, 119], ratio: 0.02}"))
    a, b = m.rayleigh_coefficients
    assert a > 0 and b > 0


@pytest.mark.parametrize("modes", ["[1, 500]", "[1, 120]", "[0, 2]"])
def test_imported_model_refuses_the_same_way(tmp_path, modes):
    export_matrix_market(load_bridge(EXAMPLES / "ss_beam_3d" / "bridge.yaml"), tmp_path / "x")
    path = tmp_path / "x" / "bridge.yaml"
    text = path.read_text()
    lines = text.splitlines()
    k = next(i for i, ln in enumerate(lines) if ln.startswith("damping:"))
    lines[k:] = [f"damping: {{modes: {modes}, ratio: 0.02}}"]
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError) as exc:
        load_bridge(path)
    p = exc.value.problems[0]
    assert p.file == str(path) and p.line == k + 1 and p.key == "damping.modes", str(p)


def test_massless_modes_are_not_counted(tmp_path):
    """Lumped-mass beams: the rotations about y', z' carry no mass and have no finite mode."""
    text = SS3.replace("mass_matrix: consistent", "mass_matrix: lumped")
    m = load_bridge(with_damping(tmp_path, "damping: {modes: [1, 2], ratio: 0.02}", text, "ok.yaml"))
    n = m.n_mass_modes()
    assert n < m.ndof
    refused(with_damping(tmp_path, f"damping: {{modes: [1, {n + 1}], ratio: 0.02}}", text),
            words=f"{n} modes with mass")
    load_bridge(with_damping(tmp_path, f"damping: {{modes: [1, {n}], ratio: 0.02}}", text, "top.yaml"))


def test_two_modes_of_one_frequency_are_refused(tmp_path):
    """A square tower bends alike in x and y: modes 1 and 2 have one frequency."""
    tower = """\
materials:
  steel: {E: 2.0e11, nu: 0.3, density: 7850.0}
sections:
  sq: {material: steel, A: 0.04, Iy: 1.0e-4, Iz: 1.0e-4, J: 1.6e-4}
nodes:
  - {id_range: [0, 10], from: [0.0, 0.0, 0.0], to: [0.0, 0.0, 20.0]}
elements:
  - {id: t, type: beam, chain: [0, 10], section: sq, orientation: [1.0, 0.0, 0.0]}
supports:
  - {node: 0, fix: [ux, uy, uz, rx, ry, rz]}
damping: {modes: [1, 2], ratio: 0.02}
"""
    path = tmp_path / "tower.yaml"
    path.write_text(tower)
    with pytest.raises(InputError) as exc:
        load_bridge(path)
    p = exc.value.problems[0]
    assert p.file == str(path) and p.line == 11 and "equal" in p.message, str(p)


@pytest.mark.parametrize("block", ["damping: {frequencies: [1.0, 2.0], ratios: [0.05, 0.001]}",
                                   "damping: {frequencies: [1.0, 2.0], ratios: [0.001, 0.05]}",
                                   "damping: {modes: [1, 5], ratios: [0.0, 0.05]}"])
def test_ratios_that_give_negative_damping_are_refused(tmp_path, block):
    refused(with_damping(tmp_path, block), key="damping", words="α < 0 or β < 0")


@pytest.mark.parametrize("kwargs", [
    {"modes": (1, 500), "ratios": (0.02, 0.02)}, {"modes": (1.5, 2), "ratios": (0.02, 0.02)},
    {"modes": (True, 2), "ratios": (0.02, 0.02)}, {"modes": (1,), "ratios": (0.02, 0.02)},
    {"modes": (0, 1), "ratios": (0.02, 0.02)}, {"frequencies": (1.0, 1.0), "ratios": (0.02, 0.02)},
    {"frequencies": (float("nan"), 2.0), "ratios": (0.02, 0.02)},
    {"frequencies": (1.0, 2.0), "ratios": (0.02, 1.5)}, {"alpha": -1.0}, {"beta": float("inf")},
])
def test_rayleigh_from_python_refuses_the_same(kwargs):
    m = load_bridge(EXAMPLES / "ss_beam_3d" / "bridge.yaml")
    before = m.rayleigh_coefficients
    with pytest.raises(InputError) as exc:
        m.rayleigh(**kwargs)
    assert exc.value.problems[0].file == m.file and exc.value.problems[0].fix
    assert m.rayleigh_coefficients == before          # nothing changed


def test_cli_exits_2_naming_the_damping_block(tmp_path, capsys):
    path = with_damping(tmp_path, "damping: {modes: [1, 500], ratio: 0.02}")
    out = tmp_path / "out"
    assert main(["modes", str(path), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"b.yaml:{LINE}: [damping.modes]" in err and "119 free DOFs" in err and "Traceback" not in err
    assert not out.exists()


def test_block_style_damping_names_the_block_line(tmp_path):
    path = with_damping(tmp_path, "damping:\n  modes: [1, 500]\n  ratio: 0.02")
    refused(path)
