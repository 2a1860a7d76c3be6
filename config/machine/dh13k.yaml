# Machine description: a 13–14 t hydrostatic crawler dozer of the Shantui DH13K (LGP) class, the
# paper's test machine (§V). The one place for the machine's dimensions, hydraulics, sensor mounts
# and worksite origin: dozer-sim's plant (a scenario's `machine:`), dozer-control's model
# (config/control.yaml `machine:`) and dozer-mapping's (config/mapping.yaml `machine:`) all read
# this file (docs/conventions.md "Machine description"). SI units, angles in rad. Frames: V = body
# at the cabin IMU (x forward, y left, z up; the IMU's mount is V itself), e = blade cutting-edge
# centre, s = lidar, a = main GNSS antenna. Keys: common/machine/include/dozer/machine/machine.hpp;
# unknown keys are errors. "est." marks values estimated for this class of machine (no
# manufacturer data); values from DESIGN §10 are marked "DESIGN".
name: dh13k
body:
  mass: 13500.0          # [kg] DESIGN (13–14 t)
  cg_height: 1.0         # [m] est.
  yaw_inertia: 60000.0   # [kg m²] est.
track:
  length_on_ground: 2.5  # [m] DESIGN
  width: 0.6             # [m] est. (LGP shoes are wider, ~0.9 m; 0.6 m keeps the tracks in the cut)
  gauge: 1.9             # [m] DESIGN
  contact_centre_x_V: -0.3   # [m] est.
  ground_z_V: -1.8       # [m] est. (IMU 1.8 m above the ground)
  wheel_radius: 0.33     # [m] est. sprocket pitch radius
  speed_lag: 0.4         # [s] est.
  max_speed: 3.0         # [m/s] est.
  samples_per_track: 5
  suspension_frequency: 2.5  # [Hz] est.
  suspension_damping: 0.8    # [-] est.
linkage:
  p_VP: [0.4, -1.4]      # [m] est. push-arm pivot (x, z) in V
  r_PE: [2.95, -0.4]     # [m] est. edge from pivot, arm frame: edge on the ground at beta = 0
  p_VC: [1.4, -0.3]      # [m] est. lift cylinder body anchor
  r_PD: [2.7, 0.6]       # [m] est. lift cylinder anchor on the blade
  arm_y: 1.05            # [m] est.
  beta_min: -0.17        # [rad] est. (≈ 0.5 m below ground)
  beta_max: 0.38         # [rad] est. (≈ 1.1 m lift)
valve:
  deadband: 0.1          # [-] est. spool overlap
  lag: 0.08              # [s] est.
  rated_flow: 0.0021667  # [m³/s] est. 130 L/min at full spool
  max_flow: 0.0016667    # [m³/s] est. 100 L/min pump limit
  piston_area: 0.00636   # [m²] est. 90 mm bore
  annulus_area: 0.00440  # [m²] est. 50 mm rod
  cylinders: 2
  command_timeout: 0.1   # [s] DESIGN §8 (valve falls to neutral when commands stop)
hst:
  gear_ratio: 40.0              # i_G [-] est.
  relative_displacement: 1.0    # eps_m [-] est. (motor at full displacement when dozing)
  max_displacement: 0.000110    # V_g,m [m³/rev] est. 110 cm³
  hydromech_efficiency: 0.92    # eta_m,hm [-] est.
  pressure_lag: 0.03            # [s] est.
  relief_pressure: 45.0e6       # [Pa] est.
blade:
  width: 3.2             # [m] DESIGN
  height: 1.1            # [m] DESIGN
  capacity: 3.5          # [m³ loose] DESIGN
  r_E_top: [-0.25, 1.1]  # [m] est.
  mast_y: 1.3            # [m] est. (paper Fig. 4: masts on the blade)
  mast_height: 1.2       # [m] est.
  mast_radius: 0.04      # [m] est.
  arm_radius: 0.12       # [m] est.
  r_E_arm: [-0.5, 0.3]   # [m] est.
mounts:                  # sensor mounts in V (sensor noise is a scenario's `sensors:` section)
  lidar:                 # X_VS of the Hokuyo YVT-35LX on the cabin roof
    p_VS_V: [0.8, 0.0, 1.3]                # [m] est.
    rpy_VS: [0.0, 0.436332312998582, 0.0]  # [rad] roll, pitch, yaw (Z-Y-X): pitched 25° down
  gnss:                  # dual-antenna RTK receiver
    p_VA_V: [-1.0, 0.5, 2.2]   # [m] est. main antenna a (the position GGA reports)
    baseline_V: [1.0, 0.0, 0.0]  # [-] main → secondary antenna (HDT is its true heading)
self_filter:             # where the machine itself is, with margin: the mapper drops lidar points inside
  boxes_V:               # body, cab, push arms, in V [m]
    - {min: [-3.5, -1.6, -1.0], max: [2.2, 1.6, 2.8]}
  boxes_E:               # blade and masts, in e (moves with the lift) [m]
    - {min: [-0.8, -1.9, -0.15], max: [2.0, 1.9, 2.8]}
origin: {lat_deg: 61.4981, lon_deg: 23.7610, h: 120.0}  # WGS84 origin of I [deg, deg, m ellipsoidal]
