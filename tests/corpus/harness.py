"""Prepare the corpus once, run one case, and the share of clean errors over many.

Used by tests/test_bad_input_corpus.py (one test per case) and
benchmarks/reliability_share.py (the share of clean errors, by kind and class).
"""

from __future__ import annotations

import shutil
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

from .cases import CASES, Case
from .runner import Outcome, changes, judge, run_cli, run_in_child, snapshot
from .workspace import build_template

#: The environment of every run: the cache of compiled vehicles in the case's own folder,
#: matplotlib without a display; limits as shipped (never lifted).
UNSET = ("VBGEN_LIFT_LIMITS",)


def preload() -> None:
    """Import what the commands import, once, before forking: each forked case then starts
    with them loaded (a refused case costs milliseconds). Nothing here starts a thread."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot  # noqa: F401
    import sympy  # noqa: F401
    import xarray  # noqa: F401

    import vbgen.bridge  # noqa: F401
    import vbgen.cli
    import vbgen.road.lanes  # noqa: F401
    import vbgen.road.roughness  # noqa: F401
    import vbgen.study.casestudy  # noqa: F401
    import vbgen.study.scenario  # noqa: F401
    import vbgen.study.simulate  # noqa: F401
    import vbgen.study.sweep  # noqa: F401
    import vbgen.vehicle.compiler  # noqa: F401
    vbgen.cli.build_parser()
    _warm_numba()


def _warm_numba() -> None:
    """Initialise numba's CPU target once (its typing and lowering registries: about a second
    of every process that first loads a compiled kernel, from numba's cache or not). A forked
    case inherits it, and only loads its kernels. Compiles one serial kernel: no thread."""
    from numba import njit

    @njit(cache=False)
    def _one(x):
        return x + 1.0

    _one(1.0)


@dataclass(frozen=True)
class Prepared:
    """The valid workspace every case starts from, and a cache holding its compiled vehicle."""

    template: Path
    cache: Path


def env_for(cache: Path) -> dict[str, str]:
    return {"VBGEN_CACHE_DIR": str(cache), "MPLBACKEND": "Agg"}


def prepare(root: Path) -> Prepared:
    """Lay out the template under ``root`` and compile its vehicle into a cache there, by
    running the base scenario once (which must succeed: every case is one edit away from
    it). Raises RuntimeError with the run's stderr if it does not."""
    preload()
    template = build_template(root / "template")
    cache = root / "cache"
    scratch = root / "baseline"
    shutil.copytree(template, scratch)
    out = run_cli(["simulate", "scenario.yaml", "-o", "out", "--no-progress"], cwd=scratch,
                  env=env_for(cache), unset=UNSET, timeout=300)
    if out.code != 0:
        raise RuntimeError(f"the corpus's base scenario does not run (exit {out.code}, "
                           f"{out.killed or ''}):\n{out.stderr[-3000:]}")
    shutil.rmtree(scratch, ignore_errors=True)
    return Prepared(template, cache)


@dataclass
class Result:
    case: Case
    outcome: Outcome
    symptoms: list[str]

    @property
    def clean(self) -> bool:
        return not self.symptoms


def setup_case(case: Case, prepared: Prepared, folder: Path) -> tuple[Path, Path]:
    """Copy the template and the cache into ``folder`` and apply the case's edits; (the
    working folder, the cache folder)."""
    ws, cache = folder / "ws", folder / "cache"
    shutil.copytree(prepared.template, ws)
    shutil.copytree(prepared.cache, cache)
    for edit in case.edits:
        edit.apply(ws)
    return ws, cache


def run_case(case: Case, prepared: Prepared, folder: Path) -> Result:
    """Run one case in ``folder`` (a fresh, empty or missing folder) and judge it."""
    ws, cache = setup_case(case, prepared, folder)
    before = snapshot(ws)
    outcome = run_cli(list(case.argv), cwd=ws, env=env_for(cache), unset=UNSET,
                      timeout=case.timeout)
    written = changes(before, snapshot(ws))
    return Result(case, outcome, judge(outcome, case.names, written, case.forbid))


def run_python(fn, prepared: Prepared, folder: Path, timeout: float = 120) -> Outcome:
    """Call ``fn()`` (exit status) in a forked child in a fresh copy of the template."""
    ws = folder / "ws"
    cache = folder / "cache"
    shutil.copytree(prepared.template, ws)
    shutil.copytree(prepared.cache, cache)
    return run_in_child(fn, cwd=ws, env=env_for(cache), unset=UNSET, timeout=timeout)


def share_table(results: list[Result]) -> str:
    """Cases, clean errors and their share per input kind, per class, and in all."""
    lines = []
    for title, key in (("kind", lambda r: r.case.kind), ("class", lambda r: r.case.cls)):
        groups: dict[str, list[Result]] = defaultdict(list)
        for r in results:
            groups[key(r)].append(r)
        lines.append(f"{'by ' + title:<16} {'cases':>6} {'clean':>6} {'share':>7}")
        for name in sorted(groups):
            g = groups[name]
            n, c = len(g), sum(r.clean for r in g)
            lines.append(f"  {name:<14} {n:>6} {c:>6} {100.0 * c / n:>6.1f}%")
        lines.append("")
    n, c = len(results), sum(r.clean for r in results)
    share = 100.0 * c / n if n else 0.0
    lines.append(f"{'all':<16} {n:>6} {c:>6} {share:>6.1f}%")
    return "\n".join(lines)


__all__ = ["CASES", "Case", "Prepared", "Result", "prepare", "preload", "run_case",
           "run_python", "setup_case", "share_table"]
