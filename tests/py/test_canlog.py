#!/usr/bin/python3
"""vp_canlog_format writes candump -l logs that python-can and can-utils read back.

proto_vectors writes a log with vp_canlog_format and prints what it wrote as
JSON lines; python-can's CanutilsLogReader must read back identical ids, data,
flags, timestamps and channels. can-utils' own parser (log2long, the same
lib.c parse_canframe as canplayer) must accept every line too; replaying with
canplayer needs a (v)can interface and belongs to the HIL tests.

usage: /usr/bin/python3 test_canlog.py --vectors build/.../proto_vectors
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

import can

ARGS = None


class CanlogTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="vp_canlog_")
        cls.path = os.path.join(cls.tmp, "vectors.log")
        out = subprocess.run([ARGS.vectors, "log", cls.path], check=True, capture_output=True, text=True)
        cls.expected = [json.loads(line) for line in out.stdout.splitlines()]
        with open(cls.path) as fp:
            cls.lines = fp.read().splitlines()
        assert len(cls.expected) == len(cls.lines) > 0

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def test_python_can_reads_back(self):
        msgs = list(can.CanutilsLogReader(self.path))
        self.assertEqual(len(msgs), len(self.expected))
        for m, e in zip(msgs, self.expected):
            self.assertEqual(round(m.timestamp * 1e6), e["t_us"])
            if e["err"]:  # python-can keeps only the fact and the time of an error frame
                self.assertTrue(m.is_error_frame)
                continue
            self.assertEqual(m.arbitration_id, e["id"])
            self.assertEqual(m.is_extended_id, e["ext"])
            self.assertEqual(m.is_remote_frame, e["rtr"])
            self.assertFalse(m.is_error_frame)
            self.assertEqual(m.dlc, e["dlc"])
            if not e["rtr"]:
                self.assertEqual(bytes(m.data).hex().upper(), e["data"])
            self.assertEqual(m.channel, e["iface"])
            self.assertEqual(round(m.timestamp * 1e6), e["t_us"])

    def test_generic_log_reader(self):
        msgs = list(can.LogReader(self.path))  # dispatches on the .log suffix
        self.assertEqual([m.arbitration_id for m in msgs if not m.is_error_frame],
                         [e["id"] for e in self.expected if not e["err"]])
        self.assertEqual(sum(m.is_error_frame for m in msgs), sum(e["err"] for e in self.expected))

    def test_exact_format(self):
        for line, e in zip(self.lines, self.expected):
            ts, iface, frame = line.split(" ")
            self.assertEqual(ts, "(%010d.%06d)" % divmod(e["t_us"], 1000000))
            self.assertEqual(iface, e["iface"])
            can_id = ("%08X" % (e["id"] | 0x20000000) if e["err"] else
                      ("%08X" if e["ext"] else "%03X") % e["id"])
            payload = ("R%d" % e["dlc"] if e["dlc"] else "R") if e["rtr"] else e["data"]
            self.assertEqual(frame, can_id + "#" + payload)

    def test_python_can_writer_agrees(self):
        """python-can's own writer produces the same frame text for our frames"""
        path = os.path.join(self.tmp, "pycan.log")
        with can.CanutilsLogWriter(path, channel="vcan0") as w:
            for m in can.CanutilsLogReader(self.path):
                if not m.is_error_frame:
                    w.on_message_received(m)
        with open(path) as fp:
            theirs = [ln.split()[2] for ln in fp.read().splitlines()]
        ours = [ln.split()[2] for ln, e in zip(self.lines, self.expected) if not e["err"]]
        self.assertEqual(len(ours), len(theirs))
        for a, b in zip(ours, theirs):
            if "#R" in a:  # python-can 4.1 writes no RTR DLC digit
                self.assertEqual(a.split("#")[0], b.split("#")[0])
            else:
                self.assertEqual(a, b)

    @unittest.skipUnless(shutil.which("log2long"), "can-utils log2long not installed")
    def test_can_utils_parser_accepts(self):
        with open(self.path) as fp:
            out = subprocess.run(["log2long"], stdin=fp, check=True, capture_output=True, text=True)
        got = out.stdout.splitlines()
        self.assertEqual(len(got), len(self.lines))
        for line, e in zip(got, self.expected):
            # e.g. "(1436509052.249713)  vcan0  181   [8]  FF FF FF ..."
            self.assertIn(e["iface"], line)
            if e["err"]:
                self.assertIn("%08X" % (e["id"] | 0x20000000), line)
                continue
            self.assertIn("%03X" % e["id"] if not e["ext"] else "%08X" % e["id"], line)
            if e["rtr"]:
                self.assertIn("remote request", line)
            else:
                self.assertIn("[%d]" % e["dlc"], line)
                self.assertIn(" ".join(e["data"][i:i + 2] for i in range(0, len(e["data"]), 2)), line)


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--vectors", required=True)
    ARGS, rest = ap.parse_known_args()
    unittest.main(argv=[sys.argv[0]] + rest, verbosity=2)
