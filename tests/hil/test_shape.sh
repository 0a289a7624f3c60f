#!/usr/bin/env bash
# Shape targets over vcan0, lockstep, default plant with real drives (issue 12): the Fig. 2
# targets through vpctl (line, circle, ellipse), switched while running without a stop:
# vertical line -> circle -> horizontal line -> tall ellipse -> wide ellipse. Each settled
# (LOOP F_OrbitOk) and checked on the plant's true x1, y1 (fundamental over the last second of
# the trace: lines minor/major <= 0.02 at the angle within 1 deg, the circle >= 0.98 and
# counter-clockwise, the ellipses within 2 % of ratio and 1 deg of orientation); no fault, no
# rejected frame, no lockstep timeout. With MISMATCH="k2=... m1=..." (plant --set pairs) the
# plant is mismatched instead: the circle and the vertical line settle and are printed beside
# the best of the true model and the nominal gamma's orbit (vp-orbit).
# usage: test_shape.sh BIN_DIR   (inside tools/vcan-run)
set -euo pipefail
BIN=$1
. "$(dirname "$0")/lib.sh"
W=$(mktemp -d /tmp/vp-shape.XXXXXX)
trap 'kill -TERM ${PL_PID:-} ${FW_PID:-} 2>/dev/null || true; rm -rf "$W"' EXIT
sets=()
for kv in ${MISMATCH:-}; do sets+=(--set "$kv"); done
start_fw "$W" -i vcan0 --summary "$W/fw.json"
start_plant "$W" "${sets[@]}" --csv "$W/run.csv" --csv-every 2 --summary "$W/plant.json" -q
CTL wait idle || fail "controller not idle after boot"
CTL start 15 0
CTL -t 60 wait locked 0.5 0 1 || fail "no lock at 15 Hz, gamma 0"
ok "locked at 15 Hz, gamma 0"

# truth: ratio, major-axis angle (deg), sense (ccw/cw/none) of the fundamental of the plant's
# x1, y1 over its last second (lock-in at phi3, Hann window), as vp-orbit and SHAPE define them
truth() {
  tail -n 501 "$W/run.csv" | awk -F, 'NF >= 13 && $1 != "" { n++; p[n] = $3; x[n] = $12; y[n] = $13 }
    END { if (n < 400) exit 1
      for (i = 1; i <= n; i++) { w = 1 - cos(6.283185307 * (i - 0.5) / n); c = w * cos(p[i]); s = w * sin(p[i])
        xr += x[i] * c; xi -= x[i] * s; yr += y[i] * c; yi -= y[i] * s }
      pr = 0.5 * (xr - yi); pi = 0.5 * (xi + yr); mr = 0.5 * (xr + yi); mi = 0.5 * (yr - xi)
      mp = sqrt(pr * pr + pi * pi); mm = sqrt(mr * mr + mi * mi)
      r = (mp > mm ? mp - mm : mm - mp) / (mp + mm)
      a = 0.5 * (atan2(pi, pr) + atan2(mi, mr)) * 57.2957795
      while (a > 90) a -= 180; while (a <= -90) a += 180
      printf "%.5f %.3f %s", r, a, (r < 0.01 ? "none" : (mp > mm ? "ccw" : "cw")) }'
}
adiff() { awk -v a="$1" -v b="$2" 'BEGIN { d = a - b; while (d > 90) d -= 180; while (d <= -90) d += 180; print (d < 0 ? -d : d) }'; }
settle() { # vpctl target args...: time to settled, then hold 1 s for the truth
  local t0 t1
  t0=$(date +%s.%N)
  CTL -t 10 "$@" || fail "vpctl $* refused"
  CTL -t 120 wait orbit || fail "$*: not settled"
  t1=$(date +%s.%N)
  sleep 1.2
  line=$(CTL status -n 8 | tail -n 1)
  grep -q "fault=NONE" <<<"$line" || fail "$*: fault: $line"
  grep -q "state=LOCKED" <<<"$line" || fail "$*: not locked: $line"
  gref=$(sed -n 's/.* gamma_ref=\([-0-9.]*\) deg.*/\1/p' <<<"$line")
  read -r tr ta ts <<<"$(truth)" || fail "no plant trace"
  wall=$(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.2f", b - a }')
}
if [ -z "${MISMATCH:-}" ]; then
  # switched while running, no stop between
  settle line 90
  [ "$(awk -v r="$tr" 'BEGIN { print (r <= 0.02) }')" = 1 ] && [ "$(awk -v d="$(adiff "$ta" 90)" 'BEGIN { print (d <= 1) }')" = 1 ] ||
    fail "vertical line: true ratio $tr angle $ta"
  ok "vertical line: gamma_ref $gref deg, true ratio $tr, angle $ta deg (settled in ${wall} s wall)"
  settle circle ccw
  [ "$(awk -v r="$tr" 'BEGIN { print (r >= 0.98) }')" = 1 ] && [ "$ts" = ccw ] || fail "circle: true ratio $tr sense $ts"
  ok "circle ccw: gamma_ref $gref deg, true ratio $tr, sense $ts (settled in ${wall} s wall)"
  settle line 0
  [ "$(awk -v r="$tr" 'BEGIN { print (r <= 0.02) }')" = 1 ] && [ "$(awk -v d="$(adiff "$ta" 0)" 'BEGIN { print (d <= 1) }')" = 1 ] ||
    fail "horizontal line: true ratio $tr angle $ta"
  ok "horizontal line: gamma_ref $gref deg, true ratio $tr, angle $ta deg (settled in ${wall} s wall)"
  for e in "90 tall" "0 wide"; do
    set -- $e
    settle ellipse 0.26795 "$1" ccw
    awk -v r="$tr" -v d="$(adiff "$ta" "$1")" 'BEGIN { exit !(r / 0.26795 - 1 <= 0.02 && 1 - r / 0.26795 <= 0.02 && d <= 1) }' &&
      [ "$ts" = ccw ] || fail "$2 ellipse: true ratio $tr angle $ta sense $ts"
    ok "$2 ellipse 0.268 at $1 deg ccw: gamma_ref $gref deg, true ratio $tr, angle $ta deg (settled in ${wall} s wall)"
  done
else
  vset=(); for kv in $MISMATCH; do vset+=(--set "$kv"); done
  for tg in "circle ccw|circle:ccw" "line 90|line:90"; do
    IFS='|' read -r vt ot <<<"$tg"
    settle $vt
    best=$("$BIN/vp-orbit" "${vset[@]}" --target "$ot" --no-geometry --step 90)
    bg=$(sed -n 's/^best: gamma \([-0-9.]*\) deg.*axis ratio \([0-9.]*\).*/\1 \2/p' <<<"$best")
    nom=$(awk '$1 == "0.0" || $1 == "-90.0" { print $1, $4 }' <<<"$best" | tr '\n' ' ')
    ok "mismatched ($MISMATCH) $vt: loop gamma $gref deg, true ratio $tr angle $ta | best of the true model: gamma, ratio $bg | nominal gammas (gamma ratio): $nom"
    read -r bgam brat <<<"$bg"
    awk -v g="$gref" -v b="$bgam" -v r="$tr" -v q="$brat" 'BEGIN { d = g - b; if (d > 180) d -= 360; if (d < -180) d += 360
      exit !((d < 0 ? -d : d) <= 0.5 && (r - q < 0.01 && q - r < 0.01)) }' || fail "$vt: not at the best reachable"
  done
fi
CTL stop
CTL -t 60 wait idle || fail "stop did not reach idle"
stop_pid $PL_PID; stop_pid $FW_PID
[ "$(json "$W/plant.json" lockstep_timeouts)" = 0 ] || fail "lockstep timeouts during the run"
[ "$(json "$W/fw.json" rx_rejected)" = 0 ] || fail "firmware rejected frames"
ok "no fault, no rejected frame, no lockstep timeout"
