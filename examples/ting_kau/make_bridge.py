"""Generator of the Ting Kau-like cable-stayed bridge model of the paper's case study.

Run ``python examples/ting_kau/make_bridge.py`` to (re)write ``examples/ting_kau/bridge.yaml``
next to this script. The model, its assumed values and their sources, and how it was calibrated
are described in ``examples/ting_kau/README.md``; the numbers it reaches are printed by
``examples/ting_kau/check_model.py``.

The bridge (Guo & Xu 2001, section 4.1; geometry from the designers' and builders' pages,
summarised in examples/ting_kau/README.md and docs/case_study.md):

* spans 127 + 448 + 475 + 127 m, x from the Ting Kau abutment (0) to Tsing Yi (1177);
  single-leg concrete towers at x = 127 (Ting Kau, top +172 m), 575 (central, +200 m) and
  1050 (Tsing Yi, +163 m); deck flat at +70 m; y to the north, z up (docs/conventions.md);
* deck: two carriageways at |y| = 12 m, each a *three-girder model* (paper section 4.1):
  a central girder at the carriageway centroid plus two side girders at the cable planes
  (|y| = 2.6 and 21.4 m). At every deck station the side-girder nodes are rigid-link slaves
  of the central-girder node (the transverse links of the paper = the cross girders at 4.5 m,
  rigid in their plane). Linking cross girders join the two inner side girders every 13.5 m;
* 384 stays (3 towers × 4 planes × 2 sides × 16) and the stabilising cables (two longitudinal
  cables each way from the central tower head to deck level at the side towers; two
  transverse cables per tower) as cable elements with their dead-load tension and the Ernst
  modulus;
* towers: tapered hollow concrete boxes, 3D Timoshenko beams, fixed at z = 0; a rigid
  deck-level cross beam carries the bearings and the cable anchors; the stay anchors at the
  tower head are rigid offsets at y = ±1.5 m;
* bearings: stiff two-node springs between seats on the tower cross beam and the coincident
  deck points (vertical under both side girders, lateral at the inner side girder;
  longitudinal only at the central tower, the deck floats at the side towers); end piers hold
  the deck vertically (with uplift), laterally and in torsion, free longitudinally.

Everything that is not in a source is an engineering assumption; those carry ``# A:`` below
and are tabulated in the README with their reasons. The calibrated values carry ``# CAL:``.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, field, fields, replace
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
G_ACC = 9.80  # m/s², as the paper's Table 1 weights (682.53 kN per vehicle)


# --------------------------------------------------------------------------------------------
# Parameters
# --------------------------------------------------------------------------------------------
@dataclass
class Params:
    """All the numbers of the model. Units SI. See README.md for the source of each."""

    # geometry (V: verified in a public source; B: the paper)
    spans: tuple = (127.0, 448.0, 475.0, 127.0)             # V, B
    tower_tops: tuple = (172.0, 200.0, 163.0)               # B (sea level)
    deck_z: float = 70.0                                    # A: deck level (flat)
    y_central: float = 12.0                                 # A/M: carriageway centroid
    y_inner: float = 2.6                                    # A/M: inner cable plane / girder
    y_outer: float = 21.4                                   # A/M: outer cable plane / girder
    station: float = 6.75                                   # A: deck station spacing (half of 13.5 m)
    link_pitch: float = 13.5                                # B: linking cross girders every 13.5 m

    # deck, per carriageway (steel-equivalent, E steel)
    E_steel: float = 205e9
    G_steel: float = 79e9
    # central girder: the concrete slab (steel-equivalent) and the cross girders
    A_c: float = 0.69            # A: 17.7 m × 0.23 m slab / n = 5.9
    Iv_c: float = 0.03           # A: slab + cross girders, own vertical bending
    Ilat_c: float = 17.5         # A: slab in-plane bending (0.23·17.7³/12/5.9 ≈ 18 m⁴)
    J_c: float = 0.016           # A: St Venant torsion of the open grillage + slab
    # each side girder: the 1.75 m steel plate girder with its share of slab (composite)
    A_s: float = 0.15            # A
    Iv_s: float = 0.20           # A: composite edge girder; 2·0.20 + 0.03 = 0.43 m⁴ per carriageway
    Ilat_s: float = 0.01         # A
    J_s: float = 0.001           # A
    deck_stiffness_factor: float = 1.0   # CAL: multiplies A, I, J of all deck girders
    # deck mass per carriageway: central girder and each side girder (kg/m)
    m_c: float = 10.0e3          # A: slab + surfacing share
    m_s: float = 3.85e3          # A: steel girder + parapet + slab edge share, each side
    im_c: float = 0.0            # A: the polar mass moment comes from the side-girder masses
    deck_mass_factor: float = 1.31       # CAL: multiplies m_c, m_s, im_c

    # linking cross girders between the carriageways
    A_link: float = 0.04
    Iv_link: float = 1e-6       # CAL/A: moment-free (pinned) links, see README
    Ih_link: float = 0.01
    J_link: float = 0.001
    m_link: float = 0.0          # A: their mass is in the deck mass per metre

    # towers: concrete hollow rectangles (long × trans × wall) at base, deck and top
    E_conc: float = 38e9
    G_conc: float = 38e9 / 2.4   # ν = 0.2
    rho_conc: float = 2500.0
    sec_base: tuple = (10.0, 8.0, 1.0)   # A
    sec_deck: tuple = (8.0, 6.0, 0.8)    # A
    sec_top: tuple = (6.0, 4.5, 0.6)     # A
    tower_Ilong_factor: float = 2.0      # CAL
    tower_Itrans_factor: float = 2.04    # CAL
    tower_head_mass: float = 170e3       # B: steel tower head, each tower
    tower_dz: float = 7.0                # A: tower element length below the anchorage zone

    # stays
    E_cable: float = 195e9
    rho_cable: float = 1.25 * 7850.0     # A: strands + sheath/wax
    sigma_dl: float = 434e6              # CAL: dead-load stress in the stays
    anchor_first: float = 13.5           # B: first deck anchor 13.5 m from the tower
    anchor_mid_gap: float = 6.75         # A: last main-span anchor 6.75 m short of mid-span
    side_first: float = 13.0             # A: side-span anchors ...
    side_spacing: float = 7.4            # A: ... at 7.4 m, last one 3 m from the end pier
    tower_anchor_y: float = 1.5          # A
    tower_anchor_top: float = 3.0        # A: first anchor 3 m below the top
    tower_anchor_dz: float = 2.5         # A
    n_stays: int = 16                    # B: 384 = 3 × 4 × 2 × 16

    # stabilising cables
    A_long: float = 124e-4               # CAL: each of 2 cables each way (notes: 135 cm²)
    sigma_long: float = 500e6            # A
    A_trans: float = 113e-4              # A
    sigma_trans: float = 450e6           # A
    trans_height: float = 0.6            # A: anchor height on the tower, fraction above deck
    trans_y: float = 25.0                # A: deck-level cross-beam ends

    # bearings (two-node springs at the towers), N/m
    k_bearing: float = 1e10              # A: stiff (rocker bearings / hold-downs), N/m

    # lanes (north carriageway, traffic in +X)
    lane_edge: float = 2.5               # A: 1.5 m anchorage zone + 1.0 m strip from the inner girder
    lane_width: float = 3.65             # A: Hong Kong expressway lane
    lane_approach: float = 200.0         # A: ground before the bridge (covers the 120 m convoy)
    lane_exit: float = 200.0             # A: ground after the bridge

    # Rayleigh damping, eq. (1): 1 % at two frequencies spanning the band that matters
    damping_ratio: float = 0.01          # B
    damping_f1: float = 0.189            # B: first vertical frequency
    damping_f2: float = 2.0              # A: upper end of the vehicle-relevant band

    def tower_x(self) -> list[float]:
        """x of the three towers."""
        s = self.spans
        return [s[0], s[0] + s[1], s[0] + s[1] + s[2]]

    def points_ab(self) -> list[float]:
        """x of the paper's points A and B: the middle sections of the two main spans."""
        tx = self.tower_x()
        return [0.5 * (tx[0] + tx[1]), 0.5 * (tx[1] + tx[2])]

    def length(self) -> float:
        """Overall deck length."""
        return float(sum(self.spans))


# --------------------------------------------------------------------------------------------
# A format-neutral description of the model
# --------------------------------------------------------------------------------------------
@dataclass
class Model:
    """Nodes, elements and supports as plain lists (written to YAML by :func:`to_yaml_dict`)."""

    nodes: dict = field(default_factory=dict)         # id -> (x, y, z)
    beams: list = field(default_factory=list)         # dicts: id, n1, n2, section, orient, group
    sections: dict = field(default_factory=dict)      # name -> dict of properties
    trusses: list = field(default_factory=list)       # cables: id, n1, n2, A, tension, group
    springs: list = field(default_factory=list)       # dicts: id, n1, n2, k {dir: N/m}
    rigid: list = field(default_factory=list)         # (master, slave)
    restraints: list = field(default_factory=list)    # (node, "ux uy ...")
    masses: list = field(default_factory=list)        # (node, mass)
    deck_central: dict = field(default_factory=dict)  # "N"/"S" -> list of node ids along x
    stations: np.ndarray | None = None
    info: dict = field(default_factory=dict)

    def add_node(self, nid: str, x: float, y: float, z: float) -> str:
        """Add a node (coordinates rounded to mm so that the YAML is stable)."""
        self.nodes[nid] = (round(float(x), 4), round(float(y), 4), round(float(z), 4))
        return nid


def hollow_rect(a: float, b: float, t: float) -> dict:
    """Area, I about the axis normal to ``a`` (bending in the a direction), I for b, J, shear areas.

    ``a`` is the section's extent along the longitudinal bridge axis X, ``b`` along Y.
    J is Bredt's thin-walled formula 4 A_m² / ∮ds/t.
    """
    A = a * b - (a - 2 * t) * (b - 2 * t)
    I_a = (b * a**3 - (b - 2 * t) * (a - 2 * t) ** 3) / 12.0   # bending with displacement along a
    I_b = (a * b**3 - (a - 2 * t) * (b - 2 * t) ** 3) / 12.0   # bending with displacement along b
    am, bm = a - t, b - t
    J = 4 * (am * bm) ** 2 / (2 * (am + bm) / t)
    # shear areas: the two webs parallel to the shear direction
    As_a = 2 * a * t
    As_b = 2 * b * t
    return {"A": A, "I_a": I_a, "I_b": I_b, "J": J, "As_a": As_a, "As_b": As_b}


def _deck_stations(p: Params, anchor_x: list[float]) -> np.ndarray:
    """Deck stations: a 6.75 m grid, every stay anchor, the towers, points A and B, both ends.

    Grid points closer than 2 m to an anchor or tower are dropped so that no element is
    needlessly short.
    """
    L = p.length()
    special = sorted(set([round(x, 4) for x in anchor_x] + [round(x, 4) for x in p.tower_x()]
                         + [round(x, 4) for x in p.points_ab()] + [0.0, round(L, 4)]))
    grid = np.arange(0.0, L + 1e-9, p.station)
    keep = [g for g in grid if min(abs(g - s) for s in special) >= 2.0]
    xs = np.array(sorted(set(special) | set(round(float(g), 4) for g in keep)))
    return xs


def _anchor_layout(p: Params) -> list[dict]:
    """Stay anchor pairs: for each tower and side, 16 deck x positions (k = 1 nearest the tower).

    Main spans: the first anchor 13.5 m from the tower, then evenly to 6.75 m short of
    mid-span. Side spans: 7.4 m spacing from 13 m, the last 3 m from the end pier.
    """
    tx = p.tower_x()
    L = p.length()
    out = []
    for it, xt in enumerate(tx):
        for side in (-1, +1):
            if (it == 0 and side == -1) or (it == 2 and side == +1):
                d = [p.side_first + k * p.side_spacing for k in range(p.n_stays)]
                kind = "back"
            else:
                half = (tx[it + 1] - xt) / 2 if side == +1 else (xt - tx[it - 1]) / 2
                span_end = half - p.anchor_mid_gap
                step = (span_end - p.anchor_first) / (p.n_stays - 1)
                d = [p.anchor_first + k * step for k in range(p.n_stays)]
                kind = "main"
            xs = [xt + side * dk for dk in d]
            assert all(0 < x < L for x in xs)
            out.append({"tower": it, "side": side, "kind": kind, "x": xs, "d": d})
    return out


def build(p: Params) -> Model:
    """Build the model from the parameters (pure function of ``p``)."""
    m = Model()
    tx = p.tower_x()
    L = p.length()
    layout = _anchor_layout(p)
    anchor_x = [x for grp in layout for x in grp["x"]]
    xs = _deck_stations(p, anchor_x)
    m.stations = xs
    deck_mass = 2 * (p.m_c + 2 * p.m_s) * p.deck_mass_factor     # kg/m, both carriageways
    m.info["deck_mass_per_m"] = deck_mass

    # ---- deck sections ----------------------------------------------------------------------
    f = p.deck_stiffness_factor
    fm = p.deck_mass_factor
    m.sections["deck_central"] = dict(
        E=p.E_steel, G=p.G_steel, A=p.A_c * f, Iy=p.Iv_c * f, Iz=p.Ilat_c * f, J=p.J_c * f,
        # A: vertical shear through the cross-girder webs (small share), lateral through the slab
        Ay=0.5 * p.A_c * f, Az=0.05 * f,
        mass_per_length=p.m_c * fm, polar_mass_per_length=p.im_c * fm)
    m.sections["deck_side"] = dict(
        E=p.E_steel, G=p.G_steel, A=p.A_s * f, Iy=p.Iv_s * f, Iz=p.Ilat_s * f, J=p.J_s * f,
        # A: vertical shear through the 1.75 m × 20 mm web
        Ay=0.02 * f, Az=0.035 * f,
        mass_per_length=p.m_s * fm, polar_mass_per_length=0.0)
    m.sections["deck_link"] = dict(
        E=p.E_steel, G=p.G_steel, A=p.A_link, Iy=p.Iv_link, Iz=p.Ih_link, J=p.J_link,
        Ay=0.02, Az=0.02, mass_per_length=p.m_link, polar_mass_per_length=0.0)

    # ---- deck nodes, girders and rigid links -------------------------------------------------
    lines = {"N": +1, "S": -1}
    for cw, sgn in lines.items():
        m.deck_central[cw] = []
        for i, x in enumerate(xs):
            c = m.add_node(f"D{cw}C{i:03d}", x, sgn * p.y_central, p.deck_z)
            a = m.add_node(f"D{cw}I{i:03d}", x, sgn * p.y_inner, p.deck_z)
            b = m.add_node(f"D{cw}O{i:03d}", x, sgn * p.y_outer, p.deck_z)
            m.rigid.append((c, a))
            m.rigid.append((c, b))
            m.deck_central[cw].append(c)
        for i in range(len(xs) - 1):
            for part, sec in (("C", "deck_central"), ("I", "deck_side"), ("O", "deck_side")):
                m.beams.append(dict(id=f"G{cw}{part}{i:03d}", n1=f"D{cw}{part}{i:03d}",
                                    n2=f"D{cw}{part}{i + 1:03d}", section=sec,
                                    orient=(0.0, 1.0, 0.0), group="deck"))
    # linking cross girders every 13.5 m, not within 4 m of a tower (the tower is in the gap)
    for i, x in enumerate(xs):
        k = x / p.link_pitch
        if abs(k - round(k)) < 1e-6 and min(abs(x - t) for t in tx) > 4.0 and 0 < x < L:
            m.beams.append(dict(id=f"XL{i:03d}", n1=f"DSI{i:03d}", n2=f"DNI{i:03d}",
                                section="deck_link", orient=(1.0, 0.0, 0.0), group="deck_link"))
    # end piers: vertical (with uplift), lateral and torsion held, free longitudinally
    for cw in lines:
        for i in (0, len(xs) - 1):
            m.restraints.append((f"D{cw}C{i:03d}", "uy uz rx"))

    def station_index(x: float) -> int:
        i = int(np.argmin(np.abs(xs - x)))
        assert abs(xs[i] - x) < 1e-3, x
        return i

    # ---- towers -------------------------------------------------------------------------------
    tower_nodes = []
    for it, (xt, ztop) in enumerate(zip(tx, p.tower_tops)):
        z_anchor = [ztop - p.tower_anchor_top - k * p.tower_anchor_dz for k in range(p.n_stays)]
        z_low = z_anchor[-1]
        z_tr = p.deck_z + p.trans_height * (ztop - p.deck_z)
        zs = set([0.0, p.deck_z, ztop, round(z_tr, 4)] + [round(z, 4) for z in z_anchor])
        n1 = max(1, round(p.deck_z / p.tower_dz))
        zs |= set(np.round(np.linspace(0, p.deck_z, n1 + 1), 4))
        n2 = max(1, round((z_low - p.deck_z) / p.tower_dz))
        zs |= set(np.round(np.linspace(p.deck_z, z_low, n2 + 1), 4))
        zs = sorted(zs)
        # drop levels closer than 1.5 m to a required level (the transverse-cable anchor)
        req = set([0.0, p.deck_z, ztop, round(z_tr, 4)] + [round(z, 4) for z in z_anchor])
        zs = [z for z in zs if z in req or min(abs(z - r) for r in req) >= 1.5]
        ids = []
        for j, z in enumerate(zs):
            ids.append(m.add_node(f"T{it}_{j:02d}", xt, 0.0, z))
        tower_nodes.append((ids, zs))
        for j in range(len(zs) - 1):
            zmid = 0.5 * (zs[j] + zs[j + 1])
            sec = _tower_section(p, zmid, ztop)
            name = f"tower{it}_{j:02d}"
            m.sections[name] = sec
            # orient = X: local y' = X, z' = Y (see _tower_section)
            m.beams.append(dict(id=f"TW{it}_{j:02d}", n1=ids[j], n2=ids[j + 1], section=name,
                                orient=(1.0, 0.0, 0.0), group="tower"))
        m.restraints.append((ids[0], "ux uy uz rx ry rz"))
        zi = {z: nid for nid, z in zip(ids, zs)}
        deck_node = zi[p.deck_z]
        # tower head steel: lumped over the anchorage levels
        for z in z_anchor:
            m.masses.append((zi[round(z, 4)], p.tower_head_mass / p.n_stays))
        # rigid stay anchors at y = ±1.5 m
        for k, z in enumerate(z_anchor):
            for sgn, tag in ((+1, "N"), (-1, "S")):
                a = m.add_node(f"TA{it}{tag}{k:02d}", xt, sgn * p.tower_anchor_y, z)
                m.rigid.append((zi[round(z, 4)], a))
        # top anchors of the longitudinal stabilisers (central tower)
        if it == 1:
            for sgn, tag in ((+1, "N"), (-1, "S")):
                a = m.add_node(f"TS{it}{tag}", xt, sgn * p.tower_anchor_y, ztop)
                m.rigid.append((zi[ztop], a))
        # deck-level cross beam (rigid arms from the tower node at deck level). Its bearing
        # seats coincide with the deck points they support and are joined to them by springs.
        i_dk = station_index(xt)
        for sgn, tag in ((+1, "N"), (-1, "S")):
            for part, yy in (("I", p.y_inner), ("O", p.y_outer)):
                seat = m.add_node(f"TB{it}{tag}{part}", xt, sgn * yy, p.deck_z)
                m.rigid.append((deck_node, seat))
                k = {"uz": p.k_bearing}
                if part == "I":
                    k["uy"] = p.k_bearing        # lateral restraint at the inner girder
                if it == 1 and part == "I":
                    k["ux"] = p.k_bearing        # longitudinal fixity at the central tower only
                m.springs.append(dict(id=f"BR{it}{tag}{part}", n1=seat,
                                      n2=f"D{tag}{part}{i_dk:03d}", k=k))
            tr = m.add_node(f"TT{it}{tag}", xt, sgn * p.trans_y, p.deck_z)
            m.rigid.append((deck_node, tr))
            if it in (0, 2):
                ls = m.add_node(f"TLS{it}{tag}", xt, sgn * p.tower_anchor_y, p.deck_z)
                m.rigid.append((deck_node, ls))
        # transverse stabilising cables: tower at z_tr -> cross-beam ends
        for sgn, tag in ((+1, "N"), (-1, "S")):
            _cable(m, f"CT{it}{tag}", zi[round(z_tr, 4)], f"TT{it}{tag}", p.A_trans,
                   p.sigma_trans, "stabiliser_transverse")

    # ---- stays --------------------------------------------------------------------------------
    g = G_ACC
    w_plane = deck_mass * g / 4.0          # N/m carried by each cable plane
    main_h = {}                            # (tower, k) -> horizontal component of main stays
    stays = []
    for grp in layout:
        it, side = grp["tower"], grp["side"]
        xt = tx[it]
        ztop = p.tower_tops[it]
        xs_a = grp["x"]
        for k, xa in enumerate(xs_a):
            # k = 0 nearest the tower anchors lowest: the longest stay anchors highest
            z_t = ztop - p.tower_anchor_top - (p.n_stays - 1 - k) * p.tower_anchor_dz
            # tributary length along the deck
            if k == 0:
                trib = 0.5 * abs(xs_a[1] - xs_a[0]) + 0.5 * abs(xs_a[0] - xt)
            elif k == p.n_stays - 1:
                trib = abs(xs_a[k] - xs_a[k - 1])
            else:
                trib = 0.5 * abs(xs_a[k + 1] - xs_a[k - 1])
            stays.append(dict(it=it, side=side, kind=grp["kind"], k=k, xa=xa, z_t=z_t, trib=trib))
    # main-span tensions by the tributary rule; horizontal components per tower and rank
    for s in stays:
        if s["kind"] == "main":
            dx = abs(s["xa"] - tx[s["it"]])
            dz = s["z_t"] - p.deck_z
            L_ch = math.hypot(dx, dz)
            T = w_plane * s["trib"] * L_ch / dz
            s["T"] = T
            main_h.setdefault((s["it"], s["k"]), []).append(T * dx / L_ch)
    for s in stays:
        dx = abs(s["xa"] - tx[s["it"]])
        dz = s["z_t"] - p.deck_z
        L_ch = math.hypot(dx, dz)
        H = float(np.mean(main_h[(s["it"], s["k"])]))
        if s["kind"] == "back":
            s["T"] = H * L_ch / dx       # back stay balances the main stay's horizontal pull
        elif s["it"] == 1:
            s["T"] = H * L_ch / dx       # central tower: both sides take the mean
    for s in stays:
        it, k = s["it"], s["k"]
        i_dk = station_index(s["xa"])
        side_tag = "W" if s["side"] < 0 else "E"
        for cw, sgn in lines.items():
            tower_anchor = f"TA{it}{cw}{p.n_stays - 1 - k:02d}"
            for part in ("I", "O"):
                # 4 planes: each deck anchor point takes a quarter of the deck weight
                _cable(m, f"S{it}{side_tag}{cw}{part}{k:02d}", tower_anchor,
                       f"D{cw}{part}{i_dk:03d}", None, p.sigma_dl, "stay", tension=s["T"])
    # ---- longitudinal stabilisers: central tower head -> deck level at the side towers ---------
    for it_side in (0, 2):
        for cw in ("N", "S"):
            _cable(m, f"CL{it_side}{cw}", f"TS1{cw}", f"TLS{it_side}{cw}", p.A_long,
                   p.sigma_long, "stabiliser_longitudinal")
    m.info["n_stays"] = sum(1 for t in m.trusses if t["group"] == "stay")
    return m


def _cable(m: Model, cid: str, n1: str, n2: str, area: float | None, sigma: float,
           group: str, tension: float | None = None) -> None:
    """Add a cable: area from the tension and stress, or tension from the area and stress."""
    if area is None:
        area = tension / sigma
    if tension is None:
        tension = area * sigma
    m.trusses.append(dict(id=cid, n1=n1, n2=n2, A=area, tension=tension, group=group))


def _tower_section(p: Params, z: float, ztop: float) -> dict:
    """Tapered hollow box at height z: linear base → deck, deck → top."""
    if z <= p.deck_z:
        t = z / p.deck_z
        a0, a1 = p.sec_base, p.sec_deck
    else:
        t = (z - p.deck_z) / (ztop - p.deck_z)
        a0, a1 = p.sec_deck, p.sec_top
    a, b, w = [(1 - t) * u + t * v for u, v in zip(a0, a1)]
    s = hollow_rect(a, b, w)
    # element axis Z, orient X: y' = X, z' = Y.  Iy is bending about y' = X (displacement in Y,
    # transverse), Iz about z' = Y (displacement in X, longitudinal).
    return dict(E=p.E_conc, G=p.G_conc, A=s["A"], Iy=s["I_b"] * p.tower_Itrans_factor,
                Iz=s["I_a"] * p.tower_Ilong_factor, J=s["J"], Ay=s["As_a"], Az=s["As_b"],
                mass_per_length=p.rho_conc * s["A"],
                polar_mass_per_length=p.rho_conc * (s["I_a"] + s["I_b"]))


# --------------------------------------------------------------------------------------------
# YAML output (docs/bridge-format.md)
# --------------------------------------------------------------------------------------------
def _num(v: float) -> str:
    """A number as YAML text: short, exact enough (9 significant digits), always a float/int."""
    if float(v).is_integer() and abs(v) < 1e15:
        return str(int(v)) if abs(v) < 1e6 else f"{v:.9g}"
    return f"{v:.9g}"


def _flow(d: dict) -> str:
    return "{" + ", ".join(f"{k}: {_num(v) if isinstance(v, (int, float)) else v}"
                           for k, v in d.items()) + "}"


def to_yaml_text(m: Model, p: Params) -> str:
    """The bridge file text. Deterministic: the same parameters give the same bytes."""
    out: list[str] = []
    w = out.append
    w("# Ting Kau-like cable-stayed bridge (Guo & Xu 2001, section 4.1).")
    w("# GENERATED by examples/ting_kau/make_bridge.py - do not edit; change the script and rerun it.")
    w("# Assumed values, their sources and the calibration: examples/ting_kau/README.md.")
    ia, ib = (int(np.argmin(np.abs(m.stations - x))) for x in p.points_ab())
    w(f"# Points A and B of the paper (middle sections of the 448 m and 475 m main spans, x = "
      f"{_num(m.stations[ia])} and {_num(m.stations[ib])} m):")
    w(f"# central girders DNC{ia:03d} / DNC{ib:03d} (north, loaded carriageway) and DSC{ia:03d} / "
      f"DSC{ib:03d} (south).")
    w("name: ting_kau")
    w("description: >-")
    w("  Three-tower cable-stayed bridge, 127 + 448 + 475 + 127 m, twin three-girder deck,")
    w("  384 stays, longitudinal and transverse stabilising cables, single-leg towers.")
    w("type: frame")
    w("dimension: 3")
    w("mass_matrix: consistent")
    w("gravity: 9.81")
    w("materials:")
    w(f"  deck_steel: {_flow(dict(E=p.E_steel, G=p.G_steel, density=7850.0))}")
    w(f"  concrete: {_flow(dict(E=p.E_conc, G=p.G_conc, density=p.rho_conc))}")
    w(f"  cable_steel: {_flow(dict(E=p.E_cable, nu=0.3, density=p.rho_cable))}")
    # cables: one section per distinct area (as written, 9 significant digits) and group
    areas: dict[tuple[str, float], str] = {}
    for t in m.trusses:
        key = (t["group"], float(f"{t['A']:.9g}"))
        if key not in areas:
            n_group = sum(1 for g, _ in areas if g == t["group"])
            areas[key] = f"cable_{t['group']}_{n_group:03d}"
        t["section"] = areas[key]
    w("sections:")
    for name, s in m.sections.items():
        mat = "concrete" if name.startswith("tower") else "deck_steel"
        d = dict(material=mat, theory="timoshenko")
        d.update({k: s[k] for k in ("A", "Iy", "Iz", "J", "Ay", "Az", "mass_per_length",
                                    "polar_mass_per_length")})
        w(f"  {name}: {_flow(d)}")
    for (_, a), name in areas.items():
        w(f"  {name}: {_flow(dict(material='cable_steel', A=a))}")
    w("nodes:")
    for nid, (x, y, z) in m.nodes.items():
        w(f"  - [{nid}, {_num(x)}, {_num(y)}, {_num(z)}]")
    w("elements:")
    # deck girders and towers as chains (one entry per line of consecutive elements)
    chains: dict[tuple, list] = {}
    for b in m.beams:
        if b["group"] == "deck":
            key = (b["id"][:3], b["section"], b["orient"], True)
        elif b["group"] == "tower":
            key = (b["id"], b["section"], b["orient"], False)
        else:
            key = (b["id"], b["section"], b["orient"], False)
        chains.setdefault(key, []).append(b)
    for (cid, sec, orient, deck), bs in chains.items():
        nodes = [bs[0]["n1"]] + [b["n2"] for b in bs]
        o = "[" + ", ".join(_num(v) for v in orient) + "]"
        flag = ", deck: true" if deck else ""
        w(f"  - {{id: {cid}, type: beam, section: {sec}, orientation: {o}{flag},")
        w(f"     nodes: [{', '.join(nodes)}]}}")
    for t in m.trusses:
        w(f"  - {{id: {t['id']}, type: cable, nodes: [{t['n1']}, {t['n2']}], section: {t['section']}, "
          f"tension: {_num(t['tension'])}, ernst: true, mass: lumped}}")
    for s in m.springs:
        w(f"  - {{id: {s['id']}, type: spring, nodes: [{s['n1']}, {s['n2']}], k: {_flow(s['k'])}}}")
    w("rigid_links:")
    masters: dict[str, list] = {}
    for ma, sl in m.rigid:
        masters.setdefault(ma, []).append(sl)
    for ma, sls in masters.items():
        w(f"  - {{master: {ma}, slaves: [{', '.join(sls)}]}}")
    w("supports:")
    for nid, dirs in m.restraints:
        w(f"  - {{node: {nid}, fix: [{', '.join(dirs.split())}]}}")
    w("masses:")
    for nid, mass in m.masses:
        w(f"  - {{node: {nid}, mass: {_num(mass)}}}")
    w("lanes:")
    w("  # Lanes of the north carriageway (traffic in +X keeps left, so this is the carriageway")
    w("  # left of the centreline for +X travel). Lane 1 is next to the central gap; layout from")
    w("  # the inner girder: 1.5 m anchorage zone, 1.0 m strip, 3 x 3.65 m lanes, 3.3 m shoulder.")
    w("  # Offsets are from the central girder (first line), left of travel positive.")
    for name, y in lane_centres(p).items():
        w(f"  - {{name: {name}, girders: [{{elements: GNC}}, {{elements: GNI}}, {{elements: GNO}}],")
        w(f"     offset: {_num(round(y - p.y_central, 4))}, direction: 1, approach: {_num(p.lane_approach)}, "
          f"exit: {_num(p.lane_exit)}}}")
    w("  # Lanes 4-6 of the south carriageway, traffic in -X (direction -1: s runs against the")
    w("  # girders' node order), the mirror image of lanes 1-3: lane 4 next to the central gap.")
    w("  # Left of travel is -Y there, so the same offsets from the south central girder.")
    for k, (name, y) in enumerate(lane_centres(p).items()):
        w(f"  - {{name: lane{k + 4}, girders: [{{elements: GSC}}, {{elements: GSI}}, {{elements: GSO}}],")
        w(f"     offset: {_num(round(y - p.y_central, 4))}, direction: -1, approach: {_num(p.lane_approach)}, "
          f"exit: {_num(p.lane_exit)}}}")
    w("damping:")
    w(f"  frequencies: [{_num(p.damping_f1)}, {_num(p.damping_f2)}]")
    w(f"  ratios: [{_num(p.damping_ratio)}, {_num(p.damping_ratio)}]")
    return "\n".join(out) + "\n"


def lane_centres(p: Params) -> dict[str, float]:
    """Global y of the centre lines of lanes 1-3 of the north carriageway."""
    y0 = p.y_inner + p.lane_edge
    return {f"lane{k + 1}": round(y0 + (k + 0.5) * p.lane_width, 4) for k in range(3)}


def _overrides(items: list[str]) -> dict:
    """NAME=VALUE pairs for :class:`Params` (numbers only; for sensitivity studies)."""
    known = {f.name: f for f in fields(Params)}
    out = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or name not in known or known[name].type not in ("float", "int"):
            numeric = sorted(k for k, f in known.items() if f.type in ("float", "int"))
            raise SystemExit(f"--set {item!r}: expected NAME=NUMBER with NAME one of {', '.join(numeric)}")
        try:
            out[name] = int(value) if known[name].type == "int" else float(value)
        except ValueError:
            raise SystemExit(f"--set {item!r}: {value!r} is not a number") from None
    return out


def main(argv: list[str] | None = None) -> int:
    """Write bridge.yaml (or the path given with -o), optionally with changed parameters."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("-o", "--output", default=str(HERE / "bridge.yaml"))
    ap.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="change a numeric parameter of Params (sensitivity studies; write with -o "
                         "elsewhere so that the committed bridge.yaml stays the calibrated one)")
    args = ap.parse_args(argv)
    p = replace(Params(), **_overrides(args.set))
    m = build(p)
    text = to_yaml_text(m, p)
    Path(args.output).write_text(text, encoding="utf-8")
    print(f"wrote {args.output}: {len(m.nodes)} nodes, {len(m.beams)} beams, "
          f"{len(m.trusses)} cables ({m.info['n_stays']} stays), {len(m.springs)} bearings, "
          f"deck mass {m.info['deck_mass_per_m'] / 1e3:.1f} t/m")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
