//! The key map as data: every key, the message it sends, the context it applies in and its
//! help text ([`KEYMAP`]). [`super::keys`] looks keys up in it and builds the help overlay and
//! the status bar from it.

use ratatui::crossterm::event::{KeyCode, KeyModifiers};

use super::app::{Choice, Message};
/// Where a binding applies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Context {
    /// Everywhere (unless typing or the help overlay is open).
    Global,
    /// The pack home (the list of lessons).
    Home,
    /// A lesson page.
    Lesson,
    /// A chart with sliders (the sandbox, a lesson's live chart).
    Sliders,
    /// The modes view.
    Modes,
    /// Typing a value into a slider.
    Edit,
    /// The help overlay.
    Help,
}

impl Context {
    pub fn title(self) -> &'static str {
        match self {
            Context::Global => "Everywhere",
            Context::Home => "Lessons",
            Context::Lesson => "Lesson",
            Context::Sliders => "Chart and sliders",
            Context::Modes => "Modes view",
            Context::Edit => "Typing a value",
            Context::Help => "This help",
        }
    }
}

/// One entry of the key map.
#[derive(Debug, Clone, Copy)]
pub struct Binding {
    pub context: Context,
    /// The keys that send the message (a `Char` matches with or without Shift).
    pub keys: &'static [(KeyCode, KeyModifiers)],
    /// How the keys are written in the help and the status bar.
    pub label: &'static str,
    /// What it does, for the help overlay.
    pub help: &'static str,
    /// A short form for the status bar (None: help overlay only).
    pub status: Option<&'static str>,
    /// None: documented only (typing is handled by the Edit fallback).
    pub message: Option<Message>,
}

const NONE: KeyModifiers = KeyModifiers::NONE;
const SHIFT: KeyModifiers = KeyModifiers::SHIFT;
const CTRL: KeyModifiers = KeyModifiers::CONTROL;

const fn ch(c: char) -> (KeyCode, KeyModifiers) {
    (KeyCode::Char(c), NONE)
}

const fn b(
    context: Context,
    keys: &'static [(KeyCode, KeyModifiers)],
    label: &'static str,
    help: &'static str,
    status: Option<&'static str>,
    message: Message,
) -> Binding {
    Binding {
        context,
        keys,
        label,
        help,
        status,
        message: Some(message),
    }
}

use Context::*;

/// The key map.
pub static KEYMAP: &[Binding] = &[
    // typing a value
    b(
        Edit,
        &[(KeyCode::Enter, NONE)],
        "Enter",
        "set the typed value",
        Some("set"),
        Message::EditCommit,
    ),
    b(
        Edit,
        // Ctrl-C while typing cancels the typing (anywhere else it quits)
        &[(KeyCode::Esc, NONE), (KeyCode::Char('c'), CTRL)],
        "Esc",
        "cancel typing",
        Some("cancel"),
        Message::Back,
    ),
    b(
        Edit,
        &[(KeyCode::Backspace, NONE)],
        "Backspace",
        "delete the last character",
        None,
        Message::EditBackspace,
    ),
    Binding {
        context: Edit,
        keys: &[],
        label: "0-9 . - e",
        help: "type a number, e.g. 1.5e3",
        status: Some("type a number"),
        message: None,
    },
    // the help overlay
    b(
        Help,
        &[(KeyCode::Esc, NONE), ch('?'), ch('q')],
        "? Esc q",
        "close this help",
        Some("close"),
        Message::Back,
    ),
    b(
        Help,
        &[(KeyCode::Char('c'), CTRL)],
        "C-c",
        "quit at once",
        None,
        Message::Quit,
    ),
    // the pack home
    b(
        Home,
        &[(KeyCode::Down, NONE), (KeyCode::Tab, NONE), ch('j')],
        "↓ j",
        "next lesson",
        None,
        Message::FocusNext,
    ),
    b(
        Home,
        &[(KeyCode::Up, NONE), (KeyCode::BackTab, SHIFT), ch('k')],
        "↑ k",
        "previous lesson",
        Some("select"),
        Message::FocusPrev,
    ),
    b(
        Home,
        &[(KeyCode::Enter, NONE)],
        "Enter",
        "open (resumes where you left)",
        Some("open"),
        Message::Open,
    ),
    // a lesson
    b(
        Lesson,
        &[ch('n'), (KeyCode::PageDown, NONE)],
        "n PgDn",
        "next page",
        Some("next"),
        Message::NextStep,
    ),
    b(
        Lesson,
        &[ch('p'), (KeyCode::PageUp, NONE)],
        "p PgUp",
        "previous page",
        Some("prev"),
        Message::PrevStep,
    ),
    b(
        Lesson,
        &[ch('j')],
        "j",
        "scroll the text down",
        None,
        Message::ScrollDown,
    ),
    b(
        Lesson,
        &[ch('k')],
        "k",
        "scroll the text up",
        None,
        Message::ScrollUp,
    ),
    b(
        Lesson,
        &[ch('a')],
        "a",
        "answer the question",
        Some("answer"),
        Message::Answer,
    ),
    b(
        Lesson,
        &[ch('h')],
        "h",
        "next hint",
        Some("hint"),
        Message::Hint,
    ),
    b(
        Lesson,
        &[ch('x')],
        "x",
        "show the answer",
        None,
        Message::Reveal,
    ),
    b(
        Lesson,
        &[ch('w')],
        "w",
        "the next question of this page",
        Some("next question"),
        Message::NextQuestion,
    ),
    b(
        Lesson,
        &[ch('v')],
        "v",
        "the next experiment (chart, modes) of this page",
        None,
        Message::NextLive,
    ),
    b(
        Lesson,
        &[ch('}')],
        "{ }",
        "equations, code, matrices sideways",
        None,
        Message::ScrollRight,
    ),
    b(Lesson, &[ch('{')], "{", "", None, Message::ScrollLeft),
    b(
        Lesson,
        &[ch('z')],
        "z",
        "fold the text away (short page: show it, fold the question)",
        Some("fold text"),
        Message::FoldText,
    ),
    // sliders and chart
    b(
        Sliders,
        &[(KeyCode::Down, NONE), (KeyCode::Tab, NONE)],
        "↓ Tab",
        "focus the next slider",
        None,
        Message::FocusNext,
    ),
    b(
        Sliders,
        &[
            (KeyCode::Up, NONE),
            (KeyCode::BackTab, SHIFT),
            (KeyCode::BackTab, NONE),
        ],
        "↑ S-Tab",
        "focus the previous slider",
        Some("slider"),
        Message::FocusPrev,
    ),
    b(
        Sliders,
        &[(KeyCode::Right, NONE)],
        "→",
        "increase by one step",
        None,
        Message::Step(1.0),
    ),
    b(
        Sliders,
        &[(KeyCode::Left, NONE)],
        "←",
        "decrease by one step",
        Some("change"),
        Message::Step(-1.0),
    ),
    b(
        Sliders,
        &[(KeyCode::Right, SHIFT)],
        "S-→",
        "ten steps up (coarse)",
        None,
        Message::Step(10.0),
    ),
    b(
        Sliders,
        &[(KeyCode::Left, SHIFT)],
        "S-←",
        "ten steps down (coarse)",
        None,
        Message::Step(-10.0),
    ),
    b(
        Sliders,
        &[ch(']')],
        "]",
        "a tenth step up (fine)",
        None,
        Message::Step(0.1),
    ),
    b(
        Sliders,
        &[ch('[')],
        "[",
        "a tenth step down (fine)",
        None,
        Message::Step(-0.1),
    ),
    b(
        Sliders,
        &[(KeyCode::Home, NONE)],
        "Home",
        "set to the minimum",
        None,
        Message::ToMin,
    ),
    b(
        Sliders,
        &[(KeyCode::End, NONE)],
        "End",
        "set to the maximum",
        None,
        Message::ToMax,
    ),
    b(
        Sliders,
        &[ch('r')],
        "r",
        "reset to the default",
        None,
        Message::Reset,
    ),
    b(
        Sliders,
        &[ch('R')],
        "R",
        "reset every slider",
        None,
        Message::ResetAll,
    ),
    b(
        Sliders,
        &[(KeyCode::Enter, NONE)],
        "Enter",
        "type a value",
        Some("type"),
        Message::EditStart,
    ),
    b(
        Sliders,
        &[ch('1')],
        "1",
        "step",
        Some("experiment"),
        Message::Choose(Choice::Step),
    ),
    b(
        Sliders,
        &[ch('2')],
        "2",
        "bump",
        None,
        Message::Choose(Choice::Bump),
    ),
    b(
        Sliders,
        &[ch('3')],
        "3",
        "sine",
        None,
        Message::Choose(Choice::Sine),
    ),
    b(
        Sliders,
        &[ch('4')],
        "4",
        "random",
        None,
        Message::Choose(Choice::Random),
    ),
    b(
        Sliders,
        &[ch('5')],
        "5",
        "Bode",
        None,
        Message::Choose(Choice::Bode),
    ),
    b(
        Sliders,
        &[ch('6')],
        "6",
        "modes",
        None,
        Message::Choose(Choice::Modes),
    ),
    b(
        Sliders,
        &[ch('7')],
        "7",
        "PID",
        None,
        Message::Choose(Choice::Pid),
    ),
    b(
        Sliders,
        &[ch('8')],
        "8",
        "LQR",
        None,
        Message::Choose(Choice::Lqr),
    ),
    b(
        Sliders,
        &[ch('e')],
        "e",
        "next experiment",
        None,
        Message::NextChoice,
    ),
    b(
        Sliders,
        &[ch('s')],
        "s",
        "next solver (exact, rk45…)",
        Some("solver"),
        Message::NextMethod,
    ),
    b(
        Sliders,
        &[ch('o')],
        "o",
        "next outputs",
        Some("outputs"),
        Message::NextOutputs,
    ),
    b(
        Sliders,
        &[ch('+'), ch('=')],
        "+",
        "zoom in (time window)",
        Some("zoom"),
        Message::ZoomIn,
    ),
    b(
        Sliders,
        &[ch('-')],
        "-",
        "zoom out (time window)",
        None,
        Message::ZoomOut,
    ),
    b(
        Sliders,
        &[ch('P')],
        "P U",
        "pin (≤ 6) / unpin curves",
        Some("pin"),
        Message::Pin,
    ),
    b(Sliders, &[ch('U')], "U", "", None, Message::Unpin),
    b(
        Sliders,
        &[ch('.')],
        ", . < > /",
        "cursor: step, ×10, hide",
        Some("cursor"),
        Message::Cursor(0.02),
    ),
    b(Sliders, &[ch(',')], ",", "", None, Message::Cursor(-0.02)),
    b(Sliders, &[ch('>')], ">", "", None, Message::Cursor(0.2)),
    b(Sliders, &[ch('<')], "<", "", None, Message::Cursor(-0.2)),
    b(Sliders, &[ch('/')], "/", "", None, Message::CursorOff),
    b(
        Sliders,
        &[ch('l')],
        "l",
        "poles, locus (PID, LQR)",
        None,
        Message::TogglePoles,
    ),
    // modes
    b(
        Modes,
        &[ch('m')],
        "m",
        "animate the next mode",
        Some("mode"),
        Message::NextMode,
    ),
    b(
        Modes,
        &[ch('M')],
        "M",
        "animate the previous mode",
        None,
        Message::PrevMode,
    ),
    // everywhere
    b(
        Global,
        &[ch('?')],
        "?",
        "show or hide this help",
        Some("help"),
        Message::ToggleHelp,
    ),
    b(
        Global,
        &[ch('q'), (KeyCode::Esc, NONE)],
        "q Esc",
        "back, or quit",
        Some("quit"),
        Message::Back,
    ),
    b(
        Global,
        &[(KeyCode::Char('c'), CTRL)],
        "C-c",
        "quit at once",
        None,
        Message::Quit,
    ),
];
