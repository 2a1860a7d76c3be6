# The CI sweep (ctest sweep_ci, labels sweep and acceptance): the shipped scenarios over three
# seeds, feedforward on and off, every goal below asserted by
#   dozer-sweep config/sweeps/ci.yaml --check
# 24 in-process runs, ~5 s of CPU each: about 1 min of wall time on 2 free cores.
# Format: docs/results.md "Sweeps" (services/tools/sweep/include/dozer/sweep/spec.hpp). A new
# scenario is one more line under scenarios:, a goal for it alone a rule with scenarios: [name].
#
# The goals are the closed-loop acceptance of issue 6 (tests/acceptance) judged over seeds
# instead of on one: they hold on the current controller. Issue 15's goals (load_rms_error <= 0.05
# and slip_max < 0.2 on every class, feedforward never worse than reactive-only, gentle
# load_rms_error <= 0.03 and slip_max < 0.10) do not all hold yet; they are added here as the
# work of that issue makes them true.
scenarios:
  - config/scenarios/gentle.yaml
  - config/scenarios/undulating.yaml
  - config/scenarios/uphill.yaml
  - config/scenarios/flat.yaml
seeds: [1, 2, 3]
feedforward: [on, off]

goals:
  # Every scenario, both modes: no FAULT entry, the target load reached and carrying begun, the
  # edge tracks z_d.
  - figures:
      faults: {worst_max: 0}
      reached: {worst_min: 1}
      carrying: {worst_min: 1}
      edge_rmse_m: {worst_max: 0.03}
  # With feedforward every pass is driven to its end.
  - feedforward: [on]
    figures:
      distance_m: {worst_min: 34}
  # gentle (the paper's ground): the load error and slip of the acceptance test, over seeds.
  - scenarios: [gentle]
    feedforward: [on]
    figures:
      load_rms_error: {median_max: 0.05, worst_max: 0.05}
      slip_max: {median_max: 0.15, worst_max: 0.2}

ratio_goals:
  # Feedforward beats reactive-only where the ground has shape (flat ground gives it nothing to
  # anticipate: ratios about 1, see docs/results.md "Sweeps").
  - scenarios: [gentle, undulating, uphill]
    figures:
      load_rms_error: {median_max: 1.0, worst_max: 1.0}
      zd_roughness: {median_max: 1.0}
