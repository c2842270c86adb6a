//! Scenarios: the one typed plan that the command line, the lessons and the sandbox run.
//!
//! A [`Scenario`] is a model at parameter values, a time response (roads, outputs, dt, t_end),
//! the methods to overlay, typed controllers, a frequency response and what to compute; its
//! [`Slider`]s change one parameter, the time step or a controller gain. Running it gives one
//! [`Experiment`] per curve: one per method, or the passive car then one per controller.
//! Comparisons of passive and active suspensions over a scenario's road are in [`compare`].
//!
//! This layer sits above [`crate::experiment`] (one run) and [`crate::control`] (controller
//! design) and below the views (lessons, TUI, command line), which build scenarios and never
//! controller strings.

pub mod compare;

use crate::control::{ControlError, ControllerSpec};
use crate::experiment::{BodeSpec, Experiment, Kind, Physics, Simulation};
use crate::model::{Model, ValueError};
use crate::solve::Method;
use std::sync::Arc;

/// The simulation as it runs: a semi-active controller (Karnopp's clipped laws act on a
/// damper's law, which only nonlinear physics has) selects nonlinear physics, a PID or LQR
/// controller linear physics (their closed loops are linear only), and nonlinear
/// physics solves `exact` (a matrix exponential, linear models only) by rk45, its default.
pub fn effective(mut s: Simulation) -> Simulation {
    match s.controller.as_ref().map(|c| &c.controller) {
        Some(crate::control::Controller::SemiActive(_)) => s.physics = Physics::Nonlinear,
        // the closed loops of PID and LQR are linear only (as in a nonlinear `compare`)
        Some(_) => s.physics = Physics::Linear,
        None => {}
    }
    if s.physics == Physics::Nonlinear && s.method == Method::Exact {
        s.method = Method::Rk45;
    }
    s
}

/// What a scenario computes. A comparison of controllers is a [`Compute::Simulate`] with
/// controllers, measured by [`compare`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Compute {
    Simulate,
    Bode,
    Modes,
}

/// What a slider changes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SliderTarget {
    /// A model parameter.
    Param(String),
    /// The time step of the simulation.
    Dt,
    /// A key of every controller that has it (`kp`, `ki`, `kd`, `tf`, `r`, `umax`).
    Gain(String),
}

/// One slider: the core's only slider type (focus and editing state belong to the views).
#[derive(Debug, Clone, PartialEq)]
pub struct Slider {
    pub target: SliderTarget,
    pub label: String,
    pub unit: String,
    pub min: f64,
    pub max: f64,
    pub step: f64,
    /// The value the slider starts at (the parameter after `set`, the chart's dt, the gain
    /// written in the controller).
    pub value: f64,
}

/// Why a scenario cannot be built or a slider value not applied.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioError {
    #[error(transparent)]
    Value(#[from] ValueError),
    #[error("slider '{0}' is not a finite number")]
    NotFinite(String),
    /// `text` is the controller as written.
    #[error("controller '{text}': {source}")]
    Controller {
        text: String,
        #[source]
        source: ControlError,
    },
    #[error("there is no slider {0}")]
    NoSlider(usize),
}

/// A typed plan of experiments.
#[derive(Debug, Clone)]
pub struct Scenario {
    pub compute: Compute,
    pub title: String,
    pub model: Arc<Model>,
    /// Parameter values, aligned with `model.parameters`.
    pub params: Vec<f64>,
    /// The time response; its `method` is the first of `methods` and its `controller` is unset
    /// (see `controllers`).
    pub simulation: Simulation,
    /// Methods to overlay (at least one).
    pub methods: Vec<Method>,
    /// Controllers, overlaid with the passive car.
    pub controllers: Vec<ControllerSpec>,
    pub bode: BodeSpec,
    pub sliders: Vec<Slider>,
    /// The physics to overlay, each run of a time response once per entry (at least one;
    /// `simulation.physics` when built by [`Scenario::new`]; see [`Scenario::with_physics`]).
    pub physics: Vec<Physics>,
    /// The parameter index of each `SliderTarget::Param` slider, resolved once.
    param_of: Vec<Option<usize>>,
}

impl Scenario {
    /// A scenario of `model` at `params`; sliders' parameter names are resolved here, once.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        compute: Compute,
        title: String,
        model: Arc<Model>,
        params: Vec<f64>,
        simulation: Simulation,
        methods: Vec<Method>,
        controllers: Vec<ControllerSpec>,
        bode: BodeSpec,
        sliders: Vec<Slider>,
    ) -> Result<Scenario, ScenarioError> {
        let param_of = sliders
            .iter()
            .map(|s| match &s.target {
                SliderTarget::Param(p) => model
                    .param_index(p)
                    .map(Some)
                    .ok_or_else(|| model.unknown_param_error(p)),
                _ => Ok(None),
            })
            .collect::<Result<Vec<_>, _>>()?;
        let physics = vec![simulation.physics];
        Ok(Scenario {
            compute,
            title,
            model,
            params,
            physics,
            simulation,
            methods,
            controllers,
            bode,
            sliders,
            param_of,
        })
    }

    /// The starting value of each slider.
    pub fn default_values(&self) -> Vec<f64> {
        self.sliders.iter().map(|s| s.value).collect()
    }

    /// Applies slider `i` at `value`: sets the parameter, the time step, or the gain of every
    /// controller that has that key.
    pub fn set(&mut self, i: usize, value: f64) -> Result<(), ScenarioError> {
        let s = self.sliders.get(i).ok_or(ScenarioError::NoSlider(i))?;
        if !value.is_finite() {
            return Err(ScenarioError::NotFinite(s.label.clone()));
        }
        match &s.target {
            SliderTarget::Param(_) => {
                if let Some(k) = self.param_of.get(i).copied().flatten() {
                    self.params[k] = value;
                }
            }
            SliderTarget::Dt => self.simulation.dt = value,
            SliderTarget::Gain(g) => {
                for c in self.controllers.iter_mut() {
                    if c.gain_keys().contains(&g.as_str()) {
                        let text = c.text.clone();
                        c.set_gain(g, value)
                            .map_err(|source| ScenarioError::Controller { text, source })?;
                    }
                }
            }
        }
        Ok(())
    }

    /// This scenario with every slider at `values` (aligned with `sliders`; missing values
    /// keep the slider's default).
    pub fn with_values(&self, values: &[f64]) -> Result<Scenario, ScenarioError> {
        let mut s = self.clone();
        for (i, sl) in self.sliders.iter().enumerate() {
            s.set(i, values.get(i).copied().unwrap_or(sl.value))?;
        }
        Ok(s)
    }

    /// This scenario with its time responses run in each of `physics` (linear and
    /// nonlinear side by side; the first is also `simulation.physics`). An empty list keeps
    /// the scenario as it is.
    pub fn with_physics(mut self, physics: Vec<Physics>) -> Scenario {
        if let Some(first) = physics.first() {
            self.simulation.physics = *first;
            self.physics = physics;
        }
        self
    }

    /// The experiments to run, each with a legend label: one per method for a method
    /// comparison, or the passive car then one per controller; with several physics
    /// ([`Scenario::with_physics`]) that list once per physics, labelled by it (`linear`,
    /// `nonlinear`; `passive linear`, ... when the list has several runs). A semi-active
    /// controller always runs in nonlinear physics, PID and LQR in linear physics (once
    /// each), and a nonlinear run asked for the `exact` method (which solves only linear
    /// models) uses rk45 ([`effective`]).
    pub fn experiments(&self) -> Vec<(String, Experiment)> {
        let overlay = self.physics.len() > 1 && self.compute == Compute::Simulate;
        if !overlay {
            return self.runs_in(self.simulation.physics, false);
        }
        let one = self.controllers.is_empty() && self.methods.len() <= 1;
        let mut out = Vec::new();
        for p in &self.physics {
            for (label, e) in self.runs_in(*p, true) {
                let label = if one {
                    p.name().to_string()
                } else {
                    format!("{label} {}", p.name())
                };
                out.push((label, e));
            }
        }
        out
    }

    /// The runs of [`Scenario::experiments`] in one physics; `overlay`: several physics are
    /// overlaid, so a controlled run is listed once, with the physics it runs in (a
    /// semi-active law nonlinear, PID and LQR linear).
    fn runs_in(&self, physics: Physics, overlay: bool) -> Vec<(String, Experiment)> {
        let make = |kind: Kind| {
            let mut e = Experiment::new(self.model.clone(), kind);
            e.params = self.params.clone();
            e
        };
        let mut base = self.simulation.clone();
        base.physics = physics;
        let id = || self.model.id.clone();
        match self.compute {
            Compute::Modes => vec![(id(), make(Kind::Modes))],
            Compute::Bode => vec![(id(), make(Kind::Bode(self.bode.clone())))],
            Compute::Simulate if self.controllers.is_empty() => self
                .methods
                .iter()
                .map(|m| {
                    let mut s = base.clone();
                    s.method = *m;
                    (m.name().to_string(), make(Kind::Simulate(effective(s))))
                })
                .collect(),
            Compute::Simulate => {
                let passive = make(Kind::Simulate(effective(base.clone())));
                let mut out = vec![("passive".to_string(), passive)];
                for (i, c) in self.controllers.iter().enumerate() {
                    // overlaid, each controlled run appears once, in the physics it runs in
                    let semi = matches!(c.controller, crate::control::Controller::SemiActive(_));
                    if overlay && semi != (physics == Physics::Nonlinear) {
                        continue;
                    }
                    let mut s = base.clone();
                    s.controller = Some(c.clone());
                    out.push((self.controller_label(i), make(Kind::Simulate(effective(s)))));
                }
                out
            }
        }
    }

    /// "pid", or "pid 2" when several controllers of one kind are overlaid.
    fn controller_label(&self, i: usize) -> String {
        let all = &self.controllers;
        let k = all[i].label();
        let same: Vec<usize> = (0..all.len()).filter(|j| all[*j].label() == k).collect();
        if same.len() > 1 {
            let n = same.iter().position(|j| *j == i).map_or(1, |p| p + 1);
            format!("{k} {n}")
        } else {
            k
        }
    }
}
