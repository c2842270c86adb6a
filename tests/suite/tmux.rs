//! The tmux harness of the end-to-end tests: the real binary in a pseudo-terminal (a detached
//! 80x24 tmux session on a private socket, killed on drop). Without tmux a test fails under CI
//! (`CI` set, as in `.ci/run`) and is skipped with a note elsewhere.

use std::io::Write;
use std::path::PathBuf;
use std::process::Command;
use std::time::{Duration, Instant};

pub struct Tmux {
    pub dir: PathBuf,
    socket: String,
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
    pub fn available_or_skip(test: &str) -> bool {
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
            "SKIPPED {test}: tmux is not installed (apt-get install tmux); \
             with CI=true this is a failure"
        );
        false
    }

    /// A private tmux server (socket `sl-{prefix}-PID-{name}`) with one 80x24 session.
    pub fn start(prefix: &str, name: &str) -> Tmux {
        let socket = format!("sl-{prefix}-{}-{name}", std::process::id());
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

    pub fn cmd(&self, args: &[&str]) -> std::process::Output {
        Command::new("tmux")
            .arg("-L")
            .arg(&self.socket)
            .args(args)
            .output()
            .expect("run tmux")
    }

    pub fn send(&self, keys: &[&str]) {
        let mut a = vec!["send-keys", "-t", "lab"];
        a.extend_from_slice(keys);
        assert!(self.cmd(&a).status.success());
    }

    pub fn screen(&self) -> String {
        String::from_utf8_lossy(&self.cmd(&["capture-pane", "-p", "-t", "lab"]).stdout).into_owned()
    }

    pub fn wait_for(&self, what: &str, secs: u64) -> String {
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

    pub fn wait_file(&self, name: &str, secs: u64) -> String {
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

    pub fn alternate_on(&self) -> String {
        self.format("#{alternate_on}")
    }

    /// Types the command line that records `stty -a`, runs the lab (its pid in `pid`), and
    /// records the exit code and `stty -a` again; `pre` runs first (e.g. `ulimit -c 0; `).
    pub fn run_lab(&self, pre: &str) {
        let d = self.dir.display();
        let line = format!(
            "{pre}stty -a > {d}/before; sh -c 'echo $$ > {d}/pid; exec {} lab quarter-car'; echo $? > {d}/code; stty -a > {d}/after",
            binary().display()
        );
        self.send(&[&line, "Enter"]);
    }

    /// A tmux format of the pane, e.g. `#{alternate_on}` or `#{cursor_flag}`.
    pub fn format(&self, what: &str) -> String {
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
pub fn binary() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_suspension-lab"))
}
