//! Where the linear model stops being true (issue 21): a linear run says when a tyre's linear
//! contact force goes below 0 (it would have to pull the road) and when the suspension passes
//! a stop's gap, and says nothing otherwise; a controlled run reports its actuator's mean
//! power `mean |F·v|`.
//!
//! Provenance of the lift-off reference (quarter car of models/quarter-car.toml: ms 290 kg,
//! mu 60 kg, k 16812 N/m, c 1000 N s/m, kt 190000 N/m, g 9.81 m/s², static tyre load
//! (ms + mu)·g = 3433.5 N; the cosine bump h·(1 − cos(2π(t − 0.5)/0.05))/2 of 0.5 m at
//! 10 m/s from t = 0.5 s): SciPy 1.17.1 `solve_ivp` outside the lab, DOP853 and Radau at
//! rtol 1e-12, atol 1e-14, split at the bump's ends, with the event
//! N(t) = 3433.5 − kt·(z_w − r) = 0 and the minimum of N on a 1 µs grid over 0.5 .. 0.7 s:
//! - h = 0.05 m: N < 0 on [0.5391174520180, 0.5725059512536] and
//!   [0.6532882960015, 0.6658343593536] s (DOP853 and Radau agree to 2e-14 s), min N =
//!   −5726.32783 N (they agree to 4e-10 N);
//! - h = 0.01 m: no crossing, min N = +1601.534 N.
//!
//! The script:
//! ```text
//! def f(t, x): zb, zw, vb, vw = x; fs = k*(zb-zw) + c*(vb-vw)
//!              return [vb, vw, -fs/ms, (fs - kt*(zw - r(t)))/mu]
//! solve_ivp(f, (a, b), x0, method=m, rtol=1e-12, atol=1e-14, dense_output=True,
//!           events=lambda t, x: (ms+mu)*g - kt*(x[1] - r(t)))   # over [0,.5], [.5,.55], [.55,T]
//! ```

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

fn run(road: &str, dt: f64, t_end: f64, controller: Option<&str>) -> Series {
    let mut e = Experiment::new(
        builtin("quarter-car"),
        Kind::Simulate(Simulation {
            roads: vec![RoadSpec::parse(road).expect("road")],
            method: Method::Exact,
            dt,
            t_end,
            controller: controller.map(|c| ControllerSpec::parse(c).expect("controller")),
            ..Default::default()
        }),
    );
    match e.run().expect("runs") {
        Outcome::Series(s) => s,
        other => panic!("{other:?}"),
    }
}

/// The command line in process: (exit code, stdout, stderr).
fn cli_run(args: &[&str]) -> (i32, String, String) {
    use clap::Parser;
    let cli = suspension_lab::cli::Cli::try_parse_from(
        std::iter::once("suspension-lab").chain(args.iter().copied()),
    )
    .expect("arguments");
    let catalog = Catalog::builtin().expect("catalog");
    let (mut out, mut err) = (Vec::new(), Vec::new());
    let code = suspension_lab::cli::run_command(
        cli.command.as_ref().expect("a command"),
        &catalog,
        &mut out,
        &mut err,
    );
    (
        code,
        String::from_utf8(out).expect("utf-8"),
        String::from_utf8(err).expect("utf-8"),
    )
}

const BUMP_5CM: &str = "bump:height=0.05,length=0.5,speed=10,at=0.5";
const BUMP_1CM: &str = "bump:height=0.01,length=0.5,speed=10,at=0.5";

/// The 5 cm bump at 10 m/s lifts the linear tyre twice (SciPy, module docs). Sampled at
/// 0.1 ms, the crossings interpolated linearly: error ≈ h²|N''|/(8|N'|) ≈ 3e-8 s; the sampled
/// minimum misses the true one by at most h²|N''|/8 ≈ 0.02 N.
#[test]
fn the_5cm_bump_warns_with_the_scipy_lift_off() {
    let s = run(BUMP_5CM, 1e-4, 1.0, None);
    let lift: Vec<&Warning> = s
        .warnings
        .iter()
        .filter(|w| matches!(w, Warning::LiftOff { .. }))
        .collect();
    assert_eq!(lift.len(), 1, "{:?}", s.warnings);
    let Warning::LiftOff {
        tyre,
        t,
        duration,
        times,
        total,
        min_force,
    } = lift[0]
    else {
        unreachable!()
    };
    let (a0, a1, b0, b1) = (
        0.539_117_452_018_0,
        0.572_505_951_253_6,
        0.653_288_296_001_5,
        0.665_834_359_353_6,
    );
    assert_eq!(tyre, "tyre");
    assert_eq!(*times, 2);
    assert!((t - a0).abs() < 1e-6, "t {t}");
    assert!((duration - (a1 - a0)).abs() < 2e-6, "duration {duration}");
    assert!((total - (a1 - a0 + b1 - b0)).abs() < 4e-6, "total {total}");
    assert!(
        (min_force - -5_726.327_83).abs() < 0.1,
        "min contact {min_force}"
    );
    let text = lift[0].to_string();
    assert_eq!(
        text,
        "tyre 'tyre' would lift off at t = 0.5391 s for 33.4 ms (2 times, 45.9 ms in all; contact force down to -5726 N): the linear model is not valid here; try --physics nonlinear"
    );
    // the outputs asked for are the model's, no more (the validity rows are the plan's)
    assert_eq!(s.outputs.len(), 7);
    assert_eq!(s.final_values.len(), 7);
}

/// A 1 cm bump keeps the tyre on the road (min contact +1601.5 N): no warning at all.
#[test]
fn the_1cm_bump_does_not_warn() {
    let s = run(BUMP_1CM, 1e-3, 2.0, None);
    assert!(s.warnings.is_empty(), "{:?}", s.warnings);
}

/// The warning reaches the command line's JSON `warnings`, and nothing is said of a 1 cm bump.
#[test]
fn the_warning_reaches_json_and_stderr() {
    let (code, out, err) = cli_run(&[
        "simulate",
        "quarter-car",
        "--road",
        BUMP_5CM,
        "--t-end",
        "1",
        "--output",
        "body",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    let w = v["warnings"][0].as_str().expect("a warning");
    assert!(
        w.starts_with("tyre 'tyre' would lift off at t = 0.539"),
        "{w}"
    );
    assert!(err.contains("warning: tyre 'tyre' would lift off"), "{err}");
    assert_eq!(v["physics"], "linear");
    assert_eq!(v["nonlinear_events"], serde_json::json!([]));
    let (code, out, err) = cli_run(&[
        "simulate",
        "quarter-car",
        "--road",
        BUMP_1CM,
        "--t-end",
        "1",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(err, "");
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    assert!(v.get("warnings").is_none(), "{}", v["warnings"]);
}

/// Hand values: contact 1, −1, −1, 1 N at t = 0, 1, 2, 3 s crosses 0 at 0.5 and 2.5 s.
#[test]
fn lift_off_stretches_by_linear_interpolation() {
    let t = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0];
    let w = Warning::lift_off("front", &t, &[1.0, -1.0, -1.0, 1.0, 3.0, -1.0]);
    assert_eq!(
        w,
        Some(Warning::LiftOff {
            tyre: "front".into(),
            t: 0.5,
            duration: 2.0,
            times: 2,
            // the second stretch: from 4.75 s (3 → −1) to the end, 5 s
            total: 2.25,
            min_force: -1.0,
        })
    );
    assert_eq!(Warning::lift_off("front", &t, &[0.0; 6]), None);
    assert_eq!(Warning::lift_off("front", &[], &[]), None);
    // a run that starts below 0 starts its stretch at t[0]
    let w = Warning::lift_off("r", &[0.0, 1.0], &[-2.0, 2.0]).expect("warns");
    assert!(matches!(w, Warning::LiftOff { t, duration, .. } if t == 0.0 && duration == 0.5));
}

/// Hand values: a deflection that reaches −0.137 m at 2 s against an 80 mm compression gap
/// passes it by 57 mm; a rebound gap of 0.1 m passed by 0.02 m at 4 s.
#[test]
fn stops_passed_by_the_deepest_penetration() {
    let t = [0.0, 1.0, 2.0, 3.0, 4.0];
    let d = [0.0, -0.1, -0.137, 0.05, 0.12];
    let w = Warning::stops_passed("front_stop", &t, &d, 0.08, Some(0.1));
    assert_eq!(w.len(), 2);
    let Warning::StopPassed {
        compression,
        by,
        t: at,
        ..
    } = &w[0]
    else {
        panic!("{w:?}")
    };
    assert!(*compression && (by - 0.057).abs() < 1e-12 && *at == 2.0);
    assert_eq!(
        w[0].to_string(),
        "stop 'front_stop': the suspension passes its compression gap (80 mm) by 57 mm at t = 2 s: the linear model has no stops; try --physics nonlinear"
    );
    assert!(w[1].to_string().starts_with(
        "stop 'front_stop': the suspension passes its rebound gap (100 mm) by 20 mm at t = 4 s"
    ));
    // within both gaps: nothing
    assert!(
        Warning::stops_passed("s", &t, &[0.0, -0.07, 0.05, 0.0, 0.0], 0.08, Some(0.1)).is_empty()
    );
    // no rebound gap: only compression counts
    assert!(Warning::stops_passed("s", &t, &[0.0, 0.5, 0.0, 0.0, 0.0], 0.08, None).is_empty());
}

/// A controlled linear run's power: `mean |u·(v_body − v_wheel)|` (B_u = [1, −1] on the
/// quarter car, so the force works at the suspension's relative velocity), recomputed here
/// from the run's own velocity outputs `v(body)`, `v(wheel)` (the model's output rows, not
/// the plan's `B_uᵀ q̇`).
#[test]
fn a_controlled_run_reports_its_actuator_power() {
    let s = run(
        BUMP_1CM,
        1e-3,
        2.0,
        Some("pid:output=body_velocity,kp=3000"),
    );
    let (name, p) = s.power.first().expect("a power");
    assert_eq!(name, "u");
    let u = &s.forces[0].1;
    let vb = s.output("body_velocity").expect("vb");
    let vw = s.output("wheel_velocity").expect("vw");
    let want = u
        .iter()
        .zip(vb.iter().zip(vw))
        .map(|(u, (b, w))| (u * (b - w)).abs())
        .sum::<f64>()
        / u.len() as f64;
    assert!(want > 0.1, "{want}");
    assert!(((p - want) / want).abs() < 1e-9, "{p} vs {want}");
    // passive: no power
    assert!(run(BUMP_1CM, 1e-3, 2.0, None).power.is_empty());
}

/// The issue's bump stop: a 0.1 m step drives the linear quarter car's suspension 136.734 mm
/// into compression at t = 0.05151 s (SciPy 1.17.1 `solve_ivp`, DOP853 and Radau at rtol
/// 1e-12, atol 1e-14, the minimum of z_b − z_w on a 1 µs grid: −0.1367342565357 m, both),
/// so a stop with an 80 mm compression gap is passed by 56.734 mm. The stop is added to the
/// assembled laws (the shipped quarter car has none); sampled at 0.1 ms the deepest sample
/// misses the peak by at most |d''|h²/8 ≈ 5e-7 m and its time by h/2.
#[test]
fn a_stop_passed_by_the_0_1m_step_warns_by_how_much() {
    use suspension_lab::cancel::Token;
    use suspension_lab::mechanics::nonlinear::StopLaw;
    let model = builtin("quarter-car");
    let mut mech =
        suspension_lab::mechanics::assemble(&model, &model.defaults()).expect("assembles");
    let stop = |gap: f64| StopLaw {
        id: "bump_stop".into(),
        // T_body − T_wheel: the deflection body − wheel (negative in compression)
        t: nalgebra::DVector::from_vec(vec![1.0, -1.0]),
        compression_gap: gap,
        rebound_gap: Some(0.08),
        k: 1e5,
        c: 0.0,
    };
    let sim = Simulation {
        roads: vec![RoadSpec::parse("step:height=0.1").expect("road")],
        method: Method::Exact,
        dt: 1e-4,
        t_end: 1.0,
        outputs: vec!["body".into()],
        ..Default::default()
    };
    mech.nonlinear.stops.push(stop(0.08));
    let mut e = Experiment::new(model.clone(), Kind::Simulate(sim.clone()));
    let s = e
        .simulate_linear_mechanics(&mech, &sim, &Token::never())
        .expect("runs");
    let passed: Vec<&Warning> = s
        .warnings
        .iter()
        .filter(|w| matches!(w, Warning::StopPassed { .. }))
        .collect();
    assert_eq!(passed.len(), 1, "{:?}", s.warnings);
    let Warning::StopPassed {
        stop: id,
        compression,
        gap,
        by,
        t,
    } = passed[0]
    else {
        unreachable!()
    };
    assert_eq!(id, "bump_stop");
    assert!(*compression && *gap == 0.08);
    assert!((by - (0.136_734_256_535_7 - 0.08)).abs() < 1e-6, "by {by}");
    assert!((t - 0.05151).abs() <= 5e-5 + 1e-9, "t {t}");
    assert!(
        passed[0]
            .to_string()
            .starts_with("stop 'bump_stop': the suspension passes its compression gap (80 mm) by 56.7 mm at t = 0.0515"),
        "{}",
        passed[0]
    );
    // a 150 mm gap is not reached (and the rebound side never passes 80 mm): no stop warning
    mech.nonlinear.stops[0] = stop(0.15);
    let s = e
        .simulate_linear_mechanics(&mech, &sim, &Token::never())
        .expect("runs");
    assert!(
        !s.warnings
            .iter()
            .any(|w| matches!(w, Warning::StopPassed { .. })),
        "{:?}",
        s.warnings
    );
}

/// `modes`, `bode` and `lqr` say they use the linearisation only for a model with nonlinear
/// elements: the shipped half car has none (tyres that can lift off do not count: the
/// linearisation keeps them in contact); with a stop added it has one; the shipped quarter
/// car's damper has a semi-active range (c_min, c_max), so its modes say so.
#[test]
fn the_linearisation_note_only_for_nonlinear_elements() {
    use suspension_lab::mechanics::nonlinear::StopLaw;
    let model = builtin("half-car");
    let mut mech =
        suspension_lab::mechanics::assemble(&model, &model.defaults()).expect("assembles");
    assert_eq!(Warning::linearisation(&mech.nonlinear, "modes"), None);
    let n = mech.dofs.len();
    mech.nonlinear.stops.push(StopLaw {
        id: "bump_stop".into(),
        t: nalgebra::DVector::from_element(n, 0.0),
        compression_gap: 0.08,
        rebound_gap: None,
        k: 1e5,
        c: 0.0,
    });
    let text = "modes: computed on the linearisation of this model's nonlinear elements (the scalar k and c, stops open, tyres in contact)";
    let note = Warning::linearisation(&mech.nonlinear, "modes").expect("a note");
    assert_eq!(note.to_string(), text);
    // the command line: nothing on the half car, the note once on the quarter car
    let (code, out, err) = cli_run(&["modes", "half-car", "--json"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(err, "");
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    assert!(v.get("warnings").is_none());
    let (code, out, err) = cli_run(&["modes", "quarter-car", "--json"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(err, format!("note: {text}\n"));
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    assert_eq!(v["warnings"], serde_json::json!([text]));
    for cmd in [
        &["bode", "quarter-car", "--json"][..],
        &[
            "lqr",
            "quarter-car",
            "--weight",
            "travel=1000",
            "--r",
            "1e-4",
            "--json",
        ][..],
    ] {
        let (code, out, err) = cli_run(cmd);
        assert_eq!(code, 0, "{err}");
        assert_eq!(err.matches("note: ").count(), 1, "{err}");
        let v: serde_json::Value = serde_json::from_str(&out).expect("json");
        let w = v["warnings"][0].as_str().expect("the note");
        assert!(
            w.starts_with(&format!("{}: computed on the linearisation", cmd[0])),
            "{w}"
        );
    }
}
