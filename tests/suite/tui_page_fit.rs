//! What a lesson page fits at 80x24 and 120x40 (issue 12, second review): code blocks and
//! equations never wrap (cut with → and scrolled sideways); every number of a metrics line
//! and of the Bode peaks says its unit; a question that states its own values snaps every
//! experiment of the page (the one `v` shows too) and says what it set; the text keeps two
//! lines or says it is folded; every question's feedback is in view after an attempt; the
//! pole plane labels its axes in rad/s and keeps its legend off the poles. Frames come from
//! ratatui's TestBackend after keys replayed through the real key map and `update`, over
//! every page of the default pack where the property is general.

use ratatui::backend::TestBackend;
use ratatui::Terminal;
use std::sync::Arc;
use suspension_lab::lesson::progress::Progress;
use suspension_lab::lesson::{Pack, SliderTarget};
use suspension_lab::tui::app::{App, Screen};
use suspension_lab::tui::theme::Theme;
use suspension_lab::tui::{handle_key, keys, markdown, view};

const SIZES: [(u16, u16); 2] = [(80, 24), (120, 40)];

fn pack() -> Pack {
    Pack::builtin().expect("built-in pack loads")
}

fn press(app: &mut App, keys_: &str) {
    for k in keys::parse_keys(keys_).expect("valid key string") {
        handle_key(app, k);
    }
}

fn frame(app: &App, w: u16, h: u16) -> Terminal<TestBackend> {
    let mut t = Terminal::new(TestBackend::new(w, h)).expect("test terminal");
    t.draw(|f| view::view(app, f)).expect("draw");
    t
}

/// The screen's rows as text.
fn rows(app: &App, w: u16, h: u16) -> Vec<String> {
    let t = frame(app, w, h);
    let buf = t.backend().buffer().clone();
    (0..h)
        .map(|y| (0..w).map(|x| buf[(x, y)].symbol()).collect())
        .collect()
}

/// The app on page `si` of lesson `li` of the default pack.
fn at_page(li: usize, si: usize) -> App {
    let mut app = App::home(Arc::new(pack()), Progress::default(), None, Theme::mono());
    press(
        &mut app,
        &format!("{}<Enter>{}", "<Down>".repeat(li), "n".repeat(si)),
    );
    app
}

/// The lab at the page of lesson `lesson` (its id) that asks question `question` (its id).
fn at_question(lesson: &str, question: &str) -> App {
    let p = pack();
    let li = p
        .lessons
        .iter()
        .position(|l| l.id == lesson)
        .unwrap_or_else(|| panic!("lesson {lesson}"));
    let si = p.lessons[li]
        .steps
        .iter()
        .position(|s| s.questions().any(|q| q.id == question))
        .unwrap_or_else(|| panic!("the page of {question}"));
    at_page(li, si)
}

/// Calls `f` on every page of the default pack, in order: each lesson opened once, `n` to the
/// next page (which opens the page afresh: its sliders, folds, scroll and questions as new).
/// `f` may press keys, but must leave the page out of typing.
fn each_page(mut f: impl FnMut(&mut App, usize, usize)) {
    let p = pack();
    for (li, l) in p.lessons.iter().enumerate() {
        let mut app = at_page(li, 0);
        for si in 0..l.steps.len() {
            if si > 0 {
                press(&mut app, "n");
            }
            f(&mut app, li, si);
        }
    }
}

/// How many live experiments and questions page (li, si) holds.
fn counts(app: &App) -> (usize, usize) {
    match app.screen() {
        Some(Screen::Lesson(v)) => (v.live_pos.1, v.question_pos.1),
        _ => (0, 0),
    }
}

// ------------------------------------------------------- code blocks and equations stay whole

#[test]
fn code_blocks_never_wrap_they_are_cut_with_an_arrow() {
    let p = pack();
    let mut checked = 0;
    each_page(|app, li, si| {
        // the lines of the page's Markdown that are kept whole (code blocks, tables)
        let whole: Vec<String> = p.lessons[li].steps[si]
            .computed_markdown()
            .iter()
            .flat_map(|md| markdown::render_marked(md, &Theme::mono()))
            .filter(|(whole, _)| *whole)
            .map(|(_, l)| {
                let s: String = l.spans.iter().map(|s| s.content.as_ref()).collect();
                s.trim_end().to_string()
            })
            .filter(|s| s.trim().chars().count() > 8)
            .collect();
        if whole.is_empty() {
            return;
        }
        for (w, h) in SIZES {
            // every screen of the text, scrolled down to its end, then the same with `z`
            // (on a page too short for the text, z shows it)
            let mut screens: Vec<String> = Vec::new();
            for fold in ["", "z"] {
                press(app, &format!("{}{fold}", "k".repeat(30)));
                let mut last = Vec::new();
                for _ in 0..40 {
                    let now = rows(app, w, h);
                    if now == last {
                        break;
                    }
                    screens.extend(now.iter().cloned());
                    last = now;
                    press(app, "j");
                }
            }
            press(app, "z");
            for line in &whole {
                let head: String = line.chars().take(40).collect();
                let row = screens
                    .iter()
                    .find(|r| r.contains(&head))
                    .unwrap_or_else(|| {
                        panic!(
                            "lesson {} page {} at {w}x{h}: '{head}' not on screen",
                            li + 1,
                            si + 1
                        )
                    });
                // whole on its row, or cut at the pane's edge with an arrow: never wrapped
                assert!(
                    row.contains(line.trim_start()) || row.contains('→'),
                    "lesson {} page {} at {w}x{h}: '{line}' wraps:\n{row}",
                    li + 1,
                    si + 1
                );
                checked += 1;
            }
        }
    });
    assert!(checked > 40, "{checked} code lines checked");
}

#[test]
fn the_matrix_form_equation_scrolls_sideways_at_80x24() {
    // lesson 1 page 4: the matrix form M q'' + C q' + K q = K_r r + B_u u, 88 columns
    let mut app = at_page(0, 3);
    let before = rows(&app, 80, 24).join("\n");
    assert!(before.contains("[  0  ] r  →"), "{before}");
    assert!(before.contains("{ } sideways"), "{before}");
    press(&mut app, "}}");
    insta::assert_snapshot!("matrix_form_sideways_80x24", frame(&app, 80, 24).backend());
    let after = rows(&app, 80, 24).join("\n");
    assert!(after.contains("[  1 ] u"), "{after}");
    assert!(after.contains("[ −1 ]"), "{after}");
    insta::assert_snapshot!(
        "matrix_form_120x40",
        frame(&at_page(0, 3), 120, 40).backend()
    );
}

// ---------------------------------------------------------------- units on every number

/// The numbers of `line` that carry no unit: a number is followed by its unit glued to it
/// ("50.1mm", "0.38s", "12%") or as the next word ("1.16 Hz", "5.86 dB").
fn bare_numbers(line: &str) -> Vec<String> {
    const UNITS: [&str; 6] = ["Hz", "dB", "mm", "s", "%", "m/s²"];
    let words: Vec<&str> = line.split_whitespace().collect();
    let mut bare = Vec::new();
    for (k, w) in words.iter().enumerate() {
        let t = w.trim_start_matches(['@', '━', '(', '≥']);
        let t = t.trim_end_matches([',', ')', ';']);
        let num_end = t
            .char_indices()
            .find(|(i, c)| !(c.is_ascii_digit() || *c == '.' || (*i == 0 && *c == '-')))
            .map_or(t.len(), |(i, _)| i);
        let number = &t[..num_end];
        if !number.chars().any(|c| c.is_ascii_digit()) {
            continue;
        }
        let glued = &t[num_end..];
        let next = words.get(k + 1).copied().unwrap_or("");
        let next = next.trim_end_matches([',', ';']);
        if glued.is_empty() && !UNITS.contains(&next) {
            bare.push(w.to_string());
        }
    }
    bare
}

#[test]
fn every_number_under_a_chart_says_its_unit() {
    let mut lines_checked = 0;
    each_page(|app, li, si| {
        let (lives, _) = counts(app);
        for _ in 0..lives.max(1) {
            for (w, h) in SIZES {
                for row in rows(app, w, h) {
                    // a metrics line (peak and RMS) or the Bode peaks, inside the chart panel
                    let Some(inner) = row
                        .split('│')
                        .find(|p| p.contains("pk ") || p.contains("pk|y|") || p.contains("peaks:"))
                    else {
                        continue;
                    };
                    // a row of the comparison table names its unit in its label
                    // ("accel pk|y| m/s²  8.09  13.1 +61%"): a table, not a metrics line
                    let after = inner
                        .split_once("pk|y| ")
                        .or_else(|| inner.split_once("pk "))
                        .map_or("0", |x| x.1);
                    if !after.starts_with(|c: char| c.is_ascii_digit() || c == '-') {
                        continue;
                    }
                    let bare = bare_numbers(inner);
                    assert!(
                        bare.is_empty(),
                        "lesson {} page {} at {w}x{h}: {bare:?} without a unit in\n{row}",
                        li + 1,
                        si + 1
                    );
                    lines_checked += 1;
                }
            }
            press(app, "v");
        }
    });
    assert!(lines_checked > 60, "{lines_checked} lines checked");
}

#[test]
fn the_bare_number_finder_finds_them() {
    assert_eq!(
        bare_numbers("body pk 50mm @0.3s fin 50 rms 3mm"),
        vec!["50"]
    );
    assert!(bare_numbers("peaks: 1.16 Hz 5.86 dB, 9.3 Hz -2 dB").is_empty());
    assert!(bare_numbers("body_accel pk 8.09m/s² OS 12% ts 0.69s").is_empty());
}

// ---------------------------------------------------------------- snapping, every experiment

#[test]
fn a_question_snaps_every_experiment_of_its_page() {
    let mut snapped = 0;
    each_page(|app, li, si| {
        let (_, questions) = counts(app);
        for _ in 0..questions {
            let Some(Screen::Lesson(v)) = app.screen() else {
                panic!("a lesson page")
            };
            let Some(q) = &v.question else { break };
            let own = q.question.own_values();
            let model = q.question.context.model.id.clone();
            for (_, live) in v.live.iter().chain(v.waiting_lives.iter()) {
                if live.experiment.model.id != model {
                    continue;
                }
                for s in &live.sliders {
                    let want = match &s.target {
                        SliderTarget::Param(p) => own.params.iter().rev().find(|x| &x.0 == p),
                        SliderTarget::Gain(g) => own.gains.iter().rev().find(|x| &x.0 == g),
                        SliderTarget::Dt => None,
                    };
                    if let Some((name, x)) = want {
                        assert_eq!(
                            s.value,
                            x.clamp(s.min, s.max),
                            "lesson {} page {} question {}: slider {name}",
                            li + 1,
                            si + 1,
                            q.question.id
                        );
                        snapped += 1;
                    }
                }
            }
            press(app, "w");
        }
    });
    assert!(snapped >= 3, "{snapped} sliders snapped");
}

#[test]
fn lesson_6_both_bump_charts_take_the_questions_damper() {
    // lesson 6 page 5: "the largest roll angle ... with the thesis's c = 4000 N s/m"; the
    // page's second chart (both left wheels, shown with v) has a c slider too
    let mut app = at_question("full-car", "roll-peak-bump");
    for (w, h) in SIZES {
        let screen = rows(&app, w, h).join("\n");
        assert!(screen.contains("4000 N s/m"), "{w}x{h}:\n{screen}");
    }
    assert!(rows(&app, 120, 40)
        .join("\n")
        .contains("the sliders are at this question's values: c = 4000 N s/m"));
    press(&mut app, "v");
    let c = app
        .live()
        .and_then(|l| {
            l.sliders
                .iter()
                .find(|s| s.target == SliderTarget::Param("c".into()))
        })
        .map(|s| s.value);
    assert_eq!(c, Some(4000.0), "the second chart's c");
    insta::assert_snapshot!(
        "roll_second_chart_snapped_80x24",
        frame(&app, 80, 24).backend()
    );
    insta::assert_snapshot!(
        "roll_second_chart_snapped_120x40",
        frame(&app, 120, 40).backend()
    );
}

// ------------------------------------------------------------- the text, the feedback in view

/// True when the text panel of a stacked page shows two lines, or the page says the text
/// is folded (and how to show it).
fn text_in_view(screen: &[String]) -> bool {
    let Some(top) = screen.iter().position(|r| r.contains("j/k scroll")) else {
        return screen
            .iter()
            .any(|r| r.contains("is folded to make room: z shows it"));
    };
    let bottom = screen[top + 1..]
        .iter()
        .position(|r| r.starts_with('└') || r.contains("┘┌") || r.ends_with("┘"))
        .map_or(screen.len(), |b| top + 1 + b);
    // two rows of text between the borders
    bottom - top > 2
}

#[test]
fn the_text_keeps_two_lines_or_says_it_is_folded() {
    each_page(|app, li, si| {
        for (w, h) in [(80, 24), (100, 30), (120, 40)] {
            let screen = rows(app, w, h);
            assert!(
                text_in_view(&screen),
                "lesson {} page {} at {w}x{h}:\n{}",
                li + 1,
                si + 1,
                screen.join("\n")
            );
        }
    });
}

#[test]
fn every_questions_feedback_is_in_view_after_an_attempt() {
    let mut checked = 0;
    each_page(|app, li, si| {
        let (_, questions) = counts(app);
        for _ in 0..questions {
            let design = app.question().is_some_and(|q| q.question.design.is_some());
            // a design is judged at once; a typed answer: a wrong number
            press(app, if design { "a" } else { "a123456789<Enter>" });
            let fb = app
                .question()
                .and_then(|q| q.feedback.clone())
                .map(|f| f.0)
                .expect("feedback after an attempt");
            let head: String = fb.chars().take(30).collect();
            for (w, h) in SIZES {
                let screen = rows(app, w, h).join("\n");
                assert!(
                    screen.contains(&head),
                    "lesson {} page {} at {w}x{h}: feedback '{head}' not in view:\n{screen}",
                    li + 1,
                    si + 1
                );
                checked += 1;
            }
            if app.question().is_some_and(|q| q.input.is_some()) {
                press(app, "<Esc>");
            }
            press(app, "w");
        }
    });
    assert!(checked > 60, "{checked} feedback lines checked");
}

#[test]
fn the_bus_design_page_at_80x24() {
    let mut app = at_question("pid", "bus-specification");
    let screen = rows(&app, 80, 24).join("\n");
    assert!(screen.contains("▸ the text"), "{screen}");
    assert!(screen.contains("a: judge the design"), "{screen}");
    // z gives the text the question's rows
    press(&mut app, "z");
    insta::assert_snapshot!("bus_text_unfolded_80x24", frame(&app, 80, 24).backend());
    let screen = rows(&app, 80, 24).join("\n");
    assert!(
        screen.contains("Design challenge: the bus specification"),
        "{screen}"
    );
    assert!(screen.contains("▸ the question is folded"), "{screen}");
    press(&mut app, "za");
    insta::assert_snapshot!("bus_judged_80x24", frame(&app, 80, 24).backend());
    let screen = rows(&app, 80, 24).join("\n");
    assert!(screen.contains("✗ at kp = 0 N/m"), "{screen}");
    assert!(
        screen.contains("move the sliders and press a again"),
        "{screen}"
    );
}

// ---------------------------------------------------------------- the pole plane

#[test]
fn the_pole_plane_is_labelled_in_rad_per_s() {
    let mut app = at_question("pid", "kp-as-spring");
    press(&mut app, "l");
    for (w, h) in SIZES {
        let screen = rows(&app, w, h);
        let all = screen.join("\n");
        assert!(all.contains("Re, Im [rad/s]"), "{w}x{h}:\n{all}");
        for z in ["ζ.1", "ζ.2", "ζ.4", "ζ.7"] {
            assert!(all.contains(z), "{w}x{h}: ray {z}:\n{all}");
        }
        // the list of poles: the passive body mode of lesson 1 (1.17 Hz, ζ 0.2)
        assert!(all.contains("o  1.17 Hz ζ 0.2"), "{w}x{h}:\n{all}");
        // the legend has a line of its own: markers and labels only
        let legend = screen
            .iter()
            .find(|r| r.contains("o passive"))
            .expect("the legend");
        assert!(legend.contains("× pid"), "{legend}");
        assert!(
            !legend
                .chars()
                .any(|c| ('\u{2800}'..='\u{28ff}').contains(&c)),
            "the legend crosses the plane: {legend}"
        );
    }
    insta::assert_snapshot!("pole_plane_80x24", frame(&app, 80, 24).backend());
    insta::assert_snapshot!("pole_plane_120x40", frame(&app, 120, 40).backend());
}

/// The header keeps "page n/m" on every page at both sizes: a long lesson title (lessons 8
/// and 9 at 80 columns) is cut with … instead.
#[test]
fn the_header_always_shows_the_page_number() {
    each_page(|app, li, si| {
        for (w, h) in SIZES {
            let screen = rows(app, w, h);
            let want = format!("page {}/", si + 1);
            assert!(
                screen[0].contains(&want) && screen[0].contains("(n/p)"),
                "lesson {} page {} at {w}x{h}: {}",
                li + 1,
                si + 1,
                screen[0]
            );
        }
    });
}
