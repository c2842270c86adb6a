//! The server's log: one line per connect, disconnect and refusal (time, event, student id,
//! address, reason), to stderr and appended to `DATA/serve.log`.

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::Path;
use std::sync::{Mutex, PoisonError};

/// The log.
pub struct Log {
    file: Mutex<Option<File>>,
}

impl Log {
    /// Appends to `path` (created 0600: it names students and their addresses).
    pub fn open(path: &Path) -> Result<Log, super::ClassroomError> {
        let mut o = OpenOptions::new();
        o.create(true).append(true);
        #[cfg(unix)]
        {
            use std::os::unix::fs::OpenOptionsExt;
            o.mode(0o600);
        }
        let f = o.open(path).map_err(|source| super::ClassroomError::Log {
            path: path.to_path_buf(),
            source,
        })?;
        Ok(Log {
            file: Mutex::new(Some(f)),
        })
    }

    /// A log that writes to stderr only.
    pub fn stderr() -> Log {
        Log {
            file: Mutex::new(None),
        }
    }

    /// One line: `TIME EVENT key=value ...`; values are quoted when they hold spaces, and
    /// control characters are made visible (a user name comes from the peer).
    pub fn line(&self, event: &str, fields: &[(&str, &str)]) {
        let mut s = format!("{} {event}", crate::lesson::progress::now_rfc3339());
        for (k, v) in fields {
            let v = crate::report::sanitize(v);
            if v.is_empty() || v.contains([' ', '"', '=']) {
                s.push_str(&format!(" {k}={v:?}"));
            } else {
                s.push_str(&format!(" {k}={v}"));
            }
        }
        s.push('\n');
        let _ = std::io::stderr().write_all(s.as_bytes());
        if let Some(f) = self
            .file
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .as_mut()
        {
            let _ = f.write_all(s.as_bytes());
        }
    }
}
