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

/// One metric as text: (long form, short form, rank: the lower, the longer it stays when a
/// line is too long).
type Item = (String, String, u8);

/// The metrics of output `i` of a series, every number with its unit: the peak |y| and its
/// time, the final (static) value unless it is zero (every output after a bump), the
/// overshoot, the 2 % settling time and the RMS.
fn output_items(s: &Series, i: usize) -> Option<Vec<Item>> {
    let (_, unit, y) = s.outputs.get(i)?;
    let static_value = s.final_values.get(i).copied().flatten();
    let m = crate::analysis::metrics(&s.t, y, static_value, &s.event);
    let sc = scale(unit, m.peak);
    let t = |v: f64| crate::fmt_sig(v, 3);
    let u = |v: f64| format!("{}{}", show(v, &sc), sc.unit);
    let mut items: Vec<Item> = vec![
        (
            format!("pk|y| {} @{}s", u(m.peak), t(m.peak_time)),
            format!("pk {}", u(m.peak)),
            0,
        ),
        // the peak's time: in the long form it is part of the peak
        (String::new(), format!("@{}s", t(m.peak_time)), 5),
    ];
    if let Some(f) = m.static_value.filter(|f| f.abs() > 1e-9 * m.peak) {
        items.push((format!("final {}", u(f)), format!("fin {}", u(f)), 4));
    }
    if let Some(os) = m.overshoot_pct {
        let o = format!("OS {}%", crate::fmt_sig(os, 2));
        items.push((o.clone(), o, 2));
    }
    match m.settling {
        Settling::Settled(v) => {
            items.push((format!("settle {}s", t(v)), format!("ts {}s", t(v)), 3));
        }
        Settling::NotSettled => items.push(("not settled".into(), "unsettled".into(), 3)),
        Settling::NotApplicable => {}
    }
    items.push((format!("RMS {}", u(m.rms)), format!("rms {}", u(m.rms)), 1));
    Some(items)
}

/// The items of a line in the long form (`rank` None) or in the short form keeping the
/// items of rank up to `rank`.
fn join_items(name: &str, items: &[Item], rank: Option<u8>) -> String {
    let parts: Vec<&str> = match rank {
        None => items
            .iter()
            .map(|x| x.0.as_str())
            .filter(|x| !x.is_empty())
            .collect(),
        Some(r) => items
            .iter()
            .filter(|x| x.2 <= r)
            .map(|x| x.1.as_str())
            .collect(),
    };
    format!(
        "{name} {}",
        parts.join(if rank.is_none() { "  " } else { " " })
    )
}

/// One line of metrics per drawn output (`outputs` indexes the series), at most `width`
/// columns each, every number with its unit (`pk|y| 50.1mm @0.81s  final 50mm  OS 12%
/// settle 1.2s  RMS 20.1mm`). Every line takes the same form, so that they read as a table:
/// long labels when every line fits, else short ones (`pk`, `fin`, `ts`, `rms`), and then
/// the least telling items left out of every line, in turn: the peak's time, the final
/// value, the settling time, the overshoot (the peak and the RMS stay).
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
    // (legend index, tag, name, items)
    let rows: Vec<(usize, String, String, Vec<Item>)> = outputs
        .iter()
        .enumerate()
        .filter_map(|(k, &i)| {
            let name: String = s.outputs.get(i)?.0.chars().take(name_width).collect();
            Some((
                k,
                theme.legend_tag(k).to_string(),
                format!("{name:<name_width$}"),
                output_items(s, i)?,
            ))
        })
        .collect();
    let room = |tag: &str| (width as usize).saturating_sub(tag.chars().count() + 1);
    let fits = |rank: Option<u8>| {
        rows.iter()
            .all(|(_, tag, name, items)| join_items(name, items, rank).chars().count() <= room(tag))
    };
    let rank = [None, Some(5), Some(4), Some(3), Some(2), Some(1)]
        .into_iter()
        .find(|r| fits(*r))
        .unwrap_or(Some(1));
    rows.into_iter()
        .map(|(k, tag, name, items)| {
            let text: String = join_items(&name, &items, rank)
                .chars()
                .take(room(&tag))
                .collect();
            Line::from(vec![
                Span::styled(format!("{tag}━"), theme.series(k)),
                Span::styled(text, theme.dim()),
            ])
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
