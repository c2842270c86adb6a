//! The core against closed forms derived by hand (no other tool involved): a 1-DOF
//! mass-spring-damper, static deflection, energy conservation, integrator orders.

use nalgebra::DVector;
use std::f64::consts::{PI, TAU};
use std::path::Path;
use std::sync::Arc;
use suspension_lab::analysis;
use suspension_lab::cancel::Token;
use suspension_lab::catalog::Catalog;
use suspension_lab::experiment::{
    BodeSpec, Experiment, Kind, Outcome, Series, Simulation, Warning,
};
use suspension_lab::lti::StateSpace;
use suspension_lab::mechanics;
use suspension_lab::model::Model;
use suspension_lab::road::RoadSpec;
use suspension_lab::solve::{self, LinearSystem, Method, Solver};

fn fixture(name: &str) -> Arc<Model> {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/models")
        .join(name);
    Arc::new(Model::load(&p).unwrap())
}

fn builtin(id: &str) -> Arc<Model> {
    Catalog::builtin().unwrap().get(id).unwrap()
}

fn simulate(model: Arc<Model>, sim: Simulation) -> Series {
    match Experiment::new(model, Kind::Simulate(sim)).run().unwrap() {
        Outcome::Series(s) => s,
        _ => unreachable!(),
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

// m = 100 kg, k = 1e4 N/m, c = 200 N s/m: ω_n = 10 rad/s, ζ = 0.1 (hand calculation).
const WN: f64 = 10.0;
const ZETA: f64 = 0.1;

#[test]
fn one_dof_natural_frequency_and_damping_ratio() {
    let m = fixture("one_dof.toml");
    let mech = mechanics::assemble(&m, &m.defaults()).unwrap();
    let ss = StateSpace::from_mechanics(&mech).unwrap();
    let modes = analysis::modes(&mech, &ss, &Token::never()).unwrap();
    assert!(rel(modes.undamped[0].freq_hz, WN / TAU) < 1e-12);
    // mass-normalised: φ² m = 1
    assert!(rel(modes.undamped[0].shape[0], 0.1) < 1e-12);
    let d = &modes.damped[0];
    assert!(rel(d.freq_hz, WN / TAU) < 1e-10, "{}", d.freq_hz);
    assert!(rel(d.damping_ratio, ZETA) < 1e-10, "{}", d.damping_ratio);
    // λ = −ζω_n ± jω_n√(1−ζ²)
    assert!(rel(d.eigenvalue.re, -ZETA * WN) < 1e-10);
    assert!(rel(d.eigenvalue.im, WN * (1.0 - ZETA * ZETA).sqrt()) < 1e-10);
}

#[test]
fn one_dof_step_overshoot_and_peak_time() {
    // Road step of 1 m through the spring: z(s)/r(s) = ω²/(s² + 2ζωs + ω²): overshoot
    // e^(−ζπ/√(1−ζ²)) at t_p = π/(ω√(1−ζ²)).
    let s = simulate(
        fixture("one_dof.toml"),
        Simulation {
            roads: vec![RoadSpec::parse("step:height=1").unwrap()],
            outputs: vec!["z".into()],
            dt: 1e-4,
            t_end: 3.0,
            ..Default::default()
        },
    );
    let z = s.output("z").unwrap();
    let m = analysis::metrics(&s.t, z, s.final_values[0], &s.event);
    let wd = WN * (1.0 - ZETA * ZETA).sqrt();
    let overshoot = (-ZETA * PI / (1.0 - ZETA * ZETA).sqrt()).exp();
    assert!((m.static_value.unwrap() - 1.0).abs() < 1e-12);
    // the exact solver is exact at the samples: peak within the sampling of the grid
    assert!((m.peak - (1.0 + overshoot)).abs() < 1e-6, "peak {}", m.peak);
    assert!((m.peak_time - PI / wd).abs() <= 1e-4, "t_p {}", m.peak_time);
    assert!((m.overshoot_pct.unwrap() - 100.0 * overshoot).abs() < 1e-4);
    // 2 % settling envelope: e^(−ζω t) ≈ 0.02 √(1−ζ²) gives ≈ 3.91 s > 3 s here; check the
    // envelope instead: |z − 1| ≤ e^(−ζωt)/√(1−ζ²) everywhere
    for (t, zi) in s.t.iter().zip(z) {
        assert!((zi - 1.0).abs() <= (-ZETA * WN * t).exp() / (1.0 - ZETA * ZETA).sqrt() + 1e-9);
    }
}

#[test]
fn one_dof_steady_state_sine_amplitude_and_phase() {
    // |G(jω)| = ω_n² / √((ω_n² − ω²)² + (2ζω_nω)²), phase −atan2(2ζω_nω, ω_n² − ω²).
    let f = 2.0;
    let w = TAU * f;
    let mag = WN * WN / ((WN * WN - w * w).powi(2) + (2.0 * ZETA * WN * w).powi(2)).sqrt();
    let phase = -(2.0 * ZETA * WN * w).atan2(WN * WN - w * w);
    let m = fixture("one_dof.toml");
    let mech = mechanics::assemble(&m, &m.defaults()).unwrap();
    let ss = StateSpace::from_mechanics(&mech).unwrap();
    let fr = analysis::bode(&ss, 0, 0, (f, f * 1.0001, 2), &Token::never()).unwrap();
    assert!(rel(10f64.powf(fr.magnitude_db[0] / 20.0), mag) < 1e-10);
    assert!((fr.phase_deg[0].to_radians() - phase).abs() < 1e-10);
    // and from a long simulation (adaptive RK45 so the input is not held): after 30 time
    // constants (1/ζω = 1 s) the transient is e^−30 ≈ 1e-13; fit a·sin + b·cos over 5 periods.
    let s = simulate(
        m,
        Simulation {
            roads: vec![RoadSpec::parse("sine:amplitude=1,freq=2").unwrap()],
            outputs: vec!["z".into()],
            method: Method::Rk45,
            dt: 1e-3,
            t_end: 32.5,
            ..Default::default()
        },
    );
    let z = s.output("z").unwrap();
    let (mut a, mut b, mut n) = (0.0, 0.0, 0.0);
    for (t, zi) in s.t.iter().zip(z) {
        if *t >= 30.0 - 1e-9 && *t < 32.5 - 1e-9 {
            a += zi * (w * t).sin();
            b += zi * (w * t).cos();
            n += 1.0;
        }
    }
    let (a, b) = (2.0 * a / n, 2.0 * b / n);
    let amp = (a * a + b * b).sqrt();
    assert!(rel(amp, mag) < 1e-5, "amplitude {amp} vs {mag}");
    assert!(
        (b.atan2(a) - phase).abs() < 1e-4,
        "phase {} vs {phase}",
        b.atan2(a)
    );
}

#[test]
fn damped_mount_transmissibility_uses_road_velocity() {
    // m z'' + c(z' − r') + k(z − r) = 0: |Z/R| = √(k² + (cω)²)/√((k − mω²)² + (cω)²)
    let m = fixture("base_excited.toml");
    let mech = mechanics::assemble(&m, &m.defaults()).unwrap();
    let ss = StateSpace::from_mechanics(&mech).unwrap();
    let (mm, k, c) = (100.0, 10000.0, 400.0);
    for f in [0.5, 1.59, 3.0, 10.0] {
        let w = TAU * f;
        let t = ((k * k + (c * w).powi(2)) / ((k - mm * w * w).powi(2) + (c * w).powi(2))).sqrt();
        let fr = analysis::bode(&ss, 0, 0, (f, f * 1.001, 2), &Token::never()).unwrap();
        assert!(
            rel(10f64.powf(fr.magnitude_db[0] / 20.0), t) < 1e-10,
            "f = {f}"
        );
    }
    // the velocity output carries the feedthrough: v = x2 + (c/m) r
    assert!(rel(ss.d[(1, 0)], c / mm) < 1e-12);
}

#[test]
fn road_step_lifts_every_body_by_the_step_height() {
    // Static equilibrium: K q = K_r r with r = h on every input ⇒ every heave DOF = h,
    // angles 0 (the road lifts the car rigidly).
    for id in ["quarter-car", "half-car", "mpv-pitch-plane", "full-car"] {
        let model = builtin(id);
        let mech = mechanics::assemble(&model, &model.defaults()).unwrap();
        let h = 0.07;
        let r = DVector::from_element(mech.roads.len(), h);
        let q = mech.k.clone().lu().solve(&(&mech.kr * r)).unwrap();
        for (i, d) in mech.dofs.iter().enumerate() {
            let want = if mech.dof_units[i] == "rad" { 0.0 } else { h };
            assert!((q[i] - want).abs() < 1e-12, "{id}: {d} = {}", q[i]);
        }
        // and the simulation settles there (4 s of a 0.07 m step; body modes ≥ 1 Hz, ζ ≥ 0.2)
        let s = simulate(
            model.clone(),
            Simulation {
                roads: vec![RoadSpec::parse("step:height=0.07").unwrap()],
                t_end: 8.0,
                ..Default::default()
            },
        );
        for ((name, unit, y), fin) in s.outputs.iter().zip(&s.final_values) {
            let last = *y.last().unwrap();
            assert!(
                (last - fin.unwrap()).abs() < 1e-5,
                "{id}: {name} ends at {last}, DC {fin:?}"
            );
            if unit == "m" && (name.ends_with("body") || name.ends_with("wheel") || name == "heave")
            {
                assert!((fin.unwrap() - h).abs() < 1e-12, "{id}: {name}");
            }
        }
    }
}

/// E = ½ q'ᵀ M q' + ½ qᵀ K q for states x = [q, q'] (no tyre damping, road 0).
fn energy(mech: &mechanics::Mechanics, x: &DVector<f64>) -> f64 {
    let n = mech.dofs.len();
    let q = x.rows(0, n);
    let v = x.rows(n, n);
    0.5 * (v.transpose() * &mech.m * v)[0] + 0.5 * (q.transpose() * &mech.k * q)[0]
}

#[test]
fn energy_is_conserved_without_damping() {
    for id in ["quarter-car", "half-car", "full-car"] {
        let model = builtin(id);
        let mut p = model.defaults();
        p[model.param_index("c").unwrap()] = 0.0;
        let mech = mechanics::assemble(&model, &p).unwrap();
        let ss = StateSpace::from_mechanics(&mech).unwrap();
        let mut x0 = DVector::zeros(ss.n_states());
        x0[0] = 0.05;
        x0[1] = 0.02;
        let zero = |_: f64, w: &mut DVector<f64>| w.fill(0.0);
        let sys = LinearSystem {
            a: &ss.a,
            b: &ss.b,
            input: &zero,
        };
        let e0 = energy(&mech, &x0);
        for method in [Method::Exact, Method::Rk45] {
            let traj = method.solver().solve(&sys, &x0, 1e-3, 5.0).unwrap();
            let worst = (0..traj.t.len())
                .map(|k| rel(energy(&mech, &traj.x.column(k).into_owned()), e0))
                .fold(0.0, f64::max);
            // exact: round-off only; rk45 at rtol 1e-6: energy drift well under 1e-4
            let tol = if method == Method::Exact { 1e-9 } else { 1e-4 };
            assert!(
                worst < tol,
                "{id} {method:?}: relative energy drift {worst}"
            );
        }
    }
}

/// Free response of the quarter car from a 5 cm body displacement; the largest error over
/// 0..1 s against the exact solution at the same samples (a single time point can sit near a
/// zero of the oscillating error and spoil the ratio).
fn free_error(method: Method, dt: f64) -> f64 {
    let model = builtin("quarter-car");
    let mech = mechanics::assemble(&model, &model.defaults()).unwrap();
    let ss = StateSpace::from_mechanics(&mech).unwrap();
    let mut x0 = DVector::zeros(4);
    x0[0] = 0.05;
    let zero = |_: f64, w: &mut DVector<f64>| w.fill(0.0);
    let sys = LinearSystem {
        a: &ss.a,
        b: &ss.b,
        input: &zero,
    };
    let exact = solve::Exact.solve(&sys, &x0, dt, 1.0).unwrap();
    let traj = method.solver().solve(&sys, &x0, dt, 1.0).unwrap();
    (traj.x - exact.x).amax()
}

#[test]
fn euler_is_first_order_and_rk4_fourth_order() {
    // halve dt: Euler's error halves, RK4's falls 16x (asymptotically)
    let e1 = free_error(Method::Euler, 1e-4);
    let e2 = free_error(Method::Euler, 5e-5);
    assert!((e1 / e2 - 2.0).abs() < 0.05, "Euler ratio {}", e1 / e2);
    let r1 = free_error(Method::Rk4, 2e-3);
    let r2 = free_error(Method::Rk4, 1e-3);
    assert!((r1 / r2 - 16.0).abs() < 1.0, "RK4 ratio {}", r1 / r2);
}

#[test]
fn rk45_agrees_with_exact_within_its_tolerance() {
    // Step at t = 0 (exact under zero-order hold) on the half car; rk45 rtol 1e-6, atol 1e-9.
    let model = builtin("half-car");
    let mk = |method| {
        simulate(
            model.clone(),
            Simulation {
                roads: vec![RoadSpec::parse("front=step:height=0.05").unwrap()],
                outputs: vec!["front_body".into(), "pitch".into()],
                method,
                t_end: 3.0,
                ..Default::default()
            },
        )
    };
    let (a, b) = (mk(Method::Exact), mk(Method::Rk45));
    for i in 0..2 {
        let ya = &a.outputs[i].2;
        let yb = &b.outputs[i].2;
        let scale = ya.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let err = ya
            .iter()
            .zip(yb)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max);
        assert!(
            err < 1e-4 * scale,
            "{}: {err} vs scale {scale}",
            a.outputs[i].0
        );
    }
}

#[test]
fn euler_blows_up_above_its_stability_limit_and_says_so() {
    let model = builtin("quarter-car");
    let mech = mechanics::assemble(&model, &model.defaults()).unwrap();
    let ss = StateSpace::from_mechanics(&mech).unwrap();
    let eigs = ss.eigenvalues().unwrap();
    let lim = solve::stability_limit(Method::Euler, &eigs).unwrap();
    // hand check: h = −2 Re λ / |λ|² for the wheel-hop pair λ = −8.588 ± 57.68j
    let l = eigs.iter().min_by(|a, b| a.re.total_cmp(&b.re)).unwrap();
    assert!(rel(lim, -2.0 * l.re / l.norm_sqr()) < 1e-12);
    let run = |dt: f64| {
        simulate(
            model.clone(),
            Simulation {
                roads: vec![RoadSpec::parse("step:height=0.05").unwrap()],
                outputs: vec!["body".into()],
                method: Method::Euler,
                dt,
                t_end: 30.0,
                ..Default::default()
            },
        )
    };
    let below = run(lim * 0.9);
    // the 5 cm step lifts the wheel: the only warning is issue 21's linear-validity one
    assert!(
        below.diverged_at.is_none()
            && below
                .warnings
                .iter()
                .all(|w| matches!(w, suspension_lab::experiment::Warning::LiftOff { .. })),
        "{:?}",
        below.warnings
    );
    let above = run(lim * 1.1);
    assert!(above.diverged_at.is_some());
    assert!(
        above
            .warnings
            .iter()
            .any(|w| matches!(w, Warning::AboveStabilityLimit { .. })
                && w.to_string().contains("stability limit")),
        "{:?}",
        above.warnings
    );
    assert!(above.outputs[0].2.iter().all(|v| v.is_finite()));
    // RK4's limit is larger (its stability region reaches further along the imaginary axis)
    let lim4 = solve::stability_limit(Method::Rk4, &eigs).unwrap();
    assert!(lim4 > lim);
}

#[test]
fn bode_equals_complex_solve_and_steady_state_simulation() {
    // |C(jωI − A)⁻¹B + D| by a dense complex LU (independent of the Hessenberg evaluator)
    use nalgebra::{Complex, DMatrix};
    let model = builtin("full-car");
    let mech = mechanics::assemble(&model, &model.defaults()).unwrap();
    let ss = StateSpace::from_mechanics(&mech).unwrap();
    let (inp, out) = (
        ss.input_index("fl").unwrap(),
        ss.output_index("roll").unwrap(),
    );
    let n = ss.n_states();
    for f in [0.7, 2.3, 9.8, 31.0] {
        let w = TAU * f;
        let m = DMatrix::from_fn(n, n, |i, j| {
            Complex::new(-ss.a[(i, j)], if i == j { w } else { 0.0 })
        });
        let b = DMatrix::from_fn(n, 1, |i, _| Complex::new(ss.b[(i, inp)], 0.0));
        let x = m.lu().solve(&b).unwrap();
        let g: Complex<f64> = (0..n)
            .map(|i| x[(i, 0)] * ss.c[(out, i)])
            .sum::<Complex<f64>>()
            + ss.d[(out, inp)];
        let fr = analysis::bode(&ss, inp, out, (f, f * 1.0001, 2), &Token::never()).unwrap();
        assert!(
            rel(10f64.powf(fr.magnitude_db[0] / 20.0), g.norm()) < 1e-9,
            "f = {f}"
        );
    }
    // and from the steady state of a long sine simulation on the quarter car
    let q = builtin("quarter-car");
    let mut e = Experiment::new(
        q.clone(),
        Kind::Bode(BodeSpec {
            from: Some("road".into()),
            to: Some("body".into()),
            f_min: 1.5,
            f_max: 1.5001,
            points: 2,
        }),
    );
    let Outcome::Bode(fr) = e.run().unwrap() else {
        unreachable!()
    };
    let want = 10f64.powf(fr.magnitude_db[0] / 20.0);
    let s = simulate(
        q,
        Simulation {
            roads: vec![RoadSpec::parse("sine:amplitude=0.01,freq=1.5").unwrap()],
            outputs: vec!["body".into()],
            method: Method::Rk45,
            t_end: 20.0,
            ..Default::default()
        },
    );
    let y = s.output("body").unwrap();
    let amp =
        s.t.iter()
            .zip(y)
            .filter(|(t, _)| **t > 15.0)
            .fold(0.0f64, |m, (_, v)| m.max(v.abs()));
    // peak of the sampled sine: within the sampling error (1 - cos(ω dt/2)) ≈ 1e-5
    assert!(rel(amp / 0.01, want) < 1e-4, "{} vs {want}", amp / 0.01);
}

#[test]
fn modes_are_mass_orthogonal_for_every_model() {
    for m in Catalog::builtin().unwrap().models {
        let mech = mechanics::assemble(&m, &m.defaults()).unwrap();
        let modes = analysis::undamped_modes(&mech).unwrap();
        let n = mech.dofs.len();
        let phi = nalgebra::DMatrix::from_fn(n, n, |i, j| modes[j].shape[i]);
        let ptmp = phi.transpose() * &mech.m * &phi;
        let ptkp = phi.transpose() * &mech.k * &phi;
        for i in 0..n {
            for j in 0..n {
                let id = if i == j { 1.0 } else { 0.0 };
                assert!((ptmp[(i, j)] - id).abs() < 1e-10, "{}: ΦᵀMΦ[{i},{j}]", m.id);
                let w2 = (TAU * modes[i].freq_hz).powi(2);
                let want = if i == j { w2 } else { 0.0 };
                assert!(
                    (ptkp[(i, j)] - want).abs() < 1e-8 * w2.max(1.0),
                    "{}: ΦᵀKΦ[{i},{j}]",
                    m.id
                );
            }
        }
    }
}

#[test]
fn exact_solver_matches_matrix_exponential_for_free_response() {
    let model = builtin("mpv-pitch-plane");
    let mech = mechanics::assemble(&model, &model.defaults()).unwrap();
    let ss = StateSpace::from_mechanics(&mech).unwrap();
    let mut x0 = DVector::zeros(ss.n_states());
    x0[1] = 0.05;
    let zero = |_: f64, w: &mut DVector<f64>| w.fill(0.0);
    let sys = LinearSystem {
        a: &ss.a,
        b: &ss.b,
        input: &zero,
    };
    let traj = solve::Exact.solve(&sys, &x0, 1e-3, 0.5).unwrap();
    let want = (&ss.a * 0.5).exp() * &x0;
    let got = traj.x.column(traj.t.len() - 1);
    assert!((got - &want).amax() < 1e-12);
}

#[test]
fn bad_steps_are_errors_not_panics() {
    let model = builtin("quarter-car");
    for (dt, t_end) in [
        (0.0, 1.0),
        (-1.0, 1.0),
        (f64::NAN, 1.0),
        (1e-3, f64::INFINITY),
        (1e-9, 100.0),
    ] {
        let r = Experiment::new(
            model.clone(),
            Kind::Simulate(Simulation {
                dt,
                t_end,
                ..Default::default()
            }),
        )
        .run();
        assert!(r.is_err(), "dt {dt} t_end {t_end}");
    }
}

/// Issue 8, item 2: round-off on the imaginary axis (c = 0 gives Re λ ≈ ±4e-14 for the quarter
/// car) is an undamped mode. Closed forms: ζ = 0; Euler's |1 + hλ|² = 1 + h²ω² > 1 for every
/// h > 0, so no step is stable; RK4's |R(jy)|² = 1 − y⁶/72 + y⁸/576 is 1 again at y² = 8, so its
/// limit is h = 2√2/ω (before, Re λ = +4e-14 > 0 gave "no step" for RK4 as well).
#[test]
fn undamped_eigenvalues_have_zero_damping_and_the_rk4_limit_2_sqrt2_over_omega() {
    use nalgebra::Complex;
    let w = 58.75077166976479;
    for re in [3.7e-14, -3.7e-14, 1.7e-13, 0.0] {
        let eigs = [Complex::new(re, w), Complex::new(re, -w)];
        assert_eq!(analysis::damping_ratio(eigs[0]), 0.0, "Re λ = {re}");
        assert!(analysis::is_undamped(eigs[0]));
        assert_eq!(solve::stability_limit(Method::Euler, &eigs), None);
        let h = solve::stability_limit(Method::Rk4, &eigs).expect("RK4 has a limit");
        let want = 2.0 * 2f64.sqrt() / w;
        assert!((h - want).abs() <= 1e-10 * want, "{h} vs {want}");
    }
    // a real damping above the tolerance is kept: ζ = 1e-6 stays 1e-6
    let l = Complex::new(-1e-6 * w, w * (1.0f64 - 1e-12).sqrt());
    assert!(!analysis::is_undamped(l));
    assert!((analysis::damping_ratio(l) - 1e-6).abs() < 1e-12);
    // and the quarter car at c = 0 through the whole pipeline
    let mut e = Experiment::new(builtin("quarter-car"), Kind::Modes);
    e.set("c", 0.0).unwrap();
    let m = match e.run().unwrap() {
        Outcome::Modes(m) => m,
        _ => unreachable!(),
    };
    for d in &m.damped {
        assert_eq!(d.damping_ratio, 0.0);
        assert_eq!(d.eigenvalue.re, 0.0);
        assert!(!d.real);
    }
}
