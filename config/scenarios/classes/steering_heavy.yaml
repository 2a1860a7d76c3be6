# steering_heavy: the gentle ground with four steering manoeuvres of ±0.06 m/s track speed
# difference (a slip-free machine would turn +16°, −32°, +24°, −8°; track slip under the
# skid-steer resistance halves that: measured ≈ 40° of yaw changes in all, heading between −6°
# and +10°, at most 1.2 m off the start line, back to within 1° of the start heading). Tests load
# rejection of the skid-steer moment (the outer track pushes ~12 kN more while it lasts) and the
# path along a heading that keeps changing.
# Class scenario (config/scenarios/classes/, docs/simulator.md "Scenario classes").
# Keys: services/sim/include/dozer/sim/scenario.hpp (docs/simulator.md explains each model).
name: steering_heavy
machine: config/machine/dh13k.yaml
seed: 21
duration: 139.0          # [s]
pass_length: 35.0        # [m]
start_I: [0.0, 0.0, 0.0]
start_yaw: 0.0
terrain:
  x_min: -10.0
  x_max: 50.0
  y_min: -8.0
  y_max: 8.0
  cell_size: 0.05
  z0: 0.0
  profile_start: 4.0
  segments:
    - {length: 8.0, gradient: 0.02}
    - {length: 10.0, gradient: -0.015}
    - {length: 8.0, gradient: 0.01}
    - {length: 20.0, gradient: 0.0}
  bumps:
    - {x: 17.0, length: 3.0, height: 0.04}
  frozen_depth:
    - {x: 0.0, depth: 0.4}
  track_samples: 26       # ground under each track every 0.1 m for the body pose (docs/simulator.md §5)
  roughness: 0.01
  roughness_length: 0.5
soil:                    # the gentle scenario's soil (loosened soil over frozen ground, paper §V)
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
  steering:
    - {start_distance: 6.0, length: 4.0, track_speed_difference: 0.06}
    - {start_distance: 12.0, length: 8.0, track_speed_difference: -0.06}
    - {start_distance: 22.0, length: 6.0, track_speed_difference: 0.06}
    - {start_distance: 30.0, length: 2.0, track_speed_difference: -0.06}
  engage_distance: 2.0
  target_c_ld: 0.55
  feedforward: true
  initial_beta: 0.05
sensors: {}              # sensor noise/outages: schema of dozer::sim_sensors_config
