//! The fuzzer (issue 20, item 5): random mutations of the built-in models, of a small lesson
//! pack and of road and controller specs, run through parse → check → simulate → bode →
//! modes and the terminal UI by the library (every case) and by the real binary (a sample).
//! Properties: nothing panics, and every failure is a message (a parse error names a line and
//! column inside the file). The seeds are fixed, so a failure is a case number that
//! reproduces: `FUZZ_CASE=N cargo test --test suite fuzz::` runs that one case of each test
//! and prints its text; `FUZZ_SCALE=K` runs K times the cases (new ones after the usual, for a
//! longer search; K = 8 passed too).
//!
//! Mutations (one to three a case): scale a number (keeping its sign, 1e-9 to 1e12); delete
//! a table, a key or an array element; replace a number by 0, a negative, NaN, ±inf, 1e300
//! or 1e-300; replace a value by one of the wrong type; swap two values; duplicate an array
//! element (duplicate ids); replace a name by an unknown one or by another name of the file;
//! empty a table; and text edits (delete, duplicate or cut a line, insert a quote or a
//! bracket) that the TOML structure cannot express. The counts (1200 models, 300 of them
//! again in the lab, 120 packs through `check`, 60 in the terminal UI, 24 models through the
//! binary, 300 specs) keep the module at 6–8 s under `cargo test` (debug build).
//!
//! What it found, each fixed with a test that fails without the fix:
//! - a model without `[outputs]` panicked in the modal exact solver (index out of bounds),
//!   in `check` and in `lab` (exit 101): `a_model_without_outputs_gets_one_output_per_dof`
//!   (with the fix reverted, `mutated_models_never_panic_in_the_library` fails in 3 of its
//!   1200 cases);
//! - a variant range of more than 2⁶⁴ steps overflowed `VariedParam::count` (pack case 24):
//!   `lesson::variant::tests::huge_ranges_saturate_instead_of_overflowing`.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;
use suspension_lab::experiment::{BodeSpec, Experiment, Kind, Outcome, Simulation};
use suspension_lab::model::Model;
use suspension_lab::road::RoadSpec;
use suspension_lab::solve::Method;
use toml::Value;

const BIN: &str = env!("CARGO_BIN_EXE_suspension-lab");

/// SplitMix64 (Steele, Lea and Flood 2014): a small deterministic generator, so the cases do
/// not depend on a crate's sampling algorithm across versions.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn pick<'a, T>(&mut self, v: &'a [T]) -> &'a T {
        &v[self.below(v.len())]
    }
}

/// One step of a path into a TOML document.
#[derive(Debug, Clone)]
enum Step {
    Key(String),
    Idx(usize),
}

/// Every node below `v` (not `v` itself), as paths.
fn nodes(v: &Value, prefix: &mut Vec<Step>, out: &mut Vec<Vec<Step>>) {
    match v {
        Value::Table(t) => {
            for (k, c) in t {
                prefix.push(Step::Key(k.clone()));
                out.push(prefix.clone());
                nodes(c, prefix, out);
                prefix.pop();
            }
        }
        Value::Array(a) => {
            for (i, c) in a.iter().enumerate() {
                prefix.push(Step::Idx(i));
                out.push(prefix.clone());
                nodes(c, prefix, out);
                prefix.pop();
            }
        }
        _ => {}
    }
}

fn get<'a>(v: &'a Value, path: &[Step]) -> Option<&'a Value> {
    let mut cur = v;
    for s in path {
        cur = match (s, cur) {
            (Step::Key(k), Value::Table(t)) => t.get(k)?,
            (Step::Idx(i), Value::Array(a)) => a.get(*i)?,
            _ => return None,
        };
    }
    Some(cur)
}

fn get_mut<'a>(v: &'a mut Value, path: &[Step]) -> Option<&'a mut Value> {
    let mut cur = v;
    for s in path {
        cur = match (s, cur) {
            (Step::Key(k), Value::Table(t)) => t.get_mut(k)?,
            (Step::Idx(i), Value::Array(a)) => a.get_mut(*i)?,
            _ => return None,
        };
    }
    Some(cur)
}

/// Removes the node at `path` (a key from its table, an element from its array).
fn remove(v: &mut Value, path: &[Step]) {
    let Some((last, parent)) = path.split_last() else {
        return;
    };
    match (last, get_mut(v, parent)) {
        (Step::Key(k), Some(Value::Table(t))) => {
            t.remove(k);
        }
        (Step::Idx(i), Some(Value::Array(a))) if *i < a.len() => {
            a.remove(*i);
        }
        _ => {}
    }
}

/// Every string in the document (ids, references, expressions), for "another name".
fn strings(v: &Value, out: &mut Vec<String>) {
    match v {
        Value::String(s) => out.push(s.clone()),
        Value::Table(t) => t.values().for_each(|c| strings(c, out)),
        Value::Array(a) => a.iter().for_each(|c| strings(c, out)),
        _ => {}
    }
}

const HOSTILE_NUMBERS: [f64; 10] = [
    0.0,
    -1.0,
    -1e6,
    1e300,
    -1e300,
    1e-300,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    1e15,
];

const HOSTILE_STRINGS: [&str; 10] = [
    "nope",
    "",
    "1/0",
    "ms * 1e308",
    "sqrt(-1)",
    "x(nope)",
    "ground",
    "body.nope",
    "-1",
    "((((1))))",
];

/// One structural mutation of `doc`; returns what it did (for the failure report).
fn mutate(doc: &mut Value, rng: &mut Rng) -> String {
    let mut all = Vec::new();
    nodes(doc, &mut Vec::new(), &mut all);
    if all.is_empty() {
        return "nothing to mutate".into();
    }
    let mut path = rng.pick(&all).clone();
    let mut names = Vec::new();
    strings(doc, &mut names);
    // weights (of 20): scale a number 5, hostile number 3, the others 1 or 2 each
    let what = match rng.below(20) {
        0..=4 => 9,
        5..=7 => 1,
        8..=9 => 0,
        10..=11 => 2,
        12..=13 => 3,
        14..=15 => 4,
        16..=17 => 5,
        18 => 6,
        _ => 7,
    };
    if what == 9 || what == 1 {
        // a number node where there is one
        let numeric: Vec<&Vec<Step>> = all
            .iter()
            .filter(|p| {
                get(doc, p).is_some_and(|v| matches!(v, Value::Integer(_) | Value::Float(_)))
            })
            .collect();
        if !numeric.is_empty() {
            path = rng.pick(&numeric).to_vec();
        }
    }
    let desc = format!("{path:?}");
    match what {
        9 => {
            // keep the sign, change the scale: valid models with extreme ratios
            let f = *rng.pick(&[1e-9, 1e-3, 0.1, 0.5, 2.0, 10.0, 1e3, 1e6, 1e12]);
            if let Some(v) = get_mut(doc, &path) {
                *v = match v {
                    Value::Integer(i) => Value::Float(*i as f64 * f),
                    Value::Float(x) => Value::Float(*x * f),
                    _ => Value::Float(f),
                };
            }
            format!("{desc} scaled by {f}")
        }
        0 => {
            remove(doc, &path);
            format!("delete {desc}")
        }
        1 => {
            let n = *rng.pick(&HOSTILE_NUMBERS);
            if let Some(v) = get_mut(doc, &path) {
                *v = match v {
                    // a number or an expression: the hostile number (integers stay integers
                    // where they fit, since a format_version or a cap is one)
                    Value::Integer(_) if n.fract() == 0.0 && n.abs() < 9e15 => {
                        Value::Integer(n as i64)
                    }
                    _ => Value::Float(n),
                };
            }
            format!("{desc} = {n}")
        }
        2 => {
            let wrong = match rng.below(5) {
                0 => Value::String("abc".into()),
                1 => Value::Boolean(true),
                2 => Value::Array(vec![]),
                3 => Value::Table(toml::Table::new()),
                _ => Value::Integer(7),
            };
            let text = format!("{wrong:?}");
            if let Some(v) = get_mut(doc, &path) {
                *v = wrong;
            }
            format!("{desc} = {text} (wrong type)")
        }
        3 => {
            let other = rng.pick(&all).clone();
            let a = get_mut(doc, &path).map(|v| v.clone());
            let b = get_mut(doc, &other).map(|v| v.clone());
            if let (Some(a), Some(b)) = (a, b) {
                // a node and its own descendant: the second write may miss; that is fine
                if let Some(v) = get_mut(doc, &path) {
                    *v = b;
                }
                if let Some(v) = get_mut(doc, &other) {
                    *v = a;
                }
            }
            format!("swap {desc} and {other:?}")
        }
        4 => {
            // duplicate an element of the nearest array above the node (duplicate ids)
            let cut = path.iter().rposition(|s| matches!(s, Step::Idx(_)));
            if let Some(i) = cut {
                let el = &path[..=i];
                if let (Some(copy), Some(Value::Array(a))) = (
                    get_mut(doc, el).map(|v| v.clone()),
                    get_mut(doc, &path[..i]),
                ) {
                    a.push(copy);
                }
            }
            format!("duplicate the element holding {desc}")
        }
        5 => {
            let s = if rng.below(2) == 0 || names.is_empty() {
                rng.pick(&HOSTILE_STRINGS).to_string()
            } else {
                rng.pick(&names).clone()
            };
            if let Some(v) = get_mut(doc, &path) {
                *v = Value::String(s.clone());
            }
            format!("{desc} = {s:?}")
        }
        6 => {
            // empty a table or array
            if let Some(v) = get_mut(doc, &path) {
                match v {
                    Value::Table(t) => t.clear(),
                    Value::Array(a) => a.clear(),
                    _ => *v = Value::String(String::new()),
                }
            }
            format!("empty {desc}")
        }
        _ => {
            // delete a whole top-level table or key
            let top: Vec<String> = doc
                .as_table()
                .map(|t| t.keys().cloned().collect())
                .unwrap_or_default();
            if top.is_empty() {
                return "no top-level key".into();
            }
            let k = rng.pick(&top).clone();
            remove(doc, &[Step::Key(k.clone())]);
            format!("delete top-level {k}")
        }
    }
}

/// A line-level edit TOML's structure cannot express (syntax errors, cut strings).
fn mutate_text(text: &str, rng: &mut Rng) -> (String, String) {
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    if lines.is_empty() {
        return (text.to_string(), "empty text".into());
    }
    let i = rng.below(lines.len());
    let desc = match rng.below(4) {
        0 => {
            lines.remove(i);
            format!("delete line {}", i + 1)
        }
        1 => {
            let l = lines[i].clone();
            lines.insert(i, l);
            format!("duplicate line {}", i + 1)
        }
        2 => {
            let l = &mut lines[i];
            let cut = l
                .char_indices()
                .nth(rng.below(l.chars().count().max(1)))
                .map_or(0, |c| c.0);
            l.truncate(cut);
            format!("cut line {} at byte {cut}", i + 1)
        }
        _ => {
            let l = &mut lines[i];
            let junk = *rng.pick(&["\"", "[", "]", "=", "{", "\u{fffd}", "\\", "#"]);
            let at = l
                .char_indices()
                .nth(rng.below(l.chars().count() + 1))
                .map_or(l.len(), |c| c.0);
            l.insert_str(at, junk);
            format!("insert {junk:?} in line {} at byte {at}", i + 1)
        }
    };
    (lines.join("\n") + "\n", desc)
}

fn manifest() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn builtin_models() -> Vec<(String, String)> {
    ["quarter-car", "half-car", "mpv-pitch-plane", "full-car"]
        .iter()
        .map(|id| {
            let p = manifest().join("models").join(format!("{id}.toml"));
            (id.to_string(), std::fs::read_to_string(p).unwrap())
        })
        .collect()
}

/// `FUZZ_CASE=N` runs one case (and prints its text).
fn only_case() -> Option<usize> {
    std::env::var("FUZZ_CASE").ok()?.parse().ok()
}

/// A mutated model: `(text, what was done)`, case `case` from `seed`.
fn mutated_model(base: &str, seed: u64, case: usize) -> (String, String) {
    let mut rng = Rng(seed ^ (case as u64).wrapping_mul(0x2545_F491_4F6C_DD1D));
    if rng.below(5) == 0 {
        return mutate_text(base, &mut rng);
    }
    let Ok(mut doc) = toml::from_str::<toml::Table>(base).map(Value::Table) else {
        return (base.to_string(), "unparsable base".into());
    };
    let k = *rng.pick(&[1, 1, 1, 2, 2, 3]);
    let descs: Vec<String> = (0..k).map(|_| mutate(&mut doc, &mut rng)).collect();
    let text = toml::to_string(&doc).unwrap_or_default();
    (text, descs.join("; "))
}

/// A parse error's position is inside the text (line ≤ lines + 1, col ≤ that line's length +
/// 1) and its message is not empty.
fn check_parse_error(text: &str, err: &suspension_lab::model::ModelError) -> Result<(), String> {
    if err.0.is_empty() {
        return Err("an error without a diagnostic".into());
    }
    let lines: Vec<&str> = text.split('\n').collect();
    for d in &err.0 {
        if d.message.trim().is_empty() {
            return Err(format!("an empty message at {}:{}", d.line, d.col));
        }
        if d.line == 0 || d.col == 0 || d.line > lines.len() + 1 {
            return Err(format!(
                "position {}:{} outside the file: {d}",
                d.line, d.col
            ));
        }
        let len = lines.get(d.line - 1).map_or(0, |l| l.chars().count());
        if d.col > len + 2 {
            return Err(format!(
                "column {} past the end of line {} ({len} characters): {d}",
                d.col, d.line
            ));
        }
    }
    Ok(())
}

/// simulate (exact and rk4, a road step), bode and modes of a model that parsed: every
/// failure must be a message.
fn run_all(model: Arc<Model>) -> Result<(), String> {
    let step = RoadSpec::parse("step:height=0.05,at=0.1").map_err(|e| e.to_string())?;
    let kinds = [
        Kind::Simulate(Simulation {
            roads: vec![step.clone()],
            dt: 2e-3,
            t_end: 0.4,
            ..Simulation::default()
        }),
        Kind::Simulate(Simulation {
            roads: vec![step],
            method: Method::Rk4,
            dt: 2e-3,
            t_end: 0.2,
            ..Simulation::default()
        }),
        Kind::Bode(BodeSpec {
            points: 40,
            ..BodeSpec::default()
        }),
        Kind::Modes,
    ];
    for kind in kinds {
        let name = match &kind {
            Kind::Simulate(_) => "simulate",
            Kind::Bode(_) => "bode",
            Kind::Modes => "modes",
        };
        match Experiment::new(model.clone(), kind).run() {
            Err(e) if e.to_string().trim().is_empty() => {
                return Err(format!("{name}: an error without a message: {e:?}"))
            }
            Err(_) => {}
            Ok(Outcome::Series(s)) => {
                if s.t.is_empty() {
                    return Err(format!("{name}: no samples"));
                }
            }
            Ok(_) => {}
        }
    }
    Ok(())
}

/// For cases `0..n` (or the one `FUZZ_CASE`): `make` writes the case (its text and what was
/// mutated), `check` runs it, panics caught; fails listing the first cases that panicked or
/// broke a property.
fn fuzz(
    n: usize,
    mut make: impl FnMut(usize) -> (String, String),
    mut check: impl FnMut(usize, &str) -> Result<(), String>,
) {
    let scale: usize = std::env::var("FUZZ_SCALE")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let cases: Vec<usize> = only_case().map_or((0..n * scale).collect(), |c| vec![c]);
    let mut bad = Vec::new();
    for case in cases {
        let (text, desc) = make(case);
        let r = catch_unwind(AssertUnwindSafe(|| check(case, &text)));
        let e = match r {
            Ok(Ok(())) => continue,
            Ok(Err(e)) => e,
            Err(p) => {
                let msg = p
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_default();
                format!("panicked: {msg}")
            }
        };
        if only_case().is_some() {
            eprintln!("{desc}\n{e}\n{text}");
        }
        bad.push((case, desc, e));
    }
    let report: Vec<String> = bad
        .iter()
        .take(8)
        .map(|(c, d, e)| format!("case {c} ({d}): {e}"))
        .collect();
    assert!(
        bad.is_empty(),
        "{} of the cases failed (FUZZ_CASE=N reruns one):\n{}",
        bad.len(),
        report.join("\n")
    );
}

const MODEL_SEED: u64 = 0x5EED_0020;

/// 1200 mutated models (300 of each built-in) through the library: parse, then simulate,
/// bode and modes.
#[test]
fn mutated_models_never_panic_in_the_library() {
    let bases = builtin_models();
    fuzz(
        1200,
        |case| {
            let (id, base) = &bases[case % bases.len()];
            let (text, desc) = mutated_model(base, MODEL_SEED, case);
            (text, format!("{id}: {desc}"))
        },
        |_, text| match Model::parse(text, "fuzz.toml") {
            Err(e) => check_parse_error(text, &e),
            Ok(m) => run_all(Arc::new(m)),
        },
    );
}

/// Mutated models that still parse, opened in the lab (what `lab MODEL` does at start, then
/// one frame).
#[test]
fn mutated_models_that_parse_open_in_the_lab() {
    use ratatui::backend::TestBackend;
    use ratatui::Terminal;
    use suspension_lab::tui::app::App;
    use suspension_lab::tui::theme::Theme;
    let bases = builtin_models();
    let mut opened = 0;
    fuzz(
        300,
        |case| {
            let (id, base) = &bases[case % bases.len()];
            let (text, desc) = mutated_model(base, MODEL_SEED ^ 0x1AB, case);
            (text, format!("{id}: {desc}"))
        },
        |_, text| match Model::parse(text, "lab-fuzz.toml") {
            Err(_) => Ok(()),
            Ok(m) => match App::lab(Arc::new(m), &[], Theme::default()) {
                Err(e) if e.to_string().trim().is_empty() => Err("an empty error".into()),
                Err(_) => Ok(()),
                Ok(app) => {
                    opened += 1;
                    Terminal::new(TestBackend::new(100, 32))
                        .and_then(|mut t| {
                            t.draw(|f| suspension_lab::tui::view::view(&app, f))
                                .map(|_| ())
                        })
                        .map_err(|e| e.to_string())
                }
            },
        },
    );
    if only_case().is_none() {
        assert!(opened > 50, "only {opened} of 300 mutated models opened: the mutations are too harsh to test the lab");
    }
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fuzz-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

const PACK_TOML: &str = r#"format_version = 1
id = "fuzz-pack"
version = "1"
title = "Fuzz pack"
lessons = ["lesson.md"]

[variants]
salt = "fuzz"
cap = 4
parameters = [{ name = "k", min = 15000, max = 17000, step = 1000 }]
"#;

const LESSON_FRONT: &str = r#"id = "fuzz"
title = "Fuzz"
model = "quarter-car"
"#;

const CHARTS: [&str; 3] = [
    r#"kind = "simulate"
title = "Step"
road = ["step:height=0.05,at=0.1"]
outputs = ["body"]
t_end = 0.3
sliders = ["c"]
"#,
    r#"kind = "bode"
title = "Road to body"
from = "road"
to = "body"
f_min = 0.3
f_max = 30
points = 40
"#,
    r#"id = "bounce"
prompt = "The body-bounce frequency?"
answer = "mode_freq(1)"
unit = "Hz"
tolerance = 0.02
"#,
];

/// A small pack over `model` (the model file's text, under `models/`) whose manifest, front
/// matter and directives are mutated.
fn mutated_pack(dir: &Path, model: &str, seed: u64, case: usize) -> String {
    let mut rng = Rng(seed ^ (case as u64).wrapping_mul(0x9E37_79B9));
    let mut descs = Vec::new();
    let mut toml_part = |text: &str, rng: &mut Rng, what: &str| -> String {
        if rng.below(3) != 0 {
            return text.to_string();
        }
        if rng.below(5) == 0 {
            let (t, d) = mutate_text(text, rng);
            descs.push(format!("{what}: {d}"));
            return t;
        }
        let Ok(mut doc) = toml::from_str::<toml::Table>(text).map(Value::Table) else {
            return text.to_string();
        };
        let d = mutate(&mut doc, rng);
        descs.push(format!("{what}: {d}"));
        toml::to_string(&doc).unwrap_or_default()
    };
    let pack = toml_part(PACK_TOML, &mut rng, "pack.toml");
    let front = toml_part(LESSON_FRONT, &mut rng, "front matter");
    let charts: Vec<String> = CHARTS
        .iter()
        .enumerate()
        .map(|(i, c)| toml_part(c, &mut rng, &format!("directive {i}")))
        .collect();
    let lesson = format!(
        "+++\n{front}+++\n\n# Fuzz\n\nThe body bounces at {{{{ mode_freq(1) }}}} Hz.\n\n```chart\n{}```\n\n```chart\n{}```\n\n```question\n{}```\n",
        charts[0], charts[1], charts[2]
    );
    std::fs::write(dir.join("pack.toml"), pack).unwrap();
    std::fs::write(dir.join("lesson.md"), lesson).unwrap();
    std::fs::create_dir_all(dir.join("models")).unwrap();
    std::fs::write(dir.join("models/quarter-car.toml"), model).unwrap();
    descs.join("; ")
}

/// 120 mutated packs (and every fifth with a mutated model) through `check` in the library:
/// no panic, and every diagnostic a message at a position.
#[test]
fn mutated_packs_never_panic_in_check() {
    let dir = scratch("packs");
    let base = builtin_models().remove(0).1;
    fuzz(
        120,
        |case| {
            let (model, mdesc) = if case % 5 == 0 {
                mutated_model(&base, MODEL_SEED ^ 0x9AC, case)
            } else {
                (base.clone(), String::new())
            };
            let desc = format!("{} {mdesc}", mutated_pack(&dir, &model, 0xFACC, case));
            let text = ["pack.toml", "lesson.md"]
                .map(|f| std::fs::read_to_string(dir.join(f)).unwrap_or_default())
                .join("\n----\n");
            (text, desc)
        },
        |_, _| {
            let report = suspension_lab::lesson::check::check_dir(&dir);
            report
                .diagnostics
                .iter()
                .find(|d| d.message.trim().is_empty() || d.line == 0)
                .map_or(Ok(()), |d| {
                    Err(format!("a diagnostic without message or line: {d:?}"))
                })
        },
    );
}

/// A sample of mutated models through the real binary: `show`, `modes`, `simulate`, `bode`;
/// exit 0 or 1 with an `error:` on stderr, never 101.
#[test]
fn mutated_models_through_the_binary() {
    let dir = scratch("bin");
    let bases = builtin_models();
    fuzz(
        24,
        |case| {
            let (id, base) = &bases[case % bases.len()];
            let (text, desc) = mutated_model(base, MODEL_SEED ^ 0xB1, case);
            (text, format!("{id}: {desc}"))
        },
        |case, text| {
            let path = dir.join(format!("m{case}.toml"));
            std::fs::write(&path, text).unwrap();
            let p = path.to_str().unwrap();
            let cmds: [&[&str]; 4] = [
                &["show", p],
                &["modes", p],
                &["simulate", p, "--t-end", "0.2", "--dt", "0.002", "--json"],
                &["bode", p, "--points", "20"],
            ];
            for args in cmds {
                let out = Command::new(BIN)
                    .args(args)
                    .env("SUSPENSION_LAB_PROGRESS", dir.join("progress.json"))
                    .output()
                    .unwrap();
                let code = out.status.code().unwrap_or(-1);
                let err = String::from_utf8_lossy(&out.stderr);
                if !(code == 0 || (code == 1 && err.contains("error"))) || err.contains("panicked")
                {
                    return Err(format!("{args:?}: exit {code}: {err}"));
                }
            }
            Ok(())
        },
    );
}

/// The class the fuzzer found first: a model without `[outputs]` gets one output per DOF
/// (its displacement), and simulate (exact, the modal path), bode, modes and `check` run on
/// it; before, the modal solver indexed an empty output row (exit 101).
#[test]
fn a_model_without_outputs_gets_one_output_per_dof() {
    for (id, base) in builtin_models() {
        let cut = base.find("\n[outputs]").unwrap();
        let text = &base[..cut];
        let m = Model::parse(text, "no-outputs.toml").unwrap();
        let names: Vec<&str> = m.outputs.iter().map(|o| o.name.as_str()).collect();
        assert_eq!(
            names,
            m.dofs.iter().map(String::as_str).collect::<Vec<_>>(),
            "{id}"
        );
        let model = Arc::new(m);
        // the default output of the first DOF equals the built-in's own "x(DOF)" output where
        // the built-in has one (the quarter car's body = "x(body)")
        let mut e = Experiment::new(
            model.clone(),
            Kind::Simulate(Simulation {
                roads: vec![RoadSpec::parse("step:height=0.05").unwrap()],
                t_end: 1.0,
                ..Simulation::default()
            }),
        );
        let Outcome::Series(s) = e.run().unwrap() else {
            panic!("a series")
        };
        assert_eq!(s.outputs.len(), model.dofs.len(), "{id}");
        if id == "quarter-car" {
            let full = Arc::new(Model::parse(&base, "q.toml").unwrap());
            let mut e2 = Experiment::new(full, e.kind.clone());
            let Outcome::Series(s2) = e2.run().unwrap() else {
                panic!("a series")
            };
            assert_eq!(s.output("body"), s2.output("body"));
            assert_eq!(s.output("wheel"), s2.output("wheel"));
        }
        run_all(model.clone()).unwrap();
        // what `lab MODEL` does at start (exit 101 before): open the lab and draw a frame
        let app = suspension_lab::tui::app::App::lab(
            model,
            &[],
            suspension_lab::tui::theme::Theme::default(),
        )
        .unwrap();
        let mut t = ratatui::Terminal::new(ratatui::backend::TestBackend::new(100, 32)).unwrap();
        t.draw(|f| suspension_lab::tui::view::view(&app, f))
            .unwrap();
    }
    // the binary: simulate (exact) and check on a pack using such a model
    let dir = scratch("no-outputs");
    let base = builtin_models().remove(0).1;
    let text = &base[..base.find("\n[outputs]").unwrap()];
    let path = dir.join("q.toml");
    std::fs::write(&path, text).unwrap();
    let out = Command::new(BIN)
        .args([
            "simulate",
            path.to_str().unwrap(),
            "--t-end",
            "0.5",
            "--json",
        ])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(
        v["outputs"].get("body").is_some() || v.to_string().contains("\"body\""),
        "{v}"
    );
    let pack = scratch("no-outputs-pack");
    mutated_pack(&pack, text, 0, usize::MAX); // case MAX: the generator may mutate; rewrite
    std::fs::write(pack.join("pack.toml"), PACK_TOML).unwrap();
    std::fs::write(
        pack.join("lesson.md"),
        format!(
            "+++\n{LESSON_FRONT}+++\n\n# Fuzz\n\n```chart\n{}```\n\n```chart\n{}```\n\n```question\n{}```\n",
            CHARTS[0], CHARTS[1], CHARTS[2]
        ),
    )
    .unwrap();
    let out = Command::new(BIN)
        .args(["check", pack.to_str().unwrap()])
        .output()
        .unwrap();
    let all = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(out.status.code(), Some(0), "{all}");
}

/// Road and controller specs as a command line or a lesson gives them, built from their own
/// keys with hostile values (zero, negative, NaN, inf, 1e300, text), through parse and a short
/// simulate of the quarter car (exact, rk45 and rk4): no panic, every failure a message.
#[test]
fn mutated_road_and_controller_specs_never_panic() {
    use suspension_lab::control::ControllerSpec;
    let model = Arc::new(Model::parse(&builtin_models().remove(0).1, "quarter-car.toml").unwrap());
    // a key gets a hostile value one time in four, else a plausible one
    let hostile = [
        "0", "-1", "1e300", "-1e300", "1e-300", "nan", "inf", "-inf", "abc", "", "1e9",
    ];
    let plausible = ["0.05", "20", "3", "1", "0.5", "100", "1000"];
    let value = |rng: &mut Rng| -> &'static str {
        if rng.below(4) == 0 {
            rng.pick::<&str>(&hostile)
        } else {
            rng.pick::<&str>(&plausible)
        }
    };
    let roads = [
        ("step", &["height", "at"][..]),
        ("bump", &["height", "length", "speed", "at"][..]),
        ("sine", &["amplitude", "freq", "at"][..]),
        ("chirp", &["amplitude", "f0", "f1", "duration"][..]),
        ("random", &["class", "speed", "seed"][..]),
    ];
    let controllers = [
        ("pid:output=travel", &["kp", "ki", "kd", "tf", "umax"][..]),
        (
            "lqr:weights=travel:1000;body_velocity:1000",
            &["r", "umax"][..],
        ),
    ];
    let mut ran = 0;
    fuzz(
        300,
        |case| {
            let mut rng = Rng(0x0AD5 ^ (case as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
            let (kind, keys) = rng.pick(&roads);
            let mut road: Vec<String> = Vec::new();
            for k in keys.iter() {
                if rng.below(6) != 0 {
                    let v = value(&mut rng);
                    road.push(format!("{k}={v}"));
                }
            }
            if kind == &"random" && rng.below(2) == 0 {
                road.retain(|k| !k.starts_with("class"));
                road.push(format!(
                    "class={}",
                    rng.pick(&["A", "C", "H", "Z", "c", ""])
                ));
            }
            let road = format!("{kind}:{}", road.join(","));
            let controller = (rng.below(3) == 0).then(|| {
                let (head, keys) = rng.pick(&controllers);
                let mut rest: Vec<String> = Vec::new();
                for k in keys.iter() {
                    if rng.below(6) != 0 {
                        let v = value(&mut rng);
                        rest.push(format!("{k}={v}"));
                    }
                }
                format!("{head},{}", rest.join(","))
            });
            let method = *rng.pick(&["exact", "rk45", "rk4"]);
            let text = format!(
                "{road}\n{}\n{method}",
                controller.clone().unwrap_or_default()
            );
            (text.clone(), text.replace('\n', " | "))
        },
        |_, text| {
            let mut lines = text.split('\n');
            let road = lines.next().unwrap_or_default();
            let controller = lines.next().unwrap_or_default();
            let method = match lines.next() {
                Some("rk45") => Method::Rk45,
                Some("rk4") => Method::Rk4,
                _ => Method::Exact,
            };
            let road = match RoadSpec::parse(road) {
                Ok(r) => r,
                Err(e) if e.to_string().trim().is_empty() => return Err("empty road error".into()),
                Err(_) => return Ok(()),
            };
            let controller = if controller.is_empty() {
                None
            } else {
                match ControllerSpec::parse(controller) {
                    Ok(c) => Some(c),
                    Err(e) if e.to_string().trim().is_empty() => {
                        return Err("empty controller error".into())
                    }
                    Err(_) => return Ok(()),
                }
            };
            let kind = Kind::Simulate(Simulation {
                roads: vec![road],
                method,
                dt: 2e-3,
                t_end: 0.3,
                controller,
                ..Simulation::default()
            });
            ran += 1;
            match Experiment::new(model.clone(), kind).run() {
                Err(e) if e.to_string().trim().is_empty() => Err(format!("empty error {e:?}")),
                _ => Ok(()),
            }
        },
    );
    if only_case().is_none() {
        assert!(
            ran > 60,
            "only {ran} of 300 specs parsed: the values are too harsh"
        );
        eprintln!("{ran} of 300 specs parsed and ran");
    }
}

/// Mutated packs opened as a student opens them (what can open opens) in the lab's terminal
/// UI: the home, then the lesson, its pages, its chart and question, a frame drawn after every
/// key.
#[test]
fn mutated_packs_open_in_the_terminal_ui() {
    use ratatui::backend::TestBackend;
    use ratatui::Terminal;
    use suspension_lab::lesson::Pack;
    use suspension_lab::progress::Progress;
    use suspension_lab::tui::app::App;
    use suspension_lab::tui::theme::Theme;
    use suspension_lab::tui::{handle_key, keys};
    let dir = scratch("tui-packs");
    let base = builtin_models().remove(0).1;
    let keys = keys::parse_keys("<Enter>n<Tab>w<Right>n<Left>0.5<Enter>nn<Esc>").unwrap();
    let mut questions = 0;
    fuzz(
        60,
        |case| {
            let (model, mdesc) = if case % 4 == 0 {
                mutated_model(&base, MODEL_SEED ^ 0x7E1, case)
            } else {
                (base.clone(), String::new())
            };
            let desc = format!("{} {mdesc}", mutated_pack(&dir, &model, 0x7E11, case));
            (String::new(), desc)
        },
        |_, _| {
            let (pack, _) = Pack::load_with_diagnostics(&dir);
            let mut app = App::home(Arc::new(pack), Progress::default(), None, Theme::default());
            let mut t = Terminal::new(TestBackend::new(100, 32)).map_err(|e| e.to_string())?;
            let mut asked = false;
            for k in &keys {
                handle_key(&mut app, *k);
                asked |= app.question().is_some();
                t.draw(|f| suspension_lab::tui::view::view(&app, f))
                    .map_err(|e| e.to_string())?;
            }
            questions += usize::from(asked);
            Ok(())
        },
    );
    if only_case().is_none() {
        // the keys reach the question page in the packs that still have it
        assert!(
            questions > 20,
            "the question was on screen in {questions} of 60 packs"
        );
    }
}
