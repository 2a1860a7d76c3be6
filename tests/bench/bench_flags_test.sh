#!/usr/bin/env bash
# Every benchmark binary honours Google Benchmark's own output flags: with
# --benchmark_format=json its stdout is one JSON document (the extra sentences — ratios against
# the peer, the control step's budget share — go to stderr), and --benchmark_out writes the file.
# Each binary runs one or two of its short cases (--benchmark_filter, small --benchmark_min_time).
# Usage: bench_flags_test.sh BIN_DIR
set -euo pipefail
bin=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0

check() {  # NAME FILTER EXPECT_STDERR [flags...]
  local name=$1 filter=$2 expect=$3
  shift 3
  if [ ! -x "$bin/$name" ]; then echo "FAIL $name: not built in $bin"; fail=1; return; fi
  if ! "$bin/$name" --benchmark_filter="$filter" --benchmark_format=json \
      --benchmark_out="$tmp/$name.out.json" --benchmark_out_format=json "$@" \
      > "$tmp/$name.stdout" 2> "$tmp/$name.stderr"; then
    echo "FAIL $name: exit $? (stderr: $(head -c 400 "$tmp/$name.stderr"))"; fail=1; return
  fi
  if ! python3 - "$tmp/$name.stdout" "$tmp/$name.out.json" "$filter" <<'PY'
import json, re, sys
for path in sys.argv[1:3]:
    d = json.load(open(path))  # fails on any extra line
    names = [b['name'] for b in d['benchmarks']]
    assert names, f'{path}: no benchmark ran'
    assert all(re.search(sys.argv[3], n) for n in names), f'{path}: {names} outside the filter'
    assert 'context' in d and 'date' in d['context'], f'{path}: no context'
PY
  then echo "FAIL $name: stdout or --benchmark_out is not one JSON document"; fail=1; return; fi
  if [ -n "$expect" ] && ! grep -q "$expect" "$tmp/$name.stderr"; then
    echo "FAIL $name: stderr lacks '$expect'"; fail=1; return
  fi
  echo "ok   $name"
}

check bench_mapping '/2590$' 'ratio ElevationMap/OctoMap at 2590' --benchmark_min_time=0.02
check bench_control 'BM_ControlStep' 'ControlStep: p50'
check bench_sim 'BM_PlantConstruct' '' --benchmark_min_time=0.02
check bench_sim_lidar 'BM_LidarFrame' '' --benchmark_min_time=0.02
exit $fail
