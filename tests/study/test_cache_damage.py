"""A damaged vehicle cache is detected and rebuilt, with a warning, and the run is right.

The hostile tester's classes: the cached module ``vbgen_cache/v_<hash>.py`` truncated, emptied,
replaced by other text, by another vehicle's module or edited in one line; numba's cache files
of a module (``__pycache__/<module>.<kernel>-<line>.py311.nbi`` index, ``.nbc`` data) empty,
truncated, garbage, or another kernel's. numba itself does not recover from an empty,
truncated or garbage index or data file (its first call raises, on every run: shown here for
each kind); vbgen finds them before any kernel runs and removes them. The reference for
"right" is the undamaged run of the same scenario (bitwise: the same kernels run).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import warnings
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import vbgen
from vbgen.study.modules import CacheRepairWarning, load_verified, repair_numba_cache
from vbgen.study.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
SM = ROOT / "examples" / "sprung_mass_beam"
VEHICLE = ROOT / "vehicles" / "sprung_mass.yaml"


def scenario(**vehicle) -> dict:
    veh = {"name": "mass", "vehicle": str(VEHICLE), "lane": "lane1", "start": 5.0,
           "speed_kmh": 100, **vehicle}
    return {"bridge": str(SM / "bridge.yaml"), "vehicles": [veh],
            "integrator": {"method": "wilson", "dt": 0.002}, "end": {"time": 0.3},
            "solver": "reference", "bridge_modes": 1,
            "outputs": {"bridge": [{"name": "midspan", "node": 10, "dof": "uz"}]}}


def run(**vehicle):
    return vbgen.simulate(scenario(**vehicle), base_dir=SM, progress=False)


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    """A vehicle cache holding sprung_mass.yaml compiled, its kernels in numba's cache, and
    the undamaged run's results."""
    root = tmp_path_factory.mktemp("vbgen-cache")
    old = os.environ.get("VBGEN_CACHE_DIR")
    os.environ["VBGEN_CACHE_DIR"] = str(root)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", CacheRepairWarning)
            res = run()
        (module_file,) = (root / "vbgen_cache").glob("v_*.py")
        pycache = module_file.parent / "__pycache__"
        assert sorted(pycache.glob(f"{module_file.stem}.*.nbi")), "numba wrote no cache"
        yield SimpleNamespace(root=root, file=module_file, text=module_file.read_text(),
                              name=f"vbgen_cache.{module_file.stem}", pycache=pycache,
                              ref=res.dataset["bridge_displacement"].values,
                              ref_max=res.summary["outputs"]["midspan"]["max_abs"])
    finally:
        if old is None:
            os.environ.pop("VBGEN_CACHE_DIR", None)
        else:
            os.environ["VBGEN_CACHE_DIR"] = old


# -- the cached module's text -------------------------------------------------------------------

def _py_damage(kind: str, text: str) -> str:
    if kind == "truncated":
        return text[: len(text) // 2]
    if kind == "empty":
        return ""
    if kind == "other text":
        return "print('not a vehicle')\n"
    if kind == "another vehicle's module":
        return (ROOT / "generated" / "quarter_car.py").read_text()
    if kind == "one line edited":
        return text.replace("\nNV = 1\n", "\nNV = 2\n", 1)
    raise AssertionError(kind)


@pytest.mark.parametrize("kind", ["truncated", "empty", "other text", "another vehicle's module",
                                  "one line edited"])
def test_a_damaged_cached_module_is_compiled_again_with_a_warning(cache, kind):
    damaged = _py_damage(kind, cache.text)
    assert damaged != cache.text
    cache.file.write_text(damaged)
    with pytest.warns(CacheRepairWarning, match="is damaged .*compiling it again"):
        res = run()
    assert cache.file.read_text() == cache.text
    assert res.complete
    assert np.array_equal(res.dataset["bridge_displacement"].values, cache.ref)


def test_an_undamaged_cache_gives_no_warning(cache):
    with warnings.catch_warnings():
        warnings.simplefilter("error", CacheRepairWarning)
        res = run()
    assert np.array_equal(res.dataset["bridge_displacement"].values, cache.ref)


# -- numba's cache files ------------------------------------------------------------------------

def _kernel_files(cache, kernel: str) -> tuple[Path, list[Path]]:
    (index,) = cache.pycache.glob(f"{cache.file.stem}.{kernel}-*.nbi")
    data = sorted(cache.pycache.glob(f"{index.name[:-4]}.*.nbc"))
    assert data, f"no data file of {kernel}"
    return index, data


def _damage(cache, kernel: str, kind: str) -> None:
    """Damage numba's cache of one kernel of the cached module: ``kind`` is ``<file>-<how>``."""
    index, data = _kernel_files(cache, kernel)
    which, how = kind.split("-", 1)
    target = index if which == "nbi" else data[0]
    raw = target.read_bytes()
    if how == "empty":
        target.write_bytes(b"")
    elif how == "truncated":
        target.write_bytes(raw[: len(raw) // 2])
    elif how == "garbage":
        target.write_bytes(np.random.default_rng(7).bytes(len(raw)))
    elif how == "other kernel":         # a valid data file, of another kernel of the module
        shutil.copy(_kernel_files(cache, "_positions")[1][0], target)
    else:
        raise AssertionError(kind)


@pytest.fixture()
def scratch_pycache(cache):
    """numba's cache folder of the cached module, put back as it was after the test."""
    keep = cache.root / "pycache-backup"
    shutil.rmtree(keep, ignore_errors=True)
    shutil.copytree(cache.pycache, keep)
    yield cache.pycache
    shutil.rmtree(cache.pycache)
    shutil.copytree(keep, cache.pycache)


def _fresh_module(cache):
    """The cached module run anew: kernels with no compiled code in this process, so their
    first call loads from numba's cache files."""
    sys.modules.pop(cache.name, None)
    return load_verified(cache.name, cache.file, cache.file.read_text())


NUMBA_DAMAGE = ["nbi-empty", "nbi-truncated", "nbi-garbage", "nbc-empty", "nbc-truncated",
                "nbc-garbage"]


@pytest.mark.parametrize("kind", NUMBA_DAMAGE + ["nbc-other kernel"])
def test_numba_cache_damage_is_found_and_the_files_removed(cache, scratch_pycache, kind):
    run()                                       # the module loaded, its cache files all there
    _damage(cache, "_static_forces", kind)
    module = _fresh_module(cache)
    p = np.asarray(module.PARAM_DEFAULTS, dtype=float)
    if kind in NUMBA_DAMAGE:
        # numba on its own: the first call of the kernel fails (and would on every run)
        with pytest.raises(Exception) as info:
            module._static_forces(p)
        assert type(info.value).__name__ in ("EOFError", "UnpicklingError"), info.value
        module = _fresh_module(cache)
    with pytest.warns(CacheRepairWarning, match=r"numba's cache of vehicle module .* damaged "
                                                r"\(_static_forces"):
        assert repair_numba_cache(module)
    assert not list(scratch_pycache.glob(f"{cache.file.stem}.*.nbi"))
    assert not list(scratch_pycache.glob(f"{cache.file.stem}.*.nbc"))
    with warnings.catch_warnings():
        warnings.simplefilter("error", CacheRepairWarning)
        assert not repair_numba_cache(module)   # nothing left to repair


def test_a_healthy_numba_cache_is_left_alone(cache):
    run()
    before = sorted(p.name for p in cache.pycache.iterdir())
    module = _fresh_module(cache)
    with warnings.catch_warnings():
        warnings.simplefilter("error", CacheRepairWarning)
        assert not repair_numba_cache(module)
    assert sorted(p.name for p in cache.pycache.iterdir()) == before


def test_the_next_run_of_a_damaged_numba_cache_warns_and_is_right(cache, scratch_pycache,
                                                                  tmp_path):
    """Through the command line, in a new process (numba loads every kernel from disk): every
    kind of damage at once, one kernel each; the run warns, succeeds and gives the undamaged
    results; the run after it finds nothing to repair."""
    run()
    # the other kernel's data is copied first, while it is intact
    kinds = {"contact_forces": "nbc-other kernel", "_full_values": "nbi-empty",
             "_contact_values": "nbi-truncated", "_static_forces": "nbi-garbage",
             "_positions": "nbc-empty", "stamp": "nbc-truncated", "stamp_many": "nbc-garbage"}
    for kernel, kind in kinds.items():
        _damage(cache, kernel, kind)
    path = tmp_path / "scenario.yaml"
    path.write_text(json.dumps(scenario()))
    env = dict(os.environ, VBGEN_CACHE_DIR=str(cache.root))
    for attempt in ("damaged", "repaired"):
        out = tmp_path / f"out-{attempt}"
        proc = subprocess.run([sys.executable, "-m", "vbgen", "simulate", str(path), "-o",
                               str(out), "--no-progress"], env=env, capture_output=True,
                              text=True, timeout=900, stdin=subprocess.DEVNULL)
        assert proc.returncode == 0, proc.stderr
        assert "Traceback" not in proc.stderr
        warned = "warning: numba's cache of vehicle module" in proc.stderr
        assert warned == (attempt == "damaged"), proc.stderr
        summary = json.loads((out / "summary.json").read_text())
        assert summary["outputs"]["midspan"]["max_abs"] == pytest.approx(cache.ref_max,
                                                                         rel=1e-12)


def test_numba_damage_of_a_module_loaded_by_module_is_repaired_too(cache, tmp_path):
    """The same check for ``module:`` (here a module of a named folder, so that the test does
    not touch the shared cache of generated/)."""
    mods = tmp_path / "mods"
    mods.mkdir()
    shutil.copy(ROOT / "generated" / "sprung_mass.py", mods / "damage_mass.py")
    veh = {"name": "mass", "module": {"name": "damage_mass", "path": "mods"}, "lane": "lane1",
           "start": 5.0, "speed_kmh": 100}
    sc = dict(scenario(), vehicles=[veh])
    load_scenario(sc, base_dir=tmp_path)        # its kernels compiled and cached
    (index,) = (mods / "__pycache__").glob("damage_mass._full_values-*.nbi")
    index.write_bytes(b"")
    with pytest.warns(CacheRepairWarning, match="damage_mass is damaged"):
        load_scenario(sc, base_dir=tmp_path)
    assert not index.exists()
