#!/bin/bash
# The scenario of vcan_start_step_orbit.log.xz: vp-fw (--blackbox fw.log) and vp-plant in
# lockstep over vcan0, START 15 Hz, gamma 20, SDO phase_kp=900, orbit zeta 30, STOP.
# usage: tools/vcan-run -- tests/data/record_vcan.sh build/hil/bin [OUT_DIR]

B=${1:?usage: record_vcan.sh BIN_DIR (run inside tools/vcan-run)}
cd "${2:-.}"
$B/vp-fw -i vcan0 --blackbox fw.log --summary fw.json 2>fw.err &
FW=$!
for _ in $(seq 1 100); do grep -q listening fw.err 2>/dev/null && break; sleep 0.05; done
$B/vp-plant -i vcan0 --summary plant.json -q 2>plant.err &
PL=$!
sleep 0.5
$B/vpctl start 15 0
$B/vpctl -t 30 wait locked 0.5
$B/vpctl gamma 20
$B/vpctl -t 30 wait locked 0.5 20
$B/vpctl set phase_kp 900
$B/vpctl orbit 30
$B/vpctl -t 60 wait orbit
$B/vpctl stop
sleep 1
kill -TERM $PL; wait $PL || true
kill -TERM $FW; wait $FW || true
cat fw.json plant.json
