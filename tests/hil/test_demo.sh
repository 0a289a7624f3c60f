#!/usr/bin/env bash
# The demo as a user runs it (tools/demo --bin: no install, no build), on the host: every step
# reached (8 table rows), the controller IDLE without fault at the end, 0 lockstep timeouts and
# 0 ticks without torque after the spin-up, the figures made (fig2 and steps, PNG and SVG; plotted
# after the sandbox has returned). test-all --load runs it beside stress-ng (label "demo").
# usage: test_demo.sh BIN_DIR SOURCE_DIR
set -euo pipefail
BIN=$1 SRC=$2
. "$SRC/tests/hil/lib.sh"
W=$(mktemp -d /tmp/vp-demo-test.XXXXXX)
trap 'rm -rf "$W"' EXIT
t0=$(date +%s)
if ! "$SRC/tools/demo" --bin "$BIN" --out "$W" >"$W/demo.out" 2>"$W/demo.err"; then
  cat "$W/demo.out" "$W/demo.err" >&2
  for f in fw.err plant.err; do echo "--- $f:" >&2; tail -n 5 "$W/$f" >&2 || true; done
  fail "tools/demo failed"
fi
t1=$(date +%s)
cat "$W/demo.out"
rows=$(grep -cE '^(spin-up|gamma|orbit) ' "$W/demo.out" || true)
[ "$rows" -eq 8 ] || fail "$rows table rows, 8 expected"
p=$W/plant.json f=$W/fw.json
[ "$(json "$p" lockstep_timeouts)" = 0 ] || fail "plant: $(json "$p" lockstep_timeouts) lockstep timeouts"
[ "$(json "$p" wdg_trips)" = 0 ] || fail "plant: $(json "$p" wdg_trips) watchdog trips"
[ "$(json "$f" state)" = IDLE ] && [ "$(json "$f" fault)" = NONE ] ||
  fail "controller ended in $(json "$f" state)/$(json "$f" fault)"
[ "$(json "$f" peer_losses)" = 0 ] || fail "controller: $(json "$f" peer_losses) peer losses"
for fig in fig2.png fig2.svg steps.png steps.svg; do
  [ -s "$W/$fig" ] || { cat "$W/demo.err" >&2; fail "no $fig"; }
done
grep -q '^figures: ' "$W/demo.out" || fail "no 'figures:' line"
[ ! -s "$W/demo.err" ] || { cat "$W/demo.err" >&2; fail "the demo wrote to stderr"; }
ok "demo in $((t1 - t0)) s: 8 steps reached, IDLE/NONE, 0 lockstep timeouts, 4 figures"
