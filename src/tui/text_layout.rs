//! A lesson page's text laid out for its panel once, not at every frame: the Markdown (and
//! the equations and matrices) rendered to lines once per content, and those lines cut into
//! screen rows once per width. A frame then draws only the rows in view, so a key on a page
//! of 4 MB of prose or 100 000 lines costs what the rows on screen cost (before, every frame
//! parsed and wrapped the whole text: 1.3-2.1 s a key).
//!
//! The cache is keyed by a fingerprint of what the page shows (the text as the questions
//! leave it visible, and the theme) and by the width; it keeps the last [`WIDTHS`] widths (the
//! panel's, and the narrowest one the scroll limit is measured at). Prose is word-wrapped
//! exactly as ratatui's `Paragraph` with `Wrap { trim: false }` wraps it (the same algorithm,
//! grapheme by grapheme), so what is drawn is what the paragraph drew; code blocks, display
//! maths, tables, equations and matrices stay one row a line (they scroll sideways).

use std::collections::VecDeque;
use std::hash::{Hash, Hasher};
use std::sync::{Arc, Mutex, PoisonError};

use ratatui::buffer::{Buffer, CellWidth};
use ratatui::layout::{Position, Rect};
use ratatui::style::Style;
use ratatui::text::{Line, Span, StyledGrapheme};

use super::theme::Theme;

/// How many widths a layout keeps.
pub const WIDTHS: usize = 4;

/// One screen row of a page's text.
#[derive(Debug, Clone)]
pub struct Row {
    /// A line kept whole (it is cut at the panel's edge and scrolls sideways), not a row of
    /// wrapped prose.
    pub whole: bool,
    pub line: Line<'static>,
}

/// A page's text as rows at one width.
#[derive(Debug, Default)]
pub struct Rows {
    pub rows: Vec<Row>,
    /// The widest line kept whole (columns).
    pub widest_whole: usize,
}

/// How much laying out a cache has done: the text rendered to lines, and lines cut into rows
/// at a width (what a test counts: keys must not add to either).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Work {
    pub renders: u64,
    pub wraps: u64,
}

#[derive(Debug, Default)]
struct Cache {
    key: Option<(u64, Theme)>,
    lines: Arc<Vec<(bool, Line<'static>)>>,
    /// Most recently used first.
    widths: VecDeque<(u16, Arc<Rows>)>,
    work: Work,
}

/// The layout of one page's text (lives with the page: a new page starts empty).
#[derive(Debug, Default)]
pub struct TextLayout {
    cache: Mutex<Cache>,
}

impl Clone for TextLayout {
    /// A copy starts empty (it lays out again when first drawn).
    fn clone(&self) -> TextLayout {
        TextLayout::default()
    }
}

impl TextLayout {
    /// The rows of the text at `width` columns. `key` fingerprints the content (see
    /// [`fingerprint`]); `lines` renders it into (kept whole, line) lines and is called only
    /// when the fingerprint or the theme changed.
    pub fn rows(
        &self,
        key: u64,
        theme: &Theme,
        width: u16,
        lines: impl FnOnce() -> Vec<(bool, Line<'static>)>,
    ) -> Arc<Rows> {
        let width = width.max(1);
        let mut c = self.cache.lock().unwrap_or_else(PoisonError::into_inner);
        if c.key != Some((key, *theme)) {
            c.lines = Arc::new(lines());
            c.key = Some((key, *theme));
            c.widths.clear();
            c.work.renders += 1;
        }
        if let Some(i) = c.widths.iter().position(|(w, _)| *w == width) {
            if let Some(hit) = c.widths.remove(i) {
                let rows = Arc::clone(&hit.1);
                c.widths.push_front(hit);
                return rows;
            }
        }
        let rows = Arc::new(lay_out(&c.lines, width));
        c.work.wraps += 1;
        c.widths.push_front((width, Arc::clone(&rows)));
        c.widths.truncate(WIDTHS);
        rows
    }

    /// The work done so far.
    pub fn work(&self) -> Work {
        self.cache
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .work
    }
}

/// A 64-bit fingerprint of anything hashable (FxHash's mixing, eight bytes a step: a 4 MB
/// text in about a millisecond, where SipHash takes several).
pub fn fingerprint(what: &impl Hash) -> u64 {
    let mut h = Fx(0);
    what.hash(&mut h);
    h.finish()
}

struct Fx(u64);

impl Fx {
    const K: u64 = 0x51_7c_c1_b7_27_22_0a_95;

    fn add(&mut self, word: u64) {
        self.0 = (self.0.rotate_left(5) ^ word).wrapping_mul(Fx::K);
    }
}

impl Hasher for Fx {
    fn write(&mut self, bytes: &[u8]) {
        let mut chunks = bytes.chunks_exact(8);
        for c in &mut chunks {
            let mut w = [0u8; 8];
            w.copy_from_slice(c);
            self.add(u64::from_le_bytes(w));
        }
        let rest = chunks.remainder();
        if !rest.is_empty() {
            let mut w = [0u8; 8];
            w[..rest.len()].copy_from_slice(rest);
            self.add(u64::from_le_bytes(w) ^ ((rest.len() as u64) << 56));
        }
    }

    fn write_u64(&mut self, n: u64) {
        self.add(n);
    }

    fn write_usize(&mut self, n: usize) {
        self.add(n as u64);
    }

    fn finish(&self) -> u64 {
        self.0
    }
}

/// Every line as rows at `width`: a line kept whole is one row, prose is word-wrapped.
fn lay_out(lines: &[(bool, Line<'static>)], width: u16) -> Rows {
    let mut out = Rows::default();
    for (whole, line) in lines {
        if *whole {
            out.widest_whole = out.widest_whole.max(line.width());
            out.rows.push(Row {
                whole: true,
                line: line.clone(),
            });
        } else {
            for row in wrap(line, width) {
                out.rows.push(Row {
                    whole: false,
                    line: row,
                });
            }
        }
    }
    out
}

/// One line word-wrapped into rows of at most `width` columns, as ratatui's `Paragraph` with
/// `Wrap { trim: false }` wraps it (its `WordWrapper`, for one input line): words move to the
/// next row whole unless longer than a row, the whitespace that ends a row is dropped up to
/// the row's room, graphemes wider than a row are left out.
pub fn wrap(line: &Line<'_>, width: u16) -> Vec<Line<'static>> {
    let max = usize::from(width.max(1));
    let mut rows: Vec<Vec<StyledGrapheme>> = Vec::new();
    let mut pending_line: Vec<StyledGrapheme> = Vec::new();
    let mut pending_word: Vec<StyledGrapheme> = Vec::new();
    let mut pending_space: VecDeque<StyledGrapheme> = VecDeque::new();
    let (mut line_width, mut word_width, mut space_width) = (0usize, 0usize, 0usize);
    let mut after_word = false;
    for g in line.styled_graphemes(Style::default()) {
        let space = g.is_whitespace();
        let w = usize::from(g.symbol.cell_width());
        if w > max {
            continue;
        }
        let word_found = after_word && space;
        let overflow = pending_line.is_empty() && word_width + space_width + w > max;
        if word_found || overflow {
            pending_line.extend(pending_space.drain(..));
            line_width += space_width;
            pending_line.append(&mut pending_word);
            line_width += word_width;
            space_width = 0;
            word_width = 0;
        }
        let full = line_width >= max;
        let word_overflow = w > 0 && line_width + space_width + word_width >= max;
        if full || word_overflow {
            let mut room = max.saturating_sub(line_width);
            rows.push(std::mem::take(&mut pending_line));
            line_width = 0;
            while let Some(front) = pending_space.front() {
                let fw = usize::from(front.symbol.cell_width());
                if fw > room {
                    break;
                }
                space_width -= fw;
                room -= fw;
                pending_space.pop_front();
            }
            if space && pending_space.is_empty() {
                continue;
            }
        }
        if space {
            space_width += w;
            pending_space.push_back(g);
        } else {
            word_width += w;
            pending_word.push(g);
        }
        after_word = !space;
    }
    pending_line.extend(pending_space.drain(..));
    pending_line.append(&mut pending_word);
    if !pending_line.is_empty() || rows.is_empty() {
        rows.push(pending_line);
    }
    rows.into_iter().map(|r| row_line(&r)).collect()
}

/// Draws one row of wrapped prose at the start of `area`'s first line, cell by cell as
/// ratatui's paragraph draws a wrapped row (a wide character that starts in the last column
/// is drawn there, as the paragraph does).
pub fn draw_row(line: &Line<'_>, area: Rect, buf: &mut Buffer) {
    if area.is_empty() {
        return;
    }
    let mut x = 0u16;
    for g in line.styled_graphemes(Style::default()) {
        let w = g.symbol.cell_width();
        if w == 0 {
            continue;
        }
        if x >= area.width {
            break;
        }
        let pos = Position::new(area.x + x, area.y);
        if let Some(cell) = buf.cell_mut(pos) {
            cell.set_symbol(g.symbol).set_style(g.style);
        }
        x = x.saturating_add(w);
    }
}

/// A row's graphemes as a line: runs of one style as one span.
fn row_line(graphemes: &[StyledGrapheme]) -> Line<'static> {
    let mut spans: Vec<Span<'static>> = Vec::new();
    let mut text = String::new();
    let mut style: Option<Style> = None;
    for g in graphemes {
        if style.is_some_and(|s| s != g.style) {
            spans.push(Span::styled(
                std::mem::take(&mut text),
                style.unwrap_or_default(),
            ));
        }
        style = Some(g.style);
        text.push_str(g.symbol);
    }
    if let Some(s) = style {
        spans.push(Span::styled(text, s));
    }
    Line::from(spans)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ratatui::style::{Color, Modifier};
    use ratatui::widgets::{Paragraph, Widget, Wrap};

    /// What ratatui's paragraph draws for `line` wrapped at `width`, and what the rows draw
    /// one a row ([`draw_row`]): the same cells.
    fn same_as_the_paragraph(line: Line<'static>, width: u16) {
        let rows = wrap(&line, width);
        let h = rows.len() as u16 + 2;
        let area = Rect::new(0, 0, width, h);
        let mut want = Buffer::empty(area);
        Paragraph::new(line.clone())
            .wrap(Wrap { trim: false })
            .render(area, &mut want);
        let mut got = Buffer::empty(area);
        for (y, r) in rows.iter().enumerate() {
            draw_row(r, Rect::new(0, y as u16, width, 1), &mut got);
        }
        assert_eq!(got, want, "{line:?} at {width}");
    }

    /// The reference is ratatui's own wrapping: for prose, long words, runs of spaces, wide
    /// characters and styles, every width from 1 to 30 gives the paragraph's cells.
    #[test]
    fn rows_draw_what_the_wrapping_paragraph_draws() {
        let bold = Style::new().add_modifier(Modifier::BOLD);
        let red = Style::new().fg(Color::Red);
        let lines = [
            Line::from("The quarter car has two masses: the body and the wheel."),
            Line::from("  indented   with    runs of spaces   and a trailing one "),
            Line::from("averyveryverylongwordthatnorowcanholdatall and then some"),
            Line::from("wide 車 characters 車車 and emoji 🚗 among words"),
            Line::from(vec![
                Span::styled("bold ", bold),
                Span::raw("plain words "),
                Span::styled("red text that wraps", red),
            ]),
            Line::from(""),
            Line::from("x"),
        ];
        for line in lines {
            for w in 1..=30 {
                same_as_the_paragraph(line.clone(), w);
            }
        }
    }

    /// Keys do not lay out again: one render and one wrap per width, whatever is asked how
    /// often; a new content or theme renders again.
    #[test]
    fn a_layout_is_made_once_per_content_and_width() {
        let t = TextLayout::default();
        let theme = Theme::mono();
        let lines = || vec![(false, Line::from("one two three four five six"))];
        for _ in 0..100 {
            assert_eq!(t.rows(1, &theme, 10, lines).rows.len(), 3);
            assert_eq!(t.rows(1, &theme, 58, lines).rows.len(), 1);
        }
        assert_eq!(
            t.work(),
            Work {
                renders: 1,
                wraps: 2
            }
        );
        t.rows(2, &theme, 10, lines);
        assert_eq!(
            t.work(),
            Work {
                renders: 2,
                wraps: 3
            }
        );
        // widths past the cache's room push out the least recently used
        for w in 20..20 + WIDTHS as u16 {
            t.rows(2, &theme, w, lines);
        }
        t.rows(2, &theme, 10, lines);
        assert_eq!(t.work().wraps, 3 + WIDTHS as u64 + 1);
    }

    #[test]
    fn fingerprints_tell_texts_apart() {
        assert_ne!(fingerprint(&"abc"), fingerprint(&"abd"));
        assert_ne!(fingerprint(&("ab", "c")), fingerprint(&("a", "bc")));
        assert_eq!(
            fingerprint(&"x".repeat(1000)),
            fingerprint(&"x".repeat(1000))
        );
    }
}
