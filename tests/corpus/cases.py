"""The bad-input corpus: hostile inputs for every file kind of vbgen and for its command line.

Each :class:`Case` is one command (``argv`` for ``vbgen.cli.main``) run in a copy of the
corpus workspace (tests/corpus/workspace.py: valid base inputs) after its ``edits`` broke one
thing. Every case is a bad input, so the promise is the same for all of them: exit status 2,
no traceback, the bad file (or argument) named in stderr (one of ``names``), nothing written
(the working folder exactly as it was), and none of ``forbid`` printed.

``kind`` is the input kind the case breaks (vehicle, bridge, matrix_market, scenario, sweep,
casestudy, roughness, cli); ``cls`` the class of mistake (types, physics, matrix_market,
topology, outputs, size, places, module, cli).
"""

from __future__ import annotations

from dataclasses import dataclass

from .workspace import (DELETE, ROOT, TAKEN, Edit, alias_bomb, matrix, nested, pattern_matrix, prepend_bytes,
                        remove, sub, transform, write, yset)


@dataclass(frozen=True)
class Case:
    """One hostile input and the command that reads it."""

    id: str
    kind: str
    cls: str
    argv: tuple[str, ...]
    edits: tuple[Edit, ...] = ()
    names: tuple[str, ...] = ()
    forbid: tuple[str, ...] = ()
    timeout: float = 60.0


SIM = ("simulate", "scenario.yaml", "-o", "out", "--no-progress")
COMPILE = ("compile", "sprung_mass.yaml", "-o", "gen")
COMPILE_HALF = ("compile", "half_car.yaml", "-o", "gen")
MODES = ("modes", "bridge.yaml", "-n", "3")
MODES_MTX = ("modes", "mtx/bridge.yaml", "-n", "3")
SWEEP = ("sweep", "sweep.yaml", "-o", "out", "--workers", "1", "--no-progress")
STUDY = ("casestudy", "study.yaml", "-o", "out", "--quiet")
ROUGH = ("roughness", "road.yaml", "-o", "out")
ROUGH_CLI = ("roughness", "-o", "out")

ZEN = "Beautiful is better than ugly"
NOT_UTF8 = b"\xff\xfe\x80 caf\xe9 \xc3\x28\n"
TING_KAU = ROOT / "examples" / "ting_kau"

CASES: list[Case] = []


def case(id, kind, cls, argv, *edits, names=(), forbid=(), timeout=60.0):
    CASES.append(Case(id, kind, cls, tuple(argv), tuple(edits), tuple(names), tuple(forbid),
                      timeout))


# a scenario whose vehicle is the checked-in generated module instead of the vehicle file
AS_MODULE = {"vehicles[0].vehicle": DELETE, "vehicles[0].module": "vbgen_generated.sprung_mass"}


def scn(**changes) -> Edit:
    return yset("scenario.yaml", changes)


def veh(**changes) -> Edit:
    return yset("sprung_mass.yaml", changes)


def br(**changes) -> Edit:
    return yset("bridge.yaml", changes)


# ==========================================================================================
# wrong types, in every kind of field and file
# ==========================================================================================

def _types_vehicle():
    V = ("sprung_mass.yaml",)
    for id, path, value in [
        ("mass-unknown-name", "bodies[0].mass", "heavy"),
        ("mass-list", "bodies[0].mass", [5750]),
        ("mass-null", "bodies[0].mass", None),
        ("mass-bool", "bodies[0].mass", True),
        ("cg-non-numeric", "bodies[0].cg", [0, "zero", 1.0]),
        ("cg-map", "bodies[0].cg", {"x": 0, "y": 0, "z": 1}),
        ("cg-two-numbers", "bodies[0].cg", [0, 1.0]),
        ("dofs-integer", "bodies[0].dofs", 3),
        ("dofs-string", "bodies[0].dofs", "z"),
        ("dofs-unknown", "bodies[0].dofs", ["z", "heave"]),
        ("bodies-map", "bodies", {"name": "mass", "mass": "Mv", "cg": [0, 0, 1], "dofs": ["z"]}),
        ("parameters-list", "parameters", ["Mv", "kv", "cv"]),
        ("parameter-text", "parameters.kv", "stiff"),
        ("parameter-bool", "parameters.Mv", True),
        ("parameter-null", "parameters.kv", None),
        ("parameter-nan", "parameters.kv", float("nan")),
        ("parameter-inf", "parameters.Mv", float("inf")),
        ("allow-tensile-no-string", "allow_tensile", "no"),
        ("allow-tensile-false-string", "allow_tensile", "false"),
        ("contact-at-string", "contacts[0].at", "0, 0"),
        ("contact-track-bool", "contacts[0].track", True),
        ("spring-k-list", "spring_dampers[0].k", [1.0e6, 2.0e6]),
        ("ends-string", "spring_dampers[0].ends", "mass"),
        ("ends-integers", "spring_dampers[0].ends", [1, 2]),
        ("direction-two-numbers", "spring_dampers[0].direction", [0, 1]),
        ("name-integer", "name", 42),
        ("gravity-bool", "gravity", True),
    ]:
        case(f"vehicle-{id}", "vehicle", "types", COMPILE, veh(**{path: value}), names=V)
    case("vehicle-empty-file", "vehicle", "types", COMPILE, write("sprung_mass.yaml", ""), names=V)
    case("vehicle-file-is-a-list", "vehicle", "types", COMPILE,
         write("sprung_mass.yaml", "- name: sprung_mass\n- bodies: []\n"), names=V)
    case("vehicle-not-utf8", "vehicle", "types", COMPILE,
         prepend_bytes("sprung_mass.yaml", b"# " + NOT_UTF8), names=V)
    case("vehicle-tab-indent", "vehicle", "types", COMPILE,
         sub("sprung_mass.yaml", "  Mv: 5750", "\tMv: 5750"), names=V)
    case("vehicle-duplicate-key", "vehicle", "types", COMPILE,
         sub("sprung_mass.yaml", "  kv: 1595e3", "  kv: 1595e3\n  kv: 1.0e6"), names=V)
    case("vehicle-typo-top-key", "vehicle", "types", COMPILE,
         sub("sprung_mass.yaml", "spring_dampers:", "spring_damper:"), names=V)
    case("vehicle-typo-body-key", "vehicle", "types", COMPILE,
         sub("sprung_mass.yaml", "mass: Mv,", "mas: Mv,"), names=V)
    case("vehicle-half-car-inertia-list", "vehicle", "types", COMPILE_HALF,
         yset("half_car.yaml", {"bodies[0].inertia": [2160]}), names=("half_car.yaml",))


def _types_bridge():
    B = ("bridge.yaml",)
    for id, changes in [
        ("E-text", {"materials.steel_equiv.E": "stiff"}),
        ("E-null", {"materials.steel_equiv.E": None}),
        ("nodes-map", {"nodes": {"a": 1}}),
        ("node-coordinate-text", {"nodes[1]": [9, "x", 0.0]}),
        ("from-string", {"nodes[0].from": "0, 0, 0"}),
        ("id-range-float", {"nodes[0].id_range": [0, 4.5]}),
        ("chain-integer", {"elements[0].chain": 4}),
        ("fix-string", {"supports[0].fix": "ux uz"}),
        ("deck-no-string", {"elements[0].deck": "no"}),
        ("deck-false-string", {"elements[0].deck": "false"}),
        ("dimension-string", {"dimension": "2"}),
        ("section-null", {"sections.beam": None}),
        ("materials-list", {"materials": ["steel_equiv"]}),
        ("damping-list", {"damping": [0.02, 0.02]}),
        ("mass-matrix-bool", {"mass_matrix": True}),
        ("gravity-string", {"gravity": "9.81"}),
        ("support-spring-list", {"supports[1].spring": [1.0e9]}),
        ("masses-inertia-text", {"masses": [{"node": 2, "mass": 1000.0, "inertia": "big"}]}),
        ("type-unknown", {"type": "shell"}),
        ("lanes-map", {"lanes": {"name": "lane1", "chain": [0, 4]}}),
        ("lane-approach-text", {"lanes[0].approach": "long"}),
        ("lane-direction-text", {"lanes[0].direction": "forward"}),
    ]:
        case(f"bridge-{id}", "bridge", "types", MODES, br(**changes), names=B)
    case("bridge-empty-file", "bridge", "types", MODES, write("bridge.yaml", ""), names=B)
    case("bridge-file-is-a-list", "bridge", "types", MODES,
         write("bridge.yaml", "- name: x\n- nodes: []\n"), names=B)
    case("bridge-not-utf8", "bridge", "types", MODES,
         prepend_bytes("bridge.yaml", b"name: \xe9\xff\n"), names=B)
    case("bridge-tab-indent", "bridge", "types", MODES,
         sub("bridge.yaml", "  beam: {material", "\tbeam: {material"), names=B)
    case("bridge-duplicate-key", "bridge", "types", MODES,
         sub("bridge.yaml", "mass_matrix: consistent", "mass_matrix: consistent\nmass_matrix: lumped"),
         names=B)
    case("bridge-typo-top-key", "bridge", "types", MODES,
         sub("bridge.yaml", "supports:", "suports:"), names=B)
    case("bridge-typo-element-key", "bridge", "types", MODES,
         sub("bridge.yaml", "section: beam, deck", "secton: beam, deck"), names=B)


def _types_scenario():
    S = ("scenario.yaml",)
    for id, changes in [
        ("bridge-modes-abc", {"bridge_modes": "abc"}),
        ("bridge-modes-float", {"bridge_modes": 2.5}),
        ("bridge-modes-bool", {"bridge_modes": True}),
        ("vehicles-map", {"vehicles": {"name": "mass", "vehicle": "sprung_mass.yaml",
                                       "lane": "lane1", "start": 4.0, "speed": 20.0}}),
        ("vehicle-null", {"vehicles[0]": None}),
        ("speed-text", {"vehicles[0].speed": "fast"}),
        ("speed-null", {"vehicles[0].speed": None}),
        ("start-list", {"vehicles[0].start": [1.0, 2.0]}),
        ("lane-list", {"vehicles[0].lane": ["lane1"]}),
        ("offset-text", {"vehicles[0].offset": "left"}),
        ("direction-bool", {"vehicles[0].direction": True}),
        ("acceleration-map", {"vehicles[0].acceleration": {"duration": 1.0, "a": 1.0}}),
        ("parameters-list", {"vehicles[0].parameters": ["kv"]}),
        ("parameter-text", {"vehicles[0].parameters": {"kv": "stiff"}}),
        ("parameter-bool", {"vehicles[0].parameters": {"kv": True}}),
        ("parameter-null", {"vehicles[0].parameters": {"Mv": None}}),
        ("static-run-no-string", {"static_run": "no"}),
        ("static-run-false-string", {"static_run": "false"}),
        ("contact-forces-no-string", {"outputs.contact_forces": "no"}),
        ("solver-integer", {"solver": 3}),
        ("solver-list", {"solver": ["fast"]}),
        ("solver-modal-modes-text", {"solver": {"name": "modal", "modes": "many"}}),
        ("solver-fast-modes", {"solver": {"name": "fast", "modes": 30}}),
        ("solver-fast-correction-unknown", {"solver": {"name": "fast", "correction": "lu"}}),
        ("solver-fast-correction-number", {"solver": {"name": "fast", "correction": 2}}),
        ("solver-reference-correction", {"solver": {"name": "reference",
                                                    "correction": "direct"}}),
        ("end-list", {"end": [1.0]}),
        ("end-time-text", {"end": {"time": "long"}}),
        ("integrator-list", {"integrator": ["wilson"]}),
        ("theta-text", {"integrator.theta": "1.4"}),
        ("dt-text", {"integrator.dt": "2ms"}),
        ("outputs-list", {"outputs": ["mid"]}),
        ("output-node-text", {"outputs.bridge[0].node": "middle"}),
        ("output-dof-list", {"outputs.bridge[0].dof": ["uz"]}),
        ("output-bridge-map", {"outputs.bridge": {"name": "mid", "node": 2, "dof": "uz"}}),
        ("output-vehicle-dof-integer", {"outputs.vehicle.dof": 3}),
        ("body-point-at-text", {"outputs.body_points[0].at": "0, 0, 1"}),
        ("bridge-integer", {"bridge": 5}),
        ("bridge-null", {"bridge": None}),
        ("roughness-list", {"roughness": ["iso8608"]}),
        ("roughness-class-integer", {"roughness": {"psd": "iso8608", "class": 7}}),
        ("roughness-seed-text", {"roughness": {"psd": "iso8608", "class": "A", "seed": "one"}}),
        ("damping-text", {"damping": "light"}),
        ("damping-alpha-text", {"damping": {"alpha": "small", "beta": 0.0}}),
    ]:
        case(f"scenario-{id}", "scenario", "types", SIM, scn(**changes), names=S)
    case("scenario-empty-file", "scenario", "types", SIM, write("scenario.yaml", ""), names=S)
    case("scenario-file-is-a-list", "scenario", "types", SIM,
         write("scenario.yaml", "- bridge: bridge.yaml\n- vehicles: []\n"), names=S)
    case("scenario-not-utf8", "scenario", "types", SIM,
         prepend_bytes("scenario.yaml", b"# " + NOT_UTF8), names=S)
    case("scenario-tab-indent", "scenario", "types", SIM,
         sub("scenario.yaml", "    - {name: mid", "\t- {name: mid"), names=S)
    case("scenario-duplicate-key", "scenario", "types", SIM,
         sub("scenario.yaml", "solver: fast", "solver: fast\nsolver: reference"), names=S)
    case("scenario-typo-top-key", "scenario", "types", SIM,
         sub("scenario.yaml", "outputs:", "outptus:"), names=S)
    case("scenario-typo-vehicle-key", "scenario", "types", SIM,
         sub("scenario.yaml", "speed: 20.0", "sped: 20.0"), names=S)
    case("scenario-typo-end-key", "scenario", "types", SIM,
         sub("scenario.yaml", "end: {time: 0.3}", "end: {tim: 0.3}"), names=S)
    case("scenario-vehicle-file-not-utf8", "vehicle", "types", SIM,
         prepend_bytes("sprung_mass.yaml", b"# " + NOT_UTF8), names=("sprung_mass.yaml",))
    case("scenario-vehicle-file-typo", "vehicle", "types", SIM,
         sub("sprung_mass.yaml", "contacts:", "contact:"), names=("sprung_mass.yaml",))


# ==========================================================================================
# physically invalid values
# ==========================================================================================

def _physics():
    V, S, B = ("sprung_mass.yaml",), ("scenario.yaml",), ("bridge.yaml",)
    for id, path, value in [
        ("mass-negative", "bodies[0].mass", -5750),
        ("mass-zero", "bodies[0].mass", 0),
        ("parameter-mass-negative", "parameters.Mv", -5750),
        ("stiffness-negative", "parameters.kv", -1.595e6),
        ("stiffness-zero", "parameters.kv", 0),
        ("damping-negative", "parameters.cv", -1000),
        ("gravity-negative", "gravity", -9.81),
        ("gravity-zero", "gravity", 0),
        ("contact-mass-negative", "contacts[0].mass", -35),
    ]:
        case(f"vehicle-{id}", "vehicle", "physics", COMPILE, veh(**{path: value}), names=V)
    for id, path, value in [("inertia-negative", "parameters.Jyy", -2160),
                            ("tyre-stiffness-negative", "parameters.ktf", -4.0e5),
                            ("axle-mass-zero", "parameters.muf", 0)]:
        case(f"vehicle-half-car-{id}", "vehicle", "physics", COMPILE_HALF,
             yset("half_car.yaml", {path: value}), names=("half_car.yaml",))
    case("scenario-vehicle-file-mass-negative", "vehicle", "physics", SIM,
         veh(**{"bodies[0].mass": -5750}), names=V)

    # the scenario's parameter overrides, on the vehicle file (cached) and on a module
    for id, params in [("mass-negative", {"Mv": -5750}), ("mass-zero", {"Mv": 0}),
                       ("stiffness-negative", {"kv": -1.595e6}), ("stiffness-zero", {"kv": 0}),
                       ("damping-negative", {"cv": -1000})]:
        case(f"scenario-override-{id}", "scenario", "physics", SIM,
             scn(**{"vehicles[0].parameters": params}), names=S)
    for id, params in [("mass-negative", {"Mv": -5750}), ("damping-negative", {"cv": -50000})]:
        case(f"scenario-module-override-{id}", "scenario", "physics", SIM,
             scn(**AS_MODULE, **{"vehicles[0].parameters": params}), names=S)

    for id, changes in [
        ("speed-zero-end-by-distance", {"vehicles[0].speed": 0,
                                        "end": {"last_axle_past_bridge_end": 5.0}}),
        ("speed-zero-end-by-tail", {"vehicles[0].speed": 0, "end": {"tail": 0.5}}),
        ("speed-kmh-zero-default-end", {"vehicles[0].speed": DELETE, "vehicles[0].speed_kmh": 0,
                                        "end": DELETE}),
        ("speed-negative", {"vehicles[0].speed": -20.0}),
        ("braking-below-zero", {"vehicles[0].acceleration": [{"duration": 10.0, "a": -5.0}]}),
        ("dt-negative", {"integrator.dt": -0.002}),
        ("dt-zero", {"integrator.dt": 0}),
        ("dt-nan", {"integrator.dt": float("nan")}),
        ("dt-beyond-nyquist", {"integrator.dt": 0.05}),
        ("integrator-unknown", {"integrator": {"method": "rk4", "dt": 0.002}}),
        ("newmark-beta-0.1-dt-2ms", {"integrator": {"method": "newmark", "beta": 0.1,
                                                    "gamma": 0.5, "dt": 0.002}}),
        ("newmark-beta-0.1-dt-10ms", {"integrator": {"method": "newmark", "beta": 0.1,
                                                     "gamma": 0.5, "dt": 0.01}}),
        ("newmark-beta-negative", {"integrator": {"method": "newmark", "beta": -0.1,
                                                  "gamma": 0.5, "dt": 0.002}}),
        ("newmark-gamma-below-half", {"integrator": {"method": "newmark", "beta": 0.25,
                                                     "gamma": 0.4, "dt": 0.002}}),
        ("hht-alpha-positive", {"integrator": {"method": "hht", "alpha": 0.1, "dt": 0.002}}),
        ("hht-alpha-below-third", {"integrator": {"method": "hht", "alpha": -0.5, "dt": 0.002}}),
        ("wilson-theta-below-1", {"integrator.theta": 0.9}),
        ("end-time-negative", {"end": {"time": -1.0}}),
        ("end-tail-negative", {"end": {"tail": -0.5}}),
        ("start-before-lane", {"vehicles[0].start": -50.0}),
        ("start-beyond-lane", {"vehicles[0].start": 1000.0}),
        ("damping-override-alpha-negative", {"damping": {"alpha": -1.0, "beta": 0.0}}),
        ("damping-override-ratio-negative", {"damping": {"frequencies": [4.0, 40.0],
                                                         "ratios": [-0.02, 0.02]}}),
        ("damping-override-ratio-above-1", {"damping": {"frequencies": [4.0, 40.0],
                                                        "ratios": [2.0, 2.0]}}),
        ("damping-override-equal-frequencies", {"damping": {"frequencies": [4.0, 4.0],
                                                            "ratios": [0.02, 0.02]}}),
        ("solver-modal-modes-negative", {"solver": {"name": "modal", "modes": -3}}),
        ("bridge-modes-negative", {"bridge_modes": -1}),
        ("roughness-Ar-negative", {"roughness": {"psd": "eq5", "Ar": -2.0e-5}}),
    ]:
        case(f"scenario-{id}", "scenario", "physics", SIM, scn(**changes), names=S)

    for id, changes in [
        ("E-negative", {"materials.steel_equiv.E": -2.943e10}),
        ("E-zero", {"materials.steel_equiv.E": 0}),
        ("A-zero", {"sections.beam.A": 0}),
        ("I-negative", {"sections.beam.I": -2.9}),
        ("mass-per-length-negative", {"sections.beam.mass_per_length": -2303.0}),
        ("density-negative", {"materials.steel_equiv.density": -7850.0}),
        ("poisson-0.7", {"materials.steel_equiv.nu": 0.7}),
        ("lumped-mass-negative", {"masses": [{"node": 2, "mass": -1000.0}]}),
        ("support-spring-negative", {"supports[2]": {"node": 2, "spring": {"uz": -1.0e9}}}),
        ("damping-ratio-negative", {"damping": {"frequencies": [4.0, 40.0],
                                                "ratios": [-0.02, 0.02]}}),
        ("damping-alpha-negative", {"damping": {"alpha": -0.5, "beta": 0.0}}),
        ("gravity-negative", {"gravity": -9.81}),
    ]:
        case(f"bridge-{id}", "bridge", "physics", MODES, br(**changes), names=B)


# ==========================================================================================
# Matrix Market imports
# ==========================================================================================

def _node2_at_nan(text: str) -> str:
    return "\n".join("2,nan,0.0,0.0" if line.startswith("2,") else line
                      for line in text.split("\n"))


def _mtx():
    def bump01(A):
        A = A.copy()
        A[0, 1] += 1.0e3 * abs(A).max()
        return A

    def neg00(A):
        A = A.copy()
        A[0, 0] = -10.0 * abs(A[0, 0])
        return A

    def put(i, j, v):
        def f(A):
            A = A.copy()
            A[i, j] = v
            if i != j:
                A[j, i] = v
            return A
        return f

    for id, name, edit, names in [
        ("K-not-symmetric", "K.mtx", matrix("mtx/K.mtx", bump01, "K[0,1] changed", symmetry="general"), None),
        ("K-indefinite", "K.mtx", matrix("mtx/K.mtx", neg00, "K[0,0] negative"), None),
        ("M-negative", "M.mtx", matrix("mtx/M.mtx", lambda A: -A, "M negated"), None),
        ("M-not-symmetric", "M.mtx", matrix("mtx/M.mtx", bump01, "M[0,1] changed", symmetry="general"), None),
        ("K-nan", "K.mtx", matrix("mtx/K.mtx", put(1, 1, float("nan")), "K[1,1] = nan"), None),
        ("K-inf", "K.mtx", matrix("mtx/K.mtx", put(0, 2, float("inf")), "K[0,2] = inf"), None),
        ("M-nan", "M.mtx", matrix("mtx/M.mtx", put(2, 2, float("nan")), "M[2,2] = nan"), None),
        ("M-inf", "M.mtx", matrix("mtx/M.mtx", put(0, 0, float("inf")), "M[0,0] = inf"), None),
        ("K-zero", "K.mtx", matrix("mtx/K.mtx", lambda A: 0 * A, "K = 0"), None),
        ("K-complex", "K.mtx", matrix("mtx/K.mtx", lambda A: A, "complex field", field="complex"), None),
        ("K-pattern-only", "K.mtx", pattern_matrix("mtx/K.mtx"), None),
        ("K-smaller", "K.mtx", matrix("mtx/K.mtx", lambda A: A[:-1, :-1], "one row and column fewer"), None),
        ("M-larger", "M.mtx", matrix("mtx/M.mtx", lambda A: __import__("numpy").pad(A, ((0, 1), (0, 1))) + __import__("numpy").eye(A.shape[0] + 1), "one row and column more"), ("M.mtx", "K.mtx")),
        ("K-garbage", "K.mtx", write("mtx/K.mtx", "this is not a matrix\n1 2 3\n"), None),
        ("K-not-utf8", "K.mtx", write("mtx/K.mtx", b"%%MatrixMarket matrix coordinate real general\n" + NOT_UTF8), None),
        ("K-missing", "K.mtx", remove("mtx/K.mtx"), None),
        ("nodes-csv-missing", "nodes.csv", remove("mtx/nodes.csv"), None),
        ("nodes-csv-not-utf8", "nodes.csv", prepend_bytes("mtx/nodes.csv", NOT_UTF8), None),
        ("nodes-csv-garbage", "nodes.csv", write("mtx/nodes.csv", "\x00\x01garbage;;;\n"), None),
        ("nodes-csv-nan-coordinate", "nodes.csv",
         transform("mtx/nodes.csv", _node2_at_nan, "node 2 at x = nan"), None),
        ("nodes-csv-duplicate-id", "nodes.csv",
         transform("mtx/nodes.csv", lambda t: t + "1,3.0,0.0,0.0\n", "node 1 twice"), None),
        ("dofs-csv-garbage", "dofs.csv", write("mtx/dofs.csv", "index,node,direction\nfoo,bar\n\x07\n"), None),
        ("dofs-csv-not-utf8", "dofs.csv", prepend_bytes("mtx/dofs.csv", NOT_UTF8), None),
        ("dofs-csv-empty", "dofs.csv", write("mtx/dofs.csv", ""), None),
        ("dofs-csv-bad-direction", "dofs.csv",
         transform("mtx/dofs.csv", lambda t: t.replace(",ux\n", ",up\n", 1), "direction 'up'"), None),
        ("dofs-csv-index-negative", "dofs.csv",
         transform("mtx/dofs.csv", lambda t: t.replace("\n0,", "\n-1,", 1), "index -1"), None),
        ("deck-nodes-not-utf8", "deck_nodes.txt", prepend_bytes("mtx/deck_nodes.txt", NOT_UTF8), None),
        ("deck-nodes-unknown", "deck_nodes.txt", write("mtx/deck_nodes.txt", "0\n99\n"), None),
        ("transform-wrong-shape", "T.mtx", None, None),
        ("mass-key-integer", "bridge.yaml", yset("mtx/bridge.yaml", {"mass": 5}), None),
        ("damping-modes-1-500", "bridge.yaml",
         yset("mtx/bridge.yaml", {"damping": {"modes": [1, 500], "ratio": 0.02}}), None),
    ]:
        edits = [edit] if edit is not None else []
        if id == "transform-wrong-shape":
            edits = [write("mtx/T.mtx", "%%MatrixMarket matrix coordinate real general\n3 3 1\n1 1 1.0\n"),
                     transform("mtx/bridge.yaml", lambda t: t + "transform: T.mtx\n", "transform: T.mtx")]
        case(f"mtx-{id}", "matrix_market", "matrix_market", MODES_MTX, *edits,
             names=names or (name,))


# ==========================================================================================
# bridge topology: damping modes, node ids, elements
# ==========================================================================================

def _topology():
    B = ("bridge.yaml",)
    for id, changes in [
        ("damping-modes-1-500", {"damping": {"modes": [1, 500], "ratio": 0.02}}),
        ("damping-modes-1-13", {"damping": {"modes": [1, 13], "ratio": 0.02}}),
        ("damping-modes-0-2", {"damping": {"modes": [0, 2], "ratio": 0.02}}),
        ("damping-modes-float", {"damping": {"modes": [1, 2.5], "ratio": 0.02}}),
        ("damping-modes-text", {"damping": {"modes": "1-5", "ratio": 0.02}}),
        ("support-node-unknown", {"supports[1].node": 99}),
        ("support-node-2e9", {"supports[1].node": 2000000000}),
        ("support-node-negative", {"supports[1].node": -1}),
        ("element-unknown-node", {"elements[0]": {"id": "beam", "type": "beam",
                                                  "nodes": [0, 1, 2, 3, 9], "section": "beam",
                                                  "deck": True}}),
        ("chain-unknown-node", {"elements[0].chain": [0, 7]}),
        ("zero-length-element", {"nodes[1]": [5, 25.0, 0.0],
                                 "elements[1]": {"id": "stub", "nodes": [4, 5], "section": "beam"}}),
        ("duplicate-node-id", {"nodes[1]": [2, 3.0, 0.0]}),
        ("lumped-mass-unknown-node", {"masses": [{"node": 42, "mass": 1000.0}]}),
        ("lane-unknown-node", {"lanes[0].chain": [0, 9]}),
        ("rigid-link-to-itself", {"rigid_links": [{"master": 1, "slave": 1}]}),
        ("rigid-link-unknown-slave", {"rigid_links": [{"master": 1, "slave": 77}]}),
        ("mechanism", {"supports": [{"node": 0, "fix": ["uz"]}]}),
        ("no-supports", {"supports": DELETE}),
        ("deck-node-unknown", {"deck": {"nodes": [99]}}),
        ("section-unknown", {"elements[0].section": "girder"}),
        ("material-unknown", {"sections.beam.material": "concrete"}),
    ]:
        case(f"bridge-{id}", "bridge", "topology", MODES, br(**changes), names=B)
    # node ids and positions the scenario names that the bridge does not have
    S = ("scenario.yaml",)
    for id, changes in [
        ("output-node-2e9", {"outputs.bridge[0].node": 2000000000}),
        ("output-node-unknown", {"outputs.bridge[0].node": 99}),
        ("section-point-node-unknown", {"outputs.points": [{"name": "P", "north": 99, "south": 2}]}),
        ("lane-output-off-the-deck", {"outputs.bridge[1]": {"name": "q", "lane": "lane1", "s": 500.0}}),
        ("lane-unknown", {"vehicles[0].lane": "lane9"}),
        ("body-point-body-unknown", {"outputs.body_points[0].body": "chassis"}),
        ("vehicle-output-dof-unknown", {"outputs.vehicle.dof": "mass.pitch"}),
        ("vehicle-output-vehicle-unknown", {"outputs.vehicle.name": "truck9"}),
    ]:
        case(f"scenario-{id}", "scenario", "topology", SIM, scn(**changes), names=S)
    V = ("sprung_mass.yaml",)
    for id, changes in [
        ("ends-same-body", {"spring_dampers[0].ends": ["mass", "mass"]}),
        ("ends-unknown-body", {"spring_dampers[0].ends": ["chassis", "wheel"]}),
        ("contact-attached-to-nothing", {"spring_dampers": DELETE}),
        ("keep-dofs-unknown", {"keep_dofs": ["mass.pitch"]}),
        ("duplicate-names", {"contacts[0].name": "mass"}),
    ]:
        case(f"vehicle-{id}", "vehicle", "topology", COMPILE, veh(**changes), names=V)
    case("mtx-dof-index-beyond-matrix", "matrix_market", "matrix_market", MODES_MTX,
         transform("mtx/dofs.csv", lambda t: t.replace("\n0,", "\n99,", 1), "index 99"),
         names=("dofs.csv",))
    # the same bridge mistakes met through a scenario
    case("scenario-bridge-damping-modes-1-500", "bridge", "topology", SIM,
         br(damping={"modes": [1, 500], "ratio": 0.02}), names=B)
    case("scenario-bridge-zero-length-element", "bridge", "topology", SIM,
         br(**{"nodes[1]": [5, 25.0, 0.0],
               "elements[1]": {"id": "stub", "nodes": [4, 5], "section": "beam"}}), names=B)


# ==========================================================================================
# output names (summary.json keys) that collide
# ==========================================================================================

def _outputs():
    S = ("scenario.yaml",)
    mid = {"name": "mid", "node": 2, "dof": "uz"}
    for id, changes in [
        ("name-and-name-acceleration", {"outputs.bridge": [mid, {"name": "mid.acceleration", "node": 1, "dof": "uz"}]}),
        ("name-and-name-static", {"outputs.bridge": [mid, {"name": "mid.static", "node": 1, "dof": "uz"}]}),
        ("duplicate-bridge-names", {"outputs.bridge": [mid, {"name": "mid", "node": 1, "dof": "uz"}]}),
        ("duplicate-body-points", {"outputs.body_points": [
            {"name": "seat", "vehicle": "mass", "body": "mass", "at": [0.0, 0.0, 1.0]},
            {"name": "seat", "vehicle": "mass", "body": "mass", "at": [0.0, 0.0, 2.0]}]}),
        ("body-point-named-like-bridge-output", {"outputs.body_points[0].name": "mid"}),
        ("bridge-output-named-like-body-point-acceleration", {"outputs.bridge[1]": {"name": "seat.acceleration", "node": 1, "dof": "uz"}}),
        ("bridge-output-named-like-vehicle-dof", {"outputs.bridge[1]": {"name": "mass/mass.z", "node": 1, "dof": "uz"}}),
        ("bridge-output-named-like-contact-force", {"outputs.bridge[1]": {"name": "mass/wheel", "node": 1, "dof": "uz"}}),
        ("section-point-rx-and-bridge-output", {"outputs.points": [{"name": "P", "node": 2}],
                                                "outputs.bridge[1]": {"name": "P_rx", "node": 1, "dof": "ry"}}),
        ("duplicate-vehicle-outputs", {"outputs.vehicle": [{"name": "mass", "dof": "mass.z"},
                                                           {"name": "mass", "dof": "mass.z"}]}),
    ]:
        case(f"outputs-{id}", "scenario", "outputs", SIM, scn(**changes), names=S)


# ==========================================================================================
# size bombs: must fail fast, before allocating
# ==========================================================================================

def _size():
    B, S, W = ("bridge.yaml",), ("scenario.yaml",), ("sweep.yaml",)
    big = 200_000_000
    case("size-bridge-node-range-2e8", "bridge", "size", MODES,
         br(**{"nodes[0].id_range": [0, big]}), names=B)
    case("size-bridge-node-range-negative-to-positive", "bridge", "size", MODES,
         br(**{"nodes[0].id_range": [-big // 2, big // 2]}), names=B)
    case("size-bridge-chain-2e8-ids", "bridge", "size", MODES,
         br(**{"elements[0].chain": [0, big]}), names=B)
    case("size-bridge-lane-chain-2e8-ids", "bridge", "size", MODES,
         br(**{"lanes[0].chain": [0, big]}), names=B)
    case("size-scenario-bridge-node-range-2e8", "bridge", "size", SIM,
         br(**{"nodes[0].id_range": [0, big]}), names=B)
    case("size-scenario-end-time-1e7", "scenario", "size", SIM, scn(end={"time": 1.0e7}), names=S)
    case("size-scenario-end-tail-1e7", "scenario", "size", SIM, scn(end={"tail": 1.0e7}), names=S)
    case("size-scenario-dt-1e-9", "scenario", "size", SIM, scn(**{"integrator.dt": 1.0e-9}), names=S)
    case("size-scenario-roughness-points-2e9", "scenario", "size", SIM,
         scn(roughness={"psd": "eq5", "Ar": 2.0e-5, "length": 256, "points": 2_000_000_000}), names=S)
    case("size-scenario-roughness-average-of-1e9", "scenario", "size", SIM,
         scn(roughness={"psd": "eq5", "Ar": 2.0e-5, "length": 64, "points": 1024,
                        "average_of": 1_000_000_000}), names=S)
    case("size-scenario-20000-vehicles", "scenario", "size", SIM,
         transform("scenario.yaml", lambda t: t.replace(
             "  - {name: mass, vehicle: sprung_mass.yaml, lane: lane1, start: 4.0, speed: 20.0}",
             "  - &v {vehicle: sprung_mass.yaml, lane: lane1, start: 4.0, speed: 20.0}\n"
             + "  - *v\n" * 19999).replace("vehicle: {name: mass, dof: mass.z}", "vehicle: []")
                   .replace("    - {name: seat, vehicle: mass, body: mass, at: [0.0, 0.0, 1.0]}\n", ""),
             "20 000 vehicles by alias"), names=S)
    case("size-roughness-cli-points-2e9-text", "cli", "size", ROUGH + ("--points", "2e9"),
         names=("--points",))
    # an option that overrides the file: the option is the bad input, not the file's line
    case("size-roughness-cli-points-2e9-over-file", "cli", "size", ROUGH + ("--points", "2000000000"),
         names=("--points", "command line"))
    case("size-roughness-cli-length-1e9-points-2e9", "cli", "size",
         ROUGH_CLI + ("--class", "A", "--length", "1e9", "--points", "2000000000"),
         names=("--points", "command line"))
    case("size-roughness-cli-average-of-1e9-over-file", "cli", "size",
         ROUGH + ("--average-of", "1000000000"), names=("--average-of", "command line"))
    case("size-roughness-file-points-2e9", "roughness", "size", ROUGH,
         yset("road.yaml", {"roughness.points": 2_000_000_000}), names=("road.yaml",))
    case("size-sweep-grid-1e9-runs", "sweep", "size", SWEEP,
         yset("sweep.yaml", {"axes": {"speeds": {"start": 1.0, "count": 1000},
                                      "vehicles[0].start": {"start": 3.0, "count": 1000, "step": 0.001},
                                      "vehicles[0].parameters.kv": {"start": 1.0e6, "count": 1000, "step": 1.0}}}),
         names=W)
    case("size-sweep-axis-count-1e9", "sweep", "size", SWEEP,
         yset("sweep.yaml", {"axes.speeds": {"start": 1.0, "count": 1_000_000_000}}), names=W)
    case("size-sweep-axis-num-1e9", "sweep", "size", SWEEP,
         yset("sweep.yaml", {"axes.speeds": {"start": 10.0, "stop": 30.0, "num": 1_000_000_000}}), names=W)
    case("size-casestudy-ting-kau-seeds-1e9", "casestudy", "size", STUDY,
         write("study.yaml", _ting_kau_study().replace("seeds: {start: 1, count: 5}",
                                                        "seeds: {start: 1, count: 1000000000}")),
         names=("study.yaml",))
    bomb = alias_bomb()
    case("size-alias-bomb-scenario-description", "scenario", "size", SIM,
         sub("scenario.yaml", "description: corpus base run", "description:\n" + bomb), names=S)
    case("size-alias-bomb-vehicle-description", "vehicle", "size", COMPILE,
         sub("sprung_mass.yaml", "description: 1-DOF moving sprung mass (Yang & Yau 1997)",
             "description:\n" + bomb), names=("sprung_mass.yaml",))
    case("size-alias-bomb-bridge-description", "bridge", "size", MODES,
         sub("bridge.yaml", "name: tiny_beam", "name: tiny_beam\ndescription:\n" + bomb), names=B)
    case("size-alias-bomb-sweep-description", "sweep", "size", SWEEP,
         sub("sweep.yaml", "description: corpus base sweep", "description:\n" + bomb), names=W)
    case("size-alias-bomb-in-scenario-of-sweep", "sweep", "size", SWEEP,
         sub("scenario.yaml", "description: corpus base run", "description:\n" + bomb),
         names=("scenario.yaml",))
    case("size-alias-bomb-roughness-seed", "roughness", "size", ROUGH,
         transform("road.yaml", lambda t: "bomb:\n" + bomb + "\n" + t.replace("  seed: 1", "  seed: *l8"),
                   "seed is an alias bomb"), names=("road.yaml",))


def _ting_kau_study() -> str:
    """The shipped case study, its scenario named by absolute path (read, never run)."""
    text = (TING_KAU / "study.yaml").read_text(encoding="utf-8")
    return text.replace("scenario: scenario.yaml", f"scenario: {TING_KAU / 'scenario.yaml'}")


# ==========================================================================================
# output places
# ==========================================================================================

def _places():
    taken = (TAKEN, "-o", "--output", "--outdir")
    under = f"{TAKEN}/sub"
    for cmd, argv in [("simulate", ("simulate", "scenario.yaml", "--no-progress", "-o")),
                      ("roughness", ("roughness", "road.yaml", "-o")),
                      ("compile", ("compile", "sprung_mass.yaml", "-o")),
                      ("sweep", ("sweep", "sweep.yaml", "--workers", "1", "--no-progress", "-o")),
                      ("casestudy", ("casestudy", "study.yaml", "--quiet", "-o"))]:
        case(f"{cmd}-o-empty", "cli", "places", argv + ("",), names=("-o", "--output", "--outdir"))
        case(f"{cmd}-o-existing-file", "cli", "places", argv + (TAKEN,), names=taken)
        case(f"{cmd}-o-under-a-file", "cli", "places", argv + (under,), names=taken)
    for cmd, argv in [("simulate", ("simulate", "scenario.yaml", "--no-progress", "-o")),
                      ("roughness", ("roughness", "road.yaml", "-o"))]:
        case(f"{cmd}-o-working-folder", "cli", "places", argv + (".",), names=("-o", "--output", "--outdir"))
    ex = ("modes", "bridge.yaml", "-n", "3", "-o")
    case("modes-export-empty", "cli", "places", ex + ("",), names=("-o",))
    case("modes-export-existing-file", "cli", "places", ex + (TAKEN,), names=(TAKEN, "-o"))
    case("modes-export-under-a-file", "cli", "places", ex + (under,), names=(TAKEN, "-o"))


# ==========================================================================================
# module: abuses
# ==========================================================================================

CWD_MODULE = '''"""A module in the working directory posing as a generated vehicle."""
import pathlib
pathlib.Path("IMPORTED_FROM_CWD").write_text("this module ran")
print("imported from the working directory")
PARAM_NAMES = ()
def stamp(*args):
    return None
'''


def _tampered_generated() -> str:
    """The shipped generated sprung-mass module with one line of code added at its end."""
    text = (ROOT / "generated" / "sprung_mass.py").read_text(encoding="utf-8")
    return text + '\nprint("imported from the working directory")\n'


def _stdlib() -> str:
    import sysconfig
    return sysconfig.get_paths()["stdlib"]


def _module():
    S = ("module", "scenario.yaml")
    no_vehicle = {"vehicles[0].vehicle": DELETE}
    for id, value, forbid in [
        ("this", "this", (ZEN,)),
        ("os", "os", ()),
        ("empty", "", ()),
        ("relative", ".sprung_mass", ()),
        ("relative-parent", "..vbgen_generated.sprung_mass", ()),
        ("integer", 5, ()),
        ("null", None, ()),
        ("package-not-module", "vbgen_generated", ()),
        ("vbgen-internal", "vbgen.cli", ()),
    ]:
        case(f"module-{id}", "scenario", "module", SIM,
             scn(**no_vehicle, **{"vehicles[0].module": value}), names=S, forbid=forbid)
    case("module-in-working-directory", "scenario", "module", SIM,
         write("myveh.py", CWD_MODULE), scn(**no_vehicle, **{"vehicles[0].module": "myveh"}),
         names=S, forbid=("imported from the working directory",))
    case("module-package-in-working-directory", "scenario", "module", SIM,
         write("evilpkg/__init__.py", CWD_MODULE),
         scn(**no_vehicle, **{"vehicles[0].module": "evilpkg"}),
         names=S, forbid=("imported from the working directory",))
    case("module-this-in-sweep-base", "sweep", "module", SWEEP,
         scn(**no_vehicle, **{"vehicles[0].module": "this"}), names=S, forbid=(ZEN,))
    # module: {name, path}: a folder the scenario names; only modules as vbgen wrote them
    case("module-folder-hand-written", "scenario", "module", SIM,
         write("mods/myveh.py", CWD_MODULE),
         scn(**no_vehicle, **{"vehicles[0].module": {"name": "myveh", "path": "mods"}}),
         names=S, forbid=("imported from the working directory",))
    case("module-folder-tampered-generated", "scenario", "module", SIM,
         write("mods/sprung_mass.py", _tampered_generated()),
         scn(**no_vehicle, **{"vehicles[0].module": {"name": "sprung_mass", "path": "mods"}}),
         names=S, forbid=("imported from the working directory",))
    case("module-folder-this-from-stdlib", "scenario", "module", SIM,
         scn(**no_vehicle, **{"vehicles[0].module": {"name": "this", "path": _stdlib()}}),
         names=S, forbid=(ZEN,))
    case("module-folder-dotted-name", "scenario", "module", SIM,
         scn(**no_vehicle, **{"vehicles[0].module": {"name": "os.path", "path": "."}}), names=S)
    case("module-folder-path-missing", "scenario", "module", SIM,
         scn(**no_vehicle, **{"vehicles[0].module": {"name": "sprung_mass", "path": "nowhere"}}),
         names=S)
    case("module-folder-typo-key", "scenario", "module", SIM,
         scn(**no_vehicle, **{"vehicles[0].module": {"name": "sprung_mass", "pth": "mods"}}),
         names=S)
    case("module-cache-name-unknown", "scenario", "module", SIM,
         scn(**no_vehicle, **{"vehicles[0].module": "vbgen_cache.v_0000"}), names=S)
    case("module-stale-for-vehicle-file", "scenario", "module", SIM,
         veh(**{"parameters.kv": 1.6e6}),
         scn(**{"vehicles[0].module": "vbgen_generated.sprung_mass"}), names=S)


# ==========================================================================================
# the command line
# ==========================================================================================

def _cli():
    for id, args, names in [
        ("points-negative", ("--points", "-16"), "--points"),
        ("points-odd", ("--points", "17"), "--points"),
        ("points-text", ("--points", "many"), "--points"),
        ("length-negative", ("--length", "-1"), "--length"),
        ("length-nan", ("--length", "nan"), "--length"),
        ("length-inf", ("--length", "inf"), "--length"),
        ("class-Z", ("--class", "Z"), "--class"),
        ("psd-unknown", ("--psd", "pink"), "--psd"),
        ("band-reversed", ("--band", "2.0", "0.1"), "--band"),
        ("seed-negative", ("--seed", "-1"), "--seed"),
        ("average-of-zero", ("--average-of", "0"), "--average-of"),
        ("tracks-unknown", ("--tracks", "three"), "--tracks"),
        ("Ar-negative", ("--psd", "eq5", "--Ar=-2e-5"), "--Ar"),   # '=': argparse takes -2e-5 for an option
        ("Ar-zero", ("--psd", "eq5", "--Ar", "0"), "--Ar"),
        ("w-negative", ("--psd", "power", "--Ar", "2e-5", "--w", "-2"), "--w"),
        ("patch-length-negative", ("--patch-length", "-0.2"), "--patch-length"),
        ("gauge-inf", ("--tracks", "coherent", "--gauge", "inf", "--coherence", "exponential",
                       "--rho", "2"), "--gauge"),
        ("coherence-unknown", ("--tracks", "coherent", "--gauge", "1.8", "--coherence", "magic"),
         "--coherence"),
    ]:
        road = () if "--psd" in args or "--class" in args else ("--class", "B")
        # the option, or at least "the command line", must be named (there is no file)
        case(f"cli-roughness-{id}", "cli", "cli", ROUGH_CLI + road + args,
             names=(names, "command line"))
    # an option that overrides a file's value: the option is the bad input, not the file
    for id, args, opt in [("class-Z", ("--class", "Z"), "--class"),
                          ("points-odd", ("--points", "2047"), "--points"),
                          ("seed-negative", ("--seed", "-3"), "--seed"),
                          ("length-zero", ("--length", "0"), "--length")]:
        case(f"cli-roughness-{id}-over-file", "cli", "cli", ROUGH + args,
             names=(opt, "command line"))
    case("cli-roughness-file-missing", "cli", "cli", ("roughness", "nowhere.yaml", "-o", "out"),
         names=("nowhere.yaml",))
    case("cli-roughness-file-is-a-folder", "cli", "cli", ("roughness", "mtx", "-o", "out"),
         names=("mtx",))
    for id, argv, names in [
        ("modes-n-zero", ("modes", "bridge.yaml", "-n", "0"), ("-n",)),
        ("modes-n-negative", ("modes", "bridge.yaml", "-n", "-5"), ("-n",)),
        ("modes-n-text", ("modes", "bridge.yaml", "-n", "ten"), ("-n", "--modes")),
        ("modes-file-missing", ("modes", "nowhere.yaml"), ("nowhere.yaml",)),
        ("modes-file-is-a-folder", ("modes", "mtx"), ("mtx",)),
        ("simulate-solver-unknown", SIM + ("--solver", "cholesky"), ("--solver",)),
        ("simulate-file-missing", ("simulate", "nowhere.yaml", "-o", "out"), ("nowhere.yaml",)),
        ("simulate-file-is-a-folder", ("simulate", "mtx", "-o", "out"), ("mtx",)),
        ("simulate-no-output", ("simulate", "scenario.yaml"), ("-o", "--output")),
        ("sweep-workers-zero", SWEEP[:4] + ("--workers", "0"), ("--workers",)),
        ("sweep-retries-negative", SWEEP + ("--retries", "-1"), ("--retries",)),
        ("sweep-connect-timeout-zero", SWEEP + ("--connect-timeout", "0"), ("--connect-timeout",)),
        ("sweep-run-fn-no-colon", SWEEP + ("--run-fn", "nocolon"), ("--run-fn",)),
        ("sweep-run-fn-missing-module", SWEEP + ("--run-fn", "no_such_module_xyz:run"), ("--run-fn",)),
        ("sweep-scheduler-unreachable", ("sweep", "sweep.yaml", "-o", "out", "--no-progress",
                                         "--scheduler", "tcp://127.0.0.1:9", "--connect-timeout", "1"),
         ("--scheduler", "127.0.0.1:9")),
        ("sweep-scheduler-not-an-address", ("sweep", "sweep.yaml", "-o", "out", "--no-progress",
                                            "--scheduler", "not an address", "--connect-timeout", "1"),
         ("--scheduler", "not an address")),
        ("verify-unknown-case", ("verify", "no_such_case"), ("no_such_case",)),
        ("compile-file-missing", ("compile", "nowhere.yaml", "-o", "gen"), ("nowhere.yaml",)),
        ("compile-file-is-a-folder", ("compile", "mtx", "-o", "gen"), ("mtx",)),
        ("compile-no-file", ("compile",), ("VEHICLE.yaml", "vehicles")),
        ("compile-same-name-twice", ("compile", "sprung_mass.yaml", "copy.yaml", "-o", "gen"),
         ("copy.yaml",)),
        ("casestudy-file-missing", ("casestudy", "nowhere.yaml", "-o", "out"), ("nowhere.yaml",)),
        ("casestudy-solver-unknown", STUDY + ("--solver", "modal"), ("--solver",)),
        ("unknown-command", ("frobnicate",), ("frobnicate",)),
        ("unknown-option", ("modes", "bridge.yaml", "--colour"), ("--colour",)),
    ]:
        edits = ()
        if id == "compile-same-name-twice":
            edits = (write("copy.yaml", (ROOT / "vehicles" / "sprung_mass.yaml").read_text(encoding="utf-8")),)
        case(f"cli-{id}", "cli", "cli", argv, *edits, names=names)


# ==========================================================================================
# sweep, case study and roughness files
# ==========================================================================================

def _sweep():
    W, S = ("sweep.yaml",), ("scenario.yaml",)
    for id, cls, changes, names in [
        ("retries-negative", "physics", {"retries": -1}, W),
        ("retries-text", "types", {"retries": "twice"}, W),
        ("retries-float", "types", {"retries": 1.5}, W),
        ("axes-list", "types", {"axes": ["speeds"]}, W),
        ("axis-empty", "types", {"axes.speeds": []}, W),
        ("axis-scalar", "types", {"axes.speeds": 15.0}, W),
        ("axis-repeated-value", "types", {"axes.speeds": [15.0, 15.0]}, W),
        ("speeds-text", "types", {"axes.speeds": ["fast", "slow"]}, W),
        ("speeds-negative", "physics", {"axes.speeds": [-10.0, 10.0]}, W),
        ("field-typo", "types", {"axes": {"vehicles[0].sped": [1.0, 2.0]}}, W),
        ("field-bad-syntax", "types", {"axes": {"vehicles[x].speed": [1.0, 2.0]}}, W),
        ("parameter-typo", "types", {"axes": {"vehicles[0].parameters.kz": [1.0, 2.0]}}, W),
        ("parameter-text", "types", {"axes": {"vehicles[0].parameters.kv": ["soft", "hard"]}}, W),
        ("parameter-stiffness-negative", "physics",
         {"axes": {"vehicles[0].parameters.kv": [-1.0e6, 1.0e6]}}, W),
        ("parameter-mass-zero", "physics", {"axes": {"vehicles[0].parameters.Mv": [0.0, 5750.0]}}, W),
        ("dt-axis-negative", "physics", {"axes": {"integrator.dt": [-0.002, 0.002]}}, W),
        ("dt-axis-text", "types", {"axes": {"integrator.dt": ["fine", "coarse"]}}, W),
        ("zip-unequal", "types", {"axes": {"speeds": [15.0, 20.0], "vehicles[0].start": [3.0]},
                                  "zip": [["speeds", "vehicles[0].start"]]}, W),
        ("zip-unknown-axis", "types", {"zip": [["speeds", "seeds"]]}, W),
        ("zip-text", "types", {"zip": "some"}, W),
        ("seeds-without-roughness", "types", {"axes": {"seeds": [1, 2]}}, W),
        ("scenario-missing", "types", {"scenario": "nowhere.yaml"}, ("nowhere.yaml",)),
        ("scenario-integer", "types", {"scenario": 5}, W),
        ("scenario-list", "types", {"scenario": [1, 2]}, W),
        ("base-dir-missing", "types", {"base_dir": "nowhere"}, ("nowhere",)),
        ("comfort-at-two-numbers", "types", {"comfort": [{"name": "seat", "body": "mass", "at": [0.0, 1.0]}]}, W),
        ("comfort-axis-unknown", "types", {"comfort": [{"name": "seat", "body": "mass", "at": [0.0, 0.0, 1.0], "axis": "w"}]}, W),
        ("comfort-body-unknown", "types", {"comfort": [{"name": "seat", "body": "chassis", "at": [0.0, 0.0, 1.0]}]}, W),
        ("comfort-map", "types", {"comfort": {"name": "seat", "body": "mass"}}, W),
    ]:
        case(f"sweep-{id}", "sweep", cls, SWEEP, yset("sweep.yaml", changes), names=names)
    case("sweep-empty-file", "sweep", "types", SWEEP, write("sweep.yaml", ""), names=W)
    case("sweep-file-is-a-list", "sweep", "types", SWEEP, write("sweep.yaml", "- scenario.yaml\n"), names=W)
    case("sweep-not-utf8", "sweep", "types", SWEEP, prepend_bytes("sweep.yaml", b"# " + NOT_UTF8), names=W)
    case("sweep-tab-indent", "sweep", "types", SWEEP, sub("sweep.yaml", "  speeds:", "\tspeeds:"), names=W)
    case("sweep-duplicate-key", "sweep", "types", SWEEP,
         sub("sweep.yaml", "retries: 0", "retries: 0\nretries: 3"), names=W)
    case("sweep-typo-top-key", "sweep", "types", SWEEP, sub("sweep.yaml", "axes:", "axis:"), names=W)
    case("sweep-base-scenario-dt-negative", "sweep", "physics", SWEEP,
         scn(**{"integrator.dt": -0.002}), names=S)
    case("sweep-base-scenario-typo", "sweep", "types", SWEEP,
         sub("scenario.yaml", "outputs:", "outptus:"), names=S)
    case("sweep-base-vehicle-mass-negative", "sweep", "physics", SWEEP,
         veh(**{"bodies[0].mass": -5750}), names=("sprung_mass.yaml",))


def _casestudy():
    C, SS = ("study.yaml",), ("study_scenario.yaml",)
    case("casestudy-empty-file", "casestudy", "types", STUDY, write("study.yaml", ""), names=C)
    case("casestudy-file-is-a-list", "casestudy", "types", STUDY,
         write("study.yaml", "- study_scenario.yaml\n"), names=C)
    case("casestudy-not-utf8", "casestudy", "types", STUDY,
         prepend_bytes("study.yaml", b"# " + NOT_UTF8), names=C)
    case("casestudy-typo-top-key", "casestudy", "types", STUDY,
         sub("study.yaml", "retries: 0", "retires: 0"), names=C)
    case("casestudy-retries-negative", "casestudy", "physics", STUDY,
         yset("study.yaml", {"retries": -1}), names=C)
    case("casestudy-speeds-text", "casestudy", "types", STUDY,
         yset("study.yaml", {"axes.speeds_kmh": ["slow", "fast"]}), names=C)
    case("casestudy-no-section-points", "casestudy", "types", STUDY,
         yset("study_scenario.yaml", {"outputs.points": DELETE}), names=SS)
    case("casestudy-static-run-false", "casestudy", "types", STUDY,
         yset("study_scenario.yaml", {"static_run": False}), names=SS)
    case("casestudy-static-run-no-string", "casestudy", "types", STUDY,
         yset("study_scenario.yaml", {"static_run": "no"}), names=SS)
    case("casestudy-point-node-unknown", "casestudy", "topology", STUDY,
         yset("study_scenario.yaml", {"outputs.points[0].north": 99}), names=SS)
    case("casestudy-scenario-missing", "casestudy", "types", STUDY,
         yset("study.yaml", {"scenario": "nowhere.yaml"}), names=("nowhere.yaml",))
    case("casestudy-scenario-override-mass-negative", "casestudy", "physics", STUDY,
         yset("study_scenario.yaml", {"vehicles[0].parameters": {"Mv": -5750}}), names=SS)
    case("casestudy-ting-kau-typo-key", "casestudy", "types", STUDY,
         write("study.yaml", _ting_kau_study().replace("retries: 0", "retires: 0")), names=C)
    case("casestudy-ting-kau-speeds-negative", "casestudy", "physics", STUDY,
         write("study.yaml", _ting_kau_study().replace("speeds_kmh: [40, 60, 80]",
                                                        "speeds_kmh: [-40, 60, 80]")), names=C)
    case("casestudy-ting-kau-seeds-text", "casestudy", "types", STUDY,
         write("study.yaml", _ting_kau_study().replace("seeds: {start: 1, count: 5}",
                                                        "seeds: [one, two]")), names=C)


def _roughness():
    R = ("road.yaml",)
    for id, cls, changes in [
        ("class-Z", "types", {"roughness.class": "Z"}),
        ("class-integer", "types", {"roughness.class": 2}),
        ("points-odd", "types", {"roughness.points": 2047}),
        ("points-float", "types", {"roughness.points": 2048.5}),
        ("points-text", "types", {"roughness.points": "many"}),
        ("seed-float", "types", {"roughness.seed": 1.5}),
        ("seed-negative", "physics", {"roughness.seed": -1}),
        ("band-text", "types", {"roughness.band": "wide"}),
        ("band-reversed", "physics", {"roughness.band": [2.0, 0.1]}),
        ("length-negative", "physics", {"roughness.length": -256}),
        ("length-text", "types", {"roughness.length": "long"}),
        ("tracks-bool", "types", {"roughness.tracks": True}),
        ("coherent-without-gauge", "types", {"roughness.tracks": "coherent"}),
        ("psd-integer", "types", {"roughness.psd": 5}),
        ("block-list", "types", {"roughness": ["iso8608", "B"]}),
        ("Gd-negative", "physics", {"roughness.class": DELETE, "roughness.Gd": -6.4e-5}),
    ]:
        case(f"roughness-{id}", "roughness", cls, ROUGH, yset("road.yaml", changes), names=R)
    case("roughness-empty-file", "roughness", "types", ROUGH, write("road.yaml", ""), names=R)
    case("roughness-file-is-a-list", "roughness", "types", ROUGH,
         write("road.yaml", "- psd: iso8608\n- class: B\n"), names=R)
    case("roughness-not-utf8", "roughness", "types", ROUGH,
         prepend_bytes("road.yaml", b"# " + NOT_UTF8), names=R)
    case("roughness-tab-indent", "roughness", "types", ROUGH,
         sub("road.yaml", "  class: B", "\tclass: B"), names=R)
    case("roughness-duplicate-key", "roughness", "types", ROUGH,
         sub("road.yaml", "  seed: 1", "  seed: 1\n  seed: 2"), names=R)
    case("roughness-typo-key", "roughness", "types", ROUGH,
         sub("road.yaml", "  class: B", "  clas: B"), names=R)


# ==========================================================================================
# round 2: other inputs of the same classes (ids r2-...)
# ==========================================================================================
#
# Tried and judged valid (vbgen is right to accept them, so they are not cases): a BOM or CRLF
# line ends in any Matrix Market or CSV file of an import, a symmetric .mtx listing the upper
# triangle, tabs as separators, an extra named column in nodes.csv, an 'integer' banner over
# whole values; a duplicate entry in a symmetric .mtx (summed, as the format's duplicates of a
# general file are documented to be); an expression wrapped in 190 parentheses; a roughness seed
# of 10**40 (numpy takes any integer); ISO class 'b' for 'B'; other top-level keys beside
# roughness: in a roughness file (a bridge or scenario file may be given); support 'node' and
# 'nodes' together (their union); end: {} (the defaults); bridge_modes: 0; a bridge output
# without a name (named bridge1); outputs.vehicle.dof: [] (no DOF recorded); a conditionally
# stable integrator without dt (vbgen picks a stable step); a sweep range with num: 1; a study
# scenario with point A only; a base value that every run's axis overrides; modes -n or a modal
# solver asking more modes than a small model has (all of them are given); --run-fn os:system
# (the runs fail, exit 1, as documented for a failing run function); a road of Ar = 1e3 (the run
# diverges and is stored incomplete, exit 1); integer lane and vehicle names (read as text).

NAN, INF = float("nan"), float("inf")
PWNED = "__import__('os').system('touch PWNED')"


def _r2_types_vehicle():
    V = ("sprung_mass.yaml",)
    for id, path, value in [
        ("mass-nan", "bodies[0].mass", NAN),
        ("mass-inf", "bodies[0].mass", INF),
        ("mass-expr-syntax", "bodies[0].mass", "Mv *"),
        ("mass-expr-import", "bodies[0].mass", PWNED),
        ("mass-expr-lambda", "bodies[0].mass", "(lambda: 5750)()"),
        ("mass-expr-attribute", "bodies[0].mass", "Mv.real"),
        ("mass-expr-subscript", "bodies[0].mass", "[5750][0]"),
        ("mass-expr-conditional", "bodies[0].mass", "Mv if Mv else 1"),
        ("mass-expr-comparison", "bodies[0].mass", "Mv > 1"),
        ("mass-expr-string", "bodies[0].mass", "'5750'"),
        ("mass-expr-unknown-function", "bodies[0].mass", "exp(8.66)"),
        ("mass-expr-two-arguments", "bodies[0].mass", "sqrt(Mv, 2)"),
        ("mass-expr-keyword-argument", "bodies[0].mass", "sqrt(x=Mv)"),
        ("mass-expr-walrus", "bodies[0].mass", "(x := Mv)"),
        ("mass-expr-fstring", "bodies[0].mass", "f'{Mv}'"),
        ("mass-expr-complex", "bodies[0].mass", "sqrt(-Mv)"),
        ("mass-expr-divide-by-zero", "bodies[0].mass", "Mv / (kv - kv)"),
        ("mass-expr-asin-domain", "bodies[0].mass", "Mv * asin(2)"),
        ("mass-expr-overflow", "bodies[0].mass", "1e200 * 1e200"),
        ("mass-expr-symbolic-exponent", "bodies[0].mass", "Mv ** kv"),
        ("mass-expr-dunder-name", "bodies[0].mass", "__builtins__"),
        ("cg-nan", "bodies[0].cg", [0, 0, NAN]),
        ("cg-expr-import", "bodies[0].cg", [0, 0, PWNED]),
        ("cg-four-numbers", "bodies[0].cg", [0, 0, 1.0, 2.0]),
        ("dofs-repeated", "bodies[0].dofs", ["z", "z"]),
        ("dofs-empty", "bodies[0].dofs", []),
        ("body-name-keyword", "bodies[0].name", "class"),
        ("body-name-dunder", "bodies[0].name", "__init__"),
        ("body-name-ground", "bodies[0].name", "ground"),
        ("spring-c-expr-syntax", "spring_dampers[0].c", "cv +* 2"),
        ("spring-c-expr-import", "spring_dampers[0].c", PWNED),
        ("spring-k-nan", "spring_dampers[0].k", NAN),
        ("spring-k-inf", "spring_dampers[0].k", INF),
        ("spring-k-bool", "spring_dampers[0].k", False),
        ("spring-direction-text", "spring_dampers[0].direction", "up"),
        ("spring-direction-nan", "spring_dampers[0].direction", [0, 0, NAN]),
        ("spring-name-text-with-dot", "spring_dampers[0].name", "sus.pension"),
        ("contact-at-nan", "contacts[0].at", [NAN, 0]),
        ("contact-at-three-numbers", "contacts[0].at", [0, 0, 0]),
        ("contact-at-expr-import", "contacts[0].at", [PWNED, 0]),
        ("contact-mass-nan", "contacts[0].mass", NAN),
        ("contact-mass-text", "contacts[0].mass", "light"),
        ("contact-track-unknown", "contacts[0].track", "middle"),
        ("keep-dofs-string", "keep_dofs", "mass.z"),
        ("keep-dofs-integers", "keep_dofs", [0]),
        ("keep-dofs-map", "keep_dofs", {"mass": "z"}),
        ("constraints-string", "constraints", "pivot"),
        ("constraints-no-kind", "constraints", [{"name": "tie", "bodies": ["mass", "mass"]}]),
        ("constraint-linear-terms-list", "constraints", [{"linear": "tie", "terms": ["mass.z"]}]),
        ("constraint-linear-coefficient-text", "constraints",
         [{"linear": "tie", "terms": {"mass.z": "one"}}]),
        ("constraint-linear-coefficient-import", "constraints",
         [{"linear": "tie", "terms": {"mass.z": PWNED}}]),
        ("parameter-expr-syntax", "parameters.kv", "1595e3 +"),
        ("parameter-expr-import", "parameters.kv", PWNED),
        ("parameter-expr-eval", "parameters.kv", "eval('1595e3')"),
        ("parameter-expr-exponent-17", "parameters.kv", "10 ** 17"),
        ("parameter-expr-power-tower", "parameters.kv", "9 ** 9 ** 9 ** 9"),
        ("parameter-expr-too-long", "parameters.kv", "1" + " + 1" * 120),
        ("parameter-expr-deep-unary", "parameters.kv", "-" * 300 + "1595e3"),
        ("parameter-name-keyword", "parameters", {"Mv": 5750, "kv": 1595e3, "cv": 0, "lambda": 1}),
        ("parameter-name-pi", "parameters", {"Mv": 5750, "kv": 1595e3, "cv": 0, "pi": 3}),
        ("parameter-name-function", "parameters", {"Mv": 5750, "kv": 1595e3, "cv": 0, "sqrt": 3}),
        ("parameter-name-import", "parameters", {"Mv": 5750, "kv": 1595e3, "cv": 0, "__import__": 3}),
        ("parameter-cycle", "parameters", {"Mv": "kv / 277", "kv": "Mv * 277", "cv": 0}),
        ("parameter-list-value", "parameters.cv", [0]),
        ("gravity-nan", "gravity", NAN),
        ("gravity-inf", "gravity", INF),
        ("gravity-expr-import", "gravity", PWNED),
        ("allow-tensile-integer", "allow_tensile", 1),
        ("name-path", "name", "../evil"),
        ("name-keyword", "name", "import"),
        ("name-dunder", "name", "__init__"),
        ("name-empty", "name", ""),
    ]:
        case(f"r2-vehicle-{id}", "vehicle", "types", COMPILE, veh(**{path: value}), names=V)
    H = ("half_car.yaml",)
    for id, changes in [
        ("inertia-text", {"bodies[0].inertia": "heavy"}),
        ("inertia-Jyy-nan", {"bodies[0].inertia": {"Jyy": NAN}}),
        ("inertia-Jyy-missing", {"bodies[0].inertia": {"Jxx": 100}}),
        ("inertia-unknown-key", {"bodies[0].inertia": {"Jyy": "Jyy", "Jqq": 1}}),
        ("inertia-expr-import", {"bodies[0].inertia": {"Jyy": PWNED}}),
        ("end-at-two-numbers", {"spring_dampers[0].ends[0].at": [1.2, 0]}),
        ("end-unknown-key", {"spring_dampers[0].ends[0]": {"bdy": "body", "at": [1.2, 0, 0.3]}}),
        ("end-body-and-contact", {"spring_dampers[0].ends[0]": {"body": "body", "contact": "patch_front"}}),
        ("dampers-map", {"dampers": {"name": "d", "c": 1, "ends": ["body", "front"]}}),
        ("pivot-one-body", {"constraints": [{"pivot": "p", "bodies": ["body"], "at": [1.2, 0, 0.3]}]}),
        ("pivot-at-two-numbers", {"constraints": [{"pivot": "p", "bodies": ["body", "front"], "at": [1.2, 0]}]}),
        ("pivot-direction-unknown", {"constraints": [{"pivot": "p", "bodies": ["body", "front"],
                                                      "at": [1.2, 0, 0.3], "directions": ["w"]}]}),
        ("pivot-directions-text", {"constraints": [{"pivot": "p", "bodies": ["body", "front"],
                                                    "at": [1.2, 0, 0.3], "directions": "z"}]}),
        ("pivot-at-nan", {"constraints": [{"pivot": "p", "bodies": ["body", "front"],
                                           "at": [NAN, 0, 0.3]}]}),
        ("pivot-unknown-body", {"constraints": [{"pivot": "p", "bodies": ["body", "chassis"],
                                                 "at": [1.2, 0, 0.3]}]}),
        ("pivot-both-kinds", {"constraints": [{"pivot": "p", "linear": "q", "bodies": ["body", "front"],
                                               "at": [1.2, 0, 0.3]}]}),
        ("linear-dof-not-of-body", {"constraints": [{"linear": "t", "terms": {"front.pitch": 1, "body.z": -1}}]}),
        ("linear-coefficient-nan", {"constraints": [{"linear": "t", "terms": {"front.z": NAN, "body.z": -1}}]}),
        ("keep-dofs-not-independent", {"constraints": [{"linear": "t", "terms": {"front.z": 1, "rear.z": -1}}],
                                       "keep_dofs": ["front.z", "rear.z"]}),
        ("constraints-remove-all", {"constraints": [{"linear": "t1", "terms": {"body.z": 1}},
                                                    {"linear": "t2", "terms": {"body.pitch": 1}},
                                                    {"linear": "t3", "terms": {"front.z": 1}},
                                                    {"linear": "t4", "terms": {"rear.z": 1}}]}),
        ("constraints-contradictory", {"constraints": [{"linear": "t1", "terms": {"front.z": 1, "rear.z": -1}},
                                                       {"linear": "t2", "terms": {"front.z": 1, "rear.z": -1}}]}),
    ]:
        cls = "topology" if id in ("pivot-unknown-body", "linear-dof-not-of-body",
                                   "keep-dofs-not-independent", "constraints-remove-all",
                                   "constraints-contradictory") else "types"
        case(f"r2-vehicle-half-car-{id}", "vehicle", cls, COMPILE_HALF,
             yset("half_car.yaml", changes), names=H)
    # the same vehicle mistakes met through other commands
    case("r2-simulate-vehicle-parameter-expr-import", "vehicle", "types", SIM,
         veh(**{"parameters.kv": PWNED}), names=V)
    case("r2-sweep-vehicle-parameter-expr-syntax", "vehicle", "types", SWEEP,
         veh(**{"parameters.kv": "1595e3 )"}), names=V)
    case("r2-simulate-vehicle-gravity-nan", "vehicle", "physics", SIM,
         veh(gravity=NAN), names=V)


def _r2_physics_vehicle():
    V, H = ("sprung_mass.yaml",), ("half_car.yaml",)
    for id, path, value in [
        ("spring-c-negative", "spring_dampers[0].c", -100),
        ("spring-k-expr-negative", "spring_dampers[0].k", "-kv"),
        ("direction-zero-vector", "spring_dampers[0].direction", [0, 0, 0]),
        ("direction-x-at-contact", "spring_dampers[0].direction", "x"),
        ("mass-expr-zero", "bodies[0].mass", "Mv - 5750"),
        ("mass-tiny", "bodies[0].mass", 1e-300),
        ("contact-mass-inf", "contacts[0].mass", INF),
    ]:
        case(f"r2-vehicle-{id}", "vehicle", "physics", COMPILE, veh(**{path: value}), names=V)
    for id, changes in [
        ("inertia-Jyy-zero", {"parameters.Jyy": 0}),
        ("inertia-Jyy-expr-negative", {"bodies[0].inertia": {"Jyy": "-Jyy"}}),
        ("tyre-stiffness-zero", {"parameters.ktf": 0}),
        ("tyre-stiffness-nan", {"parameters.ktr": NAN}),
        ("damping-negative-expr", {"parameters.csf": "-csr"}),
        ("dampers-negative", {"dampers": [{"name": "shock", "c": -1000, "ends": ["body", "front"]}]}),
        ("springs-to-ground-inf", {"springs[2]": {"name": "s3", "k": INF, "ends": ["body", "ground"]}}),
        ("spring-ground-to-ground", {"springs[2]": {"name": "s3", "k": 1000, "ends": ["ground", "ground"]}}),
        ("inertia-products-not-pd", {"bodies[0].dofs": ["z", "pitch", "roll"],
                                     "bodies[0].inertia": {"Jxx": 100, "Jyy": "Jyy", "Jxy": 1.0e6}}),
    ]:
        cls = "topology" if id == "spring-ground-to-ground" else "physics"
        case(f"r2-vehicle-half-car-{id}", "vehicle", cls, COMPILE_HALF,
             yset("half_car.yaml", changes), names=H)


def _r2_types_bridge():
    B = ("bridge.yaml",)
    for id, changes in [
        ("E-nan", {"materials.steel_equiv.E": NAN}),
        ("E-inf", {"materials.steel_equiv.E": INF}),
        ("E-bool", {"materials.steel_equiv.E": True}),
        ("nu-text", {"materials.steel_equiv.nu": "0.3x"}),
        ("nu-nan", {"materials.steel_equiv.nu": NAN}),
        ("density-nan", {"materials.steel_equiv.density": NAN}),
        ("density-list", {"materials.steel_equiv.density": [7850.0]}),
        ("G-negative", {"materials.steel_equiv.G": -1.0e10}),
        ("G-inf", {"materials.steel_equiv.G": INF}),
        ("material-unknown-key", {"materials.steel_equiv.Young": 2e11}),
        ("material-is-a-number", {"materials.steel_equiv": 2.943e10}),
        ("A-nan", {"sections.beam.A": NAN}),
        ("A-text", {"sections.beam.A": "one"}),
        ("I-inf", {"sections.beam.I": INF}),
        ("I-zero", {"sections.beam.I": 0}),
        ("I-and-Iy-both", {"sections.beam.Iy": 1.0}),
        ("mass-per-length-nan", {"sections.beam.mass_per_length": NAN}),
        ("mass-per-length-inf", {"sections.beam.mass_per_length": INF}),
        ("polar-mass-negative", {"sections.beam.polar_mass_per_length": -1.0}),
        ("theory-unknown", {"sections.beam.theory": "kirchhoff"}),
        ("section-material-integer", {"sections.beam.material": 5}),
        ("sections-list", {"sections": [{"material": "steel_equiv", "A": 1.0}]}),
        ("element-type-unknown", {"elements[0].type": "shell"}),
        ("element-mass-unknown", {"elements[0].mass": "diagonal"}),
        ("element-id-list", {"elements[0].id": [1, 2]}),
        ("element-nodes-and-chain", {"elements[0].nodes": [0, 1]}),
        ("element-tension-on-beam", {"elements[0].tension": 1.0e6}),
        ("element-theory-timoshenko-without-shear-area", {"elements[0].theory": "timoshenko"}),
        ("elements-map", {"elements": {"id": "beam", "chain": [0, 4], "section": "beam"}}),
        ("element-chain-three", {"elements[0].chain": [0, 2, 4]}),
        ("element-chain-text", {"elements[0].chain": ["a", "b"]}),
        ("node-five-numbers", {"nodes[1]": [9, 1.0, 0.0, 0.0, 0.0]}),
        ("node-nan", {"nodes[1]": [9, NAN, 0.0]}),
        ("node-inf", {"nodes[1]": [9, 30.0, INF]}),
        ("node-id-float", {"nodes[1]": [9.5, 30.0, 0.0]}),
        ("node-id-null", {"nodes[1]": [None, 30.0, 0.0]}),
        ("node-range-to-nan", {"nodes[0].to": [NAN, 0.0, 0.0]}),
        ("node-range-reversed", {"nodes[0].id_range": [4, 0]}),
        ("node-range-text", {"nodes[0].id_range": "0-4"}),
        ("support-fix-unknown-direction", {"supports[0].fix": ["ux", "uq"]}),
        ("support-fix-none-text", {"supports[0].fix": "none"}),
        ("support-spring-nan", {"supports[1].spring": {"uz": NAN}}),
        ("support-spring-unknown-direction", {"supports[1].spring": {"uw": 1.0e9}}),
        ("support-node-list", {"supports[0].node": [0]}),
        ("supports-map", {"supports": {"node": 0, "fix": ["ux", "uz"]}}),
        ("masses-mass-nan", {"masses": [{"node": 2, "mass": NAN}]}),
        ("masses-inertia-two-numbers", {"masses": [{"node": 2, "mass": 1000.0, "inertia": [1.0, 2.0]}]}),
        ("masses-map", {"masses": {"node": 2, "mass": 1000.0}}),
        ("masses-unknown-key", {"masses": [{"node": 2, "mas": 1000.0}]}),
        ("rigid-links-text", {"rigid_links": "all"}),
        ("rigid-link-slaves-integer", {"rigid_links": [{"master": 1, "slaves": 2}]}),
        ("rigid-link-no-master", {"rigid_links": [{"slave": 2}]}),
        ("deck-nodes-integer", {"deck": {"nodes": 3}}),
        ("deck-unknown-key", {"deck": {"node": [3]}}),
        ("damping-alpha-nan", {"damping": {"alpha": NAN, "beta": 0.0}}),
        ("damping-beta-inf", {"damping": {"alpha": 0.0, "beta": INF}}),
        ("damping-one-frequency", {"damping": {"frequencies": [4.0], "ratios": [0.02]}}),
        ("damping-frequency-text", {"damping": {"frequencies": ["low", "high"], "ratios": [0.02, 0.02]}}),
        ("damping-both-forms", {"damping": {"alpha": 0.1, "beta": 0.0, "frequencies": [4.0, 40.0],
                                            "ratios": [0.02, 0.02]}}),
        ("damping-modes-and-frequencies", {"damping": {"modes": [1, 2], "frequencies": [4.0, 40.0],
                                                       "ratio": 0.02}}),
        ("damping-ratio-nan", {"damping": {"modes": [1, 2], "ratio": NAN}}),
        ("damping-unknown-key", {"damping": {"zeta": 0.02}}),
        ("dimension-4", {"dimension": 4}),
        ("dimension-nan", {"dimension": NAN}),
        ("mass-matrix-unknown", {"mass_matrix": "diagonal"}),
        ("gravity-nan", {"gravity": NAN}),
        ("gravity-zero", {"gravity": 0}),
        ("name-list", {"name": ["tiny"]}),
    ]:
        cls = "physics" if id in ("G-negative", "I-zero", "polar-mass-negative", "gravity-zero") else "types"
        case(f"r2-bridge-{id}", "bridge", cls, MODES, br(**changes), names=B)
    B3 = ("bridge3d.yaml",)
    MODES3 = ("modes", "bridge3d.yaml", "-n", "3")
    for id, changes in [
        ("J-missing", {"sections.girder.J": DELETE}),
        ("J-nan", {"sections.girder.J": NAN}),
        ("Iz-text", {"sections.girder.Iz": "big"}),
        ("orientation-parallel", {"elements[0].orientation": [1.0, 0.0, 0.0]}),
        ("orientation-zero", {"elements[0].orientation": [0.0, 0.0, 0.0]}),
        ("orientation-two-numbers", {"elements[0].orientation": [0.0, 1.0]}),
        ("orientation-nan", {"elements[0].orientation": [0.0, NAN, 1.0]}),
        ("supports-fix-all-text-typo", {"supports[0].fix": "al"}),
        ("masses-inertia-negative", {"masses": [{"node": 2, "mass": 1000.0, "inertia": [-1.0, 1.0, 1.0]}]}),
        ("spring-element-k-nan", {"elements[2]": {"id": "s", "type": "spring", "nodes": [2, 12],
                                                  "k": {"uz": NAN}}}),
        ("spring-element-k-list", {"elements[2]": {"id": "s", "type": "spring", "nodes": [2, 12],
                                                   "k": [1.0e9]}}),
        ("truss-tension-negative", {"sections.bar": {"material": "steel", "A": 0.01},
                                    "elements[2]": {"id": "t", "type": "truss", "nodes": [2, 12],
                                                    "section": "bar", "tension": -1.0e6}}),
        ("cable-without-prestress", {"sections.bar": {"material": "steel", "A": 0.01},
                                     "elements[2]": {"id": "c", "type": "cable", "nodes": [2, 12],
                                                     "section": "bar"}}),
        ("truss-tension-and-stress", {"sections.bar": {"material": "steel", "A": 0.01},
                                      "elements[2]": {"id": "t", "type": "truss", "nodes": [2, 12],
                                                      "section": "bar", "tension": 1.0e6,
                                                      "stress": 1.0e8}}),
        ("truss-ernst-text", {"sections.bar": {"material": "steel", "A": 0.01},
                              "elements[2]": {"id": "t", "type": "truss", "nodes": [2, 12],
                                              "section": "bar", "ernst": "yes"}}),
    ]:
        cls = "physics" if id in ("masses-inertia-negative", "truss-tension-negative",
                                  "cable-without-prestress") else "types"
        case(f"r2-bridge3d-{id}", "bridge", cls, MODES3, yset("bridge3d.yaml", changes), names=B3)
    # lanes are read by the lane code, i.e. by a run
    for id, changes in [
        ("lane-offset-text", {"lanes[0].offset": "left"}),
        ("lane-offset-nan", {"lanes[0].offset": NAN}),
        ("lane-approach-nan", {"lanes[0].approach": NAN}),
        ("lane-approach-inf", {"lanes[0].approach": INF}),
        ("lane-exit-negative", {"lanes[0].exit": -10.0}),
        ("lane-overhang-negative", {"lanes[0].overhang": -1.0}),
        ("lane-direction-2", {"lanes[0].direction": 2}),
        ("lane-girders-text", {"lanes[0].chain": DELETE, "lanes[0].girders": "beam"}),
        ("lane-chain-and-nodes", {"lanes[0].nodes": [0, 1, 2, 3, 4]}),
        ("lane-elements-unknown", {"lanes[0].chain": DELETE, "lanes[0].elements": "girder"}),
        ("lane-unknown-key", {"lanes[0].aproach": 5.0}),
        ("lane-duplicate-name", {"lanes[1]": {"name": "lane1", "chain": [0, 4], "approach": 5.0,
                                              "exit": 10.0}}),
        ("lane-offset-off-deck", {"lanes[0].offset": 50.0}),
    ]:
        cls = "physics" if id in ("lane-exit-negative", "lane-overhang-negative") else (
            "topology" if id in ("lane-elements-unknown", "lane-duplicate-name",
                                 "lane-offset-off-deck") else "types")
        case(f"r2-bridge-{id}", "bridge", cls, SIM, br(**changes), names=B)
    # bridge mistakes met through the sweep and the case study
    case("r2-sweep-bridge-E-nan", "bridge", "types", SWEEP, br(**{"materials.steel_equiv.E": NAN}),
         names=B)
    case("r2-casestudy-bridge3d-J-nan", "bridge", "types", STUDY,
         yset("bridge3d.yaml", {"sections.girder.J": NAN}), names=B3)


def _r2_types_scenario():
    S = ("scenario.yaml",)
    rough = {"psd": "eq5", "Ar": 2.0e-5, "length": 64, "points": 1024, "seed": 1}
    for id, changes in [
        ("speed-nan", {"vehicles[0].speed": NAN}),
        ("speed-inf", {"vehicles[0].speed": INF}),
        ("speed-kmh-text", {"vehicles[0].speed": DELETE, "vehicles[0].speed_kmh": "60kmh"}),
        ("speed-and-speed-kmh", {"vehicles[0].speed_kmh": 72.0}),
        ("no-speed", {"vehicles[0].speed": DELETE}),
        ("start-nan", {"vehicles[0].start": NAN}),
        ("start-inf", {"vehicles[0].start": INF}),
        ("offset-nan", {"vehicles[0].offset": NAN}),
        ("offset-inf", {"vehicles[0].offset": INF}),
        ("direction-unknown", {"vehicles[0].direction": "backward"}),
        ("name-slash", {"vehicles[0].name": "a/b"}),
        ("name-dot", {"vehicles[0].name": "mass.z"}),
        ("name-empty", {"vehicles[0].name": ""}),
        ("name-too-long", {"vehicles[0].name": "m" * 65}),
        ("vehicle-file-integer", {"vehicles[0].vehicle": 5}),
        ("vehicle-file-missing", {"vehicles[0].vehicle": "nowhere.yaml"}),
        ("vehicle-file-is-folder", {"vehicles[0].vehicle": "mtx"}),
        ("vehicle-file-is-bridge", {"vehicles[0].vehicle": "bridge.yaml"}),
        ("vehicle-and-force", {"vehicles[0].force": 56400.0}),
        ("force-text", {"vehicles[0].vehicle": DELETE, "vehicles[0].force": "heavy",
                        "outputs.vehicle": DELETE, "outputs.body_points": DELETE}),
        ("force-nan", {"vehicles[0].vehicle": DELETE, "vehicles[0].force": NAN,
                       "outputs.vehicle": DELETE, "outputs.body_points": DELETE}),
        ("lane-integer", {"vehicles[0].lane": 1}),
        ("parameter-nan", {"vehicles[0].parameters": {"kv": NAN}}),
        ("parameter-inf", {"vehicles[0].parameters": {"Mv": INF}}),
        ("parameter-expr-import", {"vehicles[0].parameters": {"kv": PWNED}}),
        ("parameter-expr-syntax", {"vehicles[0].parameters": {"kv": "2 *"}}),
        ("parameter-unknown", {"vehicles[0].parameters": {"kz": 1.0e6}}),
        ("acceleration-duration-negative", {"vehicles[0].acceleration": [{"duration": -1.0, "a": 1.0}]}),
        ("acceleration-duration-nan", {"vehicles[0].acceleration": [{"duration": NAN, "a": 0.5}]}),
        ("acceleration-a-inf", {"vehicles[0].acceleration": [{"duration": 1.0, "a": INF}]}),
        ("acceleration-a-text", {"vehicles[0].acceleration": [{"duration": 1.0, "a": "fast"}]}),
        ("acceleration-missing-a", {"vehicles[0].acceleration": [{"duration": 1.0}]}),
        ("acceleration-unknown-key", {"vehicles[0].acceleration": [{"duration": 1.0, "a": 1.0, "jerk": 2.0}]}),
        ("acceleration-text", {"vehicles[0].acceleration": "1.5"}),
        ("acceleration-segment-list", {"vehicles[0].acceleration": [[1.0, 1.0]]}),
        ("roughness-length-text", {"roughness": dict(rough, length="long")}),
        ("roughness-length-nan", {"roughness": dict(rough, length=NAN)}),
        ("roughness-length-inf", {"roughness": dict(rough, length=INF)}),
        ("roughness-points-nan", {"roughness": dict(rough, points=NAN)}),
        ("roughness-Ar-nan", {"roughness": dict(rough, Ar=NAN)}),
        ("roughness-Ar-inf", {"roughness": dict(rough, Ar=INF)}),
        ("roughness-band-nan", {"roughness": dict(rough, band=[NAN, 2.0])}),
        ("roughness-band-one-number", {"roughness": dict(rough, band=[0.1])}),
        ("roughness-seed-nan", {"roughness": dict(rough, seed=NAN)}),
        ("roughness-tracks-unknown", {"roughness": dict(rough, tracks="parallel")}),
        ("roughness-gauge-negative", {"roughness": dict(rough, tracks="coherent", gauge=-1.8,
                                                        coherence={"model": "exponential", "rho": 2.0})}),
        ("roughness-coherence-unknown", {"roughness": dict(rough, tracks="coherent", gauge=1.8,
                                                           coherence={"model": "magic"})}),
        ("roughness-coherence-rho-nan", {"roughness": dict(rough, tracks="coherent", gauge=1.8,
                                                           coherence={"model": "exponential", "rho": NAN})}),
        ("roughness-patch-length-nan", {"roughness": dict(rough, patch_length=NAN)}),
        ("roughness-patch-length-negative", {"roughness": dict(rough, patch_length=-0.2)}),
        ("roughness-average-of-zero", {"roughness": dict(rough, average_of=0)}),
        ("roughness-average-of-float", {"roughness": dict(rough, average_of=2.5)}),
        ("roughness-oversample-zero", {"roughness": dict(rough, oversample=0)}),
        ("roughness-oversample-text", {"roughness": dict(rough, oversample="fine")}),
        ("roughness-psd-unknown", {"roughness": dict(rough, psd="pink")}),
        ("roughness-unknown-key", {"roughness": dict(rough, colour="grey")}),
        ("roughness-w-for-eq5", {"roughness": dict(rough, w=2.5)}),
        ("roughness-class-for-eq5", {"roughness": dict(rough, **{"class": "B"})}),
        ("roughness-length-short", {"roughness": dict(rough, length=16, points=256), "end": {"time": 1.0}}),
        ("roughness-file-missing", {"roughness": "nowhere.yaml"}),
        ("end-tail-nan", {"end": {"tail": NAN}}),
        ("end-time-inf", {"end": {"time": INF}}),
        ("end-time-nan", {"end": {"time": NAN}}),
        ("end-distance-text", {"end": {"last_axle_past_bridge_end": "far"}}),
        ("end-distance-negative", {"end": {"last_axle_past_bridge_end": -5.0}}),
        ("end-time-and-distance", {"end": {"time": 0.3, "last_axle_past_bridge_end": 1.0}}),
        ("end-time-and-tail", {"end": {"time": 0.3, "tail": 0.5}}),
        ("integrator-method-integer", {"integrator.method": 5}),
        ("integrator-beta-text", {"integrator": {"method": "newmark", "beta": "quarter", "gamma": 0.5, "dt": 0.002}}),
        ("integrator-gamma-nan", {"integrator": {"method": "newmark", "beta": 0.25, "gamma": NAN, "dt": 0.002}}),
        ("integrator-alpha-nan", {"integrator": {"method": "hht", "alpha": NAN, "dt": 0.002}}),
        ("integrator-theta-inf", {"integrator.theta": INF}),
        ("integrator-theta-bool", {"integrator.theta": True}),
        ("integrator-dt-inf", {"integrator.dt": INF}),
        ("integrator-dt-list", {"integrator.dt": [0.002]}),
        ("integrator-load-unknown", {"integrator": {"method": "hht", "alpha": -0.1, "load": "middle", "dt": 0.002}}),
        ("integrator-beta-for-wilson", {"integrator.beta": 0.25}),
        ("integrator-theta-for-newmark", {"integrator": {"method": "newmark", "theta": 1.4, "dt": 0.002}}),
        ("integrator-unknown-key", {"integrator.step": 0.002}),
        ("bridge-modes-nan", {"bridge_modes": NAN}),
        ("solver-modal-modes-zero", {"solver": {"name": "modal", "modes": 0}}),
        ("solver-modal-modes-nan", {"solver": {"name": "modal", "modes": NAN}}),
        ("solver-unknown-key", {"solver": {"name": "modal", "modes": 3, "tol": 1e-9}}),
        ("solver-name-unknown", {"solver": {"name": "cholesky"}}),
        ("static-run-integer", {"static_run": 1}),
        ("damping-ratios-nan", {"damping": {"frequencies": [4.0, 40.0], "ratios": [NAN, 0.02]}}),
        ("damping-beta-text", {"damping": {"alpha": 0.0, "beta": "some"}}),
        ("damping-list-of-maps", {"damping": [{"alpha": 0.1}]}),
        ("description-map", {"description": {"text": "x"}}),
        ("bridge-missing", {"bridge": "nowhere.yaml"}),
        ("bridge-is-folder", {"bridge": "mtx"}),
        ("bridge-is-vehicle", {"bridge": "sprung_mass.yaml"}),
        ("no-bridge", {"bridge": DELETE}),
        ("no-vehicles", {"vehicles": []}),
    ]:
        cls = "types"
        if id in ("acceleration-duration-negative", "roughness-gauge-negative",
                  "roughness-patch-length-negative", "end-distance-negative",
                  "roughness-length-short", "bridge-modes-zero", "solver-modal-modes-zero"):
            cls = "physics"
        names = S
        if id in ("vehicle-file-missing",):
            names = ("nowhere.yaml",)
        if id == "bridge-missing":
            names = ("nowhere.yaml",)
        if id == "roughness-file-missing":
            names = ("scenario.yaml", "nowhere.yaml")
        if id == "vehicle-file-is-bridge":
            names = ("bridge.yaml", "scenario.yaml")
        if id == "bridge-is-vehicle":
            names = ("sprung_mass.yaml", "scenario.yaml")
        case(f"r2-scenario-{id}", "scenario", cls, SIM, scn(**changes), names=names)
    # outputs: other fields
    for id, changes in [
        ("bridge-dof-unknown", {"outputs.bridge[0].dof": "uw"}),
        ("bridge-dof-integer", {"outputs.bridge[0].dof": 2}),
        ("bridge-node-nan", {"outputs.bridge[0].node": NAN}),
        ("bridge-node-and-lane", {"outputs.bridge[0].lane": "lane1", "outputs.bridge[0].s": 10.0}),
        ("bridge-lane-s-text", {"outputs.bridge[1]": {"name": "q", "lane": "lane1", "s": "middle"}}),
        ("bridge-lane-s-nan", {"outputs.bridge[1]": {"name": "q", "lane": "lane1", "s": NAN}}),
        ("bridge-lane-unknown", {"outputs.bridge[1]": {"name": "q", "lane": "lane9", "s": 10.0}}),
        ("bridge-lane-offset-inf", {"outputs.bridge[1]": {"name": "q", "lane": "lane1", "s": 10.0, "offset": INF}}),
        ("bridge-unknown-key", {"outputs.bridge[0].dfo": "uz"}),
        ("bridge-name-slash", {"outputs.bridge[0].name": "mid/x"}),
        ("points-node-missing", {"outputs.points": [{"name": "P"}]}),
        ("points-north-only", {"outputs.points": [{"name": "P", "north": 2}]}),
        ("points-same-node", {"outputs.points": [{"name": "P", "north": 2, "south": 2}]}),
        ("points-text", {"outputs.points": "A"}),
        ("points-unknown-key", {"outputs.points": [{"name": "P", "node": 2, "nrth": 1}]}),
        ("body-point-axis-unknown", {"outputs.body_points[0].axis": "w"}),
        ("body-point-at-nan", {"outputs.body_points[0].at": [NAN, 0.0, 1.0]}),
        ("body-point-at-and-offset", {"outputs.body_points[0].offset_from_cg": [0.0, 0.0, 0.0]}),
        ("body-point-no-position", {"outputs.body_points[0].at": DELETE}),
        ("body-point-vehicle-unknown", {"outputs.body_points[0].vehicle": "truck9"}),
        ("body-point-offset-inf", {"outputs.body_points[0].at": DELETE,
                                   "outputs.body_points[0].offset_from_cg": [0.0, INF, 0.0]}),
        ("vehicle-dof-triple", {"outputs.vehicle.dof": "mass.z.z"}),
        ("vehicle-unknown-key", {"outputs.vehicle.dofs": "mass.z"}),
        ("contact-forces-integer", {"outputs.contact_forces": 1}),
        ("contact-forces-null", {"outputs.contact_forces": None}),
    ]:
        cls = "topology" if id in ("bridge-lane-unknown", "points-same-node",
                                   "body-point-vehicle-unknown") else "types"
        case(f"r2-outputs-{id}", "scenario", cls, SIM, scn(**changes), names=S)


def _r2_physics_scenario():
    """Runs that complete with exit 0 but should be refused (the worst failure), and physically
    invalid values in other fields."""
    S, B = ("scenario.yaml",), ("bridge.yaml",)
    for id, changes in [
        ("damping-alpha-1e9", {"damping": {"alpha": 1.0e9, "beta": 0.0}}),
        ("damping-beta-1e3", {"damping": {"alpha": 0.0, "beta": 1.0e3}}),
        ("damping-ratio-5", {"damping": {"frequencies": [4.0, 40.0], "ratios": [0.99, 5.0]}}),
        ("damping-overdamped-fit-at-millihertz", {"damping": {"frequencies": [0.001, 0.002], "ratios": [0.5, 0.5]}}),
        ("speed-kmh-tiny-default-end", {"vehicles[0].speed": DELETE, "vehicles[0].speed_kmh": 1.0e-9, "end": DELETE}),
        ("damping-frequencies-negative", {"damping": {"frequencies": [-4.0, 40.0], "ratios": [0.02, 0.02]}}),
        ("damping-frequencies-zero", {"damping": {"frequencies": [0.0, 40.0], "ratios": [0.02, 0.02]}}),
        ("newmark-beta-0.2-dt-10ms", {"integrator": {"method": "newmark", "beta": 0.2, "gamma": 0.5, "dt": 0.01}}),
        ("newmark-gamma-0.9-beta-0.3-dt-5ms", {"integrator": {"method": "newmark", "beta": 0.3, "gamma": 0.9, "dt": 0.005}}),
        ("newmark-gamma-5", {"integrator": {"method": "newmark", "beta": 0.25, "gamma": 5.0, "dt": 0.002}}),
        ("newmark-beta-1e-9", {"integrator": {"method": "newmark", "beta": 1.0e-9, "gamma": 0.5, "dt": 0.002}}),
        ("hht-own-beta-gamma-conditional", {"integrator": {"method": "hht", "alpha": -0.1, "beta": 0.1,
                                                           "gamma": 0.6, "dt": 0.01}}),
        ("hht-gamma-below-half", {"integrator": {"method": "hht", "alpha": -0.1, "gamma": 0.3, "dt": 0.002}}),
        ("wilson-theta-1.2-dt-10ms", {"integrator": {"method": "wilson", "theta": 1.2, "dt": 0.01}}),
        ("wilson-theta-1.0-dt-5ms", {"integrator": {"method": "wilson", "theta": 1.0, "dt": 0.005}}),
        ("override-mass-tiny", {"vehicles[0].parameters": {"Mv": 1.0e-30}}),
        ("override-mass-nan-text", {"vehicles[0].parameters": {"Mv": ".nan"}}),
        ("override-damping-inf", {"vehicles[0].parameters": {"cv": INF}}),
        ("speed-1e6", {"vehicles[0].speed": 1.0e6}),
        ("offset-50-off-lane", {"vehicles[0].offset": 50.0}),
        ("end-time-zero", {"end": {"time": 0.0}}),
        ("start-on-approach-end-before-bridge", {"vehicles[0].speed": -0.0, "end": {"last_axle_past_bridge_end": 0.0}}),
        ("acceleration-to-reverse", {"vehicles[0].acceleration": [{"duration": 0.2, "a": -200.0}]}),
        ("roughness-band-beyond-nyquist", {"roughness": {"psd": "eq5", "Ar": 2.0e-5, "length": 64,
                                                         "points": 1024, "band": [0.1, 100.0]}}),
        ("dt-coarser-than-bridge-mode", {"integrator.dt": 0.02, "bridge_modes": 3}),
    ]:
        case(f"r2-scenario-{id}", "scenario", "physics", SIM, scn(**changes), names=S)
    for id, changes in [
        ("damping-alpha-1e9", {"damping": {"alpha": 1.0e9, "beta": 0.0}}),
        ("damping-ratios-above-1", {"damping": {"frequencies": [4.0, 40.0], "ratios": [1.5, 1.5]}}),
        ("E-1e30", {"materials.steel_equiv.E": 1.0e30}),
        ("support-spring-inf", {"supports[2]": {"node": 2, "spring": {"uz": INF}}}),
    ]:
        case(f"r2-simulate-bridge-{id}", "bridge", "physics", SIM, br(**changes),
             names=B + (("scenario.yaml",) if id == "E-1e30" else ()))


def _r2_mtx_split(lines):
    """(banner and comments, size line, entry lines) of a Matrix Market file's lines."""
    k = 0
    while lines[k].startswith("%"):
        k += 1
    return lines[:k], lines[k], lines[k + 1:]


def _r2_mtx_edit(fn):
    def change(lines):
        head, size, entries = _r2_mtx_split(lines)
        return fn(head, size, entries)
    return change


def _r2_mtx():
    from .workspace import mtx_lines

    def zero_based(h, s, e):
        out = []
        for line in e:
            i, j, v = line.split()
            out.append(f"{int(i) - 1} {int(j) - 1} {v}")
        return h + [s] + out

    def row_beyond(h, s, e):
        _i, j, v = e[-1].split()
        return h + [s] + e[:-1] + [f"13 {j} {v}"]

    def nnz(delta):
        def f(h, s, e):
            r, c, n = s.split()
            return h + [f"{r} {c} {int(n) + delta}"] + e
        return f

    def both_triangles(h, s, e):
        r, c, n = s.split()
        off = next(line for line in e if line.split()[0] != line.split()[1])
        i, j, v = off.split()
        return h + [f"{r} {c} {int(n) + 1}"] + e + [f"{j} {i} {v}"]

    def banner(new):
        def f(h, s, e):
            return [new] + h[1:] + [s] + e
        return f

    def value_of_first(v):
        def f(h, s, e):
            i, j, _ = e[0].split()
            return h + [s] + [f"{i} {j} {v}"] + e[1:]
        return f

    def line_of_first(text):
        def f(h, s, e):
            return h + [s] + [text] + e[1:]
        return f

    def size_line(text):
        def f(h, s, e):
            return h + [text] + e
        return f

    def extra_field(h, s, e):
        return h + [s] + [e[0] + " 7.0"] + e[1:]

    def index_float(h, s, e):
        i, j, v = e[0].split()
        return h + [s] + [f"{i}.5 {j} {v}"] + e[1:]

    def array_banner_with_entries(h, s, e):
        return ["%%MatrixMarket matrix array real general"] + h[1:] + [s] + e

    def mixed_mass(h, s, e):
        # a general banner over the lower triangle only: M without its upper half
        return ["%%MatrixMarket matrix coordinate real general"] + h[1:] + [s] + e

    for id, name, edit, cls in [
        ("K-zero-based-indices", "K.mtx", mtx_lines("mtx/K.mtx", _r2_mtx_edit(zero_based), "0-based"), None),
        ("M-zero-based-indices", "M.mtx", mtx_lines("mtx/M.mtx", _r2_mtx_edit(zero_based), "0-based"), None),
        ("K-row-beyond-size", "K.mtx", mtx_lines("mtx/K.mtx", _r2_mtx_edit(row_beyond), "row 13 of 12"), None),
        ("K-nnz-header-too-large", "K.mtx", mtx_lines("mtx/K.mtx", _r2_mtx_edit(nnz(3)), "nnz + 3"), None),
        ("K-nnz-header-too-small", "K.mtx", mtx_lines("mtx/K.mtx", _r2_mtx_edit(nnz(-5)), "nnz - 5"), None),
        ("M-nnz-header-zero", "M.mtx", mtx_lines("mtx/M.mtx", _r2_mtx_edit(nnz(-27)), "nnz 0"), None),
        ("K-symmetric-both-triangles", "K.mtx", mtx_lines("mtx/K.mtx", _r2_mtx_edit(both_triangles), "an entry in both triangles"), None),
        ("M-general-banner-one-triangle", "M.mtx", mtx_lines("mtx/M.mtx", _r2_mtx_edit(mixed_mass), "general banner, lower triangle only"), None),
        ("K-skew-symmetric-banner", "K.mtx", mtx_lines("mtx/K.mtx", _r2_mtx_edit(banner("%%MatrixMarket matrix coordinate real skew-symmetric")), "skew-symmetric"), None),
        ("K-hermitian-banner", "K.mtx", mtx_lines("mtx/K.mtx", _r2_mtx_edit(banner("%%MatrixMarket matrix coordinate real hermitian")), "hermitian"), None),
        ("K-vector-banner", "K.mtx", mtx_lines("mtx/K.mtx", _r2_mtx_edit(banner("%%MatrixMarket vector coordinate real symmetric")), "vector"), None),
        ("K-no-banner", "K.mtx", mtx_lines("mtx/K.mtx", _r2_mtx_edit(lambda h, s, e: h[1:] + [s] + e), "no banner"), None),
        ("K-array-banner-coordinate-data", "K.mtx", mtx_lines("mtx/K.mtx", _r2_mtx_edit(array_banner_with_entries), "array banner"), None),
        ("K-value-overflow-text", "K.mtx", mtx_lines("mtx/K.mtx", _r2_mtx_edit(value_of_first("1.0e400")), "1.0e400"), None),
        ("K-value-1e200", "K.mtx", mtx_lines("mtx/K.mtx", _r2_mtx_edit(value_of_first("1.0e200")), "1.0e200"), None),
        ("M-value-text", "M.mtx", mtx_lines("mtx/M.mtx", _r2_mtx_edit(value_of_first("heavy")), "a word"), None),
        ("M-value-hex", "M.mtx", mtx_lines("mtx/M.mtx", _r2_mtx_edit(value_of_first("0x1p12")), "hex float"), None),
        ("K-value-infinity-word", "K.mtx", mtx_lines("mtx/K.mtx", _r2_mtx_edit(value_of_first("Infinity")), "Infinity"), None),
        ("K-entry-extra-field", "K.mtx", mtx_lines("mtx/K.mtx", _r2_mtx_edit(extra_field), "4 fields"), None),
        ("K-entry-two-fields", "K.mtx", mtx_lines("mtx/K.mtx", _r2_mtx_edit(line_of_first("1 1")), "2 fields"), None),
        ("K-index-float", "K.mtx", mtx_lines("mtx/K.mtx", _r2_mtx_edit(index_float), "index 1.5"), None),
        ("K-index-negative", "K.mtx", mtx_lines("mtx/K.mtx", _r2_mtx_edit(line_of_first("-1 1 5.0e10")), "index -1"), None),
        ("K-size-line-two-numbers", "K.mtx", mtx_lines("mtx/K.mtx", _r2_mtx_edit(size_line("12 12")), "size line without nnz"), None),
        ("K-size-not-square", "K.mtx", mtx_lines("mtx/K.mtx", _r2_mtx_edit(size_line("12 11 27")), "12 x 11"), None),
        ("K-size-negative-nnz", "K.mtx", mtx_lines("mtx/K.mtx", _r2_mtx_edit(size_line("12 12 -27")), "nnz -27"), None),
        ("K-size-float", "K.mtx", mtx_lines("mtx/K.mtx", _r2_mtx_edit(size_line("12.0 12.0 27")), "size 12.0"), None),
        ("K-only-banner", "K.mtx", write("mtx/K.mtx", "%%MatrixMarket matrix coordinate real symmetric\n"), None),
        ("K-nul-bytes", "K.mtx", write("mtx/K.mtx", b"%%MatrixMarket matrix coordinate real symmetric\n12 12 1\n1 1 \x00\x00\n"), None),
        ("nodes-csv-ragged-row", "nodes.csv", transform("mtx/nodes.csv", lambda t: t.replace("2,12.5,0.0,0.0", "2,12.5,0.0,0.0,99"), "a row of 5"), None),
        ("nodes-csv-short-row", "nodes.csv", transform("mtx/nodes.csv", lambda t: t.replace("2,12.5,0.0,0.0", "2,12.5"), "a row of 2"), None),
        ("nodes-csv-header-missing-z", "nodes.csv", transform("mtx/nodes.csv", lambda t: t.replace("id,x,y,z", "id,x,y"), "header id,x,y"), None),
        ("nodes-csv-node-missing", "nodes.csv", transform("mtx/nodes.csv", lambda t: t.replace("3,18.75,0.0,0.0\n", ""), "node 3 missing"), ("nodes.csv", "dofs.csv")),
        ("nodes-csv-coordinate-inf", "nodes.csv", transform("mtx/nodes.csv", lambda t: t.replace("2,12.5,", "2,inf,"), "x = inf"), None),
        ("nodes-csv-coordinate-text", "nodes.csv", transform("mtx/nodes.csv", lambda t: t.replace("2,12.5,", "2,twelve,"), "x = twelve"), None),
        ("nodes-csv-header-only", "nodes.csv", write("mtx/nodes.csv", "id,x,y,z\n"), None),
        ("dofs-csv-ragged-row", "dofs.csv", transform("mtx/dofs.csv", lambda t: t.replace("3,1,ry", "3,1,ry,extra"), "a row of 4"), None),
        ("dofs-csv-duplicate-node-direction", "dofs.csv", transform("mtx/dofs.csv", lambda t: t.replace("3,1,ry", "3,1,uz"), "node 1 uz twice"), None),
        ("dofs-csv-duplicate-index", "dofs.csv", transform("mtx/dofs.csv", lambda t: t.replace("3,1,ry", "2,1,ry"), "index 2 twice"), None),
        ("dofs-csv-row-missing", "dofs.csv", transform("mtx/dofs.csv", lambda t: t.replace("11,4,ry\n", ""), "one row fewer"), None),
        ("dofs-csv-index-float", "dofs.csv", transform("mtx/dofs.csv", lambda t: t.replace("3,1,ry", "3.5,1,ry"), "index 3.5"), None),
        ("dofs-csv-unknown-node", "dofs.csv", transform("mtx/dofs.csv", lambda t: t.replace("3,1,ry", "3,77,ry"), "node 77"), None),
        ("deck-nodes-empty", "deck_nodes.txt", write("mtx/deck_nodes.txt", ""), None),
        ("deck-nodes-text", "deck_nodes.txt", write("mtx/deck_nodes.txt", "zero\none\n"), None),
        ("T-nan", "T.mtx", None, None),
        ("T-not-unit-row", "T.mtx", None, None),
        ("yaml-stiffness-dev-zero", "bridge.yaml", yset("mtx/bridge.yaml", {"stiffness": "/dev/zero"}), ("bridge.yaml", "/dev/zero")),
        ("yaml-mass-is-a-yaml-file", "M.mtx", yset("mtx/bridge.yaml", {"mass": "../bridge.yaml"}), ("bridge.yaml",)),
        ("yaml-nodes-is-dofs-csv", "bridge.yaml", yset("mtx/bridge.yaml", {"nodes": "dofs.csv"}), ("dofs.csv", "bridge.yaml")),
        ("yaml-mass-is-a-folder", "bridge.yaml", yset("mtx/bridge.yaml", {"mass": "."}), ("bridge.yaml",)),
        ("yaml-stiffness-integer", "bridge.yaml", yset("mtx/bridge.yaml", {"stiffness": 5}), None),
        ("yaml-unknown-key", "bridge.yaml", yset("mtx/bridge.yaml", {"stiffnes": "K.mtx"}), None),
        ("yaml-no-stiffness", "bridge.yaml", yset("mtx/bridge.yaml", {"stiffness": DELETE}), None),
        ("yaml-damping-alpha-nan", "bridge.yaml", yset("mtx/bridge.yaml", {"damping": {"alpha": NAN, "beta": 0.0}}), None),
        ("yaml-dimension-2", "bridge.yaml", yset("mtx/bridge.yaml", {"dimension": 2, "elements": [{"id": "x", "chain": [0, 4]}]}), None),
    ]:
        edits = [edit] if edit is not None else []
        if id == "T-nan":
            t = ("%%MatrixMarket matrix coordinate real general\n30 12 12\n"
                 + "".join(f"{6 * n + d + 1} {k + 1} {'nan' if k == 0 else '1.0'}\n"
                           for k, (n, d) in enumerate([(0, 4), (1, 0), (1, 2), (1, 4), (2, 0), (2, 2), (2, 4),
                                                       (3, 0), (3, 2), (3, 4), (4, 0), (4, 4)])))
            edits = [write("mtx/T.mtx", t),
                     transform("mtx/bridge.yaml", lambda x: x + "transform: T.mtx\n", "transform: T.mtx")]
        if id == "T-not-unit-row":
            t = ("%%MatrixMarket matrix coordinate real general\n30 12 12\n"
                 + "".join(f"{6 * n + d + 1} {k + 1} {'2.0' if k == 3 else '1.0'}\n"
                           for k, (n, d) in enumerate([(0, 4), (1, 0), (1, 2), (1, 4), (2, 0), (2, 2), (2, 4),
                                                       (3, 0), (3, 2), (3, 4), (4, 0), (4, 4)])))
            edits = [write("mtx/T.mtx", t),
                     transform("mtx/bridge.yaml", lambda x: x + "transform: T.mtx\n", "transform: T.mtx")]
        case(f"r2-mtx-{id}", "matrix_market", "matrix_market", MODES_MTX, *edits,
             names=cls or (name,), timeout=60.0)
    # the same import mistakes through a run (simulate on the imported bridge)
    SIM_MTX = (scn(bridge="mtx/bridge.yaml"),
               transform("mtx/bridge.yaml", lambda t: t + "lanes:\n  - {name: lane1, chain: [0, 4], direction: 1, approach: 5.0, exit: 10.0}\n",
                         "a lane"))
    case("r2-simulate-mtx-K-zero-based", "matrix_market", "matrix_market", SIM, *SIM_MTX,
         mtx_lines("mtx/K.mtx", _r2_mtx_edit(zero_based), "0-based"), names=("K.mtx",))
    case("r2-simulate-mtx-M-nnz-too-small", "matrix_market", "matrix_market", SIM, *SIM_MTX,
         mtx_lines("mtx/M.mtx", _r2_mtx_edit(nnz(-2)), "nnz - 2"), names=("M.mtx",))
    case("r2-simulate-mtx-nodes-ragged", "matrix_market", "matrix_market", SIM, *SIM_MTX,
         transform("mtx/nodes.csv", lambda t: t.replace("2,12.5,0.0,0.0", "2,12.5,0.0,0.0,1"), "row of 5"),
         names=("nodes.csv",))


def _r2_size():
    B, S, W = ("bridge.yaml",), ("scenario.yaml",), ("sweep.yaml",)
    rough = {"psd": "eq5", "Ar": 2.0e-5, "length": 64, "points": 1024, "seed": 1}
    for id, changes in [
        ("roughness-points-1e8", {"roughness": dict(rough, points=100_000_000)}),
        ("roughness-points-2pow40", {"roughness": dict(rough, points=2 ** 40)}),
        ("roughness-oversample-1e6", {"roughness": dict(rough, oversample=1_000_000)}),
        ("roughness-average-of-1e5-points-1e3", {"roughness": dict(rough, average_of=100_000)}),
        ("roughness-length-1e12-default-points", {"roughness": {"psd": "eq5", "Ar": 2.0e-5, "length": 1.0e12}}),
        ("end-tail-1e12", {"end": {"tail": 1.0e12}}),
        ("end-distance-1e12", {"end": {"last_axle_past_bridge_end": 1.0e12}}),
        ("end-time-1e12-dt-default", {"end": {"time": 1.0e12}, "integrator": {"method": "wilson"}}),
        ("dt-1e-300", {"integrator.dt": 1.0e-300}),
        ("bridge-modes-1e8", {"bridge_modes": 100_000_000}),
    ]:
        case(f"r2-size-scenario-{id}", "scenario", "size", SIM, scn(**changes), names=S)
    # 30 000 bridge outputs over 10⁵ steps: 3·10⁹ recorded values (beyond history_values)
    case("r2-size-scenario-history-30000-outputs-1e5-steps", "scenario", "size", SIM,
         scn(**{"vehicles[0].speed": 0.5, "end": {"time": 10.0}, "integrator.dt": 1.0e-4}),
         transform("scenario.yaml", lambda t: t.replace(
             "  - {name: mid, node: 2, dof: uz}",
             "\n".join(f"  - {{name: o{i}, node: 2, dof: uz}}" for i in range(30_000))),
             "30 000 bridge outputs"), names=S)
    # a 2D beam of 8 000 elements (23 681 free DOFs): many modes asked of it
    big = br(**{"nodes[0].id_range": [0, 8000], "nodes[0].to": [8000.0, 0.0, 0.0],
                "elements[0].chain": [0, 8000],
                "supports[1]": {"nodes": list(range(25, 8001, 25)), "fix": ["uz"]}})
    case("r2-size-modes-n-1e8-of-23681-dofs", "cli", "size", ("modes", "bridge.yaml", "--modes", "100000000"),
         big, names=("--modes", "-n", "bridge.yaml"))
    case("r2-size-modes-n-20000-of-23681-dofs", "cli", "size", ("modes", "bridge.yaml", "-n", "20000"),
         big, names=("--modes", "-n", "bridge.yaml"))
    case("r2-size-scenario-solver-modal-modes-20000-of-23681-dofs", "scenario", "size", SIM,
         big, scn(solver={"name": "modal", "modes": 20000}), names=S + B)
    case("r2-size-scenario-solver-modal-modes-1e8-of-23681-dofs", "scenario", "size", SIM,
         big, scn(solver={"name": "modal", "modes": 100_000_000}), names=S + B)
    case("r2-size-bridge-node-range-2000001", "bridge", "size", MODES,
         br(**{"nodes[0].id_range": [0, 2_000_001]}), names=B)
    case("r2-size-bridge-node-range-1e18", "bridge", "size", MODES,
         br(**{"nodes[0].id_range": [0, 10 ** 18]}), names=B)
    case("r2-size-bridge-chain-1e12", "bridge", "size", MODES,
         br(**{"elements[0].chain": [0, 10 ** 12]}), names=B)
    case("r2-size-bridge-damping-modes-1e9", "bridge", "size", MODES,
         br(damping={"modes": [1, 1_000_000_000], "ratio": 0.02}), names=B)
    case("r2-size-bridge-supports-range-in-sweep", "bridge", "size", SWEEP,
         br(**{"nodes[0].id_range": [0, 300_000_000]}), names=B)
    case("r2-size-casestudy-bridge-range", "bridge", "size", STUDY,
         yset("bridge3d.yaml", {"nodes[1].id_range": [10, 400_000_000]}), names=("bridge3d.yaml",))
    case("r2-size-sweep-num-5e6", "sweep", "size", SWEEP,
         yset("sweep.yaml", {"axes.speeds": {"start": 10.0, "stop": 30.0, "num": 5_000_000}}), names=W)
    case("r2-size-sweep-count-1e15", "sweep", "size", SWEEP,
         yset("sweep.yaml", {"axes.speeds": {"start": 10.0, "count": 10 ** 15, "step": 1e-12}}), names=W)
    case("r2-size-sweep-product-1001x1000", "sweep", "size", SWEEP,
         yset("sweep.yaml", {"axes": {"speeds": {"start": 1.0, "count": 1001},
                                      "vehicles[0].start": {"start": 3.0, "count": 1000, "step": 0.001}}}),
         names=W)
    case("r2-size-sweep-seeds-count-1e8", "sweep", "size", SWEEP,
         scn(roughness=dict(rough)),
         yset("sweep.yaml", {"axes": {"seeds": {"start": 0, "count": 100_000_000}}}), names=W)
    case("r2-size-casestudy-speeds-num-1e7", "casestudy", "size", STUDY,
         yset("study.yaml", {"axes.speeds_kmh": {"start": 40, "stop": 60, "num": 10_000_000}}),
         names=("study.yaml",))
    case("r2-size-casestudy-roughness-points-1e8", "casestudy", "size", STUDY,
         yset("study_scenario.yaml", {"roughness.points": 100_000_000}), names=("study_scenario.yaml",))
    case("r2-size-casestudy-end-tail-1e12", "casestudy", "size", STUDY,
         yset("study_scenario.yaml", {"end": {"tail": 1.0e12}}), names=("study_scenario.yaml",))
    case("r2-size-roughness-file-average-of-1e5", "roughness", "size", ROUGH,
         yset("road.yaml", {"roughness.average_of": 100_000}), names=("road.yaml",))
    case("r2-size-roughness-file-oversample-1e5", "roughness", "size", ROUGH,
         yset("road.yaml", {"roughness.oversample": 100_000}), names=("road.yaml",))
    case("r2-size-roughness-cli-points-2pow30", "cli", "size", ROUGH_CLI + ("--class", "B", "--points", str(2 ** 30)),
         names=("--points", "command line"))
    # deeply nested YAML, in every kind of file: 10 000 levels of [[[...]]] and of {a: {a: ...}}
    deep = nested(10_000)
    deep_map = nested(10_000, "map")
    for id, kind, argv, fname, text in [
        ("vehicle-seq", "vehicle", COMPILE, "sprung_mass.yaml", f"name: sprung_mass\nbodies: {deep}\n"),
        ("vehicle-map", "vehicle", COMPILE, "sprung_mass.yaml", f"name: sprung_mass\nparameters: {deep_map}\n"),
        ("bridge-seq", "bridge", MODES, "bridge.yaml", None),
        ("bridge-map", "bridge", MODES, "bridge.yaml", f"{deep_map}\n"),
        ("scenario-seq", "scenario", SIM, "scenario.yaml", None),
        ("sweep-seq", "sweep", SWEEP, "sweep.yaml", f"scenario: scenario.yaml\naxes: {{speeds: {deep}}}\n"),
        ("study-seq", "casestudy", STUDY, "study.yaml", f"scenario: study_scenario.yaml\naxes: {{speeds_kmh: {deep}}}\n"),
        ("road-seq", "roughness", ROUGH, "road.yaml", f"roughness: {{psd: iso8608, class: B, band: {deep}}}\n"),
        ("mtx-yaml-seq", "matrix_market", MODES_MTX, "mtx/bridge.yaml", f"type: matrix_market\nmass: {deep}\n"),
        ("whole-file-seq", "scenario", SIM, "scenario.yaml", f"{deep}\n"),
    ]:
        if text is None and fname == "bridge.yaml":
            edit = sub("bridge.yaml", "  - {node: 4, fix: [uz]}", f"  - {{node: 4, fix: {deep}}}")
        elif text is None:
            edit = sub("scenario.yaml", "bridge_modes: 1", f"bridge_modes: {deep}")
        else:
            edit = write(fname, text)
        case(f"r2-size-deep-yaml-{id}", kind, "size", argv, edit, names=(fname.split("/")[-1],))
    # block style: one key per line, 3 000 levels
    case("r2-size-deep-yaml-block-scenario", "scenario", "size", SIM,
         sub("scenario.yaml", "description: corpus base run", "description:\n" + "\n".join(
             "  " * (i + 1) + "a:" for i in range(3000)) + " 1"), names=S)
    case("r2-size-deep-yaml-run-lines-bridge", "bridge", "size", MODES,
         sub("bridge.yaml", "  - {id_range: [0, 4], from: [0.0, 0.0, 0.0], to: [25.0, 0.0, 0.0]}",
             "  - {id_range: [0, 4], from: [0.0, 0.0, 0.0], to: [25.0, 0.0, 0.0]}\n"
             + "\n".join(f"  - [{100 + i}, {nested(40, inner=str(i))}, 0.0]" for i in range(8))),
         names=B)
    # a vehicle file that asks for a huge symbolic job
    case("r2-size-vehicle-parameter-power-16", "vehicle", "size", COMPILE,
         veh(**{"parameters.kv": "(Mv + cv + 1) ** 16 ** 16"}), names=("sprung_mass.yaml",))


def _r2_places():
    taken = (TAKEN, "-o", "--output", "--outdir")
    long = "x" * 300
    for cmd, argv in [("simulate", ("simulate", "scenario.yaml", "--no-progress", "-o")),
                      ("roughness", ("roughness", "road.yaml", "-o")),
                      ("sweep", ("sweep", "sweep.yaml", "--workers", "1", "--no-progress", "-o")),
                      ("casestudy", ("casestudy", "study.yaml", "--quiet", "-o"))]:
        case(f"r2-{cmd}-o-folder-of-inputs", "cli", "places", argv + ("mtx",),
             names=("mtx", "-o", "--output", "--outdir"))
        case(f"r2-{cmd}-o-name-too-long", "cli", "places", argv + (long,),
             names=("-o", "--output", "--outdir"))
        case(f"r2-{cmd}-o-unwritable", "cli", "places", argv + ("/proc/vbgen_r2/out",),
             names=("-o", "--output", "--outdir", "/proc"))
        case(f"r2-{cmd}-o-taken-via-dotdot", "cli", "places", argv + (f"out/../{TAKEN}",), names=taken)
    for cmd, argv in [("sweep", ("sweep", "sweep.yaml", "--workers", "1", "--no-progress", "-o")),
                      ("casestudy", ("casestudy", "study.yaml", "--quiet", "-o"))]:
        case(f"r2-{cmd}-o-working-folder", "cli", "places", argv + (".",), names=("-o", "--output", "--outdir"))
        case(f"r2-{cmd}-o-working-folder-overwrite", "cli", "places", argv + (".", "--overwrite"),
             names=("-o", "--output", "--outdir"))
        case(f"r2-{cmd}-o-input-file-overwrite", "cli", "places",
             argv + (argv[1], "--overwrite"), names=("-o", "--output", "--outdir", argv[1]))
    case("r2-simulate-o-input-file-overwrite", "cli", "places",
         ("simulate", "scenario.yaml", "--no-progress", "-o", "scenario.yaml", "--overwrite"),
         names=("-o", "--output", "scenario.yaml"))
    case("r2-simulate-o-working-folder-overwrite", "cli", "places",
         ("simulate", "scenario.yaml", "--no-progress", "-o", ".", "--overwrite"),
         names=("-o", "--output"))
    case("r2-roughness-o-parent-folder", "cli", "places", ("roughness", "road.yaml", "-o", ".."),
         names=("-o", "--output"))
    ex = ("modes", "bridge.yaml", "-n", "3", "-o")
    case("r2-modes-export-working-folder", "cli", "places", ex + (".",), names=("-o",))
    case("r2-modes-export-working-folder-overwrite", "cli", "places", ex + (".", "--overwrite"),
         names=("-o",))
    case("r2-modes-export-input-file-overwrite", "cli", "places", ex + ("bridge.yaml", "--overwrite"),
         names=("-o", "bridge.yaml"))
    case("r2-modes-export-name-too-long", "cli", "places", ex + (long,), names=("-o",))
    case("r2-modes-export-unwritable", "cli", "places", ex + ("/proc/vbgen_r2/out",),
         names=("-o", "/proc"))
    case("r2-modes-export-taken-trailing-slash", "cli", "places", ex + (f"{TAKEN}/",),
         names=(TAKEN, "-o"))
    case("r2-modes-export-mtx-over-its-own-input", "cli", "places",
         ("modes", "mtx/bridge.yaml", "-n", "3", "-o", "mtx", "--overwrite"),
         names=("-o", "mtx"))
    cp = ("compile", "sprung_mass.yaml", "-o")
    case("r2-compile-o-name-too-long", "cli", "places", cp + (long,), names=("-o", "--output"))
    case("r2-compile-o-unwritable", "cli", "places", cp + ("/proc/vbgen_r2/gen",), names=("-o", "--output", "/proc"))
    case("r2-compile-o-taken-trailing-slash", "cli", "places", cp + (f"{TAKEN}/",), names=taken)
    case("r2-compile-o-taken-via-dotdot", "cli", "places", cp + (f"gen/../{TAKEN}",), names=taken)
    case("r2-compile-o-generated-file-is-a-folder", "cli", "places", cp + ("gen",),
         write("gen/sprung_mass.py/keep.txt", "a folder where the module would go\n"),
         names=("sprung_mass.py", "-o", "--output"))


def _r2_module():
    S = ("module", "scenario.yaml")
    nv = {"vehicles[0].vehicle": DELETE}
    gen = (ROOT / "generated" / "sprung_mass.py").read_text(encoding="utf-8")
    digest_line = next(line for line in gen.splitlines() if line.startswith("# module sha256"))
    hexd = digest_line.rsplit(" ", 1)[1]
    bad_digest = gen.replace(hexd, ("0" if hexd[0] != "0" else "1") + hexd[1:])
    no_digest = gen.replace(digest_line + "\n", "")
    truncated = gen[: len(gen) // 2]
    for id, value, files, forbid in [
        ("folder-name-os", {"name": "os", "path": "."}, {"os.py": gen}, ()),
        ("folder-name-dotdot", {"name": "../sprung_mass", "path": "mods"}, {"sprung_mass.py": gen}, ()),
        ("folder-name-slash", {"name": "mods/sprung_mass", "path": "."}, {"mods/sprung_mass.py": gen}, ()),
        ("folder-name-with-py", {"name": "sprung_mass.py", "path": "mods"}, {"mods/sprung_mass.py": gen}, ()),
        ("folder-name-empty", {"name": "", "path": "mods"}, {"mods/sprung_mass.py": gen}, ()),
        ("folder-name-integer", {"name": 5, "path": "mods"}, {}, ()),
        ("folder-path-integer", {"name": "sprung_mass", "path": 5}, {}, ()),
        ("folder-path-is-a-file", {"name": "sprung_mass", "path": "sprung_mass.yaml"}, {}, ()),
        ("folder-path-outside-tampered", {"name": "sprung_mass", "path": "../outside"},
         {"../outside/sprung_mass.py": _tampered_generated()}, ("imported from the working directory",)),
        ("folder-name-vbgen", {"name": "vbgen", "path": "mods"}, {"mods/vbgen.py": gen}, ()),
        ("folder-name-vbgen-cache", {"name": "vbgen_cache", "path": "mods"}, {"mods/vbgen_cache.py": gen}, ()),
        ("folder-name-numpy", {"name": "numpy", "path": "mods"}, {"mods/numpy.py": gen}, ()),
        ("folder-name-this-shadow", {"name": "this", "path": "mods"}, {"mods/this.py": gen}, (ZEN,)),
        ("folder-digest-edited", {"name": "sprung_mass", "path": "mods"}, {"mods/sprung_mass.py": bad_digest}, ()),
        ("folder-digest-line-removed", {"name": "sprung_mass", "path": "mods"}, {"mods/sprung_mass.py": no_digest}, ()),
        ("folder-truncated", {"name": "sprung_mass", "path": "mods"}, {"mods/sprung_mass.py": truncated}, ()),
        ("folder-empty-file", {"name": "sprung_mass", "path": "mods"}, {"mods/sprung_mass.py": ""}, ()),
        ("folder-is-a-package", {"name": "pkg", "path": "mods"}, {"mods/pkg/__init__.py": gen}, ()),
        ("folder-unknown-key", {"name": "sprung_mass", "path": "mods", "digest": "x"}, {"mods/sprung_mass.py": gen}, ()),
        ("folder-list", ["sprung_mass", "mods"], {}, ()),
        ("dotted-attribute", "vbgen_generated.sprung_mass.PARAM_NAMES", {}, ()),
        ("dotted-traversal", "vbgen_generated.._x", {}, ()),
        ("generated-os", "vbgen_generated.os", {}, ()),
        ("generated-init", "vbgen_generated.__init__", {}, ()),
        ("cache-dotdot", "vbgen_cache.v_..", {}, ()),
        ("list", ["vbgen_generated.sprung_mass"], {}, ()),
        ("bool", True, {}, ()),
        ("trailing-space", "vbgen_generated.sprung_mass ", {}, ()),
        ("builtins", "builtins", {}, ()),
        ("subprocess", "subprocess", {}, ()),
        ("antigravity", "antigravity", {}, ()),
    ]:
        edits = [write(p, t) for p, t in files.items()]
        case(f"r2-module-{id}", "scenario", "module", SIM, *edits,
             scn(**nv, **{"vehicles[0].module": value}), names=S, forbid=forbid)
    # edited code with a fresh digest: accepted by design (the digest is not a signature);
    # not a case. A module stale for the vehicle file it is named with is one:
    case("r2-module-folder-stale-for-vehicle-file", "scenario", "module", SIM,
         write("mods/sprung_mass.py", gen), veh(**{"parameters.cv": 10.0}),
         scn(**{"vehicles[0].module": {"name": "sprung_mass", "path": "mods"}}), names=S)
    case("r2-module-this-as-sweep-axis", "sweep", "module", SWEEP,
         scn(**AS_MODULE),
         yset("sweep.yaml", {"axes": {"vehicles[0].module": ["vbgen_generated.sprung_mass", "this"]}}),
         names=("sweep.yaml", "module"), forbid=(ZEN,))
    case("r2-module-folder-as-sweep-axis", "sweep", "module", SWEEP,
         scn(**AS_MODULE), write("mods/myveh.py", CWD_MODULE),
         yset("sweep.yaml", {"axes": {"vehicles[0].module": ["vbgen_generated.sprung_mass",
                                                             {"name": "myveh", "path": "mods"}]}}),
         names=("sweep.yaml", "module"), forbid=("imported from the working directory",))
    case("r2-module-this-in-casestudy", "casestudy", "module", STUDY,
         yset("study_scenario.yaml", {"vehicles[0].module": "this"}),
         names=("study_scenario.yaml", "module"), forbid=(ZEN,))
    case("r2-module-folder-os-in-casestudy", "casestudy", "module", STUDY,
         write("os.py", gen), yset("study_scenario.yaml", {"vehicles[0].module": {"name": "os", "path": "."}}),
         names=("study_scenario.yaml", "module"))
    case("r2-module-cwd-in-casestudy", "casestudy", "module", STUDY,
         write("myveh.py", CWD_MODULE), yset("study_scenario.yaml", {"vehicles[0].module": "myveh"}),
         names=("study_scenario.yaml", "module"), forbid=("imported from the working directory",))


def _r2_sweep():
    W, S = ("sweep.yaml",), ("scenario.yaml",)
    rough = {"psd": "eq5", "Ar": 2.0e-5, "length": 64, "points": 1024, "seed": 1}
    for id, cls, changes in [
        ("tyre-stiffness-zero-axis", "physics", {"axes": {"vehicles[0].parameters.kv": [0.0, 1.595e6]}}),
        ("tyre-stiffness-zero-star-axis", "physics", {"axes": {"vehicles[*].parameters.kv": [1.595e6, 0.0]}}),
        ("damping-negative-axis", "physics", {"axes": {"vehicles[0].parameters.cv": [0.0, -1000.0]}}),
        ("mass-negative-axis-second", "physics", {"axes": {"vehicles[0].parameters.Mv": [5750.0, -1.0]}}),
        ("parameter-nan-axis", "types", {"axes": {"vehicles[0].parameters.kv": [NAN, 1.595e6]}}),
        ("parameter-inf-axis", "types", {"axes": {"vehicles[0].parameters.kv": [1.595e6, INF]}}),
        ("parameter-expr-import-axis", "types", {"axes": {"vehicles[0].parameters.kv": [PWNED, 1.0e6]}}),
        ("speeds-nan", "types", {"axes.speeds": [NAN, 20.0]}),
        ("speeds-inf", "types", {"axes.speeds": [15.0, INF]}),
        ("speeds-kmh-negative", "physics", {"axes": {"speeds_kmh": [-10.0, 20.0]}}),
        ("speeds-and-speed-field", "types", {"axes": {"speeds": [15.0, 20.0], "vehicles[0].speed": [10.0, 12.0]}}),
        ("theta-axis-below-1", "physics", {"axes": {"integrator.theta": [1.4, 0.9]}}),
        ("dt-axis-beyond-nyquist", "physics", {"axes": {"integrator.dt": [0.002, 0.05]}}),
        ("dt-axis-nan", "types", {"axes": {"integrator.dt": [0.002, NAN]}}),
        ("end-time-axis-negative", "physics", {"axes": {"end.time": [0.3, -1.0]}}),
        ("start-axis-before-lane", "physics", {"axes": {"vehicles[0].start": [4.0, -50.0]}}),
        ("bridge-modes-axis-negative", "physics", {"axes": {"bridge_modes": [1, -1]}}),
        ("solver-axis-unknown", "types", {"axes": {"solver": ["fast", "cholesky"]}}),
        ("bridge-axis-missing-file", "types", {"axes": {"bridge": ["bridge.yaml", "nowhere.yaml"]}}),
        ("vehicle-axis-missing-file", "types", {"axes": {"vehicles[0].vehicle": ["sprung_mass.yaml", "nowhere.yaml"]}}),
        ("field-index-beyond", "types", {"axes": {"vehicles[3].speed": [1.0, 2.0]}}),
        ("field-negative-index", "types", {"axes": {"vehicles[-1].speed": [1.0, 2.0]}}),
        ("field-empty-path", "types", {"axes": {"": [1.0, 2.0]}}),
        ("field-dunder", "types", {"axes": {"__class__": [1, 2]}}),
        ("two-axes-same-field", "types", {"axes": {"speeds": [15.0, 20.0], "vehicles[*].speed": [1.0, 2.0]}}),
        ("range-num-zero", "types", {"axes.speeds": {"start": 10.0, "stop": 30.0, "num": 0}}),
        ("range-num-float", "types", {"axes.speeds": {"start": 10.0, "stop": 30.0, "num": 2.5}}),
        ("range-count-negative", "types", {"axes.speeds": {"start": 10.0, "count": -5}}),
        ("range-step-zero", "types", {"axes.speeds": {"start": 10.0, "count": 3, "step": 0.0}}),
        ("range-start-nan", "types", {"axes.speeds": {"start": NAN, "count": 2}}),
        ("range-step-nan", "types", {"axes.speeds": {"start": 10.0, "count": 2, "step": NAN}}),
        ("range-stop-inf", "types", {"axes.speeds": {"start": 10.0, "stop": INF, "num": 3}}),
        ("range-unknown-key", "types", {"axes.speeds": {"begin": 10.0, "count": 2}}),
        ("range-both-forms", "types", {"axes.speeds": {"start": 10.0, "stop": 30.0, "num": 3, "count": 2}}),
        ("range-text", "types", {"axes.speeds": "10..30"}),
        ("axis-nested-list", "types", {"axes.speeds": [[15.0], [20.0]]}),
        ("axis-null", "types", {"axes.speeds": None}),
        ("axes-empty", "types", {"axes": {}}),
        ("zip-all-unequal", "types", {"axes": {"speeds": [15.0, 20.0], "vehicles[0].start": [3.0, 4.0, 5.0]},
                                      "zip": "all"}),
        ("zip-axis-twice", "types", {"axes": {"speeds": [15.0, 20.0], "vehicles[0].start": [3.0, 4.0]},
                                     "zip": [["speeds", "vehicles[0].start"], ["speeds", "vehicles[0].start"]]}),
        ("zip-group-text", "types", {"zip": ["speeds"]}),
        ("retries-nan", "types", {"retries": NAN}),
        ("retries-bool", "types", {"retries": True}),
        ("retries-inf", "types", {"retries": INF}),
        ("retries-huge", "size", {"retries": 10 ** 30}),
        ("comfort-at-nan", "types", {"comfort": [{"name": "seat", "body": "mass", "at": [NAN, 0.0, 1.0]}]}),
        ("comfort-at-and-offset", "types", {"comfort": [{"name": "seat", "body": "mass", "at": [0.0, 0.0, 1.0],
                                                          "offset_from_cg": [0.0, 0.0, 0.0]}]}),
        ("comfort-no-position", "types", {"comfort": [{"name": "seat", "body": "mass"}]}),
        ("comfort-vehicle-unknown", "topology", {"comfort": [{"name": "seat", "vehicle": "truck9", "body": "mass",
                                                               "at": [0.0, 0.0, 1.0]}]}),
        ("comfort-duplicate-name", "types", {"comfort": [{"name": "seat", "body": "mass", "at": [0.0, 0.0, 1.0]},
                                                          {"name": "seat", "body": "mass", "at": [0.0, 0.0, 2.0]}]}),
        ("comfort-axis-integer", "types", {"comfort": [{"name": "seat", "body": "mass", "at": [0.0, 0.0, 1.0], "axis": 3}]}),
        ("comfort-offset-inf", "types", {"comfort": [{"name": "seat", "body": "mass", "offset_from_cg": [0.0, INF, 0.0]}]}),
        ("comfort-unknown-key", "types", {"comfort": [{"name": "seat", "body": "mass", "at": [0.0, 0.0, 1.0], "weighting": "Wk"}]}),
        ("scenario-inline-bad", "types", {"scenario": {"bridge": "bridge.yaml", "vehicles": "mass"}}),
        ("scenario-is-vehicle-file", "types", {"scenario": "sprung_mass.yaml"}),
        ("scenario-is-itself", "types", {"scenario": "sweep.yaml"}),
        ("base-dir-integer", "types", {"base_dir": 5}),
        ("base-dir-is-a-file", "types", {"base_dir": "scenario.yaml"}),
        ("description-list", "types", {"description": ["a", "b"]}),
    ]:
        names = W
        if id in ("scenario-is-vehicle-file",):
            names = ("sprung_mass.yaml", "sweep.yaml")
        if id in ("base-dir-is-a-file",):
            names = ("scenario.yaml", "sweep.yaml", "base_dir")
        case(f"r2-sweep-{id}", "sweep", cls, SWEEP, yset("sweep.yaml", changes), names=names)
    case("r2-sweep-speeds-tiny-end-by-distance", "sweep", "size", SWEEP,
         scn(end={"last_axle_past_bridge_end": 1.0}),
         yset("sweep.yaml", {"axes.speeds": [20.0, 1.0e-6]}), names=W)
    case("r2-sweep-seeds-negative", "sweep", "physics", SWEEP, scn(roughness=dict(rough)),
         yset("sweep.yaml", {"axes": {"seeds": [-1, 2]}}), names=W)
    case("r2-sweep-seeds-float", "sweep", "types", SWEEP, scn(roughness=dict(rough)),
         yset("sweep.yaml", {"axes": {"seeds": [1.5, 2]}}), names=W)
    case("r2-sweep-roughness-class-axis-unknown", "sweep", "types", SWEEP,
         scn(roughness={"psd": "iso8608", "class": "A", "length": 64, "points": 1024}),
         yset("sweep.yaml", {"axes": {"roughness.class": ["A", "Z"]}}), names=W)
    case("r2-sweep-damping-alpha-axis-1e9", "sweep", "physics", SWEEP,
         scn(damping={"alpha": 0.1, "beta": 0.0}),
         yset("sweep.yaml", {"axes": {"damping.alpha": [0.1, 1.0e9]}}), names=W)
    case("r2-sweep-base-scenario-speed-nan", "sweep", "types", SWEEP,
         scn(**{"vehicles[0].speed": NAN}), yset("sweep.yaml", {"axes": {"vehicles[0].start": [3.0, 4.0]}}),
         names=S)
    case("r2-sweep-base-scenario-newmark-conditional", "sweep", "physics", SWEEP,
         scn(integrator={"method": "newmark", "beta": 0.1, "gamma": 0.5, "dt": 0.01}), names=S)
    # the half car's tyre stiffness to zero by a sweep axis (the vehicle is compiled on demand)
    case("r2-sweep-half-car-tyre-stiffness-zero", "sweep", "physics", SWEEP,
         scn(**{"vehicles[0].vehicle": "half_car.yaml", "outputs.vehicle": {"name": "mass", "dof": "body.z"},
                "outputs.body_points[0].body": "body"}),
         yset("sweep.yaml", {"axes": {"vehicles[0].parameters.ktf": [400000.0, 0.0]}}),
         names=W, timeout=180.0)


def _r2_casestudy():
    C, SS = ("study.yaml",), ("study_scenario.yaml",)
    for id, cls, changes in [
        ("speeds-nan", "types", {"axes.speeds_kmh": [NAN, 60]}),
        ("speeds-zero", "physics", {"axes.speeds_kmh": [0, 60]}),
        ("speeds-inf", "types", {"axes.speeds_kmh": [40, INF]}),
        ("seeds-negative", "physics", {"axes": {"speeds_kmh": [40, 60], "seeds": [-1, 2]}}),
        ("seeds-count-zero", "types", {"axes": {"speeds_kmh": [40, 60], "seeds": {"start": 1, "count": 0}}}),
        ("tyre-stiffness-zero-axis", "physics", {"axes": {"speeds_kmh": [40, 60],
                                                          "vehicles[0].parameters.kv": [0.0]}}),
        ("mass-nan-axis", "types", {"axes": {"speeds_kmh": [40, 60], "vehicles[0].parameters.Mv": [NAN]}}),
        ("dt-axis-negative", "physics", {"axes": {"speeds_kmh": [40, 60], "integrator.dt": [-0.005]}}),
        ("retries-text", "types", {"retries": "x"}),
        ("retries-nan", "types", {"retries": NAN}),
        ("comfort-body-unknown", "topology", {"comfort": [{"name": "seat", "body": "chassis", "at": [0.0, 0.0, 1.0]}]}),
        ("scenario-integer", "types", {"scenario": 5}),
        ("unknown-key", "types", {"colour": "red"}),
    ]:
        case(f"r2-casestudy-{id}", "casestudy", cls, STUDY, yset("study.yaml", changes), names=C)
    for id, cls, changes in [
        ("points-north-nan", "types", {"outputs.points[0].north": NAN}),
        ("points-duplicate-name", "outputs", {"outputs.points[1].name": "A"}),
        ("roughness-Ar-nan", "types", {"roughness.Ar": NAN}),
        ("roughness-points-odd", "types", {"roughness.points": 1023}),
        ("roughness-length-too-short", "physics", {"roughness.length": 8}),
        ("integrator-newmark-conditional", "physics", {"integrator": {"method": "newmark", "beta": 0.1,
                                                                      "gamma": 0.5, "dt": 0.02}}),
        ("damping-alpha-1e9", "physics", {"damping": {"alpha": 1.0e9, "beta": 0.0}}),
        ("end-tail-nan", "types", {"end": {"last_axle_past_bridge_end": 1.0, "tail": NAN}}),
        ("vehicle-output-dof-unknown", "topology", {"outputs.vehicle.dof": "mass.roll"}),
    ]:
        case(f"r2-casestudy-scenario-{id}", "casestudy", cls, STUDY, yset("study_scenario.yaml", changes),
             names=SS)


def _r2_roughness():
    R = ("road.yaml",)
    for id, cls, changes in [
        ("points-nan", "types", {"roughness.points": NAN}),
        ("points-zero", "physics", {"roughness.points": 0}),
        ("points-2", "physics", {"roughness.points": 2}),
        ("length-nan", "types", {"roughness.length": NAN}),
        ("length-inf", "types", {"roughness.length": INF}),
        ("length-zero", "physics", {"roughness.length": 0}),
        ("seed-nan", "types", {"roughness.seed": NAN}),
        ("seed-text", "types", {"roughness.seed": "one"}),
        ("band-nan", "types", {"roughness.band": [NAN, 1.0]}),
        ("band-inf", "types", {"roughness.band": [0.1, INF]}),
        ("band-three-numbers", "types", {"roughness.band": [0.1, 1.0, 2.0]}),
        ("band-zero-width", "physics", {"roughness.band": [1.0, 1.0]}),
        ("band-negative", "physics", {"roughness.band": [-1.0, 1.0]}),
        ("band-beyond-nyquist", "physics", {"roughness.band": [0.1, 100.0]}),
        ("Gd-nan", "types", {"roughness.class": DELETE, "roughness.Gd": NAN}),
        ("Gd-and-class", "types", {"roughness.Gd": 6.4e-5}),
        ("class-list", "types", {"roughness.class": ["A", "B"]}),
        ("eq5-Ar-nan", "types", {"roughness.psd": "eq5", "roughness.class": DELETE, "roughness.Ar": NAN}),
        ("eq5-Ar-text", "types", {"roughness.psd": "eq5", "roughness.class": DELETE, "roughness.Ar": "good"}),
        ("eq5-without-Ar", "types", {"roughness.psd": "eq5", "roughness.class": DELETE}),
        ("power-w-nan", "types", {"roughness.psd": "power", "roughness.class": DELETE, "roughness.Ar": 2e-5,
                                  "roughness.w": NAN}),
        ("power-w-zero", "physics", {"roughness.psd": "power", "roughness.class": DELETE, "roughness.Ar": 2e-5,
                                     "roughness.w": 0}),
        ("dodds-w1-negative", "physics", {"roughness.psd": "dodds_robson", "roughness.class": DELETE,
                                          "roughness.Ar": 2e-5, "roughness.w1": -2.0, "roughness.w2": 1.5}),
        ("dodds-without-w2", "types", {"roughness.psd": "dodds_robson", "roughness.class": DELETE,
                                       "roughness.Ar": 2e-5, "roughness.w1": 2.0}),
        ("smooth-with-class", "types", {"roughness.psd": "smooth"}),
        ("coherent-gauge-nan", "types", {"roughness.tracks": "coherent", "roughness.gauge": NAN,
                                         "roughness.coherence": {"model": "exponential", "rho": 2.0}}),
        ("coherent-gauge-zero", "physics", {"roughness.tracks": "coherent", "roughness.gauge": 0,
                                            "roughness.coherence": {"model": "exponential", "rho": 2.0}}),
        ("coherent-rho-negative", "physics", {"roughness.tracks": "coherent", "roughness.gauge": 1.8,
                                              "roughness.coherence": {"model": "exponential", "rho": -2.0}}),
        ("coherent-rational-nu-zero", "physics", {"roughness.tracks": "coherent", "roughness.gauge": 1.8,
                                                  "roughness.coherence": {"model": "rational", "nu": 0, "p": 2}}),
        ("coherent-rational-p-text", "types", {"roughness.tracks": "coherent", "roughness.gauge": 1.8,
                                               "roughness.coherence": {"model": "rational", "nu": 0.5, "p": "two"}}),
        ("coherence-text", "types", {"roughness.tracks": "coherent", "roughness.gauge": 1.8,
                                     "roughness.coherence": "exponential"}),
        ("coherence-unknown-key", "types", {"roughness.tracks": "coherent", "roughness.gauge": 1.8,
                                            "roughness.coherence": {"model": "exponential", "rho": 2.0, "nu": 1}}),
        ("patch-length-nan", "types", {"roughness.patch_length": NAN}),
        ("patch-length-longer-than-road", "physics", {"roughness.patch_length": 1000.0}),
        ("average-of-negative", "physics", {"roughness.average_of": -1}),
        ("average-of-nan", "types", {"roughness.average_of": NAN}),
        ("oversample-negative", "physics", {"roughness.oversample": -4}),
        ("oversample-float", "types", {"roughness.oversample": 2.5}),
    ]:
        case(f"r2-roughness-{id}", "roughness", cls, ROUGH, yset("road.yaml", changes), names=R)
    case("r2-roughness-block-itself-with-bad-key", "roughness", "types", ROUGH,
         write("road.yaml", "psd: iso8608\nclass: B\npoints: 2048\nlenght: 256\n"), names=R)


def _r2_cli():
    for id, argv, names in [
        ("sweep-workers-negative", SWEEP[:4] + ("--workers", "-1", "--no-progress"), ("--workers",)),
        ("sweep-workers-huge", SWEEP[:4] + ("--workers", "100000", "--no-progress"), ("--workers",)),
        ("sweep-workers-text", SWEEP[:4] + ("--workers", "two", "--no-progress"), ("--workers",)),
        ("sweep-workers-float", SWEEP[:4] + ("--workers", "1.5", "--no-progress"), ("--workers",)),
        ("sweep-workers-with-scheduler", SWEEP[:4] + ("--workers", "2", "--no-progress", "--scheduler",
                                                      "tcp://127.0.0.1:9", "--connect-timeout", "1"),
         ("--workers", "--scheduler")),
        ("sweep-retries-text", SWEEP + ("--retries", "x"), ("--retries",)),
        ("sweep-retries-float", SWEEP + ("--retries", "1.5"), ("--retries",)),
        ("sweep-retries-huge", SWEEP + ("--retries", str(10 ** 30)), ("--retries",)),
        ("sweep-connect-timeout-negative", SWEEP + ("--connect-timeout", "-1"), ("--connect-timeout",)),
        ("sweep-connect-timeout-nan", SWEEP + ("--connect-timeout", "nan"), ("--connect-timeout",)),
        ("sweep-connect-timeout-inf", ("sweep", "sweep.yaml", "-o", "out", "--no-progress", "--scheduler",
                                       "tcp://127.0.0.1:9", "--connect-timeout", "inf"), ("--connect-timeout",)),
        ("sweep-run-fn-empty-function", SWEEP + ("--run-fn", "vbgen.study.sweep:"), ("--run-fn",)),
        ("sweep-run-fn-not-callable", SWEEP + ("--run-fn", "vbgen.limits:LIMITS"), ("--run-fn",)),
        ("sweep-run-fn-cwd-module", SWEEP + ("--run-fn", "myrun:run"), ("--run-fn",)),
        ("sweep-scheduler-empty", SWEEP + ("--scheduler", "", "--connect-timeout", "1"), ("--scheduler",)),
        ("sweep-file-missing", ("sweep", "nowhere.yaml", "-o", "out", "--workers", "1", "--no-progress"),
         ("nowhere.yaml",)),
        ("sweep-file-is-folder", ("sweep", "mtx", "-o", "out", "--workers", "1", "--no-progress"), ("mtx",)),
        ("sweep-no-output", ("sweep", "sweep.yaml", "--workers", "1"), ("-o", "--outdir")),
        ("simulate-solver-empty", SIM + ("--solver", ""), ("--solver",)),
        ("simulate-solver-upper-case", SIM + ("--solver", "FAST"), ("--solver",)),
        ("simulate-two-scenarios", ("simulate", "scenario.yaml", "study_scenario.yaml", "-o", "out"),
         ("study_scenario.yaml",)),
        ("simulate-file-is-bridge", ("simulate", "bridge.yaml", "-o", "out", "--no-progress"), ("bridge.yaml",)),
        ("simulate-file-empty-name", ("simulate", "", "-o", "out", "--no-progress"), ("scenario", "''", "simulate")),
        ("casestudy-solver-empty", STUDY + ("--solver", ""), ("--solver",)),
        ("casestudy-file-is-a-folder", ("casestudy", "mtx", "-o", "out", "--quiet"), ("mtx",)),
        ("casestudy-file-is-scenario", ("casestudy", "scenario.yaml", "-o", "out", "--quiet"), ("scenario.yaml",)),
        ("modes-n-float", ("modes", "bridge.yaml", "-n", "2.5"), ("-n", "--modes")),
        ("modes-n-nan", ("modes", "bridge.yaml", "-n", "nan"), ("-n", "--modes")),
        ("modes-n-1e3-text", ("modes", "bridge.yaml", "-n", "1e3"), ("-n", "--modes")),
        ("modes-file-is-vehicle", ("modes", "sprung_mass.yaml", "-n", "3"), ("sprung_mass.yaml",)),
        ("modes-file-is-scenario", ("modes", "scenario.yaml", "-n", "3"), ("scenario.yaml",)),
        ("compile-file-is-bridge", ("compile", "bridge.yaml", "-o", "gen"), ("bridge.yaml",)),
        ("compile-two-files-one-bad", ("compile", "sprung_mass.yaml", "nowhere.yaml", "-o", "gen"), ("nowhere.yaml",)),
        ("compile-same-file-twice", ("compile", "sprung_mass.yaml", "sprung_mass.yaml", "-o", "gen"),
         ("sprung_mass.yaml",)),
        ("roughness-points-zero", ROUGH_CLI + ("--class", "B", "--points", "0"), ("--points", "command line")),
        ("roughness-seed-float", ROUGH_CLI + ("--class", "B", "--seed", "1.5"), ("--seed", "command line")),
        ("roughness-format-unknown", ROUGH_CLI + ("--class", "B", "--format", "xml"), ("--format",)),
        ("roughness-band-nan", ROUGH_CLI + ("--class", "B", "--band", "nan", "1"), ("--band", "command line")),
        ("roughness-band-equal", ROUGH_CLI + ("--class", "B", "--band", "1", "1"), ("--band", "command line")),
        ("roughness-average-of-negative", ROUGH_CLI + ("--class", "B", "--average-of", "-1"),
         ("--average-of", "command line")),
        ("roughness-Ar-nan", ROUGH_CLI + ("--psd", "eq5", "--Ar", "nan"), ("--Ar", "command line")),
        ("roughness-Ar-inf", ROUGH_CLI + ("--psd", "eq5", "--Ar", "inf"), ("--Ar", "command line")),
        ("roughness-w1-negative", ROUGH_CLI + ("--psd", "dodds_robson", "--Ar", "2e-5", "--w1=-1", "--w2", "1.5"),
         ("--w1", "command line")),
        ("roughness-rho-zero", ROUGH_CLI + ("--class", "B", "--tracks", "coherent", "--gauge", "1.8",
                                            "--coherence", "exponential", "--rho", "0"), ("--rho", "command line")),
        ("roughness-nu-nan", ROUGH_CLI + ("--class", "B", "--tracks", "coherent", "--gauge", "1.8",
                                          "--coherence", "rational", "--nu", "nan", "--p", "2"), ("--nu", "command line")),
        ("roughness-gauge-negative", ROUGH_CLI + ("--class", "B", "--tracks", "coherent", "--gauge=-1.8",
                                                  "--coherence", "exponential", "--rho", "2"), ("--gauge", "command line")),
        ("roughness-class-with-eq5", ROUGH_CLI + ("--psd", "eq5", "--class", "B"), ("--class", "--psd", "command line")),
        ("roughness-Ar-with-iso-file", ROUGH + ("--Ar", "2e-5"), ("--Ar", "command line")),
        ("roughness-w-with-iso", ROUGH_CLI + ("--class", "B", "--w", "2.5"), ("--w", "command line")),
        ("roughness-no-psd-no-class", ROUGH_CLI, ("--psd", "--class", "--Ar", "command line")),
        ("roughness-file-and-bad-length", ROUGH + ("--length", "nan"), ("--length", "command line")),
        ("roughness-file-is-scenario", ("roughness", "scenario.yaml", "-o", "out"), ("scenario.yaml",)),
        ("verify-empty-name", ("verify", ""), ("verify", "''")),
        ("lift-limits-before-command", ("--lift-limits", "modes", "bridge.yaml"), ("--lift-limits",)),
    ]:
        edits = ()
        if id == "sweep-run-fn-cwd-module":
            edits = (write("myrun.py", CWD_MODULE + "def run(s, b):\n    return None\n"),)
        forbid = ("imported from the working directory",) if id == "sweep-run-fn-cwd-module" else ()
        case(f"r2-cli-{id}", "cli", "cli", argv, *edits, names=names, forbid=forbid)


def _round2():
    for part in (_r2_types_vehicle, _r2_physics_vehicle, _r2_types_bridge, _r2_types_scenario,
                 _r2_physics_scenario, _r2_mtx, _r2_size, _r2_places, _r2_module, _r2_sweep,
                 _r2_casestudy, _r2_roughness, _r2_cli):
        part()



# ==========================================================================================
# round 3: the force outputs (outputs.sections, reactions, members, links, envelopes) and
# vbgen influence (ids r3-...)
# ==========================================================================================
#
# Bases: forces_bridge.yaml (2D deck girder.1 … girder.4, a tower beam, a cable 'stay' from the
# rigid-link slave A1 of node 2, a two-node spring 'bearing', supports at 0, T0, B and a ground
# spring at 3), forces_scenario.yaml (every form of force output on it), influence_outputs.yaml
# (an outputs: mapping for vbgen influence --outputs).
#
# Tried and judged valid (not cases): a section on a girder line of one element (line:
# girder.2), components: My as a text (one component), a reaction at a node held only by a
# ground spring, a node displacement at a rigid-link slave (vbgen influence node:A1), the same
# --output twice (named member_stay and member_stay-2), an --outputs file that is a whole
# scenario (its outputs: are read), x at the very end of a girder line, per_element: 2.0, an
# envelope on the tower (a chain of one beam that is no deck). Found but no bad input: a lone
# envelope named deck_t or deck_static runs and gets no <name>_envelope.png (the plot finds the
# envelopes by the suffixes of their variables, study/force_results.py, plot_envelopes).

FB = "forces_bridge.yaml"
FSC = "forces_scenario.yaml"
IOUT = "influence_outputs.yaml"
FSIM = ("simulate", FSC, "-o", "out", "--no-progress")
INFL = ("influence", FB, "--lane", "lane1", "-o", "out")
MTX_LANE = transform("mtx/bridge.yaml", lambda t: t + "lanes:\n  - {name: lane1, chain: [0, 4], direction: 1, "
                     "approach: 5.0, exit: 10.0}\n", "a lane")


def fsc(**changes) -> Edit:
    return yset(FSC, changes)


def _r3_sections():
    F = (FSC,)
    for id, cls, changes, names in [
        ("element-near-miss", "topology", {"outputs.sections[1].element": "girdr.2"}, ("nearest: 'girder.2'",)),
        ("element-null", "types", {"outputs.sections[1].element": None}, F),
        ("element-is-cable", "topology", {"outputs.sections[1].element": "stay"}, F),
        ("element-is-spring", "topology", {"outputs.sections[1].element": "bearing"}, F),
        ("at-1.5", "outputs", {"outputs.sections[1].at": 1.5}, F),
        ("at-nan", "types", {"outputs.sections[1].at": NAN}, F),
        ("at-bool", "types", {"outputs.sections[1].at": True}, F),
        ("at-and-x", "outputs", {"outputs.sections[1].x": 1.0}, F),
        ("element-x-beyond-element", "outputs", {"outputs.sections[2].x": 6.5}, F),
        ("element-x-inf", "types", {"outputs.sections[2].x": INF}, F),
        ("element-and-line", "outputs", {"outputs.sections[1].line": "girder"}, F),
        ("no-element-line-or-lane", "outputs", {"outputs.sections[1]": {"name": "Q2", "at": 0.3}}, F),
        ("line-near-miss", "topology", {"outputs.sections[0].line": "girdr"}, ("nearest: 'girder'",)),
        ("line-is-cable", "topology", {"outputs.sections[0].line": "stay"}, F),
        ("line-x-beyond-line", "outputs", {"outputs.sections[0].x": 24.5}, F),
        ("line-x-missing", "outputs", {"outputs.sections[0].x": DELETE}, F),
        ("line-with-at", "outputs", {"outputs.sections[0].at": 0.5}, F),
        ("line-list", "types", {"outputs.sections[0].line": ["girder"]}, F),
        ("lane-near-miss", "topology", {"outputs.sections[3].lane": "lane2"}, ("nearest: 'lane1'",)),
        ("lane-s-on-approach", "outputs", {"outputs.sections[3].s": 2.0}, F),
        # a station key of another form beside the right one: silently ignored, the wrong station
        ("element-with-s", "outputs", {"outputs.sections[1].s": 3.0}, F),
        ("line-with-s", "outputs", {"outputs.sections[0].s": 17.0}, F),
        ("lane-with-x", "outputs", {"outputs.sections[3].x": 3.0}, F),
        ("component-Vy-2d", "topology", {"outputs.sections[1].components": ["Vy"]}, ("nearest: 'Vz'",)),
        ("component-T-2d", "topology", {"outputs.sections[1].components": ["My", "T"]}, F),
        ("components-empty", "types", {"outputs.sections[1].components": []}, F),
        ("components-duplicate", "outputs", {"outputs.sections[1].components": ["My", "My"]}, F),
        ("components-lower-case", "types", {"outputs.sections[1].components": ["my"]}, ("nearest: 'My'",)),
        ("name-with-dot", "outputs", {"outputs.sections[0].name": "M.mid"}, F),
        ("name-of-bridge-output", "outputs", {"outputs.sections[0].name": "mid"}, F),
        ("two-same-names", "outputs", {"outputs.sections[1].name": "M_mid"}, F),
        ("unknown-key", "types", {"outputs.sections[4]": {"name": "X", "element": "girder.2", "station": 0.5}}, F),
    ]:
        case(f"r3-sections-{id}", "scenario", cls, FSIM, fsc(**changes), names=names)


def _r3_reactions_members_links():
    F = (FSC,)
    for id, cls, changes, names in [
        ("reactions-node-near-miss", "topology", {"outputs.reactions[1].node": "t0"}, ("nearest: 'T0'",)),
        ("reactions-node-without-support", "topology", {"outputs.reactions[0].node": 2}, F),
        ("reactions-node-is-slave", "topology", {"outputs.reactions[0].node": "A1"}, F),
        ("reactions-node-on-spring-element", "topology", {"outputs.reactions[0].node": 4}, F),
        ("reactions-node-bool", "types", {"outputs.reactions[2].node": True}, F),
        ("reactions-component-Fy-2d", "topology", {"outputs.reactions[0].components": ["Fy"]}, F),
        ("reactions-component-not-supported", "topology", {"outputs.reactions[2].components": ["Fx"]}, F),
        ("reactions-moment-at-pin", "topology", {"outputs.reactions[0].components": ["My"]}, F),
        ("members-element-is-beam", "topology", {"outputs.members[0].element": "girder.1"}, F),
        ("members-cable-component-My", "topology", {"outputs.members[0].components": ["My"]}, F),
        ("members-spring-component-Fx", "topology", {"outputs.members[1].components": ["Fx"]}, F),
        ("members-element-and-elements", "outputs", {"outputs.members[0].elements": ["stay"]}, F),
        ("members-elements-empty", "types", {"outputs.members[0]": {"name": "stays", "elements": []}}, F),
        ("members-elements-duplicate", "outputs", {"outputs.members[0]": {"name": "stays", "elements": ["stay", "stay"]}}, F),
        ("members-elements-with-beam", "topology", {"outputs.members[0]": {"name": "stays", "elements": ["stay", "girder.1"]}}, F),
        ("members-elements-non-text", "types", {"outputs.members[0]": {"name": "stays", "elements": [1.5, True]}}, F),
        ("members-type-near-miss", "topology", {"outputs.members[0]": {"name": "all", "type": "cabel"}},
         ("nearest: 'cable'",)),
        ("members-type-none-in-bridge", "topology", {"outputs.members[0]": {"name": "all", "type": "truss"}}, F),
        ("members-type-and-element", "outputs", {"outputs.members[0].type": "cable"}, F),
        ("links-slave-is-master", "topology", {"outputs.links[0].slave": 2}, F),
        ("links-slave-near-miss", "topology", {"outputs.links[0].slave": "A2"}, ("nearest: 'A1'",)),
        ("links-component-Fy-2d", "topology", {"outputs.links[0].components": ["Fx", "Fy"]}, F),
        ("links-master-key", "types", {"outputs.links[0]": {"name": "anchor", "master": 2, "slave": "A1"}}, F),
    ]:
        case(f"r3-{id}", "scenario", cls, FSIM, fsc(**changes), names=names)
    # 10⁶ ids in one member entry: the same cable a million times (and 10⁵, which the YAML reader
    # reads in a few seconds: the 10⁶ take it about 45 s of the 60)
    case("r3-size-members-elements-1e5-copies", "scenario", "size", FSIM,
         sub(FSC, "{name: stay1, element: stay}",
             "{name: stay1, elements: [" + ", ".join(["stay"] * 100_000) + "]}"), names=F)


def _r3_envelopes():
    F = (FSC,)
    for id, cls, changes, names in [
        ("per-element-0", "types", {"outputs.envelopes[0].per_element": 0}, F),
        ("per-element-1e9", "size", {"outputs.envelopes[0].per_element": 10 ** 9}, F),
        ("per-element-51", "size", {"outputs.envelopes[0].per_element": 51}, F),
        ("per-element-float", "types", {"outputs.envelopes[0].per_element": 2.5}, F),
        ("per-element-text", "types", {"outputs.envelopes[0].per_element": "2"}, F),
        ("line-is-cable", "topology", {"outputs.envelopes[0].line": "stay"}, F),
        ("line-near-miss", "topology", {"outputs.envelopes[0].line": "girdr"}, ("nearest: 'girder'",)),
        ("lane-unknown", "topology", {"outputs.envelopes[0].line": DELETE, "outputs.envelopes[0].lane": "lane2"}, F),
        ("station-key-x", "types", {"outputs.envelopes[0].x": 12.0}, F),
        ("component-uy-2d", "topology", {"outputs.envelopes[0].components": ["uz", "uy"]}, F),
        ("components-empty", "types", {"outputs.envelopes[0].components": []}, F),
        ("name-of-bridge-output", "outputs", {"outputs.envelopes[0].name": "mid"}, F),
        ("name-with-dot", "outputs", {"outputs.envelopes[0].name": "de.ck"}, F),
        ("two-same-names", "outputs", {"outputs.envelopes[1]": {"name": "deck", "line": "girder"}}, F),
        # names whose variables in response.nc are those of another output: <name>_dead, _max, …
        ("name-force", "outputs", {"outputs.envelopes[0].name": "force"}, F),
        ("name-force-output", "outputs", {"outputs.envelopes[0].name": "force_output"}, F),
        ("names-deck-and-deck-static", "outputs", {"outputs.envelopes[1]": {"name": "deck_static", "line": "girder"}}, F),
        ("names-deck-and-deck-t", "outputs", {"outputs.envelopes[1]": {"name": "deck_t", "line": "girder"}}, F),
    ]:
        case(f"r3-envelopes-{id}", "scenario", cls, FSIM, fsc(**changes), names=names)
    # a girder line that is not one chain of beams: a beam girder.9 that does not continue it
    case("r3-envelopes-line-not-a-chain", "scenario", "topology", FSIM,
         yset(FB, {"elements[4]": {"id": "girder.9", "type": "beam", "nodes": ["T0", "B"], "section": "tower"}}),
         fsc(**{"outputs.sections": DELETE}), names=(FSC, FB))
    case("r3-sections-line-not-a-chain", "scenario", "topology", FSIM,
         yset(FB, {"elements[4]": {"id": "girder.9", "type": "beam", "nodes": ["T0", "B"], "section": "tower"}}),
         fsc(**{"outputs.envelopes": DELETE, "outputs.sections": [{"name": "M", "line": "girder", "x": 12.0}]}),
         names=(FSC, FB))
    # 50 stations per element of an 8 000-element beam: 400 001 stations, 1.2·10⁶ quantities (each
    # station costs its element's matrices: many minutes before the run)
    big = br(**{"nodes[0].id_range": [0, 8000], "nodes[0].to": [8000.0, 0.0, 0.0],
                "elements[0].chain": [0, 8000],
                "supports[1]": {"nodes": list(range(25, 8001, 25)), "fix": ["uz"]},
                "lanes[0].chain": [0, 8000]})
    case("r3-size-envelopes-per-element-50-on-8000-elements", "scenario", "size", SIM, big,
         scn(**{"outputs.envelopes": [{"name": "deck", "line": "beam", "per_element": 50}]}),
         names=("scenario.yaml",))


def _r3_imported_and_bombs():
    F = (FSC,)
    to_mtx = fsc(bridge="mtx/bridge.yaml")
    case("r3-mtx-force-outputs-on-imported-bridge", "scenario", "topology", FSIM, MTX_LANE, to_mtx, names=F)
    case("r3-mtx-reaction-only-on-imported-bridge", "scenario", "topology", FSIM, MTX_LANE, to_mtx,
         fsc(**{"outputs.sections": DELETE, "outputs.members": DELETE, "outputs.links": DELETE,
                "outputs.envelopes": DELETE, "outputs.reactions": [{"name": "left", "node": 0}]}), names=F)
    case("r3-mtx-envelope-on-lane-over-imported-matrices", "scenario", "topology", FSIM, MTX_LANE, to_mtx,
         fsc(**{"outputs.sections": DELETE, "outputs.members": DELETE, "outputs.links": DELETE,
                "outputs.reactions": DELETE, "outputs.envelopes": [{"name": "deck", "lane": "lane1"}]}), names=F)
    case("r3-size-yaml-bomb-in-envelopes", "scenario", "size", FSIM,
         sub(FSC, "  envelopes:\n", "  envelopes:\n" + alias_bomb(indent="    ") + "\n"), names=F)
    case("r3-size-yaml-bomb-in-components", "scenario", "size", FSIM,
         sub(FSC, "  sections:\n", "  sections:\n    - {name: B0, element: girder.1, components: &c0 [N, N, N, N, N, N, N, N, N]}\n"
             + "\n".join(f"    - {{name: B{i}, element: girder.1, components: &c{i} [" + ", ".join([f"*c{i - 1}"] * 9) + "]}"
                         for i in range(1, 9)) + "\n"), names=F)
    case("r3-size-deep-yaml-in-components", "scenario", "size", FSIM,
         sub(FSC, "components: [Vz, My]", "components: " + nested(10_000)), names=F)
    # a sweep whose second run has a bad station, a case study on the 3D twin girder
    case("r3-sweep-axis-section-x-off-line", "sweep", "outputs", SWEEP,
         yset("sweep.yaml", {"scenario": FSC, "axes": {"outputs.sections[0].x": [12.0, 99.0]}}),
         names=("sweep.yaml", FSC))
    case("r3-sweep-axis-per-element-1e9", "sweep", "size", SWEEP,
         yset("sweep.yaml", {"scenario": FSC, "axes": {"outputs.envelopes[0].per_element": [2, 10 ** 9]}}),
         names=("sweep.yaml", FSC))
    SS = ("study_scenario.yaml",)
    for id, cls, changes, names in [
        ("section-line-near-miss", "topology", {"outputs.sections": [{"name": "S", "line": "nort", "x": 12.0}]},
         ("nearest: 'north'",)),
        ("reaction-node-without-support", "topology", {"outputs.reactions": [{"name": "R", "node": 2}]}, SS),
        ("link-without-rigid-links", "topology", {"outputs.links": [{"name": "L", "slave": 0}]}, SS),
        ("section-name-is-point", "outputs", {"outputs.sections": [{"name": "A", "line": "north", "x": 6.0}]}, SS),
    ]:
        case(f"r3-casestudy-scenario-{id}", "casestudy", cls, STUDY, yset("study_scenario.yaml", changes), names=names)


def _r3_influence():
    O = ("--output",)
    for id, spec, names in [
        ("empty", "", O),
        ("no-kind", "section", O),
        ("kind-typo", "sectoin:girder+12", ("'section'",)),
        ("section-x-nan", "section:girder+nan", O),
        ("section-x-negative", "section:girder+-1", O),
        ("section-line-near-miss", "section:girdr+12", ("nearest: 'girder'",)),
        ("section-at-1.5", "section:girder.2@1.5", O),
        ("section-element-near-miss", "section:girdr.2@0.5", ("nearest: 'girder.2'",)),
        ("section-component-Vy-2d", "section:girder.2@0.5:Vy", ("nearest: 'Vz'",)),
        ("section-components-twice", "section:girder.2@0.5:My,My", O),
        ("section-components-trailing-colon", "section:girder.2@0.5:", O),
        ("too-many-colons", "section:girder.2@0.5:My:Vz", O),
        ("reaction-without-support", "reaction:2", O),
        ("reaction-at-slave", "reaction:A1", O),
        ("member-is-beam", "member:girder.1", O),
        ("member-near-miss", "member:sty", ("nearest: 'stay'",)),
        ("link-not-a-slave", "link:2", O),
        ("link-near-miss", "link:A2", ("nearest: 'A1'",)),
        ("node-unknown", "node:Z9", O),
        ("node-rz-2d", "node:2:rz", O),
    ]:
        case(f"r3-influence-output-{id}", "cli", "cli", INFL + ("--output", spec), names=names)
    M = ("--output", "section:girder+12:My")
    case("r3-influence-output-same-name-twice", "cli", "cli",
         INFL + ("--output", "M=section:girder+12", "--output", "M=reaction:0"), names=O)
    case("r3-influence-no-output", "cli", "cli", INFL, names=("--output", "--outputs"))
    for id, argv, names in [
        ("bridge-missing", ("influence", "nowhere.yaml", "--lane", "lane1", "-o", "out") + M, ("nowhere.yaml",)),
        ("bridge-is-scenario", ("influence", FSC, "--lane", "lane1", "-o", "out") + M, (FSC,)),
        ("bridge-dev-zero", ("influence", "/dev/zero", "--lane", "lane1", "-o", "out") + M, ("/dev/zero",)),
        ("lane-near-miss", ("influence", FB, "--lane", "lan1", "-o", "out") + M, ("nearest: 'lane1'",)),
        ("lane-missing", ("influence", FB, "-o", "out") + M, ("--lane",)),
        ("step-zero", INFL + M + ("--step", "0"), ("--step",)),
        ("step-nan", INFL + M + ("--step", "nan"), ("--step",)),
        ("step-1e-12", INFL + M + ("--step", "1e-12"), ("--step",)),
        ("step-1e-300", INFL + M + ("--step", "1e-300"), ("--step",)),
        ("points-per-element-1e9", INFL + M + ("--points-per-element", str(10 ** 9)), ("--points-per-element",)),
        ("step-and-points-per-element", INFL + M + ("--step", "0.5", "--points-per-element", "4"),
         ("--step", "--points-per-element")),
        ("offset-off-deck", INFL + M + ("--offset", "50"), ("--offset",)),
        ("offset-nan", INFL + M + ("--offset", "nan"), ("--offset",)),
        ("outputs-missing", INFL + ("--outputs", "nowhere.yaml"), ("nowhere.yaml",)),
        ("outputs-is-folder", INFL + ("--outputs", "mtx"), ("mtx",)),
        ("outputs-dev-zero", INFL + ("--outputs", "/dev/zero"), ("/dev/zero",)),
        ("outputs-plain-text", INFL + ("--outputs", TAKEN), (TAKEN,)),
        ("outputs-is-bridge", INFL + ("--outputs", FB), (FB,)),
        ("o-onto-file", INFL[:-2] + ("-o", TAKEN) + M, (TAKEN, "-o")),
        ("o-folder-of-inputs", INFL[:-2] + ("-o", "mtx") + M, ("mtx", "-o")),
        ("o-working-folder", INFL[:-2] + ("-o", ".") + M, ("-o",)),
        ("o-bridge-file-overwrite", INFL[:-2] + ("-o", FB, "--overwrite") + M, (FB, "-o")),
    ]:
        cls = "places" if id.startswith(("o-", "outputs-", "bridge-")) else "cli"
        case(f"r3-influence-{id}", "cli", cls, argv, names=names)
    case("r3-influence-outputs-binary", "cli", "places", INFL + ("--outputs", "pic.png"),
         write("pic.png", b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR" + NOT_UTF8), names=("pic.png",))
    case("r3-influence-o-earlier-simulate-run", "cli", "places", INFL[:-2] + ("-o", "prev") + M,
         write("prev/.vbgen-output.json", '{"vbgen": "0", "command": "simulate", "source": null, '
               '"files": ["summary.json"]}\n'),
         write("prev/summary.json", "{}\n"), names=("prev", "-o"))
    # the --outputs file (influence_outputs.yaml), one mistake each
    I = (IOUT,)
    OF = INFL + ("--outputs", IOUT)
    for id, cls, changes, names in [
        ("outputs-a-list", "types", {"outputs": [{"sections": []}]}, I),
        ("group-typo", "types", {"outputs.section": [{"name": "X", "line": "girder", "x": 3.0}]}, ("'sections'",)),
        ("members-elements-duplicate", "outputs", {"outputs.members[0].elements": ["stay", "stay"]}, I),
        ("bridge-dof-rz-2d", "topology", {"outputs.bridge[0].dof": "rz"}, I),
        ("bridge-lane-s-off-deck", "outputs", {"outputs.bridge[1].s": 99.0}, I),
        ("bridge-lane-offset-off-deck", "outputs", {"outputs.bridge[1].offset": 50.0}, I),
        ("bridge-name-of-section", "outputs", {"outputs.bridge[0].name": "M_mid"}, I),
        ("section-element-with-s", "outputs", {"outputs.sections[1].s": 3.0}, I),
        ("name-with-slash", "outputs", {"outputs.reactions[0].name": "left/right"}, I),
    ]:
        case(f"r3-influence-file-{id}", "cli", cls, OF, yset(IOUT, changes), names=names)
    case("r3-influence-file-only-envelopes", "cli", "outputs", OF,
         write(IOUT, "outputs:\n  envelopes:\n    - {name: deck, line: girder}\n"), names=("--output", IOUT))
    case("r3-influence-file-yaml-bomb", "cli", "size", OF,
         write(IOUT, "outputs:\n  sections:\n" + alias_bomb(indent="    ") + "\n"), names=I)
    # --overwrite onto the Matrix Market export that holds the bridge being read
    case("r3-influence-o-export-holding-its-bridge-overwrite", "cli", "places",
         ("influence", "mtx/bridge.yaml", "--lane", "lane1", "-o", "mtx", "--overwrite", "--output", "node:2:uz"),
         MTX_LANE, names=("-o", "mtx"))
    # imported matrices: force outputs refused, their names given
    case("r3-influence-mtx-section", "cli", "topology",
         ("influence", "mtx/bridge.yaml", "--lane", "lane1", "-o", "out", "--output", "section:beam+12"),
         MTX_LANE, names=("--output",))
    case("r3-influence-mtx-reaction-and-node", "cli", "topology",
         ("influence", "mtx/bridge.yaml", "--lane", "lane1", "-o", "out", "--output", "node:2:uz",
          "--output", "reaction:0:Fz"), MTX_LANE, names=("--output",))


def _round3():
    for part in (_r3_sections, _r3_reactions_members_links, _r3_envelopes, _r3_imported_and_bombs,
                 _r3_influence):
        part()



for _part in (_types_vehicle, _types_bridge, _types_scenario, _physics, _mtx, _topology,
              _outputs, _size, _places, _module, _cli, _sweep, _casestudy, _roughness, _round2,
              _round3):
    _part()

_ids = [c.id for c in CASES]
assert len(_ids) == len(set(_ids)), sorted({i for i in _ids if _ids.count(i) > 1})
