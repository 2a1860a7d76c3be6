#!/usr/bin/env bash
# A fuzzing campaign (`make fuzz`): every libFuzzer target of a DOZER_FUZZ build for SECONDS
# each, one after the other, from its seed corpus plus what earlier runs kept in
# <build>/fuzz/corpus-<target>. Logs in <build>/fuzz/campaign/<target>.log, crashes in
# <build>/fuzz/artifacts/, and a table of the figures libFuzzer printed last (executions,
# cov: edges, ft: features, corpus) in <build>/fuzz/campaign/summary.md.
#   tests/fuzz/campaign.sh build-fuzz 600            # all targets, 10 min each
#   tests/fuzz/campaign.sh build-fuzz 60 nmea config # two targets, 1 min each
set -euo pipefail
build=${1:?usage: campaign.sh <fuzz build dir> <seconds per target> [target ...]}
seconds=${2:?seconds per target}
shift 2
src=$(cd "$(dirname "$0")/../.." && pwd)
out="$build/fuzz/campaign"
summary="$out/${CAMPAIGN_SUMMARY:-summary.md}"  # another name for a second, parallel campaign
mkdir -p "$out" "$build/fuzz/artifacts"
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  for b in "$build"/test-bin/fuzz_*; do
    n=$(basename "$b")
    [ "$n" = fuzz_make_corpus ] && continue
    targets+=("${n#fuzz_}")
  done
fi
status=0
{
  echo "| target | seconds | executions | exec/s | cov | ft | corpus | result |"
  echo "|---|---|---|---|---|---|---|---|"
} > "$summary"
for t in "${targets[@]}"; do
  bin="$build/test-bin/fuzz_$t"
  work="$build/fuzz/corpus-$t"
  mkdir -p "$work"
  # The same options as the ctest of the target (tests/fuzz/CMakeLists.txt), longer.
  max_len=$(sed -n "s/.*-max_len=\([0-9]*\).*/\1/p" <(ctest --test-dir "$build" -R "^fuzz_$t\$" -N -V 2>/dev/null) | head -1)
  echo "fuzz_$t: ${seconds} s" >&2
  result=ok
  if ! (cd "$src" && "$bin" -max_total_time="$seconds" -seed=1 ${max_len:+-max_len=$max_len} \
        -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
        -artifact_prefix="$build/fuzz/artifacts/$t-" "$work" "tests/fuzz/corpus/$t") \
        > "$out/$t.log" 2>&1; then
    result="FAILED (see $out/$t.log)"
    status=1
  fi
  last=$(grep -E '^#[0-9]+' "$out/$t.log" | tail -1 || true)
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$out/$t.log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$out/$t.log" | tail -1)
  cov=$(sed -n 's/.* cov: \([0-9]*\).*/\1/p' <<<"$last")
  ft=$(sed -n 's/.* ft: \([0-9]*\).*/\1/p' <<<"$last")
  corp=$(sed -n 's/.* corp: \([0-9]*\/[0-9a-zA-Z]*\).*/\1/p' <<<"$last")
  echo "| $t | $seconds | ${execs:-?} | ${rate:-?} | ${cov:-?} | ${ft:-?} | ${corp:-?} | $result |" >> "$summary"
done
cat "$summary"
exit $status
