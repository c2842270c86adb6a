//! The local progress file (self-paced work; formative: the classroom server's store is the
//! trusted record). One JSON file holds records by [`Key`]:
//! `{"format_version": 2, "records": [{"student", "pack", "version", "events": [...]}]}`.
//!
//! It never loses work:
//! - reading is read-only, and a file that cannot be used is an error (never emptied);
//! - a write takes an exclusive lock (`<file>.lock`, `flock`), reads the file again, merges
//!   the new events into it event by event, and replaces it atomically (a temporary file
//!   created `0600`, `O_EXCL | O_NOFOLLOW`, fsync, rename), so two labs on one file both keep
//!   their events;
//! - the previous [`BACKUPS`] versions are kept as `<file>.bak.1` (newest) ... `.bak.3`, and
//!   for each of the last [`HOURLY_BACKUP_HOURS`] hours the file as it was before that hour's
//!   first save (`<file>.bak.hour-YYYY-MM-DDTHH`, UTC);
//! - it is written compact and never past what its reader accepts (4 MiB): near the limit
//!   each record's log becomes one checkpoint ([`super::checkpoint`]), and a file too large
//!   even so is not written (an error);
//! - a file that cannot be used is moved aside, never overwritten, as
//!   `<file>.unreadable-<time>` before a write starts a new one; a version-1 file is migrated
//!   (its original kept as `<file>.v1`);
//! - temporary files left by a killed writer are removed (under the lock, every temporary
//!   file is stale).
//!
//! Where: `--progress FILE`, else `$SUSPENSION_LAB_PROGRESS`, else the platform data
//! directory: `$XDG_DATA_HOME/suspension-lab/progress.json` (or
//! `~/.local/share/suspension-lab/progress.json`), `~/Library/Application
//! Support/suspension-lab/progress.json` on macOS, `%APPDATA%\suspension-lab\progress.json`
//! on Windows.

use super::checkpoint::{self, CHECKPOINT_SESSION};
use super::store::{ProgressStore, StoreError};
use super::v1::{self, V1_PACK};
use super::{merge, Event, EventKind, Key, CHECKPOINT_FORMAT_VERSION, PROGRESS_FORMAT_VERSION};
use crate::files::MAX_FILE_BYTES;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

/// How many earlier versions of the file are kept as `<file>.bak.1` ... (the last saves).
pub const BACKUPS: usize = 3;

/// How many hours of hourly backups are kept (`<file>.bak.hour-YYYY-MM-DDTHH`, the file as it
/// was before the first save of that hour, UTC): a day.
pub const HOURLY_BACKUP_HOURS: u64 = 24;

/// A file whose text would reach this size (3 MiB, three quarters of the 4 MiB its reader
/// accepts) is compacted: each record's log into one checkpoint.
pub const COMPACT_ABOVE: usize = 3 * 1024 * 1024;

/// The largest file a write reads back to compact it when it is past the reader's 4 MiB (an
/// earlier build's pretty-printed log): 32 MiB.
const RECOVER_BYTES: u64 = 32 * 1024 * 1024;

/// How long a write waits for another writer's lock.
const LOCK_WAIT: std::time::Duration = std::time::Duration::from_secs(10);

/// The local progress file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FileStore {
    pub path: PathBuf,
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileV2 {
    format_version: u32,
    #[serde(default)]
    records: Vec<Record>,
}

/// One key's log as the file stores it.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Record {
    student: String,
    pack: String,
    version: String,
    #[serde(default)]
    events: Vec<Event>,
}

impl Record {
    fn key(&self) -> Key {
        Key::new(&self.student, &self.pack, &self.version)
    }

    fn has_checkpoint(&self) -> bool {
        self.events
            .iter()
            .any(|e| matches!(e.kind, EventKind::Checkpoint { .. }))
    }
}

/// [`FileV2`] as written (borrowing the records).
#[derive(Serialize)]
struct FileRef<'a> {
    format_version: u32,
    records: &'a [Record],
}

/// What the file holds.
struct Contents {
    records: Vec<Record>,
    /// It was a version-1 file (migrated in memory).
    from_v1: bool,
}

impl FileStore {
    pub fn new(path: impl Into<PathBuf>) -> FileStore {
        FileStore { path: path.into() }
    }

    /// The store at `--progress FILE`, else `$SUSPENSION_LAB_PROGRESS`, else the platform data
    /// directory. `None` when no home directory is known.
    pub fn locate(flag: Option<&Path>) -> Option<FileStore> {
        let env = std::env::var_os("SUSPENSION_LAB_PROGRESS")
            .filter(|v| !v.is_empty())
            .map(PathBuf::from);
        flag.map(Path::to_path_buf)
            .or(env)
            .or_else(default_path)
            .map(FileStore::new)
    }

    fn what(&self) -> String {
        format!("the progress file {}", self.path.display())
    }

    fn sibling(&self, suffix: &str) -> PathBuf {
        let mut s = self.path.clone().into_os_string();
        s.push(suffix);
        PathBuf::from(s)
    }

    /// `<file>.bak.N` (1: the newest).
    pub fn backup_path(&self, n: usize) -> PathBuf {
        self.sibling(&format!(".bak.{n}"))
    }

    fn dir(&self) -> PathBuf {
        match self.path.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        }
    }

    fn file_name(&self) -> String {
        self.path.file_name().map_or_else(
            || "progress.json".into(),
            |n| n.to_string_lossy().into_owned(),
        )
    }

    /// Reads the file without changing anything. `None`: there is no file.
    fn read(&self) -> Result<Option<Contents>, StoreError> {
        self.read_up_to(MAX_FILE_BYTES)
    }

    /// [`FileStore::read`] of a file of at most `limit` bytes.
    fn read_up_to(&self, limit: u64) -> Result<Option<Contents>, StoreError> {
        let text = match crate::files::read_limited(&self.path, limit) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) if e.kind() == std::io::ErrorKind::InvalidData => {
                return Err(StoreError::Corrupt {
                    what: self.what(),
                    detail: e.to_string(),
                })
            }
            Err(e) => {
                return Err(StoreError::Io {
                    what: format!("cannot read {}", self.what()),
                    source: e,
                })
            }
        };
        let corrupt = |detail: String| StoreError::Corrupt {
            what: self.what(),
            detail,
        };
        let value: serde_json::Value =
            serde_json::from_str(&text).map_err(|e| corrupt(format!("not JSON ({e})")))?;
        let version = value
            .get("format_version")
            .and_then(serde_json::Value::as_u64)
            .ok_or_else(|| corrupt("no `format_version` number".into()))?;
        match version {
            1 => {
                let base = self.mtime();
                let events = v1::migrate(&text, &base)
                    .map_err(|e| corrupt(format!("a version-1 file that does not parse ({e})")))?;
                Ok(Some(Contents {
                    records: vec![Record {
                        student: String::new(),
                        pack: V1_PACK.into(),
                        version: "1".into(),
                        events,
                    }],
                    from_v1: true,
                }))
            }
            2 | 3 => {
                let f: FileV2 =
                    serde_json::from_value(value).map_err(|e| corrupt(e.to_string()))?;
                Ok(Some(Contents {
                    records: f.records,
                    from_v1: false,
                }))
            }
            found => Err(StoreError::Version {
                what: self.what(),
                found,
                supported: CHECKPOINT_FORMAT_VERSION,
            }),
        }
    }

    fn mtime(&self) -> String {
        std::fs::metadata(&self.path)
            .and_then(|m| m.modified())
            .ok()
            .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
            .map_or_else(
                || super::rfc3339_ms(0, 0),
                |d| super::rfc3339_ms(d.as_secs(), d.subsec_millis()),
            )
    }

    /// Every record in the file, read-only: (key, log).
    pub fn records(&self) -> Result<Vec<(Key, Vec<Event>)>, StoreError> {
        Ok(self
            .read()?
            .map(|c| c.records)
            .unwrap_or_default()
            .into_iter()
            .map(|r| (r.key(), r.events))
            .collect())
    }

    /// Checks that the file can be used (missing is fine), without changing it.
    pub fn verify(&self) -> Result<(), StoreError> {
        self.read().map(|_| ())
    }

    /// Runs `change` on the records under the lock and writes the result.
    fn update(&self, change: impl FnOnce(&mut Vec<Record>)) -> Result<(), StoreError> {
        let dir = self.dir();
        create_private_dir(&dir).map_err(|e| StoreError::Io {
            what: format!("cannot create {}", dir.display()),
            source: e,
        })?;
        let _lock = self.lock()?;
        self.remove_stale_temp_files(&dir);
        let (mut records, from_v1) = match self.read() {
            Ok(Some(c)) => (c.records, c.from_v1),
            Ok(None) => (Vec::new(), false),
            Err(StoreError::Corrupt { .. }) => {
                // a file past the reader's limit (earlier builds wrote it pretty-printed, 1.8
                // times its compact size) is read with a larger bound and written back
                // compacted below; the original is kept aside either way
                let recovered = match self.read_up_to(RECOVER_BYTES) {
                    Ok(Some(c)) if !c.from_v1 => c.records,
                    _ => Vec::new(),
                };
                self.move_aside()?;
                (recovered, false)
            }
            Err(e) => return Err(e),
        };
        if from_v1 {
            // keep the original next to the migrated file (once)
            let kept = self.sibling(".v1");
            if !kept.exists() {
                std::fs::copy(&self.path, &kept).map_err(|e| StoreError::Io {
                    what: format!("cannot keep the version-1 file as {}", kept.display()),
                    source: e,
                })?;
            }
        }
        change(&mut records);
        let json = encode(records, &self.what())?;
        self.replace(&dir, json.as_bytes())
    }

    /// Moves an unusable file aside as `<file>.unreadable-<time>` (a new name, never an
    /// existing one).
    fn move_aside(&self) -> Result<PathBuf, StoreError> {
        let stamp = super::now_rfc3339().replace(':', "");
        for n in 0..1000 {
            let to = if n == 0 {
                self.sibling(&format!(".unreadable-{stamp}"))
            } else {
                self.sibling(&format!(".unreadable-{stamp}-{n}"))
            };
            if to.symlink_metadata().is_ok() {
                continue;
            }
            return match std::fs::hard_link(&self.path, &to)
                .and_then(|()| std::fs::remove_file(&self.path))
            {
                Ok(()) => Ok(to),
                Err(_) => std::fs::rename(&self.path, &to)
                    .map(|()| to.clone())
                    .map_err(|e| StoreError::Io {
                        what: format!(
                            "cannot keep the unusable {} as {}",
                            self.what(),
                            to.display()
                        ),
                        source: e,
                    }),
            };
        }
        Err(StoreError::Backend(format!(
            "cannot find a free name to keep the unusable {}",
            self.what()
        )))
    }

    /// The exclusive lock of the file (`<file>.lock`, `flock`), waiting up to [`LOCK_WAIT`].
    fn lock(&self) -> Result<std::fs::File, StoreError> {
        let path = self.sibling(".lock");
        let mut opts = std::fs::OpenOptions::new();
        opts.read(true).write(true).create(true).truncate(false);
        #[cfg(unix)]
        {
            use std::os::unix::fs::OpenOptionsExt;
            opts.mode(0o600)
                .custom_flags(libc::O_NOFOLLOW | libc::O_CLOEXEC);
        }
        let f = opts.open(&path).map_err(|e| StoreError::Io {
            what: format!("cannot open the lock {}", path.display()),
            source: e,
        })?;
        #[cfg(unix)]
        {
            use std::os::unix::io::AsRawFd;
            let start = std::time::Instant::now();
            loop {
                // SAFETY: flock on a file descriptor this function owns.
                #[allow(unsafe_code)]
                let r = unsafe { libc::flock(f.as_raw_fd(), libc::LOCK_EX | libc::LOCK_NB) };
                if r == 0 {
                    break;
                }
                let err = std::io::Error::last_os_error();
                if err.raw_os_error() != Some(libc::EWOULDBLOCK) {
                    return Err(StoreError::Io {
                        what: format!("cannot lock {}", path.display()),
                        source: err,
                    });
                }
                if start.elapsed() > LOCK_WAIT {
                    return Err(StoreError::Locked { what: self.what() });
                }
                std::thread::sleep(std::time::Duration::from_millis(20));
            }
        }
        Ok(f)
    }

    fn temp_prefix(&self) -> String {
        format!(".{}.tmp-", self.file_name())
    }

    /// Under the lock no writer is between creating and renaming its temporary file, so
    /// every one left is stale.
    fn remove_stale_temp_files(&self, dir: &Path) {
        let prefix = self.temp_prefix();
        if let Ok(entries) = std::fs::read_dir(dir) {
            for e in entries.flatten() {
                if e.file_name().to_string_lossy().starts_with(&prefix) {
                    let _ = std::fs::remove_file(e.path());
                }
            }
        }
    }

    /// Writes `bytes` atomically: a new temporary file (`0600`, exclusive, no-follow), fsync,
    /// the backups rotated, rename over the file, fsync of the directory.
    fn replace(&self, dir: &Path, bytes: &[u8]) -> Result<(), StoreError> {
        let tmp = dir.join(format!(
            "{}{}-{}",
            self.temp_prefix(),
            std::process::id(),
            super::new_session_id()
        ));
        let write = || -> std::io::Result<()> {
            let mut opts = std::fs::OpenOptions::new();
            opts.write(true).create_new(true);
            #[cfg(unix)]
            {
                use std::os::unix::fs::OpenOptionsExt;
                opts.mode(0o600)
                    .custom_flags(libc::O_NOFOLLOW | libc::O_CLOEXEC);
            }
            let mut f = opts.open(&tmp)?;
            f.write_all(bytes)?;
            f.write_all(b"\n")?;
            f.sync_all()?;
            drop(f);
            self.rotate_backups();
            self.keep_hourly_backup(unix_now());
            std::fs::rename(&tmp, &self.path)?;
            #[cfg(unix)]
            if let Ok(d) = std::fs::File::open(dir) {
                let _ = d.sync_all();
            }
            Ok(())
        };
        write().map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            StoreError::Io {
                what: format!("cannot save {}", self.what()),
                source: e,
            }
        })
    }

    /// `<file>.bak.hour-YYYY-MM-DDTHH` for the hour (UTC) of `now` (Unix seconds).
    pub fn hourly_backup_path(&self, now: u64) -> PathBuf {
        let stamp = super::rfc3339(now);
        self.sibling(&format!(".bak.hour-{}", &stamp[..13]))
    }

    /// Before the first save of an hour, keeps the file as it is as that hour's backup (a hard
    /// link), and removes the hourly backups older than [`HOURLY_BACKUP_HOURS`]: with the last
    /// [`BACKUPS`] saves, a day of hours to go back to, however often the lab saves.
    fn keep_hourly_backup(&self, now: u64) {
        if std::fs::symlink_metadata(&self.path).map_or(true, |m| !m.is_file()) {
            return;
        }
        let this = self.hourly_backup_path(now);
        if this.symlink_metadata().is_err() && std::fs::hard_link(&self.path, &this).is_err() {
            let _ = std::fs::copy(&self.path, &this);
        }
        // `<file>.bak.hour-` and the hour: names of one length sort by time
        let prefix = format!("{}.bak.hour-", self.file_name());
        let oldest = format!(
            "{prefix}{}",
            &super::rfc3339(now.saturating_sub((HOURLY_BACKUP_HOURS - 1) * 3600))[..13]
        );
        if let Ok(entries) = std::fs::read_dir(self.dir()) {
            for e in entries.flatten() {
                let name = e.file_name().to_string_lossy().into_owned();
                if name.starts_with(&prefix) && name.len() == oldest.len() && name < oldest {
                    let _ = std::fs::remove_file(e.path());
                }
            }
        }
    }

    /// `.bak.2` → `.bak.3`, `.bak.1` → `.bak.2`, the file → `.bak.1` (a hard link, so the
    /// file itself stays in place until the rename replaces it).
    fn rotate_backups(&self) {
        if std::fs::symlink_metadata(&self.path).map_or(true, |m| !m.is_file()) {
            return;
        }
        for n in (1..BACKUPS).rev() {
            let from = self.backup_path(n);
            if from.exists() {
                let _ = std::fs::rename(&from, self.backup_path(n + 1));
            }
        }
        let first = self.backup_path(1);
        let _ = std::fs::remove_file(&first);
        if std::fs::hard_link(&self.path, &first).is_err() {
            let _ = std::fs::copy(&self.path, &first);
        }
    }
}

/// The file's text for `records`, compact (one line; pretty-printing nearly doubles it), never
/// more than its reader accepts: past [`COMPACT_ABOVE`] every record's log becomes one
/// checkpoint ([`super::checkpoint`]; a record of one event stays as it is); a file still
/// past [`MAX_FILE_BYTES`] then is an error (nothing is written, the file on disk stays).
fn encode(mut records: Vec<Record>, what: &str) -> Result<String, StoreError> {
    let text = |records: &[Record]| {
        let format_version = if records.iter().any(Record::has_checkpoint) {
            CHECKPOINT_FORMAT_VERSION
        } else {
            PROGRESS_FORMAT_VERSION
        };
        let file = FileRef {
            format_version,
            records,
        };
        serde_json::to_string(&file)
            .map_err(|e| StoreError::Backend(format!("cannot encode progress: {e}")))
    };
    let json = text(&records)?;
    // the file is the text and a newline
    if json.len() < COMPACT_ABOVE {
        return Ok(json);
    }
    let at = super::now_rfc3339_ms();
    for r in records.iter_mut().filter(|r| r.events.len() > 1) {
        let session = format!("{CHECKPOINT_SESSION}-{}", super::new_session_id());
        if let Some(c) = checkpoint::compact(&r.events, &at, &session) {
            r.events = vec![c];
        }
    }
    let json = text(&records)?;
    if json.len() as u64 >= MAX_FILE_BYTES {
        return Err(StoreError::TooLarge {
            what: what.to_string(),
            bytes: json.len() as u64 + 1,
            limit: MAX_FILE_BYTES,
        });
    }
    Ok(json)
}

/// The time now, Unix seconds (0 before 1970).
fn unix_now() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs())
}

/// Creates a directory (and its parents) private to the user (`0700`) when missing.
fn create_private_dir(dir: &Path) -> std::io::Result<()> {
    let mut b = std::fs::DirBuilder::new();
    b.recursive(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::DirBuilderExt;
        b.mode(0o700);
    }
    b.create(dir)
}

impl ProgressStore for FileStore {
    fn append(&self, key: &Key, events: &[Event]) -> Result<(), StoreError> {
        self.update(
            |records| match records.iter_mut().find(|r| r.key() == *key) {
                Some(r) => r.events = merge(&r.events, events),
                None => records.push(Record {
                    student: key.student.clone(),
                    pack: key.pack.clone(),
                    version: key.version.clone(),
                    events: merge(events, &[]),
                }),
            },
        )
    }

    /// `key`'s log, with the events of a migrated version-1 record of the file (version 1 did
    /// not say which pack or student; the file is the student's own).
    fn load(&self, key: &Key) -> Result<Vec<Event>, StoreError> {
        let mut out = Vec::new();
        for (k, events) in self.records()? {
            if k == *key || (k.pack == V1_PACK && k.student.is_empty()) {
                out = merge(&out, &events);
            }
        }
        Ok(out)
    }

    fn keys(&self) -> Result<Vec<Key>, StoreError> {
        Ok(self.records()?.into_iter().map(|(k, _)| k).collect())
    }

    fn describe(&self) -> String {
        self.path.display().to_string()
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

#[cfg(test)]
mod tests {
    use super::*;

    /// 31 hours of saves, three an hour (at :00, :10, :20): a backup per hour for the last
    /// 24 hours (hours 7..=30), each the file as it was before the hour's first save (the
    /// last save of the hour before: `h{h-1}m2`).
    #[test]
    fn hourly_backups_cover_the_last_day() {
        let dir =
            std::env::temp_dir().join(format!("suspension-lab-hourly-unit-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("dir");
        let store = FileStore::new(dir.join("progress.json"));
        // 2026-03-01T00:00:00Z
        let base = 1_772_323_200u64;
        std::fs::write(&store.path, "start").expect("write");
        for h in 0..31u64 {
            for m in 0..3u64 {
                // as the store saves: a backup of the file as it is, then a new file renamed
                // over it
                store.keep_hourly_backup(base + h * 3600 + m * 600);
                let tmp = dir.join("next");
                std::fs::write(&tmp, format!("h{h}m{m}")).expect("write");
                std::fs::rename(&tmp, &store.path).expect("rename");
            }
        }
        let mut kept: Vec<String> = std::fs::read_dir(&dir)
            .expect("dir")
            .filter_map(|e| e.ok())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains(".bak.hour-"))
            .collect();
        kept.sort();
        assert_eq!(kept.len(), 24, "{kept:?}");
        assert_eq!(kept[0], "progress.json.bak.hour-2026-03-01T07");
        assert_eq!(kept[23], "progress.json.bak.hour-2026-03-02T06");
        for h in 7..31u64 {
            let text =
                std::fs::read_to_string(store.hourly_backup_path(base + h * 3600)).expect("backup");
            assert_eq!(text, format!("h{}m2", h - 1), "hour {h}");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
