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
//! SIGTSTP (another process's `kill -TSTP`; in raw mode Ctrl-Z is a key, which does the same)
//! gives the terminal back before the lab stops, and SIGCONT (`fg`) takes it again: raw mode,
//! alternate screen, a full repaint.
//!
//! The lab runs over any byte stream: [`input`] decodes a terminal's bytes into keys, pastes
//! and reports of invalid bytes, and [`session::Session`] draws to any `Write` at a size the
//! caller gives (what the SSH classroom plugs into); the local terminal is one adapter, its
//! bytes read by [`tty`] into the same decoder. Both share [`Driver`], the logic of one loop
//! iteration.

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
pub mod text_layout;
pub mod theme;
pub mod tty;
pub mod update;
pub mod view;
pub mod widgets;

use std::io;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use ratatui::crossterm::event::{Event, KeyCode, KeyEvent, KeyModifiers};

use app::{update, App, Message};
use input::Input;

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
    /// The notice this driver put on the status line (cleared by the next key).
    notice: Option<String>,
}

/// The notice for `n` dropped bytes that are not UTF-8.
pub fn invalid_input_notice(n: usize) -> String {
    let (bytes, are) = if n == 1 {
        ("byte", "is")
    } else {
        ("bytes", "are")
    };
    format!("ignored {n} input {bytes} that {are} not UTF-8 text (is the terminal set to UTF-8?)")
}

/// The notice for a paste where nothing is being typed.
pub const PASTE_IGNORED: &str =
    "a paste is ignored here: paste while typing a value (Enter) or an answer (a)";

impl Driver {
    /// A driver whose first frame is due at once.
    pub fn new(now: Instant) -> Driver {
        Driver {
            dirty: true,
            last_tick: now,
            notice: None,
        }
    }

    /// One input event: a key press goes through the key map and `update` (and clears a
    /// notice about input this driver showed); a resize or a regained focus asks for a
    /// redraw. Other events (mouse) are ignored; pastes come decoded ([`Driver::input`]).
    pub fn event(&mut self, app: &mut App, event: &Event) {
        match event {
            Event::Key(key) => {
                self.clear_notice(app);
                self.dirty |= handle_key(app, *key);
            }
            Event::Resize(..) | Event::FocusGained => self.dirty = true,
            _ => {}
        }
    }

    /// What the decoder made of the bytes: a key (as [`Driver::event`]), a paste, or invalid
    /// bytes (ignored, with a notice on the status line until the next key).
    pub fn input(&mut self, app: &mut App, input: Input) {
        match input {
            Input::Key(key) => self.event(app, &Event::Key(key)),
            Input::Paste { text, cut } => self.paste(app, &text, cut),
            Input::Invalid(n) => self.tell(app, invalid_input_notice(n)),
        }
    }

    /// A paste: while a value or an answer is being typed its first line is typed into it
    /// (printable characters; the field keeps what it can hold, as when typed), and a notice
    /// says when more was cut off; elsewhere it is ignored with a notice (pasted text is never
    /// keys: a pasted `q` must not quit). Bounded work: at most [`input::PASTE_KEPT`]
    /// characters.
    fn paste(&mut self, app: &mut App, text: &str, cut: usize) {
        self.clear_notice(app);
        self.dirty = true;
        if !app.editing() {
            self.tell(app, PASTE_IGNORED.to_string());
            return;
        }
        let mut lines = text.split(['\r', '\n']).filter(|l| !l.is_empty());
        let first = lines.next().unwrap_or("");
        for c in first
            .chars()
            .filter(|c| !c.is_control())
            .take(input::PASTE_KEPT)
        {
            if !app.editing() {
                break;
            }
            update(app, Message::EditChar(c));
        }
        if cut > 0 {
            self.tell(
                app,
                format!("pasted text cut to its first {} bytes", input::PASTE_KEPT),
            );
        } else if lines.next().is_some() {
            self.tell(app, "pasted text cut to its first line".to_string());
        }
    }

    /// Shows a notice about input on the status line.
    fn tell(&mut self, app: &mut App, text: String) {
        app.notice = Some(text.clone());
        self.notice = Some(text);
        self.dirty = true;
    }

    /// Takes back the notice this driver showed, if it is still the one on screen.
    fn clear_notice(&mut self, app: &mut App) {
        if let Some(n) = self.notice.take() {
            if app.notice.as_ref() == Some(&n) {
                app.notice = None;
                self.dirty = true;
            }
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

/// Bytes read from the terminal a wait (one `read`): a loop turn handles at most this many
/// keys before it draws and looks at its signals again.
const READ_CHUNK: usize = 4096;

/// Bracketed paste on (xterm's mode 2004: pasted text comes marked, see [`input`]).
const PASTE_ON: &[u8] = b"\x1b[?2004h";
/// Bracketed paste off.
const PASTE_OFF: &[u8] = b"\x1b[?2004l";

/// The signals the local loop acts on (each a flag the handler sets).
struct Signals {
    /// SIGTERM, SIGHUP, SIGINT, SIGQUIT: quit cleanly.
    stop: Arc<AtomicBool>,
    /// SIGTSTP: give the terminal back, then stop.
    tstp: Arc<AtomicBool>,
    /// SIGCONT: take the terminal again (the shell may have put its modes back).
    cont: Arc<AtomicBool>,
    /// SIGWINCH: the window changed size.
    winch: Arc<AtomicBool>,
}

impl Signals {
    fn register() -> io::Result<Signals> {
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
        let flag = |sig| -> io::Result<Arc<AtomicBool>> {
            let f = Arc::new(AtomicBool::new(false));
            signal_hook::flag::register(sig, Arc::clone(&f))?;
            Ok(f)
        };
        Ok(Signals {
            stop,
            tstp: flag(signal_hook::consts::SIGTSTP)?,
            cont: flag(signal_hook::consts::SIGCONT)?,
            winch: flag(signal_hook::consts::SIGWINCH)?,
        })
    }
}

/// Runs the app in the terminal until the user quits or a termination signal arrives.
pub fn run(mut app: App) -> io::Result<()> {
    let signals = Signals::register()?;
    let tty = tty::Tty::open()?;
    // an abort (SIGABRT, a crash) cannot run the normal restore: save the modes before raw mode
    restore::install();
    // try_init installs a panic hook that restores the terminal before the panic is reported
    let mut terminal = ratatui::try_init()?;
    // after ratatui's hook has restored, an abort that follows (panic = "abort") has nothing
    // left to restore
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        // ratatui's hook leaves raw mode and the alternate screen; bracketed paste too
        let _ = write_stdout(PASTE_OFF);
        hook(info);
        restore::disarm();
    }));
    write_stdout(PASTE_ON)?;
    restore::arm();
    let beat = Arc::new(AtomicU64::new(0));
    let done = Arc::new(AtomicBool::new(false));
    watchdog(
        Arc::clone(&signals.stop),
        Arc::clone(&beat),
        Arc::clone(&done),
    );
    let result = event_loop(&mut terminal, &tty, &mut app, &signals, &beat);
    done.store(true, Ordering::SeqCst);
    restore::disarm();
    // restore errors are ignored: after SIGHUP there may be no terminal left to restore
    leave_screen();
    result
}

fn write_stdout(bytes: &[u8]) -> io::Result<()> {
    use std::io::Write;
    let mut out = io::stdout();
    out.write_all(bytes)?;
    out.flush()
}

/// Gives the terminal back: bracketed paste off, attributes reset, cursor shown, main screen
/// ([`session::LEAVE`]), the modes from before raw mode. Errors are ignored: there may be no
/// terminal left.
fn leave_screen() {
    let _ = write_stdout(session::LEAVE);
    let _ = ratatui::try_restore();
}

/// Takes the terminal (again): raw mode from whatever modes it has now (after a stop the
/// shell may have put its own back), alternate screen, bracketed paste, and a full repaint at
/// the next draw.
fn enter_screen(terminal: &mut ratatui::DefaultTerminal) -> io::Result<()> {
    use ratatui::crossterm::terminal;
    // crossterm keeps raw mode's "before" modes once: give them back first, so that raw
    // mode is entered again from the terminal's modes as they are now
    terminal::disable_raw_mode()?;
    terminal::enable_raw_mode()?;
    write_stdout(b"\x1b[?1049h")?;
    write_stdout(PASTE_ON)?;
    terminal.clear()?;
    restore::arm();
    Ok(())
}

/// SIGTSTP (or Ctrl-Z): gives the terminal back, stops (as SIGTSTP's default action would),
/// and after SIGCONT takes it again.
fn suspend(terminal: &mut ratatui::DefaultTerminal) -> io::Result<()> {
    restore::disarm();
    leave_screen();
    // stops every thread here; returns after SIGCONT
    signal_hook::low_level::raise(signal_hook::consts::SIGSTOP)?;
    enter_screen(terminal)
}

/// Ctrl-Z: in raw mode the terminal sends it as a byte, not as SIGTSTP.
fn is_suspend_key(input: &Input) -> bool {
    matches!(input, Input::Key(k) if k.code == KeyCode::Char('z') && k.modifiers == KeyModifiers::CONTROL)
}

/// How often the watchdog wakes.
const WATCH_PERIOD: Duration = Duration::from_millis(100);
/// A termination signal must be acted on within this much of the watchdog's time.
const STOP_GRACE: Duration = Duration::from_millis(500);
/// The loop must come round within this much of the watchdog's time (it wakes at least
/// every [`IDLE`]).
const HANG: Duration = Duration::from_secs(10);

/// What the watchdog has seen of the loop. Time counts only while the watchdog itself runs:
/// each wake adds the monotonic time since the last one ([`Instant`], so a wall-clock step
/// means nothing), but never more than two periods, so a process that was stopped (SIGSTOP,
/// SIGTSTP, a suspended laptop) and continues has lost no time waiting for its loop, which
/// was stopped with it.
#[derive(Debug, Clone)]
struct Watch {
    beat: u64,
    last_wake: Instant,
    /// The watchdog's time since the heartbeat last changed.
    still: Duration,
    /// The watchdog's time since the stop flag was seen.
    stopping: Duration,
}

impl Watch {
    fn new(beat: u64, now: Instant) -> Watch {
        Watch {
            beat,
            last_wake: now,
            still: Duration::ZERO,
            stopping: Duration::ZERO,
        }
    }

    /// One wake of the watchdog at `now`: the loop's heartbeat and whether a termination
    /// signal has come. True: the loop is stuck, end the process.
    fn wake(&mut self, beat: u64, stop: bool, now: Instant) -> bool {
        let step = now
            .saturating_duration_since(self.last_wake)
            .min(2 * WATCH_PERIOD);
        self.last_wake = now;
        if beat == self.beat {
            self.still += step;
        } else {
            self.beat = beat;
            self.still = Duration::ZERO;
        }
        if stop {
            self.stopping += step;
        }
        (stop && self.stopping >= STOP_GRACE) || self.still >= HANG
    }
}

/// A terminal that hangs up (a dropped SSH connection, a killed tmux) must not leave a
/// process burning a core on a shared server: the loop ends when the tty reports the hang-up,
/// and the watchdog is the net under it. It ends the process when a termination signal was
/// not acted on within half a second, or when the loop has not come round for 10 s (it
/// wakes at least every 200 ms), restoring the terminal first where there still is one.
/// Both times are the watchdog's own ([`Watch`]): a lab stopped for any time and continued
/// is not stuck.
fn watchdog(stop: Arc<AtomicBool>, beat: Arc<AtomicU64>, done: Arc<AtomicBool>) {
    let spawned = std::thread::Builder::new()
        .name("watchdog".into())
        .spawn(move || {
            let mut watch = Watch::new(beat.load(Ordering::SeqCst), Instant::now());
            loop {
                std::thread::sleep(WATCH_PERIOD);
                if done.load(Ordering::SeqCst) {
                    return;
                }
                let stuck = watch.wake(
                    beat.load(Ordering::SeqCst),
                    stop.load(Ordering::SeqCst),
                    Instant::now(),
                );
                if !stuck || done.load(Ordering::SeqCst) {
                    continue;
                }
                restore::disarm();
                leave_screen();
                std::process::exit(0);
            }
        });
    // without a watchdog the lab still works; only the hang-up guard is missing
    drop(spawned);
}

/// The local terminal's loop: [`tty`] reads the terminal's bytes, [`input::Decoder`] decodes
/// them, [`Driver`] does the rest; the signals' flags are looked at every turn (a signal
/// interrupts the wait).
fn event_loop(
    terminal: &mut ratatui::DefaultTerminal,
    tty: &tty::Tty,
    app: &mut App,
    signals: &Signals,
    beat: &AtomicU64,
) -> io::Result<()> {
    let mut driver = Driver::new(Instant::now());
    let mut decoder = input::Decoder::new();
    let mut buf = vec![0u8; READ_CHUNK];
    while !app.quit && !signals.stop.load(Ordering::Relaxed) {
        beat.fetch_add(1, Ordering::SeqCst);
        if signals.tstp.swap(false, Ordering::SeqCst) {
            suspend(terminal)?;
            signals.cont.store(false, Ordering::SeqCst);
            driver.redraw();
        }
        if signals.cont.swap(false, Ordering::SeqCst) {
            // continued after a stop the lab did not see coming (SIGSTOP)
            enter_screen(terminal)?;
            driver.redraw();
        }
        if signals.winch.swap(false, Ordering::SeqCst) {
            terminal.autoresize()?;
            driver.event(app, &Event::Resize(0, 0));
        }
        if driver.take_dirty() {
            terminal.draw(|f| view::view(app, f))?;
        }
        let now = Instant::now();
        let mut at = driver.deadline(app, now);
        if let Some(d) = decoder.pending_deadline() {
            at = at.min(d);
        }
        let inputs = match tty.read(&mut buf, at.saturating_duration_since(now))? {
            tty::Read::Bytes(n) => decoder.feed_input(&buf[..n], Instant::now()),
            tty::Read::Nothing => decoder.flush_input(Instant::now()),
            // the terminal is gone: nothing to draw on, nobody to read from
            tty::Read::HungUp => break,
        };
        for input in inputs {
            if app.quit {
                break;
            }
            if is_suspend_key(&input) {
                suspend(terminal)?;
                signals.cont.store(false, Ordering::SeqCst);
                driver.redraw();
                continue;
            }
            driver.input(app, input);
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

    /// Issue 20 item 8: the watchdog read the wall clock, so a lab stopped for 15 s (SIGSTOP,
    /// a closed laptop lid) and continued was ended at its next wake, and a clock step could
    /// end it too. It counts its own time now, at most two periods a wake.
    #[test]
    fn a_stopped_lab_is_not_stuck_but_a_hung_loop_is() {
        let t0 = Instant::now();
        let mut w = Watch::new(7, t0);
        // a wake 15 s later (the process was stopped, loop and watchdog with it)
        let mut t = t0 + Duration::from_secs(15);
        assert!(!w.wake(7, false, t), "15 s stopped is not a hang");
        assert_eq!(w.still, 2 * WATCH_PERIOD);
        // the loop comes round after the continue: all forgotten
        t += WATCH_PERIOD;
        assert!(!w.wake(8, false, t));
        assert_eq!(w.still, Duration::ZERO);
        // a loop that really does not come round: 10 s of the watchdog's wakes
        let mut tripped = None;
        for i in 1..=101 {
            t += WATCH_PERIOD;
            if w.wake(8, false, t) {
                tripped = Some(i);
                break;
            }
        }
        assert_eq!(tripped, Some(100), "10 s of 100 ms wakes");
    }

    /// A termination signal not acted on ends the process after half a second of the
    /// watchdog's time, and a stop in between does not shorten it.
    #[test]
    fn an_unheeded_stop_signal_ends_the_process_after_half_a_second() {
        let t0 = Instant::now();
        let mut w = Watch::new(0, t0);
        let mut t = t0;
        let mut beat = 0;
        let mut wakes = 0;
        loop {
            // the loop comes round, but never acts on the flag
            beat += 1;
            t += if wakes == 2 {
                Duration::from_secs(60)
            } else {
                WATCH_PERIOD
            };
            wakes += 1;
            if w.wake(beat, true, t) {
                break;
            }
            assert!(wakes < 10);
        }
        // 100 + 100 + 200 (the stopped minute counts two periods) + 100
        assert_eq!(wakes, 4);
    }

    fn key(c: char) -> KeyEvent {
        KeyEvent::new(KeyCode::Char(c), KeyModifiers::NONE)
    }

    /// Invalid bytes: a notice, the lab goes on, the next key takes the notice away.
    #[test]
    fn invalid_input_is_a_notice_until_the_next_key() {
        let t0 = Instant::now();
        let mut app = lab();
        let mut d = Driver::new(t0);
        d.take_dirty();
        d.input(&mut app, Input::Invalid(1));
        assert!(d.take_dirty());
        assert_eq!(
            app.notice.as_deref(),
            Some(invalid_input_notice(1).as_str())
        );
        assert!(invalid_input_notice(3).contains("3 input bytes that are not UTF-8"));
        d.input(&mut app, Input::Key(key('?')));
        assert!(app.help, "the next key works");
        assert_eq!(app.notice, None, "and clears the notice");
        // a notice the app set itself (e.g. progress not saved) is not the driver's to clear
        app.notice = Some("progress not saved".into());
        d.input(&mut app, Input::Key(key('?')));
        assert_eq!(app.notice.as_deref(), Some("progress not saved"));
    }

    /// A paste is no keys: outside typing it is ignored with a notice (a pasted `q` does not
    /// quit); while typing a value its first line goes into the value.
    #[test]
    fn a_paste_types_into_the_field_or_is_ignored() {
        let t0 = Instant::now();
        let mut app = lab();
        let mut d = Driver::new(t0);
        d.input(
            &mut app,
            Input::Paste {
                text: "q?q".into(),
                cut: 0,
            },
        );
        assert!(!app.quit && !app.help, "pasted keys are not keys");
        assert_eq!(app.notice.as_deref(), Some(PASTE_IGNORED));
        handle_key(&mut app, KeyEvent::new(KeyCode::Enter, KeyModifiers::NONE));
        assert!(app.editing());
        d.input(
            &mut app,
            Input::Paste {
                text: "12\u{7}50\nq".into(),
                cut: 0,
            },
        );
        let typed = app.live().and_then(|l| l.edit.clone());
        assert_eq!(
            typed.as_deref(),
            Some("1250"),
            "the first line, no controls"
        );
        assert_eq!(
            app.notice.as_deref(),
            Some("pasted text cut to its first line")
        );
        assert!(!app.quit);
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
