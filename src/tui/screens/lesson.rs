//! The lesson screen: one page (step) of a lesson at a time, its text, its live experiment and
//! its questions.

use crate::experiment::{Experiment, Kind};
use crate::lesson::{Block, DirectiveKind, Pack, Question};
use ratatui::text::{Line, Span};

use crate::jobs::Priority;
use crate::tui::live::Live;
use crate::tui::message::Message;
use crate::tui::numbers::{Asking, Got, Intent, NumberDone, NumberJob, Numbers};
use crate::tui::state::{App, Screen};
use crate::tui::text_layout::{self, Rows, TextLayout};
use crate::tui::theme::Theme;
use crate::tui::update::update_live;
use crate::tui::widgets::matrix;

/// A question being worked on.
#[derive(Debug, Clone)]
pub struct QuestionState {
    /// The question, its prompt, hints and explanation with their computed numbers filled in
    /// (as far as computed: [`QuestionState::texts`] keeps them as written).
    pub question: Question,
    /// The prompt, hints and explanation with the markers of their computed numbers.
    texts: (String, Vec<String>, String),
    /// The computed numbers of its texts.
    pub numbers: Numbers,
    /// The panel of its answer jobs.
    answer_panel: u64,
    /// An answer a key asked for, being computed (its feedback says "checking…").
    pub asking: Option<Asking>,
    /// The number being typed (None: not typing).
    pub input: Option<String>,
    pub hints: usize,
    /// Right / wrong after the last attempt: (text, right).
    pub feedback: Option<(String, bool)>,
    /// The explanation is shown (answered right, or given up).
    pub revealed: bool,
    /// What the sliders were set to when the question opened (its own values, e.g.
    /// "c = 3000 N s/m"), shown until the first feedback; None when nothing moved.
    pub snapped: Option<String>,
}

/// A piece of a lesson page's text, kept as data and drawn by [`text_lines`].
#[derive(Debug, Clone, Hash)]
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

/// The lines of a page's text in runs: (keep each line whole, lines). Equations, matrices and
/// the Markdown's code blocks, display maths and tables are kept whole (they scroll sideways
/// instead of wrapping); the prose wraps.
pub fn text_segments(text: &[TextBlock], theme: &Theme) -> Vec<(bool, Vec<Line<'static>>)> {
    let mut segs: Vec<(bool, Vec<Line<'static>>)> = Vec::new();
    let mut add = |whole: bool, out: Vec<Line<'static>>| match segs.last_mut() {
        Some((w, lines)) if *w == whole => lines.extend(out),
        _ => segs.push((whole, out)),
    };
    for b in text {
        let whole = matches!(b, TextBlock::Equations { .. } | TextBlock::Matrix(_));
        let mut out = Vec::new();
        match b {
            TextBlock::Markdown(md) => {
                for (whole, line) in crate::tui::markdown::render_marked(md, theme) {
                    add(whole, vec![line]);
                }
                continue;
            }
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
        add(whole, out);
    }
    segs
}

/// One lesson, one step (page) at a time.
#[derive(Debug, Clone)]
pub struct LessonView {
    pub lesson: usize,
    pub step: usize,
    /// Rows of text scrolled past (u32: a 100 000-line page has more rows than a u16 counts).
    pub scroll: u32,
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
    /// The text laid out for the panel, once per content and width ([`LessonView::text_rows`]).
    pub layout: TextLayout,
    /// The computed numbers of the page's Markdown, and each Markdown block of `text` with
    /// their markers (index into `text`, as written).
    pub numbers: Numbers,
    templates: Vec<(usize, String)>,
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
        let mut templates = Vec::new();
        let numbers = Numbers::new(l.steps.get(step).map_or(&[], |s| &s.numbers));
        if let Some(st) = l.steps.get(step) {
            for b in &st.blocks {
                match b {
                    Block::Markdown(md) => {
                        if md.contains('\u{E000}') {
                            templates.push((text.len(), md.clone()));
                        }
                        text.push(TextBlock::Markdown(numbers.fill(md)));
                    }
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
                            let numbers = Numbers::new(&q.numbers);
                            let mut state = QuestionState {
                                question: q.clone(),
                                texts: (q.prompt.clone(), q.hints.clone(), q.explanation.clone()),
                                numbers,
                                answer_panel: crate::tui::background::next_id(),
                                asking: None,
                                input: None,
                                hints: 0,
                                feedback: None,
                                revealed: false,
                                snapped: None,
                            };
                            state.refill();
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
        let mut view = LessonView {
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
            layout: TextLayout::default(),
            numbers,
            templates,
        };
        view.snap_to_question();
        view.sync_hidden();
        Some(view)
    }
}

impl QuestionState {
    /// Fills the computed numbers (so far) into the question's texts.
    fn refill(&mut self) {
        let n = &self.numbers;
        self.question.prompt = n.fill(&self.texts.0);
        self.question.hints = self.texts.1.iter().map(|h| n.fill(h)).collect();
        self.question.explanation = n.fill(&self.texts.2);
    }

    /// Asks for the answer (or the design's verdict) at `values`; the feedback says so until
    /// it arrives.
    fn ask(&mut self, intent: Intent, values: crate::lesson::answer::Values) {
        self.feedback = Some(("checking…".to_string(), false));
        self.asking = Some(Asking::new(
            self.answer_panel,
            &self.question,
            intent,
            values,
        ));
    }

    /// The panels of its jobs.
    fn panels(&self) -> [u64; 2] {
        [self.numbers.id, self.answer_panel]
    }

    /// The values this question is evaluated at on this page: the sliders of `live` (the
    /// page's experiment on screen) on the question's model, except what the question states.
    pub fn values(&self, live: Option<&Live>) -> crate::lesson::answer::Values {
        let Some(live) = live else {
            return crate::lesson::answer::Values::none();
        };
        let sliders: Vec<_> = live
            .sliders
            .iter()
            .map(|s| (s.target.clone(), s.value))
            .collect();
        self.question
            .values_on_screen(&live.experiment.model.id, &sliders)
    }

    /// True while this question hides `what` (a [`crate::lesson::HIDEABLE`] name or a matrix
    /// name): until it is answered right or revealed.
    pub fn hides(&self, what: &str) -> bool {
        !self.revealed && self.question.hides.iter().any(|h| h == what)
    }
}

impl LessonView {
    /// The page's text as [`LessonView::shown_text`] shows it, in rows `width` columns wide
    /// (inside the panel's borders): laid out when the text, what its questions hide, the
    /// theme or the width changed, else the rows laid out before ([`text_layout`]).
    pub fn text_rows(&self, theme: &Theme, width: u16) -> std::sync::Arc<Rows> {
        let hidden: Vec<&str> = self
            .question
            .iter()
            .chain(&self.waiting_questions)
            .filter(|q| !q.revealed)
            .flat_map(|q| q.question.hides.iter().map(String::as_str))
            .collect();
        let key = text_layout::fingerprint(&(&self.text, &hidden));
        self.layout.rows(key, theme, width, || {
            text_segments(&self.shown_text(), theme)
                .into_iter()
                .flat_map(|(whole, lines)| lines.into_iter().map(move |l| (whole, l)))
                .collect()
        })
    }

    fn questions_mut(&mut self) -> impl Iterator<Item = &mut QuestionState> {
        self.question
            .iter_mut()
            .chain(self.waiting_questions.iter_mut())
    }

    /// The jobs the page asks for now, with their priority: its numbers, its questions'
    /// numbers and answers (the questions not on screen, `w` shows them, last).
    pub(crate) fn take_number_jobs(&mut self) -> Vec<(NumberJob, Priority)> {
        let shown = Priority::Number;
        let mut jobs: Vec<(NumberJob, Priority)> = self
            .numbers
            .take_request()
            .into_iter()
            .map(|j| (j, shown))
            .collect();
        let on_screen = self.question.iter_mut().map(|q| (q, shown));
        let waiting = self
            .waiting_questions
            .iter_mut()
            .map(|q| (q, Priority::Hidden));
        for (q, priority) in on_screen.chain(waiting) {
            jobs.extend(q.numbers.take_request().map(|j| (j, priority)));
            if let Some(a) = &mut q.asking {
                jobs.extend(a.request.take().map(|j| (j, shown)));
            }
        }
        jobs
    }

    /// True while a number or an answer of the page is being computed.
    pub fn computing(&self) -> bool {
        self.numbers.computing()
            || self
                .question
                .iter()
                .chain(&self.waiting_questions)
                .any(|q| q.numbers.computing() || q.asking.is_some())
    }

    /// The panels of the page's numbers and answers.
    pub(crate) fn number_panels(&self) -> impl Iterator<Item = u64> + '_ {
        std::iter::once(self.numbers.id).chain(
            self.question
                .iter()
                .chain(&self.waiting_questions)
                .flat_map(|q| q.panels()),
        )
    }

    /// Takes a finished number or answer of this page: fills it in, or grades with it
    /// (recording the attempt in `progress` under lesson `lesson_id`). (taken, progress
    /// changed).
    pub(crate) fn apply_numbers(
        &mut self,
        done: &NumberDone,
        lesson_id: &str,
        progress: &mut crate::lesson::progress::Progress,
    ) -> (bool, bool) {
        if self.numbers.apply(done) {
            for (i, md) in &self.templates {
                if let Some(b) = self.text.get_mut(*i) {
                    *b = TextBlock::Markdown(self.numbers.fill(md));
                }
            }
            return (true, false);
        }
        for q in self.questions_mut() {
            if q.numbers.apply(done) {
                q.refill();
                return (true, false);
            }
            let mine = q
                .asking
                .as_ref()
                .is_some_and(|a| a.panel == done.panel && a.generation == done.generation);
            if mine {
                let Some(asking) = q.asking.take() else {
                    return (false, false);
                };
                let saved = answered(q, asking, &done.got, lesson_id, progress);
                return (true, saved);
            }
        }
        (false, false)
    }
}

/// What an answer a key asked for does when it arrives: grades the typed text, shows the
/// answer, or judges the design (as the key did at once before answers were jobs). True if
/// the progress record changed.
fn answered(
    q: &mut QuestionState,
    asking: Asking,
    got: &Got,
    lesson_id: &str,
    progress: &mut crate::lesson::progress::Progress,
) -> bool {
    let values = &asking.values;
    let answer = match got {
        Got::Answer(a) => a.clone(),
        Got::Judge(_) | Got::Inline(_) => Err("internal: not an answer".to_string()),
        Got::Panicked => Err("the computation failed".to_string()),
    };
    match (&asking.intent, got) {
        (Intent::Judge, Got::Judge(verdict)) => {
            q.feedback = Some(crate::lesson::design::feedback(
                &q.question,
                verdict,
                values,
            ));
            if verdict.passed() {
                q.revealed = true;
            }
            crate::lesson::design::record(progress, &q.question, lesson_id, verdict, values);
            true
        }
        (Intent::Grade(text), _) => {
            let (fb, grade) = q.question.grade_typed_against(text, answer, values);
            q.feedback = Some(fb);
            let Some(grade) = grade else {
                // the answer cannot be computed: the student may try again
                q.input = Some(text.clone());
                return false;
            };
            if grade.is_correct() {
                q.revealed = true;
            }
            let g = match grade {
                crate::lesson::Grade::Correct => "correct",
                crate::lesson::Grade::TooHigh => "too_high",
                crate::lesson::Grade::TooLow => "too_low",
            };
            let qid = q.question.id.clone();
            progress.record_answer(lesson_id, &qid, text.trim(), grade.is_correct(), g);
            true
        }
        (Intent::Reveal, _) => match answer {
            Ok(a) => {
                q.feedback = Some((
                    format!(
                        "the answer: {} {}{}",
                        crate::fmt_sig(a, 4),
                        unit_or_dimensionless(&q.question.unit),
                        q.question.at_values(values)
                    ),
                    false,
                ));
                let qid = q.question.id.clone();
                progress.record_reveal(lesson_id, &qid);
                true
            }
            Err(e) => {
                q.feedback = Some((format!("the answer cannot be computed: {e}"), false));
                false
            }
        },
        (Intent::Judge, _) => {
            q.feedback = Some((
                "the design cannot be judged: the computation failed".into(),
                false,
            ));
            false
        }
    }
}

impl LessonView {
    /// True while a question of the page (on screen or waiting) hides `what`.
    pub fn hides(&self, what: &str) -> bool {
        self.question
            .iter()
            .chain(&self.waiting_questions)
            .any(|q| q.hides(what))
    }

    /// The page's text with what its questions hide replaced by a placeholder: matrices by
    /// name (`K`) or all of them (`matrix`), the equations (`equations`).
    pub fn shown_text(&self) -> Vec<TextBlock> {
        let placeholder = |what: &str| {
            TextBlock::Markdown(format!(
                "*[{what} hidden until you answer the question: a to answer, x to reveal]*\n"
            ))
        };
        self.text
            .iter()
            .map(|b| match b {
                TextBlock::Matrix(Ok(mats)) => TextBlock::Matrix(Ok(mats
                    .iter()
                    .map(|m| {
                        let name = m
                            .first()
                            .and_then(|h| h.split_whitespace().next())
                            .unwrap_or("");
                        if self.hides("matrix") || self.hides(name) {
                            vec![format!(
                                "{name}: hidden until you answer the question (a: answer, x: reveal)"
                            )]
                        } else {
                            m.clone()
                        }
                    })
                    .collect())),
                TextBlock::Equations { .. } if self.hides("equations") => {
                    placeholder("the equations are")
                }
                _ => b.clone(),
            })
            .collect()
    }

    /// Tells every live experiment of the page what the questions hide now (its renderers
    /// consult [`Live::hides`]).
    fn sync_hidden(&mut self) {
        let hidden: Vec<String> = crate::lesson::HIDEABLE
            .iter()
            .filter(|w| self.hides(w))
            .map(|w| w.to_string())
            .collect();
        for (_, l) in self.live.iter_mut().chain(self.waiting_lives.iter_mut()) {
            l.hidden = hidden.clone();
        }
    }

    /// Moves the sliders of every experiment of the page (the one on screen and the ones `v`
    /// shows) on the question's model to the values the question on screen states itself
    /// (its `set` and its controller's gains), re-runs each experiment whose slider moved, and
    /// tells the question which values it set ([`QuestionState::snapped`]).
    fn snap_to_question(&mut self) {
        let Some(q) = &mut self.question else { return };
        let model = &q.question.context.model.id;
        let own = q.question.own_values();
        let mut set = crate::lesson::answer::Values::none();
        for (_, live) in self.live.iter_mut().chain(self.waiting_lives.iter_mut()) {
            if &live.experiment.model.id != model {
                continue;
            }
            let mut moved = false;
            for s in &mut live.sliders {
                let (want, into) = match &s.target {
                    crate::lesson::SliderTarget::Param(p) => (
                        own.params.iter().rev().find(|(k, _)| k == p),
                        &mut set.params,
                    ),
                    crate::lesson::SliderTarget::Gain(g) => {
                        (own.gains.iter().rev().find(|(k, _)| k == g), &mut set.gains)
                    }
                    crate::lesson::SliderTarget::Dt => continue,
                };
                let Some((k, v)) = want else { continue };
                let v = v.clamp(s.min, s.max);
                if !into.iter().any(|(n, _)| n == k) {
                    into.push((k.clone(), v));
                }
                if v != s.value {
                    s.value = v;
                    moved = true;
                }
            }
            if moved {
                live.solve();
            }
        }
        q.snapped = (!set.is_empty()).then(|| q.question.describe_exactly(&set));
    }
}

/// A question's unit, or "(dimensionless)" when it has none.
pub fn unit_or_dimensionless(unit: &str) -> &str {
    crate::lesson::answer::unit_or_dimensionless(unit)
}

/// The messages of a lesson page: turn pages, scroll, answer, hints; the rest go to the
/// page's live experiment. Afterwards the page's experiments learn what is hidden now.
pub fn update(app: &mut App, msg: Message) {
    update_page(app, msg);
    if let Some(Screen::Lesson(view)) = app.screens.last_mut() {
        view.sync_hidden();
    }
}

fn update_page(app: &mut App, msg: Message) {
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
                if crate::lesson::answer::parse_input(&text).is_none() {
                    let values = crate::lesson::answer::Values::none();
                    let (fb, _) =
                        q.question
                            .grade_typed_against(&text, Err(String::new()), &values);
                    q.feedback = Some(fb);
                    return;
                }
                // the answer at the values on screen is a job; it grades when it arrives
                let values = q.values(view.live.as_ref().map(|l| &l.1));
                q.input = None;
                q.ask(Intent::Grade(text), values);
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
                view.snap_to_question();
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
        // two rows a press: the least a text panel shows, so no line is skipped; never
        // further than the text's rows in the narrowest panel (58 columns at 60x18)
        Message::ScrollDown => {
            let most = view.text_rows(&app.theme, 58).rows.len();
            let most = u32::try_from(most).unwrap_or(u32::MAX);
            view.scroll = view.scroll.saturating_add(2).min(most);
        }
        Message::ScrollUp => view.scroll = view.scroll.saturating_sub(2),
        Message::ScrollRight => view.hscroll = view.hscroll.saturating_add(8).min(400),
        Message::ScrollLeft => view.hscroll = view.hscroll.saturating_sub(8),
        Message::Answer => {
            let values = view
                .question
                .as_ref()
                .map(|q| q.values(view.live.as_ref().map(|l| &l.1)));
            if let (Some(q), Some(values)) = (&mut view.question, values) {
                if q.question.design.is_some() {
                    // a design challenge: the answer is the design on the sliders, judged
                    // by a job
                    q.ask(Intent::Judge, values);
                } else {
                    q.input = Some(String::new());
                }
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
            let values = view
                .question
                .as_ref()
                .map(|q| q.values(view.live.as_ref().map(|l| &l.1)));
            if let (Some(q), Some(values)) = (&mut view.question, values) {
                q.revealed = true;
                if let Some(design) = &q.question.design {
                    let r = crate::lesson::design::reference_values(design);
                    q.feedback = Some((
                        format!("a design that meets it: {}", q.question.describe_values(&r)),
                        false,
                    ));
                } else {
                    q.ask(Intent::Reveal, values);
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
