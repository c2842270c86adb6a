//! One student's lab: a thread per SSH session running a [`crate::tui::session::Session`].
//! Bytes and resizes come in on a bounded queue from the SSH task; frames go out through an
//! [`Outbox`], a bounded queue the SSH task drains at the client's pace. The thread never
//! waits on the network, and the SSH tasks never wait on a solve or the database.
//!
//! The loop: wait for input or the session's next deadline; feed everything that arrived;
//! tick; draw. The app saves each change through the class's store inside `update` (the
//! store returns once the database has committed), so a frame that shows an answer marked, a
//! hint or a new page is drawn after that change is saved.

use std::collections::VecDeque;
use std::io::{self, Write};
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use super::error::SessionError;
use crate::lesson::Pack;
use crate::progress::{Progress, ProgressStore};
use crate::tui::app::{App, Screen};
use crate::tui::session::Session;
use crate::tui::theme::Theme;

use super::store::Presence;
use super::Class;

/// What the SSH side tells a session.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Input {
    /// Bytes the client typed.
    Data(Vec<u8>),
    /// A window-change request (columns, rows).
    Resize(u16, u16),
    /// The client went away (EOF, channel closed, connection dropped).
    Hangup,
    /// The server is stopping.
    Shutdown,
}

/// How many frames may wait for a slow client, and how many bytes, before the waiting ones
/// are dropped for one full redraw.
pub const MAX_FRAMES: usize = 8;
pub const MAX_BYTES: usize = 512 * 1024;

#[derive(Debug, Default)]
struct OutState {
    frames: VecDeque<Vec<u8>>,
    bytes: usize,
    /// Frames were dropped: the session must repaint the whole screen.
    dropped: bool,
    /// Frames dropped so far (for the log and tests).
    dropped_total: u64,
    /// The session ended: send what is queued, then this exit status, then close.
    finished: Option<u32>,
}

/// The frames of one session on their way to the client.
#[derive(Debug, Default)]
pub struct Outbox {
    state: Mutex<OutState>,
    /// Wakes the SSH task that sends the frames.
    pub wake: tokio::sync::Notify,
}

impl Outbox {
    fn lock(&self) -> std::sync::MutexGuard<'_, OutState> {
        self.state.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Queues a frame. When the queue is full (the client reads slower than the lab draws),
    /// every waiting frame is stale: they are dropped with this one, and the session is told
    /// to repaint ([`Outbox::take_dropped`]), so the client never sees half of a diff.
    pub fn push(&self, frame: Vec<u8>) {
        if frame.is_empty() {
            return;
        }
        {
            let mut s = self.lock();
            if s.dropped {
                // until the repaint, a diff against a screen the client never saw is useless
                return;
            }
            if s.frames.len() >= MAX_FRAMES || s.bytes + frame.len() > MAX_BYTES {
                s.dropped_total += s.frames.len() as u64 + 1;
                s.frames.clear();
                s.bytes = 0;
                s.dropped = true;
                return;
            }
            s.bytes += frame.len();
            s.frames.push_back(frame);
        }
        self.wake.notify_one();
    }

    /// Queues the start of a full redraw, after a drop.
    fn push_repaint(&self, frame: Vec<u8>) {
        {
            let mut s = self.lock();
            s.dropped = false;
            s.frames.clear();
            s.bytes = frame.len();
            s.frames.push_back(frame);
        }
        self.wake.notify_one();
    }

    /// Queues the last words of a session (after its screen was given back), whatever the
    /// queue holds.
    fn push_last(&self, bytes: Vec<u8>) {
        {
            let mut s = self.lock();
            s.bytes += bytes.len();
            s.frames.push_back(bytes);
        }
        self.wake.notify_one();
    }

    /// Whether frames were dropped since the last call.
    pub fn take_dropped(&self) -> bool {
        self.lock().dropped
    }

    pub fn dropped_total(&self) -> u64 {
        self.lock().dropped_total
    }

    /// Takes what is queued (joined), and the exit status once everything is sent.
    pub fn pop(&self) -> (Vec<u8>, Option<u32>) {
        let mut s = self.lock();
        let mut out = Vec::new();
        while let Some(f) = s.frames.pop_front() {
            out.extend_from_slice(&f);
        }
        s.bytes = 0;
        (out, s.finished)
    }

    /// The session ended with this exit status.
    pub fn finish(&self, status: u32) {
        self.lock().finished = Some(status);
        self.wake.notify_one();
    }
}

/// The `Write` a session draws into: a flush is one frame.
#[derive(Debug)]
pub struct FrameSink {
    out: Arc<Outbox>,
    buf: Vec<u8>,
    /// The next flush starts a full redraw.
    repaint: bool,
}

impl Write for FrameSink {
    fn write(&mut self, b: &[u8]) -> io::Result<usize> {
        self.buf.extend_from_slice(b);
        Ok(b.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        let frame = std::mem::take(&mut self.buf);
        if std::mem::take(&mut self.repaint) {
            self.out.push_repaint(frame);
        } else {
            self.out.push(frame);
        }
        Ok(())
    }
}

/// Who and what a session is.
#[derive(Debug, Clone)]
pub struct Spec {
    pub id: u64,
    pub student: String,
    pub name: String,
    pub addr: String,
    pub cols: u16,
    pub rows: u16,
    pub term: Option<String>,
    pub no_color: Option<String>,
    pub colorterm: Option<String>,
}

/// How a session ended (for the log).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum End {
    Quit,
    Hangup,
    Idle,
    Shutdown,
    Failed(String),
}

impl std::fmt::Display for End {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            End::Quit => f.write_str("quit"),
            End::Hangup => f.write_str("hangup"),
            End::Idle => f.write_str("idle timeout"),
            End::Shutdown => f.write_str("server shutdown"),
            End::Failed(e) => write!(f, "error: {e}"),
        }
    }
}

/// Runs one student's lab until they quit, hang up, idle out or the server stops; a panic
/// inside is caught and ends this session only. The progress committed so far stays.
pub fn run(class: &Arc<Class>, spec: &Spec, input: &Receiver<Input>, out: &Arc<Outbox>) -> End {
    let run = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        lab(class, spec, input, out)
    }));
    class.pool.forget(spec.id);
    let _ = class.store.absent(&class.server_id, spec.id);
    let end = match run {
        Ok(Ok(end)) => end,
        Ok(Err(e)) => End::Failed(e.to_string()),
        Err(_) => {
            out.push_repaint(crash_message());
            End::Failed("internal error (a panic, caught)".into())
        }
    };
    out.finish(match end {
        End::Quit | End::Shutdown | End::Idle => 0,
        _ => 1,
    });
    end
}

/// Questions answered correctly, and how many there are, in a pack.
pub fn credit(pack: &Pack, p: &Progress) -> (usize, usize) {
    let mut correct = 0;
    let mut total = 0;
    for l in &pack.lessons {
        for q in l.questions() {
            total += 1;
            if p.lessons
                .get(&l.id)
                .and_then(|lp| lp.questions.get(&q.id))
                .is_some_and(|x| x.correct)
            {
                correct += 1;
            }
        }
    }
    (correct, total)
}

/// Where the student is: (lesson id, page of pages).
fn place(app: &App, pack: &Pack) -> (Option<String>, Option<(usize, usize)>) {
    match app.screen() {
        Some(Screen::Lesson(v)) => match pack.lessons.get(v.lesson) {
            Some(l) => (Some(l.id.clone()), Some((v.step + 1, l.steps.len()))),
            None => (None, None),
        },
        _ => (None, None),
    }
}

fn lab(
    class: &Arc<Class>,
    spec: &Spec,
    input: &Receiver<Input>,
    out: &Arc<Outbox>,
) -> Result<End, SessionError> {
    let pack = Arc::clone(&class.pack);
    let store: Arc<dyn ProgressStore> = class.store.clone();
    let progress =
        Progress::load(store.as_ref(), pack.progress_key(&spec.student)).map_err(|source| {
            SessionError::Progress {
                student: spec.student.clone(),
                source,
            }
        })?;
    let theme = Theme::detect(
        spec.no_color.as_deref(),
        spec.colorterm.as_deref(),
        spec.term.as_deref(),
    );
    let app = App::home(Arc::clone(&pack), progress, Some(store), theme)
        .with_solver(class.pool.solver(spec.id));
    let sink = FrameSink {
        out: Arc::clone(out),
        buf: Vec::new(),
        repaint: false,
    };
    let now = Instant::now();
    let (cols, rows) = (spec.cols.max(1), spec.rows.max(1));
    let mut session = Session::new(app, sink, cols, rows, now)?;
    session.enter()?;
    let connected_at = crate::progress::now_rfc3339();
    let mut presence = Presence {
        server: class.server_id.clone(),
        session: spec.id,
        student: spec.student.clone(),
        name: spec.name.clone(),
        addr: spec.addr.clone(),
        lesson: None,
        page: None,
        correct: 0,
        questions: 0,
        connected_at: connected_at.clone(),
        seen_at: connected_at,
    };
    (presence.correct, presence.questions) = credit(&pack, &session.app().progress);
    let _ = class.store.present(&presence);
    let idle = class.limits.idle_timeout;
    let mut last_key = Instant::now();
    let end = loop {
        let now = Instant::now();
        let idle_at = last_key + idle;
        let wait = session
            .deadline(now)
            .min(idle_at)
            .saturating_duration_since(now);
        let mut events = Vec::new();
        match input.recv_timeout(wait) {
            Ok(i) => events.push(i),
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => events.push(Input::Hangup),
        }
        // everything that arrived meanwhile, in order (a held key: many keys, one frame)
        while let Ok(i) = input.try_recv() {
            events.push(i);
        }
        let mut stop = None;
        for ev in events {
            match ev {
                Input::Data(bytes) => {
                    class.test_hook(&bytes);
                    last_key = Instant::now();
                    session.feed(&bytes, last_key);
                }
                Input::Resize(c, r) => session.resize(c.max(1), r.max(1))?,
                Input::Hangup => stop = Some(End::Hangup),
                Input::Shutdown => stop = Some(End::Shutdown),
            }
            if stop.is_some() {
                break;
            }
        }
        session.tick(Instant::now());
        let (lesson, page) = place(session.app(), &pack);
        let (correct, questions) = credit(&pack, &session.app().progress);
        if lesson != presence.lesson || page != presence.page || correct != presence.correct {
            presence.lesson = lesson;
            presence.page = page;
            presence.correct = correct;
            presence.questions = questions;
            presence.seen_at = crate::progress::now_rfc3339();
            let _ = class.store.present(&presence);
        }
        if let Some(end) = stop {
            break end;
        }
        if class.stopping.load(std::sync::atomic::Ordering::SeqCst) {
            break End::Shutdown;
        }
        if session.wants_quit() {
            break End::Quit;
        }
        if Instant::now() >= idle_at {
            break End::Idle;
        }
        if out.take_dropped() {
            session.writer_mut().repaint = true;
            session.repaint()?;
        }
        session.draw()?;
    };
    let _ = session.leave();
    if out.take_dropped() {
        // the frame that gave the screen back was dropped with the stale ones
        out.push_last(crate::tui::session::LEAVE.to_vec());
    }
    let note = match end {
        End::Idle => Some(format!(
            "Closed after {} without a key; your progress is saved.",
            human(idle)
        )),
        End::Shutdown => Some("The server is shutting down; your progress is saved.".to_string()),
        _ => None,
    };
    if let Some(n) = note {
        out.push_last(format!("{n}\r\n").into_bytes());
    }
    Ok(end)
}

fn human(d: Duration) -> String {
    let s = d.as_secs();
    if s >= 120 && s.is_multiple_of(60) {
        format!("{} minutes", s / 60)
    } else {
        format!("{s} s")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A slow client: once the queue is full every waiting frame is stale and dropped, later
    /// diffs are dropped too, and the repaint that follows starts a clean queue.
    #[test]
    fn a_full_outbox_drops_stale_frames_until_a_repaint() {
        let out = Outbox::default();
        for i in 0..MAX_FRAMES {
            out.push(vec![b'a' + i as u8]);
        }
        assert!(!out.take_dropped());
        out.push(b"one too many".to_vec());
        assert!(out.take_dropped(), "a full queue asks for a repaint");
        out.push(b"a diff against a screen the client never saw".to_vec());
        assert_eq!(out.pop().0, b"", "the stale frames are gone");
        out.push_repaint(b"CLEAR".to_vec());
        out.push(b"FULL FRAME".to_vec());
        assert!(!out.take_dropped());
        assert_eq!(out.pop().0, b"CLEARFULL FRAME");
        assert_eq!(out.dropped_total(), MAX_FRAMES as u64 + 1);
    }
}

/// What a session that panicked writes last: the terminal given back as the lab's own leave
/// sequence does (bracketed paste off, attributes reset, cursor shown, main screen), then the
/// message.
fn crash_message() -> Vec<u8> {
    let mut msg = crate::tui::session::LEAVE.to_vec();
    msg.extend_from_slice(
        "\r\nThe lab hit an internal error and this session ended; your progress up to your \
         last change is saved. Please tell your instructor.\r\n"
            .as_bytes(),
    );
    msg
}

#[cfg(test)]
mod crash_tests {
    /// The crash message leaves the terminal as a clean quit does: before, it did not turn
    /// bracketed paste off (the lab's ENTER turns it on), so the student's shell got pastes
    /// wrapped in `ESC[200~ … ESC[201~`.
    #[test]
    fn a_crash_gives_the_terminal_back_like_a_quit() {
        let msg = super::crash_message();
        let leave = crate::tui::session::LEAVE;
        assert!(msg.starts_with(leave));
        assert!(leave.windows(8).any(|w| w == b"\x1b[?2004l"));
        assert!(String::from_utf8_lossy(&msg).contains("internal error"));
    }
}
