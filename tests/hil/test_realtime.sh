#!/usr/bin/env bash
# Real-time mode over vcan0: vp-plant paces its ticks on CLOCK_MONOTONIC deadlines
# (no lockstep), vp-fw steps on the SYNCs as it would behind a real machine's CAN
# I/O. Checked: the plant runs at wall-clock speed for the whole duration, its
# timing counters are reported and consistent, and the loop either closes (lock
# at gamma 0) or, where the host cannot keep a 1 kHz loop, ends safe: the
# firmware in FAULT with zero torque on the bus. Inside User-Mode Linux (CI) the
# timers are coarse (measured: sleeps 0.3 ms late on average, 6 % over 1 ms,
# stalls of 100+ ms), so the second outcome is the usual one there; on a real
# host the first. Either way nothing is left driving without control.
# usage: test_realtime.sh BIN_DIR   (inside tools/vcan-run)
set -euo pipefail
BIN=$1
. "$(dirname "$0")/lib.sh"
W=$(mktemp -d /tmp/vp-rt.XXXXXX)
trap 'kill -TERM ${PL_PID:-} ${FW_PID:-} 2>/dev/null || true; rm -rf "$W"' EXIT
DUR=${DUR:-8}

start_fw "$W" -i vcan0 --autostart 15,0 --summary "$W/fw.json"
t0=$(date +%s.%N)
start_plant "$W" --realtime --duration "$DUR" --summary "$W/plant.json" -q
outcome=locked
CTL -t $((DUR - 2)) wait locked 1.0 0 1 >/dev/null 2>&1 || outcome=fault
if [ "$outcome" = fault ]; then
  # not locked: the firmware must have given up safely, with zero torque on the bus
  CTL -t 10 wait fault >/dev/null || fail "neither locked nor in FAULT: $(CTL status -n 1)"
  torque_off 20
fi
wait $PL_PID || fail "vp-plant exited with an error"
t1=$(date +%s.%N)
stop_pid $FW_PID
cat "$W/plant.json" "$W/fw.json"
[ "$(json "$W/plant.json" mode)" = realtime ] || fail "plant not in real-time mode"
ticks=$(json "$W/plant.json" ticks); tq=$(json "$W/plant.json" torque_ok)
late=$(json "$W/plant.json" late_ticks); over=$(json "$W/plant.json" overruns)
wall=$(json "$W/plant.json" wall_s)
[ "$ticks" -eq $((DUR * 1000)) ] || fail "ticks $ticks != $((DUR * 1000))"
# paced, not free-running: the tick loop took about the simulated time
awk -v w="$wall" -v d="$DUR" 'BEGIN { exit !(w >= 0.98 * d && w <= 1.25 * d) }' ||
  fail "wall time $wall s for $DUR s simulated"
awk -v s="$t0" -v e="$t1" -v d="$DUR" 'BEGIN { exit !(e - s >= d) }' || fail "finished early"
[ "$late" -le "$ticks" ] && [ "$over" -le "$late" ] || fail "inconsistent timing counters"
[ "$tq" -gt 0 ] || fail "no TORQUE accepted at all"
[ "$(json "$W/plant.json" rx_bad_crc)" = 0 ] || fail "corrupted frames on the bus"
ok "real-time: $ticks ticks in $wall s, $tq TORQUE accepted, $late late, $over overruns; outcome: $outcome"
