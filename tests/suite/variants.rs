//! Per-student variants: declared in pack.toml, seeded by the student id and the salt,
//! applied to the models so every answer, slider default and computed value in the prose is
//! the variant's; `check` validates them; the gradebook records each student's variant.

use std::path::PathBuf;
use suspension_lab::lesson::{Block, DirectiveKind, Pack};

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "suspension-lab-variants-{tag}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

fn pack_dir(tag: &str) -> PathBuf {
    let dir = temp_dir(tag);
    std::fs::write(
        dir.join("pack.toml"),
        r#"format_version = 1
id = "varied"
version = "1"
title = "Varied"
lessons = ["lesson.md"]

[variants]
salt = "spring-2027"
parameters = [
  { name = "ms", min = 250, max = 350, step = 10 },
  { name = "k", model = "quarter-car", min = 15000, max = 20000, step = 500 },
]
"#,
    )
    .expect("write");
    std::fs::write(
        dir.join("lesson.md"),
        r#"+++
id = "mass"
title = "Mass"
model = "quarter-car"
+++

# Your car

Your car's body mass is {{ ms }} kg.

```chart
kind = "simulate"
title = "Step"
road = ["step:height=0.05"]
outputs = ["body"]
sliders = ["ms", "c"]
```

```question
id = "mass"
prompt = "Your body mass, kg?"
answer = "ms"
unit = "kg"
```

```question
id = "static"
prompt = "Static spring force of your car's body, N (g = 9.81)?"
answer = "9.81*ms"
unit = "N"
```
"#,
    )
    .expect("write");
    dir
}

#[test]
fn every_answer_and_default_is_the_students_variant() {
    let dir = pack_dir("exact");
    let pack = Pack::load_strict(&dir).expect("loads");
    let v = pack.variant_for("alice");
    let ms = v["ms"];
    assert!((250.0..=350.0).contains(&ms));
    let (mine, v2) = pack.for_student("alice");
    assert_eq!(v, v2);
    let lesson = &mine.lessons[0];
    let qs: Vec<_> = lesson.questions().collect();
    // the answer is the variant's value exactly, and a quantity computed from it too
    assert_eq!(qs[0].answer_value().expect("answer"), ms);
    assert_eq!(qs[1].answer_value().expect("answer"), 9.81 * ms);
    // the slider starts at it
    let slider_value = lesson.steps[0]
        .blocks
        .iter()
        .find_map(|b| match b {
            Block::Directive(d) => match &d.kind {
                DirectiveKind::Chart(c) => c.sliders.first().map(|s| s.value),
                _ => None,
            },
            _ => None,
        })
        .expect("a slider");
    assert_eq!(slider_value, ms);
    // and the prose says it
    let prose: String = lesson.steps[0].computed_markdown().concat();
    assert!(
        prose.contains(&format!("{} kg", suspension_lab::fmt_sig(ms, 4))),
        "{prose}"
    );
    // the pack's own values are untouched
    assert_eq!(
        pack.lessons[0]
            .questions()
            .next()
            .expect("q")
            .answer_value()
            .expect("a"),
        290.0
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn neighbours_get_different_numbers() {
    let dir = pack_dir("neighbours");
    let pack = Pack::load_strict(&dir).expect("loads");
    let distinct: std::collections::BTreeSet<String> = (0..60)
        .map(|i| format!("{:?}", pack.variant_for(&format!("s{i:02}"))))
        .collect();
    // 121 variants for 60 students: most are distinct (all equal would be a broken seed)
    assert!(distinct.len() >= 30, "{}", distinct.len());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn check_validates_the_variants_and_says_which() {
    let dir = pack_dir("check");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_suspension-lab"))
        .arg("check")
        .arg(&dir)
        .output()
        .expect("runs");
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{out}");
    // 11 × 11 = 121 variants, over the default cap of 64: corners and a seeded sample
    assert!(
        out.contains("variants: 64 of 121 variants checked: the 4 corners"),
        "{out}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_variant_range_outside_the_parameter_bounds_is_an_error() {
    let dir = pack_dir("bounds");
    let toml = std::fs::read_to_string(dir.join("pack.toml")).expect("read");
    std::fs::write(
        dir.join("pack.toml"),
        toml.replace("max = 350", "max = 900"),
    )
    .expect("write");
    let report = suspension_lab::lesson::check_dir(&dir);
    assert!(
        report
            .diagnostics
            .iter()
            .any(|d| d.message.contains("outside its bounds 100 .. 600")),
        "{:?}",
        report.diagnostics
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_gradebook_records_each_students_variant() {
    use suspension_lab::progress::{FileStore, Progress};
    let dir = pack_dir("grades");
    let pack = Pack::load_strict(&dir).expect("loads");
    let subs = dir.join("subs");
    for s in ["ann", "ben"] {
        let (_, v) = pack.for_student(s);
        let mut p = Progress::new(pack.progress_key(s));
        p.record_variant(v);
        p.record_answer("mass", "mass", "300", false, "too_high");
        p.flush(&FileStore::new(subs.join(format!("{s}.json"))))
            .expect("save");
    }
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_suspension-lab"))
        .args(["grades", "--json", "--pack"])
        .arg(&dir)
        .arg(&subs)
        .output()
        .expect("runs");
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    for r in v["rows"].as_array().expect("rows") {
        let s = r["student"].as_str().expect("student");
        let want = pack.variant_for(s);
        assert_eq!(r["variant"]["ms"].as_f64(), Some(want["ms"]), "{r}");
        assert_eq!(
            r["variant"]["quarter-car.k"].as_f64(),
            Some(want["quarter-car.k"])
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
