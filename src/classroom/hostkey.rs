//! The server's host key: an Ed25519 key in OpenSSH format, created on first start (mode 0600,
//! never overwritten) and kept, so students' `known_hosts` stay valid. Several servers behind
//! one load balancer share one key (`--host-key FILE`). A key file that others may read is
//! refused, as OpenSSH refuses one.

use std::io::{Read, Write};
use std::path::Path;

use russh::keys::ssh_key::private::{Ed25519Keypair, KeypairData};
use russh::keys::ssh_key::LineEnding;
use russh::keys::PrivateKey;

use super::error::HostKeyError;

/// Loads the key at `path`, creating it when missing.
pub fn load_or_create(path: &Path) -> Result<PrivateKey, HostKeyError> {
    match std::fs::metadata(path) {
        Ok(_) => load(path),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => create(path),
        Err(e) => Err(read_error(path, e)),
    }
}

fn read_error(path: &Path, source: std::io::Error) -> HostKeyError {
    HostKeyError::Read {
        path: path.to_path_buf(),
        source,
    }
}

fn load(path: &Path) -> Result<PrivateKey, HostKeyError> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(path)
            .map_err(|e| read_error(path, e))?
            .permissions()
            .mode();
        if mode & 0o077 != 0 {
            return Err(HostKeyError::Exposed {
                path: path.to_path_buf(),
                mode: mode & 0o777,
            });
        }
    }
    let text = crate::files::read_user_file(path).map_err(|e| read_error(path, e))?;
    PrivateKey::from_openssh(text.as_bytes()).map_err(|source| HostKeyError::NotAKey {
        path: path.to_path_buf(),
        source,
    })
}

fn create(path: &Path) -> Result<PrivateKey, HostKeyError> {
    let mut seed = [0u8; 32];
    std::fs::File::open("/dev/urandom")
        .and_then(|mut f| f.read_exact(&mut seed))
        .map_err(HostKeyError::Random)?;
    let pair = Ed25519Keypair::from_seed(&seed);
    let key = PrivateKey::new(KeypairData::from(pair), "suspension-lab host key")
        .map_err(HostKeyError::Make)?;
    let text = key
        .to_openssh(LineEnding::LF)
        .map_err(HostKeyError::Encode)?;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|source| HostKeyError::CreateDir {
            dir: dir.to_path_buf(),
            source,
        })?;
    }
    let mut o = std::fs::OpenOptions::new();
    o.write(true).create_new(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        o.mode(0o600);
    }
    let mut f = o.open(path).map_err(|source| HostKeyError::Create {
        path: path.to_path_buf(),
        source,
    })?;
    f.write_all(text.as_bytes())
        .and_then(|()| f.sync_all())
        .map_err(|source| HostKeyError::Write {
            path: path.to_path_buf(),
            source,
        })?;
    Ok(key)
}
