//! The sandbox screen: the header (model, experiments, solver) and the live experiment.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Widget};

use crate::tui::app::{App, Choice, Lab};
use crate::tui::widgets::slider;

use super::*;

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

pub(super) fn lab_view(app: &App, lab: &Lab, header: Rect, body: Rect, buf: &mut Buffer) {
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
