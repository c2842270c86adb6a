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
            // q'' = −M⁻¹K x1 − M⁻¹C x2 + M⁻¹(K_r − C M⁻¹C_r) r + M⁻¹B_u u + M⁻¹C_r r'
            let aq = -(minv_k.transpose() * &o.a);
            let av = -(minv_c.transpose() * &o.a);
            let cq = &o.q + aq;
            let cv = &o.v + av;
            c.view_mut((i, 0), (1, n)).copy_from(&cq.transpose());
            c.view_mut((i, n), (1, n)).copy_from(&cv.transpose());
            let dr = minv_cr.transpose() * &o.v + road_b.transpose() * &o.a + &o.r;
            let du = minv_bu.transpose() * &o.a + &o.u;
            d.view_mut((i, 0), (1, nr)).copy_from(&dr.transpose());
            d.view_mut((i, nr), (1, na)).copy_from(&du.transpose());
            let rdot = minv_cr.transpose() * &o.a + &o.rdot;
            if rdot.amax() > 1e-12 * (1.0 + o.a.amax()) {
                return Err(LtiError::RoadVelocityOutput(o.name.clone()));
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
        s.outputs = idx.iter().map(|&i| self.outputs[i].clone()).collect();
        s.output_units = idx.iter().map(|&i| self.output_units[i].clone()).collect();
        Some(s)
    }
}

/// Eigenvalues of a real square matrix via `Schur::try_new` (never loops on NaN).
pub fn eigenvalues(a: &DMatrix<f64>) -> Result<Vec<Complex<f64>>, LtiError> {
    if !a.iter().all(|x| x.is_finite()) {
        return Err(LtiError::NotFinite);
    }
    if a.nrows() == 0 {
        return Ok(vec![]);
    }
    let schur = nalgebra::Schur::try_new(a.clone(), 1e-14 * (1.0 + a.amax()), 10_000)
        .ok_or(LtiError::NoConvergence)?;
    Ok(schur.complex_eigenvalues().iter().copied().collect())
}

/// Largest condition number `κ₁(V) = ‖V‖₁‖V⁻¹‖₁` of the eigenvector matrix for which the modal
/// form is used. Round-off in a modal sum grows like `κ·ε` (ε = 2.2e-16); measured against the
/// Hessenberg/LU evaluator on the built-in models and the quarter car swept through critical
/// damping, the disagreement stays below `2e-12·max(κ, 500)` of the response's peak, so up to
/// κ = 1e4 the two agree to ~2e-8 of the peak and at κ ≤ 500 (every built-in model at its
/// defaults) to 1e-9. Above it (A nearly defective, e.g. a mode at critical damping) the
/// callers fall back to the Hessenberg evaluator and to the matrix-exponential recursion.
pub const MODAL_CONDITION_LIMIT: f64 = 1e4;

/// The modal form of A: `A V = V Λ`, `W = V⁻¹`, so `x = V z`, `z' = Λ z + W B w`.
///
/// Method: eigenvalues from the real Schur form; each eigenvector by inverse iteration on
/// `(A − λI) v_{k+1} = v_k` with a complex LU (three iterations from a seeded start vector;
/// vectors of a repeated eigenvalue are orthogonalised against the earlier ones of its
/// cluster, so a semisimple multiple eigenvalue gets a basis of its eigenspace); `W` by a
/// complex LU inverse of V. Columns have unit 2-norm; a conjugate pair's columns are exact
/// conjugates and a real eigenvalue's column is real, so `V`'s columns in the order of
/// [`ModalForm::eigenvalues`] are: each real mode, and each pair as `(v, v̄)`.
///
/// Requirements: A finite. Whether the basis is trustworthy is [`ModalForm::trusted`]
/// (`κ₁(V) ≤` [`MODAL_CONDITION_LIMIT`]); a defective A gives a huge or infinite κ.
///
/// Reference: Golub & Van Loan, *Matrix Computations*, 4th ed., 7.6.1 (inverse iteration),
/// 7.2.2 (the condition of the eigenvector basis).
#[derive(Debug, Clone)]
pub struct ModalForm {
    /// All eigenvalues: real ones, then each pair as `(λ, λ̄)` with Im λ > 0, adjacent.
    pub eigenvalues: Vec<Complex<f64>>,
    /// Right eigenvectors, one column per eigenvalue.
    pub v: DMatrix<Complex<f64>>,
    /// `V⁻¹` (rows are the left eigenvectors), or empty when V is singular.
    pub w: DMatrix<Complex<f64>>,
    /// `κ₁(V)`; `+∞` when V is singular.
    pub condition: f64,
}

impl ModalForm {
    /// The modal form of `a` (see the type's documentation).
    pub fn new(a: &DMatrix<f64>) -> Result<ModalForm, LtiError> {
        let eigs = eigenvalues(a)?;
        let n = a.nrows();
        let untrusted = |eigenvalues: Vec<Complex<f64>>| ModalForm {
            eigenvalues,
            v: DMatrix::zeros(n, 0),
            w: DMatrix::zeros(0, n),
            condition: f64::INFINITY,
        };
        // split into real eigenvalues and pairs (Im λ > 0; the conjugate is implied)
        let mut real = Vec::new();
        let mut upper = Vec::new();
        for l in &eigs {
            if l.im.abs() <= 1e-14 * l.norm() || l.im == 0.0 {
                real.push(Complex::new(l.re, 0.0));
            } else if l.im > 0.0 {
                upper.push(*l);
            }
        }
        let mut ordered = Vec::with_capacity(n);
        ordered.extend(real.iter().copied());
        for l in &upper {
            ordered.push(*l);
            ordered.push(l.conj());
        }
        if ordered.len() != n {
            return Ok(untrusted(eigs));
        }
        let scale = 1.0 + a.amax();
        let ac = a.map(|x| Complex::new(x, 0.0));
        let mut v = DMatrix::<Complex<f64>>::zeros(n, n);
        let mut rng = 0x0005_DEEC_E66D_u64;
        let mut col = 0;
        let mut done: Vec<(Complex<f64>, usize)> = Vec::new();
        while col < n {
            let l = ordered[col];
            let mut m = ac.clone();
            for i in 0..n {
                m[(i, i)] -= l;
            }
            let lu = ComplexLu::new(m, 1e-15 * scale);
            let mut x: Vec<Complex<f64>> = (0..n)
                .map(|_| {
                    rng = rng
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    Complex::new(
                        ((rng >> 11) as f64 / (1u64 << 53) as f64) - 0.5,
                        ((rng >> 13) as f64 / (1u64 << 51) as f64) - 0.5,
                    )
                })
                .collect();
            let cluster: Vec<usize> = done
                .iter()
                .filter(|(m, _)| (m - l).norm() <= 1e-8 * l.norm().max(1e-300))
                .map(|&(_, c)| c)
                .collect();
            for _ in 0..3 {
                lu.solve(&mut x);
                for &c in &cluster {
                    let p: Complex<f64> = (0..n).map(|i| v[(i, c)].conj() * x[i]).sum();
                    for (i, xi) in x.iter_mut().enumerate() {
                        *xi -= p * v[(i, c)];
                    }
                }
                let nrm = x.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
                if !(nrm > 0.0 && nrm.is_finite()) {
                    return Ok(untrusted(ordered));
                }
                x.iter_mut().for_each(|z| *z /= nrm);
            }
            // phase: largest component real and positive (a real mode's vector is then real)
            let imax = (0..n)
                .max_by(|&i, &j| x[i].norm().total_cmp(&x[j].norm()))
                .unwrap_or(0);
            let ph = x[imax].conj() / x[imax].norm();
            x.iter_mut().for_each(|z| *z *= ph);
            // an eigenvector has a round-off residual; a vector orthogonalised out of a
            // defective eigenvalue's one-dimensional eigenspace does not
            let res = (0..n)
                .map(|i| {
                    let ax: Complex<f64> = (0..n).map(|j| ac[(i, j)] * x[j]).sum();
                    (ax - l * x[i]).norm()
                })
                .fold(0.0, f64::max);
            if res.is_nan() || res > 1e-10 * scale {
                return Ok(untrusted(ordered));
            }
            let is_real = l.im == 0.0;
            for i in 0..n {
                v[(i, col)] = if is_real {
                    Complex::new(x[i].re, 0.0)
                } else {
                    x[i]
                };
            }
            done.push((l, col));
            if !is_real {
                for i in 0..n {
                    v[(i, col + 1)] = x[i].conj();
                }
                done.push((l.conj(), col + 1));
                col += 2;
            } else {
                col += 1;
            }
        }
        let norm1 = |m: &DMatrix<Complex<f64>>| {
            (0..m.ncols())
                .map(|j| m.column(j).iter().map(|z| z.norm()).sum::<f64>())
                .fold(0.0, f64::max)
        };
        let Some(w) = v.clone().lu().try_inverse() else {
            return Ok(ModalForm {
                eigenvalues: ordered,
                v,
                w: DMatrix::zeros(0, n),
                condition: f64::INFINITY,
            });
        };
        let condition = norm1(&v) * norm1(&w);
        // two-sided Rayleigh quotients `λ = w A v / (w v)` (second-order accurate; the Schur
        // eigenvalues of a badly scaled A lose digits on its slow modes)
        let av = &ac * &v;
        let mut k = 0;
        while k < n {
            let num: Complex<f64> = (0..n).map(|i| w[(k, i)] * av[(i, k)]).sum();
            let den: Complex<f64> = (0..n).map(|i| w[(k, i)] * v[(i, k)]).sum();
            let l = num / den;
            if ordered[k].im == 0.0 {
                ordered[k] = Complex::new(l.re, 0.0);
                k += 1;
            } else {
                ordered[k] = l;
                ordered[k + 1] = l.conj();
                k += 2;
            }
        }
        Ok(ModalForm {
            eigenvalues: ordered,
            v,
            w,
            condition: if condition.is_finite() {
                condition
            } else {
                f64::INFINITY
            },
        })
    }

    /// True when the eigenvector basis is well enough conditioned for modal sums
    /// (`κ₁(V) ≤` [`MODAL_CONDITION_LIMIT`]).
    pub fn trusted(&self) -> bool {
        self.condition <= MODAL_CONDITION_LIMIT
    }

    /// Number of real eigenvalues (they come first in [`ModalForm::eigenvalues`]).
    pub fn n_real(&self) -> usize {
        self.eigenvalues.iter().take_while(|l| l.im == 0.0).count()
    }
}

/// A complex LU with partial pivoting, for inverse iteration: a zero pivot (an exact
/// eigenvalue) is replaced by `tiny`, so `solve` always returns a (huge) finite vector.
struct ComplexLu {
    m: Vec<Complex<f64>>,
    perm: Vec<usize>,
    n: usize,
}

impl ComplexLu {
    fn new(a: DMatrix<Complex<f64>>, tiny: f64) -> ComplexLu {
        let n = a.nrows();
        let mut m: Vec<Complex<f64>> = (0..n * n).map(|k| a[(k / n, k % n)]).collect();
        let mut perm: Vec<usize> = (0..n).collect();
        for k in 0..n {
            let p = (k..n)
                .max_by(|&i, &j| m[i * n + k].norm().total_cmp(&m[j * n + k].norm()))
                .unwrap_or(k);
            if p != k {
                for j in 0..n {
                    m.swap(k * n + j, p * n + j);
                }
                perm.swap(k, p);
            }
            if m[k * n + k].norm() < tiny {
                m[k * n + k] = Complex::new(tiny, 0.0);
            }
            let piv = m[k * n + k];
            for i in k + 1..n {
                let f = m[i * n + k] / piv;
                m[i * n + k] = f;
                for j in k + 1..n {
                    let v = m[k * n + j];
                    m[i * n + j] -= f * v;
                }
            }
        }
        ComplexLu { m, perm, n }
    }

    fn solve(&self, x: &mut [Complex<f64>]) {
        let n = self.n;
        let b: Vec<Complex<f64>> = self.perm.iter().map(|&p| x[p]).collect();
        x.copy_from_slice(&b);
        for i in 0..n {
            for j in 0..i {
                let v = self.m[i * n + j] * x[j];
                x[i] -= v;
            }
        }
        for i in (0..n).rev() {
            for j in i + 1..n {
                let v = self.m[i * n + j] * x[j];
                x[i] -= v;
            }
            x[i] /= self.m[i * n + i];
        }
    }
}

/// Evaluates `G(jω) = D + Σᵢ rᵢ/(jω − λᵢ)` for one input and one output in O(n) a frequency,
/// with residues `rᵢ = (C vᵢ)(wᵢ B)` of the [`ModalForm`].
///
/// A plain modal sum cancels where `|G|` is far below its terms: at low frequency when `G(0)`
/// (or its slope) is 0, e.g. suspension travel from a road displacement, and at high
/// frequency when `CB = 0`. So, with `s = jω` and the identities
/// `1/(s − λ) = −1/λ − s/λ² + s²/(λ²(s − λ)) = 1/s + λ/s² + λ²/(s²(s − λ))`:
/// - `|s| < min|λ|`: `G = M₀ + s M₁ + s² Σ rᵢ/(λᵢ²(s − λᵢ))`, `M₀ = D − CA⁻¹B`, `M₁ = −CA⁻²B`;
/// - `|s| > max|λ|`: `G = D + CB/s + CAB/s² + s⁻² Σ rᵢλᵢ²/(s − λᵢ)`;
/// - otherwise the plain sum.
///
/// The Taylor coefficients come from real solves with A, not from the modal sums, so the
/// cancellation happens in exact (real) arithmetic.
#[derive(Debug, Clone)]
pub struct ModalEvaluator {
    poles: Vec<Complex<f64>>,
    residues: Vec<Complex<f64>>,
    d: f64,
    /// `(M₀, M₁, min|λ|)` when A is invertible.
    low: Option<(f64, f64, f64)>,
    /// `(CB, CAB, max|λ|)`.
    high: (f64, f64, f64),
}

impl ModalEvaluator {
    /// For input `input` and output `output` of `sys` with the modal form `modal` of `sys.a`
    /// (trusted or not: the caller decides).
    pub fn new(sys: &StateSpace, modal: &ModalForm, input: usize, output: usize) -> Self {
        let n = sys.n_states();
        let mut poles = Vec::with_capacity(n);
        let mut residues = Vec::with_capacity(n);
        if modal.w.nrows() == n && modal.v.ncols() == n {
            for k in 0..n {
                let cv: Complex<f64> = (0..n).map(|i| modal.v[(i, k)] * sys.c[(output, i)]).sum();
                let wb: Complex<f64> = (0..n).map(|i| modal.w[(k, i)] * sys.b[(i, input)]).sum();
                poles.push(modal.eigenvalues[k]);
                residues.push(cv * wb);
            }
        }
        let b = sys.b.column(input).into_owned();
        let c = sys.c.row(output).transpose();
        let d = sys.d[(output, input)];
        let lmin = poles.iter().map(|l| l.norm()).fold(f64::INFINITY, f64::min);
        let lmax = poles.iter().map(|l| l.norm()).fold(0.0, f64::max);
        let lu = sys.a.clone().lu();
        let low = lu.solve(&b).and_then(|x1| {
            let x2 = lu.solve(&x1)?;
            let (m0, m1) = (d - c.dot(&x1), -c.dot(&x2));
            (m0.is_finite() && m1.is_finite() && lmin > 0.0).then_some((m0, m1, lmin))
        });
        let ab = &sys.a * &b;
        ModalEvaluator {
            poles,
            residues,
            d,
            low,
            high: (c.dot(&b), c.dot(&ab), lmax),
        }
    }

    /// `G(jω)`, ω in rad/s (infinite or NaN at a pole on the axis).
    pub fn eval(&self, omega: f64) -> Complex<f64> {
        let s = Complex::new(0.0, omega);
        let w = omega.abs();
        if let Some((m0, m1, _)) = self.low.filter(|l| w < l.2) {
            let mut sum = Complex::new(0.0, 0.0);
            for (l, r) in self.poles.iter().zip(&self.residues) {
                sum += r / (l * l * (s - l));
            }
            return Complex::new(m0, 0.0) + s * m1 + s * s * sum;
        }
        let (cb, cab, lmax) = self.high;
        if w > lmax {
            let mut sum = Complex::new(0.0, 0.0);
            for (l, r) in self.poles.iter().zip(&self.residues) {
                sum += r * l * l / (s - l);
            }
            let si = s.inv();
            return Complex::new(self.d, 0.0) + si * cb + si * si * (cab + sum);
        }
        let mut g = Complex::new(self.d, 0.0);
        for (l, r) in self.poles.iter().zip(&self.residues) {
            g += r / (s - l);
        }
        g
    }
}

/// `G(jω)` of one input/output pair: in modal form when the eigenvector basis is trusted
/// ([`ModalForm::trusted`]), else by the Hessenberg/LU evaluator. Also the Hessenberg
/// evaluator when A has an undamped eigenvalue ([`crate::analysis::is_undamped`]): there
/// `G(jω)` of the undamped model is real and its phase (0 or ±180°) is decided by the signs of
/// round-off, which the modal sum (with `Re λ ≈ ±5e-15`) would draw differently.
pub enum FrequencyEvaluator {
    Modal(ModalEvaluator),
    Hessenberg(HessenbergEvaluator),
}

impl FrequencyEvaluator {
    /// Chooses by the condition of `modal`'s eigenvector basis (and undamped eigenvalues).
    pub fn new(sys: &StateSpace, modal: &ModalForm, input: usize, output: usize) -> Self {
        let undamped = modal
            .eigenvalues
            .iter()
            .any(|l| crate::analysis::is_undamped(*l));
        if modal.trusted() && !undamped {
            FrequencyEvaluator::Modal(ModalEvaluator::new(sys, modal, input, output))
        } else {
            FrequencyEvaluator::Hessenberg(HessenbergEvaluator::new(sys, input, output))
        }
    }

    /// `G(jω)`, ω in rad/s.
    pub fn eval(&mut self, omega: f64) -> Complex<f64> {
        match self {
            FrequencyEvaluator::Modal(m) => m.eval(omega),
            FrequencyEvaluator::Hessenberg(h) => h.eval(omega),
        }
    }

    pub fn is_modal(&self) -> bool {
        matches!(self, FrequencyEvaluator::Modal(_))
    }
}

/// Evaluates `G(jω) = C (jωI − A)⁻¹ B + D` for one input and one output in O(n²) a frequency,
/// after one Hessenberg reduction `A = Q H Qᵀ`: `G = (CQ)(jωI − H)⁻¹(QᵀB) + D`.
pub struct HessenbergEvaluator {
    h: DMatrix<f64>,
    b: DVector<f64>,
    c: DVector<f64>,
    d: f64,
    scratch: Vec<Complex<f64>>,
    rhs: Vec<Complex<f64>>,
}

impl HessenbergEvaluator {
    /// For input column `input` and output row `output` of `sys`.
    pub fn new(sys: &StateSpace, input: usize, output: usize) -> HessenbergEvaluator {
        let hess = nalgebra::Hessenberg::new(sys.a.clone());
        let (q, h) = hess.unpack();
        let b = q.transpose() * sys.b.column(input);
        let c = q.transpose() * sys.c.row(output).transpose();
        let n = h.nrows();
        HessenbergEvaluator {
            h,
            b,
            c,
            d: sys.d[(output, input)],
            scratch: vec![Complex::new(0.0, 0.0); n * n],
            rhs: vec![Complex::new(0.0, 0.0); n],
        }
    }

    /// `G(jω)`, ω in rad/s. Returns NaN if `jωI − A` is singular (a pole on the axis).
    pub fn eval(&mut self, omega: f64) -> Complex<f64> {
        let n = self.h.nrows();
        if n == 0 {
            return Complex::new(self.d, 0.0);
        }
        let m = &mut self.scratch;
        // row-major copy of (jωI − H)
        for i in 0..n {
            for j in 0..n {
                let mut v = Complex::new(-self.h[(i, j)], 0.0);
                if i == j {
                    v.im += omega;
                }
                m[i * n + j] = v;
            }
            self.rhs[i] = Complex::new(self.b[i], 0.0);
        }
        // Gaussian elimination; H is upper Hessenberg, so only row k+1 has an entry below the
        // pivot of column k. Partial pivoting between rows k and k+1.
        for k in 0..n.saturating_sub(1) {
            if m[(k + 1) * n + k].norm() > m[k * n + k].norm() {
                for j in k..n {
                    m.swap(k * n + j, (k + 1) * n + j);
                }
                self.rhs.swap(k, k + 1);
            }
            let piv = m[k * n + k];
            if piv.norm() == 0.0 {
                return Complex::new(f64::NAN, f64::NAN);
            }
            let f = m[(k + 1) * n + k] / piv;
            if f.norm() != 0.0 {
                for j in k..n {
                    let v = m[k * n + j];
                    m[(k + 1) * n + j] -= f * v;
                }
                let r = self.rhs[k];
                self.rhs[k + 1] -= f * r;
            }
        }
        // back substitution
        let mut g = Complex::new(self.d, 0.0);
        for i in (0..n).rev() {
            let mut s = self.rhs[i];
            for j in i + 1..n {
                s -= m[i * n + j] * self.rhs[j];
            }
            let piv = m[i * n + i];
            if piv.norm() == 0.0 {
                return Complex::new(f64::NAN, f64::NAN);
            }
            self.rhs[i] = s / piv;
            g += self.rhs[i] * self.c[i];
        }
        g
    }
}
