//! The modal form of A (eigenvectors by inverse iteration) and its trust test.

use super::*;
use crate::cancel::Token;
use nalgebra::{Complex, DMatrix};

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
/// Method:
/// 1. eigenvalues from the real Schur form `A = Q T Qᵀ` (`real_schur`);
/// 2. each eigenvector by inverse iteration on the quasi-triangular T,
///    `(T − λI) y_{k+1} = y_k`: three solves from a seeded start vector with one complex LU of
///    the Hessenberg matrix `T − λI` (pivoting between adjacent rows, O(n²) to factor and to
///    solve); the vectors of a repeated eigenvalue are orthogonalised against the earlier ones
///    of its cluster, so a semisimple multiple eigenvalue gets a basis of its eigenspace; then
///    `v = Q y`, scaled to unit 2-norm with its largest component real and positive;
/// 3. each vector's residual `max |A v − λ v|` is tested against `1e-10·(1 + max|A|)`: a larger
///    one (a defective eigenvalue) leaves the form untrusted;
/// 4. `W = V⁻¹` by Gauss–Jordan elimination with partial pivoting (about 1.5 n³ complex
///    multiply-adds), and `κ₁(V) = ‖V‖₁‖W‖₁`;
/// 5. each eigenvalue refined by its two-sided Rayleigh quotient `w A v / (w v)`.
///
/// A conjugate pair's columns are exact conjugates and a real eigenvalue's column is real, so
/// `V`'s columns in the order of [`ModalForm::eigenvalues`] are: each real mode, and each pair
/// as `(v, v̄)`.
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
    /// The modal form of `a` (see the type's documentation); nobody can cancel it.
    pub fn new(a: &DMatrix<f64>) -> Result<ModalForm, LtiError> {
        ModalForm::new_cancellable(a, &Token::never())
    }

    /// [`ModalForm::new`], with `cancel` checked before each eigenvector (O(n²) each):
    /// cancelled, `Err(LtiError::Cancelled)`.
    pub fn new_cancellable(a: &DMatrix<f64>, cancel: &Token) -> Result<ModalForm, LtiError> {
        cancel.check()?;
        let (q, t, eigs) = real_schur(a)?;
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
        let mut v = DMatrix::<Complex<f64>>::zeros(n, n);
        // the eigenvectors in Schur coordinates (`v = Q y`; the same inner products)
        let mut ys = DMatrix::<Complex<f64>>::zeros(n, n);
        let mut x = vec![Complex::new(0.0, 0.0); n];
        // A V, column by column (for the Rayleigh quotients below)
        let mut av = DMatrix::<Complex<f64>>::zeros(n, n);
        let mut ax = vec![Complex::new(0.0, 0.0); n];
        let mut rng = 0x0005_DEEC_E66D_u64;
        let mut col = 0;
        let mut done: Vec<(Complex<f64>, usize)> = Vec::new();
        while col < n {
            cancel.check()?;
            let l = ordered[col];
            let lu = HessenbergLu::shifted(&t, l, 1e-15 * scale);
            let mut y: Vec<Complex<f64>> = (0..n)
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
            let cluster_tol = 1e-8 * l.norm().max(1e-300);
            let cluster: Vec<usize> = done
                .iter()
                .filter(|(m, _)| (m - l).norm_sqr() <= cluster_tol * cluster_tol)
                .map(|&(_, c)| c)
                .collect();
            for _ in 0..3 {
                lu.solve(&mut y);
                for &c in &cluster {
                    let p: Complex<f64> = (0..n).map(|i| ys[(i, c)].conj() * y[i]).sum();
                    for (i, yi) in y.iter_mut().enumerate() {
                        *yi -= p * ys[(i, c)];
                    }
                }
                let nrm = y.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
                if !(nrm > 0.0 && nrm.is_finite()) {
                    return Ok(untrusted(ordered));
                }
                y.iter_mut().for_each(|z| *z /= nrm);
            }
            for (i, yi) in y.iter().enumerate() {
                ys[(i, col)] = *yi;
            }
            // back to A's coordinates: x = Q y (unit 2-norm, as y)
            for (i, xi) in x.iter_mut().enumerate() {
                *xi = (0..n).map(|j| y[j] * q[(i, j)]).sum();
            }
            // phase: largest component real and positive (a real mode's vector is then real)
            let imax = (0..n)
                .max_by(|&i, &j| x[i].norm_sqr().total_cmp(&x[j].norm_sqr()))
                .unwrap_or(0);
            let ph = x[imax].conj() / x[imax].norm();
            x.iter_mut().for_each(|z| *z *= ph);
            // an eigenvector has a round-off residual; a vector orthogonalised out of a
            // defective eigenvalue's one-dimensional eigenspace does not
            for (i, axi) in ax.iter_mut().enumerate() {
                *axi = (0..n).map(|j| x[j] * a[(i, j)]).sum();
            }
            // max |A x − λ x|, compared squared (no square roots)
            let res2 = (0..n)
                .map(|i| (ax[i] - l * x[i]).norm_sqr())
                .fold(0.0, f64::max);
            if res2.is_nan() || res2 > (1e-10 * scale).powi(2) {
                return Ok(untrusted(ordered));
            }
            let is_real = l.im == 0.0;
            for i in 0..n {
                (v[(i, col)], av[(i, col)]) = if is_real {
                    (Complex::new(x[i].re, 0.0), Complex::new(ax[i].re, 0.0))
                } else {
                    (x[i], ax[i])
                };
            }
            done.push((l, col));
            if !is_real {
                for i in 0..n {
                    v[(i, col + 1)] = x[i].conj();
                    av[(i, col + 1)] = ax[i].conj();
                }
                for i in 0..n {
                    ys[(i, col + 1)] = ys[(i, col)].conj();
                }
                done.push((l.conj(), col + 1));
                col += 2;
            } else {
                col += 1;
            }
        }
        let norm1 = |m: &DMatrix<Complex<f64>>| {
            (0..m.ncols())
                // |z| as √(re² + im²): no hypot (V's columns have unit norm; W's entries are far
                // from overflow for any κ the test could accept)
                .map(|j| m.column(j).iter().map(|z| z.norm_sqr().sqrt()).sum::<f64>())
                .fold(0.0, f64::max)
        };
        let Some(w) = complex_inverse(&v) else {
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

/// `M⁻¹` by Gauss–Jordan elimination with partial pivoting on `[M | I]` (row-major, real and
/// imaginary parts in separate arrays so the row updates vectorise), or `None` when a pivot is
/// exactly 0 (M singular, as nalgebra's `LU::try_inverse`). About 1.5 n³ complex
/// multiply-adds.
fn complex_inverse(m: &DMatrix<Complex<f64>>) -> Option<DMatrix<Complex<f64>>> {
    let n = m.nrows();
    let w = 2 * n;
    let (mut re, mut im) = (vec![0.0; n * w], vec![0.0; n * w]);
    for i in 0..n {
        for j in 0..n {
            (re[i * w + j], im[i * w + j]) = (m[(i, j)].re, m[(i, j)].im);
        }
        re[i * w + n + i] = 1.0;
    }
    let (mut pr, mut pi) = (vec![0.0; w], vec![0.0; w]);
    for k in 0..n {
        let mag = |i: usize| re[i * w + k] * re[i * w + k] + im[i * w + k] * im[i * w + k];
        let p = (k..n).max_by(|&i, &j| mag(i).total_cmp(&mag(j)))?;
        if mag(p) == 0.0 {
            return None;
        }
        if p != k {
            for v in [&mut re, &mut im] {
                let (top, bottom) = v.split_at_mut(p * w);
                top[k * w..(k + 1) * w].swap_with_slice(&mut bottom[..w]);
            }
        }
        // the pivot row divided by its pivot
        let inv = Complex::new(1.0, 0.0) / Complex::new(re[k * w + k], im[k * w + k]);
        let len = w - k;
        let (pr, pi) = (&mut pr[..len], &mut pi[..len]);
        let (rk, ik) = (&re[k * w + k..(k + 1) * w], &im[k * w + k..(k + 1) * w]);
        for j in 0..len {
            pr[j] = rk[j] * inv.re - ik[j] * inv.im;
            pi[j] = rk[j] * inv.im + ik[j] * inv.re;
        }
        re[k * w + k..(k + 1) * w].copy_from_slice(pr);
        im[k * w + k..(k + 1) * w].copy_from_slice(pi);
        for i in (0..n).filter(|&i| i != k) {
            let (fr, fi) = (re[i * w + k], im[i * w + k]);
            if fr != 0.0 || fi != 0.0 {
                let zr = &mut re[i * w + k..(i + 1) * w];
                let zi = &mut im[i * w + k..(i + 1) * w];
                for j in 0..len {
                    zr[j] -= fr * pr[j] - fi * pi[j];
                    zi[j] -= fr * pi[j] + fi * pr[j];
                }
            }
        }
    }
    Some(DMatrix::from_fn(n, n, |i, j| {
        Complex::new(re[i * w + n + j], im[i * w + n + j])
    }))
}

/// A complex LU of an upper Hessenberg matrix with partial pivoting between adjacent rows, for
/// inverse iteration on the Schur form (entries below the subdiagonal are taken as 0): a zero
/// pivot (an exact eigenvalue) is replaced by `tiny`, so `solve` always returns a (huge)
/// finite vector. O(n²) to factor and to solve.
struct HessenbergLu {
    /// `U` row-major; `swap[k]`: rows k and k+1 were exchanged; `f[k]`: the multiplier of
    /// row k subtracted from row k+1.
    u: Vec<Complex<f64>>,
    swap: Vec<bool>,
    f: Vec<Complex<f64>>,
    n: usize,
}

impl HessenbergLu {
    /// The LU of `H − λI`.
    fn shifted(h: &DMatrix<f64>, l: Complex<f64>, tiny: f64) -> HessenbergLu {
        let n = h.nrows();
        let mut u = vec![Complex::new(0.0, 0.0); n * n];
        for i in 0..n {
            for j in i.saturating_sub(1)..n {
                u[i * n + j] = Complex::new(h[(i, j)], 0.0);
            }
            u[i * n + i] -= l;
        }
        let mut swap = vec![false; n];
        let mut f = vec![Complex::new(0.0, 0.0); n];
        for k in 0..n {
            if k + 1 < n && u[(k + 1) * n + k].norm_sqr() > u[k * n + k].norm_sqr() {
                let (top, bottom) = u.split_at_mut((k + 1) * n);
                top[k * n + k..k * n + n].swap_with_slice(&mut bottom[k..n]);
                swap[k] = true;
            }
            if u[k * n + k].norm_sqr() < tiny * tiny {
                u[k * n + k] = Complex::new(tiny, 0.0);
            }
            if k + 1 < n {
                let fk = u[(k + 1) * n + k] / u[k * n + k];
                f[k] = fk;
                u[(k + 1) * n + k] = Complex::new(0.0, 0.0);
                let (top, bottom) = u.split_at_mut((k + 1) * n);
                for (b, t) in bottom[k + 1..n]
                    .iter_mut()
                    .zip(&top[k * n + k + 1..k * n + n])
                {
                    *b -= fk * t;
                }
            }
        }
        HessenbergLu { u, swap, f, n }
    }

    fn solve(&self, x: &mut [Complex<f64>]) {
        let n = self.n;
        for k in 0..n.saturating_sub(1) {
            if self.swap[k] {
                x.swap(k, k + 1);
            }
            let v = self.f[k] * x[k];
            x[k + 1] -= v;
        }
        for i in (0..n).rev() {
            let row = &self.u[i * n..(i + 1) * n];
            let mut s = x[i];
            for j in i + 1..n {
                s -= row[j] * x[j];
            }
            x[i] = s / row[i];
        }
    }
}
