//! End-to-end: the real binary in a pseudo-terminal (a detached tmux session of 80x24 on a
//! private tmux socket). Start `suspension-lab lab quarter-car`, move a slider, see the chart
//! change, quit; and quit by SIGTERM / SIGHUP. After each exit the terminal must be restored:
//! `stty -a` before and after equal, the alternate screen left, a clean exit code.
//! Without tmux these tests fail under CI (`CI` set, as in `.ci/run`); elsewhere they are
//! skipped with a note on the terminal.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

struct Tmux {
    socket: String,
    dir: PathBuf,
}

impl Tmux {
    fn available() -> bool {
        Command::new("tmux")
            .arg("-V")
            .output()
            .map(|o| o.status.success())
            .unwrap_or(false)
    }

    /// Whether the test `test` can run. Under CI a missing tmux fails it: a test that never
    /// ran must not report a pass. Elsewhere it is skipped with a note written straight to
    /// stderr (past the test harness's capture, so a plain `cargo test` shows it).
    fn available_or_skip(test: &str) -> bool {
        if Tmux::available() {
            return true;
        }
        let ci = std::env::var("CI").is_ok_and(|v| !v.is_empty() && v != "false" && v != "0");
        assert!(
            !ci,
            "tmux is not installed and CI is set: the end-to-end test {test} cannot run \
             (apt-get install tmux; .ci/run installs it)"
        );
        let _ = writeln!(
            std::io::stderr(),
            "SKIPPED tui_e2e::{test}: tmux is not installed (apt-get install tmux); \
             with CI=true this is a failure"
        );
        false
    }

    fn start(name: &str) -> Tmux {
        let socket = format!("sl-e2e-{}-{name}", std::process::id());
        let dir = std::env::temp_dir().join(&socket);
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temp dir");
        let t = Tmux { socket, dir };
        let ok = t
            .cmd(&[
                "new-session",
                "-d",
                "-s",
                "lab",
                "-x",
                "80",
                "-y",
                "24",
                "env PS1='$ ' TERM=xterm-256color sh",
            ])
            .status
            .success();
        assert!(ok, "tmux new-session failed");
        t
    }

    fn cmd(&self, args: &[&str]) -> std::process::Output {
        Command::new("tmux")
            .arg("-L")
            .arg(&self.socket)
            .args(args)
            .output()
            .expect("run tmux")
    }

    fn send(&self, keys: &[&str]) {
        let mut a = vec!["send-keys", "-t", "lab"];
        a.extend_from_slice(keys);
        assert!(self.cmd(&a).status.success());
    }

    fn screen(&self) -> String {
        String::from_utf8_lossy(&self.cmd(&["capture-pane", "-p", "-t", "lab"]).stdout).into_owned()
    }

    fn wait_for(&self, what: &str, secs: u64) -> String {
        let t0 = Instant::now();
        loop {
            let s = self.screen();
            if s.contains(what) {
                return s;
            }
            if t0.elapsed() > Duration::from_secs(secs) {
                panic!("timed out waiting for {what:?}; screen:\n{s}");
            }
            std::thread::sleep(Duration::from_millis(100));
        }
    }

    fn wait_file(&self, name: &str, secs: u64) -> String {
        let p = self.dir.join(name);
        let t0 = Instant::now();
        loop {
            if let Ok(s) = std::fs::read_to_string(&p) {
                if !s.is_empty() {
                    return s;
                }
            }
            if t0.elapsed() > Duration::from_secs(secs) {
                panic!(
                    "timed out waiting for {}; screen:\n{}",
                    p.display(),
                    self.screen()
                );
            }
            std::thread::sleep(Duration::from_millis(100));
        }
    }

    fn alternate_on(&self) -> String {
        String::from_utf8_lossy(
            &self
                .cmd(&["display-message", "-p", "-t", "lab", "#{alternate_on}"])
                .stdout,
        )
        .trim()
        .to_string()
    }

    /// Types the command line that records `stty -a`, runs the lab (its pid in `pid`), and
    /// records the exit code and `stty -a` again.
    fn run_lab(&self, bin: &Path) {
        let d = self.dir.display();
        let line = format!(
            "stty -a > {d}/before; sh -c 'echo $$ > {d}/pid; exec {} lab quarter-car'; echo $? > {d}/code; stty -a > {d}/after",
            bin.display()
        );
        self.send(&[&line, "Enter"]);
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        let _ = self.cmd(&["kill-server"]);
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// The binary cargo built for this test run.
fn binary(_dir: &Path) -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_suspension-lab"))
}

fn chart_rows(screen: &str) -> String {
    screen.lines().take(14).collect::<Vec<_>>().join("\n")
}

#[test]
fn lab_in_a_real_terminal_moves_a_slider_and_quits_cleanly() {
    if !Tmux::available_or_skip("lab_in_a_real_terminal_moves_a_slider_and_quits_cleanly") {
        return;
    }
    let t = Tmux::start("keys");
    let bin = binary(&t.dir);
    t.run_lab(&bin);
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
    let t = Tmux::start(&sig.to_lowercase());
    let bin = binary(&t.dir);
    t.run_lab(&bin);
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
    let t = Tmux::start("vanish");
    let bin = binary(&t.dir);
    t.run_lab(&bin);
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
