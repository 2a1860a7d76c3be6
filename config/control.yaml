# dozer-control configuration. Unknown keys are errors; every key is optional (defaults shown).
# The machine description: linkage, valve, HST, tracks, mass, GNSS antenna, origin of I. Found like
# a default config file (working directory, source tree, /etc/dozer/machine/, docs/operations.md);
# in-process runs (dozer-sim --in-process) give the controller the plant's machine instead.
machine: config/machine/dh13k.yaml
# machine_override:           # the controller's model only, when a study wants it to differ from
#   linkage: {r_PE: [2.90, -0.40]}  # the machine (machine-file schema, every key optional)
dds:
  domain: 42                  # DDS domain id
  profile_file: ""            # Fast DDS XML; empty: $DOZER_FASTDDS_PROFILE or deploy/fastdds/loopback.xml
  profile: dozer_participant  # participant profile in that file
log:
  level: info                 # trace | debug | info | warn | error
health:
  period_s: 0.5               # [s] Health publication period (2 Hz)
control:                      # the control cores (docs/control.md: every parameter explained)
  period: 0.005               # [s] control cycle
  c_Ld_default: 0.55          # [-] target load coefficient until the operator sets one
  c_Ld_max: 0.7               # [-] operator targets are clamped to this (test-site traction limit)
  blade:
    dig_slope: -0.05          # Δz (eq. 8) [m/m]
    ramp_distance: 1.0        # Δp (eq. 9b) [m]
    c_L0_ratio: 0.75          # c_L0 = ratio · c_Ld (eq. 9c)
    c_L1_ratio: 0.60          # c_L1 = ratio · c_Ld (eq. 9c)
    k_f: 0.3                  # eq. 10 load gain [m/m]
    k_s: 0.5                  # eq. 10 slip gain [m/m]
    s0: 0.15                  # eq. 10 slip threshold
    eps_plus: 0.05            # eq. 11, ĉ_L above target
    eps_minus: 0.15           # eq. 11, ĉ_L below target (ε+ < ε−)
    grade_gain: 1.0           # grade prediction: eq. 10 on the load the tracks will carry (0: the paper's law; docs/control.md)
    grade_lookahead: 1.5      # [m] of travel it looks ahead
    slope_handover_max_up: 0.01    # largest ∂z_G/∂s step a path handover fades (rising / falling); beyond it, at once
    slope_handover_max_down: 0.01
    slope_handover_rise_length: 0.0  # [m] a new path's rise of the ground at the edge over the last path's is fed over this travel (0: off; docs/control.md "Handover rise")
    slope_handover_rise_min: 0.03    # [m] smaller rises are not fed
    slope_step_grade: 0.0     # step lag: ground falling faster than this is a step, taken late in eq. 7 (0: off, shipped; docs/control.md "Step lag")
    slope_step_lag: 1.0       # [m] how far behind the edge the step part is taken (at most slope_window)
    slope_step_follow: true   # false: the step part is not fed forward at all (eq. 10 finds the lower level)
  load_filter:
    alpha0: 0.02              # eq. 13 nominal EWMA weight per 5 ms cycle
  modes:                      # docs/control.md "Operator contract"
    operator_timeout: 0.5     # [s] no newer operator command (heartbeat) this long: AUTO → FAULT (finite, > 0)
    operator_future_tolerance: 0.1  # [s] a command stamped further ahead of the clock is rejected
    operator_takeover: 1.0    # [s] pinned operator station silent this long: another may take over (>= timeout)
    max_edge_error: 0.05      # [m] edge_sigmas × the edge height's 1σ (the EKF's P) above this: AUTO → STANDBY, FAULT_EDGE_UNCERTAIN (docs/control.md "The edge height bound")
    edge_sigmas: 0.0          # [-] how many 1σ the bound is; 0: off (the EKF's float σ is ≈ 3× the real drift: 2 trips after 2.5 s of float)
  design:                     # following a design surface (docs/design.md)
    enabled: true             # false: a received design is reported, not followed
    edge_points: 5            # points across the blade checked against the design (both ends included)
    finish_tolerance: 0.03    # [m] terrain within ± this of the design at the edge and ahead: finishing
    finish_exit: 0.08         # [m] terrain more than this off the design: finishing left (the floor alone)
    finish_lookahead: 2.0     # [m] the terrain is checked this far ahead of the edge (nominal path)
    finish_max_lift: 0.3      # [m] finishing: the load/slip guard lifts the blade at most this above the design
    max_age: 30.0             # [s] design not re-confirmed by dozer-mapping this long: FAULT_DESIGN_STALE flag (still followed)
    clearance_target: 0.01    # [m] the floor this far above the design: the edge's tracking error kept above it (docs/design.md "Tolerances")
  localization:
    k_adapt: 20.0             # eq. 3 adaptation gain [1/(m/s²)]
    a0: 0.1                   # eq. 3 threshold [m/s²]
    adapt_window: 40          # eq. 4 L [samples]
    track_aiding: true        # dead reckoning (RTK float, no fix): the sprockets' speed with the held slip measures the forward speed (docs/control.md "Slip under dead reckoning")
    gnss_latency: 0.0         # [s] the receiver's output latency: each fix is compared with where the filter had the antenna that long ago; 0: as current (docs/control.md "GNSS latency")
rt:                           # the real-time shell (docs/control.md "Service")
  can: "udp:29511:29510"      # udp:BIND:PEER (UDP tunnel on 127.0.0.1; dozer-sim binds 29510) | socketcan:can0
  nmea: "udp:29520:29519"     # udp:PORT:FROM_PORT (127.0.0.1:PORT, datagrams from 127.0.0.1:FROM_PORT only: dozer-sim's sim.nmea.bind_port) | tcp:HOST:PORT (client, reconnects) | serial:DEV:BAUD (raw 8N1)
  lock_memory: true           # mlockall; warns and continues when not permitted (CAP_IPC_LOCK)
  fifo_priority: 80           # SCHED_FIFO priority of the loop thread; 0: normal scheduling (warns)
  cpu: -1                     # pin the loop thread to this CPU; -1: no pinning
  geoid_separation: 18.0      # [m] when a GGA leaves it empty (altitude MSL + this = ellipsoidal h)
  max_fix_distance: 20000.0   # [m] a GGA position farther than this from the worksite origin (any axis) is refused: a wrong receiver or origin
  joystick_timeout: 0.08      # [s] OPERATOR_JOYSTICK safety-frame timeout (20 ms frames); stale: FAULT_STALE_JOYSTICK
  timeouts:                   # [s] a signal whose last accepted sample is older is a FAULT (finite, > 0; docs/control.md)
    ari: 0.05                 # ARI (5 ms) → FAULT_STALE_LOCALIZATION
    accs: 0.05                # ACCS (5 ms) → FAULT_STALE_LOCALIZATION
    ssi: 0.08                 # SSI (10 ms, IMU node liveness) → FAULT_STALE_CAN
    blade_joint: 0.08         # BLADE_JOINT (10 ms) → FAULT_STALE_CAN
    hst_pressure: 0.08        # HST_PRESSURE (10 ms) → FAULT_STALE_CAN
    track_speed: 0.08         # TRACK_SPEED (10 ms) → FAULT_STALE_CAN
    valve_status: 0.08        # LIFT_VALVE_STATUS (10 ms) while commands go out → FAULT_VALVE_FEEDBACK
    valve_counter_window: 0.04  # its last-accepted counter must be one sent within this
    gga: 0.25                 # GGA (10 Hz epochs) → FAULT_STALE_LOCALIZATION
    gst: 0.25                 # GST (with a position only)
    hdt: 0.25                 # HDT
map_check:                    # map tiles into the mirror, nominal paths bounded and checked against it (docs/control.md "Map mirror")
  enabled: true               # the path vs map check (the tile and path bounds always apply)
  tolerance: 0.15             # [m] |z_G(s) - cell z| above this is a bad point
  max_bad_fraction: 0.2       # more bad points than this fraction: path rejected, feedforward dropped
  step: 0.2                   # [m] arc-length step of the checked points
  min_checked: 5              # fewer points over mapped cells: accepted unchecked
  max_check_points: 2000      # points checked per path at most (the check loop is bounded by count)
  keep_radius: 150.0          # [m] tiles farther than this from the machine are refused / evicted
  tile_cells: 64              # cells per tile side: any other geometry is refused (dozer-mapping's tiles)
  tile_resolution: 0.2        # [m/cell] (mapping map.resolution)
  max_tiles: 600              # tiles mirrored at most (16 KiB each); a new key beyond is refused
  max_future_stamp: 1.0       # [s] a tile stamped later than now + this is refused
  max_tiles_per_wake: 32      # tile samples taken per wake-up of the wait-set (the rest waits in the reader)
  path:                       # bounds of a NominalPath before it is converted or checked
    max_future_stamp: 1.0     # [s] stamped later than now + this: refused
    max_age: 1.5              # [s] older than this on arrival: refused (as control.modes.max_age_path)
    max_segments: 256         # knots at most (NominalPath MAX_SEGMENTS)
    min_knot_spacing: 0.01    # [m] consecutive knots closer: refused
    max_s_range: 50.0         # [m] s_end - first knot
    max_abs_s: 100.0          # [m] |first knot|, |s_end|
    max_abs_z: 1000.0         # [m] |z_G(s)| anywhere on the range
    max_slope: 4.0            # [1] |dz_G/ds| anywhere on the range (a 0.25 m ledge over 0.15 m: 2.6)
    max_curvature: 100.0      # [1/m] |d2z_G/ds2| anywhere on the range (a ledge through 0.2 m knots: tens)
    max_start_distance: 150.0 # [m] start from the machine (once localized)
design_check:                 # the design surface from DDS, before it is rasterised (docs/design.md)
  max_future_stamp: 1.0       # [s] stamped later than now + this: refused
  max_age: 15.0               # [s] older than this on arrival: refused (mapping re-publishes every 5 s)
  max_abs_xy: 20000.0         # [m] |x|, |y| of every vertex in I
  max_abs_z: 1000.0           # [m] |z| of every vertex in I
  resolution: 0.25            # [m] node spacing of the rasterised design the loop reads
  max_nodes: 4194304          # grid nodes at most (12 bytes each, three grids: ≈ 150 MB at most)
