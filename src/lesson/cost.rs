//! The work an answer or a computed number (`{{ }}`) may ask for, bounded so that one line of
//! a lesson cannot keep a worker (or `check`) busy for seconds: the sum over the time
//! responses it runs of samples × states,
//!
//! ```text
//! work = runs · (⌊t_end / dt⌋ + 1) · 2·n_dof ≤ LIMIT
//! ```
//!
//! where `runs` is 1 when the expression reads a time response (`peak`, `rms`, ...), plus one
//! for each `max_error` (its exact reference run) and each `settling_time` (the passive band
//! of a controlled run). Modes and Bode cost no samples. An expression over the limit is
//! refused before anything runs, and `check` reports it at the answer or the `{{`.

use super::ChartSpec;
use crate::expr::Expr;

/// The most work (samples × states) one answer or computed number may ask for: 250 000
/// samples of the quarter car (4 states), 71 000 of the full car (14 states). A lesson's
/// typical run (5 s at 1 ms: 5 001 samples) is at most 7 % of it.
pub const LIMIT: f64 = 1_000_000.0;

/// The time-response functions of answers (one cached run serves them all).
const SERIES: &[&str] = &[
    "peak",
    "rms",
    "mean",
    "final",
    "static_value",
    "at_t_end",
    "max_error",
    "settling_time",
    "peak_force",
    "rms_force",
    "tyre_load_rms",
    "lift_off",
    "overshoot",
    "lift_off_time",
    "airborne_time",
    "min_contact",
    "power",
];

/// The work an expression asks for on a spec.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cost {
    /// Samples of one run, `⌊t_end / dt⌋ + 1`.
    pub samples: f64,
    /// States of the model, `2 · n_dof`.
    pub states: usize,
    /// Time responses run.
    pub runs: usize,
}

impl Cost {
    /// `runs · samples · states`.
    pub fn work(&self) -> f64 {
        self.runs as f64 * self.samples * self.states as f64
    }

    /// The cost of running `self` and then `other`.
    pub fn plus(self, other: Cost) -> Cost {
        if other.runs == 0 {
            return self;
        }
        if self.runs == 0 {
            return other;
        }
        // one figure for the message: the larger run, and every run counted
        let big = if self.samples * self.states as f64 >= other.samples * other.states as f64 {
            self
        } else {
            other
        };
        Cost {
            runs: self.runs + other.runs,
            ..big
        }
    }

    /// `Err` with a message naming the numbers when the work is over [`LIMIT`].
    pub fn within_limit(&self) -> Result<(), String> {
        if self.work() <= LIMIT {
            return Ok(());
        }
        Err(format!(
            "too much work to compute: {} run(s) of {} samples × {} states = {} sample-states, \
             over the limit of {} (use a larger dt or a shorter t_end)",
            self.runs,
            crate::fmt_sig(self.samples, 4),
            self.states,
            crate::fmt_sig(self.work(), 3),
            crate::fmt_sig(LIMIT, 3),
        ))
    }
}

/// The cost of evaluating `e` on `spec`.
pub fn of(e: &Expr, spec: &ChartSpec) -> Cost {
    let mut calls = Vec::new();
    names(e, &mut calls);
    let series = calls.iter().any(|c| SERIES.contains(c));
    let extra = calls
        .iter()
        .filter(|c| **c == "max_error" || (**c == "settling_time" && !spec.controllers.is_empty()))
        .count();
    let sim = &spec.simulation;
    let samples = if sim.dt > 0.0 && sim.t_end.is_finite() && sim.dt.is_finite() {
        (sim.t_end / sim.dt).floor().max(0.0) + 1.0
    } else {
        f64::INFINITY
    };
    Cost {
        samples,
        states: 2 * spec.model.dofs.len(),
        runs: if series { 1 + extra } else { 0 },
    }
}

/// The function names an expression calls.
fn names<'e>(e: &'e Expr, out: &mut Vec<&'e str>) {
    match e {
        Expr::Num(_) | Expr::Name(_) => {}
        Expr::Neg(a) => names(a, out),
        Expr::Bin(_, a, b) => {
            names(a, out);
            names(b, out);
        }
        Expr::Call(f, args) => {
            out.push(f);
            for a in args {
                names(a, out);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(t_end: f64, dt: f64) -> ChartSpec {
        let model = crate::catalog::Catalog::builtin()
            .expect("built-in models")
            .get("quarter-car")
            .expect("quarter car");
        let mut s = ChartSpec::of_model(model);
        s.simulation.t_end = t_end;
        s.simulation.dt = dt;
        s
    }

    /// Hand count: quarter car (2 DOF → 4 states), 5 s at 1 ms → 5 001 samples; `peak` one
    /// run, `max_error` one more: 2 · 5 001 · 4 = 40 008. Modes cost nothing.
    #[test]
    fn the_work_is_runs_times_samples_times_states() {
        let e = crate::expr::parse("peak(body) + max_error(body)").expect("parses");
        let c = of(&e, &spec(5.0, 1e-3));
        assert_eq!((c.runs, c.samples, c.states), (2, 5001.0, 4));
        assert_eq!(c.work(), 40_008.0);
        assert!(c.within_limit().is_ok());
        let m = crate::expr::parse("mode_freq(1)").expect("parses");
        assert_eq!(of(&m, &spec(999.0, 1e-4)).work(), 0.0);
    }

    /// t_end 999 s at 1 ms: 999 001 samples × 4 states = 3 996 004 > 1e6: refused, with the
    /// numbers in the message.
    #[test]
    fn a_long_run_is_over_the_limit() {
        let e = crate::expr::parse("rms(body)").expect("parses");
        let c = of(&e, &spec(999.0, 1e-3));
        assert_eq!(c.work(), 3_996_004.0);
        let m = c.within_limit().expect_err("over the limit");
        assert_eq!(
            m,
            "too much work to compute: 1 run(s) of 999001 samples × 4 states = 3996004 \
             sample-states, over the limit of 1000000 (use a larger dt or a shorter t_end)"
        );
    }
}
