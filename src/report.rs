//! Plain-text views of results: aligned tables, named matrices and textplots charts. Used by
//! the command line and by lesson renders; numbers are rounded here (6 significant digits)
//! so that output is stable across machines.

use crate::analysis::{DampedMode, FrequencyResponse, Modes, UndampedMode};
use crate::experiment::Series;
use crate::fmt_sig;
use nalgebra::DMatrix;
use std::fmt::Write;
use textplots::{Chart, LabelBuilder, LabelFormat, Plot, Shape};

/// Makes text safe to print on a terminal: every control character but `\n` and `\t` (C0,
/// DEL, C1, so also ESC, which starts every escape sequence: OSC 52 writes the clipboard, OSC 0
/// the window title) is written as the visible escape `\u001b`. The rest of a neutralised
/// sequence is plain text. Inside a JSON string that escape means the same character, so JSON
/// text stays valid and keeps its content (serde_json already escapes C0, not DEL or C1).
pub fn sanitize(s: &str) -> std::borrow::Cow<'_, str> {
    let bad = |c: char| c.is_control() && c != '\n' && c != '\t';
    if !s.chars().any(bad) {
        return std::borrow::Cow::Borrowed(s);
    }
    let mut o = String::with_capacity(s.len() + 16);
    for c in s.chars() {
        if bad(c) {
            let _ = write!(o, "\\u{:04x}", c as u32);
        } else {
            o.push(c);
        }
    }
    std::borrow::Cow::Owned(o)
}

/// A number for a table: 6 significant digits, `-0` shown as `0`.
pub fn num(x: f64) -> String {
    let s = fmt_sig(x, 6);
    if s == "-0" {
        "0".into()
    } else {
        s
    }
}

/// Zero for entries below `1e-12·scale`: round-off noise (1e-17) would otherwise differ
/// between machines and clutter a matrix.
pub fn clean(x: f64, scale: f64) -> f64 {
    if x.abs() <= 1e-12 * scale {
        0.0
    } else {
        x
    }
}

/// An aligned table: first column left-aligned, the others right-aligned.
pub fn table(header: &[&str], rows: &[Vec<String>]) -> String {
    let ncol = header.len();
    let mut w: Vec<usize> = header.iter().map(|h| h.chars().count()).collect();
    for r in rows {
        for (i, c) in r.iter().enumerate().take(ncol) {
            w[i] = w[i].max(c.chars().count());
        }
    }
    // numeric columns right-aligned, text columns left-aligned
    let numeric: Vec<bool> = (0..ncol)
        .map(|i| {
            rows.iter().all(|r| {
                r.get(i).is_none_or(|c| {
                    c.is_empty()
                        || c == "–"
                        || c == "not settled"
                        || c.trim_start_matches('-')
                            .starts_with(|ch: char| ch.is_ascii_digit())
                })
            })
        })
        .collect();
    let mut out = String::new();
    let line = |out: &mut String, cells: &[String]| {
        let mut s = String::new();
        for (i, c) in cells.iter().enumerate().take(ncol) {
            let pad = w[i].saturating_sub(c.chars().count());
            if i == 0 || !numeric[i] {
                if i > 0 {
                    s.push_str("  ");
                }
                s.push_str(c);
                s.push_str(&" ".repeat(pad));
            } else {
                s.push_str("  ");
                s.push_str(&" ".repeat(pad));
                s.push_str(c);
            }
        }
        out.push_str(s.trim_end());
        out.push('\n');
    };
    line(
        &mut out,
        &header.iter().map(|s| s.to_string()).collect::<Vec<_>>(),
    );
    let total: usize = w.iter().sum::<usize>() + 2 * (ncol.saturating_sub(1));
    out.push_str(&"-".repeat(total));
    out.push('\n');
    for r in rows {
        line(&mut out, r);
    }
    out
}

/// A matrix with row and column names.
pub fn matrix(name: &str, m: &DMatrix<f64>, rows: &[String], cols: &[String]) -> String {
    let mut header = vec![name.to_string()];
    header.extend(cols.iter().cloned());
    let hdr: Vec<&str> = header.iter().map(|s| s.as_str()).collect();
    let scale = m.amax();
    let body: Vec<Vec<String>> = (0..m.nrows())
        .map(|i| {
            let mut r = vec![rows.get(i).cloned().unwrap_or_default()];
            r.extend((0..m.ncols()).map(|j| num(clean(m[(i, j)], scale))));
            r
        })
        .collect();
    table(&hdr, &body)
}

/// A textplots line chart with a title line and axis labels; `width` ≥ 32 dots.
pub fn chart(
    title: &str,
    x_label: &str,
    y_label: &str,
    points: &[(f64, f64)],
    width: u32,
    height: u32,
) -> String {
    let pts: Vec<(f32, f32)> = points
        .iter()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .map(|(x, y)| (*x as f32, *y as f32))
        .collect();
    let mut out = format!("{title}  [{y_label} vs {x_label}]\n");
    if pts.len() < 2 {
        out.push_str("(no data to plot)\n");
        return out;
    }
    let (xmin, xmax) = pts
        .iter()
        .fold((f32::MAX, f32::MIN), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let (mut ymin, mut ymax) = pts
        .iter()
        .fold((f32::MAX, f32::MIN), |(a, b), p| (a.min(p.1), b.max(p.1)));
    if (ymax - ymin).abs() < 1e-12 * (1.0 + ymax.abs()) {
        ymin -= 1.0;
        ymax += 1.0;
    }
    let xmax = if xmax > xmin { xmax } else { xmin + 1.0 };
    let shape = Shape::Lines(&pts);
    let mut chart = Chart::new_with_y_range(width.max(32), height.max(3), xmin, xmax, ymin, ymax);
    let c = chart
        .lineplot(&shape)
        .x_label_format(LabelFormat::Custom(Box::new(|v| fmt_sig(v as f64, 3))))
        .y_label_format(LabelFormat::Custom(Box::new(|v| fmt_sig(v as f64, 3))));
    c.axis();
    c.figures();
    let _ = write!(out, "{c}");
    out
}

/// Table of response metrics and one chart per output. `t_peak` and settling count from the
/// first input event (said in the header); the charts' time axes are absolute.
pub fn series_text(s: &Series) -> String {
    let mut out = String::new();
    let opt = |v: Option<f64>| v.map(num).unwrap_or_else(|| "–".into());
    let rows: Vec<Vec<String>> = s
        .outputs
        .iter()
        .zip(&s.final_values)
        .map(|((name, unit, y), fin)| {
            let m = crate::analysis::metrics(&s.t, y, *fin, &s.event);
            vec![
                name.clone(),
                unit.clone(),
                num(m.peak),
                num(m.peak_time),
                opt(m.static_value),
                num(m.at_t_end),
                opt(m.overshoot_pct),
                m.settling.text(),
                num(m.rms),
            ]
        })
        .collect();
    let _ = writeln!(
        out,
        "model {}, method {}, {} samples, t = 0..{} s",
        s.model,
        s.method.name(),
        s.t.len(),
        num(s.t.last().copied().unwrap_or(0.0))
    );
    let _ = writeln!(
        out,
        "{}; static = DC value for the road at t_end, at t_end = last sample",
        s.event.describe()
    );
    out.push_str(&table(
        &[
            "output",
            "unit",
            "peak |y|",
            "t_peak s",
            "static",
            "at t_end",
            "overshoot %",
            "settle 2% s",
            "rms",
        ],
        &rows,
    ));
    for (name, unit, y) in &s.outputs {
        let pts: Vec<(f64, f64)> = s.t.iter().copied().zip(y.iter().copied()).collect();
        out.push('\n');
        out.push_str(&chart(name, "t s", unit, &pts, 120, 40));
    }
    out
}

/// The damped modes that are oscillatory (`real == false`) or real, each with its number in
/// the one numbering of all damped modes (1-based, by |λ|, as `--json` and the answer
/// functions): the rows of the mode tables here and in the terminal's modes panel.
pub fn numbered_damped(m: &Modes, real: bool) -> impl Iterator<Item = (usize, &DampedMode)> {
    m.damped
        .iter()
        .enumerate()
        .filter(move |(_, d)| d.real == real)
        .map(|(i, d)| (i + 1, d))
}

/// Mode tables: undamped (frequency and scaled shape), the oscillatory damped modes
/// (eigenvalue, `f_n = |λ|/2π`, `f_d = Im λ/2π`, ζ) and, apart, the real eigenvalues with their
/// time constants. Damped modes keep one numbering (by |λ|, as `--json` and the answer
/// functions), so a real eigenvalue's number is missing from the oscillatory table.
pub fn modes_text(model: &str, m: &Modes) -> String {
    let mut out = format!(
        "model {model}: undamped modes (K − ω²M)φ = 0, f_n = ω/2π, shapes scaled to max |φ| = 1\n"
    );
    let mut hdr = vec!["mode".to_string(), "f_n Hz".to_string()];
    hdr.extend(m.dofs.iter().cloned());
    let h: Vec<&str> = hdr.iter().map(|s| s.as_str()).collect();
    // one row a mode: number, f_n, then the shape as `shape` writes it
    let undamped = |shape: &dyn Fn(&UndampedMode) -> Vec<String>| -> Vec<Vec<String>> {
        m.undamped
            .iter()
            .enumerate()
            .map(|(i, u)| {
                let mut r = vec![format!("{}", i + 1), num(u.freq_hz)];
                r.extend(shape(u));
                r
            })
            .collect()
    };
    let rows = undamped(&|u| {
        u.scaled
            .iter()
            .map(|v| fmt_sig(clean(*v, 1e3), 4))
            .collect()
    });
    out.push_str(&table(&h, &rows));
    out.push_str("\nmass-normalised shapes (φᵀMφ = 1)\n");
    let rows = undamped(&|u| {
        let sc = u.shape.amax() * 1e3;
        u.shape.iter().map(|v| fmt_sig(clean(*v, sc), 4)).collect()
    });
    out.push_str(&table(&h, &rows));
    out.push_str(
        "\ndamped modes (eigenvalues λ of A, one of each pair; natural f_n = |λ|/2π, damped f_d = Im λ/2π, ζ = −Re λ/|λ|)\n",
    );
    let rows: Vec<Vec<String>> = numbered_damped(m, false)
        .map(|(n, d)| {
            vec![
                format!("{n}"),
                num(d.eigenvalue.re),
                num(d.eigenvalue.im),
                num(d.freq_hz),
                num(d.damped_freq_hz),
                fmt_sig(d.damping_ratio, 4),
            ]
        })
        .collect();
    out.push_str(&table(
        &["mode", "Re λ 1/s", "Im λ rad/s", "f_n Hz", "f_d Hz", "ζ"],
        &rows,
    ));
    let real: Vec<Vec<String>> = numbered_damped(m, true)
        .map(|(n, d)| {
            vec![
                format!("{n}"),
                num(d.eigenvalue.re),
                d.time_constant_s.map(num).unwrap_or_else(|| "-".into()),
            ]
        })
        .collect();
    if !real.is_empty() {
        out.push_str(
            "\nreal eigenvalues (no oscillation: the response decays as e^(λt), time constant τ = −1/λ;\n\
             MATLAB's damp and --json list them with ζ = 1 and f_n = |λ|/2π, which is not critical damping)\n",
        );
        out.push_str(&table(&["mode", "λ 1/s", "τ s"], &real));
    }
    out
}

/// Peaks table, a few rows of the response, and magnitude and phase charts (log f axis).
pub fn bode_text(model: &str, fr: &FrequencyResponse) -> String {
    let mut out = format!(
        "model {model}: frequency response {} → {} ({}), {} points, {}..{} Hz\n",
        fr.from,
        fr.to,
        fr.unit,
        fr.f_hz.len(),
        num(fr.f_hz.first().copied().unwrap_or(0.0)),
        num(fr.f_hz.last().copied().unwrap_or(0.0))
    );
    let rows: Vec<Vec<String>> = fr
        .peaks
        .iter()
        .enumerate()
        .map(|(i, p)| {
            if p.unbounded {
                vec![
                    format!("{}", i + 1),
                    num(p.f_hz),
                    "unbounded".into(),
                    "∞".into(),
                ]
            } else {
                vec![
                    format!("{}", i + 1),
                    num(p.f_hz),
                    fmt_sig(p.magnitude_db, 4),
                    fmt_sig(10f64.powf(p.magnitude_db / 20.0), 4),
                ]
            }
        })
        .collect();
    out.push_str("resonance peaks\n");
    out.push_str(&table(&["peak", "f Hz", "|G| dB", "|G|"], &rows));
    if fr.peaks.iter().any(|p| p.unbounded) {
        out.push_str(
            "unbounded: an undamped mode (Re λ = 0) at that frequency; |G| has no finite peak\n\
             (the chart's values near it are just where the grid happens to fall)\n",
        );
    }
    let mag: Vec<(f64, f64)> = fr
        .f_hz
        .iter()
        .map(|f| f.log10())
        .zip(fr.magnitude_db.iter().copied())
        .collect();
    let ph: Vec<(f64, f64)> = fr
        .f_hz
        .iter()
        .map(|f| f.log10())
        .zip(fr.phase_deg.iter().copied())
        .collect();
    out.push('\n');
    out.push_str(&chart("magnitude", "log10(f / Hz)", "dB", &mag, 120, 40));
    out.push('\n');
    out.push_str(&chart("phase", "log10(f / Hz)", "deg", &ph, 120, 40));
    out
}

/// Eigenvalues sorted by |λ|, then by imaginary part (conjugate pairs adjacent, negative first).
pub fn sorted_eigs(eigs: &[nalgebra::Complex<f64>]) -> Vec<nalgebra::Complex<f64>> {
    let mut v = eigs.to_vec();
    v.sort_by(|a, b| a.norm().total_cmp(&b.norm()).then(a.im.total_cmp(&b.im)));
    v
}

/// Rows "Re λ, Im λ, f_n Hz, ζ" for the eigenvalues with Im λ ≥ 0 (one of each pair).
fn eigen_rows(eigs: &[nalgebra::Complex<f64>]) -> Vec<Vec<String>> {
    sorted_eigs(eigs)
        .iter()
        .map(|l| crate::analysis::clean_eigenvalue(*l))
        .filter(|l| l.im >= 0.0)
        .map(|l| {
            let wn = l.norm();
            let zeta = crate::analysis::damping_ratio(l);
            vec![
                fmt_sig(l.re, 6),
                fmt_sig(l.im, 6),
                fmt_sig(wn / std::f64::consts::TAU, 4),
                fmt_sig(zeta, 4),
            ]
        })
        .collect()
}

/// The `lqr` text: weights, gain matrix with state names, residual, eigenvalues.
pub fn lqr_text(
    model: &str,
    weights: &[(String, f64)],
    r: &str,
    d: &crate::control::LqrDesign,
) -> String {
    let mut out = format!("model {model}: LQR, u = −K (x − x_ss(road)), J = ∫ Σ Q·y² + R·u² dt\n");
    let w: Vec<String> = weights
        .iter()
        .map(|(n, v)| format!("{n} {}", num(*v)))
        .collect();
    let _ = writeln!(out, "weights Q: {}; R: {r}\n", w.join(", "));
    if d.states.len() > 6 {
        // wide gains read better as a column per actuator
        out.push_str("Kᵀ (one row per state, one column per actuator; N per state unit)\n");
        out.push_str(&matrix("state", &d.k.transpose(), &d.states, &d.actuators));
    } else {
        out.push_str("K (one row per actuator; N per state unit)\n");
        out.push_str(&matrix("K", &d.k, &d.actuators, &d.states));
    }
    let _ = writeln!(
        out,
        "\nRiccati residual ‖AᵀP + PA − (PB+N)K + Q‖_F / (‖Q‖_F + ‖AᵀP + PA‖_F + ‖(PB+N)K‖_F) = {:.3e} (at most {:.0e})",
        d.riccati_residual,
        crate::control::care::RESIDUAL_TOLERANCE
    );
    out.push_str("\nclosed-loop eigenvalues of A − B K (one of each conjugate pair)\n");
    out.push_str(&table(
        &["Re λ 1/s", "Im λ rad/s", "f_n Hz", "ζ"],
        &eigen_rows(&d.closed_loop_eigenvalues),
    ));
    out.push_str("\nopen-loop (passive) eigenvalues of A\n");
    out.push_str(&table(
        &["Re λ 1/s", "Im λ rad/s", "f_n Hz", "ζ"],
        &eigen_rows(&d.open_loop_eigenvalues),
    ));
    out
}

/// The `compare` table: one row per metric, one column per run; active runs show the change
/// against passive in %.
pub fn comparison_text(c: &crate::scenario::compare::Comparison, road: &str) -> String {
    use crate::scenario::compare::RunMetrics;
    let mut out = format!("model {}: passive vs active on road {road}\n", c.model);
    out.push_str(
        "(body accel = body_accel; body = body displacement; change against passive in %)\n",
    );
    let _ = writeln!(
        out,
        "({}; static wheel load {})",
        c.event.describe_settling(),
        if c.outputs.tires.is_empty() {
            "unknown: no tyre-deflection output is a model tyre's".to_string()
        } else {
            c.outputs
                .tires
                .iter()
                .map(|t| format!("{} N ({})", fmt_sig(t.static_load, 4), t.tire))
                .collect::<Vec<_>>()
                .join(", ")
        }
    );
    if c.physics != "linear" || c.run_in.is_some() {
        let _ = writeln!(
            out,
            "(physics {}{})",
            c.physics,
            c.run_in.map_or(String::new(), |t| format!(
                "; metrics from t = {} s: the nonlinear run-in on a random road is skipped",
                fmt_sig(t, 3)
            ))
        );
    }
    if let Some(note) = &c.physics_note {
        let _ = writeln!(out, "({note})");
    }
    type Metric = (&'static str, &'static str, fn(&RunMetrics) -> Option<f64>);
    let metrics: [Metric; 13] = [
        ("accel peak |y|", "m/s²", |r| Some(r.body_accel_peak)),
        ("accel RMS", "m/s²", |r| Some(r.body_accel_rms)),
        ("body peak |y|", "m", |r| Some(r.body_peak)),
        ("body settle 2%", "s", |r| r.body_settling_time),
        ("travel peak |y|", "m", |r| Some(r.travel_peak)),
        ("travel RMS", "m", |r| Some(r.travel_rms)),
        ("tyre defl. peak |y|", "m", |r| Some(r.tire_deflection_peak)),
        ("tyre load RMS", "N", |r| r.tire_load_rms),
        ("tyre load RMS", "% static", |r| r.tire_load_rms_pct),
        ("tyre lift-off", "% of time", |r| r.lift_off_pct),
        ("force peak |y|", "N", |r| Some(r.force_peak)),
        ("force RMS", "N", |r| Some(r.force_rms)),
        ("power mean |F·v|", "W", |r| r.power),
    ];
    let mut header: Vec<String> = vec!["metric".into(), "unit".into()];
    header.extend(c.runs.iter().map(|r| r.label.clone()));
    let hdr: Vec<&str> = header.iter().map(|s| s.as_str()).collect();
    let base = c.runs.first();
    let rows: Vec<Vec<String>> = metrics
        .iter()
        .map(|(name, unit, f)| {
            let mut row = vec![name.to_string(), unit.to_string()];
            for (i, r) in c.runs.iter().enumerate() {
                let Some(v) = f(r) else {
                    let why = if *name == "body settle 2%" && r.body_settling == "not_settled" {
                        "not settled"
                    } else {
                        "–"
                    };
                    row.push(why.to_string());
                    continue;
                };
                let p = base.and_then(f).unwrap_or(0.0);
                let relative = !name.starts_with("force") && !name.starts_with("power");
                let mut cell = if i > 0 && p != 0.0 && relative && !unit.starts_with('%') {
                    let pct = ((v - p) / p * 100.0).round();
                    let pct = if pct == 0.0 { 0.0 } else { pct };
                    format!("{} ({:+}%)", fmt_sig(v, 4), pct)
                } else {
                    fmt_sig(v, 4)
                };
                // a linear tyre that pulls: not a number to read as the car's (issue 21)
                if *name == "tyre lift-off" && r.lift_off && r.physics == "linear" {
                    cell.push_str(" !");
                }
                row.push(cell);
            }
            row
        })
        .collect();
    out.push_str(&table(&hdr, &rows));
    let lifted = |physics: bool| {
        c.runs
            .iter()
            .filter(|r| r.lift_off && (r.physics == "linear") == physics)
            .map(|r| r.label.as_str())
            .collect::<Vec<_>>()
    };
    let (linear, nonlinear) = (lifted(true), lifted(false));
    if !linear.is_empty() {
        let _ = writeln!(
            out,
            "! {}: a tyre's linear contact force goes below 0 (it would have to pull the road): the linear model is out of its validity and these numbers are not the car's; try --physics nonlinear",
            linear.join(", ")
        );
    }
    if !nonlinear.is_empty() {
        let _ = writeln!(
            out,
            "lift-off (a wheel left the road): {}",
            nonlinear.join(", ")
        );
    }
    for r in c.runs.iter().skip(1) {
        let _ = writeln!(
            out,
            "{}: {} (method {})",
            r.label,
            r.controller.as_deref().unwrap_or(""),
            r.method
        );
    }
    let _ = writeln!(
        out,
        "outputs: {}, {}, {}, {}; several corners: max over corners",
        c.outputs.body_accel,
        c.outputs.body,
        c.outputs.travel.join("/"),
        c.outputs.tire_deflection.join("/")
    );
    out
}
