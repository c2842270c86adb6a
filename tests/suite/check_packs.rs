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
fixture!(
    a_variant_that_makes_a_question_unanswerable,
    "variant-unanswerable"
);
