//! End-to-end: the real binary in a pseudo-terminal (a detached tmux session of 80x24 on a
//! private tmux socket). Start `suspension-lab lab quarter-car`, move a slider, see the chart
//! change, quit; and quit by SIGTERM / SIGHUP. After each exit the terminal must be restored:
//! `stty -a` before and after equal, the alternate screen left, a clean exit code.
//! Without tmux these tests fail under CI (`CI` set, as in `.ci/run`); elsewhere they are
//! skipped with a note on the terminal.

use crate::tmux::Tmux;
use std::process::Command;
use std::time::Duration;

fn chart_rows(screen: &str) -> String {
    screen.lines().take(14).collect::<Vec<_>>().join("\n")
}

#[test]
fn lab_in_a_real_terminal_moves_a_slider_and_quits_cleanly() {
    if !Tmux::available_or_skip("lab_in_a_real_terminal_moves_a_slider_and_quits_cleanly") {
        return;
    }
    let t = Tmux::start("e2e", "keys");
    t.run_lab("");
    let before = t.wait_for("Parameters of quarter-car", 30);
    assert!(before.contains("1000 N s/m"), "{before}");
    assert_eq!(
        t.alternate_on(),
        "1",
        "the lab draws on the alternate screen"
    );
    // focus the damping slider and move it three steps
    t.send(&["Down", "Down", "Down", "Right", "Right", "Right"]);
    let mut after = t.wait_for("1300 N s/m", 20);
    // the slider moves at once; the chart follows when its (background) solve is done
    for _ in 0..200 {
        if !after.contains("solving…") {
            break;
        }
        std::thread::sleep(Duration::from_millis(100));
        after = t.screen();
    }
    assert_ne!(
        chart_rows(&before),
        chart_rows(&after),
        "the chart must change after a slider move"
    );
    assert!(
        after.contains("before the last change"),
        "the ghost curve is shown:\n{after}"
    );
    t.send(&["q"]);
    let code = t.wait_file("code", 20);
    let stty_after = t.wait_file("after", 10);
    assert_eq!(code.trim(), "0", "exit code");
    assert_eq!(
        std::fs::read_to_string(t.dir.join("before")).unwrap_or_default(),
        stty_after,
        "terminal modes restored"
    );
    assert_eq!(t.alternate_on(), "0", "the alternate screen was left");
    let screen = t.screen();
    assert!(screen.contains("$ "), "back at the shell prompt:\n{screen}");
}

fn signal_restores(sig: &str) {
    if !Tmux::available_or_skip(&format!("sig{}_restores_the_terminal", sig.to_lowercase())) {
        return;
    }
    let t = Tmux::start("e2e", &sig.to_lowercase());
    t.run_lab("");
    t.wait_for("Parameters of quarter-car", 30);
    let pid = t.wait_file("pid", 10).trim().to_string();
    let ok = Command::new("kill")
        .args([&format!("-{sig}"), &pid])
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    assert!(ok, "kill -{sig} {pid}");
    let code = t.wait_file("code", 20);
    let stty_after = t.wait_file("after", 10);
    assert_eq!(code.trim(), "0", "a signal is a clean quit");
    assert_eq!(
        std::fs::read_to_string(t.dir.join("before")).unwrap_or_default(),
        stty_after,
        "terminal modes restored"
    );
    assert_eq!(t.alternate_on(), "0", "the alternate screen was left");
}

#[test]
fn sigterm_restores_the_terminal() {
    signal_restores("TERM");
}

#[test]
fn sighup_restores_the_terminal() {
    signal_restores("HUP");
}

/// A terminal that goes away (tmux killed, an SSH connection dropped) must not leave the lab
/// running: crossterm's reader spins on a hung-up tty, so without the watchdog the process
/// burnt a core until killed with -9.
#[test]
fn a_vanished_terminal_ends_the_process() {
    if !Tmux::available_or_skip("a_vanished_terminal_ends_the_process") {
        return;
    }
    let t = Tmux::start("e2e", "vanish");
    t.run_lab("");
    t.wait_for("Parameters of quarter-car", 30);
    let pid = t.wait_file("pid", 10).trim().to_string();
    let _ = t.cmd(&["kill-server"]);
    let alive = || {
        std::fs::read_to_string(format!("/proc/{pid}/stat"))
            .map(|s| !s.contains(") Z "))
            .unwrap_or(false)
    };
    let start = std::time::Instant::now();
    while alive() && start.elapsed() < std::time::Duration::from_secs(5) {
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
    let still = alive();
    if still {
        let _ = Command::new("kill").args(["-9", &pid]).status();
    }
    assert!(
        !still,
        "the lab (pid {pid}) still runs 5 s after its terminal went away"
    );
}
