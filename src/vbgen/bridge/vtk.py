"""VTK files of a bridge for ParaView: the mesh, its mode shapes, a displaced shape over time.

The files are VTK XML unstructured grids (``.vtu``, written by meshio) and ParaView
collections (``.pvd``, plain XML written here: meshio has no writer for them), so a mode
series or a time series opens as one item that ParaView steps through (docs/vtk-export.md).

* Points are the bridge's nodes (coordinates in m, global axes of docs/conventions.md).
* Cells: one ``line`` per element of the element table (beams, trusses, cables, two-node
  springs) and per rigid link (master → slave); one ``vertex`` per ground spring and lumped
  mass. An imported (Matrix Market) model has no elements: every node is a ``vertex``. Cell
  data: ``element_index`` (row of the element table, -1 for links and vertices), ``cell_type``
  (:data:`CELL_TYPES`), ``deck`` (0/1), ``length`` (m) and the section properties ``A``,
  ``Iy``, ``Iz``, ``J``, ``E``, ``mass_per_length``, ``tension`` (NaN where the element has
  none: springs, links, vertices). Names (ids) go to ``nodes.csv`` and ``elements.csv``, since
  VTK data arrays hold numbers only.
* Point data of the mesh: ``node_index`` (row of nodes.csv), ``deck`` (0/1), ``slave`` (1 for a
  rigid-link slave), ``fixed`` (bit d set when full DOF d of ux uy uz rx ry rz is held: a support
  or a rotation no element restrains).
* A displacement field (a mode shape or a recorded state) is given over the free DOFs or per
  node; over the free DOFs it is mapped to the nodes by ``u_full = T u`` (supports give zero,
  a rigid-link slave its master's rigid motion) and written as two point-data arrays of three
  components: ``displacement`` (ux, uy, uz) and ``rotation`` (rx, ry, rz).
"""

from __future__ import annotations

from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from ..atomic import write_atomic

__all__ = ["CELL_TYPES", "SECTION_ARRAYS", "bridge_mesh", "nodal_fields", "write_mesh", "write_vtu",
           "write_modes", "write_series", "write_pvd", "mode_signs"]

#: ``cell_type`` codes of the cell data.
CELL_TYPES = {"beam": 0, "truss": 1, "cable": 2, "spring": 3, "rigid_link": 4,
              "ground_spring": 5, "mass": 6, "node": 7}
#: Cell-data arrays of section properties: name in the file → key of ``ElementTable.props``.
SECTION_ARRAYS = {"A": "A", "Iy": "Iy", "Iz": "Iz", "J": "J", "E": "E",
                  "mass_per_length": "m", "tension": "tension"}


def _cells(model) -> tuple[list[tuple[str, np.ndarray]], dict[str, list[np.ndarray]], list[list]]:
    """(cell blocks, cell data per block, rows of elements.csv) of ``model``."""
    els = model.elements
    spec = model.spec
    links = list(getattr(spec, "rigid_links", []) or []) if spec is not None else []
    lines = [np.asarray(els.nodes, np.int64).reshape(-1, 2)]
    kinds = [np.array([CELL_TYPES[str(k)] for k in els.kind], np.int64)]
    index = [np.arange(len(els), dtype=np.int64)]
    rows = [[i, els.ids[i], str(els.kind[i]), str(els.section[i] or ""),
             model.nodes.ids[els.nodes[i, 0]], model.nodes.ids[els.nodes[i, 1]]]
            for i in range(len(els))]
    if links:
        pairs = np.array([[model.node_index(m), model.node_index(s)] for m, s, _ in links], np.int64)
        lines.append(pairs)
        kinds.append(np.full(len(links), CELL_TYPES["rigid_link"], np.int64))
        index.append(np.full(len(links), -1, np.int64))
        rows += [[-1, f"rigid_links[{k}]", "rigid_link", "", m, s] for k, (m, s, _) in enumerate(links)]
    points: list[tuple[int, str]] = []
    if spec is not None:
        points += [(model.node_index(n), "ground_spring") for n, *_ in spec.ground_springs]
        points += [(model.node_index(n), "mass") for n, *_ in spec.masses]
    if not len(els) and not links and not points:
        points = [(r, "node") for r in range(model.n_nodes)]   # an imported model: nodes only
    rows += [[-1, f"{kind}@{model.nodes.ids[r]}", kind, "", model.nodes.ids[r], ""] for r, kind in points]
    line_cells = np.concatenate(lines)
    blocks = [("line", line_cells)] if len(line_cells) else []
    n_line = len(line_cells)
    if points:
        blocks.append(("vertex", np.array([[r] for r, _ in points], np.int64)))
    kind_all = np.concatenate(kinds + [np.array([CELL_TYPES[k] for _, k in points], np.int64)])
    index_all = np.concatenate(index + [np.full(len(points), -1, np.int64)])
    ne = len(els)
    n_all = len(kind_all)

    def per_cell(values_of_elements, dtype=float, fill=np.nan):
        out = np.full(n_all, fill, dtype=dtype)
        out[:ne] = values_of_elements
        return out

    data = {"element_index": index_all, "cell_type": kind_all,
            "deck": per_cell(np.asarray(els.deck, np.int64), np.int64, 0),
            "length": per_cell(els.length)}
    structural = np.isin(els.kind, ("beam", "truss", "cable"))
    for name, key in SECTION_ARRAYS.items():
        vals = np.asarray(els.props.get(key, np.full(ne, np.nan)), float)
        data[name] = per_cell(np.where(structural, vals, np.nan))
    split = [n_line] if points and n_line else []
    cell_data = {k: [b for b in np.split(v, split) if len(b)] for k, v in data.items()}
    return blocks, cell_data, rows


def _point_data(model) -> dict[str, np.ndarray]:
    """The mesh's point data: node index, deck flag, rigid-link slave flag, fixed-DOF bits."""
    n = model.n_nodes
    deck = np.zeros(n, np.int64)
    deck[model.deck_nodes] = 1
    slave = np.zeros(n, np.int64)
    spec = model.spec
    for _, s, _ in (getattr(spec, "rigid_links", []) or []) if spec is not None else []:
        slave[model.node_index(s)] = 1
    held = (np.diff(model.T.tocsr().indptr) == 0).reshape(n, 6)   # a DOF no free DOF moves
    fixed = (held * (1 << np.arange(6))).sum(axis=1).astype(np.int64)
    return {"node_index": np.arange(n, dtype=np.int64), "deck": deck, "slave": slave,
            "fixed": fixed}


def bridge_mesh(model, point_data: dict | None = None):
    """A ``meshio.Mesh`` of ``model`` (points, cells, cell data and point data as the module
    docstring says), with extra ``point_data`` arrays added."""
    import meshio

    blocks, cell_data, _ = _cells(model)
    pd = _point_data(model)
    pd.update(point_data or {})
    return meshio.Mesh(np.asarray(model.nodes.xyz, float), blocks, point_data=pd,
                       cell_data=cell_data)


def _with(base, point_data: dict):
    """``base`` (a mesh of :func:`bridge_mesh`) with more point data: the cells are made once
    per series, not once per file."""
    import meshio

    return meshio.Mesh(base.points, base.cells, point_data={**base.point_data, **point_data},
                       cell_data=base.cell_data)


def write_vtu(path, mesh, field_data: dict[str, float] | None = None) -> Path:
    """Write ``mesh`` as the VTK XML file ``path`` (binary, zlib), with ``field_data`` (name →
    number) as the grid's FieldData.

    meshio 5.3 reads FieldData but its writer leaves ``mesh.field_data`` out, so the numbers
    are added here as ASCII arrays after the grid's opening tag, where VTK expects them.
    """
    import meshio

    path = Path(path)
    meshio.write(path, mesh, file_format="vtu")
    if field_data:
        arrays = "".join(f'<DataArray type="Float64" Name={quoteattr(str(k))} NumberOfTuples="1" '
                         f'format="ascii">{float(v)!r}</DataArray>' for k, v in field_data.items())
        text = path.read_text(encoding="utf-8")
        tag = "<UnstructuredGrid>"
        if tag not in text:   # the writer changed: fail loudly rather than drop the numbers
            raise RuntimeError(f"meshio wrote no {tag} in {path.name}")
        write_atomic(path, text.replace(tag, f"{tag}<FieldData>{arrays}</FieldData>", 1))
    return path


def nodal_fields(model, u_free: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Free-DOF values (ndof,) → (displacement (n, 3), rotation (n, 3)) at every node, by
    ``u_full = T u`` (a support 0, a rigid-link slave its master's rigid motion)."""
    full = np.asarray(model.to_full(np.asarray(u_free, float))).reshape(model.n_nodes, 6)
    return np.ascontiguousarray(full[:, :3]), np.ascontiguousarray(full[:, 3:])


def mode_signs(model, shapes: np.ndarray) -> np.ndarray:
    """+1 or −1 per mode (columns of ``shapes``, free DOFs) so that the largest translation of
    each written mode is positive: an eigen solver's sign is arbitrary, and two exports of one
    bridge should look the same."""
    full = np.asarray(model.to_full(np.asarray(shapes, float))).reshape(model.n_nodes, 6, -1)
    trans = full[:, :3, :].reshape(-1, full.shape[2])
    if not trans.size:
        return np.ones(full.shape[2])
    big = trans[np.argmax(np.abs(trans), axis=0), np.arange(trans.shape[1])]
    return np.where(big < 0, -1.0, 1.0)


def _csv(header: list[str], rows) -> str:
    """CSV text (the Matrix Market export's writer: ids with commas or quotes are quoted)."""
    from .mtx import _csv_text
    return _csv_text(header, rows)


def write_mesh(model, folder) -> list[Path]:
    """Write ``mesh.vtu``, ``nodes.csv`` (index, id, x, y, z) and ``elements.csv`` (index, id,
    type, section, node_i, node_j: the names the cell data's indices stand for) into
    ``folder``; returns the paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    _, _, rows = _cells(model)
    write_vtu(folder / "mesh.vtu", bridge_mesh(model))
    write_atomic(folder / "nodes.csv", _csv(["index", "id", "x", "y", "z"],
                                            ([r, nid, *map(repr, xyz)] for r, (nid, xyz) in
                                             enumerate(zip(model.nodes.ids, model.nodes.xyz.tolist())))))
    write_atomic(folder / "elements.csv", _csv(["index", "id", "type", "section", "node_i", "node_j"],
                                               rows))
    return [folder / "mesh.vtu", folder / "nodes.csv", folder / "elements.csv"]


def write_pvd(path, entries: list[tuple[float, str]], comments: list[str] | None = None) -> Path:
    """Write a ParaView collection ``path`` listing ``entries`` = (timestep, file name relative
    to the collection) in order; ``comments`` (one per entry, optional) go beside each line."""
    lines = ['<?xml version="1.0"?>',
             '<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">',
             "  <Collection>"]
    for k, (step, name) in enumerate(entries):
        note = f"  <!-- {comments[k]} -->" if comments else ""
        lines.append(f'    <DataSet timestep={quoteattr(repr(float(step)))} group="" part="0" '
                     f"file={quoteattr(str(name))}/>{note}")
    lines += ["  </Collection>", "</VTKFile>", ""]
    write_atomic(path, "\n".join(lines))
    return Path(path)


def write_modes(model, modes, folder) -> list[Path]:
    """Write one ``mode_NNN.vtu`` per mode of ``modes`` (a :class:`~vbgen.bridge.modal.ModalResult`)
    with point data ``displacement`` and ``rotation`` (the mass-normalised shape, φᵀMφ = 1,
    its largest translation positive: :func:`mode_signs`) and field data ``mode``,
    ``frequency_hz``, ``period_s``; ``modes.pvd`` with timestep = mode number; and
    ``modes.csv`` (mode, frequency, period, type, file). Returns the paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    shapes = np.asarray(modes.shapes, float) * mode_signs(model, modes.shapes)[None, :]
    freqs, periods = np.asarray(modes.frequencies), np.asarray(modes.periods)
    base = bridge_mesh(model)
    paths, entries, notes, rows = [], [], [], []
    width = max(3, len(str(shapes.shape[1])))
    for j in range(shapes.shape[1]):
        disp, rot = nodal_fields(model, shapes[:, j])
        name = f"mode_{j + 1:0{width}d}.vtu"
        mesh = _with(base, {"displacement": disp, "rotation": rot})
        write_vtu(folder / name, mesh, {"mode": j + 1, "frequency_hz": freqs[j],
                                        "period_s": periods[j]})
        paths.append(folder / name)
        entries.append((j + 1, name))
        notes.append(f"mode {j + 1}: {freqs[j]:.6g} Hz, {modes.types[j]}")
        rows.append([j + 1, repr(float(freqs[j])), repr(float(periods[j])), modes.types[j], name])
    paths.append(write_pvd(folder / "modes.pvd", entries, notes))
    write_atomic(folder / "modes.csv", _csv(["mode", "frequency_hz", "period_s", "type", "file"], rows))
    paths.append(folder / "modes.csv")
    return paths


def write_series(model, times: np.ndarray, displacement: np.ndarray, rotation: np.ndarray,
                 folder, stem: str = "displacement") -> list[Path]:
    """Write a time series: ``<stem>_NNNNN.vtu`` per time with point data ``displacement`` (m)
    and ``rotation`` (rad) from ``displacement``/``rotation`` (time, node, 3), field data
    ``time_s``, and ``<stem>.pvd`` with timestep = time (s). Returns the paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    times = np.asarray(times, float)
    width = max(5, len(str(len(times) - 1)))
    base = bridge_mesh(model)
    paths, entries = [], []
    for k, t in enumerate(times):
        name = f"{stem}_{k:0{width}d}.vtu"
        mesh = _with(base, {"displacement": np.ascontiguousarray(displacement[k], float),
                            "rotation": np.ascontiguousarray(rotation[k], float)})
        write_vtu(folder / name, mesh, {"time_s": t})
        paths.append(folder / name)
        entries.append((t, name))
    paths.append(write_pvd(folder / f"{stem}.pvd", entries))
    return paths
