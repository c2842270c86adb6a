//! Work the app does off the UI thread (the solve worker), as the run loops see it: results to
//! apply, and whether something is still in flight. Every run loop (the local terminal's and a
//! [`super::session::Session`]'s) calls [`App::poll_background`] each time it comes round and
//! wakes within [`super::BUSY`] while [`App::busy`] is true.
//!
//! Today every solve runs inside `update`, so nothing is ever pending.

use super::app::App;

impl App {
    /// Applies the results of finished background work; true if the screen should be redrawn.
    pub fn poll_background(&mut self) -> bool {
        false
    }

    /// Whether background work is in flight (the run loop should wake within ~10 ms).
    pub fn busy(&self) -> bool {
        false
    }
}
