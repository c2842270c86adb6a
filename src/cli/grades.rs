use super::*;
use crate::progress::grades::{self, Questions, Row};
use crate::progress::{Event, FileStore, Key};
use std::collections::BTreeMap;
use std::path::Path;

/// The progress files under `p`: itself, or every `*.json` below a directory (sorted).
fn files_under(p: &Path, out: &mut Vec<PathBuf>, depth: usize) {
    if p.is_dir() && depth < 8 {
        let mut entries: Vec<PathBuf> = std::fs::read_dir(p)
            .map(|rd| rd.filter_map(|e| e.ok()).map(|e| e.path()).collect())
            .unwrap_or_default();
        entries.sort();
        for e in entries {
            if e.is_dir() {
                files_under(&e, out, depth + 1);
            } else if e.extension().is_some_and(|x| x == "json") {
                out.push(e);
            }
        }
    } else {
        out.push(p.to_path_buf());
    }
}

/// Every record of the files (a version-1 record, which names no student, is the file's
/// stem), and the files that could not be read.
pub fn read_records(inputs: &[PathBuf]) -> (Vec<(Key, Vec<Event>)>, Vec<String>) {
    let mut files = Vec::new();
    for p in inputs {
        files_under(p, &mut files, 0);
    }
    let mut records = Vec::new();
    let mut errors = Vec::new();
    for f in files {
        match FileStore::new(f.clone()).records() {
            Ok(rs) => {
                for (mut k, ev) in rs {
                    if k.student.is_empty() {
                        k.student = f
                            .file_stem()
                            .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
                    }
                    records.push((k, ev));
                }
            }
            Err(e) => errors.push(e.to_string()),
        }
    }
    (records, errors)
}

/// The questions of the pack of `--pack` (or the built-in one), by pack id.
fn known(globals: &Globals) -> BTreeMap<String, Questions> {
    let pack = match &globals.pack {
        Some(d) => crate::lesson::Pack::load_with_diagnostics(d).0,
        None => crate::lesson::Pack::builtin_with_diagnostics().0,
    };
    let qs: Questions = pack
        .lessons
        .iter()
        .flat_map(|l| l.questions().map(move |q| (l.id.clone(), q.id.clone())))
        .collect();
    let mut m = BTreeMap::new();
    if !pack.id.is_empty() {
        m.insert(pack.id.clone(), qs);
    }
    m
}

/// A CSV field, quoted when it holds a comma, quote or line break (RFC 4180).
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn variant_text(v: &BTreeMap<String, f64>) -> String {
    v.iter()
        .map(|(k, x)| format!("{k}={}", num(*x)))
        .collect::<Vec<_>>()
        .join(";")
}

fn yes(b: bool) -> String {
    if b { "yes" } else { "no" }.to_string()
}

const ROW_HEADER: [&str; 12] = [
    "student",
    "pack",
    "lesson",
    "question",
    "correct",
    "attempts",
    "hints",
    "revealed",
    "first_correct_at",
    "version",
    "correct_after_reveal",
    "variant",
];

fn row_cells(r: &Row) -> Vec<String> {
    vec![
        r.student.clone(),
        r.pack.clone(),
        r.lesson.clone(),
        r.question.clone(),
        yes(r.correct),
        r.attempts.to_string(),
        r.hints.to_string(),
        yes(r.revealed),
        r.first_correct_at.clone().unwrap_or_default(),
        r.version.clone(),
        yes(r.correct_after_reveal),
        variant_text(&r.variant),
    ]
}

const SUMMARY_HEADER: [&str; 8] = [
    "pack",
    "lesson",
    "question",
    "students",
    "right_pct",
    "median_attempts",
    "revealed_pct",
    "after_reveal_pct",
];

/// A CSV text: the header and the rows, each field quoted where RFC 4180 needs it.
fn csv_text(header: &[&str], cells: &[Vec<String>]) -> String {
    let mut t = header.join(",");
    t.push('\n');
    for r in cells {
        t.push_str(&csv_line(r));
    }
    t
}

fn csv_line(r: &[String]) -> String {
    let mut l = r.iter().map(|c| csv_field(c)).collect::<Vec<_>>().join(",");
    l.push('\n');
    l
}

/// The rows as CSV or as the JSON document `{"errors":[...],"rows":[...]}`, written row by
/// row.
fn stream_rows(
    out: &mut dyn Write,
    records: Vec<(Key, Vec<Event>)>,
    known: &BTreeMap<String, Questions>,
    errors: &[String],
    json: bool,
) -> std::io::Result<()> {
    // as `w` does: control characters made visible, piece by piece (it maps characters)
    let mut put = |s: &str| out.write_all(report::sanitize(s).as_bytes());
    if json {
        let errors = serde_json::Value::from(errors.to_vec());
        put(&format!("{{\"errors\":{errors},\"rows\":["))?;
    } else {
        put(&format!("{}\n", ROW_HEADER.join(",")))?;
    }
    let mut first = true;
    grades::for_each_row(records, known, |r| {
        if json {
            let v = serde_json::to_value(&r).map_err(std::io::Error::other)?;
            put(&format!("{}{v}", if first { "" } else { "," }))?;
        } else {
            put(&csv_line(&row_cells(&r)))?;
        }
        first = false;
        Ok::<(), std::io::Error>(())
    })?;
    if json {
        put("]}\n")?;
    }
    Ok(())
}

fn pct(x: f64) -> String {
    format!("{x:.1}")
}

/// `grades FILE_OR_DIR... [--csv|--json] [--summary]`: every student's every question, or the
/// per-question class summary. Files that cannot be read are named on stderr and make the
/// exit code 1 (the others are still shown).
pub(super) fn run(
    globals: &Globals,
    inputs: &[PathBuf],
    class: (Option<&Path>, Option<&str>),
    format: (bool, bool),
    summary: bool,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> Result<(), Failure> {
    let (csv, json) = format;
    let (records, errors) = if class.0.is_some() || class.1.is_some() {
        // the classroom server's database (`serve --data DIR` / `--database URL`)
        #[cfg(feature = "classroom")]
        let records = crate::classroom::records(class.0, class.1)?;
        #[cfg(not(feature = "classroom"))]
        let records = needs_classroom("`grades --data DIR` / `--database URL`")?;
        (records, Vec::new())
    } else {
        if inputs.is_empty() {
            return fail("give the progress files or directories to grade, e.g. `suspension-lab grades submissions/`");
        }
        read_records(inputs)
    };
    let known = known(globals);
    if summary {
        let mut b = grades::SummaryBuilder::default();
        let mut students = std::collections::BTreeSet::new();
        let mut n_rows = 0;
        let _ = grades::for_each_row(records, &known, |r| {
            b.add(&r);
            n_rows += 1;
            if !students.contains(&r.student) {
                students.insert(r.student);
            }
            Ok::<(), std::convert::Infallible>(())
        });
        let s = b.finish();
        let text = if json {
            format!("{}\n", json!({ "summary": s, "errors": errors }))
        } else {
            let cells: Vec<Vec<String>> = s
                .iter()
                .map(|q| {
                    vec![
                        q.pack.clone(),
                        q.lesson.clone(),
                        q.question.clone(),
                        q.students.to_string(),
                        pct(q.right_pct),
                        q.median_attempts.map_or("–".into(), num),
                        pct(q.revealed_pct),
                        pct(q.after_reveal_pct),
                    ]
                })
                .collect();
            if csv {
                csv_text(&SUMMARY_HEADER, &cells)
            } else {
                format!(
                    "{} students, {n_rows} rows\n{}",
                    students.len(),
                    report::table(&SUMMARY_HEADER, &cells)
                )
            }
        };
        w(out, &text)?;
    } else if json || csv {
        // streamed: one row at a time through a buffer (issue 20, item 13); the bytes are
        // those of `json!({"rows": rows, "errors": errors})` (keys sorted, each row's too)
        let mut buf = std::io::BufWriter::with_capacity(64 * 1024, out);
        let written =
            stream_rows(&mut buf, records, &known, &errors, json).and_then(|()| buf.flush());
        if let Err(e) = written {
            return fail(format!("cannot write output: {e}"));
        }
    } else {
        // the table for a person: its column widths need every row
        let rows = grades::rows(&records, &known);
        let cells: Vec<Vec<String>> = rows.iter().map(row_cells).collect();
        let students: std::collections::BTreeSet<&str> =
            rows.iter().map(|r| r.student.as_str()).collect();
        let text = format!(
            "{} students, {} rows\n{}",
            students.len(),
            rows.len(),
            report::table(&ROW_HEADER, &cells)
        );
        w(out, &text)?;
    }
    if errors.is_empty() {
        Ok(())
    } else {
        for e in &errors {
            let _ = writeln!(err, "error: {}", report::sanitize(e));
        }
        fail(format!(
            "{} file(s) could not be read (the table has the others)",
            errors.len()
        ))
    }
}
