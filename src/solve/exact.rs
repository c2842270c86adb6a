//! The exact solution of a linear system for inputs linear between samples and jumps
//! (first-order hold), by the matrix exponential.

use super::{samples, Dynamics, Method, Recorder, Run, SolveError, Solver, Trajectory};
use nalgebra::{DMatrix, DVector};

/// The exact solution of `x' = A x + B w` for inputs linear between samples (first-order
/// hold, as python-control's `forced_response` and SciPy's `lsim`):
/// `x_{k+1} = Φ x_k + (Γ₁ − Γ₂) w_k⁺ + Γ₂ w_{k+1}⁻` with
/// `exp([[A, B, 0], [0, 0, I], [0, 0, 0]]·h) = [[Φ, Γ₁, Γ₂], [0, I, I], [0, 0, I]]`,
/// h = dt (the `I` block is `I/h` before scaling by h).
///
/// An interval that contains an input jump ([`Dynamics::input_jumps`]) is split there, and each
/// piece uses the one-sided limits `w(t⁺)` at its start and `w(t⁻)` at its end. So the samples
/// are exact (to round-off) for free responses, for steps at any time and for inputs linear
/// between samples and jumps; for other smooth inputs the interpolation error is O(dt²).
/// A jump within 1e-9·dt of a sample counts as at the sample.
pub struct Exact;

impl Solver for Exact {
    fn method(&self) -> Method {
        Method::Exact
    }
    fn integrate(&self, run: Run<'_>) -> Result<Trajectory, SolveError> {
        let (a, b) = run.sys.linear().ok_or(SolveError::NotLinear)?;
        let hold = foh(a, b, run.dt)?;
        exact_with(&hold, run)
    }
}

/// `(Φ, Γ)` of the zero-order-hold discretisation:
/// `[[Φ, Γ], [0, I]] = exp([[A, B], [0, 0]]·dt)`.
pub fn zoh(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    dt: f64,
) -> Result<(DMatrix<f64>, DMatrix<f64>), SolveError> {
    check_finite(a, b, dt)?;
    let (n, m) = (a.nrows(), b.ncols());
    let mut blk = DMatrix::zeros(n + m, n + m);
    blk.view_mut((0, 0), (n, n)).copy_from(&(a * dt));
    blk.view_mut((0, n), (n, m)).copy_from(&(b * dt));
    let e = blk.exp();
    Ok((
        e.view((0, 0), (n, n)).into_owned(),
        e.view((0, n), (n, m)).into_owned(),
    ))
}

pub(super) fn check_finite(a: &DMatrix<f64>, b: &DMatrix<f64>, dt: f64) -> Result<(), SolveError> {
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(SolveError::BadStep(dt));
    }
    if !a.iter().chain(b.iter()).all(|v| v.is_finite()) {
        return Err(SolveError::NotFinite);
    }
    Ok(())
}

/// The first-order-hold discretisation over one interval `h`:
/// `x(t + h) = Φ x(t) + G0 w(t⁺) + G1 w((t + h)⁻)` for `w` linear in between.
#[derive(Debug, Clone)]
pub struct Foh {
    pub h: f64,
    pub phi: DMatrix<f64>,
    pub g0: DMatrix<f64>,
    pub g1: DMatrix<f64>,
}

/// [`Foh`] over `h`: `exp([[A h, B h, 0], [0, 0, I], [0, 0, 0]])` gives `Φ`, `Γ₁`, `Γ₂`;
/// `G0 = Γ₁ − Γ₂`, `G1 = Γ₂`.
pub fn foh(a: &DMatrix<f64>, b: &DMatrix<f64>, h: f64) -> Result<Foh, SolveError> {
    check_finite(a, b, h)?;
    let (n, m) = (a.nrows(), b.ncols());
    let mut blk = DMatrix::zeros(n + 2 * m, n + 2 * m);
    blk.view_mut((0, 0), (n, n)).copy_from(&(a * h));
    blk.view_mut((0, n), (n, m)).copy_from(&(b * h));
    blk.view_mut((n, n + m), (m, m)).fill_with_identity();
    let e = blk.exp();
    let g1 = e.view((0, n + m), (n, m)).into_owned();
    Ok(Foh {
        h,
        phi: e.view((0, 0), (n, n)).into_owned(),
        g0: e.view((0, n), (n, m)) - &g1,
        g1,
    })
}

/// The input jumps of a run, sorted (one within 1e-9·dt of a sample is at the sample), walked
/// interval by interval.
pub(super) struct Jumps {
    times: Vec<f64>,
    next: usize,
}

impl Jumps {
    pub(super) fn of(sys: &dyn Dynamics, dt: f64, t_end: f64) -> Jumps {
        let mut times: Vec<f64> = sys
            .input_jumps()
            .into_iter()
            .filter(|t| t.is_finite() && *t < t_end + dt)
            .map(|t| {
                let k = (t / dt).round();
                if (t - k * dt).abs() <= 1e-9 * dt {
                    k * dt
                } else {
                    t
                }
            })
            .collect();
        times.sort_by(f64::total_cmp);
        times.dedup();
        Jumps { times, next: 0 }
    }

    /// The jump times, sorted.
    pub(super) fn times(&self) -> &[f64] {
        &self.times
    }

    pub(super) fn contains(&self, t: f64) -> bool {
        self.times.contains(&t)
    }

    /// The next jump strictly inside `(t0, t1)`, after skipping those at or before `t0`
    /// (intervals are walked forwards).
    pub(super) fn next_inside(&mut self, t0: f64, t1: f64) -> Option<f64> {
        while self.next < self.times.len() && self.times[self.next] <= t0 {
            self.next += 1;
        }
        let tj = *self.times.get(self.next).filter(|&&tj| tj < t1)?;
        self.next += 1;
        Some(tj)
    }
}

/// The offset `δ = 10⁻¹²·max(|t|, 1)` at which the one-sided limits `w(t ∓ δ)` at a jump are
/// read.
pub(super) fn side(t: f64) -> f64 {
    1e-12 * t.abs().max(1.0)
}

/// The first-order-hold recursion with a precomputed [`Foh`] over `run.dt`; intervals holding
/// an input jump are split there (see [`Exact`]).
pub fn exact_with(
    hold: &Foh,
    Run {
        sys,
        x0,
        dt,
        t_end,
        cancel,
    }: Run<'_>,
) -> Result<Trajectory, SolveError> {
    let count = samples(dt, t_end)?;
    let n = sys.dim();
    let m = sys.n_inputs();
    let (a, b) = sys.linear().ok_or(SolveError::NotLinear)?;
    let mut rec = Recorder::new(n, m, count, cancel);
    let mut x = x0.clone();
    let mut next = DVector::zeros(n);
    let mut jumps = Jumps::of(sys, dt, t_end);
    // one-sided input values at a time that may be a jump
    let is_jump = |jumps: &Jumps, t: f64| jumps.contains(t);
    let (mut wa, mut wb) = (DVector::zeros(m), DVector::zeros(m));
    let right = |jumps: &Jumps, t: f64, w: &mut DVector<f64>| {
        if is_jump(jumps, t) {
            sys.inputs(t + side(t), w)
        } else {
            sys.inputs(t, w)
        }
    };
    let left = |jumps: &Jumps, t: f64, w: &mut DVector<f64>| {
        if is_jump(jumps, t) {
            sys.inputs(t - side(t), w)
        } else {
            sys.inputs(t, w)
        }
    };
    let step = |h: &Foh, x: &DVector<f64>, wa: &DVector<f64>, wb: &DVector<f64>| {
        let mut y = &h.phi * x;
        y.gemv(1.0, &h.g0, wa, 1.0);
        y.gemv(1.0, &h.g1, wb, 1.0);
        y
    };
    rec.push(sys, 0.0, &x)?;
    for k in 0..count - 1 {
        let (t0, t1) = (k as f64 * dt, (k + 1) as f64 * dt);
        let mut t = t0;
        while let Some(tj) = jumps.next_inside(t0, t1) {
            // a jump strictly inside (t0, t1): integrate to it with its own hold
            let piece = foh(a, b, tj - t)?;
            right(&jumps, t, &mut wa);
            left(&jumps, tj, &mut wb);
            x = step(&piece, &x, &wa, &wb);
            t = tj;
        }
        right(&jumps, t, &mut wa);
        left(&jumps, t1, &mut wb);
        if t == t0 {
            next.gemv(1.0, &hold.phi, &x, 0.0);
            next.gemv(1.0, &hold.g0, &wa, 1.0);
            next.gemv(1.0, &hold.g1, &wb, 1.0);
        } else {
            let piece = foh(a, b, t1 - t)?;
            next = step(&piece, &x, &wa, &wb);
        }
        std::mem::swap(&mut x, &mut next);
        if !rec.push(sys, t1, &x)? {
            return Ok(rec.finish(Some(t1), k + 1, 0));
        }
    }
    Ok(rec.finish(None, count - 1, 0))
}
