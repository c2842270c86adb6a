//! Model files: the TOML format of `docs/model-format.md`, parameters, and validation with
//! `FILE:LINE:COL` diagnostics. No mechanics here: [`crate::mechanics`] assembles the matrices.

pub mod outputs;
pub mod points;

pub use outputs::{OutputError, OutputRow, Quantity};
pub use points::PointTerm;

use crate::diag::{did_you_mean, Diagnostic, Ordered, Source};
use crate::expr::{self, Expr};
use serde::Deserialize;
use std::collections::{HashMap, HashSet};
use std::fmt;
use std::path::Path;
use toml::Spanned;

/// A numeric field: a number or an expression over parameters, with its source text and span.
#[derive(Debug, Clone)]
pub struct Value {
    pub expr: Expr,
    /// The text as written ("ms", "2 * kf", "290").
    pub text: String,
    pub offset: usize,
}

/// A model parameter: what `--set` and a slider change.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Parameter {
    pub name: String,
    pub value: f64,
    pub unit: String,
    pub label: String,
    pub min: f64,
    pub max: f64,
    pub step: f64,
}

/// A rigid body or point mass. A body with `pitch_inertia` gets a pitch DOF, with
/// `roll_inertia` a roll DOF.
#[derive(Debug, Clone)]
pub struct Body {
    pub id: String,
    pub mass: Value,
    pub pitch_inertia: Option<Value>,
    pub roll_inertia: Option<Value>,
    /// DOF names: heave, then pitch and roll where present.
    pub heave_dof: String,
    pub pitch_dof: Option<String>,
    pub roll_dof: Option<String>,
    /// The same DOFs as indices into [`Model::dofs`], resolved once by the parser.
    pub heave_index: usize,
    pub pitch_index: Option<usize>,
    pub roll_index: Option<usize>,
    pub points: Vec<PointDef>,
}

/// A named point `(x, y)` in body coordinates, m.
#[derive(Debug, Clone)]
pub struct PointDef {
    pub name: String,
    pub x: Value,
    pub y: Value,
}

/// Where an element attaches: a body's centre of mass, a named point on a body, or ground.
#[derive(Debug, Clone, PartialEq)]
pub enum PointRef {
    Ground,
    /// (body index, point index or None for the centre of mass)
    Body(usize, Option<usize>),
}

/// A road input at a contact patch.
#[derive(Debug, Clone)]
pub struct RoadDef {
    pub id: String,
    pub x: Value,
    pub y: Value,
}

/// A spring (coef = k, N/m) or damper (coef = c, N s/m) between two points.
#[derive(Debug, Clone)]
pub struct Link {
    pub id: String,
    pub from: PointRef,
    pub to: PointRef,
    pub coef: Value,
}

/// A tyre: a spring (and optional damper) from a point to a road input.
#[derive(Debug, Clone)]
pub struct Tyre {
    pub id: String,
    pub point: PointRef,
    pub road: usize,
    pub k: Value,
    pub c: Option<Value>,
}

/// A force actuator between two points: `u > 0` pushes `from` up and `to` down.
#[derive(Debug, Clone)]
pub struct Actuator {
    pub id: String,
    pub from: PointRef,
    pub to: PointRef,
    pub max_force: Option<Value>,
}

/// A named output: a linear combination of signals (see [`crate::mechanics`]).
#[derive(Debug, Clone)]
pub struct OutputDef {
    pub name: String,
    pub expr: Expr,
    pub text: String,
    pub offset: usize,
}

/// A validated model. Numeric fields stay expressions so that parameters can change.
#[derive(Debug, Clone)]
pub struct Model {
    pub id: String,
    pub title: String,
    pub source: String,
    pub description: String,
    /// File name used in messages.
    pub file: String,
    pub parameters: Vec<Parameter>,
    pub bodies: Vec<Body>,
    pub roads: Vec<RoadDef>,
    pub springs: Vec<Link>,
    pub dampers: Vec<Link>,
    pub tyres: Vec<Tyre>,
    pub actuators: Vec<Actuator>,
    pub outputs: Vec<OutputDef>,
    /// DOF names in matrix order.
    pub dofs: Vec<String>,
}

/// All the problems found in a model file.
#[derive(Debug, Clone)]
pub struct ModelError(pub Vec<Diagnostic>);

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, d) in self.0.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "{d}")?;
        }
        Ok(())
    }
}

impl std::error::Error for ModelError {}

/// Why a value, or a parameter override, cannot be used at the given parameters.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ValueError {
    /// The expression does not evaluate ("unknown name 'x'", a function's domain).
    #[error("{0}")]
    Eval(#[from] expr::ExprError),
    /// The message names the parameter, the model and a suggestion.
    #[error("{0}")]
    UnknownParameter(String),
    #[error("parameter '{name}' must be a finite number, got {value}")]
    NotFinite { name: String, value: f64 },
    /// `what` says which value ("point x", "stiffness of spring 'k'").
    #[error("{what}: {source}")]
    In {
        what: String,
        #[source]
        source: Box<ValueError>,
    },
}

/// Compatibility for callers that still carry messages as `String` (the TUI, until it moves to
/// the typed scenario API).
impl From<ValueError> for String {
    fn from(e: ValueError) -> String {
        e.to_string()
    }
}

/// The most degrees of freedom a model may have. Modes and the exact solver cost ~n³ in the
/// states (2 per DOF): 60 DOFs take milliseconds a solve in release; a 1000-body model took
/// minutes for `modes` before this limit.
pub const MAX_DOFS: usize = 60;
/// The most elements (springs, dampers, tyres and actuators together) a model may have.
pub const MAX_ELEMENTS: usize = 200;

// ---------------------------------------------------------------- raw TOML layer

#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
enum RawNum {
    Num(f64),
    Text(String),
}

type SNum = Spanned<RawNum>;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawModel {
    format_version: Spanned<i64>,
    id: Spanned<String>,
    title: String,
    #[serde(default)]
    source: String,
    #[serde(default)]
    description: String,
    dof_order: Option<Vec<Spanned<String>>>,
    #[serde(default)]
    parameters: Ordered<Spanned<RawParam>>,
    #[serde(default)]
    bodies: Vec<Spanned<RawBody>>,
    #[serde(default)]
    roads: Vec<Spanned<RawRoad>>,
    #[serde(default)]
    springs: Vec<Spanned<RawSpring>>,
    #[serde(default)]
    dampers: Vec<Spanned<RawDamper>>,
    #[serde(default)]
    tyres: Vec<Spanned<RawTyre>>,
    #[serde(default)]
    actuators: Vec<Spanned<RawActuator>>,
    #[serde(default)]
    outputs: Ordered<Spanned<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawParam {
    value: Spanned<f64>,
    #[serde(default)]
    unit: String,
    label: Option<String>,
    min: Option<Spanned<f64>>,
    max: Option<Spanned<f64>>,
    step: Option<Spanned<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDofs {
    heave: Option<Spanned<String>>,
    pitch: Option<Spanned<String>>,
    roll: Option<Spanned<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBody {
    id: Spanned<String>,
    mass: SNum,
    pitch_inertia: Option<SNum>,
    roll_inertia: Option<SNum>,
    dofs: Option<RawDofs>,
    #[serde(default)]
    points: Ordered<Spanned<Vec<SNum>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawRoad {
    id: Spanned<String>,
    x: Option<SNum>,
    y: Option<SNum>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSpring {
    id: Spanned<String>,
    from: Spanned<String>,
    to: Spanned<String>,
    k: SNum,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDamper {
    id: Spanned<String>,
    from: Spanned<String>,
    to: Spanned<String>,
    c: SNum,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTyre {
    id: Spanned<String>,
    point: Spanned<String>,
    road: Spanned<String>,
    k: SNum,
    c: Option<SNum>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawActuator {
    id: Spanned<String>,
    from: Spanned<String>,
    to: Spanned<String>,
    max_force: Option<SNum>,
}

// ---------------------------------------------------------------- loading

impl Model {
    /// Reads and validates a model file.
    pub fn load(path: &Path) -> Result<Model, ModelError> {
        let file = path.display().to_string();
        let text = crate::files::read_user_file(path).map_err(|e| {
            ModelError(vec![Diagnostic {
                file: file.clone(),
                line: 1,
                col: 1,
                message: format!("cannot read the model file: {e}"),
                warning: false,
            }])
        })?;
        Model::parse(&text, &file)
    }

    /// Parses and validates model text; `file` names it in messages.
    pub fn parse(text: &str, file: &str) -> Result<Model, ModelError> {
        let src = Source { file, text };
        let raw: RawModel =
            toml::from_str(text).map_err(|e| ModelError(vec![src.toml_error(&e)]))?;
        let mut b = Builder {
            src,
            errors: Vec::new(),
        };
        let model = b.build(raw);
        if b.errors.is_empty() {
            Ok(model)
        } else {
            Err(ModelError(b.errors))
        }
    }

    /// A warning when `value` is outside the declared range of parameter `name` (an override
    /// is allowed there, as the model author's range is advice, but it is said): `None` inside
    /// the range or for an unknown name.
    pub fn out_of_range(&self, name: &str, value: f64) -> Option<String> {
        let p = self.parameters.iter().find(|p| p.name == name)?;
        if (p.min..=p.max).contains(&value) {
            return None;
        }
        Some(format!(
            "warning: {name} = {} {} is outside its range [{}, {}] in model '{}'",
            crate::fmt_num(value),
            p.unit,
            crate::fmt_num(p.min),
            crate::fmt_num(p.max),
            self.id
        ))
    }

    /// Default parameter values, in file order.
    pub fn defaults(&self) -> Vec<f64> {
        self.parameters.iter().map(|p| p.value).collect()
    }

    /// Index of a parameter by name.
    pub fn param_index(&self, name: &str) -> Option<usize> {
        self.parameters.iter().position(|p| p.name == name)
    }

    /// Evaluates a value with the given parameter values (aligned with `parameters`).
    pub fn eval(&self, v: &Value, params: &[f64]) -> Result<f64, ValueError> {
        let lookup = |n: &str| self.param_index(n).and_then(|i| params.get(i).copied());
        Ok(expr::eval(&v.expr, &expr::Table(&lookup))?)
    }

    /// [`Model::eval`] with `what` ("point x", "mass of body 'b'") in front of its message.
    pub fn eval_what(&self, v: &Value, params: &[f64], what: &str) -> Result<f64, ValueError> {
        self.eval(v, params).map_err(|e| ValueError::In {
            what: what.to_string(),
            source: Box::new(e),
        })
    }

    /// Parameter values with `NAME=VALUE` overrides applied; unknown names are errors with a
    /// suggestion.
    pub fn params_with(&self, overrides: &[(String, f64)]) -> Result<Vec<f64>, ValueError> {
        let mut p = self.defaults();
        for (name, v) in overrides {
            let i = self
                .param_index(name)
                .ok_or_else(|| self.unknown_param_error(name))?;
            if !v.is_finite() {
                return Err(ValueError::NotFinite {
                    name: name.clone(),
                    value: *v,
                });
            }
            p[i] = *v;
        }
        Ok(p)
    }

    /// [`Model::unknown_param`] as an error.
    pub fn unknown_param_error(&self, name: &str) -> ValueError {
        ValueError::UnknownParameter(self.unknown_param(name))
    }

    /// "unknown parameter 'x' (did you mean 'c'?; parameters: ...)".
    pub fn unknown_param(&self, name: &str) -> String {
        let names: Vec<&str> = self.parameters.iter().map(|p| p.name.as_str()).collect();
        match did_you_mean(name, &names) {
            Some(b) => format!(
                "unknown parameter '{name}' in model '{}', did you mean '{b}'?",
                self.id
            ),
            None => format!(
                "unknown parameter '{name}' in model '{}' (parameters: {})",
                self.id,
                names.join(", ")
            ),
        }
    }

    /// Index of an output by name.
    pub fn output_index(&self, name: &str) -> Option<usize> {
        self.outputs.iter().position(|o| o.name == name)
    }

    /// Names of the road inputs then the actuators: the columns of B.
    pub fn input_names(&self) -> Vec<String> {
        self.roads
            .iter()
            .map(|r| r.id.clone())
            .chain(self.actuators.iter().map(|a| a.id.clone()))
            .collect()
    }

    /// Resolves "body", "body.point" or "ground".
    pub fn point_ref(&self, s: &str) -> Option<PointRef> {
        if s == "ground" {
            return Some(PointRef::Ground);
        }
        let (b, p) = match s.split_once('.') {
            Some((b, p)) => (b, Some(p)),
            None => (s, None),
        };
        let bi = self.bodies.iter().position(|x| x.id == b)?;
        match p {
            None => Some(PointRef::Body(bi, None)),
            Some(p) => {
                let pi = self.bodies[bi].points.iter().position(|x| x.name == p)?;
                Some(PointRef::Body(bi, Some(pi)))
            }
        }
    }

    /// All names a point reference may take, for suggestions.
    pub fn point_names(&self) -> Vec<String> {
        let mut v = vec!["ground".to_string()];
        // body ids are DOF names too for point masses; keep each name once
        for b in &self.bodies {
            v.push(b.id.clone());
            for p in &b.points {
                v.push(format!("{}.{}", b.id, p.name));
            }
        }
        v
    }
}

/// An expression quoted in a message: at most 60 characters (a hostile file may hold 100 KB).
fn short(text: &str) -> String {
    match text.char_indices().nth(60) {
        Some((i, _)) => format!("{}…", &text[..i]),
        None => text.to_string(),
    }
}

struct Builder<'a> {
    src: Source<'a>,
    errors: Vec<Diagnostic>,
}

impl Builder<'_> {
    fn err(&mut self, offset: usize, msg: impl Into<String>) {
        self.errors.push(self.src.error(offset, msg));
    }

    fn value(&mut self, raw: &SNum, params: &[Parameter], what: &str) -> Value {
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
    fn check_sign(&mut self, v: &Value, params: &[Parameter], what: &str, strict: bool) {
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

    fn id(&mut self, id: &Spanned<String>, seen: &mut HashSet<String>, what: &str) -> String {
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
            .chain(raw.actuators.iter().map(|e| e.span().start));
        if let Some(off) = spans.clone().nth(MAX_ELEMENTS) {
            self.err(
                off,
                format!("the model has {} elements (springs, dampers, tyres and actuators); the lab takes at most {MAX_ELEMENTS}", spans.count()),
            );
            return false;
        }
        true
    }

    /// An element from a body to the same body adds no force (the two ends move together in
    /// heave) or a force that is internal to one rigid body: a mistake in the file.
    fn check_not_self(&mut self, what: &str, from: &Spanned<String>, to: &Spanned<String>) {
        let body = |s: &str| s.split('.').next().unwrap_or("").to_string();
        let (a, b) = (body(from.get_ref()), body(to.get_ref()));
        if a == b && a != "ground" {
            self.err(
                to.span().start,
                format!("{what} connects body '{a}' to itself, so it acts on nothing: connect it to another body or to ground"),
            );
        }
    }

    fn build(&mut self, raw: RawModel) -> Model {
        if !self.check_size(&raw) {
            return Model {
                id: raw.id.get_ref().clone(),
                title: raw.title.clone(),
                source: String::new(),
                description: String::new(),
                file: self.src.file.to_string(),
                parameters: Vec::new(),
                bodies: Vec::new(),
                roads: Vec::new(),
                springs: Vec::new(),
                dampers: Vec::new(),
                tyres: Vec::new(),
                actuators: Vec::new(),
                outputs: Vec::new(),
                dofs: Vec::new(),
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
        // parameters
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
        // bodies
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
            let mass = self.value(&r.mass, &params, &format!("mass of body '{id}'"));
            self.check_sign(&mass, &params, &format!("mass of body '{id}'"), true);
            let pitch_inertia = r.pitch_inertia.as_ref().map(|v| {
                let v = self.value(v, &params, &format!("pitch_inertia of body '{id}'"));
                self.check_sign(&v, &params, &format!("pitch_inertia of body '{id}'"), true);
                v
            });
            let roll_inertia = r.roll_inertia.as_ref().map(|v| {
                let v = self.value(v, &params, &format!("roll_inertia of body '{id}'"));
                self.check_sign(&v, &params, &format!("roll_inertia of body '{id}'"), true);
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
                let x = self.value(&xy[0], &params, &format!("x of point '{id}.{pname}'"));
                let y = self.value(&xy[1], &params, &format!("y of point '{id}.{pname}'"));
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
        if raw.bodies.is_empty() {
            self.err(0, "the model has no [[bodies]]");
        }
        let mut model = Model {
            id: raw.id.get_ref().clone(),
            title: raw.title.clone(),
            source: raw.source.clone(),
            description: raw.description.clone(),
            file: self.src.file.to_string(),
            parameters: params.clone(),
            bodies,
            roads: Vec::new(),
            springs: Vec::new(),
            dampers: Vec::new(),
            tyres: Vec::new(),
            actuators: Vec::new(),
            outputs: Vec::new(),
            dofs: Vec::new(),
        };
        // roads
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
                self.value(v, &params, &format!("x of road '{id}'"))
            });
            let y = r.y.as_ref().map_or_else(zero, |v| {
                self.value(v, &params, &format!("y of road '{id}'"))
            });
            model.roads.push(RoadDef { id, x, y });
        }
        if raw.roads.is_empty() {
            self.err(0, "the model has no [[roads]]: add at least one road input");
        }
        // elements
        let mut el_seen = HashSet::new();
        for s in &raw.springs {
            let s = s.get_ref();
            let id = self.id(&s.id, &mut el_seen, "element");
            self.check_not_self(&format!("spring '{id}'"), &s.from, &s.to);
            let from = self.point(&model, &s.from);
            let to = self.point(&model, &s.to);
            let coef = self.value(&s.k, &params, &format!("stiffness of spring '{id}'"));
            self.check_sign(
                &coef,
                &params,
                &format!("stiffness of spring '{id}'"),
                false,
            );
            if let (Some(from), Some(to)) = (from, to) {
                model.springs.push(Link { id, from, to, coef });
            }
        }
        for s in &raw.dampers {
            let s = s.get_ref();
            let id = self.id(&s.id, &mut el_seen, "element");
            self.check_not_self(&format!("damper '{id}'"), &s.from, &s.to);
            let from = self.point(&model, &s.from);
            let to = self.point(&model, &s.to);
            let coef = self.value(&s.c, &params, &format!("damping of damper '{id}'"));
            self.check_sign(&coef, &params, &format!("damping of damper '{id}'"), false);
            if let (Some(from), Some(to)) = (from, to) {
                model.dampers.push(Link { id, from, to, coef });
            }
        }
        for t in &raw.tyres {
            let t = t.get_ref();
            let id = self.id(&t.id, &mut el_seen, "element");
            let point = self.point(&model, &t.point);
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
            let k = self.value(&t.k, &params, &format!("stiffness of tyre '{id}'"));
            self.check_sign(&k, &params, &format!("stiffness of tyre '{id}'"), true);
            let c = t.c.as_ref().map(|c| {
                let v = self.value(c, &params, &format!("damping of tyre '{id}'"));
                self.check_sign(&v, &params, &format!("damping of tyre '{id}'"), false);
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
            let from = self.point(&model, &a.from);
            let to = self.point(&model, &a.to);
            let max_force = a.max_force.as_ref().map(|v| {
                let v = self.value(v, &params, &format!("max_force of actuator '{id}'"));
                self.check_sign(&v, &params, &format!("max_force of actuator '{id}'"), true);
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
        // DOF order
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
        // outputs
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
                    if let Err(e) = outputs::check_output(&model, &out) {
                        self.err(offset, format!("output '{n}': {e}"));
                    }
                    model.outputs.push(out);
                }
            }
        }
        model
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
    fn check_connected(&mut self, model: &Model, offsets: Vec<usize>) {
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
