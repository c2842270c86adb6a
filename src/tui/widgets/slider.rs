//! The slider panel: each slider's label, value, unit and range with a bar; the focused one
//! highlighted; a value being typed; the validation message. Scrolls to keep the focus visible.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::Style;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Paragraph, Widget, Wrap};

use crate::tui::live::Live;
use crate::tui::sliders::{Slider, SliderExt};
use crate::tui::theme::Theme;

fn bar(s: &Slider, width: usize, theme: &Theme, focused: bool) -> Vec<Span<'static>> {
    if width < 3 {
        return Vec::new();
    }
    let pos = ((width - 1) as f64 * s.ratio()).round() as usize;
    let filled = "━".repeat(pos);
    let rest = "─".repeat(width - 1 - pos);
    let knob = if focused { "█" } else { "●" };
    vec![
        Span::styled(filled, theme.bar()),
        Span::styled(knob, if focused { theme.accent() } else { theme.bar() }),
        Span::styled(rest, theme.dim()),
    ]
}

fn fit(s: &str, n: usize) -> String {
    let count = s.chars().count();
    if count <= n {
        format!("{s:<n$}")
    } else if n > 1 {
        let mut t: String = s.chars().take(n - 1).collect();
        t.push('…');
        t
    } else {
        s.chars().take(n).collect()
    }
}

fn value_text(s: &Slider, edit: Option<&str>) -> String {
    match edit {
        Some(t) => format!("{t}▏ {}", s.unit),
        None => format!("{} {}", crate::fmt_num(s.value), s.unit),
    }
}

/// Lines of one slider: one line when wide, two (label, then bar) when narrow.
fn slider_lines(
    s: &Slider,
    width: usize,
    focused: bool,
    edit: Option<&str>,
    theme: &Theme,
) -> Vec<Line<'static>> {
    let mark = if focused { "▶ " } else { "  " };
    let name_style = if focused {
        theme.focus()
    } else {
        theme.title()
    };
    let value = value_text(s, edit);
    let value_style = if edit.is_some() {
        theme.accent()
    } else {
        Style::new()
    };
    let range = format!("{}…{}", crate::fmt_num(s.min), crate::fmt_num(s.max));
    if width >= 70 {
        let label_w = 30usize;
        let value_w = 16usize;
        let range_w = range.chars().count() + 1;
        let bar_w = width.saturating_sub(2 + label_w + 1 + value_w + 1 + range_w);
        let mut spans = vec![
            Span::raw(mark),
            Span::styled(
                fit(&format!("{:<3} {}", s.name(), s.label), label_w),
                name_style,
            ),
            Span::raw(" "),
            Span::styled(fit(&value, value_w), value_style),
            Span::raw(" "),
        ];
        spans.extend(bar(s, bar_w, theme, focused));
        spans.push(Span::styled(format!(" {range}"), theme.dim()));
        vec![Line::from(spans)]
    } else {
        let inner = width.saturating_sub(2);
        let vw = value.chars().count().min(inner);
        let lw = inner.saturating_sub(vw + 1);
        let top = Line::from(vec![
            Span::raw(mark),
            Span::styled(fit(&format!("{:<3} {}", s.name(), s.label), lw), name_style),
            Span::raw(" "),
            Span::styled(fit(&value, vw), value_style),
        ]);
        let lo = crate::fmt_num(s.min);
        let hi = crate::fmt_num(s.max);
        let bw = inner.saturating_sub(lo.chars().count() + hi.chars().count() + 2);
        let mut spans = vec![Span::raw("  "), Span::styled(format!("{lo} "), theme.dim())];
        spans.extend(bar(s, bw, theme, focused));
        spans.push(Span::styled(format!(" {hi}"), theme.dim()));
        vec![top, Line::from(spans)]
    }
}

/// Draws the slider panel of a live experiment.
pub fn render(live: &Live, theme: &Theme, title: &str, area: Rect, buf: &mut Buffer) {
    if area.width == 0 || area.height == 0 {
        return;
    }
    let block = Block::default()
        .borders(Borders::ALL)
        .title(Span::styled(format!(" {title} "), theme.title()));
    let inner = block.inner(area);
    block.render(area, buf);
    if inner.width == 0 || inner.height == 0 {
        return;
    }
    let width = inner.width as usize;
    let per = if width >= 70 { 1 } else { 2 };
    let message_lines = if width >= 70 { 1 } else { 2 };
    let rows = (inner.height as usize).saturating_sub(message_lines);
    let visible = (rows / per).max(1);
    let first = if live.focus >= visible {
        live.focus + 1 - visible
    } else {
        0
    };
    let mut lines: Vec<Line> = Vec::new();
    for (i, s) in live.sliders.iter().enumerate().skip(first).take(visible) {
        let focused = i == live.focus;
        let edit = if focused { live.edit.as_deref() } else { None };
        lines.extend(slider_lines(s, width, focused, edit, theme));
    }
    lines.truncate(rows);
    let body = Rect {
        height: (rows as u16).min(inner.height),
        ..inner
    };
    Paragraph::new(lines).render(body, buf);
    if let Some((text, is_error)) = &live.message {
        let y = inner.y + body.height;
        let h = inner.height.saturating_sub(body.height);
        if h > 0 {
            let style = if *is_error {
                theme.error()
            } else {
                theme.dim()
            };
            Paragraph::new(Line::from(Span::styled(text.clone(), style)))
                .wrap(Wrap { trim: true })
                .render(
                    Rect {
                        y,
                        height: h,
                        ..inner
                    },
                    buf,
                );
        }
    }
}

/// The height the panel wants: borders, sliders and a message.
pub fn wanted_height(live: &Live, width: u16) -> u16 {
    let inner = width.saturating_sub(2) as usize;
    let per = if inner >= 70 { 1 } else { 2 };
    // a row for a typed value or a message only when there is one
    let extra = if live.edit.is_some() || live.message.is_some() {
        per
    } else {
        0
    };
    (2 + live.sliders.len() * per + extra) as u16
}
