//! Progress: stored by lesson and question id, written atomically, robust to a crash mid-write.

use std::path::PathBuf;
use suspension_lab::lesson::progress::{Progress, ProgressStore};

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "suspension-lab-progress-{tag}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

fn sample() -> Progress {
    let mut p = Progress::default();
    p.set_step("quarter-car", 3);
    p.record_attempt("quarter-car", "bounce-frequency", false);
    p.record_attempt("quarter-car", "bounce-frequency", true);
    p.record_hint("quarter-car", "bounce-frequency");
    p.complete("numerical-methods");
    p
}

#[test]
fn round_trip_and_reset() {
    let dir = temp_dir("roundtrip");
    let store = ProgressStore {
        path: dir.join("sub/progress.json"),
    };
    assert_eq!(
        store.load().expect("missing file is fine").progress,
        Progress::default()
    );
    let p = sample();
    store.save(&p).expect("save");
    let back = store.load().expect("load");
    assert!(back.warning.is_none());
    assert_eq!(back.progress, p);
    let q = &back.progress.lessons["quarter-car"].questions["bounce-frequency"];
    assert_eq!((q.attempts, q.correct, q.hints_used), (2, true, 1));
    assert!(q.answered_at.as_deref().is_some_and(|t| t.ends_with('Z')));
    let mut p = back.progress;
    assert!(p.reset(Some("quarter-car")));
    assert!(!p.lessons.contains_key("quarter-car") && p.lessons.contains_key("numerical-methods"));
    assert!(p.reset(None));
    assert!(p.lessons.is_empty());
    // no temporary files are left behind
    let left: Vec<_> = std::fs::read_dir(dir.join("sub"))
        .expect("dir")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name())
        .collect();
    assert_eq!(left, vec![std::ffi::OsString::from("progress.json")]);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_crash_mid_write_leaves_the_previous_file() {
    let dir = temp_dir("crash");
    let store = ProgressStore {
        path: dir.join("progress.json"),
    };
    let good = sample();
    store.save(&good).expect("save");
    // a crash while writing the next version: the temporary file is partial, never renamed
    std::fs::write(
        dir.join(".progress.json.tmp-99999"),
        "{\"format_version\": 1, \"lessons\": {\"quar",
    )
    .expect("write");
    let back = store.load().expect("load");
    assert!(back.warning.is_none());
    assert_eq!(back.progress, good, "the previous good file is still read");
    // and the next save still succeeds
    store.save(&Progress::default()).expect("save after crash");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_truncated_file_is_reported_and_backed_up() {
    let dir = temp_dir("truncated");
    let store = ProgressStore {
        path: dir.join("progress.json"),
    };
    store.save(&sample()).expect("save");
    let text = std::fs::read_to_string(&store.path).expect("read");
    std::fs::write(&store.path, &text[..text.len() / 2]).expect("truncate");
    let back = store.load().expect("a corrupt file is not an error");
    let w = back.warning.expect("the student is told");
    assert!(
        w.contains("not valid progress JSON") && w.contains(".bak"),
        "{w}"
    );
    assert_eq!(back.progress, Progress::default());
    assert_eq!(
        std::fs::read_to_string(store.backup_path()).expect("backup kept"),
        &text[..text.len() / 2]
    );
    assert!(!store.path.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn progress_by_id_survives_reordering_the_pack() {
    use suspension_lab::lesson::Pack;
    let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/pack");
    let dir = temp_dir("reorder");
    for f in ["01-one-dof.md", "02-add-a-wheel.md"] {
        std::fs::copy(src.join(f), dir.join(f)).expect("copy");
    }
    std::fs::create_dir_all(dir.join("models")).expect("models");
    std::fs::copy(
        src.join("models/one-dof.toml"),
        dir.join("models/one-dof.toml"),
    )
    .expect("copy");
    let manifest = |order: &str| {
        format!("format_version = 1\nid = \"r\"\ntitle = \"R\"\nlessons = [{order}]\n")
    };
    std::fs::write(
        dir.join("pack.toml"),
        manifest("\"01-one-dof.md\", \"02-add-a-wheel.md\""),
    )
    .expect("write");
    let pack = Pack::load(&dir).expect("loads");
    let first = &pack.lessons[0];
    let q = first.questions().next().expect("a question");
    let mut p = Progress::default();
    p.record_attempt(&first.id, &q.id, true);
    let (lesson_id, question_id) = (first.id.clone(), q.id.clone());
    let store = ProgressStore {
        path: dir.join("progress.json"),
    };
    store.save(&p).expect("save");
    // the instructor swaps the lessons
    std::fs::write(
        dir.join("pack.toml"),
        manifest("\"02-add-a-wheel.md\", \"01-one-dof.md\""),
    )
    .expect("write");
    let pack = Pack::load(&dir).expect("loads");
    assert_ne!(pack.lessons[0].id, lesson_id, "the order changed");
    let p = store.load().expect("load").progress;
    let moved = pack.lesson(&lesson_id).expect("same id");
    assert!(moved.questions().any(|q| q.id == question_id));
    assert!(p.lessons[&lesson_id].questions[&question_id].correct);
    assert!(!p.lessons.contains_key(&pack.lessons[0].id));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn progress_command_shows_resets_and_exports() {
    let dir = temp_dir("cli");
    let file = dir.join("p.json");
    ProgressStore { path: file.clone() }
        .save(&sample())
        .expect("save");
    let exe = env!("CARGO_BIN_EXE_suspension-lab");
    let run = |args: &[&str]| {
        let o = std::process::Command::new(exe)
            .args(args)
            .arg("--progress")
            .arg(&file)
            .output()
            .expect("runs");
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stdout).into_owned(),
        )
    };
    let (code, table) = run(&["progress"]);
    assert_eq!(code, Some(0), "{table}");
    assert!(
        table
            .lines()
            .any(|l| l.contains("quarter-car") && l.contains("4/9") && l.contains("1/6")),
        "{table}"
    );
    let (_, json) = run(&["progress", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&json).expect("json");
    assert_eq!(
        v["lessons"]["quarter-car"]["questions"]["bounce-frequency"]["attempts"],
        2
    );
    let (code, _) = run(&["progress", "reset", "quarter-car"]);
    assert_eq!(code, Some(0));
    let (_, json) = run(&["progress", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&json).expect("json");
    assert!(
        v["lessons"].get("quarter-car").is_none()
            && v["lessons"].get("numerical-methods").is_some()
    );
    let _ = std::fs::remove_dir_all(&dir);
}
