"""Quarter car (models/quarter-car.toml): reference values computed independently with numpy/scipy.

Run: python3 tests/reference/quarter_car.py   (prints Markdown; run_all.py collects it)

Newton, z up from static equilibrium, q = [zs (body), zu (wheel)]:
  ms zs'' = -k (zs - zu) - c (zs' - zu') + u
  mu zu'' =  k (zs - zu) + c (zs' - zu') - kt (zu - r) - u
"""
import sys

sys.dont_write_bytecode = True
import os

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np
import scipy.linalg as sla
from scipy.optimize import brentq, minimize_scalar

from refcommon import (assemble, cplx, damped_lines, damped_modes, f, first_order, freq_response, input_matrix,
                       mat, md_block, step_state, undamped_modes, vec)

# parameters (thesis 002, sec. 4.1.1.1.1)
ms, mu, k, c, kt = 290.0, 60.0, 16812.0, 1000.0, 190000.0
DOFS = ["body", "wheel"]
STATES = ["body", "wheel", "body_velocity", "wheel_velocity"]

M = np.diag([ms, mu])
K = np.array([[k, -k], [-k, k + kt]])
C = np.array([[c, -c], [-c, c]])
Kr = np.array([[0.0], [kt]])          # road displacement r (input "road")
Bu = np.array([[1.0], [-1.0]])        # actuator u: + on body, - on wheel

# cross-check by energy: spring deflection g.q with g = [1, -1]; tyre deflection [0, 1].q - r
assert np.allclose(K, assemble(2, [(k, [1, -1]), (kt, [0, 1])]), rtol=0, atol=0)
assert np.allclose(C, assemble(2, [(c, [1, -1])]), rtol=0, atol=0)

A = first_order(M, C, K)
Br = input_matrix(M, Kr)
Bact = input_matrix(M, Bu)

blocks = []

# ---------------------------------------------------------------- matrices
L = [f"parameters: ms = {f(ms)} kg, mu = {f(mu)} kg, k = {f(k)} N/m, c = {f(c)} N s/m, kt = {f(kt)} N/m",
     f"DOF order: {DOFS}; state order: {STATES}; inputs: [road, u]", "",
     mat("M", M, DOFS), mat("C", C, DOFS), mat("K", K, DOFS),
     mat("K_r (road)", Kr, DOFS), "C_r = 0 (undamped tyre)", mat("B_u (actuator u)", Bu, DOFS), "",
     mat("A", A, STATES), mat("B", np.hstack([Br, Bact]), STATES, ["road", "u"])]
# outputs y = Cy x + Dy [r; u]
acc_row = np.hstack([-np.linalg.solve(M, K)[0], -np.linalg.solve(M, C)[0]])
Cy = np.array([[1, 0, 0, 0], [0, 1, 0, 0], [1, -1, 0, 0], [0, 1, 0, 0],
               [0, 0, 1, 0], [0, 0, 0, 1], acc_row], dtype=float)
Dy = np.array([[0, 0], [0, 0], [0, 0], [-1, 0], [0, 0], [0, 0],
               [np.linalg.solve(M, Kr)[0, 0], np.linalg.solve(M, Bu)[0, 0]]], dtype=float)
OUTS = ["body", "wheel", "travel", "tire_deflection", "body_velocity", "wheel_velocity", "body_accel"]
L += ["", mat("C (outputs)", Cy, OUTS, STATES), mat("D (outputs)", Dy, OUTS, ["road", "u"])]
blocks.append(md_block("Quarter car: matrices", L))

# ---------------------------------------------------------------- static check
Kinv_Kr = np.linalg.solve(K, Kr)[:, 0]
g = 9.81
L = [f"K^-1 K_r = {vec(Kinv_Kr)}   (a constant road displacement of 1 m lifts body and wheel by 1 m: DC gain 1 = 0 dB)",
     f"eigenvalues of K (positive definite): {vec(np.linalg.eigvalsh(K))}",
     f"static sag with g = 9.81 m/s^2 (not part of the linear model): suspension ms*g/k = {f(ms * g / k)} m, "
     f"tyre (ms+mu)*g/kt = {f((ms + mu) * g / kt)} m"]
blocks.append(md_block("Quarter car: static check", L))

# ---------------------------------------------------------------- modes
fr, Phi, w2 = undamped_modes(M, K)
f_body_est = np.sqrt(k * kt / (k + kt) / ms) / (2 * np.pi)
f_wheel_est = np.sqrt((k + kt) / mu) / (2 * np.pi)
L = [f"hand estimate body mode  sqrt(k*kt/(k+kt)/ms)/(2 pi) = {f(f_body_est)} Hz",
     f"hand estimate wheel mode sqrt((k+kt)/mu)/(2 pi)      = {f(f_wheel_est)} Hz", "",
     "undamped (scipy.linalg.eigh(K, M)), shapes mass-normalised (Phi^T M Phi = I), largest entry positive:"]
for j in range(len(fr)):
    L.append(f"  mode {j + 1}: f = {f(fr[j])} Hz, omega^2 = {f(w2[j])}, shape {dict(zip(DOFS, map(float, Phi[:, j])))}")
L.append(f"  check Phi^T M Phi - I max abs = {f(np.max(np.abs(Phi.T @ M @ Phi - np.eye(2))))}")
pairs, reals, lam = damped_modes(A)
L += ["", "damped (eigenvalues of A = [[0, I], [-M^-1 K, -M^-1 C]]), pairs with Im > 0, by frequency:"]
for l, fn, z in pairs:
    L.append(f"  eigenvalue {cplx(l)}: f_n = |lam|/(2 pi) = {f(fn)} Hz, damping ratio = -Re/|lam| = {f(z)}"
             f", damped freq Im/(2 pi) = {f(l.imag / (2 * np.pi))} Hz")
if reals:
    L.append(f"  real eigenvalues: {vec(reals)}")
L += ["  the same with the dominant DOF:"] + damped_lines(A, M, DOFS, indent="    ")
blocks.append(md_block("Quarter car: modes", L))

# ---------------------------------------------------------------- Bode road -> body, road -> wheel
F_HZ = [0.5, 1.0, 1.16, 2.0, 5.0, 9.35, 20.0]
grid = np.concatenate([np.logspace(-3, np.log10(0.5), 400), np.array(F_HZ), np.linspace(0.5, 30, 30000)])
grid = np.unique(grid)
H = freq_response(M, C, K, Kr, grid)[:, :, 0]   # (nf, 2)
L = ["H(j w) = (-w^2 M + j w C + K)^-1 K_r (displacement per unit road displacement).",
     "magnitude_db = 20 log10 |H|; phase_deg wrapped to (-180, 180]; unwrapped = continuous from 0 deg at f -> 0.", ""]
for idx, name in enumerate(["body", "wheel"]):
    ph_unw = np.degrees(np.unwrap(np.angle(H[:, idx])))
    L.append(f"road -> {name}:")
    for fq in F_HZ:
        i = int(np.where(grid == fq)[0][0])
        h = H[i, idx]
        L.append(f"  f = {f(fq)} Hz: |H| = {f(abs(h))}, magnitude_db = {f(20 * np.log10(abs(h)))}, "
                 f"phase_deg = {f(np.degrees(np.angle(h)))}, phase_unwrapped_deg = {f(ph_unw[i])}")


def mag(fq, idx):
    return abs(freq_response(M, C, K, Kr, fq)[0, idx, 0])


for idx, name in enumerate(["body", "wheel"]):
    m = np.abs(H[:, idx])
    peaks = [i for i in range(1, len(grid) - 1) if m[i] > m[i - 1] and m[i] >= m[i + 1]]
    L.append(f"resonance peaks road -> {name} (local maxima of |H| on 0.001-30 Hz, refined by minimize_scalar):")
    for i in peaks:
        r = minimize_scalar(lambda x: -mag(x, idx), bounds=(grid[i - 1], grid[i + 1]), method="bounded",
                            options={"xatol": 1e-12})
        L.append(f"  peak f = {f(r.x)} Hz, |H| = {f(-r.fun)}, magnitude_db = {f(20 * np.log10(-r.fun))}")
blocks.append(md_block("Quarter car: frequency response (input road)", L))

# ---------------------------------------------------------------- step response
R0 = 0.05
x0 = np.zeros(4)
Bstep = Br * R0


def body(t):
    return step_state(A, Bstep, x0, t)[0]


def body_vel(t):
    return step_state(A, Bstep, x0, t)[2]


L = [f"road step r = {f(R0)} m at t = 0, from rest; exact solution (expm of [[A, B], [0, 0]] t).",
     "state at t is [body, wheel, body_velocity, wheel_velocity]:"]
for t in [0.1, 0.25, 0.5, 1.0, 2.0]:
    x = step_state(A, Bstep, x0, t)
    L.append(f"  t = {f(t)} s: body = {f(x[0])} m, state = {vec(x)}")
# peak: dense grid then root of body velocity
T = np.linspace(0, 10, 20001)
dt = T[1] - T[0]
E = sla.expm(np.block([[A, Bstep], [np.zeros((1, 5))]]) * dt)
X = np.zeros((len(T), 5))
X[0, 4] = 1.0
for i in range(1, len(T)):
    X[i] = E @ X[i - 1]
yb = X[:, 0]
i = int(np.argmax(yb))
tp = brentq(body_vel, T[i - 1], T[i + 1], xtol=1e-14)
yp = body(tp)
L.append(f"peak: body = {f(yp)} m at t = {f(tp)} s (global maximum over 0..10 s; overshoot = {f((yp - R0) / R0 * 100)} %)")
band = 0.02 * R0
out = np.where(np.abs(yb - R0) > band)[0]
j = int(out[-1])
ts = brentq(lambda t: abs(body(t) - R0) - band, T[j], T[j + 1], xtol=1e-14)
L.append(f"2 % settling time: last time |body - {f(R0)}| = {f(band)} m (2 % of the final value) is {f(ts)} s"
         f" (checked on a 0.5 ms grid to 10 s; |body - final| at 10 s = {f(abs(yb[-1] - R0))})")
blocks.append(md_block("Quarter car: step response (road step 0.05 m)", L))

# ---------------------------------------------------------------- LQR
Cy4 = np.array([[1, -1, 0, 0],   # travel = zs - zu
                [0, 0, 1, 0],    # body_velocity = zs'
                [0, 1, 0, 0],    # tire_deflection = zu - r, r = 0
                [0, 0, 0, 1]],   # wheel_velocity = zu'
               dtype=float)
B = Bact


def lqr(Qy, R, title):
    Q = Cy4.T @ Qy @ Cy4
    Rm = np.array([[R]])
    P = sla.solve_continuous_are(A, B, Q, Rm)
    Kg = np.linalg.solve(Rm, B.T @ P)
    res = A.T @ P + P @ A - P @ B @ np.linalg.solve(Rm, B.T @ P) + Q
    # independent cross-check: stable invariant subspace of the Hamiltonian
    Hm = np.block([[A, -B @ np.linalg.solve(Rm, B.T)], [-Q, -A.T]])
    ev, V = np.linalg.eig(Hm)
    Vs = V[:, ev.real < 0]
    P2 = np.real(Vs[4:] @ np.linalg.inv(Vs[:4]))
    cl = np.linalg.eigvals(A - B @ Kg)
    cl = sorted(cl, key=lambda z: (abs(z), z.imag))
    Lq = [title, f"weights on y = [travel, body_velocity, tire_deflection, wheel_velocity]: Q_y = diag{vec(np.diag(Qy))}, R = {f(R)}",
          mat("Q_state = Cy^T Q_y Cy", Q, STATES),
          mat("P (solve_continuous_are)", P, STATES),
          f"K = R^-1 B^T P (u = -K x, x = {STATES}):",
          f"  K = {vec(Kg[0])}",
          f"Riccati residual ||A^T P + P A - P B R^-1 B^T P + Q||_F = {f(np.linalg.norm(res))}, relative to ||P||_F: {f(np.linalg.norm(res) / np.linalg.norm(P))}",
          f"Hamiltonian cross-check max |P - P_ham| / max |P| = {f(np.max(np.abs(P - P2)) / np.max(np.abs(P)))}",
          "closed-loop eigenvalues of A - B K (sorted by |lam|):"]
    for z in cl:
        wn = abs(z)
        Lq.append(f"  {cplx(z)}  (|lam|/(2 pi) = {f(wn / (2 * np.pi))} Hz, -Re/|lam| = {f(-z.real / wn)})")
    return Lq


L = ["state x = [body, wheel, body_velocity, wheel_velocity] (= [zs, zu, zs', zu']), input u = actuator force",
     "(+u on body, -u on wheel), road r = 0. Cost J = int y^T Q_y y + R u^2, y = Cy x with", mat("Cy", Cy4, ["travel", "body_velocity", "tire_deflection", "wheel_velocity"], STATES),
     mat("B (u)", B, STATES), ""]
L += lqr(1000.0 * np.eye(4), 0.03, "Design 1 (thesis 002, sec. 3.3.2): Q_y = 1000 I, R = 0.03")
L += [""]
L += lqr(np.diag([1e5, 1e4, 1e5, 0.0]), 1e-4, "Design 2: Q_y = diag(travel 1e5, body_velocity 1e4, tire_deflection 1e5, wheel_velocity 0), R = 1e-4")
blocks.append(md_block("Quarter car: LQR (state feedback on the actuator u)", L))

if __name__ == "__main__":
    print("\n".join(blocks))
