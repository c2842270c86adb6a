//! End-to-end: terminal restore on every way the lab can die from outside (issue 10, item 8).
//! The real binary runs in a pseudo-terminal (a detached tmux session of 80x24 on a private
//! socket); it is sent SIGINT, SIGQUIT (both a clean quit, exit code 0: in raw mode Ctrl-C and
//! Ctrl-\\ are keys, so these signals come from outside), SIGABRT and SIGSEGV (the process
//! dies by the signal, exit code 128 + n, after the async-signal-safe restore). After each,
//! `stty -a` must equal what it was before (so `icanon` and `echo` are back), the main screen
//! must be shown and the cursor visible. Skipped (with a message) when tmux is not installed.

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

    fn start(name: &str) -> Tmux {
        let socket = format!("sl-restore-{}-{name}", std::process::id());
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

    /// Types the command line that records `stty -a`, runs the lab (its pid in `pid`), and
    /// records the exit code and `stty -a` again. No core files (`ulimit -c 0`).
    fn run_lab(&self, bin: &Path) {
        let d = self.dir.display();
        let line = format!(
            "ulimit -c 0; stty -a > {d}/before; sh -c 'echo $$ > {d}/pid; exec {} lab quarter-car'; echo $? > {d}/code; stty -a > {d}/after",
            bin.display()
        );
        self.send(&[&line, "Enter"]);
    }

    fn format(&self, what: &str) -> String {
        String::from_utf8_lossy(
            &self
                .cmd(&["display-message", "-p", "-t", "lab", what])
                .stdout,
        )
        .trim()
        .to_string()
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        let _ = self.cmd(&["kill-server"]);
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// The binary cargo built for this test run.
fn binary() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_suspension-lab"))
}

fn restored_after(sig: &str, code: &str) {
    if !Tmux::available() {
        eprintln!("SKIPPED: tmux is not installed (apt-get install tmux) - the {sig} terminal-restore test did not run");
        return;
    }
    let t = Tmux::start(&sig.to_lowercase());
    t.run_lab(&binary());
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
