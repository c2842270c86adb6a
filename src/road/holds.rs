//! Where a road holds its value: the stretches the modal exact solver advances without
//! reading the road (see `solve::Dynamics::inputs_constant_until`).

use super::{Profile, RoadSet};

impl Profile {
    /// A time `t_c ≥ t` such that the profile stays at its value at `t` over `[t, t_c)`: before
    /// a step, a bump, a sine or a chirp starts (`at`), and after a step or a bump for ever;
    /// `t` itself where the profile moves (and for a random road).
    pub fn constant_until(&self, t: f64) -> f64 {
        match self {
            Profile::Step { at, .. } => {
                if t < *at {
                    *at
                } else {
                    f64::INFINITY
                }
            }
            Profile::Bump {
                length, speed, at, ..
            } => {
                if *speed <= 0.0 || t >= at + length / speed {
                    f64::INFINITY
                } else if t < *at {
                    *at
                } else {
                    t
                }
            }
            Profile::Sine { at, .. } | Profile::Chirp { at, .. } if t < *at => *at,
            _ => t,
        }
    }
}

impl RoadSet {
    /// [`Profile::constant_until`] of every input: the earliest time after `t` at which any
    /// input may change (each input reads its profiles delayed by its own delay).
    pub fn constant_until(&self, t: f64) -> f64 {
        let mut until = f64::INFINITY;
        for (i, r) in self.routes.iter().enumerate() {
            for &(p, d) in r {
                let prof = self.track_profiles[p][i]
                    .as_ref()
                    .unwrap_or(&self.profiles[p]);
                let u = prof.constant_until(t - d);
                until = until.min(if u > t - d { u + d } else { t });
            }
        }
        until
    }
}
