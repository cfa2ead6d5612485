"""Force-output benchmark: what section forces and envelopes add to a step of the case-study run
(docs/section-forces.md; figures in docs/performance.md, "Force outputs: section forces and
envelopes").

    python benchmarks/force_outputs_bench.py [--steps 1800] [--repeat 7] [--numba-threads N]
                                             [--per-element 2] [--shift 350]

On the case-study model (examples/ting_kau/scenario.yaml: the Ting Kau-like bridge, 3150 free
DOFs, five tractor-trailers on lane 2, Wilson-θ, dt 0.02 s, the fast solver, the static
companion on), with the vehicles started ``--shift`` m further along the lane (default 350 m:
all five on the deck from the first step, passing point A), three variants of the scenario's
outputs, each built from a copy of the scenario with ``outputs`` replaced:

(a) the original outputs only: points A and B, truck1's tractor.z, the contact forces;
(b) (a) + twelve section-force stations (My and Vz) on the loaded carriageway's three girder
    lines GNC, GNI, GNO at points A and B and 6 m past them, and three vertical reactions
    (27 quantities);
(c) (a) + an envelope along girder line GNC (uz, My, Vz at ``--per-element`` stations per
    element: 415 stations, 1245 quantities at the default 2).

Time per step of each, from a run of ``--steps`` steps minus a run of a third of them, over the
extra steps: the time loop's own step timers (``summary["timers"]``: blocks + rhs + solve +
update + record, everything a step does and no set-up), the ``record`` timer alone (output rows,
contact forces, static companion, force outputs) and, as a cross-check, simulate's ``loop``
timer (which holds the solver's set-up, the factorisation: the differencing removes it on
average but keeps its run-to-run noise). The variants alternate within every repeat (in a
rotating order); the medians are reported with the spread (min–max) and every repeat's ratios:
the machine is shared.

Targets (the issue): (b)/(a) ≤ 1.10, (c)/(a) ≤ 1.30.

Numba's threads: the case-study step overlaps the bridge's and the vehicles' parts on two
threads; on a machine whose two cores are taken by other jobs that step can be many times
slower (its threads wait for each other), which swamps every figure here. One thread (the
default) takes the serial step (the same arithmetic in turn), the stable denominator on a busy
machine; ``--numba-threads 0`` leaves numba's default.
"""

from __future__ import annotations

import argparse
import copy
import os
import sys
import time
import warnings
from pathlib import Path

# One BLAS thread unless the caller says otherwise, as the time loop itself runs (simulate
# limits it there); here it also covers the set-up's multi-column solves.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))
EX = ROOT / "examples" / "ting_kau"

#: The case study's original outputs (scenario.yaml's may have been extended since).
ORIGINAL_OUTPUTS = ("points", "vehicle", "contact_forces")


def variants(scen: dict, shift: float, per_element: int) -> dict[str, dict]:
    """The three scenario dicts (a), (b), (c), vehicles moved ``shift`` m along the lane."""
    base = copy.deepcopy(scen)
    base["outputs"] = {k: copy.deepcopy(scen["outputs"][k]) for k in ORIGINAL_OUTPUTS
                       if k in scen["outputs"]}
    for v in base["vehicles"]:
        v["start"] += shift
    b = copy.deepcopy(base)
    # points A and B: deck stations x = 351 m and 812.5 m (girder nodes), each with a station
    # 6 m past it (inside an element), on the three girders of the loaded carriageway
    b["outputs"]["sections"] = [
        {"name": f"{p}{k}_{line}", "line": line, "x": x + 6.0 * k, "components": ["My", "Vz"]}
        for p, x in (("A", 351.0), ("B", 812.5)) for line in ("GNC", "GNI", "GNO")
        for k in (0, 1)]
    b["outputs"]["reactions"] = [
        {"name": "end0_N", "node": "DNC000", "components": ["Fz"]},
        {"name": "end1_N", "node": "DNC207", "components": ["Fz"]},
        {"name": "base_T1", "node": "T1_00", "components": ["Fz"]}]
    c = copy.deepcopy(base)
    c["outputs"]["envelopes"] = [{"name": "deck", "line": "GNC", "components": ["uz", "My", "Vz"],
                                  "per_element": per_element}]
    return {"a": base, "b": b, "c": c}


#: The time loop's own timers of a step (simulate's summary): the vehicles' blocks, the
#: integrator history and the bridge's products, the solve, the update, the recording.
STEP_TIMERS = ("blocks", "rhs", "solve", "update", "record")


def run(scen: dict, steps: int):
    """One run of ``steps`` steps: (the step timers' sum, the loop timer, the record timer,
    steps done, results)."""
    import vbgen

    sc = copy.deepcopy(scen)
    sc["end"] = {"time": steps * sc["integrator"]["dt"]}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")     # the coarse-step warning of the case study's dt
        res = vbgen.simulate(sc, base_dir=EX, progress=False)
    tm = res.summary["timers"]
    return sum(tm[k] for k in STEP_TIMERS), tm["loop"], tm["record"], res.summary["steps"], res


def step_time(scen: dict, n: int):
    """Seconds per step (the step timers, the loop timer, the record timer) from the runs of n
    and n // 3 steps, differenced: what every step costs, without the set-up."""
    short = run(scen, max(n // 3, 1))
    long = run(scen, n)
    d = max(long[3] - short[3], 1)
    return tuple((b - a) / d for a, b in zip(short[:3], long[:3])) + (long[4],)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=1800, help="steps of the long run (the short: a third)")
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--shift", type=float, default=350.0, help="m added to every vehicle's start")
    ap.add_argument("--per-element", type=int, default=2, help="envelope stations per element")
    ap.add_argument("--numba-threads", type=int, default=1,
                    help="numba's threads (0: its default); see the module's docstring")
    args = ap.parse_args(argv)

    import numba

    from vbgen.yamlio import load_yaml

    if args.numba_threads:
        numba.set_num_threads(args.numba_threads)
    scen = load_yaml(EX / "scenario.yaml").plain()
    var = variants(scen, args.shift, args.per_element)
    t0 = time.perf_counter()
    info = {}
    for name, sc in var.items():        # warm-up: kernels compiled or loaded, the model cached
        res = run(sc, 20)[4]
        ds = res.dataset
        info[name] = (ds.sizes.get("force_output", 0), ds.sizes.get("deck_station", 0),
                      res.summary["timers"]["setup"])
    print(f"case-study model, {len(scen['vehicles'])} vehicles started {args.shift:g} m further on; "
          f"numba threads {numba.get_num_threads()}; runs of {args.steps} and {args.steps // 3} "
          f"steps, {args.repeat} repeats (warm-up {time.perf_counter() - t0:.1f} s)")
    for name, (nq, nst, setup) in info.items():
        extra = f", envelope of {nst} stations × 3 components" if nst else ""
        print(f"  ({name}) {nq} force quantities{extra}; simulate set-up {setup:.2f} s")
    names = list(var)
    steps: dict[str, list] = {k: [] for k in names}
    loops: dict[str, list] = {k: [] for k in names}
    recs: dict[str, list] = {k: [] for k in names}
    overlapped = {}
    t0 = time.perf_counter()
    for rep in range(args.repeat):
        order = names[rep % 3:] + names[:rep % 3]
        for name in order:
            st, lp, rec, res = step_time(var[name], args.steps)
            steps[name].append(st)
            loops[name].append(lp)
            recs[name].append(rec)
            overlapped[name] = res.summary["timers"].get("overlapped_steps", 0)
        print(f"  repeat {rep + 1} (order {''.join(order)}): step " + ", ".join(
            f"({k}) {1e3 * steps[k][-1]:.3f}" for k in names) + " ms; recording " + ", ".join(
            f"({k}) {1e3 * recs[k][-1]:.3f}" for k in names) + " ms", flush=True)
    print(f"measured in {time.perf_counter() - t0:.1f} s; overlapped steps of the long runs: "
          + ", ".join(f"({k}) {overlapped[k]}" for k in names)
          + (" (on one numba thread their two parts run in turn)"
             if numba.get_num_threads() == 1 else ""))
    print()

    def med(x):
        return float(np.median(x))

    def spread(x):
        return f"{1e3 * min(x):.3f}–{1e3 * max(x):.3f}"

    print("| variant | step (ms) | min–max | of which recording (ms) | min–max | loop timer per "
          "step (ms) | min–max |")
    print("|---|---|---|---|---|---|---|")
    for k in names:
        print(f"| ({k}) | {1e3 * med(steps[k]):.3f} | {spread(steps[k])} | {1e3 * med(recs[k]):.3f} | "
              f"{spread(recs[k])} | {1e3 * med(loops[k]):.3f} | {spread(loops[k])} |")
    print()
    print("step: the time loop's step timers (" + " + ".join(STEP_TIMERS) + "); loop: "
          "simulate's loop timer, whose solver set-up the differencing leaves as noise")
    for k, target in (("b", 1.10), ("c", 1.30)):
        ratio = med(steps[k]) / med(steps["a"])
        pairs = [x / y for x, y in zip(steps[k], steps["a"])]
        extra = [x - y for x, y in zip(recs[k], recs["a"])]
        by_rec = 1.0 + med(extra) / med(steps["a"])
        lp = med(loops[k]) / med(loops["a"])
        print(f"({k})/(a) = {ratio:.3f} (medians of the steps; target ≤ {target:.2f}: "
              f"{'met' if ratio <= target else 'NOT met'}); per repeat "
              + ", ".join(f"{x:.3f}" for x in pairs)
              + f"; the recording's extra {1e3 * med(extra):.3f} ms per step "
              f"({1e3 * min(extra):.3f}–{1e3 * max(extra):.3f}) over (a)'s step: {by_rec:.3f}; "
              f"loop timers {lp:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
