//! The local terminal's input: the tty's bytes, read with `poll(2)` and `read(2)`, for
//! [`super::input::Decoder`] (the decoder the SSH classroom uses too). crossterm's reader is
//! not used: after a byte that makes no event (a lone 0xff) it read on, blocking, until the
//! next key, so the loop stopped coming round and the watchdog ended the lab; and it parsed a
//! bracketed paste again from its start at every byte (a 50 000-character paste: 14.5 s).
//! Here one wait reads what is there, at most a buffer's worth, and returns; a signal that
//! arrives meanwhile (SIGWINCH, SIGTSTP, SIGCONT, SIGTERM) interrupts the wait, so the loop
//! sees its flag at once.

use std::io;
use std::os::fd::{IntoRawFd, RawFd};
use std::time::Duration;

/// The terminal the lab reads its keys from: stdin when it is a terminal, else `/dev/tty`
/// (as crossterm, which sets the modes, chooses it).
#[derive(Debug)]
pub struct Tty {
    fd: RawFd,
    /// `/dev/tty` was opened for it (closed on drop).
    owned: bool,
}

/// What one wait on the terminal gave.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Read {
    /// This many bytes were read into the buffer.
    Bytes(usize),
    /// Nothing within the time, or a signal interrupted the wait.
    Nothing,
    /// The terminal is gone (end of file, a hang-up, an I/O error on it).
    HungUp,
}

impl Tty {
    /// The terminal of this process.
    pub fn open() -> io::Result<Tty> {
        // SAFETY: isatty only inspects the descriptor
        if unsafe { libc::isatty(libc::STDIN_FILENO) } == 1 {
            return Ok(Tty {
                fd: libc::STDIN_FILENO,
                owned: false,
            });
        }
        let f = std::fs::File::options()
            .read(true)
            .write(true)
            .open("/dev/tty")?;
        Ok(Tty {
            fd: f.into_raw_fd(),
            owned: true,
        })
    }

    /// Waits at most `timeout` for bytes and reads what is there into `buf` (one `read`, so
    /// never more than is waiting).
    pub fn read(&self, buf: &mut [u8], timeout: Duration) -> io::Result<Read> {
        wait_and_read(self.fd, buf, timeout)
    }
}

impl Drop for Tty {
    fn drop(&mut self) {
        if self.owned {
            // SAFETY: the descriptor was opened by `open` and is closed once
            unsafe {
                libc::close(self.fd);
            }
        }
    }
}

/// `poll(2)` on `fd` for at most `timeout` (rounded up to a millisecond), then one `read(2)`.
pub(crate) fn wait_and_read(fd: RawFd, buf: &mut [u8], timeout: Duration) -> io::Result<Read> {
    let ms = timeout.as_micros().div_ceil(1000).min(i32::MAX as u128) as i32;
    let mut p = libc::pollfd {
        fd,
        events: libc::POLLIN,
        revents: 0,
    };
    // SAFETY: one valid pollfd
    let n = unsafe { libc::poll(&mut p, 1, ms) };
    if n < 0 {
        let e = io::Error::last_os_error();
        return match e.kind() {
            io::ErrorKind::Interrupted => Ok(Read::Nothing),
            _ => Err(e),
        };
    }
    if n == 0 {
        return Ok(Read::Nothing);
    }
    if p.revents & libc::POLLIN == 0 {
        // POLLHUP, POLLERR or POLLNVAL with nothing left to read
        return Ok(Read::HungUp);
    }
    // SAFETY: buf is valid for buf.len() bytes
    let got = unsafe { libc::read(fd, buf.as_mut_ptr().cast(), buf.len()) };
    if got > 0 {
        return Ok(Read::Bytes(got as usize));
    }
    if got == 0 {
        return Ok(Read::HungUp);
    }
    let e = io::Error::last_os_error();
    match e.kind() {
        io::ErrorKind::Interrupted | io::ErrorKind::WouldBlock => Ok(Read::Nothing),
        // EIO: the terminal was hung up
        _ if e.raw_os_error() == Some(libc::EIO) => Ok(Read::HungUp),
        _ => Err(e),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pipe() -> (RawFd, RawFd) {
        let mut fds = [0; 2];
        // SAFETY: fds has room for the two descriptors
        assert_eq!(unsafe { libc::pipe(fds.as_mut_ptr()) }, 0);
        (fds[0], fds[1])
    }

    fn write(fd: RawFd, bytes: &[u8]) {
        // SAFETY: bytes is valid for its length
        let n = unsafe { libc::write(fd, bytes.as_ptr().cast(), bytes.len()) };
        assert_eq!(n, bytes.len() as isize);
    }

    /// One wait reads what is there and returns (the lone 0xff is bytes like any other: the
    /// loop comes round and the decoder reports it); nothing there is a timeout; a closed
    /// writer is the end.
    #[test]
    fn a_wait_reads_what_is_there_then_times_out_then_sees_the_end() {
        let (r, w) = pipe();
        let mut buf = [0u8; 8];
        write(w, b"\xff");
        assert_eq!(
            wait_and_read(r, &mut buf, Duration::from_secs(5)).unwrap(),
            Read::Bytes(1)
        );
        assert_eq!(buf[0], 0xff);
        let t0 = std::time::Instant::now();
        assert_eq!(
            wait_and_read(r, &mut buf, Duration::from_millis(30)).unwrap(),
            Read::Nothing
        );
        assert!(t0.elapsed() < Duration::from_secs(5));
        // more than the buffer: one buffer's worth a wait
        write(w, b"0123456789");
        assert_eq!(
            wait_and_read(r, &mut buf, Duration::from_secs(5)).unwrap(),
            Read::Bytes(8)
        );
        assert_eq!(
            wait_and_read(r, &mut buf, Duration::from_secs(5)).unwrap(),
            Read::Bytes(2)
        );
        // SAFETY: closing the descriptors pipe() made
        unsafe {
            libc::close(w);
        }
        assert_eq!(
            wait_and_read(r, &mut buf, Duration::from_secs(5)).unwrap(),
            Read::HungUp
        );
        // SAFETY: as above
        unsafe {
            libc::close(r);
        }
    }
}
