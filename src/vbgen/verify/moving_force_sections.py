"""Section forces of a simply supported beam under a moving constant force: reference and cases.

The reference (:func:`section_force_reference`) is written from the formulas, independently of
vbgen's finite elements, integrators and force recovery. A downward force P enters a simply
supported Euler–Bernoulli beam (span L, bending stiffness EI, mass per length μ) at x = 0 at
t = 0 and crosses it at constant speed v; the beam has Rayleigh damping C = a0·M + a1·K (the
distributed form μ·a0·u̇ and a Kelvin–Voigt EI·a1·u̇'''' term), so every sine mode is
uncoupled with ξ_n = a0/(2ω_n) + a1·ω_n/2.

Modes. With uz = Σ q_n(t) sin(k_n x), k_n = nπ/L, ω_n² = EI k_n⁴/μ (Z up, so a downward P
makes q_n < 0):

    q̈_n + (a0 + a1 ω_n²) q̇_n + ω_n² q_n = F_n sin(Ω_n t),   F_n = −2P/(μL),  Ω_n = k_n v,

while the force is on the beam (0 ≤ t ≤ L/v), from rest; free vibration after it. Each mode is
solved in closed form (:func:`modal_response`): the steady state Im[F_n H_n e^{iΩ_n t}] with
H_n = 1/(ω_n² − Ω_n² + i c_n Ω_n) plus the homogeneous solution A e^{s₁t} + B e^{s₂t} that
cancels its initial displacement and velocity; s₁,₂ the roots of s² + c_n s + ω_n² = 0, the
small one of an over-damped mode taken as ω_n²/s₂ (no cancellation; with Rayleigh damping
every mode above the 22nd of the Yang & Yau beam is over-damped).

Section forces, mode-acceleration form. The plain series My = −EI Σ k_n² q_n sin(k_n x) has
terms falling only like n⁻² (500 terms still miss the largest midspan moment by 7e-4), and the
shear series −EI Σ k_n³ q_n cos(k_n x), terms like n⁻¹, converges only conditionally, with the
Gibbs overshoot next to the load. Writing the internal forces as those of equilibrium with the
applied force and the distributed inertia and mass-proportional damping loads −μ(ü + a0 u̇)
gives

    My(x, t) = My_s(x; vt) + μ Σ_n sin(k_n x) (q̈_n + a0 q̇_n) / k_n²,
    Vz(x, t) = Vz_s(x; vt) + μ Σ_n cos(k_n x) (q̈_n + a0 q̇_n) / k_n,

My_s, Vz_s the closed-form static moment and shear of P at its current position (zero when it
is off the beam). By the modal equation μ(q̈_n + a0 q̇_n)/k_n² = −EI k_n² (q_n + a1 q̇_n −
q_n,static), q_n,static = F_n sin(Ω_n t)/ω_n²: the modal dynamic correction EI k_n² sin(k_n x)
(q_n,static − q_n) with the elastic q_n completed by the viscous a1 q̇_n, because the section
forces of a Rayleigh-damped beam (vbgen's included, docs/section-forces.md, "Damping") carry
the stress of the stiffness-proportional part. The correction of mode n falls like n⁻³
(moment) and n⁻² (shear at the support) and is computed from q̈_n and q̇_n directly, without
the cancellation of q_n − q_n,static; :data:`N_TERMS` = 500 terms leave a truncation far below
the tolerances (doubling them moves the largest moment by ~1e-9 and the shear history by
< 1e-5 P; tests/verify/test_moving_force_sections.py).

Signs as docs/conventions.md, "Section forces and reactions": My sagging positive, Vz = dMy/dx,
+P/2 left of a midspan load; a load exactly at the station counts as beyond it.

Cases (:data:`CASES`, :func:`moving_force_sections`): the Yang & Yau (1997) beam
(examples/sprung_mass_beam/bridge.yaml, 20 Euler–Bernoulli elements, consistent mass) crossed
by P = Mv·g at 100 km/h, undamped and with Rayleigh 2 % at modes 1 and 3, run with Newmark's
average acceleration, against the reference.
"""

from __future__ import annotations

import math

import numpy as np

from . import references as R
from .cases import BEAM_FILE, Check

__all__ = [
    "CASES",
    "DT",
    "N_TERMS",
    "modal_response",
    "moving_force_sections",
    "reference_peak",
    "run_beam",
    "section_force_reference",
    "static_moment",
    "static_shear",
    "yang_yau_beam",
]

#: Modal terms of the dynamic correction in the reference (see the module docstring).
N_TERMS = 500


# --------------------------------------------------------------------------- reference

def modal_response(omega, F0, Omega, t, a0: float = 0.0, a1: float = 0.0, t_off=None):
    """(q, q̇, q̈), each (n_modes, len(t)), of q̈ + (a0 + a1 ω²) q̇ + ω² q = F0 sin(Ω t) from
    rest at t = 0, one row per mode.

    ``omega``, ``Omega`` (rad/s) and ``F0`` are scalars or 1-D (one entry per mode, broadcast
    against each other); ``t`` (s) 1-D. The forcing acts for 0 ≤ t ≤ ``t_off`` (default:
    always); after it the mode vibrates freely from its state at ``t_off``. Negative times give
    rest. Closed form: steady state Im[F0 H e^{iΩt}], H = 1/(ω² − Ω² + icΩ), plus the
    homogeneous solution that cancels its initial displacement and velocity; under-, over- and
    critically damped modes.
    """
    omega, F0, Omega = (x.reshape(-1, 1) for x in np.broadcast_arrays(
        *(np.atleast_1d(np.asarray(y, dtype=float)) for y in (omega, F0, Omega))))
    t = np.atleast_1d(np.asarray(t, dtype=float)).reshape(-1)
    c = a0 + a1 * omega**2
    FH = F0 / (omega**2 - Omega**2 + 1j * c * Omega)
    u_p0, v_p0 = FH.imag, (1j * Omega * FH).imag      # the steady state's initial values

    def forced(tt):
        e = FH * np.exp(1j * Omega * tt[None, :])
        uh, vh, ah = _homogeneous(omega, c, -u_p0, -v_p0, tt)
        return e.imag + uh, (1j * Omega * e).imag + vh, (-Omega**2 * e).imag + ah

    out = np.zeros((3, omega.shape[0], t.size))
    end = np.inf if t_off is None else float(t_off)
    on = (t >= 0.0) & (t <= end)
    if np.any(on):
        out[:, :, on] = forced(t[on])
    off = t > end
    if np.any(off):
        qe, qde, _ = forced(np.array([end]))
        out[:, :, off] = _homogeneous(omega, c, qe, qde, t[off] - end)
    return out[0], out[1], out[2]


def _homogeneous(omega, c, u0, v0, t):
    """(u, u̇, ü), each (n, len(t)), of ü + c u̇ + ω² u = 0 from u(0) = u0, u̇(0) = v0
    (``omega``, ``c``, ``u0``, ``v0`` columns (n, 1), ``t`` 1-D)."""
    omega, c, u0, v0 = (np.broadcast_to(x, omega.shape).ravel() for x in (omega, c, u0, v0))
    out = np.empty((3, omega.size, t.size))
    xi = c / (2.0 * omega)
    crit = np.abs(xi - 1.0) < 1e-8
    under = (xi < 1.0) & ~crit
    over = (xi > 1.0) & ~crit
    tt = t[None, :]
    if np.any(under):
        # s = −ξω + iω_d and its conjugate; real initial values make the two coefficients
        # conjugate, u = 2 Re(A e^{st}), A = (v0 − s̄ u0)/(2iω_d)
        w, x, a, b = omega[under], xi[under], u0[under], v0[under]
        wd = w * np.sqrt(1.0 - x * x)
        s = (-x * w + 1j * wd)[:, None]
        A = ((b - np.conj(s[:, 0]) * a) / (2j * wd))[:, None]
        e = A * np.exp(s * tt)
        out[:, under] = 2.0 * e.real, 2.0 * (s * e).real, 2.0 * (s * s * e).real
    if np.any(over):
        # real roots; the large one first, the small one as ω²/s₂ (Vieta), which keeps the
        # slow root of a strongly over-damped mode accurate
        w, x, a, b = omega[over], xi[over], u0[over], v0[over]
        s2 = -w * (x + np.sqrt(x * x - 1.0))
        s1 = w * w / s2
        A = (b - s2 * a) / (s1 - s2)
        B = a - A
        e1 = (A[:, None]) * np.exp(s1[:, None] * tt)
        e2 = (B[:, None]) * np.exp(s2[:, None] * tt)
        out[0, over] = e1 + e2
        out[1, over] = s1[:, None] * e1 + s2[:, None] * e2
        out[2, over] = s1[:, None] ** 2 * e1 + s2[:, None] ** 2 * e2
    if np.any(crit):
        w, a, b0 = omega[crit][:, None], u0[crit][:, None], v0[crit][:, None]
        ec = np.exp(-w * tt)
        b = b0 + w * a
        out[0, crit] = (a + b * tt) * ec
        out[1, crit] = (b - w * (a + b * tt)) * ec
        out[2, crit] = (-2.0 * w * b + w * w * (a + b * tt)) * ec
    return out[0], out[1], out[2]


def static_moment(P: float, L: float, x: float, a):
    """Sagging moment at x of a simply supported beam (span L) under a downward P at a
    (zero for a off [0, L]): P·a(L − x)/L for a ≤ x, P·x(L − a)/L for a > x."""
    a = np.asarray(a, dtype=float)
    on = (a >= 0.0) & (a <= L)
    m = np.where(a <= x, P * a * (L - x) / L, P * x * (L - a) / L)
    return np.where(on, m, 0.0)


def static_shear(P: float, L: float, x: float, a):
    """Shear Vz = dMy/dx at x under a downward P at a (zero off [0, L]): P(L − a)/L when the
    load is at or beyond the station (a ≥ x), −P·a/L when it has passed it."""
    a = np.asarray(a, dtype=float)
    on = (a >= 0.0) & (a <= L)
    v = np.where(a >= x, P * (L - a) / L, -P * a / L)
    return np.where(on, v, 0.0)


def section_force_reference(beam: R.SimpleBeam, P: float, speed: float, x, t,
                            n_terms: int = N_TERMS, a0: float = 0.0, a1: float = 0.0,
                            chunk: int = 250):
    """(My, Vz) histories (N·m, N; arrays (len(x), len(t))) at stations x (m) of a simply
    supported beam crossed by a downward constant force P entering at x = 0 at t = 0 with
    speed ``speed``.

    Mode-acceleration form (module docstring): closed-form static moment and shear of the load
    at vt plus μ Σ_n (sin(k_n x)/k_n², cos(k_n x)/k_n)(q̈_n + a0 q̇_n) over ``n_terms`` modes,
    each from :func:`modal_response` (Rayleigh damping a0·M + a1·K; the force leaves at L/v).
    These are the internal forces including the viscous stress of the a1·K part. The modes
    are summed ``chunk`` at a time to bound memory.
    """
    L, mu, EI = beam.length, beam.mass_per_length, beam.EI
    x = np.atleast_1d(np.asarray(x, dtype=float))
    t = np.atleast_1d(np.asarray(t, dtype=float)).reshape(-1)
    a = speed * t
    M = np.array([static_moment(P, L, xs, a) for xs in x], dtype=float)
    V = np.array([static_shear(P, L, xs, a) for xs in x], dtype=float)
    for lo in range(1, n_terms + 1, chunk):
        n = np.arange(lo, min(lo + chunk, n_terms + 1), dtype=float)
        k = n * math.pi / L
        omega = k * k * math.sqrt(EI / mu)
        _, qd, qdd = modal_response(omega, -2.0 * P / (mu * L), k * speed, t, a0, a1,
                                    t_off=L / speed)
        load = mu * (qdd + a0 * qd)                       # (modes, times)
        M += (np.sin(np.outer(x, k)) / k**2) @ load
        V += (np.cos(np.outer(x, k)) / k) @ load
    return M, V


def reference_peak(beam: R.SimpleBeam, P: float, speed: float, x: float, component: str, t,
                   sign: float = 1.0, n_terms: int = N_TERMS, a0: float = 0.0, a1: float = 0.0,
                   history=None):
    """(t_peak, value): the largest sign·q of the reference ``component`` ("My" or "Vz") at x
    over the times ``t`` (``history``: the reference there, if already computed), refined
    between the neighbouring times by a bounded scalar search, so that the reference peak does
    not depend on the sampling of the run it is compared with."""
    import scipy.optimize
    col = {"My": 0, "Vz": 1}[component]
    t = np.asarray(t, dtype=float)

    def q(tt):
        return section_force_reference(beam, P, speed, [x], np.atleast_1d(tt), n_terms, a0,
                                       a1)[col][0]

    h = q(t) if history is None else np.asarray(history, dtype=float)
    i = int(np.argmax(sign * h))
    lo, hi = t[max(i - 1, 0)], t[min(i + 1, t.size - 1)]
    res = scipy.optimize.minimize_scalar(lambda tt: -sign * q(tt)[0], bounds=(lo, hi),
                                         method="bounded", options={"xatol": 1e-10})
    if -res.fun > sign * h[i]:
        return float(res.x), float(-res.fun * sign)
    return float(t[i]), float(h[i])


# --------------------------------------------------------------------------- cases

#: Newmark average acceleration (β = 1/4, γ = 1/2): no numerical damping, which the shear at the
#: support needs (it carries the inertia of the higher modes); 1.25e-4 s = T1/520, about five
#: steps per period of the 10th mode. Halving it moves the largest moment by < 4e-4 relative.
DT = 1.25e-4


def yang_yau_beam() -> R.SimpleBeam:
    """The beam of examples/sprung_mass_beam/bridge.yaml (Yang & Yau 1997) as a SimpleBeam."""
    YY = R.YANG_YAU_1997
    return R.SimpleBeam(YY["length"], YY["E"] * YY["I"], YY["mass_per_length"])


def _rayleigh(beam: R.SimpleBeam, zeta: float):
    """(a0, a1) of Rayleigh damping with ratio ``zeta`` at modes 1 and 3."""
    w1, w3 = float(beam.omega(1)), float(beam.omega(3))
    return 2.0 * zeta * w1 * w3 / (w1 + w3), 2.0 * zeta / (w1 + w3)


def run_beam(P: float, speed: float, *, dt: float = DT, damping=None, method: str = "newmark",
             bridge=None):
    """Run a downward constant force P (N) at ``speed`` (m/s) over the shipped Yang & Yau beam
    (or the bridge file ``bridge`` with the same names: girder line ``beam``, lane ``lane1``
    with a 5 m approach) with the section outputs ``M`` (My at midspan, x = 12.5 m of line
    ``beam``) and ``V`` (Vz at station 0 of element beam.1, just right of the left support),
    the force entering the beam at t = 0, until one fundamental period after it has left;
    ``damping`` (a0, a1) of Rayleigh damping. Returns vbgen's Results (static companion on)."""
    import warnings
    from pathlib import Path

    import vbgen

    from ..paths import find_shipped
    beam_file = Path(bridge) if bridge is not None else find_shipped(BEAM_FILE)
    sc = {"bridge": str(beam_file),
          # start 5 m is the end of the lane's 5 m approach: the force enters at t = 0
          "vehicles": [{"name": "v", "force": P, "lane": "lane1", "start": 5.0, "speed": speed}],
          "integrator": {"method": method, "dt": dt},
          "end": {"tail": 1.0 / float(yang_yau_beam().frequency_hz(1))},
          "outputs": {"sections": [{"name": "M", "line": "beam", "x": 12.5, "components": ["My"]},
                                   {"name": "V", "element": "beam.1", "at": 0.0,
                                    "components": ["Vz"]}]},
          "static_run": True}
    if damping is not None:
        sc["damping"] = {"alpha": float(damping[0]), "beta": float(damping[1])}
    with warnings.catch_warnings():
        # the step-size advice is about vehicles and the first modes; the step here is chosen
        # for the section forces (DT)
        warnings.simplefilter("ignore")
        return vbgen.simulate(sc, base_dir=beam_file.parent, progress=False)


def moving_force_sections(damped: bool = False, *, dt: float = DT, n_terms: int = N_TERMS,
                          method: str = "newmark") -> list[Check]:
    """The checks of ``moving_force_moment`` (``damped``: ``moving_force_moment_damped``).

    P = Mv·g of Yang & Yau (1997) at 100 km/h over their beam (:func:`run_beam`), undamped or
    with Rayleigh damping of 2 % at modes 1 and 3, against :func:`section_force_reference`:

    * the largest vehicle part (summary max − dead) of the midspan My and of the Vz just right
      of the left support, to 0.5 % of the reference peak (refined in continuous time); the
      shear's is the static P(L − vt)/L at the entry, the moment's carries the dynamics;
    * the midspan DAF, 1 + the impact factor of summary.json (eq. 37, static companion), 0.5 %;
    * the largest negative vehicle part of that shear (the beam's inertia as the load nears
      the far support and after it has left; purely dynamic), its error over the shear's
      peak, 0.5 %;
    * the RMS error of both vehicle-part histories over their peaks, 1 %;
    * the dead-load values μgL²/8 and μgL/2, 1e-9.
    """
    YY = R.YANG_YAU_1997
    beam = yang_yau_beam()
    L, mu = beam.length, beam.mass_per_length
    g = 9.81
    P, v = YY["Mv"] * g, YY["speed"]
    a0, a1 = _rayleigh(beam, 0.02) if damped else (0.0, 0.0)
    name = "moving_force_moment_damped" if damped else "moving_force_moment"
    res = run_beam(P, v, dt=dt, damping=(a0, a1) if damped else None, method=method)
    ds, out = res.dataset, res.summary["outputs"]
    t = ds["time"].values
    live = {q: ds["force"].sel(force_output=q).values - float(ds["force_dead"].sel(force_output=q))
            for q in ("M.My", "V.Vz")}
    Mr, Vr = section_force_reference(beam, P, v, [0.5 * L, 0.0], t, n_terms, a0, a1)
    Mr, Vr = Mr[0], Vr[1]
    _, M_pk = reference_peak(beam, P, v, 0.5 * L, "My", t, 1.0, n_terms, a0, a1, Mr)
    _, V_pk = reference_peak(beam, P, v, 0.0, "Vz", t, 1.0, n_terms, a0, a1, Vr)
    _, V_lo = reference_peak(beam, P, v, 0.0, "Vz", t, -1.0, n_terms, a0, a1, Vr)
    M_max = out["M.My"]["max"] - out["M.My"]["dead"]
    V_max = out["V.Vz"]["max"] - out["V.Vz"]["dead"]
    V_min = out["V.Vz"]["min"] - out["V.Vz"]["dead"]
    daf = 1.0 + res.summary["impact_factors"]["M.My"]
    daf_ref = M_pk / (P * L / 4.0)
    M_dead, V_dead = mu * g * L**2 / 8.0, mu * g * L / 2.0

    def rms(a, b):
        return float(np.sqrt(np.mean((a - b) ** 2)) / np.abs(b).max())

    def rel(a, b, scale=None):
        return abs(a - b) / abs(scale if scale is not None else b)

    e_M, e_V = rms(live["M.My"], Mr), rms(live["V.Vz"], Vr)
    return [
        Check(name, "max vehicle part of midspan My (N·m)", M_max, M_pk, rel(M_max, M_pk), 0.005),
        Check(name, "midspan My DAF", daf, daf_ref, rel(daf, daf_ref), 0.005),
        Check(name, "max vehicle part of support Vz (N)", V_max, V_pk, rel(V_max, V_pk), 0.005),
        Check(name, "min vehicle part of support Vz (N), error / its max", V_min, V_lo,
              rel(V_min, V_lo, V_pk), 0.005),
        Check(name, "RMS error of midspan My history", e_M, 0.0, e_M, 0.01),
        Check(name, "RMS error of support Vz history", e_V, 0.0, e_V, 0.01),
        Check(name, "dead-load midspan My (μgL²/8)", out["M.My"]["dead"], M_dead,
              rel(out["M.My"]["dead"], M_dead), 1e-9),
        Check(name, "dead-load support Vz (μgL/2)", out["V.Vz"]["dead"], V_dead,
              rel(out["V.Vz"]["dead"], V_dead), 1e-9),
    ]


CASES = {"moving_force_moment": lambda: moving_force_sections(False),
         "moving_force_moment_damped": lambda: moving_force_sections(True)}
