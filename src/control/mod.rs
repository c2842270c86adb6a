//! Active suspension control: PID on a named output and LQR with weights on named outputs,
//! closed-loop assembly for every solver, and passive-vs-active comparison metrics.
//!
//! Plant (see [`crate::lti`]): `x' = A x + B_r r + B_u u`, `y = C x + D_r r + D_u u`, `u` the
//! actuator forces in N (`u > 0` pushes the actuator's `from` point up and its `to` point down).
//!
//! Both controllers regulate to the **passive static equilibrium for the current road**, so a
//! road step changes the ride height without the controller fighting it:
//! - PID: `e = y − y_ss(r)`, `y_ss(r) = G_dc,r r` with the passive DC gain
//!   `G_dc,r = D_r − C A⁻¹ B_r`; `u = −(Kp e + Ki ∫e dt + Kd ẏ_f)`, `ẏ_f = (y − z)/tf`,
//!   `z' = (y − z)/tf` (first-order filtered derivative of the **measurement** y,
//!   `D(s) = s/(tf s + 1)`): P and I act on the error, D on y alone, so a road step moves the
//!   set-point without a derivative kick.
//! - LQR: `u = −K (x − x_ss(r))`, `x_ss(r) = −A⁻¹ B_r r`; `K` minimises
//!   `J = ∫ yᵀ Q_y y + uᵀ R u dt` with `y = C_y x + D_yu u` at `r = 0` ([`lqr`]).
//!
//! Positive gains act like extra springs/dampers on the measured output: `u = −Kp·travel` is a
//! spring between body and wheel, `u = −Kp·body_velocity` a skyhook damper, and `Kd` on `body`
//! is the same skyhook damper seen through the derivative filter,
//! `Kd s/(tf s + 1)·body = Kd/(tf s + 1)·body_velocity`. Where the output's rest value moves
//! with the road (`body` after a step), P and I pull towards the new rest value `y_ss(r)`, not
//! towards 0: they are springs to the new ride height, not to the old one.
//!
//! Force limits: each actuator's `max_force` from the model, or `umax=` in the controller
//! (`umax=none` removes it), clamps `u` to `[−umax, umax]`; the PID integrator then stops
//! integrating in the direction that deepens the saturation (clamping anti-windup).

pub mod care;
pub mod compare;

use crate::lti::StateSpace;
use crate::mechanics::Mechanics;
use crate::solve::{Dynamics, Trajectory};
use nalgebra::{Complex, DMatrix, DVector};

/// Default time constant of the PID derivative filter, s: 1 ms puts the filter pole at
/// 1000 rad/s (159 Hz), well above the wheel hop (≈ 10 Hz), and keeps Euler/RK4 at dt = 1 ms
/// inside their stability limits (2 ms and 2.8 ms).
pub const DEFAULT_TF: f64 = 1e-3;

/// Why a controller cannot be built or run; messages are for students.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ControlError {
    /// The controller text or its names are wrong.
    #[error("{0}")]
    Spec(String),
    /// The closed loop is not asymptotically stable.
    #[error("{0}")]
    Unstable(String),
    /// The Riccati equation has no usable solution.
    #[error("LQR: {0}")]
    Riccati(#[from] care::CareError),
}

/// A force limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ForceLimit {
    /// The actuator's `max_force` from the model file (none if the model gives none).
    Model,
    /// No limit (`umax=none`).
    None,
    /// `umax=VALUE`, N, for every actuator the controller drives.
    Value(f64),
}

/// PID on one output driving one actuator.
#[derive(Debug, Clone, PartialEq)]
pub struct PidSpec {
    pub output: String,
    /// Default: the model's only actuator.
    pub actuator: Option<String>,
    /// N per unit of the output.
    pub kp: f64,
    /// N per (unit·s).
    pub ki: f64,
    /// N per (unit/s).
    pub kd: f64,
    /// Derivative filter time constant, s.
    pub tf: f64,
    pub umax: ForceLimit,
}

/// The control weight of an LQR design.
#[derive(Debug, Clone, PartialEq)]
pub enum RWeight {
    /// `R = r·I`, 1/N².
    Scalar(f64),
    /// Per actuator (`r=u_fr:1;u_fl:1;...`); every actuator must be listed.
    PerActuator(Vec<(String, f64)>),
}

/// LQR with weights on named outputs (or states).
#[derive(Debug, Clone, PartialEq)]
pub struct LqrSpec {
    /// `(output, Q_ii)`, Q_ii in 1/unit².
    pub weights: Vec<(String, f64)>,
    pub r: RWeight,
    pub umax: ForceLimit,
}

/// What kind of controller.
#[derive(Debug, Clone, PartialEq)]
pub enum Controller {
    Pid(PidSpec),
    Lqr(LqrSpec),
}

/// A controller as written on the command line.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerSpec {
    pub text: String,
    pub controller: Controller,
}

impl PidSpec {
    /// The checks of a PID beyond its syntax; `text` names the controller in messages.
    fn check(&self, text: &str) -> Result<(), ControlError> {
        let bad = |why: String| Err(ControlError::Spec(format!("controller '{text}': {why}")));
        if self.output.is_empty() {
            return bad("pid needs output=NAME (e.g. output=travel)".into());
        }
        if self.tf <= 0.0 {
            return bad(format!("tf must be > 0 s, got {}", self.tf));
        }
        if self.kp == 0.0 && self.ki == 0.0 && self.kd == 0.0 {
            return bad("all gains are 0; give kp, ki or kd".into());
        }
        Ok(())
    }
}

/// The controller text `kind:key=value,...` with `key` set to `value` (replaced in place, or
/// appended).
pub fn with_key(text: &str, key: &str, value: f64) -> String {
    let (kind, rest) = text.split_once(':').unwrap_or((text, ""));
    let mut found = false;
    let mut parts: Vec<String> = rest
        .split(',')
        .filter(|s| !s.trim().is_empty())
        .map(|kv| match kv.split_once('=') {
            Some((k, _)) if k.trim() == key => {
                found = true;
                format!("{key}={value}")
            }
            _ => kv.trim().to_string(),
        })
        .collect();
    if !found {
        parts.push(format!("{key}={value}"));
    }
    format!("{kind}:{}", parts.join(","))
}

/// The canonical text of a controller: every key of [`SYNTAX`] that differs from its default,
/// numbers as Rust prints them (shortest text that reads back exactly), so
/// `ControllerSpec::parse(&spec.to_string())` gives the same controller.
impl std::fmt::Display for ControllerSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let pairs = |v: &[(String, f64)]| {
            v.iter()
                .map(|(n, x)| format!("{n}:{x}"))
                .collect::<Vec<_>>()
                .join(";")
        };
        let umax = |u: &ForceLimit| match u {
            ForceLimit::Model => String::new(),
            ForceLimit::None => ",umax=none".to_string(),
            ForceLimit::Value(x) => format!(",umax={x}"),
        };
        match &self.controller {
            Controller::Pid(p) => {
                write!(f, "pid:output={}", p.output)?;
                if let Some(a) = &p.actuator {
                    write!(f, ",actuator={a}")?;
                }
                write!(
                    f,
                    ",kp={},ki={},kd={},tf={}{}",
                    p.kp,
                    p.ki,
                    p.kd,
                    p.tf,
                    umax(&p.umax)
                )
            }
            Controller::Lqr(l) => {
                let r = match &l.r {
                    RWeight::Scalar(r) => r.to_string(),
                    RWeight::PerActuator(v) => pairs(v),
                };
                write!(
                    f,
                    "lqr:weights={},r={r}{}",
                    pairs(&l.weights),
                    umax(&l.umax)
                )
            }
        }
    }
}

/// The controller syntax, for `--help` and error messages.
pub const SYNTAX: &str = "pid:output=NAME[,actuator=NAME],kp=N,ki=N,kd=N[,tf=S][,umax=N|none]  or  lqr:weights=NAME:Q;NAME:Q...,r=R|ACT:R;ACT:R...[,umax=N|none]";

fn number(key: &str, v: &str, text: &str) -> Result<f64, ControlError> {
    let x: f64 = v.trim().parse().map_err(|_| {
        ControlError::Spec(format!("controller '{text}': {key}='{v}' is not a number"))
    })?;
    if !x.is_finite() {
        return Err(ControlError::Spec(format!(
            "controller '{text}': {key} must be finite, got {v}"
        )));
    }
    Ok(x)
}

fn limit(v: &str, text: &str) -> Result<ForceLimit, ControlError> {
    match v.trim() {
        "none" | "off" | "inf" => Ok(ForceLimit::None),
        "model" => Ok(ForceLimit::Model),
        s => {
            let x = number("umax", s, text)?;
            if x <= 0.0 {
                return Err(ControlError::Spec(format!(
                    "controller '{text}': umax must be > 0 N, got {s}"
                )));
            }
            Ok(ForceLimit::Value(x))
        }
    }
}

/// `NAME:VALUE;NAME:VALUE`.
fn pairs(key: &str, v: &str, text: &str) -> Result<Vec<(String, f64)>, ControlError> {
    v.split(';')
        .filter(|s| !s.trim().is_empty())
        .map(|item| {
            let (n, x) = item.split_once(':').ok_or_else(|| {
                ControlError::Spec(format!(
                    "controller '{text}': {key} item '{item}' should be NAME:VALUE, e.g. {key}=travel:1000;body_velocity:1000"
                ))
            })?;
            let x = number(&format!("{key} of '{}'", n.trim()), x, text)?;
            if x < 0.0 {
                return Err(ControlError::Spec(format!("controller '{text}': {key} of '{}' is {x}; weights must be >= 0", n.trim())));
            }
            Ok((n.trim().to_string(), x))
        })
        .collect()
}

impl ControllerSpec {
    /// Parses `pid:key=value,...` or `lqr:key=value,...` (see [`SYNTAX`]).
    pub fn parse(text: &str) -> Result<ControllerSpec, ControlError> {
        let t = text.trim();
        let (kind, rest) = t.split_once(':').ok_or_else(|| {
            ControlError::Spec(format!(
                "controller '{t}' should start with 'pid:' or 'lqr:'; syntax: {SYNTAX}"
            ))
        })?;
        let mut kv = Vec::new();
        for item in rest.split(',').filter(|s| !s.trim().is_empty()) {
            let (k, v) = item.split_once('=').ok_or_else(|| {
                ControlError::Spec(format!("controller '{t}': '{item}' should be key=value"))
            })?;
            let k = k.trim().to_string();
            if kv.iter().any(|(kk, _): &(String, String)| *kk == k) {
                return Err(ControlError::Spec(format!(
                    "controller '{t}': key '{k}' given twice"
                )));
            }
            kv.push((k, v.trim().to_string()));
        }
        let unknown = |k: &str, known: &[&str]| {
            let hint = crate::diag::did_you_mean(k, known)
                .map(|b| format!(", did you mean '{b}'?"))
                .unwrap_or_default();
            ControlError::Spec(format!(
                "controller '{t}': unknown key '{k}'{hint} (keys: {})",
                known.join(", ")
            ))
        };
        let controller = match kind.trim() {
            "pid" => {
                let known = ["output", "actuator", "kp", "ki", "kd", "tf", "umax"];
                let mut p = PidSpec {
                    output: String::new(),
                    actuator: None,
                    kp: 0.0,
                    ki: 0.0,
                    kd: 0.0,
                    tf: DEFAULT_TF,
                    umax: ForceLimit::Model,
                };
                for (k, v) in &kv {
                    match k.as_str() {
                        "output" => p.output = v.clone(),
                        "actuator" => p.actuator = Some(v.clone()),
                        "kp" => p.kp = number(k, v, t)?,
                        "ki" => p.ki = number(k, v, t)?,
                        "kd" => p.kd = number(k, v, t)?,
                        "tf" => p.tf = number(k, v, t)?,
                        "umax" => p.umax = limit(v, t)?,
                        _ => return Err(unknown(k, &known)),
                    }
                }
                p.check(t)?;
                Controller::Pid(p)
            }
            "lqr" => {
                let known = ["weights", "r", "umax"];
                let mut weights = None;
                let mut r = None;
                let mut umax = ForceLimit::Model;
                for (k, v) in &kv {
                    match k.as_str() {
                        "weights" => weights = Some(pairs("weights", v, t)?),
                        "r" => {
                            r = Some(if v.contains(':') {
                                RWeight::PerActuator(pairs("r", v, t)?)
                            } else {
                                RWeight::Scalar(number("r", v, t)?)
                            })
                        }
                        "umax" => umax = limit(v, t)?,
                        _ => return Err(unknown(k, &known)),
                    }
                }
                let weights = weights.filter(|w| !w.is_empty()).ok_or_else(|| {
                    ControlError::Spec(format!("controller '{t}': lqr needs weights=NAME:Q;..., e.g. weights=travel:1000;body_velocity:1000"))
                })?;
                let r = r.ok_or_else(|| {
                    ControlError::Spec(format!(
                        "controller '{t}': lqr needs r=R (the weight on the force, 1/N²)"
                    ))
                })?;
                Controller::Lqr(LqrSpec { weights, r, umax })
            }
            other => {
                return Err(ControlError::Spec(format!(
                    "controller '{t}': unknown kind '{other}'; use pid or lqr. Syntax: {SYNTAX}"
                )))
            }
        };
        Ok(ControllerSpec {
            text: t.to_string(),
            controller,
        })
    }

    /// The numeric keys a gain slider may set on this kind of controller.
    pub fn gain_keys(&self) -> &'static [&'static str] {
        match &self.controller {
            Controller::Pid(_) => &["kp", "ki", "kd", "tf", "umax"],
            Controller::Lqr(_) => &["r", "umax"],
        }
    }

    /// The value of a numeric key ([`ControllerSpec::gain_keys`]); `None` for another key, a
    /// per-actuator `r` or a force limit that is not a number.
    pub fn gain(&self, key: &str) -> Option<f64> {
        let value = |u: &ForceLimit| match u {
            ForceLimit::Value(x) => Some(*x),
            _ => None,
        };
        match (&self.controller, key) {
            (Controller::Pid(p), "kp") => Some(p.kp),
            (Controller::Pid(p), "ki") => Some(p.ki),
            (Controller::Pid(p), "kd") => Some(p.kd),
            (Controller::Pid(p), "tf") => Some(p.tf),
            (Controller::Pid(p), "umax") => value(&p.umax),
            (Controller::Lqr(l), "r") => match l.r {
                RWeight::Scalar(r) => Some(r),
                RWeight::PerActuator(_) => None,
            },
            (Controller::Lqr(l), "umax") => value(&l.umax),
            _ => None,
        }
    }

    /// Sets one numeric key (what a gain slider does), checked as [`ControllerSpec::parse`]
    /// checks it; on an error the spec is unchanged. `text` keeps the controller as written
    /// with that key replaced (or appended), so labels and messages read as before; the typed
    /// fields are what runs.
    pub fn set_gain(&mut self, key: &str, value: f64) -> Result<(), ControlError> {
        let text = with_key(&self.text, key, value);
        let bad = |why: &str| ControlError::Spec(format!("controller '{text}': {why}"));
        if !value.is_finite() {
            return Err(bad(&format!("{key} must be finite, got {value}")));
        }
        let limit = || {
            if value > 0.0 {
                Ok(ForceLimit::Value(value))
            } else {
                Err(bad(&format!("umax must be > 0 N, got {value}")))
            }
        };
        let mut controller = self.controller.clone();
        match (&mut controller, key) {
            (Controller::Pid(p), "kp") => p.kp = value,
            (Controller::Pid(p), "ki") => p.ki = value,
            (Controller::Pid(p), "kd") => p.kd = value,
            (Controller::Pid(p), "tf") => p.tf = value,
            (Controller::Pid(p), "umax") => p.umax = limit()?,
            (Controller::Lqr(l), "r") => l.r = RWeight::Scalar(value),
            (Controller::Lqr(l), "umax") => l.umax = limit()?,
            _ => {
                return Err(bad(&format!(
                    "unknown key '{key}' (keys: {})",
                    self.gain_keys().join(", ")
                )))
            }
        }
        if let Controller::Pid(p) = &controller {
            p.check(&text)?;
        }
        self.controller = controller;
        self.text = text;
        Ok(())
    }

    /// A short label for tables ("pid", "lqr").
    pub fn label(&self) -> String {
        match &self.controller {
            Controller::Pid(_) => "pid".into(),
            Controller::Lqr(_) => "lqr".into(),
        }
    }
}

/// An LQR design: gain, Riccati solution and closed-loop eigenvalues.
#[derive(Debug, Clone)]
pub struct LqrDesign {
    pub states: Vec<String>,
    pub actuators: Vec<String>,
    /// `u = −K (x − x_ss)`, actuators × states, N per state unit.
    pub k: DMatrix<f64>,
    pub p: DMatrix<f64>,
    /// `Q_state = C_yᵀ Q_y C_y`, `N = C_yᵀ Q_y D_yu`, `R_total = R + D_yuᵀ Q_y D_yu`.
    pub q_state: DMatrix<f64>,
    pub n_cross: DMatrix<f64>,
    pub r_total: DMatrix<f64>,
    /// Relative Riccati residual (see [`care::Care::residual`]).
    pub riccati_residual: f64,
    pub open_loop_eigenvalues: Vec<Complex<f64>>,
    pub closed_loop_eigenvalues: Vec<Complex<f64>>,
}

fn actuator_names(ss: &StateSpace) -> &[String] {
    &ss.inputs[ss.n_road..]
}

fn no_actuators(ss: &StateSpace, model: &str) -> ControlError {
    let _ = ss;
    ControlError::Spec(format!(
        "model '{model}' has no actuators; a controller needs an [[actuators]] entry in the model file"
    ))
}

/// The rows `(c, d)` of a named output, or of a state (`c` a unit row, `d = 0`).
fn output_row(
    ss: &StateSpace,
    name: &str,
    model: &str,
) -> Result<(DVector<f64>, DVector<f64>), ControlError> {
    if let Some(i) = ss.output_index(name) {
        return Ok((ss.c.row(i).transpose(), ss.d.row(i).transpose()));
    }
    if let Some(i) = ss.states.iter().position(|s| s == name) {
        let mut c = DVector::zeros(ss.n_states());
        c[i] = 1.0;
        return Ok((c, DVector::zeros(ss.inputs.len())));
    }
    let mut known = ss.outputs.clone();
    known.extend(
        ss.states
            .iter()
            .filter(|s| !ss.outputs.contains(s))
            .cloned(),
    );
    Err(ControlError::Spec(crate::diag::unknown(
        "output", name, &known, model,
    )))
}

/// Designs an LQR for the actuators of `ss`: minimises `J = ∫ yᵀQ_y y + uᵀRu dt` with
/// `y = C_y x + D_yu u` (road = 0, coordinates relative to static equilibrium), i.e.
/// `Q = C_yᵀQ_yC_y`, cross term `N = C_yᵀQ_yD_yu`, `R + D_yuᵀQ_yD_yu`; `K = R⁻¹(BᵀP + Nᵀ)`.
pub fn lqr(ss: &StateSpace, spec: &LqrSpec, model: &str) -> Result<LqrDesign, ControlError> {
    let (n, nr) = (ss.n_states(), ss.n_road);
    let acts = actuator_names(ss).to_vec();
    let na = acts.len();
    if na == 0 {
        return Err(no_actuators(ss, model));
    }
    let p = spec.weights.len();
    let mut cy = DMatrix::zeros(p, n);
    let mut dyu = DMatrix::zeros(p, na);
    let mut qy = DMatrix::zeros(p, p);
    for (i, (name, w)) in spec.weights.iter().enumerate() {
        if !(w.is_finite() && *w >= 0.0) {
            return Err(ControlError::Spec(format!(
                "LQR weight of '{name}' is {w}; weights must be finite and >= 0"
            )));
        }
        let (c, d) = output_row(ss, name, model)?;
        cy.set_row(i, &c.transpose());
        for j in 0..na {
            dyu[(i, j)] = d[nr + j];
        }
        qy[(i, i)] = *w;
    }
    let mut r = DMatrix::zeros(na, na);
    match &spec.r {
        RWeight::Scalar(x) => {
            if !(x.is_finite() && *x > 0.0) {
                return Err(ControlError::Spec(format!(
                    "LQR r is {x}; it must be > 0 (the price of force, 1/N²)"
                )));
            }
            r.fill_diagonal(*x);
        }
        RWeight::PerActuator(list) => {
            for (name, x) in list {
                let j = acts.iter().position(|a| a == name).ok_or_else(|| {
                    ControlError::Spec(crate::diag::unknown("actuator", name, &acts, model))
                })?;
                r[(j, j)] = *x;
            }
            if let Some(j) = (0..na).find(|&j| r[(j, j)].is_nan() || r[(j, j)] <= 0.0) {
                return Err(ControlError::Spec(format!(
                    "LQR r: actuator '{}' needs a weight > 0 (list every actuator: {})",
                    acts[j],
                    acts.join(", ")
                )));
            }
        }
    }
    let q_state = cy.transpose() * &qy * &cy;
    let n_cross = cy.transpose() * &qy * &dyu;
    let r_total = &r + dyu.transpose() * &qy * &dyu;
    let bu = ss.b.columns(nr, na).into_owned();
    let sol = care::solve_cross(&ss.a, &bu, &q_state, &r_total, &n_cross)?;
    let open = crate::lti::eigenvalues(&ss.a).map_err(|e| ControlError::Spec(e.to_string()))?;
    Ok(LqrDesign {
        states: ss.states.clone(),
        actuators: acts,
        k: sol.k,
        p: sol.p,
        q_state,
        n_cross,
        r_total,
        riccati_residual: sol.residual,
        open_loop_eigenvalues: open,
        closed_loop_eigenvalues: sol.closed_loop_eigenvalues,
    })
}

/// Extra (controller) states of a PID loop.
#[derive(Debug, Clone)]
struct PidAux {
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
struct ClosedDyn<'a> {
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
        let mut w = DVector::zeros(self.b_cl.ncols());
        (self.road)(t, &mut w);
        if !self.saturating() {
            dx.gemv(1.0, &self.a_cl, x, 0.0);
            dx.gemv(1.0, &self.b_cl, &w, 1.0);
            return;
        }
        let (cmd, u) = self.forces_at(x, &w);
        let mut wu = w.clone();
        for j in 0..u.len() {
            wu[self.nr + j] = u[j];
        }
        let xp = x.rows(0, self.n);
        let plant = &self.a * xp + &self.b * &wu;
        dx.rows_mut(0, self.n).copy_from(&plant);
        if let Some(p) = &self.pid {
            let e = p.c.dot(&xp) + p.dr.dot(&w) + p.du * u[p.act];
            let y = p.c.dot(&xp) + p.dy.dot(&w) + p.du * u[p.act];
            if let Some(i) = p.integ {
                // clamping anti-windup: freeze ξ while saturated and e would deepen it
                let push = p.ui * e;
                let frozen =
                    (cmd[p.act] > u[p.act] && push > 0.0) || (cmd[p.act] < u[p.act] && push < 0.0);
                dx[i] = if frozen { 0.0 } else { e };
            }
            if let Some(i) = p.filt {
                dx[i] = (y - x[i]) / p.tf;
            }
        }
    }
    fn linear(&self) -> Option<(&DMatrix<f64>, &DMatrix<f64>)> {
        Some((&self.a_cl, &self.b_cl))
    }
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

    /// When a force limit is set and the *linear* trajectory `traj` (from the exact solver)
    /// commands more than the limit: a message saying where. The caller re-solves with rk45.
    pub fn limit_exceeded(&self, traj: &Trajectory) -> Option<String> {
        let d = &self.dynamics;
        if !d.saturating() {
            return None;
        }
        for k in 0..traj.t.len() {
            let x = traj.x.column(k).into_owned();
            let w = traj.w.column(k).into_owned();
            let (cmd, u) = d.forces_at(&x, &w);
            if let Some(j) = (0..u.len()).find(|&j| cmd[j] != u[j]) {
                return Some(format!(
                    "actuator '{}' reaches its force limit {} N at t = {} s; the exact solver is linear and cannot clamp the force, so this run uses rk45 on the saturated closed loop",
                    self.actuator_names.get(j).map(String::as_str).unwrap_or("?"),
                    crate::fmt_num(d.limits[j].unwrap_or(0.0)),
                    crate::fmt_sig(traj.t[k], 4)
                ));
            }
        }
        None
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

/// Checks that every eigenvalue has `Re λ < 0` (with a small tolerance relative to the
/// spectrum); otherwise "closed loop is unstable: eigenvalues ...".
pub fn check_stable(eigs: &[Complex<f64>], what: &str) -> Result<(), ControlError> {
    let scale = 1.0 + eigs.iter().map(|l| l.norm()).fold(0.0, f64::max);
    let bad: Vec<Complex<f64>> = eigs
        .iter()
        .copied()
        .filter(|l| l.re >= -1e-9 * scale)
        .collect();
    if bad.is_empty() {
        return Ok(());
    }
    Err(ControlError::Unstable(format!(
        "closed loop is unstable with {what}: eigenvalues {} have Re >= 0; lower the gains (or change their sign)",
        format_eigenvalues(&bad)
    )))
}

fn limits_for(mech: &Mechanics, umax: ForceLimit, driven: &[usize]) -> Vec<Option<f64>> {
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

/// Builds the closed loop of a plant and a controller; refuses unstable loops.
pub fn closed_loop<'a>(
    mech: &Mechanics,
    ss: &StateSpace,
    spec: &ControllerSpec,
    road: &'a dyn Fn(f64, &mut DVector<f64>),
) -> Result<ClosedLoop<'a>, ControlError> {
    let model = mech.model_id.as_str();
    let (n, nr, nin) = (ss.n_states(), ss.n_road, ss.inputs.len());
    let na = nin - nr;
    if na == 0 {
        return Err(no_actuators(ss, model));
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
    let (a_cl, b_cl, f, g, limits, pid, what) = match &spec.controller {
        Controller::Lqr(l) => {
            let d = lqr(ss, l, model)?;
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
    let mut warnings = Vec::new();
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
