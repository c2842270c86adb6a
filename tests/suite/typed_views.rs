//! The views build typed scenarios (issue 9): a chart directive's controllers are parsed once,
//! when the lesson is read (a bad one is a `check` error at its FILE:LINE:COL, and the lab opens
//! the lesson without that directive); the TUI asks the solver only for the outputs it draws
//! (issue 11).

use ratatui::backend::TestBackend;
use ratatui::Terminal;
use std::path::PathBuf;
use std::sync::Arc;
use suspension_lab::catalog::Catalog;
use suspension_lab::experiment::{Outcome, Series, Simulation};
use suspension_lab::lesson::{check_dir, ChartKind, ChartSpec, Pack};
use suspension_lab::model::Model;
use suspension_lab::progress::Progress;
use suspension_lab::road::RoadSpec;
use suspension_lab::solve::Method;
use suspension_lab::tui::app::{App, Live};
use suspension_lab::tui::theme::Theme;
use suspension_lab::tui::{handle_key, keys, view};

fn model(id: &str) -> Arc<Model> {
    Catalog::builtin()
        .expect("built-in models load")
        .get(id)
        .expect("model exists")
}

/// The example pack in a directory of its own, with `edit` applied to its second lesson.
fn example_with(tag: &str, edit: impl Fn(&str) -> String) -> PathBuf {
    let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/pack");
    let dir = std::env::temp_dir().join(format!(
        "suspension-lab-typed-views-{tag}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("models")).expect("dir");
    for f in [
        "pack.toml",
        "01-one-dof.md",
        "02-add-a-wheel.md",
        "models/one-dof.toml",
        "models/bus.toml",
    ] {
        std::fs::copy(src.join(f), dir.join(f)).expect("copy");
    }
    let text = std::fs::read_to_string(dir.join("02-add-a-wheel.md")).expect("read");
    std::fs::write(dir.join("02-add-a-wheel.md"), edit(&text)).expect("write");
    dir
}

#[test]
fn a_bad_controller_in_a_chart_is_a_check_error_at_its_position_and_the_lab_opens_without_it() {
    // the quarter car's step chart gets a controller with a misspelt key, and a gain slider
    // on it (which must not add a second error: the controller's own is enough)
    let anchor = "title = \"Quarter car: 5 cm step\"\n";
    let dir = example_with("bad-controller", |t| {
        assert!(t.contains(anchor), "the example pack changed");
        t.replacen(
            anchor,
            &format!("{anchor}controller = [\"pid:output=travel,kq=1\"]\nsliders = [\"c\", {{ param = \"kd\", min = 0, max = 3000 }}]\n"),
            1,
        )
        .replacen("t_end = 4\nsliders = [\"c\"]\n```\n\nThe body", "t_end = 4\n```\n\nThe body", 1)
    });
    let file = dir.join("02-add-a-wheel.md");
    let text = std::fs::read_to_string(&file).expect("read");
    // where the controller's text starts: line and column, 1-based
    let at = text.find("\"pid:output=travel,kq=1\"").expect("written");
    let line = text[..at].matches('\n').count() + 1;
    let col = at - text[..at].rfind('\n').map_or(0, |i| i + 1) + 1;
    let report = check_dir(&dir);
    let in_lesson: Vec<_> = report
        .diagnostics
        .iter()
        .filter(|d| d.file == file.display().to_string() && !d.warning)
        .collect();
    let all: Vec<String> = report.diagnostics.iter().map(|d| d.to_string()).collect();
    assert_eq!(
        in_lesson.len(),
        1,
        "one error, the controller's:\n{}",
        all.join("\n")
    );
    let d = in_lesson[0];
    assert_eq!((d.line, d.col), (line, col), "{d}");
    assert!(
        d.message.starts_with(
            "controller 'pid:output=travel,kq=1': unknown key 'kq', did you mean 'kp'?"
        ),
        "{d}"
    );
    assert_eq!(report.exit_code(), 1);
    // the lab opens the lesson without that directive (as for any directive with an error)
    // and draws every page of it without panicking
    let pack = Pack::load(&dir).expect("the pack opens");
    assert!(pack.unloaded.is_empty(), "{:?}", pack.unloaded);
    let key = pack.progress_key("ann");
    let mut app = App::home(Arc::new(pack), Progress::new(key), None, Theme::default());
    let mut t = Terminal::new(TestBackend::new(120, 40)).expect("terminal");
    let mut frames = String::new();
    // page 3 holds the two step charts
    for k in ["j", "<Enter>", "n", "n", "v", "n"] {
        for key in keys::parse_keys(k).expect("keys") {
            handle_key(&mut app, key);
        }
        t.draw(|f| view::view(&app, f)).expect("draw");
        frames.push_str(&t.backend().to_string());
    }
    assert!(frames.contains("One DOF: 5 cm step"), "page 3 was drawn");
    assert!(
        !frames.contains("Quarter car: 5 cm step"),
        "the broken chart is left out"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

fn outputs(live: &Live) -> Vec<String> {
    match &live.result {
        Ok(Outcome::Series(s)) => s.outputs.iter().map(|o| o.0.clone()).collect(),
        other => panic!("a time response, got {other:?}"),
    }
}

fn series(live: &Live) -> &Series {
    match &live.result {
        Ok(Outcome::Series(s)) => s,
        other => panic!("a time response, got {other:?}"),
    }
}

#[test]
fn the_sandbox_computes_only_the_output_page_it_draws() {
    let m = model("full-car");
    let n = m.outputs.len();
    assert!(n > 8, "the full car has {n} outputs");
    let mut app = App::lab(m, &[], Theme::default()).expect("lab opens");
    let first = outputs(app.live().expect("a live chart"));
    let live = app.live().expect("live");
    let pages = live.pages(series(live));
    assert!(pages.len() > 2, "{pages:?}");
    assert_eq!(
        pages[0].len(),
        first.len(),
        "the page drawn is all that was computed"
    );
    assert!(
        (1..=4).contains(&first.len()),
        "one page (at most four outputs) of {n}: {first:?}"
    );
    // `o`: the next page is solved for its own outputs
    for k in keys::parse_keys("o").expect("keys") {
        handle_key(&mut app, k);
    }
    let second = outputs(app.live().expect("live"));
    assert!(!second.is_empty() && second.len() <= 4, "{second:?}");
    assert!(
        second.iter().all(|o| !first.contains(o)),
        "{first:?} then {second:?}"
    );
    let live = app.live().expect("live");
    assert_eq!(live.pages(series(live)).len(), pages.len(), "same pages");
}

#[test]
fn a_chart_of_two_full_car_outputs_with_two_methods_computes_one_output_per_run_and_page() {
    let m = model("full-car");
    let spec = ChartSpec {
        kind: ChartKind::Simulate,
        title: "two of twenty".into(),
        model: m.clone(),
        set: vec![],
        simulation: Simulation {
            roads: vec![RoadSpec::parse("bump:height=0.05,length=2,speed=10").expect("road")],
            outputs: vec!["heave".into(), "fr_travel".into()],
            t_end: 1.0,
            ..Simulation::default()
        },
        methods: vec![Method::Exact, Method::Rk4],
        controllers: vec![],
        bode: Default::default(),
        sliders: vec![],
        physics: vec![Default::default()],
    };
    let mut live = Live::from_spec(&spec).expect("builds");
    // overlaid runs: a page is one output of every run
    assert_eq!(outputs(&live), ["heave (exact)", "heave (rk4)"]);
    assert_eq!(live.pages(series(&live)), vec![vec![0, 1], vec![]]);
    live.next_page();
    live.solve_here();
    assert_eq!(outputs(&live), ["fr_travel (exact)", "fr_travel (rk4)"]);
    assert_eq!(live.pages(series(&live)), vec![vec![], vec![0, 1]]);
    // one method: one page (both in m), so both outputs and no other of the twenty
    let spec = ChartSpec {
        methods: vec![Method::Exact],
        ..spec
    };
    let live = Live::from_spec(&spec).expect("builds");
    assert_eq!(outputs(&live), ["heave", "fr_travel"]);
}

#[test]
fn errors_are_typed_with_their_causes_and_keep_their_messages() {
    use suspension_lab::tui::error::{ChartError, SliderInputError};
    // overlaid runs that all fail: each run's failure, in order, joined as before
    let e = ChartError::NoRun(vec![
        ChartError::run("passive", ChartError::NotTimeResponse),
        ChartError::run("pid", ChartError::NoExperiment),
    ]);
    assert_eq!(
        e.to_string(),
        "passive: not a time response; pid: the chart has no experiment"
    );
    let e = SliderInputError::OutOfRange {
        name: "c".into(),
        min: "0".into(),
        max: "5000".into(),
        unit: "N s/m".into(),
        got: "9000".into(),
    };
    assert_eq!(
        e.to_string(),
        "c must be between 0 and 5000 N s/m (got 9000)"
    );
}

/// The classroom's roster errors (feature `classroom`).
#[cfg(feature = "classroom")]
#[test]
fn roster_errors_are_typed_with_their_causes_and_keep_their_messages() {
    use std::error::Error as _;
    use suspension_lab::classroom::roster::{Roster, RosterError, RosterFileError};
    // a roster that is not there: the OS error is the source, the message as before
    let path = std::env::temp_dir().join(format!(
        "suspension-lab-typed-views-no-roster-{}.toml",
        std::process::id()
    ));
    let e = Roster::load(&path).expect_err("missing");
    assert!(matches!(e, RosterFileError::Read { .. }), "{e:?}");
    let io = e
        .source()
        .and_then(|s| s.downcast_ref::<std::io::Error>())
        .expect("an io::Error source");
    assert_eq!(io.kind(), std::io::ErrorKind::NotFound);
    assert_eq!(
        e.to_string(),
        format!("cannot read the roster {}: {io}", path.display())
    );
    // a roster entry's error names the file, and keeps the entry's error as its source
    std::fs::write(&path, "[[student]]\nid = \"a\"\nkeys = []\n").expect("write");
    let e = Roster::load(&path).expect_err("no keys");
    assert_eq!(
        e.to_string(),
        format!("{}: 'a' has no keys", path.display())
    );
    assert!(matches!(
        e.source().and_then(|s| s.downcast_ref::<RosterError>()),
        Some(RosterError::NoKeys(id)) if id == "a"
    ));
    let _ = std::fs::remove_file(&path);
}
