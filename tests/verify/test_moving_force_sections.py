"""Section forces under a moving constant force (vbgen.verify.moving_force_sections).

The two verification cases (midspan My and support Vz of the Yang & Yau beam against the
mode-acceleration modal reference, undamped and Rayleigh-damped), and the reference itself: its
truncation (doubling the number of terms), its closed-form modes against the deflection series'
modal coordinates and a numerical integration, its static limit, Vz = dMy/dx, and its agreement
with the plain (slowly converging) modal series.
"""

import math

import numpy as np
import pytest
import scipy.integrate

from vbgen.verify import moving_force_sections as S
from vbgen.verify import references as R
from vbgen.verify.cases import table

BEAM = S.yang_yau_beam()
L, MU, EI = BEAM.length, BEAM.mass_per_length, BEAM.EI
P = R.YANG_YAU_1997["Mv"] * 9.81
V = R.YANG_YAU_1997["speed"]
DAMPING = {"undamped": (0.0, 0.0), "rayleigh": S._rayleigh(BEAM, 0.02)}


@pytest.mark.parametrize("case", list(S.CASES))
def test_case(case):
    rows = S.CASES[case]()
    print(table(rows))
    assert len(rows) == 8 and all(r.ok for r in rows), table([r for r in rows if not r.ok])


@pytest.mark.parametrize("damping", list(DAMPING))
def test_truncation_doubling_terms(damping):
    """N_TERMS and twice as many: peaks within 1e-4 relative, histories within 1e-4 of peak."""
    a0, a1 = DAMPING[damping]
    t = np.arange(0.0, L / V + 1.0 / float(BEAM.frequency_hz(1)), 2.5e-4)
    M1, V1 = S.section_force_reference(BEAM, P, V, [0.5 * L, 0.0], t, S.N_TERMS, a0, a1)
    M2, V2 = S.section_force_reference(BEAM, P, V, [0.5 * L, 0.0], t, 2 * S.N_TERMS, a0, a1)
    M1, M2, V1, V2 = M1[0], M2[0], V1[1], V2[1]
    for a, b in ((M1.max(), M2.max()), (V1.max(), V2.max()), (V1.min(), V2.min())):
        assert abs(a - b) < 1e-4 * abs(b)
    assert np.abs(M1 - M2).max() < 1e-4 * M2.max()
    assert np.abs(V1 - V2).max() < 1e-4 * V2.max()


@pytest.mark.parametrize("damping", list(DAMPING))
def test_modes_match_deflection_series(damping):
    """The closed-form modes equal those of the deflection reference (written separately)."""
    a0, a1 = DAMPING[damping]
    t = np.linspace(0.0, 1.2 * L / V, 1501)
    n = 60
    q_ref = R._modal_coordinates(BEAM, P, V, t, n, lambda w: R.rayleigh_modal_damping(a0, a1, w))
    k = np.arange(1, n + 1) * math.pi / L
    q = S.modal_response(BEAM.omega(np.arange(1, n + 1)), -2.0 * P / (MU * L), k * V, t, a0, a1,
                         t_off=L / V)
    for x, y in zip(q, q_ref):
        assert np.abs(x - y).max() < 1e-10 * np.abs(y).max()


@pytest.mark.parametrize("xi", [0.05, 1.0, 3.0])
def test_modal_response_against_numerical_integration(xi):
    """Under-, critically and over-damped SDOF under F0 sin(Ωt) switched off at t_off."""
    w, F0, Om, t_off = 20.0, 3.0, 7.0, 1.3
    a0, a1 = 0.5 * 2.0 * xi * w, 0.5 * 2.0 * xi / w          # half of c from each part
    c = a0 + a1 * w * w
    t = np.linspace(0.0, 2.5, 801)
    q, qd, qdd = S.modal_response(w, F0, Om, t, a0, a1, t_off=t_off)

    def rhs(tt, y):
        f = F0 * math.sin(Om * tt) if tt <= t_off else 0.0
        return [y[1], f - c * y[1] - w * w * y[0]]

    y = np.zeros(2)
    got = []
    for lo, hi, sel in ((0.0, t_off, t <= t_off), (t_off, t[-1], t > t_off)):
        te = np.union1d(t[sel], [hi])
        sol = scipy.integrate.solve_ivp(rhs, (lo, hi), y, method="DOP853", rtol=1e-12,
                                        atol=1e-14, t_eval=te)
        got.append(sol.y[:, np.searchsorted(te, t[sel])])
        y = sol.y[:, -1]
    num = np.concatenate(got, axis=1)
    assert np.abs(q - num[0]).max() < 1e-8 * np.abs(num[0]).max()
    assert np.abs(qd - num[1]).max() < 1e-8 * np.abs(num[1]).max()
    f = np.where(t <= t_off, F0 * np.sin(Om * t), 0.0)
    assert np.abs(qdd - (f - c * num[1] - w * w * num[0])).max() < 1e-7 * np.abs(f).max()


def test_static_limit_of_a_slow_crossing():
    """At 0.25 m/s the dynamic correction nearly vanishes: PL/4 at midspan, P(L − a)/L at
    x = 0 (the free vibration left by the entry scales with the speed ratio, ~3e-4 P here)."""
    v = 0.25
    t = np.linspace(0.0, L / v, 2001)
    M, Vz = S.section_force_reference(BEAM, P, v, [0.5 * L, 0.0], t, 100)
    assert abs(M[0].max() - P * L / 4) < 1e-4 * P * L / 4
    assert np.abs(Vz[1] - P * (L - v * t) / L).max() < 1e-3 * P


@pytest.mark.parametrize("damping", list(DAMPING))
def test_shear_is_the_derivative_of_the_moment(damping):
    """Vz = dMy/dx away from the load (central difference, h = 1 mm)."""
    a0, a1 = DAMPING[damping]
    x, h = 6.0, 1e-3
    t = np.linspace(0.0, 1.1 * L / V, 400)
    t = t[np.abs(V * t - x) > 0.05]
    M, Vz = S.section_force_reference(BEAM, P, V, [x - h, x, x + h], t, 200, a0, a1)
    assert np.abs((M[2] - M[0]) / (2 * h) - Vz[1]).max() < 1e-6 * P


@pytest.mark.parametrize("damping", list(DAMPING))
def test_mode_acceleration_equals_plain_series(damping):
    """The plain series −EI Σ k² (q + a1 q̇) sin(kx) with 20000 terms agrees with the
    mode-acceleration form (its own truncation ~2e-7 of PL/4 there; 500 terms: 2e-4)."""
    a0, a1 = DAMPING[damping]
    t = np.array([0.12, 0.31, 0.4485, 0.62, 0.95])
    M, _ = S.section_force_reference(BEAM, P, V, [0.5 * L], t, S.N_TERMS, a0, a1)
    n = np.arange(1, 20001, dtype=float)
    k = n * math.pi / L
    q, qd, _ = S.modal_response(BEAM.omega(n), -2.0 * P / (MU * L), k * V, t, a0, a1,
                                t_off=L / V)
    plain = -EI * (np.sin(k * 0.5 * L) * k**2) @ (q + a1 * qd)
    assert np.abs(plain - M[0]).max() < 1e-6 * P * L / 4
