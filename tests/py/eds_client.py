#!/usr/bin/python3
"""A third-party client of the vibrophase controller, written only from the files a tool is
given: protocol/vibrophase.dbc (frames, signals, value tables, the freshness rule in its
comments) and protocol/vibrophase_fw.eds (the objects, their types, ranges and defaults), with
python-can (SocketCAN) and canmatrix from Debian. No project header or code is used.

Against a running controller and plant on vcan0 (tests/hil/test_eds_client.sh):
  1. the freshness value (boot token, command counter) from FRESH_FW
  2. every EDS object read by SDO upload, its data decoded by its EDS DataType; the
     parameters equal their DefaultValue, counters are integers
  3. writes: a sealed download of a REAL32 and of an UNSIGNED32 beyond 2^24 read back exactly;
     above HighLimit refused (abort 0x06090030), an unsealed one refused (0x08000020), both
     named by the DBC's value table
  4. CMD START sealed as the DBC says, its ACK APPLIED, STATUS State LOCKED, then STOP
usage: /usr/bin/python3 eds_client.py --dbc DBC --eds EDS [--iface vcan0]
"""
import argparse
import configparser
import logging
import struct
import sys
import time

logging.disable(logging.WARNING)  # canmatrix lists the formats it lacks

import can  # noqa: E402
import canmatrix.formats  # noqa: E402

TIMEOUT = 10.0


def crc8(data):
    """CRC-8 SAE J1850 (DBC comment: poly 0x1D, init 0xFF, xorout 0xFF)"""
    crc = 0xFF
    for b in data:
        crc ^= b
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1D) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc ^ 0xFF


def fv_bytes(a, b, c):
    """the freshness bytes appended to a frame's own: a, b (4 bytes LE), c (2 bytes LE)"""
    return struct.pack("<IIH", a, b, c)


class Client:
    def __init__(self, dbc, eds, iface):
        self.db = canmatrix.formats.loadp_flat(dbc)
        self.eds = configparser.ConfigParser(interpolation=None)
        self.eds.optionxform = str
        self.eds.read(eds)
        # only the frames a client reads, filtered in the kernel: the 1 kHz loop frames would
        # fill the socket's buffer of a slow (loaded, emulated) Python process and push the
        # answers out
        ids = [self.frame(n).arbitration_id.id for n in ("FRESH_FW", "SDO_RSP_FW", "ACK", "STATUS")]
        self.bus = can.interface.Bus(channel=iface, interface="socketcan",
                                     can_filters=[{"can_id": i, "can_mask": 0x7FF} for i in ids])
        self.token = None
        self.counter = None

    def frame(self, name):
        return self.db.frame_by_name(name)

    def send(self, name, signals, crc_fn=None):
        fr = self.frame(name)
        data = bytearray(fr.encode(signals))
        if crc_fn:
            data = crc_fn(fr, data)
        self.bus.send(can.Message(arbitration_id=fr.arbitration_id.id, data=bytes(data),
                                  is_extended_id=False))

    def recv(self, name, pred=None, timeout=TIMEOUT):
        fr = self.frame(name)
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            m = self.bus.recv(timeout=0.2)
            if m is None or m.is_extended_id or m.is_remote_frame:
                continue
            if m.arbitration_id == self.frame("FRESH_FW").arbitration_id.id:
                self.hear_fresh(m)
            if m.arbitration_id != fr.arbitration_id.id or len(m.data) != fr.size:
                continue
            d = {k: v.raw_value for k, v in fr.decode(bytes(m.data)).items()}
            if pred is None or pred(d):
                return d, bytes(m.data)
        raise AssertionError("no %s within %.0f s" % (name, timeout))

    def hear_fresh(self, m):
        d = self.frame("FRESH_FW").decode(bytes(m.data))
        self.token = int(d["Token"].raw_value)
        self.counter = int(d["CmdCounterNext"].raw_value)

    def learn(self):
        self.recv("FRESH_FW")
        assert self.token, "FRESH_FW without a token"

    # ---- SDO -------------------------------------------------------------------------------
    def objects(self):
        """(index, sub, section) of every EDS object with data (VAR)"""
        for s in self.eds.sections():
            sec = self.eds[s]
            if "DataType" not in sec:
                continue
            if "sub" in s:
                idx, sub = s.split("sub")
                yield int(idx, 16), int(sub), sec
            else:
                yield int(s, 16), 0, sec

    def decode_value(self, sec, data, cs):
        typ = int(sec["DataType"], 16)
        if typ == 0x0008:
            return struct.unpack("<f", struct.pack("<I", data))[0]
        if typ == 0x0004:
            return struct.unpack("<i", struct.pack("<I", data))[0]
        if typ == 0x0005:
            assert cs == 0x4F, "UNSIGNED8 answered with CS 0x%02X" % cs
            return data & 0xFF
        return data

    def encode_value(self, sec, value):
        typ = int(sec["DataType"], 16)
        if typ == 0x0008:
            return struct.unpack("<I", struct.pack("<f", value))[0]
        if typ == 0x0004:
            return struct.unpack("<I", struct.pack("<i", int(value)))[0]
        return int(value)

    def sdo(self, cs, index, sub, data):
        self.send("SDO_REQ_FW", {"CS": cs, "Index": index, "SubIndex": sub, "Data": data})
        try:
            d, _ = self.recv("SDO_RSP_FW", lambda d: d["Index"] == index)
        except AssertionError as e:
            raise AssertionError("SDO CS 0x%02X to 0x%04X sub %d: %s" % (cs, index, sub, e))
        return int(d["CS"]), int(d["Data"])

    def upload(self, index, sub=0):
        return self.sdo(0x40, index, sub, 0)

    def sealed_sub(self, index, data):
        """the DBC's rule for SDO_REQ_FW.SubIndex of a download"""
        own = bytes([0x23]) + struct.pack("<HI", index, data)
        c = crc8(struct.pack("<H", self.frame("SDO_REQ_FW").arbitration_id.id) + own +
                 fv_bytes(self.token, 0, self.counter))
        return c if c else 1

    def download(self, index, data, sealed=True):
        sub = self.sealed_sub(index, data) if sealed else 0
        cs, d = self.sdo(0x23, index, sub, data)
        if sealed:
            self.counter = (self.counter + 1) & 0xFFFF
        return cs, d

    def abort_name(self, code):
        return self.frame("SDO_RSP_FW").signal_by_name("Data").values.get(code, hex(code))

    # ---- CMD -------------------------------------------------------------------------------
    def cmd(self, name, **sig):
        fr = self.frame("CMD")
        code = {v: k for k, v in fr.signal_by_name("Cmd").values.items()}[name]
        used = self.counter
        signals = {"Cmd": code, "Mode": 0, "OmegaRef": 0, "GammaRef": 0, "F_Omega": 0,
                   "F_Gamma": 0, "F_Mode": 0, "Counter": used & 15, "CRC": 0}
        signals.update(sig)

        def seal(fr, data):
            data[7] = crc8(struct.pack("<H", fr.arbitration_id.id) + bytes(data[:7]) +
                           fv_bytes(self.token, 0, used))
            return data
        self.send("CMD", signals, seal)
        d, _ = self.recv("ACK", lambda d: d["Cmd"] == code and d["CmdCounter"] == used & 15)
        self.counter = (used & 0xFF00) | int(d["FvNext"])
        if int(d["FvNext"]) < (used & 0xFF):
            self.counter = (self.counter + 0x100) & 0xFFFF
        return self.frame("ACK").signal_by_name("Result").values[int(d["Result"])]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dbc", required=True)
    ap.add_argument("--eds", required=True)
    ap.add_argument("--iface", default="vcan0")
    a = ap.parse_args()
    c = Client(a.dbc, a.eds, a.iface)
    c.learn()
    print("ok: FRESH_FW: boot token 0x%08X, command counter %d" % (c.token, c.counter))

    n = 0
    for index, sub, sec in c.objects():
        cs, data = c.upload(index, sub)
        assert cs != 0x80, "%04X sub %d %s: abort %s" % (index, sub, sec["ParameterName"],
                                                        c.abort_name(data))
        v = c.decode_value(sec, data, cs)
        if sec["AccessType"] == "rw":
            want = float(sec["DefaultValue"])
            assert abs(v - want) <= 1e-6 * max(1.0, abs(want)), \
                "%s = %r, EDS DefaultValue %r" % (sec["ParameterName"], v, want)
        n += 1
    print("ok: %d EDS objects read, typed by DataType; parameters at their DefaultValue" % n)

    def obj(name):
        for index, sub, sec in c.objects():
            if sec["ParameterName"] == name:
                return index, sec
        raise KeyError(name)

    idx, sec = obj("phase_kp")
    assert c.download(idx, c.encode_value(sec, 900.0))[0] == 0x60, "phase_kp write"
    assert abs(c.decode_value(sec, c.upload(idx)[1], 0x43) - 900.0) < 1e-3
    idx, sec = obj("spinup_timeout_us")
    big = 20000001  # beyond 2^24: a REAL32 would lose the last count
    assert int(sec["DataType"], 16) == 0x0007
    assert c.download(idx, big)[0] == 0x60, "spinup_timeout_us write"
    assert c.upload(idx)[1] == big, "integer object not exact"
    cs, code = c.download(idx, int(float(sec["HighLimit"])) + 1)
    assert cs == 0x80 and c.abort_name(code) == "ABORT_RANGE", (cs, hex(code))
    cs, code = c.download(idx, 12345, sealed=False)
    assert cs == 0x80 and c.abort_name(code) == "ABORT_NOT_FRESH", (cs, hex(code))
    print("ok: sealed writes exact (REAL32 900, UNSIGNED32 %d); above HighLimit: %s; "
          "unsealed: %s" % (big, c.abort_name(0x06090030), c.abort_name(0x08000020)))

    r = c.cmd("START", OmegaRef=94.25, F_Omega=1)
    assert r == "APPLIED", r
    states = c.frame("STATUS").signal_by_name("State").values
    locked = {v: k for k, v in states.items()}["LOCKED"]
    c.recv("STATUS", lambda d: d["State"] == locked, timeout=120)
    print("ok: CMD START (sealed from the DBC's rule): %s; STATUS State %s" % (r, states[locked]))
    r = c.cmd("STOP")
    assert r == "APPLIED", r
    print("ok: CMD STOP: %s" % r)
    c.bus.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
