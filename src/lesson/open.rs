//! Opening a pack: the built-in one or a directory, for students (what can be opened opens,
//! a broken `pack.toml` included) and for instructors (strict), and per student (variants).

use super::pack::{has_errors, load_manifest, LoadError, Origin, PACK_FORMAT_VERSION};
use super::Pack;
use crate::diag::Diagnostic;
use std::path::Path;

impl Pack {
    /// The default pack compiled into the binary. Like [`Pack::load`], it fails only when no
    /// lesson loads (a bug in the build: a test checks the built-in pack).
    pub fn builtin() -> Result<Pack, LoadError> {
        usable(Pack::builtin_with_diagnostics())
    }

    /// The built-in pack and every problem found while loading it (warnings included).
    pub fn builtin_with_diagnostics() -> (Pack, Vec<Diagnostic>) {
        load(Origin::Builtin, None)
    }

    /// Loads a pack directory for students: lessons and directives with errors are left out,
    /// so one broken chart does not lock a class out. It fails (with every problem) only when
    /// no lesson loads, e.g. a missing or unparsable `pack.toml`. Use
    /// [`Pack::load_with_diagnostics`] to show the problems, and `check` to find them all.
    pub fn load(dir: &Path) -> Result<Pack, LoadError> {
        usable(Pack::load_with_diagnostics(dir))
    }

    /// Like [`Pack::load`], but any error fails (for instructors' tools and tests).
    pub fn load_strict(dir: &Path) -> Result<Pack, LoadError> {
        let (p, d) = Pack::load_with_diagnostics(dir);
        if has_errors(&d) {
            Err(LoadError(d))
        } else {
            Ok(p)
        }
    }

    /// Loads as much of a pack as possible, with every problem found (warnings included).
    /// Lessons or directives with errors are left out of the pack.
    pub fn load_with_diagnostics(dir: &Path) -> (Pack, Vec<Diagnostic>) {
        load(Origin::Dir(dir), None)
    }
}

impl Pack {
    /// The variant of `student` (empty when the pack declares none).
    pub fn variant_for(&self, student: &str) -> super::variant::Variant {
        self.variants
            .as_ref()
            .map(|v| v.for_student(student))
            .unwrap_or_default()
    }

    /// The pack as `student` sees it: with their variant applied (the pack itself when it
    /// declares none), and the variant.
    pub fn for_student(&self, student: &str) -> (Pack, super::variant::Variant) {
        let v = self.variant_for(student);
        if v.is_empty() {
            return (self.clone(), v);
        }
        (self.with_variant(&v).0, v)
    }

    /// The pack loaded again with the models' parameters of `variant` (see
    /// [`super::variant`]): answers, slider defaults and the computed values in the prose
    /// are all the variant's. An empty variant gives the pack as it is.
    pub fn with_variant(&self, variant: &super::variant::Variant) -> (Pack, Vec<Diagnostic>) {
        match &self.dir {
            Some(d) => load(Origin::Dir(d), Some(variant)),
            None => load(Origin::Builtin, Some(variant)),
        }
    }
}

fn usable((p, d): (Pack, Vec<Diagnostic>)) -> Result<Pack, LoadError> {
    if p.lessons.is_empty() {
        Err(LoadError(d))
    } else {
        Ok(p)
    }
}

/// Loads a pack. A directory whose `pack.toml` is broken (or lists no lesson that loads)
/// opens with the lessons found in the directory (`NN-*.md`, sorted) and its `models/`, so a
/// typo in the manifest does not lock a class out; the pack's errors stay in the
/// diagnostics and `manifest_error` says what is wrong. Its id is then empty (progress is
/// recorded under the directory's name, see [`Pack::progress_key`]).
pub(super) fn load(
    origin: Origin,
    variant: Option<&super::variant::Variant>,
) -> (Pack, Vec<Diagnostic>) {
    let (pack, mut diags) = load_manifest(&origin, variant, None);
    let Origin::Dir(root) = &origin else {
        return (pack, diags);
    };
    let manifest = origin.display("pack.toml");
    let broken: Vec<&Diagnostic> = diags
        .iter()
        .filter(|d| !d.warning && d.file == manifest)
        .collect();
    let Some(first) = broken.first().map(|d| d.to_string()) else {
        return (pack, diags);
    };
    let mut pack = pack;
    pack.manifest_error = Some(first.clone());
    if !pack.lessons.is_empty() {
        return (pack, diags);
    }
    let Some(text) = fallback_manifest(root) else {
        return (pack, diags);
    };
    let (mut p2, d2) = load_manifest(&origin, variant, Some(text));
    if p2.lessons.is_empty() && p2.catalog.models.len() <= pack.catalog.models.len() {
        return (pack, diags);
    }
    p2.id = String::new();
    p2.title = root
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    p2.manifest_error = Some(first);
    diags.retain(|d| d.file == manifest);
    diags.extend(d2.into_iter().filter(|d| d.file != manifest));
    (p2, diags)
}

/// A stand-in manifest for a directory whose `pack.toml` is broken: its Markdown lessons
/// (README.md aside), sorted, and `models/` when there is one.
fn fallback_manifest(root: &Path) -> Option<String> {
    let mut names: Vec<String> = std::fs::read_dir(root)
        .ok()?
        .filter_map(|e| e.ok())
        .filter_map(|e| e.file_name().into_string().ok())
        .filter(|n| n.ends_with(".md") && !n.eq_ignore_ascii_case("README.md"))
        .collect();
    names.sort();
    let lessons: Vec<String> = names.iter().map(|n| format!("{n:?}")).collect();
    let models = if root.join("models").is_dir() {
        "models = \"models\"\n"
    } else {
        ""
    };
    Some(format!(
        "format_version = {PACK_FORMAT_VERSION}\nid = \"\"\n{models}lessons = [{}]\n",
        lessons.join(", ")
    ))
}
