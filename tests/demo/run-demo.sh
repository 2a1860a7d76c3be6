#!/usr/bin/env bash
# make demo: the simulated worksite with both services, on the loopback profile.
# Usage: tests/demo/run-demo.sh BUILD_DIR SCENARIO      (DEMO_DURATION=S limits the pass, seconds)
#
# Starts dozer-sim (plant, sensors, CAN tunnel, NMEA, lidar over DDS), dozer-mapping and
# dozer-control as separate processes, waits until each sees the others' Health, prints a
# progress line every second, watches the domain with dozer-spy, and stops everything cleanly.
# Writes the run folder out/demo/<timestamp>/ and prints its path as the last line.
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build}
scenario=${2:-gentle}
bin="$build/bin"
scenario_file="config/scenarios/$scenario.yaml"
[ -f "$scenario_file" ] || { echo "demo: no scenario $scenario_file" >&2; exit 2; }
export DOZER_FASTDDS_PROFILE="$PWD/deploy/fastdds/loopback.xml"
run_dir="out/demo/$(date -u +%Y%m%dT%H%M%SZ)"
mkdir -p "$run_dir"

pids=()
names=()
stop_all() {
  local rc=0
  for pid in "${pids[@]}"; do kill -TERM "$pid" 2>/dev/null || true; done
  for i in "${!pids[@]}"; do
    local code=0
    wait "${pids[$i]}" 2>/dev/null || code=$?
    # 0: stopped cleanly; 1 for dozer-spy echo means it stopped before its count (expected).
    if [ "$code" -ne 0 ] && [ "${names[$i]}" != "dozer-spy" ]; then
      echo "demo: ${names[$i]} exited with $code" >&2
      rc=1
    fi
  done
  pids=()
  return $rc
}
trap 'stop_all || true' EXIT

wait_for_line() {  # file pattern timeout_s
  local deadline=$((SECONDS + $3))
  until grep -q "$2" "$1" 2>/dev/null; do
    if [ $SECONDS -ge $deadline ]; then echo "demo: timed out waiting for '$2' in $1" >&2; return 1; fi
    sleep 0.1
  done
}

start() {  # name log args...
  local name=$1 log=$2
  shift 2
  "$@" 2> "$log" &
  pids+=($!)
  names+=("$name")
}

duration_args=()
[ -n "${DEMO_DURATION:-}" ] && duration_args=(--duration "$DEMO_DURATION")
echo "demo: scenario $scenario, run folder $run_dir"
start dozer-mapping "$run_dir/dozer-mapping.log" "$bin/dozer-mapping" --config config/mapping.yaml
start dozer-control "$run_dir/dozer-control.log" "$bin/dozer-control" --config config/control.yaml
wait_for_line "$run_dir/dozer-mapping.log" "peer seen: dozer-control" 15
wait_for_line "$run_dir/dozer-control.log" "peer seen: dozer-mapping" 15
start dozer-sim "$run_dir/dozer-sim.log" "$bin/dozer-sim" --scenario "$scenario_file" --out "$run_dir/sim" "${duration_args[@]}"
sim_pid=${pids[-1]}
wait_for_line "$run_dir/dozer-control.log" "peer seen: dozer-sim" 15
grep -h "peer seen" "$run_dir"/dozer-*.log | sed 's/^/  /'

echo "demo: dozer-spy list"
"$bin/dozer-spy" list --wait 2 > "$run_dir/spy-list.txt" || true
sed 's/^/  /' "$run_dir/spy-list.txt"

# Progress line: distance, mode, c_L, slip from the control status, time from the sim.
progress() {
  python3 - "$run_dir" <<'PY'
import json, os, sys
run = sys.argv[1]
def last_line(path):
    try:
        with open(path, 'rb') as f:
            f.seek(0, os.SEEK_END); size = f.tell(); f.seek(max(0, size - 4096))
            lines = f.read().decode(errors='replace').strip().splitlines()
            return lines[-1] if lines else ''
    except OSError:
        return ''
modes = {0: 'OFF', 1: 'STANDBY', 2: 'LOADING', 3: 'CARRYING', 4: 'FAULT'}
truth = last_line(os.path.join(run, 'sim', 'truth.csv')).split(',')
t = dist = '?'
if len(truth) > 2 and truth[0] != 't':
    t, dist = f"{float(truth[0]):6.1f}", f"{float(truth[1]):5.1f}"
mode = cl = slip = '?'
line = last_line(os.path.join(run, 'control-status.jsonl'))
try:
    d = json.loads(line)['data']
    mode = modes.get(d['mode'], d['mode'])
    cl = f"{d['c_L_raw']:.2f}/{d['c_L_filtered']:.2f}"
    slip = f"{d['slip_left']:.2f}/{d['slip_right']:.2f}"
except Exception:
    pass
print(f"  t {t} s  distance {dist} m  mode {mode}  c_L raw/filt {cl}  slip L/R {slip}", flush=True)
PY
}
# dozer-spy echoes the control status as JSON lines for the progress line.
"$bin/dozer-spy" echo rt/dozer/control/status --count 100000000 --timeout 100000 \
  > "$run_dir/control-status.jsonl" 2> "$run_dir/spy.log" &
pids+=($!)
names+=(dozer-spy)

while kill -0 "$sim_pid" 2>/dev/null; do
  progress
  sleep 1
done
sim_rc=0
wait "$sim_pid" || sim_rc=$?
echo "demo: dozer-sim finished (exit $sim_rc)"
stop_all
trap - EXIT
grep -h "peer lost\|error" "$run_dir"/dozer-*.log | sed 's/^/  /' || true
echo "demo: all processes stopped cleanly; logs, control status and ground truth in:"
echo "$run_dir"
exit $sim_rc
