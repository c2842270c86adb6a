//! Lesson numbers and answers go through the jobs service (issue 20, item 9): a page whose
//! answer and computed number are expensive opens at once with "computing…", its keys are
//! answered while they compute, leaving it cancels them, and `check` reports the one over the
//! work limit at FILE:LINE:COL. The pack is tests/packs/expensive-answer: its question asks
//! for the RMS over t_end = 999 s by rk45 on a class H road at 100 m/s (999 001 samples × 4
//! states = 3 996 004 sample-states, four times the limit of 1 000 000), and its prose has
//! `{{ 2 * pi as 4 }}` (6.283, by hand) and `{{ rms(body) with t_end = 999 }}` (over the
//! limit too).
//!
//! The workers are held at their test gate, so nothing here is timed: "at once" means the
//! frame is drawn while no job can have run.

use ratatui::backend::TestBackend;
use ratatui::Terminal;
use std::path::Path;
use std::sync::{mpsc, Arc};
use suspension_lab::jobs::Gate;
use suspension_lab::lesson::Pack;
use suspension_lab::tui::app::App;
use suspension_lab::tui::background::{SharedPool, Solver};
use suspension_lab::tui::theme::Theme;
use suspension_lab::tui::{handle_key, keys, view};

fn pack() -> Arc<Pack> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/packs/expensive-answer");
    Arc::new(Pack::load(&dir).expect("the pack loads"))
}

fn press(app: &mut App, keys_: &str) {
    for k in keys::parse_keys(keys_).expect("valid key string") {
        handle_key(app, k);
    }
}

fn frame(app: &App) -> String {
    let mut t = Terminal::new(TestBackend::new(120, 50)).expect("test terminal");
    t.draw(|f| view::view(app, f)).expect("draw");
    t.backend().to_string()
}

/// Loading reads the numbers but computes none (the home shows without running anything):
/// the page keeps a marker for each, and the one over the limit is refused before it runs.
#[test]
fn loading_computes_no_number_and_the_expensive_one_is_refused() {
    let p = pack();
    let step = &p.lessons[0].steps[0];
    assert_eq!(step.numbers.len(), 2);
    let cheap = step.numbers[0]
        .compute(&suspension_lab::cancel::Token::never())
        .expect("2π computes");
    assert_eq!(cheap, "6.283");
    let dear = step.numbers[1].cost();
    assert_eq!(dear.work(), 3_996_004.0, "999 001 samples × 4 states");
    let refused = step.numbers[1]
        .compute(&suspension_lab::cancel::Token::never())
        .expect_err("over the limit");
    assert!(refused.starts_with("too much work to compute"), "{refused}");
}

/// Held workers: the page is drawn at once with "computing…" in its text; a hint and a typed
/// answer are taken meanwhile ("checking…"); when the workers go on, 2π fills in, the number
/// over the limit shows `?` and the answer says why it cannot be graded.
#[test]
fn the_page_opens_at_once_and_keys_work_while_its_numbers_compute() {
    let (open, held) = mpsc::channel::<()>();
    let mut app = App::home(pack(), Default::default(), None, Theme::default())
        .in_background_gated(Some(held));
    press(&mut app, "<Enter>");
    assert!(app.busy(), "the page's numbers are in flight");
    let waiting = frame(&app);
    assert!(waiting.contains("Two pi is computing…"), "{waiting}");
    assert!(!waiting.contains("6.283"), "{waiting}");
    // keys are answered while the numbers compute
    press(&mut app, "h");
    assert!(
        frame(&app).contains("square root of the mean square"),
        "the hint shows at once"
    );
    press(&mut app, "a0.1<Enter>");
    let checking = frame(&app);
    assert!(checking.contains("checking…"), "{checking}");
    drop(open);
    app.settle();
    assert!(!app.busy());
    let done = frame(&app);
    assert!(done.contains("Two pi is 6.283."), "{done}");
    assert!(done.contains("long ride is ? m"), "{done}");
    assert!(!done.contains("computing…"), "{done}");
    assert!(done.contains("cannot be graded: too much work"), "{done}");
}

/// Inline (the snapshot tests' mode) the numbers are there in the first frame.
#[test]
fn inline_the_numbers_are_in_the_first_frame() {
    let mut app = App::home(pack(), Default::default(), None, Theme::default());
    press(&mut app, "<Enter>");
    assert!(!app.busy());
    let f = frame(&app);
    assert!(f.contains("Two pi is 6.283."), "{f}");
    assert!(!f.contains("computing…"), "{f}");
}

/// Leaving the page cancels what it still computes: on a shared pool held at its gate, the
/// page's waiting jobs are gone from the queue as soon as the page is left.
#[test]
fn leaving_the_page_cancels_its_numbers() {
    let (open, held) = mpsc::channel::<()>();
    let pool = SharedPool::start_gated(1, Some(Gate::on(held))).expect("pool");
    let mut app = App::home(pack(), Default::default(), None, Theme::default())
        .with_solver(Solver::shared(&pool, 7));
    press(&mut app, "<Enter>");
    // one job runs (held at the gate); the page's other jobs wait
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(30);
    while pool.waiting() > 2 && std::time::Instant::now() < deadline {
        std::thread::yield_now();
    }
    assert!(pool.waiting() >= 1, "the page's numbers wait");
    press(&mut app, "<Esc>");
    assert_eq!(pool.waiting(), 0, "leaving the page cancelled them");
    assert!(!app.busy());
    drop(open);
}

/// A page of 5 000 questions, each with a computed number in its prompt: it opens with
/// nothing computed (the worker is held), the question on screen says "computing…", and
/// every question is there to rotate through.
#[test]
fn a_page_of_five_thousand_questions_opens_without_computing() {
    let dir = std::env::temp_dir().join(format!("suspension-lab-jobs-5000-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    std::fs::write(
        dir.join("pack.toml"),
        "format_version = 1\nid = \"many\"\ntitle = \"Many\"\nlessons = [\"a.md\"]\n",
    )
    .expect("write");
    let mut lesson =
        String::from("+++\nid = \"a\"\ntitle = \"A\"\nmodel = \"quarter-car\"\n+++\n\n# Many\n\n");
    for i in 0..5000 {
        lesson.push_str(&format!(
            "```question\nid = \"q{i}\"\nprompt = \"The peak is {{{{ peak(body) }}}} m; and {i}?\"\nanswer = \"{i}\"\n```\n\n"
        ));
    }
    std::fs::write(dir.join("a.md"), lesson).expect("write");
    let pack = Arc::new(Pack::load(&dir).expect("loads"));
    let (open, held) = mpsc::channel::<()>();
    let mut app =
        App::home(pack, Default::default(), None, Theme::default()).in_background_gated(Some(held));
    press(&mut app, "<Enter>");
    let f = frame(&app);
    assert!(f.contains("The peak is computing… m; and 0?"), "{f}");
    match app.screens.last() {
        Some(suspension_lab::tui::state::Screen::Lesson(v)) => {
            assert_eq!(v.question_pos, (1, 5000));
        }
        other => panic!("a lesson page, got {other:?}"),
    }
    drop(open);
    let _ = std::fs::remove_dir_all(&dir);
}
