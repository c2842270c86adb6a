//! One fixture pack per mistake class an instructor makes (tests/packs/NAME/), with the exact
//! `check` output as a snapshot: what it catches, where (the faulty key's line), and only the
//! root cause.

use std::path::Path;

fn check_output(name: &str) -> (String, i32) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = root.join("tests/packs").join(name);
    let report = suspension_lab::lesson::check_dir(&dir);
    let prefix = format!("{}/", root.display());
    let mut text = String::new();
    for d in &report.diagnostics {
        text.push_str(&d.to_string().replace(&prefix, ""));
        text.push('\n');
    }
    if let Some(v) = &report.variants {
        text.push_str(&format!("variants: {v}\n"));
    }
    text.push_str(&report.summary());
    (text, report.exit_code())
}

macro_rules! fixture {
    ($test:ident, $name:literal) => {
        #[test]
        fn $test() {
            let (text, code) = check_output($name);
            assert_eq!(code, 1, "{text}");
            insta::assert_snapshot!($name, text);
        }
    };
}

fixture!(near_miss_fence_names, "near-miss-fence");
fixture!(answers_of_zero_under_a_relative_tolerance, "zero-answer");
fixture!(units_that_do_not_match_the_answer, "unit-mismatch");
fixture!(a_broken_model_is_reported_once, "broken-model");
fixture!(an_unclosed_fence_at_its_own_line, "unclosed-fence");
fixture!(errors_at_the_faulty_key, "bad-keys");
fixture!(answers_and_numbers_over_the_work_limit, "expensive-answer");
fixture!(
    a_variant_that_makes_a_question_unanswerable,
    "variant-unanswerable"
);

/// `check --answers`: every question with its answer, tolerance and unit, for the pack's
/// values and each variant checked (here all 15), then the check.
#[test]
fn check_answers_lists_every_question_for_each_variant() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/packs/variant-unanswerable");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_suspension-lab"))
        .arg("check")
        .arg(&dir)
        .arg("--answers")
        .output()
        .expect("runs");
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(1), "the check still fails: {out}");
    let rows: Vec<&str> = out.lines().filter(|l| l.contains(" settle ")).collect();
    assert_eq!(rows.len(), (1 + 15) * 2, "{out}");
    assert!(rows[0].starts_with("(pack values)"), "{out}");
    assert!(out
        .lines()
        .any(|l| l.starts_with("c=2000, ms=350") && l.contains("mode_freq(1)")));
    assert!(out.contains("does not evaluate: settling_time()"), "{out}");
    assert!(
        out.trim_end().ends_with("1 lesson, 1 error, 0 warnings"),
        "{out}"
    );
}

#[test]
fn check_answers_of_the_example_pack() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/pack");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_suspension-lab"))
        .arg("check")
        .arg(&dir)
        .arg("--answers")
        .output()
        .expect("runs");
    assert_eq!(o.status.code(), Some(0));
    // a diagnostic names its file from the pack's absolute path: the snapshot keeps it relative
    let prefix = format!("{}/", env!("CARGO_MANIFEST_DIR"));
    let out = String::from_utf8_lossy(&o.stdout).replace(&prefix, "");
    insta::assert_snapshot!("example_pack_answers", out);
}
