//! Question answers: a number or an expression evaluated on the question's model, overrides
//! and experiment (see the table of functions in `docs/lesson-format.md`), and grading.

use super::{ChartSpec, Pack, Question, SliderTarget, Tolerance};
use crate::analysis::{FrequencyResponse, Modes};
use crate::experiment::{Experiment, Kind, Outcome, Series};
use crate::expr::{self, Context, Expr};
use crate::solve::{self, Method};
use std::cell::RefCell;

/// The result of grading one attempt.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Grade {
    Correct,
    /// Wrong, and above the answer.
    TooHigh,
    /// Wrong, and below the answer.
    TooLow,
}

impl Grade {
    pub fn is_correct(self) -> bool {
        self == Grade::Correct
    }
}

impl Question {
    /// Grades a student's `input` against the computed `answer` with the question's tolerance.
    pub fn grade(&self, input: f64, answer: f64) -> Grade {
        let ok = match self.tolerance {
            Tolerance::Relative(t) => (input - answer).abs() <= t * answer.abs(),
            Tolerance::Absolute(t) => (input - answer).abs() <= t,
        };
        if ok && input.is_finite() {
            Grade::Correct
        } else if input > answer {
            Grade::TooHigh
        } else {
            Grade::TooLow
        }
    }

    /// The answer evaluated on the question's model and experiment. A design question's
    /// answer is the student's design; its value here is 1 when the pack's reference design
    /// meets the requirements and 0 when it does not (`check` reports which one fails).
    pub fn answer_value(&self) -> Result<f64, String> {
        if let Some(d) = &self.design {
            let v = super::design::judge(self, d, &super::design::reference_values(d));
            return Ok(if v.passed() { 1.0 } else { 0.0 });
        }
        evaluate(&self.answer, &self.context)
    }
}

/// The values a question is evaluated at, beyond its own `set` and controllers: the page's
/// slider values the student sees. Parameter overrides are appended to the question's `set`
/// (so they win over it); gains are set in every controller of the question that has the key.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Values {
    /// `(parameter, value)`, applied after the question's `set`.
    pub params: Vec<(String, f64)>,
    /// `(controller key, value)`: `kp`, `ki`, `kd`, `r`, ...
    pub gains: Vec<(String, f64)>,
}

impl Values {
    /// No values beyond the question's own.
    pub fn none() -> Values {
        Values::default()
    }

    /// True when nothing is overridden.
    pub fn is_empty(&self) -> bool {
        self.params.is_empty() && self.gains.is_empty()
    }
}

impl ChartSpec {
    /// This spec with `values` applied: parameter overrides appended to `set`, gains written
    /// into every controller (a controller without the key gets it, as a gain slider does).
    pub fn at(&self, values: &Values) -> ChartSpec {
        let mut spec = self.clone();
        spec.set.extend(values.params.iter().cloned());
        for c in &mut spec.controllers {
            for (k, v) in &values.gains {
                *c = crate::control::with_key(c, k, *v);
            }
        }
        spec
    }
}

/// Evaluates an answer expression on a chart spec at `values` (see [`Values`]).
pub fn evaluate_at(e: &Expr, spec: &ChartSpec, values: &Values) -> Result<f64, String> {
    evaluate(e, &spec.at(values))
}

impl Question {
    /// The values this question states itself, which the page's sliders snap to when the
    /// question opens: its `set` and the gains written in its first controller.
    pub fn own_values(&self) -> Values {
        let mut v = Values {
            params: self.context.set.clone(),
            gains: Vec::new(),
        };
        // a design question's gains are the student's: the sliders do not snap
        if let Some(c) = self
            .context
            .controllers
            .first()
            .filter(|_| self.design.is_none())
        {
            if let Some((_, rest)) = c.split_once(':') {
                for (k, val) in rest.split(',').filter_map(|kv| kv.split_once('=')) {
                    if let Ok(x) = val.trim().parse::<f64>() {
                        v.gains.push((k.trim().to_string(), x));
                    }
                }
            }
        }
        v
    }

    /// The values to evaluate this question at, given the page's sliders on `model`
    /// (`(target, value)` in slider order): every parameter slider of the question's model
    /// that the question does not state itself, and (for a design question, whose answer is
    /// the student's gains) every gain slider. A question that states its own controller keeps
    /// its gains; the sliders snap to them instead ([`Question::own_values`]).
    pub fn values_on_screen(&self, model: &str, sliders: &[(SliderTarget, f64)]) -> Values {
        let mut v = Values::none();
        if model != self.context.model.id {
            return v;
        }
        let own = self.own_values();
        for (target, x) in sliders {
            match target {
                SliderTarget::Param(p) if !own.params.iter().any(|(k, _)| k == p) => {
                    v.params.push((p.clone(), *x));
                }
                SliderTarget::Gain(g)
                    if self.design.is_some() && !self.context.controllers.is_empty() =>
                {
                    v.gains.push((g.clone(), *x));
                }
                _ => {}
            }
        }
        v
    }

    /// The answer at `values` (see [`Values`]).
    pub fn answer_at(&self, values: &Values) -> Result<f64, String> {
        evaluate_at(&self.answer, &self.context, values)
    }

    /// "c = 2000 N s/m, k = 16 812 N/m": the values an answer was evaluated at, for the
    /// feedback (the question's own values, then the ones taken from the sliders).
    pub fn describe_values(&self, values: &Values) -> String {
        let model = &self.context.model;
        let own = self.own_values();
        let mut seen: Vec<&str> = Vec::new();
        let mut parts = Vec::new();
        for (k, x) in own.params.iter().chain(&values.params).rev() {
            if seen.contains(&k.as_str()) {
                continue;
            }
            seen.push(k);
            let unit = model
                .param_index(k)
                .map(|i| model.parameters[i].unit.clone())
                .unwrap_or_default();
            parts.push(format!("{k} = {}{}", group_digits(*x), spaced(&unit)));
        }
        parts.reverse();
        let out = self
            .context
            .controllers
            .first()
            .map_or("", |c| super::controller_key(c, "output").unwrap_or(""));
        let y_unit = if own.gains.is_empty() && values.gains.is_empty() {
            String::new()
        } else {
            output_unit(model, out)
        };
        let mut gains: Vec<String> = Vec::new();
        let mut gseen: Vec<&str> = Vec::new();
        let g_all: Vec<&(String, f64)> = if self.design.is_some() {
            own.gains.iter().chain(&values.gains).collect()
        } else {
            own.gains.iter().collect()
        };
        for (k, x) in g_all.into_iter().rev() {
            if gseen.contains(&k.as_str()) {
                continue;
            }
            gseen.push(k);
            gains.push(format!(
                "{k} = {}{}",
                group_digits(*x),
                spaced(&gain_unit(k, &y_unit))
            ));
        }
        gains.reverse();
        parts.extend(gains);
        parts.join(", ")
    }
}

impl Question {
    /// Grades `text` as typed by a student at `values` (see [`Values`]): the feedback line
    /// (text, right) and the grade, or only feedback when it is not a number or the answer
    /// cannot be computed. The feedback names the values used and the tolerance.
    pub fn grade_typed(&self, text: &str, values: &Values) -> ((String, bool), Option<Grade>) {
        let Some(v) = parse_input(text) else {
            return (
                (
                    format!("'{}' is not a number; type e.g. 1.2", text.trim()),
                    false,
                ),
                None,
            );
        };
        let answer = match self.answer_at(values) {
            Ok(a) => a,
            Err(e) => {
                return (
                    (format!("this question cannot be graded: {e}"), false),
                    None,
                )
            }
        };
        let grade = self.grade(v, answer);
        let unit = unit_or_dimensionless(&self.unit);
        let tol = match self.tolerance {
            Tolerance::Relative(t) => format!("within {} %", crate::fmt_sig(t * 100.0, 3)),
            Tolerance::Absolute(t) => format!("within {} {}", crate::fmt_sig(t, 3), self.unit),
        };
        let at = self.at_values(values);
        let fb = match grade {
            Grade::Correct => (
                format!("✓ right: {} {unit} ({tol}){at}", crate::fmt_sig(answer, 4)),
                true,
            ),
            Grade::TooHigh | Grade::TooLow => (
                format!(
                    "✗ {} is too {} ({tol} counts){at}; h for a hint, x to see the answer",
                    crate::fmt_num(v),
                    if grade == Grade::TooHigh {
                        "high"
                    } else {
                        "low"
                    }
                ),
                false,
            ),
        };
        (fb, Some(grade))
    }

    /// " at c = 2000 N s/m" (the values an answer was evaluated at), or nothing.
    pub fn at_values(&self, values: &Values) -> String {
        let d = self.describe_values(values);
        if d.is_empty() {
            String::new()
        } else {
            format!(" at {d}")
        }
    }
}

/// A question's unit, or "(dimensionless)" when it has none.
pub fn unit_or_dimensionless(unit: &str) -> &str {
    if unit.is_empty() {
        "(dimensionless)"
    } else {
        unit
    }
}

fn spaced(unit: &str) -> String {
    if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    }
}

/// A number as the lessons print it, five digits and more grouped in thousands by spaces:
/// 206812 → "206 812", 2000 → "2000", 0.4082 → "0.4082" (4 significant digits below 10 000).
pub fn group_digits(x: f64) -> String {
    if x.is_finite() && x.abs() >= 10_000.0 && x.abs() < 1e15 {
        let r = x.round();
        let digits = format!("{}", r.abs() as i64);
        let mut out = String::new();
        for (i, ch) in digits.chars().enumerate() {
            if i > 0 && (digits.len() - i) % 3 == 0 {
                out.push(' ');
            }
            out.push(ch);
        }
        if r < 0.0 {
            format!("-{out}")
        } else {
            out
        }
    } else {
        crate::fmt_sig(x, 4)
    }
}

/// The unit of the output `name` of `model` ("m", "m/s", "rad", ...), from its derived
/// mechanics at the defaults; empty when it cannot be derived.
pub fn output_unit(model: &std::sync::Arc<crate::model::Model>, name: &str) -> String {
    Experiment::new(model.clone(), Kind::Modes)
        .system()
        .ok()
        .and_then(|(mech, _)| {
            mech.outputs
                .iter()
                .find(|o| o.name == name)
                .map(|o| o.unit.clone())
        })
        .unwrap_or_default()
}

/// The unit of a controller gain `key` acting on an output in `y_unit` (the controller's
/// `output=`), for a force actuator: on a displacement in m, kp N/m, ki N/(m·s), kd N·s/m; on
/// a velocity in m/s, kp N·s/m, ki N/m, kd N·s²/m (u = −(kp e + ki ∫e dt + kd de/dt)). Empty
/// when unknown (LQR's `r` is a weight, 1/N²).
pub fn gain_unit(key: &str, y_unit: &str) -> String {
    let (kp, ki, kd) = match y_unit {
        "m" => ("N/m", "N/(m·s)", "N·s/m"),
        "m/s" => ("N·s/m", "N/m", "N·s²/m"),
        "m/s²" | "m/s^2" => ("N·s²/m", "N·s/m", "N·s³/m"),
        "rad" => ("N/rad", "N/(rad·s)", "N·s/rad"),
        _ => ("", "", ""),
    };
    match key {
        "kp" => kp.into(),
        "ki" => ki.into(),
        "kd" => kd.into(),
        "tf" => "s".into(),
        "umax" => "N".into(),
        "r" => "1/N²".into(),
        _ => String::new(),
    }
}

/// A student's typed answer as a number: plain (`0.408`, `2e5`), or grouped the way the lab
/// prints numbers (`206 812`, with spaces, thin or no-break spaces, or `_` between digit
/// groups); a Unicode minus is a minus. `None` when it is not a number.
pub fn parse_input(text: &str) -> Option<f64> {
    let t: String = text
        .trim()
        .chars()
        .filter(|c| !matches!(c, ' ' | '_' | '\u{2009}' | '\u{202f}' | '\u{a0}'))
        .map(|c| if c == '−' { '-' } else { c })
        .collect();
    if t.is_empty() {
        return None;
    }
    t.parse::<f64>().ok().filter(|x| x.is_finite())
}

/// The value of a question's answer. (The question carries its resolved model, so the pack
/// is not consulted; the signature leaves room for pack-wide functions.)
pub fn answer_value(q: &Question, _pack: &Pack) -> Result<f64, String> {
    q.answer_value()
}

/// Evaluates an answer expression on a chart spec (model, `set`, experiment keys).
pub fn evaluate(e: &Expr, spec: &ChartSpec) -> Result<f64, String> {
    let params = spec.model.params_with(&spec.set)?;
    let ctx = AnswerContext {
        spec,
        params,
        modes: RefCell::new(None),
        series: RefCell::new(None),
        bode: RefCell::new(None),
    };
    expr::eval(e, &ctx).map_err(|e| e.message)
}

struct AnswerContext<'a> {
    spec: &'a ChartSpec,
    params: Vec<f64>,
    modes: RefCell<Option<Modes>>,
    series: RefCell<Option<Series>>,
    bode: RefCell<Option<FrequencyResponse>>,
}

impl AnswerContext<'_> {
    fn experiment(&self, kind: Kind) -> Experiment {
        let mut e = Experiment::new(self.spec.model.clone(), kind);
        e.params = self.params.clone();
        e
    }

    fn modes(&self) -> Result<Modes, String> {
        if let Some(m) = self.modes.borrow().as_ref() {
            return Ok(m.clone());
        }
        let Outcome::Modes(m) = self
            .experiment(Kind::Modes)
            .run()
            .map_err(|e| e.to_string())?
        else {
            return Err("internal: modes".into());
        };
        *self.modes.borrow_mut() = Some(m.clone());
        Ok(m)
    }

    fn series(&self) -> Result<Series, String> {
        if let Some(s) = self.series.borrow().as_ref() {
            return Ok(s.clone());
        }
        let s = self.series_by(self.spec.simulation.method, true)?;
        *self.series.borrow_mut() = Some(s.clone());
        Ok(s)
    }

    /// The experiment's time response solved by `method`, with its first controller or
    /// passive (not cached).
    fn series_by(&self, method: Method, controlled: bool) -> Result<Series, String> {
        let mut sim = self.spec.simulation.clone();
        sim.method = method;
        sim.outputs.clear();
        if let Some(c) = self.spec.controllers.first().filter(|_| controlled) {
            sim.controller = Some(
                crate::control::ControllerSpec::parse(c)
                    .map_err(|e| format!("controller '{c}': {e}"))?,
            );
        }
        let Outcome::Series(s) = self
            .experiment(Kind::Simulate(sim))
            .run()
            .map_err(|e| e.to_string())?
        else {
            return Err("internal: simulate".into());
        };
        if let Some(t) = s.diverged_at {
            return Err(format!(
                "the simulation diverged at t = {} s",
                crate::fmt_sig(t, 3)
            ));
        }
        Ok(s)
    }

    fn bode(&self) -> Result<FrequencyResponse, String> {
        if let Some(b) = self.bode.borrow().as_ref() {
            return Ok(b.clone());
        }
        let Outcome::Bode(b) = self
            .experiment(Kind::Bode(self.spec.bode.clone()))
            .run()
            .map_err(|e| e.to_string())?
        else {
            return Err("internal: bode".into());
        };
        *self.bode.borrow_mut() = Some(b.clone());
        Ok(b)
    }

    fn index(&self, name: &str, args: &[Expr], count: usize, what: &str) -> Result<usize, String> {
        let [a] = args else {
            return Err(format!(
                "{name}(n) takes one argument, the {what} number (1 = lowest)"
            ));
        };
        let n = expr::eval(a, self).map_err(|e| e.message)?;
        if n.fract() != 0.0 || n < 1.0 {
            return Err(format!("{name}({n}): n must be a whole number >= 1"));
        }
        let n = n as usize;
        if n > count {
            return Err(format!("{name}({n}): there are only {count} {what}s"));
        }
        Ok(n - 1)
    }

    fn output<'s>(&self, name: &str, args: &[Expr], s: &'s Series) -> Result<&'s [f64], String> {
        let [Expr::Name(out)] = args else {
            return Err(format!(
                "{name}(OUTPUT) takes the name of an output, e.g. {name}(body)"
            ));
        };
        s.output(out).ok_or_else(|| {
            let names: Vec<String> = s.outputs.iter().map(|o| o.0.clone()).collect();
            crate::diag::unknown("output", out, &names, &self.spec.model.id)
        })
    }

    fn limit(&self, name: &str, args: &[Expr], method: Method) -> Result<f64, String> {
        if !args.is_empty() {
            return Err(format!("{name}() takes no arguments"));
        }
        let (_, ss) = self
            .experiment(Kind::Modes)
            .system()
            .map_err(|e| e.to_string())?;
        let eigs = ss.eigenvalues().map_err(|e| e.to_string())?;
        solve::stability_limit(method, &eigs)
            .ok_or_else(|| format!("{name}(): no step is stable (an undamped or unstable mode)"))
    }
}

/// The functions of answer expressions.
pub const FUNCTIONS: &[&str] = &[
    "mode_freq",
    "natural_freq",
    "damped_freq",
    "damping_ratio",
    "peak",
    "rms",
    "final",
    "overshoot",
    "settling_time",
    "max_error",
    "peak_force",
    "rms_force",
    "tyre_load_rms",
    "lift_off",
    "static_value",
    "at_t_end",
    "bode_peak_freq",
    "bode_peak_db",
    "stability_limit_euler",
    "stability_limit_rk4",
];

impl Context for AnswerContext<'_> {
    fn name(&self, name: &str) -> Result<f64, String> {
        if name == "pi" {
            return Ok(std::f64::consts::PI);
        }
        match self.spec.model.param_index(name) {
            Some(i) => Ok(self.params[i]),
            None => Err(self.spec.model.unknown_param(name)),
        }
    }

    fn call(&self, name: &str, args: &[Expr]) -> Result<f64, String> {
        match name {
            "mode_freq" => {
                let m = self.modes()?;
                Ok(m.undamped[self.index(name, args, m.undamped.len(), "undamped mode")?].freq_hz)
            }
            // f_n = |λ|/2π and f_d = Im λ/2π of the n-th damped mode (by |λ|, as --json)
            "natural_freq" => {
                let m = self.modes()?;
                Ok(m.damped[self.index(name, args, m.damped.len(), "damped mode")?].freq_hz)
            }
            "damped_freq" => {
                let m = self.modes()?;
                Ok(m.damped[self.index(name, args, m.damped.len(), "damped mode")?].damped_freq_hz)
            }
            "damping_ratio" => {
                let m = self.modes()?;
                Ok(m.damped[self.index(name, args, m.damped.len(), "damped mode")?].damping_ratio)
            }
            "peak" | "rms" | "final" | "static_value" | "at_t_end" => {
                let s = self.series()?;
                let y = self.output(name, args, &s)?;
                Ok(match name {
                    // peak |y|: the largest excursion either way, not the highest point
                    "peak" => y.iter().fold(0.0f64, |a, v| a.max(v.abs())),
                    "rms" => (y.iter().map(|v| v * v).sum::<f64>() / y.len().max(1) as f64).sqrt(),
                    "at_t_end" => y.last().copied().unwrap_or(0.0),
                    // static_value, and final as its alias: the DC value for the road at t_end
                    _ => {
                        let i = match args {
                            [Expr::Name(out)] => s.outputs.iter().position(|o| &o.0 == out),
                            _ => None,
                        };
                        let m = crate::analysis::metrics(
                            &s.t,
                            y,
                            i.and_then(|i| s.final_values.get(i).copied().flatten()),
                            &s.event,
                        );
                        m.static_value.ok_or_else(|| {
                            format!(
                                "{name}(): no static value on a {} road input, which keeps moving; use at_t_end() for the last sample",
                                s.event.kind
                            )
                        })?
                    }
                })
            }
            "max_error" => {
                // max over the run of |y_method − y_exact| at the same samples
                let s = self.series()?;
                let y = self.output(name, args, &s)?;
                let e = self.series_by(Method::Exact, true)?;
                let ye = self.output(name, args, &e)?;
                Ok(y.iter()
                    .zip(ye)
                    .fold(0.0f64, |a, (p, q)| a.max((p - q).abs())))
            }
            "settling_time" => {
                // 2 % settling, s after the first input event (see `analysis::metrics`)
                let s = self.series()?;
                let y = self.output(name, args, &s)?;
                let i = s.outputs.iter().position(|o| o.2.as_slice() == y);
                let fin = i.and_then(|i| s.final_values.get(i).copied().flatten());
                // with a controller, the passive run's band, as `compare` does
                let band = if self.spec.controllers.is_empty() {
                    None
                } else {
                    let p = self.series_by(self.spec.simulation.method, false)?;
                    let yp = self.output(name, args, &p)?;
                    Some(crate::analysis::metrics(&p.t, yp, fin, &p.event).band)
                };
                match crate::analysis::metrics_in_band(&s.t, y, fin, &s.event, band).settling {
                    crate::analysis::Settling::Settled(t) => Ok(t),
                    crate::analysis::Settling::NotSettled => {
                        Err("settling_time(): the response has not settled by t_end".into())
                    }
                    crate::analysis::Settling::NotApplicable => Err(format!(
                        "settling_time(): no settling time on a {} road",
                        s.event.kind
                    )),
                }
            }
            "peak_force" | "rms_force" => {
                // the actuator force of the controlled run, N (max over actuators)
                if !args.is_empty() {
                    return Err(format!("{name}() takes no arguments"));
                }
                let s = self.series()?;
                if s.forces.is_empty() {
                    return Err(format!(
                        "{name}(): the experiment has no controller (add `controller = [...]`)"
                    ));
                }
                Ok(s.forces.iter().fold(0.0f64, |acc, (_, f)| {
                    let v = if name == "peak_force" {
                        f.iter().fold(0.0f64, |a, v| a.max(v.abs()))
                    } else {
                        (f.iter().map(|v| v * v).sum::<f64>() / f.len().max(1) as f64).sqrt()
                    };
                    acc.max(v)
                }))
            }
            "tyre_load_rms" | "lift_off" => {
                // RMS dynamic tyre load k_t δ + c_t δ', N, and the share of time it exceeds the
                // static wheel load (a fraction), max over tyres, as `compare` reports them
                if !args.is_empty() {
                    return Err(format!("{name}() takes no arguments"));
                }
                let s = self.series()?;
                let (mech, _) = self
                    .experiment(Kind::Modes)
                    .system()
                    .map_err(|e| e.to_string())?;
                let names: Vec<String> = s.outputs.iter().map(|o| o.0.clone()).collect();
                let mut outs = crate::control::compare::metric_outputs(&self.spec.model.id, &names)
                    .map_err(|e| e.to_string())?;
                crate::control::compare::tire_loads(&mech, &mut outs);
                let (rms, _, lift) = crate::scenario::compare::tire_metrics(&s, &outs);
                let v = if name == "tyre_load_rms" {
                    rms
                } else {
                    lift.map(|p| p / 100.0)
                };
                v.ok_or_else(|| {
                    format!("{name}(): no tyre-deflection output of this model is a tyre's")
                })
            }
            "overshoot" => {
                // (max y − static) / |static| for a rise (mirrored for a fall), as a fraction;
                // the static value is the DC response to the final road input
                let s = self.series()?;
                let y = self.output(name, args, &s)?;
                let i = s.outputs.iter().position(|o| o.2.as_slice() == y);
                let fin = i.and_then(|i| s.final_values.get(i).copied().flatten());
                crate::analysis::metrics(&s.t, y, fin, &s.event)
                    .overshoot_pct
                    .map(|p| p / 100.0)
                    .ok_or_else(|| {
                        "overshoot(): no static change to overshoot (a free response, or a \
                         sine, chirp or random road)"
                            .to_string()
                    })
            }
            "bode_peak_freq" | "bode_peak_db" => {
                let b = self.bode()?;
                if b.peaks.is_empty() {
                    return Err(format!(
                        "{name}(): the response {} → {} has no resonance peak in {} .. {} Hz",
                        b.from, b.to, self.spec.bode.f_min, self.spec.bode.f_max
                    ));
                }
                let n = self.index(name, args, b.peaks.len(), "resonance peak")?;
                let p = b.peaks[n];
                if name == "bode_peak_freq" {
                    Ok(p.f_hz)
                } else if p.unbounded {
                    Err(format!(
                        "{name}({}): the peak at {} Hz is unbounded (an undamped mode): it has no dB value",
                        n + 1,
                        crate::fmt_sig(p.f_hz, 4)
                    ))
                } else {
                    Ok(p.magnitude_db)
                }
            }
            "stability_limit_euler" => self.limit(name, args, Method::Euler),
            "stability_limit_rk4" => self.limit(name, args, Method::Rk4),
            _ => {
                let vals: Result<Vec<f64>, String> = args
                    .iter()
                    .map(|a| expr::eval(a, self).map_err(|e| e.message))
                    .collect();
                expr::builtin(name, &vals?).map_err(|e| {
                    if e.starts_with("unknown function") {
                        let mut all: Vec<&str> = FUNCTIONS.to_vec();
                        all.extend([
                            "sqrt", "abs", "min", "max", "exp", "ln", "log10", "sin", "cos",
                        ]);
                        match crate::diag::did_you_mean(name, &all) {
                            Some(b) => format!("unknown function '{name}', did you mean '{b}'?"),
                            None => {
                                format!("unknown function '{name}' (functions: {})", all.join(", "))
                            }
                        }
                    } else {
                        e
                    }
                })
            }
        }
    }
}
