#!/usr/bin/env bash
# bench_variation --cell --trace: the per-tick CSV agrees with the cell's table row (the RMS and
# peak of the truth column over the LOCKED rows from the first lock, the time to lock), has one
# row per tick, and a bad use is refused.
# usage: test_bench_variation_trace.sh BENCH_VARIATION
set -euo pipefail
B=$1
W=$(mktemp -d /tmp/vp-trace.XXXXXX)
trap 'rm -rf "$W"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
"$B" --cell 1,1,1,1,1,4096,0 --no-baseline --duration 4 --trace "$W/t.csv" >"$W/out"
row=$(grep '^1.00 ' "$W/out") || fail "no table row"
read -r lock rms peak < <(awk -F'|' '{ split($3, a, " "); print a[1], a[2], a[3] }' <<<"$row")
[ "$(head -1 "$W/t.csv" | cut -d, -f1-3)" = "t_s,state,gerr_true_deg" ] || fail "header"
n=$(($(wc -l <"$W/t.csv") - 1))
[ "$n" = 4000 ] || fail "$n rows for 4 s at 1 kHz"
read -r tl trms tpk < <(awk -F, 'NR > 1 && $2 == "LOCKED" && !seen { seen = 1; t0 = $1 }
  seen && $2 == "LOCKED" { n++; s += $3 * $3; e = $3 < 0 ? -$3 : $3; if (e > pk) pk = e }
  END { if (n) printf "%.3f %.4f %.4f\n", t0, sqrt(s / n), pk; else print "-1 nan nan" }' "$W/t.csv")
# the trace's 5 decimals against the table's 4: within 2e-4 deg
close() { awk -v a="$1" -v b="$2" 'BEGIN { d = a - b; exit !(d < 2e-4 && d > -2e-4) }'; }
[ "$tl" = "$lock" ] && close "$trms" "$rms" && close "$tpk" "$peak" ||
  fail "trace (lock $tl s, RMS $trms, peak $tpk) and table ($lock, $rms, $peak) differ"
echo "ok: trace of 4000 ticks; lock $tl s, RMS $trms deg, peak $tpk deg as in the table"
if "$B" --grid --trace "$W/x.csv" >/dev/null 2>"$W/err"; then fail "--trace without --cell taken"; fi
grep -q -- "--trace goes with --cell" "$W/err" || fail "no reason given: $(cat "$W/err")"
if "$B" --cell 1,1,1,1,1,4096,0 --trace /nonexistent/dir/t.csv >/dev/null 2>"$W/err"; then
  fail "an unwritable trace taken"
fi
grep -q "No such file" "$W/err" || fail "no reason given: $(cat "$W/err")"
echo "ok: --trace without --cell and an unwritable file refused with the reason"
