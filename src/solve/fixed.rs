//! The fixed-step methods (forward Euler, classic RK4) and their stability limits.

use super::{samples, Method, Recorder, Run, SolveError, Solver, Trajectory};
use nalgebra::{Complex, DVector};

/// Forward Euler: `x_{k+1} = x_k + h f(t_k, x_k)`; global error O(h); stable iff
/// `|1 + hλ| ≤ 1` for every eigenvalue λ.
pub struct Euler;

impl Solver for Euler {
    fn method(&self) -> Method {
        Method::Euler
    }
    fn integrate(&self, run: Run<'_>) -> Result<Trajectory, SolveError> {
        let sys = run.sys;
        let (dt, mut dx) = (run.dt, DVector::zeros(sys.dim()));
        march(run, |t, x| {
            sys.deriv(t, x, &mut dx);
            x.axpy(dt, &dx, 1.0);
        })
    }
}

/// Classic fourth-order Runge–Kutta with fixed step h = dt; global error O(h⁴).
pub struct Rk4;

impl Solver for Rk4 {
    fn method(&self) -> Method {
        Method::Rk4
    }
    fn integrate(&self, run: Run<'_>) -> Result<Trajectory, SolveError> {
        let (sys, dt, n) = (run.sys, run.dt, run.sys.dim());
        let mut k: [DVector<f64>; 4] = std::array::from_fn(|_| DVector::zeros(n));
        let mut tmp = DVector::zeros(n);
        march(run, |t, x| {
            // k₁ = f(t, x), k₂ = f(t + h/2, x + h/2 k₁), k₃ = f(t + h/2, x + h/2 k₂),
            // k₄ = f(t + h, x + h k₃); x ← x + h/6 (k₁ + 2k₂ + 2k₃ + k₄)
            sys.deriv(t, x, &mut k[0]);
            for (s, c) in [(1, 0.5), (2, 0.5), (3, 1.0)] {
                tmp.copy_from(x);
                tmp.axpy(c * dt, &k[s - 1], 1.0);
                sys.deriv(t + c * dt, &tmp, &mut k[s]);
            }
            for (kj, w) in k.iter().zip([1.0, 2.0, 2.0, 1.0]) {
                x.axpy(w * dt / 6.0, kj, 1.0);
            }
        })
    }
}

/// The fixed-step loop shared by [`Euler`] and [`Rk4`]: `step(t_k, x)` advances `x` from `t_k`
/// to `t_{k+1} = t_k + dt` in place; samples are recorded until the end, a divergence or a
/// cancel.
fn march(
    Run {
        sys,
        x0,
        dt,
        t_end,
        cancel,
    }: Run<'_>,
    mut step: impl FnMut(f64, &mut DVector<f64>),
) -> Result<Trajectory, SolveError> {
    let count = samples(dt, t_end)?;
    let mut rec = Recorder::new(sys.dim(), sys.n_inputs(), count, cancel);
    let mut x = x0.clone();
    rec.push(sys, 0.0, &x)?;
    for k in 0..count - 1 {
        step(k as f64 * dt, &mut x);
        let t1 = (k + 1) as f64 * dt;
        if !rec.push(sys, t1, &x)? {
            return Ok(rec.finish(Some(t1), k + 1, 0));
        }
    }
    Ok(rec.finish(None, count - 1, 0))
}

/// Largest stable fixed step of `method` for eigenvalues `eigs`, s. `None` when no step is
/// stable or for methods without a limit (exact, rk45). Eigenvalues are first cleaned by
/// [`crate::lti::clean_eigenvalue`] (`|Re λ| ≤ 1e-9·|λ|` is 0: an undamped mode).
///
/// Euler: `|1 + hλ| ≤ 1` ⇔ `h ≤ −2 Re λ / |λ|²`, so no step is stable when Re λ ≥ 0 (an
/// undamped or unstable mode). RK4: the first `h` with `|R(hλ)| = 1`,
/// `R(z) = 1 + z + z²/2 + z³/6 + z⁴/24`, found by scanning and bisection along the ray; its
/// region holds the imaginary axis up to `|hλ| = 2√2`, so an undamped mode has a finite limit;
/// no step is stable when Re λ > 0.
pub fn stability_limit(method: Method, eigs: &[Complex<f64>]) -> Option<f64> {
    let mut limit = f64::INFINITY;
    for l in eigs {
        let l = &crate::lti::clean_eigenvalue(*l);
        if l.norm() < 1e-12 {
            continue;
        }
        let h = match method {
            Method::Euler => {
                if l.re >= 0.0 {
                    return None;
                }
                -2.0 * l.re / l.norm_sqr()
            }
            Method::Rk4 => {
                if l.re > 0.0 {
                    return None;
                }
                let r = |h: f64| {
                    let z = *l * h;
                    (Complex::new(1.0, 0.0)
                        + z
                        + z * z / 2.0
                        + z * z * z / 6.0
                        + z * z * z * z / 24.0)
                        .norm()
                };
                let hmax = 4.0 / l.norm();
                let steps = 400;
                let mut lo = 0.0;
                let mut hi = None;
                for i in 1..=steps {
                    let h = hmax * i as f64 / steps as f64;
                    if r(h) > 1.0 + 1e-12 {
                        hi = Some(h);
                        break;
                    }
                    lo = h;
                }
                let Some(mut hi) = hi else { continue };
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    if r(mid) > 1.0 + 1e-12 {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                lo
            }
            Method::Rk45 | Method::Exact => return None,
        };
        limit = limit.min(h);
    }
    limit.is_finite().then_some(limit)
}
