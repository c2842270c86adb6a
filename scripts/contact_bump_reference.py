#!/usr/bin/env python3
"""Reference value for tests/suite/model_laws.rs (not run by the tests): the linear quarter
car's tyre contact force `contact(tyre) = (m_s + m_u) g - k_t (z_w - r)` over the lessons'
cosine bump (h = 0.05 m, L = 0.5 m, 10 m/s, at t = 0.5 s), by SciPy `solve_ivp` with DOP853
and Radau at rtol 1e-12 (they agree to 1e-10 N), sampled every 0.1 ms like the test.

Values: the built-in quarter car (M. R. Diprasetya, bachelor's thesis, Swiss German
University, 2015): m_s = 290 kg, m_u = 60 kg, k = 16812 N/m, c = 1000 N s/m,
k_t = 190000 N/m, g = 9.81 m/s^2.

Output (2026-12-22): DOP853 min -5726.295856193363 N at t = 0.5506 s; Radau
-5726.295856193292 N at 0.5506 s; contact at rest 3433.5 N.

Usage: python3 scripts/contact_bump_reference.py   (needs numpy, scipy)
"""

import numpy as np
from scipy.integrate import solve_ivp

ms, mu, k, c, kt, g = 290.0, 60.0, 16812.0, 1000.0, 190000.0, 9.81
h, L, v, t0 = 0.05, 0.5, 10.0, 0.5


def road(t):
    s = v * (t - t0)
    return np.where((s >= 0) & (s <= L), h * (1 - np.cos(2 * np.pi * s / L)) / 2, 0.0)


def rhs(t, x):
    zb, zw, vb, vw = x
    fs = k * (zb - zw) + c * (vb - vw)
    return [vb, vw, -fs / ms, (fs - kt * (zw - road(t))) / mu]


for method in ["DOP853", "Radau"]:
    sol = solve_ivp(rhs, (0, 2.0), [0, 0, 0, 0], method=method, rtol=1e-12, atol=1e-14,
                    t_eval=np.arange(0, 2.0 + 1e-12, 1e-4), max_step=1e-3)
    contact = (ms + mu) * g - kt * (sol.y[1] - road(sol.t))
    i = int(np.argmin(contact))
    print(f"{method}: min contact {contact[i]!r} N at t = {sol.t[i]:.4f} s; at rest {contact[0]!r} N")
