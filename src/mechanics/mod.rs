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

use crate::expr::Expr;
use crate::model::{outputs, Model, OutputError, PointRef, PointTerm, Value, ValueError};
use nalgebra::{DMatrix, DVector};
use std::fmt::Write;

pub use crate::model::{OutputRow, Quantity};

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
    #[error(transparent)]
    Value(#[from] ValueError),
    #[error("output '{name}': {source}")]
    Output {
        name: String,
        #[source]
        source: OutputError,
    },
    #[error("the stiffness matrix is singular: {0}. Every DOF needs a spring path to the road.")]
    Singular(String),
}

struct Ctx<'a> {
    model: &'a Model,
    params: &'a [f64],
}

impl Ctx<'_> {
    fn val(&self, v: &Value, what: &str) -> Result<f64, MechanicsError> {
        Ok(self.model.eval_what(v, self.params, what)?)
    }

    fn point(&self, p: &PointRef) -> Result<Vec<PointTerm>, MechanicsError> {
        Ok(self.model.point_terms(p, self.params)?)
    }

    fn row(&self, p: &PointRef) -> Result<DVector<f64>, MechanicsError> {
        Ok(self.model.point_row(p, self.params)?)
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
    for b in &model.bodies {
        let mass = check_nonneg(
            ctx.val(&b.mass, "mass")?,
            &format!("mass of body '{}'", b.id),
            &b.mass.text,
            true,
        )?;
        let h = b.heave_index;
        m[(h, h)] = mass;
        for (dof, inertia, what) in [
            (b.pitch_index, &b.pitch_inertia, "pitch"),
            (b.roll_index, &b.roll_inertia, "roll"),
        ] {
            if let (Some(i), Some(j)) = (dof, inertia) {
                let what = format!("{what}_inertia of body '{}'", b.id);
                let jv = check_nonneg(ctx.val(j, &what)?, &what, &j.text, true)?;
                m[(i, i)] = jv;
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
        dof_units: model.dof_units(),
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
        let row =
            outputs::output_row(model, params, o).map_err(|source| MechanicsError::Output {
                name: o.name.clone(),
                source,
            })?;
        mech.outputs.push(row);
    }
    Ok(mech)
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
        PointRef::Body(..) => Ok(ctx
            .point(p)?
            .into_iter()
            .map(
                |PointTerm {
                     dof: i,
                     coef: c,
                     text: t,
                 }| {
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
                },
            )
            .collect()),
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
                for PointTerm {
                    dof: j,
                    coef: c,
                    text: t,
                } in ctx.point(p)?
                {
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
