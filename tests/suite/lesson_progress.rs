//! Progress: an event log per (student, pack, version), stored by lesson and question id; the
//! local file store never loses work (read-only reading, errors for bad files, originals kept,
//! several backups, locking and event-by-event merging, 0600, exclusive no-follow temp files).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use suspension_lab::progress::{FileStore, Key, Progress, ProgressStore, StoreError};

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "suspension-lab-progress-{tag}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

fn key() -> Key {
    Key::new("alice", "suspension-basics", "0.1.0")
}

fn sample(key: Key) -> Progress {
    let mut p = Progress::new(key);
    p.set_step("quarter-car", 3);
    p.record_answer("quarter-car", "bounce-frequency", "2", false, "too_high");
    p.record_answer("quarter-car", "bounce-frequency", "1.2", true, "correct");
    p.record_hint("quarter-car", "bounce-frequency");
    p.complete("numerical-methods");
    p
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .expect("dir")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn round_trip_and_reset() {
    let dir = temp_dir("roundtrip");
    let store = FileStore::new(dir.join("sub/progress.json"));
    assert!(store
        .load(&key())
        .expect("a missing file is fine")
        .is_empty());
    let mut p = sample(key());
    p.flush(&store).expect("save");
    let back = Progress::load(&store, key()).expect("load");
    assert_eq!(back.lessons, p.lessons);
    assert_eq!(back.events(), p.events());
    let q = &back.lessons["quarter-car"].questions["bounce-frequency"];
    assert_eq!((q.attempts, q.correct, q.hints_used), (2, true, 1));
    assert_eq!(q.values, ["2", "1.2"]);
    assert!(q
        .first_correct_at
        .as_deref()
        .is_some_and(|t| t.ends_with('Z')));
    let mut p = back;
    assert!(p.reset(Some("quarter-car")));
    assert!(!p.lessons.contains_key("quarter-car") && p.lessons.contains_key("numerical-methods"));
    p.flush(&store).expect("save");
    let back = Progress::load(&store, key()).expect("load");
    assert!(!back.lessons.contains_key("quarter-car"));
    assert!(
        back.events().len() > 5,
        "the log keeps what came before the reset"
    );
    // no temporary files are left behind: the file, its lock, the last save's backup and
    // the hour's (the same version, as a second hard link)
    let mut left = names(&dir.join("sub"));
    let hourly = left
        .iter()
        .position(|n| n.starts_with("progress.json.bak.hour-"))
        .expect("the hour's backup");
    left.remove(hourly);
    assert_eq!(
        left,
        ["progress.json", "progress.json.bak.1", "progress.json.lock"]
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[cfg(unix)]
#[test]
fn files_are_private_to_the_student() {
    use std::os::unix::fs::PermissionsExt;
    let dir = temp_dir("mode");
    let store = FileStore::new(dir.join("d/progress.json"));
    sample(key()).flush(&store).expect("save");
    for f in ["d/progress.json", "d/progress.json.lock"] {
        let mode = std::fs::metadata(dir.join(f))
            .expect("meta")
            .permissions()
            .mode();
        assert_eq!(mode & 0o777, 0o600, "{f}: {mode:o}");
    }
    let mode = std::fs::metadata(dir.join("d"))
        .expect("meta")
        .permissions()
        .mode();
    assert_eq!(mode & 0o777, 0o700, "a directory it creates: {mode:o}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_crash_mid_write_leaves_the_previous_file_and_its_temp_file_is_removed() {
    let dir = temp_dir("crash");
    let store = FileStore::new(dir.join("progress.json"));
    let mut good = sample(key());
    good.flush(&store).expect("save");
    // a crash while writing the next version: the temporary file is partial, never renamed
    let stale = dir.join(".progress.json.tmp-99999-abc");
    std::fs::write(&stale, "{\"format_version\": 2, \"records\": [{\"stud").expect("write");
    let back = Progress::load(&store, key()).expect("load");
    assert_eq!(
        back.lessons, good.lessons,
        "the previous good file is still read"
    );
    // the next save succeeds and removes the stale temporary file
    good.record_open("quarter-car", 4);
    good.flush(&store).expect("save after crash");
    assert!(!stale.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_unreadable_file_is_an_error_left_alone_then_kept_aside_by_a_write() {
    for (tag, bytes) in [
        (
            "truncated",
            b"{\"format_version\": 2, \"records\": [{\"stu".to_vec(),
        ),
        (
            "utf8",
            b"{\"format_version\": 2, \"records\": []}\xff\n".to_vec(),
        ),
        (
            "unknown-field",
            b"{\"format_version\": 2, \"records\": [], \"extra\": 1}\n".to_vec(),
        ),
    ] {
        let dir = temp_dir(&format!("bad-{tag}"));
        let store = FileStore::new(dir.join("progress.json"));
        std::fs::write(&store.path, &bytes).expect("write");
        let e = store.load(&key()).expect_err("a bad file is an error");
        assert!(matches!(e, StoreError::Corrupt { .. }), "{tag}: {e}");
        assert!(e.to_string().contains("progress.json"), "{e}");
        assert_eq!(
            std::fs::read(&store.path).expect("read"),
            bytes,
            "{tag}: reading changed it"
        );
        // the command line says so and exits 1
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_suspension-lab"))
            .args(["progress", "--student", "alice", "--progress"])
            .arg(&store.path)
            .output()
            .expect("runs");
        assert_eq!(o.status.code(), Some(1), "{tag}");
        assert!(String::from_utf8_lossy(&o.stderr).contains("not usable progress"));
        assert_eq!(std::fs::read(&store.path).expect("read"), bytes);
        // a write keeps the original under a new name and starts a new file
        sample(key()).flush(&store).expect("write over a bad file");
        let kept: Vec<String> = names(&dir)
            .into_iter()
            .filter(|n| n.starts_with("progress.json.unreadable-"))
            .collect();
        assert_eq!(kept.len(), 1, "{tag}: {:?}", names(&dir));
        assert_eq!(std::fs::read(dir.join(&kept[0])).expect("read"), bytes);
        assert!(Progress::load(&store, key()).is_ok());
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn several_backups_are_kept() {
    let dir = temp_dir("backups");
    let store = FileStore::new(dir.join("progress.json"));
    let mut p = Progress::new(key());
    let mut versions = Vec::new();
    for page in 0..5 {
        p.record_open("quarter-car", page);
        p.flush(&store).expect("save");
        versions.push(std::fs::read_to_string(&store.path).expect("read"));
    }
    // .bak.1 is the version before the last, .bak.3 three before
    for n in 1..=suspension_lab::progress::BACKUPS {
        let b = std::fs::read_to_string(store.backup_path(n)).expect("backup");
        assert_eq!(b, versions[versions.len() - 1 - n], "bak.{n}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[cfg(unix)]
#[test]
fn a_planted_symlink_is_not_followed() {
    let dir = temp_dir("symlink");
    let victim = dir.join("victim.txt");
    std::fs::write(&victim, "keep me").expect("write");
    let store = FileStore::new(dir.join("progress.json"));
    // links at the temporary file's prefix and at the lock file
    std::os::unix::fs::symlink(&victim, dir.join(".progress.json.tmp-1-2")).expect("link");
    let lock_link = dir.join("progress.json.lock");
    std::os::unix::fs::symlink(&victim, &lock_link).expect("link");
    let e = sample(key())
        .flush(&store)
        .expect_err("a linked lock file is refused");
    assert!(e.to_string().contains("lock"), "{e}");
    std::fs::remove_file(&lock_link).expect("rm");
    sample(key()).flush(&store).expect("save");
    assert_eq!(std::fs::read_to_string(&victim).expect("read"), "keep me");
    assert!(std::fs::symlink_metadata(dir.join(".progress.json.tmp-1-2")).is_err());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn two_sessions_on_one_file_merge_event_by_event() {
    let dir = temp_dir("merge");
    let store = FileStore::new(dir.join("progress.json"));
    // a tmux-held session and an SSH reconnect, both loaded before either writes
    let mut a = Progress::load(&store, key()).expect("load");
    let mut b = Progress::load(&store, key()).expect("load");
    b.record_reveal("quarter-car", "bounce-frequency");
    b.record_open("numerical-methods", 1);
    std::thread::sleep(std::time::Duration::from_millis(5));
    a.record_answer("quarter-car", "bounce-frequency", "1.2", true, "correct");
    a.record_open("half-car", 2);
    a.flush(&store).expect("a saves");
    b.flush(&store).expect("b saves");
    let merged = Progress::load(&store, key()).expect("load");
    assert_eq!(merged.events().len(), 4);
    let q = &merged.lessons["quarter-car"].questions["bounce-frequency"];
    assert!(q.revealed, "the reveal in one session survives");
    assert!(
        !q.correct && q.correct_after_reveal,
        "an answer after the reveal earns nothing"
    );
    assert!(
        merged.lessons.contains_key("numerical-methods") && merged.lessons.contains_key("half-car")
    );
    // and each session sees the other's events after its save
    assert_eq!(b.lessons, merged.lessons);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn concurrent_writers_lose_no_event() {
    let dir = temp_dir("threads");
    let path = dir.join("progress.json");
    let threads: Vec<_> = (0..4)
        .map(|t| {
            let store = FileStore::new(path.clone());
            std::thread::spawn(move || {
                let mut p = Progress::new(key());
                for i in 0..10 {
                    p.record_answer("l", &format!("q{t}"), &i.to_string(), false, "too_low");
                    p.flush(&store).expect("save");
                }
            })
        })
        .collect();
    for t in threads {
        t.join().expect("thread");
    }
    let p = Progress::load(&FileStore::new(path), key()).expect("load");
    assert_eq!(p.events().len(), 40);
    for t in 0..4 {
        assert_eq!(p.lessons["l"].questions[&format!("q{t}")].attempts, 10);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_version_1_file_is_migrated_not_dropped() {
    let dir = temp_dir("v1");
    let store = FileStore::new(dir.join("progress.json"));
    let v1 = r#"{
  "format_version": 1,
  "lessons": {
    "quarter-car": {"step": 3, "completed": false, "questions": {
      "bounce-frequency": {"attempts": 2, "correct": true, "hints_used": 1, "answered_at": "2026-11-01T09:00:00Z"}}},
    "numerical-methods": {"step": 0, "completed": true, "questions": {}}
  }
}"#;
    std::fs::write(&store.path, v1).expect("write");
    let p = Progress::load(&store, key()).expect("a version-1 file reads");
    let q = &p.lessons["quarter-car"].questions["bounce-frequency"];
    assert_eq!((q.attempts, q.correct, q.hints_used), (2, true, 1));
    assert_eq!(p.lessons["quarter-car"].step, 3);
    assert!(p.lessons["numerical-methods"].completed);
    assert_eq!(
        std::fs::read_to_string(&store.path).expect("read"),
        v1,
        "reading changes nothing"
    );
    // the first write migrates the file and keeps the original
    let mut p = p;
    p.record_open("half-car", 1);
    p.flush(&store).expect("save");
    assert_eq!(
        std::fs::read_to_string(dir.join("progress.json.v1")).expect("kept"),
        v1
    );
    let text = std::fs::read_to_string(&store.path).expect("read");
    assert!(
        text.starts_with("{\"format_version\":2,"),
        "compact: {text}"
    );
    let again = Progress::load(&store, key()).expect("load");
    assert_eq!(
        again.lessons["quarter-car"].questions["bounce-frequency"].attempts,
        2
    );
    assert!(again.lessons.contains_key("half-car"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn two_packs_and_two_students_never_mix() {
    let dir = temp_dir("mix");
    let store = FileStore::new(dir.join("progress.json"));
    let mut a = Progress::new(Key::new("alice", "pack-a", "1"));
    a.record_answer("intro", "q", "1", true, "correct");
    a.flush(&store).expect("save");
    let mut b = Progress::new(Key::new("alice", "pack-b", "1"));
    b.record_answer("intro", "q", "9", false, "too_high");
    b.flush(&store).expect("save");
    let mut c = Progress::new(Key::new("bob", "pack-a", "1"));
    c.record_reveal("intro", "q");
    c.flush(&store).expect("save");
    let a = Progress::load(&store, Key::new("alice", "pack-a", "1")).expect("load");
    assert!(a.lessons["intro"].questions["q"].correct);
    assert!(!a.lessons["intro"].questions["q"].revealed);
    let b = Progress::load(&store, Key::new("alice", "pack-b", "1")).expect("load");
    assert!(!b.lessons["intro"].questions["q"].correct);
    assert_eq!(store.keys().expect("keys").len(), 3);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_newer_file_is_refused_not_overwritten() {
    let dir = temp_dir("newer");
    let store = FileStore::new(dir.join("progress.json"));
    let text = "{\"format_version\": 9, \"records\": []}\n";
    std::fs::write(&store.path, text).expect("write");
    let e = store.load(&key()).expect_err("newer");
    assert!(e.to_string().contains("format_version 9"), "{e}");
    assert!(sample(key()).flush(&store).is_err());
    assert_eq!(std::fs::read_to_string(&store.path).expect("read"), text);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_design_pass_is_recorded_with_its_values() {
    let store = suspension_lab::progress::MemoryStore::default();
    let mut p = Progress::new(key());
    let values: BTreeMap<String, f64> = [("c".to_string(), 2500.0), ("k".to_string(), 20000.0)]
        .into_iter()
        .collect();
    p.record_design_passed("lqr", "design-comfort", values.clone());
    p.flush(&store).expect("save");
    let back = Progress::load(&store, key()).expect("load");
    let q = &back.lessons["lqr"].questions["design-comfort"];
    assert!(q.correct);
    assert_eq!(q.design.as_ref(), Some(&values));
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
        format!("format_version = 1\nid = \"r\"\nversion = \"2026.1\"\ntitle = \"R\"\nlessons = [{order}]\n")
    };
    std::fs::write(
        dir.join("pack.toml"),
        manifest("\"01-one-dof.md\", \"02-add-a-wheel.md\""),
    )
    .expect("write");
    let pack = Pack::load(&dir).expect("loads");
    assert_eq!(pack.progress_key("alice"), Key::new("alice", "r", "2026.1"));
    let first = &pack.lessons[0];
    let q = first.questions().next().expect("a question");
    let mut p = Progress::new(pack.progress_key("alice"));
    p.record_answer(&first.id, &q.id, "1", true, "correct");
    let (lesson_id, question_id) = (first.id.clone(), q.id.clone());
    let store = FileStore::new(dir.join("progress.json"));
    p.flush(&store).expect("save");
    // the instructor swaps the lessons
    std::fs::write(
        dir.join("pack.toml"),
        manifest("\"02-add-a-wheel.md\", \"01-one-dof.md\""),
    )
    .expect("write");
    let pack = Pack::load(&dir).expect("loads");
    assert_ne!(pack.lessons[0].id, lesson_id, "the order changed");
    let p = Progress::load(&store, pack.progress_key("alice")).expect("load");
    let moved = pack.lesson(&lesson_id).expect("same id");
    assert!(moved.questions().any(|q| q.id == question_id));
    assert!(p.lessons[&lesson_id].questions[&question_id].correct);
    assert!(!p.lessons.contains_key(&pack.lessons[0].id));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_broken_pack_toml_records_under_the_directory_name_marked() {
    let dir = temp_dir("broken-key").join("thermo-week3");
    std::fs::create_dir_all(&dir).expect("dir");
    std::fs::write(dir.join("pack.toml"), "format_version = 1\nid = [\n").expect("write");
    let (pack, _) = suspension_lab::lesson::Pack::load_with_diagnostics(&dir);
    assert_eq!(
        pack.progress_key("alice"),
        Key::new(
            "alice",
            "thermo-week3",
            suspension_lab::progress::BROKEN_PACK_VERSION
        )
    );
}

#[test]
fn progress_command_shows_resets_and_exports() {
    let dir = temp_dir("cli");
    let file = dir.join("p.json");
    let builtin = suspension_lab::lesson::Pack::builtin().expect("builtin");
    sample(builtin.progress_key("alice"))
        .flush(&FileStore::new(file.clone()))
        .expect("save");
    let exe = env!("CARGO_BIN_EXE_suspension-lab");
    let run = |args: &[&str], user: &str| {
        let o = std::process::Command::new(exe)
            .args(args)
            .arg("--progress")
            .arg(&file)
            .env("USER", user)
            .env_remove("LOGNAME")
            .output()
            .expect("runs");
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stdout).into_owned(),
        )
    };
    // the login name is the default student
    let (code, table) = run(&["progress"], "alice");
    assert_eq!(code, Some(0), "{table}");
    assert!(table.contains("progress of alice"), "{table}");
    assert!(
        table
            .lines()
            .any(|l| l.contains("quarter-car") && l.contains("4/9") && l.contains("1/6")),
        "{table}"
    );
    // --student picks another record
    let (_, json) = run(&["progress", "--json", "--student", "bob"], "alice");
    let v: serde_json::Value = serde_json::from_str(&json).expect("json");
    assert_eq!(v["student"], "bob");
    assert!(v["lessons"].as_object().is_some_and(|m| m.is_empty()));
    let (_, json) = run(&["progress", "--json"], "alice");
    let v: serde_json::Value = serde_json::from_str(&json).expect("json");
    assert_eq!(v["pack"], "suspension-basics");
    assert_eq!(
        v["lessons"]["quarter-car"]["questions"]["bounce-frequency"]["attempts"],
        2
    );
    let before = std::fs::read(&file).expect("read");
    run(&["progress", "--json"], "alice");
    assert_eq!(
        std::fs::read(&file).expect("read"),
        before,
        "showing is read-only"
    );
    let (code, _) = run(&["progress", "reset", "quarter-car"], "alice");
    assert_eq!(code, Some(0));
    let (_, json) = run(&["progress", "--json"], "alice");
    let v: serde_json::Value = serde_json::from_str(&json).expect("json");
    assert!(
        v["lessons"].get("quarter-car").is_none()
            && v["lessons"].get("numerical-methods").is_some()
    );
    let _ = std::fs::remove_dir_all(&dir);
}
