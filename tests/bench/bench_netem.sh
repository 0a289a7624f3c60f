#!/usr/bin/env bash
# bench_netem.sh: the impaired-bus table. One real-time run (tests/bench/rt_run.sh: the plant on
# deadlines, the controller on its own timer, clocks 100 ppm apart) per scenario, each in its own
# tools/vcan-run --netem sandbox (Linux traffic control on vcan0, egress of every node); per
# scenario: gamma RMS/peak while locked (true crank angles), time locked, ticks without an answer,
# the E2E counters of both receivers (rejected, bad CRC, skipped, stale, repeated), the
# controller's final state and fault, and whether the drives ended safe; late_ms: the plant's
# worst lateness in wall ms (a sandbox stalled by the host: its row says so, not the bus). A
# delay is of wall time: it is given here in bus time and divided by the time factor for netem.
# Not a test.
# Usage: tests/bench/bench_netem.sh BIN_DIR [OUT_DIR]   (on the host; it calls tools/vcan-run)
#   env: SCALE (0.2), PPM (100), DUR (8 simulated s), ONLY ("NAME ...": just these scenarios),
#        RT (50: vcan-run --rt, SCHED_FIFO priority; "" for normal scheduling)
set -euo pipefail
if [ "${1:-}" = -h ] || [ "${1:-}" = --help ]; then sed -n '2,13p' "$0" | sed 's/^# \{0,1\}//'; exit 0; fi
[ $# -ge 1 ] || { echo "bench_netem.sh: BIN_DIR missing (see --help)" >&2; exit 2; }
[ "${1#-}" = "$1" ] || { echo "bench_netem.sh: unknown option '$1' (see --help)" >&2; exit 2; }
BIN=$(cd "$1" && pwd) OUT=${2:-$(mktemp -d /tmp/vp-bench-netem.XXXXXX)}
HERE=$(cd "$(dirname "$0")" && pwd) ROOT=$(cd "$(dirname "$0")/../.." && pwd)
SCALE=${SCALE:-0.2} PPM=${PPM:-100} DUR=${DUR:-8} RT=${RT-50}
# wall time of a bus-time delay in ms
wall_ms() { awk -v d="$1" -v f="$SCALE" 'BEGIN { printf "%.3fms", d / f }'; }
# a 1 Mbit/s bus in wall time: netem's rate serialises the frames of every node (one qdisc on
# vcan0, echo=1), 16 bytes of struct can_frame each (128 bits: about a real 8-byte CAN frame with
# its stuff bits); with a rate netem keeps the order even under jitter, as one CAN bus does
bus_rate() { awk -v f="$SCALE" 'BEGIN { printf "%dbit", 1e6 * f }'; }
# name | netem arguments ("" = none)
scenarios=(
  "none|"
  "loss_0.1%|loss 0.1%"
  "loss_1%|loss 1%"
  "loss_5%|loss 5%"
  "burst_GE|loss gemodel 1% 30% 100% 0%"
  "delay_0.2±0.2ms|delay $(wall_ms 0.2) $(wall_ms 0.2)"
  "bus_1Mbit|rate $(bus_rate)"
  "delay_in_order|delay $(wall_ms 0.2) $(wall_ms 0.2) rate $(bus_rate)"
  "duplicate_1%|duplicate 1%"
  "reorder_25%|delay $(wall_ms 0.2) reorder 25% 50%"
  "corrupt_0.1%|corrupt 0.1%"
  "corrupt_1%|corrupt 1%"
  "loss_20%|loss 20%"
)
mkdir -p "$OUT"; : >"$OUT/netem.jsonl"
json() { sed -n "s/.*\"$2\":\"\{0,1\}\([^,\"}]*\).*/\1/p" <<<"$1"; }
echo "real time at x$SCALE of wall speed, controller clock $PPM ppm off (SYNC-aligned), $DUR simulated s per scenario${RT:+, SCHED_FIFO $RT}"
printf '%-16s %-9s %-9s %-8s %-7s %-9s %-22s %-14s %-13s %s\n' scenario "g_rms" "g_peak" locked_s no_ans \
  late_ms "fw rej/crc/skip/stale/rep" "plant rej/crc" "echo fw/plant" "final (safe?)"
for sc in "${scenarios[@]}"; do
  name=${sc%%|*} args=${sc#*|}
  [ -z "${ONLY:-}" ] || [[ " $ONLY " == *" $name "* ]] || continue
  netem=()
  [ -z "$args" ] || netem=(--netem "$args")
  [ -z "$RT" ] || netem+=(--rt "$RT")
  dir="$OUT/${name//[^A-Za-z0-9_.]/_}"
  line=$("$ROOT/tools/vcan-run" -t 600 "${netem[@]}" -- "$HERE/rt_run.sh" "$BIN" --scale "$SCALE" \
    --ppm "$PPM" --duration "$DUR" --out "$dir" 2>"$dir.err" | tail -1) || true
  if [ -z "$line" ]; then
    printf '%-16s run failed: %s\n' "$name" "$(tail -2 "$dir.err" | tr '\n' ' ')"
    continue
  fi
  echo "{\"scenario\":\"$name\",\"netem\":\"$args\",${line#\{}" >>"$OUT/netem.jsonl"
  st=$(json "$line" fw_state) fa=$(json "$line" fw_fault)
  safe=ok
  # a fault must end with the drives off (the plant's last torque command zero), else UNSAFE
  [ "$fa" = NONE ] || [ "$(json "$line" drives_final)" = off ] || safe=UNSAFE
  printf '%-16s %-9s %-9s %-8s %-7s %-9s %-22s %-14s %-13s %s\n' "$name" "$(json "$line" gamma_rms_deg)" \
    "$(json "$line" gamma_peak_deg)" "$(json "$line" locked_s)" "$(json "$line" ticks_without_torque)" \
    "$(awk -v u="$(json "$line" plant_max_late_us)" 'BEGIN { printf "%.1f", u / 1000 }')" \
    "$(json "$line" fw_rx_rejected)/$(json "$line" fw_rx_bad_crc)/$(json "$line" fw_rx_skipped)/$(json "$line" fw_rx_stale)/$(json "$line" fw_rx_repeated)" \
    "$(json "$line" plant_rx_rejected)/$(json "$line" plant_rx_bad_crc)" \
    "$(json "$line" fw_echoes)/$(json "$line" plant_echoes)" "$st/$fa ($safe)"
done
echo "JSON lines: $OUT/netem.jsonl"
