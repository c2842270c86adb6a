//! The lab over any byte stream: keys come in as bytes ([`super::input::Decoder`]), frames go
//! out to any `Write` at a size the caller gives, and resizes are told, not queried. This is
//! what a remote front end (the SSH classroom: one `Session` per channel, bytes from the
//! channel's data, [`Session::resize`] on a window-change request) plugs into, and what tests
//! drive headlessly. Nothing here touches the local tty: no termios (a remote client's PTY is
//! raw already), no size or cursor queries.
//!
//! The caller's loop: [`Session::feed`] when bytes arrive, [`Session::tick`] when
//! [`Session::deadline`] passes (animation, background results, a lone Esc), and
//! [`Session::draw`] after either; [`Session::wants_quit`] ends it. The per-iteration logic is
//! [`super::Driver`], the same as the local terminal's loop.

use std::io::{self, Write};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Instant;

use ratatui::backend::{Backend, ClearType, CrosstermBackend, WindowSize};
use ratatui::buffer::Cell;
use ratatui::crossterm::event::Event;
use ratatui::layout::{Position, Rect, Size};
use ratatui::{Terminal, TerminalOptions, Viewport};

use super::app::App;
use super::input::Decoder;
use super::{view, Driver};

/// Enter the alternate screen, hide the cursor, clear, cursor home, bracketed paste on
/// (pasted text comes marked: [`super::input`] makes it one bounded paste, never keys).
pub const ENTER: &[u8] = b"\x1b[?1049h\x1b[?25l\x1b[0m\x1b[2J\x1b[H\x1b[?2004h";
/// Bracketed paste off, reset the colours and attributes, show the cursor, leave the
/// alternate screen.
pub const LEAVE: &[u8] = b"\x1b[?2004l\x1b[0m\x1b[?25h\x1b[?1049l";

/// The bytes of the frame being drawn (shared with the backend, which owns its writer).
#[derive(Debug, Clone, Default)]
struct Pipe(Arc<Mutex<Vec<u8>>>);

impl Pipe {
    fn take(&self) -> Vec<u8> {
        std::mem::take(&mut *self.0.lock().unwrap_or_else(PoisonError::into_inner))
    }
}

impl Write for Pipe {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.0
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .extend_from_slice(buf);
        Ok(buf.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

/// Crossterm's ANSI output, with the size the caller gave and the cursor position it last set,
/// where crossterm would ask the local tty.
#[derive(Debug)]
struct Remote {
    ansi: CrosstermBackend<Pipe>,
    size: Size,
    cursor: Position,
}

impl Backend for Remote {
    type Error = io::Error;

    fn draw<'a, I>(&mut self, content: I) -> io::Result<()>
    where
        I: Iterator<Item = (u16, u16, &'a Cell)>,
    {
        self.ansi.draw(content)
    }

    fn append_lines(&mut self, n: u16) -> io::Result<()> {
        self.ansi.append_lines(n)
    }

    fn hide_cursor(&mut self) -> io::Result<()> {
        self.ansi.hide_cursor()
    }

    fn show_cursor(&mut self) -> io::Result<()> {
        self.ansi.show_cursor()
    }

    fn get_cursor_position(&mut self) -> io::Result<Position> {
        Ok(self.cursor)
    }

    fn set_cursor_position<P: Into<Position>>(&mut self, position: P) -> io::Result<()> {
        self.cursor = position.into();
        self.ansi.set_cursor_position(self.cursor)
    }

    fn clear(&mut self) -> io::Result<()> {
        self.ansi.clear()
    }

    fn clear_region(&mut self, clear_type: ClearType) -> io::Result<()> {
        self.ansi.clear_region(clear_type)
    }

    fn size(&self) -> io::Result<Size> {
        Ok(self.size)
    }

    fn window_size(&mut self) -> io::Result<WindowSize> {
        Ok(WindowSize {
            columns_rows: self.size,
            // unknown: an SSH window-change request may carry pixels, the lab never needs them
            pixels: Size::new(0, 0),
        })
    }

    fn flush(&mut self) -> io::Result<()> {
        Backend::flush(&mut self.ansi)
    }
}

/// One lab on a byte stream.
pub struct Session<W: Write> {
    app: App,
    terminal: Terminal<Remote>,
    frame: Pipe,
    out: W,
    decoder: Decoder,
    driver: Driver,
}

impl<W: Write> Session<W> {
    /// A session of `cols` x `rows` writing to `out`. Nothing is written until
    /// [`Session::enter`] or [`Session::draw`].
    pub fn new(app: App, out: W, cols: u16, rows: u16, now: Instant) -> io::Result<Session<W>> {
        let frame = Pipe::default();
        let size = Size::new(cols, rows);
        let backend = Remote {
            ansi: CrosstermBackend::new(frame.clone()),
            size,
            cursor: Position::ORIGIN,
        };
        let terminal = Terminal::with_options(
            backend,
            TerminalOptions {
                viewport: Viewport::Fixed(Rect::new(0, 0, cols, rows)),
            },
        )?;
        Ok(Session {
            app,
            terminal,
            frame,
            out,
            decoder: Decoder::new(),
            driver: Driver::new(now),
        })
    }

    pub fn app(&self) -> &App {
        &self.app
    }

    pub fn app_mut(&mut self) -> &mut App {
        &mut self.app
    }

    /// The writer frames go to.
    pub fn writer(&self) -> &W {
        &self.out
    }

    pub fn writer_mut(&mut self) -> &mut W {
        &mut self.out
    }

    /// The size frames are drawn at (columns, rows).
    pub fn size(&self) -> (u16, u16) {
        let s = self.terminal.backend().size;
        (s.width, s.height)
    }

    /// Bytes from the client: the keys they complete go through the key map and `update`;
    /// a paste goes into the value or answer being typed (else it is ignored with a notice);
    /// invalid bytes are ignored with a notice. Input after a quit is ignored.
    pub fn feed(&mut self, bytes: &[u8], now: Instant) {
        for input in self.decoder.feed_input(bytes, now) {
            if self.app.quit {
                break;
            }
            self.driver.input(&mut self.app, input);
        }
    }

    /// The client's window changed size; the next [`Session::draw`] redraws all of it.
    pub fn resize(&mut self, cols: u16, rows: u16) -> io::Result<()> {
        self.terminal.backend_mut().size = Size::new(cols, rows);
        self.terminal.resize(Rect::new(0, 0, cols, rows))?;
        self.driver.event(&mut self.app, &Event::Resize(cols, rows));
        self.send()
    }

    /// Time passed: a lone Esc whose wait is over (or a paste whose end never came),
    /// background results, an animation tick.
    pub fn tick(&mut self, now: Instant) {
        for input in self.decoder.flush_input(now) {
            if self.app.quit {
                break;
            }
            self.driver.input(&mut self.app, input);
        }
        self.driver.tick(&mut self.app, now);
    }

    /// When [`Session::tick`] is due next.
    pub fn deadline(&self, now: Instant) -> Instant {
        let at = self.driver.deadline(&self.app, now);
        self.decoder.pending_deadline().map_or(at, |d| d.min(at))
    }

    /// Draws a frame if anything changed, as one write of the changed cells to the writer.
    /// Returns whether it drew.
    pub fn draw(&mut self) -> io::Result<bool> {
        if !self.driver.take_dirty() {
            return Ok(false);
        }
        let app = &self.app;
        self.terminal.draw(|f| view::view(app, f))?;
        self.send()?;
        Ok(true)
    }

    /// Forgets what the client shows: the next [`Session::draw`] repaints every cell (after
    /// frames were dropped for a slow client, or after [`Session::enter`]).
    pub fn repaint(&mut self) -> io::Result<()> {
        self.terminal.clear()?;
        self.driver.redraw();
        self.send()
    }

    /// Takes over the client's screen: alternate screen, cursor hidden, cleared.
    pub fn enter(&mut self) -> io::Result<()> {
        self.out.write_all(ENTER)?;
        self.repaint()
    }

    /// Gives the screen back: attributes reset, cursor shown, main screen.
    pub fn leave(&mut self) -> io::Result<()> {
        self.send()?;
        self.out.write_all(LEAVE)?;
        self.out.flush()
    }

    /// The user quit.
    pub fn wants_quit(&self) -> bool {
        self.app.quit
    }

    /// Moves what the terminal wrote to the writer.
    fn send(&mut self) -> io::Result<()> {
        let bytes = self.frame.take();
        if !bytes.is_empty() {
            self.out.write_all(&bytes)?;
        }
        self.out.flush()
    }
}
