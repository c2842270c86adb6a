//! Assembly of M, C, K, K_r, C_r and B_u from the elements (the energy argument is in the
//! module docs of [`super`]).

use super::*;

/// What an assembled coefficient is, for messages: `{quantity} of {element} '{id}'`, e.g.
/// "stiffness of spring 'front'" (formatted only when a message needs it).
#[derive(Clone, Copy)]
pub(super) struct What<'a>(pub &'a str, pub &'a str, pub &'a str);

impl std::fmt::Display for What<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} of {} '{}'", self.0, self.1, self.2)
    }
}

pub(super) fn check_nonneg(
    x: f64,
    what: impl std::fmt::Display,
    text: &str,
    strict: bool,
) -> Result<f64, MechanicsError> {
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

/// The largest ratio of M's largest to smallest diagonal entry (its condition number: M is
/// diagonal in these coordinates) that double precision solves reliably. Past it, rounding in
/// M⁻¹K swamps the physics: `ms = 1e-30` showed a passive car with an unstable mode (ζ = −1).
pub const MAX_MASS_RATIO: f64 = 1e12;

/// Refuses a mass matrix whose condition number max(mᵢ)/min(mᵢ) exceeds [`MAX_MASS_RATIO`],
/// naming the smallest entry and the parameter text it came from.
fn check_conditioning(entries: &[(f64, What, &str)]) -> Result<(), MechanicsError> {
    let max = entries.iter().map(|e| e.0).fold(0.0, f64::max);
    let Some(min) = entries.iter().min_by(|a, b| a.0.total_cmp(&b.0)) else {
        return Ok(());
    };
    if min.0 > 0.0 && max / min.0 > MAX_MASS_RATIO {
        return Err(MechanicsError::BadValue(format!(
            "{} is {} ('{}'), {} times smaller than the largest mass or inertia ({}): the mass \
             matrix is too ill-conditioned for double precision (ratio above {}); raise it",
            min.1,
            crate::fmt_num(min.0),
            min.2,
            crate::fmt_num(max / min.0),
            crate::fmt_num(max),
            crate::fmt_num(MAX_MASS_RATIO),
        )));
    }
    Ok(())
}

/// The tyres' laws with their static loads: the static equilibrium under gravity
/// `K q_s = −g M u` (`u` = 1 on every heave DOF, unit "m", 0 on pitch and roll: the bodies'
/// reference points are their centres of mass; K is positive definite, checked before), and
/// each tyre's static load `F_s = −k_t T_P q_s`, N (> 0 presses on the road). Quarter car:
/// `F_s = (m_s + m_u) g`. A hyperstatic full car shares its weight as its stiffnesses say.
fn static_tyre_laws(mech: &Mechanics) -> Result<Vec<nonlinear::TyreLaw>, MechanicsError> {
    let n = mech.dofs.len();
    let u = DVector::from_iterator(
        n,
        mech.dof_units
            .iter()
            .map(|d| if *d == "m" { 1.0 } else { 0.0 }),
    );
    let f = -mech.nonlinear.gravity * (&mech.m * u);
    let qs =
        mech.k.clone().lu().solve(&f).ok_or_else(|| {
            MechanicsError::Singular("no static equilibrium under gravity".into())
        })?;
    Ok(mech
        .tyres
        .iter()
        .map(|t| nonlinear::TyreLaw {
            id: t.id.clone(),
            point: t.point.clone(),
            road: t.road,
            k: t.k,
            c: t.c,
            static_load: -t.k * t.point.dot(&qs),
        })
        .collect())
}

/// A model's curve as the law nonlinear physics evaluates (the parser validated it).
fn curve(c: &crate::model::CurveDef) -> nonlinear::Curve {
    nonlinear::Curve {
        points: c.points.clone(),
    }
}

/// Assembles the matrices of `model` at parameter values `params` (aligned with
/// `model.parameters`), and the element laws of nonlinear physics ([`Mechanics::nonlinear`]:
/// curves, rebound/compression, semi-active ranges, stops with `t = T_from − T_to`, the tyres'
/// static loads). The matrices use the scalar `k`/`c` only; stops do not enter them.
pub fn assemble(model: &Model, params: &[f64]) -> Result<Mechanics, MechanicsError> {
    let ctx = Ctx { model, params };
    let n = model.dofs.len();
    let (nr, na) = (model.roads.len(), model.actuators.len());
    let mut m = DMatrix::zeros(n, n);
    // (value, what, text) of every diagonal entry of M, for the conditioning check below
    let mut entries: Vec<(f64, What, &str)> = Vec::new();
    for b in &model.bodies {
        let what = What("mass", "body", &b.id);
        let mass = check_nonneg(ctx.val(&b.mass, "mass")?, what, &b.mass.text, true)?;
        let h = b.heave_index;
        m[(h, h)] = mass;
        entries.push((mass, what, &b.mass.text));
        for (dof, inertia, quantity) in [
            (b.pitch_index, &b.pitch_inertia, "pitch_inertia"),
            (b.roll_index, &b.roll_inertia, "roll_inertia"),
        ] {
            if let (Some(i), Some(j)) = (dof, inertia) {
                let what = What(quantity, "body", &b.id);
                let jv = check_nonneg(ctx.val(j, what)?, what, &j.text, true)?;
                m[(i, i)] = jv;
                entries.push((jv, what, &j.text));
            }
        }
    }
    check_conditioning(&entries)?;
    let mut k = DMatrix::zeros(n, n);
    let mut c = DMatrix::zeros(n, n);
    let mut laws = Nonlinear {
        gravity: model.gravity,
        ..Nonlinear::default()
    };
    for s in &model.springs {
        let what = What("stiffness", "spring", &s.id);
        let kv = check_nonneg(ctx.val(&s.coef, what)?, what, &s.coef.text, false)?;
        let t = ctx.row(&s.from)? - ctx.row(&s.to)?;
        // K += k·t tᵀ (rank-one update in place)
        k.ger(kv, &t, &t, 1.0);
        laws.springs.push(nonlinear::SpringLaw {
            id: s.id.clone(),
            t,
            k: kv,
            curve: s.curve.as_ref().map(curve),
        });
    }
    for d in &model.dampers {
        let what = What("damping", "damper", &d.id);
        let cv = check_nonneg(ctx.val(&d.coef, what)?, what, &d.coef.text, false)?;
        let (t_from, t_to) = (ctx.row(&d.from)?, ctx.row(&d.to)?);
        let t = &t_from - &t_to;
        c.ger(cv, &t, &t, 1.0);
        // the law's coefficients (the scalar where the file gives none), each >= 0 here too:
        // a parameter expression can go negative away from the defaults
        let coef = |v: &Option<Value>, q: &'static str| -> Result<Option<f64>, MechanicsError> {
            match v {
                None => Ok(None),
                Some(v) => {
                    let what = What(q, "damper", &d.id);
                    Ok(Some(check_nonneg(ctx.val(v, what)?, what, &v.text, false)?))
                }
            }
        };
        let rebound = coef(&d.rebound, "rebound")?.unwrap_or(cv);
        let compression = coef(&d.compression, "compression")?.unwrap_or(cv);
        let range = match (coef(&d.c_min, "c_min")?, coef(&d.c_max, "c_max")?) {
            (Some(lo), Some(hi)) if lo <= hi => Some((lo, hi)),
            (Some(lo), Some(hi)) => {
                return Err(MechanicsError::BadValue(format!(
                    "damper '{}': c_max = {} N s/m is below c_min = {} N s/m",
                    d.id,
                    crate::fmt_num(hi),
                    crate::fmt_num(lo)
                )))
            }
            _ => None,
        };
        laws.dampers.push(nonlinear::DamperLaw {
            id: d.id.clone(),
            t,
            t_from,
            t_to,
            c: cv,
            rebound,
            compression,
            curve: d.curve.as_ref().map(curve),
            range,
        });
    }
    let mut kr = DMatrix::zeros(n, nr);
    let mut cr = DMatrix::zeros(n, nr);
    let mut tyres = Vec::new();
    for t in &model.tyres {
        let what = What("stiffness", "tyre", &t.id);
        let kv = check_nonneg(ctx.val(&t.k, what)?, what, &t.k.text, true)?;
        let row = ctx.row(&t.point)?;
        k.ger(kv, &row, &row, 1.0);
        for i in 0..n {
            kr[(i, t.road)] += kv * row[i];
        }
        let mut ct = 0.0;
        if let Some(cv) = &t.c {
            let what = What("damping", "tyre", &t.id);
            let cv = check_nonneg(ctx.val(cv, what)?, what, &cv.text, false)?;
            c.ger(cv, &row, &row, 1.0);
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
    for s in &model.stops {
        let t = ctx.row(&s.from)? - ctx.row(&s.to)?;
        let pos = |v: &Value, q: &'static str, strict| -> Result<f64, MechanicsError> {
            let what = What(q, "stop", &s.id);
            check_nonneg(ctx.val(v, what)?, what, &v.text, strict)
        };
        let rebound_gap = match &s.rebound_gap {
            Some(g) => Some(pos(g, "rebound_gap", true)?),
            None => None,
        };
        let c = match &s.c {
            Some(c) => pos(c, "damping", false)?,
            None => 0.0,
        };
        laws.stops.push(nonlinear::StopLaw {
            id: s.id.clone(),
            t,
            compression_gap: pos(&s.compression_gap, "compression_gap", true)?,
            rebound_gap,
            k: pos(&s.k, "stiffness", true)?,
            c,
        });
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
        nonlinear: laws,
    };
    mech.nonlinear.tyres = static_tyre_laws(&mech)?;
    // `contact(TYRE)`'s offset is the tyre's static load, known only now
    let static_loads: Vec<f64> = mech.nonlinear.tyres.iter().map(|t| t.static_load).collect();
    for o in &model.outputs {
        let row = outputs::output_row(model, params, o, &static_loads).map_err(|source| {
            MechanicsError::Output {
                name: o.name.clone(),
                source,
            }
        })?;
        mech.outputs.push(row);
    }
    Ok(mech)
}
