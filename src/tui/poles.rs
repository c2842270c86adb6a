//! The poles of a live experiment with controllers (data, drawn by
//! [`crate::tui::widgets::poles`]): the passive car's (eigenvalues of A) and each controlled
//! run's (eigenvalues of the closed-loop matrix of [`crate::control::closed_loop`]), and a root
//! locus: the closed-loop poles as the focused gain slider sweeps its range.

use nalgebra::{Complex, DVector};

use super::sliders::Target as SliderTarget;
use crate::experiment::{Experiment, Kind};

use super::live::Live;

/// How many gain values the root locus takes over the slider's range.
pub const LOCUS_STEPS: usize = 48;

/// The poles of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct PoleSet {
    /// "passive", "pid", "lqr".
    pub label: String,
    /// Whether a controller closes the loop.
    pub controlled: bool,
    pub poles: Vec<Complex<f64>>,
    /// Why there are none (e.g. an unstable loop).
    pub error: Option<String>,
}

/// Everything the pole plane shows.
#[derive(Debug, Clone, PartialEq)]
pub struct Poles {
    pub sets: Vec<PoleSet>,
    /// The root locus of the focused gain: its name, range, and the poles at each stable value
    /// (unstable gains are left out: the closed loop refuses them).
    pub locus: Option<(String, [f64; 2], Vec<Complex<f64>>)>,
}

fn no_road(_: f64, w: &mut DVector<f64>) {
    w.fill(0.0);
}

/// The poles of one experiment: closed loop when it has a controller.
fn poles_of(e: &Experiment) -> Result<Vec<Complex<f64>>, String> {
    let (mech, ss) = e.system().map_err(|err| err.to_string())?;
    match &e.kind {
        Kind::Simulate(sim) => match &sim.controller {
            Some(spec) => {
                let road: &dyn Fn(f64, &mut DVector<f64>) = &no_road;
                let cl = crate::control::closed_loop(&mech, &ss, spec, road)
                    .map_err(|err| err.to_string())?;
                crate::lti::eigenvalues(&cl.a_closed).map_err(|err| err.to_string())
            }
            None => ss.eigenvalues().map_err(|err| err.to_string()),
        },
        _ => ss.eigenvalues().map_err(|err| err.to_string()),
    }
}

fn has_controller(e: &Experiment) -> bool {
    matches!(&e.kind, Kind::Simulate(s) if s.controller.is_some())
}

/// The poles of a live experiment's runs, or None when no run has a controller.
pub fn of(live: &Live) -> Option<Poles> {
    let mut runs: Vec<(&str, &Experiment)> = vec![(live.label.as_str(), &live.experiment)];
    runs.extend(live.overlays.iter().map(|(l, e)| (l.as_str(), e)));
    if !runs.iter().any(|(_, e)| has_controller(e)) {
        return None;
    }
    let sets = runs
        .iter()
        .map(|(label, e)| {
            let (poles, error) = match poles_of(e) {
                Ok(p) => (p, None),
                Err(err) => (Vec::new(), Some(err)),
            };
            PoleSet {
                label: if label.is_empty() {
                    "passive".into()
                } else {
                    label.to_string()
                },
                controlled: has_controller(e),
                poles,
                error,
            }
        })
        .collect();
    Some(Poles {
        sets,
        locus: locus(live, &runs),
    })
}

/// The root locus of the focused slider when it is a controller gain.
fn locus(
    live: &Live,
    runs: &[(&str, &Experiment)],
) -> Option<(String, [f64; 2], Vec<Complex<f64>>)> {
    let s = live.focused()?;
    let SliderTarget::Gain(g) = &s.target else {
        return None;
    };
    let (_, e) = runs.iter().find(|(_, e)| {
        matches!(&e.kind, Kind::Simulate(sim)
            if sim.controller.as_ref().is_some_and(|c| c.gain_keys().contains(&g.as_str())))
    })?;
    let mut all = Vec::new();
    for k in 0..=LOCUS_STEPS {
        let v = s.min + (s.max - s.min) * k as f64 / LOCUS_STEPS as f64;
        let mut e = (*e).clone();
        if let Kind::Simulate(sim) = &mut e.kind {
            if let Some(c) = &mut sim.controller {
                if c.set_gain(g, v).is_err() {
                    continue;
                }
            }
        }
        if let Ok(p) = poles_of(&e) {
            all.extend(p);
        }
    }
    Some((g.clone(), [s.min, s.max], all))
}
