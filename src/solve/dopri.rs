//! Dormand–Prince 5(4) with error control.

use super::exact::{side, Jumps};
use super::{
    samples, Method, Recorder, Run, SolveError, Solver, Trajectory, CANCEL_INTERVAL,
    RK45_STEP_BUDGET,
};
use nalgebra::DVector;

/// Dormand–Prince 5(4) (the ode45 of MATLAB): fifth-order solution, embedded fourth-order error
/// estimate, step control `h ← h·min(5, max(0.2, 0.9·err^(−1/5)))` with the RMS error norm
/// `err = ‖e_i / (atol + rtol·max(|x_i|, |x̂_i|))‖`.
///
/// The steps follow the error control, not the samples: a sample inside an accepted step
/// `[t, t + h]` comes from the method's free fourth-order continuous extension (dense output,
/// no extra stage): with `θ = (t_s − t)/h`,
///
/// `x(t + θh) ≈ x + h Σ_{j=1..7} k_j · (P_j1 θ + P_j2 θ² + P_j3 θ³ + P_j4 θ⁴)`,
///
/// `k_7 = f(t + h, x_{n+1})` the FSAL stage, `P` below ([`DP_P`]; at θ = 1 the weights are the
/// fifth-order `b_j`, so the interpolant meets the step's end). Input jumps (road steps, chirp
/// ends, and each with the rear wheels' delays: [`super::Dynamics::input_jumps`]) are
/// breakpoints: a step ends exactly at each, its stages at `t + h` read the input just before
/// (`w(t_j − δ)`), and the next starts afresh (`f(t_j + δ, x)`, the first step size again), so
/// that a step at 0 and the same step at 1 s give the same curve shifted.
///
/// Reference: Dormand & Prince (1980); Hairer, Nørsett & Wanner, *Solving ODEs I*, II.5 and
/// II.6 (dense output); the coefficients as in SciPy's `RK45` (Shampine 1986).
pub struct DormandPrince {
    pub rtol: f64,
    pub atol: f64,
}

impl Default for DormandPrince {
    fn default() -> Self {
        DormandPrince {
            rtol: 1e-6,
            atol: 1e-9,
        }
    }
}

pub(super) const DP_C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
pub(super) const DP_A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// Fifth-order weights (equal to the last row of A: FSAL) minus fourth-order weights.
pub(super) const DP_E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

/// The dense-output matrix: row j gives the weight of `k_j` as a polynomial in θ,
/// `Σ_m P_jm θ^m` (m = 1..4). Each row sums to the fifth-order weight `b_j`.
pub(super) const DP_P: [[f64; 4]; 7] = [
    [
        1.0,
        -8048581381.0 / 2820520608.0,
        8663915743.0 / 2820520608.0,
        -12715105075.0 / 11282082432.0,
    ],
    [0.0, 0.0, 0.0, 0.0],
    [
        0.0,
        131558114200.0 / 32700410799.0,
        -68118460800.0 / 10900136933.0,
        87487479700.0 / 32700410799.0,
    ],
    [
        0.0,
        -1754552775.0 / 470086768.0,
        14199869525.0 / 1410260304.0,
        -10690763975.0 / 1880347072.0,
    ],
    [
        0.0,
        127303824393.0 / 49829197408.0,
        -318862633887.0 / 49829197408.0,
        701980252875.0 / 199316789632.0,
    ],
    [
        0.0,
        -282668133.0 / 205662961.0,
        2019193451.0 / 616988883.0,
        -1453857185.0 / 822651844.0,
    ],
    [
        0.0,
        40617522.0 / 29380423.0,
        -110615467.0 / 29380423.0,
        69997945.0 / 29380423.0,
    ],
];

impl Solver for DormandPrince {
    fn method(&self) -> Method {
        Method::Rk45
    }
    fn integrate(
        &self,
        Run {
            sys,
            x0,
            dt,
            t_end,
            cancel,
        }: Run<'_>,
    ) -> Result<Trajectory, SolveError> {
        let count = samples(dt, t_end)?;
        let n = sys.dim();
        let mut rec = Recorder::new(n, sys.n_inputs(), count, cancel);
        let t_last = (count - 1) as f64 * dt;
        // breakpoints: the input jumps inside (0, t_last), then t_last
        let jumps = Jumps::of(sys, dt, t_end);
        let mut stops: Vec<f64> = jumps
            .times()
            .iter()
            .copied()
            .filter(|&tj| tj > 0.0 && tj < t_last)
            .collect();
        stops.push(t_last);
        let mut x = x0.clone();
        let mut k: [DVector<f64>; 7] = std::array::from_fn(|_| DVector::zeros(n));
        let mut tmp = DVector::zeros(n);
        let mut xs = DVector::zeros(n);
        let mut t = 0.0;
        let h0 = dt.min(1e-3);
        let mut h = h0;
        let (mut steps, mut rejected) = (0usize, 0usize);
        let mut next = 1; // the next sample to record
        let near = |a: f64, b: f64| (a - b).abs() <= 1e-9 * dt;
        rec.push(sys, 0.0, &x)?;
        let t_start = if jumps.contains(0.0) { side(0.0) } else { 0.0 };
        sys.deriv(t_start, &x, &mut k[0]);
        for (si, &stop) in stops.iter().enumerate() {
            let at_jump = si + 1 < stops.len();
            while t < stop - 1e-12 * stop.max(1.0) {
                let landing = h >= stop - t;
                let hh = if landing { stop - t } else { h };
                if hh < 1e-14 * stop.max(1.0) {
                    return Err(SolveError::StepTooSmall(hh, t));
                }
                if steps + rejected >= count + RK45_STEP_BUDGET {
                    return Err(SolveError::StepBudget { t, h: hh });
                }
                // steps between samples (a stiff system takes many): checked as samples are
                if (steps + rejected).is_multiple_of(CANCEL_INTERVAL) {
                    cancel.check()?;
                }
                for stage in 1..7 {
                    tmp.copy_from(&x);
                    for (j, kj) in k.iter().enumerate().take(stage) {
                        let a = DP_A[stage][j];
                        if a != 0.0 {
                            tmp.axpy(hh * a, kj, 1.0);
                        }
                    }
                    // a step ending on a jump reads the input just before it
                    let ts = if landing && at_jump && DP_C[stage] == 1.0 {
                        stop - side(stop)
                    } else {
                        t + DP_C[stage] * hh
                    };
                    sys.deriv(ts, &tmp, &mut k[stage]);
                }
                // tmp holds the 5th-order solution (stage 7 input, FSAL)
                let mut err = 0.0;
                for i in 0..n {
                    let e: f64 = (0..7).map(|j| DP_E[j] * k[j][i]).sum::<f64>() * hh;
                    let sc = self.atol + self.rtol * x[i].abs().max(tmp[i].abs());
                    err += (e / sc).powi(2);
                }
                let err = (err / n.max(1) as f64).sqrt();
                if !err.is_finite() {
                    return Ok(rec.finish(Some(t), steps, rejected));
                }
                if err <= 1.0 {
                    let t_new = if landing { stop } else { t + hh };
                    // the samples inside (t, t_new]: dense output, the step's end exactly
                    while next < count {
                        let ts = next as f64 * dt;
                        if ts > t_new && !near(ts, t_new) {
                            break;
                        }
                        if near(ts, t_new) {
                            xs.copy_from(&tmp);
                        } else {
                            dense(&mut xs, &x, &k, hh, (ts - t) / hh);
                        }
                        if !rec.push(sys, ts, &xs)? {
                            return Ok(rec.finish(Some(ts), steps + 1, rejected));
                        }
                        next += 1;
                    }
                    t = t_new;
                    x.copy_from(&tmp);
                    let (first, rest) = k.split_at_mut(6);
                    first[0].copy_from(&rest[0]);
                    steps += 1;
                    let fac = if err == 0.0 {
                        5.0
                    } else {
                        (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
                    };
                    // do not let a step cut to land on a breakpoint shrink the next one
                    h = (hh * fac).max(if hh < h { h } else { 0.0 });
                } else {
                    rejected += 1;
                    h = hh * (0.9 * err.powf(-0.2)).clamp(0.1, 1.0);
                }
            }
            if at_jump {
                // restart after the jump as at t = 0: the right-hand side just after it, the
                // first step size
                sys.deriv(stop + side(stop), &x, &mut k[0]);
                h = h0;
            }
        }
        Ok(rec.finish(None, steps, rejected))
    }
}

/// `xs = x + h Σ_j k_j Σ_m P_jm θ^m`, the dense output of [`DormandPrince`] at `t + θh`.
pub(super) fn dense(
    xs: &mut DVector<f64>,
    x: &DVector<f64>,
    k: &[DVector<f64>; 7],
    h: f64,
    theta: f64,
) {
    xs.copy_from(x);
    for (kj, p) in k.iter().zip(&DP_P) {
        let b = theta * (p[0] + theta * (p[1] + theta * (p[2] + theta * p[3])));
        if b != 0.0 {
            xs.axpy(h * b, kj, 1.0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// At θ = 1 the interpolant's weights are the fifth-order weights `b_j` (the last row of
    /// A), and its slope at θ = 0 is `k_1` (P's first column is `e_1`).
    #[test]
    fn dense_output_meets_the_step_ends() {
        for j in 0..7 {
            let b = if j < 6 { DP_A[6][j] } else { 0.0 };
            let s: f64 = DP_P[j].iter().sum();
            assert!((s - b).abs() < 1e-15, "row {j}: {s} vs {b}");
            assert_eq!(DP_P[j][0], if j == 0 { 1.0 } else { 0.0 });
        }
    }

    /// On `x' = λx` the dense output between the step's ends is fourth-order: halving h divides
    /// its error at θ = ½ by about 2⁵ = 32 (local error O(h⁵)).
    #[test]
    fn dense_output_is_fourth_order() {
        let l = -1.3;
        let err = |h: f64| {
            let mut k: [DVector<f64>; 7] = std::array::from_fn(|_| DVector::zeros(1));
            let x = DVector::from_element(1, 1.0);
            for s in 0..7 {
                let mut xi = x.clone();
                for j in 0..s.min(6) {
                    xi[0] += h * DP_A[s][j] * k[j][0];
                }
                k[s][0] = l * xi[0];
            }
            let mut xs = DVector::zeros(1);
            dense(&mut xs, &x, &k, h, 0.5);
            (xs[0] - (l * 0.5 * h).exp()).abs()
        };
        let r = err(0.1) / err(0.05);
        assert!((r - 32.0).abs() < 4.0, "ratio {r}");
    }
}
