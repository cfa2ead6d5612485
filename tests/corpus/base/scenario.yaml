# The corpus's base scenario: vehicles/sprung_mass.yaml (compiled once into the corpus's cache)
# on the four-element beam of bridge.yaml, 150 steps. Valid as it is.
description: corpus base run
bridge: bridge.yaml
vehicles:
  - {name: mass, vehicle: sprung_mass.yaml, lane: lane1, start: 4.0, speed: 20.0}
integrator: {method: wilson, theta: 1.4, dt: 0.002}
bridge_modes: 1
solver: fast
end: {time: 0.3}
outputs:
  bridge:
    - {name: mid, node: 2, dof: uz}
  vehicle: {name: mass, dof: mass.z}
  body_points:
    - {name: seat, vehicle: mass, body: mass, at: [0.0, 0.0, 1.0]}
  contact_forces: true
