//! What a random road costs an rk45 solve of the full car (issue 11: "with rk45 its cost is the
//! steps the road's bandwidth needs, with ≤ 20 % of the time spent evaluating the road"), on
//! `random:class=C,speed=20,seed=1` over 5 s at 1 kHz (the default run):
//!
//! - `road/run/<road>/<method>`: (a) the whole solve as a slider move runs it,
//!   `Experiment::run` with the road already tabulated and sampled (cached across slider
//!   moves): assembly, the stationary state, the integration, the outputs; with rk45, and with
//!   rk4 and exact for the ratio random/step ("at most 2x a step with exact and rk4").
//! - `road/integrate/<road>`: (a') the rk45 integration alone (`DormandPrince::solve` of
//!   `x' = A x + B w(t)` from the same stationary state, reading the same `SampledRoad`).
//! - `road/inputs/<road>`: (b) the road alone: exactly the input reads (`RoadReader::fill`)
//!   that (a') makes, at the times it makes them (counted once by a recording wrapper: the
//!   stage times and the samples), in the same order, through a fresh reader as (a') does.
//! - `road/eval/<road>`: (b') `RoadSet::eval` alone at the times of (b) that are off the
//!   sample grid (the stage times, each step's end twice; the grid reads are copies of
//!   stored samples, and the reader evaluates a repeated time once).
//! - `road/stationary/random`: the random road's stationary initial state, which every run
//!   computes (200 complex solves `(jωI − A) x = B â`; part of (a), not of (a')).
//! - `road/tabulate/random`: the one-off per (class, seed, speed, length): routing the road,
//!   tabulating its two tracks over the run and sampling it at the 5,001 sample times.
//!
//! The share is b/a' (and b/a); since the machine is shared, the bench also prints b/a' from
//! the fastest of 200 interleaved runs of each. The step road `step:height=0.05` over the same
//! 5 s gives the ratio random/step. The counts (input reads, off-grid reads, steps, and the
//! steps of the same solve on the cosine sums) are printed when the bench starts.

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::DVector;
use std::cell::RefCell;
use std::hint::black_box;
use std::sync::Arc;
use std::time::Instant;
use suspension_lab::cancel::Token;
use suspension_lab::catalog::Catalog;
use suspension_lab::experiment::{stationary_state, Experiment, Kind, Simulation};
use suspension_lab::model::Model;
use suspension_lab::road::{RoadSet, RoadSpec, SampledRoad};
use suspension_lab::solve::{DormandPrince, LinearSystem, Method, Solver, WithJumps};

const DT: f64 = 1e-3;
const T_END: f64 = 5.0;
const ROADS: [(&str, &str); 2] = [
    ("random", "random:class=C,speed=20,seed=1"),
    ("step", "step:height=0.05"),
];

fn simulation(road: &str, method: Method) -> Simulation {
    Simulation {
        roads: vec![RoadSpec::parse(road).expect("road parses")],
        method,
        dt: DT,
        t_end: T_END,
        ..Simulation::default()
    }
}

/// The road set of `exp`'s model, tabulated over the run as `Experiment::run` tabulates it
/// (or not: the cosine sums).
fn road_set(exp: &Experiment, road: &str, tabulated: bool) -> SampledRoad {
    let (mech, ss) = exp.system().expect("assembles");
    let mut set = RoadSet::new(
        &simulation(road, Method::Rk45).roads,
        &ss.inputs[..ss.n_road],
        &mech.road_x,
        &mech.road_y,
    )
    .expect("routes");
    if tabulated {
        set.tabulate(-DT, T_END + DT, None);
    }
    let count = (T_END / DT).round() as usize + 1;
    SampledRoad::new(set, ss.n_road, DT, count, &Token::never()).expect("never cancelled")
}

fn road(c: &mut Criterion) {
    let catalog = Catalog::builtin().expect("built-in models load");
    let model: Arc<Model> = catalog.get("full-car").expect("model exists");
    for (name, text) in ROADS {
        for method in [Method::Rk45, Method::Rk4, Method::Exact] {
            let sim = simulation(text, method);
            let mut exp = Experiment::new(model.clone(), Kind::Simulate(sim));
            exp.run().expect("solves"); // fills the road cache, as the first run of a lab does
            c.bench_function(&format!("road/run/{name}/{}", method.name()), |b| {
                b.iter(|| black_box(exp.run().expect("solves")))
            });
        }
        let exp = Experiment::new(
            model.clone(),
            Kind::Simulate(simulation(text, Method::Rk45)),
        );

        let (_, ss) = exp.system().expect("assembles");
        let sampled = road_set(&exp, text, true);
        let set = sampled.set();
        let x0 = stationary_state(&ss.a, &ss.b, &set.sinusoids(), &Token::never())
            .expect("stationary state");
        let solve = |input: &dyn Fn(f64, &mut DVector<f64>)| {
            let plant = LinearSystem {
                a: &ss.a,
                b: &ss.b,
                input,
            };
            let sys = WithJumps {
                sys: &plant,
                jumps: set.breakpoints(),
            };
            DormandPrince::default()
                .solve(&sys, &x0, DT, T_END)
                .expect("solves")
        };
        // the input reads of one integration, recorded
        let times = RefCell::new(Vec::new());
        let reader = sampled.reader();
        let traj = solve(&|t, w| {
            times.borrow_mut().push(t);
            reader.fill(t, w)
        });
        let times = times.into_inner();
        let off_grid: Vec<f64> = times
            .iter()
            .copied()
            .filter(|t| *t != (t / DT).round() * DT)
            .collect();
        let distinct = off_grid.windows(2).filter(|p| p[0] != p[1]).count() + 1;
        // the same solve on the cosine sums themselves: the steps the road needs
        let sums = road_set(&exp, text, false);
        let plain = solve(&|t, w| sums.fill(t, w));
        eprintln!(
            "road/{name}: {} input reads ({} off the sample grid, {distinct} distinct), {} steps, \
             {} rejected (on the cosine sums: {} steps, {} rejected)",
            times.len(),
            off_grid.len(),
            traj.steps,
            traj.rejected,
            plain.steps,
            plain.rejected
        );
        // the share, robust to a shared machine: the fastest of 200 interleaved runs of each
        let mut w = DVector::zeros(ss.inputs.len());
        let (mut best_a, mut best_b) = (f64::INFINITY, f64::INFINITY);
        for _ in 0..200 {
            let clock = Instant::now();
            let reader = sampled.reader();
            black_box(solve(&|t, w| reader.fill(t, w)));
            best_a = best_a.min(clock.elapsed().as_secs_f64());
            let clock = Instant::now();
            let reader = sampled.reader();
            for &t in &times {
                reader.fill(black_box(t), &mut w);
                black_box(&w);
            }
            best_b = best_b.min(clock.elapsed().as_secs_f64());
        }
        eprintln!(
            "road/{name}: fastest of 200 interleaved: integrate {:.0} us, its input reads {:.0} us: {:.1} %",
            best_a * 1e6,
            best_b * 1e6,
            100.0 * best_b / best_a
        );
        c.bench_function(&format!("road/integrate/{name}"), |b| {
            b.iter(|| {
                let reader = sampled.reader();
                black_box(solve(&|t, w| reader.fill(t, w)))
            })
        });
        c.bench_function(&format!("road/inputs/{name}"), |b| {
            b.iter(|| {
                let reader = sampled.reader();
                for &t in &times {
                    reader.fill(black_box(t), &mut w);
                    black_box(&w);
                }
            })
        });
        let mut out = vec![0.0; ss.n_road];
        c.bench_function(&format!("road/eval/{name}"), |b| {
            b.iter(|| {
                for &t in &off_grid {
                    set.eval(black_box(t), &mut out);
                    black_box(&out);
                }
            })
        });
        if name == "random" {
            let never = Token::never();
            c.bench_function("road/stationary/random", |b| {
                b.iter(|| black_box(stationary_state(&ss.a, &ss.b, &set.sinusoids(), &never)))
            });
            c.bench_function("road/tabulate/random", |b| {
                b.iter(|| black_box(road_set(&exp, text, true)))
            });
        }
    }
}

criterion_group!(benches, road);
criterion_main!(benches);
