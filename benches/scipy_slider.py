"""The work of one slider move in Python, for comparison with `suspension-lab bench full-car`:
re-assemble the full car with one parameter changed, the step response over 5 s at 1 kHz of one
output, a 400-point Bode plot of one input/output pair and the modes, done two ways:

- lsim: scipy.signal.lsim (interp=False) for the step, scipy.signal.freqresp for the Bode plot;
- modal: a vectorised NumPy script on the modal form (one numpy.linalg.eig of A; the step
  response as a sum of modes e^{λt} evaluated on the whole time grid at once; the Bode plot
  as D + Σ rᵢ/(jω − λᵢ) over the whole frequency grid at once), the careful peer of issue 11.

Both also compute the undamped modes (scipy.linalg.eigh) and the eigenvalues of A. Each
variant is timed over 50 runs after 5 warm-up runs; medians are printed, and `--json` prints
them as one object. Run: python3 benches/scipy_slider.py [--json]  (needs numpy, scipy).
With `--lab PATH` (a release build of suspension-lab) the script also runs
`PATH bench full-car --json` between its own measurements, three rounds, and prints the
ratios lsim/lab and modal/lab of each round: the side-by-side comparison of issue 11.
Not part of the test suite."""
import json
import subprocess
import sys
import time
import numpy as np
import scipy.linalg as sla
import scipy.signal as sig

a = b = 0.3104; t = 0.1527; ms, mu, k, kt = 500.0, 60.0, 36927.0, 190000.0; Jp, Jr = 60.0, 20.0
XY = [(a, -t), (a, t), (-b, -t), (-b, t)]
TT = np.arange(5001) * 1e-3
W = 2 * np.pi * np.logspace(-1, 2, 400)


def assemble(c):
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
    return M, K, A, B, Cout


def rerun_lsim(c):
    M, K, A, B, Cout = assemble(c)
    sys_ = sig.StateSpace(A, B[:, :1], Cout, np.zeros((1, 1)))
    _, y, _ = sig.lsim(sys_, np.full(5001, 0.05), TT, interp=False)
    _, h = sig.freqresp(sys_, W)
    sla.eigh(K, M); np.linalg.eigvals(A)
    return y.sum() + np.abs(h).sum()


def rerun_modal(c):
    M, K, A, B, Cout = assemble(c)
    lam, V = np.linalg.eig(A)
    Vinv = np.linalg.inv(V)
    cv = Cout @ V                      # 1 x n
    wb = Vinv @ B[:, 0]                # n
    # step of height 0.05 from rest: z(t) = wb·h·(e^{λt} − 1)/λ
    z = (wb * 0.05 / lam)[:, None] * (np.exp(np.outer(lam, TT)) - 1.0)
    y = (cv @ z).real[0]
    r = cv[0] * wb                     # residues
    h = (r[None, :] / (1j * W[:, None] - lam[None, :])).sum(axis=1)
    sla.eigh(K, M)
    return y.sum() + np.abs(h).sum()


def median_ms(f):
    for _ in range(5):
        f(4000.0)
    times = []
    for i in range(50):
        t0 = time.perf_counter(); f(4000.0 * (1 + 0.001 * i)); times.append(time.perf_counter() - t0)
    return float(np.median(times) * 1e3)


# the two scripts compute the same step response
_, _, A0, B0, C0 = assemble(4000.0)
_, y_ref, _ = sig.lsim(sig.StateSpace(A0, B0[:, :1], C0, np.zeros((1, 1))), np.full(5001, 0.05), TT, interp=False)
M0, K0, _, _, _ = assemble(4000.0)
lam0, V0 = np.linalg.eig(A0)
wb0 = np.linalg.inv(V0) @ B0[:, 0]
y_modal = ((C0 @ V0) @ ((wb0 * 0.05 / lam0)[:, None] * (np.exp(np.outer(lam0, TT)) - 1.0))).real[0]
assert np.max(np.abs(y_modal - y_ref)) <= 1e-9 * np.max(np.abs(y_ref)), "modal script disagrees"
if "--lab" in sys.argv:
    lab = sys.argv[sys.argv.index("--lab") + 1]
    for round_ in range(3):
        lsim = median_ms(rerun_lsim)
        out = subprocess.run([lab, "bench", "full-car", "--json"], capture_output=True, text=True, check=True)
        lab_ms = json.loads(out.stdout)["median_s"] * 1e3
        modal = median_ms(rerun_modal)
        print(f"round {round_ + 1}: lab {lab_ms:.3f} ms, scipy lsim {lsim:.2f} ms ({lsim / lab_ms:.0f}x), "
              f"numpy modal {modal:.2f} ms ({modal / lab_ms:.0f}x)")
    sys.exit(0)
res = {"lsim_ms": median_ms(rerun_lsim), "modal_ms": median_ms(rerun_modal)}
if "--json" in sys.argv:
    print(json.dumps(res))
else:
    print(f"scipy lsim full-car slider re-run: median {res['lsim_ms']:.2f} ms over 50 runs")
    print(f"numpy modal full-car slider re-run: median {res['modal_ms']:.2f} ms over 50 runs")
