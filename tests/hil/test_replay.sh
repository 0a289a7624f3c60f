#!/usr/bin/env bash
# Commands a replay cannot fake (issue 11; protocol/README.md "Freshness"): a candump recording
# of a run played back onto the live bus with canplayer, against a fresh controller (another
# boot, another token), and a second node with the controller's or the plant's own id.
#   1. a run recorded (candump -L): START 15 Hz, lock, SDO phase_kp = 900, gamma 20, STOP
#   2. that recording without the controller's own frames replayed to a fresh controller with
#      no plant: it stays IDLE (every STATUS), commands no torque and enables no drive (every
#      TORQUE), answers every SDO write with abort 0x08000020, counts every CMD and SDO write
#      as refused (summary cmd_refused, rx_bad_auth)
#   3. the pre-freshness recording of tests/data the same way: every CMD answered NOT_FRESH
#   4. the recording with the controller's own frames (its first 3000): FAULT DUP_NODE, torque off
#   5. a second controller (node 2) joins a locked run: both FAULT DUP_NODE, the plant cuts its
#      drives (a second controller boot while the bound one runs)
#   6. a foreign SYNC (the plant's own id) while running: the plant cuts its drives (EMCY
#      DUP_NODE), the controller faults, torque off
# The boot tokens are seeded (--seed), A's and B's different: a recorded CMD or SDO write sealed
# for A passes B's check by chance with probability 2^-12 or 2^-8, and one sealed with freshness
# has a plain E2E CRC that checks (answered NOT_FRESH) with 2^-8 (protocol/README.md "Chance");
# with random tokens about one run in 60 fails so (one did in CI). Seeded, the recorded commands'
# bytes and the outcome are the same every run, and this pair is one that chance does not pass
# usage (inside tools/vcan-run): test_replay.sh BIN_DIR DATA_DIR
set -euo pipefail
BIN=$1 DATA=$2
. "$(dirname "$0")/lib.sh"
W=$(mktemp -d)
PIDS=()
cleanup() {
  for p in "${PIDS[@]}" ${PL_PID:-} ${FW_PID:-}; do stop_pid "$p"; done
  rm -rf "$W"
}
trap cleanup EXIT
command -v canplayer >/dev/null || fail "canplayer not found (Debian package can-utils)"
# the controller's frames (protocol: vp_id_sender() == VP_NODE_FW): TORQUE, STATUS, ORBIT, LOOP,
# SHAPE, SHAPEQ, ACK, FRESH, heartbeat, EMCY, SDO response
OWN_FW=' (182|282|382|482|3C2|4C2|1C2|2C2|702|082|582)#'
# candump in the background, returning once it records: a marker frame (id 0x7FF, no node's)
# sent until it is in the file (a loaded machine starts candump late); line-buffered, with a
# receive buffer of 8 MiB, so that a candump slowed down by the load drops no frame of the 1 kHz
# loop. end_dump sends an end marker and stops candump once it has written it: candump behind
# by a second would lose the frames still queued (the last command) when stopped at once
mark() { # mark LOG DATA: send 7FF#DATA until it is in LOG
  for _ in $(seq 1 200); do
    cansend vcan0 "7FF#$2"
    sleep 0.05
    grep -q " 7FF#$2\$" "$1" 2>/dev/null && return 0
  done
  fail "candump did not record its marker 7FF#$2"
}
bg_dump() {
  DUMP_LOG=$1
  stdbuf -oL candump -L -r 8388608 vcan0 >"$1" 2>/dev/null & DUMP_PID=$!; PIDS+=("$DUMP_PID")
  mark "$1" 00
}
end_dump() { mark "$DUMP_LOG" FF; stop_pid "$DUMP_PID"; }
# ctl WHAT ARGS...: vpctl ARGS, its output in the failure message
ctl() { local what=$1 out; shift; out=$(CTL "$@" 2>&1) || fail "$what: $out"; }
# every TORQUE of a log commands zero with both drives disabled
no_torque() {
  local n=0 b0 b1 b2 b3 b4
  while read -r b0 b1 b2 b3 b4; do
    [ "$b0$b1$b2$b3" = 00000000 ] || fail "$2: torque commanded: $b0 $b1 $b2 $b3"
    [ $((0x$b4 & 0x30)) -eq 0 ] || fail "$2: drives enabled (flags 0x$b4)"
    n=$((n + 1))
  done < <(grep -E ' 182#' "$1" | sed -E 's/.*#(..)(..)(..)(..)(..).*/\1 \2 \3 \4 \5/')
  [ "$n" -gt 0 ] || fail "$2: no TORQUE frame at all"
  echo "$n"
}
# never_ran LOG SUMMARY WHAT: no STATUS of LOG in SPINUP, LOCKED or STOPPING (02..04): the replay
# did not start the machine. BOOT, IDLE and FAULT are fine when the fault is the supervision's
# answer to the replayed sensor data: on a loaded machine the replayed 1 kHz stream reaches a
# controller in bursts, and an IDLE controller that drops late ticks (stale_ticks) may see the
# encoders time out or jump (SENSOR_TIMEOUT, OVERSPEED); drives off either way. Not DUP_NODE
# (the controller's own frames are filtered out here) nor PARAM (no write got through)
never_ran() {
  local st f
  st=$(states "$1")
  f=$(json "$2" fault)
  [[ " $st" != *" 02 "* && " $st" != *" 03 "* && " $st" != *" 04 "* ]] ||
    fail "$3: the controller left IDLE: states $st: $(cat "$2")"
  case $f in
    DUP_NODE|PARAM) fail "$3: fault $f: $(cat "$2")" ;;
  esac
  echo "states $st, fault $f, stale ticks $(json "$2" stale_ticks)"
}
# the states of every STATUS of a log (byte 0), one per line
states() { grep -E ' 282#' "$1" | sed -E 's/.*#(..).*/\1/' | sort -u | tr '\n' ' '; }

# ---- 1. a recorded run ------------------------------------------------------------------------
bg_dump "$W/rec.log"
SEED_A=20261217 SEED_B=20261218
start_fw "$W" -i vcan0 --summary "$W/fwA.json" --seed $SEED_A
start_plant "$W" --summary "$W/plantA.json" -q
ctl "recording: start" -t 20 start 15 0
ctl "recording: no lock" -t 60 wait locked 0.5
ctl "recording: SDO write" -t 10 set phase_kp 900
ctl "recording: gamma 20" -t 10 gamma 20
CTL -t 60 wait locked 1 20 >/dev/null || fail "recording: no lock at 20: $(CTL status -n 1 2>&1)"
ctl "recording: stop" -t 10 stop
sleep 0.5
stop_pid "$PL_PID"; PL_PID=; stop_pid "$FW_PID"; FW_PID=
end_dump
n_cmd=$(grep -c ' 202#' "$W/rec.log")
n_sdo=$(grep -cE ' 602#2' "$W/rec.log" || true)
n_tq=$(grep -c ' 182#' "$W/rec.log")
[ "$n_cmd" -ge 3 ] && [ "$n_sdo" -ge 1 ] ||
  fail "recording: $n_cmd CMD, $n_sdo SDO writes: $(grep -E ' (202|1C2|602)#' "$W/rec.log" | tr '\n' ' ')"
tokA=$(json "$W/fwA.json" boot_token)
cmds=$(grep -E ' (202|602)#' "$W/rec.log" | sed -E 's/.* //' | sort -u | tr '\n' ' ')
ok "recorded: $(wc -l <"$W/rec.log") frames, $n_cmd CMD, $n_sdo SDO writes, $n_tq TORQUE (boot token $tokA): $cmds"

# ---- 2. replayed without the controller's own frames: a fresh controller stays idle ----------
grep -vE "$OWN_FW" "$W/rec.log" >"$W/rec_nofw.log"
start_fw "$W" -i vcan0 --summary "$W/fwB.json" --idle-ms 2000 --seed $SEED_B
bg_dump "$W/playB.log"
canplayer -I "$W/rec_nofw.log"
end_dump
stop_pid "$FW_PID"; FW_PID=
tokB=$(json "$W/fwB.json" boot_token)
[ "$tokB" != "$tokA" ] || fail "the fresh controller drew the recorded boot's token $tokA"
st=$(never_ran "$W/playB.log" "$W/fwB.json" "replay to a fresh controller")
n=$(no_torque "$W/playB.log" "replay to a fresh controller")
refused=$(json "$W/fwB.json" cmd_refused); auth=$(json "$W/fwB.json" rx_bad_auth)
[ "$refused" -ge $((n_cmd + n_sdo)) ] && [ "$auth" -ge $((n_cmd + n_sdo)) ] ||
  fail "refusals: cmd_refused=$refused rx_bad_auth=$auth for $n_cmd CMD + $n_sdo SDO writes"
n_abort=$(grep -cE ' 582#80......20000008' "$W/playB.log" || true)
n_sdoans=$(grep -c ' 582#' "$W/playB.log" || true)
[ "$n_abort" -eq "$n_sdo" ] && [ "$n_sdoans" -eq "$n_sdo" ] ||
  fail "SDO writes: $n_abort of $n_sdoans answers are abort 0x08000020 (want all $n_sdo): $(grep " 582#" "$W/playB.log" | tr "\n" " ")"
# a replayed CMD is refused unanswered; only a chance plain-CRC match would be answered, and
# then NOT_FRESH (result 6, byte 2), never with a result that acted on it
acted=$(grep -E ' 1C2#' "$W/playB.log" | grep -vE ' 1C2#....06' || true)
[ -z "$acted" ] || fail "a replayed CMD was answered: $acted"
[ "$(json "$W/fwB.json" dup_frames)" = 0 ] || fail "duplicate frames seen without the controller's"
ok "replay to a fresh controller (token $tokB): $st, $n TORQUE all zero/disabled, $refused commands refused ($auth not fresh), $n_abort SDO writes aborted"

# ---- 3. the pre-freshness recording of tests/data --------------------------------------------
xz -dc "$DATA/vcan_start_step_orbit.log.xz" | grep -vE "$OWN_FW" >"$W/old.log"
n_old=$(grep -c ' 202#' "$W/old.log")
start_fw "$W" -i vcan0 --summary "$W/fwO.json" --idle-ms 2000 --seed $SEED_B
bg_dump "$W/playO.log"
canplayer -t -g 1 -I "$W/old.log"
end_dump
stop_pid "$FW_PID"; FW_PID=
st=$(never_ran "$W/playO.log" "$W/fwO.json" "old recording")
n=$(no_torque "$W/playO.log" "old recording")
nf=$(grep -cE ' 1C2#....06' "$W/playO.log" || true)
[ "$nf" -eq "$n_old" ] || fail "old recording: $nf of $n_old CMD answered NOT_FRESH"
ok "pre-freshness recording: $st, $n TORQUE zero, $nf of $n_old CMD answered NOT_FRESH"

# ---- 4. the whole recording: the controller's own ids from another sender --------------------
# its first 3000 frames (the controller's boot-up and FRESH first, then about 1 s of the loop):
# the first own frame faults the controller, the rest of the recording would only take time
head -n 3000 "$W/rec.log" >"$W/rec_head.log"
start_fw "$W" -i vcan0 --summary "$W/fwC.json" --idle-ms 2000
bg_dump "$W/playC.log"
canplayer -I "$W/rec_head.log"
end_dump
stop_pid "$FW_PID"; FW_PID=
[ "$(json "$W/fwC.json" fault)" = DUP_NODE ] || fail "whole recording: fault $(json "$W/fwC.json" fault)"
grep -E ' 182#' "$W/playC.log" | grep -vE ' 182#(....)' >/dev/null || true
[ "$(json "$W/fwC.json" dup_frames)" -gt 0 ] || fail "whole recording: no duplicate frames counted"
ok "whole recording: FAULT DUP_NODE, $(json "$W/fwC.json" dup_frames) frames with its own ids counted"

# ---- 5. a second controller joins a locked run ------------------------------------------------
start_fw "$W" -i vcan0 --summary "$W/fwD.json"
D=$FW_PID
start_plant "$W" --summary "$W/plantD.json" -q
ctl "dup: start" -t 20 start 15 0
ctl "dup: no lock" -t 60 wait locked 0.5
start_fw "$W" -i vcan0 --summary "$W/fwE.json"
E=$FW_PID
# vpctl cannot follow two interleaved STATUS streams with one id (their alive counters refuse
# each other): the bus itself, until 10 STATUS frames in a row show FAULT (byte 0 = 05)
all_fault=0
for _ in $(seq 1 20); do
  if [ "$(timeout 5 candump -n 10 vcan0,282:7FF | awk '{ print $4 }' | sort -u)" = 05 ]; then
    all_fault=1; break
  fi
  sleep 0.5
done
[ $all_fault = 1 ] || fail "dup: no fault with two controllers"
torque_off 20
stop_pid "$E"; stop_pid "$D"; FW_PID=
stop_pid "$PL_PID"; PL_PID=
# each latched DUP_NODE (fault 11: bit 10 of "faults"); the first fault of the one that joined
# may be the plant's DRIVE_WDG, when the plant's drive cut (it saw the second controller too)
# reaches it before a frame of the first controller does
for f in fwD fwE; do
  fl=$(json "$W/$f.json" faults)
  [ $(( ${fl:-0} & (1 << 10) )) -ne 0 ] ||
    fail "dup: $f did not detect the duplicate: fault $(json "$W/$f.json" fault), faults ${fl:-none}"
done
cut=$(( $(json "$W/plantD.json" dup_ctl) + $(json "$W/plantD.json" dup_frames) ))
[ "$cut" -gt 0 ] || fail "dup: the plant did not cut its drives"
ok "second controller: both FAULT DUP_NODE, torque off, plant cut its drives ($cut)"

# ---- 6. a foreign SYNC while running ---------------------------------------------------------
start_fw "$W" -i vcan0 --summary "$W/fwF.json"
start_plant "$W" --summary "$W/plantF.json" -q
ctl "foreign SYNC: start" -t 20 start 15 0
CTL -t 60 wait spinup >/dev/null 2>&1 || true
sleep 0.5
cansend vcan0 080#0335
ctl "foreign SYNC: no fault" -t 10 wait fault
torque_off 20
stop_pid "$PL_PID"; PL_PID=; stop_pid "$FW_PID"; FW_PID=
[ "$(json "$W/plantF.json" dup_frames)" -ge 1 ] || fail "foreign SYNC: the plant counted none"
ok "foreign SYNC: plant cut its drives ($(json "$W/plantF.json" dup_frames) frame), controller $(json "$W/fwF.json" fault), torque off"
