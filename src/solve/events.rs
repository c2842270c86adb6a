//! Integration of a system whose right-hand side has kinks or jumps where *switching
//! functions* `g_i(t, x)` change sign (a tyre leaving the road, a stop reached, a damper's
//! rebound/compression kink, a curve's knot, a semi-active law switching), with every sign
//! change located so that no step straddles it: the solution keeps the method's accuracy,
//! not the kink's.
//!
//! A sign change is a change of `g_i > 0` (0 counts as "not positive", as the element laws
//! decide their branch). When a step `[t, t + h]` ends with some `g_i` on the other side,
//! the step is redone: the step length `s ∈ (0, h)` at which the method's own solution
//! `x_s = Φ(t, x, s)` has `g_i(t + s, x_s) = 0` is found by the Illinois variant of regula
//! falsi on `φ(s) = g_i(t + s, Φ(t, x, s))` (first guess: rk45's dense output, refined to a
//! bracket of [`EVENT_TOL`] s), and the step ends at the bracket's far end, where `g_i` has
//! changed side; the next step starts on the new branch (rk45 with the right-hand side
//! there, FSAL). The crossing's time is the root of the secant through the final bracket.
//! Several switches changing in one step are located earliest first.
//!
//! rk45: Dormand–Prince 5(4) as [`super::DormandPrince`] (the same error control, dense
//! output and input breakpoints). rk4 and Euler: the step from `t_k` to `t_{k+1} = t_k + dt`
//! is cut at each crossing and completed with the remainder, so that the samples stay on
//! `k·dt` (`dt` is no longer the step at a crossing; the stability limit is unchanged).
//!
//! SciPy's `solve_ivp` locates its events by Brent's method on the dense output of the step
//! that straddles them (`scipy/integrate/_ivp/ivp.py`, `solve_event_equation`) and does not
//! redo the step; redoing it is what keeps the order across a kink (Hairer, Nørsett & Wanner,
//! *Solving ODEs I*, 1993, II.6 "Discontinuities"). Illinois: Dowell & Jarratt, "A modified
//! regula falsi method for computing the root of an equation", BIT 11, 1971.

use super::dopri::{dense, DP_A, DP_C, DP_E};
use super::exact::{side, Jumps};
use super::{
    samples, Dynamics, Method, Recorder, SolveError, Trajectory, CANCEL_INTERVAL, RK45_STEP_BUDGET,
};
use crate::cancel::Token;
use nalgebra::DVector;

/// A right-hand side with switching functions: where `g_i` changes sign, `f` has a kink or a
/// jump (see the module docs).
pub trait Switched: Dynamics {
    /// Number of switching functions.
    fn n_switches(&self) -> usize;
    /// `g_i(t, x)` into `g` (`g.len() == n_switches()`).
    fn switches(&self, t: f64, x: &DVector<f64>, g: &mut [f64]);
    /// Fixes the branch of every law for the evaluations of `deriv` that follow: the side
    /// (`g_i > 0`) of each switching function as `g` gives them. The solver sets the sides at
    /// each step's start, so that a stage whose state is past a switch still uses the branch
    /// the step started on (the step integrates one smooth right-hand side, and its end meets
    /// the switch to the method's accuracy); after a crossing it sets the new sides. Default:
    /// nothing (`deriv` decides by `x`).
    fn set_sides(&self, _g: &[f64]) {}
}

/// One located sign change of a switching function.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crossing {
    /// s.
    pub t: f64,
    /// Which switching function.
    pub index: usize,
    /// True when `g` became positive, false when it became ≤ 0.
    pub rising: bool,
}

/// A switched solve's samples and its crossings in time order.
#[derive(Debug, Clone)]
pub struct SwitchedTrajectory {
    pub traj: Trajectory,
    pub crossings: Vec<Crossing>,
}

/// A crossing is located to a bracket of this width, s (or 8 ulp of `t` when that is more).
pub const EVENT_TOL: f64 = 1e-12;

/// The most crossings one solve locates before it gives up ([`SolveError::TooManyEvents`]):
/// a solution that chatters on a switch (crossing it back and forth at every step).
pub const MAX_CROSSINGS: usize = 100_000;

/// One switched solve: the system, `x(0)`, the sample interval, the end time and the token
/// that can stop it (checked as [`super::Run::cancel`]).
#[derive(Clone, Copy)]
pub struct SwitchedRun<'a> {
    pub sys: &'a dyn Switched,
    pub x0: &'a DVector<f64>,
    pub dt: f64,
    pub t_end: f64,
    pub cancel: &'a Token,
}

/// The event-locating integrator: rk45 (with `rtol`, `atol`), rk4 or Euler.
#[derive(Debug, Clone, Copy)]
pub struct EventSolver {
    pub method: Method,
    /// rk45's tolerances (see [`super::DormandPrince`]).
    pub rtol: f64,
    pub atol: f64,
}

/// `g > 0`: the side of a switching function.
fn pos(g: f64) -> bool {
    g > 0.0
}

fn event_tol(t: f64) -> f64 {
    EVENT_TOL.max(8.0 * f64::EPSILON * t.abs())
}

impl EventSolver {
    /// Integrates `run`; `exact` is refused ([`SolveError::NotLinear`]: it solves the linear
    /// model only).
    pub fn integrate(&self, run: SwitchedRun<'_>) -> Result<SwitchedTrajectory, SolveError> {
        match self.method {
            Method::Rk45 => self.rk45(run),
            Method::Rk4 | Method::Euler => self.fixed(run),
            Method::Exact => Err(SolveError::NotLinear),
        }
    }

    fn rk45(&self, run: SwitchedRun<'_>) -> Result<SwitchedTrajectory, SolveError> {
        let SwitchedRun {
            sys,
            x0,
            dt,
            t_end,
            cancel,
        } = run;
        let dynamics: &dyn Dynamics = sys;
        let count = samples(dt, t_end)?;
        let (n, ns) = (sys.dim(), sys.n_switches());
        let mut rec = Recorder::new(n, sys.n_inputs(), count, cancel);
        let t_last = (count - 1) as f64 * dt;
        let jumps = Jumps::of(dynamics, dt, t_end);
        let mut stops: Vec<f64> = jumps
            .times()
            .iter()
            .copied()
            .filter(|&tj| tj > 0.0 && tj < t_last)
            .collect();
        stops.push(t_last);
        let mut x = x0.clone();
        let mut k: [DVector<f64>; 7] = std::array::from_fn(|_| DVector::zeros(n));
        let mut kt: [DVector<f64>; 7] = std::array::from_fn(|_| DVector::zeros(n));
        let (mut tmp, mut xt, mut xs) = (DVector::zeros(n), DVector::zeros(n), DVector::zeros(n));
        let (mut g_prev, mut g_new, mut g_try) = (vec![0.0; ns], vec![0.0; ns], vec![0.0; ns]);
        let mut crossings = Vec::new();
        let mut t = 0.0;
        let h0 = dt.min(1e-3);
        let mut h = h0;
        let (mut steps, mut rejected) = (0usize, 0usize);
        let mut next = 1;
        let near = |a: f64, b: f64| (a - b).abs() <= 1e-9 * dt;
        rec.push(dynamics, 0.0, &x)?;
        let t_start = if jumps.contains(0.0) { side(0.0) } else { 0.0 };
        sys.switches(t_start, &x, &mut g_prev);
        sys.set_sides(&g_prev);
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
                if (steps + rejected).is_multiple_of(CANCEL_INTERVAL) {
                    cancel.check()?;
                }
                // a step ending on a jump reads the input just before it
                let t_end_stage = if landing && at_jump {
                    stop - side(stop)
                } else {
                    t + hh
                };
                dp_step(dynamics, t, &x, hh, t_end_stage, &mut k, &mut tmp);
                let err = self.err_norm(&x, &tmp, &k, hh);
                if !err.is_finite() {
                    let tc = finish_crossings(crossings);
                    return Ok(SwitchedTrajectory {
                        traj: rec.finish(Some(t), steps, rejected),
                        crossings: tc,
                    });
                }
                if err > 1.0 {
                    rejected += 1;
                    h = hh * (0.9 * err.powf(-0.2)).clamp(0.1, 1.0);
                    continue;
                }
                let mut t_new = if landing { stop } else { t + hh };
                let mut h_used = hh;
                sys.switches(t_end_stage, &tmp, &mut g_new);
                let mut crossed = false;
                if let Some(first) =
                    earliest_dense(sys, t, &x, &k, hh, &g_prev, &g_new, &mut xs, &mut g_try)
                {
                    if crossings.len() >= MAX_CROSSINGS {
                        return Err(SolveError::TooManyEvents {
                            t,
                            count: crossings.len(),
                        });
                    }
                    let guess = first.1 * hh;
                    // the trial steps start from the same f(t, x)
                    kt[0].copy_from(&k[0]);
                    let mut attempt = |s: f64, g: &mut [f64]| {
                        let te = if s == hh { t_end_stage } else { t + s };
                        dp_step(dynamics, t, &x, s, te, &mut kt, &mut xt);
                        sys.switches(te, &xt, g);
                    };
                    let (b, located) = land(
                        &g_prev,
                        hh,
                        &mut g_new,
                        (first.0, Some(guess)),
                        event_tol(t + hh),
                        &mut attempt,
                    );
                    if b < hh {
                        dp_step(dynamics, t, &x, b, t + b, &mut k, &mut tmp);
                        sys.switches(t + b, &tmp, &mut g_new);
                        t_new = t + b;
                        h_used = b;
                    }
                    record(&mut crossings, t, &located, &g_prev, &g_new);
                    crossed = true;
                }
                // the samples inside (t, t_new]: dense output, the step's end exactly
                while next < count {
                    let ts = next as f64 * dt;
                    if ts > t_new && !near(ts, t_new) {
                        break;
                    }
                    if near(ts, t_new) {
                        xs.copy_from(&tmp);
                    } else {
                        dense(&mut xs, &x, &k, h_used, (ts - t) / h_used);
                    }
                    if !rec.push(dynamics, ts, &xs)? {
                        let tc = finish_crossings(crossings);
                        return Ok(SwitchedTrajectory {
                            traj: rec.finish(Some(ts), steps + 1, rejected),
                            crossings: tc,
                        });
                    }
                    next += 1;
                }
                t = t_new;
                x.copy_from(&tmp);
                g_prev.copy_from_slice(&g_new);
                if crossed {
                    // the new branch from here: its right-hand side at the landing
                    sys.set_sides(&g_prev);
                    sys.deriv(t, &x, &mut k[0]);
                } else {
                    let (first, rest) = k.split_at_mut(6);
                    first[0].copy_from(&rest[0]);
                }
                steps += 1;
                let fac = if err == 0.0 {
                    5.0
                } else {
                    (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
                };
                h = (hh * fac).max(if hh < h { h } else { 0.0 });
            }
            if at_jump {
                // restart after the jump: the right-hand side just after it; a switching
                // function that reads the input may change side at the jump itself
                let ta = stop + side(stop);
                sys.switches(ta, &x, &mut g_new);
                let at = [];
                record(&mut crossings, stop, &at, &g_prev, &g_new);
                g_prev.copy_from_slice(&g_new);
                sys.set_sides(&g_prev);
                sys.deriv(ta, &x, &mut k[0]);
                h = h0;
            }
        }
        // the last sample when the final step ended within round-off of it
        while next < count {
            let ts = next as f64 * dt;
            if !rec.push(dynamics, ts, &x)? {
                break;
            }
            next += 1;
        }
        Ok(SwitchedTrajectory {
            traj: rec.finish(None, steps, rejected),
            crossings: finish_crossings(crossings),
        })
    }

    /// RMS error norm of the embedded estimate (as [`super::DormandPrince`]).
    fn err_norm(
        &self,
        x: &DVector<f64>,
        x_new: &DVector<f64>,
        k: &[DVector<f64>; 7],
        h: f64,
    ) -> f64 {
        let n = x.len();
        let mut err = 0.0;
        for i in 0..n {
            let e: f64 = (0..7).map(|j| DP_E[j] * k[j][i]).sum::<f64>() * h;
            let sc = self.atol + self.rtol * x[i].abs().max(x_new[i].abs());
            err += (e / sc).powi(2);
        }
        (err / n.max(1) as f64).sqrt()
    }

    /// rk4 and Euler: the step to each sample, cut at the crossings in it.
    fn fixed(&self, run: SwitchedRun<'_>) -> Result<SwitchedTrajectory, SolveError> {
        let SwitchedRun {
            sys,
            x0,
            dt,
            t_end,
            cancel,
        } = run;
        let dynamics: &dyn Dynamics = sys;
        let count = samples(dt, t_end)?;
        let (n, ns) = (sys.dim(), sys.n_switches());
        let mut rec = Recorder::new(n, sys.n_inputs(), count, cancel);
        let mut x = x0.clone();
        let mut tmp = DVector::zeros(n);
        let mut xt = DVector::zeros(n);
        let mut kb: [DVector<f64>; 4] = std::array::from_fn(|_| DVector::zeros(n));
        let mut kt: [DVector<f64>; 4] = std::array::from_fn(|_| DVector::zeros(n));
        let mut sb = DVector::zeros(n);
        let mut st = DVector::zeros(n);
        let (mut g_prev, mut g_new) = (vec![0.0; ns], vec![0.0; ns]);
        let mut crossings = Vec::new();
        let rk4 = self.method == Method::Rk4;
        rec.push(dynamics, 0.0, &x)?;
        sys.switches(0.0, &x, &mut g_prev);
        sys.set_sides(&g_prev);
        let mut substeps = 0usize;
        for step in 0..count - 1 {
            let t1 = (step + 1) as f64 * dt;
            let mut tc = step as f64 * dt;
            loop {
                let hrem = t1 - tc;
                if hrem <= 1e-14 * t1.max(1.0) {
                    break;
                }
                fixed_step(dynamics, rk4, tc, &x, hrem, &mut kb, &mut sb, &mut tmp);
                sys.switches(t1, &tmp, &mut g_new);
                let first = (0..ns)
                    .filter(|&i| pos(g_prev[i]) != pos(g_new[i]))
                    .map(|i| (i, linear_root(g_prev[i], g_new[i])))
                    .min_by(|a, b| a.1.total_cmp(&b.1));
                let Some((i, theta)) = first else {
                    break;
                };
                if crossings.len() >= MAX_CROSSINGS {
                    return Err(SolveError::TooManyEvents {
                        t: tc,
                        count: crossings.len(),
                    });
                }
                substeps += 1;
                if substeps.is_multiple_of(CANCEL_INTERVAL) {
                    cancel.check()?;
                }
                let mut attempt = |s: f64, g: &mut [f64]| {
                    fixed_step(dynamics, rk4, tc, &x, s, &mut kt, &mut st, &mut xt);
                    sys.switches(tc + s, &xt, g);
                };
                let (b, located) = land(
                    &g_prev,
                    hrem,
                    &mut g_new,
                    (i, Some(theta * hrem)),
                    event_tol(t1),
                    &mut attempt,
                );
                if b < hrem {
                    fixed_step(dynamics, rk4, tc, &x, b, &mut kb, &mut sb, &mut tmp);
                    sys.switches(tc + b, &tmp, &mut g_new);
                }
                record(&mut crossings, tc, &located, &g_prev, &g_new);
                x.copy_from(&tmp);
                g_prev.copy_from_slice(&g_new);
                sys.set_sides(&g_prev);
                if b >= hrem {
                    break;
                }
                tc += b;
            }
            x.copy_from(&tmp);
            if !rec.push(dynamics, t1, &x)? {
                return Ok(SwitchedTrajectory {
                    traj: rec.finish(Some(t1), step + 1, 0),
                    crossings: finish_crossings(crossings),
                });
            }
            g_prev.copy_from_slice(&g_new);
        }
        Ok(SwitchedTrajectory {
            traj: rec.finish(None, count - 1, 0),
            crossings: finish_crossings(crossings),
        })
    }
}

/// One Dormand–Prince step of length `h` from `(t, x)` with `k[0] = f(t, x)` given: the
/// stages `k[1..7]` and the fifth-order solution in `out` (`k[6] = f(t + h, out)`, FSAL); the
/// stages at `t + h` are evaluated at `t_end_stage` (just before an input jump).
fn dp_step(
    sys: &dyn Dynamics,
    t: f64,
    x: &DVector<f64>,
    h: f64,
    t_end_stage: f64,
    k: &mut [DVector<f64>; 7],
    out: &mut DVector<f64>,
) {
    for stage in 1..7 {
        out.copy_from(x);
        for j in 0..stage {
            let a = DP_A[stage][j];
            if a != 0.0 {
                out.axpy(h * a, &k[j], 1.0);
            }
        }
        let ts = if DP_C[stage] == 1.0 {
            t_end_stage
        } else {
            t + DP_C[stage] * h
        };
        sys.deriv(ts, out, &mut k[stage]);
    }
}

/// One Euler or RK4 step of length `h` from `(t, x)` into `out` (`k`, `tmp` scratch).
#[allow(clippy::too_many_arguments)]
fn fixed_step(
    sys: &dyn Dynamics,
    rk4: bool,
    t: f64,
    x: &DVector<f64>,
    h: f64,
    k: &mut [DVector<f64>; 4],
    tmp: &mut DVector<f64>,
    out: &mut DVector<f64>,
) {
    sys.deriv(t, x, &mut k[0]);
    out.copy_from(x);
    if !rk4 {
        out.axpy(h, &k[0], 1.0);
        return;
    }
    for (s, c) in [(1, 0.5), (2, 0.5), (3, 1.0)] {
        tmp.copy_from(x);
        tmp.axpy(c * h, &k[s - 1], 1.0);
        let (_, rest) = k.split_at_mut(s);
        sys.deriv(t + c * h, tmp, &mut rest[0]);
    }
    for (kj, w) in k.iter().zip([1.0, 2.0, 2.0, 1.0]) {
        out.axpy(w * h / 6.0, kj, 1.0);
    }
}

/// The root in [0, 1] of the line through `(0, a)` and `(1, b)` (a, b on opposite sides).
fn linear_root(a: f64, b: f64) -> f64 {
    let r = a / (a - b);
    if r.is_finite() {
        r.clamp(0.0, 1.0)
    } else {
        0.5
    }
}

/// The switch that changes side first in the step `[t, t + h]` (between `g_prev` and
/// `g_new`), with its crossing as a fraction θ of the step, from rk45's dense output
/// (Illinois on θ to 1e-6).
#[allow(clippy::too_many_arguments)]
fn earliest_dense(
    sys: &dyn Switched,
    t: f64,
    x: &DVector<f64>,
    k: &[DVector<f64>; 7],
    h: f64,
    g_prev: &[f64],
    g_new: &[f64],
    xs: &mut DVector<f64>,
    g: &mut [f64],
) -> Option<(usize, f64)> {
    let mut best: Option<(usize, f64)> = None;
    for i in 0..g_prev.len() {
        if pos(g_prev[i]) == pos(g_new[i]) {
            continue;
        }
        let new = pos(g_new[i]);
        let (mut a, mut fa, mut b, mut fb) = (0.0, g_prev[i], 1.0, g_new[i]);
        let mut last = 0i8;
        let (mut wa, mut wb) = (fa, fb);
        for it in 0..60 {
            if b - a <= 1e-6 {
                break;
            }
            let w = b - a;
            let mut s = if it % 5 == 4 {
                a + 0.5 * w
            } else {
                b - wb * w / (wb - wa)
            };
            if !s.is_finite() {
                s = a + 0.5 * w;
            }
            let s = s.clamp(a + 0.25e-6, b - 0.25e-6);
            dense(xs, x, k, h, s);
            sys.switches(t + s * h, xs, g);
            let v = g[i];
            if pos(v) == new {
                b = s;
                fb = v;
                wb = v;
                if last == 1 {
                    wa *= 0.5;
                }
                last = 1;
            } else {
                a = s;
                fa = v;
                wa = v;
                if last == -1 {
                    wb *= 0.5;
                }
                last = -1;
            }
        }
        let theta = a + (b - a) * linear_root(fa, fb);
        if best.is_none_or(|(_, th)| theta < th) {
            best = Some((i, theta));
        }
    }
    best
}

/// Locates the crossings of a step of length `hi` whose end has `g_hi` (the switches that
/// changed side from `g_prev`), earliest first, by Illinois on the step length:
/// `attempt(s, g)` takes the method's step of length `s` and fills its end's switching
/// functions. Returns the step length to land on (the bracket's far end of the earliest
/// crossing, where its switch has changed side; `g_hi` updated to it) and each crossing
/// located there as (switch, time offset from the step's start).
fn land(
    g_prev: &[f64],
    hi: f64,
    g_hi: &mut [f64],
    first: (usize, Option<f64>),
    tol: f64,
    attempt: &mut dyn FnMut(f64, &mut [f64]),
) -> (f64, Vec<(usize, f64)>) {
    let ns = g_prev.len();
    let mut b_land = hi;
    let mut located: Vec<(usize, f64)> = Vec::new();
    let mut gt = vec![0.0; ns];
    let mut target = Some(first);
    let mut rounds = 0;
    while let Some((i, guess)) = target.take() {
        rounds += 1;
        let new = pos(g_hi[i]);
        let (mut a, mut fa, mut b, mut fb) = (0.0, g_prev[i], b_land, g_hi[i]);
        let (mut wa, mut wb) = (fa, fb);
        let mut last = 0i8;
        let nudge = (2.0 * tol).max(1e-6 * b_land);
        let mut pending = guess;
        let mut nudged = false;
        for it in 0..100 {
            let w = b - a;
            if w <= tol {
                break;
            }
            let from_guess = pending.is_some();
            let mut s = match pending.take() {
                Some(s) => s,
                None if it % 5 == 4 => a + 0.5 * w,
                None => b - wb * w / (wb - wa),
            };
            if !s.is_finite() {
                s = a + 0.5 * w;
            }
            let s = s.clamp(a + 0.25 * tol, b - 0.25 * tol);
            attempt(s, gt.as_mut_slice());
            let v = gt[i];
            if pos(v) == new {
                b = s;
                fb = v;
                wb = v;
                g_hi.copy_from_slice(&gt);
                if last == 1 {
                    wa *= 0.5;
                }
                last = 1;
                if from_guess && !nudged {
                    pending = Some(s - nudge);
                    nudged = true;
                }
            } else {
                a = s;
                fa = v;
                wa = v;
                if last == -1 {
                    wb *= 0.5;
                }
                last = -1;
                if from_guess && !nudged {
                    pending = Some(s + nudge);
                    nudged = true;
                }
            }
        }
        let root = a + (b - a) * linear_root(fa, fb);
        b_land = b;
        located.retain(|&(_, r)| r <= b_land);
        located.push((i, root));
        // another switch that changed side within the landed step and is not located yet
        if rounds <= ns + 2 {
            target = (0..ns)
                .filter(|&j| pos(g_prev[j]) != pos(g_hi[j]) && !located.iter().any(|l| l.0 == j))
                .map(|j| (j, linear_root(g_prev[j], g_hi[j]) * b_land))
                .min_by(|p, q| p.1.total_cmp(&q.1))
                .map(|(j, s)| (j, Some(s)));
        }
    }
    (b_land, located)
}

/// Appends the crossings between `g_prev` and `g_new` of a step starting at `t`, at their
/// located times (`located`: offsets from `t`), or at `t` itself (a change at an input jump,
/// or one not located).
fn record(
    crossings: &mut Vec<Crossing>,
    t: f64,
    located: &[(usize, f64)],
    g_prev: &[f64],
    g_new: &[f64],
) {
    for (i, (&a, &b)) in g_prev.iter().zip(g_new).enumerate() {
        if pos(a) != pos(b) {
            let off = located
                .iter()
                .find(|l| l.0 == i)
                .map(|l| l.1)
                .unwrap_or(0.0);
            crossings.push(Crossing {
                t: t + off,
                index: i,
                rising: pos(b),
            });
        }
    }
}

/// The crossings in time order (stable: simultaneous ones keep their switch order).
fn finish_crossings(mut c: Vec<Crossing>) -> Vec<Crossing> {
    c.sort_by(|a, b| a.t.total_cmp(&b.t));
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A ball on a floor spring: `x'' = −g` in the air, `x'' = −g − (k/m) x` on the floor
    /// (`x < 0`); one switch `g = x`.
    struct Ball {
        w2: f64,
        /// The branch: in the air (`x > 0`).
        air: std::cell::Cell<bool>,
    }
    impl Dynamics for Ball {
        fn dim(&self) -> usize {
            2
        }
        fn n_inputs(&self) -> usize {
            0
        }
        fn inputs(&self, _t: f64, _w: &mut DVector<f64>) {}
        fn deriv(&self, _t: f64, x: &DVector<f64>, dx: &mut DVector<f64>) {
            dx[0] = x[1];
            dx[1] = -9.81 - if self.air.get() { 0.0 } else { self.w2 * x[0] };
        }
    }
    impl Switched for Ball {
        fn n_switches(&self) -> usize {
            1
        }
        fn switches(&self, _t: f64, x: &DVector<f64>, g: &mut [f64]) {
            g[0] = x[0];
        }
        fn set_sides(&self, g: &[f64]) {
            self.air.set(g[0] > 0.0);
        }
    }

    /// Dropped from 1 m at rest: it reaches the floor at `√(2/9.81)` s (hand formula), for
    /// every method; after the floor it is on the spring (`x < 0`).
    #[test]
    fn free_fall_lands_at_the_closed_form_time() {
        let ball = Ball {
            w2: 1e4,
            air: std::cell::Cell::new(true),
        };
        let x0 = DVector::from_vec(vec![1.0, 0.0]);
        let never = Token::never();
        let t_hit = (2.0f64 / 9.81).sqrt();
        for (method, tol) in [
            (Method::Rk45, 1e-10),
            (Method::Rk4, 1e-10),
            (Method::Euler, 2e-3),
        ] {
            let s = EventSolver {
                method,
                rtol: 1e-10,
                atol: 1e-12,
            };
            let out = s
                .integrate(SwitchedRun {
                    sys: &ball,
                    x0: &x0,
                    dt: 1e-3,
                    t_end: 0.5,
                    cancel: &never,
                })
                .unwrap();
            let c = out.crossings[0];
            assert_eq!((c.index, c.rising), (0, false), "{method:?}");
            assert!((c.t - t_hit).abs() < tol, "{method:?}: {} vs {t_hit}", c.t);
            assert_eq!(out.traj.t.len(), 501);
        }
    }
}
