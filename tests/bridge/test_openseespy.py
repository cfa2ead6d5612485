"""vbgen.bridge.from_openseespy against OpenSees itself: a model built in OpenSeesPy, imported
from the live domain and from its JSON print, must give OpenSees's own natural frequencies
(``ops.eigen``) and static deflection (one Linear step) to a relative 1e-6. Unsupported
content is refused, naming the element tag and type."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from vbgen.bridge import from_openseespy, load_bridge
from vbgen.bridge.openseespy import import_openseespy
from vbgen.errors import InputError

try:
    ops = import_openseespy()
except (ImportError, OSError) as exc:      # no wheel for this platform, or its libraries missing
    pytest.skip(f"openseespy cannot be imported: {exc}", allow_module_level=True)

RTOL = 1e-6
DIRS3 = ("ux", "uy", "uz", "rx", "ry", "rz")


# -- OpenSees side ------------------------------------------------------------------------------

def _bridge_3d():
    """A 3-span continuous girder (20 + 30 + 20 m, 14 elements, Iy ≠ Iz, alternately lumped and
    consistent mass) on bearings (zeroLength) at the abutments and on two piers; one pier is
    inclined with a skew vecxz, the other carries a pier cap tied by an equalDOF of all DOFs.
    Values have at most 6 significant digits, so the JSON print holds them exactly."""
    ops.wipe()
    ops.model("basic", "-ndm", 3, "-ndf", 6)
    xs = [0, 5, 10, 15, 20, 25, 30, 35, 40, 45, 50, 55, 60, 65, 70]
    for i, x in enumerate(xs):
        ops.node(i + 1, float(x), 0.0, 8.0)
    ops.geomTransf("Linear", 1, 0.0, 0.0, 1.0)
    for i in range(len(xs) - 1):
        extra = ["-cMass"] if i % 2 else []
        ops.element("elasticBeamColumn", i + 1, i + 1, i + 2, 0.85, 3.45e10, 1.44e10, 0.62, 0.41, 6.3, 1,
                    "-mass", 2650.0, *extra)
    # abutment bearings: ground node 101/115 fixed, springs in ux uy uz rx
    ops.uniaxialMaterial("Elastic", 1, 2.0e8)
    ops.uniaxialMaterial("Elastic", 2, 5.0e9)
    ops.uniaxialMaterial("Elastic", 3, 1.0e10)
    for g, d in ((101, 1), (115, 15)):
        ops.node(g, *ops.nodeCoord(d))
        ops.fix(g, 1, 1, 1, 1, 1, 1)
        ops.element("zeroLength", g, g, d, "-mat", 1, 2, 2, 3, "-dir", 1, 2, 3, 4)
    # pier 1 (under node 5): inclined, skew vecxz, its top carries a rotary mass
    ops.node(205, 18.5, 1.2, 0.0)
    ops.node(206, 20.0, 0.0, 7.0)
    ops.fix(205, 1, 1, 1, 1, 1, 1)
    ops.geomTransf("Linear", 2, 1.0, 0.4, 0.2)
    ops.element("elasticBeamColumn", 205, 205, 206, 2.4, 3.2e10, 1.33e10, 0.9, 0.35, 1.1, 2, "-mass", 6000.0)
    ops.element("zeroLength", 206, 206, 5, "-mat", 3, 3, 2, 3, 3, 3, "-dir", 1, 2, 3, 4, 5, 6)
    ops.mass(206, 1.5e4, 1.5e4, 1.5e4, 2.0e4, 3.0e4, 1.2e4)
    # pier 2 (under node 11): vertical column, cap node 307 tied by equalDOF to 306
    ops.node(305, 50.0, 0.0, 0.0)
    ops.node(306, 50.0, 0.0, 7.0)
    ops.node(307, 50.0, 0.0, 7.0)
    ops.fix(305, 1, 1, 1, 1, 1, 1)
    ops.geomTransf("Linear", 3, 1.0, 0.0, 0.0)
    ops.element("elasticBeamColumn", 305, 305, 306, 2.4, 3.2e10, 1.33e10, 0.9, 0.5, 1.3, 3, "-mass", 6000.0, "-cMass")
    ops.equalDOF(306, 307, 1, 2, 3, 4, 5, 6)
    ops.element("zeroLength", 307, 307, 11, "-mat", 3, 3, 3, 3, "-dir", 1, 2, 3, 4)
    ops.mass(8, 4000.0, 4000.0, 4000.0, 9000.0, 0.0, 0.0)
    fix = {101: (1,) * 6, 115: (1,) * 6, 205: (1,) * 6, 305: (1,) * 6}
    return fix, [2, 4, 6, 8, 10, 12, 14, 305], [(306, 307)]


def _opensees_results(n_modes: int, loads: list[tuple[int, list[float]]]):
    """OpenSees's frequencies (Hz; none for ``n_modes`` 0) and static displacements {node: ndf
    values} under ``loads``."""
    ops.constraints("Transformation")
    ops.numberer("RCM")
    ops.system("UmfPack")
    ops.integrator("LoadControl", 1.0)
    ops.algorithm("Linear")
    ops.analysis("Static")
    freqs = np.sqrt(np.array(ops.eigen(n_modes))) / (2 * np.pi) if n_modes else np.zeros(0)
    ops.timeSeries("Linear", 1)
    ops.pattern("Plain", 1, 1)
    for node, values in loads:
        ops.load(node, *values)
    assert ops.analyze(1) == 0
    return freqs, {n: np.array(ops.nodeDisp(n)) for n in ops.getNodeTags()}


def _vbgen_displacements(model, loads, ndm: int):
    """vbgen's K⁻¹ f in OpenSees's DOF order ({node: values}); 2D: (ux, uy, rz) = (ux, uz, −ry)."""
    if ndm == 3:
        triples = [(n, d, v) for n, vals in loads for d, v in zip(DIRS3, vals)]
    else:
        triples = [(n, d, s * v) for n, vals in loads for d, s, v in zip(("ux", "uz", "ry"), (1, 1, -1), vals)]
    u = model.to_full(model.static(model.nodal_load(triples)))
    out = {}
    for n in model.nodes.ids:
        r = model.node_index(n)
        un = u[6 * r:6 * r + 6]
        out[n] = un.copy() if ndm == 3 else np.array([un[0], un[2], -un[4]])
    return out


def _assert_same(model, freqs, disp, loads, ndm, n_modes):
    f_vb = model.modal(n_modes).frequencies
    np.testing.assert_allclose(f_vb, freqs, rtol=RTOL, atol=0)
    u_vb = _vbgen_displacements(model, loads, ndm)
    assert set(u_vb) == set(disp)
    U_os = np.concatenate([disp[n] for n in sorted(disp)])
    U_vb = np.concatenate([u_vb[n] for n in sorted(disp)])
    # relative to the largest deflection: rotations and translations of one model share it
    assert np.abs(U_vb - U_os).max() <= RTOL * np.abs(U_os).max()


LOADS_3D = [(8, [1.0e4, 3.0e4, -4.0e5, 2.0e5, 0.0, 0.0]), (4, [0.0, 0.0, -1.5e5, 0.0, 0.0, 0.0])]


@pytest.fixture(scope="module")
def bridge3d():
    fix, cmass, links = _bridge_3d()
    model_live = from_openseespy()
    freqs, disp = _opensees_results(6, LOADS_3D)
    return model_live, freqs, disp, fix, cmass, links


def test_live_3d_bridge_matches_opensees(bridge3d):
    model, freqs, disp, *_ = bridge3d
    assert model.dimension == 3 and model.n_nodes == 22
    _assert_same(model, freqs, disp, LOADS_3D, 3, 6)


def test_json_print_3d_bridge_matches_opensees(bridge3d, tmp_path):
    _, freqs, disp, fix, cmass, links = bridge3d
    _bridge_3d()
    ops.printModel("-JSON", "-file", str(tmp_path / "bridge.json"))
    model = from_openseespy(tmp_path / "bridge.json", fix=fix, cmass=cmass, links=links)
    _assert_same(model, freqs, disp, LOADS_3D, 3, 6)


def test_yaml_export_reads_back_to_the_same_model(bridge3d, tmp_path):
    """The written bridge YAML, read by load_bridge, is OpenSees's model again (second reader)."""
    _, freqs, disp, *_ = bridge3d
    _bridge_3d()
    from_openseespy(yaml_path=tmp_path / "bridge.yaml")
    model = load_bridge(tmp_path / "bridge.yaml")
    _assert_same(model, freqs, disp, LOADS_3D, 3, 6)


def test_live_2d_frame_matches_opensees():
    """A plane 2-span girder on an inclined column; OpenSees y is vbgen Z, rz is −ry."""
    ops.wipe()
    ops.model("basic", "-ndm", 2, "-ndf", 3)
    for i in range(9):
        ops.node(i + 1, 4.0 * i, 6.0 + 0.05 * i)
    ops.node(20, 14.0, 0.0)
    ops.fix(1, 1, 1, 0)
    ops.fix(9, 0, 1, 0)
    ops.fix(20, 1, 1, 1)
    ops.geomTransf("Linear", 1)
    for i in range(8):
        ops.element("elasticBeamColumn", i + 1, i + 1, i + 2, 0.7123, 3.1e10, 0.412345678, 1,
                    "-mass", 1800.123456, *(["-cMass"] if i % 2 else []))
    ops.element("elasticBeamColumn", 20, 20, 5, 1.5, 3.0e10, 0.3, 1, "-mass", 3750.0, "-cMass")
    ops.uniaxialMaterial("Elastic", 1, 8.0e8)
    ops.node(30, *ops.nodeCoord(3))
    ops.fix(30, 1, 1, 1)
    ops.element("zeroLength", 30, 30, 3, "-mat", 1, "-dir", 2)
    ops.mass(7, 500.0, 500.0, 80.0)
    loads = [(4, [2.0e4, -3.0e5, 5.0e4]), (7, [0.0, -1.0e5, 0.0])]
    model = from_openseespy()
    freqs, disp = _opensees_results(5, loads)
    assert model.dimension == 2
    _assert_same(model, freqs, disp, loads, 2, 5)


def test_short_beam_far_from_the_origin_keeps_opensees_axes():
    """The print rounds coordinates and vecxz to 6 digits: on a 2.7 m beam 12 m from the origin
    the local y axis they give is off by ≈1e-5, which once decided between it and OpenSees's
    own axis (a hypothesis frame found it: deflections 1e-5 apart). The live import takes
    OpenSees's axis, so the deflection agrees to round-off."""
    ops.wipe()
    ops.model("basic", "-ndm", 3, "-ndf", 6)
    ops.node(1, -10.52365358, -1.12437904, 7.46794908)
    ops.node(2, -10.69801391, 1.57419918, 7.30867248)
    ops.fix(1, 1, 1, 1, 1, 1, 1)
    ops.geomTransf("Linear", 1, 0.15206613, 0.79438441, -0.51211971)
    ops.element("elasticBeamColumn", 1, 1, 2, 0.99732668, 5.83697227e10, 1.50280778e10, 0.177927702,
                0.22, 0.449984404, 1)
    loads = [(2, [1.0e4, -2.0e4, -3.0e4, 1.0e3, 2.0e3, -1.0e3])]
    model = from_openseespy()
    _, disp = _opensees_results(0, loads)       # no mass: the static deflection alone
    u_vb = _vbgen_displacements(model, loads, 3)
    assert np.abs(u_vb[2] - disp[2]).max() <= 1e-12 * np.abs(disp[2]).max()


# -- refusals -----------------------------------------------------------------------------------

def _cantilever():
    ops.wipe()
    ops.model("basic", "-ndm", 3, "-ndf", 6)
    ops.node(1, 0.0, 0.0, 0.0)
    ops.node(2, 5.0, 0.0, 0.0)
    ops.node(3, 10.0, 0.0, 0.0)
    ops.fix(1, 1, 1, 1, 1, 1, 1)
    ops.geomTransf("Linear", 1, 0.0, 0.0, 1.0)
    ops.element("elasticBeamColumn", 1, 1, 2, 0.5, 2e11, 8e10, 0.1, 0.2, 0.3, 1, "-mass", 100.0)


def _add_truss():
    ops.uniaxialMaterial("Elastic", 1, 2e11)
    ops.element("Truss", 7, 2, 3, 0.01, 1)


def _add_force_beam():
    ops.section("Elastic", 1, 2e11, 0.5, 0.2, 0.3, 8e10, 0.1)
    ops.beamIntegration("Lobatto", 1, 1, 3)
    ops.element("forceBeamColumn", 7, 2, 3, 1, 1)


def _add_pdelta_beam():
    ops.geomTransf("PDelta", 2, 0.0, 0.0, 1.0)
    ops.element("elasticBeamColumn", 7, 2, 3, 0.5, 2e11, 8e10, 0.1, 0.2, 0.3, 2)


def _add_damped_spring():
    ops.node(4, 10.0, 0.0, 0.0)
    ops.fix(4, 1, 1, 1, 1, 1, 1)
    ops.uniaxialMaterial("Elastic", 1, 1e8, 1e5)
    ops.element("zeroLength", 7, 4, 3, "-mat", 1, "-dir", 3)


@pytest.mark.parametrize("add, words", [
    (_add_truss, ["element 7", "Truss", "vbgen does not read", "elasticBeamColumn"]),
    (_add_force_beam, ["element 7", "ForceBeamColumn3d", "vbgen does not read"]),
    (_add_pdelta_beam, ["element 7", "ElasticBeam3d", "PDeltaCrdTransf3d", "geomTransf Linear"]),
    (_add_damped_spring, ["element 7", "ZeroLength", "eta = 0"]),
], ids=["truss", "forceBeamColumn", "pdelta", "damped-zeroLength"])
def test_unsupported_element_is_refused_with_its_tag_and_type(add, words):
    _cantilever()
    add()
    with pytest.raises(InputError) as err:
        from_openseespy()
    text = str(err.value)
    for w in words:
        assert w in text, (w, text)


def test_unsupported_element_in_a_print_file_names_its_line(tmp_path):
    _cantilever()
    _add_truss()
    ops.printModel("-JSON", "-file", str(tmp_path / "m.json"))
    with pytest.raises(InputError) as err:
        from_openseespy(tmp_path / "m.json", fix={1: (1,) * 6})
    (p,) = err.value.problems
    lines = (tmp_path / "m.json").read_text().splitlines()
    assert '"name": 7, "type": "Truss"' in lines[p.line - 1]
    assert p.key == "element 7"


def test_unequal_translational_masses_are_refused():
    _cantilever()
    ops.mass(2, 100.0, 100.0, 0.0, 0.0, 0.0, 0.0)
    with pytest.raises(InputError, match="node 2 has the masses"):
        from_openseespy()


def test_print_file_without_fixities_is_refused(tmp_path):
    _cantilever()
    ops.printModel("-JSON", "-file", str(tmp_path / "m.json"))
    with pytest.raises(InputError, match="no fix commands"):
        from_openseespy(tmp_path / "m.json")


# -- random frames ------------------------------------------------------------------------------

_pos = st.floats(0.5, 2.0)


@st.composite
def frames(draw):
    """A chain of 3–6 nodes with random coordinates (segments 2–8 m), properties, vecxz, mass
    kind, nodal masses and extra fixities; node 1 is clamped, so the frame is stable."""
    n = draw(st.integers(3, 6))
    pts = [np.zeros(3)]
    for _ in range(n - 1):
        d = np.array(draw(st.tuples(*[st.floats(-1, 1)] * 3)))
        d = d / max(np.linalg.norm(d), 1e-3) if np.linalg.norm(d) > 0.2 else np.array([1.0, 0.0, 0.0])
        pts.append(pts[-1] + d * draw(st.floats(2.0, 8.0)))
    els = []
    for i in range(n - 1):
        x = pts[i + 1] - pts[i]
        v = np.array(draw(st.tuples(*[st.floats(-1, 1)] * 3)))
        if np.linalg.norm(np.cross(v, x)) < 0.3 * np.linalg.norm(x) * max(np.linalg.norm(v), 1e-9):
            v = np.cross(x, [0.3, 0.5, 0.8])        # any vector not along the element
        props = [draw(_pos) * s for s in (0.5, 3e10, 1.2e10, 0.1, 0.2, 0.3)]
        els.append((v, props, draw(_pos) * 2000.0, draw(st.booleans())))
    fixes = [draw(st.lists(st.sampled_from([0, 1]), min_size=6, max_size=6)) for _ in range(n - 1)]
    # a nodal mass is absent or real: a subnormal mass would count as a massed DOF in vbgen and
    # be nothing to ARPACK
    masses = [draw(st.one_of(st.just(0.0), st.floats(100.0, 5000.0))) for _ in range(n - 1)]
    return pts, els, fixes, masses


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(frames())
def test_random_frames_match_opensees(frame):
    pts, els, fixes, masses = frame
    ops.wipe()
    ops.model("basic", "-ndm", 3, "-ndf", 6)
    for i, p in enumerate(pts):
        ops.node(i + 1, *map(float, p))
    ops.fix(1, 1, 1, 1, 1, 1, 1)
    for i, f in enumerate(fixes):
        if any(f):
            ops.fix(i + 2, *f)
    for i, (v, (A, E, G, J, Iy, Iz), rho, cm) in enumerate(els):
        ops.geomTransf("Linear", i + 1, *map(float, v))
        ops.element("elasticBeamColumn", i + 1, i + 1, i + 2, A, E, G, J, Iy, Iz, i + 1, "-mass", rho,
                    *(["-cMass"] if cm else []))
    for i, m in enumerate(masses):
        if m > 0:
            ops.mass(i + 2, m, m, m, 0.1 * m, 0.2 * m, 0.3 * m)
    model = from_openseespy()
    # OpenSees's ARPACK builds a Krylov space of 2 * n_modes vectors; with a singular mass matrix
    # that space must fit inside the DOFs that carry mass, or the Arnoldi factorization breaks
    # down (info -9999). A straight chain with lumped (translational) mass only hits this.
    n_modes = min(3, (model.n_mass_modes() - 1) // 2)
    assume(n_modes >= 1)
    last = len(pts)
    loads = [(last, [1.0e4, -2.0e4, -3.0e4, 1.0e3, 2.0e3, -1.0e3])]
    freqs, disp = _opensees_results(n_modes, loads)
    _assert_same(model, freqs, disp, loads, 3, n_modes)
