//! Shared by the fuzz targets (included with `#[path]`).
#![allow(dead_code)]

use std::path::PathBuf;

/// A private directory for this fuzzing process, made the working
/// directory, with writes limited to 64 MB a file (a fuzzed `signal
/// --duration` must not fill the disk: beyond, a write fails with EFBIG,
/// which seisig reports as an error, instead of SIGXFSZ killing the run).
pub fn sandbox() -> &'static PathBuf {
    static DIR: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("seisig-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::env::set_current_dir(&dir).unwrap();
        // SAFETY: plain libc calls on this process's own limits and signals.
        unsafe {
            let limit = libc::rlimit { rlim_cur: 64 << 20, rlim_max: 64 << 20 };
            libc::setrlimit(libc::RLIMIT_FSIZE, &limit);
            libc::signal(libc::SIGXFSZ, libc::SIG_IGN);
        }
        dir
    })
}

/// Every magnitude of a spectrum column finite and non-negative.
pub fn finite(values: impl IntoIterator<Item = f64>, what: &str) {
    for (i, x) in values.into_iter().enumerate() {
        assert!(x.is_finite() && x >= 0.0, "{what}[{i}] = {x}");
    }
}

/// The value of a loader's result; an error must be an input error (exit
/// 2 with a message), and gives `None`.
pub fn loaded<T>(result: seisig::Result<T>) -> Option<T> {
    match result {
        Ok(v) => Some(v),
        Err(e) => {
            assert!(e.is_input(), "a loader error must be an input error: {e}");
            assert!(!e.to_string().is_empty());
            None
        }
    }
}
