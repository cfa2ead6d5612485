"""Write VTK files for ParaView: a bridge's mesh and mode shapes, or a run's displaced shape.

  vbgen export-vtk BRIDGE.yaml -o DIR [--modes N]   mesh.vtu, modes.pvd + mode_NNN.vtu
  vbgen export-vtk RUNDIR -o DIR                    mesh.vtu, displacement.pvd + displacement_NNNNN.vtu

RUNDIR is a folder of ``vbgen simulate`` whose scenario recorded the displacement field
(``outputs: {field: {every: 0.05}}``). Its bridge file is found from the run (response.nc, or
summary.json's scenario), or given by --bridge. Both write nodes.csv and elements.csv (the ids
behind the numeric indices of the cell and point data). DIR is checked before any work and
written whole or not at all; an earlier export there is replaced only with --overwrite
(docs/vtk-export.md).
"""

from __future__ import annotations


def add_arguments(parser) -> None:
    """Arguments of ``vbgen export-vtk``."""
    parser.add_argument("source", help="bridge YAML file, or a vbgen simulate output folder")
    parser.add_argument("-o", "--outdir", required=True, metavar="DIR", help="folder for the VTK files")
    parser.add_argument("--modes", type=int, default=10,
                        help="number of mode shapes of a bridge file (default 10; 0: the mesh only)")
    parser.add_argument("--bridge", metavar="BRIDGE.yaml", default=None,
                        help="the bridge file of RUNDIR's run (default: found from the run)")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace DIR if it holds an earlier vbgen export-vtk")


def run(args) -> int:
    """Write the files; return 0."""
    from pathlib import Path

    from ..errors import InputError, Problem
    from ..outdir import check, write_run

    source = Path(args.source)
    if not source.exists():
        raise InputError(Problem("command line", None, "SOURCE", f"{args.source!r} does not exist",
                                 "give a bridge YAML file or a vbgen simulate output folder"))
    if args.modes < 0:
        raise InputError(Problem("command line", None, "--modes",
                                 f"--modes must be 0 or more, got {args.modes}",
                                 "give the number of mode shapes, e.g. --modes 10"))
    # before any work: a bad DIR is known at once
    check(args.outdir, "-o", "export-vtk", source=args.source, overwrite=args.overwrite)
    if source.is_dir():
        write, what = _run_writer(source, args.bridge)
    else:
        write, what = _bridge_writer(source, args.modes)
    paths = write_run(args.outdir, "export-vtk", write, source=args.source,
                      overwrite=args.overwrite, option="-o")
    print(f"vbgen export-vtk: {what}; wrote {len(paths)} files to {args.outdir}")
    return 0


def _bridge_writer(path, n_modes: int):
    """(writer of the folder, description) for a bridge file: its mesh and lowest modes."""
    from ..bridge import load_bridge
    from ..bridge.vtk import write_mesh, write_modes

    model = load_bridge(path)
    modes = model.modal(min(n_modes, model.ndof)) if n_modes else None

    def write(folder):
        paths = write_mesh(model, folder)
        if modes is not None:
            paths += write_modes(model, modes, folder)
        return paths

    n = len(modes.omega) if modes is not None else 0
    return write, f"bridge {model.name}: {model.n_nodes} nodes, {len(model.elements)} elements, {n} modes"


def _run_writer(rundir, bridge_arg):
    """(writer of the folder, description) for a run folder: its mesh and displacement series."""
    import numpy as np

    from ..bridge import load_bridge
    from ..bridge.vtk import write_mesh, write_series
    from ..study.field_read import bridge_file_of_run, check_same_nodes, read_field

    times, disp, rot, node_ids, xyz, attrs = read_field(rundir)
    bridge_path = bridge_file_of_run(rundir, attrs, bridge_arg)
    model = load_bridge(bridge_path)
    check_same_nodes(model, node_ids, xyz, bridge_path, rundir)

    def write(folder):
        return write_mesh(model, folder) + write_series(model, times, disp, rot, folder)

    peak = float(np.nanmax(np.abs(disp))) if disp.size else 0.0
    return write, (f"run {rundir}: {len(times)} displaced shapes of {len(node_ids)} nodes "
                   f"(bridge {bridge_path}, largest |u| {peak:.4g} m)")
