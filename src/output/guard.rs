//! One check, shared by every subcommand, before anything is computed or
//! written: no output may be one of the command's inputs (through a
//! symlink, a hard link, `./` or `..` included), no two outputs may be the
//! same file, an empty path is refused, and `-` is standard output only for
//! the flags that write there.

use std::path::{Path, PathBuf};

use crate::{Error, Result};

/// An output a command is about to write: the flag (or `--out` file) it
/// comes from, for the message, and its path.
#[derive(Debug, Clone, Copy)]
pub struct Output<'a> {
    /// `--csv`, `--wav sidecar`, `--out spectra.csv` …
    pub flag: &'a str,
    /// Where it goes.
    pub path: &'a Path,
}

impl<'a> Output<'a> {
    /// An output of `flag` at `path`.
    pub fn new(flag: &'a str, path: &'a Path) -> Self {
        Output { flag, path }
    }
}

/// Where `path` would land: the longest prefix that exists, with its
/// symlinks resolved, and the rest appended (an output usually does not
/// exist yet; its directory does).
pub fn resolve(path: &Path) -> PathBuf {
    if let Ok(c) = path.canonicalize() {
        return c;
    }
    let absolute = std::env::current_dir()
        .map(|d| d.join(path))
        .unwrap_or_else(|_| path.to_path_buf());
    let mut rest = Vec::new();
    let mut at = absolute.as_path();
    loop {
        if let Ok(c) = at.canonicalize() {
            return rest.iter().rev().fold(c, |p, name| p.join(name));
        }
        match (at.parent(), at.file_name()) {
            (Some(parent), Some(name)) => {
                rest.push(name.to_owned());
                at = parent;
            }
            _ => return absolute,
        }
    }
}

/// Where `path` points if it is a symbolic link (through any chain of
/// links) to nothing: renaming a new file over it would silently replace
/// the link, writing through it would create a file the user may not
/// expect; seisig refuses it, as `cp` does ("not writing through dangling
/// symlink").
pub fn dangling_link(path: &Path) -> Option<PathBuf> {
    let meta = std::fs::symlink_metadata(path).ok()?;
    if !meta.file_type().is_symlink() || std::fs::metadata(path).is_ok() {
        return None;
    }
    Some(std::fs::read_link(path).unwrap_or_else(|_| path.to_path_buf()))
}

/// Two paths naming one file: the same resolved path, or (for files that
/// exist) the same device and inode, which catches hard links.
fn same_file(a: &Path, b: &Path) -> bool {
    if resolve(a) == resolve(b) {
        return true;
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        if let (Ok(x), Ok(y)) = (std::fs::metadata(a), std::fs::metadata(b)) {
            return x.dev() == y.dev() && x.ino() == y.ino();
        }
    }
    false
}

/// Refuse the outputs if any is empty, is `-` (every output given here is
/// a file: a flag that writes `-` to stdout leaves it out), is a dangling
/// symbolic link ([`dangling_link`]), is one of the
/// `inputs`, or is the same file as another output. Call it once the
/// inputs are read and before any work: a refused run writes nothing.
pub fn check(inputs: &[&Path], outputs: &[Output]) -> Result<()> {
    for o in outputs {
        if o.path.as_os_str().is_empty() {
            return Err(Error::Usage(format!(
                "{} '': an empty path; give a file name",
                o.flag
            )));
        }
        if o.path == Path::new("-") {
            return Err(Error::Usage(format!(
                "{} -: seisig writes files here, not standard output (only --csv writes to -); \
                 write ./- for a file or directory named -",
                o.flag
            )));
        }
    }
    for o in outputs {
        if let Some(to) = dangling_link(o.path) {
            return Err(Error::Usage(format!(
                "{} {} is a symbolic link to {}, which does not exist: seisig neither replaces the link \
                 nor writes through it; remove the link or create the file it names",
                o.flag,
                o.path.display(),
                to.display()
            )));
        }
    }
    for o in outputs {
        if let Some(input) = inputs.iter().find(|i| same_file(i, o.path)) {
            return Err(Error::Usage(format!(
                "{} {} is the input file {}: refusing to overwrite it",
                o.flag,
                o.path.display(),
                input.display()
            )));
        }
    }
    for (i, a) in outputs.iter().enumerate() {
        if let Some(b) = outputs[i + 1..].iter().find(|b| same_file(a.path, b.path)) {
            return Err(Error::Usage(format!(
                "{} {} and {} {} are the same file: give each output its own path",
                a.flag,
                a.path.display(),
                b.flag,
                b.path.display()
            )));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refuses_inputs_through_links_duplicates_empty_and_dash() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("in.toml");
        std::fs::write(&input, "x").unwrap();
        let sub = dir.path().join("sub");
        std::fs::create_dir(&sub).unwrap();
        let dotted = sub.join("..").join("in.toml");
        let fresh = dir.path().join("new.csv");
        let ok = [Output::new("--csv", &fresh)];
        assert!(check(&[&input], &ok).is_ok());
        let e = check(&[&input], &[Output::new("--csv", &dotted)]).unwrap_err();
        assert!(
            e.is_input() && e.to_string().contains("is the input file"),
            "{e}"
        );
        #[cfg(unix)]
        {
            let link = dir.path().join("link.csv");
            std::os::unix::fs::symlink(&input, &link).unwrap();
            assert!(check(&[&input], &[Output::new("--png", &link)]).is_err());
            let hard = dir.path().join("hard.csv");
            std::fs::hard_link(&input, &hard).unwrap();
            assert!(check(&[&input], &[Output::new("--png", &hard)]).is_err());
        }
        // Not yet existing, in a directory not yet existing (sweep --out).
        let deep = dir.path().join("a/b/peaks.csv");
        let deep2 = dir.path().join("a/./b/peaks.csv");
        let e = check(
            &[],
            &[Output::new("--csv", &deep), Output::new("--png", &deep2)],
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("are the same file"), "{e}");
        let e = check(&[], &[Output::new("--csv", Path::new(""))])
            .unwrap_err()
            .to_string();
        assert!(e.contains("--csv '': an empty path"), "{e}");
        let e = check(&[], &[Output::new("--png", Path::new("-"))])
            .unwrap_err()
            .to_string();
        assert!(e.contains("--png -: seisig writes files here"), "{e}");
        assert!(check(&[], &[Output::new("--png", Path::new("./-"))]).is_ok());
    }
}
