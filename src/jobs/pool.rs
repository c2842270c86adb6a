//! The worker threads and the handles that submit to them.

use std::sync::mpsc::{self, Receiver, Sender};
use std::sync::{Arc, Condvar, Mutex, MutexGuard, PoisonError};

use super::queue::{report, Entry, Queue};
use super::{run_here, Finished, Priority, Report, Ticket, Worker};

struct Shared<W: Worker> {
    queue: Mutex<Queue<W::Job, W::Output>>,
    wake: Condvar,
}

impl<W: Worker> Shared<W> {
    fn lock(&self) -> MutexGuard<'_, Queue<W::Job, W::Output>> {
        self.queue.lock().unwrap_or_else(PoisonError::into_inner)
    }
}

/// A fixed number of worker threads (a server cannot be asked for more CPU than it has) and
/// their queue. Dropping the pool cancels what runs, reports what waits as cancelled, and
/// stops the threads after their current job.
pub struct Pool<W: Worker> {
    shared: Arc<Shared<W>>,
    threads: usize,
}

impl<W: Worker> Pool<W> {
    /// A pool of `threads` workers (at least one).
    pub fn start(threads: usize) -> std::io::Result<Pool<W>> {
        Pool::start_with(threads, None)
    }

    /// [`Pool::start`] with the workers held by a test [`Gate`] (feature `test-hooks`).
    #[cfg(any(test, feature = "test-hooks"))]
    pub fn start_gated(threads: usize, gate: Option<Gate>) -> std::io::Result<Pool<W>> {
        Pool::start_with(threads, gate)
    }

    fn start_with(threads: usize, gate: Option<Gate>) -> std::io::Result<Pool<W>> {
        let shared = Arc::new(Shared {
            queue: Mutex::new(Queue::default()),
            wake: Condvar::new(),
        });
        let threads = threads.max(1);
        let gate = gate.map(Arc::new);
        let pool = Pool {
            shared: Arc::clone(&shared),
            threads,
        };
        for i in 0..threads {
            let theirs = Arc::clone(&shared);
            let gate = gate.clone();
            // on an error the pool is dropped, which stops the threads already started
            std::thread::Builder::new()
                .name(format!("jobs-{i}"))
                .spawn(move || work::<W>(&theirs, gate.as_deref()))?;
        }
        Ok(pool)
    }

    /// How many workers.
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Queues a job; its [`Report`] goes to `reply`.
    pub fn submit(&self, ticket: Ticket<W::Job>, reply: &Sender<Report<W::Output>>) {
        submit(&self.shared, ticket, reply);
    }

    /// Cancels a panel's waiting and running jobs.
    pub fn cancel(&self, session: u64, panel: u64) {
        self.shared.lock().cancel(session, panel);
    }

    /// Cancels every job of a session (it ended).
    pub fn forget(&self, session: u64) {
        self.shared.lock().forget(session);
    }

    /// Jobs waiting (not yet started), for the status view and tests.
    pub fn waiting(&self) -> usize {
        self.shared.lock().waiting()
    }

    /// A handle for one session: its own result channel; dropping it forgets the session.
    pub fn client(&self, session: u64) -> Client<W> {
        let (tx, rx) = mpsc::channel();
        Client {
            shared: Arc::clone(&self.shared),
            session,
            reply: tx,
            results: rx,
        }
    }
}

impl<W: Worker> Drop for Pool<W> {
    fn drop(&mut self) {
        self.shared.lock().stop_all();
        self.shared.wake.notify_all();
    }
}

fn submit<W: Worker>(
    shared: &Shared<W>,
    ticket: Ticket<W::Job>,
    reply: &Sender<Report<W::Output>>,
) {
    shared.lock().push(ticket, reply.clone());
    // every worker: the one that takes it may not be the one a session's order allows
    shared.wake.notify_all();
}

/// One session's handle on a [`Pool`]: submits its jobs, receives their reports. Dropping
/// it cancels the session's jobs. After the pool is dropped, submitted jobs are reported
/// cancelled at once.
pub struct Client<W: Worker> {
    shared: Arc<Shared<W>>,
    session: u64,
    reply: Sender<Report<W::Output>>,
    results: Receiver<Report<W::Output>>,
}

impl<W: Worker> Client<W> {
    /// Queues a job of `panel` (it supersedes the panel's earlier ones).
    pub fn submit(&self, panel: u64, tag: u64, priority: Priority, job: W::Job) {
        let ticket = Ticket {
            session: self.session,
            panel,
            tag,
            priority,
            job,
        };
        submit(&self.shared, ticket, &self.reply);
    }

    /// Cancels a panel's jobs (its page was left).
    pub fn cancel(&self, panel: u64) {
        self.shared.lock().cancel(self.session, panel);
    }

    /// Where the reports arrive.
    pub fn results(&self) -> &Receiver<Report<W::Output>> {
        &self.results
    }
}

impl<W: Worker> Drop for Client<W> {
    fn drop(&mut self) {
        self.shared.lock().forget(self.session);
    }
}

fn work<W: Worker>(shared: &Shared<W>, gate: Option<&Gate>) {
    let mut worker = W::default();
    loop {
        let entry = {
            let mut q = shared.lock();
            loop {
                if q.stop {
                    return;
                }
                if let Some(e) = q.next() {
                    break e;
                }
                q = shared.wake.wait(q).unwrap_or_else(PoisonError::into_inner);
            }
        };
        if let Some(g) = gate {
            g.pass();
        }
        let Entry {
            ticket,
            token,
            reply,
            ..
        } = entry;
        let (job, ticket) = split(ticket);
        let outcome = if token.is_cancelled() {
            Finished::Cancelled
        } else {
            run_here(&mut worker, job, &token)
        };
        shared.lock().finished(ticket.session);
        // the session's next job may be waiting for this one
        shared.wake.notify_all();
        report(&reply, &ticket, outcome);
    }
}

/// A ticket's job, and the ticket without it.
fn split<J>(t: Ticket<J>) -> (J, Ticket<()>) {
    let Ticket {
        session,
        panel,
        tag,
        priority,
        job,
    } = t;
    let rest = Ticket {
        session,
        panel,
        tag,
        priority,
        job: (),
    };
    (job, rest)
}

// ---------------------------------------------------------------------------------------
// Test hook: the worker gate. (The one place it lives; without the `test-hooks` feature
// nothing can make one, so a student's build never holds a job.)
// ---------------------------------------------------------------------------------------

/// Holds the workers of a pool: every job, once taken, waits for one `()` on the gate (or
/// for its sender to be dropped, which opens it for good) before it runs, so a test can keep
/// a job in flight without timing anything.
#[cfg_attr(not(any(test, feature = "test-hooks")), allow(dead_code))]
pub struct Gate(Mutex<Receiver<()>>);

impl Gate {
    /// A gate and the sender that opens it once a `()`.
    #[cfg(any(test, feature = "test-hooks"))]
    pub fn new() -> (Sender<()>, Gate) {
        let (tx, rx) = mpsc::channel();
        (tx, Gate(Mutex::new(rx)))
    }

    /// A gate on an existing receiver.
    #[cfg(any(test, feature = "test-hooks"))]
    pub fn on(rx: Receiver<()>) -> Gate {
        Gate(Mutex::new(rx))
    }

    fn pass(&self) {
        // Err: the test dropped the sender; nothing holds the jobs any more
        let _ = self.0.lock().unwrap_or_else(PoisonError::into_inner).recv();
    }
}
