//! `serve`: the SSH classroom (see [`crate::classroom`] and docs/classroom.md).

use super::*;
use std::net::SocketAddr;

pub(super) const HELP: &str = "Students log in with `ssh -p PORT HOST` (a key of the roster; the key decides who they are)
and get the lessons with their progress; `ssh -p PORT HOST progress` prints their progress as JSON.

Roster (TOML), one entry per student ([[instructor]] entries get the class's status instead):
  [[student]]
  id = \"s1234\"
  name = \"Ada Lovelace\"
  keys = [\"ssh-ed25519 AAAAC3Nz... ada@laptop\"]

Examples:
  suspension-lab serve --roster class.toml --data /var/lib/suspension-lab
  suspension-lab serve --listen 0.0.0.0:2222 --roster class.toml --database postgres://lab@db/class --host-key /etc/suspension-lab/host_key
  suspension-lab serve --status --data /var/lib/suspension-lab
See docs/classroom.md (systemd unit, firewall, backups, several servers).";

#[derive(Args, Debug, Clone)]
pub struct ServeArgs {
    /// Address and port to listen on.
    #[arg(long, default_value = "127.0.0.1:2222", value_name = "ADDR:PORT")]
    pub listen: SocketAddr,
    /// Who may log in (default: DATA/roster.toml).
    #[arg(long, value_name = "FILE")]
    pub roster: Option<PathBuf>,
    /// The host key, the SQLite database and the log (default: the platform data
    /// directory, e.g. ~/.local/share/suspension-lab/classroom).
    #[arg(long, value_name = "DIR")]
    pub data: Option<PathBuf>,
    /// Where progress is kept: default SQLite in DATA; postgres://... for several servers.
    #[arg(long, value_name = "URL")]
    pub database: Option<String>,
    /// Sessions at most, in total.
    #[arg(long, default_value_t = 200, value_name = "N")]
    pub max_sessions: usize,
    /// Sessions at most per student.
    #[arg(long, default_value_t = 3, value_name = "N")]
    pub max_per_student: usize,
    /// A session without a key for this long is closed (progress saved).
    #[arg(long, default_value_t = 3600, value_name = "SECS")]
    pub idle_timeout: u64,
    /// The host key file (default: DATA/host_key), to share one key between servers.
    #[arg(long, value_name = "FILE")]
    pub host_key: Option<PathBuf>,
    /// Solver threads shared by every session (default: the number of cores).
    #[arg(long, value_name = "N")]
    pub workers: Option<usize>,
    /// Expect a PROXY protocol v1 header on every connection (behind HAProxy's
    /// `send-proxy`), so the log shows students' addresses.
    #[arg(long)]
    pub proxy_protocol: bool,
    /// Print who is connected (from DATA's or --database's presence table) and exit.
    #[arg(long)]
    pub status: bool,
    /// Test hook (feature `test-hooks` only): a session that receives exactly these bytes
    /// panics.
    #[cfg(feature = "test-hooks")]
    #[arg(long, hide = true, value_name = "BYTES")]
    pub panic_on: Option<String>,
}

/// `serve` in a build without the classroom: the message that says so (exit 1).
#[cfg(not(feature = "classroom"))]
pub(super) fn run(_: &ServeArgs, _: &Globals, _: &mut dyn Write) -> Result<(), Failure> {
    needs_classroom("`serve`")
}

#[cfg(feature = "classroom")]
pub(super) fn run(a: &ServeArgs, globals: &Globals, out: &mut dyn Write) -> Result<(), Failure> {
    if a.status {
        let text = crate::classroom::status(a.data.as_deref(), a.database.as_deref())?;
        return w(out, &text);
    }
    if a.max_sessions == 0 || a.max_per_student == 0 || a.idle_timeout == 0 {
        return fail("--max-sessions, --max-per-student and --idle-timeout must be at least 1");
    }
    let opts = crate::classroom::Options {
        listen: a.listen,
        roster: a.roster.clone(),
        data: a.data.clone(),
        database: a.database.clone(),
        pack: globals.pack.clone(),
        max_sessions: a.max_sessions,
        max_per_student: a.max_per_student,
        idle_timeout: std::time::Duration::from_secs(a.idle_timeout),
        host_key: a.host_key.clone(),
        workers: a.workers,
        proxy_protocol: a.proxy_protocol,
        #[cfg(feature = "test-hooks")]
        panic_on: a.panic_on.as_ref().map(|s| s.as_bytes().to_vec()),
    };
    crate::classroom::serve(opts)?;
    Ok(())
}
