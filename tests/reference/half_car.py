"""Half car (models/half-car.toml, paper 000): reference values computed independently with numpy/scipy.

Run: python3 tests/reference/half_car.py   (prints Markdown; run_all.py collects it)

q = [heave z, pitch th (nose up), front_wheel zf, rear_wheel zr]. Body points: front at x = l1,
rear at x = -l2, so z_front = z + l1 th, z_rear = z - l2 th (lab convention; the paper works in
corner coordinates and its A matrix has errors, see docs/errata.md and lessons/10-sources.md).
Newton, with front deflection df = z + l1 th - zf and rear dr = z - l2 th - zr:
  ms z''   = -kf df - c df' - kr dr - c dr'
  J  th''  = -l1 (kf df + c df') + l2 (kr dr + c dr')
  mf zf''  =  kf df + c df' - ktf (zf - r_front)
  mr zr''  =  kr dr + c dr' - ktr (zr - r_rear)
"""
import sys

sys.dont_write_bytecode = True
import os

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np
import scipy.linalg as sla
from scipy.optimize import brentq

from refcommon import (assemble, cplx, damped_lines, damped_modes, f, first_order, input_matrix, mat, md_block,
                       step_state, undamped_modes, vec)

ms, J, mf, mr, l1, l2 = 600.0, 730.0, 45.0, 45.0, 1.29, 1.26
kf = kr = 18000.0
ktf = ktr = 180000.0
DOFS = ["heave", "pitch", "front_wheel", "rear_wheel"]
STATES = DOFS + [d + "_velocity" for d in DOFS]


def build(c):
    M = np.diag([ms, J, mf, mr])
    K = np.array([[kf + kr, kf * l1 - kr * l2, -kf, -kr],
                  [kf * l1 - kr * l2, kf * l1 ** 2 + kr * l2 ** 2, -kf * l1, kr * l2],
                  [-kf, -kf * l1, kf + ktf, 0.0],
                  [-kr, kr * l2, 0.0, kr + ktr]])
    C = np.array([[2 * c, c * l1 - c * l2, -c, -c],
                  [c * l1 - c * l2, c * l1 ** 2 + c * l2 ** 2, -c * l1, c * l2],
                  [-c, -c * l1, c, 0.0],
                  [-c, c * l2, 0.0, c]])
    Kr = np.array([[0.0, 0.0], [0.0, 0.0], [ktf, 0.0], [0.0, ktr]])   # columns: front, rear
    # energy cross-check: deflection vectors
    gf, gr = [1, l1, -1, 0], [1, -l2, 0, -1]
    assert np.allclose(K, assemble(4, [(kf, gf), (kr, gr), (ktf, [0, 0, 1, 0]), (ktr, [0, 0, 0, 1])]), rtol=1e-15, atol=1e-9)
    assert np.allclose(C, assemble(4, [(c, gf), (c, gr)]), rtol=1e-15, atol=1e-9)
    return M, C, K, Kr


blocks = []
M, C, K, Kr = build(1500.0)
A = first_order(M, C, K)
L = [f"parameters: ms = {f(ms)} kg, J = {f(J)} kg m^2, mf = mr = {f(mf)} kg, l1 = {f(l1)} m, l2 = {f(l2)} m,",
     f"  kf = kr = {f(kf)} N/m, ktf = ktr = {f(ktf)} N/m, c = 1500.0 N s/m (front and rear)",
     f"DOF order: {DOFS}; inputs: [front, rear]", "",
     mat("M", M, DOFS), mat("C (c = 1500)", C, DOFS), mat("K", K, DOFS), mat("K_r", Kr, DOFS, ["front", "rear"]),
     "C_r = 0 (undamped tyres)", "",
     "corner-coordinate check (paper 000's a, b, d with the erratum): with F the pair of forces at the front/rear body points,",
     "  front accel coefficient 1/ms + l1^2/J = " + f(1 / ms + l1 ** 2 / J) + ", coupling 1/ms - l1 l2/J = " + f(1 / ms - l1 * l2 / J)
     + ", rear 1/ms + l2^2/J = " + f(1 / ms + l2 ** 2 / J)]
blocks.append(md_block("Half car: matrices", L))


def modes_block(c):
    M, C, K, Kr = build(c)
    fr, Phi, w2 = undamped_modes(M, K)
    L = ["undamped (eigh(K, M)), mass-normalised shapes, largest entry positive:"]
    for j in range(len(fr)):
        L.append(f"  mode {j + 1}: f = {f(fr[j])} Hz, shape {dict(zip(DOFS, map(float, Phi[:, j])))}")
    L.append(f"  check max |Phi^T M Phi - I| = {f(np.max(np.abs(Phi.T @ M @ Phi - np.eye(4))))}")
    L.append(f"damped (eigenvalues of A, c = {f(c)} N s/m), pairs with Im > 0 by frequency:")
    L += damped_lines(first_order(M, C, K), M, DOFS)
    return L


L = modes_block(1500.0)
for c in [500.0, 3000.0, 4000.0]:
    Mc, Cc, Kc, _ = build(c)
    L.append(f"damped modes for c = {f(c)} N s/m:")
    L += damped_lines(first_order(Mc, Cc, Kc), Mc, DOFS)
blocks.append(md_block("Half car: modes", L))

# ---------------------------------------------------------------- step on the front road input
L = ["unit step (1 m) on road input `front` at t = 0, `rear` = 0, from rest; exact (expm).",
     "front_body = x(body.front) = heave + l1 * pitch. Peak = maximum of front_body over 0..2 s."]
cfront = np.array([1.0, l1, 0, 0, 0, 0, 0, 0])
cfront_v = np.array([0, 0, 0, 0, 1.0, l1, 0, 0])
for c in [500.0, 1500.0, 3000.0, 4000.0]:
    M, C, K, Kr = build(c)
    A = first_order(M, C, K)
    B = input_matrix(M, Kr)[:, [0]]
    x0 = np.zeros(8)
    yb = lambda t: cfront @ step_state(A, B, x0, t)
    vb = lambda t: cfront_v @ step_state(A, B, x0, t)
    vals = ", ".join(f"t = {f(t)}: {f(yb(t))}" for t in [0.25, 0.5, 1.0, 2.0])
    T = np.linspace(0, 2, 8001)
    dt = T[1] - T[0]
    E = sla.expm(np.block([[A, B], [np.zeros((1, 9))]]) * dt)
    X = np.zeros((len(T), 9))
    X[0, 8] = 1.0
    for i in range(1, len(T)):
        X[i] = E @ X[i - 1]
    Y = X[:, :8] @ cfront
    i = int(np.argmax(Y))
    if 0 < i < len(T) - 1:
        tp = brentq(vb, T[i - 1], T[i + 1], xtol=1e-14)
        peak = f"peak {f(yb(tp))} m at t = {f(tp)} s"
    else:
        peak = f"maximum at the end point t = {f(T[i])} s: {f(Y[i])} m"
    L.append(f"c = {f(c)} N s/m: front_body {vals}; {peak}")
    L.append(f"    state at t = 2.0: {vec(step_state(A, B, x0, 2.0))}")
blocks.append(md_block("Half car: step response of front_body to a unit step on `front`", L))

if __name__ == "__main__":
    print("\n".join(blocks))
