//! Checkpoints: many events of a log summarised into one, so a record that nears the local
//! file's size limit (4 MiB, [`crate::files::MAX_FILE_BYTES`]) shrinks instead of becoming a
//! file its reader refuses.
//!
//! A checkpoint keeps, per lesson and question, what grading needs: the attempts, the hints,
//! the reveal with its time, the first right answer with its time, its typed value and its
//! design values, and the credit; per lesson the page and whether it was completed; and the
//! variant. What it drops: the typed values other than the first right one, the pages opened
//! before the last, and the events before a reset.
//!
//! It says which events it replaces: `covers` maps each session to the highest `seq` of that
//! session it summarises (a session writes its events in `seq` order, so what it stored is
//! `0..=seq`). [`super::derive`] skips every event a checkpoint covers (older checkpoints too),
//! so a lab that still holds the original events in memory and merges them with the compacted
//! file counts each attempt once; events that came later (another session's, or any not in the
//! file when it was compacted) are applied after the checkpoint as usual.

use super::credit::{LessonProgress, QuestionProgress, Summary};
use super::{Event, EventKind};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// One lesson in a checkpoint.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LessonCheckpoint {
    /// The page the student was last on (0-based).
    #[serde(default)]
    pub step: usize,
    #[serde(default)]
    pub completed: bool,
    /// By question id.
    #[serde(default)]
    pub questions: BTreeMap<String, QuestionCheckpoint>,
}

/// One question in a checkpoint.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuestionCheckpoint {
    #[serde(default)]
    pub attempts: u32,
    /// The highest hint shown.
    #[serde(default)]
    pub hints_used: u32,
    /// When the answer was first revealed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub revealed_at: Option<String>,
    /// The first right answer (or passed design), with or without credit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub first_correct: Option<FirstCorrect>,
    /// Credit: right before any reveal.
    #[serde(default)]
    pub correct: bool,
    /// Right only after the reveal (no credit).
    #[serde(default)]
    pub correct_after_reveal: bool,
    /// The values a design challenge last passed at.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub design: Option<BTreeMap<String, f64>>,
}

/// The first right answer of a question: when, the text typed (empty for a design) and the
/// design values it passed at (a design challenge), so it can be judged again.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FirstCorrect {
    pub at: String,
    #[serde(default)]
    pub value: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub design: Option<BTreeMap<String, f64>>,
}

/// The session id prefix of checkpoint events.
pub const CHECKPOINT_SESSION: &str = "checkpoint";

/// For each session, the highest `seq` some checkpoint of `events` covers.
pub fn covers(events: &[Event]) -> BTreeMap<&str, u64> {
    let mut out: BTreeMap<&str, u64> = BTreeMap::new();
    for e in events {
        if let EventKind::Checkpoint { covers, .. } = &e.kind {
            for (s, &n) in covers {
                let m = out.entry(s.as_str()).or_insert(n);
                *m = (*m).max(n);
            }
        }
    }
    out
}

/// Whether `e` is summarised by a checkpoint (`covers` from [`covers`]).
pub fn is_covered(covers: &BTreeMap<&str, u64>, e: &Event) -> bool {
    covers.get(e.session.as_str()).is_some_and(|&n| e.seq <= n)
}

/// The checkpoints of `events` that count: not covered by another, and not summarising a
/// subset of what another one summarises (two copies of one file compacted apart), in time
/// order.
pub fn live<'a>(events: &'a [Event], covers: &BTreeMap<&str, u64>) -> Vec<&'a Event> {
    let all: Vec<(&Event, &BTreeMap<String, u64>)> = events
        .iter()
        .filter(|e| !is_covered(covers, e))
        .filter_map(|e| match &e.kind {
            EventKind::Checkpoint { covers, .. } => Some((e, covers)),
            _ => None,
        })
        .collect();
    let within = |a: &BTreeMap<String, u64>, b: &BTreeMap<String, u64>| {
        a.iter().all(|(s, n)| b.get(s).is_some_and(|m| n <= m))
    };
    let mut out: Vec<&Event> = all
        .iter()
        .enumerate()
        .filter(|(i, (e, c))| {
            !all.iter().enumerate().any(|(j, (f, d))| {
                // dropped when another covers at least as much (ties: the later id stays)
                *i != j
                    && within(c, d)
                    && (!within(d, c) || (&f.session, f.seq) > (&e.session, e.seq))
            })
        })
        .map(|(_, (e, _))| *e)
        .collect();
    out.sort_by(|a, b| (&a.at, &a.session, a.seq).cmp(&(&b.at, &b.session, b.seq)));
    out
}

/// Applies a checkpoint to a summary: onto an empty one it is the state it summarises; onto
/// another checkpoint's (two copies compacted apart) counts take the larger value and times
/// the earlier, so no attempt is counted twice.
pub fn apply(
    s: &mut Summary,
    lessons: &BTreeMap<String, LessonCheckpoint>,
    variant: &BTreeMap<String, f64>,
) {
    for (lid, lc) in lessons {
        let l: &mut LessonProgress = s.lessons.entry(lid.clone()).or_default();
        l.step = lc.step;
        l.completed |= lc.completed;
        for (qid, qc) in &lc.questions {
            let q: &mut QuestionProgress = l.questions.entry(qid.clone()).or_default();
            q.attempts = q.attempts.max(qc.attempts);
            q.hints_used = q.hints_used.max(qc.hints_used);
            q.revealed_at = earlier(q.revealed_at.take(), qc.revealed_at.clone());
            q.revealed = q.revealed_at.is_some();
            if let Some(fc) = &qc.first_correct {
                if q.first_correct_at.as_ref().is_none_or(|t| fc.at < *t) {
                    q.first_correct_at = Some(fc.at.clone());
                    if !fc.value.is_empty() {
                        q.values.retain(|v| *v != fc.value);
                        q.values.insert(0, fc.value.clone());
                    }
                }
            }
            q.correct |= qc.correct;
            q.correct_after_reveal =
                !q.correct && (q.correct_after_reveal || qc.correct_after_reveal);
            if qc.design.is_some() {
                q.design.clone_from(&qc.design);
            }
        }
    }
    if !variant.is_empty() {
        s.variant.clone_from(variant);
    }
}

fn earlier(a: Option<String>, b: Option<String>) -> Option<String> {
    match (a, b) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    }
}

/// The one checkpoint event that replaces every event of `events` (a record's whole log), as
/// written at `at` by `session`; `None` for an empty log. Deriving `[checkpoint]` gives what
/// deriving `events` gives, but for `values`, which keeps only the first right answer.
pub fn compact(events: &[Event], at: &str, session: &str) -> Option<Event> {
    if events.is_empty() {
        return None;
    }
    let tally = super::credit::tally(events);
    let mut covers: BTreeMap<String, u64> = covers(events)
        .into_iter()
        .map(|(s, n)| (s.to_string(), n))
        .collect();
    for e in events {
        let n = covers.entry(e.session.clone()).or_insert(e.seq);
        *n = (*n).max(e.seq);
    }
    let lessons = tally
        .summary
        .lessons
        .iter()
        .map(|(lid, l)| {
            let questions = l
                .questions
                .iter()
                .map(|(qid, q)| {
                    let first = tally.first.get(&(lid.clone(), qid.clone())).cloned();
                    let qc = QuestionCheckpoint {
                        attempts: q.attempts,
                        hints_used: q.hints_used,
                        revealed_at: q.revealed_at.clone(),
                        first_correct: first,
                        correct: q.correct,
                        correct_after_reveal: q.correct_after_reveal,
                        design: q.design.clone(),
                    };
                    (qid.clone(), qc)
                })
                .collect();
            let lc = LessonCheckpoint {
                step: l.step,
                completed: l.completed,
                questions,
            };
            (lid.clone(), lc)
        })
        .collect();
    Some(Event {
        at: at.to_string(),
        session: session.to_string(),
        seq: 0,
        kind: EventKind::Checkpoint {
            covers,
            lessons,
            variant: tally.summary.variant,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::super::credit::tests::{answered, ev};
    use super::super::{derive, merge};
    use super::*;

    fn kind_q(q: &str, k: EventKind) -> EventKind {
        match k {
            EventKind::Answered {
                lesson,
                value,
                correct,
                grade,
                ..
            } => EventKind::Answered {
                lesson,
                question: q.into(),
                value,
                correct,
                grade,
            },
            k => k,
        }
    }

    /// Two sessions on lesson `l`: q wrong, hint 2, right (credit), then revealed; r revealed
    /// then right (no credit); d a design passed twice; lesson `m` reset after an answer; a
    /// variant; the last page 4 of `l`.
    fn log() -> Vec<Event> {
        let t = |s: u32| format!("2026-01-01T10:00:{s:02}.000Z");
        let mut v1 = BTreeMap::new();
        v1.insert("c".to_string(), 1500.0);
        let mut v2 = BTreeMap::new();
        v2.insert("c".to_string(), 2500.0);
        let hint = |i| EventKind::Hint {
            lesson: "l".into(),
            question: "q".into(),
            index: i,
        };
        let reveal = |q: &str| EventKind::Revealed {
            lesson: "l".into(),
            question: q.into(),
        };
        let design = |v: &BTreeMap<String, f64>| EventKind::DesignPassed {
            lesson: "l".into(),
            question: "d".into(),
            values: v.clone(),
        };
        vec![
            ev(&t(0), "a", 0, EventKind::Variant { values: v1.clone() }),
            ev(&t(1), "a", 1, answered(false)),
            ev(&t(2), "b", 0, hint(1)),
            ev(&t(3), "a", 2, hint(2)),
            ev(&t(4), "a", 3, answered(true)),
            ev(&t(5), "b", 1, reveal("q")),
            ev(&t(6), "b", 2, reveal("r")),
            ev(&t(7), "b", 3, kind_q("r", answered(true))),
            ev(&t(8), "a", 4, design(&v1)),
            ev(&t(9), "a", 5, design(&v2)),
            ev(
                &t(10),
                "a",
                6,
                EventKind::Answered {
                    lesson: "m".into(),
                    question: "x".into(),
                    value: "7".into(),
                    correct: true,
                    grade: "correct".into(),
                },
            ),
            ev(
                &t(11),
                "a",
                7,
                EventKind::Reset {
                    lesson: Some("m".into()),
                },
            ),
            ev(
                &t(12),
                "b",
                4,
                EventKind::Opened {
                    lesson: "l".into(),
                    page: 4,
                },
            ),
            ev(&t(13), "b", 5, EventKind::Completed { lesson: "l".into() }),
        ]
    }

    #[test]
    fn a_checkpoint_derives_what_its_events_derive_but_the_typed_values() {
        let log = log();
        let c = compact(&log, "2026-01-02T00:00:00.000Z", "checkpoint-1").expect("a checkpoint");
        let EventKind::Checkpoint {
            covers, lessons, ..
        } = &c.kind
        else {
            panic!("not a checkpoint: {c:?}");
        };
        assert_eq!(covers.get("a"), Some(&7));
        assert_eq!(covers.get("b"), Some(&5));
        // by hand from the log: q has 2 attempts (wrong at :01, right at :04), hint 2,
        // revealed at :05 after its credit; its first right answer typed "1.2" at :04
        let q = &lessons["l"].questions["q"];
        assert_eq!((q.attempts, q.hints_used, q.correct), (2, 2, true));
        assert_eq!(q.revealed_at.as_deref(), Some("2026-01-01T10:00:05.000Z"));
        let fc = q.first_correct.as_ref().expect("first right answer");
        assert_eq!(
            (fc.at.as_str(), fc.value.as_str()),
            ("2026-01-01T10:00:04.000Z", "1.2")
        );
        // the design first passed at c = 1500, last at 2500
        let d = &lessons["l"].questions["d"];
        let first = d.first_correct.as_ref().and_then(|f| f.design.as_ref());
        assert_eq!(first.and_then(|v| v.get("c")), Some(&1500.0));
        assert_eq!(d.design.as_ref().and_then(|v| v.get("c")), Some(&2500.0));
        assert!(!lessons.contains_key("m"), "reset: nothing left of m");

        let (full, short) = (derive(&log), derive(std::slice::from_ref(&c)));
        assert_eq!(short.variant, full.variant);
        assert_eq!(short.lessons.keys().collect::<Vec<_>>(), ["l"]);
        let (lf, ls) = (&full.lessons["l"], &short.lessons["l"]);
        assert_eq!((ls.step, ls.completed), (4, true));
        assert_eq!((ls.step, ls.completed), (lf.step, lf.completed));
        for (id, f) in &lf.questions {
            let s = &ls.questions[id];
            let strip = |p: &QuestionProgress| QuestionProgress {
                values: Vec::new(),
                ..p.clone()
            };
            assert_eq!(strip(s), strip(f), "{id}");
        }
        assert_eq!(
            ls.questions["q"].values,
            ["1.2"],
            "only the first right value"
        );
        assert!(ls.questions["r"].correct_after_reveal && !ls.questions["r"].correct);
    }

    #[test]
    fn the_events_it_covers_are_counted_once_and_later_ones_are_added() {
        let log = log();
        let c = compact(&log, "2026-01-02T00:00:00.000Z", "checkpoint-1").expect("a checkpoint");
        // a lab that still holds the original events merges them with the compacted file,
        // then answers q once more (session a, seq 8: not covered)
        let later = ev("2026-01-02T00:00:01.000Z", "a", 8, answered(false));
        let union = merge(
            &merge(&log, std::slice::from_ref(&c)),
            std::slice::from_ref(&later),
        );
        let q = &derive(&union).lessons["l"].questions["q"];
        assert_eq!(q.attempts, 3, "2 summarised + 1 later, none twice");
        assert!(q.correct);
        // compacting again covers the first checkpoint: still 3
        let c2 = compact(&union, "2026-01-03T00:00:00.000Z", "checkpoint-2").expect("again");
        let again = merge(&union, &[c2]);
        assert_eq!(derive(&again).lessons["l"].questions["q"].attempts, 3);
        // two copies of the file compacted apart: the one that covers less is dropped
        let copy = compact(&log[..5], "2026-01-02T00:00:00.000Z", "checkpoint-0").expect("copy");
        let both = merge(std::slice::from_ref(&c), &[copy]);
        assert_eq!(derive(&both).lessons["l"].questions["q"].attempts, 2);
    }

    #[test]
    fn a_checkpoint_survives_json() {
        let c = compact(&log(), "2026-01-02T00:00:00.000Z", "checkpoint-1").expect("a checkpoint");
        let j = serde_json::to_string(&c).expect("encode");
        assert!(j.contains("\"event\":\"checkpoint\""), "{j}");
        let back: Event = serde_json::from_str(&j).expect("decode");
        assert_eq!(back, c);
    }
}
