//! End-to-end: the real binary in a pseudo-terminal (a detached tmux session of 80x24 on a
//! private tmux socket). Start `suspension-lab lab quarter-car`, move a slider, see the chart
//! change, quit; and quit by SIGTERM / SIGHUP. After each exit the terminal must be restored:
//! `stty -a` before and after equal, the alternate screen left, a clean exit code. Hostile
//! terminal input and job control (issue 20): a lab stopped for 15 s lives on, an invalid byte
//! is a notice, a 50 000-character paste is no keys and Esc works right after it, SIGTSTP
//! gives the terminal back and `fg` takes it again.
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

fn alive(pid: &str) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .map(|s| !s.contains(") Z "))
        .unwrap_or(false)
}

/// The process state letter from /proc (R, S, T for stopped, ...).
fn state(pid: &str) -> String {
    std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .ok()
        .and_then(|s| {
            s.rsplit_once(") ")
                .map(|(_, rest)| rest.chars().take(1).collect())
        })
        .unwrap_or_default()
}

fn kill(sig: &str, pid: &str) {
    let ok = Command::new("kill")
        .args([&format!("-{sig}"), pid])
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    assert!(ok, "kill -{sig} {pid}");
}

/// `stty -a` of the pane's terminal, read from outside (the lab's modes, whoever set them).
fn pane_modes(t: &Tmux) -> String {
    let tty = t.format("#{pane_tty}");
    let out = Command::new("stty")
        .args(["-a", "-F", &tty])
        .output()
        .expect("run stty");
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The damping slider focused and moved one step: the lab reads and answers keys.
fn answers_keys(t: &Tmux) {
    t.send(&["Down", "Down", "Down", "Right"]);
    t.wait_for("1100 N s/m", 20);
}

/// Issue 20 item 8: the watchdog read the wall clock, so a lab stopped for 15 s (SIGSTOP, as
/// a suspended laptop) was ended (exit code 0) as soon as it was continued. Now it lives on
/// and answers keys.
#[test]
fn a_lab_stopped_for_15_s_lives_on_after_sigcont() {
    if !Tmux::available_or_skip("a_lab_stopped_for_15_s_lives_on_after_sigcont") {
        return;
    }
    let t = Tmux::start("e2e", "sigstop");
    // no job control: the shell must not take the terminal while the lab is stopped (as
    // nobody does when a laptop sleeps); with it, the continued lab would be in the background
    t.run_lab("set +m; ");
    t.wait_for("Parameters of quarter-car", 30);
    let pid = t.wait_file("pid", 10).trim().to_string();
    kill("STOP", &pid);
    std::thread::sleep(Duration::from_secs(15));
    assert_eq!(state(&pid), "T", "stopped all along");
    kill("CONT", &pid);
    // the watchdog wakes within 100 ms of the continue: give it ten times that
    std::thread::sleep(Duration::from_secs(1));
    assert!(alive(&pid), "the lab was ended after SIGCONT");
    assert!(!t.dir.join("code").exists(), "the lab exited");
    answers_keys(&t);
    assert_eq!(t.alternate_on(), "1");
    t.send(&["q"]);
    assert_eq!(t.wait_file("code", 20).trim(), "0");
}

/// Issue 20 item 11: one 0xff byte ended the lab silently (exit code 0) about 10 s later. Now
/// it is ignored with a notice; 11 s later the lab still runs and answers keys.
#[test]
fn an_invalid_byte_is_a_notice_and_the_lab_goes_on() {
    if !Tmux::available_or_skip("an_invalid_byte_is_a_notice_and_the_lab_goes_on") {
        return;
    }
    let t = Tmux::start("e2e", "xff");
    t.run_lab("");
    t.wait_for("Parameters of quarter-car", 30);
    let pid = t.wait_file("pid", 10).trim().to_string();
    t.send(&["-H", "ff"]);
    t.wait_for("not UTF-8 text", 10);
    std::thread::sleep(Duration::from_secs(11));
    assert!(alive(&pid), "the lab ended after an invalid byte");
    assert!(!t.dir.join("code").exists(), "the lab exited");
    answers_keys(&t);
    let screen = t.screen();
    assert!(
        !screen.contains("not UTF-8 text"),
        "the next key takes the notice away:\n{screen}"
    );
    t.send(&["q"]);
    assert_eq!(t.wait_file("code", 20).trim(), "0");
}

/// Issue 20 item 11: a 50 000-character bracketed paste kept the lab busy 14.5 s and deaf to
/// Esc. The paste is 50 000 `q`s: were they keys, the first would quit. It is one bounded
/// paste, ignored with a notice, and Esc right after it quits at once.
#[test]
fn a_big_paste_is_no_keys_and_esc_works_right_after_it() {
    if !Tmux::available_or_skip("a_big_paste_is_no_keys_and_esc_works_right_after_it") {
        return;
    }
    let t = Tmux::start("e2e", "paste");
    t.run_lab("");
    t.wait_for("Parameters of quarter-car", 30);
    let file = t.dir.join("paste.txt");
    std::fs::write(&file, "q".repeat(50_000)).expect("write the paste");
    let path = file.display().to_string();
    assert!(t.cmd(&["load-buffer", &path]).status.success());
    // -p: with the brackets, as the lab asked for bracketed paste
    assert!(t.cmd(&["paste-buffer", "-p", "-t", "lab"]).status.success());
    let screen = t.wait_for("a paste is ignored here", 10);
    assert!(!t.dir.join("code").exists(), "pasted q's quit:\n{screen}");
    let t0 = std::time::Instant::now();
    t.send(&["Escape"]);
    let code = t.wait_file("code", 20);
    assert!(
        t0.elapsed() < Duration::from_secs(5),
        "Esc after the paste took {:?}",
        t0.elapsed()
    );
    assert_eq!(code.trim(), "0");
    assert_eq!(
        std::fs::read_to_string(t.dir.join("before")).unwrap_or_default(),
        t.wait_file("after", 10),
        "terminal modes restored"
    );
}

/// Issue 20 item 11: SIGTSTP stopped the lab without restoring the terminal, and after `fg`
/// it was no longer in raw mode. Now, while it is stopped, the shell has its modes, the main
/// screen and the cursor back; after `fg` the lab is in raw mode on the alternate screen
/// again and answers keys.
#[test]
fn sigtstp_gives_the_terminal_back_and_fg_takes_it_again() {
    if !Tmux::available_or_skip("sigtstp_gives_the_terminal_back_and_fg_takes_it_again") {
        return;
    }
    let t = Tmux::start("e2e", "tstp");
    t.run_lab("");
    t.wait_for("Parameters of quarter-car", 30);
    let pid = t.wait_file("pid", 10).trim().to_string();
    assert!(pane_modes(&t).contains("-icanon"), "raw mode to begin with");
    kill("TSTP", &pid);
    // the shell goes on with its line when its job stops: 128 + the signal that stopped it
    // (the lab stops itself with SIGSTOP once the terminal is restored), then `stty -a`
    assert_eq!(t.wait_file("code", 20).trim(), "147");
    let stopped = t.wait_file("after", 10);
    assert_eq!(state(&pid), "T", "the lab is stopped");
    assert_eq!(
        std::fs::read_to_string(t.dir.join("before")).unwrap_or_default(),
        stopped,
        "the shell's modes while the lab is stopped"
    );
    assert_eq!(t.alternate_on(), "0", "the main screen while stopped");
    assert_eq!(t.format("#{cursor_flag}"), "1", "the cursor shown");
    t.send(&["fg", "Enter"]);
    t.wait_for("Parameters of quarter-car", 20);
    assert_eq!(t.alternate_on(), "1", "the alternate screen after fg");
    let modes = pane_modes(&t);
    assert!(
        modes.contains("-icanon") && modes.contains("-echo "),
        "raw mode after fg:\n{modes}"
    );
    answers_keys(&t);
    t.send(&["q"]);
    let t0 = std::time::Instant::now();
    while alive(&pid) && t0.elapsed() < Duration::from_secs(20) {
        std::thread::sleep(Duration::from_millis(100));
    }
    assert!(!alive(&pid), "q quits after the resume");
    assert_eq!(t.alternate_on(), "0");
    assert_eq!(
        pane_modes(&t),
        std::fs::read_to_string(t.dir.join("before")).unwrap_or_default(),
        "modes restored at the quit"
    );
}
