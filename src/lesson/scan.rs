//! The line scanner of a lesson file: TOML front matter between `+++` lines, steps split by a
//! line holding only `---` (outside fenced code), and fenced blocks with their info string.
//! Everything keeps byte offsets into the file so that messages can point at `LINE:COL`.

/// One piece of a step: Markdown text, or a fenced block.
#[derive(Debug, Clone, PartialEq)]
pub enum Part<'a> {
    /// Markdown text (may contain ordinary code fences).
    Text(&'a str),
    /// A fenced block whose first info word is `name`.
    Fence {
        name: &'a str,
        /// The whole block, fences included, for blocks that turn out to be ordinary code.
        raw: &'a str,
        /// The text between the fences.
        body: &'a str,
        /// Byte offset of `body` in the file.
        body_offset: usize,
        /// Byte offset of the opening fence line.
        offset: usize,
    },
}

/// A problem found by the scanner: byte offset and message.
#[derive(Debug, Clone, PartialEq)]
pub struct ScanError {
    pub offset: usize,
    pub message: String,
}

/// A scanned lesson file.
#[derive(Debug, Clone, Default)]
pub struct Scanned<'a> {
    /// The front matter text and its byte offset in the file.
    pub front: Option<(&'a str, usize)>,
    pub steps: Vec<Vec<Part<'a>>>,
    pub errors: Vec<ScanError>,
}

/// The deepest nesting of lists and block quotes a lesson may have. Deeper text is a mistake
/// (or an attack: a line of 40 000 `- ` nests 40 000 lists); `check` reports it, and the TUI
/// renders anything deeper flattened at this depth.
pub const MAX_NESTING: usize = 16;

/// The first place where lists and block quotes nest deeper than [`MAX_NESTING`].
pub fn nesting_error(md: &str) -> Option<ScanError> {
    use pulldown_cmark::{Event, Parser, Tag, TagEnd};
    let mut depth = 0usize;
    for (ev, range) in Parser::new(md).into_offset_iter() {
        match ev {
            Event::Start(Tag::List(_) | Tag::BlockQuote(_)) => {
                depth += 1;
                if depth > MAX_NESTING {
                    return Some(ScanError {
                        offset: range.start,
                        message: format!(
                            "lists and quotes nest more than {MAX_NESTING} levels deep here; \
                             flatten them (the lab shows deeper levels at level {MAX_NESTING})"
                        ),
                    });
                }
            }
            Event::End(TagEnd::List(_) | TagEnd::BlockQuote(_)) => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
    None
}

/// Lines with their byte offsets (the line includes its `\n`).
fn lines(text: &str) -> Vec<(usize, &str)> {
    let mut out = Vec::new();
    let mut off = 0;
    for l in text.split_inclusive('\n') {
        out.push((off, l));
        off += l.len();
    }
    out
}

/// An opening fence: (fence char, fence length, info string).
fn fence_open(line: &str) -> Option<(char, usize, &str)> {
    let t = line.trim_end_matches(['\n', '\r']);
    let indent = t.len() - t.trim_start_matches(' ').len();
    if indent > 3 {
        return None;
    }
    let t = &t[indent..];
    let c = t.chars().next()?;
    if c != '`' && c != '~' {
        return None;
    }
    let n = t.len() - t.trim_start_matches(c).len();
    if n < 3 {
        return None;
    }
    let info = t[n..].trim();
    if c == '`' && info.contains('`') {
        return None;
    }
    Some((c, n, info))
}

fn fence_close(line: &str, c: char, n: usize) -> bool {
    let t = line.trim();
    let m = t.len() - t.trim_start_matches(c).len();
    m >= n && m == t.len() && (line.len() - line.trim_start_matches(' ').len()) <= 3
}

/// Scans a lesson file. `directive` says which info words are directives (their blocks become
/// [`Part::Fence`]); other fenced blocks stay in the Markdown text.
pub fn scan<'a>(text: &'a str, directive: &dyn Fn(&str) -> bool) -> Scanned<'a> {
    let mut s = Scanned::default();
    let ls = lines(text);
    let mut i = 0;
    // front matter
    match ls.first() {
        Some((_, l)) if l.trim_end() == "+++" => {
            let start = l.len();
            match ls.iter().skip(1).position(|(_, l)| l.trim_end() == "+++") {
                Some(k) => {
                    let (end, _) = ls[k + 1];
                    s.front = Some((&text[start..end], start));
                    i = k + 2;
                }
                None => {
                    s.errors.push(ScanError {
                        offset: 0,
                        message: "the front matter opened by '+++' on line 1 is never closed by a second '+++' line".into(),
                    });
                    return s;
                }
            }
        }
        _ => s.errors.push(ScanError {
            offset: 0,
            message: "a lesson must start with TOML front matter between two '+++' lines (id, title, model, ...)".into(),
        }),
    }
    let mut step: Vec<Part<'a>> = Vec::new();
    let mut text_start = ls.get(i).map_or(text.len(), |(o, _)| *o);
    let flush = |step: &mut Vec<Part<'a>>, from: usize, to: usize| {
        if to > from {
            step.push(Part::Text(&text[from..to]));
        }
    };
    while i < ls.len() {
        let (off, line) = ls[i];
        if line.trim() == "---" {
            flush(&mut step, text_start, off);
            s.steps.push(std::mem::take(&mut step));
            text_start = off + line.len();
            i += 1;
            continue;
        }
        if let Some((c, n, info)) = fence_open(line) {
            let name = info.split_whitespace().next().unwrap_or("");
            let close = ls
                .iter()
                .skip(i + 1)
                .position(|(_, l)| fence_close(l, c, n))
                .map(|k| k + i + 1);
            // a directive's body is TOML, which never holds a fence line with an info word:
            // such a line means the directive was left open (and the fence that closes the
            // next block would otherwise swallow the prose between them)
            let inner = ls
                .iter()
                .enumerate()
                .skip(i + 1)
                .take(close.map_or(ls.len(), |j| j) - (i + 1))
                .find(|(_, (_, l))| {
                    fence_open(l).is_some_and(|(_, _, info)| !info.trim().is_empty())
                        || l.trim() == "+++"
                })
                .map(|(k, _)| k)
                .filter(|_| directive(name));
            if let Some(k) = inner {
                let (koff, kline) = ls[k];
                let line_no = text[..koff].matches('\n').count() + 1;
                s.errors.push(ScanError {
                    offset: off,
                    message: format!(
                        "this '{}' block is never closed: line {line_no} ('{}') opens another block first; close it with {} on a line of its own",
                        line.trim(),
                        kline.trim(),
                        c.to_string().repeat(n)
                    ),
                });
                // the open block is left out (its TOML would report the prose it swallowed)
                flush(&mut step, text_start, off);
                text_start = koff;
                i = k;
                continue;
            }
            let Some(j) = close else {
                s.errors.push(ScanError {
                    offset: off,
                    message: format!("this code block ('{}') is never closed", line.trim()),
                });
                break;
            };
            if directive(name) {
                flush(&mut step, text_start, off);
                let body_offset = off + line.len();
                let (close_off, close_line) = ls[j];
                step.push(Part::Fence {
                    name,
                    raw: &text[off..close_off + close_line.len()],
                    body: &text[body_offset..close_off],
                    body_offset,
                    offset: off,
                });
                text_start = close_off + close_line.len();
            }
            i = j + 1;
            continue;
        }
        i += 1;
    }
    flush(&mut step, text_start, text.len());
    s.steps.push(step);
    s
}

/// The first ATX heading (`# Title`) of a Markdown text outside code fences.
pub fn first_heading(md: &str) -> Option<String> {
    let mut fence: Option<(char, usize)> = None;
    for line in md.lines() {
        if let Some((c, n)) = fence {
            if fence_close(line, c, n) {
                fence = None;
            }
            continue;
        }
        if let Some((c, n, _)) = fence_open(line) {
            fence = Some((c, n));
            continue;
        }
        let t = line.trim_start();
        let hashes = t.len() - t.trim_start_matches('#').len();
        if (1..=6).contains(&hashes) && t[hashes..].starts_with([' ', '\t']) {
            let title = t[hashes..].trim().trim_end_matches('#').trim();
            if !title.is_empty() {
                return Some(title.to_string());
            }
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    const LESSON: &str = "+++\nid = \"x\"\n+++\n# One\n\ntext\n\n```text\n---\n```\n\n---\n\n## Two\n```chart\nkind = \"bode\"\n```\nafter\n";

    #[test]
    fn splits_steps_and_directives() {
        let s = scan(LESSON, &|n| n == "chart");
        assert!(s.errors.is_empty(), "{:?}", s.errors);
        assert_eq!(s.front, Some(("id = \"x\"\n", 4)));
        assert_eq!(
            s.steps.len(),
            2,
            "the --- inside the text fence does not split"
        );
        let Part::Fence {
            name,
            body,
            body_offset,
            ..
        } = &s.steps[1][1]
        else {
            panic!("{:?}", s.steps[1])
        };
        assert_eq!(*name, "chart");
        assert_eq!(*body, "kind = \"bode\"\n");
        assert_eq!(&LESSON[*body_offset..*body_offset + 4], "kind");
        let Part::Text(t) = &s.steps[0][0] else {
            panic!()
        };
        assert_eq!(first_heading(t).as_deref(), Some("One"));
    }

    #[test]
    fn reports_unclosed_blocks() {
        let s = scan("+++\nid = 1\n", &|_| true);
        assert_eq!(s.errors.len(), 1);
        let s = scan("+++\n+++\n```chart\nkind = 1\n", &|_| true);
        assert_eq!(s.errors[0].offset, 8);
        let s = scan("# no front matter\n", &|_| true);
        assert_eq!(s.errors.len(), 1);
    }
}
