//! `question` directives: prompt, answer expression, tolerance and hints.

use super::super::design::{Design, Requirement};
use super::super::HIDEABLE;
use super::super::{ChartSpec, Question, Tolerance, DEFAULT_TOLERANCE};
use super::{key_offset, Diags, RawDirective};

pub(super) fn question(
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
    let design = design(&raw, &id, &context, base, fence, d)?;
    let hides = hides(&raw, &context, base, d);
    let no_answer = toml::Spanned::new(0..0, toml::Value::Integer(0));
    let ans = match (&raw.answer, &design) {
        (Some(a), None) => a,
        (None, Some(_)) => &no_answer,
        (Some(a), Some(_)) => {
            d.error(
                base + a.span().start,
                format!("question '{id}' is a design challenge (`design`): its answer is the student's design, so it has no `answer`"),
            );
            return None;
        }
        (None, None) => {
            d.error(fence, format!("question '{id}' has no `answer` (a number or an expression such as \"mode_freq(1)\")"));
            return None;
        }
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
    // computed numbers (`{{ EXPR }}`) in the texts, on the question's own experiment
    let body = d.src.text.get(base..).unwrap_or("").to_string();
    let mut numbers = Vec::new();
    let mut expand = |text: &str, key: &str, d: &mut Diags| {
        if text.contains("{{") {
            let at = key_offset(&body, base, key);
            super::super::inline::expand(text, at, Some(&context), d, &mut numbers)
        } else {
            text.to_string()
        }
    };
    let prompt = expand(&prompt, "prompt", d);
    let hints: Vec<String> = raw.hints.iter().map(|h| expand(h, "hints", d)).collect();
    let explanation = expand(raw.explanation.as_deref().unwrap_or(""), "explanation", d);
    // a design question's "answer" is its specification, as `check --answers` lists it
    let answer_text = match &design {
        Some(d) => {
            let reqs: Vec<&str> = d.requirements.iter().map(|r| r.text.as_str()).collect();
            format!("design: {}", reqs.join("; "))
        }
        None => answer_text,
    };
    Some(Question {
        id,
        prompt,
        answer_text,
        answer,
        tolerance,
        unit: raw.unit.unwrap_or_default(),
        hints,
        explanation,
        context,
        hides,
        design,
        numbers,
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

/// `hides = ["K", "peaks"]`: names from [`HIDEABLE`] or a matrix name.
fn hides(raw: &RawDirective, context: &ChartSpec, base: usize, d: &mut Diags) -> Vec<String> {
    let _ = context;
    let mut out = Vec::new();
    for h in raw.hides.as_deref().unwrap_or(&[]) {
        let name = h.get_ref();
        if HIDEABLE.contains(&name.as_str()) || super::super::MATRIX_NAMES.contains(&name.as_str())
        {
            out.push(name.clone());
        } else {
            let mut all: Vec<&str> = HIDEABLE.to_vec();
            all.extend(super::super::MATRIX_NAMES);
            let hint = crate::diag::did_you_mean(name, &all)
                .map_or(String::new(), |b| format!(", did you mean '{b}'?"));
            d.error(
                base + h.span().start,
                format!(
                    "hides = '{name}': not something a page shows{hint} (hideable: {})",
                    all.join(", ")
                ),
            );
        }
    }
    out
}

/// `design = ["overshoot(body) < 5 %", ...]` with `reference = { kp = .., .. }`: a design
/// challenge on the question's controller (which it needs), judged at the page's gains.
fn design(
    raw: &RawDirective,
    id: &str,
    context: &ChartSpec,
    base: usize,
    fence: usize,
    d: &mut Diags,
) -> Option<Option<Design>> {
    let Some(reqs) = &raw.design else {
        if let Some(r) = &raw.reference {
            let off = r.0.first().map_or(fence, |(k, _)| base + k.span().start);
            d.error(
                off,
                format!("question '{id}' has a `reference` design but no `design` requirements"),
            );
            return None;
        }
        return Some(None);
    };
    let mut requirements = Vec::new();
    for r in reqs {
        match Requirement::parse(r.get_ref()) {
            Ok(x) => requirements.push(x),
            Err(e) => d.error(base + r.span().start, e),
        }
    }
    if reqs.is_empty() {
        d.error(
            fence,
            format!("question '{id}': `design` lists no requirement"),
        );
        return None;
    }
    if context.controllers.is_empty() {
        // a controller written but not parsed has its own error
        if raw.controller.as_deref().is_none_or(<[_]>::is_empty) {
            d.error(fence, format!("design question '{id}' needs a `controller` (the structure whose gains the student chooses)"));
        }
        return None;
    }
    let Some(reference) = &raw.reference else {
        d.error(fence, format!("design question '{id}' needs a `reference = {{ kp = .., .. }}`: a design that meets the requirements, which `check` verifies"));
        return None;
    };
    let reference = reference
        .0
        .iter()
        .map(|(k, v)| (k.get_ref().clone(), *v.get_ref()))
        .collect();
    (requirements.len() == reqs.len()).then_some(Some(Design {
        requirements,
        reference,
    }))
}
