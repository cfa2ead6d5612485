"""Size limits that no real model reaches, checked before anything is allocated.

A tiny file can ask for a huge job: a range of 2·10⁸ node ids, ``end: {time: 1e7}``, a grid of
10⁹ sweep runs, ``--points 2e9``, a YAML alias bomb. Each such size is compared here with a
limit far above any real bridge study (docs/reliability.md lists them with the reasoning), and
refused as an :class:`~vbgen.errors.InputError` that names the file, the place and the way to
lift the limit: the command-line flag ``--lift-limits`` (or ``VBGEN_LIFT_LIMITS=1`` in the
environment, or :func:`lift` from Python). Lifting a limit is a decision the user takes on
purpose; nothing in vbgen lifts one by itself.
"""

from __future__ import annotations

import os

from .errors import InputError, Problem

#: name → (limit, what is counted, why a real model stays below it)
LIMITS: dict[str, tuple[int, str, str]] = {
    "nodes": (2_000_000, "nodes in a bridge model",
              "a 1 km cable-stayed bridge in shell detail has about 10⁵"),
    "elements": (4_000_000, "elements in a bridge model",
                 "about two per node in a real mesh"),
    "dofs": (12_000_000, "degrees of freedom of a bridge model", "6 per node of the node limit"),
    "steps": (20_000_000, "time steps of a run",
              "a 2 km crossing at 5 m/s with Δt = 10⁻⁴ s is 4·10⁶"),
    "history_values": (2_000_000_000, "recorded history values (steps × outputs)",
                       "16 GB of float64, more than a workstation gives one run"),
    "points": (50_000_000, "points of a roughness profile",
               "10 km at 0.2 mm spacing"),
    "runs": (1_000_000, "runs of a sweep", "a day of 0.1 s runs"),
    "yaml_nodes": (20_000_000, "values in a YAML document after expanding aliases",
                   "a 2·10⁶-node bridge file written out in full"),
    "mode_values": (500_000_000, "values an eigen solve holds (DOFs × Lanczos vectors)",
                    "4 GB of float64; 100 modes of a 10⁶-DOF model are 10⁸"),
    "vehicles": (10_000, "vehicles in one scenario", "a 2 km jam on four lanes is about 1 000"),
}

_lifted = False


def lift(on: bool = True) -> None:
    """Lift (or restore) every limit for this process; the CLI's ``--lift-limits`` calls it."""
    global _lifted
    _lifted = bool(on)


def lifted() -> bool:
    """True if the limits are lifted (by :func:`lift` or ``VBGEN_LIFT_LIMITS=1``)."""
    return _lifted or os.environ.get("VBGEN_LIFT_LIMITS", "").strip() in ("1", "true", "yes")


def limit(name: str) -> float:
    """The limit called ``name`` (infinite when the limits are lifted)."""
    return float("inf") if lifted() else LIMITS[name][0]


def exceeded(name: str, value: float, *, file: str, line: int | None = None, key: str = "",
             what: str = "") -> Problem | None:
    """A :class:`Problem` if ``value`` is beyond the limit ``name``, else None.

    ``what`` says where the count comes from (e.g. "ids 1 to 200000000"); the fix names both
    ways out: a smaller input, or ``--lift-limits`` on purpose.
    """
    if not value > limit(name):
        return None
    cap, counted, why = LIMITS[name]
    source = f" ({what})" if what else ""
    return Problem(file, line, key,
                   f"{value:.4g} {counted}{source} is beyond the limit {cap:.4g} ({why})",
                   "check the input for a typo in a size, a time or a range; to run it on "
                   "purpose, give --lift-limits (or set VBGEN_LIFT_LIMITS=1)")


def check(name: str, value: float, **where) -> None:
    """Raise an :class:`InputError` if ``value`` is beyond the limit ``name`` (see
    :func:`exceeded` for the arguments)."""
    problem = exceeded(name, value, **where)
    if problem is not None:
        raise InputError(problem)
