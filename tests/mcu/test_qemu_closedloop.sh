#!/usr/bin/env bash
# The closed loop through the MCU image: plant (vp-plant on slcan0 inside tools/vcan-run) <->
# slcand <-> UML serial line <-> host pty <-> QEMU's USART1 <-> vp-mcu.elf (STM32F405, the
# core stepping in lockstep on SYNC/ENC). Spin-up, lock at gamma 0, a gamma step to 30, held
# until DURATION simulated seconds; the gamma RMS error from the plant's truth over the last
# 1.5 s, and the image's instructions per control tick (QEMU -icount shift=0) by class. 0.2 % of
# the plant's frames are lost on slcan0 (netem): every loss is recovered by a re-ask (vp-plant
# --reask-ms), none ends in a lockstep timeout.
# usage: test_qemu_closedloop.sh BIN_DIR IMAGE [DURATION_S]
set -euo pipefail
BIN=$1 IMG=$2 DUR=${3:-4.5}
HERE=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$HERE/../.." && pwd)
. "$HERE/lib.sh"
[ -f "$IMG" ] || { echo "SKIP: no image $IMG (cmake --preset arm && cmake --build --preset arm)"; exit 77; }
command -v "$QEMU" >/dev/null || { echo "SKIP: $QEMU not installed (qemu-system-arm)"; exit 77; }
command -v slcand >/dev/null || { echo "SKIP: slcand not installed (can-utils)"; exit 77; }
W=$(mktemp -d /tmp/vp-qcl.XXXXXX)
trap 'qemu_stop; rm -rf "$W"' EXIT
qemu_start "$IMG" "$W/console.txt" pty >"$W/qemu.out" 2>&1
for _ in $(seq 1 100); do grep -q '/dev/pts/' "$W/qemu.out" 2>/dev/null && break; sleep 0.1; done
PTY=$(grep -o '/dev/pts/[0-9]*' "$W/qemu.out" | head -1)
[ -n "$PTY" ] || fail "QEMU gave no pty: $(cat "$W/qemu.out")"
wait_console "$W/console.txt" "controller ready" 20 || fail "the image did not boot: $(cat "$W/console.txt")"
t0=$(date +%s)
"$ROOT/tools/vcan-run" --tc -t 500 -S "$PTY" -- "$HERE/closedloop_inner.sh" "$BIN" "$W" "$DUR" ||
  fail "closed loop through the image failed (console: $(tail -5 "$W/console.txt"))"
echo "closed loop of $DUR simulated s took $(($(date +%s) - t0)) s"
# the image's summary: close the slcan channel from the host side of the pty
# (held open while waiting: QEMU reads a pty only while its other side is open, and notices a
# new opener within its 1 s connect poll)
n=$(grep -c "vp-mcu: summary" "$W/console.txt" || true)
exec 7<>"$PTY"
sleep 1.5
printf 'C\r' >&7
sum=$(wait_console "$W/console.txt" "vp-mcu: summary" 30 "$n") || fail "no summary on the console"
exec 7>&-
grep -v -e summary -e report "$W/console.txt"
budget_table "$sum"
echo "stack high-water: $(grep -oE ' stack=[0-9]+' <<<"$sum" | cut -d= -f2) bytes"
lt=$(sed -n 's/.*"lockstep_timeouts":\([0-9]*\).*/\1/p' "$W/plant.json")
[ "$lt" = 0 ] || fail "lockstep timeouts: $lt"
ra=$(sed -n 's/.*"reasks":\([0-9]*\).*/\1/p' "$W/plant.json")
echo "re-asks (a frame lost on the serial link, the tick's frames sent again): $ra"
[ "${ra:-0}" -ge 1 ] || fail "no re-ask: the 0.2 % netem loss on slcan0 did not reach the plant"
# the truth: gamma from the plant over the last 1.5 s, against the target 30
awk -F, -v d="$DUR" 'NR > 1 && $1 >= d - 1.5 { n++; e = $4 - 30; s += e * e; if (e < 0) e = -e; if (e > m) m = e }
  END { if (n < 100) { print "FAIL: only " n " trace rows in the window"; exit 1 }
        printf "gamma RMS error %.4f deg, max %.4f deg over the last 1.5 s (%d rows, target 30)\n", sqrt(s / n), m, n
        exit !(sqrt(s / n) < 0.5 && m < 1.0) }' "$W/run.csv" || fail "gamma not held at 30 within 0.5 deg RMS"
