//! What a student can see on a lesson page (issue 12): every slider of every page of the
//! default pack is drawn at 80x24, 100x30 and 120x40 (focusing each one in turn: a list that
//! scrolls keeps the focused slider in view); every time chart shows its metrics; pinned
//! curves carry their slider values; a compare page shows one output of every controller with
//! the % change against passive; the reading cursor reads every curve.

use ratatui::backend::TestBackend;
use ratatui::Terminal;
use std::sync::Arc;
use suspension_lab::experiment::Outcome;
use suspension_lab::lesson::progress::Progress;
use suspension_lab::lesson::Pack;
use suspension_lab::tui::app::{App, Screen, SliderExt};
use suspension_lab::tui::theme::Theme;
use suspension_lab::tui::{handle_key, keys, view};

fn press(app: &mut App, keys_: &str) {
    for k in keys::parse_keys(keys_).expect("valid key string") {
        handle_key(app, k);
    }
}

fn screen_text(app: &App, w: u16, h: u16) -> String {
    let mut t = Terminal::new(TestBackend::new(w, h)).expect("test terminal");
    t.draw(|f| view::view(app, f)).expect("draw");
    let buf = t.backend().buffer().clone();
    let mut out = String::new();
    for y in 0..h {
        for x in 0..w {
            out.push_str(buf[(x, y)].symbol());
        }
        out.push('\n');
    }
    out
}

fn home() -> App {
    let pack = Pack::builtin().expect("built-in pack loads");
    App::home(Arc::new(pack), Progress::default(), None, Theme::mono())
}

/// The live experiment on screen: (title, slider names, focus).
fn live_of(app: &App) -> Option<(Vec<String>, usize)> {
    let live = app.live()?;
    Some((
        live.sliders.iter().map(|s| s.name().to_string()).collect(),
        live.focus,
    ))
}

fn lives_on_page(app: &App) -> usize {
    match app.screen() {
        Some(Screen::Lesson(v)) => v.live_pos.1,
        _ => 0,
    }
}

#[test]
fn every_slider_of_every_page_is_visible_when_focused() {
    let pack = Pack::builtin().expect("pack");
    let mut checked = 0;
    for (li, l) in pack.lessons.iter().enumerate() {
        let mut app = home();
        press(&mut app, &format!("{}<Enter>", "<Down>".repeat(li)));
        for si in 0..l.steps.len() {
            for live_no in 0..lives_on_page(&app).max(1) {
                let Some((names, _)) = live_of(&app) else {
                    continue;
                };
                for (k, name) in names.iter().enumerate() {
                    let focus = live_of(&app).map_or(0, |x| x.1);
                    assert_eq!(focus, k, "lesson {} page {}", li + 1, si + 1);
                    for (w, h) in [(80, 24), (100, 30), (120, 40)] {
                        let text = screen_text(&app, w, h);
                        assert!(
                            text.contains(&format!("▶ {name}")),
                            "lesson {} page {} experiment {} at {w}x{h}: slider {name} \
                             ({}/{}) not drawn:\n{text}",
                            li + 1,
                            si + 1,
                            live_no + 1,
                            k + 1,
                            names.len()
                        );
                        checked += 1;
                    }
                    press(&mut app, "<Down>");
                }
                press(&mut app, "v");
            }
            press(&mut app, "n");
        }
    }
    assert!(checked > 100, "only {checked} sliders checked");
}

/// Every time chart of the pack shows the metrics of its drawn outputs at 80x24 and 120x40,
/// and the Bode charts their peaks.
#[test]
fn every_chart_shows_its_numbers() {
    let pack = Pack::builtin().expect("pack");
    let mut series = 0;
    for (li, l) in pack.lessons.iter().enumerate() {
        let mut app = home();
        press(&mut app, &format!("{}<Enter>", "<Down>".repeat(li)));
        for si in 0..l.steps.len() {
            for _ in 0..lives_on_page(&app).max(1) {
                let (is_series, is_bode, compare) = match app.live() {
                    Some(live) => (
                        matches!(live.result, Ok(Outcome::Series(_))),
                        matches!(live.result, Ok(Outcome::Bode(_))),
                        live.compare,
                    ),
                    None => (false, false, false),
                };
                for (w, h) in [(80, 24), (120, 40)] {
                    let text = screen_text(&app, w, h);
                    let at = format!("lesson {} page {} at {w}x{h}:\n{text}", li + 1, si + 1);
                    // a question that predicts them hides them until it is answered
                    let hidden = text.contains("hidden until you answer");
                    if is_series && compare {
                        assert!(text.contains("vs passive") || hidden, "{at}");
                    } else if is_series {
                        assert!(text.contains("pk") || hidden, "{at}");
                        series += 1;
                    }
                    if is_bode {
                        assert!(text.contains("peak") || hidden, "{at}");
                    }
                }
                press(&mut app, "v");
            }
            press(&mut app, "n");
        }
    }
    assert!(series > 10);
}

/// A chart that declares no sliders draws no empty Sliders box (lesson 5 page 4, lesson 8
/// page 4): its two rows go to the chart and the text.
#[test]
fn a_chart_without_sliders_has_no_sliders_box() {
    let pack = Pack::builtin().expect("pack");
    let mut checked = 0;
    for (li, l) in pack.lessons.iter().enumerate() {
        let mut app = home();
        press(&mut app, &format!("{}<Enter>", "<Down>".repeat(li)));
        for si in 0..l.steps.len() {
            if lives_on_page(&app) == 1 {
                if let Some(live) = app.live() {
                    if live.sliders.is_empty() && live.message.is_none() {
                        for (w, h) in [(80, 24), (120, 40)] {
                            let text = screen_text(&app, w, h);
                            assert!(
                                !text.contains("┌ Sliders"),
                                "lesson {} page {} at {w}x{h}:\n{text}",
                                li + 1,
                                si + 1
                            );
                            checked += 1;
                        }
                    }
                }
            }
            press(&mut app, "n");
        }
    }
    assert!(checked >= 4, "{checked} pages checked");
}

/// The sandbox's step response: `P` pins the curve with its slider values, and the pinned
/// curve is drawn with its tag after the slider moves; `U` drops it.
#[test]
fn pinned_curves_keep_their_slider_values() {
    let model = suspension_lab::catalog::Catalog::builtin()
        .expect("models")
        .get("quarter-car")
        .expect("quarter car");
    let mut app = App::lab(model, &[], Theme::mono()).expect("lab");
    // the damping slider (the third parameter of the quarter car)
    let c = app
        .live()
        .and_then(|l| l.sliders.iter().position(|s| s.name() == "c"))
        .expect("a c slider");
    press(&mut app, &"<Down>".repeat(c));
    press(&mut app, "P<S-Right>P<S-Right>");
    let live = app.live().expect("live");
    assert_eq!(live.pins.len(), 2);
    assert!(live.pins[0].0.contains("c=1000"), "{}", live.pins[0].0);
    assert!(live.pins[1].0.contains("c=2000"), "{}", live.pins[1].0);
    let text = screen_text(&app, 120, 40);
    assert!(text.contains("1:") && text.contains("c=1000"), "{text}");
    assert!(text.contains("2:") && text.contains("c=2000"), "{text}");
    insta::assert_snapshot!("pinned_two_dampers_120x40", text);
    insta::assert_snapshot!("pinned_two_dampers_80x24", screen_text(&app, 80, 24));
    press(&mut app, "U");
    assert!(app.live().expect("live").pins.is_empty());
}

/// The reading cursor: `.` places it and moves it; the line under the chart reads every
/// drawn curve at its time.
#[test]
fn the_cursor_reads_every_curve() {
    let model = suspension_lab::catalog::Catalog::builtin()
        .expect("models")
        .get("quarter-car")
        .expect("quarter car");
    let mut app = App::lab(model, &[], Theme::mono()).expect("lab");
    press(&mut app, ".");
    let live = app.live().expect("live");
    // the first press puts it in the middle of the window
    assert_eq!(live.cursor, Some(0.5));
    let text = screen_text(&app, 120, 40);
    assert!(text.contains("┊ t = "), "{text}");
    insta::assert_snapshot!("cursor_step_120x40", text);
    insta::assert_snapshot!("cursor_step_80x24", screen_text(&app, 80, 24));
    press(&mut app, "5.");
    let text = screen_text(&app, 120, 40);
    assert!(text.contains("┊ f = "), "{text}");
    insta::assert_snapshot!("cursor_bode_120x40", text);
    press(&mut app, "/");
    assert_eq!(app.live().expect("live").cursor, None);
}

/// The pole plane of the sandbox's PID (`7`, `l`): the passive poles and the closed loop's,
/// live with the gain slider; focusing the gain draws its root locus.
#[test]
fn poles_move_with_the_gain() {
    let model = suspension_lab::catalog::Catalog::builtin()
        .expect("models")
        .get("quarter-car")
        .expect("quarter car");
    let mut app = App::lab(model, &[], Theme::mono()).expect("lab");
    press(&mut app, "7l");
    let live = app.live().expect("live");
    let p = live.poles.clone().expect("poles of a PID experiment");
    assert_eq!(p.sets.len(), 2, "passive and pid");
    // the passive quarter car has 4 states, the PID adds its filter state (kd ≠ 0)
    assert_eq!(p.sets[0].poles.len(), 4);
    assert!(p.sets[1].poles.iter().all(|l| l.re < 0.0));
    let kd = live
        .sliders
        .iter()
        .position(|s| s.name() == "kd")
        .expect("a kd slider");
    let before = p.sets[1].poles.clone();
    press(&mut app, &format!("{}<S-Right>", "<Down>".repeat(kd)));
    let live = app.live().expect("live");
    let p = live.poles.clone().expect("poles");
    assert_ne!(
        p.sets[1].poles, before,
        "the closed-loop poles move with kd"
    );
    let (g, _, locus) = p.locus.expect("a root locus of the focused gain");
    assert_eq!(g, "kd");
    assert!(locus.len() > 100);
    let text = screen_text(&app, 120, 40);
    assert!(text.contains("locus kd 0…10000"), "{text}");
    insta::assert_snapshot!("poles_pid_kd_120x40", text);
    insta::assert_snapshot!("poles_pid_kd_80x24", screen_text(&app, 80, 24));
    press(&mut app, "l");
    assert!(app.live().expect("live").poles.is_none());
}

/// Equations and matrices never wrap: at 80x24 lesson 1 page 3's equations are cut with an
/// arrow and `}` scrolls them sideways (the prose still wraps).
#[test]
fn equations_scroll_sideways_instead_of_wrapping() {
    let mut app = home();
    press(&mut app, "<Enter>nn");
    let text = screen_text(&app, 80, 24);
    assert!(text.contains("Equations of motion (quarter-car)"), "{text}");
    assert!(text.contains("→│"), "a cut line ends in an arrow:\n{text}");
    assert!(text.contains("{ } sideways"), "{text}");
    press(&mut app, "}");
    let text = screen_text(&app, 80, 24);
    assert!(text.contains("│s of motion (quarter-car)"), "{text}");
    insta::assert_snapshot!("equations_sideways_80x24", text);
    press(&mut app, "{");
    let text = screen_text(&app, 80, 24);
    assert!(
        text.contains("│Equations of motion (quarter-car)"),
        "{text}"
    );
}

/// Lesson 11's pages overlay the linear and the nonlinear run (`physics = "both"`): the legend
/// names each, the line under the title lists the nonlinear run's flight (SciPy: lift-off
/// 0.5391 s, touch-down 0.5969 s, tests/suite/lesson_nonlinear.rs) and the stop's contact, and
/// the linear run's validity warning shows under the chart, at 80x24 and 120x40; on a page
/// whose question hides the metrics, the warnings and events wait until it is answered.
#[test]
fn linear_and_nonlinear_overlaid_with_their_events() {
    let pack = Pack::builtin().expect("pack");
    let li = pack
        .lessons
        .iter()
        .position(|l| l.id == "linear-limits")
        .expect("lesson 11");
    let mut app = home();
    press(&mut app, &format!("{}<Enter>", "<Down>".repeat(li)));
    for (page, name) in [(1, "contact"), (3, "travel")] {
        let text = screen_text(&app, 120, 40);
        assert!(
            text.contains(&format!("{name} (linear)"))
                && text.contains(&format!("{name} (nonlinear)")),
            "{text}"
        );
        let small = screen_text(&app, 80, 24);
        insta::assert_snapshot!(format!("linear_limits_page{page}_120x40"), text);
        insta::assert_snapshot!(format!("linear_limits_page{page}_80x24"), small);
        let text = if page == 1 {
            assert!(text.contains("● lift-off 0.539–0.597 s"), "{text}");
            assert!(small.contains("● "), "{small}");
            text
        } else {
            // page 3 asks by how much the linear suspension passes the stop's gap: the
            // warning that says it (56.7 mm) and the events wait, with the metrics, until the
            // question is answered or revealed
            for t in [&text, &small] {
                assert!(
                    t.contains("3 notes on this run: hidden until you answer"),
                    "{t}"
                );
                assert!(!t.contains("56.7") && !t.contains("● "), "{t}");
            }
            press(&mut app, "x");
            let revealed = screen_text(&app, 120, 40);
            assert!(
                revealed.contains("● stop bump_stop (nonlinear) 0.527–0.575 s"),
                "{revealed}"
            );
            revealed
        };
        assert!(
            text.contains("⚠ linear: tyre 'tyre' would lift off"),
            "{text}"
        );
        press(&mut app, "nn");
    }
}

/// Lesson 12's comparison on the bump: passive, clipped skyhook and LQR with the power row
/// (the semi-active damper's and the actuator's mean |F·v|), at 120x40.
#[test]
fn the_semi_active_comparison_has_a_power_row() {
    let pack = Pack::builtin().expect("pack");
    let li = pack
        .lessons
        .iter()
        .position(|l| l.id == "semi-active")
        .expect("lesson 12");
    let mut app = home();
    press(&mut app, &format!("{}<Enter>nn", "<Down>".repeat(li)));
    let text = screen_text(&app, 120, 40);
    assert!(
        text.contains("skyhook") && text.contains("power W"),
        "{text}"
    );
    insta::assert_snapshot!("semi_active_compare_120x40", text);
    insta::assert_snapshot!("semi_active_compare_80x24", screen_text(&app, 80, 24));
}
