//! The built-in models (compiled into the binary) and how a MODEL argument is resolved: a model
//! id from the built-ins or a pack's models directory, or a path to a `.toml` file.

use crate::model::{Model, ModelError};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The shipped model files, `(file name, text)`.
pub const BUILTIN: &[(&str, &str)] = &[
    (
        "models/quarter-car.toml",
        include_str!("../models/quarter-car.toml"),
    ),
    (
        "models/half-car.toml",
        include_str!("../models/half-car.toml"),
    ),
    (
        "models/mpv-pitch-plane.toml",
        include_str!("../models/mpv-pitch-plane.toml"),
    ),
    (
        "models/full-car.toml",
        include_str!("../models/full-car.toml"),
    ),
];

/// Parses the built-in models. They are tested, so an error here is a bug in the build; it
/// is still reported rather than panicking.
pub fn builtin() -> Result<Vec<Arc<Model>>, ModelError> {
    BUILTIN
        .iter()
        .map(|(file, text)| Model::parse(text, file).map(Arc::new))
        .collect()
}

/// A set of models: the built-ins, plus models loaded from directories (a pack's own models
/// replace built-ins with the same id).
#[derive(Debug, Clone, Default)]
pub struct Catalog {
    pub models: Vec<Arc<Model>>,
}

impl Catalog {
    /// The built-in models only.
    pub fn builtin() -> Result<Catalog, ModelError> {
        Ok(Catalog { models: builtin()? })
    }

    /// Adds every `*.toml` in `dir` (sorted by name); errors are collected, not fatal, and so
    /// are the warnings of the models that load ([`Model::warnings`], `warning: true`: a
    /// returned `ModelError` of warnings only did not stop its model).
    pub fn add_dir(&mut self, dir: &Path) -> Vec<ModelError> {
        let mut errors = Vec::new();
        let mut files: Vec<PathBuf> = match std::fs::read_dir(dir) {
            Ok(rd) => rd
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "toml"))
                .collect(),
            Err(e) => {
                errors.push(ModelError(vec![crate::diag::Diagnostic {
                    file: dir.display().to_string(),
                    line: 1,
                    col: 1,
                    message: format!("cannot read the models directory: {e}"),
                    warning: false,
                }]));
                return errors;
            }
        };
        files.sort();
        for f in files {
            match Model::load(&f) {
                Ok(m) => {
                    if !m.warnings.is_empty() {
                        errors.push(ModelError(m.warnings.clone()));
                    }
                    self.insert(Arc::new(m))
                }
                Err(e) => errors.push(e),
            }
        }
        errors
    }

    /// Adds a model, replacing one with the same id.
    pub fn insert(&mut self, m: Arc<Model>) {
        match self.models.iter_mut().find(|x| x.id == m.id) {
            Some(slot) => *slot = m,
            None => self.models.push(m),
        }
    }

    pub fn get(&self, id: &str) -> Option<Arc<Model>> {
        self.models.iter().find(|m| m.id == id).cloned()
    }

    /// Resolves a MODEL argument: an id in the catalog, else a path to a model file.
    pub fn resolve(&self, arg: &str) -> Result<Arc<Model>, CatalogError> {
        if let Some(m) = self.get(arg) {
            return Ok(m);
        }
        let p = Path::new(arg);
        if p.extension().is_some_and(|x| x == "toml") || p.exists() {
            return Ok(Arc::new(Model::load(p)?));
        }
        let ids: Vec<&str> = self.models.iter().map(|m| m.id.as_str()).collect();
        Err(CatalogError::Unknown(
            match crate::diag::did_you_mean(arg, &ids) {
                Some(b) => format!(
                "unknown model '{arg}', did you mean '{b}'? (`suspension-lab models` lists them)"
            ),
                None => format!(
                    "unknown model '{arg}'; models: {} (or give a path to a .toml file)",
                    ids.join(", ")
                ),
            },
        ))
    }
}

/// Why a MODEL argument names no model.
#[derive(Debug, Clone, thiserror::Error)]
#[non_exhaustive]
pub enum CatalogError {
    /// Neither an id in the catalog nor a model file; the message suggests one.
    #[error("{0}")]
    Unknown(String),
    /// The model file does not load (its `FILE:LINE:COL` diagnostics).
    #[error(transparent)]
    Model(#[from] crate::model::ModelError),
}

/// Compatibility for callers that carry messages as `String`.
impl From<CatalogError> for String {
    fn from(e: CatalogError) -> String {
        e.to_string()
    }
}
