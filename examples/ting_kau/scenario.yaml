# The run of Guo & Xu (2001), section 4.5-4.6: five identical tractor-trailers in line on lane 2
# of the Ting Kau-like bridge (bridge.yaml, built by make_bridge.py), a good road, Wilson-theta.
# One run of the case study; study.yaml varies the speed (40, 60, 80 km/h) and the roughness
# seed (five realisations). `vbgen casestudy examples/ting_kau/study.yaml -o OUTDIR` runs them
# all; docs/case_study.md explains every choice below. Units SI, signs docs/conventions.md.
description: >-
  Five Table 1 tractor-trailers at 10 m gaps on lane 2 of the Ting Kau-like bridge,
  good road (A_r = 20e-6 m^3/cycle), Wilson-theta 1.4, dt 0.02 s.
bridge: bridge.yaml
# Damping: the bridge file's Rayleigh pair, 1 % at 0.189 Hz and 2.0 Hz (below 1 % between
# them, 0.56 % at its minimum near 0.61 Hz). No override here.

# Lane 2 is the middle lane of the north carriageway (bridge.yaml `lanes:`): centre line at
# y = 10.575 m, i.e. offset -1.425 m (to the right of travel) from that carriageway's central
# girder (y = 12.0 m); travel in +x; 200 m of ground before and after the bridge (s = 0..200 m
# approach, the deck from s = 200 m to s = 1377 m, lane length 1577 m).
#
# Start positions: `start` is the lane coordinate s of the vehicle-frame origin (under the
# tractor CG) at t = 0. The front axle is 1.6 m ahead of it and the last axle 14.4 m behind
# (16 m from first to last axle); 10 m gaps between vehicles make a 26 m pitch. The first
# vehicle's front axle starts at s = 150 m, 50 m before the bridge, the last vehicle's last axle
# at s = 30 m: every vehicle starts on the approach, in static equilibrium on the rough road,
# and rolls onto the deck smoothly.
vehicles:
  - {name: truck1, vehicle: ../../vehicles/tractor_trailer.yaml, module: vbgen_generated.tractor_trailer,
     lane: lane2, start: 148.4, speed_kmh: 40}
  - {name: truck2, vehicle: ../../vehicles/tractor_trailer.yaml, module: vbgen_generated.tractor_trailer,
     lane: lane2, start: 122.4, speed_kmh: 40}
  - {name: truck3, vehicle: ../../vehicles/tractor_trailer.yaml, module: vbgen_generated.tractor_trailer,
     lane: lane2, start: 96.4, speed_kmh: 40}
  - {name: truck4, vehicle: ../../vehicles/tractor_trailer.yaml, module: vbgen_generated.tractor_trailer,
     lane: lane2, start: 70.4, speed_kmh: 40}
  - {name: truck5, vehicle: ../../vehicles/tractor_trailer.yaml, module: vbgen_generated.tractor_trailer,
     lane: lane2, start: 44.4, speed_kmh: 40}

# The good road of section 4.4: eq. (5), A_r = 20e-6 m^3/cycle, 2048 m, 16 384 points; the two
# wheel tracks follow the same profile (the paper generates one profile). The seed picks the
# realisation (study.yaml: seeds 1-5). average_of: 1 is one realisation per run; the paper ran
# on the average of five (its Fig. 4), whose variance is a fifth of one realisation's:
# study_paper_profile.yaml sets average_of: 5 to reproduce that (docs/case_study.md).
roughness: {psd: eq5, Ar: 20.0e-6, length: 2048, points: 16384, seed: 1, tracks: identical,
            average_of: 1}

# Section 4.5: Wilson-theta, theta = 1.4, dt = 0.02 s (the paper's step; it is coarse for the
# 3.2 Hz vehicle modes and the run says so, see docs/case_study.md).
integrator: {method: wilson, theta: 1.4, dt: 0.02}
solver: fast

# Until the last vehicle's last axle is 20 m past the end of the bridge (the first vehicle's
# front axle is then 1517 m along the 1577 m lane).
end: {last_axle_past_bridge_end: 20.0}

# Outputs. Points A and B (paper Figs. 1-2): the middles of the middle sections of the 448 m
# and 475 m main spans, deck stations x = 351 m and 812.5 m; the loaded (north) carriageway's
# central girder nodes DNC060 / DNC136 and the south ones DSC060 / DSC136. Torsion of a section:
# the whole deck section's rotation (w_N - w_S) / (y_N - y_S) from the two central girders
# (right-handed about +x, docs/conventions.md), and the loaded carriageway's own rx at the
# north node as well.
outputs:
  points:
    - {name: A, north: DNC060, south: DSC060}
    - {name: B, north: DNC136, south: DSC136}
  vehicle: {name: truck1, dof: tractor.z}
  contact_forces: true
  # Section forces, reactions and stay forces (docs/section-forces.md), tabulated by the case
  # study beside Table 2 (docs/case_study.md, "Section forces, reactions and stay ranges"; the
  # paper gives none of them). Signs docs/conventions.md. Few stations: each costs every step.
  # Bending moment My (sagging positive) at A and B in the three girders of the loaded (north)
  # carriageway, the central girder GNC and the side girders GNI (inner) and GNO (outer) at
  # the cable planes, at the girder nodes DN?060 / DN?136; the case study sums them into the
  # carriageway's moment (the side girders carry 0.40 of its 0.43 m^4).
  sections:
    - {name: A_GNC, line: GNC, x: 351.0, components: [My]}
    - {name: A_GNI, line: GNI, x: 351.0, components: [My]}
    - {name: A_GNO, line: GNO, x: 351.0, components: [My]}
    - {name: B_GNC, line: GNC, x: 812.5, components: [My]}
    - {name: B_GNI, line: GNI, x: 812.5, components: [My]}
    - {name: B_GNO, line: GNO, x: 812.5, components: [My]}
  # Vertical reactions (upward on the bridge positive): the end piers' hold-down bearings
  # (the central girders' end nodes, fixed in uz) and the tower foundations.
  reactions:
    - {name: end0_N, node: DNC000, components: [Fz]}
    - {name: end0_S, node: DSC000, components: [Fz]}
    - {name: end1_N, node: DNC207, components: [Fz]}
    - {name: end1_S, node: DSC207, components: [Fz]}
    - {name: base_T0, node: T0_00, components: [Fz]}
    - {name: base_T1, node: T1_00, components: [Fz]}
    - {name: base_T2, node: T2_00, components: [Fz]}
  # The deck-tower bearings: four vertical springs per tower (under the inner and outer side
  # girders of each carriageway), Fz = k (u_deck - u_seat), negative in compression (the case
  # study reports -Fz, the upward reaction on the deck); and the axial force N of every one of
  # the 384 stays (tension positive), which the case study ranks by their range over the run.
  # Stay ids: S<tower 0/1/2><W/E side of it><N/S carriageway><I/O cable plane><00 nearest the
  # tower ... 15 the longest>.
  members:
    - {name: bearings_T0, elements: [BR0NI, BR0NO, BR0SI, BR0SO], components: [Fz]}
    - {name: bearings_T1, elements: [BR1NI, BR1NO, BR1SI, BR1SO], components: [Fz]}
    - {name: bearings_T2, elements: [BR2NI, BR2NO, BR2SI, BR2SO], components: [Fz]}
    - {name: stays,
       elements: [
                 S0WNI00, S0WNI01, S0WNI02, S0WNI03, S0WNI04, S0WNI05, S0WNI06, S0WNI07,
                 S0WNI08, S0WNI09, S0WNI10, S0WNI11, S0WNI12, S0WNI13, S0WNI14, S0WNI15,
                 S0WNO00, S0WNO01, S0WNO02, S0WNO03, S0WNO04, S0WNO05, S0WNO06, S0WNO07,
                 S0WNO08, S0WNO09, S0WNO10, S0WNO11, S0WNO12, S0WNO13, S0WNO14, S0WNO15,
                 S0WSI00, S0WSI01, S0WSI02, S0WSI03, S0WSI04, S0WSI05, S0WSI06, S0WSI07,
                 S0WSI08, S0WSI09, S0WSI10, S0WSI11, S0WSI12, S0WSI13, S0WSI14, S0WSI15,
                 S0WSO00, S0WSO01, S0WSO02, S0WSO03, S0WSO04, S0WSO05, S0WSO06, S0WSO07,
                 S0WSO08, S0WSO09, S0WSO10, S0WSO11, S0WSO12, S0WSO13, S0WSO14, S0WSO15,
                 S0ENI00, S0ENI01, S0ENI02, S0ENI03, S0ENI04, S0ENI05, S0ENI06, S0ENI07,
                 S0ENI08, S0ENI09, S0ENI10, S0ENI11, S0ENI12, S0ENI13, S0ENI14, S0ENI15,
                 S0ENO00, S0ENO01, S0ENO02, S0ENO03, S0ENO04, S0ENO05, S0ENO06, S0ENO07,
                 S0ENO08, S0ENO09, S0ENO10, S0ENO11, S0ENO12, S0ENO13, S0ENO14, S0ENO15,
                 S0ESI00, S0ESI01, S0ESI02, S0ESI03, S0ESI04, S0ESI05, S0ESI06, S0ESI07,
                 S0ESI08, S0ESI09, S0ESI10, S0ESI11, S0ESI12, S0ESI13, S0ESI14, S0ESI15,
                 S0ESO00, S0ESO01, S0ESO02, S0ESO03, S0ESO04, S0ESO05, S0ESO06, S0ESO07,
                 S0ESO08, S0ESO09, S0ESO10, S0ESO11, S0ESO12, S0ESO13, S0ESO14, S0ESO15,
                 S1WNI00, S1WNI01, S1WNI02, S1WNI03, S1WNI04, S1WNI05, S1WNI06, S1WNI07,
                 S1WNI08, S1WNI09, S1WNI10, S1WNI11, S1WNI12, S1WNI13, S1WNI14, S1WNI15,
                 S1WNO00, S1WNO01, S1WNO02, S1WNO03, S1WNO04, S1WNO05, S1WNO06, S1WNO07,
                 S1WNO08, S1WNO09, S1WNO10, S1WNO11, S1WNO12, S1WNO13, S1WNO14, S1WNO15,
                 S1WSI00, S1WSI01, S1WSI02, S1WSI03, S1WSI04, S1WSI05, S1WSI06, S1WSI07,
                 S1WSI08, S1WSI09, S1WSI10, S1WSI11, S1WSI12, S1WSI13, S1WSI14, S1WSI15,
                 S1WSO00, S1WSO01, S1WSO02, S1WSO03, S1WSO04, S1WSO05, S1WSO06, S1WSO07,
                 S1WSO08, S1WSO09, S1WSO10, S1WSO11, S1WSO12, S1WSO13, S1WSO14, S1WSO15,
                 S1ENI00, S1ENI01, S1ENI02, S1ENI03, S1ENI04, S1ENI05, S1ENI06, S1ENI07,
                 S1ENI08, S1ENI09, S1ENI10, S1ENI11, S1ENI12, S1ENI13, S1ENI14, S1ENI15,
                 S1ENO00, S1ENO01, S1ENO02, S1ENO03, S1ENO04, S1ENO05, S1ENO06, S1ENO07,
                 S1ENO08, S1ENO09, S1ENO10, S1ENO11, S1ENO12, S1ENO13, S1ENO14, S1ENO15,
                 S1ESI00, S1ESI01, S1ESI02, S1ESI03, S1ESI04, S1ESI05, S1ESI06, S1ESI07,
                 S1ESI08, S1ESI09, S1ESI10, S1ESI11, S1ESI12, S1ESI13, S1ESI14, S1ESI15,
                 S1ESO00, S1ESO01, S1ESO02, S1ESO03, S1ESO04, S1ESO05, S1ESO06, S1ESO07,
                 S1ESO08, S1ESO09, S1ESO10, S1ESO11, S1ESO12, S1ESO13, S1ESO14, S1ESO15,
                 S2WNI00, S2WNI01, S2WNI02, S2WNI03, S2WNI04, S2WNI05, S2WNI06, S2WNI07,
                 S2WNI08, S2WNI09, S2WNI10, S2WNI11, S2WNI12, S2WNI13, S2WNI14, S2WNI15,
                 S2WNO00, S2WNO01, S2WNO02, S2WNO03, S2WNO04, S2WNO05, S2WNO06, S2WNO07,
                 S2WNO08, S2WNO09, S2WNO10, S2WNO11, S2WNO12, S2WNO13, S2WNO14, S2WNO15,
                 S2WSI00, S2WSI01, S2WSI02, S2WSI03, S2WSI04, S2WSI05, S2WSI06, S2WSI07,
                 S2WSI08, S2WSI09, S2WSI10, S2WSI11, S2WSI12, S2WSI13, S2WSI14, S2WSI15,
                 S2WSO00, S2WSO01, S2WSO02, S2WSO03, S2WSO04, S2WSO05, S2WSO06, S2WSO07,
                 S2WSO08, S2WSO09, S2WSO10, S2WSO11, S2WSO12, S2WSO13, S2WSO14, S2WSO15,
                 S2ENI00, S2ENI01, S2ENI02, S2ENI03, S2ENI04, S2ENI05, S2ENI06, S2ENI07,
                 S2ENI08, S2ENI09, S2ENI10, S2ENI11, S2ENI12, S2ENI13, S2ENI14, S2ENI15,
                 S2ENO00, S2ENO01, S2ENO02, S2ENO03, S2ENO04, S2ENO05, S2ENO06, S2ENO07,
                 S2ENO08, S2ENO09, S2ENO10, S2ENO11, S2ENO12, S2ENO13, S2ENO14, S2ENO15,
                 S2ESI00, S2ESI01, S2ESI02, S2ESI03, S2ESI04, S2ESI05, S2ESI06, S2ESI07,
                 S2ESI08, S2ESI09, S2ESI10, S2ESI11, S2ESI12, S2ESI13, S2ESI14, S2ESI15,
                 S2ESO00, S2ESO01, S2ESO02, S2ESO03, S2ESO04, S2ESO05, S2ESO06, S2ESO07,
                 S2ESO08, S2ESO09, S2ESO10, S2ESO11, S2ESO12, S2ESO13, S2ESO14, S2ESO15]}
