"""Force recovery (src/vbgen/bridge/forces.py) against independent references.

* A point load inside an element: the static midspan moment of a simply supported beam is PL/4
  to 1e-9 on any mesh, the load and the station anywhere inside elements (hypothesis).
* Random 3D beam chains (skewed members, explicit orientations, a load with a lateral arm,
  so torsion too): every section force at a random station equals the one of a second model
  in which the element is split at the load and at the station, the load is a nodal force and
  moment and the section force is read from the end forces k·u of the element that ends at the
  station, with the sign table of docs/conventions.md written again here.
* The dead-load state: self-weight moment wL²/8 and reactions wL/2 of a simply supported beam;
  a cable's dead force equals its tension when nothing else loads it.
"""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from vbgen.bridge import elements as el
from vbgen.bridge import load_bridge
from vbgen.bridge.forces import SECTION_COMPONENTS, ForceSet
from vbgen.road.lanes import build_lanes

# the sign table of docs/conventions.md: reported component = sign × (local face vector on the
# face with outward normal +x', of the part beyond the station acting on the part before it)
SIGNS = {"N": (0, 1.0), "Vy": (1, -1.0), "Vz": (2, -1.0), "T": (3, 1.0), "My": (4, -1.0), "Mz": (5, 1.0)}


def _write(tmp_path, name, data) -> str:
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return str(path)


def _ss_beam(tmp_path, xs, dimension=2, mass="consistent"):
    """A simply supported beam over nodes at x positions ``xs`` with a lane over it."""
    nodes = [[i, float(x), 0.0, 0.0] for i, x in enumerate(xs)]
    sec = {"material": "c", "A": 2.0, "mass_per_length": 5000.0}
    sec.update({"I": 1.5} if dimension == 2 else {"Iy": 1.5, "Iz": 9.0, "J": 2.0})
    data = {"name": "ss", "dimension": dimension, "mass_matrix": mass,
            "materials": {"c": {"E": 3.0e10, "nu": 0.2, "density": 2500.0}},
            "sections": {"g": sec}, "nodes": nodes,
            "elements": [{"id": "g", "chain": [0, len(xs) - 1], "section": "g", "deck": True}],
            "supports": [{"node": 0, "fix": ["ux", "uy", "uz", "rx"] if dimension == 3 else ["ux", "uz"]},
                         {"node": len(xs) - 1, "fix": ["uy", "uz"] if dimension == 3 else ["uz"]}],
            "lanes": [{"name": "l", "chain": [0, len(xs) - 1]}]}
    return load_bridge(_write(tmp_path, f"ss{len(xs)}{dimension}{mass}", data))


def _locate(model, x):
    """(element, ξ) of the beam containing x (the element starting there at a node)."""
    xyz = model.nodes.xyz
    for e in range(len(model.elements)):
        a, b = model.elements.nodes[e]
        if xyz[a, 0] <= x < xyz[b, 0] or (e == len(model.elements) - 1 and x == xyz[b, 0]):
            return e, (x - xyz[a, 0]) / (xyz[b, 0] - xyz[a, 0])
    raise AssertionError(x)


def _mesh(draw, L, n):
    """Nodes of a random mesh of n elements, none shorter than L/200: with elements of very
    different lengths K's condition number grows as the cube of their ratio, and round-off,
    not the recovery, sets the error (a 0.06 m element beside 15 m ones: 4e-9)."""
    grid = draw(st.lists(st.integers(1, 199), min_size=n - 1, max_size=n - 1, unique=True))
    return [0.0] + [g * L / 200 for g in sorted(grid)] + [L]


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data(), n=st.integers(1, 12), dim=st.sampled_from([2, 3]))
def test_midspan_moment_is_PL_over_4_on_any_mesh(tmp_path, data, n, dim):
    L = 30.0
    xs = _mesh(data.draw, L, n)
    model = _ss_beam(tmp_path, xs, dim)
    lane = build_lanes(model)[0]
    fs = ForceSet(model)
    e, xi = _locate(model, L / 2)
    fs.add_section("mid", e, xi, ["My", "Vz"], "midspan")
    a = data.draw(st.floats(0.01 * L, 0.99 * L))            # load anywhere, station at midspan
    il = fs.influence(lane, [a, L / 2])
    m_ref = a * (L - L / 2) / L if a <= L / 2 else (L - a) * (L / 2) / L
    assert il[0, 0] == pytest.approx(m_ref, rel=1e-9, abs=1e-9 * L)
    assert il[1, 0] == pytest.approx(L / 4, rel=1e-9)         # PL/4 with P = 1 N
    v_ref = -a / L if a < L / 2 else 1.0 - a / L              # a load at the station: beyond it
    assert il[0, 1] == pytest.approx(v_ref, rel=1e-9, abs=1e-9)      # of the 1 N load


def test_dead_load_of_a_simply_supported_beam(tmp_path):
    for mass in ("consistent", "lumped"):
        model = _ss_beam(tmp_path, list(np.linspace(0.0, 30.0, 11)), 2, mass)
        fs = ForceSet(model)
        e, xi = _locate(model, 15.0)
        fs.add_section("mid", e, xi, ["My"], "mid")
        fs.add_reaction("left", 0, ["Fz"], [False, False, True, False, False, False], np.zeros(6), "left")
        fs.finish()
        w = 5000.0 * model.gravity
        # a lumped mass puts the weight on the nodes; with equal spacing the nodal moments of
        # those loads equal the distributed load's
        assert fs.dead[0] == pytest.approx(w * 30.0**2 / 8, rel=1e-9)
        assert fs.dead[1] == pytest.approx(w * 30.0 / 2, rel=1e-9)


# -- random 3D chains against a split model ------------------------------------------------------

def _chain_model(tmp_path, tag, pts, orients, props, load_node=None):
    nodes = [[f"n{i}", *map(float, p)] for i, p in enumerate(pts)]
    elements = [{"id": f"e{i}", "nodes": [f"n{i}", f"n{i + 1}"], "section": "s", "deck": True,
                 "orientation": list(map(float, orients[i]))} for i in range(len(pts) - 1)]
    data = {"name": tag, "materials": {"m": {"E": props["E"], "G": props["G"], "density": 7850.0}},
            "sections": {"s": {"material": "m", "A": props["A"], "Iy": props["Iy"], "Iz": props["Iz"],
                               "J": props["J"], "mass_per_length": 1000.0}},
            "nodes": nodes, "elements": elements,
            "supports": [{"node": "n0", "fix": "all"}, {"node": f"n{len(pts) - 1}", "fix": ["uy", "uz", "rx"]}],
            "lanes": [{"name": "l", "nodes": [f"n{i}" for i in range(len(pts))]}]}
    return load_bridge(_write(tmp_path, tag, data))


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_section_forces_of_random_3d_chains_equal_a_split_model(tmp_path, data):
    draw = data.draw
    ne = draw(st.integers(1, 3))
    # a load with a lateral arm needs level members: the lane interpolates the section rotation
    # linearly, which is the element's own field only for the rotation about a level axis
    # (docs/lanes.md); on an inclined member the load is centred
    level = draw(st.booleans())
    pts = [np.zeros(3)]
    for _ in range(ne):
        pts.append(pts[-1] + np.array([draw(st.floats(2.0, 8.0)), draw(st.floats(-1.5, 1.5)),
                                       0.0 if level else draw(st.floats(-1.0, 1.0))]))
    orients = []
    for i in range(ne):
        ax = (pts[i + 1] - pts[i]) / np.linalg.norm(pts[i + 1] - pts[i])
        v = np.array([draw(st.floats(-1, 1)), draw(st.floats(-1, 1)), draw(st.floats(-1, 1))])
        v = v - (v @ ax) * ax
        if np.linalg.norm(v) < 0.2:
            v = np.cross(ax, [0.0, 0.0, 1.0])
        orients.append(v / np.linalg.norm(v))
    props = {"E": draw(st.floats(1e10, 2e11)), "G": draw(st.floats(5e9, 8e10)), "A": draw(st.floats(0.1, 2.0)),
             "Iy": draw(st.floats(0.05, 3.0)), "Iz": draw(st.floats(0.05, 3.0)), "J": draw(st.floats(0.05, 3.0))}
    jl = draw(st.integers(0, ne - 1))          # load element and position
    xl = draw(st.floats(0.05, 0.95))
    js = draw(st.integers(0, ne - 1))          # station element and position
    xsn = draw(st.floats(0.05, 0.95))
    if js == jl and abs(xsn - xl) < 0.05:
        xsn = xl + 0.05 if xl < 0.5 else xl - 0.05
    arm = draw(st.floats(-1.0, 1.0)) if level else 0.0

    model = _chain_model(tmp_path, "a", pts, orients, props)
    lane = build_lanes(model)[0]
    fs = ForceSet(model)
    fs.add_section("q", js, xsn, list(SECTION_COMPONENTS), "station")
    lengths = [np.linalg.norm(pts[i + 1] - pts[i]) for i in range(ne)]
    s_load = sum(lengths[:jl]) + xl * lengths[jl]
    got = fs.influence(lane, [s_load], offset=arm)[0]

    # the split model: the element(s) split at the load and at the station
    new_pts, new_or, load_at, station_at = [pts[0]], [], None, None
    for i in range(ne):
        cuts = sorted(({xl: "load"} if i == jl else {}) | ({xsn: "station"} if i == js else {}))
        marks = ({xl: "load"} if i == jl else {}) | ({xsn: "station"} if i == js else {})
        for c in cuts:
            new_pts.append(pts[i] + c * (pts[i + 1] - pts[i]))
            new_or.append(orients[i])
            if marks[c] == "load":
                load_at = len(new_pts) - 1
            else:
                station_at = len(new_pts) - 1
        new_pts.append(pts[i + 1])
        new_or.append(orients[i])
    split = _chain_model(tmp_path, "b", new_pts, new_or, props)
    t = pts[jl + 1] - pts[jl]
    th = np.array([t[0], t[1], 0.0]) / np.hypot(t[0], t[1])        # horizontal travel direction
    f = np.zeros(6 * split.n_nodes)
    f[6 * load_at + 2] = -1.0
    f[6 * load_at + 3:6 * load_at + 6] = -arm * th                 # (arm·left) × (−Z) = −arm·t_h
    u = split.to_full(split.static(split.to_free(f)))
    # the element that ends at the station node: its end force at node 2 is the force that the
    # part beyond the station exerts on the part before it
    e = station_at - 1
    a_, b_ = split.nodes.xyz[e], split.nodes.xyz[e + 1]
    kg, _, _, lam = el.beam_matrices(a_[None], b_[None], np.array([new_or[e]]), np.array([props["E"]]),
                                     np.array([props["G"]]), np.array([props["A"]]), np.array([props["Iy"]]),
                                     np.array([props["Iz"]]), np.array([props["J"]]), np.zeros(1), np.zeros(1),
                                     np.array([1000.0]), np.zeros(1), np.array([False]), np.array([False]))
    ue = np.concatenate([u[6 * e:6 * e + 6], u[6 * (e + 1):6 * (e + 1) + 6]])
    p2 = (kg[0] @ ue)[6:]
    local = np.concatenate([lam[0] @ p2[:3], lam[0] @ p2[3:]])
    want = np.array([SIGNS[c][1] * local[SIGNS[c][0]] for c in SECTION_COMPONENTS])
    scale = np.abs(want).max() + 1e-300
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9 * scale)


def test_cable_dead_force_is_its_tension_when_nothing_else_loads_it(tmp_path):
    data = {"name": "bar", "gravity": 9.81,
            "materials": {"s": {"E": 2.0e11, "density": 1e-6}},
            "sections": {"c": {"material": "s", "A": 0.01, "mass_per_length": 1e-9}},
            "nodes": [[1, 0.0, 0.0, 0.0], [2, 10.0, 0.0, 0.0], [3, 20.0, 0.0, 0.0]],
            "elements": [{"id": "c", "type": "truss", "nodes": [1, 2], "section": "c", "tension": 1.0e5},
                         {"id": "d", "type": "truss", "nodes": [2, 3], "section": "c", "tension": 1.0e5}],
            "supports": [{"node": 1, "fix": "all"}, {"node": 3, "fix": "all"}, {"node": 2, "fix": ["uy", "uz"]}]}
    model = load_bridge(_write(tmp_path, "bar", data))
    fs = ForceSet(model)
    fs.add_axial("c", 0, "cable")
    fs.add_axial("d", 1, "cable")
    fs.finish()
    # two equal bars in line pull node 2 equally both ways: it stays, both keep T0
    np.testing.assert_allclose(fs.dead, [1.0e5, 1.0e5], rtol=1e-12)
    # an unequal pair: node 2 moves until the two forces are equal (T1 + T2)/2 with EA equal
    data["elements"][1]["tension"] = 3.0e5
    model = load_bridge(_write(tmp_path, "bar2", data))
    fs = ForceSet(model)
    fs.add_axial("c", 0, "cable")
    fs.add_axial("d", 1, "cable")
    fs.finish()
    np.testing.assert_allclose(fs.dead, [2.0e5, 2.0e5], rtol=1e-9)


def _ss_flexibility(L, x, a, EI, GAs):
    """Deflection at x of a simply supported beam under a unit load at a: bending (EI) plus
    shear (G·A_s) flexibility, by the force method."""
    lo, hi = min(x, a), max(x, a)
    b = L - hi
    bend = b * lo * (L**2 - b**2 - lo**2) / (6 * L * EI)
    return bend + lo * (L - hi) / (L * GAs)


def test_a_two_span_timoshenko_beam_is_exact_for_loads_inside_elements(tmp_path):
    L1, L2 = 20.0, 28.0
    E, G, I, As = 3.5e10, 3.5e10 / 2.4, 1.6, 2.67
    xs = list(np.linspace(0.0, L1, 5)) + list(np.linspace(L1, L1 + L2, 6)[1:])
    data = {"name": "t2", "dimension": 2,
            "materials": {"c": {"E": E, "G": G, "density": 2500.0}},
            "sections": {"g": {"material": "c", "A": 3.0, "I": I, "Az": As, "theory": "timoshenko",
                               "mass_per_length": 7500.0}},
            "nodes": [[i, float(x), 0.0, 0.0] for i, x in enumerate(xs)],
            "elements": [{"id": "g", "chain": [0, len(xs) - 1], "section": "g", "deck": True}],
            "supports": [{"node": 0, "fix": ["ux", "uz"]}, {"node": 4, "fix": ["uz"]},
                         {"node": len(xs) - 1, "fix": ["uz"]}],
            "lanes": [{"name": "l", "chain": [0, len(xs) - 1]}]}
    model = load_bridge(_write(tmp_path, "t2", data))
    lane = build_lanes(model)[0]
    fs = ForceSet(model)
    fs.add_reaction("mid", 4, ["Fz"], [False, False, True, False, False, False], np.zeros(6), "mid")
    a = np.array([3.3, 7.1, 12.9, 18.2, 24.7, 33.3, 41.0, 46.5])       # inside elements
    got = fs.influence(lane, a)[:, 0]
    L = L1 + L2
    want = np.array([_ss_flexibility(L, L1, ai, E * I, G * As) for ai in a]) / \
        _ss_flexibility(L, L1, L1, E * I, G * As)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9 * np.abs(want).max())


def test_deflections_have_no_damping_part_and_forces_have_rayleighs(tmp_path):
    """The velocity block of R: β·R_u + α·R_a for a force (its damping force), none for a
    displacement."""
    model = _ss_beam(tmp_path, list(np.linspace(0.0, 30.0, 7)), 2)
    model.rayleigh(0.3, 2e-3)
    fs = ForceSet(model)
    e, xi = _locate(model, 12.0)
    fs.add_deflection("d", e, xi, ["uz"], "d")
    fs.add_section("m", e, xi, ["My"], "m")
    fs.finish()
    nb = model.ndof
    R = fs.R.toarray()
    assert np.all(R[0, nb:2 * nb] == 0.0) and np.any(R[0, :nb] != 0.0)
    np.testing.assert_allclose(R[1, nb:2 * nb], 2e-3 * R[1, :nb] + 0.3 * R[1, 2 * nb:], rtol=1e-12, atol=0)
