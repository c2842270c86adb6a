//! The pool's contract, on a probe worker whose jobs say what they do.

use super::*;
use std::sync::mpsc::{self, Receiver, Sender};
use std::time::Duration;

/// What a probe job does.
enum Probe {
    /// Returns its number.
    Value(u64),
    /// Says it started, then spins until cancelled (checking the token every 1 ms).
    Spin(Sender<()>),
    /// Panics.
    Panic,
    /// Returns how many jobs this worker ran since it started (a fresh worker: 1).
    Count,
}

#[derive(Default)]
struct ProbeWorker {
    ran: u64,
}

impl Worker for ProbeWorker {
    type Job = Probe;
    type Output = u64;
    fn run(&mut self, job: Probe, token: &Token) -> Result<u64, Cancelled> {
        self.ran += 1;
        match job {
            Probe::Value(v) => Ok(v),
            Probe::Spin(started) => {
                let _ = started.send(());
                loop {
                    token.check()?;
                    std::thread::sleep(Duration::from_millis(1));
                }
            }
            Probe::Panic => panic!("a probe job panics (expected by the test)"),
            Probe::Count => Ok(self.ran),
        }
    }
}

fn ticket(session: u64, panel: u64, tag: u64, priority: Priority, job: Probe) -> Ticket<Probe> {
    Ticket {
        session,
        panel,
        tag,
        priority,
        job,
    }
}

fn next(rx: &Receiver<Report<u64>>) -> Report<u64> {
    rx.recv_timeout(Duration::from_secs(30))
        .expect("a report within 30 s")
}

/// A held key: 50 jobs of one panel while the first is held at the gate. Each job gets one
/// report; only the newest is done, every older one is cancelled (the first while it ran).
#[test]
fn a_newer_job_of_a_panel_supersedes_the_waiting_and_the_running_one() {
    let (open, gate) = Gate::new();
    let pool: Pool<ProbeWorker> = Pool::start_gated(1, Some(gate)).expect("pool");
    let (tx, rx) = mpsc::channel();
    pool.submit(ticket(1, 7, 1, Priority::Chart, Probe::Value(1)), &tx);
    // wait until the worker has taken job 1 (it then waits at the gate)
    while pool.waiting() > 0 {
        std::thread::yield_now();
    }
    for g in 2..=50 {
        pool.submit(ticket(1, 7, g, Priority::Chart, Probe::Value(g)), &tx);
    }
    assert_eq!(pool.waiting(), 1, "only the newest waits");
    drop(open);
    let mut done = Vec::new();
    let mut cancelled = Vec::new();
    for _ in 1..=50 {
        let r = next(&rx);
        match r.outcome {
            Finished::Done(v) => done.push((r.tag, v)),
            Finished::Cancelled => cancelled.push(r.tag),
            Finished::Panicked => panic!("no probe here panics"),
        }
    }
    assert_eq!(done, vec![(50, 50)]);
    cancelled.sort_unstable();
    assert_eq!(cancelled, (1..50).collect::<Vec<u64>>());
    assert!(
        rx.recv_timeout(Duration::from_millis(50)).is_err(),
        "one report a job"
    );
}

/// A running job stops at its next check when its panel is cancelled, and reports
/// `Cancelled` (not a result, not a panic); the worker then serves the next job.
#[test]
fn cancelling_a_panel_stops_its_running_job() {
    let pool: Pool<ProbeWorker> = Pool::start(1).expect("pool");
    let (tx, rx) = mpsc::channel();
    let (started, running) = mpsc::channel();
    pool.submit(ticket(3, 1, 1, Priority::Chart, Probe::Spin(started)), &tx);
    running
        .recv_timeout(Duration::from_secs(30))
        .expect("the job starts");
    pool.cancel(3, 1);
    let r = next(&rx);
    assert_eq!((r.tag, r.outcome), (1, Finished::Cancelled));
    pool.submit(ticket(3, 1, 2, Priority::Chart, Probe::Value(9)), &tx);
    assert_eq!(next(&rx).outcome, Finished::Done(9));
}

/// A client dropped (a session ended) cancels its running job.
#[test]
fn dropping_a_client_cancels_its_session() {
    let pool: Pool<ProbeWorker> = Pool::start(1).expect("pool");
    let (tx, rx) = mpsc::channel();
    let (started, running) = mpsc::channel();
    let client = pool.client(4);
    client.submit(1, 1, Priority::Chart, Probe::Spin(started));
    running
        .recv_timeout(Duration::from_secs(30))
        .expect("the job starts");
    drop(client);
    // the worker is free again: another session's job runs
    pool.submit(ticket(5, 1, 2, Priority::Chart, Probe::Value(2)), &tx);
    assert_eq!(next(&rx).outcome, Finished::Done(2));
}

/// One worker, session 1 floods ten panels, then session 2 asks once: session 2 is served
/// second (right after the job that was already running), not eleventh.
#[test]
fn a_flooding_session_takes_turns_with_another() {
    let (open, gate) = Gate::new();
    let pool: Pool<ProbeWorker> = Pool::start_gated(1, Some(gate)).expect("pool");
    let (tx, rx) = mpsc::channel();
    for p in 1..=10 {
        pool.submit(ticket(1, p, p, Priority::Chart, Probe::Value(p)), &tx);
    }
    pool.submit(ticket(2, 1, 100, Priority::Chart, Probe::Value(100)), &tx);
    drop(open);
    let order: Vec<(u64, u64)> = (0..11)
        .map(|_| next(&rx))
        .map(|r| (r.session, r.tag))
        .collect();
    assert_eq!(order[1], (2, 100), "{order:?}");
    // and session 1's jobs run in their order
    let ones: Vec<u64> = order.iter().filter(|o| o.0 == 1).map(|o| o.1).collect();
    assert_eq!(ones, (1..=10).collect::<Vec<u64>>());
}

/// With many workers, a session still has at most one job in flight: two spinning jobs of one
/// session on two workers never run at once (the second starts only after the first ends).
#[test]
fn a_session_has_one_job_in_flight_even_with_free_workers() {
    let pool: Pool<ProbeWorker> = Pool::start(2).expect("pool");
    let (tx, rx) = mpsc::channel();
    let (s1, r1) = mpsc::channel();
    let (s2, r2) = mpsc::channel();
    pool.submit(ticket(1, 1, 1, Priority::Chart, Probe::Spin(s1)), &tx);
    pool.submit(ticket(1, 2, 2, Priority::Chart, Probe::Spin(s2)), &tx);
    r1.recv_timeout(Duration::from_secs(30))
        .expect("first starts");
    assert!(
        r2.recv_timeout(Duration::from_millis(200)).is_err(),
        "the second waits for the first"
    );
    // another session uses the free worker meanwhile
    pool.submit(ticket(2, 1, 3, Priority::Chart, Probe::Value(3)), &tx);
    let r = next(&rx);
    assert_eq!((r.session, r.outcome), (2, Finished::Done(3)));
    pool.cancel(1, 1);
    r2.recv_timeout(Duration::from_secs(30))
        .expect("then the second starts");
    pool.forget(1);
    let mut tags: Vec<u64> = (0..2).map(|_| next(&rx).tag).collect();
    tags.sort_unstable();
    assert_eq!(tags, vec![1, 2]);
}

/// Within a session: a chart before a number before what is hidden, whatever the order
/// they were asked in.
#[test]
fn a_chart_before_a_number_before_a_hidden_page() {
    let (open, gate) = Gate::new();
    let pool: Pool<ProbeWorker> = Pool::start_gated(1, Some(gate)).expect("pool");
    let (tx, rx) = mpsc::channel();
    pool.submit(ticket(1, 9, 0, Priority::Hidden, Probe::Value(0)), &tx);
    while pool.waiting() > 0 {
        std::thread::yield_now();
    }
    pool.submit(ticket(1, 1, 1, Priority::Hidden, Probe::Value(1)), &tx);
    pool.submit(ticket(1, 2, 2, Priority::Number, Probe::Value(2)), &tx);
    pool.submit(ticket(1, 3, 3, Priority::Chart, Probe::Value(3)), &tx);
    pool.submit(ticket(1, 4, 4, Priority::Number, Probe::Value(4)), &tx);
    drop(open);
    let order: Vec<u64> = (0..5).map(|_| next(&rx).tag).collect();
    assert_eq!(order, vec![0, 3, 2, 4, 1]);
}

/// A job that panics reports `Panicked`; the same worker goes on, afresh (its cache is
/// dropped: a fresh worker counts 1).
#[test]
fn a_panicking_job_does_not_kill_its_worker() {
    let pool: Pool<ProbeWorker> = Pool::start(1).expect("pool");
    let (tx, rx) = mpsc::channel();
    pool.submit(ticket(1, 1, 1, Priority::Chart, Probe::Count), &tx);
    pool.submit(ticket(1, 2, 2, Priority::Chart, Probe::Count), &tx);
    assert_eq!(next(&rx).outcome, Finished::Done(1));
    assert_eq!(next(&rx).outcome, Finished::Done(2));
    pool.submit(ticket(1, 3, 3, Priority::Chart, Probe::Panic), &tx);
    assert_eq!(next(&rx).outcome, Finished::Panicked);
    pool.submit(ticket(1, 4, 4, Priority::Chart, Probe::Count), &tx);
    assert_eq!(next(&rx).outcome, Finished::Done(1), "a fresh worker");
}

/// After the pool is dropped a client's job is reported cancelled at once (nobody waits for
/// ever).
#[test]
fn a_job_after_the_pool_stopped_is_cancelled() {
    let pool: Pool<ProbeWorker> = Pool::start(1).expect("pool");
    let client = pool.client(1);
    drop(pool);
    client.submit(1, 1, Priority::Chart, Probe::Value(1));
    let r = client
        .results()
        .recv_timeout(Duration::from_secs(30))
        .expect("a report");
    assert_eq!(r.outcome, Finished::Cancelled);
}
