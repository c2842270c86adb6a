//! Nonlinear physics (issue 21): the full car on the lessons' 5 cm bump at 10 m/s over 5 s
//! (tyres that only push, every lift-off and touch-down located; target ≤ 3 ms, the figure
//! scripts/bench_nonlinear.sh sets beside SciPy's), and the quarter car on a class C random road
//! over 10 s (started from the linear stationary state), both rk45 with samples every ms of
//! every output.

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use suspension_lab::catalog::Catalog;
use suspension_lab::experiment::{Experiment, Kind, Outcome, Physics, Simulation};
use suspension_lab::road::RoadSpec;
use suspension_lab::solve::Method;

/// The full car's road: the lessons' bump, the rear wheels (a + b)/speed later.
pub const FULL_CAR_BUMP: &str = "bump:height=0.05,length=0.5,speed=10,at=0.5";
const QUARTER_CAR_RANDOM: &str = "random:class=C,speed=20,seed=1";

fn nonlinear(c: &mut Criterion) {
    let catalog = Catalog::builtin().expect("built-in models load");
    for (id, road, t_end, name) in [
        ("full-car", FULL_CAR_BUMP, 5.0, "nonlinear/full-car_bump_5s"),
        (
            "quarter-car",
            QUARTER_CAR_RANDOM,
            10.0,
            "nonlinear/quarter-car_random_10s",
        ),
    ] {
        let model = catalog.get(id).expect("model exists");
        let sim = Simulation {
            roads: vec![RoadSpec::parse(road).expect("road parses")],
            method: Method::Rk45,
            dt: 1e-3,
            t_end,
            physics: Physics::Nonlinear,
            ..Default::default()
        };
        // one experiment across iterations, as a slider's chart keeps its own (the road
        // sampled once and cached)
        let mut e = Experiment::new(model, Kind::Simulate(sim));
        c.bench_function(name, |b| {
            b.iter(|| match e.run().expect("solves") {
                Outcome::Series(s) => black_box(s.t.len()),
                _ => unreachable!(),
            })
        });
    }
}

criterion_group!(benches, nonlinear);
criterion_main!(benches);
