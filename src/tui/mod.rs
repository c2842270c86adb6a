//! The terminal lab (ratatui, Elm architecture): [`app`] holds the state, the messages and
//! `update`; [`keys`] is the one key map (it also writes the help overlay and the status bar);
//! [`view`] draws the state and changes nothing; [`theme`] decides colours.
//!
//! The run loop draws only when something changed (a key, a resize, an animation tick while
//! the modes view is open), so a slow SSH link does not flicker. The terminal is restored on
//! every exit: a normal quit, an error, a panic (ratatui's hook restores first), and SIGTERM /
//! SIGHUP (a dropped SSH session), which are turned into a clean quit.

pub mod app;
pub mod background;
pub mod keys;
pub mod live;
pub mod markdown;
pub mod message;
pub mod screens;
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
/// How often the loop wakes without events, to notice a termination signal.
const IDLE: Duration = Duration::from_millis(200);
/// How often the loop wakes while a solve is in flight, to draw its result.
const BUSY: Duration = Duration::from_millis(10);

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
    let beat = Arc::new(AtomicU64::new(now_ms()));
    let done = Arc::new(AtomicBool::new(false));
    watchdog(Arc::clone(&stop), Arc::clone(&beat), Arc::clone(&done));
    let result = event_loop(&mut terminal, &mut app, &stop, &beat);
    done.store(true, Ordering::SeqCst);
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
                let _ = ratatui::try_restore();
                std::process::exit(0);
            }
        });
    // without a watchdog the lab still works; only the hang-up guard is missing
    drop(spawned);
}

fn event_loop(
    terminal: &mut ratatui::DefaultTerminal,
    app: &mut App,
    stop: &AtomicBool,
    beat: &AtomicU64,
) -> io::Result<()> {
    let mut dirty = true;
    let mut last_tick = Instant::now();
    while !app.quit && !stop.load(Ordering::Relaxed) {
        beat.store(now_ms(), Ordering::SeqCst);
        if dirty {
            terminal.draw(|f| view::view(app, f))?;
            dirty = false;
        }
        let timeout = if app.busy() {
            BUSY
        } else if app.animating() {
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
        dirty |= app.poll_background();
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
    let app = App::lab(model, overrides, theme::Theme::from_env())?.in_background();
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
    let mut app =
        App::home(Arc::new(pack), progress, store, theme::Theme::from_env()).in_background();
    app.notice = warning;
    run(app).map_err(|e| format!("terminal error: {e}"))
}
