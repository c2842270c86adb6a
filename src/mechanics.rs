//! Assembly of the equations of motion from the elements of a [`Model`]:
//!
//! `M q'' + C q' + K q = K_r r + C_r r' + B_u u`
//!
//! `q` are the DOFs (heave in m, pitch/roll in rad, about static equilibrium, up positive),
//! `r` the road displacements and `u` the actuator forces. A point `(x, y)` on a body moves by
//! `z_P = T_P q = z + x·θ + y·φ` (θ nose up, φ left side up). An element from `P1` to `P2`
//! with deflection `δ = z_P1 − z_P2` adds `k (T1 − T2)ᵀ(T1 − T2)` to `K` (potential
//! energy ½kδ²), a damper the same to `C`; a tyre at `P` on road `r` has `δ = z_P − r` and adds
//! `k T_Pᵀ T_P` to `K` and `k T_Pᵀ` to column `r` of `K_r`; an actuator adds `(T1 − T2)ᵀ` to `B_u`.

use crate::expr::{Expr, Op};
use crate::model::{Model, OutputDef, PointRef, Value};
use nalgebra::{DMatrix, DVector};
use std::fmt::Write;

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
}

/// The assembled second-order system at one set of parameter values.
#[derive(Debug, Clone)]
pub struct Mechanics {
    pub model_id: String,
    pub dofs: Vec<String>,
    /// Units of each DOF ("m" or "rad").
    pub dof_units: Vec<&'static str>,
    pub roads: Vec<String>,
    pub actuators: Vec<String>,
    pub m: DMatrix<f64>,
    pub c: DMatrix<f64>,
    pub k: DMatrix<f64>,
    pub kr: DMatrix<f64>,
    pub cr: DMatrix<f64>,
    pub bu: DMatrix<f64>,
    pub outputs: Vec<OutputRow>,
    /// Longitudinal and lateral positions of the road inputs, m.
    pub road_x: Vec<f64>,
    pub road_y: Vec<f64>,
    /// Force limits of the actuators, N.
    pub actuator_max: Vec<Option<f64>>,
    /// Parameter values used.
    pub params: Vec<f64>,
    /// The tyres, in file order (for tyre loads).
    pub tyres: Vec<TyreRow>,
}

/// One tyre: deflection `δ = T_P q − r_road` (positive = the tyre extends, i.e. unloads), tyre
/// force on the wheel `−k δ − c δ'` (up positive).
#[derive(Debug, Clone)]
pub struct TyreRow {
    pub id: String,
    /// `T_P`: the contact point's vertical displacement per DOF.
    pub point: DVector<f64>,
    /// Index of the road input.
    pub road: usize,
    /// Stiffness, N/m.
    pub k: f64,
    /// Damping, N s/m (0 when none).
    pub c: f64,
}

/// Why a model cannot be assembled at the given parameters.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MechanicsError {
    #[error("{0}")]
    BadValue(String),
    #[error("the stiffness matrix is singular: {0}. Every DOF needs a spring path to the road.")]
    Singular(String),
}

/// A point's vertical displacement as a row over the DOFs: `T_P` with its symbolic form.
struct PointMap {
    /// (dof index, coefficient, coefficient text) — coefficient 1 for heave, x for pitch, y for roll
    terms: Vec<(usize, f64, String)>,
}

struct Ctx<'a> {
    model: &'a Model,
    params: &'a [f64],
}

impl Ctx<'_> {
    fn val(&self, v: &Value, what: &str) -> Result<f64, MechanicsError> {
        self.model
            .eval(v, self.params)
            .map_err(|e| MechanicsError::BadValue(format!("{what}: {e}")))
    }

    fn dof(&self, name: &str) -> usize {
        self.model.dofs.iter().position(|d| d == name).unwrap_or(0)
    }

    fn point(&self, p: &PointRef) -> Result<PointMap, MechanicsError> {
        let mut terms = Vec::new();
        if let PointRef::Body(bi, pi) = p {
            let b = &self.model.bodies[*bi];
            terms.push((self.dof(&b.heave_dof), 1.0, "1".to_string()));
            if let Some(pi) = pi {
                let pt = &b.points[*pi];
                if let Some(d) = &b.pitch_dof {
                    let x = self.val(&pt.x, "point x")?;
                    if x != 0.0 {
                        terms.push((self.dof(d), x, pt.x.text.clone()));
                    }
                }
                if let Some(d) = &b.roll_dof {
                    let y = self.val(&pt.y, "point y")?;
                    if y != 0.0 {
                        terms.push((self.dof(d), y, pt.y.text.clone()));
                    }
                }
            }
        }
        Ok(PointMap { terms })
    }

    fn row(&self, p: &PointRef) -> Result<DVector<f64>, MechanicsError> {
        let mut r = DVector::zeros(self.model.dofs.len());
        for (i, c, _) in self.point(p)?.terms {
            r[i] += c;
        }
        Ok(r)
    }
}

fn check_nonneg(x: f64, what: &str, text: &str, strict: bool) -> Result<f64, MechanicsError> {
    let bad = if strict { x <= 0.0 } else { x < 0.0 };
    if bad || !x.is_finite() {
        let need = if strict { "> 0" } else { ">= 0" };
        return Err(MechanicsError::BadValue(format!(
            "{what} is {} ('{text}'); it must be {need}",
            crate::fmt_num(x)
        )));
    }
    Ok(x)
}

/// Assembles the matrices of `model` at parameter values `params` (aligned with
/// `model.parameters`).
pub fn assemble(model: &Model, params: &[f64]) -> Result<Mechanics, MechanicsError> {
    let ctx = Ctx { model, params };
    let n = model.dofs.len();
    let (nr, na) = (model.roads.len(), model.actuators.len());
    let mut m = DMatrix::zeros(n, n);
    let mut dof_units = vec!["m"; n];
    for b in &model.bodies {
        let mass = check_nonneg(
            ctx.val(&b.mass, "mass")?,
            &format!("mass of body '{}'", b.id),
            &b.mass.text,
            true,
        )?;
        let h = ctx.dof(&b.heave_dof);
        m[(h, h)] = mass;
        for (dof, inertia, what) in [
            (&b.pitch_dof, &b.pitch_inertia, "pitch"),
            (&b.roll_dof, &b.roll_inertia, "roll"),
        ] {
            if let (Some(d), Some(j)) = (dof, inertia) {
                let what = format!("{what}_inertia of body '{}'", b.id);
                let jv = check_nonneg(ctx.val(j, &what)?, &what, &j.text, true)?;
                let i = ctx.dof(d);
                m[(i, i)] = jv;
                dof_units[i] = "rad";
            }
        }
    }
    let mut k = DMatrix::zeros(n, n);
    let mut c = DMatrix::zeros(n, n);
    for s in &model.springs {
        let what = format!("stiffness of spring '{}'", s.id);
        let kv = check_nonneg(ctx.val(&s.coef, &what)?, &what, &s.coef.text, false)?;
        let t = ctx.row(&s.from)? - ctx.row(&s.to)?;
        k += kv * &t * t.transpose();
    }
    for d in &model.dampers {
        let what = format!("damping of damper '{}'", d.id);
        let cv = check_nonneg(ctx.val(&d.coef, &what)?, &what, &d.coef.text, false)?;
        let t = ctx.row(&d.from)? - ctx.row(&d.to)?;
        c += cv * &t * t.transpose();
    }
    let mut kr = DMatrix::zeros(n, nr);
    let mut cr = DMatrix::zeros(n, nr);
    let mut tyres = Vec::new();
    for t in &model.tyres {
        let what = format!("stiffness of tyre '{}'", t.id);
        let kv = check_nonneg(ctx.val(&t.k, &what)?, &what, &t.k.text, true)?;
        let row = ctx.row(&t.point)?;
        k += kv * &row * row.transpose();
        for i in 0..n {
            kr[(i, t.road)] += kv * row[i];
        }
        let mut ct = 0.0;
        if let Some(cv) = &t.c {
            let what = format!("damping of tyre '{}'", t.id);
            let cv = check_nonneg(ctx.val(cv, &what)?, &what, &cv.text, false)?;
            c += cv * &row * row.transpose();
            for i in 0..n {
                cr[(i, t.road)] += cv * row[i];
            }
            ct = cv;
        }
        tyres.push(TyreRow {
            id: t.id.clone(),
            point: row,
            road: t.road,
            k: kv,
            c: ct,
        });
    }
    let mut bu = DMatrix::zeros(n, na);
    let mut actuator_max = Vec::new();
    for (j, a) in model.actuators.iter().enumerate() {
        let t = ctx.row(&a.from)? - ctx.row(&a.to)?;
        bu.set_column(j, &t);
        actuator_max.push(match &a.max_force {
            Some(v) => Some(ctx.val(v, "max_force")?),
            None => None,
        });
    }
    for (i, d) in model.dofs.iter().enumerate() {
        let pivot = k[(i, i)];
        if pivot <= 0.0 {
            return Err(MechanicsError::Singular(format!(
                "nothing stiffens DOF '{d}'"
            )));
        }
    }
    if k.clone().cholesky().is_none() {
        return Err(MechanicsError::Singular(
            "the springs leave a free rigid-body motion (e.g. a body that can pitch on a single spring)".into(),
        ));
    }
    let mut road_x = Vec::new();
    let mut road_y = Vec::new();
    for r in &model.roads {
        road_x.push(ctx.val(&r.x, "road x")?);
        road_y.push(ctx.val(&r.y, "road y")?);
    }
    let mut mech = Mechanics {
        model_id: model.id.clone(),
        dofs: model.dofs.clone(),
        dof_units,
        roads: model.roads.iter().map(|r| r.id.clone()).collect(),
        actuators: model.actuators.iter().map(|a| a.id.clone()).collect(),
        m,
        c,
        k,
        kr,
        cr,
        bu,
        outputs: Vec::new(),
        road_x,
        road_y,
        actuator_max,
        params: params.to_vec(),
        tyres,
    };
    for o in &model.outputs {
        let lin = output_lin(&ctx, &mech, o)
            .map_err(|e| MechanicsError::BadValue(format!("output '{}': {e}", o.name)))?;
        mech.outputs.push(lin);
    }
    Ok(mech)
}

/// Validates an output definition at default parameters (called while loading a model).
pub fn check_output(model: &Model, o: &OutputDef) -> Result<(), String> {
    let params = model.defaults();
    let ctx = Ctx {
        model,
        params: &params,
    };
    // A minimal Mechanics is enough to resolve signals.
    let n = model.dofs.len();
    let mut mech = Mechanics {
        model_id: model.id.clone(),
        dofs: model.dofs.clone(),
        dof_units: vec!["m"; n],
        roads: model.roads.iter().map(|r| r.id.clone()).collect(),
        actuators: model.actuators.iter().map(|a| a.id.clone()).collect(),
        m: DMatrix::zeros(n, n),
        c: DMatrix::zeros(n, n),
        k: DMatrix::zeros(n, n),
        kr: DMatrix::zeros(n, 0),
        cr: DMatrix::zeros(n, 0),
        bu: DMatrix::zeros(n, 0),
        outputs: Vec::new(),
        road_x: vec![],
        road_y: vec![],
        actuator_max: vec![],
        params: params.clone(),
        tyres: vec![],
    };
    for b in &model.bodies {
        for d in [&b.pitch_dof, &b.roll_dof].into_iter().flatten() {
            if let Some(i) = model.dofs.iter().position(|x| x == d) {
                mech.dof_units[i] = "rad";
            }
        }
    }
    output_lin(&ctx, &mech, o).map(|_| ())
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
}

impl Lin {
    fn zero(n: usize, nr: usize, na: usize) -> Lin {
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
        }
    }
    fn scale(mut self, s: f64) -> Lin {
        self.konst *= s;
        self.q *= s;
        self.v *= s;
        self.a *= s;
        self.r *= s;
        self.rdot *= s;
        self.u *= s;
        self
    }
    fn add(mut self, o: &Lin, sign: f64) -> Result<Lin, String> {
        if let (Some(a), Some(b)) = (self.kind, o.kind) {
            if a != b {
                return Err(format!(
                    "it adds a {a:?} to a {b:?}; the terms of an output must have one kind"
                ));
            }
        }
        if self.kind.is_some() && o.kind.is_none() && o.konst != 0.0
            || self.kind.is_none() && o.kind.is_some() && self.konst != 0.0
        {
            return Err(
                "it adds a constant to a signal; outputs must be linear in the signals".into(),
            );
        }
        self.konst += sign * o.konst;
        self.q += sign * &o.q;
        self.v += sign * &o.v;
        self.a += sign * &o.a;
        self.r += sign * &o.r;
        self.rdot += sign * &o.rdot;
        self.u += sign * &o.u;
        self.kind = self.kind.or(o.kind);
        self.angular_only &= o.angular_only;
        Ok(self)
    }
}

fn output_lin(ctx: &Ctx, mech: &Mechanics, o: &OutputDef) -> Result<OutputRow, String> {
    let lin = lin_eval(ctx, mech, &o.expr)?;
    let Some(kind) = lin.kind else {
        return Err("it has no signal; use x(), v(), a(), r(), deflection() or force()".into());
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
    })
}

fn lin_eval(ctx: &Ctx, mech: &Mechanics, e: &Expr) -> Result<Lin, String> {
    let (n, nr, na) = (mech.dofs.len(), mech.roads.len(), mech.actuators.len());
    match e {
        Expr::Num(x) => {
            let mut l = Lin::zero(n, nr, na);
            l.konst = *x;
            Ok(l)
        }
        Expr::Name(name) => {
            let mut l = Lin::zero(n, nr, na);
            l.konst = match ctx.model.param_index(name) {
                Some(i) => ctx.params[i],
                None if name == "pi" => std::f64::consts::PI,
                None => return Err(ctx.model.unknown_param(name)),
            };
            Ok(l)
        }
        Expr::Neg(a) => Ok(lin_eval(ctx, mech, a)?.scale(-1.0)),
        Expr::Bin(op, a, b) => {
            let (a, b) = (lin_eval(ctx, mech, a)?, lin_eval(ctx, mech, b)?);
            match op {
                Op::Add => a.add(&b, 1.0),
                Op::Sub => a.add(&b, -1.0),
                Op::Mul if a.kind.is_none() => Ok(b.scale(a.konst)),
                Op::Mul if b.kind.is_none() => Ok(a.scale(b.konst)),
                Op::Mul => Err("it multiplies two signals; outputs must be linear".into()),
                Op::Div if b.kind.is_none() && b.konst != 0.0 => Ok(a.scale(1.0 / b.konst)),
                Op::Div => Err("it divides by a signal or by zero".into()),
                Op::Pow if a.kind.is_none() && b.kind.is_none() => {
                    let mut l = Lin::zero(n, nr, na);
                    l.konst = a.konst.powf(b.konst);
                    Ok(l)
                }
                Op::Pow => Err("it raises a signal to a power; outputs must be linear".into()),
            }
        }
        Expr::Call(f, args) => signal(ctx, mech, f, args),
    }
}

fn arg_name(f: &str, args: &[Expr]) -> Result<String, String> {
    match args {
        [Expr::Name(s)] => Ok(s.clone()),
        _ => Err(format!("{f}() takes one name, e.g. {f}(body)")),
    }
}

fn signal(ctx: &Ctx, mech: &Mechanics, f: &str, args: &[Expr]) -> Result<Lin, String> {
    let (n, nr, na) = (mech.dofs.len(), mech.roads.len(), mech.actuators.len());
    let mut l = Lin::zero(n, nr, na);
    let model = ctx.model;
    let point_row = |name: &str| -> Result<(DVector<f64>, bool), String> {
        if let Some(i) = mech.dofs.iter().position(|d| d == name) {
            let mut r = DVector::zeros(n);
            r[i] = 1.0;
            return Ok((r, mech.dof_units[i] == "rad"));
        }
        match model.point_ref(name) {
            Some(p) => ctx.row(&p).map(|r| (r, false)).map_err(|e| e.to_string()),
            None => {
                let mut names = model.point_names();
                for d in &mech.dofs {
                    if !names.contains(d) {
                        names.push(d.clone());
                    }
                }
                let refs: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
                Err(match crate::diag::did_you_mean(name, &refs) {
                    Some(b) => format!("unknown body, point or DOF '{name}', did you mean '{b}'?"),
                    None => format!(
                        "unknown body, point or DOF '{name}' (known: {})",
                        refs.join(", ")
                    ),
                })
            }
        }
    };
    let elem_row = |name: &str| -> Result<ElementSignal, String> { element(ctx, name) };
    match f {
        "x" | "v" | "a" => {
            let (row, ang) = point_row(&arg_name(f, args)?)?;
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
            let name = arg_name(f, args)?;
            let i = mech.roads.iter().position(|r| *r == name).ok_or_else(|| {
                format!("unknown road '{name}' (roads: {})", mech.roads.join(", "))
            })?;
            l.r[i] = 1.0;
            l.kind = Some(Quantity::Displacement);
            l.angular_only = false;
        }
        "deflection" | "force" => {
            let name = arg_name(f, args)?;
            let es = elem_row(&name)?;
            l.angular_only = false;
            if f == "deflection" {
                if let ElementSignal::Actuator(_) = es {
                    return Err(format!(
                        "actuator '{name}' has no deflection; use x() of its points"
                    ));
                }
                let (t, road) = es.delta();
                l.q = t;
                if let Some(ri) = road {
                    l.r[ri] = -1.0;
                }
                l.kind = Some(Quantity::Displacement);
            } else {
                l.kind = Some(Quantity::Force);
                match es {
                    ElementSignal::Spring(t, k) => l.q = t * k,
                    ElementSignal::Damper(t, c) => l.v = t * c,
                    ElementSignal::Tyre(t, ri, k, c) => {
                        l.q = &t * k;
                        l.r[ri] = -k;
                        l.v = t * c;
                        l.rdot[ri] = -c;
                    }
                    ElementSignal::Actuator(j) => l.u[j] = 1.0,
                }
            }
        }
        other => {
            return Err(format!(
                "unknown signal '{other}()'; use x(), v(), a(), r(), deflection() or force()"
            ))
        }
    }
    Ok(l)
}

enum ElementSignal {
    Spring(DVector<f64>, f64),
    Damper(DVector<f64>, f64),
    Tyre(DVector<f64>, usize, f64, f64),
    Actuator(usize),
}

impl ElementSignal {
    fn delta(&self) -> (DVector<f64>, Option<usize>) {
        match self {
            ElementSignal::Spring(t, _) | ElementSignal::Damper(t, _) => (t.clone(), None),
            ElementSignal::Tyre(t, r, ..) => (t.clone(), Some(*r)),
            ElementSignal::Actuator(_) => (DVector::zeros(0), None),
        }
    }
}

fn element(ctx: &Ctx, name: &str) -> Result<ElementSignal, String> {
    let m = ctx.model;
    let ev = |v: &Value| m.eval(v, ctx.params);
    if let Some(s) = m.springs.iter().find(|s| s.id == name) {
        let t = ctx.row(&s.from).map_err(|e| e.to_string())?
            - ctx.row(&s.to).map_err(|e| e.to_string())?;
        return Ok(ElementSignal::Spring(t, ev(&s.coef)?));
    }
    if let Some(s) = m.dampers.iter().find(|s| s.id == name) {
        let t = ctx.row(&s.from).map_err(|e| e.to_string())?
            - ctx.row(&s.to).map_err(|e| e.to_string())?;
        return Ok(ElementSignal::Damper(t, ev(&s.coef)?));
    }
    if let Some(t) = m.tyres.iter().find(|t| t.id == name) {
        let row = ctx.row(&t.point).map_err(|e| e.to_string())?;
        let c = match &t.c {
            Some(c) => ev(c)?,
            None => 0.0,
        };
        return Ok(ElementSignal::Tyre(row, t.road, ev(&t.k)?, c));
    }
    if let Some(j) = m.actuators.iter().position(|a| a.id == name) {
        return Ok(ElementSignal::Actuator(j));
    }
    let mut names: Vec<&str> = m
        .springs
        .iter()
        .chain(m.dampers.iter())
        .map(|s| s.id.as_str())
        .collect();
    names.extend(m.tyres.iter().map(|t| t.id.as_str()));
    names.extend(m.actuators.iter().map(|a| a.id.as_str()));
    Err(match crate::diag::did_you_mean(name, &names) {
        Some(b) => format!("unknown element '{name}', did you mean '{b}'?"),
        None => format!("unknown element '{name}' (elements: {})", names.join(", ")),
    })
}

// ---------------------------------------------------------------- equations of motion, as text

/// True for text that reads well inside an equation: a number or a (negated) name.
fn simple(text: &str) -> bool {
    let t = text.trim().trim_start_matches('-').trim();
    !t.is_empty()
        && t.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '.')
}

/// A term `sign · lever · coef · (δ)` of one DOF's equation.
fn point_text(
    ctx: &Ctx,
    p: &PointRef,
    symbolic: bool,
    prime: &str,
) -> Result<Vec<(f64, String)>, MechanicsError> {
    match p {
        PointRef::Ground => Ok(vec![]),
        PointRef::Body(..) => {
            let pm = ctx.point(p)?;
            Ok(pm
                .terms
                .into_iter()
                .map(|(i, c, t)| {
                    let dof = format!("{}{prime}", ctx.model.dofs[i]);
                    if c == 1.0 && t == "1" {
                        (1.0, dof)
                    } else if symbolic && simple(&t) {
                        let (s, t) = match t.strip_prefix('-') {
                            Some(rest) => (-1.0, rest.trim().to_string()),
                            None => (1.0, t),
                        };
                        (s, format!("{t}·{dof}"))
                    } else {
                        (c.signum(), format!("{}·{dof}", crate::fmt_num(c.abs())))
                    }
                })
                .collect())
        }
    }
}

fn join_terms(terms: &[(f64, String)]) -> String {
    let mut s = String::new();
    for (i, (sign, t)) in terms.iter().enumerate() {
        match (i, *sign < 0.0) {
            (0, false) => s.push_str(t),
            (0, true) => {
                s.push('−');
                s.push_str(t)
            }
            (_, false) => {
                s.push_str(" + ");
                s.push_str(t)
            }
            (_, true) => {
                s.push_str(" − ");
                s.push_str(t)
            }
        }
    }
    if s.is_empty() {
        s.push('0');
    }
    s
}

/// The equations of motion, one line per DOF, e.g.
/// `ms·body'' + c·(body' − wheel') + k·(body − wheel) = u`.
/// `symbolic` prints parameter names, otherwise numbers.
pub fn equations(
    model: &Model,
    params: &[f64],
    symbolic: bool,
) -> Result<Vec<String>, MechanicsError> {
    let ctx = Ctx { model, params };
    let mut lines = Vec::new();
    let coef = |v: &Value| -> Result<String, MechanicsError> {
        if symbolic {
            Ok(if matches!(v.expr, Expr::Num(_) | Expr::Name(_)) {
                v.text.clone()
            } else {
                format!("({})", v.expr)
            })
        } else {
            Ok(crate::fmt_num(ctx.val(v, "value")?))
        }
    };
    for (i, dof) in model.dofs.iter().enumerate() {
        let mut lhs: Vec<(f64, String)> = Vec::new();
        // inertia
        for b in &model.bodies {
            let inertia = if b.heave_dof == *dof {
                Some(&b.mass)
            } else if b.pitch_dof.as_deref() == Some(dof) {
                b.pitch_inertia.as_ref()
            } else if b.roll_dof.as_deref() == Some(dof) {
                b.roll_inertia.as_ref()
            } else {
                None
            };
            if let Some(v) = inertia {
                lhs.push((1.0, format!("{}·{dof}''", coef(v)?)));
            }
        }
        // lever of DOF i in a point: (sign, text) or None
        let lever = |p: &PointRef| -> Result<Option<(f64, String)>, MechanicsError> {
            if let PointRef::Body(..) = p {
                for (j, c, t) in ctx.point(p)?.terms {
                    if j == i {
                        if t == "1" {
                            return Ok(Some((1.0, String::new())));
                        }
                        return Ok(Some(if symbolic && simple(&t) {
                            match t.strip_prefix('-') {
                                Some(r) => (-1.0, format!("{}·", r.trim())),
                                None => (1.0, format!("{t}·")),
                            }
                        } else {
                            (c.signum(), format!("{}·", crate::fmt_num(c.abs())))
                        }));
                    }
                }
            }
            Ok(None)
        };
        let push_link = |from: &PointRef,
                         to: &PointRef,
                         c: &Value,
                         prime: &str,
                         lhs: &mut Vec<(f64, String)>|
         -> Result<(), MechanicsError> {
            let lf = lever(from)?;
            let lt = lever(to)?;
            let mut delta = point_text(&ctx, from, symbolic, prime)?;
            delta.extend(
                point_text(&ctx, to, symbolic, prime)?
                    .into_iter()
                    .map(|(s, t)| (-s, t)),
            );
            let d = join_terms(&delta);
            for (l, side) in [(lf, 1.0), (lt, -1.0)] {
                if let Some((s, lt)) = l {
                    lhs.push((s * side, format!("{lt}{}·({d})", coef(c)?)));
                }
            }
            Ok(())
        };
        for s in &model.springs {
            push_link(&s.from, &s.to, &s.coef, "", &mut lhs)?;
        }
        for d in &model.dampers {
            push_link(&d.from, &d.to, &d.coef, "'", &mut lhs)?;
        }
        for t in &model.tyres {
            if let Some((s, lt)) = lever(&t.point)? {
                let road = &model.roads[t.road].id;
                let mut delta = point_text(&ctx, &t.point, symbolic, "")?;
                delta.push((-1.0, road.clone()));
                lhs.push((s, format!("{lt}{}·({})", coef(&t.k)?, join_terms(&delta))));
                if let Some(c) = &t.c {
                    let mut delta = point_text(&ctx, &t.point, symbolic, "'")?;
                    delta.push((-1.0, format!("{road}'")));
                    lhs.push((s, format!("{lt}{}·({})", coef(c)?, join_terms(&delta))));
                }
            }
        }
        let mut rhs: Vec<(f64, String)> = Vec::new();
        for a in &model.actuators {
            for (l, side) in [(lever(&a.from)?, 1.0), (lever(&a.to)?, -1.0)] {
                if let Some((s, lt)) = l {
                    rhs.push((s * side, format!("{lt}{}", a.id)));
                }
            }
        }
        let mut line = String::new();
        let _ = write!(line, "{} = {}", join_terms(&lhs), join_terms(&rhs));
        lines.push(line);
    }
    Ok(lines)
}
