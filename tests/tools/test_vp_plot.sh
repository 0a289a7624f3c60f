#!/usr/bin/env bash
# tools/vp-plot against real gnuplot: what reaches gnuplot is checked through a
# GNUPLOT wrapper that keeps the script and data files and then runs gnuplot.
#  - vp-sim CSV (t[s], x1[m]): orbit data in mm, the window's rows exactly, one
#    half span for both axes (equal scales), PNG and SVG written and valid
#  - vp-plant-style CSV (t_s, x1_m): detected by header, time plot of a column
#  - bad input: exit 2 and a message; gnuplot failing: exit 1, nothing left
#    behind and an existing output untouched
# usage: test_vp_plot.sh VP_SIM SOURCE_DIR
set -euo pipefail
SIM=$1; SRC=$2; PLOT=$SRC/tools/vp-plot
W=$(mktemp -d); trap 'rm -rf "$W"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
command -v gnuplot >/dev/null || fail "gnuplot not installed (gnuplot-nox)"

# the wrapper: copy the script and every data file it names, then run gnuplot
cat >"$W/gp" <<'WR'
#!/usr/bin/env bash
set -e
mkdir -p "$KEEP"; cp "$1" "$KEEP/plot.gp"
for f in $(grep -o "'[^']*\.dat'" "$1" | tr -d "'"); do cp "$f" "$KEEP/"; done
exec gnuplot "$1"
WR
chmod +x "$W/gp"
export GNUPLOT=$W/gp

"$SIM" --preset circle --duration 2 --csv "$W/sim.csv" >/dev/null
# 1. orbit, default window (the last 1 s), ASCII to stdout
KEEP=$W/k1 "$PLOT" orbit "$W/sim.csv" >"$W/dumb.txt"
grep -q 'x1 \[mm\]' "$W/dumb.txt" || fail "ASCII plot has no x1 [mm] label"
[ "$(wc -l <"$W/dumb.txt")" -ge 20 ] || fail "ASCII plot too short"
[ -f "$W/k1/w1.dat" ] || fail "no window data reached gnuplot"
# rows in the window: counted independently from the CSV
want=$(awk -F, 'NR > 1 { t[NR] = $1; n = NR } END { e = t[n]; c = 0; for (i = 2; i <= n; i++) if (t[i] >= e - 1 && t[i] <= e) c++; print c }' "$W/sim.csv")
got=$(wc -l <"$W/k1/w1.dat")
[ "$got" -eq "$want" ] || fail "window rows: $got plotted, $want in the CSV's last second"
# values in mm: the circle preset is about 8 mm in both axes; compare with the CSV in m
read -r pmax cmax < <(paste -d' ' <(awk '{ a = $2 < 0 ? -$2 : $2; if (a > m) m = a } END { printf "%.6f", m }' "$W/k1/w1.dat") \
  <(awk -F, 'NR > 1 { t[NR] = $1; y[NR] = $3; n = NR } END { e = t[n]; for (i = 2; i <= n; i++) if (t[i] >= e - 1) { a = y[i] < 0 ? -y[i] : y[i]; if (a > m) m = a }; printf "%.6f", m * 1000 }' "$W/sim.csv"))
awk -v p="$pmax" -v c="$cmax" 'BEGIN { exit !(c > 5 && c < 12 && (p - c) ^ 2 < 1e-8) }' || fail "max |y1|: plot $pmax mm, CSV $cmax mm"
# equal scales: the x and y ranges have one span, and it covers the data
read -r xa xb ya yb < <(sed -n 's/^set xrange \[\(.*\):\(.*\)\]$/\1 \2/p; s/^set yrange \[\(.*\):\(.*\)\]$/\1 \2/p' "$W/k1/plot.gp" | tr '\n' ' '; echo)
awk -v a="$xa" -v b="$xb" -v c="$ya" -v d="$yb" -v m="$pmax" 'BEGIN { s = b - a; r = d - c; exit !(s > 2 * m && ((s - r) ^ 2 < 1e-12)) }' \
  || fail "ranges x [$xa,$xb] y [$ya,$yb] not equal spans covering $pmax"
grep -q 'set size ratio -1' "$W/k1/plot.gp" || fail "orbit without equal axis scales"
echo "ok: orbit data in mm, $got rows, equal scales"

# 2. two labelled windows to PNG and SVG
KEEP=$W/k2 "$PLOT" orbit -w 1:1.5:first -w 1.5:2:second --title "two windows" -o "$W/o.png" "$W/sim.csv"
file "$W/o.png" | grep -q 'PNG image data, 900 x 1000' || fail "PNG: $(file "$W/o.png")"
[ -f "$W/k2/w2.dat" ] || fail "second window not plotted"
grep -q "title 'first, 1.0-1.5 s'" "$W/k2/plot.gp" || fail "window label missing: $(grep ^plot "$W/k2/plot.gp")"
KEEP=$W/k3 "$PLOT" orbit -o "$W/o.svg" "$W/sim.csv"
head -c 400 "$W/o.svg" | grep -q '<svg' || fail "SVG not written"
ls -a "$W" | grep -q '^\.o\.' && fail "temporary output file left behind"
echo "ok: PNG and SVG"

# 3. vp-plant-style header, time plot of a named column
{ echo "t_s,phi2_rad,gamma_true_deg,x1_m,y1_m"
  awk 'BEGIN { for (i = 0; i <= 2000; i++) printf "%.3f,%.4f,%.3f,%.6f,%.6f\n", i / 1000, i * 0.1, 10 + i / 1000, 0.004 * sin(i * 0.1), 0.002 * cos(i * 0.1) }'
} >"$W/plant.csv"
KEEP=$W/k4 "$PLOT" time -c gamma_true_deg --from 0.5 --to 1.5 -o "$W/t.txt" "$W/plant.csv"
grep -q 'vp-plant' "$W/k4/plot.gp" || fail "vp-plant flavour not detected"
read -r n t0 t1 g0 g1 < <(awk 'NR == 1 { a = $1; ga = $2 } { b = $1; gb = $2; n++ } END { print n, a, b, ga, gb }' "$W/k4/w1.dat")
[ "$n" -eq 1001 ] || fail "time window rows $n (want 1001)"
awk -v a="$t0" -v b="$t1" -v c="$g0" -v d="$g1" 'BEGIN { exit !(a == 0.5 && b == 1.5 && c == 10.5 && d == 11.5) }' || fail "time window $t0..$t1, gamma $g0..$g1"
[ -s "$W/t.txt" ] || fail "ASCII file not written"
KEEP=$W/k5 "$PLOT" orbit "$W/plant.csv" >/dev/null
awk '{ if ($1 > m) m = $1 } END { exit !(m > 3.9 && m <= 4.0) }' "$W/k5/w1.dat" || fail "x1_m not converted to mm"
echo "ok: vp-plant header, time plot"

# 4. bad input: exit 2 with a message that says what is wrong
expect() { # rc regex args...
  local rc=$1 re=$2; shift 2
  set +e; msg=$(KEEP=$W/kx "$PLOT" "$@" 2>&1 >/dev/null); got=$?; set -e
  [ $got -eq "$rc" ] || fail "exit $got (want $rc) for: $* ($msg)"
  grep -Eq "$re" <<<"$msg" || fail "message '$msg' does not match '$re'"
  echo "ok: $msg"
}
printf 'just,some,words\n1,2,3\n' >"$W/other.csv"
: >"$W/empty.csv"
expect 2 "no command given"
expect 2 "unknown command .*sim.csv.: orbit, time, fig2 or steps" "$W/sim.csv"
expect 2 "unknown command 'scatter'" scatter "$W/sim.csv"
expect 2 "unknown option '--bogus'" orbit --bogus "$W/sim.csv"
expect 2 "unknown column 'nope'" time -c nope "$W/sim.csv"
expect 2 "time: no column given" time "$W/sim.csv"
expect 2 "window 5.0-6.0 s has no samples" orbit -w 5:6 "$W/sim.csv"
expect 2 "T0 must be less than T1" orbit -w 2:1 "$W/sim.csv"
expect 2 "'x' is not a number" orbit --from x "$W/sim.csv"
expect 2 "no such file" orbit "$W/none.csv"
expect 2 "empty file" orbit "$W/empty.csv"
expect 2 "no time column" orbit "$W/other.csv"
# issue 11: binary input is quoted in messages, not echoed raw
printf 'x\001\377y,z\n1,2\n' >"$W/bin.csv"
expect 2 'columns: x\\x01\\xFFy z' orbit "$W/bin.csv"
expect 2 "unknown output type" orbit -o "$W/o.jpg" "$W/sim.csv"
expect 2 "no such directory" orbit -o "$W/nodir/o.png" "$W/sim.csv"
# gnuplot fails: exit 1, the existing plot is untouched, no temporary left
cp "$W/o.png" "$W/keep.png"
printf '#!/bin/sh\necho "gnuplot: broken" >&2\nexit 1\n' >"$W/badgp"; chmod +x "$W/badgp"
set +e; msg=$(GNUPLOT=$W/badgp "$PLOT" orbit -o "$W/o.png" "$W/sim.csv" 2>&1); rc=$?; set -e
[ $rc -eq 1 ] && grep -q "gnuplot failed: gnuplot: broken" <<<"$msg" || fail "gnuplot failure: rc $rc, '$msg'"
cmp -s "$W/o.png" "$W/keep.png" || fail "failed run changed the existing output"
ls -a "$W" | grep -q '^\.o\.png\.' && fail "temporary output file left after a failure"
echo "ok: all vp-plot cases"
