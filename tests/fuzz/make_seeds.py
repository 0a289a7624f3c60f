#!/usr/bin/python3
"""Seed inputs of the fuzz corpora (tests/fuzz/corpus/NAME/seed-*): one valid example of each
input shape, so that the fuzzers start inside the interesting states. Run from anywhere:
    /usr/bin/python3 tests/fuzz/make_seeds.py
Frames are built here from the layouts of protocol/include/vp/proto.h (CRC-8 SAE J1850)."""
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))


def crc8(fid, data):
    crc = 0xFF
    for b in [fid & 0xFF, (fid >> 8) & 0xFF] + list(data):
        crc ^= b
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1D) & 0xFF if crc & 0x80 else (crc << 1) & 0xFF
    return crc ^ 0xFF


def e2e(fid, payload, counter, flags=0):
    """payload without the counter/flags and CRC bytes"""
    d = bytes(payload) + bytes([(counter & 0x0F) | (flags & 0xF0)])
    return d + bytes([crc8(fid, d)])


def frame12(fid, data, fl=0):
    d = bytes(data) + bytes(8 - len(data))
    return struct.pack('<HBB', fid, len(data), fl) + d


def write(name, tag, blob):
    d = os.path.join(HERE, 'corpus', name)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, 'seed-' + tag), 'wb') as f:
        f.write(blob)


def proto_seeds():
    frames = [
        (0x080, e2e(0x080, b'', 3, 0x30)),
        (0x181, e2e(0x181, b'\x01\x02\x03\xff\xff\xff', 3, 0x10)),
        # ENCF: ENC in 1/16 count, Pos2 1234 + 9/16, Pos3 0xFFFFFF (2^20 - 1/16), index 3
        (0x1C1, e2e(0x1C1, (1234 * 16 + 9).to_bytes(3, 'little') + b'\xff\xff\xff', 3, 0x20)),
        (0x281, e2e(0x281, struct.pack('<hh', 1200, -800), 4, 0x10)),
        (0x381, e2e(0x381, struct.pack('<hh', 8000, -8000), 4)),
        (0x182, e2e(0x182, struct.pack('<hh', 5800, -5800), 5, 0x30)),
        (0x282, e2e(0x282, struct.pack('<BBhh', 3, 0, -18000 + 1, 9425), 6, 0x10)),
        (0x382, e2e(0x382, struct.pack('<HHh', 8060, 8060, -8990), 7, 0x10)),
        (0x482, e2e(0x482, struct.pack('<hhH', 2000, -15, 0x1FF), 8, 0x70)),
        (0x202, e2e(0x202, struct.pack('<BBhh', 1, 0, 9425, 2000), 9, 0x30)),
        (0x1C2, e2e(0x1C2, bytes([1, 9, 0, 2, 0, 0]), 10)),
        (0x702, b'\x05'),
        (0x082, struct.pack('<HBBI', 0x8100, 1, 2, 1234)),
        (0x602, struct.pack('<BHBf', 0x23, 0x200C, 0, 30.0)),
        (0x582, struct.pack('<BHBI', 0x80, 0x2000, 0, 0x06090030)),
    ]
    write('proto', 'all-frames', b''.join(frame12(i, d) for i, d in frames))


def canlog_seeds():
    lines = ['(1436509052.249713) vcan0 181#0011223344556677\n', '(0.5) can0 202#R\n',
             '(12.000001) vcan0 12345678#DEADBEEF T\n', '(1.000000) vcan0 20000004#0000000000000000\n',
             '(3.3) vcan1 7FF#r8 R\n']
    for i, line in enumerate(lines):
        write('canlog', 'line%d' % i, line.encode())


def fw_core_seeds():
    start = bytes([5, 200, 0x10, 0x27])  # START, omega 4000 + 50*200 cNm, gamma
    run = bytes([0x80, 250])  # 251*8 ticks
    stop = bytes([4, 2, 0, 0, 0, 0, 0, 0])
    write('fw_core', 'start-run', start + run)
    write('fw_core', 'start-lock-stop', start + run + stop + run)
    sdo_all = b''.join(bytes([6, i, 0x80]) + struct.pack('<f', 1.5) for i in range(0x38))
    write('fw_core', 'sdo-writes', start + run + sdo_all + run)
    orbit = bytes([4, 4, 0x60, 1]) + struct.pack('<hh', 0, 3000)
    write('fw_core', 'orbit', start + run + orbit + run + run)
    # reproducers of the defects found (issue 11), named for what they broke
    tau = bytes([6, 0x0C, 0x20]) + struct.pack('<H', 1005)  # tau_max = 5 (small integer)
    drop_enc = bytes([9, 2])
    write('fw_core', 'defect-tau-max-without-enc', start + run + tau + drop_enc + bytes([0, 3]))
    bad_cmd = bytes([4, 5, 0x30, 0]) + struct.pack('<hh', 100, 100)  # Cmd 5: no such command
    write('fw_core', 'defect-ack-of-unknown-cmd', bytes([0, 2]) + bad_cmd + bytes([0, 2]))
    cpr = bytes([6, 0x00, 0x20]) + struct.pack('<H', 1016)  # counts_per_rev = 16 in IDLE
    write('fw_core', 'defect-cpr-status-range', bytes([0, 2]) + cpr + bytes([9, 2]) * 30)
    raw = bytes([8]) + struct.pack('<HBB', 0x080, 2, 0x80) + bytes(8)
    write('fw_core', 'raw-sync', start + raw + run)


def fw_params_seeds():
    ini = b'; tuned\n[fw]\nphase_kp = 900\nphase_ki = 20000\ntau_max = 40 ; N m\nomega_ref=60\n'
    write('fw_params', 'ini', b'\x01' + ini)
    write('fw_params', 'kv', b'\x00phase_kp=900\norbit_deadband_deg=0.1\ncounts_per_rev=4096\n')


def replay_seeds():
    ln = ['(0.001000) vcan0 080#0335\n', '(0.001000) vcan0 181#000000000000' + '%02X%02X\n',
          '(0.001000) vcan0 182#000000000003' + '%02X\n']
    sync = e2e(0x080, b'', 0, 0x30)
    enc = e2e(0x181, bytes(6), 0)
    tq = e2e(0x182, bytes(4), 0)
    log = ''.join('(0.%06d) vcan0 %03X#%s\n' % (1000 + 1000 * k, fid, d.hex().upper())
                  for k in range(3) for fid, d in ((0x080, sync), (0x181, enc), (0x182, tq)))
    del ln
    write('replay', 'three-ticks', log.encode())
    write('replay', 'binary', b'(0.1) vcan0 080#00\xff\xfe\x01\n')


def plant_params_seeds():
    """byte 0: bit 0 INI / KEY=VALUE lines; byte 1: torque command (0x80 = 0 N m)"""
    write('plant_params', 'ini', b'\x01\x90[plant]\nm1 = 55\nm2 = 2.5\n[drive]\nmode = torque\n'
          b'torque = 5\n[sim]\nduration = 1\n')
    write('plant_params', 'kv', b'\x00\x80m1=60\nk2=1e5\ndrive.mode=speed\ndrive.speed_hz=10\n')
    # issue 11 reproducers: m2/m3 so small that the state turned NaN, a header without ']',
    # binary text in a value
    write('plant_params', 'defect-m2-tiny', b'\x00\x80m2=1e-55\n')
    write('plant_params', 'defect-m3-event', b'\x00\x80event=0.0001 m3 1e-55\n')
    write('plant_params', 'defect-header', b'\x01\x80[plant]\nm1 = 50\n[drive\nturbo = 1\n')
    write('plant_params', 'binary', b'\x00\x80m1=\x01\xff\x80\n')


if __name__ == '__main__':
    proto_seeds()
    canlog_seeds()
    fw_core_seeds()
    fw_params_seeds()
    replay_seeds()
    plant_params_seeds()
