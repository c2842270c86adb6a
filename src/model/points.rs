//! Where a point of a model moves: the one place the kinematic sign convention lives.
//!
//! A point `(x, y)` on a body moves by `z_P = T_P q = z + x·θ + y·φ` (small angles; `x` forward,
//! `y` left, θ nose up, φ left side up), so `T_P` has 1 at the body's heave DOF, `x` at its pitch
//! DOF and `y` at its roll DOF. Ground does not move (`T_P = 0`).

use super::{Model, PointRef, Value, ValueError};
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
        self.visit_terms(p, params, |dof, coef, v| {
            terms.push(PointTerm {
                dof,
                coef,
                text: v.map_or_else(|| "1".to_string(), |v| v.text.clone()),
            })
        })?;
        Ok(terms)
    }

    /// `T_P` as a row over the DOFs (the assembly's hot path: no texts).
    pub fn point_row(&self, p: &PointRef, params: &[f64]) -> Result<DVector<f64>, ValueError> {
        let mut r = DVector::zeros(self.dofs.len());
        self.visit_terms(p, params, |dof, coef, _| r[dof] += coef)?;
        Ok(r)
    }

    /// Calls `f(dof, coefficient, lever arm as written)` for each term of `T_P`: the heave
    /// DOF with 1 (no text), then the pitch DOF with `x` and the roll DOF with `y` where they
    /// are non-zero.
    fn visit_terms<'m>(
        &'m self,
        p: &PointRef,
        params: &[f64],
        mut f: impl FnMut(usize, f64, Option<&'m Value>),
    ) -> Result<(), ValueError> {
        let PointRef::Body(bi, pi) = p else {
            return Ok(());
        };
        let b = &self.bodies[*bi];
        f(b.heave_index, 1.0, None);
        if let Some(pt) = pi.map(|pi| &b.points[pi]) {
            for (dof, v, what) in [
                (b.pitch_index, &pt.x, "point x"),
                (b.roll_index, &pt.y, "point y"),
            ] {
                if let Some(dof) = dof {
                    let coef = self.eval_what(v, params, what)?;
                    if coef != 0.0 {
                        f(dof, coef, Some(v));
                    }
                }
            }
        }
        Ok(())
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
