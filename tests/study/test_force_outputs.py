"""Scenario force outputs (src/vbgen/study/force_outputs.py, docs/section-forces.md) on a 3D
cable-stayed model: every kind in one run, its results where the docs say, and bad entries
refused with the file, the line and the nearest valid name."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import vbgen
from vbgen.errors import InputError
from vbgen.paths import find_shipped

BRIDGE = "examples/cable_stayed_small/bridge.yaml"


def _scenario(outputs: dict, **extra) -> dict:
    sc = {"bridge": str(find_shipped(BRIDGE)),
          "vehicles": [{"name": "f", "force": 2.0e5, "lane": "east", "start": 90.0, "speed": 25.0}],
          "integrator": {"method": "newmark", "dt": 0.02}, "end": {"time": 1.0},
          "outputs": outputs}
    sc.update(extra)
    return sc


def _run(outputs, **extra):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return vbgen.simulate(_scenario(outputs, **extra), progress=False)


def test_every_kind_of_force_output_in_one_run():
    res = _run({"sections": [{"name": "M", "lane": "east", "s": 160.0, "components": ["My", "Vz", "T"]}],
                "reactions": [{"name": "pier", "node": 1}],
                "members": [{"name": "stays", "type": "cable"}, {"name": "bearing", "element": "bearing1"}],
                "links": [{"name": "anchor", "slave": "D30R"}],
                "envelopes": [{"name": "deck", "lane": "east", "per_element": 1}]})
    s, ds = res.summary, res.dataset
    assert s["complete"]
    names = [str(n) for n in ds["force_output"].values]
    assert {"M.My", "M.Vz", "M.T", "pier.Fx", "pier.Fz", "pier.Mx"} <= set(names)
    n_cables = sum(1 for n in names if n.startswith("stays:"))
    assert n_cables > 10 and all(n.endswith(".N") for n in names if n.startswith("stays:"))
    assert {"anchor.Fx", "anchor.Mz"} <= set(names)
    for name in names:
        entry = s["outputs"][name]
        assert entry["dead"] == pytest.approx(float(ds["force_dead"].sel(force_output=name)))
        assert entry["max"] == pytest.approx(float(np.nanmax(ds["force"].sel(force_output=name))))
        assert f"{name}.static" in s["outputs"]
    # a stay's force is its tension plus the change: the dead value is near T0, the history moves
    assert all(s["outputs"][n]["dead"] > 0 for n in names if n.startswith("stays:"))
    env = s["envelopes"]["deck"]["components"]
    assert set(env) == {"uz", "My", "Vz"}
    assert ds["deck_max"].dims == ("deck_station", "deck_component")


@pytest.mark.parametrize("entry, where, nearest", [
    ({"sections": [{"name": "A", "element": "deck.400", "at": 0.5}]}, "element", "deck."),
    ({"sections": [{"name": "A", "line": "dek", "x": 10.0}]}, "line", "deck"),
    ({"sections": [{"name": "A", "lane": "eats", "s": 150.0}]}, "lane", "east"),
    ({"sections": [{"name": "A", "element": "deck.3", "at": 1.5}]}, "at", None),
    ({"sections": [{"name": "A", "element": "deck.3", "components": ["Mx"]}]}, "components", "My"),
    ({"sections": [{"name": "A", "element": "stay_T1s52R"}]}, "element", None),
    ({"reactions": [{"name": "R", "node": 7}]}, "node", None),
    ({"reactions": [{"name": "R", "node": 9999}]}, "node", "99"),
    ({"members": [{"name": "m", "type": "cabel"}]}, "type", "cable"),
    ({"members": [{"name": "m", "element": "deck.3"}]}, "element", None),
    ({"links": [{"name": "l", "slave": 7}]}, "slave", None),
    ({"envelopes": [{"name": "e", "line": "deck", "per_element": 0}]}, "per_element", None),
])
def test_a_bad_force_output_is_refused_with_its_place(entry, where, nearest):
    with pytest.raises(InputError) as exc:
        vbgen.simulate(_scenario(entry), progress=False)
    text = str(exc.value)
    assert where in text
    if nearest is not None:
        assert "nearest" in text and nearest in text


def test_the_names_an_envelope_may_not_take_are_the_names_a_run_writes():
    """force_outputs._RUN_NAMES (an envelope named like one of them would overwrite it in
    response.nc) holds every name a run writes besides the envelopes' own."""
    from vbgen.study.force_outputs import _RUN_NAMES
    res = _run({"bridge": [{"name": "mid", "node": 25, "dof": "uz"}],
                "sections": [{"name": "M", "lane": "east", "s": 160.0, "components": ["My"]}],
                "envelopes": [{"name": "deck", "lane": "east", "per_element": 1}]})
    ds = res.dataset
    names = set(map(str, ds.data_vars)) | set(map(str, ds.coords)) | set(map(str, ds.dims))
    written = {n for n in names if not n.startswith("deck_")}
    assert written <= _RUN_NAMES, written - _RUN_NAMES
