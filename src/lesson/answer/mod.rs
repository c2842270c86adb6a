//! Question answers: a number or an expression evaluated on the question's model, overrides
//! and experiment (see the table of functions in `docs/lesson-format.md`), and grading.
//!
//! [`values`]: the values a question is evaluated at (the page's sliders, its own `set`),
//! typed input and units; [`context`]: the answer functions (`mode_freq`, `peak`, ...).

use super::{ChartSpec, Pack, Question, Tolerance};
use crate::cancel::Token;
use crate::expr::{self, Expr};

pub mod contact;
mod context;
mod values;

pub use context::FUNCTIONS;
pub use values::{
    evaluate_at, evaluate_at_cancellable, gain_unit, group_digits, output_unit, parse_input,
    unit_or_dimensionless, Values,
};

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

/// The value of a question's answer. (The question carries its resolved model, so the pack
/// is not consulted; the signature leaves room for pack-wide functions.)
pub fn answer_value(q: &Question, _pack: &Pack) -> Result<f64, String> {
    q.answer_value()
}

/// Evaluates an answer expression on a chart spec (model, `set`, experiment keys).
pub fn evaluate(e: &Expr, spec: &ChartSpec) -> Result<f64, String> {
    evaluate_cancellable(e, spec, &Token::never())
}

/// [`evaluate`] until `token` is cancelled (then an error the caller drops: it judges the
/// token), refusing at once an expression whose work is over [`super::cost::LIMIT`].
pub fn evaluate_cancellable(e: &Expr, spec: &ChartSpec, token: &Token) -> Result<f64, String> {
    super::cost::of(e, spec).within_limit()?;
    let params = spec.model.params_with(&spec.set)?;
    let ctx = context::AnswerContext::new(spec, params, token);
    expr::eval(e, &ctx).map_err(|e| e.message)
}
