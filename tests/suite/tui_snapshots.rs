//! Frames of the terminal lab as a user sees them, rendered into ratatui's TestBackend at
//! 80x24 and 120x40, after replaying a key string through the real key map and `update`
//! (gitu style: `session("quarter-car", "<Down><Right>")`). Numbers on screen are rounded by the
//! view (3-4 significant digits), so the snapshots are stable.

use ratatui::backend::TestBackend;
use ratatui::Terminal;
use std::sync::Arc;
use suspension_lab::catalog::Catalog;
use suspension_lab::model::Model;
use suspension_lab::tui::app::{update, App, Message, Screen, SliderExt};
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
// c = 0 with Euler: no step is stable for the undamped modes, and the lab says so
snap!(euler_undamped_mode, {
    let mut app =
        App::lab(model("quarter-car"), &[("c".into(), 0.0)], Theme::default()).expect("lab opens");
    press(&mut app, "sss");
    app
});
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
    let text = include_str!("../../models/quarter-car.toml").replace(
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
    assert_eq!(s.name(), "c");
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
            .is_some_and(|l| l.sliders.iter().any(|s| s.name() == "c"))
        {
            break;
        }
        press(&mut app, "n");
    }
    let i = app
        .live()
        .and_then(|l| l.sliders.iter().position(|s| s.name() == "c"))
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
    let answer = q.question.answer_value().expect("answer computes");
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
        controllers: vec![suspension_lab::control::ControllerSpec::parse(
            "pid:output=body,kp=1e7,kd=1e5",
        )
        .expect("parses")],
        bode: Default::default(),
        sliders: vec![],
        physics: vec![Default::default()],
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
    // lesson 6, page 5: two charts; v shows the second
    let mut app = home(&open_keys(5, 4));
    let screen = frame(&app, 120, 40).backend().to_string();
    assert!(screen.contains("[1/2, v: next]"), "{screen}");
    press(&mut app, "v");
    let screen = frame(&app, 120, 40).backend().to_string();
    assert!(screen.contains("[2/2, v: next]"), "{screen}");
}

/// The symbol of the cell at column `x`, row `y`.
fn sym(buf: &ratatui::buffer::Buffer, x: u16, y: u16) -> String {
    buf.cell((x, y))
        .map(|c| c.symbol().to_string())
        .unwrap_or_default()
}

/// Every chart x axis in a buffer: `(axis row, first data column, data width)`. An axis is a
/// `└` followed by a run of `─`/`┴` that does not end in `┘` (a block's bottom border does).
fn x_axes(buf: &ratatui::buffer::Buffer) -> Vec<(u16, u16, u16)> {
    let a = buf.area;
    let mut out = Vec::new();
    for y in a.top()..a.bottom() {
        for x in a.left()..a.right() {
            if sym(buf, x, y) != "└" {
                continue;
            }
            let mut e = x + 1;
            while e < a.right() && matches!(sym(buf, e, y).as_str(), "─" | "┴") {
                e += 1;
            }
            if e > x + 1 && (e == a.right() || sym(buf, e, y) != "┘") {
                out.push((y, x + 1, e - x - 1));
            }
        }
    }
    out
}

/// The words of row `y` between columns `x0..x1`: `(first column, text)`.
fn words(buf: &ratatui::buffer::Buffer, y: u16, x0: u16, x1: u16) -> Vec<(u16, String)> {
    let mut out: Vec<(u16, String)> = Vec::new();
    let mut cur: Option<(u16, String)> = None;
    for x in x0..x1 {
        let s = sym(buf, x, y);
        if s.trim().is_empty() || s == "│" {
            if let Some(w) = cur.take() {
                out.push(w);
            }
        } else {
            match &mut cur {
                Some((_, t)) => t.push_str(&s),
                None => cur = Some((x, s)),
            }
        }
    }
    out.extend(cur);
    out
}

/// The column ratatui's braille canvas draws x on, for data starting at column `x0`, `w`
/// columns wide, bounds `b`: dot `round(u·(2w − 1))`, u = (x − b0)/(b1 − b0), two dots a column
/// (ratatui-widgets 0.3 `canvas::Painter::get_point` with `BrailleGrid::resolution`).
fn braille_column(x: f64, b: [f64; 2], x0: u16, w: u16) -> f64 {
    let u = (x - b[0]) / (b[1] - b[0]);
    x0 as f64 + ((u * (2.0 * w as f64 - 1.0)).round() / 2.0).floor()
}

/// Checks that the labels under each x axis sit on the column of their value (centre within
/// ±1 column); `value` maps a label to its x (None: not a label). Returns the labels checked.
fn check_x_labels(
    buf: &ratatui::buffer::Buffer,
    bounds: [f64; 2],
    value: impl Fn(&str) -> Option<f64>,
    what: &str,
) -> usize {
    let mut n = 0;
    let axes = x_axes(buf);
    assert!(!axes.is_empty(), "{what}: no x axis found");
    for (row, x0, w) in axes {
        // the labels' row is under the axis, from the y-label column to the panel edge
        let lo = x0.saturating_sub(8);
        let hi = (x0 + w + 3).min(buf.area.right());
        for (start, text) in words(buf, row + 1, lo, hi) {
            let Some(v) = value(&text) else { continue };
            let want = braille_column(v, bounds, x0, w);
            let centre = start as f64 + (text.chars().count() as f64 - 1.0) / 2.0;
            assert!(
                (centre - want).abs() <= 1.0,
                "{what}: label {text:?} centred at column {centre}, its value {v} is drawn at column {want} (data {x0}..{})",
                x0 + w
            );
            n += 1;
        }
    }
    n
}

/// Item 7 of issue 8: ratatui spreads more than three axis labels only approximately (its
/// issue #334: at 120x40 the "1" stood 2–3 columns right of 1 Hz, "10" about 5 left of 10 Hz).
/// Every decade label of a Bode chart must sit on its frequency's column, at every size: the
/// lab's Bode page at 80x24, 100x30, 120x40 and the Bode chart alone at widths 30..140.
#[test]
fn bode_frequency_labels_sit_at_their_frequencies() {
    let decade = |t: &str| -> Option<f64> {
        let f: f64 = t.parse().ok()?;
        let l = f.log10();
        (f > 0.0 && (l - l.round()).abs() < 1e-12).then_some(l)
    };
    for (w, h) in [(80, 24), (100, 30), (120, 40), (90, 28), (140, 45)] {
        let app = session("quarter-car", "5");
        let t = frame(&app, w, h);
        // default grid 0.1..100 Hz: the axis spans log10 f = -1..2, labels 0.1, 1, 10, 100
        let n = check_x_labels(
            t.backend().buffer(),
            [-1.0, 2.0],
            decade,
            &format!("{w}x{h}"),
        );
        assert!(n >= 4, "{w}x{h}: only {n} decade labels found");
    }
    // the chart alone, every width from 30 to 140 columns
    use suspension_lab::experiment::{BodeSpec, Experiment, Kind, Outcome};
    use suspension_lab::tui::widgets::chart;
    let Outcome::Bode(fr) = Experiment::new(model("quarter-car"), Kind::Bode(BodeSpec::default()))
        .run()
        .expect("bode runs")
    else {
        panic!("not a Bode result");
    };
    for w in 30..=140u16 {
        for part in [chart::BodePart::Magnitude, chart::BodePart::Phase] {
            let plot = chart::bode_plot(&fr, None, part, w as usize, &[]);
            let area = ratatui::layout::Rect::new(0, 0, w, 14);
            let mut buf = ratatui::buffer::Buffer::empty(area);
            chart::render(&plot, &Theme::default(), area, &mut buf);
            let n = check_x_labels(&buf, [-1.0, 2.0], decade, &format!("chart {w} wide"));
            assert_eq!(n, 4, "chart {w} wide: {n} labels");
        }
    }
}

/// Time axes and y axes keep ratatui's placement of two or three labels, which is right to
/// ±1 column / row: checked here so that a change in ratatui would show.
#[test]
fn time_and_y_axis_labels_sit_at_their_values() {
    use suspension_lab::experiment::Outcome;
    use suspension_lab::tui::widgets::chart;
    for (w, h) in [(80, 24), (100, 30), (120, 40)] {
        let app = session("quarter-car", "");
        let t = frame(&app, w, h);
        // the step page: t = 0..5 s, labels 0, 2.5, 5
        let time = |s: &str| {
            s.parse::<f64>()
                .ok()
                .filter(|v| [0.0, 2.5, 5.0].contains(v))
        };
        let n = check_x_labels(t.backend().buffer(), [0.0, 5.0], time, &format!("{w}x{h}"));
        assert_eq!(n, 3, "{w}x{h}: time labels");
    }
    // y labels: ratatui puts label i of 3 on row bottom − 1 − i·(H − 1)/2 of the data area; the
    // canvas draws y on row top + round((y1 − y)/(y1 − y0)·(4H − 1))/4
    let app = session("quarter-car", "");
    let Some(Outcome::Series(s)) = app.live().and_then(|l| l.result.as_ref().ok()) else {
        panic!("no series");
    };
    for (w, h) in [(60u16, 12u16), (80, 20), (100, 31), (120, 40)] {
        let plot = chart::series_plot(s, None, &[0], 1.0, w as usize, &[]);
        let area = ratatui::layout::Rect::new(0, 0, w, h);
        let mut buf = ratatui::buffer::Buffer::empty(area);
        chart::render(&plot, &Theme::default(), area, &mut buf);
        let (axis_row, x0, _) = x_axes(&buf)[0];
        // data rows: from the row under the legend line to the row above the axis
        let (top, bottom) = (1u16, axis_row);
        let rows = bottom - top;
        let [y0, y1] = plot.y_bounds;
        for (k, label) in plot.y_labels.iter().enumerate() {
            let v = y0 + (y1 - y0) * k as f64 / 2.0;
            let want = top as f64
                + (((y1 - v) / (y1 - y0) * (4.0 * rows as f64 - 1.0)).round() / 4.0).floor();
            let row = (top..bottom)
                .find(|&r| words(&buf, r, 0, x0).iter().any(|(_, t)| t == label))
                .unwrap_or_else(|| panic!("{w}x{h}: y label {label} not found"));
            assert!(
                (row as f64 - want).abs() <= 1.0,
                "{w}x{h}: y label {label} on row {row}, its value on row {want}"
            );
        }
    }
}
