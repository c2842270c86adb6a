//! The SSH classroom (`suspension-lab serve`): one server, and `ssh -p 2222 HOST` gives each
//! student of the roster their own lab with their own progress, and no shell.
//!
//! - [`roster`]: who may log in (OpenSSH public keys; the key decides who someone is);
//! - [`hostkey`]: the server's key, created on first start (0600) and kept;
//! - [`ssh`]: the russh handler: public-key authentication only, one lab per session channel
//!   (PTY size, window changes, TERM, NO_COLOR / COLORTERM), `exec progress`, nothing else;
//! - [`session`]: one thread per lab, between a bounded input queue and a bounded frame queue;
//! - [`pool`]: the solver threads every session shares;
//! - [`store`]: progress and presence on SQLite (default) or PostgreSQL ([`postgres`]).
//!
//! The async runtime only moves bytes; everything that blocks (a solve, a database commit,
//! drawing a frame) runs on the session threads or the pool.

mod conn;
pub mod error;
pub mod hostkey;
pub mod log;
pub mod pool;
pub mod postgres;
pub mod roster;
pub mod session;
mod ssh;
pub mod store;

use std::collections::HashMap;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Duration;

use crate::lesson::Pack;

pub use self::error::ClassroomError;

use self::log::Log;
use self::pool::Pool;
use self::roster::Roster;
use self::store::ClassStore;

/// `serve`'s options.
#[derive(Debug, Clone)]
pub struct Options {
    pub listen: SocketAddr,
    pub roster: Option<PathBuf>,
    pub data: Option<PathBuf>,
    pub database: Option<String>,
    pub pack: Option<PathBuf>,
    pub max_sessions: usize,
    pub max_per_student: usize,
    pub idle_timeout: Duration,
    pub host_key: Option<PathBuf>,
    /// Solver threads (default: the machine's cores).
    pub workers: Option<usize>,
    /// Read a PROXY protocol (v1) header first on every connection (behind HAProxy).
    pub proxy_protocol: bool,
    /// Test hook (feature `test-hooks` only): a session that receives exactly these bytes
    /// panics (to test that a panic ends that session only).
    #[cfg(feature = "test-hooks")]
    pub panic_on: Option<Vec<u8>>,
}

/// The limits that keep a class from slowing itself down.
#[derive(Debug, Clone)]
pub struct Limits {
    pub max_sessions: usize,
    pub max_per_student: usize,
    pub idle_timeout: Duration,
}

/// One live session, as the server tracks it.
#[derive(Debug)]
pub struct Live {
    pub student: String,
}

/// What every connection shares.
pub struct Class {
    pub roster: Roster,
    pub pack: Arc<Pack>,
    pub store: Arc<dyn ClassStore>,
    pub pool: Pool,
    pub log: Log,
    /// This server in the presence table: `ADDR:PORT/PID`.
    pub server_id: String,
    pub limits: Limits,
    pub sessions: Mutex<HashMap<u64, Live>>,
    pub stopping: AtomicBool,
    next_id: AtomicU64,
    #[cfg(feature = "test-hooks")]
    panic_on: Option<Vec<u8>>,
}

impl Class {
    pub fn sessions(&self) -> std::sync::MutexGuard<'_, HashMap<u64, Live>> {
        self.sessions.lock().unwrap_or_else(PoisonError::into_inner)
    }

    pub fn next_id(&self) -> u64 {
        self.next_id.fetch_add(1, Ordering::Relaxed)
    }

    /// The test hook of `Options::panic_on` (feature `test-hooks`; a no-op without it).
    #[allow(clippy::panic)]
    fn test_hook(&self, _bytes: &[u8]) {
        #[cfg(feature = "test-hooks")]
        if self.panic_on.as_deref() == Some(_bytes) {
            panic!("the test hook --panic-on fired");
        }
    }
}

/// The platform data directory of the classroom: `$XDG_DATA_HOME/suspension-lab/classroom`
/// (or `~/.local/share/...`).
pub fn default_data_dir() -> Option<PathBuf> {
    crate::progress::default_path().and_then(|p| p.parent().map(|d| d.join("classroom")))
}

/// Opens the store of `--database URL`, else SQLite `DATA/class.db`.
pub fn open_store(
    database: Option<&str>,
    data: &Path,
    rt: &tokio::runtime::Handle,
) -> Result<Arc<dyn ClassStore>, ClassroomError> {
    match database {
        Some(url) if url.starts_with("postgres://") || url.starts_with("postgresql://") => {
            Ok(Arc::new(postgres::Postgres::connect(url, rt.clone())?))
        }
        Some(url) => {
            let path = url.strip_prefix("sqlite://").unwrap_or(url);
            Ok(Arc::new(store::Sqlite::open(Path::new(path))?))
        }
        None => {
            create_dir(data)?;
            Ok(Arc::new(store::Sqlite::open(&data.join("class.db"))?))
        }
    }
}

fn create_dir(dir: &Path) -> Result<(), ClassroomError> {
    std::fs::create_dir_all(dir).map_err(|source| ClassroomError::CreateDir {
        dir: dir.to_path_buf(),
        source,
    })
}

/// The runtime the server (and a PostgreSQL store) runs on: two threads move the bytes.
pub fn runtime() -> Result<tokio::runtime::Runtime, ClassroomError> {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .thread_name("ssh")
        .enable_all()
        .build()
        .map_err(ClassroomError::Runtime)
}

fn data_dir(data: Option<&Path>) -> Result<PathBuf, ClassroomError> {
    data.map(Path::to_path_buf)
        .or_else(default_data_dir)
        .ok_or(ClassroomError::NoDataDir)
}

/// `serve`: runs until SIGTERM / SIGINT.
pub fn serve(opts: Options) -> Result<(), ClassroomError> {
    let data = data_dir(opts.data.as_deref())?;
    if !data.exists() {
        create_dir(&data)?;
        // the host key, the students' progress and addresses: for the server's user only
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let _ = std::fs::set_permissions(&data, std::fs::Permissions::from_mode(0o700));
        }
    }
    let roster_path = opts
        .roster
        .clone()
        .unwrap_or_else(|| data.join("roster.toml"));
    let roster = Roster::load(&roster_path)?;
    let pack = match &opts.pack {
        Some(d) => Pack::load(d).map_err(|source| ClassroomError::Pack {
            dir: d.clone(),
            source,
        })?,
        None => Pack::builtin().map_err(ClassroomError::BuiltinPack)?,
    };
    let key_path = opts
        .host_key
        .clone()
        .unwrap_or_else(|| data.join("host_key"));
    let key = hostkey::load_or_create(&key_path)?;
    let rt = runtime()?;
    let store = open_store(opts.database.as_deref(), &data, rt.handle())?;
    let log = Log::open(&data.join("serve.log"))?;
    let workers = opts.workers.unwrap_or_else(|| {
        std::thread::available_parallelism().map_or(2, std::num::NonZeroUsize::get)
    });
    let pool = Pool::start(workers).map_err(ClassroomError::Pool)?;
    let class = Arc::new(Class {
        roster,
        pack: Arc::new(pack),
        store,
        pool,
        log,
        server_id: format!("{}/{}", opts.listen, std::process::id()),
        limits: Limits {
            max_sessions: opts.max_sessions,
            max_per_student: opts.max_per_student,
            idle_timeout: opts.idle_timeout,
        },
        sessions: Mutex::new(HashMap::new()),
        stopping: AtomicBool::new(false),
        next_id: AtomicU64::new(1),
        #[cfg(feature = "test-hooks")]
        panic_on: opts.panic_on.clone(),
    });
    let _ = class.store.absent_server(&class.server_id);
    let result = rt.block_on(ssh::run(Arc::clone(&class), key, &opts));
    let _ = class.store.absent_server(&class.server_id);
    // the runtime's threads may still hold connections the clients have not closed
    rt.shutdown_timeout(Duration::from_secs(1));
    result
}

/// `serve --status`: who is connected, on which lesson and page, and how far.
pub fn status(data: Option<&Path>, database: Option<&str>) -> Result<String, ClassroomError> {
    let data = data_dir(data)?;
    if database.is_none() && !data.join("class.db").exists() {
        return Err(ClassroomError::NoDatabase(data));
    }
    let rt = runtime()?;
    let store = open_store(database, &data, rt.handle())?;
    let rows = store.presence()?;
    Ok(status_text(&rows))
}

/// Every record of the class's database (`grades --data DIR` / `--database URL`).
pub fn records(
    data: Option<&Path>,
    database: Option<&str>,
) -> Result<Vec<(crate::progress::Key, Vec<crate::progress::Event>)>, ClassroomError> {
    let data = data_dir(data)?;
    if database.is_none() && !data.join("class.db").exists() {
        return Err(ClassroomError::NoDatabase(data));
    }
    let rt = runtime()?;
    let store = open_store(database, &data, rt.handle())?;
    let mut out = Vec::new();
    for key in store.keys()? {
        let events = store.load(&key)?;
        out.push((key, events));
    }
    Ok(out)
}

/// The status table.
pub fn status_text(rows: &[store::Presence]) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    if rows.is_empty() {
        s.push_str("nobody is connected\n");
        return s;
    }
    let _ = writeln!(
        s,
        "{:<12} {:<20} {:<22} {:<24} {:>7} {:>9}  since",
        "student", "name", "from", "lesson", "page", "correct"
    );
    for p in rows {
        let page = p.page.map_or("-".into(), |(a, b)| format!("{a}/{b}"));
        let _ = writeln!(
            s,
            "{:<12} {:<20} {:<22} {:<24} {:>7} {:>9}  {}",
            crate::report::sanitize(&p.student),
            crate::report::sanitize(&p.name),
            crate::report::sanitize(&p.addr),
            crate::report::sanitize(p.lesson.as_deref().unwrap_or("(home)")),
            page,
            format!("{}/{}", p.correct, p.questions),
            p.connected_at
        );
    }
    let _ = writeln!(s, "{} session(s)", rows.len());
    s
}
