"""Coupled-solver benchmark: fast solver (b) against the reference (a), and against a bridge-alone
Wilson-θ step with the same factorisation (issue 4, "Performance"; figures in docs/performance.md).

    python benchmarks/solve_bench.py            # all cases (≈ 2–4 min on 2 cores)
    python benchmarks/solve_bench.py --quick    # the two small cases only

Cases: the verification beam (Yang & Yau sprung mass, 2D, 20 elements), the tractor–trailer on the
3D beam (examples/truck_3d_beam), and a generated grillage deck of ≈10 000 DOFs (five girders,
cross beams at every station, continuous over 17 spans) carrying five tractor–trailers at 10 m
gaps. For each, side by side in one run:

* ceiling = (t_factor + t_solve) / t_solve of the bridge's effective matrix A_b (SuperLU): what
  re-factorising every step costs against one solve with a fixed factorisation;
* measured speed-up = step time of (a) / step time of (b), and its share of the ceiling
  (target ≥ 80 %);
* coupled step (b) / bridge-alone Wilson-θ step (same factorisation, same rhs products)
  (target ≤ 1.5); where (b) runs the bridge's and the vehicles' parts of its step on two
  threads (a large bridge), also (b) on one thread;
* share of the step spent in the generated stamp kernels.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
import warnings
from pathlib import Path

# One BLAS thread unless the caller says otherwise: the per-step dense work is small (≤ a few
# hundred rows), where a multi-threaded BLAS on 2 shared cores is 5–10× slower, not faster.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numba                                                     # noqa: E402
import numpy as np                                               # noqa: E402
import scipy.sparse.linalg as spla                               # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

from vbgen.coupled.coupling import CoupledSystem, run            # noqa: E402
from vbgen.solve.integrators import HistoryProducts, State     # noqa: E402
from vbgen.study.scenario import load_scenario                 # noqa: E402
from vbgen.solve.solvers import make_solver                    # noqa: E402
from vbgen.solve.sparse_lu import SparseLU                     # noqa: E402


def grillage_yaml(n_girders=5, n_st=334, dx=2.0, span_every=20, spacing=2.5) -> str:
    """A continuous multi-girder grillage deck: 6 DOFs per node, ≈ 6·n_girders·n_st DOFs.
    Girder g's nodes are numbered g·stride + 1 … g·stride + n_st."""
    L = dx * (n_st - 1)
    stride = max(10000, 10 ** len(str(n_st)))
    lines = ["name: grillage_10k", "dimension: 3", "mass_matrix: consistent",
             "materials:", "  concrete: {E: 3.5e10, nu: 0.2, density: 2500.0}",
             "sections:",
             "  girder: {material: concrete, A: 1.2, Iy: 0.6, Iz: 2.0, J: 0.2, mass_per_length: 3200.0, polar_mass_per_length: 2.0e3}",
             "  cross: {material: concrete, A: 0.3, Iy: 0.02, Iz: 0.05, J: 0.01, mass_per_length: 100.0, polar_mass_per_length: 10.0}",
             "nodes:"]
    y0 = -spacing * (n_girders - 1) / 2
    for g in range(n_girders):
        y = y0 + g * spacing
        lines.append(f"  - {{id_range: [{g * stride + 1}, {g * stride + n_st}], from: [0.0, {y}, 0.0], to: [{L}, {y}, 0.0]}}")
    lines.append("elements:")
    for g in range(n_girders):
        lines.append(f"  - {{id: g{g}, type: beam, chain: [{g * stride + 1}, {g * stride + n_st}], section: girder, deck: true}}")
    for i in range(1, n_st + 1):
        ids = ", ".join(str(g * stride + i) for g in range(n_girders))
        lines.append(f"  - {{id: x{i}, type: beam, nodes: [{ids}], section: cross, orientation: [1.0, 0.0, 0.0]}}")
    lines.append("supports:")
    for i in range(1, n_st + 1, span_every):
        for g in range(n_girders):
            fix = "[ux, uy, uz]" if i == 1 else "[uy, uz]"
            lines.append(f"  - {{node: {g * stride + i}, fix: {fix}}}")
    mid = n_girders // 2
    lines += ["damping: {frequencies: [1.0, 20.0], ratios: [0.02, 0.02]}", "lanes:",
              f"  - {{name: lane1, chain: [{mid * stride + 1}, {mid * stride + n_st}], offset: 1.0, direction: 1, approach: 30.0, exit: 30.0, overhang: 3.0}}"]
    return "\n".join(lines) + "\n"


def scenario_for(bridge: str, vehicles: list[dict], dt: float, n_steps: int, roughness=None):
    sc = {"bridge": bridge, "vehicles": vehicles, "integrator": {"method": "wilson", "dt": dt},
          "end": {"time": dt * n_steps}, "bridge_modes": 0, "static_run": False}
    if roughness:
        sc["roughness"] = roughness
    return sc


def bridge_alone_step(br, integ, factor, n: int, load, products=None) -> float:
    """Seconds per bridge-alone step of ``integ`` (history, M·hM + C·hC, + load, one solve with
    ``factor``, update): the difference of a run of n steps and one of n // 3 steps, over the
    extra steps, timed like the coupled step's loop."""
    products = products or HistoryProducts(br.M, br.C)   # as the coupled loop forms them
    # the right-hand side, the forward half and x in reused buffers, as the coupled step keeps
    # its own (fresh 80 kB arrays per step cost page faults in some heap states, which would
    # slow this loop and flatter the ratio)
    rb, c, x = np.empty(br.ndof), np.empty(br.ndof), np.empty(br.ndof)
    walls = []
    for steps in (max(n // 3, 1), n):
        st = State(0.0, np.zeros(br.ndof), np.zeros(br.ndof), np.zeros(br.ndof))
        t0 = time.perf_counter()
        for _ in range(steps):
            hM, hC, _ = integ.history(st)
            products(hM, hC, out=rb)
            rb += load
            factor.solve(rb, out=x, work=c)
            st = integ.update(st, x)
        walls.append(time.perf_counter() - t0)
    return (walls[1] - walls[0]) / max(n - max(n // 3, 1), 1)


def measure(sc_dict, base, n_ref, n_fast):
    """Per-step times of (a) and (b) (whole time loop), the bridge-alone step, the ceiling and
    the kernel share."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sc = load_scenario(sc_dict, base_dir=base)
    br = sc.bridge
    integ = sc.integrator
    out = {"ndof": br.ndof, "nveh": len(sc.vehicles), "nv": sum(v.nv for v in sc.vehicles)}
    # ceiling of the effective matrix
    A = (integ.coefficients[0] * br.M + integ.coefficients[1] * br.C + br.K).tocsc()
    rhs = np.random.default_rng(0).normal(size=br.ndof)
    tf = []
    for _ in range(3):
        t0 = time.perf_counter()
        lu = spla.splu(A)
        tf.append(time.perf_counter() - t0)
    ts = []
    for _ in range(20):
        t0 = time.perf_counter()
        lu.solve(rhs)
        ts.append(time.perf_counter() - t0)
    t_factor, t_solve = min(tf), float(np.median(ts))
    out["ceiling"] = (t_factor + t_solve) / t_solve
    out["t_factor"], out["t_solve"] = t_factor, t_solve
    # the stricter ceiling: the same re-factorisation against vbgen's own whole solve (the
    # compiled triangular solves over the symmetric-mode factors that solver (b) uses)
    own = SparseLU(A)
    own.solve(rhs)
    ts = []
    for _ in range(20):
        t0 = time.perf_counter()
        own.solve(rhs)
        ts.append(time.perf_counter() - t0)
    out["t_solve_own"] = float(np.median(ts))
    out["ceiling_own"] = (t_factor + out["t_solve_own"]) / out["t_solve_own"]

    def step_time(solver_name, n, compiled_step=True):
        """Wall time per step of the whole time loop (`run`'s ``loop`` timer: everything a
        step does, the solver's set-up excluded, whose run-to-run spread would swamp the
        per-step figure of a short run): the difference of a run of n steps and one of n // 3
        steps, over the extra steps."""
        walls = []
        for steps in (max(n // 3, 1), n):
            system = CoupledSystem(br.M, br.C, br.K, sc.vehicles)
            for v in sc.vehicles:
                v.kernel_time = 0.0
            solver = make_solver(solver_name)
            log = run(system, integ, solver, steps, compiled_step=compiled_step)
            walls.append((log.timers["loop"], log.steps_done))
        (w1, s1), (w2, s2) = walls
        per = (w2 - w1) / max(s2 - s1, 1)
        t = log.timers
        out[f"{solver_name}_loop"] = {k: t[k] / max(log.steps_done, 1)
                                      for k in ("blocks", "rhs", "solve", "update")}
        out[f"{solver_name}_compiled_steps"] = t["compiled_steps"]
        out[f"{solver_name}_overlapped_steps"] = t["overlapped_steps"]
        return per, t["kernel"] / max(log.steps_done, 1), solver
    for staged in (False, True):       # warm-up (numba) of both paths, vehicles on the deck
        run(CoupledSystem(br.M, br.C, br.K, sc.vehicles), integ, make_solver("fast"), 3,
            compiled_step=not staged)
    # bridge-alone Wilson-θ step with the same factorisation (history, M·hM + C·hC, solve,
    # update), timed like the coupled step: the difference of two run lengths
    products = HistoryProducts(br.M, br.C)      # as the coupled loop forms M·hM + C·hC
    P = rhs * 1e3

    def alone_time(factor, n):
        return bridge_alone_step(br, integ, factor, n, P, products)

    out["t_ref"], _, _ = step_time("reference", n_ref)
    # (b) and the bridge alone alternately, three times each: the medians are reported, and
    # every pair's ratio (the machine is shared, so single figures move by ±10 %)
    fast_t, alone_t, kerns = [], [], []
    for _ in range(3):
        t, kern, fast = step_time("fast", n_fast)
        fast_t.append(t)
        kerns.append(kern)
        alone_t.append(alone_time(fast.factor, n_fast))
    out["t_fast"] = float(np.median(fast_t))
    out["t_alone"] = float(np.median(alone_t))
    out["pair_ratios"] = [f / a for f, a in zip(fast_t, alone_t)]
    kern = float(np.median(kerns))
    loop = out["fast_loop"]
    out["compiled"] = out["fast_compiled_steps"]
    out["overlapped"] = out["fast_overlapped_steps"]
    # the same (b) run on one thread: where the step overlaps the bridge's and the vehicles'
    # parts, this is what it costs without the second core (the same arithmetic, in turn)
    threads = numba.get_num_threads()
    out["t_fast_1"] = None
    if out["overlapped"]:
        numba.set_num_threads(1)
        try:
            out["t_fast_1"], _, _ = step_time("fast", n_fast)
        finally:
            numba.set_num_threads(threads)
    # the same run stage by stage (compiled_step=False): the solver's own timers split it
    out["t_staged"], _, staged = step_time("fast", n_fast, compiled_step=False)
    ft = staged.timers
    nst = max(ft.steps, 1)
    sl = out["fast_loop"]
    out["split"] = (", ".join(f"{k} {1e3 * loop[k]:.3f}" for k in ("blocks", "rhs", "update"))
                    + f", coupled solve (one compiled call) {1e3 * loop['solve']:.3f}"
                    + f"; stage by stage {1e3 * out['t_staged']:.3f} ms per step: "
                    + ", ".join(f"{k} {1e3 * sl[k]:.3f}" for k in ("blocks", "rhs", "update"))
                    + ", solver: " + ", ".join(
                        f"{k} {1e3 * getattr(ft, k) / nst:.3f}"
                        for k in ("assemble", "solve", "partial", "dense")))
    out["kernel_share"] = kern / out["t_fast"]
    out["speedup"] = out["t_ref"] / out["t_fast"]
    out["coupled_over_alone"] = out["t_fast"] / out["t_alone"]
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="only the two small cases")
    args = ap.parse_args(argv)
    tt = {"module": "vbgen_generated.tractor_trailer"}
    cases = [
        ("verification beam + sprung mass", ROOT / "examples" / "sprung_mass_beam",
         scenario_for("bridge.yaml", [{"module": "vbgen_generated.sprung_mass", "lane": "lane1",
                                       "start": 10.0, "speed_kmh": 100}], 1e-3, 0), 300, 1000),
        ("3D beam + tractor-trailer (class A)", ROOT / "examples" / "ss_beam_3d",
         scenario_for("bridge.yaml", [{**tt, "lane": "lane1", "start": 70.0, "speed_kmh": 60}], 2e-3, 0,
                      {"psd": "iso8608", "class": "A", "length": 256, "points": 4096, "seed": 1}),
         300, 1000),
    ]
    tmp = None
    if not args.quick:
        tmp = tempfile.TemporaryDirectory()
        (Path(tmp.name) / "bridge.yaml").write_text(grillage_yaml())
        trucks = [{**tt, "name": f"truck{k + 1}", "lane": "lane1", "start": 250.0 - 26.0 * k,
                   "speed_kmh": 80} for k in range(5)]
        cases.append(("grillage ≈10 000 DOFs + 5 tractor-trailers", Path(tmp.name),
                      scenario_for("bridge.yaml", trucks, 5e-3, 0,
                                   {"psd": "iso8608", "class": "A", "length": 1024, "points": 16384, "seed": 1}),
                      12, 300))
    rows = []
    for name, base, sc, n_ref, n_fast in cases:
        sc["end"] = {"time": sc["integrator"]["dt"] * max(n_ref, n_fast) * 1.2}
        t0 = time.perf_counter()
        r = measure(sc, base, n_ref, n_fast)
        r["name"], r["wall"] = name, time.perf_counter() - t0
        rows.append(r)
        print(f"{name}: {r['ndof']} bridge DOFs, {r['nveh']} vehicle(s), {r['nv']} vehicle DOFs "
              f"(measured in {r['wall']:.1f} s)", flush=True)
    print()
    print("| case | bridge DOFs | t_factor (ms) | t_solve SuperLU (ms) | ceiling | t_solve vbgen (ms) "
          "| strict ceiling | (a) step (ms) | (b) step (ms) | speed-up | of ceiling | of strict ceiling "
          "| bridge-alone step (ms) | coupled / alone | kernel share |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['name']} | {r['ndof']} | {1e3 * r['t_factor']:.2f} | {1e3 * r['t_solve']:.3f} | "
              f"{r['ceiling']:.1f} | {1e3 * r['t_solve_own']:.3f} | {r['ceiling_own']:.1f} | "
              f"{1e3 * r['t_ref']:.2f} | {1e3 * r['t_fast']:.3f} | {r['speedup']:.1f} | "
              f"{100 * r['speedup'] / r['ceiling']:.0f} % | {100 * r['speedup'] / r['ceiling_own']:.0f} % | "
              f"{1e3 * r['t_alone']:.3f} | {r['coupled_over_alone']:.2f} | {100 * r['kernel_share']:.1f} % |")
        print(f"    (b) split per step (ms; {r['compiled']} compiled steps, {r['overlapped']} of "
              f"them overlapped): {r['split']}")
        print("    coupled / alone of the three (b)/bridge-alone pairs: "
              + ", ".join(f"{x:.2f}" for x in r["pair_ratios"]))
        if r["t_fast_1"] is not None:
            print(f"    (b) on one thread (the two parts in turn): {1e3 * r['t_fast_1']:.3f} ms per "
                  f"step, {r['t_fast_1'] / r['t_alone']:.2f} of the bridge-alone step")
    if tmp is not None:
        tmp.cleanup()
    return 0


if __name__ == "__main__":
    sys.exit(main())
