"""The stability limit of a conditionally stable integrator comes from the highest frequency of
the model, not from the frequencies of interest.

References: the exact largest eigenvalue of K x = λ M x by dense LAPACK (scipy.linalg.eigh) on
small models — a Hermite beam assembled here from the textbook element (consistent and lumped
mass), random positive definite pencils and the example bridges — must lie below the bound;
a free-vibration run of the bridge alone with Newmark β = 0.1, γ = 0.5 stays bounded at the
step the bound allows and grows just beyond the exact critical step; the scenario reader
refuses the issue's case (Newmark β = 0.1, γ = 0.5, Δt = 0.01 s on a beam).
"""

import math
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse as sp

from vbgen.errors import InputError, SimulationError
from vbgen.solve.integrators import (conditionally_stable, integrate, stability_limit,
                                     unconditional_fix)
from vbgen.solve.spectrum import (DENSE_MAX, SAFETY_FACTOR, FrequencyList,
                                  highest_eigenvalue_bound)

ROOT = Path(__file__).resolve().parents[2]
SM = ROOT / "examples" / "sprung_mass_beam"


def hermite_beam(n_el, L=25.0, EI=8.5e10, mu=2303.0, lumped=False):
    """Simply supported Euler–Bernoulli beam (w, θ per node), free DOFs only: (K, M) CSR."""
    h = L / n_el
    ke = EI / h**3 * np.array([[12, 6 * h, -12, 6 * h], [6 * h, 4 * h * h, -6 * h, 2 * h * h],
                               [-12, -6 * h, 12, -6 * h], [6 * h, 2 * h * h, -6 * h, 4 * h * h]])
    if lumped:   # translations m·h/2, rotations the rotary inertia of half an element
        me = np.diag([mu * h / 2, mu * h**3 / 24, mu * h / 2, mu * h**3 / 24])
    else:
        me = mu * h / 420 * np.array([[156, 22 * h, 54, -13 * h],
                                      [22 * h, 4 * h * h, 13 * h, -3 * h * h],
                                      [54, 13 * h, 156, -22 * h],
                                      [-13 * h, -3 * h * h, -22 * h, 4 * h * h]])
    n = 2 * (n_el + 1)
    K, M = np.zeros((n, n)), np.zeros((n, n))
    for e in range(n_el):
        i = np.arange(2 * e, 2 * e + 4)
        K[np.ix_(i, i)] += ke
        M[np.ix_(i, i)] += me
    free = np.setdiff1d(np.arange(n), [0, 2 * n_el])
    return sp.csr_matrix(K[np.ix_(free, free)]), sp.csr_matrix(M[np.ix_(free, free)])


def exact_top(K, M):
    return sla.eigh(K.toarray(), M.toarray(), eigvals_only=True)[-1]


@pytest.mark.parametrize("n_el, lumped, how", [(40, False, "dense"), (150, False, "lanczos"),
                                              (300, False, "lanczos"), (150, True, "gershgorin")])
def test_bound_is_above_the_exact_highest_eigenvalue(n_el, lumped, how):
    K, M = hermite_beam(n_el, lumped=lumped)
    lam, found = highest_eigenvalue_bound(K, M)
    exact = exact_top(K, M)
    assert found == how
    assert exact <= lam
    # and not uselessly far above it: the safety factor only (Gershgorin is looser)
    assert lam <= (3.0 if lumped else 1.0 + 1e-6) * SAFETY_FACTOR * exact


def test_bound_with_extra_diagonal_and_random_pencils():
    rng = np.random.default_rng(3)
    for n in (30, DENSE_MAX + 50):
        A = sp.random(n, n, density=0.05, random_state=rng) + sp.identity(n)
        K = (A @ A.T).tocsr()                                   # SPD, sparse
        B = sp.random(n, n, density=0.03, random_state=rng)
        M = (B @ B.T + sp.diags(rng.uniform(0.5, 2.0, n))).tocsr()
        kappa = np.where(rng.random(n) < 0.1, rng.uniform(0, 50, n), 0.0)
        lam, _ = highest_eigenvalue_bound(K, M, kappa)
        exact = exact_top(K + sp.diags(kappa), M)
        assert exact <= lam <= SAFETY_FACTOR * exact * (1 + 1e-6)


def test_a_dof_without_mass_has_an_infinite_frequency():
    K, M = hermite_beam(10, lumped=True)
    M = M.tolil()
    M[1, 1] = 0.0                       # a rotation without rotary inertia
    assert highest_eigenvalue_bound(K, M.tocsr()) == (math.inf, "massless")


def test_example_bridges_bound_their_highest_frequency():
    from vbgen.study.scenario import shared_bridge
    for name in ("ss_beam_2d", "ss_beam_3d", "cable_stayed_small"):
        b = shared_bridge(ROOT / "examples" / name / "bridge.yaml")
        lam, how = highest_eigenvalue_bound(b.K, b.M)
        exact = exact_top(b.K, b.M)
        assert exact <= lam <= SAFETY_FACTOR * exact * (1 + 1e-6), (name, how, lam, exact)


def _free_vibration(K, M, dt, n_steps, **params):
    """Bridge alone from a random displacement (it excites every mode, the top one too): the
    largest |u| of the run over the largest initial one."""
    u0 = np.random.default_rng(0).standard_normal(K.shape[0]) * 1e-3
    try:
        h = integrate(M.tocsc(), None, K.tocsc(), None, u0, np.zeros_like(u0), dt, n_steps,
                      "newmark", **params)
    except SimulationError:             # grew past the largest float
        return math.inf
    return np.abs(h.u).max() / np.abs(u0).max()


def test_run_inside_the_bound_stays_bounded_and_beyond_the_exact_limit_grows():
    """Newmark β = 0.1, γ = 0.5 (Ω_crit = 2.582) on the beam: at the step the bound allows the
    free vibration stays of its initial size over 3000 steps; 3 % beyond the exact critical
    step it grows by orders of magnitude (so the highest frequency, not a lower one, is what matters)."""
    K, M = hermite_beam(40)
    om_crit = stability_limit("newmark", beta=0.1, gamma=0.5)
    assert om_crit == pytest.approx(1 / math.sqrt(0.25 - 0.1))
    dt_bound = om_crit / math.sqrt(highest_eigenvalue_bound(K, M)[0])
    assert _free_vibration(K, M, dt_bound, 3000, beta=0.1, gamma=0.5) < 10.0
    dt_exact = om_crit / math.sqrt(exact_top(K, M))
    assert dt_bound < dt_exact
    assert _free_vibration(K, M, 1.03 * dt_exact, 3000, beta=0.1, gamma=0.5) > 1e6


def test_which_methods_are_conditionally_stable():
    assert conditionally_stable("newmark", beta=0.1, gamma=0.5)
    assert conditionally_stable("wilson", theta=1.2)
    assert not conditionally_stable("wilson", theta=1.4)
    assert not conditionally_stable("newmark")
    assert not conditionally_stable("hht", alpha=-0.1)
    assert conditionally_stable("hht", alpha=-0.1, beta=0.1, gamma=0.6)
    assert "beta ≥ gamma/2" in unconditional_fix("newmark", beta=0.1, gamma=0.5)
    assert "theta ≥ 1.366" in unconditional_fix("wilson", theta=1.2)


def test_frequency_list_is_lazy_and_pickles_as_a_list():
    import pickle
    calls = []
    f = FrequencyList([4.2, 16.9], highest=lambda: calls.append(1) or 123.0)
    assert f == [4.2, 16.9] and not calls
    assert f.highest_hz() == 123.0 and f.highest_hz() == 123.0 and len(calls) == 1
    g = pickle.loads(pickle.dumps(f))
    assert type(g) is list and g == [4.2, 16.9]
    assert FrequencyList([1.0]).highest_hz() is None


# ------------------------------------------------------------------------- the scenario check

def beam_scenario(integrator, start=5.0, t_end=0.5):
    return {"bridge": "bridge.yaml",
            "vehicles": [{"name": "mass", "module": "vbgen_generated.sprung_mass",
                          "lane": "lane1", "start": start, "speed_kmh": 100}],
            "integrator": integrator, "end": {"time": t_end}, "bridge_modes": 1,
            "outputs": {"bridge": [{"name": "midspan", "node": 10, "dof": "uz"}],
                        "vehicle": {"name": "mass", "dof": "mass.z"}}}


def test_issue_case_newmark_beta_0_1_on_a_beam_is_refused_at_integrator_dt():
    from vbgen.study.scenario import load_scenario
    with pytest.raises(InputError) as exc:
        load_scenario(beam_scenario({"method": "newmark", "beta": 0.1, "gamma": 0.5,
                                     "dt": 0.01}), base_dir=SM)
    (p,) = exc.value.problems
    text = str(p)
    assert p.key == "integrator.dt"
    assert "stability limit" in text and "highest frequency of the model" in text
    assert "use dt ≤" in text and "beta ≥ gamma/2" in text
    # the frequencies of interest alone (the old check) would have accepted it
    from vbgen.solve.integrators import check_dt
    assert not check_dt(0.01, [2.65, 15.3], "newmark", beta=0.1, gamma=0.5).unstable


def test_automatic_dt_respects_the_stability_limit_and_a_run_there_stays_bounded():
    """No dt given: the step is the stability limit at the bound (far below the accuracy
    limit); a coupled run at that step, the mass starting on the beam, stays bounded (its
    midspan deflection is the static one's order, 2e-4 m), and a step 1 % beyond the limit is
    refused."""
    import vbgen
    from vbgen.study.scenario import load_scenario
    integ = {"method": "newmark", "beta": 0.1, "gamma": 0.5}
    sc = load_scenario(beam_scenario(integ, start=12.0, t_end=0.02), base_dir=SM)
    chk = sc.dt_check
    assert math.isfinite(chk.dt_stability) and chk.dt_stability < chk.dt_accuracy
    assert sc.integrator.dt == pytest.approx(chk.dt_stability)
    f_bound = sc.frequencies["bridge_hz"].highest_hz()
    K, M = sc.bridge.K, sc.bridge.M
    assert (2 * math.pi * f_bound) ** 2 >= exact_top(K, M)
    res = vbgen.simulate(beam_scenario({**integ, "dt": 0.99 * chk.dt_stability}, start=12.0,
                                       t_end=0.02), base_dir=SM, progress=False)
    assert res.summary["complete"] is True
    assert np.abs(res.dataset["bridge_displacement"].values).max() < 1e-3
    with pytest.raises(InputError, match="stability limit"):
        load_scenario(beam_scenario({**integ, "dt": 1.01 * chk.dt_stability}), base_dir=SM)


def test_unconditionally_stable_methods_skip_the_bound(monkeypatch):
    """Wilson-θ 1.4 and average acceleration never ask for the (costly) bound."""
    import vbgen.coupled.coupling as cp
    from vbgen.study.scenario import load_scenario

    def refuse(*a, **k):
        raise AssertionError("the bound was computed for an unconditionally stable method")
    monkeypatch.setattr(cp, "highest_frequency_bound", refuse)
    for integ in ({"method": "wilson", "dt": 0.001}, {"method": "newmark", "dt": 0.001},
                  {"method": "hht", "alpha": -0.1, "dt": 0.001}):
        load_scenario(beam_scenario(integ), base_dir=SM)


def test_lumped_mass_without_rotary_inertia_refuses_a_conditionally_stable_method(tmp_path):
    """A lumped beam mass leaves the rotations without mass: their frequency is infinite, so no
    step is stable for Newmark β = 0.1 (refused at integrator.method, whatever dt); average
    acceleration runs."""
    from vbgen.study.scenario import load_scenario
    text = (SM / "bridge.yaml").read_text().replace("mass_matrix: consistent",
                                                    "mass_matrix: lumped")
    assert "lumped" in text
    (tmp_path / "bridge.yaml").write_text(text)
    for extra in ({"dt": 1e-7}, {}):
        with pytest.raises(InputError) as exc:
            load_scenario(beam_scenario({"method": "newmark", "beta": 0.1, "gamma": 0.5,
                                         **extra}), base_dir=tmp_path)
        (p,) = exc.value.problems
        assert p.key == "integrator.method" and "without mass" in str(p)
    load_scenario(beam_scenario({"method": "newmark", "dt": 0.001}), base_dir=tmp_path)
