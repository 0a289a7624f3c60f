#!/usr/bin/env python3
"""vp-sim against an independent solution of the paper's model (numpy only).

The reference is written from ../shared/paper.md alone, not from the plant's code:
Eq. (1) exact crank-slider base motion s_i(phi_i - theta_i), Eq. (3)-(4) with
q = [x1 y1 u2 u3], F_i = k_i Delta_i + c_i dDelta_i/dt, Delta_i = u_i - (s_i - mean s_i),
ideal drives phi3 = w t, phi2 = w t + gamma. The periodic steady state is solved by
harmonic balance on the FFT of the exact s_i (the system is linear, so this is exact
up to the truncation, here 60 harmonics). Metrics: fundamental X, Y (x1 ~ X cos(wt + psi_x)),
Delta = psi_y - psi_x, peak-to-peak x and y, major-axis angle (direction of the largest
width of the orbit, modulo 180 deg) and minor/major ratio (width across the major axis
over the major width).

For every Fig. 2 preset both the time-domain and the frequency-domain result of
`vp-sim --summary` must agree: X, Y, ptp within 0.2 % (of the larger amplitude for a
vanishing one), Delta within 0.2 deg (where X and Y are both non-zero), the major-axis
angle within 0.2 deg (not for the near-circle, where it is ill-conditioned), ratio
within 0.002.  usage: test_paper_reference.py VP_SIM
"""
import json
import subprocess
import sys

import numpy as np

BASE = dict(m1=50.0, kx=1e5, ky=1e5, cx=224.0, cy=224.0, m2=5.0, m3=5.0, k2=5e4, k3=5e4,
            c2=100.0, c3=100.0, r2=0.02, r3=0.02, l2=0.10, l3=0.10, f=15.0, gamma=-90.0,
            th2=-135.0, th3=-45.0)  # Section 3
PRESETS = {  # Fig. 2 (a) lines, (b) closed orbits
    "vertical": dict(gamma=-90.0),
    "horizontal": dict(gamma=90.0),
    "inclined-line": dict(gamma=-90.0, r2=0.01, r3=0.03),
    "tall-ellipse": dict(gamma=-60.0),
    "wide-ellipse": dict(gamma=60.0),
    "inclined-ellipse": dict(gamma=-60.0, th2=-110.0, th3=-20.0),
    "circle": dict(gamma=0.0),
}


def slider(a, r, l):
    return r * np.cos(a) + np.sqrt(l * l - (r * np.sin(a)) ** 2)  # Eq. (1)


def steady_state(p, n=1024, nh=60):
    w = 2 * np.pi * p["f"]
    t = np.arange(n) / n / p["f"]
    g, t2, t3 = np.radians([p["gamma"], p["th2"], p["th3"]])
    s = np.array([slider(w * t + g - t2, p["r2"], p["l2"]), slider(w * t - t3, p["r3"], p["l3"])])
    s -= s.mean(axis=1, keepdims=True)
    c2, s2, c3, s3 = np.cos(t2), np.sin(t2), np.cos(t3), np.sin(t3)
    M = np.array([[p["m1"], 0, 0, 0], [0, p["m1"], 0, 0],
                  [p["m2"] * c2, p["m2"] * s2, p["m2"], 0], [p["m3"] * c3, p["m3"] * s3, 0, p["m3"]]])
    def coupling(kx, ky, k2, k3):
        return np.array([[kx, 0, -k2 * c2, -k3 * c3], [0, ky, -k2 * s2, -k3 * s3],
                         [0, 0, k2, 0], [0, 0, 0, k3]])
    K = coupling(p["kx"], p["ky"], p["k2"], p["k3"])
    C = coupling(p["cx"], p["cy"], p["c2"], p["c3"])
    def drive(a2, a3):
        return np.array([[-a2 * c2, -a3 * c3], [-a2 * s2, -a3 * s3], [a2, 0], [0, a3]])
    Bk, Bc = drive(p["k2"], p["k3"]), drive(p["c2"], p["c3"])
    S = np.fft.rfft(s, axis=1) / n
    Q = np.zeros((4, S.shape[1]), complex)
    for k in range(1, nh + 1):
        jw = 1j * k * w
        Q[:, k] = np.linalg.solve(K + jw * C - (k * w) ** 2 * M, (Bk + jw * Bc) @ S[:, k])
    q = np.fft.irfft(Q * n, n=n, axis=1)
    return q[0], q[1], 2 * Q[0, 1], 2 * Q[1, 1]


def metrics(x, y, cx, cy):
    ang = np.radians(np.linspace(-90, 90, 180001)[1:])
    def width(a):
        out = np.empty(len(a))
        for i in range(0, len(a), 4000):
            pr = np.outer(np.cos(a[i:i + 4000]), x) + np.outer(np.sin(a[i:i + 4000]), y)
            out[i:i + 4000] = pr.max(axis=1) - pr.min(axis=1)
        return out
    W = width(ang)
    i = int(np.argmax(W))
    wperp = width(np.array([ang[i] + np.pi / 2]))[0]
    d = (np.degrees(np.angle(cy) - np.angle(cx)) + 180) % 360 - 180
    return dict(X_mm=abs(cx) * 1e3, Y_mm=abs(cy) * 1e3, Delta_deg=d, ptp_x_mm=np.ptp(x) * 1e3,
                ptp_y_mm=np.ptp(y) * 1e3, major_deg=np.degrees(ang[i]), axis_ratio=wperp / W[i])


def wrapdiff(a, b, per):
    return abs((a - b + per / 2) % per - per / 2)


def main():
    sim = sys.argv[1]
    bad = 0
    for name, over in PRESETS.items():
        p = dict(BASE, **over)
        ref = metrics(*steady_state(p))
        out = subprocess.run([sim, "--preset", name, "--duration", "12", "--summary"],
                             check=True, capture_output=True, text=True).stdout
        got = json.loads(out)
        amp = max(ref["X_mm"], ref["Y_mm"])
        for part in ("time", "freq"):
            v = got[part]
            errs = []
            for k in ("X_mm", "Y_mm"):
                errs.append((k, abs(v[k] - ref[k]) / max(ref[k], 1e-3 * amp), 2e-3))
            for k in ("ptp_x_mm", "ptp_y_mm"):
                errs.append((k, abs(v[k] - ref[k]) / max(ref[k], 2e-3 * amp), 2e-3))
            if min(ref["X_mm"], ref["Y_mm"]) > 1e-3 * amp:
                errs.append(("Delta_deg", wrapdiff(v["Delta_deg"], ref["Delta_deg"], 360), 0.2))
            elif v["Delta_deg"] is not None:
                errs.append(("Delta_deg (null expected for a line along an axis)", 1.0, 0.0))
            if name != "circle":
                errs.append(("major_deg", wrapdiff(v["major_deg"], ref["major_deg"], 180), 0.2))
            errs.append(("axis_ratio", abs(v["axis_ratio"] - ref["axis_ratio"]), 2e-3))
            for k, e, tol in errs:
                if not e <= tol:
                    print(f"FAIL {name} {part} {k}: vp-sim {v.get(k.split()[0])} reference "
                          f"{ref.get(k.split()[0])} (error {e:.3g} > {tol})")
                    bad += 1
        print(f"ok: {name:17s} X {ref['X_mm']:9.5f} Y {ref['Y_mm']:9.5f} Delta {ref['Delta_deg']:9.3f} "
              f"major {ref['major_deg']:8.3f} ratio {ref['axis_ratio']:.5f} | vp-sim freq X "
              f"{got['freq']['X_mm']:9.5f} Y {got['freq']['Y_mm']:9.5f}")
    if bad:
        print(f"{bad} mismatches against the independent reference")
        return 1
    print("all presets agree with the independent harmonic-balance reference")
    return 0


if __name__ == "__main__":
    sys.exit(main())
