//! The command line: clap subcommands over the core; output as a readable table and text plot,
//! `--json` (one object on stdout) or `--csv` (header row, then data). Errors go to stderr
//! with a non-zero exit code.

use crate::analysis;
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
        after_help = "Checks pack.toml and every lesson (TOML, unknown keys, ids, models, parameters, outputs,\nroads, sliders), runs every chart once at its default slider values and evaluates every\nquestion's answer. Warnings do not fail the check.\nExample: suspension-lab check lessons"
    )]
    Check {
        /// The pack directory (holding pack.toml).
        dir: PathBuf,
    },
    /// A student's progress: lesson, step, questions right, done (--json for instructors).
    #[command(
        after_help = "Examples:\n  suspension-lab progress\n  suspension-lab progress --json > alice.json\n  suspension-lab progress reset quarter-car"
    )]
    Progress {
        /// Print the progress file as one JSON object.
        #[arg(long)]
        json: bool,
        #[command(subcommand)]
        action: Option<ProgressAction>,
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
        /// Integration method: exact, rk45, rk4, euler.
        #[arg(long, default_value = "exact")]
        method: String,
        /// Time step (sample interval), s.
        #[arg(long, default_value_t = 0.001)]
        dt: f64,
        /// End time, s.
        #[arg(long = "t-end", default_value_t = 5.0)]
        t_end: f64,
    },
    /// In-process time of one slider re-run (median), to size a lab server.
    #[command(
        after_help = "The work timed: re-assemble the model with one parameter changed, an exact step response over 5 s at 1 kHz, a 400-point Bode plot, and the modes.\nExample: suspension-lab bench full-car --json"
    )]
    Bench {
        /// Model id or path (default: full-car).
        model: Option<String>,
        /// Number of timed runs (after 20 warm-up runs).
        #[arg(long, default_value_t = 200)]
        runs: usize,
        #[arg(long)]
        json: bool,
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
      u = -(KP e + KI ∫e dt + KD de/dt), e = NAME - (its static value for the current road);
      derivative filtered with time constant TF s (default 0.001); actuator: default the
      model's only one; umax: force limit in N (default: the actuator's max_force; none = off).
  lqr:weights=NAME:Q;NAME:Q...,r=R[,umax=N|none]
      u = -K (x - x_ss(road)), K minimises ∫ Σ Q·NAME² + R·u² dt (NAME: any output or state);
      r=R for every actuator, or r=ACT:R;ACT:R... per actuator.
  In a shell, quote a spec that contains ';'. With a force limit the exact solver switches to
  rk45 when the limit is reached (a warning says so). See docs/control.md.";

const LQR_HELP: &str = "Prints K (u = -K x, one row per actuator, one column per state), the relative Riccati
residual ‖AᵀP + PA − (PB+N)R⁻¹(BᵀP+Nᵀ) + Q‖/‖Q‖ and the closed-loop eigenvalues.
Weights follow Bryson's rule: Q = 1/(largest acceptable output)², R = 1/(largest acceptable force)².

Examples:
  suspension-lab lqr quarter-car --weight travel=1000 --weight body_velocity=1000 --weight tire_deflection=1000 --weight wheel_velocity=1000 --r 0.03
  suspension-lab lqr quarter-car --weight body_accel=1 --weight travel=100 --weight tire_deflection=10000 --r 1e-7 --json
  suspension-lab lqr full-car --weight body_accel=1 --weight fr_travel=100 --weight fl_travel=100 --weight rr_travel=100 --weight rl_travel=100 --r 1e-7";

const COMPARE_HELP: &str =
    "Runs the passive suspension and each controller on the same road and tabulates peak/RMS body
acceleration, peak body displacement and its 2 % settling time, peak/RMS suspension travel, peak
tyre deflection and peak/RMS actuator force (percentages: change against passive).

Controllers (--controller SPEC, repeatable):
  pid:output=NAME[,actuator=NAME],kp=KP,ki=KI,kd=KD[,tf=TF][,umax=N|none]
  lqr:weights=NAME:Q;NAME:Q...,r=R[,umax=N|none]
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
    /// Integration method: exact (matrix exponential), rk45 (adaptive), rk4, euler.
    #[arg(long, default_value = "exact")]
    pub method: String,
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
    /// Feedback controller: pid:output=NAME,kp=..,ki=..,kd=.. or lqr:weights=NAME:Q;..,r=R (see below).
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
}

impl Globals {
    pub fn of(cli: &Cli) -> Globals {
        Globals {
            pack: cli.pack.clone(),
            progress: cli.progress.clone(),
        }
    }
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
        Command::Check { dir } => return run_check(dir, out, err),
        Command::Progress { json, action } => {
            run_progress(globals, *json, action.as_ref(), out, err)
        }
        _ => dispatch(cmd, catalog, out, err),
    };
    match r {
        Ok(()) => 0,
        Err(f) => {
            let _ = writeln!(err, "error: {}", f.message);
            f.code
        }
    }
}

fn load(catalog: &Catalog, id: &str, common: &Common) -> Result<(Arc<Model>, Vec<f64>), Failure> {
    let model = catalog.resolve(id)?;
    let sets = parse_assignments(&common.set, "--set")?;
    let params = model.params_with(&sets)?;
    Ok((model, params))
}

fn experiment(model: Arc<Model>, params: Vec<f64>, kind: Kind) -> Experiment {
    let mut e = Experiment::new(model, kind);
    e.params = params;
    e
}

fn dispatch(
    cmd: &Command,
    catalog: &Catalog,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> Result<(), Failure> {
    let w = |out: &mut dyn Write, s: &str| -> Result<(), Failure> {
        out.write_all(s.as_bytes()).map_err(|e| Failure {
            message: format!("cannot write output: {e}"),
            code: 1,
        })
    };
    match cmd {
        Command::Models { json } => {
            if *json {
                let list: Vec<Value> = catalog
                    .models
                    .iter()
                    .map(|m| json!({"id": m.id, "title": m.title, "dofs": m.dofs.len(), "source": m.source}))
                    .collect();
                w(out, &format!("{}\n", json!({ "models": list })))
            } else {
                let rows: Vec<Vec<String>> = catalog
                    .models
                    .iter()
                    .map(|m| {
                        vec![
                            m.id.clone(),
                            m.dofs.len().to_string(),
                            m.title.clone(),
                            m.source.clone(),
                        ]
                    })
                    .collect();
                w(
                    out,
                    &report::table(&["id", "DOFs", "title", "source"], &rows),
                )
            }
        }
        Command::Show { model, common } => {
            let (model, params) = load(catalog, model, common)?;
            let e = experiment(model.clone(), params.clone(), Kind::Modes);
            let (mech, ss) = e.system()?;
            if common.json {
                let mat = |m: &nalgebra::DMatrix<f64>| -> Value {
                    Value::Array(
                        (0..m.nrows())
                            .map(|i| {
                                Value::Array((0..m.ncols()).map(|j| json!(m[(i, j)])).collect())
                            })
                            .collect(),
                    )
                };
                let eq = mechanics::equations(&model, &params, true)?;
                let eqn = mechanics::equations(&model, &params, false)?;
                let v = json!({
                    "model": model.id, "dofs": mech.dofs, "states": ss.states, "inputs": ss.inputs, "outputs": ss.outputs,
                    "equations": eq, "equations_numeric": eqn,
                    "m": mat(&mech.m), "c": mat(&mech.c), "k": mat(&mech.k),
                    "a": mat(&ss.a), "b": mat(&ss.b), "c_out": mat(&ss.c), "d": mat(&ss.d),
                });
                return w(out, &format!("{v}\n"));
            }
            if common.csv {
                return fail("show has no CSV form; use --json");
            }
            w(out, &show_text(&model, &params, &mech, &ss)?)
        }
        Command::Modes { model, common } => {
            let (model, params) = load(catalog, model, common)?;
            let mut e = experiment(model.clone(), params, Kind::Modes);
            let Outcome::Modes(m) = e.run()? else {
                return fail("internal: modes");
            };
            if common.json {
                let und: Vec<Value> = m
                    .undamped
                    .iter()
                    .map(|u| {
                        let shape: Map<String, Value> = m
                            .dofs
                            .iter()
                            .zip(u.shape.iter())
                            .map(|(d, v)| (d.clone(), json!(v)))
                            .collect();
                        let scaled: Map<String, Value> = m
                            .dofs
                            .iter()
                            .zip(u.scaled.iter())
                            .map(|(d, v)| (d.clone(), json!(v)))
                            .collect();
                        json!({"freq_hz": u.freq_hz, "shape": shape, "shape_scaled": scaled})
                    })
                    .collect();
                let dam: Vec<Value> = m
                    .damped
                    .iter()
                    .map(|d| {
                        // freq_hz and damping_ratio as MATLAB's damp (ζ = 1 for a real λ)
                        let mut v = json!({"eigenvalue": [d.eigenvalue.re, d.eigenvalue.im], "freq_hz": d.freq_hz, "natural_freq_hz": d.freq_hz, "damped_freq_hz": d.damped_freq_hz, "damping_ratio": d.damping_ratio, "real": d.real});
                        if let Some(tau) = d.time_constant_s {
                            v["time_constant_s"] = json!(tau);
                        }
                        v
                    })
                    .collect();
                return w(
                    out,
                    &format!(
                        "{}\n",
                        json!({"model": model.id, "dofs": m.dofs, "undamped": und, "damped": dam})
                    ),
                );
            }
            if common.csv {
                let mut s = String::from("kind,mode,freq_hz,damping_ratio");
                for d in &m.dofs {
                    s.push_str(&format!(",{d}"));
                }
                s.push('\n');
                for (i, u) in m.undamped.iter().enumerate() {
                    s.push_str(&format!("undamped,{},{},", i + 1, u.freq_hz));
                    for v in u.shape.iter() {
                        s.push_str(&format!(",{v}"));
                    }
                    s.push('\n');
                }
                for (i, d) in m.damped.iter().enumerate() {
                    s.push_str(&format!(
                        "damped,{},{},{}",
                        i + 1,
                        d.freq_hz,
                        d.damping_ratio
                    ));
                    s.push_str(&",".repeat(m.dofs.len()));
                    s.push('\n');
                }
                return w(out, &s);
            }
            w(out, &report::modes_text(&model.id, &m))
        }
        Command::Simulate { model, common, sim } => {
            let (model, params) = load(catalog, model, common)?;
            let spec = simulation(sim)?;
            let mut e = experiment(model.clone(), params, Kind::Simulate(spec));
            let Outcome::Series(s) = e.run()? else {
                return fail("internal: simulate");
            };
            for wn in &s.warnings {
                let _ = writeln!(err, "warning: {wn}");
            }
            if common.json {
                let series: Map<String, Value> = s
                    .outputs
                    .iter()
                    .map(|(n, _, y)| (n.clone(), json!(y)))
                    .collect();
                let units: Map<String, Value> = s
                    .outputs
                    .iter()
                    .map(|(n, u, _)| (n.clone(), json!(u)))
                    .collect();
                let mut v = json!({"model": model.id, "method": s.method.name(), "t": s.t, "series": series, "units": units});
                if !s.forces.is_empty() {
                    let f: Map<String, Value> = s
                        .forces
                        .iter()
                        .map(|(n, y)| (n.clone(), json!(y)))
                        .collect();
                    v["forces"] = Value::Object(f);
                }
                // metrics as in the table: null settling_time unless settling == "settled"
                let metrics: Map<String, Value> = metrics_of(&s)
                    .into_iter()
                    .map(|(n, m)| {
                        let o = json!({"peak_abs": m.peak, "t_peak": m.peak_time, "static": m.static_value, "at_t_end": m.at_t_end, "overshoot_pct": m.overshoot_pct, "settling_time": m.settling.time(), "settling": m.settling.status(), "settling_band": m.band, "rms": m.rms});
                        (n, o)
                    })
                    .collect();
                v["metrics"] = Value::Object(metrics);
                v["event"] = json!(s.event);
                if let Some(t) = s.diverged_at {
                    v["diverged_at"] = json!(t);
                }
                if !s.warnings.is_empty() {
                    v["warnings"] = json!(s.warnings);
                }
                w(out, &format!("{v}\n"))?;
            } else if common.csv {
                let mut txt = String::from("t");
                for (n, _, _) in &s.outputs {
                    txt.push(',');
                    txt.push_str(n);
                }
                txt.push('\n');
                for (k, t) in s.t.iter().enumerate() {
                    txt.push_str(&format!("{t}"));
                    for (_, _, y) in &s.outputs {
                        txt.push_str(&format!(",{}", y[k]));
                    }
                    txt.push('\n');
                }
                w(out, &txt)?;
            } else {
                w(out, &report::series_text(&s))?;
            }
            if s.diverged_at.is_some() {
                return fail("the solution diverged (see the warning above); use a smaller --dt or another --method");
            }
            Ok(())
        }
        Command::Bode {
            model,
            common,
            from,
            to,
            f_min,
            f_max,
            points,
        } => {
            let (model, params) = load(catalog, model, common)?;
            let spec = BodeSpec {
                from: from.clone(),
                to: to.clone(),
                f_min: *f_min,
                f_max: *f_max,
                points: *points,
            };
            let mut e = experiment(model.clone(), params, Kind::Bode(spec));
            let Outcome::Bode(fr) = e.run()? else {
                return fail("internal: bode");
            };
            if common.json {
                let peaks: Vec<Value> = fr
                    .peaks
                    .iter()
                    .map(|p| {
                        // JSON has no infinity: an unbounded peak has no magnitude_db
                        if p.unbounded {
                            json!({"f_hz": p.f_hz, "unbounded": true})
                        } else {
                            json!({"f_hz": p.f_hz, "magnitude_db": p.magnitude_db, "unbounded": false})
                        }
                    })
                    .collect();
                let v = json!({"model": model.id, "from": fr.from, "to": fr.to, "unit": fr.unit, "f_hz": fr.f_hz, "magnitude_db": fr.magnitude_db, "phase_deg": fr.phase_deg, "peaks": peaks});
                return w(out, &format!("{v}\n"));
            }
            if common.csv {
                let mut s = String::from("f_hz,magnitude_db,phase_deg\n");
                for i in 0..fr.f_hz.len() {
                    s.push_str(&format!(
                        "{},{},{}\n",
                        fr.f_hz[i], fr.magnitude_db[i], fr.phase_deg[i]
                    ));
                }
                return w(out, &s);
            }
            w(out, &report::bode_text(&model.id, &fr))
        }
        Command::Lab { .. } => {
            fail("the lab needs a terminal; run it from `suspension-lab lab MODEL`")
        }
        Command::Check { .. } | Command::Progress { .. } => {
            fail("internal: handled by run_command_with")
        }
        Command::Lqr {
            model,
            common,
            weight,
            r,
        } => {
            let (model, params) = load(catalog, model, common)?;
            let e = experiment(model.clone(), params, Kind::Modes);
            let (_, ss) = e.system()?;
            let weights = parse_assignments(weight, "--weight")?;
            if weights.is_empty() {
                return fail(
                    "lqr needs at least one --weight NAME=VALUE, e.g. --weight travel=1000",
                );
            }
            let spec_text = format!(
                "lqr:weights={},r={r}",
                weights
                    .iter()
                    .map(|(n, v)| format!("{n}:{v}"))
                    .collect::<Vec<_>>()
                    .join(";")
            );
            let spec = ControllerSpec::parse(&spec_text)?;
            let control::Controller::Lqr(l) = &spec.controller else {
                return fail("internal: lqr spec");
            };
            let d = control::lqr(&ss, l, &model.id)?;
            if common.json {
                let k: Vec<Value> = (0..d.k.nrows())
                    .map(|i| json!((0..d.k.ncols()).map(|j| d.k[(i, j)]).collect::<Vec<_>>()))
                    .collect();
                let ev = |v: &[nalgebra::Complex<f64>]| -> Vec<Value> {
                    report::sorted_eigs(v)
                        .iter()
                        .map(|l| json!([l.re, l.im]))
                        .collect()
                };
                let wts: Map<String, Value> =
                    weights.iter().map(|(n, v)| (n.clone(), json!(v))).collect();
                let v = json!({
                    "model": model.id, "states": d.states, "actuators": d.actuators, "k": k,
                    "closed_loop_eigenvalues": ev(&d.closed_loop_eigenvalues),
                    "open_loop_eigenvalues": ev(&d.open_loop_eigenvalues),
                    "riccati_residual": d.riccati_residual, "weights": wts, "r": r,
                });
                return w(out, &format!("{v}\n"));
            }
            if common.csv {
                let mut s = String::from("actuator");
                for st in &d.states {
                    s.push(',');
                    s.push_str(st);
                }
                s.push('\n');
                for (i, a) in d.actuators.iter().enumerate() {
                    s.push_str(a);
                    for j in 0..d.k.ncols() {
                        s.push_str(&format!(",{}", d.k[(i, j)]));
                    }
                    s.push('\n');
                }
                return w(out, &s);
            }
            w(out, &report::lqr_text(&model.id, &weights, r, &d))
        }
        Command::Compare {
            model,
            common,
            road,
            controller,
            method,
            dt,
            t_end,
        } => {
            let (model, params) = load(catalog, model, common)?;
            let method = Method::parse(method).ok_or_else(|| {
                format!("unknown method '{method}'; methods: exact, rk45, rk4, euler")
            })?;
            let roads: Result<Vec<RoadSpec>, _> = road.iter().map(|r| RoadSpec::parse(r)).collect();
            let roads = roads.map_err(|e| format!("--road: {e}"))?;
            if roads.is_empty() {
                return fail("compare needs a road input, e.g. --road step:height=0.05,at=1");
            }
            let controllers: Result<Vec<ControllerSpec>, _> = controller
                .iter()
                .map(|c| ControllerSpec::parse(c))
                .collect();
            let controllers = controllers?;
            let spec = crate::scenario::compare::CompareSpec {
                roads,
                controllers,
                method,
                dt: *dt,
                t_end: *t_end,
            };
            let cmp = crate::scenario::compare::compare(&model, &params, &spec)?;
            for r in &cmp.runs {
                for wn in &r.warnings {
                    let _ = writeln!(err, "warning ({}): {wn}", r.label);
                }
            }
            if common.json {
                let v = json!({"model": cmp.model, "road": road, "t_end": t_end, "dt": dt, "outputs": cmp.outputs, "event": cmp.event, "runs": cmp.runs});
                return w(out, &format!("{v}\n"));
            }
            if common.csv {
                let mut s = String::from("label,controller,method,body_accel_peak,body_accel_rms,body_peak,body_settling_time,travel_peak,travel_rms,tire_deflection_peak,force_peak,force_rms,body_settling,tire_load_rms,tire_load_rms_pct,lift_off_pct\n");
                // empty cell: not settled / not applicable (see body_settling), or no tyre load
                let opt = |v: Option<f64>| v.map(|x| x.to_string()).unwrap_or_default();
                for r in &cmp.runs {
                    s.push_str(&format!(
                        "{},\"{}\",{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
                        r.label,
                        r.controller.clone().unwrap_or_default(),
                        r.method,
                        r.body_accel_peak,
                        r.body_accel_rms,
                        r.body_peak,
                        opt(r.body_settling_time),
                        r.travel_peak,
                        r.travel_rms,
                        r.tire_deflection_peak,
                        r.force_peak,
                        r.force_rms,
                        r.body_settling,
                        opt(r.tire_load_rms),
                        opt(r.tire_load_rms_pct),
                        opt(r.lift_off_pct)
                    ));
                }
                return w(out, &s);
            }
            w(out, &report::comparison_text(&cmp, &road.join(" ")))
        }
        Command::Bench { model, runs, json } => {
            let id = model.as_deref().unwrap_or("full-car");
            let model = catalog.resolve(id)?;
            let (median, runs) = bench(&model, *runs)?;
            if *json {
                w(
                    out,
                    &format!(
                        "{}\n",
                        json!({"model": model.id, "median_s": median, "runs": runs})
                    ),
                )
            } else {
                w(
                    out,
                    &format!(
                        "model {}: one slider re-run (assemble + exact step 5 s at 1 kHz + 400-point Bode + modes)\nmedian {} ms over {runs} runs (release build; debug builds are 50-100x slower)\n",
                        model.id,
                        report::num(median * 1e3)
                    ),
                )
            }
        }
    }
}

/// Builds a [`Simulation`] from command-line options.
pub fn simulation(sim: &SimArgs) -> Result<Simulation, Failure> {
    let method = Method::parse(&sim.method).ok_or_else(|| {
        format!(
            "unknown method '{}'; methods: exact, rk45, rk4, euler",
            sim.method
        )
    })?;
    let roads: Result<Vec<RoadSpec>, _> = sim.road.iter().map(|r| RoadSpec::parse(r)).collect();
    let roads = roads.map_err(|e| format!("--road: {e}"))?;
    let initial = parse_assignments(&sim.initial, "--initial")?;
    let controller = match &sim.controller {
        Some(c) => Some(ControllerSpec::parse(c)?),
        None => None,
    };
    Ok(Simulation {
        roads,
        initial,
        outputs: sim.output.clone(),
        method,
        dt: sim.dt,
        t_end: sim.t_end,
        controller,
    })
}

/// The `show` text: parameters, equations (symbolic and numeric), matrices.
pub fn show_text(
    model: &Model,
    params: &[f64],
    mech: &mechanics::Mechanics,
    ss: &crate::lti::StateSpace,
) -> Result<String, Failure> {
    let mut s = format!("model {}: {}\n", model.id, model.title);
    if !model.source.is_empty() {
        s.push_str(&format!("source: {}\n", model.source));
    }
    s.push_str("\nparameters\n");
    let rows: Vec<Vec<String>> = model
        .parameters
        .iter()
        .zip(params)
        .map(|(p, v)| {
            vec![
                p.name.clone(),
                num(*v),
                p.unit.clone(),
                format!("{} .. {}", num(p.min), num(p.max)),
                p.label.clone(),
            ]
        })
        .collect();
    s.push_str(&report::table(
        &["name", "value", "unit", "range", "label"],
        &rows,
    ));
    let dofs: Vec<String> = mech
        .dofs
        .iter()
        .zip(&mech.dof_units)
        .map(|(d, u)| format!("{d} [{u}]"))
        .collect();
    s.push_str(&format!("\nDOFs q: {}\n", dofs.join(", ")));
    s.push_str(&format!("road inputs r: {}\n", mech.roads.join(", ")));
    if !mech.actuators.is_empty() {
        s.push_str(&format!(
            "actuator forces u: {}\n",
            mech.actuators.join(", ")
        ));
    }
    s.push_str("\nequations of motion (z up, from static equilibrium; ' = d/dt)\n");
    for l in mechanics::equations(model, params, true)? {
        s.push_str(&format!("  {l}\n"));
    }
    s.push_str("with numbers:\n");
    for l in mechanics::equations(model, params, false)? {
        s.push_str(&format!("  {l}\n"));
    }
    s.push_str("\nM q'' + C q' + K q = K_r r + C_r r' + B_u u\n\n");
    s.push_str(&report::matrix("M", &mech.m, &mech.dofs, &mech.dofs));
    s.push('\n');
    s.push_str(&report::matrix("C", &mech.c, &mech.dofs, &mech.dofs));
    s.push('\n');
    s.push_str(&report::matrix("K", &mech.k, &mech.dofs, &mech.dofs));
    s.push('\n');
    s.push_str(&report::matrix("K_r", &mech.kr, &mech.dofs, &mech.roads));
    if mech.cr.iter().any(|v| *v != 0.0) {
        s.push('\n');
        s.push_str(&report::matrix("C_r", &mech.cr, &mech.dofs, &mech.roads));
    }
    if !mech.actuators.is_empty() {
        s.push('\n');
        s.push_str(&report::matrix(
            "B_u",
            &mech.bu,
            &mech.dofs,
            &mech.actuators,
        ));
    }
    s.push_str("\nstate space x' = A x + B [r; u], y = C x + D [r; u]\n\n");
    s.push_str(&report::matrix("A", &ss.a, &ss.states, &ss.states));
    s.push('\n');
    s.push_str(&report::matrix("B", &ss.b, &ss.states, &ss.inputs));
    s.push('\n');
    s.push_str(&report::matrix("C", &ss.c, &ss.outputs, &ss.states));
    s.push('\n');
    s.push_str(&report::matrix("D", &ss.d, &ss.outputs, &ss.inputs));
    Ok(s)
}

/// Median time of [`crate::experiment::slider_rerun`] on `model`, s, and the run count.
pub fn bench(model: &Arc<Model>, runs: usize) -> Result<(f64, usize), Failure> {
    let runs = runs.clamp(5, 100_000);
    let base = model.defaults();
    let (pi, v0) = base
        .iter()
        .enumerate()
        .find(|(_, v)| **v != 0.0)
        .map(|(i, v)| (i, *v))
        .unwrap_or((0, 0.0));
    let mut sink = 0.0;
    for i in 0..20 {
        sink += crate::experiment::slider_rerun(model, pi, v0 * (1.0 + 0.001 * i as f64))?;
    }
    let mut times = Vec::with_capacity(runs);
    for i in 0..runs {
        let t = std::time::Instant::now();
        sink += crate::experiment::slider_rerun(model, pi, v0 * (1.0 + 0.0001 * (i % 10) as f64))?;
        times.push(t.elapsed().as_secs_f64());
    }
    std::hint::black_box(sink);
    times.sort_by(f64::total_cmp);
    Ok((times[times.len() / 2], runs))
}

/// Metrics table rows used by tests and `compare`.
pub fn metrics_of(s: &crate::experiment::Series) -> Vec<(String, analysis::Metrics)> {
    s.outputs
        .iter()
        .zip(&s.final_values)
        .map(|((n, _, y), f)| (n.clone(), analysis::metrics(&s.t, y, *f, &s.event)))
        .collect()
}

/// `check DIR`: prints every problem and a summary line on stdout; 1 on errors.
pub fn run_check(dir: &std::path::Path, out: &mut dyn Write, err: &mut dyn Write) -> i32 {
    let report = crate::lesson::check_dir(dir);
    let mut text = String::new();
    for d in &report.diagnostics {
        text.push_str(&format!("{d}\n"));
    }
    text.push_str(&report.summary());
    text.push('\n');
    if let Err(e) = out.write_all(text.as_bytes()) {
        let _ = writeln!(err, "error: cannot write output: {e}");
        return 1;
    }
    report.exit_code()
}

fn load_pack(globals: &Globals) -> Result<crate::lesson::Pack, Failure> {
    match &globals.pack {
        Some(d) => crate::lesson::Pack::load(d).map_err(|e| {
            format!(
                "the pack {} does not load (run `suspension-lab check {}`):\n{e}",
                d.display(),
                d.display()
            )
            .into()
        }),
        None => crate::lesson::Pack::builtin().map_err(|e| {
            format!("the built-in pack does not load (a bug, please report):\n{e}").into()
        }),
    }
}

/// `progress [--json]` and `progress reset [LESSON]`.
fn run_progress(
    globals: &Globals,
    json: bool,
    action: Option<&ProgressAction>,
    out: &mut dyn Write,
    err: &mut dyn Write,
) -> Result<(), Failure> {
    use crate::lesson::progress::ProgressStore;
    let store = ProgressStore::locate(globals.progress.as_deref()).ok_or_else(|| {
        "no home directory is known; give --progress FILE or set SUSPENSION_LAB_PROGRESS"
            .to_string()
    })?;
    let loaded = store.load()?;
    if let Some(w) = &loaded.warning {
        let _ = writeln!(err, "warning: {w}");
    }
    let mut progress = loaded.progress;
    let w = |out: &mut dyn Write, s: &str| -> Result<(), Failure> {
        out.write_all(s.as_bytes())
            .map_err(|e| format!("cannot write output: {e}").into())
    };
    if let Some(ProgressAction::Reset { lesson }) = action {
        let removed = progress.reset(lesson.as_deref());
        store.save(&progress)?;
        let what = match lesson {
            Some(id) if removed => format!("reset the progress of lesson '{id}'"),
            Some(id) => format!("lesson '{id}' had no progress; nothing to reset"),
            None => "reset all progress".to_string(),
        };
        return w(out, &format!("{what} ({})\n", store.path.display()));
    }
    if json {
        let v =
            serde_json::to_value(&progress).map_err(|e| format!("cannot encode progress: {e}"))?;
        return w(out, &format!("{v}\n"));
    }
    let pack = load_pack(globals)?;
    let mut rows = Vec::new();
    for l in &pack.lessons {
        let p = progress.lessons.get(&l.id);
        let total = l.questions().count();
        let right = l
            .questions()
            .filter(|q| {
                p.and_then(|p| p.questions.get(&q.id))
                    .is_some_and(|x| x.correct)
            })
            .count();
        let steps = l.steps.len().max(1);
        let step = p.map_or(0, |p| p.step.min(steps - 1)) + 1;
        let done = if p.is_some_and(|p| p.completed) {
            "yes"
        } else {
            ""
        };
        rows.push(vec![
            l.id.clone(),
            format!("{step}/{steps}"),
            format!("{right}/{total}"),
            done.to_string(),
        ]);
    }
    for (id, p) in &progress.lessons {
        if pack.lesson(id).is_none() {
            let right = p.questions.values().filter(|q| q.correct).count();
            rows.push(vec![
                format!("{id} (not in this pack)"),
                format!("{}", p.step + 1),
                format!("{right}"),
                if p.completed {
                    "yes".into()
                } else {
                    String::new()
                },
            ]);
        }
    }
    let mut text = format!(
        "progress of {} ({})\n",
        if pack.title.is_empty() {
            &pack.id
        } else {
            &pack.title
        },
        store.path.display()
    );
    text.push_str(&report::table(
        &["lesson", "step", "questions right", "done"],
        &rows,
    ));
    w(out, &text)
}
