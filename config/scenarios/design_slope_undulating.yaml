# design_slope_undulating: a 2 % slope as a LandXML 1.2 TIN in a local grid
# (config/designs/slope_undulating.xml: E = x + 1000, N = y + 2000, Z = z + 100; the plane
# z = 0.02 (x - 4) - 0.03 in I) under undulating ground that rises 2 % on average with ±2.4 %
# waves of 10 m (+4.4 %, -0.4 % twice): the design 3-15 cm below; three passes in the same
# lane. Issue 16 item 4.
# Keys: services/sim/include/dozer/sim/scenario.hpp; design: docs/design.md "Design scenarios".
name: design_slope_undulating
machine: config/machine/dh13k.yaml
seed: 24
duration: 300.0          # [s] three passes of 20 m with the back-ups (≈ 80 s each)
pass_length: 20.0        # [m] each pass (the edge from x ≈ 3.4 to ≈ 23.4 m)
start_I: [0.0, 0.0, 0.0]
start_yaw: 0.0
terrain:
  x_min: -10.0
  x_max: 40.0
  y_min: -6.0
  y_max: 6.0
  cell_size: 0.05
  z0: 0.0
  profile_start: 4.0
  segments:
    - {length: 5.0, gradient: 0.044}
    - {length: 5.0, gradient: -0.004}
    - {length: 5.0, gradient: 0.044}
    - {length: 5.0, gradient: -0.004}
    - {length: 30.0, gradient: 0.02}
  bumps:
    - {x: 21.0, length: 2.0, height: -0.015}
  frozen_depth:
    - {x: 0.0, depth: 0.45}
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
  engage_distance: 2.0
  target_c_ld: 0.55
  feedforward: true
  initial_beta: 0.05
  passes: 3
  lateral_offset: 0.0    # [m] every pass in the same lane, each one deeper, down to the design
  reverse_speed: 0.8     # [m/s]
  lift_clearance: 0.3    # [m]
  return_after_last: false
sensors: {}
design:
  file: config/designs/slope_undulating.xml
  coordinates: local
  local_origin: [1000.0, 2000.0, 100.0]   # [m] (E, N, Z) of I's origin in the design's grid
