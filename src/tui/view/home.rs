//! The pack home: the lessons with the student's progress, then a sandbox per model.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Paragraph, Widget};

use crate::tui::app::{App, Home};

pub(super) fn home_view(app: &App, home: &Home, header: Rect, body: Rect, buf: &mut Buffer) {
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
    // lessons that do not load, with their error (not selectable)
    for u in &pack.unloaded {
        lines.push(Line::from(Span::styled(
            crate::report::sanitize(&format!(" ✗  {}: {}", u.file, u.error)).to_string(),
            theme.dim(),
        )));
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
        home.selected + 2 + pack.unloaded.len()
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
