//! The lesson screen: one page (step) of a lesson at a time, its text, its live experiment and
//! its questions.

use crate::experiment::{Experiment, Kind};
use crate::lesson::{Block, DirectiveKind, Pack, Question};
use ratatui::text::{Line, Span};

use crate::tui::live::Live;
use crate::tui::message::Message;
use crate::tui::state::{App, Screen};
use crate::tui::theme::Theme;
use crate::tui::update::update_live;
use crate::tui::widgets::matrix;

/// A question being worked on.
#[derive(Debug, Clone)]
pub struct QuestionState {
    pub question: Question,
    /// The right answer, computed on the question's model (or why it cannot be).
    pub answer: Result<f64, String>,
    /// The number being typed (None: not typing).
    pub input: Option<String>,
    pub hints: usize,
    /// Right / wrong after the last attempt: (text, right).
    pub feedback: Option<(String, bool)>,
    /// The explanation is shown (answered right, or given up).
    pub revealed: bool,
}

/// A piece of a lesson page's text, kept as data and drawn by [`text_lines`].
#[derive(Debug, Clone)]
pub enum TextBlock {
    /// Markdown as written.
    Markdown(String),
    /// A further live experiment of the page, shown with `v`: its number and title.
    OtherLive { number: usize, title: String },
    /// The equations of motion of a model: symbolic and/or numeric, each the lines or why
    /// they cannot be derived.
    Equations {
        model: String,
        parts: Vec<Result<Vec<String>, String>>,
    },
    /// The matrices of a `matrix` directive ([`matrix::matrices`]).
    Matrix(Result<Vec<Vec<String>>, String>),
}

/// The lines of a page's text.
pub fn text_lines(text: &[TextBlock], theme: &Theme) -> Vec<Line<'static>> {
    text_segments(text, theme)
        .into_iter()
        .flat_map(|(_, lines)| lines)
        .collect()
}

/// The lines of a page's text in runs: (keep each line whole, lines). Equations and matrices
/// are kept whole (they scroll sideways instead of wrapping); the rest wraps.
pub fn text_segments(text: &[TextBlock], theme: &Theme) -> Vec<(bool, Vec<Line<'static>>)> {
    let mut segs: Vec<(bool, Vec<Line<'static>>)> = Vec::new();
    for b in text {
        let whole = matches!(b, TextBlock::Equations { .. } | TextBlock::Matrix(_));
        let mut out = Vec::new();
        match b {
            TextBlock::Markdown(md) => out.extend(crate::tui::markdown::render(md, theme)),
            TextBlock::OtherLive { number, title } => out.push(Line::from(Span::styled(
                format!("[experiment {number}: {title} (press v to show it)]"),
                theme.dim(),
            ))),
            TextBlock::Equations { model, parts } => {
                out.push(Line::from(Span::styled(
                    format!("Equations of motion ({model})"),
                    theme.title(),
                )));
                for part in parts {
                    match part {
                        Ok(lines) => {
                            out.extend(lines.iter().map(|s| {
                                Line::from(Span::styled(format!("    {s}"), theme.accent()))
                            }))
                        }
                        Err(e) => out.push(Line::from(Span::styled(e.clone(), theme.error()))),
                    }
                }
                out.push(Line::default());
            }
            TextBlock::Matrix(m) => out.extend(matrix::lines(m, theme)),
        }
        match segs.last_mut() {
            Some((w, lines)) if *w == whole => lines.extend(out),
            _ => segs.push((whole, out)),
        }
    }
    segs
}

/// One lesson, one step (page) at a time.
#[derive(Debug, Clone)]
pub struct LessonView {
    pub lesson: usize,
    pub step: usize,
    pub scroll: u16,
    /// Columns the equations and matrices are scrolled sideways (`{` `}`).
    pub hscroll: u16,
    /// The text of the step (Markdown, equations, matrices), drawn at view time.
    pub text: Vec<TextBlock>,
    /// The step's live chart or modes directive: (title, live).
    pub live: Option<(String, Live)>,
    pub question: Option<QuestionState>,
    /// The text folded away so the experiment gets the whole height (`z`, small terminals).
    pub text_folded: bool,
    /// The page's other questions and live directives, in page order after the one on
    /// screen (`w` and `v` rotate through them, keeping each one's state).
    pub waiting_questions: Vec<QuestionState>,
    pub waiting_lives: Vec<(String, Live)>,
    /// (position on screen, 1-based; how many) of the questions and of the live directives.
    pub question_pos: (usize, usize),
    pub live_pos: (usize, usize),
}

impl LessonView {
    /// Opens step `step` of lesson `lesson` of a pack.
    pub fn open(pack: &Pack, lesson: usize, step: usize) -> Option<LessonView> {
        let l = pack.lessons.get(lesson)?;
        let step = step.min(l.steps.len().saturating_sub(1));
        let mut text: Vec<TextBlock> = Vec::new();
        let mut live = None;
        let mut question = None;
        let mut waiting_questions = Vec::new();
        let mut waiting_lives = Vec::new();
        if let Some(st) = l.steps.get(step) {
            for b in &st.blocks {
                match b {
                    Block::Markdown(md) => text.push(TextBlock::Markdown(md.clone())),
                    Block::Directive(d) => match &d.kind {
                        DirectiveKind::Chart(spec)
                        | DirectiveKind::Modes(spec)
                        | DirectiveKind::Compare(spec) => {
                            let compare = matches!(d.kind, DirectiveKind::Compare(_));
                            let l = match Live::from_spec_as(spec, compare) {
                                Ok(l) => l,
                                Err(e) => {
                                    let mut l = Live::new(
                                        Experiment::new(spec.model.clone(), Kind::Modes),
                                        Vec::new(),
                                    );
                                    l.fail(e);
                                    l
                                }
                            };
                            if live.is_none() {
                                live = Some((spec.title.clone(), l));
                            } else {
                                text.push(TextBlock::OtherLive {
                                    number: waiting_lives.len() + 2,
                                    title: spec.title.clone(),
                                });
                                waiting_lives.push((spec.title.clone(), l));
                            }
                        }
                        DirectiveKind::Equations(eq) => {
                            let params = eq
                                .model
                                .params_with(&eq.set)
                                .unwrap_or_else(|_| eq.model.defaults());
                            let parts = [(true, eq.symbolic), (false, eq.numeric)]
                                .into_iter()
                                .filter(|(_, on)| *on)
                                .map(|(symbolic, _)| {
                                    crate::mechanics::equations(&eq.model, &params, symbolic)
                                        .map_err(|e| e.to_string())
                                })
                                .collect();
                            text.push(TextBlock::Equations {
                                model: eq.model.id.clone(),
                                parts,
                            });
                        }
                        DirectiveKind::Matrix(m) => {
                            text.push(TextBlock::Matrix(matrix::matrices(m)));
                        }
                        DirectiveKind::Question(q) => {
                            let state = QuestionState {
                                question: q.clone(),
                                answer: q.answer_value(),
                                input: None,
                                hints: 0,
                                feedback: None,
                                revealed: false,
                            };
                            if question.is_none() {
                                question = Some(state);
                            } else {
                                waiting_questions.push(state);
                            }
                        }
                    },
                }
            }
        }
        Some(LessonView {
            lesson,
            step,
            scroll: 0,
            hscroll: 0,
            text,
            question_pos: (1, waiting_questions.len() + usize::from(question.is_some())),
            live_pos: (1, waiting_lives.len() + usize::from(live.is_some())),
            live,
            question,
            text_folded: false,
            waiting_questions,
            waiting_lives,
        })
    }
}

/// The messages of a lesson page: turn pages, scroll, answer, hints; the rest go to the
/// page's live experiment.
pub fn update(app: &mut App, msg: Message) {
    let Some(Screen::Lesson(view)) = app.screens.last_mut() else {
        return;
    };
    let Some(pack) = app.pack.clone() else { return };
    let Some(lesson) = pack.lessons.get(view.lesson) else {
        return;
    };
    let id = lesson.id.clone();
    let steps = lesson.steps.len();
    // typing an answer
    if let Some(q) = view.question.as_mut().filter(|q| q.input.is_some()) {
        match msg {
            Message::EditChar(c) => {
                if let Some(t) = &mut q.input {
                    if t.len() < 24 {
                        t.push(c);
                    }
                }
            }
            Message::EditBackspace => {
                if let Some(t) = &mut q.input {
                    t.pop();
                }
            }
            Message::Back => q.input = None,
            Message::EditCommit => {
                let text = q.input.clone().unwrap_or_default();
                let Ok(v) = text.trim().parse::<f64>() else {
                    q.feedback = Some((
                        format!("'{}' is not a number; type e.g. 1.2", text.trim()),
                        false,
                    ));
                    return;
                };
                let answer = match &q.answer {
                    Ok(a) => *a,
                    Err(e) => {
                        q.feedback = Some((format!("this question cannot be graded: {e}"), false));
                        return;
                    }
                };
                let grade = q.question.grade(v, answer);
                q.input = None;
                let tol = match q.question.tolerance {
                    crate::lesson::Tolerance::Relative(t) => {
                        format!("within {} %", crate::fmt_sig(t * 100.0, 3))
                    }
                    crate::lesson::Tolerance::Absolute(t) => {
                        format!("within {} {}", crate::fmt_sig(t, 3), q.question.unit)
                    }
                };
                let fb = match grade {
                    crate::lesson::Grade::Correct => {
                        q.revealed = true;
                        (
                            format!(
                                "✓ right: {} {} ({tol})",
                                crate::fmt_sig(answer, 4),
                                q.question.unit
                            ),
                            true,
                        )
                    }
                    crate::lesson::Grade::TooHigh => (
                        format!(
                            "✗ {} is too high ({tol} counts); h for a hint, x to see the answer",
                            crate::fmt_num(v)
                        ),
                        false,
                    ),
                    crate::lesson::Grade::TooLow => (
                        format!(
                            "✗ {} is too low ({tol} counts); h for a hint, x to see the answer",
                            crate::fmt_num(v)
                        ),
                        false,
                    ),
                };
                q.feedback = Some(fb);
                let qid = q.question.id.clone();
                app.progress.record_attempt(&id, &qid, grade.is_correct());
                app.save();
            }
            _ => {}
        }
        return;
    }
    match msg {
        Message::NextStep => {
            if view.step + 1 < steps {
                if let Some(v) = LessonView::open(&pack, view.lesson, view.step + 1) {
                    **view = v;
                    app.progress.set_step(&id, view.step);
                    app.save();
                }
            } else {
                app.progress.complete(&id);
                app.notice = Some(format!(
                    "lesson '{}' done; q goes back to the lessons",
                    lesson.title
                ));
                app.save();
            }
        }
        Message::PrevStep if view.step > 0 => {
            if let Some(v) = LessonView::open(&pack, view.lesson, view.step - 1) {
                **view = v;
                app.progress.set_step(&id, view.step);
                app.save();
            }
        }
        Message::FoldText => view.text_folded = !view.text_folded,
        Message::NextQuestion => {
            if !view.waiting_questions.is_empty() {
                if let Some(q) = view.question.take() {
                    view.waiting_questions.push(q);
                }
                view.question = Some(view.waiting_questions.remove(0));
                let (i, n) = view.question_pos;
                view.question_pos = (i % n.max(1) + 1, n);
            }
        }
        Message::NextLive => {
            if !view.waiting_lives.is_empty() {
                if let Some(l) = view.live.take() {
                    view.waiting_lives.push(l);
                }
                view.live = Some(view.waiting_lives.remove(0));
                let (i, n) = view.live_pos;
                view.live_pos = (i % n.max(1) + 1, n);
            }
        }
        Message::ScrollDown => view.scroll = view.scroll.saturating_add(3),
        Message::ScrollUp => view.scroll = view.scroll.saturating_sub(3),
        Message::ScrollRight => view.hscroll = view.hscroll.saturating_add(8).min(400),
        Message::ScrollLeft => view.hscroll = view.hscroll.saturating_sub(8),
        Message::Answer => {
            if let Some(q) = &mut view.question {
                q.input = Some(String::new());
            }
        }
        Message::Hint => {
            if let Some(q) = &mut view.question {
                if q.hints < q.question.hints.len() {
                    q.hints += 1;
                    let qid = q.question.id.clone();
                    app.progress.record_hint(&id, &qid);
                    app.save();
                }
            }
        }
        Message::Reveal => {
            if let Some(q) = &mut view.question {
                q.revealed = true;
                if let Ok(a) = q.answer {
                    q.feedback = Some((
                        format!("the answer: {} {}", crate::fmt_sig(a, 4), q.question.unit),
                        false,
                    ));
                }
            }
        }
        _ => {
            if let Some((_, live)) = &mut view.live {
                update_live(live, msg);
            }
        }
    }
}
