#!/bin/sh
# Instructions of vp_fw_step per control tick on the host (callgrind), both designs.
# usage: tests/bench/fw_callgrind.sh [path/to/bench_fw]   (use a Release build)
set -eu
case "${1:-}" in
  -h|--help)
    cat <<'EOF'
Usage: tests/bench/fw_callgrind.sh [BENCH_FW]

Instructions of vp_fw_step per control tick on the host, counted by valgrind's
callgrind while bench_fw --callgrind holds each design locked at 15 Hz
(phase+AFC and the baseline). BENCH_FW defaults to
build/release/tests/bench/bench_fw (use a Release build).
Exit status: 0 ok, 1 valgrind or bench_fw failed, 2 bad argument.
EOF
    exit 0 ;;
  -*) echo "fw_callgrind.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
esac
BENCH=${1:-build/release/tests/bench/bench_fw}
[ -x "$BENCH" ] || { echo "fw_callgrind.sh: '$BENCH' is not an executable bench_fw" >&2; exit 2; }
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
