//! Nonlinear physics: the element laws of [`crate::mechanics::nonlinear`] integrated with
//! every switching point located (tyre contact, stops, damper kinks, semi-active switches),
//! in the linear model's coordinates and from its initial state.

use super::*;

impl Experiment {
    /// A time response in nonlinear physics (see the module docs).
    pub(super) fn simulate_nonlinear(
        &mut self,
        _mech: &Mechanics,
        _ss: &StateSpace,
        _s: &Simulation,
        _cancel: &Token,
    ) -> Result<Series, ExperimentError> {
        Err(InputError::Physics("nonlinear physics is not available yet".into()).into())
    }
}
