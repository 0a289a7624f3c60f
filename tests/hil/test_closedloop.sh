#!/usr/bin/env bash
# Closed loop over vcan0, lockstep, default plant with real drives: spin-up from
# rest to 15 Hz and lock gamma = 0; gamma steps -90 -> +90 -> 0; each lock
# reached and held (from the controller's STATUS, with vpctl as the tool); then
# the orbit mode: aspect angle zeta = atan2(Y, X) = 30 deg reached (checked on
# the plant's true x1, y1), and back to the phase mode.
# usage: test_closedloop.sh BIN_DIR   (inside tools/vcan-run)
set -euo pipefail
BIN=$1
. "$(dirname "$0")/lib.sh"
W=$(mktemp -d /tmp/vp-cl.XXXXXX)
trap 'kill -TERM ${PL_PID:-} ${FW_PID:-} 2>/dev/null || true; rm -rf "$W"' EXIT
TOL=${TOL:-0.5}

start_fw "$W" -i vcan0 --summary "$W/fw.json"
start_plant "$W" --csv "$W/run.csv" --csv-every 2 --summary "$W/plant.json" -q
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
# orbit mode: the firmware corrects gamma from its accelerometer orbit estimate
CTL orbit 30
CTL -t 120 wait orbit 1 || fail "orbit zeta 30 not reached and held"
line=$(CTL status -n 8 | tail -n 1)   # STATUS at 50 Hz, LOOP and ORBIT at 10 Hz
grep -q "mode=orbit orbit=reached" <<<"$line" || fail "orbit mode not reported: $line"
gref=$(sed -n 's/.* gamma_ref=\([-0-9.]*\) deg.*/\1/p' <<<"$line")
awk -v g="$gref" 'BEGIN { exit !(g > 27 && g < 33) }' || fail "orbit mode gamma $gref (want about 30 on the symmetric plant)"
# the truth: fundamental of the plant's x1, y1 over its last 1 s (lock-in at phi3, Hann window)
sleep 0.5
zt=$(tail -n 501 "$W/run.csv" | awk -F, 'NF == 14 && $1 != "" { n++; p[n] = $3; x[n] = $12; y[n] = $13 }
     END { if (n < 400) exit 1
           for (i = 1; i <= n; i++) { w = 1 - cos(6.283185307 * (i - 0.5) / n); c = w * cos(p[i]); s = w * sin(p[i])
             xr += x[i] * c; xi -= x[i] * s; yr += y[i] * c; yi -= y[i] * s }
           printf "%.3f", atan2(sqrt(yr*yr + yi*yi), sqrt(xr*xr + xi*xi)) * 57.2957795 }') \
  || fail "no plant trace for the orbit check"
awk -v z="$zt" 'BEGIN { exit !(z > 29 && z < 31) }' || fail "true zeta $zt deg (want 30 +- 1)"
ok "orbit mode: zeta 30 reached (gamma $gref deg, true zeta $zt deg)"
CTL gamma 0
CTL -t 60 wait locked "$TOL" 0 1 || fail "phase mode gamma 0 not back"
line=$(CTL status -n 8 | tail -n 1); grep -q "mode=orbit" <<<"$line" && fail "still in orbit mode: $line"
ok "back to the phase mode, gamma 0"
CTL stop
CTL -t 60 wait idle || fail "stop did not reach idle"
ok "stop -> idle"
stop_pid $PL_PID; stop_pid $FW_PID
cat "$W/plant.json" "$W/fw.json"
[ "$(json "$W/plant.json" lockstep_timeouts)" = 0 ] || fail "lockstep timeouts during the run"
[ "$(json "$W/fw.json" rx_rejected)" = 0 ] || fail "firmware rejected frames"
