#!/usr/bin/env bash
# Tuned gains on the bus (issue 15): a small vp-tune search (Latin hypercube over the phase
# loop's kp and kd, a two-plant family of rotor inertia and torque lag) writes its best gains as
# a controller INI; vp-fw loads it (--config) and, against a plant of that family over vcan0 in
# lockstep, spins up, locks at gamma 0 and follows a 90 deg step; the plant's truth is checked.
# usage (inside tools/vcan-run): test_tuned.sh BIN_DIR
set -euo pipefail
BIN=$1
. "$(dirname "$0")/lib.sh"
W=$(mktemp -d); trap 'stop_pid "${PL_PID:-}"; stop_pid "${FW_PID:-}"; rm -rf "$W"' EXIT
cat >"$W/fam.ini" <<'INI'
[run]
duration = 4
seeds = 1
[vary]
drive.J = 0.04,0.065
drive.lag_ms = 1,2
[command]
start = 0, 15, 0
gamma = 2.5, 90
[search]
method = lhs
gain = phase_kp, 400, 2500
gain = phase_kd, 6, 24
samples = 4
INI
"$BIN/vp-tune" -q -j 1 -o "$W/fam.csv" -s "$W/fam.json" -i "$W/best.ini" "$W/fam.ini" \
  || fail "vp-tune search: exit $?"
grep -q '^phase_kp' "$W/best.ini" || fail "best.ini has no phase_kp: $(cat "$W/best.ini")"
ok "search: $(grep -c ',ok,' "$W/fam.csv") runs; best: $(grep -E '^phase_k[pd]' "$W/best.ini" | tr '\n' ' ')"

start_fw "$W" -i vcan0 -q --config "$W/best.ini"
start_plant "$W" -q -s drive.J=0.065 -s drive.lag_ms=2 --summary "$W/plant.json"
CTL wait idle >/dev/null || fail "controller not idle after boot"
CTL -t 5 start 15 0 >/dev/null || fail "START with the tuned gains"
CTL -t 60 wait locked 0.5 0 1 >/dev/null || fail "no lock at 15 Hz with the tuned gains"
CTL -t 5 gamma 90 >/dev/null || fail "gamma 90"
CTL -t 30 wait locked 0.5 90 1 >/dev/null || fail "gamma 90 not reached with the tuned gains"
ok "tuned gains over vcan: locked, gamma 0 then 90"
CTL -t 5 stop >/dev/null || true
CTL -t 30 wait idle >/dev/null || true
stop_pid "$PL_PID"; PL_PID=
g=$(sed -n 's/.*"gamma_true_deg":\(-\{0,1\}[0-9.]*\).*/\1/p' "$W/plant.json")
[ -n "$g" ] || fail "no gamma_true_deg in the plant's summary: $(cat "$W/plant.json")"
grep -q '"rx_rejected":0,' "$W/plant.json" || fail "the plant rejected frames of a clean run: $(cat "$W/plant.json")"
ok "plant: no frame rejected, gamma_true at the end $g deg"
