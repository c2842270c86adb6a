//! A lesson page: its text, its live experiment and its question.

use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Paragraph, Widget, Wrap};

use crate::tui::app::{App, LessonView, QuestionState};
use crate::tui::theme::Theme;
use crate::tui::widgets::slider;

use super::*;

pub(super) fn lesson_view(app: &App, v: &LessonView, header: Rect, body: Rect, buf: &mut Buffer) {
    let theme = &app.theme;
    let Some(pack) = &app.pack else { return };
    let Some(lesson) = pack.lessons.get(v.lesson) else {
        return;
    };
    Paragraph::new(Line::from(vec![
        Span::styled(
            format!(" Lesson {}/{}: ", v.lesson + 1, pack.lessons.len()),
            theme.dim(),
        ),
        Span::styled(lesson.title.clone(), theme.accent()),
        Span::styled(
            format!(" │ page {}/{} (n/p)", v.step + 1, lesson.steps.len()),
            theme.dim(),
        ),
    ]))
    .render(header, buf);
    let side = v.live.is_some() || v.question.is_some();
    let (text_area, right) = if !side {
        (body, Rect::default())
    } else if body.width >= 120 {
        let [a, b] =
            Layout::horizontal([Constraint::Percentage(42), Constraint::Fill(1)]).areas(body);
        (a, b)
    } else {
        // stacked (80x24): the experiment gets the room; the text scrolls (j/k)
        let text_h = if v.text_folded {
            3
        } else if v.live.is_some() {
            (body.height * 30 / 100).clamp(5, 14)
        } else {
            body.height * 35 / 100
        };
        let [a, b] =
            Layout::vertical([Constraint::Length(text_h), Constraint::Fill(1)]).areas(body);
        (a, b)
    };
    Paragraph::new(crate::tui::screens::lesson::text_lines(
        &v.shown_text(),
        theme,
    ))
    .wrap(Wrap { trim: false })
    .scroll((v.scroll, 0))
    .block(Block::default().borders(Borders::ALL).title(Span::styled(
        if v.text_folded {
            " text folded: z unfolds "
        } else if side && body.width < 120 {
            " j/k scroll, z fold "
        } else {
            " j/k scroll "
        },
        theme.dim(),
    )))
    .render(text_area, buf);
    if !side {
        return;
    }
    let q_height = match &v.question {
        // beside a chart a question takes a quarter until it is answered, then half (the
        // explanation is worth reading)
        Some(q) if v.live.is_some() && body.width < 120 => {
            let share = if q.feedback.is_some() { 2 } else { 4 };
            question_height(Some(q), right.width).min((right.height / share).max(4))
        }
        Some(q) => question_height(Some(q), right.width).min(right.height / 2),
        None => 0,
    };
    let [live_area, q_area] =
        Layout::vertical([Constraint::Fill(1), Constraint::Length(q_height)]).areas(right);
    if let Some((title, live)) = &v.live {
        let want = if live.sliders.is_empty() {
            0
        } else {
            slider::wanted_height(live, live_area.width).min((live_area.height / 3).max(3))
        };
        let [chart_area, panel] =
            Layout::vertical([Constraint::Fill(1), Constraint::Length(want)]).areas(live_area);
        let title = if v.live_pos.1 > 1 {
            format!("{title} [{}/{}, v: next]", v.live_pos.0, v.live_pos.1)
        } else {
            title.clone()
        };
        live_panel(live, theme, &title, app.frame, chart_area, buf);
        if want > 0 {
            slider::render(live, theme, "Sliders", panel, buf);
        }
    }
    if let Some(q) = &v.question {
        question_panel(
            q,
            v.question_pos,
            theme,
            if v.live.is_some() { q_area } else { right },
            buf,
        );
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

fn question_height(q: Option<&QuestionState>, width: u16) -> u16 {
    let Some(q) = q else { return 0 };
    let w = width.saturating_sub(2).max(1) as usize;
    let lines = question_lines(q, &Theme::mono());
    let n: usize = lines.iter().map(|l| l.width().div_ceil(w).max(1)).sum();
    n as u16 + 2
}

fn question_panel(
    q: &QuestionState,
    pos: (usize, usize),
    theme: &Theme,
    area: Rect,
    buf: &mut Buffer,
) {
    let title = if pos.1 > 1 {
        format!(" Question {}/{} (w: next) ", pos.0, pos.1)
    } else {
        " Question ".to_string()
    };
    Paragraph::new(question_lines(q, theme))
        .wrap(Wrap { trim: true })
        .block(
            Block::default()
                .borders(Borders::ALL)
                .title(Span::styled(title, theme.title())),
        )
        .render(area, buf);
}
