//! The solver pool every session shares: a fixed number of worker threads (the class cannot
//! ask for more CPU than the server has), at most one job in flight per session, and a held
//! key coalesced: a new job of a panel replaces that panel's waiting job and cancels its
//! running one, so only the newest slider value is solved. Sessions are served in the order
//! their jobs arrived, skipping a session whose previous job still runs (one busy student
//! cannot starve the others).

use std::collections::{HashMap, VecDeque};
use std::sync::mpsc::{self, Sender};
use std::sync::{Arc, Condvar, Mutex, PoisonError};

use crate::tui::background::{Done, Job, Runner, Solver};

struct Waiting {
    session: u64,
    job: Job,
    reply: Sender<Done>,
}

#[derive(Default)]
struct Queue {
    waiting: VecDeque<Waiting>,
    /// session → (panel, cancel flag) of its job being solved.
    running: HashMap<u64, (u64, crate::cancel::Token)>,
    stop: bool,
}

type Shared = Arc<(Mutex<Queue>, Condvar)>;

/// The pool. Dropping it stops the workers after their current job.
pub struct Pool {
    shared: Shared,
    threads: usize,
}

impl Pool {
    /// A pool of `threads` workers (at least one).
    pub fn start(threads: usize) -> std::io::Result<Pool> {
        let shared: Shared = Arc::default();
        let threads = threads.max(1);
        for i in 0..threads {
            let theirs = Arc::clone(&shared);
            std::thread::Builder::new()
                .name(format!("solver-{i}"))
                .spawn(move || work(&theirs))?;
        }
        Ok(Pool { shared, threads })
    }

    /// How many workers.
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Queues a job of `session`; its results go to `reply`.
    pub fn submit(&self, session: u64, job: Job, reply: Sender<Done>) {
        submit(&self.shared, session, job, reply);
    }

    /// A [`Solver`] for one session's app: its jobs go to this pool.
    pub fn solver(&self, session: u64) -> Solver {
        let (tx, rx) = mpsc::channel();
        let shared = Arc::clone(&self.shared);
        Solver::Shared {
            submit: Box::new(move |job| submit(&shared, session, job, tx.clone())),
            done: rx,
        }
    }

    /// Jobs waiting (not yet started), for the status view and tests.
    pub fn waiting(&self) -> usize {
        lock(&self.shared).waiting.len()
    }

    /// Forgets a session's waiting jobs and cancels its running one (the session ended).
    pub fn forget(&self, session: u64) {
        let mut q = lock(&self.shared);
        q.waiting.retain(|w| w.session != session);
        if let Some((_, cancel)) = q.running.get(&session) {
            cancel.cancel();
        }
    }
}

impl Drop for Pool {
    fn drop(&mut self) {
        let mut q = lock(&self.shared);
        q.stop = true;
        q.waiting.clear();
        for (_, cancel) in q.running.values() {
            cancel.cancel();
        }
        self.shared.1.notify_all();
    }
}

fn lock(shared: &Shared) -> std::sync::MutexGuard<'_, Queue> {
    shared.0.lock().unwrap_or_else(PoisonError::into_inner)
}

fn submit(shared: &Shared, session: u64, job: Job, reply: Sender<Done>) {
    let mut q = lock(shared);
    if q.stop {
        return;
    }
    q.waiting
        .retain(|w| !(w.session == session && w.job.panel == job.panel));
    if let Some((panel, cancel)) = q.running.get(&session) {
        if *panel == job.panel {
            cancel.cancel();
        }
    }
    q.waiting.push_back(Waiting {
        session,
        job,
        reply,
    });
    shared.1.notify_one();
}

fn work(shared: &Shared) {
    let (_, wake) = &**shared;
    let mut runner = Runner::default();
    loop {
        let (w, cancel) = {
            let mut q = lock(shared);
            let next = loop {
                if q.stop {
                    return;
                }
                let free = q
                    .waiting
                    .iter()
                    .position(|w| !q.running.contains_key(&w.session));
                if let Some(i) = free {
                    break i;
                }
                q = wake.wait(q).unwrap_or_else(PoisonError::into_inner);
            };
            let Some(w) = q.waiting.remove(next) else {
                continue;
            };
            let cancel = crate::cancel::Token::new();
            q.running.insert(w.session, (w.job.panel, cancel.clone()));
            (w, cancel)
        };
        let Waiting {
            session,
            job,
            reply,
        } = w;
        let (panel, generation) = (job.panel, job.generation);
        let (keep_ghost, clamp_page) = (job.keep_ghost, job.clamp_page);
        let run = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            runner.run_cancellable(job, &cancel)
        }));
        let done = run.unwrap_or_else(|_| {
            // a panic may leave a cache slot half-updated: start the cache afresh
            runner = Runner::default();
            Done {
                panel,
                generation,
                result: Err(crate::tui::error::ChartError::Panicked),
                comparison: None,
                keep_ghost,
                clamp_page,
            }
        });
        {
            let mut q = lock(shared);
            q.running.remove(&session);
            // the session's next job may be waiting for this one
            wake.notify_all();
        }
        if !cancel.is_cancelled() {
            // Err: the session ended; nobody waits for the result
            let _ = reply.send(done);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    fn job(panel: u64, generation: u64) -> Job {
        Job {
            panel,
            generation,
            runs: Vec::new(),
            compare: false,
            keep_ghost: false,
            clamp_page: false,
        }
    }

    /// A held key: many jobs of one panel; the newest is always solved and nothing older
    /// arrives after it. Another session's job is solved too.
    #[test]
    fn coalesces_a_panel_and_serves_every_session() {
        let pool = Pool::start(1).expect("pool");
        let (tx, rx) = mpsc::channel();
        for g in 1..=50 {
            pool.submit(1, job(7, g), tx.clone());
        }
        let (tx2, rx2) = mpsc::channel();
        pool.submit(2, job(8, 1), tx2);
        let mut last = 0;
        loop {
            let d = rx.recv_timeout(Duration::from_secs(30)).expect("a result");
            assert!(d.generation > last, "results arrive newest last");
            last = d.generation;
            if last == 50 {
                break;
            }
        }
        assert_eq!(
            rx2.recv_timeout(Duration::from_secs(30))
                .expect("session 2")
                .panel,
            8
        );
        assert!(rx.recv_timeout(Duration::from_millis(50)).is_err());
        assert_eq!(pool.waiting(), 0);
    }
}
