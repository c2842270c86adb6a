//! The binary's edges (issue 12, item 12): a pipe closed early (`suspension-lab ... | head`)
//! ends it quietly, and without a terminal, or started in the background, the lessons say
//! they need one instead of stopping on SIGTTIN (driven in tmux, a real pseudo-terminal).

use crate::tmux::{binary, Tmux};
use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};

#[test]
fn a_pipe_closed_early_ends_quietly() {
    // a long CSV (100 001 rows), of which the reader takes one line and leaves, as `head -1`
    let mut child = Command::new(binary())
        .args([
            "simulate",
            "quarter-car",
            "--road",
            // 1 cm: the tyre stays on the road, so no validity warning (issue 21) on stderr
            "step:height=0.01",
            "--t-end",
            "100",
            "--csv",
        ])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run the binary");
    let out = child.stdout.take().expect("stdout");
    let mut line = String::new();
    BufReader::new(out).read_line(&mut line).expect("a line");
    assert!(line.starts_with("t,"), "{line}");
    // the reader is gone (dropped above); the writer meets a broken pipe
    let done = child.wait_with_output().expect("wait");
    let err = String::from_utf8_lossy(&done.stderr);
    assert!(err.is_empty(), "nothing on stderr, got: {err}");
    assert_eq!(done.status.code(), Some(0), "a quiet, successful exit");
}

#[test]
fn without_a_terminal_the_lessons_say_so() {
    let out = Command::new(binary())
        .stdin(Stdio::null())
        .output()
        .expect("run the binary");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1));
    assert!(err.contains("the lessons need a terminal"), "{err}");
}

#[test]
fn started_in_the_background_it_says_it_needs_the_terminal() {
    if !Tmux::available_or_skip("started_in_the_background_it_says_it_needs_the_terminal") {
        return;
    }
    let t = Tmux::start("frictions", "bg");
    let d = t.dir.display();
    // job control on (`set -m`): `&` puts the lab in a background process group of the
    // terminal, where reading a key would stop it with SIGTTIN
    let line = format!(
        "set -m; {} lab quarter-car 2> {d}/err & wait $!; echo $? > {d}/code",
        binary().display()
    );
    t.send(&[&line, "Enter"]);
    let code = t.wait_file("code", 20);
    assert_eq!(code.trim(), "1", "screen:\n{}", t.screen());
    let err = std::fs::read_to_string(t.dir.join("err")).unwrap_or_default();
    assert!(err.contains("started in the background"), "{err}");
    // in the foreground of the same terminal it starts (and q quits)
    let line = format!(
        "{} lab quarter-car; echo $? > {d}/code2",
        binary().display()
    );
    t.send(&[&line, "Enter"]);
    t.wait_for("Parameters of quarter-car", 20);
    t.send(&["q"]);
    assert_eq!(t.wait_file("code2", 20).trim(), "0");
}
