"""VTK export of a bridge (vbgen.bridge.vtk): the files read back with meshio hold the model.

References, each independent of the writer: the bridge file's own text (read with a plain YAML
reader here: rigid links, supports, section areas); the mode shapes mapped to the nodes by a
mapping written in this test from the free-DOF labels (free DOF i is full DOF free_full[i]) and
the rigid-body motion of a link's slave, u_s = u_m + θ_m × (x_s − x_m), θ_s = θ_m; the
collection files parsed as XML.
"""

from __future__ import annotations

import csv
import xml.etree.ElementTree as ET
from pathlib import Path

import meshio
import numpy as np
import pytest
from ruamel.yaml import YAML

from vbgen.bridge import export_matrix_market, load_bridge
from vbgen.bridge.vtk import CELL_TYPES, write_mesh, write_modes, write_series

ROOT = Path(__file__).resolve().parents[2]
CABLE = ROOT / "examples" / "cable_stayed_small" / "bridge.yaml"
BEAM3D = ROOT / "examples" / "ss_beam_3d" / "bridge.yaml"
DIRS = ("ux", "uy", "uz", "rx", "ry", "rz")


@pytest.fixture(scope="module")
def cable():
    return load_bridge(CABLE)


@pytest.fixture(scope="module")
def cable_text():
    return YAML(typ="safe").load(CABLE.read_text(encoding="utf-8"))


def _row(model):
    return {str(i): r for r, i in enumerate(model.nodes.ids)}


def test_mesh_points_cells_and_data_are_the_model(cable, cable_text, tmp_path):
    write_mesh(cable, tmp_path)
    mesh = meshio.read(tmp_path / "mesh.vtu")
    assert np.array_equal(mesh.points, cable.nodes.xyz)           # exact: float64 written binary
    assert [c.type for c in mesh.cells] == ["line"]
    lines = mesh.cells[0].data
    ne = len(cable.elements)
    links = cable_text["rigid_links"]
    assert len(lines) == ne + len(links)
    assert np.array_equal(lines[:ne], cable.elements.nodes)
    row = _row(cable)
    want_links = np.array([[row[str(k["master"])], row[str(k["slave"])]] for k in links])
    assert np.array_equal(lines[ne:], want_links)
    cd = {k: v[0] for k, v in mesh.cell_data.items()}
    assert np.array_equal(cd["element_index"][:ne], np.arange(ne))
    assert np.all(cd["cell_type"][ne:] == CELL_TYPES["rigid_link"])
    kinds = {e["id"]: e["type"] for e in cable_text["elements"]}
    codes = np.array([CELL_TYPES[kinds[i.split(".")[0]]] for i in cable.elements.ids])
    assert np.array_equal(cd["cell_type"][:ne], codes)
    # section areas from the file's text; springs and links have none (NaN)
    areas = {name: s.get("A") for name, s in cable_text["sections"].items()}
    sec = {e["id"]: e.get("section") for e in cable_text["elements"]}
    for k, eid in enumerate(cable.elements.ids):
        s = sec[eid.split(".")[0]]
        if s is None:
            assert np.isnan(cd["A"][k])
        else:
            assert cd["A"][k] == pytest.approx(areas[s], rel=1e-15)
    assert np.all(np.isnan(cd["A"][ne:]))
    # supports: the bits of the fixed DOFs, from the file's text
    pd = mesh.point_data
    for sup in cable_text["supports"]:
        fix = DIRS if sup["fix"] == "all" else sup["fix"]
        bits = sum(1 << DIRS.index(d) for d in fix)
        for nid in sup.get("nodes", [sup.get("node")]):
            assert pd["fixed"][row[str(nid)]] == bits, nid
    assert set(np.nonzero(pd["slave"])[0]) == {row[str(k["slave"])] for k in links}
    # the csv files name what the indices stand for
    with open(tmp_path / "elements.csv", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["id"] for r in rows[:ne]] == list(cable.elements.ids)
    assert [(r["node_i"], r["node_j"]) for r in rows[ne:]] == [(str(k["master"]), str(k["slave"]))
                                                             for k in links]


def _independent_nodal(model, text, x):
    """Free-DOF vector → (n, 6) by the labels of the free DOFs and the rigid-link formula."""
    n = model.n_nodes
    out = np.zeros((n, 6))
    for i, full in enumerate(model.free_full):
        out[full // 6, full % 6] = x[i]
    row = _row(model)
    for link in text.get("rigid_links", []):
        m, s = row[str(link["master"])], row[str(link["slave"])]
        r = model.nodes.xyz[s] - model.nodes.xyz[m]
        out[s, :3] = out[m, :3] + np.cross(out[m, 3:], r)
        out[s, 3:] = out[m, 3:]
    return out


def test_mode_files_hold_the_modal_shapes_and_frequencies(cable, cable_text, tmp_path):
    modes = cable.modal(4)
    write_modes(cable, modes, tmp_path)
    root = ET.parse(tmp_path / "modes.pvd").getroot()
    sets = root.find("Collection").findall("DataSet")
    assert [float(d.get("timestep")) for d in sets] == [1.0, 2.0, 3.0, 4.0]
    for j, d in enumerate(sets):
        mesh = meshio.read(tmp_path / d.get("file"))
        ref = _independent_nodal(cable, cable_text, modes.shapes[:, j])
        got = np.hstack([mesh.point_data["displacement"], mesh.point_data["rotation"]])
        scale = np.abs(ref).max()
        sign = np.sign(np.sum(got * ref))               # an eigenvector's sign is arbitrary
        assert np.abs(got - sign * ref).max() <= 1e-12 * scale
        trans = got[:, :3].ravel()
        assert trans[np.argmax(np.abs(trans))] > 0        # the writer's sign rule
        assert mesh.field_data["frequency_hz"][0] == pytest.approx(modes.frequencies[j], rel=1e-15)
        assert mesh.field_data["mode"][0] == j + 1
    with open(tmp_path / "modes.csv", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert [r["file"] for r in rows] == [d.get("file") for d in sets]
    assert np.allclose([float(r["frequency_hz"]) for r in rows], modes.frequencies, rtol=1e-15)


def test_series_round_trip_and_collection_times(tmp_path):
    model = load_bridge(BEAM3D)
    rng = np.random.default_rng(3)
    times = np.array([0.0, 0.1, 0.30000000000000004, 1.25])
    d = rng.normal(size=(4, model.n_nodes, 3))
    r = rng.normal(size=(4, model.n_nodes, 3))
    write_series(model, times, d, r, tmp_path)
    sets = ET.parse(tmp_path / "displacement.pvd").getroot().find("Collection").findall("DataSet")
    assert [float(s.get("timestep")) for s in sets] == times.tolist()   # exact: repr round trip
    for k, s in enumerate(sets):
        mesh = meshio.read(tmp_path / s.get("file"))
        assert np.array_equal(mesh.point_data["displacement"], d[k])
        assert np.array_equal(mesh.point_data["rotation"], r[k])
        assert mesh.field_data["time_s"][0] == times[k]


def test_imported_model_is_written_as_vertices(tmp_path):
    model = load_bridge(BEAM3D)
    export_matrix_market(model, tmp_path / "mm")
    imported = load_bridge(tmp_path / "mm" / "bridge.yaml")
    write_mesh(imported, tmp_path / "vtk")
    mesh = meshio.read(tmp_path / "vtk" / "mesh.vtu")
    assert [c.type for c in mesh.cells] == ["vertex"]
    assert np.array_equal(mesh.cells[0].data[:, 0], np.arange(model.n_nodes))
    assert np.allclose(mesh.points, model.nodes.xyz, rtol=0, atol=1e-12)
