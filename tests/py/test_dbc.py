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
E2E_FRAMES = {"SYNC", "ENC", "ENCF", "ACC", "DISP", "TORQUE", "STATUS", "ORBIT", "LOOP", "SHAPE", "SHAPEQ",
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
        self.assertEqual(len(self.frame_set), 23)
        period = {d["name"]: d["period_us"] for d in self.frame_set}
        for d in self.frame_set:
            fr = self.frame(d["id"])
            self.assertEqual(fr.name, d["name"])
            self.assertEqual(fr.size, d["dlc"], d["name"])
            cycle = int(fr.attribute("GenMsgCycleTime", self.db) or 0)
            if d["name"] == "ENC":
                # a plant sends ENCF or ENC each tick: the set's load counts ENCF (the default,
                # an interpolating input) and lists ENC with period 0; in the DBC both are
                # 1 ms cyclic frames, ENC that of a plant with a plain counter input
                self.assertEqual(d["period_us"], 0, "ENC counted beside ENCF")
                self.assertEqual(cycle * 1000, period["ENCF"], "ENC GenMsgCycleTime")
                continue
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
        # a value table entry outside its signal's range is a value a tool would refuse; VAL_
        # keys are raw values, the range is physical (the same where the factor is 1)
        for fr in self.db.frames:
            for sig in fr.signals:
                for v in sig.values:
                    phys = float(v) * float(sig.factor) + float(sig.offset)
                    self.assertTrue(float(sig.min) <= phys <= float(sig.max),
                                    "%s.%s: %s (%s) outside [%s, %s]"
                                    % (fr.name, sig.name, v, sig.values[v], sig.min, sig.max))

    def test_encf(self):
        # ENC in 1/16 count (vp/proto.h VP_ENCF_FRAC_BITS): the plant's TPDO5, ENC's layout,
        # flags and E2E with Pos2/Pos3 for Count2/Count3 (factor 1/16, counts)
        fr = self.db.frame_by_name("ENCF")
        enc = self.db.frame_by_name("ENC")
        self.assertEqual((fr.arbitration_id.id, fr.size, fr.transmitters), (0x1C1, 8, ["PLANT"]))
        rename = {"Count2": "Pos2", "Count3": "Pos3"}
        self.assertEqual([s.name for s in fr.signals],
                         [rename.get(s.name, s.name) for s in enc.signals])
        for s in enc.signals:
            f = fr.signal_by_name(rename.get(s.name, s.name))
            self.assertEqual((f.start_bit, f.size, f.is_signed, sorted(f.receivers)),
                             (s.start_bit, s.size, s.is_signed, sorted(s.receivers)), f.name)
        for name in ("Pos2", "Pos3"):
            sig = fr.signal_by_name(name)
            self.assertEqual((sig.size, sig.is_signed, float(sig.factor), float(sig.offset), sig.unit),
                             (24, False, 0.0625, 0.0, "counts"), name)
            self.assertEqual((float(sig.min), float(sig.max)), (0.0, 0xFFFFFF / 16.0), name)
        self.assertEqual(int(fr.attribute("GenMsgCycleTime", self.db) or 0), 1)
        # the C vectors (vp_encode_enc, frac_bits 4): physical = raw / 16 exactly, 0, a nonzero
        # sixteenth and 0xFFFFFF on both channels; every flag 0 and 1; ENC's decoding of the same
        # bytes gives the same raw values
        raws = {"Pos2": set(), "Pos3": set()}
        flags = {n: set() for n in ("F_Index2", "F_Index3", "F_Fault2", "F_Fault3")}
        for v in self.vectors:
            if v["name"] != "ENCF":
                continue
            can_id, data = parse_candump(v["line"])
            self.assertEqual(can_id, 0x1C1, v["line"])
            decoded, as_enc = fr.decode(data), enc.decode(data)
            for name in raws:
                raw = int(decoded[name].raw_value)
                self.assertEqual(float(decoded[name].phys_value), raw / 16.0, v["line"])
                self.assertEqual(raw / 16.0, v["signals"][name], "%s %s" % (name, v["line"]))
                self.assertEqual(raw, int(as_enc["Count" + name[-1]].raw_value), v["line"])
                raws[name].add(raw)
            for name in flags:
                flags[name].add(int(decoded[name].raw_value))
                self.assertEqual(int(decoded[name].raw_value), int(as_enc[name].raw_value))
        for name, seen in raws.items():
            self.assertTrue({0, 0xFFFFFF} <= seen, "%s: vectors %s" % (name, sorted(seen)))
            self.assertTrue(any(r % 16 for r in seen), "%s: no sixteenth in %s" % (name, sorted(seen)))
        for name, seen in flags.items():
            self.assertEqual(seen, {0, 1}, name)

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
