//! Line charts of time responses and Bode plots: braille curves with a legend, axes with
//! units, the previous curve as a faint ghost, a log-frequency axis with decade labels.
//! `Plot` is plain data built from a result; `render` draws it into any area.

use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Axis, Chart, Dataset, GraphType, Widget};

use crate::analysis::FrequencyResponse;
use crate::experiment::Series;
use crate::tui::theme::Theme;

/// One curve: name and (x, y) points.
#[derive(Debug, Clone, PartialEq)]
pub struct Curve {
    pub name: String,
    pub points: Vec<(f64, f64)>,
}

/// Everything a chart shows.
#[derive(Debug, Clone, PartialEq)]
pub struct Plot {
    pub x_title: String,
    pub y_title: String,
    pub x_bounds: [f64; 2],
    pub y_bounds: [f64; 2],
    pub x_labels: Vec<String>,
    /// Where each of `x_labels` belongs, in x units: the labels are then drawn centred on the
    /// column the chart maps that x to. Empty: ratatui spreads `x_labels` evenly, which is
    /// exact to ±1 column for two or three labels only (ratatui issue #334).
    pub x_label_at: Vec<f64>,
    pub y_labels: Vec<String>,
    pub curves: Vec<Curve>,
    /// Previous curves, drawn faintly under the current ones.
    pub ghosts: Vec<Vec<(f64, f64)>>,
    /// Pinned curves (`P`), each with its tag ("1".."6") drawn at the curves' right ends and in
    /// the legend with its label (the slider values it was pinned at).
    pub pins: Vec<PinnedCurves>,
    /// The reading cursor, in x units: a vertical line.
    pub cursor: Option<f64>,
}

/// The curves of one pin.
#[derive(Debug, Clone, PartialEq)]
pub struct PinnedCurves {
    pub tag: String,
    pub label: String,
    pub curves: Vec<Vec<(f64, f64)>>,
}

/// The pins' curves, tagged by their order.
fn pinned<T>(
    pins: &[(String, &T)],
    curves: impl Fn(&T) -> Vec<Vec<(f64, f64)>>,
) -> Vec<PinnedCurves> {
    pins.iter()
        .enumerate()
        .map(|(k, (label, p))| PinnedCurves {
            tag: pin_tag(k),
            label: label.clone(),
            curves: curves(p),
        })
        .collect()
}

/// The tag of pin `k`: its number, readable without colour.
pub fn pin_tag(k: usize) -> String {
    format!("{}", k + 1)
}

/// Keeps at most about `2 * columns` points of `(x, y)` within `[x0, x1]`: the minimum and the
/// maximum of each column-wide bucket, in order, so peaks survive.
pub fn downsample(x: &[f64], y: &[f64], x0: f64, x1: f64, columns: usize) -> Vec<(f64, f64)> {
    let n = x.len().min(y.len());
    let idx: Vec<usize> = (0..n)
        .filter(|&i| x[i] >= x0 && x[i] <= x1 && y[i].is_finite() && x[i].is_finite())
        .collect();
    let columns = columns.max(1);
    if idx.len() <= 2 * columns {
        return idx.iter().map(|&i| (x[i], y[i])).collect();
    }
    let mut out = Vec::with_capacity(2 * columns + 2);
    let per = idx.len() as f64 / columns as f64;
    for c in 0..columns {
        let lo = (c as f64 * per) as usize;
        let hi = (((c + 1) as f64 * per) as usize).min(idx.len());
        if lo >= hi {
            continue;
        }
        let bucket = &idx[lo..hi];
        let (mut imin, mut imax) = (bucket[0], bucket[0]);
        for &i in bucket {
            if y[i] < y[imin] {
                imin = i;
            }
            if y[i] > y[imax] {
                imax = i;
            }
        }
        let (a, b) = if imin <= imax {
            (imin, imax)
        } else {
            (imax, imin)
        };
        out.push((x[a], y[a]));
        if b != a {
            out.push((x[b], y[b]));
        }
    }
    out
}

/// Bounds around the y values of all curves, padded by 8 %, never empty.
fn y_bounds<'a>(sets: impl Iterator<Item = &'a [(f64, f64)]>) -> [f64; 2] {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in sets {
        for &(_, y) in s {
            lo = lo.min(y);
            hi = hi.max(y);
        }
    }
    if !lo.is_finite() || !hi.is_finite() {
        return [-1.0, 1.0];
    }
    let span = hi - lo;
    let pad = if span > 1e-12 * hi.abs().max(lo.abs()).max(1e-300) {
        span * 0.08
    } else {
        lo.abs().max(1e-3) * 0.1
    };
    [lo - pad, hi + pad]
}

/// A number for an axis label: 3 significant digits.
pub fn label(v: f64) -> String {
    if v.abs() < 1e-12 {
        "0".into()
    } else {
        crate::fmt_sig(v, 3)
    }
}

/// The middle of an axis, 0 when it is within a thousandth of the span of it (a symmetric
/// ±58 mm axis reads "0" in its middle, not "0.0063").
fn middle(b: [f64; 2]) -> f64 {
    let m = (b[0] + b[1]) / 2.0;
    if m.abs() <= 1e-3 * (b[1] - b[0]).abs() {
        0.0
    } else {
        m
    }
}

fn three_labels(b: [f64; 2]) -> Vec<String> {
    vec![label(b[0]), label(middle(b)), label(b[1])]
}

/// The chart of some outputs of a time response over the first `window` seconds.
pub fn series_plot(
    s: &Series,
    ghost: Option<&Series>,
    outputs: &[usize],
    window: f64,
    columns: usize,
    pins: &[(String, &Series)],
) -> Plot {
    let t_end = s.t.last().copied().unwrap_or(1.0).max(1e-9);
    let t1 = (t_end * window).max(1e-9);
    let curves: Vec<Curve> = outputs
        .iter()
        .filter_map(|&i| s.outputs.get(i))
        .map(|(name, _, y)| Curve {
            name: name.clone(),
            points: downsample(&s.t, y, 0.0, t1, columns),
        })
        .collect();
    let ghosts: Vec<Vec<(f64, f64)>> = match ghost {
        Some(g) => curves
            .iter()
            .filter_map(|c| {
                g.output(&c.name)
                    .map(|y| downsample(&g.t, y, 0.0, t1, columns))
            })
            .collect(),
        None => Vec::new(),
    };
    let pins = pinned(pins, |p| {
        curves
            .iter()
            .filter_map(|c| {
                p.output(&c.name)
                    .map(|y| downsample(&p.t, y, 0.0, t1, columns))
            })
            .collect()
    });
    let unit = outputs
        .first()
        .and_then(|&i| s.outputs.get(i))
        .map(|o| o.1.clone())
        .unwrap_or_default();
    let yb = y_bounds(
        curves
            .iter()
            .map(|c| c.points.as_slice())
            .chain(ghosts.iter().map(|g| g.as_slice()))
            .chain(
                pins.iter()
                    .flat_map(|p| p.curves.iter().map(|c| c.as_slice())),
            ),
    );
    // ticks in engineering units (mm, µm), the data stays in SI
    let sc = super::metrics::scale(&unit, yb[0].abs().max(yb[1].abs()));
    Plot {
        x_title: "t [s]".into(),
        y_title: format!("[{}]", sc.unit),
        x_bounds: [0.0, t1],
        y_bounds: yb,
        x_labels: three_labels([0.0, t1]),
        x_label_at: Vec::new(),
        y_labels: yb_labels(yb, &sc),
        curves,
        ghosts,
        pins,
        cursor: None,
    }
}

fn yb_labels(b: [f64; 2], sc: &super::metrics::Scale) -> Vec<String> {
    [b[0], middle(b), b[1]]
        .iter()
        .map(|v| label(v * sc.factor))
        .collect()
}

/// Which half of a Bode plot.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BodePart {
    Magnitude,
    Phase,
}

/// A Bode plot against log10 f, with a label at every decade (0.1, 1, 10, 100 Hz).
pub fn bode_plot(
    fr: &FrequencyResponse,
    ghost: Option<&FrequencyResponse>,
    part: BodePart,
    columns: usize,
    pins: &[(String, &FrequencyResponse)],
) -> Plot {
    let lx = |f: &[f64]| -> Vec<f64> {
        f.iter()
            .map(|v| if *v > 0.0 { v.log10() } else { f64::NAN })
            .collect()
    };
    let pick = |r: &FrequencyResponse| match part {
        BodePart::Magnitude => r.magnitude_db.clone(),
        BodePart::Phase => r.phase_deg.clone(),
    };
    let fmin = fr.f_hz.first().copied().unwrap_or(0.1).max(1e-6);
    let fmax = fr.f_hz.last().copied().unwrap_or(100.0).max(fmin * 10.0);
    let d0 = fmin.log10().floor();
    let d1 = fmax.log10().ceil().max(d0 + 1.0);
    let x = lx(&fr.f_hz);
    let curve = Curve {
        name: match part {
            BodePart::Magnitude => format!("|{} / {}|", fr.to, fr.from),
            BodePart::Phase => "phase".into(),
        },
        points: downsample(&x, &pick(fr), d0, d1, columns),
    };
    let ghosts: Vec<Vec<(f64, f64)>> = ghost
        .map(|g| vec![downsample(&lx(&g.f_hz), &pick(g), d0, d1, columns)])
        .unwrap_or_default();
    let pins = pinned(pins, |p| {
        vec![downsample(&lx(&p.f_hz), &pick(p), d0, d1, columns)]
    });
    let yb = y_bounds(
        std::iter::once(curve.points.as_slice())
            .chain(ghosts.iter().map(|g| g.as_slice()))
            .chain(
                pins.iter()
                    .flat_map(|p| p.curves.iter().map(|c| c.as_slice())),
            ),
    );
    let decades = (d1 - d0) as i32;
    let x_label_at: Vec<f64> = (0..=decades.clamp(1, 12)).map(|k| d0 + k as f64).collect();
    let x_labels = x_label_at
        .iter()
        .map(|&lf| crate::fmt_sig(10f64.powf(lf), 3))
        .collect();
    Plot {
        x_title: "f [Hz]".into(),
        y_title: match part {
            BodePart::Magnitude => "[dB]".into(),
            BodePart::Phase => "[deg]".into(),
        },
        x_bounds: [d0, d1],
        y_bounds: yb,
        x_labels,
        x_label_at,
        y_labels: three_labels(yb),
        curves: vec![curve],
        ghosts,
        pins,
        cursor: None,
    }
}

/// Draws a plot; any area, down to 0x0.
pub fn render(plot: &Plot, theme: &Theme, area: Rect, buf: &mut Buffer) {
    if area.width == 0 || area.height == 0 {
        return;
    }
    // the legend: one line above the chart, so it never hides a curve; the pins' labels on a
    // second line when there are pins and room
    let area = if area.height >= 4 && !plot.curves.is_empty() {
        let mut spans: Vec<Span> = Vec::new();
        for (i, c) in plot.curves.iter().enumerate() {
            spans.push(Span::styled(
                format!(" {}━━ ", theme.legend_tag(i)),
                theme.series(i),
            ));
            spans.push(Span::raw(c.name.clone()));
        }
        let mut pin_spans: Vec<Span> = vec![Span::styled(" pinned:", theme.dim())];
        for p in &plot.pins {
            pin_spans.push(Span::styled(format!(" {}:", p.tag), theme.accent()));
            pin_spans.push(Span::styled(p.label.clone(), theme.pinned()));
        }
        let two = !plot.pins.is_empty() && area.height >= 10;
        if !two && !plot.pins.is_empty() {
            spans.extend(pin_spans.clone());
        }
        if !plot.ghosts.is_empty() {
            spans.push(Span::styled("  ━━ before the last change", theme.ghost()));
        }
        Line::from(spans).render(Rect { height: 1, ..area }, buf);
        let rows = if two {
            Line::from(pin_spans).render(
                Rect {
                    y: area.y + 1,
                    height: 1,
                    ..area
                },
                buf,
            );
            2
        } else {
            1
        };
        Rect {
            y: area.y + rows,
            height: area.height - rows,
            ..area
        }
    } else {
        area
    };
    let mut datasets: Vec<Dataset> = plot
        .ghosts
        .iter()
        .map(|g| {
            Dataset::default()
                .marker(ratatui::symbols::Marker::Braille)
                .graph_type(GraphType::Line)
                .style(theme.ghost())
                .data(g)
        })
        .collect();
    for p in &plot.pins {
        for c in &p.curves {
            datasets.push(
                Dataset::default()
                    .marker(ratatui::symbols::Marker::Braille)
                    .graph_type(GraphType::Line)
                    .style(theme.pinned())
                    .data(c),
            );
        }
    }
    for (i, c) in plot.curves.iter().enumerate() {
        datasets.push(
            Dataset::default()
                .marker(theme.marker(i))
                .graph_type(GraphType::Line)
                .style(theme.series(i))
                .data(&c.points),
        );
    }
    let labels =
        |v: &[String]| -> Vec<Span<'static>> { v.iter().map(|s| Span::raw(s.clone())).collect() };
    // labels at their x: ratatui lays out blank stand-ins of the same first width (so the
    // chart's layout is unchanged) and the labels are drawn afterwards; the chart leaves room
    // on the right for half of the last label
    let placed = !plot.x_label_at.is_empty() && plot.x_label_at.len() == plot.x_labels.len();
    let full = area;
    let (area, x_labels) = if placed {
        let w = |s: &String| s.chars().count();
        let first = plot.x_labels.first().map(w).unwrap_or(0);
        let pad = plot.x_labels.last().map(w).unwrap_or(0) as u16 / 2;
        let stand_ins = vec![Span::raw(" ".repeat(first)), Span::raw(" ")];
        let narrower = Rect {
            width: area.width.saturating_sub(pad),
            ..area
        };
        (narrower, stand_ins)
    } else {
        (area, labels(&plot.x_labels))
    };
    let chart = Chart::new(datasets)
        .x_axis(
            Axis::default()
                .title(Span::styled(plot.x_title.clone(), theme.dim()))
                .bounds(plot.x_bounds)
                .labels(x_labels),
        )
        .y_axis(
            Axis::default()
                .title(Span::styled(plot.y_title.clone(), theme.dim()))
                .bounds(plot.y_bounds)
                .labels(labels(&plot.y_labels)),
        )
        .legend_position(None);
    chart.render(area, buf);
    if placed {
        place_x_labels(plot, area, full, buf);
    }
    overlay_marks(plot, theme, area, buf);
}

/// The pins' tags at the right ends of their curves and the cursor's vertical line, over the
/// chart's data area.
fn overlay_marks(plot: &Plot, theme: &Theme, area: Rect, buf: &mut Buffer) {
    let Some((_, axis_row, x0, w)) = x_axis_layout(plot, area) else {
        return;
    };
    let top = area.y;
    if axis_row <= top {
        return;
    }
    let rows = axis_row - top;
    let row_of = |y: f64| -> u16 {
        let b = plot.y_bounds;
        let u = ((y - b[0]) / (b[1] - b[0])).clamp(0.0, 1.0);
        top + ((1.0 - u) * (rows - 1) as f64).round() as u16
    };
    if let Some(c) = plot.cursor {
        let col = data_column(c, plot.x_bounds, x0, w);
        for y in top..axis_row {
            if let Some(cell) = buf.cell_mut((col, y)) {
                if cell.symbol() == " " {
                    cell.set_symbol("┊");
                    cell.set_style(theme.accent());
                }
            }
        }
    }
    for p in &plot.pins {
        for c in &p.curves {
            if let Some(&(x, y)) = c.last() {
                let col = data_column(x, plot.x_bounds, x0, w);
                buf.set_string(col, row_of(y), &p.tag, theme.accent());
            }
        }
    }
}

/// The x-axis rows and data columns of a ratatui `Chart` without a block in `area`, as its
/// layout computes them (ratatui 0.30 `Chart::layout`): the label row is the last row, the
/// axis the one above; the y axis sits right of the widest y label (or of the first x label
/// minus one column, at most a third of the width) and the data start one column further.
/// `None` when the area is too small for x labels.
fn x_axis_layout(plot: &Plot, area: Rect) -> Option<(u16, u16, u16, u16)> {
    if area.height < 3 || area.width == 0 {
        return None;
    }
    let first_label_width = plot
        .x_labels
        .first()
        .map(|s| s.chars().count())
        .unwrap_or(0) as u16;
    let label_row = area.bottom() - 1;
    let axis_row = label_row - 1;
    let y_w = plot
        .y_labels
        .iter()
        .map(|l| l.chars().count())
        .max()
        .unwrap_or(0) as u16;
    let has_y = !plot.y_labels.is_empty();
    let left = y_w
        .max(first_label_width.saturating_sub(u16::from(has_y)))
        .min(area.width / 3);
    let mut x = area.left() + left;
    if has_y && x + 1 < area.right() {
        x += 1;
    }
    let width = area.right().saturating_sub(x);
    (width > 0).then_some((label_row, axis_row, x, width))
}

/// The data column of `v` in a chart whose data area starts at column `x0` and is `w` wide:
/// ratatui's braille canvas puts `v` on dot `round(u·(2w − 1))`, `u = (v − b0)/(b1 − b0)`,
/// two dots a column.
pub fn data_column(v: f64, bounds: [f64; 2], x0: u16, w: u16) -> u16 {
    let u = ((v - bounds[0]) / (bounds[1] - bounds[0])).clamp(0.0, 1.0);
    let dot = (u * (2.0 * w as f64 - 1.0)).round() as u16;
    x0 + dot / 2
}

/// Draws `plot.x_labels` centred on the columns of `plot.x_label_at` (within `full`, the area
/// before the right margin was taken), with a tick `┴` on the axis; a label that would touch
/// the previous one is left out.
fn place_x_labels(plot: &Plot, area: Rect, full: Rect, buf: &mut Buffer) {
    let Some((label_row, axis_row, x0, w)) = x_axis_layout(plot, area) else {
        return;
    };
    let mut free_from = full.left();
    for (text, &at) in plot.x_labels.iter().zip(&plot.x_label_at) {
        if !at.is_finite() {
            continue;
        }
        let col = data_column(at, plot.x_bounds, x0, w);
        let n = text.chars().count() as u16;
        let start = col
            .saturating_sub(n.saturating_sub(1) / 2)
            .max(full.left())
            .min(full.right().saturating_sub(n));
        if start < free_from {
            continue;
        }
        buf.set_string(start, label_row, text, ratatui::style::Style::default());
        free_from = start + n + 1;
        if let Some(c) = buf.cell_mut((col, axis_row)) {
            if c.symbol() == ratatui::symbols::line::HORIZONTAL {
                c.set_symbol("┴");
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn downsample_keeps_peaks_and_bounds_the_count() {
        let x: Vec<f64> = (0..10_000).map(|i| i as f64 * 1e-3).collect();
        let mut y = vec![0.0; 10_000];
        y[5_001] = 7.0;
        let d = downsample(&x, &y, 0.0, 10.0, 50);
        assert!(d.len() <= 100);
        assert!(d.iter().any(|p| p.1 == 7.0));
        assert!(downsample(&x, &y, 0.0, 10.0, 0).len() <= 2);
        assert!(downsample(&[], &[], 0.0, 1.0, 10).is_empty());
    }

    #[test]
    fn bounds_are_never_empty() {
        let flat = [(0.0, 2.0), (1.0, 2.0)];
        let b = y_bounds(std::iter::once(&flat[..]));
        assert!(b[0] < 2.0 && b[1] > 2.0);
        assert_eq!(y_bounds(std::iter::empty()), [-1.0, 1.0]);
    }
}
