//! Validation of a model file, part 2: roads, elements, the DOF order, outputs and
//! connectivity.

use super::build::{short, Builder};
use super::raw::RawModel;
use super::*;
use crate::diag::did_you_mean;
use std::collections::HashSet;
use toml::Spanned;

impl Builder<'_> {
    /// `[[roads]]`: one input each, at (x, y) on the ground plane.
    pub(super) fn roads(&mut self, raw: &RawModel, params: &[Parameter], model: &mut Model) {
        let mut road_seen = HashSet::new();
        for rr in &raw.roads {
            let r = rr.get_ref();
            let id = self.id(&r.id, &mut road_seen, "road");
            let zero = || Value {
                expr: Expr::Num(0.0),
                text: "0".into(),
                offset: rr.span().start,
            };
            let x = r.x.as_ref().map_or_else(zero, |v| {
                self.value(v, params, &format!("x of road '{id}'"))
            });
            let y = r.y.as_ref().map_or_else(zero, |v| {
                self.value(v, params, &format!("y of road '{id}'"))
            });
            model.roads.push(RoadDef { id, x, y });
        }
        if raw.roads.is_empty() {
            self.err(0, "the model has no [[roads]]: add at least one road input");
        }
    }

    /// Springs, dampers, tyres, actuators and stops: ids unique across all five, ends resolved
    /// to points, coefficients ≥ 0 (tyre and stop stiffness, gaps and max_force > 0); the
    /// nonlinear laws are checked in `build_laws`.
    pub(super) fn elements(&mut self, raw: &RawModel, params: &[Parameter], model: &mut Model) {
        let mut el_seen = HashSet::new();
        for s in &raw.springs {
            let s = s.get_ref();
            let id = self.id(&s.id, &mut el_seen, "element");
            self.check_not_self(&format!("spring '{id}'"), &s.from, &s.to);
            let from = self.point(model, &s.from);
            let to = self.point(model, &s.to);
            let coef = self.value(&s.k, params, &format!("stiffness of spring '{id}'"));
            self.check_sign(&coef, params, &format!("stiffness of spring '{id}'"), false);
            let what = format!("curve of spring '{id}'");
            let curve = s
                .curve
                .as_ref()
                .and_then(|c| self.curve(c, &what, "[deflection m, force N]"));
            if let Some(c) = &curve {
                self.one_percent(
                    &coef,
                    params,
                    c.slope_at_zero(),
                    &format!("spring '{id}': k"),
                    "N/m",
                    "its curve's slope at 0",
                );
            }
            if let (Some(from), Some(to)) = (from, to) {
                model.springs.push(Link {
                    id,
                    from,
                    to,
                    coef,
                    curve,
                    rebound: None,
                    compression: None,
                    c_min: None,
                    c_max: None,
                });
            }
        }
        for s in &raw.dampers {
            let s = s.get_ref();
            let id = self.id(&s.id, &mut el_seen, "element");
            self.check_not_self(&format!("damper '{id}'"), &s.from, &s.to);
            let from = self.point(model, &s.from);
            let to = self.point(model, &s.to);
            let coef = self.value(&s.c, params, &format!("damping of damper '{id}'"));
            self.check_sign(&coef, params, &format!("damping of damper '{id}'"), false);
            let (rebound, compression) = self.damper_asymmetry(s, &id, params);
            let curve = match (&s.curve, &s.rebound, &s.compression) {
                (Some(c), Some(_), _) | (Some(c), _, Some(_)) => {
                    self.err(
                        c.span().start,
                        format!("damper '{id}' has both a curve and rebound/compression: give one law (a curve, or the two coefficients)"),
                    );
                    None
                }
                (Some(c), None, None) => self.curve(
                    c,
                    &format!("curve of damper '{id}'"),
                    "[velocity m/s, force N]",
                ),
                _ => None,
            };
            if let Some(c) = &curve {
                self.one_percent(
                    &coef,
                    params,
                    c.slope_at_zero(),
                    &format!("damper '{id}': c"),
                    "N s/m",
                    "its curve's slope at 0",
                );
            }
            if let (Some(r), Some(c)) = (&rebound, &compression) {
                if let (Some(rv), Some(cv)) =
                    (self.default_value(r, params), self.default_value(c, params))
                {
                    self.one_percent(
                        &coef,
                        params,
                        0.5 * (rv + cv),
                        &format!("damper '{id}': c"),
                        "N s/m",
                        "the mean of rebound and compression",
                    );
                }
            }
            let (c_min, c_max) = self.damper_range(s, &id, &coef, params);
            if let (Some(from), Some(to)) = (from, to) {
                model.dampers.push(Link {
                    id,
                    from,
                    to,
                    coef,
                    curve,
                    rebound,
                    compression,
                    c_min,
                    c_max,
                });
            }
        }
        for t in &raw.tyres {
            let t = t.get_ref();
            let id = self.id(&t.id, &mut el_seen, "element");
            let point = self.point(model, &t.point);
            let road = model.roads.iter().position(|r| &r.id == t.road.get_ref());
            if road.is_none() {
                let names: Vec<&str> = model.roads.iter().map(|r| r.id.as_str()).collect();
                let hint = did_you_mean(t.road.get_ref(), &names)
                    .map_or(format!(" (roads: {})", names.join(", ")), |b| {
                        format!(", did you mean '{b}'?")
                    });
                self.err(
                    t.road.span().start,
                    format!("tyre '{id}': unknown road '{}'{hint}", t.road.get_ref()),
                );
            }
            let k = self.value(&t.k, params, &format!("stiffness of tyre '{id}'"));
            self.check_sign(&k, params, &format!("stiffness of tyre '{id}'"), true);
            let c = t.c.as_ref().map(|c| {
                let v = self.value(c, params, &format!("damping of tyre '{id}'"));
                self.check_sign(&v, params, &format!("damping of tyre '{id}'"), false);
                v
            });
            if let (Some(point), Some(road)) = (point, road) {
                model.tyres.push(Tyre {
                    id,
                    point,
                    road,
                    k,
                    c,
                });
            }
        }
        for a in &raw.actuators {
            let a = a.get_ref();
            let id = self.id(&a.id, &mut el_seen, "element");
            self.check_not_self(&format!("actuator '{id}'"), &a.from, &a.to);
            let from = self.point(model, &a.from);
            let to = self.point(model, &a.to);
            let max_force = a.max_force.as_ref().map(|v| {
                let v = self.value(v, params, &format!("max_force of actuator '{id}'"));
                self.check_sign(&v, params, &format!("max_force of actuator '{id}'"), true);
                v
            });
            if let (Some(from), Some(to)) = (from, to) {
                model.actuators.push(Actuator {
                    id,
                    from,
                    to,
                    max_force,
                });
            }
        }
        for st in &raw.stops {
            let st = st.get_ref();
            let id = self.id(&st.id, &mut el_seen, "element");
            self.check_not_self(&format!("stop '{id}'"), &st.from, &st.to);
            let from = self.point(model, &st.from);
            let to = self.point(model, &st.to);
            let positive = |b: &mut Self, raw: &super::raw::SNum, what: String, strict| {
                let v = b.value(raw, params, &what);
                b.check_sign(&v, params, &what, strict);
                v
            };
            let compression_gap = positive(
                self,
                &st.compression_gap,
                format!("compression_gap of stop '{id}'"),
                true,
            );
            let rebound_gap = st
                .rebound_gap
                .as_ref()
                .map(|g| positive(self, g, format!("rebound_gap of stop '{id}'"), true));
            let k = positive(self, &st.k, format!("stiffness of stop '{id}'"), true);
            let c =
                st.c.as_ref()
                    .map(|c| positive(self, c, format!("damping of stop '{id}'"), false));
            if let (Some(from), Some(to)) = (from, to) {
                model.stops.push(Stop {
                    id,
                    from,
                    to,
                    compression_gap,
                    rebound_gap,
                    k,
                    c,
                });
            }
        }
    }

    /// The DOF order (the bodies' order unless `dof_order` permutes it) and each body's DOF
    /// indices in it.
    pub(super) fn dof_order(&mut self, raw: &RawModel, model: &mut Model) {
        let natural: Vec<String> = model
            .bodies
            .iter()
            .flat_map(|b| {
                [
                    Some(b.heave_dof.clone()),
                    b.pitch_dof.clone(),
                    b.roll_dof.clone(),
                ]
                .into_iter()
                .flatten()
            })
            .collect();
        model.dofs = natural.clone();
        if let Some(order) = &raw.dof_order {
            let mut seen = HashSet::new();
            let mut ok = true;
            for d in order {
                if !natural.contains(d.get_ref()) {
                    self.err(
                        d.span().start,
                        format!(
                            "dof_order: unknown DOF '{}' (DOFs: {})",
                            d.get_ref(),
                            natural.join(", ")
                        ),
                    );
                    ok = false;
                } else if !seen.insert(d.get_ref().clone()) {
                    self.err(
                        d.span().start,
                        format!("dof_order: DOF '{}' is listed twice", d.get_ref()),
                    );
                    ok = false;
                }
            }
            if ok && seen.len() != natural.len() {
                let missing: Vec<&str> = natural
                    .iter()
                    .filter(|d| !seen.contains(*d))
                    .map(|s| s.as_str())
                    .collect();
                self.err(
                    order.first().map_or(0, |d| d.span().start),
                    format!("dof_order misses {}", missing.join(", ")),
                );
                ok = false;
            }
            if ok {
                model.dofs = order.iter().map(|d| d.get_ref().clone()).collect();
            }
        }
        // every body's DOFs are in `model.dofs` by construction; resolve them to indices once
        let index = |d: &str| model.dofs.iter().position(|x| x == d);
        let resolved: Vec<_> = model
            .bodies
            .iter()
            .map(|b| {
                (
                    index(&b.heave_dof),
                    b.pitch_dof.as_deref().map(index),
                    b.roll_dof.as_deref().map(index),
                )
            })
            .collect();
        for (b, (h, p, r)) in model.bodies.iter_mut().zip(resolved) {
            match (h, p, r) {
                (Some(h), p, r) if p != Some(None) && r != Some(None) => {
                    b.heave_index = h;
                    b.pitch_index = p.flatten();
                    b.roll_index = r.flatten();
                }
                _ => self.err(
                    0,
                    format!("body '{}': a DOF is missing from the DOF order", b.id),
                ),
            }
        }
    }

    /// `[outputs]`: named expressions of DOF displacements and velocities, road inputs and
    /// forces, each checked to be linear in the states (`outputs::check_output`). Without the
    /// table (or with it empty) the model gets the default outputs, the displacement of each
    /// DOF (`DOF = "x(DOF)"`), so every view has something to show (a model without outputs
    /// crashed the exact solver, `check` and `lab`).
    pub(super) fn outputs(&mut self, raw: &RawModel, model: &mut Model) {
        if raw.outputs.0.is_empty() {
            model.outputs = default_outputs(model);
            return;
        }
        for (name, text) in &raw.outputs.0 {
            let n = name.get_ref().clone();
            if model.outputs.iter().any(|o| o.name == n) {
                self.err(name.span().start, format!("duplicate output '{n}'"));
                continue;
            }
            let offset = text.span().start;
            match expr::parse(text.get_ref()) {
                Err(e) => self.err(
                    offset + 1 + e.offset,
                    format!(
                        "output '{n}': invalid expression '{}': {}",
                        short(text.get_ref()),
                        e.message
                    ),
                ),
                Ok(expr) => {
                    let out = OutputDef {
                        name: n.clone(),
                        expr,
                        text: text.get_ref().clone(),
                        offset,
                    };
                    if let Err(e) = outputs::check_output(model, &out) {
                        self.err(offset, format!("output '{n}': {e}"));
                    }
                    model.outputs.push(out);
                }
            }
        }
    }

    fn point(&mut self, model: &Model, s: &Spanned<String>) -> Option<PointRef> {
        let r = model.point_ref(s.get_ref());
        if r.is_none() {
            let names = model.point_names();
            let refs: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
            let hint = did_you_mean(s.get_ref(), &refs)
                .map_or(format!(" (known: {})", refs.join(", ")), |b| {
                    format!(", did you mean '{b}'?")
                });
            self.err(
                s.span().start,
                format!("unknown body or point '{}'{hint}", s.get_ref()),
            );
        }
        r
    }

    /// Every body must reach a road or ground through springs and tyres (else K is singular).
    pub(super) fn check_connected(&mut self, model: &Model, offsets: Vec<usize>) {
        let n = model.bodies.len();
        let mut grounded = vec![false; n];
        for t in &model.tyres {
            if let PointRef::Body(b, _) = t.point {
                grounded[b] = true;
            }
        }
        for s in &model.springs {
            match (&s.from, &s.to) {
                (PointRef::Ground, PointRef::Body(b, _))
                | (PointRef::Body(b, _), PointRef::Ground) => grounded[*b] = true,
                _ => {}
            }
        }
        loop {
            let mut changed = false;
            for s in &model.springs {
                if let (PointRef::Body(a, _), PointRef::Body(b, _)) = (&s.from, &s.to) {
                    if grounded[*a] != grounded[*b] {
                        grounded[*a] = true;
                        grounded[*b] = true;
                        changed = true;
                    }
                }
            }
            if !changed {
                break;
            }
        }
        for (i, g) in grounded.iter().enumerate() {
            if !g {
                self.err(
                    offsets.get(i).copied().unwrap_or(0),
                    format!(
                        "body '{}' is not connected to the road: connect it through springs or tyres",
                        model.bodies[i].id
                    ),
                );
            }
        }
    }
}

/// The outputs of a model whose file has none: `DOF = "x(DOF)"` for each DOF in matrix order
/// (offset 0: they are not in the file). A DOF name the expression parser or the output check
/// cannot take is left out (the builder reports bad names elsewhere).
fn default_outputs(model: &Model) -> Vec<OutputDef> {
    model
        .dofs
        .iter()
        .filter_map(|dof| {
            let text = format!("x({dof})");
            let expr = expr::parse(&text).ok()?;
            let out = OutputDef {
                name: dof.clone(),
                expr,
                text,
                offset: 0,
            };
            outputs::check_output(model, &out).ok().map(|()| out)
        })
        .collect()
}
