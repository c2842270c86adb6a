//! Credit from a log: what the events add up to, and merging two logs event by event.

use super::checkpoint::{self, FirstCorrect};
use super::{Event, EventKind};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, BTreeSet};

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

/// Computes the lessons and credit from a log: the checkpoints first (what the events they
/// cover added up to, [`super::checkpoint`]), then every event no checkpoint covers, sorted by
/// [`merge`] order.
pub fn derive(events: &[Event]) -> Summary {
    tally(events).summary
}

/// What a log adds up to, with the first right answer of each question as it was given (what
/// a checkpoint keeps of it).
#[derive(Debug, Default)]
pub(super) struct Tally {
    pub summary: Summary,
    /// By (lesson, question).
    pub first: BTreeMap<(String, String), FirstCorrect>,
}

/// [`derive`], keeping the first right answers.
pub(super) fn tally(events: &[Event]) -> Tally {
    let covers = checkpoint::covers(events);
    let mut t = Tally::default();
    for c in checkpoint::live(events, &covers) {
        if let EventKind::Checkpoint {
            lessons, variant, ..
        } = &c.kind
        {
            checkpoint::apply(&mut t.summary, lessons, variant);
            for (lid, l) in lessons {
                for (qid, q) in &l.questions {
                    if let Some(fc) = &q.first_correct {
                        let slot = t.first.entry((lid.clone(), qid.clone()));
                        let kept = slot.or_insert_with(|| fc.clone());
                        if fc.at < kept.at {
                            *kept = fc.clone();
                        }
                    }
                }
            }
        }
    }
    let mut sorted: Vec<&Event> = events
        .iter()
        .filter(|e| {
            !checkpoint::is_covered(&covers, e) && !matches!(e.kind, EventKind::Checkpoint { .. })
        })
        .collect();
    sorted.sort_by(|a, b| order(a, b));
    for e in sorted {
        apply(&mut t, e);
    }
    t
}

fn order(a: &Event, b: &Event) -> std::cmp::Ordering {
    (&a.at, &a.session, a.seq).cmp(&(&b.at, &b.session, b.seq))
}

fn apply(t: &mut Tally, e: &Event) {
    fn question<'a>(s: &'a mut Summary, l: &str, q: &str) -> &'a mut QuestionProgress {
        s.lessons
            .entry(l.to_string())
            .or_default()
            .questions
            .entry(q.to_string())
            .or_default()
    }
    let s = &mut t.summary;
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
                if p.first_correct_at.is_none() {
                    let first = FirstCorrect {
                        at: e.at.clone(),
                        value: value.clone(),
                        design: None,
                    };
                    t.first.insert((lesson.clone(), qid.clone()), first);
                }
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
            if p.first_correct_at.is_none() {
                let first = FirstCorrect {
                    at: e.at.clone(),
                    value: String::new(),
                    design: Some(values.clone()),
                };
                t.first.insert((lesson.clone(), qid.clone()), first);
            }
            right(p, &e.at);
        }
        EventKind::Completed { lesson } => {
            s.lessons.entry(lesson.clone()).or_default().completed = true;
        }
        EventKind::Variant { values } => s.variant = values.clone(),
        EventKind::Reset { lesson: Some(l) } => {
            s.lessons.remove(l);
            t.first.retain(|(lid, _), _| lid != l);
        }
        EventKind::Reset { lesson: None } => {
            s.lessons.clear();
            t.first.clear();
        }
        // applied first, in `tally`
        EventKind::Checkpoint { .. } => {}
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

#[cfg(test)]
pub(super) mod tests {
    use super::*;

    pub(in crate::progress) fn ev(at: &str, session: &str, seq: u64, kind: EventKind) -> Event {
        Event {
            at: at.into(),
            session: session.into(),
            seq,
            kind,
        }
    }

    pub(in crate::progress) fn answered(correct: bool) -> EventKind {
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
}
