//! A lesson page: its text, its live experiment and its question.

use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Paragraph, Widget, Wrap};

use crate::tui::app::{App, LessonView, QuestionState};
use crate::tui::text_layout::Rows;
use crate::tui::theme::Theme;
use crate::tui::widgets::slider;

use super::*;

pub(super) fn lesson_view(app: &App, v: &LessonView, header: Rect, body: Rect, buf: &mut Buffer) {
    let theme = &app.theme;
    let Some(pack) = &app.pack else { return };
    let Some(lesson) = pack.lessons.get(v.lesson) else {
        return;
    };
    // the page number always shows: a long title is cut to what is left of the header
    let prefix = format!(" Lesson {}/{}: ", v.lesson + 1, pack.lessons.len());
    let suffix = format!(" │ page {}/{} (n/p)", v.step + 1, lesson.steps.len());
    let room =
        (header.width as usize).saturating_sub(prefix.chars().count() + suffix.chars().count());
    let title = if lesson.title.chars().count() <= room {
        lesson.title.clone()
    } else {
        let cut: String = lesson.title.chars().take(room.saturating_sub(1)).collect();
        format!("{cut}…")
    };
    Paragraph::new(Line::from(vec![
        Span::styled(prefix, theme.dim()),
        Span::styled(title, theme.accent()),
        Span::styled(suffix, theme.dim()),
    ]))
    .render(header, buf);
    let side = v.live.is_some() || v.question.is_some();
    let live = v.live.as_ref().map(|x| &x.1);
    // beside the experiment only when there is one: a page with a question alone stacks the
    // question (its rows only) under the full-width text
    let wide = body.width >= 120 && live.is_some();
    // beside the experiment (>= 120 columns) the text gets half the width
    let (text_area, right) = if !side {
        (body, Rect::default())
    } else if wide {
        let [a, b] =
            Layout::horizontal([Constraint::Percentage(50), Constraint::Fill(1)]).areas(body);
        (a, b)
    } else {
        (body, body)
    };
    let q_want = v
        .question
        .as_ref()
        .map_or(0, |q| question_height(Some(q), right.width));
    let stacked = side && !wide;
    let rooms = if !stacked {
        Rooms::beside(live, v.question.is_some(), q_want, right)
    } else {
        // stacked, the question is the last panel: no bottom border
        let prompt = v.question.as_ref().map_or(0, |q| {
            wrapped_rows(
                &question_lines(q, &Theme::mono())[..1],
                (right.width as usize).saturating_sub(2),
            ) as u16
                + 1
        });
        Rooms::stacked(
            live,
            v.text_folded,
            (prompt, q_want.saturating_sub(1)),
            body,
        )
    };
    let text_area = if wide || !side { text_area } else { rooms.text };
    let title = match rooms.fold {
        Fold::Text => " text folded: z unfolds ".to_string(),
        Fold::Question => " j/k scroll, z: back to the question ".to_string(),
        _ if side && !wide => " j/k scroll, z fold ".to_string(),
        _ => " j/k scroll ".to_string(),
    };
    // laid out once per content and width, not per frame
    let rows = v.text_rows(theme, text_area.width.saturating_sub(2).max(1));
    if rooms.fold == Fold::TextAuto {
        let n = rows.rows.len();
        fold_hint(
            &format!("▸ the text ({n} lines) is folded to make room: z shows it"),
            theme,
            text_area,
            buf,
        );
    } else {
        text_panel(&rows, (v.scroll, v.hscroll), &title, theme, text_area, buf);
    }
    if !side {
        return;
    }
    if let Some((title, live)) = &v.live {
        let title = if v.live_pos.1 > 1 {
            format!("{title} [{}/{}, v: next]", v.live_pos.0, v.live_pos.1)
        } else {
            title.clone()
        };
        live_panel(live, theme, &title, app.frame, rooms.chart, buf);
        if rooms.sliders.height > 0 {
            slider::render(live, theme, "Sliders", rooms.sliders, buf);
        }
    }
    if let Some(q) = &v.question {
        if rooms.fold == Fold::Question {
            fold_hint(
                "▸ the question is folded while you read the text: z shows it",
                theme,
                rooms.question,
                buf,
            );
        } else {
            question_panel(q, v.question_pos, theme, rooms.question, !stacked, buf);
        }
    }
}

/// A folded panel: one line that says what is folded and how to show it.
fn fold_hint(text: &str, theme: &Theme, area: Rect, buf: &mut Buffer) {
    Paragraph::new(Line::from(Span::styled(text.to_string(), theme.accent()))).render(area, buf);
}

/// What a stacked page (below 120 columns) folds away.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
enum Fold {
    /// Nothing: every panel has its rows.
    #[default]
    None,
    /// The student folded the text (`z`): its panel is its title.
    Text,
    /// No room for the question's prompt and two lines of text: the text is one line saying
    /// so (`z` shows it).
    TextAuto,
    /// On such a page the student pressed `z`: the text takes the question's rows, the
    /// question is one line saying so (`z` shows it again).
    Question,
}

/// The areas of a lesson page's experiment: chart (with its metrics), sliders, question, and
/// the text when stacked.
#[derive(Debug, Clone, Copy, Default)]
struct Rooms {
    text: Rect,
    chart: Rect,
    sliders: Rect,
    question: Rect,
    fold: Fold,
}

impl Rooms {
    /// Stacked (below 120 columns): the room goes first to the focused slider, then to the
    /// chart (at least [`CHART_LEAST`] rows of plot) and its metrics, then to the question's
    /// prompt, two lines of text (`z` folds it to its title), the rest of the question; what
    /// is left goes to every slider, then the text, then the chart.
    /// When the prompt and two lines of text do not fit beside the chart, the text is folded
    /// to a line that says so ([`Fold::TextAuto`]); `z` then gives the text the question's
    /// rows instead ([`Fold::Question`]).
    /// `q` is the question's (least, wanted) height: its prompt, and all of it.
    fn stacked(live: Option<&Live>, folded: bool, q: (u16, u16), body: Rect) -> Rooms {
        let (q_least, q_want) = q;
        let h = body.height;
        let w = body.width;
        let (s_least, s_want, c_least) = match live {
            Some(l) => (
                slider::least_height(l, w),
                slider::wanted_height(l, w),
                chart_least_height(l, w),
            ),
            None => (0, 0, 0),
        };
        let text_least: u16 = if folded { 2 } else { 4 };
        let text_want = if folded {
            2
        } else if live.is_some() {
            (h * 30 / 100).clamp(5, 14)
        } else {
            h * 35 / 100
        };
        // a question shows its prompt (its title says the unit), then how to answer (the
        // status bar says that too) and the feedback
        let q_cap = if live.is_some() { 6 } else { h };
        let q_first = q_least.min(q_want).min(q_cap);
        let short = q_first > 0 && h.saturating_sub(s_least).saturating_sub(c_least) < q_first + 4;
        let mut left = h;
        let mut take = |want: u16| {
            let t = want.min(left);
            left -= t;
            t
        };
        let mut sliders = take(s_least);
        let mut chart = take(c_least);
        let (mut question, mut text, fold);
        if short && folded {
            // the student asked for the text: it gets the question's rows
            question = take(1);
            text = take(u16::MAX);
            fold = Fold::Question;
        } else if short {
            question = take(q_first);
            text = take(1);
            question += take(q_cap.saturating_sub(question));
            fold = Fold::TextAuto;
        } else {
            question = take(q_first);
            text = take(text_least);
            question += take(q_want.min(q_cap).saturating_sub(question));
            fold = if folded { Fold::Text } else { Fold::None };
        }
        sliders += take(s_want.saturating_sub(sliders));
        if fold == Fold::None || fold == Fold::Text {
            text += take(text_want.saturating_sub(text));
        }
        let rest = take(u16::MAX);
        if live.is_some() {
            chart += rest;
        } else {
            text += rest;
        }
        Rooms {
            fold,
            ..Rooms::column(body, [text, chart, sliders, question])
        }
    }

    /// Text, chart, sliders and question one under the other in `area`, `rows` high each.
    fn column(area: Rect, rows: [u16; 4]) -> Rooms {
        let [text, chart, sliders, question] =
            Layout::vertical(rows.map(Constraint::Length)).areas(area);
        Rooms {
            text,
            chart,
            sliders,
            question,
            fold: Fold::None,
        }
    }

    /// Beside the text (>= 120 columns): the question takes its rows (at most half), the
    /// sliders theirs while the chart keeps [`CHART_LEAST`] rows, the chart the rest.
    fn beside(live: Option<&Live>, has_question: bool, q_want: u16, right: Rect) -> Rooms {
        let h = right.height;
        let w = right.width;
        let Some(l) = live else {
            return Rooms {
                question: if has_question { right } else { Rect::default() },
                ..Rooms::default()
            };
        };
        let q = q_want.min(h / 2);
        let rest = h - q;
        let s_least = slider::least_height(l, w);
        let c_least = chart_least_height(l, w);
        let sliders = slider::wanted_height(l, w)
            .min(rest.saturating_sub(c_least))
            .max(s_least.min(rest));
        Rooms::column(right, [0, rest - sliders, sliders, q])
    }
}

pub(super) use crate::tui::markdown::wrapped_rows;

/// The page's text, scrolled: the rows in view of its layout (prose wrapped; equations and
/// matrices whole, scrolled sideways by `scroll.1` columns, with `→` where a line goes on past
/// the panel). A "more below" marker on the bottom border while the text goes on past the
/// panel. Only the rows on screen are drawn, so a frame costs the same for any length of text.
fn text_panel(
    rows: &Rows,
    scroll: (u32, u16),
    title: &str,
    theme: &Theme,
    area: Rect,
    buf: &mut Buffer,
) {
    let inner_w = area.width.saturating_sub(2).max(1);
    let total = rows.rows.len();
    let shown = usize::from(area.height.saturating_sub(2));
    // past the end (a wider panel than the one the scroll was capped for): the last rows
    let top = (scroll.0 as usize).min(total.saturating_sub(shown));
    let cut = rows.widest_whole > usize::from(inner_w) + usize::from(scroll.1);
    let mut block = Block::default()
        .borders(Borders::ALL)
        .title(Span::styled(title.to_string(), theme.dim()));
    if total > top + shown && area.height > 2 {
        let below = total - top - shown;
        block = block.title_bottom(Line::from(Span::styled(
            format!(" ↓ {below} more lines (j) "),
            theme.accent(),
        )));
    } else if top > 0 && area.height > 2 {
        block = block.title_bottom(Line::from(Span::styled(" ↑ k: back up ", theme.dim())));
    }
    if cut || scroll.1 > 0 {
        block = block
            .title_bottom(Line::from(Span::styled(" { } sideways ", theme.dim())).right_aligned());
    }
    let inner = block.inner(area);
    block.render(area, buf);
    for (k, row) in rows
        .rows
        .iter()
        .skip(top)
        .take(usize::from(inner.height))
        .enumerate()
    {
        let y = inner.y + k as u16;
        let r = Rect {
            y,
            height: 1,
            ..inner
        };
        if row.whole {
            Paragraph::new(row.line.clone())
                .scroll((0, scroll.1))
                .render(r, buf);
            // a line that goes on past the panel ends in an arrow
            if row.line.width() > usize::from(inner_w) + usize::from(scroll.1) {
                buf.set_string(inner.right() - 1, y, "→", theme.accent());
            }
        } else {
            crate::tui::text_layout::draw_row(&row.line, r, buf);
        }
    }
}

fn question_lines(q: &QuestionState, theme: &Theme) -> Vec<Line<'static>> {
    let mut lines = vec![Line::from(Span::styled(
        q.question.prompt.clone(),
        theme.title(),
    ))];
    let unit = crate::tui::screens::lesson::unit_or_dimensionless(&q.question.unit);
    match &q.input {
        Some(t) => lines.push(Line::from(vec![
            Span::raw("answer: "),
            Span::styled(format!("{t}▏"), theme.accent()),
            Span::raw(format!(" {unit}   (Enter to check, Esc to cancel)")),
        ])),
        None => lines.push(Line::from(Span::styled(
            if q.question.design.is_some() {
                "a: judge the design on the sliders   h: hint   x: show a design that meets it"
                    .to_string()
            } else if q.question.unit.is_empty() {
                "a: type your answer (a dimensionless number)   h: hint   x: show the answer"
                    .to_string()
            } else {
                format!("a: type your answer in {unit}   h: hint   x: show the answer")
            },
            theme.dim(),
        ))),
    }
    if let Some((text, right)) = &q.feedback {
        lines.push(Line::from(Span::styled(
            text.clone(),
            if *right { theme.good() } else { theme.error() },
        )));
    } else if let Some(set) = &q.snapped {
        lines.push(Line::from(Span::styled(
            format!("the sliders are at this question's values: {set}"),
            theme.dim(),
        )));
    }
    for (i, h) in q.question.hints.iter().take(q.hints).enumerate() {
        lines.push(Line::from(Span::styled(
            format!("hint {}: {h}", i + 1),
            theme.warning(),
        )));
    }
    if q.revealed && !q.question.explanation.is_empty() {
        lines.push(Line::from(Span::raw(q.question.explanation.clone())));
    }
    lines
}

/// The question's lines for a panel `rows` high and `width` wide: all of them when they fit;
/// else the line saying what the sliders snapped to goes, then the how-to-answer line goes when feedback, hints or an explanation follow it (the
/// status bar names the keys), and then the prompt is cut to the rows the rest leaves it (at
/// least one, ending in "…"), so that the feedback of the last attempt is always in view.
fn fitted_question_lines(
    q: &QuestionState,
    theme: &Theme,
    width: usize,
    rows: usize,
) -> Vec<Line<'static>> {
    let mut lines = question_lines(q, theme);
    if wrapped_rows(&lines, width) <= rows {
        return lines;
    }
    // what the sliders snapped to goes first (the feedback names the values again)
    if q.feedback.is_none() && q.snapped.is_some() && lines.len() > 2 {
        lines.remove(2);
        if wrapped_rows(&lines, width) <= rows {
            return lines;
        }
    }
    if lines.len() > 2 {
        lines.remove(1);
    }
    let rest = wrapped_rows(&lines[1..], width);
    let room = rows.saturating_sub(rest).max(1);
    if let Some(prompt) = lines.first_mut() {
        if wrapped_rows(std::slice::from_ref(prompt), width) > room {
            let text: String = prompt.spans.iter().map(|s| s.content.as_ref()).collect();
            let style = prompt.spans.first().map(|s| s.style).unwrap_or_default();
            *prompt = Line::from(Span::styled(cut_to_rows(&text, width, room), style));
        }
    }
    lines
}

/// The longest start of `text` that word-wraps into `rows` rows of `width`, with "…" at
/// its end.
fn cut_to_rows(text: &str, width: usize, rows: usize) -> String {
    let fits = |t: &str| wrapped_rows(&[Line::from(t.to_string())], width.max(1)) <= rows;
    let words: Vec<&str> = text.split_inclusive(' ').collect();
    let mut out = String::new();
    for w in words {
        let next = format!("{out}{w}");
        if !fits(&format!("{}…", next.trim_end())) {
            break;
        }
        out = next;
    }
    format!("{}…", out.trim_end())
}

fn question_height(q: Option<&QuestionState>, width: u16) -> u16 {
    let Some(q) = q else { return 0 };
    let w = width.saturating_sub(2).max(1) as usize;
    let lines = question_lines(q, &Theme::mono());
    wrapped_rows(&lines, w) as u16 + 2
}

fn question_panel(
    q: &QuestionState,
    pos: (usize, usize),
    theme: &Theme,
    area: Rect,
    bottom: bool,
    buf: &mut Buffer,
) {
    let mut title = if pos.1 > 1 {
        format!(" Question {}/{} (w: next) ", pos.0, pos.1)
    } else {
        " Question ".to_string()
    };
    if !q.question.unit.is_empty() {
        title.push_str(&format!("· answer in {} ", q.question.unit));
    }
    let borders = if bottom {
        Borders::ALL
    } else {
        Borders::TOP | Borders::LEFT | Borders::RIGHT
    };
    let inner_w = area.width.saturating_sub(2) as usize;
    let inner_h = area.height.saturating_sub(if bottom { 2 } else { 1 }) as usize;
    Paragraph::new(fitted_question_lines(q, theme, inner_w, inner_h))
        .wrap(Wrap { trim: true })
        .block(
            Block::default()
                .borders(borders)
                .title(Span::styled(title, theme.title())),
        )
        .render(area, buf);
}
