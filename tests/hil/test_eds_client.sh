#!/usr/bin/env bash
# A client written only from protocol/vibrophase.dbc and protocol/vibrophase_fw.eds
# (tests/py/eds_client.py: python-can, canmatrix) reads every object, writes parameters sealed
# with the freshness value, and starts and stops the machine, against vp-fw and vp-plant.
# usage (inside tools/vcan-run): test_eds_client.sh BIN_DIR SOURCE_DIR
set -euo pipefail
BIN=$1 SRC=$2
. "$(dirname "$0")/lib.sh"
W=$(mktemp -d); trap 'stop_pid "${PL_PID:-}"; stop_pid "${FW_PID:-}"; rm -rf "$W"' EXIT
start_fw "$W" -i vcan0 --summary "$W/fw.json"
start_plant "$W" --summary "$W/plant.json" -q
PYTHONDONTWRITEBYTECODE=1 /usr/bin/python3 "$SRC/tests/py/eds_client.py" \
  --dbc "$SRC/protocol/vibrophase.dbc" --eds "$SRC/protocol/vibrophase_fw.eds" --iface vcan0 ||
  fail "the DBC/EDS client failed"
stop_pid "$PL_PID"; PL_PID=; stop_pid "$FW_PID"; FW_PID=
cat "$W/fw.json"
[ "$(json "$W/fw.json" cmd_refused)" = 1 ] || fail "cmd_refused $(json "$W/fw.json" cmd_refused), want 1 (the unsealed write)"
ok "DBC + EDS client: objects, sealed writes, START/STOP"
