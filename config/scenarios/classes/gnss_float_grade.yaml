# gnss_float_grade: the −8 % grade of grade_down_8pct (2.9 m of fall over the pass, 0.40 m/s)
# with the GNSS in RTK float for 10 s mid-pass (t = 30–40 s), as in gnss_float. On a grade the
# unobserved forward speed of dead reckoning moves the height too (the body's height follows the
# travelled distance times the pitch), and the eq. 15 slip divides by that speed: tests that
# control neither lifts the blade for a slip it cannot measure nor loses the edge (docs/control.md
# "Slip under dead reckoning"; before the track-speed aiding every seed left AUTO or stalled).
# Class scenario (config/scenarios/classes/, docs/simulator.md "Scenario classes").
# Keys: services/sim/include/dozer/sim/scenario.hpp (docs/simulator.md explains each model).
name: gnss_float_grade
machine: config/machine/dh13k.yaml
seed: 23
duration: 155.0          # [s]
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
  segments:
    - {length: 2.0, gradient: -0.04}
    - {length: 40.0, gradient: -0.08}
    - {length: 10.0, gradient: 0.0}
  bumps: []
  frozen_depth:
    - {x: 0.0, depth: 0.5}
  track_samples: 26       # ground under each track every 0.1 m for the body pose (docs/simulator.md §5)
  roughness: 0.005
  roughness_length: 0.5
soil:                    # the gentle scenario's soil (loosened soil over frozen ground, paper §V)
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
  speed: 0.4
  start_delay: 1.0
  steering: []
  engage_distance: 2.0
  target_c_ld: 0.55
  feedforward: true
  initial_beta: 0.05
sensors:
  gnss:
    episodes:            # fixed, float for 10 s mid-pass, fixed again
      - {t_begin: 0.0, quality: fixed}
      - {t_begin: 30.0, quality: float}
      - {t_begin: 40.0, quality: fixed}
