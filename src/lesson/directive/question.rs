//! `question` directives: prompt, answer expression, tolerance and hints.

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
