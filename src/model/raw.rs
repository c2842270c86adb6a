//! The model file as TOML gives it, before validation (spans kept for messages).

use crate::diag::Ordered;
use serde::Deserialize;
use toml::Spanned;

// ---------------------------------------------------------------- raw TOML layer

#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub(super) enum RawNum {
    Num(f64),
    Text(String),
}

pub(super) type SNum = Spanned<RawNum>;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawModel {
    pub(super) format_version: Spanned<i64>,
    pub(super) id: Spanned<String>,
    pub(super) title: String,
    #[serde(default)]
    pub(super) source: String,
    #[serde(default)]
    pub(super) description: String,
    pub(super) dof_order: Option<Vec<Spanned<String>>>,
    /// m/s², > 0 (default [`super::GRAVITY`]).
    pub(super) gravity: Option<Spanned<f64>>,
    #[serde(default)]
    pub(super) parameters: Ordered<Spanned<RawParam>>,
    #[serde(default)]
    pub(super) bodies: Vec<Spanned<RawBody>>,
    #[serde(default)]
    pub(super) roads: Vec<Spanned<RawRoad>>,
    #[serde(default)]
    pub(super) springs: Vec<Spanned<RawSpring>>,
    #[serde(default)]
    pub(super) dampers: Vec<Spanned<RawDamper>>,
    #[serde(default)]
    pub(super) tyres: Vec<Spanned<RawTyre>>,
    #[serde(default)]
    pub(super) actuators: Vec<Spanned<RawActuator>>,
    #[serde(default)]
    pub(super) stops: Vec<Spanned<RawStop>>,
    #[serde(default)]
    pub(super) outputs: Ordered<Spanned<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawParam {
    pub(super) value: Spanned<f64>,
    #[serde(default)]
    pub(super) unit: String,
    pub(super) label: Option<String>,
    pub(super) min: Option<Spanned<f64>>,
    pub(super) max: Option<Spanned<f64>>,
    pub(super) step: Option<Spanned<f64>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawDofs {
    pub(super) heave: Option<Spanned<String>>,
    pub(super) pitch: Option<Spanned<String>>,
    pub(super) roll: Option<Spanned<String>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawBody {
    pub(super) id: Spanned<String>,
    pub(super) mass: SNum,
    pub(super) pitch_inertia: Option<SNum>,
    pub(super) roll_inertia: Option<SNum>,
    pub(super) dofs: Option<RawDofs>,
    #[serde(default)]
    pub(super) points: Ordered<Spanned<Vec<SNum>>>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawRoad {
    pub(super) id: Spanned<String>,
    pub(super) x: Option<SNum>,
    pub(super) y: Option<SNum>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSpring {
    pub(super) id: Spanned<String>,
    pub(super) from: Spanned<String>,
    pub(super) to: Spanned<String>,
    pub(super) k: SNum,
    pub(super) curve: Option<RawCurve>,
}

/// `curve = [[x, F], ...]`: the table and each point with its span.
pub(super) type RawCurve = Spanned<Vec<Spanned<Vec<Spanned<f64>>>>>;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawDamper {
    pub(super) id: Spanned<String>,
    pub(super) from: Spanned<String>,
    pub(super) to: Spanned<String>,
    pub(super) c: SNum,
    pub(super) rebound: Option<SNum>,
    pub(super) compression: Option<SNum>,
    pub(super) curve: Option<RawCurve>,
    pub(super) c_min: Option<SNum>,
    pub(super) c_max: Option<SNum>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawTyre {
    pub(super) id: Spanned<String>,
    pub(super) point: Spanned<String>,
    pub(super) road: Spanned<String>,
    pub(super) k: SNum,
    pub(super) c: Option<SNum>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawActuator {
    pub(super) id: Spanned<String>,
    pub(super) from: Spanned<String>,
    pub(super) to: Spanned<String>,
    pub(super) max_force: Option<SNum>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawStop {
    pub(super) id: Spanned<String>,
    pub(super) from: Spanned<String>,
    pub(super) to: Spanned<String>,
    pub(super) compression_gap: SNum,
    pub(super) rebound_gap: Option<SNum>,
    pub(super) k: SNum,
    pub(super) c: Option<SNum>,
}
