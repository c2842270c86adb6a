"""The SciPy peer of `suspension-lab bench full-car --physics nonlinear` (issue 21): the script a
student would write for the nonlinear full car on the lessons' 5 cm bump at 10 m/s over 5 s.

models/full-car.toml's values (body 500 kg, Jp 60, Jr 20 kg m^2, wheels 60 kg, a = b = 0.3104 m,
half-track 0.1527 m, k 36927 N/m, c 4000 N s/m, kt 190000 N/m at every corner), its equations
from Newton's law with the tyres that only push, N = max(0, kt (delta_static + r - z_wheel)),
the rear wheels seeing the bump (a + b)/speed later; one `solve_ivp` call, RK45 at rtol 1e-8
(atol 1e-10), samples every ms (t_eval), no event location: what a student writes.

Timed over --runs runs (default 20) after 2 warm-up runs; the median is printed. With
`--lab PATH` (a release build of suspension-lab) the script runs
`PATH bench full-car --physics nonlinear --road ROAD --t-end 5 --json` between its own
measurements, three rounds, and prints the ratio SciPy / lab of each round: the side-by-side
comparison of issue 21. `--json` prints the figures as one object. Needs numpy and scipy.
Run through scripts/bench_nonlinear.sh. Not part of the test suite.
"""
import argparse
import json
import subprocess
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp

ROAD = "bump:height=0.05,length=0.5,speed=10,at=0.5"
G = 9.81
ms, Jp, Jr, mu = 500.0, 60.0, 20.0, 60.0
a = b = 0.3104
tw = 0.1527
k, c, kt = 36927.0, 4000.0, 190000.0
X = np.array([a, a, -b, -b])          # corners fr, fl, rr, rl
Y = np.array([-tw, tw, -tw, tw])
H, L, V, AT = 0.05, 0.5, 10.0, 0.5
DELAY = np.array([0.0, 0.0, (a + b) / V, (a + b) / V])
# statics (a = b, symmetric): each spring carries a quarter of the body, each tyre that and a wheel
P = ms * G / 4
D_STATIC = (P + mu * G) / kt
T = np.arange(5001) * 1e-3


def road(t):
    s = V * (t - AT - DELAY)
    on = (s > 0) & (s < L)
    return np.where(on, H * 0.5 * (1 - np.cos(2 * np.pi * s / L)), 0.0)


def rhs(t, y):
    z, th, ph = y[0], y[1], y[2]
    zw = y[3:7]
    vz, vth, vph = y[7], y[8], y[9]
    vw = y[10:14]
    d = z + X * th + Y * ph - zw            # suspension extension at each corner
    dd = vz + X * vth + Y * vph - vw
    F = -k * d - c * dd                      # force on the body at each corner, up
    N = np.maximum(0.0, kt * (D_STATIC + road(t) - zw))
    acc = np.empty(14)
    acc[:7] = y[7:]
    acc[7] = F.sum() / ms
    acc[8] = (F * X).sum() / Jp
    acc[9] = (F * Y).sum() / Jr
    acc[10:14] = (-mu * G - P - F + N) / mu
    return acc


def solve(method="RK45", rtol=1e-8, atol=1e-10):
    # max_step: from rest the right-hand side is 0 until the bump, the error estimate is 0 and
    # RK45 grows its step past the 50 ms bump (50 right-hand sides, a flat answer): a student
    # who looks at the plot caps the step at a fifth of the bump's duration
    return solve_ivp(rhs, (0.0, 5.0), np.zeros(14), method=method, rtol=rtol, atol=atol,
                     t_eval=T, max_step=L / V / 5)


def time_scipy(runs):
    for _ in range(2):
        solve()
    ts = []
    for _ in range(runs):
        t0 = time.perf_counter()
        sol = solve()
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts)), sol


def time_lab(lab):
    out = subprocess.run([lab, "bench", "full-car", "--physics", "nonlinear", "--road", ROAD,
                          "--t-end", "5", "--json"], check=True, capture_output=True, text=True)
    return json.loads(out.stdout)["median_s"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--lab")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    rounds = []
    for _ in range(3 if args.lab else 1):
        lab = time_lab(args.lab) if args.lab else None
        py, sol = time_scipy(args.runs)
        rounds.append({"scipy_s": py, "lab_s": lab, "ratio": py / lab if lab else None})
    front = sol.y[0] + a * sol.y[1]
    # how right the student's answer is: against DOP853 at rtol 1e-12 (the kinks unlocated,
    # so this is a check of the peer, not a reference)
    tight = solve("DOP853", 1e-12, 1e-14)
    err = float(np.abs(sol.y[:7] - tight.y[:7]).max())
    info = {"road": ROAD, "method": "RK45 rtol 1e-8 atol 1e-10, t_eval every 1 ms",
            "nfev": int(sol.nfev), "body_peak_m": float(sol.y[0].max()),
            "front_body_peak_m": float(front.max()), "max_abs_err_vs_dop853_m": err,
            "rounds": rounds}
    if args.json:
        print(json.dumps(info))
        return
    print(f"SciPy solve_ivp RK45 (rtol 1e-8), full car, {ROAD}, 5 s, samples every ms: "
          f"{sol.nfev} right-hand sides, heave peak {sol.y[0].max() * 1e3:.3f} mm, "
          f"max |RK45 - DOP853 at rtol 1e-12| {err:.1e} m")
    for i, r in enumerate(rounds):
        line = f"round {i + 1}: SciPy median {r['scipy_s'] * 1e3:.1f} ms"
        if r["lab_s"]:
            line += f", lab median {r['lab_s'] * 1e3:.3f} ms, ratio {r['ratio']:.0f}x"
        print(line)


if __name__ == "__main__":
    sys.exit(main())
