//! Model files: the TOML format of `docs/model-format.md`, parameters, and validation with
//! `FILE:LINE:COL` diagnostics. No mechanics here: [`crate::mechanics`] assembles the matrices.

pub mod outputs;
pub mod points;

pub use outputs::{ElementForce, OutputError, OutputRow, Quantity};
pub use points::PointTerm;

use crate::diag::{did_you_mean, Diagnostic, Source};
use crate::expr::{self, Expr};
use std::fmt;
use std::path::Path;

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

/// A spring (coef = k, N/m) or damper (coef = c, N s/m) between two points. `coef` is the
/// linear model's value; the other fields describe the nonlinear law (all `None` for a linear
/// element), at deflection `δ = z_from − z_to` (rebound = δ growing).
#[derive(Debug, Clone)]
pub struct Link {
    pub id: String,
    pub from: PointRef,
    pub to: PointRef,
    pub coef: Value,
    /// `curve = [[x, F], ...]`: a spring's force against its deflection from static (m → N),
    /// a damper's against its deflection rate (m/s → N).
    pub curve: Option<CurveDef>,
    /// Dampers only: N s/m while δ grows (rebound) and shrinks (compression); the file gives
    /// both or neither, never with a curve.
    pub rebound: Option<Value>,
    pub compression: Option<Value>,
    /// Dampers only: the semi-active range `c_min ≤ c ≤ c_max`, N s/m (both or neither).
    pub c_min: Option<Value>,
    pub c_max: Option<Value>,
}

/// A piecewise-linear law as the file gives it, validated: at least two points `(x, F)`, all
/// finite, x and F strictly increasing, and a knot at exactly (0, 0) (the static position,
/// where an element's force is its preload); beyond its ends extended by the end slopes.
#[derive(Debug, Clone, PartialEq)]
pub struct CurveDef {
    pub points: Vec<(f64, f64)>,
    /// Byte offset of the `curve` table in the file (for warnings).
    pub offset: usize,
}

impl CurveDef {
    /// The slope at the knot (0, 0): the mean of the two adjacent segments' slopes, or the one
    /// segment's at an end (the law's linear coefficient at static equilibrium).
    pub fn slope_at_zero(&self) -> f64 {
        let p = &self.points;
        let slope = |i: usize| (p[i + 1].1 - p[i].1) / (p[i + 1].0 - p[i].0);
        match p.iter().position(|&(x, _)| x == 0.0) {
            _ if p.len() < 2 => 0.0,
            Some(0) | None => slope(0),
            Some(j) if j + 1 == p.len() => slope(j - 1),
            Some(j) => 0.5 * (slope(j - 1) + slope(j)),
        }
    }
}

/// A bump or rebound stop between two points (nonlinear physics only: the linear model has
/// none): free while `−compression_gap ≤ δ ≤ rebound_gap` (`δ = z_from − z_to`); beyond a gap,
/// with penetration `p > 0`, it pushes back with `max(0, k p + c ṗ)`.
#[derive(Debug, Clone)]
pub struct Stop {
    pub id: String,
    pub from: PointRef,
    pub to: PointRef,
    /// Free travel in compression, m (> 0).
    pub compression_gap: Value,
    /// Free travel in extension, m (> 0); `None`: no rebound stop.
    pub rebound_gap: Option<Value>,
    /// N/m (> 0) and N s/m (≥ 0; `None` is 0).
    pub k: Value,
    pub c: Option<Value>,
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
/// (`Default` is the empty skeleton the builder fills; it is not a valid model.)
#[derive(Debug, Clone, Default)]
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
    /// Bump and rebound stops (nonlinear physics only).
    pub stops: Vec<Stop>,
    pub outputs: Vec<OutputDef>,
    /// DOF names in matrix order.
    pub dofs: Vec<String>,
    /// Gravitational acceleration, m/s² (the file's top-level `gravity`, default
    /// [`GRAVITY`]): it sets the static loads (the tyres' static compression).
    pub gravity: f64,
    /// What the file should look at but that does not stop it loading (a scalar `k`/`c` more
    /// than 1 % from its law's value at static equilibrium), `FILE:LINE:COL`, `warning: true`.
    pub warnings: Vec<Diagnostic>,
}

/// Standard gravity, m/s²: a model's `gravity` unless the file gives one.
pub const GRAVITY: f64 = 9.81;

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
/// The most elements (springs, dampers, tyres, actuators and stops together) a model may have.
pub const MAX_ELEMENTS: usize = 200;

mod build;
mod build_laws;
mod build_links;
mod raw;

use build::Builder;
pub use build_laws::{MAX_CURVE_POINTS, SCALAR_TOLERANCE};
use raw::RawModel;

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
            warnings: Vec::new(),
        };
        let mut model = b.build(raw);
        if b.errors.is_empty() {
            model.warnings = b.warnings;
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
