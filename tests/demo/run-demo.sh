#!/usr/bin/env bash
# make demo: runs dozer's services on the loopback profile and writes a run folder.
# Usage: tests/demo/run-demo.sh BUILD_DIR SCENARIO
# Until the simulated worksite (dozer-sim) exists, the demo starts dozer-mapping and
# dozer-control, shows each one discovering the other's health, watches them with dozer-spy for
# a few seconds and stops them cleanly.
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build}
scenario=${2:-gentle}
bin="$build/bin"
export DOZER_FASTDDS_PROFILE="$PWD/deploy/fastdds/loopback.xml"
run_dir="out/demo/$(date -u +%Y%m%dT%H%M%SZ)"
mkdir -p "$run_dir"

pids=()
cleanup() {
  for pid in "${pids[@]}"; do
    if kill -0 "$pid" 2>/dev/null; then kill -TERM "$pid" 2>/dev/null || true; fi
  done
  for pid in "${pids[@]}"; do wait "$pid" 2>/dev/null || true; done
}
trap cleanup EXIT

wait_for_line() {  # file pattern timeout_s
  local deadline=$((SECONDS + $3))
  until grep -q "$2" "$1" 2>/dev/null; do
    if [ $SECONDS -ge $deadline ]; then echo "demo: timed out waiting for '$2' in $1" >&2; return 1; fi
    sleep 0.1
  done
}

echo "demo: scenario '$scenario' needs dozer-sim; running the service-discovery demo (run folder $run_dir)"
"$bin/dozer-mapping" --config config/mapping.yaml 2> "$run_dir/dozer-mapping.log" &
pids+=($!)
"$bin/dozer-control" --config config/control.yaml 2> "$run_dir/dozer-control.log" &
pids+=($!)

wait_for_line "$run_dir/dozer-mapping.log" "peer seen: dozer-control" 10
wait_for_line "$run_dir/dozer-control.log" "peer seen: dozer-mapping" 10
grep -h "peer seen" "$run_dir"/dozer-*.log | sed 's/^/  /'

if [ -x "$bin/dozer-spy" ]; then
  echo "demo: dozer-spy list"
  "$bin/dozer-spy" list --wait 2 | tee "$run_dir/spy-list.txt" | sed 's/^/  /'
  echo "demo: dozer-spy echo rt/dozer/health (4 samples)"
  "$bin/dozer-spy" echo rt/dozer/health --count 4 --timeout 5 | tee "$run_dir/spy-health.jsonl" | cut -c1-160 | sed 's/^/  /'
fi

cleanup
trap - EXIT
for pid in "${pids[@]}"; do :; done
echo "demo: both services stopped cleanly; logs in $run_dir"
echo "$run_dir"
