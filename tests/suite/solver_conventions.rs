//! The solver conventions of issue 8: a road step at t = 0 is a step from state zero (as
//! MATLAB's `step(G)`), the exact solver is a first-order hold split at input jumps, and a
//! random road starts stationary. References are SciPy / closed forms computed outside the lab
//! (each literal says how).

use nalgebra::{Complex, DMatrix, DVector};
use std::f64::consts::TAU;
use std::path::Path;
use std::sync::Arc;
use suspension_lab::cancel::Token;
use suspension_lab::catalog::Catalog;
use suspension_lab::control::{self, ControllerSpec};
use suspension_lab::experiment::{self, Experiment, Kind, Outcome, Series, Simulation};
use suspension_lab::lti::StateSpace;
use suspension_lab::mechanics;
use suspension_lab::model::Model;
use suspension_lab::road::{RoadSet, RoadSpec};
use suspension_lab::solve::{self, LinearSystem, Solver};

fn builtin(id: &str) -> Arc<Model> {
    Catalog::builtin().unwrap().get(id).unwrap()
}

fn pack_model(file: &str) -> Arc<Model> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("examples/pack/models")
        .join(file);
    Arc::new(Model::load(&p).unwrap())
}

fn run(model: Arc<Model>, sim: Simulation) -> Series {
    match Experiment::new(model, Kind::Simulate(sim)).run().unwrap() {
        Outcome::Series(s) => s,
        _ => unreachable!(),
    }
}

fn step_sim(road: &str, t_end: f64, controller: Option<&str>) -> Simulation {
    Simulation {
        roads: vec![RoadSpec::parse(road).unwrap()],
        t_end,
        controller: controller.map(|c| ControllerSpec::parse(c).unwrap()),
        ..Default::default()
    }
}

/// Largest |a(t) − b(t + shift)| over the samples of `a`, every output.
fn shifted_diff(a: &Series, b: &Series, shift_samples: usize) -> f64 {
    let mut worst = 0.0f64;
    for (oa, ob) in a.outputs.iter().zip(&b.outputs) {
        for (k, v) in oa.2.iter().enumerate() {
            worst = worst.max((v - ob.2[k + shift_samples]).abs());
        }
    }
    worst
}

// ---------------------------------------------------------------- item 1: step at t = 0

#[test]
fn step_at_zero_is_the_step_at_one_second_shifted() {
    // with tyre damping (bus, one-dof) and without (quarter, half, full car)
    let cases: [(Arc<Model>, &str); 5] = [
        (pack_model("bus.toml"), "step:height=0.1"),
        (pack_model("one-dof.toml"), "step:height=0.05"),
        (builtin("quarter-car"), "step:height=0.05"),
        (builtin("half-car"), "front=step:height=0.05"),
        (builtin("full-car"), "fl=step:height=0.05"),
    ];
    for (model, road) in cases {
        let a = run(model.clone(), step_sim(road, 2.0, None));
        let b = run(model.clone(), step_sim(&format!("{road},at=1"), 3.0, None));
        let d = shifted_diff(&a, &b, 1000);
        assert!(d < 1e-9, "{}: step at 0 vs at 1 s differ by {d}", model.id);
    }
}

#[test]
fn controlled_step_at_zero_is_the_step_at_one_second_shifted() {
    let model = builtin("quarter-car");
    for c in [
        "pid:output=travel,kp=20000,ki=5000,kd=1000,umax=none",
        "pid:output=body,kd=500,umax=none",
        "lqr:weights=travel:1000;body_velocity:1000;tire_deflection:1000;wheel_velocity:1000,r=0.03,umax=none",
    ] {
        let a = run(model.clone(), step_sim("step:height=0.05", 2.0, Some(c)));
        let b = run(model.clone(), step_sim("step:height=0.05,at=1", 3.0, Some(c)));
        let d = shifted_diff(&a, &b, 1000);
        assert!(d < 1e-9, "{c}: outputs differ by {d}");
        let fa = &a.forces[0].1;
        let fb = &b.forces[0].1;
        let df = fa
            .iter()
            .enumerate()
            .map(|(k, v)| (v - fb[k + 1000]).abs())
            .fold(0.0, f64::max);
        assert!(df < 1e-6, "{c}: forces differ by {df} N");
    }
}

/// 0.1·(step response of the CTMS bus), SciPy 1.x, sampled at 1 ms:
/// ```python
/// M1,M2,K1,K2,b1,b2 = 2500,320,80000,500000,350,15020
/// den = polysub(polymul([M1,b1,K1],[M2,b1+b2,K1+K2]), polymul([b1,K1],[b1,K1]))
/// G2 = lti([-M1*b2, -M1*K2, 0, 0], den)            # (X1 − X2)/W, the tutorial's G2
/// X2 = lti(polymul([b2, K2], [M1, b1, K1]), den)   # X2/W (wheel)
/// t, y = step(G, T=arange(0, 3.0005, 0.001)); 0.1*y[i]
/// ```
const BUS_T: [f64; 8] = [0.001, 0.01, 0.05, 0.1, 0.5, 1.0, 2.0, 3.0];
const BUS_TRAVEL: [f64; 8] = [
    -0.004657951509577152,
    -0.042707540867435737,
    -0.11033989303320074,
    -0.078294446454738,
    0.07371832063982912,
    -0.04281577470822497,
    0.03105574967605204,
    0.06289025136842681,
];
const BUS_WHEEL: [f64; 8] = [
    0.004658303350332187,
    0.04276247522390956,
    0.11319194374362314,
    0.09201101540239094,
    0.11094591565454791,
    0.0945984172236129,
    0.10634643739185537,
    0.11016427017489999,
];

#[test]
fn bus_step_matches_the_ctms_transfer_function() {
    let s = run(
        pack_model("bus.toml"),
        step_sim("step:height=0.1", 3.0, None),
    );
    let travel = s.output("travel").unwrap();
    let wheel = s.output("wheel").unwrap();
    assert_eq!(travel[0], 0.0);
    for (i, t) in BUS_T.iter().enumerate() {
        let k = (t / 1e-3).round() as usize;
        assert!(
            (travel[k] - BUS_TRAVEL[i]).abs() < 1e-12,
            "travel({t}) = {} vs {}",
            travel[k],
            BUS_TRAVEL[i]
        );
        assert!(
            (wheel[k] - BUS_WHEEL[i]).abs() < 1e-12,
            "wheel({t}) = {} vs {}",
            wheel[k],
            BUS_WHEEL[i]
        );
    }
    // the wheel velocity jumps by b2·h/M2 = 15020·0.1/320 = 4.69375 m/s at the step
    let v = s.output("wheel_velocity").unwrap();
    assert!(
        (v[0] - 4.69375).abs() < 1e-12,
        "wheel velocity(0) = {}",
        v[0]
    );
}

#[test]
fn step_between_samples_is_exact() {
    // a step at 0.5 ms on the 1 ms grid: the samples are the step response at t − 0.5 ms.
    // SciPy: t, y = step(G, T=arange(0, 0.1, 0.0005)); 0.1*y[[1, 3, 19, 99]] (G as above)
    let s = run(
        pack_model("bus.toml"),
        step_sim("step:height=0.1,at=0.0005", 0.05, None),
    );
    let want_travel = [
        -0.002338033349038811,
        -0.006959124114550068,
        -0.04080023788080847,
        -0.11034598037785799,
    ];
    let want_wheel = [
        0.0023381184072978393,
        0.0069599417307017455,
        0.040848879534459384,
        0.11312986167241733,
    ];
    let (travel, wheel) = (s.output("travel").unwrap(), s.output("wheel").unwrap());
    assert_eq!(travel[0], 0.0);
    for (i, k) in [1usize, 2, 10, 50].into_iter().enumerate() {
        assert!(
            (travel[k] - want_travel[i]).abs() < 1e-12,
            "travel[{k}] {} vs {}",
            travel[k],
            want_travel[i]
        );
        assert!(
            (wheel[k] - want_wheel[i]).abs() < 1e-12,
            "wheel[{k}] {} vs {}",
            wheel[k],
            want_wheel[i]
        );
    }
}

// ---------------------------------------------------------------- item 10: first-order hold

/// The quarter car's body and wheel over `bump:height=0.05,length=0.5,speed=10,at=0.2`,
/// SciPy `solve_ivp(DOP853, rtol=1e-13, atol=1e-16, max_step=1e-3)` on the continuous bump,
/// integrated piecewise between its ends (x' = A x + B r(t) with ms 290, mu 60, k 16812,
/// c 1000, kt 190000), sampled at these times.
const BUMP_T: [f64; 7] = [0.21, 0.225, 0.25, 0.3, 0.4, 0.6, 1.0];
const BUMP_BODY: [f64; 7] = [
    3.413086525465305e-06,
    0.0002603754680020813,
    0.003589909265494232,
    0.008396677076246207,
    0.00820222343150003,
    0.0002947335850626102,
    -0.0009069284849327888,
];
const BUMP_WHEEL: [f64; 7] = [
    0.0004725509695059937,
    0.012431464943285125,
    0.04818469385964727,
    -0.027782578236665342,
    -0.007177307376124107,
    0.0007883365060778723,
    7.671780956694562e-05,
];
const BUMP: &str = "bump:height=0.05,length=0.5,speed=10,at=0.2";

/// Worst error against the reference at `BUMP_T`, (body, wheel).
fn bump_error(body: &[f64], wheel: &[f64], dt: f64) -> (f64, f64) {
    let mut e = (0.0f64, 0.0f64);
    for (i, t) in BUMP_T.iter().enumerate() {
        let k = (t / dt).round() as usize;
        e.0 = e.0.max((body[k] - BUMP_BODY[i]).abs());
        e.1 = e.1.max((wheel[k] - BUMP_WHEEL[i]).abs());
    }
    e
}

#[test]
fn bump_with_first_order_hold_matches_the_continuous_response() {
    let mut sim = step_sim(BUMP, 1.0, None);
    sim.outputs = vec!["body".into(), "wheel".into()];
    let s = run(builtin("quarter-car"), sim);
    let (eb, ew) = bump_error(s.output("body").unwrap(), s.output("wheel").unwrap(), 1e-3);
    // FOH error O(dt²): SciPy's own FOH at 1 ms is off by ≤ 4.9e-7 (body), 1.4e-5 (wheel)
    assert!(eb < 1e-6 && ew < 2e-5, "FOH error body {eb}, wheel {ew}");

    // the zero-order hold at the same dt lags by dt/2 and fails the same tolerance
    let model = builtin("quarter-car");
    let mech = mechanics::assemble(&model, &model.defaults()).unwrap();
    let ss = StateSpace::from_mechanics(&mech).unwrap();
    let road = RoadSpec::parse(BUMP).unwrap();
    let (phi, gamma) = solve::zoh(&ss.a, &ss.b, 1e-3).unwrap();
    let mut x = DVector::zeros(4);
    let (mut body, mut wheel) = (vec![0.0], vec![0.0]);
    for k in 0..1000 {
        let mut w = DVector::zeros(ss.b.ncols());
        w[0] = road.profile.value(k as f64 * 1e-3);
        x = &phi * &x + &gamma * &w;
        body.push(x[0]);
        wheel.push(x[1]);
    }
    let (zb, zw) = bump_error(&body, &wheel, 1e-3);
    assert!(zw > 5e-4 && zb > 5e-5, "ZOH error body {zb}, wheel {zw}");
}

/// The adaptive solver from rest must not step over a bump: before it the right-hand side is
/// zero, so the error estimate is zero and the step grows fivefold a step; without breakpoints
/// at the bump's edges it stepped from 0.16 s to past the bump (0.2 to 0.25 s) and drew a flat
/// zero response (found on lesson 7's PID page, where the saturated loop runs on rk45).
#[test]
fn rk45_does_not_step_over_a_bump() {
    let mut sim = step_sim(BUMP, 1.0, None);
    sim.outputs = vec!["body".into(), "wheel".into()];
    sim.method = solve::Method::Rk45;
    let s = run(builtin("quarter-car"), sim);
    let (eb, ew) = bump_error(s.output("body").unwrap(), s.output("wheel").unwrap(), 1e-3);
    // rtol 1e-6, atol 1e-9 on a response of 8 mm (body) and 48 mm (wheel)
    assert!(eb < 1e-6 && ew < 1e-6, "rk45 error body {eb}, wheel {ew}");

    // a 5 ms bump (0.1 m at 20 m/s) at 1 s, and the saturating PID loop of lesson 7 over the
    // 0.5 m bump: rk45 against rk4 at a tenth of the time step
    for (road, controller) in [
        ("bump:height=0.05,length=0.1,speed=20,at=1", None),
        (
            "bump:height=0.05,length=0.5,speed=10,at=0.5",
            Some("pid:output=travel,actuator=u,kp=0,ki=0,kd=3000"),
        ),
    ] {
        let peak = |method, dt| {
            let mut sim = step_sim(road, 3.0, controller);
            sim.method = method;
            sim.dt = dt;
            let s = run(builtin("quarter-car"), sim);
            s.output("body")
                .unwrap()
                .iter()
                .fold(0.0f64, |m, v| m.max(v.abs()))
        };
        let (a, b) = (
            peak(solve::Method::Rk45, 1e-3),
            peak(solve::Method::Rk4, 1e-4),
        );
        assert!(b > 1e-4, "{road}: the reference moves ({b})");
        assert!(
            (a - b).abs() <= 1e-3 * b,
            "{road}: rk45 peak {a} vs rk4 {b}"
        );
    }
}

#[test]
fn first_order_hold_error_is_second_order_in_dt() {
    // against a very fine exact run (dt = 0.05 ms), at common samples
    let fine = {
        let mut sim = step_sim(BUMP, 0.6, None);
        sim.dt = 5e-5;
        sim.outputs = vec!["wheel".into()];
        run(builtin("quarter-car"), sim)
    };
    let err = |dt: f64| {
        let mut sim = step_sim(BUMP, 0.6, None);
        sim.dt = dt;
        sim.outputs = vec!["wheel".into()];
        let s = run(builtin("quarter-car"), sim);
        let stride = (dt / 5e-5).round() as usize;
        let (y, yf) = (s.output("wheel").unwrap(), fine.output("wheel").unwrap());
        y.iter()
            .enumerate()
            .map(|(k, v)| (v - yf[k * stride]).abs())
            .fold(0.0, f64::max)
    };
    let (e1, e2) = (err(2e-3), err(1e-3));
    let ratio = e1 / e2;
    assert!(
        (ratio - 4.0).abs() < 0.3,
        "halving dt: error {e1} → {e2}, ratio {ratio}"
    );
}

// ---------------------------------------------------------------- item 3: stationary start

#[test]
fn stationary_state_of_one_sinusoid_is_the_steady_state_response() {
    // m q'' = −k(q − r) − c(q' − r'), r = Re[â e^{jωt}], state x = [q, q' − (c/m) r].
    // Closed form: Q = (k + jcω)/(k − mω² + jcω)·â; q(0) = Re Q, q'(0) = Re(jωQ).
    let (m, k, c) = (290.0, 15445.0, 1000.0);
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -k / m, -c / m]);
    let b = DMatrix::from_row_slice(2, 1, &[c / m, (k - c * c / m) / m]);
    for (f, amp) in [
        (0.7, Complex::from_polar(0.02, 0.4)),
        (3.0, Complex::new(0.0, -0.01)),
    ] {
        let w: f64 = TAU * f;
        let q = Complex::new(k, c * w) / Complex::new(k - m * w * w, c * w) * amp;
        let want_q = q.re;
        let want_v = (Complex::new(0.0, w) * q).re - c / m * amp.re;
        let x = experiment::stationary_state(&a, &b, &[(w, vec![amp])], &Token::never()).unwrap();
        assert!((x[0] - want_q).abs() < 1e-15, "q(0) {} vs {want_q}", x[0]);
        assert!((x[1] - want_v).abs() < 1e-14, "x2(0) {} vs {want_v}", x[1]);
        // and the free run from there stays on the sinusoid: |q(t)| amplitude |Q|, phase arg Q
        let road = move |t: f64, out: &mut DVector<f64>| {
            out[0] = (amp * Complex::from_polar(1.0, w * t)).re
        };
        let sys = LinearSystem {
            a: &a,
            b: &b,
            input: &road,
        };
        let traj = solve::Exact.solve(&sys, &x, 1e-4, 2.0).unwrap();
        let worst = (0..traj.t.len())
            .map(|i| (traj.x[(0, i)] - (q * Complex::from_polar(1.0, w * traj.t[i])).re).abs())
            .fold(0.0, f64::max);
        // FOH at ωdt ≤ 0.002: interpolation error ~ (ωdt)²/8·|Q| < 1e-8
        assert!(
            worst < 1e-8 * q.norm() / 1e-2,
            "{f} Hz: off the sinusoid by {worst}"
        );
    }
}

/// The run from the stationary start over [0, T] against the same road simulated from rest
/// `t0` seconds earlier (start-up transient decayed): the two agree, up to the FOH error of the
/// road's highest bands.
fn stationary_vs_early_start(model: &str, controller: Option<&str>, t0: f64) -> f64 {
    let model = builtin(model);
    let road = "random:class=C,speed=20,seed=1";
    let (dt, t_end) = (2e-4, 2.0);
    let mut sim = step_sim(road, t_end, controller);
    sim.dt = dt;
    let s = run(model.clone(), sim);

    let mech = mechanics::assemble(&model, &model.defaults()).unwrap();
    let ss = StateSpace::from_mechanics(&mech).unwrap();
    let set = RoadSet::new(
        &[RoadSpec::parse(road).unwrap()],
        &ss.inputs[..ss.n_road],
        &mech.road_x,
        &mech.road_y,
    )
    .unwrap();
    let nr = ss.n_road;
    let input = move |t: f64, w: &mut DVector<f64>| {
        let mut buf = vec![0.0; nr];
        set.eval(t - t0, &mut buf);
        w.fill(0.0);
        for i in 0..nr {
            w[i] = buf[i];
        }
    };
    let shift = (t0 / dt).round() as usize;
    // the road the early run drives over is continuous through t = 0 (the car has been on it
    // for t0 s; it does not switch on at t = 0)
    let (mut before, mut at0) = (
        DVector::zeros(ss.inputs.len()),
        DVector::zeros(ss.inputs.len()),
    );
    input(t0 - dt, &mut before);
    input(t0, &mut at0);
    assert!(
        (&before - &at0).amax() < 5e-3 && at0.amax() > 5e-3,
        "road jumps at t = 0: {before} → {at0}"
    );
    let (x, w) = match controller {
        None => {
            let sys = LinearSystem {
                a: &ss.a,
                b: &ss.b,
                input: &input,
            };
            let tr = solve::Exact
                .solve(&sys, &DVector::zeros(ss.n_states()), dt, t0 + t_end)
                .unwrap();
            (tr.x, tr.w)
        }
        Some(c) => {
            let spec = ControllerSpec::parse(c).unwrap();
            let cl = control::closed_loop(&mech, &ss, &spec, &input).unwrap();
            let x0 = cl.x0(&DVector::zeros(ss.n_states()));
            let tr = solve::Exact
                .solve(cl.dynamics(), &x0, dt, t0 + t_end)
                .unwrap();
            let tr = cl.plant_trajectory(tr);
            (tr.x, tr.w)
        }
    };
    let y = &ss.c * &x + &ss.d * &w;
    // worst difference relative to the output's peak, over the outputs
    let mut worst = 0.0f64;
    for (i, (name, _, v)) in s.outputs.iter().enumerate() {
        assert_eq!(&ss.outputs[i], name);
        let peak = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let d = v
            .iter()
            .enumerate()
            .map(|(k, val)| (val - y[(i, k + shift)]).abs())
            .fold(0.0, f64::max);
        worst = worst.max(d / peak);
    }
    worst
}

#[test]
fn random_road_starts_stationary() {
    let d = stationary_vs_early_start("quarter-car", None, 30.0);
    assert!(d < 3e-5, "quarter car: worst difference {d} of the peak");
    // four inputs, the rear ones delayed by wheelbase/speed, left and right on two tracks
    let d = stationary_vs_early_start("full-car", None, 30.0);
    assert!(d < 3e-5, "full car: worst difference {d} of the peak");
}

#[test]
fn random_road_starts_stationary_with_controllers() {
    for c in [
        "pid:output=travel,kp=2000,ki=20000,kd=300,umax=none",
        "lqr:weights=travel:1000;body_velocity:1000;tire_deflection:1000;wheel_velocity:1000,r=0.03,umax=none",
    ] {
        let d = stationary_vs_early_start("quarter-car", Some(c), 30.0);
        assert!(d < 3e-5, "{c}: worst difference {d} of the peak");
    }
}

#[test]
fn random_road_tyre_deflection_at_start_is_not_the_road_height() {
    let s = run(
        builtin("quarter-car"),
        step_sim("random:class=C,speed=20,seed=1", 5.0, None),
    );
    let td = s.output("tire_deflection").unwrap();
    let rms = (td.iter().map(|v| v * v).sum::<f64>() / td.len() as f64).sqrt();
    // the road is 2.46 cm at t = 0 (class C, seed 1); the tyre deflects like any other time
    assert!(td[0].abs() < 3.0 * rms, "td(0) = {} vs rms {rms}", td[0]);
}
