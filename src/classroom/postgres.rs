//! The store on PostgreSQL (`--database postgres://...`), so that several `serve`s behind one
//! TCP load balancer share one class. It uses the async client (tokio-postgres) on the
//! server's runtime; the blocking [`ClassStore`] calls come from session threads (never from
//! a runtime thread) and wait with `Handle::block_on`, so no runtime thread ever blocks on
//! the database. A commit reads the stored row `FOR UPDATE` in the same transaction, so two
//! servers committing for one student serialise on that row and both changes count.
//!
//! One connection, reopened when it breaks (a database restart costs the calls made while it
//! is down an error, shown to the student as "progress NOT saved", and nothing else).

use tokio::runtime::Handle;
use tokio_postgres::{Client, NoTls};

use crate::lesson::progress::Progress;

use super::store::{decode, encode, merge, ClassStore, Presence};

const SCHEMA: &str = "
CREATE TABLE IF NOT EXISTS progress (
    student TEXT NOT NULL,
    pack TEXT NOT NULL,
    doc TEXT NOT NULL,
    updated_at TEXT NOT NULL,
    PRIMARY KEY (student, pack)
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
    rt: Handle,
    client: tokio::sync::Mutex<Option<Client>>,
}

fn pg(e: tokio_postgres::Error) -> String {
    // the error's source carries the server's message
    match std::error::Error::source(&e) {
        Some(s) => format!("database error: {e}: {s}"),
        None => format!("database error: {e}"),
    }
}

async fn open(url: &str) -> Result<Client, String> {
    let (client, conn) = tokio_postgres::connect(url, NoTls)
        .await
        .map_err(|e| format!("cannot connect to the database: {}", pg(e)))?;
    tokio::spawn(async move {
        // Err: the connection broke; the next call reconnects
        let _ = conn.await;
    });
    client.batch_execute(SCHEMA).await.map_err(pg)?;
    Ok(client)
}

impl Postgres {
    /// Connects (on `rt`) and creates the tables when missing. Call from outside the runtime.
    pub fn connect(url: &str, rt: Handle) -> Result<Postgres, String> {
        let client = block(&rt, open(url))?;
        Ok(Postgres {
            url: url.to_string(),
            rt,
            client: tokio::sync::Mutex::new(Some(client)),
        })
    }

    /// Runs `f` with a live connection (reconnecting once when the connection is gone).
    fn with<T>(
        &self,
        f: impl for<'c> AsyncFnOnce(&'c mut Client) -> Result<T, String>,
    ) -> Result<T, String> {
        block(&self.rt, async {
            let mut guard = self.client.lock().await;
            let alive = guard.as_ref().is_some_and(|c| !c.is_closed());
            if !alive {
                *guard = Some(open(&self.url).await?);
            }
            match guard.as_mut() {
                Some(c) => f(c).await,
                None => Err("no database connection".into()),
            }
        })
    }
}

/// Waits for `fut` on the runtime from a thread outside it. Called on a runtime thread (a
/// bug), it refuses instead of panicking.
fn block<T>(
    rt: &Handle,
    fut: impl std::future::Future<Output = Result<T, String>>,
) -> Result<T, String> {
    if Handle::try_current().is_ok() {
        return Err("internal error: a blocking database call on an async thread".into());
    }
    rt.block_on(fut)
}

impl ClassStore for Postgres {
    fn load(&self, student: &str, pack: &str) -> Result<Progress, String> {
        let (student, pack) = (student.to_string(), pack.to_string());
        self.with(async move |c: &mut Client| {
            let row = c
                .query_opt(
                    "SELECT doc FROM progress WHERE student = $1 AND pack = $2",
                    &[&student, &pack],
                )
                .await
                .map_err(pg)?;
            match row {
                Some(r) => decode(&r.try_get::<_, String>(0).map_err(pg)?),
                None => Ok(Progress::default()),
            }
        })
    }

    fn commit(
        &self,
        student: &str,
        pack: &str,
        before: &Progress,
        after: &Progress,
    ) -> Result<Progress, String> {
        let (student, pack) = (student.to_string(), pack.to_string());
        self.with(async move |c: &mut Client| {
            let tx = c.transaction().await.map_err(pg)?;
            let now = crate::lesson::progress::now_rfc3339();
            let empty = encode(&Progress::default())?;
            tx.execute(
                "INSERT INTO progress (student, pack, doc, updated_at) VALUES ($1, $2, $3, $4)
                 ON CONFLICT (student, pack) DO NOTHING",
                &[&student, &pack, &empty, &now],
            )
            .await
            .map_err(pg)?;
            let row = tx
                .query_one(
                    "SELECT doc FROM progress WHERE student = $1 AND pack = $2 FOR UPDATE",
                    &[&student, &pack],
                )
                .await
                .map_err(pg)?;
            let stored = decode(&row.try_get::<_, String>(0).map_err(pg)?)?;
            let merged = merge(&stored, before, after);
            tx.execute(
                "UPDATE progress SET doc = $3, updated_at = $4 WHERE student = $1 AND pack = $2",
                &[&student, &pack, &encode(&merged)?, &now],
            )
            .await
            .map_err(pg)?;
            tx.commit().await.map_err(pg)?;
            Ok(merged)
        })
    }

    fn all(&self) -> Result<Vec<(String, String, Progress)>, String> {
        self.with(async move |c: &mut Client| {
            let rows = c
                .query(
                    "SELECT student, pack, doc FROM progress ORDER BY student, pack",
                    &[],
                )
                .await
                .map_err(pg)?;
            let mut out = Vec::new();
            for r in rows {
                out.push((
                    r.try_get(0).map_err(pg)?,
                    r.try_get(1).map_err(pg)?,
                    decode(&r.try_get::<_, String>(2).map_err(pg)?)?,
                ));
            }
            Ok(out)
        })
    }

    fn present(&self, p: &Presence) -> Result<(), String> {
        let doc = serde_json::to_string(p).map_err(|e| e.to_string())?;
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

    fn absent(&self, server: &str, session: u64) -> Result<(), String> {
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

    fn absent_server(&self, server: &str) -> Result<(), String> {
        let server = server.to_string();
        self.with(async move |c: &mut Client| {
            c.execute("DELETE FROM presence WHERE server = $1", &[&server])
                .await
                .map_err(pg)?;
            Ok(())
        })
    }

    fn presence(&self) -> Result<Vec<Presence>, String> {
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
                out.push(
                    serde_json::from_str(&d)
                        .map_err(|e| format!("a presence row does not parse: {e}"))?,
                );
            }
            Ok(out)
        })
    }
}
