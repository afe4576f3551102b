#!/usr/bin/env bash
# Runs every fuzz target for SECONDS (default 60), two at a time (the machine's two cores),
# each from its checked-in seeds (corpus/<target>) with what earlier runs found
# (target/work/<target>), and prints one line per target: executions, corpus size, peak memory.
# Exit code 1 if any target found a crash, a hang (an input over 10 s) or an out-of-memory
# (an allocation or a resident size over 2 GiB); the input is kept in artifacts/<target>/.
#   fuzz/run.sh [SECONDS]          (make fuzz FUZZ_SECONDS=...)
# FUZZ_DEV=1 builds the targets with the dev profile (unoptimised: a quicker build, fewer
# executions a second; CI's short runs), else the release profile.
set -uo pipefail
cd "$(dirname "$0")"
SECONDS_EACH=${1:-60}
TARGETS=(task_spec npz_discover npz_gestures urdf)
JOBS=${FUZZ_JOBS:-2}
if [ -n "${FUZZ_DEV:-}" ]; then PROFILE=--dev; else PROFILE=--release; fi

cargo fuzz build -s none $PROFILE || exit 1

run() {
  local t=$1
  mkdir -p "target/work/$t" "artifacts/$t"
  cargo fuzz run -s none $PROFILE "$t" "target/work/$t" "corpus/$t" -- \
    -max_total_time="$SECONDS_EACH" -rss_limit_mb=2048 -malloc_limit_mb=2048 -timeout=10 \
    -print_final_stats=1 -artifact_prefix="artifacts/$t/" >"target/work/$t.log" 2>&1
  echo $? >"target/work/$t.rc"
}

for ((i = 0; i < ${#TARGETS[@]}; i += JOBS)); do
  for t in "${TARGETS[@]:i:JOBS}"; do run "$t" & done
  wait
done

failed=0
printf '%-14s %12s %8s %8s  %s\n' target executions corpus rss_mb result
for t in "${TARGETS[@]}"; do
  log="target/work/$t.log"
  execs=$(grep -oP 'stat::number_of_executed_units:\s*\K\d+' "$log" || echo "?")
  rss=$(grep -oP 'stat::peak_rss_mb:\s*\K\d+' "$log" || echo "?")
  corpus=$(find "target/work/$t" -type f | wc -l)
  if [ "$(cat "target/work/$t.rc")" = 0 ]; then result=ok; else
    result="FAILED: $(grep -m1 -E 'ERROR: libFuzzer|panicked|SUMMARY' "$log")"; failed=1; fi
  printf '%-14s %12s %8s %8s  %s\n' "$t" "$execs" "$corpus" "$rss" "$result"
done
[ $failed = 0 ] || { echo "fuzz: a target failed; its log is fuzz/target/work/<target>.log" >&2; exit 1; }
