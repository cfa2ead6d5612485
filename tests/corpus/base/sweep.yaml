# The corpus's base sweep: the base scenario at two speeds (2 runs). Valid as it is.
description: corpus base sweep
scenario: scenario.yaml
axes:
  speeds: [15.0, 20.0]
retries: 0
