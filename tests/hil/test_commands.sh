#!/usr/bin/env bash
# Commands are confirmed (issue 9): vpctl exits 0 only when the controller acknowledged that it
# acted (ACK 0x1C2); without a plant, without a controller, or refused, it exits 1 and says why.
# usage (inside tools/vcan-run): test_commands.sh BIN_DIR
set -euo pipefail
BIN=$1
. "$(dirname "$0")/lib.sh"
W=$(mktemp -d); trap 'stop_pid "${PL_PID:-}"; stop_pid "${FW_PID:-}"; rm -rf "$W"' EXIT
expect1() { # what, expected message regex, vpctl args...: exit 1 with that message
  local what=$1 re=$2; shift 2
  local msg rc=0
  msg=$(CTL "$@" 2>&1) || rc=$?
  [ $rc -eq 1 ] || fail "$what: exit $rc (want 1): $msg"
  grep -Eq "$re" <<<"$msg" || fail "$what: message '$msg' does not match /$re/"
  [ "$(wc -l <<<"$msg")" -eq 1 ] || fail "$what: not one line: $msg"
  ok "$what: $msg"
}
# 1. nothing on the bus
expect1 "empty bus" "no answer within 0.5 s: no SYNC from the plant and nothing from the controller" -t 0.5 start 15 0
# 2. controller up, no plant: it does not step, the START is not acted on
start_fw "$W" -i vcan0
expect1 "no plant" "no SYNC from the plant .*is the plant running\?" -t 0.5 start 15 0
# 3. the plant comes: START applied, acknowledged, and the controller does spin up
start_plant "$W" --summary "$W/plant.json" -q
out=$(CTL -t 5 start 15 0) || fail "start with plant and controller: $out"
grep -q "start: applied (state SPINUP)" <<<"$out" || fail "start not confirmed: $out"
ok "start confirmed: $out"
CTL -t 60 wait locked 0.5 0 >/dev/null || fail "no lock after a confirmed start"
# 4. refused: out of range, and in FAULT with the way out named
expect1 "freq out of range" "refused: out of range" freq 30
stop_pid "$PL_PID"; PL_PID=
CTL -t 15 wait fault >/dev/null || fail "no fault with the plant gone"
start_plant "$W" --summary "$W/plant2.json" -q
# the new plant's ticks reach the controller (it runs them in FAULT, its encoder estimate anew)
timeout 10 candump -n 20 vcan0,1C1:7FF >/dev/null || fail "no ENCF from the new plant"
expect1 "start in FAULT" "refused in state FAULT \(fault [A-Z_]+\): send 'vpctl reset' first" -t 5 start 15 0
out=$(CTL -t 5 reset) || fail "reset: $out"
grep -q "reset: applied (state IDLE)" <<<"$out" || fail "reset not confirmed: $out"
out=$(CTL -t 5 stop) || fail "stop when idle: $out"
grep -q "stop: no change" <<<"$out" || fail "stop when idle: $out"
# 5. controller gone, plant running: the lockstep plant waits for it 3 s (--lockstep-timeout),
#    then runs on one tick per period
stop_pid "$FW_PID"; FW_PID=
timeout 30 candump -n 5 vcan0,080:7FF >/dev/null || fail "the plant did not tick on without a controller"
expect1 "no controller" "no controller on vcan0 \(SYNC seen" -t 5 start 15 0
ok "commands confirmed"
