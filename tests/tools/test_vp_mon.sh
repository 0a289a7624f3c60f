#!/usr/bin/env bash
# vp-mon on recorded logs (no CAN needed): a clean vp-loop run, then the same log damaged
# (a STATUS with a bad CRC, a SYNC repeated, a SYNC lost, a line cut short), and the
# terminal view driven through tmux.
#   --once      the text snapshot: controller LOCKED, nodes OPERATIONAL, rates as the DBC
#               says (SYNC 1000 Hz, STATUS 50 Hz), no alarm; on the damaged log each damage
#               counted where a receiver counts it, and the alarms listed
#   --json      the same as one JSON object (checked with python3's json)
#   --csv       one row per LOOP frame
#   -f          a log that grows while vp-mon reads it
#   terminal    tmux capture-pane of the view: alarms highlighted, q quits with exit 0
#   bad input   a line that is not candump format: exit 2 naming the line
# usage: test_vp_mon.sh BIN_DIR SOURCE_DIR
set -euo pipefail
BIN=$1 SRC=$2
. "$SRC/tests/lib.sh"
W=$(mktemp -d "${TMPDIR:-/tmp}/vp-mon.XXXXXX")
TS=vp-mon-test-$$
trap 'tmux kill-session -t "$TS" 2>/dev/null || true; rm -rf "$W"' EXIT
MON="$BIN/vp-mon"
PY=/usr/bin/python3

"$BIN/vp-loop" -q -n 3000 --autostart 15,0 -l "$W/run.log"

# ---- the clean log --------------------------------------------------------------
"$MON" --once "$W/run.log" >"$W/once.txt" 2>"$W/once.err"
cat "$W/once.txt"
grep -q "^alarms: none" "$W/once.txt" || fail "alarms in a clean run: $(cat "$W/once.txt")"
grep -Eq "^2 FW +OPERATIONAL .*state LOCKED +fault NONE +drives on" "$W/once.txt" || fail "FW not LOCKED/OPERATIONAL"
grep -Eq "^1 PLANT +OPERATIONAL" "$W/once.txt" || fail "PLANT not OPERATIONAL"
grep -Eq "^SYNC +0x080 +1000\.0 +1000\.0 +3000 +0 +0 +0 +0 " "$W/once.txt" || fail "SYNC line"
grep -Eq "^STATUS +0x282 +50\.0 +50\.0 .* State=LOCKED  Fault=NONE  Gamma=-?0\.[0-9]{2} deg  Omega=9[34]\.[0-9]{2} rad/s" \
  "$W/once.txt" || fail "STATUS line"
# the plant interpolates by default (enc.interp 1): ENCF every tick, the positions in counts
# with the sixteenth; no ENC (a plain counter input's frame), its row empty
grep -Eq "^ENCF +0x1C1 +1000\.0 +1000\.0 +3000 +0 +0 +0 +0  Pos2=[0-9]{1,7}\.[0-9]{4} counts  Pos3=[0-9]{1,7}\.[0-9]{4} counts" \
  "$W/once.txt" || fail "ENCF line"
grep -Eq "^ENC +0x181 +0\.0 +1000\.0 +0 +0 +0 +0 +0  -$" "$W/once.txt" || fail "ENC line"
grep -Eq "^vp-mon: [0-9]{5} frames \(0 unknown\) over 2.999 s; E2E: 0 bad CRC, 0 repeated, 0 skipped, 0 stale" "$W/once.err" \
  || fail "summary line: $(cat "$W/once.err")"
echo "ok: --once on a clean vp-loop log"

"$MON" --json --once -q "$W/run.log" >"$W/once.json"
[ "$(wc -l <"$W/once.json")" = 1 ] || fail "--json --once: not one line"
$PY - "$W/once.json" <<'EOF' || fail "--json --once content"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["alarms"] == [], j["alarms"]
fw = [n for n in j["nodes"] if n["name"] == "FW"][0]
assert (fw["nmt"], fw["state"], fw["fault"], fw["drives"]) == ("OPERATIONAL", "LOCKED", "NONE", True), fw
m = {f["name"]: f for f in j["msgs"]}
assert m["SYNC"]["count"] == 3000 and abs(m["SYNC"]["rate_hz"] - 1000) < 1, m["SYNC"]
assert m["ENCF"]["count"] == 3000 and m["ENCF"]["cycle_ms"] == 1, m["ENCF"]
assert all(0 <= m["ENCF"]["signals"][p] < 2 ** 20 and (m["ENCF"]["signals"][p] * 16).is_integer()
           for p in ("Pos2", "Pos3")), m["ENCF"]
assert "ENC" not in m, m["ENC"]  # the JSON lists the frames heard
assert abs(m["ORBIT"]["rate_hz"] - 10) < 0.1 and m["ORBIT"]["signals"]["F_Valid"] == 1, m["ORBIT"]
assert m["STATUS"]["text"]["State"] == "LOCKED" and m["STATUS"]["signals"]["State"] == 3
assert abs(m["STATUS"]["signals"]["Omega"] - 94.25) < 0.5, m["STATUS"]["signals"]
assert all(f[k] == 0 for f in j["msgs"] for k in ("bad_crc", "repeated", "skipped", "stale"))
EOF
n=$("$MON" --json -q --interval 0.5 "$W/run.log" | wc -l)
[ "$n" -ge 6 ] && [ "$n" -le 8 ] || fail "--json --interval 0.5 over 3 s of log: $n lines"
echo "ok: --json (one object at the end; a line every 0.5 s of log time)"

"$MON" --csv LOOP -q "$W/run.log" >"$W/loop.csv"
[ "$(head -1 "$W/loop.csv")" = "t_s,GammaRef_deg,GammaErr_deg,Faults,Counter,F_Orbit,F_OrbitOk,F_OrbitSat" ] \
  || fail "--csv header: $(head -1 "$W/loop.csv")"
[ "$(($(wc -l <"$W/loop.csv") - 1))" = "$(grep -c ' 482#' "$W/run.log")" ] || fail "--csv: one row per LOOP frame"
# ENCF's positions in 1/16 count: the place within the count shows (not every row whole)
"$MON" --csv ENCF -q "$W/run.log" >"$W/encf.csv"
$PY - "$W/encf.csv" <<'EOF' || fail "--csv ENCF"
import sys
rows = open(sys.argv[1]).read().splitlines()
assert rows[0].startswith("t_s,Pos2_counts,Pos3_counts,Counter,F_Index2"), rows[0]
pos = [float(v) for r in rows[1:] for v in r.split(",")[1:3]]
assert len(pos) == 2 * 3000, len(pos)
frac = {p * 16 % 16 for p in pos}
assert all(f == int(f) for f in frac) and len(frac) > 8, sorted(frac)
EOF
echo "ok: --csv LOOP and ENCF, one row per frame"

# ---- the damaged log: each damage where a receiver counts it ---------------------
# a STATUS with its CRC flipped; the SYNC of one tick twice; the SYNC of another tick lost
# (its ENCF, ACC and TORQUE then answer an older SYNC: stale)
$PY - "$W/run.log" "$W/bad.log" <<'EOF'
import sys
lines = open(sys.argv[1]).read().splitlines()
out, st, dup, lost = [], 0, None, None
for i, ln in enumerate(lines):
    frame = ln.split()[2]
    if frame.startswith("282#") and st == 0 and i > 1000:
        data = bytearray.fromhex(frame[4:]); data[-1] ^= 0x55
        ln = ln.replace(frame, "282#" + data.hex().upper()); st = 1
    if frame.startswith("080#") and i > 2000 and dup is None:
        dup = ln; out.append(ln)
    if frame.startswith("080#") and i > 4000 and lost is None and int(frame[4:6], 16) & 0x10:
        lost = ln; continue   # a tick with an ACC: ENCF, ACC and TORQUE become stale
    out.append(ln)
open(sys.argv[2], "w").write("\n".join(out) + "\n")
EOF
"$MON" --json --once -q "$W/bad.log" >"$W/bad.json"
$PY - "$W/bad.json" <<'EOF' || fail "damaged log: counts"
import json, sys
j = json.load(open(sys.argv[1]))
m = {f["name"]: f for f in j["msgs"]}
# the STATUS after the damaged one is out of sequence too (the reference stays at the last good)
want = {("STATUS", "bad_crc"): 1, ("STATUS", "skipped"): 1, ("SYNC", "repeated"): 1, ("SYNC", "skipped"): 1,
        ("ENCF", "stale"): 1, ("ACC", "stale"): 1, ("TORQUE", "stale"): 1}
for (f, k), v in want.items():
    assert m[f][k] == v, (f, k, m[f][k])
total = sum(f[k] for f in j["msgs"] for k in ("bad_crc", "bad_dlc", "repeated", "skipped", "stale"))
assert total == sum(want.values()), total
assert any(a.startswith("STATUS rejected 2: crc 1, repeated 0, skipped 1") for a in j["alarms"]), j["alarms"]
assert any(a.startswith("TORQUE rejected 1") for a in j["alarms"]), j["alarms"]
EOF
"$MON" --once "$W/bad.log" >"$W/bad.txt" 2>"$W/bad.err"
grep -q "  ! SYNC rejected 2: crc 0, repeated 1, skipped 1, stale 0" "$W/bad.txt" || fail "text alarms: $(cat "$W/bad.txt")"
grep -Eq "^STATUS .* <-- !$" "$W/bad.txt" || fail "STATUS not marked"
grep -q "E2E: 1 bad CRC, 1 repeated, 2 skipped, 3 stale" "$W/bad.err" || fail "summary: $(cat "$W/bad.err")"
echo "ok: the damaged log: bad CRC, repeated and skipped SYNC, stale ENCF/ACC/TORQUE counted and alarmed"

# ---- bad input ---------------------------------------------------------------------
head -100 "$W/run.log" >"$W/junk.log"; echo "this is not candump" >>"$W/junk.log"
expect_exit 2 "junk.log:101: not a candump -l line" "$MON" --once "$W/junk.log"
expect_exit 1 "none.log: No such file" "$MON" --once "$W/none.log"
expect_exit 2 "--csv 'NOPE': no such frame" "$MON" --csv NOPE "$W/run.log"
expect_exit 2 "either -i IFACE or a LOG" "$MON" -i vcan0 "$W/run.log"

# ---- a growing log (-f) ------------------------------------------------------------------
head -4000 "$W/run.log" >"$W/grow.log"
"$MON" -f --json --interval 0.2 -q "$W/grow.log" >"$W/grow.json" &
MP=$!
sleep 1
tail -n +4001 "$W/run.log" >>"$W/grow.log"
sleep 1
kill -INT $MP; wait $MP || fail "vp-mon -f: exit $? after ^C"
$PY - "$W/grow.json" <<'EOF' || fail "-f did not follow the log"
import json, sys
js = [json.loads(l) for l in open(sys.argv[1])]
sync = [sum(f["count"] for f in j["msgs"] if f["name"] == "SYNC") for j in js]
assert any(0 < c < 3000 for c in sync) and sync[-1] == 3000, sync
EOF
echo "ok: -f follows a growing log"

# ---- the terminal view, through tmux -----------------------------------------------------
tmux new-session -d -s "$TS" -x 150 -y 34 "TERM=xterm-256color $MON $W/bad.log; echo vp-mon-exit=\$? >$W/tui.rc; sleep 30"
for _ in $(seq 1 50); do
  tmux capture-pane -p -t "$TS" >"$W/screen.txt"
  grep -q "end of the log" "$W/screen.txt" && break
  sleep 0.1
done
tmux capture-pane -p -e -t "$TS" >"$W/screen.ansi"
cat "$W/screen.txt"
grep -q "^ vp-mon  $W/bad.log  t 2.999 s  frames" "$W/screen.txt" || fail "terminal view: no header"
grep -q "! STATUS rejected 2: crc 1" "$W/screen.txt" || fail "terminal view: alarm missing"
grep -Eq "^2 FW +OPERATIONAL .*state LOCKED" "$W/screen.txt" || fail "terminal view: FW line"
grep -Eq "^TORQUE +0x182 +1000\.0 +1000\.0 +3000 +0 +0 +0 +1 " "$W/screen.txt" || fail "terminal view: TORQUE line"
# the alarm in red (SGR 31), LOCKED in green (32)
grep -q $'31m! STATUS rejected' "$W/screen.ansi" || fail "terminal view: the alarm is not red"
grep -q $'32mLOCKED' "$W/screen.ansi" || fail "terminal view: LOCKED is not green"
tmux send-keys -t "$TS" q
for _ in $(seq 1 50); do [ -s "$W/tui.rc" ] && break; sleep 0.1; done
[ "$(cat "$W/tui.rc" 2>/dev/null)" = "vp-mon-exit=0" ] || fail "q did not end the view with exit 0 ($(cat "$W/tui.rc" 2>/dev/null))"
echo "ok: the terminal view (tmux): header, alarm in red, LOCKED in green, q quits"
