//! The lab records what a student does into the progress store: answers with the value typed,
//! hints, reveals (an answer typed after `x` earns no credit), and the page.

use std::sync::Arc;
use suspension_lab::lesson::{Block, DirectiveKind, Pack};
use suspension_lab::progress::{MemoryStore, Progress, ProgressStore};
use suspension_lab::tui::app::App;
use suspension_lab::tui::theme::Theme;
use suspension_lab::tui::{handle_key, keys};

fn press(app: &mut App, keys_: &str) {
    for k in keys::parse_keys(keys_).expect("valid key string") {
        handle_key(app, k);
    }
}

/// The first (lesson, page) of the built-in pack with a question.
fn question_page(pack: &Pack) -> (usize, usize) {
    for (li, l) in pack.lessons.iter().enumerate() {
        for (si, s) in l.steps.iter().enumerate() {
            if s.blocks
                .iter()
                .any(|b| matches!(b, Block::Directive(d) if matches!(d.kind, DirectiveKind::Question(_))))
            {
                return (li, si);
            }
        }
    }
    panic!("the built-in pack has a question");
}

#[test]
fn revealing_is_recorded_and_a_later_right_answer_earns_nothing() {
    let pack = Arc::new(Pack::builtin().expect("built-in pack"));
    let key = pack.progress_key("alice");
    let store: Arc<dyn ProgressStore> = Arc::new(MemoryStore::default());
    let mut app = App::home(
        pack.clone(),
        Progress::new(key.clone()),
        Some(store.clone()),
        Theme::default(),
    );
    let (li, si) = question_page(&pack);
    press(
        &mut app,
        &format!("{}<Enter>{}", "<Down>".repeat(li), "n".repeat(si)),
    );
    let q = app.question().expect("a question on the page").clone();
    let answer = q.question.answer_value().expect("the answer computes");
    press(&mut app, &format!("a{}<Enter>", answer * 3.0));
    press(&mut app, "x");
    let typed = suspension_lab::fmt_sig(answer, 6);
    press(&mut app, &format!("a{typed}<Enter>"));
    // what the store holds, read back as the gradebook would
    let stored = Progress::load(store.as_ref(), key).expect("load");
    let lesson = &pack.lessons[li].id;
    let qp = &stored.lessons[lesson].questions[&q.question.id];
    assert_eq!(qp.attempts, 2);
    assert_eq!(qp.values[1], typed, "the value typed is recorded");
    assert!(qp.revealed && qp.revealed_at.is_some());
    assert!(!qp.correct, "no credit after the reveal");
    assert!(qp.correct_after_reveal, "and it is marked");
    assert_eq!(stored.lessons[lesson].step, si);
    assert!(app.progress.pending().is_empty(), "everything was stored");
}
