"""The force-output verification cases (vbgen.verify.static_forces) as tests.

Each case compares vbgen's section forces, reactions and member forces with a reference written
from statics alone: influence lines of a simply supported and a two-span beam, the sum of the
reactions of a static run, the vertical equilibrium of a Newmark run, the forces of a two-bar
truss and of a two-stay fan. The references themselves are checked here against textbook
values, and the two-span closed form against vbgen for random spans, meshes, stations and load
positions.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from vbgen.verify import static_forces as S
from vbgen.verify.cases import table


@pytest.mark.parametrize("case", list(S.CASES))
def test_force_verification_case(case):
    rows = S.CASES[case]()
    print(table(rows))
    assert rows and all(r.ok for r in rows), table([r for r in rows if not r.ok])


# -- the references against textbook values --------------------------------------------------

def test_simply_supported_reference_is_the_textbook_one():
    L = 12.0
    my, vz, ra, rb = S.ss_influence(L, 6.0, np.array([6.0, 3.0]))
    assert my[0] == pytest.approx(L / 4) and my[1] == pytest.approx(3.0 * 6.0 / L)
    # a load exactly at the station counts as beyond it: the shear is the one before the load
    assert vz[0] == pytest.approx(0.5) and vz[1] == pytest.approx(-0.25)
    assert ra + rb == pytest.approx(np.ones(2))
    T, m_left, m_right = S.ss_torque_influence(L, 3.0, np.array([6.0]), y=2.0)
    # torque −2 N·m at midspan, shared equally; the part before the station carries +1 N·m
    assert m_left[0] == pytest.approx(1.0) and m_right[0] == pytest.approx(1.0)
    assert T[0] == pytest.approx(-1.0)


def test_two_span_reference_gives_the_textbook_values():
    L = 10.0
    # equal spans, load at midspan of the first: R_B = 11/16, M_B = −3PL/32, R_A = 13/32
    my, vz, ra, rb, rc = S.two_span_influence(L, L, L, False, np.array([L / 2]))
    assert rb[0] == pytest.approx(11 / 16) and ra[0] == pytest.approx(13 / 32)
    assert rc[0] == pytest.approx(-3 / 32) and my[0] == pytest.approx(-3 * L / 32)
    # the shear jumps by R_B across the middle support
    _, v_right, *_ = S.two_span_influence(L, L, L, True, np.array([L / 2]))
    assert v_right[0] - vz[0] == pytest.approx(rb[0])
    # uniform load on equal spans: R_B = 5qL/4, M_B = −qL²/8
    my, vz, ra, rb, rc = S.two_span_dead(L, L, 3.0, L, False)
    assert rb == pytest.approx(5 * 3.0 * L / 4) and my == pytest.approx(-3.0 * L**2 / 8)
    # a middle support that is nearly rigid, or very soft
    rb_stiff = S.two_span_influence(L, L, 0.0, False, np.array([L / 2]), EI=1.0, k_mid=1e12)[3]
    rb_soft = S.two_span_influence(L, L, 0.0, False, np.array([L / 2]), EI=1.0, k_mid=1e-12)[3]
    assert rb_stiff[0] == pytest.approx(11 / 16, rel=1e-9) and abs(rb_soft[0]) < 1e-9


def test_truss_fan_and_ernst_references():
    # symmetric two-bar truss: N = P / (2 sin α)
    n1, n2 = S.two_bar_truss(10.0, (0.0, 3.0), (8.0, 3.0), (4.0, 0.0))
    assert n1 == pytest.approx(10.0 / (2 * 0.6)) and n2 == pytest.approx(n1)
    # one slack-free stay at the deck end: statics alone, N·e_z·x = a
    dN, hx, hz, fx, fz = S.rigid_deck_fan([8.0], 6.0, [1e9], [0.0], np.array([4.0]))
    assert dN[0, 0] * 0.6 * 8.0 == pytest.approx(4.0)
    assert hz[0] == pytest.approx(1.0 - dN[0, 0] * 0.6) and hx[0] == pytest.approx(dN[0, 0] * 0.8)
    assert fz[0, 0] == pytest.approx(dN[0, 0] * 0.6) and fx[0, 0] == pytest.approx(-dN[0, 0] * 0.8)
    assert S.ernst_modulus(2e11, 8e4, 100.0, 1e12) == pytest.approx(2e11)


# -- the two-span closed form against vbgen, at random ----------------------------------------

@st.composite
def _two_spans(draw):
    L1 = draw(st.floats(5.0, 60.0))
    L2 = draw(st.floats(5.0, 60.0))
    n1 = draw(st.integers(1, 6))
    n2 = draw(st.integers(1, 6))
    stations = draw(st.lists(st.tuples(st.integers(0, n1 + n2 - 1), st.floats(0.0, 1.0)),
                             min_size=1, max_size=4))
    # drawn positions plus three fixed ones, so that a line is left after dropping the loads
    # that stand on a station
    fractions = draw(st.lists(st.floats(0.0, 1.0), min_size=1, max_size=20)) + [0.137, 0.61, 0.93]
    loads = np.array(fractions) * (L1 + L2)
    k_mid = draw(st.one_of(st.none(), st.floats(1e6, 1e10)))
    return L1, L2, n1, n2, stations, loads, k_mid


@settings(max_examples=25, deadline=None)
@given(_two_spans())
def test_two_span_influence_lines_match_the_closed_form(case):
    L1, L2, n1, n2, stations, loads, k_mid = case
    rows = S.two_span_checks(L1, L2, n1, n2, stations, loads, k_mid=k_mid)
    assert rows and all(r.ok for r in rows), table([r for r in rows if not r.ok])


# -- the dynamic check tells an integrator that is not in equilibrium at step ends -------------

def test_wilson_theta_is_not_in_equilibrium_at_step_ends():
    """Wilson-θ satisfies the equation of motion at t + θΔt, not at t + Δt (docs/integrators.md):
    the residual the Newmark case holds to 1e-12 is of the order of 1 % here."""
    from vbgen.paths import find_shipped
    module, W, x = S._truck()
    bridge = find_shipped(S.BEAM_3D)
    sc = {"bridge": str(bridge), "static_run": False,
          "vehicles": [{"name": "truck", "module": module, "lane": "lane1", "start": 44.0,
                        "speed": 20.0}],
          "roughness": {"psd": "iso8608", "class": "C", "length": 256, "points": 4096, "seed": 3},
          "integrator": {"method": "wilson", "theta": 1.4, "dt": 0.002}, "end": {"time": 1.2},
          "outputs": {"reactions": [{"name": "A", "node": 0}, {"name": "B", "node": 20}]}}
    hist, _ = S._equilibrium_history(sc, bridge.parent, [(44.0, 20.0, x)])
    _, R, F, inertia, damping = hist.T
    assert np.abs(R - F - inertia - damping).max() / W > 1e-4
