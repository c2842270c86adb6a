use super::*;
use std::path::Path;

/// The lesson of a new pack (a chart with sliders, a question, a computed value).
const LESSON: &str = include_str!("scaffold/lesson.md");
/// Its model: the example pack's one-DOF model.
const MODEL: &str = include_str!("../../examples/pack/models/one-dof.toml");

/// A pack id from a directory name: lower case, `-` between words.
fn slug(name: &str) -> String {
    let mut s = String::new();
    for c in name.chars() {
        if c.is_ascii_alphanumeric() {
            s.push(c.to_ascii_lowercase());
        } else if !s.ends_with('-') && !s.is_empty() {
            s.push('-');
        }
    }
    let s = s.trim_end_matches('-').to_string();
    if s.is_empty() {
        "my-pack".into()
    } else {
        s
    }
}

/// `pack new DIR`: writes pack.toml, one lesson (a chart, a question) and a model into a new
/// (or empty) directory, then checks it.
pub(super) fn run_new(dir: &Path, out: &mut dyn Write, err: &mut dyn Write) -> Result<(), Failure> {
    if dir.exists() {
        let empty = std::fs::read_dir(dir)
            .map(|mut d| d.next().is_none())
            .unwrap_or(false);
        if !empty {
            return fail(format!(
                "{} exists and is not empty; give a new directory",
                dir.display()
            ));
        }
    }
    let name = dir
        .canonicalize()
        .ok()
        .or_else(|| Some(dir.to_path_buf()))
        .and_then(|d| d.file_name().map(|n| n.to_string_lossy().into_owned()))
        .unwrap_or_default();
    let id = slug(&name);
    let manifest = format!(
        "format_version = 1\n\
         # The pack's id names its progress records: keep it when you edit the pack.\n\
         id = \"{id}\"\n\
         # Change the version when a change should start students' records afresh.\n\
         version = \"1\"\n\
         title = \"{id}\"\n\
         author = \"\"\n\
         description = \"\"\"\\\nA new pack: one lesson on the pack's own model (models/one-dof.toml).\"\"\"\n\
         models = \"models\"\n\
         lessons = [\n  \"01-first-lesson.md\",\n]\n\
         \n\
         # Per-student variants (see docs/instructors.md): uncomment to give every student\n\
         # their own mass.\n\
         # [variants]\n\
         # salt = \"change-me-each-term\"\n\
         # parameters = [{{ name = \"m\", min = 250, max = 350, step = 10 }}]\n"
    );
    let write = |rel: &str, text: &str| -> Result<(), Failure> {
        let p = dir.join(rel);
        if let Some(parent) = p.parent() {
            std::fs::create_dir_all(parent)
                .map_err(|e| format!("cannot create {}: {e}", parent.display()))?;
        }
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&p)
            .map_err(|e| format!("cannot create {}: {e}", p.display()))?;
        f.write_all(text.as_bytes())
            .map_err(|e| format!("cannot write {}: {e}", p.display()).into())
    };
    write("pack.toml", &manifest)?;
    write("01-first-lesson.md", LESSON)?;
    write("models/one-dof.toml", MODEL)?;
    let report = crate::lesson::check_dir(dir);
    for d in &report.diagnostics {
        let _ = writeln!(err, "{d}");
    }
    if report.exit_code() != 0 {
        return fail(format!(
            "the new pack does not pass check ({}): a bug, please report",
            report.summary()
        ));
    }
    w(
        out,
        &format!(
            "created the pack '{id}' in {} (pack.toml, 01-first-lesson.md, models/one-dof.toml)\ncheck: {}\nopen it: suspension-lab --pack {}\n",
            dir.display(),
            report.summary(),
            dir.display()
        ),
    )
}
