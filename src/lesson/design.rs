//! Design challenges: a question whose answer is the student's own design (the gains on the
//! page's sliders), judged by running the question's experiment at those gains against a list
//! of requirements such as `overshoot(body) < 5 %` and `settling_time(body) < 5 s`.
//!
//! A requirement is `EXPR OP BOUND [UNIT]`: an answer expression (the functions of
//! `docs/lesson-format.md`), `<`, `<=`, `>` or `>=`, a number and an optional unit; the unit
//! `%` divides the bound by 100 and prints the value in per cent (the answer functions return
//! fractions). The pack names a reference design (`reference = { kp = .., ki = .., kd = .. }`)
//! that `check` verifies meets every requirement.

use super::answer::{self, Values};
use super::Question;
use crate::expr::{self, Expr};

/// One requirement of a design challenge.
#[derive(Debug, Clone)]
pub struct Requirement {
    /// As written, e.g. `overshoot(body) < 5 %`.
    pub text: String,
    /// The left-hand side as written (`overshoot(body)`).
    pub what: String,
    pub expr: Expr,
    /// True for `<`/`<=` (an upper bound), false for `>`/`>=`.
    pub below: bool,
    /// The bound in the expression's own unit (5 % is 0.05).
    pub bound: f64,
    /// The unit printed after values (`%` prints 100 × value).
    pub unit: String,
}

/// A design challenge: the requirements and the pack's reference design.
#[derive(Debug, Clone)]
pub struct Design {
    pub requirements: Vec<Requirement>,
    /// Gains of a design that meets every requirement (`check` verifies it).
    pub reference: Vec<(String, f64)>,
}

impl Requirement {
    /// Parses `EXPR OP BOUND [UNIT]`.
    pub fn parse(text: &str) -> Result<Requirement, String> {
        let ops = ["<=", ">=", "<", ">"];
        let Some((pos, op)) = ops
            .iter()
            .filter_map(|op| text.find(op).map(|p| (p, *op)))
            .min_by_key(|(p, op)| (*p, std::cmp::Reverse(op.len())))
        else {
            return Err(format!(
                "requirement '{text}' has no comparison: write e.g. \"overshoot(body) < 5 %\""
            ));
        };
        let what = text[..pos].trim();
        let rest = text[pos + op.len()..].trim();
        let expr = expr::parse(what).map_err(|e| format!("requirement '{text}': {}", e.message))?;
        let split = rest
            .find(|c: char| !(c.is_ascii_digit() || matches!(c, '.' | 'e' | 'E' | '-' | '+')))
            .unwrap_or(rest.len());
        let (num, unit) = rest.split_at(split);
        let num: f64 = num.trim().parse().map_err(|_| {
            format!("requirement '{text}': the bound '{rest}' should be a number and a unit")
        })?;
        let unit = unit.trim().to_string();
        let bound = num / scale(&unit);
        Ok(Requirement {
            text: text.trim().to_string(),
            what: what.to_string(),
            expr,
            below: op.starts_with('<'),
            bound,
            unit,
        })
    }

    /// `value` as the requirement prints it (per cent for `%`).
    pub fn show(&self, value: f64) -> String {
        let (v, u) = if self.unit.is_empty() {
            (value, String::new())
        } else {
            (value * scale(&self.unit), format!(" {}", self.unit))
        };
        format!("{}{u}", crate::fmt_sig(v, 3))
    }
}

/// The factor from the answer functions' SI value to `unit`: `%` 100, `mm` 1000, `cm` 100,
/// anything else 1 (the value is already in that unit: s, N, m/s²).
fn scale(unit: &str) -> f64 {
    match unit {
        "%" | "cm" => 100.0,
        "mm" => 1000.0,
        _ => 1.0,
    }
}

/// How one requirement fared.
#[derive(Debug, Clone, PartialEq)]
pub struct Check {
    pub requirement: String,
    /// The value at the design, or why it cannot be computed (e.g. "not settled"): then the
    /// requirement fails.
    pub value: Result<f64, String>,
    pub passed: bool,
    /// One line for the student: "overshoot(body) = 7.3 %: above 5 % by 2.3 %".
    pub line: String,
}

/// The verdict on a design: every requirement, in order.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    pub checks: Vec<Check>,
}

impl Verdict {
    /// True when every requirement is met.
    pub fn passed(&self) -> bool {
        !self.checks.is_empty() && self.checks.iter().all(|c| c.passed)
    }

    /// The failing requirements' lines, joined; or every line when all pass.
    pub fn summary(&self) -> String {
        let failing: Vec<&str> = self
            .checks
            .iter()
            .filter(|c| !c.passed)
            .map(|c| c.line.as_str())
            .collect();
        if failing.is_empty() {
            self.checks
                .iter()
                .map(|c| c.line.as_str())
                .collect::<Vec<_>>()
                .join("; ")
        } else {
            failing.join("; ")
        }
    }
}

/// Judges `design` on the question's experiment at `values` (the student's gains, and the
/// page's parameters): each requirement's expression evaluated once.
pub fn judge(q: &Question, design: &Design, values: &Values) -> Verdict {
    judge_cancellable(q, design, values, &crate::cancel::Token::never())
}

/// [`judge`] until `token` is cancelled (the TUI's jobs; the verdict is then dropped).
pub fn judge_cancellable(
    q: &Question,
    design: &Design,
    values: &Values,
    token: &crate::cancel::Token,
) -> Verdict {
    let spec = q.context.at(values);
    let checks = design
        .requirements
        .iter()
        .map(|r| {
            let value = spec
                .as_ref()
                .map_err(Clone::clone)
                .and_then(|s| answer::evaluate_cancellable(&r.expr, s, token));
            let (passed, line) = match &value {
                Ok(v) => {
                    let ok = if r.below {
                        *v <= r.bound
                    } else {
                        *v >= r.bound
                    };
                    let line = if ok {
                        format!(
                            "{} = {} (needs {}): met",
                            r.what,
                            r.show(*v),
                            r.show_bound()
                        )
                    } else {
                        format!(
                            "{} = {}: {} {} by {}",
                            r.what,
                            r.show(*v),
                            if r.below { "above" } else { "below" },
                            r.show(r.bound),
                            r.show((v - r.bound).abs())
                        )
                    };
                    (ok, line)
                }
                Err(e) => (false, format!("{}: {e}", r.what)),
            };
            Check {
                requirement: r.text.clone(),
                value,
                passed,
                line,
            }
        })
        .collect();
    Verdict { checks }
}

impl Requirement {
    fn show_bound(&self) -> String {
        format!(
            "{} {}",
            if self.below { "≤" } else { "≥" },
            self.show(self.bound)
        )
    }
}

/// The reference design's values: its gains.
pub fn reference_values(design: &Design) -> Values {
    Values {
        params: Vec::new(),
        gains: design.reference.clone(),
    }
}

/// The feedback line (text, passed) on a judged design: the values it was judged at, then the
/// failing requirements with their values and misses (or every requirement when all pass).
pub fn feedback(q: &Question, verdict: &Verdict, values: &Values) -> (String, bool) {
    let at = q.describe_values(values);
    if verdict.passed() {
        (
            format!(
                "✓ your design meets the specification at {at}: {}",
                verdict.summary()
            ),
            true,
        )
    } else {
        (
            format!(
                "✗ at {at}: {}; move the sliders and press a again",
                verdict.summary()
            ),
            false,
        )
    }
}

/// The values a design was judged at, by name (parameters, then gains), as the progress
/// record keeps them.
pub fn judged_at(values: &Values) -> std::collections::BTreeMap<String, f64> {
    values
        .params
        .iter()
        .chain(&values.gains)
        .map(|(k, v)| (k.clone(), *v))
        .collect()
}

/// The one place a judged design is recorded in a student's progress: every judgement is an
/// attempt (its value the design as "kd = 2500 N·s/m, ..."), and a pass is also a
/// `design_passed` event with the values it was judged at.
pub fn record(
    progress: &mut super::progress::Progress,
    q: &Question,
    lesson: &str,
    verdict: &Verdict,
    values: &Values,
) {
    let grade = if verdict.passed() {
        "design_passed"
    } else {
        "design_failed"
    };
    let typed = q.describe_values(values);
    progress.record_answer(lesson, &q.id, &typed, verdict.passed(), grade);
    if verdict.passed() {
        progress.record_design_passed(lesson, &q.id, judged_at(values));
    }
}

/// What `check` finds on one page about hiding and design questions, as (line, message):
/// a `hides` name that the page does not show, and a reference design that misses its
/// requirements (each failing requirement named, with its value).
pub fn page_problems(step: &super::Step) -> Vec<(usize, String)> {
    use super::{Block, ChartKind, DirectiveKind};
    let mut shown: Vec<String> = Vec::new();
    for b in &step.blocks {
        let Block::Directive(d) = b else { continue };
        match &d.kind {
            DirectiveKind::Matrix(m) => {
                shown.push("matrix".into());
                shown.extend(m.show.iter().cloned());
            }
            DirectiveKind::Equations(_) => shown.push("equations".into()),
            DirectiveKind::Modes(_) => shown.push("modes".into()),
            DirectiveKind::Compare(_) => shown.push("compare".into()),
            DirectiveKind::Chart(c) if c.kind == ChartKind::Bode => shown.push("peaks".into()),
            DirectiveKind::Chart(_) => shown.push("metrics".into()),
            DirectiveKind::Question(_) => {}
        }
    }
    let mut out = Vec::new();
    for b in &step.blocks {
        let Block::Directive(d) = b else { continue };
        let DirectiveKind::Question(q) = &d.kind else {
            continue;
        };
        for h in &q.hides {
            if !shown.contains(h) {
                out.push((
                    d.line,
                    format!(
                        "question '{}' hides '{h}', which its page does not show",
                        q.id
                    ),
                ));
            }
        }
        if let Some(design) = &q.design {
            let v = judge(q, design, &reference_values(design));
            for c in v.checks.iter().filter(|c| !c.passed) {
                out.push((
                    d.line,
                    format!(
                        "design question '{}': the reference design misses '{}': {}",
                        q.id, c.requirement, c.line
                    ),
                ));
            }
        }
    }
    out
}
