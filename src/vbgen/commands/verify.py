"""Check vbgen against closed-form and independent solutions; print the error table.

    vbgen verify [CASE...]       (default: every case; e.g. vbgen verify fryba quarter_car)

Cases (src/vbgen/verify/cases.py): fryba, fryba_damped (moving force vs Frýba's series),
yang_yau (sprung mass vs a modal solution), quarter_car (rigid sinusoidal road vs the analytic
frequency response), ground_cross_leave (start on the approach, cross, leave); force outputs
(src/vbgen/verify/moving_force_sections.py, static_forces.py): moving_force_moment,
moving_force_moment_damped (midspan moment and support shear of a moving force vs the modal
series in mode-acceleration form), influence_lines (moment, shear, reaction lines of simply
supported and two-span beams vs closed forms), reaction_sums (static reactions vs the weights),
dynamic_equilibrium (reactions, inertia, damping and contact forces of a Newmark run),
cable_fan (stay forces of a truss and a fan vs hand calculations). Exit status 0
when every check is within its tolerance, 1 otherwise.
"""

from __future__ import annotations

import argparse


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Arguments of ``vbgen verify``."""
    parser.add_argument("cases", nargs="*", help="cases to run (default: all)")


def run(args) -> int:
    """Run the cases, print the table, return 1 if any check fails."""
    from ..errors import InputError, Problem
    from ..verify.cases import CASES, run_all, table

    unknown = [c for c in args.cases if c not in CASES]
    if unknown:
        raise InputError([Problem("<command line>", None, "cases", f"unknown case {c!r}",
                                  f"use one of {', '.join(CASES)}") for c in unknown])
    rows = run_all(args.cases or None)
    print(table(rows))
    bad = [r for r in rows if not r.ok]
    print(f"\n{len(rows) - len(bad)} of {len(rows)} checks within tolerance")
    return 1 if bad else 0
