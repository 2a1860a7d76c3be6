#!/usr/bin/env bash
# make results: the closed-loop figures of docs/results.md in one command.
# Usage: tests/results/results.sh BUILD_DIR [OUT_DIR]   (default OUT_DIR out/results)
# Runs gentle, undulating and uphill in-process with feedforward on and off (scenario seeds),
# draws each run's figures with dozer-report when it is built, and prints the summary table and
# the feedforward on/off ratios as Markdown (the table in docs/results.md is this output).
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build}
out=${2:-out/results}
mkdir -p "$out"
# Progress on stderr (run k of n, elapsed), so the Markdown on stdout stays clean.
n=6 k=0 t0=$SECONDS
for s in gentle undulating uphill; do
  for ff in on off; do
    k=$((k + 1))
    dir="$out/$s-ff-$ff"
    printf 'results: run %d of %d: %s, feedforward %s (elapsed %d s)\n' "$k" "$n" "$s" "$ff" $((SECONDS - t0)) >&2
    "$build/bin/dozer-sim" --in-process --scenario "config/scenarios/$s.yaml" --feedforward "$ff" --out "$dir" \
      > "$dir.log" 2>&1 || { echo "results: $s ff $ff failed (see $dir.log)" >&2; exit 1; }
    if [ -x "$build/bin/dozer-report" ]; then
      "$build/bin/dozer-report" "$dir" >> "$dir.log" 2>&1 || echo "results: dozer-report $dir failed (see $dir.log)" >&2
    fi
  done
done
printf 'results: %d runs in %d s; table follows\n' "$n" $((SECONDS - t0)) >&2
python3 - "$out" <<'PY'
import json, os, sys
out = sys.argv[1]
runs = [(s, ff) for s in ('gentle', 'undulating', 'uphill') for ff in ('on', 'off')]
S = {r: json.load(open(os.path.join(out, f'{r[0]}-ff-{r[1]}', 'summary.json'))) for r in runs}
def f(v):
    if isinstance(v, bool): return 'yes' if v else 'no'
    if isinstance(v, dict): return f"{v['p50']:.0f} / {v['p99']:.0f}"
    return f'{v:.3g}'
keys = ['distance_m', 'reached', 'carrying', 't_reached_s', 'load_rms_error', 'load_max_overshoot', 'slip_max',
        'full_slip_s', 'edge_rmse_m', 'edge_true_rmse_m', 'zd_roughness', 'valve_reversals_per_10m',
        'spool_reversals_per_10m', 'soil_moved_m3', 'map_rmse_m', 'path_age_max_s', 'lidar_to_path_latency_ms', 'loop_overruns',
        'loop_compute_us_p99', 'faults', 'fault_flags', 'feedforward_off_s']
print('| figure | ' + ' | '.join(f'{s} ff {ff}' for s, ff in runs) + ' |')
print('|---|' + '---|' * len(runs))
for k in keys:
    print(f'| {k} | ' + ' | '.join(f(S[r].get(k, '')) for r in runs) + ' |')
print()
print('| feedforward on / off | ' + ' | '.join(s for s in ('gentle', 'undulating', 'uphill')) + ' |')
print('|---|---|---|---|')
for k in ('load_rms_error', 'zd_roughness'):
    cells = []
    for s in ('gentle', 'undulating', 'uphill'):
        on, off = S[(s, 'on')][k], S[(s, 'off')][k]
        cells.append(f'{on / off:.3f}' if off else 'n/a')
    print(f'| {k} ratio | ' + ' | '.join(cells) + ' |')
PY
