"""vbgen's fast solver against OpenSeesPy on one ≈10 000-DOF bridge deck (issue 17).

Figures in docs/performance.md, "OpenSeesPy on the same deck (issue 17)".

    python benchmarks/opensees_deck_bench.py               # 3 rounds, ≈ 4 min on 2 cores
    python benchmarks/opensees_deck_bench.py --repeat 1 --steps 50    # a short smoke run
    python benchmarks/opensees_deck_bench.py --no-opensees            # vbgen's side only
    python benchmarks/opensees_deck_bench.py --repeat 1 --one-pattern  # OpenSees, 1 load pattern

The deck (built here in OpenSeesPy): 8 continuous spans of 40 m, two girder lines at y = ±3 m
of 0.5 m elasticBeamColumn elements, 129 cross beams of 4 elements every 2.5 m, supports (uy, uz;
ux too at x = 0) on both girders at every pier: 9 976 equations. 2.5 % Rayleigh damping on modes 1
and 5, Newmark average acceleration, dt = 0.02 s.

* OpenSees: two 5-axle trucks as moving forces at 20 m/s, one per girder line in opposite
  directions, as consistent nodal forces and moments of the element under each axle (Path time
  series exact at every step); ``system BandGeneral`` and ``BandSPD``, ``algorithm Linear
  -factorOnce``; one timed ``ops.analyze`` call.
* vbgen: the same model read from the live domain (``vbgen.bridge.from_openseespy``; its first
  five frequencies checked against ``ops.eigen(5)``), two tractor–trailers (17-DOF vehicles, smooth
  road) at 20 m/s: (a) both on lane 1, the second one's front axle 20 m behind the first's
  (the compiled step, overlapped); (b) one per girder line in opposite directions, as in
  OpenSees (the compiled step over a fleet of both lanes). Every run has the same steps (840:
  OpenSees's trucks, and vbgen's first truck, enter at t = 0 and leave at 16.8 s; the second
  truck of (a) is then 20 m short). (c) for scale, the OpenSees load itself in vbgen: the 10
  axles as moving forces, no vehicle; its deck deflection is compared with OpenSees's. (d) the
  deck alone in vbgen's time loop (no vehicle): the step the coupled ones are measured
  against. (e) (b) with one fleet per lane, the stage-by-stage step (b) took before the
  fleets over several lanes. (f) (b) with the fast solver's correction by GMRES on every step
  (``solver: {name: fast, correction: iterative}``), which needs no window move of G.

A vbgen step is its run's time loop without the solver's set-up (the factorisation and G at
``prepare``), over the steps: the moves of G's window during the steps are in it.

The runs alternate: OpenSees (BandGeneral, BandSPD), vbgen (a) … (f), ``--repeat`` times,
after one untimed vbgen warm-up of every case (numba's cache).

Numba's threads: on a bridge this size vbgen's compiled step runs the bridge's and the
vehicles' parts on two threads; with another job on one of the two cores that step was measured
several times slower (its threads wait for each other). One thread (the default here, as in
benchmarks/force_outputs_bench.py) takes the serial step, the same arithmetic in turn;
``--numba-threads 0`` leaves numba's default.
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time
import warnings
from pathlib import Path

# One BLAS thread unless the caller says otherwise, as in the other benchmarks: on 2 shared
# cores a threaded BLAS spins and slows the small dense work of every step.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np                                                # noqa: E402

ROOT = Path(__file__).resolve().parents[1]

# -- the deck (SI) ------------------------------------------------------------------------------
N_SPANS, SPAN = 8, 40.0
LENGTH = N_SPANS * SPAN                  # 320 m
LE = 0.5                                 # girder element length (m)
N_EL = round(LENGTH / LE)                # 640 elements per girder line
Y_GIRDER = (-3.0, 3.0)                   # girder lines 1 and 2
CROSS_EVERY = 5                          # a cross beam at every 5th girder node (2.5 m)
Y_CROSS = (-1.5, 0.0, 1.5)               # its intermediate nodes
E = 3.45e10                              # Pa
NU = 0.2
G = E / (2.0 * (1.0 + NU))               # Pa
# A (m²), Iy, Iz, J (m⁴), m (kg/m); local y is global Y on a girder, so Iy is vertical bending
GIRDER = {"A": 3.2, "Iy": 2.2, "Iz": 9.0, "J": 0.6, "m": 9200.0}
CROSS = {"A": 0.6, "Iy": 0.06, "Iz": 0.15, "J": 0.02, "m": 1500.0}
ZETA, DAMPED_MODES = 0.025, (1, 5)
DT = 0.02                                # s
# -- the load -----------------------------------------------------------------------------------
SPEED = 20.0                             # m/s
AXLE_OFFSETS = (0.0, 4.0, 9.0, 11.0, 16.0)                 # behind the front axle (m)
AXLE_LOADS = (62058.0, 244230.0, 144184.0, 55326.0, 177429.0)   # N, static
FULL_STEPS = round((LENGTH + AXLE_OFFSETS[-1]) / SPEED / DT)   # 840
X_OUT = 20.0                             # the recorded uz, on both girders
# -- vbgen's lanes ------------------------------------------------------------------------------
APPROACH, EXIT = 50.0, 30.0              # m of road before and after the deck on each lane
FRONT_AXLE_X = 1.6                       # tractor_trailer.yaml: front axle ahead of the origin
FOLLOW = 20.0                            # case (a): front axle of truck 2 behind truck 1's (m)


def girder_node(line: int, i: int) -> int:
    """Tag of girder line ``line`` (1, 2)'s node i (x = i·LE)."""
    return 1000 * line + i + 1


def cross_node(k: int, j: int) -> int:
    """Tag of cross beam k's intermediate node j (0..2)."""
    return 3000 + 10 * k + j + 1


def build_deck(ops) -> None:
    """The deck in a fresh OpenSees domain (nodes, supports, elements with consistent mass)."""
    ops.wipe()
    ops.model("basic", "-ndm", 3, "-ndf", 6)
    for line, y in zip((1, 2), Y_GIRDER):
        for i in range(N_EL + 1):
            ops.node(girder_node(line, i), i * LE, y, 0.0)
    stations = range(0, N_EL + 1, CROSS_EVERY)
    for k, i in enumerate(stations):
        for j, y in enumerate(Y_CROSS):
            ops.node(cross_node(k, j), i * LE, y, 0.0)
    per_span = round(SPAN / LE)
    for line in (1, 2):
        for i in range(0, N_EL + 1, per_span):
            ops.fix(girder_node(line, i), 1 if i == 0 else 0, 1, 1, 0, 0, 0)
    ops.geomTransf("Linear", 1, 0.0, 0.0, 1.0)

    def beam(tag, a, b, s):
        ops.element("elasticBeamColumn", tag, a, b, s["A"], E, G, s["J"], s["Iy"], s["Iz"], 1,
                    "-mass", s["m"], "-cMass")

    for line in (1, 2):
        for i in range(N_EL):
            beam(1000 * line + i + 1, girder_node(line, i), girder_node(line, i + 1), GIRDER)
    for k, i in enumerate(stations):
        chain = [girder_node(1, i)] + [cross_node(k, j) for j in range(3)] + [girder_node(2, i)]
        for j in range(4):
            beam(3000 + 10 * k + j + 1, chain[j], chain[j + 1], CROSS)


def rayleigh_coefficients(omega2) -> tuple[float, float]:
    """α, β of C = αM + βK with ζ = α/(2ω) + βω/2 equal to ZETA at the two damped modes."""
    w1, w2 = (float(np.sqrt(omega2[m - 1])) for m in DAMPED_MODES)
    return 2.0 * ZETA * w1 * w2 / (w1 + w2), 2.0 * ZETA / (w1 + w2)


def axle_tracks(n_steps: int):
    """Per axle: (girder line, x (m) at each of the n_steps + 1 times, static load N)."""
    t = np.arange(n_steps + 1) * DT
    out = []
    for off, p in zip(AXLE_OFFSETS, AXLE_LOADS):
        out.append((1, SPEED * t - off, p))               # truck A: +x, front axle at x = 0
        out.append((2, LENGTH - SPEED * t + off, p))      # truck B: −x, front axle at x = 320
    return out


def consistent_loads(n_steps: int) -> dict[tuple[int, int], np.ndarray]:
    """(node tag, OpenSees DOF) → load at each step: each axle's −P on the cubic Hermite
    functions of the girder element under it (uz: −P·H1, −P·H3; ry: +P·H2, +P·H4, since the
    slope dw/dx is −ry). Loads on fixed DOFs (uz over the supports) are left out."""
    loads: dict[tuple[int, int], np.ndarray] = {}
    per_span = round(SPAN / LE)
    for line, x, p in axle_tracks(n_steps):
        for n in np.flatnonzero((x >= 0.0) & (x <= LENGTH)):
            e = min(int(x[n] // LE), N_EL - 1)
            xi = x[n] / LE - e
            h = (1 - 3 * xi**2 + 2 * xi**3, LE * (xi - 2 * xi**2 + xi**3),
                 3 * xi**2 - 2 * xi**3, LE * (-xi**2 + xi**3))
            for i, fz, my in ((e, -p * h[0], p * h[1]), (e + 1, -p * h[2], p * h[3])):
                for dof, val in ((3, fz), (5, my)):
                    if val == 0.0 or (dof == 3 and i % per_span == 0):
                        continue
                    key = (girder_node(line, i), dof)
                    if key not in loads:
                        loads[key] = np.zeros(n_steps + 1)
                    loads[key][n] += val
    return loads


def apply_loads(ops, loads: dict, n_steps: int) -> int:
    """One Path time series and one Plain pattern per loaded (node, DOF): the values at the
    steps where it is loaded and a zero one step before and after each run of them, so the
    series' linear interpolation is exact at every step time. Returns the number of patterns."""
    steps = np.arange(n_steps + 1)
    for tag, ((node, dof), values) in enumerate(sorted(loads.items()), 1):
        nz = values != 0.0
        keep = nz.copy()
        keep[:-1] |= nz[1:]
        keep[1:] |= nz[:-1]
        times, vals = (steps[keep] * DT).tolist(), values[keep].tolist()
        if keep[-1]:
            # OpenSees adds dt to its time each step, so the last step's time may come out a
            # hair past n·dt, where a series that ends there would give 0
            times.append((n_steps + 1) * DT)
            vals.append(vals[-1])
        ops.timeSeries("Path", tag, "-time", *times, "-values", *vals)
        ops.pattern("Plain", tag, tag)
        unit = [0.0] * 6
        unit[dof - 1] = 1.0
        ops.load(node, *unit)
    return len(loads)


def opensees_run(ops, n_steps: int, system: str, loads: dict, folder: Path, export=None) -> dict:
    """Build, damp, load and run the deck; times of the build (model, eigen(5), damping, loads,
    analysis objects) and of the one analyze call; uz at X_OUT on both girders.
    ``export(ops, omega2)``: called once the model and its modes exist (vbgen's import)."""
    t0 = time.perf_counter()
    build_deck(ops)
    omega2 = np.asarray(ops.eigen(5), float)
    te = time.perf_counter()
    extra = export(ops, omega2) if export is not None else None
    t_export = time.perf_counter() - te        # not part of OpenSees's build time
    alpha, beta = rayleigh_coefficients(omega2)
    ops.rayleigh(alpha, beta, 0.0, 0.0)
    n_patterns = apply_loads(ops, loads, n_steps)
    i_out = round(X_OUT / LE)
    rec = folder / f"uz_{system}.txt"
    ops.recorder("Node", "-file", str(rec), "-precision", 16, "-time", "-node", girder_node(1, i_out),
                 girder_node(2, i_out), "-dof", 3, "disp")
    ops.constraints("Plain")
    ops.numberer("RCM")
    ops.system(system)
    ops.algorithm("Linear", "-factorOnce")
    ops.integrator("Newmark", 0.5, 0.25)
    ops.analysis("Transient")
    t2 = time.perf_counter()
    ok = ops.analyze(n_steps, DT)
    t3 = time.perf_counter()
    neq = int(ops.systemSize())
    ops.wipe()                                  # closes the recorder's file
    uz = np.loadtxt(rec, ndmin=2)
    return {"build": t2 - t0 - t_export, "analyze": t3 - t2, "ok": ok, "neq": neq,
            "omega2": omega2, "uz": uz, "patterns": n_patterns, "export": extra}


# -- vbgen's side -------------------------------------------------------------------------------

def lanes_block() -> str:
    """What the bridge file gets after the import: the damping (a scenario's ``damping:`` has no
    ``modes`` form) and its ``lanes:`` (docs/lanes.md): one lane on each girder line, lane 1 in
    +x, lane 2 in −x (against its node order), with road before and after the deck."""
    rows = [f"damping: {{modes: [{DAMPED_MODES[0]}, {DAMPED_MODES[1]}], ratio: {ZETA}}}", "lanes:"]
    for line, direction in ((1, 1), (2, -1)):
        rows.append(f"  - {{name: lane{line}, chain: [{girder_node(line, 0)}, {girder_node(line, N_EL)}], "
                    f"offset: 0.0, direction: {direction}, approach: {APPROACH}, exit: {EXIT}}}")
    return "\n".join(rows) + "\n"


def vbgen_import(ops, omega2, folder: Path) -> dict:
    """The live domain → bridge YAML (``from_openseespy``), its first five frequencies against
    OpenSees's, and the lanes appended to the file."""
    from vbgen.bridge import from_openseespy

    path = folder / "bridge.yaml"
    t0 = time.perf_counter()
    model = from_openseespy(yaml_path=path, name="deck_8x40")
    t_import = time.perf_counter() - t0
    f_os = np.sqrt(omega2) / (2.0 * np.pi)
    f_vb = np.asarray(model.modal(5).frequencies, float)
    with open(path, "a", encoding="utf-8") as fh:
        fh.write(lanes_block())
    return {"f_os": f_os, "f_vb": f_vb, "rel": float(np.max(np.abs(f_vb - f_os) / f_os)),
            "ndof": int(model.ndof), "t_import": t_import}


def deck_yaml_without_opensees(folder: Path) -> None:
    """The same deck written directly as a bridge YAML (for a machine without openseespy), in
    the form the import writes: one material (E, G), the two sections with OpenSees's torsional
    inertia ρJ/A per length, consistent mass, each element's local y axis."""
    from vbgen.bridge.openseespy import bridge_yaml_text

    def section(s):
        return {"material": "m1", "A": s["A"], "Iy": s["Iy"], "Iz": s["Iz"], "J": s["J"],
                "mass_per_length": s["m"], "polar_mass_per_length": s["m"] * s["J"] / s["A"]}

    nodes, elements, supports = [], [], []
    for line, y in zip((1, 2), Y_GIRDER):
        nodes += [[girder_node(line, i), i * LE, y, 0.0] for i in range(N_EL + 1)]
        elements += [{"id": 1000 * line + i + 1, "nodes": [girder_node(line, i), girder_node(line, i + 1)],
                      "section": "s1", "mass": "consistent", "orientation": [0.0, 1.0, 0.0]}
                     for i in range(N_EL)]
        supports += [{"node": girder_node(line, i), "fix": (["ux"] if i == 0 else []) + ["uy", "uz"]}
                     for i in range(0, N_EL + 1, round(SPAN / LE))]
    for k, i in enumerate(range(0, N_EL + 1, CROSS_EVERY)):
        nodes += [[cross_node(k, j), i * LE, y, 0.0] for j, y in enumerate(Y_CROSS)]
        chain = [girder_node(1, i)] + [cross_node(k, j) for j in range(3)] + [girder_node(2, i)]
        elements += [{"id": 3000 + 10 * k + j + 1, "nodes": chain[j:j + 2], "section": "s2",
                      "mass": "consistent", "orientation": [-1.0, 0.0, 0.0]} for j in range(4)]
    doc = {"name": "deck_8x40", "dimension": 3, "materials": {"m1": {"E": E, "G": G}},
           "sections": {"s1": section(GIRDER), "s2": section(CROSS)}, "nodes": nodes,
           "elements": elements, "supports": supports}
    text = bridge_yaml_text(doc)             # one node, element, support per line, as the import
    (folder / "bridge.yaml").write_text(text + lanes_block(), encoding="utf-8")


def truck(name: str, lane: str, front_s: float) -> dict:
    """A tractor–trailer at 20 m/s whose front axle is at lane coordinate ``front_s`` at t = 0."""
    return {"name": name, "vehicle": str(ROOT / "vehicles" / "tractor_trailer.yaml"),
            "module": "vbgen_generated.tractor_trailer", "lane": lane,
            "start": front_s - FRONT_AXLE_X, "speed": SPEED}


def scenario(case: str, folder: Path, n_steps: int) -> dict:
    """Scenario (a), (b) or (c) (module docstring) on the bridge file in ``folder`` (2.5 %
    Rayleigh damping on modes 1 and 5): smooth road, Newmark average acceleration, dt 0.02 s,
    n_steps steps; uz at x = 20 m on both girders recorded; no static companion run (OpenSees has none)."""
    if case == "a":
        vehicles = [truck("truck1", "lane1", APPROACH), truck("truck2", "lane1", APPROACH - FOLLOW)]
    elif case == "b":
        vehicles = [truck("truckA", "lane1", APPROACH), truck("truckB", "lane2", APPROACH)]
    else:        # the OpenSees load: every axle a moving force on its girder line
        vehicles = [{"name": f"axle{lane}{k + 1}", "force": p, "lane": f"lane{lane}",
                     "start": APPROACH - off, "speed": SPEED}
                    for lane in (1, 2) for k, (off, p) in enumerate(zip(AXLE_OFFSETS, AXLE_LOADS))]
    if case == "d":
        return {"bridge_alone": True, "steps": n_steps}
    if case == "f":      # (b) with the correction by GMRES on every step (no window move of G)
        return {**scenario("b", folder, n_steps), "solver": {"name": "fast",
                                                             "correction": "iterative"}}
    if case == "e":      # (b) with one fleet per lane: the stage-by-stage step it took before
        return {**scenario("b", folder, n_steps), "separate_lanes": True}
    i_out = round(X_OUT / LE)
    return {"description": f"opensees_deck_bench case ({case})", "bridge": str(folder / "bridge.yaml"),
            "vehicles": vehicles,
            "integrator": {"method": "newmark", "beta": 0.25, "gamma": 0.5, "dt": DT},
            "solver": "fast", "end": {"time": n_steps * DT}, "static_run": False,
            "outputs": {"bridge": [{"name": f"uz_g{line}_x20", "node": girder_node(line, i_out), "dof": "uz"}
                                   for line in (1, 2)], "contact_forces": False}}


def bridge_alone_run(folder: Path, n_steps: int) -> dict:
    """(d) The deck alone in vbgen's time loop: no vehicle, the same bridge file, integrator
    and fast solver (``coupling.run`` on a system of the bridge only, its two uz recorded):
    the step the coupled steps are measured against."""
    from vbgen.coupled.coupling import CoupledSystem, run
    from vbgen.solve.integrators import make_integrator
    from vbgen.solve.solvers import make_solver
    from vbgen.study.scenario import shared_bridge

    t0 = time.perf_counter()
    model = shared_bridge(folder / "bridge.yaml")
    # the output rows over the free DOFs (uz_full = T u_free: the rows of T at those DOFs)
    rows = []
    for line in (1, 2):
        e = np.zeros(6 * model.n_nodes)
        e[model.full_dof(model.node_index(girder_node(line, round(X_OUT / LE))), "uz")] = 1.0
        rows.append(np.asarray(model.to_free(e), float))
    C_out = np.array(rows)
    uz = np.zeros((n_steps + 1, 2))

    def record(k, state, forces):
        uz[k] = C_out @ state.u

    system = CoupledSystem(model.M, model.C, model.K, [])
    log = run(system, make_integrator("newmark", DT, beta=0.25, gamma=0.5), make_solver("fast"),
              n_steps, record=record)
    return {"wall": time.perf_counter() - t0, "steps": n_steps, "timers": log.timers, "uz": uz}


def vbgen_run(data: dict, folder: Path) -> dict:
    """One ``vbgen.simulate`` call: its wall time, the loop's timers, the recorded uz."""
    from vbgen import simulate

    if data.get("bridge_alone"):
        return bridge_alone_run(folder, data["steps"])
    from vbgen.coupled import coupling
    coupling.MERGE_LANES = not data.pop("separate_lanes", False)

    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")     # dt above the trucks' 1 % period-error step: known
        res = simulate(data, base_dir=folder, progress=False)
    wall = time.perf_counter() - t0
    s = res.summary
    if not s.get("complete", True):
        raise RuntimeError(f"vbgen run incomplete: {s.get('error')}")
    uz = np.asarray(res.dataset["bridge_displacement"].values, float)
    return {"wall": wall, "steps": int(s["steps"]), "timers": s["timers"], "uz": uz}


# -- the rounds and the tables ------------------------------------------------------------------

CASES = {"a": "vbgen (a): 2 tractor–trailers, one lane", "b": "vbgen (b): 2 tractor–trailers, opposite lanes",
         "c": "vbgen (c): the 10 axles as moving forces", "d": "vbgen (d): the deck alone",
         "e": "vbgen (e): (b) with a fleet per lane (the stage-by-stage step of before)",
         "f": "vbgen (f): (b) with the correction by GMRES"}
SYSTEMS = ("BandGeneral", "BandSPD")


def load_opensees(skip: bool):
    """``openseespy.opensees`` through vbgen's import (the wheel's BLAS preload), or None."""
    if skip:
        return None
    from vbgen.bridge.openseespy import import_openseespy
    try:
        return import_openseespy()
    except (ImportError, OSError):
        print("OpenSeesPy not installed: its columns are skipped")
        return None


def rounds(ops, folder: Path, n_steps: int, repeat: int, one_pattern: bool = False) -> tuple[dict, dict]:
    """``repeat`` rounds of OpenSees (each system), then vbgen (a), (b), (c); the first OpenSees
    run also imports the model into vbgen. ``one_pattern``: OpenSees gets the first loaded
    (node, DOF) only, a check of what its many load patterns cost (the deflection is then not
    the trucks'). Returns ({run name: [results]}, the import check)."""
    runs: dict[str, list] = {name: [] for name in (*(SYSTEMS if ops else ()), *CASES)}
    check: dict = {}
    loads = consistent_loads(n_steps) if ops else None
    if loads and one_pattern:
        loads = dict([next(iter(loads.items()))])
    if ops is None:
        deck_yaml_without_opensees(folder)
    for r in range(repeat):
        for system in SYSTEMS if ops else ():
            export = None
            if not check:
                def export(o, w2):
                    check.update(vbgen_import(o, w2, folder))
            res = opensees_run(ops, n_steps, system, loads, folder, export)
            if res["ok"] != 0:
                print(f"OpenSees {system}: analyze returned {res['ok']}; its row is left out")
                runs.pop(system, None)
                continue
            runs[system].append(res)
        if r == 0:
            for case in CASES:         # untimed: numba's kernels loaded, the vehicle imported
                vbgen_run(scenario(case, folder, min(n_steps, 20)), folder)
        for case in CASES:
            runs[case].append(vbgen_run(scenario(case, folder, n_steps), folder))
        print(f"round {r + 1}/{repeat} done", flush=True)
    return runs, check


def label(name: str, results: list) -> str:
    """The run's name in the tables."""
    if name not in SYSTEMS:
        return CASES[name]
    return f"OpenSees {name}, " + ("one load pattern" if results[0]["patterns"] == 1 else "10 moving forces")


def per_step_and_whole(name: str, results: list, n_steps: int) -> tuple[list, list]:
    """Per-step time of the time loop (s) and the whole run's time (s) of each repeat."""
    if name in SYSTEMS:
        return [x["analyze"] / n_steps for x in results], [x["build"] + x["analyze"] for x in results]
    return [x["timers"]["loop"] / x["steps"] for x in results], [x["wall"] for x in results]


def timing_table(runs: dict, n_steps: int) -> None:
    """Per run: loop time per step and whole run (min, median); OpenSees / run per step."""
    refs = [s for s in SYSTEMS if s in runs]
    head = "| run | steps | per step, min (ms) | per step, median (ms) | whole run, min (s) | whole run, median (s) |"
    for s in refs:
        head += f" {s} / run per step: min | median of the rounds |"
    print(head)
    print("|" + "---|" * (6 + 2 * len(refs)))
    steps_os = {s: per_step_and_whole(s, runs[s], n_steps)[0] for s in refs}
    for name, results in runs.items():
        step, whole = per_step_and_whole(name, results, n_steps)
        steps = n_steps if name in SYSTEMS else results[0]["steps"]
        row = (f"| {label(name, results)} | {steps} | {min(step) * 1e3:.3f} | {statistics.median(step) * 1e3:.3f} | "
               f"{min(whole):.2f} | {statistics.median(whole):.2f} |")
        for s in refs:
            pairs = [o / v for o, v in zip(steps_os[s], step)]
            row += f" {min(steps_os[s]) / min(step):.2f} | {statistics.median(pairs):.2f} |"
        print(row)


def detail_table(runs: dict) -> None:
    """Where vbgen's and OpenSees's time goes (medians over the rounds)."""
    med = statistics.median
    print("\n| run | set-up / build (s) | loop (s) | compiled steps | overlapped steps | blocks (s) "
          "| rhs (s) | solve (s) | update (s) | record (s) | these five per step (ms) "
          "| a step (ms) | a step / the deck alone's |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    alone = med(step_time(x) for x in runs["d"]) if runs.get("d") else None
    for name, results in runs.items():
        if name in SYSTEMS:
            print(f"| {label(name, results)} ({results[0]['neq']} equations, load patterns: "
                  f"{results[0]['patterns']}) | {med(x['build'] for x in results):.2f} | "
                  f"{med(x['analyze'] for x in results):.3f} | | | | | | | | | | |")
            continue
        t = [x["timers"] for x in results]
        keys = ("blocks", "rhs", "solve", "update", "record")
        cells = " | ".join(f"{med(x[k] for x in t):.3f}" for k in keys)
        # the steps' own work, without the loop's set-up (the factorisation, the first state)
        cells += f" | {med(sum(x[k] for k in keys) for x in t) / results[0]['steps'] * 1e3:.3f}"
        step = med(step_time(x) for x in results)
        cells += f" | {step * 1e3:.3f} | " + (f"{step / alone:.2f}" if alone else "")
        print(f"| {label(name, results)} | {med(x.get('scenario', 0.0) + x.get('setup', 0.0) for x in t):.2f} | "
              f"{med(x['loop'] for x in t):.3f} | {t[-1]['compiled_steps']} | {t[-1]['overlapped_steps']} | {cells} |")


def step_time(result: dict) -> float:
    """A step of a vbgen run (s): the time loop without the solver's set-up (the bridge's
    factorisation and the deck responses G computed at ``prepare``, made once per run), over
    the steps. G's window moves during the steps (``moves``) are in the step."""
    t = result["timers"]
    solver = t.get("solver", {})
    setup = solver.get("factor", 0.0) + solver.get("precompute", 0.0)
    return (t["loop"] - setup) / result["steps"]


def deflection_table(runs: dict) -> None:
    """max |uz| at x = 20 m on each girder, and (c) against OpenSees's history."""
    print("\n| run | max abs uz, girder 1, x = 20 m (mm) | girder 2 (mm) | largest difference from "
          "OpenSees's history / its max abs uz |")
    print("|---|---|---|---|")
    os_runs = runs.get(SYSTEMS[0])
    ref = os_runs[-1]["uz"] if os_runs and os_runs[-1]["patterns"] > 1 else None
    for name, results in runs.items():
        uz = results[-1]["uz"]
        if name in SYSTEMS:
            values, diff = uz[:, 1:3], ""
        else:
            values, diff = uz[1:], ""          # vbgen's row 0 is t = 0
            if ref is not None and name == "c" and len(values) == len(ref):
                diff = f"{np.abs(values - ref[:, 1:3]).max() / np.abs(ref[:, 1:3]).max():.2e}"
        m = np.abs(values).max(axis=0) * 1e3
        print(f"| {label(name, results)} | {m[0]:.3f} | {m[1]:.3f} | {diff} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="rounds of every run (default 3)")
    ap.add_argument("--steps", type=int, default=FULL_STEPS,
                    help=f"time steps of every run (default {FULL_STEPS}: the trucks cross the deck)")
    ap.add_argument("--no-opensees", action="store_true", help="vbgen's side only")
    ap.add_argument("--one-pattern", action="store_true",
                    help="OpenSees with one load pattern only: what its 2546 patterns cost")
    ap.add_argument("--numba-threads", type=int, default=1,
                    help="numba's threads (0: its default); see the module's docstring")
    args = ap.parse_args()
    if args.numba_threads:
        import numba
        numba.set_num_threads(args.numba_threads)
    ops = load_opensees(args.no_opensees)
    with tempfile.TemporaryDirectory() as tmp:
        runs, check = rounds(ops, Path(tmp), args.steps, args.repeat, args.one_pattern)
    if check:
        print(f"vbgen import: {check['ndof']} free DOFs, read in {check['t_import']:.1f} s; first five "
              f"frequencies (Hz) OpenSees {np.array2string(check['f_os'], precision=6)}, vbgen "
              f"{np.array2string(check['f_vb'], precision=6)}; largest relative difference "
              f"{check['rel']:.2e}")
    print(f"\n{args.steps} steps of {DT} s, {args.repeat} rounds, numba threads: "
          f"{args.numba_threads or 'default'}\n")
    timing_table(runs, args.steps)
    detail_table(runs)
    deflection_table(runs)


if __name__ == "__main__":
    main()
