# dozer-viz: standard ROS 2 / Foxglove types for the ecosystem's viewers (docs/visualization.md).
# Not real-time; runs on any computer of the domain (usually the perception computer or a laptop).
machine: config/machine/dh13k.yaml   # lidar mount (the lidar frame under base_link) and blade size
viz:
  tf_rate: 20.0               # [Hz] rt/tf and rt/dozer/viz/blade, from the newest VehicleState
  grid_period: 1.0            # [s] rt/dozer/viz/elevation (foxglove_msgs/Grid)
  grid_half_size: 20.0        # [m] the grid covers ±this around the machine
  path_step: 0.25             # [m] nav_msgs/Path pose spacing along the nominal path
  diagnostics_period: 1.0     # [s] rt/diagnostics from every service's Health
  stale_after: 2.0            # [s] a service without Health this long is STALE
  lidar_frame: s              # TF name of the lidar frame = the clouds' header.frame_id (mapping intake.frame_id)
