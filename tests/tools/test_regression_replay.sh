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
# else it sends must be identical.
# They were also recorded before gamma priority (issue 10), which changes what the controller
# commands on purpose: these parameters give the earlier controller back (tests/data/README.md).
# And before command freshness (issue 11): --legacy, the replayed controller speaks the protocol
# of the recording (its CMD, SDO writes and TORQUE without the freshness value), so that what it
# commands is compared bit for bit with the pre-refactor controller
NEW=(--ignore-id 0x1C2 --ignore-id 0x3C2 --ignore-id 0x4C2)
OLD=(--set gamma_priority=0 --set lock_tol_deg=0.5 --set lock_omega_tc_us=0 --set afc_mu_boost=1
     --set afc_slow_tc_us=0 --set afc_comp_spread=0
     --set stiff_factor=1 --set afc_quiet=1 --set stiff_ring_us=0 --set stiff_rollback=0
     --set stiff_backoff=0 --set soft_factor=1 --set stiff_lead=0
     --set tx_torque_first=0 --set stiff_trig_enc_deg=0 --set stiff_refill=0)
replay loop_15hz_6000.log.xz --autostart 15,0 "${NEW[@]}" "${OLD[@]}" --legacy
for f in "$DATA"/vcan_*.log.xz; do
  [ -e "$f" ] || continue
  case $(basename "$f") in
    vcan_fresh_*) replay "$(basename "$f")" ;; # recorded with freshness: token from the log
    *) replay "$(basename "$f")" "${NEW[@]}" "${OLD[@]}" --legacy ;;
  esac
done
# and the defaults of today do command something else on the same measurements
xz -dc "$DATA/loop_15hz_6000.log.xz" >"$W/run.log"
if "$BIN/vp-replay" -q --autostart 15,0 "${NEW[@]}" --legacy "$W/run.log"; then
  fail "loop_15hz_6000.log.xz: identical with the default parameters (gamma priority not in effect?)"
fi
echo "ok: the default parameters answer differently (gamma priority, lock criterion, adaptation)"
