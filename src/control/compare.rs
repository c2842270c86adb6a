//! Passive vs controllers on one road input: comfort and handling metrics as plain data (the
//! table, JSON and CSV views are in [`crate::report`] and [`crate::cli`]).
//!
//! Metrics over `0 ≤ t ≤ t_end` (RMS = `sqrt(mean(y²))` over the samples):
//! - comfort: peak and RMS body acceleration (m/s²), peak body displacement (m), 2 % settling
//!   time of the body displacement (s, band 2 % of the final value, or of the peak when the final
//!   value is 0);
//! - suspension: peak and RMS suspension travel (m);
//! - road holding: peak tyre deflection (m, about static equilibrium);
//! - effort: peak and RMS actuator force (N).
//!
//! Models with several corners use the maximum over the corners (and over the actuators).

use super::{ControlError, ControllerSpec};
use crate::analysis;
use crate::experiment::{Experiment, ExperimentError, Kind, Outcome, Series, Simulation};
use crate::model::Model;
use crate::road::RoadSpec;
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
}

/// The outputs the metrics are computed from.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MetricOutputs {
    pub body_accel: String,
    pub body: String,
    pub travel: Vec<String>,
    pub tire_deflection: Vec<String>,
}

/// Finds the metric outputs of a model by name: `body_accel`; `body` (else `heave`); `travel`
/// (else every `*_travel`); `tire_deflection` (else every `*_tire_deflection`).
pub fn metric_outputs(model: &str, outputs: &[String]) -> Result<MetricOutputs, ControlError> {
    let has = |n: &str| outputs.iter().any(|o| o == n);
    let all_with = |suffix: &str| -> Vec<String> {
        outputs
            .iter()
            .filter(|o| o.ends_with(suffix))
            .cloned()
            .collect()
    };
    let missing = |what: &str| {
        ControlError::Spec(format!(
            "model '{model}' has no output {what}, which the comparison needs; add it under [outputs] (outputs: {})",
            outputs.join(", ")
        ))
    };
    let body_accel = if has("body_accel") {
        "body_accel".to_string()
    } else {
        return Err(missing("'body_accel' (e.g. body_accel = \"a(body)\")"));
    };
    let body = if has("body") {
        "body".to_string()
    } else if has("heave") {
        "heave".to_string()
    } else {
        return Err(missing("'body' or 'heave'"));
    };
    let travel = if has("travel") {
        vec!["travel".to_string()]
    } else {
        all_with("_travel")
    };
    if travel.is_empty() {
        return Err(missing("'travel' or '*_travel'"));
    }
    let tire_deflection = if has("tire_deflection") {
        vec!["tire_deflection".to_string()]
    } else {
        all_with("_tire_deflection")
    };
    if tire_deflection.is_empty() {
        return Err(missing("'tire_deflection' or '*_tire_deflection'"));
    }
    Ok(MetricOutputs {
        body_accel,
        body,
        travel,
        tire_deflection,
    })
}

/// The metrics of one run.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RunMetrics {
    /// "passive", "pid travel", "lqr".
    pub label: String,
    /// The controller as written, or None for passive.
    pub controller: Option<String>,
    /// The method actually used (exact falls back to rk45 when a force limit is hit).
    pub method: String,
    pub body_accel_peak: f64,
    pub body_accel_rms: f64,
    pub body_peak: f64,
    pub body_settling_time: f64,
    pub travel_peak: f64,
    pub travel_rms: f64,
    pub tire_deflection_peak: f64,
    pub force_peak: f64,
    pub force_rms: f64,
    pub warnings: Vec<String>,
}

/// A comparison: the passive run first, then one run per controller.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Comparison {
    pub model: String,
    pub outputs: MetricOutputs,
    pub runs: Vec<RunMetrics>,
}

fn peak_rms(s: &Series, names: &[String]) -> (f64, f64) {
    let mut peak = 0.0f64;
    let mut rms = 0.0f64;
    for n in names {
        if let Some(y) = s.output(n) {
            let m = analysis::metrics(&s.t, y, None);
            peak = peak.max(m.peak);
            rms = rms.max(m.rms);
        }
    }
    (peak, rms)
}

/// Metrics of one simulated run.
pub fn run_metrics(
    label: &str,
    controller: Option<&str>,
    s: &Series,
    outs: &MetricOutputs,
) -> RunMetrics {
    let (accel_peak, accel_rms) = peak_rms(s, std::slice::from_ref(&outs.body_accel));
    let (travel_peak, travel_rms) = peak_rms(s, &outs.travel);
    let (tire_peak, _) = peak_rms(s, &outs.tire_deflection);
    let (body_peak, settle) = match s.outputs.iter().position(|o| o.0 == outs.body) {
        Some(i) => {
            let m = analysis::metrics(
                &s.t,
                &s.outputs[i].2,
                s.final_values.get(i).copied().flatten(),
            );
            (m.peak, m.settling_time)
        }
        None => (0.0, 0.0),
    };
    let mut force_peak = 0.0f64;
    let mut force_rms = 0.0f64;
    for (_, f) in &s.forces {
        let m = analysis::metrics(&s.t, f, None);
        force_peak = force_peak.max(m.peak);
        force_rms = force_rms.max(m.rms);
    }
    let method = if s.warnings.iter().any(|w| w.contains("uses rk45")) {
        "rk45".to_string()
    } else {
        s.method.name().to_string()
    };
    RunMetrics {
        label: label.to_string(),
        controller: controller.map(str::to_string),
        method,
        body_accel_peak: accel_peak,
        body_accel_rms: accel_rms,
        body_peak,
        body_settling_time: settle,
        travel_peak,
        travel_rms,
        tire_deflection_peak: tire_peak,
        force_peak,
        force_rms,
        warnings: s.warnings.clone(),
    }
}

/// Runs the passive model and each controller on the same road and computes the metrics.
/// A run that diverges is an error (no inf/NaN in the table).
pub fn compare(
    model: &Arc<Model>,
    params: &[f64],
    spec: &CompareSpec,
) -> Result<Comparison, ExperimentError> {
    let probe = Experiment::new(model.clone(), Kind::Modes);
    let mut probe = probe;
    probe.params = params.to_vec();
    let (_, ss) = probe.system()?;
    let outs = metric_outputs(&model.id, &ss.outputs)
        .map_err(|e| ExperimentError::Input(e.to_string()))?;
    let mut wanted = vec![outs.body_accel.clone(), outs.body.clone()];
    wanted.extend(outs.travel.iter().cloned());
    wanted.extend(outs.tire_deflection.iter().cloned());
    let mut runs = Vec::new();
    let mut labels: Vec<String> = Vec::new();
    let cases: Vec<Option<&ControllerSpec>> = std::iter::once(None)
        .chain(spec.controllers.iter().map(Some))
        .collect();
    for c in cases {
        let sim = Simulation {
            roads: spec.roads.clone(),
            initial: Vec::new(),
            outputs: wanted.clone(),
            method: spec.method,
            dt: spec.dt,
            t_end: spec.t_end,
            controller: c.cloned(),
        };
        let mut e = Experiment::new(model.clone(), Kind::Simulate(sim));
        e.params = params.to_vec();
        let label = c.map(|c| c.label()).unwrap_or_else(|| "passive".into());
        let Outcome::Series(s) = e.run().map_err(|err| match err {
            ExperimentError::Unstable(m) => ExperimentError::Unstable(format!("{label}: {m}")),
            other => other,
        })?
        else {
            return Err(ExperimentError::Numerics(
                "internal: compare expected a time response".into(),
            ));
        };
        if let Some(t) = s.diverged_at {
            return Err(ExperimentError::Unstable(format!(
                "{label}: the {} solution diverged at t = {} s; use a smaller dt or lower the gains",
                s.method.name(),
                crate::fmt_sig(t, 4)
            )));
        }
        // unique labels ("lqr", "lqr #2")
        let mut l = label.clone();
        let mut k = 2;
        while labels.contains(&l) {
            l = format!("{label} #{k}");
            k += 1;
        }
        labels.push(l.clone());
        runs.push(run_metrics(&l, c.map(|c| c.text.as_str()), &s, &outs));
    }
    Ok(Comparison {
        model: model.id.clone(),
        outputs: outs,
        runs,
    })
}
