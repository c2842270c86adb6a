//! The frequency response `G(jω)` of one input/output pair: modal sums when the modal basis
//! is trusted, else a Hessenberg evaluator.

use super::*;
use nalgebra::{Complex, DMatrix, DVector};

/// `G(jω) = D + Σ rᵢ/(jω − λᵢ)`, O(n) a frequency, with residues `rᵢ = (C vᵢ)(wᵢ B)` of the
/// [`ModalForm`].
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
/// cancellation happens in exact (real) arithmetic. A conjugate pair `(λ, λ̄)` with residues
/// `(ρ, ρ̄)` is summed as one term with one division: with `λ = σ + jβ`,
/// `ρ/(jω − λ) + ρ̄/(jω − λ̄) = (−2 Re(ρλ̄) + j 2ω Re ρ) / (|λ|² − ω² − j 2σω)`.
#[derive(Debug, Clone)]
pub struct ModalEvaluator {
    /// The residues in the plain, low- and high-frequency forms over the same poles.
    plain: Terms,
    low_terms: Terms,
    high_terms: Terms,
    d: f64,
    /// `(M₀, M₁, min|λ|)` when A is invertible.
    low: Option<(f64, f64, f64)>,
    /// `(CB, CAB, max|λ|)`.
    high: (f64, f64, f64),
}

/// The real poles and conjugate pairs of a [`ModalEvaluator`] with one form of their
/// residues (`ρ`, `ρ/λ²` at low frequency or `ρλ²` at high frequency), in structure-of-arrays
/// form so that the sum over the pairs vectorises: a pair `(λ, λ̄)`, `λ = σ + jβ`, adds
/// `(α + jωb) / (γ − ω² + jωδ)` with `α = −2 Re(ρλ̄)`, `b = 2 Re ρ`, `γ = |λ|²`, `δ = −2σ`.
#[derive(Debug, Clone, Default)]
struct Terms {
    /// Real poles `λ` and their residues `ρ`: `ρ/(jω − λ)`.
    real_pole: Vec<f64>,
    real_res: Vec<Complex<f64>>,
    alpha: Vec<f64>,
    beta: Vec<f64>,
    gamma: Vec<f64>,
    delta: Vec<f64>,
}

impl Terms {
    fn with_capacity(n: usize) -> Terms {
        Terms {
            real_pole: Vec::with_capacity(n),
            real_res: Vec::with_capacity(n),
            alpha: Vec::with_capacity(n),
            beta: Vec::with_capacity(n),
            gamma: Vec::with_capacity(n),
            delta: Vec::with_capacity(n),
        }
    }

    fn push(&mut self, l: Complex<f64>, r: Complex<f64>, pair: bool) {
        if pair {
            self.alpha.push(-2.0 * (r.re * l.re + r.im * l.im));
            self.beta.push(2.0 * r.re);
            self.gamma.push(l.norm_sqr());
            self.delta.push(-2.0 * l.re);
        } else {
            self.real_pole.push(l.re);
            self.real_res.push(r);
        }
    }

    /// `Σ ρ/(jω − λ)` over every pole.
    #[inline]
    fn sum(&self, omega: f64) -> Complex<f64> {
        let mut s: Complex<f64> = self
            .real_pole
            .iter()
            .zip(&self.real_res)
            .map(|(&l, &r)| r / Complex::new(-l, omega))
            .sum();
        let w2 = omega * omega;
        let n = self.alpha.len();
        let (al, be) = (&self.alpha[..n], &self.beta[..n]);
        let (ga, de) = (&self.gamma[..n], &self.delta[..n]);
        let (mut sr, mut si) = (0.0, 0.0);
        for i in 0..n {
            let (nr, ni) = (al[i], be[i] * omega);
            let (dr, di) = (ga[i] - w2, de[i] * omega);
            let inv = 1.0 / (dr * dr + di * di);
            sr += (nr * dr + ni * di) * inv;
            si += (ni * dr - nr * di) * inv;
        }
        s.re += sr;
        s.im += si;
        s
    }
}

impl ModalEvaluator {
    /// For input `input` and output `output` of `sys` with the modal form `modal` of `sys.a`
    /// (trusted or not: the caller decides).
    pub fn new(sys: &StateSpace, modal: &ModalForm, input: usize, output: usize) -> Self {
        let n = sys.n_states();
        let (mut plain, mut low_terms, mut high_terms) = (
            Terms::with_capacity(n),
            Terms::with_capacity(n),
            Terms::with_capacity(n),
        );
        let (mut lmin, mut lmax) = (f64::INFINITY, 0.0f64);
        if modal.w.nrows() == n && modal.v.ncols() == n {
            for k in 0..n {
                let l = modal.eigenvalues[k];
                lmin = lmin.min(l.norm());
                lmax = lmax.max(l.norm());
                // a pair is carried by its upper member (the modal form puts (λ, λ̄) adjacent)
                let pair = l.im > 0.0 && k + 1 < n && modal.eigenvalues[k + 1] == l.conj();
                if l.im < 0.0 && k > 0 && modal.eigenvalues[k - 1] == l.conj() {
                    continue;
                }
                let cv: Complex<f64> = (0..n).map(|i| modal.v[(i, k)] * sys.c[(output, i)]).sum();
                let wb: Complex<f64> = (0..n).map(|i| modal.w[(k, i)] * sys.b[(i, input)]).sum();
                let r = cv * wb;
                plain.push(l, r, pair);
                low_terms.push(l, r / (l * l), pair);
                high_terms.push(l, r * l * l, pair);
            }
        }
        let b = sys.b.column(input).into_owned();
        let c = sys.c.row(output).transpose();
        let d = sys.d[(output, input)];
        let lu = sys.a.clone().lu();
        let low = lu.solve(&b).and_then(|x1| {
            let x2 = lu.solve(&x1)?;
            let (m0, m1) = (d - c.dot(&x1), -c.dot(&x2));
            (m0.is_finite() && m1.is_finite() && lmin > 0.0).then_some((m0, m1, lmin))
        });
        let ab = &sys.a * &b;
        ModalEvaluator {
            plain,
            low_terms,
            high_terms,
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
            let sum = self.low_terms.sum(omega);
            return Complex::new(m0, 0.0) + s * m1 + s * s * sum;
        }
        let (cb, cab, lmax) = self.high;
        if w > lmax {
            let sum = self.high_terms.sum(omega);
            let si = s.inv();
            return Complex::new(self.d, 0.0) + si * cb + si * si * (cab + sum);
        }
        let sum = self.plain.sum(omega);
        Complex::new(self.d, 0.0) + sum
    }
}

/// `G(jω)` of one input/output pair: in modal form when the eigenvector basis is trusted
/// ([`ModalForm::trusted`]), else by the Hessenberg/LU evaluator. Also the Hessenberg
/// evaluator when A has an undamped eigenvalue ([`crate::lti::is_undamped`]): there
/// `G(jω)` of the undamped model is real and its phase (0 or ±180°) is decided by the signs of
/// round-off, which the modal sum (with `Re λ ≈ ±5e-15`) would draw differently.
pub enum FrequencyEvaluator {
    Modal(Box<ModalEvaluator>),
    Hessenberg(HessenbergEvaluator),
}

impl FrequencyEvaluator {
    /// Chooses by the condition of `modal`'s eigenvector basis (and undamped eigenvalues).
    pub fn new(sys: &StateSpace, modal: &ModalForm, input: usize, output: usize) -> Self {
        let undamped = modal
            .eigenvalues
            .iter()
            .any(|l| crate::lti::is_undamped(*l));
        if modal.trusted() && !undamped {
            FrequencyEvaluator::Modal(Box::new(ModalEvaluator::new(sys, modal, input, output)))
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
