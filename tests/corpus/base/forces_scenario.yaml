# The corpus's base scenario with force outputs (round 3): the base vehicle on
# forces_bridge.yaml, 150 steps, with a section, reaction, member, link and envelope output of
# every form. Valid as it is.
description: corpus base run with force outputs
bridge: forces_bridge.yaml
vehicles:
  - {name: mass, vehicle: sprung_mass.yaml, lane: lane1, start: 4.0, speed: 20.0}
integrator: {method: wilson, theta: 1.4, dt: 0.002}
bridge_modes: 1
solver: fast
end: {time: 0.3}
outputs:
  bridge:
    - {name: mid, node: 2, dof: uz}
  sections:
    - {name: M_mid, line: girder, x: 12.0}
    - {name: Q2, element: girder.2, at: 0.3, components: [Vz, My]}
    - {name: S1, element: girder.1, x: 3.0}
    - {name: under, lane: lane1, s: 17.0}
  reactions:
    - {name: left, node: 0}
    - {name: base, node: T0, components: [Fz, My]}
    - {name: soft, node: 3}
  members:
    - {name: stay1, element: stay}
    - {name: bearing1, element: bearing}
  links:
    - {name: anchor, slave: A1}
  envelopes:
    - {name: deck, line: girder, components: [uz, My, Vz], per_element: 2}
  contact_forces: true
