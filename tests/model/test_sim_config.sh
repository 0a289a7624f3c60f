#!/usr/bin/env bash
# vp-sim with INI files (the shared loader, plant/config): the checked-in baseline.ini
# loads and runs; --print-ini round-trips; bad files fail with exit 2 and a message
# naming file, line and key.  usage: test_sim_config.sh VP_SIM SOURCE_DIR
set -euo pipefail
SIM=$1; SRC=$2
W=$(mktemp -d); trap 'rm -rf "$W"' EXIT
. "$(dirname "$0")/../lib.sh"
out=$("$SIM" --config "$SRC/plant/sim/baseline.ini" --duration 1 --summary)
grep -q '"drive":"ideal"' <<<"$out" || fail "baseline.ini run: $out"
"$SIM" --config "$SRC/plant/sim/baseline.ini" --set m1=61 --set drive.mode=torque --print-ini >"$W/a.ini"
"$SIM" --config "$W/a.ini" --print-ini >"$W/b.ini"
cmp "$W/a.ini" "$W/b.ini" || fail "--print-ini does not round-trip"
grep -Eq '^m1 += 61 ' "$W/a.ini" || fail "override not in the printed INI"
expect2() { # expect2 FILE_CONTENT MESSAGE_REGEX
  printf '%b' "$1" >"$W/bad.ini"
  expect_exit 2 "$2" "$SIM" --config "$W/bad.ini" --duration 0.1
}
expect2 '[sim]\nduration = 2x\n' 'bad\.ini:2: \[sim\] duration: "2x" is not a number'
expect2 '[sim]\nspeed = 3\n' 'bad\.ini:2: \[sim\] unknown key "speed"'
expect2 '[plant]\nm1 = 50\n[drive]\nturbo = 1\n' 'bad\.ini:4: unknown parameter "drive\.turbo"'
expect2 '[plant]\nm1 = abc\n' 'bad\.ini:2: m1: "abc" is not a finite number'
expect2 'this is not ini\n' 'bad\.ini:1: syntax error'
set +e; msg=$("$SIM" --config "$W/none.ini" 2>&1); rc=$?; set -e
[ $rc -eq 2 ] && grep -q "cannot open" <<<"$msg" || fail "missing file: $rc $msg"
echo "ok: all INI cases"
