//! The text of each kind of warning a time response gives (issue 20, item 4): the warnings are
//! typed values in the core and the front ends render them, but the JSON `warnings` strings
//! and the messages stay word for word (scripts read them).
//!
//! Provenance of the pinned strings: the warnings of these runs printed on main at commit
//! 15b9a86, when the core still built them as strings with `format!` (experiment/mod.rs and
//! control/closed_loop.rs).

use std::sync::Arc;
use suspension_lab::catalog::Catalog;
use suspension_lab::control::ControllerSpec;
use suspension_lab::experiment::{Experiment, Kind, Outcome, Series, Simulation, Warning};
use suspension_lab::model::Model;
use suspension_lab::road::RoadSpec;
use suspension_lab::solve::Method;

fn builtin(id: &str) -> Arc<Model> {
    Catalog::builtin().expect("catalog").get(id).expect("model")
}

fn series(set: &[(&str, f64)], road: &str, method: Method, dt: f64, ctl: Option<&str>) -> Series {
    let mut e = Experiment::new(
        builtin("quarter-car"),
        Kind::Simulate(Simulation {
            roads: vec![RoadSpec::parse(road).expect("road")],
            method,
            dt,
            t_end: 2.0,
            controller: ctl.map(|c| ControllerSpec::parse(c).expect("controller")),
            ..Default::default()
        }),
    );
    for (p, v) in set {
        e.set(p, *v).expect("parameter");
    }
    match e.run().expect("runs") {
        Outcome::Series(s) => s,
        other => panic!("{other:?}"),
    }
}

/// One run per kind of warning: (what, its warnings).
fn runs() -> Vec<(&'static str, Vec<Warning>)> {
    let step = "step:height=0.05";
    let bump = "bump:height=0.05,length=0.5,speed=10,at=0.5";
    let cases = [
        // an undamped mode under Euler (and its divergence)
        (
            "euler undamped",
            series(&[("c", 0.0)], step, Method::Euler, 1e-3, None),
        ),
        // dt above the fixed-step limits, and the divergence
        (
            "euler above limit",
            series(&[], step, Method::Euler, 0.01, None),
        ),
        ("rk4 above limit", series(&[], step, Method::Rk4, 0.1, None)),
        // a force limit reached: the exact run re-solved with rk45
        (
            "force limit",
            series(
                &[],
                bump,
                Method::Exact,
                1e-3,
                Some("pid:output=travel,kd=1400,umax=50"),
            ),
        ),
        // a PID fed through by its own force
        (
            "feed-through",
            series(
                &[],
                bump,
                Method::Rk4,
                1e-3,
                Some("pid:output=body_accel,kp=1,umax=none"),
            ),
        ),
    ];
    cases
        .into_iter()
        .map(|(what, s)| (what, s.warnings))
        .collect()
}

/// (what, the kinds of its warnings, their text): the texts of 15b9a86, word for word.
#[allow(clippy::type_complexity)]
const PINNED: &[(&str, &[&str], &[&str])] = &[
        (
            "euler undamped",
            &["EulerUndamped"],
            &[
                "no time step is stable for an undamped mode (λ = ±58.75j 1/s, 9.35 Hz): Euler multiplies its amplitude by √(1 + h²ω²) > 1 at every step, so any motion of it grows without bound",
            ],
        ),
        (
            "euler above limit",
            &["AboveStabilityLimit", "Diverged"],
            &[
                "dt = 0.01 s is above the euler stability limit 0.00505 s: the numerical solution grows without bound",
                "the euler solution diverged at t = 1.65 s (|x| > 1e6); the samples stop there",
            ],
        ),
        (
            "rk4 above limit",
            &["AboveStabilityLimit", "Diverged"],
            &[
                "dt = 0.1 s is above the rk4 stability limit 0.0508 s: the numerical solution grows without bound",
                "the rk4 solution diverged at t = 0.4 s (|x| > 1e6); the samples stop there",
            ],
        ),
        (
            "force limit",
            &["ForceLimit"],
            &[
                "actuator 'u' reaches its force limit 50 N at t = 0.507 s; the exact solver is linear and cannot clamp the force, so this run uses rk45 on the saturated closed loop",
            ],
        ),
        (
            "feed-through",
            &["Controller"],
            &[
                "the PID output depends directly on the actuator force (feed-through 0.003448); the algebraic loop is solved exactly",
            ],
        ),
];

/// The kind of a warning, by name.
fn kind(w: &Warning) -> &'static str {
    match w {
        Warning::EulerUndamped { .. } => "EulerUndamped",
        Warning::AboveStabilityLimit { .. } => "AboveStabilityLimit",
        Warning::Diverged { .. } => "Diverged",
        Warning::ForceLimit(_) => "ForceLimit",
        Warning::Controller(_) => "Controller",
        Warning::Run { .. } => "Run",
        Warning::RunFailed { .. } => "RunFailed",
        _ => "?",
    }
}

#[test]
fn each_warning_kind_keeps_its_text_and_its_json_string() {
    let runs = runs();
    assert_eq!(runs.len(), PINNED.len());
    for ((what, warnings), (pinned, kinds, texts)) in runs.iter().zip(PINNED) {
        assert_eq!(what, pinned);
        let got: Vec<&str> = warnings.iter().map(kind).collect();
        assert_eq!(&got, kinds, "{what}: kinds");
        let text: Vec<String> = warnings.iter().map(ToString::to_string).collect();
        assert_eq!(&text, texts, "{what}: text");
        // the JSON `warnings` array is these strings
        let json = serde_json::to_value(warnings).expect("json");
        assert_eq!(json, serde_json::json!(texts), "{what}: json");
    }
}

/// An overlaid run's warning carries its label; a failed overlay says why.
#[test]
fn a_run_s_label_comes_first() {
    let inner = Warning::Diverged {
        method: Method::Euler,
        t: 1.65,
    };
    let w = Warning::Run {
        label: "pid".into(),
        warning: Box::new(inner),
    };
    assert_eq!(
        w.to_string(),
        "pid: the euler solution diverged at t = 1.65 s (|x| > 1e6); the samples stop there"
    );
    let f = Warning::RunFailed {
        label: "lqr".into(),
        why: "the closed loop is unstable".into(),
    };
    assert_eq!(f.to_string(), "lqr: the closed loop is unstable");
}
