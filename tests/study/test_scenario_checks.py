"""Scenario fields of the wrong type, parameter overrides that make a vehicle unphysical,
outputs whose summary.json keys collide, and runs beyond the size limits: each is an
InputError at load time naming the file and the key, before anything runs.

References: the vehicle file's own checks (a negative mass in the file itself is refused with
the same words), the definiteness of M, K and C computed here with numpy from the module's
matrices, and the number of steps t_end / dt worked out by hand.
"""

from pathlib import Path

import numpy as np
import pytest

from vbgen import limits
from vbgen.errors import InputError
from vbgen.study.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
SM = ROOT / "examples" / "sprung_mass_beam"


def scenario(vehicle=None, **changes):
    veh = {"name": "mass", "module": "vbgen_generated.sprung_mass", "lane": "lane1",
           "start": 5.0, "speed_kmh": 100}
    veh.update(vehicle or {})
    sc = {"bridge": "bridge.yaml", "vehicles": [veh],
          "integrator": {"method": "wilson", "dt": 0.002}, "end": {"time": 0.2},
          "outputs": {"bridge": [{"name": "midspan", "node": 10, "dof": "uz"}]}}
    sc.update(changes)
    return sc


def messages(sc):
    with pytest.raises(InputError) as exc:
        load_scenario(sc, base_dir=SM)
    return [str(p) for p in exc.value.problems]


@pytest.mark.parametrize("changes, key", [
    ({"bridge_modes": "abc"}, "bridge_modes"),
    ({"bridge_modes": -1}, "bridge_modes"),
    ({"bridge_modes": 2.5}, "bridge_modes"),
    ({"solver": {"name": "modal", "modes": "ten"}}, "modes"),
    ({"solver": ["fast"]}, "solver"),
    ({"solver": {"name": 3}}, "solver"),
    ({"description": ["a", "list"]}, "description"),
    ({"outputs": {"bridge": [{"name": ["x"], "node": 10}]}}, "name"),
    ({"outputs": {"bridge": [{"name": "m", "node": [10, 11]}]}}, "node"),
    ({"outputs": {"bridge": [{"name": "m", "node": {"a": 1}}]}}, "node"),
    ({"outputs": {"vehicle": {"name": "mass", "dof": 3}}}, "dof"),
    ({"outputs": {"vehicle": {"name": "mass", "dof": [1, 2]}}}, "dof"),
    ({"outputs": {"vehicle": {"name": ["mass"], "dof": "mass.z"}}}, "name"),
    ({"outputs": {"body_points": [{"vehicle": "mass", "body": ["mass"], "at": [0, 0, 1]}]}},
     "body"),
    ({"outputs": {"body_points": [{"vehicle": "mass", "body": "mass", "at": [0, "y", 1]}]}},
     "at"),
    ({"outputs": {"body_points": [{"vehicle": "mass", "body": "mass", "at": [0, 0, 1],
                                   "axis": 3}]}}, "axis"),
    ({"damping": {"frequencies": [2.0, 2.0], "ratios": [0.02, 0.02]}}, "damping"),
    ({"damping": {"frequencies": [2.0, 20.0], "ratios": [0.02, 5.0]}}, "damping"),
])
def test_wrong_types_are_problems_at_their_key(changes, key):
    msgs = messages(scenario(**changes))
    assert any(key in m for m in msgs), msgs
    assert all("Fix:" in m for m in msgs)


@pytest.mark.parametrize("vehicle, key", [
    ({"name": "a.b"}, "name"), ({"name": "a/b"}, "name"), ({"name": ""}, "name"),
    ({"name": True}, "name"), ({"lane": ["lane1"]}, "lane"), ({"lane": {"x": 1}}, "lane"),
])
def test_vehicle_entry_types(vehicle, key):
    msgs = messages(scenario(vehicle))
    assert any(f"[vehicles[0].{key}]" in m for m in msgs), msgs


@pytest.mark.parametrize("params", [
    {"Mv": -5750.0}, {"Mv": 0.0}, {"kv": -1.0e6}, {"cv": -100.0}, {"kv": 0.0},
])
def test_unphysical_overrides_of_a_module_are_refused(params):
    msgs = messages(scenario({"parameters": params}))
    assert any("[vehicles[0].parameters]" in m for m in msgs), msgs


def test_the_override_check_agrees_with_numpy_on_the_module_matrices():
    """Independent reference: the eigenvalues of the module's own matrices at the override."""
    import vbgen_generated.sprung_mass as mod
    for params, bad in [({"kv": 2.0e6}, False), ({"cv": -1.0}, True), ({"Mv": -1.0}, True)]:
        p = np.array(mod.PARAM_DEFAULTS, float)
        for k, v in params.items():
            p[mod.PARAM_NAMES.index(k)] = v
        m, c, _ = mod.vehicle_matrices(p)
        cm = mod.contact_matrices(p)
        full_c = np.block([[c, cm["Cvc"]], [cm["Cvc"].T, cm["Ccc"]]])
        expect_bad = (np.linalg.eigvalsh(m).min() <= 0
                      or np.linalg.eigvalsh(full_c).min() < -1e-9 * np.abs(full_c).max())
        assert expect_bad == bad
        if bad:
            messages(scenario({"parameters": params}))
        else:
            load_scenario(scenario({"parameters": params}), base_dir=SM)


def test_overrides_pass_the_vehicle_files_own_checks():
    """With the vehicle file given, its own check (a mass must be positive) names its line."""
    veh = {"module": None, "vehicle": "../../vehicles/three_axle_truck.yaml",
           "parameters": {"mf": -800.0}}
    veh = {k: v for k, v in veh.items() if v is not None}
    sc = scenario(veh)
    sc["vehicles"][0].pop("module")
    msgs = messages(sc)
    assert any("three_axle_truck.yaml:" in m and "mf = -800" in m for m in msgs), msgs


def test_an_override_that_makes_a_tyre_pull_is_refused():
    import vbgen_generated.three_axle_truck as mod
    veh = {"module": "vbgen_generated.three_axle_truck", "start": 20.0,
           "parameters": {"a2": -6.0}}     # the tandem 6 m ahead of the CG
    p = np.array(mod.PARAM_DEFAULTS, float)
    p[mod.PARAM_NAMES.index("a2")] = -6.0
    assert np.min(mod.static_contact_forces(p)) < 0    # the reference: the module itself
    msgs = messages(scenario(veh))
    assert any("static force on tyre" in m for m in msgs), msgs


def test_colliding_summary_keys_are_refused():
    out = {"bridge": [{"name": "mid", "node": 10}],
           "body_points": [{"name": "mid", "vehicle": "mass", "body": "mass",
                            "at": [0.0, 0.0, 1.0]}]}
    msgs = messages(scenario(outputs=out))
    assert any("'mid'" in m and "summary.json" in m for m in msgs), msgs
    # the hostile tester's pair: 'mid' and 'mid.acceleration'
    out = {"bridge": [{"name": "mid", "node": 10}, {"name": "mid.acceleration", "node": 9}]}
    msgs = messages(scenario(outputs=out))
    assert any("mid.acceleration" in m for m in msgs), msgs
    out = {"vehicle": [{"name": "mass", "dof": "mass.z"}, {"name": "mass", "dof": "mass.z"}]}
    assert any("twice" in m for m in messages(scenario(outputs=out)))


def test_steps_beyond_the_limit_are_refused_before_allocating_and_can_be_lifted():
    sc = scenario(end={"time": 1e7})           # 5e9 steps at dt = 0.002 s
    msgs = messages(sc)
    assert any("5e+09" in m and "--lift-limits" in m for m in msgs), msgs
    assert 1e7 / 0.002 > limits.LIMITS["steps"][0]
    limits.lift()
    try:                                   # lifted: the next check (the lane's end) speaks
        msgs = messages(sc)
        assert not any("--lift-limits" in m for m in msgs)
    finally:
        limits.lift(False)


def test_too_many_vehicles_is_refused_before_compiling():
    n = limits.LIMITS["vehicles"][0] + 1
    sc = scenario()
    sc["vehicles"] = [dict(sc["vehicles"][0], name=f"v{k}") for k in range(n)]
    msgs = messages(sc)
    assert any("vehicles in one scenario" in m for m in msgs), msgs


def test_summary_keys_are_the_keys_a_run_writes():
    """The collision check is only as good as its list of keys: compare it with the keys of a
    real run's summary.json (bridge outputs, a vehicle DOF, a body point, contact forces)."""
    import warnings

    import vbgen
    from vbgen.study.scenario import summary_keys
    out = {"bridge": [{"name": "midspan", "node": 10, "dof": "uz"}],
           "vehicle": {"name": "mass", "dof": "mass.z"},
           "body_points": [{"name": "seat", "vehicle": "mass", "body": "mass",
                            "at": [0.0, 0.0, 1.0]}]}
    sc_dict = scenario(outputs=out, end={"time": 0.02})
    sc = load_scenario(sc_dict, base_dir=SM)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = vbgen.simulate(sc_dict, base_dir=SM, progress=False)
    keys = {k for k, _ in summary_keys(sc.bridge_outputs, sc.point_outputs, sc.vehicle_outputs,
                                       sc.vehicles, sc.contact_forces)}
    assert keys == set(res.summary["outputs"])
