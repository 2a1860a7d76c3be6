# ledge_down: level ground that drops 0.25 m over 0.15 m at x = 16 m and stays level after.
# Tests the nominal path at a drop the lidar sees from above, z_d not jumping at the step, the
# pile spilling over the lip, and the body tipping nose-down when its weight passes the lip
# (the blade drops with it: pitch compensation).
# Class scenario (config/scenarios/classes/, docs/simulator.md "Scenario classes").
# Keys: services/sim/include/dozer/sim/scenario.hpp (docs/simulator.md explains each model).
name: ledge_down
machine: config/machine/dh13k.yaml
seed: 13
duration: 139.0          # [s]
pass_length: 35.0        # [m]
start_I: [0.0, 0.0, 0.0]
start_yaw: 0.0
terrain:
  x_min: -10.0
  x_max: 50.0
  y_min: -6.0
  y_max: 6.0
  cell_size: 0.05
  z0: 0.0
  profile_start: 4.0
  segments:
    - {length: 50.0, gradient: 0.0}
  bumps: []
  ledges:
    - {x: 16.0, height: -0.25, width: 0.15}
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
  steering: []
  engage_distance: 2.0
  target_c_ld: 0.55
  feedforward: true
  initial_beta: 0.05
sensors: {}              # sensor noise/outages: schema of dozer::sim_sensors_config
