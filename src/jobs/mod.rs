//! The jobs service: every computation a front end asks for (a chart's solve, an inline
//! number, an answer, a `check` run) goes through one worker pool.
//!
//! - **Coalescing.** A job belongs to a *panel* (a chart, a page's numbers, a question) of a
//!   *session* (one lab, one SSH student). A new job of a panel replaces that panel's waiting
//!   job and cancels its running one: only the newest slider value is solved.
//! - **Fairness.** At most one job of a session is in flight; among the sessions with nothing
//!   in flight, the one whose oldest waiting job arrived first is served (a session flooding
//!   the queue cannot starve another).
//! - **Priorities.** Within a session, [`Priority::Chart`] (a slider's chart) before
//!   [`Priority::Number`] (an inline number, an answer) before [`Priority::Hidden`] (what is
//!   not on screen); arrival order breaks ties.
//! - **Cancellation.** Each job carries its own [`Token`]; a job that is superseded, cancelled
//!   ([`Pool::cancel`], [`Pool::forget`]) or still running when the pool stops reports
//!   [`Finished::Cancelled`], an outcome distinct from every result and error: the front end
//!   drops it without a message.
//! - **Panics.** A job that panics reports [`Finished::Panicked`]; its worker starts afresh
//!   (a new [`Worker::default`], dropping any cache the panic may have left half-updated) and
//!   goes on serving.
//!
//! The pool is generic over the [`Worker`] that runs a job (the terminal UI's runs chart
//! solves and lesson numbers, `check` runs its own), so it names no front end. Each submitted
//! job gets exactly one [`Report`] on the channel it was submitted with (unless the pool is
//! dropped first).

mod pool;
mod queue;

pub use pool::{Client, Gate, Pool};

use crate::cancel::{Cancelled, Token};

/// How urgent a job is within its session (the smallest first).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Priority {
    /// A chart on screen (a slider moved): the student is watching it.
    Chart,
    /// A number on screen: an inline `{{ }}` value, an answer being graded.
    Number,
    /// Something not on screen (a page's other experiments, work ahead of time).
    Hidden,
}

/// One job as submitted: whose it is, how urgent, and what to run.
#[derive(Debug, Clone)]
pub struct Ticket<J> {
    /// The session (one lab; one SSH student).
    pub session: u64,
    /// The panel within the session; a newer job of the same panel supersedes this one.
    pub panel: u64,
    /// The submitter's own number for this job (the TUI: the solve generation), given back in
    /// its [`Report`].
    pub tag: u64,
    pub priority: Priority,
    pub job: J,
}

/// How a job ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Finished<O> {
    /// It ran to the end: its output (which may itself be an error of the computation).
    Done(O),
    /// It was cancelled (superseded, its panel or session forgotten, the pool stopped): its
    /// result, if any, is dropped. Never an error.
    Cancelled,
    /// It panicked (a bug); the worker goes on.
    Panicked,
}

/// What comes back for each submitted job.
#[derive(Debug, Clone)]
pub struct Report<O> {
    pub session: u64,
    pub panel: u64,
    pub tag: u64,
    pub outcome: Finished<O>,
}

/// Runs jobs on one worker thread; one value per thread, so it may keep a cache between jobs
/// (the TUI keeps each recent panel's sampled road).
pub trait Worker: Default + Send + 'static {
    type Job: Send + 'static;
    type Output: Send + 'static;
    /// Runs `job`, checking `token` at bounded intervals; `Err(Cancelled)` once it is
    /// cancelled (a result computed after a cancel is dropped by the pool anyway).
    fn run(&mut self, job: Self::Job, token: &Token) -> Result<Self::Output, Cancelled>;
}

/// Runs `job` on `worker` here, as a pool thread would (catching a panic, judging the token
/// afterwards): the inline mode of the TUI's snapshot tests and of `check`.
pub fn run_here<W: Worker>(worker: &mut W, job: W::Job, token: &Token) -> Finished<W::Output> {
    let run = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| worker.run(job, token)));
    match run {
        Ok(Ok(out)) if !token.is_cancelled() => Finished::Done(out),
        Ok(_) => Finished::Cancelled,
        Err(_) => {
            // a panic may leave the worker's cache half-updated: start it afresh
            *worker = W::default();
            Finished::Panicked
        }
    }
}

#[cfg(test)]
mod tests;
