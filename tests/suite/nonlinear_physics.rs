//! Nonlinear physics (issue 21, "Running it" and "The cross-check", the lab-only tests): the
//! event-locating solve of the element laws against independently derived values.
//!
//! - With no nonlinear element active (small inputs: no tyre lifts, no stop, every law
//!   linear) nonlinear physics is the linear model term by term, so its rk45 solution must
//!   equal the exact (matrix-exponential) linear solution of every built-in model: to 1e-8 m
//!   on a step and a free response (where the exact solver is exact), and on a smooth bump at
//!   dt = 1e-5 s (the exact solver's first-order hold is O(dt²) there).
//! - Before the first switch the nonlinear solution *is* the linear one, so the time of the
//!   first event is where the exact linear solution reaches the switch (the tyre's contact
//!   force 0, the stop's gap): found here from the exact samples at dt = 1e-5 s by cubic
//!   interpolation, independently of the event solver.
//! - An undamped model keeps its energy: kinetic `½ q'ᵀ M q'` plus the potentials, the spring
//!   curve's `∫ f dδ` by the hand formula for a piecewise-linear curve (trapezoids).

use std::sync::Arc;
use suspension_lab::cancel::Token;
use suspension_lab::catalog::{self, Catalog};
use suspension_lab::control::{Controller, ControllerSpec, SemiActiveLaw, SemiActiveSpec};
use suspension_lab::experiment::{
    EventKind, Experiment, ExperimentError, InputError, Kind, Outcome, Physics, Series, Simulation,
};
use suspension_lab::mechanics::nonlinear::{Curve, StopLaw};
use suspension_lab::mechanics::{self, Mechanics};
use suspension_lab::model::Model;
use suspension_lab::road::RoadSpec;
use suspension_lab::solve::Method;

fn builtin(id: &str) -> Arc<Model> {
    Catalog::builtin().expect("catalog").get(id).expect("model")
}

fn sim(roads: &[&str], initial: &[(&str, f64)], method: Method, dt: f64, t_end: f64) -> Simulation {
    Simulation {
        roads: roads
            .iter()
            .map(|r| RoadSpec::parse(r).expect("road"))
            .collect(),
        initial: initial.iter().map(|(n, v)| (n.to_string(), *v)).collect(),
        method,
        dt,
        t_end,
        ..Simulation::default()
    }
}

fn run(model: &Arc<Model>, s: Simulation, physics: Physics) -> Series {
    let mut e = Experiment::new(model.clone(), Kind::Simulate(Simulation { physics, ..s }));
    match e.run().expect("run") {
        Outcome::Series(s) => s,
        _ => panic!("not a series"),
    }
}

/// The nonlinear run of `mech` (the model's mechanics with edited laws).
fn run_mech(model: &Arc<Model>, mech: &Mechanics, s: Simulation) -> Series {
    let mut e = Experiment::new(model.clone(), Kind::Simulate(s.clone()));
    e.simulate_nonlinear_mechanics(mech, &s, None, &Token::never())
        .expect("nonlinear run")
}

/// Largest difference of the metre outputs of two runs on the same samples, m.
fn max_diff_m(a: &Series, b: &Series) -> f64 {
    assert_eq!(a.t.len(), b.t.len());
    let mut worst = 0.0f64;
    for ((name, unit, ya), (_, _, yb)) in a.outputs.iter().zip(&b.outputs) {
        if unit != "m" {
            continue;
        }
        for (p, q) in ya.iter().zip(yb) {
            let d = (p - q).abs();
            assert!(d.is_finite(), "{name}");
            worst = worst.max(d);
        }
    }
    worst
}

/// Every built-in model, a 1 mm step, a 1 mm free response of its first DOF, a 1 mm bump.
#[test]
fn small_inputs_equal_the_exact_linear_solution_on_every_builtin_model() {
    for model in catalog::builtin().expect("catalog") {
        let first_dof = {
            let mech = mechanics::assemble(&model, &model.defaults()).expect("assemble");
            mech.dofs[0].clone()
        };
        let cases: Vec<(&str, Simulation)> = vec![
            (
                "step",
                sim(&["step:height=0.001,at=0.1"], &[], Method::Exact, 1e-3, 3.0),
            ),
            (
                "free",
                sim(
                    &[],
                    &[(first_dof.as_str(), 0.001)],
                    Method::Exact,
                    1e-3,
                    3.0,
                ),
            ),
            (
                "bump",
                sim(
                    &["bump:height=0.001,length=0.5,speed=10,at=0.05"],
                    &[],
                    Method::Exact,
                    1e-5,
                    0.6,
                ),
            ),
        ];
        for (what, s) in cases {
            let lin = run(&model, s.clone(), Physics::Linear);
            let nl = run(
                &model,
                Simulation {
                    method: Method::Rk45,
                    ..s
                },
                Physics::Nonlinear,
            );
            assert_eq!(nl.physics, Physics::Nonlinear);
            assert!(
                nl.nonlinear_events.is_empty(),
                "{}: {what}: {:?}",
                model.id,
                nl.nonlinear_events
            );
            let d = max_diff_m(&lin, &nl);
            eprintln!("{} {what}: max |nonlinear − exact| = {d:.3e} m", model.id);
            assert!(d < 1e-8, "{} {what}: {d:e} m", model.id);
        }
    }
}

/// The first time `y` (samples `t`) crosses `level`, by cubic (Lagrange) interpolation
/// through the four samples around the crossing and bisection on the cubic.
fn first_crossing(t: &[f64], y: &[f64], level: f64) -> f64 {
    let k = (1..y.len())
        .find(|&k| (y[k - 1] - level).signum() != (y[k] - level).signum())
        .expect("a crossing");
    let i0 = k.saturating_sub(2).min(y.len() - 4);
    let (ts, ys) = (&t[i0..i0 + 4], &y[i0..i0 + 4]);
    let p = |x: f64| -> f64 {
        (0..4)
            .map(|i| {
                let mut l = ys[i];
                for j in 0..4 {
                    if j != i {
                        l *= (x - ts[j]) / (ts[i] - ts[j]);
                    }
                }
                l
            })
            .sum::<f64>()
            - level
    };
    let (mut a, mut b) = (t[k - 1], t[k]);
    for _ in 0..100 {
        let m = 0.5 * (a + b);
        if p(a).signum() == p(m).signum() {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

/// The quarter car on the lessons' 5 cm bump at 10 m/s lifts off: one lift-off, then one
/// touch-down. The lift-off is where the exact linear solution's tyre deflection
/// `x(wheel) − r` reaches the static compression `F_s / k_t = (m_s + m_u) g / k_t` (hand
/// formula, 350·9.81/190000 = 18.07 mm): the contact force is 0 there.
#[test]
fn quarter_car_lifts_off_on_the_5_cm_bump() {
    let model = builtin("quarter-car");
    let road = "bump:height=0.05,length=0.5,speed=10,at=0.5";
    let nl = run(
        &model,
        sim(&[road], &[], Method::Rk45, 1e-3, 3.0),
        Physics::Nonlinear,
    );
    let kinds: Vec<(EventKind, &str)> = nl
        .nonlinear_events
        .iter()
        .map(|e| (e.kind, e.element.as_str()))
        .collect();
    assert_eq!(
        kinds,
        vec![(EventKind::LiftOff, "tyre"), (EventKind::TouchDown, "tyre")],
        "{:?}",
        nl.nonlinear_events
    );
    let (t_off, t_on) = (nl.nonlinear_events[0].t, nl.nonlinear_events[1].t);
    let airborne = t_on - t_off;
    let body = nl.output("body").expect("body");
    let peak = body.iter().fold(0.0f64, |m, v| m.max(*v));
    let lin = run(
        &model,
        sim(&[road], &[], Method::Exact, 1e-3, 3.0),
        Physics::Linear,
    );
    let lin_peak = lin
        .output("body")
        .expect("body")
        .iter()
        .fold(0.0f64, |m, v| m.max(*v));
    eprintln!(
        "lift-off {t_off:.6} s, touch-down {t_on:.6} s, airborne {:.2} ms, body peak {:.2} mm \
         (linear {:.2} mm)",
        airborne * 1e3,
        peak * 1e3,
        lin_peak * 1e3
    );
    // airborne tens of ms (the issue measured 46–58 ms with its SciPy models)
    assert!((0.02..0.1).contains(&airborne), "airborne {airborne}");
    assert!(peak > lin_peak * 1.2, "peak {peak} vs linear {lin_peak}");
    // the lift-off time from the exact linear solution at dt = 1e-5 s
    let fine = run(
        &model,
        sim(&[road], &[], Method::Exact, 1e-5, 0.7),
        Physics::Linear,
    );
    let defl = fine.output("tire_deflection").expect("tire_deflection");
    let static_compression = 350.0 * 9.81 / 190000.0;
    let t_lin = first_crossing(&fine.t, defl, static_compression);
    assert!((t_off - t_lin).abs() < 1e-6, "{t_off} vs {t_lin}");
}

/// Event times are reproducible bit for bit; rk4 and Euler locate the same lift-off (rk4 at
/// dt = 1e-4 to 1e-6 s, Euler to 1 ms).
#[test]
fn event_times_are_reproducible_and_located_by_every_method() {
    let model = builtin("quarter-car");
    let road = "bump:height=0.05,length=0.5,speed=10,at=0.5";
    let a = run(
        &model,
        sim(&[road], &[], Method::Rk45, 1e-3, 1.5),
        Physics::Nonlinear,
    );
    let b = run(
        &model,
        sim(&[road], &[], Method::Rk45, 1e-3, 1.5),
        Physics::Nonlinear,
    );
    assert_eq!(a.nonlinear_events, b.nonlinear_events);
    for (method, dt, tol) in [(Method::Rk4, 1e-4, 1e-6), (Method::Euler, 1e-5, 1e-3)] {
        let f = run(
            &model,
            sim(&[road], &[], method, dt, 1.5),
            Physics::Nonlinear,
        );
        assert_eq!(
            f.nonlinear_events.len(),
            a.nonlinear_events.len(),
            "{method:?}"
        );
        for (p, q) in f.nonlinear_events.iter().zip(&a.nonlinear_events) {
            assert_eq!(p.kind, q.kind);
            assert!((p.t - q.t).abs() < tol, "{method:?}: {} vs {}", p.t, q.t);
        }
        // the samples stay on k·dt
        assert!((f.t[1000] - 1000.0 * dt).abs() < 1e-15);
    }
}

/// `exact` is refused in nonlinear physics, with the message.
#[test]
fn exact_is_refused_in_nonlinear_physics() {
    let model = builtin("quarter-car");
    let mut e = Experiment::new(
        model,
        Kind::Simulate(Simulation {
            physics: Physics::Nonlinear,
            ..sim(&["step:height=0.01,at=0"], &[], Method::Exact, 1e-3, 1.0)
        }),
    );
    match e.run() {
        Err(ExperimentError::Input(InputError::Physics(m))) => assert_eq!(
            m,
            "exact solves the linear model only; nonlinear physics uses rk45, rk4 or euler"
        ),
        other => panic!("{other:?}"),
    }
}

/// A cancelled token stops the nonlinear solve with `Cancelled`.
#[test]
fn cancel_stops_a_nonlinear_run() {
    let model = builtin("full-car");
    let mut e = Experiment::new(
        model,
        Kind::Simulate(Simulation {
            physics: Physics::Nonlinear,
            ..sim(
                &["random:class=C,speed=20,seed=1"],
                &[],
                Method::Rk45,
                1e-3,
                5.0,
            )
        }),
    );
    let token = Token::new();
    token.cancel();
    assert!(e
        .run_cancellable(&token)
        .err()
        .is_some_and(|e| e.is_cancelled()));
}

/// NaN and huge inputs give errors or a divergence, never a panic.
#[test]
fn hostile_inputs_give_errors_not_panics() {
    let model = builtin("quarter-car");
    for (roads, initial) in [
        (vec![], vec![("body", f64::NAN)]),
        (vec![], vec![("body", 1e300)]),
        (vec!["step:height=1e12,at=0.1"], vec![]),
        (vec!["bump:height=1e200,length=0.5,speed=10,at=0.1"], vec![]),
    ] {
        let mut e = Experiment::new(
            model.clone(),
            Kind::Simulate(Simulation {
                physics: Physics::Nonlinear,
                ..sim(&roads, &initial, Method::Rk45, 1e-3, 1.0)
            }),
        );
        match e.run() {
            Ok(Outcome::Series(s)) => assert!(s.diverged_at.is_some(), "{roads:?} {initial:?}"),
            Ok(_) => panic!("not a series"),
            Err(err) => assert!(!err.to_string().is_empty()),
        }
    }
}

/// `∫₀^δ f` of a piecewise-linear curve through (0, 0), extended by its end slopes:
/// trapezoids between the knots passed, then the part segment (hand formula).
fn curve_potential(c: &Curve, d: f64) -> f64 {
    let p = &c.points;
    let f = |x: f64| c.value(x);
    // the knots strictly between 0 and d, in order from 0
    let mut xs: Vec<f64> = p
        .iter()
        .map(|k| k.0)
        .filter(|&x| (x > 0.0 && x < d) || (x < 0.0 && x > d))
        .collect();
    if d < 0.0 {
        xs.reverse();
    }
    let mut e = 0.0;
    let mut a = 0.0;
    for x in xs.into_iter().chain([d]) {
        e += 0.5 * (f(a) + f(x)) * (x - a);
        a = x;
    }
    e
}

/// The undamped quarter car with a progressive suspension spring (rk45 at rtol 1e-11, atol
/// 1e-13: the drift is the integrator's, 1.3e-8 at rtol 1e-9 and 1.3e-9 at 1e-10, so it
/// scales with the tolerance and the located knots add none; slope 16 812 N/m within
/// ±4 cm, 3x beyond; a 6 cm initial compression crosses the knots) keeps its energy over 10 s to 1e-9 relative.
#[test]
fn undamped_progressive_spring_keeps_its_energy() {
    let model = builtin("quarter-car");
    let mut params = model.defaults();
    params[model.param_index("c").expect("c")] = 0.0;
    let mut mech = mechanics::assemble(&model, &params).expect("assemble");
    let k = 16812.0;
    let curve = Curve {
        points: vec![
            (-0.1, -0.04 * k - 0.06 * 3.0 * k),
            (-0.04, -0.04 * k),
            (0.0, 0.0),
            (0.04, 0.04 * k),
            (0.1, 0.04 * k + 0.06 * 3.0 * k),
        ],
    };
    mech.nonlinear.springs[0].curve = Some(curve.clone());
    let mut e = Experiment::new(model.clone(), Kind::Modes);
    e.params = params;
    // body 6 cm down, the wheel where the spring's 0.1·k·1 m = 1681 N holds it on the tyre
    // (so that the wheel hardly hops and the tyre never unloads by its 3434 N)
    let s = sim(
        &[],
        &[("body", -0.06), ("wheel", -0.1 * k / 190000.0)],
        Method::Rk45,
        1e-3,
        10.0,
    );
    let out = e
        .simulate_nonlinear_mechanics(&mech, &s, Some((1e-11, 1e-13)), &Token::never())
        .expect("run");
    assert!(
        out.nonlinear_events.is_empty(),
        "{:?}",
        out.nonlinear_events
    );
    let y = |n: &str| out.output(n).expect("output");
    let (zb, zw, vb, vw) = (
        y("body"),
        y("wheel"),
        y("body_velocity"),
        y("wheel_velocity"),
    );
    let (ms, mu, kt) = (290.0, 60.0, 190000.0);
    let energy = |i: usize| {
        0.5 * ms * vb[i] * vb[i]
            + 0.5 * mu * vw[i] * vw[i]
            + curve_potential(&curve, zb[i] - zw[i])
            + 0.5 * kt * zw[i] * zw[i]
    };
    let e0 = energy(0);
    let worst = (0..out.t.len())
        .map(|i| ((energy(i) - e0) / e0).abs())
        .fold(0.0, f64::max);
    eprintln!("energy {e0:.6} J, worst relative drift {worst:.3e}");
    assert!(worst < 1e-9, "{worst:e}");
    // the knots were crossed (the curve mattered)
    assert!(zb.iter().zip(zw).any(|(b, w)| (b - w).abs() > 0.04));
}

/// A bump stop at 80 mm of compression on the quarter car's 0.1 m step: one contact, one
/// release; the contact is where the exact linear travel reaches −80 mm; with the stop the
/// compression stays below the linear 137 mm.
#[test]
fn bump_stop_on_a_step() {
    let model = builtin("quarter-car");
    let mut mech = mechanics::assemble(&model, &model.defaults()).expect("assemble");
    let t = mech.nonlinear.springs[0].t.clone();
    mech.nonlinear.stops.push(StopLaw {
        id: "bump_stop".into(),
        t,
        compression_gap: 0.08,
        rebound_gap: None,
        k: 2e5,
        c: 500.0,
    });
    let road = "step:height=0.1,at=0.1";
    let nl = run_mech(&model, &mech, sim(&[road], &[], Method::Rk45, 1e-3, 2.0));
    let stop_events: Vec<_> = nl
        .nonlinear_events
        .iter()
        .filter(|e| e.element == "bump_stop")
        .collect();
    assert!(stop_events.len() >= 2, "{:?}", nl.nonlinear_events);
    assert_eq!(stop_events[0].kind, EventKind::StopContact);
    assert_eq!(stop_events[1].kind, EventKind::StopRelease);
    let travel = nl.output("travel").expect("travel");
    let min_nl = travel.iter().fold(0.0f64, |m, v| m.min(*v));
    let fine = run(
        &model,
        sim(&[road], &[], Method::Exact, 1e-5, 0.3),
        Physics::Linear,
    );
    let lin_travel = fine.output("travel").expect("travel");
    let min_lin = lin_travel.iter().fold(0.0f64, |m, v| m.min(*v));
    let t_lin = first_crossing(&fine.t, lin_travel, -0.08);
    eprintln!(
        "stop contact {:.6} s (linear crossing {t_lin:.6}), compression {:.1} mm (linear {:.1} mm)",
        stop_events[0].t,
        -min_nl * 1e3,
        -min_lin * 1e3
    );
    assert!((stop_events[0].t - t_lin).abs() < 1e-6);
    assert!(min_nl > min_lin && min_nl < -0.08);
}

fn skyhook(c_sky: f64) -> ControllerSpec {
    ControllerSpec {
        text: format!("skyhook:damper=damper,c_sky={c_sky}"),
        controller: Controller::SemiActive(SemiActiveSpec {
            damper: "damper".into(),
            law: SemiActiveLaw::Skyhook { c_sky },
        }),
    }
}

/// Clipped skyhook with `c_sky = 0` asks for c = 0 everywhere, clipped to `c_min`: the
/// passive linear model with `c = c_min` = 300 N s/m, so the exact linear solution at that
/// parameter is the reference (1e-8 m), and the power is its mean `c_min (v_b − v_w)²` from
/// the exact solution's velocity outputs (1e-6 relative). A real `c_sky` switches and lowers
/// the body's peak below the passive one at c_min.
#[test]
fn clipped_skyhook_reduces_to_c_min_and_reports_its_power() {
    let model = builtin("quarter-car");
    let mut mech = mechanics::assemble(&model, &model.defaults()).expect("assemble");
    mech.nonlinear.dampers[0].range = Some((300.0, 4000.0));
    // a step: the exact solver is exact there (on a bump its first-order hold is O(dt²))
    let road = "step:height=0.01,at=0.1";
    let controlled = |c_sky: f64| Simulation {
        controller: Some(skyhook(c_sky)),
        ..sim(&[road], &[], Method::Rk45, 1e-3, 2.0)
    };
    let nl = run_mech(&model, &mech, controlled(0.0));
    let mut e = Experiment::new(
        model.clone(),
        Kind::Simulate(sim(&[road], &[], Method::Exact, 1e-3, 2.0)),
    );
    e.set("c", 300.0).expect("c");
    let Outcome::Series(lin) = e.run().expect("linear") else {
        panic!("not a series")
    };
    let d = max_diff_m(&lin, &nl);
    assert!(d < 1e-8, "{d:e}");
    let (vb, vw) = (
        lin.output("body_velocity").expect("v"),
        lin.output("wheel_velocity").expect("v"),
    );
    let want = vb
        .iter()
        .zip(vw)
        .map(|(b, w)| 300.0 * (b - w) * (b - w))
        .sum::<f64>()
        / vb.len() as f64;
    assert_eq!(nl.power.len(), 1);
    assert_eq!(nl.power[0].0, "damper");
    assert!(
        (nl.power[0].1 - want).abs() < 1e-6 * want,
        "{} vs {want}",
        nl.power[0].1
    );
    let sky = run_mech(&model, &mech, controlled(2500.0));
    let peak = |s: &Series| {
        s.output("body")
            .expect("body")
            .iter()
            .fold(0.0f64, |m, v| m.max(*v))
    };
    eprintln!(
        "skyhook body peak {:.3} mm, c_min passive {:.3} mm, power {:.2} W",
        peak(&sky) * 1e3,
        peak(&nl) * 1e3,
        sky.power[0].1
    );
    assert!(peak(&sky) < peak(&nl));
}

/// A semi-active law on a damper without a range, or on no damper, is refused with a
/// message naming what is missing.
#[test]
fn semi_active_needs_a_damper_with_a_range() {
    let model = builtin("quarter-car");
    let mech = mechanics::assemble(&model, &model.defaults()).expect("assemble");
    let mut no_range = mech.clone();
    no_range.nonlinear.dampers[0].range = None;
    let s = Simulation {
        controller: Some(skyhook(1000.0)),
        ..sim(&["step:height=0.01,at=0"], &[], Method::Rk45, 1e-3, 1.0)
    };
    let mut e = Experiment::new(model.clone(), Kind::Simulate(s.clone()));
    let err = e
        .simulate_nonlinear_mechanics(&no_range, &s, None, &Token::never())
        .expect_err("refused");
    assert!(err.to_string().contains("has no c_min/c_max"), "{err}");
    let mut other = s.clone();
    other.controller = Some(ControllerSpec {
        text: "skyhook:damper=nope,c_sky=1".into(),
        controller: Controller::SemiActive(SemiActiveSpec {
            damper: "nope".into(),
            law: SemiActiveLaw::Skyhook { c_sky: 1.0 },
        }),
    });
    let err = e
        .simulate_nonlinear_mechanics(&mech, &other, None, &Token::never())
        .expect_err("unknown damper");
    assert!(err.to_string().contains("nope"), "{err}");
}

/// The quarter car with a damped tyre (c = 500 N s/m): the state `[q; q' − M⁻¹C_r r]` keeps
/// the road velocity out while the tyre is on the road, so small inputs still equal the exact
/// linear solution (1e-8 m: a step, whose road velocity is an impulse, and a bump at
/// dt = 1e-5 s); on the 5 cm bump the wheel lifts off and lands again. The tyre stops pushing
/// where the linear contact force `k δ_c + c δ̇_c` reaches 0 (t_f, from the exact linear
/// solution and the bump's own rate `ṙ = (h/2)(2πV/L) sin(2πV(t − at)/L)`); until then the two
/// physics are one, and after it the wheel is no longer pulled down, so the located lift-off
/// (`δ_c = 0`) lies after t_f and before the linear `δ_c = 0`.
#[test]
fn damped_tyre_matches_the_linear_model_and_lifts_off() {
    let text = include_str!("../../models/quarter-car.toml").replace(
        "# c = 0          # optional tyre damping",
        "c = 500          # optional tyre damping",
    );
    let model = Arc::new(Model::parse(&text, "quarter-car-damped-tyre.toml").expect("model"));
    let mech = mechanics::assemble(&model, &model.defaults()).expect("assemble");
    assert_eq!(mech.nonlinear.tyres[0].c, 500.0);
    for (road, dt, t_end) in [
        ("step:height=0.001,at=0.1", 1e-3, 2.0),
        ("bump:height=0.001,length=0.5,speed=10,at=0.05", 1e-5, 0.6),
    ] {
        let lin = run(
            &model,
            sim(&[road], &[], Method::Exact, dt, t_end),
            Physics::Linear,
        );
        let nl = run(
            &model,
            sim(&[road], &[], Method::Rk45, dt, t_end),
            Physics::Nonlinear,
        );
        let d = max_diff_m(&lin, &nl);
        eprintln!("damped tyre {road}: {d:.3e} m");
        assert!(d < 1e-8, "{road}: {d:e}");
    }
    let road = "bump:height=0.05,length=0.5,speed=10,at=0.5";
    let nl = run(
        &model,
        sim(&[road], &[], Method::Rk45, 1e-3, 3.0),
        Physics::Nonlinear,
    );
    let kinds: Vec<EventKind> = nl.nonlinear_events.iter().map(|e| e.kind).collect();
    assert_eq!(
        kinds,
        vec![EventKind::LiftOff, EventKind::TouchDown],
        "{:?}",
        nl.nonlinear_events
    );
    let fine = run(
        &model,
        sim(&[road], &[], Method::Exact, 1e-5, 0.7),
        Physics::Linear,
    );
    let static_compression = 350.0 * 9.81 / 190000.0;
    let t_lin = first_crossing(
        &fine.t,
        fine.output("tire_deflection").expect("defl"),
        static_compression,
    );
    let (defl, vw) = (
        fine.output("tire_deflection").expect("defl"),
        fine.output("wheel_velocity").expect("v"),
    );
    let w = std::f64::consts::TAU * 10.0 / 0.5;
    let force: Vec<f64> = fine
        .t
        .iter()
        .zip(defl.iter().zip(vw))
        .map(|(&t, (&d, &v))| {
            let rdot = if (0.5..0.55).contains(&t) {
                0.025 * w * (w * (t - 0.5)).sin()
            } else {
                0.0
            };
            190000.0 * (static_compression - d) + 500.0 * (rdot - v)
        })
        .collect();
    let t_f = first_crossing(&fine.t, &force, 0.0);
    let t_off = nl.nonlinear_events[0].t;
    eprintln!(
        "damped tyre: force 0 at {t_f:.6} s, lift-off {t_off:.6} s, linear δ_c = 0 at {t_lin:.6} s"
    );
    assert!(t_f < t_off && t_off < t_lin);
}

/// `contact(tyre)` in nonlinear physics is the force of a tyre that only pushes: the static
/// load (m_s + m_u)·g = 350·9.81 = 3433.5 N at rest, `3433.5 − k_t·(x(wheel) − r)` sample by
/// sample while on the road (the linear law, from the run's own deflection, 1e-6 N), 0 (to
/// 1e-9 N) between the located lift-off and touch-down, never below. The linear run's contact
/// goes negative on the same bump (the lesson).
#[test]
fn contact_output_is_the_tyre_force_that_only_pushes() {
    let text = include_str!("../../models/quarter-car.toml")
        .replace("[outputs]\n", "[outputs]\ncontact = \"contact(tyre)\"\n");
    let model = Arc::new(Model::parse(&text, "quarter-car-contact.toml").expect("model"));
    let road = "bump:height=0.05,length=0.5,speed=10,at=0.5";
    let nl = run(
        &model,
        sim(&[road], &[], Method::Rk45, 1e-3, 1.5),
        Physics::Nonlinear,
    );
    let lin = run(
        &model,
        sim(&[road], &[], Method::Exact, 1e-3, 1.5),
        Physics::Linear,
    );
    let contact = nl.output("contact").expect("contact");
    let defl = nl.output("tire_deflection").expect("defl");
    let (t_off, t_on) = (nl.nonlinear_events[0].t, nl.nonlinear_events[1].t);
    let load = 350.0 * 9.81;
    assert!((contact[0] - load).abs() < 1e-6, "{}", contact[0]);
    let mut airborne = 0;
    for ((&t, &c), &d) in nl.t.iter().zip(contact).zip(defl) {
        // the output is y_lin + (N − (k δ_c + c δ̇_c)): 0 to the round-off of the 3433.5 N
        // terms it cancels (a few 1e-13 N), never below it
        assert!(c >= -1e-9, "t {t}: {c}");
        if t > t_off && t < t_on {
            assert!(c.abs() < 1e-9, "t {t}: {c}");
            airborne += 1;
        } else {
            assert!((c - (load - 190000.0 * d)).abs() < 1e-6, "t {t}: {c}");
        }
    }
    assert!(airborne > 40, "{airborne} samples airborne");
    let lin_min = lin
        .output("contact")
        .expect("contact")
        .iter()
        .fold(f64::INFINITY, |m, v| m.min(*v));
    assert!(lin_min < -1000.0, "linear contact min {lin_min}");
}

/// An asymmetric damper (1500 N s/m in rebound, 500 in compression, mean 1000: the linear
/// model's c) on a class C road jacks the body down: after the stated run-in
/// (`NONLINEAR_RUN_IN_S`) the nonlinear body's mean is more than 1 mm below the static
/// position (the issue measured 7.7 mm with its SciPy model; this run gives 7.82 mm over
/// 1..20 s, seed 1), while the linear run's mean (-0.34 mm)
/// stays within 1 mm of it (a zero-mean road through a linear model).
#[test]
fn asymmetric_damper_jacks_the_body_down_on_a_random_road() {
    let model = builtin("quarter-car");
    let mut mech = mechanics::assemble(&model, &model.defaults()).expect("assemble");
    mech.nonlinear.dampers[0].rebound = 1500.0;
    mech.nonlinear.dampers[0].compression = 500.0;
    let road = "random:class=C,speed=20,seed=1";
    let s = sim(&[road], &[], Method::Rk45, 1e-3, 20.0);
    let nl = run_mech(&model, &mech, s.clone());
    let lin = run(&model, s, Physics::Linear);
    let mean_after_run_in = |x: &Series| {
        let b = x.output("body").expect("body");
        let kept: Vec<f64> =
            x.t.iter()
                .zip(b)
                .filter(|(t, _)| **t >= suspension_lab::experiment::NONLINEAR_RUN_IN_S)
                .map(|(_, v)| *v)
                .collect();
        kept.iter().sum::<f64>() / kept.len() as f64
    };
    let (m_nl, m_lin) = (mean_after_run_in(&nl), mean_after_run_in(&lin));
    eprintln!(
        "body mean after the run-in: nonlinear {:.2} mm, linear {:.2} mm",
        m_nl * 1e3,
        m_lin * 1e3
    );
    assert!(m_nl < -1e-3, "{m_nl}");
    assert!(m_lin.abs() < 1e-3, "{m_lin}");
}
