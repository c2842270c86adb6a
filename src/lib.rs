//! suspension-lab: a terminal teaching lab for vehicle suspension dynamics.
//!
//! One pipeline: model file → [`model`] → [`mechanics`] (M, C, K) → [`lti`] (A, B, C, D) →
//! [`solve`] / [`analysis`] → charts and tables. A [`scenario`] (model, parameters, roads,
//! methods, typed controllers, sliders) builds the [`experiment`]s that the command line, the
//! lessons and the sliders run. The core never depends on the front ends ([`cli`], [`tui`]).

#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

// The pipeline, bottom up (docs/architecture.md draws it and states the dependency rule).

// Helpers: cancellation tokens, diagnostics with FILE:LINE:COL, expressions.
pub mod cancel;
pub mod diag;
pub mod expr;
pub mod files;

// Model files and the models that ship.
pub mod catalog;
pub mod model;

// M, C, K → A, B, C, D → time responses and analyses.
pub mod analysis;
pub mod lti;
pub mod mechanics;
pub mod road;
pub mod solve;

// Controllers: specs, LQR, closed loops.
pub mod control;

// What views run: one experiment, and scenarios (sliders, overlays, comparisons).
pub mod experiment;
pub mod scenario;

// The jobs service: the one worker pool every front end's computations go through.
pub mod jobs;

// Student progress (event log, credit, stores), lessons, and plain-text views of results.
pub mod lesson;
pub mod progress;
pub mod report;

// Front ends (the SSH classroom only with the `classroom` feature, on by default).
#[cfg(feature = "classroom")]
pub mod classroom;
pub mod cli;
pub mod tui;

/// Formats a number compactly for tables and messages: integers without a fraction, others
/// with up to 6 significant digits, very large/small values in scientific notation.
pub fn fmt_num(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    if !x.is_finite() {
        return format!("{x}");
    }
    if x.fract() == 0.0 && x.abs() < 1e15 {
        return format!("{}", x as i64);
    }
    fmt_sig(x, 6)
}

/// `x` with `sig` significant digits, trailing zeros removed.
pub fn fmt_sig(x: f64, sig: usize) -> String {
    if x == 0.0 || !x.is_finite() {
        return if x == 0.0 { "0".into() } else { format!("{x}") };
    }
    let mag = x.abs().log10().floor() as i32;
    if !(-4..15).contains(&mag) {
        let s = format!("{:.*e}", sig.saturating_sub(1), x);
        return match s.split_once('e') {
            Some((m, e)) => {
                let m = if m.contains('.') {
                    m.trim_end_matches('0').trim_end_matches('.')
                } else {
                    m
                };
                format!("{m}e{e}")
            }
            None => s,
        };
    }
    let decimals = (sig as i32 - 1 - mag).max(0) as usize;
    let s = format!("{:.*}", decimals, x);
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn formats_numbers() {
        assert_eq!(super::fmt_num(290.0), "290");
        assert_eq!(super::fmt_num(1.29), "1.29");
        assert_eq!(super::fmt_num(-0.5), "-0.5");
        assert_eq!(super::fmt_sig(1.163456789, 4), "1.163");
        assert_eq!(super::fmt_sig(1.5e-7, 3), "1.5e-7");
    }
}
