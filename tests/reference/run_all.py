"""Regenerates tests/reference/values.md from the reference scripts.

Run from the project root: python3 tests/reference/run_all.py
(needs numpy and scipy: pip install numpy scipy)
"""
import os
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
SCRIPTS = [
    ("quarter_car.py", "Quarter car (models/quarter-car.toml)"),
    ("half_car.py", "Half car (models/half-car.toml)"),
    ("mpv_pitch_plane.py", "MPV pitch plane (models/mpv-pitch-plane.toml)"),
    ("full_car.py", "Full car (models/full-car.toml)"),
    ("check_models.py", "Model files and invalid-model fixtures"),
]


def main():
    import numpy
    import scipy

    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
    parts = []
    for script, title in SCRIPTS:
        cmd = f"python3 tests/reference/{script}"
        res = subprocess.run([sys.executable, str(HERE / script)], cwd=ROOT, env=env, capture_output=True, text=True)
        if res.returncode != 0:
            sys.stderr.write(res.stdout + res.stderr)
            sys.exit(f"{cmd} failed")
        parts.append(f"## {title}\n\nProduced by `{cmd}`.\n\n{res.stdout}")
    head = f"""# Reference values

Computed independently of the Rust code, in Python {sys.version.split()[0]} with numpy {numpy.__version__} and
scipy {scipy.__version__}. M, C, K are written out by hand in each script from Newton's law with the sign
conventions of docs/model-format.md (z up, pitch nose up, roll left side up, a point at (x, y) moves by
z + x*pitch + y*roll, deflection = z_from - z_to, tyre deflection = z_wheel - r, actuator +u on `from`),
and cross-checked in the same script by an energy (element-by-element) assembly. `check_models.py`
assembles the shipped model files with a separate Python reader and checks they give the same matrices.

Floats are Python `repr` (shortest round-trip form, i.e. full double precision). Suggested tolerances:
matrices exact to ~1e-12 relative; eigenvalues, frequencies, Bode values ~1e-9 relative; time
responses from an exact (expm) solution ~1e-9 absolute against the Rust ZOH solution, and to the
method's own error for Euler/RK4/Dormand-Prince; peak and settling times to within the time step of the
Rust grid unless it refines them.

Conventions used below:

- Undamped modes: `scipy.linalg.eigh(K, M)`, frequencies sqrt(eigenvalue)/(2 pi) in Hz ascending,
  shapes mass-normalised (Phi^T M Phi = I), sign fixed so that each shape's largest-magnitude entry is
  positive. Shapes of nearly degenerate modes (the half car's and MPV's two wheel-hop modes, ~0.002 Hz
  and ~0.004 Hz apart) are sensitive: compare them with a tolerance, or compare M-orthogonality.
- Damped modes: eigenvalues of A = [[0, I], [-M^-1 K, -M^-1 C]]; for each pair with Im > 0,
  f_n = |lambda|/(2 pi) and zeta = -Re(lambda)/|lambda|, sorted by f_n; real eigenvalues (overdamped
  modes) are listed separately. "dominant" names the DOF with the largest |v_i| sqrt(M_ii) in the
  eigenvector's displacement part (for orientation only).
- Bode: H(j w) = (-w^2 M + j w C + K)^-1 K_r, the displacement of a DOF per unit road displacement;
  magnitude in dB = 20 log10 |H|; phase in degrees, both wrapped to (-180, 180] and unwrapped (continuous
  from 0 at f -> 0).
- Step responses: exact, from expm of the block matrix [[A, B], [0, 0]] t.

Commands (run from the project root; each prints its section below as Markdown):

""" + "\n".join(f"- `python3 tests/reference/{s}`: {t}" for s, t in SCRIPTS) + """

Regenerate this whole file with `python3 tests/reference/run_all.py`.

"""
    (HERE / "values.md").write_text(head + "\n".join(parts))
    print(f"wrote {HERE / 'values.md'}")


if __name__ == "__main__":
    main()
