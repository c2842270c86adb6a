//! The exact solve of a linear PID/LQR loop in modal form (issue 11): `Experiment` solves the
//! selected outputs and the commanded forces through `ClosedLoop::output_rows` and
//! `solve::exact_outputs`; the reference is the matrix-exponential recursion on the augmented
//! state (`solve::Exact`), then `plant_trajectory` and `Y = C X + D W`, the path the lab took
//! before. The two must agree to 1e-9 of each output's peak.

use nalgebra::DVector;
use std::sync::Arc;
use suspension_lab::catalog::Catalog;
use suspension_lab::control::{self, ControllerSpec};
use suspension_lab::experiment::{Experiment, Kind, Outcome, Series, Simulation};
use suspension_lab::lti::{ModalForm, StateSpace};
use suspension_lab::mechanics;
use suspension_lab::model::Model;
use suspension_lab::road::{RoadSet, RoadSpec};
use suspension_lab::solve::{self, Method, Solver, WithJumps};

fn builtin(id: &str) -> Arc<Model> {
    Catalog::builtin().expect("catalog").get(id).expect("model")
}

const ROAD: &str = "bump:height=0.05,length=0.5,speed=10,at=0.5";

fn lab_run(model: &Arc<Model>, controller: &str, road: &str) -> Series {
    let sim = Simulation {
        roads: vec![RoadSpec::parse(road).expect("road")],
        method: Method::Exact,
        t_end: 2.0,
        controller: Some(ControllerSpec::parse(controller).expect("controller")),
        ..Default::default()
    };
    match Experiment::new(model.clone(), Kind::Simulate(sim))
        .run()
        .expect("runs")
    {
        Outcome::Series(s) => s,
        other => panic!("a series, got {other:?}"),
    }
}

/// Worst `|lab − reference| / peak` over the outputs (peak: the largest among the outputs of
/// the same unit) and over the forces (each its own peak), and whether the
/// loop's modal basis is trusted (so that the lab took the modal path).
fn compare(id: &str, controller: &str, road: &str) -> (f64, f64, bool) {
    let model = builtin(id);
    let s = lab_run(&model, controller, road);
    assert_eq!(s.method_used, Method::Exact, "{id} {controller}");
    let mech = mechanics::assemble(&model, &model.defaults()).expect("assemble");
    let ss = StateSpace::from_mechanics(&mech).expect("state space");
    let set = RoadSet::new(
        &[RoadSpec::parse(road).expect("road")],
        &ss.inputs[..ss.n_road],
        &mech.road_x,
        &mech.road_y,
    )
    .expect("roads");
    let nr = ss.n_road;
    let jumps = set.jumps();
    let input = move |t: f64, w: &mut DVector<f64>| {
        let mut buf = vec![0.0; nr];
        set.eval(t, &mut buf);
        w.fill(0.0);
        for i in 0..nr {
            w[i] = buf[i];
        }
    };
    let spec = ControllerSpec::parse(controller).expect("controller");
    let cl = control::closed_loop(&mech, &ss, &spec, &input).expect("loop");
    let trusted = ModalForm::new(&cl.a_closed).expect("modal").trusted();
    let sys = WithJumps {
        sys: cl.dynamics(),
        jumps,
    };
    let x0 = cl.x0(&DVector::zeros(ss.n_states()));
    let tr = solve::Exact.solve(&sys, &x0, 1e-3, 2.0).expect("exact");
    let forces = cl.forces(&tr);
    let tr = cl.plant_trajectory(tr);
    let y = &ss.c * &tr.x + &ss.d * &tr.w;
    assert_eq!(s.t, tr.t);
    let peak = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let rel = |a: &[f64], b: &[f64], scale: f64| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs() / scale.max(1e-300))
            .fold(0.0, f64::max)
    };
    // an output the symmetric road does not excite (the full car's roll) is round-off in
    // both: each output is measured against the largest peak among the outputs of its unit
    let unit_peak = |unit: &str| {
        s.outputs
            .iter()
            .filter(|o| o.1 == unit)
            .map(|o| peak(&o.2))
            .fold(0.0, f64::max)
    };
    let mut worst_y = 0.0f64;
    for (i, (name, unit, v)) in s.outputs.iter().enumerate() {
        assert_eq!(&ss.outputs[i], name);
        let r: Vec<f64> = y.row(i).iter().copied().collect();
        worst_y = worst_y.max(rel(v, &r, unit_peak(unit)));
    }
    let mut worst_f = 0.0f64;
    assert_eq!(s.forces.len(), forces.len());
    for ((na, a), (nb, b)) in s.forces.iter().zip(&forces) {
        assert_eq!(na, nb);
        worst_f = worst_f.max(rel(a, b, peak(b)));
    }
    (worst_y, worst_f, trusted)
}

#[test]
fn pid_and_lqr_loops_match_the_matrix_exponential_recursion() {
    for (id, c) in [
        (
            "quarter-car",
            "pid:output=travel,kp=2000,ki=20000,kd=300,umax=none",
        ),
        ("quarter-car", "pid:output=travel,kp=0,ki=0,kd=1500"),
        (
            "quarter-car",
            "lqr:weights=travel:1000;body_velocity:1000;tire_deflection:1000;wheel_velocity:1000,r=0.03,umax=none",
        ),
        (
            "full-car",
            "lqr:weights=fr_travel:100;fl_travel:100;rr_travel:100;rl_travel:100,r=1e-7,umax=none",
        ),
    ] {
        let (ey, ef, trusted) = compare(id, c, ROAD);
        assert!(ey <= 1e-9, "{id} {c}: outputs off by {ey:e}");
        assert!(ef <= 1e-9, "{id} {c}: forces off by {ef:e}");
        // the quarter car's loops have well separated modes: the modal path ran
        if id == "quarter-car" {
            assert!(trusted, "{id} {c}: modal basis trusted");
        }
    }
}

/// A step at 0.5 s, and a force limit the linear loop stays inside: the modal path runs and
/// the forces it reports are the commanded ones.
#[test]
fn a_limit_not_reached_keeps_the_exact_method() {
    let (ey, ef, _) = compare(
        "quarter-car",
        "pid:output=travel,kd=1400,umax=100000",
        "step:height=0.05,at=0.5",
    );
    assert!(ey <= 1e-9 && ef <= 1e-9, "{ey:e} {ef:e}");
}
