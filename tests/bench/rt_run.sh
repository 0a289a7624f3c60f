#!/usr/bin/env bash
# rt_run.sh: one scripted real-time run over vcan0 (inside tools/vcan-run): vp-plant --realtime
# and vp-fw on its own timer, both at a time scale, the controller's clock off the plant's by a
# rate offset with a random phase; autostart 15 Hz, gamma 0. Prints one JSON line: the time
# factor, the clock offset and phase, late ticks and overruns of both nodes (and per 10^4
# ticks), ticks without an answer, gamma RMS/peak while locked (the plant's true crank angles
# against the controller's reference), the controller's final state and fault, and the E2E
# counters of both. For benchmarks and for impairment runs, e.g.
#   tools/vcan-run --netem 'loss 1%' -- tests/bench/rt_run.sh build/release/bin --scale 0.2
# Usage: rt_run.sh BIN_DIR [--scale F] [--ppm PPM] [--phase F] [--duration S] [--out DIR]
#                          [--iface IF] [-- extra vp-fw options]
set -euo pipefail
usage() { sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//'; }
case "${1:-}" in
  -h | --help) usage; exit 0 ;;
  -*) echo "rt_run.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  "") echo "rt_run.sh: BIN_DIR missing (see --help)" >&2; exit 2 ;;
esac
BIN=$1; shift
SCALE=0.2 PPM=0 PHASE= DUR=6 OUT= IFACE=vcan0
while [ $# -gt 0 ]; do
  case "$1" in
    --scale) SCALE=$2; shift 2 ;;
    --ppm) PPM=$2; shift 2 ;;
    --phase) PHASE=$2; shift 2 ;;
    --duration) DUR=$2; shift 2 ;;
    --out) OUT=$2; shift 2 ;;
    --iface) IFACE=$2; shift 2 ;;
    --) shift; break ;;
    -h | --help) usage; exit 0 ;;
    *) echo "rt_run.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
  esac
done
if [ -n "$OUT" ]; then W=$OUT; mkdir -p "$W"; else W=$(mktemp -d /tmp/vp-rtrun.XXXXXX); trap 'rm -rf "$W"' EXIT; fi
json() { sed -n "s/.*\"$2\":\"\{0,1\}\([^,\"}]*\).*/\1/p" "$1"; }
phase_opt=()
[ -z "$PHASE" ] || phase_opt=(--clock-phase "$PHASE")
"$BIN/vp-fw" -i "$IFACE" --timer --time-scale "$SCALE" --clock-ppm "$PPM" "${phase_opt[@]}" \
  --autostart 15,0 --summary "$W/fw.json" "$@" 2>"$W/fw.err" &
fw=$!
for _ in $(seq 1 200); do grep -q "listening on" "$W/fw.err" 2>/dev/null && break; sleep 0.05; done
"$BIN/vp-plant" -i "$IFACE" --realtime --time-scale "$SCALE" --duration "$DUR" \
  --summary "$W/plant.json" -q 2>"$W/plant.err" || { echo "rt_run: vp-plant failed: $(cat "$W/plant.err")" >&2; }
kill -TERM "$fw" 2>/dev/null || true; wait "$fw" 2>/dev/null || true
p=$W/plant.json f=$W/fw.json
[ -s "$p" ] && [ -s "$f" ] || { echo "rt_run: no summaries" >&2; exit 1; }
ticks=$(json "$p" ticks)
per() { awk -v a="$1" -v n="$ticks" 'BEGIN { printf "%.1f", (n > 0 ? a * 1e4 / n : 0) }'; }
printf '{"time_scale":%s,"clock_ppm":%s,"clock_phase":%s,"duration_s":%s,"ticks":%s,' \
  "$SCALE" "$PPM" "$(json "$f" clock_phase)" "$DUR" "$ticks"
printf '"plant_late":%s,"plant_overruns":%s,"plant_overruns_per_1e4":%s,"plant_max_late_us":%s,' \
  "$(json "$p" late_ticks)" "$(json "$p" overruns)" "$(per "$(json "$p" overruns)")" "$(json "$p" max_late_us)"
printf '"fw_late":%s,"fw_overruns":%s,"fw_overruns_per_1e4":%s,"fw_skipped_steps":%s,' \
  "$(json "$f" late_steps)" "$(json "$f" overruns)" "$(per "$(json "$f" overruns)")" "$(json "$f" skipped_steps)"
printf '"torque_ok":%s,"ticks_without_torque":%s,"plant_rx_stale":%s,"wdg_trips":%s,' \
  "$(json "$p" torque_ok)" "$(json "$p" ticks_without_torque)" "$(json "$p" rx_stale)" "$(json "$p" wdg_trips)"
printf '"locked_s":%s,"first_lock_s":%s,"lock_entries":%s,"gamma_rms_deg":%s,"gamma_peak_deg":%s,' \
  "$(json "$p" locked_s)" "$(json "$p" first_lock_s)" "$(json "$p" lock_entries)" \
  "$(json "$p" gamma_err_rms_deg)" "$(json "$p" gamma_err_peak_deg)"
printf '"fw_state":"%s","fw_fault":"%s","drives_final":"%s",' "$(json "$f" state)" "$(json "$f" fault)" "$(json "$p" drives_final)"
printf '"plant_rx_rejected":%s,"plant_rx_bad_crc":%s,"plant_echoes":%s,"plant_dup_frames":%s,' \
  "$(json "$p" rx_rejected)" "$(json "$p" rx_bad_crc)" "$(json "$p" echoes)" "$(json "$p" dup_frames)"
printf '"fw_echoes":%s,"fw_dup_frames":%s,' "$(json "$f" echoes)" "$(json "$f" dup_frames)"
printf '"fw_rx_rejected":%s,"fw_rx_bad_crc":%s,"fw_rx_skipped":%s,"fw_rx_stale":%s,"fw_rx_repeated":%s,"fw_rx_bad_dlc":%s}\n' \
  "$(json "$f" rx_rejected)" "$(json "$f" rx_bad_crc)" "$(json "$f" rx_skipped)" "$(json "$f" rx_stale)" \
  "$(json "$f" rx_repeated)" "$(json "$f" rx_bad_dlc)"
