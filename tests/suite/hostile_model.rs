//! Hostile model and lesson input (issue 10, items 5, 6, 7, 10, 11): each is refused with a
//! FILE:LINE:COL message, through the library and the real binary, never a panic or an abort.
//! Large inputs are generated here (a 100 KB sum, a 1000-body model, an 80 KB nested list)
//! rather than kept as files; small fixtures are under tests/hostile/ (`model_*`, `lesson_*`).

use std::path::{Path, PathBuf};
use std::process::Command;
use suspension_lab::lesson::Pack;
use suspension_lab::model::Model;

fn bin(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_suspension-lab"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hostile_model_{}_{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn hostile(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/hostile")
        .join(name)
}

/// A quarter car whose body mass is `mass` (TOML text) and with one extra output line.
fn quarter(mass: &str, output: &str) -> String {
    format!(
        "format_version = 1\nid = \"q\"\ntitle = \"q\"\n\n[[bodies]]\nid = \"body\"\nmass = {mass}\n\n\
         [[bodies]]\nid = \"wheel\"\nmass = 60\n\n[[roads]]\nid = \"road\"\n\n[[springs]]\nid = \"k\"\n\
         from = \"body\"\nto = \"wheel\"\nk = 16812\n\n[[tyres]]\nid = \"t\"\npoint = \"wheel\"\n\
         road = \"road\"\nk = 190000\n\n[outputs]\nbody = {output}\n"
    )
}

fn flat_sum(bytes: usize) -> String {
    vec!["1"; bytes / 2].join("+")
}

#[test]
fn a_100_kb_flat_sum_as_a_value_is_refused_at_its_position() {
    let text = quarter(&format!("\"{}\"", flat_sum(100_000)), "\"x(body)\"");
    let err = Model::parse(&text, "m.toml").unwrap_err();
    let d = &err.0[0];
    assert!(d.message.contains("too long"), "{d}");
    // `mass = "` starts at line 7, col 8; the value's 201st term ends 401 bytes into it.
    assert_eq!((d.line, d.col), (7, 8 + 1 + 401), "{d}");
}

#[test]
fn a_100_kb_flat_sum_as_an_output_is_refused_by_the_binary() {
    let dir = temp("output");
    let path = dir.join("m.toml");
    let text = quarter("290", &format!("\"x(body) + {}\"", flat_sum(100_000)));
    std::fs::write(&path, text).unwrap();
    let (rc, _, err) = bin(&["modes", path.to_str().unwrap()]);
    assert_eq!(rc, 1, "{err}");
    assert!(
        err.contains(&format!("{}:29:416: ", path.display())),
        "{err}"
    );
    assert!(
        err.len() < 400,
        "the message quotes the expression shortened: {err}"
    );
    assert!(err.contains("too long"), "{err}");
    assert!(
        !err.contains("panicked") && !err.contains("overflow"),
        "{err}"
    );
}

#[test]
fn a_100_kb_flat_sum_as_an_answer_is_refused() {
    let e = suspension_lab::expr::parse(&flat_sum(100_000)).unwrap_err();
    assert!(e.message.contains("too long"), "{}", e.message);
}

fn many_bodies(n: usize) -> String {
    let mut s = String::from(
        "format_version = 1\nid = \"big\"\ntitle = \"big\"\n\n[[roads]]\nid = \"road\"\n",
    );
    for i in 0..n {
        s.push_str(&format!(
            "\n[[bodies]]\nid = \"b{i}\"\nmass = 10\n\n[[tyres]]\nid = \"t{i}\"\npoint = \"b{i}\"\nroad = \"road\"\nk = 1000\n"
        ));
    }
    s
}

#[test]
fn a_1000_body_model_is_refused_at_the_61st_dof() {
    let err = Model::parse(&many_bodies(1000), "big.toml").unwrap_err();
    assert_eq!(err.0.len(), 1, "{err}");
    let d = &err.0[0];
    assert!(d.message.contains("more than 60 degrees of freedom"), "{d}");
    // six header lines, then ten lines a body (blank, `[[bodies]]`, 3 keys, blank, the tyre):
    // the 61st body's `[[bodies]]` is line 6 + 60·10 + 2
    assert_eq!((d.line, d.col), (6 + 60 * 10 + 2, 1), "{d}");
    let ok = Model::parse(&many_bodies(60), "ok.toml");
    assert!(ok.is_ok(), "{:?}", ok.err().map(|e| e.to_string()));
}

#[test]
fn a_1000_body_model_is_refused_by_the_binary_at_once() {
    let dir = temp("big");
    let path = dir.join("big.toml");
    std::fs::write(&path, many_bodies(1000)).unwrap();
    let (rc, _, err) = bin(&["modes", path.to_str().unwrap()]);
    assert_eq!(rc, 1, "{err}");
    assert!(
        err.contains(&format!("{}:608:1: ", path.display())),
        "{err}"
    );
}

#[test]
fn a_spring_from_a_body_to_itself_is_refused() {
    let path = hostile("model_self_spring.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let err = Model::parse(&text, "self.toml").unwrap_err();
    let d = &err.0[0];
    assert!(
        d.message
            .contains("spring 'suspension' connects body 'body' to itself"),
        "{d}"
    );
    assert_eq!(format!("{}:{}", d.line, d.col), "18:6", "{d}");
}

#[test]
fn pack_paths_that_leave_the_pack_are_errors() {
    let dir = hostile("lesson_escape");
    let (pack, diags) = Pack::load_with_diagnostics(&dir);
    let errors: Vec<String> = diags
        .iter()
        .filter(|d| !d.warning)
        .map(|d| d.to_string())
        .collect();
    let all = errors.join("\n");
    assert_eq!(errors.len(), 3, "{all}");
    assert!(
        all.contains("pack.toml:4:10: models: '/etc' is outside the pack"),
        "{all}"
    );
    assert!(
        all.contains("pack.toml:5:12: lesson '/etc/shadow' is outside the pack"),
        "{all}"
    );
    assert!(
        all.contains("pack.toml:5:27: lesson '../x.md' is outside the pack"),
        "{all}"
    );
    // the lab loader keeps only the lesson inside the pack
    assert_eq!(pack.lessons.len(), 1);
    let (rc, out, _) = bin(&["check", dir.to_str().unwrap()]);
    assert_eq!(rc, 1, "{out}");
    assert!(out.contains("1 lesson, 3 errors"), "{out}");
}

#[cfg(unix)]
#[test]
fn a_symlink_out_of_the_pack_is_an_error() {
    let dir = temp("symlink");
    std::fs::write(
        dir.join("pack.toml"),
        "format_version = 1\nid = \"s\"\ntitle = \"s\"\nlessons = [\"01-a.md\"]\n",
    )
    .unwrap();
    let outside = temp("symlink_target");
    std::fs::write(
        outside.join("a.md"),
        "+++\nid = \"a\"\ntitle = \"a\"\n+++\n# A\n",
    )
    .unwrap();
    std::os::unix::fs::symlink(outside.join("a.md"), dir.join("01-a.md")).unwrap();
    let (_, diags) = Pack::load_with_diagnostics(&dir);
    let all: Vec<String> = diags.iter().map(|d| d.to_string()).collect();
    assert!(
        all.iter()
            .any(|d| d.contains("pack.toml:4:12: lesson '01-a.md' leads outside the pack")),
        "{all:?}"
    );
}

fn nested_lesson_pack() -> PathBuf {
    let dir = temp("nested");
    std::fs::write(
        dir.join("pack.toml"),
        "format_version = 1\nid = \"n\"\ntitle = \"n\"\nlessons = [\"01-n.md\"]\n",
    )
    .unwrap();
    // 80 KB: one line of 40 000 nested list markers
    let md = format!(
        "+++\nid = \"n\"\ntitle = \"n\"\n+++\n# Nested\n\n{}x\n",
        "- ".repeat(40_000)
    );
    std::fs::write(dir.join("01-n.md"), md).unwrap();
    dir
}

#[test]
fn check_reports_deep_nesting_at_its_position() {
    let dir = nested_lesson_pack();
    let (rc, out, err) = bin(&["check", dir.to_str().unwrap()]);
    let err = out + &err;
    assert_eq!(rc, 1, "{err}");
    // the 17th list starts at column 1 + 16·2 of line 7
    let at = format!(
        "{}:7:33: lists and quotes nest more than 16 levels",
        dir.join("01-n.md").display()
    );
    assert!(err.contains(&at), "{err}");
}

#[test]
fn a_tiny_body_mass_is_refused_not_shown_as_an_unstable_passive_car() {
    let (rc, out, err) = bin(&["modes", "quarter-car", "--set", "ms=1e-30"]);
    assert_eq!(rc, 1, "{out}{err}");
    assert!(err.contains("too ill-conditioned"), "{err}");
    assert!(err.contains("('ms')"), "{err}");
    assert!(!out.contains("-1.000"), "{out}");
}

#[test]
fn out_of_range_overrides_are_said() {
    let m = suspension_lab::catalog::Catalog::builtin().unwrap();
    let q = m.get("quarter-car").unwrap();
    let w = q.out_of_range("ms", 1e-30).unwrap();
    assert!(
        w.contains("ms = 1e-30") && w.contains("outside its range"),
        "{w}"
    );
    assert!(q.out_of_range("ms", 290.0).is_none());
    assert!(q.out_of_range("nope", 1.0).is_none());
}

#[test]
fn the_binary_warns_on_an_out_of_range_set() {
    let (rc, _, err) = bin(&["modes", "quarter-car", "--set", "ms=700"]);
    assert_eq!(rc, 0, "{err}");
    assert!(
        err.contains("warning: ms = 700 kg is outside its range [100, 600]"),
        "{err}"
    );
}

#[test]
fn a_road_key_given_twice_is_refused() {
    let (rc, _, err) = bin(&[
        "simulate",
        "quarter-car",
        "--road",
        "step:height=1,height=2",
    ]);
    assert_eq!(rc, 1, "{err}");
    assert!(err.contains("'height' is given twice"), "{err}");
}
