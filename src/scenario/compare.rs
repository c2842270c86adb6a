//! Passive vs controllers on one road input: comfort and handling metrics as plain data (the
//! table, JSON and CSV views are in [`crate::report`] and [`crate::cli`]).
//!
//! Metrics over `0 ≤ t ≤ t_end` (RMS = `sqrt(mean(y²))` over the samples; "peak" = max |y|):
//! - comfort: peak |y| and RMS body acceleration (m/s²), peak |y| of the body displacement (m),
//!   2 % settling time of the body displacement (s after the first input event; band 2 % of its
//!   static change, or of the passive run's peak |y| when that is 0; every run uses the passive
//!   run's band; none on sine, chirp and random roads);
//! - suspension: peak |y| and RMS suspension travel (m);
//! - road holding: peak |y| of the tyre deflection (m, about static equilibrium), RMS dynamic
//!   tyre load (N and % of the static wheel load) and the share of time a tyre would lift off;
//! - effort: peak |y| and RMS actuator force (N).
//!
//! Tyre loads: a tyre with deflection `δ = z_P − r` (positive = extends) carries the static load
//! `F_s = −k_t δ_s` (δ_s from the static equilibrium under gravity, `K q_s = −g M u`, `u` = 1 on
//! every heave DOF, g = 9.81 m/s²) plus the dynamic load `−F_d` with `F_d = k_t δ + c_t δ'`
//! (the unloading). It would lift off when `F_d > F_s`. `δ'` is the sampled derivative of δ
//! (central differences; exact for the shipped models, whose tyres have no damping).
//!
//! Models with several corners use the maximum over the corners (and over the actuators).
//!
//! Physics (issue 21): every run of a comparison uses one physics; a semi-active controller
//! (`skyhook:`, `groundhook:`) runs only in nonlinear physics, so its presence makes every run
//! nonlinear ([`Comparison::physics_note`] says so once). Each run also reports
//! - `power`: the mean power `mean |F·v|` its actuators or semi-active dampers exchange with
//!   the suspension, W (summed over them; `Series::power`, which a linear controlled run
//!   fills from the actuator's force and the rate `B_uᵀ q̇` of its ends, and a nonlinear run
//!   from the damper's force and its ends' relative velocity); `null` for passive;
//! - `lift_off`: a tyre left the road (nonlinear: a `lift_off` event) or would have to pull
//!   (linear: its linear contact force went below 0, so the linear answer is outside the
//!   model's validity);
//! - on a random road in nonlinear physics the metrics skip the first
//!   [`RANDOM_ROAD_RUN_IN`] s (the run starts from the linear stationary state; where the
//!   nonlinear mean differs, as with an asymmetric damper's jacking, that first second is a
//!   transient); `Comparison::run_in` states it.

use crate::analysis;
pub use crate::control::compare::{
    dynamic_tire_load, metric_outputs, static_tire_loads, tire_loads, MetricOutputs, TireLoad,
    GRAVITY,
};
use crate::control::{ControlError, ControllerSpec};
use crate::experiment::{
    BodeSpec, Experiment, ExperimentError, InputError, Kind, NumericsError, Outcome, Series,
    Simulation, UnstableCause,
};
use crate::experiment::{EventKind, Physics, Warning};
use crate::model::Model;
use crate::road::{Profile, RoadSpec};
use crate::scenario::{Compute, Scenario};
use crate::solve::Method;
use std::sync::Arc;

/// What to compare.
#[derive(Debug, Clone)]
pub struct CompareSpec {
    pub roads: Vec<RoadSpec>,
    pub controllers: Vec<ControllerSpec>,
    pub method: Method,
    pub dt: f64,
    pub t_end: f64,
    /// The physics of every run (nonlinear whatever this says when a controller is
    /// semi-active).
    pub physics: Physics,
}

/// The transient a nonlinear run on a random road skips in its metrics, s (the nonlinear
/// physics' own run-in).
pub const RANDOM_ROAD_RUN_IN: f64 = crate::experiment::NONLINEAR_RUN_IN_S;

/// The metrics of one run.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RunMetrics {
    /// "passive", "pid", "lqr"; "pid 1", "pid 2" for several of one kind.
    pub label: String,
    /// The controller as written, or None for passive.
    pub controller: Option<String>,
    /// The method actually used (exact falls back to rk45 when a force limit is hit).
    pub method: String,
    pub body_accel_peak: f64,
    pub body_accel_rms: f64,
    /// Peak |y| of the body displacement, m.
    pub body_peak: f64,
    /// s after the first input event; `null` when not settled or not applicable (see
    /// `body_settling`).
    pub body_settling_time: Option<f64>,
    /// "settled", "not_settled" or "not_applicable" (sine, chirp, random roads).
    pub body_settling: String,
    /// Half-width of the 2 % band used (the passive run's), m.
    pub body_settling_band: f64,
    /// The first input event the settling time counts from, s.
    pub settling_from: f64,
    pub travel_peak: f64,
    pub travel_rms: f64,
    pub tire_deflection_peak: f64,
    /// RMS of the dynamic tyre load `k_t δ + c_t δ'`, N (max over tyres); `null` when no
    /// tyre-deflection output is a model tyre's.
    pub tire_load_rms: Option<f64>,
    /// The same, % of that tyre's static load (max over tyres).
    pub tire_load_rms_pct: Option<f64>,
    /// Share of the samples in which a tyre would lift off (`k_t δ + c_t δ' > F_s`), % (max over
    /// tyres).
    pub lift_off_pct: Option<f64>,
    pub force_peak: f64,
    pub force_rms: f64,
    pub warnings: Vec<crate::experiment::Warning>,
    /// "linear" or "nonlinear".
    pub physics: String,
    /// Mean power `mean |F·v|` of the run's actuators or semi-active dampers, summed, W;
    /// `null` for a run without (passive).
    pub power: Option<f64>,
    /// A tyre left the road (nonlinear: a `lift_off` event) or would have had to pull
    /// (linear: contact force below 0, outside the linear model's validity).
    pub lift_off: bool,
}

/// A comparison: the passive run first, then one run per controller.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Comparison {
    pub model: String,
    pub outputs: MetricOutputs,
    /// What `t_peak` and settling count from.
    pub event: analysis::InputEvent,
    pub runs: Vec<RunMetrics>,
    /// "linear" or "nonlinear": the physics of every run.
    pub physics: String,
    /// Why the physics is not the one asked for (a semi-active controller chose nonlinear;
    /// a PID or LQR loop ran linear in a nonlinear comparison), said once for the whole
    /// comparison.
    pub physics_note: Option<String>,
    /// The start of the metrics' window, s (the random road's nonlinear run-in); `null` when
    /// they cover the whole run.
    pub run_in: Option<f64>,
}

fn peak_rms(s: &Series, names: &[String]) -> (f64, f64) {
    let mut peak = 0.0f64;
    let mut rms = 0.0f64;
    for n in names {
        if let Some(y) = s.output(n) {
            let m = analysis::metrics(&s.t, y, None, &s.event);
            peak = peak.max(m.peak);
            rms = rms.max(m.rms);
        }
    }
    (peak, rms)
}

/// (RMS dynamic load N, the same in % of the static load, lift-off share %), max over tyres.
pub fn tire_metrics(s: &Series, outs: &MetricOutputs) -> (Option<f64>, Option<f64>, Option<f64>) {
    let (mut rms, mut pct, mut lift) = (None::<f64>, None::<f64>, None::<f64>);
    for tl in &outs.tires {
        let Some(d) = s.output(&tl.output) else {
            continue;
        };
        let f = dynamic_tire_load(&s.t, d, tl.k, tl.c);
        if f.is_empty() {
            continue;
        }
        let r = (f.iter().map(|v| v * v).sum::<f64>() / f.len() as f64).sqrt();
        let off = f.iter().filter(|v| **v > tl.static_load).count() as f64 / f.len() as f64;
        rms = Some(rms.map_or(r, |x| x.max(r)));
        if tl.static_load > 0.0 {
            let p = 100.0 * r / tl.static_load;
            pct = Some(pct.map_or(p, |x| x.max(p)));
        }
        lift = Some(lift.map_or(100.0 * off, |x| x.max(100.0 * off)));
    }
    (rms, pct, lift)
}

/// Metrics of one simulated run; `band` is the settling band to use (the passive run's
/// `body_settling_band`), `None` for the passive run itself.
pub fn run_metrics(
    label: &str,
    controller: Option<&str>,
    s: &Series,
    outs: &MetricOutputs,
    band: Option<f64>,
) -> RunMetrics {
    let (accel_peak, accel_rms) = peak_rms(s, std::slice::from_ref(&outs.body_accel));
    let (travel_peak, travel_rms) = peak_rms(s, &outs.travel);
    let (tire_peak, _) = peak_rms(s, &outs.tire_deflection);
    let (tire_load_rms, tire_load_rms_pct, lift_off_pct) = tire_metrics(s, outs);
    let body = match s.outputs.iter().position(|o| o.0 == outs.body) {
        Some(i) => analysis::metrics_in_band(
            &s.t,
            &s.outputs[i].2,
            s.final_values.get(i).copied().flatten(),
            &s.event,
            band,
        ),
        None => analysis::metrics(&[], &[], None, &s.event),
    };
    let mut force_peak = 0.0f64;
    let mut force_rms = 0.0f64;
    for (_, f) in &s.forces {
        let m = analysis::metrics(&s.t, f, None, &s.event);
        force_peak = force_peak.max(m.peak);
        force_rms = force_rms.max(m.rms);
    }
    let power = (!s.power.is_empty()).then(|| s.power.iter().map(|(_, p)| p).sum());
    let lift_off = match s.physics {
        Physics::Nonlinear => s
            .nonlinear_events
            .iter()
            .any(|e| e.kind == EventKind::LiftOff),
        Physics::Linear => {
            lift_off_pct.is_some_and(|p| p > 0.0)
                || s.warnings
                    .iter()
                    .any(|w| matches!(w, Warning::LiftOff { .. }))
        }
    };
    RunMetrics {
        label: label.to_string(),
        controller: controller.map(str::to_string),
        method: s.method_used.name().to_string(),
        body_accel_peak: accel_peak,
        body_accel_rms: accel_rms,
        body_peak: body.peak,
        body_settling_time: body.settling.time(),
        body_settling: body.settling.status().to_string(),
        body_settling_band: body.band,
        settling_from: s.event.t0,
        travel_peak,
        travel_rms,
        tire_deflection_peak: tire_peak,
        tire_load_rms,
        tire_load_rms_pct,
        lift_off_pct,
        force_peak,
        force_rms,
        warnings: s.warnings.clone(),
        physics: s.physics.name().to_string(),
        power,
        lift_off,
    }
}

/// `s` from `t0` on (the samples at `t ≥ t0`, outputs and forces alike; the events, power and
/// warnings kept whole): the window a run-in leaves to the metrics.
pub fn after_run_in(s: &Series, t0: f64) -> Series {
    let k = s.t.partition_point(|t| *t < t0);
    let mut out = s.clone();
    out.t.drain(..k.min(out.t.len()));
    for (_, _, y) in &mut out.outputs {
        y.drain(..k.min(y.len()));
    }
    for (_, f) in &mut out.forces {
        f.drain(..k.min(f.len()));
    }
    out
}

/// The run-in the metrics of `s` skip ([`RANDOM_ROAD_RUN_IN`] for a nonlinear run on a
/// random road that lasts longer than it), else `None`.
pub fn run_in_of(s: &Series, roads: &[RoadSpec]) -> Option<f64> {
    let random = roads
        .iter()
        .any(|r| matches!(r.profile, Profile::Random(_)));
    let long = s.t.last().is_some_and(|t| *t > RANDOM_ROAD_RUN_IN);
    (s.physics == Physics::Nonlinear && random && long).then_some(RANDOM_ROAD_RUN_IN)
}

/// One run of a comparison as the metrics see it.
#[derive(Debug, Clone, Copy)]
pub struct Run<'a> {
    /// "passive", "pid", "lqr 1", ... ([`crate::scenario::Scenario::experiments`]' labels).
    pub label: &'a str,
    /// The controller as written, `None` for passive (or when the caller does not keep it).
    pub controller: Option<&'a str>,
    pub series: &'a Series,
}

/// What [`measure`] gives: the outputs measured, the event settling counts from, each run's
/// metrics (passive first).
#[derive(Debug, Clone, PartialEq)]
pub struct Measured {
    pub outputs: MetricOutputs,
    pub event: analysis::InputEvent,
    pub runs: Vec<RunMetrics>,
    /// The run-in the metrics skipped, s ([`run_in_of`]), when they skipped one.
    pub run_in: Option<f64>,
}

/// The metrics of every run of a comparison, passive first: the one path behind both the
/// command line's `compare` and a lesson's compare table (docs/control.md, "Comparison
/// metrics"). The rules, in one place:
/// - the outputs are chosen from the **model's** outputs at `passive`'s parameter values
///   ([`metric_outputs`]: `body_accel`; `body` else `heave`; `travel` else every `*_travel`;
///   `tire_deflection` else every `*_tire_deflection`), never from what a run happened to
///   compute; a run without one of them is an error naming it;
/// - tyre loads from `passive`'s model (static equilibrium under gravity, [`tire_loads`]);
/// - `t_peak` and settling from each run's first input event (`Series::event`; the event
///   reported is the passive run's), the 2 % band the passive run's for every run;
/// - a run that diverged is an error (no inf/NaN in a table);
/// - labels as given (unique: the scenario's);
/// - a nonlinear comparison on a random road measures every run after the passive run's
///   run-in ([`run_in_of`]).
pub fn measure(passive: &Experiment, runs: &[Run<'_>]) -> Result<Measured, ExperimentError> {
    let roads: &[RoadSpec] = match &passive.kind {
        Kind::Simulate(sim) => &sim.roads,
        _ => &[],
    };
    // one window for every run: the passive run's (a PID or LQR run that nonlinear physics
    // could not run ran linear, and is measured over the same samples)
    let run_in = runs.first().and_then(|r| run_in_of(r.series, roads));
    let (mech, ss) = passive.system()?;
    let mut outs = metric_outputs(&passive.model.id, &ss.outputs)
        .map_err(|e| ExperimentError::from(InputError::Controller(e)))?;
    tire_loads(&mech, &mut outs);
    let event = runs.first().map_or_else(
        || analysis::InputEvent::of(&[], &[]),
        |r| r.series.event.clone(),
    );
    let mut rows: Vec<RunMetrics> = Vec::with_capacity(runs.len());
    for run in runs {
        let s = run.series;
        if let Some(t) = s.diverged_at {
            return Err(ExperimentError::Unstable {
                label: Some(run.label.to_string()),
                cause: UnstableCause::Diverged {
                    method: s.method,
                    t,
                },
            });
        }
        if let Some(name) = measured_names(&outs).find(|n| s.output(n).is_none()) {
            return Err(InputError::Controller(ControlError::Spec(format!(
                "run '{}' has no output '{name}', which the comparison measures; list it in the directive's `outputs` (or leave `outputs` out)",
                run.label
            )))
            .into());
        }
        let band = rows.first().map(|p| p.body_settling_band);
        let trimmed = run_in.map(|t0| after_run_in(s, t0));
        let s = trimmed.as_ref().unwrap_or(s);
        rows.push(run_metrics(run.label, run.controller, s, &outs, band));
    }
    Ok(Measured {
        outputs: outs,
        event,
        runs: rows,
        run_in,
    })
}

/// Every output the metrics read.
fn measured_names(outs: &MetricOutputs) -> impl Iterator<Item = &String> {
    [&outs.body_accel, &outs.body]
        .into_iter()
        .chain(&outs.travel)
        .chain(&outs.tire_deflection)
}

/// Runs the passive model and each controller on the same road and measures them
/// ([`measure`]). The runs are a [`Scenario`]'s (its labels: "pid", or "pid 1", "pid 2" for
/// several of one kind) and compute every model output, as a lesson's compare page does: the
/// exact solver's last bit depends on which outputs it is asked for, so the same selection
/// gives the same numbers to the bit.
pub fn compare(
    model: &Arc<Model>,
    params: &[f64],
    spec: &CompareSpec,
) -> Result<Comparison, ExperimentError> {
    let mut probe = Experiment::new(model.clone(), Kind::Modes);
    probe.params = params.to_vec();
    let (_, ss) = probe.system()?;
    // the model has what the metrics read (else the error names it, before any run)
    metric_outputs(&model.id, &ss.outputs)
        .map_err(|e| ExperimentError::from(InputError::Controller(e)))?;
    let (physics, physics_note) = physics_of(spec);
    let sim = Simulation {
        roads: spec.roads.clone(),
        initial: Vec::new(),
        outputs: Vec::new(),
        method: spec.method,
        dt: spec.dt,
        t_end: spec.t_end,
        controller: None,
        physics,
    };
    let scenario = Scenario::new(
        Compute::Simulate,
        model.title.clone(),
        model.clone(),
        params.to_vec(),
        sim,
        vec![spec.method],
        spec.controllers.clone(),
        BodeSpec::default(),
        Vec::new(),
    )
    .map_err(|_| NumericsError::Internal("a scenario without sliders cannot fail"))?;
    let mut experiments = scenario.experiments();
    let mut series = Vec::with_capacity(experiments.len());
    let mut in_linear = Vec::new();
    for (label, e) in experiments.iter_mut() {
        // a PID or LQR loop that the scenario already runs linear (`scenario::effective`)
        let linear_loop = matches!(&e.kind, Kind::Simulate(sim) if sim.physics == Physics::Linear
        && matches!(
            sim.controller.as_ref().map(|c| &c.controller),
            Some(crate::control::Controller::Pid(_) | crate::control::Controller::Lqr(_))
        ));
        if physics == Physics::Nonlinear && linear_loop {
            in_linear.push(label.clone());
        }
        let s = match e.run() {
            // nonlinear physics that cannot run this PID or LQR: the linear loop, said once
            Err(ExperimentError::Input(InputError::Physics(_))) if active_in_linear(e) => {
                in_linear.push(label.clone());
                e.run()
            }
            other => other,
        };
        let Outcome::Series(s) = s.map_err(|err| err.labelled(label))? else {
            return Err(NumericsError::Internal("compare expected a time response").into());
        };
        series.push(s);
    }
    let physics_note = match (physics_note, in_linear.is_empty()) {
        (note, true) => note,
        (note, false) => Some(format!(
            "{}{} in linear physics (nonlinear physics runs no PID or LQR loop); compare them with care",
            note.map(|n| format!("{n}; ")).unwrap_or_default(),
            in_linear.join(", ")
        )),
    };
    let controllers =
        std::iter::once(None).chain(spec.controllers.iter().map(|c| Some(c.text.as_str())));
    let runs: Vec<Run<'_>> = experiments
        .iter()
        .zip(controllers)
        .zip(&series)
        .map(|(((label, _), controller), s)| Run {
            label,
            controller,
            series: s,
        })
        .collect();
    let passive = experiments
        .first()
        .map(|(_, e)| e)
        .ok_or(NumericsError::Internal("a comparison has a passive run"))?;
    let m = measure(passive, &runs)?;
    Ok(Comparison {
        model: model.id.clone(),
        outputs: m.outputs,
        event: m.event,
        runs: m.runs,
        physics: physics.name().to_string(),
        physics_note,
        run_in: m.run_in,
    })
}

/// When `e` is a nonlinear PID or LQR run: switches it to linear physics (the exact method
/// unless it asked for another one that is not rk45's default) and says true.
fn active_in_linear(e: &mut Experiment) -> bool {
    let Kind::Simulate(sim) = &mut e.kind else {
        return false;
    };
    let active = matches!(
        sim.controller.as_ref().map(|c| &c.controller),
        Some(crate::control::Controller::Pid(_) | crate::control::Controller::Lqr(_))
    );
    if !active || sim.physics != Physics::Nonlinear {
        return false;
    }
    sim.physics = Physics::Linear;
    true
}

/// The physics every run of `spec` uses: nonlinear when a controller is semi-active (with
/// the note that says so, once, when `spec` asked for linear), else `spec.physics`.
pub fn physics_of(spec: &CompareSpec) -> (Physics, Option<String>) {
    let semi = spec
        .controllers
        .iter()
        .find(|c| matches!(c.controller, crate::control::Controller::SemiActive(_)));
    match (spec.physics, semi) {
        (Physics::Linear, Some(c)) => (
            Physics::Nonlinear,
            Some(format!(
                "{}; every run of the comparison uses nonlinear physics",
                Warning::NonlinearSelected {
                    controller: c.text.clone()
                }
            )),
        ),
        (p, _) => (p, None),
    }
}
