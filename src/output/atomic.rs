//! Writing output files so that a reader never sees half of one: bytes go to
//! a temporary file in the target's directory, which is renamed over the
//! target only when complete. A failure leaves the previous file untouched
//! and no temporary behind (the temporary is deleted when dropped).

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::{Error, Result};

/// Where an output goes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Destination {
    /// Standard output (`-`).
    Stdout,
    /// A file path.
    File(std::path::PathBuf),
}

impl Destination {
    /// `-` is stdout, anything else a path.
    pub fn parse(s: &str) -> Self {
        if s == "-" {
            Destination::Stdout
        } else {
            Destination::File(s.into())
        }
    }
}

/// Write `bytes` to `path` atomically. A path that exists and is not a
/// regular file (`/dev/null`, a FIFO, `/dev/stdout`) is written in place:
/// renaming over it would replace the device.
pub fn write_file(path: &Path, bytes: &[u8]) -> Result<()> {
    write_all(&[(path.to_path_buf(), bytes.to_vec())])
}

/// Where one file of [`write_all`] stands before the renames.
enum Staged {
    /// A complete temporary beside its target.
    Temp(tempfile::NamedTempFile, PathBuf, super::cleanup::Registered),
    /// A device or pipe, written in place.
    Special(PathBuf, Vec<u8>),
}

/// Write several files as one transaction, as far as a file system allows:
/// every file is first written completely to a temporary beside its target;
/// then the devices and pipes among the targets (`/dev/null`, a FIFO),
/// which cannot be staged, are written in place; only when all of that has
/// succeeded are the temporaries renamed into place. A failure before the
/// renames (an unwritable directory, a full disk, a `--png /dev/full`)
/// changes no regular file and leaves no temporary.
pub fn write_all(files: &[(PathBuf, Vec<u8>)]) -> Result<()> {
    let mut staged = Vec::with_capacity(files.len());
    for (path, bytes) in files {
        staged.push(stage_file(path, bytes)?);
    }
    commit(staged)
}

/// One file of a transaction, staged by [`stage_file`], put in place by
/// [`commit`]; dropped uncommitted, it leaves no temporary and changes
/// nothing.
pub struct StagedFile(Staged);

/// The first half of [`write_all`] for one file, so that a caller can
/// stage files one at a time as it produces them (and drop each one's
/// bytes) before committing them together.
pub fn stage_file(path: &Path, bytes: &[u8]) -> Result<StagedFile> {
    stage(path, bytes).map(StagedFile)
}

/// The second half of [`write_all`]: write the devices and pipes in place,
/// then rename every temporary into place.
pub fn commit(files: Vec<StagedFile>) -> Result<()> {
    let mut temps = Vec::with_capacity(files.len());
    for StagedFile(s) in files {
        match s {
            Staged::Temp(tmp, path, token) => temps.push((tmp, path, token)),
            Staged::Special(path, bytes) => {
                let mut f = std::fs::OpenOptions::new()
                    .write(true)
                    .open(&path)
                    .map_err(|e| Error::Write {
                        path: path.clone(),
                        source: e,
                    })?;
                f.write_all(&bytes)
                    .and_then(|_| f.flush())
                    .map_err(|e| Error::Write { path, source: e })?;
            }
        }
    }
    hold_for_test();
    for (tmp, path, token) in temps {
        tmp.persist(&path).map_err(|e| Error::Write {
            path,
            source: e.error,
        })?;
        drop(token);
    }
    Ok(())
}

/// Test hook (the killed-run tests): with `SEISIG_TEST_HOLD` naming a file,
/// a transaction whose temporaries are complete creates that file and waits
/// until it is removed before renaming them, so a test can signal the run
/// at that known point.
fn hold_for_test() {
    if let Some(flag) = std::env::var_os("SEISIG_TEST_HOLD") {
        if std::fs::write(&flag, b"").is_ok() {
            while Path::new(&flag).exists() {
                std::thread::sleep(std::time::Duration::from_millis(5));
            }
        }
    }
}

fn stage(target: &Path, bytes: &[u8]) -> Result<Staged> {
    let err = |message: String| Error::write(target, message);
    // Through a symlink, replace the file it points to, not the link; a
    // dangling link is refused (as `cp` does), not silently replaced.
    if let Some(to) = super::guard::dangling_link(target) {
        return Err(err(format!(
            "it is a symbolic link to {}, which does not exist: remove the link or create the file it names",
            to.display()
        )));
    }
    let path = std::fs::canonicalize(target).unwrap_or_else(|_| target.to_path_buf());
    if let Ok(meta) = std::fs::metadata(&path) {
        if meta.is_dir() {
            return Err(err("it is a directory".into()));
        }
        if !meta.is_file() {
            return Ok(Staged::Special(path, bytes.to_vec()));
        }
    }
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let (mut tmp, token) = temporary_in(&dir).map_err(|e| {
        err(format!(
            "cannot create a temporary file in {}: {e}",
            dir.display()
        ))
    })?;
    tmp.write_all(bytes).map_err(|e| err(e.to_string()))?;
    tmp.as_file().sync_all().map_err(|e| err(e.to_string()))?;
    // Temporaries are created private (0600); give the result the previous
    // file's permissions, or the usual rw-r--r-- for a new one.
    let perms = match std::fs::metadata(&path) {
        Ok(m) => m.permissions(),
        Err(_) => default_permissions(),
    };
    std::fs::set_permissions(tmp.path(), perms).map_err(|e| err(e.to_string()))?;
    Ok(Staged::Temp(tmp, path, token))
}

/// A new `.seisig-*.tmp` in `dir`, registered for removal if the process
/// is interrupted ([`super::cleanup`]) until the token is dropped: keep it
/// until the file has been renamed into place or deleted.
pub fn temporary_in(
    dir: &Path,
) -> std::io::Result<(tempfile::NamedTempFile, super::cleanup::Registered)> {
    let tmp = tempfile::Builder::new()
        .prefix(".seisig-")
        .suffix(".tmp")
        .tempfile_in(dir)?;
    let token = super::cleanup::register(tmp.path());
    Ok((tmp, token))
}

#[cfg(unix)]
fn default_permissions() -> std::fs::Permissions {
    use std::os::unix::fs::PermissionsExt;
    std::fs::Permissions::from_mode(0o644)
}

#[cfg(not(unix))]
fn default_permissions() -> std::fs::Permissions {
    // A fresh file's permissions on this platform.
    tempfile::tempfile()
        .and_then(|f| f.metadata())
        .map(|m| m.permissions())
        .unwrap_or_else(|_| unreachable!())
}

/// Write `bytes` to a destination. A closed stdout (`| head`) is reported
/// as [`std::io::ErrorKind::BrokenPipe`] in the error message's source so
/// the binary can exit quietly.
pub fn write(dest: &Destination, bytes: &[u8]) -> std::result::Result<(), WriteError> {
    match dest {
        Destination::File(p) => write_file(p, bytes).map_err(WriteError::Other),
        Destination::Stdout => {
            let mut out = std::io::stdout().lock();
            out.write_all(bytes).and_then(|_| out.flush()).map_err(|e| {
                if e.kind() == std::io::ErrorKind::BrokenPipe {
                    WriteError::BrokenPipe
                } else {
                    WriteError::Other(Error::Write {
                        path: "<stdout>".into(),
                        source: e,
                    })
                }
            })
        }
    }
}

/// Failure of [`write()`].
#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    /// The reader of stdout went away: not an error for a CLI.
    #[error("broken pipe")]
    BrokenPipe,
    /// Anything else.
    #[error(transparent)]
    Other(#[from] Error),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn replaces_whole_file_and_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("out.csv");
        write_file(&p, b"old").unwrap();
        write_file(&p, b"new contents").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"new contents");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    #[cfg(unix)]
    fn devices_are_written_in_place_not_replaced() {
        use std::os::unix::fs::FileTypeExt;
        write_file(Path::new("/dev/null"), b"discarded").unwrap();
        assert!(std::fs::metadata("/dev/null")
            .unwrap()
            .file_type()
            .is_char_device());
    }

    #[test]
    fn a_failing_file_leaves_every_target_unchanged() {
        let dir = tempfile::tempdir().unwrap();
        let good = dir.path().join("out.csv");
        write_file(&good, b"old").unwrap();
        let bad = dir.path().join("no-such-dir").join("out.png");
        assert!(write_all(&[(good.clone(), b"new".to_vec()), (bad, b"png".to_vec())]).is_err());
        assert_eq!(std::fs::read(&good).unwrap(), b"old");
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            1,
            "no temporary left"
        );
    }

    #[test]
    fn failure_keeps_previous_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("missing-dir").join("out.csv");
        assert!(write_file(&p, b"x").is_err());
        assert!(!p.exists());
    }
}
