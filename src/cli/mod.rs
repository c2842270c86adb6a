//! The command line: clap subcommands over the core; output as a readable table and text plot,
//! `--json` (one object on stdout) or `--csv` (header row, then data). Errors go to stderr
//! with a non-zero exit code.

mod bench;
mod bode;
mod check;
mod compare;
mod grades;
mod lqr;
mod models;
mod modes;
mod pack;
mod progress;
mod serve;
mod show;
mod simulate;

pub use bench::bench;
pub use check::run_check;
use progress::run_progress;
pub use show::show_text;
pub use simulate::simulation;

use crate::catalog::Catalog;
use crate::control::{self, ControllerSpec};
use crate::experiment::{BodeSpec, Experiment, Kind, Outcome, Simulation};
use crate::mechanics;
use crate::model::Model;
use crate::report::{self, num};
use crate::road::RoadSpec;
use crate::solve::Method;
use clap::{Args, Parser, Subcommand};
use serde_json::{json, Map, Value};
use std::io::Write;
use std::path::PathBuf;
use std::sync::Arc;

#[derive(Parser, Debug)]
#[command(
    name = "suspension-lab",
    version,
    about = "A terminal teaching lab for vehicle suspension dynamics",
    long_about = "A terminal teaching lab for vehicle suspension dynamics.\n\nWithout a subcommand it opens the lessons in the terminal UI. The subcommands compute the same things for scripts: `suspension-lab modes quarter-car --json`."
)]
pub struct Cli {
    /// Load an instructor's lesson pack from DIR instead of the built-in one.
    #[arg(long, global = true, value_name = "DIR")]
    pub pack: Option<PathBuf>,
    /// Where a student's progress is kept (default: the platform data directory, or
    /// $SUSPENSION_LAB_PROGRESS).
    #[arg(long, global = true, value_name = "FILE")]
    pub progress: Option<PathBuf>,
    /// Whose progress (default: the login name). Local progress files are formative; the
    /// classroom server's store is the trusted record.
    #[arg(long, global = true, value_name = "ID")]
    pub student: Option<String>,
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// Options shared by the model commands.
#[derive(Args, Debug, Clone, Default)]
pub struct Common {
    /// Override a parameter, exactly what a slider does (repeatable), e.g. --set c=3000.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// Print one JSON object on stdout.
    #[arg(long, conflicts_with = "csv")]
    pub json: bool,
    /// Print CSV: a header row, then data.
    #[arg(long)]
    pub csv: bool,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// List the models (id, title, DOFs, source).
    #[command(after_help = "Example: suspension-lab models --json")]
    Models {
        #[arg(long)]
        json: bool,
    },
    /// Derived equations of motion and the matrices M, C, K, A, B, C, D.
    #[command(after_help = "Example: suspension-lab show half-car --set c=3000")]
    Show {
        /// Model id or path to a .toml model file.
        model: String,
        #[command(flatten)]
        common: Common,
    },
    /// Natural frequencies, damping ratios and mode shapes.
    #[command(after_help = "Example: suspension-lab modes quarter-car --json")]
    Modes {
        model: String,
        #[command(flatten)]
        common: Common,
    },
    /// Time response to road inputs (and a controller).
    #[command(after_help = SIMULATE_HELP)]
    Simulate {
        model: String,
        #[command(flatten)]
        common: Common,
        #[command(flatten)]
        sim: SimArgs,
    },
    /// Frequency response (Bode magnitude and phase) from one input to one output.
    #[command(
        after_help = "Examples:\n  suspension-lab bode quarter-car --from road --to body\n  suspension-lab bode half-car --from front --to front_body --f-min 0.5 --f-max 30 --json"
    )]
    Bode {
        model: String,
        #[command(flatten)]
        common: Common,
        /// Input (a road input or an actuator); default: the first.
        #[arg(long)]
        from: Option<String>,
        /// Output; default: the first.
        #[arg(long)]
        to: Option<String>,
        /// Lowest frequency, Hz.
        #[arg(long, default_value_t = 0.1)]
        f_min: f64,
        /// Highest frequency, Hz.
        #[arg(long, default_value_t = 100.0)]
        f_max: f64,
        /// Number of log-spaced frequencies.
        #[arg(long, default_value_t = 400)]
        points: usize,
    },
    /// The terminal sandbox: one model, every parameter a slider, live charts and modes.
    #[command(
        after_help = "Example: suspension-lab lab quarter-car --set c=2000\nPress ? in the lab for the keys."
    )]
    Lab {
        /// Model id or path to a .toml model file.
        model: String,
        /// Start with a parameter changed (repeatable), e.g. --set c=3000.
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
    },
    /// Validate a lesson pack: every problem as FILE:LINE:COL: message; exit 1 on errors.
    #[command(
        after_help = "Checks pack.toml and every lesson (TOML, unknown keys, ids, models, parameters, outputs,\nroads, sliders), runs every chart once at its default slider values and evaluates every\nquestion's answer. Given a model file, checks the model (its errors, and its warnings: a\nscalar k or c more than 1 % from its nonlinear law). Warnings do not fail the check.\nExamples:\n  suspension-lab check lessons\n  suspension-lab check models/quarter-car.toml"
    )]
    Check {
        /// The pack directory (holding pack.toml), or a model file (.toml).
        dir: PathBuf,
        /// List every question with its computed answer, tolerance and unit (for each
        /// variant checked), to read them all before class.
        #[arg(long)]
        answers: bool,
    },
    /// A student's progress: lesson, step, questions right, done (--json for instructors).
    #[command(
        after_help = "Examples:\n  suspension-lab progress\n  suspension-lab progress --json > alice.json\n  suspension-lab progress --csv > alice.csv\n  suspension-lab progress reset quarter-car"
    )]
    Progress {
        /// Print the progress file as one JSON object.
        #[arg(long, conflicts_with = "csv")]
        json: bool,
        /// Print the table as CSV: lesson, step, steps, right, questions, revealed, done.
        #[arg(long)]
        csv: bool,
        #[command(subcommand)]
        action: Option<ProgressAction>,
    },
    /// The SSH classroom: each student of a roster gets their own lab over SSH.
    #[command(after_help = serve::HELP)]
    Serve(serve::ServeArgs),
    /// The gradebook: many students' progress as one table (student, pack, lesson, question,
    /// correct, attempts, hints, revealed, first_correct_at, ...).
    #[command(
        after_help = "Credit is computed from each log: an answer after a reveal earns nothing (correct_after_reveal).\nWith --pack DIR (or the built-in pack) every question of that pack gets a row for every student.\nExamples:\n  suspension-lab grades submissions/ --csv > grades.csv\n  suspension-lab grades submissions/ --summary"
    )]
    Grades {
        /// Progress files, or directories searched for *.json progress files.
        #[arg(value_name = "FILE_OR_DIR")]
        inputs: Vec<PathBuf>,
        /// Print CSV: a header row, then data.
        #[arg(long, conflicts_with = "json")]
        csv: bool,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
        /// The per-question class summary (% right, median attempts, % revealed) instead.
        #[arg(long)]
        summary: bool,
        /// The classroom server's data directory: grade its SQLite database.
        #[arg(long, value_name = "DIR", conflicts_with = "database")]
        data: Option<PathBuf>,
        /// The classroom server's database (postgres://... or a SQLite file).
        #[arg(long, value_name = "URL")]
        database: Option<String>,
    },
    /// Instructor packs: `pack new DIR` scaffolds one that passes check.
    #[command(
        after_help = "Example: suspension-lab pack new my-course && suspension-lab --pack my-course"
    )]
    Pack {
        #[command(subcommand)]
        action: PackAction,
    },
    /// LQR gain, Riccati residual and closed-loop eigenvalues.
    #[command(after_help = LQR_HELP)]
    Lqr {
        model: String,
        #[command(flatten)]
        common: Common,
        /// Weight Q_ii on an output (or state), 1/unit², repeatable: --weight travel=1000.
        #[arg(long = "weight", value_name = "NAME=VALUE")]
        weight: Vec<String>,
        /// Weight R on the actuator forces, 1/N²: one number for every actuator, or
        /// per actuator NAME:VALUE;NAME:VALUE (quote the ';' in a shell).
        #[arg(long = "r", value_name = "R")]
        r: String,
    },
    /// Passive vs controllers on one road: comfort / handling metrics.
    #[command(after_help = COMPARE_HELP)]
    Compare {
        model: String,
        #[command(flatten)]
        common: Common,
        /// Road input, [INPUT=]KIND:key=value,... (repeatable; see `simulate --help`).
        #[arg(long = "road", value_name = "SPEC")]
        road: Vec<String>,
        /// A controller to compare with the passive suspension (repeatable; syntax below).
        #[arg(long = "controller", value_name = "SPEC")]
        controller: Vec<String>,
        /// Integration method: exact, rk45, rk4, euler (default: exact in linear physics,
        /// rk45 in nonlinear physics, which refuses exact).
        #[arg(long)]
        method: Option<String>,
        /// The physics of every run: linear (default) or nonlinear; a semi-active controller
        /// selects nonlinear for all the runs.
        #[arg(long, value_name = "linear|nonlinear")]
        physics: Option<String>,
        /// Time step (sample interval), s.
        #[arg(long, default_value_t = 0.001)]
        dt: f64,
        /// End time, s.
        #[arg(long = "t-end", default_value_t = 5.0)]
        t_end: f64,
    },
    /// In-process time of one slider re-run (median), to size a lab server.
    #[command(
        after_help = "The work timed: re-assemble the model with one parameter changed, an exact step response over 5 s at 1 kHz, a 400-point Bode plot, and the modes.\nWith --road (and --physics nonlinear): one simulation of that road instead, 1 kHz samples over --t-end.\nExamples:\n  suspension-lab bench full-car --json\n  suspension-lab bench full-car --physics nonlinear --road bump:height=0.05,length=0.5,speed=10,at=0.5 --json"
    )]
    Bench {
        /// Model id or path (default: full-car).
        model: Option<String>,
        /// Number of timed runs (after 20 warm-up runs).
        #[arg(long, default_value_t = 200)]
        runs: usize,
        #[arg(long)]
        json: bool,
        /// Time one simulation in this physics instead (linear or nonlinear; nonlinear needs
        /// --road): rk45 for nonlinear, exact for linear, 1 kHz samples.
        #[arg(long, value_name = "linear|nonlinear")]
        physics: Option<String>,
        /// The road of that simulation (repeatable; see `simulate --help`).
        #[arg(long = "road", value_name = "SPEC")]
        road: Vec<String>,
        /// Its end time, s.
        #[arg(long = "t-end", default_value_t = 5.0)]
        t_end: f64,
    },
}

/// What `pack` does.
#[derive(Subcommand, Debug)]
pub enum PackAction {
    /// Scaffold a pack (pack.toml, one lesson with a chart and a question, a model) in a new
    /// or empty directory; it passes `check`.
    New {
        /// The directory to create.
        dir: PathBuf,
    },
}

/// What `progress` does besides showing.
#[derive(Subcommand, Debug)]
pub enum ProgressAction {
    /// Forget the progress of one lesson (by id), or of every lesson.
    Reset {
        /// Lesson id; without it, everything is reset.
        lesson: Option<String>,
    },
}

const SIMULATE_HELP: &str = "Road inputs (--road, repeatable): [INPUT=]KIND:key=value,...
  step:height=H,at=T                      a step of H m at T s
  bump:height=H,length=L,speed=V,at=T     a cosine bump L m long driven over at V m/s
  sine:amplitude=A,freq=F,at=T            A·sin(2πF(t − T)) from T on
  chirp:amplitude=A,f0=F0,f1=F1,duration=D a sine sweeping F0 → F1 Hz in D s
  random:class=C,speed=V,seed=N           ISO 8608 road of class A..H at V m/s
Without INPUT= a profile reaches every road input; one with a speed (bump, random) reaches the
rear wheels later by wheelbase/speed. With INPUT= it reaches only that input.

Examples:
  suspension-lab simulate quarter-car --road step:height=0.05
  suspension-lab simulate half-car --set c=500 --road front=step:height=1 --output front_body --t-end 2 --json
  suspension-lab simulate mpv-pitch-plane --initial front_wheel=0.05 --t-end 1
  suspension-lab simulate quarter-car --road sine:amplitude=0.05,freq=1 --method euler --dt 0.01
  suspension-lab simulate quarter-car --road step:height=0.05 --controller pid:output=travel,kp=20000,ki=0,kd=1000
  suspension-lab simulate quarter-car --road step:height=0.05 --controller 'lqr:weights=travel:1000;body_velocity:1000;tire_deflection:1000;wheel_velocity:1000,r=0.03'

Controllers (--controller SPEC):
  pid:output=NAME[,actuator=NAME],kp=KP,ki=KI,kd=KD[,tf=TF][,umax=N|none]
      u = -(KP e + KI ∫e dt + KD dy/dt filtered), y = NAME, e = y - (its static value for the
      current road): the derivative acts on the measurement y, not on e (no kick when the road
      moves the set-point), filtered as s/(TF s + 1) with TF in s (default 0.001); actuator:
      default the model's only one; umax: force limit in N (default: the actuator's
      max_force; none = off).
  lqr:weights=NAME:Q;NAME:Q...,r=R[,umax=N|none]
      u = -K (x - x_ss(road)), K minimises ∫ Σ Q·NAME² + R·u² dt (NAME: any output or state);
      r=R for every actuator, or r=ACT:R;ACT:R... per actuator.
  skyhook:damper=ID,c_sky=C   groundhook:damper=ID,c_gnd=C
      semi-active damper ID (it needs c_min and c_max in the model): Karnopp's clipped
      skyhook c = clip(C·v_b/(v_b − v_w), c_min, c_max) when v_b·(v_b − v_w) > 0, else c_min
      (v_b, v_w: the velocities of the damper's from and to ends); groundhook
      c = clip(−C·v_w/(v_b − v_w), c_min, c_max) when v_w·(v_b − v_w) < 0, else c_min; C in
      N s/m. They run in nonlinear physics (selected, with a note, without --physics). The
      ideal, active skyhook is pid:output=body_velocity.
  In a shell, quote a spec that contains ';'. With a force limit the exact solver switches to
  rk45 when the limit is reached (a warning says so). See docs/control.md.

Physics (--physics linear|nonlinear, default linear):
  linear     the model about static equilibrium; it warns where a tyre would have to pull
             (lift-off) or a stop's gap is passed: there the linear answer is not the car's
  nonlinear  tyres that only push, stops, spring curves, asymmetric and semi-active dampers;
             methods rk45 (default), rk4, euler (exact is linear only)
  suspension-lab simulate quarter-car --road bump:height=0.05,length=0.5,speed=10,at=0.5 --physics nonlinear";

const LQR_HELP: &str = "Prints K (u = -K x, one row per actuator, one column per state), the relative Riccati
residual ‖AᵀP + PA − (PB+N)K + Q‖ / (‖Q‖ + ‖AᵀP + PA‖ + ‖(PB+N)K‖) (a solve above 1e-8 fails)
and the closed-loop eigenvalues; a warning (stderr, and JSON `warnings`) when the weights see
only modes the actuators cannot move (K = 0).
Weights follow Bryson's rule: Q = 1/(largest acceptable output)², R = 1/(largest acceptable force)².

Examples:
  suspension-lab lqr quarter-car --weight travel=1000 --weight body_velocity=1000 --weight tire_deflection=1000 --weight wheel_velocity=1000 --r 0.03
  suspension-lab lqr quarter-car --weight body_accel=1 --weight travel=100 --weight tire_deflection=10000 --r 1e-7 --json
  suspension-lab lqr full-car --weight body_accel=1 --weight fr_travel=100 --weight fl_travel=100 --weight rr_travel=100 --weight rl_travel=100 --r 1e-7";

const COMPARE_HELP: &str =
    "Runs the passive suspension and each controller on the same road and tabulates peak/RMS body
acceleration, peak body displacement and its 2 % settling time, peak/RMS suspension travel, peak
tyre deflection, peak/RMS actuator force and the mean power |F·v| of the actuator or
semi-active damper (percentages: change against passive). Every run uses one physics
(--physics; a semi-active controller makes it nonlinear for all); a run whose linear tyre
would lift off is flagged (!): there the linear model is out of its validity.

Controllers (--controller SPEC, repeatable):
  pid:output=NAME[,actuator=NAME],kp=KP,ki=KI,kd=KD[,tf=TF][,umax=N|none]
  lqr:weights=NAME:Q;NAME:Q...,r=R[,umax=N|none]
  skyhook:damper=ID,c_sky=C    groundhook:damper=ID,c_gnd=C
(see `simulate --help`; quote specs containing ';')

Example (recommended weights, see docs/control.md):
  suspension-lab compare quarter-car --road step:height=0.3,at=1 \
    --controller pid:output=body_velocity,kp=3000 \
    --controller 'lqr:weights=body_accel:1;travel:100;tire_deflection:10000,r=1e-7'";

/// Options of `simulate`.
#[derive(Args, Debug, Clone)]
pub struct SimArgs {
    /// Road input, [INPUT=]KIND:key=value,... (repeatable; see below).
    #[arg(long = "road", value_name = "SPEC")]
    pub road: Vec<String>,
    /// Integration method: exact (matrix exponential), rk45 (adaptive), rk4, euler (default:
    /// exact in linear physics, rk45 in nonlinear physics, which refuses exact).
    #[arg(long)]
    pub method: Option<String>,
    /// The physics: linear (the model about static equilibrium, default) or nonlinear (tyres
    /// that only push, stops, curves, asymmetric and semi-active dampers). A semi-active
    /// controller (skyhook:, groundhook:) selects nonlinear.
    #[arg(long, value_name = "linear|nonlinear")]
    pub physics: Option<String>,
    /// Time step (sample interval), s.
    #[arg(long, default_value_t = 0.001)]
    pub dt: f64,
    /// End time, s.
    #[arg(long = "t-end", default_value_t = 5.0)]
    pub t_end: f64,
    /// Output to compute (repeatable; default: every output of the model).
    #[arg(long = "output", value_name = "NAME")]
    pub output: Vec<String>,
    /// Initial displacement of a DOF (or any state), e.g. --initial front_wheel=0.05.
    #[arg(long = "initial", value_name = "DOF=VALUE")]
    pub initial: Vec<String>,
    /// Feedback controller: pid:output=NAME,kp=..,ki=..,kd=.., lqr:weights=NAME:Q;..,r=R,
    /// skyhook:damper=ID,c_sky=C or groundhook:damper=ID,c_gnd=C (see below).
    #[arg(long)]
    pub controller: Option<String>,
}

/// A CLI failure: message for stderr and exit code.
pub struct Failure {
    pub message: String,
    pub code: i32,
}

impl From<String> for Failure {
    fn from(message: String) -> Self {
        Failure { message, code: 1 }
    }
}

/// Typed errors from the core become a message and exit code 1.
macro_rules! failure_from {
    ($($t:ty),*) => {$(
        impl From<$t> for Failure {
            fn from(e: $t) -> Self {
                Failure { message: e.to_string(), code: 1 }
            }
        }
    )*};
}
failure_from!(
    crate::catalog::CatalogError,
    crate::model::ValueError,
    crate::experiment::ExperimentError,
    crate::scenario::ScenarioError,
    crate::control::ControlError,
    crate::mechanics::MechanicsError,
    crate::lti::LtiError
);
#[cfg(feature = "classroom")]
failure_from!(crate::classroom::ClassroomError);

/// The message of a command (or option) that needs the SSH classroom in a build without it.
#[cfg(not(feature = "classroom"))]
fn needs_classroom<T>(what: &str) -> Result<T, Failure> {
    fail(format!(
        "{what} needs the classroom, which this build leaves out; build with the `classroom` feature (on by default: `cargo build --features classroom`)"
    ))
}

fn fail<T>(msg: impl Into<String>) -> Result<T, Failure> {
    Err(Failure {
        message: msg.into(),
        code: 1,
    })
}

/// Parses `NAME=VALUE` pairs.
pub fn parse_assignments(items: &[String], what: &str) -> Result<Vec<(String, f64)>, String> {
    items
        .iter()
        .map(|s| {
            let (k, v) = s
                .split_once('=')
                .ok_or_else(|| format!("{what} '{s}' should be NAME=VALUE, e.g. c=3000"))?;
            let v: f64 = v
                .trim()
                .parse()
                .map_err(|_| format!("{what} '{s}': '{}' is not a number", v.trim()))?;
            if !v.is_finite() {
                return Err(format!("{what} '{s}': the value must be finite"));
            }
            Ok((k.trim().to_string(), v))
        })
        .collect()
}

/// Runs the command line with `args` (without the program name), writing to `out` / `err`.
/// Returns the exit code. Subcommands the library does not handle (the TUI) return `None`.
pub fn run_command(
    cmd: &Command,
    catalog: &Catalog,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> i32 {
    run_command_with(cmd, &Globals::default(), catalog, out, err)
}

/// The global options that some subcommands use.
#[derive(Debug, Clone, Default)]
pub struct Globals {
    /// `--pack DIR`.
    pub pack: Option<PathBuf>,
    /// `--progress FILE`.
    pub progress: Option<PathBuf>,
    /// `--student ID`.
    pub student: Option<String>,
}

impl Globals {
    pub fn of(cli: &Cli) -> Globals {
        Globals {
            pack: cli.pack.clone(),
            progress: cli.progress.clone(),
            student: cli.student.clone(),
        }
    }
}

impl Globals {
    /// `--student ID`, else the login name.
    pub fn student(&self) -> String {
        student_id(self.student.as_deref())
    }
}

/// The student id: `flag` (trimmed, when not empty), else the login name.
pub fn student_id(flag: Option<&str>) -> String {
    flag.map(str::trim)
        .filter(|s| !s.is_empty())
        .map_or_else(crate::progress::login_name, str::to_string)
}

/// [`run_command`] with the global options (`--pack`, `--progress`).
pub fn run_command_with(
    cmd: &Command,
    globals: &Globals,
    catalog: &Catalog,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> i32 {
    let r = match cmd {
        Command::Check { dir, answers } if *answers => return check::run_answers(dir, out, err),
        Command::Check { dir, .. } => return run_check(dir, out, err),
        Command::Progress { json, csv, action } => {
            run_progress(globals, (*json, *csv), action.as_ref(), out, err)
        }
        Command::Pack {
            action: PackAction::New { dir },
        } => pack::run_new(dir, out, err),
        Command::Serve(args) => serve::run(args, globals, out),
        Command::Grades {
            inputs,
            csv,
            json,
            summary,
            data,
            database,
        } => {
            let class = (data.as_deref(), database.as_deref());
            grades::run(globals, inputs, class, (*csv, *json), *summary, out, err)
        }
        _ => dispatch(cmd, catalog, out, err),
    };
    match r {
        Ok(()) => 0,
        Err(f) => {
            let _ = writeln!(err, "error: {}", report::sanitize(&f.message));
            f.code
        }
    }
}

fn load(catalog: &Catalog, id: &str, common: &Common) -> Result<(Arc<Model>, Vec<f64>), Failure> {
    let model = catalog.resolve(id)?;
    let sets = parse_assignments(&common.set, "--set")?;
    let params = model.params_with(&sets)?;
    sets.iter()
        .filter_map(|(n, v)| model.out_of_range(n, *v))
        .for_each(|w| eprintln!("{w}"));
    Ok((model, params))
}

/// The note of `modes`, `bode` and `lqr` (`what`) on a model with nonlinear elements (a
/// curve, an asymmetric or semi-active damper, a stop): they use its linearisation. Printed
/// once on stderr; the caller adds it to its JSON `warnings`. `None` for a linear model.
fn linearisation_note(
    e: &Experiment,
    what: &str,
    err: &mut dyn Write,
) -> Result<Option<crate::experiment::Warning>, Failure> {
    let (mech, _) = e.system()?;
    let note = crate::experiment::Warning::linearisation(&mech.nonlinear, what);
    if let Some(n) = &note {
        let _ = writeln!(err, "note: {}", report::sanitize(&n.to_string()));
    }
    Ok(note)
}

fn experiment(model: Arc<Model>, params: Vec<f64>, kind: Kind) -> Experiment {
    let mut e = Experiment::new(model, kind);
    e.params = params;
    e
}

/// The memory budget of one command's samples: 256 MiB of `f64` (32 Mi values).
pub const SAMPLE_BUDGET_BYTES: f64 = 256.0 * 1024.0 * 1024.0;

/// Refuses a run whose samples would pass [`SAMPLE_BUDGET_BYTES`], before anything is allocated.
///
/// A run of `t_end / dt + 1` samples keeps, per sample, the time, every state and input of the
/// solver (`ss.a` is n×n, `ss.b` n×m), the road samples, the chosen outputs and the actuator
/// forces: `bytes = 8 · samples · (1 + n + 2m + outputs)`, times `runs` for `compare`. The
/// count is computed in `f64`, so a huge `t_end / dt` cannot overflow past the check.
fn check_budget(
    dt: f64,
    t_end: f64,
    ss: &crate::lti::StateSpace,
    outputs: usize,
    runs: usize,
) -> Result<(), Failure> {
    if !(dt > 0.0 && t_end > 0.0 && dt.is_finite() && t_end.is_finite()) {
        return Ok(()); // the solver names the bad value
    }
    let samples = (t_end / dt).floor() + 1.0;
    let columns = 1 + ss.states.len() + 2 * ss.inputs.len() + outputs;
    let bytes = 8.0 * samples * columns as f64 * runs.max(1) as f64;
    if bytes > SAMPLE_BUDGET_BYTES {
        let max_samples =
            (SAMPLE_BUDGET_BYTES / (8.0 * columns as f64 * runs.max(1) as f64)).floor();
        return fail(format!(
            "{samples:.0} samples of {columns} columns need {:.0} MB, over the {:.0} MB budget of one command; use at most {max_samples:.0} samples (a larger --dt, a shorter --t-end, or fewer --output)",
            bytes / 1e6,
            SAMPLE_BUDGET_BYTES / 1e6
        ));
    }
    Ok(())
}

/// Writes a subcommand's output, with control characters made visible ([`report::sanitize`]:
/// a model's title or unit must not drive the terminal).
fn w(out: &mut dyn Write, s: &str) -> Result<(), Failure> {
    out.write_all(report::sanitize(s).as_bytes())
        .map_err(|e| Failure {
            message: format!("cannot write output: {e}"),
            code: 1,
        })
}

/// A CSV writer on `out` (the `csv` crate: fields quoted when they hold a comma, a quote or a
/// line break; records end in `\n`), through a 64 KB buffer.
fn csv_writer(out: &mut dyn Write) -> csv::Writer<&mut dyn Write> {
    csv::WriterBuilder::new()
        .buffer_capacity(64 * 1024)
        .from_writer(out)
}

/// A CSV write error as a [`Failure`].
fn csv_fail(e: csv::Error) -> Failure {
    Failure {
        message: format!("cannot write output: {e}"),
        code: 1,
    }
}

fn dispatch(
    cmd: &Command,
    catalog: &Catalog,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> Result<(), Failure> {
    match cmd {
        Command::Models { .. } => models::run(cmd, catalog, out),
        Command::Show { .. } => show::run(cmd, catalog, out),
        Command::Modes { .. } => modes::run(cmd, catalog, out, err),
        Command::Simulate { .. } => simulate::run(cmd, catalog, out, err),
        Command::Bode { .. } => bode::run(cmd, catalog, out, err),
        Command::Lab { .. } => {
            fail("the lab needs a terminal; run it from `suspension-lab lab MODEL`")
        }
        Command::Check { .. }
        | Command::Progress { .. }
        | Command::Grades { .. }
        | Command::Pack { .. }
        | Command::Serve(_) => fail("internal: handled by run_command_with"),
        Command::Lqr { .. } => lqr::run(cmd, catalog, out, err),
        Command::Compare { .. } => compare::run(cmd, catalog, out, err),
        Command::Bench { .. } => bench::run(cmd, catalog, out),
    }
}

#[cfg(all(test, not(feature = "classroom")))]
mod tests {
    /// Without the classroom (`cargo test --lib --no-default-features`), `serve` and the
    /// classroom's gradebook options say what they need and exit 1.
    #[test]
    fn the_classroom_commands_say_they_need_the_feature() {
        use clap::Parser;
        let catalog = crate::catalog::Catalog::builtin().unwrap();
        for args in [
            &["suspension-lab", "serve"][..],
            &["suspension-lab", "grades", "--data", "/nonexistent"][..],
        ] {
            let cli = super::Cli::try_parse_from(args).unwrap();
            let (mut out, mut err) = (Vec::new(), Vec::new());
            let code =
                super::run_command(cli.command.as_ref().unwrap(), &catalog, &mut out, &mut err);
            let err = String::from_utf8(err).unwrap();
            assert_eq!(code, 1, "{args:?}: {err}");
            assert!(
                err.contains("needs the classroom") && err.contains("`classroom` feature"),
                "{err}"
            );
        }
    }
}
