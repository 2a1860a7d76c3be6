# gentle_lidar128: the gentle pass (gentle.yaml, same terrain, soil, driver and seed) seen by a
# 128-beam spinning lidar (1024 × 128 at 10 Hz, 360° × 45°, 1.31 M points/s; docs/simulator.md
# "Lidar") instead of the YVT-35LX: the mapping load case of issue 17 item 2.
# Keys: services/sim/include/dozer/sim/scenario.hpp (docs/simulator.md explains each model).
name: gentle_lidar128
machine: config/machine/dh13k.yaml
seed: 2
duration: 95.0           # [s]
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
  segments:              # small gradient changes along the pass
    - {length: 8.0, gradient: 0.02}
    - {length: 10.0, gradient: -0.015}
    - {length: 8.0, gradient: 0.01}
    - {length: 20.0, gradient: 0.0}
  bumps:
    - {x: 17.0, length: 3.0, height: 0.04}
  frozen_depth:
    - {x: 0.0, depth: 0.4}
  roughness: 0.01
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
  speed: 0.45
  start_delay: 1.0
  steering:              # two minor manoeuvres to stay aligned with the spread soil
    - {start_distance: 12.0, length: 2.0, track_speed_difference: 0.03}
    - {start_distance: 24.0, length: 2.0, track_speed_difference: -0.03}
  engage_distance: 2.0
  target_c_ld: 0.55
  feedforward: true
  initial_beta: 0.05
sensors:                 # sensor noise/outages: schema of dozer::sim_sensors_config
  lidar:
    pattern: {model: spinning}   # 1024 columns × 128 channels, 10 Hz (scan_pattern.hpp)
