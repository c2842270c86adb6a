//! The values a question is evaluated at: its own (`set`, its controller's gains), then the
//! page's sliders; what the feedback says about them; typed input ("206 812") and units.

use super::super::{ChartSpec, Question, SliderTarget, Tolerance};
use super::{evaluate, Grade};
use crate::experiment::{Experiment, Kind};
use crate::expr::Expr;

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
    /// This spec with `values` applied: parameter overrides appended to `set`, each gain set
    /// in every controller that has the key (as a gain slider does); an error when a gain
    /// makes a controller invalid (e.g. every PID gain 0).
    pub fn at(&self, values: &Values) -> Result<ChartSpec, String> {
        let mut spec = self.clone();
        spec.set.extend(values.params.iter().cloned());
        for c in &mut spec.controllers {
            for (k, v) in &values.gains {
                if c.gain_keys().contains(&k.as_str()) {
                    c.set_gain(k, *v).map_err(|e| e.to_string())?;
                }
            }
        }
        Ok(spec)
    }
}

/// Evaluates an answer expression on a chart spec at `values` (see [`Values`]).
pub fn evaluate_at(e: &Expr, spec: &ChartSpec, values: &Values) -> Result<f64, String> {
    evaluate(e, &spec.at(values)?)
}

/// [`evaluate_at`] until `token` is cancelled.
pub fn evaluate_at_cancellable(
    e: &Expr,
    spec: &ChartSpec,
    values: &Values,
    token: &crate::cancel::Token,
) -> Result<f64, String> {
    super::evaluate_cancellable(e, &spec.at(values)?, token)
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
            if let Some((_, rest)) = c.text.split_once(':') {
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

    /// [`Question::answer_at`] until `token` is cancelled (the TUI's jobs).
    pub fn answer_at_cancellable(
        &self,
        values: &Values,
        token: &crate::cancel::Token,
    ) -> Result<f64, String> {
        evaluate_at_cancellable(&self.answer, &self.context, values, token)
    }

    /// "c = 2000 N s/m, k = 16 812 N/m": the values an answer was evaluated at, for the
    /// feedback (the question's own values, then the ones taken from the sliders).
    pub fn describe_values(&self, values: &Values) -> String {
        let own = self.own_values();
        let g_all: Vec<(String, f64)> = if self.design.is_some() {
            own.gains.iter().chain(&values.gains).cloned().collect()
        } else {
            own.gains.clone()
        };
        self.describe_exactly(&Values {
            params: own.params.iter().chain(&values.params).cloned().collect(),
            gains: g_all,
        })
    }

    /// "c = 3000 N s/m, kd = 1400 N s/m": exactly `values` (the last value of a name wins)
    /// with the units of the question's model and controller, in the order first given.
    pub fn describe_exactly(&self, values: &Values) -> String {
        let model = &self.context.model;
        let mut parts = last_of_each(&values.params)
            .into_iter()
            .map(|(k, x)| {
                let unit = model
                    .param_index(k)
                    .map(|i| model.parameters[i].unit.clone())
                    .unwrap_or_default();
                format!("{k} = {}{}", group_digits(x), spaced(&unit))
            })
            .collect::<Vec<_>>();
        if !values.gains.is_empty() {
            let out = self
                .context
                .controllers
                .first()
                .and_then(|c| c.output())
                .unwrap_or("");
            let y_unit = output_unit(model, out);
            parts.extend(last_of_each(&values.gains).into_iter().map(|(k, x)| {
                format!(
                    "{k} = {}{}",
                    group_digits(x),
                    spaced(&gain_unit(k, &y_unit))
                )
            }));
        }
        parts.join(", ")
    }
}

/// The last value of every name of `list`, in the order of each name's last appearance.
fn last_of_each(list: &[(String, f64)]) -> Vec<(&str, f64)> {
    let mut seen: Vec<&str> = Vec::new();
    let mut out = Vec::new();
    for (k, x) in list.iter().rev() {
        if !seen.contains(&k.as_str()) {
            seen.push(k);
            out.push((k.as_str(), *x));
        }
    }
    out.reverse();
    out
}

impl Question {
    /// Grades `text` as typed by a student at `values` (see [`Values`]): the feedback line
    /// (text, right) and the grade, or only feedback when it is not a number or the answer
    /// cannot be computed. The feedback names the values used and the tolerance.
    pub fn grade_typed(&self, text: &str, values: &Values) -> ((String, bool), Option<Grade>) {
        if parse_input(text).is_none() {
            return self.grade_typed_against(text, Err(String::new()), values);
        }
        self.grade_typed_against(text, self.answer_at(values), values)
    }

    /// [`Question::grade_typed`] with the answer at `values` already computed (by a job).
    pub fn grade_typed_against(
        &self,
        text: &str,
        answer: Result<f64, String>,
        values: &Values,
    ) -> ((String, bool), Option<Grade>) {
        let Some(v) = parse_input(text) else {
            return (
                (
                    format!("'{}' is not a number; type e.g. 1.2", text.trim()),
                    false,
                ),
                None,
            );
        };
        let answer = match answer {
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
