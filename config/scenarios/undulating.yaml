# undulating: gradient changes, 0.35 m/s, a shallow frozen layer mid-pass that stops a deep cut
# (full slip while the tracks turn, paper Fig. 6).
# Keys: services/sim/include/dozer/sim/scenario.hpp (docs/simulator.md explains each model).
name: undulating
machine: config/machine/dh13k.yaml
seed: 3
duration: 130.0          # [s]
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
  profile_start: 3.0
  segments:              # gradient changes as at the paper's test site
    - {length: 6.0, gradient: 0.04}
    - {length: 6.0, gradient: -0.03}
    - {length: 7.0, gradient: 0.05}
    - {length: 6.0, gradient: -0.04}
    - {length: 20.0, gradient: 0.0}
  bumps:
    - {x: 9.0, length: 2.5, height: 0.05}
    - {x: 23.0, length: 3.0, height: -0.04}
  frozen_depth:          # 10–20 cm of manipulable soil (paper §V), shallowest mid-pass
    - {x: 0.0, depth: 0.30}
    - {x: 8.0, depth: 0.20}
    - {x: 11.0, depth: 0.08}
    - {x: 15.0, depth: 0.08}
    - {x: 19.0, depth: 0.20}
    - {x: 40.0, depth: 0.20}
  roughness: 0.015
  roughness_length: 0.5
soil:                    # loosened soil over frozen ground (paper §V); values are estimates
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
  speed: 0.35
  start_delay: 1.0
  steering:
    - {start_distance: 27.0, length: 1.5, track_speed_difference: 0.02}
  engage_distance: 2.0
  target_c_ld: 0.55
  feedforward: true
  initial_beta: 0.05
sensors: {}              # sensor noise/outages: schema of dozer::sim_sensors_config
