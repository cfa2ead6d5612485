# The case study of Guo & Xu (2001), section 4.6: the run of scenario.yaml at three speeds and
# with five roughness realisations each, every run separately (15 runs). A sweep file
# (docs/sweeps.md): `vbgen casestudy examples/ting_kau/study.yaml -o OUTDIR` runs it with the
# static companion and writes Table 2, Figures 4-9 and the impact factors (docs/case_study.md).
description: Ting Kau-like bridge, five tractor-trailers on lane 2, 40/60/80 km/h x 5 road realisations
scenario: scenario.yaml
axes:
  speeds_kmh: [40, 60, 80]
  seeds: {start: 1, count: 5}
retries: 0
# Not in the paper: the 60 and 80 km/h runs again with unilateral tyre contact (docs/contact.md),
# since on this road the linear contact turns tensile in every one of them. Wilson-theta at this
# step decides the contact at t + 1.4*dt and records the state at t + dt, extrapolated from
# there: its recorded tyre forces then still reach -20 kN. So these runs use Newmark's average
# acceleration at the same 0.02 s, which records none, and the linear runs are made once more
# with it, like for like. `also:` is the case study's own key (docs/case_study.md, "Tyre contact
# models"): the runs above keep their ids; these 20 give contact_models.csv and leave Table 2
# and the force tables as they are.
also:
  - set: {integrator: {method: newmark, dt: 0.02}}
    axes:
      speeds_kmh: [60, 80]
      seeds: {start: 1, count: 5}
  - set: {contact: unilateral, integrator: {method: newmark, dt: 0.02}}
    axes:
      speeds_kmh: [60, 80]
      seeds: {start: 1, count: 5}
