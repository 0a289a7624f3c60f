#!/usr/bin/env bash
# vp-plot fig2 and steps against real gnuplot (the data that reaches it kept by a GNUPLOT
# wrapper, as in test_vp_plot.sh):
#  - fig2 on one vp-sim run through the paper's seven Fig. 2 settings (events every 4 s):
#    the three lines land in panel (a), the ellipses and the circle in (b); each curve is
#    ONE closed revolution of 361 points whose extent matches the window's samples; the
#    legend carries each window's gamma; PNG 1500x820 and SVG written
#  - steps on the same run with -m: four panels, a dashed line per step, the error against
#    the value at the end of each step (zero there), the torques per revolution
#  - steps --bus: the controller's gamma reference and error from the LOOP frames of a
#    vp-loop log and the steps from CMD frames, both decoded by vp-mon
#  - bad input: exit 2 with one message
# usage: test_vp_plot_figs.sh BIN_DIR SOURCE_DIR PROTO_VECTORS
set -euo pipefail
BIN=$1 SRC=$2 VEC=$3
PLOT=$SRC/tools/vp-plot
. "$SRC/tests/lib.sh"
W=$(mktemp -d "${TMPDIR:-/tmp}/vp-figs.XXXXXX"); trap 'rm -rf "$W"' EXIT
command -v gnuplot >/dev/null || fail "gnuplot not installed (gnuplot-nox)"
cat >"$W/gp" <<'WR'
#!/usr/bin/env bash
set -e
mkdir -p "$KEEP"; cp "$1" "$KEEP/plot.gp"
for f in $(grep -o "'[^']*\.dat'" "$1" | tr -d "'" | sort -u); do cp "$f" "$KEEP/"; done
exec gnuplot "$1"
WR
chmod +x "$W/gp"
export GNUPLOT=$W/gp VP_MON=$BIN/vp-mon

"$BIN/vp-sim" -q --preset vertical --set init=steady --duration 28 --csv-every 2 --csv "$W/sim.csv" \
  --event "4 gamma_deg 90" --event "8 gamma_deg -90" --event "8 r2 0.01" --event "8 r3 0.03" \
  --event "12 r2 0.02" --event "12 r3 0.02" --event "12 gamma_deg -60" --event "16 gamma_deg 60" \
  --event "20 gamma_deg -60" --event "20 theta2_deg -110" --event "20 theta3_deg -20" \
  --event "24 theta2_deg -135" --event "24 theta3_deg -45" --event "24 gamma_deg 0"
wins=(-w 3:4:vertical -w 7:8:horizontal -w 11:12:inclined-line -w 15:16:tall -w 19:20:wide
      -w 23:24:inclined-ellipse -w 27:28:circle)

# ---- fig2 ---------------------------------------------------------------------------
KEEP=$W/k1 "$PLOT" fig2 "${wins[@]}" -o "$W/fig2.png" "$W/sim.csv"
file "$W/fig2.png" | grep -q 'PNG image data, 1500 x 820' || fail "fig2 PNG: $(file "$W/fig2.png")"
panel() { grep '^plot ' "$W/k1/plot.gp" | sed -n "${1}p" | grep -o 'w[0-9]\.dat' | tr '\n' ' '; }
[ "$(panel 1)" = "w1.dat w2.dat w3.dat " ] || fail "panel (a) holds $(panel 1), want the three lines w1-w3"
[ "$(panel 2)" = "w4.dat w5.dat w6.dat w7.dat " ] || fail "panel (b) holds $(panel 2), want w4-w7"
for i in 1 2 3 4 5 6 7; do
  f=$W/k1/w$i.dat
  [ "$(wc -l <"$f")" = 361 ] || fail "w$i: $(wc -l <"$f") points, want one revolution of 361"
  [ "$(head -1 "$f")" = "$(tail -1 "$f")" ] || fail "w$i: the revolution is not closed"
done
# the fitted extent against the window's own samples (mm): within 2 %
extent() { # window T0 T1 -> max|x1| max|y1| of the CSV rows in it, mm
  awk -F, -v a="$1" -v b="$2" 'NR > 1 && $1 >= a && $1 <= b { x = $2 < 0 ? -$2 : $2; y = $3 < 0 ? -$3 : $3
    if (x > mx) mx = x; if (y > my) my = y } END { printf "%.4f %.4f\n", mx * 1000, my * 1000 }' "$W/sim.csv"
}
fitted() { awk '{ x = $1 < 0 ? -$1 : $1; y = $2 < 0 ? -$2 : $2; if (x > mx) mx = x; if (y > my) my = y } END { printf "%.4f %.4f\n", mx, my }' "$1"; }
i=0
for w in 3:4 7:8 11:12 15:16 19:20 23:24 27:28; do
  i=$((i + 1))
  read -r cx cy < <(extent "${w%:*}" "${w#*:}"); read -r fx fy < <(fitted "$W/k1/w$i.dat")
  awk -v a="$cx" -v b="$cy" -v c="$fx" -v d="$fy" 'BEGIN { m = a > b ? a : b
      exit !((a - c) ^ 2 < (0.02 * m) ^ 2 && (b - d) ^ 2 < (0.02 * m) ^ 2 && m > 5) }' \
    || fail "w$i ($w s): fitted extent $fx x $fy mm, samples $cx x $cy mm"
done
read -r fx fy < <(fitted "$W/k1/w7.dat")
awk -v a="$fx" -v b="$fy" 'BEGIN { exit !((a - b) ^ 2 < (0.03 * a) ^ 2) }' || fail "the circle is $fx x $fy mm"
for lab in "γ = −90.0°, vertical" "γ = +90.0°, horizontal" "γ = −60.0°, tall" "γ = 0.0°, circle"; do
  grep -q "title '$lab'" "$W/k1/plot.gp" || fail "legend '$lab' missing: $(grep -o "title '[^']*'" "$W/k1/plot.gp" | tr '\n' ' ')"
done
KEEP=$W/k2 "$PLOT" fig2 "${wins[@]}" -o "$W/fig2.svg" "$W/sim.csv"
head -c 400 "$W/fig2.svg" | grep -q '<svg' || fail "fig2 SVG not written"
echo "ok: fig2: lines in (a), ellipses and circle in (b), one closed revolution each, extents as sampled, gamma in the legend"

# ---- steps with markers ----------------------------------------------------------------
KEEP=$W/k3 "$PLOT" steps -m 4:"γ 90" -m 8:inclined -m 12:"γ −60" -m 16 -m 20 -m 24:"γ 0" -o "$W/steps.png" "$W/sim.csv"
file "$W/steps.png" | grep -q 'PNG image data, 1400 x 1300' || fail "steps PNG: $(file "$W/steps.png")"
[ "$(grep -c '^plot ' "$W/k3/plot.gp")" = 4 ] || fail "steps: not four panels"
[ "$(grep -c '^set arrow from' "$W/k3/plot.gp")" = 6 ] || fail "steps: not one marker per step"
grep -q "set label 1 'γ 90' at 4," "$W/k3/plot.gp" || fail "steps: marker label missing"
# the error is zero at the end of each step and not zero everywhere (the transients)
awk 'BEGIN { n = split("4 8 12 16 20 24 28", e, " ") }
     { for (k = 1; k <= n; k++) if ($1 < e[k]) { if (last[k] == "" || $1 > lt[k]) { last[k] = $7; lt[k] = $1 }; break }
       if ($7 > 1 || $7 < -1) moved = 1 }
     END { for (k = 1; k <= n; k++) if (last[k] != 0) exit 1; exit !moved }' "$W/k3/steps.dat" \
  || fail "steps: error not zero at the end of each step, or never away from zero"
rev=$(wc -l <"$W/k3/torque.dat")
[ "$rev" -ge 400 ] && [ "$rev" -le 430 ] || fail "steps: $rev torque rows for 28 s at 15 Hz (one per revolution)"
echo "ok: steps with -m: four panels, a marker per step, error zero at each step's end, torques per revolution"

# ---- steps --bus: the controller's view from a log ---------------------------------------
"$BIN/vp-loop" -q -n 3000 --autostart 15,0 -l "$W/loop.log"
"$VEC" dbc | grep '"name": "CMD"' | sed -n 's/.*"line": "([0-9.]*) \([^"]*\)".*/\1/p' | sed -n 2,4p |
  awk '{ printf "(%017.6f) %s\n", 0.5 + (NR - 1), $0 }' >"$W/cmd.log"
[ "$(wc -l <"$W/cmd.log")" = 3 ] || fail "no CMD vectors from $VEC"
sort -t')' -k1,1 "$W/loop.log" "$W/cmd.log" >"$W/bus.log"
"$BIN/vp-sim" -q --preset circle --duration 3 --csv "$W/c3.csv"
KEEP=$W/k4 "$PLOT" steps --bus "$W/bus.log" -o "$W/bus.svg" "$W/c3.csv"
[ "$(wc -l <"$W/k4/loop.dat")" = "$(grep -c ' 482#' "$W/loop.log")" ] || fail "--bus: not one row per LOOP frame"
for lab in "START 10 Hz, orbit ζ -90°" "γ 180°" "RESET"; do
  grep -q "'$lab' at" "$W/k4/plot.gp" || fail "--bus: step '$lab' not marked: $(grep '^set label' "$W/k4/plot.gp")"
done
grep -q "γ reference (controller, LOOP)" "$W/k4/plot.gp" || fail "--bus: no reference curve"
echo "ok: steps --bus: LOOP reference and error, steps from the CMD frames (vp-mon)"

# ---- bad input ----------------------------------------------------------------------------
printf 't_s,x1_m,y1_m\n0,0,0\n1,0,0\n' >"$W/nophi.csv"
expect_exit 2 "fig2 needs the crank angle" "$PLOT" fig2 "$W/nophi.csv"
expect_exit 2 "too few to fit" "$PLOT" fig2 -w 1:1.001 -o "$W/x.png" "$W/sim.csv"
expect_exit 2 "steps: -w is for" "$PLOT" steps -w 1:2 "$W/sim.csv"
expect_exit 2 "-m and --bus are for the steps command" "$PLOT" fig2 --bus "$W/bus.log" "$W/sim.csv"
expect_exit 2 "--harmonics '9': want 1..8" "$PLOT" fig2 --harmonics 9 "$W/sim.csv"
expect_exit 2 "no LOOP frames" "$PLOT" steps --bus "$W/cmd.log" -o "$W/x.png" "$W/c3.csv"
ls -a "$W" | grep -q '^\.x\.png' && fail "a half-written output left behind"
echo "ok: bad input exits 2 with a message"
