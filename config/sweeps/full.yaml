# The full sweep (make sweep → out/sweep): the shipped scenarios and issue 15's classes over 20
# seeds, feedforward on and off (680 runs, about 22 min on 2 free cores); its table.md is the
# distribution table of docs/results.md.
# Format: docs/results.md "Sweeps" (services/tools/sweep/include/dozer/sweep/spec.hpp).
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
seeds: {from: 1, to: 20}
feedforward: [on, off]
