#!/usr/bin/env bash
# Inside tools/vcan-run -S PTY (the image's USART1 pty as /dev/ttyS1): slcand gives slcan0,
# the plant runs on slcan0 in lockstep with the image, vpctl commands START 15 Hz, gamma 0,
# then gamma 30 (each given 20 s: the emulated MCU on a loaded host announces its freshness
# value late). The plant stops after DURATION simulated seconds.
# usage: closedloop_inner.sh BIN_DIR WORK_DIR DURATION_S
set -euo pipefail
BIN=$1 W=$2 DUR=$3
fail() {
  echo "FAIL: $*" >&2
  [ -s "$W/plant.err" ] && tail -20 "$W/plant.err" | sed "s/^/plant: /" >&2
  exit 1
}
ok() { echo "ok: $*"; }
CTL() { "$BIN/vpctl" -i slcan0 "$@"; }
slcand -o -c -s8 "$VCAN_RUN_SERIAL" slcan0 || fail "slcand on $VCAN_RUN_SERIAL"
for _ in $(seq 1 100); do ip link show slcan0 >/dev/null 2>&1 && break; sleep 0.05; done
ip link set slcan0 up || fail "slcan0 did not come up"
# 0.2 % of the plant's frames lost on slcan0 (netem, vcan-run --tc): the re-ask is exercised
# every run (about 20 of 11000 frames), not only when the loaded host damages one
tc qdisc add dev slcan0 root netem loss "${LOSS:-0.2%}" || fail "netem loss on slcan0"
# lockstep; the serial link makes a tick ~5-10 ms, so the plant waits generously. The link can
# lose or damage a frame on a loaded host (a TORQUE that failed its CRC, seen 3 runs in 8 beside
# stress-ng, and once in CI): after 1 s without an answer the plant sends the tick's frames
# again and the image answers from its last step (--reask-ms), instead of a lost peer and
# DRIVE_WDG
"$BIN/vp-plant" -i slcan0 -d "$DUR" --lockstep-timeout 5000 --reask-ms 1000 --csv "$W/run.csv" --csv-every 2 \
  --summary "$W/plant.json" -q 2>"$W/plant.err" &
PL=$!
CTL -t 60 wait idle || fail "the image did not report IDLE over slcan0"
ok "image IDLE over QEMU USART - pty - slcan0"
CTL -t 20 start 15 0 || fail "START not applied"
CTL -t 240 wait locked 0.5 0 || fail "no lock at 15 Hz, gamma 0"
ok "spin-up to 15 Hz, gamma 0 locked"
CTL -t 20 gamma 30 || fail "gamma 30 not applied"
CTL -t 120 wait locked 0.5 30 || fail "gamma 30 not reached"
ok "gamma step 0 -> 30 locked"
wait "$PL" || fail "vp-plant failed: $(cat "$W/plant.err")"
cat "$W/plant.json"
kill "$(pidof slcand)" 2>/dev/null || true
