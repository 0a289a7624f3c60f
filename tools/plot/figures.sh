# vp-plot's figures (sourced by tools/vp-plot after the CSV header was read):
#   fig2   the paper's Fig. 2 panels from the steady orbit of each window: (a) the lines,
#          (b) the ellipses and the circle; each window drawn as ONE revolution, x1 and y1
#          reconstructed from their fundamental and harmonics against the crank angle phi3
#          (a least-squares fit over the window), its gamma in the legend
#   steps  gamma, gamma error, crank speeds and torque commands against time, the steps
#          marked; with --bus the controller's gamma reference and error (LOOP frames,
#          decoded by vp-mon) and the steps from its CMD frames
# Uses from vp-plot: names[], ncol, tc, tscale, xc/xu, yc/yu, flavour, name, in, tmp, out,
# kind, title, w0/w1/wl, from/to, marks_t/marks_l, bus, harm, gp, die, fail, gq, fmt_t, mm_per.

# Okabe-Ito: distinguishable also with a colour vision deficiency, then two more
FIG_COLORS=('#0072B2' '#D55E00' '#009E73' '#CC79A7' '#E69F00' '#56B4E9' '#000000' '#999933' '#882255')

col_of() { # col_of NAME...: 1-based index of the first of the names in the header, 0 if none
  local c i
  for c in "$@"; do
    for i in "${!names[@]}"; do
      [ "${names[$i]}" = "$c" ] && { echo $((i + 1)); return; }
    done
  done
  echo 0
}

fig_out_begin() { # sets gout (where gnuplot writes) and part (the file renamed at the end)
  if [ "$kind" = dumb ]; then
    gout=$tmp/plot.txt
    return
  fi
  local odir; odir=$(dirname -- "$out")
  [ -d "$odir" ] || die "-o '$out': no such directory '$odir'"
  part=$(mktemp "$odir/.${out##*/}.XXXXXX") || fail "-o '$out': cannot create a file in '$odir'"
  gout=$part
}

fig_terminal() { # fig_terminal WIDTH HEIGHT
  case "$kind" in
    png) echo "set terminal pngcairo size $1,$2 noenhanced font 'sans,11'" ;;
    svg) echo "set terminal svg size $1,$2 noenhanced dynamic font 'sans,11' background '#ffffff'" ;;
    *) echo "set terminal dumb size ${COLUMNS:-120},$((${LINES:-40} > 30 ? ${LINES:-40} - 1 : 40)) noenhanced" ;;
  esac
  echo "set output $(gq "$gout")"
  echo "set encoding utf8"
}

fig_out_end() {
  if ! "$gp" "$tmp/plot.gp" >/dev/null 2>"$tmp/gp.err"; then
    fail "gnuplot failed: $(grep -v '^[[:space:]]*$' "$tmp/gp.err" | tail -n 1)"
  fi
  if [ "$kind" = dumb ]; then
    cat "$gout"
    return
  fi
  [ -s "$part" ] || fail "gnuplot wrote nothing to '$out'"
  chmod "$(printf '%o' $((0666 & ~0$(umask))))" "$part"
  mv -f -- "$part" "$out" || fail "-o '$out': cannot rename the finished plot into place"
  part=""
}

# ---- fig2 ------------------------------------------------------------------------
# one pass over the CSV: per window the least-squares fit of x1 and y1 (mm) against
# 1, cos k phi, sin k phi (k = 1..K); then 361 points of one revolution into w<i>.dat and
# per window: rows gamma_deg X_mm Y_mm delta_deg axis_ratio
fig2_fit() {
  local p3=$1 gc=$2 p2=$3 xs ys
  xs=$(mm_per "$xu" "$xc"); ys=$(mm_per "$yu" "$yc")
  awk -F, -v tc="$tc" -v ts="$tscale" -v nc="$ncol" -v xc="$xc" -v yc="$yc" -v xs="$xs" \
      -v ys="$ys" -v pc="$p3" -v gc="$gc" -v p2="$p2" -v K="$harm" -v W0="${w0[*]}" \
      -v W1="${w1[*]}" -v dir="$tmp" '
function solve(A, b, x, n,    i, j, k, p, t, f) {  # Gaussian elimination, partial pivoting
  for (k = 1; k <= n; k++) {
    p = k
    for (i = k + 1; i <= n; i++) if ((A[i, k] < 0 ? -A[i, k] : A[i, k]) > (A[p, k] < 0 ? -A[p, k] : A[p, k])) p = i
    if (A[p, k] == 0) return 0
    if (p != k) { for (j = 1; j <= n; j++) { t = A[k, j]; A[k, j] = A[p, j]; A[p, j] = t }; t = b[k]; b[k] = b[p]; b[p] = t }
    for (i = k + 1; i <= n; i++) {
      f = A[i, k] / A[k, k]
      for (j = k; j <= n; j++) A[i, j] -= f * A[k, j]
      b[i] -= f * b[k]
    }
  }
  for (i = n; i >= 1; i--) { t = b[i]; for (j = i + 1; j <= n; j++) t -= A[i, j] * x[j]; x[i] = t / A[i, i] }
  return 1
}
BEGIN {
  num = "^[-+]?([0-9]+\\.?[0-9]*|\\.[0-9]+)([eE][-+]?[0-9]+)?$"
  nw = split(W0, a, " "); split(W1, b, " "); M = 2 * K + 1
  for (i = 1; i <= nw; i++) { a[i] += 0; b[i] += 0 }
}
NR == 1 { next }
{ sub(/\r$/, "") }
NF != nc || $tc !~ num || $xc !~ num || $yc !~ num || $pc !~ num { next }
{
  t = $tc * ts; x = $xc * xs; y = $yc * ys; ph = $pc
  if (gc) g = $gc * 0.0174532925199
  else g = $p2 - $pc
  f[1] = 1
  for (k = 1; k <= K; k++) { f[2 * k] = cos(k * ph); f[2 * k + 1] = sin(k * ph) }
  for (w = 1; w <= nw; w++) {
    if (t < a[w] || t > b[w]) continue
    n[w]++; gs[w] += sin(g); gcs[w] += cos(g)
    for (i = 1; i <= M; i++) {
      bx[w, i] += f[i] * x; by[w, i] += f[i] * y
      for (j = 1; j <= M; j++) A[w, i, j] += f[i] * f[j]
    }
  }
}
END {
  for (w = 1; w <= nw; w++) {
    if (n[w] < M + 2) { print w, n[w] + 0, "nan nan nan nan nan"; continue }
    for (i = 1; i <= M; i++) { rx[i] = bx[w, i]; ry[i] = by[w, i]; for (j = 1; j <= M; j++) { Ax[i, j] = A[w, i, j]; Ay[i, j] = A[w, i, j] } }
    if (!solve(Ax, rx, cx, M) || !solve(Ay, ry, cy, M)) { print w, n[w], "nan nan nan nan nan"; continue }
    out = dir "/w" w ".dat"
    for (s = 0; s <= 360; s++) {
      ph = s * 3.14159265358979 / 180; px = cx[1]; py = cy[1]
      for (k = 1; k <= K; k++) { px += cx[2 * k] * cos(k * ph) + cx[2 * k + 1] * sin(k * ph); py += cy[2 * k] * cos(k * ph) + cy[2 * k + 1] * sin(k * ph) }
      printf "%.6f %.6f\n", px, py > out
    }
    # fundamental: x = X cos(phi + px), y = Y cos(phi + py); the ellipse of the two: axis ratio
    X = sqrt(cx[2] ^ 2 + cx[3] ^ 2); Y = sqrt(cy[2] ^ 2 + cy[3] ^ 2)
    d = atan2(-cy[3], cy[2]) - atan2(-cx[3], cx[2])
    while (d > 3.14159265358979) d -= 6.28318530717959
    while (d <= -3.14159265358979) d += 6.28318530717959
    p = X * X + Y * Y; q = sqrt((X * X - Y * Y) ^ 2 + 4 * X * X * Y * Y * cos(d) ^ 2)
    ratio = (p + q > 0) ? sqrt((p - q > 0 ? p - q : 0) / (p + q)) : 0
    printf "%d %d %.3f %.4f %.4f %.2f %.4f\n", w, n[w], atan2(gs[w], gcs[w]) * 57.2957795131, X, Y, d * 57.2957795131, ratio
  }
}' "$in" >"$tmp/fit"
}

fig2_main() {
  [ "$xc" -gt 0 ] && [ "$yc" -gt 0 ] || die "$name: no x1/y1 columns for fig2 (columns: $(avail))"
  local p3 gc p2
  p3=$(col_of phi3_rad 'phi3[rad]')
  [ "$p3" -gt 0 ] || die "$name: fig2 needs the crank angle phi3 (phi3_rad or phi3[rad]) to fit one revolution"
  gc=$(col_of gamma_true_deg gamma_deg)
  p2=$(col_of phi2_rad 'phi2[rad]')
  [ "$gc" -gt 0 ] || [ "$p2" -gt 0 ] || die "$name: fig2 needs gamma (gamma_true_deg, or phi2 and phi3)"
  default_windows
  fig2_fit "$p3" "$gc" "$p2"
  local i la=() lb=() lim
  while read -r i cnt g X Y d ratio; do
    [ "$g" != nan ] || die "$name: window $(fmt_t "${w0[$((i - 1))]}")-$(fmt_t "${w1[$((i - 1))]}") s: $cnt rows, too few to fit $harm harmonics"
    local lab; lab=$(printf 'γ = %+.1f°' "$g"); lab=${lab/-/−}; lab=${lab/[+−]0.0°/0.0°}
    [ -n "${wl[$((i - 1))]}" ] && lab+=", ${wl[$((i - 1))]}"
    local spec="$(gq "$tmp/w$i.dat") using 1:2 with lines lw 2.5 lc rgb '${FIG_COLORS[$(((i - 1) % ${#FIG_COLORS[@]}))]}' title $(gq "$lab")"
    if awk -v r="$ratio" 'BEGIN { exit !(r < 0.12) }'; then la+=("$spec"); else lb+=("$spec"); fi
  done <"$tmp/fit"
  # one scale for both panels: the largest excursion of any curve
  lim=$(awk '{ for (k = 1; k <= 2; k++) { v = $k < 0 ? -$k : $k; if (v > m) m = v } } END { printf "%.3f", m * 1.08 + 0.1 }' "$tmp"/w*.dat)
  [ -n "$title" ] || title="$name: the steady orbit of each window, one revolution ($harm harmonics fitted to phi3)"
  fig_out_begin
  {
    fig_terminal 1500 820
    [ "$kind" = png ] || [ "$kind" = svg ] && echo "set grid lt 1 lw 0.6 lc rgb '#dedede'"
    echo "set multiplot layout 1,2 title $(gq "$title")"
    echo "set size ratio -1"
    echo "set xrange [-$lim:$lim]"
    echo "set yrange [-$lim:$lim]"
    echo "set xlabel 'x1 [mm]'"
    echo "set ylabel 'y1 [mm]'"
    echo "set key below width 2 maxrows 4"
    # the same margins in both panels: plot areas of one size whatever their legends hold
    echo "set tmargin 3"
    echo "set bmargin 8"
    fig2_panel "(a) rectilinear (as Fig. 2a)" "${la[@]}"
    fig2_panel "(b) elliptical and circular (as Fig. 2b)" "${lb[@]}"
    echo "unset multiplot"
    echo "unset output"
  } >"$tmp/plot.gp"
  fig_out_end
}

fig2_panel() { # title, plot specs...
  local t=$1; shift
  echo "set title $(gq "$t")"
  if [ $# -eq 0 ]; then
    echo "set label 99 'no window here' at graph 0.5, graph 0.5 center"
    echo "plot NaN notitle"
    echo "unset label 99"
    return
  fi
  local IFS=,
  echo "plot $*"
}

default_windows() { # no window given: the last 1 s (vp-plot's rule)
  if [ ${#w0[@]} -eq 0 ]; then
    local te
    te=$(tail -n 3 "$in" | awk -F, -v tc="$tc" -v nc="$ncol" -v ts="$tscale" 'NF == nc && $tc ~ /^[-+.0-9eE]+$/ { t = $tc * ts } END { if (t != "") printf "%.9g", t }')
    [ -n "$te" ] || die "$name: no data rows after the header"
    w0=("$(awk -v t="$te" 'BEGIN { printf "%.9g", t - 1 }')"); w1=("$te"); wl=("")
  fi
}

# ---- steps -------------------------------------------------------------------------
steps_vpmon() { # the vp-mon to decode the bus log with
  local root; root=$(cd "$(dirname -- "$(readlink -f -- "$0")")/.." && pwd)
  local c
  for c in "${VP_MON:-}" "$root/build/release/bin/vp-mon" "$root"/build/*/bin/vp-mon "$(command -v vp-mon 2>/dev/null)"; do
    [ -n "$c" ] && [ -x "$c" ] && { echo "$c"; return; }
  done
  die "--bus: vp-mon not found (build it: cmake --build --preset release; or set VP_MON)"
}

# markers from the CMD frames of the bus log: t and a label per command
steps_marks_from_bus() {
  local mon=$1
  "$mon" -q --csv CMD "$bus" >"$tmp/cmd.csv" || die "--bus '$bus': vp-mon could not read it"
  awk -F, 'NR > 1 {
      cmd = $2; mode = $3; om = $4; g = $5; fo = $7; fg = $8; fm = $9
      if (cmd == 1) l = sprintf("START %.3g Hz", om / 6.28318530718)
      else if (cmd == 2) l = "STOP"
      else if (cmd == 3) l = "RESET"
      else if (cmd == 4) l = ""
      else next
      if (fg && fm && mode == 1) l = l (l == "" ? "" : ", ") sprintf("orbit ζ %g°", g)
      else if (fg) l = l (l == "" ? "" : ", ") sprintf("γ %g°", g)
      if (fo && cmd == 4) l = l (l == "" ? "" : ", ") sprintf("%.3g Hz", om / 6.28318530718)
      if (l == "" || $1 == last_t) next
      last_t = $1
      printf "%s\t%s\n", $1, l
    }' "$tmp/cmd.csv" >"$tmp/marks"
}

steps_main() {
  local gc p2 p3 w2 w3 q2 q3
  gc=$(col_of gamma_true_deg gamma_deg); p2=$(col_of phi2_rad 'phi2[rad]'); p3=$(col_of phi3_rad 'phi3[rad]')
  w2=$(col_of w2_rad_s 'w2[rad/s]'); w3=$(col_of w3_rad_s 'w3[rad/s]')
  q2=$(col_of tau_cmd2_Nm 'tau_cmd2[Nm]'); q3=$(col_of tau_cmd3_Nm 'tau_cmd3[Nm]')
  [ "$gc" -gt 0 ] || { [ "$p2" -gt 0 ] && [ "$p3" -gt 0 ]; } || die "$name: steps needs gamma (gamma_true_deg, or phi2 and phi3)"
  [ "$w2" -gt 0 ] && [ "$w3" -gt 0 ] || die "$name: steps needs the crank speeds w2, w3 (columns: $(avail))"
  [ "$q2" -gt 0 ] && [ "$q3" -gt 0 ] || die "$name: steps needs the torque commands tau_cmd2, tau_cmd3 (columns: $(avail))"
  local mon=""
  if [ -n "$bus" ]; then
    [ -r "$bus" ] || die "--bus '$bus': cannot read it"
    mon=$(steps_vpmon)
    "$mon" -q --csv LOOP "$bus" >"$tmp/loop.csv" || die "--bus '$bus': vp-mon could not read it"
    awk -F, 'NR > 1 { print $1, $2, $3 }' "$tmp/loop.csv" >"$tmp/loop.dat"
    [ -s "$tmp/loop.dat" ] || die "--bus '$bus': no LOOP frames (a log of the controller's bus?)"
  fi
  : >"$tmp/marks"
  local i
  for i in "${!marks_t[@]}"; do printf '%s\t%s\n' "${marks_t[$i]}" "${marks_l[$i]}" >>"$tmp/marks"; done
  [ ${#marks_t[@]} -gt 0 ] || [ -z "$bus" ] || steps_marks_from_bus "$mon"
  local lo=${from:--1e300} hi=${to:-1e300}
  # steps.dat: t gamma w2_hz w3_hz tau2 tau3 gamma_err (against the value at the end of each
  # step); torque.dat: per crank revolution (at most 0.1 s) its mid time and the mean, min
  # and max of each torque command: the load of a crank-slider varies over a revolution
  [ "$p3" -gt 0 ] || p3=0
  awk -F, -v tc="$tc" -v ts="$tscale" -v nc="$ncol" -v gc="$gc" -v p2="$p2" -v p3="$p3" \
      -v w2="$w2" -v w3="$w3" -v q2="$q2" -v q3="$q3" -v lo="$lo" -v hi="$hi" -v mk="$tmp/marks" \
      -v tq="$tmp/torque.dat" '
BEGIN {
  num = "^[-+]?([0-9]+\\.?[0-9]*|\\.[0-9]+)([eE][-+]?[0-9]+)?$"
  nm = 0
  while ((getline l < mk) > 0) { split(l, p, "\t"); m[++nm] = p[1] + 0 }
}
NR == 1 { next }
{ sub(/\r$/, "") }
NF != nc || $tc !~ num { next }
{
  t = $tc * ts
  if (t < lo || t > hi) next
  if (gc) g = $gc
  else { g = ($p2 - $p3) * 57.2957795131; while (g > 180) g -= 360; while (g <= -180) g += 360 }
  seg = 0; for (k = 1; k <= nm; k++) if (t >= m[k]) seg = k
  n++; T[n] = t; G[n] = g; S[n] = seg; endg[seg] = g
  R[n] = sprintf("%.6f %.4f %.4f %.4f %.4f %.4f", t, g, $w2 / 6.28318530718, $w3 / 6.28318530718, $q2, $q3)
  rev = p3 ? int($p3 / 6.28318530718) : int(t / 0.1)
  if (bn && (rev != brev || t - bt0 > 0.1)) flush()
  if (!bn) { bt0 = t; brev = rev; a2 = b2 = $q2; a3 = b3 = $q3; s2 = s3 = 0 }
  bn++; s2 += $q2; s3 += $q3; bt1 = t
  if ($q2 < a2) a2 = $q2; if ($q2 > b2) b2 = $q2; if ($q3 < a3) a3 = $q3; if ($q3 > b3) b3 = $q3
}
function flush() {
  printf "%.6f %.3f %.3f %.3f %.3f %.3f %.3f\n", (bt0 + bt1) / 2, s2 / bn, a2, b2, s3 / bn, a3, b3 > tq
  bn = 0
}
END {
  if (bn) flush()
  for (i = 1; i <= n; i++) {
    e = endg[S[i]] - G[i]; while (e > 180) e -= 360; while (e <= -180) e += 360
    print R[i], e
  }
}' "$in" >"$tmp/steps.dat"
  [ -s "$tmp/steps.dat" ] || die "$name: no data rows in the time range"
  local t0 t1
  t0=$(head -n 1 "$tmp/steps.dat" | cut -d' ' -f1); t1=$(tail -n 1 "$tmp/steps.dat" | cut -d' ' -f1)
  [ -n "$title" ] || title="$name: gamma, its error, crank speeds and torque commands"
  fig_out_begin
  steps_script "$t0" "$t1" >"$tmp/plot.gp"
  fig_out_end
}

steps_marks_gp() { # the step markers: a dashed line per step in every panel
  local t l
  while IFS=$'\t' read -r t l; do
    echo "set arrow from $t, graph 0 to $t, graph 1 nohead dt 2 lw 1 lc rgb '#777777' back"
  done <"$tmp/marks"
}

steps_panel() { # steps_panel BOTTOM TOP: the panel's plot area, in screen fractions
  echo "set bmargin at screen $1"
  echo "set tmargin at screen $2"
}

steps_script() {
  local t0=$1 t1=$2 k=0 t l
  fig_terminal 1400 1300
  [ "$kind" = png ] || [ "$kind" = svg ] && echo "set grid lt 1 lw 0.6 lc rgb '#dedede'"
  echo "set multiplot title $(gq "$title")"
  echo "set lmargin at screen 0.08"
  echo "set rmargin at screen 0.97"
  echo "set xrange [$t0:$t1]"
  echo "set key top right horizontal opaque box lc rgb '#cccccc'"
  echo "set format x ''"
  steps_marks_gp
  # 1. gamma, its reference; the step labels above the panel, upright
  while IFS=$'\t' read -r t l; do
    k=$((k + 1))
    echo "set label $k $(gq "$l") at $t, graph 1.02 rotate by 90 left font ',9' tc rgb '#333333'"
  done <"$tmp/marks"
  steps_panel 0.66 0.86
  echo "set key bottom left"
  echo "set ylabel 'γ [deg]'"
  echo "set yrange [-185:185]"
  echo "set ytics 90"
  echo "set mytics 2"
  if [ -s "$tmp/loop.dat" ]; then
    echo "plot $(gq "$tmp/steps.dat") using 1:2 with lines lw 1.5 lc rgb '#0072B2' title 'γ measured (plant truth)', $(gq "$tmp/loop.dat") using 1:2 with steps lw 1.5 dt 2 lc rgb '#D55E00' title 'γ reference (controller, LOOP)'"
  else
    echo "plot $(gq "$tmp/steps.dat") using 1:2 with lines lw 1.5 lc rgb '#0072B2' title 'γ measured (plant truth)'"
  fi
  echo "unset label"
  echo "set key top right"
  # 2. gamma error, clipped to +-3 deg: the settling, not the size of the step
  steps_panel 0.46 0.645
  echo "set ylabel 'γ error [deg]'"
  echo "set yrange [-3:3]"
  echo "set ytics 1"
  echo "set mytics 1"
  if [ -s "$tmp/loop.dat" ]; then
    echo "plot $(gq "$tmp/loop.dat") using 1:3 with lines lw 1.5 lc rgb '#D55E00' title 'γ error, reference − measured (controller, LOOP; clipped at ±3°)'"
  else
    echo "plot $(gq "$tmp/steps.dat") using 1:7 with lines lw 1.5 lc rgb '#D55E00' title 'γ at the end of the step − γ (clipped at ±3°)'"
  fi
  # 3. crank speeds
  steps_panel 0.26 0.445
  echo "set ylabel 'crank speed [Hz]'"
  echo "set yrange [*:*]"
  echo "set ytics auto"
  echo "plot $(gq "$tmp/steps.dat") using 1:3 with lines lw 1.5 lc rgb '#009E73' title 'ω2 / 2π', '' using 1:4 with lines lw 1.5 dt 2 lc rgb '#000000' title 'ω3 / 2π'"
  # 4. torque commands: the mean of each revolution, and its range
  steps_panel 0.05 0.245
  echo "set format x '%g'"
  echo "set xlabel 't [s]' offset 0,0.5"
  echo "set ylabel 'torque command [N m]'"
  echo "set style fill transparent solid 0.25 noborder"
  local tq; tq=$(gq "$tmp/torque.dat")
  echo "plot $tq using 1:3:4 with filledcurves lc rgb '#CC79A7' title 'τ2 min-max per revolution', $tq using 1:6:7 with filledcurves lc rgb '#E69F00' title 'τ3 min-max', $tq using 1:2 with lines lw 2 lc rgb '#882255' title 'τ2 mean per revolution', $tq using 1:5 with lines lw 2 lc rgb '#B35900' title 'τ3 mean'"
  echo "unset multiplot"
  echo "unset output"
}
