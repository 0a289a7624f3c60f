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
# issue 11: a header without ']' named as such on its own line; [sim] ranges; binary quoted
expect2 '[plant]\nm1 = 50\n[drive\nturbo = 1\n' 'bad\.ini:3: section header without .\]'
expect2 '[sim]\nperiods = 2147483647\n' 'bad\.ini:2: \[sim\] periods = 2147483647 is out of range: must be 1\.\.100000'
expect2 '[sim]\ncsv_every = 99999999999999999999\n' 'bad\.ini:2: \[sim\] csv_every = 9+ is out of range'
expect2 '[plant]\nm1 = 1e-320\n' 'bad\.ini:2: m1: "1e-320" is out of range'
expect2 '[plant]\nm1 = \x01\xff\n' 'bad\.ini:2: m1: "\\x01\\xFF" is not a finite number'
expect_exit 2 'csv-every must be an integer 1\.\.' "$SIM" --csv-every 99999999999999999999 --duration 0.1
expect_exit 2 'is a directory' "$SIM" --config "$W" --duration 0.1
# m2/m3 so small that the eigenvalue bound is not finite: refused, not a NaN state (UBSan)
expect_exit 2 'cannot be bounded' "$SIM" --set m2=1e-55 --duration 0.1 --summary
expect_exit 2 'cannot be bounded' "$SIM" --event '0.05 m3 1e-55' --duration 0.1 --summary
set +e; msg=$("$SIM" --config "$W/none.ini" 2>&1); rc=$?; set -e
[ $rc -eq 2 ] && grep -q "cannot open" <<<"$msg" || fail "missing file: $rc $msg"
echo "ok: all INI cases"
