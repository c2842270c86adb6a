"""Shared helpers for the reference scripts (provenance for the Rust tests; not run by cargo).

Everything here is plain numpy/scipy. The models themselves are built by hand in each script
from Newton's law with the sign conventions of docs/model-format.md:

  * z positive up, from static equilibrium (gravity does not appear);
  * pitch positive nose up, roll positive left side up; a point (x, y) on a body moves by
    z + x*pitch + y*roll;
  * spring/damper from P to Q: deflection = z_P - z_Q, force k*deflection (c*rate) pulls P down
    and Q up; tyre deflection = z_wheel - r; actuator u > 0 pushes `from` up and `to` down.

M q'' + C q' + K q = K_r r + C_r r' + B_u u.
"""
import sys

sys.dont_write_bytecode = True

import numpy as np
import scipy.linalg as sla
from scipy.optimize import brentq, minimize_scalar

np.set_printoptions(precision=17)


# ---------------------------------------------------------------- formatting (Markdown)

def f(x):
    """Full-precision float (Python repr: shortest string that round-trips)."""
    return repr(float(x))


def vec(v):
    return "[" + ", ".join(f(x) for x in v) + "]"


def mat(name, m, rows=None, cols=None):
    m = np.atleast_2d(np.asarray(m, dtype=float))
    out = [f"{name} ="]
    if cols is not None:
        out.append("  # columns: " + ", ".join(cols))
    for i, row in enumerate(m):
        tag = f"  # {rows[i]}" if rows is not None else ""
        out.append("  " + vec(row) + tag)
    return "\n".join(out)


def cplx(z):
    return f"[{f(z.real)}, {f(z.imag)}]"


# ---------------------------------------------------------------- element assembly (energy)

def assemble(n, elements):
    """Cross-check: sum of element contributions g g^T. Each element is (coef, g) where the
    element's deflection (or rate) is g . q (road terms handled by the caller)."""
    K = np.zeros((n, n))
    for coef, g in elements:
        g = np.asarray(g, dtype=float)
        K += coef * np.outer(g, g)
    return K


# ---------------------------------------------------------------- analysis

def first_order(M, C, K):
    n = M.shape[0]
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ C]])
    return A


def input_matrix(M, F):
    """B for x = [q, q'] and forces F (n x m) entering M q'' = ... + F w."""
    n = M.shape[0]
    return np.vstack([np.zeros((n, F.shape[1])), np.linalg.solve(M, F)])


def undamped_modes(M, K):
    """scipy.linalg.eigh(K, M): Phi^T M Phi = I. Sign: each shape's largest-|.| entry positive
    (first such entry on a tie)."""
    w2, Phi = sla.eigh(K, M)
    for j in range(Phi.shape[1]):
        i = int(np.argmax(np.abs(Phi[:, j])))
        if Phi[i, j] < 0:
            Phi[:, j] = -Phi[:, j]
    freqs = np.sqrt(w2) / (2 * np.pi)
    return freqs, Phi, w2


def damped_modes(A):
    """Eigenvalues of A. Returns (pairs, reals): pairs = [(lam with Im>0, f_n Hz, zeta)] sorted by
    f_n; reals = real eigenvalues sorted by |lam| (overdamped / first-order modes)."""
    lam = np.linalg.eigvals(A)
    scale = max(1.0, np.max(np.abs(lam)))
    pairs, reals = [], []
    for l in lam:
        if abs(l.imag) <= 1e-9 * scale:
            reals.append(l.real)
        elif l.imag > 0:
            wn = abs(l)
            pairs.append((l, wn / (2 * np.pi), -l.real / wn))
    pairs.sort(key=lambda p: p[1])
    reals.sort(key=lambda r: abs(r))
    return pairs, reals, lam


def damped_lines(A, M, dofs, indent="  "):
    """Lines for the damped modes: eigenvalue, f_n = |lam|/(2 pi), zeta = -Re/|lam|, and the DOF
    that dominates the mode (largest |v_i| sqrt(M_ii) in the displacement part of the eigenvector,
    a unit-consistent, kinetic-energy-like weight). Pairs with Im > 0 sorted by f_n, then reals."""
    n = M.shape[0]
    lam, V = np.linalg.eig(A)
    scale = max(1.0, np.max(np.abs(lam)))
    w = np.sqrt(np.diag(M))
    pairs, reals = [], []
    for i, l in enumerate(lam):
        v = np.abs(V[:n, i]) * w
        v = v / np.max(v)
        dom = "/".join(d for d, x in zip(dofs, v) if x > 0.999)  # ties (symmetric modes) listed together
        share = ", ".join(f"{d} {x:.3f}" for d, x in zip(dofs, v))
        if abs(l.imag) <= 1e-9 * scale:
            reals.append((l.real, dom, share))
        elif l.imag > 0:
            pairs.append((l, abs(l) / (2 * np.pi), -l.real / abs(l), dom, share))
    pairs.sort(key=lambda p: p[1])
    reals.sort(key=lambda r: abs(r[0]))
    out = []
    for l, fn, z, dom, share in pairs:
        out.append(f"{indent}eigenvalue {cplx(l)}: f_n = {f(fn)} Hz, damping ratio = {f(z)}  [dominant: {dom}; weights {share}]")
    for r, dom, share in reals:
        out.append(f"{indent}real eigenvalue {f(r)} (overdamped/first-order; |lam|/(2 pi) = {f(abs(r) / (2 * np.pi))} Hz)  [dominant: {dom}; weights {share}]")
    return out


def freq_response(M, C, K, F, f_hz):
    """Complex amplitude of q per unit input: (-w^2 M + j w C + K)^{-1} F, for each frequency."""
    out = []
    for fr in np.atleast_1d(f_hz):
        w = 2 * np.pi * fr
        out.append(np.linalg.solve(-w * w * M + 1j * w * C + K, F))
    return np.array(out)


def step_state(A, B, x0, t):
    """Exact x(t) for x' = A x + B w with w constant (a step at t = 0), x(0) = x0.
    Uses expm of the block matrix [[A, B], [0, 0]] t."""
    n, m = B.shape
    Z = np.zeros((n + m, n + m))
    Z[:n, :n] = A
    Z[:n, n:] = B
    E = sla.expm(Z * t)
    return E[:n, :n] @ x0 + E[:n, n:] @ np.ones(m)


def md_block(title, lines):
    return f"#### {title}\n\n```text\n" + "\n".join(lines) + "\n```\n"
