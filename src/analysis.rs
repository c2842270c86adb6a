//! Modal analysis, frequency response and response metrics. Functions return plain data;
//! tables, charts, JSON and CSV are views of it.

use crate::cancel::Token;
use crate::lti::{FrequencyEvaluator, LtiError, ModalForm, StateSpace};
use crate::mechanics::Mechanics;
use nalgebra::{Complex, DMatrix, DVector};
use std::f64::consts::TAU;

/// An undamped mode: `(K − ω² M) φ = 0`.
#[derive(Debug, Clone)]
pub struct UndampedMode {
    pub freq_hz: f64,
    /// Mass-normalised shape: `φᵀ M φ = 1`.
    pub shape: DVector<f64>,
    /// The same shape scaled so that its largest |component| is +1.
    pub scaled: DVector<f64>,
}

pub use crate::lti::{clean_eigenvalue, damping_ratio, is_undamped, EIG_TOL};

/// A damped mode from an eigenvalue `λ` of A (one of each complex pair, Im λ ≥ 0; a real
/// eigenvalue is a mode of its own).
#[derive(Debug, Clone)]
pub struct DampedMode {
    /// The eigenvalue, cleaned by [`clean_eigenvalue`].
    pub eigenvalue: Complex<f64>,
    /// Natural frequency `f_n = ω_n/2π = |λ|/2π`, Hz (MATLAB `damp`'s; also for a real λ).
    pub freq_hz: f64,
    /// Damped frequency `f_d = ω_d/2π = Im λ/2π`, Hz (0 for a real λ).
    pub damped_freq_hz: f64,
    /// `ζ = −Re λ/|λ|` (1 for a negative real λ, as MATLAB's `damp`; 0 when undamped).
    pub damping_ratio: f64,
    /// A real eigenvalue: a non-oscillating (first-order) decay `e^{λt}`, not a vibration.
    pub real: bool,
    /// For a real λ ≠ 0: the time constant `τ = −1/λ`, s (negative for a growing λ > 0).
    pub time_constant_s: Option<f64>,
}

/// Both kinds of modes of one model.
#[derive(Debug, Clone)]
pub struct Modes {
    pub dofs: Vec<String>,
    pub undamped: Vec<UndampedMode>,
    pub damped: Vec<DampedMode>,
}

/// Undamped modes of `M q'' + K q = 0` via Cholesky `M = L Lᵀ` and the symmetric eigenproblem
/// of `L⁻¹ K L⁻ᵀ`; shapes `φ = L⁻ᵀ v` are mass-normalised. Sorted by frequency.
pub fn undamped_modes(mech: &Mechanics) -> Result<Vec<UndampedMode>, LtiError> {
    if !mech.m.iter().chain(mech.k.iter()).all(|v| v.is_finite()) {
        return Err(LtiError::NotFinite);
    }
    let chol = mech.m.clone().cholesky().ok_or(LtiError::MassNotPositive)?;
    let l = chol.l();
    let linv = l.clone().try_inverse().ok_or(LtiError::MassNotPositive)?;
    let kt = &linv * &mech.k * linv.transpose();
    let kt = (&kt + kt.transpose()) * 0.5;
    let eig =
        nalgebra::SymmetricEigen::try_new(kt, 1e-15, 10_000).ok_or(LtiError::NoConvergence)?;
    let mut modes: Vec<UndampedMode> = (0..mech.dofs.len())
        .map(|i| {
            let w2 = eig.eigenvalues[i].max(0.0);
            let shape = linv.transpose() * eig.eigenvectors.column(i);
            let imax = shape.iamax();
            let mut shape = shape;
            if shape[imax] < 0.0 {
                shape = -shape;
            }
            let scaled = &shape / shape[imax];
            UndampedMode {
                freq_hz: w2.sqrt() / TAU,
                shape,
                scaled,
            }
        })
        .collect();
    modes.sort_by(|a, b| a.freq_hz.total_cmp(&b.freq_hz));
    Ok(modes)
}

/// Damped modes: eigenvalues of A, one of each complex pair and every real one, sorted by
/// natural frequency `|λ|/2π` (so real eigenvalues sit among the pairs, as in MATLAB's `damp`).
pub fn damped_modes(sys: &StateSpace) -> Result<Vec<DampedMode>, LtiError> {
    Ok(damped_modes_of(sys.eigenvalues()?))
}

/// [`damped_modes`] from eigenvalues of A already computed (e.g. a [`ModalForm`]'s).
pub fn damped_modes_of(eigs: Vec<Complex<f64>>) -> Vec<DampedMode> {
    let mut modes: Vec<DampedMode> = eigs
        .into_iter()
        .map(clean_eigenvalue)
        .filter(|l| l.im >= 0.0)
        .map(|l| {
            let real = l.im == 0.0;
            DampedMode {
                eigenvalue: l,
                freq_hz: l.norm() / TAU,
                damped_freq_hz: l.im / TAU,
                damping_ratio: damping_ratio(l),
                real,
                time_constant_s: (real && l.re != 0.0).then(|| -1.0 / l.re),
            }
        })
        .collect();
    modes.sort_by(|a, b| a.freq_hz.total_cmp(&b.freq_hz));
    modes
}

/// Undamped and damped modes together; `cancel` is checked before each of the two
/// eigenproblems and after the last (cancelled: `Err(LtiError::Cancelled)`).
pub fn modes(mech: &Mechanics, sys: &StateSpace, cancel: &Token) -> Result<Modes, LtiError> {
    cancel.check()?;
    let undamped = undamped_modes(mech)?;
    cancel.check()?;
    let damped = damped_modes(sys)?;
    cancel.check()?;
    Ok(Modes {
        dofs: mech.dofs.clone(),
        undamped,
        damped,
    })
}

/// [`modes`] with the eigenvalues of A taken from its modal form (one eigendecomposition per
/// slider move, shared with the time response and the Bode plot).
pub fn modes_with(mech: &Mechanics, modal: &ModalForm) -> Result<Modes, LtiError> {
    Ok(Modes {
        dofs: mech.dofs.clone(),
        undamped: undamped_modes(mech)?,
        damped: damped_modes_of(modal.eigenvalues.clone()),
    })
}

/// A resonance peak.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    pub f_hz: f64,
    /// `20 log10 |G|` at the peak; `+∞` when `unbounded`.
    pub magnitude_db: f64,
    /// An undamped pole `λ = ±j2πf` (Re λ = 0 within [`EIG_TOL`]) that the transfer function
    /// does not cancel: `|G(j2πf)|` is infinite, and `f_hz` is the pole's frequency `Im λ/2π`
    /// (the sampled grid's large values near it are not a peak value).
    pub unbounded: bool,
}

/// Frequency response from one input to one output.
#[derive(Debug, Clone)]
pub struct FrequencyResponse {
    pub from: String,
    pub to: String,
    /// Unit of the ratio, e.g. "m/m".
    pub unit: String,
    pub f_hz: Vec<f64>,
    pub magnitude_db: Vec<f64>,
    /// Unwrapped phase, degrees.
    pub phase_deg: Vec<f64>,
    pub peaks: Vec<Peak>,
}

/// `n` log-spaced frequencies from `f_min` to `f_max`, Hz.
pub fn log_grid(f_min: f64, f_max: f64, n: usize) -> Vec<f64> {
    let n = n.max(2);
    let (a, b) = (f_min.log10(), f_max.log10());
    (0..n)
        .map(|i| 10f64.powf(a + (b - a) * i as f64 / (n - 1) as f64))
        .collect()
}

/// Bode magnitude `20 log10 |G(j2πf)|` and unwrapped phase of `G = C(jωI − A)⁻¹B + D` on a log
/// grid, with resonance peaks sorted by frequency: the local maxima, refined by golden-section
/// search in log f, and an unbounded peak at each undamped pole `G` does not cancel (which
/// replaces the grid's local maximum beside it).
///
/// `G` is evaluated in modal form, `G(jω) = D + Σ rᵢ/(jω − λᵢ)` (O(n) a frequency), after one
/// eigendecomposition of A, or by the Hessenberg/LU evaluator when the eigenvector basis is
/// ill-conditioned (see [`FrequencyEvaluator`]).
///
/// `cancel` is checked before each eigenvector, every [`BODE_CANCEL_INTERVAL`] frequencies and
/// before each peak's refinement: cancelled, `Err(LtiError::Cancelled)`.
pub fn bode(
    sys: &StateSpace,
    input: usize,
    output: usize,
    (f_min, f_max, points): (f64, f64, usize),
    cancel: &Token,
) -> Result<FrequencyResponse, LtiError> {
    if !sys.is_finite() {
        return Err(LtiError::NotFinite);
    }
    let modal = ModalForm::new_cancellable(&sys.a, cancel)?;
    bode_with(sys, &modal, (input, output), (f_min, f_max, points), cancel)
}

/// [`bode`] checks its token once every this many frequencies.
pub const BODE_CANCEL_INTERVAL: usize = 16;

/// [`bode`] from `(input, output)` on the grid `(f_min, f_max, points)`, with the modal form of
/// `sys.a` already computed (one eigendecomposition per slider move, shared with the time
/// response and the modes).
pub fn bode_with(
    sys: &StateSpace,
    modal: &ModalForm,
    (input, output): (usize, usize),
    (f_min, f_max, points): (f64, f64, usize),
    cancel: &Token,
) -> Result<FrequencyResponse, LtiError> {
    if !sys.is_finite() {
        return Err(LtiError::NotFinite);
    }
    let mut ev = FrequencyEvaluator::new(sys, modal, input, output);
    let f_hz = log_grid(f_min, f_max, points);
    let mut magnitude_db = Vec::with_capacity(f_hz.len());
    let mut phase_deg = Vec::with_capacity(f_hz.len());
    let mut prev: Option<f64> = None;
    for (i, &f) in f_hz.iter().enumerate() {
        if i.is_multiple_of(BODE_CANCEL_INTERVAL) {
            cancel.check()?;
        }
        let g = ev.eval(TAU * f);
        // 20 log10 |G| = 10 log10 |G|² (no hypot)
        magnitude_db.push(10.0 * g.norm_sqr().log10());
        let mut ph = g.arg().to_degrees();
        if let Some(p) = prev {
            // unwrap: the multiple of 360° nearest to the previous point (|p − ph| < 180°
            // rounds to 0, so only a jump needs the rounding)
            if (p - ph).abs() >= 180.0 {
                ph += 360.0 * ((p - ph) / 360.0).round();
            }
        }
        prev = Some(ph);
        phase_deg.push(ph);
    }
    let poles = undamped_poles(&modal.eigenvalues, &mut ev, f_min, f_max);
    let mut peaks: Vec<Peak> = poles
        .iter()
        .map(|&f| Peak {
            f_hz: f,
            magnitude_db: f64::INFINITY,
            unbounded: true,
        })
        .collect();
    for i in 1..f_hz.len().saturating_sub(1) {
        let (a, b, c) = (magnitude_db[i - 1], magnitude_db[i], magnitude_db[i + 1]);
        // a local maximum next to an undamped pole is that pole's (unbounded) peak
        let (lo, hi) = (f_hz[i - 1], f_hz[i + 1]);
        if b > a && b >= c && b.is_finite() && !poles.iter().any(|&f| f >= lo && f <= hi) {
            cancel.check()?;
            peaks.push(refine_peak(&mut ev, lo, hi));
        }
    }
    peaks.sort_by(|a, b| a.f_hz.total_cmp(&b.f_hz));
    let in_unit = if input < sys.n_road { "m" } else { "N" };
    let unit = format!(
        "{}/{in_unit}",
        sys.output_units.get(output).map_or("", |s| s.as_str())
    );
    Ok(FrequencyResponse {
        from: sys.inputs[input].clone(),
        to: sys.outputs[output].clone(),
        unit,
        f_hz,
        magnitude_db,
        phase_deg,
        peaks,
    })
}

/// Frequencies (Hz, ascending, in `[f_min, f_max]`) of the undamped poles of A (Re λ = 0 within
/// [`EIG_TOL`], Im λ > 0) that `G` does not cancel. A pole the input cannot excite or the output
/// cannot see leaves `G` finite there; one that stays grows like `|r|/|ω − ω_p|`. The test:
/// `|G|` at `ω_p(1 ± 1e-6)` is more than 10 times `|G|` at `ω_p(1 ± 1e-3)` (a simple pole gives
/// 1000, a cancelled one about 1).
fn undamped_poles(
    eigenvalues: &[Complex<f64>],
    ev: &mut FrequencyEvaluator,
    f_min: f64,
    f_max: f64,
) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    for &l in eigenvalues {
        let l = clean_eigenvalue(l);
        if !(is_undamped(l) && l.im > 0.0) {
            continue;
        }
        let f = l.im / TAU;
        if f < f_min || f > f_max || out.iter().any(|&g| (g - f).abs() <= EIG_TOL * f) {
            continue;
        }
        let mut at = |rel: f64| {
            ev.eval(l.im * (1.0 - rel))
                .norm()
                .max(ev.eval(l.im * (1.0 + rel)).norm())
        };
        let (near, far) = (at(1e-6), at(1e-3));
        if near > 10.0 * far {
            out.push(f);
        }
    }
    out.sort_by(f64::total_cmp);
    out
}

/// Golden-section search for the maximum of |G| between `lo` and `hi` Hz (in log f).
fn refine_peak(ev: &mut FrequencyEvaluator, lo: f64, hi: f64) -> Peak {
    // |G|², which peaks where |G| does
    let mut mag = |lf: f64| ev.eval(TAU * 10f64.powf(lf)).norm_sqr();
    let (mut a, mut b) = (lo.log10(), hi.log10());
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let mut c = b - g * (b - a);
    let mut d = a + g * (b - a);
    let (mut fc, mut fd) = (mag(c), mag(d));
    // until the bracket is 1e-10 wide in log10 f (f to 1.2e-10 relative; a flat maximum
    // locates to about √ε ≈ 1e-8 anyway), at most 60 steps
    for _ in 0..60 {
        if b - a <= 1e-10 {
            break;
        }
        if fc > fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = mag(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = mag(d);
        }
    }
    let lf = 0.5 * (a + b);
    Peak {
        f_hz: 10f64.powf(lf),
        magnitude_db: 10.0 * mag(lf).log10(),
        unbounded: false,
    }
}

/// Steady-state (DC) gain `D − C A⁻¹ B`, when A is invertible.
pub fn dc_gain(sys: &StateSpace) -> Option<DMatrix<f64>> {
    let lu = sys.a.clone().lu();
    let x = lu.solve(&sys.b)?;
    Some(&sys.d - &sys.c * x)
}

/// The input event that a time response's metrics are measured from.
///
/// `t_peak` and the settling time count from `t0`, the first input event: the earliest road
/// step, bump, sine or chirp start; `t = 0` for an initial condition, a random road or a free
/// response. The chart's time axis stays absolute.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct InputEvent {
    /// Time of the first input event, s.
    pub t0: f64,
    /// What happens at `t0`: "step", "bump", "sine", "chirp", "random road", "initial condition"
    /// or "free response".
    pub kind: String,
    /// A transient that settles (steps, bumps, initial conditions, free responses). Sine, chirp
    /// and random roads keep the car moving: no settling time, overshoot or static value.
    pub settles: bool,
}

impl Default for InputEvent {
    fn default() -> Self {
        InputEvent {
            t0: 0.0,
            kind: "free response".into(),
            settles: true,
        }
    }
}

impl InputEvent {
    /// The first input event of a simulation's roads and initial state (`initial` lists the
    /// non-default initial values given).
    pub fn of(roads: &[crate::road::RoadSpec], initial: &[(String, f64)]) -> InputEvent {
        use crate::road::Profile;
        let settles = !roads.iter().any(|r| {
            matches!(
                r.profile,
                Profile::Sine { .. } | Profile::Chirp { .. } | Profile::Random(_)
            )
        });
        if initial.iter().any(|(_, v)| *v != 0.0) {
            return InputEvent {
                t0: 0.0,
                kind: "initial condition".into(),
                settles,
            };
        }
        let mut best: Option<(f64, &str)> = None;
        for r in roads {
            let (at, kind) = match &r.profile {
                Profile::Step { at, .. } => (*at, "step"),
                Profile::Bump { at, .. } => (*at, "bump"),
                Profile::Sine { at, .. } => (*at, "sine"),
                Profile::Chirp { at, .. } => (*at, "chirp"),
                Profile::Random(_) => (0.0, "random road"),
            };
            let at = at.max(0.0);
            if best.is_none_or(|(b, _)| at < b) {
                best = Some((at, kind));
            }
        }
        match best {
            Some((t0, kind)) => InputEvent {
                t0,
                kind: kind.into(),
                settles,
            },
            None => InputEvent::default(),
        }
    }

    /// "t_peak and settling from the step at 1 s" (for table headers).
    pub fn describe(&self) -> String {
        self.describe_with(if self.settles {
            "t_peak and settling"
        } else {
            "t_peak"
        })
    }

    /// "settling from the step at 1 s" / "no settling time on a random road" (tables without
    /// t_peak).
    pub fn describe_settling(&self) -> String {
        if self.settles {
            self.describe_with("settling")
        } else {
            format!(
                "no settling time on a {} road",
                self.kind.trim_end_matches(" road")
            )
        }
    }

    fn describe_with(&self, what: &str) -> String {
        let from = match self.kind.as_str() {
            "initial condition" | "free response" | "random road" => {
                format!("from t = 0 ({})", self.kind)
            }
            k => format!("from the {k} at {} s", crate::fmt_sig(self.t0, 4)),
        };
        let tail = if self.settles {
            String::new()
        } else {
            format!(
                "; no settling time on a {} road",
                self.kind.trim_end_matches(" road")
            )
        };
        format!("{what} {from}{tail}")
    }
}

/// Whether and when a response settles into its 2 % band.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Settling {
    /// Inside the band from this time on (s after the first input event).
    Settled(f64),
    /// Still outside the band at t_end.
    NotSettled,
    /// Sine, chirp or random road, or no static value: a settling time means nothing.
    NotApplicable,
}

impl Settling {
    /// The settling time, s, when the response settled.
    pub fn time(self) -> Option<f64> {
        match self {
            Settling::Settled(t) => Some(t),
            _ => None,
        }
    }

    /// The JSON status: "settled", "not_settled" or "not_applicable".
    pub fn status(self) -> &'static str {
        match self {
            Settling::Settled(_) => "settled",
            Settling::NotSettled => "not_settled",
            Settling::NotApplicable => "not_applicable",
        }
    }

    /// For tables: the time, "not settled" or "–".
    pub fn text(self) -> String {
        match self {
            Settling::Settled(t) => crate::fmt_sig(t, 4),
            Settling::NotSettled => "not settled".into(),
            Settling::NotApplicable => "–".into(),
        }
    }
}

/// Metrics of one response.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Metrics {
    /// `peak |y|` = max |y| over the run (not the highest point: a response that dips lower
    /// than it rises has its peak |y| below zero).
    pub peak: f64,
    /// When |y| peaks, s after the first input event.
    pub peak_time: f64,
    /// `100·max(0, max (y − y_static)·sgn Δ)/|Δ|`, %, with the static change
    /// `Δ = y_static − 0` (the car is at rest, outputs 0, before the first event); `None` when
    /// Δ = 0 or on sine, chirp and random roads.
    pub overshoot_pct: Option<f64>,
    /// The 2 % settling time from the first input event.
    pub settling: Settling,
    /// Half-width of the settling band, output unit (0 when not applicable).
    pub band: f64,
    pub rms: f64,
    /// The static (DC) value `G_dc r(t_end)` for the road at t_end; `None` on sine, chirp and
    /// random roads or when A is singular.
    pub static_value: Option<f64>,
    /// The last sample, y(t_end).
    pub at_t_end: f64,
}

/// The 2 % settling band: `0.02·|Δ|` of the static change Δ, or `0.02·peak_ref` when Δ is 0
/// (at round-off level, |Δ| ≤ 1e-9·peak_ref).
pub fn settling_band(static_value: f64, peak_ref: f64) -> f64 {
    if static_value.abs() > 1e-9 * peak_ref {
        0.02 * static_value.abs()
    } else {
        0.02 * peak_ref
    }
}

/// Metrics of samples `y` at times `t`, measured from `event`; the band is
/// [`settling_band`] of this response's own peak |y|.
pub fn metrics(t: &[f64], y: &[f64], static_value: Option<f64>, event: &InputEvent) -> Metrics {
    metrics_in_band(t, y, static_value, event, None)
}

/// [`metrics`] with a given settling band half-width (`Some(band)`, e.g. the passive run's in a
/// comparison). Settling time = (first sample after the last one outside
/// `|y − y_static| ≤ band`) − t0; "not settled" if the last sample is outside.
pub fn metrics_in_band(
    t: &[f64],
    y: &[f64],
    static_value: Option<f64>,
    event: &InputEvent,
    band: Option<f64>,
) -> Metrics {
    if y.is_empty() || t.len() != y.len() {
        return Metrics {
            peak: 0.0,
            peak_time: 0.0,
            overshoot_pct: None,
            settling: Settling::NotApplicable,
            band: 0.0,
            rms: 0.0,
            static_value: None,
            at_t_end: 0.0,
        };
    }
    let (mut peak, mut peak_time) = (0.0f64, event.t0);
    let mut sum2 = 0.0;
    let mut max_signed = f64::NEG_INFINITY;
    let mut min_signed = f64::INFINITY;
    for (&ti, &yi) in t.iter().zip(y) {
        if yi.abs() > peak {
            peak = yi.abs();
            peak_time = ti;
        }
        sum2 += yi * yi;
        max_signed = max_signed.max(yi);
        min_signed = min_signed.min(yi);
    }
    let at_t_end = y[y.len() - 1];
    let static_value = static_value.filter(|_| event.settles).map(|s| {
        // a static value at round-off level (e.g. −2e-17 for suspension travel) is zero
        if s.abs() <= 1e-9 * peak {
            0.0
        } else {
            s
        }
    });
    let (overshoot_pct, settling, band) = match static_value {
        None => (None, Settling::NotApplicable, 0.0),
        Some(fin) => {
            let overshoot = if fin > 0.0 {
                Some(((max_signed - fin) / fin * 100.0).max(0.0))
            } else if fin < 0.0 {
                Some(((fin - min_signed) / -fin * 100.0).max(0.0))
            } else {
                None
            };
            let band = band.unwrap_or_else(|| settling_band(fin, peak));
            let last_out = (0..y.len()).rev().find(|&i| (y[i] - fin).abs() > band);
            let settling = match last_out {
                None => Settling::Settled(0.0),
                Some(i) if i + 1 >= y.len() => Settling::NotSettled,
                Some(i) => Settling::Settled((t[i + 1] - event.t0).max(0.0)),
            };
            (overshoot, settling, band)
        }
    };
    Metrics {
        peak,
        peak_time: peak_time - event.t0,
        overshoot_pct,
        settling,
        band,
        rms: (sum2 / y.len() as f64).sqrt(),
        static_value,
        at_t_end,
    }
}
