"""Static deflections against closed forms (Euler–Bernoulli and Timoshenko beams, 3D frame)."""

from __future__ import annotations

import numpy as np

E, NU = 2.0e11, 0.3
G = E / (2 * (1 + NU))
A, IY, IZ, J = 0.02, 3.0e-4, 5.0e-4, 2.0e-4

HEAD = f"""
materials:
  steel: {{E: {E}, nu: {NU}, density: 7850.0}}
sections:
  s: {{material: steel, A: {A}, Iy: {IY}, Iz: {IZ}, J: {J}, Ay: 0.016, Az: 0.012}}
"""


def beam_text(L, n, supports, theory="euler_bernoulli", extra=""):
    return HEAD + f"""
nodes:
  - {{id_range: [1, {n + 1}], from: [0, 0, 0], to: [{L}, 0, 0]}}
elements:
  - {{id: g, type: beam, chain: [1, {n + 1}], section: s, theory: {theory}}}
supports:
{supports}
{extra}
"""


SS = """  - {node: 1, fix: [ux, uy, uz, rx]}
  - {node: NLAST, fix: [uy, uz]}"""
CANT = """  - {node: 1, fix: all}"""


def rel(a, b):
    return abs(a - b) / abs(b)


def test_simply_supported_point_load(bridge_from_text):
    L, n, P = 12.0, 12, 5.0e4
    m = bridge_from_text(beam_text(L, n, SS.replace("NLAST", str(n + 1))))
    a = 4.0                                   # load at node 5 (x = 4)
    b = L - a
    u = m.to_full(m.static(m.nodal_load([(5, "uz", -P)])))
    EI = E * IY
    # closed form, point load at a: w(x ≤ a) = P b x (L² − b² − x²) / (6 L EI)
    for node, x in ((5, a), (3, 2.0), (2, 1.0)):
        w = -P * b * x * (L**2 - b**2 - x**2) / (6 * L * EI)
        assert rel(u[6 * (node - 1) + 2], w) < 1e-10
    # end rotation at x = 0: θ = P a b (L + b) / (6 L EI); ry = −dw/dx
    assert rel(u[4], P * a * b * (L + b) / (6 * L * EI)) < 1e-10


def test_simply_supported_udl_by_self_weight(bridge_from_text):
    """Self-weight through the consistent mass is the consistent UDL load vector: nodal
    deflections of cubic elements are then exact: w(x) = q x (L³ − 2Lx² + x³) / (24 EI)."""
    L, n = 20.0, 10
    m = bridge_from_text(beam_text(L, n, SS.replace("NLAST", str(n + 1))))
    u = m.to_full(m.static(m.gravity_load()))
    q = 7850.0 * A * 9.81
    EI = E * IY
    for node in (2, 4, 6):
        x = (node - 1) * L / n
        w = -q * x * (L**3 - 2 * L * x**2 + x**3) / (24 * EI)
        assert rel(u[6 * (node - 1) + 2], w) < 1e-10
    assert rel(u[6 * 5 + 2], -5 * q * L**4 / (384 * EI)) < 1e-10


def test_cantilever_point_and_udl(bridge_from_text):
    L, n, P = 6.0, 6, 1.0e4
    m = bridge_from_text(beam_text(L, n, CANT))
    tip = 6 * n
    u = m.to_full(m.static(m.nodal_load([(n + 1, "uz", -P), (n + 1, "uy", P)])))
    assert rel(u[tip + 2], -P * L**3 / (3 * E * IY)) < 1e-10
    assert rel(u[tip + 1], P * L**3 / (3 * E * IZ)) < 1e-10
    assert rel(u[tip + 4], P * L**2 / (2 * E * IY)) < 1e-10     # ry = −dw/dx > 0 for w < 0 growing
    u = m.to_full(m.static(m.gravity_load()))
    q = 7850.0 * A * 9.81
    assert rel(u[tip + 2], -q * L**4 / (8 * E * IY)) < 1e-10
    # axial and torsion
    u = m.to_full(m.static(m.nodal_load([(n + 1, "ux", P), (n + 1, "rx", P)])))
    assert rel(u[tip + 0], P * L / (E * A)) < 1e-10
    assert rel(u[tip + 3], P * L / (G * J)) < 1e-10


def test_timoshenko_cantilever_shear_correction(bridge_from_text):
    """Tip deflection PL³/(3EI) + PL/(κGA), κA = the shear area (Az for w, Ay for v)."""
    L, P = 1.0, 1.0e5            # a short, deep beam: the shear term matters
    for n in (1, 4):
        m = bridge_from_text(beam_text(L, n, CANT, theory="timoshenko"))
        u = m.to_full(m.static(m.nodal_load([(n + 1, "uz", -P), (n + 1, "uy", -P)])))
        w_ref = -(P * L**3 / (3 * E * IY) + P * L / (G * 0.012))
        v_ref = -(P * L**3 / (3 * E * IZ) + P * L / (G * 0.016))
        assert rel(u[6 * n + 2], w_ref) < 1e-10
        assert rel(u[6 * n + 1], v_ref) < 1e-10
        # the shear part is not negligible here (so the test can tell EB from Timoshenko)
        assert (P * L / (G * 0.012)) / abs(w_ref) > 0.05


def test_3d_frame_in_torsion(bridge_from_text):
    """L-shaped frame: arm 1 along X (fixed at the origin), arm 2 along Y, vertical tip load.
    Tip deflection P b³/(3EI) + P a³/(3EI) + P b² a/(GJ): arm 1 carries the torque P·b."""
    a, b, P = 5.0, 3.0, 2.0e4
    m = bridge_from_text(HEAD + f"""
nodes:
  - [A, 0, 0, 0]
  - [B, {a}, 0, 0]
  - [C, {a}, {b}, 0]
elements:
  - {{id: arm1, nodes: [A, B], section: s}}
  - {{id: arm2, nodes: [B, C], section: s}}
supports:
  - {{node: A, fix: all}}
""")
    u = m.to_full(m.static(m.nodal_load([("C", "uz", -P)])))
    ref = -(P * b**3 / (3 * E * IY) + P * a**3 / (3 * E * IY) + P * b**2 * a / (G * J))
    assert rel(u[6 * 2 + 2], ref) < 1e-10
    # the torsion of arm 1 is the twist P b a / (GJ) at B (rx < 0: the +Y side goes down)
    assert rel(u[6 * 1 + 3], -P * b * a / (G * J)) < 1e-10


def test_rotated_cantilever_is_the_rotated_answer(bridge_from_text):
    """A cantilever along an arbitrary direction (with its orientation vector rotated too)
    under the rotated load gives the rotated displacement of the X-axis cantilever."""
    L, P = 4.0, 1.0e4
    ang = np.deg2rad([25.0, -40.0, 70.0])
    cz, sz = np.cos(ang[2]), np.sin(ang[2])
    cy, sy = np.cos(ang[1]), np.sin(ang[1])
    cx, sx = np.cos(ang[0]), np.sin(ang[0])
    R = (np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]]) @ np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
         @ np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]]))
    tip = (R @ np.array([L, 0.0, 0.0])).tolist()
    ov = (R @ np.array([0.0, 1.0, 0.0])).tolist()
    f_loc = np.array([300.0, -P, 0.7 * P])
    f = R @ f_loc
    m = bridge_from_text(HEAD + f"""
nodes:
  - [1, 0, 0, 0]
  - [2, {tip[0]!r}, {tip[1]!r}, {tip[2]!r}]
elements:
  - {{nodes: [1, 2], section: s, orientation: [{ov[0]!r}, {ov[1]!r}, {ov[2]!r}]}}
supports:
  - {{node: 1, fix: all}}
""")
    u = m.to_full(m.static(m.nodal_load([(2, d, v) for d, v in zip(("ux", "uy", "uz"), f)])))[6:9]
    local = R.T @ u
    ref = np.array([f_loc[0] * L / (E * A), f_loc[1] * L**3 / (3 * E * IZ), f_loc[2] * L**3 / (3 * E * IY)])
    np.testing.assert_allclose(local, ref, rtol=1e-9, atol=1e-12 * np.abs(ref).max())


def test_timoshenko_2d_cantilever(bridge_from_text):
    """2D model: the same closed form with the shear area Az (only A, I, Az needed)."""
    L, P, Az = 1.0, 1.0e5, 0.012
    m = bridge_from_text(f"""
dimension: 2
materials:
  steel: {{E: {E}, nu: {NU}, density: 7850.0}}
sections:
  s: {{material: steel, A: {A}, I: {IY}, Az: {Az}, theory: timoshenko}}
nodes:
  - {{id_range: [1, 4], from: [0, 0, 0], to: [{L}, 0, 0]}}
elements:
  - {{chain: [1, 4], section: s}}
supports:
  - {{node: 1, fix: all}}
""")
    u = m.to_full(m.static(m.nodal_load([(4, "uz", -P)])))
    assert rel(u[6 * 3 + 2], -(P * L**3 / (3 * E * IY) + P * L / (G * Az))) < 1e-10
    assert np.all(np.isfinite(m.M_full.data)) and np.all(np.isfinite(m.K_full.data))
    res = m.modal(2)
    assert res.types[0] == "vertical"
