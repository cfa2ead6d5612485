"""`vbgen influence`: static influence lines against the closed forms of a simply supported beam,
the files it writes, and bad input refused (exit 2, the argument and the fix named, nothing
written).

The bridge is examples/ss_beam_2d: a 30 m simply supported Euler–Bernoulli beam, elements
girder.1 … girder.20, nodes 0 … 20 at x = 0 … 30 m, supports at nodes 0 and 20, EI = 3.5e10 ·
1.6 N·m²; lane1 runs along it with 50 m of approach (s = x + 50 m on the deck).
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from vbgen.cli import main

ROOT = Path(__file__).resolve().parents[2]
BRIDGE = ROOT / "examples" / "ss_beam_2d" / "bridge.yaml"
L = 30.0
EI = 3.5e10 * 1.6
APPROACH = 50.0

#: The outputs of the end-to-end run: the midspan moment and shear (a station at a node, by
#: girder line + x), a station inside an element (girder.4 at 0.33: x = 4.5 + 0.495 m, between two grid points), the left
#: reaction and the midspan deflection.
OUTPUTS = ["M_mid=section:girder+15:My,Vz", "Q4=section:girder.4@0.33:My,Vz", "reaction:0:Fz",
           "node:10:uz"]
A4 = 4.5 + 0.33 * 1.5


def moment(x, a):
    """Moment at x = a of a simply supported beam under a unit load at x (sagging +)."""
    return np.where(x <= a, x * (L - a) / L, a * (L - x) / L)


def shear(x, a):
    """Shear at a: −x/L for a load before the station, 1 − x/L beyond it (a load exactly at
    the station counts as beyond it, docs/conventions.md)."""
    return np.where(x < a, -x / L, 1.0 - x / L)


def deflection(x):
    """Midspan deflection (uz, up +) under a unit downward load at x."""
    xx = np.minimum(x, L - x)
    return -xx * (3 * L**2 - 4 * xx**2) / (48 * EI)


def stray(folder: Path) -> list[str]:
    return [p.name for p in folder.iterdir() if ".vbgen-" in p.name]


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """One run of the command; (folder, columns by name, summary, stdout)."""
    out = tmp_path_factory.mktemp("influence") / "out"
    argv = ["influence", str(BRIDGE), "--lane", "lane1", "-o", str(out)]
    for spec in OUTPUTS:
        argv += ["--output", spec]
    assert main(argv) == 0
    with open(out / "influence.csv", newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    header, data = rows[0], np.array(rows[1:], float)
    cols = {name: data[:, k] for k, name in enumerate(header)}
    summary = json.loads((out / "influence.json").read_text(encoding="utf-8"))
    return out, header, cols, summary


def test_the_folder_holds_csv_plot_and_summary(run):
    out, header, _, summary = run
    assert sorted(p.name for p in out.iterdir()) == [".vbgen-output.json", "influence.csv",
                                                     "influence.json", "influence.png"]
    assert (out / "influence.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert header == ["s_m", "x_m", "M_mid.My (m)", "M_mid.Vz (1)", "Q4.My (m)", "Q4.Vz (1)",
                      "reaction_0.Fz (1)", "node_10.uz (m/N)"]
    assert summary["lane"] == "lane1" and summary["offset_m"] == 0.0
    assert summary["bridge_start_s_m"] == APPROACH and summary["bridge_end_s_m"] == APPROACH + L


def test_positions_are_the_deck_with_every_node_and_20_points_per_element(run):
    _, _, cols, _ = run
    s, x = cols["s_m"], cols["x_m"]
    assert np.all(np.diff(s) > 0)
    assert s[0] == APPROACH and s[-1] == APPROACH + L
    np.testing.assert_allclose(s - APPROACH, x, atol=1e-12)
    assert all(np.min(np.abs(x - 1.5 * k)) < 1e-12 for k in range(21))     # every node
    # 20 per element, the nodes, the station inside girder.4 and the points just before the
    # two stations (a shear line jumps there)
    assert len(x) == 20 * 20 + 1 + 1 + 2
    assert np.min(np.abs(x - A4)) < 1e-12


def test_moment_lines_equal_the_closed_form_at_every_point(run):
    _, _, cols, summary = run
    x = cols["x_m"]
    for name, a in (("M_mid", 15.0), ("Q4", A4)):
        err = np.max(np.abs(cols[f"{name}.My (m)"] - moment(x, a)))
        assert err < 1e-9, (name, err)
        q = summary["quantities"][f"{name}.My"]
        assert q["unit"] == "m" and q["area_unit"] == "m²"
        assert q["max"]["value"] == pytest.approx(a * (L - a) / L, abs=1e-9)
        assert q["max"]["x_m"] == pytest.approx(a, abs=1e-12)
        # the whole line is ≥ 0: its area is the midspan moment under 1 N/m, a(L − a)/2
        assert q["area_positive"] == pytest.approx(a * (L - a) / 2, rel=1e-9)
        assert q["area_negative"] == 0.0


def test_shear_lines_jump_by_one_at_their_station(run):
    _, _, cols, summary = run
    x = cols["x_m"]
    for name, a in (("M_mid", 15.0), ("Q4", A4)):
        err = np.max(np.abs(cols[f"{name}.Vz (1)"] - shear(x, a)))
        assert err < 1e-9, (name, err)
        q = summary["quantities"][f"{name}.Vz"]
        assert q["max"]["value"] == pytest.approx(1 - a / L, abs=1e-9)
        assert q["min"]["value"] == pytest.approx(-a / L, abs=1e-7)   # a hair before a
        assert q["area_positive"] == pytest.approx((L - a) ** 2 / (2 * L), rel=1e-7)
        assert q["area_negative"] == pytest.approx(-a**2 / (2 * L), rel=1e-7)


def test_left_reaction_is_one_minus_a_over_l(run):
    _, _, cols, summary = run
    x = cols["x_m"]
    assert np.max(np.abs(cols["reaction_0.Fz (1)"] - (1 - x / L))) < 1e-9
    q = summary["quantities"]["reaction_0.Fz"]
    assert q["max"] == {"value": pytest.approx(1.0, abs=1e-12), "s_m": APPROACH, "x_m": 0.0}
    assert q["area_positive"] == pytest.approx(L / 2, rel=1e-9)


def test_midspan_deflection_is_the_classical_line(run):
    _, _, cols, summary = run
    eta = cols["node_10.uz (m/N)"]
    ref = deflection(cols["x_m"])
    assert np.max(np.abs(eta - ref)) < 1e-9 * np.max(np.abs(ref))
    q = summary["quantities"]["node_10.uz"]
    assert q["unit"] == "m/N" and q["min"]["x_m"] == pytest.approx(15.0)
    # trapezoidal area of a cubic line on 20 points per element: 5L⁴/(384EI) to ~1e-5
    assert q["area_negative"] == pytest.approx(-5 * L**4 / (384 * EI), rel=2e-5)


def test_python_api_outputs_file_and_step(tmp_path):
    """influence_lines from Python: text forms and an outputs mapping, a uniform step; the
    deflection under a lane position is the node's line (node 10 is at s = 65 m)."""
    from vbgen.study.influence import influence_lines

    outputs = ["node:10:uz", {"bridge": [{"name": "under", "lane": "lane1", "s": 65.0}],
                              "sections": [{"name": "M", "line": "girder", "x": 15.0,
                                            "components": ["My"]}]}]
    lines = influence_lines(BRIDGE, "lane1", outputs, step=0.4)
    s, table, quantities = lines
    assert [q.name for q in quantities] == ["M.My", "under.w", "node_10.uz"]
    x = s - APPROACH
    assert np.all(np.diff(x) > 0) and x[0] == 0.0 and x[-1] == L
    assert all(np.min(np.abs(x - v)) < 1e-12 for v in list(np.arange(76) * 0.4) + [1.5, 28.5])
    np.testing.assert_allclose(table[:, 1], table[:, 2], rtol=0, atol=1e-22)
    assert np.max(np.abs(lines.column("M.My") - moment(x, 15.0))) < 1e-9
    # the same from a YAML file; a run-only entry is skipped with a warning
    path = tmp_path / "outputs.yaml"
    path.write_text("outputs:\n  reactions:\n    - {name: right, node: 20, components: [Fz]}\n"
                    "  envelopes:\n    - {name: deck, line: girder}\n")
    with pytest.warns(UserWarning, match="envelopes"):
        lines = influence_lines(BRIDGE, "lane1", outputs_file=path, points_per_element=4)
    assert [q.name for q in lines.quantities] == ["right.Fz"]
    assert np.max(np.abs(lines.table[:, 0] - lines.x / L)) < 1e-9


def test_an_earlier_output_is_replaced_only_with_overwrite(run, capsys):
    out = run[0]
    before = (out / "influence.csv").read_bytes()
    argv = ["influence", str(BRIDGE), "--lane", "lane1", "--output", "reaction:20", "-o", str(out)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "[-o]" in err and "--overwrite" in err and "vbgen influence output" in err
    assert (out / "influence.csv").read_bytes() == before


def test_a_foreign_folder_is_refused_before_anything_is_computed(tmp_path, monkeypatch, capsys):
    import vbgen.study.influence as module

    def never(*args, **kwargs):
        raise AssertionError("computed before the output folder was checked")

    monkeypatch.setattr(module, "influence_lines", never)
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("mine\n")
    argv = ["influence", str(BRIDGE), "--lane", "lane1", "--output", "reaction:0",
            "-o", str(tmp_path / "mine")]
    assert main(argv) == 2
    assert "[-o]" in capsys.readouterr().err
    assert sorted(p.name for p in (tmp_path / "mine").iterdir()) == ["notes.txt"]


# -- bad input ------------------------------------------------------------------------------------

BAD = {
    "unknown lane": (["--lane", "lane2", "--output", "reaction:0"],
                     ["[--lane]", "'lane2'", "nearest: 'lane1'"]),
    "unknown element": (["--output", "section:girder.21@0.5"],
                        ["[--output section:girder.21@0.5]", "no element 'girder.21'",
                         "nearest: 'girder."]),
    "station outside the element": (["--output", "section:girder.10@1.5"],
                                    ["[--output section:girder.10@1.5]", "at = 1.5",
                                     "0 ≤ at ≤ 1"]),
    "station outside the line": (["--output", "section:girder+31"],
                                 ["x = 31 m is outside girder line 'girder'", "0 ≤ x ≤ 30"]),
    "component a 2D beam lacks": (["--output", "section:girder.10@0.5:Vy"],
                               ["[--output section:girder.10@0.5:Vy]", "no component 'Vy'",
                                "N, Vz, My"]),
    "DOF a 2D model lacks": (["--output", "node:10:rx"], ["no DOF 'rx'", "ux, uz, ry"]),
    "unknown kind": (["--output", "sectoin:girder.10@0.5"],
                     ["unknown output kind 'sectoin'", "did you mean 'section'?"]),
    "no kind": (["--output", "girder.10@0.5"], ["is not an output", "section:ELEMENT@AT"]),
    "no station": (["--output", "section:girder.10"], ["no section station", "ELEMENT@AT"]),
    "station not a number": (["--output", "section:girder.10@mid"],
                             ["the station AT 'mid' is not a number"]),
    "too many colons": (["--output", "section:girder.10@0.5:My:Vz"], ["too many ':'"]),
    "empty components": (["--output", "reaction:0:"], ["nothing after the last ':'"]),
    "bad name": (["--output", "a.b=reaction:0"], ["the name 'a.b'"]),
    "no support": (["--output", "reaction:7"], ["node '7' has no support"]),
    "beam as a member": (["--output", "member:girder.3"],
                         ["is a beam", "--output section:girder.3@0.5"]),
    "offset off the deck": (["--output", "reaction:0", "--offset", "9"], ["[--offset]", "off the deck"]),
    "step not positive": (["--output", "reaction:0", "--step", "-1"], ["[--step]", "> 0"]),
    "nothing asked": ([], ["no output asked for"]),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_is_refused_and_nothing_is_written(case, tmp_path, capsys):
    extra, expected = BAD[case]
    if "--lane" not in extra:
        extra = ["--lane", "lane1"] + extra
    out = tmp_path / "out"
    assert main(["influence", str(BRIDGE), *extra, "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and "Fix:" in err and "nothing was written" in err
    for text in expected:
        assert text in err, (text, err)
    assert not out.exists() and stray(tmp_path) == []


def test_every_problem_of_a_run_is_reported_together(tmp_path, capsys):
    path = tmp_path / "outputs.yaml"
    path.write_text("outputs:\n  sections:\n    - {name: M, element: girder.10, at: 2}\n"
                    "  reactons:\n    - {node: 0}\n")
    argv = ["influence", str(BRIDGE), "--lane", "lan1", "--outputs", str(path),
            "--output", "node:99", "-o", str(tmp_path / "out")]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert "4 problems found" in err
    assert f"{path}:3" in err and f"{path}:4" in err and "did you mean 'reactions'?" in err
    assert "[--lane]" in err and "[--output node:99]" in err
    assert not (tmp_path / "out").exists()
