//! A live experiment (the sandbox's chart, or a lesson directive's): the experiment, its
//! sliders, its latest result and the view state of its chart.

use crate::experiment::{Experiment, Kind, Outcome, Series};
use crate::lesson::ChartSpec;
use std::sync::Arc;

use super::background::{next_id, Done, Job, Runner};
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
    /// The latest result, or the message of why it failed.
    pub result: Result<Outcome, String>,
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
    /// A lesson chart: the experiment is rebuilt from the spec and the slider values.
    pub spec: Option<Arc<ChartSpec>>,
    /// Further experiments overlaid on the first (other methods, or controllers): their
    /// outputs are merged into one time response, labelled.
    pub overlays: Vec<(String, Experiment)>,
    /// The label of the first experiment when there are overlays ("exact", "passive").
    pub label: String,
    /// A `compare` directive: the metrics table of every run, or why there is none.
    pub compare: bool,
    pub comparison: Option<Result<Vec<crate::scenario::compare::RunMetrics>, String>>,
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
        let mut live = Live {
            experiment,
            defaults: sliders.iter().map(|s| s.value).collect(),
            sliders,
            focus: 0,
            result: Err(String::new()),
            ghost: None,
            page: 0,
            zoom: 0,
            mode: 0,
            edit: None,
            message: None,
            geometry: SideView::default(),
            spec: None,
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
        };
        live.solve_with(false, false);
        live
    }

    /// True while a question of the page hides `what` of this experiment (until answered).
    pub fn hides(&self, what: &str) -> bool {
        self.hidden.iter().any(|h| h == what)
    }

    /// Shows why the experiment cannot be computed, dropping any solve asked for.
    pub fn fail(&mut self, message: String) {
        self.result = Err(message);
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
        if let Some(spec) = &self.spec {
            let values: Vec<f64> = self.sliders.iter().map(|s| s.value).collect();
            match spec.experiments(&values) {
                Ok(v) if !v.is_empty() => {
                    let mut it = v.into_iter();
                    if let Some((label, first)) = it.next() {
                        self.label = label;
                        adopt(&mut self.experiment, first);
                    }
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
                }
                Ok(_) => {
                    self.fail("the chart has no experiment".into());
                    return;
                }
                Err(e) => {
                    self.fail(e.to_string());
                    return;
                }
            }
        }
        for s in &self.sliders {
            match &s.target {
                Target::Param(name) => {
                    if let Err(e) = self.experiment.set(name, s.value) {
                        self.fail(e.to_string());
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

    /// Applies a finished solve if it is the one this panel waits for; true if it was.
    pub(crate) fn apply(&mut self, done: Done) -> bool {
        if done.panel != self.id || self.pending != Some(done.generation) {
            return false;
        }
        self.pending = None;
        if let Some(c) = done.comparison {
            self.comparison = Some(c);
        }
        let previous = std::mem::replace(&mut self.result, Err(String::new()));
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
    pub fn from_spec(spec: &ChartSpec) -> Result<Live, String> {
        let mut live = Live::from_spec_as(spec, false)?;
        live.solve_here();
        Ok(live)
    }

    /// [`Live::from_spec`] with the solve asked for, not done (the app's solver does it);
    /// `compare` makes it a `compare` directive (metrics table).
    pub fn from_spec_as(spec: &ChartSpec, compare: bool) -> Result<Live, String> {
        let sliders: Vec<Slider> = spec
            .sliders
            .iter()
            .cloned()
            .map(sliders::normalized)
            .collect();
        let mut first = spec.experiments(&spec.default_values())?;
        if first.is_empty() {
            return Err("the chart has no experiment".into());
        }
        let (label, experiment) = first.remove(0);
        let mut live = Live::new(experiment, sliders);
        live.label = label;
        live.compare = compare;
        live.overlays = first;
        live.spec = Some(Arc::new(spec.clone()));
        live.solve_with(false, false);
        Ok(live)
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
        if self.overlays.is_empty() {
            output_pages(s)
        } else {
            overlay_pages(s, &self.run_labels())
        }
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
    let mut units: Vec<&str> = Vec::new();
    for (_, u, _) in &s.outputs {
        if !units.contains(&u.as_str()) {
            units.push(u);
        }
    }
    let mut pages = Vec::new();
    for u in units {
        let idx: Vec<usize> = s
            .outputs
            .iter()
            .enumerate()
            .filter(|(_, o)| o.1 == u)
            .map(|(i, _)| i)
            .collect();
        for chunk in idx.chunks(4) {
            pages.push(chunk.to_vec());
        }
    }
    pages
}
