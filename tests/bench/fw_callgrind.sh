#!/bin/sh
# Instructions of vp_fw_step per control tick on the host (callgrind), both designs.
# usage: tests/bench/fw_callgrind.sh [path/to/bench_fw]   (use a Release build)
set -eu
BENCH=${1:-build/release/tests/bench/bench_fw}
OUT=$(mktemp -d)
for mode in 0 1; do
  valgrind --tool=callgrind --collect-atstart=no --callgrind-out-file="$OUT/cg.$mode" \
    "$BENCH" --callgrind "$mode" >"$OUT/log.$mode" 2>"$OUT/err.$mode"
  calls=$(sed -n 's/.*collected \([0-9]*\) vp_fw_step calls.*/\1/p' "$OUT/log.$mode")
  ir=$(sed -n 's/^totals: *\([0-9]*\).*/\1/p' "$OUT/cg.$mode")
  name=$([ "$mode" = 0 ] && echo "phase+AFC" || echo "baseline ")
  echo "$name: vp_fw_step $ir instructions over $calls ticks = $((ir / calls)) instructions/tick (locked, 15 Hz)"
done
rm -rf "$OUT"
