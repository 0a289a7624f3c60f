#!/usr/bin/env bash
# bench_variation --cell --trace: the per-tick CSV agrees with the cell's table row (the RMS and
# peak of the truth column over the LOCKED rows from the first lock, the time to lock, the peak
# torque command), has one row per tick of the design's run only (the baseline's run beside it
# writes none), and a bad use is refused.
# usage: test_bench_variation_trace.sh BENCH_VARIATION
set -euo pipefail
B=$1
W=$(mktemp -d /tmp/vp-trace.XXXXXX)
trap 'rm -rf "$W"' EXIT
. "$(dirname "$0")/../lib.sh"
"$B" --cell 1,1,1,1,1,4096,0 --duration 4 --trace "$W/t.csv" >"$W/out"
row=$(grep '^1.00 ' "$W/out") || fail "no table row"
read -r lock rms peak tpk_tab < <(awk -F'|' '{ split($3, a, " "); print a[1], a[2], a[3], a[4] }' <<<"$row")
[ "$(head -1 "$W/t.csv")" = "t_s,state,gerr_true_deg,gerr_est_deg,tau2_nm,tau3_nm,ff2_nm,ff3_nm,w3_rad_s,stiff,soft,episodes" ] ||
  fail "header: $(head -1 "$W/t.csv")"
n=$(($(wc -l <"$W/t.csv") - 1))
[ "$n" = 4000 ] || fail "$n rows for 4 s at 1 kHz"
read -r tl trms tpk < <(awk -F, 'NR > 1 && $2 == "LOCKED" && !seen { seen = 1; t0 = $1 }
  seen && $2 == "LOCKED" { n++; s += $3 * $3; e = $3 < 0 ? -$3 : $3; if (e > pk) pk = e }
  END { if (n) printf "%.3f %.4f %.4f\n", t0, sqrt(s / n), pk; else print "-1 nan nan" }' "$W/t.csv")
# the trace's 5 decimals against the table's 4: within 2e-4 deg
close() { awk -v a="$1" -v b="$2" 'BEGIN { d = a - b; exit !(d < 2e-4 && d > -2e-4) }'; }
[ "$tl" = "$lock" ] && close "$trms" "$rms" && close "$tpk" "$peak" ||
  fail "trace (lock $tl s, RMS $trms, peak $tpk) and table ($lock, $rms, $peak) differ"
tau=$(awk -F, 'NR > 1 { for (i = 5; i <= 6; i++) { a = $i < 0 ? -$i : $i; if (a > m) m = a } }
  END { printf "%.1f", m }' "$W/t.csv")
[ "$tau" = "$tpk_tab" ] || fail "trace peak torque $tau N m, table $tpk_tab"
echo "ok: trace of 4000 ticks; lock $tl s, RMS $trms deg, peak $tpk deg, peak torque $tau N m as in the table"
expect_exit 2 "--trace goes with --cell" "$B" --grid --trace "$W/x.csv"
expect_exit 2 "--trace goes with --cell" "$B" --events --trace "$W/x.csv"
expect_exit 2 "--trace /nonexistent/dir/t.csv: No such file" "$B" --cell 1,1,1,1,1,4096,0 --trace /nonexistent/dir/t.csv
echo "ok: --trace with --grid, with --events and to an unwritable file refused with the reason"
