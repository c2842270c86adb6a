//! Where the class's progress lives: the progress log's one store interface
//! ([`ProgressStore`]: append events, load a record, list the records) on SQLite (the
//! default, a file in `--data`) or PostgreSQL (`--database postgres://...`, shared by several
//! servers), plus the presence table of the instructor's status ([`ClassStore`]).
//!
//! A record is stored as its events, one row each, keyed by (student, pack, version, session,
//! seq): appending inserts and ignores rows already there, so two sessions of one student (on
//! one server or two) both count, in any order, and appending twice is harmless — the merge
//! by events of `progress::merge`, done by the database. Every call blocks until the database
//! has committed (SQLite `synchronous = FULL`): the store is called from session threads
//! (never from the async SSH tasks), and the app draws the frame that follows a change only
//! after its save returned.
//!
//! The presence table says who is connected where (the instructor's `serve --status`): one
//! row a session, written when it opens and when its lesson, page or credit changes, and
//! removed when it ends.

use std::path::Path;
use std::sync::{Mutex, PoisonError};

use rusqlite::{params, Connection};
use serde::{Deserialize, Serialize};

use crate::progress::{Event, Key, ProgressStore, StoreError};

/// One connected session, as `serve --status` shows it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Presence {
    /// Which `serve` (host:port and process id), so several servers share one table.
    pub server: String,
    pub session: u64,
    pub student: String,
    pub name: String,
    pub addr: String,
    /// The lesson on screen (None: the pack home or a sandbox).
    pub lesson: Option<String>,
    /// The page (1-based) and how many, of that lesson.
    pub page: Option<(usize, usize)>,
    /// Questions answered correctly in the whole pack, and how many there are.
    pub correct: usize,
    pub questions: usize,
    /// UTC, RFC 3339.
    pub connected_at: String,
    pub seen_at: String,
}

/// The class's progress (the progress store) and presence. Every method blocks until the
/// database answered.
pub trait ClassStore: ProgressStore {
    /// Writes (inserts or replaces) a session's presence row.
    fn present(&self, p: &Presence) -> Result<(), StoreError>;
    /// Removes a session's presence row.
    fn absent(&self, server: &str, session: u64) -> Result<(), StoreError>;
    /// Removes every row of a server (it starts, or stops).
    fn absent_server(&self, server: &str) -> Result<(), StoreError>;
    /// Who is connected, sorted by student.
    fn presence(&self) -> Result<Vec<Presence>, StoreError>;
}

/// An event as stored (its JSON).
pub fn encode(e: &Event) -> Result<String, StoreError> {
    serde_json::to_string(e)
        .map_err(|x| StoreError::Backend(format!("cannot encode an event: {x}")))
}

/// A stored event.
pub fn decode(what: &str, json: &str) -> Result<Event, StoreError> {
    serde_json::from_str(json).map_err(|x| StoreError::Corrupt {
        what: what.to_string(),
        detail: format!("an event does not parse ({x})"),
    })
}

/// The SQLite store: one file, WAL mode, `synchronous = FULL` (a commit is on disk when it
/// returns), one connection behind a mutex (SQLite serialises writers anyway).
pub struct Sqlite {
    conn: Mutex<Connection>,
    path: String,
}

const SQLITE_SCHEMA: &str = "
CREATE TABLE IF NOT EXISTS events (
    student TEXT NOT NULL,
    pack TEXT NOT NULL,
    version TEXT NOT NULL,
    session TEXT NOT NULL,
    seq INTEGER NOT NULL,
    at TEXT NOT NULL,
    doc TEXT NOT NULL,
    PRIMARY KEY (student, pack, version, session, seq)
);
CREATE TABLE IF NOT EXISTS presence (
    server TEXT NOT NULL,
    session INTEGER NOT NULL,
    student TEXT NOT NULL,
    doc TEXT NOT NULL,
    PRIMARY KEY (server, session)
);
";

fn sql(e: rusqlite::Error) -> StoreError {
    StoreError::Backend(format!("database error: {e}"))
}

impl Sqlite {
    /// Opens (creating) the database at `path`.
    pub fn open(path: &Path) -> Result<Sqlite, StoreError> {
        let conn = Connection::open(path).map_err(|e| {
            StoreError::Backend(format!("cannot open the database {}: {e}", path.display()))
        })?;
        conn.busy_timeout(std::time::Duration::from_secs(10))
            .map_err(sql)?;
        conn.pragma_update(None, "journal_mode", "WAL")
            .map_err(sql)?;
        conn.pragma_update(None, "synchronous", "FULL")
            .map_err(sql)?;
        conn.execute_batch(SQLITE_SCHEMA).map_err(sql)?;
        Ok(Sqlite {
            conn: Mutex::new(conn),
            path: path.display().to_string(),
        })
    }

    fn conn(&self) -> std::sync::MutexGuard<'_, Connection> {
        self.conn.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

impl std::fmt::Debug for Sqlite {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Sqlite({})", self.path)
    }
}

impl ProgressStore for Sqlite {
    fn append(&self, key: &Key, events: &[Event]) -> Result<(), StoreError> {
        let mut conn = self.conn();
        let tx = conn.transaction().map_err(sql)?;
        {
            let mut st = tx
                .prepare_cached(
                    "INSERT OR IGNORE INTO events (student, pack, version, session, seq, at, doc)
                     VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)",
                )
                .map_err(sql)?;
            for e in events {
                st.execute(params![
                    key.student,
                    key.pack,
                    key.version,
                    e.session,
                    e.seq as i64,
                    e.at,
                    encode(e)?
                ])
                .map_err(sql)?;
            }
        }
        tx.commit().map_err(sql)
    }

    fn load(&self, key: &Key) -> Result<Vec<Event>, StoreError> {
        let conn = self.conn();
        let mut st = conn
            .prepare_cached(
                "SELECT doc FROM events WHERE student = ?1 AND pack = ?2 AND version = ?3
                 ORDER BY at, session, seq",
            )
            .map_err(sql)?;
        let rows = st
            .query_map(params![key.student, key.pack, key.version], |r| {
                r.get::<_, String>(0)
            })
            .map_err(sql)?;
        let what = format!("{} in {}", key, self.path);
        let mut out = Vec::new();
        for row in rows {
            out.push(decode(&what, &row.map_err(sql)?)?);
        }
        Ok(out)
    }

    fn keys(&self) -> Result<Vec<Key>, StoreError> {
        let conn = self.conn();
        let mut st = conn
            .prepare("SELECT DISTINCT student, pack, version FROM events ORDER BY 1, 2, 3")
            .map_err(sql)?;
        let rows = st
            .query_map([], |r| {
                Ok(Key {
                    student: r.get(0)?,
                    pack: r.get(1)?,
                    version: r.get(2)?,
                })
            })
            .map_err(sql)?;
        rows.map(|r| r.map_err(sql)).collect()
    }

    fn describe(&self) -> String {
        format!("the class database {}", self.path)
    }
}

impl ClassStore for Sqlite {
    fn present(&self, p: &Presence) -> Result<(), StoreError> {
        let doc = serde_json::to_string(p).map_err(|e| StoreError::Backend(e.to_string()))?;
        self.conn()
            .execute(
                "INSERT OR REPLACE INTO presence (server, session, student, doc)
                 VALUES (?1, ?2, ?3, ?4)",
                params![p.server, p.session as i64, p.student, doc],
            )
            .map_err(sql)?;
        Ok(())
    }

    fn absent(&self, server: &str, session: u64) -> Result<(), StoreError> {
        self.conn()
            .execute(
                "DELETE FROM presence WHERE server = ?1 AND session = ?2",
                params![server, session as i64],
            )
            .map_err(sql)?;
        Ok(())
    }

    fn absent_server(&self, server: &str) -> Result<(), StoreError> {
        self.conn()
            .execute("DELETE FROM presence WHERE server = ?1", params![server])
            .map_err(sql)?;
        Ok(())
    }

    fn presence(&self) -> Result<Vec<Presence>, StoreError> {
        let conn = self.conn();
        let mut st = conn
            .prepare("SELECT doc FROM presence ORDER BY student, server, session")
            .map_err(sql)?;
        let rows = st.query_map([], |r| r.get::<_, String>(0)).map_err(sql)?;
        let mut out = Vec::new();
        for row in rows {
            let d = row.map_err(sql)?;
            out.push(serde_json::from_str(&d).map_err(|e| StoreError::Corrupt {
                what: "a presence row".into(),
                detail: e.to_string(),
            })?);
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::progress::Progress;

    /// Two sessions of one student append to one record; both count, and appending the same
    /// events twice changes nothing.
    #[test]
    fn sqlite_merges_sessions_by_event() {
        let dir = std::env::temp_dir().join(format!("sl-store-unit-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temp dir");
        let db = Sqlite::open(&dir.join("class.db")).expect("open");
        let key = Key::new("s1", "pack", "1");
        let mut a = Progress::new(key.clone());
        let mut b = Progress::new(key.clone());
        a.record_attempt("l1", "q1", false);
        b.record_attempt("l1", "q1", true);
        a.flush(&db).expect("flush a");
        b.flush(&db).expect("flush b");
        db.append(&key, b.events()).expect("again");
        let got = Progress::load(&db, key.clone()).expect("load");
        let q = &got.lessons["l1"].questions["q1"];
        assert_eq!(q.attempts, 2);
        assert!(q.correct);
        assert_eq!(db.keys().expect("keys"), vec![key]);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
