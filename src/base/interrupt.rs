//! Ctrl-C, SIGTERM and SIGHUP (a closed terminal or ssh session, treated as SIGTERM): the first asks the run to stop at the end of its compressive step and
//! write every output, marked `interrupted`; a second one exits at once.
//!
//! The CLI installs the handler; the loading loop polls [`requested`]. The handler only
//! touches an atomic flag and `_exit`, both async-signal-safe.

use std::sync::atomic::{AtomicBool, Ordering};

static REQUESTED: AtomicBool = AtomicBool::new(false);

extern "C" fn handler(_signal: libc::c_int) {
    if REQUESTED.swap(true, Ordering::SeqCst) {
        // SAFETY: _exit is async-signal-safe; the user asked twice.
        unsafe { libc::_exit(130) };
    }
}

/// Installs the handler for SIGINT, SIGTERM and SIGHUP.
pub fn install() {
    #[cfg(unix)]
    // SAFETY: the handler is an `extern "C"` function that only uses async-signal-safe calls.
    unsafe {
        for s in [libc::SIGINT, libc::SIGTERM, libc::SIGHUP] {
            libc::signal(s, handler as *const () as libc::sighandler_t);
        }
    }
}

/// Whether a stop was asked for.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::SeqCst)
}

/// Asks for a stop as a signal would (tests, and embedding programs with their own handling).
pub fn request() {
    REQUESTED.store(true, Ordering::SeqCst);
}

/// Forgets a stop asked for: an embedding program (the Python package) that goes on after an
/// interrupted run starts the next one afresh. The CLI never calls it: a process asked to stop
/// stops.
pub fn clear() {
    REQUESTED.store(false, Ordering::SeqCst);
}
