#!/usr/bin/env bash
# Closed loop over vcan0, lockstep, default plant with real drives: spin-up from
# rest to 15 Hz and lock gamma = 0; gamma steps -90 -> +90 -> 0; each lock
# reached and held (from the controller's STATUS, with vpctl as the tool).
# usage: test_closedloop.sh BIN_DIR   (inside tools/vcan-run)
set -euo pipefail
BIN=$1
. "$(dirname "$0")/lib.sh"
W=$(mktemp -d /tmp/vp-cl.XXXXXX)
trap 'kill -TERM ${PL_PID:-} ${FW_PID:-} 2>/dev/null || true; rm -rf "$W"' EXIT
TOL=${TOL:-0.5}

start_fw "$W" -i vcan0 --summary "$W/fw.json"
start_plant "$W" --csv "$W/run.csv" --csv-every 10 --summary "$W/plant.json" -q
CTL wait idle || fail "controller not idle after boot"
line=$(CTL status -n 1); grep -q "drives=off" <<<"$line" || fail "drives on before start: $line"

CTL start 15 0
CTL -t 60 wait locked "$TOL" 0 2 || fail "no lock at 15 Hz, gamma 0"
line=$(CTL status -n 1); grep -Eq "omega=9[345]\.[0-9]+ rad/s" <<<"$line" || fail "not at 15 Hz: $line"
ok "spin-up from rest to 15 Hz, gamma 0 locked and held"
for g in -90 90 0; do
  CTL gamma "$g"
  CTL -t 60 wait locked "$TOL" "$g" || fail "gamma $g not reached"
  sleep 0.5   # settle, then it must stay inside the band
  CTL -t 10 wait locked "$TOL" "$g" 2 || fail "gamma $g not held"
  ok "gamma $g reached and held within $TOL deg"
done
CTL stop
CTL -t 60 wait idle || fail "stop did not reach idle"
ok "stop -> idle"
stop_pid $PL_PID; stop_pid $FW_PID
cat "$W/plant.json" "$W/fw.json"
[ "$(json "$W/plant.json" lockstep_timeouts)" = 0 ] || fail "lockstep timeouts during the run"
[ "$(json "$W/fw.json" rx_rejected)" = 0 ] || fail "firmware rejected frames"
