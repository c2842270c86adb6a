"""MPV pitch-plane model (models/mpv-pitch-plane.toml, paper 003 Car A + stated assumptions):
reference values computed independently with numpy/scipy.

Run: python3 tests/reference/mpv_pitch_plane.py   (prints Markdown; run_all.py collects it)

q = [pitch th (nose up), front_wheel z1, rear_wheel z2, heave zc] (the paper's order).
Front body point at x = a1, rear at x = -a2: z_front = zc + a1 th, z_rear = zc - a2 th.
(The paper's eqs. (1)-(4) use pitch positive nose DOWN, so its off-diagonal pitch terms have the
opposite sign; its K matrix (7) is printed in another DOF order and has a2^2 k_a for a2^2 k_b.)
Newton, d1 = zc + a1 th - z1, d2 = zc - a2 th - z2:
  I  th'' = -a1 (ka d1 + p1 d1') + a2 (kb d2 + p2 d2')
  m1 z1'' =  ka d1 + p1 d1' - kta (z1 - r_front)
  m2 z2'' =  kb d2 + p2 d2' - ktb (z2 - r_rear)
  mc zc'' = -(ka d1 + p1 d1') - (kb d2 + p2 d2')
"""
import sys

sys.dont_write_bytecode = True
import os

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np
import scipy.linalg as sla

from refcommon import (assemble, cplx, damped_lines, damped_modes, f, first_order, mat, md_block, undamped_modes, vec)

wheelbase, load_front, load_rear = 2.655, 535.0, 520.0
a1 = wheelbase * load_rear / (load_front + load_rear)    # CG to front axle
a2 = wheelbase * load_front / (load_front + load_rear)   # CG to rear axle
mc, I, m1, m2 = 915.0, 1100.0, 70.0, 70.0
ka = kb = 40000.0
p1 = p2 = 3000.0
kta = ktb = 400000.0
DOFS = ["pitch", "front_wheel", "rear_wheel", "heave"]
STATES = DOFS + [d + "_velocity" for d in DOFS]

M = np.diag([I, m1, m2, mc])
K = np.array([[ka * a1 ** 2 + kb * a2 ** 2, -ka * a1, kb * a2, ka * a1 - kb * a2],
              [-ka * a1, ka + kta, 0.0, -ka],
              [kb * a2, 0.0, kb + ktb, -kb],
              [ka * a1 - kb * a2, -ka, -kb, ka + kb]])
C = np.array([[p1 * a1 ** 2 + p2 * a2 ** 2, -p1 * a1, p2 * a2, p1 * a1 - p2 * a2],
              [-p1 * a1, p1, 0.0, -p1],
              [p2 * a2, 0.0, p2, -p2],
              [p1 * a1 - p2 * a2, -p1, -p2, p1 + p2]])
Kr = np.array([[0.0, 0.0], [kta, 0.0], [0.0, ktb], [0.0, 0.0]])
g1, g2 = [a1, -1, 0, 1], [-a2, 0, -1, 1]
assert np.allclose(K, assemble(4, [(ka, g1), (kb, g2), (kta, [0, 1, 0, 0]), (ktb, [0, 0, 1, 0])]), rtol=1e-15, atol=1e-9)
assert np.allclose(C, assemble(4, [(p1, g1), (p2, g2)]), rtol=1e-15, atol=1e-9)
A = first_order(M, C, K)

blocks = []
L = [f"source: wheelbase {f(wheelbase)} m, curb axle loads front {f(load_front)} kg, rear {f(load_rear)} kg (paper 003, Table 1)",
     f"assumed: mc = {f(mc)} kg, I = {f(I)} kg m^2, m1 = m2 = {f(m1)} kg, ka = kb = {f(ka)} N/m, p1 = p2 = {f(p1)} N s/m, kta = ktb = {f(kta)} N/m",
     f"a1 = 2.655 * 520 / 1055 = {f(a1)} m (CG to front axle), a2 = 2.655 * 535 / 1055 = {f(a2)} m (CG to rear axle)",
     f"DOF order: {DOFS}; inputs: [front, rear]", "",
     mat("M", M, DOFS), mat("C", C, DOFS), mat("K", K, DOFS), mat("K_r", Kr, DOFS, ["front", "rear"]), "C_r = 0"]
blocks.append(md_block("MPV pitch plane: matrices", L))

fr, Phi, w2 = undamped_modes(M, K)
L = ["undamped (eigh(K, M)), mass-normalised shapes, largest entry positive:"]
for j in range(len(fr)):
    L.append(f"  mode {j + 1}: f = {f(fr[j])} Hz, shape {dict(zip(DOFS, map(float, Phi[:, j])))}")
L.append(f"  check max |Phi^T M Phi - I| = {f(np.max(np.abs(Phi.T @ M @ Phi - np.eye(4))))}")
L.append("damped (eigenvalues of A), pairs with Im > 0 by frequency:")
L += damped_lines(A, M, DOFS)
blocks.append(md_block("MPV pitch plane: modes", L))

x0 = np.zeros(8)
x0[1] = 0.05
L = ["free response (roads 0), initial front_wheel = 0.05 m, all other states 0; x(t) = expm(A t) x0.",
     f"state order {STATES}"]
for t in [0.01, 0.05, 0.1, 0.5]:
    x = sla.expm(A * t) @ x0
    L.append(f"t = {f(t)} s: pitch = {f(x[0])} rad, front_wheel = {f(x[1])} m, rear_wheel = {f(x[2])} m, heave = {f(x[3])} m")
    L.append(f"    full state: {vec(x)}")
blocks.append(md_block("MPV pitch plane: free response from front_wheel = 0.05 m", L))

if __name__ == "__main__":
    print("\n".join(blocks))
