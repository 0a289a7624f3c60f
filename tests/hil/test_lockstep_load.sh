#!/usr/bin/env bash
# Exact lockstep under load: three lockstep runs over vcan at once, each in its own sandbox
# (tools/vcan-run; as parallel CI jobs), beside host CPU and memory hogs (stress-ng --cpu 4
# --vm 2 --vm-bytes 256M). Each run must have 0 lockstep timeouts and its plant log byte-
# identical to the in-memory run (test_lockstep.sh checks that inside each sandbox); the three
# logs are identical to each other and to a vp-loop run on the host. Runs on the host.
# usage: test_lockstep_load.sh BIN_DIR SOURCE_DIR   env: TICKS (4500), RUNS (3)
set -euo pipefail
BIN=$1 SRC=$2
TICKS=${TICKS:-4500} RUNS=${RUNS:-3}
. "$SRC/tests/hil/lib.sh"
command -v stress-ng >/dev/null || fail "stress-ng not installed (tools/install-deps)"
W=$(mktemp -d /tmp/vp-load.XXXXXX)
HOG=
cleanup() { [ -z "$HOG" ] || { kill "$HOG" 2>/dev/null || true; wait "$HOG" 2>/dev/null || true; }; rm -rf "$W"; }
trap cleanup EXIT
stress-ng --cpu 4 --vm 2 --vm-bytes 256M --timeout 900s --quiet &
HOG=$!
sleep 2
kill -0 "$HOG" 2>/dev/null || fail "stress-ng did not start"
t0=$(date +%s)
pids=()
for i in $(seq 1 "$RUNS"); do
  KEEP=$W/run$i TICKS=$TICKS "$SRC/tools/vcan-run" -i vcan0 -t 600 -- \
    "$SRC/tests/hil/test_lockstep.sh" "$BIN" >"$W/run$i.out" 2>&1 &
  pids+=($!)
done
rc=0
for i in $(seq 1 "$RUNS"); do
  if ! wait "${pids[$((i - 1))]}"; then
    echo "--- run $i:" >&2; tail -n 30 "$W/run$i.out" >&2
    rc=1
  fi
done
t1=$(date +%s)
"$BIN/vp-loop" -n "$TICKS" --autostart 15,0 -l "$W/host.log" >/dev/null
for i in $(seq 1 "$RUNS"); do
  p=$W/run$i/plant.json f=$W/run$i/fw.json
  [ -s "$p" ] || { echo "run $i: no summary" >&2; rc=1; continue; }
  echo "run $i: lockstep_timeouts=$(json "$p" lockstep_timeouts) ticks_without_torque=$(json "$p" ticks_without_torque)" \
    "wall_s=$(json "$p" wall_s) fw_peer_losses=$(json "$f" peer_losses) fw_idle_steps=$(json "$f" idle_steps)" \
    "fw_state=$(json "$f" state) fw_fault=$(json "$f" fault)"
  [ "$(json "$p" lockstep_timeouts)" = 0 ] || { echo "run $i: lockstep timeouts" >&2; rc=1; }
  if cmp -s "$W/run$i/vcan.log" "$W/host.log"; then
    echo "run $i: vcan log byte-identical to the in-memory run ($(sha256sum <"$W/host.log" | cut -c1-16))"
  else
    echo "run $i: vcan log differs from the in-memory run" >&2; rc=1
  fi
done
[ $rc -eq 0 ] || fail "lockstep under load"
ok "$RUNS lockstep runs of $TICKS ticks at once beside stress-ng in $((t1 - t0)) s: 0 lockstep timeouts, every log identical to the in-memory run"
