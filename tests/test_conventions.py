"""The conventions of docs/conventions.md, checked across modules against hand reasoning.

Each check derives the expected sign from the written convention (θ × r kinematics, lateral
offset left of travel, forces positive pressing down, roughness positive up) and compares it
with what the vehicle compiler, the bridge model and the lanes actually produce.
"""

from pathlib import Path

import numpy as np
import pytest

import vbgen_generated.full_car as full_car
import vbgen_generated.half_car as half_car
import vbgen_generated.sprung_mass as sprung_mass
from vbgen.bridge.build import load_bridge
from vbgen.bridge.model import BridgeModel
from vbgen.road.lanes import build_lanes, lane_by_name

ROOT = Path(__file__).resolve().parents[1]


def test_bridge_dof_order_is_ux_uy_uz_rx_ry_rz():
    assert [BridgeModel.full_dof(3, d) for d in ("ux", "uy", "uz", "rx", "ry", "rz")] == \
        list(range(18, 24))


def test_positive_pitch_lowers_points_ahead_of_the_cg():
    # Δ_front = z_body − x_f·θ − z_axle (θ × r with r = (x_f, 0, 0)), so ∂²V/∂z_axle∂θ = +k·x_f:
    # positive for the front axle (x_f > 0 from the CG at x = 0), negative for the rear one.
    M, C, K = half_car.vehicle_matrices()
    pitch = half_car.DOF_NAMES.index("body.pitch")
    front, rear = half_car.DOF_NAMES.index("front.z"), half_car.DOF_NAMES.index("rear.z")
    assert half_car.CONTACT_X[0] > 0 > half_car.CONTACT_X[1]
    assert K[front, pitch] > 0 and K[rear, pitch] < 0


def test_positive_roll_raises_the_left_side():
    # Δ_left = z_body + y_l·φ − z_wheel (θ × r with r = (0, y_l, 0)): ∂²V/∂z_wheel∂φ = −k·y_l,
    # negative for the left wheels (y > 0), positive for the right ones.
    M, C, K = full_car.vehicle_matrices()
    roll = full_car.DOF_NAMES.index("body.roll")
    for name, y in zip(("wheel_fl.z", "wheel_fr.z", "wheel_rl.z", "wheel_rr.z"), full_car.CONTACT_Y):
        assert np.sign(K[full_car.DOF_NAMES.index(name), roll]) == -np.sign(y)


@pytest.mark.parametrize("module", [half_car, full_car, sprung_mass])
def test_static_contact_forces_press_down_and_carry_the_weight(module):
    forces = module.static_contact_forces()
    M, _, _ = module.vehicle_matrices()
    assert np.all(forces > 0)
    # Vertical DOFs of bodies carry the mass; the sum of the z-rows of M is the vehicle's mass
    # plus the contact masses (zero here) — compare with g·Σ(masses on z DOFs).
    z_rows = [i for i, n in enumerate(module.DOF_NAMES) if n.endswith(".z")]
    mass = sum(M[i, i] for i in z_rows)
    g = 9.81
    assert forces.sum() == pytest.approx(mass * g, rel=1e-12)


def test_a_bump_presses_the_tyre_harder_on_the_bridge():
    # Roughness is positive up: a bump r compresses the tyre spring, so the force on the bridge,
    # pb = −N·(Fst + kv·r), becomes more negative (downward).
    m = sprung_mass
    p = m.PARAM_DEFAULTS.copy()
    kv = p[m.PARAM_NAMES.index("kv")]
    w = 1
    dofs = np.zeros((m.NC, w), dtype=np.int64)
    N = np.ones((m.NC, w))
    zero = np.zeros((m.NC, w))
    ncc, nvc = len(m.CC_PAIRS), len(m.VC_PAIRS)
    out = [np.zeros((ncc, w, w)) for _ in range(3)] + [np.zeros((nvc, w)) for _ in range(4)] + \
        [np.zeros((m.NC, w)), np.zeros(m.NV)]
    r = np.array([0.01])
    m.stamp(p, dofs, N, zero, zero, 10.0, 0.0, r, np.zeros(1), np.zeros(1), *out)
    pb = out[7]
    fst = m.static_contact_forces()[0]
    assert pb[0, 0] == pytest.approx(-(fst + kv * 0.01), rel=1e-12)


def test_lateral_offset_is_left_of_travel_and_couples_torsion_by_theta_cross_r():
    model = load_bridge(ROOT / "examples" / "ss_beam_3d" / "bridge.yaml")
    lanes = build_lanes(model)
    theta = 1e-3
    u_full = np.zeros(6 * model.n_nodes)
    u_full[3::6] = theta  # a section rotation rx = θ everywhere (right-handed about +X)
    free_full = np.asarray(model.free_full)
    u_free = np.where(free_full >= 0, u_full[np.maximum(free_full, 0)], 0.0)
    e = np.array([1.5])
    for name, direction in (("lane1", +1), ("lane2", -1)):
        lane = lane_by_name(lanes, name)
        s = np.array([0.5 * (lane.bridge_start + lane.bridge_end)])  # mid-span, torsion free
        w, _, _ = lane.displacement(s, e, u_free)
        # The contact sits at global y = direction·e, and θ × r gives w = y·θ.
        assert w[0] == pytest.approx(direction * e[0] * theta, rel=1e-12)


def test_section_force_and_reaction_signs():
    """docs/conventions.md, "Section forces and reactions": on the simply supported deck beam
    along +X (default axes, z' up) a downward load at a gives My = +P·a(L−a)/L under it
    (sagging positive), Vz = +P(L−a)/L before it and −P·a/L after it (dMy/dx' = Vz), upward
    support reactions Fz > 0 (the force of the support on the bridge), and for a load to the
    left of the deck axis (e > 0) a torque T that is the moment of the load about +x'."""
    from vbgen.bridge.forces import ForceSet

    model = load_bridge(ROOT / "examples" / "ss_beam_3d" / "bridge.yaml")
    lane = build_lanes(model)[0]
    xyz = model.nodes.xyz
    L = lane.bridge_length
    x0 = xyz[model.elements.nodes[0, 0], 0]
    assert model.elements.axes[0][2] @ [0.0, 0.0, 1.0] > 0.99        # z' up on this deck
    fs = ForceSet(model)
    e = 3
    fs.add_section("before", e, 0.5, ["Vz", "My", "T"], "before the load")
    e2 = len(model.elements.ids) - 3
    fs.add_section("after", e2, 0.5, ["Vz"], "after the load")
    row = model.elements.nodes[0, 0]
    spec = model.spec
    key = spec.node_keys[row]
    fixed = [d in spec.restraints.get(key, ()) for d in ("ux", "uy", "uz", "rx", "ry", "rz")]
    fs.add_reaction("left", int(row), ["Fz"], fixed, np.zeros(6), "left support")
    a = 0.5 * L
    P = 1.0
    il = fs.influence(lane, [lane.bridge_start + a], offset=lane.offset + 0.5)[0]
    xs = np.mean(xyz[model.elements.nodes[e], 0]) - x0
    assert il[0] == pytest.approx(P * (L - a) / L, rel=1e-6)          # Vz before the load > 0
    assert il[1] == pytest.approx(P * xs * (L - a) / L, rel=1e-6)     # My sagging > 0
    assert il[3] == pytest.approx(-P * a / L, rel=1e-6)               # Vz after the load < 0
    assert il[4] == pytest.approx(P * (L - a) / L, rel=1e-6)          # Fz up
    # a downward load at e left of the axis (+Y for travel in +X) has the moment
    # (0, e, 0) × (0, 0, −P) = −P·e about +x'; both ends hold rx, so each support takes P·e/2
    # and the part before the station is in equilibrium with T on its face: T = −P·e/2
    e_load = lane.offset + 0.5
    assert il[2] == pytest.approx(-P * e_load / 2, rel=1e-6)
