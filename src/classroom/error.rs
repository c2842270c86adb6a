//! The classroom server's errors, one enum per concern, each cause kept as its `source`. The
//! messages are the ones the server prints and logs, word for word.

use std::path::PathBuf;

use crate::lesson::LoadError;
use crate::progress::StoreError;

/// Why the server, `serve --status` or `grades --data` cannot start.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ClassroomError {
    #[error("no data directory is known (no home directory): give --data DIR")]
    NoDataDir,
    #[error("cannot create {}: {source}", .dir.display())]
    CreateDir {
        dir: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The data directory (named) has no `class.db`.
    #[error("{} holds no class database (class.db); is it `serve --data`?", .0.display())]
    NoDatabase(PathBuf),
    /// (Boxed, as `HostKey`: the key parser's errors are large.)
    #[error(transparent)]
    Roster(Box<RosterFileError>),
    #[error("the pack {} does not load (run `suspension-lab check {}`):\n{source}", .dir.display(), .dir.display())]
    Pack {
        dir: PathBuf,
        #[source]
        source: LoadError,
    },
    #[error("the built-in pack does not load: {0}")]
    BuiltinPack(#[source] LoadError),
    #[error(transparent)]
    HostKey(Box<HostKeyError>),
    #[error("cannot start the async runtime: {0}")]
    Runtime(#[source] std::io::Error),
    #[error(transparent)]
    Store(#[from] StoreError),
    #[error("cannot open the log {}: {source}", .path.display())]
    Log {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot start the solver threads: {0}")]
    Pool(#[source] std::io::Error),
    #[error("cannot listen on {addr}: {source}")]
    Listen {
        addr: std::net::SocketAddr,
        #[source]
        source: std::io::Error,
    },
    /// The SIGTERM / SIGINT handlers cannot be installed.
    #[error("{0}")]
    Signal(#[source] std::io::Error),
}

impl From<RosterFileError> for ClassroomError {
    fn from(e: RosterFileError) -> ClassroomError {
        ClassroomError::Roster(Box::new(e))
    }
}

impl From<HostKeyError> for ClassroomError {
    fn from(e: HostKeyError) -> ClassroomError {
        ClassroomError::HostKey(Box::new(e))
    }
}

/// Why a roster file cannot be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RosterFileError {
    #[error("cannot read the roster {}: {source}", .path.display())]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// What is wrong in the roster at `path`.
    #[error("{}: {source}", .path.display())]
    Invalid {
        path: PathBuf,
        #[source]
        source: RosterError,
    },
}

/// What is wrong in a roster's text.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RosterError {
    /// Not TOML, or not a roster's keys (boxed: the parser's error is large).
    #[error("{0}")]
    Toml(#[source] Box<toml::de::Error>),
    /// The id as written.
    #[error("the id {0:?} is not usable (1 to 64 characters, no control characters)")]
    BadId(String),
    #[error("the id '{0}' is in the roster twice")]
    IdTwice(String),
    #[error("'{0}' has no keys")]
    NoKeys(String),
    /// Key `n` (1-based) of `id`.
    #[error("key {n} of '{id}' is not an OpenSSH public key line ({source})")]
    BadKey {
        n: usize,
        id: String,
        #[source]
        source: russh::keys::ssh_key::Error,
    },
    /// Key `n` of `id` is also a key of `other`.
    #[error(
        "key {n} of '{id}' is also a key of '{other}': a key decides who logs in, so it may belong to one person only"
    )]
    SharedKey { n: usize, id: String, other: String },
}

/// Why the host key cannot be loaded or created.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum HostKeyError {
    #[error("cannot read the host key {}: {source}", .path.display())]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The file's permission bits.
    #[error("the host key {} may be read by others (mode {mode:o}); `chmod 600` it", .path.display())]
    Exposed { path: PathBuf, mode: u32 },
    #[error("the host key {} is not an OpenSSH private key: {source}", .path.display())]
    NotAKey {
        path: PathBuf,
        #[source]
        source: russh::keys::ssh_key::Error,
    },
    #[error("cannot read random bytes for a host key: {0}")]
    Random(#[source] std::io::Error),
    #[error("cannot make a host key: {0}")]
    Make(#[source] russh::keys::ssh_key::Error),
    #[error("cannot encode the host key: {0}")]
    Encode(#[source] russh::keys::ssh_key::Error),
    #[error("cannot create {}: {source}", .dir.display())]
    CreateDir {
        dir: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot create the host key {}: {source}", .path.display())]
    Create {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("cannot write the host key {}: {source}", .path.display())]
    Write {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// Why a connection's PROXY protocol header is refused.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ProxyError {
    #[error("{0}")]
    Read(#[source] std::io::Error),
    #[error("a PROXY header longer than 107 bytes")]
    TooLong,
    #[error("no PROXY header within 5 s")]
    Timeout,
    #[error("not a PROXY protocol v1 header")]
    NotProxy,
}

/// Why a channel's lab or status shell does not start (logged as the refusal's reason).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ChannelError {
    #[error("no such channel")]
    NoChannel,
    #[error("this channel already runs something")]
    Busy,
    #[error("cannot start the session: {0}")]
    Thread(#[source] std::io::Error),
}

/// Why a student's lab session ends with an error.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SessionError {
    #[error("cannot load the progress of {student}: {source}")]
    Progress {
        student: String,
        #[source]
        source: StoreError,
    },
    /// Drawing to the session's terminal failed.
    #[error("{0}")]
    Terminal(#[from] std::io::Error),
}
