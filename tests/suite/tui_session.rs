//! The lab over a byte stream, headless: bytes in through `tui::session::Session` (the key
//! decoder, the key map, `update`), frames out to a `Vec<u8>`, as the SSH classroom will run
//! it. The reference for every session is the same keys replayed straight through
//! `handle_key` (as tests/tui_snapshots.rs does) and rendered into ratatui's TestBackend: the
//! two must agree cell for cell.

use std::time::{Duration, Instant};

use ratatui::backend::TestBackend;
use ratatui::Terminal;
use suspension_lab::catalog::Catalog;
use suspension_lab::tui::app::App;
use suspension_lab::tui::input::ESC_TIMEOUT;
use suspension_lab::tui::session::{Session, ENTER, LEAVE};
use suspension_lab::tui::theme::Theme;
use suspension_lab::tui::{handle_key, keys, view, TICK};

fn lab() -> App {
    let model = Catalog::builtin()
        .expect("built-in models load")
        .get("quarter-car")
        .expect("quarter-car exists");
    App::lab(model, &[], Theme::default()).expect("lab opens")
}

/// The reference: the key string replayed through `handle_key`, rendered at w x h.
fn reference(keys_: &str, w: u16, h: u16) -> TestBackend {
    let mut app = lab();
    for k in keys::parse_keys(keys_).expect("valid key string") {
        handle_key(&mut app, k);
    }
    render(&app, w, h)
}

fn render(app: &App, w: u16, h: u16) -> TestBackend {
    let mut t = Terminal::new(TestBackend::new(w, h)).expect("test terminal");
    t.draw(|f| view::view(app, f)).expect("draw");
    t.backend().clone()
}

fn contains(haystack: &[u8], needle: &[u8]) -> bool {
    haystack.windows(needle.len()).any(|w| w == needle)
}

/// Every cursor move (`ESC [ row ; col H`) in the output, 1-based as written.
fn moves(out: &[u8]) -> Vec<(u16, u16)> {
    let s = String::from_utf8_lossy(out);
    let mut v = Vec::new();
    for part in s.split("\x1b[").skip(1) {
        let Some(end) = part.find(|c: char| !(c.is_ascii_digit() || c == ';')) else {
            continue;
        };
        if part[end..].starts_with('H') {
            let mut it = part[..end].split(';').map(|n| n.parse().unwrap_or(1));
            let row = it.next().unwrap_or(1);
            let col = it.next().unwrap_or(1);
            v.push((row, col));
        }
    }
    v
}

/// The screen a terminal shows after these bytes, as text rows: a small VT interpreter of
/// what ratatui's crossterm backend writes (cursor moves `CSI r;c H`, clears `CSI J` / `CSI K`,
/// attributes `CSI m` ignored, printable characters one cell each).
fn screen(out: &[u8], w: u16, h: u16) -> Vec<String> {
    let (w, h) = (w as usize, h as usize);
    let mut grid = vec![vec![" ".to_string(); w]; h];
    let (mut x, mut y) = (0usize, 0usize);
    let text = String::from_utf8_lossy(out);
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        if c == '\x1b' {
            if chars.peek() != Some(&'[') {
                chars.next();
                continue;
            }
            chars.next();
            let mut params = String::new();
            let mut fin = ' ';
            for p in chars.by_ref() {
                if ('\x40'..='\x7e').contains(&p) {
                    fin = p;
                    break;
                }
                params.push(p);
            }
            let nums: Vec<usize> = params.split(';').map(|n| n.parse().unwrap_or(0)).collect();
            let n0 = nums.first().copied().unwrap_or(0);
            match (fin, params.starts_with('?')) {
                ('H', false) => {
                    y = n0.max(1) - 1;
                    x = nums.get(1).copied().unwrap_or(1).max(1) - 1;
                }
                ('J', false) => {
                    for (r, row) in grid.iter_mut().enumerate() {
                        for (col, cell) in row.iter_mut().enumerate() {
                            if n0 == 2 || r > y || (r == y && col >= x) {
                                *cell = " ".into();
                            }
                        }
                    }
                }
                ('K', false) => {
                    if let Some(row) = grid.get_mut(y) {
                        for (col, cell) in row.iter_mut().enumerate() {
                            if n0 == 2 || col >= x {
                                *cell = " ".into();
                            }
                        }
                    }
                }
                _ => {}
            }
        } else if !c.is_control() {
            if let Some(cell) = grid.get_mut(y).and_then(|r| r.get_mut(x)) {
                *cell = c.to_string();
            }
            x += 1;
        }
    }
    grid.into_iter().map(|r| r.concat()).collect()
}

fn rows(b: &TestBackend) -> Vec<String> {
    let buf = b.buffer();
    (0..buf.area.height)
        .map(|y| {
            (0..buf.area.width)
                .map(|x| buf[(x, y)].symbol().to_string())
                .collect::<String>()
        })
        .collect()
}

/// Bytes for `<Down><Down><Down><Right><Right><Right>` (the damping slider up three steps),
/// in the forms different terminals send: CSI and SS3 arrows.
const MOVE_DAMPING: &[u8] = b"\x1b[B\x1bOB\x1b[B\x1b[C\x1bOC\x1b[C";
const MOVE_DAMPING_KEYS: &str = "<Down><Down><Down><Right><Right><Right>";

#[test]
fn bytes_in_frames_out_and_quit() {
    for (w, h) in [(80, 24), (120, 40)] {
        let t0 = Instant::now();
        let mut s = Session::new(lab(), Vec::new(), w, h, t0).expect("session");
        assert!(s.writer().is_empty(), "nothing is written before enter");
        s.enter().expect("enter");
        assert!(
            s.writer().starts_with(ENTER),
            "alternate screen, cursor hidden"
        );
        assert!(s.draw().expect("draw"), "the first frame is drawn");
        let first = s.writer().len();
        assert!(contains(s.writer(), b"Parameters of quarter-car"));
        assert!(
            moves(s.writer()).iter().all(|&(r, c)| r <= h && c <= w),
            "every write stays inside {w}x{h}"
        );
        assert!(!s.draw().expect("draw"), "nothing changed: no frame");
        assert_eq!(s.writer().len(), first, "and no bytes");
        s.feed(MOVE_DAMPING, t0);
        assert!(s.draw().expect("draw"));
        assert_eq!(
            screen(s.writer(), w, h),
            rows(&reference(MOVE_DAMPING_KEYS, w, h)),
            "the bytes written draw the screen the keys give, at {w}x{h}"
        );
        assert!(screen(s.writer(), w, h)
            .iter()
            .any(|r| r.contains("1300 N s/m")));
        assert_eq!(
            render(s.app(), w, h),
            reference(MOVE_DAMPING_KEYS, w, h),
            "bytes and keys give the same screen at {w}x{h}"
        );
        assert!(!s.wants_quit());
        s.feed(b"q", t0);
        assert!(s.wants_quit(), "q quits the sandbox");
        s.leave().expect("leave");
        assert!(s.writer().ends_with(LEAVE), "main screen, cursor shown");
    }
}

/// An arrow key split across feeds (as across SSH packets) at every point is still the key.
#[test]
fn keys_split_across_feeds() {
    let t0 = Instant::now();
    let want = reference(MOVE_DAMPING_KEYS, 80, 24);
    for cut in 1..MOVE_DAMPING.len() {
        let mut s = Session::new(lab(), Vec::new(), 80, 24, t0).expect("session");
        s.feed(&MOVE_DAMPING[..cut], t0);
        s.tick(t0 + ESC_TIMEOUT / 2);
        s.feed(&MOVE_DAMPING[cut..], t0 + ESC_TIMEOUT / 2);
        assert_eq!(render(s.app(), 80, 24), want, "split at {cut}");
    }
    // one byte a feed
    let mut s = Session::new(lab(), Vec::new(), 80, 24, t0).expect("session");
    for b in MOVE_DAMPING {
        s.feed(std::slice::from_ref(b), t0);
    }
    assert_eq!(render(s.app(), 80, 24), want, "one byte a feed");
}

/// Enter starts typing a value; a lone Esc cancels it once its wait is over (and not before).
#[test]
fn a_lone_esc_is_told_by_its_timeout() {
    let t0 = Instant::now();
    let mut s = Session::new(lab(), Vec::new(), 80, 24, t0).expect("session");
    s.feed(b"\r12", t0);
    assert!(s.app().editing(), "Enter types a value");
    s.feed(b"\x1b", t0);
    assert_eq!(
        s.deadline(t0),
        t0 + ESC_TIMEOUT,
        "the loop must wake for the Esc"
    );
    s.tick(t0 + ESC_TIMEOUT - Duration::from_millis(1));
    assert!(s.app().editing(), "an ESC may still start a sequence");
    s.tick(t0 + ESC_TIMEOUT);
    assert!(!s.app().editing(), "Esc cancelled the typing");
    assert!(!s.wants_quit());
    // Ctrl-C as a byte (raw mode: no signal) quits
    s.feed(b"\x03", t0 + ESC_TIMEOUT);
    assert!(s.wants_quit());
}

/// The modes view animates through `tick`, one frame a period.
#[test]
fn ticks_animate_the_modes_view() {
    let t0 = Instant::now();
    let mut s = Session::new(lab(), Vec::new(), 80, 24, t0).expect("session");
    s.feed(b"6", t0);
    s.draw().expect("draw");
    let frame = s.app().frame;
    assert_eq!(s.deadline(t0), t0 + TICK);
    s.tick(t0 + TICK);
    assert_eq!(s.app().frame, frame + 1);
    let before = s.writer().len();
    assert!(s.draw().expect("draw"), "an animation tick draws");
    assert!(s.writer().len() > before);
}

/// A resize is told, not queried: frames follow the new size, down to one too small for the
/// lab (which says so and still quits on q).
#[test]
fn resize_to_too_small_and_back() {
    let t0 = Instant::now();
    let mut s = Session::new(lab(), Vec::new(), 120, 40, t0).expect("session");
    s.enter().expect("enter");
    s.draw().expect("draw");
    s.resize(20, 5).expect("resize");
    assert_eq!(s.size(), (20, 5));
    let before = s.writer().len();
    assert!(s.draw().expect("draw"), "a resize redraws");
    let out = &s.writer()[before..];
    assert!(
        contains(out, b"please enlarge"),
        "{}",
        String::from_utf8_lossy(out)
    );
    assert!(
        moves(out).iter().all(|&(r, c)| r <= 5 && c <= 20),
        "every write stays inside 20x5: {:?}",
        moves(out)
    );
    assert_eq!(render(s.app(), 20, 5), reference("", 20, 5));
    assert_eq!(screen(s.writer(), 20, 5), rows(&reference("", 20, 5)));
    s.resize(80, 24).expect("resize");
    let before = s.writer().len();
    s.draw().expect("draw");
    assert!(contains(
        &s.writer()[before..],
        b"Parameters of quarter-car"
    ));
    s.resize(0, 0).expect("a zero size is no panic");
    s.draw().expect("draw at 0x0");
    s.feed(b"q", t0);
    assert!(s.wants_quit());
}

/// The SSH classroom runs each session on a worker of an async runtime: it must be Send.
#[test]
fn a_session_can_move_between_threads() {
    fn send<T: Send>() {}
    send::<Session<Vec<u8>>>();
}

/// A pack of one lesson whose first page is `body` (Markdown), in a directory of its own.
fn one_lesson_pack(tag: &str, body: &str) -> (std::path::PathBuf, suspension_lab::lesson::Pack) {
    let dir = std::env::temp_dir().join(format!("sl-session-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    std::fs::write(
        dir.join("pack.toml"),
        "format_version = 1\nid = \"big\"\ntitle = \"Big\"\nlessons = [\"01-big.md\"]\n",
    )
    .expect("pack.toml");
    std::fs::write(
        dir.join("01-big.md"),
        format!(
            "+++\nid = \"big\"\ntitle = \"Big\"\nmodel = \"quarter-car\"\n+++\n\n# Big\n\n{body}\n"
        ),
    )
    .expect("lesson");
    let pack = suspension_lab::lesson::Pack::load(&dir).expect("the pack loads");
    (dir, pack)
}

use suspension_lab::tui::text_layout::Work;

/// The layout work of the lesson page on screen.
fn layout_work(s: &Session<Vec<u8>>) -> Work {
    match s.app().screen() {
        Some(suspension_lab::tui::app::Screen::Lesson(v)) => v.layout.work(),
        _ => panic!("not on a lesson page"),
    }
}

/// Issue 20 item 10: a 4 MB line cost 1.3-2.1 s a key and a 100 000-line lesson 0.9-1.5 s:
/// every frame rendered the Markdown and wrapped all of it (and counted rows and the scroll in
/// u16, so a page past 65 535 rows could not be scrolled to its end). Now the text is laid out once
/// per content and width: after the page opened and was scrolled once (the scroll limit is
/// measured at the narrowest panel's width), 59 keys and frames through the session driver
/// (scrolls, sideways, help) add no layout; a resize adds one wrap (at the new width), and
/// going back to the old size none.
fn big_lesson_keys_do_bounded_work(tag: &str, body: &str, first_words: &str) -> Session<Vec<u8>> {
    let (dir, pack) = one_lesson_pack(tag, body);
    let key = pack.progress_key("ann");
    let app = App::home(
        std::sync::Arc::new(pack),
        suspension_lab::progress::Progress::new(key),
        None,
        Theme::default(),
    );
    let t0 = Instant::now();
    let mut s = Session::new(app, Vec::new(), 80, 24, t0).expect("session");
    s.feed(b"\r", t0);
    s.draw().expect("draw");
    let text = screen(s.writer(), 80, 24).join("\n");
    assert!(text.contains(first_words), "{text}");
    assert_eq!(
        layout_work(&s),
        Work {
            renders: 1,
            wraps: 1
        },
        "the page opened: rendered once, wrapped at the panel's width"
    );
    // the first scroll measures the text at the narrowest panel's width (its limit)
    s.feed(b"j", t0);
    s.draw().expect("draw");
    let opened = layout_work(&s);
    assert_eq!(
        opened,
        Work {
            renders: 1,
            wraps: 2
        }
    );
    let mut t = t0;
    for k in 0..59 {
        t += Duration::from_millis(5);
        let bytes: &[u8] = match k % 6 {
            0 | 1 => b"j",
            2 => b"k",
            3 => b"}",
            4 => b"{",
            _ => b"?",
        };
        s.feed(bytes, t);
        s.tick(t);
        s.draw().expect("draw");
    }
    assert_eq!(layout_work(&s), opened, "keys laid the text out again");
    let after = screen(s.writer(), 80, 24).join("\n");
    assert!(after.contains("more lines (j)"), "{after}");
    s.resize(100, 30).expect("resize");
    s.draw().expect("draw");
    let wider = layout_work(&s);
    assert_eq!(wider.renders, 1);
    assert_eq!(wider.wraps, opened.wraps + 1, "one wrap at the new width");
    s.resize(80, 24).expect("resize");
    s.draw().expect("draw");
    assert_eq!(layout_work(&s), wider, "the old width is still laid out");
    let _ = std::fs::remove_dir_all(&dir);
    s
}

#[test]
fn a_lesson_with_a_1_mb_line_lays_out_once() {
    // one paragraph of 1.2 MB: 200 000 words on one line
    let body = "Damping takes energy out. ".repeat(46_000);
    big_lesson_keys_do_bounded_work("line", &body, "Damping takes energy out.");
}

#[test]
fn a_lesson_of_100_000_lines_lays_out_once() {
    // 100 000 lines, each its own paragraph line (a hard break keeps them apart)
    let body: String = (0..100_000).map(|i| format!("line {i}  \n")).collect();
    let mut s = big_lesson_keys_do_bounded_work("lines", &body, "line 0");
    // the end of the page is in reach (a u16 scroll stopped at row 65 535): the heading and
    // its blank line come first, so row 100 001 is the last line
    if let Some(suspension_lab::tui::app::Screen::Lesson(v)) = s.app_mut().screens.last_mut() {
        v.scroll = 99_999;
    }
    s.repaint().expect("repaint");
    s.draw().expect("draw");
    let end = screen(s.writer(), 80, 24).join("\n");
    assert!(end.contains("line 99999"), "{end}");
    assert!(!end.contains("more lines (j)"), "{end}");
}

/// The classroom's path (issue 20 item 11): over a byte stream an invalid byte is a notice
/// and the lab goes on; a 50 000-`q` bracketed paste is no keys (the first `q` would quit)
/// and is ignored with a notice; an Esc right after it is the Esc key at its timeout (it
/// quits from the first screen).
#[test]
fn invalid_bytes_and_a_big_paste_over_a_byte_stream() {
    let t0 = Instant::now();
    let mut s = Session::new(lab(), Vec::new(), 80, 24, t0).expect("session");
    s.enter().expect("enter");
    assert!(
        contains(s.writer(), b"\x1b[?2004h"),
        "bracketed paste asked for"
    );
    s.feed(b"\xff", t0);
    s.draw().expect("draw");
    let shown = screen(s.writer(), 80, 24).join("\n");
    assert!(shown.contains("not UTF-8 text"), "{shown}");
    assert!(!s.wants_quit());
    let mut paste = b"\x1b[200~".to_vec();
    paste.extend(std::iter::repeat_n(b'q', 50_000));
    paste.extend(b"\x1b[201~\x1b");
    // as an SSH channel delivers it: in 32 KiB pieces
    for piece in paste.chunks(32 * 1024) {
        s.feed(piece, t0);
    }
    assert!(!s.wants_quit(), "pasted q's are no keys");
    s.draw().expect("draw");
    let shown = screen(s.writer(), 80, 24).join("\n");
    assert!(shown.contains("a paste is ignored here"), "{shown}");
    assert_eq!(s.deadline(t0), t0 + ESC_TIMEOUT, "the Esc waits its 50 ms");
    s.tick(t0 + ESC_TIMEOUT);
    assert!(s.wants_quit(), "Esc after the paste");
}
