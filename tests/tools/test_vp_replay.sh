#!/usr/bin/env bash
# vp-replay against a real recording: a lockstep run of plant + controller (vp-loop, the same
# node and host code as vp-plant + vp-fw over vcan) replays bit for bit; other gains replay
# as "different", with the size of the change; a damaged log is an error naming the line.
# usage: test_vp_replay.sh BIN_DIR
set -euo pipefail
BIN=$1
W=$(mktemp -d); trap 'rm -rf "$W"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
"$BIN/vp-loop" -n 3000 --autostart 15,0 --log "$W/run.log" --summary "$W/loop.json"
# 1. the same controller on the same frames sends the same frames
out=$("$BIN/vp-replay" --autostart 15,0 -o "$W/replay.log" "$W/run.log") || fail "replay not identical: $out"
echo "$out"
grep -q ": identical$" <<<"$out" || fail "no 'identical': $out"
n=$(grep -c ' 182#' "$W/run.log"); [ "$n" -ge 2900 ] || fail "only $n TORQUE frames recorded"
cmp <(grep ' 182#' "$W/run.log") <(grep ' 182#' "$W/replay.log") || fail "-o log differs in TORQUE"
# 2. other gains: different, exit 1, with the torque change
set +e; out=$("$BIN/vp-replay" --autostart 15,0 --set phase_kp=600 "$W/run.log"); rc=$?; set -e
echo "$out"
[ $rc -eq 1 ] || fail "exit $rc with phase_kp=600 (want 1)"
grep -Eq "DIFFERENT \([1-9][0-9]* TORQUE frames differ, by up to [0-9.]+ N m\)" <<<"$out" || fail "no difference summary: $out"
grep -q "first difference, line" <<<"$out" || fail "no first difference: $out"
# 3. without the recorded start: the controller stays idle, different
set +e; "$BIN/vp-replay" -q "$W/run.log"; rc=$?; set -e
[ $rc -eq 1 ] || fail "exit $rc without --autostart (want 1)"
# 4. bad input: a damaged line (named), a missing file, a bad parameter -> exit 2
head -n 100 "$W/run.log" >"$W/bad.log"; echo "(0000000000.100000) vcan0 18Z#00" >>"$W/bad.log"
set +e; msg=$("$BIN/vp-replay" "$W/bad.log" 2>&1); rc=$?; set -e
[ $rc -eq 2 ] && grep -q "bad.log:101: not a candump -l line" <<<"$msg" || fail "damaged line: $rc $msg"
# binary bytes in a line are quoted, never echoed raw (issue 11); a NUL byte is an error too;
# a directory is not a log
printf '(0000000000.100000) vcan0 080#\x1b[2J\xff\x01\n' >"$W/bin.log"
set +e; msg=$("$BIN/vp-replay" "$W/bin.log" 2>&1); rc=$?; set -e
[ $rc -eq 2 ] && grep -qF 'bin.log:1: not a candump -l line: (0000000000.100000) vcan0 080#\x1B[2J\xFF\x01' <<<"$msg" ||
  fail "binary line: $rc $msg"
! LC_ALL=C grep -q '[^[:print:]]' <<<"$msg" || fail "raw bytes in the message: $msg"
printf '(0000000000.100000) vcan0 080#0\0000\n' >"$W/nul.log"
set +e; msg=$("$BIN/vp-replay" "$W/nul.log" 2>&1); rc=$?; set -e
[ $rc -eq 2 ] && grep -q 'nul.log:1: NUL byte in a text line' <<<"$msg" || fail "NUL byte: $rc $msg"
set +e; msg=$("$BIN/vp-replay" "$W" 2>&1); rc=$?; set -e
[ $rc -eq 2 ] && grep -q "Is a directory" <<<"$msg" || fail "directory: $rc $msg"
set +e; msg=$("$BIN/vp-replay" "$W/none.log" 2>&1); rc=$?; set -e
[ $rc -eq 2 ] && grep -q "none.log: No such file" <<<"$msg" || fail "missing file: $rc $msg"
set +e; msg=$("$BIN/vp-replay" --set phase_kp=-1 "$W/run.log" 2>&1); rc=$?; set -e
[ $rc -eq 2 ] || fail "bad parameter: $rc $msg"
set +e; msg=$("$BIN/vp-replay" 2>&1); rc=$?; set -e
[ $rc -eq 2 ] && grep -q "one LOG file expected" <<<"$msg" || fail "no log: $rc $msg"
echo "ok: vp-replay"
