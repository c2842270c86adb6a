//! The solver pool every session shares: the jobs service ([`crate::jobs`]) with a fixed
//! number of worker threads (the class cannot ask for more CPU than the server has), running
//! the lab's jobs. The service gives each session at most one job in flight, serves sessions
//! in turn (one busy student cannot starve the others) and coalesces a held key (a new job of
//! a panel replaces that panel's waiting job and cancels its running one).

use crate::tui::background::{SharedPool, Solver};

/// The pool. Dropping it stops the workers after their current job.
pub struct Pool {
    jobs: SharedPool,
}

impl Pool {
    /// A pool of `threads` workers (at least one).
    pub fn start(threads: usize) -> std::io::Result<Pool> {
        Ok(Pool {
            jobs: SharedPool::start(threads)?,
        })
    }

    /// How many workers.
    pub fn threads(&self) -> usize {
        self.jobs.threads()
    }

    /// A [`Solver`] for one session's app: its jobs go to this pool.
    pub fn solver(&self, session: u64) -> Solver {
        Solver::shared(&self.jobs, session)
    }

    /// Jobs waiting (not yet started), for the status view and tests.
    pub fn waiting(&self) -> usize {
        self.jobs.waiting()
    }

    /// Forgets a session's waiting jobs and cancels its running one (the session ended).
    pub fn forget(&self, session: u64) {
        self.jobs.forget(session);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tui::state::App;

    /// Two sessions' apps on one worker: each gets its own chart solved (the pool routes
    /// each result to the session that asked).
    #[test]
    fn two_sessions_share_one_worker() {
        let pool = Pool::start(1).expect("pool");
        let model = crate::catalog::Catalog::builtin()
            .expect("models")
            .get("quarter-car")
            .expect("quarter car");
        let open = |session| {
            crate::tui::state::App::lab(model.clone(), &[], crate::tui::theme::Theme::mono())
                .expect("lab")
                .with_solver(pool.solver(session))
        };
        let mut a: App = open(1);
        let mut b: App = open(2);
        // a new app solved its first chart inline; ask again through the pool
        for app in [&mut a, &mut b] {
            if let Some(crate::tui::state::Screen::Lab(l)) = app.screens.last_mut() {
                l.live.solve();
            }
            app.dispatch();
            assert!(app.busy());
        }
        a.settle();
        b.settle();
        assert!(!a.busy() && !b.busy());
        assert!(a.live().is_some_and(|l| l.result.is_ok()));
        assert!(b.live().is_some_and(|l| l.result.is_ok()));
        assert_eq!(pool.waiting(), 0);
    }
}
