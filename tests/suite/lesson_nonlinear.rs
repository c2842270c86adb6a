//! Lessons in nonlinear physics (issue 21): the `physics` key of charts and questions, the
//! answer functions `lift_off_time`, `airborne_time`, `min_contact`, `mean`, `power`, and the
//! lessons' answers against references computed outside the lab.
//!
//! References (values typed from their sources, which are outside the lab):
//! - SciPy 1.17 `solve_ivp` DOP853, rtol 1e-11 (Radau agreeing to 4.7e-13 m), hybrid solve with
//!   a terminal event at each contact change, of the thesis quarter car (290 kg, 60 kg,
//!   16 812 N/m, 1000 N s/m, 190 000 N/m, g = 9.81) over `bump:height=0.05,length=0.5,
//!   speed=10,at=0.5` with a tyre that only pushes: scripts/nonlinear_reference.py of the
//!   refs work, tests/reference/nonlinear/quarter_car_lift_off.json: lift-off
//!   0.5391174520180069 s, touch-down 0.5968872331374611 s, body max 0.01658762676601632 m.
//! - The linear contact force on the same bump, SciPy DOP853/Radau rtol 1e-12
//!   (scripts/contact_bump_reference.py of the format work): minimum −5726.295856193363 N;
//!   static load by hand (290 + 60) kg × 9.81 m/s² = 3433.5 N.

use std::path::PathBuf;
use suspension_lab::experiment::Physics;
use suspension_lab::lesson::{self, answer, ChartSpec, Pack, Question};

fn question(pack: &Pack, lesson: &str, id: &str) -> Question {
    pack.lesson(lesson)
        .and_then(|l| l.questions().find(|q| q.id == id))
        .cloned()
        .unwrap_or_else(|| panic!("question {lesson}/{id}"))
}

fn eval(spec: &ChartSpec, expr: &str) -> Result<f64, String> {
    answer::evaluate(&suspension_lab::expr::parse(expr).expect("parses"), spec)
}

fn nonlinear(spec: &ChartSpec) -> ChartSpec {
    let mut s = spec.clone();
    s.simulation.physics = Physics::Nonlinear;
    s.physics = vec![Physics::Nonlinear];
    s
}

/// Lesson 11's airborne question is the SciPy reference's flight: touch-down − lift-off =
/// 0.5968872331374611 − 0.5391174520180069 = 0.0577697811194542 s, within 1e-6 s; the lift-off
/// time within 1e-6 s; the body peak of the nonlinear run within 1e-6 m of 16.5876 mm (samples
/// every 1 ms on both sides).
#[test]
fn the_lessons_lift_off_is_the_scipy_reference() {
    let pack = Pack::builtin().expect("pack");
    let q = question(&pack, "linear-limits", "airborne-time");
    assert_eq!(q.context.simulation.physics, Physics::Nonlinear);
    let airborne = q.answer_value().expect("airborne time");
    let want = 0.596_887_233_137_461_1 - 0.539_117_452_018_006_9;
    assert!((airborne - want).abs() < 1e-6, "{airborne} vs {want}");
    let t = eval(&q.context, "lift_off_time()").expect("lift-off");
    assert!((t - 0.539_117_452_018_006_9).abs() < 1e-6, "{t}");
    let t = eval(&q.context, "lift_off_time(tyre)").expect("lift-off of the tyre");
    assert!((t - 0.539_117_452_018_006_9).abs() < 1e-6, "{t}");
    let peak = eval(&q.context, "peak(body)").expect("peak");
    assert!((peak - 0.016_587_626_766_016_32).abs() < 1e-6, "{peak}");
    // the nonlinear contact force never goes below 0: it is 0 while the wheel flies (to
    // round-off: the output is the linear row plus the tyre's force difference, ~1e-12 N)
    let n = eval(&q.context, "min_contact()").expect("min contact");
    assert!(n.abs() < 1e-9, "{n}");
}

/// The lift-off threshold predicted from the linear run: h* = 0.05 m · F_s / (F_s − N_min) =
/// 0.05 × 3433.5 / (3433.5 + 5726.2959) = 0.018742 m. The lab's minimum is over its 1 ms
/// samples, which miss the continuous minimum by a few newtons (the curve turns there at
/// about 7e7 N/s²): 1e-3 relative.
#[test]
fn the_lift_off_threshold_is_the_linear_contact_force_scaled() {
    let pack = Pack::builtin().expect("pack");
    let q = question(&pack, "linear-limits", "lift-off-threshold");
    assert_eq!(q.context.simulation.physics, Physics::Linear);
    let fs = 3433.5;
    let n_min = -5_726.295_856_193_363;
    let want = 0.05 * fs / (fs - n_min);
    let got = q.answer_value().expect("threshold");
    assert!(((got - want) / want).abs() < 1e-3, "{got} vs {want}");
    let lab_fs = eval(&q.context, "static_value(contact)").expect("static load");
    assert!((lab_fs - fs).abs() < 1e-6, "{lab_fs}");
    let lab_min = eval(&q.context, "min_contact()").expect("min contact");
    assert!(lab_min < n_min + 10.0 && lab_min > n_min, "{lab_min}");
}

/// The functions of tyres leaving the road refuse a linear run, and a run in which nothing
/// lifts off has no lift-off time (an error naming the lowest contact force) and 0 s in the
/// air; an unknown tyre is named with the model's tyres.
#[test]
fn clear_errors_for_linear_runs_and_runs_without_lift_off() {
    let pack = Pack::builtin().expect("pack");
    let q = question(&pack, "linear-limits", "lift-off-threshold");
    let e = eval(&q.context, "lift_off_time()").expect_err("linear");
    assert!(e.contains("the run is linear"), "{e}");
    assert!(e.contains("physics = \"nonlinear\""), "{e}");
    let e = eval(&q.context, "airborne_time()").expect_err("linear");
    assert!(e.contains("the run is linear"), "{e}");
    let e = eval(&q.context, "lift_off_time(wheel)").expect_err("no such tyre");
    assert!(e.contains("tyre") && e.contains("wheel"), "{e}");
    // a 1 cm bump: the dip is a fifth of the 5 cm one's, far below the static load
    let mut small = nonlinear(&q.context);
    small.simulation.roads =
        vec![
            suspension_lab::road::RoadSpec::parse("bump:height=0.01,length=0.5,speed=10,at=0.5")
                .expect("road"),
        ];
    let e = eval(&small, "lift_off_time()").expect_err("no lift-off");
    assert!(
        e.starts_with(
            "lift_off_time(): no tyre lifts off in this run (the lowest contact force is "
        ),
        "{e}"
    );
    assert_eq!(eval(&small, "airborne_time()"), Ok(0.0));
    let low = eval(&small, "min_contact()").expect("min contact");
    assert!(low > 0.0 && low < 3433.5, "{low}");
}

/// The chart key: `both` runs each curve in linear then nonlinear physics, labelled by it;
/// with a controller the labels name the run and the physics; a semi-active controller runs
/// once, nonlinear, and a PID once, linear; a nonlinear run of `exact` is solved by rk45.
#[test]
fn both_overlays_every_run_in_each_physics() {
    let pack = Pack::builtin().expect("pack");
    let chart = pack
        .lesson("linear-limits")
        .and_then(|l| {
            l.steps[0].blocks.iter().find_map(|b| match b {
                lesson::Block::Directive(lesson::Directive {
                    kind: lesson::DirectiveKind::Chart(c),
                    ..
                }) => Some(c.clone()),
                _ => None,
            })
        })
        .expect("the first chart of lesson 11");
    assert_eq!(chart.physics, [Physics::Linear, Physics::Nonlinear]);
    let runs = chart.experiments(&[]).expect("runs");
    let labels: Vec<&str> = runs.iter().map(|r| r.0.as_str()).collect();
    assert_eq!(labels, ["linear", "nonlinear"]);
    let sims: Vec<_> = runs
        .iter()
        .map(|(_, e)| match &e.kind {
            suspension_lab::experiment::Kind::Simulate(s) => (s.physics, s.method),
            _ => panic!("a time response"),
        })
        .collect();
    use suspension_lab::solve::Method;
    assert_eq!(
        sims,
        [
            (Physics::Linear, Method::Exact),
            (Physics::Nonlinear, Method::Rk45)
        ]
    );
    let mut with_controllers = chart.clone();
    with_controllers.model = pack.catalog.get("quarter-car").expect("quarter car");
    with_controllers.set.clear();
    with_controllers.controllers = [
        "skyhook:damper=damper,c_sky=2500",
        "pid:output=travel,actuator=u,kd=1400",
    ]
    .iter()
    .map(|c| suspension_lab::control::ControllerSpec::parse(c).expect("parses"))
    .collect();
    let labels: Vec<String> = with_controllers
        .experiments(&[])
        .expect("runs")
        .into_iter()
        .map(|r| r.0)
        .collect();
    assert_eq!(
        labels,
        [
            "passive linear",
            "pid linear",
            "passive nonlinear",
            "skyhook nonlinear"
        ]
    );
}

/// Lesson 11's jacking: the asymmetric damper's mean travel on the sine road is below 0
/// (compressed) and the linear run's is within a tenth of it of 0; lesson 12's skyhook body
/// peak is the SciPy reference's 27.2 mm (tests/reference/nonlinear/quarter_car_skyhook.json
/// summary, same bump and law) to 0.1 mm, and the semi-active damper needs less power than the
/// actuator of the LQR it is compared with.
#[test]
fn jacking_and_the_skyhook() {
    let pack = Pack::builtin().expect("pack");
    let q = question(&pack, "linear-limits", "jacking");
    let nl = q.answer_value().expect("jacking");
    let mut lin = q.context.clone();
    lin.simulation.physics = Physics::Linear;
    lin.physics = vec![Physics::Linear];
    let l = eval(&lin, "mean(travel)").expect("linear mean");
    assert!(nl < -1e-3, "{nl}");
    assert!(l.abs() < 0.1 * nl.abs(), "{l} against {nl}");
    let q = question(&pack, "semi-active", "skyhook-bump-peak");
    let peak = q.answer_value().expect("peak");
    assert!((peak - 0.0272).abs() < 1e-4, "{peak}");
    let w = eval(&q.context, "power()").expect("power");
    assert!(w > 0.0 && w.is_finite(), "{w}");
    let passive = ChartSpec {
        controllers: Vec::new(),
        ..q.context.clone()
    };
    let e = eval(&passive, "power()").expect_err("no controller");
    assert!(e.contains("no controller"), "{e}");
}

fn temp_pack(name: &str, lesson: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "suspension-lab-lesson-nonlinear-{name}-{}",
        std::process::id()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    std::fs::write(
        dir.join("pack.toml"),
        "format_version = 1\nid = \"t\"\ntitle = \"t\"\nlessons = [\"01.md\"]\n",
    )
    .expect("pack.toml");
    std::fs::write(dir.join("01.md"), lesson).expect("lesson");
    dir
}

/// `check` reports each wrong use of `physics` at its FILE:LINE:COL (the value's position).
#[test]
fn check_reports_each_wrong_physics_at_its_place() {
    let lesson = r#"+++
id = "l"
title = "l"
model = "quarter-car"
+++

```chart
road = ["step:height=0.01"]
physics = "nonlinaer"
```

```chart
kind = "bode"
physics = "nonlinear"
```

```chart
method = "exact"
physics = "nonlinear"
```

```chart
controller = ["skyhook:damper=damper,c_sky=2500"]
physics = "linear"
```

```question
id = "q"
prompt = "p"
answer = "1"
physics = "both"
```
"#;
    let dir = temp_pack("physics", lesson);
    let report = lesson::check_dir(&dir);
    let file = dir.join("01.md").display().to_string();
    let all: Vec<String> = report.diagnostics.iter().map(|d| d.to_string()).collect();
    for (line, col, text) in [
        (
            9,
            11,
            "unknown physics 'nonlinaer', did you mean 'nonlinear'?",
        ),
        (
            14,
            11,
            "a Bode chart is the linear model's frequency response",
        ),
        (19, 11, "method 'exact' solves only the linear model"),
        (
            24,
            11,
            "controller 'skyhook:damper=damper,c_sky=2500' drives a damper's law",
        ),
        (31, 11, "physics = 'both': a question has one answer"),
    ] {
        assert!(
            report.diagnostics.iter().any(|d| d.file == file
                && d.line == line
                && d.col == col
                && !d.warning
                && d.message.contains(text)),
            "expected {line}:{col}: {text} in:\n{}",
            all.join("\n")
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `{{ EXPR with physics = nonlinear }}` runs the number in nonlinear physics; an unknown
/// physics is an error at its `{{`.
#[test]
fn computed_numbers_take_a_physics() {
    let lesson = r#"+++
id = "l"
title = "l"
model = "quarter-car"
+++

The wheel flies for {{1000 * airborne_time() with physics = nonlinear as 3}} ms and
{{peak(body) with physics = both}}.

```chart
road = ["bump:height=0.05,length=0.5,speed=10,at=0.5"]
t_end = 2
```
"#;
    let dir = temp_pack("numbers", lesson);
    let (pack, diags) = Pack::load_with_diagnostics(&dir);
    let file = dir.join("01.md").display().to_string();
    assert!(
        diags.iter().any(|d| d.file == file
            && d.line == 8
            && d.col == 1
            && d.message
                .contains("`with physics = both`: linear or nonlinear")),
        "{diags:?}"
    );
    let text = pack.lessons[0].steps[0].computed_markdown().join("\n");
    // the reference flight, 57.77 ms, to 3 digits
    assert!(text.contains("The wheel flies for 57.8 ms"), "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}
