#!/usr/bin/env bash
# Lockstep over vcan0 for 10 000 ticks: plant node and firmware as two
# processes, every frame accounted for, then the same run in one process over
# the in-memory bus: the two candump logs must be byte-identical. Then again with
# the plant and then the controller stopped (SIGSTOP) for 2 s each mid-run: in
# lockstep a slow peer is waited for, so the log must still be the same.
# usage: test_lockstep.sh BIN_DIR   (inside tools/vcan-run)
set -euo pipefail
BIN=$1
. "$(dirname "$0")/lib.sh"
TICKS=${TICKS:-10000}
W=$(mktemp -d /tmp/vp-lockstep.XXXXXX)
trap 'rm -rf "$W"' EXIT

start_fw "$W" -i vcan0 --autostart 15,0 --summary "$W/fw.json"
"$BIN/vp-plant" -i vcan0 -n "$TICKS" -l "$W/vcan.log" --summary "$W/plant.json" -q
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
# every frame the plant sent reached the firmware, every firmware frame reached the plant
[ "$(json "$W/fw.json" rx_frames)" = "$(json "$W/plant.json" tx_frames)" ] || fail "plant->fw frames lost"
[ "$(json "$W/plant.json" rx_frames)" = "$(json "$W/fw.json" tx_frames)" ] || fail "fw->plant frames lost"
[ "$(json "$W/fw.json" steps)" = "$TICKS" ] || fail "firmware steps != ticks"
n_sync=$(grep -c " 080#" "$W/vcan.log"); n_enc=$(grep -c " 181#" "$W/vcan.log"); n_tq=$(grep -c " 182#" "$W/vcan.log")
[ "$n_sync" = "$TICKS" ] && [ "$n_enc" = "$TICKS" ] && [ "$n_tq" = "$TICKS" ] || fail "log counts SYNC=$n_sync ENC=$n_enc TORQUE=$n_tq"
ok "vcan lockstep: $TICKS ticks, $(wc -l < "$W/vcan.log") frames logged, none lost or rejected"
cmp "$W/vcan.log" "$W/mem.log" || { diff "$W/vcan.log" "$W/mem.log" | head -20; fail "vcan and membus logs differ"; }
ok "vcan and in-memory bus logs byte-identical ($(sha256sum < "$W/vcan.log" | cut -c1-16))"

# the same run with each process stalled for 2 s (as a loaded machine or a debugger does)
start_fw "$W" -i vcan0 --autostart 15,0 --summary "$W/fw2.json"
"$BIN/vp-plant" -i vcan0 -n "$TICKS" -l "$W/vcan2.log" --summary "$W/plant2.json" -q &
PL=$!
sleep 1
kill -STOP $PL; sleep 2; kill -CONT $PL
sleep 1
kill -STOP $FW_PID; sleep 2; kill -CONT $FW_PID
wait $PL || fail "vp-plant failed in the stalled run"
stop_pid $FW_PID
cat "$W/plant2.json" "$W/fw2.json"
[ "$(json "$W/plant2.json" ticks)" = "$TICKS" ] || fail "stalled run: plant ran $(json "$W/plant2.json" ticks) ticks (was it over before the stalls? raise TICKS)"
[ "$(json "$W/plant2.json" lockstep_timeouts)" = 0 ] || fail "stalled run: lockstep timeouts"
[ "$(json "$W/fw2.json" peer_losses)" = 0 ] || fail "stalled run: the controller took the plant as gone"
cmp "$W/vcan2.log" "$W/mem.log" || { diff "$W/vcan2.log" "$W/mem.log" | head -20; fail "stalled run: log differs from the in-memory run"; }
ok "plant stalled 2 s, controller stalled 2 s: log byte-identical to the in-memory run"
