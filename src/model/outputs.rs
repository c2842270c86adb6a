//! Output definitions as linear rows: an output expression such as `x(body) - x(wheel)` or
//! `force(tyre_f)` becomes
//!
//! `y = c_q·q + c_v·q' + c_a·q'' + c_r·r + c_ṙ·ṙ + c_u·u`
//!
//! over the DOFs `q`, the road inputs `r` and the actuator forces `u` (`q''` is eliminated
//! through the equations of motion when the state space is built, in [`crate::lti`]). Points
//! move by `T_P q` ([`super::points`]); a spring's deflection is `(T_from − T_to) q`, its force
//! `k` times that, a damper's force `c (T_from − T_to) q'`, a tyre's deflection `T_P q − r` and
//! its force `k (T_P q − r) + c (T_P q' − ṙ)` (forces tension-positive). A stop's deflection is
//! `(T_from − T_to) q` and its linear force 0 (the linear model has no stops). `contact(TYRE)`
//! is the tyre's total contact force `F_static − force(TYRE)`, N (> 0 presses on the road): the
//! row of `−force(TYRE)` plus the constant `F_static` in [`OutputRow::offset`].
//!
//! The model parser checks every output at the default parameters with [`check_output`]; the
//! assembly in [`crate::mechanics`] builds the rows at the current parameters with
//! [`output_row`].

use super::{Model, OutputDef, PointRef, Value, ValueError};
use crate::expr::{Expr, Op};
use nalgebra::DVector;

/// Which kind of quantity an output is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    Displacement,
    Velocity,
    Acceleration,
    Force,
}

/// A linear output `y = c_q·q + c_v·q' + c_a·q'' + c_r·r + c_u·u` (`q''` is eliminated
/// through the equations of motion when the state space is built).
#[derive(Debug, Clone)]
pub struct OutputRow {
    pub name: String,
    pub unit: String,
    pub q: DVector<f64>,
    pub v: DVector<f64>,
    pub a: DVector<f64>,
    pub r: DVector<f64>,
    /// Road velocity term; must vanish after elimination (checked in `lti`).
    pub rdot: DVector<f64>,
    pub u: DVector<f64>,
    /// A constant added to the row (`contact(TYRE)` = `F_static − force(TYRE)` carries the
    /// static load), in the output's unit; 0 for the other signals. Filled by the assembly,
    /// which knows the static loads.
    pub offset: f64,
    /// The weight of each element force the row contains (`force(E)` terms, `contact(T)`'s
    /// `−force(T)`), so that nonlinear physics can put each element's own law in place of its
    /// linear force: `y_nl = y_lin + Σ w_e (F_e,nl − F_e,lin)`.
    pub element_forces: Vec<(ElementForce, f64)>,
}

/// An element whose force an output names, by its index in its own list of the model (the
/// same order as [`crate::mechanics::Nonlinear`]'s laws).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ElementForce {
    Spring(usize),
    Damper(usize),
    Tyre(usize),
    Stop(usize),
}

/// Why an output expression is not a linear signal of the model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum OutputError {
    #[error("it has no signal; use x(), v(), a(), r(), deflection(), force() or contact()")]
    NoSignal,
    #[error("it adds a {0:?} to a {1:?}; the terms of an output must have one kind")]
    MixedKinds(Quantity, Quantity),
    #[error("it adds a constant to a signal; outputs must be linear in the signals")]
    ConstantPlusSignal,
    #[error("it multiplies two signals; outputs must be linear")]
    Product,
    #[error("it divides by a signal or by zero")]
    Division,
    #[error("it raises a signal to a power; outputs must be linear")]
    Power,
    #[error("{0}() takes one name, e.g. {0}(body)")]
    NotAName(String),
    /// `what` names the kind ("road", "element", "body, point or DOF"); `hint` is a suggestion
    /// or the list of known names.
    #[error("unknown {what} '{name}'{hint}")]
    Unknown {
        what: &'static str,
        name: String,
        hint: String,
    },
    #[error("actuator '{0}' has no deflection; use x() of its points")]
    NoDeflection(String),
    #[error("unknown signal '{0}()'; use x(), v(), a(), r(), deflection(), force() or contact()")]
    UnknownSignal(String),
    /// `contact()` of an element that is not a tyre.
    #[error("contact() takes a tyre; '{name}' is not one{hint}")]
    NotATyre { name: String, hint: String },
    #[error(transparent)]
    Value(#[from] ValueError),
}

/// ", did you mean 'b'?" or " (LABEL: a, b, c)".
fn hint(name: &str, known: &[&str], label: &str) -> String {
    match crate::diag::did_you_mean(name, known) {
        Some(b) => format!(", did you mean '{b}'?"),
        None => format!(" ({label}: {})", known.join(", ")),
    }
}

/// Validates an output definition at the default parameters (called while parsing a model;
/// the static loads do not matter there).
pub fn check_output(model: &Model, o: &OutputDef) -> Result<(), OutputError> {
    output_row(model, &model.defaults(), o, &[]).map(|_| ())
}

/// The linear row of output `o` at parameter values `params`; `static_loads` are the tyres'
/// static loads `F_static`, N, in file order (what `contact(TYRE)` adds as the row's offset;
/// a missing entry counts 0).
pub fn output_row(
    model: &Model,
    params: &[f64],
    o: &OutputDef,
    static_loads: &[f64],
) -> Result<OutputRow, OutputError> {
    let ctx = Ctx {
        model,
        params,
        dof_units: model.dof_units(),
    };
    let lin = ctx.eval(&o.expr)?;
    let Some(kind) = lin.kind else {
        return Err(OutputError::NoSignal);
    };
    let base = if lin.angular_only { "rad" } else { "m" };
    let unit = match kind {
        Quantity::Displacement => base.to_string(),
        Quantity::Velocity => format!("{base}/s"),
        Quantity::Acceleration => format!("{base}/s²"),
        Quantity::Force => "N".to_string(),
    };
    Ok(OutputRow {
        name: o.name.clone(),
        unit,
        q: lin.q,
        v: lin.v,
        a: lin.a,
        r: lin.r,
        rdot: lin.rdot,
        u: lin.u,
        offset: lin
            .contacts
            .iter()
            .map(|&(i, w)| w * static_loads.get(i).copied().unwrap_or(0.0))
            .sum(),
        element_forces: lin.forces,
    })
}

/// A linear combination of signals during output evaluation.
#[derive(Clone)]
struct Lin {
    konst: f64,
    q: DVector<f64>,
    v: DVector<f64>,
    a: DVector<f64>,
    r: DVector<f64>,
    rdot: DVector<f64>,
    u: DVector<f64>,
    kind: Option<Quantity>,
    angular_only: bool,
    /// The weight of each element force in the combination (merged per element).
    forces: Vec<(ElementForce, f64)>,
    /// The weight of each tyre's `contact()` (its static load is the row's offset).
    contacts: Vec<(usize, f64)>,
}

/// Adds `w` to `key`'s weight in `list` (one entry per key, dropped when the sum is 0).
fn merge<K: PartialEq + Copy>(list: &mut Vec<(K, f64)>, key: K, w: f64) {
    match list.iter().position(|(k, _)| *k == key) {
        Some(i) => {
            list[i].1 += w;
            if list[i].1 == 0.0 {
                list.remove(i);
            }
        }
        None if w != 0.0 => list.push((key, w)),
        None => {}
    }
}

impl Lin {
    fn scale(mut self, s: f64) -> Lin {
        self.konst *= s;
        self.q *= s;
        self.v *= s;
        self.a *= s;
        self.r *= s;
        self.rdot *= s;
        self.u *= s;
        for (_, w) in self.forces.iter_mut() {
            *w *= s;
        }
        for (_, w) in self.contacts.iter_mut() {
            *w *= s;
        }
        self.forces.retain(|(_, w)| *w != 0.0);
        self.contacts.retain(|(_, w)| *w != 0.0);
        self
    }

    fn add(mut self, o: &Lin, sign: f64) -> Result<Lin, OutputError> {
        if let (Some(a), Some(b)) = (self.kind, o.kind) {
            if a != b {
                return Err(OutputError::MixedKinds(a, b));
            }
        }
        if self.kind.is_some() && o.kind.is_none() && o.konst != 0.0
            || self.kind.is_none() && o.kind.is_some() && self.konst != 0.0
        {
            return Err(OutputError::ConstantPlusSignal);
        }
        self.konst += sign * o.konst;
        self.q.axpy(sign, &o.q, 1.0);
        self.v.axpy(sign, &o.v, 1.0);
        self.a.axpy(sign, &o.a, 1.0);
        self.r.axpy(sign, &o.r, 1.0);
        self.rdot.axpy(sign, &o.rdot, 1.0);
        self.u.axpy(sign, &o.u, 1.0);
        for &(e, w) in &o.forces {
            merge(&mut self.forces, e, sign * w);
        }
        for &(t, w) in &o.contacts {
            merge(&mut self.contacts, t, sign * w);
        }
        self.kind = self.kind.or(o.kind);
        self.angular_only &= o.angular_only;
        Ok(self)
    }
}

/// What an element name stands for in `deflection()` and `force()`: its `T_from − T_to`
/// (or `T_P` and road index for a tyre) and its coefficients.
enum ElementSignal {
    /// `T_from − T_to`, k, index
    Spring(DVector<f64>, f64, usize),
    /// `T_from − T_to`, c, index
    Damper(DVector<f64>, f64, usize),
    /// `T_P`, road, k, c, index
    Tyre(DVector<f64>, usize, f64, f64, usize),
    Actuator(usize),
    /// `T_from − T_to`, index
    Stop(DVector<f64>, usize),
}

struct Ctx<'a> {
    model: &'a Model,
    params: &'a [f64],
    dof_units: Vec<&'static str>,
}

impl Ctx<'_> {
    fn zero(&self) -> Lin {
        let m = self.model;
        let (n, nr, na) = (m.dofs.len(), m.roads.len(), m.actuators.len());
        Lin {
            konst: 0.0,
            q: DVector::zeros(n),
            v: DVector::zeros(n),
            a: DVector::zeros(n),
            r: DVector::zeros(nr),
            rdot: DVector::zeros(nr),
            u: DVector::zeros(na),
            kind: None,
            angular_only: true,
            forces: Vec::new(),
            contacts: Vec::new(),
        }
    }

    fn konst(&self, x: f64) -> Lin {
        let mut l = self.zero();
        l.konst = x;
        l
    }

    fn eval(&self, e: &Expr) -> Result<Lin, OutputError> {
        match e {
            Expr::Num(x) => Ok(self.konst(*x)),
            Expr::Name(name) => Ok(self.konst(match self.model.param_index(name) {
                Some(i) => self.params[i],
                None if name == "pi" => std::f64::consts::PI,
                None => return Err(self.model.unknown_param_error(name).into()),
            })),
            Expr::Neg(a) => Ok(self.eval(a)?.scale(-1.0)),
            Expr::Bin(op, a, b) => {
                let (a, b) = (self.eval(a)?, self.eval(b)?);
                match op {
                    Op::Add => a.add(&b, 1.0),
                    Op::Sub => a.add(&b, -1.0),
                    Op::Mul if a.kind.is_none() => Ok(b.scale(a.konst)),
                    Op::Mul if b.kind.is_none() => Ok(a.scale(b.konst)),
                    Op::Mul => Err(OutputError::Product),
                    Op::Div if b.kind.is_none() && b.konst != 0.0 => Ok(a.scale(1.0 / b.konst)),
                    Op::Div => Err(OutputError::Division),
                    Op::Pow if a.kind.is_none() && b.kind.is_none() => {
                        Ok(self.konst(a.konst.powf(b.konst)))
                    }
                    Op::Pow => Err(OutputError::Power),
                }
            }
            Expr::Call(f, args) => self.signal(f, args),
        }
    }

    /// The row of a DOF, body or point, and whether it is an angle.
    fn point_row(&self, name: &str) -> Result<(DVector<f64>, bool), OutputError> {
        let model = self.model;
        if let Some(i) = model.dofs.iter().position(|d| d == name) {
            let mut r = DVector::zeros(model.dofs.len());
            r[i] = 1.0;
            return Ok((r, self.dof_units[i] == "rad"));
        }
        match model.point_ref(name) {
            Some(p) => Ok((self.row(&p)?, false)),
            None => {
                let mut names = model.point_names();
                for d in &model.dofs {
                    if !names.contains(d) {
                        names.push(d.clone());
                    }
                }
                let refs: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
                Err(OutputError::Unknown {
                    what: "body, point or DOF",
                    name: name.to_string(),
                    hint: hint(name, &refs, "known"),
                })
            }
        }
    }

    fn row(&self, p: &PointRef) -> Result<DVector<f64>, ValueError> {
        self.model.point_row(p, self.params)
    }

    fn value(&self, v: &Value) -> Result<f64, ValueError> {
        self.model.eval(v, self.params)
    }

    fn signal(&self, f: &str, args: &[Expr]) -> Result<Lin, OutputError> {
        let name = match args {
            [Expr::Name(s)] => s.as_str(),
            _ => return Err(OutputError::NotAName(f.to_string())),
        };
        let mut l = self.zero();
        match f {
            "x" | "v" | "a" => {
                let (row, ang) = self.point_row(name)?;
                l.angular_only = ang;
                match f {
                    "x" => {
                        l.q = row;
                        l.kind = Some(Quantity::Displacement);
                    }
                    "v" => {
                        l.v = row;
                        l.kind = Some(Quantity::Velocity);
                    }
                    _ => {
                        l.a = row;
                        l.kind = Some(Quantity::Acceleration);
                    }
                }
            }
            "r" => {
                let roads: Vec<&str> = self.model.roads.iter().map(|r| r.id.as_str()).collect();
                let i =
                    roads
                        .iter()
                        .position(|r| *r == name)
                        .ok_or_else(|| OutputError::Unknown {
                            what: "road",
                            name: name.to_string(),
                            hint: format!(" (roads: {})", roads.join(", ")),
                        })?;
                l.r[i] = 1.0;
                l.kind = Some(Quantity::Displacement);
                l.angular_only = false;
            }
            "deflection" | "force" => {
                let es = self.element(name)?;
                l.angular_only = false;
                if f == "deflection" {
                    let (t, road) = match es {
                        ElementSignal::Spring(t, ..)
                        | ElementSignal::Damper(t, ..)
                        | ElementSignal::Stop(t, _) => (t, None),
                        ElementSignal::Tyre(t, r, ..) => (t, Some(r)),
                        ElementSignal::Actuator(_) => {
                            return Err(OutputError::NoDeflection(name.to_string()))
                        }
                    };
                    l.q = t;
                    if let Some(ri) = road {
                        l.r[ri] = -1.0;
                    }
                    l.kind = Some(Quantity::Displacement);
                } else {
                    l.kind = Some(Quantity::Force);
                    match es {
                        ElementSignal::Spring(t, k, i) => {
                            l.q = t * k;
                            l.forces.push((ElementForce::Spring(i), 1.0));
                        }
                        ElementSignal::Damper(t, c, i) => {
                            l.v = t * c;
                            l.forces.push((ElementForce::Damper(i), 1.0));
                        }
                        ElementSignal::Tyre(t, ri, k, c, i) => {
                            self.tyre_force(&mut l, t, ri, k, c);
                            l.forces.push((ElementForce::Tyre(i), 1.0));
                        }
                        ElementSignal::Actuator(j) => l.u[j] = 1.0,
                        // the linear model has no stops: no terms, the weight for nonlinear physics
                        ElementSignal::Stop(_, i) => l.forces.push((ElementForce::Stop(i), 1.0)),
                    }
                }
            }
            "contact" => {
                let ElementSignal::Tyre(t, ri, k, c, i) = self.element(name)? else {
                    let tyres: Vec<&str> = self.model.tyres.iter().map(|t| t.id.as_str()).collect();
                    return Err(OutputError::NotATyre {
                        name: name.to_string(),
                        hint: hint(name, &tyres, "tyres"),
                    });
                };
                l.angular_only = false;
                l.kind = Some(Quantity::Force);
                // F_static − force(T): the force's row negated, the static load as the offset
                self.tyre_force(&mut l, t, ri, k, c);
                l = l.scale(-1.0);
                l.forces.push((ElementForce::Tyre(i), -1.0));
                l.contacts.push((i, 1.0));
            }
            other => return Err(OutputError::UnknownSignal(other.to_string())),
        }
        Ok(l)
    }

    /// `force(TYRE)`'s terms: `k (T_P q − r) + c (T_P q' − ṙ)`.
    fn tyre_force(&self, l: &mut Lin, t: DVector<f64>, ri: usize, k: f64, c: f64) {
        l.q = &t * k;
        l.r[ri] = -k;
        l.v = t * c;
        l.rdot[ri] = -c;
    }

    fn element(&self, name: &str) -> Result<ElementSignal, OutputError> {
        let m = self.model;
        if let Some(i) = m.springs.iter().position(|s| s.id == name) {
            let s = &m.springs[i];
            let t = self.row(&s.from)? - self.row(&s.to)?;
            return Ok(ElementSignal::Spring(t, self.value(&s.coef)?, i));
        }
        if let Some(i) = m.dampers.iter().position(|s| s.id == name) {
            let s = &m.dampers[i];
            let t = self.row(&s.from)? - self.row(&s.to)?;
            return Ok(ElementSignal::Damper(t, self.value(&s.coef)?, i));
        }
        if let Some(i) = m.tyres.iter().position(|t| t.id == name) {
            let t = &m.tyres[i];
            let row = self.row(&t.point)?;
            let c = match &t.c {
                Some(c) => self.value(c)?,
                None => 0.0,
            };
            return Ok(ElementSignal::Tyre(row, t.road, self.value(&t.k)?, c, i));
        }
        if let Some(j) = m.actuators.iter().position(|a| a.id == name) {
            return Ok(ElementSignal::Actuator(j));
        }
        if let Some(i) = m.stops.iter().position(|s| s.id == name) {
            let s = &m.stops[i];
            let t = self.row(&s.from)? - self.row(&s.to)?;
            return Ok(ElementSignal::Stop(t, i));
        }
        let mut names: Vec<&str> = m
            .springs
            .iter()
            .chain(m.dampers.iter())
            .map(|s| s.id.as_str())
            .collect();
        names.extend(m.tyres.iter().map(|t| t.id.as_str()));
        names.extend(m.actuators.iter().map(|a| a.id.as_str()));
        names.extend(m.stops.iter().map(|s| s.id.as_str()));
        Err(OutputError::Unknown {
            what: "element",
            name: name.to_string(),
            hint: hint(name, &names, "elements"),
        })
    }
}
