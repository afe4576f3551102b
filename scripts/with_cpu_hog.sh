#!/usr/bin/env bash
# Runs a command while every core is kept busy by a CPU hog (one busy loop a core, at the
# same priority), and ends the hog with it: `make test-stress`'s loaded run.
#   scripts/with_cpu_hog.sh COMMAND [ARG ...]
set -uo pipefail
[ $# -gt 0 ] || { echo "usage: $0 COMMAND [ARG ...]" >&2; exit 2; }
hogs=()
for _ in $(seq "$(nproc --all)"); do
  sh -c 'while :; do :; done' &
  hogs+=($!)
done
trap 'kill "${hogs[@]}" 2>/dev/null' EXIT
echo "with_cpu_hog: ${#hogs[@]} busy loops (pids ${hogs[*]}) beside: $*"
"$@"
