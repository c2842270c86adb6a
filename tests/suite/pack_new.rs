//! `suspension-lab pack new DIR`: a pack (pack.toml, one lesson with a chart and a question,
//! a model) that passes `check`, also with its commented-out variants turned on.

use std::path::PathBuf;

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "suspension-lab-packnew-{tag}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&d);
    d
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
fn a_new_pack_passes_check_and_has_a_chart_a_question_and_a_model() {
    let dir = temp_dir("fresh").join("Thermo Week 3");
    let d = dir.to_str().expect("path");
    let (code, out, err) = run(&["pack", "new", d]);
    assert_eq!(code, Some(0), "{out}{err}");
    assert!(out.contains("created the pack 'thermo-week-3'"), "{out}");
    let (code, out, _) = run(&["check", d]);
    assert_eq!(code, Some(0), "{out}");
    assert!(out.ends_with("1 lesson, 0 errors, 0 warnings\n"), "{out}");
    let pack = suspension_lab::lesson::Pack::load_strict(&dir).expect("loads");
    assert_eq!(pack.id, "thermo-week-3");
    assert!(pack.catalog.get("one-dof").is_some());
    let lesson = &pack.lessons[0];
    assert_eq!(lesson.questions().count(), 1);
    assert!(lesson
        .steps
        .iter()
        .flat_map(|s| &s.blocks)
        .any(|b| matches!(
            b,
            suspension_lab::lesson::Block::Directive(d)
                if matches!(d.kind, suspension_lab::lesson::DirectiveKind::Chart(_))
        )));
    // its variants, once uncommented, pass too
    let toml = std::fs::read_to_string(dir.join("pack.toml")).expect("read");
    let on = toml
        .replace("# [variants]", "[variants]")
        .replace("# salt", "salt")
        .replace("# parameters", "parameters");
    std::fs::write(dir.join("pack.toml"), on).expect("write");
    let (code, out, _) = run(&["check", d]);
    assert_eq!(code, Some(0), "{out}");
    assert!(out.contains("variants: all 11 variants checked"), "{out}");
    // a directory with files is never overwritten
    let (code, _, err) = run(&["pack", "new", d]);
    assert_eq!(code, Some(1));
    assert!(err.contains("is not empty"), "{err}");
    let _ = std::fs::remove_dir_all(dir.parent().expect("parent"));
}
