# obstacle_leaves: a person walks into the blade's path at 28 s (7 m ahead of the edge, where
# the lidar has already seen the ground), and away again at 36.2 s, just after control stopped
# for it (36.0 s). The obstacle layer's voxels clear (the lidar's rays to the ground behind pass
# through them), the path says "no obstacle" again at once, and control stays in STANDBY: the
# operator's engage is still held (a level), and automatic control needs a fresh engage
# (disengage, then engage) after an obstacle stop. The test asserts both. (The layer also loses
# a person who stays, about 2.7 m ahead of the edge: docs/reliability.md §An obstacle in the
# blade's path; so the leave is placed right after the stop.)
# Keys: services/sim/include/dozer/sim/scenario.hpp (docs/simulator.md explains each model).
name: obstacle_leaves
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
  - {shape: box, centre: [20.0, 0.0], size_x: 0.5, size_y: 0.5, height: 1.8, appear: 28.0, leave: 36.2}
sensors: {}
