"""Ctrl-C (SIGINT) and SIGTERM: a run keeps its results so far, written and marked incomplete
(summary "complete": false, "error" interrupted), exit status 130; SIGTERM behaves as SIGINT
because ``vbgen.cli.main`` turns it into KeyboardInterrupt while it runs, and puts the handler
back after.
"""

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import vbgen.study.simulate as simulate_module
from vbgen.cli import main

ROOT = Path(__file__).resolve().parents[2]
SM = ROOT / "examples" / "sprung_mass_beam"

pytestmark = pytest.mark.skipif(os.name != "posix", reason="POSIX signals")


def fake_results(complete=True, error=""):
    import xarray as xr

    from vbgen.study.results import Results

    ds = xr.Dataset({"bridge_displacement": (("time", "bridge_output"), np.zeros((3, 1)),
                                             {"units": "m"})},
                    coords={"time": [0.0, 0.1, 0.2], "bridge_output": ["midspan"]})
    summary = {"scenario": "s.yaml", "complete": complete, "steps": 2, "dt": 0.1, "t_end": 0.2,
               "integrator": {"method": "wilson"}, "solver": "fast", "timers": {"wall": 0.0},
               "impact_factors": {}, "outputs": {}}
    if error:
        summary["error"] = error
    return Results(ds, summary)


def test_sigterm_raises_keyboardinterrupt_inside_main_and_is_restored_after(tmp_path,
                                                                            monkeypatch, capsys):
    before = signal.getsignal(signal.SIGTERM)

    def killed(*args, **kwargs):
        signal.raise_signal(signal.SIGTERM)   # as `kill PID` while the scenario loads
        raise AssertionError("SIGTERM did not stop the run")

    monkeypatch.setattr(simulate_module, "simulate", killed)
    out = tmp_path / "out"
    assert main(["simulate", str(SM / "scenario.yaml"), "-o", str(out)]) == 130
    assert "interrupted" in capsys.readouterr().err
    assert not out.exists()                   # before the time loop: nothing to keep
    assert signal.getsignal(signal.SIGTERM) == before


def test_an_interrupted_run_is_written_incomplete_with_status_130(tmp_path, monkeypatch,
                                                                  capsys):
    res = fake_results(complete=False, error="interrupted at step 2 (t = 0.2 s)")
    monkeypatch.setattr(simulate_module, "simulate", lambda *a, **k: res)
    out = tmp_path / "out"
    assert main(["simulate", str(SM / "scenario.yaml"), "-o", str(out)]) == 130
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False and summary["error"].startswith("interrupted")
    # a run that stopped by itself (NaN) is still 1
    res2 = fake_results(complete=False, error="non-finite response (NaN or Inf) at step 2")
    monkeypatch.setattr(simulate_module, "simulate", lambda *a, **k: res2)
    assert main(["simulate", str(SM / "scenario.yaml"), "-o", str(out), "--overwrite"]) == 1


def test_a_stored_run_that_was_interrupted_is_run_again(tmp_path):
    from vbgen.study.sweep import load_record, run_dir

    def store(rid, error):
        folder = run_dir(tmp_path, rid)
        folder.mkdir(parents=True)
        (folder / "run.json").write_text(json.dumps({
            "run_id": rid, "status": "incomplete",
            "summary": {"complete": False, "error": error}}))

    store("nan", "non-finite response (NaN or Inf) at step 3")
    store("int", "interrupted at step 3")
    assert load_record(tmp_path, "nan") is not None        # would stop there again: kept
    assert load_record(tmp_path, "int") is None            # stopped by a signal: run again


# -- a real run in a child process, stopped after its first progress ----------------------------

def _long_scenario(tmp_path: Path) -> Path:
    """The sprung mass of the example at walking pace: ~20 000 steps, far longer than the test
    waits, so the signal always arrives inside the time loop."""
    text = (SM / "scenario.yaml").read_text()
    text = text.replace("bridge: bridge.yaml", f"bridge: {json.dumps(str(SM / 'bridge.yaml'))}")
    text = text.replace("../../vehicles/sprung_mass.yaml",
                        json.dumps(str(ROOT / "vehicles" / "sprung_mass.yaml")))
    text = text.replace("speed_kmh: 100", "speed_kmh: 3").replace("end: {tail: 0.5}",
                                                                  "end: {time: 20.0}")
    path = tmp_path / "long.yaml"
    path.write_text(text)
    return path


#: ``python -m vbgen ARGS``, with Ctrl-C's usual handler: a child of a shell's background job
#: starts with SIGINT ignored, and vbgen (rightly) leaves an ignored signal ignored.
CHILD = """import runpy, signal, sys
signal.signal(signal.SIGINT, signal.default_int_handler)
sys.argv[0] = "vbgen"
runpy.run_module("vbgen", run_name="__main__", alter_sys=True)
"""


def _reader(fd: int, seen: list[bytes], started: threading.Event) -> None:
    while True:
        try:
            chunk = os.read(fd, 4096)
        except OSError:         # the child closed the terminal
            return
        if not chunk:
            return
        seen.append(chunk)
        if b"simulate [" in b"".join(seen):
            started.set()


@pytest.mark.parametrize("sig", ["SIGTERM", "SIGINT"])
def test_a_signal_during_the_run_keeps_the_results_so_far(tmp_path, sig):
    import pty

    scenario = _long_scenario(tmp_path)
    out = tmp_path / "out"
    master, slave = pty.openpty()        # stderr a terminal: the progress bar is drawn
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    proc = subprocess.Popen(
        [sys.executable, "-c", CHILD, "simulate", str(scenario), "-o", str(out)],
        stdout=subprocess.PIPE, stderr=slave, env=env, cwd=tmp_path)
    os.close(slave)
    seen: list[bytes] = []
    started = threading.Event()
    reader = threading.Thread(target=_reader, args=(master, seen, started), daemon=True)
    reader.start()
    try:
        assert started.wait(300), b"".join(seen).decode(errors="replace")
        time.sleep(0.3)
        proc.send_signal(getattr(signal, sig))
        proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        reader.join(5)
        os.close(master)
    err = b"".join(seen).decode(errors="replace")
    assert proc.returncode == 130, err
    summary = json.loads((out / "summary.json").read_text())
    assert summary["complete"] is False and "interrupted" in summary["error"].lower(), summary
    assert 0 < summary["steps"] < 20000 and (out / "response.nc").is_file()
    assert [p.name for p in tmp_path.iterdir() if ".vbgen-tmp-" in p.name] == []
