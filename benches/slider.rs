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

criterion_group!(benches, slider);
criterion_main!(benches);
