"""The Ting Kau-like bridge of the paper's case study (examples/ting_kau/, issue 5).

Checks the committed bridge.yaml through vbgen's own code (load_bridge, modal, lanes, static)
against the paper's targets: the first vertical, lateral and torsional frequencies
(0.189 / 0.216 / 0.387 Hz, Guo & Xu 2001 section 4.1, ±5 %) and the static convoy deflection
0.2756 m implied by Table 2 (±20 %). Also checks that the YAML is what the generator writes,
and the static tyre loads used against a hand solution of the vehicle's statics.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
EX = ROOT / "examples" / "ting_kau"


def _module(name: str):
    spec = importlib.util.spec_from_file_location(f"ting_kau_{name}", EX / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def check():
    return _module("check_model")


@pytest.fixture(scope="module")
def bridge(check):
    return check.load(EX / "bridge.yaml")


def test_yaml_is_what_the_generator_writes(tmp_path):
    """bridge.yaml is committed generated output: regenerating it gives the same bytes."""
    make = _module("make_bridge")
    out = tmp_path / "bridge.yaml"
    assert make.main(["-o", str(out)]) == 0
    assert out.read_text() == (EX / "bridge.yaml").read_text(), \
        "examples/ting_kau/bridge.yaml is stale: run python examples/ting_kau/make_bridge.py"


def test_first_frequencies_within_5_percent_of_the_paper(bridge, check):
    model, _ = bridge
    modal = model.modal(20)
    first = check.first_frequencies(modal)
    for kind, target in {"vertical": 0.189, "lateral": 0.216, "torsional": 0.387}.items():
        k, f = first[kind]
        assert k is not None, f"no {kind} mode among the first 20"
        assert abs(f / target - 1) <= 0.05, f"first {kind} mode {k}: {f:.4f} Hz vs {target} Hz"


def _hand_tyre_loads(g: float = 9.80) -> np.ndarray:
    """Axle loads (N, both sides) of the tractor-trailer from its statics, derived by hand.

    Table 1 and eqs. (9)-(22): axles at 0, 4, 9, 11, 16 m behind the front axle (rearward
    positive); tractor CG at 1.6 m, trailer CGs at 5.64 and 14.055 m; the two pivots over
    axles 2 and 3. With the bodies rigid and joined at the pivots, the body displacement is
    piecewise linear in the four values q at 0, 4, 9 and 16 m. Each axle side is a suspension
    spring Ku, an axle mass Ms and a tyre spring Kl in series: the suspension force is
    Fu = ks (w − Ms g / Kl) with ks = Ku Kl / (Ku + Kl) (the tyre also carries the axle's
    own weight), the tyre load Fu + Ms g.
    """
    ku = np.array([4000, 8000, 8000, 4000, 8000.0]) * 1e3
    kl = np.array([2250, 8000, 8000, 2250, 8000.0]) * 1e3
    ms = np.array([445, 890, 890, 445, 890.0])
    ks = 2 * ku * kl / (ku + kl)                      # two sides per axle
    offset = ms * g / kl                              # tyre compression under the axle mass

    def shape(x):
        if x <= 4:
            return np.array([1 - x / 4, x / 4, 0, 0])
        if x <= 9:
            t = (x - 4) / 5
            return np.array([0, 1 - t, t, 0])
        t = (x - 9) / 7
        return np.array([0, 0, 1 - t, t])

    B = np.array([shape(x) for x in (0, 4, 9, 11, 16.0)])
    F = g * (9060 * shape(1.6) + 29006 * shape(5.64) + 24460 * shape(14.055))
    q = np.linalg.solve(B.T @ (ks[:, None] * B), F + B.T @ (ks * offset))
    return ks * (B @ q - offset) + 2 * ms * g


def test_vehicle_tyre_loads_match_the_hand_statics(check):
    x, y, W = check.vehicle_loads()
    axle = W[:5] + W[5:]
    order = np.argsort(-x[:5])                        # front to rear
    np.testing.assert_allclose(axle[order], _hand_tyre_loads(), rtol=1e-9)
    # Table 1: 9060 + 29006 + 24460 kg of bodies, 4 x 445 + 6 x 890 kg of axle sets, g = 9.80
    assert W.sum() == pytest.approx(69646 * 9.80, rel=1e-12)
    assert round(W.sum() / 1e3, 2) == 682.53


def test_static_convoy_deflection_within_20_percent_of_table_2(bridge, check):
    model, lanes = bridge
    lane = lanes["lane2"]
    # the loads enter through the lane's shape functions: a convoy wholly on the bridge puts
    # its full weight on it (sum of the vertical components of N is 1 for any s, e)
    fronts = np.array([lane.bridge_start + 400.0])
    F = check.convoy_load_vectors(model, lane, fronts)
    rigid_drop = np.array([model.free_dof_label(i)[1] == "uz" for i in range(model.ndof)], float)
    fz = float(F.toarray()[:, 0] @ rigid_drop)        # work of the loads on a unit rigid lift
    assert fz == pytest.approx(-5 * 69646 * 9.80, rel=1e-9)
    r = check.convoy_static(model, lane, step=5.0)
    assert abs(r.w / 0.2756 - 1) <= 0.20, f"static convoy deflection {r.w:.4f} m vs 0.2756 m"
    # the worst position is in the longer (475 m, Tsing Yi side) main span, as at point B
    assert 575.0 < r.x < 1050.0


@pytest.mark.parametrize("north, south", [("lane1", "lane4"), ("lane2", "lane5"), ("lane3", "lane6")])
def test_the_south_lanes_mirror_the_north_ones(bridge, north, south):
    """Lanes 4-6 (south carriageway, travel in -X) are the mirror images of lanes 1-3: a load
    at deck station x on a north lane deflects the north central girder as the same load at x
    on the mirrored south lane deflects the south one (the deck is symmetric about y = 0)."""
    model, lanes = bridge
    ln, ls = lanes[north], lanes[south]
    assert ls.direction == -1 and ls.length == pytest.approx(ln.length)
    x = 351.0                                   # point A's station
    u = {}
    for name, lane, s in ((north, ln, ln.bridge_start + x), (south, ls, ls.bridge_end - x)):
        dofs, N, _, _ = lane.shape(np.array([s]), np.array([lane.offset]))
        f = np.zeros(model.ndof)
        ok = dofs[0] >= 0
        np.add.at(f, dofs[0][ok], -1.0e5 * N[0][ok])
        u[name] = model.to_full(model.static(f))
    row_n, row_s = model.node_index("DNC060"), model.node_index("DSC060")
    w_n = u[north][model.full_dof(row_n, "uz")]
    w_s = u[south][model.full_dof(row_s, "uz")]
    assert w_n < 0 and w_s == pytest.approx(w_n, rel=1e-6)
    # and the other carriageway moves less
    assert abs(u[south][model.full_dof(row_n, "uz")]) < 0.5 * abs(w_s)
