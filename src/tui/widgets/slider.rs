//! The slider panel: each slider's label, value, unit and range with a bar; the focused one
//! highlighted; a value being typed; the validation message. Scrolls to keep the focus visible.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::Style;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Widget, Wrap};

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

/// Rows a slider takes at an inner width: one when wide, two (label, then bar) when narrow.
fn rows_per_slider(inner_width: usize) -> usize {
    if inner_width >= 70 {
        1
    } else {
        2
    }
}

/// Rows of the message line under the sliders (a typed value's hint or an error), counted the
/// same way by [`render`] and [`wanted_height`]: none when there is no message.
fn message_rows(live: &Live, inner_width: usize) -> usize {
    match &live.message {
        Some((text, _)) => text
            .chars()
            .count()
            .div_ceil(inner_width.max(1))
            .clamp(1, 3),
        None => 0,
    }
}

/// The first slider shown when `visible` of `count` fit: the focused one is always in view,
/// as low as it can be without leaving the list.
pub fn first_visible(focus: usize, visible: usize, count: usize) -> usize {
    let visible = visible.max(1);
    if count <= visible {
        0
    } else if focus >= visible {
        (focus + 1 - visible).min(count - visible)
    } else {
        0
    }
}

/// Draws the slider panel of a live experiment. When not every slider fits, the list scrolls
/// so that the focused slider is in view, and the title says which ones are shown; the message
/// line gives way to the focused slider when there is room for only one of them.
pub fn render(live: &Live, theme: &Theme, title: &str, area: Rect, buf: &mut Buffer) {
    if area.width == 0 || area.height == 0 {
        return;
    }
    let inner_w = area.width.saturating_sub(2) as usize;
    let per = rows_per_slider(inner_w);
    let rows_all = area.height.saturating_sub(2) as usize;
    let n = live.sliders.len();
    let msg = message_rows(live, inner_w).min(rows_all.saturating_sub(per));
    let rows = rows_all.saturating_sub(msg);
    let visible = (rows / per).max(1).min(n.max(1));
    let first = first_visible(live.focus, visible, n);
    let mut title_spans = vec![Span::styled(format!(" {title} "), theme.title())];
    if n > visible {
        let last = (first + visible).min(n);
        let shown = if last > first + 1 {
            format!("{}-{last}", first + 1)
        } else {
            format!("{last}")
        };
        let more = match (first > 0, last < n) {
            (true, true) => " ↑↓",
            (true, false) => " ↑",
            (false, true) => " ↓",
            (false, false) => "",
        };
        title_spans.push(Span::styled(format!("{shown} of {n}{more} "), theme.dim()));
    }
    let Some(inner) = super::framed(Line::from(title_spans), area, buf) else {
        return;
    };
    let width = inner.width as usize;
    let mut lines: Vec<Line> = Vec::new();
    for (i, s) in live.sliders.iter().enumerate().skip(first).take(visible) {
        let focused = i == live.focus;
        let edit = if focused { live.edit.as_deref() } else { None };
        lines.extend(slider_lines(s, width, focused, edit, theme));
    }
    lines.truncate(rows.max(1));
    let body = Rect {
        height: (lines.len() as u16).min(inner.height),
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

/// The height the panel wants: borders, every slider and the message (as [`render`] draws
/// them).
pub fn wanted_height(live: &Live, width: u16) -> u16 {
    let inner = width.saturating_sub(2) as usize;
    let per = rows_per_slider(inner);
    let message = message_rows(live, inner);
    if live.sliders.is_empty() && message == 0 {
        // a chart without sliders: no empty box, the rows go to the chart and the text
        return 0;
    }
    (2 + live.sliders.len() * per + message) as u16
}

/// The least height that shows the focused slider (borders and its rows); 0 without sliders.
pub fn least_height(live: &Live, width: u16) -> u16 {
    if live.sliders.is_empty() {
        0
    } else {
        2 + rows_per_slider(width.saturating_sub(2) as usize) as u16
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_focused_slider_is_always_in_the_window() {
        for count in 0..9 {
            for visible in 1..5 {
                for focus in 0..count {
                    let first = first_visible(focus, visible, count);
                    assert!(
                        first <= focus && focus < first + visible,
                        "{count} {visible} {focus}"
                    );
                    assert!(first + visible.min(count) <= count);
                }
            }
        }
    }
}
