//! The gradebook: many students' logs as one table of (student, pack, lesson, question) rows,
//! and the per-question class summary. Plain data; the command line prints it as a table,
//! CSV or JSON, whichever store the logs came from.

use super::{derive, merge, Event, Key};
use serde::Serialize;
use std::collections::BTreeMap;

/// One row of the gradebook: one student's one question. The first nine fields are the
/// contract's columns (docs/instructors.md).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Row {
    pub student: String,
    pub pack: String,
    pub lesson: String,
    pub question: String,
    /// Credit: right before any reveal.
    pub correct: bool,
    pub attempts: u32,
    pub hints: u32,
    pub revealed: bool,
    pub first_correct_at: Option<String>,
    pub version: String,
    /// Right only after the answer was revealed (no credit).
    pub correct_after_reveal: bool,
    /// The student's variant (`name=value` pairs), empty for the pack's own values.
    pub variant: BTreeMap<String, f64>,
}

/// The questions a pack asks, in order (lesson id, question id), so students who never
/// touched a question still get a row.
pub type Questions = Vec<(String, String)>;

/// The rows of every record. `known` gives, by pack id, the questions to list for every
/// student of that pack (others list the questions their log mentions). Records with the
/// same key (one student's file copied twice) are merged event by event first.
pub fn rows(records: &[(Key, Vec<Event>)], known: &BTreeMap<String, Questions>) -> Vec<Row> {
    let mut merged: BTreeMap<Key, Vec<Event>> = BTreeMap::new();
    for (k, ev) in records {
        let e = merged.entry(k.clone()).or_default();
        *e = merge(e, ev);
    }
    let mut out = Vec::new();
    for (key, events) in &merged {
        let s = derive(events);
        let mut questions: Questions = known.get(&key.pack).cloned().unwrap_or_default();
        for (lid, l) in &s.lessons {
            for qid in l.questions.keys() {
                if !questions.iter().any(|(a, b)| a == lid && b == qid) {
                    questions.push((lid.clone(), qid.clone()));
                }
            }
        }
        for (lid, qid) in questions {
            let q = s
                .lessons
                .get(&lid)
                .and_then(|l| l.questions.get(&qid))
                .cloned()
                .unwrap_or_default();
            out.push(Row {
                student: key.student.clone(),
                pack: key.pack.clone(),
                lesson: lid,
                question: qid,
                correct: q.correct,
                attempts: q.attempts,
                hints: q.hints_used,
                revealed: q.revealed,
                first_correct_at: q.first_correct_at,
                version: key.version.clone(),
                correct_after_reveal: q.correct_after_reveal,
                variant: s.variant.clone(),
            });
        }
    }
    out
}

/// One question across the class.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct QuestionSummary {
    pub pack: String,
    pub lesson: String,
    pub question: String,
    /// Students with a row for the question.
    pub students: usize,
    /// % of them with credit.
    pub right_pct: f64,
    /// Median attempts of those who tried (`None`: nobody tried).
    pub median_attempts: Option<f64>,
    /// % of them who revealed the answer.
    pub revealed_pct: f64,
    /// % of them right only after revealing.
    pub after_reveal_pct: f64,
}

/// The per-question class summary, in the order the rows first name the questions.
pub fn summary(rows: &[Row]) -> Vec<QuestionSummary> {
    let mut order: Vec<(String, String, String)> = Vec::new();
    let mut by: BTreeMap<(String, String, String), Vec<&Row>> = BTreeMap::new();
    for r in rows {
        let k = (r.pack.clone(), r.lesson.clone(), r.question.clone());
        if !by.contains_key(&k) {
            order.push(k.clone());
        }
        by.entry(k).or_default().push(r);
    }
    order
        .into_iter()
        .map(|k| {
            let rs = &by[&k];
            let n = rs.len();
            let pct = |f: &dyn Fn(&Row) -> bool| {
                100.0 * rs.iter().filter(|r| f(r)).count() as f64 / n.max(1) as f64
            };
            let mut tried: Vec<u32> = rs.iter().map(|r| r.attempts).filter(|a| *a > 0).collect();
            tried.sort_unstable();
            QuestionSummary {
                pack: k.0.clone(),
                lesson: k.1.clone(),
                question: k.2.clone(),
                students: n,
                right_pct: pct(&|r| r.correct),
                median_attempts: median(&tried),
                revealed_pct: pct(&|r| r.revealed),
                after_reveal_pct: pct(&|r| r.correct_after_reveal),
            }
        })
        .collect()
}

/// The median of sorted values (the mean of the middle two for an even count).
fn median(sorted: &[u32]) -> Option<f64> {
    let n = sorted.len();
    match n {
        0 => None,
        _ if n % 2 == 1 => Some(f64::from(sorted[n / 2])),
        _ => Some((f64::from(sorted[n / 2 - 1]) + f64::from(sorted[n / 2])) / 2.0),
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn medians() {
        assert_eq!(super::median(&[]), None);
        assert_eq!(super::median(&[3]), Some(3.0));
        assert_eq!(super::median(&[1, 2, 4, 9]), Some(3.0));
    }
}
