//! The complex plane of a controlled experiment's poles: the passive car's (`o`), each
//! controller's closed loop (`×`, `+`, `*`), lines of constant damping ratio ζ (a pole
//! `λ = −ζω_n ± jω_n√(1−ζ²)` lies on the ray at angle `acos ζ` from the negative real axis),
//! and the root locus of the focused gain as dots. Text markers, so it reads without colour.
//!
//! Layout: the legend on the first line; the plane with its Im ticks on the left and its Re
//! ticks and unit (rad/s) on the last line; beside it (when the panel is wide enough) the
//! list of the oscillatory poles as f_n = |λ|/2π and ζ = −Re λ/|λ|. A plane under
//! [`FULL_PLANE_ROWS`] rows shows the upper half only (the poles of a real system come in
//! conjugate pairs, so the lower half mirrors it).

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::Color;
use ratatui::text::{Line, Span};
use ratatui::widgets::canvas::{Canvas, Line as CLine, Points};
use ratatui::widgets::{Paragraph, Widget};

use nalgebra::Complex;

use crate::tui::poles::Poles;
use crate::tui::theme::Theme;

/// The damping ratios drawn as rays.
pub const ZETAS: [f64; 4] = [0.1, 0.2, 0.4, 0.7];

/// Below this many rows the plane shows Im ≥ 0 only.
pub const FULL_PLANE_ROWS: u16 = 16;

/// Columns of the Im ticks left of the plane.
const TICKS_W: u16 = 6;

/// Columns of the list of poles beside the plane (when the panel has room for both).
const LIST_W: u16 = 20;

/// The marker of run `i` (0 is the passive car).
fn marker(i: usize, controlled: bool) -> &'static str {
    if !controlled {
        "o"
    } else {
        ["×", "+", "*", "#"][(i.saturating_sub(1)) % 4]
    }
}

/// The lines of the list of poles: per run its marker, then each oscillatory pole of the
/// upper half-plane by |λ| as "1.16 Hz ζ 0.23", and how many are real.
fn list_lines(p: &Poles, theme: &Theme) -> Vec<Line<'static>> {
    let mut out = vec![Line::from(Span::styled("poles: f_n, ζ", theme.dim()))];
    for (i, s) in p.sets.iter().enumerate() {
        let m = marker(i, s.controlled);
        let mut osc: Vec<&Complex<f64>> = s.poles.iter().filter(|l| l.im > 1e-9).collect();
        osc.sort_by(|a, b| a.norm().total_cmp(&b.norm()));
        for l in osc {
            let wn = l.norm();
            out.push(Line::from(vec![
                Span::styled(format!("{m} "), theme.accent()),
                Span::raw(format!(
                    "{:>5} Hz ζ {}",
                    crate::fmt_sig(wn / std::f64::consts::TAU, 3),
                    crate::fmt_sig(-l.re / wn, 2)
                )),
            ]));
        }
        let real = s.poles.iter().filter(|l| l.im.abs() <= 1e-9).count();
        if real > 0 {
            out.push(Line::from(vec![
                Span::styled(format!("{m} "), theme.accent()),
                Span::styled(format!("+{real} real"), theme.dim()),
            ]));
        }
    }
    out
}

/// Draws the pole plane; any area, down to 0x0. `hide_list`: a question hides the modes, so
/// the list of f_n and ζ is left out.
pub fn render(p: &Poles, theme: &Theme, hide_list: bool, area: Rect, buf: &mut Buffer) {
    if area.width < TICKS_W + 4 || area.height < 4 {
        return;
    }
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
    let in_range = |l: &Complex<f64>| {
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
                "  · locus {g} {}…{}",
                crate::fmt_sig(range[0], 3),
                crate::fmt_sig(range[1], 3)
            ),
            theme.dim(),
        ));
    }
    if off > 0 {
        spans.push(Span::styled(
            format!("  ◂ {off} off scale"),
            theme.warning(),
        ));
    }
    Paragraph::new(Line::from(spans)).render(Rect { height: 1, ..area }, buf);

    let list_w = if !hide_list && area.width >= TICKS_W + LIST_W + 30 {
        LIST_W
    } else {
        0
    };
    let plane = Rect {
        x: area.x + TICKS_W,
        y: area.y + 1,
        width: area.width - TICKS_W - list_w,
        height: area.height - 2,
    };
    if list_w > 0 {
        let list = Rect {
            x: plane.right() + 1,
            width: list_w - 1,
            ..plane
        };
        Paragraph::new(list_lines(p, theme)).render(list, buf);
    }
    let rows = f64::from(plane.height.max(1));
    let upper = plane.height < FULL_PLANE_ROWS;
    let x0 = re_lo * 1.15 - 1e-3;
    let x1 = re_hi.max(0.0) + 0.06 * (re_hi - x0).max(1e-3);
    let y_hi = (im * 1.1).max(1.0);
    // upper half: the real axis is the last row
    let y_lo = if upper { 0.0 } else { -y_hi };
    let cell_x = (x1 - x0) / f64::from(plane.width.max(1));
    let cell_y = (y_hi - y_lo) / rows;
    let ghost = theme.canvas(Color::DarkGray);
    let locus: Vec<(f64, f64)> = p
        .locus
        .iter()
        .flat_map(|l| {
            l.2.iter()
                .filter(|c| in_range(c) && (!upper || c.im >= 0.0))
                .map(|c| (c.re, c.im))
        })
        .collect();
    // the constant-ζ rays, dotted (a dot every cell), each to the edge of the plane: its
    // points, and where it leaves the plane (for its label)
    let mut rays: Vec<(f64, f64)> = Vec::new();
    let mut ray_ends: Vec<(f64, (f64, f64))> = Vec::new();
    for z in ZETAS {
        let (dx, dy) = (-z, (1.0f64 - z * z).sqrt());
        let t = (x0 / dx).abs().min(y_hi / dy);
        let steps = ((dx * t / cell_x).abs().max(dy * t / cell_y) * 1.0).ceil() as usize;
        for k in 1..=steps.max(1) {
            let u = t * k as f64 / steps.max(1) as f64;
            rays.push((dx * u, dy * u));
            if !upper {
                rays.push((dx * u, -dy * u));
            }
        }
        ray_ends.push((z, (dx * t, dy * t)));
    }
    let sets = p.sets.clone();
    Canvas::default()
        .x_bounds([x0, x1])
        .y_bounds([y_lo, y_hi])
        .marker(ratatui::symbols::Marker::Braille)
        .paint(move |ctx| {
            // axes
            ctx.draw(&CLine::new(x0, 0.0, x1, 0.0, ghost));
            ctx.draw(&CLine::new(0.0, y_lo, 0.0, y_hi, ghost));
            ctx.draw(&Points {
                coords: &rays,
                color: ghost,
            });
            ctx.draw(&Points {
                coords: &locus,
                color: ghost,
            });
            ctx.layer();
            // the ζ labels where the rays leave the plane (top edge or left edge)
            for (z, (x, y)) in &ray_ends {
                let label = format!("ζ{}", crate::fmt_sig(*z, 1).trim_start_matches('0'));
                let w = label.chars().count() as f64;
                let lx = (x - w * cell_x / 2.0).max(x0).min(x1 - w * cell_x);
                let ly = (y - cell_y / 2.0).max(y_lo + cell_y);
                ctx.print(lx, ly, Span::raw(label));
            }
            for (i, s) in sets.iter().enumerate() {
                for l in &s.poles {
                    if upper && l.im < 0.0 {
                        continue;
                    }
                    let (x, m) = if l.re >= x0 {
                        (l.re - cell_x / 2.0, marker(i, s.controlled))
                    } else {
                        (x0, "◂")
                    };
                    ctx.print(x, l.im.clamp(y_lo, y_hi), Span::raw(m));
                }
            }
        })
        .render(plane, buf);
    // Im ticks left of the plane: the top, 0 (and the bottom of a full plane)
    let tick = |v: f64| format!("{:>w$}", crate::fmt_sig(v, 3), w = (TICKS_W - 1) as usize);
    // rows and columns as the canvas places its labels: the bounds on the first and last
    let row_of = |v: f64| -> u16 {
        let r = ((y_hi - v) * (rows - 1.0) / (y_hi - y_lo)).floor();
        plane.y + r.clamp(0.0, rows - 1.0) as u16
    };
    buf.set_string(area.x, plane.y, tick(y_hi), theme.dim());
    buf.set_string(area.x, row_of(0.0), tick(0.0), theme.dim());
    if !upper {
        buf.set_string(area.x, plane.bottom() - 1, tick(y_lo), theme.dim());
    }
    // Re ticks and the unit on the last line: x0 at the left, 0 under the Im axis
    let y = area.bottom() - 1;
    let cols = f64::from(plane.width.max(1));
    let zero_col = plane.x
        + ((0.0 - x0) * (cols - 1.0) / (x1 - x0))
            .floor()
            .clamp(0.0, cols - 1.0) as u16;
    let left = crate::fmt_sig(x0, 3);
    buf.set_string(plane.x, y, &left, theme.dim());
    let unit = if upper {
        "Re, Im [rad/s] · Im ≥ 0"
    } else {
        "Re, Im [rad/s]"
    };
    let unit = if (unit.chars().count() as u16) + (left.chars().count() as u16) + 4
        < zero_col.saturating_sub(plane.x)
    {
        unit
    } else {
        "Re, Im [rad/s]"
    };
    let ux = plane.x
        + (zero_col.saturating_sub(plane.x)).saturating_sub(unit.chars().count() as u16) / 2
        + (left.chars().count() as u16 / 2);
    buf.set_string(ux, y, unit, theme.dim());
    buf.set_string(zero_col, y, "0", theme.dim());
}
