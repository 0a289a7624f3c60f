#!/usr/bin/env bash
# bench_realtime.sh: the real-time table. Real-time runs (tests/bench/rt_run.sh: the plant on
# deadlines, the controller on its own timer) at several time factors and clock offsets, each
# with a random phase; per run: time factor, clock offset, overruns per 10^4 ticks (plant,
# controller), ticks without an answer, gamma RMS/peak while locked (the plant's true crank
# angles), final state/fault. The JSON lines go to OUT/realtime.jsonl. Not a test.
# Usage: tools/vcan-run -t 1800 --rt 50 -- tests/bench/bench_realtime.sh BIN_DIR [OUT_DIR]
#   env: SCALES ("1.0 0.5 0.2 0.1"), PPMS ("-200 200"), DUR (6 simulated s per run)
set -euo pipefail
case "${1:-}" in
  -h | --help) sed -n '2,10p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
  -*) echo "bench_realtime.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  "") echo "bench_realtime.sh: BIN_DIR missing (see --help)" >&2; exit 2 ;;
esac
BIN=$1 OUT=${2:-$(mktemp -d /tmp/vp-bench-rt.XXXXXX)}
HERE=$(cd "$(dirname "$0")" && pwd)
SCALES=${SCALES:-1.0 0.5 0.2 0.1} PPMS=${PPMS:--200 200} DUR=${DUR:-6}
mkdir -p "$OUT"; : >"$OUT/realtime.jsonl"
json() { sed -n "s/.*\"$2\":\"\{0,1\}\([^,\"}]*\).*/\1/p" <<<"$1"; }
printf '%-6s %-8s %-6s %-10s %-10s %-8s %-8s %-10s %-10s %s\n' factor ppm phase "ovr/1e4 pl" \
  "ovr/1e4 fw" no-answer locked_s "gamma rms" "gamma pk" "final"
for s in $SCALES; do
  for ppm in $PPMS; do
    line=$("$HERE/rt_run.sh" "$BIN" --scale "$s" --ppm "$ppm" --duration "$DUR" --out "$OUT/run_${s}_${ppm}")
    echo "$line" >>"$OUT/realtime.jsonl"
    printf '%-6s %-8s %-6s %-10s %-10s %-8s %-8s %-10s %-10s %s/%s\n' "$s" "$ppm" "$(json "$line" clock_phase)" \
      "$(json "$line" plant_overruns_per_1e4)" "$(json "$line" fw_overruns_per_1e4)" \
      "$(json "$line" ticks_without_torque)" "$(json "$line" locked_s)" "$(json "$line" gamma_rms_deg)" \
      "$(json "$line" gamma_peak_deg)" "$(json "$line" fw_state)" "$(json "$line" fw_fault)"
  done
done
echo "JSON lines: $OUT/realtime.jsonl"
