//! A student's progress: by lesson id and question id (never by index, so reordering or
//! extending a pack is safe), stored as JSON and written atomically (temporary file in the
//! same directory, fsync, rename), so a crash or a killed SSH session never leaves a half
//! written file. A file that does not parse is reported and kept as `<file>.bak`.
//!
//! Where: `--progress FILE`, else `$SUSPENSION_LAB_PROGRESS`, else the platform data
//! directory: `$XDG_DATA_HOME/suspension-lab/progress.json` (or
//! `~/.local/share/suspension-lab/progress.json`), `~/Library/Application
//! Support/suspension-lab/progress.json` on macOS, `%APPDATA%\suspension-lab\progress.json`
//! on Windows.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The `format_version` of progress files written by this build.
pub const PROGRESS_FORMAT_VERSION: u32 = 1;

/// Everything one student has done, by lesson id.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Progress {
    pub format_version: u32,
    #[serde(default)]
    pub lessons: BTreeMap<String, LessonProgress>,
}

impl Default for Progress {
    fn default() -> Self {
        Progress {
            format_version: PROGRESS_FORMAT_VERSION,
            lessons: BTreeMap::new(),
        }
    }
}

/// One lesson.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LessonProgress {
    /// The step the student is on (0-based; clamp it to the lesson's steps when showing).
    #[serde(default)]
    pub step: usize,
    #[serde(default)]
    pub completed: bool,
    /// By question id.
    #[serde(default)]
    pub questions: BTreeMap<String, QuestionProgress>,
}

/// One question.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct QuestionProgress {
    #[serde(default)]
    pub attempts: u32,
    #[serde(default)]
    pub correct: bool,
    #[serde(default)]
    pub hints_used: u32,
    /// When it was first answered correctly (or given up), UTC, RFC 3339.
    #[serde(default)]
    pub answered_at: Option<String>,
}

impl Progress {
    /// The progress of a lesson, created when missing.
    pub fn lesson_mut(&mut self, lesson: &str) -> &mut LessonProgress {
        self.lessons.entry(lesson.to_string()).or_default()
    }

    /// The progress of a question, created when missing.
    pub fn question_mut(&mut self, lesson: &str, question: &str) -> &mut QuestionProgress {
        self.lesson_mut(lesson)
            .questions
            .entry(question.to_string())
            .or_default()
    }

    /// Records one attempt; a correct one sets `correct` and `answered_at` (once).
    pub fn record_attempt(&mut self, lesson: &str, question: &str, correct: bool) {
        let q = self.question_mut(lesson, question);
        q.attempts += 1;
        if correct && !q.correct {
            q.correct = true;
            q.answered_at = Some(now_rfc3339());
        }
    }

    /// Records that the student revealed one more hint.
    pub fn record_hint(&mut self, lesson: &str, question: &str) {
        self.question_mut(lesson, question).hints_used += 1;
    }

    /// Moves the student to a step.
    pub fn set_step(&mut self, lesson: &str, step: usize) {
        self.lesson_mut(lesson).step = step;
    }

    /// Marks a lesson done.
    pub fn complete(&mut self, lesson: &str) {
        self.lesson_mut(lesson).completed = true;
    }

    /// Forgets one lesson, or everything with `None`. Returns whether anything was removed.
    pub fn reset(&mut self, lesson: Option<&str>) -> bool {
        match lesson {
            Some(id) => self.lessons.remove(id).is_some(),
            None => {
                let any = !self.lessons.is_empty();
                self.lessons.clear();
                any
            }
        }
    }
}

/// A progress file: where it is, and how to read and write it safely.
#[derive(Debug, Clone)]
pub struct ProgressStore {
    pub path: PathBuf,
}

/// What loading found.
#[derive(Debug, Clone)]
pub struct Loaded {
    pub progress: Progress,
    /// Something the student should be told (e.g. "the file was corrupt and was moved to
    /// progress.json.bak; starting afresh").
    pub warning: Option<String>,
}

impl ProgressStore {
    /// The store at `--progress FILE`, else `$SUSPENSION_LAB_PROGRESS`, else the platform data
    /// directory. `None` when no home directory is known.
    pub fn locate(flag: Option<&Path>) -> Option<ProgressStore> {
        let env = std::env::var_os("SUSPENSION_LAB_PROGRESS")
            .filter(|v| !v.is_empty())
            .map(PathBuf::from);
        flag.map(Path::to_path_buf)
            .or(env)
            .or_else(default_path)
            .map(|path| ProgressStore { path })
    }

    /// Reads the file. A missing file is empty progress; a file that does not parse (e.g.
    /// truncated) is renamed to `.bak` and reported in `warning`; only an I/O error on an
    /// existing file is an error.
    pub fn load(&self) -> Result<Loaded, String> {
        let text = match crate::files::read_user_file(&self.path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Ok(Loaded {
                    progress: Progress::default(),
                    warning: None,
                })
            }
            Err(e) => {
                return Err(format!(
                    "cannot read the progress file {}: {e}",
                    self.path.display()
                ))
            }
        };
        let problem = match serde_json::from_str::<Progress>(&text) {
            Ok(p) if p.format_version == PROGRESS_FORMAT_VERSION => {
                return Ok(Loaded {
                    progress: p,
                    warning: None,
                })
            }
            Ok(p) => format!(
                "it has format_version {}, this build reads {PROGRESS_FORMAT_VERSION}",
                p.format_version
            ),
            Err(e) => format!("it is not valid progress JSON ({e})"),
        };
        let bak = self.backup_path();
        let moved = std::fs::rename(&self.path, &bak);
        let warning = match moved {
            Ok(()) => format!("the progress file {} could not be used: {problem}; it was kept as {} and progress starts afresh", self.path.display(), bak.display()),
            Err(e) => format!("the progress file {} could not be used: {problem}; moving it to {} failed ({e}), so it is left alone and progress starts afresh", self.path.display(), bak.display()),
        };
        Ok(Loaded {
            progress: Progress::default(),
            warning: Some(warning),
        })
    }

    /// `<file>.bak`.
    pub fn backup_path(&self) -> PathBuf {
        let mut s = self.path.clone().into_os_string();
        s.push(".bak");
        PathBuf::from(s)
    }

    /// Writes atomically: a temporary file in the same directory, fsync, rename over the old
    /// file (then fsync the directory where the platform allows it). A crash at any moment
    /// leaves either the old file or the new one.
    pub fn save(&self, p: &Progress) -> Result<(), String> {
        let dir = match self.path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
        let name = self.path.file_name().map_or_else(
            || "progress.json".into(),
            |n| n.to_string_lossy().into_owned(),
        );
        let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
        let json =
            serde_json::to_string_pretty(p).map_err(|e| format!("cannot encode progress: {e}"))?;
        let write = || -> std::io::Result<()> {
            let mut f = std::fs::File::create(&tmp)?;
            f.write_all(json.as_bytes())?;
            f.write_all(b"\n")?;
            f.sync_all()?;
            drop(f);
            std::fs::rename(&tmp, &self.path)?;
            #[cfg(unix)]
            if let Ok(d) = std::fs::File::open(&dir) {
                let _ = d.sync_all();
            }
            Ok(())
        };
        write().map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            format!("cannot save progress to {}: {e}", self.path.display())
        })
    }
}

/// The platform data directory's progress file.
pub fn default_path() -> Option<PathBuf> {
    let var = |k: &str| {
        std::env::var_os(k)
            .filter(|v| !v.is_empty())
            .map(PathBuf::from)
    };
    let base = if cfg!(target_os = "macos") {
        var("HOME").map(|h| h.join("Library").join("Application Support"))
    } else if cfg!(windows) {
        var("APPDATA")
    } else {
        var("XDG_DATA_HOME")
            .filter(|p| p.is_absolute())
            .or_else(|| var("HOME").map(|h| h.join(".local").join("share")))
    };
    base.map(|b| b.join("suspension-lab").join("progress.json"))
}

/// The current time, UTC, as `YYYY-MM-DDTHH:MM:SSZ`.
pub fn now_rfc3339() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    rfc3339(secs)
}

/// Unix seconds as `YYYY-MM-DDTHH:MM:SSZ` (proleptic Gregorian calendar, days-from-civil
/// inverted as in H. Hinnant's `civil_from_days`).
pub fn rfc3339(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

#[cfg(test)]
mod tests {
    #[test]
    fn formats_dates() {
        assert_eq!(super::rfc3339(0), "1970-01-01T00:00:00Z");
        // 2000-03-01 00:00:00 UTC = 951868800 (leap-year boundary)
        assert_eq!(super::rfc3339(951_868_800), "2000-03-01T00:00:00Z");
        assert_eq!(super::rfc3339(1_700_000_000), "2023-11-14T22:13:20Z");
    }
}
