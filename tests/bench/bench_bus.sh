#!/usr/bin/env bash
# Lockstep ticks per second over vcan and over the in-memory bus, each beside
# the bare ceiling of its transport measured in the same run (one raw frame
# ping-ponged between two processes over vcan0; the same in one process over
# the in-memory bus). Run inside vcan:
#   tools/vcan-run -- tests/bench/bench_bus.sh build/release   [TICKS]
set -euo pipefail
B=${1:-build/release}; TICKS=${2:-10000}
W=$(mktemp -d /tmp/vp-bench.XXXXXX); trap 'rm -rf "$W"' EXIT
pp=$("$B/tests/bench/bench_pingpong" 5000)
echo "$pp"
pp_vcan=$(sed -n 's/^pingpong vcan0: .* = \([0-9.]*\) rt\/s.*/\1/p' <<<"$pp")
pp_mem=$(sed -n 's/^pingpong membus: .* = \([0-9.]*\) rt\/s.*/\1/p' <<<"$pp")
"$B/bin/vp-fw" -i vcan0 --autostart 15,0 -q 2>"$W/fw.err" &
FW=$!
for _ in $(seq 1 100); do grep -q listening "$W/fw.err" && break; sleep 0.05; done
"$B/bin/vp-plant" -i vcan0 -n "$TICKS" -q --summary "$W/p.json"
kill $FW; wait $FW 2>/dev/null || true
"$B/bin/vp-loop" -n "$TICKS" --autostart 15,0 --summary "$W/l.json" >/dev/null
get() { sed -n "s/.*\"$2\":\([0-9.]*\).*/\1/p" "$1"; }
t=$(get "$W/p.json" ticks); w=$(get "$W/p.json" wall_s); lm=$(get "$W/l.json" ticks_per_s)
awk -v t="$t" -v w="$w" -v pv="$pp_vcan" -v lm="$lm" -v pm="$pp_mem" 'BEGIN {
  lv = t / w
  printf "lockstep vcan0 : %8.0f ticks/s  (ping-pong ceiling %8.0f rt/s, ceiling/lockstep = %.2f)\n", lv, pv, pv / lv
  printf "lockstep membus: %8.0f ticks/s  (ping-pong ceiling %8.0f rt/s, ceiling/lockstep = %.0f;\n", lm, pm, pm / lm
  printf "                 the in-memory transport costs ~nothing: a membus tick is the plant model + controller)\n"
  printf "simulated time over vcan0: %.2fx real time\n", lv / 1000 }'
