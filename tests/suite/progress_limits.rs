//! The local progress file at its size limit (issue 20, item 12): the writer never writes what
//! the reader refuses. A compact log just under the 4 MiB the reader accepts, written as
//! earlier builds wrote it (22 000-odd events), survives `progress reset`: the file is
//! rewritten compact and, past 3 MiB, each record's log becomes one checkpoint, so `progress`
//! and `grades` still read it and the credit is the one the events were made to give. Before,
//! the reset rewrote it pretty-printed (5.6 MB), and the next read refused it.
//!
//! Also: backups are kept by time, not only by save (item 16).

use std::path::{Path, PathBuf};
use suspension_lab::files::MAX_FILE_BYTES;
use suspension_lab::progress::{Event, EventKind, FileStore, Key, Progress, ProgressStore};

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "suspension-lab-progress-limits-{tag}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// What question `n` of the generated log adds up to, by construction.
#[derive(Debug, Clone, PartialEq)]
struct Expected {
    lesson: String,
    question: String,
    attempts: u32,
    hints: u32,
    revealed: bool,
    correct: bool,
    first_correct_at: Option<String>,
}

/// The time of event `i`: one a second from 2026-03-01T08:00:00Z (1772352000 Unix seconds).
fn at(i: u64) -> String {
    suspension_lab::progress::rfc3339_ms(1_772_352_000 + i, 0)
}

/// A log of questions q0, q1, ... in lessons l0..l9 (question n in lesson n % 10), one session
/// per question, until the compact file reaches `bytes`. Question n: `2 + n % 5` wrong answers
/// (a 60-character value each), `n % 4` hints (indices 1..), then
/// - n % 3 == 0: right, then revealed (credit);
/// - n % 3 == 1: revealed, then right (no credit);
/// - n % 3 == 2: never right.
fn big_log(bytes: usize) -> (Vec<Event>, Vec<Expected>) {
    let mut events = Vec::new();
    let mut expected = Vec::new();
    let mut size = 0usize;
    let mut t = 0u64;
    let wrong = "9".repeat(60);
    for n in 0.. {
        if size >= bytes {
            break;
        }
        let (lesson, question) = (format!("l{}", n % 10), format!("q{n}"));
        let session = format!("s{n:05}");
        let mut seq = 0u64;
        let mut push = |kind: EventKind, t: &mut u64| {
            let e = Event {
                at: at(*t),
                session: session.clone(),
                seq,
                kind,
            };
            *t += 1;
            seq += 1;
            size += serde_json::to_string(&e).expect("encode").len() + 1;
            events.push(e);
        };
        let answer = |correct: bool| EventKind::Answered {
            lesson: lesson.clone(),
            question: question.clone(),
            value: if correct {
                format!("{n}.5")
            } else {
                wrong.clone()
            },
            correct,
            grade: if correct { "correct" } else { "too_high" }.into(),
        };
        let reveal = EventKind::Revealed {
            lesson: lesson.clone(),
            question: question.clone(),
        };
        let wrongs = 2 + n % 5;
        for _ in 0..wrongs {
            push(answer(false), &mut t);
        }
        for index in 1..=n % 4 {
            let hint = EventKind::Hint {
                lesson: lesson.clone(),
                question: question.clone(),
                index,
            };
            push(hint, &mut t);
        }
        let mut first_correct_at = None;
        match n % 3 {
            0 => {
                first_correct_at = Some(at(t));
                push(answer(true), &mut t);
                push(reveal, &mut t);
            }
            1 => {
                push(reveal, &mut t);
                first_correct_at = Some(at(t));
                push(answer(true), &mut t);
            }
            _ => {}
        }
        expected.push(Expected {
            lesson,
            question,
            attempts: wrongs + u32::from(n % 3 != 2),
            hints: n % 4,
            revealed: n % 3 != 2,
            correct: n % 3 == 0,
            first_correct_at,
        });
    }
    (events, expected)
}

/// A version-2 file holding `key`'s log, compact, as earlier builds read it.
fn write_file(path: &Path, key: &Key, events: &[Event]) {
    let v = serde_json::json!({
        "format_version": 2,
        "records": [{"student": key.student, "pack": key.pack, "version": key.version, "events": events}],
    });
    std::fs::write(path, serde_json::to_string(&v).expect("encode") + "\n").expect("write");
}

/// Every question of `expected` in lesson != `skip`, against the log of `key` in `store`.
fn check_credit(store: &FileStore, key: &Key, expected: &[Expected], skip: &str) {
    let p = Progress::load(store, key.clone()).expect("the reader accepts the file");
    let mut checked = 0;
    for x in expected.iter().filter(|x| x.lesson != skip) {
        let q = &p.lessons[&x.lesson].questions[&x.question];
        let got = Expected {
            lesson: x.lesson.clone(),
            question: x.question.clone(),
            attempts: q.attempts,
            hints: q.hints_used,
            revealed: q.revealed,
            correct: q.correct,
            first_correct_at: q.first_correct_at.clone(),
        };
        assert_eq!(&got, x);
        assert_eq!(q.correct_after_reveal, x.question_number() % 3 == 1);
        checked += 1;
    }
    assert!(checked > 1000, "{checked} questions checked");
}

impl Expected {
    fn question_number(&self) -> usize {
        self.question[1..].parse().expect("qN")
    }
}

#[test]
fn progress_reset_on_a_log_at_the_limit_keeps_the_file_readable_and_the_credit() {
    let dir = temp_dir("reset");
    let file = dir.join("progress.json");
    let pack = suspension_lab::lesson::Pack::builtin().expect("builtin");
    let key = pack.progress_key("alice");
    // just under the reader's limit: 4 MiB less 100 KB
    let (events, expected) = big_log(MAX_FILE_BYTES as usize - 100_000);
    write_file(&file, &key, &events);
    let before = std::fs::metadata(&file).expect("meta").len();
    assert!(
        before < MAX_FILE_BYTES && before > 3 * 1024 * 1024,
        "{before}"
    );
    assert!(events.len() > 20_000, "{} events", events.len());
    let store = FileStore::new(file.clone());
    check_credit(&store, &key, &expected, "");

    let exe = env!("CARGO_BIN_EXE_suspension-lab");
    let run = |args: &[&str]| {
        let o = std::process::Command::new(exe)
            .args(args)
            .args(["--student", "alice", "--progress"])
            .arg(&file)
            .output()
            .expect("runs");
        let text =
            String::from_utf8_lossy(&o.stdout).into_owned() + &String::from_utf8_lossy(&o.stderr);
        (o.status.code(), text)
    };
    let (code, text) = run(&["progress", "reset", "l3"]);
    assert_eq!(code, Some(0), "{text}");
    let after = std::fs::metadata(&file).expect("meta").len();
    assert!(
        after < 3 * 1024 * 1024,
        "compacted: {before} -> {after} bytes"
    );
    // the reader accepts it: `progress` shows it, `grades` grades it
    let (code, text) = run(&["progress"]);
    assert_eq!(code, Some(0), "{text}");
    assert!(text.contains("l0 (not in this pack)"), "{text}");
    let names: Vec<String> = std::fs::read_dir(&dir)
        .expect("dir")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    assert!(!names.iter().any(|n| n.contains("unreadable")), "{names:?}");
    // every question but those of the lesson reset: the credit the log was made to give
    check_credit(&store, &key, &expected, "l3");
    let p = Progress::load(&store, key.clone()).expect("load");
    assert!(!p.lessons.contains_key("l3"), "l3 was reset");
    // the first right answer keeps its typed value (to judge it again)
    assert_eq!(p.lessons["l0"].questions["q0"].values, ["0.5"]);
    let o = std::process::Command::new(exe)
        .args(["grades", "--csv"])
        .arg(&file)
        .output()
        .expect("runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = String::from_utf8_lossy(&o.stdout);
    // q0 (lesson l0): 2 wrong + 1 right, no hint, right then revealed: credit
    assert!(
        csv.lines()
            .any(|l| l.contains(",l0,q0,yes,3,0,yes,2026-03-01T08:00:02.000Z,")),
        "{}",
        csv.lines().take(5).collect::<Vec<_>>().join("\n")
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_lab_that_holds_the_old_events_merges_with_the_compacted_file_counting_each_once() {
    let dir = temp_dir("merge");
    let file = dir.join("progress.json");
    let key = Key::new("bob", "class", "1");
    let (events, expected) = big_log(MAX_FILE_BYTES as usize - 100_000);
    write_file(&file, &key, &events);
    let store = FileStore::new(file.clone());
    // a lab opened on the big file: it keeps every event in memory
    let mut lab = Progress::load(&store, key.clone()).expect("load");
    assert_eq!(lab.events().len(), events.len());
    // another session writes one answer: the file passes 3 MiB and is compacted
    let mut other = Progress::load(&store, key.clone()).expect("load");
    other.record_answer("l0", "q0", "1", false, "too_high");
    other.flush(&store).expect("save");
    let text = std::fs::read_to_string(&file).expect("read");
    assert!(text.contains("\"event\":\"checkpoint\""));
    assert!(
        text.starts_with("{\"format_version\":3,"),
        "{}",
        &text[..40]
    );
    // the first lab answers q1 once more and saves: merging its memory with the compacted
    // file counts the old events once and both new answers
    lab.record_answer("l1", "q1", "1", false, "too_high");
    lab.flush(&store).expect("save");
    let q0 = &expected[0];
    assert_eq!(lab.lessons["l0"].questions["q0"].attempts, q0.attempts + 1);
    assert_eq!(
        lab.lessons["l1"].questions["q1"].attempts,
        expected[1].attempts + 1
    );
    let back = Progress::load(&store, key.clone()).expect("load");
    assert_eq!(back.lessons, lab.lessons);
    assert_eq!(
        back.lessons["l2"].questions["q2"].attempts,
        expected[2].attempts
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_file_too_large_even_compacted_is_not_written() {
    let dir = temp_dir("toolarge");
    let file = dir.join("progress.json");
    // 3.9 MB of one-event records (a checkpoint of one event is no smaller)
    let mut records = Vec::new();
    let mut size = 0usize;
    let mut i = 0u64;
    while size < 3_900_000 {
        let e = Event {
            at: at(i),
            session: format!("s{i}"),
            seq: 0,
            kind: EventKind::Completed {
                lesson: "l".repeat(200),
            },
        };
        let r = serde_json::json!({"student": format!("st{i}"), "pack": "p", "version": "1", "events": [e]});
        size += r.to_string().len() + 1;
        records.push(r);
        i += 1;
    }
    let doc = serde_json::json!({"format_version": 2, "records": records}).to_string() + "\n";
    std::fs::write(&file, &doc).expect("write");
    let store = FileStore::new(file.clone());
    // a right answer of 400 KB: kept by a checkpoint (its typed value), so no room
    let mut p = Progress::new(Key::new("new", "p", "1"));
    p.record_answer("l", "q", &"1".repeat(400_000), true, "correct");
    let e = p.flush(&store).expect_err("too large");
    assert!(e.to_string().contains("nothing was written"), "{e}");
    assert_eq!(
        std::fs::read_to_string(&file).expect("read"),
        doc,
        "unchanged"
    );
    assert!(store.keys().expect("still readable").len() as u64 == i);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn backups_are_kept_by_the_hour_as_well_as_by_the_save() {
    let dir = temp_dir("hourly");
    let store = FileStore::new(dir.join("progress.json"));
    let mut p = Progress::new(Key::new("a", "p", "1"));
    p.record_open("l", 0);
    p.flush(&store).expect("save");
    let first = std::fs::read_to_string(&store.path).expect("read");
    for page in 1..6 {
        p.record_open("l", page);
        p.flush(&store).expect("save");
    }
    // five saves later the last three are .bak.1..3, and the hour's backup (the first, if
    // the hour turned meanwhile) is still the file as it was before the hour's first
    // overwrite: the first save. Before, only the last three saves were kept.
    let mut hourly: Vec<String> = std::fs::read_dir(&dir)
        .expect("dir")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("progress.json.bak.hour-"))
        .collect();
    hourly.sort();
    assert!(matches!(hourly.len(), 1 | 2), "{hourly:?}");
    let kept = std::fs::read_to_string(dir.join(&hourly[0])).expect("read");
    assert_eq!(kept, first);
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .expect("time")
        .as_secs();
    assert!(store.hourly_backup_path(now).exists());
    assert!(store.backup_path(3).exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_log_an_earlier_build_wrote_past_the_limit_is_recovered_by_the_next_write() {
    let dir = temp_dir("recover");
    let file = dir.join("progress.json");
    let key = Key::new("carol", "class", "1");
    // what an earlier build's `progress reset` wrote: the log pretty-printed, past 4 MiB
    let (events, expected) = big_log(MAX_FILE_BYTES as usize - 100_000);
    let v = serde_json::json!({
        "format_version": 2,
        "records": [{"student": key.student, "pack": key.pack, "version": key.version, "events": events}],
    });
    let pretty = serde_json::to_string_pretty(&v).expect("encode") + "\n";
    assert!(
        pretty.len() as u64 > MAX_FILE_BYTES,
        "{} bytes",
        pretty.len()
    );
    std::fs::write(&file, &pretty).expect("write");
    let store = FileStore::new(file.clone());
    // the reader refuses it, and leaves it as it is
    assert!(Progress::load(&store, key.clone()).is_err());
    // the next write keeps the original aside and writes its records back, compacted
    let mut p = Progress::new(key.clone());
    p.record_answer("l0", "q0", "1", false, "too_high");
    p.flush(&store).expect("save");
    let kept: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("dir")
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.to_string_lossy().contains(".unreadable-"))
        .collect();
    assert_eq!(kept.len(), 1, "{kept:?}");
    assert_eq!(std::fs::read_to_string(&kept[0]).expect("read"), pretty);
    assert!(std::fs::metadata(&file).expect("meta").len() < 3 * 1024 * 1024);
    let back = Progress::load(&store, key.clone()).expect("readable again");
    assert_eq!(
        back.lessons["l0"].questions["q0"].attempts,
        expected[0].attempts + 1
    );
    check_credit(&store, &key, &expected[1..], "l0");
    let _ = std::fs::remove_dir_all(&dir);
}
