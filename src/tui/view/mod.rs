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
use ratatui::widgets::{Paragraph, Widget, Wrap};
use ratatui::Frame;

use crate::experiment::Outcome;
use crate::tui::app::{App, Live, Screen, ZOOMS};
use crate::tui::error::ChartError;
use crate::tui::keys;
use crate::tui::theme::Theme;
use crate::tui::widgets::chart::{self, BodePart};
use crate::tui::widgets::{help, metrics, modes, poles, slider};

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
        // the focused slider, then the chart's rows and metrics, then every slider
        let want = slider::wanted_height(live, body.width)
            .min(
                body.height
                    .saturating_sub(chart_least_height(live, body.width)),
            )
            .max(slider::least_height(live, body.width));
        let [a, b] = Layout::vertical([Constraint::Fill(1), Constraint::Length(want)]).areas(body);
        (a, b)
    }
}

/// Rows of plot a chart keeps before its metrics, the sliders' extra rows or the text get any
/// (legend, curves, axis and its labels).
pub const CHART_LEAST: u16 = 8;

/// The least height of a live panel: borders, [`CHART_LEAST`] rows of chart and the lines
/// under it (metrics, Bode peaks, the comparison table, the cursor's reading).
pub fn chart_least_height(live: &Live, width: u16) -> u16 {
    // a comparison table's further rows come from the chart's extra room
    let under = under_chart_lines(live, &Theme::mono(), width.saturating_sub(2)).len() as u16;
    2 + CHART_LEAST + under.min(4)
}

/// The lines under a live panel's chart: the metrics of every drawn output (time response),
/// the peaks (Bode), the comparison table with % change against passive (`compare`), and the
/// cursor's reading of every curve.
pub fn under_chart_lines(live: &Live, theme: &Theme, width: u16) -> Vec<Line<'static>> {
    let mut lines = Vec::new();
    // what a question of the page hides until it is answered (the cursor's reading too: it
    // would read the hidden numbers off the curves)
    let hidden = |what: &str| {
        let long = format!("{what}: hidden until you answer the question (a: answer, x: reveal)");
        let text = if long.chars().count() <= width as usize {
            long
        } else {
            format!("{what}: hidden until you answer (a: answer, x: reveal)")
        };
        Line::from(Span::styled(text, theme.dim()))
    };
    match &live.result {
        Ok(Outcome::Series(s)) => {
            let page = current_page(live, s);
            match &live.comparison {
                Some(_) if live.hides("compare") => lines.push(hidden("comparison")),
                Some(c) => lines.extend(comparison_lines(c, theme)),
                None if live.hides("metrics") => lines.push(hidden("metrics")),
                None => lines.extend(metrics::series_lines(s, &page, theme, width)),
            }
            let concealed = live.hides("metrics") || live.hides("compare");
            if let (Some(c), false) = (live.cursor, concealed) {
                lines.push(cursor_line(live, s, &page, c, theme, width));
            }
        }
        Ok(Outcome::Bode(fr)) => {
            if live.hides("peaks") {
                lines.push(hidden("peaks"));
            } else {
                lines.push(Line::from(Span::styled(
                    metrics::bode_text(fr),
                    theme.dim(),
                )));
                if let Some(c) = live.cursor {
                    lines.push(bode_cursor_line(live, fr, c, theme));
                }
            }
        }
        _ => {}
    }
    lines
}

/// The outputs drawn on the current page of a series.
fn current_page(live: &Live, s: &crate::experiment::Series) -> Vec<usize> {
    let pages = live.pages(s);
    pages
        .get(live.page % pages.len().max(1))
        .cloned()
        .unwrap_or_default()
}

/// The time at the cursor (a fraction of the zoomed window).
fn cursor_time(live: &Live, s: &crate::experiment::Series, c: f64) -> f64 {
    let z = ZOOMS.get(live.zoom).copied().unwrap_or(1.0);
    s.t.last().copied().unwrap_or(0.0) * z * c
}

/// Linear interpolation of `y(t)` at `at`.
fn value_at(t: &[f64], y: &[f64], at: f64) -> Option<f64> {
    let n = t.len().min(y.len());
    if n == 0 {
        return None;
    }
    let k = t[..n].partition_point(|v| *v < at);
    if k == 0 {
        return Some(y[0]);
    }
    if k >= n {
        return Some(y[n - 1]);
    }
    let (t0, t1) = (t[k - 1], t[k]);
    let u = if t1 > t0 { (at - t0) / (t1 - t0) } else { 0.0 };
    Some(y[k - 1] + u * (y[k] - y[k - 1]))
}

/// "t = 1.23 s │ body 12.3 mm │ wheel … │ 1: body …": every drawn and pinned curve at the cursor.
fn cursor_line(
    live: &Live,
    s: &crate::experiment::Series,
    page: &[usize],
    c: f64,
    theme: &Theme,
    _width: u16,
) -> Line<'static> {
    let at = cursor_time(live, s, c);
    let mut parts = vec![format!("┊ t = {} s", crate::fmt_sig(at, 3))];
    for &i in page {
        let Some((name, unit, y)) = s.outputs.get(i) else {
            continue;
        };
        if let Some(v) = value_at(&s.t, y, at) {
            let sc = metrics::scale(unit, y.iter().fold(0.0f64, |m, v| m.max(v.abs())));
            parts.push(format!("{name} {} {}", metrics::show(v, &sc), sc.unit));
        }
        for (k, (_, p)) in live.pins.iter().enumerate() {
            if let Outcome::Series(p) = p {
                if let Some(v) = p.output(name).and_then(|py| value_at(&p.t, py, at)) {
                    let sc = metrics::scale(unit, y.iter().fold(0.0f64, |m, v| m.max(v.abs())));
                    parts.push(format!(
                        "{}:{} {}",
                        chart::pin_tag(k),
                        metrics::show(v, &sc),
                        sc.unit
                    ));
                }
            }
        }
    }
    Line::from(Span::styled(parts.join(" │ "), theme.accent()))
}

/// The frequency at the cursor (log axis) and the magnitude and phase of every curve there.
fn bode_cursor_line(
    live: &Live,
    fr: &crate::analysis::FrequencyResponse,
    c: f64,
    theme: &Theme,
) -> Line<'static> {
    let fmin = fr.f_hz.first().copied().unwrap_or(0.1).max(1e-6);
    let fmax = fr.f_hz.last().copied().unwrap_or(100.0).max(fmin * 10.0);
    let (d0, d1) = (fmin.log10().floor(), fmax.log10().ceil());
    let f = 10f64.powf(d0 + c * (d1 - d0));
    let lf: Vec<f64> = fr.f_hz.iter().map(|v| v.max(1e-300).log10()).collect();
    let at = f.log10();
    let mut parts = vec![format!("┊ f = {} Hz", crate::fmt_sig(f, 3))];
    if let (Some(m), Some(p)) = (
        value_at(&lf, &fr.magnitude_db, at),
        value_at(&lf, &fr.phase_deg, at),
    ) {
        parts.push(format!(
            "{} dB {}°",
            crate::fmt_sig(m, 3),
            crate::fmt_sig(p, 3)
        ));
    }
    for (k, (_, p)) in live.pins.iter().enumerate() {
        if let Outcome::Bode(p) = p {
            let lp: Vec<f64> = p.f_hz.iter().map(|v| v.max(1e-300).log10()).collect();
            if let Some(m) = value_at(&lp, &p.magnitude_db, at) {
                parts.push(format!("{}:{} dB", chart::pin_tag(k), crate::fmt_sig(m, 3)));
            }
        }
    }
    Line::from(Span::styled(parts.join(" │ "), theme.accent()))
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
        let pages = live.pages(s);
        if pages.len() > 1 {
            let what = if live.overlays.is_empty() {
                "outputs".to_string()
            } else {
                // one output of every run a page: name it
                pages
                    .get(live.page % pages.len())
                    .and_then(|p| p.first())
                    .and_then(|&i| s.outputs.get(i))
                    .map(|o| o.0.split(" (").next().unwrap_or_default().to_string())
                    .unwrap_or_default()
            };
            title_spans.push(Span::styled(
                format!(
                    "{what} {}/{} (o) ",
                    live.page % pages.len() + 1,
                    pages.len()
                ),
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
    let Some(inner) = crate::tui::widgets::framed(Line::from(title_spans), area, buf) else {
        return;
    };
    // the metrics (and the cursor's reading) under the chart, once the chart has its rows
    let under = under_chart_lines(live, theme, inner.width);
    let under_h = (under.len() as u16).min(inner.height.saturating_sub(CHART_LEAST));
    let [inner, under_area] =
        Layout::vertical([Constraint::Fill(1), Constraint::Length(under_h)]).areas(inner);
    if under_h > 0 {
        Paragraph::new(under).render(under_area, buf);
    }
    if let (true, Some(p)) = (live.show_poles, &live.poles) {
        poles::render(p, theme, live.hides("modes"), inner, buf);
        return;
    }
    match &live.result {
        // a new experiment whose first solve has not arrived yet: nothing to show
        Err(ChartError::NotSolved) if live.pending.is_some() => {}
        Err(msg) => {
            let text = vec![
                Line::from(Span::styled(
                    "This experiment cannot be computed:",
                    theme.error(),
                )),
                Line::from(Span::styled(msg.to_string(), theme.error())),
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
            let page = current_page(live, s);
            let ghost = match &live.ghost {
                Some(Outcome::Series(g)) => Some(g),
                _ => None,
            };
            // the run's warnings and events carry numbers (how long a tyre is off the road, by
            // how much a stop's gap is passed) that a question of the page may ask for: hidden
            // with the metrics until it is answered
            let hide_notes = live.hides("metrics") || live.hides("compare");
            let mut warn: Vec<Line> = if hide_notes {
                let n = s.warnings.len() + usize::from(!s.nonlinear_events.is_empty());
                (n > 0)
                    .then(|| {
                        Line::from(Span::styled(
                            format!(
                                "⚠ {n} note{} on this run: hidden until you answer (a: answer, x: reveal)",
                                if n == 1 { "" } else { "s" }
                            ),
                            theme.dim(),
                        ))
                    })
                    .into_iter()
                    .collect()
            } else {
                s.warnings
                    .iter()
                    .map(|w| Line::from(Span::styled(format!("⚠ {w}"), theme.warning())))
                    .collect()
            };
            // what the nonlinear run did: "lift-off 0.512–0.561 s · stop bump 0.61–0.7 s"
            let t_end = s.t.last().copied().unwrap_or(0.0);
            let events = if hide_notes {
                Vec::new()
            } else {
                crate::lesson::answer::contact::describe_events(&s.nonlinear_events, t_end)
            };
            if !events.is_empty() {
                warn.insert(
                    0,
                    Line::from(Span::styled(
                        format!("● {}", events.join(" · ")),
                        theme.accent(),
                    )),
                );
            }
            let chart_area = with_messages(warn, inner, buf);
            let z = ZOOMS.get(live.zoom).copied().unwrap_or(1.0);
            let pins: Vec<(String, &crate::experiment::Series)> = live
                .pins
                .iter()
                .filter_map(|(l, o)| match o {
                    Outcome::Series(p) => Some((l.clone(), p)),
                    _ => None,
                })
                .collect();
            let mut plot = chart::series_plot(s, ghost, &page, z, chart_area.width as usize, &pins);
            plot.cursor = live
                .cursor
                .map(|c| plot.x_bounds[0] + c * (plot.x_bounds[1] - plot.x_bounds[0]));
            chart::render(&plot, theme, chart_area, buf);
        }
        Ok(Outcome::Bode(fr)) => {
            let ghost = match &live.ghost {
                Some(Outcome::Bode(g)) => Some(g),
                _ => None,
            };
            let pins: Vec<(String, &crate::analysis::FrequencyResponse)> = live
                .pins
                .iter()
                .filter_map(|(l, o)| match o {
                    Outcome::Bode(p) => Some((l.clone(), p)),
                    _ => None,
                })
                .collect();
            let chart_area = inner;
            let cols = chart_area.width as usize;
            let part = |p: BodePart| {
                let mut plot = chart::bode_plot(fr, ghost, p, cols, &pins);
                plot.cursor = live
                    .cursor
                    .map(|c| plot.x_bounds[0] + c * (plot.x_bounds[1] - plot.x_bounds[0]));
                plot
            };
            if chart_area.height >= 16 {
                let [top, bottom] =
                    Layout::vertical([Constraint::Percentage(60), Constraint::Percentage(40)])
                        .areas(chart_area);
                chart::render(&part(BodePart::Magnitude), theme, top, buf);
                chart::render(&part(BodePart::Phase), theme, bottom, buf);
            } else {
                chart::render(&part(BodePart::Magnitude), theme, chart_area, buf);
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

/// The metrics table of a `compare` directive: a row per metric, a column per run, each
/// controller's value with its % change against passive; lengths in mm.
fn comparison_lines(
    c: &Result<Vec<crate::scenario::compare::RunMetrics>, ChartError>,
    theme: &Theme,
) -> Vec<Line<'static>> {
    let rows = match c {
        Err(e) => {
            return vec![Line::from(Span::styled(
                format!("comparison: {e}"),
                theme.error(),
            ))]
        }
        Ok(r) => r,
    };
    type Get = fn(&crate::scenario::compare::RunMetrics) -> Option<f64>;
    // (name, value, scale to the unit in the name)
    let metrics: [(&str, Get, f64); 11] = [
        ("accel pk|y| m/s²", |r| Some(r.body_accel_peak), 1.0),
        ("accel RMS m/s²", |r| Some(r.body_accel_rms), 1.0),
        ("body pk|y| mm", |r| Some(r.body_peak), 1e3),
        ("settling 2% s", |r| r.body_settling_time, 1.0),
        ("travel pk|y| mm", |r| Some(r.travel_peak), 1e3),
        ("travel RMS mm", |r| Some(r.travel_rms), 1e3),
        ("tyre defl pk mm", |r| Some(r.tire_deflection_peak), 1e3),
        ("tyre load RMS N", |r| r.tire_load_rms, 1.0),
        ("tyre lift-off %t", |r| r.lift_off_pct, 1.0),
        ("force pk|y| N", |r| Some(r.force_peak), 1.0),
        // mean |F·v| of the actuators or semi-active dampers (none for the passive car)
        ("power W", |r| r.power, 1.0),
    ];
    let cell = |s: String| format!(" {s:>12}");
    let mut lines = vec![Line::from(Span::styled(
        format!(
            "{:<16}{}",
            "vs passive",
            rows.iter()
                .map(|r| cell(r.label.chars().take(12).collect()))
                .collect::<String>()
        ),
        theme.title(),
    ))];
    // settling counts from the first input event: say which when it is not t = 0
    let t0 = rows.first().map_or(0.0, |r| r.settling_from);
    let settle_name = if t0 > 0.0 {
        format!("settle s ≥{}", crate::fmt_sig(t0, 3))
    } else {
        "settling 2% s".to_string()
    };
    let passive = rows.first();
    for (name, get, k) in metrics {
        let name = if name.starts_with("settling") {
            settle_name.as_str()
        } else {
            name
        };
        let mut text = format!("{name:<16}");
        for (j, r) in rows.iter().enumerate() {
            let v = get(r);
            let base = passive.and_then(get);
            text.push_str(&cell(match v {
                Some(v) => {
                    let shown = crate::fmt_sig(v * k, 3);
                    match base {
                        Some(b) if j > 0 && b.abs() > 1e-12 => {
                            let pct = (v - b) / b.abs() * 100.0;
                            format!(
                                "{shown} {}{}%",
                                if pct >= 0.0 { "+" } else { "" },
                                crate::fmt_sig(pct, 2)
                            )
                        }
                        _ => shown,
                    }
                }
                None if r.body_settling == "not_settled" && name.starts_with("settl") => {
                    "unsettled".into()
                }
                None => "–".into(),
            }));
        }
        lines.push(Line::from(text));
    }
    lines
}

/// Draws message lines at the top of `area` (at most half of it) and returns the rest.
/// The chart panel height from which its messages wrap (below it each takes one row).
const MESSAGES_WRAP_FROM: u16 = 16;

fn with_messages(lines: Vec<Line>, area: Rect, buf: &mut Buffer) -> Rect {
    if lines.is_empty() || area.height < 2 {
        return area;
    }
    let w = area.width.max(1) as usize;
    // a short panel (80x24) keeps its rows for the curves: one row a message, cut to the
    // width, at most two rows (the second then says how many more there are)
    if area.height < MESSAGES_WRAP_FROM {
        let n = lines.len();
        let cut = |l: &Line, room: usize| -> Line<'static> {
            let text: String = l.spans.iter().map(|s| s.content.as_ref()).collect();
            let style = l.spans.first().map(|s| s.style).unwrap_or_default();
            let shown = if text.chars().count() > room {
                let mut t: String = text.chars().take(room.saturating_sub(1)).collect();
                t.push('…');
                t
            } else {
                text
            };
            Line::from(Span::styled(shown, style))
        };
        let mut rows: Vec<Line> = lines.iter().take(2).map(|l| cut(l, w)).collect();
        if n > 2 {
            let more = format!(" (+{} more: a taller terminal shows them)", n - 2);
            let room = w.saturating_sub(more.chars().count());
            let mut last = cut(&lines[1], room);
            last.spans.push(Span::raw(more));
            rows[1] = last;
        }
        let h = (rows.len() as u16).min(area.height / 2);
        let [top, rest] =
            Layout::vertical([Constraint::Length(h), Constraint::Fill(1)]).areas(area);
        Paragraph::new(rows).render(top, buf);
        return rest;
    }
    let needed: usize = lines.iter().map(|l| l.width().div_ceil(w).max(1)).sum();
    let h = (needed as u16).min(area.height / 2);
    let [top, rest] = Layout::vertical([Constraint::Length(h), Constraint::Fill(1)]).areas(area);
    Paragraph::new(lines)
        .wrap(Wrap { trim: true })
        .render(top, buf);
    rest
}
