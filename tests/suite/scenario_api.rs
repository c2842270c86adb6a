//! The typed scenario API: controllers edited by key (no text rewriting by callers), their
//! canonical text reads back to the same controller, a slider is the core's one slider type,
//! and a run records the method that produced its samples.

use proptest::prelude::*;
use std::sync::Arc;
use suspension_lab::catalog::Catalog;
use suspension_lab::control::{Controller, ControllerSpec, ForceLimit};
use suspension_lab::experiment::{Experiment, Kind, Outcome, Simulation};
use suspension_lab::model::Model;
use suspension_lab::road::RoadSpec;
use suspension_lab::scenario::{Compute, Scenario, Slider, SliderTarget};
use suspension_lab::solve::Method;

fn quarter_car() -> Arc<Model> {
    Catalog::builtin()
        .expect("built-in models load")
        .get("quarter-car")
        .expect("quarter-car ships")
}

fn parse(text: &str) -> ControllerSpec {
    ControllerSpec::parse(text).expect("valid controller")
}

#[test]
fn canonical_text_reads_back_to_the_same_controller() {
    for text in [
        "pid:output=travel,kd=1400",
        "pid:output=body,actuator=u,kp=20000,ki=20000,kd=0,tf=0.002,umax=3000",
        "pid:output=travel,kp=0.01,umax=none",
        "lqr:weights=travel:1000;body_velocity:1000,r=0.03",
        "lqr:weights=travel:1e5,r=u:0.5,umax=2500",
    ] {
        let spec = parse(text);
        let again = parse(&spec.to_string());
        assert_eq!(again.controller, spec.controller, "{text} -> {spec}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    #[test]
    fn any_pid_round_trips(kp in -1e6f64..1e6, ki in 0.0f64..1e5, kd in 1e-3f64..1e5, tf in 1e-5f64..1.0) {
        let spec = parse(&format!("pid:output=travel,kp={kp},ki={ki},kd={kd},tf={tf}"));
        prop_assert_eq!(parse(&spec.to_string()).controller, spec.controller);
    }
}

#[test]
fn set_gain_changes_the_typed_gain_and_the_text_as_written() {
    let mut spec = parse("pid:output=travel,actuator=u,kp=0,ki=0,kd=1400,tf=0.001");
    spec.set_gain("kd", 2000.0).expect("kd is a PID gain");
    let Controller::Pid(p) = &spec.controller else {
        panic!("a pid")
    };
    assert_eq!(p.kd, 2000.0);
    assert_eq!(
        spec.text,
        "pid:output=travel,actuator=u,kp=0,ki=0,kd=2000,tf=0.001"
    );
    assert_eq!(spec.gain("kd"), Some(2000.0));
    spec.set_gain("umax", 3000.0).expect("umax is a key");
    let Controller::Pid(p) = &spec.controller else {
        panic!("a pid")
    };
    assert_eq!(p.umax, ForceLimit::Value(3000.0));
    // the same checks as the parser: all gains 0 is an error, and the spec is unchanged
    let before = spec.clone();
    let err = spec.set_gain("kd", 0.0).expect_err("all gains 0");
    assert!(err.to_string().contains("all gains are 0"), "{err}");
    assert_eq!(
        spec, before,
        "a refused value leaves the controller as it was"
    );
    assert!(
        spec.set_gain("weights", 1.0).is_err(),
        "not a numeric key of a pid"
    );
    let mut lqr = parse("lqr:weights=travel:1000,r=0.03");
    lqr.set_gain("r", 0.001).expect("r is an LQR key");
    assert_eq!(lqr.gain("r"), Some(0.001));
    assert!(lqr.set_gain("kd", 1.0).is_err());
}

fn slider(target: SliderTarget, value: f64) -> Slider {
    Slider {
        target,
        label: "s".into(),
        unit: String::new(),
        min: 0.0,
        max: 2.0 * value,
        step: value / 100.0,
        value,
    }
}

#[test]
fn sliders_set_a_parameter_the_time_step_and_a_gain() {
    let m = quarter_car();
    let sim = Simulation {
        roads: vec![RoadSpec::parse("step:height=0.05").expect("road")],
        outputs: vec!["body".into()],
        ..Default::default()
    };
    let sc = Scenario::new(
        Compute::Simulate,
        "t".into(),
        m.clone(),
        m.defaults(),
        sim,
        vec![Method::Exact],
        vec![parse("pid:output=travel,kd=1400")],
        Default::default(),
        vec![
            slider(SliderTarget::Param("c".into()), 1000.0),
            slider(SliderTarget::Dt, 1e-3),
            slider(SliderTarget::Gain("kd".into()), 1400.0),
        ],
    )
    .expect("builds");
    let moved = sc.with_values(&[1500.0, 2e-3, 700.0]).expect("applies");
    let c = m.param_index("c").expect("quarter car has c");
    assert_eq!(moved.params[c], 1500.0);
    assert_eq!(moved.simulation.dt, 2e-3);
    assert_eq!(moved.controllers[0].gain("kd"), Some(700.0));
    let exps = moved.experiments();
    let labels: Vec<&str> = exps.iter().map(|(l, _)| l.as_str()).collect();
    assert_eq!(labels, ["passive", "pid"]);
    // an unknown parameter is an error when the scenario is built, not on a slider move
    let bad = Scenario::new(
        Compute::Modes,
        "t".into(),
        m.clone(),
        m.defaults(),
        Simulation::default(),
        vec![Method::Exact],
        vec![],
        Default::default(),
        vec![slider(SliderTarget::Param("nope".into()), 1.0)],
    );
    assert!(bad.is_err());
}

#[test]
fn a_saturated_exact_run_records_that_rk45_made_the_samples() {
    let m = quarter_car();
    let run = |controller: &str| {
        let sim = Simulation {
            roads: vec![RoadSpec::parse("step:height=0.05").expect("road")],
            method: Method::Exact,
            t_end: 1.0,
            controller: Some(parse(controller)),
            ..Default::default()
        };
        let mut e = Experiment::new(m.clone(), Kind::Simulate(sim));
        match e.run().expect("runs") {
            Outcome::Series(s) => s,
            other => panic!("a series, got {other:?}"),
        }
    };
    // 0.05 m of travel at kp = 1e5 N/m asks ~5 kN; a 10 N limit is reached at once
    let s = run("pid:output=travel,kp=100000,umax=10");
    assert_eq!((s.method, s.method_used), (Method::Exact, Method::Rk45));
    let s = run("pid:output=travel,kd=1400,umax=none");
    assert_eq!(s.method_used, Method::Exact);
}
