//! Where the class's progress lives: one interface ([`ClassStore`]), on SQLite (the default,
//! a file in `--data`) or PostgreSQL (`--database postgres://...`, shared by several servers).
//!
//! A session never writes its whole progress over the stored one: it commits what it changed
//! since its last commit ([`merge`]: attempts and hints added, correct and completed kept once
//! set, the earliest first-correct time, the step it moved to), inside one transaction that
//! reads the stored row first. Two sessions of one student (on one server or two) therefore
//! both count, in any order. Every call blocks until the database has committed: the store is
//! called from session threads (never from the async SSH tasks), and the screen that follows a
//! change is drawn only after its commit returned.
//!
//! The presence table says who is connected where (the instructor's `serve --status`): one
//! row a session, written when it opens, when its lesson or page changes, and removed when it
//! ends.

use std::path::Path;
use std::sync::{Mutex, PoisonError};

use rusqlite::{params, Connection, OptionalExtension, TransactionBehavior};
use serde::{Deserialize, Serialize};

use crate::lesson::progress::{LessonProgress, Progress, QuestionProgress};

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

/// The class's progress and presence. Every method blocks until the database answered.
pub trait ClassStore: Send + Sync {
    /// A student's progress in a pack (empty when they have none).
    fn load(&self, student: &str, pack: &str) -> Result<Progress, String>;
    /// Commits what one session changed (`after` against `before`, what it last loaded or
    /// committed) onto the stored progress, atomically; returns the merged progress.
    fn commit(
        &self,
        student: &str,
        pack: &str,
        before: &Progress,
        after: &Progress,
    ) -> Result<Progress, String>;
    /// Every student's progress: (student, pack, progress), sorted by student then pack.
    fn all(&self) -> Result<Vec<(String, String, Progress)>, String>;
    /// Writes (inserts or replaces) a session's presence row.
    fn present(&self, p: &Presence) -> Result<(), String>;
    /// Removes a session's presence row.
    fn absent(&self, server: &str, session: u64) -> Result<(), String>;
    /// Removes every row of a server (it starts, or stops).
    fn absent_server(&self, server: &str) -> Result<(), String>;
    /// Who is connected, sorted by student.
    fn presence(&self) -> Result<Vec<Presence>, String>;
}

/// Applies one session's change (`after` against `before`) to `stored`: counts are added,
/// flags kept once set, the earliest first-correct time kept, the step set where it moved.
pub fn merge(stored: &Progress, before: &Progress, after: &Progress) -> Progress {
    let mut out = stored.clone();
    let empty_lesson = LessonProgress::default();
    let empty_question = QuestionProgress::default();
    for (lid, a) in &after.lessons {
        let b = before.lessons.get(lid).unwrap_or(&empty_lesson);
        if a == b {
            continue;
        }
        let o = out.lesson_mut(lid);
        if a.step != b.step {
            o.step = a.step;
        }
        o.completed |= a.completed && !b.completed;
        for (qid, qa) in &a.questions {
            let qb = b.questions.get(qid).unwrap_or(&empty_question);
            if qa == qb {
                continue;
            }
            let q = o.questions.entry(qid.clone()).or_default();
            q.attempts += qa.attempts.saturating_sub(qb.attempts);
            q.hints_used += qa.hints_used.saturating_sub(qb.hints_used);
            q.correct |= qa.correct;
            q.answered_at = match (&q.answered_at, &qa.answered_at) {
                // RFC 3339 UTC strings of one format compare as times
                (Some(x), Some(y)) => Some(x.min(y).clone()),
                (x, y) => x.clone().or_else(|| y.clone()),
            };
        }
    }
    out
}

/// Parses a stored progress document.
pub fn decode(json: &str) -> Result<Progress, String> {
    serde_json::from_str(json).map_err(|e| format!("a stored progress record does not parse: {e}"))
}

pub fn encode(p: &Progress) -> Result<String, String> {
    serde_json::to_string(p).map_err(|e| format!("cannot encode progress: {e}"))
}

/// The SQLite store: one file, WAL mode, `synchronous = FULL` (a commit is on disk when it
/// returns), one connection behind a mutex (SQLite serialises writers anyway).
pub struct Sqlite {
    conn: Mutex<Connection>,
}

const SQLITE_SCHEMA: &str = "
CREATE TABLE IF NOT EXISTS progress (
    student TEXT NOT NULL,
    pack TEXT NOT NULL,
    doc TEXT NOT NULL,
    updated_at TEXT NOT NULL,
    PRIMARY KEY (student, pack)
);
CREATE TABLE IF NOT EXISTS presence (
    server TEXT NOT NULL,
    session INTEGER NOT NULL,
    student TEXT NOT NULL,
    doc TEXT NOT NULL,
    PRIMARY KEY (server, session)
);
";

fn sql(e: rusqlite::Error) -> String {
    format!("database error: {e}")
}

impl Sqlite {
    /// Opens (creating) the database at `path`.
    pub fn open(path: &Path) -> Result<Sqlite, String> {
        let conn = Connection::open(path)
            .map_err(|e| format!("cannot open the database {}: {e}", path.display()))?;
        conn.busy_timeout(std::time::Duration::from_secs(10))
            .map_err(sql)?;
        conn.pragma_update(None, "journal_mode", "WAL")
            .map_err(sql)?;
        conn.pragma_update(None, "synchronous", "FULL")
            .map_err(sql)?;
        conn.execute_batch(SQLITE_SCHEMA).map_err(sql)?;
        Ok(Sqlite {
            conn: Mutex::new(conn),
        })
    }

    fn conn(&self) -> std::sync::MutexGuard<'_, Connection> {
        self.conn.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

impl ClassStore for Sqlite {
    fn load(&self, student: &str, pack: &str) -> Result<Progress, String> {
        let conn = self.conn();
        let doc: Option<String> = conn
            .query_row(
                "SELECT doc FROM progress WHERE student = ?1 AND pack = ?2",
                params![student, pack],
                |r| r.get(0),
            )
            .optional()
            .map_err(sql)?;
        doc.map_or_else(|| Ok(Progress::default()), |d| decode(&d))
    }

    fn commit(
        &self,
        student: &str,
        pack: &str,
        before: &Progress,
        after: &Progress,
    ) -> Result<Progress, String> {
        let mut conn = self.conn();
        let tx = conn
            .transaction_with_behavior(TransactionBehavior::Immediate)
            .map_err(sql)?;
        let doc: Option<String> = tx
            .query_row(
                "SELECT doc FROM progress WHERE student = ?1 AND pack = ?2",
                params![student, pack],
                |r| r.get(0),
            )
            .optional()
            .map_err(sql)?;
        let stored = doc.map_or_else(|| Ok(Progress::default()), |d| decode(&d))?;
        let merged = merge(&stored, before, after);
        tx.execute(
            "INSERT INTO progress (student, pack, doc, updated_at) VALUES (?1, ?2, ?3, ?4)
             ON CONFLICT (student, pack) DO UPDATE SET doc = excluded.doc,
             updated_at = excluded.updated_at",
            params![
                student,
                pack,
                encode(&merged)?,
                crate::lesson::progress::now_rfc3339()
            ],
        )
        .map_err(sql)?;
        tx.commit().map_err(sql)?;
        Ok(merged)
    }

    fn all(&self) -> Result<Vec<(String, String, Progress)>, String> {
        let conn = self.conn();
        let mut st = conn
            .prepare("SELECT student, pack, doc FROM progress ORDER BY student, pack")
            .map_err(sql)?;
        let rows = st
            .query_map([], |r| {
                Ok((
                    r.get::<_, String>(0)?,
                    r.get::<_, String>(1)?,
                    r.get::<_, String>(2)?,
                ))
            })
            .map_err(sql)?;
        let mut out = Vec::new();
        for row in rows {
            let (s, p, d) = row.map_err(sql)?;
            out.push((s, p, decode(&d)?));
        }
        Ok(out)
    }

    fn present(&self, p: &Presence) -> Result<(), String> {
        let doc = serde_json::to_string(p).map_err(|e| e.to_string())?;
        self.conn()
            .execute(
                "INSERT OR REPLACE INTO presence (server, session, student, doc)
                 VALUES (?1, ?2, ?3, ?4)",
                params![p.server, p.session as i64, p.student, doc],
            )
            .map_err(sql)?;
        Ok(())
    }

    fn absent(&self, server: &str, session: u64) -> Result<(), String> {
        self.conn()
            .execute(
                "DELETE FROM presence WHERE server = ?1 AND session = ?2",
                params![server, session as i64],
            )
            .map_err(sql)?;
        Ok(())
    }

    fn absent_server(&self, server: &str) -> Result<(), String> {
        self.conn()
            .execute("DELETE FROM presence WHERE server = ?1", params![server])
            .map_err(sql)?;
        Ok(())
    }

    fn presence(&self) -> Result<Vec<Presence>, String> {
        let conn = self.conn();
        let mut st = conn
            .prepare("SELECT doc FROM presence ORDER BY student, server, session")
            .map_err(sql)?;
        let rows = st.query_map([], |r| r.get::<_, String>(0)).map_err(sql)?;
        let mut out = Vec::new();
        for row in rows {
            let d = row.map_err(sql)?;
            out.push(
                serde_json::from_str(&d)
                    .map_err(|e| format!("a presence row does not parse: {e}"))?,
            );
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn attempt(p: &mut Progress, q: &str, correct: bool) {
        p.record_attempt("l1", q, correct);
    }

    /// Two sessions start from the same stored progress; each makes one attempt; both count.
    #[test]
    fn merge_adds_what_each_session_did() {
        let start = Progress::default();
        let mut a = start.clone();
        attempt(&mut a, "q1", false);
        let mut b = start.clone();
        attempt(&mut b, "q1", true);
        b.set_step("l1", 3);
        let after_a = merge(&start, &start, &a);
        let after_b = merge(&after_a, &start, &b);
        let q = &after_b.lessons["l1"].questions["q1"];
        assert_eq!(q.attempts, 2);
        assert!(q.correct);
        assert_eq!(after_b.lessons["l1"].step, 3);
        // a session that changed nothing leaves the stored progress alone
        assert_eq!(merge(&after_b, &a, &a), after_b);
    }

    #[test]
    fn sqlite_commits_and_merges() {
        let dir = std::env::temp_dir().join(format!("sl-store-unit-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temp dir");
        let db = Sqlite::open(&dir.join("class.db")).expect("open");
        let empty = Progress::default();
        let mut one = empty.clone();
        attempt(&mut one, "q1", false);
        db.commit("s1", "pack", &empty, &one).expect("commit");
        db.commit("s1", "pack", &empty, &one).expect("commit");
        let got = db.load("s1", "pack").expect("load");
        assert_eq!(got.lessons["l1"].questions["q1"].attempts, 2);
        assert_eq!(db.load("s2", "pack").expect("load"), empty);
        assert_eq!(db.all().expect("all").len(), 1);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
