//! Key press to frame in the terminal lab (issue 9 "Done when", issue 11's target), at 120x40
//! for every built-in model and every sandbox experiment (step, bump, sine and random road
//! with each method; Bode; modes; PID; LQR where the model has an actuator):
//!
//! - `tui/ui_frame/<model>/<experiment>`: (a) a slider move (→ / ←) on the first parameter
//!   while a solve is in flight, on the UI thread: key map, `update` (the new experiment is
//!   built and queued), applying finished solves, and drawing the whole screen with the stale
//!   chart into a TestBackend buffer. The worker is held at its test gate, so a solve is
//!   always in flight (a solve that never ends: the worst a solve can do to the UI thread).
//!   Target ≤ 16 ms (one frame at 60 Hz).
//! - `tui/solved_frame/<model>/<experiment>`: (b) the same key press until the solved chart is
//!   drawn: the solve on the background worker, then the frame with the new chart.
//!
//! Sized to run in about two minutes: flat sampling, 10 samples, short warm-up and
//! measurement times (the slowest solves, random roads on the full car, take ~0.4 s).

use criterion::{criterion_group, criterion_main, Criterion, SamplingMode};
use ratatui::backend::TestBackend;
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use ratatui::Terminal;
use std::hint::black_box;
use std::time::Duration;
use suspension_lab::catalog::Catalog;
use suspension_lab::tui::app::App;
use suspension_lab::tui::theme::Theme;
use suspension_lab::tui::{handle_key, keys, view};

const MODELS: [&str; 4] = ["quarter-car", "half-car", "mpv-pitch-plane", "full-car"];

/// The sandbox experiments: (name, keys that choose it from the opening step response).
/// `s` cycles the solver exact → rk45 → rk4 → euler.
fn experiments() -> Vec<(String, String, bool)> {
    let mut v = Vec::new();
    for (road, key) in [("step", "1"), ("bump", "2"), ("sine", "3"), ("random", "4")] {
        for (n, method) in ["exact", "rk45", "rk4", "euler"].iter().enumerate() {
            v.push((
                format!("{road}_{method}"),
                format!("{key}{}", "s".repeat(n)),
                false,
            ));
        }
    }
    v.push(("bode".into(), "5".into(), false));
    v.push(("modes".into(), "6".into(), false));
    v.push(("pid".into(), "7".into(), true));
    v.push(("lqr".into(), "8".into(), true));
    v
}

fn press(app: &mut App, keys_: &str) {
    for k in keys::parse_keys(keys_).expect("keys") {
        handle_key(app, k);
    }
}

/// The sandbox of `model` on an experiment, solved inline; None if the model cannot run it
/// (PID and LQR need an actuator).
fn lab(catalog: &Catalog, model: &str, keys_: &str, controlled: bool) -> Option<App> {
    let m = catalog.get(model).expect("built-in model");
    if controlled && m.actuators.is_empty() {
        return None;
    }
    let mut app = App::lab(m, &[], Theme::default()).expect("lab opens");
    press(&mut app, keys_);
    assert!(
        app.live().is_some_and(|l| l.result.is_ok()),
        "{model} {keys_}: the experiment solves"
    );
    Some(app)
}

fn config<'a>(
    c: &'a mut Criterion,
    name: &str,
) -> criterion::BenchmarkGroup<'a, criterion::measurement::WallTime> {
    let mut g = c.benchmark_group(name);
    g.sampling_mode(SamplingMode::Flat)
        .sample_size(10)
        .warm_up_time(Duration::from_millis(50))
        .measurement_time(Duration::from_millis(300));
    g
}

/// (a) key press → redrawn frame on the UI thread, a solve always in flight.
fn ui_frame(c: &mut Criterion) {
    let catalog = Catalog::builtin().expect("built-in models load");
    let mut g = config(c, "tui/ui_frame");
    for model in MODELS {
        for (name, keys_, controlled) in experiments() {
            let Some(app) = lab(&catalog, model, &keys_, controlled) else {
                continue;
            };
            let (gate, held) = std::sync::mpsc::channel::<()>();
            let mut app = app.in_background_gated(Some(held));
            let mut terminal = Terminal::new(TestBackend::new(120, 40)).expect("test terminal");
            let mut right = true;
            // a filter on the other group skips the closure: no key was pressed then
            let mut pressed = false;
            g.bench_function(format!("{model}/{name}"), |b| {
                b.iter(|| {
                    pressed = true;
                    let code = if right { KeyCode::Right } else { KeyCode::Left };
                    right = !right;
                    handle_key(&mut app, KeyEvent::new(code, KeyModifiers::NONE));
                    app.poll_background();
                    terminal.draw(|f| view::view(&app, f)).expect("draw");
                    black_box(terminal.backend().buffer().area.width)
                })
            });
            assert!(
                !pressed || app.busy(),
                "{model} {name}: the solve stayed in flight"
            );
            drop(gate);
            app.settle();
        }
    }
    g.finish();
}

/// (b) key press → solved chart drawn, the solve on the background worker.
fn solved_frame(c: &mut Criterion) {
    let catalog = Catalog::builtin().expect("built-in models load");
    let mut g = config(c, "tui/solved_frame");
    for model in MODELS {
        for (name, keys_, controlled) in experiments() {
            let Some(app) = lab(&catalog, model, &keys_, controlled) else {
                continue;
            };
            let mut app = app.in_background();
            let mut terminal = Terminal::new(TestBackend::new(120, 40)).expect("test terminal");
            let mut right = true;
            g.bench_function(format!("{model}/{name}"), |b| {
                b.iter(|| {
                    let code = if right { KeyCode::Right } else { KeyCode::Left };
                    right = !right;
                    handle_key(&mut app, KeyEvent::new(code, KeyModifiers::NONE));
                    app.settle();
                    terminal.draw(|f| view::view(&app, f)).expect("draw");
                    black_box(terminal.backend().buffer().area.width)
                })
            });
            assert!(
                app.live()
                    .is_some_and(|l| l.result.is_ok() && l.pending.is_none()),
                "{model} {name}: the chart is solved"
            );
        }
    }
    g.finish();
}

criterion_group!(benches, ui_frame, solved_frame);
criterion_main!(benches);
