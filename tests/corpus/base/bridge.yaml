# The corpus's base bridge: the 25 m simply supported beam of examples/sprung_mass_beam in four
# elements (2D, 12 free DOFs), so every case that builds it is cheap. Valid as it is: each case
# of tests/test_bad_input_corpus.py breaks one thing of it.
name: tiny_beam
dimension: 2
mass_matrix: consistent
materials:
  steel_equiv: {E: 2.943e10, nu: 0.3, density: 7850.0}
sections:
  beam: {material: steel_equiv, A: 1.0, I: 2.9, mass_per_length: 2303.0}
nodes:
  - {id_range: [0, 4], from: [0.0, 0.0, 0.0], to: [25.0, 0.0, 0.0]}
elements:
  - {id: beam, type: beam, chain: [0, 4], section: beam, deck: true}
supports:
  - {node: 0, fix: [ux, uz]}
  - {node: 4, fix: [uz]}
damping: {frequencies: [4.0, 40.0], ratios: [0.02, 0.02]}
lanes:
  - {name: lane1, chain: [0, 4], direction: 1, approach: 5.0, exit: 10.0}
