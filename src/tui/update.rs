//! The one place where the app's state changes: `update` applies a message.

use crate::experiment::Outcome;

use super::live::{Live, ZOOMS};
use super::message::Message;
use super::screens::sandbox::update_lab;
use super::screens::{home, lesson};
use super::sliders::SliderExt;
use super::state::{App, Screen};

/// Applies a message to the app, then hands the solves it asked for to the app's solver.
pub fn update(app: &mut App, msg: Message) {
    apply(app, msg);
    app.dispatch();
}

fn apply(app: &mut App, msg: Message) {
    match msg {
        Message::Quit => {
            app.quit = true;
            return;
        }
        Message::ToggleHelp => {
            app.help = !app.help;
            return;
        }
        Message::Tick => {
            app.frame = app.frame.wrapping_add(1);
            return;
        }
        Message::Back if app.help => {
            app.help = false;
            return;
        }
        _ => {}
    }
    let editing = app.editing();
    if msg == Message::Back && !editing {
        app.screens.pop();
        if app.screens.is_empty() {
            app.quit = true;
        }
        return;
    }
    match app.screens.last_mut() {
        Some(Screen::Lab(lab)) => update_lab(lab, msg),
        Some(Screen::Home(_)) => home::update(app, msg),
        Some(Screen::Lesson(_)) => lesson::update(app, msg),
        None => app.quit = true,
    }
}

/// The messages a live experiment understands (shared by the sandbox and lesson directives).
pub fn update_live(live: &mut Live, msg: Message) {
    if live.edit.is_some() {
        match msg {
            Message::EditChar(c) => {
                if let Some(e) = &mut live.edit {
                    if e.len() < 24 {
                        e.push(c);
                    }
                }
            }
            Message::EditBackspace => {
                if let Some(e) = &mut live.edit {
                    e.pop();
                }
            }
            Message::Back => {
                live.edit = None;
                live.message = None;
            }
            Message::EditCommit => {
                let text = live.edit.clone().unwrap_or_default();
                let Some(s) = live.focused() else {
                    live.edit = None;
                    return;
                };
                match s.parse(&text, live.focused_default().unwrap_or(s.value)) {
                    Ok(v) => {
                        live.edit = None;
                        live.message = None;
                        live.change(|s| s.value = v);
                    }
                    Err(e) => live.message = Some((e.to_string(), true)),
                }
            }
            _ => {}
        }
        return;
    }
    let n = live.sliders.len();
    match msg {
        Message::FocusNext if n > 0 => {
            live.focus = (live.focus + 1) % n;
            live.refresh_poles();
        }
        Message::FocusPrev if n > 0 => {
            live.focus = (live.focus + n - 1) % n;
            live.refresh_poles();
        }
        Message::TogglePoles => {
            live.show_poles = !live.show_poles;
            live.refresh_poles();
            if live.show_poles && live.poles.is_none() {
                live.show_poles = false;
                live.message = Some(("poles: this experiment has no controller".into(), false));
            }
        }
        Message::Step(k) => live.change(|s| {
            let v = s.value + k * s.step;
            s.set(v)
        }),
        Message::ToMin => live.change(|s| s.value = s.min),
        Message::ToMax => live.change(|s| s.value = s.max),
        Message::Reset => {
            if let Some(d) = live.focused_default() {
                live.change(|s| s.value = d);
            }
        }
        Message::ResetAll => {
            let changed = live
                .sliders
                .iter()
                .zip(&live.defaults)
                .any(|(s, d)| s.value != *d);
            for (s, d) in live.sliders.iter_mut().zip(&live.defaults) {
                s.value = *d;
            }
            if changed {
                live.solve();
            }
        }
        Message::EditStart => {
            if let Some(s) = live.focused() {
                live.message = Some((
                    format!(
                        "type {} in {} ({}..{}), Enter to set, Esc to cancel",
                        s.name(),
                        s.unit,
                        crate::fmt_num(s.min),
                        crate::fmt_num(s.max)
                    ),
                    false,
                ));
                live.edit = Some(String::new());
            }
        }
        Message::NextOutputs => live.next_page(),
        Message::Pin => {
            live.pin();
        }
        Message::Unpin => live.pins.clear(),
        Message::Cursor(by) => live.move_cursor(by),
        Message::CursorOff => live.cursor = None,
        Message::ZoomIn => live.zoom = (live.zoom + 1).min(ZOOMS.len() - 1),
        Message::ZoomOut => live.zoom = live.zoom.saturating_sub(1),
        Message::NextMode | Message::PrevMode => {
            let count = match &live.result {
                Ok(Outcome::Modes(m)) => m.undamped.len().max(1),
                _ => 1,
            };
            live.mode = if msg == Message::NextMode {
                (live.mode + 1) % count
            } else {
                (live.mode + count - 1) % count
            };
        }
        _ => {}
    }
}
