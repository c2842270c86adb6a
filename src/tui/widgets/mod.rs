//! The lab's widgets: plain functions from state to a buffer area, each safe in any area down
//! to 0x0.

pub mod chart;
pub mod help;
pub mod matrix;
pub mod metrics;
pub mod modes;
pub mod poles;
pub mod slider;

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::text::Line;
use ratatui::widgets::{Block, Borders, Widget};

/// Draws a bordered block titled `title` over `area`; its inner area, or None when nothing
/// fits inside.
pub fn framed(title: Line<'_>, area: Rect, buf: &mut Buffer) -> Option<Rect> {
    let block = Block::default().borders(Borders::ALL).title(title);
    let inner = block.inner(area);
    block.render(area, buf);
    (inner.width > 0 && inner.height > 0).then_some(inner)
}
