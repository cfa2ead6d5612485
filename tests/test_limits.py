"""Size bombs from tiny inputs are refused at once, before anything of their size is made, with
the file, the key and the way to lift the limit; ``--lift-limits`` lifts them on purpose.

Reference: the sizes are worked out by hand from the inputs (a product of axis lengths, points
× oversample); the memory a refused input would have needed is far beyond this machine, so a
refusal that came late would show as a hang or a MemoryError, not as exit 2.
"""

import tracemalloc
from pathlib import Path

import pytest

from vbgen import limits
from vbgen.cli import main
from vbgen.errors import InputError

ROOT = Path(__file__).resolve().parents[1]
BASE = ROOT / "examples" / "sprung_mass_beam" / "scenario.yaml"


def run_cli(argv, capsys):
    """(exit status, stderr, peak Python memory in bytes) of ``vbgen ARGV``."""
    tracemalloc.start()
    try:
        code = main(argv)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    return code, capsys.readouterr().err, peak


@pytest.mark.parametrize("axes, n", [
    ("  end.tail: {start: 0.1, count: 1000000000}\n", 1e9),
    ("  end.tail: {start: 0.1, stop: 1.0, num: 2000000}\n", 2e6),
    ("  end.tail: {start: 0.1, stop: 1.0, num: 1000}\n"
     "  speeds_kmh: {start: 10, stop: 100, num: 1000}\n"
     "  vehicles[0].parameters.kv: {start: 1.0e6, stop: 2.0e6, num: 1000}\n", 1e9),
])
def test_sweep_grids_beyond_the_run_limit(tmp_path, capsys, axes, n):
    sweep = tmp_path / "bomb.yaml"
    sweep.write_text(f"scenario: {BASE}\naxes:\n{axes}")
    code, err, peak = run_cli(["sweep", str(sweep), "-o", str(tmp_path / "out")], capsys)
    assert code == 2 and "bomb.yaml:" in err and f"{n:.4g} runs" in err
    assert "--lift-limits" in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()
    assert peak < 200e6       # refused, not built: the runs' scenarios would take GBs


def test_roughness_points_beyond_the_limit(tmp_path, capsys):
    code, err, _ = run_cli(["roughness", "--class", "A", "--points", "2000000000",
                            "-o", str(tmp_path / "r")], capsys)
    assert code == 2 and "points" in err and "8e+09" in err     # × oversample 4
    assert not (tmp_path / "r").exists()


def test_roughness_points_in_a_scenario_file():
    from vbgen.road.roughness import parse_roughness
    from vbgen.yamlio import load_yaml_text
    node = load_yaml_text("psd: iso8608\nclass: A\nlength: 100\npoints: 2.0e9\n", "road.yaml")
    with pytest.raises(InputError) as exc:
        parse_roughness(node)
    assert any("road.yaml:4" in str(p) for p in exc.value.problems)


def test_lifting_a_limit_lets_a_moderate_size_through(monkeypatch):
    from vbgen.road.roughness import parse_roughness
    from vbgen.yamlio import load_yaml_text
    monkeypatch.setitem(limits.LIMITS, "points", (1000, "points of a roughness profile", "test"))
    node = load_yaml_text("psd: iso8608\nclass: A\nlength: 100\npoints: 4096\n", "road.yaml")
    with pytest.raises(InputError):
        parse_roughness(node)
    monkeypatch.setenv("VBGEN_LIFT_LIMITS", "1")
    assert parse_roughness(node).points == 4096


def test_the_cli_flag_lifts_the_limits(monkeypatch, tmp_path, capsys):
    monkeypatch.setitem(limits.LIMITS, "points", (1000, "points of a roughness profile", "test"))
    argv = ["roughness", "--class", "A", "--length", "100", "--points", "512"]
    code, err, _ = run_cli(argv + ["-o", str(tmp_path / "a")], capsys)
    assert code == 2 and "2048 points" in err           # 512 × oversample 4
    try:
        code, err, _ = run_cli(argv + ["-o", str(tmp_path / "b"), "--lift-limits"], capsys)
        assert code == 0, err
        assert (tmp_path / "b").is_dir()
    finally:
        limits.lift(False)


def test_every_limit_is_documented_with_its_value():
    text = (ROOT / "docs" / "reliability.md").read_text(encoding="utf-8")
    for name, (value, _, _) in limits.LIMITS.items():
        assert f"| `{name}` | {value:,} |".replace(",", " ") in text, name


def test_a_modal_solve_beyond_the_limit_is_refused_before_it_starts(monkeypatch):
    from vbgen.bridge import load_bridge
    model = load_bridge(ROOT / "examples" / "ss_beam_2d" / "bridge.yaml")
    # Lanczos holds 2n + 1 vectors of ndof values: 21 for 10 modes, 23 for 11
    monkeypatch.setitem(limits.LIMITS, "mode_values", (21 * model.ndof, "values", "test"))
    assert len(model.modal(10).omega) == 10
    with pytest.raises(InputError) as exc:
        model.modal(11)
    assert "bridge.yaml" in str(exc.value) and "11 modes" in str(exc.value)
