# The corpus's base bridge for the force outputs (round 3): a 2D four-element deck beam
# (girder.1 … girder.4) held at node 0, by a ground spring at node 3 and, at node 4, by a
# two-node spring (bearing) to a fixed node; a cable (stay) from a rigid arm under node 2 (slave
# A1) to the top of a fixed tower. Valid as it is: each r3- case of
# tests/test_bad_input_corpus.py breaks one thing of it or of forces_scenario.yaml.
name: tiny_stayed
dimension: 2
mass_matrix: consistent
materials:
  steel: {E: 2.1e11, nu: 0.3, density: 7850.0}
  strand: {E: 1.95e11, nu: 0.3, density: 9812.5}
sections:
  deck: {material: steel, A: 0.2, I: 0.05, mass_per_length: 2000.0}
  tower: {material: steel, A: 0.5, I: 0.5}
  stay: {material: strand, A: 0.002}
nodes:
  - {id_range: [0, 4], from: [0.0, 0.0, 0.0], to: [24.0, 0.0, 0.0]}
  - [T0, 30.0, 0.0, 0.0]
  - [T1, 30.0, 0.0, 12.0]
  - [A1, 12.0, 0.0, -0.5]
  - [B, 24.0, 0.0, 0.0]
elements:
  - {id: girder, type: beam, chain: [0, 4], section: deck, deck: true}
  - {id: tower, type: beam, nodes: [T0, T1], section: tower}
  - {id: stay, type: cable, nodes: [A1, T1], section: stay, tension: 1.0e5}
  - {id: bearing, type: spring, nodes: [B, 4], k: {uz: 1.0e10}}
rigid_links:
  - {master: 2, slave: A1}
supports:
  - {node: 0, fix: [ux, uz]}
  - {nodes: [T0, B], fix: all}
  - {node: 3, spring: {uz: 1.0e8}}
damping: {frequencies: [2.0, 20.0], ratios: [0.02, 0.02]}
lanes:
  - {name: lane1, chain: [0, 4], direction: 1, approach: 5.0, exit: 10.0}
