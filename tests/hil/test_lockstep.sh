#!/usr/bin/env bash
# Lockstep over vcan0: plant node and firmware as two processes, every frame
# accounted for, then the same run in one process over the in-memory bus: the
# plant's candump logs must be byte-identical, and the firmware's own recording
# must replay through the controller with every answer identical. No idle
# option: in lockstep the firmware never turns wall-clock silence into time.
# usage: test_lockstep.sh BIN_DIR   (inside tools/vcan-run)
# env: TICKS (10000), KEEP=DIR (keep the logs and summaries there),
#      STALL="plant|fw SECONDS AT_SECONDS" (SIGSTOP that process for SECONDS (whole),
#      AT_SECONDS after the plant started: a slow peer must be waited for; both
#      dead-peer timeouts are then set SECONDS + 6 s and + 8 s, so that a stall
#      stretched by a loaded host (the stopped process runs again only when the
#      host schedules it) stays a slow peer, never a dead one)
set -euo pipefail
BIN=$1
. "$(dirname "$0")/lib.sh"
TICKS=${TICKS:-10000}
if [ -n "${KEEP:-}" ]; then
  W=$KEEP; mkdir -p "$W"
else
  W=$(mktemp -d /tmp/vp-lockstep.XXXXXX)
  trap 'rm -rf "$W"' EXIT
fi

PL_OPT=() FW_OPT=()
if [ -n "${STALL:-}" ]; then
  read -r who secs at <<<"$STALL"
  PL_OPT=(--lockstep-timeout $(((secs + 6) * 1000)))
  FW_OPT=(--peer-timeout $(((secs + 8) * 1000)))
fi
# --seed 0: the boot token vp-loop's controller has, so that the logs can be byte-identical
start_fw "$W" -i vcan0 --autostart 15,0 -l "$W/fw.log" --summary "$W/fw.json" --seed 0 "${FW_OPT[@]}"
t0=$(date +%s.%N)
"$BIN/vp-plant" -i vcan0 -n "$TICKS" -l "$W/vcan.log" --summary "$W/plant.json" -q "${PL_OPT[@]}" &
PL_PID=$!
if [ -n "${STALL:-}" ]; then
  pid=$PL_PID; [ "$who" = fw ] && pid=$FW_PID
  sleep "$at"
  kill -0 "$PL_PID" 2>/dev/null || fail "the run ended before the stall (raise TICKS or lower AT)"
  kill -STOP "$pid"; sleep "$secs"; kill -CONT "$pid"
  ok "$who stopped (SIGSTOP) for $secs s, $at s into the run"
fi
wait $PL_PID || fail "vp-plant failed"
t1=$(date +%s.%N)
stop_pid $FW_PID
"$BIN/vp-loop" -n "$TICKS" --autostart 15,0 -l "$W/mem.log" --summary "$W/loop.json"

cat "$W/plant.json" "$W/fw.json" "$W/loop.json"
[ "$(json "$W/plant.json" ticks)" = "$TICKS" ] || fail "plant ran $(json "$W/plant.json" ticks) ticks"
[ "$(json "$W/plant.json" torque_ok)" = "$TICKS" ] || fail "not every tick answered by TORQUE"
[ "$(json "$W/plant.json" lockstep_timeouts)" = 0 ] || fail "lockstep timeouts"
[ "$(json "$W/plant.json" ticks_without_torque)" = 0 ] || fail "ticks without torque"
[ "$(json "$W/plant.json" rx_rejected)" = 0 ] || fail "plant rejected frames"
[ "$(json "$W/plant.json" tx_fail)" = 0 ] || fail "plant send failures"
[ "$(json "$W/plant.json" rx_dropped)" = 0 ] || fail "plant socket dropped frames"
[ "$(json "$W/fw.json" rx_rejected)" = 0 ] || fail "firmware rejected frames"
[ "$(json "$W/fw.json" rx_dropped)" = 0 ] || fail "firmware socket dropped frames"
[ "$(json "$W/fw.json" tx_fail)" = 0 ] || fail "firmware send failures"
[ "$(json "$W/fw.json" peer_losses)" = 0 ] || fail "the firmware took the plant as gone"
[ "$(json "$W/fw.json" idle_steps)" = 0 ] || fail "the firmware stepped on silence"
# every frame the plant sent reached the firmware, every firmware frame reached the plant
[ "$(json "$W/fw.json" rx_frames)" = "$(json "$W/plant.json" tx_frames)" ] || fail "plant->fw frames lost"
[ "$(json "$W/plant.json" rx_frames)" = "$(json "$W/fw.json" tx_frames)" ] || fail "fw->plant frames lost"
[ "$(json "$W/fw.json" steps)" = "$TICKS" ] || fail "firmware steps != ticks"
n_sync=$(grep -c " 080#" "$W/vcan.log"); n_enc=$(grep -c " 1C1#" "$W/vcan.log"); n_tq=$(grep -c " 182#" "$W/vcan.log")
[ "$n_sync" = "$TICKS" ] && [ "$n_enc" = "$TICKS" ] && [ "$n_tq" = "$TICKS" ] || fail "log counts SYNC=$n_sync ENCF=$n_enc TORQUE=$n_tq"
ok "vcan lockstep: $TICKS ticks in $(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.1f", b - a }') s, $(wc -l < "$W/vcan.log") frames logged, none lost or rejected"
cmp "$W/vcan.log" "$W/mem.log" || { diff "$W/vcan.log" "$W/mem.log" | head -20; fail "vcan and membus logs differ"; }
ok "vcan and in-memory bus logs byte-identical ($(sha256sum < "$W/vcan.log" | cut -c1-16))"
out=$("$BIN/vp-replay" --autostart 15,0 "$W/fw.log") || fail "the firmware's recording does not replay identically: $out"
ok "the firmware's recording replays through the controller: $out"
