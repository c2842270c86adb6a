//! The one key map: every key, the message it sends, the screen it applies to and its help
//! text. The help overlay and the status bar are generated from this table, so they cannot
//! drift apart from what the keys do. The table itself is in [`super::keymap`].

use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyEventKind, KeyModifiers};

use super::app::{App, Message};
pub use super::keymap::{Binding, Context, KEYMAP};
use Context::*;

/// The contexts in force, most specific first.
pub fn contexts(app: &App) -> Vec<Context> {
    if app.help {
        return vec![Help];
    }
    if app.editing() {
        return vec![Edit];
    }
    let mut v = Vec::new();
    match app.screen() {
        Some(super::app::Screen::Home(_)) => v.push(Home),
        Some(super::app::Screen::Lesson(_)) => v.push(Lesson),
        _ => {}
    }
    if app.live().is_some() {
        if app.animating()
            || app
                .live()
                .is_some_and(|l| matches!(l.result, Ok(crate::experiment::Outcome::Modes(_))))
        {
            v.push(Modes);
        }
        v.push(Sliders);
    }
    v.push(Global);
    v
}

fn matches(key: &KeyEvent, (code, mods): (KeyCode, KeyModifiers)) -> bool {
    let relevant = KeyModifiers::SHIFT | KeyModifiers::CONTROL | KeyModifiers::ALT;
    let have = key.modifiers & relevant;
    match (key.code, code) {
        (KeyCode::Char(a), KeyCode::Char(b)) => {
            a == b && (have - KeyModifiers::SHIFT) == (mods - KeyModifiers::SHIFT)
        }
        (a, b) => a == b && have == mods,
    }
}

/// The message a key sends in the current state (key presses only; releases and repeats
/// reported as separate kinds are ignored).
pub fn message(app: &App, key: KeyEvent) -> Option<Message> {
    if key.kind != KeyEventKind::Press {
        return None;
    }
    let ctxs = contexts(app);
    for ctx in &ctxs {
        for bnd in KEYMAP.iter().filter(|b| b.context == *ctx) {
            if bnd.keys.iter().any(|k| matches(&key, *k)) {
                return bnd.message;
            }
        }
    }
    match ctxs.first() {
        Some(Edit) => match key.code {
            KeyCode::Char(c) if !key.modifiers.contains(KeyModifiers::CONTROL) => {
                Some(Message::EditChar(c))
            }
            _ => None,
        },
        Some(Help) => Some(Message::Back),
        _ => None,
    }
}

/// The status-bar hints in force: (keys, what), most specific first.
pub fn status_hints(app: &App) -> Vec<(&'static str, &'static str)> {
    // the global keys (help, quit) first, so a narrow status bar still shows them
    let mut ctxs = contexts(app);
    if let Some(i) = ctxs.iter().position(|c| *c == Global) {
        ctxs.remove(i);
        ctxs.insert(0, Global);
    }
    // page keys that do nothing on this page stay out of the status bar (the help lists them)
    let (more_questions, more_lives) = match app.screen() {
        Some(super::app::Screen::Lesson(v)) => {
            (!v.waiting_questions.is_empty(), !v.waiting_lives.is_empty())
        }
        _ => (false, false),
    };
    let mut out = Vec::new();
    for ctx in ctxs {
        for bnd in KEYMAP.iter().filter(|b| b.context == ctx) {
            let idle = match bnd.message {
                Some(Message::NextQuestion) => !more_questions,
                Some(Message::NextLive) => !more_lives,
                _ => false,
            };
            if idle {
                continue;
            }
            if let Some(s) = bnd.status {
                let label = match bnd.message {
                    Some(Message::FocusPrev) => "↑↓",
                    Some(Message::Step(_)) => "←→",
                    Some(Message::Choose(_)) => "1-8",
                    _ => bnd.label,
                };
                out.push((label, s));
            }
        }
    }
    out
}

/// The help overlay's sections: (context title, [(keys, help)]), for the contexts a user can
/// reach from the current screen. The experiment keys are merged into one line "1-8".
pub fn help_sections(app: &App) -> Vec<(&'static str, Vec<(String, String)>)> {
    let mut ctxs = vec![Global];
    if let Some(live) = app.live() {
        ctxs = vec![Sliders, Edit, Global];
        if matches!(live.result, Ok(crate::experiment::Outcome::Modes(_))) {
            ctxs.insert(1, Modes);
        }
    }
    match app.screen() {
        Some(super::app::Screen::Home(_)) => ctxs.insert(0, Home),
        Some(super::app::Screen::Lesson(_)) => ctxs.insert(0, Lesson),
        _ => {}
    }
    ctxs.into_iter()
        .map(|c| {
            let mut entries: Vec<(String, String)> = Vec::new();
            let mut choices: Vec<&str> = Vec::new();
            // a binding without help text is documented with its pair's entry
            for bnd in KEYMAP
                .iter()
                .filter(|b| b.context == c && !b.help.is_empty())
            {
                if let Some(Message::Choose(_)) = bnd.message {
                    if choices.is_empty() {
                        entries.push((String::new(), String::new()));
                    }
                    choices.push(bnd.help);
                    continue;
                }
                entries.push((bnd.label.to_string(), bnd.help.to_string()));
            }
            if let Some(slot) = entries.iter_mut().find(|e| e.0.is_empty()) {
                *slot = (
                    format!("1-{}", choices.len()),
                    format!("experiment: {}", choices.join(", ")),
                );
            }
            (c.title(), entries)
        })
        .collect()
}

/// Parses a key string as tests and benchmarks write it (gitu style): characters stand for
/// themselves, `<Name>` for a special key: `<Right> <Left> <Up> <Down> <Enter> <Esc> <Tab>
/// <BackTab> <Home> <End> <PgUp> <PgDn> <Bs>`, with `S-` (Shift) or `C-` (Ctrl) prefixes, e.g.
/// `"<Down><Down><S-Right>r"`. An unknown name is an error.
pub fn parse_keys(s: &str) -> Result<Vec<KeyEvent>, String> {
    let mut out = Vec::new();
    let mut chars = s.chars();
    while let Some(c) = chars.next() {
        if c != '<' {
            out.push(KeyEvent::new(KeyCode::Char(c), KeyModifiers::NONE));
            continue;
        }
        let name: String = chars.by_ref().take_while(|c| *c != '>').collect();
        let (mods, base) = if let Some(b) = name.strip_prefix("S-") {
            (KeyModifiers::SHIFT, b)
        } else if let Some(b) = name.strip_prefix("C-") {
            (KeyModifiers::CONTROL, b)
        } else {
            (KeyModifiers::NONE, name.as_str())
        };
        let code = match base {
            "Right" => KeyCode::Right,
            "Left" => KeyCode::Left,
            "Up" => KeyCode::Up,
            "Down" => KeyCode::Down,
            "Enter" => KeyCode::Enter,
            "Esc" => KeyCode::Esc,
            "Tab" => KeyCode::Tab,
            "BackTab" => KeyCode::BackTab,
            "Home" => KeyCode::Home,
            "End" => KeyCode::End,
            "PgUp" => KeyCode::PageUp,
            "PgDn" => KeyCode::PageDown,
            "Bs" => KeyCode::Backspace,
            b if b.chars().count() == 1 => KeyCode::Char(b.chars().next().unwrap_or(' ')),
            _ => return Err(format!("unknown key <{name}>")),
        };
        out.push(KeyEvent::new(code, mods));
    }
    Ok(out)
}
