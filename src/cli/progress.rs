use super::*;

fn load_pack(globals: &Globals) -> Result<crate::lesson::Pack, Failure> {
    match &globals.pack {
        Some(d) => crate::lesson::Pack::load(d).map_err(|e| {
            format!(
                "the pack {} does not load (run `suspension-lab check {}`):\n{e}",
                d.display(),
                d.display()
            )
            .into()
        }),
        None => crate::lesson::Pack::builtin().map_err(|e| {
            format!("the built-in pack does not load (a bug, please report):\n{e}").into()
        }),
    }
}

/// `progress [--json]` and `progress reset [LESSON]`.
pub(super) fn run_progress(
    globals: &Globals,
    json: bool,
    action: Option<&ProgressAction>,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> Result<(), Failure> {
    use crate::lesson::progress::ProgressStore;
    let store = ProgressStore::locate(globals.progress.as_deref()).ok_or_else(|| {
        "no home directory is known; give --progress FILE or set SUSPENSION_LAB_PROGRESS"
            .to_string()
    })?;
    let loaded = store.load()?;
    if let Some(w) = &loaded.warning {
        let _ = writeln!(err, "warning: {}", report::sanitize(w));
    }
    let mut progress = loaded.progress;
    let w = |out: &mut dyn Write, s: &str| -> Result<(), Failure> {
        out.write_all(s.as_bytes())
            .map_err(|e| format!("cannot write output: {e}").into())
    };
    if let Some(ProgressAction::Reset { lesson }) = action {
        let removed = progress.reset(lesson.as_deref());
        store.save(&progress)?;
        let what = match lesson {
            Some(id) if removed => format!("reset the progress of lesson '{id}'"),
            Some(id) => format!("lesson '{id}' had no progress; nothing to reset"),
            None => "reset all progress".to_string(),
        };
        return w(out, &format!("{what} ({})\n", store.path.display()));
    }
    if json {
        let v =
            serde_json::to_value(&progress).map_err(|e| format!("cannot encode progress: {e}"))?;
        return w(out, &format!("{v}\n"));
    }
    let pack = load_pack(globals)?;
    let mut rows = Vec::new();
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
        rows.push(vec![
            l.id.clone(),
            format!("{step}/{steps}"),
            format!("{right}/{total}"),
            done.to_string(),
        ]);
    }
    for (id, p) in &progress.lessons {
        if pack.lesson(id).is_none() {
            let right = p.questions.values().filter(|q| q.correct).count();
            rows.push(vec![
                format!("{id} (not in this pack)"),
                format!("{}", p.step + 1),
                format!("{right}"),
                if p.completed {
                    "yes".into()
                } else {
                    String::new()
                },
            ]);
        }
    }
    let mut text = format!(
        "progress of {} ({})\n",
        if pack.title.is_empty() {
            &pack.id
        } else {
            &pack.title
        },
        store.path.display()
    );
    text.push_str(&report::table(
        &["lesson", "step", "questions right", "done"],
        &rows,
    ));
    w(out, &text)
}
