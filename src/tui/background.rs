//! Solving off the UI thread (gitui's asyncgit shape). A change to a live experiment asks for
//! a solve ([`Job`]); the app hands it to its solver:
//!
//! - **inline** (the default, and what the tests drive): the job runs at once inside
//!   `update`, so every frame after a key shows that key's result (deterministic snapshots);
//! - **background** ([`App::in_background`], the terminal lab): one worker thread runs the
//!   newest job of each panel. A job that is superseded before or while it runs is abandoned:
//!   its cancel flag is set, the solvers stop at their next check
//!   ([`crate::solve::with_cancel`]), and its result is never sent. Results come back on a
//!   channel; [`App::poll_background`] applies a result only if it is the one its panel waits
//!   for (`Live::pending`), so a late answer to an old slider position is dropped.
//!
//! While a panel waits, keys still move its sliders and the old chart stays, its title marked
//! "solving…".

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{self, Receiver, Sender};
use std::sync::{Arc, Condvar, Mutex};

use crate::experiment::{Experiment, Outcome, Series};
use crate::scenario::compare::RunMetrics;

use super::error::ChartError;

use super::live::{adopt, Live};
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
    pub fn run(&mut self, job: Job) -> Done {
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
        let (result, comparison) = run_all(&mut slot, job.compare);
        self.slots.push_front((job.panel, slot));
        self.slots.truncate(SLOTS);
        Done {
            panel: job.panel,
            generation: job.generation,
            result,
            comparison,
            keep_ghost: job.keep_ghost,
            clamp_page: job.clamp_page,
        }
    }
}

type Comparison = Option<Result<Vec<RunMetrics>, ChartError>>;

/// Runs the experiment and its overlays: one result (overlays merged into one time response)
/// and, for a `compare` directive, the metrics of every run.
fn run_all(
    runs: &mut [(String, Experiment)],
    compare: bool,
) -> (Result<Outcome, ChartError>, Comparison) {
    let Some(((label, experiment), overlays)) = runs.split_first_mut() else {
        return (Err(ChartError::NoExperiment), None);
    };
    let first = experiment.run().map_err(ChartError::from);
    if overlays.is_empty() && !compare {
        return (first, None);
    }
    let mut results = vec![(label.clone(), first)];
    for (label, e) in overlays.iter_mut() {
        results.push((label.clone(), e.run().map_err(ChartError::from)));
    }
    let comparison = compare.then(|| comparison_rows(experiment, &results));
    let result = if results.len() == 1 {
        results.remove(0).1
    } else {
        merge_runs(results).map(Outcome::Series)
    };
    (result, comparison)
}

/// The metrics of each run of a `compare` directive (passive first).
fn comparison_rows(
    first: &Experiment,
    runs: &[(String, Result<Outcome, ChartError>)],
) -> Result<Vec<crate::scenario::compare::RunMetrics>, ChartError> {
    use crate::scenario::compare::{metric_outputs, run_metrics, tire_loads, RunMetrics};
    let mut rows: Vec<RunMetrics> = Vec::new();
    let mech = first.system().ok().map(|(m, _)| m);
    for (label, r) in runs {
        match r {
            Ok(Outcome::Series(s)) => {
                let names: Vec<String> = s.outputs.iter().map(|o| o.0.clone()).collect();
                let mut outs = metric_outputs(&first.model.id, &names)?;
                if let Some(m) = &mech {
                    tire_loads(m, &mut outs);
                }
                let band = rows.first().map(|p| p.body_settling_band);
                rows.push(run_metrics(label, None, s, &outs, band));
            }
            Ok(_) => return Err(ChartError::run(label, ChartError::NotTimeResponse)),
            Err(e) => return Err(ChartError::run(label, e.clone())),
        }
    }
    Ok(rows)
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
                warnings.extend(s.warnings.iter().map(|w| format!("{label}: {w}")));
                let m = merged.get_or_insert_with(|| Series {
                    outputs: Vec::new(),
                    forces: Vec::new(),
                    warnings: Vec::new(),
                    final_values: Vec::new(),
                    ..s.clone()
                });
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
                let f = ChartError::run(&label, why);
                warnings.push(f.to_string());
                failed.push(f);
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

/// The queue between the UI thread and the worker.
#[derive(Default)]
struct Queue {
    /// The newest job of each panel not yet started, oldest first.
    waiting: Vec<Job>,
    /// The panel being solved and its cancel flag.
    running: Option<(u64, Arc<AtomicBool>)>,
    stop: bool,
}

type Shared = Arc<(Mutex<Queue>, Condvar)>;

/// The worker thread: takes jobs, runs them, sends the results back.
pub struct Worker {
    shared: Shared,
    done: Receiver<Done>,
}

impl Worker {
    /// Starts the worker. With a `gate` (a test hook), every job waits for one `()` on it
    /// (or for its sender to be dropped) before it runs, so a test can hold a solve in
    /// flight.
    pub fn start(gate: Option<Receiver<()>>) -> std::io::Result<Worker> {
        let shared: Shared = Arc::default();
        let (tx, rx) = mpsc::channel();
        let theirs = Arc::clone(&shared);
        std::thread::Builder::new()
            .name("solver".into())
            .spawn(move || work(&theirs, &tx, gate.as_ref()))?;
        Ok(Worker { shared, done: rx })
    }

    /// Queues a job; it replaces the panel's waiting job and cancels its running one.
    pub fn submit(&self, job: Job) {
        let (lock, wake) = &*self.shared;
        let mut q = lock.lock().unwrap_or_else(|e| e.into_inner());
        q.waiting.retain(|j| j.panel != job.panel);
        if let Some((panel, cancel)) = &q.running {
            if *panel == job.panel {
                cancel.store(true, Ordering::SeqCst);
            }
        }
        q.waiting.push(job);
        wake.notify_one();
    }
}

impl Drop for Worker {
    fn drop(&mut self) {
        let (lock, wake) = &*self.shared;
        let mut q = lock.lock().unwrap_or_else(|e| e.into_inner());
        q.stop = true;
        q.waiting.clear();
        if let Some((_, cancel)) = &q.running {
            cancel.store(true, Ordering::SeqCst);
        }
        wake.notify_one();
    }
}

fn work(shared: &Shared, tx: &Sender<Done>, gate: Option<&Receiver<()>>) {
    let (lock, wake) = &**shared;
    let mut runner = Runner::default();
    loop {
        let (job, cancel) = {
            let mut q = lock.lock().unwrap_or_else(|e| e.into_inner());
            while q.waiting.is_empty() && !q.stop {
                q = wake.wait(q).unwrap_or_else(|e| e.into_inner());
            }
            if q.stop {
                return;
            }
            let job = q.waiting.remove(0);
            let cancel = Arc::new(AtomicBool::new(false));
            q.running = Some((job.panel, Arc::clone(&cancel)));
            (job, cancel)
        };
        if let Some(g) = gate {
            // Err: the test dropped the gate, nothing holds the solves any more
            let _ = g.recv();
        }
        let done = if cancel.load(Ordering::SeqCst) {
            None
        } else {
            let flag = Arc::clone(&cancel);
            let (panel, generation) = (job.panel, job.generation);
            let (keep_ghost, clamp_page) = (job.keep_ghost, job.clamp_page);
            let run = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                crate::solve::with_cancel(flag, || runner.run(job))
            }));
            Some(run.unwrap_or_else(|_| {
                // a panic may leave a slot half-updated: start the cache afresh
                runner = Runner::default();
                Done {
                    panel,
                    generation,
                    result: Err(ChartError::Panicked),
                    comparison: None,
                    keep_ghost,
                    clamp_page,
                }
            }))
        };
        lock.lock().unwrap_or_else(|e| e.into_inner()).running = None;
        let superseded = cancel.load(Ordering::SeqCst);
        if let Some(d) = done.filter(|_| !superseded) {
            if tx.send(d).is_err() {
                return;
            }
        }
    }
}

/// Where the app's solves run.
pub enum Solver {
    Inline(Runner),
    Background(Worker),
    /// Somewhere outside the app runs the jobs (the classroom's worker pool, shared by every
    /// session): jobs go to `submit`, results come back on `done`.
    Shared {
        submit: Box<dyn Fn(Job) + Send>,
        done: Receiver<Done>,
    },
}

impl Solver {
    /// Where results arrive (none when solving inline).
    fn results(&self) -> Option<&Receiver<Done>> {
        match self {
            Solver::Inline(_) => None,
            Solver::Background(w) => Some(&w.done),
            Solver::Shared { done, .. } => Some(done),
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
            Solver::Background(_) => "Solver::Background",
            Solver::Shared { .. } => "Solver::Shared",
        })
    }
}

/// Every live experiment on the screen stack (the sandbox's, each lesson page's).
fn lives_mut(screens: &mut [Screen]) -> impl Iterator<Item = &mut Live> {
    screens
        .iter_mut()
        .flat_map(|s| -> Box<dyn Iterator<Item = &mut Live>> {
            match s {
                Screen::Lab(l) => Box::new(std::iter::once(&mut l.live)),
                Screen::Lesson(v) => Box::new(
                    v.live
                        .iter_mut()
                        .map(|x| &mut x.1)
                        .chain(v.waiting_lives.iter_mut().map(|x| &mut x.1)),
                ),
                Screen::Home(_) => Box::new(std::iter::empty()),
            }
        })
}

impl App {
    /// From now on, solves run on a worker thread (the terminal lab). A failure to start
    /// the thread leaves the app solving inline.
    pub fn in_background(mut self) -> App {
        if let Ok(w) = Worker::start(None) {
            self.solver = Solver::Background(w);
        }
        self
    }

    /// [`App::in_background`] with the worker's test hook (see [`Worker::start`]); feature
    /// `test-hooks` only.
    #[cfg(feature = "test-hooks")]
    pub fn in_background_gated(mut self, gate: Option<Receiver<()>>) -> App {
        if let Ok(w) = Worker::start(gate) {
            self.solver = Solver::Background(w);
        }
        self
    }

    /// From now on, solves go to `solver` (the classroom's shared pool).
    pub fn with_solver(mut self, solver: Solver) -> App {
        self.solver = solver;
        self
    }

    /// Hands every asked-for solve to the solver (inline: runs and applies it now).
    pub(crate) fn dispatch(&mut self) {
        let App {
            screens, solver, ..
        } = self;
        for live in lives_mut(screens) {
            let Some(job) = live.request.take() else {
                continue;
            };
            match solver {
                Solver::Inline(runner) => {
                    let done = runner.run(job);
                    live.apply(done);
                }
                Solver::Background(w) => w.submit(job),
                Solver::Shared { submit, .. } => submit(job),
            }
        }
    }

    fn apply(&mut self, done: Done) -> bool {
        match lives_mut(&mut self.screens).find(|l| l.id == done.panel) {
            Some(live) => live.apply(done),
            // the panel is gone (its page was left)
            None => false,
        }
    }

    /// Applies the finished solves; true if the screen should be redrawn.
    pub fn poll_background(&mut self) -> bool {
        let mut results = Vec::new();
        let mut lost = false;
        if let Some(done) = self.solver.results() {
            loop {
                match done.try_recv() {
                    Ok(d) => results.push(d),
                    Err(mpsc::TryRecvError::Empty) => break,
                    Err(mpsc::TryRecvError::Disconnected) => {
                        lost = true;
                        break;
                    }
                }
            }
        }
        let mut redraw = false;
        for d in results {
            redraw |= self.apply(d);
        }
        if lost {
            redraw |= self.lose_worker();
        }
        redraw
    }

    /// The worker is gone (it cannot be, short of a bug): solve inline from now on.
    fn lose_worker(&mut self) -> bool {
        self.solver = Solver::default();
        let mut waiting = false;
        for live in lives_mut(&mut self.screens) {
            if live.pending.is_some() {
                waiting = true;
                live.solve();
            }
        }
        self.dispatch();
        waiting
    }

    /// A solve is in flight: the run loop should wake within ~10 ms to apply it.
    pub fn busy(&self) -> bool {
        self.screens.iter().any(|s| match s {
            Screen::Lab(l) => l.live.pending.is_some(),
            Screen::Lesson(v) => v
                .live
                .iter()
                .chain(v.waiting_lives.iter())
                .any(|x| x.1.pending.is_some()),
            Screen::Home(_) => false,
        })
    }

    /// Blocks until no solve is in flight, applying each result (tests and benchmarks).
    pub fn settle(&mut self) {
        while self.busy() {
            let next = match self.solver.results() {
                Some(done) => done.recv(),
                None => return,
            };
            match next {
                Ok(d) => {
                    self.apply(d);
                }
                Err(_) => {
                    self.lose_worker();
                }
            }
        }
    }
}
