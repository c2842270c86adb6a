//! Sliders of a directive: a parameter, the time step or a controller gain, with its range.

use super::super::{ChartKind, ChartSpec, Slider, SliderTarget};
use super::{body_find, Diags};
use crate::diag::did_you_mean;
use toml::Spanned;

const GAINS: &[&str] = &["kp", "ki", "kd", "r", "tf", "q"];

pub(super) fn slider(
    directive: &str,
    s: &Spanned<toml::Value>,
    spec: &ChartSpec,
    broken_controller: bool,
    base: usize,
    d: &mut Diags,
) -> Option<Slider> {
    let off = base + s.span().start;
    let (name, min, max, step, label, unit) = match s.get_ref() {
        toml::Value::String(n) => (n.clone(), None, None, None, None, None),
        toml::Value::Table(t) => {
            const KEYS: &[&str] = &["param", "min", "max", "step", "label", "unit"];
            for k in t.keys() {
                if !KEYS.contains(&k.as_str()) {
                    let hint = did_you_mean(k, KEYS)
                        .map_or(String::new(), |b| format!(", did you mean '{b}'?"));
                    let o = body_find(d.src.text, off, k).unwrap_or(off);
                    d.error(
                        o,
                        format!(
                            "unknown key '{k}' in a slider{hint} (keys: {})",
                            KEYS.join(", ")
                        ),
                    );
                    return None;
                }
            }
            let num = |k: &str, d: &mut Diags| -> Option<Option<f64>> {
                match t.get(k) {
                    None => Some(None),
                    Some(toml::Value::Integer(i)) => Some(Some(*i as f64)),
                    Some(toml::Value::Float(f)) => Some(Some(*f)),
                    Some(v) => {
                        d.error(
                            body_find(d.src.text, off, k).unwrap_or(off),
                            format!("slider {k} = {v} should be a number"),
                        );
                        None
                    }
                }
            };
            let Some(param) = t.get("param").and_then(|p| p.as_str()) else {
                d.error(off, "a slider table needs `param = \"NAME\"` (a parameter, \"dt\" or a controller gain)");
                return None;
            };
            let txt = |k: &str| t.get(k).and_then(|v| v.as_str()).map(str::to_string);
            (
                param.to_string(),
                num("min", d)?,
                num("max", d)?,
                num("step", d)?,
                txt("label"),
                txt("unit"),
            )
        }
        other => {
            d.error(off, format!("a slider is a parameter name or a table {{ param = .., min = .., max = .. }}, not {other}"));
            return None;
        }
    };
    let model = &spec.model;
    let (target, p_label, p_unit, lo, hi, p_step, value) = if let Some(i) = model.param_index(&name)
    {
        let p = &model.parameters[i];
        let value = spec
            .set
            .iter()
            .rev()
            .find(|(k, _)| *k == name)
            .map_or(p.value, |(_, v)| *v);
        let sl = (
            SliderTarget::Param(name.clone()),
            p.label.clone(),
            p.unit.clone(),
            p.min,
            p.max,
            p.step,
            value,
        );
        if let (Some(a), Some(b)) = (min.or(Some(p.min)), max.or(Some(p.max))) {
            if a < p.min || b > p.max {
                d.error(
                    off,
                    format!(
                        "slider range {} for '{name}' is outside the parameter's bounds {} in model '{}'",
                        range(a, b),
                        range(p.min, p.max),
                        model.id
                    ),
                );
                return None;
            }
        }
        sl
    } else if name == "dt" {
        if directive != "chart" && directive != "compare" || spec.kind != ChartKind::Simulate {
            d.error(off, "a 'dt' slider only makes sense on a simulate chart");
            return None;
        }
        let dt = spec.simulation.dt;
        (
            SliderTarget::Dt,
            "time step".to_string(),
            "s".to_string(),
            dt / 2.0,
            dt * 10.0,
            dt / 2.0,
            dt,
        )
    } else if GAINS.contains(&name.as_str())
        || spec.controllers.iter().any(|c| c.written(&name).is_some())
    {
        if spec.controllers.is_empty() {
            // a controller that does not parse has its own error
            if !broken_controller {
                d.error(
                    off,
                    format!(
                        "slider '{name}' is a controller gain, but this directive has no `controller`"
                    ),
                );
            }
            return None;
        }
        let written = spec.controllers.iter().find_map(|c| c.written(&name));
        let value = match written.map(|w| w.parse::<f64>()) {
            Some(Ok(v)) => v,
            Some(Err(_)) => {
                d.error(
                    off,
                    format!("the controller's {name} is not a number, so it cannot be a slider"),
                );
                return None;
            }
            None => 0.0,
        };
        let (lo, hi) = match (min, max) {
            (Some(a), Some(b)) => (a, b),
            _ if value > 0.0 => (min.unwrap_or(0.0), max.unwrap_or(2.0 * value)),
            _ => {
                d.error(off, format!("give the gain slider '{name}' a range: {{ param = \"{name}\", min = .., max = .. }}"));
                return None;
            }
        };
        // the unit follows the output the controller acts on: kp in N/m on a travel in m
        let ctl = spec
            .controllers
            .iter()
            .find(|c| c.written(&name).is_some())
            .or(spec.controllers.first());
        let unit = match ctl.map(|c| (c, c.output())) {
            Some((_, Some(out))) => super::super::answer::gain_unit(
                &name,
                &super::super::answer::output_unit(&spec.model, out),
            ),
            Some((c, None)) if c.label() == "lqr" || name == "tf" || name == "umax" => {
                super::super::answer::gain_unit(&name, "")
            }
            _ => String::new(),
        };
        let label = match name.as_str() {
            "kp" => "proportional gain",
            "ki" => "integral gain",
            "kd" => "derivative gain",
            "r" => "force weight R",
            "tf" => "derivative filter",
            "umax" => "force limit",
            other => other,
        };
        (
            SliderTarget::Gain(name.clone()),
            label.to_string(),
            unit,
            lo,
            hi,
            (hi - lo) / 100.0,
            value,
        )
    } else {
        let mut names: Vec<&str> = model.parameters.iter().map(|p| p.name.as_str()).collect();
        names.push("dt");
        let hint =
            did_you_mean(&name, &names).map_or(String::new(), |b| format!(", did you mean '{b}'?"));
        d.error(
            off,
            format!(
                "slider '{name}' is not a parameter of model '{}'{hint} (parameters: {})",
                model.id,
                names.join(", ")
            ),
        );
        return None;
    };
    let min = min.unwrap_or(lo);
    let max = max.unwrap_or(hi);
    let step = step.unwrap_or(p_step);
    if min >= max || min.is_nan() || max.is_nan() {
        d.error(
            off,
            format!("slider '{name}': min ({min}) must be below max ({max})"),
        );
        return None;
    }
    if step <= 0.0 || step.is_nan() {
        d.error(
            off,
            format!("slider '{name}': step must be > 0, got {step}"),
        );
        return None;
    }
    if value < min || value > max {
        d.warn(
            off,
            format!(
                "slider '{name}' starts at {} which is outside its range {}; it will start at the nearest end",
                crate::fmt_num(value),
                range(min, max)
            ),
        );
    }
    Some(Slider {
        target,
        label: label.unwrap_or(p_label),
        unit: unit.unwrap_or(p_unit),
        min,
        max,
        step,
        value: value.clamp(min, max),
    })
}

/// "500 .. 4000", as messages print a range.
fn range(a: f64, b: f64) -> String {
    format!("{} .. {}", crate::fmt_num(a), crate::fmt_num(b))
}
