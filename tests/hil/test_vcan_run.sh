#!/usr/bin/env bash
# Tests for tools/vcan-run. Usage: test_vcan_run.sh [path/to/vcan-run]
# Each check reports ok/FAIL; the script exits non-zero if any check failed.
set -u

VR=${1:-$(cd "$(dirname "$0")/../.." && pwd)/tools/vcan-run}
[ -x "$VR" ] || { echo "FAIL: $VR is not executable"; exit 1; }
VR=$(cd "$(dirname "$VR")" && pwd)/$(basename "$VR")

W=$(mktemp -d "${TMPDIR:-/tmp}/test_vcan_run.XXXXXX")
trap 'rm -rf "$W"' EXIT
cd "$W" || exit 1

fails=0
n=0
ok() { n=$((n + 1)); echo "ok $n - $1"; }
fail() { n=$((n + 1)); fails=$((fails + 1)); echo "FAIL $n - $1"; shift; for l in "$@"; do echo "    $l"; done; }
ms() { local t; t=$(date +%s%N); echo $((t / 1000000)); }

echo "# vcan-run: $VR"
"$VR" --check || { echo "FAIL: vcan-run --check: vcan cannot be provided here"; exit 1; }
"$VR" --help | grep -q -- '--check' && ok "--help documents options" || fail "--help documents options"

# 1. one run (timed): its exit status, stdout byte-exact (no CR added) and stderr kept apart,
#    vcan0 up, the caller's working directory and environment (on stderr: stdout stays exact)
t0=$(ms)
VCAN_RUN_TEST_VAR='a b$c"d' "$VR" -- sh -c 'printf "line1\nline2\n"; echo "to-stderr" >&2
  ip link show vcan0 >&2; pwd >&2; printf "%s\n" "$VCAN_RUN_TEST_VAR" >&2; printf "no-newline"
  exit 3' >"$W/o" 2>"$W/e"
rc=$?
echo "# one run takes $(($(ms) - t0)) ms"
[ $rc = 3 ] && ok "exit status 3 is passed through" || fail "exit status 3 is passed through (got $rc)" "$(cat "$W/e")"
if [ "$(od -An -c "$W/o" | tr -d ' \n')" = 'line1\nline2\nno-newline' ]; then
  ok "stdout passthrough is byte-exact"
else
  fail "stdout passthrough is byte-exact" "stdout: $(od -An -c "$W/o" | tr -d '\n')"
fi
grep -qx 'to-stderr' "$W/e" && ! grep -q 'to-stderr' "$W/o" && ok "stderr passthrough (separate from stdout)" ||
  fail "stderr passthrough (separate from stdout)" "stderr: $(cat "$W/e")"
grep -q 'vcan0:.*[<,]UP[,>]' "$W/e" && ok "vcan0 exists and is up" || fail "vcan0 exists and is up" "$(cat "$W/e")"
grep -qxF "$(pwd -P)" "$W/e" && ok "same working directory" || fail "same working directory" "$(cat "$W/e")"
grep -qxF 'a b$c"d' "$W/e" && ok "environment passed unchanged" || fail "environment passed unchanged" "$(cat "$W/e")"

# 2. exit status 0, larger output arrives complete, and the caller's stdout (a pipe here) is left
#    blocking (UML sets O_NONBLOCK on descriptors it is given)
{ "$VR" -- seq 1 20000 2>"$W/e"; echo "$?" >"$W/rc"
  if [ -x /usr/bin/python3 ]; then
    /usr/bin/python3 -c 'import fcntl,os; print("nonblock" if fcntl.fcntl(1, fcntl.F_GETFL) & os.O_NONBLOCK else "blocking")'
  fi; } | cat >"$W/o"
rc=$(cat "$W/rc")
[ "$rc" = 0 ] && ok "exit status 0" || fail "exit status 0 (got $rc)" "$(cat "$W/e")"
if [ "$(head -n 20000 "$W/o" | wc -l)" = 20000 ] && [ "$(sed -n 20000p "$W/o")" = 20000 ]; then
  ok "20000 lines of stdout arrive complete"
else
  fail "20000 lines of stdout arrive complete ($(wc -l <"$W/o") lines)"
fi
if [ -x /usr/bin/python3 ]; then
  [ "$(tail -n 1 "$W/o")" = blocking ] && ok "caller's stdout stays blocking" ||
    fail "caller's stdout stays blocking" "$(tail -n 1 "$W/o")"
fi

# 3. timeout -> 124, bounded time, message
t0=$(ms)
"$VR" -t 2 -- sleep 100 >"$W/o" 2>"$W/e"
rc=$?
dt=$(($(ms) - t0))
if [ $rc = 124 ] && [ $dt -lt 30000 ] && grep -q 'vcan-run: timeout after 2 s' "$W/e"; then
  ok "timeout -> 124 after $dt ms"
else
  fail "timeout -> 124 (rc $rc after $dt ms)" "$(cat "$W/e")"
fi

# 4. missing command -> non-zero with a message
"$VR" -- /nonexistent/vcan-run-no-such-command >"$W/o" 2>"$W/e"
rc=$?
if [ $rc != 0 ] && grep -q 'no-such-command' "$W/e"; then ok "missing command -> $rc with message"; else fail "missing command (rc $rc)" "$(cat "$W/e")"; fi

# 5. a raw CAN frame round trip with can-utils (cansend -> candump) on each of two interfaces,
#    frames staying on their own interface (candump needs a moment to bind: resend until both
#    have received one frame)
cat >"$W/two.sh" <<'EOF'
#!/bin/sh
ip link show vcan0 >/dev/null && ip link show vcan1 >/dev/null || exit 7
candump -n1 -L vcan0 >dump0.txt &
p0=$!
candump -n1 -L vcan1 >dump1.txt &
p1=$!
i=0
while [ $i -lt 50 ] && { kill -0 $p0 2>/dev/null || kill -0 $p1 2>/dev/null; }; do
  cansend vcan0 123#DEADBEEF && cansend vcan1 201#11 || exit 9
  sleep 0.1
  i=$((i + 1))
done
wait $p0 && wait $p1
EOF
chmod +x "$W/two.sh"
"$VR" -t 60 -i vcan0,vcan1 ./two.sh >"$W/o" 2>"$W/e"
rc=$?
if [ $rc = 0 ] && grep -q 'vcan0 123#DEADBEEF' "$W/dump0.txt" 2>/dev/null; then
  ok "CAN frame round trip (cansend -> candump)"
else
  fail "CAN frame round trip (rc $rc)" "dump0: $(cat "$W/dump0.txt" 2>/dev/null)" "$(cat "$W/o" "$W/e")"
fi
if [ $rc = 0 ] && grep -q 'vcan1 201#11' "$W/dump1.txt" 2>/dev/null && ! grep -q '123#' "$W/dump1.txt" &&
   ! grep -q '201#' "$W/dump0.txt"; then
  ok "two interfaces (-i vcan0,vcan1), frames on their own"
else
  fail "two interfaces (rc $rc)" "dump0: $(cat "$W/dump0.txt" 2>/dev/null)" "dump1: $(cat "$W/dump1.txt" 2>/dev/null)" "$(cat "$W/o" "$W/e")"
fi

# 6. usage errors exit 2 with one line, before anything is started
"$VR" -i 'bad name!' true >/dev/null 2>"$W/e"; rc=$?
[ $rc = 2 ] && [ "$(wc -l <"$W/e")" = 1 ] && ok "bad interface name -> 2, one line" \
  || fail "bad interface name -> 2, one line (got $rc)" "$(cat "$W/e")"
"$VR" --rt 0 true >/dev/null 2>"$W/e"; rc=$?
[ $rc = 2 ] && grep -q -- '--rt: priority 1-99' "$W/e" && ok "--rt 0 -> 2" \
  || fail "--rt 0 -> 2 (got $rc)" "$(cat "$W/e")"
# --rt: COMMAND (in UML mode the UML kernel's host processes) runs SCHED_FIFO where permitted
if chrt -f 10 true 2>/dev/null; then
  "$VR" --rt 10 -- sleep 8 >/dev/null 2>&1 &
  vr=$!
  pol=""
  for _ in $(seq 1 30); do
    sleep 0.5
    # UML mode: the kernel's host processes (their umid names vcan-run's pid); host mode: children
    for c in $(pgrep -f "umid=vcan-run-[A-Za-z0-9]*-$vr( |\$)") $(pgrep -P "$vr" -x sleep); do
      pol+=$(chrt -p "$c" 2>/dev/null) # one gone between pgrep and chrt: the next round
    done
    [ -z "$pol" ] || break
  done
  wait "$vr" || true
  grep -q "SCHED_FIFO" <<<"$pol" && ok "--rt 10: the command runs SCHED_FIFO" \
    || fail "--rt 10: the command runs SCHED_FIFO" "${pol:-no child of vcan-run found}"
fi

# 7. two runs in parallel do not collide
"$VR" -- sh -c 'exit 5' & p1=$!
"$VR" -- sh -c 'exit 6' & p2=$!
wait $p1; r1=$?; wait $p2; r2=$?
[ $r1 = 5 ] && [ $r2 = 6 ] && ok "parallel runs" || fail "parallel runs (got $r1 $r2)"

# 8. vcan-run killed with SIGKILL leaves no UML kernel behind (UML mode only)
if "$VR" --check 2>/dev/null | grep -q 'User-Mode Linux'; then
  "$VR" -t 0 -- sleep 100 >/dev/null 2>&1 &
  vp=$!
  for _ in $(seq 1 100); do
    ps -e -o args | grep -q "[u]mid=vcan-run-.*-$vp " && break
    sleep 0.1
  done
  kill -KILL $vp
  wait $vp 2>/dev/null
  left=1
  for _ in $(seq 1 50); do
    ps -e -o args | grep -q "[u]mid=vcan-run-.*-$vp " || { left=0; break; }
    sleep 0.1
  done
  [ $left = 0 ] && ok "SIGKILLed vcan-run leaves no UML processes" ||
    fail "SIGKILLed vcan-run leaves no UML processes" "$(ps -e -o pid,args | grep "[u]mid=vcan-run-.*-$vp ")"
fi

# 9. host mode, exercised where the kernel has CAN: inside vcan-run itself
#     (in UML mode the inner vcan-run sees a kernel with CAN and uses it)
"$VR" -t 120 -- "$VR" -v -i vcan0,vcan7,vxa:vxb -t 30 -- sh -c 'ip -br link; exit 4' >"$W/o" 2>"$W/e"
rc=$?
if [ $rc = 4 ] && grep -q 'mode: host kernel' "$W/e" && grep -q '^vcan7 .*UP' "$W/o" && grep -q '^vxa@vxb .*UP' "$W/o"; then
  ok "host mode: creates vcan7 and a vxcan pair, passes status 4"
else
  fail "host mode (rc $rc)" "$(cat "$W/o" "$W/e")"
fi
"$VR" -t 120 -- setpriv --reuid=65534 --regid=65534 --clear-groups "$VR" -i vcan9 true >"$W/o" 2>"$W/e"
rc=$?
if [ $rc = 125 ] && grep -q 'cannot create vcan9: need CAP_NET_ADMIN' "$W/e"; then
  ok "host mode without CAP_NET_ADMIN -> 125 with message"
else
  fail "host mode without CAP_NET_ADMIN (rc $rc)" "$(cat "$W/e")"
fi

# bus impairment: --netem on vcan (echo=1), 30 % loss of 1000 frames; --tc alone lets COMMAND add it
out=$("$VR" --netem 'loss 30%' -- sh -c 'cangen vcan0 -g 1 -n 1000 & candump -n 1000 -T 3000 vcan0 | wc -l; wait' 2>&1)
if [[ $out =~ ^[0-9]+$ ]] && [ "$out" -ge 600 ] && [ "$out" -le 780 ]; then
  ok "--netem 'loss 30%': $out of 1000 frames arrived"
else
  fail "--netem 'loss 30%'" "$out"
fi
out=$("$VR" --tc -- sh -c 'tc qdisc add dev vcan0 root netem loss 100% && cangen vcan0 -g 1 -n 100 & candump -n 100 -T 1500 vcan0 | wc -l; wait' 2>&1)
[ "$out" = 0 ] && ok "--tc: COMMAND adds netem itself (100% loss: 0 of 100 arrived)" || fail "--tc: netem added inside" "$out"
"$VR" --netem 'loss; rm' -- true >"$W/o" 2>"$W/e"; rc=$?
[ $rc = 2 ] && grep -q 'unexpected characters' "$W/e" && ok "--netem with shell characters refused" || fail "--netem bad args (rc $rc)" "$(cat "$W/e")"

# interactive: -I gives COMMAND the terminal (a shell with vcan0 up), driven through tmux
if command -v tmux >/dev/null; then
  sock="$W/tmux.sock"
  tmux -S "$sock" new-session -d -x 120 -y 20 \
    "$VR -I -- bash --norc --noprofile -i; echo VCAN_RUN_EXIT=\$?; sleep 60"
  for _ in $(seq 1 300); do tmux -S "$sock" capture-pane -p | grep -q 'bash-' && break; sleep 0.1; done
  tmux -S "$sock" send-keys 'ip -br link show vcan0; echo MARK$((40+2))' Enter
  for _ in $(seq 1 100); do tmux -S "$sock" capture-pane -p | grep -q '^MARK42' && break; sleep 0.1; done
  tmux -S "$sock" send-keys 'exit 5' Enter
  for _ in $(seq 1 200); do tmux -S "$sock" capture-pane -p | grep -q 'VCAN_RUN_EXIT=' && break; sleep 0.1; done
  pane=$(tmux -S "$sock" capture-pane -p)
  tmux -S "$sock" kill-server 2>/dev/null
  if grep -q '^vcan0 .*UP' <<<"$pane" && grep -q '^MARK42' <<<"$pane" && grep -q 'VCAN_RUN_EXIT=5' <<<"$pane"; then
    ok "-I: an interactive shell with vcan0 up, its exit status passed through"
  else
    fail "-I: interactive shell" "$pane"
  fi
  "$VR" -I -- true </dev/null >"$W/o" 2>"$W/e"
  rc=$?
  [ $rc = 125 ] && grep -q 'not a terminal' "$W/e" && ok "-I without a terminal -> 125 with message" ||
    fail "-I without a terminal (rc $rc)" "$(cat "$W/e")"
else
  echo "# tmux not installed: -I not tested"
fi

echo "# $((n - fails))/$n passed"
[ $fails = 0 ]
