//! CSV the command line writes goes through the `csv` crate (issue 20, item 16): a name with a
//! comma, a quote or a line break is quoted as RFC 4180 says (the field in double quotes, a
//! quote inside doubled), so every row has as many fields as the header.

use std::path::PathBuf;
use std::process::Command;

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("suspension-lab-csv-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// The quarter car with one more output, named `a,b "c"`, equal to the body's displacement.
fn model_with_awkward_output(dir: &std::path::Path) -> PathBuf {
    let base = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models/quarter-car.toml"),
    )
    .expect("quarter-car.toml");
    let text = base.replacen(
        "[outputs]\n",
        "[outputs]\n\"a,b \\\"c\\\"\" = \"x(body)\"\n",
        1,
    );
    assert_ne!(text, base, "the model has an [outputs] table");
    let p = dir.join("awkward.toml");
    std::fs::write(&p, text).expect("write model");
    p
}

#[test]
fn simulate_csv_quotes_an_output_name_with_a_comma_and_a_quote() {
    let dir = temp_dir("simulate");
    let model = model_with_awkward_output(&dir);
    let out = Command::new(env!("CARGO_BIN_EXE_suspension-lab"))
        .args(["simulate", model.to_str().expect("utf-8 path")])
        .args(["--road", "step:height=0.05", "--t-end", "0.003", "--csv"])
        .args(["--output", "a,b \"c\"", "--output", "body"])
        .output()
        .expect("run");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).expect("utf-8");
    let lines: Vec<&str> = text.lines().collect();
    // by hand (RFC 4180): the name in quotes, its quotes doubled
    assert_eq!(lines[0], r#"t,"a,b ""c""",body"#);
    assert_eq!(
        lines.len(),
        1 + 4,
        "a header and t = 0, 1, 2, 3 ms:\n{text}"
    );
    // read back by a CSV reader: three fields in every record, the name as it was written
    let mut r = csv::Reader::from_reader(text.as_bytes());
    let header = r.headers().expect("header").clone();
    assert_eq!(
        header.iter().collect::<Vec<_>>(),
        ["t", "a,b \"c\"", "body"]
    );
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.expect("record")).collect();
    assert_eq!(rows.len(), 4);
    for row in &rows {
        assert_eq!(row.len(), 3, "{row:?}");
        // the awkward output is x(body): the numbers of `body` (to round-off: the modal
        // solver sums its modes per output)
        let (a, b): (f64, f64) = (
            row[1].parse().expect("number"),
            row[2].parse().expect("number"),
        );
        assert!((a - b).abs() <= 1e-9 * b.abs().max(1e-12), "{row:?}");
    }
    assert_eq!(&rows[1][0], "0.001");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn progress_csv_is_one_record_per_lesson_with_awkward_ids_quoted() {
    use suspension_lab::progress::{FileStore, Progress};
    let dir = temp_dir("progress");
    let file = dir.join("p.json");
    let pack = suspension_lab::lesson::Pack::builtin().expect("builtin");
    let mut p = Progress::new(pack.progress_key("alice"));
    // page 4 (0-based 3) of quarter-car, one question right of its six
    p.set_step("quarter-car", 3);
    p.record_answer("quarter-car", "bounce-frequency", "1.2", true, "correct");
    // a lesson the pack no longer has, its id with a comma and a quote
    p.complete("old,\"lesson\"");
    p.flush(&FileStore::new(file.clone())).expect("save");
    let out = Command::new(env!("CARGO_BIN_EXE_suspension-lab"))
        .args(["progress", "--csv", "--student", "alice", "--progress"])
        .arg(&file)
        .output()
        .expect("run");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).expect("utf-8");
    assert!(
        text.contains("\n\"old,\"\"lesson\"\"\",1,,0,,0,yes\n"),
        "{text}"
    );
    let mut r = csv::Reader::from_reader(text.as_bytes());
    let header = r.headers().expect("header").clone();
    assert_eq!(
        header.iter().collect::<Vec<_>>(),
        [
            "lesson",
            "step",
            "steps",
            "questions_right",
            "questions",
            "revealed",
            "done"
        ]
    );
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.expect("record")).collect();
    // every lesson of the built-in pack, then the one it does not have
    assert_eq!(rows.len(), pack.lessons.len() + 1);
    assert!(rows.iter().all(|row| row.len() == 7));
    let qc = rows
        .iter()
        .find(|row| &row[0] == "quarter-car")
        .expect("quarter-car");
    assert_eq!(
        qc.iter().collect::<Vec<_>>(),
        ["quarter-car", "4", "9", "1", "6", "0", "no"]
    );
    assert_eq!(&rows[rows.len() - 1][0], "old,\"lesson\"");
    let _ = std::fs::remove_dir_all(&dir);
}
