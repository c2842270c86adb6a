use super::*;
use crate::progress::{FileStore, Progress, ProgressStore};

/// The pack whose record is shown: `--pack DIR` or the built-in one. A pack that does not
/// load still names its record (its directory, marked).
fn pack_of(globals: &Globals) -> crate::lesson::Pack {
    match &globals.pack {
        Some(d) => crate::lesson::Pack::load_with_diagnostics(d).0,
        None => crate::lesson::Pack::builtin_with_diagnostics().0,
    }
}

/// The local progress file of `--progress FILE`, `$SUSPENSION_LAB_PROGRESS` or the data
/// directory.
pub(super) fn file_store(globals: &Globals) -> Result<FileStore, Failure> {
    FileStore::locate(globals.progress.as_deref()).ok_or_else(|| {
        "no home directory is known; give --progress FILE or set SUSPENSION_LAB_PROGRESS"
            .to_string()
            .into()
    })
}

/// `progress [--json]` and `progress reset [LESSON]`: the record of `--student` (else the
/// login name) in the pack. Showing never changes the file; a file that cannot be used is an
/// error (exit 1), never replaced.
pub(super) fn run_progress(
    globals: &Globals,
    (json, csv): (bool, bool),
    action: Option<&ProgressAction>,
    out: &mut dyn Write,
    _err: &mut dyn Write,
) -> Result<(), Failure> {
    let store = file_store(globals)?;
    let pack = pack_of(globals);
    let key = pack.progress_key(&globals.student());
    let mut progress =
        Progress::load(&store, key.clone()).map_err(|e| Failure::from(e.to_string()))?;
    let w = |out: &mut dyn Write, s: &str| -> Result<(), Failure> {
        out.write_all(s.as_bytes())
            .map_err(|e| format!("cannot write output: {e}").into())
    };
    if let Some(ProgressAction::Reset { lesson }) = action {
        let removed = progress.reset(lesson.as_deref());
        progress
            .flush(&store)
            .map_err(|e| Failure::from(e.to_string()))?;
        let what = match lesson {
            Some(id) if removed => format!("reset the progress of lesson '{id}'"),
            Some(id) => format!("lesson '{id}' had no progress; nothing to reset"),
            None => "reset all progress".to_string(),
        };
        return w(
            out,
            &format!(
                "{what} of {} (the log keeps what came before until it nears its size limit and is compacted) ({})\n",
                key.student,
                store.describe()
            ),
        );
    }
    if json {
        // the file's rule: a record holding a checkpoint is version 3
        let checkpoint = progress
            .events()
            .iter()
            .any(|e| matches!(e.kind, crate::progress::EventKind::Checkpoint { .. }));
        let v = json!({
            "format_version": if checkpoint {
                crate::progress::CHECKPOINT_FORMAT_VERSION
            } else {
                crate::progress::PROGRESS_FORMAT_VERSION
            },
            "student": key.student,
            "pack": key.pack,
            "version": key.version,
            "variant": progress.variant,
            "lessons": progress.lessons,
            "events": progress.events(),
        });
        return w(out, &format!("{v}\n"));
    }
    // (lesson, step, steps, right, questions, revealed, done) per lesson of the pack, then
    // the lessons of the record the pack does not have (steps and questions unknown: empty)
    let mut csv_rows: Vec<[String; 7]> = Vec::new();
    let mut rows = Vec::new();
    let revealed =
        |p: &crate::progress::LessonProgress| p.questions.values().filter(|q| q.revealed).count();
    for l in &pack.lessons {
        let p = progress.lessons.get(&l.id);
        let total = l.questions().count();
        let right = l
            .questions()
            .filter(|q| {
                p.and_then(|p| p.questions.get(&q.id))
                    .is_some_and(|x| x.correct)
            })
            .count();
        let steps = l.steps.len().max(1);
        let step = p.map_or(0, |p| p.step.min(steps - 1)) + 1;
        let done = if p.is_some_and(|p| p.completed) {
            "yes"
        } else {
            ""
        };
        csv_rows.push([
            l.id.clone(),
            step.to_string(),
            steps.to_string(),
            right.to_string(),
            total.to_string(),
            p.map_or(0, revealed).to_string(),
            yes_no(p.is_some_and(|p| p.completed)),
        ]);
        rows.push(vec![
            l.id.clone(),
            format!("{step}/{steps}"),
            format!("{right}/{total}"),
            p.map_or(0, revealed).to_string(),
            done.to_string(),
        ]);
    }
    for (id, p) in &progress.lessons {
        if pack.lesson(id).is_none() {
            let right = p.questions.values().filter(|q| q.correct).count();
            csv_rows.push([
                id.clone(),
                (p.step + 1).to_string(),
                String::new(),
                right.to_string(),
                String::new(),
                revealed(p).to_string(),
                yes_no(p.completed),
            ]);
            rows.push(vec![
                format!("{id} (not in this pack)"),
                format!("{}", p.step + 1),
                format!("{right}"),
                revealed(p).to_string(),
                if p.completed {
                    "yes".into()
                } else {
                    String::new()
                },
            ]);
        }
    }
    if csv {
        return write_csv(out, &csv_rows);
    }
    let mut text = format!(
        "progress of {} in {} ({})\n",
        key.student,
        if pack.title.is_empty() {
            &key.pack
        } else {
            &pack.title
        },
        store.describe()
    );
    text.push_str(&report::table(
        &["lesson", "step", "questions right", "revealed", "done"],
        &rows,
    ));
    w(out, &report::sanitize(&text))
}

fn yes_no(b: bool) -> String {
    if b { "yes" } else { "no" }.to_string()
}

/// `progress --csv`: a header, then a row per lesson, through the `csv` crate (a lesson id
/// with a comma or a quote is one quoted field). No control characters are made visible: the
/// CSV is data for a spreadsheet, and the `csv` crate quotes a line break.
fn write_csv(out: &mut dyn Write, rows: &[[String; 7]]) -> Result<(), Failure> {
    let mut csv = csv_writer(out);
    let mut all = || -> csv::Result<()> {
        csv.write_record([
            "lesson",
            "step",
            "steps",
            "questions_right",
            "questions",
            "revealed",
            "done",
        ])?;
        for r in rows {
            csv.write_record(r)?;
        }
        csv.flush()?;
        Ok(())
    };
    all().map_err(csv_fail)
}
