//! The pack home: the lessons with the student's progress, then a sandbox per model.

use crate::tui::message::Message;
use crate::tui::screens::lesson::LessonView;
use crate::tui::screens::sandbox::Lab;
use crate::tui::state::{App, Screen};

/// The pack home: the lessons with the student's progress, then a sandbox per model.
#[derive(Debug, Clone, Default)]
pub struct Home {
    pub selected: usize,
}

/// The messages of the pack home: move the selection, open a lesson or a sandbox.
pub fn update(app: &mut App, msg: Message) {
    let Some(Screen::Home(home)) = app.screens.last_mut() else {
        return;
    };
    let Some(pack) = app.pack.clone() else { return };
    let n = pack.lessons.len() + pack.catalog.models.len();
    match msg {
        Message::FocusNext if n > 0 => home.selected = (home.selected + 1) % n,
        Message::FocusPrev if n > 0 => home.selected = (home.selected + n - 1) % n,
        Message::Open => {
            let sel = home.selected;
            if let Some(l) = pack.lessons.get(sel) {
                let step = app.progress.lessons.get(&l.id).map(|p| p.step).unwrap_or(0);
                if let Some(v) = LessonView::open(&pack, sel, step) {
                    // a status line from before (a finished lesson, an old error) is stale now
                    app.notice = None;
                    app.progress.set_step(&l.id, v.step);
                    app.screens.push(Screen::Lesson(Box::new(v)));
                    app.save();
                }
            } else if let Some(m) = pack.catalog.models.get(sel - pack.lessons.len()) {
                match Lab::new(m.clone(), &[]) {
                    Ok(lab) => app.screens.push(Screen::Lab(Box::new(lab))),
                    Err(e) => app.notice = Some(e.to_string()),
                }
            }
        }
        _ => {}
    }
}
