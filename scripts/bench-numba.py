#!/usr/bin/env python3
"""The disturbed PTC run of `paper-fig2` with a numba-compiled right-hand side in a hand-written
Dormand-Prince 5(4) loop, timed in rounds interleaved with `ptc`'s own run of the same case
(`target/release/examples/fig2_run`), minimum over rounds.

The closed loop is the paper's example as `ptc` simulates it: the printed two-link model (eqs.
33-35), the eq. 36 ITC (PD + g with joint limits, eq. 37), the eq. 19 transform with
kappa(t) = 20 t/(20 - t) (eq. 29), gains frozen at 19 s, and an integrated-noise disturbance
(sigma = 0.1 N m, 10 ms samples, sample instants as step boundaries), 50 s at rtol 1e-8,
atol 1e-10. The noise is drawn here with NumPy (`ptc` uses ChaCha8), so the two runs see
different disturbances of the same law.

Not run by the tests. Needs numba and NumPy, e.g. in a scratch virtual environment:
    python3 -m venv /tmp/numba-venv && /tmp/numba-venv/bin/pip install numba numpy
    cargo build --release -p ptc --example fig2_run
    /tmp/numba-venv/bin/python scripts/bench-numba.py [rounds]
"""

import math
import os
import subprocess
import sys
import time

import numpy as np
from numba import njit

DEG = math.pi / 180.0
G0 = 9.81
QD = np.array([90.0 * DEG, 0.0])
QMIN, QMAX, RHO, ETA = -3.0 * DEG, 3.0 * DEG, 0.5 * DEG, 1e-9
TAU, EPS = 20.0, 1.0


@njit(cache=True, fastmath=False)
def rhs(t, y, dist, h_s, out):
    q1, q2, v1, v2 = y[0], y[1], y[2], y[3]
    # disturbance: piecewise linear through the samples
    k = min(int(t / h_s), dist.shape[0] - 2)
    w = (t - k * h_s) / h_s
    d1 = dist[k, 0] + w * (dist[k + 1, 0] - dist[k, 0])
    d2 = dist[k, 1] + w * (dist[k + 1, 1] - dist[k, 1])
    s1, c1 = math.sin(q1), math.cos(q1)
    s12, c12 = math.sin(q1 + q2), math.cos(q1 + q2)
    c2 = c12 * c1 + s12 * s1
    m11 = c2 + 2.16
    m12 = 0.5 * s12 * s1 + 0.25 * s12 * s12 + 0.33
    m22 = 0.25 * s12 * s12 + 0.33
    g1 = G0 * (1.5 * c1 + 0.5 * c12)
    g2 = G0 * 0.5 * c12
    # time scale (eq. 29, a = 20, b = c = 1) with time switching at tau - eps
    dt = min(t, TAU - EPS)
    hh = TAU - dt
    kd = 20.0 * TAU / (hh * hh)
    ratio = 2.0 / hh
    # ITC at (qd / kd, q): eq. 36 with gravity and the joint-limit potential on joint 2
    f1 = -0.1 * (q1 - 0.5 * math.pi) - v1 / kd + g1
    f2 = -0.1 * q2 - v2 / kd + g2
    dl = max(q2 - QMIN, RHO * 1e-6)
    if q2 - QMIN < RHO:
        f2 += ETA * (1.0 / dl - 1.0 / RHO) / (dl * dl)
    du = max(QMAX - q2, RHO * 1e-6)
    if QMAX - q2 < RHO:
        f2 -= ETA * (1.0 / du - 1.0 / RHO) / (du * du)
    kd2 = kd * kd
    u1 = kd2 * f1 + ratio * (m11 * v1 + m12 * v2) + (1.0 - kd2) * g1
    u2 = kd2 * f2 + ratio * (m12 * v1 + m22 * v2) + (1.0 - kd2) * g2
    # plant: C qd + g (eq. 34), then the 2x2 solve
    kc = -c12
    r1 = u1 + d1 - (kc * (v2 * v1 + (v1 + v2) * v2) + g1)
    r2 = u2 + d2 - (-kc * v1 * v1 + g2)
    det = m11 * m22 - m12 * m12
    out[0] = v1
    out[1] = v2
    out[2] = (m22 * r1 - m12 * r2) / det
    out[3] = (m11 * r2 - m12 * r1) / det


@njit(cache=True)
def run(dist, h_s, t_end, rtol, atol):
    a21 = 0.2
    a31, a32 = 3.0 / 40.0, 9.0 / 40.0
    a41, a42, a43 = 44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0
    a51, a52, a53, a54 = 19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0
    a61, a62, a63, a64, a65 = (9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0,
                               -5103.0 / 18656.0)
    a71, a73, a74, a75, a76 = 35.0 / 384.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0
    e1, e3, e4, e5, e6, e7 = (71.0 / 57600.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0,
                              22.0 / 525.0, -1.0 / 40.0)
    y = np.zeros(4)
    k = np.zeros((7, 4))
    yt = np.zeros(4)
    yn = np.zeros(4)
    t = 0.0
    h = 1e-4
    facold = 1e-4
    nfev = 0
    steps = 0
    rhs(t, y, dist, h_s, k[0])
    nfev += 1
    while t < t_end:
        # next stop: the next sample instant (or the switch, or the end)
        stop = (math.floor(t / h_s + 1e-9) + 1.0) * h_s
        if t < TAU - EPS < stop:
            stop = TAU - EPS
        stop = min(stop, t_end)
        while t < stop - 1e-12 * max(1.0, stop):
            last = t + h >= stop
            hh = stop - t if last else h
            for i in range(4):
                yt[i] = y[i] + hh * a21 * k[0, i]
            rhs(t + 0.2 * hh, yt, dist, h_s, k[1])
            for i in range(4):
                yt[i] = y[i] + hh * (a31 * k[0, i] + a32 * k[1, i])
            rhs(t + 0.3 * hh, yt, dist, h_s, k[2])
            for i in range(4):
                yt[i] = y[i] + hh * (a41 * k[0, i] + a42 * k[1, i] + a43 * k[2, i])
            rhs(t + 0.8 * hh, yt, dist, h_s, k[3])
            for i in range(4):
                yt[i] = y[i] + hh * (a51 * k[0, i] + a52 * k[1, i] + a53 * k[2, i] + a54 * k[3, i])
            rhs(t + 8.0 / 9.0 * hh, yt, dist, h_s, k[4])
            for i in range(4):
                yt[i] = y[i] + hh * (a61 * k[0, i] + a62 * k[1, i] + a63 * k[2, i] + a64 * k[3, i]
                                     + a65 * k[4, i])
            tn = stop if last else t + hh
            rhs(tn, yt, dist, h_s, k[5])
            for i in range(4):
                yn[i] = y[i] + hh * (a71 * k[0, i] + a73 * k[2, i] + a74 * k[3, i] + a75 * k[4, i]
                                     + a76 * k[5, i])
            rhs(tn, yn, dist, h_s, k[6])
            nfev += 6
            err = 0.0
            for i in range(4):
                ei = hh * (e1 * k[0, i] + e3 * k[2, i] + e4 * k[3, i] + e5 * k[4, i] + e6 * k[5, i]
                           + e7 * k[6, i])
                sc = atol + rtol * max(abs(y[i]), abs(yn[i]))
                err += (ei / sc) ** 2
            err = math.sqrt(err / 4.0)
            if err <= 1.0:
                fac = min(max(err ** 0.17 / facold ** 0.04 / 0.9, 0.1), 5.0)
                facold = max(err, 1e-4)
                t = tn
                y[:] = yn
                k[0, :] = k[6, :]
                steps += 1
                h = hh / fac
            else:
                h = hh / min(5.0, err ** 0.17 / 0.9)
    return y, nfev, steps


def disturbance(seed, h_s, t_end):
    rng = np.random.default_rng(seed)
    n = int(math.ceil(t_end / h_s))
    steps = 0.1 * h_s * rng.standard_normal((n, 2))
    return np.vstack([np.zeros((1, 2)), np.cumsum(steps, axis=0), np.zeros((1, 2))])


def main():
    rounds = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    repeats = 20
    dist = disturbance(1, 0.01, 50.0)
    dist[-1] = dist[-2]
    y, nfev, steps = run(dist, 0.01, 50.0, 1e-8, 1e-10)  # compiles
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    exe = os.path.join(root, "target", "release", "examples", "fig2_run")
    def ptc_min(*mode):
        out = subprocess.run([exe, str(repeats), *mode], check=True, capture_output=True,
                             text=True).stdout
        line = next(l for l in out.splitlines() if l.startswith("min seconds per run:"))
        return float(line.split(":")[1])

    best_numba, best_ptc, best_end = math.inf, math.inf, math.inf
    for _ in range(rounds):
        for _ in range(repeats):
            t0 = time.perf_counter()
            run(dist, 0.01, 50.0, 1e-8, 1e-10)
            best_numba = min(best_numba, time.perf_counter() - t0)
        best_ptc = min(best_ptc, ptc_min())
        best_end = min(best_end, ptc_min("end"))
    print(f"numba rhs + DP5(4) loop: {best_numba * 1e3:.2f} ms per run ({steps} steps, {nfev} rhs "
          f"evaluations, {best_numba / nfev * 1e9:.0f} ns per evaluation incl. the loop); "
          f"q(50) = {y[:2]}")
    print(f"ptc (fig2_run, 5 001 output rows with their torques): {best_ptc * 1e3:.2f} ms per run; "
          f"ratio {best_numba / best_ptc:.1f}x")
    print(f"ptc (fig2_run end, the final state as the loop above keeps it): {best_end * 1e3:.2f} ms "
          f"per run; ratio {best_numba / best_end:.1f}x")


if __name__ == "__main__":
    main()
