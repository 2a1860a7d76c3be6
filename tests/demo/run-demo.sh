#!/usr/bin/env bash
# make demo: the simulated worksite with both services, on the loopback profile.
# Usage: tests/demo/run-demo.sh BUILD_DIR SCENARIO      (DEMO_DURATION=S limits the pass, seconds;
#        DEMO_MAP_STORE=off runs dozer-mapping without its tile store; DEMO_MAPPING_SET="k=v ..."
#        overrides dozer-mapping config keys, e.g. DEMO_MAPPING_SET=mapping.path.period=1.0;
#        DEMO_CONTROL_SET="k=v ..." does the same for dozer-control's, e.g.
#        DEMO_CONTROL_SET=control.localization.gnss_latency=0.05;
#        DEMO_DOMAIN=N runs every process on DDS domain N instead of the configs' 42)
#
# Starts dozer-sim (plant, sensors, CAN tunnel, NMEA, lidar over DDS), dozer-mapping and
# dozer-control as separate processes, waits until each sees the others' Health, records
# ControlStatus, VehicleState and the nominal paths with dozer-spy echo (JSON lines), prints a
# progress line every second, and stops everything cleanly. Then dozer-report writes
# summary.json, the figures and report.html (docs/report.md).
# Writes the run folder out/demo/<timestamp>/ and prints its path as the last line:
#   control-status.jsonl, vehicle-state.jsonl, nominal-path.jsonl   the recordings
#   sim/            dozer-sim --out: truth.csv, profile_before/after.csv, meta.json, scenario.yaml
#   map-store/      dozer-mapping's tile files (store.directory), for the map figure
#   control.yaml    the controller config used (s_0, period for the report)
#   *.log, spy-list.txt, summary.json, figures/, report.html
#   recording.mcap  every topic as MCAP (dozer-spy record; open in Foxglove, replay with play)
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

domain_args=()
[ -n "${DEMO_DOMAIN:-}" ] && domain_args=(--domain "$DEMO_DOMAIN")
duration_args=()
[ -n "${DEMO_DURATION:-}" ] && duration_args=(--duration "$DEMO_DURATION")
# "time left": the pass ends when the travelled distance reaches pass_length, or at the scenario's
# duration / DEMO_DURATION: min(time limit − t, (pass_length − distance) / speed).
read -r pass_length speed time_limit expected_s < <(python3 - "$scenario_file" "${DEMO_DURATION:-}" <<'PY'
import sys, yaml
sc = yaml.safe_load(open(sys.argv[1]))
d = sc.get('driver', {})
length, speed = float(sc['pass_length']), float(d['speed'])
limit = float(sc.get('duration', 1e9))
if sys.argv[2]:
    limit = min(limit, float(sys.argv[2]))
expected = min(limit, float(d.get('start_delay', 0.0)) + length / speed)
print(length, speed, limit, f"{expected:.0f}")
PY
)
# The scenario's design (`design:`, docs/design.md "Design scenarios") goes to dozer-mapping as a
# deployment's config/mapping.yaml `design:` would give it: one --set with the same keys.
scenario_design=$(python3 - "$scenario_file" <<'PY'
import sys, yaml, json
d = (yaml.safe_load(open(sys.argv[1])) or {}).get('design') or {}
print(json.dumps(d, separators=(',', ':')) if d.get('file') else '')
PY
)
control_sets=()
for kv in ${DEMO_CONTROL_SET:-}; do control_sets+=(--set "$kv"); done
if [ ${#control_sets[@]} -gt 0 ]; then  # the effective config, overrides included
  "$bin/dozer-control" --config config/control.yaml "${control_sets[@]}" --print-config > "$run_dir/control.yaml"
else
  cp config/control.yaml "$run_dir/control.yaml"
fi

echo "demo: scenario $scenario (about $expected_s s), run folder $run_dir"
# The map store goes into the run folder (the map figure decodes its tiles); DEMO_MAP_STORE=off
# leaves persistence off.
store_dir="$PWD/$run_dir/map-store"
[ "${DEMO_MAP_STORE:-on}" = off ] && store_dir=off
mapping_sets=()
for kv in ${DEMO_MAPPING_SET:-}; do mapping_sets+=(--set "$kv"); done
[ -n "$scenario_design" ] && mapping_sets+=(--set "design=$scenario_design")
start dozer-mapping "$run_dir/dozer-mapping.log" "$bin/dozer-mapping" --config config/mapping.yaml \
  --set "store.directory=$store_dir" "${mapping_sets[@]}" "${domain_args[@]}"
start dozer-control "$run_dir/dozer-control.log" "$bin/dozer-control" --config config/control.yaml \
  "${control_sets[@]}" "${domain_args[@]}"
wait_for_line "$run_dir/dozer-mapping.log" "peer seen: dozer-control" 15
wait_for_line "$run_dir/dozer-control.log" "peer seen: dozer-mapping" 15

# dozer-spy echoes the control status (also the progress line's source), the vehicle state and
# the nominal paths as JSON lines for dozer-report, from before the simulator starts.
record() {  # topic file
  "$bin/dozer-spy" "${domain_args[@]}" echo "$1" --count 100000000 --timeout 100000 > "$run_dir/$2" 2>> "$run_dir/spy.log" &
  pids+=($!)
  names+=(dozer-spy)
}
record rt/dozer/control/status control-status.jsonl
record rt/dozer/state/vehicle vehicle-state.jsonl
record rt/dozer/reference/nominal_path nominal-path.jsonl
# Every topic, lidar clouds and map tiles included, as MCAP for Foxglove and replay (docs/spy.md
# "Record"); SIGTERM at the end closes it with its summary, record.json has its figures.
"$bin/dozer-spy" "${domain_args[@]}" record --out "$run_dir/recording.mcap" > "$run_dir/record.json" 2>> "$run_dir/spy.log" &
pids+=($!)
names+=(dozer-spy-record)
# The spies need a second or two for discovery and TypeLookup; the controller publishes its status
# from the start, so its first line says the recording is on.
wait_for_line "$run_dir/control-status.jsonl" '"_topic"' 15 || echo "demo: recording control status not confirmed" >&2

start dozer-sim "$run_dir/dozer-sim.log" "$bin/dozer-sim" --scenario "$scenario_file" --out "$run_dir/sim" "${duration_args[@]}" "${domain_args[@]}"
sim_pid=${pids[-1]}
wait_for_line "$run_dir/dozer-control.log" "peer seen: dozer-sim" 15
grep -h "peer seen" "$run_dir"/dozer-*.log | sed 's/^/  /'

echo "demo: dozer-spy list"
"$bin/dozer-spy" "${domain_args[@]}" list --wait 2 > "$run_dir/spy-list.txt" || true
sed 's/^/  /' "$run_dir/spy-list.txt"

# Progress line: distance, mode, c_L, slip from the control status, time from the sim.
progress() {
  python3 - "$run_dir" "$pass_length" "$speed" "$time_limit" <<'PY'
import json, os, sys
run = sys.argv[1]
pass_length, speed, time_limit = map(float, sys.argv[2:5])
def last_line(path):
    # The last complete line: the writers flush in blocks, so the file may end mid-line.
    try:
        with open(path, 'rb') as f:
            f.seek(0, os.SEEK_END); size = f.tell(); f.seek(max(0, size - 8192))
            text = f.read().decode(errors='replace')
            lines = text.split('\n')[:-1]
            return lines[-1] if lines else ''
    except OSError:
        return ''
modes = {0: 'OFF', 1: 'STANDBY', 2: 'LOADING', 3: 'CARRYING', 4: 'FAULT'}
truth = last_line(os.path.join(run, 'sim', 'truth.csv')).split(',')
t = dist = left = '?'
if len(truth) > 2 and truth[0] != 't':
    t, dist = f"{float(truth[0]):6.1f}", f"{float(truth[1]):5.1f}"
    left_s = min(time_limit - float(truth[0]), (pass_length - float(truth[1])) / speed)
    left = f"{max(0.0, left_s):5.1f}"
mode = cl = slip = '?'
line = last_line(os.path.join(run, 'control-status.jsonl'))
try:
    d = json.loads(line)['data']
    mode = modes.get(d['mode'], d['mode'])
    cl = f"{d['c_L_raw']:.2f}/{d['c_L_filtered']:.2f}"
    slip = f"{d['slip_left']:.2f}/{d['slip_right']:.2f}"
except Exception:
    pass
print(f"  t {t} s  distance {dist} m  mode {mode}  c_L raw/filt {cl}  slip L/R {slip}  time left {left} s",
      flush=True)
PY
}
while kill -0 "$sim_pid" 2>/dev/null; do
  progress
  sleep 1
done
sim_rc=0
wait "$sim_pid" || sim_rc=$?
echo "demo: dozer-sim finished (exit $sim_rc)"
stop_rc=0
stop_all || stop_rc=$?
trap - EXIT
grep -h "peer lost\|error" "$run_dir"/dozer-*.log | sed 's/^/  /' || true
if [ "$stop_rc" -eq 0 ]; then echo "demo: all processes stopped cleanly; dozer-report:"; else echo "demo: a process failed (above); dozer-report on what was recorded:"; fi
report_rc=0
"$bin/dozer-report" "$run_dir" --control-config "$run_dir/control.yaml" > "$run_dir/dozer-report.log" 2>&1 || report_rc=$?
sed 's/^/  /' "$run_dir/dozer-report.log"
if [ "$report_rc" -ne 0 ]; then echo "demo: dozer-report exited with $report_rc" >&2; fi
if [ -f "$run_dir/summary.json" ]; then sed 's/^/  /' "$run_dir/summary.json"; fi
echo "demo: run folder (summary.json, figures/, report.html):"
echo "$run_dir"
if [ "$sim_rc" -ne 0 ]; then exit $sim_rc; fi
if [ "$stop_rc" -ne 0 ]; then exit $stop_rc; fi
exit $report_rc
