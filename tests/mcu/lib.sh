# Helpers of the QEMU tests of the MCU image (sourced): QEMU's netduinoplus2 (STM32F405) with
# the image's slcan USART1 on a UNIX socket or a pty and its console USART2 in a file;
# -icount shift=0: virtual time counts instructions, so the image's TIM2 counts instructions.
QEMU=${QEMU:-qemu-system-arm}
QEMU_PID=

fail() { echo "FAIL: $*" >&2; exit 1; }

# qemu_start IMAGE CONSOLE_FILE SERIAL_SPEC: -serial SERIAL_SPEC for USART1
qemu_start() {
  local img=$1 con=$2 ser=$3
  shift 3
  "$QEMU" -M netduinoplus2 -nographic -icount shift=0 -monitor none -kernel "$img" \
    "$@" -serial "$ser" -serial "file:$con" </dev/null &
  QEMU_PID=$!
}

qemu_stop() {
  if [ -n "$QEMU_PID" ]; then
    kill "$QEMU_PID" 2>/dev/null || true
    wait "$QEMU_PID" 2>/dev/null || true
    QEMU_PID=
  fi
}

# wait_console FILE PATTERN SECONDS [AFTER]: the newest console line matching PATTERN once
# more than AFTER (default 0) lines match, printed
wait_console() {
  local f=$1 pat=$2 t=$3 after=${4:-0} i c
  for ((i = 0; i < t * 10; i++)); do
    c=$(grep -c -- "$pat" "$f" 2>/dev/null || true)
    if [ "${c:-0}" -gt "$after" ]; then
      grep -- "$pat" "$f" | tail -1
      return 0
    fi
    sleep 0.1
  done
  return 1
}

# budget_table SUMMARY_LINE: the instructions per control tick by class, and the check
# against BUDGET_LIMIT (printed, not enforced: the issue's goal)
budget_table() {
  local line=$1
  printf '%-8s %10s %10s %8s %10s\n' class worst mean ticks worst_at
  local c v
  for c in spinup step locked other; do
    v=$(grep -oE " $c=[0-9]+/[0-9]+/[0-9]+@[0-9]+" <<<"$line" | cut -d= -f2)
    [ -n "$v" ] || fail "no $c budget in: $line"
    IFS='/@' read -r mx mean n at <<<"$v"
    printf '%-8s %10s %10s %8s %10s\n' "$c" "$mx" "$mean" "$n" "$at"
  done
  echo "ticks over 5000 instructions: $(grep -oE 'over5000=[0-9]+' <<<"$line" | cut -d= -f2)"
}
