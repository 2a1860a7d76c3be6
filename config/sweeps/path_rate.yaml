# The nominal path's rate (issue 17 item 3, docs/performance.md "Path latency"): the same binary
# with the path fitted after every 20th lidar frame (baseline: the shipped path.period, 1 s),
# every 2nd (hz10) and every frame (hz20), and both with the incremental refit (hz10keep,
# hz20keep), feedforward on, seeds 1-5:
#   dozer-sweep config/sweeps/path_rate.yaml --jobs 2 --out out/sweep-path-rate
# 100 in-process runs (--seeds 1-3: 60); docs/performance.md has the table.
scenarios:
  - config/scenarios/gentle.yaml
  - config/scenarios/undulating.yaml
  - config/scenarios/classes/periodic_3m.yaml
  - config/scenarios/classes/ledge_down.yaml
seeds: {from: 1, to: 5}
feedforward: [on]
sets:
  hz10: {mapping: [mapping.path.period=0.1]}
  hz20: {mapping: [mapping.path.period=0.05]}
  # the incremental refit (docs/mapping.md "Nominal path"): the path in use kept to 1.2 m ahead of e
  hz10keep: {mapping: [mapping.path.period=0.1, mapping.path.keep_ahead=1.2]}
  hz20keep: {mapping: [mapping.path.period=0.05, mapping.path.keep_ahead=1.2]}
goals:
  - figures:
      faults: {worst_max: 0}
      edge_rmse_m: {median_max: 0.03}
