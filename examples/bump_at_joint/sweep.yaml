# The impact factor of examples/bump_at_joint against the height difference h of the expansion
# joint at the deck start (roughness.events[1].step of the scenario), 0 to 30 mm: 6 runs.
#
#   vbgen sweep examples/bump_at_joint/sweep.yaml -o out/bump_sweep
#
# Writes out/bump_sweep/runs.csv: one row per h (the column roughness.events[1].step, m) with
# impact_factor.midspan and impact_factor.M_mid.My (eq. (37), I = R_d/R_s − 1), the maxima
# (max_abs.midspan, max_abs.truck1/tractor.z.acceleration, …) and each tyre's lowest and highest
# force (contact_min.*, contact_max.*); statistics.json and plots/daf.png; and
# runs/<id>/summary.json, whose `contact` block counts the separations and landings of the
# unilateral tyres. README.md here says how to read them. docs/sweeps.md.
description: Bump at the end of the bridge, impact factor against the joint's height difference
scenario: scenario.yaml
axes:
  # h (m): the joint's step, deck above the approach; the settled slab adds its own 10 mm
  roughness.events[1].step: [0.0, 0.005, 0.010, 0.015, 0.020, 0.030]
retries: 0
