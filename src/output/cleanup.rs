//! Temporaries removed when the process is interrupted: every staged
//! output (`.seisig-*.tmp` beside its target, [`super::atomic`], and the
//! streams of a sweep, which reach hundreds of MB) is registered here while
//! it exists, and the binary installs a handler ([`install`]) for SIGINT,
//! SIGTERM and SIGHUP that unlinks the registered files and exits with
//! 128 + the signal number (130, 143, 129), as a shell reports a killed
//! command. A SIGKILL cannot be caught: it leaves the temporaries of the
//! run (the targets themselves are still whole, old or new).
//!
//! The handler only reads a fixed table of NUL-terminated paths held in
//! static buffers (no allocation: a path registered and unregistered
//! leaves nothing behind, however many files a long-lived caller writes)
//! and calls `unlink` and `_exit`, both async-signal-safe.

use std::cell::UnsafeCell;
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicU8, Ordering};

/// Temporaries that can be registered at once (a sweep stages at most
/// 100 heat maps, its two streams and its JSON); beyond, a file is simply
/// not cleaned up on a signal.
const SLOTS: usize = 256;
/// Longest path registered, bytes with its NUL (PATH_MAX); a longer one
/// is not cleaned up on a signal.
const PATH_BYTES: usize = 4096;

const FREE: u8 = 0;
const WRITING: u8 = 1;
const READY: u8 = 2;

struct Slot {
    state: AtomicU8,
    path: UnsafeCell<[u8; PATH_BYTES]>,
}

// SAFETY: a slot's bytes are written only by the thread that moved its
// state from FREE to WRITING, and read (by the handler) only in READY.
unsafe impl Sync for Slot {}

static TABLE: [Slot; SLOTS] = [const {
    Slot {
        state: AtomicU8::new(FREE),
        path: UnsafeCell::new([0; PATH_BYTES]),
    }
}; SLOTS];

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
            TABLE[i].state.store(FREE, Ordering::SeqCst);
        }
    }
}

/// Register `path` to be unlinked if the process is interrupted.
pub fn register(path: &Path) -> Registered {
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStrExt;
        let bytes = path.as_os_str().as_bytes();
        if bytes.len() >= PATH_BYTES || bytes.contains(&0) {
            return Registered { slot: None };
        }
        for (i, slot) in TABLE.iter().enumerate() {
            if slot
                .state
                .compare_exchange(FREE, WRITING, Ordering::SeqCst, Ordering::SeqCst)
                .is_ok()
            {
                // SAFETY: this thread owns the slot while it is WRITING.
                let buf = unsafe { &mut *slot.path.get() };
                buf[..bytes.len()].copy_from_slice(bytes);
                buf[bytes.len()] = 0;
                slot.state.store(READY, Ordering::SeqCst);
                return Registered { slot: Some(i) };
            }
        }
    }
    #[cfg(not(unix))]
    let _ = path;
    Registered { slot: None }
}

/// The number of temporaries registered now (for tests).
pub fn registered() -> usize {
    TABLE
        .iter()
        .filter(|s| s.state.load(Ordering::SeqCst) == READY)
        .count()
}

#[cfg(unix)]
extern "C" fn on_signal(sig: libc::c_int) {
    for slot in &TABLE {
        if slot.state.load(Ordering::SeqCst) == READY {
            // SAFETY: a NUL-terminated path in a static buffer.
            unsafe { libc::unlink(slot.path.get().cast::<libc::c_char>()) };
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

    /// Registering and dropping leaves the table as it was (no slot, no
    /// allocation left behind: the fuzzer's leak check found the first
    /// version's leaked strings), and a path too long is not registered.
    #[test]
    fn registration_ends_with_its_token_and_leaves_nothing() {
        let ours = |s: &Slot| {
            s.state.load(Ordering::SeqCst) == READY
                && unsafe { &*s.path.get() }.starts_with(b"/tmp/.seisig-reg-")
        };
        for _ in 0..2 * SLOTS {
            let a = register(Path::new("/tmp/.seisig-reg-a.tmp"));
            let b = register(Path::new("/tmp/.seisig-reg-b.tmp"));
            assert!(a.slot.is_some() && b.slot.is_some());
            assert_eq!(TABLE.iter().filter(|s| ours(s)).count(), 2);
            drop(a);
            drop(b);
            assert_eq!(TABLE.iter().filter(|s| ours(s)).count(), 0);
        }
        let long = "x".repeat(PATH_BYTES);
        assert!(register(Path::new(&long)).slot.is_none());
    }
}
