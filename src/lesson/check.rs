//! `suspension-lab check DIR`: everything that loading finds (syntax, unknown keys, ids,
//! references, ranges), plus what only running finds: every chart, modes table and comparison
//! runs once at its default slider values, and every question's answer evaluates.

use super::{Block, ChartKind, ChartSpec, DirectiveKind, Pack};
use crate::diag::Diagnostic;
use crate::experiment::Outcome;
use std::path::Path;

/// The result of checking a pack.
#[derive(Debug, Clone)]
pub struct Report {
    /// Lessons that loaded.
    pub lessons: usize,
    /// Errors and warnings, in file order.
    pub diagnostics: Vec<Diagnostic>,
}

impl Report {
    pub fn errors(&self) -> usize {
        self.diagnostics.iter().filter(|d| !d.warning).count()
    }
    pub fn warnings(&self) -> usize {
        self.diagnostics.iter().filter(|d| d.warning).count()
    }
    /// "9 lessons, 0 errors, 1 warning".
    pub fn summary(&self) -> String {
        let plural = |n: usize, w: &str| format!("{n} {w}{}", if n == 1 { "" } else { "s" });
        format!(
            "{}, {}, {}",
            plural(self.lessons, "lesson"),
            plural(self.errors(), "error"),
            plural(self.warnings(), "warning")
        )
    }
    /// 1 when there is an error, else 0 (warnings do not fail).
    pub fn exit_code(&self) -> i32 {
        i32::from(self.errors() > 0)
    }
}

/// Loads and checks a pack directory.
pub fn check_dir(dir: &Path) -> Report {
    let (pack, mut diagnostics) = Pack::load_with_diagnostics(dir);
    diagnostics.extend(check_pack(&pack));
    finish(pack.lessons.len(), diagnostics)
}

/// Loads and checks the built-in pack.
pub fn check_builtin() -> Report {
    let (pack, mut diagnostics) = Pack::builtin_with_diagnostics();
    diagnostics.extend(check_pack(&pack));
    finish(pack.lessons.len(), diagnostics)
}

fn finish(lessons: usize, mut diagnostics: Vec<Diagnostic>) -> Report {
    let mut files: Vec<String> = Vec::new();
    for d in &diagnostics {
        if !files.contains(&d.file) {
            files.push(d.file.clone());
        }
    }
    diagnostics.sort_by_key(|d| (files.iter().position(|f| *f == d.file), d.line, d.col));
    diagnostics.dedup();
    Report {
        lessons,
        diagnostics,
    }
}

fn at(file: &str, line: usize, message: String, warning: bool) -> Diagnostic {
    Diagnostic {
        file: file.to_string(),
        line,
        col: 1,
        message,
        warning,
    }
}

/// What only running finds, for a loaded pack: experiments that fail, diverge or give
/// non-finite values; answers that do not evaluate; lessons without questions (a warning).
pub fn check_pack(pack: &Pack) -> Vec<Diagnostic> {
    let mut out = Vec::new();
    for lesson in &pack.lessons {
        let file = pack.file_name(lesson);
        if lesson.questions().next().is_none() {
            out.push(at(
                &file,
                1,
                format!("lesson '{}' has no questions", lesson.id),
                true,
            ));
        }
        for step in &lesson.steps {
            for (line, msg) in super::design::page_problems(step) {
                out.push(at(&file, line, msg, false));
            }
            for b in &step.blocks {
                let Block::Directive(d) = b else { continue };
                match &d.kind {
                    DirectiveKind::Question(q) if q.design.is_some() => {}
                    DirectiveKind::Chart(c)
                    | DirectiveKind::Modes(c)
                    | DirectiveKind::Compare(c) => {
                        for (msg, warning) in run_chart(c) {
                            out.push(at(&file, d.line, msg, warning));
                        }
                    }
                    DirectiveKind::Equations(e) => {
                        let r = e
                            .model
                            .params_with(&e.set)
                            .map_err(String::from)
                            .and_then(|p| {
                                crate::mechanics::equations(&e.model, &p, true)
                                    .map_err(|e| e.to_string())
                            });
                        if let Err(m) = r {
                            out.push(at(
                                &file,
                                d.line,
                                format!("the equations of '{}' cannot be derived: {m}", e.model.id),
                                false,
                            ));
                        }
                    }
                    DirectiveKind::Matrix(m) => {
                        let r = m
                            .model
                            .params_with(&m.set)
                            .map_err(String::from)
                            .and_then(|p| {
                                let mut e = crate::experiment::Experiment::new(
                                    m.model.clone(),
                                    crate::experiment::Kind::Modes,
                                );
                                e.params = p;
                                e.system().map(|_| ()).map_err(|e| e.to_string())
                            });
                        if let Err(msg) = r {
                            out.push(at(
                                &file,
                                d.line,
                                format!("the matrices of '{}' cannot be built: {msg}", m.model.id),
                                false,
                            ));
                        }
                    }
                    DirectiveKind::Question(q) => match q.answer_value() {
                        Ok(v) if v.is_finite() => {}
                        Ok(v) => out.push(at(
                            &file,
                            q.answer_line,
                            format!("question '{}': the answer is not finite ({v})", q.id),
                            false,
                        )),
                        Err(e) => out.push(at(
                            &file,
                            q.answer_line,
                            format!(
                                "question '{}': answer '{}' does not evaluate: {e}",
                                q.id, q.answer_text
                            ),
                            false,
                        )),
                    },
                }
            }
        }
    }
    out
}

/// Runs a chart's experiments at the default slider values: (message, is_warning) problems.
fn run_chart(c: &ChartSpec) -> Vec<(String, bool)> {
    let mut out = Vec::new();
    let exps = match c.experiments(&c.default_values()) {
        Ok(e) => e,
        Err(e) => return vec![(format!("'{}' cannot be built: {e}", c.title), false)],
    };
    for (label, mut e) in exps {
        match e.run() {
            Err(err) => out.push((
                format!("'{}' ({label}) does not run: {err}", c.title),
                false,
            )),
            Ok(Outcome::Series(s)) => {
                if let Some(t) = s.diverged_at {
                    let why = s
                        .warnings
                        .iter()
                        .find(|w| w.contains("stability limit"))
                        .map_or(String::new(), |w| format!(" ({w})"));
                    out.push((
                        format!(
                            "'{}' ({label}) diverges at t = {} s at the default slider values{why}",
                            c.title,
                            crate::fmt_sig(t, 3)
                        ),
                        false,
                    ));
                    continue;
                }
                if s.outputs.iter().any(|o| o.2.iter().any(|v| !v.is_finite())) {
                    out.push((
                        format!("'{}' ({label}) gives non-finite values", c.title),
                        false,
                    ));
                }
                for w in s.warnings {
                    out.push((format!("'{}' ({label}): {w}", c.title), true));
                }
            }
            Ok(Outcome::Bode(b)) => {
                if b.magnitude_db
                    .iter()
                    .chain(&b.phase_deg)
                    .any(|v| !v.is_finite())
                {
                    out.push((
                        format!("'{}' gives a non-finite frequency response", c.title),
                        false,
                    ));
                }
            }
            Ok(Outcome::Modes(m)) => {
                if c.kind == ChartKind::Modes && m.undamped.iter().any(|u| !u.freq_hz.is_finite()) {
                    out.push((
                        format!("'{}': a natural frequency is not finite", c.title),
                        false,
                    ));
                }
            }
        }
    }
    out
}
