//! The model format's nonlinear laws (issue 21): parsing a model with every new key, the laws
//! assembled into `Mechanics.nonlinear` (hand values), the 1 % rule's warnings, and the
//! `contact(TYRE)` output with its static-load offset in the linear pipeline.

use std::process::Command;
use std::sync::Arc;
use suspension_lab::catalog::Catalog;
use suspension_lab::experiment::{Experiment, Kind, Outcome, Series, Simulation};
use suspension_lab::mechanics::{self, MechanicsError};
use suspension_lab::model::{ElementForce, Model};
use suspension_lab::road::RoadSpec;
use suspension_lab::solve::Method;

/// A quarter car with every new key: gravity, a progressive spring curve, an asymmetric damper
/// over the same parameter as `c`, a semi-active range, a bump stop with a rebound stop, and
/// outputs naming contact(), force() of a stop and weighted element forces.
const LAWS: &str = r#"format_version = 1
id = "laws-quarter-car"
title = "Quarter car with nonlinear laws"
gravity = 9.80665

[parameters]
ms = { value = 290, unit = "kg", min = 100, max = 600 }
k = { value = 17000, unit = "N/m", min = 5000, max = 60000 }
c = { value = 1000, unit = "N s/m", min = 0, max = 5000 }

[[bodies]]
id = "body"
mass = "ms"

[[bodies]]
id = "wheel"
mass = 60

[[roads]]
id = "road"

[[springs]]
id = "suspension"
from = "body"
to = "wheel"
k = "k"
curve = [[-0.05, -800], [0, 0], [0.05, 900], [0.1, 2500]]

[[dampers]]
id = "damper"
from = "body"
to = "wheel"
c = "c"
rebound = "1.5 * c"
compression = "0.5 * c"
c_min = 300
c_max = "4 * c"

[[tyres]]
id = "tyre"
point = "wheel"
road = "road"
k = 190000

[[stops]]
id = "bump_stop"
from = "body"
to = "wheel"
compression_gap = 0.08
rebound_gap = 0.1
k = 200000
c = 500

[outputs]
body = "x(body)"
contact = "contact(tyre)"
stop_force = "force(bump_stop)"
stop_travel = "deflection(bump_stop)"
mix = "2 * force(suspension) - force(damper) + 0.5 * contact(tyre)"
"#;

fn laws() -> Model {
    Model::parse(LAWS, "laws.toml").unwrap()
}

#[test]
fn every_new_key_parses_into_the_model() {
    let m = laws();
    assert_eq!(m.gravity, 9.80665);
    assert!(m.warnings.is_empty(), "{:?}", m.warnings);
    let s = &m.springs[0];
    let curve = s.curve.as_ref().unwrap();
    assert_eq!(
        curve.points,
        vec![(-0.05, -800.0), (0.0, 0.0), (0.05, 900.0), (0.1, 2500.0)]
    );
    // slopes 16000 and 18000 N/m either side of the knot at 0: the mean, 17000 = k
    assert_eq!(curve.slope_at_zero(), 17000.0);
    let d = &m.dampers[0];
    assert_eq!(d.rebound.as_ref().unwrap().text, "1.5 * c");
    assert_eq!(d.compression.as_ref().unwrap().text, "0.5 * c");
    assert_eq!(d.c_min.as_ref().unwrap().text, "300");
    assert_eq!(d.c_max.as_ref().unwrap().text, "4 * c");
    assert!(d.curve.is_none());
    assert_eq!(m.stops.len(), 1);
    let st = &m.stops[0];
    assert_eq!(st.id, "bump_stop");
    assert_eq!(st.compression_gap.text, "0.08");
    assert_eq!(st.rebound_gap.as_ref().unwrap().text, "0.1");
    assert_eq!(st.k.text, "200000");
    assert_eq!(st.c.as_ref().unwrap().text, "500");
    // a model without the keys: gravity 9.81, no laws, no stops
    let plain = Catalog::builtin().unwrap().get("half-car").unwrap();
    assert_eq!(plain.gravity, 9.81);
    assert!(plain.stops.is_empty());
    assert!(plain.springs.iter().all(|s| s.curve.is_none()));
}

#[test]
fn the_laws_are_assembled_at_the_current_parameters() {
    let m = laws();
    let mut p = m.defaults();
    let nl = mechanics::assemble(&m, &p).unwrap().nonlinear;
    assert_eq!(nl.gravity, 9.80665);
    let s = &nl.springs[0];
    assert_eq!(s.k, 17000.0);
    // on the curve: 0.075 m is halfway from 900 N to 2500 N; −0.1 m extends the end slope
    assert!((s.force(0.075) - 1700.0).abs() < 1e-9);
    assert!((s.force(-0.1) + 1600.0).abs() < 1e-9);
    let d = &nl.dampers[0];
    assert_eq!((d.c, d.rebound, d.compression), (1000.0, 1500.0, 500.0));
    assert_eq!(d.range, Some((300.0, 4000.0)));
    assert_eq!(d.force(0.2), 300.0);
    assert_eq!(d.force(-0.2), -100.0);
    assert!(!d.is_linear());
    assert_eq!(d.t.as_slice(), &[1.0, -1.0]);
    assert_eq!(d.t_from.as_slice(), &[1.0, 0.0]);
    assert_eq!(d.t_to.as_slice(), &[0.0, 1.0]);
    let st = &nl.stops[0];
    assert_eq!(st.t.as_slice(), &[1.0, -1.0]);
    assert_eq!(
        (st.compression_gap, st.rebound_gap, st.k, st.c),
        (0.08, Some(0.1), 200000.0, 500.0)
    );
    // static load (290 + 60)·9.80665 N on the one tyre (hand calculation)
    assert!((nl.tyres[0].static_load - 350.0 * 9.80665).abs() < 1e-9);
    assert!(nl.has_nonlinear_elements());
    // a slider on c moves the law written over it: 1.5·2000 and 0.5·2000, c_max 4·2000
    p[m.param_index("c").unwrap()] = 2000.0;
    let d = mechanics::assemble(&m, &p).unwrap().nonlinear.dampers[0].clone();
    assert_eq!(
        (d.rebound, d.compression, d.range),
        (3000.0, 1000.0, Some((300.0, 8000.0)))
    );
    // the linear matrices use the scalars only: C = c (T Tᵀ), K = k T Tᵀ + kt e_w e_wᵀ
    let mech = mechanics::assemble(&m, &m.defaults()).unwrap();
    assert_eq!(mech.c[(0, 0)], 1000.0);
    assert_eq!(mech.k[(0, 0)], 17000.0);
    assert_eq!(mech.k[(1, 1)], 17000.0 + 190000.0);
}

#[test]
fn a_negative_law_value_away_from_the_defaults_is_a_bad_value() {
    let text = LAWS.replace(r#"rebound = "1.5 * c""#, r#"rebound = "3000 - c""#);
    let m = Model::parse(&text, "laws.toml").unwrap();
    let mut p = m.defaults();
    p[m.param_index("c").unwrap()] = 4000.0;
    match mechanics::assemble(&m, &p) {
        Err(MechanicsError::BadValue(msg)) => {
            assert!(msg.contains("rebound of damper 'damper' is -1000"), "{msg}")
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn output_rows_carry_their_element_forces_and_the_static_load() {
    let m = laws();
    let mech = mechanics::assemble(&m, &m.defaults()).unwrap();
    let row = |n: &str| mech.outputs.iter().find(|o| o.name == n).unwrap();
    let fs = 350.0 * 9.80665;
    let contact = row("contact");
    assert_eq!(contact.unit, "N");
    assert!((contact.offset - fs).abs() < 1e-9);
    assert_eq!(contact.element_forces, vec![(ElementForce::Tyre(0), -1.0)]);
    // −force(tyre) = −kt (z_w − r)
    assert_eq!(contact.q.as_slice(), &[0.0, -190000.0]);
    assert_eq!(contact.r.as_slice(), &[190000.0]);
    let stop = row("stop_force");
    assert_eq!(stop.element_forces, vec![(ElementForce::Stop(0), 1.0)]);
    assert!(stop.q.iter().chain(stop.v.iter()).all(|&x| x == 0.0));
    assert_eq!(row("stop_travel").q.as_slice(), &[1.0, -1.0]);
    let mix = row("mix");
    assert_eq!(
        mix.element_forces,
        vec![
            (ElementForce::Spring(0), 2.0),
            (ElementForce::Damper(0), -1.0),
            (ElementForce::Tyre(0), -0.5)
        ]
    );
    assert!((mix.offset - 0.5 * fs).abs() < 1e-9);
    // 2k(z_b − z_w) − 0.5 kt z_w on q
    assert_eq!(mix.q.as_slice(), &[34000.0, -34000.0 - 95000.0]);
    assert!(row("body").element_forces.is_empty() && row("body").offset == 0.0);
    // a constant added to contact() is refused like any constant plus a signal
    let bad = LAWS.replace(
        r#"contact = "contact(tyre)""#,
        r#"contact = "contact(tyre) + 1""#,
    );
    let e = Model::parse(&bad, "laws.toml").unwrap_err();
    assert!(e.to_string().contains("adds a constant"), "{e}");
}

fn warnings_of(text: &str) -> Vec<String> {
    Model::parse(text, "w.toml")
        .unwrap()
        .warnings
        .iter()
        .map(|d| d.to_string())
        .collect()
}

/// The 1 % rule at the default parameters: the curve's slope at 0 is 17000 N/m (mean of 16000
/// and 18000), so k = 17169 (0.994 %) passes and k = 17171 (1.006 %) warns, at k's value.
#[test]
fn the_one_percent_rule_warns_at_the_scalar() {
    assert!(warnings_of(&LAWS.replace("value = 17000", "value = 17169")).is_empty());
    let w = warnings_of(&LAWS.replace("k = \"k\"", "k = 17171"));
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].starts_with("w.toml:26:5: warning: spring 'suspension': k = 17171 N/m"),
        "{}",
        w[0]
    );
    assert!(
        w[0].contains("1.01 %") && w[0].contains("17000 N/m"),
        "{}",
        w[0]
    );
    // the mean of rebound 1500 and compression 600 is 1050: c = 1000 is 4.76 % off
    let w = warnings_of(&LAWS.replace(r#"compression = "0.5 * c""#, "compression = 600"));
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].starts_with("w.toml:33:5: warning: damper 'damper': c = 1000 N s/m"),
        "{}",
        w[0]
    );
    assert!(
        w[0].contains("4.76 %") && w[0].contains("1050 N s/m"),
        "{}",
        w[0]
    );
    // a damper curve with slope 1000 at 0 (both sides) agrees with c = 1000 exactly
    let curved = LAWS.replace(
        "rebound = \"1.5 * c\"\ncompression = \"0.5 * c\"",
        "curve = [[-1, -1000], [0, 0], [0.5, 500], [2, 3500]]",
    );
    assert!(warnings_of(&curved).is_empty());
    let w = warnings_of(&curved.replace("[0.5, 500]", "[0.5, 600]"));
    // slopes 1000 and 1200: 1100, c = 1000 is 9.09 % off
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].contains("9.09 %") && w[0].contains("1100 N s/m"),
        "{}",
        w[0]
    );
}

#[test]
fn check_reports_a_models_warnings_and_errors() {
    let dir = std::env::temp_dir().join(format!("model_laws_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let run = |name: &str, text: &str| {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_suspension-lab"))
            .args(["check", path.to_str().unwrap()])
            .output()
            .unwrap();
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stdout).to_string(),
            path.display().to_string(),
        )
    };
    let (code, out, path) = run("warn.toml", &LAWS.replace("k = \"k\"", "k = 17171"));
    assert_eq!(code, Some(0), "{out}");
    assert!(
        out.contains(&format!("{path}:26:5: warning: spring 'suspension'")),
        "{out}"
    );
    assert!(
        out.contains("model 'laws-quarter-car': 0 errors, 1 warning"),
        "{out}"
    );
    let (code, out, path) = run(
        "bad.toml",
        &LAWS.replace("compression_gap = 0.08", "compression_gap = 0"),
    );
    assert_eq!(code, Some(1), "{out}");
    assert!(
        out.contains(&format!(
            "{path}:49:19: compression_gap of stop 'bump_stop' is 0"
        )),
        "{out}"
    );
    let (code, out, _) = run("clean.toml", LAWS);
    assert_eq!(code, Some(0), "{out}");
    assert!(out.contains("0 errors, 0 warnings"), "{out}");
    let _ = std::fs::remove_dir_all(&dir);
}

fn simulate(model: Arc<Model>, sim: Simulation) -> Series {
    match Experiment::new(model, Kind::Simulate(sim)).run().unwrap() {
        Outcome::Series(s) => s,
        _ => unreachable!(),
    }
}

/// The built-in quarter car's `contact(tyre)` at rest is its static load (290 + 60)·9.81 = 3433.5 N
/// (hand calculation), also as the final value; under the lessons' 5 cm, 0.5 m cosine bump at
/// 10 m/s (at t = 0.5 s) the linear contact force goes negative. Reference:
/// `scripts/contact_bump_reference.py`, SciPy `solve_ivp` of the same linear quarter car,
/// DOP853 and Radau at rtol 1e-12 (agreeing to 1e-10 N), sampled every 0.1 ms: min contact
/// −5726.2958562 N at t = 0.5506 s, i.e. the tyre unloads by 9159.8 N = 2.67 × its static load.
#[test]
fn quarter_car_contact_at_rest_and_over_the_bump() {
    // the built-in quarter car with a contact output (the built-ins do not list one: every
    // "all outputs" chart and table would change)
    let text = suspension_lab::catalog::BUILTIN
        .iter()
        .find(|(f, _)| f.ends_with("quarter-car.toml"))
        .unwrap()
        .1;
    let text = format!("{text}contact = \"contact(tyre)\"\n");
    assert!(text.contains("body_accel = \"a(body)\"\ncontact"), "{text}");
    let qc = Arc::new(Model::parse(&text, "quarter-car.toml").unwrap());
    let rest = simulate(
        qc.clone(),
        Simulation {
            roads: vec![RoadSpec::parse("step:height=0").unwrap()],
            outputs: vec!["contact".into(), "body".into()],
            dt: 1e-3,
            t_end: 0.1,
            ..Default::default()
        },
    );
    let c = rest.output("contact").unwrap();
    assert!(
        c.iter().all(|&f| (f - 3433.5).abs() < 1e-9),
        "{:?}",
        &c[..3]
    );
    assert!((rest.final_values[0].unwrap() - 3433.5).abs() < 1e-9);
    assert_eq!(rest.final_values[1], Some(0.0));
    for method in [Method::Exact, Method::Rk45] {
        let bump = simulate(
            qc.clone(),
            Simulation {
                roads: vec![
                    RoadSpec::parse("bump:height=0.05,length=0.5,speed=10,at=0.5").unwrap(),
                ],
                outputs: vec!["contact".into()],
                method,
                dt: 1e-4,
                t_end: 2.0,
                ..Default::default()
            },
        );
        let c = bump.output("contact").unwrap();
        let (i, min) = c
            .iter()
            .copied()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .unwrap();
        // the exact solver's first-order hold of the road is O(dt²): 0.026 N here; rk45 0.002 N
        let tol = if method == Method::Exact { 0.03 } else { 0.005 };
        assert!((min + 5726.2958562).abs() < tol, "{method:?}: {min}");
        assert!(
            (bump.t[i] - 0.5506).abs() < 1e-9,
            "{method:?}: {}",
            bump.t[i]
        );
        assert!((c[0] - 3433.5).abs() < 1e-9);
    }
}

/// The example in docs/model-format.md's "Nonlinear laws" section parses, without warnings,
/// into the laws it describes.
#[test]
fn the_documented_example_parses_without_warnings() {
    let doc = include_str!("../../docs/model-format.md");
    let section = doc.split("## Nonlinear laws").nth(1).unwrap();
    let toml = section
        .split("```toml\n")
        .nth(1)
        .unwrap()
        .split("```")
        .next()
        .unwrap();
    let m = Model::parse(toml, "docs/model-format.md").unwrap();
    assert!(m.warnings.is_empty(), "{:?}", m.warnings);
    let nl = mechanics::assemble(&m, &m.defaults()).unwrap().nonlinear;
    assert_eq!(nl.dampers[0].range, Some((300.0, 4000.0)));
    assert_eq!(
        (nl.dampers[0].rebound, nl.dampers[0].compression),
        (1500.0, 500.0)
    );
    assert_eq!(nl.stops[0].compression_gap, 0.08);
    assert!(nl.springs[0].curve.is_some());
}

/// A damped tyre's `contact()` follows the rule of its `force()`: both contain `c ṙ`, which is
/// not finite for a road step, and both are refused with the same message.
#[test]
fn a_damped_tyres_contact_is_refused_like_its_force() {
    let damped = LAWS.replace("k = 190000\n", "k = 190000\nc = 100\n");
    let run = |out: &str| {
        let m = Arc::new(Model::parse(&damped, "laws.toml").unwrap());
        let sim = Simulation {
            roads: vec![RoadSpec::parse("step:height=0.01").unwrap()],
            outputs: vec![out.to_string()],
            dt: 1e-3,
            t_end: 0.1,
            ..Default::default()
        };
        Experiment::new(m, Kind::Simulate(sim))
            .run()
            .unwrap_err()
            .to_string()
    };
    let contact = run("contact");
    assert!(contact.contains("road velocity"), "{contact}");
    let damped_force = damped.replace(r#"body = "x(body)""#, r#"body = "force(tyre)""#);
    let m = Arc::new(Model::parse(&damped_force, "laws.toml").unwrap());
    let sim = Simulation {
        roads: vec![RoadSpec::parse("step:height=0.01").unwrap()],
        outputs: vec!["body".into()],
        dt: 1e-3,
        t_end: 0.1,
        ..Default::default()
    };
    let force = Experiment::new(m, Kind::Simulate(sim))
        .run()
        .unwrap_err()
        .to_string();
    assert_eq!(contact.replace("'contact'", "'body'"), force);
}

fn copy_dir(from: &std::path::Path, to: &std::path::Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        let dest = to.join(p.file_name().unwrap());
        if p.is_dir() {
            copy_dir(&p, &dest);
        } else {
            std::fs::copy(&p, &dest).unwrap();
        }
    }
}

/// `check DIR` reports the 1 % warnings of a pack's own models at FILE:LINE:COL, and they do
/// not fail the check (the example pack with one more model).
#[test]
fn a_packs_model_warnings_reach_check() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = std::env::temp_dir().join(format!("model_laws_pack_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    copy_dir(&root.join("examples/pack"), &dir);
    let before = suspension_lab::lesson::check_dir(&dir);
    let file = dir.join("models/laws.toml");
    std::fs::write(&file, LAWS.replace("k = \"k\"", "k = 17171")).unwrap();
    let after = suspension_lab::lesson::check_dir(&dir);
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(after.exit_code(), before.exit_code());
    assert_eq!(after.errors(), before.errors());
    assert_eq!(after.warnings(), before.warnings() + 1);
    let w = after
        .diagnostics
        .iter()
        .find(|d| d.warning && d.message.contains("spring 'suspension': k = 17171"))
        .unwrap_or_else(|| panic!("{:?}", after.diagnostics));
    assert_eq!(
        (w.file.as_str(), w.line, w.col),
        (file.to_str().unwrap(), 26, 5)
    );
}

/// `contact(tyre)` = 3433.5 N − k_t·tire_deflection sample by sample (`tire_deflection` =
/// `x(wheel) − r(road)` has no constant), open loop and under a PID, on every path that turns
/// states into outputs: the modal exact solver (open and closed loop) and the state solvers.
#[test]
fn contact_is_the_static_load_minus_the_tyre_force_on_every_solver_path() {
    let text = suspension_lab::catalog::BUILTIN
        .iter()
        .find(|(f, _)| f.ends_with("quarter-car.toml"))
        .unwrap()
        .1;
    let qc =
        Arc::new(Model::parse(&format!("{text}contact = \"contact(tyre)\"\n"), "qc.toml").unwrap());
    for controller in [
        None,
        Some("pid:output=travel,kp=2000,ki=20000,kd=300,umax=none"),
    ] {
        for method in [Method::Exact, Method::Rk45, Method::Rk4] {
            let s = simulate(
                qc.clone(),
                Simulation {
                    roads: vec![RoadSpec::parse("step:height=0.01,at=0.1").unwrap()],
                    outputs: vec!["contact".into(), "tire_deflection".into()],
                    method,
                    dt: 1e-4,
                    t_end: 1.0,
                    controller: controller
                        .map(|c| suspension_lab::control::ControllerSpec::parse(c).unwrap()),
                    ..Default::default()
                },
            );
            let (c, d) = (
                s.output("contact").unwrap(),
                s.output("tire_deflection").unwrap(),
            );
            let worst = c
                .iter()
                .zip(d)
                .map(|(c, d)| (c - (3433.5 - 190000.0 * d)).abs())
                .fold(0.0, f64::max);
            assert!(worst < 1e-6, "{controller:?} {method:?}: {worst}");
            // the step moves the wheel but not, at rest again, the load it carries
            let fin = s.final_values[0].unwrap();
            assert!(
                (fin - 3433.5).abs() < 1e-6,
                "{controller:?} {method:?}: {fin}"
            );
        }
    }
}

/// A curve past `MAX_CURVE_POINTS` is refused at the first point too many (a hostile file could
/// hold 100 000); exactly the limit loads.
#[test]
fn a_curve_past_the_point_limit_is_refused_at_the_extra_point() {
    use suspension_lab::model::MAX_CURVE_POINTS;
    let table = |n: usize| {
        let pts: Vec<String> = (0..n).map(|i| format!("[{i}, {i}]")).collect();
        format!("curve = [{}]", pts.join(", "))
    };
    let old = "curve = [[-0.05, -800], [0, 0], [0.05, 900], [0.1, 2500]]";
    let ok = LAWS.replace(old, &table(MAX_CURVE_POINTS));
    assert!(Model::parse(&ok, "big.toml").is_ok());
    let big = LAWS.replace(old, &table(MAX_CURVE_POINTS + 1));
    let e = Model::parse(&big, "big.toml").unwrap_err();
    assert_eq!(e.0.len(), 1, "{e}");
    let d = &e.0[0];
    assert!(
        d.message
            .contains("has 1001 points; a curve takes at most 1000"),
        "{d}"
    );
    // line 27 of LAWS, the column of "[1000, 1000]"
    let line = big.lines().nth(26).unwrap();
    assert_eq!(
        (d.line, d.col),
        (27, line.find("[1000, 1000]").unwrap() + 1)
    );
}
