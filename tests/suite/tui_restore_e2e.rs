//! End-to-end: terminal restore on every way the lab can die from outside (issue 10, item 8).
//! The real binary runs in a pseudo-terminal (a detached tmux session of 80x24 on a private
//! socket); it is sent SIGINT, SIGQUIT (both a clean quit, exit code 0: in raw mode Ctrl-C and
//! Ctrl-\\ are keys, so these signals come from outside), SIGABRT and SIGSEGV (the process
//! dies by the signal, exit code 128 + n, after the async-signal-safe restore). After each,
//! `stty -a` must equal what it was before (so `icanon` and `echo` are back), the main screen
//! must be shown and the cursor visible. Without tmux it fails under CI and is skipped with a note elsewhere.

use crate::tmux::Tmux;
use std::process::Command;

fn restored_after(sig: &str, code: &str) {
    if !Tmux::available_or_skip(&format!("tui_restore_e2e {sig}")) {
        return;
    }
    let t = Tmux::start("restore", &sig.to_lowercase());
    t.run_lab("ulimit -c 0; ");
    t.wait_for("Parameters of quarter-car", 30);
    assert_eq!(
        t.format("#{alternate_on}"),
        "1",
        "the lab is on the alternate screen"
    );
    assert_eq!(t.format("#{cursor_flag}"), "0", "with the cursor hidden");
    let pid = t.wait_file("pid", 10).trim().to_string();
    let ok = Command::new("kill")
        .args([&format!("-{sig}"), &pid])
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    assert!(ok, "kill -{sig} {pid}");
    let got = t.wait_file("code", 20);
    let after = t.wait_file("after", 10);
    assert_eq!(got.trim(), code, "exit code after SIG{sig}");
    let before = std::fs::read_to_string(t.dir.join("before")).unwrap_or_default();
    assert!(
        after.contains(" icanon") && after.contains(" echo ") && !after.contains("-icanon"),
        "cooked mode again after SIG{sig}:\n{after}"
    );
    assert_eq!(before, after, "terminal modes restored after SIG{sig}");
    assert_eq!(
        t.format("#{alternate_on}"),
        "0",
        "the main screen after SIG{sig}"
    );
    assert_eq!(
        t.format("#{cursor_flag}"),
        "1",
        "the cursor shown after SIG{sig}"
    );
}

#[test]
fn sigint_restores_the_terminal() {
    restored_after("INT", "0");
}

#[test]
fn sigquit_restores_the_terminal() {
    restored_after("QUIT", "0");
}

#[test]
fn sigabrt_restores_the_terminal() {
    restored_after("ABRT", "134");
}

#[test]
fn sigsegv_restores_the_terminal() {
    restored_after("SEGV", "139");
}
