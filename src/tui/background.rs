//! Solving off the UI thread (gitui's asyncgit shape). A change to a live experiment asks for
//! a solve ([`Job`]); the app hands it to its solver:
//!
//! - **inline** (the default, and what the tests drive): the job runs at once inside
//!   `update`, so every frame after a key shows that key's result (deterministic snapshots);
//! - **pooled** ([`App::in_background`], the terminal lab; [`Solver::shared`], the
//!   classroom): the job goes to the jobs service ([`crate::jobs`]), which runs the newest
//!   job of each panel and cancels a superseded one (its [`crate::cancel::Token`]; the
//!   solvers stop at their next check). Results come back on the session's channel;
//!   [`App::poll_background`] applies a result only if it is the one its panel waits for
//!   (`Live::pending`), so a late answer to an old slider position is dropped, and a
//!   cancelled job is dropped without a message.
//!
//! While a panel waits, keys still move its sliders and the old chart stays, its title marked
//! "solving…". What the pool runs is a [`Work`]: a chart's solve, or a lesson page's numbers
//! and answers ([`super::numbers`]).

use std::collections::{HashMap, HashSet, VecDeque};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::Receiver;

use crate::cancel::{Cancelled, Token};
use crate::experiment::{Experiment, NonlinearEvent, Outcome, Series, Warning};
use crate::jobs::{self, Finished, Priority, Report};
use crate::scenario::compare::RunMetrics;

use super::error::ChartError;

use super::live::{adopt, Live};
use super::screens::lesson::LessonView;
use super::state::{App, Screen};

static IDS: AtomicU64 = AtomicU64::new(1);

/// A number unique in the process (panel ids and solve generations).
pub fn next_id() -> u64 {
    IDS.fetch_add(1, Ordering::Relaxed)
}

/// One solve of a panel: its runs (the experiment, then overlays), labelled.
#[derive(Debug, Clone)]
pub struct Job {
    pub panel: u64,
    pub generation: u64,
    pub runs: Vec<(String, Experiment)>,
    /// A `compare` directive: also compute the metrics table.
    pub compare: bool,
    pub keep_ghost: bool,
    pub clamp_page: bool,
}

/// The result of a job, for [`Live::apply`].
#[derive(Debug, Clone)]
pub struct Done {
    pub panel: u64,
    pub generation: u64,
    pub result: Result<Outcome, ChartError>,
    pub comparison: Option<Result<Vec<RunMetrics>, ChartError>>,
    pub keep_ghost: bool,
    pub clamp_page: bool,
}

/// How many panels keep their experiments (and so their sampled roads) between solves.
const SLOTS: usize = 8;

/// Runs jobs. It keeps each recent panel's experiments so that a slider move reuses the
/// sampled road (an experiment caches it; a job's copies come without it).
#[derive(Debug, Default)]
pub struct Runner {
    slots: VecDeque<(u64, Vec<(String, Experiment)>)>,
}

impl Runner {
    /// Runs a job to the end (nobody cancels it).
    pub fn run(&mut self, job: Job) -> Done {
        match self.solve(job, &Token::never()) {
            Ok(done) => done,
            // unreachable with a token nobody can cancel
            Err(Cancelled) => Done::cancelled(),
        }
    }

    /// Runs a job until `token` is cancelled.
    pub fn solve(&mut self, job: Job, token: &Token) -> Result<Done, Cancelled> {
        let at = self.slots.iter().position(|(p, _)| *p == job.panel);
        let mut slot = match at.and_then(|i| self.slots.remove(i)) {
            Some((_, mut runs)) => {
                runs.truncate(job.runs.len());
                for (i, (label, e)) in job.runs.into_iter().enumerate() {
                    match runs.get_mut(i) {
                        Some(r) => {
                            r.0 = label;
                            adopt(&mut r.1, e);
                        }
                        None => runs.push((label, e)),
                    }
                }
                runs
            }
            None => job.runs,
        };
        let ran = run_all(&mut slot, job.compare, token);
        self.slots.push_front((job.panel, slot));
        self.slots.truncate(SLOTS);
        let (result, comparison) = ran?;
        Ok(Done {
            panel: job.panel,
            generation: job.generation,
            result,
            comparison,
            keep_ghost: job.keep_ghost,
            clamp_page: job.clamp_page,
        })
    }
}

impl Done {
    /// A placeholder for a job that produced nothing (applied by no panel: generation 0).
    fn cancelled() -> Done {
        Done::failed(0, 0, ChartError::NotSolved)
    }

    /// The result of the solve `generation` of `panel` that failed with `why`.
    fn failed(panel: u64, generation: u64, why: ChartError) -> Done {
        Done {
            panel,
            generation,
            result: Err(why),
            comparison: None,
            keep_ghost: true,
            clamp_page: false,
        }
    }
}

/// One run; a cancel is `Err(Cancelled)`, never a chart error.
fn run_one(e: &mut Experiment, token: &Token) -> Result<Result<Outcome, ChartError>, Cancelled> {
    match e.run_cancellable(token) {
        Err(err) if err.is_cancelled() => Err(Cancelled),
        r => {
            token.check()?;
            Ok(r.map_err(ChartError::from))
        }
    }
}

type Comparison = Option<Result<Vec<RunMetrics>, ChartError>>;

/// Runs the experiment and its overlays: one result (overlays merged into one time response)
/// and, for a `compare` directive, the metrics of every run.
fn run_all(
    runs: &mut [(String, Experiment)],
    compare: bool,
    token: &Token,
) -> Result<(Result<Outcome, ChartError>, Comparison), Cancelled> {
    let Some(((label, experiment), overlays)) = runs.split_first_mut() else {
        return Ok((Err(ChartError::NoExperiment), None));
    };
    let first = run_one(experiment, token)?;
    if overlays.is_empty() && !compare {
        return Ok((first, None));
    }
    let mut results = vec![(label.clone(), first)];
    for (label, e) in overlays.iter_mut() {
        results.push((label.clone(), run_one(e, token)?));
    }
    let comparison = compare.then(|| comparison_rows(experiment, &results));
    let result = if results.len() == 1 {
        results.remove(0).1
    } else {
        merge_runs(results).map(Outcome::Series)
    };
    Ok((result, comparison))
}

/// The metrics of each run of a `compare` directive (passive first): the command line's
/// `compare` path, [`crate::scenario::compare::measure`].
fn comparison_rows(
    first: &Experiment,
    runs: &[(String, Result<Outcome, ChartError>)],
) -> Result<Vec<crate::scenario::compare::RunMetrics>, ChartError> {
    let series = runs.iter().map(|(label, r)| match r {
        Ok(Outcome::Series(s)) => Ok(crate::scenario::compare::Run {
            label,
            controller: None,
            series: s,
        }),
        Ok(_) => Err(ChartError::run(label, ChartError::NotTimeResponse)),
        Err(e) => Err(ChartError::run(label, e.clone())),
    });
    Ok(crate::scenario::compare::measure(first, &series.collect::<Result<Vec<_>, _>>()?)?.runs)
}

/// `y(t)` sampled at `t` and interpolated linearly at each of `at` (held at the ends).
fn resample(t: &[f64], y: &[f64], at: &[f64]) -> Vec<f64> {
    let n = t.len().min(y.len());
    if n == 0 {
        return vec![0.0; at.len()];
    }
    at.iter()
        .map(|&x| {
            let k = t[..n].partition_point(|v| *v < x);
            if k == 0 {
                y[0]
            } else if k >= n {
                y[n - 1]
            } else {
                let (t0, t1) = (t[k - 1], t[k]);
                let u = if t1 > t0 { (x - t0) / (t1 - t0) } else { 0.0 };
                y[k - 1] + u * (y[k] - y[k - 1])
            }
        })
        .collect()
}

/// Merges overlaid runs into one time response: each output is renamed `name (label)`;
/// a run that fails becomes a warning, so the others still show.
fn merge_runs(runs: Vec<(String, Result<Outcome, ChartError>)>) -> Result<Series, ChartError> {
    let mut merged: Option<Series> = None;
    let mut warnings = Vec::new();
    let mut failed = Vec::new();
    for (label, r) in runs {
        match r {
            Ok(Outcome::Series(s)) => {
                warnings.extend(s.warnings.iter().map(|w| Warning::Run {
                    label: label.clone(),
                    warning: Box::new(w.clone()),
                }));
                let m = merged.get_or_insert_with(|| Series {
                    outputs: Vec::new(),
                    forces: Vec::new(),
                    warnings: Vec::new(),
                    final_values: Vec::new(),
                    nonlinear_events: Vec::new(),
                    power: Vec::new(),
                    ..s.clone()
                });
                // a nonlinear run's lift-offs and stop contacts, its element named with the
                // run's label ("tyre (nonlinear)"), so the chart can say whose they are
                m.nonlinear_events
                    .extend(s.nonlinear_events.iter().map(|e| NonlinearEvent {
                        element: format!("{} ({label})", e.element),
                        ..e.clone()
                    }));
                m.power
                    .extend(s.power.iter().map(|(n, w)| (format!("{n} ({label})"), *w)));
                // one time axis for all: the first run's; a run sampled at other times (an
                // adaptive rk45 fallback) is interpolated onto it
                let same = s.t == m.t;
                let on_axis = |y: Vec<f64>| if same { y } else { resample(&s.t, &y, &m.t) };
                for ((name, unit, y), f) in s.outputs.into_iter().zip(s.final_values) {
                    let y = on_axis(y);
                    m.outputs.push((format!("{name} ({label})"), unit, y));
                    m.final_values.push(f);
                }
                let forces: Vec<(String, Vec<f64>)> = s
                    .forces
                    .into_iter()
                    .map(|(n, f)| (format!("{n} ({label})"), on_axis(f)))
                    .collect();
                m.forces.extend(forces);
            }
            other => {
                let why = match other {
                    Err(e) => e,
                    Ok(_) => ChartError::NotTimeResponse,
                };
                warnings.push(Warning::RunFailed {
                    label: label.clone(),
                    why: why.to_string(),
                });
                failed.push(ChartError::run(&label, why));
            }
        }
    }
    match merged {
        Some(mut m) => {
            m.warnings = warnings;
            Ok(m)
        }
        // no run gave a series, so the warnings are the failures: the same text
        None => Err(ChartError::NoRun(failed)),
    }
}

/// What the jobs service runs for the lab: a chart's solve, or a lesson's numbers.
#[derive(Debug, Clone)]
pub enum Work {
    Chart(Job),
    Numbers(super::numbers::NumberJob),
}

/// What comes back.
#[derive(Debug, Clone)]
pub enum Computed {
    Chart(Box<Done>),
    Numbers(super::numbers::NumberDone),
}

impl jobs::Worker for Runner {
    type Job = Work;
    type Output = Computed;
    fn run(&mut self, job: Work, token: &Token) -> Result<Computed, Cancelled> {
        match job {
            Work::Chart(j) => self.solve(j, token).map(|d| Computed::Chart(Box::new(d))),
            Work::Numbers(j) => j.run(token).map(Computed::Numbers),
        }
    }
}

/// The jobs service's pool as the lab uses it (the classroom's, shared by every session).
pub type SharedPool = jobs::Pool<Runner>;

/// Where the app's solves run.
pub enum Solver {
    Inline(Runner),
    /// The jobs service: a session's client, and the pool itself when the app owns it (the
    /// terminal lab) rather than shares it (the classroom).
    Pooled {
        client: jobs::Client<Runner>,
        own: Option<SharedPool>,
        /// The panels with a job in flight, each with its newest job's tag (a panel that
        /// leaves the screen is cancelled).
        in_flight: HashMap<u64, u64>,
    },
}

impl Solver {
    /// A solver whose jobs go to `pool` as session `session`.
    pub fn shared(pool: &SharedPool, session: u64) -> Solver {
        Solver::Pooled {
            client: pool.client(session),
            own: None,
            in_flight: HashMap::new(),
        }
    }

    /// Where results arrive (none when solving inline).
    fn results(&self) -> Option<&Receiver<Report<Computed>>> {
        match self {
            Solver::Inline(_) => None,
            Solver::Pooled { client, .. } => Some(client.results()),
        }
    }
}

impl Default for Solver {
    fn default() -> Solver {
        Solver::Inline(Runner::default())
    }
}

impl std::fmt::Debug for Solver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Solver::Inline(_) => "Solver::Inline",
            Solver::Pooled { own: Some(_), .. } => "Solver::Pooled (own pool)",
            Solver::Pooled { own: None, .. } => "Solver::Pooled (shared pool)",
        })
    }
}

impl App {
    /// From now on, solves run on a worker thread (the terminal lab). A failure to start
    /// the thread leaves the app solving inline.
    pub fn in_background(mut self) -> App {
        if let Ok(pool) = SharedPool::start(1) {
            self.solver = Solver::Pooled {
                client: pool.client(0),
                own: Some(pool),
                in_flight: HashMap::new(),
            };
        }
        self
    }

    /// [`App::in_background`] with the worker held by a test gate (see [`jobs::Gate`]);
    /// feature `test-hooks` only.
    #[cfg(feature = "test-hooks")]
    pub fn in_background_gated(mut self, gate: Option<Receiver<()>>) -> App {
        if let Ok(pool) = SharedPool::start_gated(1, gate.map(jobs::Gate::on)) {
            self.solver = Solver::Pooled {
                client: pool.client(0),
                own: Some(pool),
                in_flight: HashMap::new(),
            };
        }
        self
    }

    /// From now on, solves go to `solver` (the classroom's shared pool).
    pub fn with_solver(mut self, solver: Solver) -> App {
        self.solver = solver;
        self
    }

    /// Hands every asked-for solve to the solver (inline: runs and applies it now), and
    /// cancels the jobs of panels no longer on the screen stack (a page left).
    pub(crate) fn dispatch(&mut self) {
        let App {
            screens,
            solver,
            pack,
            progress,
            ..
        } = self;
        let mut save = false;
        let mut asked: Vec<(u64, u64, Priority, Work)> = Vec::new();
        for (live, priority) in lives_mut(screens) {
            if let Some(job) = live.request.take() {
                asked.push((job.panel, job.generation, priority, Work::Chart(job)));
            }
        }
        for view in lessons_mut(screens) {
            for (job, priority) in view.take_number_jobs() {
                asked.push((job.panel, job.generation, priority, Work::Numbers(job)));
            }
        }
        match solver {
            Solver::Inline(runner) => {
                for (panel, tag, _, work) in asked {
                    let c = match jobs::run_here(runner, work, &Token::never()) {
                        Finished::Done(c) => c,
                        Finished::Panicked => panicked(screens, panel, tag),
                        Finished::Cancelled => continue,
                    };
                    save |= apply_to(screens, pack.as_deref(), progress, c).1;
                }
            }
            Solver::Pooled {
                client, in_flight, ..
            } => {
                for (panel, tag, priority, work) in asked {
                    in_flight.insert(panel, tag);
                    client.submit(panel, tag, priority, work);
                }
                let alive = panel_ids(screens);
                in_flight.retain(|p, _| {
                    let keep = alive.contains(p);
                    if !keep {
                        client.cancel(*p);
                    }
                    keep
                });
            }
        }
        if save {
            self.save();
        }
    }

    fn apply(&mut self, report: Report<Computed>) -> bool {
        if let Solver::Pooled { in_flight, .. } = &mut self.solver {
            // a superseded job's report leaves its panel's newest job in flight
            if in_flight.get(&report.panel) == Some(&report.tag) {
                in_flight.remove(&report.panel);
            }
        }
        let c = match report.outcome {
            Finished::Done(c) => c,
            // superseded, or its page was left: nothing to show, nothing went wrong
            Finished::Cancelled => return false,
            Finished::Panicked => panicked(&self.screens, report.panel, report.tag),
        };
        let (taken, save) = apply_to(
            &mut self.screens,
            self.pack.as_deref(),
            &mut self.progress,
            c,
        );
        if save {
            self.save();
        }
        taken
    }

    /// Applies the finished solves; true if the screen should be redrawn.
    pub fn poll_background(&mut self) -> bool {
        let mut results = Vec::new();
        if let Some(done) = self.solver.results() {
            while let Ok(d) = done.try_recv() {
                results.push(d);
            }
        }
        let mut redraw = false;
        for d in results {
            redraw |= self.apply(d);
        }
        if redraw {
            self.dispatch();
        }
        redraw
    }

    /// A solve or a number is in flight: the run loop should wake within ~10 ms to apply it.
    pub fn busy(&self) -> bool {
        self.screens.iter().any(|s| match s {
            Screen::Lab(l) => l.live.pending.is_some(),
            Screen::Lesson(v) => {
                v.live
                    .iter()
                    .chain(v.waiting_lives.iter())
                    .any(|x| x.1.pending.is_some())
                    || v.computing()
            }
            Screen::Home(_) => false,
        })
    }

    /// Blocks until no solve is in flight, applying each result (tests and benchmarks).
    pub fn settle(&mut self) {
        while self.busy() {
            let next = match self.solver.results() {
                Some(done) => done.recv_timeout(std::time::Duration::from_secs(600)),
                None => return,
            };
            match next {
                Ok(d) => {
                    if self.apply(d) {
                        self.dispatch();
                    }
                }
                // nothing for ten minutes: the pool is gone (cannot be, short of a bug)
                Err(_) => return,
            }
        }
    }
}

/// Every live experiment on the screen stack (the sandbox's, each lesson page's), with the
/// priority of its solves: the one on screen is a chart, the others hidden.
fn lives_mut(screens: &mut [Screen]) -> impl Iterator<Item = (&mut Live, Priority)> {
    let top = screens.len().saturating_sub(1);
    screens.iter_mut().enumerate().flat_map(
        move |(i, s)| -> Box<dyn Iterator<Item = (&mut Live, Priority)>> {
            let shown = if i == top {
                Priority::Chart
            } else {
                Priority::Hidden
            };
            match s {
                Screen::Lab(l) => Box::new(std::iter::once((&mut l.live, shown))),
                Screen::Lesson(v) => Box::new(
                    v.live.iter_mut().map(move |x| (&mut x.1, shown)).chain(
                        v.waiting_lives
                            .iter_mut()
                            .map(|x| (&mut x.1, Priority::Hidden)),
                    ),
                ),
                Screen::Home(_) => Box::new(std::iter::empty()),
            }
        },
    )
}

/// Every lesson page on the screen stack.
fn lessons_mut(screens: &mut [Screen]) -> impl Iterator<Item = &mut LessonView> {
    screens.iter_mut().filter_map(|s| match s {
        Screen::Lesson(v) => Some(&mut **v),
        _ => None,
    })
}

/// The panels on the screen stack (charts, pages' numbers, questions).
fn panel_ids(screens: &mut [Screen]) -> HashSet<u64> {
    let mut ids: HashSet<u64> = lives_mut(screens).map(|(l, _)| l.id).collect();
    for v in lessons_mut(screens) {
        ids.extend(v.number_panels());
    }
    ids
}

/// Hands a result to the panel it belongs to: (a panel took it, the progress record
/// changed: an answer was graded).
fn apply_to(
    screens: &mut [Screen],
    pack: Option<&crate::lesson::Pack>,
    progress: &mut crate::lesson::progress::Progress,
    c: Computed,
) -> (bool, bool) {
    match c {
        Computed::Chart(done) => match lives_mut(screens).find(|(l, _)| l.id == done.panel) {
            Some((live, _)) => (live.apply(*done), false),
            // the panel is gone (its page was left)
            None => (false, false),
        },
        Computed::Numbers(done) => {
            for v in lessons_mut(screens) {
                let id = pack
                    .and_then(|p| p.lessons.get(v.lesson))
                    .map(|l| l.id.clone())
                    .unwrap_or_default();
                let (taken, save) = v.apply_numbers(&done, &id, progress);
                if taken {
                    return (true, save);
                }
            }
            (false, false)
        }
    }
}

/// The result of a job that panicked, for its panel.
fn panicked(screens: &[Screen], panel: u64, tag: u64) -> Computed {
    let numbers = screens.iter().any(|s| match s {
        Screen::Lesson(v) => v.number_panels().any(|p| p == panel),
        _ => false,
    });
    if numbers {
        Computed::Numbers(super::numbers::NumberDone::panicked(panel, tag))
    } else {
        Computed::Chart(Box::new(Done::failed(panel, tag, ChartError::Panicked)))
    }
}
