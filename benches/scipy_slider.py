"""The work of one slider move in a SciPy script, for comparison with `suspension-lab bench`:
re-assemble the full car with one parameter changed, the exact (ZOH) step response over 5 s at
1 kHz (scipy.signal.lsim), a 400-point Bode plot (scipy.signal.freqresp) and the modes
(scipy.linalg.eigh + numpy eig). Run: python3 benches/scipy_slider.py  (needs numpy, scipy).
Not part of the test suite."""
import time
import numpy as np
import scipy.linalg as sla
import scipy.signal as sig

a = b = 0.3104; t = 0.1527; ms, mu, k, kt = 500.0, 60.0, 36927.0, 190000.0; Jp, Jr = 60.0, 20.0
XY = [(a, -t), (a, t), (-b, -t), (-b, t)]

def rerun(c):
    M = np.diag([ms, Jp, Jr, mu, mu, mu, mu])
    K = np.zeros((7, 7)); C = np.zeros((7, 7)); Kr = np.zeros((7, 4))
    for j, (x, y) in enumerate(XY):
        g = np.zeros(7); g[:3] = [1, x, y]; g[3 + j] = -1
        K += k * np.outer(g, g); C += c * np.outer(g, g)
        K[3 + j, 3 + j] += kt; Kr[3 + j, j] = kt
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((7, 7)), np.eye(7)], [-Minv @ K, -Minv @ C]])
    B = np.vstack([np.zeros((7, 4)), Minv @ Kr])
    Cout = np.zeros((1, 14)); Cout[0, 0] = 1.0
    sys = sig.StateSpace(A, B[:, :1], Cout, np.zeros((1, 1)))
    tt = np.arange(5001) * 1e-3
    _, y, _ = sig.lsim(sys, np.full(5001, 0.05), tt, interp=False)
    w = 2 * np.pi * np.logspace(-1, 2, 400)
    _, h = sig.freqresp(sys, w)
    sla.eigh(K, M); np.linalg.eigvals(A)
    return y.sum() + np.abs(h).sum()

for _ in range(5):
    rerun(4000.0)
times = []
for i in range(50):
    t0 = time.perf_counter(); rerun(4000.0 * (1 + 0.001 * i)); times.append(time.perf_counter() - t0)
print(f"scipy full-car slider re-run: median {np.median(times) * 1e3:.2f} ms over {len(times)} runs")
