//! The geometry of a model's side view, read once per solve (data, not drawing).

use crate::model::{Model, PointRef};

/// Where the bodies of a model sit in a side view (for the animated mode shapes).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SideView {
    /// The main body: heave DOF, pitch DOF, longitudinal extent (m).
    pub body: Option<(usize, Option<usize>, f64, f64)>,
    /// The other bodies (wheels): DOF index and longitudinal position (m).
    pub wheels: Vec<(usize, f64)>,
}

impl SideView {
    /// Reads the geometry of a model at parameter values.
    pub fn of(model: &Model, params: &[f64]) -> SideView {
        let dof = |name: &str| model.dofs.iter().position(|d| d == name);
        let main = model
            .bodies
            .iter()
            .position(|b| b.pitch_dof.is_some())
            .unwrap_or(0);
        let mut wheels = Vec::new();
        for (bi, b) in model.bodies.iter().enumerate() {
            if bi == main {
                continue;
            }
            let x = model
                .tyres
                .iter()
                .find(|t| matches!(t.point, PointRef::Body(i, _) if i == bi))
                .and_then(|t| model.roads.get(t.road))
                .and_then(|r| model.eval(&r.x, params).ok())
                .unwrap_or(0.0);
            if let Some(d) = dof(&b.heave_dof) {
                wheels.push((d, if x.is_finite() { x } else { 0.0 }));
            }
        }
        let body = model.bodies.get(main).and_then(|b| {
            let heave = dof(&b.heave_dof)?;
            let pitch = b.pitch_dof.as_deref().and_then(dof);
            let xs: Vec<f64> = b
                .points
                .iter()
                .filter_map(|p| model.eval(&p.x, params).ok())
                .chain(wheels.iter().map(|w| w.1))
                .filter(|x| x.is_finite())
                .collect();
            let lo = xs.iter().copied().fold(0.0f64, f64::min);
            let hi = xs.iter().copied().fold(0.0f64, f64::max);
            Some((heave, pitch, lo, hi))
        });
        SideView { body, wheels }
    }
}
