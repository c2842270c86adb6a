//! Cancellation of long computations: one explicit [`Token`] handed to every computation that
//! can take long (time integration, the modal exact path, Bode, modes, the Riccati solver, the
//! stationary random-road state, sweeps, nonlinear solves), checked at bounded intervals.
//!
//! A cancelled computation returns [`Cancelled`], an outcome distinct from every error: the
//! caller that cancelled it drops it without a message; it is never reported as a divergence.
//!
//! The token is a shared flag (cheap to clone, `Send + Sync`). [`Token::never`] is the token of
//! a computation nobody can cancel (the command line, tests).

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// A computation was cancelled by whoever started it (a newer slider value, a page left, a
/// session ended). Not an error: nothing is wrong with the input.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("cancelled")]
pub struct Cancelled;

/// A cancellation flag shared by the computation and whoever may cancel it.
#[derive(Debug, Clone, Default)]
pub struct Token {
    flag: Option<Arc<AtomicBool>>,
}

impl Token {
    /// A token that can be cancelled (by [`Token::cancel`] on any clone).
    pub fn new() -> Token {
        Token {
            flag: Some(Arc::new(AtomicBool::new(false))),
        }
    }

    /// The token of a computation nobody cancels: [`Token::is_cancelled`] is always false.
    pub fn never() -> Token {
        Token { flag: None }
    }

    /// Asks every computation holding a clone of this token to stop at its next check.
    pub fn cancel(&self) {
        if let Some(f) = &self.flag {
            f.store(true, Ordering::SeqCst);
        }
    }

    /// True once [`Token::cancel`] was called on any clone.
    pub fn is_cancelled(&self) -> bool {
        self.flag
            .as_ref()
            .is_some_and(|f| f.load(Ordering::Relaxed))
    }

    /// `Err(Cancelled)` once cancelled: `token.check()?` at a computation's checkpoints.
    pub fn check(&self) -> Result<(), Cancelled> {
        if self.is_cancelled() {
            Err(Cancelled)
        } else {
            Ok(())
        }
    }

    /// The shared flag (for code that still takes one; `None` for [`Token::never`]).
    pub fn flag(&self) -> Option<Arc<AtomicBool>> {
        self.flag.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_clone_cancels_the_original_and_never_is_never_cancelled() {
        let t = Token::new();
        let c = t.clone();
        assert_eq!(t.check(), Ok(()));
        c.cancel();
        assert!(t.is_cancelled());
        assert_eq!(t.check(), Err(Cancelled));
        let n = Token::never();
        n.cancel();
        assert!(!n.is_cancelled());
    }
}
