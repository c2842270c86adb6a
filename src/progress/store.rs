//! The one store interface: the local file ([`super::FileStore`]), and the classroom server's
//! SQLite and PostgreSQL back ends, all keep logs of [`Event`]s by [`Key`].

use super::{merge, Event, Key};
use std::collections::BTreeMap;
use std::sync::Mutex;

/// What can go wrong in a store. Messages say what is wrong and what to do.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StoreError {
    /// Reading or writing failed (`what` names the file or database).
    #[error("{what}: {source}")]
    Io {
        what: String,
        #[source]
        source: std::io::Error,
    },
    /// The stored data cannot be used (not UTF-8, not progress JSON, unknown fields...). The
    /// data is left as it was.
    #[error("{what} is not usable progress: {detail}")]
    Corrupt { what: String, detail: String },
    /// Written by a newer build.
    #[error("{what} has format_version {found}; this build reads {supported} and older (update suspension-lab)")]
    Version {
        what: String,
        found: u64,
        supported: u32,
    },
    /// What would be written is larger than its reader accepts (even compacted): nothing
    /// was written.
    #[error("{what} would be {bytes} bytes, over the {limit} bytes it may have, even with every log compacted; nothing was written (grade and archive this file, then start a new one with --progress FILE)")]
    TooLarge {
        what: String,
        bytes: u64,
        limit: u64,
    },
    /// Another writer holds the store too long.
    #[error("{what} is locked by another session; try again")]
    Locked { what: String },
    /// A database back end's own error.
    #[error("{0}")]
    Backend(String),
}

/// A store of progress logs: append events to a record, load a record, list the records (for
/// the gradebook). Appending merges by event (`(session, seq)` identifies an event), so two
/// sessions writing one record lose nothing and appending the same events twice is harmless.
pub trait ProgressStore: Send + Sync + std::fmt::Debug {
    /// Adds `events` to `key`'s log.
    fn append(&self, key: &Key, events: &[Event]) -> Result<(), StoreError>;
    /// `key`'s log, in order (empty when there is none).
    fn load(&self, key: &Key) -> Result<Vec<Event>, StoreError>;
    /// Every key with a log.
    fn keys(&self) -> Result<Vec<Key>, StoreError>;
    /// Where the store is, for messages (a path, a database URL without its password).
    fn describe(&self) -> String;
}

/// A store in memory (tests; a reference for other back ends).
#[derive(Debug, Default)]
pub struct MemoryStore {
    logs: Mutex<BTreeMap<Key, Vec<Event>>>,
}

impl ProgressStore for MemoryStore {
    fn append(&self, key: &Key, events: &[Event]) -> Result<(), StoreError> {
        let mut logs = self
            .logs
            .lock()
            .map_err(|_| StoreError::Backend("the memory store was poisoned".into()))?;
        let log = logs.entry(key.clone()).or_default();
        *log = merge(log, events);
        Ok(())
    }

    fn load(&self, key: &Key) -> Result<Vec<Event>, StoreError> {
        let logs = self
            .logs
            .lock()
            .map_err(|_| StoreError::Backend("the memory store was poisoned".into()))?;
        Ok(logs.get(key).cloned().unwrap_or_default())
    }

    fn keys(&self) -> Result<Vec<Key>, StoreError> {
        let logs = self
            .logs
            .lock()
            .map_err(|_| StoreError::Backend("the memory store was poisoned".into()))?;
        Ok(logs.keys().cloned().collect())
    }

    fn describe(&self) -> String {
        "progress in memory".into()
    }
}
