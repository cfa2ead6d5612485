"""vbgen as a user gets it: installed from a wheel, run from a folder that is not a clone.

The package is built and installed offline into a temporary target (``pip install --no-deps
--no-build-isolation --target T``, from a copy of the files pyproject.toml names, so the
repository's own build/ and egg-info are neither read nor written) and run as
``python -m vbgen`` with ``PYTHONPATH=T`` from an empty temporary folder. The shipped files it
finds must be the installed ones (under T) and equal, byte for byte, to the repository's.

Also, in process: one spelling of the output-folder option in every command, the exit codes in
``vbgen --help``, one version, and ``vbgen examples`` refusing to overwrite.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import vbgen
from vbgen.cli import build_parser, main

ROOT = Path(__file__).resolve().parents[2]
#: What the build reads (pyproject.toml's package-dir, readme and license-files).
SOURCES = ("pyproject.toml", "README.md", "LICENSE", "src", "templates", "generated", "examples",
           "vehicles")
#: What running code in the repository leaves beside the sources (not shipped, not copied).
JUNK = ("__pycache__", "*.pyc", "*.nbi", "*.nbc", "*.egg-info", "build")


def repo_files(folder: str) -> dict[str, bytes]:
    """``{relative path: bytes}`` of the repository's ``folder`` (examples, vehicles), found by
    walking it (independently of vbgen's own listing), without what running code leaves."""
    out = {}
    for dirpath, dirnames, filenames in os.walk(ROOT / folder):
        dirnames[:] = [d for d in dirnames if d != "__pycache__"]
        for name in filenames:
            if not name.endswith((".pyc", ".nbi", ".nbc")):
                path = Path(dirpath) / name
                out[path.relative_to(ROOT).as_posix()] = path.read_bytes()
    return out


def tree(folder: Path) -> dict[str, bytes]:
    """``{relative path: bytes}`` of every file under ``folder``."""
    return {p.relative_to(folder).as_posix(): p.read_bytes()
            for p in folder.rglob("*") if p.is_file()}


def _setuptools_major() -> int:
    try:
        return int(importlib.metadata.version("setuptools").split(".")[0])
    except (importlib.metadata.PackageNotFoundError, ValueError):
        return 0


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """``(T, run)``: vbgen installed into T; ``run(*args, cwd)`` runs ``python -m vbgen`` (or
    ``python -c`` with ``args[0] == "-c"``) with only T added to the path."""
    if _setuptools_major() < 77:
        pytest.skip("building offline needs setuptools >= 77 installed (pip install '.[test]')")
    base = tmp_path_factory.mktemp("packaging")
    source, target = base / "source", base / "T"
    source.mkdir()
    for name in SOURCES:
        src = ROOT / name
        if src.is_dir():
            shutil.copytree(src, source / name, ignore=shutil.ignore_patterns(*JUNK))
        else:
            shutil.copy2(src, source / name)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    env["PIP_NO_INDEX"] = "1"            # no network: everything the build needs is here
    done = subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps",
                           "--no-build-isolation", "--no-compile", "--target", str(target),
                           str(source)], capture_output=True, text=True, env=env, timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr
    env.pop("PIP_NO_INDEX")
    env["PYTHONPATH"] = str(target)
    cwd = base / "elsewhere"
    cwd.mkdir()

    def run(*args, cwd=cwd):
        argv = [sys.executable, *args] if args[0] == "-c" else [sys.executable, "-m", "vbgen", *args]
        return subprocess.run(argv, capture_output=True, text=True, env=env, cwd=cwd, timeout=900)
    return target, run


def test_the_installed_package_and_its_shipped_files_are_used(installed):
    target, run = installed
    done = run("-c", "import importlib.metadata, vbgen, vbgen.paths as p\n"
                     "from vbgen.study.modules import locate_spec\n"
                     "from vbgen.commands.casestudy import default_study\n"
                     "print(vbgen.__file__)\n"
                     # where a scenario's module: vbgen_generated.<name> is looked for
                     "print(locate_spec('vbgen_generated').submodule_search_locations[0])\n"
                     "print(p.find_shipped('examples/sprung_mass_beam/bridge.yaml'))\n"
                     "print(p.find_shipped('vehicles/tractor_trailer.yaml'))\n"
                     "print(default_study())\n"
                     "print(importlib.metadata.version('vbgen')); print(vbgen.__version__)")
    assert done.returncode == 0, done.stderr
    *paths, dist_version, version = done.stdout.splitlines()
    for path in paths:             # the package, the vehicle modules and the data all from T
        assert Path(path).resolve().is_relative_to(target.resolve()), path
    assert Path(paths[-1]).read_bytes() == (ROOT / "examples/ting_kau/study.yaml").read_bytes()
    assert dist_version == version == vbgen.__version__


def test_installed_help_lists_the_exit_codes(installed):
    _, run = installed
    done = run("--help")
    assert done.returncode == 0, done.stderr
    assert "exit status:" in done.stdout
    assert {"0", "1", "2", "130"} <= _listed_exit_codes(done.stdout)


def test_installed_examples_copies_the_repository_files(installed, tmp_path):
    _, run = installed
    done = run("examples", str(tmp_path / "mine"))
    assert done.returncode == 0, done.stderr
    want = {**repo_files("examples"), **repo_files("vehicles")}
    assert want and tree(tmp_path / "mine") == want
    assert all(f"  {rel}" in done.stdout.splitlines() for rel in want)   # each one listed


def test_installed_verify_runs_a_case(installed):
    """A real verification case (influence_lines: static lines against closed forms, the
    quickest case: every other one compiles the time loop afresh in a new install, minutes)."""
    _, run = installed
    done = run("verify", "influence_lines")
    assert done.returncode == 0, done.stdout + done.stderr
    last = done.stdout.strip().splitlines()[-1]          # "N of N checks within tolerance"
    n_ok, _, n_all = last.split()[:3]
    assert last.endswith("checks within tolerance") and n_ok == n_all and int(n_all) > 0


# -- in process -------------------------------------------------------------------------------

def _listed_exit_codes(text: str) -> set[str]:
    """The codes at the start of the lines of the 'exit status:' block of ``text``."""
    block = text.split("exit status:", 1)[1].split("\n\n", 1)[0]
    return {line.split()[0] for line in block.splitlines()
            if line.startswith("  ") and line.split() and line.split()[0].isdigit()}


def test_help_shows_the_exit_codes_the_cli_returns(capsys, tmp_path):
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == 0
    text = capsys.readouterr().out
    import vbgen.cli
    assert vbgen.cli.__doc__.splitlines()[0] not in text      # written for users, not developers
    listed = _listed_exit_codes(text)
    assert listed == {"0", "1", "2", "130"}
    # the codes main returns, seen here: 2 for bad input, 0 for success
    assert main(["examples", ""]) == 2
    assert main(["examples", str(tmp_path / "x")]) == 0
    assert {"0", "2"} <= listed


#: The commands that write a folder (read from their docs, not from the parser).
WRITES_A_FOLDER = {"simulate", "compile", "sweep", "casestudy", "roughness", "influence", "modes"}


def _subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    raise AssertionError("no sub-commands")


def _folder_options(sub: argparse.ArgumentParser) -> list[argparse.Action]:
    """The options (not positionals) taking a value that names a folder, by metavar, dest or
    help text (an alias hidden from the help is not counted)."""
    out = []
    for action in sub._actions:
        if not action.option_strings or action.help == argparse.SUPPRESS or action.nargs == 0:
            continue
        if (action.metavar in ("DIR", "OUTDIR", "FOLDER") or action.dest in ("outdir", "export")
                or "folder" in (action.help or "").lower()):
            out.append(action)
    return out


def test_every_output_folder_option_is_o_outdir():
    subs = _subparsers(build_parser())
    assert WRITES_A_FOLDER <= set(subs)
    with_folder = set()
    for name, sub in subs.items():
        folders = _folder_options(sub)
        for action in folders:
            assert action.option_strings[:2] == ["-o", "--outdir"], (name, action.option_strings)
            assert action.dest == "outdir", name
        if folders:
            with_folder.add(name)
    assert WRITES_A_FOLDER <= with_folder


def test_the_older_modes_export_spelling_still_works():
    sub = _subparsers(build_parser())["modes"]
    assert sub.parse_args(["b.yaml", "--export", "x"]).outdir == "x"
    assert sub.parse_args(["b.yaml", "-o", "y"]).outdir == "y"
    options = sub.format_help().split("\noptions:", 1)[1]
    assert "--export" not in sub.format_usage() and "--export" not in options   # not advertised


def test_one_version():
    assert importlib.metadata.version("vbgen") == vbgen.__version__
    text = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    assert 'dynamic = ["version"]' in text and "\nversion = " not in text.split("[tool.")[0]


# -- vbgen examples ---------------------------------------------------------------------------

def test_examples_refuses_to_overwrite_then_overwrites_on_purpose(tmp_path, capsys):
    out = tmp_path / "mine"
    assert main(["examples", str(out)]) == 0
    want = {**repo_files("examples"), **repo_files("vehicles")}
    assert tree(out) == want
    capsys.readouterr()
    edited = out / "examples" / "sprung_mass_beam" / "scenario.yaml"
    edited.write_text("# my edit\n")
    (out / "notes.txt").write_text("mine\n")
    assert main(["examples", str(out)]) == 2
    err = capsys.readouterr().err
    assert "examples/sprung_mass_beam/scenario.yaml" in err and "--overwrite" in err
    assert f"{len(want)} of the files to copy exist there already" in err
    assert edited.read_text() == "# my edit\n"                     # nothing written
    assert main(["examples", str(out), "--overwrite"]) == 0
    assert edited.read_bytes() == want["examples/sprung_mass_beam/scenario.yaml"]
    assert (out / "notes.txt").read_text() == "mine\n"             # other files left alone


def test_examples_refuses_a_file_where_a_folder_goes(tmp_path, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "vehicles").write_text("a file\n")
    assert main(["examples", str(out)]) == 2
    err = capsys.readouterr().err
    assert "vehicles" in err and "Traceback" not in err
    assert sorted(p.name for p in out.iterdir()) == ["vehicles"]


def test_a_copied_scenario_runs_from_the_copy(tmp_path, monkeypatch, capsys):
    """``vbgen simulate`` of a copied example, from DIR: its relative bridge and vehicle paths
    resolve, and the midspan deflection is Yang & Yau's sprung mass (the modal reference of
    src/vbgen/verify/references.py, as the ground_cross_leave case; 1 %)."""
    import xarray as xr

    from vbgen.verify import references as R

    assert main(["examples", str(tmp_path)]) == 0
    monkeypatch.chdir(tmp_path)
    assert main(["simulate", "examples/sprung_mass_beam/scenario.yaml", "-o", "out",
                 "--no-progress"]) == 0
    with xr.open_dataset(tmp_path / "out" / "response.nc") as ds:
        t = ds["time"].values
        w = ds["bridge_displacement"].sel(bridge_output="midspan").values
    yy = R.YANG_YAU_1997
    beam = R.SimpleBeam(yy["length"], yy["E"] * yy["I"], yy["mass_per_length"])
    v = 100 / 3.6
    t_enter = 5.0 / v                          # the scenario starts 5 m before the bridge
    ref = R.sprung_mass_on_beam(beam, yy["Mv"], yy["kv"], v, n_modes=12,
                                t=np.clip(t - t_enter, 0, None), t_end=t[-1] - t_enter,
                                rtol=1e-9, atol=1e-13)
    assert np.abs(w).max() == pytest.approx(np.abs(ref.midspan).max(), rel=0.01)
