"""The bad-input corpus: every hostile input must give a clean error.

For each case of tests/corpus/cases.py (one edit to a valid base input, or a bad argument),
``vbgen.cli.main(argv)`` must return exit status 2, print no traceback, name the bad file or
argument in stderr, and write nothing (the working folder left exactly as it was). A run that
reports a wrong answer as complete is the worst failure. Each case runs in a forked copy of
this process (tests/corpus/runner.py): in-process speed, with a 60 s limit that also stops a
hang in compiled code and an address-space limit that turns a size bomb into a MemoryError of
that copy alone. The working folder and VBGEN_CACHE_DIR are in the case's tmp_path; the
compiled base vehicle is made once per session and copied into each case's cache.

``python benchmarks/reliability_share.py`` runs the same corpus and prints the share of clean
errors by input kind and by class.
"""

from __future__ import annotations

import pytest

from corpus.harness import CASES, prepare, run_case, run_python

# Python ≥ 3.12 warns about os.fork() in a process with threads (BLAS keeps a pool); each
# case's copy only calls vbgen.cli.main and exits.
pytestmark = pytest.mark.filterwarnings("ignore:This process .* is multi-threaded:DeprecationWarning")


@pytest.fixture(scope="session")
def prepared(tmp_path_factory):
    return prepare(tmp_path_factory.mktemp("corpus"))


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_bad_input_gives_a_clean_error(case, prepared, tmp_path):
    result = run_case(case, prepared, tmp_path)
    if result.symptoms:
        out = result.outcome
        pytest.fail(f"{'; '.join(result.symptoms)}\n"
                    f"case {case.id} ({case.kind}/{case.cls}): vbgen {' '.join(map(repr, case.argv))}\n"
                    f"edits: {'; '.join(e.what for e in case.edits) or 'none'}\n"
                    f"--- stderr (end) ---\n{out.stderr[-2500:]}\n"
                    f"--- stdout (end) ---\n{out.stdout[-800:]}", pytrace=False)


def test_corpus_is_large_and_spread():
    kinds = {c.kind for c in CASES}
    assert len(CASES) >= 150
    assert {"vehicle", "bridge", "matrix_market", "scenario", "sweep", "casestudy",
            "roughness", "cli"} <= kinds


# ---- the base inputs are valid: each case is one mistake away from a run that works ------------

def _cli(*argv):
    def fn():
        from vbgen.cli import main
        return main(list(argv))
    return fn


def _load_sweep():
    from vbgen.study.scenario import load_scenario
    from vbgen.study.sweep import expand, load_sweep
    spec = load_sweep("sweep.yaml")
    for run in expand(spec):
        load_scenario(run.scenario, base_dir=spec.base_dir)
    return 0


def _load_study():
    from vbgen.study.casestudy import load_study
    load_study("study.yaml")
    return 0


BASELINES = {
    "compile-sprung-mass": _cli("compile", "sprung_mass.yaml", "-o", "gen"),
    "compile-half-car": _cli("compile", "half_car.yaml", "-o", "gen"),
    "modes-bridge": _cli("modes", "bridge.yaml", "-n", "3"),
    "modes-bridge3d": _cli("modes", "bridge3d.yaml", "-n", "3"),
    "modes-mtx": _cli("modes", "mtx/bridge.yaml", "-n", "3"),
    "simulate": _cli("simulate", "scenario.yaml", "-o", "out", "--no-progress"),
    "roughness-file": _cli("roughness", "road.yaml", "-o", "out"),
    "roughness-options": _cli("roughness", "--class", "B", "-o", "out"),
    "sweep-loads": _load_sweep,
    "casestudy-loads": _load_study,
}


@pytest.mark.parametrize("name", list(BASELINES))
def test_base_input_is_valid(name, prepared, tmp_path):
    out = run_python(BASELINES[name], prepared, tmp_path)
    assert out.code == 0 and not out.killed, (out.code, out.killed, out.stderr[-2000:])
