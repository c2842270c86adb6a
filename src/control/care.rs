//! The continuous algebraic Riccati equation (CARE)
//!
//! `Aᵀ P + P A − (P B + N) R⁻¹ (Bᵀ P + Nᵀ) + Q = 0`
//!
//! for the stabilising solution `P = Pᵀ ≥ 0` (all eigenvalues of `A − B K`, `K = R⁻¹(BᵀP + Nᵀ)`,
//! in the open left half plane). `N` is the cross weight of a cost `∫ xᵀQx + 2xᵀNu + uᵀRu dt`.
//!
//! **Method.** `R⁻¹` is never formed: with the Cholesky factor `R = L Lᵀ`, every `R⁻¹ X` is two
//! triangular solves against `X` (`X = Nᵀ`, `BᵀP + Nᵀ`), and `G = B R⁻¹ Bᵀ = Eᵀ E` with
//! `E = L⁻¹ Bᵀ` (symmetric positive semi-definite by construction). The cross term is removed
//! first: `Ã = A − B R⁻¹ Nᵀ`, `Q̃ = Q − N R⁻¹ Nᵀ`, which turns the equation into the standard
//! `ÃᵀP + PÃ − P G P + Q̃ = 0`.
//! 1. Matrix sign function of the Hamiltonian `H = [[Ã, −G], [−Q̃, −Ãᵀ]]` by the scaled Newton
//!    iteration `Z ← (c Z + Z⁻¹/c)/2`, `c = |det Z|^(−1/2n)` (determinant scaling). The stable
//!    invariant subspace `[I; P]` of `H` is the null space of `W + I`, `W = sign(H)`, so `P` is
//!    the least-squares solution of `[W₁₂; W₂₂ + I] P = −[W₁₁ + I; W₂₁]` (QR).
//! 2. Newton–Kleinman refinement: with `A_k = Ã − G P_k`, solve the Lyapunov equation
//!    `A_kᵀ P_{k+1} + P_{k+1} A_k = −(Q̃ + P_k G P_k)` (Bartels–Stewart on the complex Schur form
//!    of `A_k`), kept while the residual falls.
//!
//! **Judged, not just reported.** The relative residual of the original equation,
//! `ρ = ‖AᵀP + PA − (PB + N)K + Q‖_F / (‖Q‖_F + ‖AᵀP + PA‖_F + ‖(PB + N)K‖_F)` (each term's
//! size, so that ρ is the relative error of the sum and cannot be inflated by a small `Q`), must
//! be at most [`RESIDUAL_TOLERANCE`] = 1e-8; above it the solve fails
//! ([`CareError::ResidualTooLarge`]). A sound solve gives ρ ≈ 1e-16–1e-13.
//!
//! **Failures, each named for what it is** ([`CareError`]): `R` not symmetric positive definite;
//! the Hamiltonian has eigenvalues on (or within [`AXIS_MARGIN`]·(1 + max|λ|) of) the imaginary
//! axis (an undamped mode the actuators cannot move or the weights do not see); `(A, B)` not
//! stabilisable (the stable subspace is not a graph `[I; P]`); the sign iteration did not
//! converge although the spectrum is clear of the axis; a Schur (eigenvalue) iteration did not
//! converge; the residual above the tolerance; the closed loop not stable. A failure is first
//! explained by the Hamiltonian's spectrum: eigenvalues on the axis are named as such whatever
//! step noticed them. A cancelled [`crate::cancel::Token`] (checked once per sign and Newton
//! iteration) is [`CareError::Cancelled`], not a failure.
//!
//! **References.** Roberts (1980), "Linear model reduction and solution of the algebraic Riccati
//! equation by use of the sign function", Int. J. Control 32; Byers (1987), "Solving the algebraic
//! Riccati equation with the matrix sign function", Lin. Alg. Appl. 85; Kleinman (1968), "On an
//! iterative technique for Riccati equation computations", IEEE TAC 13; Bartels & Stewart (1972).

use crate::cancel::{Cancelled, Token};
use nalgebra::{Complex, DMatrix};

/// The largest relative residual ρ (module documentation) a solution may have.
pub const RESIDUAL_TOLERANCE: f64 = 1e-8;

/// A Hamiltonian eigenvalue with `|Re λ| ≤ AXIS_MARGIN·(1 + max|λ|)` is on the imaginary axis.
pub const AXIS_MARGIN: f64 = 1e-8;

/// The solver's iteration limits and tolerance (one set in production; the unit tests shrink
/// them to make each failure happen on a small case).
#[derive(Debug, Clone, Copy)]
struct Settings {
    sign_iterations: usize,
    /// At least 1 (nalgebra reads 0 as "no limit").
    schur_iterations: usize,
    residual_tolerance: f64,
}

const SETTINGS: Settings = Settings {
    sign_iterations: 100,
    schur_iterations: 10_000,
    residual_tolerance: RESIDUAL_TOLERANCE,
};

/// The stabilising solution of a CARE.
#[derive(Debug, Clone)]
pub struct Care {
    /// `P = Pᵀ`.
    pub p: DMatrix<f64>,
    /// The optimal gain `K = R⁻¹(BᵀP + Nᵀ)` (inputs × states), for `u = −K x`.
    pub k: DMatrix<f64>,
    /// The relative residual ρ of the module documentation (≤ [`RESIDUAL_TOLERANCE`]).
    pub residual: f64,
    /// Eigenvalues of `A − B K`.
    pub closed_loop_eigenvalues: Vec<Complex<f64>>,
    pub sign_iterations: usize,
    pub newton_steps: usize,
}

/// Why a CARE has no (usable) solution; messages say what to change.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CareError {
    #[error("matrix dimensions do not agree: {0}")]
    Dimensions(String),
    #[error("a Riccati matrix has a non-finite entry (NaN or infinity)")]
    NotFinite,
    #[error("R is not symmetric positive definite: every actuator needs a weight r > 0")]
    RNotPositive,
    /// The Hamiltonian's eigenvalues within the margin of the imaginary axis, as text.
    #[error(
        "the Hamiltonian has eigenvalues on (or very near) the imaginary axis ({0}): the actuators cannot stabilise some mode (A, B not stabilisable), or the weights leave an undamped mode unobserved; weight an output that sees every mode"
    )]
    ImaginaryAxis(String),
    /// The stable invariant subspace of the Hamiltonian is not a graph `[I; P]`: an unstable
    /// mode the actuators cannot move.
    #[error("(A, B) is not stabilisable: the stable invariant subspace of the Hamiltonian is not a graph [I; P] (an unstable mode the actuators cannot move); add an actuator that moves it")]
    NotStabilisable,
    /// The sign iteration failed although no Hamiltonian eigenvalue is near the axis.
    #[error("the matrix sign iteration of the Hamiltonian did not converge ({0}) although its eigenvalues are clear of the imaginary axis: the weights are too badly scaled; bring Q and R nearer in size")]
    SignNotConverged(String),
    /// An eigenvalue (Schur) iteration did not converge; says on which matrix.
    #[error("the Schur (eigenvalue) iteration did not converge on {0}")]
    SchurNotConverged(&'static str),
    #[error("the Riccati solution is not accurate: relative residual {} above the tolerance {}; the weights are too badly scaled", crate::fmt_sig(*.residual, 3), crate::fmt_sig(*.tolerance, 3))]
    ResidualTooLarge { residual: f64, tolerance: f64 },
    #[error("the Riccati solution is not stabilising: closed-loop eigenvalue {0}")]
    NotStabilising(String),
    /// Whoever started the solve cancelled it: not a failure of the input.
    #[error(transparent)]
    Cancelled(#[from] Cancelled),
}

/// Solves the CARE without a cross term (`N = 0`).
pub fn solve(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    token: &Token,
) -> Result<Care, CareError> {
    let n = DMatrix::zeros(a.nrows(), b.ncols());
    solve_cross(a, b, q, r, &n, token)
}

/// Solves the CARE with cross weight `N` (states × inputs). See the module documentation.
pub fn solve_cross(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    n_cross: &DMatrix<f64>,
    token: &Token,
) -> Result<Care, CareError> {
    solve_with(a, b, q, r, n_cross, token, SETTINGS)
}

fn solve_with(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    n_cross: &DMatrix<f64>,
    token: &Token,
    settings: Settings,
) -> Result<Care, CareError> {
    let (n, m) = (a.nrows(), b.ncols());
    if a.ncols() != n
        || b.nrows() != n
        || q.shape() != (n, n)
        || r.shape() != (m, m)
        || n_cross.shape() != (n, m)
    {
        return Err(CareError::Dimensions(format!(
            "A {:?}, B {:?}, Q {:?}, R {:?}, N {:?}",
            a.shape(),
            b.shape(),
            q.shape(),
            r.shape(),
            n_cross.shape()
        )));
    }
    if ![a, b, q, r, n_cross]
        .iter()
        .all(|mat| mat.iter().all(|v| v.is_finite()))
    {
        return Err(CareError::NotFinite);
    }
    let rs = (r + r.transpose()) * 0.5;
    let chol = rs.cholesky().ok_or(CareError::RNotPositive)?;
    // R⁻¹ X by two triangular solves, never R⁻¹ itself
    let r_solve = |x: &DMatrix<f64>| chol.solve(x);
    let qs = (q + q.transpose()) * 0.5;
    // remove the cross term: R⁻¹Nᵀ once
    let rn = r_solve(&n_cross.transpose());
    let at = a - b * &rn;
    let qt = &qs - n_cross * &rn;
    let qt = (&qt + qt.transpose()) * 0.5;
    // G = B R⁻¹ Bᵀ = Eᵀ E, E = L⁻¹ Bᵀ
    let e = chol
        .l()
        .solve_lower_triangular(&b.transpose())
        .ok_or(CareError::RNotPositive)?;
    let g = e.transpose() * &e;
    if n == 0 {
        return Ok(Care {
            p: DMatrix::zeros(0, 0),
            k: DMatrix::zeros(m, 0),
            residual: 0.0,
            closed_loop_eigenvalues: vec![],
            sign_iterations: 0,
            newton_steps: 0,
        });
    }
    let axis = |e: CareError| match axis_eigenvalues(&at, &g, &qt, settings.schur_iterations) {
        Ok(Some(on_axis)) => on_axis,
        Ok(None) => e,
        Err(schur) => schur,
    };
    let (mut p, sign_iterations) = match sign_solution(&at, &g, &qt, token, settings) {
        Ok(x) => x,
        Err(SignFailure::Cancelled(c)) => return Err(c.into()),
        Err(SignFailure::NotConverged(why)) => return Err(axis(CareError::SignNotConverged(why))),
        Err(SignFailure::NotGraph) => return Err(axis(CareError::NotStabilisable)),
    };
    let res_norm = |p: &DMatrix<f64>| residual_matrix(&at, &g, &qt, p).norm();
    let mut res = res_norm(&p);
    let mut newton_steps = 0;
    // one Newton step always; more only while the relative residual is above 1e-12
    let qn_t = qt.norm().max(f64::MIN_POSITIVE);
    for step in 0..4 {
        token.check()?;
        if step > 0 && res <= 1e-12 * qn_t {
            break;
        }
        let ak = &at - &g * &p;
        let rhs = &qt + &p * &g * &p;
        let Some(next) = lyapunov(&ak, &rhs) else {
            break;
        };
        let r_next = res_norm(&next);
        if r_next.partial_cmp(&res) != Some(std::cmp::Ordering::Less) {
            break;
        }
        let change = (&next - &p).norm() / p.norm().max(f64::MIN_POSITIVE);
        p = next;
        res = r_next;
        newton_steps += 1;
        if change < 1e-15 {
            break;
        }
    }
    let pbn = &p * b + n_cross;
    let k = r_solve(&pbn.transpose());
    let residual = relative_residual(a, q, &p, &pbn, &k);
    // a bad solution is first explained by the spectrum (on the axis), else by what it is
    let explained = |e: CareError| match axis_eigenvalues(&at, &g, &qt, settings.schur_iterations) {
        Ok(Some(on_axis)) => on_axis,
        _ => e,
    };
    // a NaN residual fails too
    if residual.is_nan() || residual > settings.residual_tolerance {
        return Err(explained(CareError::ResidualTooLarge {
            residual,
            tolerance: settings.residual_tolerance,
        }));
    }
    let acl = a - b * &k;
    let eigs = crate::lti::eigenvalues(&acl)
        .map_err(|_| CareError::SchurNotConverged("the closed-loop matrix A − B K"))?;
    let scale = 1.0 + eigs.iter().map(|l| l.norm()).fold(0.0, f64::max);
    if let Some(bad) = eigs.iter().find(|l| l.re >= -1e-12 * scale) {
        return Err(explained(CareError::NotStabilising(format!(
            "{} {} {}j has Re λ ≥ −1e-12·(1 + max|λ|) = {}",
            crate::fmt_sig(bad.re, 6),
            if bad.im < 0.0 { "−" } else { "+" },
            crate::fmt_sig(bad.im.abs(), 6),
            crate::fmt_sig(-1e-12 * scale, 3)
        ))));
    }
    Ok(Care {
        p,
        k,
        residual,
        closed_loop_eigenvalues: eigs,
        sign_iterations,
        newton_steps,
    })
}

/// ρ of the module documentation for `P`, `PB + N` and `K = R⁻¹(BᵀP + Nᵀ)`: the residual of
/// the original equation relative to the size of its terms (0 when every term is 0).
fn relative_residual(
    a: &DMatrix<f64>,
    q: &DMatrix<f64>,
    p: &DMatrix<f64>,
    pbn: &DMatrix<f64>,
    k: &DMatrix<f64>,
) -> f64 {
    let lin = a.transpose() * p + p * a;
    let quad = pbn * k;
    let qs = (q + q.transpose()) * 0.5;
    let res = (&lin - &quad + &qs).norm();
    let size = qs.norm() + lin.norm() + quad.norm();
    if res == 0.0 {
        0.0
    } else {
        res / size
    }
}

/// `AᵀP + PA − P G P + Q`.
pub fn residual_matrix(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> DMatrix<f64> {
    a.transpose() * p + p * a - p * g * p + q
}

/// The Hamiltonian `[[A, −G], [−Q, −Aᵀ]]`.
fn hamiltonian(a: &DMatrix<f64>, g: &DMatrix<f64>, q: &DMatrix<f64>) -> DMatrix<f64> {
    let n = a.nrows();
    let mut h = DMatrix::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(a);
    h.view_mut((0, n), (n, n)).copy_from(&(-g));
    h.view_mut((n, 0), (n, n)).copy_from(&(-q));
    h.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    h
}

/// Why the sign iteration gave no `P`.
enum SignFailure {
    Cancelled(Cancelled),
    /// Did not converge, met a singular matrix or overflowed: what happened.
    NotConverged(String),
    /// Converged, but the stable subspace is not a graph `[I; P]`.
    NotGraph,
}

impl From<Cancelled> for SignFailure {
    fn from(c: Cancelled) -> SignFailure {
        SignFailure::Cancelled(c)
    }
}

/// [`CareError::ImaginaryAxis`] listing the Hamiltonian's eigenvalues with
/// `|Re λ| ≤ AXIS_MARGIN·(1 + max|λ|)` (one of each conjugate pair), `None` when there are
/// none; `Err(SchurNotConverged)` when its Schur iteration does not converge in `iterations`.
fn axis_eigenvalues(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
    iterations: usize,
) -> Result<Option<CareError>, CareError> {
    let h = hamiltonian(a, g, q);
    if !h.iter().all(|v| v.is_finite()) {
        return Err(CareError::NotFinite);
    }
    // deflation at ε relative, else at 1e-14·(1 + max|H|) (as `lti::eigenvalues`)
    let schur = nalgebra::Schur::try_new(h.clone(), f64::EPSILON, iterations)
        .or_else(|| nalgebra::Schur::try_new(h.clone(), 1e-14 * (1.0 + h.amax()), iterations))
        .ok_or(CareError::SchurNotConverged("the Hamiltonian"))?;
    let eigs = schur.complex_eigenvalues();
    let scale = 1.0 + eigs.iter().map(|l| l.norm()).fold(0.0, f64::max);
    let margin = AXIS_MARGIN * scale;
    let list: Vec<String> = eigs
        .iter()
        .filter(|l| l.re.abs() <= margin && l.im >= 0.0)
        .map(|l| {
            if l.im == 0.0 {
                crate::fmt_sig(l.re, 4)
            } else {
                format!("{} ± {}j", crate::fmt_sig(l.re, 4), crate::fmt_sig(l.im, 4))
            }
        })
        .collect();
    if list.is_empty() {
        return Ok(None);
    }
    Ok(Some(CareError::ImaginaryAxis(format!(
        "{}; |Re λ| ≤ {}·(1 + max|λ|) = {}",
        list.join(", "),
        crate::fmt_sig(AXIS_MARGIN, 2),
        crate::fmt_sig(margin, 3)
    ))))
}

/// Step 1: `P` from the sign of the Hamiltonian. Returns `P` and the iteration count.
fn sign_solution(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
    token: &Token,
    settings: Settings,
) -> Result<(DMatrix<f64>, usize), SignFailure> {
    let n = a.nrows();
    let mut z = hamiltonian(a, g, q);
    let mut iterations = 0;
    let mut converged = false;
    let mut scaling = true;
    for it in 0..settings.sign_iterations {
        token.check()?;
        iterations = it + 1;
        let lu = z.clone().lu();
        let u = lu.u();
        let logdet: f64 = (0..2 * n).map(|i| u[(i, i)].abs().ln()).sum();
        if !logdet.is_finite() {
            return Err(SignFailure::NotConverged(
                "the sign iteration met a singular matrix".into(),
            ));
        }
        let zinv = lu.try_inverse().ok_or_else(|| {
            SignFailure::NotConverged("the sign iteration met a singular matrix".into())
        })?;
        let c = if scaling {
            (-logdet / (2 * n) as f64).exp()
        } else {
            1.0
        };
        let next = (&z * c + zinv * (1.0 / c)) * 0.5;
        if !next.iter().all(|v| v.is_finite()) {
            return Err(SignFailure::NotConverged(
                "the sign iteration overflowed".into(),
            ));
        }
        let diff = (&next - &z).norm() / next.norm();
        z = next;
        if diff < 1e-3 {
            // close to convergence scaling only slows the quadratic phase down
            scaling = false;
        }
        // quadratic convergence: the next step would be at rounding level, and the
        // Newton–Kleinman refinement below removes what is left
        if diff < 1e-10 {
            converged = true;
            break;
        }
    }
    // W² = I for a true sign function; eigenvalues near the axis leave it far from involutory
    let inv_err =
        (&z * &z - DMatrix::<f64>::identity(2 * n, 2 * n)).norm() / (2.0 * n as f64).sqrt();
    if !converged && inv_err > 1e-6 {
        return Err(SignFailure::NotConverged(format!(
            "the sign iteration did not converge in {iterations} steps (‖W² − I‖ = {inv_err:.2e})"
        )));
    }
    let mut lhs = DMatrix::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n))
        .copy_from(&z.view((0, n), (n, n)));
    let mut w22 = z.view((n, n), (n, n)).into_owned();
    for i in 0..n {
        w22[(i, i)] += 1.0;
    }
    lhs.view_mut((n, 0), (n, n)).copy_from(&w22);
    let mut rhs = DMatrix::zeros(2 * n, n);
    let mut w11 = z.view((0, 0), (n, n)).into_owned();
    for i in 0..n {
        w11[(i, i)] += 1.0;
    }
    rhs.view_mut((0, 0), (n, n)).copy_from(&(-w11));
    rhs.view_mut((n, 0), (n, n))
        .copy_from(&(-z.view((n, 0), (n, n)).into_owned()));
    let qr = lhs.qr();
    let rr = qr.r();
    let dmax = (0..n).map(|i| rr[(i, i)].abs()).fold(0.0, f64::max);
    let dmin = (0..n)
        .map(|i| rr[(i, i)].abs())
        .fold(f64::INFINITY, f64::min);
    if dmin.is_nan() || dmin <= 1e-12 * dmax {
        return Err(SignFailure::NotGraph);
    }
    let qty = qr.q().transpose() * rhs;
    let p = rr
        .solve_upper_triangular(&qty)
        .ok_or(SignFailure::NotGraph)?;
    Ok(((&p + p.transpose()) * 0.5, iterations))
}

/// Solves the Lyapunov equation `Aᵀ X + X A + C = 0` (C symmetric) by Bartels–Stewart on the
/// complex Schur form `A = U T Uᴴ`: `Tᴴ Y + Y T = −Uᴴ C U`, solved column by column by forward
/// substitution, `X = U Y Uᴴ`. `None` when `λᵢ* + λⱼ = 0` for two eigenvalues of A (no unique
/// solution) or the Schur iteration fails.
pub fn lyapunov(a: &DMatrix<f64>, c: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    if !a.iter().chain(c.iter()).all(|v| v.is_finite()) {
        return None;
    }
    let ac: DMatrix<Complex<f64>> = a.map(|v| Complex::new(v, 0.0));
    let schur = nalgebra::Schur::try_new(ac, 1e-15, 10_000)?;
    let (u, t) = schur.unpack();
    let cc: DMatrix<Complex<f64>> = c.map(|v| Complex::new(v, 0.0));
    let chat = u.adjoint() * cc * &u;
    let mut y = DMatrix::<Complex<f64>>::zeros(n, n);
    let scale = 1.0 + t.iter().map(|v| v.norm()).fold(0.0, f64::max);
    for j in 0..n {
        // rhs = −ĉ_j − Σ_{k<j} y_k t_kj
        let mut rhs: Vec<Complex<f64>> = (0..n).map(|i| -chat[(i, j)]).collect();
        for k in 0..j {
            let tkj = t[(k, j)];
            if tkj.norm() != 0.0 {
                for (i, r) in rhs.iter_mut().enumerate() {
                    *r -= y[(i, k)] * tkj;
                }
            }
        }
        // (Tᴴ + t_jj I) y_j = rhs, lower triangular: (Tᴴ)_il = conj(T_li)
        for i in 0..n {
            let mut s = rhs[i];
            for l in 0..i {
                s -= t[(l, i)].conj() * y[(l, j)];
            }
            let d = t[(i, i)].conj() + t[(j, j)];
            if d.norm() < 1e-14 * scale {
                return None;
            }
            y[(i, j)] = s / d;
        }
    }
    let x = &u * y * u.adjoint();
    let xr = x.map(|v| v.re);
    Some((&xr + xr.transpose()) * 0.5)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The double integrator `A = [[0,1],[0,0]]`, `B = [0;1]`, `Q = I`, `R = 1` (solvable:
    /// `P = [[√3, 1], [1, √3]]`); each failure below is this case with one limit shrunk.
    fn double_integrator() -> [DMatrix<f64>; 5] {
        [
            DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]),
            DMatrix::from_row_slice(2, 1, &[0.0, 1.0]),
            DMatrix::identity(2, 2),
            DMatrix::identity(1, 1),
            DMatrix::zeros(2, 1),
        ]
    }

    fn with(settings: Settings) -> Result<Care, CareError> {
        let [a, b, q, r, n] = double_integrator();
        solve_with(&a, &b, &q, &r, &n, &Token::never(), settings)
    }

    #[test]
    fn production_settings_solve_it() {
        let s = with(SETTINGS).expect("solvable");
        assert!((s.p[(0, 0)] - 3f64.sqrt()).abs() < 1e-14, "{}", s.p);
    }

    /// One sign step from `H` is far from `sign(H)` (`‖W² − I‖` ≈ 1), and `H`'s eigenvalues
    /// (`±(√2/2)(1 ± j)`, |Re λ| = 0.707) are clear of the axis: the sign iteration failed.
    #[test]
    fn sign_iteration_that_stops_early_is_named() {
        let e = with(Settings {
            sign_iterations: 1,
            ..SETTINGS
        })
        .expect_err("one step is not enough");
        assert!(matches!(e, CareError::SignNotConverged(_)), "{e}");
        assert!(e.to_string().contains("did not converge in 1 steps"), "{e}");
    }

    /// The same failed sign iteration, and the Hamiltonian's own Schur iteration allowed one
    /// step (not enough for its two complex pairs): the failure is the Schur iteration's, never
    /// "imaginary axis". (0 would mean "no limit" to nalgebra.)
    #[test]
    fn schur_non_convergence_is_named() {
        let e = with(Settings {
            sign_iterations: 1,
            schur_iterations: 1,
            ..SETTINGS
        })
        .expect_err("no Schur step");
        assert_eq!(e, CareError::SchurNotConverged("the Hamiltonian"));
        assert!(!e.to_string().contains("imaginary axis"), "{e}");
    }

    /// A residual tolerance of 0 cannot be met by a floating-point P (√3 is not a double):
    /// the residual is judged, and the message gives both numbers.
    #[test]
    fn residual_above_the_tolerance_fails() {
        let e = with(Settings {
            residual_tolerance: 0.0,
            ..SETTINGS
        })
        .expect_err("ρ > 0");
        match &e {
            CareError::ResidualTooLarge {
                residual,
                tolerance,
            } => {
                assert!(*residual > 0.0 && *residual < 1e-14, "{residual}");
                assert_eq!(*tolerance, 0.0);
            }
            other => panic!("{other}"),
        }
        assert!(e.to_string().contains("relative residual"), "{e}");
    }
}
