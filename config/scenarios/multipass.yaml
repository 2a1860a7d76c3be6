# multipass: the gentle ground worked in two passes side by side (issue 16 item 4). After each
# pass the simulated operator stops, disengages, leaves the pile ahead of the blade, lifts the
# blade, backs up to the start of the next pass 3.4 m to the left and lowers the blade; the
# cut, the windrows and the piles stay in the terrain. The back-up after the last pass lets the
# lidar see that pass's cut too. Keys: services/sim/include/dozer/sim/scenario.hpp
# (docs/simulator.md "Multi-pass operator").
name: multipass
machine: config/machine/dh13k.yaml
seed: 2
duration: 260.0          # [s]
pass_length: 25.0        # [m] each pass
start_I: [0.0, 0.0, 0.0]
start_yaw: 0.0
terrain:
  x_min: -10.0
  x_max: 45.0
  y_min: -6.0
  y_max: 10.0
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
  roughness: 0.01
  roughness_length: 0.5
soil:
  bank_density: 1800.0
  swell: 1.25
driver:
  speed: 0.45
  start_delay: 1.0
  engage_distance: 2.0
  target_c_ld: 0.55
  feedforward: true
  initial_beta: 0.05
  passes: 2
  lateral_offset: 3.4    # [m] the next pass starts this far to the left (blade 3.2 m)
  reverse_speed: 0.8     # [m/s]
  lift_clearance: 0.3    # [m]
  return_after_last: true
sensors: {}
