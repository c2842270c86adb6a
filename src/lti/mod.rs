//! Linear time-invariant state space `x' = A x + B w`, `y = C x + D w`, with named states,
//! inputs and outputs; exact discretisation; eigenvalues; frequency response.
//!
//! Built from [`Mechanics`] with the state `x = [q, q' − M⁻¹C_r r]`, which keeps the road
//! velocity `r'` out of the equations:
//! `A = [[0, I], [−M⁻¹K, −M⁻¹C]]`, `B = [[M⁻¹C_r, 0], [M⁻¹(K_r − C M⁻¹C_r), M⁻¹B_u]]`,
//! with inputs `w = [r; u]` (roads first, then actuators).

use crate::mechanics::Mechanics;
use nalgebra::{Complex, DMatrix, DVector};

/// A state-space model with names.
#[derive(Debug, Clone)]
pub struct StateSpace {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub d: DMatrix<f64>,
    /// The constant of each output, `y = C x + D u + y0` (`contact(TYRE)`'s static load,
    /// N; 0 for the other outputs): [`crate::mechanics::OutputRow::offset`]. The dynamics,
    /// gains and frequency responses ignore it (a constant has no gain).
    pub y0: DVector<f64>,
    pub states: Vec<String>,
    pub inputs: Vec<String>,
    pub outputs: Vec<String>,
    pub output_units: Vec<String>,
    /// The first `n_road` inputs are road displacements, the rest actuator forces.
    pub n_road: usize,
}

/// Errors from building or analysing a state space.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LtiError {
    #[error("the mass matrix is not positive definite")]
    MassNotPositive,
    #[error("output '{0}' depends on the road velocity (an acceleration next to a damped tyre); it is not finite for a road step")]
    RoadVelocityOutput(String),
    #[error("the system matrix has a non-finite entry (NaN or infinity)")]
    NotFinite,
    #[error("the eigenvalue iteration did not converge")]
    NoConvergence,
    /// The computation's token was cancelled (not a failure: the caller drops the result).
    #[error(transparent)]
    Cancelled(#[from] crate::cancel::Cancelled),
}

impl StateSpace {
    /// Builds the state space of the assembled mechanics (all outputs of the model).
    pub fn from_mechanics(mech: &Mechanics) -> Result<StateSpace, LtiError> {
        let n = mech.dofs.len();
        let (nr, na) = (mech.roads.len(), mech.actuators.len());
        let chol = mech.m.clone().cholesky().ok_or(LtiError::MassNotPositive)?;
        let minv = chol.inverse();
        let minv_k = &minv * &mech.k;
        let minv_c = &minv * &mech.c;
        let minv_cr = &minv * &mech.cr;
        let road_b = &minv * (&mech.kr - &mech.c * &minv_cr);
        let minv_bu = &minv * &mech.bu;
        let mut a = DMatrix::zeros(2 * n, 2 * n);
        a.view_mut((0, n), (n, n)).fill_with_identity();
        a.view_mut((n, 0), (n, n)).copy_from(&(-&minv_k));
        a.view_mut((n, n), (n, n)).copy_from(&(-&minv_c));
        let mut b = DMatrix::zeros(2 * n, nr + na);
        b.view_mut((0, 0), (n, nr)).copy_from(&minv_cr);
        b.view_mut((n, 0), (n, nr)).copy_from(&road_b);
        b.view_mut((n, nr), (n, na)).copy_from(&minv_bu);
        let p = mech.outputs.len();
        let mut c = DMatrix::zeros(p, 2 * n);
        let mut d = DMatrix::zeros(p, nr + na);
        for (i, o) in mech.outputs.iter().enumerate() {
            // q'' = −M⁻¹K x1 − M⁻¹C x2 + M⁻¹(K_r − C M⁻¹C_r) r + M⁻¹B_u u + M⁻¹C_r r'; each
            // row entry is one dot product (`tr_dot`: no transposed copies, no temporaries)
            let acc = o.a.iter().any(|&x| x != 0.0);
            let through_a =
                |m: &DMatrix<f64>, j: usize| if acc { m.column(j).dot(&o.a) } else { 0.0 };
            for j in 0..n {
                c[(i, j)] = o.q[j] - through_a(&minv_k, j);
                c[(i, n + j)] = o.v[j] - through_a(&minv_c, j);
            }
            for j in 0..nr {
                d[(i, j)] = minv_cr.column(j).dot(&o.v) + through_a(&road_b, j) + o.r[j];
                let rdot = through_a(&minv_cr, j) + o.rdot[j];
                if rdot.abs() > 1e-12 * (1.0 + o.a.amax()) {
                    return Err(LtiError::RoadVelocityOutput(o.name.clone()));
                }
            }
            for j in 0..na {
                d[(i, nr + j)] = through_a(&minv_bu, j) + o.u[j];
            }
        }
        let mut states = mech.dofs.clone();
        states.extend(mech.dofs.iter().map(|d| format!("{d}_velocity")));
        let mut inputs = mech.roads.clone();
        inputs.extend(mech.actuators.iter().cloned());
        Ok(StateSpace {
            a,
            b,
            c,
            d,
            y0: DVector::from_iterator(p, mech.outputs.iter().map(|o| o.offset)),
            states,
            inputs,
            outputs: mech.outputs.iter().map(|o| o.name.clone()).collect(),
            output_units: mech.outputs.iter().map(|o| o.unit.clone()).collect(),
            n_road: nr,
        })
    }

    pub fn n_states(&self) -> usize {
        self.a.nrows()
    }

    pub fn input_index(&self, name: &str) -> Option<usize> {
        self.inputs.iter().position(|s| s == name)
    }

    pub fn output_index(&self, name: &str) -> Option<usize> {
        self.outputs.iter().position(|s| s == name)
    }

    /// True when every entry of A, B, C, D is finite.
    pub fn is_finite(&self) -> bool {
        [&self.a, &self.b, &self.c, &self.d]
            .iter()
            .all(|m| m.iter().all(|x| x.is_finite()))
    }

    /// Eigenvalues of A (real Schur form), or an error for NaN entries / no convergence.
    pub fn eigenvalues(&self) -> Result<Vec<Complex<f64>>, LtiError> {
        eigenvalues(&self.a)
    }

    /// Keeps only the named outputs, in the given order.
    pub fn select_outputs(&self, names: &[String]) -> Option<StateSpace> {
        let idx: Option<Vec<usize>> = names.iter().map(|n| self.output_index(n)).collect();
        let idx = idx?;
        let mut s = self.clone();
        s.c = self.c.select_rows(idx.iter());
        s.d = self.d.select_rows(idx.iter());
        s.y0 = DVector::from_iterator(idx.len(), idx.iter().map(|&i| self.y0[i]));
        s.outputs = idx.iter().map(|&i| self.outputs[i].clone()).collect();
        s.output_units = idx.iter().map(|&i| self.output_units[i].clone()).collect();
        Some(s)
    }
}

/// Eigenvalues of a real square matrix via `Schur::try_new` (never loops on NaN).
pub fn eigenvalues(a: &DMatrix<f64>) -> Result<Vec<Complex<f64>>, LtiError> {
    Ok(real_schur(a)?.2)
}

/// `(Q, T, eigenvalues)` of [`real_schur`].
pub(crate) type RealSchur = (DMatrix<f64>, DMatrix<f64>, Vec<Complex<f64>>);

/// The real Schur form `A = Q T Qᵀ` (Q orthogonal, T quasi upper triangular: upper Hessenberg
/// with a non-zero subdiagonal entry only inside a 2x2 block of a complex pair) and the
/// eigenvalues in T's diagonal order. Errors on a non-finite A or no convergence (never loops
/// on NaN).
pub(crate) fn real_schur(a: &DMatrix<f64>) -> Result<RealSchur, LtiError> {
    if !a.iter().all(|x| x.is_finite()) {
        return Err(LtiError::NotFinite);
    }
    if a.nrows() == 0 {
        return Ok((a.clone(), a.clone(), vec![]));
    }
    // deflation at ε relative to the neighbouring diagonal entries (LAPACK's test); should
    // that not converge (a noise floor above it), at the looser 1e-14·(1 + max|A|)
    let schur = nalgebra::Schur::try_new(a.clone(), f64::EPSILON, 10_000)
        .or_else(|| nalgebra::Schur::try_new(a.clone(), 1e-14 * (1.0 + a.amax()), 10_000))
        .ok_or(LtiError::NoConvergence)?;
    let eigs = schur.complex_eigenvalues().iter().copied().collect();
    let (q, t) = schur.unpack();
    Ok((q, t, eigs))
}

mod eigen;
mod frequency;
mod modal;

pub use eigen::{clean_eigenvalue, damping_ratio, is_undamped, EIG_TOL};
pub use frequency::{FrequencyEvaluator, HessenbergEvaluator, ModalEvaluator};
pub use modal::{ModalForm, MODAL_CONDITION_LIMIT};
