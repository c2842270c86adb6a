//! Bounded work and memory (issue 20, item 13), with the real binary under `ulimit -v` as
//! tests/suite/hostile_io.rs runs it: a regression fails the test instead of exhausting the
//! shared machine. Each case asserts the outcome (exit code, message, sample count) and that
//! the process ends (a guard kills it after 120 s); the timings in docs/limits.md are
//! measurements, not asserted here.

use std::path::{Path, PathBuf};
use std::process::Command;
use suspension_lab::progress::{FileStore, Key, Progress};

const BIN: &str = env!("CARGO_BIN_EXE_suspension-lab");

// Runs a command to its end with the hostile-input suite's deadline and empty progress file.
use super::hostile_io::finish;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("limits-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The binary under an address-space limit of `kb` KB.
fn run_capped(kb: u64, args: &[&str]) -> (i32, Vec<u8>, String) {
    let mut c = Command::new("sh");
    c.arg("-c")
        .arg(format!("ulimit -v {kb}; exec \"$0\" \"$@\""))
        .arg(BIN)
        .args(args);
    finish(c)
}

/// The random-road table no longer grows with speed × t_end: at 1e5 m/s the table would
/// have been 5.7·10⁷ nodes (885 MB), at 1e6 m/s 8.97 GB (an abort) and at 1e9 m/s 8.97 TB.
/// Under a 1 GB cap each runs to its 501 samples.
#[test]
fn a_random_road_at_any_speed_runs_in_bounded_memory() {
    for speed in ["1e5", "1e6", "1e9"] {
        let road = format!("random:class=C,speed={speed},seed=1");
        let (code, out, err) = run_capped(
            1_000_000,
            &[
                "simulate",
                "quarter-car",
                "--road",
                &road,
                "--t-end",
                "5",
                "--dt",
                "0.01",
                "--json",
            ],
        );
        assert_eq!(code, 0, "speed {speed}: {err}");
        let v: serde_json::Value = serde_json::from_slice(&out).unwrap();
        assert_eq!(v["t"].as_array().map(Vec::len), Some(501), "speed {speed}");
        // the road is there: class C is 2..8 cm rms over a long stretch, so the body moves
        let body = v["series"]["body"].as_array().cloned().unwrap_or_default();
        assert_eq!(body.len(), 501, "speed {speed}");
        assert!(
            body.iter().any(|x| x.as_f64().is_some_and(|x| x != 0.0)),
            "speed {speed}: the body never moves"
        );
    }
}

/// A variant `cap` of 10⁹ made `check` run for ever; now it is an error at the cap's
/// `pack.toml:LINE:COL` (line 9, column 7: `cap = ` is six characters), and check ends.
#[test]
fn a_variant_cap_past_the_limit_is_an_error_at_its_position() {
    let d = scratch("cap");
    std::fs::write(
        d.join("pack.toml"),
        "format_version = 1\nid = \"cap\"\nversion = \"1\"\ntitle = \"Cap\"\nlessons = [\"l.md\"]\n\n\
         [variants]\nsalt = \"s\"\ncap = 1000000000\nparameters = [{ name = \"ms\", min = 250, max = 350, step = 10 }, \
         { name = \"k\", min = 15000, max = 20000, step = 500 }]\n",
    )
    .unwrap();
    std::fs::write(
        d.join("l.md"),
        "+++\nid = \"l\"\ntitle = \"L\"\nmodel = \"quarter-car\"\n+++\n\n# L\n\nText.\n",
    )
    .unwrap();
    let (code, out, err) = run_capped(1_000_000, &["check", d.to_str().unwrap()]);
    let all = format!("{}{err}", String::from_utf8_lossy(&out));
    assert_eq!(code, 1, "{all}");
    let at = format!("{}:9:7: ", d.join("pack.toml").display());
    assert!(all.contains(&at), "{all}");
    assert!(all.contains("cap 1000000000 is above 1024"), "{all}");
}

/// One progress file's text for student `id`, made once through the library and copied (the
/// student's id is in the file).
fn progress_text(dir: &Path) -> String {
    let path = dir.join("template.json");
    let store = FileStore::new(path.clone());
    let mut p = Progress::new(Key::new("STUDENT_ID", "suspension-basics", "1"));
    p.record_open("quarter-car", 0);
    p.record_answer("quarter-car", "q1", "1", true, "correct");
    p.flush(&store).unwrap();
    let t = std::fs::read_to_string(&path).unwrap();
    std::fs::remove_file(&path).unwrap();
    t
}

/// `grades --csv` and `--json` on 10 000 files stream their rows: under a 600 MB cap (the
/// rows of 10 000 students of the built-in pack took 1.9 GB before, 3.7 KB a row). The JSON
/// is byte for byte the document the library's rows make.
#[test]
fn grades_on_ten_thousand_files_streams_its_rows() {
    let d = scratch("grades");
    let text = progress_text(&d);
    assert!(text.contains("STUDENT_ID"), "{text}");
    let n = 10_000;
    for i in 0..n {
        std::fs::write(
            d.join(format!("s{i:05}.json")),
            text.replace("STUDENT_ID", &format!("s{i:05}")),
        )
        .unwrap();
    }
    let dir = d.to_str().unwrap();
    let (code, csv, err) = run_capped(600_000, &["grades", dir, "--csv"]);
    assert_eq!(code, 0, "{err}");
    let csv = String::from_utf8(csv).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert!(lines[0].starts_with("student,pack,lesson,question,correct,attempts"));
    // every student has the same rows: the built-in pack's questions (plus q1 if unknown)
    let per = (lines.len() - 1) / n;
    assert!(per > 10, "{per} rows a student");
    assert_eq!(lines.len() - 1, per * n);
    assert!(
        lines[1].starts_with("s00000,suspension-basics,"),
        "{}",
        lines[1]
    );
    assert!(lines.last().unwrap().starts_with("s09999,"));
    let (code, json, err) = run_capped(600_000, &["grades", dir, "--json"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_slice(&json).unwrap();
    assert_eq!(v["rows"].as_array().map(Vec::len), Some(per * n));
    assert_eq!(v["errors"].as_array().map(Vec::len), Some(0));
    // the same bytes as the document built whole (sorted keys: errors, then rows)
    assert_eq!(String::from_utf8(json).unwrap(), format!("{v}\n"));
}

/// `check` tells its progress before each variant (the command line prints it on stderr once
/// a check has taken 2 s): a 3 × 3 grid under the default cap is 9 variants, each told once in
/// order with the total.
#[test]
fn check_reports_its_progress_variant_by_variant() {
    let d = scratch("progress");
    std::fs::write(
        d.join("pack.toml"),
        "format_version = 1\nid = \"progress\"\nversion = \"1\"\ntitle = \"P\"\nlessons = [\"l.md\"]\n\n\
         [variants]\nsalt = \"s\"\nparameters = [{ name = \"ms\", min = 250, max = 350, step = 50 }, \
         { name = \"k\", min = 15000, max = 17000, step = 1000 }]\n",
    )
    .unwrap();
    std::fs::write(
        d.join("l.md"),
        "+++\nid = \"l\"\ntitle = \"L\"\nmodel = \"quarter-car\"\n+++\n\n# L\n\nText.\n",
    )
    .unwrap();
    let mut told = Vec::new();
    let report = suspension_lab::lesson::check::check_dir_with(&d, &mut |done, total| {
        told.push((done, total))
    });
    assert_eq!(report.errors(), 0, "{:?}", report.diagnostics);
    assert_eq!(told, (0..9).map(|i| (i, 9)).collect::<Vec<_>>());
    assert!(
        report
            .variants
            .as_deref()
            .is_some_and(|v| v.contains("all 9")),
        "{:?}",
        report.variants
    );
}

/// docs/limits.md's worst rows: the quarter car's 1 999 999 samples and the full car's
/// 657 930 (the sample budget's edge), with rk4, which keeps the most (343 and 345 MiB peak
/// RSS measured in release, the debug build within 2 MiB, text or JSON alike). Under 450 MB of address space both run to their last
/// sample (the text output, whose first line counts them, keeps the test's own memory small):
/// a regression that grows the peak by a third fails here.
#[test]
fn the_documented_edges_run_in_the_documented_memory() {
    for (model, dt, t_end, road, samples) in [
        (
            "quarter-car",
            "2.5e-6",
            "4.999995",
            "step:height=0.05",
            1_999_999,
        ),
        (
            "full-car",
            "1e-5",
            "6.57929",
            "random:class=C,speed=20,seed=1",
            657_930,
        ),
    ] {
        let (code, out, err) = run_capped(
            450_000,
            &[
                "simulate", model, "--dt", dt, "--t-end", t_end, "--method", "rk4", "--road", road,
            ],
        );
        assert_eq!(code, 0, "{model}: {err}");
        let text = String::from_utf8_lossy(&out);
        let first = text.lines().next().unwrap_or_default();
        assert!(
            first.contains(&format!("method rk4, {samples} samples")),
            "{model}: {first}"
        );
    }
}
