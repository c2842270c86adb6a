//! `chart`, `bode`, `modes` and `compare` directives: the typed [`ChartSpec`] of a directive body.

use super::super::{ChartKind, ChartSpec};
use super::slider::slider;
use super::{body_find, positive, unknown_name, Diags, RawDirective};
use crate::control::ControllerSpec;
use crate::diag::did_you_mean;
use crate::experiment::{BodeSpec, Physics, Simulation};
use crate::model::Model;
use crate::road::RoadSpec;
use crate::solve::Method;
use std::sync::Arc;
use toml::Spanned;

pub(super) fn chart_spec(
    name: &str,
    kind: ChartKind,
    raw: &RawDirective,
    model: Arc<Model>,
    set: Vec<(String, f64)>,
    base: usize,
    d: &mut Diags,
) -> ChartSpec {
    let at = |s: std::ops::Range<usize>| base + s.start;
    let road_ids: Vec<String> = model.roads.iter().map(|r| r.id.clone()).collect();
    let out_names: Vec<String> = model.outputs.iter().map(|o| o.name.clone()).collect();
    let mut roads = Vec::new();
    for r in raw.road.as_deref().unwrap_or(&[]) {
        match RoadSpec::parse(r.get_ref()) {
            Ok(spec) => {
                if let Some(t) = &spec.target {
                    if !road_ids.contains(t) {
                        d.error(
                            at(r.span()),
                            unknown_name("road input", t, &road_ids, &model.id),
                        );
                        continue;
                    }
                }
                roads.push(spec);
            }
            Err(e) => d.error(at(r.span()), format!("road: {e}")),
        }
    }
    let states: Vec<String> = model
        .dofs
        .iter()
        .cloned()
        .chain(model.dofs.iter().map(|x| format!("{x}_velocity")))
        .collect();
    let mut initial = Vec::new();
    for (k, v) in raw.initial.as_ref().map_or(&[][..], |s| &s.0[..]) {
        if states.contains(k.get_ref()) {
            initial.push((k.get_ref().clone(), *v.get_ref()));
        } else {
            d.error(
                at(k.span()),
                unknown_name("DOF", k.get_ref(), &model.dofs, &model.id),
            );
        }
    }
    let mut outputs = Vec::new();
    for o in raw.outputs.as_deref().unwrap_or(&[]) {
        if out_names.contains(o.get_ref()) {
            outputs.push(o.get_ref().clone());
        } else {
            d.error(
                at(o.span()),
                unknown_name("output", o.get_ref(), &out_names, &model.id),
            );
        }
    }
    let mut methods = Vec::new();
    if let Some(m) = &raw.method {
        let names: Vec<(String, usize)> = match m.get_ref() {
            toml::Value::String(s) => vec![(s.clone(), m.span().start)],
            toml::Value::Array(a) => a
                .iter()
                .map(|v| {
                    (
                        v.as_str().map_or_else(|| v.to_string(), str::to_string),
                        m.span().start,
                    )
                })
                .collect(),
            other => vec![(other.to_string(), m.span().start)],
        };
        for (n, off) in names {
            match Method::parse(&n) {
                Some(x) => methods.push(x),
                None => {
                    let all = ["exact", "rk45", "rk4", "euler"];
                    let hint = did_you_mean(&n, &all)
                        .map_or(String::new(), |b| format!(", did you mean '{b}'?"));
                    let off = body_find(d.src.text, base + off, &n).unwrap_or(base + off);
                    d.error(
                        off,
                        format!(
                            "unknown method '{n}'{hint} (methods: {})",
                            crate::experiment::method_names()
                        ),
                    );
                }
            }
        }
    }
    if methods.is_empty() {
        methods.push(Method::Exact);
    }
    let dt = positive(&raw.dt, "dt", 1e-3, base, d);
    let t_end = positive(&raw.t_end, "t_end", 5.0, base, d);
    // parsed once, here: an error is at the controller's FILE:LINE:COL (its message names it)
    let written = raw.controller.as_deref().unwrap_or(&[]);
    let mut controllers = Vec::new();
    for c in written {
        match ControllerSpec::parse(c.get_ref()) {
            Ok(spec) => controllers.push(spec),
            Err(e) => d.error(at(c.span()), e.to_string()),
        }
    }
    let broken = controllers.len() < written.len();
    if model.actuators.is_empty() {
        if let Some(c) = raw.controller.as_deref().and_then(|c| c.first()) {
            d.error(
                at(c.span()),
                format!(
                    "model '{}' has no actuator, so it cannot take a controller",
                    model.id
                ),
            );
        }
    }
    let physics = physics(name, kind, raw, &methods, &controllers, base, d);
    let inputs = model.input_names();
    let from = raw.from.as_ref().and_then(|f| {
        if inputs.contains(f.get_ref()) {
            return Some(f.get_ref().clone());
        }
        // list the road inputs (the usual `from`), then the actuators
        let acts: Vec<String> = model.actuators.iter().map(|a| a.id.clone()).collect();
        let close = crate::diag::did_you_mean(
            f.get_ref(),
            &road_ids.iter().map(String::as_str).collect::<Vec<_>>(),
        )
        .map_or(String::new(), |b| format!(", did you mean '{b}'?"));
        d.error(
            at(f.span()),
            format!(
                "unknown input '{}' in model '{}'{close} (road inputs: {}{})",
                f.get_ref(),
                model.id,
                road_ids.join(", "),
                if acts.is_empty() {
                    String::new()
                } else {
                    format!("; actuators: {}", acts.join(", "))
                }
            ),
        );
        None
    });
    // a name that must be one of `known` (an error at its span otherwise)
    let mut known_name = |f: &Spanned<String>, what: &str, known: &[String]| {
        if known.contains(f.get_ref()) {
            Some(f.get_ref().clone())
        } else {
            d.error(
                at(f.span()),
                unknown_name(what, f.get_ref(), known, &model.id),
            );
            None
        }
    };
    let to = raw
        .to
        .as_ref()
        .and_then(|f| known_name(f, "output", &out_names));
    let f_min = positive(&raw.f_min, "f_min", 0.1, base, d);
    let f_max = positive(&raw.f_max, "f_max", 100.0, base, d);
    if f_max <= f_min {
        if let Some(s) = raw.f_max.as_ref().or(raw.f_min.as_ref()) {
            d.error(
                at(s.span()),
                format!("f_max ({f_max}) must be above f_min ({f_min})"),
            );
        }
    }
    let points = match &raw.points {
        None => 400,
        Some(p) if (2..=100_000).contains(p.get_ref()) => *p.get_ref() as usize,
        Some(p) => {
            d.error(
                at(p.span()),
                format!("points must be 2 .. 100000, got {}", p.get_ref()),
            );
            400
        }
    };
    let title = raw.title.clone().unwrap_or_else(|| match kind {
        ChartKind::Modes => format!("Modes of {}", model.title),
        ChartKind::Bode => format!(
            "{}: {} to {}",
            model.title,
            from.clone()
                .unwrap_or_else(|| inputs.first().cloned().unwrap_or_default()),
            to.clone()
                .unwrap_or_else(|| out_names.first().cloned().unwrap_or_default())
        ),
        ChartKind::Simulate => model.title.clone(),
    });
    let mut spec = ChartSpec {
        kind,
        title,
        model: model.clone(),
        set,
        simulation: Simulation {
            roads,
            initial,
            outputs,
            method: methods[0],
            dt,
            t_end,
            controller: None,
            physics: physics[0],
        },
        methods,
        controllers,
        bode: BodeSpec {
            from,
            to,
            f_min,
            f_max,
            points,
        },
        sliders: Vec::new(),
        physics,
    };
    for s in raw.sliders.as_deref().unwrap_or(&[]) {
        if let Some(sl) = slider(name, s, &spec, broken, base, d) {
            if spec.sliders.iter().any(|x| x.target == sl.target) {
                d.error(at(s.span()), format!("two sliders for '{}'", sl.label));
            } else {
                spec.sliders.push(sl);
            }
        }
    }
    spec
}

/// `physics = "linear" | "nonlinear" | "both"` (default linear): the physics of the time
/// responses, one or both overlaid (linear first); a question has one answer, so one physics.
/// Errors: an unknown name; `both` on a question; a nonlinear Bode chart (a frequency
/// response is the linear model's); `exact` with nonlinear physics alone (a matrix
/// exponential solves only the linear model); linear physics with a semi-active controller
/// (it acts on a damper's law, which only nonlinear physics has).
fn physics(
    name: &str,
    kind: ChartKind,
    raw: &RawDirective,
    methods: &[Method],
    controllers: &[ControllerSpec],
    base: usize,
    d: &mut Diags,
) -> Vec<Physics> {
    let semi = controllers
        .iter()
        .any(|c| matches!(c.controller, crate::control::Controller::SemiActive(_)));
    let Some(p) = &raw.physics else {
        // a semi-active law selects nonlinear physics for the whole chart, as on the
        // command line (the passive car then runs nonlinear too)
        return vec![if semi && kind == ChartKind::Simulate {
            Physics::Nonlinear
        } else {
            Physics::Linear
        }];
    };
    let at = base + p.span().start;
    let chosen = match p.get_ref().as_str() {
        "linear" => vec![Physics::Linear],
        "nonlinear" => vec![Physics::Nonlinear],
        "both" if name == "question" => {
            d.error(
                at,
                "physics = 'both': a question has one answer; write physics = \"linear\" or \"nonlinear\" (a chart can overlay both)",
            );
            return vec![Physics::Linear];
        }
        "both" => vec![Physics::Linear, Physics::Nonlinear],
        other => {
            let hint = did_you_mean(other, &["linear", "nonlinear", "both"])
                .map_or(String::new(), |b| format!(", did you mean '{b}'?"));
            d.error(
                at,
                format!("unknown physics '{other}'{hint} (physics: linear, nonlinear, both)"),
            );
            return vec![Physics::Linear];
        }
    };
    if kind == ChartKind::Bode && chosen != [Physics::Linear] {
        d.error(
            at,
            "a Bode chart is the linear model's frequency response: it has no nonlinear physics (use a time chart with physics = \"both\")",
        );
        return vec![Physics::Linear];
    }
    let written_exact = raw.method.is_some() && methods.contains(&Method::Exact);
    if chosen == [Physics::Nonlinear] && written_exact {
        d.error(
            at,
            "method 'exact' solves only the linear model; nonlinear physics runs rk45 (the default when no method is given), rk4 or euler",
        );
    }
    if chosen == [Physics::Linear] {
        if let Some(c) = controllers
            .iter()
            .find(|c| matches!(c.controller, crate::control::Controller::SemiActive(_)))
        {
            d.error(
                at,
                format!(
                    "controller '{}' drives a damper's law, which only nonlinear physics has: write physics = \"nonlinear\" or \"both\", or leave physics out (it then runs nonlinear)",
                    c.text
                ),
            );
        }
    }
    chosen
}
