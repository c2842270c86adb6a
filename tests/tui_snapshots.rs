//! Frames of the terminal lab as a user sees them, rendered into ratatui's TestBackend at
//! 80x24 and 120x40, after replaying a key string through the real key map and `update`
//! (gitu style: `session("quarter-car", "<Down><Right>")`). Numbers on screen are rounded by the
//! view (3-4 significant digits), so the snapshots are stable.

use ratatui::backend::TestBackend;
use ratatui::Terminal;
use std::sync::Arc;
use suspension_lab::catalog::Catalog;
use suspension_lab::model::Model;
use suspension_lab::tui::app::{update, App, Message, Screen};
use suspension_lab::tui::theme::Theme;
use suspension_lab::tui::{handle_key, keys, view};

fn model(id: &str) -> Arc<Model> {
    Catalog::builtin()
        .expect("built-in models load")
        .get(id)
        .expect("model exists")
}

/// The sandbox on a model after a key string.
fn session(id: &str, keys_: &str) -> App {
    let mut app = App::lab(model(id), &[], Theme::default()).expect("lab opens");
    press(&mut app, keys_);
    app
}

fn press(app: &mut App, keys_: &str) {
    for k in keys::parse_keys(keys_).expect("valid key string") {
        handle_key(app, k);
    }
}

fn frame(app: &App, w: u16, h: u16) -> Terminal<TestBackend> {
    let mut t = Terminal::new(TestBackend::new(w, h)).expect("test terminal");
    t.draw(|f| view::view(app, f)).expect("draw");
    t
}

macro_rules! snap {
    ($name:ident, $app:expr) => {
        #[test]
        fn $name() {
            let app = $app;
            insta::assert_snapshot!(
                concat!(stringify!($name), "_80x24"),
                frame(&app, 80, 24).backend()
            );
            insta::assert_snapshot!(
                concat!(stringify!($name), "_120x40"),
                frame(&app, 120, 40).backend()
            );
        }
    };
}

snap!(lab_quarter_car_step, session("quarter-car", ""));
snap!(
    lab_quarter_car_damping_moved,
    session("quarter-car", "<Down><Down><Down><Right><Right><Right>")
);
snap!(bode_quarter_car, session("quarter-car", "5"));
snap!(modes_quarter_car, {
    let mut app = session("quarter-car", "6");
    for _ in 0..7 {
        update(&mut app, Message::Tick);
    }
    app
});
snap!(modes_half_car_second_mode, {
    let mut app = session("half-car", "6m");
    for _ in 0..7 {
        update(&mut app, Message::Tick);
    }
    app
});
// 7 undamped modes, 6 oscillatory damped modes and 2 real eigenvalues in separate sections
snap!(modes_full_car, session("full-car", "6"));
// c = 0: an undamped Bode peak says "unbounded", never a dB value
snap!(bode_half_car_undamped, {
    let mut app =
        App::lab(model("half-car"), &[("c".into(), 0.0)], Theme::default()).expect("lab opens");
    press(&mut app, "5");
    app
});
snap!(help_overlay, session("quarter-car", "?"));
snap!(
    euler_above_stability_limit,
    session("quarter-car", "sss<Up><Enter>0.02<Enter>")
);
snap!(
    typed_value_rejected,
    session("quarter-car", "<Down><Down><Down><Enter>9000<Enter>")
);
snap!(lab_full_car_random_road, session("full-car", "4"));

#[test]
fn too_small_terminal() {
    let app = session("quarter-car", "");
    insta::assert_snapshot!("too_small_50x15", frame(&app, 50, 15).backend());
    insta::assert_snapshot!("too_small_59x24", frame(&app, 59, 24).backend());
}

/// A model whose wheel mass may be set to zero: the chart panel says why nothing can be
/// computed, and the lab keeps running.
#[test]
fn model_that_fails_to_solve() {
    let text = include_str!("../models/quarter-car.toml").replace(
        "mu = { value = 60, unit = \"kg\", label = \"Wheel (unsprung) mass\", min = 20,",
        "mu = { value = 60, unit = \"kg\", label = \"Wheel (unsprung) mass\", min = 0,",
    );
    let m = Arc::new(Model::parse(&text, "quarter-car-zero.toml").expect("fixture parses"));
    let mut app = App::lab(m, &[], Theme::default()).expect("lab opens");
    press(&mut app, "<Down><Home>");
    let live = app.live().expect("lab");
    assert!(live.result.is_err(), "a zero wheel mass must not solve");
    insta::assert_snapshot!("solve_error_80x24", frame(&app, 80, 24).backend());
    insta::assert_snapshot!("solve_error_120x40", frame(&app, 120, 40).backend());
    // and it recovers
    press(&mut app, "r");
    assert!(app.live().expect("lab").result.is_ok());
}

/// The issue's example session: the full car, focus the damping slider, → five times.
#[test]
fn full_car_damping_five_steps() {
    let app = session(
        "full-car",
        "<Down><Down><Down><Down><Down><Down><Down><Down><Right><Right><Right><Right><Right>",
    );
    let live = app.live().expect("lab");
    let s = &live.sliders[live.focus];
    assert_eq!(s.name, "c");
    assert_eq!(s.value, 4500.0);
    assert!(live.ghost.is_some(), "the previous curve stays as a ghost");
    insta::assert_snapshot!(
        "full_car_damping_five_steps_120x40",
        frame(&app, 120, 40).backend()
    );
}

#[test]
fn slider_keys_do_what_the_help_says() {
    let mut app = session("quarter-car", "<Down><Down><Down>");
    let c = |app: &App| {
        app.live()
            .map(|l| l.sliders[l.focus].value)
            .unwrap_or(f64::NAN)
    };
    assert_eq!(c(&app), 1000.0);
    press(&mut app, "<S-Right>");
    assert_eq!(c(&app), 2000.0);
    press(&mut app, "]");
    assert_eq!(c(&app), 2010.0);
    press(&mut app, "[[");
    assert_eq!(c(&app), 1990.0);
    press(&mut app, "<End>");
    assert_eq!(c(&app), 5000.0);
    press(&mut app, "<Right>");
    assert_eq!(c(&app), 5000.0, "clamped at the maximum");
    press(&mut app, "<Home>");
    assert_eq!(c(&app), 0.0);
    press(&mut app, "r");
    assert_eq!(c(&app), 1000.0);
    press(&mut app, "<Enter>25x<Bs>00<Enter>");
    assert_eq!(c(&app), 2500.0);
    press(&mut app, "<Enter>abc<Enter>");
    assert!(app.editing(), "an invalid value keeps the field open");
    press(&mut app, "<Esc>");
    assert!(!app.editing());
    assert_eq!(c(&app), 2500.0);
    assert!(!app.quit);
    press(&mut app, "?");
    assert!(app.help);
    press(&mut app, "x");
    assert!(!app.help, "any key closes the help");
    press(&mut app, "q");
    assert!(app.quit);
}

#[test]
fn key_releases_are_ignored() {
    use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyEventKind, KeyEventState, KeyModifiers};
    let mut app = session("quarter-car", "");
    let release = KeyEvent {
        code: KeyCode::Char('q'),
        modifiers: KeyModifiers::NONE,
        kind: KeyEventKind::Release,
        state: KeyEventState::NONE,
    };
    assert!(!handle_key(&mut app, release));
    assert!(!app.quit);
}

#[test]
fn zoom_and_outputs_change_the_chart() {
    let mut app = session("quarter-car", "");
    let before = frame(&app, 80, 24).backend().to_string();
    press(&mut app, "++");
    let zoomed = frame(&app, 80, 24).backend().to_string();
    assert_ne!(before, zoomed);
    assert!(zoomed.contains("window 1.25 s"), "{zoomed}");
    press(&mut app, "o");
    let next = frame(&app, 80, 24).backend().to_string();
    assert!(next.contains("body_velocity"), "{next}");
}

#[test]
fn status_bar_and_help_come_from_the_key_map() {
    let app = session("quarter-car", "");
    let screen = frame(&app, 120, 40).backend().to_string();
    for (k, what) in keys::status_hints(&app).into_iter().take(4) {
        assert!(
            screen.contains(k) && screen.contains(what),
            "status bar lacks {k} {what}"
        );
    }
    let app = session("quarter-car", "?");
    let screen = frame(&app, 120, 40).backend().to_string();
    for b in keys::KEYMAP
        .iter()
        .filter(|b| b.context == keys::Context::Sliders)
    {
        if !matches!(b.message, Some(Message::Choose(_))) {
            assert!(screen.contains(b.help), "help overlay lacks '{}'", b.help);
        }
    }
}

/// Every screen renders at every small size without panicking.
#[test]
fn renders_at_any_size() {
    let apps = [
        session("quarter-car", ""),
        session("quarter-car", "5"),
        session("full-car", "6m"),
        session("quarter-car", "?"),
        session("quarter-car", "<Enter>12"),
        session("quarter-car", "sss<Up><Enter>0.05<Enter>"),
    ];
    for app in &apps {
        for w in 0..=30u16 {
            for h in 0..=12u16 {
                let mut t = Terminal::new(TestBackend::new(w, h)).expect("terminal");
                t.draw(|f| view::view(app, f)).expect("draw");
            }
        }
        for (w, h) in [
            (60, 18),
            (61, 19),
            (79, 23),
            (119, 30),
            (120, 18),
            (200, 60),
            (60, 60),
            (300, 18),
        ] {
            let mut t = Terminal::new(TestBackend::new(w, h)).expect("terminal");
            t.draw(|f| view::view(app, f)).expect("draw");
        }
    }
}

#[test]
fn every_shipped_model_opens_in_every_experiment() {
    for m in Catalog::builtin().expect("models").models {
        let mut app = App::lab(m.clone(), &[], Theme::mono()).expect("lab opens");
        for k in ["1", "2", "3", "4", "5", "6"] {
            press(&mut app, k);
            let Some(Screen::Lab(lab)) = app.screen() else {
                panic!("lab screen")
            };
            assert!(
                lab.live.result.is_ok(),
                "{} / {k}: {:?}",
                m.id,
                lab.live.result.as_ref().err()
            );
            frame(&app, 80, 24);
        }
    }
}

// ------------------------------------------------------------------ pack home and lessons

use suspension_lab::lesson::progress::Progress;
use suspension_lab::lesson::{Block, DirectiveKind, Pack};

fn home(keys_: &str) -> App {
    let pack = Pack::builtin().expect("built-in pack loads");
    let mut app = App::home(Arc::new(pack), Progress::default(), None, Theme::default());
    press(&mut app, keys_);
    app
}

/// Keys that open lesson `lesson` (0-based) at page `step` from the pack home.
fn open_keys(lesson: usize, step: usize) -> String {
    format!("{}<Enter>{}", "<Down>".repeat(lesson), "n".repeat(step))
}

/// The first (lesson, page) holding a directive of each kind.
fn first_pages() -> Vec<(&'static str, usize, usize)> {
    let pack = Pack::builtin().expect("pack");
    let kinds = [
        "chart",
        "bode",
        "equations",
        "matrix",
        "modes",
        "compare",
        "question",
    ];
    let mut out = Vec::new();
    for k in kinds {
        'find: for (li, l) in pack.lessons.iter().enumerate() {
            for (si, s) in l.steps.iter().enumerate() {
                for b in &s.blocks {
                    let Block::Directive(d) = b else { continue };
                    let name = match &d.kind {
                        DirectiveKind::Chart(c)
                            if c.kind == suspension_lab::lesson::ChartKind::Bode =>
                        {
                            "bode"
                        }
                        DirectiveKind::Chart(_) => "chart",
                        DirectiveKind::Equations(_) => "equations",
                        DirectiveKind::Matrix(_) => "matrix",
                        DirectiveKind::Modes(_) => "modes",
                        DirectiveKind::Compare(_) => "compare",
                        DirectiveKind::Question(_) => "question",
                    };
                    if name == k {
                        out.push((k, li, si));
                        break 'find;
                    }
                }
            }
        }
    }
    out
}

#[test]
fn pack_home() {
    let app = home("");
    insta::assert_snapshot!("pack_home_80x24", frame(&app, 80, 24).backend());
    insta::assert_snapshot!("pack_home_120x40", frame(&app, 120, 40).backend());
}

#[test]
fn lesson_pages_with_each_directive() {
    let pages = first_pages();
    assert!(pages.len() >= 5, "directive kinds found: {pages:?}");
    for (kind, li, si) in pages {
        let app = home(&open_keys(li, si));
        insta::assert_snapshot!(
            format!("lesson_{kind}_120x40"),
            frame(&app, 120, 40).backend()
        );
        insta::assert_snapshot!(
            format!("lesson_{kind}_80x24"),
            frame(&app, 80, 24).backend()
        );
    }
}

/// The issue's example: open lesson 3, focus the damping slider, press → five times.
#[test]
fn lesson_3_damping_slider() {
    let mut app = home(&open_keys(2, 0));
    // find a page with a damping slider
    for _ in 0..10 {
        if app
            .live()
            .is_some_and(|l| l.sliders.iter().any(|s| s.name == "c"))
        {
            break;
        }
        press(&mut app, "n");
    }
    let i = app
        .live()
        .and_then(|l| l.sliders.iter().position(|s| s.name == "c"))
        .expect("lesson 3 has a damping slider");
    press(&mut app, &"<Down>".repeat(i));
    let before = app.live().map(|l| l.sliders[i].value).unwrap_or_default();
    press(&mut app, "<Right><Right><Right><Right><Right>");
    let live = app.live().expect("live chart");
    assert!(live.sliders[i].value > before);
    insta::assert_snapshot!(
        "lesson_3_damping_right_x5_120x40",
        frame(&app, 120, 40).backend()
    );
}

#[test]
fn answering_a_question_records_progress() {
    let (_, li, si) = first_pages()
        .into_iter()
        .find(|p| p.0 == "question")
        .expect("a question");
    let mut app = home(&open_keys(li, si));
    let q = app.question().expect("question on the page").clone();
    let answer = q.answer.clone().expect("answer computes");
    press(&mut app, "h");
    press(&mut app, &format!("a{}<Enter>", answer * 3.0));
    assert!(
        app.question()
            .and_then(|q| q.feedback.clone())
            .is_some_and(|f| !f.1),
        "a wrong answer is wrong"
    );
    press(
        &mut app,
        &format!("a{}<Enter>", suspension_lab::fmt_sig(answer, 6)),
    );
    assert!(
        app.question()
            .and_then(|q| q.feedback.clone())
            .is_some_and(|f| f.1),
        "the right answer is right"
    );
    let lesson_id = app
        .pack
        .as_ref()
        .map(|p| p.lessons[li].id.clone())
        .unwrap_or_default();
    let qp = &app.progress.lessons[&lesson_id].questions[&q.question.id];
    assert_eq!(qp.attempts, 2);
    assert!(qp.correct);
    assert_eq!(qp.hints_used, u32::from(!q.question.hints.is_empty()));
    assert_eq!(app.progress.lessons[&lesson_id].step, si);
    insta::assert_snapshot!("question_answered_120x40", frame(&app, 120, 40).backend());
}

/// Every page of every lesson renders (and small sizes do not panic).
#[test]
fn every_lesson_page_renders() {
    let pack = Pack::builtin().expect("pack");
    for (li, l) in pack.lessons.iter().enumerate() {
        let mut app = home(&open_keys(li, 0));
        for _ in 0..l.steps.len() {
            for (w, h) in [(80, 24), (120, 40), (60, 18), (30, 12), (1, 1)] {
                frame(&app, w, h);
            }
            press(&mut app, "n");
        }
        press(&mut app, "q");
        assert!(
            matches!(app.screen(), Some(Screen::Home(_))),
            "q goes back to the lessons"
        );
    }
}

/// The first page whose chart overlays several methods, and several controllers.
fn overlay_pages() -> Vec<(&'static str, usize, usize)> {
    let pack = Pack::builtin().expect("pack");
    let mut out = Vec::new();
    for (name, want) in [("methods", true), ("controllers", false)] {
        'find: for (li, l) in pack.lessons.iter().enumerate() {
            for (si, s) in l.steps.iter().enumerate() {
                for b in &s.blocks {
                    let Block::Directive(d) = b else { continue };
                    if let DirectiveKind::Chart(c) = &d.kind {
                        let hit = if want {
                            c.methods.len() > 1
                        } else {
                            !c.controllers.is_empty()
                        };
                        if hit {
                            out.push((name, li, si));
                            break 'find;
                        }
                    }
                }
            }
        }
    }
    out
}

#[test]
fn lesson_charts_overlay_every_method_and_controller() {
    let pages = overlay_pages();
    assert_eq!(pages.len(), 2, "{pages:?}");
    for (kind, li, si) in pages {
        let app = home(&open_keys(li, si));
        let screen = frame(&app, 120, 40).backend().to_string();
        if kind == "methods" {
            for m in ["(euler)", "(rk4)", "(rk45)", "(exact)"] {
                assert!(screen.contains(m), "{kind}: legend lacks {m}\n{screen}");
            }
        } else {
            assert!(
                screen.contains("(passive)"),
                "{kind}: legend lacks passive\n{screen}"
            );
        }
        insta::assert_snapshot!(format!("lesson_overlay_{kind}_120x40"), screen);
    }
}

#[test]
fn sandbox_pid_and_lqr_overlay_the_passive_car() {
    // 7: PID on travel; focus the kd slider (after the 5 parameters and kp, ki) and raise it
    let app = session("quarter-car", "7");
    let screen = frame(&app, 120, 40).backend().to_string();
    assert!(
        screen.contains("(passive)") && screen.contains("(pid)"),
        "{screen}"
    );
    insta::assert_snapshot!("lab_pid_120x40", screen);
    let app = session("quarter-car", "8");
    let screen = frame(&app, 120, 40).backend().to_string();
    assert!(screen.contains("(lqr)"), "{screen}");
    insta::assert_snapshot!("lab_lqr_80x24", frame(&app, 80, 24).backend());
    // the full car: LQR on four actuators
    let app = session("full-car", "8");
    let screen = frame(&app, 120, 40).backend().to_string();
    assert!(screen.contains("(lqr)"), "{screen}");
    // a model without an actuator says so in the chart panel
    let app = session("half-car", "7");
    let screen = frame(&app, 120, 40).backend().to_string();
    assert!(screen.contains("has no actuator"), "{screen}");
    // and back to a plain step response
    let app = session("quarter-car", "71");
    let screen = frame(&app, 120, 40).backend().to_string();
    assert!(
        !screen.contains("(pid)") && screen.contains("Step response"),
        "{screen}"
    );
}

#[test]
fn unstable_controller_message_in_the_chart_panel() {
    use suspension_lab::lesson::{ChartKind, ChartSpec};
    use suspension_lab::tui::app::Live;
    let m = model("quarter-car");
    let spec = ChartSpec {
        kind: ChartKind::Simulate,
        title: "Absurd PID".into(),
        model: m.clone(),
        set: vec![],
        simulation: suspension_lab::experiment::Simulation {
            roads: vec![suspension_lab::road::RoadSpec::parse("step:height=0.05").unwrap()],
            outputs: vec!["body".into()],
            ..Default::default()
        },
        methods: vec![suspension_lab::solve::Method::Exact],
        controllers: vec!["pid:output=body,kp=1e7,kd=1e5".into()],
        bode: Default::default(),
        sliders: vec![],
    };
    let live = Live::from_spec(&spec).expect("builds");
    let theme = Theme::default();
    let mut t = Terminal::new(TestBackend::new(80, 24)).expect("terminal");
    t.draw(|f| {
        let area = f.area();
        view::live_panel(&live, &theme, &spec.title, 0, area, f.buffer_mut());
    })
    .expect("draw");
    let screen = t.backend().to_string();
    assert!(screen.contains("unstable"), "{screen}");
    assert!(
        !screen.contains("NaN") && !screen.contains("inf"),
        "{screen}"
    );
    insta::assert_snapshot!("unstable_controller_80x24", t.backend());
}

#[test]
fn every_question_and_experiment_of_a_page_is_reachable() {
    // lesson 1, page 6 holds a modes directive and three questions
    let mut app = home(&open_keys(0, 5));
    let screen = frame(&app, 120, 40).backend().to_string();
    assert!(screen.contains("Question 1/3 (w: next)"), "{screen}");
    let first = app.question().map(|q| q.question.id.clone());
    press(&mut app, "w");
    let second = app.question().map(|q| q.question.id.clone());
    assert_ne!(first, second);
    assert!(frame(&app, 120, 40)
        .backend()
        .to_string()
        .contains("Question 2/3"));
    press(&mut app, "ww");
    assert_eq!(
        app.question().map(|q| q.question.id.clone()),
        first,
        "w cycles back"
    );
    // lesson 3, page 6: a modes view and a chart; v shows the second
    let mut app = home(&open_keys(2, 5));
    let screen = frame(&app, 120, 40).backend().to_string();
    assert!(screen.contains("[1/2, v: next]"), "{screen}");
    press(&mut app, "v");
    let screen = frame(&app, 120, 40).backend().to_string();
    assert!(screen.contains("[2/2, v: next]"), "{screen}");
}
