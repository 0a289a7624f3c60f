#!/usr/bin/env bash
# vp-orbit: the Fig. 2 targets on the default machine are reachable at the paper's gammas; a
# mismatched machine gets best effort / not reachable with the geometry change; the gnuplot
# figure is written; bad targets exit 2 with one line naming them.
# usage: test_vp_orbit.sh BIN_DIR
set -euo pipefail
BIN=$1
W=$(mktemp -d); trap 'rm -rf "$W"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
O="$BIN/vp-orbit"
check() { # want_gamma want_verdict args...
  local g=$1 v=$2; shift 2
  local out; out=$("$O" --no-geometry "$@") || fail "$*: exit $?"
  grep -q "^verdict: $v " <<<"$out" || fail "$*: not $v: $(grep verdict <<<"$out")"
  local got; got=$(sed -n 's/^best: gamma \([-0-9.]*\) deg.*/\1/p' <<<"$out")
  awk -v a="$got" -v b="$g" 'BEGIN { d = a - b; exit !(d < 0.05 && d > -0.05) }' ||
    fail "$*: gamma $got (want $g)"
  echo "ok: $* -> gamma $got, $v"
}
check -90 reachable --target line:90
check 90 reachable --target line:0
check -60 reachable --target ellipse:0.26795:90:ccw
check 60 reachable --target ellipse:0.26795:0:ccw
check 0 reachable --target circle:ccw
check 180 reachable --target circle:cw
check -60 reachable --preset inclined-ellipse --target ellipse:0.26795:-65:ccw
# mismatched branches: the vertical line's best gamma moves by ~30 deg and leans (best effort)
check -59.48 best-effort --set k2=42500 --set m1=60 --target line:90
out=$("$O" --set k2=42500 --set m1=60 --target circle:ccw)
grep -q "^verdict: unreachable" <<<"$out" || fail "mismatched circle: $(grep verdict <<<"$out")"
grep -q "^geometry that reaches it: guides turned by +0 deg .*stroke ratio r2/r3 x0\.8" <<<"$out" ||
  fail "no stroke change for the mismatched circle: $(grep geometry <<<"$out")"
echo "ok: mismatched circle: $(grep geometry <<<"$out" | cut -c1-120)"
# the speed as a knob: within 80..110 rad/s the circle comes back
out=$("$O" --set k2=42500 --set m1=60 --target circle:ccw --omega 80:110 --no-geometry)
grep -q "^verdict: reachable" <<<"$out" || fail "with --omega: $(grep verdict <<<"$out")"
# the compact model for the firmware
"$O" --fw | grep -q -- "--set ffm_ax_re=" || fail "--fw prints no firmware parameters"
# figure
if command -v "${GNUPLOT:-gnuplot}" >/dev/null 2>&1; then
  "$O" --target circle --plot "$W/fam.png" --no-geometry >/dev/null || fail "--plot png"
  [ -s "$W/fam.png" ] && head -c 8 "$W/fam.png" | grep -q PNG || fail "no PNG written"
  "$O" --target line:90 --plot "$W/fam.svg" --no-geometry >/dev/null || fail "--plot svg"
  grep -q "<svg" "$W/fam.svg" || fail "no SVG written"
  [ ! -e "$W/fam.png.dat" ] || fail "data file left behind"
  echo "ok: figures"
fi
# bad targets and options: exit 2, one line naming them
for bad in "--target ellipse:1:0" "--target line:90:ccw" "--target zeta:95" "--target blob" \
           "--target circle --omega 5" "--target circle --set m1=-1" "--target circle --plot x.jpg"; do
  set +e; msg=$("$O" $bad 2>&1 >/dev/null); rc=$?; set -e
  [ $rc -eq 2 ] || fail "$bad: exit $rc (want 2)"
  [ "$(wc -l <<<"$msg")" -eq 1 ] || fail "$bad: not one line: $msg"
  echo "ok: $bad -> $msg"
done
echo "ok: vp-orbit"
