//! Time integration of `x' = f(t, x)` behind one trait: forward Euler, classic RK4,
//! Dormand–Prince 5(4) with error control, and the exact solution of a linear system
//! `x' = A x + B w(t)` for inputs linear between samples (first-order hold), split at the
//! inputs' jumps.
//!
//! Every method returns the state at the sample times `t_k = k·dt`, k = 0..=N. Fixed-step
//! methods step with `h = dt`; their stability limit (largest stable `h` for the eigenvalues of
//! A) is [`stability_limit`]. A solution that grows past [`DIVERGENCE_BOUND`] or turns
//! non-finite stops, and the trajectory says where.
//!
//! Every solve takes a [`Token`] ([`Run::cancel`]): it is checked every
//! [`CANCEL_INTERVAL`] samples (and rk45 steps), and a cancelled solve returns
//! [`SolveError::Cancelled`], never a divergence.
//!
//! Files: this one holds the common types (the [`Dynamics`] and [`Solver`] traits, the sample
//! count, the recorder); `fixed.rs` Euler, RK4 and their stability limits; `dopri.rs`
//! Dormand–Prince; `exact.rs` the matrix-exponential (first-order-hold) recursion; `modal.rs`
//! the same recursion in modal coordinates, for outputs only.

use crate::cancel::{Cancelled, Token};
use nalgebra::{DMatrix, DVector};

mod dopri;
mod events;
mod exact;
mod fixed;
mod modal;

pub use dopri::DormandPrince;
pub use events::{
    Crossing, EventSolver, Switched, SwitchedRun, SwitchedTrajectory, EVENT_TOL, MAX_CROSSINGS,
};
pub use exact::{exact_with, foh, zoh, Exact, Foh};
pub use fixed::{stability_limit, Euler, Rk4};
pub use modal::{exact_outputs, Outputs};

/// A state magnitude beyond which a solution is reported as diverged.
pub const DIVERGENCE_BOUND: f64 = 1e6;

/// A solve checks its [`Token`] once every this many samples (and rk45 once every this many
/// steps): a cancel stops it within 64 samples' work.
pub const CANCEL_INTERVAL: usize = 64;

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
    /// A time `t_c ≥ t` such that the inputs stay equal to `w(t)` on `[t, t_c)` (a road between
    /// its events: before a step, after a bump); the modal exact solver advances such a stretch
    /// without reading the inputs. Default `t`: nothing known.
    fn inputs_constant_until(&self, t: f64) -> f64 {
        t
    }
}

/// A system with the jump times of its inputs made known (see [`Dynamics::input_jumps`]).
pub struct WithJumps<'a> {
    pub sys: &'a dyn Dynamics,
    pub jumps: Vec<f64>,
}

/// The [`Dynamics`] methods a wrapper passes on to its `sys` unchanged.
macro_rules! forward_dynamics {
    () => {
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
    };
}

impl Dynamics for WithJumps<'_> {
    forward_dynamics!();
    fn input_jumps(&self) -> Vec<f64> {
        self.jumps.clone()
    }
    fn inputs_constant_until(&self, t: f64) -> f64 {
        self.sys.inputs_constant_until(t)
    }
}

/// A system with the stretches of constant input made known (see
/// [`Dynamics::inputs_constant_until`]): `until(t)` is that time for the inputs of `sys`.
pub struct WithHolds<'a> {
    pub sys: &'a dyn Dynamics,
    pub until: &'a dyn Fn(f64) -> f64,
}

impl Dynamics for WithHolds<'_> {
    forward_dynamics!();
    fn input_jumps(&self) -> Vec<f64> {
        self.sys.input_jumps()
    }
    fn inputs_constant_until(&self, t: f64) -> f64 {
        (self.until)(t)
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
            // B w column by column (as gemv does), skipping the inputs that are 0 (the
            // actuators of an open loop, the roads not driven): the same sums, less work
            for (j, &wj) in w.iter().enumerate() {
                if wj != 0.0 {
                    dx.axpy(wj, &self.b.column(j), 1.0);
                }
            }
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
    /// A switched solve ([`EventSolver`]) located more than [`MAX_CROSSINGS`] crossings by
    /// `t` s: the solution chatters on a switch.
    #[error(
        "the nonlinear solve located {count} switching events by t = {t:.4} s (the limit): the \
         solution chatters on a contact or a damper switch; use a smaller dt or a smoother input"
    )]
    TooManyEvents { t: f64, count: usize },
    /// The solve's [`Token`] was cancelled (not a failure: the caller drops the run).
    #[error(transparent)]
    Cancelled(#[from] Cancelled),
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
    /// Integrates [`Run`].
    fn integrate(&self, run: Run<'_>) -> Result<Trajectory, SolveError>;
    /// Integrates from `x0` at t = 0 to `t_end`, sampling every `dt`; nobody can cancel it.
    fn solve(
        &self,
        sys: &dyn Dynamics,
        x0: &DVector<f64>,
        dt: f64,
        t_end: f64,
    ) -> Result<Trajectory, SolveError> {
        self.integrate(Run::new(sys, x0, dt, t_end))
    }
}

/// One solve: the system, `x(0)`, the sample interval, the end time and the token that can
/// stop it.
#[derive(Clone, Copy)]
pub struct Run<'a> {
    pub sys: &'a dyn Dynamics,
    pub x0: &'a DVector<f64>,
    pub dt: f64,
    pub t_end: f64,
    /// Checked every [`CANCEL_INTERVAL`] samples: cancelled, the solve returns
    /// [`SolveError::Cancelled`].
    pub cancel: &'a Token,
}

/// The token of the runs nobody cancels ([`Run::new`]).
static NEVER: std::sync::LazyLock<Token> = std::sync::LazyLock::new(Token::never);

impl<'a> Run<'a> {
    /// A solve of `sys` from `x0` sampled every `dt` up to `t_end` that nobody can cancel.
    pub fn new(sys: &'a dyn Dynamics, x0: &'a DVector<f64>, dt: f64, t_end: f64) -> Run<'a> {
        Run {
            sys,
            x0,
            dt,
            t_end,
            cancel: &NEVER,
        }
    }

    /// The same solve, stopped once `cancel` is cancelled.
    pub fn cancelled_by(self, cancel: &'a Token) -> Run<'a> {
        Run { cancel, ..self }
    }
}

/// The most samples one solve records (t = 0, dt, …, t_end): 2,000,000.
pub const MAX_SAMPLES: usize = 2_000_000;

/// The most steps (accepted plus rejected) one rk45 solve takes beyond one per sample before
/// it gives up with [`SolveError::StepBudget`]: a run of `N` samples may take `N - 1 +
/// RK45_STEP_BUDGET` steps. Counted in steps, not seconds, so the answer does not depend on the
/// machine's load. rk45 samples by dense output, so the ordinary runs take fewer steps than
/// samples; only a stiff system (`--set mu=1e-5`) or an input far faster than the samples
/// reach the budget.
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

pub(crate) fn samples(dt: f64, t_end: f64) -> Result<usize, SolveError> {
    sample_count(dt, t_end)
}

pub(crate) struct Recorder<'a> {
    cancel: &'a Token,
    t: Vec<f64>,
    x: DMatrix<f64>,
    w: DMatrix<f64>,
    len: usize,
    wbuf: DVector<f64>,
}

impl<'a> Recorder<'a> {
    pub(crate) fn new(n: usize, m: usize, count: usize, cancel: &'a Token) -> Recorder<'a> {
        Recorder {
            cancel,
            t: Vec::with_capacity(count),
            x: DMatrix::zeros(n, count),
            w: DMatrix::zeros(m, count),
            len: 0,
            wbuf: DVector::zeros(m),
        }
    }
    /// Stores a sample; `Ok(false)` when the state has diverged, `Err(Cancelled)` when the
    /// token was cancelled (checked before every [`CANCEL_INTERVAL`]th sample, the first too).
    pub(crate) fn push(
        &mut self,
        sys: &dyn Dynamics,
        t: f64,
        x: &DVector<f64>,
    ) -> Result<bool, SolveError> {
        if self.len.is_multiple_of(CANCEL_INTERVAL) {
            self.cancel.check()?;
        }
        if !x
            .iter()
            .all(|v| v.is_finite() && v.abs() < DIVERGENCE_BOUND)
        {
            return Ok(false);
        }
        sys.inputs(t, &mut self.wbuf);
        self.x.set_column(self.len, x);
        self.w.set_column(self.len, &self.wbuf);
        self.t.push(t);
        self.len += 1;
        Ok(true)
    }
    pub(crate) fn finish(
        mut self,
        diverged_at: Option<f64>,
        steps: usize,
        rejected: usize,
    ) -> Trajectory {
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
