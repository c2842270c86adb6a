//! Closed-loop dynamics: PID augmentation (integrator and filtered-derivative states), LQR
//! state feedback about the static equilibrium, force limits with clamping anti-windup.

use super::*;

/// Extra (controller) states of a PID loop.
#[derive(Debug, Clone)]
pub(super) struct PidAux {
    act: usize,
    /// `e = c·x + dr·w + du·u_act`; `dr` already contains `−G_dc,r`.
    c: DVector<f64>,
    dr: DVector<f64>,
    /// `y = c·x + dy·w + du·u_act` (the measurement, which the derivative filter sees).
    dy: DVector<f64>,
    du: f64,
    /// Integrator contribution to u per unit ξ (`−γ Ki`).
    ui: f64,
    integ: Option<usize>,
    filt: Option<usize>,
    tf: f64,
}

/// The control law `u = F x_aug + G w` (then clamped) and the closed-loop matrices.
pub(super) struct ClosedDyn<'a> {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    a_cl: DMatrix<f64>,
    b_cl: DMatrix<f64>,
    f: DMatrix<f64>,
    g: DMatrix<f64>,
    limits: Vec<Option<f64>>,
    pid: Option<PidAux>,
    n: usize,
    nr: usize,
    road: &'a dyn Fn(f64, &mut DVector<f64>),
}

impl ClosedDyn<'_> {
    fn saturating(&self) -> bool {
        self.limits.iter().any(|l| l.is_some())
    }

    /// Commanded (unclamped) and applied (clamped) forces.
    fn forces_at(&self, x: &DVector<f64>, w: &DVector<f64>) -> (DVector<f64>, DVector<f64>) {
        let cmd = &self.f * x + &self.g * w;
        let mut u = cmd.clone();
        for (j, l) in self.limits.iter().enumerate() {
            if let Some(l) = l {
                u[j] = u[j].clamp(-l, *l);
            }
        }
        (cmd, u)
    }
}

impl Dynamics for ClosedDyn<'_> {
    fn dim(&self) -> usize {
        self.a_cl.nrows()
    }
    fn n_inputs(&self) -> usize {
        self.b_cl.ncols()
    }
    fn inputs(&self, t: f64, w: &mut DVector<f64>) {
        (self.road)(t, w)
    }
    fn deriv(&self, t: f64, x: &DVector<f64>, dx: &mut DVector<f64>) {
        // per-thread scratch vectors: no allocation per right-hand-side call (issue 11)
        SCRATCH.with(|cell| {
            let s = &mut *cell.borrow_mut();
            s.fit(self.b_cl.ncols(), self.f.nrows());
            s.w.fill(0.0);
            (self.road)(t, &mut s.w);
            if !self.saturating() {
                dx.gemv(1.0, &self.a_cl, x, 0.0);
                dx.gemv(1.0, &self.b_cl, &s.w, 1.0);
                return;
            }
            // u = clamp(F x + G w); the plant sees w with the actuator entries set to u
            s.cmd.gemv(1.0, &self.f, x, 0.0);
            s.cmd.gemv(1.0, &self.g, &s.w, 1.0);
            s.u.copy_from(&s.cmd);
            for (j, l) in self.limits.iter().enumerate() {
                if let Some(l) = l {
                    s.u[j] = s.u[j].clamp(-l, *l);
                }
            }
            s.wu.copy_from(&s.w);
            for j in 0..s.u.len() {
                s.wu[self.nr + j] = s.u[j];
            }
            let xp = x.rows(0, self.n);
            {
                let mut plant = dx.rows_mut(0, self.n);
                plant.gemv(1.0, &self.a, &xp, 0.0);
                plant.gemv(1.0, &self.b, &s.wu, 1.0);
            }
            let (w, u, cmd) = (&s.w, &s.u, &s.cmd);
            if let Some(p) = &self.pid {
                let e = p.c.dot(&xp) + p.dr.dot(w) + p.du * u[p.act];
                let y = p.c.dot(&xp) + p.dy.dot(w) + p.du * u[p.act];
                if let Some(i) = p.integ {
                    // clamping anti-windup: freeze ξ while saturated and e would deepen it
                    let push = p.ui * e;
                    let frozen = (cmd[p.act] > u[p.act] && push > 0.0)
                        || (cmd[p.act] < u[p.act] && push < 0.0);
                    dx[i] = if frozen { 0.0 } else { e };
                }
                if let Some(i) = p.filt {
                    dx[i] = (y - x[i]) / p.tf;
                }
            }
        })
    }
    fn linear(&self) -> Option<(&DMatrix<f64>, &DMatrix<f64>)> {
        Some((&self.a_cl, &self.b_cl))
    }
}

/// The vectors one [`ClosedDyn::deriv`] call works in (per thread; `deriv` is not re-entrant).
struct Scratch {
    w: DVector<f64>,
    wu: DVector<f64>,
    cmd: DVector<f64>,
    u: DVector<f64>,
}

impl Scratch {
    /// Sizes the vectors for `m` inputs and `na` actuators (a no-op when they fit).
    fn fit(&mut self, m: usize, na: usize) {
        if self.w.len() != m {
            self.w = DVector::zeros(m);
            self.wu = DVector::zeros(m);
        }
        if self.u.len() != na {
            self.cmd = DVector::zeros(na);
            self.u = DVector::zeros(na);
        }
    }
}

thread_local! {
    static SCRATCH: std::cell::RefCell<Scratch> = std::cell::RefCell::new(Scratch {
        w: DVector::zeros(0),
        wu: DVector::zeros(0),
        cmd: DVector::zeros(0),
        u: DVector::zeros(0),
    });
}

/// A closed loop ready to simulate. The augmented state is `[x; ξ; z]` (plant, PID integrator
/// if `ki ≠ 0`, derivative filter if `kd ≠ 0`); its inputs are the plant's `w = [r; u]` with the
/// actuator entries unused (0).
pub struct ClosedLoop<'a> {
    /// The linear closed-loop matrix (unsaturated).
    pub a_closed: DMatrix<f64>,
    pub warnings: Vec<String>,
    /// Names of the augmented states.
    pub states: Vec<String>,
    /// The actuators, in the order of [`ClosedLoop::forces`].
    pub actuator_names: Vec<String>,
    dynamics: ClosedDyn<'a>,
    n_plant: usize,
}

impl ClosedLoop<'_> {
    pub fn dynamics(&self) -> &dyn Dynamics {
        &self.dynamics
    }

    /// The augmented initial state just before t = 0 (road 0, so that a road step at t = 0
    /// acts as one at any other time): the plant's, integrator 0, filter state at the initial
    /// measurement `c·x(0⁻)` (so that an initial offset gives no derivative kick). A random
    /// road's stationary state is added by the caller.
    pub fn x0(&self, plant: &DVector<f64>) -> DVector<f64> {
        let d = &self.dynamics;
        let mut x = DVector::zeros(d.dim());
        x.rows_mut(0, self.n_plant).copy_from(plant);
        if let Some(p) = &d.pid {
            if let Some(i) = p.filt {
                x[i] = p.c.dot(plant);
            }
        }
        x
    }

    /// The applied (clamped) actuator forces at every sample, N.
    pub fn forces(&self, traj: &Trajectory) -> Vec<(String, Vec<f64>)> {
        let d = &self.dynamics;
        let na = d.f.nrows();
        let mut out: Vec<Vec<f64>> = vec![Vec::with_capacity(traj.t.len()); na];
        for k in 0..traj.t.len() {
            let x = traj.x.column(k).into_owned();
            let w = traj.w.column(k).into_owned();
            let (_, u) = d.forces_at(&x, &w);
            for j in 0..na {
                out[j].push(u[j]);
            }
        }
        self.actuator_names.iter().cloned().zip(out).collect()
    }

    /// The plant part of a closed-loop trajectory, with the applied forces in the actuator rows
    /// of `w` (so that `y = C x + D w` includes the force feed-through, e.g. of `body_accel`).
    pub fn plant_trajectory(&self, traj: Trajectory) -> Trajectory {
        let d = &self.dynamics;
        let mut w = traj.w.clone();
        for k in 0..traj.t.len() {
            let x = traj.x.column(k).into_owned();
            let wk = traj.w.column(k).into_owned();
            let (_, u) = d.forces_at(&x, &wk);
            for j in 0..u.len() {
                w[(d.nr + j, k)] = u[j];
            }
        }
        Trajectory {
            x: traj.x.rows(0, self.n_plant).into_owned(),
            w,
            ..traj
        }
    }

    /// When a force limit is set and the commanded forces `cmd[j][k]` (actuator j at `t[k]`)
    /// of a *linear* solve (the exact solver's) exceed it: a message saying where. The caller
    /// re-solves with rk45.
    pub fn limit_exceeded_in(&self, t: &[f64], cmd: &[Vec<f64>]) -> Option<String> {
        let d = &self.dynamics;
        (0..t.len()).find_map(|k| {
            d.limits
                .iter()
                .zip(cmd)
                .enumerate()
                .find_map(|(j, (l, f))| {
                    let v = *f.get(k)?;
                    l.filter(|l| v != v.clamp(-l, *l))
                        .map(|_| self.limit_message(j, t[k]))
                })
        })
    }

    fn limit_message(&self, j: usize, t: f64) -> String {
        format!(
            "actuator '{}' reaches its force limit {} N at t = {} s; the exact solver is linear and cannot clamp the force, so this run uses rk45 on the saturated closed loop",
            self.actuator_names.get(j).map(String::as_str).unwrap_or("?"),
            crate::fmt_num(self.dynamics.limits.get(j).copied().flatten().unwrap_or(0.0)),
            crate::fmt_sig(t, 4)
        )
    }

    /// The output rows of the *linear* (unclamped) loop for a solve of outputs only: plant
    /// outputs `y = C x + D w` (`c`, `d` from the plant's state space, `w = [r; u]`) with the
    /// forces `u = F x_a + G w` fed through, then the forces themselves:
    ///
    /// `y = (C Π + D_u F) x_a + (D + D_u G) w`, `u = F x_a + G w`,
    ///
    /// `Π` the plant rows of the augmented state `x_a`, `D_u` the actuator columns of `D` (the
    /// loop's own `w` has its actuator entries 0). Returns `([C_y; F], [D_y; G])`.
    pub fn output_rows(&self, c: &DMatrix<f64>, d: &DMatrix<f64>) -> (DMatrix<f64>, DMatrix<f64>) {
        let dy = &self.dynamics;
        let (p, na, n_aug, m) = (c.nrows(), dy.f.nrows(), dy.a_cl.nrows(), dy.b_cl.ncols());
        let du = d.columns(dy.nr, na);
        let mut rows_c = DMatrix::zeros(p + na, n_aug);
        let mut rows_d = DMatrix::zeros(p + na, m);
        rows_c.view_mut((0, 0), (p, self.n_plant)).copy_from(c);
        rows_c
            .view_mut((0, 0), (p, n_aug))
            .gemm(1.0, &du, &dy.f, 1.0);
        rows_c.view_mut((p, 0), (na, n_aug)).copy_from(&dy.f);
        rows_d.view_mut((0, 0), (p, m)).copy_from(d);
        rows_d.view_mut((0, 0), (p, m)).gemm(1.0, &du, &dy.g, 1.0);
        rows_d.view_mut((p, 0), (na, m)).copy_from(&dy.g);
        (rows_c, rows_d)
    }
}

/// "12.3 ± 4.5j, -1 ..." for messages.
pub fn format_eigenvalues(eigs: &[Complex<f64>]) -> String {
    let mut out = Vec::new();
    for l in eigs {
        if l.im < 0.0
            && eigs.iter().any(|m| {
                (m.re - l.re).abs() <= 1e-9 * (1.0 + l.norm())
                    && (m.im + l.im).abs() <= 1e-9 * (1.0 + l.norm())
            })
        {
            continue;
        }
        if l.im.abs() > 1e-12 * (1.0 + l.norm()) {
            out.push(format!(
                "{} ± {}j",
                crate::fmt_sig(l.re, 4),
                crate::fmt_sig(l.im.abs(), 4)
            ));
        } else {
            out.push(crate::fmt_sig(l.re, 4));
        }
    }
    out.join(", ")
}

/// The stability margin of [`check_stable`]: a loop is stable when every eigenvalue has
/// `Re λ < −STABILITY_MARGIN·(1 + max|λ|)`. Relative, because a repeated eigenvalue (a Jordan
/// block of 2) is computed only to about √ε·max|λ| ≈ 1.5e-8·max|λ|: an undamped double mode
/// must not pass for a damped one.
pub const STABILITY_MARGIN: f64 = 1e-9;

/// Checks that every eigenvalue has `Re λ < −m`, `m = STABILITY_MARGIN·(1 + max|λ|)`; otherwise
/// "closed loop is unstable with ...: eigenvalues ... have Re >= 0", listing only the
/// eigenvalues that break the rule, and saying the margin when one of them has `Re λ < 0`.
pub fn check_stable(eigs: &[Complex<f64>], what: &str) -> Result<(), ControlError> {
    let max_norm = eigs.iter().map(|l| l.norm()).fold(0.0, f64::max);
    let margin = STABILITY_MARGIN * (1.0 + max_norm);
    let bad: Vec<Complex<f64>> = eigs.iter().copied().filter(|l| l.re >= -margin).collect();
    if bad.is_empty() {
        return Ok(());
    }
    let rule = if bad.iter().all(|l| l.re >= 0.0) {
        "Re >= 0".to_string()
    } else {
        let max = if max_norm >= 1e4 {
            format!("{max_norm:.3e}")
        } else {
            crate::fmt_sig(max_norm, 4)
        };
        format!(
            "Re λ ≥ −{} = −{}·(1 + max|λ|), max|λ| = {max} (the stability margin: every mode must decay faster than that)",
            crate::fmt_sig(margin, 3),
            crate::fmt_sig(STABILITY_MARGIN, 1),
        )
    };
    Err(ControlError::Unstable(format!(
        "closed loop is unstable with {what}: eigenvalues {} have {rule}; lower the gains (or change their sign)",
        format_eigenvalues(&bad)
    )))
}

pub(super) fn limits_for(mech: &Mechanics, umax: ForceLimit, driven: &[usize]) -> Vec<Option<f64>> {
    (0..mech.actuators.len())
        .map(|j| {
            if !driven.contains(&j) {
                return None;
            }
            match umax {
                ForceLimit::Model => mech
                    .actuator_max
                    .get(j)
                    .copied()
                    .flatten()
                    .filter(|v| *v > 0.0 && v.is_finite()),
                ForceLimit::None => None,
                ForceLimit::Value(v) => Some(v),
            }
        })
        .collect()
}

/// Builds the closed loop of a plant and a controller; refuses unstable loops. Nobody can
/// cancel it (see [`closed_loop_cancellable`]).
pub fn closed_loop<'a>(
    mech: &Mechanics,
    ss: &StateSpace,
    spec: &ControllerSpec,
    road: &'a dyn Fn(f64, &mut DVector<f64>),
) -> Result<ClosedLoop<'a>, ControlError> {
    closed_loop_cancellable(mech, ss, spec, road, &crate::cancel::Token::never())
}

/// [`closed_loop`] whose LQR design (the Riccati solve) stops at `token`
/// ([`ControlError::Cancelled`]).
pub fn closed_loop_cancellable<'a>(
    mech: &Mechanics,
    ss: &StateSpace,
    spec: &ControllerSpec,
    road: &'a dyn Fn(f64, &mut DVector<f64>),
    token: &crate::cancel::Token,
) -> Result<ClosedLoop<'a>, ControlError> {
    let model = mech.model_id.as_str();
    let (n, nr, nin) = (ss.n_states(), ss.n_road, ss.inputs.len());
    let na = nin - nr;
    if na == 0 {
        return Err(no_actuators(model));
    }
    let acts = actuator_names(ss).to_vec();
    let lu = ss.a.clone().lu();
    let br = ss.b.columns(0, nr).into_owned();
    // x_ss(r) = −A⁻¹ B_r r
    let xss = -lu.solve(&br).ok_or_else(|| {
        ControlError::Spec("the passive system matrix A is singular: no static equilibrium".into())
    })?;
    let bu = ss.b.columns(nr, na).into_owned();
    let mut broad = ss.b.clone();
    broad.columns_mut(nr, na).fill(0.0);
    let mut states = ss.states.clone();
    let mut warnings = Vec::new();
    let (a_cl, b_cl, f, g, limits, pid, what) = match &spec.controller {
        Controller::SemiActive(_) => {
            return Err(ControlError::Spec(format!(
                "controller '{}' sets a damper's coefficient: it runs in nonlinear physics \
                 (--physics nonlinear)",
                spec.text
            )))
        }
        Controller::Lqr(l) => {
            let d = lqr(ss, l, model, token)?;
            warnings.extend(d.warnings.iter().cloned());
            let mut f = DMatrix::zeros(na, n);
            f.copy_from(&(-&d.k));
            let mut g = DMatrix::zeros(na, nin);
            g.columns_mut(0, nr).copy_from(&(&d.k * &xss));
            let a_cl = &ss.a + &bu * &f;
            let b_cl = &broad + &bu * &g;
            let limits = limits_for(mech, l.umax, &(0..na).collect::<Vec<_>>());
            (
                a_cl,
                b_cl,
                f,
                g,
                limits,
                None,
                "this LQR design".to_string(),
            )
        }
        Controller::Pid(p) => {
            let act = match &p.actuator {
                Some(a) => acts
                    .iter()
                    .position(|x| x == a)
                    .ok_or_else(|| ControlError::Spec(crate::diag::unknown("actuator", a, &acts, model)))?,
                None if na == 1 => 0,
                None => {
                    return Err(ControlError::Spec(format!(
                        "model '{model}' has {na} actuators ({}); say which one the PID drives with actuator=NAME",
                        acts.join(", ")
                    )))
                }
            };
            let (c, d) = output_row(ss, &p.output, model)?;
            // y_ss(r) = G_dc,r r with G_dc,r = D_r − C A⁻¹ B_r = D_r + C x_ss
            let gdc = d.rows(0, nr).transpose() + c.transpose() * &xss;
            let mut dr = DVector::zeros(nin);
            let mut dy = DVector::zeros(nin);
            for i in 0..nr {
                dr[i] = d[i] - gdc[i];
                dy[i] = d[i];
            }
            let du = d[nr + act];
            let beta = if p.kd != 0.0 { p.kd / p.tf } else { 0.0 };
            let alpha = p.kp + beta;
            let den = 1.0 + alpha * du;
            if den.abs() < 1e-9 {
                return Err(ControlError::Spec(format!(
                    "PID on '{}': the output depends directly on the force and 1 + (kp + kd/tf)·{} = 0: the loop has no solution; change the gains",
                    p.output,
                    crate::fmt_sig(du, 4)
                )));
            }
            let gam = 1.0 / den;
            let mut extra = 0;
            let integ = (p.ki != 0.0).then(|| {
                extra += 1;
                n + extra - 1
            });
            let filt = (p.kd != 0.0).then(|| {
                extra += 1;
                n + extra - 1
            });
            let m = n + extra;
            // u = −Kp e − Ki ξ − β (y − z), e = c x + dr w + du u, y = c x + dy w + du u:
            // u = γ(−α c x − (Kp dr + β dy) w − Ki ξ + β z), α = Kp + β, γ = 1/(1 + α du)
            let mut f = DMatrix::zeros(na, m);
            for i in 0..n {
                f[(act, i)] = -gam * alpha * c[i];
            }
            if let Some(i) = integ {
                f[(act, i)] = -gam * p.ki;
                states.push(format!("∫{} dt", p.output));
            }
            if let Some(i) = filt {
                f[(act, i)] = gam * beta;
                states.push(format!("{}_filtered", p.output));
            }
            let mut g = DMatrix::zeros(na, nin);
            for i in 0..nr {
                g[(act, i)] = -gam * (p.kp * dr[i] + beta * dy[i]);
            }
            // e = E x_aug + H w, y = E x_aug + H_y w (same E: they differ only in the road)
            let mut e_row = f.row(act).transpose() * du;
            for i in 0..n {
                e_row[i] += c[i];
            }
            let h_row = &dr + g.row(act).transpose() * du;
            let hy_row = &dy + g.row(act).transpose() * du;
            let mut a_cl = DMatrix::zeros(m, m);
            a_cl.view_mut((0, 0), (n, n)).copy_from(&ss.a);
            let plant_u = &bu * &f;
            let mut top = a_cl.view_mut((0, 0), (n, m));
            top += &plant_u;
            let mut b_cl = DMatrix::zeros(m, nin);
            b_cl.view_mut((0, 0), (n, nin))
                .copy_from(&(&broad + &bu * &g));
            if let Some(i) = integ {
                a_cl.set_row(i, &e_row.transpose());
                b_cl.set_row(i, &h_row.transpose());
            }
            if let Some(i) = filt {
                let mut r = e_row.clone();
                r[i] -= 1.0;
                a_cl.set_row(i, &(r.transpose() / p.tf));
                b_cl.set_row(i, &(hy_row.transpose() / p.tf));
            }
            let limits = limits_for(mech, p.umax, &[act]);
            let aux = PidAux {
                act,
                c: c.clone(),
                dr,
                dy,
                du,
                ui: -gam * p.ki,
                integ,
                filt,
                tf: p.tf,
            };
            let what = format!(
                "PID kp = {}, ki = {}, kd = {} on '{}'",
                crate::fmt_num(p.kp),
                crate::fmt_num(p.ki),
                crate::fmt_num(p.kd),
                p.output
            );
            (a_cl, b_cl, f, g, limits, Some(aux), what)
        }
    };
    if !a_cl.iter().chain(b_cl.iter()).all(|v| v.is_finite()) {
        return Err(ControlError::Unstable(
            "the closed-loop matrices are not finite; the gains are too large".into(),
        ));
    }
    let eigs = crate::lti::eigenvalues(&a_cl)
        .map_err(|e| ControlError::Unstable(format!("closed-loop eigenvalues: {e}")))?;
    check_stable(&eigs, &what)?;
    if let Some(p) = &pid {
        if p.du != 0.0 {
            warnings.push(format!(
                "the PID output depends directly on the actuator force (feed-through {}); the algebraic loop is solved exactly",
                crate::fmt_sig(p.du, 4)
            ));
        }
    }
    Ok(ClosedLoop {
        a_closed: a_cl.clone(),
        warnings,
        states,
        actuator_names: acts,
        dynamics: ClosedDyn {
            a: ss.a.clone(),
            b: ss.b.clone(),
            a_cl,
            b_cl,
            f,
            g,
            limits,
            pid,
            n,
            nr,
            road,
        },
        n_plant: n,
    })
}
