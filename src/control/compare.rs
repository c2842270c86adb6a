//! The outputs and tyre loads that passive-vs-active comparisons measure (the runs themselves
//! are in [`crate::scenario::compare`]).
//!
//! Tyre loads: a tyre with deflection `δ = z_P − r` (positive = extends) carries the static load
//! `F_s = −k_t δ_s` (δ_s from the static equilibrium under gravity, `K q_s = −g M u`, `u` = 1 on
//! every heave DOF, g the model's `gravity`, default 9.81 m/s²) plus the dynamic load `−F_d` with `F_d = k_t δ + c_t δ'`
//! (the unloading). It would lift off when `F_d > F_s`. `δ'` is the sampled derivative of δ
//! (central differences; exact for the shipped models, whose tyres have no damping).

use super::ControlError;

/// The outputs the metrics are computed from.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MetricOutputs {
    pub body_accel: String,
    pub body: String,
    pub travel: Vec<String>,
    pub tire_deflection: Vec<String>,
    /// The tyre behind each tyre-deflection output that is exactly `x(point) − r(road)` of a
    /// model tyre (filled by [`tire_loads`]; empty when none matches).
    pub tires: Vec<TireLoad>,
}

/// Standard gravity for static wheel loads, m/s² (a model's default `gravity`).
pub const GRAVITY: f64 = crate::model::GRAVITY;

/// A tyre's load data for the road-holding metrics.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TireLoad {
    /// The tyre-deflection output.
    pub output: String,
    /// The model's tyre.
    pub tire: String,
    /// N/m and N s/m.
    pub k: f64,
    pub c: f64,
    /// Static wheel load from the static equilibrium under gravity, N (> 0 compresses).
    pub static_load: f64,
}

/// Each tyre's static load `F_s`, N, from the static equilibrium under the model's gravity
/// (`K q_s = −g M u`, computed once by [`crate::mechanics::assemble`]). Quarter car:
/// `F_s = (m_s + m_u) g`.
pub fn static_tire_loads(mech: &crate::mechanics::Mechanics) -> Option<Vec<(String, f64)>> {
    Some(
        mech.nonlinear
            .tyres
            .iter()
            .map(|t| (t.id.clone(), t.static_load))
            .collect(),
    )
}

/// Matches each tyre-deflection output to the model tyre whose deflection it is (output row
/// `T_P q − r_road` exactly) and adds the static loads.
pub fn tire_loads(mech: &crate::mechanics::Mechanics, outs: &mut MetricOutputs) {
    let Some(loads) = static_tire_loads(mech) else {
        return;
    };
    outs.tires.clear();
    for name in &outs.tire_deflection {
        let Some(o) = mech.outputs.iter().find(|o| &o.name == name) else {
            continue;
        };
        let zero = |v: &nalgebra::DVector<f64>| v.iter().all(|x| *x == 0.0);
        if !(zero(&o.v) && zero(&o.a) && zero(&o.u) && zero(&o.rdot)) {
            continue;
        }
        let found = mech.tyres.iter().zip(&loads).find(|(t, _)| {
            (&o.q - &t.point).amax() <= 1e-12 * (1.0 + t.point.amax())
                && o.r.iter().enumerate().all(
                    |(i, x)| {
                        if i == t.road {
                            *x == -1.0
                        } else {
                            *x == 0.0
                        }
                    },
                )
        });
        if let Some((t, (_, fs))) = found {
            outs.tires.push(TireLoad {
                output: name.clone(),
                tire: t.id.clone(),
                k: t.k,
                c: t.c,
                static_load: *fs,
            });
        }
    }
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
        tires: Vec::new(),
    })
}

/// Dynamic tyre load `F_d = k δ + c δ'` from deflection samples (δ' by central differences,
/// one-sided at the ends), N.
pub fn dynamic_tire_load(t: &[f64], delta: &[f64], k: f64, c: f64) -> Vec<f64> {
    let n = delta.len().min(t.len());
    (0..n)
        .map(|i| {
            let rate = if c == 0.0 || n < 2 {
                0.0
            } else {
                let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
                (delta[b] - delta[a]) / (t[b] - t[a])
            };
            k * delta[i] + c * rate
        })
        .collect()
}
