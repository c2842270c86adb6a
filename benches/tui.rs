//! Key press to frame drawn in the terminal lab: a slider move (→ / ←) on the damping of the
//! full car (7 DOF) in the step-response sandbox goes through the key map and `update`
//! (re-assemble, exact solve 5 s at 1 kHz, 15 outputs), then the whole screen is rendered into
//! a 120x40 TestBackend buffer (downsampled datasets, braille chart, sliders). Target < 5 ms.
//! The same with the solves on the background worker: the UI thread's share only.

use criterion::{criterion_group, criterion_main, Criterion};
use ratatui::backend::TestBackend;
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use ratatui::Terminal;
use std::hint::black_box;
use suspension_lab::catalog::Catalog;
use suspension_lab::tui::app::{App, SliderExt};
use suspension_lab::tui::theme::Theme;
use suspension_lab::tui::{handle_key, keys, view};

fn key_to_frame(c: &mut Criterion) {
    let catalog = Catalog::builtin().expect("built-in models load");
    let model = catalog.get("full-car").expect("full car");
    let mut app = App::lab(model, &[], Theme::default()).expect("lab opens");
    let c_index = app
        .live()
        .and_then(|l| l.sliders.iter().position(|s| s.name() == "c"))
        .expect("slider c");
    for _ in 0..c_index {
        for k in keys::parse_keys("<Down>").expect("keys") {
            handle_key(&mut app, k);
        }
    }
    let mut terminal = Terminal::new(TestBackend::new(120, 40)).expect("test terminal");
    let mut right = true;
    c.bench_function("tui/key_to_frame/full-car_step_120x40", |b| {
        b.iter(|| {
            let code = if right { KeyCode::Right } else { KeyCode::Left };
            right = !right;
            handle_key(&mut app, KeyEvent::new(code, KeyModifiers::NONE));
            terminal.draw(|f| view::view(&app, f)).expect("draw");
            black_box(terminal.backend().buffer().area.width)
        })
    });
}

/// Key press to frame on the UI thread while the solver is busy (issue 9, item 2: target
/// ≤ 16 ms whatever is solving): the full car in the sandbox, solving in the background.
/// `held`: the worker's solve is held at its gate (a solve that never ends) and every key
/// queues a newer one; `random_rk45`: the random road with rk45 (the slowest sandbox solve,
/// ~0.4 s), really solving on the worker while keys cancel and re-queue it.
fn key_to_frame_while_solving(c: &mut Criterion) {
    let catalog = Catalog::builtin().expect("built-in models load");
    for (name, keys_, gated) in [("held", "", true), ("random_rk45", "4s", false)] {
        let model = catalog.get("full-car").expect("full car");
        let mut app = App::lab(model, &[], Theme::default()).expect("lab opens");
        for k in keys::parse_keys(keys_).expect("keys") {
            handle_key(&mut app, k);
        }
        let (gate, held) = std::sync::mpsc::channel::<()>();
        let mut app = app.in_background_gated(gated.then_some(held));
        let c_index = app
            .live()
            .and_then(|l| l.sliders.iter().position(|s| s.name() == "c"))
            .expect("slider c");
        for _ in 0..c_index {
            for k in keys::parse_keys("<Down>").expect("keys") {
                handle_key(&mut app, k);
            }
        }
        let mut terminal = Terminal::new(TestBackend::new(120, 40)).expect("test terminal");
        let mut right = true;
        c.bench_function(
            &format!("tui/key_to_frame_while_solving/full-car_{name}_120x40"),
            |b| {
                b.iter(|| {
                    let code = if right { KeyCode::Right } else { KeyCode::Left };
                    right = !right;
                    handle_key(&mut app, KeyEvent::new(code, KeyModifiers::NONE));
                    app.poll_background();
                    terminal.draw(|f| view::view(&app, f)).expect("draw");
                    black_box(terminal.backend().buffer().area.width)
                })
            },
        );
        assert!(app.busy() || !gated, "the solve stayed in flight");
        drop(gate);
        app.settle();
    }
}

criterion_group!(benches, key_to_frame, key_to_frame_while_solving);
criterion_main!(benches);
