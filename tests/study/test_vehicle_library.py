"""Every shipped vehicle (``vehicles/*.yaml``) runs its library scenario and is physically sane.

Each vehicle has a short scenario ``examples/vehicle_library/<name>.yaml`` (0.8 s at 90 km/h:
it enters the 30 m simply supported 3D beam of examples/ss_beam_3d and its front axle passes
midspan). The references are independent of the compiler and of the FE/time-stepping code:

* the vehicle file itself, read here with a plain YAML reader and a small evaluator of its
  parameter expressions: the static tyre forces of the generated module sum to the weight
  g·Σm (to 1e-9), balance its moments about x and y (to 1e-9 of W·length), and all press
  down (compressive);
* beam theory: the static companion's midspan deflection under the vehicle's static tyre
  forces at their positions equals, at every time step, the closed form of a simply supported
  Euler-Bernoulli beam, w(L/2) = -Σ P·a·(3L² - 4a²)/(48·EI) with a the contact's distance
  from the nearer support (0 off the deck), to 1e-9 of its maximum (cubic Hermite elements are
  nodally exact; the torque of an eccentric lane does not move the spine vertically; measured
  7.6e-13);
* sanity of the dynamic run: complete, finite, no lift-off and no warning, every tyre force
  compressive throughout and below 3 times its static value, the maximum dynamic midspan
  deflection within [0.8, 2.0] of the static one (a class A road at 90 km/h; measured 0.93 to
  1.24, and 1.52 for the undamped sprung mass of Yang & Yau), vehicle
  displacements below 5 cm; at t = 0 the tyre forces carry the weight (to 1 %: the start is
  static equilibrium on the rough road, with the quasi-static velocity).

Numba compiles each generated module's kernels on first use (a few seconds per vehicle, then
cached); the runs themselves take well under a second each.
"""

from __future__ import annotations

import ast
import importlib
import math
import warnings
from pathlib import Path

import numpy as np
import pytest
from ruamel.yaml import YAML

import vbgen
from vbgen.study.netcdf import dof_history, dof_table

ROOT = Path(__file__).resolve().parents[2]
VEHICLES = sorted((ROOT / "vehicles").glob("*.yaml"))
LIBRARY = ROOT / "examples" / "vehicle_library"

#: Stated tolerances.
WEIGHT_RTOL = 1e-9          # Σ static tyre forces against g·Σm, and the moments
STATIC_RTOL = 1e-9          # static companion against the closed form, of its maximum
DAF_RANGE = (0.8, 2.0)      # dynamic / static maximum midspan deflection
TYRE_RANGE = (0.0, 3.0)     # dynamic tyre force / static tyre force, exclusive bounds
MAX_VEHICLE_DISPLACEMENT = 0.05   # m (and rad)
START_RTOL = 1e-2           # Σ tyre forces at t = 0 against the weight


def read_yaml(path: Path):
    return YAML(typ="safe").load(path.read_text(encoding="utf-8"))


_FUNCS = {"sqrt": math.sqrt, "sin": math.sin, "cos": math.cos, "tan": math.tan,
          "asin": math.asin, "acos": math.acos, "atan": math.atan, "abs": abs}
_BINOPS = {ast.Add: lambda a, b: a + b, ast.Sub: lambda a, b: a - b,
           ast.Mult: lambda a, b: a * b, ast.Div: lambda a, b: a / b,
           ast.Pow: lambda a, b: a ** b}


class Params:
    """The parameters of a vehicle file, evaluated independently of vbgen's reader."""

    def __init__(self, raw: dict):
        self.raw = dict(raw or {})
        self.values: dict[str, float] = {}

    def __call__(self, value) -> float:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
        return self._node(ast.parse(str(value), mode="eval").body)

    def _name(self, name: str) -> float:
        if name == "pi":
            return math.pi
        if name not in self.values:
            self.values[name] = self(self.raw[name])
        return self.values[name]

    def _node(self, node) -> float:
        if isinstance(node, ast.Constant):
            return float(node.value)
        if isinstance(node, ast.Name):
            return self._name(node.id)
        if isinstance(node, ast.UnaryOp):
            v = self._node(node.operand)
            return -v if isinstance(node.op, ast.USub) else v
        if isinstance(node, ast.BinOp):
            return _BINOPS[type(node.op)](self._node(node.left), self._node(node.right))
        if isinstance(node, ast.Call):
            return _FUNCS[node.func.id](self._node(node.args[0]))
        raise ValueError(f"unexpected expression node {ast.dump(node)}")


def vehicle_statics(path: Path):
    """(g, [(mass, x, y)] of bodies and contact masses, {contact: (x, y)}) from the file."""
    spec = read_yaml(path)
    p = Params(spec.get("parameters"))
    g = p(spec.get("gravity", 9.81))
    masses = [(p(b["mass"]), p(b["cg"][0]), p(b["cg"][1])) for b in spec["bodies"]]
    contacts = {}
    for c in spec.get("contacts", []):
        x, y = p(c["at"][0]), p(c["at"][1])
        contacts[c["name"]] = (x, y)
        if "mass" in c:
            masses.append((p(c["mass"]), x, y))
    return g, masses, contacts


def beam_midspan(P, a, L, EI):
    """Midspan deflection (m, up positive) of a simply supported beam under downward point
    loads P (N) at distances a (m) from the left support; loads off the span count zero."""
    P, a = np.asarray(P, float), np.asarray(a, float)
    on = (a >= 0.0) & (a <= L)
    d = np.minimum(a, L - a)                       # distance from the nearer support
    return -np.sum(np.where(on, P * d * (3 * L**2 - 4 * d**2) / (48 * EI), 0.0), axis=-1)


def test_every_vehicle_has_a_library_scenario():
    """A shipped vehicle without its scenario (or a scenario of a vehicle that is not
    shipped) is a failure: the library is what this file runs."""
    names = {p.stem for p in VEHICLES}
    scenarios = {p.stem for p in LIBRARY.glob("*.yaml")}
    assert names == scenarios, (names ^ scenarios)
    assert len(names) >= 11
    for name in names:
        sc = read_yaml(LIBRARY / f"{name}.yaml")
        (veh,) = sc["vehicles"]
        assert veh["vehicle"] == f"../../vehicles/{name}.yaml"
        assert veh["module"] == f"vbgen_generated.{name}"


@pytest.mark.parametrize("path", VEHICLES, ids=lambda p: p.stem)
def test_library_scenario_runs_and_is_sane(path):
    name = path.stem
    scenario = LIBRARY / f"{name}.yaml"
    sc = read_yaml(scenario)
    (veh,) = sc["vehicles"]
    vname = veh.get("name", "vehicle1")

    # --- statics of the vehicle file against the generated module ------------------------
    g, masses, contacts = vehicle_statics(path)
    mod = importlib.import_module(veh["module"])
    assert tuple(mod.CONTACT_NAMES) == tuple(contacts)
    fst = mod.static_contact_forces()
    assert np.all(fst > 0), dict(zip(mod.CONTACT_NAMES, fst))
    m = np.array(masses)
    weight = g * m[:, 0].sum()
    cx = np.array([contacts[c][0] for c in mod.CONTACT_NAMES])
    cy = np.array([contacts[c][1] for c in mod.CONTACT_NAMES])
    length = max(1.0, np.ptp(cx))
    assert fst.sum() == pytest.approx(weight, rel=WEIGHT_RTOL)
    assert abs(fst @ cx - g * m[:, 0] @ m[:, 1]) <= WEIGHT_RTOL * weight * length
    assert abs(fst @ cy - g * m[:, 0] @ m[:, 2]) <= WEIGHT_RTOL * weight * length

    # --- the run --------------------------------------------------------------------------
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = vbgen.simulate(scenario, progress=False)
    assert not [str(w.message) for w in caught]
    s = res.summary
    assert res.complete and s["complete"] and not s.get("error")
    assert not s["lift_off"] and not s["warnings"]
    ds = res.dataset
    t = ds["time"].values
    assert t[0] == 0.0 and t[-1] == pytest.approx(sc["end"]["time"], abs=1.01 * s["dt"])
    assert len(t) == s["steps"] + 1 and s["steps"] <= 600          # a short run
    for var in ("bridge_displacement", "bridge_static_displacement", "vehicle_displacement",
                "vehicle_acceleration", "contact_force"):
        assert np.all(np.isfinite(ds[var].values)), var
    for var in ("vehicle_rotation", "vehicle_angular_acceleration"):    # a vehicle with rotations
        assert var not in ds or np.all(np.isfinite(ds[var].values)), var

    # --- static companion against beam theory ---------------------------------------------
    bridge = read_yaml(scenario.parent / sc["bridge"])
    (material,) = bridge["materials"].values()
    (section,) = bridge["sections"].values()
    EI = material["E"] * section["Iy"]
    (nodes,) = bridge["nodes"]
    L = nodes["to"][0] - nodes["from"][0]
    (lane,) = [ln for ln in bridge["lanes"] if ln["name"] == veh["lane"]]
    u = veh["speed_kmh"] / 3.6
    a = veh["start"] + u * t[:, None] + cx[None, :] - lane["approach"]   # from the left support
    ref = beam_midspan(fst[None, :], a, L, EI)
    static = ds["bridge_static_displacement"].sel(bridge_output="midspan").values
    assert np.abs(ref).max() > 0 and np.abs(static - ref).max() <= STATIC_RTOL * np.abs(ref).max()

    # --- sanity of the dynamic run ---------------------------------------------------------
    dyn = ds["bridge_displacement"].sel(bridge_output="midspan").values
    daf = np.abs(dyn).max() / np.abs(static).max()
    assert DAF_RANGE[0] <= daf <= DAF_RANGE[1], daf
    labels = [f"{vname}/{c}" for c in mod.CONTACT_NAMES]
    F = ds["contact_force"].sel(contact=labels).values
    ratio = F / fst[None, :]
    assert TYRE_RANGE[0] < ratio.min() and ratio.max() < TYRE_RANGE[1], (ratio.min(), ratio.max())
    # it starts in (quasi-)static equilibrium on the rough road: the tyre forces carry the weight
    assert F[0].sum() == pytest.approx(weight, rel=START_RTOL)
    q = dof_table(ds, "displacement")[1]            # translations (m) and rotations (rad)
    assert np.abs(q).max() < MAX_VEHICLE_DISPLACEMENT


def test_seat_follows_its_cushion_and_gives_comfort_outputs():
    """car_with_seat: the seat DOF moves as a 1-DOF oscillator on the body floor, and is the
    body point of its scenario, with ISO 2631-1 metrics.

    Reference: the seat's own equation m·z̈ = -c·(ż - ẏ) - k·(z - y), with m, k, c read from the
    vehicle file and the floor motion y = z_b + y_s·roll - x_s·pitch of the run's body DOFs
    (small rotations, docs/conventions.md), integrated independently by scipy.signal.lsim
    (exact for piecewise-linear input) from the run's initial seat state: the cushion
    deflection z - y to 1 % of its maximum; the seat acceleration against that equation
    evaluated on the run's states, to 1 % of its maximum (Wilson-θ satisfies equilibrium at
    t + θ·dt, not exactly at the step; the measured gaps are 0.1 % and 0.2 %).
    """
    from scipy import signal

    from vbgen.study import comfort
    spec = read_yaml(ROOT / "vehicles" / "car_with_seat.yaml")
    p = Params(spec["parameters"])
    m, k, c = p("mseat"), p("kseat"), p("cseat")
    xs, ys = p("xs"), p("ys")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = vbgen.simulate(LIBRARY / "car_with_seat.yaml", progress=False)
    ds = res.dataset
    t = ds["time"].values

    def dof(var, name):
        # a rotation is in the rotational companion of var (vehicle_rotation, ...)
        return dof_history(ds, var.split("_", 1)[1], f"car/{name}")

    floor = {var: dof(var, "body.z") + ys * dof(var, "body.roll") - xs * dof(var, "body.pitch")
             for var in ("vehicle_displacement", "vehicle_velocity")}
    z, zd = dof("vehicle_displacement", "seat.z"), dof("vehicle_velocity", "seat.z")
    y, yd = floor["vehicle_displacement"], floor["vehicle_velocity"]
    oscillator = signal.StateSpace([[0, 1], [-k / m, -c / m]], [[0, 0], [k / m, c / m]],
                                   np.eye(2), np.zeros((2, 2)))
    _, out, _ = signal.lsim(oscillator, np.c_[y, yd], t, X0=[z[0], zd[0]])
    assert np.abs(out[:, 0] - z).max() <= 1e-2 * np.abs(z - y).max()
    acc = dof("vehicle_acceleration", "seat.z")
    assert np.abs(acc - (-c * (zd - yd) - k * (z - y)) / m).max() <= 1e-2 * np.abs(acc).max()
    # the scenario's body point on the seat is the seat DOF
    point = ds["point_displacement"].sel(body_point="seat").values
    np.testing.assert_allclose(point, z, rtol=0, atol=1e-15)
    metrics = comfort.point_comfort(ds, "seat", offset_from_cg=(0.0, 0.0, 0.0), vehicle="car")
    assert np.isfinite(metrics.rms) and metrics.rms > 0 and np.isfinite(metrics.vdv)
