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
    /// A semi-active `controller` (its text) runs only in nonlinear physics, which was
    /// therefore selected for a run that did not name a physics.
    NonlinearSelected { controller: String },
    /// Linear physics: the linear contact force `F_static + k_t (r − z) + c_t (ṙ − ż)` of
    /// `tyre` fell below 0 (a real tyre cannot pull: the wheel would leave the road). First at
    /// `t`, s, for `duration`, s (the first stretch below 0), `times` stretches in all lasting
    /// `total`, s; lowest `min_force`, N (< 0).
    LiftOff {
        tyre: String,
        t: f64,
        duration: f64,
        times: usize,
        total: f64,
        min_force: f64,
    },
    /// Linear physics: the deflection of `stop`'s ends passed its `gap` (m) in compression
    /// (`compression` true) or rebound by `by` (m, the largest penetration, reached at `t`, s):
    /// a real suspension would be on its stop, which the linear model does not have.
    StopPassed {
        stop: String,
        compression: bool,
        gap: f64,
        by: f64,
        t: f64,
    },
    /// `what` (modes, a Bode plot, an LQR design) uses the linear model of a model with
    /// nonlinear elements: the scalar `k` and `c`, stops open, tyres in contact.
    Linearisation { what: String },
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
            Warning::NonlinearSelected { controller } => write!(
                f,
                "controller '{controller}' is a semi-active damper law, which runs only in nonlinear physics: nonlinear physics selected (--physics nonlinear)"
            ),
            Warning::LiftOff {
                tyre,
                t,
                duration,
                times,
                total,
                min_force,
            } => {
                write!(
                    f,
                    "tyre '{tyre}' would lift off at t = {} s for {} ms (",
                    crate::fmt_sig(*t, 4),
                    crate::fmt_sig(duration * 1e3, 3)
                )?;
                if *times > 1 {
                    write!(
                        f,
                        "{times} times, {} ms in all; ",
                        crate::fmt_sig(total * 1e3, 3)
                    )?;
                }
                write!(
                    f,
                    "contact force down to {} N): the linear model is not valid here; try --physics nonlinear",
                    crate::fmt_sig(*min_force, 4)
                )
            }
            Warning::StopPassed {
                stop,
                compression,
                gap,
                by,
                t,
            } => write!(
                f,
                "stop '{stop}': the suspension passes its {} gap ({} mm) by {} mm at t = {} s: the linear model has no stops; try --physics nonlinear",
                if *compression { "compression" } else { "rebound" },
                crate::fmt_sig(gap * 1e3, 3),
                crate::fmt_sig(by * 1e3, 3),
                crate::fmt_sig(*t, 4)
            ),
            Warning::Linearisation { what } => write!(
                f,
                "{what}: computed on the linearisation of this model's nonlinear elements (the scalar k and c, stops open, tyres in contact)"
            ),
        }
    }
}

/// As its text (the JSON `warnings` strings).
impl serde::Serialize for Warning {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl Warning {
    /// [`Warning::Linearisation`] of `what` (modes, a Bode plot, an LQR design) when `laws`
    /// has nonlinear elements ([`crate::mechanics::Nonlinear::has_nonlinear_elements`]: a
    /// spring curve, an asymmetric, curved or semi-active damper, a stop), else `None`.
    pub fn linearisation(laws: &crate::mechanics::Nonlinear, what: &str) -> Option<Warning> {
        laws.has_nonlinear_elements()
            .then(|| Warning::Linearisation {
                what: what.to_string(),
            })
    }

    /// [`Warning::LiftOff`] for `tyre` when its linear contact force `contact` (N, at the
    /// samples `t`) falls below 0, else `None`. The stretches below 0 start and end where the
    /// linear interpolation between samples crosses 0 (a run that starts below 0 starts a
    /// stretch at `t[0]`; one that ends below 0 ends it at the last sample).
    pub fn lift_off(tyre: &str, t: &[f64], contact: &[f64]) -> Option<Warning> {
        let n = t.len().min(contact.len());
        let min_force = contact[..n].iter().copied().fold(f64::INFINITY, f64::min);
        if n == 0 || min_force >= 0.0 {
            return None;
        }
        // where the segment from sample k−1 to k crosses 0
        let cross = |k: usize| {
            let (f0, f1) = (contact[k - 1], contact[k]);
            t[k - 1] + (t[k] - t[k - 1]) * f0 / (f0 - f1)
        };
        let mut stretches: Vec<(f64, f64)> = Vec::new();
        let mut start = (contact[0] < 0.0).then_some(t[0]);
        for (k, f) in contact.iter().enumerate().take(n).skip(1) {
            match (start, *f < 0.0) {
                (None, true) => start = Some(cross(k)),
                (Some(s), false) => {
                    stretches.push((s, cross(k)));
                    start = None;
                }
                _ => {}
            }
        }
        if let Some(s) = start {
            stretches.push((s, t[n - 1]));
        }
        let &(t0, t1) = stretches.first()?;
        Some(Warning::LiftOff {
            tyre: tyre.to_string(),
            t: t0,
            duration: t1 - t0,
            times: stretches.len(),
            total: stretches.iter().map(|(a, b)| b - a).sum(),
            min_force,
        })
    }

    /// [`Warning::StopPassed`] for each gap of `stop` that the deflection `d` (m, at the
    /// samples `t`; positive = extension) passes: the compression gap when `−d > gap`, the
    /// rebound gap (if any) when `d > gap`, each with its largest penetration and its time.
    pub fn stops_passed(
        stop: &str,
        t: &[f64],
        d: &[f64],
        compression_gap: f64,
        rebound_gap: Option<f64>,
    ) -> Vec<Warning> {
        let deepest = |sign: f64, gap: f64| {
            t.iter()
                .zip(d)
                .map(|(t, d)| (*t, sign * d - gap))
                .filter(|(_, p)| *p > 0.0)
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(t, by)| Warning::StopPassed {
                    stop: stop.to_string(),
                    compression: sign < 0.0,
                    gap,
                    by,
                    t,
                })
        };
        deepest(-1.0, compression_gap)
            .into_iter()
            .chain(rebound_gap.and_then(|g| deepest(1.0, g)))
            .collect()
    }
}
