//! Assembly of the equations of motion from the elements of a [`Model`]:
//!
//! `M q'' + C q' + K q = K_r r + C_r r' + B_u u`
//!
//! `q` are the DOFs (heave in m, pitch/roll in rad, about static equilibrium, up positive),
//! `r` the road displacements and `u` the actuator forces. A point `(x, y)` on a body moves by
//! `z_P = T_P q = z + x·θ + y·φ` (θ nose up, φ left side up). An element from `P1` to `P2`
//! with deflection `δ = z_P1 − z_P2` adds `k (T1 − T2)ᵀ(T1 − T2)` to `K` (potential
//! energy ½kδ²), a damper the same to `C`; a tyre at `P` on road `r` has `δ = z_P − r` and adds
//! `k T_Pᵀ T_P` to `K` and `k T_Pᵀ` to column `r` of `K_r`; an actuator adds `(T1 − T2)ᵀ` to `B_u`.

use crate::expr::Expr;
use crate::model::{outputs, Model, OutputError, PointRef, PointTerm, Value, ValueError};
use nalgebra::{DMatrix, DVector};
use std::fmt::Write;

mod assemble;
mod equations;
pub mod nonlinear;

pub use crate::model::{OutputRow, Quantity};
pub use assemble::assemble;
pub use equations::equations;
pub use nonlinear::Nonlinear;

/// The assembled second-order system at one set of parameter values.
#[derive(Debug, Clone)]
pub struct Mechanics {
    pub model_id: String,
    pub dofs: Vec<String>,
    /// Units of each DOF ("m" or "rad").
    pub dof_units: Vec<&'static str>,
    pub roads: Vec<String>,
    pub actuators: Vec<String>,
    pub m: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub k: DMatrix<f64>,
    pub kr: DMatrix<f64>,
    pub cr: DMatrix<f64>,
    pub bu: DMatrix<f64>,
    pub outputs: Vec<OutputRow>,
    /// Longitudinal and lateral positions of the road inputs, m.
    pub road_x: Vec<f64>,
    pub road_y: Vec<f64>,
    /// Force limits of the actuators, N.
    pub actuator_max: Vec<Option<f64>>,
    /// Parameter values used.
    pub params: Vec<f64>,
    /// The tyres, in file order (for tyre loads).
    pub tyres: Vec<TyreRow>,
    /// The element laws nonlinear physics integrates (each element's linear law where the
    /// file gives no other), the tyres' static loads and gravity.
    pub nonlinear: Nonlinear,
}

/// One tyre: deflection `δ = T_P q − r_road` (positive = the tyre extends, i.e. unloads), tyre
/// force on the wheel `−k δ − c δ'` (up positive).
#[derive(Debug, Clone)]
pub struct TyreRow {
    pub id: String,
    /// `T_P`: the contact point's vertical displacement per DOF.
    pub point: DVector<f64>,
    /// Index of the road input.
    pub road: usize,
    /// Stiffness, N/m.
    pub k: f64,
    /// Damping, N s/m (0 when none).
    pub c: f64,
}

/// Why a model cannot be assembled at the given parameters.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MechanicsError {
    #[error("{0}")]
    BadValue(String),
    #[error(transparent)]
    Value(#[from] ValueError),
    #[error("output '{name}': {source}")]
    Output {
        name: String,
        #[source]
        source: OutputError,
    },
    #[error("the stiffness matrix is singular: {0}. Every DOF needs a spring path to the road.")]
    Singular(String),
}

pub(crate) struct Ctx<'a> {
    model: &'a Model,
    params: &'a [f64],
}

impl Ctx<'_> {
    /// The value of `v`; `what` (formatted only on an error) names it in the message.
    fn val(&self, v: &Value, what: impl std::fmt::Display) -> Result<f64, MechanicsError> {
        self.model.eval(v, self.params).map_err(|e| {
            crate::model::ValueError::In {
                what: what.to_string(),
                source: Box::new(e),
            }
            .into()
        })
    }

    fn point(&self, p: &PointRef) -> Result<Vec<PointTerm>, MechanicsError> {
        Ok(self.model.point_terms(p, self.params)?)
    }

    fn row(&self, p: &PointRef) -> Result<DVector<f64>, MechanicsError> {
        Ok(self.model.point_row(p, self.params)?)
    }
}
