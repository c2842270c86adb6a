//! The store on PostgreSQL (`--database postgres://...`), so that several `serve`s behind one
//! TCP load balancer share one class. It uses the async client (tokio-postgres) on the
//! server's runtime; the blocking store calls come from session threads (never from a
//! runtime thread) and wait with `Handle::block_on`, so no runtime thread ever blocks on the
//! database. Events are rows keyed by (student, pack, version, session, seq), inserted with
//! `ON CONFLICT DO NOTHING`: two servers appending for one student both count.
//!
//! One connection, reopened when it breaks (a database restart costs the calls made while it
//! is down an error, shown to the student as "progress NOT saved", and nothing else).

use tokio::runtime::Handle;
use tokio_postgres::{Client, NoTls};

use crate::progress::{Event, Key, ProgressStore, StoreError};

use super::store::{decode, encode, ClassStore, Presence};

const SCHEMA: &str = "
CREATE TABLE IF NOT EXISTS events (
    student TEXT NOT NULL,
    pack TEXT NOT NULL,
    version TEXT NOT NULL,
    session TEXT NOT NULL,
    seq BIGINT NOT NULL,
    at TEXT NOT NULL,
    doc TEXT NOT NULL,
    PRIMARY KEY (student, pack, version, session, seq)
);
CREATE TABLE IF NOT EXISTS presence (
    server TEXT NOT NULL,
    session BIGINT NOT NULL,
    student TEXT NOT NULL,
    doc TEXT NOT NULL,
    PRIMARY KEY (server, session)
);
";

/// The PostgreSQL store.
pub struct Postgres {
    url: String,
    /// The URL without its password, for messages.
    shown: String,
    rt: Handle,
    client: tokio::sync::Mutex<Option<Client>>,
}

fn pg(e: tokio_postgres::Error) -> StoreError {
    // the error's source carries the server's message
    StoreError::Backend(match std::error::Error::source(&e) {
        Some(s) => format!("database error: {e}: {s}"),
        None => format!("database error: {e}"),
    })
}

/// `postgres://user:secret@host/db` → `postgres://user@host/db`.
fn without_password(url: &str) -> String {
    match (url.find("://"), url.rfind('@')) {
        (Some(s), Some(at)) if at > s => {
            let creds = &url[s + 3..at];
            let user = creds.split(':').next().unwrap_or("");
            format!("{}{}{}", &url[..s + 3], user, &url[at..])
        }
        _ => url.to_string(),
    }
}

impl std::fmt::Debug for Postgres {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Postgres({})", self.shown)
    }
}

async fn open(url: &str) -> Result<Client, StoreError> {
    let (client, conn) = tokio_postgres::connect(url, NoTls)
        .await
        .map_err(|e| StoreError::Backend(format!("cannot connect to the database: {}", pg(e))))?;
    tokio::spawn(async move {
        // Err: the connection broke; the next call reconnects
        let _ = conn.await;
    });
    client.batch_execute(SCHEMA).await.map_err(pg)?;
    Ok(client)
}

impl Postgres {
    /// Connects (on `rt`) and creates the tables when missing. Call from outside the runtime.
    pub fn connect(url: &str, rt: Handle) -> Result<Postgres, StoreError> {
        let client = block(&rt, open(url))?;
        Ok(Postgres {
            url: url.to_string(),
            shown: without_password(url),
            rt,
            client: tokio::sync::Mutex::new(Some(client)),
        })
    }

    /// Runs `f` with a live connection (reconnecting once when the connection is gone).
    fn with<T>(
        &self,
        f: impl for<'c> AsyncFnOnce(&'c mut Client) -> Result<T, StoreError>,
    ) -> Result<T, StoreError> {
        block(&self.rt, async {
            let mut guard = self.client.lock().await;
            let alive = guard.as_ref().is_some_and(|c| !c.is_closed());
            if !alive {
                *guard = Some(open(&self.url).await?);
            }
            match guard.as_mut() {
                Some(c) => f(c).await,
                None => Err(StoreError::Backend("no database connection".into())),
            }
        })
    }
}

/// Waits for `fut` on the runtime from a thread outside it (a session thread, a
/// `spawn_blocking` task, the command line); never called from an async task.
fn block<T>(
    rt: &Handle,
    fut: impl std::future::Future<Output = Result<T, StoreError>>,
) -> Result<T, StoreError> {
    rt.block_on(fut)
}

impl ProgressStore for Postgres {
    fn append(&self, key: &Key, events: &[Event]) -> Result<(), StoreError> {
        let key = key.clone();
        let mut rows = Vec::with_capacity(events.len());
        for e in events {
            rows.push((e.session.clone(), e.seq as i64, e.at.clone(), encode(e)?));
        }
        self.with(async move |c: &mut Client| {
            let tx = c.transaction().await.map_err(pg)?;
            let st = tx
                .prepare(
                    "INSERT INTO events (student, pack, version, session, seq, at, doc)
                     VALUES ($1, $2, $3, $4, $5, $6, $7) ON CONFLICT DO NOTHING",
                )
                .await
                .map_err(pg)?;
            for (session, seq, at, doc) in &rows {
                tx.execute(
                    &st,
                    &[&key.student, &key.pack, &key.version, session, seq, at, doc],
                )
                .await
                .map_err(pg)?;
            }
            tx.commit().await.map_err(pg)
        })
    }

    fn load(&self, key: &Key) -> Result<Vec<Event>, StoreError> {
        let key = key.clone();
        let what = format!("{key} in {}", self.shown);
        self.with(async move |c: &mut Client| {
            let rows = c
                .query(
                    "SELECT doc FROM events WHERE student = $1 AND pack = $2 AND version = $3
                     ORDER BY at, session, seq",
                    &[&key.student, &key.pack, &key.version],
                )
                .await
                .map_err(pg)?;
            let mut out = Vec::with_capacity(rows.len());
            for r in rows {
                out.push(decode(&what, &r.try_get::<_, String>(0).map_err(pg)?)?);
            }
            Ok(out)
        })
    }

    fn keys(&self) -> Result<Vec<Key>, StoreError> {
        self.with(async move |c: &mut Client| {
            let rows = c
                .query(
                    "SELECT DISTINCT student, pack, version FROM events ORDER BY 1, 2, 3",
                    &[],
                )
                .await
                .map_err(pg)?;
            let mut out = Vec::with_capacity(rows.len());
            for r in rows {
                out.push(Key {
                    student: r.try_get(0).map_err(pg)?,
                    pack: r.try_get(1).map_err(pg)?,
                    version: r.try_get(2).map_err(pg)?,
                });
            }
            Ok(out)
        })
    }

    fn describe(&self) -> String {
        format!("the class database {}", self.shown)
    }
}

impl ClassStore for Postgres {
    fn present(&self, p: &Presence) -> Result<(), StoreError> {
        let doc = serde_json::to_string(p).map_err(|e| StoreError::Backend(e.to_string()))?;
        let (server, session, student) = (p.server.clone(), p.session as i64, p.student.clone());
        self.with(async move |c: &mut Client| {
            c.execute(
                "INSERT INTO presence (server, session, student, doc) VALUES ($1, $2, $3, $4)
                 ON CONFLICT (server, session) DO UPDATE SET doc = excluded.doc",
                &[&server, &session, &student, &doc],
            )
            .await
            .map_err(pg)?;
            Ok(())
        })
    }

    fn absent(&self, server: &str, session: u64) -> Result<(), StoreError> {
        let (server, session) = (server.to_string(), session as i64);
        self.with(async move |c: &mut Client| {
            c.execute(
                "DELETE FROM presence WHERE server = $1 AND session = $2",
                &[&server, &session],
            )
            .await
            .map_err(pg)?;
            Ok(())
        })
    }

    fn absent_server(&self, server: &str) -> Result<(), StoreError> {
        let server = server.to_string();
        self.with(async move |c: &mut Client| {
            c.execute("DELETE FROM presence WHERE server = $1", &[&server])
                .await
                .map_err(pg)?;
            Ok(())
        })
    }

    fn presence(&self) -> Result<Vec<Presence>, StoreError> {
        self.with(async move |c: &mut Client| {
            let rows = c
                .query(
                    "SELECT doc FROM presence ORDER BY student, server, session",
                    &[],
                )
                .await
                .map_err(pg)?;
            let mut out = Vec::new();
            for r in rows {
                let d: String = r.try_get(0).map_err(pg)?;
                out.push(serde_json::from_str(&d).map_err(|e| StoreError::Corrupt {
                    what: "a presence row".into(),
                    detail: e.to_string(),
                })?);
            }
            Ok(out)
        })
    }
}
