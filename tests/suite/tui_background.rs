//! The UI never waits for a solve (issue 9, item 2). The solve worker is held by a gate (its
//! test hook: each job waits for one `()` or for the gate to be dropped), so these tests see
//! the app while a solve is in flight, without timing anything: keys still move the slider,
//! the old chart stays with "solving…" in its title, and when the gate opens only the newest
//! request is applied. The reference is the same key string on an app that solves inline
//! (the snapshot tests' mode): the frames must be byte-identical once settled.

use ratatui::backend::TestBackend;
use ratatui::Terminal;
use std::sync::{mpsc, Arc};
use suspension_lab::catalog::Catalog;
use suspension_lab::experiment::{Experiment, Outcome, Series};
use suspension_lab::model::Model;
use suspension_lab::tui::app::{App, SliderExt};
use suspension_lab::tui::theme::Theme;
use suspension_lab::tui::{handle_key, keys, view};

fn model(id: &str) -> Arc<Model> {
    Catalog::builtin()
        .expect("built-in models load")
        .get(id)
        .expect("model exists")
}

fn press(app: &mut App, keys_: &str) {
    for k in keys::parse_keys(keys_).expect("valid key string") {
        handle_key(app, k);
    }
}

fn frame(app: &App, w: u16, h: u16) -> String {
    let mut t = Terminal::new(TestBackend::new(w, h)).expect("test terminal");
    t.draw(|f| view::view(app, f)).expect("draw");
    t.backend().to_string()
}

fn series(o: Option<&Outcome>) -> Vec<(String, String, Vec<f64>)> {
    match o {
        Some(Outcome::Series(s)) => s.outputs.clone(),
        other => panic!("expected a time response, got {other:?}"),
    }
}

fn result(app: &App) -> Vec<(String, String, Vec<f64>)> {
    series(app.live().and_then(|l| l.result.as_ref().ok()))
}

fn damping(app: &App) -> f64 {
    app.live()
        .and_then(|l| l.sliders.iter().find(|s| s.name() == "c"))
        .map_or(f64::NAN, |s| s.value)
}

/// The quarter car with the damping slider focused (no solve asked yet).
const FOCUS_C: &str = "<Down><Down><Down>";

#[test]
fn keys_move_the_slider_while_a_solve_is_held_and_only_the_newest_is_applied() {
    let (gate, held) = mpsc::channel::<()>();
    let mut app = App::lab(model("quarter-car"), &[], Theme::default())
        .expect("lab opens")
        .in_background_gated(Some(held));
    press(&mut app, FOCUS_C);
    let before = result(&app);
    let before_frame = frame(&app, 120, 40);
    assert!(!app.busy());
    assert!(!before_frame.contains("solving…"));

    // first move: the worker takes the job and waits at the gate
    press(&mut app, "<Right>");
    assert_eq!(damping(&app), 1100.0, "the slider moves at once");
    assert!(app.busy(), "a solve is in flight");
    assert!(
        !app.poll_background(),
        "nothing can have arrived: the solve is held"
    );
    let stale = frame(&app, 120, 40);
    assert!(
        stale.contains("solving…"),
        "the chart is marked stale:\n{stale}"
    );
    assert_eq!(result(&app), before, "the old chart stays while solving");

    // second move supersedes the first (queued or running: it is cancelled either way)
    press(&mut app, "<Right>");
    assert_eq!(damping(&app), 1200.0);
    assert!(frame(&app, 120, 40).contains("solving…"));
    assert_eq!(result(&app), before);

    // open the gate; the worker runs whatever is left, the app applies the newest
    drop(gate);
    app.settle();
    assert!(!app.busy());
    let done = frame(&app, 120, 40);
    assert!(!done.contains("solving…"), "{done}");

    let mut inline = App::lab(model("quarter-car"), &[], Theme::default()).expect("lab opens");
    press(&mut inline, &format!("{FOCUS_C}<Right><Right>"));
    assert_eq!(result(&app), result(&inline), "the newest request's result");
    // the superseded request (c = 1100) was never applied: the ghost is still the chart
    // from before both moves, where the inline app's ghost is the c = 1100 one
    let ghost = series(app.live().and_then(|l| l.ghost.as_ref()));
    assert_eq!(ghost, before);
    assert_ne!(ghost, series(inline.live().and_then(|l| l.ghost.as_ref())));
    // so the screen is that of one jump from 1000 to 1200 solved inline
    let mut jump = App::lab(model("quarter-car"), &[], Theme::default()).expect("lab opens");
    press(&mut jump, &format!("{FOCUS_C}<Enter>1200<Enter>"));
    assert_eq!(
        done,
        frame(&jump, 120, 40),
        "the same frame as solving inline"
    );
}

#[test]
fn a_superseded_result_that_arrives_late_is_dropped() {
    let (gate, held) = mpsc::channel::<()>();
    let mut app = App::lab(model("quarter-car"), &[], Theme::default())
        .expect("lab opens")
        .in_background_gated(Some(held));
    press(&mut app, FOCUS_C);
    let before = result(&app);
    press(&mut app, "<Right>");
    // let the first solve through: it may finish (its result then waits in the channel) or
    // be cancelled by the next move; either way it must never reach the screen
    gate.send(()).expect("worker waits");
    press(&mut app, "<Left><Left>");
    assert_eq!(damping(&app), 900.0);
    drop(gate);
    app.settle();
    let mut inline = App::lab(model("quarter-car"), &[], Theme::default()).expect("lab opens");
    press(&mut inline, &format!("{FOCUS_C}<Left>"));
    assert_eq!(result(&app), result(&inline));
    // nothing polled between the moves, so only the last request can have been applied
    let ghost = series(app.live().and_then(|l| l.ghost.as_ref()));
    assert_eq!(ghost, before, "the c = 1100 result was never applied");
}

#[test]
fn a_lesson_page_solves_in_the_background_too() {
    let home = || {
        let pack = suspension_lab::lesson::Pack::builtin().expect("built-in pack");
        App::home(Arc::new(pack), Default::default(), None, Theme::default())
    };
    // the first page of the third lesson that has a live chart
    let mut inline = home();
    press(&mut inline, "<Down><Down><Enter>");
    let mut keys_ = String::from("<Down><Down><Enter>");
    while inline.live().is_none() {
        assert!(keys_.len() < 40, "lesson 3 has a live chart");
        press(&mut inline, "n");
        keys_.push('n');
    }
    let (gate, held) = mpsc::channel::<()>();
    let mut app = home().in_background_gated(Some(held));
    press(&mut app, &keys_);
    assert!(app.busy(), "the page's chart is being solved");
    let waiting = frame(&app, 120, 40);
    assert!(waiting.contains("solving…"), "{waiting}");
    drop(gate);
    app.settle();
    assert_eq!(frame(&app, 120, 40), frame(&inline, 120, 40));
}

#[test]
fn a_cancelled_solve_stops_early() {
    let mut e = Experiment::new(
        model("full-car"),
        suspension_lab::experiment::Kind::Simulate(suspension_lab::experiment::Simulation {
            roads: vec![
                suspension_lab::road::RoadSpec::parse("random:class=C,speed=20,seed=1")
                    .expect("road"),
            ],
            method: suspension_lab::solve::Method::Rk4,
            ..Default::default()
        }),
    );
    let full = match e.run() {
        Ok(Outcome::Series(s)) => s,
        other => panic!("{other:?}"),
    };
    let token = suspension_lab::cancel::Token::new();
    token.cancel();
    // cancelled: no series at all (not a partial one reported as a divergence)
    match e.run_cancellable(&token) {
        Err(err) => assert!(err.is_cancelled(), "{err:?}"),
        Ok(o) => panic!("a cancelled run gave {o:?}"),
    }
    // and the token is that run's only: the next run is whole
    let again: Series = match e.run() {
        Ok(Outcome::Series(s)) => s,
        other => panic!("{other:?}"),
    };
    assert_eq!(again.t.len(), full.t.len());
}
