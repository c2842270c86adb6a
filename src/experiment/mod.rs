//! The one thing the command line, lessons and sliders all run: a model, parameter values,
//! and what to compute (a time response, a frequency response or the modes).
//! A slider changes one parameter and re-runs one experiment; nothing else.

use crate::analysis::{self, FrequencyResponse, Modes};
use crate::control::{self, ControllerSpec};
use crate::lti::StateSpace;
use crate::mechanics::{self, Mechanics};
use crate::model::Model;
use crate::road::{RoadSet, RoadSpec, SampledRoad};
use crate::solve::{self, LinearSystem, Method, WithJumps};
use nalgebra::{Complex, DMatrix, DVector};
use std::sync::Arc;

mod error;
mod rerun;

pub use error::{ExperimentError, InputError, NumericsError, UnstableCause};
pub use rerun::slider_rerun;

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
    /// An optional feedback controller on the model's actuators.
    pub controller: Option<ControllerSpec>,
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
    /// Things the student should know (e.g. "dt is above Euler's stability limit").
    pub warnings: Vec<String>,
    /// Largest stable step of the method for this model, s (fixed-step methods).
    pub stability_limit: Option<f64>,
    /// The steady-state value of each output for the final road input (DC gain).
    pub final_values: Vec<Option<f64>>,
    /// The first input event, which `t_peak` and settling are measured from.
    pub event: analysis::InputEvent,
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
        self.run_cancellable(&crate::cancel::Token::never())
    }

    /// Runs the experiment until `token` is cancelled: then `Err(ExperimentError::Cancelled)`.
    pub fn run_cancellable(
        &mut self,
        token: &crate::cancel::Token,
    ) -> Result<Outcome, ExperimentError> {
        let result = match token.flag() {
            Some(flag) => crate::solve::with_cancel(flag, || self.run_uncancelled()),
            None => self.run_uncancelled(),
        };
        token.check()?;
        result
    }

    fn run_uncancelled(&mut self) -> Result<Outcome, ExperimentError> {
        let (mech, ss) = self.system()?;
        match self.kind.clone() {
            Kind::Modes => analysis::modes(&mech, &ss)
                .map(Outcome::Modes)
                .map_err(ExperimentError::from),
            Kind::Bode(b) => run_bode(&ss, &b).map(Outcome::Bode),
            Kind::Simulate(s) => self.simulate(&mech, &ss, &s).map(Outcome::Series),
        }
    }

    fn simulate(
        &mut self,
        mech: &Mechanics,
        ss: &StateSpace,
        s: &Simulation,
    ) -> Result<Series, ExperimentError> {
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
        let sel = ss
            .select_outputs(&out_names)
            .ok_or(NumericsError::Internal("outputs checked above"))?;
        if !(s.dt > 0.0 && s.dt.is_finite()) {
            return Err(InputError::BadStep(s.dt).into());
        }
        if !(s.t_end > 0.0 && s.t_end.is_finite()) {
            return Err(InputError::BadEnd(s.t_end).into());
        }
        // checked: a count from user numbers never overflows (issue 10)
        let count = solve::sample_count(s.dt, s.t_end).map_err(InputError::Samples)?;
        // road samples (cached across slider moves)
        let key = (
            mech.road_x.clone(),
            mech.road_y.clone(),
            s.dt.to_bits(),
            s.t_end.to_bits(),
            s.roads.iter().map(|r| r.text.clone()).collect::<Vec<_>>(),
        );
        let fresh = match &self.road_cache {
            Some(c) => c.key != key,
            None => true,
        };
        if fresh {
            let mut set = RoadSet::new(
                &s.roads,
                &ss.inputs[..ss.n_road],
                &mech.road_x,
                &mech.road_y,
            )
            .map_err(InputError::Road)?;
            // random roads: one table per track over the run (issue 11), with a step of margin
            // (kept from the previous set when only the wheel positions changed)
            set.tabulate(
                -s.dt,
                s.t_end + s.dt,
                self.road_cache.as_ref().map(|c| c.road.set()),
            );
            self.road_cache = Some(RoadCache {
                key,
                road: SampledRoad::new(set, ss.n_road, s.dt, count),
            });
        }
        let cache = self
            .road_cache
            .as_ref()
            .ok_or(NumericsError::Internal("the road cache is filled above"))?;
        // one reader per solve: rk45 asks twice for each step's end (issue 11)
        let reader = cache.road.reader();
        let road = |t: f64, w: &mut DVector<f64>| reader.fill(t, w);
        // the stretches over which every road input holds its value (the modal exact solver
        // advances them without reading the road)
        let until = |t: f64| cache.road.set().constant_until(t);
        // initial state
        let n = ss.n_states();
        let mut x0 = DVector::zeros(n);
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
        // The initial state is the state just before t = 0 (x is continuous across a road
        // step, so a step at t = 0 is a step from this state, as MATLAB's step(G)). The
        // initial conditions given are x(0⁻); a random road adds its stationary state.
        let sines = cache.road.set().sinusoids();
        // the adaptive solver also ends a step where a bump, sine or chirp starts or ends
        // (`Profile::breakpoints`); the others split at the jumps only
        let jumps = cache.road.set().jumps();
        let breaks = cache.road.set().breakpoints();
        let stops = |m: Method| {
            if m == Method::Rk45 {
                breaks.clone()
            } else {
                jumps.clone()
            }
        };
        let mut warnings = Vec::new();
        let solver = s.method.solver();
        let mut method_used = s.method;
        let (traj, forces, a_eff) = match &s.controller {
            None => {
                let plant = LinearSystem {
                    a: &ss.a,
                    b: &ss.b,
                    input: &road,
                };
                let sys = WithJumps {
                    sys: &plant,
                    jumps: stops(s.method),
                };
                // the modal form for the exact solver and a random road's stationary state
                let modal = (s.method == Method::Exact || !sines.is_empty())
                    .then(|| crate::lti::ModalForm::new(&ss.a).ok())
                    .flatten();
                let x0 = &x0 + stationary_state_with(&ss.a, &ss.b, modal.as_ref(), &sines)?;
                if s.method == Method::Exact {
                    // only the selected outputs, in modal form when the basis is trusted
                    // (issue 11); the same samples as the exact solver's C X + D W
                    let held = solve::WithHolds {
                        sys: &sys,
                        until: &until,
                    };
                    let out = solve::exact_outputs(
                        &held,
                        modal.as_ref(),
                        &sel.c,
                        &sel.d,
                        &x0,
                        s.dt,
                        s.t_end,
                    )
                    .map_err(ExperimentError::from)?;
                    (Solved::Outputs(out), Vec::new(), ss.a.clone())
                } else {
                    let traj = solver
                        .solve(&sys, &x0, s.dt, s.t_end)
                        .map_err(ExperimentError::from)?;
                    (Solved::States(traj), Vec::new(), ss.a.clone())
                }
            }
            Some(c) => {
                let cl = control::closed_loop(mech, ss, c, &road).map_err(|e| match e {
                    e @ control::ControlError::Spec(_) => InputError::Controller(e).into(),
                    other => ExperimentError::Unstable {
                        label: None,
                        cause: UnstableCause::Loop(other),
                    },
                })?;
                let sys = WithJumps {
                    sys: cl.dynamics(),
                    jumps: stops(s.method),
                };
                // the stationary state of the loop actually simulated (controller states too)
                let mut x0 = cl.x0(&x0);
                let modal = (s.method == Method::Exact || !sines.is_empty())
                    .then(|| {
                        cl.dynamics()
                            .linear()
                            .and_then(|(a, _)| crate::lti::ModalForm::new(a).ok())
                    })
                    .flatten();
                if let (false, Some((a_cl, b_cl))) = (sines.is_empty(), cl.dynamics().linear()) {
                    x0 += stationary_state_with(a_cl, b_cl, modal.as_ref(), &sines)?;
                }
                if s.method == Method::Exact {
                    // the linear loop in modal form, the selected outputs and the commanded
                    // forces only (issue 11); kept when no force reaches its limit
                    let (rows_c, rows_d) = cl.output_rows(&sel.c, &sel.d);
                    let held = solve::WithHolds {
                        sys: &sys,
                        until: &until,
                    };
                    let mut out = solve::exact_outputs(
                        &held,
                        modal.as_ref(),
                        &rows_c,
                        &rows_d,
                        &x0,
                        s.dt,
                        s.t_end,
                    )
                    .map_err(ExperimentError::from)?;
                    let cmd = out.y.split_off(sel.c.nrows());
                    match cl.limit_exceeded_in(&out.t, &cmd) {
                        None => {
                            warnings.extend(cl.warnings.clone());
                            let forces = cl.actuator_names.iter().cloned().zip(cmd).collect();
                            (Solved::Outputs(out), forces, cl.a_closed.clone())
                        }
                        Some(msg) => {
                            // the exact solver is linear: re-solve the saturated loop with
                            // rk45 (and say so)
                            warnings.push(msg);
                            method_used = Method::Rk45;
                            let sys = WithJumps {
                                sys: cl.dynamics(),
                                jumps: stops(method_used),
                            };
                            let traj = method_used
                                .solver()
                                .solve(&sys, &x0, s.dt, s.t_end)
                                .map_err(ExperimentError::from)?;
                            let forces = cl.forces(&traj);
                            warnings.extend(cl.warnings.clone());
                            let traj = cl.plant_trajectory(traj);
                            (Solved::States(traj), forces, cl.a_closed.clone())
                        }
                    }
                } else {
                    let traj = solver
                        .solve(&sys, &x0, s.dt, s.t_end)
                        .map_err(ExperimentError::from)?;
                    let forces = cl.forces(&traj);
                    let traj = cl.plant_trajectory(traj);
                    warnings.extend(cl.warnings.clone());
                    (Solved::States(traj), forces, cl.a_closed.clone())
                }
            }
        };
        // the stability limit matters for the fixed-step methods only (an eigenvalue solve
        // is not free on a slider move)
        let eigs = match s.method {
            Method::Euler | Method::Rk4 => crate::lti::eigenvalues(&a_eff).unwrap_or_default(),
            _ => Vec::new(),
        };
        let stability_limit = solve::stability_limit(s.method, &eigs);
        // Euler's |1 + hλ| > 1 for every h > 0 when Re λ = 0
        if s.method == Method::Euler {
            if let Some(l) = eigs.iter().find(|l| analysis::is_undamped(**l)) {
                warnings.push(format!(
                    "no time step is stable for an undamped mode (λ = ±{}j 1/s, {} Hz): Euler multiplies its amplitude by √(1 + h²ω²) > 1 at every step, so any motion of it grows without bound",
                    crate::fmt_sig(l.im.abs(), 4),
                    crate::fmt_sig(l.im.abs() / std::f64::consts::TAU, 4)
                ));
            }
        }
        if let Some(lim) = stability_limit {
            if s.dt > lim {
                warnings.push(format!(
                    "dt = {} s is above the {} stability limit {} s: the numerical solution grows without bound",
                    crate::fmt_num(s.dt),
                    s.method.name(),
                    crate::fmt_sig(lim, 3)
                ));
            }
        }
        let (t_samples, y_rows, diverged_at) = match traj {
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
        if let Some(t) = diverged_at {
            warnings.push(format!(
                "the {} solution diverged at t = {} s (|x| > {:e}); the samples stop there",
                s.method.name(),
                crate::fmt_sig(t, 4),
                solve::DIVERGENCE_BOUND
            ));
        }
        let dc = analysis::dc_gain(&sel);
        let w_end = {
            let mut w = DVector::zeros(ss.inputs.len());
            road(s.t_end, &mut w);
            w
        };
        let final_values = (0..sel.outputs.len())
            .map(|i| dc.as_ref().map(|g| (g.row(i) * &w_end)[0]))
            .collect();
        let outputs = sel
            .outputs
            .iter()
            .zip(&sel.output_units)
            .zip(y_rows)
            .map(|((n, u), y)| (n.clone(), u.clone(), y))
            .collect();
        Ok(Series {
            model: self.model.id.clone(),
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
        })
    }
}

/// A time response as the solvers return it: the states (then `Y = C X + D W`) or, from the
/// modal exact solver, the outputs themselves.
enum Solved {
    States(solve::Trajectory),
    Outputs(solve::Outputs),
}

/// [`stationary_state`] through the modal form of A when it is trusted and A has no undamped
/// eigenvalue: `x(0) = Re[V Σ_k (jω_k I − Λ)⁻¹ W B ŵ_k]`, O(n·m) a sinusoid after one product
/// `W B` (a random road has 200 of them; the LU solves cost O(n³) each). Otherwise, or
/// without `modal`, the LU solves of [`stationary_state`]. The two agree to the modal sums'
/// round-off (`2e-12·max(κ, 500)`, see [`crate::lti::MODAL_CONDITION_LIMIT`]).
pub fn stationary_state_with(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    modal: Option<&crate::lti::ModalForm>,
    sines: &[(f64, Vec<Complex<f64>>)],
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
        return stationary_state(a, b, sines);
    };
    let wb = &m.w * b.map(|v| Complex::new(v, 0.0));
    let mut z = vec![Complex::new(0.0, 0.0); n];
    for (w, amp) in sines {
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
/// least without eigenvalues at ±jω_k). Zero for no sinusoids.
pub fn stationary_state(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    sines: &[(f64, Vec<Complex<f64>>)],
) -> Result<DVector<f64>, ExperimentError> {
    let n = a.nrows();
    let mut x = DVector::<f64>::zeros(n);
    let ac = a.map(|v| Complex::new(v, 0.0));
    for (w, amp) in sines {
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

/// Resolves the input and output of a Bode spec and computes the response.
pub fn run_bode(ss: &StateSpace, b: &BodeSpec) -> Result<FrequencyResponse, ExperimentError> {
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
    analysis::bode(ss, input, output, b.f_min, b.f_max, b.points).map_err(ExperimentError::from)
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
