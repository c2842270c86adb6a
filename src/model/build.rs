//! Validation of a model file, part 1: the builder, its checks, parameters and bodies.

use super::raw::{RawModel, RawNum, SNum};
use super::*;
use crate::diag::{did_you_mean, Diagnostic, Source};
use std::collections::{HashMap, HashSet};
use toml::Spanned;

/// An expression quoted in a message: at most 60 characters (a hostile file may hold 100 KB).
pub(super) fn short(text: &str) -> String {
    match text.char_indices().nth(60) {
        Some((i, _)) => format!("{}…", &text[..i]),
        None => text.to_string(),
    }
}

pub(super) struct Builder<'a> {
    pub(super) src: Source<'a>,
    pub(super) errors: Vec<Diagnostic>,
    /// Problems that do not stop the model loading ([`Model::warnings`]).
    pub(super) warnings: Vec<Diagnostic>,
}

impl Builder<'_> {
    pub(super) fn err(&mut self, offset: usize, msg: impl Into<String>) {
        self.errors.push(self.src.error(offset, msg));
    }

    pub(super) fn warn(&mut self, offset: usize, msg: impl Into<String>) {
        let mut d = self.src.error(offset, msg);
        d.warning = true;
        self.warnings.push(d);
    }

    /// The value of `v` at the default parameters (`None` when it does not evaluate: that
    /// error is reported where the value was read).
    pub(super) fn default_value(&self, v: &Value, params: &[Parameter]) -> Option<f64> {
        let lookup = |n: &str| params.iter().find(|p| p.name == n).map(|p| p.value);
        expr::eval(&v.expr, &expr::Table(&lookup)).ok()
    }

    pub(super) fn value(&mut self, raw: &SNum, params: &[Parameter], what: &str) -> Value {
        let offset = raw.span().start;
        let (text, parsed) = match raw.get_ref() {
            RawNum::Num(x) => (crate::fmt_num(*x), Ok(Expr::Num(*x))),
            RawNum::Text(t) => (t.clone(), expr::parse(t)),
        };
        let expr = match parsed {
            Ok(e) => e,
            Err(e) => {
                // +1 for the opening quote of the TOML string
                self.err(
                    offset + 1 + e.offset,
                    format!(
                        "{what}: invalid expression '{}': {}",
                        short(&text),
                        e.message
                    ),
                );
                return Value {
                    expr: Expr::Num(0.0),
                    text,
                    offset,
                };
            }
        };
        let v = Value { expr, text, offset };
        let lookup = |n: &str| params.iter().find(|p| p.name == n).map(|p| p.value);
        if let Err(e) = expr::eval(&v.expr, &expr::Table(&lookup)) {
            let mut msg = format!("{what}: {}", e.message);
            if let Some(name) = e.message.strip_prefix("unknown parameter '") {
                let name = name.trim_end_matches('\'');
                let names: Vec<&str> = params.iter().map(|p| p.name.as_str()).collect();
                if let Some(b) = did_you_mean(name, &names) {
                    msg.push_str(&format!(", did you mean '{b}'?"));
                } else {
                    msg.push_str(" (declare it under [parameters])");
                }
            }
            self.err(offset, msg);
        }
        v
    }

    /// Checks the sign of a value at its default parameters.
    pub(super) fn check_sign(&mut self, v: &Value, params: &[Parameter], what: &str, strict: bool) {
        let lookup = |n: &str| params.iter().find(|p| p.name == n).map(|p| p.value);
        if let Ok(x) = expr::eval(&v.expr, &expr::Table(&lookup)) {
            if strict && x <= 0.0 {
                self.err(
                    v.offset,
                    format!(
                        "{what} is {} ('{}'); it must be > 0",
                        crate::fmt_num(x),
                        v.text
                    ),
                );
            } else if !strict && x < 0.0 {
                self.err(
                    v.offset,
                    format!(
                        "{what} is {} ('{}'); it must be >= 0",
                        crate::fmt_num(x),
                        v.text
                    ),
                );
            }
        }
    }

    pub(super) fn id(
        &mut self,
        id: &Spanned<String>,
        seen: &mut HashSet<String>,
        what: &str,
    ) -> String {
        let s = id.get_ref().clone();
        if s.is_empty()
            || !s
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        {
            self.err(
                id.span().start,
                format!("{what} id '{s}' must be letters, digits, '_' or '-'"),
            );
        }
        if !seen.insert(s.clone()) {
            self.err(id.span().start, format!("duplicate {what} id '{s}'"));
        }
        s
    }

    /// Refuses a model past [`MAX_DOFS`] degrees of freedom or [`MAX_ELEMENTS`] elements, at
    /// the body or element that goes past the limit; `true` when the model is within them.
    fn check_size(&mut self, raw: &RawModel) -> bool {
        let mut dofs = 0;
        for b in &raw.bodies {
            let r = b.get_ref();
            dofs +=
                1 + usize::from(r.pitch_inertia.is_some()) + usize::from(r.roll_inertia.is_some());
            if dofs > MAX_DOFS {
                self.err(
                    b.span().start,
                    format!("the model has more than {MAX_DOFS} degrees of freedom (the lab solves models of up to {MAX_DOFS} DOFs; its cost grows as the cube of the DOFs): split it or lump bodies"),
                );
                return false;
            }
        }
        let spans = raw
            .springs
            .iter()
            .map(|e| e.span().start)
            .chain(raw.dampers.iter().map(|e| e.span().start))
            .chain(raw.tyres.iter().map(|e| e.span().start))
            .chain(raw.actuators.iter().map(|e| e.span().start))
            .chain(raw.stops.iter().map(|e| e.span().start));
        if let Some(off) = spans.clone().nth(MAX_ELEMENTS) {
            self.err(
                off,
                format!("the model has {} elements (springs, dampers, tyres, actuators and stops); the lab takes at most {MAX_ELEMENTS}", spans.count()),
            );
            return false;
        }
        true
    }

    /// An element from a body to the same body adds no force (the two ends move together in
    /// heave) or a force that is internal to one rigid body: a mistake in the file.
    pub(super) fn check_not_self(
        &mut self,
        what: &str,
        from: &Spanned<String>,
        to: &Spanned<String>,
    ) {
        let body = |s: &str| s.split('.').next().unwrap_or("").to_string();
        let (a, b) = (body(from.get_ref()), body(to.get_ref()));
        if a == b && a != "ground" {
            self.err(
                to.span().start,
                format!("{what} connects body '{a}' to itself, so it acts on nothing: connect it to another body or to ground"),
            );
        }
    }

    pub(super) fn build(&mut self, raw: RawModel) -> Model {
        if !self.check_size(&raw) {
            return Model {
                id: raw.id.get_ref().clone(),
                title: raw.title.clone(),
                file: self.src.file.to_string(),
                ..Model::default()
            };
        }
        if *raw.format_version.get_ref() != 1 {
            self.err(
                raw.format_version.span().start,
                format!(
                    "unsupported format_version {}; this version of suspension-lab reads format_version 1",
                    raw.format_version.get_ref()
                ),
            );
        }
        let params = self.parameters(&raw);
        let bodies = self.bodies(&raw, &params);
        if raw.bodies.is_empty() {
            self.err(0, "the model has no [[bodies]]");
        }
        let gravity = match &raw.gravity {
            None => GRAVITY,
            Some(g) => {
                let gv = *g.get_ref();
                if !(gv.is_finite() && gv > 0.0) {
                    self.err(
                        g.span().start,
                        format!(
                            "gravity is {}; it must be a finite number > 0 (m/s², default {GRAVITY})",
                            crate::fmt_num(gv)
                        ),
                    );
                }
                gv
            }
        };
        let mut model = Model {
            gravity,
            id: raw.id.get_ref().clone(),
            title: raw.title.clone(),
            source: raw.source.clone(),
            description: raw.description.clone(),
            file: self.src.file.to_string(),
            parameters: params.clone(),
            bodies,
            // filled below: roads, elements, DOF order, outputs
            ..Model::default()
        };
        self.roads(&raw, &params, &mut model);
        self.elements(&raw, &params, &mut model);
        self.dof_order(&raw, &mut model);
        if self.errors.is_empty() {
            // only meaningful once every element resolved
            self.check_connected(
                &model,
                raw.bodies
                    .iter()
                    .map(|b| b.get_ref().id.span().start)
                    .collect(),
            );
        }
        self.outputs(&raw, &mut model);
        model
    }

    /// `[parameters]`: value, unit, label and slider range (min ≤ value ≤ max, step > 0).
    fn parameters(&mut self, raw: &RawModel) -> Vec<Parameter> {
        let mut params: Vec<Parameter> = Vec::new();
        for (name, p) in &raw.parameters.0 {
            let off = name.span().start;
            let n = name.get_ref().clone();
            if params.iter().any(|q| q.name == n) {
                self.err(off, format!("duplicate parameter '{n}'"));
            }
            let p = p.get_ref();
            let value = *p.value.get_ref();
            let spanned_finite = |b: &mut Self, s: &Spanned<f64>, key: &str| {
                if !s.get_ref().is_finite() {
                    b.err(
                        s.span().start,
                        format!("parameter '{n}': {key} must be a finite number"),
                    );
                }
            };
            spanned_finite(self, &p.value, "value");
            let min = p
                .min
                .as_ref()
                .map_or(if value >= 0.0 { 0.0 } else { 2.0 * value }, |m| {
                    *m.get_ref()
                });
            let max = p
                .max
                .as_ref()
                .map_or(if value > 0.0 { 2.0 * value } else { 1.0 }, |m| {
                    *m.get_ref()
                });
            for s in [&p.min, &p.max, &p.step].into_iter().flatten() {
                spanned_finite(self, s, "min/max/step");
            }
            if min > max {
                self.err(
                    off,
                    format!("parameter '{n}': min {min} is above max {max}"),
                );
            } else if !(min..=max).contains(&value) && value.is_finite() {
                self.err(
                    p.value.span().start,
                    format!(
                        "parameter '{n}': value {} is outside its range [{}, {}]",
                        crate::fmt_num(value),
                        crate::fmt_num(min),
                        crate::fmt_num(max)
                    ),
                );
            }
            let step = p
                .step
                .as_ref()
                .map_or((max - min) / 100.0, |s| *s.get_ref());
            if step <= 0.0 && max > min {
                self.err(off, format!("parameter '{n}': step must be > 0"));
            }
            params.push(Parameter {
                name: n.clone(),
                value,
                unit: p.unit.clone(),
                label: p.label.clone().unwrap_or_else(|| n.clone()),
                min,
                max,
                step: if step > 0.0 { step } else { 1.0 },
            });
        }
        params
    }

    /// `[[bodies]]`: mass and inertias (> 0), DOF names, points (x only on a body that can
    /// pitch, y only on one that can roll). DOF indices are resolved in `dof_order`.
    fn bodies(&mut self, raw: &RawModel, params: &[Parameter]) -> Vec<Body> {
        let mut seen = HashSet::new();
        let mut dof_seen: HashMap<String, usize> = HashMap::new();
        let mut bodies = Vec::new();
        for rb in &raw.bodies {
            let r = rb.get_ref();
            if seen.contains(r.id.get_ref()) {
                self.err(
                    r.id.span().start,
                    format!("duplicate body id '{}'", r.id.get_ref()),
                );
                continue;
            }
            let id = self.id(&r.id, &mut seen, "body");
            let mass = self.value(&r.mass, params, &format!("mass of body '{id}'"));
            self.check_sign(&mass, params, &format!("mass of body '{id}'"), true);
            let pitch_inertia = r.pitch_inertia.as_ref().map(|v| {
                let v = self.value(v, params, &format!("pitch_inertia of body '{id}'"));
                self.check_sign(&v, params, &format!("pitch_inertia of body '{id}'"), true);
                v
            });
            let roll_inertia = r.roll_inertia.as_ref().map(|v| {
                let v = self.value(v, params, &format!("roll_inertia of body '{id}'"));
                self.check_sign(&v, params, &format!("roll_inertia of body '{id}'"), true);
                v
            });
            let rigid = pitch_inertia.is_some() || roll_inertia.is_some();
            let name = |s: &Option<Spanned<String>>, def: String| {
                s.as_ref().map_or(def, |s| s.get_ref().clone())
            };
            let d = r.dofs.as_ref();
            let heave_dof = name(
                &d.and_then(|d| d.heave.clone()),
                if rigid {
                    format!("{id}_heave")
                } else {
                    id.clone()
                },
            );
            let pitch_dof = pitch_inertia
                .as_ref()
                .map(|_| name(&d.and_then(|d| d.pitch.clone()), format!("{id}_pitch")));
            let roll_dof = roll_inertia
                .as_ref()
                .map(|_| name(&d.and_then(|d| d.roll.clone()), format!("{id}_roll")));
            if let Some(d) = d {
                if d.pitch.is_some() && pitch_inertia.is_none() {
                    self.err(
                        rb.span().start,
                        format!("body '{id}' names a pitch DOF but has no pitch_inertia"),
                    );
                }
                if d.roll.is_some() && roll_inertia.is_none() {
                    self.err(
                        rb.span().start,
                        format!("body '{id}' names a roll DOF but has no roll_inertia"),
                    );
                }
            }
            for dn in [Some(&heave_dof), pitch_dof.as_ref(), roll_dof.as_ref()]
                .into_iter()
                .flatten()
            {
                if dof_seen.insert(dn.clone(), 0).is_some() {
                    self.err(r.id.span().start, format!("duplicate DOF name '{dn}'"));
                }
            }
            let mut points = Vec::new();
            for (pn, pv) in &r.points.0 {
                let pname = pn.get_ref().clone();
                if points.iter().any(|p: &PointDef| p.name == pname) {
                    self.err(
                        pn.span().start,
                        format!("duplicate point '{pname}' on body '{id}'"),
                    );
                }
                let xy = pv.get_ref();
                if xy.len() != 2 {
                    self.err(
                        pv.span().start,
                        format!("point '{id}.{pname}' needs [x, y] (two numbers, m)"),
                    );
                    continue;
                }
                let x = self.value(&xy[0], params, &format!("x of point '{id}.{pname}'"));
                let y = self.value(&xy[1], params, &format!("y of point '{id}.{pname}'"));
                let lookup = |n: &str| params.iter().find(|p| p.name == n).map(|p| p.value);
                let xv = expr::eval(&x.expr, &expr::Table(&lookup)).unwrap_or(0.0);
                let yv = expr::eval(&y.expr, &expr::Table(&lookup)).unwrap_or(0.0);
                if xv != 0.0 && pitch_inertia.is_none() {
                    self.err(
                        x.offset,
                        format!("point '{id}.{pname}' has x = {} m but body '{id}' cannot pitch; give the body a pitch_inertia or put the point at x = 0", crate::fmt_num(xv)),
                    );
                }
                if yv != 0.0 && roll_inertia.is_none() {
                    self.err(
                        y.offset,
                        format!("point '{id}.{pname}' has y = {} m but body '{id}' cannot roll; give the body a roll_inertia or put the point at y = 0", crate::fmt_num(yv)),
                    );
                }
                points.push(PointDef { name: pname, x, y });
            }
            bodies.push(Body {
                id,
                mass,
                pitch_inertia,
                roll_inertia,
                heave_dof,
                pitch_dof,
                roll_dof,
                heave_index: 0,
                pitch_index: None,
                roll_index: None,
                points,
            });
        }
        bodies
    }
}
