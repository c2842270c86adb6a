//! `check` on broken packs: each problem with its message and FILE:LINE:COL, all in one run.

use std::path::{Path, PathBuf};
use suspension_lab::lesson::check_dir;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/invalid_packs")
        .join(name)
}

/// Asserts that the report holds, for each `(file, line, col, text)`, an error (or a warning
/// when `text` starts with "warning: ") at that position whose message contains `text`.
fn assert_reports(
    pack: &str,
    expected: &[(&str, usize, usize, &str)],
) -> suspension_lab::lesson::Report {
    let dir = fixture(pack);
    let report = check_dir(&dir);
    let all: Vec<String> = report.diagnostics.iter().map(|d| d.to_string()).collect();
    for (file, line, col, text) in expected {
        let (warning, text) = match text.strip_prefix("warning: ") {
            Some(t) => (true, t),
            None => (false, *text),
        };
        let want_file = dir.join(file).display().to_string();
        let found = report.diagnostics.iter().any(|d| {
            d.file == want_file
                && d.line == *line
                && d.col == *col
                && d.warning == warning
                && d.message.contains(text)
        });
        assert!(
            found,
            "expected {file}:{line}:{col}: {text}\nin:\n{}",
            all.join("\n")
        );
    }
    report
}

#[test]
fn five_mistakes_are_all_reported_with_their_lines() {
    let report = assert_reports(
        "five_mistakes",
        &[
            ("pack.toml", 1, 18, "unsupported format_version 2"),
            ("01-one-dof.md", 46, 1, "unknown function 'mode_frequency'"),
            (
                "01-one-dof.md",
                57,
                1,
                "duplicate question id 'natural-frequency' in lesson 'one-dof' (first on line 44)",
            ),
            (
                "01-one-dof.md",
                69,
                22,
                "slider 'cc' is not a parameter of model 'one-dof', did you mean 'c'?",
            ),
            (
                "01-one-dof.md",
                80,
                24,
                "unknown output 'deflektion' in model 'one-dof', did you mean 'deflection'?",
            ),
        ],
    );
    assert_eq!(report.errors(), 5, "{:#?}", report.diagnostics);
    assert_eq!(report.exit_code(), 1);
    // the one warning: the 5 cm step of 02-add-a-wheel.md lifts the linear tyre (issue 21)
    assert_eq!(report.summary(), "2 lessons, 5 errors, 1 warning");
}

#[test]
fn manifest_errors() {
    let report = assert_reports(
        "manifest",
        &[
            (
                "pack.toml",
                1,
                18,
                "unsupported format_version 2: this build of suspension-lab reads format_version 1",
            ),
            (
                "pack.toml",
                4,
                1,
                "unknown key 'auther' in pack.toml, did you mean 'author'?",
            ),
            (
                "pack.toml",
                7,
                3,
                "lesson 'missing.md' is listed but its file is missing",
            ),
            ("pack.toml", 8, 3, "lesson file 'a.md' is listed twice"),
            (
                "pack.toml",
                1,
                1,
                "warning: 'unlisted.md' is in the pack directory but not in `lessons`",
            ),
        ],
    );
    assert_eq!(report.errors(), 4, "{:#?}", report.diagnostics);
}

#[test]
fn lesson_and_directive_errors() {
    let report = assert_reports(
        "several",
        &[
            ("front-syntax.md", 3, 47, "TOML syntax error"),
            ("front-unknown-key.md", 3, 1, "unknown key 'titel' in the front matter, did you mean 'title'?"),
            ("front-unknown-model.md", 4, 9, "unknown model 'quater-car', did you mean 'quarter-car'?"),
            ("directives.md", 10, 9, "unknown parameter 'cc' in model 'quarter-car', did you mean 'c'?"),
            ("directives.md", 16, 20, "unknown output 'bdy' in model 'quarter-car', did you mean 'body'?"),
            ("directives.md", 23, 8, "unknown input 'front' in model 'quarter-car'"),
            ("directives.md", 29, 9, "unknown road kind 'stp'"),
            ("directives.md", 35, 21, "unknown method 'rk5', did you mean 'rk45'?"),
            ("directives.md", 41, 12, "slider range 0 .. 99000 for 'c' is outside the parameter's bounds 0 .. 5000"),
            ("directives.md", 47, 1, "unknown key 't_ned' in a 'chart' directive, did you mean 't_end'?"),
            ("directives.md", 53, 13, "unknown DOF 'whel' in model 'quarter-car', did you mean 'wheel'?"),
            ("directives.md", 63, 1, "answer 'mode_frq(1)' does not evaluate: unknown function 'mode_frq', did you mean 'mode_freq'?"),
            ("directives.md", 67, 1, "duplicate question id 'q1' in lesson 'directives' (first on line 61)"),
            ("directives.md", 75, 1, "unknown parameter 'ks' in model 'quarter-car'"),
            ("directives.md", 82, 13, "give either `tolerance` (relative) or `abs_tolerance`, not both"),
            ("same-id.md", 2, 6, "duplicate lesson id 'directives'"),
            ("runs.md", 9, 1, "(euler) diverges at t = 0.82 s at the default slider values"),
            ("runs.md", 19, 1, "stability_limit_euler(): no step is stable"),
            ("no-questions.md", 1, 1, "warning: lesson 'no-questions' has no questions"),
        ],
    );
    assert_eq!(report.errors(), 19, "{:#?}", report.diagnostics);
}

#[test]
fn warnings_alone_do_not_fail() {
    let dir = std::env::temp_dir().join(format!("suspension-lab-warn-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    std::fs::write(
        dir.join("pack.toml"),
        "format_version = 1\nid = \"w\"\ntitle = \"W\"\nlessons = [\"a.md\"]\n",
    )
    .expect("write");
    std::fs::write(dir.join("a.md"), "+++\nid = \"a\"\ntitle = \"A\"\nmodel = \"quarter-car\"\n+++\n# Text only\n\n```modes\n```\n").expect("write");
    let report = check_dir(&dir);
    assert_eq!(
        report.summary(),
        "1 lesson, 0 errors, 1 warning",
        "{:#?}",
        report.diagnostics
    );
    assert_eq!(report.exit_code(), 0);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn check_command_prints_every_problem_and_exits_1() {
    let exe = env!("CARGO_BIN_EXE_suspension-lab");
    let out = std::process::Command::new(exe)
        .arg("check")
        .arg(fixture("five_mistakes"))
        .output()
        .expect("runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    assert!(
        stdout.contains("five_mistakes/01-one-dof.md:80:24: unknown output 'deflektion'"),
        "{stdout}"
    );
    assert!(
        stdout
            .trim_end()
            .ends_with("2 lessons, 5 errors, 1 warning"),
        "{stdout}"
    );
}

/// Computed numbers in prose (`{{ EXPR [with ...] [as ...] }}`): the quarter car's undamped
/// body mode against the closed form of its 2-DOF eigenproblem, `with` overrides, the `%`
/// format, and errors at FILE:LINE:COL.
#[test]
fn computed_values_in_prose() {
    let dir = std::env::temp_dir().join(format!("suspension-lab-inline-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("pack.toml"),
        "format_version = 1\nid = \"t\"\ntitle = \"T\"\nlessons = [\"a.md\"]\n",
    )
    .unwrap();
    let lesson = "+++\nid = \"a\"\ntitle = \"A\"\nmodel = \"quarter-car\"\n+++\n\n# Page\n\n\
        body mode {{mode_freq(1) as 6}} Hz; heavier {{mode_freq(1) with ms = 400 as 6}} Hz\n\
        share {{0.284 as %}}; mass {{ms}}\n\
        bad {{nope(1)}} and {{ms with zz = 1}}\n\n\
        ```question\nid = \"q\"\nprompt = \"?\"\nanswer = \"ms\"\n```\n\n---\n\n# Control\n\n\
        ```question\nid = \"c\"\nprompt = \"?\"\nanswer = \"rms(body)\"\n\
        road = [\"step:height=0.01,at=0.5\"]\nt_end = 3\n\
        controller = [\"pid:output=travel,actuator=u,kp=5000\"]\n```\n\n\
        P {{rms(body) with controller = 1 as 8}} K {{rms(body) with controller = 0, k = 21812 as 8}}\n\
        D {{change rms(body) as 8}} R {{rms(body) with controller = 0 as 8}}\n";
    std::fs::write(dir.join("a.md"), lesson).unwrap();
    let report = check_dir(&dir);
    let file = dir.join("a.md").display().to_string();
    let errs: Vec<String> = report.diagnostics.iter().map(|d| d.to_string()).collect();
    // line 11 is "bad ...": `{{nope(1)}}` opens at column 5, `{{ms with zz = 1}}` at column 21
    assert!(
        errs.iter()
            .any(|e| e.starts_with(&format!("{file}:11:5:"))
                && e.contains("unknown function 'nope'")),
        "{errs:?}"
    );
    assert!(
        errs.iter()
            .any(|e| e.starts_with(&format!("{file}:11:21:"))
                && e.contains("unknown parameter 'zz'")),
        "{errs:?}"
    );
    assert_eq!(report.errors(), 2, "{errs:?}");

    let (pack, _) = suspension_lab::lesson::Pack::load_with_diagnostics(&dir);
    let text: String = pack.lessons[0].steps[0].computed_markdown().concat();
    // closed form: m_s m_u ω⁴ − (m_s (k + k_t) + m_u k) ω² + k k_t = 0, the lower root
    let f1 = |ms: f64| {
        let (mu, k, kt) = (60.0, 16812.0, 190000.0);
        let b = ms * (k + kt) + mu * k;
        let w2 = (b - (b * b - 4.0 * ms * mu * k * kt).sqrt()) / (2.0 * ms * mu);
        w2.sqrt() / (2.0 * std::f64::consts::PI)
    };
    let want = format!(
        "body mode {} Hz; heavier {} Hz\nshare 28 %; mass 290\nbad ? and ?",
        suspension_lab::fmt_sig(f1(290.0), 6),
        suspension_lab::fmt_sig(f1(400.0), 6)
    );
    assert!(text.contains(&want), "{text}\nwant:\n{want}");
    // `with controller = N`: a proportional gain on travel (whose static value is 0 after a
    // step) is a spring in parallel with k, exactly: kp = 5000 is k = 16812 + 5000 = 21812
    let ctrl: String = pack.lessons[0].steps[1].computed_markdown().concat();
    let num = |key: &str| -> f64 {
        let i = ctrl.find(key).unwrap() + key.len();
        ctrl[i..]
            .split_whitespace()
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    let (p, k, d, r) = (num("P "), num("K "), num("D "), num("R "));
    assert!((p - k).abs() <= 1e-7 * k, "{ctrl}");
    // `change`: (x_ctrl − x_passive) / |x_passive|
    assert!((d - (p - r) / r).abs() <= 1e-6, "{ctrl}");
    assert!(
        d != 0.0 && (p - r).abs() > 1e-7 * r,
        "the controller changes nothing? {ctrl}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
