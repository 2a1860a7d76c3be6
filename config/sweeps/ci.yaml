# The CI sweep (ctest sweep_ci, labels sweep and acceptance): the shipped scenarios and issue
# 15's scenario classes over three seeds, feedforward on and off, every goal below asserted by
#   dozer-sweep config/sweeps/ci.yaml --check
# 102 in-process runs, 1.8-5 s of CPU each: about 3 min of wall time on 2 free cores.
# Format: docs/results.md "Sweeps" (services/tools/sweep/include/dozer/sweep/spec.hpp). A new
# scenario is one more line under scenarios:, a goal for it alone a rule with scenarios: [name].
#
# The goals: issue 6's closed-loop acceptance on the four original scenarios, judged over seeds;
# on the classes, issue 15's goals where they hold today (docs/results.md "Issue 15 goals by
# class" lists every goal and class, met or not, from the 20-seed sweep). A goal that does not
# hold on a class is not asserted for it; it is listed there with its figure instead.
scenarios:
  - config/scenarios/gentle.yaml
  - config/scenarios/undulating.yaml
  - config/scenarios/uphill.yaml
  - config/scenarios/flat.yaml
  # issue 15's scenario classes (config/scenarios/classes/, docs/simulator.md)
  - config/scenarios/classes/frozen_rising.yaml
  - config/scenarios/classes/gnss_float.yaml
  - config/scenarios/classes/gnss_float_grade.yaml
  - config/scenarios/classes/grade_down_8pct.yaml
  - config/scenarios/classes/grade_up_8pct.yaml
  - config/scenarios/classes/ledge_down.yaml
  - config/scenarios/classes/ledge_up.yaml
  - config/scenarios/classes/periodic_3m.yaml
  - config/scenarios/classes/periodic_8m.yaml
  - config/scenarios/classes/soil_hardening.yaml
  - config/scenarios/classes/speed_fast.yaml
  - config/scenarios/classes/speed_slow.yaml
  - config/scenarios/classes/steering_heavy.yaml
seeds: [1, 2, 3]
feedforward: [on, off]

goals:
  # The four original scenarios, both modes: no FAULT entry, the target load reached and
  # carrying begun, the edge tracks z_d.
  - scenarios: [gentle, undulating, uphill, flat]
    figures:
      faults: {worst_max: 0}
      reached: {worst_min: 1}
      carrying: {worst_min: 1}
      edge_rmse_m: {worst_max: 0.03}
  # Every scenario with feedforward: the target load reached and the edge on z_d (medians).
  - feedforward: [on]
    figures:
      edge_rmse_m: {median_max: 0.03}
      reached: {median_min: 1}
  # No FAULT and every pass driven to its end, on every seed of every scenario: holds over the
  # 20 seeds of the full sweep since the simulator's tipping bound (b22000e; ledge_up seed 13
  # faulted before: docs/results.md).
  - feedforward: [on]
    figures:
      faults: {worst_max: 0}
      distance_m: {worst_min: 34}
  # gentle (the paper's ground): the load error and slip of the acceptance test, over seeds.
  - scenarios: [gentle]
    feedforward: [on]
    figures:
      load_rms_error: {median_max: 0.05, worst_max: 0.05}
      slip_max: {median_max: 0.15, worst_max: 0.2}
  # Issue 15: load_rms_error <= 0.05 and slip_max < 0.2 (medians) where they hold over the 20
  # seeds (gnss_float and gnss_float_grade since the slip under dead reckoning is not measured
  # and the tracks stand in for the speed: docs/control.md "Slip under dead reckoning").
  - scenarios: [gentle, flat, uphill, grade_up_8pct, grade_down_8pct, speed_slow, speed_fast, steering_heavy,
                gnss_float, gnss_float_grade]
    feedforward: [on]
    figures:
      load_rms_error: {median_max: 0.05}
      slip_max: {median_max: 0.2}
  # A frozen layer rising to 5 cm below the surface: full slip is unavoidable there, and slip
  # must fall below s0 again within 3 m.
  - scenarios: [frozen_rising, undulating]
    feedforward: [on]
    figures:
      slip_recovery_max_m: {worst_max: 3.0}
  # RTK float for 10 s mid-pass, on the gentle ground and on the -8 % grade: the controller's
  # edge within 5 cm of the true edge, in AUTO (over 20 seeds: worst 0.052 m on gnss_float seed
  # 10, 0.036 m on gnss_float_grade; seeds 1-3: 0.023-0.032 m).
  - scenarios: [gnss_float, gnss_float_grade]
    feedforward: [on]
    figures:
      edge_estimate_error_max_m: {worst_max: 0.05}

ratio_goals:
  # Feedforward never worse than reactive-only (ratio of medians), where it holds today.
  - scenarios: [gentle, undulating, uphill, grade_up_8pct, grade_down_8pct, speed_slow, speed_fast,
                steering_heavy, periodic_8m, ledge_up, gnss_float, gnss_float_grade]
    figures:
      load_rms_error: {median_max: 1.0}
  # grade_down's z_d roughness ratio is 0.96 over 20 seeds but 1.03 over seeds 1-3: not asserted.
  - scenarios: [gentle, undulating, uphill, grade_up_8pct, speed_slow, speed_fast, steering_heavy,
                periodic_8m, ledge_up]
    figures:
      zd_roughness: {median_max: 1.0}
  - scenarios: [gentle, undulating, uphill]
    figures:
      load_rms_error: {worst_max: 1.0}
