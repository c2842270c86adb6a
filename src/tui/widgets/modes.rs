//! The modes view: tables of the undamped modes, the damped modes and the real eigenvalues, and
//! a side view of the car (body, wheels, springs, road) moving in the selected mode shape.

use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::Color;
use ratatui::text::{Line, Span};
use ratatui::widgets::canvas::{Canvas, Circle, Line as CLine};
use ratatui::widgets::{Block, Borders, Paragraph, Widget};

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

/// What a mode looks like: for a car with four corners (DOFs `fr_…`, `fl_…`, `rr_…`, `rl_…`)
/// whose mode moves the wheels most, the wheels' pattern: the largest projection of
/// (fr, fl, rr, rl) on the orthogonal patterns in phase (1, 1, 1, 1), pitch (1, 1, −1, −1),
/// roll (1, −1, 1, −1) and warp (1, −1, −1, 1); otherwise the DOF it moves most.
fn pattern(m: &Modes, i: usize) -> String {
    let most = dominant(m, i);
    let Some(u) = m.undamped.get(i) else {
        return most;
    };
    let corner = |c: &str| {
        m.dofs
            .iter()
            .position(|d| d.starts_with(&format!("{c}_")))
            .and_then(|k| u.scaled.get(k).copied())
    };
    let (Some(fr), Some(fl), Some(rr), Some(rl)) =
        (corner("fr"), corner("fl"), corner("rr"), corner("rl"))
    else {
        return most;
    };
    if !["fr", "fl", "rr", "rl"].iter().any(|c| most.starts_with(c)) {
        return most;
    }
    let v = [fr, fl, rr, rl];
    let names = [
        ("hop in phase", [1.0, 1.0, 1.0, 1.0]),
        ("hop pitch", [1.0, 1.0, -1.0, -1.0]),
        ("hop roll", [1.0, -1.0, 1.0, -1.0]),
        ("hop warp", [1.0, -1.0, -1.0, 1.0]),
    ];
    let dot = |p: &[f64; 4]| v.iter().zip(p).map(|(a, b)| a * b).sum::<f64>().abs();
    names
        .iter()
        .max_by(|a, b| dot(&a.1).total_cmp(&dot(&b.1)))
        .map_or(most, |n| n.0.to_string())
}

/// The selected mode's shape (largest |component| = 1), DOF by DOF.
fn shape_text(m: &Modes, i: usize) -> String {
    let Some(u) = m.undamped.get(i) else {
        return String::new();
    };
    let parts: Vec<String> = m
        .dofs
        .iter()
        .zip(u.scaled.iter())
        .map(|(d, v)| format!("{d} {:+.2}", if v.abs() < 5e-3 { 0.0 } else { *v }))
        .collect();
    format!("shape: {}", parts.join("  "))
}

/// `text` cut or padded to `w` columns (the table's labels are one column a character).
fn cell(text: &str, w: usize) -> String {
    let t: String = text.chars().take(w).collect();
    format!("{t:<w$}")
}

/// One section of the modes table: a header line (`title` in the first column, then the
/// column names; when compact, `short` names the section and its columns at once) and rows;
/// `focus` marks the selected row.
struct Section {
    title: &'static str,
    short: &'static str,
    header: Vec<&'static str>,
    rows: Vec<Vec<String>>,
    focus: Option<usize>,
}

/// The three sections, undamped, damped (oscillatory) and real eigenvalues (when there are
/// any). Damped modes are numbered by |λ| as in `modes --json` and the answer functions.
fn sections(m: &Modes, selected: usize) -> Vec<Section> {
    let fmt = |x: f64, sig| crate::fmt_sig(x, sig);
    let mut out = vec![Section {
        title: "undamped",
        short: "undamped (f_n Hz)",
        header: vec!["f_n Hz", "mostly"],
        rows: m
            .undamped
            .iter()
            .enumerate()
            .map(|(i, u)| {
                let mark = if i == selected { "▶" } else { " " };
                vec![format!("{mark}{}", i + 1), fmt(u.freq_hz, 4), pattern(m, i)]
            })
            .collect(),
        focus: (selected < m.undamped.len()).then_some(selected),
    }];
    out.push(Section {
        title: "damped",
        short: "damped (f_n, f_d Hz; ζ)",
        header: vec!["f_n Hz", "f_d Hz", "ζ"],
        rows: crate::report::numbered_damped(m, false)
            .map(|(n, d)| {
                vec![
                    format!(" {n}"),
                    fmt(d.freq_hz, 4),
                    fmt(d.damped_freq_hz, 4),
                    fmt(d.damping_ratio, 3),
                ]
            })
            .collect(),
        focus: None,
    });
    if m.damped.iter().any(|d| d.real) {
        out.push(Section {
            title: "real pole",
            short: "real poles (λ 1/s; τ s)",
            header: vec!["λ 1/s", "τ s"],
            rows: crate::report::numbered_damped(m, true)
                .map(|(n, d)| {
                    vec![
                        format!(" {n}"),
                        fmt(d.eigenvalue.re, 4),
                        d.time_constant_s.map(|t| fmt(t, 3)).unwrap_or_default(),
                    ]
                })
                .collect(),
            focus: None,
        });
    }
    out
}

/// Lines of sections stacked: full form (`compact == false`: the title heads the first column,
/// columns 9, 7, 7, 5 wide) or compact (one title line naming the columns, columns 3, 6, 6, 5).
fn section_lines(secs: &[Section], compact: bool, theme: &Theme) -> Vec<Line<'static>> {
    let widths: [usize; 4] = if compact { [3, 6, 6, 5] } else { [9, 7, 7, 5] };
    let join = |cells: &[String], last_wide: bool| -> String {
        let mut line = String::new();
        for (k, c) in cells.iter().enumerate() {
            // the "mostly" column: a DOF name, up to 14 characters
            let w = if last_wide && k == 2 {
                14
            } else {
                widths[k.min(3)]
            };
            line.push_str(&cell(c, w));
            line.push(' ');
        }
        line.trim_end().to_string()
    };
    let mut out = Vec::new();
    for s in secs {
        let wide = s.title == "undamped";
        if compact {
            out.push(Line::from(Span::styled(s.short, theme.title())));
        } else {
            let mut head = vec![s.title.to_string()];
            head.extend(s.header.iter().map(|h| h.to_string()));
            out.push(Line::from(Span::styled(join(&head, wide), theme.title())));
        }
        for (k, r) in s.rows.iter().enumerate() {
            let text = join(r, wide);
            out.push(if s.focus == Some(k) {
                Line::from(Span::styled(text, theme.focus()))
            } else {
                Line::from(text)
            });
        }
    }
    out
}

/// Width of the undamped column of the compact table: number, f_n and the longest DOF name
/// (at most 14 characters).
fn compact_left_width(m: &Modes) -> u16 {
    let name = m.dofs.iter().map(|d| d.chars().count()).max().unwrap_or(6);
    (3 + 1 + 6 + 1 + name.clamp(6, 14)) as u16
}

/// Width the table wants: 44 stacked, or both columns of the compact form.
fn table_width(m: &Modes, height: u16) -> u16 {
    if (height as usize) < table_len(m) {
        (compact_left_width(m) + 2 + 23).max(44)
    } else {
        44
    }
}

/// Lines the stacked table needs.
fn table_len(m: &Modes) -> usize {
    sections(m, 0).iter().map(|s| 1 + s.rows.len()).sum()
}

/// The table of modes, in sections one under the other: the undamped modes (M, K: natural
/// frequency `f_n` and the DOF each moves most; `m` selects the one animated), the oscillatory
/// damped modes (eigenvalues of A: `f_n = |λ|/2π`, `f_d = Im λ/2π`, ζ) and the real
/// eigenvalues (no oscillation: λ and the time constant τ = −1/λ). An undamped mode and a
/// damped mode are never printed on one row: they are not pairs. When the area is too short,
/// the undamped section and the others go in two columns, each section under its own title
/// (their rows are still not pairs: the numbers differ).
pub fn table(m: &Modes, selected: usize, theme: &Theme, area: Rect, buf: &mut Buffer) {
    if area.width == 0 || area.height == 0 {
        return;
    }
    let secs = sections(m, selected);
    if (area.height as usize) >= table_len(m) || area.width < 44 {
        Paragraph::new(section_lines(&secs, false, theme)).render(area, buf);
        return;
    }
    let (left, right) = secs.split_at(1);
    let [l, sep, r] = Layout::horizontal([
        Constraint::Length(compact_left_width(m)),
        Constraint::Length(2),
        Constraint::Fill(1),
    ])
    .areas(area);
    Paragraph::new(section_lines(left, true, theme)).render(l, buf);
    let rule: Vec<Line> = (0..sep.height).map(|_| Line::from("│")).collect();
    Paragraph::new(rule).style(theme.dim()).render(sep, buf);
    Paragraph::new(section_lines(right, true, theme)).render(r, buf);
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
    let (x0, x1) = (mid - half - 0.5, mid + half + 0.5);
    // keep the picture's proportions: a terminal cell is about twice as tall as it is wide
    // the picture fills its pane (heights are exaggerated in a wide pane, as in a plot)
    let (x0, x1) = (x0, x1);
    let (y0, y1) = (-0.2f64, 2.8f64);
    let label_w = (x1 - x0) / area.width.saturating_sub(2).max(1) as f64;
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
    let body_color = theme.canvas(Color::Cyan);
    let wheel_color = theme.canvas(Color::Yellow);
    let ground = theme.canvas(Color::DarkGray);
    let wheels: Vec<(f64, f64)> = geo
        .wheels
        .iter()
        .map(|&(d, x)| (x, 0.45 + val(d) * k))
        .collect();
    let (bl, br) = (mid - half - 0.1, mid + half + 0.1);
    let zl = 1.7 + body_at(bl) * k;
    let zr = 1.7 + body_at(br) * k;
    let pitches = matches!(geo.body, Some((_, Some(_), ..)));
    // the node: the point of the body that does not move, z + x·θ = 0
    let node = match geo.body {
        Some((h, Some(p), ..)) if val(p).abs() > 1e-9 => {
            Some(-val(h) / val(p)).filter(|x| (bl..=br).contains(x))
        }
        _ => None,
    };
    let title = format!(
        " mode {}: {} Hz{} ",
        selected + 1,
        crate::fmt_sig(mode.freq_hz, 3),
        node.map_or(String::new(), |x| format!(
            ", node × {} m {} the CG",
            crate::fmt_sig(x.abs(), 2),
            if x >= 0.0 { "ahead of" } else { "behind" }
        ))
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
            ctx.draw(&CLine::new(x0, 0.0, x1, 0.0, ground));
            // x is forward: the rear on the left, the front on the right (a body that pitches)
            if pitches {
                ctx.print(x0 + label_w, 2.6, Span::raw("rear"));
                ctx.print(x1 - 6.0 * label_w, 2.6, Span::raw("front"));
            }
            if let Some(xn) = node {
                ctx.print(xn - label_w / 2.0, 1.7 + 0.25, Span::raw("×"));
            }
            // body: a box, tilted by pitch
            let h = 0.5;
            ctx.draw(&CLine::new(bl, zl, br, zr, body_color));
            ctx.draw(&CLine::new(bl, zl + h, br, zr + h, body_color));
            ctx.draw(&CLine::new(bl, zl, bl, zl + h, body_color));
            ctx.draw(&CLine::new(br, zr, br, zr + h, body_color));
            for &(x, z) in &wheels {
                ctx.draw(&Circle {
                    x,
                    y: z,
                    radius: 0.3,
                    color: wheel_color,
                });
                let zb = zl + (zr - zl) * if br > bl { (x - bl) / (br - bl) } else { 0.5 };
                ctx.draw(&CLine::new(x, z + 0.3, x, zb, wheel_color));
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
    let rows = table_len(m) as u16;
    let [left, right] = if area.width >= 70 && area.height < rows + 14 {
        Layout::horizontal([
            Constraint::Length(table_width(m, area.height)),
            Constraint::Fill(1),
        ])
        .areas(area)
    } else {
        Layout::vertical([
            Constraint::Length((rows + 1).min(area.height / 2)),
            Constraint::Fill(1),
        ])
        .areas(area)
    };
    table(m, selected, theme, left, buf);
    // the shape's numbers under the animation
    let shape = Line::from(Span::styled(shape_text(m, selected), theme.dim()));
    let shape_rows = if right.height >= 8 {
        (shape.width().div_ceil(right.width.max(1) as usize) as u16).min(3)
    } else {
        0
    };
    let [view_area, shape_area] =
        Layout::vertical([Constraint::Fill(1), Constraint::Length(shape_rows)]).areas(right);
    side_view(m, geo, selected, frame, theme, view_area, buf);
    if shape_rows > 0 {
        Paragraph::new(shape)
            .wrap(ratatui::widgets::Wrap { trim: true })
            .render(shape_area, buf);
    }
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
