//! The answer functions: an [`AnswerContext`] evaluates `mode_freq(1)`, `peak(body)`, ... on a
//! chart spec, running each experiment (modes, time response, Bode) at most once.

use super::super::ChartSpec;
use crate::analysis::{FrequencyResponse, Modes};
use crate::cancel::Token;
use crate::experiment::{Experiment, Kind, Outcome, Series};
use crate::expr::{self, Context, Expr};
use crate::solve::{self, Method};
use std::cell::RefCell;

pub(super) struct AnswerContext<'a> {
    spec: &'a ChartSpec,
    params: Vec<f64>,
    /// Every run stops when it is cancelled (the page was left, a newer answer was asked).
    token: &'a Token,
    modes: RefCell<Option<Modes>>,
    series: RefCell<Option<Series>>,
    bode: RefCell<Option<FrequencyResponse>>,
}

impl<'a> AnswerContext<'a> {
    pub(super) fn new(
        spec: &'a ChartSpec,
        params: Vec<f64>,
        token: &'a Token,
    ) -> AnswerContext<'a> {
        AnswerContext {
            spec,
            params,
            token,
            modes: RefCell::new(None),
            series: RefCell::new(None),
            bode: RefCell::new(None),
        }
    }
}

impl AnswerContext<'_> {
    fn experiment(&self, kind: Kind) -> Experiment {
        let mut e = Experiment::new(self.spec.model.clone(), kind);
        e.params = self.params.clone();
        e
    }

    fn modes(&self) -> Result<Modes, String> {
        if let Some(m) = self.modes.borrow().as_ref() {
            return Ok(m.clone());
        }
        let Outcome::Modes(m) = self
            .experiment(Kind::Modes)
            .run_cancellable(self.token)
            .map_err(|e| e.to_string())?
        else {
            return Err("internal: modes".into());
        };
        *self.modes.borrow_mut() = Some(m.clone());
        Ok(m)
    }

    fn series(&self) -> Result<Series, String> {
        if let Some(s) = self.series.borrow().as_ref() {
            return Ok(s.clone());
        }
        let s = self.series_by(self.spec.simulation.method, true)?;
        *self.series.borrow_mut() = Some(s.clone());
        Ok(s)
    }

    /// The experiment's time response solved by `method`, with its first controller or
    /// passive (not cached).
    fn series_by(&self, method: Method, controlled: bool) -> Result<Series, String> {
        let mut sim = self.spec.simulation.clone();
        sim.method = method;
        sim.outputs.clear();
        if let Some(c) = self.spec.controllers.first().filter(|_| controlled) {
            sim.controller = Some(c.clone());
        }
        // nonlinear physics solves `exact` by rk45; a semi-active law runs nonlinear
        let sim = crate::scenario::effective(sim);
        let Outcome::Series(s) = self
            .experiment(Kind::Simulate(sim))
            .run_cancellable(self.token)
            .map_err(|e| e.to_string())?
        else {
            return Err("internal: simulate".into());
        };
        if let Some(t) = s.diverged_at {
            return Err(format!(
                "the simulation diverged at t = {} s",
                crate::fmt_sig(t, 3)
            ));
        }
        Ok(s)
    }

    fn bode(&self) -> Result<FrequencyResponse, String> {
        if let Some(b) = self.bode.borrow().as_ref() {
            return Ok(b.clone());
        }
        let Outcome::Bode(b) = self
            .experiment(Kind::Bode(self.spec.bode.clone()))
            .run_cancellable(self.token)
            .map_err(|e| e.to_string())?
        else {
            return Err("internal: bode".into());
        };
        *self.bode.borrow_mut() = Some(b.clone());
        Ok(b)
    }

    fn index(&self, name: &str, args: &[Expr], count: usize, what: &str) -> Result<usize, String> {
        let [a] = args else {
            return Err(format!(
                "{name}(n) takes one argument, the {what} number (1 = lowest)"
            ));
        };
        let n = expr::eval(a, self).map_err(|e| e.message)?;
        if n.fract() != 0.0 || n < 1.0 {
            return Err(format!("{name}({n}): n must be a whole number >= 1"));
        }
        let n = n as usize;
        if n > count {
            return Err(format!("{name}({n}): there are only {count} {what}s"));
        }
        Ok(n - 1)
    }

    fn output<'s>(&self, name: &str, args: &[Expr], s: &'s Series) -> Result<&'s [f64], String> {
        let [Expr::Name(out)] = args else {
            return Err(format!(
                "{name}(OUTPUT) takes the name of an output, e.g. {name}(body)"
            ));
        };
        s.output(out).ok_or_else(|| {
            let names: Vec<String> = s.outputs.iter().map(|o| o.0.clone()).collect();
            crate::diag::unknown("output", out, &names, &self.spec.model.id)
        })
    }

    /// `lift_off_time`, `airborne_time`, `min_contact` ([`super::contact`]): the optional
    /// argument is a tyre's id (default: the worst tyre).
    fn contact(&self, name: &str, args: &[Expr]) -> Result<f64, String> {
        let model = &self.spec.model;
        let tyres: Vec<String> = model.tyres.iter().map(|t| t.id.clone()).collect();
        let which = match args {
            [] => None,
            [Expr::Name(t)] if tyres.contains(t) => Some(t.as_str()),
            [Expr::Name(t)] => {
                return Err(format!(
                    "{name}({t}): {}",
                    crate::diag::unknown("tyre", t, &tyres, &model.id)
                ))
            }
            _ => {
                return Err(format!(
                "{name}([TYRE]) takes no argument (the worst tyre) or a tyre's id, e.g. {name}({})",
                tyres.first().map_or("tyre", String::as_str)
            ))
            }
        };
        let s = self.series()?;
        let contacts = self.contact_outputs()?;
        let lowest = || super::contact::min_contact(&s, &contacts, which);
        match name {
            "lift_off_time" => super::contact::lift_off_time(&s, &tyres, which, lowest),
            "airborne_time" => super::contact::airborne_time(&s, &tyres, which),
            _ => lowest().map(|(_, n)| n).ok_or_else(|| {
                let t = which.or(tyres.first().map(String::as_str)).unwrap_or("tyre");
                format!(
                    "{name}(): model '{}' has no contact output{}; add one under [outputs], e.g. contact = \"contact({t})\"",
                    model.id,
                    which.map_or(String::new(), |t| format!(" of tyre '{t}'"))
                )
            }),
        }
    }

    /// The outputs that are a tyre's contact force `contact(T)` (rows `F_static − force(T)`:
    /// the one element force −1 × tyre T's, the static load as offset).
    fn contact_outputs(&self) -> Result<Vec<super::contact::ContactOutput>, String> {
        use crate::model::ElementForce;
        let (mech, _) = self
            .experiment(Kind::Modes)
            .system()
            .map_err(|e| e.to_string())?;
        Ok(mech
            .outputs
            .iter()
            .filter_map(|o| match o.element_forces.as_slice() {
                [(ElementForce::Tyre(i), w)] if *w == -1.0 && o.offset != 0.0 => mech
                    .nonlinear
                    .tyres
                    .get(*i)
                    .map(|t| super::contact::ContactOutput {
                        tyre: t.id.clone(),
                        output: o.name.clone(),
                    }),
                _ => None,
            })
            .collect())
    }

    fn limit(&self, name: &str, args: &[Expr], method: Method) -> Result<f64, String> {
        if !args.is_empty() {
            return Err(format!("{name}() takes no arguments"));
        }
        let (_, ss) = self
            .experiment(Kind::Modes)
            .system()
            .map_err(|e| e.to_string())?;
        let eigs = ss.eigenvalues().map_err(|e| e.to_string())?;
        solve::stability_limit(method, &eigs)
            .ok_or_else(|| format!("{name}(): no step is stable (an undamped or unstable mode)"))
    }
}

/// The functions of answer expressions.
pub const FUNCTIONS: &[&str] = &[
    "mode_freq",
    "natural_freq",
    "damped_freq",
    "damping_ratio",
    "peak",
    "rms",
    "mean",
    "final",
    "overshoot",
    "settling_time",
    "max_error",
    "peak_force",
    "rms_force",
    "tyre_load_rms",
    "lift_off",
    "static_value",
    "at_t_end",
    "bode_peak_freq",
    "bode_peak_db",
    "stability_limit_euler",
    "stability_limit_rk4",
    "lift_off_time",
    "airborne_time",
    "min_contact",
    "power",
];

impl Context for AnswerContext<'_> {
    fn name(&self, name: &str) -> Result<f64, String> {
        if name == "pi" {
            return Ok(std::f64::consts::PI);
        }
        match self.spec.model.param_index(name) {
            Some(i) => Ok(self.params[i]),
            None => Err(self.spec.model.unknown_param(name)),
        }
    }

    fn call(&self, name: &str, args: &[Expr]) -> Result<f64, String> {
        match name {
            "mode_freq" => {
                let m = self.modes()?;
                Ok(m.undamped[self.index(name, args, m.undamped.len(), "undamped mode")?].freq_hz)
            }
            // f_n = |λ|/2π and f_d = Im λ/2π of the n-th damped mode (by |λ|, as --json)
            "natural_freq" => {
                let m = self.modes()?;
                Ok(m.damped[self.index(name, args, m.damped.len(), "damped mode")?].freq_hz)
            }
            "damped_freq" => {
                let m = self.modes()?;
                Ok(m.damped[self.index(name, args, m.damped.len(), "damped mode")?].damped_freq_hz)
            }
            "damping_ratio" => {
                let m = self.modes()?;
                Ok(m.damped[self.index(name, args, m.damped.len(), "damped mode")?].damping_ratio)
            }
            "peak" | "rms" | "mean" | "final" | "static_value" | "at_t_end" => {
                let s = self.series()?;
                let y = self.output(name, args, &s)?;
                Ok(match name {
                    // the mean over the run's samples: where an asymmetric damper jacks the
                    // car, the nonlinear mean moves away from the linear one
                    "mean" => y.iter().sum::<f64>() / y.len().max(1) as f64,
                    // peak |y|: the largest excursion either way, not the highest point
                    "peak" => y.iter().fold(0.0f64, |a, v| a.max(v.abs())),
                    "rms" => (y.iter().map(|v| v * v).sum::<f64>() / y.len().max(1) as f64).sqrt(),
                    "at_t_end" => y.last().copied().unwrap_or(0.0),
                    // static_value, and final as its alias: the DC value for the road at t_end
                    _ => {
                        let i = match args {
                            [Expr::Name(out)] => s.outputs.iter().position(|o| &o.0 == out),
                            _ => None,
                        };
                        let m = crate::analysis::metrics(
                            &s.t,
                            y,
                            i.and_then(|i| s.final_values.get(i).copied().flatten()),
                            &s.event,
                        );
                        m.static_value.ok_or_else(|| {
                            format!(
                                "{name}(): no static value on a {} road input, which keeps moving; use at_t_end() for the last sample",
                                s.event.kind
                            )
                        })?
                    }
                })
            }
            "max_error" => {
                // max over the run of |y_method − y_exact| at the same samples
                let s = self.series()?;
                let y = self.output(name, args, &s)?;
                let e = self.series_by(Method::Exact, true)?;
                let ye = self.output(name, args, &e)?;
                Ok(y.iter()
                    .zip(ye)
                    .fold(0.0f64, |a, (p, q)| a.max((p - q).abs())))
            }
            "settling_time" => {
                // 2 % settling, s after the first input event (see `analysis::metrics`)
                let s = self.series()?;
                let y = self.output(name, args, &s)?;
                let i = s.outputs.iter().position(|o| o.2.as_slice() == y);
                let fin = i.and_then(|i| s.final_values.get(i).copied().flatten());
                // with a controller, the passive run's band, as `compare` does
                let band = if self.spec.controllers.is_empty() {
                    None
                } else {
                    let p = self.series_by(self.spec.simulation.method, false)?;
                    let yp = self.output(name, args, &p)?;
                    Some(crate::analysis::metrics(&p.t, yp, fin, &p.event).band)
                };
                match crate::analysis::metrics_in_band(&s.t, y, fin, &s.event, band).settling {
                    crate::analysis::Settling::Settled(t) => Ok(t),
                    crate::analysis::Settling::NotSettled => {
                        Err("settling_time(): the response has not settled by t_end".into())
                    }
                    crate::analysis::Settling::NotApplicable => Err(format!(
                        "settling_time(): no settling time on a {} road",
                        s.event.kind
                    )),
                }
            }
            "peak_force" | "rms_force" => {
                // the actuator force of the controlled run, N (max over actuators)
                if !args.is_empty() {
                    return Err(format!("{name}() takes no arguments"));
                }
                let s = self.series()?;
                if s.forces.is_empty() {
                    return Err(format!(
                        "{name}(): the experiment has no controller (add `controller = [...]`)"
                    ));
                }
                Ok(s.forces.iter().fold(0.0f64, |acc, (_, f)| {
                    let v = if name == "peak_force" {
                        f.iter().fold(0.0f64, |a, v| a.max(v.abs()))
                    } else {
                        (f.iter().map(|v| v * v).sum::<f64>() / f.len().max(1) as f64).sqrt()
                    };
                    acc.max(v)
                }))
            }
            "tyre_load_rms" | "lift_off" => {
                // RMS dynamic tyre load k_t δ + c_t δ', N, and the share of time it exceeds the
                // static wheel load (a fraction), max over tyres, as `compare` reports them
                if !args.is_empty() {
                    return Err(format!("{name}() takes no arguments"));
                }
                let s = self.series()?;
                let (mech, _) = self
                    .experiment(Kind::Modes)
                    .system()
                    .map_err(|e| e.to_string())?;
                let names: Vec<String> = s.outputs.iter().map(|o| o.0.clone()).collect();
                let mut outs = crate::control::compare::metric_outputs(&self.spec.model.id, &names)
                    .map_err(|e| e.to_string())?;
                crate::control::compare::tire_loads(&mech, &mut outs);
                let (rms, _, lift) = crate::scenario::compare::tire_metrics(&s, &outs);
                let v = if name == "tyre_load_rms" {
                    rms
                } else {
                    lift.map(|p| p / 100.0)
                };
                v.ok_or_else(|| {
                    format!("{name}(): no tyre-deflection output of this model is a tyre's")
                })
            }
            "overshoot" => {
                // (max y − static) / |static| for a rise (mirrored for a fall), as a fraction;
                // the static value is the DC response to the final road input
                let s = self.series()?;
                let y = self.output(name, args, &s)?;
                let i = s.outputs.iter().position(|o| o.2.as_slice() == y);
                let fin = i.and_then(|i| s.final_values.get(i).copied().flatten());
                crate::analysis::metrics(&s.t, y, fin, &s.event)
                    .overshoot_pct
                    .map(|p| p / 100.0)
                    .ok_or_else(|| {
                        "overshoot(): no static change to overshoot (a free response, or a \
                         sine, chirp or random road)"
                            .to_string()
                    })
            }
            "bode_peak_freq" | "bode_peak_db" => {
                let b = self.bode()?;
                if b.peaks.is_empty() {
                    return Err(format!(
                        "{name}(): the response {} → {} has no resonance peak in {} .. {} Hz",
                        b.from, b.to, self.spec.bode.f_min, self.spec.bode.f_max
                    ));
                }
                let n = self.index(name, args, b.peaks.len(), "resonance peak")?;
                let p = b.peaks[n];
                if name == "bode_peak_freq" {
                    Ok(p.f_hz)
                } else if p.unbounded {
                    Err(format!(
                        "{name}({}): the peak at {} Hz is unbounded (an undamped mode): it has no dB value",
                        n + 1,
                        crate::fmt_sig(p.f_hz, 4)
                    ))
                } else {
                    Ok(p.magnitude_db)
                }
            }
            "lift_off_time" | "airborne_time" | "min_contact" => self.contact(name, args),
            "power" => {
                // mean |F·v| of the dampers a semi-active law drives and of the actuators,
                // summed, W (as `compare`'s power row)
                if !args.is_empty() {
                    return Err(format!("{name}() takes no arguments"));
                }
                let s = self.series()?;
                (!s.power.is_empty())
                    .then(|| s.power.iter().map(|(_, w)| *w).sum::<f64>())
                    .ok_or_else(|| {
                        format!("{name}(): the run has no controller (a semi-active damper or an actuator) whose power to give")
                    })
            }
            "stability_limit_euler" => self.limit(name, args, Method::Euler),
            "stability_limit_rk4" => self.limit(name, args, Method::Rk4),
            _ => {
                let vals: Result<Vec<f64>, String> = args
                    .iter()
                    .map(|a| expr::eval(a, self).map_err(|e| e.message))
                    .collect();
                expr::builtin(name, &vals?).map_err(|e| {
                    if e.starts_with("unknown function") {
                        let mut all: Vec<&str> = FUNCTIONS.to_vec();
                        all.extend([
                            "sqrt", "abs", "min", "max", "exp", "ln", "log10", "sin", "cos",
                        ]);
                        match crate::diag::did_you_mean(name, &all) {
                            Some(b) => format!("unknown function '{name}', did you mean '{b}'?"),
                            None => {
                                format!("unknown function '{name}' (functions: {})", all.join(", "))
                            }
                        }
                    } else {
                        e
                    }
                })
            }
        }
    }
}
