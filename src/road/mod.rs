//! Road inputs as functions of time, and their command-line syntax
//! `[INPUT=]KIND:key=value,...`.
//!
//! Profiles given with a `speed` (bump, random) are driven over: an input at longitudinal
//! position `x` sees the profile delayed by `(x_max − x)/speed`, so the rear wheels follow the
//! front ones by wheelbase/speed. A profile with a named INPUT reaches only that input, with no
//! delay.

use nalgebra::Complex;
use std::f64::consts::TAU;
use std::fmt;

mod holds;
mod plan;
mod sampled;
mod table;
pub use sampled::{RoadReader, SampledRoad};
pub use table::{RoadTable, MAX_NODES, NODES_PER_WAVELENGTH};

/// ISO 8608 classes A–H: geometric-mean displacement PSD at n0 = 0.1 cycle/m, in m³.
pub const ISO8608_GD0: [f64; 8] = [
    16e-6, 64e-6, 256e-6, 1024e-6, 4096e-6, 16384e-6, 65536e-6, 262144e-6,
];

/// One road profile, displacement in m as a function of time in s.
#[derive(Debug, Clone, PartialEq)]
pub enum Profile {
    /// `height` for t ≥ `at`.
    Step { height: f64, at: f64 },
    /// A cosine bump `h·(1 − cos(2π s/L))/2` for distance `s = speed·(t − at)` in [0, L].
    Bump {
        height: f64,
        length: f64,
        speed: f64,
        at: f64,
    },
    /// `amplitude·sin(2π f (t − at))` for t ≥ `at`.
    Sine { amplitude: f64, freq: f64, at: f64 },
    /// Linear chirp from `f0` to `f1` Hz over `duration` s, starting at `at`.
    Chirp {
        amplitude: f64,
        f0: f64,
        f1: f64,
        duration: f64,
        at: f64,
    },
    /// ISO 8608 random profile (class index 0 = A), driven at `speed` m/s.
    Random(RandomRoad),
}

/// A seeded ISO 8608 profile: `z(s) = Σ A_i cos(2π n_i s + φ_i)` with `A_i = √(2 Gd(n_i) Δn_i)`,
/// `Gd(n) = Gd(n0)·(n/n0)^−2`, n0 = 0.1 cycle/m, over log-spaced bands of 0.011–2.83 cycle/m.
#[derive(Debug, Clone, PartialEq)]
pub struct RandomRoad {
    pub class: usize,
    pub speed: f64,
    pub seed: u64,
    bands: Vec<(f64, f64, f64)>, // (n_i cycle/m, A_i m, φ_i rad)
}

impl RandomRoad {
    /// Builds the bands for a class (0 = A … 7 = H), speed and seed.
    pub fn new(class: usize, speed: f64, seed: u64) -> RandomRoad {
        const N: usize = 200;
        let (n_lo, n_hi, n0) = (0.011f64, 2.83f64, 0.1);
        let gd0 = ISO8608_GD0[class.min(7)];
        let mut rng = SplitMix64(seed ^ 0x9E37_79B9_7F4A_7C15);
        let ratio = (n_hi / n_lo).ln() / N as f64;
        let bands = (0..N)
            .map(|i| {
                let lo = n_lo * (ratio * i as f64).exp();
                let hi = n_lo * (ratio * (i + 1) as f64).exp();
                let n = (lo * hi).sqrt();
                let gd = gd0 * (n / n0).powi(-2);
                let amp = (2.0 * gd * (hi - lo)).sqrt();
                (n, amp, rng.next_f64() * TAU)
            })
            .collect();
        RandomRoad {
            class,
            speed,
            seed,
            bands,
        }
    }

    /// The bands as sinusoids in time: `z(t) = Σ Re[â_i e^{jω_i t}]` with `ω_i = 2π n_i·speed`
    /// rad/s and `â_i = A_i e^{jφ_i}` m.
    pub fn sinusoids(&self) -> impl Iterator<Item = (f64, Complex<f64>)> + '_ {
        self.bands
            .iter()
            .map(|(n, a, ph)| (TAU * n * self.speed, Complex::from_polar(*a, *ph)))
    }

    /// Profile height at distance `s` m.
    pub fn at_distance(&self, s: f64) -> f64 {
        self.bands
            .iter()
            .map(|(n, a, ph)| a * (TAU * n * s + ph).cos())
            .sum()
    }

    /// The variance the bands carry, m²: `Σ A_i²/2` (equals ∫ Gd(n) dn over the band).
    pub fn variance(&self) -> f64 {
        self.bands.iter().map(|(_, a, _)| a * a / 2.0).sum()
    }
}

/// A small seeded generator (SplitMix64), so profiles are reproducible everywhere.
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

impl Profile {
    /// Displacement at time `t`, m.
    pub fn value(&self, t: f64) -> f64 {
        match self {
            Profile::Step { height, at } => {
                if t >= *at {
                    *height
                } else {
                    0.0
                }
            }
            Profile::Bump {
                height,
                length,
                speed,
                at,
            } => {
                let s = speed * (t - at);
                if s <= 0.0 || s >= *length {
                    0.0
                } else {
                    height * 0.5 * (1.0 - (TAU * s / length).cos())
                }
            }
            Profile::Sine {
                amplitude,
                freq,
                at,
            } => {
                if t < *at {
                    0.0
                } else {
                    amplitude * (TAU * freq * (t - at)).sin()
                }
            }
            Profile::Chirp {
                amplitude,
                f0,
                f1,
                duration,
                at,
            } => {
                let tau = t - at;
                if tau < 0.0 || tau > *duration {
                    0.0
                } else {
                    let k = (f1 - f0) / duration;
                    amplitude * (TAU * (f0 * tau + 0.5 * k * tau * tau)).sin()
                }
            }
            // the car has been driving on the road forever (it starts stationary, see
            // `RoadSet::sinusoids`): no start at t = 0, and the rear wheels see the road the
            // front ones saw wheelbase/speed earlier
            Profile::Random(r) => r.at_distance(r.speed * t),
        }
    }

    /// Times at which the profile jumps (is discontinuous), s: a step at `at`, the end of a
    /// chirp. Bumps, sines and random roads are continuous.
    pub fn jumps(&self) -> Vec<f64> {
        match self {
            Profile::Step { height, at } if *height != 0.0 => vec![*at],
            Profile::Chirp { at, duration, .. } => vec![at + duration],
            _ => Vec::new(),
        }
    }

    /// Times at which the profile starts, ends or jumps, s: [`Profile::jumps`] and the edges of
    /// a bump (`at`, `at + L/speed`), the start of a sine or chirp. The adaptive solver ends a
    /// step at each, so that it cannot step over a short input: from rest before a bump the
    /// right-hand side is zero, the error estimate is zero and the step grows fivefold a step,
    /// past a 50 ms bump whose stages it never samples.
    pub fn breakpoints(&self) -> Vec<f64> {
        let mut out = self.jumps();
        match self {
            Profile::Bump {
                length, speed, at, ..
            } if *speed > 0.0 => out.extend([*at, at + length / speed]),
            Profile::Sine { at, .. } | Profile::Chirp { at, .. } => out.push(*at),
            _ => {}
        }
        out
    }

    /// The driving speed of a profile that is driven over, m/s.
    pub fn speed(&self) -> Option<f64> {
        match self {
            Profile::Bump { speed, .. } => Some(*speed),
            Profile::Random(r) => Some(r.speed),
            _ => None,
        }
    }

    /// The largest displacement the profile reaches (for plots and checks), m.
    pub fn scale(&self) -> f64 {
        match self {
            Profile::Step { height, .. } => height.abs(),
            Profile::Bump { height, .. } => height.abs(),
            Profile::Sine { amplitude, .. } | Profile::Chirp { amplitude, .. } => amplitude.abs(),
            Profile::Random(r) => 3.0 * r.variance().sqrt(),
        }
    }
}

/// A road input as given on the command line: a profile and, optionally, the input it drives.
#[derive(Debug, Clone, PartialEq)]
pub struct RoadSpec {
    pub target: Option<String>,
    pub profile: Profile,
    /// The text it was parsed from.
    pub text: String,
}

/// A bad road specification.
#[derive(Debug, Clone, PartialEq)]
pub struct RoadError(pub String);

impl fmt::Display for RoadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for RoadError {}

/// The keys each kind takes (required first), for messages and `--help`.
pub const KINDS: &[(&str, &[&str], &str)] = &[
    ("step", &["height", "at"], "step:height=0.05,at=0.5"),
    (
        "bump",
        &["height", "length", "speed", "at"],
        "bump:height=0.05,length=0.5,speed=10,at=0.2",
    ),
    (
        "sine",
        &["amplitude", "freq", "at"],
        "sine:amplitude=0.02,freq=1.5",
    ),
    (
        "chirp",
        &["amplitude", "f0", "f1", "duration", "at"],
        "chirp:amplitude=0.01,f0=0.5,f1=20,duration=10",
    ),
    (
        "random",
        &["class", "speed", "seed"],
        "random:class=C,speed=20,seed=1",
    ),
];

impl RoadSpec {
    /// Parses `[INPUT=]KIND:key=value,...`, e.g. `front=step:height=1,at=0`.
    pub fn parse(text: &str) -> Result<RoadSpec, RoadError> {
        let t = text.trim();
        let (target, rest) = match (t.find('='), t.find(':')) {
            (Some(e), Some(c)) if e < c => (Some(t[..e].trim().to_string()), &t[e + 1..]),
            (Some(e), None) => (Some(t[..e].trim().to_string()), &t[e + 1..]),
            _ => (None, t),
        };
        let (kind, args) = rest.split_once(':').unwrap_or((rest, ""));
        let kind = kind.trim();
        let Some((_, keys, example)) = KINDS.iter().find(|(k, ..)| *k == kind) else {
            let names: Vec<&str> = KINDS.iter().map(|k| k.0).collect();
            return Err(RoadError(format!(
                "unknown road kind '{kind}' in '{text}'; kinds: {}",
                names.join(", ")
            )));
        };
        let mut vals: Vec<(String, String)> = Vec::new();
        for kv in args.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let Some((k, v)) = kv.split_once('=') else {
                return Err(RoadError(format!(
                    "'{kv}' in '{text}' should be key=value, e.g. {example}"
                )));
            };
            let k = k.trim();
            if !keys.contains(&k) {
                let hint = crate::diag::did_you_mean(k, keys)
                    .map_or(String::new(), |b| format!(" (did you mean '{b}'?)"));
                return Err(RoadError(format!(
                    "'{kind}' has no key '{k}'{hint}; keys: {}; e.g. {example}",
                    keys.join(", ")
                )));
            }
            if vals.iter().any(|(kk, _)| kk == k) {
                return Err(RoadError(format!(
                    "'{k}' is given twice in '{text}'; give it once"
                )));
            }
            vals.push((k.to_string(), v.trim().to_string()));
        }
        let get = |k: &str, default: Option<f64>| -> Result<f64, RoadError> {
            match vals.iter().find(|(kk, _)| kk == k) {
                Some((_, v)) => match v.parse::<f64>() {
                    Ok(x) if x.is_finite() => Ok(x),
                    _ => Err(RoadError(format!(
                        "{kind}: {k} = '{v}' is not a finite number"
                    ))),
                },
                None => default
                    .ok_or_else(|| RoadError(format!("{kind}: missing {k}=...; e.g. {example}"))),
            }
        };
        let positive = |k: &str, v: f64| {
            if v > 0.0 {
                Ok(v)
            } else {
                Err(RoadError(format!("{kind}: {k} must be > 0, got {v}")))
            }
        };
        let profile = match kind {
            "step" => Profile::Step {
                height: get("height", None)?,
                at: get("at", Some(0.0))?,
            },
            "bump" => Profile::Bump {
                height: get("height", None)?,
                length: positive("length", get("length", Some(0.5))?)?,
                speed: positive("speed", get("speed", Some(10.0))?)?,
                at: get("at", Some(0.0))?,
            },
            "sine" => Profile::Sine {
                amplitude: get("amplitude", None)?,
                freq: positive("freq", get("freq", None)?)?,
                at: get("at", Some(0.0))?,
            },
            "chirp" => Profile::Chirp {
                amplitude: get("amplitude", None)?,
                f0: positive("f0", get("f0", Some(0.5))?)?,
                f1: positive("f1", get("f1", Some(20.0))?)?,
                duration: positive("duration", get("duration", Some(10.0))?)?,
                at: get("at", Some(0.0))?,
            },
            _ => {
                let class = match vals.iter().find(|(k, _)| k == "class") {
                    Some((_, v)) => {
                        let c = v.to_ascii_uppercase();
                        match c.as_bytes() {
                            [b @ b'A'..=b'H'] => (b - b'A') as usize,
                            _ => {
                                return Err(RoadError(format!(
                                    "random: class must be A..H (ISO 8608), got '{v}'"
                                )))
                            }
                        }
                    }
                    None => 2,
                };
                let speed = positive("speed", get("speed", Some(20.0))?)?;
                let seed = get("seed", Some(1.0))?;
                if seed < 0.0 || seed.fract() != 0.0 {
                    return Err(RoadError(format!(
                        "random: seed must be a whole number >= 0, got {seed}"
                    )));
                }
                Profile::Random(RandomRoad::new(class, speed, seed as u64))
            }
        };
        Ok(RoadSpec {
            target,
            profile,
            text: t.to_string(),
        })
    }
}

/// The road inputs of one model: which profile reaches which input, with which delay.
#[derive(Debug, Clone)]
pub struct RoadSet {
    /// For each model road input: (profile index, delay s) pairs.
    routes: Vec<Vec<(usize, f64)>>,
    profiles: Vec<Profile>,
    /// Independent random profiles for each lateral track (left/right wheels).
    track_profiles: Vec<Vec<Option<Profile>>>,
    /// The random roads tabulated by [`RoadSet::tabulate`], and for each (profile, input) the
    /// table it reads (the rear wheels read their track's table shifted by their delay).
    tables: Vec<(RandomRoad, std::sync::Arc<RoadTable>)>,
    table_of: Vec<Vec<Option<usize>>>,
    /// The routes, profiles and tables resolved for [`RoadSet::eval`].
    plan: plan::Plan,
}

impl RoadSet {
    /// Routes `specs` to the inputs named `inputs` at positions `x`, `y` (m).
    pub fn new(
        specs: &[RoadSpec],
        inputs: &[String],
        x: &[f64],
        y: &[f64],
    ) -> Result<RoadSet, RoadError> {
        let mut routes = vec![Vec::new(); inputs.len()];
        let mut track_profiles = vec![vec![None; inputs.len()]; specs.len()];
        let x_max = x.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        // distinct lateral tracks, in order of first appearance
        let mut tracks: Vec<f64> = Vec::new();
        for yi in y {
            if !tracks.iter().any(|t| (t - yi).abs() < 1e-9) {
                tracks.push(*yi);
            }
        }
        for (pi, s) in specs.iter().enumerate() {
            match &s.target {
                Some(name) => {
                    let i = inputs.iter().position(|n| n == name).ok_or_else(|| {
                        let refs: Vec<&str> = inputs.iter().map(|s| s.as_str()).collect();
                        let hint = crate::diag::did_you_mean(name, &refs)
                            .map_or(String::new(), |b| format!(", did you mean '{b}'?"));
                        RoadError(format!(
                            "unknown road input '{name}'{hint} (inputs: {})",
                            inputs.join(", ")
                        ))
                    })?;
                    routes[i].push((pi, 0.0));
                }
                None => {
                    for i in 0..inputs.len() {
                        let delay = s.profile.speed().map_or(0.0, |v| (x_max - x[i]) / v);
                        routes[i].push((pi, delay));
                        if let Profile::Random(r) = &s.profile {
                            let track = tracks
                                .iter()
                                .position(|t| (t - y[i]).abs() < 1e-9)
                                .unwrap_or(0);
                            if track > 0 {
                                track_profiles[pi][i] = Some(Profile::Random(RandomRoad::new(
                                    r.class,
                                    r.speed,
                                    r.seed.wrapping_add(track as u64 * 1_000_003),
                                )));
                            }
                        }
                    }
                }
            }
        }
        let mut set = RoadSet {
            routes,
            profiles: specs.iter().map(|s| s.profile.clone()).collect(),
            table_of: vec![vec![None; inputs.len()]; specs.len()],
            track_profiles,
            tables: Vec::new(),
            plan: plan::Plan::default(),
        };
        set.plan = plan::Plan::of(&set);
        Ok(set)
    }

    /// Tabulates every random road once as height against distance ([`RoadTable`]) over the
    /// distances the inputs reach for `t ∈ [t_min, t_max]` (each input at `speed·(t − delay)`):
    /// one table per track, which the rear wheels read shifted. [`RoadSet::eval`] then reads
    /// the tables (within [`RoadTable::error_bound`] of the cosine sums) and falls back to the
    /// sums outside them. A table of `previous` for the same road (class, speed, seed) that
    /// covers the distances is shared instead of rebuilt; new tables reach 2 m further back and
    /// 0.5 m further on, so that a change of wheelbase or axle position keeps them. A road
    /// whose distances need more than [`MAX_NODES`] nodes gets no table (its inputs read the
    /// sums), so the memory does not grow with speed × t_end.
    pub fn tabulate(&mut self, t_min: f64, t_max: f64, previous: Option<&RoadSet>) {
        let mut roads: Vec<(RandomRoad, f64, f64)> = Vec::new();
        for (i, routes) in self.routes.iter().enumerate() {
            for &(pi, d) in routes {
                let prof = self.track_profiles[pi][i]
                    .as_ref()
                    .unwrap_or(&self.profiles[pi]);
                let Profile::Random(r) = prof else { continue };
                let (lo, hi) = (r.speed * (t_min - d), r.speed * (t_max - d));
                let (lo, hi) = (lo.min(hi), lo.max(hi));
                let slot = match roads.iter().position(|(q, _, _)| q == r) {
                    Some(k) => {
                        roads[k].1 = roads[k].1.min(lo);
                        roads[k].2 = roads[k].2.max(hi);
                        k
                    }
                    None => {
                        roads.push((r.clone(), lo, hi));
                        roads.len() - 1
                    }
                };
                self.table_of[pi][i] = Some(slot);
            }
        }
        // a road whose run needs more than `table::MAX_NODES` nodes (a speed of 1e5 m/s) is not
        // tabulated: its inputs read the cosine sum (issue 20, item 13)
        let mut kept_slot: Vec<Option<usize>> = Vec::with_capacity(roads.len());
        let mut kept = 0;
        for (r, lo, hi) in &roads {
            let fits = RoadTable::fits(r, lo - 2.0, hi + 0.5);
            kept_slot.push(fits.then_some(kept));
            kept += usize::from(fits);
        }
        roads.retain(|(r, lo, hi)| RoadTable::fits(r, lo - 2.0, hi + 0.5));
        for slot in self.table_of.iter_mut().flatten() {
            *slot = slot.and_then(|k| kept_slot.get(k).copied().flatten());
        }
        let old: &[(RandomRoad, std::sync::Arc<RoadTable>)] =
            previous.map_or(&[], |p| p.tables.as_slice());
        self.tables = roads
            .into_iter()
            .map(|(r, lo, hi)| {
                let kept = old
                    .iter()
                    .find(|(q, tb)| *q == r && tb.covers(lo, hi))
                    .map(|(_, tb)| tb.clone());
                let table = kept
                    .unwrap_or_else(|| std::sync::Arc::new(RoadTable::new(&r, lo - 2.0, hi + 0.5)));
                (r, table)
            })
            .collect();
        self.plan = plan::Plan::of(self);
    }

    /// Writes the road displacements at time `t` into `out` (one per input): the sum of the
    /// profiles routed to each, at its delay, a tabulated random road from its track's table
    /// (the profile itself outside the table). A profile that reaches several inputs with the
    /// same delay and track (a sine or a step on every wheel) is evaluated once.
    pub fn eval(&self, t: f64, out: &mut [f64]) {
        self.plan.eval(&self.tables, t, out)
    }

    /// The table that profile `p` reads at input `i`, if tabulated.
    fn table_of(&self, p: usize, i: usize) -> Option<usize> {
        *self.table_of.get(p)?.get(i)?
    }

    /// The largest displacement any profile reaches, m.
    pub fn scale(&self) -> f64 {
        self.profiles.iter().map(Profile::scale).fold(0.0, f64::max)
    }

    /// The times at which some input jumps (road steps, chirp ends, with their delays), s.
    pub fn jumps(&self) -> Vec<f64> {
        self.times(Profile::jumps)
    }

    /// [`Profile::breakpoints`] of every input, with their delays, s: where the adaptive
    /// solver ends a step.
    pub fn breakpoints(&self) -> Vec<f64> {
        self.times(Profile::breakpoints)
    }

    fn times(&self, of: fn(&Profile) -> Vec<f64>) -> Vec<f64> {
        let mut out: Vec<f64> = self
            .routes
            .iter()
            .flatten()
            .flat_map(|(p, d)| of(&self.profiles[*p]).into_iter().map(move |t| t + d))
            .collect();
        out.sort_by(f64::total_cmp);
        out.dedup();
        out
    }

    /// The random-road part of the inputs as sinusoids: `(ω, â)` with `r(t) = Σ Re[â e^{jωt}]`,
    /// `â` one complex amplitude per input (m), each input with its own delay d
    /// (`â = A e^{j(φ − ωd)}`) and its track's phases. Empty without a random road.
    pub fn sinusoids(&self) -> Vec<(f64, Vec<Complex<f64>>)> {
        let mut out = Vec::new();
        for (pi, prof) in self.profiles.iter().enumerate() {
            let Profile::Random(base) = prof else {
                continue;
            };
            let nb = base.bands.len();
            let mut terms: Vec<(f64, Vec<Complex<f64>>)> = base
                .sinusoids()
                .map(|(w, _)| (w, vec![Complex::new(0.0, 0.0); self.routes.len()]))
                .collect();
            for (i, routes) in self.routes.iter().enumerate() {
                let road = match &self.track_profiles[pi][i] {
                    Some(Profile::Random(r)) => r,
                    _ => base,
                };
                for (_, d) in routes.iter().filter(|(p, _)| *p == pi) {
                    for (b, (w, amp)) in road.sinusoids().enumerate().take(nb) {
                        terms[b].1[i] += amp * Complex::from_polar(1.0, -w * d);
                    }
                }
            }
            out.extend(terms);
        }
        out
    }
}

#[cfg(test)]
mod tests;
