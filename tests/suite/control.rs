//! Tests of `control`: the Riccati solver against closed-form cases and by its residual, the
//! thesis LQR design against the independent Python values, the PID closed loop against a
//! hand-derived characteristic polynomial, force limits, errors, and a snapshot of the
//! comparison table.

use clap::Parser;
use nalgebra::{Complex, DMatrix, DVector};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use std::sync::Arc;
use suspension_lab::cancel::Token;
use suspension_lab::catalog::Catalog;
use suspension_lab::cli::{self, Cli};
use suspension_lab::control::{self, care, ControlError, Controller, ControllerSpec};
use suspension_lab::lti::StateSpace;
use suspension_lab::mechanics;
use suspension_lab::model::Model;

fn quarter_car() -> (Arc<Model>, StateSpace) {
    let cat = Catalog::builtin().expect("built-in models load");
    let model = cat.get("quarter-car").expect("quarter-car ships");
    let mech = mechanics::assemble(&model, &model.defaults()).expect("assembles");
    let ss = StateSpace::from_mechanics(&mech).expect("state space");
    (model, ss)
}

fn lqr_spec(text: &str) -> control::LqrSpec {
    match ControllerSpec::parse(text).expect("valid spec").controller {
        Controller::Lqr(l) => l,
        other => panic!("expected lqr, got {other:?}"),
    }
}

fn run_cli(args: &[&str]) -> (i32, String, String) {
    let cli = Cli::try_parse_from(std::iter::once("suspension-lab").chain(args.iter().copied()))
        .expect("arguments parse");
    let cat = Catalog::builtin().expect("catalog");
    let (mut out, mut err) = (Vec::new(), Vec::new());
    let code = cli::run_command(
        cli.command.as_ref().expect("a subcommand"),
        &cat,
        &mut out,
        &mut err,
    );
    (
        code,
        String::from_utf8(out).expect("utf8"),
        String::from_utf8(err).expect("utf8"),
    )
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

// ---------------------------------------------------------------- Riccati: closed forms

/// Scalar CARE `2ap − b²p²/r + q = 0`: the stabilising root is `p = (a + √(a² + b²q/r))·r/b²`.
#[test]
fn scalar_care_matches_closed_form() {
    for &(a, b, q, r) in &[
        (1.0, 1.0, 1.0, 1.0),
        (-2.0, 0.5, 3.0, 0.1),
        (5.0, 2.0, 0.0, 1.0),
        (0.0, 1.0, 4.0, 2.0),
    ] {
        let s = care::solve(
            &DMatrix::from_element(1, 1, a),
            &DMatrix::from_element(1, 1, b),
            &DMatrix::from_element(1, 1, q),
            &DMatrix::from_element(1, 1, r),
            &Token::never(),
        )
        .expect("solvable");
        let p = (a + (a * a + b * b * q / r).sqrt()) * r / (b * b);
        assert!(
            rel(s.p[(0, 0)], p) < 1e-13,
            "a={a}: P = {} vs {p}",
            s.p[(0, 0)]
        );
        // closed loop a − b²p/r = −√(a² + b²q/r)
        assert!(
            rel(
                s.closed_loop_eigenvalues[0].re,
                -(a * a + b * b * q / r).sqrt()
            ) < 1e-12
        );
    }
}

/// Double integrator `A = [[0,1],[0,0]]`, `B = [0;1]`, `Q = I`, `R = 1`: `P = [[√3, 1], [1, √3]]`,
/// `K = [1, √3]` (e.g. Anderson & Moore, *Optimal Control*, the standard worked example).
#[test]
fn double_integrator_care() {
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
    let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
    let s = care::solve(
        &a,
        &b,
        &DMatrix::identity(2, 2),
        &DMatrix::identity(1, 1),
        &Token::never(),
    )
    .expect("solvable");
    let r3 = 3f64.sqrt();
    let want = DMatrix::from_row_slice(2, 2, &[r3, 1.0, 1.0, r3]);
    assert!((&s.p - &want).amax() < 1e-14, "P = {}", s.p);
    assert!((s.k[(0, 0)] - 1.0).abs() < 1e-14 && (s.k[(0, 1)] - r3).abs() < 1e-14);
    assert!(s.residual < 1e-14);
}

/// Each failure of the Riccati solver named for what it is, on a case built to have it (the
/// iteration limits and the residual tolerance are the unit tests' in src/control/care.rs).
#[test]
fn unstabilisable_system_is_refused() {
    let never = Token::never();
    // an unstable mode (eigenvalue +1) that the input cannot reach: H has eigenvalues ±1 (twice),
    // clear of the axis, and its stable subspace [0 0; 0 *] has no [I; P] form
    let a = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]);
    let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
    let e = care::solve(
        &a,
        &b,
        &DMatrix::identity(2, 2),
        &DMatrix::identity(1, 1),
        &never,
    )
    .expect_err("not stabilisable");
    assert_eq!(e, care::CareError::NotStabilisable, "{e}");
    assert!(e.to_string().contains("not stabilisable"), "{e}");
    // an undamped, unobserved, uncontrollable oscillator (λ = ±j): H = diag(A, −Aᵀ) has ±j twice
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0]);
    let b = DMatrix::zeros(2, 1);
    let e = care::solve(
        &a,
        &b,
        &DMatrix::zeros(2, 2),
        &DMatrix::identity(1, 1),
        &never,
    )
    .expect_err("axis eigenvalues");
    let care::CareError::ImaginaryAxis(which) = &e else {
        panic!("{e}")
    };
    // ±1j listed, with the margin 1e-8·(1 + 1)
    assert!(which.contains("± 1j"), "{which}");
    assert!(which.contains("2e-8"), "{which}");
    assert!(e.to_string().contains("imaginary axis"), "{e}");
    // R = 0 and an indefinite R (eigenvalues 3 and −1)
    let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
    let e = care::solve(
        &a,
        &b,
        &DMatrix::identity(2, 2),
        &DMatrix::zeros(1, 1),
        &never,
    )
    .expect_err("R = 0");
    assert_eq!(e, care::CareError::RNotPositive);
    let b2 = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 1.0]);
    let r = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
    let e = care::solve(&a, &b2, &DMatrix::identity(2, 2), &r, &never).expect_err("R indefinite");
    assert_eq!(e, care::CareError::RNotPositive);
}

/// A cancelled token stops the solve before its first sign iteration: `Cancelled`, distinct
/// from every failure, and `lqr` passes it on as `ControlError::Cancelled`.
#[test]
fn cancelled_riccati_solve_is_not_a_failure() {
    let token = Token::new();
    token.cancel();
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 0.0, 0.0]);
    let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
    let e = care::solve(
        &a,
        &b,
        &DMatrix::identity(2, 2),
        &DMatrix::identity(1, 1),
        &token,
    )
    .expect_err("cancelled");
    assert_eq!(
        e,
        care::CareError::Cancelled(suspension_lab::cancel::Cancelled)
    );
    let (_, ss) = quarter_car();
    let e = control::lqr(
        &ss,
        &lqr_spec("lqr:weights=travel:1000,r=0.03"),
        "quarter-car",
        &token,
    )
    .expect_err("cancelled");
    assert!(e.is_cancelled(), "{e}");
}

#[test]
fn lyapunov_solver_residual() {
    let a = DMatrix::from_row_slice(3, 3, &[-1.0, 2.0, 0.0, -3.0, -0.5, 1.0, 0.2, 0.0, -2.0]);
    let c = DMatrix::from_row_slice(3, 3, &[2.0, 0.5, 0.0, 0.5, 1.0, 0.1, 0.0, 0.1, 3.0]);
    let x = care::lyapunov(&a, &c).expect("unique solution");
    let res = a.transpose() * &x + &x * &a + &c;
    assert!(res.norm() < 1e-13 * c.norm(), "residual {}", res.norm());
}

fn random_system() -> impl Strategy<Value = (usize, usize, Vec<f64>, Vec<f64>, Vec<f64>, f64)> {
    (1usize..=6, 1usize..=3).prop_flat_map(|(n, m)| {
        (
            Just(n),
            Just(m),
            proptest::collection::vec(-3.0f64..3.0, n * n),
            proptest::collection::vec(-2.0f64..2.0, n * m),
            proptest::collection::vec(-1.0f64..1.0, n * n),
            0.01f64..10.0,
        )
    })
}

proptest! {
    #![proptest_config(Config { cases: 32, rng_seed: RngSeed::Fixed(20240607), failure_persistence: None, ..Config::default() })]

    /// Random (generically controllable) systems, Q = CᵀC + 0.01 I > 0: residual < 1e-9 and a
    /// stable closed loop; P symmetric positive definite.
    #[test]
    fn random_care_residual_and_stability((n, m, av, bv, cv, r) in random_system()) {
        let a = DMatrix::from_row_slice(n, n, &av);
        let b = DMatrix::from_row_slice(n, m, &bv);
        let c = DMatrix::from_row_slice(n, n, &cv);
        let q = c.transpose() * &c + DMatrix::identity(n, n) * 0.01;
        let rm = DMatrix::identity(m, m) * r;
        let s = care::solve(&a, &b, &q, &rm, &Token::never()).expect("random systems are stabilisable almost surely");
        prop_assert!(s.residual < 1e-9, "residual {}", s.residual);
        prop_assert!(s.closed_loop_eigenvalues.iter().all(|l| l.re < 0.0));
        prop_assert!((&s.p - s.p.transpose()).amax() <= 1e-12 * s.p.amax());
        prop_assert!(s.p.clone().cholesky().is_some(), "P must be positive definite");
    }
}

// ---------------------------------------------------------------- LQR on the quarter car

/// Thesis 002 sec. 3.3.2: Q = 1000·I on [travel, body_velocity, tire_deflection,
/// wheel_velocity], R = 0.03. Reference: tests/reference/values.md, section "Quarter car: LQR",
/// Design 1, produced by `python3 tests/reference/quarter_car.py` (scipy.linalg.solve_continuous_are).
#[test]
fn thesis_design_matches_python() {
    let (_, ss) = quarter_car();
    let d = control::lqr(
        &ss,
        &lqr_spec("lqr:weights=travel:1000;body_velocity:1000;tire_deflection:1000;wheel_velocity:1000,r=0.03"),
        "quarter-car",
        &Token::never(),
    )
    .expect("design");
    let k_ref = [
        0.9913261541098469,
        -115.97312254650868,
        19.710553575336505,
        -15.932440592265706,
    ];
    for (j, kr) in k_ref.iter().enumerate() {
        assert!(
            rel(d.k[(0, j)], *kr) < 1e-9,
            "K[{j}] = {} vs {kr}",
            d.k[(0, j)]
        );
    }
    let p_ref = [
        [
            9971.540773498149,
            -8065.8993490901685,
            97.14419609378696,
            18.314412114420268,
        ],
        [
            -8065.8993490901685,
            103507.24062120788,
            -1097.0253538588772,
            -18.2191422836383,
        ],
        [
            97.14419609378696,
            -1097.0253538588772,
            179.7591578367782,
            1.7125534616587514,
        ],
        [
            18.314412114420268,
            -18.2191422836383,
            1.7125534616587514,
            29.0327144719387,
        ],
    ];
    for (i, row) in p_ref.iter().enumerate() {
        for (j, pij) in row.iter().enumerate() {
            assert!((d.p[(i, j)] - pij).abs() < 1e-9 * 103507.0, "P[{i},{j}]");
        }
    }
    assert!(d.riccati_residual < 1e-9);
    // closed-loop eigenvalues (the same file); the core's Schur-based eigenvalues agree to ~1e-9
    let ev_ref = [
        (-1.498700566338586, 7.193288789254458),
        (-8.725524749359032, 57.657118376856936),
    ];
    for (re, im) in ev_ref {
        let hit = d
            .closed_loop_eigenvalues
            .iter()
            .any(|l| (l.re - re).abs() < 1e-7 && (l.im.abs() - im).abs() < 1e-7);
        assert!(
            hit,
            "eigenvalue {re} ± {im}j not found in {:?}",
            d.closed_loop_eigenvalues
        );
    }
}

/// Design 2 of tests/reference/values.md ("Quarter car: LQR", same command):
/// Q_y = diag(travel 1e5, body_velocity 1e4, tire_deflection 1e5, wheel_velocity 0), R = 1e-4.
#[test]
fn second_design_matches_python() {
    let (_, ss) = quarter_car();
    let d = control::lqr(
        &ss,
        &lqr_spec(
            "lqr:weights=travel:1e5;body_velocity:1e4;tire_deflection:1e5;wheel_velocity:0,r=1e-4",
        ),
        "quarter-car",
        &Token::never(),
    )
    .expect("design");
    let k_ref = [
        19002.010442841816,
        -32526.40922598536,
        9653.626036328347,
        24.23610722850255,
    ];
    for (j, kr) in k_ref.iter().enumerate() {
        assert!(
            rel(d.k[(0, j)], *kr) < 1e-9,
            "K[{j}] = {} vs {kr}",
            d.k[(0, j)]
        );
    }
    let reals = [-3.865493956962235, -30.193978419696286];
    for re in reals {
        assert!(
            d.closed_loop_eigenvalues
                .iter()
                .any(|l| (l.re - re).abs() < 1e-7 && l.im.abs() < 1e-7),
            "{re}"
        );
    }
}

/// The cross term: with body_accel (which depends on u through D) in the cost, the closed-loop
/// cost from x0 is x0ᵀ P x0. Check it independently: the closed-loop cost matrix X solves
/// `A_clᵀX + XA_cl + (Q − NK − KᵀNᵀ + KᵀRK) = 0`; X must equal P, and a perturbed gain costs more.
#[test]
fn cross_term_is_optimal() {
    let (_, ss) = quarter_car();
    let d = control::lqr(
        &ss,
        &lqr_spec("lqr:weights=body_accel:1;travel:100;tire_deflection:10000,r=1.1e-7"),
        "quarter-car",
        &Token::never(),
    )
    .expect("design");
    assert!(
        d.n_cross.amax() > 0.0,
        "body_accel has a feed-through, so N ≠ 0"
    );
    let bu = ss.b.columns(ss.n_road, 1).into_owned();
    let cost = |k: &DMatrix<f64>| {
        let acl = &ss.a - &bu * k;
        let w = &d.q_state - &d.n_cross * k - k.transpose() * d.n_cross.transpose()
            + k.transpose() * &d.r_total * k;
        care::lyapunov(&acl, &w).expect("stable closed loop")
    };
    let x = cost(&d.k);
    assert!(
        (&x - &d.p).amax() < 1e-8 * d.p.amax(),
        "cost matrix differs from P"
    );
    let x0 = DVector::from_row_slice(&[0.01, 0.0, 0.0, 0.1]);
    let j0 = (x0.transpose() * &x * &x0)[0];
    for dk in [-0.05, 0.05] {
        let kp = &d.k * (1.0 + dk);
        let j = (x0.transpose() * cost(&kp) * &x0)[0];
        assert!(j > j0, "perturbed gain {dk}: J = {j} <= {j0}");
    }
}

#[test]
fn full_car_four_actuators() {
    let (code, out, err) = run_cli(&[
        "lqr",
        "full-car",
        "--weight",
        "body_accel=1",
        "--weight",
        "fr_travel=100",
        "--weight",
        "fl_travel=100",
        "--weight",
        "rr_travel=100",
        "--weight",
        "rl_travel=100",
        "--weight",
        "pitch=100",
        "--weight",
        "roll=100",
        "--r",
        "1.1e-7",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    assert_eq!(v["states"].as_array().map(|a| a.len()), Some(14));
    assert_eq!(v["k"].as_array().map(|a| a.len()), Some(4));
    assert!(v["riccati_residual"].as_f64().expect("residual") < 1e-9);
    let eigs = v["closed_loop_eigenvalues"].as_array().expect("eigs");
    assert_eq!(eigs.len(), 14);
    assert!(eigs.iter().all(|e| e[0].as_f64().expect("re") < 0.0));
}

#[test]
fn lqr_json_contract() {
    let (code, out, err) = run_cli(&[
        "lqr",
        "quarter-car",
        "--weight",
        "travel=1000",
        "--weight",
        "body_velocity=1000",
        "--weight",
        "tire_deflection=1000",
        "--weight",
        "wheel_velocity=1000",
        "--r",
        "0.03",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    for key in [
        "model",
        "states",
        "k",
        "closed_loop_eigenvalues",
        "riccati_residual",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(
        v["states"],
        serde_json::json!(["body", "wheel", "body_velocity", "wheel_velocity"])
    );
    assert!(rel(v["k"][0][1].as_f64().expect("k"), -115.97312254650868) < 1e-9);
}

// ---------------------------------------------------------------- PID

/// A 1-DOF mass on a spring to the road with a damper and an actuator to ground:
/// `m x'' + c x' + k x = k r + u`.
const ONE_DOF: &str = r#"
format_version = 1
id = "one-dof"
title = "Mass-spring-damper"
source = "test fixture"
description = "m x'' + c x' + k x = k r + u"

[parameters]
m = { value = 2, unit = "kg", label = "mass", min = 0.1, max = 10, step = 0.1 }
c = { value = 3, unit = "N s/m", label = "damping", min = 0, max = 100, step = 1 }
k = { value = 50, unit = "N/m", label = "stiffness", min = 1, max = 1000, step = 1 }

[[bodies]]
id = "mass"
mass = "m"

[[roads]]
id = "road"
x = 0

[[tyres]]
id = "spring"
point = "mass"
road = "road"
k = "k"

[[dampers]]
id = "damper"
from = "mass"
to = "ground"
c = "c"

[[actuators]]
id = "u"
from = "mass"
to = "ground"

[outputs]
x = "x(mass)"
v = "v(mass)"
"#;

fn one_dof_closed_loop(spec: &str) -> Result<DMatrix<f64>, ControlError> {
    let model = Model::parse(ONE_DOF, "one-dof.toml").expect("fixture parses");
    let mech = mechanics::assemble(&model, &model.defaults()).expect("assembles");
    let ss = StateSpace::from_mechanics(&mech).expect("ss");
    let road = |_t: f64, w: &mut DVector<f64>| w.fill(0.0);
    let spec = ControllerSpec::parse(spec)?;
    control::closed_loop(&mech, &ss, &spec, &road).map(|cl| cl.a_closed.clone())
}

fn eig(a: &DMatrix<f64>) -> Vec<Complex<f64>> {
    suspension_lab::lti::eigenvalues(a).expect("eigenvalues")
}

/// P only: `m s² + c s + (k + Kp) = 0`, roots `(−c ± √(c² − 4m(k + Kp)))/2m`.
#[test]
fn pid_proportional_closed_form() {
    let (m, c, k, kp): (f64, f64, f64, f64) = (2.0, 3.0, 50.0, 30.0);
    let a = one_dof_closed_loop("pid:output=x,kp=30").expect("stable");
    assert_eq!(
        a.nrows(),
        2,
        "no integrator or filter states without ki, kd"
    );
    let disc = c * c - 4.0 * m * (k + kp);
    let want = Complex::new(-c / (2.0 * m), (-disc).sqrt() / (2.0 * m));
    let ev = eig(&a);
    assert!(
        ev.iter().any(|l| (l - want).norm() < 1e-10),
        "{ev:?} vs {want}"
    );
}

/// Full PID with the derivative filter: `u = −(Kp + Ki/s + Kd s/(tf s + 1)) X` on
/// `(m s² + c s + k) X = U` gives `s(tf s + 1)(m s² + c s + k) + Kp s(tf s + 1) + Ki(tf s + 1) + Kd s² = 0`,
/// a quartic; every eigenvalue of the augmented A must be a root, and Vieta's sum and product
/// must match.
#[test]
fn pid_characteristic_polynomial() {
    let (m, c, k) = (2.0, 3.0, 50.0);
    let (kp, ki, kd, tf) = (40.0, 60.0, 5.0, 0.01);
    let a = one_dof_closed_loop("pid:output=x,kp=40,ki=60,kd=5,tf=0.01").expect("stable");
    assert_eq!(a.nrows(), 4);
    // coefficients of s⁴ .. s⁰
    let p = [
        tf * m,
        tf * c + m,
        tf * k + c + kp * tf + kd,
        k + kp + ki * tf,
        ki,
    ];
    let ev = eig(&a);
    for l in &ev {
        let val = p
            .iter()
            .fold(Complex::new(0.0, 0.0), |acc, ci| acc * l + ci);
        let scale: f64 = p
            .iter()
            .enumerate()
            .map(|(i, ci)| ci.abs() * l.norm().powi(4 - i as i32))
            .sum();
        assert!(val.norm() < 1e-10 * scale, "p({l}) = {val}");
    }
    let sum: Complex<f64> = ev.iter().sum();
    let prod: Complex<f64> = ev.iter().product();
    assert!(rel(sum.re, -p[1] / p[0]) < 1e-10 && sum.im.abs() < 1e-8);
    assert!(rel(prod.re, p[4] / p[0]) < 1e-9);
}

/// Regulation to the static equilibrium: a road step moves the mass to x = r (DC gain 1) and
/// the PID with integral action ends with zero force and no fight against the new ride height.
#[test]
fn pid_regulates_to_static_equilibrium() {
    let (code, out, err) = run_cli(&[
        "simulate",
        "quarter-car",
        "--road",
        "step:height=0.05",
        "--controller",
        "pid:output=body,kp=20000,ki=20000,kd=1500,umax=none",
        "--t-end",
        "10",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    let body = v["series"]["body"].as_array().expect("body");
    let last = body.last().and_then(|x| x.as_f64()).expect("number");
    assert!((last - 0.05).abs() < 1e-4, "body ends at {last}");
    let f = v["forces"]["u"].as_array().expect("forces");
    let f_end = f.last().and_then(|x| x.as_f64()).expect("number");
    assert!(f_end.abs() < 1.0, "final force {f_end} N");
}

#[test]
fn force_limit_clamps_and_warns() {
    let (code, out, err) = run_cli(&[
        "simulate",
        "quarter-car",
        "--road",
        "step:height=0.1",
        "--controller",
        "pid:output=travel,kp=100000,kd=5000,umax=500",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("force limit 500 N") && err.contains("rk45"),
        "{err}"
    );
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    let f = v["forces"]["u"].as_array().expect("forces");
    let peak = f
        .iter()
        .filter_map(|x| x.as_f64())
        .fold(0.0f64, |a, b| a.max(b.abs()));
    assert!(peak <= 500.0 + 1e-9 && peak > 499.0, "peak force {peak}");
}

/// The same saturated loop with every solver: rk4 and rk45 agree.
#[test]
fn saturated_loop_solvers_agree() {
    let get = |method: &str| {
        let (code, out, err) = run_cli(&[
            "simulate",
            "quarter-car",
            "--road",
            "step:height=0.1",
            "--controller",
            "pid:output=travel,kp=50000,ki=1000,kd=3000,umax=800",
            "--method",
            method,
            "--output",
            "body",
            "--json",
        ]);
        assert_eq!(code, 0, "{method}: {err}");
        let v: serde_json::Value = serde_json::from_str(&out).expect("json");
        v["series"]["body"]
            .as_array()
            .expect("body")
            .iter()
            .filter_map(|x| x.as_f64())
            .collect::<Vec<f64>>()
    };
    let a = get("rk45");
    let b = get("rk4");
    let diff = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(diff < 1e-4, "rk45 vs rk4 differ by {diff} m");
}

#[test]
fn absurd_pid_is_reported_unstable() {
    let (code, out, err) = run_cli(&[
        "simulate",
        "quarter-car",
        "--road",
        "step:height=0.05",
        "--controller",
        "pid:output=body,kp=1e7,kd=1e5",
    ]);
    assert_ne!(code, 0);
    assert!(err.contains("closed loop is unstable"), "{err}");
    assert!(err.contains("lower the gains"), "{err}");
    assert!(!out.contains("NaN") && !out.contains("inf"), "{out}");
    let (code, _, err) = run_cli(&[
        "compare",
        "quarter-car",
        "--road",
        "step:height=0.05",
        "--controller",
        "pid:output=travel,kp=-1e6",
    ]);
    assert_ne!(code, 0);
    assert!(
        err.contains("closed loop is unstable") && err.contains("121.7"),
        "{err}"
    );
}

#[test]
fn spec_errors_are_clear() {
    let e = ControllerSpec::parse("pid:output=travel,kq=1").expect_err("unknown key");
    assert!(
        e.to_string().contains("unknown key 'kq'") && e.to_string().contains("did you mean 'kp'"),
        "{e}"
    );
    let e = ControllerSpec::parse("pid:kp=1").expect_err("no output");
    assert!(e.to_string().contains("output=NAME"), "{e}");
    let e = ControllerSpec::parse("lqr:weights=travel:1000").expect_err("no r");
    assert!(e.to_string().contains("r=R"), "{e}");
    let e = ControllerSpec::parse("mpc:x=1").expect_err("kind");
    assert!(
        e.to_string()
            .contains("use pid, lqr, skyhook or groundhook"),
        "{e}"
    );
    let e = ControllerSpec::parse("pid:output=travel,kp=abc").expect_err("number");
    assert!(e.to_string().contains("'abc' is not a number"), "{e}");
    let (code, _, err) = run_cli(&[
        "simulate",
        "quarter-car",
        "--controller",
        "pid:output=travle,kp=100",
    ]);
    assert_ne!(code, 0);
    assert!(err.contains("did you mean 'travel'"), "{err}");
    let (code, _, err) = run_cli(&[
        "simulate",
        "half-car",
        "--controller",
        "pid:output=heave,kp=100",
    ]);
    assert_ne!(code, 0);
    assert!(err.contains("no actuators"), "{err}");
}

// ---------------------------------------------------------------- comparison

/// The acceptance comparison: passive, a skyhook-like PID on body velocity, the thesis LQR and
/// the Bryson-rule LQR, quarter car, road step 0.3 m at 1 s (numbers at 4 significant digits).
#[test]
fn comparison_table_snapshot() {
    let (code, out, err) = run_cli(&[
        "compare", "quarter-car", "--road", "step:height=0.3,at=1",
        "--controller", "pid:output=body_velocity,kp=3000",
        "--controller", "lqr:weights=travel:1000;body_velocity:1000;tire_deflection:1000;wheel_velocity:1000,r=0.03",
        "--controller", "lqr:weights=body_accel:1;travel:100;tire_deflection:10000,r=1.1e-7",
    ]);
    assert_eq!(code, 0, "{err}");
    insta::assert_snapshot!("compare_quarter_car_step", out);
}

#[test]
fn comparison_metrics_are_sensible() {
    let (code, out, err) = run_cli(&[
        "compare",
        "quarter-car",
        "--road",
        "step:height=0.3,at=1",
        "--controller",
        "lqr:weights=body_accel:1;travel:100;tire_deflection:10000,r=1.1e-7",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    let runs = v["runs"].as_array().expect("runs");
    assert_eq!(runs.len(), 2);
    let passive = &runs[0];
    let lqr = &runs[1];
    assert_eq!(passive["force_peak"].as_f64(), Some(0.0));
    // Bryson-rule LQR lowers the RMS body acceleration clearly (> 15 %)
    let (pa, la) = (
        passive["body_accel_rms"].as_f64().expect("n"),
        lqr["body_accel_rms"].as_f64().expect("n"),
    );
    assert!(la < 0.85 * pa, "lqr {la} vs passive {pa}");
    // the step makes a 0.3 m instantaneous tyre deflection in every run
    assert!((passive["tire_deflection_peak"].as_f64().expect("n") - 0.3).abs() < 1e-9);
    // the force respects the actuator's 3000 N limit
    assert!(lqr["force_peak"].as_f64().expect("n") <= 3000.0 + 1e-9);
}

#[test]
fn metric_outputs_by_name() {
    let names = |v: &[&str]| v.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    let full = control::compare::metric_outputs(
        "full-car",
        &names(&[
            "heave",
            "pitch",
            "body_accel",
            "fr_travel",
            "fl_travel",
            "fr_tire_deflection",
            "fl_tire_deflection",
        ]),
    )
    .expect("full car outputs");
    assert_eq!(full.body, "heave");
    assert_eq!(full.travel, names(&["fr_travel", "fl_travel"]));
    let e =
        control::compare::metric_outputs("m", &names(&["body", "travel"])).expect_err("missing");
    assert!(e.to_string().contains("no output 'body_accel'"), "{e}");
}

/// Peak |u| of a quarter-car run on a 5 cm road step at t = 0 with `controller`, N.
fn peak_force_on_step(controller: &str) -> f64 {
    let (code, out, err) = run_cli(&[
        "simulate",
        "quarter-car",
        "--road",
        "step:height=0.05",
        "--controller",
        controller,
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    v["forces"]["u"]
        .as_array()
        .expect("forces")
        .iter()
        .filter_map(|x| x.as_f64())
        .fold(0.0f64, |a, b| a.max(b.abs()))
}

/// Derivative on measurement: `Kd` on `body` differentiates the body displacement, not the
/// error `body − y_ss(r)` whose set-point jumps with the road step (that gave 25 000 N).
/// `Kd s/(tf s + 1)·body = Kd/(tf s + 1)·body_velocity`: a filtered skyhook damper, close to
/// `kp=500` on `body_velocity`. References: an independent SciPy closed loop, state
/// `[zs, zu, vs, vu, zf]`, `ms vs' = −k(zs−zu) − c(vs−vu) + u`,
/// `mu vu' = k(zs−zu) + c(vs−vu) − kt(zu − r) − u`, `zf' = (zs − zf)/tf`,
/// `u = −Kd (zs − zf)/tf` (resp. `u = −500 vs`), quarter car 290/60 kg, 16812 N/m, 1000 N s/m,
/// 190000 N/m, tf = 1 ms, r = 0.05 m from t = 0, exact ZOH by `scipy.linalg.expm` of
/// `[[A, B h], [0, 0]]·1 ms`, max |u| over the samples t = 0..5 s.
#[test]
fn pid_derivative_acts_on_measurement_no_kick() {
    let kd = peak_force_on_step("pid:output=body,kd=500,umax=none");
    let kp_vel = peak_force_on_step("pid:output=body_velocity,kp=500,umax=none");
    assert!(rel(kd, 174.39580308841752) < 1e-9, "kd on body: {kd} N");
    assert!(
        rel(kp_vel, 174.28820653426186) < 1e-9,
        "kp on velocity: {kp_vel} N"
    );
    // with a much faster filter the two laws coincide
    let fast = peak_force_on_step("pid:output=body,kd=500,tf=1e-6,umax=none");
    assert!(rel(fast, kp_vel) < 1e-3, "{fast} vs {kp_vel}");
}

/// Static wheel loads from the static equilibrium under gravity (g = 9.81 m/s²): the quarter
/// car carries (290 + 60)·9.81 N; the half car's axles share the body as a beam on two
/// supports: front (600·l2/(l1 + l2) + 45)·9.81, rear (600·l1/(l1 + l2) + 45)·9.81 N with
/// l1 = 1.29 m (CG to front), l2 = 1.26 m.
#[test]
fn static_wheel_loads_from_equilibrium() {
    let cat = Catalog::builtin().expect("catalog");
    let loads = |id: &str| {
        let m = cat.get(id).expect("model");
        let mech = mechanics::assemble(&m, &m.defaults()).expect("assembles");
        control::compare::static_tire_loads(&mech).expect("K invertible")
    };
    let q = loads("quarter-car");
    assert_eq!(q.len(), 1);
    assert!(rel(q[0].1, 350.0 * 9.81) < 1e-12, "{q:?}");
    let h = loads("half-car");
    let (l1, l2) = (1.29, 1.26);
    assert!(
        rel(h[0].1, (600.0 * l2 / (l1 + l2) + 45.0) * 9.81) < 1e-12,
        "{h:?}"
    );
    assert!(
        rel(h[1].1, (600.0 * l1 / (l1 + l2) + 45.0) * 9.81) < 1e-12,
        "{h:?}"
    );
}

fn compare_json(road: &str) -> serde_json::Value {
    let (code, out, err) = run_cli(&["compare", "quarter-car", "--road", road, "--json"]);
    assert_eq!(code, 0, "{err}");
    serde_json::from_str(&out).expect("json")
}

fn simulate_output(road: &str, output: &str) -> Vec<f64> {
    let (code, out, err) = run_cli(&[
        "simulate",
        "quarter-car",
        "--road",
        road,
        "--output",
        output,
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    v["series"][output]
        .as_array()
        .expect("series")
        .iter()
        .filter_map(|x| x.as_f64())
        .collect()
}

/// Without tyre damping the dynamic tyre load is k_t·δ: its RMS is k_t·RMS(tire_deflection)
/// (k_t = 190 000 N/m), in % of the static load 350·9.81 N; a tyre lifts off where
/// k_t·δ > 350·9.81 N.
#[test]
fn tyre_load_rms_is_kt_times_rms_deflection() {
    let road = "random:class=C,speed=20,seed=1";
    let v = compare_json(road);
    let d = simulate_output(road, "tire_deflection");
    let rms_d = (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt();
    let run = &v["runs"][0];
    let got = run["tire_load_rms"].as_f64().expect("tire_load_rms");
    assert!(
        rel(got, 190_000.0 * rms_d) < 1e-12,
        "{got} vs {}",
        190_000.0 * rms_d
    );
    let pct = run["tire_load_rms_pct"].as_f64().expect("pct");
    assert!(rel(pct, 100.0 * got / (350.0 * 9.81)) < 1e-12);
    let lift = d.iter().filter(|x| 190_000.0 * **x > 350.0 * 9.81).count() as f64;
    let share = run["lift_off_pct"].as_f64().expect("lift_off_pct");
    assert!((share - 100.0 * lift / d.len() as f64).abs() < 1e-12);
}

/// A 30 cm kerb throws the wheel off the ground (the unloading k_t·δ exceeds the static load
/// 3433.5 N); a 1 cm kerb does not (linear: the largest unloading scales with the height, and
/// the 5 cm kerb's is only just above the static load).
#[test]
fn tyre_lift_off_share_big_vs_small_road() {
    let big = compare_json("step:height=0.3,at=1");
    let small = compare_json("step:height=0.01,at=1");
    let share = |v: &serde_json::Value| v["runs"][0]["lift_off_pct"].as_f64().expect("share");
    assert!(share(&big) > 1.0, "big kerb: {}", share(&big));
    assert_eq!(share(&small), 0.0);
    let d = simulate_output("step:height=0.01,at=1", "tire_deflection");
    let max_unload = d
        .iter()
        .fold(f64::NEG_INFINITY, |a, x| a.max(190_000.0 * x));
    assert!(max_unload < 350.0 * 9.81, "{max_unload}");
}

/// In a comparison every run uses the passive run's settling band: 2 % of the static change
/// of the body (0.05 m step: 0.001 m), or of the passive peak |body| on a bump (static change 0).
#[test]
fn comparison_uses_the_passive_band() {
    for (road, band) in [
        ("step:height=0.05,at=1", Some(0.001)),
        ("bump:height=0.05,length=2,speed=10,at=0.5", None),
    ] {
        let (code, out, err) = run_cli(&[
            "compare",
            "quarter-car",
            "--road",
            road,
            "--controller",
            "pid:output=body_velocity,kp=2000",
            "--json",
        ]);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(&out).expect("json");
        let runs = v["runs"].as_array().expect("runs");
        let b0 = runs[0]["body_settling_band"].as_f64().expect("band");
        let want = band.unwrap_or(0.02 * runs[0]["body_peak"].as_f64().expect("peak"));
        assert!(rel(b0, want) < 1e-12, "{road}: {b0} vs {want}");
        assert_ne!(runs[0]["body_peak"], runs[1]["body_peak"]);
        assert_eq!(runs[1]["body_settling_band"].as_f64(), Some(b0), "{road}");
    }
}

/// On a random road the comparison has no settling time: `null` with status "not_applicable",
/// and "–" in the table.
#[test]
fn comparison_no_settling_on_random_road() {
    let v = compare_json("random:class=C,speed=20,seed=1");
    assert!(v["runs"][0]["body_settling_time"].is_null());
    assert_eq!(v["runs"][0]["body_settling"], "not_applicable");
    let (code, out, _) = run_cli(&[
        "compare",
        "quarter-car",
        "--road",
        "random:class=C,speed=20,seed=1",
    ]);
    assert_eq!(code, 0);
    let row = out
        .lines()
        .find(|l| l.starts_with("body settle"))
        .expect("row");
    assert!(row.contains('–') && !row.contains("10"), "{row}");
}

/// `simulate --json` metrics: an unsettled run has `settling_time: null` and
/// `settling: "not_settled"`; static 1 vs at_t_end 1.0876300408904456 (half car, c = 500, unit
/// front step, t_end 2 s; values.md "Half car: step response", SciPy).
#[test]
fn simulate_json_metrics_not_settled() {
    let (code, out, err) = run_cli(&[
        "simulate",
        "half-car",
        "--set",
        "c=500",
        "--road",
        "front=step:height=1",
        "--output",
        "front_body",
        "--t-end",
        "2",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    let m = &v["metrics"]["front_body"];
    assert!(m["settling_time"].is_null(), "{m}");
    assert_eq!(m["settling"], "not_settled");
    assert_eq!(m["static"].as_f64(), Some(1.0));
    let end = m["at_t_end"].as_f64().expect("at_t_end");
    assert!((end - 1.0876300408904456).abs() < 1e-10, "{end}");
    assert_eq!(v["event"]["kind"], "step");
}

// ------------------------------------------------- LQR weights the actuators cannot act on

/// A bar on two equal tyres and dampers at ±1 m, pushed by one actuator at its centre of mass:
/// the actuator force has no moment about the centre, and the two corners are alike, so the
/// pitch mode is uncontrollable (B_u's pitch row is 0 and heave and pitch do not couple).
const SEE_SAW: &str = r#"
format_version = 1
id = "see-saw"
title = "Bar on two tyres, actuator at the centre"
source = "test fixture"
description = "heave and pitch decoupled; the actuator moves heave only"

[parameters]
m = { value = 100, unit = "kg" }
J = { value = 50, unit = "kg m^2" }
k = { value = 10000, unit = "N/m" }
c = { value = 300, unit = "N s/m" }

[[bodies]]
id = "bar"
mass = "m"
pitch_inertia = "J"
dofs = { heave = "heave", pitch = "pitch" }
points = { front = [1, 0], rear = [-1, 0] }

[[roads]]
id = "front"
x = 1

[[roads]]
id = "rear"
x = -1

[[tyres]]
id = "front_tyre"
point = "bar.front"
road = "front"
k = "k"

[[tyres]]
id = "rear_tyre"
point = "bar.rear"
road = "rear"
k = "k"

[[dampers]]
id = "front_damper"
from = "bar.front"
to = "ground"
c = "c"

[[dampers]]
id = "rear_damper"
from = "bar.rear"
to = "ground"
c = "c"

[[actuators]]
id = "u"
from = "bar"
to = "ground"

[outputs]
heave_out = "x(heave)"
pitch_out = "x(pitch)"
"#;

fn see_saw_file() -> std::path::PathBuf {
    let path = std::env::temp_dir().join(format!("control-see-saw-{}.toml", std::process::id()));
    std::fs::write(&path, SEE_SAW).expect("write the fixture");
    path
}

/// Weight only on the pitch mode, which the actuator cannot move: the optimal K is 0 (P is the
/// pitch mode's Lyapunov solution and BᵀP = 0). `lqr` says so on stderr and in JSON `warnings`;
/// a weight on heave (controllable) gives K ≠ 0 and no warning.
#[test]
fn lqr_weight_on_an_uncontrollable_mode_warns() {
    let path = see_saw_file();
    let file = path.to_str().expect("utf8 path");
    let (code, out, err) = run_cli(&[
        "lqr",
        file,
        "--weight",
        "pitch_out=1000",
        "--r",
        "1e-4",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    let k: Vec<f64> = v["k"][0]
        .as_array()
        .expect("one actuator row")
        .iter()
        .map(|x| x.as_f64().expect("number"))
        .collect();
    assert!(k.iter().all(|x| x.abs() < 1e-9), "K = {k:?}");
    let warnings = v["warnings"].as_array().expect("warnings array");
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    let w = warnings[0].as_str().expect("string");
    assert!(
        w.contains("K = 0") && w.contains("pitch_out") && w.contains("uncontrollable"),
        "{w}"
    );
    assert!(err.contains("warning: K = 0"), "{err}");
    // the text view warns too (on stderr)
    let (code, _, err) = run_cli(&["lqr", file, "--weight", "pitch_out=1000", "--r", "1e-4"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("uncontrollable"), "{err}");
    // a controllable weight: a real gain, no warning, an empty `warnings`
    let (code, out, err) = run_cli(&[
        "lqr",
        file,
        "--weight",
        "heave_out=1000",
        "--r",
        "1e-4",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(err.is_empty(), "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    assert_eq!(v["warnings"], serde_json::json!([]));
    assert!(v["k"][0][0].as_f64().expect("k").abs() > 1.0, "{}", v["k"]);
    // a simulation with the K = 0 design carries the warning too
    let (code, out, err) = run_cli(&[
        "simulate",
        file,
        "--road",
        "step:height=0.01",
        "--t-end",
        "1",
        "--controller",
        "lqr:weights=pitch_out:1000,r=1e-4",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).expect("json");
    let warned = v["warnings"]
        .as_array()
        .expect("warnings")
        .iter()
        .any(|w| w.as_str().is_some_and(|w| w.contains("K = 0")));
    assert!(warned, "{}", v["warnings"]);
    let _ = std::fs::remove_file(&path);
}

// ------------------------------------------------------- messages that match their numbers

/// kp = ki = kd = 1e9 on body_velocity: the derivative filter makes max|λ| ≈ 3.5e9, so the
/// margin 1e-9·(1 + max|λ|) is ≈ 3.5 and eigenvalues such as −0.5 ± 0.866j break it without
/// having Re ≥ 0: the message says the margin (and the rule it broke), never "Re >= 0".
#[test]
fn huge_pid_gains_message_states_the_margin() {
    let (code, _, err) = run_cli(&[
        "simulate",
        "quarter-car",
        "--road",
        "step:height=0.05",
        "--controller",
        "pid:output=body_velocity,kp=1e9,ki=1e9,kd=1e9",
    ]);
    assert_ne!(code, 0);
    assert!(err.contains("closed loop is unstable"), "{err}");
    assert!(err.contains("-0.5 ± 0.86"), "{err}");
    assert!(!err.contains("Re >= 0"), "{err}");
    assert!(
        err.contains("Re λ ≥ −") && err.contains("= −1e-9·(1 + max|λ|)"),
        "{err}"
    );
    let listed = listed_eigenvalues(&err);
    let margin = margin_in(&err);
    // every eigenvalue listed breaks the rule Re λ ≥ −margin, none is listed twice
    assert!(!listed.is_empty());
    for re in &listed {
        assert!(*re >= -margin, "{re} listed, margin {margin}: {err}");
    }
}

/// A clearly unstable loop (the TUI's and docs' example, Re λ > 0 only) keeps the short
/// "have Re >= 0", which is then true.
#[test]
fn unstable_loop_with_positive_real_parts_says_re_at_least_zero() {
    let (code, _, err) = run_cli(&[
        "simulate",
        "quarter-car",
        "--road",
        "step:height=0.05",
        "--controller",
        "pid:output=tire_deflection,kp=1e9,ki=1e9,kd=1e9",
    ]);
    assert_ne!(code, 0);
    assert!(err.contains("have Re >= 0"), "{err}");
    for re in listed_eigenvalues(&err) {
        assert!(re >= 0.0, "{re}: {err}");
    }
}

/// The real parts of "eigenvalues A, B ± Cj, ... have" in a message.
fn listed_eigenvalues(msg: &str) -> Vec<f64> {
    let start = msg.find("eigenvalues ").expect("eigenvalues listed") + "eigenvalues ".len();
    let end = msg[start..].find(" have").expect("have") + start;
    msg[start..end]
        .split(", ")
        .map(|e| {
            let re = e.split(" ± ").next().expect("real part");
            re.parse::<f64>()
                .unwrap_or_else(|_| panic!("{re} in {msg}"))
        })
        .collect()
}

/// `m` of "Re λ ≥ −m (the margin".
fn margin_in(msg: &str) -> f64 {
    let start = msg.find("Re λ ≥ −").expect("margin") + "Re λ ≥ −".len();
    let end = msg[start..].find(' ').expect("space") + start;
    msg[start..end].parse().expect("a number")
}

/// The quarter car with a 1e12 body/wheel mass ratio (ms = 6e13 kg, mu = 60 kg) and a weak PID on
/// travel: the body mode is λ ≈ −c/(2 ms) ± j√(k_eff/ms) ≈ −9e-10 ± 1.2e-4j, inside the margin
/// 1e-9·(1 + max|λ|) ≈ 6e-8 that the wheel hop (max|λ| ≈ 59 rad/s) sets. The message lists
/// only the eigenvalues inside the margin (not the wheel hop), with the margin, and no "Re >= 0".
#[test]
fn extreme_mass_ratio_message_lists_only_what_breaks_the_rule() {
    let model = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models/quarter-car.toml"),
    )
    .expect("the quarter car ships")
    .replace(
        "ms = { value = 290, unit = \"kg\", label = \"Body (sprung) mass\", min = 100, max = 600,",
        "ms = { value = 6e13, unit = \"kg\", label = \"Body (sprung) mass\", min = 100, max = 1e14,",
    );
    assert!(model.contains("6e13"), "the fixture edit applies");
    let path = std::env::temp_dir().join(format!("control-mass-ratio-{}.toml", std::process::id()));
    std::fs::write(&path, model).expect("write");
    let (code, _, err) = run_cli(&[
        "simulate",
        path.to_str().expect("utf8"),
        "--road",
        "step:height=0.05",
        "--controller",
        "pid:output=travel,kp=1",
    ]);
    let _ = std::fs::remove_file(&path);
    assert_ne!(code, 0, "{err}");
    assert!(err.contains("closed loop is unstable"), "{err}");
    assert!(!err.contains("Re >= 0"), "{err}");
    let margin = margin_in(&err);
    assert!(margin > 1e-8 && margin < 1e-7, "{margin}: {err}");
    let listed = listed_eigenvalues(&err);
    assert!(!listed.is_empty(), "{err}");
    for re in listed {
        assert!(re >= -margin && re < 0.0, "{re} vs margin {margin}: {err}");
    }
}

/// `simulate --help` says what the PID computes: the derivative of the measurement y (filtered),
/// not de/dt (src/control/closed_loop.rs: `u = −(Kp e + Ki ∫e dt + β(y − z))`).
#[test]
fn simulate_help_says_the_derivative_acts_on_the_measurement() {
    let e = match Cli::try_parse_from(["suspension-lab", "simulate", "--help"]) {
        Err(e) => e,
        Ok(_) => panic!("--help prints help"),
    };
    let help = e.to_string();
    assert!(!help.contains("de/dt"), "{help}");
    assert!(help.contains("KD dy/dt filtered"), "{help}");
    assert!(
        help.contains("the derivative acts on the measurement y, not on e"),
        "{help}"
    );
}

// ------------------------------------------- one metrics path: lesson table = `compare` CLI

/// Every `compare` directive of the default pack, measured by the lesson's table (the TUI's
/// solve of the directive, `Live` with `compare`) and by the command line's `compare` (the
/// same model, `set`, roads, controllers, method, dt and t_end): the same runs, labels and
/// metrics, bit for bit (both go through `scenario::compare::measure`; the lesson's rows do not
/// carry the controller text, which its table does not show).
#[test]
fn lesson_compare_tables_match_cli_compare_on_the_default_pack() {
    use suspension_lab::lesson::{Block, DirectiveKind, Pack};
    use suspension_lab::scenario::compare::{compare, CompareSpec};
    let (pack, _) = Pack::builtin_with_diagnostics();
    let mut seen = 0;
    for lesson in &pack.lessons {
        for step in &lesson.steps {
            for block in &step.blocks {
                let Block::Directive(d) = block else { continue };
                let DirectiveKind::Compare(c) = &d.kind else {
                    continue;
                };
                let at = format!("{}:{}", lesson.file, d.line);
                assert!(
                    c.simulation.initial.is_empty(),
                    "{at}: `compare` has no --initial"
                );
                let mut live =
                    suspension_lab::tui::live::Live::from_spec_as(c, true).expect("a live table");
                live.solve_here();
                let lesson_rows = live
                    .comparison
                    .clone()
                    .expect("a compare directive has a table")
                    .unwrap_or_else(|e| panic!("{at}: {e}"));
                let params = c.model.params_with(&c.set).expect("set applies");
                let spec = CompareSpec {
                    roads: c.simulation.roads.clone(),
                    controllers: c.controllers.clone(),
                    method: c.methods[0],
                    dt: c.simulation.dt,
                    t_end: c.simulation.t_end,
                    physics: c.simulation.physics,
                };
                let cli = compare(&c.model, &params, &spec).unwrap_or_else(|e| panic!("{at}: {e}"));
                assert_eq!(lesson_rows.len(), c.controllers.len() + 1, "{at}");
                assert_eq!(cli.runs.len(), lesson_rows.len(), "{at}");
                for (mut l, k) in lesson_rows.into_iter().zip(&cli.runs) {
                    assert_eq!(l.controller, None);
                    l.controller.clone_from(&k.controller);
                    assert_eq!(&l, k, "{at}");
                }
                // and the command line itself prints those numbers (JSON round trip)
                let mut args: Vec<String> = vec!["compare".into(), c.model.id.clone()];
                for (n, v) in &c.set {
                    args.extend(["--set".into(), format!("{n}={v}")]);
                }
                for r in &c.simulation.roads {
                    args.extend(["--road".into(), r.text.clone()]);
                }
                for k in &c.controllers {
                    args.extend(["--controller".into(), k.text.clone()]);
                }
                args.extend([
                    "--method".into(),
                    spec.method.name().into(),
                    "--dt".into(),
                    format!("{}", spec.dt),
                    "--t-end".into(),
                    format!("{}", spec.t_end),
                    "--json".into(),
                ]);
                let refs: Vec<&str> = args.iter().map(String::as_str).collect();
                let (code, out, err) = run_cli(&refs);
                assert_eq!(code, 0, "{at}: {err}");
                let v: serde_json::Value = serde_json::from_str(&out).expect("json");
                let printed = v["runs"].as_array().expect("runs");
                assert_eq!(printed.len(), cli.runs.len(), "{at}");
                for (p, k) in printed.iter().zip(&cli.runs) {
                    assert_eq!(p["label"], serde_json::json!(k.label), "{at}");
                    let want = serde_json::to_value(k).expect("serialises");
                    for (key, w) in want.as_object().expect("an object") {
                        match (w.as_f64(), p[key].as_f64()) {
                            (Some(a), Some(b)) => assert!(
                                (a - b).abs() <= 1e-15 * a.abs().max(b.abs()),
                                "{at}: {} {key}: {a} vs {b}",
                                k.label
                            ),
                            _ => assert_eq!(&p[key], w, "{at}: {} {key}", k.label),
                        }
                    }
                }
                seen += 1;
            }
        }
    }
    // lessons/07-pid.md (bump, two PIDs), lessons/08-lqr.md (random road, two LQRs, a PID)
    // and lessons/12-semi-active.md (bump and random road: clipped skyhook and LQR)
    assert_eq!(seen, 4, "the default pack's compare directives");
}

/// A `compare` directive whose `outputs` leave out what the metrics read: before, the lesson's
/// table chose its outputs from what the runs computed ("no output 'body_accel' ... (outputs:
/// body)", blaming the model) while the command line chose from the model. Now both choose from
/// the model; the table says which output the run lacks and where to add it, and `check`
/// reports it at the directive's line (the lab would otherwise show the error only when opened).
#[test]
fn compare_directive_without_the_metric_outputs_is_reported() {
    use suspension_lab::lesson::{check_dir, Block, DirectiveKind, Pack};
    let dir = std::env::temp_dir().join(format!("control-compare-outputs-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    std::fs::write(
        dir.join("pack.toml"),
        "format_version = 1\nid = \"cmp\"\ntitle = \"t\"\nauthor = \"a\"\ndescription = \"d\"\nlessons = [\"01.md\"]\n",
    )
    .expect("pack.toml");
    let lesson = "+++\nid = \"one\"\ntitle = \"One\"\nmodel = \"quarter-car\"\nobjectives = [\"o\"]\nminutes = 1\n+++\n\n# Page\n\nText.\n\n```compare\nroad = [\"step:height=0.05,at=0.5\"]\ncontroller = [\"pid:output=body_velocity,kp=2000\"]\noutputs = [\"body\"]\nt_end = 2\n```\n";
    std::fs::write(dir.join("01.md"), lesson).expect("lesson");
    let report = check_dir(&dir);
    let found = report
        .diagnostics
        .iter()
        .find(|d| d.message.contains("metrics table"));
    let d = found.unwrap_or_else(|| {
        panic!(
            "{:?}",
            report
                .diagnostics
                .iter()
                .map(|d| d.to_string())
                .collect::<Vec<_>>()
        )
    });
    assert!(!d.warning && d.line == 13, "{d}");
    assert!(
        d.message.contains("has no output 'body_accel'") && d.message.contains("`outputs`"),
        "{d}"
    );
    // the lab's table gives the same message
    let (pack, _) = Pack::load_with_diagnostics(&dir);
    let spec = pack.lessons[0].steps[0]
        .blocks
        .iter()
        .find_map(|b| match b {
            Block::Directive(d) => match &d.kind {
                DirectiveKind::Compare(c) => Some(c.clone()),
                _ => None,
            },
            _ => None,
        })
        .expect("the compare directive loads");
    let mut live = suspension_lab::tui::live::Live::from_spec_as(&spec, true).expect("live");
    live.solve_here();
    let e = live
        .comparison
        .clone()
        .expect("a table")
        .expect_err("no body_accel");
    assert!(
        e.to_string()
            .contains("run 'passive' has no output 'body_accel'"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A run that diverges (Euler at dt = 10 ms, five times its 2 ms limit on the quarter car): the
/// command line refused it, while the lesson's table measured it (inf/NaN in the table). Now
/// both refuse it with the same error, naming the run.
#[test]
fn diverged_run_is_an_error_in_the_lesson_table_as_on_the_command_line() {
    use suspension_lab::lesson::{Block, DirectiveKind, Pack};
    let dir = std::env::temp_dir().join(format!("control-compare-diverge-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    std::fs::write(
        dir.join("pack.toml"),
        "format_version = 1\nid = \"div\"\ntitle = \"t\"\nauthor = \"a\"\ndescription = \"d\"\nlessons = [\"01.md\"]\n",
    )
    .expect("pack.toml");
    let lesson = "+++\nid = \"one\"\ntitle = \"One\"\nmodel = \"quarter-car\"\nobjectives = [\"o\"]\nminutes = 1\n+++\n\n# Page\n\nText.\n\n```compare\nroad = [\"step:height=0.05,at=0.5\"]\ncontroller = [\"pid:output=body_velocity,kp=2000\"]\nmethod = \"euler\"\ndt = 0.01\nt_end = 5\n```\n";
    std::fs::write(dir.join("01.md"), lesson).expect("lesson");
    let (pack, _) = Pack::load_with_diagnostics(&dir);
    let _ = std::fs::remove_dir_all(&dir);
    let spec = pack.lessons[0].steps[0]
        .blocks
        .iter()
        .find_map(|b| match b {
            Block::Directive(d) => match &d.kind {
                DirectiveKind::Compare(c) => Some(c.clone()),
                _ => None,
            },
            _ => None,
        })
        .expect("the compare directive loads");
    let mut live = suspension_lab::tui::live::Live::from_spec_as(&spec, true).expect("live");
    live.solve_here();
    let table = live
        .comparison
        .clone()
        .expect("a table")
        .expect_err("diverges");
    let (code, _, err) = run_cli(&[
        "compare",
        "quarter-car",
        "--road",
        "step:height=0.05,at=0.5",
        "--controller",
        "pid:output=body_velocity,kp=2000",
        "--method",
        "euler",
        "--dt",
        "0.01",
        "--t-end",
        "5",
    ]);
    assert_ne!(code, 0);
    assert!(
        table.to_string().contains("euler solution diverged"),
        "{table}"
    );
    assert!(
        err.contains(&table.to_string()),
        "CLI: {err}\ntable: {table}"
    );
}
