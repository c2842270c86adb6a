//! Markdown to ratatui `Text` (pulldown-cmark): headings, emphasis, lists, code, tables and
//! inline maths as readable text. Lines are logical; the view wraps prose and keeps code
//! blocks, display maths and tables whole ([`render_marked`] says which is which).

use pulldown_cmark::{CodeBlockKind, Event, HeadingLevel, Options, Parser, Tag, TagEnd};
use ratatui::style::{Modifier, Style};
use ratatui::text::{Line, Span};

use super::theme::Theme;

/// Renders Markdown into lines.
pub fn render(md: &str, theme: &Theme) -> Vec<Line<'static>> {
    render_marked(md, theme)
        .into_iter()
        .map(|(_, l)| l)
        .collect()
}

/// Renders Markdown into lines, each with whether it must be kept whole (a line of a code
/// block, display maths or a table: an equation or a column cut by wrapping reads wrong, so
/// the view cuts it at the pane's edge and scrolls it sideways) or may wrap (prose).
pub fn render_marked(md: &str, theme: &Theme) -> Vec<(bool, Line<'static>)> {
    let opts = Options::ENABLE_TABLES | Options::ENABLE_MATH | Options::ENABLE_STRIKETHROUGH;
    let mut r = Renderer {
        theme,
        lines: Vec::new(),
        whole: Vec::new(),
        spans: Vec::new(),
        styles: vec![Style::new()],
        lists: Vec::new(),
        code: None,
        table: None,
        row: Vec::new(),
        cell: String::new(),
    };
    for ev in Parser::new_ext(md, opts) {
        r.event(ev);
    }
    r.flush();
    while r.lines.last().is_some_and(|l| l.spans.is_empty()) {
        r.lines.pop();
    }
    let mut whole = r.whole;
    whole.resize(r.lines.len(), false);
    whole.into_iter().zip(r.lines).collect()
}

struct Renderer<'t> {
    theme: &'t Theme,
    lines: Vec<Line<'static>>,
    /// Indexes into `lines`: true for a line kept whole (see [`render_marked`]); shorter
    /// than `lines` when the last lines wrap.
    whole: Vec<bool>,
    spans: Vec<Span<'static>>,
    styles: Vec<Style>,
    /// Open lists: the next number of an ordered list, None for bullets.
    lists: Vec<Option<u64>>,
    code: Option<String>,
    table: Option<Vec<Vec<String>>>,
    row: Vec<String>,
    cell: String,
}

impl Renderer<'_> {
    fn style(&self) -> Style {
        self.styles.last().copied().unwrap_or_default()
    }

    fn push_style(&mut self, s: Style) {
        let base = self.style();
        self.styles.push(base.patch(s));
    }

    /// Adds a line that is kept whole.
    fn push_whole(&mut self, line: Line<'static>) {
        self.whole.resize(self.lines.len(), false);
        self.lines.push(line);
        self.whole.push(true);
    }

    fn flush(&mut self) {
        if !self.spans.is_empty() {
            self.lines.push(Line::from(std::mem::take(&mut self.spans)));
        }
    }

    fn blank(&mut self) {
        self.flush();
        if self.lines.last().is_some_and(|l| !l.spans.is_empty()) {
            self.lines.push(Line::default());
        }
    }

    fn text(&mut self, t: &str, style: Style) {
        if self.table.is_some() {
            self.cell.push_str(t);
        } else {
            self.spans.push(Span::styled(t.to_string(), style));
        }
    }

    fn event(&mut self, ev: Event) {
        match ev {
            Event::Start(tag) => self.start(tag),
            Event::End(tag) => self.end(tag),
            Event::Text(t) => {
                if let Some(c) = &mut self.code {
                    c.push_str(&t);
                } else {
                    let s = self.style();
                    self.text(&t, s);
                }
            }
            Event::Code(t) => {
                let s = self.theme.accent();
                self.text(&t, s);
            }
            Event::DisplayMath(t) => {
                // an equation of its own: whole lines, as a code block
                self.flush();
                let s = self.style().add_modifier(Modifier::ITALIC);
                for l in t.lines() {
                    self.push_whole(Line::from(Span::styled(format!("  {l}"), s)));
                }
            }
            Event::InlineMath(t) => {
                let s = self.style().add_modifier(Modifier::ITALIC);
                self.text(&t, s);
            }
            Event::SoftBreak => {
                let s = self.style();
                self.text(" ", s);
            }
            Event::HardBreak => self.flush(),
            Event::Rule => {
                self.blank();
                self.lines
                    .push(Line::from(Span::styled("─".repeat(40), self.theme.dim())));
            }
            Event::TaskListMarker(done) => {
                let s = self.style();
                self.text(if done { "[x] " } else { "[ ] " }, s);
            }
            Event::Html(t) | Event::InlineHtml(t) => {
                let s = self.theme.dim();
                self.text(&t, s);
            }
            Event::FootnoteReference(t) => {
                let s = self.style();
                self.text(&format!("[{t}]"), s);
            }
        }
    }

    fn start(&mut self, tag: Tag) {
        match tag {
            Tag::Paragraph => {}
            Tag::Heading { level, .. } => {
                self.blank();
                let s = match level {
                    HeadingLevel::H1 => self.theme.accent().add_modifier(Modifier::UNDERLINED),
                    _ => self.theme.title(),
                };
                self.push_style(s);
            }
            Tag::BlockQuote(_) => {
                self.push_style(self.theme.dim());
                if self.styles.len() <= crate::lesson::scan::MAX_NESTING + 1 {
                    self.spans.push(Span::styled("│ ", self.theme.dim()));
                }
            }
            Tag::CodeBlock(kind) => {
                self.blank();
                let _ = matches!(kind, CodeBlockKind::Fenced(_));
                self.code = Some(String::new());
            }
            Tag::List(start) => {
                if self.lists.is_empty() {
                    self.blank();
                } else {
                    self.flush();
                }
                self.lists.push(start);
            }
            Tag::Item => {
                self.flush();
                // Past the nesting limit, items render flattened at the limit: the indent of
                // an item is bounded, so a line of 40 000 `- ` costs linear memory, not
                // quadratic (`check` reports such a lesson).
                let depth = self
                    .lists
                    .len()
                    .saturating_sub(1)
                    .min(crate::lesson::scan::MAX_NESTING);
                let marker = match self.lists.last_mut() {
                    Some(Some(n)) => {
                        let m = format!("{n}. ");
                        *n += 1;
                        m
                    }
                    _ => "• ".to_string(),
                };
                self.spans
                    .push(Span::raw(format!("{}{marker}", "  ".repeat(depth))));
            }
            Tag::Emphasis => self.push_style(Style::new().add_modifier(Modifier::ITALIC)),
            Tag::Strong => self.push_style(Style::new().add_modifier(Modifier::BOLD)),
            Tag::Strikethrough => self.push_style(Style::new().add_modifier(Modifier::CROSSED_OUT)),
            Tag::Link { .. } => self.push_style(Style::new().add_modifier(Modifier::UNDERLINED)),
            Tag::Table(_) => {
                self.blank();
                self.table = Some(Vec::new());
            }
            Tag::TableHead | Tag::TableRow => self.row.clear(),
            Tag::TableCell => self.cell.clear(),
            _ => {}
        }
    }

    fn end(&mut self, tag: TagEnd) {
        match tag {
            TagEnd::Paragraph => {
                if self.lists.is_empty() {
                    self.blank();
                } else {
                    self.flush();
                }
            }
            TagEnd::Heading(_) => {
                self.styles.pop();
                self.flush();
            }
            TagEnd::BlockQuote(_) => {
                self.styles.pop();
                self.blank();
            }
            TagEnd::CodeBlock => {
                let code = self.code.take().unwrap_or_default();
                for l in code.lines() {
                    // indented two columns: marked off from the prose (NO_COLOR too) without
                    // cutting more of a wide equation than needed
                    let line = Line::from(Span::styled(format!("  {l}"), self.theme.dim()));
                    self.push_whole(line);
                }
                self.blank();
            }
            TagEnd::List(_) => {
                self.lists.pop();
                if self.lists.is_empty() {
                    self.blank();
                }
            }
            TagEnd::Item => self.flush(),
            TagEnd::Emphasis | TagEnd::Strong | TagEnd::Strikethrough | TagEnd::Link => {
                self.styles.pop();
            }
            TagEnd::TableCell => {
                let c = std::mem::take(&mut self.cell);
                self.row.push(c.trim().to_string());
            }
            TagEnd::TableHead | TagEnd::TableRow => {
                let row = std::mem::take(&mut self.row);
                if let Some(t) = &mut self.table {
                    t.push(row);
                }
            }
            TagEnd::Table => {
                let rows = self.table.take().unwrap_or_default();
                self.table_lines(&rows);
                self.blank();
            }
            _ => {}
        }
    }

    /// A table as aligned columns, the header bold and underlined by a rule.
    fn table_lines(&mut self, rows: &[Vec<String>]) {
        let ncols = rows.iter().map(|r| r.len()).max().unwrap_or(0);
        let mut widths = vec![0usize; ncols];
        for r in rows {
            for (i, c) in r.iter().enumerate() {
                widths[i] = widths[i].max(c.chars().count());
            }
        }
        for (k, r) in rows.iter().enumerate() {
            let cells: Vec<String> = (0..ncols)
                .map(|i| {
                    let c = r.get(i).map(String::as_str).unwrap_or("");
                    format!("{c:<w$}", w = widths[i])
                })
                .collect();
            let style = if k == 0 {
                self.theme.title()
            } else {
                Style::new()
            };
            self.push_whole(Line::from(Span::styled(cells.join(" │ "), style)));
            if k == 0 {
                let rule: Vec<String> = widths.iter().map(|w| "─".repeat(*w)).collect();
                let rule = Line::from(Span::styled(rule.join("─┼─"), self.theme.dim()));
                self.push_whole(rule);
            }
        }
    }
}

/// The rows `lines` take when word-wrapped at `width` (greedy, as the paragraph wraps).
pub fn wrapped_rows(lines: &[Line], width: usize) -> usize {
    let width = width.max(1);
    lines
        .iter()
        .map(|l| {
            let text: String = l.spans.iter().map(|s| s.content.as_ref()).collect();
            let mut rows = 1;
            let mut col = 0usize;
            for word in text.split_inclusive(' ') {
                let n = word.chars().count();
                let visible = word.trim_end().chars().count();
                if col > 0 && col + visible > width {
                    rows += 1;
                    col = 0;
                }
                if n > width {
                    rows += (col + n - 1) / width;
                    col = (col + n) % width;
                } else {
                    col += n;
                }
            }
            rows
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plain(md: &str) -> String {
        render(md, &Theme::mono())
            .iter()
            .map(|l| {
                l.spans
                    .iter()
                    .map(|s| s.content.as_ref())
                    .collect::<String>()
            })
            .collect::<Vec<_>>()
            .join("\n")
    }

    #[test]
    fn renders_the_common_elements() {
        let md = "# Title\n\nSome *emphasis* and `code` and $f = \\sqrt{k/m}$.\n\n- one\n- two\n\n1. first\n2. second\n\n| a | bb |\n|---|---|\n| 1 | 2 |\n\n```text\nx = 1\n```\n";
        let out = plain(md);
        assert!(out.contains("Title"));
        assert!(
            out.contains("Some emphasis and code and f = \\sqrt{k/m}."),
            "{out}"
        );
        assert!(out.contains("• one") && out.contains("• two"));
        assert!(out.contains("1. first") && out.contains("2. second"));
        assert!(out.contains("a │ bb") && out.contains("1 │ 2 "), "{out}");
        assert!(out.contains("\n  x = 1"), "{out}");
    }

    #[test]
    fn code_blocks_display_maths_and_tables_are_kept_whole() {
        let md = "Some prose that wraps.\n\n```text\n[ m_s 0 ] q'' = r\n```\n\n$$x' = A x$$\n\n| a | b |\n|---|---|\n| 1 | 2 |\n\nMore prose.\n";
        let marked = render_marked(md, &Theme::mono());
        let text = |l: &Line| {
            l.spans
                .iter()
                .map(|s| s.content.to_string())
                .collect::<String>()
        };
        let whole: Vec<String> = marked
            .iter()
            .filter(|(w, _)| *w)
            .map(|(_, l)| text(l))
            .collect();
        assert_eq!(
            whole,
            [
                "  [ m_s 0 ] q'' = r",
                "  x' = A x",
                "a │ b",
                "──┼──",
                "1 │ 2"
            ],
            "{marked:?}"
        );
        let prose: Vec<String> = marked
            .iter()
            .filter(|(w, l)| !*w && !l.spans.is_empty())
            .map(|(_, l)| text(l))
            .collect();
        assert_eq!(prose, ["Some prose that wraps.", "More prose."]);
    }

    #[test]
    fn wrapped_rows_counts_as_the_paragraph_wraps() {
        let l = |s: &str| Line::from(s.to_string());
        assert_eq!(wrapped_rows(&[l("one two three")], 7), 2);
        assert_eq!(wrapped_rows(&[l("abcdefghij")], 4), 3);
        assert_eq!(wrapped_rows(&[l(""), l("x")], 10), 2);
    }

    #[test]
    fn deep_nesting_renders_flattened_in_bounded_memory() {
        use ratatui::widgets::{Paragraph, Wrap};
        // 80 KB: one line of 40 000 nested list markers. Before the limit each item was
        // indented by its depth, 40 000²·2 bytes (3.2 GB) of spaces in all.
        let md = format!("{}x\n", "- ".repeat(40_000));
        let lines = render(&md, &Theme::mono());
        let bytes: usize = lines
            .iter()
            .flat_map(|l| l.spans.iter())
            .map(|s| s.content.len())
            .sum();
        // 40 000 items, each at most 16 levels of two spaces plus a marker
        assert!(
            bytes <= 40_000 * (2 * crate::lesson::scan::MAX_NESTING + 4) + 2,
            "{bytes}"
        );
        let widest = lines.iter().map(|l| l.width()).max().unwrap_or(0);
        assert!(
            widest <= 2 * crate::lesson::scan::MAX_NESTING + 3,
            "{widest}"
        );
        let mut term = ratatui::Terminal::new(ratatui::backend::TestBackend::new(80, 24)).unwrap();
        term.draw(|f| {
            f.render_widget(
                Paragraph::new(lines.clone()).wrap(Wrap { trim: false }),
                f.area(),
            )
        })
        .unwrap();
        let screen = format!("{}", term.backend());
        assert!(screen.contains('•'), "{screen}");
    }
}
