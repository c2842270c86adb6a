//! The terminal lab (ratatui, Elm architecture): [`app`] holds the state, the messages and
//! `update`; [`keys`] is the one key map (it also writes the help overlay and the status bar);
//! [`view`] draws the state and changes nothing; [`theme`] decides colours.
//!
//! The run loop draws only when something changed (a key, a resize, an animation tick while
//! the modes view is open), so a slow SSH link does not flicker. The terminal is restored on
//! every exit: a normal quit, an error, a panic (ratatui's hook restores first), SIGTERM /
//! SIGHUP (a dropped SSH session) and SIGINT / SIGQUIT (raw mode turns Ctrl-C into a key, so
//! these come from outside), which are turned into a clean quit, and SIGABRT / SIGSEGV /
//! SIGBUS, which [`restore`] handles in an async-signal-safe way before the process dies.
//!
//! The lab runs over any byte stream: [`input`] decodes a terminal's bytes into keys and
//! [`session::Session`] draws to any `Write` at a size the caller gives (what the SSH classroom
//! plugs into); the local terminal is one adapter, with crossterm reading the tty. Both share
//! [`Driver`], the logic of one loop iteration.

pub mod app;
pub mod background;
pub mod error;
pub mod input;
pub mod keymap;
pub mod keys;
pub mod live;
pub mod markdown;
pub mod message;
pub mod numbers;
pub mod poles;
mod restore;
pub mod screens;
pub mod session;
pub mod side_view;
pub mod sliders;
pub mod state;
pub mod theme;
pub mod update;
pub mod view;
pub mod widgets;

use std::io;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use ratatui::crossterm::event::{self, Event, KeyEvent};

use app::{update, App, Message};

/// The animation period (about 20 frames a second).
pub const TICK: Duration = Duration::from_millis(50);
/// How often a loop wakes without events, to notice a termination signal.
pub const IDLE: Duration = Duration::from_millis(200);
/// How often a loop wakes while background work is in flight ([`App::busy`]).
pub const BUSY: Duration = Duration::from_millis(10);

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

/// The per-iteration logic that every run loop shares (the local terminal's in [`run`] and a
/// [`session::Session`]'s): events in, background results and animation ticks applied, and
/// whether (and when) the screen must be drawn. Time is passed in, so a loop driven by tests
/// is deterministic.
#[derive(Debug, Clone)]
pub struct Driver {
    dirty: bool,
    last_tick: Instant,
}

impl Driver {
    /// A driver whose first frame is due at once.
    pub fn new(now: Instant) -> Driver {
        Driver {
            dirty: true,
            last_tick: now,
        }
    }

    /// One input event: a key press goes through the key map and `update`; a resize or a
    /// regained focus asks for a redraw. Other events (mouse, paste) are ignored.
    pub fn event(&mut self, app: &mut App, event: &Event) {
        match event {
            Event::Key(key) => self.dirty |= handle_key(app, *key),
            Event::Resize(..) | Event::FocusGained => self.dirty = true,
            _ => {}
        }
    }

    /// What happens each time a loop comes round, events or not: finished background work is
    /// applied, and an animation tick is sent every [`TICK`] while the screen animates.
    pub fn tick(&mut self, app: &mut App, now: Instant) {
        if app.poll_background() {
            self.dirty = true;
        }
        if app.animating() && now.saturating_duration_since(self.last_tick) >= TICK {
            update(app, Message::Tick);
            self.last_tick = now;
            self.dirty = true;
        }
    }

    /// The latest time the loop should come round again (to tick, to poll background work,
    /// or to notice a termination signal).
    pub fn deadline(&self, app: &App, now: Instant) -> Instant {
        let mut at = now + IDLE;
        if app.animating() {
            at = at.min((self.last_tick + TICK).max(now));
        }
        if app.busy() {
            at = at.min(now + BUSY);
        }
        at
    }

    /// Whether the screen must be drawn now; clears the request.
    pub fn take_dirty(&mut self) -> bool {
        std::mem::take(&mut self.dirty)
    }

    /// Asks for a redraw (e.g. after the screen was cleared).
    pub fn redraw(&mut self) {
        self.dirty = true;
    }
}

/// Runs the app in the terminal until the user quits or a termination signal arrives.
pub fn run(mut app: App) -> io::Result<()> {
    let stop = Arc::new(AtomicBool::new(false));
    // in raw mode Ctrl-C and Ctrl-\ arrive as keys; these signals come from outside
    for sig in [
        signal_hook::consts::SIGTERM,
        signal_hook::consts::SIGHUP,
        signal_hook::consts::SIGINT,
        signal_hook::consts::SIGQUIT,
    ] {
        signal_hook::flag::register(sig, Arc::clone(&stop))?;
    }
    // an abort (SIGABRT, a crash) cannot run the normal restore: save the modes before raw mode
    restore::install();
    // try_init installs a panic hook that restores the terminal before the panic is reported
    let mut terminal = ratatui::try_init()?;
    // after ratatui's hook has restored, an abort that follows (panic = "abort") has nothing
    // left to restore
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        hook(info);
        restore::disarm();
    }));
    restore::arm();
    let beat = Arc::new(AtomicU64::new(now_ms()));
    let done = Arc::new(AtomicBool::new(false));
    watchdog(Arc::clone(&stop), Arc::clone(&beat), Arc::clone(&done));
    let result = event_loop(&mut terminal, &mut app, &stop, &beat);
    done.store(true, Ordering::SeqCst);
    restore::disarm();
    // restore errors are ignored: after SIGHUP there may be no terminal left to restore
    let _ = ratatui::try_restore();
    result
}

fn now_ms() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_millis() as u64)
}

/// A terminal that hangs up (a dropped SSH connection, a killed tmux) can leave the input
/// reader spinning inside crossterm, where the loop never sees the stop flag: a process
/// burning a core on a shared server. The watchdog ends the process when a termination signal
/// was not acted on within half a second, or when the loop has not come round for 10 s (it
/// wakes at least every 200 ms), restoring the terminal first where there still is one.
fn watchdog(stop: Arc<AtomicBool>, beat: Arc<AtomicU64>, done: Arc<AtomicBool>) {
    let spawned = std::thread::Builder::new()
        .name("watchdog".into())
        .spawn(move || {
            let mut stopping_since: Option<Instant> = None;
            loop {
                std::thread::sleep(Duration::from_millis(100));
                if done.load(Ordering::SeqCst) {
                    return;
                }
                if stop.load(Ordering::SeqCst) {
                    let since = *stopping_since.get_or_insert_with(Instant::now);
                    if since.elapsed() < Duration::from_millis(500) {
                        continue;
                    }
                } else if now_ms().saturating_sub(beat.load(Ordering::SeqCst)) < 10_000 {
                    continue;
                }
                if done.load(Ordering::SeqCst) {
                    return;
                }
                restore::disarm();
                let _ = ratatui::try_restore();
                std::process::exit(0);
            }
        });
    // without a watchdog the lab still works; only the hang-up guard is missing
    drop(spawned);
}

/// The local terminal's loop: crossterm reads the tty's events; [`Driver`] does the rest.
fn event_loop(
    terminal: &mut ratatui::DefaultTerminal,
    app: &mut App,
    stop: &AtomicBool,
    beat: &AtomicU64,
) -> io::Result<()> {
    let mut driver = Driver::new(Instant::now());
    while !app.quit && !stop.load(Ordering::Relaxed) {
        beat.store(now_ms(), Ordering::SeqCst);
        if driver.take_dirty() {
            terminal.draw(|f| view::view(app, f))?;
        }
        let now = Instant::now();
        let timeout = driver.deadline(app, now).saturating_duration_since(now);
        if event::poll(timeout)? {
            let ev = event::read()?;
            if let Event::Resize(..) = ev {
                terminal.autoresize()?;
            }
            driver.event(app, &ev);
        }
        driver.tick(app, Instant::now());
    }
    Ok(())
}

/// `suspension-lab lab MODEL`: the sandbox on one model.
pub fn run_lab(
    model: Arc<crate::model::Model>,
    overrides: &[(String, f64)],
) -> Result<(), error::LabError> {
    let app = App::lab(model, overrides, theme::Theme::from_env())?.in_background();
    run(app).map_err(error::LabError::Terminal)
}

/// `suspension-lab` (no subcommand): the pack home on a pack, with the student's progress
/// (the record of `student` in this pack and version).
pub fn run_home(
    pack: crate::lesson::Pack,
    store: Option<Arc<dyn crate::progress::ProgressStore>>,
    student: &str,
) -> Result<(), error::LabError> {
    let key = pack.progress_key(student);
    let broken = pack.manifest_error.as_ref().map(|e| {
        format!(
            "pack.toml is broken ({}): showing the lessons found in the directory; progress is recorded under its name",
            crate::report::sanitize(e)
        )
    });
    let (pack, variant) = pack.for_student(student);
    let (mut progress, warning) = match &store {
        Some(s) => match crate::progress::Progress::load(s.as_ref(), key.clone()) {
            Ok(p) => (p, None),
            Err(e) => (
                crate::progress::Progress::new(key),
                Some(format!(
                    "{e}; it is left as it is (it will be kept aside when progress is next saved)"
                )),
            ),
        },
        None => (
            crate::progress::Progress::new(key),
            Some("no place to save progress (no home directory); use --progress FILE".into()),
        ),
    };
    // the gradebook records each student's variant
    progress.record_variant(variant);
    let mut app =
        App::home(Arc::new(pack), progress, store, theme::Theme::from_env()).in_background();
    app.notice = match (broken, warning) {
        (Some(b), Some(w)) => Some(format!("{b}; {w}")),
        (b, w) => b.or(w),
    };
    if !app.progress.pending().is_empty() {
        app.save();
    }
    run(app).map_err(error::LabError::Terminal)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ratatui::crossterm::event::{KeyCode, KeyModifiers};

    fn lab() -> App {
        let model = crate::catalog::Catalog::builtin()
            .expect("built-in models load")
            .get("quarter-car")
            .expect("quarter-car exists");
        App::lab(model, &[], theme::Theme::default()).expect("lab opens")
    }

    fn ctrl_c() -> KeyEvent {
        KeyEvent::new(KeyCode::Char('c'), KeyModifiers::CONTROL)
    }

    /// docs/tui.md: Ctrl-C while typing a value cancels the typing; anywhere else it quits.
    #[test]
    fn ctrl_c_cancels_typing_then_quits() {
        let mut app = lab();
        handle_key(&mut app, KeyEvent::new(KeyCode::Enter, KeyModifiers::NONE));
        assert!(app.editing(), "Enter starts typing a value");
        handle_key(&mut app, ctrl_c());
        assert!(!app.editing(), "Ctrl-C cancels the typing");
        assert!(!app.quit, "and does not quit");
        handle_key(&mut app, ctrl_c());
        assert!(app.quit, "Ctrl-C quits when not typing");
    }

    #[test]
    fn ctrl_c_quits_from_the_help_overlay() {
        let mut app = lab();
        handle_key(
            &mut app,
            KeyEvent::new(KeyCode::Char('?'), KeyModifiers::NONE),
        );
        assert!(app.help);
        handle_key(&mut app, ctrl_c());
        assert!(app.quit);
    }

    #[test]
    fn driver_ticks_only_while_animating_and_on_time() {
        let t0 = Instant::now();
        let mut app = lab();
        let mut d = Driver::new(t0);
        assert!(d.take_dirty(), "the first frame is due at once");
        d.tick(&mut app, t0 + TICK);
        assert!(!d.take_dirty(), "a chart does not animate");
        assert_eq!(d.deadline(&app, t0), t0 + IDLE);
        d.event(
            &mut app,
            &Event::Key(KeyEvent::new(KeyCode::Char('6'), KeyModifiers::NONE)),
        );
        assert!(
            d.take_dirty(),
            "a key that changes the screen asks for a frame"
        );
        assert!(app.animating(), "the modes view animates");
        let frame = app.frame;
        d.tick(&mut app, t0 + TICK);
        assert_eq!(app.frame, frame + 1, "one tick after a period");
        assert!(d.take_dirty());
        assert_eq!(d.deadline(&app, t0 + TICK), t0 + TICK + TICK);
        d.tick(&mut app, t0 + TICK + TICK / 2);
        assert_eq!(app.frame, frame + 1, "no tick before the period is up");
        assert!(!d.take_dirty());
        d.event(&mut app, &Event::Resize(20, 5));
        assert!(d.take_dirty(), "a resize asks for a frame");
    }
}
