# The corpus's base case-study scenario on bridge3d.yaml. Valid as it is.
description: corpus base case-study scenario
bridge: bridge3d.yaml
vehicles:
  - {name: mass, module: vbgen_generated.sprung_mass, lane: lane1, start: 2.0, speed_kmh: 60}
roughness: {psd: eq5, Ar: 20.0e-6, length: 64, points: 1024, seed: 1, tracks: identical}
integrator: {method: wilson, theta: 1.4, dt: 0.005}
bridge_modes: 1
end: {last_axle_past_bridge_end: 1.0}
outputs:
  points:
    - {name: A, north: 1, south: 11}
    - {name: B, north: 2, south: 12}
  vehicle: {name: mass, dof: mass.z}
  contact_forces: true
