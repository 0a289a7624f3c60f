#!/usr/bin/env bash
# vp-fw --config (controller parameters from INI, inih) and --print-ini: the printed
# defaults read back to the same bytes; values that are consistent only together load in
# any order; --set after --config wins; every bad file exits 2 naming file, line and key.
# usage: test_fw_config.sh VP_FW
set -euo pipefail
FW=$1
W=$(mktemp -d); trap 'rm -rf "$W"' EXIT
. "$(dirname "$0")/../lib.sh"
"$FW" --print-ini >"$W/a.ini"
grep -Eq '^phase_kp +=' "$W/a.ini" && grep -Eq '^orbit_gain +=' "$W/a.ini" || fail "keys missing in --print-ini"
"$FW" --config "$W/a.ini" --print-ini >"$W/b.ini"
cmp "$W/a.ini" "$W/b.ini" || fail "--print-ini does not round-trip"
# --list-params and --print-ini come from the controller's table: type, access, range, help
"$FW" --list-params >"$W/l.txt"
grep -Eq '^phase_kp +0x2010 REAL32 +rw +960 +0 +10000000  N m/rad ' "$W/l.txt" || fail "--list-params: $(grep phase_kp "$W/l.txt")"
grep -Eq '^counts_per_rev +0x2000 UNSIGNED32 +rw, not running ' "$W/l.txt" || fail "--list-params: no access"
grep -Eq '^slip_reseeds +0x2120 UNSIGNED32 +ro ' "$W/l.txt" || fail "--list-params: no diagnostics"
grep -B2 '^phase_kp ' "$W/a.ini" | grep -q '^; phase loop proportional gain' || fail "--print-ini: no help for phase_kp"
grep -B1 '^phase_kp ' "$W/a.ini" | grep -q '^; .*\[N m/rad, 0 .. 10000000, default 960, rw\]$' || fail "--print-ini: no range for phase_kp"
# lock_tol_deg 6 alone is refused (must stay below lock_lost_deg 5): together with 10 it loads
printf '[fw]\nlock_tol_deg = 6   ; deg\nlock_lost_deg = 10\nphase_kp = 900\n' >"$W/c.ini"
"$FW" -c "$W/c.ini" --set phase_kp=800 --print-ini >"$W/d.ini"
grep -Eq '^lock_tol_deg += 6$' "$W/d.ini" || fail "lock_tol_deg not 6: $(grep lock_tol "$W/d.ini")"
grep -Eq '^lock_lost_deg += 10$' "$W/d.ini" || fail "lock_lost_deg not 10"
grep -Eq '^phase_kp += 800$' "$W/d.ini" || fail "--set after --config did not win: $(grep phase_kp "$W/d.ini")"
expect2() { # file content, message regex
  printf '%b' "$1" >"$W/bad.ini"
  expect_exit 2 "$2" "$FW" --config "$W/bad.ini" --print-ini
}
expect2 '[fw]\nphase_kp = 12x\n' 'bad\.ini:2: phase_kp: .12x. is not a number'
expect2 '[fw]\n\nturbo = 1\n' 'bad\.ini:3: unknown controller parameter .turbo.'
expect2 'phase_kp = 1\n' 'bad\.ini:1: key .phase_kp. outside the \[fw\] section'
expect2 '[fw]\npll_bw = 600\n' 'bad\.ini:2: pll_bw: inconsistent with the other parameters'
expect2 '[fw]\nphase_kp = -5\n' 'bad\.ini:2: phase_kp = -5 refused: value out of range'
expect2 '[fw]\nlock_tol_deg = 6\n' 'bad\.ini: the parameters are inconsistent: check fails on lock_lost_deg'
expect2 '[fw]\nlock_lost_deg = 0.1\n' 'bad\.ini:2: lock_lost_deg: inconsistent with the other parameters'
# valid only together with a later key, in a direction the one-by-one check would refuse
printf '[fw]\nmodel_J = 0.4\nphase_kd = 96\n' >"$W/e.ini"
"$FW" -c "$W/e.ini" --print-ini >"$W/e.out"
grep -Eq '^phase_kd += 96$' "$W/e.out" || fail "model_J + phase_kd together refused"
set +e; msg=$("$FW" --set model_J=0.4 --print-ini 2>&1 >/dev/null); set -e
grep -q "in range, but inconsistent with the other parameters" <<<"$msg" || fail "--set message: $msg"
expect2 '[fw]\nphase_kp = 1\nphase_kp = 2\n' "bad\\.ini:3: 'phase_kp' given twice"
expect2 '[fw\n' "bad\\.ini:1: section header without '\\]': \\[fw"
# a header missing its ']' is named on its own line, not as the key after it (issue 11)
expect2 '; tuned\n[fw\nphase_kp = 900\n' "bad\\.ini:2: section header without '\\]': \\[fw$"
expect2 '[fw]\nphase_kp = 900\n[fw\n' "bad\\.ini:3: section header without '\\]'"
expect2 '[fw]\nphase_kp 900\n' "bad\\.ini:2: not '\\[section\\]' nor 'NAME = VALUE': phase_kp 900"
expect2 '[fw]\nphase_kp = 900\n\nturbo = 1\n' 'bad\.ini:4: unknown controller parameter .turbo.'
# binary bytes are quoted in messages, never echoed raw
expect2 '[fw]\nphase_kp = 9\033[2J\n' 'bad\.ini:2: phase_kp: .9\\x1B\[2J. is not a number'
# a line longer than the INI reader's buffer is named as such on its own line (it was split,
# and its tail reported as a bad key on the next line); --print-ini's comments stay below it
long=$(printf 'x%.0s' $(seq 1 300))
expect2 "[fw]\n; $long\nphase_kp = 900\n" "bad\\.ini:2: line longer than [0-9]+ characters"
expect2 "[fw]\nphase_kp = 900 ; $long\n" "bad\\.ini:2: line longer than"
"$FW" --print-ini | awk -v f="$W/wide" 'length > 100 { print > f }'
[ ! -s "$W/wide" ] || fail "--print-ini lines over 100 columns: $(head -c 300 "$W/wide")"
# a directory is not an INI file (it was accepted silently, as an empty file)
expect_exit 2 "$W: is a directory, not an INI file" "$FW" --config "$W" --print-ini
set +e; msg=$("$FW" --config "$W/none.ini" 2>&1); rc=$?; set -e
[ $rc -eq 2 ] && grep -q "none.ini: cannot open" <<<"$msg" || fail "missing file: $rc $msg"
# the orbit deadband must stay below the orbit tolerance (the loop stops inside the band)
expect2 '[fw]\norbit_tol_deg = 0.2\n' 'bad\.ini: the parameters are inconsistent: check fails on orbit_deadband_deg'
printf '[fw]\norbit_tol_deg = 0.2\norbit_deadband_deg = 0.05\n' >"$W/f.ini"
"$FW" -c "$W/f.ini" --print-ini >"$W/f.out"
grep -Eq '^orbit_deadband_deg += 0\.05' "$W/f.out" || fail "tol 0.2 + deadband 0.05 refused"
# --blackbox: an unwritable file fails at start (exit 1, named), before the bus is opened
set +e; msg=$("$FW" --blackbox "$W/no/such/dir/bb.log" 2>&1); rc=$?; set -e
[ $rc -eq 1 ] && grep -q -- "--blackbox: .*bb.log" <<<"$msg" || fail "--blackbox bad path: $rc $msg"
echo "ok: all vp-fw INI cases"
