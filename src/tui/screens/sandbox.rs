//! The sandbox screen: one model, every parameter a slider, a choice of experiment.

use crate::control::ControllerSpec;
use crate::experiment::{BodeSpec, Experiment, Kind, Simulation};
use crate::model::Model;
use crate::road::RoadSpec;
use crate::scenario::{Compute, Scenario};
use crate::solve::Method;
use std::sync::Arc;

use crate::tui::error::{ChartError, SandboxError};
use crate::tui::live::Live;
use crate::tui::message::Message;
use crate::tui::sliders::{self, Slider, Target};
use crate::tui::update::update_live;

/// The experiments of the sandbox. PID and LQR overlay the controlled car on the passive one
/// for a bump (see [`Lab::controller_scenario`]).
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
    pub fn new(model: Arc<Model>, overrides: &[(String, f64)]) -> Result<Lab, SandboxError> {
        let params = model.params_with(overrides)?;
        let mut sliders: Vec<Slider> = model.parameters.iter().map(sliders::param).collect();
        // `r` goes back to the model's value, not to the override
        let mut defaults: Vec<f64> = sliders.iter().map(|s| s.value).collect();
        for (s, v) in sliders.iter_mut().zip(&params) {
            s.value = *v;
            s.min = s.min.min(*v);
            s.max = s.max.max(*v);
        }
        sliders.push(sliders::dt(Simulation::default().dt));
        defaults.push(Simulation::default().dt);
        let choice = Choice::Step;
        let method = Method::Exact;
        let scenario = Lab::plain_scenario(&model, choice, method, 0, params, sliders)?;
        let mut live = Live::of_scenario(scenario, false).map_err(Box::new)?;
        live.defaults = defaults;
        Ok(Lab {
            model,
            choice,
            method,
            bode_output: 0,
            live,
        })
    }

    /// The scenario of a choice that is not a controller: `params`, the given sliders (every
    /// parameter and the time step).
    fn plain_scenario(
        model: &Arc<Model>,
        choice: Choice,
        method: Method,
        bode_output: usize,
        params: Vec<f64>,
        sliders: Vec<Slider>,
    ) -> Result<Scenario, crate::scenario::ScenarioError> {
        let (compute, simulation, bode) = match Lab::kind(model, choice, method, bode_output) {
            Kind::Simulate(s) => (Compute::Simulate, s, BodeSpec::default()),
            Kind::Bode(b) => (Compute::Bode, Simulation::default(), b),
            Kind::Modes => (Compute::Modes, Simulation::default(), BodeSpec::default()),
        };
        Scenario::new(
            compute,
            choice.title().into(),
            model.clone(),
            params,
            simulation,
            vec![method],
            Vec::new(),
            bode,
            sliders,
        )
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
    pub fn controller_scenario(&self) -> Result<Scenario, SandboxError> {
        use crate::lesson::{Slider as LSlider, SliderTarget as T};
        let m = &self.model;
        let Some(actuator) = m.actuators.first() else {
            return Err(SandboxError::NoActuator(m.id.clone()));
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
                return Err(SandboxError::NoTravel(m.id.clone()));
            };
            (
                ControllerSpec::pid(y, Some(&actuator.id), 0.0, 0.0, 1500.0),
                vec![
                    gain("kp", "PID proportional gain", "N/m", 50000.0, 500.0, 0.0),
                    gain("ki", "PID integral gain", "N/(m s)", 50000.0, 500.0, 0.0),
                    gain("kd", "PID derivative gain", "N s/m", 10000.0, 100.0, 1500.0),
                ],
            )
        } else {
            // Q_ii = 1/y_max²: 1 m/s², 0.1 m, 0.01 m
            let accel = outs.iter().copied().filter(|o| *o == "body_accel");
            let w: Vec<(String, f64)> = accel
                .map(|o| (o, 1.0))
                .chain(travel.iter().map(|t| (*t, 100.0)))
                .chain(tyre.iter().map(|t| (*t, 10000.0)))
                .map(|(n, q)| (n.to_string(), q))
                .collect();
            if w.is_empty() {
                return Err(SandboxError::NothingToWeight(m.id.clone()));
            }
            (
                ControllerSpec::lqr(w, 1e-7),
                vec![LSlider {
                    min: 1e-8,
                    ..gain("r", "LQR force weight R", "1/N²", 2e-6, 1e-8, 1e-7)
                }],
            )
        };
        let controller = controller?;
        let mut sliders: Vec<LSlider> = self
            .live
            .sliders
            .iter()
            .filter(|s| matches!(s.target, Target::Param(_)))
            .cloned()
            .collect();
        sliders.extend(gains);
        let road = self.choice.road().map(RoadSpec::parse).transpose()?;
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
        Ok(Scenario::new(
            Compute::Simulate,
            self.choice.title().into(),
            m.clone(),
            self.live.experiment.params.clone(),
            Simulation {
                roads: road.into_iter().collect(),
                outputs,
                method: self.method,
                t_end: 3.0,
                ..Simulation::default()
            },
            vec![self.method],
            vec![controller],
            BodeSpec::default(),
            sliders,
        )?)
    }

    /// Rebuilds the experiment (new choice, method or Bode output), keeping the sliders.
    fn rebuild(&mut self, keep_ghost: bool) {
        if self.choice.controlled() {
            let focus = self.live.focus;
            match self
                .controller_scenario()
                .map_err(ChartError::from)
                .and_then(|sc| Live::of_scenario(sc, false))
            {
                Ok(mut live) => {
                    live.focus = focus.min(live.sliders.len().saturating_sub(1));
                    self.live = live;
                }
                Err(e) => {
                    self.live.fail(e);
                    self.live.ghost = None;
                }
            }
            return;
        }
        if !self.live.overlays.is_empty()
            || self
                .live
                .sliders
                .iter()
                .any(|s| matches!(s.target, Target::Gain(_)))
        {
            // back from PID/LQR: plain parameter sliders (and dt) at their current values
            self.live.overlays.clear();
            let dt = match &self.live.experiment.kind {
                Kind::Simulate(s) => s.dt,
                _ => Simulation::default().dt,
            };
            let kept: Vec<(Slider, f64)> = self
                .live
                .sliders
                .iter()
                .cloned()
                .zip(self.live.defaults.iter().copied())
                .filter(|(s, _)| matches!(s.target, Target::Param(_)))
                .chain(std::iter::once((sliders::dt(dt), dt)))
                .collect();
            self.live.set_sliders(kept);
        }
        let scenario = Lab::plain_scenario(
            &self.model,
            self.choice,
            self.method,
            self.bode_output,
            self.live.experiment.params.clone(),
            self.live.sliders.clone(),
        );
        match scenario {
            Ok(sc) => self.live.set_scenario(sc),
            Err(e) => {
                self.live.fail(e);
                return;
            }
        }
        let kind = Lab::kind(&self.model, self.choice, self.method, self.bode_output);
        let old = std::mem::replace(
            &mut self.live.experiment,
            Experiment::new(self.model.clone(), kind),
        );
        self.live.experiment.params = old.params;
        if !keep_ghost {
            // a new experiment: the ghost and the pins were of another one
            self.live.result = Err(ChartError::NotSolved);
            self.live.ghost = None;
            self.live.pins.clear();
        }
        self.live.solve_with(keep_ghost, true);
    }
}

/// The messages of the sandbox screen (the rest go to its live experiment).
pub fn update_lab(lab: &mut Lab, msg: Message) {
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
