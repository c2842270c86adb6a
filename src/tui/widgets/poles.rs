//! The complex plane of a controlled experiment's poles: the passive car's (`o`), each
//! controller's closed loop (`×`, `+`, `*`), lines of constant damping ratio ζ (a pole
//! `λ = −ζω_n ± jω_n√(1−ζ²)` lies on the ray at angle `acos ζ` from the negative real axis),
//! and the root locus of the focused gain as dots. Text markers, so it reads without colour.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::Color;
use ratatui::text::{Line, Span};
use ratatui::widgets::canvas::{Canvas, Line as CLine, Points};
use ratatui::widgets::{Paragraph, Widget};

use crate::tui::poles::Poles;
use crate::tui::theme::Theme;

/// The damping ratios drawn as rays.
pub const ZETAS: [f64; 4] = [0.1, 0.2, 0.4, 0.7];

/// The marker of run `i` (0 is the passive car).
fn marker(i: usize, controlled: bool) -> &'static str {
    if !controlled {
        "o"
    } else {
        ["×", "+", "*", "#"][(i.saturating_sub(1)) % 4]
    }
}

/// Draws the pole plane; any area, down to 0x0.
pub fn render(p: &Poles, theme: &Theme, area: Rect, buf: &mut Buffer) {
    if area.width < 4 || area.height < 3 {
        return;
    }
    // the legend line
    let mut spans: Vec<Span> = Vec::new();
    for (i, s) in p.sets.iter().enumerate() {
        spans.push(Span::styled(
            format!(" {} ", marker(i, s.controlled)),
            theme.accent(),
        ));
        spans.push(Span::raw(s.label.clone()));
        if let Some(e) = &s.error {
            spans.push(Span::styled(
                format!(" ({})", e.chars().take(40).collect::<String>()),
                theme.error(),
            ));
        }
    }
    if let Some((g, range, _)) = &p.locus {
        spans.push(Span::styled(
            format!(
                "  · root locus {g} {}…{}",
                crate::fmt_sig(range[0], 3),
                crate::fmt_sig(range[1], 3)
            ),
            theme.dim(),
        ));
    }
    spans.push(Span::styled("  ζ 0.1 0.2 0.4 0.7", theme.dim()));
    Paragraph::new(Line::from(spans.clone())).render(Rect { height: 1, ..area }, buf);
    let plane = Rect {
        y: area.y + 1,
        height: area.height - 1,
        ..area
    };
    // bounds: the poles within twice the passive car's largest |λ| (a derivative filter's
    // fast pole would squeeze the rest into one column); the others are marked at the left
    // edge and counted in the legend
    let reach = 2.0
        * p.sets
            .iter()
            .filter(|s| !s.controlled)
            .flat_map(|s| s.poles.iter())
            .map(|l| l.norm())
            .fold(0.0f64, f64::max);
    let in_range = |l: &nalgebra::Complex<f64>| {
        l.re.is_finite() && l.im.is_finite() && (reach == 0.0 || l.norm() <= reach)
    };
    let (mut re_lo, mut re_hi, mut im) = (0.0f64, 0.0f64, 0.0f64);
    let mut off = 0usize;
    for l in p.sets.iter().flat_map(|s| s.poles.iter()) {
        if in_range(l) {
            re_lo = re_lo.min(l.re);
            re_hi = re_hi.max(l.re);
            im = im.max(l.im.abs());
        } else {
            off += 1;
        }
    }
    if off > 0 {
        Span::styled(format!("  ◂ {off} off scale, left"), theme.warning()).render(
            Rect {
                x: area.x + (Line::from(spans.clone()).width() as u16).min(area.width),
                y: area.y,
                width: area.width.saturating_sub(Line::from(spans).width() as u16),
                height: 1,
            },
            buf,
        );
    }
    let x0 = re_lo * 1.3 - 1e-3;
    let x1 = re_hi.max(0.0) + 0.08 * (re_hi - x0).max(1e-3);
    let y = (im * 1.15).max(1.0);
    let cell_x = (x1 - x0) / plane.width.max(1) as f64;
    let cell_y = 2.0 * y / plane.height.max(1) as f64;
    let ghost = theme.canvas(Color::DarkGray);
    let locus: Vec<(f64, f64)> = p
        .locus
        .iter()
        .flat_map(|l| l.2.iter().filter(|c| in_range(c)).map(|c| (c.re, c.im)))
        .collect();
    let sets = p.sets.clone();
    Canvas::default()
        .x_bounds([x0, x1])
        .y_bounds([-y, y])
        .marker(ratatui::symbols::Marker::Braille)
        .paint(move |ctx| {
            // axes
            ctx.draw(&CLine::new(x0, 0.0, x1, 0.0, ghost));
            ctx.draw(&CLine::new(0.0, -y, 0.0, y, ghost));
            // constant-ζ rays, to the edge of the plane
            for z in ZETAS {
                let (dx, dy) = (-z, (1.0 - z * z).sqrt());
                let t = (x0 / dx).abs().min(y / dy);
                for sign in [1.0, -1.0] {
                    ctx.draw(&CLine::new(0.0, 0.0, dx * t, sign * dy * t, ghost));
                }
                ctx.print(
                    (dx * t).max(x0 + cell_x),
                    (dy * t - cell_y).max(0.0),
                    Span::raw(format!("{z}")),
                );
            }
            ctx.draw(&Points {
                coords: &locus,
                color: ghost,
            });
            ctx.layer();
            for (i, s) in sets.iter().enumerate() {
                for l in &s.poles {
                    let (x, m) = if l.re >= x0 {
                        (l.re - cell_x / 2.0, marker(i, s.controlled))
                    } else {
                        (x0, "◂")
                    };
                    ctx.print(x, l.im.clamp(-y, y), Span::raw(m));
                }
            }
            ctx.print(
                x0,
                -y + cell_y,
                Span::raw(format!("Re {} 1/s", crate::fmt_sig(x0, 3))),
            );
            ctx.print(
                x0,
                y - cell_y / 2.0,
                Span::raw(format!("Im ±{} 1/s", crate::fmt_sig(y, 3))),
            );
        })
        .render(plane, buf);
}
