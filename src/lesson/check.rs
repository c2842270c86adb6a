//! `suspension-lab check DIR`: everything that loading finds (syntax, unknown keys, ids,
//! references, ranges), plus what only running finds: every chart, modes table and comparison
//! runs once at its default slider values, and every question's answer evaluates.

use super::{Block, ChartKind, ChartSpec, DirectiveKind, Pack};
use crate::cancel::{Cancelled, Token};
use crate::diag::Diagnostic;
use crate::experiment::Outcome;
use crate::jobs;
use std::path::Path;

/// The result of checking a pack.
#[derive(Debug, Clone)]
pub struct Report {
    /// Lessons that loaded.
    pub lessons: usize,
    /// Errors and warnings, in file order.
    pub diagnostics: Vec<Diagnostic>,
    /// Which variants were checked (when the pack declares variants).
    pub variants: Option<String>,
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

/// Loads and checks a pack directory, and each of its variants that [`check_variants`]
/// chooses.
pub fn check_dir(dir: &Path) -> Report {
    check_dir_with(dir, &mut |_, _| {})
}

/// [`check_dir`], telling `progress(done, total)` before each variant it checks (the command
/// line shows it when a check takes long).
pub fn check_dir_with(dir: &Path, progress: &mut dyn FnMut(usize, usize)) -> Report {
    let (pack, mut diagnostics) = Pack::load_with_diagnostics(dir);
    diagnostics.extend(check_pack(&pack));
    let (more, how) = check_variants_with(&pack, &diagnostics, progress);
    diagnostics.extend(more);
    let mut r = finish(pack.lessons.len(), diagnostics);
    r.variants = how;
    r
}

/// Checks the pack at each variant `check` validates (every one up to the cap, else the
/// corners plus a seeded sample): a problem the pack's own values do not have is reported
/// once, with the first variant that has it and how many do. Returns the problems and which
/// variants were checked.
pub fn check_variants(pack: &Pack, base: &[Diagnostic]) -> (Vec<Diagnostic>, Option<String>) {
    check_variants_with(pack, base, &mut |_, _| {})
}

/// [`check_variants`], telling `progress(done, total)` before each variant.
pub fn check_variants_with(
    pack: &Pack,
    base: &[Diagnostic],
    progress: &mut dyn FnMut(usize, usize),
) -> (Vec<Diagnostic>, Option<String>) {
    let Some(spec) = &pack.variants else {
        return (Vec::new(), None);
    };
    let (variants, how) = spec.to_check();
    let mut found: Vec<(Diagnostic, String, usize)> = Vec::new();
    for (i, v) in variants.iter().enumerate() {
        progress(i, variants.len());
        let (vp, vd) = pack.with_variant(v);
        let mut ds: Vec<Diagnostic> = vd.into_iter().filter(|d| !d.warning).collect();
        ds.extend(check_pack(&vp).into_iter().filter(|d| !d.warning));
        for d in ds {
            if base.contains(&d) {
                continue;
            }
            match found.iter_mut().find(|(x, _, _)| *x == d) {
                Some(f) => f.2 += 1,
                None => found.push((d, super::variant::describe(v), 1)),
            }
        }
    }
    let n = variants.len();
    let out = found
        .into_iter()
        .map(|(mut d, first, count)| {
            d.message = format!(
                "variant {first}{}: {}",
                if count > 1 {
                    format!(" (and {} more of the {n} checked)", count - 1)
                } else {
                    String::new()
                },
                d.message
            );
            d
        })
        .collect();
    (out, Some(how))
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
        variants: None,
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
    let mut tasks: Vec<Task> = Vec::new();
    for lesson in &pack.lessons {
        let file = pack.file_name(lesson);
        let text = lesson_text(pack, lesson).unwrap_or_default();
        let shared = std::sync::Arc::new((file.clone(), text.clone()));
        // every computed number (`{{ }}`) of the lesson's pages and questions computes, at
        // its `{{`: loading only read them
        for n in lesson.steps.iter().flat_map(|st| {
            st.numbers
                .iter()
                .chain(st.questions().flat_map(|q| q.numbers.iter()))
        }) {
            let (n, shared) = (n.clone(), shared.clone());
            let (line, _) = crate::diag::Source {
                file: &shared.0,
                text: &shared.1,
            }
            .line_col(n.offset);
            tasks.push(Task::new(&file, line, move |token| {
                let (file, text) = &*shared;
                let src = crate::diag::Source { file, text };
                match n.compute(token) {
                    Ok(_) => Vec::new(),
                    Err(e) => vec![src.error(n.offset, n.failure(&e))],
                }
            }));
        }
        for (line, word, dname) in near_miss_fences(&text) {
            out.push(at(
                &file,
                line,
                format!("'```{word}' is not a directive, so students see it as plain code; did you mean '```{dname}'?"),
                false,
            ));
        }
        // a lesson whose question blocks have errors has questions (its errors say why)
        let written = text
            .lines()
            .any(|l| l.trim_start().starts_with("```question"));
        if lesson.questions().next().is_none() && !written {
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
                        let table = matches!(d.kind, DirectiveKind::Compare(_));
                        let (c, f, line) = (c.clone(), file.clone(), d.line);
                        tasks.push(Task::new(&file, line, move |_| {
                            run_chart(&c, table)
                                .into_iter()
                                .map(|(msg, warning)| at(&f, line, msg, warning))
                                .collect()
                        }));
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
                    DirectiveKind::Question(q) => {
                        let (q, shared, line) = (q.clone(), shared.clone(), d.line);
                        tasks.push(Task::new(&file, q.answer_line, move |token| {
                            let (file, text) = &*shared;
                            answer_problems(&q, file, text, line, token)
                        }));
                    }
                }
            }
        }
    }
    out.extend(run_tasks(tasks));
    out
}

/// The problems of a question's answer: it does not evaluate (or asks for more work than
/// [`super::cost::LIMIT`]), is not finite, is zero where that cannot be meant, has a unit
/// that does not match.
fn answer_problems(
    q: &super::Question,
    file: &str,
    text: &str,
    fence: usize,
    token: &Token,
) -> Vec<Diagnostic> {
    let mut out = Vec::new();
    let value = super::answer::evaluate_cancellable(&q.answer, &q.context, token);
    match value {
        Ok(v) if v.is_finite() => {
            if let Some(m) = zero_answer_problem(q, v) {
                out.push(at(file, q.answer_line, m, false));
            }
            if let Some((m, warning)) = unit_problem(q) {
                let line = key_line(text, fence, "unit").unwrap_or(q.answer_line);
                out.push(at(file, line, m, warning));
            }
        }
        Ok(v) => out.push(at(
            file,
            q.answer_line,
            format!("question '{}': the answer is not finite ({v})", q.id),
            false,
        )),
        Err(e) => out.push(at(
            file,
            q.answer_line,
            format!(
                "question '{}': answer '{}' does not evaluate: {e}",
                q.id, q.answer_text
            ),
            false,
        )),
    }
    out
}

/// One piece of `check`'s running (a chart, an answer, a number), for the jobs service; its
/// place, for the message should it panic.
struct Task {
    file: String,
    line: usize,
    run: Run,
}

/// What a [`Task`] runs.
type Run = Box<dyn FnOnce(&Token) -> Vec<Diagnostic> + Send>;

impl Task {
    fn new(
        file: &str,
        line: usize,
        run: impl FnOnce(&Token) -> Vec<Diagnostic> + Send + 'static,
    ) -> Task {
        Task {
            file: file.to_string(),
            line,
            run: Box::new(run),
        }
    }
}

/// Runs `check`'s tasks.
#[derive(Default)]
struct Checker;

impl jobs::Worker for Checker {
    type Job = Run;
    type Output = Vec<Diagnostic>;
    fn run(&mut self, job: Self::Job, token: &Token) -> Result<Vec<Diagnostic>, Cancelled> {
        Ok(job(token))
    }
}

/// Runs the tasks on the jobs service (up to four workers; each task its own session, so
/// they all run in parallel), their problems in task order. A task that panics is a problem
/// at its place.
fn run_tasks(tasks: Vec<Task>) -> Vec<Diagnostic> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get().min(4));
    let places: Vec<(String, usize)> = tasks.iter().map(|t| (t.file.clone(), t.line)).collect();
    let mut got: Vec<Option<jobs::Finished<Vec<Diagnostic>>>> = vec![None; tasks.len()];
    match jobs::Pool::<Checker>::start(threads.min(tasks.len().max(1))) {
        Ok(pool) => {
            let (tx, rx) = std::sync::mpsc::channel();
            for (i, t) in tasks.into_iter().enumerate() {
                let ticket = jobs::Ticket {
                    session: i as u64,
                    panel: 0,
                    tag: i as u64,
                    priority: jobs::Priority::Number,
                    job: t.run,
                };
                pool.submit(ticket, &tx);
            }
            for _ in 0..got.len() {
                let Ok(r) = rx.recv() else { break };
                if let Some(slot) = usize::try_from(r.tag).ok().and_then(|i| got.get_mut(i)) {
                    *slot = Some(r.outcome);
                }
            }
        }
        Err(_) => {
            // no thread to be had: run them here, one after another
            let mut worker = Checker;
            for (slot, t) in got.iter_mut().zip(tasks) {
                *slot = Some(jobs::run_here(&mut worker, t.run, &Token::never()));
            }
        }
    }
    got.into_iter()
        .zip(places)
        .flat_map(|(r, (file, line))| match r {
            Some(jobs::Finished::Done(d)) => d,
            _ => vec![at(
                &file,
                line,
                "internal error: checking this failed (a bug; please report it)".to_string(),
                false,
            )],
        })
        .collect()
}

/// Runs a chart's experiments at the default slider values: (message, is_warning) problems.
/// The problems of a chart's runs at the default slider values; `table` (a `compare`
/// directive) also measures them as the lab's table does ([`crate::scenario::compare::measure`]).
fn run_chart(c: &ChartSpec, table: bool) -> Vec<(String, bool)> {
    let mut out = Vec::new();
    let exps = match c.experiments(&c.default_values()) {
        Ok(e) => e,
        Err(e) => return vec![(format!("'{}' cannot be built: {e}", c.title), false)],
    };
    let passive = exps.first().map(|(_, e)| e.clone());
    let mut measured: Vec<(String, crate::experiment::Series)> = Vec::new();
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
                        .find(|w| {
                            matches!(w, crate::experiment::Warning::AboveStabilityLimit { .. })
                        })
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
                for w in &s.warnings {
                    out.push((format!("'{}' ({label}): {w}", c.title), true));
                }
                if table {
                    measured.push((label, s));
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
    // every run gave a time response (else it is reported above): its metrics table
    if let (true, Some(passive)) = (table && out.iter().all(|(_, w)| *w), passive) {
        let runs: Vec<crate::scenario::compare::Run<'_>> = measured
            .iter()
            .map(|(label, s)| crate::scenario::compare::Run {
                label,
                controller: None,
                series: s,
            })
            .collect();
        if let Err(e) = crate::scenario::compare::measure(&passive, &runs) {
            out.push((
                format!("'{}': the metrics table cannot be computed: {e}", c.title),
                false,
            ));
        }
    }
    out
}

/// The line of `key = ...` in the block that starts on `fence` (1-based), if it is there.
fn key_line(text: &str, fence: usize, key: &str) -> Option<usize> {
    for (i, l) in text.lines().enumerate().skip(fence) {
        let t = l.trim_start();
        if t.starts_with("```") || t.starts_with("~~~") {
            return None;
        }
        if t.strip_prefix(key)
            .is_some_and(|r| r.trim_start().starts_with('='))
        {
            return Some(i + 1);
        }
    }
    None
}

/// A lesson's text as written (to find what loading drops: fences with near-miss names).
fn lesson_text(pack: &Pack, lesson: &super::Lesson) -> Option<String> {
    match &pack.dir {
        Some(d) => crate::files::read_user_file(&d.join(&lesson.file)).ok(),
        None => super::BUILTIN
            .iter()
            .find(|(f, _)| *f == lesson.file)
            .map(|(_, t)| t.to_string()),
    }
}

/// Code languages a lesson shows as code on purpose (never taken for a misspelt directive).
const CODE_LANGUAGES: &[&str] = &[
    "text", "txt", "toml", "rust", "python", "py", "matlab", "octave", "json", "sh", "bash",
    "console", "c", "cpp", "math", "plain", "markdown", "md", "yaml", "csv", "julia",
];

/// Fences whose info word is close to a directive's name (` ```mode `, ` ```qestion `): they
/// are shown to students as plain code. (line, word, directive) for each, 1-based lines.
pub fn near_miss_fences(text: &str) -> Vec<(usize, String, &'static str)> {
    let mut out = Vec::new();
    let mut open: Option<(char, usize)> = None;
    for (i, line) in text.lines().enumerate() {
        let t = line.trim_start();
        let c = match t.chars().next() {
            Some(c @ ('`' | '~')) => c,
            _ => continue,
        };
        let n = t.len() - t.trim_start_matches(c).len();
        if n < 3 {
            continue;
        }
        let info = t[n..].trim();
        match open {
            Some((oc, on)) => {
                if oc == c && n >= on && info.is_empty() {
                    open = None;
                }
            }
            None => {
                open = Some((c, n));
                let word = info.split_whitespace().next().unwrap_or("");
                let lower = word.to_ascii_lowercase();
                if word.is_empty()
                    || super::directive::DIRECTIVES.contains(&word)
                    || CODE_LANGUAGES.contains(&lower.as_str())
                {
                    continue;
                }
                let close = super::directive::DIRECTIVES
                    .iter()
                    .find(|d| **d == lower)
                    .copied()
                    .or_else(|| {
                        // a plural or a stem first ("mode" is "modes", not "bode")
                        super::directive::DIRECTIVES
                            .iter()
                            .find(|d| d.starts_with(&lower) || lower.starts_with(**d))
                            .copied()
                    })
                    .or_else(|| crate::diag::did_you_mean(&lower, super::directive::DIRECTIVES));
                if let Some(d) = close {
                    out.push((i + 1, word.to_string(), d));
                }
            }
        }
    }
    out
}

/// The unit an answer is in, when the answer is one function call or one parameter name
/// (`None`: not known, e.g. `2*pi*mode_freq(1)`). Dimensionless answers are `""`.
pub fn answer_unit(q: &super::Question) -> Option<String> {
    use crate::expr::Expr;
    let spec = &q.context;
    match &q.answer {
        Expr::Name(n) => spec
            .model
            .param_index(n)
            .and_then(|i| spec.model.parameters.get(i))
            .map(|p| p.unit.clone()),
        Expr::Call(f, args) => match f.as_str() {
            "mode_freq" | "natural_freq" | "damped_freq" | "bode_peak_freq" => Some("Hz".into()),
            "damping_ratio" | "overshoot" | "lift_off" => Some(String::new()),
            "settling_time"
            | "stability_limit_euler"
            | "stability_limit_rk4"
            | "lift_off_time"
            | "airborne_time" => Some("s".into()),
            "peak_force" | "rms_force" | "tyre_load_rms" | "min_contact" => Some("N".into()),
            "power" => Some("W".into()),
            "bode_peak_db" => Some("dB".into()),
            "peak" | "rms" | "mean" | "final" | "static_value" | "at_t_end" | "max_error" => {
                let [Expr::Name(out)] = args.as_slice() else {
                    return None;
                };
                let params = spec.model.params_with(&spec.set).ok()?;
                let mut e = crate::experiment::Experiment::new(
                    spec.model.clone(),
                    crate::experiment::Kind::Modes,
                );
                e.params = params;
                let (mech, _) = e.system().ok()?;
                mech.outputs
                    .iter()
                    .find(|o| &o.name == out)
                    .map(|o| o.unit.clone())
            }
            _ => None,
        },
        _ => None,
    }
}

/// A unit written for comparison: no spaces, `·` or `*` between factors.
fn norm_unit(u: &str) -> String {
    u.chars()
        .filter(|c| !c.is_whitespace() && *c != '·' && *c != '*')
        .collect::<String>()
        .replace("1/s", "/s")
}

/// The factor that turns a value in `from` into `to`, where it is exact by definition:
/// SI prefixes on the first factor, Hz ↔ rad/s (2π), fraction ↔ %.
fn conversion(from: &str, to: &str) -> Option<(f64, &'static str)> {
    let (a, b) = (norm_unit(from), norm_unit(to));
    match (a.as_str(), b.as_str()) {
        ("Hz", "rad/s") => return Some((2.0 * std::f64::consts::PI, "2*pi*")),
        ("rad/s", "Hz") => return Some((1.0 / (2.0 * std::f64::consts::PI), "1/(2*pi)*")),
        ("", "%") => return Some((100.0, "100*")),
        _ => {}
    }
    for (p, f, w) in [
        ("k", 1e-3, "0.001*"),
        ("M", 1e-6, "1e-6*"),
        ("m", 1e3, "1000*"),
        ("c", 1e2, "100*"),
        ("µ", 1e6, "1e6*"),
        ("u", 1e6, "1e6*"),
    ] {
        if b.strip_prefix(p) == Some(a.as_str()) && !a.is_empty() {
            return Some((f, w));
        }
    }
    None
}

/// Checks that a question's unit is its answer's unit (the unit itself, not its dimension:
/// rad/s and Hz share one). `None` when they agree or the answer's unit is not known.
pub fn unit_problem(q: &super::Question) -> Option<(String, bool)> {
    let is = answer_unit(q)?;
    let says = q.unit.trim();
    if norm_unit(&is) == norm_unit(says) {
        return None;
    }
    let shown = |u: &str| {
        if u.is_empty() {
            "no unit (a pure number)".to_string()
        } else {
            format!("'{u}'")
        }
    };
    if says.is_empty() {
        return Some((
            format!(
                "question '{}': its answer {} is in {}; give `unit = \"{is}\"` so the student knows what to type",
                q.id,
                q.answer_text,
                shown(&is)
            ),
            true,
        ));
    }
    let fix = match conversion(&is, says) {
        Some((_, w)) => format!(
            "write `unit = \"{is}\"`, or `answer = \"{w}({})\"` for {says} (an exact conversion)",
            q.answer_text
        ),
        None => format!("write `unit = \"{is}\"` or change the answer"),
    };
    Some((
        format!(
            "question '{}': its unit is '{says}' but its answer {} is in {}: {fix}",
            q.id,
            q.answer_text,
            shown(&is)
        ),
        false,
    ))
}

/// An answer nothing can match: 0 (or round-off of 0) under a relative tolerance.
pub fn zero_answer_problem(q: &super::Question, v: f64) -> Option<String> {
    let super::Tolerance::Relative(t) = q.tolerance else {
        return None;
    };
    if v.abs() > 1e-12 {
        return None;
    }
    let series_fn = matches!(&q.answer, crate::expr::Expr::Call(f, _)
        if ["peak", "rms", "final", "static_value", "at_t_end", "max_error", "settling_time", "overshoot"].contains(&f.as_str()));
    let why = if series_fn && q.context.simulation.roads.is_empty() {
        " (the question has no road: a question does not see the chart beside it; give it `road = [...]`)"
    } else {
        ""
    };
    Some(format!(
        "question '{}': the answer {} is {} (zero, or round-off of it) and the tolerance is relative ({} %), so no typed value can match it{why}; give `abs_tolerance = ...` in the answer's unit instead, or ask for another quantity",
        q.id,
        q.answer_text,
        crate::fmt_sig(v, 3),
        crate::fmt_sig(t * 100.0, 3)
    ))
}
