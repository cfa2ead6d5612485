"""Compute a bridge's natural modes: frequency, period, type and deck energy shares.

    vbgen modes BRIDGE.yaml [-n N] [-o/--outdir OUTDIR [--overwrite]]

Reads a bridge YAML file (element model or Matrix Market import), solves the lowest N modes
(shift-invert Lanczos) and classifies each by the deck's kinetic-energy shares as vertical,
lateral, torsional or longitudinal. ``-o OUTDIR`` also exports M and K as Matrix Market
files with the DOF map, nodes and deck nodes (and a bridge.yaml that reads them back), as one
folder written beside OUTDIR and renamed into place; an earlier export there is replaced only
with --overwrite (docs/scenario-format.md, "Output folders"). ``--export OUTDIR``, the older
spelling of ``-o``, is still accepted.
"""

from __future__ import annotations

import argparse


def add_arguments(parser) -> None:
    """Arguments of ``vbgen modes``."""
    parser.add_argument("bridge", help="bridge YAML file")
    parser.add_argument("-n", "--modes", type=int, default=10, help="number of modes (default 10)")
    parser.add_argument("-o", "--outdir", metavar="OUTDIR",
                        help="also export M, K (Matrix Market), the DOF map and nodes to OUTDIR")
    # the option's name before every command's output folder became -o/--outdir
    parser.add_argument("--export", dest="outdir", metavar="OUTDIR", help=argparse.SUPPRESS)
    parser.add_argument("--overwrite", action="store_true",
                        help="replace OUTDIR if it holds an earlier vbgen export")


def run(args) -> int:
    """Print the mode table; return 0."""
    import time

    from ..bridge.build import load_bridge
    from ..bridge.mtx import export_matrix_market
    from ..road.lanes import build_lanes

    from ..errors import InputError, Problem

    if args.modes < 1:
        raise InputError(Problem("command line", None, "-n", f"-n must be at least 1, got {args.modes}",
                                 "give the number of modes, e.g. -n 10"))
    if args.outdir is not None:   # before the bridge is built: a bad OUTDIR is known at once
        from ..outdir import check
        check(args.outdir, "-o", "modes", source=args.bridge, overwrite=args.overwrite)
    t0 = time.perf_counter()
    model = load_bridge(args.bridge)
    # The lanes are part of the bridge file: check them here too, so a lane that leaves the
    # deck is reported (exit 2) before any run uses it.
    lanes = build_lanes(model)
    t1 = time.perf_counter()
    res = model.modal(args.modes)
    t2 = time.perf_counter()
    print(f"bridge {model.name}: {model.n_nodes} nodes, {len(model.elements)} elements, "
          f"{model.ndof} free DOFs (built in {t1 - t0:.2f} s, modes in {t2 - t1:.2f} s)")
    print(f"{'mode':>4} {'f (Hz)':>10} {'T (s)':>9}  {'type':<12} {'vert':>5} {'lat':>5} {'tors':>5} {'long':>5} {'deck':>5}")
    for i in range(len(res.omega)):
        s = res.shares[i]
        print(f"{i + 1:>4} {res.frequencies[i]:>10.4f} {res.periods[i]:>9.4f}  {res.types[i]:<12} "
              f"{s[0]:>5.2f} {s[1]:>5.2f} {s[2]:>5.2f} {s[3]:>5.2f} {res.deck_fraction[i]:>5.2f}")
    firsts = []
    for kind in ("vertical", "lateral", "torsional", "longitudinal"):
        i = res.first_of(kind)
        if i is not None:
            firsts.append(f"{kind} mode {i + 1} ({res.frequencies[i]:.4f} Hz)")
    if firsts:
        print("first " + ", ".join(firsts))
    for lane in lanes:
        print(f"lane {lane.name}: bridge from s = {lane.bridge_start:.2f} m to {lane.bridge_end:.2f} m")
    a, b = model.rayleigh_coefficients
    if a or b:
        print(f"Rayleigh damping: alpha = {a:.6g} 1/s, beta = {b:.6g} s")
    if args.outdir is not None:
        from ..outdir import write_run
        paths = write_run(args.outdir, "modes", lambda folder: export_matrix_market(model, folder),
                          source=args.bridge, overwrite=args.overwrite, option="-o")
        print(f"exported {len(paths)} files to {args.outdir}")
    return 0
