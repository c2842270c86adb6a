//! Cancellation (issue 20, item 2): an explicit `cancel::Token` reaches every long computation
//! (each time-integration method, the modal exact path, Bode, modes, the random road's
//! stationary state), a cancelled token gives `ExperimentError::Cancelled`, never a divergence,
//! and a token nobody cancels leaves every number as it was.
//!
//! The fingerprints pinned below are FNV-1a hashes of the bit patterns of every sample (time,
//! outputs, forces) or every Bode point and mode. Provenance: `fingerprint` of `run()` on each
//! of [`cases`], printed on main at commit 15b9a86, before the token reached the solvers (the
//! thread-local `solve::with_cancel` was the only cancellation then).

use nalgebra::DVector;
use std::cell::Cell;
use std::sync::Arc;
use suspension_lab::analysis;
use suspension_lab::cancel::{Cancelled, Token};
use suspension_lab::catalog::Catalog;
use suspension_lab::control::ControllerSpec;
use suspension_lab::experiment::{
    stationary_state, stationary_state_with, BodeSpec, Experiment, ExperimentError, Kind, Outcome,
    Simulation,
};
use suspension_lab::lti::{LtiError, ModalForm, StateSpace};
use suspension_lab::mechanics;
use suspension_lab::model::Model;
use suspension_lab::road::{RoadSet, RoadSpec, SampledRoad};
use suspension_lab::solve::{exact_outputs, LinearSystem, Method, Run, SolveError, WithHolds};

fn builtin(id: &str) -> Arc<Model> {
    Catalog::builtin().expect("catalog").get(id).expect("model")
}

/// FNV-1a over the bytes of `bits`.
fn fnv(bits: impl IntoIterator<Item = u64>) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325_u64;
    for b in bits {
        for byte in b.to_le_bytes() {
            h ^= u64::from(byte);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}

fn fingerprint(o: &Outcome) -> u64 {
    match o {
        Outcome::Series(s) => fnv(s
            .t
            .iter()
            .chain(s.outputs.iter().flat_map(|o| o.2.iter()))
            .chain(s.forces.iter().flat_map(|f| f.1.iter()))
            .map(|v| v.to_bits())),
        Outcome::Bode(b) => fnv(b
            .f_hz
            .iter()
            .chain(&b.magnitude_db)
            .chain(&b.phase_deg)
            .chain(b.peaks.iter().flat_map(|p| [&p.f_hz, &p.magnitude_db]))
            .map(|v| v.to_bits())),
        Outcome::Modes(m) => fnv(m
            .undamped
            .iter()
            .map(|u| u.freq_hz)
            .chain(
                m.damped
                    .iter()
                    .flat_map(|d| [d.eigenvalue.re, d.eigenvalue.im, d.damping_ratio]),
            )
            .map(f64::to_bits)),
    }
}

fn sim(road: &str, method: Method, controller: Option<&str>) -> Kind {
    Kind::Simulate(Simulation {
        roads: vec![RoadSpec::parse(road).expect("road")],
        method,
        t_end: 2.0,
        controller: controller.map(|c| ControllerSpec::parse(c).expect("controller")),
        ..Default::default()
    })
}

const STEP: &str = "step:height=0.05,at=0.2";
const BUMP: &str = "bump:height=0.05,length=0.5,speed=10,at=0.5";
const RANDOM: &str = "random:class=C,speed=20,seed=1";
const PID: &str = "pid:output=travel,kp=2000,ki=20000,kd=300,umax=none";
/// Reaches its force limit: the exact solve is re-done with rk45.
const PID_LIMITED: &str = "pid:output=travel,kd=1400,umax=50";

/// Every path of a run: each method on a step, the modal exact path on a random road (its
/// stationary state too), rk4 on the full car's random road, a controlled loop (exact in modal
/// form, and re-solved with rk45 at its force limit), Bode and modes.
fn cases() -> Vec<(&'static str, &'static str, Kind)> {
    let mut v = Vec::new();
    for m in Method::ALL {
        v.push((m.name(), "quarter-car", sim(STEP, m, None)));
    }
    v.push((
        "exact random",
        "quarter-car",
        sim(RANDOM, Method::Exact, None),
    ));
    v.push((
        "exact random full",
        "full-car",
        sim(RANDOM, Method::Exact, None),
    ));
    v.push((
        "rk4 random full",
        "full-car",
        sim(RANDOM, Method::Rk4, None),
    ));
    v.push(("rk45 random", "half-car", sim(RANDOM, Method::Rk45, None)));
    v.push((
        "exact pid",
        "quarter-car",
        sim(BUMP, Method::Exact, Some(PID)),
    ));
    v.push(("rk4 pid", "quarter-car", sim(BUMP, Method::Rk4, Some(PID))));
    v.push((
        "exact pid limited",
        "quarter-car",
        sim(BUMP, Method::Exact, Some(PID_LIMITED)),
    ));
    v.push(("bode", "quarter-car", Kind::Bode(BodeSpec::default())));
    v.push(("bode full", "full-car", Kind::Bode(BodeSpec::default())));
    v.push(("modes", "full-car", Kind::Modes));
    v
}

/// The fingerprints of [`cases`] on main at 15b9a86 (see the module's doc).
const PINNED: &[(&str, u64)] = &[
    ("exact", 0xb32c21096047b79c),
    ("rk45", 0x3597e4955bf9c5f0),
    ("rk4", 0x53ccb78260a03dc2),
    ("euler", 0x1e529abb6d25160f),
    ("exact random", 0x0d878af59689c0d9),
    ("exact random full", 0x9f73856f2a74d716),
    ("rk4 random full", 0x0b986869de23967a),
    ("rk45 random", 0x731177af536089fe),
    ("exact pid", 0x920f2066fc818382),
    ("rk4 pid", 0x248b9b25a261323e),
    ("exact pid limited", 0xa6767853f2048209),
    ("bode", 0xa3ccbd6191d1f9ba),
    ("bode full", 0x3fd70c83a53c4380),
    ("modes", 0x256bbe754ba28170),
];

/// The numbers of every path with a token nobody cancels, and with a live token never
/// cancelled, are the ones pinned above: the checks change no sample.
#[test]
fn a_token_nobody_cancels_leaves_every_number_as_it_was() {
    let pinned: std::collections::HashMap<&str, u64> = PINNED.iter().copied().collect();
    for (name, model, kind) in cases() {
        let mut e = Experiment::new(builtin(model), kind);
        let never = fingerprint(&e.run().expect(name));
        let live = fingerprint(&e.run_cancellable(&Token::new()).expect(name));
        assert_eq!(never, pinned[name], "{name}: run() changed its numbers");
        assert_eq!(
            live, pinned[name],
            "{name}: a live token changed the numbers"
        );
    }
}

/// A token cancelled before the run: every kind and path ends in `Cancelled`.
#[test]
fn a_token_cancelled_before_the_run_gives_cancelled() {
    let token = Token::new();
    token.cancel();
    for (name, model, kind) in cases() {
        match Experiment::new(builtin(model), kind).run_cancellable(&token) {
            Err(ExperimentError::Cancelled(_)) => {}
            other => panic!("{name}: {other:?}"),
        }
    }
}

/// A cancel from another thread while a long run is under way stops it with `Cancelled`, for
/// a fixed-step method, rk45 and the exact modal path: 200 000 samples of the full car on a
/// random road (a second or more of work in a test build), the road sampled by a first run
/// (cached: the solve starts at once), the cancel 20 ms into the second.
#[test]
fn a_cancel_during_a_long_run_stops_it() {
    let sim = |method| {
        Kind::Simulate(Simulation {
            roads: vec![RoadSpec::parse(RANDOM).expect("road")],
            method,
            t_end: 200.0,
            ..Default::default()
        })
    };
    let mut e = Experiment::new(builtin("full-car"), sim(Method::Euler));
    e.run().expect("the first run samples the road");
    for method in [Method::Rk4, Method::Rk45, Method::Exact] {
        e.kind = sim(method);
        let token = Token::new();
        let canceller = {
            let token = token.clone();
            std::thread::spawn(move || {
                std::thread::sleep(std::time::Duration::from_millis(20));
                token.cancel();
            })
        };
        let r = e.run_cancellable(&token);
        canceller.join().expect("canceller");
        assert!(
            matches!(r, Err(ExperimentError::Cancelled(_))),
            "{}: {:?}",
            method.name(),
            r.map(|o| fingerprint(&o))
        );
    }
}

/// `SolveError::Cancelled` and `LtiError::Cancelled` become `ExperimentError::Cancelled`
/// (never `Solve`/`Lti`, never `Unstable … diverged`).
#[test]
fn a_cancelled_solve_is_the_experiment_s_cancelled() {
    let e = ExperimentError::from(SolveError::Cancelled(Cancelled));
    assert!(e.is_cancelled(), "{e:?}");
    let e = ExperimentError::from(LtiError::Cancelled(Cancelled));
    assert!(e.is_cancelled(), "{e:?}");
    assert!(!ExperimentError::from(SolveError::NotLinear).is_cancelled());
}

/// The quarter car's plant, its state space and a road input.
fn quarter() -> StateSpace {
    let model = builtin("quarter-car");
    let mech = mechanics::assemble(&model, &model.defaults()).expect("assemble");
    StateSpace::from_mechanics(&mech).expect("state space")
}

/// A system whose input cancels `token` at its `at`-th read: a cancel in the middle of the
/// solve, deterministic.
fn cancelling_input(token: &Token, at: usize) -> impl Fn(f64, &mut DVector<f64>) + '_ {
    let calls = Cell::new(0usize);
    move |t: f64, w: &mut DVector<f64>| {
        calls.set(calls.get() + 1);
        if calls.get() == at {
            token.cancel();
        }
        w.fill(0.0);
        w[0] = 0.01 * (7.0 * t).sin();
    }
}

/// Each method, cancelled by its input at the 1000th read of 20 001 samples' worth: the solve
/// returns `SolveError::Cancelled` (before the token existed it recorded a truncated
/// trajectory and called it diverged).
#[test]
fn every_method_stops_at_a_cancel_in_the_middle() {
    let ss = quarter();
    let x0 = DVector::zeros(ss.n_states());
    for method in Method::ALL {
        let token = Token::new();
        let input = cancelling_input(&token, 1000);
        let sys = LinearSystem {
            a: &ss.a,
            b: &ss.b,
            input: &input,
        };
        let run = Run::new(&sys, &x0, 1e-3, 20.0).cancelled_by(&token);
        match method.solver().integrate(run) {
            Err(SolveError::Cancelled(_)) => {}
            other => panic!("{}: {:?}", method.name(), other.map(|t| t.t.len())),
        }
        // the same solve with a token nobody cancels runs to the end
        let calm = Token::new();
        let input = cancelling_input(&calm, usize::MAX);
        let sys = LinearSystem {
            a: &ss.a,
            b: &ss.b,
            input: &input,
        };
        let traj = method
            .solver()
            .integrate(Run::new(&sys, &x0, 1e-3, 20.0).cancelled_by(&calm))
            .expect("runs");
        assert_eq!(traj.t.len(), 20_001, "{}", method.name());
    }
}

/// The modal exact path (trusted basis), cancelled by its input in the middle of a sine road,
/// and in a held stretch that it advances without reading the input: there the token is
/// cancelled by the first `inputs_constant_until` (a step held to the end, 100 000 samples in
/// one stretch, with one output row and with two: both held paths check the token).
#[test]
fn the_modal_exact_path_stops_at_a_cancel_in_the_middle_and_in_a_held_stretch() {
    let ss = quarter();
    let x0 = DVector::zeros(ss.n_states());
    let m = ModalForm::new(&ss.a).expect("modal form");
    assert!(m.trusted());
    let token = Token::new();
    let input = cancelling_input(&token, 1000);
    let sys = LinearSystem {
        a: &ss.a,
        b: &ss.b,
        input: &input,
    };
    let run = Run::new(&sys, &x0, 1e-3, 20.0).cancelled_by(&token);
    match exact_outputs(run, Some(&m), &ss.c, &ss.d) {
        Err(SolveError::Cancelled(_)) => {}
        other => panic!("sine: {:?}", other.map(|o| (o.modal, o.t.len()))),
    }
    let step = |t: f64, w: &mut DVector<f64>| {
        w.fill(0.0);
        w[0] = if t >= 0.0 { 0.05 } else { 0.0 };
    };
    let plant = LinearSystem {
        a: &ss.a,
        b: &ss.b,
        input: &step,
    };
    for rows in [1, 2] {
        let (c, d) = (
            ss.c.rows(0, rows).into_owned(),
            ss.d.rows(0, rows).into_owned(),
        );
        let solve = |token: &Token, cancel_in_stretch: bool| {
            let until = |t: f64| {
                if cancel_in_stretch {
                    token.cancel();
                }
                if t < 0.0 {
                    0.0
                } else {
                    f64::INFINITY
                }
            };
            let held = WithHolds {
                sys: &plant,
                until: &until,
            };
            let run = Run::new(&held, &x0, 1e-3, 100.0).cancelled_by(token);
            exact_outputs(run, Some(&m), &c, &d)
        };
        let whole = solve(&Token::new(), false).expect("runs");
        assert!(whole.modal && whole.t.len() == 100_001, "{rows} rows");
        match solve(&Token::new(), true) {
            Err(SolveError::Cancelled(_)) => {}
            other => panic!("held, {rows} rows: {:?}", other.map(|o| o.t.len())),
        }
    }
}

/// Bode (the modal form's eigenvectors, then the frequencies), the modal form alone, the
/// modes, both stationary states of a random road and the road's sampling check the token
/// themselves.
#[test]
fn bode_modes_and_the_stationary_state_stop_at_a_cancelled_token() {
    let model = builtin("full-car");
    let mech = mechanics::assemble(&model, &model.defaults()).expect("assemble");
    let ss = StateSpace::from_mechanics(&mech).expect("state space");
    let token = Token::new();
    token.cancel();
    let m = ModalForm::new(&ss.a).expect("modal form");
    assert_eq!(
        ModalForm::new_cancellable(&ss.a, &token).err(),
        Some(LtiError::Cancelled(Cancelled))
    );
    let grid = (0.1, 100.0, 400);
    assert_eq!(
        analysis::bode(&ss, 0, 0, grid, &token).err(),
        Some(LtiError::Cancelled(Cancelled))
    );
    assert_eq!(
        analysis::bode_with(&ss, &m, (0, 0), grid, &token).err(),
        Some(LtiError::Cancelled(Cancelled))
    );
    // below every resonance (no peak to refine): the frequency loop's own check
    assert_eq!(
        analysis::bode_with(&ss, &m, (0, 0), (0.01, 0.02, 400), &token).err(),
        Some(LtiError::Cancelled(Cancelled))
    );
    let calm = analysis::bode_with(&ss, &m, (0, 0), (0.01, 0.02, 400), &Token::never());
    assert!(calm.expect("bode").peaks.is_empty());
    assert!(matches!(
        analysis::modes(&mech, &ss, &token),
        Err(LtiError::Cancelled(_))
    ));
    let set = RoadSet::new(
        &[RoadSpec::parse(RANDOM).expect("road")],
        &ss.inputs[..ss.n_road],
        &mech.road_x,
        &mech.road_y,
    )
    .expect("roads");
    let sines = set.sinusoids();
    assert!(sines.len() > 16);
    assert!(matches!(
        stationary_state(&ss.a, &ss.b, &sines, &token),
        Err(ExperimentError::Cancelled(_))
    ));
    assert!(matches!(
        stationary_state_with(&ss.a, &ss.b, Some(&m), &sines, &token),
        Err(ExperimentError::Cancelled(_))
    ));
    // the road sampled at the sample times (before any solve): checked every 4096 samples
    let sampled = SampledRoad::new(set.clone(), ss.n_road, 1e-3, 100_001, &token);
    assert_eq!(sampled.err(), Some(Cancelled));
    // and a token nobody cancels gives them all
    let never = Token::never();
    assert!(SampledRoad::new(set, ss.n_road, 1e-3, 100_001, &never).is_ok());
    assert!(analysis::bode_with(&ss, &m, (0, 0), grid, &never).is_ok());
    assert!(analysis::modes(&mech, &ss, &never).is_ok());
    assert!(stationary_state_with(&ss.a, &ss.b, Some(&m), &sines, &never).is_ok());
}
