//! Version-1 progress files (a table by lesson and question, no student, no pack, no reveals),
//! turned into events so nothing a student did is dropped.

use super::{Event, EventKind};
use serde::Deserialize;
use std::collections::BTreeMap;

/// The pack id of the record a version-1 file becomes (it did not say which pack).
pub const V1_PACK: &str = "(version-1 file)";
/// The session id of migrated events.
pub const V1_SESSION: &str = "migrated-v1";

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileV1 {
    #[allow(dead_code)]
    format_version: u32,
    #[serde(default)]
    lessons: BTreeMap<String, LessonV1>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LessonV1 {
    #[serde(default)]
    step: usize,
    #[serde(default)]
    completed: bool,
    #[serde(default)]
    questions: BTreeMap<String, QuestionV1>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct QuestionV1 {
    #[serde(default)]
    attempts: u32,
    #[serde(default)]
    correct: bool,
    #[serde(default)]
    hints_used: u32,
    #[serde(default)]
    answered_at: Option<String>,
}

/// The events of a version-1 file: per lesson the page it was on, per question its hints,
/// its wrong attempts (value unknown: empty, grade `v1`) and its right one at `answered_at`,
/// then `completed`. Events without a time of their own get `base_at` (the file's mtime).
pub fn migrate(text: &str, base_at: &str) -> Result<Vec<Event>, String> {
    let f: FileV1 = serde_json::from_str(text).map_err(|e| e.to_string())?;
    let mut out = Vec::new();
    let mut push = |at: &str, kind: EventKind| {
        let seq = out.len() as u64;
        out.push(Event {
            at: at.to_string(),
            session: V1_SESSION.to_string(),
            seq,
            kind,
        });
    };
    for (lid, l) in &f.lessons {
        push(
            base_at,
            EventKind::Opened {
                lesson: lid.clone(),
                page: l.step,
            },
        );
        for (qid, q) in &l.questions {
            let at = q.answered_at.as_deref().map_or(base_at.to_string(), ms);
            for index in 1..=q.hints_used {
                push(
                    &at,
                    EventKind::Hint {
                        lesson: lid.clone(),
                        question: qid.clone(),
                        index,
                    },
                );
            }
            // the wrong attempts, then the right one (a correct question has one at least)
            let n = q.attempts.max(u32::from(q.correct));
            for k in 0..n {
                push(
                    &at,
                    EventKind::Answered {
                        lesson: lid.clone(),
                        question: qid.clone(),
                        value: String::new(),
                        correct: q.correct && k + 1 == n,
                        grade: "v1".into(),
                    },
                );
            }
        }
        if l.completed {
            push(
                base_at,
                EventKind::Completed {
                    lesson: lid.clone(),
                },
            );
        }
    }
    Ok(out)
}

/// `...:SSZ` → `...:SS.000Z` (so version-1 times sort with the new ones).
fn ms(t: &str) -> String {
    match t.strip_suffix('Z') {
        Some(s) if s.len() == 19 => format!("{s}.000Z"),
        _ => t.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_version_1_file_keeps_its_credit_attempts_and_hints() {
        let text = r#"{"format_version":1,"lessons":{"quarter-car":{"step":3,"completed":true,
            "questions":{"q1":{"attempts":3,"correct":true,"hints_used":2,"answered_at":"2026-11-01T09:00:00Z"},
                         "q2":{"attempts":1,"correct":false}}}}}"#;
        let events = migrate(text, "2026-11-02T00:00:00.000Z").unwrap();
        let s = super::super::derive(&events);
        let l = &s.lessons["quarter-car"];
        assert_eq!(l.step, 3);
        assert!(l.completed);
        let q1 = &l.questions["q1"];
        assert_eq!((q1.attempts, q1.correct, q1.hints_used), (3, true, 2));
        assert_eq!(
            q1.first_correct_at.as_deref(),
            Some("2026-11-01T09:00:00.000Z")
        );
        let q2 = &l.questions["q2"];
        assert_eq!((q2.attempts, q2.correct), (1, false));
    }
}
