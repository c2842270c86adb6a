//! A student's progress: an append-only log of events per (student id, pack id, pack version),
//! from which credit is computed. Nothing here knows about terminals, files or databases: the
//! log goes through one store interface ([`ProgressStore`]), implemented by the local file
//! ([`FileStore`], self-paced work) and by the classroom server's databases.
//!
//! Events are stored by lesson id and question id (never by index, so reordering or
//! extending a pack is safe). Every event carries its time (UTC, RFC 3339 with milliseconds)
//! and the session that wrote it with a sequence number, so two sessions writing one record
//! merge event by event ([`merge`]): the union by `(session, seq)`, ordered by time.
//!
//! Credit ([`derive`]): a question is `correct` when an answer graded right (or a design that
//! passed) comes before any reveal of its answer; a right answer after a reveal earns nothing
//! and is marked `correct_after_reveal`. Hints count by the highest hint index shown, so two
//! sessions that both open hint 1 used one hint.

pub mod checkpoint;
mod credit;
mod file;
pub mod grades;
mod store;
mod time;
mod v1;

pub use credit::{derive, merge, LessonProgress, QuestionProgress, Summary};
pub use file::{default_path, FileStore, BACKUPS, COMPACT_ABOVE, HOURLY_BACKUP_HOURS};
pub use store::{MemoryStore, ProgressStore, StoreError};
pub use time::{now_rfc3339, now_rfc3339_ms, rfc3339, rfc3339_ms};
pub use v1::V1_PACK;

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The `format_version` of progress files written by this build (1: the lesson table of
/// earlier builds, read and migrated).
pub const PROGRESS_FORMAT_VERSION: u32 = 2;

/// The `format_version` of a progress file that holds a checkpoint (an event builds reading
/// version 2 do not know): they refuse it ("update suspension-lab") instead of moving it aside.
pub const CHECKPOINT_FORMAT_VERSION: u32 = 3;

/// The version recorded for a pack whose `pack.toml` does not load (its id is then the
/// pack's directory name): marks the record as not tied to a known pack.
pub const BROKEN_PACK_VERSION: &str = "(pack.toml broken)";

/// Whose and which: the key of one progress record.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
pub struct Key {
    /// The student's id (locally `--student ID`, else the login name; on the classroom
    /// server the roster's id).
    pub student: String,
    /// The pack's id (`pack.toml` `id`; its directory name when `pack.toml` is broken).
    pub pack: String,
    /// The pack's version (`pack.toml` `version`), or [`BROKEN_PACK_VERSION`].
    pub version: String,
}

impl Key {
    pub fn new(student: &str, pack: &str, version: &str) -> Key {
        Key {
            student: student.to_string(),
            pack: pack.to_string(),
            version: version.to_string(),
        }
    }
}

impl std::fmt::Display for Key {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "student '{}', pack '{}' version '{}'",
            self.student, self.pack, self.version
        )
    }
}

/// One thing a student did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// When, UTC, `YYYY-MM-DDTHH:MM:SS.mmmZ` (sorts as text).
    pub at: String,
    /// The session that wrote it (one lab run, one SSH session).
    pub session: String,
    /// Its number within the session, from 0; `(session, seq)` identifies the event.
    pub seq: u64,
    #[serde(flatten)]
    pub kind: EventKind,
}

/// What happened.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "event", rename_all = "snake_case")]
#[non_exhaustive]
pub enum EventKind {
    /// A page of a lesson was opened (0-based page).
    Opened { lesson: String, page: usize },
    /// An answer: the text typed, whether it was graded right, and the grade
    /// (`correct`, `too_high`, `too_low`).
    Answered {
        lesson: String,
        question: String,
        value: String,
        correct: bool,
        grade: String,
    },
    /// Hint number `index` (1-based) was shown.
    Hint {
        lesson: String,
        question: String,
        index: u32,
    },
    /// The answer was shown.
    Revealed { lesson: String, question: String },
    /// A design challenge passed at these parameter / gain values.
    DesignPassed {
        lesson: String,
        question: String,
        values: BTreeMap<String, f64>,
    },
    /// The last page of a lesson was passed.
    Completed { lesson: String },
    /// The student's variant of the pack (parameter values), recorded when a session starts.
    Variant { values: BTreeMap<String, f64> },
    /// The student reset one lesson (or everything): credit starts again after it.
    Reset { lesson: Option<String> },
    /// What the events it covers added up to (for each session, every `seq` up to the one
    /// given), per lesson and question: written instead of them when a local file nears its
    /// size limit ([`checkpoint`]).
    Checkpoint {
        covers: BTreeMap<String, u64>,
        #[serde(default)]
        lessons: BTreeMap<String, checkpoint::LessonCheckpoint>,
        #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
        variant: BTreeMap<String, f64>,
    },
}

impl EventKind {
    /// The lesson the event belongs to (`None`: the whole record).
    pub fn lesson(&self) -> Option<&str> {
        match self {
            EventKind::Opened { lesson, .. }
            | EventKind::Answered { lesson, .. }
            | EventKind::Hint { lesson, .. }
            | EventKind::Revealed { lesson, .. }
            | EventKind::DesignPassed { lesson, .. }
            | EventKind::Completed { lesson } => Some(lesson),
            EventKind::Reset { lesson } => lesson.as_deref(),
            EventKind::Variant { .. } | EventKind::Checkpoint { .. } => None,
        }
    }
}

/// One student's progress in one pack during one session: the log so far, the events not yet
/// stored, and what they add up to (`lessons`, recomputed after every event).
#[derive(Debug, Clone)]
pub struct Progress {
    pub key: Key,
    /// This session's id.
    pub session: String,
    next_seq: u64,
    events: Vec<Event>,
    pending: Vec<Event>,
    /// By lesson id, computed from the log ([`derive`]).
    pub lessons: BTreeMap<String, LessonProgress>,
    /// The student's variant as last recorded.
    pub variant: BTreeMap<String, f64>,
}

impl Default for Progress {
    fn default() -> Self {
        Progress::new(Key::new("", "", ""))
    }
}

impl Progress {
    /// Empty progress for `key`, in a new session.
    pub fn new(key: Key) -> Progress {
        Progress::with_events(key, Vec::new())
    }

    /// Progress from a stored log, in a new session.
    pub fn with_events(key: Key, events: Vec<Event>) -> Progress {
        let mut p = Progress {
            key,
            session: new_session_id(),
            next_seq: 0,
            events: merge(&events, &[]),
            pending: Vec::new(),
            lessons: BTreeMap::new(),
            variant: BTreeMap::new(),
        };
        p.recompute();
        p
    }

    /// Loads `key`'s log from a store.
    pub fn load(store: &dyn ProgressStore, key: Key) -> Result<Progress, StoreError> {
        let events = store.load(&key)?;
        Ok(Progress::with_events(key, events))
    }

    /// Every event known (stored and pending), in order.
    pub fn events(&self) -> &[Event] {
        &self.events
    }

    /// The events not yet stored.
    pub fn pending(&self) -> &[Event] {
        &self.pending
    }

    /// Appends the pending events to the store, then reloads the record (so events other
    /// sessions stored meanwhile count too). On error the events stay pending.
    pub fn flush(&mut self, store: &dyn ProgressStore) -> Result<(), StoreError> {
        if !self.pending.is_empty() {
            store.append(&self.key, &self.pending)?;
            self.pending.clear();
        }
        let stored = store.load(&self.key)?;
        self.events = merge(&self.events, &stored);
        self.recompute();
        Ok(())
    }

    /// Records an event now.
    pub fn record(&mut self, kind: EventKind) {
        let e = Event {
            at: now_rfc3339_ms(),
            session: self.session.clone(),
            seq: self.next_seq,
            kind,
        };
        self.next_seq += 1;
        self.events.push(e.clone());
        self.pending.push(e);
        self.recompute();
    }

    fn recompute(&mut self) {
        let s = derive(&self.events);
        self.lessons = s.lessons;
        self.variant = s.variant;
    }

    /// A page was opened (0-based).
    pub fn record_open(&mut self, lesson: &str, page: usize) {
        self.record(EventKind::Opened {
            lesson: lesson.into(),
            page,
        });
    }

    /// Moves the student to a page: [`Progress::record_open`].
    pub fn set_step(&mut self, lesson: &str, step: usize) {
        self.record_open(lesson, step);
    }

    /// An answer: the text typed, whether it is right, the grade (`correct`, `too_high`,
    /// `too_low`).
    pub fn record_answer(
        &mut self,
        lesson: &str,
        question: &str,
        value: &str,
        correct: bool,
        grade: &str,
    ) {
        self.record(EventKind::Answered {
            lesson: lesson.into(),
            question: question.into(),
            value: value.into(),
            correct,
            grade: grade.into(),
        });
    }

    /// An answer whose typed text is not known: [`Progress::record_answer`] with an empty value.
    pub fn record_attempt(&mut self, lesson: &str, question: &str, correct: bool) {
        let grade = if correct { "correct" } else { "wrong" };
        self.record_answer(lesson, question, "", correct, grade);
    }

    /// One more hint shown (the next index after those already used).
    pub fn record_hint(&mut self, lesson: &str, question: &str) {
        let index = self.question(lesson, question).map_or(0, |q| q.hints_used) + 1;
        self.record(EventKind::Hint {
            lesson: lesson.into(),
            question: question.into(),
            index,
        });
    }

    /// The answer was shown.
    pub fn record_reveal(&mut self, lesson: &str, question: &str) {
        self.record(EventKind::Revealed {
            lesson: lesson.into(),
            question: question.into(),
        });
    }

    /// A design challenge passed at `values` (parameter or gain name → value, SI).
    pub fn record_design_passed(
        &mut self,
        lesson: &str,
        question: &str,
        values: BTreeMap<String, f64>,
    ) {
        self.record(EventKind::DesignPassed {
            lesson: lesson.into(),
            question: question.into(),
            values,
        });
    }

    /// The student's variant (recorded when it differs from the last one recorded).
    pub fn record_variant(&mut self, values: BTreeMap<String, f64>) {
        if self.variant != values {
            self.record(EventKind::Variant { values });
        }
    }

    /// Marks a lesson done.
    pub fn complete(&mut self, lesson: &str) {
        self.record(EventKind::Completed {
            lesson: lesson.into(),
        });
    }

    /// Forgets one lesson, or everything with `None` (a reset event: the log keeps what came
    /// before). Returns whether there was anything to forget.
    pub fn reset(&mut self, lesson: Option<&str>) -> bool {
        let any = match lesson {
            Some(id) => self.lessons.contains_key(id),
            None => !self.lessons.is_empty(),
        };
        self.record(EventKind::Reset {
            lesson: lesson.map(str::to_string),
        });
        any
    }

    /// A question's progress, if it has any.
    pub fn question(&self, lesson: &str, question: &str) -> Option<&QuestionProgress> {
        self.lessons.get(lesson)?.questions.get(question)
    }
}

/// A new session id: the process id and the time in nanoseconds, hex (unique enough: two
/// sessions of one record would need the same pid in the same nanosecond).
pub fn new_session_id() -> String {
    use std::sync::atomic::{AtomicU64, Ordering};
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    format!("{:x}-{:x}-{n:x}", std::process::id(), nanos)
}

/// The student id when none is given: the login name (`$USER`, `$LOGNAME`, `$USERNAME`), else
/// `"student"`.
pub fn login_name() -> String {
    ["USER", "LOGNAME", "USERNAME"]
        .iter()
        .filter_map(|k| std::env::var(k).ok())
        .map(|v| v.trim().to_string())
        .find(|v| !v.is_empty())
        .unwrap_or_else(|| "student".to_string())
}

#[cfg(test)]
mod tests {
    use super::credit::tests::{answered, ev};
    use super::*;

    #[test]
    fn progress_records_and_flushes_into_a_store() {
        let store = MemoryStore::default();
        let key = Key::new("alice", "p", "1");
        let mut p = Progress::new(key.clone());
        p.record_open("l", 2);
        p.record_hint("l", "q");
        p.record_hint("l", "q");
        p.record_reveal("l", "q");
        p.record_answer("l", "q", "0.3", true, "correct");
        let mut values = BTreeMap::new();
        values.insert("c".to_string(), 1500.0);
        p.record_design_passed("l", "d", values.clone());
        assert_eq!(p.pending().len(), 6);
        p.flush(&store).unwrap();
        assert!(p.pending().is_empty());
        let again = Progress::load(&store, key.clone()).unwrap();
        assert_eq!(again.lessons, p.lessons);
        let l = &again.lessons["l"];
        assert_eq!(l.step, 2);
        assert_eq!(l.questions["q"].hints_used, 2);
        assert!(l.questions["q"].correct_after_reveal);
        assert!(l.questions["d"].correct);
        assert_eq!(l.questions["d"].design.as_ref(), Some(&values));
        assert_eq!(store.keys().unwrap(), vec![key]);
    }

    #[test]
    fn events_round_trip_through_json() {
        let e = ev("2026-01-01T10:00:00.000Z", "a", 3, answered(true));
        let j = serde_json::to_string(&e).unwrap();
        assert!(j.contains("\"event\":\"answered\""), "{j}");
        let back: Event = serde_json::from_str(&j).unwrap();
        assert_eq!(back, e);
    }
}
