//! Lesson packs (`docs/lesson-format.md`): `pack.toml` plus Markdown lessons with TOML front
//! matter and fenced directive blocks; validation with `FILE:LINE:COL` diagnostics
//! ([`check`]); student progress stored by lesson id and question id ([`progress`]).
//!
//! What a front end uses:
//! - [`Pack::builtin`] / [`Pack::load`] give a [`Pack`]: ordered [`Lesson`]s, each a list of
//!   [`Step`]s (pages), each a list of [`Block`]s: raw Markdown, or a [`Directive`].
//! - A chart, modes table or comparison is a [`ChartSpec`] (its controllers parsed when the
//!   directive is read): [`ChartSpec::scenario`] gives the typed [`Scenario`] the front ends
//!   run, and [`ChartSpec::experiments`] its ready [`Experiment`]s at given slider values (one
//!   per overlaid method or controller).
//! - A [`Question`] is graded with [`Question::grade`] against [`answer_value`].

pub mod answer;
pub mod check;
pub mod cost;
pub mod design;
mod diagnose;
mod directive;
pub mod inline;
mod open;
mod pack;
pub mod progress;
pub mod scan;
pub mod variant;

pub use answer::{answer_value, Grade};
pub use check::{check_dir, check_pack, Report};
pub use pack::{LoadError, PACK_FORMAT_VERSION};

use crate::catalog::Catalog;
use crate::control::ControllerSpec;
use crate::experiment::{BodeSpec, Experiment, Physics, Simulation};
use crate::expr::Expr;
use crate::model::Model;
use crate::solve::Method;
use std::path::PathBuf;
use std::sync::Arc;

/// The default pack, compiled into the binary: `(file name, text)`, `pack.toml` first, then the
/// lessons in the order of `pack.toml` (a test checks that the two lists agree).
pub const BUILTIN: &[(&str, &str)] = &[
    ("pack.toml", include_str!("../../lessons/pack.toml")),
    (
        "01-quarter-car.md",
        include_str!("../../lessons/01-quarter-car.md"),
    ),
    (
        "02-numerical-methods.md",
        include_str!("../../lessons/02-numerical-methods.md"),
    ),
    (
        "03-half-car-damping.md",
        include_str!("../../lessons/03-half-car-damping.md"),
    ),
    (
        "04-frequency-response.md",
        include_str!("../../lessons/04-frequency-response.md"),
    ),
    (
        "05-eigenmodes.md",
        include_str!("../../lessons/05-eigenmodes.md"),
    ),
    (
        "06-full-car.md",
        include_str!("../../lessons/06-full-car.md"),
    ),
    ("07-pid.md", include_str!("../../lessons/07-pid.md")),
    ("08-lqr.md", include_str!("../../lessons/08-lqr.md")),
    (
        "09-random-roads.md",
        include_str!("../../lessons/09-random-roads.md"),
    ),
    ("10-sources.md", include_str!("../../lessons/10-sources.md")),
    (
        "11-linear-limits.md",
        include_str!("../../lessons/11-linear-limits.md"),
    ),
    (
        "12-semi-active.md",
        include_str!("../../lessons/12-semi-active.md"),
    ),
];

/// The built-in pack's own models (`lessons/models/`, compiled in like the lessons; loading
/// the directory `lessons/` reads the same files from disk): `(file name, text)`.
pub const BUILTIN_MODELS: &[(&str, &str)] = &[
    (
        "models/quarter-car-limits.toml",
        include_str!("../../lessons/models/quarter-car-limits.toml"),
    ),
    (
        "models/quarter-car-sky-damper.toml",
        include_str!("../../lessons/models/quarter-car-sky-damper.toml"),
    ),
];

/// A lesson pack: the manifest, its lessons in order, and the models its lessons may use.
#[derive(Debug, Clone)]
pub struct Pack {
    pub format_version: i64,
    pub id: String,
    /// `pack.toml` `version` (the built-in pack: the program's version; else empty): progress
    /// records carry it.
    pub version: String,
    pub title: String,
    pub author: String,
    pub description: String,
    pub lessons: Vec<Lesson>,
    /// The built-in models plus the pack's own `models/` directory (which replace built-ins
    /// with the same id).
    pub catalog: Catalog,
    /// Where the pack was loaded from; `None` for the built-in pack.
    pub dir: Option<PathBuf>,
    /// Per-student variants (`[variants]` in `pack.toml`).
    pub variants: Option<variant::VariantSpec>,
    /// What is wrong with `pack.toml` when it is broken (the pack then holds the lessons
    /// found in its directory).
    pub manifest_error: Option<String>,
    /// Lessons listed that do not load, with their first error (the pack home lists them).
    pub unloaded: Vec<Unloaded>,
}

/// A lesson that does not load.
#[derive(Debug, Clone, PartialEq)]
pub struct Unloaded {
    /// As listed in `pack.toml`.
    pub file: String,
    /// Its first error, `line L:C: message` (or why its file cannot be read).
    pub error: String,
}

impl Pack {
    /// The name of a lesson's file as messages show it (`DIR/FILE`, or `lessons/FILE` for
    /// the built-in pack).
    pub fn file_name(&self, lesson: &Lesson) -> String {
        match &self.dir {
            Some(d) => d.join(&lesson.file).display().to_string(),
            None => format!("lessons/{}", lesson.file),
        }
    }

    /// A lesson by id.
    pub fn lesson(&self, id: &str) -> Option<&Lesson> {
        self.lessons.iter().find(|l| l.id == id)
    }

    /// The key of `student`'s progress record in this pack: its id and version, or, when
    /// `pack.toml` gave no id (it is broken), the directory's name marked with
    /// [`crate::progress::BROKEN_PACK_VERSION`].
    pub fn progress_key(&self, student: &str) -> crate::progress::Key {
        if self.id.is_empty() {
            let name = self
                .dir
                .as_ref()
                .and_then(|d| d.canonicalize().ok().or_else(|| Some(d.clone())))
                .and_then(|d| d.file_name().map(|n| n.to_string_lossy().into_owned()))
                .unwrap_or_else(|| "pack".into());
            return crate::progress::Key::new(student, &name, crate::progress::BROKEN_PACK_VERSION);
        }
        crate::progress::Key::new(student, &self.id, &self.version)
    }
}

/// One lesson file.
#[derive(Debug, Clone)]
pub struct Lesson {
    /// Unique in the pack; progress is stored by it.
    pub id: String,
    pub title: String,
    /// The default model of the directives (an id in the pack's catalog).
    pub model: Option<String>,
    pub objectives: Vec<String>,
    /// Estimated time, minutes.
    pub minutes: Option<u32>,
    /// File name relative to the pack (as listed in `pack.toml`).
    pub file: String,
    pub steps: Vec<Step>,
}

impl Lesson {
    /// Every question of the lesson, in order.
    pub fn questions(&self) -> impl Iterator<Item = &Question> {
        self.steps.iter().flat_map(|s| s.questions())
    }
}

/// One page of a lesson (the text between `---` lines).
#[derive(Debug, Clone)]
pub struct Step {
    /// The step's first heading, if any.
    pub title: Option<String>,
    /// Its Markdown holds a marker ([`inline::marker`]) where each computed number goes.
    pub blocks: Vec<Block>,
    /// The computed numbers (`{{ }}`) of its Markdown, by marker (computed by the front ends
    /// off the UI thread, and by `check`).
    pub numbers: Vec<inline::Number>,
}

impl Step {
    /// Its Markdown blocks with their computed numbers computed here, one after another
    /// (tools and tests; the lab computes them as jobs), `?` for one that fails.
    pub fn computed_markdown(&self) -> Vec<String> {
        let token = crate::cancel::Token::never();
        let values: Vec<String> = self
            .numbers
            .iter()
            .map(|n| n.compute(&token).unwrap_or_else(|_| "?".into()))
            .collect();
        self.blocks
            .iter()
            .filter_map(|b| match b {
                Block::Markdown(m) => Some(inline::fill(m, |i| {
                    values.get(i).cloned().unwrap_or_else(|| "?".into())
                })),
                _ => None,
            })
            .collect()
    }

    /// The questions of this step, in order.
    pub fn questions(&self) -> impl Iterator<Item = &Question> {
        self.blocks.iter().filter_map(|b| match b {
            Block::Directive(Directive {
                kind: DirectiveKind::Question(q),
                ..
            }) => Some(q),
            _ => None,
        })
    }
}

/// A piece of a step.
// Built once per load and never moved in a hot loop, so the size difference does not matter.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum Block {
    /// Raw Markdown (ordinary code fences included); the front end renders it.
    Markdown(String),
    Directive(Directive),
}

/// A fenced directive block.
#[derive(Debug, Clone)]
pub struct Directive {
    /// 1-based line of the opening fence in the lesson file.
    pub line: usize,
    pub kind: DirectiveKind,
}

/// What a directive shows.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum DirectiveKind {
    /// ```` ```chart ```` (or ```` ```bode ````): a live time or frequency response.
    Chart(ChartSpec),
    /// ```` ```equations ````: the derived equations of motion.
    Equations(EquationsSpec),
    /// ```` ```matrix ````: named matrices with row and column names.
    Matrix(MatrixSpec),
    /// ```` ```modes ````: natural frequencies, damping ratios, mode shapes
    /// (a [`ChartSpec`] of kind [`ChartKind::Modes`]).
    Modes(ChartSpec),
    /// ```` ```compare ````: passive against controllers on one road, as a metrics table
    /// (a simulate [`ChartSpec`]: the first experiment is the passive car).
    Compare(ChartSpec),
    /// ```` ```question ````.
    Question(Question),
}

/// What a chart computes (the core's [`Compute`]).
pub use crate::scenario::Compute as ChartKind;
use crate::scenario::{Scenario, ScenarioError};
pub use crate::scenario::{Slider, SliderTarget};

/// Everything needed to build the experiments of a chart, modes table, comparison or a
/// question's context.
#[derive(Debug, Clone)]
pub struct ChartSpec {
    pub kind: ChartKind,
    /// The title given, or one derived from the model and kind.
    pub title: String,
    pub model: Arc<Model>,
    /// Parameter overrides of the directive (`set = { c = 500 }`), applied before sliders.
    pub set: Vec<(String, f64)>,
    /// The time response (roads, initial state, outputs, dt, t_end); its `method` is the first
    /// of `methods` and its `controller` is unset (see `controllers`).
    pub simulation: Simulation,
    /// Methods to overlay (at least one).
    pub methods: Vec<Method>,
    /// Controllers, parsed once when the directive is read (each keeps its text as written,
    /// `"pid:output=travel,kd=1400"`), overlaid with the passive car.
    pub controllers: Vec<ControllerSpec>,
    /// The frequency response of a bode chart (and of a question's `bode_peak_*`).
    pub bode: BodeSpec,
    pub sliders: Vec<Slider>,
    /// The physics of its time responses (`physics = "linear" | "nonlinear" | "both"`): one,
    /// or linear then nonlinear overlaid; `simulation.physics` is the first.
    pub physics: Vec<Physics>,
}

impl ChartSpec {
    /// A free response of `model` at its defaults (no road, no overrides): the experiment of
    /// computed values on a page without a directive.
    pub fn of_model(model: Arc<Model>) -> ChartSpec {
        ChartSpec {
            kind: ChartKind::Simulate,
            title: model.title.clone(),
            model,
            set: Vec::new(),
            simulation: Simulation::default(),
            methods: vec![Method::Exact],
            controllers: Vec::new(),
            bode: BodeSpec::default(),
            sliders: Vec::new(),
            physics: vec![Physics::Linear],
        }
    }
}

impl ChartSpec {
    /// The starting value of each slider.
    pub fn default_values(&self) -> Vec<f64> {
        self.sliders.iter().map(|s| s.value).collect()
    }

    /// The typed scenario of this chart: `set` applied, slider parameters resolved.
    pub fn scenario(&self) -> Result<Scenario, ScenarioError> {
        let params = self.model.params_with(&self.set)?;
        Scenario::new(
            self.kind,
            self.title.clone(),
            self.model.clone(),
            params,
            self.simulation.clone(),
            self.methods.clone(),
            self.controllers.clone(),
            self.bode.clone(),
            self.sliders.clone(),
        )
        .map(|s| s.with_physics(self.physics.clone()))
    }

    /// The experiments of [`ChartSpec::scenario`] at the given slider values (aligned with
    /// `sliders`; missing values take the slider's default), each with a legend label (see
    /// [`Scenario::experiments`]).
    pub fn experiments(&self, values: &[f64]) -> Result<Vec<(String, Experiment)>, ScenarioError> {
        Ok(self.scenario()?.with_values(values)?.experiments())
    }
}

/// The equations of motion of a model.
#[derive(Debug, Clone)]
pub struct EquationsSpec {
    pub model: Arc<Model>,
    pub set: Vec<(String, f64)>,
    /// Show the equations with parameter names.
    pub symbolic: bool,
    /// Show them with numbers.
    pub numeric: bool,
}

/// Matrices to show.
#[derive(Debug, Clone)]
pub struct MatrixSpec {
    pub model: Arc<Model>,
    pub set: Vec<(String, f64)>,
    /// Names from [`MATRIX_NAMES`], in the order given.
    pub show: Vec<String>,
}

/// The matrices a `matrix` directive may show: M, C, K (mechanics), K_r, C_r, B_u (inputs of
/// the mechanics), A, B, C_out, D (state space).
pub const MATRIX_NAMES: &[&str] = &["M", "C", "K", "K_r", "C_r", "B_u", "A", "B", "C_out", "D"];

/// How close an answer must be.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Tolerance {
    /// |input − answer| ≤ tol·|answer|.
    Relative(f64),
    /// |input − answer| ≤ tol, in the answer's unit.
    Absolute(f64),
}

/// The default relative tolerance of a question.
pub const DEFAULT_TOLERANCE: f64 = 0.02;

/// A question with a numeric answer.
#[derive(Debug, Clone)]
pub struct Question {
    /// Unique within the lesson; progress is stored by (lesson id, question id).
    pub id: String,
    pub prompt: String,
    /// The answer as written (a number or an expression).
    pub answer_text: String,
    pub answer: Expr,
    pub tolerance: Tolerance,
    pub unit: String,
    pub hints: Vec<String>,
    pub explanation: String,
    /// The model, overrides and experiment (road, t_end, from/to, ...) the answer is
    /// evaluated on.
    pub context: ChartSpec,
    /// 1-based line of the `answer` key in the lesson file (for messages).
    pub answer_line: usize,
    /// What the question hides on its page until it is answered or revealed (`hides`):
    /// names from [`HIDEABLE`] or a matrix name (`"K"`).
    pub hides: Vec<String>,
    /// A design challenge (`design`, `reference`): the answer is the student's gains.
    pub design: Option<design::Design>,
    /// The computed numbers (`{{ }}`) of its prompt, hints and explanation, by marker.
    pub numbers: Vec<inline::Number>,
}

/// What a question's `hides` may name besides a matrix of its page's `matrix` directives:
/// the modes tables, the Bode peaks line, the metrics under a time chart, the comparison
/// table, every matrix, the equations.
pub const HIDEABLE: &[&str] = &[
    "modes",
    "peaks",
    "metrics",
    "compare",
    "matrix",
    "equations",
];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::Kind;

    #[test]
    fn controller_keys_are_read_as_written_and_set_by_key() {
        let mut c = ControllerSpec::parse("pid:output=travel,kp=0,kd=1400").expect("parses");
        assert_eq!((c.written("kd"), c.written("ki")), (Some("1400"), None));
        c.set_gain("kd", 2000.0).expect("kd");
        assert_eq!(c.text, "pid:output=travel,kp=0,kd=2000");
        assert_eq!(c.gain("kd"), Some(2000.0));
        c.set_gain("ki", 5.0).expect("ki");
        assert_eq!(c.text, "pid:output=travel,kp=0,kd=2000,ki=5");
    }

    #[test]
    fn controllers_of_one_kind_are_numbered() {
        let mut s = spec();
        s.controllers = [
            "pid:output=travel,kd=1400",
            "lqr:weights=travel:1000,r=0.03",
            "pid:output=body,kd=100",
        ]
        .iter()
        .map(|c| ControllerSpec::parse(c).expect("parses"))
        .collect();
        let runs = s.experiments(&[]).expect("builds");
        let labels: Vec<&str> = runs.iter().map(|r| r.0.as_str()).collect();
        assert_eq!(labels, ["passive", "pid 1", "lqr", "pid 2"]);
    }

    fn spec() -> ChartSpec {
        let model = crate::catalog::Catalog::builtin()
            .ok()
            .and_then(|c| c.get("quarter-car"))
            .expect("built-in model");
        ChartSpec {
            kind: ChartKind::Simulate,
            title: "t".into(),
            model,
            set: vec![("c".into(), 500.0)],
            simulation: Simulation {
                t_end: 0.1,
                ..Simulation::default()
            },
            methods: vec![Method::Euler, Method::Exact],
            controllers: Vec::new(),
            bode: BodeSpec::default(),
            sliders: vec![
                Slider {
                    target: SliderTarget::Param("k".into()),
                    label: "k".into(),
                    unit: "N/m".into(),
                    min: 5000.0,
                    max: 60000.0,
                    step: 500.0,
                    value: 16812.0,
                },
                Slider {
                    target: SliderTarget::Dt,
                    label: "dt".into(),
                    unit: "s".into(),
                    min: 1e-4,
                    max: 1e-2,
                    step: 1e-4,
                    value: 1e-3,
                },
            ],
            physics: vec![Physics::Linear],
        }
    }

    #[test]
    fn sliders_reach_the_experiments() {
        let s = spec();
        let runs = s.experiments(&[20000.0, 0.002]).expect("builds");
        assert_eq!(
            runs.iter().map(|r| r.0.as_str()).collect::<Vec<_>>(),
            ["euler", "exact"]
        );
        let e = &runs[1].1;
        let k = e.model.param_index("k").expect("k");
        let c = e.model.param_index("c").expect("c");
        assert_eq!(
            (e.params[k], e.params[c]),
            (20000.0, 500.0),
            "slider and `set` both applied"
        );
        let Kind::Simulate(sim) = &e.kind else {
            panic!("simulate")
        };
        assert_eq!((sim.dt, sim.method), (0.002, Method::Exact));
        // missing values take the defaults
        let runs = s.experiments(&[]).expect("builds");
        assert_eq!(runs[0].1.params[k], 16812.0);
    }

    #[test]
    fn grading_uses_the_tolerance() {
        let mut q = Question {
            id: "q".into(),
            prompt: String::new(),
            answer_text: "1".into(),
            answer: Expr::Num(1.0),
            tolerance: Tolerance::Relative(0.02),
            unit: String::new(),
            hints: Vec::new(),
            explanation: String::new(),
            context: spec(),
            answer_line: 1,
            hides: Vec::new(),
            design: None,
            numbers: Vec::new(),
        };
        assert_eq!(q.grade(1.019, 1.0), Grade::Correct);
        assert_eq!(q.grade(1.03, 1.0), Grade::TooHigh);
        assert_eq!(q.grade(-1.0, -1.1), Grade::TooHigh);
        assert_eq!(q.grade(f64::NAN, 1.0), Grade::TooLow);
        q.tolerance = Tolerance::Absolute(0.5);
        assert_eq!(q.grade(0.6, 0.0), Grade::TooHigh);
        assert_eq!(q.grade(-0.4, 0.0), Grade::Correct);
        assert_eq!(q.answer_value(), Ok(1.0));
    }
}
