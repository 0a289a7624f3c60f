# helpers for the HIL scripts (sourced). They run inside tools/vcan-run.
fail() { echo "FAIL: $*" >&2; exit 1; }
ok() { echo "ok: $*"; }
# json FILE KEY -> value (flat one-line JSON objects as our programs write them;
# plain sed: a Python start costs seconds under User-Mode Linux)
json() { sed -n "s/.*\"$2\":\"\{0,1\}\([^,\"}]*\).*/\1/p" "$1"; }
# start_fw LOGDIR ARGS... : start vp-fw in the background, wait until it listens
start_fw() {
  local dir=$1; shift
  "$BIN/vp-fw" "$@" 2>"$dir/fw.err" &
  FW_PID=$!
  for _ in $(seq 1 200); do
    grep -q "listening on" "$dir/fw.err" 2>/dev/null && return 0
    kill -0 $FW_PID 2>/dev/null || { cat "$dir/fw.err" >&2; fail "vp-fw exited at start"; }
    sleep 0.05
  done
  fail "vp-fw did not come up"
}
stop_pid() { kill -TERM "$1" 2>/dev/null || true; wait "$1" 2>/dev/null || true; }
# start_plant DIR ARGS...: vp-plant in the background (lockstep by default)
start_plant() {
  local dir=$1; shift
  "$BIN/vp-plant" -i vcan0 "$@" 2>>"$dir/plant.err" &
  PL_PID=$!
}
CTL() { "$BIN/vpctl" -i vcan0 "$@"; }
# torque_off N: the next N TORQUE frames on the bus all command zero with drives disabled
torque_off() {
  local n=${1:-20} lines
  lines=$(timeout 10 candump -n "$n" vcan0,182:7FF 2>&1) || { cat "$W"/*.err >&2; ps -ef > /tmp/vp-flt-ps.txt 2>&1; sleep 1; fail "no TORQUE frames on the bus: $lines"; }
  while read -r _ _ _ b0 b1 b2 b3 b4 _; do
    [ "$b0$b1$b2$b3" = "00000000" ] || fail "non-zero torque after fault: $b0 $b1 $b2 $b3"
    [ $(( 0x$b4 & 0x30 )) -eq 0 ] || fail "drives still enabled after fault (flags 0x$b4)"
  done <<<"$lines"
}
