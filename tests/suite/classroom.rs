//! The SSH classroom end to end: the real `serve` on loopback, the system OpenSSH client
//! (`ssh`, keys made with `ssh-keygen` in a temp dir), the lab in tmux. Without ssh or tmux a
//! test fails under CI and is skipped with a note elsewhere (as the tmux harness does).
//!
//! Nothing here sleeps to assert: every wait polls a screen, a log or a command with a
//! timeout.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use crate::tmux::{binary, Tmux};

fn ci() -> bool {
    std::env::var("CI").is_ok_and(|v| !v.is_empty() && v != "false" && v != "0")
}

/// Whether `ssh` and `ssh-keygen` are here; under CI their absence fails the test.
fn ssh_or_skip(test: &str) -> bool {
    let ok = ["ssh", "ssh-keygen"].iter().all(|t| {
        Command::new(t)
            .arg("-V")
            .output()
            .map(|o| o.status.success() || !o.stderr.is_empty())
            .unwrap_or(false)
    });
    if !ok {
        assert!(
            !ci(),
            "the OpenSSH client is not installed and CI is set: {test} cannot run (apt-get install openssh-client)"
        );
        let _ = writeln!(
            std::io::stderr(),
            "SKIPPED {test}: the OpenSSH client is not installed"
        );
    }
    ok
}

/// A class in a temp dir: keys, a roster, a data dir.
pub struct Class {
    pub dir: PathBuf,
}

impl Class {
    pub fn new(name: &str) -> Class {
        let dir = std::env::temp_dir().join(format!("sl-class-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temp dir");
        let c = Class { dir };
        let ada = c.keygen("ada", "ed25519");
        let bob = c.keygen("bob", "ecdsa");
        let eve = c.keygen("eve", "rsa");
        c.keygen("stranger", "ed25519");
        let prof = c.keygen("prof", "ed25519");
        let roster = format!(
            "[[student]]\nid = \"s1\"\nname = \"Ada Lovelace\"\nkeys = [\"{ada}\"]\n\n\
             [[student]]\nid = \"s2\"\nname = \"Bob\"\nkeys = [\"{bob}\", \"{eve}\"]\n\n\
             [[instructor]]\nid = \"prof\"\nname = \"The Professor\"\nkeys = [\"{prof}\"]\n"
        );
        std::fs::write(c.dir.join("roster.toml"), roster).expect("roster");
        c
    }

    /// Makes a key pair `NAME` / `NAME.pub`; returns the public key line.
    fn keygen(&self, name: &str, kind: &str) -> String {
        let path = self.dir.join(name);
        let mut cmd = Command::new("ssh-keygen");
        cmd.args(["-q", "-t", kind, "-N", "", "-C", name, "-f"])
            .arg(&path);
        if kind == "rsa" {
            cmd.args(["-b", "2048"]);
        }
        let ok = cmd.status().expect("ssh-keygen").success();
        assert!(ok, "ssh-keygen -t {kind} failed");
        std::fs::read_to_string(path.with_extension("pub"))
            .expect("public key")
            .trim()
            .to_string()
    }

    pub fn data(&self) -> PathBuf {
        self.dir.join("data")
    }

    /// Starts `serve` on a free port with the example pack.
    pub fn serve(&self, extra: &[&str]) -> Server {
        Server::start(&self.dir, &self.data(), extra)
    }

    /// The `ssh` command line (as words) for `key` to the server on `port`.
    pub fn ssh_args(&self, port: u16, key: &str) -> Vec<String> {
        vec![
            "-p".into(),
            port.to_string(),
            "-i".into(),
            self.dir.join(key).display().to_string(),
            "-o".into(),
            "IdentitiesOnly=yes".into(),
            "-o".into(),
            "BatchMode=yes".into(),
            "-o".into(),
            "StrictHostKeyChecking=no".into(),
            "-o".into(),
            format!(
                "UserKnownHostsFile={}",
                self.dir.join("known_hosts").display()
            ),
            "-o".into(),
            "LogLevel=ERROR".into(),
            "-o".into(),
            "ConnectTimeout=20".into(),
        ]
    }

    /// `ssh ... 127.0.0.1 COMMAND` (no PTY).
    pub fn exec(&self, port: u16, key: &str, command: &str) -> Output {
        Command::new("ssh")
            .args(self.ssh_args(port, key))
            .arg("127.0.0.1")
            .arg(command)
            .stdin(Stdio::null())
            .output()
            .expect("run ssh")
    }

    /// The student's progress JSON, over `ssh ... progress`.
    pub fn progress(&self, port: u16, key: &str) -> serde_json::Value {
        let out = self.exec(port, key, "progress");
        assert!(
            out.status.success(),
            "ssh progress failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice(&out.stdout).expect("progress is JSON")
    }

    /// The shell line that opens the lab in tmux, writing the ssh client's pid to `PIDFILE`.
    pub fn lab_line(&self, port: u16, key: &str, pidfile: &str) -> String {
        let args: Vec<String> = self
            .ssh_args(port, key)
            .into_iter()
            .map(|a| format!("'{a}'"))
            .collect();
        format!(
            "sh -c 'echo $$ > {}; exec ssh -tt \"$@\" 127.0.0.1' ssh {}; echo ssh-ended-$?",
            self.dir.join(pidfile).display(),
            args.join(" ")
        )
    }

    pub fn pid(&self, pidfile: &str) -> i32 {
        let t0 = Instant::now();
        loop {
            if let Ok(s) = std::fs::read_to_string(self.dir.join(pidfile)) {
                if let Ok(p) = s.trim().parse() {
                    return p;
                }
            }
            assert!(t0.elapsed() < Duration::from_secs(20), "no {pidfile}");
            std::thread::sleep(Duration::from_millis(50));
        }
    }
}

impl Drop for Class {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// A running `serve`, killed on drop.
pub struct Server {
    child: Child,
    pub port: u16,
    pub log: PathBuf,
}

static STARTS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

impl Server {
    pub fn start(dir: &Path, data: &Path, extra: &[&str]) -> Server {
        let n = STARTS.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        let log = dir.join(format!("serve-{n}.log"));
        let err = std::fs::File::create(&log).expect("log file");
        let child = Command::new(binary())
            .arg("--pack")
            .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/pack"))
            .args(["serve", "--listen", "127.0.0.1:0", "--roster"])
            .arg(dir.join("roster.toml"))
            .arg("--data")
            .arg(data)
            .args(extra)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(err)
            .spawn()
            .expect("start serve");
        let mut s = Server {
            child,
            port: 0,
            log,
        };
        let line = s.wait_log("listening addr=", 60);
        let addr = line
            .lines()
            .find_map(|l| l.split("listening addr=").nth(1))
            .and_then(|r| r.split_whitespace().next())
            .expect("listening line");
        s.port = addr
            .rsplit(':')
            .next()
            .and_then(|p| p.parse().ok())
            .expect("a port");
        s
    }

    pub fn log_text(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }

    /// Waits until the log holds `what`; returns the log.
    pub fn wait_log(&mut self, what: &str, secs: u64) -> String {
        let t0 = Instant::now();
        loop {
            let text = self.log_text();
            if text.contains(what) {
                return text;
            }
            if let Ok(Some(status)) = self.child.try_wait() {
                panic!("serve exited ({status}) before logging {what:?}:\n{text}");
            }
            assert!(
                t0.elapsed() < Duration::from_secs(secs),
                "timed out waiting for {what:?} in the log:\n{text}"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Waits for the process to exit; its status.
    pub fn wait_exit(&mut self, secs: u64) -> std::process::ExitStatus {
        let t0 = Instant::now();
        loop {
            if let Ok(Some(s)) = self.child.try_wait() {
                return s;
            }
            assert!(
                t0.elapsed() < Duration::from_secs(secs),
                "serve did not exit:\n{}",
                self.log_text()
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn kill(pid: i32, sig: &str) {
    let ok = Command::new("kill")
        .args([sig, &pid.to_string()])
        .status()
        .expect("kill")
        .success();
    assert!(ok, "kill {sig} {pid}");
}

fn events_of(v: &serde_json::Value) -> Vec<serde_json::Value> {
    v["events"].as_array().cloned().unwrap_or_default()
}

/// Key types, the key deciding the student, refusals, the exec `progress`, and the host key
/// kept (0600) across restarts.
#[test]
fn classroom_keys_exec_and_host_key() {
    if !ssh_or_skip("classroom_keys_exec_and_host_key") {
        return;
    }
    let c = Class::new("keys");
    let mut server = c.serve(&[]);
    // Ed25519, ECDSA and RSA all log in; the key decides the student
    let ada = c.progress(server.port, "ada");
    assert_eq!(ada["student"], "s1");
    assert_eq!(ada["pack"], "example-one-dof");
    assert_eq!(c.progress(server.port, "bob")["student"], "s2");
    assert_eq!(c.progress(server.port, "eve")["student"], "s2");
    // an unknown key is refused, and logged
    let out = c.exec(server.port, "stranger", "progress");
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("Permission denied (publickey)"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    server.wait_log("refuse addr=127.0.0.1", 20);
    // other execs are refused with a message
    let out = c.exec(server.port, "ada", "sh -c id");
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("runs the suspension lab only"));
    let log = server.wait_log("reason=\"exec", 20);
    assert!(log.contains("connect student=s1"), "{log}");
    // the instructor's status
    let out = c.exec(server.port, "prof", "status");
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("nobody is connected"));
    // the host key: created 0600, kept across a restart (strict host key checking passes)
    let key = c.data().join("host_key");
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(&key)
            .expect("host key")
            .permissions()
            .mode();
        assert_eq!(mode & 0o777, 0o600);
    }
    let before = std::fs::read(&key).expect("host key");
    drop(server);
    let server = c.serve(&[]);
    assert_eq!(std::fs::read(&key).expect("host key"), before);
    // known_hosts names [127.0.0.1]:PORT; the new port needs the same key under its name
    let kh = std::fs::read_to_string(c.dir.join("known_hosts")).expect("known_hosts");
    let line = kh.lines().next().expect("a known host");
    let rest = line.split_once(' ').map(|x| x.1).expect("known_hosts line");
    std::fs::write(
        c.dir.join("known_hosts"),
        format!("[127.0.0.1]:{} {rest}\n", server.port),
    )
    .expect("known_hosts");
    let out = Command::new("ssh")
        .args(c.ssh_args(server.port, "ada"))
        .args(["-o", "StrictHostKeyChecking=yes", "127.0.0.1", "progress"])
        .stdin(Stdio::null())
        .output()
        .expect("ssh");
    assert!(
        out.status.success(),
        "the kept host key is accepted: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The lab in tmux: the pack home, a lesson opened and saved, two students apart, a resize,
/// the client killed mid-lesson, the instructor's status while they work.
#[test]
fn classroom_lab_two_students_resize_and_kill() {
    if !ssh_or_skip("classroom_lab_two_students_resize_and_kill")
        || !Tmux::available_or_skip("classroom_lab_two_students_resize_and_kill")
    {
        return;
    }
    let c = Class::new("lab");
    let mut server = c.serve(&[]);
    let a = Tmux::start("class", "ada");
    let b = Tmux::start("class", "bob");
    a.send(&[&c.lab_line(server.port, "ada", "ada.pid"), "Enter"]);
    b.send(&[&c.lab_line(server.port, "bob", "bob.pid"), "Enter"]);
    a.wait_for("One mass, one spring", 60);
    b.wait_for("One mass, one spring", 60);
    // Ada opens the first lesson and goes to its second page; each change is saved
    a.send(&["Enter"]);
    a.wait_for("The simplest suspension", 30);
    a.send(&["n"]);
    a.wait_for("Frequency and damping", 30);
    // the instructor sees her there
    let t0 = Instant::now();
    loop {
        let out = c.exec(server.port, "prof", "status");
        let text = String::from_utf8_lossy(&out.stdout).to_string();
        if text.contains("one-dof") && text.contains("2/4") && text.contains("s2") {
            break;
        }
        assert!(t0.elapsed() < Duration::from_secs(20), "status: {text}");
        std::thread::sleep(Duration::from_millis(100));
    }
    // a resize redraws at the new size: the status bar moves to the new last row
    assert!(a
        .cmd(&["resize-window", "-t", "lab", "-x", "100", "-y", "30"])
        .status
        .success());
    let t0 = Instant::now();
    loop {
        let screen = a.screen();
        let lines: Vec<&str> = screen.lines().collect();
        let last = lines
            .iter()
            .rposition(|l| !l.trim().is_empty())
            .unwrap_or(0);
        if last >= 26 && screen.contains("Frequency and damping") {
            break;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(20),
            "no redraw at 100x30:\n{screen}"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    // killing Ada's client mid-lesson keeps what was saved
    kill(c.pid("ada.pid"), "-KILL");
    server.wait_log("disconnect student=s1", 30);
    let ada = c.progress(server.port, "ada");
    let opened: Vec<_> = events_of(&ada)
        .into_iter()
        .filter(|e| e["event"] == "opened" && e["lesson"] == "one-dof")
        .collect();
    assert!(opened.len() >= 2, "both pages were saved: {ada}");
    assert_eq!(ada["lessons"]["one-dof"]["step"], 1);
    // Bob's progress is his own: nothing of Ada's
    let bob = c.progress(server.port, "bob");
    assert!(events_of(&bob).is_empty(), "{bob}");
    // Bob still works, and opening Ada's lab again resumes on her page
    b.send(&["Enter"]);
    b.wait_for("The simplest suspension", 30);
    // the killed client left the tty raw: LF ends a line there
    a.send(&["stty sane", "C-j"]);
    a.send(&[&c.lab_line(server.port, "ada", "ada2.pid"), "C-j"]);
    a.wait_for("One mass, one spring", 60);
    a.send(&["Enter"]);
    a.wait_for("Frequency and damping", 30);
    // q quits the lab and ends the ssh session cleanly
    b.send(&["q"]);
    b.send(&["q"]);
    b.wait_for("ssh-ended-0", 30);
}

/// A panic in one session ends that session with a message; the other goes on. SIGTERM then
/// tells everyone and saves.
#[test]
fn classroom_panic_then_sigterm() {
    if !ssh_or_skip("classroom_panic_then_sigterm")
        || !Tmux::available_or_skip("classroom_panic_then_sigterm")
    {
        return;
    }
    let c = Class::new("faults");
    let mut server = c.serve(&["--panic-on", "!"]);
    let a = Tmux::start("faults", "ada");
    let b = Tmux::start("faults", "bob");
    a.send(&[&c.lab_line(server.port, "ada", "ada.pid"), "Enter"]);
    b.send(&[&c.lab_line(server.port, "bob", "bob.pid"), "Enter"]);
    a.wait_for("One mass, one spring", 60);
    b.wait_for("One mass, one spring", 60);
    a.send(&["Enter"]);
    a.wait_for("The simplest suspension", 30);
    a.send(&["!"]);
    a.wait_for("internal error", 30);
    a.wait_for("ssh-ended-1", 30);
    server.wait_log("reason=\"error: internal error", 30);
    // Bob's session goes on
    b.send(&["Enter"]);
    b.wait_for("The simplest suspension", 30);
    // Ada's page was saved before the panic
    let ada = c.progress(server.port, "ada");
    assert!(
        events_of(&ada).iter().any(|e| e["event"] == "opened"),
        "{ada}"
    );
    // SIGTERM: Bob is told, his progress saved, the server exits 0
    kill(server.pid() as i32, "-TERM");
    b.wait_for("The server is shutting down; your progress is saved.", 30);
    let status = server.wait_exit(30);
    assert!(status.success(), "{status}");
    let log = server.log_text();
    assert!(log.contains("stopped unfinished=0"), "{log}");
    let server = c.serve(&[]);
    let bob = c.progress(server.port, "bob");
    assert!(
        events_of(&bob).iter().any(|e| e["event"] == "opened"),
        "{bob}"
    );
}

/// Idle sessions close after the timeout with progress saved; the per-student limit refuses
/// a second lab with a message.
#[test]
fn classroom_idle_timeout_and_limits() {
    if !ssh_or_skip("classroom_idle_timeout_and_limits")
        || !Tmux::available_or_skip("classroom_idle_timeout_and_limits")
    {
        return;
    }
    let c = Class::new("idle");
    let mut server = c.serve(&["--idle-timeout", "3", "--max-per-student", "1"]);
    let a = Tmux::start("idle", "ada");
    let b = Tmux::start("idle", "ada2");
    a.send(&[&c.lab_line(server.port, "ada", "ada.pid"), "Enter"]);
    a.wait_for("One mass, one spring", 60);
    a.send(&["Enter"]);
    a.wait_for("The simplest suspension", 30);
    b.send(&[&c.lab_line(server.port, "ada", "ada2.pid"), "Enter"]);
    b.wait_for("at most 1", 30);
    server.wait_log("reason=\"you already have 1 lab sessions open", 10);
    a.wait_for(
        "Closed after 3 s without a key; your progress is saved.",
        30,
    );
    server.wait_log("reason=\"idle timeout\"", 10);
    let ada = c.progress(server.port, "ada");
    assert!(
        events_of(&ada).iter().any(|e| e["event"] == "opened"),
        "{ada}"
    );
}
