//! What one slider move costs in the core: re-assemble the full car with one parameter changed,
//! an exact step response over 5 s at 1 kHz, a 400-point Bode plot and the modes
//! (`experiment::slider_rerun`, the same work `suspension-lab bench` times). Target < 2 ms.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use suspension_lab::catalog::Catalog;
use suspension_lab::experiment::slider_rerun;

fn slider(c: &mut Criterion) {
    let catalog = Catalog::builtin().expect("built-in models load");
    for id in ["quarter-car", "full-car"] {
        let model = catalog.get(id).expect("model exists");
        let pi = model
            .param_index("c")
            .expect("model has a damping parameter c");
        let c0 = model.parameters[pi].value;
        let mut i = 0u32;
        c.bench_function(&format!("slider_rerun/{id}"), |b| {
            b.iter(|| {
                i = (i + 1) % 16;
                black_box(slider_rerun(&model, pi, c0 * (1.0 + 0.01 * i as f64)).expect("solves"))
            })
        });
    }
}

/// The parts of the full car's re-run, to see where its time goes.
fn parts(c: &mut Criterion) {
    use nalgebra::DVector;
    use suspension_lab::{analysis, lti, mechanics, solve};
    let catalog = Catalog::builtin().expect("built-in models load");
    let model = catalog.get("full-car").expect("model exists");
    let params = model.defaults();
    let mech = mechanics::assemble(&model, &params).expect("assembles");
    let ss = lti::StateSpace::from_mechanics(&mech).expect("state space");
    let modal = lti::ModalForm::new(&ss.a).expect("modal form");
    let never = suspension_lab::cancel::Token::never();
    let road = |t: f64, w: &mut DVector<f64>| {
        let w = w.as_mut_slice();
        w.fill(0.0);
        if t >= 0.0 {
            w[0] = 0.05;
        }
    };
    let sys = solve::LinearSystem {
        a: &ss.a,
        b: &ss.b,
        input: &road,
    };
    let (c0, d0) = (ss.c.rows(0, 1).into_owned(), ss.d.rows(0, 1).into_owned());
    let x0 = DVector::zeros(ss.n_states());
    c.bench_function("parts/assemble", |b| {
        b.iter(|| {
            let mech = mechanics::assemble(&model, &params).expect("assembles");
            black_box(lti::StateSpace::from_mechanics(&mech).expect("state space"))
        })
    });
    c.bench_function("parts/modal_form", |b| {
        b.iter(|| black_box(lti::ModalForm::new(&ss.a).expect("modal form")))
    });
    c.bench_function("parts/exact_step", |b| {
        b.iter(|| {
            black_box(
                solve::exact_outputs(
                    solve::Run::new(&sys, &x0, 1e-3, 5.0),
                    Some(&modal),
                    &c0,
                    &d0,
                )
                .expect("solves"),
            )
        })
    });
    c.bench_function("parts/bode", |b| {
        b.iter(|| {
            black_box(
                analysis::bode_with(&ss, &modal, (0, 0), (0.1, 100.0, 400), &never).expect("bode"),
            )
        })
    });
    c.bench_function("parts/modes", |b| {
        b.iter(|| black_box(analysis::modes(&mech, &ss, &never).expect("modes")))
    });
}

criterion_group!(benches, slider, parts);
criterion_main!(benches);
