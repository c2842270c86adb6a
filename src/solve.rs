//! Time integration of `x' = f(t, x)` behind one trait: forward Euler, classic RK4,
//! Dormand–Prince 5(4) with error control, and the exact solution of a linear system
//! `x' = A x + B w(t)` for inputs linear between samples (first-order hold), split at the
//! inputs' jumps.
//!
//! Every method returns the state at the sample times `t_k = k·dt`, k = 0..=N. Fixed-step
//! methods step with `h = dt`; their stability limit (largest stable `h` for the eigenvalues of
//! A) is [`stability_limit`]. A solution that grows past [`DIVERGENCE_BOUND`] or turns
//! non-finite stops, and the trajectory says where.

use crate::lti::ModalForm;
use nalgebra::{Complex, DMatrix, DVector};

/// A state magnitude beyond which a solution is reported as diverged.
pub const DIVERGENCE_BOUND: f64 = 1e6;

thread_local! {
    static CANCEL: std::cell::RefCell<Option<std::sync::Arc<std::sync::atomic::AtomicBool>>> =
        const { std::cell::RefCell::new(None) };
}

/// Runs `f` with `flag` as this thread's cancel flag: once it is set, a time integration
/// started inside stops at its next 64th sample as if it had diverged (the caller then drops
/// the meaningless result). The TUI's solve worker abandons superseded solves with it.
pub fn with_cancel<R>(
    flag: std::sync::Arc<std::sync::atomic::AtomicBool>,
    f: impl FnOnce() -> R,
) -> R {
    let previous = CANCEL.with(|c| c.replace(Some(flag)));
    let r = f();
    CANCEL.with(|c| *c.borrow_mut() = previous);
    r
}

fn cancelled() -> bool {
    CANCEL.with(|c| {
        c.borrow()
            .as_ref()
            .is_some_and(|f| f.load(std::sync::atomic::Ordering::Relaxed))
    })
}

/// The right-hand side of an ODE, with inputs `w(t)` exposed for output equations.
pub trait Dynamics {
    /// Number of states.
    fn dim(&self) -> usize;
    /// Number of inputs.
    fn n_inputs(&self) -> usize;
    /// Inputs at time `t`.
    fn inputs(&self, t: f64, w: &mut DVector<f64>);
    /// `dx = f(t, x)`.
    fn deriv(&self, t: f64, x: &DVector<f64>, dx: &mut DVector<f64>);
    /// `(A, B)` when the system is linear, `x' = A x + B w(t)`: the exact solver needs it.
    fn linear(&self) -> Option<(&DMatrix<f64>, &DMatrix<f64>)> {
        None
    }
    /// Times at which the inputs jump (a road step), s. The exact solver splits its interval
    /// there and takes the one-sided limits `w(t_j ∓ δ)`; between jumps the inputs must be
    /// continuous. Default: none.
    fn input_jumps(&self) -> Vec<f64> {
        Vec::new()
    }
}

/// A system with the jump times of its inputs made known (see [`Dynamics::input_jumps`]).
pub struct WithJumps<'a> {
    pub sys: &'a dyn Dynamics,
    pub jumps: Vec<f64>,
}

impl Dynamics for WithJumps<'_> {
    fn dim(&self) -> usize {
        self.sys.dim()
    }
    fn n_inputs(&self) -> usize {
        self.sys.n_inputs()
    }
    fn inputs(&self, t: f64, w: &mut DVector<f64>) {
        self.sys.inputs(t, w)
    }
    fn deriv(&self, t: f64, x: &DVector<f64>, dx: &mut DVector<f64>) {
        self.sys.deriv(t, x, dx)
    }
    fn linear(&self) -> Option<(&DMatrix<f64>, &DMatrix<f64>)> {
        self.sys.linear()
    }
    fn input_jumps(&self) -> Vec<f64> {
        self.jumps.clone()
    }
}

/// A linear system driven by an input function.
pub struct LinearSystem<'a> {
    pub a: &'a DMatrix<f64>,
    pub b: &'a DMatrix<f64>,
    pub input: &'a dyn Fn(f64, &mut DVector<f64>),
}

impl Dynamics for LinearSystem<'_> {
    fn dim(&self) -> usize {
        self.a.nrows()
    }
    fn n_inputs(&self) -> usize {
        self.b.ncols()
    }
    fn inputs(&self, t: f64, w: &mut DVector<f64>) {
        (self.input)(t, w)
    }
    fn deriv(&self, t: f64, x: &DVector<f64>, dx: &mut DVector<f64>) {
        // the input vector is a per-thread scratch buffer: no allocation per call
        INPUT_SCRATCH.with(|cell| {
            let mut w = cell.borrow_mut();
            if w.len() != self.b.ncols() {
                *w = DVector::zeros(self.b.ncols());
            }
            (self.input)(t, &mut w);
            dx.gemv(1.0, self.a, x, 0.0);
            dx.gemv(1.0, self.b, &w, 1.0);
        })
    }
    fn linear(&self) -> Option<(&DMatrix<f64>, &DMatrix<f64>)> {
        Some((self.a, self.b))
    }
}

thread_local! {
    /// The inputs `w(t)` of [`LinearSystem::deriv`] (re-entrant calls would need a second one;
    /// an input function does not call `deriv`).
    static INPUT_SCRATCH: std::cell::RefCell<DVector<f64>> =
        std::cell::RefCell::new(DVector::zeros(0));
}

/// States and inputs at the sample times.
#[derive(Debug, Clone)]
pub struct Trajectory {
    pub t: Vec<f64>,
    /// States, one column per sample.
    pub x: DMatrix<f64>,
    /// Inputs, one column per sample.
    pub w: DMatrix<f64>,
    /// Time at which the solution left [`DIVERGENCE_BOUND`] (samples stop there).
    pub diverged_at: Option<f64>,
    /// Accepted and rejected steps (adaptive method), or steps taken.
    pub steps: usize,
    pub rejected: usize,
}

/// Why a solve could not start.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SolveError {
    #[error("time step dt must be > 0 and finite, got {0}")]
    BadStep(f64),
    #[error("end time must be > 0 and finite, got {0}")]
    BadEnd(f64),
    /// `t_end / dt` samples (a float: it may be far beyond `usize`, or infinite).
    #[error("{:.3e} samples are too many; use a larger dt or a shorter t_end (limit {})", .0, MAX_SAMPLES)]
    TooManySamples(f64),
    #[error("the exact solver needs a linear system")]
    NotLinear,
    #[error("the system has a non-finite entry (NaN or infinity)")]
    NotFinite,
    #[error("the adaptive step fell below {0:e} s at t = {1:.4} s: the problem is too stiff or singular")]
    StepTooSmall(f64, f64),
    /// rk45 used up [`RK45_STEP_BUDGET`] steps (accepted plus rejected) by `t` s, with a last
    /// step of `h` s.
    #[error(
        "rk45 gave up after {} steps more than the samples, at t = {:.4} s (step {:.1e} s): the \
         problem is stiff (a mode far faster than the run) or its input changes too fast; use \
         exact, or a larger mu, or a smoother road",
        RK45_STEP_BUDGET,
        .t,
        .h
    )]
    StepBudget { t: f64, h: f64 },
}

/// The integration methods.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Method {
    Euler,
    Rk4,
    Rk45,
    Exact,
}

impl Method {
    pub const ALL: [Method; 4] = [Method::Exact, Method::Rk45, Method::Rk4, Method::Euler];

    pub fn name(self) -> &'static str {
        match self {
            Method::Euler => "euler",
            Method::Rk4 => "rk4",
            Method::Rk45 => "rk45",
            Method::Exact => "exact",
        }
    }

    pub fn parse(s: &str) -> Option<Method> {
        Method::ALL.into_iter().find(|m| m.name() == s)
    }

    /// A solver for this method with default tolerances.
    pub fn solver(self) -> Box<dyn Solver> {
        match self {
            Method::Euler => Box::new(Euler),
            Method::Rk4 => Box::new(Rk4),
            Method::Rk45 => Box::new(DormandPrince::default()),
            Method::Exact => Box::new(Exact),
        }
    }
}

/// One integration method.
pub trait Solver {
    fn method(&self) -> Method;
    /// Integrates from `x0` at t = 0 to `t_end`, sampling every `dt`.
    fn solve(
        &self,
        sys: &dyn Dynamics,
        x0: &DVector<f64>,
        dt: f64,
        t_end: f64,
    ) -> Result<Trajectory, SolveError>;
}

/// The most samples one solve records (t = 0, dt, …, t_end): 2,000,000.
pub const MAX_SAMPLES: usize = 2_000_000;

/// The most steps (accepted plus rejected) one rk45 solve takes beyond one per sample before
/// it gives up with [`SolveError::StepBudget`]: a run of `N` samples may take `N - 1 +
/// RK45_STEP_BUDGET` steps. Counted in steps, not seconds, so the answer does not depend on the
/// machine's load. rk45 lands on every sample, so the ordinary runs take one step per sample
/// (a 5 s full-car run on a bump or a class-H road at 1 kHz: 5000 steps and ≤ 10 more); only a
/// stiff system (`--set mu=1e-5`) or an input far faster than the samples reach the budget.
pub const RK45_STEP_BUDGET: usize = 200_000;

/// Sample count `⌊t_end / dt + 10⁻⁹⌋ + 1`, after checking `dt` and `t_end`.
///
/// The quotient is compared with [`MAX_SAMPLES`] as a float before any conversion, so that
/// `t_end / dt` beyond `usize` (or infinite, `dt = 5e-324`) is an error, never an overflow.
pub fn sample_count(dt: f64, t_end: f64) -> Result<usize, SolveError> {
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(SolveError::BadStep(dt));
    }
    if !(t_end > 0.0 && t_end.is_finite()) {
        return Err(SolveError::BadEnd(t_end));
    }
    let q = (t_end / dt + 1e-9).floor();
    // q + 1 > MAX_SAMPLES  ⇔  q ≥ MAX_SAMPLES (q is an integer); q is ≥ 0 or +inf, never NaN
    if q >= MAX_SAMPLES as f64 {
        return Err(SolveError::TooManySamples(q + 1.0));
    }
    Ok(q as usize + 1)
}

fn samples(dt: f64, t_end: f64) -> Result<usize, SolveError> {
    sample_count(dt, t_end)
}

struct Recorder {
    t: Vec<f64>,
    x: DMatrix<f64>,
    w: DMatrix<f64>,
    len: usize,
    wbuf: DVector<f64>,
}

impl Recorder {
    fn new(n: usize, m: usize, count: usize) -> Recorder {
        Recorder {
            t: Vec::with_capacity(count),
            x: DMatrix::zeros(n, count),
            w: DMatrix::zeros(m, count),
            len: 0,
            wbuf: DVector::zeros(m),
        }
    }
    /// Stores a sample; false when the state has diverged.
    fn push(&mut self, sys: &dyn Dynamics, t: f64, x: &DVector<f64>) -> bool {
        if self.len > 0 && self.len.is_multiple_of(64) && cancelled() {
            return false;
        }
        if !x
            .iter()
            .all(|v| v.is_finite() && v.abs() < DIVERGENCE_BOUND)
        {
            return false;
        }
        sys.inputs(t, &mut self.wbuf);
        self.x.set_column(self.len, x);
        self.w.set_column(self.len, &self.wbuf);
        self.t.push(t);
        self.len += 1;
        true
    }
    fn finish(mut self, diverged_at: Option<f64>, steps: usize, rejected: usize) -> Trajectory {
        if self.len < self.x.ncols() {
            self.x = self.x.columns(0, self.len).into_owned();
            self.w = self.w.columns(0, self.len).into_owned();
        }
        Trajectory {
            t: self.t,
            x: self.x,
            w: self.w,
            diverged_at,
            steps,
            rejected,
        }
    }
}

/// Forward Euler: `x_{k+1} = x_k + h f(t_k, x_k)`; global error O(h); stable iff
/// `|1 + hλ| ≤ 1` for every eigenvalue λ.
pub struct Euler;

impl Solver for Euler {
    fn method(&self) -> Method {
        Method::Euler
    }
    fn solve(
        &self,
        sys: &dyn Dynamics,
        x0: &DVector<f64>,
        dt: f64,
        t_end: f64,
    ) -> Result<Trajectory, SolveError> {
        let count = samples(dt, t_end)?;
        let mut rec = Recorder::new(sys.dim(), sys.n_inputs(), count);
        let mut x = x0.clone();
        let mut dx = DVector::zeros(sys.dim());
        rec.push(sys, 0.0, &x);
        for k in 0..count - 1 {
            let t = k as f64 * dt;
            sys.deriv(t, &x, &mut dx);
            x.axpy(dt, &dx, 1.0);
            if !rec.push(sys, (k + 1) as f64 * dt, &x) {
                return Ok(rec.finish(Some((k + 1) as f64 * dt), k + 1, 0));
            }
        }
        Ok(rec.finish(None, count - 1, 0))
    }
}

/// Classic fourth-order Runge–Kutta with fixed step h = dt; global error O(h⁴).
pub struct Rk4;

impl Solver for Rk4 {
    fn method(&self) -> Method {
        Method::Rk4
    }
    fn solve(
        &self,
        sys: &dyn Dynamics,
        x0: &DVector<f64>,
        dt: f64,
        t_end: f64,
    ) -> Result<Trajectory, SolveError> {
        let count = samples(dt, t_end)?;
        let n = sys.dim();
        let mut rec = Recorder::new(n, sys.n_inputs(), count);
        let mut x = x0.clone();
        let (mut k1, mut k2, mut k3, mut k4) = (
            DVector::zeros(n),
            DVector::zeros(n),
            DVector::zeros(n),
            DVector::zeros(n),
        );
        let mut tmp = DVector::zeros(n);
        rec.push(sys, 0.0, &x);
        for k in 0..count - 1 {
            let t = k as f64 * dt;
            sys.deriv(t, &x, &mut k1);
            tmp.copy_from(&x);
            tmp.axpy(dt / 2.0, &k1, 1.0);
            sys.deriv(t + dt / 2.0, &tmp, &mut k2);
            tmp.copy_from(&x);
            tmp.axpy(dt / 2.0, &k2, 1.0);
            sys.deriv(t + dt / 2.0, &tmp, &mut k3);
            tmp.copy_from(&x);
            tmp.axpy(dt, &k3, 1.0);
            sys.deriv(t + dt, &tmp, &mut k4);
            x.axpy(dt / 6.0, &k1, 1.0);
            x.axpy(dt / 3.0, &k2, 1.0);
            x.axpy(dt / 3.0, &k3, 1.0);
            x.axpy(dt / 6.0, &k4, 1.0);
            if !rec.push(sys, (k + 1) as f64 * dt, &x) {
                return Ok(rec.finish(Some((k + 1) as f64 * dt), k + 1, 0));
            }
        }
        Ok(rec.finish(None, count - 1, 0))
    }
}

/// Dormand–Prince 5(4) (the ode45 of MATLAB): fifth-order solution, embedded fourth-order error
/// estimate, step control `h ← h·min(5, max(0.2, 0.9·err^(−1/5)))` with the RMS error norm
/// `err = ‖e_i / (atol + rtol·max(|x_i|, |x̂_i|))‖`. Steps are cut to land on each sample time.
///
/// Reference: Dormand & Prince (1980); Hairer, Nørsett & Wanner, *Solving ODEs I*, II.5.
pub struct DormandPrince {
    pub rtol: f64,
    pub atol: f64,
}

impl Default for DormandPrince {
    fn default() -> Self {
        DormandPrince {
            rtol: 1e-6,
            atol: 1e-9,
        }
    }
}

const DP_C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const DP_A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// Fifth-order weights (equal to the last row of A: FSAL) minus fourth-order weights.
const DP_E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

impl Solver for DormandPrince {
    fn method(&self) -> Method {
        Method::Rk45
    }
    fn solve(
        &self,
        sys: &dyn Dynamics,
        x0: &DVector<f64>,
        dt: f64,
        t_end: f64,
    ) -> Result<Trajectory, SolveError> {
        let count = samples(dt, t_end)?;
        let n = sys.dim();
        let mut rec = Recorder::new(n, sys.n_inputs(), count);
        let mut x = x0.clone();
        let mut k: Vec<DVector<f64>> = (0..7).map(|_| DVector::zeros(n)).collect();
        let mut tmp = DVector::zeros(n);
        let mut t = 0.0;
        let mut h = dt.min(1e-3);
        let (mut steps, mut rejected) = (0usize, 0usize);
        rec.push(sys, 0.0, &x);
        sys.deriv(t, &x, &mut k[0]);
        for s in 1..count {
            let target = s as f64 * dt;
            while t < target - 1e-12 * target.max(1.0) {
                let hh = h.min(target - t);
                if hh < 1e-14 * target.max(1.0) {
                    return Err(SolveError::StepTooSmall(hh, t));
                }
                if steps + rejected >= count + RK45_STEP_BUDGET {
                    return Err(SolveError::StepBudget { t, h: hh });
                }
                for stage in 1..7 {
                    tmp.copy_from(&x);
                    for (j, kj) in k.iter().enumerate().take(stage) {
                        let a = DP_A[stage][j];
                        if a != 0.0 {
                            tmp.axpy(hh * a, kj, 1.0);
                        }
                    }
                    sys.deriv(t + DP_C[stage] * hh, &tmp, &mut k[stage]);
                }
                // tmp holds the 5th-order solution (stage 7 input, FSAL)
                let mut err = 0.0;
                for i in 0..n {
                    let e: f64 = (0..7).map(|j| DP_E[j] * k[j][i]).sum::<f64>() * hh;
                    let sc = self.atol + self.rtol * x[i].abs().max(tmp[i].abs());
                    err += (e / sc).powi(2);
                }
                let err = (err / n.max(1) as f64).sqrt();
                if !err.is_finite() {
                    return Ok(rec.finish(Some(t), steps, rejected));
                }
                if err <= 1.0 {
                    t += hh;
                    x.copy_from(&tmp);
                    let (first, rest) = k.split_at_mut(6);
                    first[0].copy_from(&rest[0]);
                    steps += 1;
                    let fac = if err == 0.0 {
                        5.0
                    } else {
                        (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
                    };
                    // do not let a step cut to land on a sample shrink the next one
                    h = (hh * fac).max(if hh < h { h } else { 0.0 });
                } else {
                    rejected += 1;
                    h = hh * (0.9 * err.powf(-0.2)).clamp(0.1, 1.0);
                }
            }
            if !rec.push(sys, target, &x) {
                return Ok(rec.finish(Some(target), steps, rejected));
            }
        }
        Ok(rec.finish(None, steps, rejected))
    }
}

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
    fn solve(
        &self,
        sys: &dyn Dynamics,
        x0: &DVector<f64>,
        dt: f64,
        t_end: f64,
    ) -> Result<Trajectory, SolveError> {
        let (a, b) = sys.linear().ok_or(SolveError::NotLinear)?;
        let hold = foh(a, b, dt)?;
        exact_with(&hold, sys, x0, dt, t_end)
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

fn check_finite(a: &DMatrix<f64>, b: &DMatrix<f64>, dt: f64) -> Result<(), SolveError> {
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

/// The input jumps within a run, sorted; one within 1e-9·dt of a sample is at the sample.
fn jump_times(sys: &dyn Dynamics, dt: f64, t_end: f64) -> Vec<f64> {
    let mut jumps: Vec<f64> = sys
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
    jumps.sort_by(f64::total_cmp);
    jumps.dedup();
    jumps
}

/// The first-order-hold recursion with a precomputed [`Foh`] over `dt`; intervals holding an
/// input jump are split there (see [`Exact`]).
pub fn exact_with(
    hold: &Foh,
    sys: &dyn Dynamics,
    x0: &DVector<f64>,
    dt: f64,
    t_end: f64,
) -> Result<Trajectory, SolveError> {
    let count = samples(dt, t_end)?;
    let n = sys.dim();
    let m = sys.n_inputs();
    let (a, b) = sys.linear().ok_or(SolveError::NotLinear)?;
    let mut rec = Recorder::new(n, m, count);
    let mut x = x0.clone();
    let mut next = DVector::zeros(n);
    let jumps = jump_times(sys, dt, t_end);
    // one-sided input values at a time that may be a jump
    let delta = |t: f64| 1e-12 * t.abs().max(1.0);
    let is_jump = |t: f64| jumps.contains(&t);
    let (mut wa, mut wb) = (DVector::zeros(m), DVector::zeros(m));
    let right = |t: f64, w: &mut DVector<f64>| {
        if is_jump(t) {
            sys.inputs(t + delta(t), w)
        } else {
            sys.inputs(t, w)
        }
    };
    let left = |t: f64, w: &mut DVector<f64>| {
        if is_jump(t) {
            sys.inputs(t - delta(t), w)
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
    let mut ji = 0;
    rec.push(sys, 0.0, &x);
    for k in 0..count - 1 {
        let (t0, t1) = (k as f64 * dt, (k + 1) as f64 * dt);
        while ji < jumps.len() && jumps[ji] <= t0 {
            ji += 1;
        }
        let mut t = t0;
        while ji < jumps.len() && jumps[ji] < t1 {
            // a jump strictly inside (t0, t1): integrate to it with its own hold
            let tj = jumps[ji];
            let piece = foh(a, b, tj - t)?;
            right(t, &mut wa);
            left(tj, &mut wb);
            x = step(&piece, &x, &wa, &wb);
            t = tj;
            ji += 1;
        }
        right(t, &mut wa);
        left(t1, &mut wb);
        if t == t0 {
            next.gemv(1.0, &hold.phi, &x, 0.0);
            next.gemv(1.0, &hold.g0, &wa, 1.0);
            next.gemv(1.0, &hold.g1, &wb, 1.0);
        } else {
            let piece = foh(a, b, t1 - t)?;
            next = step(&piece, &x, &wa, &wb);
        }
        std::mem::swap(&mut x, &mut next);
        if !rec.push(sys, t1, &x) {
            return Ok(rec.finish(Some(t1), k + 1, 0));
        }
    }
    Ok(rec.finish(None, count - 1, 0))
}

/// Largest stable fixed step of `method` for eigenvalues `eigs`, s. `None` when no step is
/// stable or for methods without a limit (exact, rk45). Eigenvalues are first cleaned by
/// [`crate::analysis::clean_eigenvalue`] (`|Re λ| ≤ 1e-9·|λ|` is 0: an undamped mode).
///
/// Euler: `|1 + hλ| ≤ 1` ⇔ `h ≤ −2 Re λ / |λ|²`, so no step is stable when Re λ ≥ 0 (an
/// undamped or unstable mode). RK4: the first `h` with `|R(hλ)| = 1`,
/// `R(z) = 1 + z + z²/2 + z³/6 + z⁴/24`, found by scanning and bisection along the ray; its
/// region holds the imaginary axis up to `|hλ| = 2√2`, so an undamped mode has a finite limit;
/// no step is stable when Re λ > 0.
pub fn stability_limit(method: Method, eigs: &[Complex<f64>]) -> Option<f64> {
    let mut limit = f64::INFINITY;
    for l in eigs {
        let l = &crate::analysis::clean_eigenvalue(*l);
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

/// Outputs `y = C x + D w` at the sample times, without the states.
#[derive(Debug, Clone)]
pub struct Outputs {
    pub t: Vec<f64>,
    /// One row per output row of C, one entry per sample.
    pub y: Vec<Vec<f64>>,
    /// As [`Trajectory::diverged_at`].
    pub diverged_at: Option<f64>,
    /// True when the modal recursion computed them, false for the matrix-exponential fallback.
    pub modal: bool,
}

/// The exact (first-order-hold, split at jumps) response of the outputs `y = C x + D w` of a
/// linear system: the same samples as [`Exact`] followed by `C X + D W`, computed in modal
/// form when `modal` (the [`ModalForm`] of the system's A) is given and trusted.
///
/// Method: in modal coordinates `z = W x` every mode is a scalar ODE `z' = λ z + (W B w)`, so
/// over an interval h with `w` linear from `w₀⁺` to `w₁⁻`
/// `z(t + h) = e^{λh} z + h(E₁(λh) − E₂(λh))·u₀ + h E₂(λh)·u₁`, `u = W B w`,
/// `E₁(μ) = (e^μ − 1)/μ`, `E₂(μ) = (e^μ − 1 − μ)/μ²` (power series for |μ| < 0.5), the
/// scalar form of the block exponential in [`foh`]. A conjugate pair is carried by its upper
/// member (a complex multiply is the pair's 2x2 rotation-and-decay block) and contributes
/// `2 Re[(C v) z]`; a real mode `Re[(C v) z]`. Only the non-zero inputs enter `W B w`, and only
/// the rows of C are formed, O(n·(p + m)) a step instead of O(n²).
///
/// Requirements: `sys.linear()` is `Some((A, B))` and `modal` is A's modal form. The modal
/// path also needs a bound on the states: `max |x_i| ≤ Σ_k max_i|V_ik|·|z_k|`; should it reach
/// [`DIVERGENCE_BOUND`] (or the basis be untrusted), the whole run falls back to the
/// matrix-exponential recursion, so divergence is reported exactly as by [`Exact`].
pub fn exact_outputs(
    sys: &dyn Dynamics,
    modal: Option<&ModalForm>,
    c: &DMatrix<f64>,
    d: &DMatrix<f64>,
    x0: &DVector<f64>,
    dt: f64,
    t_end: f64,
) -> Result<Outputs, SolveError> {
    let (a, b) = sys.linear().ok_or(SolveError::NotLinear)?;
    check_finite(a, b, dt)?;
    let count = samples(dt, t_end)?;
    if let Some(m) = modal.filter(|m| m.trusted() && m.v.nrows() == a.nrows()) {
        if let Some(out) = modal_outputs(m, sys, b, c, d, x0, dt, t_end, count)? {
            return Ok(out);
        }
    }
    let traj = Exact.solve(sys, x0, dt, t_end)?;
    let y = c * &traj.x + d * &traj.w;
    Ok(Outputs {
        y: (0..y.nrows())
            .map(|i| y.row(i).iter().copied().collect())
            .collect(),
        t: traj.t,
        diverged_at: traj.diverged_at,
        modal: false,
    })
}

/// `(e^μ, E₁(μ), E₂(μ))` of [`exact_outputs`].
fn hold_coefficients(mu: Complex<f64>) -> (Complex<f64>, Complex<f64>, Complex<f64>) {
    let e = mu.exp();
    if mu.norm() < 0.5 {
        // E₁ = Σ μᵏ/(k+1)!, E₂ = Σ μᵏ/(k+2)!; 18 terms reach round-off for |μ| < 0.5
        let (mut e1, mut e2) = (Complex::new(0.0, 0.0), Complex::new(0.0, 0.0));
        let mut term = Complex::new(1.0, 0.0); // μᵏ/(k+1)!
        for k in 0..18 {
            e1 += term;
            let next = term * mu / (k as f64 + 2.0); // μ^(k+1)/(k+2)!
            e2 += term / (k as f64 + 2.0);
            term = next;
        }
        (e, e1, e2)
    } else {
        let one = Complex::new(1.0, 0.0);
        (e, (e - one) / mu, (e - one - mu) / (mu * mu))
    }
}

/// One mode's hold over `h`: `(e^{λh}, coefficient of u₀, coefficient of u₁)`.
fn mode_hold(l: Complex<f64>, h: f64) -> (Complex<f64>, Complex<f64>, Complex<f64>) {
    let (e, e1, e2) = hold_coefficients(l * h);
    (e, (e1 - e2) * h, e2 * h)
}

#[allow(clippy::too_many_arguments)]
fn modal_outputs(
    m: &ModalForm,
    sys: &dyn Dynamics,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
    d: &DMatrix<f64>,
    x0: &DVector<f64>,
    dt: f64,
    t_end: f64,
    count: usize,
) -> Result<Option<Outputs>, SolveError> {
    let n = m.v.nrows();
    let (nin, p) = (b.ncols(), c.nrows());
    // one mode per real eigenvalue and per pair (its Im λ > 0 member)
    let modes: Vec<usize> = (0..n).filter(|&k| m.eigenvalues[k].im >= 0.0).collect();
    let nm = modes.len();
    let lam: Vec<Complex<f64>> = modes.iter().map(|&k| m.eigenvalues[k]).collect();
    let fac: Vec<f64> = lam
        .iter()
        .map(|l| if l.im > 0.0 { 2.0 } else { 1.0 })
        .collect();
    // W B (modes × inputs), f·C V (outputs × modes), f·max_i |V_ik|
    let mut wb = vec![Complex::new(0.0, 0.0); nm * nin];
    let mut cv = vec![Complex::new(0.0, 0.0); p * nm];
    let mut vmax = vec![0.0; nm];
    let mut z = vec![Complex::new(0.0, 0.0); nm];
    for (q, &k) in modes.iter().enumerate() {
        for j in 0..nin {
            wb[q * nin + j] = (0..n).map(|i| m.w[(k, i)] * b[(i, j)]).sum();
        }
        for o in 0..p {
            cv[o * nm + q] = (0..n)
                .map(|i| m.v[(i, k)] * c[(o, i)])
                .sum::<Complex<f64>>()
                * fac[q];
        }
        vmax[q] = fac[q] * (0..n).map(|i| m.v[(i, k)].norm()).fold(0.0, f64::max);
        z[q] = (0..n).map(|i| m.w[(k, i)] * x0[i]).sum();
    }
    let hold: Vec<_> = lam.iter().map(|&l| mode_hold(l, dt)).collect();
    let jumps = jump_times(sys, dt, t_end);
    let delta = |t: f64| 1e-12 * t.abs().max(1.0);
    let is_jump = |t: f64| jumps.contains(&t);
    let project = |w: &DVector<f64>, u: &mut [Complex<f64>]| {
        u.iter_mut().for_each(|x| *x = Complex::new(0.0, 0.0));
        for j in 0..nin {
            let wj = w[j];
            if wj != 0.0 {
                for q in 0..nm {
                    u[q] += wb[q * nin + j] * wj;
                }
            }
        }
    };
    let bound = |z: &[Complex<f64>]| -> f64 {
        z.iter()
            .zip(&vmax)
            .map(|(z, v)| v * (z.re.abs() + z.im.abs()))
            .sum()
    };
    // NaN counts as diverging
    let diverging = |z: &[Complex<f64>]| {
        bound(z).partial_cmp(&DIVERGENCE_BOUND) != Some(std::cmp::Ordering::Less)
    };
    let mut y: Vec<Vec<f64>> = (0..p).map(|_| Vec::with_capacity(count)).collect();
    let mut t_out = Vec::with_capacity(count);
    let mut w = DVector::zeros(nin);
    let mut w_side = DVector::zeros(nin);
    let (mut u0, mut u1) = (
        vec![Complex::new(0.0, 0.0); nm],
        vec![Complex::new(0.0, 0.0); nm],
    );
    let record = |z: &[Complex<f64>], w: &DVector<f64>, y: &mut Vec<Vec<f64>>| {
        for (o, yo) in y.iter_mut().enumerate() {
            let mut v = 0.0;
            for q in 0..nm {
                let (a, b) = (cv[o * nm + q], z[q]);
                v += a.re * b.re - a.im * b.im;
            }
            for j in 0..nin {
                let wj = w[j];
                if wj != 0.0 {
                    v += d[(o, j)] * wj;
                }
            }
            yo.push(v);
        }
    };
    if diverging(&z) {
        return Ok(None);
    }
    sys.inputs(0.0, &mut w);
    record(&z, &w, &mut y);
    t_out.push(0.0);
    // u0: the projected input at the start of the next interval (right limit)
    if is_jump(0.0) {
        sys.inputs(delta(0.0), &mut w_side);
        project(&w_side, &mut u0);
    } else {
        project(&w, &mut u0);
    }
    let mut ji = 0;
    for k in 0..count - 1 {
        let (t0, t1) = (k as f64 * dt, (k + 1) as f64 * dt);
        while ji < jumps.len() && jumps[ji] <= t0 {
            ji += 1;
        }
        let mut t = t0;
        while ji < jumps.len() && jumps[ji] < t1 {
            // a jump strictly inside (t0, t1): integrate to it, restart from its right limit
            let tj = jumps[ji];
            sys.inputs(tj - delta(tj), &mut w_side);
            project(&w_side, &mut u1);
            for q in 0..nm {
                let (e, g0, g1) = mode_hold(lam[q], tj - t);
                z[q] = e * z[q] + g0 * u0[q] + g1 * u1[q];
            }
            sys.inputs(tj + delta(tj), &mut w_side);
            project(&w_side, &mut u0);
            t = tj;
            ji += 1;
        }
        sys.inputs(t1, &mut w);
        let jump_at_end = is_jump(t1);
        if jump_at_end {
            sys.inputs(t1 - delta(t1), &mut w_side);
            project(&w_side, &mut u1);
        } else {
            project(&w, &mut u1);
        }
        if t == t0 {
            for q in 0..nm {
                let (e, g0, g1) = hold[q];
                z[q] = e * z[q] + g0 * u0[q] + g1 * u1[q];
            }
        } else {
            for q in 0..nm {
                let (e, g0, g1) = mode_hold(lam[q], t1 - t);
                z[q] = e * z[q] + g0 * u0[q] + g1 * u1[q];
            }
        }
        if diverging(&z) {
            return Ok(None);
        }
        record(&z, &w, &mut y);
        t_out.push(t1);
        if jump_at_end {
            sys.inputs(t1 + delta(t1), &mut w_side);
            project(&w_side, &mut u0);
        } else {
            std::mem::swap(&mut u0, &mut u1);
        }
    }
    Ok(Some(Outputs {
        t: t_out,
        y,
        diverged_at: None,
        modal: true,
    }))
}
