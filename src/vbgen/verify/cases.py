"""The shipped verification cases of ``vbgen verify`` (also run by tests/verify/test_verify.py).

Each case runs the real pipeline (bridge file → lanes → generated or matrix vehicle → coupling →
Wilson-θ → fast solver) and compares with an independent reference of
:mod:`vbgen.verify.references`:

* ``fryba``, ``fryba_damped`` — a constant force crossing the Yang & Yau (1997) beam against
  Frýba's modal series (undamped; Rayleigh 2 % at modes 1 and 3): max midspan deflection and
  DAF to 0.5 %, RMS error of the midspan history < 1 %;
* ``yang_yau`` — the sprung mass (Mv = 5750 kg, kv = 1595 kN/m, 100 km/h) against a DOP853
  modal solution: max midspan deflection and max sprung-mass acceleration to 1 %;
* ``quarter_car`` — the shipped quarter car on a rigid sinusoidal road against its analytic
  frequency response: steady-state amplitudes of body acceleration and tyre force to 1 %;
* ``ground_cross_leave`` — the sprung mass starting on the approach, crossing and leaving:
  RMS error of midspan deflection and mass acceleration < 1 % against the reference entering
  at the same time, and on the exit ground the contact force equals Mv·g − kv·z.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import references as R

#: The shipped verification beam, relative to the root of a clone (vbgen.paths).
BEAM_FILE = "examples/sprung_mass_beam/bridge.yaml"
YY = R.YANG_YAU_1997


@dataclass(frozen=True)
class Check:
    """One row of the error table."""

    case: str
    quantity: str
    value: float
    reference: float
    error: float          # relative
    tolerance: float

    @property
    def ok(self) -> bool:
        """Within tolerance."""
        return bool(self.error <= self.tolerance)


def _beam():
    return R.SimpleBeam(YY["length"], YY["E"] * YY["I"], YY["mass_per_length"])


def _scenario(vehicle: dict, *, dt: float, end: dict, damping=None):
    import vbgen
    from ..paths import find_shipped
    beam_file = find_shipped(BEAM_FILE)
    sc = {"bridge": str(beam_file), "vehicles": [{"name": "v", "lane": "lane1", **vehicle}],
          "integrator": {"method": "wilson", "theta": 1.4, "dt": dt}, "end": end,
          "outputs": {"bridge": [{"name": "midspan", "node": 10, "dof": "uz"}],
                      "contact_forces": True}, "static_run": False}
    if damping is not None:
        sc["damping"] = {"alpha": damping[0], "beta": damping[1]}
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return vbgen.simulate(sc, base_dir=beam_file.parent, progress=False)


def _rel(a, b):
    return abs(a - b) / abs(b)


def _rms(a, b):
    return float(np.sqrt(np.mean((np.asarray(a) - np.asarray(b)) ** 2)) / np.abs(b).max())


def fryba(damped: bool = False) -> list[Check]:
    """Moving constant force P = Mv·g at 100 km/h vs Frýba's series."""
    beam = _beam()
    P, v = YY["Mv"] * 9.81, YY["speed"]
    name = "fryba_damped" if damped else "fryba"
    w1, w3 = float(beam.omega(1)), float(beam.omega(3))
    zeta = 0.02 if damped else 0.0
    a0, a1 = 2 * zeta * w1 * w3 / (w1 + w3), 2 * zeta / (w1 + w3)
    f1 = float(beam.frequency_hz(1))
    dt = 1.0 / (100 * f1)
    tail = 1.0 / f1
    # start at the bridge end of the 5 m approach: the force enters at t = 0
    res = _scenario({"force": P, "start": 5.0, "speed": v}, dt=dt, end={"tail": tail},
                    damping=(a0, a1) if damped else None)
    ds = res.dataset
    t = ds["time"].values
    t_enter = 0.0
    w = ds["bridge_displacement"].sel(bridge_output="midspan").values
    damp = (lambda om: R.rayleigh_modal_damping(a0, a1, om))
    ref = R.moving_force_midspan(beam, P, v, np.clip(t - t_enter, 0, None), damping=damp)
    ref[t < t_enter] = 0.0
    static = R.static_midspan_deflection(P, beam.length, beam.EI)
    _, peak = R.moving_force_peak(beam, P, v, damping=damp, t_end=t[-1] - t_enter)
    got = float(np.abs(w).max())
    return [Check(name, "max midspan deflection (m)", got, abs(peak), _rel(got, abs(peak)), 0.005),
            Check(name, "DAF", got / static, abs(peak) / static, _rel(got, abs(peak)), 0.005),
            Check(name, "RMS error of midspan history", _rms(w, ref), 0.0, _rms(w, ref), 0.01)]


def yang_yau() -> list[Check]:
    """The sprung mass of Yang & Yau (1997) vs a high-accuracy modal solution."""
    beam = _beam()
    v = YY["speed"]
    res = _scenario({"module": "vbgen_generated.sprung_mass", "start": 5.0, "speed": v,
                     "parameters": {"Mv": YY["Mv"], "kv": YY["kv"], "cv": 0.0}},
                    dt=1e-3, end={"time": YY["length"] / v})
    ds = res.dataset
    t = ds["time"].values
    ref = R.sprung_mass_on_beam(beam, YY["Mv"], YY["kv"], v, n_modes=12, t=t, rtol=1e-9, atol=1e-13)
    w = ds["bridge_displacement"].sel(bridge_output="midspan").values
    acc = ds["vehicle_acceleration"].sel(vehicle_dof="v/mass.z").values
    return [Check("yang_yau", "max midspan deflection (m)", np.abs(w).max(), np.abs(ref.midspan).max(),
                  _rel(np.abs(w).max(), np.abs(ref.midspan).max()), 0.01),
            Check("yang_yau", "max sprung-mass acceleration (m/s²)", np.abs(acc).max(),
                  np.abs(ref.z_acc).max(), _rel(np.abs(acc).max(), np.abs(ref.z_acc).max()), 0.01)]


def ground_cross_leave() -> list[Check]:
    """Start on the approach, cross, leave: vs the reference entering at t_enter."""
    beam = _beam()
    v = YY["speed"]
    start = 0.0                       # the lane's approach is 5 m
    t_enter = 5.0 / v
    res = _scenario({"module": "vbgen_generated.sprung_mass", "start": start, "speed": v},
                    dt=1e-3, end={"tail": 0.3})
    ds = res.dataset
    t = ds["time"].values
    ref = R.sprung_mass_on_beam(beam, YY["Mv"], YY["kv"], v, n_modes=12,
                                t=np.clip(t - t_enter, 0, None), t_end=t[-1] - t_enter,
                                rtol=1e-9, atol=1e-13)
    w = ds["bridge_displacement"].sel(bridge_output="midspan").values
    acc = ds["vehicle_acceleration"].sel(vehicle_dof="v/mass.z").values
    z = ds["vehicle_displacement"].sel(vehicle_dof="v/mass.z").values
    F = ds["contact_force"].sel(contact="v/wheel").values
    after = t > t_enter + beam.length / v + 1e-3
    ground = float(np.abs(F[after] - (YY["Mv"] * 9.81 - YY["kv"] * z[after])).max() / (YY["Mv"] * 9.81))
    return [Check("ground_cross_leave", "RMS error of midspan history", _rms(w, ref.midspan), 0.0,
                  _rms(w, ref.midspan), 0.01),
            Check("ground_cross_leave", "RMS error of mass acceleration", _rms(acc, ref.z_acc), 0.0,
                  _rms(acc, ref.z_acc), 0.01),
            Check("ground_cross_leave", "exit ground: max abs(F − (Mv·g − kv·z)) / Mv·g", ground, 0.0,
                  ground, 1e-9)]


def quarter_car() -> list[Check]:
    """The shipped quarter car on a rigid sinusoidal road vs its analytic frequency response."""
    import scipy.sparse as sp
    import vbgen_generated.quarter_car as qc
    from ..coupled.coupling import CoupledSystem, GroundLane, SinusoidalRoad, SpeedLaw, Vehicle, run
    from ..solve.integrators import make_integrator
    from ..solve.solvers import make_solver
    p = dict(zip(qc.PARAM_NAMES, qc.PARAM_DEFAULTS))
    v, lam, A = 15.0, 6.0, 0.005
    veh = Vehicle("qc", qc, GroundLane(), SinusoidalRoad(A, lam), start=0.0,
                  speed=SpeedLaw.constant(v))
    system = CoupledSystem(sp.identity(1), sp.csc_matrix((1, 1)), sp.identity(1), [veh])
    dt, T = 1e-3, 6.0
    rec = []
    run(system, make_integrator("wilson", dt), make_solver("fast"), int(T / dt),
        record=lambda k, st, F: rec.append((st.t, st.a[1], F[0][0])))
    t, a_s, F = np.array(rec).T
    frf = R.quarter_car_frf(p["ms"], p["mu"], p["ks"], p["cs"], p["kt"], 0.0, v, lam, A)
    late = t > T - 2.0
    out = []
    for name, got, key in (("body acceleration amplitude (m/s²)", a_s, "as_"),
                           ("dynamic tyre force amplitude (N)", F - veh.Fst[0], "force")):
        want = abs(getattr(frf, key))
        amp = 0.5 * (got[late].max() - got[late].min())
        out.append(Check("quarter_car", name, amp, want, _rel(amp, want), 0.01))
    return out


CASES = {"fryba": lambda: fryba(False), "fryba_damped": lambda: fryba(True), "yang_yau": yang_yau,
         "quarter_car": quarter_car, "ground_cross_leave": ground_cross_leave}


#: The force-output cases (section forces, reactions, member forces) live in their own modules,
#: which import :class:`Check` from here: each is looked up when it runs.
_FORCE_CASES = {"moving_force_moment": "moving_force_sections",
                "moving_force_moment_damped": "moving_force_sections",
                "influence_lines": "static_forces", "reaction_sums": "static_forces",
                "dynamic_equilibrium": "static_forces", "cable_fan": "static_forces"}


def _force_case(name: str):
    def run_case() -> list[Check]:
        import importlib
        return importlib.import_module(f"{__package__}.{_FORCE_CASES[name]}").CASES[name]()
    return run_case


CASES.update({name: _force_case(name) for name in _FORCE_CASES})


def run_all(names=None) -> list[Check]:
    """Run the named cases (default all) and return every check."""
    rows = []
    for name in names or CASES:
        rows.extend(CASES[name]())
    return rows


def table(rows: list[Check]) -> str:
    """The error table as fixed-width text (Markdown-compatible)."""
    lines = ["| case | quantity | vbgen | reference | rel. error | tolerance | |",
             "|---|---|---|---|---|---|---|"]
    for r in rows:
        ref = f"{r.reference:.6g}" if r.reference else "—"
        lines.append(f"| {r.case} | {r.quantity} | {r.value:.6g} | {ref} | {r.error:.2e} | "
                     f"{r.tolerance:.1e} | {'ok' if r.ok else 'FAIL'} |")
    return "\n".join(lines)
