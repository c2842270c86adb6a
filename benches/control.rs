//! Benchmarks of `control`: LQR re-design for the 14-state full car with 4 actuators (what a
//! slider move on an LQR weight costs), and 5 s closed-loop step simulations of the quarter
//! car with a PID and with an LQR (exact solver, 1 kHz samples).

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use suspension_lab::catalog::Catalog;
use suspension_lab::control::{self, Controller, ControllerSpec};
use suspension_lab::experiment::{Experiment, Kind, Simulation};
use suspension_lab::lti::StateSpace;
use suspension_lab::mechanics;
use suspension_lab::road::RoadSpec;

fn benches(c: &mut Criterion) {
    let cat = Catalog::builtin().expect("built-in models");
    let full = cat.get("full-car").expect("full-car");
    let mech = mechanics::assemble(&full, &full.defaults()).expect("assemble");
    let ss = StateSpace::from_mechanics(&mech).expect("ss");
    let spec = ControllerSpec::parse(
        "lqr:weights=body_accel:1;fr_travel:100;fl_travel:100;rr_travel:100;rl_travel:100;pitch:100;roll:100,r=1.1e-7",
    )
    .expect("spec");
    let Controller::Lqr(l) = &spec.controller else {
        panic!("lqr spec")
    };
    c.bench_function("lqr_design_full_car_14_states_4_actuators", |b| {
        b.iter(|| {
            black_box(
                control::lqr(
                    black_box(&ss),
                    l,
                    "full-car",
                    &suspension_lab::cancel::Token::never(),
                )
                .expect("design")
                .riccati_residual,
            )
        })
    });
    let quarter = cat.get("quarter-car").expect("quarter-car");
    for (name, ctrl) in [
        ("pid_step_quarter_car_5s", "pid:output=travel,kp=20000,ki=1000,kd=1500,umax=none"),
        (
            "lqr_step_quarter_car_5s",
            "lqr:weights=travel:1000;body_velocity:1000;tire_deflection:1000;wheel_velocity:1000,r=0.03",
        ),
    ] {
        let sim = Simulation {
            roads: vec![RoadSpec::parse("step:height=0.05,at=1").expect("road")],
            controller: Some(ControllerSpec::parse(ctrl).expect("controller")),
            ..Simulation::default()
        };
        let mut e = Experiment::new(quarter.clone(), Kind::Simulate(sim));
        c.bench_function(name, |b| b.iter(|| black_box(e.run().expect("runs"))));
    }
}

criterion_group!(control_benches, benches);
criterion_main!(control_benches);
