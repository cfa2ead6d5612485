# The paper's tractor with two trailers (Table 1, 17 DOFs) crossing the 30 m simply supported 3D
# box-girder bridge of examples/ss_beam_3d on an ISO 8608 class A road, at 60 km/h.
#
#   vbgen simulate examples/truck_3d_beam/scenario.yaml -o out/truck_3d_beam
#
# The truck starts on the approach (its last axle 5.6 m from the start of the lane) in static
# equilibrium on the rough road, crosses the deck on lane1 (2 m left of the spine, so the deck
# twists) and the run ends when its last axle is 5 m past the bridge. Format:
# docs/scenario-format.md. Units SI, signs docs/conventions.md.
description: Tractor-trailer on a 3D beam bridge, ISO class A road, 60 km/h
bridge: ../ss_beam_3d/bridge.yaml
vehicles:
  - {name: truck1, vehicle: ../../vehicles/tractor_trailer.yaml,
     module: vbgen_generated.tractor_trailer, lane: lane1, start: 20.0, speed_kmh: 60}
# ISO 8608 class A ("very good"), left and right tracks independent, 0.25 m tyre patch filter
roughness: {psd: iso8608, class: A, length: 256, points: 4096, seed: 7, tracks: independent,
            patch_length: 0.25}
# dt below the 1 % period-error limit of the truck's highest (axle-hop) mode
integrator: {method: wilson, theta: 1.4}
solver: fast
end: {last_axle_past_bridge_end: 5.0}
outputs:
  bridge:
    - {name: midspan, node: 10, dof: uz}
    - {name: midspan_rx, node: 10, dof: rx}
    - {name: midspan_lane1, lane: lane1, s: 65.0}
  vehicle: {name: truck1, dof: [tractor.z, tractor.pitch, tractor.roll]}
  # The driver's seat on the tractor, in the vehicle frame like every 'at' of the vehicle file
  # (origin on the road under the tractor CG, which is at height 1.0 m): 0.8 m ahead of the CG,
  # 0.5 m to the left, 1.9 m above the road (ASSUMED, as docs/comfort.md; the height does not
  # change the vertical acceleration).
  body_points:
    - {name: driver_seat, vehicle: truck1, body: tractor, at: [0.8, 0.5, 1.9]}
  contact_forces: true
# ISO 2631-1 ride comfort at the same seat, along x, y and z (docs/comfort.md): weighted RMS,
# VDV, MTVV, crest factor, a_v and the Annex C comfort words in summary.json and response.nc
comfort:
  - {name: driver_seat, vehicle: truck1, body: tractor, at: [0.8, 0.5, 1.9]}
