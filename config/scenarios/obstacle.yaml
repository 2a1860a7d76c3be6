# obstacle: the flat pass with a person standing in the blade's path 20 m down the pass (a box
# 0.5 m × 0.5 m × 1.8 m). The lidar sees it, dozer-mapping's obstacle layer flags it, and
# dozer-control must leave AUTO and hold the blade with the edge still at least
# control.modes.obstacle_stop_distance (3 m) minus one cycle's travel short of it
# (docs/control.md §Obstacle rule). The object does not touch the soil or the plant: the
# operator script keeps driving, so the test reads the distance at the stop.
# Keys: services/sim/include/dozer/sim/scenario.hpp (docs/simulator.md explains each model).
name: obstacle
machine: config/machine/dh13k.yaml
seed: 1
duration: 70.0           # [s]
pass_length: 22.0        # [m]
start_I: [0.0, 0.0, 0.0]
start_yaw: 0.0
terrain:
  x_min: -10.0
  x_max: 50.0
  y_min: -6.0
  y_max: 6.0
  cell_size: 0.05
  z0: 0.0
  segments: []
  bumps: []
  frozen_depth:
    - {x: 0.0, depth: 0.5}
  roughness: 0.005
  roughness_length: 0.5
driver:
  speed: 0.40
  start_delay: 1.0
  steering: []
  engage_distance: 2.0
  target_c_ld: 0.55
  feedforward: true
  initial_beta: 0.05
objects:
  - {shape: box, centre: [20.0, 0.0], size_x: 0.5, size_y: 0.5, height: 1.8}
sensors: {}
