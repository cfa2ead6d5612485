# The corpus's base twin-girder bridge (3D, two 4-element girders) for the case study's
# section points A and B. Valid as it is.
name: tiny_twin
dimension: 3
mass_matrix: consistent
materials:
  steel: {E: 2.0e11, nu: 0.3, density: 7850.0}
sections:
  girder: {material: steel, A: 0.5, Iy: 0.4, Iz: 2.0, J: 0.3, mass_per_length: 3000.0}
nodes:
  - {id_range: [0, 4], from: [0.0, 2.0, 0.0], to: [24.0, 2.0, 0.0]}
  - {id_range: [10, 14], from: [0.0, -2.0, 0.0], to: [24.0, -2.0, 0.0]}
elements:
  - {id: north, type: beam, chain: [0, 4], section: girder, deck: true}
  - {id: south, type: beam, chain: [10, 14], section: girder, deck: true}
supports:
  - {nodes: [0, 10], fix: [ux, uy, uz, rx]}
  - {nodes: [4, 14], fix: [uy, uz, rx]}
damping: {frequencies: [2.0, 20.0], ratios: [0.02, 0.02]}
lanes:
  - {name: lane1, chain: [0, 4], direction: 1, approach: 5.0, exit: 10.0}
