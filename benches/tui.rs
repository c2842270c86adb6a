//! Key press to frame drawn in the terminal lab: a slider move (→ / ←) on the damping of the
//! full car (7 DOF) in the step-response sandbox goes through the key map and `update`
//! (re-assemble, exact solve 5 s at 1 kHz, 15 outputs), then the whole screen is rendered into
//! a 120x40 TestBackend buffer (downsampled datasets, braille chart, sliders). Target < 5 ms.

use criterion::{criterion_group, criterion_main, Criterion};
use ratatui::backend::TestBackend;
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use ratatui::Terminal;
use std::hint::black_box;
use suspension_lab::catalog::Catalog;
use suspension_lab::tui::app::App;
use suspension_lab::tui::theme::Theme;
use suspension_lab::tui::{handle_key, keys, view};

fn key_to_frame(c: &mut Criterion) {
    let catalog = Catalog::builtin().expect("built-in models load");
    let model = catalog.get("full-car").expect("full car");
    let mut app = App::lab(model, &[], Theme::default()).expect("lab opens");
    let c_index = app
        .live()
        .and_then(|l| l.sliders.iter().position(|s| s.name == "c"))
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

criterion_group!(benches, key_to_frame);
criterion_main!(benches);
