#!/usr/bin/env bash
# A dead peer in lockstep (dead = silent for the peer timeout: the controller's 5 s, the
# plant's 3 s of wall time by default; a slow one is waited for, see hil.lockstep_stall_*):
#  1. the plant killed while locked: the controller reports the dead plant (a named line on its
#     stderr), goes to FAULT SYNC_TIMEOUT with the drives off, within the peer timeout plus
#     one idle period: 5.2 s (checked <= 10 s from the kill as vpctl sees it: scheduling in
#     User-Mode Linux on a machine loaded far beyond its cores added up to 2-3 s)
#  2. the controller killed while locked: the plant reports the dead controller, its drive
#     watchdog zeroes the torque at once (reported) and it ticks on at one per period; within
#     the peer timeout plus a tick: 3.0 s (checked <= 10 s, as above)
# usage: test_peer_dead.sh BIN_DIR   (inside tools/vcan-run)
set -euo pipefail
BIN=$1
. "$(dirname "$0")/lib.sh"
W=$(mktemp -d /tmp/vp-dead.XXXXXX)
trap 'kill -TERM ${PL_PID:-} ${FW_PID:-} 2>/dev/null || true; rm -rf "$W"' EXIT
LIMIT=${LIMIT:-10}
now() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.2f", b - a }'; }

start_fw "$W" -i vcan0 --autostart 15,0 --summary "$W/fw1.json"
start_plant "$W" --summary "$W/plant1.json" -q
CTL -t 60 wait locked 1.0 0 1 >/dev/null || fail "no lock at the start"
ok "locked"

# 1. the plant killed
t0=$(now)
kill -KILL "$PL_PID"; wait "$PL_PID" 2>/dev/null || true
line=$(CTL -t 20 wait fault) || fail "plant killed: no fault reported"
dt=$(since "$t0")
grep -q "fault=SYNC_TIMEOUT" <<<"$line" || fail "plant killed: wrong fault: $line"
grep -q "drives=off" <<<"$line" || fail "plant killed: drives still on: $line"
grep -q "the plant is lost" "$W/fw.err" || fail "plant killed: no report on the controller's stderr: $(cat "$W/fw.err")"
awk -v d="$dt" -v l="$LIMIT" 'BEGIN { exit !(d <= l) }' || fail "plant killed: fault only after $dt s (limit $LIMIT s)"
ok "plant killed: the controller reported it dead and stopped the drives $dt s after the kill ($line)"
grep "the plant is lost" "$W/fw.err"

# 2. a new plant, lock again, then the controller killed
start_plant "$W" --csv "$W/run.csv" --csv-every 5 --summary "$W/plant2.json"
CTL -t 20 wait fault >/dev/null || fail "the controller forgot its fault"
CTL reset
CTL -t 20 wait idle >/dev/null || fail "not idle after reset"
CTL start 15 0
CTL -t 60 wait locked 1.0 0 1 >/dev/null || fail "no lock with the new plant"
ok "new plant: reset, start, locked"
# only what the plant says from now on counts (plant.err holds both plants' earlier lines)
skip=$(wc -l <"$W/plant.err")
after_kill() { tail -n +"$((skip + 1))" "$W/plant.err"; }
t0=$(now)
kill -KILL "$FW_PID"; wait "$FW_PID" 2>/dev/null || true
for _ in $(seq 1 200); do
  after_kill | grep -q "drive watchdog: no TORQUE" && break
  sleep 0.05
done
dt=$(since "$t0")
after_kill | grep -q "no frame from the firmware for .* it is lost" || fail "controller killed: the plant did not report it: $(cat "$W/plant.err")"
after_kill | grep -q "drive watchdog: no TORQUE" || fail "controller killed: no drive watchdog trip reported: $(cat "$W/plant.err")"
awk -v d="$dt" -v l="$LIMIT" 'BEGIN { exit !(d <= l) }' || fail "controller killed: torque cut only after $dt s (limit $LIMIT s)"
sleep 0.5
stop_pid "$PL_PID"
cat "$W/plant2.json"
[ "$(json "$W/plant2.json" wdg_trips)" -ge 1 ] || fail "plant watchdog did not trip"
# >= 1: a machine loaded far beyond its cores can stall the sandbox past the plant's 3 s at
# its start too; that one is counted as well (and reported on plant.err)
n_to=$(json "$W/plant2.json" lockstep_timeouts)
[ "$n_to" -ge 1 ] || fail "the dead controller was not counted"
[ "$n_to" = 1 ] || echo "note: $n_to lockstep timeouts in all (the earlier ones at load)"
last=$(tail -n 1 "$W/run.csv")
IFS=, read -r _ _ _ _ _ _ tc2 tc3 tm2 tm3 _ _ _ en <<<"$last"
[ "$en" = 0 ] && awk -v a="$tc2" -v b="$tc3" 'BEGIN { exit !(a == 0 && b == 0) }' ||
  fail "torque not zero after the watchdog: $last"
ok "controller killed: the plant reported it dead and its watchdog zeroed the torque $dt s after the kill"
after_kill | grep -E "it is lost|drive watchdog"
