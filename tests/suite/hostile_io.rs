//! Hostile input on the I/O side (issue "Nothing a student or a file does takes the lab down",
//! items 3, 4, 9): the real binary, run on fixtures under `tests/hostile/` and on files the
//! tests make (a FIFO, a file past the size limit, `/dev/zero`). Each case asserts the message,
//! the exit code, no panic (rc 101, "panicked") and that the process ends: a guard kills it
//! after 120 s and fails the test (a hang, not a speed measurement). Memory-heavy cases run
//! under `ulimit -v` (1 GB of address space), so a regression fails instead of eating the
//! shared server.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_suspension-lab");

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/hostile")
        .join(name)
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hostile-io-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `cmd` to its end (killed and failed after 120 s): (code, stdout, stderr).
pub(crate) fn finish(mut cmd: Command) -> (i32, Vec<u8>, String) {
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .env(
            "SUSPENSION_LAB_PROGRESS",
            std::env::temp_dir().join("hostile-io-none.json"),
        )
        .spawn()
        .unwrap();
    let mut out = child.stdout.take().unwrap();
    let mut err = child.stderr.take().unwrap();
    let t_out = std::thread::spawn(move || {
        let mut v = Vec::new();
        let _ = out.read_to_end(&mut v);
        v
    });
    let t_err = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = err.read_to_string(&mut s);
        s
    });
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{cmd:?} did not end: it hangs");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let stdout = t_out.join().unwrap();
    let stderr = t_err.join().unwrap();
    let code = status.code().unwrap_or(-1);
    assert_ne!(code, 101, "{cmd:?} panicked: {stderr}");
    assert!(!stderr.contains("panicked"), "{cmd:?}: {stderr}");
    (code, stdout, stderr)
}

fn run(args: &[&str]) -> (i32, Vec<u8>, String) {
    let mut c = Command::new(BIN);
    c.args(args);
    finish(c)
}

/// The binary under a 1 GB address-space limit.
fn run_capped(args: &[&str]) -> (i32, Vec<u8>, String) {
    let mut c = Command::new("sh");
    c.arg("-c")
        .arg("ulimit -v 1000000; exec \"$0\" \"$@\"")
        .arg(BIN)
        .args(args);
    finish(c)
}

#[test]
fn dev_zero_as_model_is_refused_at_once() {
    let (code, _, err) = run_capped(&["modes", "/dev/zero"]);
    assert_eq!(code, 1);
    assert!(
        err.contains("/dev/zero") && err.contains("not a regular file"),
        "{err}"
    );
}

#[test]
fn fifo_as_model_is_refused_without_blocking() {
    let d = scratch("fifo-model");
    let fifo = d.join("m.toml");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let (code, _, err) = run(&["show", fifo.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(err.contains("not a regular file"), "{err}");
}

#[test]
fn fifo_as_progress_file_is_refused_without_blocking() {
    let d = scratch("fifo-progress");
    let fifo = d.join("progress.json");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let (code, _, err) = run(&["progress", "--progress", fifo.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(
        err.contains("progress.json") && err.contains("not a regular file"),
        "{err}"
    );
}

#[test]
fn fifo_as_pack_toml_is_refused_without_blocking() {
    let d = scratch("fifo-pack");
    assert!(Command::new("mkfifo")
        .arg(d.join("pack.toml"))
        .status()
        .unwrap()
        .success());
    let (code, out, err) = run(&["check", d.to_str().unwrap()]);
    assert_eq!(code, 1);
    let all = format!("{}{err}", String::from_utf8_lossy(&out));
    assert!(
        all.contains("pack.toml") && all.contains("not a regular file"),
        "{all}"
    );
}

#[test]
fn model_file_past_4_mib_is_refused() {
    let d = scratch("huge");
    let p = d.join("huge.toml");
    // 5 MiB of comment lines: valid TOML, so only the size limit refuses it
    let line = format!("# {}\n", "x".repeat(1021));
    std::fs::write(&p, line.repeat(5 * 1024)).unwrap();
    let (code, _, err) = run_capped(&["modes", p.to_str().unwrap()]);
    assert_eq!(code, 1);
    assert!(err.contains("too large (more than 4 MiB)"), "{err}");
}

#[test]
fn full_car_two_million_samples_is_refused_before_allocating() {
    // 1 996 001 samples × 51 columns × 8 B = 814 MB > the 256 MiB budget; under a 1 GB cap
    let (code, out, err) = run_capped(&[
        "simulate", "full-car", "--dt", "2.5e-6", "--t-end", "4.99", "--json",
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(out.is_empty());
    assert!(
        err.contains("1996001 samples") && err.contains("budget"),
        "{err}"
    );
}

#[test]
fn streamed_json_within_the_budget_runs_under_the_cap() {
    // 500 001 samples of the quarter car, about 200 MB of JSON, streamed under a 1 GB cap
    let (code, out, err) = run_capped(&[
        "simulate",
        "quarter-car",
        "--dt",
        "1e-5",
        "--t-end",
        "5",
        "--json",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_slice(&out).unwrap();
    assert_eq!(v["t"].as_array().map(Vec::len), Some(500_001));
}

#[test]
fn escape_sequences_in_a_title_are_made_visible() {
    let m = fixture("osc52_title.toml");
    for cmd in ["show", "modes"] {
        let (code, out, err) = run(&[cmd, m.to_str().unwrap()]);
        assert_eq!(code, 0, "{err}");
        let text = String::from_utf8(out).unwrap();
        assert!(
            !text
                .chars()
                .any(|c| c.is_control() && c != '\n' && c != '\t'),
            "{cmd}: {text:?}"
        );
        if cmd == "show" {
            assert!(
                text.contains(r"Evil \u001b]52;c;aGFja2Vk\u0007 mass"),
                "{text}"
            );
        }
    }
    // JSON: serde_json escapes C0; DEL and C1 become \u escapes; the title reads back the same
    let (code, out, _) = run(&["show", m.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0);
    let text = String::from_utf8(out).unwrap();
    assert!(
        !text.chars().any(|c| c.is_control() && c != '\n'),
        "{text:?}"
    );
    let _: serde_json::Value = serde_json::from_str(&text).unwrap();
}
