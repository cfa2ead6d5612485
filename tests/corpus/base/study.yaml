# The corpus's base case study: the scenario study_scenario.yaml (a twin-girder 3D beam,
# bridge3d.yaml, with section points A and B) at two speeds. Valid as it is.
description: tiny case study
scenario: study_scenario.yaml
axes:
  speeds_kmh: [40, 60]
retries: 0
