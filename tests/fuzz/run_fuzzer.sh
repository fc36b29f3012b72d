#!/usr/bin/env bash
# Runs one fuzz target: first the kept regression inputs (each must pass), then a bounded
# fuzzing session seeded from tests/fuzz/seeds and, when present, ../shared/corpus.
# usage: run_fuzzer.sh BINARY NAME SECONDS WORKDIR
set -euo pipefail
bin=$1 name=$2 seconds=$3 work=$4
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
rm -rf "$work" && mkdir -p "$work/corpus" "$work/artifacts"
cp "$here/seeds/$name"/* "$work/corpus/" 2>/dev/null || true
corpus="$root/../shared/corpus"
if [ -d "$corpus" ]; then
  case $name in
    domain) find "$corpus" -name domain.pddl | head -20 | while read -r f; do cp "$f" "$work/corpus/$(echo "$f" | md5sum | cut -c1-12)"; done ;;
    problem) find "$corpus" -name 'p0[12].pddl' | head -20 | while read -r f; do cp "$f" "$work/corpus/$(echo "$f" | md5sum | cut -c1-12)"; done ;;
    plan) find "$corpus" -name '*.plan' | head -20 | while read -r f; do cp "$f" "$work/corpus/$(echo "$f" | md5sum | cut -c1-12)"; done ;;
  esac
else
  echo "run_fuzzer: ../shared/corpus not found; seeding from tests/fuzz/seeds only"
fi
regressions=("$here/regressions/$name"/*)
if [ -e "${regressions[0]}" ]; then
  echo "run_fuzzer: replaying ${#regressions[@]} kept regression input(s)"
  "$bin" -runs=0 "${regressions[@]}"
fi
echo "run_fuzzer: fuzzing $name for $seconds s"
if ! "$bin" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=16384 -print_final_stats=1 \
     -artifact_prefix="$work/artifacts/" "$work/corpus" 2>"$work/log.txt"; then
  tail -40 "$work/log.txt"
  echo "run_fuzzer: FINDING in $name: keep it as a regression: cp $work/artifacts/* $here/regressions/$name/"
  exit 1
fi
grep -E "stat::number_of_executed_units|Done [0-9]+ runs" "$work/log.txt" | tail -2
echo "run_fuzzer: $name crash-free"
