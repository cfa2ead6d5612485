# The corpus's base outputs file for vbgen influence (round 3) on forces_bridge.yaml: the
# outputs: mapping in the scenario format. Valid as it is.
outputs:
  sections:
    - {name: M_mid, line: girder, x: 12.0, components: [My, Vz]}
    - {name: Q2, element: girder.2, at: 0.3}
    - {name: under, lane: lane1, s: 17.0}
  reactions:
    - {name: left, node: 0, components: [Fz]}
  members:
    - {name: stays, elements: [stay, bearing]}
  links:
    - {name: anchor, slave: A1}
  bridge:
    - {name: mid, node: 2, dof: uz}
    - {name: deckpt, lane: lane1, s: 14.0, offset: 0.0}
