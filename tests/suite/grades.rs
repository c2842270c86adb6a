//! `suspension-lab grades`: 60 generated students' progress files as one gradebook and as the
//! per-question class summary. The expected counts follow from how the students are generated
//! (worked out by hand in the comments), not from the code under test.

use std::path::{Path, PathBuf};
use suspension_lab::progress::{FileStore, Key, Progress};

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "suspension-lab-grades-{tag}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// Student `i` of 60 in lesson `l1` of pack `class`:
/// - q1: even i right at once; odd i wrong then right (every one right; 30 with 1 attempt and
///   30 with 2: median 1.5);
/// - q2: i % 3 == 0 reveals then types the answer (no credit, marked); i % 3 == 1 right;
///   i % 3 == 2 wrong once (20 right of 60 = 33.3 %, 20 revealed = 33.3 %, median 1);
/// - q3: only i < 15 touch it: one hint, then right (15 students, 100 %, median 1).
fn class(dir: &Path) {
    for i in 0..60 {
        let store = FileStore::new(dir.join(format!("s{i:02}/progress.json")));
        let mut p = Progress::new(Key::new(&format!("s{i:02}"), "class", "2026.1"));
        p.record_open("l1", 0);
        if i % 2 == 1 {
            p.record_answer("l1", "q1", "9", false, "too_high");
        }
        p.record_answer("l1", "q1", "1", true, "correct");
        match i % 3 {
            0 => {
                p.record_reveal("l1", "q2");
                p.record_answer("l1", "q2", "2", true, "correct");
            }
            1 => p.record_answer("l1", "q2", "2", true, "correct"),
            _ => p.record_answer("l1", "q2", "0", false, "too_low"),
        }
        if i < 15 {
            p.record_hint("l1", "q3");
            p.record_answer("l1", "q3", "3", true, "correct");
        }
        p.flush(&store).expect("save");
    }
}

fn run(args: &[&str]) -> (Option<i32>, String, String) {
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_suspension-lab"))
        .args(args)
        .output()
        .expect("runs");
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn sixty_students_as_one_table_and_one_summary() {
    let dir = temp_dir("sixty");
    class(&dir);
    let d = dir.to_str().expect("utf-8 path");
    // the table: 60 rows of q1, 60 of q2, 15 of q3
    let (code, csv, err) = run(&["grades", d, "--csv"]);
    assert_eq!(code, Some(0), "{err}");
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(
        lines[0],
        "student,pack,lesson,question,correct,attempts,hints,revealed,first_correct_at,version,correct_after_reveal,variant"
    );
    assert_eq!(lines.len(), 1 + 60 + 60 + 15);
    let row = |student: &str, q: &str| -> Vec<String> {
        lines
            .iter()
            .find(|l| l.starts_with(&format!("{student},class,l1,{q},")))
            .unwrap_or_else(|| panic!("{student} {q}"))
            .split(',')
            .map(str::to_string)
            .collect()
    };
    let s03 = row("s03", "q2"); // 3 % 3 == 0: revealed, then right: no credit
    assert_eq!(
        (
            s03[4].as_str(),
            s03[5].as_str(),
            s03[7].as_str(),
            s03[10].as_str()
        ),
        ("no", "1", "yes", "yes")
    );
    assert!(
        s03[8].ends_with('Z'),
        "first_correct_at is still recorded: {s03:?}"
    );
    let s01 = row("s01", "q1"); // odd: wrong then right
    assert_eq!((s01[4].as_str(), s01[5].as_str()), ("yes", "2"));
    let s10 = row("s10", "q3");
    assert_eq!((s10[4].as_str(), s10[6].as_str()), ("yes", "1"));
    assert_eq!(s10[9], "2026.1");

    // the summary
    let (code, json, err) = run(&["grades", d, "--summary", "--json"]);
    assert_eq!(code, Some(0), "{err}");
    let v: serde_json::Value = serde_json::from_str(&json).expect("json");
    let s = v["summary"].as_array().expect("summary");
    assert_eq!(s.len(), 3);
    let q = |id: &str| {
        s.iter()
            .find(|x| x["question"] == id)
            .expect("question")
            .clone()
    };
    let q1 = q("q1");
    assert_eq!(
        (q1["students"].as_u64(), q1["right_pct"].as_f64()),
        (Some(60), Some(100.0))
    );
    assert_eq!(q1["median_attempts"].as_f64(), Some(1.5));
    let q2 = q("q2");
    let third = 100.0 / 3.0;
    assert!((q2["right_pct"].as_f64().expect("pct") - third).abs() < 1e-9);
    assert!((q2["revealed_pct"].as_f64().expect("pct") - third).abs() < 1e-9);
    assert!((q2["after_reveal_pct"].as_f64().expect("pct") - third).abs() < 1e-9);
    assert_eq!(q2["median_attempts"].as_f64(), Some(1.0));
    let q3 = q("q3");
    assert_eq!(
        (q3["students"].as_u64(), q3["right_pct"].as_f64()),
        (Some(15), Some(100.0))
    );

    // the readable table
    let (code, text, _) = run(&["grades", d, "--summary"]);
    assert_eq!(code, Some(0));
    assert!(
        text.lines().any(|l| l.contains("q2") && l.contains("33.3")),
        "{text}"
    );
    let (_, text, _) = run(&["grades", d]);
    assert!(text.starts_with("60 students, 135 rows"), "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_file_is_named_and_fails_the_run_but_the_others_are_graded() {
    let dir = temp_dir("bad");
    class(&dir);
    std::fs::write(dir.join("s99.json"), "{\"format_version\": 2, \"recor").expect("write");
    // the same student's file handed in twice counts once
    std::fs::copy(dir.join("s00/progress.json"), dir.join("s00-copy.json")).expect("copy");
    let (code, csv, err) = run(&["grades", dir.to_str().expect("path"), "--csv"]);
    assert_eq!(code, Some(1));
    assert!(
        err.contains("s99.json") && err.contains("not usable progress"),
        "{err}"
    );
    assert_eq!(csv.lines().count(), 1 + 60 + 60 + 15);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn every_question_of_the_pack_gets_a_row() {
    let dir = temp_dir("known");
    let pack = suspension_lab::lesson::Pack::builtin().expect("pack");
    let total: usize = pack.lessons.iter().map(|l| l.questions().count()).sum();
    let mut p = Progress::new(pack.progress_key("ann"));
    let l = &pack.lessons[0];
    let q = l.questions().next().expect("a question");
    p.record_answer(&l.id, &q.id, "1", true, "correct");
    p.flush(&FileStore::new(dir.join("ann.json")))
        .expect("save");
    let (code, json, err) = run(&[
        "grades",
        dir.join("ann.json").to_str().expect("path"),
        "--json",
    ]);
    assert_eq!(code, Some(0), "{err}");
    let v: serde_json::Value = serde_json::from_str(&json).expect("json");
    let rows = v["rows"].as_array().expect("rows");
    assert_eq!(rows.len(), total);
    assert_eq!(rows.iter().filter(|r| r["correct"] == true).count(), 1);
    let _ = std::fs::remove_dir_all(&dir);
}
