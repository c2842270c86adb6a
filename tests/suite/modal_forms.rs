//! Issue 11: the modal form of the frequency response against the Hessenberg/LU evaluator, and
//! the condition-estimate fallback (near-defective and repeated eigenvalues). The reference is
//! the independent evaluator `C (jωI − H)⁻¹ Qᵀ B + D` of the Hessenberg form.

use nalgebra::{Complex, DMatrix};
use std::sync::Arc;
use suspension_lab::analysis;
use suspension_lab::cancel::Token;
use suspension_lab::catalog::Catalog;
use suspension_lab::lti::{
    FrequencyEvaluator, HessenbergEvaluator, ModalEvaluator, ModalForm, StateSpace,
    MODAL_CONDITION_LIMIT,
};
use suspension_lab::mechanics;
use suspension_lab::model::Model;

fn builtin(id: &str) -> Arc<Model> {
    Catalog::builtin().expect("catalog").get(id).expect("model")
}

fn system(id: &str, set: &[(&str, f64)]) -> StateSpace {
    let model = builtin(id);
    let mut p = model.defaults();
    for (name, v) in set {
        p[model.param_index(name).expect("param")] = *v;
    }
    let mech = mechanics::assemble(&model, &p).expect("assemble");
    StateSpace::from_mechanics(&mech).expect("state space")
}

fn grid() -> Vec<f64> {
    (0..400)
        .map(|k| std::f64::consts::TAU * 10f64.powf(-1.0 + 3.0 * k as f64 / 399.0))
        .collect()
}

/// Largest `|G_modal − G_hess| / max|G_hess|` over every input/output pair on a 400-point grid
/// 0.1–100 Hz (the error relative to the pair's peak: a modal sum cancels at a transmission
/// zero, where |G| itself is round-off).
fn worst(ss: &StateSpace, m: &ModalForm) -> f64 {
    let mut out = 0.0f64;
    for i in 0..ss.inputs.len() {
        for o in 0..ss.outputs.len() {
            let me = ModalEvaluator::new(ss, m, i, o);
            let mut he = HessenbergEvaluator::new(ss, i, o);
            let pts: Vec<_> = grid().iter().map(|&w| (me.eval(w), he.eval(w))).collect();
            let peak = pts.iter().map(|p| p.1.norm()).fold(0.0, f64::max);
            if peak > 0.0 {
                for (a, b) in pts {
                    out = out.max((a - b).norm() / peak);
                }
            }
        }
    }
    out
}

/// The tolerance the modal form documents: `2e-12·max(κ, 500)` (1e-9 for κ ≤ 500).
fn tolerance(m: &ModalForm) -> f64 {
    2e-12 * m.condition.max(500.0)
}

fn recomposition_error(a: &DMatrix<f64>, m: &ModalForm) -> f64 {
    let lam = DMatrix::from_diagonal(&nalgebra::DVector::from_vec(m.eigenvalues.clone()));
    let back = &m.v * lam * &m.w;
    let diff = back - a.map(|x| Complex::new(x, 0.0));
    diff.iter().map(|z| z.norm()).fold(0.0, f64::max) / a.amax()
}

#[test]
fn modal_bode_agrees_with_hessenberg_on_every_builtin_model_and_pair() {
    for id in ["quarter-car", "half-car", "mpv-pitch-plane", "full-car"] {
        let ss = system(id, &[]);
        let m = ModalForm::new(&ss.a).expect("modal form");
        assert!(m.trusted(), "{id}: κ = {:e}", m.condition);
        assert!(m.condition <= 2000.0, "{id}: κ = {:e}", m.condition);
        let e = worst(&ss, &m);
        assert!(e <= 1e-9, "{id}: modal vs Hessenberg {e:e}");
        let r = recomposition_error(&ss.a, &m);
        assert!(
            r <= 1e-14 * m.condition.max(100.0),
            "{id}: V Λ V⁻¹ − A = {r:e}"
        );
    }
}

#[test]
fn full_car_wheel_hop_cluster_is_resolved_by_the_modal_basis() {
    // the four wheel-hop modes lie within 1 % of each other (issue 11: 9.79–9.85 Hz undamped)
    let model = builtin("full-car");
    let mech = mechanics::assemble(&model, &model.defaults()).expect("assemble");
    let und = analysis::undamped_modes(&mech).expect("modes");
    let hop: Vec<f64> = und.iter().rev().take(4).map(|u| u.freq_hz).collect();
    assert!(hop[0] / hop[3] - 1.0 < 0.01, "{hop:?}");
    let ss = system("full-car", &[]);
    let m = ModalForm::new(&ss.a).expect("modal form");
    assert!(m.trusted());
    assert!(worst(&ss, &m) <= 1e-9);
}

#[test]
fn quarter_car_swept_through_critical_damping() {
    // the body pair turns real near c ≈ 4.2 kN N s/m (2√(k m_s) = 4.4 kN for the body alone):
    // the eigenvector basis degrades but, where trusted, agrees to its documented tolerance
    for k in 0..=40 {
        let c = 4000.0 + 10.0 * k as f64;
        let ss = system("quarter-car", &[("c", c)]);
        let m = ModalForm::new(&ss.a).expect("modal form");
        if !m.trusted() {
            continue;
        }
        let e = worst(&ss, &m);
        assert!(
            e <= tolerance(&m),
            "c = {c}: κ = {:e}, error {e:e}",
            m.condition
        );
    }
}

/// Bisects for the damping where the body pair of the quarter car meets on the real axis.
fn critical_c() -> f64 {
    let has_pair = |c: f64| {
        let ss = system("quarter-car", &[("c", c)]);
        let eigs = suspension_lab::lti::eigenvalues(&ss.a).expect("eigenvalues");
        eigs.iter().filter(|l| l.im.abs() > 0.0).count() == 4
    };
    let (mut lo, mut hi) = (4000.0, 4300.0);
    assert!(has_pair(lo) && !has_pair(hi));
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if has_pair(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[test]
fn near_defective_quarter_car_falls_back_to_hessenberg() {
    let c = critical_c();
    let ss = system("quarter-car", &[("c", c)]);
    let m = ModalForm::new(&ss.a).expect("modal form");
    assert!(
        m.condition > MODAL_CONDITION_LIMIT,
        "κ = {:e} at c = {c}",
        m.condition
    );
    assert!(!m.trusted());
    let body = ss.output_index("body").expect("body");
    let mut ev = FrequencyEvaluator::new(&ss, &m, 0, body);
    assert!(!ev.is_modal(), "the evaluator must be the fallback");
    // bode() takes the fallback: its magnitudes are the Hessenberg evaluator's
    let fr = analysis::bode(&ss, 0, body, (0.1, 100.0, 400), &Token::never()).expect("bode");
    let mut he = HessenbergEvaluator::new(&ss, 0, body);
    for (f, db) in fr.f_hz.iter().zip(&fr.magnitude_db) {
        let g = he.eval(std::f64::consts::TAU * f);
        // bode() writes 20 log10 |G| as 10 log10 |G|²
        assert_eq!(*db, 10.0 * g.norm_sqr().log10());
        assert_eq!(ev.eval(std::f64::consts::TAU * f), g);
    }
}

#[test]
fn undamped_models_keep_the_hessenberg_evaluator() {
    // c = 0: poles on the imaginary axis, G(jω) real, its phase decided by round-off
    let ss = system("half-car", &[("c", 0.0)]);
    let m = ModalForm::new(&ss.a).expect("modal form");
    assert!(!FrequencyEvaluator::new(&ss, &m, 0, 0).is_modal());
    let ss = system("half-car", &[]);
    let m = ModalForm::new(&ss.a).expect("modal form");
    assert!(FrequencyEvaluator::new(&ss, &m, 0, 0).is_modal());
}

#[test]
fn exactly_defective_matrix_is_not_trusted() {
    // x'' + 2ω x' + ω² x = 0: λ = −ω twice with one eigenvector (a Jordan block)
    let w = 10.0;
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -w * w, -2.0 * w]);
    let m = ModalForm::new(&a).expect("modal form");
    assert!(!m.trusted(), "κ = {:e}", m.condition);
}

#[test]
fn repeated_eigenvalues_of_two_identical_cars_get_a_basis() {
    // two uncoupled copies of the quarter car: every eigenvalue is double but semisimple, so
    // a basis of each eigenspace exists and the modal form stays trusted
    let q = system("quarter-car", &[]);
    let n = q.n_states();
    let mut ss = q.clone();
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    a.view_mut((0, 0), (n, n)).copy_from(&q.a);
    a.view_mut((n, n), (n, n)).copy_from(&q.a);
    let mut b = DMatrix::zeros(2 * n, 2);
    b.view_mut((0, 0), (n, 1)).copy_from(&q.b.columns(0, 1));
    b.view_mut((n, 1), (n, 1)).copy_from(&q.b.columns(0, 1));
    let mut c = DMatrix::zeros(q.c.nrows(), 2 * n);
    c.view_mut((0, 0), (q.c.nrows(), n)).copy_from(&q.c);
    c.view_mut((0, n), (q.c.nrows(), n))
        .copy_from(&(&q.c * 0.5));
    ss.a = a;
    ss.b = b;
    ss.c = c;
    ss.d = DMatrix::zeros(q.c.nrows(), 2);
    ss.inputs = vec!["left".into(), "right".into()];
    ss.states = (0..2 * n).map(|i| format!("x{i}")).collect();
    ss.n_road = 2;
    let m = ModalForm::new(&ss.a).expect("modal form");
    assert!(m.trusted(), "κ = {:e}", m.condition);
    assert!(recomposition_error(&ss.a, &m) <= 1e-14 * m.condition.max(100.0));
    let e = worst(&ss, &m);
    assert!(e <= tolerance(&m), "κ = {:e}, error {e:e}", m.condition);
}

mod time_response {
    use super::*;
    use nalgebra::DVector;
    use suspension_lab::solve::{
        exact_outputs, Dynamics, Exact, LinearSystem, Run, Solver, WithHolds, WithJumps,
    };

    /// `max |y_modal − y_exact| / max |y_exact|` over every output, and whether the modal path
    /// ran.
    fn compare(
        ss: &StateSpace,
        input: &dyn Fn(f64, &mut DVector<f64>),
        jumps: Vec<f64>,
        x0: &DVector<f64>,
        dt: f64,
        t_end: f64,
    ) -> (f64, bool) {
        let plant = LinearSystem {
            a: &ss.a,
            b: &ss.b,
            input,
        };
        let sys = WithJumps { sys: &plant, jumps };
        let m = ModalForm::new(&ss.a).expect("modal form");
        let out =
            exact_outputs(Run::new(&sys, x0, dt, t_end), Some(&m), &ss.c, &ss.d).expect("modal");
        let traj = Exact.solve(&sys, x0, dt, t_end).expect("exact");
        let y = &ss.c * &traj.x + &ss.d * &traj.w;
        assert_eq!(out.t, traj.t);
        let mut err = 0.0f64;
        for o in 0..y.nrows() {
            let scale = y.row(o).amax().max(1e-300);
            for k in 0..y.ncols() {
                err = err.max((out.y[o][k] - y[(o, k)]).abs() / scale);
            }
        }
        (err, out.modal)
    }

    /// Runs `f(held, jumped)` on `x' = A x + B w` with `input` stepping at 0 and again at
    /// `second` (a jump inside an interval): `jumped` splits the recursion at both jumps, and
    /// `held` also says that the input holds from each jump to the next (the modal solver's
    /// held stretches).
    fn with_two_steps<R>(
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        input: &dyn Fn(f64, &mut DVector<f64>),
        second: f64,
        f: impl FnOnce(&dyn Dynamics, &dyn Dynamics) -> R,
    ) -> R {
        let until = move |t: f64| {
            if t < 0.0 {
                0.0
            } else if t < second {
                second
            } else {
                f64::INFINITY
            }
        };
        let plant = LinearSystem { a, b, input };
        let jumped = WithJumps {
            sys: &plant,
            jumps: vec![0.0, second],
        };
        let held = WithHolds {
            sys: &jumped,
            until: &until,
        };
        f(&held, &jumped)
    }

    #[test]
    fn steps_between_samples_and_at_samples_match_the_exact_recursion() {
        for id in ["quarter-car", "half-car", "mpv-pitch-plane", "full-car"] {
            let ss = system(id, &[]);
            let nr = ss.n_road;
            // a step at 0, one inside an interval (0.2503 s) on the last road input, and a
            // smooth sine on the first: jumps at samples, between samples, and FOH inputs
            let input = move |t: f64, w: &mut DVector<f64>| {
                w.fill(0.0);
                if t >= 0.0 {
                    w[0] = 0.05 + 0.01 * (7.0 * t).sin();
                }
                if t >= 0.2503 {
                    w[nr - 1] += -0.02;
                }
            };
            let (err, modal) = compare(
                &ss,
                &input,
                vec![0.0, 0.2503],
                &DVector::zeros(ss.n_states()),
                1e-3,
                2.0,
            );
            assert!(modal, "{id}: modal path");
            assert!(err <= 1e-9, "{id}: modal vs exact {err:e}");
        }
    }

    /// Held stretches (`inputs_constant_until`) advance without reading the inputs: the same
    /// samples as the matrix-exponential recursion, for a step at 0, a second step inside an
    /// interval (0.2503 s) and a held input between them, on every built-in model.
    #[test]
    fn held_stretches_match_the_exact_recursion() {
        for id in ["quarter-car", "half-car", "mpv-pitch-plane", "full-car"] {
            let ss = system(id, &[]);
            let nr = ss.n_road;
            let input = move |t: f64, w: &mut DVector<f64>| {
                w.fill(0.0);
                if t >= 0.0 {
                    w[0] = 0.05;
                }
                if t >= 0.2503 {
                    w[nr - 1] += -0.02;
                }
            };
            with_two_steps(&ss.a, &ss.b, &input, 0.2503, |held, jumped| {
                let m = ModalForm::new(&ss.a).expect("modal form");
                let x0 = DVector::zeros(ss.n_states());
                let run = Run::new(held, &x0, 1e-3, 2.0);
                let out = exact_outputs(run, Some(&m), &ss.c, &ss.d).expect("modal");
                let traj = Exact.solve(jumped, &x0, 1e-3, 2.0).expect("exact");
                let y = &ss.c * &traj.x + &ss.d * &traj.w;
                assert!(out.modal, "{id}: modal path");
                assert_eq!(out.t, traj.t);
                for o in 0..y.nrows() {
                    let scale = y.row(o).amax().max(1e-300);
                    for k in 0..y.ncols() {
                        let e = (out.y[o][k] - y[(o, k)]).abs() / scale;
                        assert!(e <= 1e-9, "{id} output {o} sample {k}: {e:e}");
                    }
                }
                // each output alone takes the one-row path (the modes it cannot see jump over the
                // held stretches in closed form, the real ones it sees go two to a lane): the
                // same samples to 1e-9
                for o in 0..y.nrows() {
                    let one = exact_outputs(
                        Run::new(held, &x0, 1e-3, 2.0),
                        Some(&m),
                        &ss.c.rows(o, 1).into_owned(),
                        &ss.d.rows(o, 1).into_owned(),
                    )
                    .expect("modal");
                    let scale = y.row(o).amax().max(1e-300);
                    for k in 0..y.ncols() {
                        let e = (one.y[0][k] - y[(o, k)]).abs() / scale;
                        assert!(e <= 1e-9, "{id} output {o} alone, sample {k}: {e:e}");
                    }
                }
            });
        }
    }

    /// Three real modes and a pair, all seen by the one output: the real modes share lanes two
    /// by two with one left over, and the held step still gives the recursion's samples.
    /// Reference: the matrix-exponential recursion ([`Exact`]); and the closed form of the
    /// step response of `x' = A x + b·h` from rest, `y = c·A⁻¹(e^{At} − I) b h`, at t = 0.5 s.
    #[test]
    fn held_stretches_with_an_odd_number_of_real_modes() {
        let mut a = DMatrix::zeros(5, 5);
        a[(0, 0)] = -1.0;
        a[(1, 1)] = -3.0;
        a[(2, 2)] = -7.0;
        a[(3, 3)] = -0.5;
        a[(3, 4)] = 4.0;
        a[(4, 3)] = -4.0;
        a[(4, 4)] = -0.5;
        let b = DMatrix::from_element(5, 1, 1.0);
        let c = DMatrix::from_row_slice(1, 5, &[1.0, -2.0, 3.0, 0.5, 1.5]);
        let d = DMatrix::zeros(1, 1);
        // a step at 0 and a second one inside an interval: two held stretches, so the lanes'
        // states go back to the modes in between
        let input = |t: f64, w: &mut DVector<f64>| {
            w[0] = if t >= 0.0 { 0.05 } else { 0.0 } + if t >= 0.7503 { -0.02 } else { 0.0 };
        };
        let m = ModalForm::new(&a).expect("modal form");
        assert_eq!(m.n_real(), 3);
        let x0 = DVector::zeros(5);
        let (out, traj) = with_two_steps(&a, &b, &input, 0.7503, |held, jumped| {
            let out =
                exact_outputs(Run::new(held, &x0, 1e-3, 2.0), Some(&m), &c, &d).expect("modal");
            (out, Exact.solve(jumped, &x0, 1e-3, 2.0).expect("exact"))
        });
        let y = &c * &traj.x;
        assert!(out.modal);
        let scale = y.amax();
        for k in 0..y.ncols() {
            let e = (out.y[0][k] - y[(0, k)]).abs() / scale;
            assert!(e <= 1e-12, "sample {k}: {e:e}");
        }
        // y(0.5) in closed form: real modes c_i (e^{λt} − 1)/λ h; the pair block's
        // A⁻¹(e^{At} − I)(1, 1)ᵀ with e^{At} = e^{−t/2}[[cos 4t, sin 4t], [−sin 4t, cos 4t]]
        let (h, t) = (0.05, 0.5f64);
        let real: f64 = [(-1.0, 1.0), (-3.0, -2.0), (-7.0, 3.0)]
            .iter()
            .map(|&(l, ci): &(f64, f64)| ci * ((l * t).exp() - 1.0) / l)
            .sum();
        let (ee, cs, sn) = ((-0.5 * t).exp(), (4.0 * t).cos(), (4.0 * t).sin());
        let m1 = [ee * (cs + sn) - 1.0, ee * (cs - sn) - 1.0]; // (e^{At} − I)(1, 1)ᵀ
                                                               // A_pair⁻¹ = [[−0.5, −4], [4, −0.5]] / 16.25
        let x = [
            (-0.5 * m1[0] - 4.0 * m1[1]) / 16.25,
            (4.0 * m1[0] - 0.5 * m1[1]) / 16.25,
        ];
        let closed = h * (real + 0.5 * x[0] + 1.5 * x[1]);
        assert!(
            (out.y[0][500] - closed).abs() <= 1e-12 * closed.abs().max(1e-3),
            "{} vs {closed}",
            out.y[0][500]
        );
    }

    #[test]
    fn free_response_from_an_initial_state_matches() {
        let ss = system("full-car", &[]);
        let mut x0 = DVector::zeros(ss.n_states());
        x0[0] = 0.01;
        x0[3] = -0.02;
        let zero = |_: f64, w: &mut DVector<f64>| w.fill(0.0);
        let (err, modal) = compare(&ss, &zero, vec![], &x0, 1e-3, 3.0);
        assert!(modal && err <= 1e-9, "{err:e}");
    }

    #[test]
    fn near_defective_and_diverging_systems_fall_back_to_the_recursion() {
        let step = |t: f64, w: &mut DVector<f64>| {
            w.fill(0.0);
            if t >= 0.0 {
                w[0] = 0.05;
            }
        };
        let ss = system("quarter-car", &[("c", critical_c())]);
        let (err, modal) = compare(&ss, &step, vec![0.0], &DVector::zeros(4), 1e-3, 1.0);
        assert!(!modal, "untrusted basis must fall back");
        assert_eq!(err, 0.0);
        // negative damping: the state passes the divergence bound, the fallback says where
        let mut ss = system("quarter-car", &[]);
        let damping = -ss.a.view((2, 2), (2, 2)).into_owned();
        ss.a.view_mut((2, 2), (2, 2)).copy_from(&damping);
        let plant = LinearSystem {
            a: &ss.a,
            b: &ss.b,
            input: &step,
        };
        let m = ModalForm::new(&ss.a).expect("modal form");
        let x0 = DVector::zeros(4);
        let out = exact_outputs(Run::new(&plant, &x0, 1e-3, 20.0), Some(&m), &ss.c, &ss.d)
            .expect("solves");
        let traj = Exact
            .solve(&plant, &DVector::zeros(4), 1e-3, 20.0)
            .expect("solves");
        assert!(traj.diverged_at.is_some());
        assert_eq!(out.diverged_at, traj.diverged_at);
        assert!(!out.modal);
    }

    /// No output rows (a model without `[outputs]`): the modal path, held stretches included,
    /// gives the sample times and no rows (it indexed the first output row and panicked,
    /// issue 20 item 5); with one output the same run still takes the modal path.
    #[test]
    fn no_output_rows_give_the_times_and_no_rows() {
        let ss = system("quarter-car", &[]);
        let input = |t: f64, w: &mut DVector<f64>| {
            w.fill(0.0);
            w[0] = if t >= 0.0 { 0.05 } else { 0.0 } + if t >= 0.2503 { 0.01 } else { 0.0 };
        };
        let m = ModalForm::new(&ss.a).expect("modal form");
        let x0 = DVector::zeros(ss.n_states());
        with_two_steps(&ss.a, &ss.b, &input, 0.2503, |held, _| {
            for rows in [0, 1] {
                let (c, d) = (
                    ss.c.rows(0, rows).into_owned(),
                    ss.d.rows(0, rows).into_owned(),
                );
                let out = exact_outputs(Run::new(held, &x0, 1e-3, 2.0), Some(&m), &c, &d)
                    .expect("solves");
                assert!(out.modal, "{rows} rows");
                assert_eq!(out.t.len(), 2001, "{rows} rows");
                assert_eq!(out.y.len(), rows);
            }
        });
    }
}

/// A random road's stationary state through the modal form against the 200 complex LU solves
/// of `(jω_k I − A) x_k = B ŵ_k` (the reference: `experiment::stationary_state`), on every
/// built-in model for a class C road at 20 m/s; and an undamped model keeps the LU solves.
#[test]
fn stationary_state_in_modal_form_matches_the_lu_solves() {
    use suspension_lab::experiment::{stationary_state, stationary_state_with};
    use suspension_lab::road::{RoadSet, RoadSpec};
    let spec = RoadSpec::parse("random:class=C,speed=20,seed=1").expect("road");
    for (id, set) in [
        ("quarter-car", vec![]),
        ("half-car", vec![]),
        ("mpv-pitch-plane", vec![]),
        ("full-car", vec![]),
        ("quarter-car", vec![("c", 0.0)]),
    ] {
        let model = builtin(id);
        let mut p = model.defaults();
        for (name, v) in &set {
            p[model.param_index(name).expect("param")] = *v;
        }
        let mech = mechanics::assemble(&model, &p).expect("assemble");
        let ss = StateSpace::from_mechanics(&mech).expect("state space");
        let roads = RoadSet::new(
            std::slice::from_ref(&spec),
            &ss.inputs[..ss.n_road],
            &mech.road_x,
            &mech.road_y,
        )
        .expect("routes");
        let sines = roads.sinusoids();
        assert!(sines.len() >= 200, "{id}: {} sinusoids", sines.len());
        let m = ModalForm::new(&ss.a).expect("modal form");
        let never = Token::never();
        let lu = stationary_state(&ss.a, &ss.b, &sines, &never).expect("LU");
        let modal = stationary_state_with(&ss.a, &ss.b, Some(&m), &sines, &never).expect("modal");
        let scale = lu.amax();
        assert!(scale > 0.0, "{id}");
        let err = (&modal - &lu).amax() / scale;
        if set.is_empty() {
            assert!(
                err <= tolerance(&m),
                "{id}: {err:e} (κ = {:e})",
                m.condition
            );
            assert!(err > 0.0 || m.condition < 1.0, "{id}: the modal path ran");
        } else {
            // undamped: the LU solves themselves
            assert_eq!(err, 0.0, "{id} {set:?}");
        }
    }
}
