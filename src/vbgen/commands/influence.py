"""Compute static influence lines of section forces, reactions, member forces, displacements.

    vbgen influence BRIDGE.yaml --lane LANE --output SPEC [--output SPEC ...] [-o/--outdir OUTDIR]

The ordinate at s is the output under a unit downward force (1 N) at position s of the lane
(m, s = 0 at the start of its approach), at --offset m from the lane centre; by reciprocity, one
static solve per quantity (docs/influence-lines.md). Positions: the deck, from the lane's bridge
start to its bridge end (on the approach and the exit the load is on the ground: zero), at every
node of the lane's first girder line and every section station on it, plus
--points-per-element points per element (default 20) or a uniform --step.

--output SPEC, [NAME=]KIND:PLACE[:COMPONENTS] (components comma-separated, default all the
member has; NAME default the kind and place, e.g. reaction_0, section_girder-10_at_0-5):
  section:ELEMENT@AT[:COMPONENTS]   beam ELEMENT at AT of its length (0 … 1), e.g.
                                    section:girder.10@0.5:My,Vz
  section:LINE+X[:COMPONENTS]       x = X m along girder line LINE, e.g. section:girder+15:My
  reaction:NODE[:COMPONENTS]        the support at NODE, e.g. reaction:0:Fz
  member:ELEMENT[:COMPONENTS]       a truss or cable (N) or a two-node spring (its directions)
  link:SLAVE[:COMPONENTS]           the force of a rigid link on its slave node
  node:NODE[:DOFS]                  a displacement (default uz), e.g. node:10:uz
Section components: N Vy Vz T My Mz (2D beam: N Vz My); reactions and links: Fx Fy Fz Mx My
Mz (2D: Fx Fz My); node DOFs: ux uy uz rx ry rz (2D: ux uz ry). Signs: docs/conventions.md.
--outputs FILE.yaml reads an 'outputs:' mapping in the scenario format (sections, reactions,
members, links, and bridge: node or lane displacements; docs/section-forces.md).

Writes OUTDIR (default results/influence): influence.csv (s_m, x_m = s − bridge start, one
column per quantity '<name>.<component> (<unit>)'), influence.png (one panel per unit) and
influence.json (per quantity: largest and smallest ordinate and where, and the areas of the
positive and negative parts: the quantity under a uniform load of 1 N/m there). Units per unit
load: a moment m (N·m/N), a force 1 (N/N), a displacement m/N, a rotation rad/N. OUTDIR is
checked before anything is computed and written whole (an earlier vbgen output there is
replaced only with --overwrite; docs/scenario-format.md, "Output folders").

Exit status: 0 ok; 2 bad input (every problem printed, nothing written); 130 interrupted
(nothing written).
"""

from __future__ import annotations

import argparse

#: The output folder when -o is not given.
DEFAULT_OUTDIR = "results/influence"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``vbgen influence``."""
    parser.add_argument("bridge", help="bridge YAML file")
    parser.add_argument("--lane", required=True, help="the lane the unit load runs along")
    parser.add_argument("--output", action="append", default=[], metavar="SPEC",
                        help="an output, e.g. section:girder.10@0.5:My, section:girder+15, "
                             "reaction:0:Fz, member:C12, link:A1, node:10:uz (repeat for more)")
    parser.add_argument("--outputs", metavar="FILE",
                        help="YAML file with an 'outputs:' mapping (scenario format)")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--points-per-element", type=int, default=None, metavar="N",
                       help="load positions per element of the lane's first girder line, "
                            "besides its nodes (default 20)")
    where.add_argument("--step", type=float, default=None, metavar="M",
                       help="a uniform step (m) from the bridge start instead, besides the nodes")
    parser.add_argument("--offset", type=float, default=0.0, metavar="M",
                        help="lateral position of the load from the lane centre (m, left of "
                             "travel positive; default 0: the lane centre)")
    parser.add_argument("-o", "--outdir", default=DEFAULT_OUTDIR, metavar="OUTDIR",
                        help=f"output folder (default {DEFAULT_OUTDIR})")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace OUTDIR if it holds an earlier vbgen output")


def run(args: argparse.Namespace) -> int:
    """Compute the influence lines and write them; return 0."""
    import json
    import sys
    import warnings
    from pathlib import Path

    from ..atomic import write_atomic
    from ..outdir import check, write_run

    # before the bridge is read and anything computed: a bad OUTDIR is known at once
    check(args.outdir, "-o", "influence", source=args.bridge, overwrite=args.overwrite)
    from ..study.influence import influence_lines

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        lines = influence_lines(args.bridge, args.lane, args.output, outputs_file=args.outputs,
                                step=args.step, points_per_element=args.points_per_element,
                                offset=args.offset)
    for w in caught:
        print(f"warning: {w.message}", file=sys.stderr)
    summary = lines.summary()
    csv_text, png = lines.csv_text(), lines.plot_png()

    def write(folder: Path) -> list[Path]:
        names = {"influence.csv": csv_text, "influence.png": png,
                 "influence.json": json.dumps(summary, indent=2, ensure_ascii=False) + "\n"}
        for name, data in names.items():
            write_atomic(folder / name, data)
        return [folder / name for name in names]

    paths = write_run(args.outdir, "influence", write, source=args.bridge,
                      overwrite=args.overwrite, option="-o")
    print(f"vbgen influence: {len(lines.quantities)} influence line(s) of {lines.bridge_name} "
          f"along lane {lines.lane} (offset {lines.offset:g} m), {len(lines.s)} positions from "
          f"s = {lines.bridge_start:g} to {lines.bridge_end:g} m")
    for name, q in summary["quantities"].items():
        print(f"  {name:<24} max {q['max']['value']:+.6g} at x = {q['max']['x_m']:.4g} m, "
              f"min {q['min']['value']:+.6g} at x = {q['min']['x_m']:.4g} m ({q['unit']}); "
              f"areas {q['area_positive']:+.6g} / {q['area_negative']:+.6g} {q['area_unit']}")
    print(f"wrote {', '.join(str(p) for p in paths)}")
    return 0
