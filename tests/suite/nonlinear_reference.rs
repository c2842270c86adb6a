//! The lab's nonlinear physics against independent SciPy references (issue 21).
//!
//! Provenance: tests/reference/nonlinear/CASE.json, written by
//! `python3 scripts/nonlinear_reference.py` (numpy 2.4 / scipy 1.17): each case's equations
//! written from Newton's law on each body (gravity and the static preloads explicit), integrated
//! by `solve_ivp` with DOP853 (stored) and Radau (the check; each file records their largest
//! difference, ≤ 2e-11 m) at rtol 1e-11, atol 1e-13, with a terminal event at every contact,
//! stop and kink (no step straddles one). The script checks its quarter car against the exact
//! linear step response of tests/reference/values.md first (2e-15 m).
//!
//! Each test runs the lab on the same model file (tests/models/nonlinear/), road and controller
//! in nonlinear physics (rk45) and asks: every sample within 1e-6 m (rad for pitch) of the
//! reference, the same tyre and stop events in the same order, each within 1e-6 s. The tests
//! read the JSON; they never run Python. Measured (rk45 at the lab's nonlinear rtol 1e-9):
//! samples within 1.1e-10 m, event times within 9.5e-11 s (`-- --nocapture` prints them); at
//! rtol 1e-7 the groundhook case misses by 2.7e-6 m, and a solver whose stages cross a switch
//! within the step reported its events up to 5e-5 s late: both fail here.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use suspension_lab::control::semi_active::{SemiActiveLaw, SemiActiveSpec};
use suspension_lab::control::{Controller, ControllerSpec};
use suspension_lab::experiment::{Experiment, Kind, Outcome, Physics, Series, Simulation};
use suspension_lab::model::Model;
use suspension_lab::road::RoadSpec;
use suspension_lab::solve::Method;

/// Largest difference from the reference on the samples, m.
const TOL_SAMPLE: f64 = 1e-6;
/// Largest difference of an event time, s.
const TOL_EVENT: f64 = 1e-6;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// One reference case as the script wrote it.
struct Reference {
    case: String,
    model: String,
    road: String,
    controller: Option<String>,
    dt: f64,
    t_end: f64,
    outputs: Vec<(String, Vec<f64>)>,
    events: Vec<(f64, String, String)>,
    radau_diff: f64,
}

fn load(case: &str) -> Reference {
    let path = root()
        .join("tests/reference/nonlinear")
        .join(format!("{case}.json"));
    let text = std::fs::read_to_string(&path).unwrap();
    let v: Value = serde_json::from_str(&text).unwrap();
    let s = |k: &str| v[k].as_str().unwrap().to_string();
    let f = |k: &str| v[k].as_f64().unwrap();
    let outputs = v["outputs"]
        .as_object()
        .unwrap()
        .iter()
        .map(|(k, xs)| {
            let xs = xs.as_array().unwrap();
            (k.clone(), xs.iter().map(|x| x.as_f64().unwrap()).collect())
        })
        .collect();
    let events = v["events"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| {
            (
                e["t"].as_f64().unwrap(),
                e["element"].as_str().unwrap().to_string(),
                e["kind"].as_str().unwrap().to_string(),
            )
        })
        .collect();
    Reference {
        case: s("case"),
        model: s("model"),
        road: s("road"),
        controller: v["controller"].as_str().map(str::to_string),
        dt: f("dt"),
        t_end: f("t_end"),
        outputs,
        events,
        radau_diff: v["provenance"]["max_abs_diff_dop853_radau"]
            .as_f64()
            .unwrap(),
    }
}

/// `skyhook:damper=ID,c_sky=C` / `groundhook:damper=ID,c_gnd=C`, built here so that these
/// tests do not depend on the command-line parser.
fn semi_active(text: &str) -> ControllerSpec {
    let (kind, rest) = text.split_once(':').unwrap();
    let mut damper = String::new();
    let mut gain = f64::NAN;
    for kv in rest.split(',') {
        let (k, v) = kv.split_once('=').unwrap();
        match k {
            "damper" => damper = v.to_string(),
            "c_sky" | "c_gnd" => gain = v.parse().unwrap(),
            _ => panic!("unexpected key {k} in {text}"),
        }
    }
    let law = match kind {
        "skyhook" => SemiActiveLaw::Skyhook { c_sky: gain },
        "groundhook" => SemiActiveLaw::Groundhook { c_gnd: gain },
        _ => panic!("unexpected controller {text}"),
    };
    ControllerSpec {
        text: text.to_string(),
        controller: Controller::SemiActive(SemiActiveSpec { damper, law }),
    }
}

fn run(r: &Reference, physics: Physics) -> Series {
    let model = Arc::new(Model::load(&root().join(&r.model)).unwrap());
    let sim = Simulation {
        roads: vec![RoadSpec::parse(&r.road).unwrap()],
        outputs: r.outputs.iter().map(|(k, _)| k.clone()).collect(),
        method: Method::Rk45,
        dt: r.dt,
        t_end: r.t_end,
        controller: r.controller.as_deref().map(semi_active),
        physics,
        ..Default::default()
    };
    match Experiment::new(model, Kind::Simulate(sim)).run().unwrap() {
        Outcome::Series(s) => s,
        _ => unreachable!(),
    }
}

/// The largest difference of the lab's samples from the reference's, per output, with the
/// time where it occurs.
fn sample_errors(r: &Reference, s: &Series) -> Vec<(String, f64, f64)> {
    r.outputs
        .iter()
        .map(|(name, want)| {
            let got = s.output(name).unwrap();
            assert_eq!(got.len(), want.len(), "{}: {name}: sample count", r.case);
            let (i, e) = got
                .iter()
                .zip(want)
                .map(|(g, w)| (g - w).abs())
                .enumerate()
                .fold((0, 0.0), |b, (i, e)| if e > b.1 { (i, e) } else { b });
            (name.clone(), e, s.t[i])
        })
        .collect()
}

fn check_case(case: &str) {
    let r = load(case);
    let s = run(&r, Physics::Nonlinear);
    assert_eq!(s.physics, Physics::Nonlinear);
    let errors = sample_errors(&r, &s);
    let got: Vec<(f64, String, String)> = s
        .nonlinear_events
        .iter()
        .map(|e| (e.t, e.element.clone(), e.kind.name().to_string()))
        .collect();
    eprintln!("{case}: sample errors (output, max |lab - SciPy|, at t): {errors:?}");
    for (g, w) in got.iter().zip(&r.events) {
        eprintln!(
            "{case}: {} {} lab {:.9} s, SciPy {:.9} s, diff {:.3e} s",
            w.1,
            w.2,
            g.0,
            w.0,
            g.0 - w.0
        );
    }
    let kinds = |v: &[(f64, String, String)]| -> Vec<(String, String)> {
        v.iter().map(|e| (e.1.clone(), e.2.clone())).collect()
    };
    assert_eq!(
        kinds(&got),
        kinds(&r.events),
        "{case}: events (lab {got:?}, SciPy {:?})",
        r.events
    );
    for (g, w) in got.iter().zip(&r.events) {
        assert!(
            (g.0 - w.0).abs() <= TOL_EVENT,
            "{case}: {} {} at {} s, SciPy {} s",
            w.1,
            w.2,
            g.0,
            w.0
        );
    }
    for (name, e, t) in &errors {
        assert!(
            *e <= TOL_SAMPLE,
            "{case}: {name} differs from SciPy by {e:e} at t = {t} s (tolerance {TOL_SAMPLE:e})"
        );
    }
}

#[test]
fn quarter_car_lift_off_on_the_5_cm_bump() {
    check_case("quarter_car_lift_off");
}

#[test]
fn quarter_car_bump_stop_on_a_0_1_m_step() {
    check_case("quarter_car_bump_stop");
}

#[test]
fn quarter_car_asymmetric_damper_on_a_sine_road() {
    check_case("quarter_car_asymmetric_damper");
}

#[test]
fn quarter_car_clipped_skyhook_on_a_bump() {
    check_case("quarter_car_skyhook");
}

#[test]
fn quarter_car_clipped_groundhook_on_a_bump() {
    check_case("quarter_car_groundhook");
}

#[test]
fn half_car_front_stop_on_a_bump() {
    check_case("half_car_front_stop");
}

/// The references themselves: the shape the tests rely on, the DOP853–Radau agreement each
/// records, and the physics the cases are there to show (values read from the SciPy data, the
/// thresholds from issue 21's own measurements).
#[test]
fn references_are_complete_and_show_their_nonlinearity() {
    let cases = [
        "quarter_car_lift_off",
        "quarter_car_bump_stop",
        "quarter_car_asymmetric_damper",
        "quarter_car_skyhook",
        "quarter_car_groundhook",
        "half_car_front_stop",
    ];
    for case in cases {
        let r = load(case);
        assert_eq!(r.case, case);
        assert!(Path::new(&root().join(&r.model)).is_file(), "{}", r.model);
        let n = (r.t_end / r.dt).round() as usize + 1;
        for (name, xs) in &r.outputs {
            assert_eq!(xs.len(), n, "{case}: {name}");
            assert!(xs.iter().all(|x| x.is_finite()), "{case}: {name}");
        }
        assert!(
            r.radau_diff < 1e-9,
            "{case}: DOP853 vs Radau {}",
            r.radau_diff
        );
    }
    // lift-off on the 5 cm bump at 10 m/s: airborne 46–58 ms, body peak 16.6 mm (issue 21)
    let r = load("quarter_car_lift_off");
    let airborne = r.events[1].0 - r.events[0].0;
    assert!((0.046..=0.058).contains(&airborne), "airborne {airborne}");
    let peak = r.outputs[0].1.iter().cloned().fold(f64::MIN, f64::max);
    assert!((peak - 0.0166).abs() < 1e-4, "peak {peak}");
    // jacking: the asymmetric damper's body settles about a mean below the static position
    let r = load("quarter_car_asymmetric_damper");
    let body = &r.outputs[0].1;
    let last = &body[body.len() - 2001..];
    let mean = last.iter().sum::<f64>() / last.len() as f64;
    assert!(mean < -5e-3, "mean body over the last 2 s {mean}");
}

/// The references tell the physics apart: the linear model misses the lift-off reference by
/// far more than the tolerance (this is what a lab that ignored the tyre's lift-off would
/// fail with), and the case without any active nonlinearity would not.
#[test]
fn linear_physics_misses_the_lift_off_reference() {
    let r = load("quarter_car_lift_off");
    let s = run(&r, Physics::Linear);
    let errors = sample_errors(&r, &s);
    let worst = errors.iter().map(|e| e.1).fold(0.0, f64::max);
    eprintln!("linear vs the lift-off reference: {errors:?}");
    // the linear body peak is 8.8 mm, the reference's 16.6 mm
    assert!(worst > 5e-3, "linear misses by only {worst}");
}
