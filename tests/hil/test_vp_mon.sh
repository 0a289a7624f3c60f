#!/usr/bin/env bash
# vp-mon live over vcan0 (inside tools/vcan-run): plant and controller in lockstep, started
# and locked with vpctl; vp-mon watches the bus as a third node.
#   1. --once: controller LOCKED with drives on, both nodes OPERATIONAL, SYNC, ENCF, TORQUE
#      at 1000 Hz of bus time, STATUS at 50, nothing lost by vp-mon, no E2E rejection of
#      SYNC/STATUS
#   2. --json lines across a fault: the plant stalls (SIGSTOP): the lines before show LOCKED
#      and no alarm, the last ones the controller's SYNC_TIMEOUT fault, the plant's heartbeat
#      lost and SYNC silent
# usage: test_vp_mon.sh BIN_DIR   (inside tools/vcan-run)
set -euo pipefail
BIN=$1
. "$(dirname "$0")/lib.sh"
W=$(mktemp -d /tmp/vp-mon-hil.XXXXXX)
trap 'kill -CONT ${PL_PID:-} 2>/dev/null || true; kill -TERM ${PL_PID:-} ${FW_PID:-} ${MON_PID:-} 2>/dev/null || true; rm -rf "$W"' EXIT
MON="$BIN/vp-mon"

# a 1 s liveness limit for the lockstep peer: the 3.5 s stall below must end in a fault
start_fw "$W" -i vcan0 -q --peer-timeout 1000
start_plant "$W" -q
CTL wait idle >/dev/null || fail "controller not idle after boot"
# under heavy load the controller can fault with SYNC_TIMEOUT while the plant comes up (a
# known issue of the lockstep start, not what this test is about): one reset, then start
CTL start 15 0 || { CTL reset && CTL start 15 0; } || fail "START refused twice"
CTL -t 60 wait locked 0.5 0 1 >/dev/null || fail "no lock at 15 Hz"

# 1. one snapshot of 2 s of the live bus
"$MON" -i vcan0 --once --time 2 >"$W/once.txt" 2>"$W/once.err" || fail "vp-mon --once: exit $?"
cat "$W/once.txt" "$W/once.err"
grep -Eq "^2 FW +OPERATIONAL .*state LOCKED +fault NONE +drives on" "$W/once.txt" || fail "FW not LOCKED"
grep -Eq "^1 PLANT +OPERATIONAL" "$W/once.txt" || fail "PLANT not OPERATIONAL"
for f in SYNC ENCF TORQUE; do
  grep -Eq "^$f +0x[0-9A-F]{3} +(99[0-9]|100[0-9])\.[0-9] +1000\.0 " "$W/once.txt" || fail "$f not at 1000 Hz of bus time"
done
grep -Eq "^STATUS +0x282 +(4[89]|5[0-2])\.[0-9] +50\.0 +[0-9]+ +0 +0 +0 +0 .*State=LOCKED" "$W/once.txt" \
  || fail "STATUS line"
grep -Eq "^SYNC +0x080 +[0-9.]+ +[0-9.]+ +[0-9]+ +0 +0 +0 +0 " "$W/once.txt" || fail "SYNC rejected"
grep -q "LOST by vp-mon" "$W/once.txt" && fail "vp-mon lost frames itself"
ok "--once live: LOCKED, OPERATIONAL, rates of bus time as the DBC says"

# 2. JSON lines across a fault
"$MON" -i vcan0 --json --interval 0.5 --time 6 -q >"$W/mon.json" &
MON_PID=$!
sleep 2.5
kill -STOP "$PL_PID"   # the plant stalls: no SYNC, no heartbeat
wait "$MON_PID" || fail "vp-mon --json: exit $?"
MON_PID=""
kill -CONT "$PL_PID"
n=$(wc -l <"$W/mon.json")
[ "$n" -ge 8 ] || fail "vp-mon --json: $n lines in 6 s at 0.5 s"
# before the stall (lines 1-4: 0.5-2 s in) one interval at least LOCKED without alarms: vp-mon's
# alarms are of wall time, and a sandbox starved by the host (ctest -j4 on 2 cores) can leave
# the lockstep bus still for most of a second in any one of them
first=$(sed -n 4p "$W/mon.json")
clean=0
for i in 1 2 3 4; do
  l=$(sed -n "${i}p" "$W/mon.json")
  if grep -q '"state":"LOCKED"' <<<"$l" && grep -q '"alarms":\[\]' <<<"$l"; then clean=1; fi
done
last=$(tail -n 1 "$W/mon.json")
grep -q '"state":"LOCKED"' <<<"$first" || fail "before the stall: not LOCKED: ${first:0:400}"
[ $clean = 1 ] || fail "before the stall: alarms in every interval, the last: $(grep -o '"alarms":\[[^]]*\]' <<<"$first")"
grep -q '"monitor_dropped":0' <<<"$last" || fail "vp-mon lost frames"
for a in 'FW FAULT, fault SYNC_TIMEOUT' 'PLANT heartbeat lost' 'SYNC silent'; do
  grep -q "\"$a" <<<"$last" || fail "after the stall: no alarm '$a': $(grep -o '"alarms":\[[^]]*\]' <<<"$last")"
done
grep -q '"name":"FW","nmt":"OPERATIONAL","hb_age_s":[0-9.]*,"hb_lost":false,"state":"FAULT","fault":"SYNC_TIMEOUT","drives":false' <<<"$last" \
  || fail "FW node after the stall: $(grep -o '"nodes":\[[^]]*\]' <<<"$last")"
ok "--json live across a plant stall: LOCKED without alarms, then SYNC_TIMEOUT, heartbeat lost, SYNC silent"
stop_pid "$PL_PID"; stop_pid "$FW_PID"
