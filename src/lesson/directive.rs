//! Front matter and directive bodies: TOML → typed specs, checked against the models, with
//! every problem reported at its absolute `LINE:COL` in the lesson file.

use super::{
    ChartKind, ChartSpec, DirectiveKind, EquationsSpec, MatrixSpec, Question, Slider, SliderTarget,
    Tolerance, DEFAULT_TOLERANCE, MATRIX_NAMES,
};
use crate::catalog::Catalog;
use crate::control::ControllerSpec;
use crate::diag::{did_you_mean, tidy_toml_message, Diagnostic, Source};
use crate::experiment::{BodeSpec, Simulation};
use crate::model::Model;
use crate::road::RoadSpec;
use crate::solve::Method;
use serde::de::DeserializeOwned;
use serde::Deserialize;
use std::sync::Arc;
use toml::Spanned;

/// Collects diagnostics for one file; offsets are byte offsets into the whole file.
pub(crate) struct Diags<'a> {
    pub src: Source<'a>,
    pub out: &'a mut Vec<Diagnostic>,
}

impl Diags<'_> {
    pub fn error(&mut self, offset: usize, message: impl Into<String>) {
        self.out.push(self.src.error(offset, message));
    }
    pub fn warn(&mut self, offset: usize, message: impl Into<String>) {
        let mut d = self.src.error(offset, message);
        d.warning = true;
        self.out.push(d);
    }
}

pub(crate) use crate::diag::Ordered;

/// Parses a TOML piece (`text` starts at byte `base` of the file): syntax errors, keys not in
/// `allowed` (each one, with a suggestion), then type errors. `None` when it cannot be used.
pub(crate) fn toml_piece<T: DeserializeOwned>(
    text: &str,
    base: usize,
    allowed: &[&str],
    what: &str,
    d: &mut Diags,
) -> Option<T> {
    let table = match toml::de::DeTable::parse(text) {
        Ok(t) => t,
        Err(e) => {
            d.error(
                base + e.span().map_or(0, |s| s.start),
                tidy_toml_message(e.message()),
            );
            return None;
        }
    };
    for (k, _) in table.get_ref().iter() {
        let name: &str = k.get_ref();
        if !allowed.contains(&name) {
            let hint = match did_you_mean(name, allowed) {
                Some(b) => format!(", did you mean '{b}'?"),
                None => format!(" (keys: {})", allowed.join(", ")),
            };
            d.error(
                base + k.span().start,
                format!("unknown key '{name}' in {what}{hint}"),
            );
        }
    }
    match toml::from_str::<T>(text) {
        Ok(v) => Some(v),
        Err(e) => {
            d.error(
                base + e.span().map_or(0, |s| s.start),
                tidy_toml_message(e.message()),
            );
            None
        }
    }
}

// ---------------------------------------------------------------- front matter

pub(crate) const FRONT_KEYS: &[&str] = &["id", "title", "model", "objectives", "minutes"];

#[derive(Debug, Deserialize)]
pub(crate) struct RawFront {
    pub id: Option<Spanned<String>>,
    pub title: Option<Spanned<String>>,
    pub model: Option<Spanned<String>>,
    #[serde(default)]
    pub objectives: Vec<String>,
    pub minutes: Option<Spanned<u32>>,
}

// ---------------------------------------------------------------- directives

/// The directive names (info strings of fenced blocks).
pub(crate) const DIRECTIVES: &[&str] = &[
    "chart",
    "bode",
    "equations",
    "matrix",
    "modes",
    "compare",
    "question",
];

const COMMON: &[&str] = &["model", "set"];
const EXPERIMENT: &[&str] = &[
    "road",
    "initial",
    "outputs",
    "method",
    "dt",
    "t_end",
    "controller",
    "from",
    "to",
    "f_min",
    "f_max",
    "points",
];
const QUESTION: &[&str] = &[
    "id",
    "prompt",
    "answer",
    "tolerance",
    "abs_tolerance",
    "unit",
    "hints",
    "explanation",
];

fn allowed_keys(name: &str) -> Vec<&'static str> {
    let mut v: Vec<&'static str> = COMMON.to_vec();
    match name {
        "chart" | "bode" => {
            v.extend(["kind", "title", "sliders"]);
            v.extend(EXPERIMENT);
        }
        "compare" => v.extend([
            "title",
            "road",
            "initial",
            "outputs",
            "method",
            "dt",
            "t_end",
            "controller",
            "sliders",
        ]),
        "modes" => v.extend(["title", "sliders"]),
        "equations" => v.push("form"),
        "matrix" => v.push("show"),
        _ => {
            v.extend(QUESTION);
            v.extend(EXPERIMENT);
        }
    }
    v
}

#[derive(Debug, Default, Deserialize)]
struct RawDirective {
    model: Option<Spanned<String>>,
    set: Option<Ordered<Spanned<f64>>>,
    kind: Option<Spanned<String>>,
    title: Option<String>,
    road: Option<Vec<Spanned<String>>>,
    initial: Option<Ordered<Spanned<f64>>>,
    outputs: Option<Vec<Spanned<String>>>,
    method: Option<Spanned<toml::Value>>,
    dt: Option<Spanned<f64>>,
    t_end: Option<Spanned<f64>>,
    controller: Option<Vec<Spanned<String>>>,
    from: Option<Spanned<String>>,
    to: Option<Spanned<String>>,
    f_min: Option<Spanned<f64>>,
    f_max: Option<Spanned<f64>>,
    points: Option<Spanned<i64>>,
    sliders: Option<Vec<Spanned<toml::Value>>>,
    form: Option<Spanned<String>>,
    show: Option<Vec<Spanned<String>>>,
    id: Option<Spanned<String>>,
    prompt: Option<String>,
    answer: Option<Spanned<toml::Value>>,
    tolerance: Option<Spanned<f64>>,
    abs_tolerance: Option<Spanned<f64>>,
    unit: Option<String>,
    #[serde(default)]
    hints: Vec<String>,
    explanation: Option<String>,
}

/// What a directive needs from its lesson.
pub(crate) struct DirectiveEnv<'a> {
    pub catalog: &'a Catalog,
    /// The lesson's `model`, if it names a known one.
    pub default_model: Option<Arc<Model>>,
}

/// Parses the body of directive `name` (the body starts at byte `base`, the fence at `fence`).
/// `None` when the directive is unusable; every problem is in `d`.
pub(crate) fn parse_directive(
    name: &str,
    body: &str,
    base: usize,
    fence: usize,
    env: &DirectiveEnv,
    d: &mut Diags,
) -> Option<DirectiveKind> {
    let allowed = allowed_keys(name);
    let raw: RawDirective = toml_piece(body, base, &allowed, &format!("a '{name}' directive"), d)?;
    let at = |s: &std::ops::Range<usize>| base + s.start;
    let n_before = d.out.iter().filter(|x| !x.warning).count();
    // model
    let model = match &raw.model {
        Some(m) => match env.catalog.get(m.get_ref()) {
            Some(model) => model,
            None => {
                d.error(at(&m.span()), unknown_model(m.get_ref(), env.catalog));
                return None;
            }
        },
        None => match &env.default_model {
            Some(m) => m.clone(),
            None => {
                d.error(fence, format!("this '{name}' directive has no model: give `model = \"...\"` here or in the lesson's front matter"));
                return None;
            }
        },
    };
    let mut set = Vec::new();
    for (k, v) in raw.set.as_ref().map_or(&[][..], |s| &s.0[..]) {
        match model.param_index(k.get_ref()) {
            None => d.error(at(&k.span()), model.unknown_param(k.get_ref())),
            Some(i) => {
                let p = &model.parameters[i];
                let x = *v.get_ref();
                if x < p.min || x > p.max {
                    d.warn(
                        at(&v.span()),
                        format!(
                            "set {} = {} is outside the parameter's range {} .. {}",
                            p.name,
                            crate::fmt_num(x),
                            crate::fmt_num(p.min),
                            crate::fmt_num(p.max)
                        ),
                    );
                }
                set.push((k.get_ref().clone(), x));
            }
        }
    }
    let kind = match name {
        "equations" => {
            let (symbolic, numeric) =
                match raw.form.as_ref().map(|f| (f.get_ref().as_str(), f.span())) {
                    None | Some(("both", _)) => (true, true),
                    Some(("symbolic", _)) => (true, false),
                    Some(("numeric", _)) => (false, true),
                    Some((other, span)) => {
                        d.error(
                            at(&span),
                            format!("form = '{other}': use \"symbolic\", \"numeric\" or \"both\""),
                        );
                        (true, true)
                    }
                };
            DirectiveKind::Equations(EquationsSpec {
                model,
                set,
                symbolic,
                numeric,
            })
        }
        "matrix" => {
            let mut show = Vec::new();
            for s in raw.show.as_deref().unwrap_or(&[]) {
                if MATRIX_NAMES.contains(&s.get_ref().as_str()) {
                    show.push(s.get_ref().clone());
                } else {
                    let hint = did_you_mean(s.get_ref(), MATRIX_NAMES)
                        .map_or(String::new(), |b| format!(", did you mean '{b}'?"));
                    d.error(
                        at(&s.span()),
                        format!(
                            "unknown matrix '{}'{hint} (matrices: {})",
                            s.get_ref(),
                            MATRIX_NAMES.join(", ")
                        ),
                    );
                }
            }
            if raw.show.is_none() {
                show = vec!["M".into(), "C".into(), "K".into()];
            }
            DirectiveKind::Matrix(MatrixSpec { model, set, show })
        }
        _ => {
            let chart_kind = match name {
                "modes" => ChartKind::Modes,
                "bode" => ChartKind::Bode,
                "compare" | "question" => ChartKind::Simulate,
                _ => match raw.kind.as_ref().map(|k| (k.get_ref().as_str(), k.span())) {
                    None | Some(("simulate", _)) => ChartKind::Simulate,
                    Some(("bode", _)) => ChartKind::Bode,
                    Some((other, span)) => {
                        let hint = did_you_mean(other, &["simulate", "bode"])
                            .map_or(String::new(), |b| format!(", did you mean '{b}'?"));
                        d.error(
                            at(&span),
                            format!("unknown chart kind '{other}'{hint} (kinds: simulate, bode)"),
                        );
                        ChartKind::Simulate
                    }
                },
            };
            let spec = chart_spec(name, chart_kind, &raw, model, set, base, d);
            if name == "question" {
                DirectiveKind::Question(question(raw, spec, base, fence, d)?)
            } else if name == "compare" {
                if spec.controllers.is_empty() {
                    d.error(fence, "a 'compare' directive needs `controller = [...]` to compare with the passive car");
                }
                DirectiveKind::Compare(spec)
            } else if name == "modes" {
                DirectiveKind::Modes(spec)
            } else {
                DirectiveKind::Chart(spec)
            }
        }
    };
    let n_after = d.out.iter().filter(|x| !x.warning).count();
    (n_after == n_before).then_some(kind)
}

fn unknown_model(id: &str, catalog: &Catalog) -> String {
    let ids: Vec<&str> = catalog.models.iter().map(|m| m.id.as_str()).collect();
    match did_you_mean(id, &ids) {
        Some(b) => format!("unknown model '{id}', did you mean '{b}'?"),
        None => format!("unknown model '{id}' (models: {})", ids.join(", ")),
    }
}

pub(crate) fn unknown_model_message(id: &str, catalog: &Catalog) -> String {
    unknown_model(id, catalog)
}

fn unknown_name(what: &str, name: &str, known: &[String], model: &str) -> String {
    crate::diag::unknown(what, name, known, model)
}

fn positive(v: &Option<Spanned<f64>>, key: &str, default: f64, base: usize, d: &mut Diags) -> f64 {
    match v {
        None => default,
        Some(s) if *s.get_ref() > 0.0 && s.get_ref().is_finite() => *s.get_ref(),
        Some(s) => {
            d.error(
                base + s.span().start,
                format!("{key} must be > 0, got {}", s.get_ref()),
            );
            default
        }
    }
}

fn chart_spec(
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
    let mut controllers = Vec::new();
    for c in raw.controller.as_deref().unwrap_or(&[]) {
        if let Err(e) = ControllerSpec::parse(c.get_ref()) {
            d.error(at(c.span()), format!("controller '{}': {e}", c.get_ref()));
        }
        controllers.push(c.get_ref().clone());
    }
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
    let inputs = model.input_names();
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
    let from = raw
        .from
        .as_ref()
        .and_then(|f| known_name(f, "input", &inputs));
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
    };
    for s in raw.sliders.as_deref().unwrap_or(&[]) {
        if let Some(sl) = slider(name, s, &spec, base, d) {
            if spec.sliders.iter().any(|x| x.target == sl.target) {
                d.error(at(s.span()), format!("two sliders for '{}'", sl.label));
            } else {
                spec.sliders.push(sl);
            }
        }
    }
    spec
}

/// Byte offset of `needle` at or after `from` in `text`, on the same logical value.
fn body_find(text: &str, from: usize, needle: &str) -> Option<usize> {
    text.get(from..)?.find(needle).map(|i| from + i)
}

const GAINS: &[&str] = &["kp", "ki", "kd", "r", "tf", "q"];

fn slider(
    directive: &str,
    s: &Spanned<toml::Value>,
    spec: &ChartSpec,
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
                        "slider range {} .. {} for '{name}' is outside the parameter's bounds {} .. {} in model '{}'",
                        crate::fmt_num(a),
                        crate::fmt_num(b),
                        crate::fmt_num(p.min),
                        crate::fmt_num(p.max),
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
        || spec
            .controllers
            .iter()
            .any(|c| super::controller_key(c, &name).is_some())
    {
        if spec.controllers.is_empty() {
            d.error(
                off,
                format!(
                    "slider '{name}' is a controller gain, but this directive has no `controller`"
                ),
            );
            return None;
        }
        let written = spec
            .controllers
            .iter()
            .find_map(|c| super::controller_key(c, &name));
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
        (
            SliderTarget::Gain(name.clone()),
            name.clone(),
            String::new(),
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
                "slider '{name}' starts at {} which is outside its range {} .. {}; it will start at the nearest end",
                crate::fmt_num(value),
                crate::fmt_num(min),
                crate::fmt_num(max)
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

fn question(
    raw: RawDirective,
    context: ChartSpec,
    base: usize,
    fence: usize,
    d: &mut Diags,
) -> Option<Question> {
    let id = match &raw.id {
        Some(id) if !id.get_ref().trim().is_empty() => id.get_ref().clone(),
        _ => {
            d.error(fence, "a question needs an `id` (progress is stored by it)");
            return None;
        }
    };
    let Some(prompt) = raw.prompt.clone() else {
        d.error(fence, format!("question '{id}' has no `prompt`"));
        return None;
    };
    let Some(ans) = &raw.answer else {
        d.error(fence, format!("question '{id}' has no `answer` (a number or an expression such as \"mode_freq(1)\")"));
        return None;
    };
    let aoff = base + ans.span().start;
    let answer_text = match ans.get_ref() {
        toml::Value::Integer(i) => i.to_string(),
        toml::Value::Float(f) => f.to_string(),
        toml::Value::String(s) => s.clone(),
        other => {
            d.error(
                aoff,
                format!("answer should be a number or an expression string, not {other}"),
            );
            return None;
        }
    };
    let answer = match crate::expr::parse(&answer_text) {
        Ok(e) => e,
        Err(e) => {
            // point into a one-line string: skip the opening quote
            let src = d.src.text.get(aoff..).unwrap_or("");
            let off = if src.starts_with("\"\"\"") || src.starts_with("'''") {
                aoff
            } else {
                aoff + 1 + e.offset
            };
            d.error(off, format!("answer '{answer_text}': {}", e.message));
            return None;
        }
    };
    let tolerance = match (&raw.tolerance, &raw.abs_tolerance) {
        (Some(t), Some(_)) => {
            d.error(
                base + t.span().start,
                "give either `tolerance` (relative) or `abs_tolerance`, not both",
            );
            return None;
        }
        (Some(t), None) if *t.get_ref() > 0.0 && *t.get_ref() < 1.0 => {
            Tolerance::Relative(*t.get_ref())
        }
        (Some(t), None) => {
            d.error(
                base + t.span().start,
                format!(
                    "tolerance is relative and must be in (0, 1), got {}",
                    t.get_ref()
                ),
            );
            return None;
        }
        (None, Some(a)) if *a.get_ref() > 0.0 => Tolerance::Absolute(*a.get_ref()),
        (None, Some(a)) => {
            d.error(
                base + a.span().start,
                format!("abs_tolerance must be > 0, got {}", a.get_ref()),
            );
            return None;
        }
        (None, None) => Tolerance::Relative(DEFAULT_TOLERANCE),
    };
    Some(Question {
        id,
        prompt,
        answer_text,
        answer,
        tolerance,
        unit: raw.unit.unwrap_or_default(),
        hints: raw.hints,
        explanation: raw.explanation.unwrap_or_default(),
        context,
        answer_line: d
            .src
            .line_col(key_offset(
                d.src.text.get(base..).unwrap_or(""),
                base,
                "answer",
            ))
            .0,
    })
}

/// The byte offset of a question's `answer` value in its directive body, for messages.
pub(crate) fn key_offset(body: &str, base: usize, key: &str) -> usize {
    let mut off = 0;
    for line in body.split_inclusive('\n') {
        let t = line.trim_start();
        if t.starts_with(key) && t[key.len()..].trim_start().starts_with('=') {
            return base + off + (line.len() - t.len());
        }
        off += line.len();
    }
    base
}
