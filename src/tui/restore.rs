//! The terminal restore of last resort: when the process dies by SIGABRT (an `abort()`, an
//! allocation failure, a panic under `panic = "abort"`, the stack-overflow guard), SIGSEGV or
//! SIGBUS, no destructor, panic hook or run-loop exit runs, and the shell would be left raw, on
//! the alternate screen, with the cursor hidden. A signal handler can only do
//! async-signal-safe work, so it does the least that puts the terminal back:
//!
//! - `write(2)` of fixed bytes to stdout: CAN (ends any escape sequence cut off mid-way),
//!   SGR reset, cursor shown, alternate screen left;
//! - `tcsetattr(2)` of the modes saved by [`install`] before raw mode was entered;
//!
//! and then lets the signal do what it would have done: a signal sent by `kill` or `abort()`
//! (si_code ≤ 0) is re-raised with the default action (the process dies by it, exit status
//! 128 + n as before); a real fault re-installs the previous handler (Rust's stack-overflow
//! reporter) and returns, so the faulting instruction repeats and that handler sees it.
//!
//! The handler restores only while [`arm`]ed (the lab is on screen), and only once.

use std::os::fd::IntoRawFd;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::OnceLock;

use libc::c_int;

/// CAN: ends an escape sequence that was cut off mid-way (then [`super::session::LEAVE`]).
const CAN: &[u8] = b"\x18";

/// The fatal signals handled, and the handler each had before.
const FATAL: [c_int; 3] = [libc::SIGABRT, libc::SIGSEGV, libc::SIGBUS];
static PREVIOUS: [OnceLock<libc::sigaction>; 3] =
    [OnceLock::new(), OnceLock::new(), OnceLock::new()];

/// The terminal's file descriptor and its modes before raw mode.
static SAVED: OnceLock<(c_int, libc::termios)> = OnceLock::new();
static ARMED: AtomicBool = AtomicBool::new(false);

/// Saves the terminal modes (of stdin, or `/dev/tty` as crossterm uses) and installs the
/// handlers. Call before raw mode is entered. Failures leave the normal restore paths only.
pub fn install() {
    if SAVED.get().is_none() {
        // SAFETY: isatty and tcgetattr only read; `t` is a valid termios to write into
        unsafe {
            let fd = if libc::isatty(libc::STDIN_FILENO) == 1 {
                libc::STDIN_FILENO
            } else {
                match std::fs::File::options()
                    .read(true)
                    .write(true)
                    .open("/dev/tty")
                {
                    // kept open for the life of the process: the handler needs it
                    Ok(f) => f.into_raw_fd(),
                    Err(_) => return,
                }
            };
            let mut t: libc::termios = std::mem::zeroed();
            if libc::tcgetattr(fd, &mut t) != 0 {
                return;
            }
            let _ = SAVED.set((fd, t));
        }
    }
    for (i, sig) in FATAL.iter().enumerate() {
        if PREVIOUS[i].get().is_some() {
            continue;
        }
        // SAFETY: a zeroed sigaction is valid; the handler only makes async-signal-safe calls
        unsafe {
            let mut new: libc::sigaction = std::mem::zeroed();
            new.sa_sigaction = on_fatal as *const () as usize;
            // SA_ONSTACK: a stack overflow is handled on the alternate stack Rust set up
            new.sa_flags = libc::SA_SIGINFO | libc::SA_ONSTACK;
            libc::sigemptyset(&mut new.sa_mask);
            let mut old: libc::sigaction = std::mem::zeroed();
            if libc::sigaction(*sig, &new, &mut old) == 0 {
                let _ = PREVIOUS[i].set(old);
            }
        }
    }
}

/// The lab is on screen: a fatal signal restores the terminal.
pub fn arm() {
    ARMED.store(true, Ordering::SeqCst);
}

/// The terminal was restored the normal way (or is about to be).
pub fn disarm() {
    ARMED.store(false, Ordering::SeqCst);
}

extern "C" fn on_fatal(sig: c_int, info: *mut libc::siginfo_t, _context: *mut libc::c_void) {
    // SAFETY: write, tcsetattr, sigaction and raise are async-signal-safe; the statics are
    // only read (OnceLock::get is an atomic load once set)
    unsafe {
        if ARMED.swap(false, Ordering::SeqCst) {
            if let Some((fd, modes)) = SAVED.get() {
                for bytes in [CAN, super::session::LEAVE] {
                    let _ = libc::write(libc::STDOUT_FILENO, bytes.as_ptr().cast(), bytes.len());
                }
                let _ = libc::tcsetattr(*fd, libc::TCSANOW, modes);
            }
        }
        let sent = info.is_null() || (*info).si_code <= 0;
        let previous = FATAL
            .iter()
            .position(|s| *s == sig)
            .and_then(|i| PREVIOUS[i].get());
        match previous {
            Some(prev) if !sent => {
                libc::sigaction(sig, prev, std::ptr::null_mut());
            }
            _ => {
                let mut dfl: libc::sigaction = std::mem::zeroed();
                dfl.sa_sigaction = libc::SIG_DFL;
                libc::sigemptyset(&mut dfl.sa_mask);
                libc::sigaction(sig, &dfl, std::ptr::null_mut());
                // blocked while this handler runs: delivered, with the default action, on return
                libc::raise(sig);
            }
        }
    }
}
