//! Front matter and directive bodies: TOML → typed specs, checked against the models, with
//! every problem reported at its absolute `LINE:COL` in the lesson file.

use super::{ChartKind, DirectiveKind, EquationsSpec, MatrixSpec, MATRIX_NAMES};
use crate::catalog::Catalog;
use crate::diag::{did_you_mean, tidy_toml_message, Diagnostic, Source};
use crate::model::Model;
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

mod chart;
mod question;
mod slider;

use chart::chart_spec;
use question::question;

const COMMON: &[&str] = &["model", "set"];
/// Keys of a time run (chart, compare, question).
const RUN: &[&str] = &[
    "road",
    "initial",
    "outputs",
    "method",
    "dt",
    "t_end",
    "controller",
    "physics",
];
/// Keys of a frequency response (bode; also allowed on charts and questions).
const FREQUENCY: &[&str] = &["from", "to", "f_min", "f_max", "points"];
const QUESTION: &[&str] = &[
    "id",
    "prompt",
    "answer",
    "tolerance",
    "abs_tolerance",
    "unit",
    "hints",
    "explanation",
    "hides",
    "design",
    "reference",
];

fn allowed_keys(name: &str) -> Vec<&'static str> {
    let mut v: Vec<&'static str> = COMMON.to_vec();
    match name {
        "chart" | "bode" => {
            v.extend(["kind", "title", "sliders"]);
            v.extend(RUN);
            v.extend(FREQUENCY);
        }
        "compare" => {
            v.push("title");
            v.extend(RUN);
            v.push("sliders");
        }
        "modes" => v.extend(["title", "sliders"]),
        "equations" => v.push("form"),
        "matrix" => v.push("show"),
        _ => {
            v.extend(QUESTION);
            v.extend(RUN);
            v.extend(FREQUENCY);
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
    physics: Option<Spanned<String>>,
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
    hides: Option<Vec<Spanned<String>>>,
    design: Option<Vec<Spanned<String>>>,
    reference: Option<Ordered<Spanned<f64>>>,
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
                if raw.controller.as_deref().is_none_or(<[_]>::is_empty) {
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

/// Byte offset of `needle` at or after `from` in `text`, on the same logical value.
fn body_find(text: &str, from: usize, needle: &str) -> Option<usize> {
    text.get(from..)?.find(needle).map(|i| from + i)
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
