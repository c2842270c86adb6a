//! The exact (first-order-hold) response of selected outputs in modal coordinates.

use super::{
    exact::check_finite, exact::side, exact::Jumps, samples, Dynamics, Exact, SolveError, Solver,
    DIVERGENCE_BOUND,
};
use crate::lti::ModalForm;
use nalgebra::{Complex, DMatrix, DVector};

/// Outputs `y = C x + D w` at the sample times, without the states.
#[derive(Debug, Clone)]
pub struct Outputs {
    pub t: Vec<f64>,
    /// One row per output row of C, one entry per sample.
    pub y: Vec<Vec<f64>>,
    /// As [`Trajectory::diverged_at`].
    pub diverged_at: Option<f64>,
    /// True when the modal recursion computed them, false for the matrix-exponential fallback.
    pub modal: bool,
}

/// The exact (first-order-hold, split at jumps) response of the outputs `y = C x + D w` of a
/// linear system: the same samples as [`Exact`] followed by `C X + D W`, computed in modal
/// form when `modal` (the [`ModalForm`] of the system's A) is given and trusted.
///
/// Method: in modal coordinates `z = W x` every mode is a scalar ODE `z' = λ z + (W B w)`, so
/// over an interval h with `w` linear from `w₀⁺` to `w₁⁻`
/// `z(t + h) = e^{λh} z + h(E₁(λh) − E₂(λh))·u₀ + h E₂(λh)·u₁`, `u = W B w`,
/// `E₁(μ) = (e^μ − 1)/μ`, `E₂(μ) = (e^μ − 1 − μ)/μ²` (power series for |μ| < 0.5), the
/// scalar form of the block exponential in [`foh`]. A conjugate pair is carried by its upper
/// member (a complex multiply is the pair's 2x2 rotation-and-decay block) and contributes
/// `2 Re[(C v) z]`; a real mode `Re[(C v) z]`. Only the non-zero inputs enter `W B w`, and only
/// the rows of C are formed, O(n·(p + m)) a step instead of O(n²).
///
/// Requirements: `sys.linear()` is `Some((A, B))` and `modal` is A's modal form. The modal
/// path also needs a bound on the states: `max |x_i| ≤ Σ_k max_i|V_ik|·|z_k|`; should it reach
/// [`DIVERGENCE_BOUND`] (or the basis be untrusted), the whole run falls back to the
/// matrix-exponential recursion, so divergence is reported exactly as by [`Exact`].
pub fn exact_outputs(
    sys: &dyn Dynamics,
    modal: Option<&ModalForm>,
    c: &DMatrix<f64>,
    d: &DMatrix<f64>,
    x0: &DVector<f64>,
    dt: f64,
    t_end: f64,
) -> Result<Outputs, SolveError> {
    let (a, b) = sys.linear().ok_or(SolveError::NotLinear)?;
    check_finite(a, b, dt)?;
    let count = samples(dt, t_end)?;
    if let Some(m) = modal.filter(|m| m.trusted() && m.v.nrows() == a.nrows()) {
        if let Some(out) = modal_outputs(m, sys, b, c, d, x0, dt, t_end, count)? {
            return Ok(out);
        }
    }
    let traj = Exact.solve(sys, x0, dt, t_end)?;
    let y = c * &traj.x + d * &traj.w;
    Ok(Outputs {
        y: (0..y.nrows())
            .map(|i| y.row(i).iter().copied().collect())
            .collect(),
        t: traj.t,
        diverged_at: traj.diverged_at,
        modal: false,
    })
}

/// `(e^μ, E₁(μ), E₂(μ))` of [`exact_outputs`].
fn hold_coefficients(mu: Complex<f64>) -> (Complex<f64>, Complex<f64>, Complex<f64>) {
    let e = mu.exp();
    if mu.norm() < 0.5 {
        // E₁ = Σ μᵏ/(k+1)!, E₂ = Σ μᵏ/(k+2)!; 18 terms reach round-off for |μ| < 0.5
        let (mut e1, mut e2) = (Complex::new(0.0, 0.0), Complex::new(0.0, 0.0));
        let mut term = Complex::new(1.0, 0.0); // μᵏ/(k+1)!
        for k in 0..18 {
            e1 += term;
            let next = term * mu / (k as f64 + 2.0); // μ^(k+1)/(k+2)!
            e2 += term / (k as f64 + 2.0);
            term = next;
        }
        (e, e1, e2)
    } else {
        let one = Complex::new(1.0, 0.0);
        (e, (e - one) / mu, (e - one - mu) / (mu * mu))
    }
}

/// One mode's hold over `h`: `(e^{λh}, coefficient of u₀, coefficient of u₁)`.
fn mode_hold(l: Complex<f64>, h: f64) -> (Complex<f64>, Complex<f64>, Complex<f64>) {
    let (e, e1, e2) = hold_coefficients(l * h);
    (e, (e1 - e2) * h, e2 * h)
}

#[allow(clippy::too_many_arguments)]
fn modal_outputs(
    m: &ModalForm,
    sys: &dyn Dynamics,
    b: &DMatrix<f64>,
    c: &DMatrix<f64>,
    d: &DMatrix<f64>,
    x0: &DVector<f64>,
    dt: f64,
    t_end: f64,
    count: usize,
) -> Result<Option<Outputs>, SolveError> {
    let n = m.v.nrows();
    let (nin, p) = (b.ncols(), c.nrows());
    // one mode per real eigenvalue and per pair (its Im λ > 0 member)
    let modes: Vec<usize> = (0..n).filter(|&k| m.eigenvalues[k].im >= 0.0).collect();
    let nm = modes.len();
    let lam: Vec<Complex<f64>> = modes.iter().map(|&k| m.eigenvalues[k]).collect();
    let fac: Vec<f64> = lam
        .iter()
        .map(|l| if l.im > 0.0 { 2.0 } else { 1.0 })
        .collect();
    // W B (modes × inputs), f·C V (outputs × modes), f·max_i |V_ik|
    let mut wb = vec![Complex::new(0.0, 0.0); nm * nin];
    let mut cv = vec![Complex::new(0.0, 0.0); p * nm];
    let mut vmax = vec![0.0; nm];
    let mut z = vec![Complex::new(0.0, 0.0); nm];
    for (q, &k) in modes.iter().enumerate() {
        for j in 0..nin {
            wb[q * nin + j] = (0..n).map(|i| m.w[(k, i)] * b[(i, j)]).sum();
        }
        for o in 0..p {
            cv[o * nm + q] = (0..n)
                .map(|i| m.v[(i, k)] * c[(o, i)])
                .sum::<Complex<f64>>()
                * fac[q];
        }
        vmax[q] = fac[q] * (0..n).map(|i| m.v[(i, k)].norm()).fold(0.0, f64::max);
        z[q] = (0..n).map(|i| m.w[(k, i)] * x0[i]).sum();
    }
    let hold: Vec<_> = lam.iter().map(|&l| mode_hold(l, dt)).collect();
    let mut jumps = Jumps::of(sys, dt, t_end);
    let project = |w: &DVector<f64>, u: &mut [Complex<f64>]| {
        u.iter_mut().for_each(|x| *x = Complex::new(0.0, 0.0));
        for j in 0..nin {
            let wj = w[j];
            if wj != 0.0 {
                for q in 0..nm {
                    u[q] += wb[q * nin + j] * wj;
                }
            }
        }
    };
    let bound = |z: &[Complex<f64>]| -> f64 {
        z.iter()
            .zip(&vmax)
            .map(|(z, v)| v * (z.re.abs() + z.im.abs()))
            .sum()
    };
    // NaN counts as diverging
    let diverging = |z: &[Complex<f64>]| {
        bound(z).partial_cmp(&DIVERGENCE_BOUND) != Some(std::cmp::Ordering::Less)
    };
    let mut y: Vec<Vec<f64>> = (0..p).map(|_| Vec::with_capacity(count)).collect();
    let mut t_out = Vec::with_capacity(count);
    let mut w = DVector::zeros(nin);
    let mut w_side = DVector::zeros(nin);
    let (mut u0, mut u1) = (
        vec![Complex::new(0.0, 0.0); nm],
        vec![Complex::new(0.0, 0.0); nm],
    );
    let record = |z: &[Complex<f64>], w: &DVector<f64>, y: &mut Vec<Vec<f64>>| {
        for (o, yo) in y.iter_mut().enumerate() {
            let mut v = 0.0;
            for q in 0..nm {
                let (a, b) = (cv[o * nm + q], z[q]);
                v += a.re * b.re - a.im * b.im;
            }
            for j in 0..nin {
                let wj = w[j];
                if wj != 0.0 {
                    v += d[(o, j)] * wj;
                }
            }
            yo.push(v);
        }
    };
    if diverging(&z) {
        return Ok(None);
    }
    sys.inputs(0.0, &mut w);
    record(&z, &w, &mut y);
    t_out.push(0.0);
    // u0: the projected input at the start of the next interval (right limit)
    if jumps.contains(0.0) {
        sys.inputs(side(0.0), &mut w_side);
        project(&w_side, &mut u0);
    } else {
        project(&w, &mut u0);
    }
    for k in 0..count - 1 {
        let (t0, t1) = (k as f64 * dt, (k + 1) as f64 * dt);
        let mut t = t0;
        while let Some(tj) = jumps.next_inside(t0, t1) {
            // a jump strictly inside (t0, t1): integrate to it, restart from its right limit
            sys.inputs(tj - side(tj), &mut w_side);
            project(&w_side, &mut u1);
            for q in 0..nm {
                let (e, g0, g1) = mode_hold(lam[q], tj - t);
                z[q] = e * z[q] + g0 * u0[q] + g1 * u1[q];
            }
            sys.inputs(tj + side(tj), &mut w_side);
            project(&w_side, &mut u0);
            t = tj;
        }
        sys.inputs(t1, &mut w);
        let jump_at_end = jumps.contains(t1);
        if jump_at_end {
            sys.inputs(t1 - side(t1), &mut w_side);
            project(&w_side, &mut u1);
        } else {
            project(&w, &mut u1);
        }
        if t == t0 {
            for q in 0..nm {
                let (e, g0, g1) = hold[q];
                z[q] = e * z[q] + g0 * u0[q] + g1 * u1[q];
            }
        } else {
            for q in 0..nm {
                let (e, g0, g1) = mode_hold(lam[q], t1 - t);
                z[q] = e * z[q] + g0 * u0[q] + g1 * u1[q];
            }
        }
        if diverging(&z) {
            return Ok(None);
        }
        record(&z, &w, &mut y);
        t_out.push(t1);
        if jump_at_end {
            sys.inputs(t1 + side(t1), &mut w_side);
            project(&w_side, &mut u0);
        } else {
            std::mem::swap(&mut u0, &mut u1);
        }
    }
    Ok(Some(Outputs {
        t: t_out,
        y,
        diverged_at: None,
        modal: true,
    }))
}
