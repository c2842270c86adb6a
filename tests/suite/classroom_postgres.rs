//! The classroom's PostgreSQL store for real: a throwaway cluster (`initdb`, `pg_ctl` of the
//! installed PostgreSQL, as an unprivileged user when the tests run as root: initdb refuses
//! root), data under a temp dir, the server's output in a log file, stopped on drop. Under CI
//! (`CI` set) a missing PostgreSQL fails the tests; elsewhere they are skipped with a note.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;

use suspension_lab::classroom::postgres::Postgres;
use suspension_lab::classroom::store::{ClassStore, Presence};
use suspension_lab::progress::{Key, Progress, ProgressStore};

use crate::classroom::Class;
use crate::tmux::Tmux;

fn bin_dir() -> Option<PathBuf> {
    let mut found: Vec<PathBuf> = std::fs::read_dir("/usr/lib/postgresql")
        .ok()?
        .filter_map(|e| e.ok())
        .map(|e| e.path().join("bin"))
        .filter(|b| b.join("initdb").exists() && b.join("pg_ctl").exists())
        .collect();
    found.sort();
    found.pop()
}

/// A throwaway PostgreSQL cluster on a free loopback port.
pub struct Cluster {
    bin: PathBuf,
    dir: PathBuf,
    user: Option<&'static str>,
    pub url: String,
}

fn is_root() -> bool {
    // SAFETY: geteuid has no preconditions
    unsafe { libc::geteuid() == 0 }
}

impl Cluster {
    /// Starts a cluster, or None (skipped, outside CI) when PostgreSQL is not installed.
    pub fn start(test: &str) -> Option<Cluster> {
        let Some(bin) = bin_dir() else {
            let ci = std::env::var("CI").is_ok_and(|v| !v.is_empty() && v != "false" && v != "0");
            assert!(
                !ci,
                "PostgreSQL is not installed and CI is set: {test} cannot run \
                 (apt-get install postgresql; .ci/run installs it)"
            );
            let _ = writeln!(
                std::io::stderr(),
                "SKIPPED {test}: PostgreSQL is not installed (no /usr/lib/postgresql/*/bin/initdb)"
            );
            return None;
        };
        let dir = std::env::temp_dir().join(format!("sl-pg-{}-{test}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temp dir");
        let user = if is_root() { Some("postgres") } else { None };
        if let Some(u) = user {
            let ok = Command::new("chown")
                .args([u, &dir.display().to_string()])
                .status()
                .expect("chown")
                .success();
            assert!(ok, "chown {u} {}", dir.display());
        }
        let port = std::net::TcpListener::bind("127.0.0.1:0")
            .and_then(|l| l.local_addr())
            .expect("a free port")
            .port();
        let c = Cluster {
            bin,
            dir,
            user,
            url: format!("postgres://lab@127.0.0.1:{port}/postgres"),
        };
        let data = c.dir.join("data");
        c.run(
            "initdb",
            &[
                "-D",
                &data.display().to_string(),
                "-U",
                "lab",
                "-A",
                "trust",
                "--no-sync",
            ],
        );
        let opts = format!(
            "-p {port} -c listen_addresses=127.0.0.1 -k {} -c fsync=off",
            c.dir.display()
        );
        c.run(
            "pg_ctl",
            &[
                "-D",
                &data.display().to_string(),
                "-l",
                &c.dir.join("postgres.log").display().to_string(),
                "-o",
                &opts,
                "-w",
                "-t",
                "60",
                "start",
            ],
        );
        Some(c)
    }

    fn run(&self, tool: &str, args: &[&str]) {
        let exe = self.bin.join(tool);
        let out = match self.user {
            Some(u) => Command::new("runuser")
                .args(["-u", u, "--"])
                .arg(&exe)
                .args(args)
                .current_dir(&self.dir)
                .output(),
            None => Command::new(&exe).args(args).output(),
        }
        .expect("run a PostgreSQL tool");
        assert!(
            out.status.success(),
            "{tool} failed: {}{}\nlog: {}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr),
            std::fs::read_to_string(self.dir.join("postgres.log")).unwrap_or_default()
        );
    }

    pub fn dir(&self) -> &Path {
        &self.dir
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let data = self.dir.join("data").display().to_string();
        let exe = self.bin.join("pg_ctl");
        let args = ["-D", data.as_str(), "-m", "immediate", "-w", "stop"];
        let _ = match self.user {
            Some(u) => Command::new("runuser")
                .args(["-u", u, "--"])
                .arg(&exe)
                .args(args)
                .output(),
            None => Command::new(&exe).args(args).output(),
        };
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

fn store(url: &str) -> (tokio::runtime::Runtime, Arc<Postgres>) {
    let rt = suspension_lab::classroom::runtime().expect("runtime");
    let s = Postgres::connect(url, rt.handle().clone()).expect("connect");
    (rt, Arc::new(s))
}

/// The store itself: two sessions of one student merge by event, appending twice changes
/// nothing, two connections (two servers) see one class; presence rows come and go.
#[test]
fn postgres_store_merges_and_shares() {
    let Some(pg) = Cluster::start("store") else {
        return;
    };
    let (_rt1, one) = store(&pg.url);
    let (_rt2, two) = store(&pg.url);
    let key = Key::new("s1", "pack", "1");
    let mut a = Progress::new(key.clone());
    let mut b = Progress::new(key.clone());
    a.record_attempt("l1", "q1", false);
    b.record_attempt("l1", "q1", true);
    a.record_hint("l1", "q1");
    a.flush(one.as_ref()).expect("flush on server one");
    b.flush(two.as_ref()).expect("flush on server two");
    two.append(&key, b.events()).expect("again");
    for s in [&one, &two] {
        let got = Progress::load(s.as_ref(), key.clone()).expect("load");
        let q = &got.lessons["l1"].questions["q1"];
        assert_eq!(q.attempts, 2, "both attempts count");
        assert!(q.correct);
        assert_eq!(q.hints_used, 1);
        assert_eq!(got.events().len(), 3);
    }
    assert_eq!(one.keys().expect("keys"), vec![key]);
    assert!(one
        .load(&Key::new("s2", "pack", "1"))
        .expect("load")
        .is_empty());
    let p = Presence {
        server: "a".into(),
        session: 7,
        student: "s1".into(),
        name: "Ada".into(),
        addr: "127.0.0.1:1".into(),
        lesson: Some("l1".into()),
        page: Some((2, 4)),
        correct: 1,
        questions: 3,
        connected_at: "2026-01-01T00:00:00Z".into(),
        seen_at: "2026-01-01T00:00:00Z".into(),
    };
    one.present(&p).expect("present");
    assert_eq!(two.presence().expect("presence"), vec![p]);
    one.absent_server("a").expect("absent");
    assert!(two.presence().expect("presence").is_empty());
}

/// Two `serve`s on one PostgreSQL with one host key: a student who saves on one sees the
/// same progress on the other; `grades --database` reads the class.
#[test]
fn postgres_two_servers_share_a_class() {
    let Some(pg) = Cluster::start("two") else {
        return;
    };
    if !Tmux::available_or_skip("postgres_two_servers_share_a_class") {
        return;
    }
    let c = Class::new("pg-two");
    let key = c.dir.join("shared_host_key");
    let key_arg = key.display().to_string();
    let one = crate::classroom::Server::start(
        &c.dir,
        &c.dir.join("data-one"),
        &["--database", &pg.url, "--host-key", &key_arg],
    );
    let two = crate::classroom::Server::start(
        &c.dir,
        &c.dir.join("data-two"),
        &["--database", &pg.url, "--host-key", &key_arg],
    );
    let t = Tmux::start("pg", "ada");
    t.send(&[&c.lab_line(one.port, "ada", "ada.pid"), "Enter"]);
    t.wait_for("One mass, one spring", 60);
    t.send(&["Enter"]);
    t.wait_for("The simplest suspension", 30);
    t.send(&["n"]);
    t.wait_for("Frequency and damping", 30);
    // server two sees what she saved on server one
    let on_two = c.progress(two.port, "ada");
    assert_eq!(on_two["lessons"]["one-dof"]["step"], 1, "{on_two}");
    assert_eq!(on_two["student"], "s1");
    // the gradebook reads the database
    let out = Command::new(crate::tmux::binary())
        .arg("--pack")
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/pack"))
        .args(["grades", "--database", &pg.url, "--csv"])
        .output()
        .expect("grades");
    let csv = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(csv.lines().any(|l| l.starts_with("s1,")), "{csv}");
    // `serve --status --database` sees her on server one, lesson one-dof page 2 of 4
    let out = Command::new(crate::tmux::binary())
        .args(["serve", "--status", "--database", &pg.url])
        .output()
        .expect("status");
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("one-dof") && text.contains("2/4"), "{text}");
    let _ = pg.dir();
}
