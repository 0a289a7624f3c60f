#!/usr/bin/env bash
# The MCU image (vp-mcu.elf) under QEMU fed a recorded run (tests/data, vcan recording:
# START, gamma 20, SDO write, orbit zeta 30, STOP) over its slcan link, answer by answer against
# the host build of the same controller (vp-mcu-replay). Prints the instructions per control
# tick of the image by class (QEMU -icount shift=0), the stack high-water mark, and checks
# that nothing overflowed. TORQUE answers may differ by 1 LSB (0.01 N m): newlib's and glibc's
# sinf/cosf/atan2f/expf round differently for some arguments (every other answer is identical).
# usage: test_qemu_replay.sh BIN_DIR IMAGE DATA_DIR
set -euo pipefail
BIN=$1 IMG=$2 DATA=$3
. "$(dirname "$0")/lib.sh"
[ -f "$IMG" ] || { echo "SKIP: no image $IMG (cmake --preset arm && cmake --build --preset arm)"; exit 77; }
command -v "$QEMU" >/dev/null || { echo "SKIP: $QEMU not installed (qemu-system-arm)"; exit 77; }
W=$(mktemp -d)
trap 'qemu_stop; rm -rf "$W"' EXIT
xz -dc "$DATA/vcan_start_step_orbit.log.xz" >"$W/run.log"
qemu_start "$IMG" "$W/console.txt" chardev:slc -chardev "socket,id=slc,path=$W/slc.sock,server=on,wait=off"
wait_console "$W/console.txt" "controller ready" 20 || fail "the image did not boot: $(cat "$W/console.txt")"
t0=$(date +%s)
out=$("$BIN/vp-mcu-replay" --link "$W/slc.sock" --torque-lsb 1 -o "$W/mcu.log" "$W/run.log") ||
  fail "image and host build differ: $out"
echo "$out"
echo "replay took $(($(date +%s) - t0)) s"
sum=$(wait_console "$W/console.txt" "vp-mcu: summary" 20 1) || fail "no summary on the console: $(tail -3 "$W/console.txt")"
grep -v summary "$W/console.txt"
budget_table "$sum"
for k in rx_overflow tx_fail tx_dropped stale_ticks; do
  v=$(grep -oE " $k=[0-9]+" <<<"$sum" | cut -d= -f2)
  [ "$v" = 0 ] || fail "$k=$v in: $sum"
done
hw=$(grep -oE ' stack=[0-9]+' <<<"$sum" | cut -d= -f2)
sz=$(grep -oE ' stack_size=[0-9]+' <<<"$sum" | cut -d= -f2)
echo "stack high-water: $hw of $sz bytes"
[ "$hw" -lt "$sz" ] || fail "stack high-water $hw reached the stack size $sz"
