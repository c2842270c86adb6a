//! `pack.toml` and the loading of a whole pack (built-in or from a directory), collecting
//! every problem instead of stopping at the first.

use super::directive::{self, Diags, DirectiveEnv, RawFront, DIRECTIVES, FRONT_KEYS};
use super::inline;
use super::scan::{self, Part};
use super::{Block, ChartSpec, Directive, DirectiveKind, Lesson, Pack, Step, BUILTIN};
use crate::catalog::Catalog;
use crate::diag::{Diagnostic, Source};
use serde::Deserialize;
use std::collections::HashMap;
use std::fmt;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// The `format_version` this build reads.
pub const PACK_FORMAT_VERSION: i64 = 1;

const PACK_KEYS: &[&str] = &[
    "format_version",
    "id",
    "version",
    "title",
    "author",
    "description",
    "models",
    "lessons",
    "variants",
];

#[derive(Debug, Deserialize)]
struct RawPack {
    format_version: Option<Spanned<i64>>,
    id: Option<Spanned<String>>,
    version: Option<String>,
    title: Option<String>,
    author: Option<String>,
    description: Option<String>,
    models: Option<Spanned<String>>,
    #[serde(default)]
    lessons: Vec<Spanned<String>>,
    variants: Option<Spanned<super::variant::VariantSpec>>,
}

/// A pack that does not load: every problem found.
#[derive(Debug, Clone)]
pub struct LoadError(pub Vec<Diagnostic>);

impl fmt::Display for LoadError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, d) in self.0.iter().filter(|d| !d.warning).enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "{d}")?;
        }
        Ok(())
    }
}

impl std::error::Error for LoadError {}

pub(super) fn has_errors(d: &[Diagnostic]) -> bool {
    d.iter().any(|d| !d.warning)
}

/// Where the files of a pack come from.
pub(super) enum Origin<'a> {
    Builtin,
    Dir(&'a Path),
}

impl Origin<'_> {
    /// The name used in messages.
    pub(super) fn display(&self, file: &str) -> String {
        match self {
            Origin::Builtin => format!("lessons/{file}"),
            Origin::Dir(d) => d.join(file).display().to_string(),
        }
    }
    fn read(&self, file: &str) -> Result<String, String> {
        match self {
            Origin::Builtin => BUILTIN
                .iter()
                .find(|(n, _)| *n == file)
                .map(|(_, t)| t.to_string())
                .ok_or_else(|| format!("'{file}' is not one of the built-in lesson files")),
            Origin::Dir(d) => crate::files::read_user_file(&inside_pack(d, file)?)
                .map_err(|e| format!("cannot read '{file}': {e}")),
        }
    }
}

/// Resolves `rel` (a path written in `pack.toml`) under the pack directory `root`, refusing a
/// path that leaves the pack: absolute, with `..`, or (after following symlinks) outside
/// `root`. A pack is content from someone else; it may name only its own files.
pub(super) fn inside_pack(root: &Path, rel: &str) -> Result<PathBuf, String> {
    use std::path::Component;
    let p = Path::new(rel);
    if p.is_absolute()
        || p.components()
            .any(|c| !matches!(c, Component::Normal(_) | Component::CurDir))
    {
        return Err(format!(
            "'{rel}' is outside the pack: name a file inside the pack directory, without '/' at the start or '..'"
        ));
    }
    let full = root.join(p);
    if let (Ok(r), Ok(f)) = (root.canonicalize(), full.canonicalize()) {
        if !f.starts_with(&r) {
            return Err(format!(
                "'{rel}' leads outside the pack (a symbolic link to '{}'): keep a pack's files inside it",
                f.display()
            ));
        }
    }
    Ok(full)
}

fn empty_pack(catalog: Catalog, dir: Option<PathBuf>) -> Pack {
    Pack {
        format_version: PACK_FORMAT_VERSION,
        id: String::new(),
        version: String::new(),
        title: String::new(),
        author: String::new(),
        description: String::new(),
        lessons: Vec::new(),
        catalog,
        dir,
        variants: None,
        manifest_error: None,
        unloaded: Vec::new(),
    }
}

pub(super) fn load_manifest(
    origin: &Origin,
    variant: Option<&super::variant::Variant>,
    manifest_text: Option<String>,
) -> (Pack, Vec<Diagnostic>) {
    let mut out: Vec<Diagnostic> = Vec::new();
    let dir = match &origin {
        Origin::Builtin => None,
        Origin::Dir(d) => Some(d.to_path_buf()),
    };
    let mut catalog = match Catalog::builtin() {
        Ok(c) => c,
        Err(e) => {
            out.extend(e.0);
            Catalog::default()
        }
    };
    let manifest = origin.display("pack.toml");
    let text = match manifest_text.map_or_else(|| origin.read("pack.toml"), Ok) {
        Ok(t) => t,
        Err(e) => {
            out.push(Diagnostic {
                file: manifest,
                line: 1,
                col: 1,
                message: format!("{e} (a pack is a directory with a pack.toml)"),
                warning: false,
            });
            return (empty_pack(catalog, dir), out);
        }
    };
    let mut d = Diags {
        src: Source {
            file: &manifest,
            text: &text,
        },
        out: &mut out,
    };
    let Some(raw) = directive::toml_piece::<RawPack>(&text, 0, PACK_KEYS, "pack.toml", &mut d)
    else {
        return (empty_pack(catalog, dir), out);
    };
    match &raw.format_version {
        None => d.error(0, format!("pack.toml needs `format_version = {PACK_FORMAT_VERSION}`")),
        Some(v) if *v.get_ref() != PACK_FORMAT_VERSION => d.error(
            v.span().start,
            format!("unsupported format_version {}: this build of suspension-lab reads format_version {PACK_FORMAT_VERSION}", v.get_ref()),
        ),
        _ => {}
    }
    if raw.id.is_none() {
        d.error(0, "pack.toml needs an `id`");
    }
    if raw.lessons.is_empty() {
        d.error(
            0,
            "pack.toml lists no lessons: add `lessons = [\"01-intro.md\", ...]`",
        );
    }
    // the pack's own models; those that do not load (file stem, first error's place) are
    // the root cause of the lessons' "unknown model" errors, reported once
    let mut broken_models: Vec<(String, String)> = Vec::new();
    if let Origin::Dir(root) = &origin {
        let (mdir, off) = match &raw.models {
            Some(m) => match inside_pack(root, m.get_ref()) {
                Ok(p) => (Some(p), Some(m.span().start)),
                Err(e) => {
                    d.error(m.span().start, format!("models: {e}"));
                    (None, None)
                }
            },
            None => match inside_pack(root, "models") {
                Ok(p) => (Some(p).filter(|p| p.is_dir()), None),
                Err(e) => {
                    d.error(0, format!("models: {e}"));
                    (None, None)
                }
            },
        };
        if let Some(mdir) = mdir {
            if !mdir.is_dir() {
                d.error(
                    off.unwrap_or(0),
                    format!("the models directory '{}' does not exist", mdir.display()),
                );
            } else {
                for e in catalog.add_dir(&mdir) {
                    if let Some(first) = e.0.iter().find(|x| !x.warning) {
                        let stem = Path::new(&first.file)
                            .file_stem()
                            .map(|s| s.to_string_lossy().into_owned())
                            .unwrap_or_default();
                        broken_models
                            .push((stem, format!("{}:{}:{}", first.file, first.line, first.col)));
                    }
                    d.out.extend(e.0);
                }
            }
        }
    } else {
        if let Some(m) = &raw.models {
            d.error(
                m.span().start,
                "the built-in pack cannot have a models directory",
            );
        }
        // the built-in pack's own models (lessons/models/, compiled in)
        for (file, text) in super::BUILTIN_MODELS {
            match crate::model::Model::parse(text, &format!("lessons/{file}")) {
                Ok(m) => catalog.insert(std::sync::Arc::new(m)),
                Err(e) => d.out.extend(e.0),
            }
        }
    }
    // per-student variants: validated against the models, then applied before the lessons
    // are read (so everything computed from the models is the variant's)
    let variants = raw.variants.as_ref().map(|v| {
        for problem in v.get_ref().problems(&catalog) {
            d.error(v.span().start, problem);
        }
        if let Some((at, problem)) = super::variant::cap_problem(v.get_ref()) {
            d.error(at, problem);
        }
        v.get_ref().clone()
    });
    if let Some(v) = variant {
        super::variant::VariantSpec::apply(v, &mut catalog);
    }
    // lessons
    let mut lessons = Vec::new();
    let mut unloaded: Vec<super::Unloaded> = Vec::new();
    let mut files_seen: HashMap<String, usize> = HashMap::new();
    let mut ids_seen: HashMap<String, String> = HashMap::new();
    for f in &raw.lessons {
        let name = f.get_ref();
        let off = f.span().start;
        if files_seen.insert(name.clone(), off).is_some() {
            d.error(off, format!("lesson file '{name}' is listed twice"));
            continue;
        }
        if let Origin::Dir(root) = &origin {
            if let Err(e) = inside_pack(root, name) {
                d.error(off, format!("lesson {e}"));
                continue;
            }
        }
        let ltext = match origin.read(name) {
            Ok(t) => t,
            Err(e) => {
                let msg = format!("lesson '{name}' is listed but its file is missing: {e}");
                unloaded.push(super::Unloaded {
                    file: name.clone(),
                    error: msg.clone(),
                });
                d.error(off, msg);
                continue;
            }
        };
        let lfile = origin.display(name);
        let mut ld: Vec<Diagnostic> = Vec::new();
        let lesson = parse_lesson(&ltext, name, &lfile, &catalog, &mut ld);
        for diag in &mut ld {
            super::diagnose::explain_percent(diag, &ltext);
        }
        super::diagnose::root_cause_once(&mut ld, &broken_models);
        let first_error = ld
            .iter()
            .find(|x| !x.warning)
            .map(|x| format!("line {}:{}: {}", x.line, x.col, x.message));
        d.out.extend(ld);
        if lesson.is_none() {
            unloaded.push(super::Unloaded {
                file: name.clone(),
                error: first_error.unwrap_or_else(|| "it does not load".into()),
            });
        }
        if let Some((lesson, id_off)) = lesson {
            if let Some(other) = ids_seen.get(&lesson.id) {
                let (line, col) = Source {
                    file: &lfile,
                    text: &ltext,
                }
                .line_col(id_off);
                d.out.push(Diagnostic {
                    file: lfile.clone(),
                    line,
                    col,
                    message: format!(
                        "duplicate lesson id '{}': '{other}' has it too (progress is stored by id)",
                        lesson.id
                    ),
                    warning: false,
                });
                continue;
            }
            ids_seen.insert(lesson.id.clone(), name.clone());
            lessons.push(lesson);
        }
    }
    // Markdown files in the directory that the manifest does not list
    if let Origin::Dir(root) = &origin {
        if let Ok(rd) = std::fs::read_dir(root) {
            let mut extra: Vec<String> = rd
                .filter_map(|e| e.ok())
                .filter_map(|e| e.file_name().into_string().ok())
                .filter(|n| {
                    n.ends_with(".md")
                        && !files_seen.contains_key(n)
                        && !n.eq_ignore_ascii_case("README.md")
                })
                .collect();
            extra.sort();
            for n in extra {
                d.warn(0, format!("'{n}' is in the pack directory but not in `lessons`, so students never see it"));
            }
        }
    }
    let pack = Pack {
        format_version: raw
            .format_version
            .map_or(PACK_FORMAT_VERSION, |v| v.into_inner()),
        id: raw.id.map(|i| i.into_inner()).unwrap_or_default(),
        version: raw.version.unwrap_or_else(|| match &origin {
            Origin::Builtin => env!("CARGO_PKG_VERSION").to_string(),
            Origin::Dir(_) => String::new(),
        }),
        title: raw.title.unwrap_or_default(),
        author: raw.author.unwrap_or_default(),
        description: raw.description.unwrap_or_default(),
        lessons,
        catalog,
        dir,
        variants,
        manifest_error: None,
        unloaded,
    };
    (pack, out)
}

/// The experiment a directive runs, which computed values in the prose near it use.
fn spec_of(kind: &DirectiveKind) -> Option<&ChartSpec> {
    match kind {
        DirectiveKind::Chart(s) | DirectiveKind::Modes(s) | DirectiveKind::Compare(s) => Some(s),
        DirectiveKind::Question(q) => Some(&q.context),
        DirectiveKind::Equations(_) | DirectiveKind::Matrix(_) => None,
    }
}

/// Parses one lesson file; returns the lesson and the byte offset of its id (for messages).
fn parse_lesson(
    text: &str,
    name: &str,
    file: &str,
    catalog: &Catalog,
    out: &mut Vec<Diagnostic>,
) -> Option<(Lesson, usize)> {
    let mut d = Diags {
        src: Source { file, text },
        out,
    };
    let scanned = scan::scan(text, &|n| DIRECTIVES.contains(&n));
    for e in scanned.errors.iter().chain(&scan::nesting_error(text)) {
        d.error(e.offset, e.message.clone());
    }
    let (front_text, front_off) = scanned.front?;
    let front: RawFront = directive::toml_piece(
        front_text,
        front_off,
        FRONT_KEYS,
        "the front matter",
        &mut d,
    )?;
    let Some(id) = front.id else {
        d.error(
            front_off,
            format!("the front matter of '{name}' needs an `id` (progress is stored by it)"),
        );
        return None;
    };
    let id_off = front_off + id.span().start;
    let title = front
        .title
        .as_ref()
        .map(|t| t.get_ref().clone())
        .unwrap_or_else(|| {
            d.error(
                front_off,
                format!("the front matter of '{name}' needs a `title`"),
            );
            String::new()
        });
    let default_model = match &front.model {
        Some(m) => match catalog.get(m.get_ref()) {
            Some(x) => Some(x),
            None => {
                d.error(
                    front_off + m.span().start,
                    directive::unknown_model_message(m.get_ref(), catalog),
                );
                None
            }
        },
        None => None,
    };
    let env = DirectiveEnv {
        catalog,
        default_model,
    };
    let mut steps = Vec::new();
    let mut question_ids: HashMap<String, usize> = HashMap::new();
    for parts in &scanned.steps {
        // First the directives (in order), then the prose, whose computed values
        // (`{{ ... }}`, see `inline`) use the nearest directive's experiment.
        let mut items: Vec<Result<Block, (&str, usize)>> = Vec::new();
        for p in parts {
            match p {
                Part::Text(t) => {
                    let off = (t.as_ptr() as usize).saturating_sub(text.as_ptr() as usize);
                    items.push(Err((t, off)));
                }
                Part::Fence {
                    name: dname,
                    body,
                    body_offset,
                    offset,
                    ..
                } => {
                    let kind = directive::parse_directive(
                        dname,
                        body,
                        *body_offset,
                        *offset,
                        &env,
                        &mut d,
                    );
                    if let Some(DirectiveKind::Question(q)) = &kind {
                        let qoff = directive::key_offset(body, *body_offset, "id");
                        if let Some(first) = question_ids.insert(q.id.clone(), qoff) {
                            let line = d.src.line_col(first).0;
                            d.error(qoff, format!("duplicate question id '{}' in lesson '{}' (first on line {line})", q.id, id.get_ref()));
                            continue;
                        }
                    }
                    if let Some(kind) = kind {
                        let line = d.src.line_col(*offset).0;
                        items.push(Ok(Block::Directive(Directive { line, kind })));
                    }
                }
            }
        }
        let specs: Vec<Option<&ChartSpec>> = items
            .iter()
            .map(|i| match i {
                Ok(Block::Directive(dir)) => spec_of(&dir.kind),
                _ => None,
            })
            .collect();
        let fallback = env.default_model.clone().map(ChartSpec::of_model);
        let mut blocks: Vec<Block> = Vec::new();
        let mut numbers = Vec::new();
        let mut md = String::new();
        let flush = |md: &mut String, blocks: &mut Vec<Block>| {
            if !md.trim().is_empty() {
                blocks.push(Block::Markdown(std::mem::take(md)));
            }
            md.clear();
        };
        for (i, item) in items.iter().enumerate() {
            match item {
                Err((t, off)) => {
                    let spec = specs[..i]
                        .iter()
                        .rev()
                        .chain(specs[i..].iter())
                        .find_map(|s| *s)
                        .or(fallback.as_ref());
                    md.push_str(&inline::expand(t, *off, spec, &mut d, &mut numbers));
                }
                Ok(b) => {
                    flush(&mut md, &mut blocks);
                    blocks.push(b.clone());
                }
            }
        }
        flush(&mut md, &mut blocks);
        let title = blocks.iter().find_map(|b| match b {
            Block::Markdown(m) => scan::first_heading(m),
            _ => None,
        });
        if blocks.is_empty() {
            continue;
        }
        steps.push(Step {
            title,
            blocks,
            numbers,
        });
    }
    if steps.is_empty() {
        d.error(
            front_off,
            format!("lesson '{name}' has no content after its front matter"),
        );
    }
    Some((
        Lesson {
            id: id.into_inner(),
            title,
            model: front.model.map(|m| m.into_inner()),
            objectives: front.objectives,
            minutes: front.minutes.map(|m| m.into_inner()),
            file: name.to_string(),
            steps,
        },
        id_off,
    ))
}
