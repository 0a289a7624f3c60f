#!/usr/bin/env bash
# Lockstep ticks per second over vcan and over the in-memory bus, each beside
# the bare ceiling of its transport measured in the same run (one raw frame
# ping-ponged between two processes over vcan0; the same in one process over
# the in-memory bus). Run inside vcan:
#   tools/vcan-run -- tests/bench/bench_bus.sh build/release   [TICKS]
set -euo pipefail
case "${1:-}" in
  -h|--help)
    cat <<'EOF'
Usage: tests/bench/bench_bus.sh [BUILD_DIR [TICKS]]     (inside tools/vcan-run)

Lockstep ticks per second of vp-plant + vp-fw over vcan0 and of vp-loop over
the in-memory bus, each beside the ceiling of its transport measured in the
same run (bench_pingpong). BUILD_DIR defaults to build/release, TICKS to 10000.
  tools/vcan-run -- tests/bench/bench_bus.sh build/release
Exit status: 0 ok, 1 a program failed, 2 bad argument.
EOF
    exit 0 ;;
  -*) echo "bench_bus.sh: unknown option '$1' (see --help)" >&2; exit 2 ;;
esac
B=${1:-build/release}; TICKS=${2:-10000}
[ -x "$B/bin/vp-fw" ] || { echo "bench_bus.sh: no vp-fw in '$B/bin' (a build directory?)" >&2; exit 2; }
[[ $TICKS =~ ^[1-9][0-9]*$ ]] || { echo "bench_bus.sh: TICKS '$TICKS' is not a count" >&2; exit 2; }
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
