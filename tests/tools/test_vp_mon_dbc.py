#!/usr/bin/python3
"""vp-mon's frame table agrees with protocol/vibrophase.dbc, and so do its decoded values.

The DBC is the one source of truth for names, units, factors, cycle times and value tables;
vp-mon keeps them in a C table (tools/mon/mon_table.c) and decodes with the project's codec.
This test reads the DBC with canmatrix (an independent DBC reader) and checks
  1. `vp-mon --list`: every message (id, name, length, sender, cycle time) and every signal
     (name, order, factor, unit, value table) is the DBC's, none missing, none extra;
  2. `vp-mon --csv FRAME` on logs (the codec's test vectors, extremes included, and a
     vp-loop run): every row equals canmatrix's decoding of the same frame, within half an
     LSB, for every signal.

usage: /usr/bin/python3 test_vp_mon_dbc.py --dbc protocol/vibrophase.dbc --bin build/.../bin
           --vectors build/.../proto_vectors
"""
import argparse
import json
import logging
import os
import subprocess
import sys
import tempfile
import unittest

logging.disable(logging.WARNING)  # canmatrix complains about optional formats it lacks

import canmatrix  # noqa: E402
import canmatrix.formats  # noqa: E402

ARGS = None


def parse_line(line):
    """(t) iface ID#DATA -> (id, bytes)"""
    _ts, _iface, frame = line.split()
    can_id, data = frame.split("#")
    return int(can_id, 16), bytes.fromhex(data)


def run(*args):
    out = subprocess.run([os.path.join(ARGS.bin, "vp-mon"), *args], check=True,
                         capture_output=True, text=True)
    return out.stdout


class VpMonDbcTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.db = canmatrix.formats.loadp_flat(ARGS.dbc)
        cls.msgs, cls.sigs = {}, {}
        for line in run("--list").splitlines():
            if line.startswith("#"):
                continue
            f = line.split()
            if f[0] == "MSG":
                cls.msgs[f[2]] = {"id": int(f[1], 16), "dlc": int(f[3]), "sender": f[4],
                                  "cycle": int(f[5]), "e2e": f[6]}
                cls.sigs[f[2]] = []
            elif f[0] == "SIG":
                vals = dict((int(kv.split("=", 1)[0]), kv.split("=", 1)[1]) for kv in f[5:])
                cls.sigs[f[1]].append({"name": f[2], "factor": float(f[3]),
                                       "unit": "" if f[4] == "-" else f[4], "values": vals})
        cls.tmp = tempfile.mkdtemp(prefix="vp-mon-dbc.")
        out = subprocess.run([ARGS.vectors, "dbc"], check=True, capture_output=True, text=True)
        cls.vec_log = os.path.join(cls.tmp, "vectors.log")
        with open(cls.vec_log, "w") as fp:
            for line in out.stdout.splitlines():
                obj = json.loads(line)
                if "line" in obj:
                    fp.write(obj["line"] + "\n")
        cls.loop_log = os.path.join(cls.tmp, "loop.log")
        subprocess.run([os.path.join(ARGS.bin, "vp-loop"), "-q", "-n", "1500", "--autostart",
                        "15,30", "-l", cls.loop_log], check=True)

    @classmethod
    def tearDownClass(cls):
        for f in os.listdir(cls.tmp):
            os.unlink(os.path.join(cls.tmp, f))
        os.rmdir(cls.tmp)

    def test_messages(self):
        dbc = {fr.name: fr for fr in self.db.frames}
        self.assertEqual(set(self.msgs), set(dbc), "vp-mon's frames differ from the DBC's")
        for name, m in self.msgs.items():
            fr = dbc[name]
            self.assertEqual(m["id"], fr.arbitration_id.id, name)
            self.assertEqual(m["dlc"], fr.size, name)
            self.assertEqual([m["sender"]], fr.transmitters, name)
            cycle = int(fr.attribute("GenMsgCycleTime", self.db) or 0)
            self.assertEqual(m["cycle"], cycle, "%s cycle time" % name)

    def test_signals(self):
        checked = 0
        for fr in self.db.frames:
            mine = self.sigs[fr.name]
            self.assertEqual([s["name"] for s in mine], [s.name for s in fr.signals],
                             "%s: signals or their order differ from the DBC" % fr.name)
            for s, d in zip(mine, fr.signals):
                self.assertEqual(float(d.offset), 0.0, "%s.%s offset" % (fr.name, d.name))
                self.assertAlmostEqual(s["factor"], float(d.factor), places=15,
                                       msg="%s.%s factor" % (fr.name, d.name))
                self.assertEqual(s["unit"], d.unit or "", "%s.%s unit" % (fr.name, d.name))
                want = {int(k): v for k, v in (d.values or {}).items()}
                self.assertEqual(s["values"], want, "%s.%s value table" % (fr.name, d.name))
                checked += 1
        self.assertGreater(checked, 60)

    def check_log(self, path, min_rows):
        with open(path) as fp:
            lines = [ln.strip() for ln in fp if ln.strip()]
        rows = 0
        for fr in self.db.frames:
            names = [s["name"] for s in self.sigs[fr.name] if s["name"] != "CRC"]
            want = []
            for ln in lines:
                can_id, data = parse_line(ln)
                if can_id == fr.arbitration_id.id and len(data) == fr.size:
                    want.append(fr.decode(data))
            csv = run("-q", "--csv", fr.name, path).splitlines()
            self.assertEqual(csv[0].split(",")[0], "t_s")
            got = [dict(zip(names, map(float, r.split(",")[1:]))) for r in csv[1:]]
            # the codec accepts every valid frame of these logs: one row per frame
            self.assertEqual(len(got), len(want), "%s: %d rows for %d frames" %
                             (fr.name, len(got), len(want)))
            for g, w in zip(got, want):
                for name in names:
                    sig = w[name].signal
                    ref = float(w[name].phys_value)
                    self.assertLessEqual(abs(g[name] - ref), float(sig.factor) / 2 * 1.000001,
                                         "%s.%s: vp-mon %r, DBC %r" % (fr.name, name, g[name], ref))
                rows += 1
        self.assertGreaterEqual(rows, min_rows)

    def test_values_vectors(self):
        self.check_log(self.vec_log, 50)

    def test_values_loop(self):
        self.check_log(self.loop_log, 3000)


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--dbc", required=True)
    ap.add_argument("--bin", required=True)
    ap.add_argument("--vectors", required=True)
    ARGS, rest = ap.parse_known_args()
    unittest.main(argv=[sys.argv[0]] + rest, verbosity=2)
