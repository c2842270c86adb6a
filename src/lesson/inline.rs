//! Computed numbers in lesson prose, so that a number a lesson states is the number the lab
//! computes: `{{ EXPR [with NAME = VALUE, ...] [as FORMAT] }}`.
//!
//! `EXPR` is an answer expression (the functions of `docs/lesson-format.md`), evaluated once
//! when the pack loads, on the experiment of the nearest directive before it on the same page
//! (chart, compare, modes or question; else the first one after it; else the lesson's model),
//! with the extra parameter overrides of `with` (also `dt`, `t_end`, `method = NAME` and the
//! controllers' keys, e.g. `r` or `kp`, as a gain slider changes them).
//! `with controller = N` picks the directive's
//! N-th controller (0: the passive car); `change EXPR` is the relative change of EXPR with the
//! controller against the passive car, (x_ctrl − x_passive) / |x_passive|. `FORMAT` is `%`
//! (the value × 100, two significant digits, then " %") or a number of significant digits
//! (default 3).

use super::answer;
use super::directive::Diags;
use super::ChartSpec;
use crate::expr;

/// Expands every `{{ ... }}` of `text` (which starts at byte `base` of the lesson file).
/// A value that cannot be computed is an error at its position and shows as `?`.
pub(crate) fn expand(text: &str, base: usize, spec: Option<&ChartSpec>, d: &mut Diags) -> String {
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
        match value(inner, spec) {
            Ok(s) => out.push_str(&s),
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

/// The formatted value of one `EXPR [with ...] [as FORMAT]`.
fn value(inner: &str, spec: Option<&ChartSpec>) -> Result<String, String> {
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
    let with_controller = |spec: &ChartSpec, n: usize| {
        let mut s = spec.clone();
        s.controllers = match n {
            0 => Vec::new(),
            n => vec![spec.controllers[n - 1].clone()],
        };
        s
    };
    let v = if change {
        if spec.controllers.is_empty() {
            return Err("`change` needs a directive with a controller".into());
        }
        let n = controller.unwrap_or(1).max(1);
        let active = answer::evaluate(&e, &with_controller(&spec, n))?;
        let passive = answer::evaluate(&e, &with_controller(&spec, 0))?;
        if passive == 0.0 {
            return Err("`change`: the passive value is 0".into());
        }
        (active - passive) / passive.abs()
    } else {
        match controller {
            Some(n) => answer::evaluate(&e, &with_controller(&spec, n))?,
            None => answer::evaluate(&e, &spec)?,
        }
    };
    if !v.is_finite() {
        return Err(format!("the value is {v}"));
    }
    let sign = if change && v > 0.0 { "+" } else { "" };
    Ok(match format {
        "" => format!("{sign}{}", sig_round(v, 3)),
        "%" => format!("{sign}{} %", sig_round(100.0 * v, 2)),
        n => match n.parse::<usize>() {
            Ok(sig @ 1..=8) => format!("{sign}{}", sig_round(v, sig)),
            _ => {
                return Err(format!(
                    "unknown format '{n}' (use `as %` or `as N`, N significant digits 1..8)"
                ))
            }
        },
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
