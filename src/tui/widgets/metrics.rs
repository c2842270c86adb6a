//! The numbers under a chart: the response metrics of every drawn output (peak |y|, t_peak,
//! static value, overshoot, 2 % settling time, RMS), the peaks of a Bode plot, and the
//! engineering units (mm, µm) that the chart's axis and these numbers share.
//!
//! Metrics are [`crate::analysis::metrics`] over the whole run (t_peak and settling from the
//! first input event), as `simulate` and the answers compute them.

use ratatui::text::{Line, Span};

use crate::analysis::{FrequencyResponse, Settling};
use crate::experiment::Series;
use crate::tui::theme::Theme;

/// A unit scaled for reading: values are multiplied by `factor` and shown in `unit`.
#[derive(Debug, Clone, PartialEq)]
pub struct Scale {
    pub factor: f64,
    pub unit: String,
}

/// The engineering unit for values up to `max_abs` in `unit`: a length (m, m/s, m/s², rad)
/// below 1 is shown in milli-units, below 1e-3 in micro-units, so that a ±58 mm axis reads
/// "58" in mm and not "0.058" or "5.8e-2". Other units are kept.
pub fn scale(unit: &str, max_abs: f64) -> Scale {
    let scalable = matches!(unit, "m" | "m/s" | "rad" | "rad/s" | "m/s²" | "m/s^2");
    let keep = Scale {
        factor: 1.0,
        unit: unit.to_string(),
    };
    // accelerations stay in m/s² (the unit comfort limits are given in)
    if !scalable || unit.starts_with("m/s²") || unit == "m/s^2" || !max_abs.is_finite() {
        return keep;
    }
    if max_abs >= 1.0 || max_abs == 0.0 {
        keep
    } else if max_abs >= 1e-3 {
        Scale {
            factor: 1e3,
            unit: format!("m{unit}"),
        }
    } else {
        Scale {
            factor: 1e6,
            unit: format!("µ{unit}"),
        }
    }
}

/// `v` in the scale, 3 significant digits.
pub fn show(v: f64, s: &Scale) -> String {
    let x = v * s.factor;
    if x.abs() < 1e-12 {
        "0".into()
    } else {
        crate::fmt_sig(x, 3)
    }
}

/// The metrics of output `i` of a series as one line of text (no styling) of at most
/// `width` characters: long labels when they fit, short ones (pk, fin, ts) when not, and the
/// last items left out when even those do not fit.
pub fn output_text(s: &Series, i: usize, name_width: usize, width: usize) -> Option<String> {
    let (name, unit, y) = s.outputs.get(i)?;
    let static_value = s.final_values.get(i).copied().flatten();
    let m = crate::analysis::metrics(&s.t, y, static_value, &s.event);
    let sc = scale(unit, m.peak);
    let name: String = name.chars().take(name_width).collect();
    let t = |v: f64| crate::fmt_sig(v, 3);
    // (long, short) forms of each item
    let mut items: Vec<(String, String)> = vec![(
        format!(
            "pk|y| {}{} @{}s",
            show(m.peak, &sc),
            sc.unit,
            t(m.peak_time)
        ),
        format!("pk {}{} @{}s", show(m.peak, &sc), sc.unit, t(m.peak_time)),
    )];
    if let Some(f) = m.static_value {
        items.push((
            format!("final {}", show(f, &sc)),
            format!("fin {}", show(f, &sc)),
        ));
    }
    if let Some(os) = m.overshoot_pct {
        let o = format!("OS {}%", crate::fmt_sig(os, 2));
        items.push((o.clone(), o));
    }
    match m.settling {
        Settling::Settled(v) => {
            items.push((format!("settle {}s", t(v)), format!("ts {}s", t(v))));
        }
        Settling::NotSettled => items.push(("not settled".into(), "unsettled".into())),
        Settling::NotApplicable => {}
    }
    items.push((
        format!("RMS {}", show(m.rms, &sc)),
        format!("rms {}", show(m.rms, &sc)),
    ));
    let join = |long: bool| -> String {
        let parts: Vec<&str> = items
            .iter()
            .map(|(l, s)| if long { l.as_str() } else { s.as_str() })
            .collect();
        format!("{name:<name_width$} {}", parts.join(" "))
    };
    let long = join(true);
    if long.chars().count() <= width {
        return Some(long);
    }
    let mut text = format!("{name:<name_width$}");
    for (_, short) in &items {
        if text.chars().count() + 1 + short.chars().count() > width {
            break;
        }
        text.push(' ');
        text.push_str(short);
    }
    Some(text)
}

/// One line of metrics per drawn output (`outputs` indexes the series), at most `width`
/// columns each.
pub fn series_lines(
    s: &Series,
    outputs: &[usize],
    theme: &Theme,
    width: u16,
) -> Vec<Line<'static>> {
    let name_width = outputs
        .iter()
        .filter_map(|&i| s.outputs.get(i))
        .map(|o| o.0.chars().count())
        .max()
        .unwrap_or(0)
        .min(22);
    outputs
        .iter()
        .enumerate()
        .filter_map(|(k, &i)| {
            let tag = theme.legend_tag(k);
            let room = (width as usize).saturating_sub(tag.chars().count() + 1);
            let text = output_text(s, i, name_width, room)?;
            Some(Line::from(vec![
                Span::styled(format!("{tag}━"), theme.series(k)),
                Span::styled(text, theme.dim()),
            ]))
        })
        .collect()
}

/// The resonance peaks of a Bode plot, as one line.
pub fn bode_text(fr: &FrequencyResponse) -> String {
    let peaks: Vec<String> = fr
        .peaks
        .iter()
        .take(3)
        .map(|p| {
            if p.unbounded {
                // an undamped mode: |G| is infinite there, no dB value to show
                format!("{} Hz unbounded", crate::fmt_sig(p.f_hz, 3))
            } else {
                format!(
                    "{} Hz {} dB",
                    crate::fmt_sig(p.f_hz, 3),
                    crate::fmt_sig(p.magnitude_db, 3)
                )
            }
        })
        .collect();
    if peaks.is_empty() {
        "no resonance peak".to_string()
    } else {
        format!("peaks: {}", peaks.join(", "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lengths_read_in_millimetres_and_micrometres() {
        assert_eq!(scale("m", 0.058).unit, "mm");
        assert_eq!(show(0.058, &scale("m", 0.058)), "58");
        assert_eq!(scale("m", 6.3e-6).unit, "µm");
        assert_eq!(show(6.3e-6, &scale("m", 6.3e-6)), "6.3");
        assert_eq!(scale("m", 2.0).unit, "m");
        assert_eq!(scale("m/s²", 0.01).unit, "m/s²");
        assert_eq!(scale("N", 0.01).unit, "N");
    }
}
