# The full sweep (make sweep → out/sweep): the shipped scenarios over 20 seeds, feedforward on and
# off; its table.md is the distribution table of docs/results.md.
# Format: docs/results.md "Sweeps" (services/tools/sweep/include/dozer/sweep/spec.hpp).
scenarios:
  - config/scenarios/gentle.yaml
  - config/scenarios/undulating.yaml
  - config/scenarios/uphill.yaml
  - config/scenarios/flat.yaml
seeds: {from: 1, to: 20}
feedforward: [on, off]
