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

from .workspace import (DELETE, ROOT, TAKEN, Edit, alias_bomb, matrix, pattern_matrix, prepend_bytes, remove,
                        sub, transform, write, yset)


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
    ex = ("modes", "bridge.yaml", "-n", "3", "--export")
    case("modes-export-empty", "cli", "places", ex + ("",), names=("--export",))
    case("modes-export-existing-file", "cli", "places", ex + (TAKEN,), names=(TAKEN, "--export"))
    case("modes-export-under-a-file", "cli", "places", ex + (under,), names=(TAKEN, "--export"))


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


for _part in (_types_vehicle, _types_bridge, _types_scenario, _physics, _mtx, _topology,
              _outputs, _size, _places, _module, _cli, _sweep, _casestudy, _roughness):
    _part()

_ids = [c.id for c in CASES]
assert len(_ids) == len(set(_ids)), sorted({i for i in _ids if _ids.count(i) > 1})
