#!/usr/bin/env bash
# protocol/vibrophase_fw.eds is `vp-fw --eds`, the CiA 306 EDS generated from the controller's one
# table (fw_params.def, fw_diag.def): this fails when the file and the code disagree. With
# --update it rewrites the file. Then the EDS read as an INI file (what a CANopen tool does):
# every object of --list-params is there with its type; counters and states are integers.
# usage: test_fw_eds.sh VP_FW EDS [--update]
set -euo pipefail
FW=$1 EDS=$2 MODE=${3:-check}
W=$(mktemp -d); trap 'rm -rf "$W"' EXIT
. "$(dirname "$0")/../lib.sh"
"$FW" --eds >"$W/gen.eds"
if [ "$MODE" = --update ]; then
  cp "$W/gen.eds" "$EDS"
  echo "updated: $EDS"
  exit 0
fi
if ! diff -u "$EDS" "$W/gen.eds" >"$W/diff"; then
  head -40 "$W/diff" >&2
  fail "$EDS differs from vp-fw --eds; regenerate with: $0 $FW $EDS --update"
fi
"$FW" --list-params >"$W/list.txt"
/usr/bin/python3 - "$EDS" "$W/list.txt" <<'PY'
import configparser, sys
eds = configparser.ConfigParser(interpolation=None)
eds.optionxform = str
eds.read(sys.argv[1])
types = {"UNSIGNED32": 0x0007, "INTEGER32": 0x0004, "REAL32": 0x0008}
n = 0
for line in open(sys.argv[2]):
    f = line.split()
    if len(f) < 3 or not f[1].startswith("0x"):
        continue
    name, index, typ = f[0], f[1][2:].upper(), f[2]
    sec = eds[index]
    assert sec["ParameterName"] == name, (index, sec["ParameterName"], name)
    assert int(sec["DataType"], 16) == types[typ], (name, sec["DataType"], typ)
    ro = int(index, 16) >= 0x2100
    assert sec["AccessType"] == ("ro" if ro else "rw"), name
    if not ro:
        lo, hi, d = (float(sec[k]) for k in ("LowLimit", "HighLimit", "DefaultValue"))
        assert lo <= d <= hi, name
    n += 1
for counter in ("rx_ok", "rx_rejected", "ticks", "cmd_refused", "enc_jumps", "sync_lost"):
    assert any(eds[s].get("ParameterName") == counter and eds[s]["DataType"] == "0x0007"
               for s in eds.sections()), counter + " is not an UNSIGNED32 in the EDS"
man = eds["ManufacturerObjects"]
assert int(man["SupportedObjects"]) == n, (man["SupportedObjects"], n)
for s in ("1000", "1001", "1018", "1018sub2"):
    assert s in eds, s
print("ok: %d objects of --list-params in the EDS with their types; counters UNSIGNED32" % n)
PY
echo "ok: $EDS is vp-fw --eds"
