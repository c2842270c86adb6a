//! Where a point of a model moves: the one place the kinematic sign convention lives.
//!
//! A point `(x, y)` on a body moves by `z_P = T_P q = z + x·θ + y·φ` (small angles; `x` forward,
//! `y` left, θ nose up, φ left side up), so `T_P` has 1 at the body's heave DOF, `x` at its pitch
//! DOF and `y` at its roll DOF. Ground does not move (`T_P = 0`).

use super::{Model, PointRef, ValueError};
use nalgebra::DVector;

/// One term of `T_P`: DOF index, coefficient and the coefficient as written ("1" for heave).
#[derive(Debug, Clone, PartialEq)]
pub struct PointTerm {
    pub dof: usize,
    pub coef: f64,
    pub text: String,
}

impl Model {
    /// The terms of `T_P` at parameter values `params`, heave first; zero lever arms are left
    /// out.
    pub fn point_terms(&self, p: &PointRef, params: &[f64]) -> Result<Vec<PointTerm>, ValueError> {
        let mut terms = Vec::new();
        let PointRef::Body(bi, pi) = p else {
            return Ok(terms);
        };
        let b = &self.bodies[*bi];
        terms.push(PointTerm {
            dof: b.heave_index,
            coef: 1.0,
            text: "1".to_string(),
        });
        if let Some(pt) = pi.map(|pi| &b.points[pi]) {
            for (dof, v, what) in [
                (b.pitch_index, &pt.x, "point x"),
                (b.roll_index, &pt.y, "point y"),
            ] {
                if let Some(dof) = dof {
                    let coef = self.eval_what(v, params, what)?;
                    if coef != 0.0 {
                        terms.push(PointTerm {
                            dof,
                            coef,
                            text: v.text.clone(),
                        });
                    }
                }
            }
        }
        Ok(terms)
    }

    /// `T_P` as a row over the DOFs.
    pub fn point_row(&self, p: &PointRef, params: &[f64]) -> Result<DVector<f64>, ValueError> {
        let mut r = DVector::zeros(self.dofs.len());
        for t in self.point_terms(p, params)? {
            r[t.dof] += t.coef;
        }
        Ok(r)
    }

    /// The unit of each DOF: "rad" for pitch and roll, "m" for heave.
    pub fn dof_units(&self) -> Vec<&'static str> {
        let mut units = vec!["m"; self.dofs.len()];
        for b in &self.bodies {
            for i in [b.pitch_index, b.roll_index].into_iter().flatten() {
                units[i] = "rad";
            }
        }
        units
    }
}
