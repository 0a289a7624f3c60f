#!/usr/bin/env bash
# Non-nominal plants over vcan0 (issue 10), lockstep, the plant's truth from its CSV:
#  1. the nominal plant: gamma RMS / peak over 3 s, 2 s after the lock. Its encoder input
#     interpolates (ENCF, the place within the count): RMS <= 0.001 deg, peak <= 0.004 deg
#     (measured 0.0003 / 0.0012). On whole counts (the plant's enc.interp 0: ENC, a plain
#     counter) no worse than the issue's figures, RMS <= 0.0027 deg, peak <= 0.008 deg
#     (measured with the quiet loop: RMS 0.0020-0.0022, peak 0.0063-0.0074 over 9 runs; in
#     process over 4 STARTs x 8 windows <= 0.0076, fw.variation test_soft_loop)
#  2. the hard cell, k2 = 0.85 k3 with m1 + 20 %: LOCKED within 3 s of the START, then over
#     4 s from the lock instant gamma RMS <= 0.05 deg and peak <= 0.15 deg
# The lock time is the simulated time between the CMD START and the first STATUS that says
# LOCKED, both from the plant's bus log (stamped with simulated time in lockstep).
# usage: test_variation.sh BIN_DIR   (inside tools/vcan-run)
set -euo pipefail
BIN=$1
. "$(dirname "$0")/lib.sh"
W=$(mktemp -d /tmp/vp-var.XXXXXX)
trap 'kill -TERM ${PL_PID:-} ${FW_PID:-} 2>/dev/null || true; rm -rf "$W"' EXIT

# time of the first frame with that id whose first data byte is B0: log, id, B0 (hex)
first_t() {
  awk -v id="$2" -v b0="$3" '{ split($3, f, "#") }
       f[1] == id && substr(f[2], 1, 2) == b0 { gsub(/[()]/, "", $1); print $1 + 0; exit }' "$1"
}
# simulated time of the last complete CSV row (the plant is still writing it)
plant_t() {
  tail -n 3 "$1" 2>/dev/null | awk -F, 'NF == 14 && $14 != "" { t = $1 } END { print t + 0 }'
}
# RMS and peak of gamma_true_deg (CSV column 4) for T0 <= t <= T1
gamma_stats() {
  awk -F, -v t0="$2" -v t1="$3" 'NR > 1 && $1 >= t0 && $1 <= t1 { n++; s += $4 * $4; a = ($4 < 0 ? -$4 : $4); if (a > p) p = a }
       END { if (n < 100) exit 1; printf "%.4f %.4f %d\n", sqrt(s / n), p, n }' "$1"
}

run_case() { # name, hold after lock (s), skip after lock (s), plant options...
  local name=$1 hold=$2 skip=$3; shift 3
  start_fw "$W" -i vcan0 --summary "$W/fw-$name.json"
  start_plant "$W" --csv "$W/$name.csv" -l "$W/$name.log" --summary "$W/plant-$name.json" -q "$@"
  CTL wait idle || fail "$name: controller not idle after boot"
  CTL start 15 0 >/dev/null
  CTL -t 60 wait locked >/dev/null || fail "$name: no lock"
  # on until skip + hold simulated seconds after the lock (lockstep: the plant's pace)
  local until i
  until=$(awk -v t="$(plant_t "$W/$name.csv")" -v h="$hold" -v s="$skip" 'BEGIN { print t + s + h + 0.3 }')
  # up to 10 min of wall time: the load phase runs it beside stress-ng (quiet: about 10 s)
  for i in $(seq 1 3000); do
    awk -v a="$(plant_t "$W/$name.csv")" -v b="$until" 'BEGIN { exit !(a >= b) }' && break
    [ "$i" -lt 3000 ] || fail "$name: the plant did not reach $until s of simulated time in 10 min"
    sleep 0.2
  done
  CTL -t 10 wait locked >/dev/null || fail "$name: lock not held"
  CTL stop >/dev/null
  CTL -t 60 wait idle || fail "$name: stop did not reach idle"
  stop_pid $PL_PID; stop_pid $FW_PID
  [ "$(json "$W/plant-$name.json" lockstep_timeouts)" = 0 ] || fail "$name: lockstep timeouts"
  local ts tl
  ts=$(first_t "$W/$name.log" 202 01) || true
  tl=$(first_t "$W/$name.log" 282 03) || true
  [ -n "$ts" ] && [ -n "$tl" ] || fail "$name: START or LOCKED not in the bus log"
  LOCK_S=$(awk -v a="$ts" -v b="$tl" 'BEGIN { printf "%.3f", b - a }')
  STATS=$(gamma_stats "$W/$name.csv" "$(awk -v a="$tl" -v s="$skip" 'BEGIN { print a + s }')" \
    "$(awk -v a="$tl" -v s="$skip" -v h="$hold" 'BEGIN { print a + s + h }')") ||
    fail "$name: too few CSV rows after the lock"
}

run_case nominal 3 2
read -r rms pk n <<<"$STATS"
ok "nominal plant over vcan: LOCKED $LOCK_S s after START; 2..5 s after: gamma RMS $rms deg, peak $pk deg ($n ticks, plant truth)"
awk -v r="$rms" -v p="$pk" 'BEGIN { exit !(r <= 0.001 && p <= 0.004) }' ||
  fail "nominal: RMS $rms / peak $pk deg (want <= 0.001 / 0.004 with ENCF)"
awk -v t="$LOCK_S" 'BEGIN { exit !(t > 0 && t <= 3.0) }' || fail "nominal: lock after $LOCK_S s (want <= 3)"

run_case plain 3 2 --set enc.interp=0
read -r rms pk n <<<"$STATS"
ok "nominal plant on whole counts (ENC) over vcan: LOCKED $LOCK_S s after START; 2..5 s after: gamma RMS $rms deg, peak $pk deg ($n ticks, plant truth)"
grep -q " 181#" "$W/plain.log" && ! grep -q " 1C1#" "$W/plain.log" || fail "plain: the plant's log has not ENC alone"
awk -v r="$rms" -v p="$pk" 'BEGIN { exit !(r <= 0.0027 && p <= 0.008) }' ||
  fail "plain: RMS $rms / peak $pk deg (want <= 0.0027 / 0.008, issue 10)"
awk -v t="$LOCK_S" 'BEGIN { exit !(t > 0 && t <= 3.0) }' || fail "plain: lock after $LOCK_S s (want <= 3)"

run_case hard 4 0 --set k2=42500 --set m1=60
read -r rms pk n <<<"$STATS"
ok "k2 = 0.85 k3, m1 + 20 % over vcan: LOCKED $LOCK_S s after START; 4 s from the lock: gamma RMS $rms deg, peak $pk deg ($n ticks, plant truth)"
awk -v t="$LOCK_S" 'BEGIN { exit !(t > 0 && t <= 3.0) }' || fail "hard cell: lock after $LOCK_S s (want <= 3)"
awk -v r="$rms" -v p="$pk" 'BEGIN { exit !(r <= 0.05 && p <= 0.15) }' || fail "hard cell: RMS $rms / peak $pk deg (want <= 0.05 / 0.15)"
ok "the hard cell holds over vcan"
