"""Output folders (vbgen.outdir): checked before computing, one whole run per folder, replaced
only with --overwrite, file and folder modes from the umask.

The runs here are stand-ins (a three-step dataset) wherever the physics is not the point, so
each test takes well under a second; the heavy functions are replaced by ones that fail if
called, to show that a bad output place is refused before any work.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import vbgen.study.simulate as simulate_module
from vbgen import outdir
from vbgen.cli import main
from vbgen.errors import InputError

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "examples" / "sprung_mass_beam" / "scenario.yaml"
BRIDGE = ROOT / "examples" / "ss_beam_2d" / "bridge.yaml"
VEHICLE = ROOT / "vehicles" / "sprung_mass.yaml"
SWEEP = ROOT / "examples" / "sweep_small" / "sweep.yaml"


def fake_results(tag: str, *, points: bool = False, complete: bool = True, error: str = ""):
    """A Results of three steps: one bridge output (one plot), with ``points`` a second plot."""
    import xarray as xr

    from vbgen.study.results import Results

    data = {"bridge_displacement": (("time", "bridge_output"), np.zeros((3, 1)), {"units": "m"})}
    coords = {"time": [0.0, 0.1, 0.2], "bridge_output": ["midspan"]}
    if points:
        data["point_acceleration"] = (("time", "body_point"), np.ones((3, 1)), {"units": "m/s²"})
        coords["body_point"] = ["seat"]
    summary = {"scenario": str(SCENARIO), "complete": complete, "steps": 2, "dt": 0.1,
               "t_end": 0.2, "integrator": {"method": "wilson"}, "solver": "fast",
               "timers": {"wall": 0.0}, "impact_factors": {}, "tag": tag,
               "outputs": {"midspan": {"max_abs": 0.0, "unit": "m", "quantity": "displacement"}}}
    if error:
        summary["error"] = error
    return Results(xr.Dataset(data, coords=coords), summary)


def returning(results):
    return lambda *a, **k: results


def never(*args, **kwargs):
    raise AssertionError("computed although the output place was bad")


def stray(parent: Path) -> list[str]:
    """Temporary folders of vbgen left in ``parent``."""
    return [p.name for p in parent.iterdir()
            if any(f".vbgen-{what}-" in p.name for what in ("tmp", "old", "probe"))]


def snapshot(folder: Path) -> dict:
    return {p.name: p.read_bytes() for p in folder.iterdir()}


# -- a bad place is refused, naming it, before anything is computed ---------------------------

def _bad_places(tmp_path):
    (tmp_path / "a_file").write_text("mine\n")
    return {"existing file": str(tmp_path / "a_file"), "empty": "", "blank": "  ",
            "under a file": str(tmp_path / "a_file" / "out"),
            "too long": str(tmp_path / ("x" * 300))}


COMMANDS = {
    "simulate": (lambda o: ["simulate", str(SCENARIO), "-o", o],
                 [("vbgen.study.simulate", "simulate"), ("vbgen.study.scenario", "load_scenario")]),
    "roughness": (lambda o: ["roughness", "--class", "A", "--length", "64", "--points", "256",
                             "-o", o], [("vbgen.road.roughness", "build_profile")]),
    "modes": (lambda o: ["modes", str(BRIDGE), "-n", "2", "-o", o],
              [("vbgen.bridge.build", "load_bridge")]),
    "sweep": (lambda o: ["sweep", str(SWEEP), "-o", o],
              [("vbgen.study.sweep", "load_sweep"), ("vbgen.study.sweep", "run_sweep")]),
    "casestudy": (lambda o: ["casestudy", str(ROOT / "examples" / "ting_kau" / "study.yaml"),
                             "-o", o], [("vbgen.study.casestudy", "run_study")]),
    "compile": (lambda o: ["compile", str(VEHICLE), "-o", o],
                [("vbgen.vehicle.compiler", "compile_file")]),
}


@pytest.mark.parametrize("command", sorted(COMMANDS))
@pytest.mark.parametrize("place", ["existing file", "empty", "blank", "under a file", "too long"])
def test_a_bad_output_place_is_refused_before_computing(command, place, tmp_path, monkeypatch,
                                                        capsys):
    import importlib

    argv, heavy = COMMANDS[command]
    for module, name in heavy:
        monkeypatch.setattr(importlib.import_module(module), name, never)
    text = _bad_places(tmp_path)[place]
    assert main(argv(text)) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and "Fix:" in err
    assert "[-o]" in err
    assert (text.strip()[:40] in err) if text.strip() else "empty" in err
    assert (tmp_path / "a_file").read_text() == "mine\n"          # the file is untouched
    assert stray(tmp_path) == []


def test_an_unwritable_folder_is_refused_before_computing(tmp_path, monkeypatch, capsys):
    if os.name != "posix" or os.geteuid() == 0:
        pytest.skip("permission bits do not bind root (or this system)")
    monkeypatch.setattr(simulate_module, "simulate", never)
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        assert main(["simulate", str(SCENARIO), "-o", str(locked / "out")]) == 2
        err = capsys.readouterr().err
        assert "[-o]" in err and "cannot write in" in err and str(locked) in err
        assert not (locked / "out").exists()
        # an empty folder made for the user there is written, from inside
        locked.chmod(0o700)
        (locked / "mine").mkdir()
        locked.chmod(0o500)
        monkeypatch.setattr(simulate_module, "simulate", returning(fake_results("a")))
        assert main(["simulate", str(SCENARIO), "-o", str(locked / "mine")]) == 0
        assert (locked / "mine" / "summary.json").is_file()
    finally:
        locked.chmod(0o700)


def test_an_impossible_place_is_refused_even_as_root(monkeypatch, capsys):
    if not Path("/proc/self").is_dir():
        pytest.skip("needs /proc, where nothing can be created whoever runs")
    monkeypatch.setattr(simulate_module, "simulate", never)
    assert main(["simulate", str(SCENARIO), "-o", "/proc/vbgen-test/out"]) == 2
    err = capsys.readouterr().err
    assert "[-o]" in err and "cannot write in /proc" in err


# -- one run per folder ------------------------------------------------------------------------

def test_a_reused_folder_is_refused_and_replaced_only_with_overwrite(tmp_path, monkeypatch,
                                                                     capsys):
    out = tmp_path / "run"
    monkeypatch.setattr(simulate_module, "simulate", returning(fake_results("a", points=True)))
    assert main(["simulate", str(SCENARIO), "-o", str(out)]) == 0
    first = snapshot(out)
    assert {"summary.json", "response.nc", "bridge_displacement.png", "point_acceleration.png",
            outdir.MARKER} == set(first)
    marker = json.loads(first[outdir.MARKER])
    assert marker["command"] == "simulate" and marker["source"] == str(SCENARIO)

    monkeypatch.setattr(simulate_module, "simulate", never)
    assert main(["simulate", str(SCENARIO), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "holds a vbgen simulate run" in err and "--overwrite" in err
    assert snapshot(out) == first

    monkeypatch.setattr(simulate_module, "simulate", returning(fake_results("b")))
    assert main(["simulate", str(SCENARIO), "-o", str(out), "--overwrite"]) == 0
    assert json.loads((out / "summary.json").read_text())["tag"] == "b"
    assert not (out / "point_acceleration.png").exists()          # nothing of run a is left
    assert set(os.listdir(out)) == {"summary.json", "response.nc", "bridge_displacement.png",
                                    outdir.MARKER}
    assert stray(tmp_path) == []


@pytest.mark.parametrize("overwrite", [False, True])
def test_a_folder_vbgen_did_not_write_is_never_written_into(tmp_path, monkeypatch, capsys,
                                                           overwrite):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep me\n")
    monkeypatch.setattr(simulate_module, "simulate", never)
    extra = ["--overwrite"] if overwrite else []
    assert main(["simulate", str(SCENARIO), "-o", str(mine)] + extra) == 2
    assert "holds no vbgen output" in capsys.readouterr().err
    monkeypatch.setattr("vbgen.study.sweep.load_sweep", never)
    assert main(["sweep", str(SWEEP), "-o", str(mine)] + extra) == 2
    assert "holds no vbgen output" in capsys.readouterr().err
    assert os.listdir(mine) == ["notes.txt"] and (mine / "notes.txt").read_text() == "keep me\n"


def test_overwrite_keeps_files_a_user_added_to_a_run_folder(tmp_path, monkeypatch, capsys):
    out = tmp_path / "run"
    monkeypatch.setattr(simulate_module, "simulate", returning(fake_results("a")))
    assert main(["simulate", str(SCENARIO), "-o", str(out)]) == 0
    (out / "my_notes.txt").write_text("mine\n")
    monkeypatch.setattr(simulate_module, "simulate", never)
    assert main(["simulate", str(SCENARIO), "-o", str(out), "--overwrite"]) == 2
    assert "my_notes.txt" in capsys.readouterr().err
    assert (out / "my_notes.txt").read_text() == "mine\n"


def test_an_empty_folder_is_filled_and_kept(tmp_path, monkeypatch):
    out = tmp_path / "empty"
    out.mkdir()
    inode = out.stat().st_ino
    monkeypatch.setattr(simulate_module, "simulate", returning(fake_results("a")))
    assert main(["simulate", str(SCENARIO), "-o", str(out)]) == 0
    assert out.stat().st_ino == inode and (out / "summary.json").is_file()
    assert stray(tmp_path) == [] and stray(out) == []
    # filled from inside: only the folder itself needs to be writable, not its parent
    other = tmp_path / "other"
    other.mkdir()
    staged_in = []

    def write(folder):
        staged_in.append(folder.parent)
        raise KeyboardInterrupt          # and an interrupt leaves it empty again

    with pytest.raises(KeyboardInterrupt):
        outdir.write_run(other, "simulate", write)
    assert staged_in == [other.resolve()] and os.listdir(other) == []


def test_an_interrupt_while_writing_leaves_the_old_run_intact(tmp_path, monkeypatch, capsys):
    out = tmp_path / "run"
    monkeypatch.setattr(simulate_module, "simulate", returning(fake_results("a", points=True)))
    assert main(["simulate", str(SCENARIO), "-o", str(out)]) == 0
    first = snapshot(out)

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    # the new summary.json and response.nc are written, then Ctrl-C during the plots
    monkeypatch.setattr(simulate_module, "simulate", returning(fake_results("b")))
    monkeypatch.setattr("vbgen.study.results.write_plots", interrupted)
    assert main(["simulate", str(SCENARIO), "-o", str(out), "--overwrite"]) == 130
    assert "interrupted" in capsys.readouterr().err
    assert snapshot(out) == first
    assert stray(tmp_path) == []
    # and with no old run: no folder at all
    assert main(["simulate", str(SCENARIO), "-o", str(tmp_path / "new")]) == 130
    assert not (tmp_path / "new").exists() and stray(tmp_path) == []


def test_an_interrupt_during_the_swap_waits_until_the_new_run_is_in(tmp_path, monkeypatch):
    import signal

    out = tmp_path / "run"
    fake_results("a", points=True).write(out)
    real_rename, calls = os.rename, []

    def rename(src, dst):
        calls.append((src, dst))
        if len(calls) == 1:          # old run renamed aside: Ctrl-C right there
            signal.raise_signal(signal.SIGINT)
        real_rename(src, dst)

    monkeypatch.setattr(outdir.os, "rename", rename)
    # Ctrl-C as a terminal delivers it: a process started in the background (as CI may start
    # pytest) inherits SIGINT ignored, and vbgen rightly leaves an ignored signal ignored
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            fake_results("b").write(out, overwrite=True)
    finally:
        signal.signal(signal.SIGINT, previous)
    assert len(calls) == 2                       # both renames done before the interrupt
    assert json.loads((out / "summary.json").read_text())["tag"] == "b"
    assert not (out / "point_acceleration.png").exists() and stray(tmp_path) == []


def test_a_folder_left_aside_by_a_killed_process_is_put_back(tmp_path):
    out = tmp_path / "run"
    fake_results("a").write(out)
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True).stdout.strip()
    aside = tmp_path / f".run.vbgen-old-{dead}-abcd1234"
    os.rename(out, aside)                                   # killed between the two renames
    (tmp_path / f".run.vbgen-tmp-{dead}-efgh5678").mkdir()  # and its unfinished new run
    with pytest.raises(InputError, match="holds a vbgen simulate run"):
        outdir.check(out, "-o", "simulate")
    assert json.loads((out / "summary.json").read_text())["tag"] == "a"
    assert stray(tmp_path) == []


# -- sweeps: the folder is the sweep's own -----------------------------------------------------

def test_a_sweep_folder_resumes_and_overwrite_starts_afresh(tmp_path):
    out = tmp_path / "sweep"
    outdir.open_resumable(out, "sweep", source=SWEEP)
    (out / "runs" / "0123").mkdir(parents=True)
    (out / "runs" / "0123" / "run.json").write_text("{}\n")
    assert outdir.open_resumable(out, "sweep", source=SWEEP) == out     # resumed: kept
    assert (out / "runs" / "0123" / "run.json").exists()
    other = tmp_path / "other.yaml"
    other.write_text("x: 1\n")
    with pytest.raises(InputError, match="would mix with it"):
        outdir.check(out, "-o", "sweep", source=other)
    with pytest.raises(InputError, match="holds a vbgen sweep"):
        outdir.check(out, "-o", "simulate")
    outdir.open_resumable(out, "sweep", source=SWEEP, overwrite=True)
    assert os.listdir(out) == [outdir.MARKER] and stray(tmp_path) == []


def test_a_sweep_folder_of_an_older_vbgen_is_resumed(tmp_path):
    out = tmp_path / "old_sweep"
    (out / "runs").mkdir(parents=True)
    (out / "sweep.json").write_text("{}\n")
    assert outdir.check(out, "-o", "sweep", source=SWEEP) == out.resolve()
    with pytest.raises(InputError, match="holds a vbgen sweep"):
        outdir.check(out, "-o", "casestudy", source=SWEEP)


def test_run_sweep_refuses_a_foreign_folder_before_starting_a_cluster(tmp_path, monkeypatch):
    import vbgen.study.sweep as sw

    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "data.csv").write_text("1\n")
    monkeypatch.setattr(sw, "dask_client", never)
    with pytest.raises(InputError, match="holds no vbgen output"):
        sw.run_sweep(SWEEP, mine, run_fn=never)


# -- modes follow the umask --------------------------------------------------------------------

UMASK_SCRIPT = """
import os, sys
from pathlib import Path
os.umask(int(sys.argv[1], 8))
from vbgen.atomic import write_atomic
from vbgen.outdir import write_run
root = Path(sys.argv[2])
write_atomic(root / "module.py", "x = 1\\n")
def write(folder):
    write_atomic(folder / "summary.json", "{}\\n")
    (folder / "plots").mkdir()
    return [folder / "summary.json"]
write_run(root / "run", "simulate", write)
modes = [oct(os.stat(p).st_mode & 0o777) for p in
         (root / "module.py", root / "run", root / "run" / "summary.json", root / "run" / "plots")]
print(" ".join(modes), oct(os.umask(0)))
"""


@pytest.mark.parametrize("umask, file_mode, dir_mode", [("022", "0o644", "0o755"),
                                                         ("027", "0o640", "0o750"),
                                                         ("077", "0o600", "0o700")])
def test_files_and_folders_get_their_mode_from_the_umask(tmp_path, umask, file_mode, dir_mode):
    if os.name != "posix":
        pytest.skip("POSIX modes")
    out = subprocess.run([sys.executable, "-c", UMASK_SCRIPT, umask, str(tmp_path)],
                         capture_output=True, text=True, check=True).stdout.split()
    assert out == [file_mode, dir_mode, file_mode, dir_mode, oct(int(umask, 8))]
