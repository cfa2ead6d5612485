# Two-way traffic on the Ting Kau-like bridge (bridge.yaml): a stochastic stream of cars,
# two-axle trucks and tractor-trailers on two lanes of each carriageway, the vehicles entering
# and leaving throughout the run. docs/traffic.md explains the block; examples/ting_kau/README.md
# what the run gives and what it costs. Units SI, signs docs/conventions.md.
#
#   vbgen simulate examples/ting_kau/traffic.yaml -o out/ting_kau_traffic
#
# The run folder holds, besides response.nc and summary.json: traffic.csv (the realised stream:
# replay it with `traffic: {mix: ..., replay: traffic.csv}`), traffic_vehicles.csv (when each
# vehicle was on the model and its tyre-force extremes) and rainflow.csv (the rainflow
# histogram of every response). summary.json `traffic` has the distribution of each response
# (percentiles) and its rainflow figures (cycles, largest range, damage-equivalent ranges).
description: >-
  Ten minutes of two-way traffic (cars, two-axle trucks, tractor-trailers) on lanes 1-2
  (north carriageway, +X) and 4-5 (south carriageway, -X), good road, Wilson-theta 1.4.
bridge: bridge.yaml
# The good road of the case study (eq. 5, A_r = 20e-6 m^3/cycle), one profile for every lane.
roughness: {psd: eq5, Ar: 20.0e-6, length: 2048, points: 16384, seed: 1, tracks: identical}
# The case study's step (coarse for the vehicles' axle modes: the run warns, see
# docs/case_study.md); a stream of ten minutes is 30 000 steps of it.
integrator: {method: wilson, theta: 1.4, dt: 0.02}
solver: fast
traffic:
  seed: 2026
  duration: 600.0          # s of entries; the run goes on until the last vehicle has crossed
  mix:
    - name: car
      vehicle: ../../vehicles/full_car.yaml
      module: vbgen_generated.full_car
      share: 0.70
      parameters:
        ms: {distribution: normal, mean: 1500, sd: 250, min: 1000, max: 2300}   # kg, body
    - name: truck
      vehicle: ../../vehicles/two_axle_truck.yaml
      module: vbgen_generated.two_axle_truck
      share: 0.20
      parameters:
        Ms: {distribution: uniform, min: 5000, max: 16000}     # kg: empty to fully loaded body
    - name: semi
      vehicle: ../../vehicles/tractor_trailer.yaml
      module: vbgen_generated.tractor_trailer
      share: 0.10
      parameters:     # the two trailers' bodies (kg), about the paper's Table 1 values
        Mv2: {distribution: normal, mean: 29006, sd: 4000, min: 15000, max: 36000}
        Mv3: {distribution: normal, mean: 24460, sd: 4000, min: 12000, max: 32000}
  lanes:
    # slow lanes (next to the central gap): the heavy vehicles
    - lane: lane1
      direction: forward
      shares: {car: 0.5, truck: 0.3, semi: 0.2}
      headway: {distribution: exponential, flow_per_hour: 450, min: 2.0}
      speed_kmh: {distribution: normal, mean: 70, sd: 6, min: 55, max: 85}
    - lane: lane4
      direction: forward   # lane 4's own s runs in -X (bridge.yaml): forward along it
      shares: {car: 0.5, truck: 0.3, semi: 0.2}
      headway: {distribution: exponential, flow_per_hour: 450, min: 2.0}
      speed_kmh: {distribution: normal, mean: 70, sd: 6, min: 55, max: 85}
    # fast lanes: mostly cars
    - lane: lane2
      direction: forward
      shares: {car: 0.9, truck: 0.1}
      headway: {distribution: exponential, flow_per_hour: 600, min: 1.5}
      speed_kmh: {distribution: normal, mean: 85, sd: 8, min: 65, max: 100}
    - lane: lane5
      direction: forward
      shares: {car: 0.9, truck: 0.1}
      headway: {distribution: exponential, flow_per_hour: 600, min: 1.5}
      speed_kmh: {distribution: normal, mean: 85, sd: 8, min: 65, max: 100}
end: {last_axle_past_bridge_end: 0.0, tail: 2.0}
outputs:
  # Points A and B of the case study (main-span middles), both carriageways' central girders.
  points:
    - {name: A, north: DNC060, south: DSC060}
    - {name: B, north: DNC136, south: DSC136}
  # Sagging moment of the north carriageway's central girder at A, and the longest stays of
  # the middle tower's north planes (axial force, tension positive): their ranges and
  # rainflow cycles are the fatigue figures of the run.
  sections:
    - {name: A_GNC, line: GNC, x: 351.0, components: [My]}
  members:
    - {name: stays_T1, elements: [S1WNI15, S1WNO15, S1ENI15, S1ENO15, S1WSI15, S1WSO15,
                                  S1ENI14, S1ENO14]}
