# The corpus's base roughness file (docs/roughness.md). Valid as it is.
roughness:
  psd: iso8608
  class: B
  length: 256
  points: 2048
  seed: 1
  tracks: independent
