//! The lab's state (`App`), everything that can happen to it (`Message`) and the one place
//! where it changes (`update`). Rendering (`view`) only reads this state.

use crate::experiment::{BodeSpec, Experiment, Kind, Outcome, Series, Simulation};
use crate::lesson::progress::{Progress, ProgressStore};
use crate::lesson::{Block, ChartSpec, DirectiveKind, Pack, Question, SliderTarget};
use crate::model::{Model, Parameter, PointRef};
use crate::road::RoadSpec;
use crate::solve::Method;
use ratatui::text::{Line, Span};
use std::sync::Arc;

use super::theme::Theme;

/// The experiments of the sandbox. PID and LQR overlay the controlled car on the passive one
/// for a bump (see [`Lab::controller_spec`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Choice {
    Step,
    Bump,
    Sine,
    Random,
    Bode,
    Modes,
    Pid,
    Lqr,
}

impl Choice {
    pub const ALL: [Choice; 8] = [
        Choice::Step,
        Choice::Bump,
        Choice::Sine,
        Choice::Random,
        Choice::Bode,
        Choice::Modes,
        Choice::Pid,
        Choice::Lqr,
    ];

    pub fn label(self) -> &'static str {
        match self {
            Choice::Step => "step",
            Choice::Bump => "bump",
            Choice::Sine => "sine",
            Choice::Random => "random",
            Choice::Bode => "Bode",
            Choice::Modes => "modes",
            Choice::Pid => "PID",
            Choice::Lqr => "LQR",
        }
    }

    /// True for the active-suspension experiments.
    pub fn controlled(self) -> bool {
        matches!(self, Choice::Pid | Choice::Lqr)
    }

    /// The chart title of the experiment.
    pub fn title(self) -> &'static str {
        match self {
            Choice::Step => "Step response (5 cm at 0.5 s)",
            Choice::Bump => "Bump (5 cm, 2 m long, at 10 m/s)",
            Choice::Sine => "Sine road (2 cm, 1.5 Hz)",
            Choice::Random => "Random road (ISO 8608 class C, 20 m/s)",
            Choice::Bode => "Frequency response",
            Choice::Modes => "Modes",
            Choice::Pid => "PID vs passive (5 cm bump, 0.5 m long, at 10 m/s)",
            Choice::Lqr => "LQR vs passive (5 cm bump, 0.5 m long, at 10 m/s)",
        }
    }

    /// The road of a time-response experiment, command-line syntax.
    pub fn road(self) -> Option<&'static str> {
        match self {
            Choice::Step => Some("step:height=0.05,at=0.5"),
            Choice::Bump => Some("bump:height=0.05,length=2,speed=10,at=0.5"),
            Choice::Sine => Some("sine:amplitude=0.02,freq=1.5"),
            Choice::Random => Some("random:class=C,speed=20,seed=1"),
            Choice::Pid | Choice::Lqr => Some("bump:height=0.05,length=0.5,speed=10,at=0.5"),
            Choice::Bode | Choice::Modes => None,
        }
    }

    pub fn next(self) -> Choice {
        let i = Choice::ALL.iter().position(|c| *c == self).unwrap_or(0);
        Choice::ALL[(i + 1) % Choice::ALL.len()]
    }
}

/// What a slider changes.
#[derive(Debug, Clone, PartialEq)]
pub enum Target {
    /// A model parameter by name.
    Param(String),
    /// The time step of a time response, s.
    Dt,
    /// A controller gain of a lesson chart (`kp`, `r`, ...).
    Gain(String),
}

/// One slider: a value in a range with a step.
#[derive(Debug, Clone, PartialEq)]
pub struct Slider {
    pub name: String,
    pub label: String,
    pub unit: String,
    pub value: f64,
    pub default: f64,
    pub min: f64,
    pub max: f64,
    pub step: f64,
    pub target: Target,
}

impl Slider {
    pub fn param(p: &Parameter) -> Slider {
        let step = if p.step > 0.0 && p.step.is_finite() {
            p.step
        } else {
            ((p.max - p.min) / 100.0).abs().max(1e-12)
        };
        Slider {
            name: p.name.clone(),
            label: p.label.clone(),
            unit: p.unit.clone(),
            value: p.value,
            default: p.value,
            min: p.min.min(p.value),
            max: p.max.max(p.value),
            step,
            target: Target::Param(p.name.clone()),
        }
    }

    pub fn dt(value: f64) -> Slider {
        Slider {
            name: "dt".into(),
            label: "Time step of the solver".into(),
            unit: "s".into(),
            value,
            default: value,
            min: 0.0001,
            max: 0.05,
            step: 0.001,
            target: Target::Dt,
        }
    }

    /// Sets the value, clamped to the range and snapped to a tenth of the step.
    pub fn set(&mut self, v: f64) {
        if !v.is_finite() {
            return;
        }
        let fine = self.step / 10.0;
        let mut v = v.clamp(self.min, self.max);
        if fine > 0.0 {
            let k = ((v - self.min) / fine).round();
            v = (self.min + k * fine).clamp(self.min, self.max);
            // remove representation noise like 1000.0000000002
            v = (v / fine).round() * fine;
            if (v - self.max).abs() < fine * 1e-6 {
                v = self.max;
            }
        }
        self.value = v.clamp(self.min, self.max);
    }

    /// Position in the range, 0..=1.
    pub fn ratio(&self) -> f64 {
        if self.max > self.min {
            ((self.value - self.min) / (self.max - self.min)).clamp(0.0, 1.0)
        } else {
            0.0
        }
    }

    /// Checks a typed value: a finite number within the range.
    pub fn parse(&self, text: &str) -> Result<f64, String> {
        let t = text.trim();
        let v: f64 = t.parse().map_err(|_| {
            format!(
                "'{t}' is not a number; type e.g. {}",
                crate::fmt_num(self.default)
            )
        })?;
        if !v.is_finite() {
            return Err(format!("{} must be a finite number", self.name));
        }
        if v < self.min || v > self.max {
            return Err(format!(
                "{} must be between {} and {} {} (got {})",
                self.name,
                crate::fmt_num(self.min),
                crate::fmt_num(self.max),
                self.unit,
                crate::fmt_num(v)
            ));
        }
        Ok(v)
    }
}

/// Time-window zoom levels: the fraction of the simulated time shown.
pub const ZOOMS: [f64; 6] = [1.0, 0.5, 0.25, 0.1, 0.05, 0.02];

/// Where the bodies of a model sit in a side view (for the animated mode shapes).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SideView {
    /// The main body: heave DOF, pitch DOF, longitudinal extent (m).
    pub body: Option<(usize, Option<usize>, f64, f64)>,
    /// The other bodies (wheels): DOF index and longitudinal position (m).
    pub wheels: Vec<(usize, f64)>,
}

impl SideView {
    /// Reads the geometry of a model at parameter values.
    pub fn of(model: &Model, params: &[f64]) -> SideView {
        let dof = |name: &str| model.dofs.iter().position(|d| d == name);
        let main = model
            .bodies
            .iter()
            .position(|b| b.pitch_dof.is_some())
            .unwrap_or(0);
        let mut wheels = Vec::new();
        for (bi, b) in model.bodies.iter().enumerate() {
            if bi == main {
                continue;
            }
            let x = model
                .tyres
                .iter()
                .find(|t| matches!(t.point, PointRef::Body(i, _) if i == bi))
                .and_then(|t| model.roads.get(t.road))
                .and_then(|r| model.eval(&r.x, params).ok())
                .unwrap_or(0.0);
            if let Some(d) = dof(&b.heave_dof) {
                wheels.push((d, if x.is_finite() { x } else { 0.0 }));
            }
        }
        let body = model.bodies.get(main).and_then(|b| {
            let heave = dof(&b.heave_dof)?;
            let pitch = b.pitch_dof.as_deref().and_then(dof);
            let xs: Vec<f64> = b
                .points
                .iter()
                .filter_map(|p| model.eval(&p.x, params).ok())
                .chain(wheels.iter().map(|w| w.1))
                .filter(|x| x.is_finite())
                .collect();
            let lo = xs.iter().copied().fold(0.0f64, f64::min);
            let hi = xs.iter().copied().fold(0.0f64, f64::max);
            Some((heave, pitch, lo, hi))
        });
        SideView { body, wheels }
    }
}

/// A live experiment: an experiment, its sliders and its latest result. The sandbox has one;
/// a lesson's chart or modes directive has its own.
#[derive(Debug, Clone)]
pub struct Live {
    pub experiment: Experiment,
    pub sliders: Vec<Slider>,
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
}

/// Takes the parameters and kind of `src` into `dst`, keeping `dst`'s cached road samples
/// when the model is the same (a slider move changes parameters, never the road).
fn adopt(dst: &mut Experiment, src: Experiment) {
    if Arc::ptr_eq(&dst.model, &src.model) {
        dst.params = src.params;
        dst.kind = src.kind;
    } else {
        *dst = src;
    }
}

/// The metrics of each run of a `compare` directive (passive first).
fn comparison_rows(
    first: &Experiment,
    runs: &[(String, Result<Outcome, String>)],
) -> Result<Vec<crate::scenario::compare::RunMetrics>, String> {
    use crate::scenario::compare::{metric_outputs, run_metrics, tire_loads, RunMetrics};
    let mut rows: Vec<RunMetrics> = Vec::new();
    let mech = first.system().ok().map(|(m, _)| m);
    for (label, r) in runs {
        match r {
            Ok(Outcome::Series(s)) => {
                let names: Vec<String> = s.outputs.iter().map(|o| o.0.clone()).collect();
                let mut outs =
                    metric_outputs(&first.model.id, &names).map_err(|e| e.to_string())?;
                if let Some(m) = &mech {
                    tire_loads(m, &mut outs);
                }
                let band = rows.first().map(|p| p.body_settling_band);
                rows.push(run_metrics(label, None, s, &outs, band));
            }
            Ok(_) => return Err(format!("{label}: not a time response")),
            Err(e) => return Err(format!("{label}: {e}")),
        }
    }
    Ok(rows)
}

/// Merges overlaid runs into one time response: each output is renamed `name (label)`;
/// a run that fails becomes a warning, so the others still show.
fn merge_runs(runs: Vec<(String, Result<Outcome, String>)>) -> Result<Series, String> {
    let mut merged: Option<Series> = None;
    let mut warnings = Vec::new();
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
                if s.t.len() > m.t.len() {
                    m.t = s.t.clone();
                }
                for ((name, unit, y), f) in s.outputs.into_iter().zip(s.final_values) {
                    m.outputs.push((format!("{name} ({label})"), unit, y));
                    m.final_values.push(f);
                }
                m.forces.extend(
                    s.forces
                        .into_iter()
                        .map(|(n, f)| (format!("{n} ({label})"), f)),
                );
            }
            Ok(_) => warnings.push(format!("{label}: not a time response")),
            Err(e) => warnings.push(format!("{label}: {e}")),
        }
    }
    match merged {
        Some(mut m) => {
            m.warnings = warnings;
            Ok(m)
        }
        None => Err(warnings.join("; ")),
    }
}

impl Live {
    pub fn new(experiment: Experiment, sliders: Vec<Slider>) -> Live {
        let mut live = Live {
            experiment,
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
        };
        live.solve();
        live.ghost = None;
        live
    }

    /// Pushes the slider values into the experiment and re-runs it. The previous result
    /// becomes the ghost.
    pub fn solve(&mut self) {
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
                    self.result = Err("the chart has no experiment".into());
                    return;
                }
                Err(e) => {
                    self.result = Err(e.to_string());
                    return;
                }
            }
        }
        for s in &self.sliders {
            match &s.target {
                Target::Param(name) => {
                    if let Err(e) = self.experiment.set(name, s.value) {
                        self.result = Err(e.to_string());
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
        let previous = std::mem::replace(&mut self.result, Err(String::new()));
        let first = self.experiment.run();
        let first = if self.overlays.is_empty() && !self.compare {
            first
        } else {
            let mut runs = vec![(self.label.clone(), first.map_err(|e| e.to_string()))];
            for (label, e) in &mut self.overlays {
                runs.push((label.clone(), e.run().map_err(|e| e.to_string())));
            }
            if self.compare {
                self.comparison = Some(comparison_rows(&self.experiment, &runs));
            }
            if runs.len() == 1 {
                runs.remove(0)
                    .1
                    .map_err(crate::experiment::ExperimentError::Numerics)
            } else {
                merge_runs(runs)
                    .map(Outcome::Series)
                    .map_err(crate::experiment::ExperimentError::Numerics)
            }
        };
        match first {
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
                self.result = Err(e.to_string());
            }
        }
    }

    /// The live experiment of a lesson directive.
    pub fn from_spec(spec: &ChartSpec) -> Result<Live, String> {
        Live::from_spec_as(spec, false)
    }

    /// [`Live::from_spec`]; `compare` makes it a `compare` directive (metrics table).
    pub fn from_spec_as(spec: &ChartSpec, compare: bool) -> Result<Live, String> {
        let sliders: Vec<Slider> = spec
            .sliders
            .iter()
            .map(|s| {
                let (name, target) = match &s.target {
                    SliderTarget::Param(p) => (p.clone(), Target::Param(p.clone())),
                    SliderTarget::Dt => ("dt".to_string(), Target::Dt),
                    SliderTarget::Gain(g) => (g.clone(), Target::Gain(g.clone())),
                };
                let step = if s.step > 0.0 && s.step.is_finite() {
                    s.step
                } else {
                    ((s.max - s.min) / 100.0).abs().max(1e-12)
                };
                Slider {
                    name,
                    label: s.label.clone(),
                    unit: s.unit.clone(),
                    value: s.value,
                    default: s.value,
                    min: s.min.min(s.value),
                    max: s.max.max(s.value),
                    step,
                    target,
                }
            })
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
        live.solve();
        live.ghost = None;
        Ok(live)
    }

    pub fn focused(&self) -> Option<&Slider> {
        self.sliders.get(self.focus)
    }

    fn change(&mut self, f: impl FnOnce(&mut Slider)) {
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
            Ok(Outcome::Series(s)) => output_pages(s).len().max(1),
            _ => 1,
        }
    }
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

/// The sandbox: one model, every parameter a slider, a choice of experiment.
#[derive(Debug, Clone)]
pub struct Lab {
    pub model: Arc<Model>,
    pub choice: Choice,
    pub method: Method,
    /// Output index of the Bode plot (into the model's outputs).
    pub bode_output: usize,
    pub live: Live,
}

impl Lab {
    /// Opens the sandbox on a model, with parameter overrides.
    pub fn new(model: Arc<Model>, overrides: &[(String, f64)]) -> Result<Lab, String> {
        let params = model.params_with(overrides)?;
        let mut sliders: Vec<Slider> = model.parameters.iter().map(Slider::param).collect();
        for (s, v) in sliders.iter_mut().zip(&params) {
            s.value = *v;
            s.min = s.min.min(*v);
            s.max = s.max.max(*v);
        }
        sliders.push(Slider::dt(Simulation::default().dt));
        let choice = Choice::Step;
        let method = Method::Exact;
        let experiment = Experiment::new(model.clone(), Lab::kind(&model, choice, method, 0));
        Ok(Lab {
            model,
            choice,
            method,
            bode_output: 0,
            live: Live::new(experiment, sliders),
        })
    }

    /// The experiment of a choice.
    pub fn kind(model: &Model, choice: Choice, method: Method, bode_output: usize) -> Kind {
        match choice {
            Choice::Bode => Kind::Bode(BodeSpec {
                to: model.outputs.get(bode_output).map(|o| o.name.clone()),
                ..BodeSpec::default()
            }),
            Choice::Modes => Kind::Modes,
            _ => Kind::Simulate(Simulation {
                roads: choice
                    .road()
                    .and_then(|r| RoadSpec::parse(r).ok())
                    .into_iter()
                    .collect(),
                method,
                ..Simulation::default()
            }),
        }
    }

    /// The chart of a PID or LQR experiment: the passive car and the controlled one on a bump,
    /// every parameter a slider, plus the controller's gains. PID acts on the suspension
    /// travel through the first actuator; LQR uses Bryson-style weights (1 m/s² of body
    /// acceleration, 10 cm of travel, 1 cm of tyre deflection, force through `r`).
    pub fn controller_spec(&self) -> Result<ChartSpec, String> {
        use crate::lesson::{ChartKind, Slider as LSlider, SliderTarget as T};
        let m = &self.model;
        let Some(actuator) = m.actuators.first() else {
            return Err(format!(
                "model '{}' has no actuator; PID and LQR need one (add [[actuators]] to the model)",
                m.id
            ));
        };
        let outs: Vec<&str> = m.outputs.iter().map(|o| o.name.as_str()).collect();
        let travel: Vec<&str> = outs
            .iter()
            .copied()
            .filter(|o| o.ends_with("travel"))
            .collect();
        let tyre: Vec<&str> = outs
            .iter()
            .copied()
            .filter(|o| o.ends_with("tire_deflection"))
            .collect();
        let gain = |name: &str, label: &str, unit: &str, max: f64, step: f64, value: f64| LSlider {
            target: T::Gain(name.into()),
            label: label.into(),
            unit: unit.into(),
            min: 0.0,
            max,
            step,
            value,
        };
        let (controller, gains) = if self.choice == Choice::Pid {
            let Some(y) = travel.first() else {
                return Err(format!("model '{}' has no travel output for the PID", m.id));
            };
            (
                format!("pid:output={y},actuator={},kp=0,ki=0,kd=1500", actuator.id),
                vec![
                    gain("kp", "PID proportional gain", "N/m", 50000.0, 500.0, 0.0),
                    gain("ki", "PID integral gain", "N/(m s)", 50000.0, 500.0, 0.0),
                    gain("kd", "PID derivative gain", "N s/m", 10000.0, 100.0, 1500.0),
                ],
            )
        } else {
            let mut w: Vec<String> = Vec::new();
            if outs.contains(&"body_accel") {
                w.push("body_accel:1".into());
            }
            w.extend(travel.iter().map(|t| format!("{t}:100")));
            w.extend(tyre.iter().map(|t| format!("{t}:10000")));
            if w.is_empty() {
                return Err(format!(
                    "model '{}' has no outputs to weight for the LQR",
                    m.id
                ));
            }
            (
                format!("lqr:weights={},r=1e-7", w.join(";")),
                vec![LSlider {
                    min: 1e-8,
                    ..gain("r", "LQR force weight R", "1/N²", 2e-6, 1e-8, 1e-7)
                }],
            )
        };
        let mut sliders: Vec<LSlider> = self
            .live
            .sliders
            .iter()
            .filter(|s| matches!(s.target, Target::Param(_)))
            .map(|s| LSlider {
                target: T::Param(s.name.clone()),
                label: s.label.clone(),
                unit: s.unit.clone(),
                min: s.min,
                max: s.max,
                step: s.step,
                value: s.value,
            })
            .collect();
        sliders.extend(gains);
        let mut set = Vec::new();
        for s in &sliders {
            if let T::Param(p) = &s.target {
                set.push((p.clone(), s.value));
            }
        }
        let road = self
            .choice
            .road()
            .map(RoadSpec::parse)
            .transpose()
            .map_err(|e| e.0)?;
        let mut outputs: Vec<String> = Vec::new();
        for o in ["body_accel", "body", "heave"] {
            if outs.contains(&o) {
                outputs.push(o.into());
                break;
            }
        }
        if let Some(t) = travel.first() {
            outputs.push((*t).into());
        }
        Ok(ChartSpec {
            kind: ChartKind::Simulate,
            title: self.choice.title().into(),
            model: m.clone(),
            set,
            simulation: Simulation {
                roads: road.into_iter().collect(),
                outputs,
                method: self.method,
                t_end: 3.0,
                ..Simulation::default()
            },
            methods: vec![self.method],
            controllers: vec![controller],
            bode: BodeSpec::default(),
            sliders,
        })
    }

    /// Rebuilds the experiment (new choice, method or Bode output), keeping the sliders.
    fn rebuild(&mut self, keep_ghost: bool) {
        if self.choice.controlled() {
            let focus = self.live.focus;
            match self
                .controller_spec()
                .and_then(|spec| Live::from_spec(&spec))
            {
                Ok(mut live) => {
                    live.focus = focus.min(live.sliders.len().saturating_sub(1));
                    self.live = live;
                }
                Err(e) => {
                    self.live.result = Err(e);
                    self.live.ghost = None;
                }
            }
            return;
        }
        if self.live.spec.is_some() {
            // back from PID/LQR: plain parameter sliders (and dt) at their current values
            self.live.spec = None;
            self.live.overlays.clear();
            let dt = match &self.live.experiment.kind {
                Kind::Simulate(s) => s.dt,
                _ => Simulation::default().dt,
            };
            self.live
                .sliders
                .retain(|s| matches!(s.target, Target::Param(_)));
            self.live.sliders.push(Slider::dt(dt));
            self.live.focus = self.live.focus.min(self.live.sliders.len() - 1);
        }
        let kind = Lab::kind(&self.model, self.choice, self.method, self.bode_output);
        let old = std::mem::replace(
            &mut self.live.experiment,
            Experiment::new(self.model.clone(), kind),
        );
        self.live.experiment.params = old.params;
        if !keep_ghost {
            self.live.result = Err(String::new());
            self.live.ghost = None;
        }
        self.live.solve();
        if !keep_ghost {
            self.live.ghost = None;
        }
        self.live.page = self.live.page.min(self.live.page_count().saturating_sub(1));
    }
}

/// A screen of the app; `Back` returns to the one below it.
#[derive(Debug, Clone)]
pub enum Screen {
    Lab(Box<Lab>),
    Home(Home),
    Lesson(Box<LessonView>),
}

/// The pack home: the lessons with the student's progress, then a sandbox per model.
#[derive(Debug, Clone, Default)]
pub struct Home {
    pub selected: usize,
}

/// A question being worked on.
#[derive(Debug, Clone)]
pub struct QuestionState {
    pub question: Question,
    /// The right answer, computed on the question's model (or why it cannot be).
    pub answer: Result<f64, String>,
    /// The number being typed (None: not typing).
    pub input: Option<String>,
    pub hints: usize,
    /// Right / wrong after the last attempt: (text, right).
    pub feedback: Option<(String, bool)>,
    /// The explanation is shown (answered right, or given up).
    pub revealed: bool,
}

/// One lesson, one step (page) at a time.
#[derive(Debug, Clone)]
pub struct LessonView {
    pub lesson: usize,
    pub step: usize,
    pub scroll: u16,
    /// The rendered text of the step (Markdown, equations, matrices).
    pub text: Vec<Line<'static>>,
    /// The step's live chart or modes directive: (title, live).
    pub live: Option<(String, Live)>,
    pub question: Option<QuestionState>,
    /// The text folded away so the experiment gets the whole height (`z`, small terminals).
    pub text_folded: bool,
    /// The page's other questions and live directives, in page order after the one on
    /// screen (`w` and `v` rotate through them, keeping each one's state).
    pub waiting_questions: Vec<QuestionState>,
    pub waiting_lives: Vec<(String, Live)>,
    /// (position on screen, 1-based; how many) of the questions and of the live directives.
    pub question_pos: (usize, usize),
    pub live_pos: (usize, usize),
}

impl LessonView {
    /// Opens step `step` of lesson `lesson` of a pack.
    pub fn open(pack: &Pack, lesson: usize, step: usize, theme: &Theme) -> Option<LessonView> {
        let l = pack.lessons.get(lesson)?;
        let step = step.min(l.steps.len().saturating_sub(1));
        let mut text: Vec<Line<'static>> = Vec::new();
        let mut live = None;
        let mut question = None;
        let mut waiting_questions = Vec::new();
        let mut waiting_lives = Vec::new();
        if let Some(st) = l.steps.get(step) {
            for b in &st.blocks {
                match b {
                    Block::Markdown(md) => text.extend(super::markdown::render(md, theme)),
                    Block::Directive(d) => match &d.kind {
                        DirectiveKind::Chart(spec)
                        | DirectiveKind::Modes(spec)
                        | DirectiveKind::Compare(spec) => {
                            let compare = matches!(d.kind, DirectiveKind::Compare(_));
                            let l = match Live::from_spec_as(spec, compare) {
                                Ok(l) => l,
                                Err(e) => {
                                    let mut l = Live::new(
                                        Experiment::new(spec.model.clone(), Kind::Modes),
                                        Vec::new(),
                                    );
                                    l.result = Err(e);
                                    l
                                }
                            };
                            if live.is_none() {
                                live = Some((spec.title.clone(), l));
                            } else {
                                text.push(Line::from(Span::styled(
                                    format!(
                                        "[experiment {}: {} (press v to show it)]",
                                        waiting_lives.len() + 2,
                                        spec.title
                                    ),
                                    theme.dim(),
                                )));
                                waiting_lives.push((spec.title.clone(), l));
                            }
                        }
                        DirectiveKind::Equations(eq) => {
                            let params = eq
                                .model
                                .params_with(&eq.set)
                                .unwrap_or_else(|_| eq.model.defaults());
                            text.push(Line::from(Span::styled(
                                format!("Equations of motion ({})", eq.model.id),
                                theme.title(),
                            )));
                            for (symbolic, on) in [(true, eq.symbolic), (false, eq.numeric)] {
                                if !on {
                                    continue;
                                }
                                match crate::mechanics::equations(&eq.model, &params, symbolic) {
                                    Ok(lines) => text.extend(lines.into_iter().map(|s| {
                                        Line::from(Span::styled(format!("    {s}"), theme.accent()))
                                    })),
                                    Err(e) => text.push(Line::from(Span::styled(
                                        e.to_string(),
                                        theme.error(),
                                    ))),
                                }
                            }
                            text.push(Line::default());
                        }
                        DirectiveKind::Matrix(m) => {
                            text.extend(matrix_lines(m, theme));
                        }
                        DirectiveKind::Question(q) => {
                            let state = QuestionState {
                                question: q.clone(),
                                answer: q.answer_value(),
                                input: None,
                                hints: 0,
                                feedback: None,
                                revealed: false,
                            };
                            if question.is_none() {
                                question = Some(state);
                            } else {
                                waiting_questions.push(state);
                            }
                        }
                    },
                }
            }
        }
        Some(LessonView {
            lesson,
            step,
            scroll: 0,
            text,
            question_pos: (1, waiting_questions.len() + usize::from(question.is_some())),
            live_pos: (1, waiting_lives.len() + usize::from(live.is_some())),
            live,
            question,
            text_folded: false,
            waiting_questions,
            waiting_lives,
        })
    }
}

fn matrix_lines(m: &crate::lesson::MatrixSpec, theme: &Theme) -> Vec<Line<'static>> {
    let mut out = Vec::new();
    let params = m
        .model
        .params_with(&m.set)
        .unwrap_or_else(|_| m.model.defaults());
    let mut e = Experiment::new(m.model.clone(), Kind::Modes);
    e.params = params;
    let (mech, ss) = match e.system() {
        Ok(x) => x,
        Err(err) => return vec![Line::from(Span::styled(err.to_string(), theme.error()))],
    };
    for name in &m.show {
        let (mat, rows, cols) = match name.as_str() {
            "M" => (&mech.m, &mech.dofs, &mech.dofs),
            "C" => (&mech.c, &mech.dofs, &mech.dofs),
            "K" => (&mech.k, &mech.dofs, &mech.dofs),
            "K_r" => (&mech.kr, &mech.dofs, &mech.roads),
            "C_r" => (&mech.cr, &mech.dofs, &mech.roads),
            "B_u" => (&mech.bu, &mech.dofs, &mech.actuators),
            "A" => (&ss.a, &ss.states, &ss.states),
            "B" => (&ss.b, &ss.states, &ss.inputs),
            "C_out" => (&ss.c, &ss.outputs, &ss.states),
            "D" => (&ss.d, &ss.outputs, &ss.inputs),
            _ => continue,
        };
        for (i, l) in crate::report::matrix(name, mat, rows, cols)
            .lines()
            .enumerate()
        {
            let style = if i == 0 {
                theme.title()
            } else {
                ratatui::style::Style::new()
            };
            out.push(Line::from(Span::styled(format!("  {l}"), style)));
        }
        out.push(Line::default());
    }
    out
}

/// The whole state of the terminal app.
#[derive(Debug, Clone)]
pub struct App {
    pub screens: Vec<Screen>,
    /// The lesson pack (None: the sandbox alone).
    pub pack: Option<Arc<Pack>>,
    pub progress: Progress,
    /// Where progress is saved (None: not saved, e.g. in tests).
    pub store: Option<ProgressStore>,
    /// A message for the status line (e.g. progress could not be saved).
    pub notice: Option<String>,
    pub help: bool,
    pub quit: bool,
    pub theme: Theme,
    /// Animation frame counter (advanced by `Tick`).
    pub frame: u64,
}

/// Everything that can happen to the app.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Message {
    Quit,
    /// Close the overlay, cancel typing, or go back a screen (quit from the first).
    Back,
    ToggleHelp,
    FocusNext,
    FocusPrev,
    /// Move the focused slider by this many steps (fractions are fine steps).
    Step(f64),
    ToMin,
    ToMax,
    Reset,
    ResetAll,
    EditStart,
    EditChar(char),
    EditBackspace,
    EditCommit,
    Choose(Choice),
    NextChoice,
    NextMethod,
    NextOutputs,
    ZoomIn,
    ZoomOut,
    NextMode,
    PrevMode,
    /// An animation tick (~20 per second while something moves).
    Tick,
    /// Pack home: open the selected lesson (at the step the student left) or sandbox.
    Open,
    NextStep,
    PrevStep,
    ScrollDown,
    ScrollUp,
    /// Folds the lesson text away (or back) so the experiment gets the room.
    FoldText,
    /// The next question of the page.
    NextQuestion,
    /// The next live experiment (chart, modes, compare) of the page.
    NextLive,
    /// Start typing an answer to the step's question.
    Answer,
    Hint,
    /// Give up: show the answer and the explanation.
    Reveal,
}

impl App {
    /// The sandbox on a model.
    pub fn lab(
        model: Arc<Model>,
        overrides: &[(String, f64)],
        theme: Theme,
    ) -> Result<App, String> {
        Ok(App {
            screens: vec![Screen::Lab(Box::new(Lab::new(model, overrides)?))],
            pack: None,
            progress: Progress::default(),
            store: None,
            notice: None,
            help: false,
            quit: false,
            theme,
            frame: 0,
        })
    }

    /// The pack home of a lesson pack.
    pub fn home(
        pack: Arc<Pack>,
        progress: Progress,
        store: Option<ProgressStore>,
        theme: Theme,
    ) -> App {
        App {
            screens: vec![Screen::Home(Home::default())],
            pack: Some(pack),
            progress,
            store,
            notice: None,
            help: false,
            quit: false,
            theme,
            frame: 0,
        }
    }

    pub fn screen(&self) -> Option<&Screen> {
        self.screens.last()
    }

    pub fn live(&self) -> Option<&Live> {
        match self.screen()? {
            Screen::Lab(l) => Some(&l.live),
            Screen::Lesson(v) => v.live.as_ref().map(|x| &x.1),
            Screen::Home(_) => None,
        }
    }

    /// The question of the lesson on screen.
    pub fn question(&self) -> Option<&QuestionState> {
        match self.screen()? {
            Screen::Lesson(v) => v.question.as_ref(),
            _ => None,
        }
    }

    fn save(&mut self) {
        if let Some(store) = &self.store {
            if let Err(e) = store.save(&self.progress) {
                self.notice = Some(e);
            }
        }
    }

    /// Whether the screen animates (the modes view); the run loop ticks only then.
    pub fn animating(&self) -> bool {
        !self.help
            && match self.screen() {
                Some(Screen::Lab(l)) => {
                    l.choice == Choice::Modes && matches!(l.live.result, Ok(Outcome::Modes(_)))
                }
                Some(Screen::Lesson(v)) => v
                    .live
                    .as_ref()
                    .is_some_and(|l| matches!(l.1.result, Ok(Outcome::Modes(_)))),
                _ => false,
            }
    }

    pub fn editing(&self) -> bool {
        self.live().is_some_and(|l| l.edit.is_some())
            || self.question().is_some_and(|q| q.input.is_some())
    }
}

/// Applies a message to the app.
pub fn update(app: &mut App, msg: Message) {
    match msg {
        Message::Quit => {
            app.quit = true;
            return;
        }
        Message::ToggleHelp => {
            app.help = !app.help;
            return;
        }
        Message::Tick => {
            app.frame = app.frame.wrapping_add(1);
            return;
        }
        Message::Back if app.help => {
            app.help = false;
            return;
        }
        _ => {}
    }
    let editing = app.editing();
    if msg == Message::Back && !editing {
        app.screens.pop();
        if app.screens.is_empty() {
            app.quit = true;
        }
        return;
    }
    let theme = app.theme;
    let Some(screen) = app.screens.last_mut() else {
        app.quit = true;
        return;
    };
    match screen {
        Screen::Lab(lab) => update_lab(lab, msg),
        Screen::Home(home) => {
            let Some(pack) = app.pack.clone() else { return };
            let n = pack.lessons.len() + pack.catalog.models.len();
            match msg {
                Message::FocusNext if n > 0 => home.selected = (home.selected + 1) % n,
                Message::FocusPrev if n > 0 => home.selected = (home.selected + n - 1) % n,
                Message::Open => {
                    let sel = home.selected;
                    if let Some(l) = pack.lessons.get(sel) {
                        let step = app.progress.lessons.get(&l.id).map(|p| p.step).unwrap_or(0);
                        if let Some(v) = LessonView::open(&pack, sel, step, &theme) {
                            app.progress.set_step(&l.id, v.step);
                            app.screens.push(Screen::Lesson(Box::new(v)));
                            app.save();
                        }
                    } else if let Some(m) = pack.catalog.models.get(sel - pack.lessons.len()) {
                        match Lab::new(m.clone(), &[]) {
                            Ok(lab) => app.screens.push(Screen::Lab(Box::new(lab))),
                            Err(e) => app.notice = Some(e),
                        }
                    }
                }
                _ => {}
            }
        }
        Screen::Lesson(view) => {
            let Some(pack) = app.pack.clone() else { return };
            let Some(lesson) = pack.lessons.get(view.lesson) else {
                return;
            };
            let id = lesson.id.clone();
            let steps = lesson.steps.len();
            // typing an answer
            if let Some(q) = view.question.as_mut().filter(|q| q.input.is_some()) {
                match msg {
                    Message::EditChar(c) => {
                        if let Some(t) = &mut q.input {
                            if t.len() < 24 {
                                t.push(c);
                            }
                        }
                    }
                    Message::EditBackspace => {
                        if let Some(t) = &mut q.input {
                            t.pop();
                        }
                    }
                    Message::Back => q.input = None,
                    Message::EditCommit => {
                        let text = q.input.clone().unwrap_or_default();
                        let Ok(v) = text.trim().parse::<f64>() else {
                            q.feedback = Some((
                                format!("'{}' is not a number; type e.g. 1.2", text.trim()),
                                false,
                            ));
                            return;
                        };
                        let answer = match &q.answer {
                            Ok(a) => *a,
                            Err(e) => {
                                q.feedback =
                                    Some((format!("this question cannot be graded: {e}"), false));
                                return;
                            }
                        };
                        let grade = q.question.grade(v, answer);
                        q.input = None;
                        let tol = match q.question.tolerance {
                            crate::lesson::Tolerance::Relative(t) => {
                                format!("within {} %", crate::fmt_sig(t * 100.0, 3))
                            }
                            crate::lesson::Tolerance::Absolute(t) => {
                                format!("within {} {}", crate::fmt_sig(t, 3), q.question.unit)
                            }
                        };
                        let fb = match grade {
                            crate::lesson::Grade::Correct => {
                                q.revealed = true;
                                (format!("✓ right: {} {} ({tol})", crate::fmt_sig(answer, 4), q.question.unit), true)
                            }
                            crate::lesson::Grade::TooHigh => (format!("✗ {} is too high ({tol} counts); h for a hint, x to see the answer", crate::fmt_num(v)), false),
                            crate::lesson::Grade::TooLow => (format!("✗ {} is too low ({tol} counts); h for a hint, x to see the answer", crate::fmt_num(v)), false),
                        };
                        q.feedback = Some(fb);
                        let qid = q.question.id.clone();
                        app.progress.record_attempt(&id, &qid, grade.is_correct());
                        app.save();
                    }
                    _ => {}
                }
                return;
            }
            match msg {
                Message::NextStep => {
                    if view.step + 1 < steps {
                        if let Some(v) = LessonView::open(&pack, view.lesson, view.step + 1, &theme)
                        {
                            **view = v;
                            app.progress.set_step(&id, view.step);
                            app.save();
                        }
                    } else {
                        app.progress.complete(&id);
                        app.notice = Some(format!(
                            "lesson '{}' done; q goes back to the lessons",
                            lesson.title
                        ));
                        app.save();
                    }
                }
                Message::PrevStep if view.step > 0 => {
                    if let Some(v) = LessonView::open(&pack, view.lesson, view.step - 1, &theme) {
                        **view = v;
                        app.progress.set_step(&id, view.step);
                        app.save();
                    }
                }
                Message::FoldText => view.text_folded = !view.text_folded,
                Message::NextQuestion => {
                    if !view.waiting_questions.is_empty() {
                        if let Some(q) = view.question.take() {
                            view.waiting_questions.push(q);
                        }
                        view.question = Some(view.waiting_questions.remove(0));
                        let (i, n) = view.question_pos;
                        view.question_pos = (i % n.max(1) + 1, n);
                    }
                }
                Message::NextLive => {
                    if !view.waiting_lives.is_empty() {
                        if let Some(l) = view.live.take() {
                            view.waiting_lives.push(l);
                        }
                        view.live = Some(view.waiting_lives.remove(0));
                        let (i, n) = view.live_pos;
                        view.live_pos = (i % n.max(1) + 1, n);
                    }
                }
                Message::ScrollDown => view.scroll = view.scroll.saturating_add(3),
                Message::ScrollUp => view.scroll = view.scroll.saturating_sub(3),
                Message::Answer => {
                    if let Some(q) = &mut view.question {
                        q.input = Some(String::new());
                    }
                }
                Message::Hint => {
                    if let Some(q) = &mut view.question {
                        if q.hints < q.question.hints.len() {
                            q.hints += 1;
                            let qid = q.question.id.clone();
                            app.progress.record_hint(&id, &qid);
                            app.save();
                        }
                    }
                }
                Message::Reveal => {
                    if let Some(q) = &mut view.question {
                        q.revealed = true;
                        if let Ok(a) = q.answer {
                            q.feedback = Some((
                                format!("the answer: {} {}", crate::fmt_sig(a, 4), q.question.unit),
                                false,
                            ));
                        }
                    }
                }
                _ => {
                    if let Some((_, live)) = &mut view.live {
                        update_live(live, msg);
                    }
                }
            }
        }
    }
}

fn update_lab(lab: &mut Lab, msg: Message) {
    match msg {
        Message::Choose(c) if c != lab.choice => {
            lab.choice = c;
            lab.live.zoom = 0;
            lab.rebuild(false);
        }
        Message::NextChoice => {
            lab.choice = lab.choice.next();
            lab.live.zoom = 0;
            lab.rebuild(false);
        }
        Message::NextMethod => {
            if matches!(lab.choice, Choice::Bode | Choice::Modes) {
                lab.live.message = Some((
                    "the solver applies to time responses (keys 1-4)".into(),
                    false,
                ));
                return;
            }
            let i = Method::ALL
                .iter()
                .position(|m| *m == lab.method)
                .unwrap_or(0);
            lab.method = Method::ALL[(i + 1) % Method::ALL.len()];
            lab.live.message = Some((format!("solver: {}", lab.method.name()), false));
            lab.rebuild(true);
        }
        Message::NextOutputs if lab.choice == Choice::Bode => {
            let n = lab.model.outputs.len().max(1);
            lab.bode_output = (lab.bode_output + 1) % n;
            lab.rebuild(false);
        }
        _ => update_live(&mut lab.live, msg),
    }
}

/// The messages a live experiment understands (shared by the sandbox and lesson directives).
pub fn update_live(live: &mut Live, msg: Message) {
    if live.edit.is_some() {
        match msg {
            Message::EditChar(c) => {
                if let Some(e) = &mut live.edit {
                    if e.len() < 24 {
                        e.push(c);
                    }
                }
            }
            Message::EditBackspace => {
                if let Some(e) = &mut live.edit {
                    e.pop();
                }
            }
            Message::Back => {
                live.edit = None;
                live.message = None;
            }
            Message::EditCommit => {
                let text = live.edit.clone().unwrap_or_default();
                let Some(s) = live.focused() else {
                    live.edit = None;
                    return;
                };
                match s.parse(&text) {
                    Ok(v) => {
                        live.edit = None;
                        live.message = None;
                        live.change(|s| s.value = v);
                    }
                    Err(e) => live.message = Some((e, true)),
                }
            }
            _ => {}
        }
        return;
    }
    let n = live.sliders.len();
    match msg {
        Message::FocusNext if n > 0 => live.focus = (live.focus + 1) % n,
        Message::FocusPrev if n > 0 => live.focus = (live.focus + n - 1) % n,
        Message::Step(k) => live.change(|s| {
            let v = s.value + k * s.step;
            s.set(v)
        }),
        Message::ToMin => live.change(|s| s.value = s.min),
        Message::ToMax => live.change(|s| s.value = s.max),
        Message::Reset => live.change(|s| s.value = s.default),
        Message::ResetAll => {
            let changed = live.sliders.iter().any(|s| s.value != s.default);
            for s in &mut live.sliders {
                s.value = s.default;
            }
            if changed {
                live.solve();
            }
        }
        Message::EditStart => {
            if let Some(s) = live.focused() {
                live.message = Some((
                    format!(
                        "type {} in {} ({}..{}), Enter to set, Esc to cancel",
                        s.name,
                        s.unit,
                        crate::fmt_num(s.min),
                        crate::fmt_num(s.max)
                    ),
                    false,
                ));
                live.edit = Some(String::new());
            }
        }
        Message::NextOutputs => {
            live.page = (live.page + 1) % live.page_count();
        }
        Message::ZoomIn => live.zoom = (live.zoom + 1).min(ZOOMS.len() - 1),
        Message::ZoomOut => live.zoom = live.zoom.saturating_sub(1),
        Message::NextMode | Message::PrevMode => {
            let count = match &live.result {
                Ok(Outcome::Modes(m)) => m.undamped.len().max(1),
                _ => 1,
            };
            live.mode = if msg == Message::NextMode {
                (live.mode + 1) % count
            } else {
                (live.mode + count - 1) % count
            };
        }
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn slider() -> Slider {
        Slider {
            name: "c".into(),
            label: "Damping".into(),
            unit: "N s/m".into(),
            value: 1000.0,
            default: 1000.0,
            min: 0.0,
            max: 5000.0,
            step: 100.0,
            target: Target::Param("c".into()),
        }
    }

    #[test]
    fn slider_clamps_and_snaps() {
        let mut s = slider();
        s.set(1000.0 + 0.1 * 100.0 * 3.0);
        assert_eq!(s.value, 1030.0);
        s.set(1e9);
        assert_eq!(s.value, 5000.0);
        s.set(-3.0);
        assert_eq!(s.value, 0.0);
        s.set(f64::NAN);
        assert_eq!(s.value, 0.0);
    }

    #[test]
    fn slider_validates_typed_values() {
        let s = slider();
        assert_eq!(s.parse(" 2500 "), Ok(2500.0));
        assert!(s.parse("abc").unwrap_err().contains("not a number"));
        assert!(s
            .parse("9000")
            .unwrap_err()
            .contains("between 0 and 5000 N s/m"));
        assert!(s.parse("inf").is_err());
    }
}
