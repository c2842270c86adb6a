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

mod file;
pub mod grades;
mod store;
mod v1;

pub use file::{default_path, FileStore, BACKUPS};
pub use store::{MemoryStore, ProgressStore, StoreError};
pub use v1::V1_PACK;

use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};

/// The `format_version` of progress files written by this build (1: the lesson table of
/// earlier builds, read and migrated).
pub const PROGRESS_FORMAT_VERSION: u32 = 2;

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
            EventKind::Variant { .. } => None,
        }
    }
}

/// One lesson, as computed from the log.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct LessonProgress {
    /// The page the student was last on (0-based; clamp it to the lesson's pages to show).
    pub step: usize,
    pub completed: bool,
    /// By question id.
    pub questions: BTreeMap<String, QuestionProgress>,
}

/// One question, as computed from the log.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct QuestionProgress {
    pub attempts: u32,
    /// The values typed, in order.
    pub values: Vec<String>,
    /// Credit: answered right (or the design passed) before any reveal.
    pub correct: bool,
    /// Answered right only after the answer was revealed (no credit).
    pub correct_after_reveal: bool,
    /// The highest hint shown.
    pub hints_used: u32,
    pub revealed: bool,
    pub revealed_at: Option<String>,
    /// When it was first answered right (with or without credit).
    pub first_correct_at: Option<String>,
    /// The values a design challenge last passed at.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub design: Option<BTreeMap<String, f64>>,
}

/// What a log adds up to.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    pub lessons: BTreeMap<String, LessonProgress>,
    /// The last variant recorded (empty: the pack's own values).
    pub variant: BTreeMap<String, f64>,
}

/// Computes the lessons and credit from a log (sorted by [`merge`] order first).
pub fn derive(events: &[Event]) -> Summary {
    let mut sorted: Vec<&Event> = events.iter().collect();
    sorted.sort_by(|a, b| order(a, b));
    let mut s = Summary::default();
    for e in sorted {
        apply(&mut s, e);
    }
    s
}

fn order(a: &Event, b: &Event) -> std::cmp::Ordering {
    (&a.at, &a.session, a.seq).cmp(&(&b.at, &b.session, b.seq))
}

fn apply(s: &mut Summary, e: &Event) {
    fn question<'a>(s: &'a mut Summary, l: &str, q: &str) -> &'a mut QuestionProgress {
        s.lessons
            .entry(l.to_string())
            .or_default()
            .questions
            .entry(q.to_string())
            .or_default()
    }
    match &e.kind {
        EventKind::Opened { lesson, page } => {
            s.lessons.entry(lesson.clone()).or_default().step = *page;
        }
        EventKind::Answered {
            lesson,
            question: qid,
            value,
            correct,
            ..
        } => {
            let p = question(s, lesson, qid);
            p.attempts += 1;
            p.values.push(value.clone());
            if *correct {
                right(p, &e.at);
            }
        }
        EventKind::Hint {
            lesson,
            question: qid,
            index,
        } => {
            let p = question(s, lesson, qid);
            p.hints_used = p.hints_used.max(*index);
        }
        EventKind::Revealed {
            lesson,
            question: qid,
        } => {
            let p = question(s, lesson, qid);
            if !p.revealed {
                p.revealed = true;
                p.revealed_at = Some(e.at.clone());
            }
        }
        EventKind::DesignPassed {
            lesson,
            question: qid,
            values,
        } => {
            let p = question(s, lesson, qid);
            p.design = Some(values.clone());
            right(p, &e.at);
        }
        EventKind::Completed { lesson } => {
            s.lessons.entry(lesson.clone()).or_default().completed = true;
        }
        EventKind::Variant { values } => s.variant = values.clone(),
        EventKind::Reset { lesson: Some(l) } => {
            s.lessons.remove(l);
        }
        EventKind::Reset { lesson: None } => s.lessons.clear(),
    }
}

/// A right answer at `at`: credit unless the answer was revealed before.
fn right(p: &mut QuestionProgress, at: &str) {
    if p.first_correct_at.is_none() {
        p.first_correct_at = Some(at.to_string());
    }
    if p.revealed {
        if !p.correct {
            p.correct_after_reveal = true;
        }
    } else {
        p.correct = true;
    }
}

/// The union of two logs by `(session, seq)`, sorted by time (then session, seq). Merging is
/// commutative and idempotent, so concurrent writers can each merge and agree.
pub fn merge(a: &[Event], b: &[Event]) -> Vec<Event> {
    let mut seen = BTreeSet::new();
    let mut out: Vec<Event> = Vec::with_capacity(a.len() + b.len());
    for e in a.iter().chain(b) {
        if seen.insert((e.session.clone(), e.seq)) {
            out.push(e.clone());
        }
    }
    out.sort_by(order);
    out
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

/// The current time, UTC, as `YYYY-MM-DDTHH:MM:SSZ`.
pub fn now_rfc3339() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    rfc3339(secs)
}

/// The current time, UTC, as `YYYY-MM-DDTHH:MM:SS.mmmZ`.
pub fn now_rfc3339_ms() -> String {
    let d = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap_or_default();
    rfc3339_ms(d.as_secs(), d.subsec_millis())
}

/// Unix seconds and milliseconds as `YYYY-MM-DDTHH:MM:SS.mmmZ`.
pub fn rfc3339_ms(secs: u64, millis: u32) -> String {
    let s = rfc3339(secs);
    format!("{}.{:03}Z", &s[..s.len() - 1], millis.min(999))
}

/// Unix seconds as `YYYY-MM-DDTHH:MM:SSZ` (proleptic Gregorian calendar, days-from-civil
/// inverted as in H. Hinnant's `civil_from_days`).
pub fn rfc3339(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_dates() {
        assert_eq!(rfc3339(0), "1970-01-01T00:00:00Z");
        // 2000-03-01 00:00:00 UTC = 951868800 (leap-year boundary)
        assert_eq!(rfc3339(951_868_800), "2000-03-01T00:00:00Z");
        assert_eq!(rfc3339(1_700_000_000), "2023-11-14T22:13:20Z");
        assert_eq!(rfc3339_ms(1_700_000_000, 7), "2023-11-14T22:13:20.007Z");
    }

    fn ev(at: &str, session: &str, seq: u64, kind: EventKind) -> Event {
        Event {
            at: at.into(),
            session: session.into(),
            seq,
            kind,
        }
    }

    fn answered(correct: bool) -> EventKind {
        EventKind::Answered {
            lesson: "l".into(),
            question: "q".into(),
            value: "1.2".into(),
            correct,
            grade: if correct { "correct" } else { "too_low" }.into(),
        }
    }

    fn revealed() -> EventKind {
        EventKind::Revealed {
            lesson: "l".into(),
            question: "q".into(),
        }
    }

    #[test]
    fn an_answer_after_a_reveal_earns_nothing_and_is_marked() {
        let log = [
            ev("2026-01-01T10:00:00.000Z", "a", 0, answered(false)),
            ev("2026-01-01T10:00:01.000Z", "a", 1, revealed()),
            ev("2026-01-01T10:00:02.000Z", "a", 2, answered(true)),
        ];
        let s = derive(&log);
        let q = &s.lessons["l"].questions["q"];
        assert!(!q.correct);
        assert!(q.correct_after_reveal);
        assert!(q.revealed);
        assert_eq!(q.attempts, 2);
        assert_eq!(q.values, ["1.2", "1.2"]);
        assert_eq!(q.revealed_at.as_deref(), Some("2026-01-01T10:00:01.000Z"));
        assert_eq!(
            q.first_correct_at.as_deref(),
            Some("2026-01-01T10:00:02.000Z")
        );
    }

    #[test]
    fn a_right_answer_before_the_reveal_keeps_its_credit() {
        let log = [
            ev("2026-01-01T10:00:00.000Z", "a", 0, answered(true)),
            ev("2026-01-01T10:00:01.000Z", "a", 1, revealed()),
        ];
        let q = &derive(&log).lessons["l"].questions["q"];
        assert!(q.correct && !q.correct_after_reveal && q.revealed);
    }

    #[test]
    fn merging_is_by_event_and_credit_follows_time() {
        // session b revealed at :01; session a answered right at :02: no credit
        let a = [ev("2026-01-01T10:00:02.000Z", "a", 0, answered(true))];
        let b = [ev("2026-01-01T10:00:01.000Z", "b", 0, revealed())];
        let m1 = merge(&a, &b);
        let m2 = merge(&b, &merge(&a, &b));
        assert_eq!(m1, m2, "commutative and idempotent");
        assert_eq!(m1.len(), 2);
        let q = &derive(&m1).lessons["l"].questions["q"];
        assert!(!q.correct && q.correct_after_reveal);
    }

    #[test]
    fn hints_count_by_index_and_reset_clears() {
        let h = |i| EventKind::Hint {
            lesson: "l".into(),
            question: "q".into(),
            index: i,
        };
        let log = [
            ev("2026-01-01T10:00:00.000Z", "a", 0, h(1)),
            ev("2026-01-01T10:00:00.500Z", "b", 0, h(1)),
            ev("2026-01-01T10:00:01.000Z", "a", 1, h(2)),
        ];
        assert_eq!(derive(&log).lessons["l"].questions["q"].hints_used, 2);
        let mut log = log.to_vec();
        log.push(ev(
            "2026-01-01T10:00:03.000Z",
            "a",
            2,
            EventKind::Reset {
                lesson: Some("l".into()),
            },
        ));
        assert!(derive(&log).lessons.is_empty());
    }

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
