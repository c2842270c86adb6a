//! Controller specs as written (`pid:output=travel,kd=1400`, `lqr:weights=...,r=...`): the
//! parser, the typed specs with a setter per gain, and their canonical text.

use super::*;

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
    /// A semi-active law on a damper (`skyhook:`, `groundhook:`): nonlinear physics only.
    SemiActive(SemiActiveSpec),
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
            Controller::SemiActive(s) => match s.law {
                SemiActiveLaw::Skyhook { c_sky } => {
                    write!(f, "skyhook:damper={},c_sky={c_sky}", s.damper)
                }
                SemiActiveLaw::Groundhook { c_gnd } => {
                    write!(f, "groundhook:damper={},c_gnd={c_gnd}", s.damper)
                }
            },
        }
    }
}

/// The controller syntax, for `--help` and error messages.
pub const SYNTAX: &str = "pid:output=NAME[,actuator=NAME],kp=N,ki=N,kd=N[,tf=S][,umax=N|none]  or  lqr:weights=NAME:Q;NAME:Q...,r=R|ACT:R;ACT:R...[,umax=N|none]  or  skyhook:damper=ID,c_sky=C  or  groundhook:damper=ID,c_gnd=C";

pub(super) fn number(key: &str, v: &str, text: &str) -> Result<f64, ControlError> {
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

pub(super) fn limit(v: &str, text: &str) -> Result<ForceLimit, ControlError> {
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

/// `NAME:VALUE;NAME:VALUE...` of `key` (`weights` or per-actuator `r`): each name once, each
/// value a finite number >= 0.
pub(super) fn pairs(key: &str, v: &str, text: &str) -> Result<Vec<(String, f64)>, ControlError> {
    let mut out: Vec<(String, f64)> = Vec::new();
    for item in v.split(';').filter(|s| !s.trim().is_empty()) {
        let (name, x) = pair(key, item, text)?;
        if out.iter().any(|(n, _)| *n == name) {
            let what = if key == "weights" {
                format!("weight '{name}'")
            } else {
                format!("{key} of '{name}'")
            };
            return Err(ControlError::Spec(format!(
                "controller '{text}': {what} given twice; give each name once"
            )));
        }
        out.push((name, x));
    }
    Ok(out)
}

/// One `NAME:VALUE` item of [`pairs`].
fn pair(key: &str, item: &str, text: &str) -> Result<(String, f64), ControlError> {
    let (n, x) = item.split_once(':').ok_or_else(|| {
                ControlError::Spec(format!(
                    "controller '{text}': {key} item '{item}' should be NAME:VALUE, e.g. {key}=travel:1000;body_velocity:1000"
                ))
            })?;
    let x = number(&format!("{key} of '{}'", n.trim()), x, text)?;
    if x < 0.0 {
        return Err(ControlError::Spec(format!(
            "controller '{text}': {key} of '{}' is {x}; weights must be >= 0",
            n.trim()
        )));
    }
    Ok((n.trim().to_string(), x))
}

impl ControllerSpec {
    /// Parses `pid:key=value,...`, `lqr:key=value,...`, `skyhook:damper=ID,c_sky=C` or
    /// `groundhook:damper=ID,c_gnd=C` (see [`SYNTAX`]; the semi-active gains in N s/m, finite,
    /// >= 0).
    pub fn parse(text: &str) -> Result<ControllerSpec, ControlError> {
        let t = text.trim();
        let (kind, rest) = t.split_once(':').ok_or_else(|| {
            ControlError::Spec(format!(
                "controller '{t}' should start with 'pid:', 'lqr:', 'skyhook:' or 'groundhook:'; syntax: {SYNTAX}"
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
            kind @ ("skyhook" | "groundhook") => {
                let gain = if kind == "skyhook" { "c_sky" } else { "c_gnd" };
                let known = ["damper", gain];
                let mut damper = None;
                let mut c = None;
                for (k, v) in &kv {
                    match k.as_str() {
                        "damper" if !v.is_empty() => damper = Some(v.clone()),
                        "damper" => {
                            return Err(ControlError::Spec(format!(
                                "controller '{t}': damper= needs the id of a damper"
                            )))
                        }
                        g if g == gain => {
                            let x = number(k, v, t)?;
                            if x < 0.0 {
                                return Err(ControlError::Spec(format!(
                                    "controller '{t}': {gain} must be >= 0 N s/m, got {v}"
                                )));
                            }
                            c = Some(x);
                        }
                        _ => return Err(unknown(k, &known)),
                    }
                }
                let damper = damper.ok_or_else(|| {
                    ControlError::Spec(format!(
                        "controller '{t}': {kind} needs damper=ID (a damper with c_min and c_max)"
                    ))
                })?;
                let c = c.ok_or_else(|| {
                    ControlError::Spec(format!(
                        "controller '{t}': {kind} needs {gain}=C (N s/m, e.g. {gain}=2500)"
                    ))
                })?;
                let law = if kind == "skyhook" {
                    SemiActiveLaw::Skyhook { c_sky: c }
                } else {
                    SemiActiveLaw::Groundhook { c_gnd: c }
                };
                Controller::SemiActive(SemiActiveSpec { damper, law })
            }
            other => {
                return Err(ControlError::Spec(format!(
                    "controller '{t}': unknown kind '{other}'; use pid, lqr, skyhook or groundhook. Syntax: {SYNTAX}"
                )))
            }
        };
        Ok(ControllerSpec {
            text: t.to_string(),
            controller,
        })
    }

    /// A controller built in code, checked as [`ControllerSpec::parse`] checks it (a PID needs
    /// an output, `tf > 0` and a gain that is not 0; an LQR needs a weight), its `text` the
    /// canonical one ([`std::fmt::Display`]).
    pub fn new(controller: Controller) -> Result<ControllerSpec, ControlError> {
        let mut spec = ControllerSpec {
            text: String::new(),
            controller,
        };
        spec.text = spec.to_string();
        match &spec.controller {
            Controller::Pid(p) => p.check(&spec.text)?,
            Controller::Lqr(l) if l.weights.is_empty() => {
                return Err(ControlError::Spec(format!(
                    "controller '{}': lqr needs weights=NAME:Q;..., e.g. weights=travel:1000;body_velocity:1000",
                    spec.text
                )))
            }
            Controller::Lqr(_) => {}
            Controller::SemiActive(_) => {}
        }
        Ok(spec)
    }

    /// PID on `output` (N per unit of it) through `actuator` (default: the model's only one),
    /// with the default filter and the model's force limit.
    pub fn pid(
        output: &str,
        actuator: Option<&str>,
        kp: f64,
        ki: f64,
        kd: f64,
    ) -> Result<ControllerSpec, ControlError> {
        ControllerSpec::new(Controller::Pid(PidSpec {
            output: output.to_string(),
            actuator: actuator.map(str::to_string),
            kp,
            ki,
            kd,
            tf: DEFAULT_TF,
            umax: ForceLimit::Model,
        }))
    }

    /// LQR with `weights` (`(output, Q_ii)`) and `R = r·I`, with the model's force limit.
    pub fn lqr(weights: Vec<(String, f64)>, r: f64) -> Result<ControllerSpec, ControlError> {
        ControllerSpec::new(Controller::Lqr(LqrSpec {
            weights,
            r: RWeight::Scalar(r),
            umax: ForceLimit::Model,
        }))
    }

    /// The value of `key` as written in `text` (`"1400"` for `kd` in `pid:...,kd=1400`), or
    /// `None` when the text does not give it (it then has its default).
    pub fn written(&self, key: &str) -> Option<&str> {
        let (_, rest) = self.text.split_once(':')?;
        rest.split(',')
            .filter_map(|kv| kv.split_once('='))
            .find(|(k, _)| k.trim() == key)
            .map(|(_, v)| v.trim())
    }

    /// The output a PID acts on (`None` for an LQR).
    pub fn output(&self) -> Option<&str> {
        match &self.controller {
            Controller::Pid(p) => Some(&p.output),
            Controller::Lqr(_) | Controller::SemiActive(_) => None,
        }
    }

    /// The numeric keys a gain slider may set on this kind of controller.
    pub fn gain_keys(&self) -> &'static [&'static str] {
        match &self.controller {
            Controller::Pid(_) => &["kp", "ki", "kd", "tf", "umax"],
            Controller::Lqr(_) => &["r", "umax"],
            Controller::SemiActive(SemiActiveSpec {
                law: SemiActiveLaw::Skyhook { .. },
                ..
            }) => &["c_sky"],
            Controller::SemiActive(_) => &["c_gnd"],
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
            (Controller::SemiActive(s), "c_sky" | "c_gnd") => match s.law {
                SemiActiveLaw::Skyhook { c_sky } if key == "c_sky" => Some(c_sky),
                SemiActiveLaw::Groundhook { c_gnd } if key == "c_gnd" => Some(c_gnd),
                _ => None,
            },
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
            (
                Controller::SemiActive(SemiActiveSpec {
                    law: SemiActiveLaw::Skyhook { c_sky },
                    ..
                }),
                "c_sky",
            ) if value >= 0.0 => *c_sky = value,
            (
                Controller::SemiActive(SemiActiveSpec {
                    law: SemiActiveLaw::Groundhook { c_gnd },
                    ..
                }),
                "c_gnd",
            ) if value >= 0.0 => *c_gnd = value,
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
            Controller::SemiActive(SemiActiveSpec {
                law: SemiActiveLaw::Skyhook { .. },
                ..
            }) => "skyhook".into(),
            Controller::SemiActive(_) => "groundhook".into(),
        }
    }
}
