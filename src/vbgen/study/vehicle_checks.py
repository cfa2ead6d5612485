"""Is a vehicle still physical at the parameters a scenario gives it?

A scenario may override a vehicle's parameters (``parameters: {kv: 1.6e6}``). The vehicle file
was checked at its own values only, so an override could make a mass negative or a spring
pull: such a run would grow without bound, or fail in a linear solve. Two checks, both before
anything runs:

* :func:`file_problems`: with the vehicle file at hand, the file is read again with the
  overrides as its parameter values, so every check of the file applies to them unchanged
  (a positive mass, a positive-definite inertia tensor, non-negative stiffnesses and damping
  coefficients…), and each problem names the line of the vehicle file it comes from.
* :func:`matrix_problems`: for every vehicle, with or without a file (a generated module
  alone), the assembled model at those parameters must be physical: M positive definite, K
  with the contacts held positive definite (every DOF supported, as the compiler demands),
  the stiffness and damping of the vehicle with its contacts free positive semi-definite (no
  element gives energy), contact masses ≥ 0, and finite static tyre forces that press down
  wherever they do at the vehicle's own values.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import InputError, Problem
from ..yamlio import Node

#: An eigenvalue at or below this fraction of the largest counts as zero (round-off of the
#: assembled blocks is ~1e-15 relative; a real near-singularity is far larger than this).
ZERO_EIGENVALUE = 1e-10


def file_problems(path: Path, params: dict[str, float], pnode: Node) -> list[Problem]:
    """The vehicle file's own checks with ``params`` as its parameter values, each problem
    reported at the scenario's ``parameters`` key and naming the vehicle file's line."""
    from ..vehicle.spec import load_vehicle
    try:
        load_vehicle(path, overrides=params)
    except InputError as exc:
        values = ", ".join(f"{k} = {v:g}" for k, v in params.items())
        return [pnode.problem(f"with these parameters ({values}) the vehicle file is invalid: "
                              f"{p.file}:{p.line} [{p.key}] {p.message}",
                              f"change the overridden values ({p.fix})")
                for p in exc.problems]
    return []


def _definiteness(a: np.ndarray, strict: bool) -> float | None:
    """The smallest eigenvalue of the symmetric ``a`` relative to its largest, if ``a`` is not
    positive (semi-)definite; None if it is."""
    if a.size == 0:
        return None
    w = np.linalg.eigvalsh(0.5 * (a + a.T))
    scale = max(float(np.abs(w).max()), 1e-300)
    bad = w.min() <= ZERO_EIGENVALUE * scale if strict else w.min() < -ZERO_EIGENVALUE * scale
    return float(w.min() / scale) if bad else None


def _assembled(module, p: np.ndarray) -> dict[str, np.ndarray]:
    """The vehicle's blocks at ``p``: M, C, K (contacts held), the full K and C with the
    contacts as DOFs, Mc and the static contact forces (a singular K gives a LinAlgError)."""
    m, c, k = (np.array(x, dtype=float) for x in module.vehicle_matrices(p))
    cm = {key: np.array(v, dtype=float) for key, v in module.contact_matrices(p).items()}
    full_k = np.block([[k, cm["Kvc"]], [cm["Kvc"].T, cm["Kcc"]]])
    full_c = np.block([[c, cm["Cvc"]], [cm["Cvc"].T, cm["Ccc"]]])
    return {"M": m, "K": k, "K_full": full_k, "C_full": full_c, "Mc": cm["Mc"],
            "forces": np.array(module.static_contact_forces(p), dtype=float)}


_MATRIX_CHECKS = (
    ("M", True, "the mass matrix is not positive definite (a mass or moment of inertia is "
                "zero or negative)"),
    ("K", True, "the stiffness with the tyres held is not positive definite (a DOF lost its "
                "support, or a spring is negative)"),
    ("K_full", False, "the stiffness with the tyres free is indefinite (a spring or tyre "
                      "stiffness is negative: it would give energy)"),
    ("C_full", False, "the damping is indefinite (a damping coefficient is negative: it would "
                      "feed energy into the vehicle)"),
)


def matrix_problems(module, p: np.ndarray, where: Node, name: str) -> list[Problem]:
    """Every way the assembled vehicle at parameters ``p`` is not physical (see the module
    docstring), as problems at ``where`` (the scenario's ``parameters`` or the vehicle entry)."""
    fix = ("give physical values: masses and inertias > 0, stiffnesses and damping "
           "coefficients ≥ 0, and springs that carry every body")
    try:
        with np.errstate(all="ignore"):
            blocks = _assembled(module, p)
    except (np.linalg.LinAlgError, ZeroDivisionError, FloatingPointError, ValueError) as exc:
        return [where.problem(f"vehicle {name!r} cannot be assembled at these parameters "
                              f"({exc})", fix)]
    if not all(np.all(np.isfinite(v)) for v in blocks.values()):
        return [where.problem(f"vehicle {name!r} has non-finite matrices or static forces at "
                              "these parameters", fix)]
    out = []
    for key, strict, what in _MATRIX_CHECKS:
        rel = _definiteness(blocks[key], strict)
        if rel is not None:
            out.append(where.problem(f"vehicle {name!r}: {what}; smallest eigenvalue "
                                     f"{rel:.3g} × the largest", fix))
    if np.any(blocks["Mc"] < 0):
        out.append(where.problem(f"vehicle {name!r}: a contact mass is negative", fix))
    out.extend(_tensile(module, p, blocks["forces"], where, name))
    return out


def _tensile(module, p, forces, where: Node, name: str) -> list[Problem]:
    """A static tyre force that turns tensile or zero at ``p`` where it presses down at the
    vehicle's own values (a vehicle compiled with allow_tensile keeps its own tensile tyres)."""
    own = np.array(module.static_contact_forces(np.array(module.PARAM_DEFAULTS, float)), float)
    total = float(np.sum(np.abs(forces)))
    floor = 1e-9 * max(total, 1.0)
    out = []
    for cname, f, f0 in zip(module.CONTACT_NAMES, forces, own):
        if f <= floor < f0:
            out.append(where.problem(
                f"vehicle {name!r}: at these parameters the static force on tyre {cname!r} is "
                f"{f / 1e3:.4g} kN (it is {f0 / 1e3:.4g} kN at the vehicle's own values): the "
                "linear contact would pull the road up there",
                "change the overridden values so that every tyre presses on the road"))
    return out
