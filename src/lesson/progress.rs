//! A student's progress: see [`crate::progress`] (the event log, credit, the store interface
//! and the local file store). Kept under `lesson` too, where earlier builds had it.

pub use crate::progress::*;
