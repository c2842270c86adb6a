//! Dormand–Prince 5(4) with error control.

use super::{samples, Method, Recorder, Run, SolveError, Solver, Trajectory, RK45_STEP_BUDGET};
use nalgebra::DVector;

/// Dormand–Prince 5(4) (the ode45 of MATLAB): fifth-order solution, embedded fourth-order error
/// estimate, step control `h ← h·min(5, max(0.2, 0.9·err^(−1/5)))` with the RMS error norm
/// `err = ‖e_i / (atol + rtol·max(|x_i|, |x̂_i|))‖`. Steps are cut to land on each sample time.
///
/// Reference: Dormand & Prince (1980); Hairer, Nørsett & Wanner, *Solving ODEs I*, II.5.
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

const DP_C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const DP_A: [[f64; 6]; 7] = [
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
const DP_E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

impl Solver for DormandPrince {
    fn method(&self) -> Method {
        Method::Rk45
    }
    fn integrate(&self, Run { sys, x0, dt, t_end }: Run<'_>) -> Result<Trajectory, SolveError> {
        let count = samples(dt, t_end)?;
        let n = sys.dim();
        let mut rec = Recorder::new(n, sys.n_inputs(), count);
        let mut x = x0.clone();
        let mut k: Vec<DVector<f64>> = (0..7).map(|_| DVector::zeros(n)).collect();
        let mut tmp = DVector::zeros(n);
        let mut t = 0.0;
        let mut h = dt.min(1e-3);
        let (mut steps, mut rejected) = (0usize, 0usize);
        rec.push(sys, 0.0, &x);
        sys.deriv(t, &x, &mut k[0]);
        for s in 1..count {
            let target = s as f64 * dt;
            while t < target - 1e-12 * target.max(1.0) {
                let hh = h.min(target - t);
                if hh < 1e-14 * target.max(1.0) {
                    return Err(SolveError::StepTooSmall(hh, t));
                }
                if steps + rejected >= count + RK45_STEP_BUDGET {
                    return Err(SolveError::StepBudget { t, h: hh });
                }
                for stage in 1..7 {
                    tmp.copy_from(&x);
                    for (j, kj) in k.iter().enumerate().take(stage) {
                        let a = DP_A[stage][j];
                        if a != 0.0 {
                            tmp.axpy(hh * a, kj, 1.0);
                        }
                    }
                    sys.deriv(t + DP_C[stage] * hh, &tmp, &mut k[stage]);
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
                    t += hh;
                    x.copy_from(&tmp);
                    let (first, rest) = k.split_at_mut(6);
                    first[0].copy_from(&rest[0]);
                    steps += 1;
                    let fac = if err == 0.0 {
                        5.0
                    } else {
                        (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
                    };
                    // do not let a step cut to land on a sample shrink the next one
                    h = (hh * fac).max(if hh < h { h } else { 0.0 });
                } else {
                    rejected += 1;
                    h = hh * (0.9 * err.powf(-0.2)).clamp(0.1, 1.0);
                }
            }
            if !rec.push(sys, target, &x) {
                return Ok(rec.finish(Some(target), steps, rejected));
            }
        }
        Ok(rec.finish(None, steps, rejected))
    }
}
