//! The default pack: the embedded file list, a clean `check`, every computed answer
//! (snapshotted, so a model change that moves an answer is seen), and the parsed structure.

use suspension_lab::lesson::{self, Block, DirectiveKind, Pack, BUILTIN};

#[test]
fn embedded_files_equal_the_pack_toml_list() {
    let (name, text) = BUILTIN[0];
    assert_eq!(name, "pack.toml");
    let v: toml::Table = toml::from_str(text).expect("built-in pack.toml parses");
    let listed: Vec<&str> = v["lessons"]
        .as_array()
        .expect("lessons array")
        .iter()
        .filter_map(|x| x.as_str())
        .collect();
    let embedded: Vec<&str> = BUILTIN[1..].iter().map(|(n, _)| *n).collect();
    assert_eq!(listed, embedded);
}

/// The built-in pack's compiled-in models are the files of lessons/models/ (loading the
/// directory `lessons/` reads those), each of which parses.
#[test]
fn embedded_models_equal_the_models_directory() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("lessons/models");
    let mut on_disk: Vec<String> = std::fs::read_dir(&dir)
        .expect("lessons/models")
        .filter_map(|e| e.ok())
        .map(|e| format!("models/{}", e.file_name().to_string_lossy()))
        .filter(|n| n.ends_with(".toml"))
        .collect();
    on_disk.sort();
    let mut embedded: Vec<String> = lesson::BUILTIN_MODELS
        .iter()
        .map(|(n, _)| n.to_string())
        .collect();
    embedded.sort();
    assert_eq!(on_disk, embedded);
    for (name, text) in lesson::BUILTIN_MODELS {
        let disk = std::fs::read_to_string(dir.join(name.trim_start_matches("models/")))
            .expect("model file");
        assert_eq!(&disk, text, "{name}");
    }
}

#[test]
fn default_pack_passes_check() {
    let report = lesson::check::check_builtin();
    assert_eq!(report.lessons, 12, "{:#?}", report.diagnostics);
    let errors: Vec<String> = report
        .diagnostics
        .iter()
        .filter(|d| !d.warning)
        .map(|d| d.to_string())
        .collect();
    assert!(
        errors.is_empty(),
        "check found errors in the default pack:\n{}",
        errors.join("\n")
    );
}

#[test]
fn default_pack_answers() {
    let (pack, _) = Pack::builtin_with_diagnostics();
    let mut lines = Vec::new();
    for l in &pack.lessons {
        for q in l.questions() {
            let v = match q.answer_value() {
                Ok(v) => suspension_lab::fmt_sig(v, 4),
                Err(e) => format!("error: {e}"),
            };
            lines.push(
                format!("{}/{} = {} {}", l.id, q.id, v, q.unit)
                    .trim_end()
                    .to_string(),
            );
        }
    }
    insta::assert_snapshot!("default_pack_answers", lines.join("\n"));
}

#[test]
fn default_pack_structure() {
    let (pack, _) = Pack::builtin_with_diagnostics();
    let mut s = format!(
        "{} ({}), format_version {}\n",
        pack.title, pack.id, pack.format_version
    );
    for l in &pack.lessons {
        s.push_str(&format!(
            "{} [{}] {} ({} steps)\n",
            l.id,
            l.file,
            l.title,
            l.steps.len()
        ));
        for (i, st) in l.steps.iter().enumerate() {
            let kinds: Vec<String> = st
                .blocks
                .iter()
                .filter_map(|b| match b {
                    Block::Markdown(_) => None,
                    Block::Directive(d) => Some(format!(
                        "{}@{}",
                        match &d.kind {
                            DirectiveKind::Chart(c) => format!(
                                "chart({}x{}s)",
                                c.experiments(&c.default_values()).map_or(0, |e| e.len()),
                                c.sliders.len()
                            ),
                            DirectiveKind::Equations(_) => "equations".into(),
                            DirectiveKind::Matrix(m) => format!("matrix({})", m.show.join(",")),
                            DirectiveKind::Modes(c) => format!("modes({}s)", c.sliders.len()),
                            DirectiveKind::Compare(c) =>
                                format!("compare({})", c.controllers.len()),
                            DirectiveKind::Question(q) => format!("question:{}", q.id),
                        },
                        d.line
                    )),
                })
                .collect();
            s.push_str(&format!(
                "  {}. {} {}\n",
                i + 1,
                st.title.as_deref().unwrap_or("(untitled)"),
                kinds.join(" ")
            ));
        }
    }
    insta::assert_snapshot!("default_pack_structure", s);
}

#[test]
fn example_pack_adds_a_model_and_lessons_without_rust() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/pack");
    let report = lesson::check_dir(&dir);
    assert_eq!(report.errors(), 0, "{:#?}", report.diagnostics);
    let pack = Pack::load_strict(&dir).expect("example pack loads without errors");
    assert!(
        pack.catalog.get("one-dof").is_some(),
        "the pack's own model is in its catalog"
    );
    assert_eq!(pack.lessons.len(), 2);
}

/// `static_value(OUTPUT)` is the DC value for the road at t_end, `at_t_end(OUTPUT)` the last
/// sample, and `final(OUTPUT)` an alias of `static_value`. Half car, c = 500, unit step on the
/// front input, t_end = 2 s: static 1 (the body follows the road), front_body(2 s) =
/// 1.0876300408904456 (tests/reference/values.md "Half car: step response", SciPy). On a sine
/// road there is no static value.
#[test]
fn static_value_at_t_end_and_final_alias() {
    let dir = std::env::temp_dir().join(format!("suspension-lab-answers-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    std::fs::write(
        dir.join("pack.toml"),
        "format_version = 1\nid = \"answers\"\ntitle = \"Answers\"\nlessons = [\"01-a.md\"]\n",
    )
    .expect("write");
    let q = |id: &str, answer: &str, road: &str| {
        format!(
            "```question\nid = \"{id}\"\nprompt = \"?\"\nanswer = \"{answer}\"\nset = {{ c = 500 }}\nroad = [\"{road}\"]\nt_end = 2\ntolerance = 0.01\n```\n\n"
        )
    };
    let step = "front=step:height=1";
    let mut md =
        String::from("+++\nid = \"a\"\ntitle = \"A\"\nmodel = \"half-car\"\n+++\n\n# A\n\n");
    md += &q("static", "static_value(front_body)", step);
    md += &q("end", "at_t_end(front_body)", step);
    md += &q("final", "final(front_body)", step);
    md += &q(
        "sine",
        "static_value(front_body)",
        "front=sine:amplitude=0.01,freq=1",
    );
    std::fs::write(dir.join("01-a.md"), md).expect("write");
    let pack = Pack::load(&dir).expect("pack loads");
    let _ = std::fs::remove_dir_all(&dir);
    let qs: Vec<_> = pack.lessons[0].questions().collect();
    let v = |i: usize| qs[i].answer_value();
    assert!((v(0).expect("static") - 1.0).abs() < 1e-12);
    assert!((v(1).expect("at_t_end") - 1.0876300408904456).abs() < 1e-10);
    assert_eq!(v(2), v(0), "final() is static_value()");
    let e = v(3).expect_err("no static value on a sine road");
    assert!(e.contains("at_t_end"), "{e}");
}

/// Issue 8, item 9: one name for one quantity. `natural_freq(n)` is f_n = |λ|/2π and
/// `damped_freq(n)` is f_d = Im λ/2π of the n-th damped mode (before, `damped_freq` returned
/// |λ|/2π). References: tests/reference/values.md "Quarter car: modes" (numpy eigenvalues of
/// A = [[0, I], [−M⁻¹K, −M⁻¹C]]): λ₁ = −1.4692815433925595 + 7.199245500062578j,
/// λ₂ = −8.588189720975246 + 57.67686086429847j; "Full car: modes": the second damped mode is
/// the real eigenvalue −16.653396672577863 (f_n = 2.650470399710889 Hz, f_d = 0).
#[test]
fn answer_functions_name_natural_and_damped_frequencies() {
    let dir = std::env::temp_dir().join(format!("suspension-lab-names-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(
        dir.join("pack.toml"),
        "format_version = 1\nid = \"names\"\ntitle = \"Names\"\nlessons = [\"a.md\", \"b.md\"]\n",
    )
    .unwrap();
    let q = |id: &str, answer: &str| {
        format!("```question\nid = \"{id}\"\nprompt = \"?\"\nanswer = \"{answer}\"\n```\n\n")
    };
    let mut a =
        String::from("+++\nid = \"a\"\ntitle = \"A\"\nmodel = \"quarter-car\"\n+++\n\n# A\n\n");
    for (id, e) in [
        ("fn1", "natural_freq(1)"),
        ("fd1", "damped_freq(1)"),
        ("fn2", "natural_freq(2)"),
        ("fd2", "damped_freq(2)"),
    ] {
        a.push_str(&q(id, e));
    }
    std::fs::write(dir.join("a.md"), a).unwrap();
    let mut b =
        String::from("+++\nid = \"b\"\ntitle = \"B\"\nmodel = \"full-car\"\n+++\n\n# B\n\n");
    for (id, e) in [
        ("fn2", "natural_freq(2)"),
        ("fd2", "damped_freq(2)"),
        ("z2", "damping_ratio(2)"),
    ] {
        b.push_str(&q(id, e));
    }
    std::fs::write(dir.join("b.md"), b).unwrap();
    let pack = Pack::load_strict(&dir).expect("the pack loads");
    let _ = std::fs::remove_dir_all(&dir);
    let value = |lesson: usize, id: &str| {
        pack.lessons[lesson]
            .questions()
            .find(|q| q.id == id)
            .expect("question")
            .answer_value()
            .expect("answer")
    };
    let tau = std::f64::consts::TAU;
    let close = |got: f64, want: f64, what: &str| {
        assert!(
            (got - want).abs() <= 1e-9 * want.abs().max(1e-300),
            "{what}: {got} vs {want}"
        )
    };
    let (l1, l2) = (
        (-1.4692815433925595f64, 7.199245500062578f64),
        (-8.588189720975246f64, 57.67686086429847f64),
    );
    close(value(0, "fn1"), l1.0.hypot(l1.1) / tau, "natural_freq(1)");
    close(value(0, "fd1"), l1.1 / tau, "damped_freq(1)");
    close(value(0, "fn2"), l2.0.hypot(l2.1) / tau, "natural_freq(2)");
    close(value(0, "fd2"), l2.1 / tau, "damped_freq(2)");
    close(
        value(1, "fn2"),
        2.650470399710889,
        "full car natural_freq(2)",
    );
    assert_eq!(
        value(1, "fd2"),
        0.0,
        "a real eigenvalue has no damped frequency"
    );
    assert_eq!(
        value(1, "z2"),
        1.0,
        "ζ = 1 for a real eigenvalue, as MATLAB's damp"
    );
}
