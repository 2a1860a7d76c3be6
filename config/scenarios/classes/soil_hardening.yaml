# soil_hardening: the gentle ground, with soil whose hardness (cutting resistance k_c and
# cohesion c) doubles between x = 15 m and 19 m and stays doubled. Tests the load loop at a change
# of the soil the path cannot see: at the same depth the cut resists twice as much, so the blade
# must rise to hold c_Ld without slip.
# Class scenario (config/scenarios/classes/, docs/simulator.md "Scenario classes").
# Keys: services/sim/include/dozer/sim/scenario.hpp (docs/simulator.md explains each model).
name: soil_hardening
machine: config/machine/dh13k.yaml
seed: 17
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
soil_zones:              # hardness factor on k_c and c, piecewise linear in x
  - {x: 15.0, hardness: 1.0}
  - {x: 19.0, hardness: 2.0}
driver:
  speed: 0.45
  start_delay: 1.0
  steering: []
  engage_distance: 2.0
  target_c_ld: 0.55
  feedforward: true
  initial_beta: 0.05
sensors: {}              # sensor noise/outages: schema of dozer::sim_sensors_config
