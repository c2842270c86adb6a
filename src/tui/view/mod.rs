//! Rendering: a pure function of the app state into a frame. Nothing here changes state.

mod home;
mod lesson;
mod sandbox;

use home::home_view;
use lesson::lesson_view;
use sandbox::lab_view;

use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Paragraph, Widget, Wrap};
use ratatui::Frame;

use crate::experiment::Outcome;
use crate::tui::app::{output_pages, App, Live, Screen, ZOOMS};
use crate::tui::keys;
use crate::tui::theme::Theme;
use crate::tui::widgets::chart::{self, BodePart};
use crate::tui::widgets::{help, modes, slider};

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
                Some(_) if live.hides("compare") => with_messages(
                    vec![Line::from(Span::styled(
                        "comparison: hidden until you answer the question (a: answer, x: reveal)",
                        theme.dim(),
                    ))],
                    inner,
                    buf,
                ),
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
            let info = if live.hides("peaks") {
                "peaks: hidden until you answer the question (a: answer, x: reveal)".to_string()
            } else if peaks.is_empty() {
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
        Ok(Outcome::Modes(_)) if live.hides("modes") => {
            Paragraph::new(Line::from(Span::styled(
                "The modes table is hidden until you answer the question (a: answer, x: reveal).",
                theme.dim(),
            )))
            .wrap(Wrap { trim: true })
            .render(inner, buf);
        }
        Ok(Outcome::Modes(m)) => {
            modes::render(m, &live.geometry, live.mode, frame, theme, inner, buf);
        }
    }
}

/// Draws message lines at the top of `area` (at most half of it) and returns the rest.
/// The metrics table of a `compare` directive at the top of `area`; returns the rest.
fn comparison_table(
    c: &Result<Vec<crate::scenario::compare::RunMetrics>, String>,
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
    type Get = fn(&crate::scenario::compare::RunMetrics) -> Option<f64>;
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
