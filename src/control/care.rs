//! The continuous algebraic Riccati equation (CARE)
//!
//! `Aᵀ P + P A − (P B + N) R⁻¹ (Bᵀ P + Nᵀ) + Q = 0`
//!
//! for the stabilising solution `P = Pᵀ ≥ 0` (all eigenvalues of `A − B K`, `K = R⁻¹(BᵀP + Nᵀ)`,
//! in the open left half plane). `N` is the cross weight of a cost `∫ xᵀQx + 2xᵀNu + uᵀRu dt`.
//!
//! **Method.** The cross term is removed first: `Ã = A − B R⁻¹ Nᵀ`, `Q̃ = Q − N R⁻¹ Nᵀ`, which
//! turns the equation into the standard `ÃᵀP + PÃ − P G P + Q̃ = 0`, `G = B R⁻¹ Bᵀ`.
//! 1. Matrix sign function of the Hamiltonian `H = [[Ã, −G], [−Q̃, −Ãᵀ]]` by the scaled Newton
//!    iteration `Z ← (c Z + Z⁻¹/c)/2`, `c = |det Z|^(−1/2n)` (determinant scaling). The stable
//!    invariant subspace `[I; P]` of `H` is the null space of `W + I`, `W = sign(H)`, so `P` is
//!    the least-squares solution of `[W₁₂; W₂₂ + I] P = −[W₁₁ + I; W₂₁]` (QR).
//! 2. Newton–Kleinman refinement: with `A_k = Ã − G P_k`, solve the Lyapunov equation
//!    `A_kᵀ P_{k+1} + P_{k+1} A_k = −(Q̃ + P_k G P_k)` (Bartels–Stewart on the complex Schur form
//!    of `A_k`), kept while the residual falls.
//!
//! **Requirements.** `R` symmetric positive definite; `(A, B)` stabilisable and `(Q̃, A)` without
//! unobservable modes on the imaginary axis (otherwise `H` has eigenvalues on the axis and the
//! sign iteration fails: reported as [`CareError::ImaginaryAxis`]). The result is checked: the
//! closed loop must be stable, and the relative residual is always reported.
//!
//! **References.** Roberts (1980), "Linear model reduction and solution of the algebraic Riccati
//! equation by use of the sign function", Int. J. Control 32; Byers (1987), "Solving the algebraic
//! Riccati equation with the matrix sign function", Lin. Alg. Appl. 85; Kleinman (1968), "On an
//! iterative technique for Riccati equation computations", IEEE TAC 13; Bartels & Stewart (1972).

use nalgebra::{Complex, DMatrix};

/// The stabilising solution of a CARE.
#[derive(Debug, Clone)]
pub struct Care {
    /// `P = Pᵀ`.
    pub p: DMatrix<f64>,
    /// The optimal gain `K = R⁻¹(BᵀP + Nᵀ)` (inputs × states), for `u = −K x`.
    pub k: DMatrix<f64>,
    /// `‖AᵀP + PA − (PB + N)R⁻¹(BᵀP + Nᵀ) + Q‖_F / ‖Q‖_F` (divided by `‖P‖_F` when `Q = 0`).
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
    #[error(
        "the Hamiltonian has eigenvalues on (or very near) the imaginary axis ({0}): the actuators cannot stabilise some mode (A, B not stabilisable), or the weights leave an undamped mode unobserved; weight an output that sees every mode"
    )]
    ImaginaryAxis(String),
    #[error("the Riccati solution is not stabilising: closed-loop eigenvalue {0} has Re >= 0")]
    NotStabilising(String),
}

/// Solves the CARE without a cross term (`N = 0`).
pub fn solve(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<Care, CareError> {
    let n = DMatrix::zeros(a.nrows(), b.ncols());
    solve_cross(a, b, q, r, &n)
}

/// Solves the CARE with cross weight `N` (states × inputs). See the module documentation.
pub fn solve_cross(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    n_cross: &DMatrix<f64>,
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
    let rinv = rs
        .clone()
        .cholesky()
        .ok_or(CareError::RNotPositive)?
        .inverse();
    let qs = (q + q.transpose()) * 0.5;
    // remove the cross term
    let at = a - b * &rinv * n_cross.transpose();
    let qt = &qs - n_cross * &rinv * n_cross.transpose();
    let qt = (&qt + qt.transpose()) * 0.5;
    let g = b * &rinv * b.transpose();
    let g = (&g + g.transpose()) * 0.5;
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
    let (mut p, sign_iterations) = sign_solution(&at, &g, &qt)?;
    let res_norm = |p: &DMatrix<f64>| residual_matrix(&at, &g, &qt, p).norm();
    let mut res = res_norm(&p);
    let mut newton_steps = 0;
    // one Newton step always; more only while the relative residual is above 1e-12
    let qn_t = qt.norm().max(f64::MIN_POSITIVE);
    for step in 0..4 {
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
    let k = &rinv * (b.transpose() * &p + n_cross.transpose());
    let acl = a - b * &k;
    let eigs =
        crate::lti::eigenvalues(&acl).map_err(|e| CareError::ImaginaryAxis(e.to_string()))?;
    let scale = 1.0 + eigs.iter().map(|l| l.norm()).fold(0.0, f64::max);
    if let Some(bad) = eigs.iter().find(|l| l.re >= -1e-12 * scale) {
        return Err(CareError::NotStabilising(format!(
            "{:.6} {:+.6}j",
            bad.re, bad.im
        )));
    }
    let qn = qs.norm();
    let denom = if qn > 0.0 { qn } else { p.norm().max(1.0) };
    Ok(Care {
        p,
        k,
        residual: res / denom,
        closed_loop_eigenvalues: eigs,
        sign_iterations,
        newton_steps,
    })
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

/// Step 1: `P` from the sign of the Hamiltonian. Returns `P` and the iteration count.
fn sign_solution(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
) -> Result<(DMatrix<f64>, usize), CareError> {
    let n = a.nrows();
    let mut z = DMatrix::zeros(2 * n, 2 * n);
    z.view_mut((0, 0), (n, n)).copy_from(a);
    z.view_mut((0, n), (n, n)).copy_from(&(-g));
    z.view_mut((n, 0), (n, n)).copy_from(&(-q));
    z.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    let mut iterations = 0;
    let mut converged = false;
    let mut scaling = true;
    for it in 0..100 {
        iterations = it + 1;
        let lu = z.clone().lu();
        let u = lu.u();
        let logdet: f64 = (0..2 * n).map(|i| u[(i, i)].abs().ln()).sum();
        if !logdet.is_finite() {
            return Err(CareError::ImaginaryAxis(
                "the sign iteration met a singular matrix".into(),
            ));
        }
        let zinv = lu.try_inverse().ok_or_else(|| {
            CareError::ImaginaryAxis("the sign iteration met a singular matrix".into())
        })?;
        let c = if scaling {
            (-logdet / (2 * n) as f64).exp()
        } else {
            1.0
        };
        let next = (&z * c + zinv * (1.0 / c)) * 0.5;
        if !next.iter().all(|v| v.is_finite()) {
            return Err(CareError::ImaginaryAxis(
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
        return Err(CareError::ImaginaryAxis(format!(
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
        return Err(CareError::ImaginaryAxis(
            "the stable invariant subspace of the Hamiltonian is not a graph [I; P]".into(),
        ));
    }
    let qty = qr.q().transpose() * rhs;
    let p = rr
        .solve_upper_triangular(&qty)
        .ok_or_else(|| CareError::ImaginaryAxis("singular triangular factor".into()))?;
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
