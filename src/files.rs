//! Reading user files safely: only regular files, and at most [`MAX_FILE_BYTES`].
//!
//! A model, a lesson, a `pack.toml` or a progress file is named by the user, so it may be
//! `/dev/zero` (endless), a FIFO (blocks `open` until a writer comes), a directory or a huge
//! file. [`read_user_file`] opens without blocking (`O_NONBLOCK`), checks the opened file with
//! `fstat` (no race between the check and the read), refuses anything but a regular file, and
//! reads at most `MAX_FILE_BYTES + 1` bytes, so memory and time are bounded whatever the path
//! names. The errors keep [`std::io::ErrorKind::NotFound`] for a missing file (the progress
//! store treats that as empty progress) and say what is wrong in their text.

use std::io::{Error, ErrorKind, Read};
use std::path::Path;

/// The largest user file read: 4 MiB (the largest lesson of the built-in pack is under 20 KB).
pub const MAX_FILE_BYTES: u64 = 4 * 1024 * 1024;

/// Reads a user file as UTF-8 text: a regular file of at most [`MAX_FILE_BYTES`].
///
/// Errors: the OS error for a missing or unreadable file; `not a regular file` for a FIFO,
/// device, socket or directory; `too large (more than 4 MiB)`; `not UTF-8 text`.
pub fn read_user_file(path: &Path) -> Result<String, Error> {
    read_limited(path, MAX_FILE_BYTES)
}

/// [`read_user_file`] with a size limit of `limit` bytes.
pub fn read_limited(path: &Path, limit: u64) -> Result<String, Error> {
    let mut opts = std::fs::OpenOptions::new();
    opts.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        // a FIFO opened for reading blocks until a writer opens it; O_NONBLOCK returns at once
        opts.custom_flags(libc::O_NONBLOCK);
    }
    let file = opts.open(path)?;
    let meta = file.metadata()?; // fstat on the opened file
    if !meta.is_file() {
        return Err(Error::new(ErrorKind::InvalidInput, "not a regular file"));
    }
    if meta.len() > limit {
        return Err(too_large(limit));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    // the file may grow after fstat: read one byte past the limit to notice it
    file.take(limit + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(too_large(limit));
    }
    String::from_utf8(bytes).map_err(|_| Error::new(ErrorKind::InvalidData, "not UTF-8 text"))
}

fn too_large(limit: u64) -> Error {
    Error::new(
        ErrorKind::InvalidData,
        format!("too large (more than {} MiB)", limit / (1024 * 1024)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regular_file_is_read() {
        let dir = std::env::temp_dir().join(format!("sl-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.toml");
        std::fs::write(&p, "x = 1\n").unwrap();
        assert_eq!(read_user_file(&p).unwrap(), "x = 1\n");
        std::fs::write(&p, "0123456789").unwrap();
        let e = read_limited(&p, 9).unwrap_err();
        assert!(e.to_string().contains("too large"), "{e}");
        assert_eq!(read_limited(&p, 10).unwrap(), "0123456789");
        let e = read_user_file(&dir).unwrap_err();
        assert_eq!(e.to_string(), "not a regular file");
        let e = read_user_file(&dir.join("missing")).unwrap_err();
        assert_eq!(e.kind(), ErrorKind::NotFound);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn devices_are_refused() {
        let e = read_user_file(Path::new("/dev/zero")).unwrap_err();
        assert_eq!(e.to_string(), "not a regular file");
    }
}
