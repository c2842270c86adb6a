//! Active suspension control (placeholder until the control issue lands).

use crate::lti::StateSpace;
use crate::mechanics::Mechanics;
use crate::solve::{Dynamics, Trajectory};
use nalgebra::{DMatrix, DVector};

/// A controller as written on the command line.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerSpec {
    pub text: String,
}

impl ControllerSpec {
    pub fn parse(text: &str) -> Result<ControllerSpec, String> {
        Err(format!("controllers are not available yet: '{text}'"))
    }
}

/// A closed loop ready to simulate.
pub struct ClosedLoop<'a> {
    pub a_closed: DMatrix<f64>,
    pub warnings: Vec<String>,
    dynamics: Box<dyn Dynamics + 'a>,
    n_plant: usize,
}

impl ClosedLoop<'_> {
    pub fn dynamics(&self) -> &dyn Dynamics {
        self.dynamics.as_ref()
    }
    pub fn x0(&self, plant: &DVector<f64>) -> DVector<f64> {
        plant.clone()
    }
    pub fn forces(&self, _traj: &Trajectory) -> Vec<(String, Vec<f64>)> {
        Vec::new()
    }
    pub fn plant_trajectory(&self, traj: Trajectory) -> Trajectory {
        let _ = self.n_plant;
        traj
    }
}

/// Builds the closed loop of a plant and a controller.
pub fn closed_loop<'a>(
    _mech: &Mechanics,
    _ss: &StateSpace,
    spec: &ControllerSpec,
    _road: &'a dyn Fn(f64, &mut DVector<f64>),
) -> Result<ClosedLoop<'a>, String> {
    Err(format!(
        "controllers are not available yet: '{}'",
        spec.text
    ))
}
