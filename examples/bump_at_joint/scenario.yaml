# The "bump at the end of the bridge": the tractor with two trailers of examples/truck_3d_beam
# (vehicles/tractor_trailer.yaml, 17 DOFs, 5 axles, 16 m first to last axle) at 60 km/h over
# a settled approach slab and an expansion joint with a height difference at the start of the
# 30 m simply supported box girder of examples/ss_beam_3d, with unilateral tyre contact (a tyre
# that would pull on the road leaves it). README.md here; docs/roughness.md ("Road profiles:
# events, measured files, windows") for the event shapes, docs/contact.md for the contact model.
#
#   vbgen simulate examples/bump_at_joint/scenario.yaml -o out/bump
#   vbgen sweep examples/bump_at_joint/sweep.yaml -o out/bump_sweep      (h = 0 … 30 mm)
#
# Lane stations of lane1 (examples/ss_beam_3d/bridge.yaml: 50 m approach): the deck runs from
# s = 50 m to s = 80 m. The truck starts with its front axle at s = 41.6 m, 2.4 m before the
# approach slab (s = 44 … 50 m), in static equilibrium on the level road; the run ends when its
# last axle is 5 m past the deck end (3.6 s).
#
# The road has no random part: it is level apart from the three events below, so the impact
# factor is that of the joint and the slab alone (add `psd: iso8608, class: A, ...` for a rough
# road; docs/roughness.md).
description: Tractor-trailer over a settled approach slab and a stepped expansion joint, 60 km/h, unilateral contact
bridge: ../ss_beam_3d/bridge.yaml
vehicles:
  - {name: truck1, vehicle: ../../vehicles/tractor_trailer.yaml,
     module: vbgen_generated.tractor_trailer, lane: lane1, start: 40.0, speed_kmh: 60}
roughness:
  # ASSUMED 0.25 m: the length of a loaded truck tyre's contact patch. Every edge of an event
  # (the joint's step, the slab's corners) is smoothed over it, as a tyre of that patch length
  # rolls a sharp edge into a ramp about that long (docs/roughness.md, "Events").
  transition: 0.25
  events:
    # events[0]: the approach slab, 6 m long (ASSUMED: a common slab length is 5-8 m), hinged at
    # its far end on the embankment and settled by 10 mm at the abutment (ASSUMED: a modest
    # settlement; 10-50 mm are reported). The road falls linearly over the slab and steps back
    # up by 10 mm to the joint.
    - {type: settlement, from_bridge_end: start, depth: 0.010, length: 6.0}
    # events[1]: the expansion joint at the deck start. Gap 60 mm (ASSUMED: a single-gap strip
    # seal joint of a 30 m span opens 40-80 mm). `step` is its height difference h (deck above
    # the approach when > 0), the axis of sweep.yaml; 10 mm here (ASSUMED: a worn or badly
    # levelled joint; a few mm is new work). The tyre dips into the gap by its sagitta
    # g²/(8R) = 0.9 mm for a tyre radius R = 0.5 m (ASSUMED: a 315/80 R22.5 truck tyre).
    # With the slab, the road rises by 10 + h mm at the joint.
    - {type: joint, from_bridge_end: start, offset: 0.0, gap: 0.060, step: 0.010,
       tyre_radius: 0.5}
    # events[2]: the joint at the deck end, level (no step), the same gap and tyre.
    - {type: joint, from_bridge_end: end, offset: 0.0, gap: 0.060, step: 0.0, tyre_radius: 0.5}
contact: unilateral
# dt: vbgen's default (below the 1 % period-error limit of the truck's axle-hop modes)
integrator: {method: wilson, theta: 1.4}
solver: fast
end: {last_axle_past_bridge_end: 5.0}
outputs:
  bridge:
    # midspan deflection; its static companion gives the impact factor (summary impact_factors)
    - {name: midspan, node: 10, dof: uz}
  # the bending moment at midspan (My: vertical bending of the 3D beam); its impact factor too
  sections:
    - {name: M_mid, line: box, x: 15.0, components: [My]}
  # the tractor's vertical motion; the summary gives its acceleration tractor.z.acceleration
  vehicle: {name: truck1, dof: [tractor.z, tractor.pitch]}
  contact_forces: true
