//! Scenarios: what the command line, the lessons and the sandbox run, above [`crate::experiment`]
//! (one run) and [`crate::control`] (controller design): passive-vs-active comparisons
//! ([`compare`]).

pub mod compare;
