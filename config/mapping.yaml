# dozer-mapping configuration. Unknown keys are errors; every key is optional (defaults shown).
# The machine description: lidar mount X_VS and self-filter boxes (found as for control.yaml;
# in-process runs give the mapper the plant's machine). machine_override: as in control.yaml.
machine: config/machine/dh13k.yaml
dds:
  domain: 42                  # DDS domain id
  profile_file: ""            # Fast DDS XML; empty: $DOZER_FASTDDS_PROFILE or deploy/fastdds/loopback.xml
  profile: dozer_participant  # participant profile in that file
log:
  level: info                 # trace | debug | info | warn | error
health:
  period_s: 0.5               # [s] Health publication period (2 Hz)
mapping:                      # the mapping core (docs/mapping.md explains each key)
  pose:                       # the pose gate: which VehicleStates may place lidar points (docs/mapping.md)
    dead_reckoning: true      # LOC_DEAD_RECKONING states (GNSS lost or RTK float) place points too
    max_position_sigma: 1.0   # [m] largest 1σ of x and y allowed (besides LOC_OK and a finite pose)
    max_height_sigma: 0.05    # [m] largest 1σ of z
    max_attitude_sigma: 0.05  # [rad] largest 1σ of rx, ry, rz
    max_future: 0.5           # [s] a state stamped further ahead of the receiver's clock is refused
    max_gap: 0.25             # [s] poses farther apart are not interpolated between
    max_position: 20000.0     # [m] a vehicle or blade position beyond this |x|, |y| or |z| in I is refused
    max_edge_distance: 10.0   # [m] a blade edge farther than this from the vehicle's origin is refused
  grid:
    resolution: 0.2           # [m/cell] (paper §III.B)
    max_tiles: 256            # tiles of 64×64 cells resident in memory (64 KiB each)
    evict_distance: 60.0      # [m] tiles farther from the machine go to the store
  forget:                     # forgetfulness: P ← min(P + rate·Δt, max(P, variance_cap))
    rate: 1.0e-4              # [m²/s]
    variance_cap: 0.01        # [m²] bound: an unobserved cell keeps a usable estimate
    gate_sigma: 3.0           # a point above its cell by more than this many σ is not fused (dust); 0: off
    gate_min_count: 3         # the gate applies to cells observed at least this often
    reject_inflation: 0.1     # a gated point grows the cell's variance by this · (h − z)²
  registration:               # frame-to-map fit of the pose's height, roll and pitch before fusion (docs/mapping.md "Registration")
    enabled: true
    min_count: 5              # a reference cell was fused at least this often
    max_cell_variance: 4.0e-4 # [m²] its stored variance is at most this
    min_age: 2.0              # [s] and it was last updated at least this long before the frame (0: chains the frames' errors: drifted ±4 mrad over a pass)
    max_residual: 0.10        # [m] a point this far from its cell is not used
    min_points: 40            # fewer usable points: the frame is not corrected
    stride: 1                 # every n-th point is tried
    max_points: 4096          # and at most this many per frame, evenly spread (a 128-beam frame: every 32nd; 0: no cap)
    max_sigma: 3.0            # a correction beyond this many pose σ is not applied
    worked_half_width: 2.6    # [m] cells within this across the edge line, ...
    worked_behind: 1.0        # [m] from this far behind the edge ...
    worked_ahead: 5.0         # [m] to this far ahead (the pile's foot) are worked ground: never a reference
    max_worked_cells: 1000000 # past this many worked cells remembered, those farther than
    worked_keep: 100.0        # [m] this from the edge are forgotten (bounded memory over a working day)
  noise:                      # elevation variance of a point (Kolu et al. 2015)
    sigma_range: 0.015        # [m] lidar range noise
    sigma_angle: 0.0005       # [rad] lidar beam direction noise
    sigma_calib_angle: 0.002  # [rad] R_VS calibration uncertainty, per axis
    sigma_calib_pos: [0.005, 0.005, 0.005]  # [m] p_VS_V calibration uncertainty
    variance_max: 0.0025      # [m²] points with a larger elevation variance are dropped
  filter:
    range_min: 0.5            # [m]
    range_max: 30.0           # [m]
    outlier_jump: 0.3         # [m] adjacent-point outlier test (paper §III.B)
    outlier_jump_rel: 0.05    # [1] of the range
    # self filter boxes: the machine file's self_filter
  obstacle:                   # OctoMap layer of what stands above the terrain
    enabled: true
    height_above_ground: 0.6  # [m]
    max_range: 15.0           # [m]
    clear_stride: 4           # every n-th ground point clears its ray
    clear_cell: 0.0           # [m] > 0: one clearing ray per such column per frame instead (dense lidars: 0.4)
    prob_hit: 0.6
    prob_miss: 0.4
    occupancy_threshold: 0.7
    corridor_half_width: 2.0  # [m] blade half width + margin
    corridor_height: 3.0      # [m] above the blade edge
    corridor_start: 0.5       # [m] the obstacle signal to control starts this far ahead of e: nearer are the blade's own end plates and mast tops at the self filter's fringe (one was 0.13 m ahead on undulating); the pile is not special-cased here but left out as terrain (terrain_slope)
    terrain_slope: 0.8        # [m/m] occupied voxel columns that rise from the observed ground no steeper than this (≥ tan of loose soil's angle of repose, 30–40°) are soil the machine moved, not obstacles; 0: off (docs/mapping.md "Soil the machine moved")
    terrain_step: 0.25        # [m] allowed on top of terrain_slope · distance: one voxel plus the map's noise (a person's 0.6 m above the ground never passes)
  path:                       # nominal path (paper §III.C)
    period: 1.0               # [s] a fit follows the first frame this long after the last fit's newest (0.05: every frame; docs/performance.md "Path latency")
    d_L: 8.0                  # [m] ahead of e
    step: 0.2                 # [m] between fitted points
    neighbours: 13            # N cells averaged along the motion (2.6 m ≈ the track on the ground)
    lateral_half_width: 0.6   # [m] and across it, ±this (a strip of the blade; 0: one line)
    outlier_tolerance: 0.1    # [m] window cells farther than this from the window median are left out (dust)
    curvature_t: 0.0          # [1] > 0: a window whose local quadratic's curvature is beyond this many standard errors moves towards the quadratic's centre (curved ground keeps its shape; docs/mapping.md "Curved ground"); 0: the mean
    min_coverage: 0.6         # of the path's points within min_length, this fraction must be observed (docs/mapping.md "Occlusion")
    max_gap: 1.0              # [m] unobserved runs up to this long are interpolated (monotone cubic); longer: held or the path ends
    min_length: 3.0           # [m] a path that ends nearer to the blade than this is invalid
    interpolated_weight: 0.5  # an interpolated point's share in the confidence
    held_weight: 0.5          # a point held from the previous path: its share in the confidence
    variance_ref: 0.0025      # [m²] confidence scale
    clamp_max_age: 3.0        # [s]
    clamp_max_heading: 0.3    # [rad]
    clamp_blend: 1.0          # [m] clamped start: points before this are left out (one blending cubic)
    clamp_blend_hold: 0.0     # [m] the blend's end stays put in the world while the blade travels this far into it (0: a new blend every fit; docs/performance.md "Path latency")
    clamp_tolerance: 0.03     # [m] previous path vs map at the new start beyond this: natural start
    keep_ahead: 0.0           # [m] incremental refit: keep the path in use up to this far ahead of e, fit only beyond, C1 at the join (0: refit the whole path; docs/mapping.md "Nominal path")
    keep_behind: 1.5          # [m] and from this far behind e (≥ half control's slope window)
    max_data_age: 1.0         # [s] newest lidar frame older than this at the fit: path invalid (0: unchecked)
    confirm_tolerance: 0.0    # [m] a fit within this of the path in use up to confirm_ahead re-sends that path as confirmed (0: off; docs/mapping.md "Confirmed paths")
    confirm_ahead: 3.0        # [m] how far ahead of the blade the fit is compared
    confirm_max_age: 1.0      # [s] a path in use older than this is replaced by the fit, agreeing or not
store:                        # map persistence (docs/mapping.md §Service)
  directory: ""               # tile files; "": $STATE_DIRECTORY/map under systemd, else off; "off": off
  period: 1.0                 # [s] changed tiles written this often and on shutdown (a crash loses at most this much)
intake:
  filter: pcl                 # pcl: PCL CropBox + ConditionalRemoval; fast: the core's inline filters
  queue_depth: 4              # lidar frames waiting for the worker; full: the oldest is dropped
  pose_wait: 0.2              # [s] a frame waits at most this long for vehicle states covering it
  frame_id: s                 # PointCloud2 header.frame_id of the lidar (its mount: machine file lidar:); others refused
publish:
  tile_period: 0.5            # [s] changed tiles published this often
  variance_codes_per_octave: 8  # published tiles' variance precision: 8 (≤ 2.2 % in σ) or 16 (≤ 1.1 %)
  design_period: 5.0          # [s] the design surface is re-published this often (rt/dozer/design/surface)
design:                       # the site's design surface, published to dozer-control (docs/design.md)
  file: ""                    # LandXML 1.2 (.xml, .landxml: one <Surface> TIN) or plane (.yaml, .yml); empty: no design
  surface: ""                 # LandXML Surface name; empty: the file's only surface
  coordinates: local          # local: the design's (E, N, Z) are metres from local_origin, the grid point at I's origin | utm: UTM grid through the geodetic origin
  local_origin: [0.0, 0.0, 0.0]  # [m] (easting, northing, elevation) of I's origin in the design's grid (coordinates: local)
  utm_zone: 0                 # 1..60 (coordinates: utm); 0: from the file's <CoordinateSystem epsgCode>
  northern: true              # hemisphere of utm_zone
  geoid_separation: 18.0      # [m] ellipsoidal height − design elevation (utm: design elevations are orthometric)
survey:                       # as-built surface and volumes per pass (docs/mapping.md "As-built surface and volumes")
  as_built:
    blade: true               # the cutting edge's path where it cuts below the surface is the as-built ground
    blade_sigma: 0.02         # [m] 1σ of the edge height
    blade_margin: 0.01        # [m] the edge this far below the surface counts as cutting
    traversal_gap: 0.5        # [s] edge samples of a cell further apart start a new crossing
    blade_override: 0.05      # [m] a newer lidar height replaces the edge's only when it differs by more
    dust_height: 0.10         # [m] a few-hit cell this far above its neighbours' median is dust (left out)
    dust_max_count: 3         # "few hits"
    heap: true                # lidar points above the terrain where the blade pushed its pile are soil (the heap), not obstacles
    heap_reach: 2.5           # [m] the pile reaches this far ahead of the edge
    heap_side: 0.4            # [m] and this far beside the blade ends
    heap_blade_down: 0.15     # [m] the pile is pushed while the edge is at most this far above the ground
    heap_over: 0.3            # [m] a heap point more than this above the blade's top (edge + machine blade.height) is not its soil
    heap_min_points: 1        # [1] a frame's above-ground points in a heap cell are soil only from this many on (dust: single points)
    heap_confirm: 0.1         # [m] a heap cell takes a frame's height only within this of its height or of the last frame's (dust does not repeat); 0: every frame
    heap_confirm_time: 0.5    # [s] that last frame at most this old
    heap_mean_frames: 10      # a confirmed heap cell is the mean of its last this many confirmed frames (1: the newest)
  volumes:
    enabled: true
    swell: 1.25               # loose / bank volume of the soil (bank m³ = loose m³ / swell)
    min_change: 0.02          # [m] |Δz| below this is map noise
    approach: 3.0             # [m] a cell's "before" height stays once the edge is this near ahead of it
    swath_half_width: 2.6     # [m] half the blade + windrows + margin
    window: 25.0              # [m] half side of the square surveyed around the edge
    start_speed: 0.1          # [m/s] forward speed that starts a pass
    reverse_speed: 0.1        # [m/s] backward speed that counts as backing up
    speed_tau: 0.3            # [s] time constant of the speed estimate
    repose_angle: 0.65        # [rad] the loose soil's angle of repose: the heap's hidden lee side is completed at it (the *_est volumes)
    spike: 0.3                # [m] a reference this far above every height known within two cells is dust, not ground (unseen)
    heap_back: 1.0            # [m] the carried pile is counted from this far behind the edge's farthest position (its face slumps back)
