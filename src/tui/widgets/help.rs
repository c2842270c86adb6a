//! The help overlay (generated from the key map) and the too-small message.

use ratatui::buffer::Buffer;
use ratatui::layout::{Alignment, Rect};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Clear, Paragraph, Widget, Wrap};

use crate::tui::theme::Theme;

/// The smallest terminal the lab draws in.
pub const MIN_WIDTH: u16 = 60;
pub const MIN_HEIGHT: u16 = 18;

/// The help overlay over `area`: sections of (keys, what they do), in two columns when the
/// area is wide enough; an entry too long for a column gets a line of its own.
pub fn overlay(
    sections: &[(&str, Vec<(String, String)>)],
    theme: &Theme,
    area: Rect,
    buf: &mut Buffer,
) {
    if area.width == 0 || area.height == 0 {
        return;
    }
    let w = area.width.saturating_sub(4).min(78);
    let h = area.height.saturating_sub(2);
    let rect = Rect {
        x: area.x + (area.width - w) / 2,
        y: area.y + (area.height - h) / 2,
        width: w,
        height: h,
    };
    Clear.render(rect, buf);
    const KEY_W: usize = 10;
    let inner = w.saturating_sub(2) as usize;
    let cell = (inner / 2).saturating_sub(KEY_W + 2);
    let two_columns = cell >= 22;
    let mut lines: Vec<Line> = Vec::new();
    for (title, entries) in sections {
        if entries.is_empty() {
            continue;
        }
        lines.push(Line::from(Span::styled(title.to_string(), theme.title())));
        let mut row: Vec<Span> = Vec::new();
        for (keys, help) in entries {
            let wide = help.chars().count() > cell;
            if two_columns && wide && !row.is_empty() {
                lines.push(Line::from(std::mem::take(&mut row)));
            }
            row.push(Span::styled(format!("{keys:>KEY_W$}"), theme.key()));
            row.push(Span::raw(format!("  {help:<cell$}")));
            if !two_columns || wide || row.len() == 4 {
                lines.push(Line::from(std::mem::take(&mut row)));
            }
        }
        if !row.is_empty() {
            lines.push(Line::from(row));
        }
    }
    Paragraph::new(lines)
        .block(
            Block::default()
                .borders(Borders::ALL)
                .title(Span::styled(" Keys: ? or Esc closes ", theme.title())),
        )
        .render(rect, buf);
}

/// "please enlarge the terminal" in an area below the minimum size.
pub fn too_small(theme: &Theme, area: Rect, buf: &mut Buffer) {
    let text = vec![
        Line::from(Span::styled("please enlarge the terminal", theme.warning())),
        Line::from(format!(
            "(need {MIN_WIDTH}x{MIN_HEIGHT}, have {}x{})",
            area.width, area.height
        )),
        Line::from("q quits"),
    ];
    let top = area.height.saturating_sub(3) / 2;
    let rect = Rect {
        y: area.y + top,
        height: area.height - top,
        ..area
    };
    Paragraph::new(text)
        .alignment(Alignment::Center)
        .wrap(Wrap { trim: true })
        .render(rect, buf);
}
