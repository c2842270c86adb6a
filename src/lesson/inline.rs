//! Computed numbers in lesson prose, so that a number a lesson states is the number the lab
//! computes: `{{ EXPR [with NAME = VALUE, ...] [as FORMAT] }}`.
//!
//! `EXPR` is an answer expression (the functions of `docs/lesson-format.md`), evaluated once
//! (when its page opens), on the experiment of the nearest directive before it on the same page
//! (chart, compare, modes or question; else the first one after it; else the lesson's model),
//! with the extra parameter overrides of `with` (also `dt`, `t_end`, `method = NAME` and the
//! controllers' keys, e.g. `r` or `kp`, as a gain slider changes them).
//! `with controller = N` picks the directive's
//! N-th controller (0: the passive car); `change EXPR` is the relative change of EXPR with the
//! controller against the passive car, (x_ctrl − x_passive) / |x_passive|. `FORMAT` is `%`
//! (the value × 100, two significant digits, then " %") or a number of significant digits
//! (default 3).
//!
//! Loading a pack only *reads* each `{{ }}` (a mistake in it is an error at its position and
//! shows as `?`): the text keeps a marker in its place ([`marker`]) and the [`Number`] ready
//! to compute. Computing runs an experiment, so the front ends do it off the UI thread (the
//! TUI's jobs show "computing…" until the number arrives) and `check` computes every one; an
//! expression whose work is over [`super::cost::LIMIT`] is refused ([`Number::compute`]).

use super::answer;
use super::directive::Diags;
use super::ChartSpec;
use crate::cancel::Token;
use crate::expr::{self, Expr};

/// Where the `i`-th number of a text goes: a private-use character, `i`, another.
pub fn marker(i: usize) -> String {
    format!("{MARK_OPEN}{i}{MARK_CLOSE}")
}

const MARK_OPEN: char = '\u{E000}';
const MARK_CLOSE: char = '\u{E001}';

/// `text` with each [`marker`] replaced by `value(i)`.
pub fn fill(text: &str, value: impl Fn(usize) -> String) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(open) = rest.find(MARK_OPEN) {
        out.push_str(&rest[..open]);
        let after = &rest[open + MARK_OPEN.len_utf8()..];
        let Some(close) = after.find(MARK_CLOSE) else {
            out.push_str(&rest[open..]);
            return out;
        };
        match after[..close].parse::<usize>() {
            Ok(i) => out.push_str(&value(i)),
            Err(_) => out
                .push_str(&rest[open..open + MARK_OPEN.len_utf8() + close + MARK_CLOSE.len_utf8()]),
        }
        rest = &after[close + MARK_CLOSE.len_utf8()..];
    }
    out.push_str(rest);
    out
}

/// A computed number of a lesson text, read and ready to compute.
#[derive(Debug, Clone)]
pub struct Number {
    /// What is between the braces, as written.
    pub text: String,
    /// Byte offset of its `{{` in the lesson file.
    pub offset: usize,
    plan: Plan,
}

#[derive(Debug, Clone)]
struct Plan {
    expr: Expr,
    spec: ChartSpec,
    controller: Option<usize>,
    change: bool,
    format: String,
}

impl Number {
    /// The number as the text shows it ("0.215", "+12 %"), or why it cannot be computed;
    /// stops early when `token` is cancelled (its error is then meaningless: the caller
    /// judges the token). Refused at once when its work is over the limit.
    pub fn compute(&self, token: &Token) -> Result<String, String> {
        self.cost().within_limit()?;
        compute(&self.plan, token)
    }

    /// The work computing it asks for (a `change` runs the expression twice).
    pub fn cost(&self) -> super::cost::Cost {
        let c = super::cost::of(&self.plan.expr, &self.plan.spec);
        if self.plan.change {
            c.plus(c)
        } else {
            c
        }
    }

    /// The message of a failure to compute it, as `check` prints it.
    pub fn failure(&self, why: &str) -> String {
        format!("computed value `{{{{{}}}}}`: {why}", self.text)
    }
}

/// Reads every `{{ ... }}` of `text` (which starts at byte `base` of the lesson file): each
/// becomes a [`marker`] of the number pushed to `numbers`. A mistake in one is an error at
/// its position and shows as `?`.
pub(crate) fn expand(
    text: &str,
    base: usize,
    spec: Option<&ChartSpec>,
    d: &mut Diags,
    numbers: &mut Vec<Number>,
) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    let mut off = base;
    while let Some(open) = rest.find("{{") {
        out.push_str(&rest[..open]);
        let inner_start = open + 2;
        let Some(close) = rest[inner_start..].find("}}") else {
            d.error(off + open, "`{{` without a closing `}}`");
            out.push_str(&rest[open..]);
            return out;
        };
        let inner = &rest[inner_start..inner_start + close];
        match plan(inner, spec) {
            Ok(plan) => {
                out.push_str(&marker(numbers.len()));
                numbers.push(Number {
                    text: inner.to_string(),
                    offset: off + open,
                    plan,
                });
            }
            Err(e) => {
                d.error(off + open, format!("computed value `{{{{{inner}}}}}`: {e}"));
                out.push('?');
            }
        }
        let consumed = inner_start + close + 2;
        off += consumed;
        rest = &rest[consumed..];
    }
    out.push_str(rest);
    out
}

/// Reads one `EXPR [with ...] [as FORMAT]`: its expression, the spec it runs on, its format.
fn plan(inner: &str, spec: Option<&ChartSpec>) -> Result<Plan, String> {
    let (body, format) = match inner.rsplit_once(" as ") {
        Some((b, f)) => (b, f.trim()),
        None => (inner, ""),
    };
    let (expr_text, with) = match body.split_once(" with ") {
        Some((e, w)) => (e, Some(w)),
        None => (body, None),
    };
    let Some(spec) = spec else {
        return Err("the lesson has no model to compute it on (give the lesson a `model`)".into());
    };
    let mut spec = spec.clone();
    let mut controller: Option<usize> = None;
    for item in with
        .unwrap_or("")
        .split(',')
        .filter(|s| !s.trim().is_empty())
    {
        let Some((name, v)) = item.split_once('=') else {
            return Err(format!("`with {item}`: write NAME = VALUE"));
        };
        let name = name.trim();
        if name == "physics" {
            let p = crate::experiment::Physics::parse(v.trim()).ok_or_else(|| {
                format!(
                    "`with physics = {}`: linear or nonlinear (a number has one value)",
                    v.trim()
                )
            })?;
            spec.simulation.physics = p;
            spec.physics = vec![p];
            continue;
        }
        if name == "method" {
            let m = crate::solve::Method::parse(v.trim()).ok_or_else(|| {
                format!("`with method = {}`: exact, rk45, rk4 or euler", v.trim())
            })?;
            spec.simulation.method = m;
            spec.methods = vec![m];
            continue;
        }
        let v: f64 = v
            .trim()
            .parse()
            .map_err(|_| format!("`with {item}`: '{}' is not a number", v.trim()))?;
        if name == "controller" {
            let n = spec.controllers.len();
            if v.fract() != 0.0 || v < 0.0 || v > n as f64 {
                return Err(format!(
                    "`with controller = {v}`: the directive has {n} controller(s); use 0 (passive) to {n}"
                ));
            }
            controller = Some(v as usize);
            continue;
        }
        if name == "dt" || name == "t_end" {
            if !(v > 0.0 && v.is_finite()) {
                return Err(format!("`with {name} = {v}`: must be > 0"));
            }
            if name == "dt" {
                spec.simulation.dt = v;
            } else {
                spec.simulation.t_end = v;
            }
            continue;
        }
        if spec.model.param_index(name).is_none() {
            // a controller key (`r`, `kp`, ...) of the directive's controllers, as a gain slider
            if spec.controllers.iter().any(|c| c.written(name).is_some()) {
                for c in spec.controllers.iter_mut() {
                    if c.written(name).is_some() {
                        c.set_gain(name, v).map_err(|e| e.to_string())?;
                    }
                }
                continue;
            }
            return Err(spec.model.unknown_param(name));
        }
        spec.set.retain(|(n, _)| n != name);
        spec.set.push((name.to_string(), v));
    }
    let (change, expr_text) = match expr_text.trim().strip_prefix("change ") {
        Some(rest) => (true, rest),
        None => (false, expr_text),
    };
    let e = expr::parse(expr_text.trim()).map_err(|e| e.message)?;
    if change && spec.controllers.is_empty() {
        return Err("`change` needs a directive with a controller".into());
    }
    match format.trim() {
        "" | "%" => {}
        n if matches!(n.parse::<usize>(), Ok(1..=8)) => {}
        n => {
            return Err(format!(
                "unknown format '{n}' (use `as %` or `as N`, N significant digits 1..8)"
            ))
        }
    }
    Ok(Plan {
        expr: e,
        spec,
        controller,
        change,
        format: format.to_string(),
    })
}

/// Computes a read number and formats it.
fn compute(p: &Plan, token: &Token) -> Result<String, String> {
    let (e, spec, change, controller) = (&p.expr, &p.spec, p.change, p.controller);
    let with_controller = |spec: &ChartSpec, n: usize| {
        let mut s = spec.clone();
        s.controllers = match n {
            0 => Vec::new(),
            n => spec.controllers.get(n - 1).cloned().into_iter().collect(),
        };
        s
    };
    let eval = |s: &ChartSpec| answer::evaluate_cancellable(e, s, token);
    let v = if change {
        let n = controller.unwrap_or(1).max(1);
        let active = eval(&with_controller(spec, n))?;
        let passive = eval(&with_controller(spec, 0))?;
        if passive == 0.0 {
            return Err("`change`: the passive value is 0".into());
        }
        (active - passive) / passive.abs()
    } else {
        match controller {
            Some(n) => eval(&with_controller(spec, n))?,
            None => eval(spec)?,
        }
    };
    if !v.is_finite() {
        return Err(format!("the value is {v}"));
    }
    let sign = if change && v > 0.0 { "+" } else { "" };
    Ok(match p.format.as_str() {
        "%" => format!("{sign}{} %", sig_round(100.0 * v, 2)),
        n => {
            let sig = n.parse::<usize>().unwrap_or(3);
            format!("{sign}{}", sig_round(v, sig))
        }
    })
}

/// `v` rounded to `sig` significant digits, also left of the point (2123 → "2100" at 2).
fn sig_round(v: f64, sig: usize) -> String {
    if v == 0.0 || !v.is_finite() {
        return crate::fmt_sig(v, sig);
    }
    let mag = v.abs().log10().floor() as i32;
    let drop = mag + 1 - sig as i32;
    if drop > 0 {
        let scale = 10f64.powi(drop);
        crate::fmt_num((v / scale).round() * scale)
    } else {
        crate::fmt_sig(v, sig)
    }
}
