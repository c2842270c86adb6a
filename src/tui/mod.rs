//! The terminal lab (ratatui, Elm architecture): [`app`] holds the state, the messages and
//! `update`; [`keys`] is the one key map (it also writes the help overlay and the status bar);
//! [`view`] draws the state and changes nothing; [`theme`] decides colours.
//!
//! The run loop draws only when something changed (a key, a resize, an animation tick while
//! the modes view is open), so a slow SSH link does not flicker. The terminal is restored on
//! every exit: a normal quit, an error, a panic (ratatui's hook restores first), and SIGTERM /
//! SIGHUP (a dropped SSH session), which are turned into a clean quit.

pub mod app;
pub mod keys;
pub mod markdown;
pub mod theme;
pub mod view;
pub mod widgets;

use std::io;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use ratatui::crossterm::event::{self, Event, KeyEvent};

use app::{update, App, Message};

/// The animation period (about 20 frames a second).
pub const TICK: Duration = Duration::from_millis(50);
/// How often the loop wakes without events, to notice a termination signal.
const IDLE: Duration = Duration::from_millis(200);

/// Feeds one key event through the key map and `update`, as the run loop does. Returns
/// whether the state may have changed (and the screen should be redrawn).
pub fn handle_key(app: &mut App, key: KeyEvent) -> bool {
    match keys::message(app, key) {
        Some(msg) => {
            update(app, msg);
            true
        }
        None => false,
    }
}

/// Runs the app in the terminal until the user quits or a termination signal arrives.
pub fn run(mut app: App) -> io::Result<()> {
    let stop = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGTERM, signal_hook::consts::SIGHUP] {
        signal_hook::flag::register(sig, Arc::clone(&stop))?;
    }
    // try_init installs a panic hook that restores the terminal before the panic is reported
    let mut terminal = ratatui::try_init()?;
    let result = event_loop(&mut terminal, &mut app, &stop);
    // restore errors are ignored: after SIGHUP there may be no terminal left to restore
    let _ = ratatui::try_restore();
    result
}

fn event_loop(
    terminal: &mut ratatui::DefaultTerminal,
    app: &mut App,
    stop: &AtomicBool,
) -> io::Result<()> {
    let mut dirty = true;
    let mut last_tick = Instant::now();
    while !app.quit && !stop.load(Ordering::Relaxed) {
        if dirty {
            terminal.draw(|f| view::view(app, f))?;
            dirty = false;
        }
        let timeout = if app.animating() {
            TICK.saturating_sub(last_tick.elapsed())
        } else {
            IDLE
        };
        if event::poll(timeout)? {
            match event::read()? {
                Event::Key(key) => dirty |= handle_key(app, key),
                Event::Resize(..) => {
                    terminal.autoresize()?;
                    dirty = true;
                }
                Event::FocusGained => dirty = true,
                _ => {}
            }
        }
        if app.animating() && last_tick.elapsed() >= TICK {
            update(app, Message::Tick);
            last_tick = Instant::now();
            dirty = true;
        }
    }
    Ok(())
}

/// `suspension-lab lab MODEL`: the sandbox on one model.
pub fn run_lab(model: Arc<crate::model::Model>, overrides: &[(String, f64)]) -> Result<(), String> {
    let app = App::lab(model, overrides, theme::Theme::from_env())?;
    run(app).map_err(|e| format!("terminal error: {e}"))
}

/// `suspension-lab` (no subcommand): the pack home on a pack, with the student's progress.
pub fn run_home(
    pack: crate::lesson::Pack,
    store: Option<crate::lesson::progress::ProgressStore>,
) -> Result<(), String> {
    let (progress, warning) = match &store {
        Some(s) => match s.load() {
            Ok(l) => (l.progress, l.warning),
            Err(e) => (Default::default(), Some(e)),
        },
        None => (
            Default::default(),
            Some("no place to save progress (no home directory); use --progress FILE".into()),
        ),
    };
    let mut app = App::home(Arc::new(pack), progress, store, theme::Theme::from_env());
    app.notice = warning;
    run(app).map_err(|e| format!("terminal error: {e}"))
}
