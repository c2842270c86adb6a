//! Rendering: a pure function of the app state into a frame. Nothing here changes state.

use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Paragraph, Widget, Wrap};
use ratatui::Frame;

use super::app::{
    output_pages, App, Choice, Home, Lab, LessonView, Live, QuestionState, Screen, ZOOMS,
};
use super::keys;
use super::theme::Theme;
use super::widgets::chart::{self, BodePart};
use super::widgets::{help, modes, slider};
use crate::experiment::Outcome;

/// Draws the app into a frame.
pub fn view(app: &App, frame: &mut Frame) {
    let area = frame.area();
    render(app, area, frame.buffer_mut());
}

/// Draws the app into any area of a buffer.
pub fn render(app: &App, area: Rect, buf: &mut Buffer) {
    let theme = &app.theme;
    if area.width < help::MIN_WIDTH || area.height < help::MIN_HEIGHT {
        help::too_small(theme, area, buf);
        return;
    }
    let [header, body, status] = Layout::vertical([
        Constraint::Length(1),
        Constraint::Fill(1),
        Constraint::Length(1),
    ])
    .areas(area);
    match app.screen() {
        Some(Screen::Lab(lab)) => lab_view(app, lab, header, body, buf),
        Some(Screen::Home(home)) => home_view(app, home, header, body, buf),
        Some(Screen::Lesson(v)) => lesson_view(app, v, header, body, buf),
        None => {}
    }
    status_bar(app, status, buf);
    if app.help {
        help::overlay(&keys::help_sections(app), theme, area, buf);
    }
}

fn status_bar(app: &App, area: Rect, buf: &mut Buffer) {
    let theme = &app.theme;
    if let Some(n) = &app.notice {
        Paragraph::new(Line::from(Span::styled(format!(" {n}"), theme.warning())))
            .render(area, buf);
        return;
    }
    let mut spans: Vec<Span> = Vec::new();
    let mut used = 0usize;
    for (k, what) in keys::status_hints(app) {
        let len = k.chars().count() + what.chars().count() + 3;
        if used + len > area.width as usize {
            break;
        }
        used += len;
        spans.push(Span::styled(format!(" {k} "), theme.key()));
        spans.push(Span::raw(format!(" {what}")));
    }
    Paragraph::new(Line::from(spans)).render(area, buf);
}

fn lab_header(app: &App, lab: &Lab, area: Rect, buf: &mut Buffer) {
    let theme = &app.theme;
    let mut spans = Vec::new();
    if area.width >= 100 {
        spans.push(Span::styled(" suspension-lab ", theme.title()));
        spans.push(Span::styled("│", theme.dim()));
    }
    spans.extend([
        Span::raw(" "),
        Span::styled(
            format!(
                "{} ",
                if area.width >= 140 {
                    &lab.model.title
                } else {
                    &lab.model.id
                }
            ),
            theme.accent(),
        ),
        Span::styled("│", theme.dim()),
    ]);
    let narrow = area.width < 140;
    for (i, c) in Choice::ALL.iter().enumerate() {
        let text = if narrow {
            format!(" {}:{}", i + 1, c.label())
        } else {
            format!(" {} {} ", i + 1, c.label())
        };
        if *c == lab.choice {
            spans.push(Span::styled(text, theme.focus()));
        } else {
            spans.push(Span::raw(text));
        }
    }
    if !matches!(lab.choice, Choice::Bode | Choice::Modes) {
        spans.push(Span::styled(
            if narrow { " │ " } else { "│ solver " },
            theme.dim(),
        ));
        spans.push(Span::styled(lab.method.name(), theme.title()));
    }
    Paragraph::new(Line::from(spans)).render(area, buf);
}

fn lab_view(app: &App, lab: &Lab, header: Rect, body: Rect, buf: &mut Buffer) {
    lab_header(app, lab, header, buf);
    let live = &lab.live;
    let (chart_area, panel) = split(live, body);
    let title = match lab.choice {
        Choice::Bode => match &live.result {
            Ok(Outcome::Bode(fr)) => format!("Bode: {} → {} (o: next output)", fr.from, fr.to),
            _ => "Bode".into(),
        },
        c => c.title().to_string(),
    };
    live_panel(live, &app.theme, &title, app.frame, chart_area, buf);
    slider::render(
        live,
        &app.theme,
        &format!("Parameters of {}", lab.model.id),
        panel,
        buf,
    );
}

/// Chart beside the sliders when wide (>= 120 columns), above them otherwise.
pub fn split(live: &Live, body: Rect) -> (Rect, Rect) {
    if body.width >= 120 {
        let [a, b] = Layout::horizontal([Constraint::Fill(1), Constraint::Length(46)]).areas(body);
        (a, b)
    } else {
        let want =
            slider::wanted_height(live, body.width).min((body.height / 2).saturating_sub(2).max(5));
        let [a, b] = Layout::vertical([Constraint::Fill(1), Constraint::Length(want)]).areas(body);
        (a, b)
    }
}

/// The chart panel of a live experiment: its result, or why there is none.
pub fn live_panel(
    live: &Live,
    theme: &Theme,
    title: &str,
    frame: u64,
    area: Rect,
    buf: &mut Buffer,
) {
    if area.width == 0 || area.height == 0 {
        return;
    }
    let mut title_spans = vec![Span::styled(format!(" {title} "), theme.title())];
    if let Ok(Outcome::Series(s)) = &live.result {
        let pages = output_pages(s).len();
        if pages > 1 {
            title_spans.push(Span::styled(
                format!("outputs {}/{pages} (o) ", live.page % pages + 1),
                theme.dim(),
            ));
        }
        let z = ZOOMS.get(live.zoom).copied().unwrap_or(1.0);
        if z < 1.0 {
            let t_end = s.t.last().copied().unwrap_or(0.0);
            title_spans.push(Span::styled(
                format!("window {} s (+/-) ", crate::fmt_sig(t_end * z, 3)),
                theme.dim(),
            ));
        }
    }
    if live.pending.is_some() {
        // the chart on screen is of the previous values; the new solve is on its way
        title_spans.push(Span::styled("solving… ", theme.accent()));
    }
    let block = Block::default()
        .borders(Borders::ALL)
        .title(Line::from(title_spans));
    let inner = block.inner(area);
    block.render(area, buf);
    if inner.width == 0 || inner.height == 0 {
        return;
    }
    match &live.result {
        // a new experiment whose first solve has not arrived yet: nothing to show
        Err(msg) if msg.is_empty() && live.pending.is_some() => {}
        Err(msg) => {
            let text = vec![
                Line::from(Span::styled(
                    "This experiment cannot be computed:",
                    theme.error(),
                )),
                Line::from(Span::styled(msg.clone(), theme.error())),
                Line::from(""),
                Line::from(Span::styled(
                    "Change a slider, or press r (R: all) to reset.",
                    theme.dim(),
                )),
            ];
            Paragraph::new(text)
                .wrap(Wrap { trim: true })
                .render(inner, buf);
        }
        Ok(Outcome::Series(s)) => {
            let pages = output_pages(s);
            let page = pages
                .get(live.page % pages.len().max(1))
                .cloned()
                .unwrap_or_default();
            let ghost = match &live.ghost {
                Some(Outcome::Series(g)) => Some(g),
                _ => None,
            };
            let warn: Vec<Line> = s
                .warnings
                .iter()
                .map(|w| Line::from(Span::styled(format!("⚠ {w}"), theme.warning())))
                .collect();
            let inner = match &live.comparison {
                Some(c) => comparison_table(c, theme, inner, buf),
                None => inner,
            };
            let chart_area = with_messages(warn, inner, buf);
            if live.comparison.is_some() && chart_area.height < 6 {
                return;
            }
            let z = ZOOMS.get(live.zoom).copied().unwrap_or(1.0);
            let plot = chart::series_plot(s, ghost, &page, z, chart_area.width as usize);
            chart::render(&plot, theme, chart_area, buf);
        }
        Ok(Outcome::Bode(fr)) => {
            let ghost = match &live.ghost {
                Some(Outcome::Bode(g)) => Some(g),
                _ => None,
            };
            let peaks: Vec<String> = fr
                .peaks
                .iter()
                .take(3)
                .map(|p| {
                    if p.unbounded {
                        // an undamped mode: |G| is infinite there, no dB value to show
                        format!("{} Hz unbounded", crate::fmt_sig(p.f_hz, 3))
                    } else {
                        format!(
                            "{} Hz {} dB",
                            crate::fmt_sig(p.f_hz, 3),
                            crate::fmt_sig(p.magnitude_db, 3)
                        )
                    }
                })
                .collect();
            let info = if peaks.is_empty() {
                "no resonance peak".to_string()
            } else {
                format!("peaks: {}", peaks.join(", "))
            };
            let chart_area = with_messages(
                vec![Line::from(Span::styled(info, theme.dim()))],
                inner,
                buf,
            );
            let cols = chart_area.width as usize;
            if chart_area.height >= 16 {
                let [top, bottom] =
                    Layout::vertical([Constraint::Percentage(60), Constraint::Percentage(40)])
                        .areas(chart_area);
                chart::render(
                    &chart::bode_plot(fr, ghost, BodePart::Magnitude, cols),
                    theme,
                    top,
                    buf,
                );
                chart::render(
                    &chart::bode_plot(fr, ghost, BodePart::Phase, cols),
                    theme,
                    bottom,
                    buf,
                );
            } else {
                chart::render(
                    &chart::bode_plot(fr, ghost, BodePart::Magnitude, cols),
                    theme,
                    chart_area,
                    buf,
                );
            }
        }
        Ok(Outcome::Modes(m)) => {
            modes::render(m, &live.geometry, live.mode, frame, theme, inner, buf);
        }
    }
}

/// Draws message lines at the top of `area` (at most half of it) and returns the rest.
/// The metrics table of a `compare` directive at the top of `area`; returns the rest.
fn comparison_table(
    c: &Result<Vec<crate::control::compare::RunMetrics>, String>,
    theme: &Theme,
    area: Rect,
    buf: &mut Buffer,
) -> Rect {
    let rows = match c {
        Err(e) => {
            return with_messages(
                vec![Line::from(Span::styled(
                    format!("comparison: {e}"),
                    theme.error(),
                ))],
                area,
                buf,
            )
        }
        Ok(r) => r,
    };
    type Get = fn(&crate::control::compare::RunMetrics) -> Option<f64>;
    // the tyre load's % of the static load and the force RMS share their rows: at 80x24 the
    // table has 11 lines
    let metrics: [(&str, Get); 10] = [
        ("accel peak|y| m/s²", |r| Some(r.body_accel_peak)),
        ("accel RMS m/s²", |r| Some(r.body_accel_rms)),
        ("body peak|y| m", |r| Some(r.body_peak)),
        ("settling 2% s", |r| r.body_settling_time),
        ("travel peak|y| m", |r| Some(r.travel_peak)),
        ("travel RMS m", |r| Some(r.travel_rms)),
        ("tyre defl peak|y| m", |r| Some(r.tire_deflection_peak)),
        ("tyre load RMS N (%)", |r| r.tire_load_rms),
        ("tyre lift-off % t", |r| r.lift_off_pct),
        ("force peak|y|/RMS N", |r| Some(r.force_peak)),
    ];
    let cell = |s: String| format!(" {s:>10}");
    let mut lines = vec![Line::from(Span::styled(
        format!(
            "{:<20}{}",
            "metric",
            rows.iter()
                .map(|r| cell(r.label.chars().take(10).collect()))
                .collect::<String>()
        ),
        theme.title(),
    ))];
    // settling counts from the first input event: say which when it is not t = 0
    let t0 = rows.first().map_or(0.0, |r| r.settling_from);
    let settle_name = if t0 > 0.0 {
        format!("settle s from {}", crate::fmt_sig(t0, 3))
    } else {
        "settling 2% s".to_string()
    };
    for (name, get) in metrics {
        let name = if name.starts_with("settling") {
            settle_name.as_str()
        } else {
            name
        };
        let mut text = format!("{name:<20}");
        for r in rows {
            text.push_str(&cell(match get(r) {
                Some(v) if name.starts_with("tyre load") => match r.tire_load_rms_pct {
                    Some(p) => format!("{} ({}%)", crate::fmt_sig(v, 3), crate::fmt_sig(p, 2)),
                    None => crate::fmt_sig(v, 4),
                },
                Some(v) if name.starts_with("force") => {
                    format!(
                        "{}/{}",
                        crate::fmt_sig(v, 3),
                        crate::fmt_sig(r.force_rms, 3)
                    )
                }
                Some(v) => crate::fmt_sig(v, 4),
                None if r.body_settling == "not_settled" && name.starts_with("settl") => {
                    "unsettled".into()
                }
                None => "–".into(),
            }));
        }
        lines.push(Line::from(text));
    }
    // the table is what a compare page is about: it gets the room first
    let h = (lines.len() as u16).min(area.height);
    let [top, rest] = Layout::vertical([Constraint::Length(h), Constraint::Fill(1)]).areas(area);
    Paragraph::new(lines).render(top, buf);
    rest
}

fn with_messages(lines: Vec<Line>, area: Rect, buf: &mut Buffer) -> Rect {
    if lines.is_empty() || area.height < 2 {
        return area;
    }
    let w = area.width.max(1) as usize;
    let needed: usize = lines.iter().map(|l| l.width().div_ceil(w).max(1)).sum();
    let h = (needed as u16).min(area.height / 2);
    let [top, rest] = Layout::vertical([Constraint::Length(h), Constraint::Fill(1)]).areas(area);
    Paragraph::new(lines)
        .wrap(Wrap { trim: true })
        .render(top, buf);
    rest
}

fn home_view(app: &App, home: &Home, header: Rect, body: Rect, buf: &mut Buffer) {
    let theme = &app.theme;
    let Some(pack) = &app.pack else { return };
    Paragraph::new(Line::from(vec![
        Span::styled(" suspension-lab ", theme.title()),
        Span::styled("│ ", theme.dim()),
        Span::styled(pack.title.clone(), theme.accent()),
    ]))
    .render(header, buf);
    let mut lines: Vec<Line> = Vec::new();
    for (i, l) in pack.lessons.iter().enumerate() {
        let p = app.progress.lessons.get(&l.id);
        let total = l.questions().count();
        let right = p
            .map(|p| p.questions.values().filter(|q| q.correct).count())
            .unwrap_or(0);
        let status = match p {
            Some(p) if p.completed => "✓ done       ".to_string(),
            Some(p) => format!(
                "… page {}/{}",
                (p.step + 1).min(l.steps.len().max(1)),
                l.steps.len()
            ),
            None => "  new        ".to_string(),
        };
        let score = if total > 0 {
            format!("{right}/{total} questions")
        } else {
            String::new()
        };
        let minutes = l.minutes.map(|m| format!("{m} min")).unwrap_or_default();
        let title: String = if l.title.chars().count() > 44 {
            l.title
                .chars()
                .take(43)
                .chain(std::iter::once('…'))
                .collect()
        } else {
            l.title.clone()
        };
        let text = format!(
            " {:>2}. {:<44} {:<13} {:<14} {}",
            i + 1,
            title,
            status,
            score,
            minutes
        );
        let style = if i == home.selected {
            theme.focus()
        } else {
            ratatui::style::Style::new()
        };
        lines.push(Line::from(Span::styled(text, style)));
    }
    lines.push(Line::default());
    lines.push(Line::from(Span::styled(
        " Sandbox: one model, every parameter a slider",
        theme.title(),
    )));
    for (j, m) in pack.catalog.models.iter().enumerate() {
        let i = pack.lessons.len() + j;
        let text = format!("     {:<20} {}", m.id, m.title);
        let style = if i == home.selected {
            theme.focus()
        } else {
            ratatui::style::Style::new()
        };
        lines.push(Line::from(Span::styled(text, style)));
    }
    // keep the selection visible
    let sel_line = if home.selected < pack.lessons.len() {
        home.selected
    } else {
        home.selected + 2
    };
    let inner_h = body.height.saturating_sub(2) as usize;
    let scroll = sel_line.saturating_sub(inner_h.saturating_sub(1)) as u16;
    Paragraph::new(lines)
        .scroll((scroll, 0))
        .block(Block::default().borders(Borders::ALL).title(Span::styled(
            " Lessons (Enter opens, resumes where you left) ",
            theme.title(),
        )))
        .render(body, buf);
}

fn lesson_view(app: &App, v: &LessonView, header: Rect, body: Rect, buf: &mut Buffer) {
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
    Paragraph::new(crate::tui::screens::lesson::text_lines(&v.text, theme))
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
    let unit = &q.question.unit;
    match &q.input {
        Some(t) => lines.push(Line::from(vec![
            Span::raw("answer: "),
            Span::styled(format!("{t}▏"), theme.accent()),
            Span::raw(format!(" {unit}   (Enter to check, Esc to cancel)")),
        ])),
        None => lines.push(Line::from(Span::styled(
            format!("a: type your answer in {unit}   h: hint   x: show the answer"),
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
