use super::*;

/// `check MODEL.toml`: the model file's errors, or its warnings (the 1 % rule), as
/// `FILE:LINE:COL: message`, and a summary line on stdout; 1 on errors.
pub fn run_check_model(path: &std::path::Path, out: &mut dyn Write, err: &mut dyn Write) -> i32 {
    let (diagnostics, id) = match crate::model::Model::load(path) {
        Ok(m) => (m.warnings.clone(), Some(m.id.clone())),
        Err(e) => (e.0, None),
    };
    let errors = diagnostics.iter().filter(|d| !d.warning).count();
    let warnings = diagnostics.len() - errors;
    let plural = |n: usize, w: &str| format!("{n} {w}{}", if n == 1 { "" } else { "s" });
    let mut text = String::new();
    for d in &diagnostics {
        text.push_str(&format!("{d}\n"));
    }
    text.push_str(&format!(
        "model {}: {}, {}\n",
        id.map_or_else(|| format!("'{}'", path.display()), |i| format!("'{i}'")),
        plural(errors, "error"),
        plural(warnings, "warning")
    ));
    if let Err(e) = out.write_all(report::sanitize(&text).as_bytes()) {
        let _ = writeln!(err, "error: cannot write output: {e}");
        return 1;
    }
    i32::from(errors > 0)
}

/// `check DIR`: prints every problem and a summary line on stdout; 1 on errors. A `.toml`
/// file instead of a directory is checked as a model ([`run_check_model`]).
pub fn run_check(dir: &std::path::Path, out: &mut dyn Write, err: &mut dyn Write) -> i32 {
    if dir.extension().is_some_and(|e| e == "toml") && !dir.is_dir() {
        return run_check_model(dir, out, err);
    }
    // after 2 s, one line a second on stderr: which variant the check is at
    let start = std::time::Instant::now();
    let mut last = start;
    let mut progress = |done: usize, total: usize| {
        let now = std::time::Instant::now();
        if now - start >= std::time::Duration::from_secs(2)
            && now - last >= std::time::Duration::from_secs(1)
        {
            last = now;
            let _ = writeln!(
                err,
                "check: variant {} of {total} ({} s)…",
                done + 1,
                (now - start).as_secs()
            );
        }
    };
    let report = crate::lesson::check::check_dir_with(dir, &mut progress);
    let mut text = String::new();
    for d in &report.diagnostics {
        text.push_str(&format!("{d}\n"));
    }
    if let Some(v) = &report.variants {
        text.push_str(&format!("variants: {v}\n"));
    }
    text.push_str(&report.summary());
    text.push('\n');
    if let Err(e) = out.write_all(text.as_bytes()) {
        let _ = writeln!(err, "error: cannot write output: {e}");
        return 1;
    }
    report.exit_code()
}

/// `check DIR --answers`: every question with its computed answer, tolerance and unit, at the
/// pack's own values and at each variant `check` validates; then the check itself (exit 1 on
/// errors).
pub fn run_answers(dir: &std::path::Path, out: &mut dyn Write, err: &mut dyn Write) -> i32 {
    use crate::lesson::{Pack, Tolerance};
    let (pack, _) = Pack::load_with_diagnostics(dir);
    let mut runs: Vec<(String, Pack)> = vec![("(pack values)".to_string(), pack.clone())];
    if let Some(spec) = &pack.variants {
        for v in spec.to_check().0 {
            runs.push((
                crate::lesson::variant::describe(&v),
                pack.with_variant(&v).0,
            ));
        }
    }
    let mut rows = Vec::new();
    for (variant, p) in &runs {
        for l in &p.lessons {
            for q in l.questions() {
                let answer = match q.answer_value() {
                    Ok(v) => crate::fmt_sig(v, 6),
                    Err(e) => format!("does not evaluate: {e}"),
                };
                let tol = match q.tolerance {
                    Tolerance::Relative(t) => format!("{} %", crate::fmt_sig(t * 100.0, 3)),
                    Tolerance::Absolute(t) => format!("± {} {}", crate::fmt_sig(t, 3), q.unit),
                };
                rows.push(vec![
                    variant.clone(),
                    l.id.clone(),
                    q.id.clone(),
                    answer,
                    tol,
                    q.unit.clone(),
                    q.answer_text.clone(),
                ]);
            }
        }
    }
    let mut text = report::table(
        &[
            "variant",
            "lesson",
            "question",
            "answer",
            "tolerance",
            "unit",
            "expression",
        ],
        &rows,
    );
    text.push('\n');
    if let Err(e) = out.write_all(report::sanitize(&text).as_bytes()) {
        let _ = writeln!(err, "error: cannot write output: {e}");
        return 1;
    }
    run_check(dir, out, err)
}
