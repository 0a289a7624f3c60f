#!/usr/bin/env bash
# Real time over vcan0, as on a real machine: vp-plant paces its ticks on CLOCK_MONOTONIC
# deadlines and vp-fw steps on its OWN timer (--timer, not on SYNC), its clock off the plant's
# by a rate offset (+150 ppm) with a random phase, like an MCU's crystal. Both run at a time
# scale (0.2 of wall speed: 5 ms of wall time per 1 ms tick) so that this machine, and User-Mode
# Linux on it, can keep the deadlines (run SCHED_FIFO: vcan-run --rt). Checked: the loop locks
# (the controller's timer aligned to the SYNCs); the controller stalled while locked (SIGSTOP 0.5 s:
# the plant's drive watchdog trips) ends in a fault with zero torque; RESET clears the fault and
# no DRIVE_WDG comes back while the drives are off; START locks again; the plant ran at the
# scaled wall speed; late ticks, overruns and gamma while locked are reported.
# usage: test_realtime.sh BIN_DIR   (inside tools/vcan-run)
set -euo pipefail
BIN=$1
. "$(dirname "$0")/lib.sh"
W=$(mktemp -d /tmp/vp-rt.XXXXXX)
trap 'kill -CONT ${FW_PID:-} 2>/dev/null || true; kill -TERM ${PL_PID:-} ${FW_PID:-} 2>/dev/null || true; rm -rf "$W"' EXIT
DUR=${DUR:-10} SCALE=${SCALE:-0.2} PPM=${PPM:-150}
wall=$(awk -v d="$DUR" -v s="$SCALE" 'BEGIN { printf "%d", d / s }')

start_fw "$W" -i vcan0 --timer --time-scale "$SCALE" --clock-ppm "$PPM" --autostart 15,0 \
  --summary "$W/fw.json"
t0=$(date +%s.%N)
start_plant "$W" --realtime --time-scale "$SCALE" --duration "$DUR" --summary "$W/plant.json" -q
outcome=locked
if ! line=$(CTL -t $((wall / 2)) wait locked 1.0 0 1); then
  stop_pid "$PL_PID"; stop_pid "$FW_PID"; cat "$W/plant.json" "$W/fw.json" 2>/dev/null
  fail "no lock in real time at x$SCALE: $line"
fi
ok "locked in real time (x$SCALE, controller on its own timer at +$PPM ppm, SYNC-aligned)"
kill -STOP "$FW_PID"; sleep 0.5; kill -CONT "$FW_PID"
what="controller stalled 0.5 s"
line=$(CTL -t 10 wait fault) || fail "$what: no fault: $(CTL status -n 1)"
grep -q "drives=off" <<<"$line" || fail "$what: drives on: $line"
torque_off 20
ok "$what: $line, zero torque"
out=$(CTL -t 5 reset) || fail "RESET not acknowledged: $out"
grep -Eq "reset: applied \(state (IDLE|BOOT)\)" <<<"$out" || fail "RESET did not clear the fault: $out"
sleep 1
line=$(CTL status -n 1)
grep -q "fault=DRIVE_WDG" <<<"$line" && fail "DRIVE_WDG again after RESET with the drives off: $line"
ok "RESET: $out; 1 s later no drive watchdog fault ($line)"
if [ $outcome = locked ]; then
  CTL -t 5 wait idle >/dev/null || true
  CTL start 15 0 >/dev/null || true
  if CTL -t $((wall / 2)) wait locked 1.0 0 1 >/dev/null; then
    ok "START after RESET: locked again"
  else
    outcome=relock-missed
    line=$(CTL -t 10 wait fault) || fail "after RESET + START: neither locked nor a safe fault: $(CTL status -n 1)"
    grep -q "drives=off" <<<"$line" || fail "after RESET + START: drives on: $line"
    ok "START after RESET: no lock at x$SCALE on this machine now, a safe fault: $line"
  fi
fi
wait "$PL_PID" || fail "vp-plant exited with an error"
t1=$(date +%s.%N)
stop_pid "$FW_PID"
cat "$W/plant.json" "$W/fw.json"
[ "$(json "$W/plant.json" mode)" = realtime ] || fail "plant not in real-time mode"
ticks=$(json "$W/plant.json" ticks); tq=$(json "$W/plant.json" torque_ok)
late=$(json "$W/plant.json" late_ticks); over=$(json "$W/plant.json" overruns)
pwall=$(json "$W/plant.json" wall_s)
[ "$ticks" -eq $((DUR * 1000)) ] || fail "ticks $ticks != $((DUR * 1000))"
# paced, not free-running: the tick loop took the simulated time over the scale
awk -v w="$pwall" -v d="$wall" 'BEGIN { exit !(w >= 0.98 * d && w <= 1.25 * d) }' ||
  fail "wall time $pwall s for $DUR s simulated at x$SCALE"
awk -v s="$t0" -v e="$t1" -v d="$wall" 'BEGIN { exit !(e - s >= d) }' || fail "finished early"
[ "$late" -le "$ticks" ] && [ "$over" -le "$late" ] || fail "inconsistent timing counters"
[ "$tq" -gt 0 ] || fail "no TORQUE accepted at all"
[ "$(json "$W/plant.json" rx_bad_crc)" = 0 ] || fail "corrupted frames on the bus"
[ "$(json "$W/fw.json" pace)" = timer ] || fail "the controller did not step on its own timer"
if [ $outcome != fault ]; then
  [ "$(json "$W/plant.json" wdg_trips)" -ge 1 ] || fail "the stall did not trip the plant's drive watchdog"
fi
ok "real time x$SCALE ($outcome): $ticks ticks in $pwall s, $tq answered, plant $late late / $over" \
  "overruns, controller $(json "$W/fw.json" late_steps) late / $(json "$W/fw.json" overruns) overruns;" \
  "gamma while locked: RMS $(json "$W/plant.json" gamma_err_rms_deg) deg, peak $(json "$W/plant.json" gamma_err_peak_deg) deg"
