//! Temporaries removed when the process is interrupted: every staged
//! output (`.seisig-*.tmp` beside its target, [`super::atomic`], and the
//! streams of a sweep, which reach hundreds of MB) is registered here while
//! it exists, and the binary installs a handler ([`install`]) for SIGINT,
//! SIGTERM and SIGHUP that unlinks the registered files and exits with
//! 128 + the signal number (130, 143, 129), as a shell reports a killed
//! command. A SIGKILL cannot be caught: it leaves the temporaries of the
//! run (the targets themselves are still whole, old or new).
//!
//! The handler only reads a fixed table of C strings and calls `unlink`
//! and `_exit`, both async-signal-safe. A path's string is leaked when it
//! is unregistered (a handler running on another thread may be reading
//! it): some bytes per output file of a run.

use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicPtr, Ordering};

/// Temporaries that can be registered at once (a sweep stages at most
/// 100 heat maps, its two streams and its JSON); beyond, a file is simply
/// not cleaned up on a signal.
const SLOTS: usize = 256;

static TABLE: [AtomicPtr<libc::c_char>; SLOTS] =
    [const { AtomicPtr::new(std::ptr::null_mut()) }; SLOTS];

static INSTALLED: AtomicBool = AtomicBool::new(false);

/// A registered temporary: unregistered when dropped (after it has been
/// renamed into place or deleted).
#[derive(Debug)]
pub struct Registered {
    slot: Option<usize>,
}

impl Drop for Registered {
    fn drop(&mut self) {
        if let Some(i) = self.slot {
            // Leaked on purpose: see the module notes.
            TABLE[i].store(std::ptr::null_mut(), Ordering::SeqCst);
        }
    }
}

/// Register `path` to be unlinked if the process is interrupted.
pub fn register(path: &Path) -> Registered {
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStrExt;
        let Ok(c) = std::ffi::CString::new(path.as_os_str().as_bytes()) else {
            return Registered { slot: None };
        };
        let raw = c.into_raw();
        for (i, slot) in TABLE.iter().enumerate() {
            if slot
                .compare_exchange(std::ptr::null_mut(), raw, Ordering::SeqCst, Ordering::SeqCst)
                .is_ok()
            {
                return Registered { slot: Some(i) };
            }
        }
        // Table full: no clean-up for this one.
        // SAFETY: `raw` came from `into_raw` above and was never shared.
        drop(unsafe { std::ffi::CString::from_raw(raw) });
    }
    #[cfg(not(unix))]
    let _ = path;
    Registered { slot: None }
}

/// The number of temporaries registered now (for tests).
pub fn registered() -> usize {
    TABLE
        .iter()
        .filter(|s| !s.load(Ordering::SeqCst).is_null())
        .count()
}

#[cfg(unix)]
extern "C" fn on_signal(sig: libc::c_int) {
    for slot in &TABLE {
        let p = slot.load(Ordering::SeqCst);
        if !p.is_null() {
            // SAFETY: a NUL-terminated string that is never freed.
            unsafe { libc::unlink(p) };
        }
    }
    // SAFETY: _exit is async-signal-safe and ends the process at once.
    unsafe { libc::_exit(128 + sig) };
}

/// Install the handler for SIGINT, SIGTERM and SIGHUP (once; a signal the
/// process was started ignoring, as `nohup` does, stays ignored). For the
/// binary: a library should not take over its caller's signals.
pub fn install() {
    if INSTALLED.swap(true, Ordering::SeqCst) {
        return;
    }
    #[cfg(unix)]
    for sig in [libc::SIGINT, libc::SIGTERM, libc::SIGHUP] {
        // SAFETY: installing a handler that only makes async-signal-safe calls.
        unsafe {
            let handler = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
            let old = libc::signal(sig, handler);
            if old == libc::SIG_IGN {
                libc::signal(sig, libc::SIG_IGN);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn registration_ends_with_its_token() {
        let before = registered();
        let a = register(Path::new("/tmp/.seisig-a.tmp"));
        let b = register(Path::new("/tmp/.seisig-b.tmp"));
        assert!(registered() >= before + 2);
        drop(a);
        drop(b);
        // Other tests may register concurrently: only ours are gone.
        assert!(TABLE.iter().all(|s| {
            let p = s.load(Ordering::SeqCst);
            p.is_null()
                || !unsafe { std::ffi::CStr::from_ptr(p) }
                    .to_bytes()
                    .starts_with(b"/tmp/.seisig-a")
        }));
    }
}
