//! One test per invalid model fixture (tests/invalid_models/*.toml): each file states the
//! substring its message must contain (`# expect:`) and the offending position (`# at:`).

use std::path::Path;
use std::process::Command;
use suspension_lab::model::Model;

fn header(text: &str, key: &str) -> String {
    text.lines()
        .find_map(|l| l.strip_prefix(&format!("# {key}: ")))
        .unwrap_or_else(|| panic!("fixture lacks '# {key}:'"))
        .trim()
        .to_string()
}

#[test]
fn every_fixture_gives_its_message_at_its_position() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/invalid_models");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        n += 1;
        let text = std::fs::read_to_string(&path).unwrap();
        let (expect, at) = (header(&text, "expect"), header(&text, "at"));
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        let err = Model::parse(&text, &name).expect_err(&name);
        let first = &err.0[0];
        assert!(
            first.message.contains(&expect),
            "{name}: '{}' lacks '{expect}'",
            first.message
        );
        assert_eq!(
            format!("{}:{}", first.line, first.col),
            at,
            "{name}: {}",
            first
        );
        assert_eq!(err.0.len(), 1, "{name}: one mistake, one message: {err}");
    }
    assert!(n >= 38, "only {n} fixtures");
}

#[test]
fn the_binary_reports_file_line_col_and_exits_non_zero() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/invalid_models");
    for name in [
        "negative_mass.toml",
        "syntax_error.toml",
        "not_connected.toml",
        "unknown_top_level_key.toml",
    ] {
        let path = dir.join(name);
        let out = Command::new(env!("CARGO_BIN_EXE_suspension-lab"))
            .args(["modes", path.to_str().unwrap()])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(1), "{name}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        let at = header(&std::fs::read_to_string(&path).unwrap(), "at");
        assert!(
            stderr.contains(&format!("{}:{at}: ", path.display())),
            "{name}: {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{name}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{name}: one line: {stderr}");
    }
}

#[test]
fn bad_overrides_are_clear_errors() {
    let run = |args: &[&str]| {
        let out = Command::new(env!("CARGO_BIN_EXE_suspension-lab"))
            .args(args)
            .output()
            .unwrap();
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stderr).to_string(),
        )
    };
    let (code, err) = run(&["modes", "quarter-car", "--set", "ms=-5"]);
    assert_eq!(code, Some(1));
    assert!(err.contains("mass of body 'body' is -5"), "{err}");
    let (code, err) = run(&["modes", "quarter-car", "--set", "cc=5"]);
    assert_eq!(code, Some(1));
    assert!(err.contains("did you mean 'c'"), "{err}");
    let (code, err) = run(&["simulate", "quarter-car", "--road", "step:hieght=1"]);
    assert_eq!(code, Some(1));
    assert!(err.contains("did you mean 'height'"), "{err}");
    let (code, err) = run(&["simulate", "quarter-car", "--output", "bdy"]);
    assert_eq!(code, Some(1));
    assert!(err.contains("did you mean 'body'"), "{err}");
    let (code, err) = run(&["modes", "quater-car"]);
    assert_eq!(code, Some(1));
    assert!(err.contains("did you mean 'quarter-car'"), "{err}");
    let (code, err) = run(&["modes", "quarter-car", "--set", "k=nan"]);
    assert_eq!(code, Some(1));
    assert!(err.contains("finite"), "{err}");
}
