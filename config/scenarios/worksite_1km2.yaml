# worksite_1km2: an hour of work on a 1 km × 1 km worksite (issue 17 item 5, docs/performance.md
# "Worksite scale"). The operator drives a lawnmower route of three 520 m passes 10 m apart with
# U-turns between them (route:), engages AUTO 5 m into each pass, stops 5 m before its end, leaves
# the pile there, raises the blade, backs up 8 m and turns, and lowers the blade again before the
# next pass. Passes two and three drive back past ground mapped on the pass before, long after
# dozer-mapping evicted those tiles to its store: they are restored. The simulator holds a 120 m window of the 1 km² terrain around
# the machine (terrain.window) at 0.1 m nodes and keeps every node it changed.
# Keys: services/sim/include/dozer/sim/scenario.hpp (docs/simulator.md §1 "Worksite window",
# §8 "Route").
name: worksite_1km2
machine: config/machine/dh13k.yaml
seed: 17
duration: 3600.0         # [s] one hour; the route (≈ 1566 m, 16 m of it backing up) ends at ≈ 3500 s
pass_length: 5000.0      # [m] the route ends the run, not the distance
start_I: [0.0, 0.0, 0.0]
start_yaw: 0.0
terrain:
  x_min: -20.0           # the worksite: 1 km × 1 km
  x_max: 980.0
  y_min: -500.0
  y_max: 500.0
  window: 120.0          # [m] the part the plant holds, moved with the machine
  cell_size: 0.1
  z0: 0.0
  profile_start: 4.0
  segments:
    - {length: 100.0, gradient: 0.01}
    - {length: 150.0, gradient: -0.008}
    - {length: 150.0, gradient: 0.005}
    - {length: 600.0, gradient: 0.0}
  waves:
    - {x_start: 20.0, x_end: 500.0, wavelength: 40.0, amplitude: 0.08}
  frozen_depth:
    - {x: 0.0, depth: 0.5}
  track_samples: 26
  roughness: 0.01
  roughness_length: 0.5
soil:                    # the gentle scenario's soil
  bank_density: 1800.0
  swell: 1.25
  cohesion: 3000.0
  friction_angle: 0.55
  shear_modulus_k: 0.1
  cutting_resistance: 120000.0
  n_gamma: 2.5
  pile_friction: 0.7
  repose_angle: 0.65
  windrow_width: 0.6
  rolling_resistance: 0.06
  lateral_resistance: 0.5
  steer_rate_ref: 0.05
  frozen_contact: 0.5
  frozen_release: 0.01
driver:
  speed: 0.45
  start_delay: 1.0
  target_c_ld: 0.55
  feedforward: true
  initial_beta: 0.05
route:
  passes: 3
  length: 520.0          # [m] each pass
  spacing: 10.0          # [m] pass lines, to the left of the first
  turn_radius: 5.0       # [m]
  work_start: 5.0        # [m] into a pass: engage
  work_end: 5.0          # [m] before its end: stop, disengage, leave the pile, raise the blade
  back_up: 8.0           # [m] backed up from the pile before the turn
  lower_distance: 4.0    # [m] before the engage: blade back to initial_beta
  raise_beta: 0.2        # [rad] in the turns
  lookahead: 4.0         # [m]
  max_track_difference: 0.3  # [m/s]
sensors: {}
