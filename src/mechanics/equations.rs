//! The equations of motion as text, one line per DOF (what the "derivation" lessons and
//! `suspension-lab show` print): `Σ m·q'' + Σ c·(δ') + Σ k·(δ) = inputs`, with parameter names
//! (symbolic) or numbers.

use super::*;

/// True for text that reads well inside an equation: a number or a (negated) name.
pub(super) fn simple(text: &str) -> bool {
    let t = text.trim().trim_start_matches('-').trim();
    !t.is_empty()
        && t.chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '.')
}

/// A term `sign · lever · coef · (δ)` of one DOF's equation.
pub(super) fn point_text(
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

pub(super) fn join_terms(terms: &[(f64, String)]) -> String {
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
