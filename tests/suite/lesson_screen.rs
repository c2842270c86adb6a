//! The lesson screen teaches (issue 12, items 3, 4, 6, 11, 12): questions are graded at the
//! values on screen (or snap the sliders to their own), questions hide what gives them away
//! until answered, design challenges judge the student's gains, the pack's text names only
//! what its page shows, and the small frictions (units, grouped numbers, dimensionless answers,
//! stale status lines). Frames are rendered into ratatui's TestBackend at 80x24 and 120x40
//! after replaying keys through the real key map and `update`.

use ratatui::backend::TestBackend;
use ratatui::Terminal;
use std::sync::Arc;
use suspension_lab::lesson::answer::{self, Values};
use suspension_lab::lesson::progress::Progress;
use suspension_lab::lesson::{Block, DirectiveKind, Pack, SliderTarget};
use suspension_lab::tui::app::{App, Screen, SliderExt};
use suspension_lab::tui::theme::Theme;
use suspension_lab::tui::{handle_key, keys, view};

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

fn text(app: &App, w: u16, h: u16) -> String {
    frame(app, w, h).backend().to_string()
}

/// (lesson index, page index) of the page holding question `q` of lesson `lesson`.
fn page_of(lesson: &str, q: &str) -> (usize, usize) {
    let p = pack();
    let li = p
        .lessons
        .iter()
        .position(|l| l.id == lesson)
        .expect("lesson exists");
    let si = p.lessons[li]
        .steps
        .iter()
        .position(|s| s.questions().any(|x| x.id == q))
        .expect("question exists");
    (li, si)
}

/// The app on the pack home after opening `lesson` at the page of question `q`, with that
/// question on screen (`w` rotates to it).
fn at_question(lesson: &str, q: &str) -> App {
    let (li, si) = page_of(lesson, q);
    let p = Arc::new(pack());
    let mut app = App::home(p, Progress::default(), None, Theme::default());
    press(
        &mut app,
        &format!("{}<Enter>{}", "<Down>".repeat(li), "n".repeat(si)),
    );
    for _ in 0..8 {
        if app.question().is_some_and(|x| x.question.id == q) {
            break;
        }
        press(&mut app, "w");
    }
    assert_eq!(
        app.question().map(|x| x.question.id.as_str()),
        Some(q),
        "question {q} on screen"
    );
    app
}

fn feedback(app: &App) -> (String, bool) {
    app.question()
        .and_then(|q| q.feedback.clone())
        .expect("feedback after an attempt")
}

/// Focuses the slider named `name` of the experiment on screen and types `value` into it.
fn set_slider(app: &mut App, name: &str, value: &str) {
    let live = app.live().expect("a live experiment on the page");
    let i = live
        .sliders
        .iter()
        .position(|s| s.name() == name)
        .unwrap_or_else(|| panic!("a slider {name}"));
    let focus = live.focus;
    let n = live.sliders.len();
    let downs = (i + n - focus) % n;
    press(app, &"<Down>".repeat(downs));
    press(app, &format!("<Enter>{value}<Enter>"));
    let v = app.live().map(|l| l.sliders[i].value).unwrap_or_default();
    assert_eq!(suspension_lab::fmt_num(v), value, "slider {name} set");
}

// ---------------------------------------------------------------- item 3: values on screen

// Reference: ζ of the body mode of the quarter car (ms 290, mu 60, k 16812, kt 190000) with
// c = 2000 N s/m, from NumPy (eigenvalues of A = [[0, I], [−M⁻¹K, −M⁻¹C]], ζ = −Re λ/|λ|):
//   l = np.linalg.eigvals(A); min(l, key=abs) → -3.07336+6.87301j, ζ = 0.4082104626806083
// and at c = 1000 (the default) the same snippet gives ζ = 0.2001.
const ZETA_C2000: f64 = 0.408_210_462_680_608_3;

#[test]
fn the_answer_api_evaluates_at_the_values_given() {
    let p = pack();
    let q = p
        .lesson("quarter-car")
        .and_then(|l| l.questions().find(|q| q.id == "body-damping-ratio"))
        .expect("lesson 1's damping-ratio question");
    let at = Values {
        params: vec![("c".into(), 2000.0)],
        gains: Vec::new(),
    };
    let z = q.answer_at(&at).expect("evaluates");
    assert!((z - ZETA_C2000).abs() < 1e-9, "ζ at c = 2000: {z}");
    let z0 = q.answer_at(&Values::none()).expect("evaluates");
    assert!((z0 - 0.2001).abs() < 5e-4, "ζ at the defaults: {z0}");
    assert_eq!(q.describe_values(&at), "c = 2000 N s/m");
    // the page's sliders: c, k, mu of the quarter car; the question states none of them
    let sliders = [
        (SliderTarget::Param("c".into()), 2000.0),
        (SliderTarget::Param("k".into()), 16812.0),
    ];
    let v = q.values_on_screen("quarter-car", &sliders);
    assert_eq!(v.params.len(), 2);
    assert!(q.values_on_screen("half-car", &sliders).is_empty());
}

#[test]
fn lesson_1_page_6_grades_zeta_at_the_slider_value() {
    // the two estimates before it hide the table: reveal them first (x), then the third
    let mut app = at_question("quarter-car", "bounce-frequency");
    press(&mut app, "xwxw");
    // at the default c = 1000 the table shows ζ ≈ 0.200: 0.408 is too high
    press(&mut app, "a0.408<Enter>");
    let (f, right) = feedback(&app);
    assert!(
        !right && f.contains("too high") && f.contains("c = 1000"),
        "{f}"
    );
    // the student moves c to 2000: the table and the grading agree on 0.408
    set_slider(&mut app, "c", "2000");
    press(&mut app, "a0.408<Enter>");
    let (f, right) = feedback(&app);
    assert!(right, "0.408 at c = 2000 is right: {f}");
    assert!(
        f.contains("at c = 2000 N s/m"),
        "the feedback names its values: {f}"
    );
    let screen = text(&app, 120, 40);
    assert!(
        screen.contains("0.408   "),
        "the table shows ζ = 0.408:\n{screen}"
    );
    insta::assert_snapshot!("zeta_at_c_2000_120x40", frame(&app, 120, 40).backend());
    insta::assert_snapshot!("zeta_at_c_2000_80x24", frame(&app, 80, 24).backend());
}

#[test]
fn a_question_that_states_its_values_snaps_the_sliders() {
    // lesson 3: "With the paper's softest damper, c = 500 N s/m, ..." (set = { c = 500 })
    let app = at_question("half-car-damping", "front-body-peak-500");
    let c = app
        .live()
        .and_then(|l| l.sliders.iter().find(|s| s.name() == "c"))
        .map(|s| s.value);
    assert_eq!(c, Some(500.0));
    // lesson 2: the second question of the page moves c to 2000 when it comes on screen
    let app = at_question("numerical-methods", "euler-limit-stiffer-damper");
    let c = app
        .live()
        .and_then(|l| l.sliders.iter().find(|s| s.name() == "c"))
        .map(|s| s.value);
    assert_eq!(c, Some(2000.0));
    let mut app = at_question("numerical-methods", "rk4-limit");
    let c = app
        .live()
        .and_then(|l| l.sliders.iter().find(|s| s.name() == "c"))
        .map(|s| s.value);
    assert_eq!(c, Some(1000.0), "rk4-limit states c = 1000");
    // a stated value wins over a slider moved afterwards, and the feedback says so
    set_slider(&mut app, "c", "3000");
    press(&mut app, "x");
    let (f, _) = feedback(&app);
    assert!(f.contains("at c = 1000 N s/m"), "{f}");
}

// ---------------------------------------------------------------- item 4: predict, reveal

#[test]
fn lesson_1_k_is_hidden_until_the_question_is_answered() {
    let mut app = at_question("quarter-car", "k-wheel-wheel");
    let before = text(&app, 120, 40);
    assert!(
        before.contains("K: hidden until you answer"),
        "K is hidden:\n{before}"
    );
    assert!(
        !before.contains("206812"),
        "K's entry is not on screen:\n{before}"
    );
    insta::assert_snapshot!("k_hidden_120x40", frame(&app, 120, 40).backend());
    insta::assert_snapshot!("k_hidden_80x24", frame(&app, 80, 24).backend());
    // item 12: the number typed as the lab prints it, grouped
    press(&mut app, "a206 812<Enter>");
    let (f, right) = feedback(&app);
    assert!(right, "'206 812' is 206812: {f}");
    // answered: K shows (M and C showed all along)
    let after = text(&app, 120, 40);
    assert!(!after.contains("K: hidden"), "K shows after answering");
    assert!(after.contains("M "), "M stays on screen");
}

#[test]
fn lesson_3_peaks_hidden_until_revealed() {
    let mut app = at_question("half-car-damping", "bode-peak-db-1500");
    let before = text(&app, 120, 40);
    assert!(before.contains("peaks: hidden"), "{before}");
    assert!(
        !before.contains(" dB,") && !before.contains("Hz 5."),
        "{before}"
    );
    insta::assert_snapshot!("peaks_hidden_120x40", frame(&app, 120, 40).backend());
    insta::assert_snapshot!("peaks_hidden_80x24", frame(&app, 80, 24).backend());
    press(&mut app, "x");
    let after = text(&app, 120, 40);
    assert!(after.contains("peaks: 1.16 Hz"), "{after}");
}

#[test]
fn estimates_hide_the_modes_table_until_both_are_answered() {
    let mut app = at_question("quarter-car", "bounce-frequency");
    assert!(text(&app, 120, 40).contains("modes table is hidden"));
    press(&mut app, "x");
    // the second estimate still hides it
    assert!(text(&app, 120, 40).contains("modes table is hidden"));
    press(&mut app, "wx");
    let s = text(&app, 120, 40);
    assert!(
        !s.contains("modes table is hidden") && s.contains("1.16"),
        "{s}"
    );
}

#[test]
fn check_rejects_hiding_what_the_page_does_not_show() {
    let dir = std::env::temp_dir().join(format!("sl-teach12-hide-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    std::fs::write(
        dir.join("pack.toml"),
        "format_version = 1\nid = \"p\"\ntitle = \"P\"\nlessons = [\"a.md\"]\n",
    )
    .expect("write");
    std::fs::write(
        dir.join("a.md"),
        "+++\nid = \"a\"\ntitle = \"A\"\nmodel = \"quarter-car\"\n+++\n\n# A\n\n\
         ```question\nid = \"q\"\nprompt = \"?\"\nanswer = \"k\"\nhides = [\"peaks\"]\n```\n\n\
         ```question\nid = \"q2\"\nprompt = \"?\"\nanswer = \"k\"\nhides = [\"Kk\"]\n```\n",
    )
    .expect("write");
    let r = suspension_lab::lesson::check_dir(&dir);
    let msgs: Vec<String> = r.diagnostics.iter().map(|d| d.to_string()).collect();
    let all = msgs.join("\n");
    assert!(
        all.contains("a.md:9:1: question 'q' hides 'peaks', which its page does not show"),
        "{all}"
    );
    assert!(
        all.contains("hides = 'Kk'") && all.contains("did you mean 'K'"),
        "{all}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------- item 6: the text's page

/// Words a page's text may use only when the page shows the thing (or says where it is).
#[test]
fn the_text_names_only_what_is_on_its_page() {
    let p = pack();
    let mut problems = Vec::new();
    for l in &p.lessons {
        for (si, s) in l.steps.iter().enumerate() {
            let mut md = String::new();
            let (mut chart, mut sliders, mut modes, mut table) = (false, false, false, false);
            let mut slider_names: Vec<String> = Vec::new();
            for b in &s.blocks {
                match b {
                    Block::Markdown(t) => md.push_str(&t.to_lowercase()),
                    Block::Directive(d) => match &d.kind {
                        DirectiveKind::Chart(c) | DirectiveKind::Compare(c) => {
                            chart = true;
                            table |= matches!(d.kind, DirectiveKind::Compare(_));
                            sliders |= !c.sliders.is_empty();
                            slider_names.extend(c.sliders.iter().map(|x| x.label.clone()));
                            slider_names.extend(c.sliders.iter().map(|x| match &x.target {
                                SliderTarget::Param(n) | SliderTarget::Gain(n) => n.clone(),
                                SliderTarget::Dt => "dt".into(),
                            }));
                        }
                        DirectiveKind::Modes(c) => {
                            modes = true;
                            sliders |= !c.sliders.is_empty();
                            slider_names.extend(c.sliders.iter().map(|x| match &x.target {
                                SliderTarget::Param(n) | SliderTarget::Gain(n) => n.clone(),
                                SliderTarget::Dt => "dt".into(),
                            }));
                        }
                        _ => {}
                    },
                }
            }
            let page = format!("{} page {}", l.file, si + 1);
            let says = |w: &str| md.contains(w);
            if (says("in the chart") || says("the chart above") || says("the chart below"))
                && !chart
            {
                problems.push(format!("{page}: names a chart, shows none"));
            }
            if (says("the slider") || says("move c") || says("move the")) && !sliders {
                problems.push(format!("{page}: names a slider, shows none"));
            }
            if (says("animated side view") || says("modes table") || says("modes view")) && !modes {
                problems.push(format!("{page}: names the modes view, shows none"));
            }
            if says("in the table") && !table && !modes && !md.contains("| ") {
                problems.push(format!("{page}: names a table, shows none"));
            }
            // "set ka = 20 000": the page has a slider for it
            for (i, _) in md.match_indices("set ") {
                let rest = &md[i + 4..];
                let Some((name, after)) = rest.split_once(" = ") else {
                    continue;
                };
                if name.len() > 3
                    || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
                    || !after.starts_with(|c: char| c.is_ascii_digit())
                {
                    continue;
                }
                if !slider_names.iter().any(|n| n.to_lowercase() == name) {
                    problems.push(format!(
                        "{page}: says 'set {name} = ...', has no {name} slider"
                    ));
                }
            }
        }
    }
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

// ---------------------------------------------------------------- item 11: design challenges

#[test]
fn the_bus_specification_is_judged_on_the_students_gains() {
    let mut app = at_question("pid", "bus-specification");
    insta::assert_snapshot!("design_open_80x24", frame(&app, 80, 24).backend());
    // kd = 100: almost passive, the overshoot fails and the feedback says by how much
    press(&mut app, "a");
    let (f, right) = feedback(&app);
    assert!(!right, "{f}");
    assert!(
        f.contains("overshoot(body) = ") && f.contains("above 5 % by"),
        "{f}"
    );
    assert!(
        f.contains("kd = 100 N·s/m"),
        "the values it was judged at: {f}"
    );
    // the student's design: a skyhook kd = 2500
    set_slider(&mut app, "kd", "2500");
    press(&mut app, "a");
    let (f, right) = feedback(&app);
    assert!(right, "{f}");
    assert!(
        f.contains("meets the specification at") && f.contains("kd = 2500"),
        "{f}"
    );
    insta::assert_snapshot!("design_passed_120x40", frame(&app, 120, 40).backend());
    insta::assert_snapshot!("design_passed_80x24", frame(&app, 80, 24).backend());
    let qp = &app.progress.lessons["pid"].questions["bus-specification"];
    assert_eq!(qp.attempts, 2);
    assert!(qp.correct);
    // the progress record keeps the design that passed, at the values it was judged at
    let design = qp.design.as_ref().expect("the passed design is recorded");
    assert_eq!(design.get("kd"), Some(&2500.0));
    assert_eq!(design.get("kp"), Some(&0.0));
}

#[test]
fn design_requirements_parse_and_judge() {
    use suspension_lab::lesson::design::{judge, Requirement};
    let r = Requirement::parse("overshoot(body) < 5 %").expect("parses");
    assert_eq!(
        (r.what.as_str(), r.below, r.bound),
        ("overshoot(body)", true, 0.05)
    );
    assert_eq!(r.show(0.0731), "7.31 %");
    let r = Requirement::parse("peak(body) <= 2.5 mm").expect("parses");
    assert!((r.bound - 0.0025).abs() < 1e-15);
    assert!(Requirement::parse("peak(body) 5").is_err());
    let p = pack();
    let q = p
        .lesson("lqr")
        .and_then(|l| l.questions().find(|q| q.id == "lqr-design"))
        .expect("lesson 8's design question");
    let d = q.design.as_ref().expect("a design");
    // the reference r = 2e-6 passes; the chart's r = 1e-6 spends too much force
    let ok = judge(q, d, &suspension_lab::lesson::design::reference_values(d));
    assert!(ok.passed(), "{}", ok.summary());
    let cheap = judge(
        q,
        d,
        &Values {
            params: Vec::new(),
            gains: vec![("r".into(), 1e-6)],
        },
    );
    assert!(!cheap.passed());
    assert!(
        cheap.summary().starts_with("rms_force() = "),
        "{}",
        cheap.summary()
    );
}

// ---------------------------------------------------------------- item 12: small frictions

#[test]
fn grouped_numbers_are_numbers() {
    assert_eq!(answer::parse_input("206 812"), Some(206812.0));
    assert_eq!(answer::parse_input(" 1\u{202f}000.5 "), Some(1000.5));
    assert_eq!(answer::parse_input("−0.5"), Some(-0.5));
    assert_eq!(answer::parse_input("2e5"), Some(2e5));
    assert_eq!(answer::parse_input("12 abc"), None);
    assert_eq!(answer::parse_input(""), None);
    assert_eq!(answer::group_digits(206812.0), "206 812");
}

#[test]
fn controller_sliders_carry_units() {
    let app = at_question("pid", "kp-as-spring");
    let live = app.live().expect("chart");
    let units: Vec<(&str, &str)> = live
        .sliders
        .iter()
        .map(|s| (s.name(), s.unit.as_str()))
        .collect();
    assert_eq!(
        units,
        [("kp", "N/m"), ("ki", "N/(m·s)"), ("kd", "N·s/m")],
        "PID on travel (m)"
    );
    let s = text(&app, 120, 40);
    assert!(s.contains("N/(m·s)"), "{s}");
    insta::assert_snapshot!("gain_units_120x40", frame(&app, 120, 40).backend());
    insta::assert_snapshot!("gain_units_80x24", frame(&app, 80, 24).backend());
    assert_eq!(
        answer::gain_unit("kp", "m/s"),
        "N·s/m",
        "skyhook on a velocity"
    );
}

#[test]
fn dimensionless_answers_say_so() {
    let mut app = at_question("quarter-car", "body-damping-ratio");
    assert!(text(&app, 120, 40).contains("(a dimensionless number)"));
    press(&mut app, "x");
    let (f, _) = feedback(&app);
    assert!(f.contains("(dimensionless)"), "{f}");
}

#[test]
fn opening_a_lesson_clears_a_stale_status_line() {
    let p = Arc::new(pack());
    let mut app = App::home(p, Progress::default(), None, Theme::default());
    app.notice = Some("lesson 'x' done; q goes back to the lessons".into());
    press(&mut app, "<Enter>");
    assert!(matches!(app.screen(), Some(Screen::Lesson(_))));
    assert_eq!(app.notice, None);
}
