"""Lanes of different shape widths in one run (a lane on one girder line beside a lane across
two): one fleet over both, padded to the wider lane's slots, takes the compiled step.

References: the same scenario with a fleet per lane (``coupling.MERGE_LANES = False``, the
stage-by-stage path each lane's fleet took before), to round-off, and the reference solver
(the whole coupled matrix assembled and factorised every step), to 1e-8.
"""

import warnings

import numpy as np

from vbgen import simulate
from vbgen.coupled import coupling
from vbgen.road.lanes import lane_by_name

from _twin_girders import twin_girder_deck

BRIDGE = twin_girder_deck(17, 32, [17]) + """\
lanes:
  - {name: edge, chain: [1, 17], offset: 0.4, approach: 15, exit: 15}
  - name: middle
    girders: [{chain: [1, 17]}, {chain: [101, 117]}]
    offset: 1.4
    direction: -1
    approach: 15
    exit: 15
"""


def _scenario(solver: str) -> dict:
    return {
        "bridge": "bridge.yaml",
        "vehicles": [
            {"name": "car", "module": "vbgen_generated.quarter_car", "lane": "edge",
             "start": 8.0, "speed": 14.0},
            {"name": "mass", "module": "vbgen_generated.sprung_mass", "lane": "middle",
             "start": 10.0, "speed": 12.0},
            {"name": "axle", "force": 6.0e4, "lane": "middle", "start": 4.0, "speed": 16.0},
        ],
        "integrator": {"method": "newmark", "dt": 0.004},
        "solver": solver, "static_run": False, "end": {"time": 2.4},
        "outputs": {"bridge": [{"name": f"uz{n}", "node": n, "dof": "uz"}
                               for n in (5, 9, 13, 105, 109, 113)],
                    "contact_forces": True},
    }


def _run(tmp_path, solver: str, merge: bool, monkeypatch):
    monkeypatch.setattr(coupling, "MERGE_LANES", merge)
    (tmp_path / "bridge.yaml").write_text(BRIDGE, encoding="utf-8")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")          # coarse-step advice for the stiff tyres
        res = simulate(_scenario(solver), base_dir=tmp_path, progress=False)
    s = res.summary
    assert s["complete"], s.get("error")
    ds = res.dataset
    return (s, np.asarray(ds["bridge_displacement"].values, float),
            np.asarray(ds["contact_force"].values, float))


def test_lanes_of_two_widths_take_the_compiled_step(tmp_path, monkeypatch):
    from vbgen.bridge.build import build_bridge
    from vbgen.bridge.spec import parse_spec
    from vbgen.road.lanes import build_lanes
    from vbgen.yamlio import load_yaml_text

    model = build_bridge(parse_spec(load_yaml_text(BRIDGE, "bridge.yaml"), tmp_path))
    lanes = build_lanes(model)
    widths = {name: lane_by_name(lanes, name).width for name in ("edge", "middle")}
    assert widths["edge"] < widths["middle"], widths

    s, U, F = _run(tmp_path, "fast", True, monkeypatch)
    assert s["timers"]["compiled_steps"] == s["steps"]
    s_l, U_l, F_l = _run(tmp_path, "fast", False, monkeypatch)
    assert s_l["timers"]["compiled_steps"] == 0
    _, U_r, F_r = _run(tmp_path, "reference", True, monkeypatch)
    scale, fscale = np.abs(U_r).max(), np.abs(F_r).max()
    assert scale > 1e-5                              # the deck did deflect under them
    assert np.abs(U - U_l).max() <= 1e-11 * scale
    assert np.abs(F - F_l).max() <= 1e-11 * fscale
    assert np.abs(U - U_r).max() <= 1e-8 * scale
    assert np.abs(F - F_r).max() <= 1e-8 * fscale

