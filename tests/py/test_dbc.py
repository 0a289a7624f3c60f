#!/usr/bin/python3
"""protocol/vibrophase.dbc agrees with the C codec (vp/proto.h) in every bit.

proto_vectors (C) encodes representative and extreme messages and prints, per
frame, the candump line and the expected physical value of every signal; this
test decodes each line with canmatrix and compares.

usage: /usr/bin/python3 test_dbc.py --dbc protocol/vibrophase.dbc --vectors build/.../proto_vectors
"""
import argparse
import json
import logging
import subprocess
import sys
import unittest

logging.disable(logging.WARNING)  # canmatrix complains about optional formats it lacks

import canmatrix  # noqa: E402
import canmatrix.formats  # noqa: E402

ARGS = None
E2E_FRAMES = {"SYNC", "ENC", "ACC", "DISP", "TORQUE", "STATUS", "ORBIT", "LOOP", "SHAPE", "SHAPEQ",
              "CMD", "ACK", "FRESH_PLANT", "FRESH_FW"}


def parse_candump(line):
    """(t) iface ID#DATA -> (id, bytes); standard frames only"""
    _ts, _iface, frame = line.split()
    can_id, data = frame.split("#")
    assert len(can_id) == 3, line
    return int(can_id, 16), bytes.fromhex(data)


class DbcTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.db = canmatrix.formats.loadp_flat(ARGS.dbc)
        out = subprocess.run([ARGS.vectors, "dbc"], check=True, capture_output=True, text=True)
        cls.vectors, cls.frame_set = [], None
        for line in out.stdout.splitlines():
            obj = json.loads(line)
            if "set" in obj:
                cls.frame_set = obj["set"]
            else:
                cls.vectors.append(obj)
        assert cls.vectors and cls.frame_set

    def frame(self, can_id):
        fr = self.db.frame_by_id(canmatrix.ArbitrationId(id=can_id, extended=False))
        self.assertIsNotNone(fr, "id 0x%03X not in the DBC" % can_id)
        return fr

    def test_vectors_decode(self):
        checked = 0
        for v in self.vectors:
            can_id, data = parse_candump(v["line"])
            self.assertEqual(can_id, v["id"])
            self.assertEqual(data.hex().upper(), v["data"])
            fr = self.frame(can_id)
            self.assertEqual(fr.name, v["name"])
            self.assertEqual(fr.size, v["dlc"], fr.name)
            self.assertEqual(len(data), fr.size, fr.name)
            decoded = fr.decode(data)
            self.assertEqual(set(decoded), set(v["signals"]),
                             "%s: DBC signals differ from the C codec's fields" % fr.name)
            for name, want in v["signals"].items():
                sig = decoded[name].signal
                got = float(decoded[name].phys_value)
                half_lsb = float(sig.factor) / 2.0
                self.assertLessEqual(abs(got - want), half_lsb * 1.000001,
                                     "%s.%s: DBC %r, C %r (%s)" % (fr.name, name, got, want, v["line"]))
                self.assertGreaterEqual(got, float(sig.min) - half_lsb, "%s.%s below min" % (fr.name, name))
                self.assertLessEqual(got, float(sig.max) + half_lsb, "%s.%s above max" % (fr.name, name))
                checked += 1
        self.assertGreater(checked, 200)

    def test_every_dbc_frame_has_vectors(self):
        names = {v["name"] for v in self.vectors}
        for fr in self.db.frames:
            self.assertIn(fr.name, names, "no C vector for DBC frame %s" % fr.name)

    def test_default_set_in_dbc(self):
        self.assertEqual(len(self.frame_set), 22)
        for d in self.frame_set:
            fr = self.frame(d["id"])
            self.assertEqual(fr.name, d["name"])
            self.assertEqual(fr.size, d["dlc"], d["name"])
            cycle = int(fr.attribute("GenMsgCycleTime", self.db) or 0)
            self.assertEqual(cycle * 1000, d["period_us"], "%s GenMsgCycleTime" % d["name"])

    def test_layout(self):
        for fr in self.db.frames:
            used = set()
            for sig in fr.signals:
                self.assertTrue(sig.is_little_endian, "%s.%s" % (fr.name, sig.name))
                bits = set(range(sig.start_bit, sig.start_bit + sig.size))
                self.assertFalse(used & bits, "%s.%s overlaps" % (fr.name, sig.name))
                self.assertLessEqual(max(bits), fr.size * 8 - 1, "%s.%s beyond DLC" % (fr.name, sig.name))
                used |= bits
            if fr.name in E2E_FRAMES:
                cnt = fr.signal_by_name("Counter")
                crc = fr.signal_by_name("CRC")
                self.assertEqual((cnt.start_bit, cnt.size, cnt.is_signed), ((fr.size - 2) * 8, 4, False))
                self.assertEqual((crc.start_bit, crc.size, crc.is_signed), ((fr.size - 1) * 8, 8, False))
                for sig in fr.signals:
                    if sig.name.startswith("F_"):
                        self.assertEqual(sig.size, 1)
                        self.assertTrue((fr.size - 2) * 8 + 4 <= sig.start_bit < (fr.size - 1) * 8)

    def test_value_tables(self):
        st = self.db.frame_by_name("STATUS")
        self.assertEqual(st.signal_by_name("State").values.get(3), "LOCKED")
        self.assertEqual(st.signal_by_name("Fault").values.get(9), "DRIVE_WDG")
        self.assertEqual(st.signal_by_name("Fault").values.get(10), "TORQUE_LIMIT")
        em = self.db.frame_by_name("EMCY_FW")
        self.assertEqual(em.signal_by_name("VpFault").values.get(10), "TORQUE_LIMIT")
        self.assertEqual(self.db.frame_by_name("CMD").signal_by_name("Cmd").values.get(4), "SET")
        for hb in ("HB_PLANT", "HB_FW", "HB_TOOL"):
            self.assertEqual(self.db.frame_by_name(hb).signal_by_name("NMT_State").values.get(127),
                             "PRE_OPERATIONAL")
        # fault 10 (gamma priority) and 11 (freshness) apart, in every table that lists faults
        for fr, sig in (("STATUS", "Fault"), ("ACK", "Fault"), ("EMCY_FW", "VpFault"),
                        ("EMCY_PLANT", "VpFault")):
            vals = self.db.frame_by_name(fr).signal_by_name(sig).values
            self.assertEqual((vals.get(10), vals.get(11)), ("TORQUE_LIMIT", "DUP_NODE"), fr)
        self.assertEqual(self.db.frame_by_name("CMD").signal_by_name("Mode").values.get(2), "SHAPE")
        self.assertEqual(self.db.frame_by_name("ACK").signal_by_name("Result").values.get(6),
                         "NOT_FRESH")

    def test_value_tables_within_ranges(self):
        # a value table entry outside its signal's range is a value a tool would refuse
        for fr in self.db.frames:
            for sig in fr.signals:
                for v in sig.values:
                    self.assertTrue(float(sig.min) <= float(v) <= float(sig.max),
                                    "%s.%s: %s (%s) outside [%s, %s]"
                                    % (fr.name, sig.name, v, sig.values[v], sig.min, sig.max))

    def test_cmd_ranges_as_accepted(self):
        # what the controller accepts (fw_rx.c cmd_in_range, the default overspeed 150 rad/s):
        # omega 0 <= w < 150, gamma -180 < g <= 180 (-180 is refused: it is +180)
        cmd = self.db.frame_by_name("CMD")
        w, g = cmd.signal_by_name("OmegaRef"), cmd.signal_by_name("GammaRef")
        self.assertEqual((float(w.min), float(w.max)), (0.0, 149.99))
        self.assertEqual((float(g.min), float(g.max)), (-179.99, 180.0))


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--dbc", required=True)
    ap.add_argument("--vectors", required=True)
    ARGS, rest = ap.parse_known_args()
    unittest.main(argv=[sys.argv[0]] + rest, verbosity=2)
