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
    let mut out = Vec::new();
    let _ = for_each_row(records.to_vec(), known, |r| {
        out.push(r);
        Ok::<(), std::convert::Infallible>(())
    });
    out
}

/// [`rows`] one at a time, in the same order, to `f` (which may stop the walk with an
/// error): the gradebook of 10 000 students is written as it is made instead of held as
/// rows, cells and text at once (1.9 GB for `grades --csv` before). Takes the records by
/// value so that merging copies of one student's log does not clone the others.
pub fn for_each_row<E>(
    records: Vec<(Key, Vec<Event>)>,
    known: &BTreeMap<String, Questions>,
    mut f: impl FnMut(Row) -> Result<(), E>,
) -> Result<(), E> {
    let mut merged: BTreeMap<Key, Vec<Event>> = BTreeMap::new();
    for (k, ev) in records {
        match merged.get_mut(&k) {
            Some(e) => *e = merge(e, &ev),
            None => {
                // one log alone is merged with nothing: sorted and deduplicated as merge does
                merged.insert(k, merge(&[], &ev));
            }
        }
    }
    while let Some((key, events)) = merged.pop_first() {
        let s = derive(&events);
        drop(events);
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
            f(Row {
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
            })?;
        }
    }
    Ok(())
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
    let mut b = SummaryBuilder::default();
    rows.iter().for_each(|r| b.add(r));
    b.finish()
}

/// [`summary`] row by row: counts and attempts per question, not the rows.
#[derive(Debug, Default)]
pub struct SummaryBuilder {
    order: Vec<(String, String, String)>,
    by: BTreeMap<(String, String, String), Tally>,
}

/// One question's counts so far.
#[derive(Debug, Default)]
struct Tally {
    students: usize,
    right: usize,
    revealed: usize,
    after_reveal: usize,
    /// The attempts of those who tried.
    tried: Vec<u32>,
}

impl SummaryBuilder {
    pub fn add(&mut self, r: &Row) {
        let k = (r.pack.clone(), r.lesson.clone(), r.question.clone());
        let t = match self.by.get_mut(&k) {
            Some(t) => t,
            None => {
                self.order.push(k.clone());
                self.by.entry(k).or_default()
            }
        };
        t.students += 1;
        t.right += usize::from(r.correct);
        t.revealed += usize::from(r.revealed);
        t.after_reveal += usize::from(r.correct_after_reveal);
        if r.attempts > 0 {
            t.tried.push(r.attempts);
        }
    }

    pub fn finish(mut self) -> Vec<QuestionSummary> {
        self.order
            .into_iter()
            .map(|k| {
                let mut t = self.by.remove(&k).unwrap_or_default();
                let pct = |c: usize| 100.0 * c as f64 / t.students.max(1) as f64;
                t.tried.sort_unstable();
                QuestionSummary {
                    students: t.students,
                    right_pct: pct(t.right),
                    median_attempts: median(&t.tried),
                    revealed_pct: pct(t.revealed),
                    after_reveal_pct: pct(t.after_reveal),
                    pack: k.0,
                    lesson: k.1,
                    question: k.2,
                }
            })
            .collect()
    }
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
