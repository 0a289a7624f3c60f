#!/usr/bin/env bash
# Fault tests over vcan0: plant killed and restarted, firmware killed and
# restarted, bus silence, a burst of corrupted frames, the controller stalled.
# Each must end in zero torque and a reported fault; a commanded reset + start
# recovers lock.
# usage: test_faults.sh BIN_DIR   (inside tools/vcan-run)
set -euo pipefail
BIN=$1
. "$(dirname "$0")/lib.sh"
W=$(mktemp -d /tmp/vp-flt.XXXXXX)
trap 'kill -CONT ${PL_PID:-} 2>/dev/null || true; kill -TERM ${PL_PID:-} ${FW_PID:-} 2>/dev/null || true; rm -rf "$W"' EXIT
TOL=${TOL:-0.5}

# commands with 10 s for their answer: after a scenario the plant may pace in real time
# (degraded), where a starved sandbox (ctest -j4 on 2 cores) answers late
lock() {
  CTL -t 20 wait idle || fail "controller not idle before start: $1"
  CTL -t 10 start 15 0
  CTL -t 60 wait locked "$TOL" 0 1 || fail "no lock: $1"
}
recover() {
  CTL -t 10 reset
  lock "recovery after $1"
  ok "$1: reset + start recovered lock"
}
expect_fault() { # name regex
  local line
  line=$(CTL -t 20 wait fault) || fail "$1: no fault reported"
  grep -Eq "fault=$2" <<<"$line" || fail "$1: wrong fault: $line"
  grep -q "drives=off" <<<"$line" || fail "$1: drives still on: $line"
  ok "$1: fault reported ($line)"
}

start_fw "$W" -i vcan0
start_plant "$W" --summary "$W/plant1.json" -q
lock "initial"

# 1. plant killed: after its liveness limit (vp-fw --peer-timeout, 5 s) the controller takes
#    the lockstep plant as gone -> fault, zero torque
kill -KILL $PL_PID; wait $PL_PID 2>/dev/null || true
expect_fault "plant killed" "(SYNC_TIMEOUT|SENSOR_TIMEOUT|PLANT_HB)"
start_plant "$W" --summary "$W/plant2.json" -q
torque_off 30
ok "plant restarted: torque stays off until commanded"
recover "plant restart"

# 2. firmware killed: past its liveness limit (vp-plant --lockstep-timeout, 3 s) the plant takes
#    it as gone and runs on, its drive watchdog cuts torque; restarted firmware stays idle
kill -KILL $FW_PID; wait $FW_PID 2>/dev/null || true
sleep 4
start_fw "$W" -i vcan0 --summary "$W/fw2.json"
# under load the plant may find the killed controller gone only after the new one listens: then
# the new one sees the plant's EMCY DRIVE_WDG (the drives cut) and reports it; RESET clears it
line=$(CTL -t 20 status -n 1) || fail "restarted firmware silent"
if grep -q "fault=DRIVE_WDG" <<<"$line"; then
  ok "restarted firmware saw the plant's drive watchdog trip: $line"
  CTL -t 10 reset
fi
CTL -t 10 wait idle || fail "restarted firmware not idle"
torque_off 30
# the restarted controller comes up behind its socket queue (the plant ran on): it must work
# only the newest tick. Working the backlog tick by tick once ended, 16 ticks behind, with its
# stale answers aliasing as fresh (4-bit counter) -> a 16 ms loop delay, a limit cycle, no
# lock (firmware/README.md, "the restart limit cycle"). So: the first START must lock.
lock "after firmware restart"
ok "firmware restart: idle, zero torque, then lock on command"
stop_pid $PL_PID
[ "$(json "$W/plant2.json" wdg_trips)" -ge 1 ] || fail "plant watchdog did not trip"
ok "plant drive watchdog tripped while the firmware was gone"
start_plant "$W" --summary "$W/plant3.json" -q
expect_fault "plant replaced" "(SYNC_TIMEOUT|SENSOR_TIMEOUT|PLANT_HB|E2E_RATE|ENCODER|LOCK_LOST|OVERSPEED|TORQUE_LIMIT)"
recover "plant replaced"

# 3. bus silence: the plant frozen (no frames at all) past the controller's liveness limit
kill -STOP $PL_PID
expect_fault "bus silence" "(SYNC_TIMEOUT|SENSOR_TIMEOUT|PLANT_HB)"
kill -CONT $PL_PID
torque_off 30
recover "bus silence"

# 4. a burst of corrupted frames: 400 ENCF frames with incrementing payloads
#    (CRC wrong) from one process (cangen, can-utils), no gap
#    Each has a 1-in-256 chance to pass the CRC-8 and then 1-in-16 to match the
#    tick's counter: such a frame carries implausible counts, which the firmware
#    reports as ENCODER (drives on) -- also a correct end of this scenario. A burst larger than
#    what the controller holds for one step (64 frames) also crowds out the plant's SYNCs: then
#    SYNC_TIMEOUT comes first, as safe an end. And 0x1C1 is the plant's own id: the plant takes
#    the burst for a second node with its id (DUP_NODE, protocol/README.md "Freshness"), cuts its
#    drives and says so (EMCY), which the controller reports as DRIVE_WDG: the safest end.
cangen vcan0 -I 1C1 -L 8 -D i -g 0 -n 400
expect_fault "corrupted burst" "(E2E_RATE|ENCODER|SYNC_TIMEOUT|DRIVE_WDG)"
torque_off 30
recover "corrupted burst"

# 5. the controller stalled (SIGSTOP) while locked, briefly: in lockstep the plant waits for it
#    (a slow peer is not a dead one): no fault, still locked, no lockstep timeout
kill -STOP $FW_PID
sleep 0.5
kill -CONT $FW_PID
sleep 0.5
line=$(CTL -t 5 status -n 1) || fail "no STATUS after a 0.5 s stall"
grep -q "state=LOCKED fault=NONE" <<<"$line" || fail "controller stalled 0.5 s: not locked any more: $line"
ok "controller stalled 0.5 s in lockstep: waited for, still locked ($line)"

# 6. the controller stalled longer than the plant's liveness limit (--lockstep-timeout, 3 s):
#    the plant takes it as gone, runs on (degraded) and the drive watchdog cuts torque; the
#    controller wakes up behind a queue of stale ticks. It must work only the newest (never
#    answer late: stale answers can alias as fresh with a 4-bit counter), see the fault and
#    hold zero torque, then recover.
kill -STOP $FW_PID
sleep 4
kill -CONT $FW_PID
expect_fault "controller stalled 4 s" "(LOCK_LOST|TORQUE_LIMIT|PLANT_HB|SYNC_TIMEOUT|SENSOR_TIMEOUT|DRIVE_WDG|E2E_RATE|ENCODER)"
torque_off 30
recover "controller stall"

stop_pid $PL_PID; stop_pid $FW_PID
cat "$W/fw2.json"
st=$(json "$W/fw2.json" stale_ticks)
[ "${st:-0}" -ge 1 ] || fail "no stale tick dropped after the 6 s stall (stale_ticks=${st:-?})"
ok "the controller dropped $st stale ticks instead of answering them late"
ok "all fault scenarios end in zero torque + fault, and recover on command"
