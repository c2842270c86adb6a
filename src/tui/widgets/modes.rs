//! The modes view: a table of natural frequencies and damping ratios, and a side view of the
//! car (body, wheels, springs, road) moving in the selected mode shape.

use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::Color;
use ratatui::text::{Line, Span};
use ratatui::widgets::canvas::{Canvas, Circle, Line as CLine};
use ratatui::widgets::{Block, Borders, Cell, Paragraph, Row, Table, Widget};

use crate::analysis::Modes;
use crate::tui::app::SideView;
use crate::tui::theme::Theme;

/// Frames of one animation cycle (at ~20 frames a second: 1.5 s).
pub const CYCLE: u64 = 30;

/// The DOF a mode moves most (its scaled shape is 1 there).
fn dominant(m: &Modes, i: usize) -> String {
    m.undamped
        .get(i)
        .and_then(|u| {
            u.scaled
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
                .and_then(|(k, _)| m.dofs.get(k).cloned())
        })
        .unwrap_or_default()
}

/// The table of modes: the undamped modes (M, K) with the DOF each moves most, and beside them
/// the damped modes (eigenvalues of A: natural frequency |λ|/2π and damping ratio), each list
/// sorted by frequency. Overdamped modes have ζ >= 1.
pub fn table(m: &Modes, selected: usize, theme: &Theme, area: Rect, buf: &mut Buffer) {
    if area.width == 0 || area.height == 0 {
        return;
    }
    let n = m.undamped.len().max(m.damped.len());
    let header = Row::new(["#", "f_n Hz", "mostly", "│ f Hz", "ζ"]).style(theme.title());
    let rows: Vec<Row> = (0..n)
        .map(|i| {
            let fmt = |v: Option<f64>, sig| v.map(|x| crate::fmt_sig(x, sig)).unwrap_or_default();
            let un = m.undamped.get(i).map(|u| u.freq_hz);
            let df = m.damped.get(i).map(|d| d.freq_hz);
            let z = m.damped.get(i).map(|d| d.damping_ratio);
            let mark = if i == selected { "▶" } else { " " };
            let num = if i < m.undamped.len() {
                format!("{mark}{}", i + 1)
            } else {
                String::new()
            };
            let row = Row::new(vec![
                Cell::from(num),
                Cell::from(fmt(un, 4)),
                Cell::from(dominant(m, i)),
                Cell::from(format!("│ {}", fmt(df, 4))),
                Cell::from(fmt(z, 3)),
            ]);
            if i == selected {
                row.style(theme.focus())
            } else {
                row
            }
        })
        .collect();
    let widths = [
        Constraint::Length(3),
        Constraint::Length(7),
        Constraint::Length(11),
        Constraint::Length(9),
        Constraint::Length(6),
    ];
    Widget::render(
        Table::new(rows, widths).header(header).column_spacing(1),
        area,
        buf,
    );
}

/// The animated side view of the selected mode at animation frame `frame`.
pub fn side_view(
    m: &Modes,
    geo: &SideView,
    selected: usize,
    frame: u64,
    theme: &Theme,
    area: Rect,
    buf: &mut Buffer,
) {
    if area.width == 0 || area.height == 0 {
        return;
    }
    let Some(mode) = m.undamped.get(selected) else {
        return;
    };
    let shape = &mode.scaled;
    let val = |i: usize| {
        shape
            .get(i)
            .copied()
            .filter(|v| v.is_finite())
            .unwrap_or(0.0)
    };
    let phase = (frame % CYCLE) as f64 / CYCLE as f64 * std::f64::consts::TAU;
    let s = phase.sin();
    // geometry: the body ends and the wheels
    let (lo, hi) = geo.body.map(|b| (b.2, b.3)).unwrap_or((0.0, 0.0));
    let half = ((hi - lo) / 2.0).max(0.6);
    let mid = (hi + lo) / 2.0;
    let (mut x0, mut x1) = (mid - half - 0.5, mid + half + 0.5);
    // keep the picture's proportions: a terminal cell is about twice as tall as it is wide
    let (y0, mut y1) = (-0.2f64, 2.8f64);
    let inner_w = area.width.saturating_sub(2).max(1) as f64;
    let inner_h = area.height.saturating_sub(2).max(1) as f64;
    let want = 2.0 * inner_h / inner_w; // (y span) / (x span) for equal scales
    if (y1 - y0) / (x1 - x0) < want {
        y1 = y0 + (x1 - x0) * want;
    } else {
        let grow = ((y1 - y0) / want - (x1 - x0)) / 2.0;
        x0 -= grow;
        x1 += grow;
    }
    let body_at = |x: f64| -> f64 {
        match geo.body {
            Some((h, p, ..)) => val(h) + p.map(|p| val(p) * x).unwrap_or(0.0),
            None => 0.0,
        }
    };
    // normalise the displayed amplitudes to 0.45 units
    let mut peak = body_at(mid - half - 0.1)
        .abs()
        .max(body_at(mid + half + 0.1).abs());
    for &(d, _) in &geo.wheels {
        peak = peak.max(val(d).abs());
    }
    let k = if peak > 1e-12 { 0.45 / peak * s } else { 0.0 };
    let body_color = match theme.level {
        crate::tui::theme::ColorLevel::Mono => Color::Reset,
        _ => Color::Cyan,
    };
    let wheel_color = match theme.level {
        crate::tui::theme::ColorLevel::Mono => Color::Reset,
        _ => Color::Yellow,
    };
    let ground = match theme.level {
        crate::tui::theme::ColorLevel::Mono => Color::Reset,
        _ => Color::DarkGray,
    };
    let wheels: Vec<(f64, f64)> = geo
        .wheels
        .iter()
        .map(|&(d, x)| (x, 0.45 + val(d) * k))
        .collect();
    let (bl, br) = (mid - half - 0.1, mid + half + 0.1);
    let zl = 1.7 + body_at(bl) * k;
    let zr = 1.7 + body_at(br) * k;
    let title = format!(
        " mode {}: {} Hz ",
        selected + 1,
        crate::fmt_sig(mode.freq_hz, 3)
    );
    let canvas = Canvas::default()
        .block(
            Block::default()
                .borders(Borders::ALL)
                .title(Span::styled(title, theme.title())),
        )
        .x_bounds([x0, x1])
        .y_bounds([y0, y1])
        .marker(ratatui::symbols::Marker::Braille)
        .paint(move |ctx| {
            ctx.draw(&CLine {
                x1: x0,
                y1: 0.0,
                x2: x1,
                y2: 0.0,
                color: ground,
            });
            // body: a box, tilted by pitch
            let h = 0.5;
            ctx.draw(&CLine {
                x1: bl,
                y1: zl,
                x2: br,
                y2: zr,
                color: body_color,
            });
            ctx.draw(&CLine {
                x1: bl,
                y1: zl + h,
                x2: br,
                y2: zr + h,
                color: body_color,
            });
            ctx.draw(&CLine {
                x1: bl,
                y1: zl,
                x2: bl,
                y2: zl + h,
                color: body_color,
            });
            ctx.draw(&CLine {
                x1: br,
                y1: zr,
                x2: br,
                y2: zr + h,
                color: body_color,
            });
            for &(x, z) in &wheels {
                ctx.draw(&Circle {
                    x,
                    y: z,
                    radius: 0.3,
                    color: wheel_color,
                });
                let zb = zl + (zr - zl) * if br > bl { (x - bl) / (br - bl) } else { 0.5 };
                ctx.draw(&CLine {
                    x1: x,
                    y1: z + 0.3,
                    x2: x,
                    y2: zb,
                    color: wheel_color,
                });
            }
        });
    canvas.render(area, buf);
}

/// The whole modes panel: table beside (or above) the animation.
pub fn render(
    m: &Modes,
    geo: &SideView,
    selected: usize,
    frame: u64,
    theme: &Theme,
    area: Rect,
    buf: &mut Buffer,
) {
    if area.width == 0 || area.height == 0 {
        return;
    }
    let rows = m.undamped.len().max(m.damped.len()) as u16 + 1;
    let [left, right] = if area.width >= 70 && area.height < rows + 14 {
        Layout::horizontal([Constraint::Length(44), Constraint::Fill(1)]).areas(area)
    } else {
        Layout::vertical([
            Constraint::Length((rows + 1).min(area.height / 2)),
            Constraint::Fill(1),
        ])
        .areas(area)
    };
    table(m, selected, theme, left, buf);
    side_view(m, geo, selected, frame, theme, right, buf);
    if left.height > rows + 1 {
        let hint = Line::from(Span::styled("m / M: next / previous mode", theme.dim()));
        let y = left.y + left.height.saturating_sub(1);
        Paragraph::new(hint).render(
            Rect {
                y,
                height: 1,
                ..left
            },
            buf,
        );
    }
}
