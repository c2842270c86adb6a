//! What a student should know about a time response that ran: typed values, rendered by the
//! front ends through [`Display`](std::fmt::Display) (the JSON `warnings` strings are these
//! texts, word for word; scripts read them).

use crate::solve::{Method, DIVERGENCE_BOUND};
use std::f64::consts::TAU;
use std::fmt;

/// One warning of a [`Series`](super::Series).
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub enum Warning {
    /// Euler on a model with an undamped mode `λ = ±jω` (`omega`, rad/s): `|1 + hλ| > 1` for
    /// every `h > 0`, so no time step is stable.
    EulerUndamped { omega: f64 },
    /// `dt` is above the fixed-step `method`'s stability limit `limit`, s.
    AboveStabilityLimit { method: Method, dt: f64, limit: f64 },
    /// The `method` solution (the method asked for) left [`DIVERGENCE_BOUND`] at `t`, s.
    Diverged { method: Method, t: f64 },
    /// An actuator reached its force limit, so the exact run was re-solved with rk45 (the
    /// controller's message, which names the actuator, the limit and the time).
    ForceLimit(String),
    /// The controller's own remark on the loop (e.g. a PID fed through by its force).
    Controller(String),
    /// A warning of one of several runs drawn together (overlays, a comparison).
    Run {
        label: String,
        warning: Box<Warning>,
    },
    /// One of several runs drawn together failed (`why`), the others still show.
    RunFailed { label: String, why: String },
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Warning::EulerUndamped { omega } => write!(
                f,
                "no time step is stable for an undamped mode (λ = ±{}j 1/s, {} Hz): Euler multiplies its amplitude by √(1 + h²ω²) > 1 at every step, so any motion of it grows without bound",
                crate::fmt_sig(*omega, 4),
                crate::fmt_sig(*omega / TAU, 4)
            ),
            Warning::AboveStabilityLimit { method, dt, limit } => write!(
                f,
                "dt = {} s is above the {} stability limit {} s: the numerical solution grows without bound",
                crate::fmt_num(*dt),
                method.name(),
                crate::fmt_sig(*limit, 3)
            ),
            Warning::Diverged { method, t } => write!(
                f,
                "the {} solution diverged at t = {} s (|x| > {:e}); the samples stop there",
                method.name(),
                crate::fmt_sig(*t, 4),
                DIVERGENCE_BOUND
            ),
            Warning::ForceLimit(message) | Warning::Controller(message) => f.write_str(message),
            Warning::Run { label, warning } => write!(f, "{label}: {warning}"),
            Warning::RunFailed { label, why } => write!(f, "{label}: {why}"),
        }
    }
}

/// As its text (the JSON `warnings` strings).
impl serde::Serialize for Warning {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}
