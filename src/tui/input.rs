//! The key decoder: a terminal's bytes in, key events out, for input that does not come from
//! the local tty (an SSH channel, a test). A terminal's bytes are a stream, not packets: one
//! key may arrive split across reads (`ESC [ 1 ; 5` then `C` is still Ctrl-→), so the decoder
//! keeps what it has not understood yet and waits for the rest.
//!
//! What it understands (xterm, VT220, the Linux console, tmux, PuTTY, kitty's `CSI u`):
//!
//! - printable UTF-8 (a character's bytes may be split), Enter (CR, LF, or CR LF within
//!   [`ESC_TIMEOUT`] as one key), Tab, Shift-Tab (`ESC [ Z`), Backspace (DEL 0x7f and BS
//!   0x08), Ctrl-letters (0x01..0x1a, except the four above), Ctrl-Space (0x00);
//! - arrows, Home, End, Page Up/Down, Insert, Delete and F1-F12 in their CSI (`ESC [`) and SS3
//!   (`ESC O`) forms, with xterm's modifier parameter: `ESC [ 1 ; m X` where m − 1 is a bit set
//!   (1 Shift, 2 Alt, 4 Ctrl, 8 Meta), so `ESC [ 1 ; 5 C` is Ctrl-→;
//! - Alt-key as ESC followed by the key.
//!
//! A lone Esc is told from the start of a sequence the way terminals do it: by time. After an
//! ESC the decoder waits up to [`ESC_TIMEOUT`] for the rest; if nothing completes it, the ESC
//! is the Esc key. The caller passes the time in (`feed(bytes, now)`, [`Decoder::flush_timeout`],
//! [`Decoder::pending_deadline`]), so the decoder is deterministic and tests need no clock.
//!
//! Malformed or unknown sequences (mouse reports, focus events, a CSI broken by a control
//! byte) are dropped, and only their own bytes: the key after them still arrives. Bytes that
//! are not UTF-8 (a lone 0xff, a cut character, an overlong form) are dropped the same way and
//! reported ([`Input::Invalid`]) so the lab can say so. A sequence longer than
//! [`MAX_SEQUENCE`] is dropped too, so the pending bytes are bounded whatever a client sends.
//! Window size is not in-band (SSH's window-change request, SIGWINCH locally): see
//! `Session::resize`.
//!
//! Bracketed paste (xterm's mode 2004, which the lab turns on): the terminal wraps pasted text
//! in `ESC [ 200 ~` ... `ESC [ 201 ~`. The text between is no keys (a pasted `q` does not
//! quit); it arrives as one [`Input::Paste`] of at most [`PASTE_KEPT`] bytes, the rest counted
//! and dropped as it streams in, so a paste of any length is O(1) memory and O(n) work and the
//! key after it (Esc) is decoded at once. A paste whose end marker never comes ends
//! [`PASTE_TIMEOUT`] after its last byte.

use std::time::{Duration, Instant};

use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

/// How long an ESC waits for the rest of a sequence before it counts as the Esc key. A key's
/// bytes are written at once by the terminal, so they arrive within a packet or two; 50 ms
/// is below what a person notices (tmux's `escape-time` default was 500 ms, then 10 ms).
pub const ESC_TIMEOUT: Duration = Duration::from_millis(50);

/// The longest escape sequence kept while waiting for its end, bytes.
pub const MAX_SEQUENCE: usize = 32;

/// The most bytes of one paste kept (the rest is counted and dropped): far more than any value
/// or answer the lab takes.
pub const PASTE_KEPT: usize = 1024;

/// An unterminated paste (its end marker lost) ends this long after its last byte.
pub const PASTE_TIMEOUT: Duration = Duration::from_millis(500);

/// The end of a bracketed paste.
const PASTE_END: &[u8] = b"\x1b[201~";

/// What the bytes decode to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Input {
    Key(KeyEvent),
    /// Pasted text (bracketed paste): its first [`PASTE_KEPT`] bytes (whole characters), and
    /// how many bytes after them were dropped.
    Paste {
        text: String,
        cut: usize,
    },
    /// This many bytes that are not UTF-8 text were dropped.
    Invalid(usize),
}

/// A bracketed paste being received.
#[derive(Debug, Clone)]
struct Paste {
    kept: Vec<u8>,
    cut: usize,
    /// How many bytes of [`PASTE_END`] the last bytes matched.
    matched: usize,
    /// When its last bytes arrived.
    last: Instant,
}

impl Paste {
    fn new(now: Instant) -> Paste {
        Paste {
            kept: Vec::new(),
            cut: 0,
            matched: 0,
            last: now,
        }
    }

    /// Takes the paste's bytes from the front of `bytes` (constant work a byte): how many it
    /// used, and whether they ended it.
    fn eat(&mut self, bytes: &[u8], now: Instant) -> (usize, bool) {
        self.last = now;
        for (i, &b) in bytes.iter().enumerate() {
            if b == PASTE_END[self.matched] {
                self.matched += 1;
                if self.matched == PASTE_END.len() {
                    self.matched = 0;
                    return (i + 1, true);
                }
                continue;
            }
            // what looked like the end marker was text (it starts with the only ESC in it)
            let m = std::mem::take(&mut self.matched);
            self.keep(&PASTE_END[..m]);
            if b == PASTE_END[0] {
                self.matched = 1;
            } else {
                self.keep(&[b]);
            }
        }
        (bytes.len(), false)
    }

    fn keep(&mut self, bytes: &[u8]) {
        let room = PASTE_KEPT.saturating_sub(self.kept.len()).min(bytes.len());
        self.kept.extend_from_slice(&bytes[..room]);
        self.cut += bytes.len() - room;
    }

    /// The paste as text: a character cut by the limit is dropped with the rest, other bytes
    /// that are not UTF-8 become U+FFFD.
    fn finish(mut self) -> Input {
        let m = std::mem::take(&mut self.matched);
        self.keep(&PASTE_END[..m]);
        if self.cut > 0 {
            if let Err(e) = std::str::from_utf8(&self.kept) {
                if e.error_len().is_none() {
                    self.cut += self.kept.len() - e.valid_up_to();
                    self.kept.truncate(e.valid_up_to());
                }
            }
        }
        Input::Paste {
            text: String::from_utf8_lossy(&self.kept).into_owned(),
            cut: self.cut,
        }
    }
}

/// The stateful decoder. Feed it bytes as they arrive; it returns the keys they complete.
#[derive(Debug, Clone, Default)]
pub struct Decoder {
    /// Bytes of a key not complete yet (at most [`MAX_SEQUENCE`]).
    pending: Vec<u8>,
    /// When the pending bytes arrived.
    since: Option<Instant>,
    /// The last key was a CR, at this time: an LF right after it (within [`ESC_TIMEOUT`]) is
    /// the same Enter (CR LF).
    after_cr: Option<Instant>,
    /// A bracketed paste being received.
    paste: Option<Paste>,
}

/// What the bytes at the front of the buffer are.
#[derive(Debug, PartialEq)]
enum Step {
    /// A key, made of this many bytes.
    Key(KeyEvent, usize),
    /// This many bytes that are no key (dropped).
    Skip(usize),
    /// This many bytes that are not UTF-8 (dropped, and reported).
    Invalid(usize),
    /// `ESC [ 200 ~`, this many bytes: a bracketed paste starts.
    PasteStart(usize),
    /// The start of a key whose rest has not arrived.
    Incomplete,
}

impl Decoder {
    pub fn new() -> Decoder {
        Decoder::default()
    }

    /// Decodes newly arrived bytes into keys (pastes and invalid bytes are left out: see
    /// [`Decoder::feed_input`]). Keys still waiting from earlier feeds come first (an ESC
    /// whose timeout passed before `now` is the Esc key, whatever follows it now).
    pub fn feed(&mut self, bytes: &[u8], now: Instant) -> Vec<KeyEvent> {
        keys(self.feed_input(bytes, now))
    }

    /// Decodes newly arrived bytes: keys, pastes, and how many invalid bytes were dropped.
    /// What was still waiting from earlier feeds comes first.
    pub fn feed_input(&mut self, bytes: &[u8], now: Instant) -> Vec<Input> {
        let mut out = self.flush_input(now);
        let before = self.pending.len();
        self.pending.extend_from_slice(bytes);
        let used = self.drain(false, now, &mut out);
        if self.pending.is_empty() {
            self.since = None;
        } else if before == 0 || used > 0 {
            self.since = Some(now);
        }
        out
    }

    /// Resolves pending bytes whose wait is over into keys: a lone ESC becomes Esc, an
    /// unfinished sequence is dropped. Call when [`Decoder::pending_deadline`] has passed.
    pub fn flush_timeout(&mut self, now: Instant) -> Vec<KeyEvent> {
        keys(self.flush_input(now))
    }

    /// [`Decoder::flush_timeout`] with pastes and invalid bytes: an unterminated paste whose
    /// wait is over is delivered as it is.
    pub fn flush_input(&mut self, now: Instant) -> Vec<Input> {
        let mut out = Vec::new();
        if self
            .paste
            .as_ref()
            .is_some_and(|p| now >= p.last + PASTE_TIMEOUT)
        {
            if let Some(p) = self.paste.take() {
                out.push(p.finish());
            }
        }
        if self.since.is_some_and(|s| now >= s + ESC_TIMEOUT) {
            self.drain(true, now, &mut out);
            self.pending.clear();
            self.since = None;
        }
        out
    }

    /// When the pending bytes stop waiting (None: nothing pending).
    pub fn pending_deadline(&self) -> Option<Instant> {
        let esc = self.since.map(|s| s + ESC_TIMEOUT);
        let paste = self.paste.as_ref().map(|p| p.last + PASTE_TIMEOUT);
        match (esc, paste) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }

    /// Whether a bracketed paste is being received.
    pub fn in_paste(&self) -> bool {
        self.paste.is_some()
    }

    /// Decodes from the front of the pending bytes while it can; `last` resolves what would
    /// otherwise wait. Returns the number of bytes used.
    fn drain(&mut self, last: bool, now: Instant, out: &mut Vec<Input>) -> usize {
        let mut at = 0;
        while at < self.pending.len() {
            if let Some(p) = &mut self.paste {
                let (n, done) = p.eat(&self.pending[at..], now);
                at += n;
                if done {
                    if let Some(p) = self.paste.take() {
                        out.push(p.finish());
                    }
                }
                continue;
            }
            let rest = &self.pending[at..];
            let cr_lf = self
                .after_cr
                .is_some_and(|t| now.saturating_duration_since(t) < ESC_TIMEOUT);
            if cr_lf && rest[0] == b'\n' {
                self.after_cr = None;
                at += 1;
                continue;
            }
            match parse(rest, last) {
                Step::Key(key, n) => {
                    self.after_cr = (n == 1 && rest[0] == b'\r').then_some(now);
                    out.push(Input::Key(key));
                    at += n;
                }
                Step::Skip(n) => {
                    self.after_cr = None;
                    at += n.max(1);
                }
                Step::Invalid(n) => {
                    self.after_cr = None;
                    let n = n.max(1);
                    // a run of invalid bytes is one report
                    match out.last_mut() {
                        Some(Input::Invalid(k)) => *k += n,
                        _ => out.push(Input::Invalid(n)),
                    }
                    at += n;
                }
                Step::PasteStart(n) => {
                    self.after_cr = None;
                    self.paste = Some(Paste::new(now));
                    at += n;
                }
                Step::Incomplete => break,
            }
        }
        let at = at.min(self.pending.len());
        self.pending.drain(..at);
        at
    }
}

/// The keys among decoded input.
fn keys(input: Vec<Input>) -> Vec<KeyEvent> {
    input
        .into_iter()
        .filter_map(|i| match i {
            Input::Key(k) => Some(k),
            _ => None,
        })
        .collect()
}

fn key(code: KeyCode, mods: KeyModifiers) -> KeyEvent {
    KeyEvent::new(code, mods)
}

/// The key at the front of `buf` (not empty). `last`: no more bytes will come.
fn parse(buf: &[u8], last: bool) -> Step {
    let none = KeyModifiers::NONE;
    let ctrl = KeyModifiers::CONTROL;
    match buf[0] {
        0x1b => escape(buf, last),
        b'\r' | b'\n' => Step::Key(key(KeyCode::Enter, none), 1),
        b'\t' => Step::Key(key(KeyCode::Tab, none), 1),
        0x7f | 0x08 => Step::Key(key(KeyCode::Backspace, none), 1),
        0x00 => Step::Key(key(KeyCode::Char(' '), ctrl), 1),
        c @ 0x01..=0x1a => Step::Key(key(KeyCode::Char((c - 1 + b'a') as char), ctrl), 1),
        c @ 0x1c..=0x1f => Step::Key(key(KeyCode::Char((c - 0x1c + b'4') as char), ctrl), 1),
        _ => utf8(buf, last),
    }
}

/// One UTF-8 character (validated by the standard library: no overlongs, no surrogates).
fn utf8(buf: &[u8], last: bool) -> Step {
    let width = match buf[0] {
        0x20..=0x7e => 1,
        0xc2..=0xdf => 2,
        0xe0..=0xef => 3,
        0xf0..=0xf4 => 4,
        _ => return Step::Invalid(1),
    };
    let have = buf.len().min(width);
    if buf[1..have].iter().any(|b| !(0x80..=0xbf).contains(b)) {
        return Step::Invalid(1);
    }
    if have < width {
        return if last {
            Step::Invalid(1)
        } else {
            Step::Incomplete
        };
    }
    match std::str::from_utf8(&buf[..width])
        .ok()
        .and_then(|s| s.chars().next())
    {
        Some(c) => {
            let mods = if c.is_uppercase() {
                KeyModifiers::SHIFT
            } else {
                KeyModifiers::NONE
            };
            Step::Key(key(KeyCode::Char(c), mods), width)
        }
        None => Step::Invalid(1),
    }
}

/// ESC and what follows it: a CSI or SS3 sequence, Alt-key, or the Esc key itself.
fn escape(buf: &[u8], last: bool) -> Step {
    let esc = Step::Key(key(KeyCode::Esc, KeyModifiers::NONE), 1);
    let Some(&next) = buf.get(1) else {
        return if last { esc } else { Step::Incomplete };
    };
    match next {
        b'[' => csi(buf, last),
        b'O' => ss3(buf, last),
        0x1b => esc,
        _ => match parse(&buf[1..], last) {
            Step::Key(k, n) => Step::Key(key(k.code, k.modifiers | KeyModifiers::ALT), n + 1),
            Step::Incomplete => Step::Incomplete,
            // ESC before a byte that is no key: Esc, and the byte is dropped next
            Step::Skip(_) | Step::Invalid(_) | Step::PasteStart(_) => esc,
        },
    }
}

/// `ESC [ params intermediates final`: parameter bytes 0x30-0x3f, intermediates 0x20-0x2f,
/// the final byte 0x40-0x7e (ECMA-48 5.4). The Linux console's F1-F5 are `ESC [ [ A..E`.
fn csi(buf: &[u8], last: bool) -> Step {
    if buf.len() == 2 {
        return if last {
            // ESC [ and nothing more: Alt-[
            Step::Key(key(KeyCode::Char('['), KeyModifiers::ALT), 2)
        } else {
            Step::Incomplete
        };
    }
    if buf[2] == b'[' {
        return match buf.get(3) {
            Some(c @ b'A'..=b'E') => {
                Step::Key(key(KeyCode::F(c - b'A' + 1), KeyModifiers::NONE), 4)
            }
            Some(_) => Step::Skip(3),
            None if last => Step::Skip(3),
            None => Step::Incomplete,
        };
    }
    for (i, &c) in buf.iter().enumerate().skip(2) {
        match c {
            0x20..=0x3f if i < MAX_SEQUENCE => {}
            0x40..=0x7e => return csi_key(&buf[2..i], c, i + 1),
            // broken by a control byte or too long: drop what came before the byte
            _ => return Step::Skip(i),
        }
    }
    if last {
        Step::Skip(buf.len())
    } else {
        Step::Incomplete
    }
}

/// xterm's modifier parameter: m − 1 is a bit set (1 Shift, 2 Alt, 4 Ctrl, 8 Meta).
fn modifiers(m: Option<u16>) -> KeyModifiers {
    let bits = m.unwrap_or(1).saturating_sub(1);
    let mut mods = KeyModifiers::NONE;
    for (bit, m) in [
        (1, KeyModifiers::SHIFT),
        (2, KeyModifiers::ALT),
        (4, KeyModifiers::CONTROL),
        (8, KeyModifiers::META),
    ] {
        if bits & bit != 0 {
            mods |= m;
        }
    }
    mods
}

/// The key of a complete CSI sequence of `len` bytes (None of the known ones: dropped).
fn csi_key(params: &[u8], fin: u8, len: usize) -> Step {
    // private parameters (<, =, >, ?) are mouse reports and terminal replies, not keys
    if params.first().is_some_and(|b| (0x3c..=0x3f).contains(b)) {
        return Step::Skip(len);
    }
    let mut nums: Vec<Option<u16>> = Vec::new();
    for part in params.split(|b| *b == b';') {
        if part.is_empty() {
            nums.push(None);
            continue;
        }
        match std::str::from_utf8(part).ok().and_then(|s| s.parse().ok()) {
            Some(n) => nums.push(Some(n)),
            None => return Step::Skip(len),
        }
    }
    let first = nums.first().copied().flatten();
    let mods = modifiers(nums.get(1).copied().flatten());
    if let Some(code) = cursor_key(fin) {
        return Step::Key(key(code, mods), len);
    }
    let code = match fin {
        b'Z' => return Step::Key(key(KeyCode::BackTab, mods | KeyModifiers::SHIFT), len),
        b'~' => match first {
            Some(1 | 7) => KeyCode::Home,
            Some(2) => KeyCode::Insert,
            Some(3) => KeyCode::Delete,
            Some(4 | 8) => KeyCode::End,
            Some(5) => KeyCode::PageUp,
            Some(6) => KeyCode::PageDown,
            Some(n @ 11..=15) => KeyCode::F((n - 10) as u8),
            Some(n @ 17..=21) => KeyCode::F((n - 11) as u8),
            Some(n @ 23..=24) => KeyCode::F((n - 12) as u8),
            // bracketed paste: its text follows (an end marker on its own is dropped)
            Some(200) if nums.len() == 1 => return Step::PasteStart(len),
            // xterm's modifyOtherKeys: CSI 27 ; m ; code ~
            Some(27) => match nums.get(2).copied().flatten() {
                Some(c) => return unicode_key(c.into(), mods, len),
                None => return Step::Skip(len),
            },
            _ => return Step::Skip(len),
        },
        // kitty's keyboard protocol (and fixterms): CSI code ; m u
        b'u' => match first {
            Some(c) => return unicode_key(c.into(), mods, len),
            None => return Step::Skip(len),
        },
        _ => return Step::Skip(len),
    };
    Step::Key(key(code, mods), len)
}

/// The cursor and function keys that CSI and SS3 sequences share by their final byte
/// (`ESC [ A` / `ESC O A` is Up, ..., `P`-`S` are F1-F4).
fn cursor_key(fin: u8) -> Option<KeyCode> {
    Some(match fin {
        b'A' => KeyCode::Up,
        b'B' => KeyCode::Down,
        b'C' => KeyCode::Right,
        b'D' => KeyCode::Left,
        b'H' => KeyCode::Home,
        b'F' => KeyCode::End,
        b'P' => KeyCode::F(1),
        b'Q' => KeyCode::F(2),
        b'R' => KeyCode::F(3),
        b'S' => KeyCode::F(4),
        _ => return None,
    })
}

/// A key given by its code point (`CSI u`, modifyOtherKeys).
fn unicode_key(c: u32, mods: KeyModifiers, len: usize) -> Step {
    let code = match c {
        13 => KeyCode::Enter,
        9 => KeyCode::Tab,
        27 => KeyCode::Esc,
        127 | 8 => KeyCode::Backspace,
        c => match char::from_u32(c) {
            Some(ch) if !ch.is_control() => KeyCode::Char(ch),
            _ => return Step::Skip(len),
        },
    };
    Step::Key(key(code, mods), len)
}

/// `ESC O final` (application cursor keys, F1-F4), optionally with a modifier digit before the
/// final byte as some terminals send it (`ESC O 5 C`).
fn ss3(buf: &[u8], last: bool) -> Step {
    let mut i = 2;
    while buf.get(i).is_some_and(u8::is_ascii_digit) && i < 5 {
        i += 1;
    }
    let Some(&fin) = buf.get(i) else {
        return if !last {
            Step::Incomplete
        } else if i == 2 {
            // ESC O and nothing more: Alt-O
            Step::Key(
                key(KeyCode::Char('O'), KeyModifiers::ALT | KeyModifiers::SHIFT),
                2,
            )
        } else {
            Step::Skip(i)
        };
    };
    let digits = std::str::from_utf8(&buf[2..i])
        .ok()
        .and_then(|s| s.parse::<u16>().ok());
    let mods = modifiers(digits);
    if let Some(code) = cursor_key(fin) {
        return Step::Key(key(code, mods), i + 1);
    }
    let code = match fin {
        b'M' => KeyCode::Enter,
        0x40..=0x7e => return Step::Skip(i + 1),
        _ => return Step::Skip(i),
    };
    Step::Key(key(code, mods), i + 1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const NONE: KeyModifiers = KeyModifiers::NONE;
    const SHIFT: KeyModifiers = KeyModifiers::SHIFT;
    const CTRL: KeyModifiers = KeyModifiers::CONTROL;
    const ALT: KeyModifiers = KeyModifiers::ALT;

    fn k(code: KeyCode, mods: KeyModifiers) -> KeyEvent {
        KeyEvent::new(code, mods)
    }

    fn c(ch: char) -> KeyEvent {
        k(KeyCode::Char(ch), NONE)
    }

    /// Everything in one feed, then the timeout.
    fn decode(bytes: &[u8]) -> Vec<KeyEvent> {
        let t0 = Instant::now();
        let mut d = Decoder::new();
        let mut out = d.feed(bytes, t0);
        out.extend(d.flush_timeout(t0 + ESC_TIMEOUT));
        out
    }

    /// The sequences as xterm (and the other terminals named) send them; xterm's ctlseqs
    /// ("PC-Style Function Keys", "VT220-Style Function Keys") is the reference.
    fn table() -> Vec<(&'static [u8], Vec<KeyEvent>)> {
        vec![
            (b"q", vec![c('q')]),
            (b"Q", vec![k(KeyCode::Char('Q'), SHIFT)]),
            ("é".as_bytes(), vec![c('é')]),
            ("€".as_bytes(), vec![c('€')]),
            ("🚗".as_bytes(), vec![c('🚗')]),
            (b"\r", vec![k(KeyCode::Enter, NONE)]),
            (b"\n", vec![k(KeyCode::Enter, NONE)]),
            (b"\r\n", vec![k(KeyCode::Enter, NONE)]),
            (b"\t", vec![k(KeyCode::Tab, NONE)]),
            (b"\x1b[Z", vec![k(KeyCode::BackTab, SHIFT)]),
            (b"\x7f", vec![k(KeyCode::Backspace, NONE)]),
            (b"\x08", vec![k(KeyCode::Backspace, NONE)]),
            (b"\x01", vec![k(KeyCode::Char('a'), CTRL)]),
            (b"\x03", vec![k(KeyCode::Char('c'), CTRL)]),
            (b"\x1a", vec![k(KeyCode::Char('z'), CTRL)]),
            (b"\x1b[A", vec![k(KeyCode::Up, NONE)]),
            (b"\x1b[B", vec![k(KeyCode::Down, NONE)]),
            (b"\x1b[C", vec![k(KeyCode::Right, NONE)]),
            (b"\x1b[D", vec![k(KeyCode::Left, NONE)]),
            (b"\x1bOA", vec![k(KeyCode::Up, NONE)]),
            (b"\x1bOC", vec![k(KeyCode::Right, NONE)]),
            (b"\x1b[H", vec![k(KeyCode::Home, NONE)]),
            (b"\x1b[F", vec![k(KeyCode::End, NONE)]),
            (b"\x1bOH", vec![k(KeyCode::Home, NONE)]),
            (b"\x1bOF", vec![k(KeyCode::End, NONE)]),
            (b"\x1b[1~", vec![k(KeyCode::Home, NONE)]),
            (b"\x1b[4~", vec![k(KeyCode::End, NONE)]),
            (b"\x1b[2~", vec![k(KeyCode::Insert, NONE)]),
            (b"\x1b[3~", vec![k(KeyCode::Delete, NONE)]),
            (b"\x1b[5~", vec![k(KeyCode::PageUp, NONE)]),
            (b"\x1b[6~", vec![k(KeyCode::PageDown, NONE)]),
            (b"\x1bOP", vec![k(KeyCode::F(1), NONE)]),
            (b"\x1bOS", vec![k(KeyCode::F(4), NONE)]),
            (b"\x1b[11~", vec![k(KeyCode::F(1), NONE)]),
            (b"\x1b[15~", vec![k(KeyCode::F(5), NONE)]),
            (b"\x1b[17~", vec![k(KeyCode::F(6), NONE)]),
            (b"\x1b[21~", vec![k(KeyCode::F(10), NONE)]),
            (b"\x1b[23~", vec![k(KeyCode::F(11), NONE)]),
            (b"\x1b[24~", vec![k(KeyCode::F(12), NONE)]),
            (b"\x1b[[A", vec![k(KeyCode::F(1), NONE)]),
            (b"\x1b[1;5C", vec![k(KeyCode::Right, CTRL)]),
            (b"\x1b[1;2C", vec![k(KeyCode::Right, SHIFT)]),
            (b"\x1b[1;3D", vec![k(KeyCode::Left, ALT)]),
            (b"\x1b[1;6A", vec![k(KeyCode::Up, SHIFT | CTRL)]),
            (b"\x1b[5;5~", vec![k(KeyCode::PageUp, CTRL)]),
            (b"\x1b[1;2P", vec![k(KeyCode::F(1), SHIFT)]),
            (b"\x1b[99;5u", vec![k(KeyCode::Char('c'), CTRL)]),
            (b"\x1b[27;5;99~", vec![k(KeyCode::Char('c'), CTRL)]),
            (b"\x1bx", vec![k(KeyCode::Char('x'), ALT)]),
            (b"\x1b\x7f", vec![k(KeyCode::Backspace, ALT)]),
            (b"\x1b", vec![k(KeyCode::Esc, NONE)]),
            (
                b"\x1b\x1b",
                vec![k(KeyCode::Esc, NONE), k(KeyCode::Esc, NONE)],
            ),
            (
                b"\x1b[1;5Cq\r",
                vec![k(KeyCode::Right, CTRL), c('q'), k(KeyCode::Enter, NONE)],
            ),
        ]
    }

    #[test]
    fn every_key_of_the_table() {
        for (bytes, want) in table() {
            assert_eq!(decode(bytes), want, "{bytes:?}");
        }
    }

    /// A key split anywhere, across two feeds at the same instant, is the same key.
    #[test]
    fn every_split_point_gives_the_same_keys() {
        let t0 = Instant::now();
        for (bytes, want) in table() {
            for cut in 1..bytes.len() {
                let mut d = Decoder::new();
                let mut out = d.feed(&bytes[..cut], t0);
                out.extend(d.feed(&bytes[cut..], t0 + ESC_TIMEOUT / 2));
                out.extend(d.flush_timeout(t0 + ESC_TIMEOUT * 3));
                assert_eq!(out, want, "{bytes:?} split at {cut}");
            }
        }
    }

    #[test]
    fn a_lone_esc_waits_for_the_timeout() {
        let t0 = Instant::now();
        let mut d = Decoder::new();
        assert!(
            d.feed(b"\x1b", t0).is_empty(),
            "an ESC may start a sequence"
        );
        assert_eq!(d.pending_deadline(), Some(t0 + ESC_TIMEOUT));
        assert!(d.flush_timeout(t0 + ESC_TIMEOUT / 2).is_empty());
        assert_eq!(
            d.flush_timeout(t0 + ESC_TIMEOUT),
            vec![k(KeyCode::Esc, NONE)]
        );
        assert_eq!(d.pending_deadline(), None);
    }

    /// Bytes that come after the timeout are keys of their own: Esc, then `[`, then `C`.
    #[test]
    fn bytes_after_the_timeout_do_not_complete_a_sequence() {
        let t0 = Instant::now();
        let mut d = Decoder::new();
        assert!(d.feed(b"\x1b", t0).is_empty());
        let out = d.feed(b"[C", t0 + ESC_TIMEOUT * 2);
        assert_eq!(
            out,
            vec![k(KeyCode::Esc, NONE), c('['), k(KeyCode::Char('C'), SHIFT)]
        );
    }

    #[test]
    fn crlf_is_one_enter_but_two_crs_or_lfs_are_two() {
        let enter = k(KeyCode::Enter, NONE);
        assert_eq!(decode(b"\r\n\r\n"), vec![enter, enter]);
        assert_eq!(decode(b"\r\r"), vec![enter, enter]);
        assert_eq!(decode(b"\n\n"), vec![enter, enter]);
        assert_eq!(decode(b"\n\r"), vec![enter, enter]);
        assert_eq!(decode(b"\rq\n"), vec![enter, c('q'), enter]);
        // split across feeds: one Enter if close together, two if a person pressed them
        let t0 = Instant::now();
        let mut d = Decoder::new();
        assert_eq!(d.feed(b"\r", t0), vec![enter]);
        assert!(d.feed(b"\n", t0 + ESC_TIMEOUT / 2).is_empty());
        assert_eq!(d.feed(b"\r", t0 + ESC_TIMEOUT), vec![enter]);
        assert_eq!(d.feed(b"\n", t0 + ESC_TIMEOUT * 3), vec![enter]);
    }

    /// Unknown and malformed input is dropped, and only its own bytes.
    #[test]
    fn unknown_and_malformed_sequences_do_not_swallow_the_next_key() {
        let q = vec![c('q')];
        for bytes in [
            &b"\x1b[99~q"[..],
            b"\x1b[<0;10;5Mq",
            b"\x1b[Iq",
            b"\x1b[?1;2cq",
            b"\x1b[1;99999999Cq",
            b"\x1bO5xq",
            b"\xffq",
            b"\x80q",
            b"\xc3q",
            b"\xe2\x82q",
            b"\xed\xa0\x80q",
        ] {
            assert_eq!(decode(bytes), q, "{bytes:?}");
        }
        assert_eq!(
            decode(b"\x1b[1\x01q"),
            vec![k(KeyCode::Char('a'), CTRL), c('q')],
            "a control byte breaks a CSI and is a key itself"
        );
        assert_eq!(decode(b"\x1b[\x1b[A"), vec![k(KeyCode::Up, NONE)]);
        let long = [b"\x1b[".as_slice(), &[b'1'; 100], b"~q"].concat();
        let out = decode(&long);
        assert_eq!(
            out.last(),
            Some(&c('q')),
            "an over-long sequence is cut off"
        );
    }

    #[test]
    fn pending_bytes_stay_bounded() {
        let t0 = Instant::now();
        let mut d = Decoder::new();
        d.feed(b"\x1b[", t0);
        for _ in 0..1000 {
            d.feed(b"1;", t0);
            assert!(d.pending.len() <= MAX_SEQUENCE);
        }
    }

    /// Everything in one feed, then the timeouts, as [`Input`]s.
    fn decode_input(bytes: &[u8]) -> Vec<Input> {
        let t0 = Instant::now();
        let mut d = Decoder::new();
        let mut out = d.feed_input(bytes, t0);
        out.extend(d.flush_input(t0 + PASTE_TIMEOUT));
        out
    }

    fn key_in(code: KeyCode, mods: KeyModifiers) -> Input {
        Input::Key(k(code, mods))
    }

    /// Issue 20: a lone 0xff ended the local lab 10 s later (crossterm read on after a byte
    /// that made no event). Bytes that are not UTF-8 are dropped and reported, a run of them
    /// as one report, and the key after them arrives.
    #[test]
    fn invalid_bytes_are_reported_and_the_next_key_still_arrives() {
        let q = key_in(KeyCode::Char('q'), NONE);
        assert_eq!(decode_input(b"\xffq"), vec![Input::Invalid(1), q.clone()]);
        assert_eq!(
            decode_input(b"\xff\xfe\x80q"),
            vec![Input::Invalid(3), q.clone()]
        );
        // an overlong NUL (C0 80) and a surrogate (ED A0 80): every byte of them invalid
        assert_eq!(
            decode_input(b"\xc0\x80q"),
            vec![Input::Invalid(2), q.clone()]
        );
        assert_eq!(
            decode_input(b"\xed\xa0\x80q"),
            vec![Input::Invalid(3), q.clone()]
        );
        // a character cut off at the end is invalid once no more bytes come
        assert_eq!(decode_input(b"\xe2\x82"), vec![Input::Invalid(2)]);
        // ESC before an invalid byte: the Esc key, then the report
        assert_eq!(
            decode_input(b"\x1b\xff"),
            vec![key_in(KeyCode::Esc, NONE), Input::Invalid(1)]
        );
        // a character split across feeds is no invalid input
        let t0 = Instant::now();
        let mut d = Decoder::new();
        assert!(d.feed_input(&"é".as_bytes()[..1], t0).is_empty());
        assert_eq!(
            d.feed_input(&"é".as_bytes()[1..], t0),
            vec![key_in(KeyCode::Char('é'), NONE)]
        );
    }

    /// Pasted text is no keys: a pasted `q`, arrow or Enter does nothing as a key.
    #[test]
    fn a_bracketed_paste_is_one_input() {
        assert_eq!(
            decode_input(b"\x1b[200~q\x1b[A\r\x1b[201~x"),
            vec![
                Input::Paste {
                    text: "q\x1b[A\r".into(),
                    cut: 0
                },
                key_in(KeyCode::Char('x'), NONE)
            ]
        );
        // what looks like the start of the end marker is text
        assert_eq!(
            decode_input(b"\x1b[200~a\x1b[201b\x1b\x1b[201~"),
            vec![Input::Paste {
                text: "a\x1b[201b\x1b".into(),
                cut: 0
            }]
        );
        // an empty paste
        assert_eq!(
            decode_input(b"\x1b[200~\x1b[201~"),
            vec![Input::Paste {
                text: String::new(),
                cut: 0
            }]
        );
        // an end marker alone is dropped
        assert_eq!(
            decode_input(b"\x1b[201~q"),
            vec![key_in(KeyCode::Char('q'), NONE)]
        );
    }

    /// The paste's markers split anywhere across feeds give the same input.
    #[test]
    fn a_paste_split_anywhere_is_the_same_paste() {
        let bytes = b"\x1b[200~1.5\x1b[201~\x1b[A";
        let want = decode_input(bytes);
        assert_eq!(
            want,
            vec![
                Input::Paste {
                    text: "1.5".into(),
                    cut: 0
                },
                key_in(KeyCode::Up, NONE)
            ]
        );
        let t0 = Instant::now();
        for cut in 1..bytes.len() {
            let mut d = Decoder::new();
            let mut out = d.feed_input(&bytes[..cut], t0);
            out.extend(d.feed_input(&bytes[cut..], t0 + ESC_TIMEOUT / 2));
            out.extend(d.flush_input(t0 + PASTE_TIMEOUT * 3));
            assert_eq!(out, want, "split at {cut}");
        }
    }

    /// Issue 20: a 50 000-character paste kept the lab busy 14.5 s and deaf to Esc (crossterm
    /// parsed the whole paste again at every byte). Here it streams through: at most
    /// [`PASTE_KEPT`] bytes are kept while it arrives, the rest counted, and an Esc right
    /// after it is the Esc key at its timeout.
    #[test]
    fn a_big_paste_is_bounded_and_esc_works_right_after_it() {
        let t0 = Instant::now();
        let mut d = Decoder::new();
        let mut out = d.feed_input(b"\x1b[200~", t0);
        let chunk = [b'7'; 1000];
        for _ in 0..50 {
            out.extend(d.feed_input(&chunk, t0));
            assert!(d.pending.len() <= MAX_SEQUENCE);
            assert!(d.paste.as_ref().is_some_and(|p| p.kept.len() <= PASTE_KEPT));
        }
        assert!(out.is_empty(), "nothing before the paste ends: {out:?}");
        let out = d.feed_input(b"\x1b[201~\x1b", t0);
        assert_eq!(
            out,
            vec![Input::Paste {
                text: "7".repeat(PASTE_KEPT),
                cut: 50_000 - PASTE_KEPT
            }]
        );
        assert!(!d.in_paste());
        assert_eq!(d.pending_deadline(), Some(t0 + ESC_TIMEOUT));
        assert_eq!(
            d.flush_input(t0 + ESC_TIMEOUT),
            vec![key_in(KeyCode::Esc, NONE)]
        );
    }

    /// A character cut by the limit goes with the rest (no U+FFFD at the end).
    #[test]
    fn a_paste_cut_mid_character_keeps_whole_characters() {
        let mut bytes = b"\x1b[200~".to_vec();
        bytes.extend(std::iter::repeat_n(b'x', PASTE_KEPT - 1));
        bytes.extend("éé".as_bytes());
        bytes.extend(b"\x1b[201~");
        assert_eq!(
            decode_input(&bytes),
            vec![Input::Paste {
                text: "x".repeat(PASTE_KEPT - 1),
                cut: 4
            }]
        );
    }

    /// A paste whose end marker is lost ends [`PASTE_TIMEOUT`] after its last byte.
    #[test]
    fn an_unterminated_paste_ends_after_its_timeout() {
        let t0 = Instant::now();
        let mut d = Decoder::new();
        assert!(d.feed_input(b"\x1b[200~abc\x1b[20", t0).is_empty());
        assert_eq!(d.pending_deadline(), Some(t0 + PASTE_TIMEOUT));
        assert!(d.flush_input(t0 + PASTE_TIMEOUT / 2).is_empty());
        assert_eq!(
            d.flush_input(t0 + PASTE_TIMEOUT),
            vec![Input::Paste {
                text: "abc\x1b[20".into(),
                cut: 0
            }]
        );
        assert_eq!(d.pending_deadline(), None);
        assert_eq!(d.feed(b"q", t0 + PASTE_TIMEOUT * 2), vec![c('q')]);
    }

    proptest! {
        /// Arbitrary bytes in arbitrary pieces never panic, and (without time passing) give the
        /// same keys as the whole in one piece.
        #[test]
        fn arbitrary_bytes_in_pieces(bytes in proptest::collection::vec(any::<u8>(), 0..64),
                                     cuts in proptest::collection::vec(0usize..64, 0..6)) {
            let t0 = Instant::now();
            let whole = decode(&bytes);
            let mut cuts: Vec<usize> = cuts.into_iter().filter(|c| *c <= bytes.len()).collect();
            cuts.sort_unstable();
            let mut d = Decoder::new();
            let mut out = Vec::new();
            let mut from = 0;
            for cut in cuts.into_iter().chain([bytes.len()]) {
                out.extend(d.feed(&bytes[from..cut], t0));
                from = cut;
            }
            out.extend(d.flush_timeout(t0 + ESC_TIMEOUT));
            prop_assert_eq!(out, whole);
        }

        /// Whatever came before, once its wait is over the next key arrives intact.
        #[test]
        fn garbage_then_a_key(bytes in proptest::collection::vec(any::<u8>(), 0..64)) {
            let t0 = Instant::now();
            let mut d = Decoder::new();
            d.feed(&bytes, t0);
            d.flush_timeout(t0 + ESC_TIMEOUT);
            prop_assert_eq!(d.feed(b"q", t0 + ESC_TIMEOUT * 2), vec![c('q')]);
        }
    }
}
