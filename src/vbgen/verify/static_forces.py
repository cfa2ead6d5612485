"""Force outputs against exact references: influence lines, reaction sums, dynamic equilibrium
and the forces of a cable fan (docs/section-forces.md; signs docs/conventions.md, "Section
forces and reactions").

The references are written from statics and the force method, with none of vbgen's finite
element, lane or force-recovery code (:func:`ss_influence`, :func:`ss_torque_influence`,
:func:`two_span_influence`, :func:`two_span_dead`, :func:`two_bar_truss`,
:func:`rigid_deck_fan`, :func:`ernst_modulus`). Every one is exact for the model it describes,
so the tolerances are round-off ones (1e-9 relative to the largest ordinate of the line):

* ``influence_lines`` — bending moment My, shear Vz (and torque T) at stations inside
  elements, support reactions Fz (and Mx) under a unit downward load at positions inside
  elements, by :meth:`vbgen.bridge.forces.ForceSet.influence`: (a) a simply supported 3D beam
  with two eccentric lanes (one travelling in −X), the same beam with its elements running
  against the X axis, a simply supported Timoshenko beam; (b) a two-span continuous beam of
  unequal spans on rigid and on elastic middle supports, with its dead-load values;
* ``reaction_sums`` — a static run (``vbgen.simulate``): the static companion's vertical
  reactions add up to the vehicles' weight plus the self-weight at every recorded time while
  every axle is on the bridge (the self-weight alone when none is), on a two-span beam and on
  the shipped 3D beam with a truck and moving forces; on the 3D beam also Σ Mx = Σ W·y;
* ``dynamic_equilibrium`` — a Newmark (average acceleration) run of a truck on a rough road
  over a damped bridge: Σ R_z − Σ F_contact = 1ᵀ_z M a + 1ᵀ_z C v at every step (vertical
  equilibrium of the whole bridge, vehicles' part), 1e-6 relative to the truck's weight;
* ``cable_fan`` — a two-bar truss under a load at its apex (and its self-weight), and a rigid
  deck (rigid links to the hinge node) hinged at one end and hung from a fan of two cables
  (Ernst modulus, geometric stiffness of the stay tension): the change of the stays' axial
  forces, the hinge reactions and a rigid link's force on its slave, by ForceSet.add_axial,
  add_reaction, add_link and influence, and the stays and hinge by a scenario's ``members:``
  and ``reactions:`` outputs in a static run; the dead-load values (self-weight + T0) too.

The dead-load checks compare ``ForceSet.dead`` with the same closed forms under the
self-weight (and the given tensions). Where a check takes its time histories from a run, the
positions of the contacts come from their start, speed and place in the vehicle (no lane code).

Units SI. A unit load is 1 N downward (−Z); influence ordinates are the vehicles' part per N.
"""

from __future__ import annotations

import tempfile
import warnings
from pathlib import Path

import numpy as np

from .cases import Check

__all__ = ["ss_influence", "ss_torque_influence", "ss_flexibility", "two_span_influence",
           "two_span_dead", "two_bar_truss", "ernst_modulus", "rigid_deck_fan",
           "two_span_checks", "influence_lines", "reaction_sums", "dynamic_equilibrium",
           "cable_fan", "CASES"]

#: Gravity of every model here (the bridge files' default, and the vehicle modules').
GRAVITY = 9.81
#: Round-off tolerance of an exact reference, relative to the largest ordinate.
TOL_EXACT = 1e-9
#: Tolerance of the dynamic equilibrium, relative to the vehicle's weight.
TOL_EQUILIBRIUM = 1e-6
#: The shipped simply supported 3D beam (30 m, 20 elements, Rayleigh 2 % at 4 and 40 Hz).
BEAM_3D = "examples/ss_beam_3d/bridge.yaml"

# ================================================================== references (no vbgen FE)


def ss_influence(L: float, x: float, a):
    """Simply supported span L, station x, unit downward load at a (arrays): (My, Vz, R_left,
    R_right). My sagging positive, Vz = dMy/dx; a load exactly at the station counts as beyond
    it (docs/conventions.md), so Vz there is the value just before the load."""
    a = np.asarray(a, float)
    ra, rb = (L - a) / L, a / L
    my = np.where(a >= x, ra * x, rb * (L - x))
    vz = ra - (a < x)
    return my, vz, ra, rb


def ss_torque_influence(L: float, x: float, a, y: float):
    """Torsion of a span L held against twist at both ends (uniform GJ), under a unit downward
    load at a, at global lateral position y: (T at station x, Mx of the left support, Mx of the
    right one). The load's torque about +X is t = −y; the ends share it like a bar fixed at both
    ends shares an axial load, (L − a)/L to the left; T is the moment that the part beyond the
    station exerts on the part before it, right-handed about +x."""
    a = np.asarray(a, float)
    t = -y
    m_left, m_right = -t * (L - a) / L, -t * a / L
    torque = -m_left - t * (a < x)
    return torque, m_left, m_right


def ss_flexibility(L: float, x, a):
    """EI × deflection (downward positive) at x of a simply supported span L under a unit
    load at a: lo·(L − hi)·(L² − (L − hi)² − lo²)/(6L), lo = min(x, a), hi = max(x, a)."""
    x, a = np.broadcast_arrays(np.asarray(x, float), np.asarray(a, float))
    lo, hi = np.minimum(x, a), np.maximum(x, a)
    return lo * (L - hi) * (L**2 - (L - hi) ** 2 - lo**2) / (6.0 * L)


def _two_span_sections(L1, ra, rb, x, load_before, support_before, load_moment):
    """My and Vz at x of the continuous beam from its left and middle reactions."""
    my = ra * x + rb * max(x - L1, 0.0) - load_moment
    vz = ra + rb * support_before - load_before
    return my, vz


def two_span_influence(L1: float, L2: float, x: float, in_span2: bool, a, *,
                       EI: float = 1.0, k_mid: float | None = None):
    """Two-span continuous beam (supports at 0, L1, L1 + L2; uniform EI) under a unit downward
    load at a (array), by the force method with the middle reaction as the redundant:
    R_B = δ_B(a)/(δ_BB + EI/k_mid) (k_mid: an elastic middle support, N/m; None: rigid).
    Returns (My(x), Vz(x), R_A, R_B, R_C). ``in_span2``: the station lies right of the middle
    support (it matters for a station at the support itself: the side its element is on)."""
    a = np.asarray(a, float)
    L = L1 + L2
    soft = 0.0 if k_mid is None else EI / k_mid
    rb = ss_flexibility(L, L1, a) / (ss_flexibility(L, L1, L1) + soft)
    rc = (a - rb * L1) / L
    ra = 1.0 - rb - rc
    my, vz = _two_span_sections(L1, ra, rb, x, (a < x), float(in_span2),
                                np.maximum(x - a, 0.0))
    return my, vz, ra, rb, rc


def two_span_dead(L1: float, L2: float, q: float, x: float, in_span2: bool, *,
                  EI: float = 1.0, k_mid: float | None = None):
    """The same beam under its self-weight q (N/m, downward): (My(x), Vz(x), R_A, R_B, R_C),
    with EI × midspan-free deflection q·x(L³ − 2Lx² + x³)/24 at the middle support."""
    L = L1 + L2
    soft = 0.0 if k_mid is None else EI / k_mid
    rb = q * L1 * (L**3 - 2 * L * L1**2 + L1**3) / 24.0 / (ss_flexibility(L, L1, L1) + soft)
    rc = (q * L**2 / 2.0 - rb * L1) / L
    ra = q * L - rb - rc
    my, vz = _two_span_sections(L1, ra, rb, x, q * x, float(in_span2), q * x**2 / 2.0)
    return float(my), float(vz), float(ra), float(rb), float(rc)


def two_bar_truss(P: float, A, B, C) -> tuple[float, float]:
    """Axial forces (tension positive) of bars CA and CB hanging from the supports A (left) and
    B (right), both above the apex C, under a downward load P at C: with α, β the bars'
    inclinations above the horizontal, the two equations of C's equilibrium give
    N_CA = P cos β / sin(α + β) and N_CB = P cos α / sin(α + β). Points are (x, z)."""
    alpha = np.arctan2(A[1] - C[1], C[0] - A[0])
    beta = np.arctan2(B[1] - C[1], B[0] - C[0])
    s = np.sin(alpha + beta)
    return float(P * np.cos(beta) / s), float(P * np.cos(alpha) / s)


def ernst_modulus(E: float, gamma: float, Lh: float, sigma: float) -> float:
    """Ernst's equivalent modulus E/(1 + (γ L_h)² E/(12 σ³)) of a cable (docs/bridge-format.md)."""
    return E / (1.0 + (gamma * Lh) ** 2 * E / (12.0 * sigma**3))


def rigid_deck_fan(x, h: float, k, T0, a, *, P: float = 1.0, moment0: float = 0.0):
    """A rigid deck along X hinged at x = 0 (its only motion a rotation θ about +Y), hung from
    one anchor at height h above the hinge by stays attached at x_i, axial rate k_i = E A/L and
    tension T0_i (its geometric stiffness T0/L (I − e eᵀ)). A point x on the deck moves
    (0, 0, −θx); stay i lengthens by e_z x_i θ (e = unit vector deck → anchor), so
    ΔN_i = k_i e_z x_i θ, and the stays resist with the moment θ Σ x_i² (k_i e_z² +
    T0_i/L_i (1 − e_z²)) about the hinge. Loads: a downward force P at a (array; moment about
    +Y P·a) plus a constant moment ``moment0`` (N·m about +Y). Returns (ΔN (n, stays),
    hinge Fx (n,), hinge Fz (n,), stay Fx (n, stays), stay Fz (n, stays)): the force the hinge
    exerts on the deck to balance P and the stays' change of force, and the change of force of
    each stay on its deck point (−K_DD u_D)."""
    x, k, T0 = (np.asarray(v, float) for v in (x, k, T0))
    a = np.asarray(a, float)
    Ls = np.hypot(x, h)
    ex, ez = -x / Ls, h / Ls
    S = np.sum(x**2 * (k * ez**2 + T0 / Ls * (1.0 - ez**2)))
    theta = (P * a + moment0) / S
    dN = np.outer(theta, k * ez * x)
    fz = np.outer(theta, x * (k * ez**2 + T0 / Ls * (1.0 - ez**2)))
    fx = np.outer(theta, x * ex * ez * (k - T0 / Ls))
    return dN, -fx.sum(1), P - fz.sum(1), fx, fz


# ================================================================== vbgen side: models


def _model(text: str, folder: Path):
    """(model, {lane name: Lane}) of the bridge YAML ``text`` written to ``folder``."""
    from ..bridge import load_bridge
    from ..road.lanes import build_lanes
    path = Path(folder) / "bridge.yaml"
    path.write_text(text, encoding="utf-8")
    model = load_bridge(path)
    return model, {lane.name: lane for lane in build_lanes(model)}


def _element(model, eid: str) -> int:
    return [str(i) for i in model.elements.ids].index(eid)


def _lane_s(lane, x) -> np.ndarray:
    """Lane coordinates of deck positions x (m from the lane's bridge start), a load at an end
    of the deck kept on it: approach + x − approach may round past the deck's length (the sum
    of its segments), which would put a load meant for an end support on the ground."""
    s = lane.bridge_start + np.asarray(x, float)
    for _ in range(4):
        off = ~lane.on_bridge(s)
        if not off.any():
            break
        s[off] = np.where(s[off] > lane.bridge_start, np.nextafter(s[off], -np.inf),
                          np.nextafter(s[off], np.inf))
    return s


def _add_reaction(fs, model, node, components) -> list[int]:
    """ForceSet reaction of the support at ``node``, as a scenario's ``reactions:`` entry."""
    from ..bridge.spec import DIRS
    row = model.node_index(node)
    key = model.spec.node_keys[row]
    fixed = [d in model.spec.restraints.get(key, ()) for d in DIRS]
    springs = np.zeros(6)
    for kk, rates, _ in model.spec.ground_springs:
        if kk == key:
            springs += np.asarray(rates, float)
    return fs.add_reaction(f"R{node}", row, list(components), fixed, springs, f"node {node}")


def _line_check(case: str, what: str, got, ref, tol: float = TOL_EXACT,
                floor: float = 0.0) -> Check:
    """One row: largest |vbgen − reference| over every given line, each relative to its own
    largest |ordinate|, or to ``floor`` if that is larger (a line that is zero by statics, a
    moment at an end support, is then held to round-off of the quantity's natural size); value
    and reference columns show the largest ordinates."""
    got = [np.atleast_1d(np.asarray(g, float)) for g in got]
    ref = [np.atleast_1d(np.asarray(r, float)) for r in ref]
    err = max(float(np.abs(g - r).max() / max(np.abs(r).max(), floor, 1e-300))
              for g, r in zip(got, ref))
    return Check(case, what, max(float(np.abs(g).max()) for g in got),
                 max(float(np.abs(r).max()) for r in ref), err, tol)


def _beam_yaml(*, n: int, L: float, dim: int, chain_reversed=False, theory="euler_bernoulli",
               lanes: str = "", supports: str = "") -> str:
    """A straight concrete girder of n elements along X (3D box or 2D, Timoshenko optional)."""
    sec = ("{material: c, A: 3.2, Iy: 1.6, Iz: 12.0, J: 3.5, Az: 2.7, Ay: 2.7, "
           f"mass_per_length: 9600.0, polar_mass_per_length: 6.4e4, theory: {theory}}}")
    if dim == 2:
        sec = f"{{material: c, A: 3.2, I: 1.6, Az: 2.7, mass_per_length: 9600.0, theory: {theory}}}"
    chain = f"[{n}, 0]" if chain_reversed else f"[0, {n}]"
    return f"""name: girder
dimension: {dim}
materials:
  c: {{E: 3.5e10, nu: 0.2, density: 2500.0}}
sections:
  g: {sec}
nodes:
  - {{id_range: [0, {n}], from: [0.0, 0.0, 0.0], to: [{float(L)!r}, 0.0, 0.0]}}
elements:
  - {{id: g, type: beam, chain: {chain}, section: g, deck: true}}
supports:
{supports}lanes:
{lanes}"""


def _two_span_yaml(L1: float, L2: float, n1: int, n2: int, *, k_mid: float | None = None,
                   damping: bool = False) -> str:
    """Two-span 2D girder (EI = 3.5e10 × 1.6 N·m², 9600 kg/m): supports at nodes 0, n1 (rigid,
    or a spring k_mid N/m), n1 + n2; lane1 along it with 10 m of approach and exit."""
    n = n1 + n2
    mid = (f"{{node: {n1}, fix: [uz]}}" if k_mid is None
           else f"{{node: {n1}, spring: {{uz: {float(k_mid)!r}}}}}")
    damp = "damping: {frequencies: [3.0, 30.0], ratios: [0.02, 0.02]}\n" if damping else ""
    # one node per line (an id_range needs two nodes at least; a span may have one element)
    xs = ([i * L1 / n1 for i in range(n1)] + [L1]
          + [L1 + i * L2 / n2 for i in range(1, n2)] + [L1 + L2])
    nodes = "\n".join(f"  - [{i}, {float(x)!r}, 0.0, 0.0]" for i, x in enumerate(xs))
    return f"""name: two_span
dimension: 2
materials:
  c: {{E: 3.5e10, nu: 0.2, density: 2500.0}}
sections:
  g: {{material: c, A: 3.2, I: 1.6, mass_per_length: 9600.0}}
nodes:
{nodes}
elements:
  - {{id: g, type: beam, chain: [0, {n}], section: g, deck: true}}
supports:
  - {{node: 0, fix: [ux, uz]}}
  - {mid}
  - {{node: {n}, fix: [uz]}}
{damp}lanes:
  - {{name: lane1, chain: [0, {n}], direction: 1, approach: 10.0, exit: 10.0}}
"""


#: EI of the girders above (N·m²) and their self-weight (N/m).
EI_GIRDER = 3.5e10 * 1.6
Q_GIRDER = 9600.0 * GRAVITY

# ================================================================== case 1: influence lines


def _station(model, x: float) -> tuple[int, float, float]:
    """(element row, ξ, z′·Z) of the beam whose span along X holds x strictly inside."""
    xyz = model.nodes.xyz
    for e, (n1, n2) in enumerate(model.elements.nodes):
        x1, x2 = xyz[n1, 0], xyz[n2, 0]
        if min(x1, x2) < x < max(x1, x2):
            return e, (x - x1) / (x2 - x1), float(model.elements.axes[e][2][2])
    raise ValueError(f"no element holds x = {x}")


def _load_positions(L: float, n: int, stations) -> np.ndarray:
    """Unit-load positions on a span L of n equal elements: inside the elements (at 0.13,
    0.5 and 0.91 of each) and at the nodes, none on a station (where the side is a tie)."""
    h = L / n
    a = np.concatenate([(np.arange(n)[:, None] + np.array([0.13, 0.5, 0.91])).ravel() * h,
                        np.arange(n + 1) * h])
    far = np.all(np.abs(a[:, None] - np.asarray(stations, float)[None, :]) > 1e-6 * L, axis=1)
    return np.sort(a[far])


def _ss_3d_checks(folder: Path, chain_reversed: bool) -> list[Check]:
    """A 30 m simply supported 3D box beam (12 elements), lanes at y = +2 m (travel +X) and
    y = −1.5 m (travel −X, offset 1.5 m left of travel): My, Vz, T and Fz, Mx."""
    L, n, xs = 30.0, 12, (4.1, 11.3, 23.6)
    lanes = ("  - {name: east, chain: [0, 12], offset: 2.0, direction: 1, approach: 10.0, "
             "exit: 10.0, overhang: 4.0}\n  - {name: west, chain: [0, 12], offset: 1.5, "
             "direction: -1, approach: 10.0, exit: 10.0, overhang: 4.0}\n")
    supports = "  - {node: 0, fix: [ux, uy, uz, rx]}\n  - {node: 12, fix: [uy, uz, rx]}\n"
    model, lane_of = _model(_beam_yaml(n=n, L=L, dim=3, chain_reversed=chain_reversed,
                                       lanes=lanes, supports=supports), folder)
    from ..bridge.forces import ForceSet
    fs = ForceSet(model)
    zsign = []
    for k, x in enumerate(xs):
        e, xi, zz = _station(model, x)
        fs.add_section(f"S{k}", e, xi, ["Vz", "T", "My"], f"x = {x}")
        zsign.append(zz)
    for node in (0, n):
        _add_reaction(fs, model, node, ["Fz", "Mx"])
    a = _load_positions(L, n, xs)
    comps = ("My", "Vz", "T", "Fz", "Mx")
    got, ref = {c: [] for c in comps}, {c: [] for c in comps}
    # east: s from the west end, y = +2; west: travel −X, left of travel is −Y, so y = −1.5
    for lane, s, off, y in ((lane_of["east"], a, 2.0, 2.0), (lane_of["west"], L - a, 1.5, -1.5)):
        infl = fs.influence(lane, _lane_s(lane, s), offset=off)
        for k, x in enumerate(xs):
            my, vz, _, _ = ss_influence(L, x, a)
            tq, _, _ = ss_torque_influence(L, x, a, y)
            # My is sagging-positive only for z′ = +Z; a beam along −X has z′ = −Z (x′ × Y)
            for c, j, r in (("Vz", 0, vz), ("T", 1, tq), ("My", 2, zsign[k] * my)):
                got[c].append(infl[:, 3 * k + j])
                ref[c].append(r)
        _, _, ra, rb = ss_influence(L, 0.0, a)
        _, ma, mb = ss_torque_influence(L, 0.0, a, y)
        for j, (c, r) in enumerate((("Fz", ra), ("Mx", ma), ("Fz", rb), ("Mx", mb))):
            got[c].append(infl[:, 9 + j])
            ref[c].append(r)
    name = "3D simply supported beam" + (", elements along −X" if chain_reversed else "")
    return [_line_check("influence_lines", f"{name}: {c} ({len(got[c])} lines, 2 lanes)",
                        got[c], ref[c]) for c in got]


def _ss_timoshenko_checks(folder: Path) -> list[Check]:
    """A statically determinate Timoshenko beam has the same section forces as any beam:
    My, Vz at two stations, Fz at both supports, the influence lines and the dead load."""
    L, n, xs = 24.0, 8, (5.2, 16.9)
    supports = "  - {node: 0, fix: [ux, uz]}\n  - {node: 8, fix: [uz]}\n"
    lanes = "  - {name: lane1, chain: [0, 8], direction: 1, approach: 10.0, exit: 10.0}\n"
    model, lane_of = _model(_beam_yaml(n=n, L=L, dim=2, theory="timoshenko", lanes=lanes,
                                       supports=supports), folder)
    from ..bridge.forces import ForceSet
    fs = ForceSet(model)
    for k, x in enumerate(xs):
        e, xi, _ = _station(model, x)
        fs.add_section(f"S{k}", e, xi, ["Vz", "My"], f"x = {x}")
    for node in (0, n):
        _add_reaction(fs, model, node, ["Fz"])
    fs.finish()
    a = _load_positions(L, n, xs)
    lane = lane_of["lane1"]
    infl = fs.influence(lane, _lane_s(lane, a))
    got, ref = {"My": [], "Vz": [], "Fz": []}, {"My": [], "Vz": [], "Fz": []}
    for k, x in enumerate(xs):
        my, vz, ra, rb = ss_influence(L, x, a)
        got["Vz"].append(infl[:, 2 * k])
        got["My"].append(infl[:, 2 * k + 1])
        ref["Vz"].append(vz)
        ref["My"].append(my)
    got["Fz"] += [infl[:, 4], infl[:, 5]]
    ref["Fz"] += [ra, rb]
    q = Q_GIRDER
    dead = [q * xs[0] * (L - xs[0]) / 2, q * (L / 2 - xs[0]), q * xs[1] * (L - xs[1]) / 2,
            q * (L / 2 - xs[1]), q * L / 2, q * L / 2]
    d = np.asarray(fs.dead)
    rows = [_line_check("influence_lines", f"Timoshenko simply supported beam: {c}", got[c], ref[c])
            for c in got]
    # each kind relative to its own largest value: moments, shears, reactions
    rows.append(_line_check("influence_lines", "Timoshenko simply supported beam: dead My, Vz, Fz",
                            [d[[1, 3]], d[[0, 2]], d[4:]],
                            [dead[0::2][:2], dead[1::2][:2], dead[4:]]))
    return rows


def two_span_checks(L1: float, L2: float, n1: int, n2: int, stations, loads, *,
                    k_mid: float | None = None, folder: Path | None = None,
                    label: str = "two-span beam") -> list[Check]:
    """Influence lines (My, Vz at each station, Fz at the three supports) and dead-load values
    of the two-span 2D girder of :func:`_two_span_yaml` against :func:`two_span_influence` and
    :func:`two_span_dead`. ``stations``: (element index 0 … n1 + n2 − 1, ξ); ``loads``: unit
    load positions (m from the left support; one within 1e-9·L of a station is dropped, its
    side being a tie; no rows if none is left)."""
    if folder is None:
        with tempfile.TemporaryDirectory(prefix="vbgen-two-span-") as tmp:
            return two_span_checks(L1, L2, n1, n2, stations, loads, k_mid=k_mid,
                                   folder=Path(tmp), label=label)
    from ..bridge.forces import ForceSet
    model, lane_of = _model(_two_span_yaml(L1, L2, n1, n2, k_mid=k_mid), folder)
    fs = ForceSet(model)
    where = []
    for k, (e, xi) in enumerate(stations):
        fs.add_section(f"S{k}", int(e), float(xi), ["Vz", "My"], "")
        span2 = e >= n1
        where.append((L1 + (e - n1 + xi) * L2 / n2 if span2 else (e + xi) * L1 / n1, span2))
    for node in (0, n1, n1 + n2):
        _add_reaction(fs, model, node, ["Fz"])
    fs.finish()
    L = L1 + L2
    a = np.asarray(loads, float)
    xs = np.array([x for x, _ in where])
    a = a[np.all(np.abs(a[:, None] - xs[None, :]) > 1e-9 * L, axis=1)] if len(xs) else a
    if not len(a):
        return []
    lane = lane_of["lane1"]
    infl = fs.influence(lane, _lane_s(lane, a))
    ns = len(where)
    got = {"My": [], "Vz": [], "Fz": [infl[:, 2 * ns + j] for j in range(3)]}
    ref = {"My": [], "Vz": [], "Fz": list(two_span_influence(L1, L2, 0.0, False, a, EI=EI_GIRDER,
                                                             k_mid=k_mid)[2:])}
    dead_ref = {"My": [], "Vz": [], "Fz": list(two_span_dead(L1, L2, Q_GIRDER, 0.0, False,
                                                             EI=EI_GIRDER, k_mid=k_mid)[2:])}
    for k, (x, span2) in enumerate(where):
        my, vz, *_ = two_span_influence(L1, L2, x, span2, a, EI=EI_GIRDER, k_mid=k_mid)
        dmy, dvz, *_ = two_span_dead(L1, L2, Q_GIRDER, x, span2, EI=EI_GIRDER, k_mid=k_mid)
        got["Vz"].append(infl[:, 2 * k])
        got["My"].append(infl[:, 2 * k + 1])
        ref["Vz"].append(vz)
        ref["My"].append(my)
        dead_ref["Vz"].append(dvz)
        dead_ref["My"].append(dmy)
    d = np.asarray(fs.dead)
    dead_got = {"Vz": d[0:2 * ns:2], "My": d[1:2 * ns:2], "Fz": d[2 * ns:]}
    # natural sizes (1e-3 of them): a span moment L/4 per N, a shear or reaction of 1 N per N;
    # the dead load's qL²/8 and qL/2
    size = {"My": L / 4, "Vz": 1.0, "Fz": 1.0}
    q_size = {"My": Q_GIRDER * L**2 / 8, "Vz": Q_GIRDER * L / 2, "Fz": Q_GIRDER * L / 2}
    rows = [_line_check("influence_lines", f"{label}: {c} ({len(got[c])} lines)", got[c], ref[c],
                        floor=1e-3 * size[c]) for c in ("My", "Vz", "Fz")]
    rows += [_line_check("influence_lines", f"{label}: dead {c}", [dead_got[c]], [dead_ref[c]],
                         floor=1e-3 * q_size[c]) for c in ("My", "Vz", "Fz") if len(dead_ref[c])]
    return rows


def influence_lines() -> list[Check]:
    """Case ``influence_lines``: static influence lines of My, Vz (and T) and of the support
    reactions Fz (and Mx) against closed forms, 1e-9 relative to each line's peak ordinate."""
    L1, L2, n1, n2 = 20.0, 28.0, 8, 10
    # inside elements of both spans, next to the middle support, and the support itself from
    # either side (ξ = 1 of the last element of span 1, ξ = 0 of the first one of span 2)
    stations = [(2, 0.3), (6, 0.81), (7, 1.0), (8, 0.0), (8, 0.1), (14, 0.55)]
    loads = np.unique(np.concatenate([np.linspace(0.0, L1 + L2, 193),
                                      np.linspace(0.0317, L1 + L2 - 0.02, 80)]))
    rows = []
    with tempfile.TemporaryDirectory(prefix="vbgen-influence-") as tmp:
        folder = Path(tmp)
        rows += _ss_3d_checks(folder, chain_reversed=False)
        rows += _ss_3d_checks(folder, chain_reversed=True)
        rows += _ss_timoshenko_checks(folder)
        rows += two_span_checks(L1, L2, n1, n2, stations, loads, folder=folder,
                                label="two-span beam 20 + 28 m")
        rows += two_span_checks(L1, L2, n1, n2, stations, loads, k_mid=2.0e8, folder=folder,
                                label="two-span beam, middle support a 2e8 N/m spring")
    return rows


# ================================================================== case 2: reaction sums


def _truck():
    """The shipped two-axle truck: (module name, weight N, x of its contacts in its frame m),
    weight = g·(body + front axle + rear axle) from the parameters of vehicles/two_axle_truck.yaml
    (the module's defaults); contacts as listed there: two tyres at x = 0, two at −wb."""
    import vbgen_generated.two_axle_truck as truck
    p = dict(zip(truck.PARAM_NAMES, np.asarray(truck.PARAM_DEFAULTS, float)))
    return ("vbgen_generated.two_axle_truck", GRAVITY * (p["Ms"] + p["mf"] + p["mr"]),
            np.array([0.0, 0.0, -p["wb"], -p["wb"]]))


def _simulate(scenario: dict, base_dir: Path):
    import vbgen
    with warnings.catch_warnings():
        # a coarse dt is deliberate here: statics and equilibrium do not depend on it
        warnings.simplefilter("ignore")
        return vbgen.simulate(scenario, base_dir=base_dir, progress=False)


def _on_bridge(t, movers, lo: float, hi: float):
    """(every contact on [lo, hi], none on it) at the times t; ``movers``: (start, speed,
    direction, contact x in the vehicle frame) of each vehicle, s = start + dir·(v t + x)."""
    s = np.concatenate([start + d * (v * t[:, None] + np.asarray(x)[None, :])
                        for start, v, d, x in movers], axis=1)
    on = (s >= lo) & (s <= hi)
    return on.all(1), ~on.any(1)


def _sum_checks(label, ds, names, times_all, times_none, total_on, total_off) -> list[Check]:
    fz = ds["force_static"].sel(force_output=names).values.sum(1)
    dead = float(ds["force_dead"].sel(force_output=names).values.sum())
    rows = [Check("reaction_sums", f"{label}: Σ Fz.static = vehicles + self-weight "
                  f"({int(times_all.sum())} times, all axles on)", float(fz[times_all].max()),
                  total_on, float(np.abs(fz[times_all] - total_on).max() / total_on), TOL_EXACT),
            Check("reaction_sums", f"{label}: Σ Fz dead = self-weight", dead, total_off,
                  abs(dead - total_off) / total_off, TOL_EXACT)]
    if times_none.any():
        rows.append(Check("reaction_sums", f"{label}: Σ Fz.static = self-weight "
                          f"({int(times_none.sum())} times, no axle on)",
                          float(fz[times_none].max()), total_off,
                          float(np.abs(fz[times_none] - total_off).max() / total_off), TOL_EXACT))
    return rows


def _two_span_sums(folder: Path) -> list[Check]:
    """A truck and two moving forces over the two-span beam (20 + 28 m, three supports)."""
    L1, L2, n1, n2 = 20.0, 28.0, 8, 10
    (folder / "bridge.yaml").write_text(_two_span_yaml(L1, L2, n1, n2, damping=True),
                                        encoding="utf-8")
    module, W, axles = _truck()
    forces = (1.0e5, 6.0e4)
    sc = {"bridge": "bridge.yaml",
          "vehicles": [{"name": "truck", "module": module, "lane": "lane1", "start": 9.0,
                        "speed": 15.0},
                       {"name": "f1", "force": forces[0], "lane": "lane1", "start": 5.0,
                        "speed": 15.0},
                       {"name": "f2", "force": forces[1], "lane": "lane1", "start": 0.0,
                        "speed": 15.0}],
          "integrator": {"method": "newmark", "dt": 0.01}, "end": {"time": 3.5},
          "outputs": {"reactions": [{"name": "A", "node": 0}, {"name": "B", "node": n1},
                                    {"name": "C", "node": n1 + n2}]}}
    ds = _simulate(sc, folder).dataset
    t = ds["time"].values
    on, none = _on_bridge(t, [(9.0, 15.0, 1, axles), (5.0, 15.0, 1, [0.0]), (0.0, 15.0, 1, [0.0])],
                          10.0, 10.0 + L1 + L2)
    G = Q_GIRDER * (L1 + L2)
    return _sum_checks("two-span beam, truck + 2 forces", ds, ["A.Fz", "B.Fz", "C.Fz"], on, none,
                       W + sum(forces) + G, G)


def _beam_3d_sums() -> list[Check]:
    """The shipped 3D beam: the truck on lane1 (2 m left of the spine, +X) and a force on lane2
    (travel −X, 2 m left of travel, i.e. at y = −2 m); Σ Fz and Σ Mx = Σ W·y of the loads."""
    from ..paths import find_shipped
    bridge = find_shipped(BEAM_3D)
    module, W, axles = _truck()
    P = 1.2e5
    sc = {"bridge": str(bridge),
          "vehicles": [{"name": "truck", "module": module, "lane": "lane1", "start": 45.0,
                        "speed": 20.0},
                       {"name": "f", "force": P, "lane": "lane2", "start": 40.0, "speed": 20.0}],
          "integrator": {"method": "newmark", "dt": 0.01}, "end": {"time": 2.5},
          "outputs": {"reactions": [{"name": "A", "node": 0}, {"name": "B", "node": 20}]}}
    ds = _simulate(sc, bridge.parent).dataset
    t = ds["time"].values
    # lane2 runs against X: its s = 50 … 80 is the deck too (approach 50 m, 30 m deck)
    on, none = _on_bridge(t, [(45.0, 20.0, 1, axles), (40.0, 20.0, 1, [0.0])], 50.0, 80.0)
    G = 9600.0 * 30.0 * GRAVITY
    rows = _sum_checks("3D beam, truck + force on two lanes", ds, ["A.Fz", "B.Fz"], on, none,
                       W + P + G, G)
    # the truck's wheels are symmetric about its axis: its resultant acts on the lane's line
    mx_ref = W * 2.0 + P * (-2.0)
    mx = ds["force_static"].sel(force_output=["A.Mx", "B.Mx"]).values.sum(1)[on]
    scale = abs(W * 2.0) + abs(P * 2.0)
    rows.append(Check("reaction_sums", "3D beam: Σ Mx.static = Σ W·y (all on)", float(mx.max()),
                      mx_ref, float(np.abs(mx - mx_ref).max() / scale), TOL_EXACT))
    return rows


def reaction_sums() -> list[Check]:
    """Case ``reaction_sums``: in a static companion run the vertical reactions carry the
    vehicles' weight plus the self-weight, to 1e-9."""
    with tempfile.TemporaryDirectory(prefix="vbgen-reactions-") as tmp:
        rows = _two_span_sums(Path(tmp))
    return rows + _beam_3d_sums()


# ================================================================== case 3: dynamic equilibrium


def _equilibrium_history(scenario: dict, base_dir: Path, movers):
    """Run ``scenario`` (one run, Newmark, no static companion) through the lower-level API and
    return per step (t, Σ R_z − dead, Σ F_contact on the deck, 1ᵀ_z M a, 1ᵀ_z C v) with
    C = αM + βK over the full DOFs, 1_z the rigid vertical translation of every node.
    ``movers``: (start, speed, contact x) of each vehicle, in the order of the scenario."""
    from ..coupled.coupling import CoupledSystem, run
    from ..solve.solvers import make_solver
    from ..study.force_record import ForceRecorder
    from ..study.scenario import load_scenario
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sc = load_scenario(scenario, base_dir=base_dir)
    bridge, fs = sc.bridge, sc.forces
    system = CoupledSystem(bridge.M, bridge.C, bridge.K, sc.vehicles)
    rec = ForceRecorder(fs, system, bridge, False)
    iz = [i for i, q in enumerate(fs.quantities) if q.name.endswith(".Fz")]
    one_z = np.zeros(6 * bridge.n_nodes)
    one_z[2::6] = 1.0
    alpha, beta = bridge.rayleigh_coefficients
    m_row = np.asarray(one_z @ bridge.M_full @ bridge.T).ravel()
    c_row = np.asarray(one_z @ (alpha * bridge.M_full + beta * bridge.K_full) @ bridge.T).ravel()
    lanes = [v.lane for v in sc.vehicles]
    nb, out, rows = system.nb, np.zeros(len(fs.quantities)), []

    def record(k, state, forces):
        rec.evaluate(state.t, state.u, state.v, state.a, forces, out)
        Fc = 0.0
        for (start, speed, x), F, lane in zip(movers, forces, lanes):
            s = start + speed * state.t + np.asarray(x)
            Fc += float(np.sum(np.asarray(F)[(s >= lane.bridge_start) & (s <= lane.bridge_end)]))
        rows.append((state.t, float(np.sum(out[iz] - fs.dead[iz])), Fc,
                     float(m_row @ state.a[:nb]), float(c_row @ state.v[:nb])))

    log = run(system, sc.integrator, make_solver(sc.solver, **sc.solver_options), sc.n_steps,
              record=record)
    if not log.complete:
        raise RuntimeError(f"the equilibrium run stopped: {log.stop_reason}")
    total_mass = float(one_z @ bridge.M_full @ one_z)
    return np.array(rows), total_mass


def _equilibrium_checks(label: str, hist: np.ndarray, W: float, total_mass: float,
                        mass_ref: float) -> list[Check]:
    t, R, Fc, inertia, damping = hist.T
    residual = R - Fc - inertia - damping
    return [Check("dynamic_equilibrium", f"{label}: max abs(Σ R_z − Σ F − 1ᵀM a − 1ᵀC v) / W "
                  f"({len(t)} steps; max abs(1ᵀM a) = {np.abs(inertia).max():.3g} N, "
                  f"max abs(1ᵀC v) = {np.abs(damping).max():.3g} N)", float(np.abs(residual).max()),
                  0.0, float(np.abs(residual).max() / W), TOL_EQUILIBRIUM),
            Check("dynamic_equilibrium", f"{label}: total mass 1ᵀ M_full 1 (kg)", total_mass,
                  mass_ref, abs(total_mass - mass_ref) / mass_ref, TOL_EXACT)]


def dynamic_equilibrium() -> list[Check]:
    """Case ``dynamic_equilibrium``: Newmark (average acceleration) keeps the whole bridge in
    vertical equilibrium at the end of every step, Σ R_z − Σ F = 1ᵀ_z (M a + C v) (vehicles'
    part; contact forces press down on the deck), 1e-6 relative to the truck's weight, with a
    truck entering, crossing and leaving on an ISO class C road: on the shipped 3D beam (lane
    2 m off the spine) and on the damped two-span beam."""
    from ..paths import find_shipped
    module, W, axles = _truck()
    road = {"psd": "iso8608", "class": "C", "length": 256, "points": 4096, "seed": 3,
            "tracks": "independent"}
    bridge = find_shipped(BEAM_3D)
    sc = {"bridge": str(bridge), "roughness": road, "static_run": False,
          "vehicles": [{"name": "truck", "module": module, "lane": "lane1", "start": 44.0,
                        "speed": 20.0}],
          "integrator": {"method": "newmark", "dt": 0.002}, "end": {"time": 2.2},
          "outputs": {"reactions": [{"name": "A", "node": 0}, {"name": "B", "node": 20}]}}
    hist, mass = _equilibrium_history(sc, bridge.parent, [(44.0, 20.0, axles)])
    rows = _equilibrium_checks("3D beam", hist, W, mass, 9600.0 * 30.0)
    with tempfile.TemporaryDirectory(prefix="vbgen-equilibrium-") as tmp:
        folder = Path(tmp)
        (folder / "bridge.yaml").write_text(_two_span_yaml(20.0, 28.0, 8, 10, damping=True),
                                            encoding="utf-8")
        sc = {"bridge": "bridge.yaml", "roughness": road, "static_run": False,
              "vehicles": [{"name": "truck", "module": module, "lane": "lane1", "start": 9.0,
                            "speed": 16.0},
                           {"name": "f", "force": 8.0e4, "lane": "lane1", "start": 2.0,
                            "speed": 16.0}],
              "integrator": {"method": "newmark", "dt": 0.002}, "end": {"time": 3.6},
              "outputs": {"reactions": [{"name": "A", "node": 0}, {"name": "B", "node": 8},
                                        {"name": "C", "node": 18}]}}
        hist, mass = _equilibrium_history(sc, folder, [(9.0, 16.0, axles), (2.0, 16.0, [0.0])])
    rows += _equilibrium_checks("two-span beam, truck + force", hist, W + 8.0e4, mass,
                                9600.0 * 48.0)
    return rows


# ================================================================== case 4: cable fan

#: The two-bar truss: supports A, B and apex C (x, z in m), bar areas (m²), steel.
TRUSS = {"A": (0.0, 6.0), "B": (10.0, 6.0), "C": (4.0, 0.0), "area": (0.004, 0.0025),
         "E": 2.0e11, "density": 7850.0}
#: The fan: deck 0 … 24 m (6 elements, 10 t/m) hinged at x = 0, anchor 16 m above the hinge,
#: stays at x = 12 and 24 m (strand, areas m², tensions N).
FAN = {"x": (12.0, 24.0), "h": 16.0, "area": (0.003, 0.005), "T0": (1.5e6, 2.5e6),
       "E": 1.95e11, "density": 9812.5, "deck_mass": 10000.0, "length": 24.0}


def _truss_yaml() -> str:
    t = TRUSS
    return f"""name: two_bar
dimension: 2
materials:
  st: {{E: {t["E"]!r}, nu: 0.3, density: {t["density"]!r}}}
sections:
  b1: {{material: st, A: {t["area"][0]!r}}}
  b2: {{material: st, A: {t["area"][1]!r}}}
nodes:
  - [A, {t["A"][0]!r}, 0.0, {t["A"][1]!r}]
  - [B, {t["B"][0]!r}, 0.0, {t["B"][1]!r}]
  - [C, {t["C"][0]!r}, 0.0, {t["C"][1]!r}]
elements:
  - {{id: CA, type: truss, nodes: [C, A], section: b1}}
  - {{id: CB, type: truss, nodes: [C, B], section: b2}}
supports:
  - {{nodes: [A, B], fix: all}}
"""


def _fan_yaml() -> str:
    f = FAN
    return f"""name: fan
dimension: 3
materials:
  st: {{E: 2.05e11, nu: 0.3, density: 7850.0}}
  strand: {{E: {f["E"]!r}, nu: 0.3, density: {f["density"]!r}}}
sections:
  deck: {{material: st, A: 0.5, Iy: 0.4, Iz: 5.0, J: 0.6, mass_per_length: {f["deck_mass"]!r}}}
  s1: {{material: strand, A: {f["area"][0]!r}}}
  s2: {{material: strand, A: {f["area"][1]!r}}}
nodes:
  - {{id_range: [0, 6], from: [0.0, 0.0, 0.0], to: [{f["length"]!r}, 0.0, 0.0]}}
  - [P, 0.0, 0.0, {f["h"]!r}]
elements:
  - {{id: deck, type: beam, chain: [0, 6], section: deck, deck: true}}
  - {{id: stay1, type: cable, nodes: [3, P], section: s1, tension: {f["T0"][0]!r}}}
  - {{id: stay2, type: cable, nodes: [6, P], section: s2, tension: {f["T0"][1]!r}}}
rigid_links:
  - {{master: 0, slaves: [1, 2, 3, 4, 5, 6]}}
supports:
  - {{node: 0, fix: [ux, uy, uz, rx, rz]}}
  - {{node: P, fix: all}}
lanes:
  - {{name: lane1, chain: [0, 6], direction: 1, approach: 5.0, exit: 5.0}}
"""


def _truss_checks(folder: Path) -> list[Check]:
    """Two-bar truss: N of both bars and the reactions at A and B under P = 100 kN at the apex
    (a static solve of vbgen's model), and N under the self-weight (half of each bar's weight
    at the apex: its consistent mass lumps so)."""
    from ..bridge.forces import ForceSet
    t = TRUSS
    model, _ = _model(_truss_yaml(), folder)
    fs = ForceSet(model)
    fs.add_axial("CA", _element(model, "CA"), "bar CA")
    fs.add_axial("CB", _element(model, "CB"), "bar CB")
    for node in ("A", "B"):
        _add_reaction(fs, model, node, ["Fx", "Fz"])
    fs.finish()
    P = 1.0e5
    u = model.static(model.nodal_load([("C", "uz", -P)]))
    got = np.asarray(fs.Ru @ u).ravel()
    n_ca, n_cb = two_bar_truss(P, t["A"], t["B"], t["C"])
    # a bar pulls its support towards the apex; the support holds it back
    e_a = (np.subtract(t["C"], t["A"])) / np.hypot(*np.subtract(t["C"], t["A"]))
    e_b = (np.subtract(t["C"], t["B"])) / np.hypot(*np.subtract(t["C"], t["B"]))
    reactions = np.concatenate([-n_ca * e_a, -n_cb * e_b])
    lengths = [np.hypot(*np.subtract(t["C"], t[s])) for s in ("A", "B")]
    w_apex = GRAVITY * t["density"] * sum(A * L for A, L in zip(t["area"], lengths)) / 2.0
    dead = two_bar_truss(w_apex, t["A"], t["B"], t["C"])
    return [_line_check("cable_fan", "two-bar truss, 100 kN at the apex: N of CA, CB (N)",
                        [got[:2]], [[n_ca, n_cb]]),
            _line_check("cable_fan", "two-bar truss: reactions Fx, Fz at A and B (N)",
                        [got[2:]], [reactions]),
            _line_check("cable_fan", "two-bar truss: dead N of CA, CB (self-weight, N)",
                        [np.asarray(fs.dead)[:2]], [dead])]


def _fan_reference():
    """Axial rates, geometry and dead-load moment of the fan, by hand (Ernst modulus with
    γ = density·g, the stays' default unit weight; horizontal chord L_h = x_i)."""
    f = FAN
    x, A, T0 = (np.asarray(f[k], float) for k in ("x", "area", "T0"))
    Ls = np.hypot(x, f["h"])
    E_eq = np.array([ernst_modulus(f["E"], f["density"] * GRAVITY, xi, T / Ai)
                     for xi, T, Ai in zip(x, T0, A)])
    k = E_eq * A / Ls
    w_stay = f["density"] * A * Ls * GRAVITY           # half of it at the deck end
    q, X = f["deck_mass"] * GRAVITY, f["length"]
    ez, ex = f["h"] / Ls, -x / Ls
    # moments about +Y at the hinge: deck weight, half stay weights, the tensions T0 at the deck
    moment0 = q * X**2 / 2 + np.sum(x * w_stay / 2) - np.sum(x * T0 * ez)
    weight = q * X + np.sum(w_stay / 2)
    return x, k, T0, ex, ez, moment0, weight


def _fan_checks(folder: Path) -> list[Check]:
    """Fan: influence lines of both stays' N and of the hinge reactions Fx, Fz (unit load at
    positions inside the deck elements), and their dead-load values."""
    from ..bridge.forces import ForceSet
    f = FAN
    model, lane_of = _model(_fan_yaml(), folder)
    fs = ForceSet(model)
    fs.add_axial("stay1", _element(model, "stay1"), "stay1")
    fs.add_axial("stay2", _element(model, "stay2"), "stay2")
    _add_reaction(fs, model, 0, ["Fx", "Fz"])
    # the rigid link's force on the slave the outer stay hangs from (deck end, x = 24 m)
    fs.add_link("end", model.node_index(6), ["Fx", "Fz", "My"], "slave 6")
    fs.finish()
    a = _load_positions(f["length"], 6, [])
    lane = lane_of["lane1"]
    infl = fs.influence(lane, _lane_s(lane, a))
    x, k, T0, ex, ez, moment0, weight = _fan_reference()
    dN, hx, hz, sfx, sfz = rigid_deck_fan(x, f["h"], k, T0, a)
    # with the load off the last deck element only the outer stay acts on that slave (the
    # rigid deck element beside it is unstrained): the link holds it back, with no moment
    far = a <= f["length"] * 5 / 6
    dN0, hx0, hz0, _, _ = rigid_deck_fan(x, f["h"], k, T0, np.zeros(1), P=0.0, moment0=moment0)
    dead_N = T0 + dN0[0]
    dead_h = [hx0[0] - np.sum(T0 * ex), hz0[0] + weight - np.sum(T0 * ez)]
    d = np.asarray(fs.dead)
    E_got = model.elements.props["E_eff"][[_element(model, "stay1"), _element(model, "stay2")]]
    E_ref = k * np.hypot(x, f["h"]) / np.asarray(f["area"])
    return [_line_check("cable_fan", "fan: Ernst modulus of both stays (Pa)", [E_got], [E_ref]),
            _line_check("cable_fan", "fan: influence of ΔN of stay1, stay2 (2 lines)",
                        [infl[:, 0], infl[:, 1]], [dN[:, 0], dN[:, 1]]),
            _line_check("cable_fan", "fan: influence of hinge Fx, Fz (2 lines)",
                        [infl[:, 2], infl[:, 3]], [hx, hz]),
            _line_check("cable_fan", "fan: influence of the link force Fx, Fz, My on the "
                        "outer stay's slave (load off its element)",
                        [infl[far, 4], infl[far, 5], infl[far, 6]],
                        [-sfx[far, 1], -sfz[far, 1], np.zeros(int(far.sum()))],
                        floor=1e-3 * f["length"]),
            _line_check("cable_fan", "fan: dead N of stay1, stay2 (T0 + self-weight, N)",
                        [d[:2]], [dead_N]),
            _line_check("cable_fan", "fan: dead hinge Fx, Fz (N)", [d[2:4]], [dead_h])]


def _fan_scenario_checks(folder: Path) -> list[Check]:
    """The fan in a static run: a scenario's ``members:`` and ``reactions:`` outputs under a
    100 kN force crossing at 10 m/s, force_static − force_dead against the hand calculation."""
    f = FAN
    (folder / "bridge.yaml").write_text(_fan_yaml(), encoding="utf-8")
    P, speed = 1.0e5, 10.0
    sc = {"bridge": "bridge.yaml",
          "vehicles": [{"name": "f", "force": P, "lane": "lane1", "start": 0.0, "speed": speed}],
          "integrator": {"method": "newmark", "dt": 0.01}, "end": {"time": 2.8},
          # the model has one DOF; with bridge_modes ≥ 1 load_scenario asks for
          # min(3·n, ndof − 1) = 0 modes and fails (reported), and dt is given anyway
          "bridge_modes": 0,
          "outputs": {"members": [{"name": "stays", "elements": ["stay1", "stay2"]}],
                      "reactions": [{"name": "hinge", "node": 0, "components": ["Fx", "Fz"]}]}}
    ds = _simulate(sc, folder).dataset
    names = ["stays:stay1.N", "stays:stay2.N", "hinge.Fx", "hinge.Fz"]
    live = (ds["force_static"].sel(force_output=names).values
            - ds["force_dead"].sel(force_output=names).values[None, :])
    a = speed * ds["time"].values - 5.0            # the force's place on the deck
    on = (a >= 0.0) & (a <= f["length"])
    x, k, T0, *_ = _fan_reference()
    dN, hx, hz, _, _ = rigid_deck_fan(x, f["h"], k, T0, a[on], P=P)
    return [_line_check("cable_fan", f"fan, scenario members/reactions: static ΔN of both "
                        f"stays ({int(on.sum())} times)", [live[on, 0], live[on, 1]],
                        [dN[:, 0], dN[:, 1]]),
            _line_check("cable_fan", "fan, scenario: static hinge Fx, Fz",
                        [live[on, 2], live[on, 3]], [hx, hz])]


def cable_fan() -> list[Check]:
    """Case ``cable_fan``: axial forces of a two-bar truss and of a two-stay fan (cables with
    Ernst's modulus and tension stiffness) against hand calculations, 1e-9."""
    with tempfile.TemporaryDirectory(prefix="vbgen-cable-fan-") as tmp:
        folder = Path(tmp)
        (folder / "truss").mkdir()
        (folder / "fan").mkdir()
        (folder / "run").mkdir()
        return (_truss_checks(folder / "truss") + _fan_checks(folder / "fan")
                + _fan_scenario_checks(folder / "run"))


#: The cases of this module, for ``vbgen verify`` (registered with those of cases.py).
CASES = {"influence_lines": influence_lines, "reaction_sums": reaction_sums,
         "dynamic_equilibrium": dynamic_equilibrium, "cable_fan": cable_fan}
