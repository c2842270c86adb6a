//! The whole state of the terminal app (`App`) and its screen stack.

use crate::experiment::Outcome;
use crate::lesson::progress::{Progress, ProgressStore};
use crate::lesson::Pack;
use crate::model::Model;
use std::sync::Arc;

use super::background::Solver;
use super::live::Live;
use super::screens::home::Home;
use super::screens::lesson::{LessonView, QuestionState};
use super::screens::sandbox::{Choice, Lab};
use super::theme::Theme;

/// A screen of the app; `Back` returns to the one below it.
#[derive(Debug, Clone)]
pub enum Screen {
    Lab(Box<Lab>),
    Home(Home),
    Lesson(Box<LessonView>),
}

/// The whole state of the terminal app.
#[derive(Debug)]
pub struct App {
    pub screens: Vec<Screen>,
    /// The lesson pack (None: the sandbox alone).
    pub pack: Option<Arc<Pack>>,
    pub progress: Progress,
    /// Where progress is saved (None: not saved, e.g. in tests).
    pub store: Option<Arc<dyn ProgressStore>>,
    /// A message for the status line (e.g. progress could not be saved).
    pub notice: Option<String>,
    pub help: bool,
    pub quit: bool,
    pub theme: Theme,
    /// Animation frame counter (advanced by `Tick`).
    pub frame: u64,
    /// Where solves run (inline unless [`App::in_background`]).
    pub solver: Solver,
}

impl App {
    /// The sandbox on a model.
    pub fn lab(
        model: Arc<Model>,
        overrides: &[(String, f64)],
        theme: Theme,
    ) -> Result<App, super::error::SandboxError> {
        let lab = Lab::new(model, overrides)?;
        Ok(App::with(
            Screen::Lab(Box::new(lab)),
            None,
            Progress::default(),
            None,
            theme,
        ))
    }

    /// The pack home of a lesson pack.
    pub fn home(
        pack: Arc<Pack>,
        progress: Progress,
        store: Option<Arc<dyn ProgressStore>>,
        theme: Theme,
    ) -> App {
        App::with(
            Screen::Home(Home::default()),
            Some(pack),
            progress,
            store,
            theme,
        )
    }

    /// An app showing `first`, with its first solves handed to the (inline) solver.
    fn with(
        first: Screen,
        pack: Option<Arc<Pack>>,
        progress: Progress,
        store: Option<Arc<dyn ProgressStore>>,
        theme: Theme,
    ) -> App {
        let mut app = App {
            screens: vec![first],
            pack,
            progress,
            store,
            notice: None,
            help: false,
            quit: false,
            theme,
            frame: 0,
            solver: Solver::default(),
        };
        app.dispatch();
        app
    }

    pub fn screen(&self) -> Option<&Screen> {
        self.screens.last()
    }

    pub fn live(&self) -> Option<&Live> {
        match self.screen()? {
            Screen::Lab(l) => Some(&l.live),
            Screen::Lesson(v) => v.live.as_ref().map(|x| &x.1),
            Screen::Home(_) => None,
        }
    }

    /// The question of the lesson on screen.
    pub fn question(&self) -> Option<&QuestionState> {
        match self.screen()? {
            Screen::Lesson(v) => v.question.as_ref(),
            _ => None,
        }
    }

    pub(crate) fn save(&mut self) {
        if let Some(store) = &self.store {
            if let Err(e) = self.progress.flush(store.as_ref()) {
                self.notice = Some(format!("progress not saved: {e}"));
            }
        }
    }

    /// Whether the screen animates (the modes view); the run loop ticks only then.
    pub fn animating(&self) -> bool {
        !self.help
            && match self.screen() {
                Some(Screen::Lab(l)) => {
                    l.choice == Choice::Modes && matches!(l.live.result, Ok(Outcome::Modes(_)))
                }
                Some(Screen::Lesson(v)) => v
                    .live
                    .as_ref()
                    .is_some_and(|l| matches!(l.1.result, Ok(Outcome::Modes(_)))),
                _ => false,
            }
    }

    pub fn editing(&self) -> bool {
        self.live().is_some_and(|l| l.edit.is_some())
            || self.question().is_some_and(|q| q.input.is_some())
    }
}
