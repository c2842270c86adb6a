//! A live experiment (the sandbox's chart, or a lesson directive's): its typed scenario, the
//! experiments built from it, its sliders, its latest result and the view state of its chart.
//! A slider move sets that slider in the scenario ([`crate::scenario::Scenario::set`]); a
//! solve asks only for the outputs of the page on screen.

use crate::experiment::{Experiment, Kind, Outcome, Series};
use crate::lesson::ChartSpec;
use crate::scenario::Scenario;
use std::sync::Arc;

use super::background::{next_id, Done, Job, Runner};
use super::error::ChartError;
use super::side_view::SideView;
use super::sliders::{self, Slider, Target};

/// Time-window zoom levels: the fraction of the simulated time shown.
pub const ZOOMS: [f64; 6] = [1.0, 0.5, 0.25, 0.1, 0.05, 0.02];

/// A live experiment: an experiment, its sliders and its latest result. The sandbox has one;
/// a lesson's chart or modes directive has its own.
#[derive(Debug, Clone)]
pub struct Live {
    pub experiment: Experiment,
    /// The sliders; each one's `value` is where it is now.
    pub sliders: Vec<Slider>,
    /// Where each slider goes back to on `r` / `R` (aligned with `sliders`).
    pub defaults: Vec<f64>,
    /// The focused slider.
    pub focus: usize,
    /// The latest result, or why there is none.
    pub result: Result<Outcome, ChartError>,
    /// The result before the last slider move, drawn faintly.
    pub ghost: Option<Outcome>,
    /// Output page of a time response (see [`output_pages`]).
    pub page: usize,
    /// Index into [`ZOOMS`].
    pub zoom: usize,
    /// The selected mode of the modes view.
    pub mode: usize,
    /// Text being typed into the focused slider.
    pub edit: Option<String>,
    /// A message under the sliders: (text, is an error).
    pub message: Option<(String, bool)>,
    pub geometry: SideView,
    /// The typed plan (a lesson chart, the sandbox): a slider move sets its value in the
    /// scenario and the experiments are rebuilt from it.
    pub scenario: Option<Box<Scenario>>,
    /// The slider values last set in `scenario` (a solve sets only the ones that moved).
    applied: Vec<Option<f64>>,
    /// Every output a time response of this panel can draw, `(name, unit)` in order (the
    /// chart's `outputs`, or all of the model's): the pages are made of them, and a solve asks
    /// only for the outputs of the page on screen. Empty: unknown (pages then come from the
    /// result, and a solve asks for every output).
    pub drawable: Vec<(String, String)>,
    /// Further experiments overlaid on the first (other methods, or controllers): their
    /// outputs are merged into one time response, labelled.
    pub overlays: Vec<(String, Experiment)>,
    /// The label of the first experiment when there are overlays ("exact", "passive").
    pub label: String,
    /// A `compare` directive: the metrics table of every run, or why there is none.
    pub compare: bool,
    pub comparison: Option<Result<Vec<crate::scenario::compare::RunMetrics>, ChartError>>,
    /// Which panel this is, for the solve worker (unique in the process).
    pub id: u64,
    /// The solve this panel waits for (the newest asked): while it is set, the chart on
    /// screen is stale and its title says "solving…". Older solves are never applied.
    pub pending: Option<u64>,
    /// A solve asked for by the last change and not yet handed to the solver.
    pub(crate) request: Option<Job>,
    /// Curves pinned with `P` (at most [`MAX_PINS`]): the slider values as a legend label and
    /// the result at them.
    pub pins: Vec<(String, Outcome)>,
    /// The reading cursor (`,` `.`), as a fraction 0..=1 of the chart's x range; None: hidden.
    pub cursor: Option<f64>,
    /// The pole plane is shown instead of the chart (`l`, experiments with controllers).
    pub show_poles: bool,
    /// The poles and root locus at the current values, computed while `show_poles`.
    pub poles: Option<super::poles::Poles>,
    /// What a question of the page hides now (`"modes"`, `"peaks"`, `"metrics"`,
    /// `"compare"`): set by the lesson screen, consulted by the renderers ([`Live::hides`]).
    pub hidden: Vec<String>,
}

/// How many curves can be pinned.
pub const MAX_PINS: usize = 6;

/// Takes the parameters and kind of `src` into `dst`, keeping `dst`'s cached road samples
/// when the model is the same (a slider move changes parameters, never the road).
pub(crate) fn adopt(dst: &mut Experiment, src: Experiment) {
    if Arc::ptr_eq(&dst.model, &src.model) {
        dst.params = src.params;
        dst.kind = src.kind;
    } else {
        *dst = src;
    }
}

impl Live {
    /// A live experiment whose sliders start at their values and reset to them.
    pub fn new(experiment: Experiment, sliders: Vec<Slider>) -> Live {
        let mut live = Live::unsolved(experiment, sliders);
        live.solve_with(false, false);
        live
    }

    /// [`Live::new`] without asking for a solve.
    fn unsolved(experiment: Experiment, sliders: Vec<Slider>) -> Live {
        Live {
            experiment,
            defaults: sliders.iter().map(|s| s.value).collect(),
            sliders,
            focus: 0,
            result: Err(ChartError::NotSolved),
            ghost: None,
            page: 0,
            zoom: 0,
            mode: 0,
            edit: None,
            message: None,
            geometry: SideView::default(),
            scenario: None,
            applied: Vec::new(),
            drawable: Vec::new(),
            overlays: Vec::new(),
            label: String::new(),
            compare: false,
            comparison: None,
            id: next_id(),
            pending: None,
            request: None,
            pins: Vec::new(),
            cursor: None,
            show_poles: false,
            poles: None,
            hidden: Vec::new(),
        }
    }

    /// True while a question of the page hides `what` of this experiment (until answered).
    pub fn hides(&self, what: &str) -> bool {
        self.hidden.iter().any(|h| h == what)
    }

    /// Shows why the experiment cannot be computed, dropping any solve asked for.
    pub fn fail(&mut self, why: impl Into<ChartError>) {
        self.result = Err(why.into());
        self.pending = None;
        self.request = None;
    }

    /// Solves the asked-for experiment on this thread now (a live built outside an app).
    pub fn solve_here(&mut self) {
        if let Some(job) = self.request.take() {
            let done = Runner::default().run(job);
            self.apply(done);
        }
    }

    /// Pushes the slider values into the experiment and asks for a solve; the previous
    /// result becomes the ghost when it arrives.
    pub fn solve(&mut self) {
        self.solve_with(true, false);
    }

    /// [`Live::solve`]; `keep_ghost` false drops the ghost (a new experiment), `clamp_page`
    /// keeps the output page in range of the new result.
    pub(crate) fn solve_with(&mut self, keep_ghost: bool, clamp_page: bool) {
        if self.scenario.is_some() {
            if let Err(e) = self.rebuild_runs() {
                self.fail(e);
                return;
            }
        }
        for s in self.sliders.iter().filter(|_| self.scenario.is_none()) {
            match &s.target {
                Target::Param(name) => {
                    if let Err(e) = self.experiment.set(name, s.value) {
                        self.fail(e);
                        return;
                    }
                }
                Target::Dt => {
                    if let Kind::Simulate(sim) = &mut self.experiment.kind {
                        sim.dt = s.value;
                    }
                }
                Target::Gain(_) => {}
            }
        }
        if let Some(names) = self.wanted_outputs() {
            let runs = std::iter::once(&mut self.experiment)
                .chain(self.overlays.iter_mut().map(|o| &mut o.1));
            for e in runs {
                if let Kind::Simulate(sim) = &mut e.kind {
                    sim.outputs.clone_from(&names);
                }
            }
        }
        self.geometry = SideView::of(&self.experiment.model, &self.experiment.params);
        let generation = next_id();
        let mut runs = vec![(self.label.clone(), self.experiment.clone())];
        runs.extend(self.overlays.iter().cloned());
        self.request = Some(Job {
            panel: self.id,
            generation,
            runs,
            compare: self.compare,
            keep_ghost,
            clamp_page,
        });
        self.pending = Some(generation);
    }

    /// Sets the sliders that moved in the scenario and rebuilds the experiment and its
    /// overlays from it (keeping their cached roads).
    fn rebuild_runs(&mut self) -> Result<(), ChartError> {
        let Some(scenario) = self.scenario.as_mut() else {
            return Ok(());
        };
        self.applied.resize(self.sliders.len(), None);
        for (i, s) in self.sliders.iter().enumerate() {
            if self.applied[i] != Some(s.value) {
                self.applied[i] = None;
                scenario.set(i, s.value)?;
                self.applied[i] = Some(s.value);
            }
        }
        let mut it = scenario.experiments().into_iter();
        let Some((label, first)) = it.next() else {
            return Err(ChartError::NoExperiment);
        };
        self.label = label;
        adopt(&mut self.experiment, first);
        let rest: Vec<(String, Experiment)> = it.collect();
        self.overlays.truncate(rest.len());
        for (i, (label, e)) in rest.into_iter().enumerate() {
            match self.overlays.get_mut(i) {
                Some(slot) => {
                    slot.0 = label;
                    adopt(&mut slot.1, e);
                }
                None => self.overlays.push((label, e)),
            }
        }
        Ok(())
    }

    /// Applies a finished solve if it is the one this panel waits for; true if it was.
    pub(crate) fn apply(&mut self, done: Done) -> bool {
        if done.panel != self.id || self.pending != Some(done.generation) {
            return false;
        }
        self.pending = None;
        if let Some(c) = done.comparison {
            self.comparison = Some(c);
        }
        let previous = std::mem::replace(&mut self.result, Err(ChartError::NotSolved));
        match done.result {
            Ok(outcome) => {
                if let Ok(p) = previous {
                    if std::mem::discriminant(&p) == std::mem::discriminant(&outcome) {
                        self.ghost = Some(p);
                    }
                }
                self.result = Ok(outcome);
            }
            Err(e) => {
                if let Ok(p) = previous {
                    self.ghost = Some(p);
                }
                self.result = Err(e);
            }
        }
        if !done.keep_ghost {
            self.ghost = None;
        }
        if done.clamp_page {
            self.page = self.page.min(self.page_count().saturating_sub(1));
        }
        self.refresh_poles();
        true
    }

    /// Recomputes the poles and the root locus at the current values while the pole plane is
    /// shown (after a solve, a focus change, `l`).
    pub fn refresh_poles(&mut self) {
        self.poles = if self.show_poles {
            super::poles::of(self)
        } else {
            None
        };
    }

    /// The live experiment of a lesson directive.
    pub fn from_spec(spec: &ChartSpec) -> Result<Live, ChartError> {
        let mut live = Live::from_spec_as(spec, false)?;
        live.solve_here();
        Ok(live)
    }

    /// [`Live::from_spec`] with the solve asked for, not done (the app's solver does it);
    /// `compare` makes it a `compare` directive (metrics table).
    pub fn from_spec_as(spec: &ChartSpec, compare: bool) -> Result<Live, ChartError> {
        Live::of_scenario(spec.scenario()?, compare)
    }

    /// The live experiment of a scenario, its sliders starting at the scenario's values and
    /// resetting to them; the solve is asked for, not done.
    pub fn of_scenario(scenario: Scenario, compare: bool) -> Result<Live, ChartError> {
        let sliders: Vec<Slider> = scenario
            .sliders
            .iter()
            .cloned()
            .map(sliders::normalized)
            .collect();
        let mut first = scenario.experiments();
        if first.is_empty() {
            return Err(ChartError::NoExperiment);
        }
        let (label, experiment) = first.remove(0);
        let mut live = Live::unsolved(experiment, sliders);
        live.label = label;
        live.compare = compare;
        live.overlays = first;
        live.scenario = Some(Box::new(scenario));
        live.drawable = drawable(&live.experiment);
        live.solve_with(false, false);
        Ok(live)
    }

    /// Replaces the scenario (a new choice of experiment), keeping the sliders: every value
    /// is set in it at the next solve.
    pub fn set_scenario(&mut self, scenario: Scenario) {
        self.drawable = match scenario.experiments().first() {
            Some((_, e)) => drawable(e),
            None => Vec::new(),
        };
        self.scenario = Some(Box::new(scenario));
        self.applied.clear();
    }

    /// Shows the next output page (`o`), solving for its outputs.
    pub fn next_page(&mut self) {
        self.page = (self.page + 1) % self.page_count();
        if !self.drawable.is_empty() && !self.compare {
            self.solve_with(true, false);
        }
    }

    /// The names of the outputs on each page: by unit, at most four a page; with overlaid
    /// runs, one output a page (drawn for every run).
    fn name_pages(&self) -> Vec<Vec<&str>> {
        if self.overlays.is_empty() {
            let units: Vec<&str> = self.drawable.iter().map(|o| o.1.as_str()).collect();
            unit_pages(&units)
                .into_iter()
                .map(|p| p.into_iter().map(|i| self.drawable[i].0.as_str()).collect())
                .collect()
        } else {
            self.drawable.iter().map(|o| vec![o.0.as_str()]).collect()
        }
    }

    /// The outputs a solve asks for: the page on screen (every output for a `compare`
    /// directive, whose metrics need them, or while the drawable outputs are unknown).
    fn wanted_outputs(&self) -> Option<Vec<String>> {
        if self.compare || self.drawable.is_empty() {
            return None;
        }
        let pages = self.name_pages();
        let page = pages.get(self.page % pages.len().max(1))?;
        Some(page.iter().map(|n| n.to_string()).collect())
    }

    pub fn focused(&self) -> Option<&Slider> {
        self.sliders.get(self.focus)
    }

    /// The reset value of the focused slider.
    pub fn focused_default(&self) -> Option<f64> {
        self.defaults.get(self.focus).copied()
    }

    /// Replaces the sliders and their reset values, keeping the focus in range.
    pub fn set_sliders(&mut self, sliders: Vec<(Slider, f64)>) {
        (self.sliders, self.defaults) = sliders.into_iter().unzip();
        self.focus = self.focus.min(self.sliders.len().saturating_sub(1));
    }

    pub(crate) fn change(&mut self, f: impl FnOnce(&mut Slider)) {
        let Some(s) = self.sliders.get_mut(self.focus) else {
            return;
        };
        let before = s.value;
        f(s);
        if s.value != before {
            self.message = None;
            self.solve();
        }
    }

    /// The number of output pages (time response) or outputs (Bode) the `o` key cycles through.
    pub fn page_count(&self) -> usize {
        match &self.result {
            Ok(Outcome::Series(s)) => self.pages(s).len().max(1),
            _ => 1,
        }
    }

    /// The legend label of each run (the first experiment, then the overlays); one entry when
    /// nothing is overlaid.
    pub fn run_labels(&self) -> Vec<String> {
        let mut v = vec![self.label.clone()];
        v.extend(self.overlays.iter().map(|o| o.0.clone()));
        v
    }

    /// The output pages of this panel's series: with overlaid runs (methods, controllers), one
    /// output at a time with every run; otherwise by unit ([`output_pages`]).
    pub fn pages(&self, s: &Series) -> Vec<Vec<usize>> {
        if self.drawable.is_empty() {
            return if self.overlays.is_empty() {
                output_pages(s)
            } else {
                overlay_pages(s, &self.run_labels())
            };
        }
        // the pages of every drawable output; a result holds the outputs of one of them
        let labels = self.run_labels();
        let at = |name: &str| s.outputs.iter().position(|o| o.0 == name);
        self.name_pages()
            .into_iter()
            .map(|names| {
                names
                    .into_iter()
                    .flat_map(|n| -> Vec<usize> {
                        if self.overlays.is_empty() {
                            at(n).into_iter().collect()
                        } else {
                            labels
                                .iter()
                                .filter_map(|l| at(&format!("{n} ({l})")))
                                .collect()
                        }
                    })
                    .collect()
            })
            .collect()
    }

    /// Pins the current result with the slider values as its label (the oldest pin goes when
    /// there are [`MAX_PINS`]); false when there is nothing to pin.
    pub fn pin(&mut self) -> bool {
        let Ok(outcome) = &self.result else {
            return false;
        };
        if matches!(outcome, Outcome::Modes(_)) {
            return false;
        }
        let label = self.values_label();
        if self.pins.iter().any(|p| p.0 == label) {
            return false;
        }
        if self.pins.len() >= MAX_PINS {
            self.pins.remove(0);
        }
        self.pins.push((label, outcome.clone()));
        true
    }

    /// "c=1000 k=16812": the sliders' values (with more than three sliders, only the focused
    /// one and those moved from their reset values).
    pub fn values_label(&self) -> String {
        let all = self.sliders.len() <= 3;
        let parts: Vec<String> = self
            .sliders
            .iter()
            .zip(&self.defaults)
            .enumerate()
            .filter(|(i, (s, d))| all || *i == self.focus || s.value != **d)
            .map(|(_, x)| x)
            .map(|(s, _)| {
                use super::sliders::SliderExt;
                format!("{}={}", s.name(), crate::fmt_sig(s.value, 4))
            })
            .collect();
        if parts.is_empty() {
            "defaults".into()
        } else {
            parts.join(" ")
        }
    }

    /// Moves the cursor by `by` of the x range (placing it in the middle first).
    pub fn move_cursor(&mut self, by: f64) {
        let c = self.cursor.map_or(0.5, |c| c + by);
        self.cursor = Some(c.clamp(0.0, 1.0));
    }
}

/// The outputs of merged runs (named `output (run)`, see the solver's merge) grouped by output:
/// each page is one output of every run, in run order. Outputs whose name carries no run
/// label keep a page of their own.
pub fn overlay_pages(s: &Series, labels: &[String]) -> Vec<Vec<usize>> {
    let base = |name: &str| -> String {
        for l in labels {
            if let Some(b) = name.strip_suffix(&format!(" ({l})")) {
                return b.to_string();
            }
        }
        name.to_string()
    };
    let mut order: Vec<String> = Vec::new();
    let mut pages: Vec<Vec<usize>> = Vec::new();
    for (i, (name, _, _)) in s.outputs.iter().enumerate() {
        let b = base(name);
        match order.iter().position(|o| *o == b) {
            Some(k) => pages[k].push(i),
            None => {
                order.push(b);
                pages.push(vec![i]);
            }
        }
    }
    pages
}

/// The outputs of a time response grouped for one chart each: same unit, at most four.
pub fn output_pages(s: &Series) -> Vec<Vec<usize>> {
    let units: Vec<&str> = s.outputs.iter().map(|o| o.1.as_str()).collect();
    unit_pages(&units)
}

/// Indices of `units` grouped by unit (in order of first appearance), at most four a group.
fn unit_pages(units: &[&str]) -> Vec<Vec<usize>> {
    let mut seen: Vec<&str> = Vec::new();
    for u in units {
        if !seen.contains(u) {
            seen.push(u);
        }
    }
    let mut pages = Vec::new();
    for u in seen {
        let idx: Vec<usize> = (0..units.len()).filter(|&i| units[i] == u).collect();
        for chunk in idx.chunks(4) {
            pages.push(chunk.to_vec());
        }
    }
    pages
}

/// The outputs a time response of `e` can draw, `(name, unit)`: its `outputs`, or all of the
/// model's; empty for another kind or when the model does not assemble.
fn drawable(e: &Experiment) -> Vec<(String, String)> {
    let Kind::Simulate(sim) = &e.kind else {
        return Vec::new();
    };
    let Ok((_, ss)) = e.system() else {
        return Vec::new();
    };
    let all = ss.outputs.into_iter().zip(ss.output_units);
    if sim.outputs.is_empty() {
        all.collect()
    } else {
        let all: Vec<(String, String)> = all.collect();
        sim.outputs
            .iter()
            .filter_map(|n| all.iter().find(|o| o.0 == *n).cloned())
            .collect()
    }
}
