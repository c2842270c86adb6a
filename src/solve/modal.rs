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
    // no output rows: nothing for the modal sums to read (they index the first row)
    let rows = c.nrows() > 0;
    if let Some(m) = modal.filter(|m| rows && m.trusted() && m.v.nrows() == a.nrows()) {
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

/// The modes of [`modal_outputs`] in structure-of-arrays form (one entry per real eigenvalue
/// and per conjugate pair's upper member), so the per-sample loops vectorise.
struct ModeArrays {
    /// `e^{λ dt}` (real, imaginary parts).
    er: Vec<f64>,
    ei: Vec<f64>,
    /// Hold coefficients over `dt` of `u₀` and `u₁`, and their sum (an input constant over
    /// the interval).
    g0: Vec<Complex<f64>>,
    g1: Vec<Complex<f64>>,
    gs: Vec<Complex<f64>>,
    /// `f·max_i |V_ik|` (f = 2 for a pair, 1 for a real mode): `max|x_i| ≤ Σ_k vmax_k |z_k|`.
    vmax: Vec<f64>,
    /// `f·(C V)` per output row: real and imaginary parts, row-major `[o·nm + q]`.
    cvr: Vec<f64>,
    cvi: Vec<f64>,
    /// `W B` per input column, column-major `[j·nm + q]`.
    wbr: Vec<f64>,
    wbi: Vec<f64>,
}

impl ModeArrays {
    /// `u = W B w` into `(ur, ui)`: only the non-zero inputs enter.
    fn project(&self, w: &DVector<f64>, ur: &mut [f64], ui: &mut [f64]) {
        let nm = ur.len();
        ur.fill(0.0);
        ui.fill(0.0);
        for (j, &wj) in w.iter().enumerate() {
            if wj != 0.0 {
                let (br, bi) = (&self.wbr[j * nm..][..nm], &self.wbi[j * nm..][..nm]);
                for q in 0..nm {
                    ur[q] += br[q] * wj;
                    ui[q] += bi[q] * wj;
                }
            }
        }
    }

    /// `max|x_i|` bound of the state `z`; NaN turns into "diverging" at the caller.
    fn bound(&self, zr: &[f64], zi: &[f64]) -> f64 {
        let mut s = 0.0;
        for q in 0..zr.len() {
            s += self.vmax[q] * (zr[q].abs() + zi[q].abs());
        }
        s
    }
}

/// One mode of a constant-input stretch, laid out in two lanes (real, imaginary) so that
/// `z ← e z + k` is two vector multiplies: `z' = e₁∘z + e₂∘swap(z) + k` with
/// `e₁ = (Re e, Re e)`, `e₂ = (−Im e, Im e)`; `c = (Re c, −Im c)` reads `Re(c z) = c∘z`.
#[derive(Debug, Clone, Copy)]
struct Lane {
    e1: [f64; 2],
    e2: [f64; 2],
    k: [f64; 2],
    c: [f64; 2],
}

/// The modes of a held stretch split into the real ones (first `n_real`) and the pairs.
type HeldModes<'a> = (
    (&'a mut [[f64; 2]], &'a [Lane]),
    (&'a mut [[f64; 2]], &'a [Lane]),
);

fn split_held<'a>(z: &'a mut [[f64; 2]], lanes: &'a [Lane], n_real: usize) -> HeldModes<'a> {
    let n = z.len().min(lanes.len());
    let (z, lanes) = (&mut z[..n], &lanes[..n]);
    let (zr, zc) = z.split_at_mut(n_real.min(n));
    let (lr, lc) = lanes.split_at(zr.len());
    ((zr, lr), (zc, lc))
}

/// One interval of constant input for every mode, `z ← e z + k`, returning the first output
/// row's `Re Σ (f C V)_q z_q` of the new state: the real modes in one lane (their imaginary
/// parts are 0), the pairs in two.
#[inline(always)]
fn held_step(((zr, lr), (zc, lc)): &mut HeldModes) -> f64 {
    let mut y = 0.0;
    for (z, l) in zr.iter_mut().zip(lr.iter()) {
        z[0] = l.e1[0] * z[0] + l.k[0];
        y += l.c[0] * z[0];
    }
    let mut acc = [0.0f64; 2];
    for (z, l) in zc.iter_mut().zip(lc.iter()) {
        let (a, b) = (z[0], z[1]);
        let n = [
            l.e1[0] * a + l.e2[0] * b + l.k[0],
            l.e1[1] * b + l.e2[1] * a + l.k[1],
        ];
        *z = n;
        acc[0] += l.c[0] * n[0];
        acc[1] += l.c[1] * n[1];
    }
    y + acc[0] + acc[1]
}

/// [`held_step`] once. A function of its own so that the compiler knows its slices do not
/// overlap (no run-time alias checks in the per-sample loop).
#[inline(never)]
fn advance_constant(z: &mut [[f64; 2]], lanes: &[Lane], n_real: usize) -> f64 {
    held_step(&mut split_held(z, lanes, n_real))
}

/// [`held_step`] over `steps` intervals, pushing `y + dw` of each new state onto `out`: the
/// held stretch's loop in one function (the slices are split once, not per sample).
#[inline(never)]
fn advance_held(
    z: &mut [[f64; 2]],
    lanes: &[Lane],
    n_real: usize,
    steps: usize,
    dw: f64,
    out: &mut Vec<f64>,
) {
    let mut modes = split_held(z, lanes, n_real);
    let start = out.len();
    out.resize(start + steps, 0.0);
    for y in &mut out[start..] {
        *y = held_step(&mut modes) + dw;
    }
}

/// The lanes of [`advance_held`] for the modes `seen` (ascending; the first `n_real` modes
/// are real): each pair in its own lane, and the real modes two to a lane,
/// `e₁ = (e_a, e_b)`, `e₂ = 0`, `k = (k_a, k_b)`, `c = (c_a, c_b)`, so that the pairs' update
/// `z ← e₁∘z + e₂∘swap(z) + k` and read `c∘z` advance and read both (an odd one out shares
/// its lane with zeros). Real modes first, in `seen`'s order; then the pairs.
fn pack_lanes(seen: &[usize], n_real: usize, lanes: &[Lane], out: &mut Vec<Lane>) {
    let split = seen.iter().take_while(|&&q| q < n_real).count();
    out.clear();
    for two in seen[..split].chunks(2) {
        let (a, b) = (lanes[two[0]], two.get(1).map(|&q| lanes[q]));
        let second = |f: fn(&Lane) -> f64| b.as_ref().map_or(0.0, f);
        out.push(Lane {
            e1: [a.e1[0], second(|l| l.e1[0])],
            e2: [0.0, 0.0],
            k: [a.k[0], second(|l| l.k[0])],
            c: [a.c[0], second(|l| l.c[0])],
        });
    }
    out.extend(seen[split..].iter().map(|&q| lanes[q]));
}

/// The states of the modes `seen` in [`pack_lanes`]'s layout.
fn gather_lanes(seen: &[usize], n_real: usize, zp: &[[f64; 2]], out: &mut Vec<[f64; 2]>) {
    let split = seen.iter().take_while(|&&q| q < n_real).count();
    out.clear();
    for two in seen[..split].chunks(2) {
        out.push([zp[two[0]][0], two.get(1).map_or(0.0, |&q| zp[q][0])]);
    }
    out.extend(seen[split..].iter().map(|&q| zp[q]));
}

/// Back from [`pack_lanes`]'s layout into the per-mode states.
fn scatter_lanes(seen: &[usize], n_real: usize, zs: &[[f64; 2]], zp: &mut [[f64; 2]]) {
    let split = seen.iter().take_while(|&&q| q < n_real).count();
    let lanes_real = split.div_ceil(2);
    for (two, z) in seen[..split].chunks(2).zip(zs) {
        zp[two[0]][0] = z[0];
        if let Some(&q) = two.get(1) {
            zp[q][0] = z[1];
        }
    }
    for (&q, z) in seen[split..].iter().zip(&zs[lanes_real..]) {
        zp[q] = *z;
    }
}

/// The largest `j` in `[k, count − 1]` with every sample `i` in `(k, j]` before `until`
/// (`i·dt < until`): the samples a held stretch from sample k advances over. A first guess
/// from `until/dt`, then corrected by the exact test (the sample times increase with `i`).
fn last_sample_before(k: usize, count: usize, dt: f64, until: f64) -> usize {
    let top = count.saturating_sub(1).max(k);
    let before = |i: usize| (i as f64 * dt) < until;
    if before(top) {
        return top;
    }
    if !before(k + 1) {
        return k;
    }
    // before(k + 1) and not before(top): the answer is in [k + 1, top − 1]
    let guess = (until / dt).ceil();
    let mut j = if guess.is_finite() && guess >= 1.0 {
        ((guess as usize) - 1).clamp(k + 1, top - 1)
    } else {
        k + 1
    };
    while j + 1 < top && before(j + 1) {
        j += 1;
    }
    while j > k + 1 && !before(j) {
        j -= 1;
    }
    j
}

/// Back from lanes to `(zr, zi)` when `packed`.
fn unpack(zp: &[[f64; 2]], (zr, zi): (&mut [f64], &mut [f64]), packed: &mut bool) {
    if *packed {
        for ((z, r), i) in zp.iter().zip(zr.iter_mut()).zip(zi.iter_mut()) {
            (*r, *i) = (z[0], z[1]);
        }
        *packed = false;
    }
}

/// `Re Σ c_q z_q` of one output row.
fn read((cr, ci): (&[f64], &[f64]), z: &[[f64; 2]]) -> f64 {
    cr.iter()
        .zip(ci)
        .zip(z)
        .map(|((cr, ci), z)| cr * z[0] - ci * z[1])
        .sum()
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
    let hold: Vec<_> = lam.iter().map(|&l| mode_hold(l, dt)).collect();
    let mut ar = ModeArrays {
        er: hold.iter().map(|h| h.0.re).collect(),
        ei: hold.iter().map(|h| h.0.im).collect(),
        g0: hold.iter().map(|h| h.1).collect(),
        g1: hold.iter().map(|h| h.2).collect(),
        gs: hold.iter().map(|h| h.1 + h.2).collect(),
        vmax: vec![0.0; nm],
        cvr: vec![0.0; p * nm],
        cvi: vec![0.0; p * nm],
        wbr: vec![0.0; nin * nm],
        wbi: vec![0.0; nin * nm],
    };
    let (mut zr, mut zi) = (vec![0.0; nm], vec![0.0; nm]);
    for (q, &k) in modes.iter().enumerate() {
        let f = if lam[q].im > 0.0 { 2.0 } else { 1.0 };
        for j in 0..nin {
            let wb: Complex<f64> = (0..n).map(|i| m.w[(k, i)] * b[(i, j)]).sum();
            (ar.wbr[j * nm + q], ar.wbi[j * nm + q]) = (wb.re, wb.im);
        }
        for o in 0..p {
            let cv = (0..n)
                .map(|i| m.v[(i, k)] * c[(o, i)])
                .sum::<Complex<f64>>()
                * f;
            (ar.cvr[o * nm + q], ar.cvi[o * nm + q]) = (cv.re, cv.im);
        }
        ar.vmax[q] = f * (0..n).map(|i| m.v[(i, k)].norm()).fold(0.0, f64::max);
        let z: Complex<f64> = (0..n).map(|i| m.w[(k, i)] * x0[i]).sum();
        (zr[q], zi[q]) = (z.re, z.im);
        if lam[q].im == 0.0 {
            // a real mode: V's column is real, so only Re z reaches the outputs; its
            // imaginary part (round-off of W = V⁻¹) is dropped
            zi[q] = 0.0;
            for j in 0..nin {
                ar.wbi[j * nm + q] = 0.0;
            }
        }
    }
    // the real modes come first (see ModalForm)
    let n_real = lam.iter().take_while(|l| l.im == 0.0).count();
    // NaN counts as diverging
    let diverging = |zr: &[f64], zi: &[f64]| {
        ar.bound(zr, zi).partial_cmp(&DIVERGENCE_BOUND) != Some(std::cmp::Ordering::Less)
    };
    let mut jumps = Jumps::of(sys, dt, t_end);
    let mut y: Vec<Vec<f64>> = (0..p).map(|_| Vec::with_capacity(count)).collect();
    let mut t_out = Vec::with_capacity(count);
    // the non-zero entries of each row of D, `(input, D_oj)` (most outputs have none)
    let d_rows: Vec<Vec<(usize, f64)>> = (0..p)
        .map(|o| {
            (0..nin)
                .filter(|&j| d[(o, j)] != 0.0)
                .map(|j| (j, d[(o, j)]))
                .collect()
        })
        .collect();
    let record = |zr: &[f64], zi: &[f64], w: &DVector<f64>, y: &mut Vec<Vec<f64>>| {
        for ((o, yo), d_row) in y.iter_mut().enumerate().zip(&d_rows) {
            let (cr, ci) = (&ar.cvr[o * nm..][..nm], &ar.cvi[o * nm..][..nm]);
            let mut v = 0.0;
            for q in 0..nm {
                v += cr[q] * zr[q] - ci[q] * zi[q];
            }
            for &(j, dj) in d_row {
                let wj = w[j];
                if wj != 0.0 {
                    v += dj * wj;
                }
            }
            yo.push(v);
        }
    };
    if diverging(&zr, &zi) {
        return Ok(None);
    }
    let mut w = DVector::zeros(nin);
    let mut w_side = DVector::zeros(nin);
    sys.inputs(0.0, &mut w);
    record(&zr, &zi, &w, &mut y);
    t_out.push(0.0);
    // u0 = W B w0: the projected input at the start of the next interval (right limit), and
    // w0 the input it projects; u1, w1 the same at the interval's end (left limit)
    let (mut u0r, mut u0i) = (vec![0.0; nm], vec![0.0; nm]);
    let (mut u1r, mut u1i) = (vec![0.0; nm], vec![0.0; nm]);
    let mut w0 = DVector::zeros(nin);
    let mut w1 = DVector::zeros(nin);
    if jumps.contains(0.0) {
        sys.inputs(side(0.0), &mut w0);
    } else {
        w0.as_mut_slice().copy_from_slice(w.as_slice());
    }
    ar.project(&w0, &mut u0r, &mut u0i);
    // `gs·u0` while the input stays at w0 over whole intervals (`None` until needed)
    let (mut kr, mut ki) = (vec![0.0; nm], vec![0.0; nm]);
    let mut constant_ready = false;
    // while constant: whether |z| provably stays below the divergence bound, and `D w0`
    let mut bounded = false;
    let mut dw = vec![0.0; p];
    let mut continue_after_record = false;
    // the state in lanes while the input stays constant (`packed`: zr, zi are stale)
    let mut lanes = vec![
        Lane {
            e1: [0.0; 2],
            e2: [0.0; 2],
            k: [0.0; 2],
            c: [0.0; 2],
        };
        nm
    ];
    let mut zp = vec![[0.0f64; 2]; nm];
    let mut packed = false;
    // per stretch: each mode's |z| bound, the modes the first output sees and their lanes
    let mut mode_bound = vec![0.0; nm];
    let mut seen_modes: Vec<usize> = Vec::with_capacity(nm);
    let mut seen_lanes: Vec<Lane> = Vec::with_capacity(nm);
    let mut zs: Vec<[f64; 2]> = Vec::with_capacity(nm);
    // z ← e^{λh} z + g0 u0 + g1 u1 over a part `h` of an interval (jumps inside it)
    let part =
        |zr: &mut [f64], zi: &mut [f64], h: f64, u0: (&[f64], &[f64]), u1: (&[f64], &[f64])| {
            for q in 0..nm {
                let (e, g0, g1) = mode_hold(lam[q], h);
                let z = e * Complex::new(zr[q], zi[q])
                    + g0 * Complex::new(u0.0[q], u0.1[q])
                    + g1 * Complex::new(u1.0[q], u1.1[q]);
                (zr[q], zi[q]) = (z.re, z.im);
            }
        };
    let mut k = 0;
    while k + 1 < count {
        let (t0, t1) = (k as f64 * dt, (k + 1) as f64 * dt);
        if packed && constant_ready && bounded {
            // the last interval held the input: advance the samples before the inputs change
            // without reading them (the state stays bounded by the stretch's bound)
            let until = sys.inputs_constant_until(t0);
            let last = last_sample_before(k, count, dt, until);
            if last > k && p == 1 {
                let (y0, dw0) = (&mut y[0], dw[0]);
                gather_lanes(&seen_modes, n_real, &zp, &mut zs);
                advance_held(&mut zs, &seen_lanes, 0, last - k, dw0, y0);
                scatter_lanes(&seen_modes, n_real, &zs, &mut zp);
                // the unseen modes: z ← z* + e^m (z − z*), z* = k/(1 − e), e^m = e^{λ m dt}
                let steps = (last - k) as f64;
                let mut next = seen_modes.iter().peekable();
                for q in 0..nm {
                    if next.peek() == Some(&&q) {
                        next.next();
                        continue;
                    }
                    let one = Complex::new(1.0, 0.0);
                    let kq = Complex::new(kr[q], ki[q]);
                    let fixed = kq / (one - Complex::new(ar.er[q], ar.ei[q]));
                    let z = fixed
                        + (lam[q] * (steps * dt)).exp()
                            * (Complex::new(zp[q][0], zp[q][1]) - fixed);
                    zp[q] = [z.re, z.im];
                }
                t_out.extend((k + 1..=last).map(|j| j as f64 * dt));
                k = last;
                continue;
            }
            if last > k {
                for j in k + 1..=last {
                    let y0 = advance_constant(&mut zp, &lanes, n_real);
                    for (o, yo) in y.iter_mut().enumerate() {
                        let v = if o == 0 {
                            y0
                        } else {
                            read((&ar.cvr[o * nm..][..nm], &ar.cvi[o * nm..][..nm]), &zp)
                        };
                        yo.push(v + dw[o]);
                    }
                    t_out.push(j as f64 * dt);
                }
                k = last;
                continue;
            }
        }
        let mut t = t0;
        while let Some(tj) = jumps.next_inside(t0, t1) {
            unpack(&zp, (&mut zr, &mut zi), &mut packed);
            // a jump strictly inside (t0, t1): integrate to it, restart from its right limit
            sys.inputs(tj - side(tj), &mut w_side);
            ar.project(&w_side, &mut u1r, &mut u1i);
            part(&mut zr, &mut zi, tj - t, (&u0r, &u0i), (&u1r, &u1i));
            sys.inputs(tj + side(tj), &mut w0);
            ar.project(&w0, &mut u0r, &mut u0i);
            constant_ready = false;
            t = tj;
        }
        // w1: the input at the interval's end (left limit); w: the sample's own input
        let jump_at_end = jumps.contains(t1);
        if jump_at_end {
            sys.inputs(t1, &mut w);
            sys.inputs(t1 - side(t1), &mut w1);
        } else {
            sys.inputs(t1, &mut w1);
        }
        let same = w1.as_slice() == w0.as_slice();
        if t != t0 {
            ar.project(&w1, &mut u1r, &mut u1i);
            part(&mut zr, &mut zi, t1 - t, (&u0r, &u0i), (&u1r, &u1i));
        } else if same {
            // the input is constant over the interval: z ← e z + gs u0
            if !constant_ready {
                unpack(&zp, (&mut zr, &mut zi), &mut packed);
                for q in 0..nm {
                    let g = ar.gs[q] * Complex::new(u0r[q], u0i[q]);
                    (kr[q], ki[q]) = (g.re, g.im);
                }
                // with |e_q| < 1, |z_q| stays below max(|z_q|, |k_q|/(1 − |e_q|)) while the
                // input stays: below the divergence bound, no sample needs the test
                for q in 0..nm {
                    let e = ar.er[q].hypot(ar.ei[q]);
                    let z = zr[q].hypot(zi[q]);
                    let k = kr[q].hypot(ki[q]);
                    mode_bound[q] = if e < 1.0 {
                        z.max(k / (1.0 - e))
                    } else {
                        f64::INFINITY
                    };
                }
                let stretch_bound: f64 = (0..nm)
                    .map(|q| ar.vmax[q] * std::f64::consts::SQRT_2 * mode_bound[q])
                    .sum();
                // the modes the first output row sees: a mode whose share |c_q|·bound_q is
                // below 1e-11 of the row's whole bound (the roll modes in a heave output, a
                // share of round-off: two orders below the modal sums' own error bound
                // 2e-12·max(κ, 500) ≥ 1e-9, see MODAL_CONDITION_LIMIT) is not advanced
                // sample by sample in a held stretch
                // but jumps to its end in closed form; a mode with e_q near 1 always is
                // advanced (its fixed point k/(1 − e) would cancel)
                let share = |q: usize| ar.cvr[q].hypot(ar.cvi[q]) * mode_bound[q];
                let whole: f64 = (0..nm).map(share).sum();
                seen_modes.clear();
                for q in 0..nm {
                    let near_one = (1.0 - ar.er[q]).hypot(ar.ei[q]) < 1e-3;
                    let small = share(q) <= 1e-11 * whole; // NaN: not small
                    if !small || near_one {
                        seen_modes.push(q);
                    }
                }
                bounded = stretch_bound < DIVERGENCE_BOUND;
                for q in 0..nm {
                    lanes[q] = Lane {
                        e1: [ar.er[q], ar.er[q]],
                        e2: [-ar.ei[q], ar.ei[q]],
                        k: [kr[q], ki[q]],
                        c: [ar.cvr[q], -ar.cvi[q]],
                    };
                }
                pack_lanes(&seen_modes, n_real, &lanes, &mut seen_lanes);
                for (o, dwo) in dw.iter_mut().enumerate() {
                    *dwo = (0..nin)
                        .filter(|&j| w0[j] != 0.0)
                        .map(|j| d[(o, j)] * w0[j])
                        .sum();
                }
                constant_ready = true;
            }
            if !packed {
                for q in 0..nm {
                    zp[q] = [zr[q], zi[q]];
                }
                packed = true;
            }
            let y0 = advance_constant(&mut zp, &lanes, n_real);
            if !bounded {
                let b: f64 = (0..nm)
                    .map(|q| ar.vmax[q] * (zp[q][0].abs() + zp[q][1].abs()))
                    .sum();
                if b.partial_cmp(&DIVERGENCE_BOUND) != Some(std::cmp::Ordering::Less) {
                    return Ok(None);
                }
            }
            for (o, yo) in y.iter_mut().enumerate() {
                let v = if o == 0 {
                    y0
                } else {
                    read((&ar.cvr[o * nm..][..nm], &ar.cvi[o * nm..][..nm]), &zp)
                };
                let dw = if jump_at_end {
                    (0..nin)
                        .filter(|&j| w[j] != 0.0)
                        .map(|j| d[(o, j)] * w[j])
                        .sum()
                } else {
                    dw[o]
                };
                yo.push(v + dw);
            }
            t_out.push(t1);
            continue_after_record = true;
        } else {
            unpack(&zp, (&mut zr, &mut zi), &mut packed);
            ar.project(&w1, &mut u1r, &mut u1i);
            for q in 0..nm {
                let z = Complex::new(ar.er[q], ar.ei[q]) * Complex::new(zr[q], zi[q])
                    + ar.g0[q] * Complex::new(u0r[q], u0i[q])
                    + ar.g1[q] * Complex::new(u1r[q], u1i[q]);
                (zr[q], zi[q]) = (z.re, z.im);
            }
        }
        if !continue_after_record {
            if diverging(&zr, &zi) {
                return Ok(None);
            }
            record(&zr, &zi, if jump_at_end { &w } else { &w1 }, &mut y);
            t_out.push(t1);
        }
        continue_after_record = false;
        // the next interval starts from the right limit at t1
        if jump_at_end {
            sys.inputs(t1 + side(t1), &mut w0);
            ar.project(&w0, &mut u0r, &mut u0i);
            constant_ready = false;
        } else if !same {
            std::mem::swap(&mut w0, &mut w1);
            std::mem::swap(&mut u0r, &mut u1r);
            std::mem::swap(&mut u0i, &mut u1i);
            constant_ready = false;
        }
        k += 1;
    }
    Ok(Some(Outputs {
        t: t_out,
        y,
        diverged_at: None,
        modal: true,
    }))
}
