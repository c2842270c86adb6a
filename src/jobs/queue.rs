//! The pool's queue, without threads: coalescing on submit, the choice of the next job
//! (fairness between sessions, priority within one), cancellation.

use std::collections::HashMap;
use std::sync::mpsc::Sender;

use super::{Finished, Report, Ticket};
use crate::cancel::Token;

/// A job waiting or running, with its token and where its report goes.
pub(super) struct Entry<J, O> {
    /// Arrival order (a replaced job's successor arrives anew).
    pub seq: u64,
    pub ticket: Ticket<J>,
    pub token: Token,
    pub reply: Sender<Report<O>>,
}

impl<J, O> Entry<J, O> {
    /// Sends this job's report (a receiver that is gone wants none).
    pub fn report(self, outcome: Finished<O>) {
        report(&self.reply, &self.ticket, outcome);
    }
}

pub(super) fn report<J, O>(reply: &Sender<Report<O>>, t: &Ticket<J>, outcome: Finished<O>) {
    let _ = reply.send(Report {
        session: t.session,
        panel: t.panel,
        tag: t.tag,
        outcome,
    });
}

/// The waiting jobs and what is in flight.
pub(super) struct Queue<J, O> {
    waiting: Vec<Entry<J, O>>,
    /// session → (panel, token) of its job in flight (at most one a session).
    running: HashMap<u64, (u64, Token)>,
    /// session → when (in `seq`) its last job started: it waits its turn behind the
    /// sessions that have waited since.
    served: HashMap<u64, u64>,
    seq: u64,
    pub stop: bool,
}

impl<J, O> Default for Queue<J, O> {
    fn default() -> Self {
        Queue {
            waiting: Vec::new(),
            running: HashMap::new(),
            served: HashMap::new(),
            seq: 0,
            stop: false,
        }
    }
}

impl<J, O> Queue<J, O> {
    /// Queues a job: it replaces its panel's waiting job (reported cancelled) and cancels its
    /// panel's running one. After a stop, the job is reported cancelled at once.
    pub fn push(&mut self, ticket: Ticket<J>, reply: Sender<Report<O>>) {
        if self.stop {
            report(&reply, &ticket, Finished::Cancelled);
            return;
        }
        self.cancel(ticket.session, ticket.panel);
        self.seq += 1;
        self.waiting.push(Entry {
            seq: self.seq,
            ticket,
            token: Token::new(),
            reply,
        });
    }

    /// Cancels a panel's waiting job (reported cancelled) and its running one (its worker
    /// reports it cancelled when it stops).
    pub fn cancel(&mut self, session: u64, panel: u64) {
        self.drop_waiting(|t| t.session == session && t.panel == panel);
        if let Some((p, token)) = self.running.get(&session) {
            if *p == panel {
                token.cancel();
            }
        }
    }

    /// Cancels every job of a session (it ended).
    pub fn forget(&mut self, session: u64) {
        self.served.remove(&session);
        self.drop_waiting(|t| t.session == session);
        if let Some((_, token)) = self.running.get(&session) {
            token.cancel();
        }
    }

    /// Stops: every waiting job is reported cancelled, every running one is cancelled.
    pub fn stop_all(&mut self) {
        self.stop = true;
        self.drop_waiting(|_| true);
        for (_, token) in self.running.values() {
            token.cancel();
        }
    }

    fn drop_waiting(&mut self, gone: impl Fn(&Ticket<J>) -> bool) {
        let (out, keep): (Vec<_>, Vec<_>) = std::mem::take(&mut self.waiting)
            .into_iter()
            .partition(|e| gone(&e.ticket));
        self.waiting = keep;
        for e in out {
            e.token.cancel();
            e.report(Finished::Cancelled);
        }
    }

    /// Jobs waiting (not started).
    pub fn waiting(&self) -> usize {
        self.waiting.len()
    }

    /// Takes the next job to run and marks its session busy: of the sessions with nothing in
    /// flight, the one that has waited longest (since its oldest waiting job arrived, or since
    /// its last job started if that is later: round robin, so a flood of one session takes
    /// turns with the others); of its jobs, the most urgent, then the oldest. None when every
    /// waiting job's session is busy (or nothing waits).
    pub fn next(&mut self) -> Option<Entry<J, O>> {
        let free = |e: &&Entry<J, O>| !self.running.contains_key(&e.ticket.session);
        let waited = |e: &Entry<J, O>| {
            let s = e.ticket.session;
            e.seq.max(self.served.get(&s).copied().unwrap_or(0))
        };
        let session = self
            .waiting
            .iter()
            .filter(free)
            .min_by_key(|e| (waited(e), e.seq))?
            .ticket
            .session;
        let (at, _) = self
            .waiting
            .iter()
            .enumerate()
            .filter(|(_, e)| e.ticket.session == session)
            .min_by_key(|(_, e)| (e.ticket.priority, e.seq))?;
        let e = self.waiting.remove(at);
        self.seq += 1;
        self.served.insert(session, self.seq);
        self.running
            .insert(session, (e.ticket.panel, e.token.clone()));
        Some(e)
    }

    /// The job of `session` is over: its session may run the next one.
    pub fn finished(&mut self, session: u64) {
        self.running.remove(&session);
    }
}
