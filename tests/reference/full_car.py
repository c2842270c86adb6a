"""Full car, 7 DOF (models/full-car.toml, thesis 002 Table 4.1 + assumed inertias):
reference values computed independently with numpy/scipy.

Run: python3 tests/reference/full_car.py   (prints Markdown; run_all.py collects it)

q = [heave z, pitch th (nose up), roll ph (left side up), fr_wheel, fl_wheel, rr_wheel, rl_wheel].
Corner points (x, y), y positive left: fr (a, -t), fl (a, t), rr (-b, -t), rl (-b, t).
Body corner displacement z_i = z + x_i th + y_i ph; deflection d_i = z_i - zu_i.
Newton:
  ms z''  = -sum_i (k d_i + c d_i')
  Jp th'' = -sum_i x_i (k d_i + c d_i')
  Jr ph'' = -sum_i y_i (k d_i + c d_i')
  mu zu_i'' = k d_i + c d_i' - kt (zu_i - r_i) - u_i   (and +u_i on the body corner)
"""
import sys

sys.dont_write_bytecode = True
import os

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np

from refcommon import (assemble, cplx, damped_lines, damped_modes, f, first_order, mat, md_block, undamped_modes, vec)

ms, mu, a, b, t = 500.0, 60.0, 0.3104, 0.3104, 0.1527
k, c, kt = 36927.0, 4000.0, 190000.0
Jp, Jr = 60.0, 20.0   # assumptions (not in the thesis)
DOFS = ["heave", "pitch", "roll", "fr_wheel", "fl_wheel", "rr_wheel", "rl_wheel"]
CORNERS = ["fr", "fl", "rr", "rl"]
XY = {"fr": (a, -t), "fl": (a, t), "rr": (-b, -t), "rl": (-b, t)}


def hand(s):
    """Written out term by term for stiffness-like coefficient s (k or c) at every corner."""
    return np.array([
        # heave        pitch              roll        fr      fl      rr      rl
        [4 * s,        s * (2 * a - 2 * b), 0.0,         -s,     -s,     -s,     -s],
        [s * (2 * a - 2 * b), s * (2 * a * a + 2 * b * b), 0.0, -s * a, -s * a, s * b, s * b],
        [0.0,          0.0,                4 * s * t * t, s * t, -s * t, s * t, -s * t],
        [-s,           -s * a,             s * t,       s,      0.0,    0.0,    0.0],
        [-s,           -s * a,             -s * t,      0.0,    s,      0.0,    0.0],
        [-s,           s * b,              s * t,       0.0,    0.0,    s,      0.0],
        [-s,           s * b,              -s * t,      0.0,    0.0,    0.0,    s],
    ])


M = np.diag([ms, Jp, Jr, mu, mu, mu, mu])
C = hand(c)
K = hand(k) + np.diag([0, 0, 0, kt, kt, kt, kt])
Kr = np.zeros((7, 4))
Bu = np.zeros((7, 4))
for j, cn in enumerate(CORNERS):
    Kr[3 + j, j] = kt
    x, y = XY[cn]
    Bu[:3, j] = [1.0, x, y]   # +u on the body corner (generalised force 1, x, y)
    Bu[3 + j, j] = -1.0       # -u on the wheel

# energy cross-check: deflection vector of corner i is [1, x_i, y_i, -e_i]
els_k, els_c = [], []
for j, cn in enumerate(CORNERS):
    x, y = XY[cn]
    g = np.zeros(7)
    g[:3] = [1, x, y]
    g[3 + j] = -1
    els_k.append((k, g))
    els_c.append((c, g))
    gt = np.zeros(7)
    gt[3 + j] = 1
    els_k.append((kt, gt))
assert np.allclose(K, assemble(7, els_k), rtol=1e-15, atol=1e-9)
assert np.allclose(C, assemble(7, els_c), rtol=1e-15, atol=1e-9)

A = first_order(M, C, K)
blocks = []
L = [f"source (Table 4.1): ms = {f(ms)} kg, mu = {f(mu)} kg each, a = {f(a)} m, b = {f(b)} m, t (half-track) = {f(t)} m,",
     f"  k = {f(k)} N/m, c = {f(c)} N s/m, kt = {f(kt)} N/m at every corner; assumed Jp = {f(Jp)} kg m^2, Jr = {f(Jr)} kg m^2",
     f"DOF order: {DOFS}; road inputs [fr, fl, rr, rl]; actuators [u_fr, u_fl, u_rr, u_rl]", "",
     mat("M", M, DOFS), mat("C", C, DOFS), mat("K", K, DOFS),
     mat("K_r", Kr, DOFS, ["fr", "fl", "rr", "rl"]), "C_r = 0",
     mat("B_u", Bu, DOFS, ["u_fr", "u_fl", "u_rr", "u_rl"])]
blocks.append(md_block("Full car: matrices", L))

fr, Phi, w2 = undamped_modes(M, K)
L = ["undamped (eigh(K, M)), mass-normalised shapes, largest entry positive. The 7 frequencies are distinct, so each",
     "shape is unique up to sign; entries of order 1e-17 are round-off zeros (heave, pitch and roll decouple because a = b)."]
for j in range(len(fr)):
    L.append(f"  mode {j + 1}: f = {f(fr[j])} Hz, shape {dict(zip(DOFS, map(float, Phi[:, j])))}")
L.append(f"  check max |Phi^T M Phi - I| = {f(np.max(np.abs(Phi.T @ M @ Phi - np.eye(7))))}")
L.append("  undamped frequencies only: " + vec(fr))
pairs, reals, lam = damped_modes(A)
L.append("damped (eigenvalues of A): pairs with Im > 0 by frequency, then real eigenvalues:")
L += damped_lines(A, M, DOFS)
L.append(f"  all 14 eigenvalues sorted by (|lam|, Im): " + ", ".join(cplx(z) for z in sorted(lam, key=lambda z: (round(abs(z), 9), z.imag))))
blocks.append(md_block("Full car: modes", L))

if __name__ == "__main__":
    print("\n".join(blocks))
