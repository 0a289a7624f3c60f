#!/usr/bin/env bash
# Regression data (tests/data): recordings made by an earlier build replay through
# today's controller with every answer identical (vp-replay exit 0).
# usage: test_regression_replay.sh BIN_DIR DATA_DIR
set -euo pipefail
BIN=$1 DATA=$2
W=$(mktemp -d); trap 'rm -rf "$W"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
replay() { # file.log.xz, vp-replay options...
  local f=$1; shift
  xz -dc "$DATA/$f" >"$W/run.log"
  local out
  out=$("$BIN/vp-replay" "$@" "$W/run.log") || fail "$f: not identical: $out"
  grep -q ": identical$" <<<"$out" || fail "$f: no 'identical': $out"
  echo "ok: $f: $out"
}
# both were recorded before the controller answered CMDs with ACK (0x1C2) and sent the orbit
# shape (SHAPE 0x3C2, SHAPEQ 0x4C2): those frames are left out of the comparison; everything
# else it sends must be identical
NEW=(--ignore-id 0x1C2 --ignore-id 0x3C2 --ignore-id 0x4C2)
replay loop_15hz_6000.log.xz --autostart 15,0 "${NEW[@]}"
for f in "$DATA"/vcan_*.log.xz; do
  [ -e "$f" ] || continue
  replay "$(basename "$f")" "${NEW[@]}"
done
