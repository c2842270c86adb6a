//! The one thing the command line, lessons and sliders all run: a model, parameter values,
//! and what to compute (a time response, a frequency response or the modes).
//! A slider changes one parameter and re-runs one experiment; nothing else.

use crate::analysis::{self, FrequencyResponse, Modes};
use crate::cancel::Token;
use crate::control::{self, ControllerSpec};
use crate::lti::StateSpace;
use crate::mechanics::{self, Mechanics};
use crate::model::Model;
use crate::road::{RoadSet, RoadSpec, SampledRoad};
use crate::solve::{self, LinearSystem, Method, WithJumps};
use nalgebra::{Complex, DMatrix, DVector};
use std::sync::Arc;

mod error;
mod nonlinear;
mod rerun;
mod warning;

pub use error::{ExperimentError, InputError, NumericsError, UnstableCause};
pub use nonlinear::{NONLINEAR_ATOL, NONLINEAR_RTOL, NONLINEAR_RUN_IN_S};
pub use rerun::slider_rerun;
pub use warning::Warning;

/// What an experiment computes.
#[derive(Debug, Clone)]
pub enum Kind {
    Simulate(Simulation),
    Bode(BodeSpec),
    Modes,
}

/// A time response.
#[derive(Debug, Clone)]
pub struct Simulation {
    pub roads: Vec<RoadSpec>,
    /// Initial displacements (or any state) by name.
    pub initial: Vec<(String, f64)>,
    /// Outputs to compute; empty = all of the model's.
    pub outputs: Vec<String>,
    pub method: Method,
    pub dt: f64,
    pub t_end: f64,
    /// An optional feedback controller on the model's actuators (or a semi-active law on a
    /// damper, which runs in nonlinear physics).
    pub controller: Option<ControllerSpec>,
    /// Which physics integrates the model: the linear model about static equilibrium, or the
    /// element laws (tyres that only push, stops, curves, asymmetric and semi-active dampers).
    pub physics: Physics,
}

/// The physics a time response integrates (`--physics linear|nonlinear`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Physics {
    /// `M q'' + C q' + K q = K_r r + C_r r' + B_u u` about static equilibrium.
    #[default]
    Linear,
    /// The element laws of [`crate::mechanics::nonlinear`], in the same coordinates and from
    /// the same initial state, so that the two compare sample by sample.
    Nonlinear,
}

impl Physics {
    pub const ALL: [Physics; 2] = [Physics::Linear, Physics::Nonlinear];

    pub fn name(self) -> &'static str {
        match self {
            Physics::Linear => "linear",
            Physics::Nonlinear => "nonlinear",
        }
    }

    pub fn parse(s: &str) -> Option<Physics> {
        Physics::ALL.into_iter().find(|p| p.name() == s)
    }
}

/// What a nonlinear run reports (JSON `"nonlinear_events"`: `{"t", "element", "kind"}`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum EventKind {
    /// A tyre's total compression falls to 0: the wheel leaves the road.
    LiftOff,
    /// It rises through 0 again.
    TouchDown,
    /// A stop's penetration becomes positive.
    StopContact,
    /// It returns to 0.
    StopRelease,
}

impl EventKind {
    pub fn name(self) -> &'static str {
        match self {
            EventKind::LiftOff => "lift_off",
            EventKind::TouchDown => "touch_down",
            EventKind::StopContact => "stop_contact",
            EventKind::StopRelease => "stop_release",
        }
    }
}

/// One located switching event of a nonlinear run.
#[derive(Debug, Clone, PartialEq)]
pub struct NonlinearEvent {
    /// s, located to the solver's accuracy (no step straddles it).
    pub t: f64,
    /// The tyre or stop's id.
    pub element: String,
    pub kind: EventKind,
}

impl Default for Simulation {
    fn default() -> Self {
        Simulation {
            roads: Vec::new(),
            initial: Vec::new(),
            outputs: Vec::new(),
            method: Method::Exact,
            dt: 1e-3,
            t_end: 5.0,
            controller: None,
            physics: Physics::Linear,
        }
    }
}

/// A frequency response from one input to one output.
#[derive(Debug, Clone)]
pub struct BodeSpec {
    pub from: Option<String>,
    pub to: Option<String>,
    pub f_min: f64,
    pub f_max: f64,
    pub points: usize,
}

impl Default for BodeSpec {
    fn default() -> Self {
        BodeSpec {
            from: None,
            to: None,
            f_min: 0.1,
            f_max: 100.0,
            points: 400,
        }
    }
}

/// A computed time response.
#[derive(Debug, Clone)]
pub struct Series {
    pub model: String,
    /// The method asked for.
    pub method: Method,
    /// The method that produced the samples: `method`, except that an exact solve of a
    /// controlled loop whose force limit is reached is re-solved with rk45.
    pub method_used: Method,
    pub t: Vec<f64>,
    /// (name, unit, samples)
    pub outputs: Vec<(String, String, Vec<f64>)>,
    /// The actuator forces of a controlled run, N: (actuator, samples).
    pub forces: Vec<(String, Vec<f64>)>,
    /// Where the solution diverged, s.
    pub diverged_at: Option<f64>,
    /// Things the student should know (e.g. "dt is above Euler's stability limit"), in the
    /// order they arose; front ends render them by `Display`.
    pub warnings: Vec<Warning>,
    /// Largest stable step of the method for this model, s (fixed-step methods).
    pub stability_limit: Option<f64>,
    /// The steady-state value of each output for the final road input (DC gain).
    pub final_values: Vec<Option<f64>>,
    /// The first input event, which `t_peak` and settling are measured from.
    pub event: analysis::InputEvent,
    /// The physics that produced the samples.
    pub physics: Physics,
    /// A nonlinear run's lift-offs, touch-downs and stop contacts, in time order (empty for
    /// linear physics).
    pub nonlinear_events: Vec<NonlinearEvent>,
    /// Mean power `mean |F·v|` of each damper a law drives and each actuator of a controlled
    /// run, W (`(element, watts)`; empty when nothing is controlled).
    pub power: Vec<(String, f64)>,
}

impl Series {
    pub fn output(&self, name: &str) -> Option<&[f64]> {
        self.outputs
            .iter()
            .find(|o| o.0 == name)
            .map(|o| o.2.as_slice())
    }
}

/// What an experiment produced.
#[derive(Debug, Clone)]
pub enum Outcome {
    Series(Series),
    Bode(FrequencyResponse),
    Modes(Modes),
}

/// One experiment: model + parameter values + kind. Keeps a cache of the sampled road so that
/// a slider move only re-assembles and re-solves.
#[derive(Debug, Clone)]
pub struct Experiment {
    pub model: Arc<Model>,
    pub params: Vec<f64>,
    pub kind: Kind,
    road_cache: Option<RoadCache>,
}

#[derive(Debug, Clone)]
struct RoadCache {
    key: (Vec<f64>, Vec<f64>, u64, u64, Vec<String>),
    road: SampledRoad,
}

impl Experiment {
    pub fn new(model: Arc<Model>, kind: Kind) -> Experiment {
        let params = model.defaults();
        Experiment {
            model,
            params,
            kind,
            road_cache: None,
        }
    }

    /// Sets a parameter by name (what a slider does).
    pub fn set(&mut self, name: &str, value: f64) -> Result<(), ExperimentError> {
        let i = self
            .model
            .param_index(name)
            .ok_or_else(|| InputError::Unknown {
                kind: "parameter",
                name: name.to_string(),
                message: self.model.unknown_param(name),
            })?;
        if !value.is_finite() {
            return Err(InputError::NotFinite {
                what: format!("parameter '{name}'"),
            }
            .into());
        }
        self.params[i] = value;
        Ok(())
    }

    /// Assembles the mechanics and state space at the current parameters.
    pub fn system(&self) -> Result<(Mechanics, StateSpace), ExperimentError> {
        let mech = mechanics::assemble(&self.model, &self.params).map_err(ExperimentError::from)?;
        let ss = StateSpace::from_mechanics(&mech).map_err(ExperimentError::from)?;
        if !ss.is_finite() {
            return Err(NumericsError::NotFinite.into());
        }
        Ok((mech, ss))
    }

    /// Runs the experiment; nobody can cancel it.
    pub fn run(&mut self) -> Result<Outcome, ExperimentError> {
        self.run_cancellable(&Token::never())
    }

    /// Runs the experiment with `token` checked throughout (every 64 samples of a time
    /// response, every 16 frequencies of a Bode plot, each eigenvector of a modal form, each
    /// group of 16 sinusoids of a random road's stationary state): once it is cancelled, the
    /// run stops there with `Err(ExperimentError::Cancelled)`, never a divergence.
    pub fn run_cancellable(&mut self, token: &Token) -> Result<Outcome, ExperimentError> {
        token.check()?;
        let (mech, ss) = self.system()?;
        match self.kind.clone() {
            Kind::Modes => analysis::modes(&mech, &ss, token)
                .map(Outcome::Modes)
                .map_err(ExperimentError::from),
            Kind::Bode(b) => run_bode(&ss, &b, token).map(Outcome::Bode),
            Kind::Simulate(s) if s.physics == Physics::Nonlinear => self
                .simulate_nonlinear(&mech, &ss, &s, token)
                .map(Outcome::Series),
            Kind::Simulate(s) => self.simulate(&mech, &ss, &s, token).map(Outcome::Series),
        }
    }

    /// A linear time response of `mech`, the mechanics of this experiment's model with its
    /// element laws possibly edited (a stop added, as a model built in code does before the
    /// model file gives one): the linear model is `mech`'s matrices, and the validity
    /// warnings read its laws. `s.physics` is not read (this is linear physics).
    pub fn simulate_linear_mechanics(
        &mut self,
        mech: &Mechanics,
        s: &Simulation,
        cancel: &Token,
    ) -> Result<Series, ExperimentError> {
        let ss = StateSpace::from_mechanics(mech)?;
        if !ss.is_finite() {
            return Err(NumericsError::NotFinite.into());
        }
        self.simulate(mech, &ss, s, cancel)
    }

    /// A time response in three steps: [`Experiment::plan`] resolves what to solve,
    /// [`solve_plan`] integrates it, [`report`] turns the solution into the [`Series`].
    fn simulate(
        &mut self,
        mech: &Mechanics,
        ss: &StateSpace,
        s: &Simulation,
        cancel: &Token,
    ) -> Result<Series, ExperimentError> {
        let plan = self.plan(ss, mech, s, cancel)?;
        let cache = self
            .road_cache
            .as_ref()
            .ok_or(NumericsError::Internal("the road cache is filled by plan"))?;
        // one reader for the whole run: rk45 asks twice for each step's end (issue 11)
        let reader = cache.road.reader();
        let input = |t: f64, w: &mut DVector<f64>| reader.fill(t, w);
        // the stretches over which every road input holds its value (the modal exact solver
        // advances them without reading the road)
        let until = |t: f64| cache.road.set().constant_until(t);
        let set = cache.road.set();
        let road = RoadInputs {
            input: &input,
            until: &until,
            sines: set.sinusoids(),
            jumps: set.jumps(),
            breaks: set.breakpoints(),
        };
        let solution = solve_plan(&plan, &road, mech, ss, s, cancel)?;
        Ok(report(&plan, solution, &road, s, &self.model.id))
    }

    /// The plan step: the outputs asked for (all the model's when none), the sample count
    /// (checked), the sampled road (cached across slider moves) and the initial state.
    fn plan(
        &mut self,
        ss: &StateSpace,
        mech: &Mechanics,
        s: &Simulation,
        cancel: &Token,
    ) -> Result<Plan, ExperimentError> {
        let out_names: Vec<String> = if s.outputs.is_empty() {
            ss.outputs.clone()
        } else {
            s.outputs.clone()
        };
        for o in &out_names {
            if ss.output_index(o).is_none() {
                return Err(unknown_name("output", o, &ss.outputs, &self.model.id).into());
            }
        }
        let mut sel = ss
            .select_outputs(&out_names)
            .ok_or(NumericsError::Internal("outputs checked above"))?;
        let validity = Validity::rows(&mut sel, ss, mech, s.controller.is_some());
        if !(s.dt > 0.0 && s.dt.is_finite()) {
            return Err(InputError::BadStep(s.dt).into());
        }
        if !(s.t_end > 0.0 && s.t_end.is_finite()) {
            return Err(InputError::BadEnd(s.t_end).into());
        }
        // checked: a count from user numbers never overflows (issue 10)
        let count = solve::sample_count(s.dt, s.t_end).map_err(InputError::Samples)?;
        self.sample_road(ss, mech, s, count, cancel)?;
        // The initial state is the state just before t = 0 (x is continuous across a road
        // step, so a step at t = 0 is a step from this state, as MATLAB's step(G)). The
        // initial conditions given are x(0⁻); the solve step adds a random road's stationary
        // state.
        let mut x0 = DVector::zeros(ss.n_states());
        for (name, v) in &s.initial {
            let i =
                ss.states.iter().position(|st| st == name).ok_or_else(|| {
                    unknown_name("DOF or state", name, &ss.states, &self.model.id)
                })?;
            if !v.is_finite() {
                return Err(InputError::NotFinite {
                    what: format!("initial {name}"),
                }
                .into());
            }
            x0[i] = *v;
        }
        Ok(Plan { sel, x0, validity })
    }

    /// Fills the road cache for this run unless it already holds this road at these wheel
    /// positions, `dt` and `t_end` (`cancel` checked before the tables and while sampling;
    /// a cancelled sampling leaves the cache as it was).
    fn sample_road(
        &mut self,
        ss: &StateSpace,
        mech: &Mechanics,
        s: &Simulation,
        count: usize,
        cancel: &Token,
    ) -> Result<(), ExperimentError> {
        let key = (
            mech.road_x.clone(),
            mech.road_y.clone(),
            s.dt.to_bits(),
            s.t_end.to_bits(),
            s.roads.iter().map(|r| r.text.clone()).collect::<Vec<_>>(),
        );
        if self.road_cache.as_ref().is_some_and(|c| c.key == key) {
            return Ok(());
        }
        let mut set = RoadSet::new(
            &s.roads,
            &ss.inputs[..ss.n_road],
            &mech.road_x,
            &mech.road_y,
        )
        .map_err(InputError::Road)?;
        // random roads: one table per track over the run (issue 11), with a step of margin
        // (kept from the previous set when only the wheel positions changed)
        cancel.check()?;
        set.tabulate(
            -s.dt,
            s.t_end + s.dt,
            self.road_cache.as_ref().map(|c| c.road.set()),
        );
        let road = SampledRoad::new(set, ss.n_road, s.dt, count, cancel)?;
        self.road_cache = Some(RoadCache { key, road });
        Ok(())
    }
}

/// What a simulation solves, resolved from its [`Simulation`] before any integration.
struct Plan {
    /// The state space with the outputs asked for, then the rows of [`Validity`].
    sel: StateSpace,
    /// The initial state `x(0⁻)` as given (a random road's stationary state not yet added).
    x0: DVector<f64>,
    /// What the rows after the outputs asked for are.
    validity: Validity,
}

/// The extra output rows a linear run solves with its outputs (the modal exact solver too),
/// so that the report can say where the linear model leaves its validity and what the
/// actuators' power is, at the cost of a few rows:
/// - per tyre `j` (of `mech.nonlinear.tyres`): its dynamic compression `y = r − T_P q` (m),
///   from which the linear contact force `N = F_static + k y + c ẏ` (ẏ by central
///   differences, as the comparison's tyre loads);
/// - per stop: the deflection `δ = T q` of its ends (m);
/// - with a controller, per actuator `a`: the rate `v = B_u,aᵀ q̇` at which its force works
///   (its ends' relative velocity), `q̇ = x₂ + M⁻¹C_r r` in the state of [`crate::lti`].
#[derive(Debug, Clone, Default)]
struct Validity {
    /// The outputs asked for (the rows before these).
    asked: usize,
    tyres: Vec<mechanics::nonlinear::TyreLaw>,
    stops: Vec<mechanics::nonlinear::StopLaw>,
    /// The actuators whose rate rows follow (a controlled run's), by name.
    actuators: Vec<String>,
}

impl Validity {
    /// Appends the rows to `sel` (a selection of `ss`'s outputs).
    fn rows(sel: &mut StateSpace, ss: &StateSpace, mech: &Mechanics, controlled: bool) -> Self {
        let n = mech.dofs.len();
        let nl = &mech.nonlinear;
        let asked = sel.c.nrows();
        let actuators = if controlled { mech.actuators.len() } else { 0 };
        let n_bu = mech.bu.ncols().min(actuators);
        let extra = nl.tyres.len() + nl.stops.len() + n_bu;
        let (w, nx) = (sel.d.ncols(), sel.c.ncols());
        if extra == 0 || nx != 2 * n || w != ss.b.ncols() || ss.n_road > w {
            return Validity {
                asked,
                ..Validity::default()
            };
        }
        let mut c = DMatrix::zeros(asked + extra, nx);
        let mut d = DMatrix::zeros(asked + extra, w);
        c.view_mut((0, 0), (asked, nx)).copy_from(&sel.c);
        d.view_mut((0, 0), (asked, w)).copy_from(&sel.d);
        let mut row = asked;
        for tyre in &nl.tyres {
            for j in 0..n.min(tyre.point.len()) {
                c[(row, j)] = -tyre.point[j];
            }
            if tyre.road < ss.n_road {
                d[(row, tyre.road)] = 1.0;
            }
            row += 1;
        }
        for stop in &nl.stops {
            for j in 0..n.min(stop.t.len()) {
                c[(row, j)] = stop.t[j];
            }
            row += 1;
        }
        // M⁻¹C_r is B's top-left block
        let minv_cr = ss.b.view((0, 0), (n, ss.n_road));
        for a in 0..n_bu {
            let bu = mech.bu.column(a);
            for j in 0..n {
                c[(row, n + j)] = bu[j];
            }
            for r in 0..ss.n_road {
                d[(row, r)] = bu.dot(&minv_cr.column(r));
            }
            row += 1;
        }
        sel.c = c;
        sel.d = d;
        Validity {
            asked,
            tyres: nl.tyres.clone(),
            stops: nl.stops.clone(),
            actuators: mech.actuators.iter().take(n_bu).cloned().collect(),
        }
    }

    /// Splits the validity rows off `y` (leaving the outputs asked for) and turns them into
    /// the warnings of [`Warning::lift_off`] and [`Warning::stops_passed`] and the actuators'
    /// mean power ([`mean_power`]), W. Nothing when the run diverged.
    fn report(
        &self,
        y: &mut Vec<Vec<f64>>,
        t: &[f64],
        forces: &[(String, Vec<f64>)],
        diverged: bool,
    ) -> (Vec<Warning>, Vec<(String, f64)>) {
        if y.len() <= self.asked {
            return (Vec::new(), Vec::new());
        }
        let rows = y.split_off(self.asked);
        let (nt, ns) = (self.tyres.len(), self.stops.len());
        if diverged || rows.len() != nt + ns + self.actuators.len() {
            return (Vec::new(), Vec::new());
        }
        let mut warnings = Vec::new();
        for (tyre, y) in self.tyres.iter().zip(&rows) {
            let rate = central_differences(t, y);
            let contact: Vec<f64> = y
                .iter()
                .zip(&rate)
                .map(|(y, v)| tyre.static_load + tyre.k * y + tyre.c * v)
                .collect();
            warnings.extend(Warning::lift_off(&tyre.id, t, &contact));
        }
        for (stop, d) in self.stops.iter().zip(&rows[nt..]) {
            warnings.extend(Warning::stops_passed(
                &stop.id,
                t,
                d,
                stop.compression_gap,
                stop.rebound_gap,
            ));
        }
        let power = rows[nt + ns..]
            .iter()
            .zip(&self.actuators)
            .filter_map(|(v, name)| {
                let (_, f) = forces.iter().find(|(n, _)| n == name)?;
                Some((name.clone(), mean_power(f, v)))
            })
            .collect();
        (warnings, power)
    }
}

/// `dy/dt` at the samples `t`: central differences inside, one-sided at the ends (0 for
/// fewer than two samples).
fn central_differences(t: &[f64], y: &[f64]) -> Vec<f64> {
    let n = y.len().min(t.len());
    (0..n)
        .map(|k| {
            let (a, b) = (k.saturating_sub(1), (k + 1).min(n.saturating_sub(1)));
            let h = t[b] - t[a];
            if h > 0.0 {
                (y[b] - y[a]) / h
            } else {
                0.0
            }
        })
        .collect()
}

/// The mean power `mean |F·v|` over the samples of a force `f` (N) working at the rate `v`
/// (m/s), W: what an actuator (or a semi-active damper) exchanges with the suspension on
/// average, whichever way. 0 for no samples.
pub fn mean_power(f: &[f64], v: &[f64]) -> f64 {
    let n = f.len().min(v.len());
    if n == 0 {
        return 0.0;
    }
    f.iter().zip(v).map(|(f, v)| (f * v).abs()).sum::<f64>() / n as f64
}

/// The road of one simulation as the solvers see it.
struct RoadInputs<'a> {
    /// `w(t)`, roads first (the actuator entries stay 0).
    input: &'a dyn Fn(f64, &mut DVector<f64>),
    /// The end of the stretch from `t` over which every road input holds its value.
    until: &'a dyn Fn(f64) -> f64,
    /// A random road's sinusoids `(ω, ŵ per road input)`: its stationary state.
    sines: Vec<(f64, Vec<Complex<f64>>)>,
    /// The times at which an input jumps.
    jumps: Vec<f64>,
    /// The jumps and where a bump, sine or chirp starts or ends.
    breaks: Vec<f64>,
}

impl RoadInputs<'_> {
    /// The times a `method` solve must split at: rk45 also ends a step where a bump, sine or
    /// chirp starts or ends (`Profile::breakpoints`); the others split at the jumps only.
    fn stops(&self, method: Method) -> Vec<f64> {
        if method == Method::Rk45 {
            self.breaks.clone()
        } else {
            self.jumps.clone()
        }
    }
}

/// A plan integrated: the samples, the forces of a controlled run, the matrix whose
/// eigenvalues set the fixed-step stability limit, the method that produced the samples, and
/// what the loop had to say.
struct Solution {
    solved: Solved,
    forces: Vec<(String, Vec<f64>)>,
    a_eff: DMatrix<f64>,
    method_used: Method,
    warnings: Vec<Warning>,
}

/// The solve step: the open loop or the controlled loop (see [`solve_open`],
/// [`solve_closed`]).
fn solve_plan(
    plan: &Plan,
    road: &RoadInputs,
    mech: &Mechanics,
    ss: &StateSpace,
    s: &Simulation,
    cancel: &Token,
) -> Result<Solution, ExperimentError> {
    match &s.controller {
        None => solve_open(plan, road, ss, s, cancel),
        Some(c) => solve_closed(plan, road, mech, ss, s, c, cancel),
    }
}

/// The plant alone: the exact method solves the selected outputs in modal form when the basis
/// is trusted (issue 11; the same samples as the exact solver's `C X + D W`), the others the
/// states. A random road adds its stationary state to `x(0⁻)`.
fn solve_open(
    plan: &Plan,
    road: &RoadInputs,
    ss: &StateSpace,
    s: &Simulation,
    cancel: &Token,
) -> Result<Solution, ExperimentError> {
    let plant = LinearSystem {
        a: &ss.a,
        b: &ss.b,
        input: road.input,
    };
    let sys = WithJumps {
        sys: &plant,
        jumps: road.stops(s.method),
    };
    // the modal form for the exact solver and a random road's stationary state
    let modal = modal_form(
        s.method == Method::Exact || !road.sines.is_empty(),
        &ss.a,
        cancel,
    )?;
    let x0 = &plan.x0 + stationary_state_with(&ss.a, &ss.b, modal.as_ref(), &road.sines, cancel)?;
    let solved = if s.method == Method::Exact {
        let held = solve::WithHolds {
            sys: &sys,
            until: road.until,
        };
        let run = run_of(&held, &x0, s, cancel);
        Solved::Outputs(solve::exact_outputs(
            run,
            modal.as_ref(),
            &plan.sel.c,
            &plan.sel.d,
        )?)
    } else {
        Solved::States(s.method.solver().integrate(run_of(&sys, &x0, s, cancel))?)
    };
    Ok(Solution {
        solved,
        forces: Vec::new(),
        a_eff: ss.a.clone(),
        method_used: s.method,
        warnings: Vec::new(),
    })
}

/// The plant under `c`: the exact method solves the linear loop in modal form (the selected
/// outputs and the commanded forces, issue 11), kept when no force reaches its limit, else
/// re-solved with rk45 on the saturated loop (and says so); the other methods solve the
/// loop's states. A random road adds the stationary state of the loop actually simulated
/// (controller states too).
fn solve_closed(
    plan: &Plan,
    road: &RoadInputs,
    mech: &Mechanics,
    ss: &StateSpace,
    s: &Simulation,
    c: &ControllerSpec,
    cancel: &Token,
) -> Result<Solution, ExperimentError> {
    let cl =
        control::closed_loop_cancellable(mech, ss, c, road.input, cancel).map_err(|e| match e {
            e @ control::ControlError::Spec(_) => InputError::Controller(e).into(),
            control::ControlError::Cancelled(c) => ExperimentError::Cancelled(c),
            other => ExperimentError::Unstable {
                label: None,
                cause: UnstableCause::Loop(other),
            },
        })?;
    let sys = WithJumps {
        sys: cl.dynamics(),
        jumps: road.stops(s.method),
    };
    let mut x0 = cl.x0(&plan.x0);
    let linear = cl.dynamics().linear();
    let modal = match linear {
        Some((a, _)) => modal_form(
            s.method == Method::Exact || !road.sines.is_empty(),
            a,
            cancel,
        )?,
        None => None,
    };
    if let (false, Some((a_cl, b_cl))) = (road.sines.is_empty(), linear) {
        x0 += stationary_state_with(a_cl, b_cl, modal.as_ref(), &road.sines, cancel)?;
    }
    // a solve of the loop's states: the forces from them, then the plant's states
    let states = |method: Method, sys: &WithJumps| -> Result<_, ExperimentError> {
        let traj = method.solver().integrate(run_of(sys, &x0, s, cancel))?;
        let forces = cl.forces(&traj);
        Ok((Solved::States(cl.plant_trajectory(traj)), forces))
    };
    let mut warnings = Vec::new();
    let (solved, forces, method_used) = if s.method == Method::Exact {
        let (rows_c, rows_d) = cl.output_rows(&plan.sel.c, &plan.sel.d);
        let held = solve::WithHolds {
            sys: &sys,
            until: road.until,
        };
        let run = run_of(&held, &x0, s, cancel);
        let mut out = solve::exact_outputs(run, modal.as_ref(), &rows_c, &rows_d)?;
        let cmd = out.y.split_off(plan.sel.c.nrows());
        match cl.limit_exceeded_in(&out.t, &cmd) {
            None => {
                let forces = cl.actuator_names.iter().cloned().zip(cmd).collect();
                (Solved::Outputs(out), forces, Method::Exact)
            }
            Some(msg) => {
                // the exact solver is linear: re-solve the saturated loop with rk45
                warnings.push(Warning::ForceLimit(msg));
                let sys = WithJumps {
                    sys: cl.dynamics(),
                    jumps: road.stops(Method::Rk45),
                };
                let (solved, forces) = states(Method::Rk45, &sys)?;
                (solved, forces, Method::Rk45)
            }
        }
    } else {
        let (solved, forces) = states(s.method, &sys)?;
        (solved, forces, s.method)
    };
    warnings.extend(cl.warnings.iter().cloned().map(Warning::Controller));
    Ok(Solution {
        solved,
        forces,
        a_eff: cl.a_closed.clone(),
        method_used,
        warnings,
    })
}

/// The solve of `sys` from `x0` over the simulation's samples, stopped by `cancel`.
fn run_of<'a>(
    sys: &'a dyn solve::Dynamics,
    x0: &'a DVector<f64>,
    s: &Simulation,
    cancel: &'a Token,
) -> solve::Run<'a> {
    solve::Run::new(sys, x0, s.dt, s.t_end).cancelled_by(cancel)
}

/// The modal form of `a` when `wanted` (and computable: else `None`, and the callers use the
/// matrix-exponential and LU paths); only a cancel is an error.
fn modal_form(
    wanted: bool,
    a: &DMatrix<f64>,
    cancel: &Token,
) -> Result<Option<crate::lti::ModalForm>, ExperimentError> {
    if !wanted {
        return Ok(None);
    }
    match crate::lti::ModalForm::new_cancellable(a, cancel) {
        Ok(m) => Ok(Some(m)),
        Err(crate::lti::LtiError::Cancelled(c)) => Err(c.into()),
        Err(_) => Ok(None),
    }
}

/// The report step: the stability warnings of the fixed-step methods, the divergence, the
/// outputs `Y = C X + D W + y0` (or the modal solver's own plus `y0`) and each output's final
/// value (the DC gain times the road at `t_end`, plus `y0`).
fn report(
    plan: &Plan,
    solution: Solution,
    road: &RoadInputs,
    s: &Simulation,
    model: &str,
) -> Series {
    let Solution {
        solved,
        forces,
        a_eff,
        method_used,
        mut warnings,
    } = solution;
    let sel = &plan.sel;
    // the stability limit matters for the fixed-step methods only (an eigenvalue solve is
    // not free on a slider move)
    let eigs = match s.method {
        Method::Euler | Method::Rk4 => crate::lti::eigenvalues(&a_eff).unwrap_or_default(),
        _ => Vec::new(),
    };
    let stability_limit = solve::stability_limit(s.method, &eigs);
    // Euler's |1 + hλ| > 1 for every h > 0 when Re λ = 0
    if s.method == Method::Euler {
        if let Some(l) = eigs.iter().find(|l| analysis::is_undamped(**l)) {
            warnings.push(Warning::EulerUndamped { omega: l.im.abs() });
        }
    }
    if let Some(limit) = stability_limit.filter(|&lim| s.dt > lim) {
        warnings.push(Warning::AboveStabilityLimit {
            method: s.method,
            dt: s.dt,
            limit,
        });
    }
    let (t_samples, mut y_rows, diverged_at) = match solved {
        Solved::Outputs(o) => (o.t, o.y, o.diverged_at),
        Solved::States(traj) => {
            // outputs: Y = C X + D W
            let y = &sel.c * &traj.x + &sel.d * &traj.w;
            let rows = (0..y.nrows())
                .map(|i| y.row(i).iter().copied().collect())
                .collect();
            (traj.t, rows, traj.diverged_at)
        }
    };
    // each output's constant (`contact(TYRE)`'s static load): the solvers work about the
    // static equilibrium, the samples are the output itself (nonlinear physics computes its
    // outputs from the rows with their offsets already)
    for (row, &y0) in y_rows.iter_mut().zip(sel.y0.iter()) {
        if y0 != 0.0 && s.physics == Physics::Linear {
            row.iter_mut().for_each(|y| *y += y0);
        }
    }
    if let Some(t) = diverged_at {
        warnings.push(Warning::Diverged {
            method: s.method,
            t,
        });
    }
    let (validity, power) =
        plan.validity
            .report(&mut y_rows, &t_samples, &forces, diverged_at.is_some());
    warnings.extend(validity);
    let dc = analysis::dc_gain(sel);
    let mut w_end = DVector::zeros(sel.inputs.len());
    (road.input)(s.t_end, &mut w_end);
    let final_values = (0..plan.validity.asked.min(sel.outputs.len()))
        .map(|i| dc.as_ref().map(|g| (g.row(i) * &w_end)[0] + sel.y0[i]))
        .collect();
    let outputs = sel
        .outputs
        .iter()
        .zip(&sel.output_units)
        .zip(y_rows)
        .map(|((n, u), y)| (n.clone(), u.clone(), y))
        .collect();
    Series {
        model: model.to_string(),
        method: s.method,
        method_used,
        t: t_samples,
        outputs,
        forces,
        diverged_at,
        warnings,
        stability_limit,
        final_values,
        event: analysis::InputEvent::of(&s.roads, &s.initial),
        physics: Physics::Linear,
        nonlinear_events: Vec::new(),
        power,
    }
}

/// A time response as the solvers return it: the states (then `Y = C X + D W`) or, from the
/// modal exact solver, the outputs themselves.
enum Solved {
    States(solve::Trajectory),
    Outputs(solve::Outputs),
}

/// The stationary states check their token once every this many sinusoids.
pub const STATIONARY_CANCEL_INTERVAL: usize = 16;

/// [`stationary_state`] through the modal form of A when it is trusted and A has no undamped
/// eigenvalue: `x(0) = Re[V Σ_k (jω_k I − Λ)⁻¹ W B ŵ_k]`, O(n·m) a sinusoid after one product
/// `W B` (a random road has 200 of them; the LU solves cost O(n³) each). Otherwise, or
/// without `modal`, the LU solves of [`stationary_state`]. The two agree to the modal sums'
/// round-off (`2e-12·max(κ, 500)`, see [`crate::lti::MODAL_CONDITION_LIMIT`]).
///
/// `cancel` is checked every [`STATIONARY_CANCEL_INTERVAL`] sinusoids (in both paths).
pub fn stationary_state_with(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    modal: Option<&crate::lti::ModalForm>,
    sines: &[(f64, Vec<Complex<f64>>)],
    cancel: &Token,
) -> Result<DVector<f64>, ExperimentError> {
    let n = a.nrows();
    if sines.is_empty() {
        return Ok(DVector::zeros(n));
    }
    let usable = modal.filter(|m| {
        m.trusted()
            && m.v.nrows() == n
            && m.w.nrows() == n
            && !m.eigenvalues.iter().any(|l| crate::lti::is_undamped(*l))
    });
    let Some(m) = usable else {
        return stationary_state(a, b, sines, cancel);
    };
    let wb = &m.w * b.map(|v| Complex::new(v, 0.0));
    let mut z = vec![Complex::new(0.0, 0.0); n];
    for (k, (w, amp)) in sines.iter().enumerate() {
        if k.is_multiple_of(STATIONARY_CANCEL_INTERVAL) {
            cancel.check()?;
        }
        for (q, zq) in z.iter_mut().enumerate() {
            let u: Complex<f64> = amp
                .iter()
                .take(b.ncols())
                .enumerate()
                .map(|(j, aj)| wb[(q, j)] * aj)
                .sum();
            *zq += u / (Complex::new(0.0, *w) - m.eigenvalues[q]);
        }
    }
    let x = DVector::from_fn(n, |i, _| {
        (0..n).map(|q| m.v[(i, q)] * z[q]).sum::<Complex<f64>>().re
    });
    if x.iter().all(|v| v.is_finite()) {
        Ok(x)
    } else {
        Err(NumericsError::StationaryNotFinite.into())
    }
}

/// The stationary state at t = 0 of `x' = A x + B w` driven by the sinusoids
/// `w(t) = Σ Re[ŵ_k e^{jω_k t}]` (road inputs first; missing entries are 0):
/// `x(0) = Σ Re[(jω_k I − A)⁻¹ B ŵ_k]`, the sum of the steady-state responses (A stable or at
/// least without eigenvalues at ±jω_k). Zero for no sinusoids. `cancel` is checked every
/// [`STATIONARY_CANCEL_INTERVAL`] sinusoids (one O(n³) solve each).
pub fn stationary_state(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    sines: &[(f64, Vec<Complex<f64>>)],
    cancel: &Token,
) -> Result<DVector<f64>, ExperimentError> {
    let n = a.nrows();
    let mut x = DVector::<f64>::zeros(n);
    let ac = a.map(|v| Complex::new(v, 0.0));
    for (k, (w, amp)) in sines.iter().enumerate() {
        if k.is_multiple_of(STATIONARY_CANCEL_INTERVAL) {
            cancel.check()?;
        }
        let mut bw = DVector::<Complex<f64>>::zeros(n);
        for (j, aj) in amp.iter().enumerate().take(b.ncols()) {
            for i in 0..n {
                bw[i] += b[(i, j)] * aj;
            }
        }
        let mut m = -&ac;
        for i in 0..n {
            m[(i, i)] += Complex::new(0.0, *w);
        }
        let sol = m.lu().solve(&bw).ok_or_else(|| {
            ExperimentError::from(NumericsError::NoStationaryState {
                freq_hz: w / std::f64::consts::TAU,
            })
        })?;
        for i in 0..n {
            x[i] += sol[i].re;
        }
    }
    if x.iter().all(|v| v.is_finite()) {
        Ok(x)
    } else {
        Err(NumericsError::StationaryNotFinite.into())
    }
}

/// Resolves the input and output of a Bode spec and computes the response (`cancel` as in
/// [`analysis::bode`]).
pub fn run_bode(
    ss: &StateSpace,
    b: &BodeSpec,
    cancel: &Token,
) -> Result<FrequencyResponse, ExperimentError> {
    let input = match &b.from {
        Some(n) => ss
            .input_index(n)
            .ok_or_else(|| unknown_name("input", n, &ss.inputs, ""))?,
        None => 0,
    };
    let output = match &b.to {
        Some(n) => ss
            .output_index(n)
            .ok_or_else(|| unknown_name("output", n, &ss.outputs, ""))?,
        None => 0,
    };
    if ss.outputs.is_empty() || ss.inputs.is_empty() {
        return Err(InputError::NoInputsOrOutputs.into());
    }
    if !(b.f_min > 0.0 && b.f_max > b.f_min && b.f_max.is_finite()) {
        return Err(InputError::BadFrequencyRange(b.f_min, b.f_max).into());
    }
    if !(2..=100_000).contains(&b.points) {
        return Err(InputError::BadPoints(b.points).into());
    }
    analysis::bode(ss, input, output, (b.f_min, b.f_max, b.points), cancel)
        .map_err(ExperimentError::from)
}

pub use crate::diag::unknown;

/// [`InputError::Unknown`] for `name` of `kind` among `known` (with [`unknown`]'s message).
fn unknown_name(kind: &'static str, name: &str, known: &[String], model: &str) -> InputError {
    InputError::Unknown {
        kind,
        name: name.to_string(),
        message: unknown(kind, name, known, model),
    }
}

/// "exact, rk45, rk4, euler": the methods, for messages (from [`Method::ALL`]).
pub fn method_names() -> String {
    Method::ALL.map(Method::name).join(", ")
}
