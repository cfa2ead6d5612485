"""Outputs of every body DOF (the ones constraints eliminate included) and body points whose
``at`` is in the vehicle frame, as every ``at`` of a vehicle file.

References, written here by hand from the vehicle geometry:

* tractor with two trailers (vehicles/tractor_trailer.yaml, Guo & Xu 2001): the pivots share
  the vertical displacement of their point. A point at x from a body's CG moves by z − x·pitch
  (docs/conventions.md), so the fifth wheel at x = −L8 (tractor CG at 0, trailer-1 CG at
  −(L8 + L9)) gives z_t + L8·θ_t = z_1 − L9·θ_1, i.e. θ_1 = (z_1 − z_t − L8·θ_t)/L9, and the
  hitch at L10 behind the trailer-1 CG, L11 ahead of the trailer-2 CG, gives
  θ_2 = (z_2 − z_1 − L10·θ_1)/L11 (the paper's eqs. 21–22);
* a half car with a cab whose two DOFs are both eliminated (a z pivot on the body and a tie
  cab.pitch = body.pitch): the cab moves with the body, so a point of the cab moves as the
  point of the body at the same place, z_b − x·θ_b, whatever the cab's CG.
"""

from __future__ import annotations

import re
import warnings
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import vbgen
from vbgen.errors import InputError
from vbgen.coupled.coupling import MatrixVehicle, elimination
from vbgen.study.netcdf import dof_history
from vbgen.study.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
TRUCK = ROOT / "examples" / "truck_3d_beam"
SM = ROOT / "examples" / "sprung_mass_beam"

#: Table 1 of Guo & Xu (2001), m (vehicles/tractor_trailer.yaml); L9 is overridden below.
L8, L10, L11 = 2.4, 3.36, 5.055
L9 = 1.8


def quiet(fn, *a, **k):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return fn(*a, **k)


def truck_scenario(outputs: dict, time: float = 0.3) -> dict:
    """The shipped truck example, shortened, with L9 overridden (so the CGs and T of the run
    are those of the scenario's parameters, not the defaults) and the given outputs."""
    return {"bridge": "../ss_beam_3d/bridge.yaml",
            "vehicles": [{"name": "truck1", "module": "vbgen_generated.tractor_trailer",
                          "lane": "lane1", "start": 20.0, "speed_kmh": 60,
                          "parameters": {"L9": L9}}],
            "roughness": {"psd": "iso8608", "class": "A", "length": 256, "points": 4096,
                          "seed": 7},
            "end": {"time": time}, "static_run": False, "outputs": outputs}


@pytest.fixture(scope="module")
def truck_run():
    xt1 = -(L8 + L9)                      # trailer-1 CG (x) at the overridden L9
    outputs = {
        "bridge": [{"name": "midspan", "node": 10, "dof": "uz"}],
        "vehicle": {"name": "truck1", "dof": ["tractor.z", "trailer1.pitch", "trailer2.pitch"]},
        "body_points": [
            # the same point twice: vehicle frame (tractor CG at [0, 0, 1.0]) and from the CG
            {"name": "seat_at", "vehicle": "truck1", "body": "tractor", "at": [0.8, 0.5, 1.9]},
            {"name": "seat_off", "vehicle": "truck1", "body": "tractor",
             "offset_from_cg": [0.8, 0.5, 0.9]},
            # along x the height counts: a_x = z·pitch (the tractor has no x, no yaw)
            {"name": "seat_at_x", "vehicle": "truck1", "body": "tractor", "at": [0.8, 0.5, 1.9],
             "axis": "x"},
            {"name": "seat_off_x", "vehicle": "truck1", "body": "tractor",
             "offset_from_cg": [0.8, 0.5, 0.9], "axis": "x"},
            # on trailer 1, whose pitch the fifth wheel eliminates: 6 m behind its CG, right side
            {"name": "trailer_tail", "vehicle": "truck1", "body": "trailer1",
             "at": [xt1 - 6.0, -1.0, 2.5]},
            {"name": "trailer_tail_x", "vehicle": "truck1", "body": "trailer1",
             "at": [xt1 - 6.0, -1.0, 2.5], "axis": "x"},
        ]}
    return quiet(vbgen.simulate, truck_scenario(outputs), base_dir=TRUCK, progress=False)


def _dof(ds, var, name, vehicle="truck1"):
    """One DOF's history from ``var`` (vehicle_displacement, ...) or, for a rotation, from
    its rotational companion (vehicle_rotation, ...; docs/netcdf.md)."""
    return dof_history(ds, var.split("_", 1)[1], f"{vehicle}/{name}")


def test_eliminated_pitch_equals_the_pivot_relation(truck_run):
    ds = truck_run.dataset
    tr = [str(v) for v in ds["vehicle_dof"].values]
    rot = [str(v) for v in ds["vehicle_rotation_dof"].values]
    kinds = dict(zip(tr + rot, (str(k) for k in np.concatenate(
        [ds["vehicle_dof_kind"].values, ds["vehicle_rotation_dof_kind"].values]))))
    assert kinds["truck1/trailer1.pitch"] == kinds["truck1/trailer2.pitch"] == "constrained"
    assert kinds["truck1/tractor.pitch"] == "independent"
    assert len(tr + rot) == 19          # 17 independent + the 2 pitches the pivots eliminate
    import vbgen_generated.tractor_trailer as tt
    # recorded DOFs come first, then the eliminated ones; translations and rotations apart
    full = [f"truck1/{d}" for d in tt.DOF_NAMES] + ["truck1/trailer1.pitch",
                                                     "truck1/trailer2.pitch"]
    assert tr == [d for d in full if d.split(".")[-1] not in ("roll", "pitch", "yaw")]
    assert rot == [d for d in full if d.split(".")[-1] in ("roll", "pitch", "yaw")]
    for var in ("vehicle_displacement", "vehicle_velocity", "vehicle_acceleration"):
        zt, tt = _dof(ds, var, "tractor.z"), _dof(ds, var, "tractor.pitch")
        z1, z2 = _dof(ds, var, "trailer1.z"), _dof(ds, var, "trailer2.z")
        th1 = (z1 - zt - L8 * tt) / L9
        th2 = (z2 - z1 - L10 * th1) / L11
        scale = np.max(np.abs(th1))
        assert scale > 0
        np.testing.assert_allclose(_dof(ds, var, "trailer1.pitch"), th1, rtol=0, atol=1e-10 * scale)
        np.testing.assert_allclose(_dof(ds, var, "trailer2.pitch"), th2, rtol=0,
                                   atol=1e-10 * np.max(np.abs(th2)))
    out = truck_run.summary["outputs"]
    th1 = (_dof(ds, "vehicle_displacement", "trailer1.z") - _dof(ds, "vehicle_displacement", "tractor.z")
           - L8 * _dof(ds, "vehicle_displacement", "tractor.pitch")) / L9
    assert out["truck1/trailer1.pitch"]["max_abs"] == pytest.approx(np.max(np.abs(th1)), rel=1e-9)
    assert out["truck1/trailer1.pitch"]["unit"] == "rad"
    assert out["truck1/trailer1.pitch.acceleration"]["unit"] == "rad/s²"


def test_body_point_in_vehicle_frame_equals_offset_from_cg(truck_run):
    ds = truck_run.dataset
    for var in ("point_displacement", "point_acceleration"):
        a = ds[var].sel(body_point="seat_at").values
        b = ds[var].sel(body_point="seat_off").values
        assert np.max(np.abs(a)) > 0
        np.testing.assert_allclose(a, b, rtol=1e-13, atol=0)
        # by hand: z + y·roll − x·pitch with the tractor's offset (0.8, 0.5)
        dvar = var.replace("point", "vehicle")
        hand = (_dof(ds, dvar, "tractor.z") + 0.5 * _dof(ds, dvar, "tractor.roll")
                - 0.8 * _dof(ds, dvar, "tractor.pitch"))
        np.testing.assert_allclose(a, hand, rtol=1e-12, atol=1e-15)
        ax = ds[var].sel(body_point="seat_at_x").values
        np.testing.assert_allclose(ax, ds[var].sel(body_point="seat_off_x").values, rtol=1e-13)
        np.testing.assert_allclose(ax, 0.9 * _dof(ds, dvar, "tractor.pitch"), rtol=1e-12)
    # the body CGs of the run are in the dataset, at the scenario's parameters
    cg = ds["body_cg"].sel(body="truck1/trailer1").values
    np.testing.assert_allclose(cg, [-(L8 + L9), 0.0, 1.5], rtol=1e-15)


def test_point_on_a_body_with_an_eliminated_pitch(truck_run):
    """6 m behind the trailer-1 CG, 1 m right: z_1 − y·… with the hand θ_1 of the pivot."""
    ds = truck_run.dataset
    for var in ("point_displacement", "point_acceleration"):
        dvar = var.replace("point", "vehicle")
        zt, tt = _dof(ds, dvar, "tractor.z"), _dof(ds, dvar, "tractor.pitch")
        z1, r1 = _dof(ds, dvar, "trailer1.z"), _dof(ds, dvar, "trailer1.roll")
        th1 = (z1 - zt - L8 * tt) / L9
        hand = z1 + (-1.0) * r1 - (-6.0) * th1
        got = ds[var].sel(body_point="trailer_tail").values
        np.testing.assert_allclose(got, hand, rtol=0, atol=1e-10 * np.max(np.abs(hand)))
        # along x: z·pitch − y·yaw, the body has no yaw and no x; the lever z = 2.5 − 1.5
        got_x = ds[var].sel(body_point="trailer_tail_x").values
        np.testing.assert_allclose(got_x, 1.0 * th1, rtol=0, atol=1e-10 * np.max(np.abs(th1)))
    # the comfort functions on the dataset agree with the scenario's body points
    from vbgen.study import comfort
    _, a = comfort.body_point_acceleration(ds, "trailer1", at=(-(L8 + L9) - 6.0, -1.0, 2.5))
    np.testing.assert_allclose(a, ds["point_acceleration"].sel(body_point="trailer_tail").values,
                               rtol=1e-12, atol=1e-14)
    _, a = comfort.body_point_acceleration(ds, "tractor", at=(0.8, 0.5, 1.9))
    _, b = comfort.body_point_acceleration(ds, "tractor", offset_from_cg=(0.8, 0.5, 0.9))
    np.testing.assert_allclose(a, ds["point_acceleration"].sel(body_point="seat_at").values,
                               rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(a, b, rtol=1e-13, atol=0)


def test_results_with_body_outputs_write_and_read_back(truck_run, tmp_path):
    import xarray as xr
    truck_run.write(tmp_path)
    with xr.open_dataset(tmp_path / "response.nc", engine="h5netcdf") as back:
        np.testing.assert_array_equal(back["body_cg"].values, truck_run.dataset["body_cg"].values)
        assert "truck1/trailer1.pitch" in [str(v) for v in back["vehicle_rotation_dof"].values]


# -- the generated module's new entries -------------------------------------------------------

def test_generated_elimination_matrix_and_cgs_follow_the_parameters():
    import vbgen_generated.tractor_trailer as tt
    p = tt.PARAM_DEFAULTS.copy()
    p[tt.PARAM_NAMES.index("L9")] = L9
    T = tt.elimination_matrix(p)
    assert T.shape == (tt.NFULL, tt.NV)
    full, ind = tt.FULL_DOF_NAMES.index, tt.DOF_NAMES.index
    row = T[full("trailer1.pitch")]
    expected = np.zeros(tt.NV)
    expected[ind("trailer1.z")] = 1.0 / L9
    expected[ind("tractor.z")] = -1.0 / L9
    expected[ind("tractor.pitch")] = -L8 / L9
    np.testing.assert_allclose(row, expected, rtol=1e-13, atol=1e-15)
    for d in tt.DOF_NAMES:          # an independent DOF is itself
        np.testing.assert_array_equal(T[full(d)], np.eye(tt.NV)[ind(d)])
    cg = dict(zip(tt.BODY_NAMES, tt.body_cgs(p)))
    np.testing.assert_allclose(cg["trailer1"], [-(L8 + L9), 0.0, 1.5], rtol=1e-15)
    np.testing.assert_allclose(cg["trailer2"], [-(L8 + L9 + L10 + L11), 0.0, 1.5], rtol=1e-15)
    np.testing.assert_allclose(tt.body_cgs(), tt.BODY_CG, rtol=1e-14, atol=0)
    assert tt.BODY_CG[tt.BODY_NAMES.index("trailer1"), 0] == pytest.approx(-(2.4 + 1.64))


def test_matrix_vehicles_and_old_modules():
    force = MatrixVehicle.moving_force(1e4)
    names, T = elimination(force, force.PARAM_DEFAULTS)
    assert names == () and T.shape == (0, 0) and force.body_cgs().shape == (0, 3)
    mv = MatrixVehicle("m", [[1.0]], [[0.0]], [[1.0]], [[-1.0]], [[0.0]], [[1.0]], [[0.0]],
                       [0.0], [9.81], [0.0], dof_names=["box.z"], body_cg={"box": (0, 0, 1)})
    np.testing.assert_array_equal(elimination(mv, None)[1], np.eye(1))
    np.testing.assert_array_equal(mv.body_cgs(), [[0.0, 0.0, 1.0]])
    # a module of an older vbgen: fine without constraints, a clear error with them
    old = SimpleNamespace(__name__="old_car", DOF_NAMES=("b.z",), FULL_DOF_NAMES=("b.z",))
    np.testing.assert_array_equal(elimination(old, None)[1], np.eye(1))
    old.FULL_DOF_NAMES = ("b.z", "c.z")
    with pytest.raises(ValueError, match="recompile"):
        elimination(old, None)


# -- a body whose DOFs are all eliminated -------------------------------------------------------

CAB_CAR = """\
# Half car with a cab tied rigidly to the body: a z pivot at the front of the cab and a tie of
# the pitches eliminate both cab DOFs. Frame x forward, y left, z up, origin under the body CG.
name: cab_car
parameters:
  ms: 1500
  Jyy: 2160
  mc: 300
  Jc: 150
  xc: 0.3        # m, cab CG ahead of the body CG
  a: 1.2
  b: 1.5
bodies:
  - {name: body,  mass: ms, inertia: {Jyy: Jyy}, cg: [0, 0, 0.55], dofs: [z, pitch]}
  - {name: cab,   mass: mc, inertia: {Jyy: Jc}, cg: [xc, 0, 1.3], dofs: [z, pitch]}
  - {name: front, mass: 80, cg: [a, 0, 0.3], dofs: [z]}
  - {name: rear,  mass: 90, cg: [-b, 0, 0.3], dofs: [z]}
contacts:
  - {name: patch_front, at: [a, 0]}
  - {name: patch_rear, at: [-b, 0]}
spring_dampers:
  - {name: susp_front, k: 70000, c: 5000, ends: [{body: body, at: [a, 0, 0.3]}, front]}
  - {name: susp_rear,  k: 76000, c: 5000, ends: [{body: body, at: [-b, 0, 0.3]}, rear]}
springs:
  - {name: tyre_front, k: 400000, ends: [front, patch_front]}
  - {name: tyre_rear,  k: 400000, ends: [rear, patch_rear]}
constraints:
  - {pivot: cab_mount, bodies: [body, cab], at: [1.0, 0, 1.2], directions: [z]}
  - {linear: cab_tilt, terms: {cab.pitch: 1, body.pitch: -1}}
keep_dofs: [body.z, body.pitch, front.z, rear.z]
"""


@pytest.fixture(scope="module")
def cab_module(tmp_path_factory):
    """The cab car compiled into a folder of its own, loaded as a scenario loads
    ``module: {name: cab_car, path: FOLDER}`` (verified before import)."""
    from vbgen.study.modules import load_verified
    from vbgen.vehicle.compiler import compile_file

    root = tmp_path_factory.mktemp("cabcar")
    (root / "cab_car.yaml").write_text(CAB_CAR)
    text = compile_file(root / "cab_car.yaml").text
    (root / "cab_car.py").write_text(text)
    module = load_verified("cab_car", root / "cab_car.py", text)
    module.FOLDER = root
    yield module


def test_point_on_a_body_whose_dofs_are_all_eliminated(cab_module):
    assert set(cab_module.FULL_DOF_NAMES) - set(cab_module.DOF_NAMES) == {"cab.z", "cab.pitch"}
    xc = 0.4                                 # the cab CG moved by a scenario parameter
    sc = {"bridge": "bridge.yaml",
          "vehicles": [{"name": "car", "module": {"name": "cab_car", "path": str(cab_module.FOLDER)},
                        "lane": "lane1",
                        "start": 5.0, "speed_kmh": 80, "parameters": {"xc": xc}}],
          "roughness": {"psd": "iso8608", "class": "B", "seed": 3},
          "integrator": {"method": "wilson", "dt": 0.002}, "end": {"time": 0.4},
          "static_run": False,
          "outputs": {"vehicle": {"name": "car"},   # no dof: every body DOF
                      "body_points": [
                          {"name": "on_cab", "vehicle": "car", "body": "cab", "at": [1.5, 0, 1.6]},
                          {"name": "on_cab_off", "vehicle": "car", "body": "cab",
                           "offset_from_cg": [1.5 - xc, 0, 0.3]},
                          {"name": "on_body", "vehicle": "car", "body": "body",
                           "at": [1.5, 0, 1.6]}]}}
    res = quiet(vbgen.simulate, sc, base_dir=SM, progress=False)
    ds = res.dataset
    zb = _dof(ds, "vehicle_displacement", "body.z", "car")
    tb = _dof(ds, "vehicle_displacement", "body.pitch", "car")
    assert np.max(np.abs(tb)) > 0
    # the cab moves with the body: its CG by z_b − xc·θ_b, its pitch is the body's
    np.testing.assert_allclose(_dof(ds, "vehicle_displacement", "cab.z", "car"),
                               zb - xc * tb, rtol=0, atol=1e-12 * np.max(np.abs(zb)))
    np.testing.assert_allclose(_dof(ds, "vehicle_displacement", "cab.pitch", "car"),
                               tb, rtol=0, atol=1e-12 * np.max(np.abs(tb)))
    hand = zb - 1.5 * tb
    scale = np.max(np.abs(hand))
    for name in ("on_cab", "on_cab_off", "on_body"):
        np.testing.assert_allclose(ds["point_displacement"].sel(body_point=name).values, hand,
                                   rtol=0, atol=1e-12 * scale)
    assert {"car/cab.z", "car/cab.pitch", "car/body.z"} <= {
        k for k in res.summary["outputs"] if not k.endswith(".acceleration")}


# -- what a bad body point reports ----------------------------------------------------------------

def _write_truck(tmp_path, body_points: str) -> Path:
    text = f"""\
bridge: {TRUCK.parent / 'ss_beam_3d' / 'bridge.yaml'}
vehicles:
  - {{name: truck1, module: vbgen_generated.tractor_trailer, lane: lane1, start: 20.0,
     speed_kmh: 60}}
end: {{time: 0.1}}
outputs:
  body_points:
{body_points}"""
    path = tmp_path / "scenario.yaml"
    path.write_text(text)
    return path


def test_both_or_neither_position_refused_with_file_and_line(tmp_path):
    path = _write_truck(tmp_path, """\
    - {name: seat, vehicle: truck1, body: tractor, at: [0.8, 0.5, 1.9]}
    - {name: both, vehicle: truck1, body: tractor, at: [0.8, 0.5, 1.9],
       offset_from_cg: [0.8, 0.5, 0.9]}
    - {name: neither, vehicle: truck1, body: tractor}
    - {name: bad, vehicle: truck1, body: tractr, at: [1, 2]}
""")
    lines = path.read_text().splitlines()
    line_of = {name: next(i + 1 for i, text in enumerate(lines) if f"name: {name}," in text)
               for name in ("both", "neither", "bad")}
    with pytest.raises(InputError) as exc:
        load_scenario(path)
    msgs = [str(p) for p in exc.value.problems]
    assert all("Fix:" in m and "scenario.yaml:" in m for m in msgs), msgs
    both = [m for m in msgs if "'both'" in m]
    assert len(both) == 1 and "offset_from_cg" in both[0] and "vehicle frame" in both[0]
    assert f"scenario.yaml:{line_of['both'] + 1}:" in both[0]     # the offset_from_cg key line
    assert "[outputs.body_points[1].offset_from_cg]" in both[0]
    neither = [m for m in msgs if "'neither'" in m]
    assert len(neither) == 1 and "no position" in neither[0]
    assert f"scenario.yaml:{line_of['neither']}:" in neither[0]
    assert "[outputs.body_points[2]]" in neither[0]
    assert any("body_points[3].at" in m and "3 numbers" in m for m in msgs)
    assert any("body_points[3].body" in m and "tractor" in m for m in msgs)
    assert not any("'seat'" in m or "body_points[0]" in m for m in msgs)
    assert len(msgs) == 4


def test_unknown_dof_and_key_refused(tmp_path):
    path = _write_truck(tmp_path, """\
    - {name: seat, vehicle: truck1, body: tractor, at: [0.8, 0.5, 1.9], offset: [1, 0, 0]}
  vehicle: {name: truck1, dof: [trailer1.pitch, trailer1.yaw]}
""")
    with pytest.raises(InputError) as exc:
        load_scenario(path)
    msgs = [str(p) for p in exc.value.problems]
    assert any("unknown key 'offset'" in m and "offset_from_cg" in m for m in msgs), msgs
    yaw = [m for m in msgs if "trailer1.yaw" in m]
    assert len(yaw) == 1 and "trailer1.pitch" in yaw[0]      # the list names eliminated DOFs
    assert len(msgs) == 2


def test_sweep_comfort_point_takes_exactly_one_position(tmp_path):
    from vbgen.study import sweep as sw

    def load(points: str):
        path = tmp_path / "sweep.yaml"
        path.write_text(f"scenario: {SM / 'scenario.yaml'}\naxes:\n  speeds_kmh: [90]\n"
                        f"comfort:\n{points}")
        return sw.load_sweep(path)

    spec = load("  - {name: m, body: mass, at: [0.0, 0.0, 1.0]}\n"
                "  - {name: n, body: mass, offset_from_cg: [0.0, 0.0, 0.0]}\n")
    assert spec.comfort[0].at == (0.0, 0.0, 1.0) and spec.comfort[0].offset_from_cg is None
    assert spec.comfort[1].offset_from_cg == (0.0, 0.0, 0.0) and spec.comfort[1].at is None
    with pytest.raises(InputError) as exc:
        load("  - {name: m, body: mass}\n"
             "  - {name: n, body: mass, at: [0, 0, 1], offset_from_cg: [0, 0, 0]}\n")
    msgs = [str(p) for p in exc.value.problems]
    assert len(msgs) == 2, msgs
    assert re.search(r"sweep\.yaml:5: .*no position", msgs[0]) and "Fix:" in msgs[0]
    assert re.search(r"sweep\.yaml:6: .*both 'at' and 'offset_from_cg'", msgs[1])
