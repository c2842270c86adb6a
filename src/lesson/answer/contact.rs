//! The answers about tyres leaving the road: `lift_off_time([TYRE])`, `airborne_time([TYRE])`
//! and `min_contact([TYRE])`, from a run's located events (`Series.nonlinear_events`) and its
//! contact outputs (`contact(TYRE)`, the total contact force N = F_static − force(TYRE), N).
//!
//! Without a tyre they answer for the worst one: the earliest lift-off, the longest total
//! time in the air, the lowest contact force. A tyre leaves the road only in nonlinear physics
//! (where N = max(0, k δ + c δ̇) and N = 0 while δ ≤ 0), so the first two are errors on a
//! linear run; `min_contact` reads either (the linear contact force may go negative: the
//! tyre would have to pull the wheel down).
//!
//! "Nothing lifts off": `lift_off_time` is an error naming the lowest contact force (there
//! is no time to give, and the instructor sees why in `check`); `airborne_time` is 0 s, so
//! that a design requirement `airborne_time() < 0.01 s` passes a design that keeps the wheel
//! on the road (a question whose answer is 0 under a relative tolerance is already a `check`
//! error).

use crate::experiment::{EventKind, NonlinearEvent, Physics, Series};

/// The intervals `(t_lift_off, t_touch_down)` in which `tyre` is off the road, in time order;
/// one still in the air at the end closes at `t_end`.
pub fn airborne(events: &[NonlinearEvent], tyre: &str, t_end: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut up: Option<f64> = None;
    for e in events.iter().filter(|e| e.element == tyre) {
        match e.kind {
            EventKind::LiftOff if up.is_none() => up = Some(e.t),
            EventKind::TouchDown => {
                if let Some(t0) = up.take() {
                    out.push((t0, e.t));
                }
            }
            _ => {}
        }
    }
    if let Some(t0) = up {
        out.push((t0, t_end.max(t0)));
    }
    out
}

/// A contact output of a run: the tyre it belongs to and the output's name.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactOutput {
    pub tyre: String,
    pub output: String,
}

/// The tyres to answer for: `which`, or every tyre of the model.
fn chosen<'a>(tyres: &'a [String], which: Option<&'a str>) -> Vec<&'a str> {
    match which {
        Some(t) => vec![t],
        None => tyres.iter().map(String::as_str).collect(),
    }
}

fn need_nonlinear(name: &str, s: &Series) -> Result<(), String> {
    if s.physics == Physics::Linear {
        return Err(format!(
            "{name}(): the run is linear, where a tyre never leaves the road (its contact force \
             goes negative instead: min_contact()); give the question physics = \"nonlinear\", \
             or write `with physics = nonlinear`"
        ));
    }
    Ok(())
}

/// `lift_off_time([TYRE])`: the first lift-off of the tyre, s (of any tyre: the earliest).
pub fn lift_off_time(
    s: &Series,
    tyres: &[String],
    which: Option<&str>,
    lowest: impl Fn() -> Option<(String, f64)>,
) -> Result<f64, String> {
    let name = "lift_off_time";
    need_nonlinear(name, s)?;
    let ids = chosen(tyres, which);
    let first = s
        .nonlinear_events
        .iter()
        .filter(|e| e.kind == EventKind::LiftOff && ids.contains(&e.element.as_str()))
        .map(|e| e.t)
        .fold(None::<f64>, |a, t| Some(a.map_or(t, |x| x.min(t))));
    first.ok_or_else(|| {
        let who = match which {
            Some(t) => format!("tyre '{t}' does not lift off"),
            None => "no tyre lifts off".to_string(),
        };
        let low = lowest().map_or(String::new(), |(t, n)| {
            format!(
                " (the lowest contact force is {} N, tyre '{t}')",
                crate::fmt_sig(n, 4)
            )
        });
        format!("{name}(): {who} in this run{low}")
    })
}

/// `airborne_time([TYRE])`: the total time the tyre is off the road, s (the longest of the
/// tyres); 0 when it never leaves it.
pub fn airborne_time(s: &Series, tyres: &[String], which: Option<&str>) -> Result<f64, String> {
    need_nonlinear("airborne_time", s)?;
    let t_end = s.t.last().copied().unwrap_or(0.0);
    Ok(chosen(tyres, which)
        .into_iter()
        .map(|t| {
            airborne(&s.nonlinear_events, t, t_end)
                .iter()
                .map(|(a, b)| b - a)
                .sum::<f64>()
        })
        .fold(0.0, f64::max))
}

/// `min_contact([TYRE])`: the lowest contact force over the run, N, and the tyre it is of
/// (of all tyres: the lowest); `None` when no contact output is of the tyres asked about.
pub fn min_contact(
    s: &Series,
    contacts: &[ContactOutput],
    which: Option<&str>,
) -> Option<(String, f64)> {
    contacts
        .iter()
        .filter(|c| which.is_none_or(|t| t == c.tyre))
        .filter_map(|c| {
            let y = s.output(&c.output)?;
            let m = y.iter().copied().fold(f64::INFINITY, f64::min);
            m.is_finite().then(|| (c.tyre.clone(), m))
        })
        .fold(None, |a: Option<(String, f64)>, (t, m)| match a {
            Some((_, x)) if x <= m => a,
            _ => Some((t, m)),
        })
}

/// "lift-off 0.512–0.561 s" for each airborne interval of every tyre (the tyre named when the
/// model has several), and "stop 'bump' 0.61–0.70 s" for each stop contact: what a chart shows
/// under a nonlinear run.
pub fn describe_events(events: &[NonlinearEvent], t_end: f64) -> Vec<String> {
    let mut elements: Vec<(&str, bool)> = Vec::new();
    for e in events {
        let tyre = matches!(e.kind, EventKind::LiftOff | EventKind::TouchDown);
        if !elements.iter().any(|(n, _)| *n == e.element) {
            elements.push((&e.element, tyre));
        }
    }
    let several_tyres = elements.iter().filter(|(_, t)| *t).count() > 1;
    let ms = |t: f64| crate::fmt_sig(t, 3);
    let mut out = Vec::new();
    for (el, tyre) in elements {
        if tyre {
            for (a, b) in airborne(events, el, t_end) {
                let who = if several_tyres {
                    format!(" {el}")
                } else {
                    String::new()
                };
                out.push(format!("lift-off{who} {}–{} s", ms(a), ms(b)));
            }
        } else {
            let mut on: Option<f64> = None;
            for e in events.iter().filter(|e| e.element == el) {
                match e.kind {
                    EventKind::StopContact if on.is_none() => on = Some(e.t),
                    EventKind::StopRelease => {
                        if let Some(a) = on.take() {
                            out.push(format!("stop {el} {}–{} s", ms(a), ms(e.t)));
                        }
                    }
                    _ => {}
                }
            }
            if let Some(a) = on {
                out.push(format!("stop {el} {}–{} s", ms(a), ms(t_end)));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::Warning;
    use crate::solve::Method;

    fn ev(t: f64, element: &str, kind: EventKind) -> NonlinearEvent {
        NonlinearEvent {
            t,
            element: element.into(),
            kind,
        }
    }

    /// A hand-made run: t = 0 .. 1 s in 0.25 s steps, a contact output per tyre.
    fn series(physics: Physics, events: Vec<NonlinearEvent>) -> Series {
        Series {
            model: "m".into(),
            method: Method::Rk45,
            method_used: Method::Rk45,
            t: vec![0.0, 0.25, 0.5, 0.75, 1.0],
            outputs: vec![
                (
                    "front_contact".into(),
                    "N".into(),
                    vec![3000.0, 500.0, 0.0, 0.0, 3100.0],
                ),
                (
                    "rear_contact".into(),
                    "N".into(),
                    vec![2000.0, 1200.0, 800.0, 1900.0, 2000.0],
                ),
            ],
            forces: Vec::new(),
            diverged_at: None,
            warnings: Vec::<Warning>::new(),
            stability_limit: None,
            final_values: vec![None, None],
            event: crate::analysis::InputEvent {
                t0: 0.0,
                kind: "bump".into(),
                settles: true,
            },
            physics,
            nonlinear_events: events,
            power: Vec::new(),
        }
    }

    fn tyres() -> Vec<String> {
        vec!["front".into(), "rear".into()]
    }

    fn contacts() -> Vec<ContactOutput> {
        ["front", "rear"]
            .iter()
            .map(|t| ContactOutput {
                tyre: t.to_string(),
                output: format!("{t}_contact"),
            })
            .collect()
    }

    /// Front off 0.30–0.42 s and again from 0.90 s to the end (1.0 s): total 0.12 + 0.10 =
    /// 0.22 s, first lift-off 0.30 s; rear off 0.5–0.55 s: 0.05 s. Worst: front.
    #[test]
    fn airborne_intervals_and_the_worst_tyre() {
        let events = vec![
            ev(0.30, "front", EventKind::LiftOff),
            ev(0.42, "front", EventKind::TouchDown),
            ev(0.5, "rear", EventKind::LiftOff),
            ev(0.55, "rear", EventKind::TouchDown),
            ev(0.6, "bump", EventKind::StopContact),
            ev(0.7, "bump", EventKind::StopRelease),
            ev(0.90, "front", EventKind::LiftOff),
        ];
        assert_eq!(
            airborne(&events, "front", 1.0),
            vec![(0.30, 0.42), (0.90, 1.0)]
        );
        let s = series(Physics::Nonlinear, events.clone());
        let none = || None;
        assert_eq!(lift_off_time(&s, &tyres(), None, none), Ok(0.30));
        assert_eq!(lift_off_time(&s, &tyres(), Some("rear"), none), Ok(0.5));
        let total = airborne_time(&s, &tyres(), None).expect("nonlinear");
        assert!((total - 0.22).abs() < 1e-15, "{total}");
        let rear = airborne_time(&s, &tyres(), Some("rear")).expect("nonlinear");
        assert!((rear - 0.05).abs() < 1e-15, "{rear}");
        assert_eq!(
            describe_events(&events, 1.0),
            [
                "lift-off front 0.3–0.42 s",
                "lift-off front 0.9–1 s",
                "lift-off rear 0.5–0.55 s",
                "stop bump 0.6–0.7 s"
            ]
        );
    }

    /// The lowest sample of each contact output: front 0 N, rear 800 N.
    #[test]
    fn min_contact_is_the_lowest_sample_of_the_worst_tyre() {
        let s = series(Physics::Linear, Vec::new());
        assert_eq!(
            min_contact(&s, &contacts(), None),
            Some(("front".into(), 0.0))
        );
        assert_eq!(
            min_contact(&s, &contacts(), Some("rear")),
            Some(("rear".into(), 800.0))
        );
        assert_eq!(min_contact(&s, &contacts(), Some("middle")), None);
    }

    /// A linear run has no lift-off to time; a nonlinear one without events has no lift-off
    /// time (an error naming the lowest contact force) and is 0 s in the air.
    #[test]
    fn linear_runs_and_runs_without_lift_off() {
        let lin = series(Physics::Linear, Vec::new());
        let e = lift_off_time(&lin, &tyres(), None, || None).expect_err("linear");
        assert!(e.contains("the run is linear"), "{e}");
        assert!(airborne_time(&lin, &tyres(), None).is_err());
        let nl = series(Physics::Nonlinear, Vec::new());
        let e = lift_off_time(&nl, &tyres(), None, || Some(("rear".into(), 812.5)))
            .expect_err("no lift-off");
        assert_eq!(
            e,
            "lift_off_time(): no tyre lifts off in this run (the lowest contact force is 812.5 N, tyre 'rear')"
        );
        assert_eq!(airborne_time(&nl, &tyres(), None), Ok(0.0));
        assert!(describe_events(&[], 1.0).is_empty());
    }
}
