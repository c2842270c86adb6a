//! The lab's widgets: plain functions from state to a buffer area, each safe in any area down
//! to 0x0.

pub mod chart;
pub mod help;
pub mod matrix;
pub mod metrics;
pub mod modes;
pub mod poles;
pub mod slider;
