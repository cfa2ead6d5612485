"""Unilateral tyre contact benchmark (issue 16; figures in docs/performance.md, "Unilateral
tyre contact").

    python benchmarks/unilateral_bench.py            # 15 pairs per case, ≈ 2 min on 2 cores
    python benchmarks/unilateral_bench.py --repeat 1 # one pair per case

Two shipped examples, each run with ``contact: linear`` and ``contact: unilateral`` alternately
(``--repeat`` pairs, every other one unilateral first; the ratio of the minima and the
median of the pairs' ratios reported; under Wilson-θ and Newmark), the time loop only
(``summary["timers"]["loop"]``: the solver's set-up, the steps and the record):

* no separation: examples/truck_3d_beam (tractor–trailer, ISO class A, 60 km/h) and
  examples/sprung_mass_beam: the cost ratio unilateral / linear (target ≤ 1.1), and the
  cost of one step of each on the same state (:func:`step_costs`), whose difference over the
  linear run's loop time per step is the ratio's excess without the machine's drift;
* hopping: examples/truck_3d_beam on an ISO class E road (the same seed) at 80 km/h, where
  tyres leave the road: the unilateral run's solves (step solves + the repeated ones), its
  loop time per solve, and the cost of a repeated solve against a step that settles at once.
"""

from __future__ import annotations

import argparse
import os
import statistics
import warnings
from pathlib import Path

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import yaml                                                       # noqa: E402

from vbgen import simulate                                        # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def scenario(example: str, **changes) -> tuple[dict, Path]:
    """The example's scenario as a dict (and its folder), with ``changes`` merged in."""
    base = ROOT / "examples" / example
    data = yaml.safe_load((base / "scenario.yaml").read_text())
    for key, value in changes.items():
        if isinstance(value, dict) and isinstance(data.get(key), dict):
            data[key] = {**data[key], **value}
        else:
            data[key] = value
    data["static_run"] = False
    return data, base


def one(data: dict, base: Path, contact: str):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = simulate({**data, "contact": contact}, base_dir=base, progress=False)
    return res.summary


def pairs(data, base, repeat: int):
    """``repeat`` pairs of (linear, unilateral) loop times; every other pair runs the
    unilateral model first, so a drift of the machine's speed falls on both alike."""
    lin, uni, last = [], [], None
    for k in range(repeat):
        if k % 2:
            b = one(data, base, "unilateral")
            a = one(data, base, "linear")
        else:
            a = one(data, base, "linear")
            b = one(data, base, "unilateral")
        lin.append(a["timers"]["loop"])
        uni.append(b["timers"]["loop"])
        last = (a, b)
    return lin, uni, last


def step_costs(data: dict, base: Path, rounds: int = 30, number: int = 1000) -> tuple[float, float]:
    """µs per step of the linear step (the compiled step, the integrator's update and the
    record's contact forces) and of the unilateral step (the same with the contact check),
    both from one state of the run (its
    step 700), alternated ``rounds`` times in blocks of ``number`` calls; the minima. The
    run-level ratios above drift with the machine's speed; this one does not."""
    import timeit

    from vbgen.coupled import contact
    from vbgen.coupled.coupling import RunLog, _forces_recorder
    from vbgen.solve.integrators import State

    grab = {}
    original = contact.UnilateralContact.step

    def capture(self, loop, step, plan, state, hM, hC, hK):
        if step == 700:
            grab["args"] = (self, loop, step, plan, state, hM.copy(), hC.copy(), hK.copy())
        return original(self, loop, step, plan, state, hM, hC, hK)

    contact.UnilateralContact.step = capture
    try:
        one(data, base, "unilateral")
    finally:
        contact.UnilateralContact.step = original
    uni, loop, step, plan, state, hM, hC, hK = grab["args"]
    integ = loop.integ
    t1 = loop.t0 + (step + 1) * integ.dt
    t_next = integ.plan(t1).t_eval
    # the record's contact forces are part of both: a Newmark check computes them in the step
    # (the record reuses them), a linear step leaves them to the record
    record_linear = _forces_recorder(loop.system, loop.fleets, RunLog(), None, None)
    record_unilateral = _forces_recorder(loop.system, loop.fleets, RunLog(), None, uni)

    def linear():
        x = loop.fast_step(step, plan, hM, hC, hK)[0]
        new = integ.update(state, x)
        return record_linear(State(t1, new.u, new.v, new.a), t_next)

    def unilateral():
        return record_unilateral(original(uni, loop, step, plan, state, hM, hC, hK)[0], t_next)

    best = {linear: float("inf"), unilateral: float("inf")}
    for _ in range(rounds):
        for fn in best:
            best[fn] = min(best[fn], timeit.timeit(fn, number=number) / number * 1e6)
    return best[linear], best[unilateral]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=15)
    args = ap.parse_args()
    one(*scenario("sprung_mass_beam"), "unilateral")   # compile and warm every kernel first
    cases = [("truck_3d_beam", "wilson"), ("sprung_mass_beam", "wilson"),
             ("truck_3d_beam", "newmark"), ("sprung_mass_beam", "newmark")]
    print("| case | integrator | steps | linear loop, min (s) | unilateral loop, min (s) | "
          "ratio of the minima | median of the pairs' ratios | separations | linear step (µs) "
          "| unilateral step (µs) | step difference (µs) | difference / linear loop step |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name, method in cases:
        data, base = scenario(name)
        if method == "newmark":     # the example's own dt, if it gives one
            data["integrator"] = {"method": "newmark",
                                  **{k: v for k, v in data["integrator"].items() if k == "dt"}}
        lin, uni, (a, b) = pairs(data, base, args.repeat)
        # the minimum over the pairs is the least disturbed run of each (a shared machine only
        # ever adds time); the medians beside it
        pair_ratio = statistics.median(u / v for u, v in zip(uni, lin))
        s_lin, s_uni = step_costs(data, base)
        per_step = min(lin) / b["steps"] * 1e6      # the linear run's loop time per step
        print(f"| {name} | {method} | {b['steps']} | {min(lin):.4f} | {min(uni):.4f} | "
              f"{min(uni) / min(lin):.3f} | {pair_ratio:.3f} | {b['contact']['separations']} | "
              f"{s_lin:.1f} | {s_uni:.1f} | {s_uni - s_lin:.1f} | "
              f"{(s_uni - s_lin) / per_step:.3f} |")
    data, base = scenario("truck_3d_beam", roughness={"class": "E"},
                          vehicles=[{**yaml.safe_load((ROOT / "examples" / "truck_3d_beam" /
                                                        "scenario.yaml").read_text())
                                     ["vehicles"][0], "speed_kmh": 80}])
    lin, uni, (a, b) = pairs(data, base, args.repeat)
    c = b["contact"]
    steps = b["steps"]
    solves = round(c["iterations"]["mean"] * steps)
    tl, tu = statistics.median(lin), statistics.median(uni)
    print()
    print("| hopping case | steps | separations | landings | longest flight (s) | largest landing "
          "force (kN) | solves | iterations max / mean | linear loop (s) | unilateral loop (s)"
          " | per step, linear (ms) | per solve, unilateral (ms) | per repeated solve (ms) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    extra = solves - steps
    per_extra = (tu - tl) / extra * 1e3 if extra else float("nan")
    print(f"| truck_3d_beam, class E, 80 km/h | {steps} | {c['separations']} | {c['landings']} | "
          f"{c['longest_flight_s']:.4f} | {c['largest_landing_force_N'] / 1e3:.1f} | {solves} | "
          f"{c['iterations']['max']} / {c['iterations']['mean']:.4f} | {tl:.3f} | {tu:.3f} | "
          f"{tl / steps * 1e3:.3f} | {tu / solves * 1e3:.3f} | {per_extra:.3f} |")


if __name__ == "__main__":
    main()
