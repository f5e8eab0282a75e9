//! SIGTERM and SIGINT turned into a flag the loops poll (no work in the handler).

use std::sync::atomic::{AtomicI32, Ordering};

static STOP_SIGNAL: AtomicI32 = AtomicI32::new(0);

extern "C" fn on_signal(sig: libc::c_int) {
    // Only an atomic store: async-signal-safe.
    STOP_SIGNAL.store(sig, Ordering::SeqCst);
}

/// Installs the handler for SIGTERM and SIGINT (idempotent).
pub fn install_stop_handler() -> std::io::Result<()> {
    for sig in [libc::SIGTERM, libc::SIGINT] {
        // SAFETY: a zeroed sigaction is valid; the handler only stores to an atomic. No
        // SA_RESTART: clock_nanosleep returns EINTR and the loop sees the flag promptly.
        unsafe {
            let mut action: libc::sigaction = std::mem::zeroed();
            action.sa_sigaction = on_signal as *const () as libc::sighandler_t;
            libc::sigemptyset(&mut action.sa_mask);
            if libc::sigaction(sig, &action, std::ptr::null_mut()) != 0 {
                return Err(std::io::Error::last_os_error());
            }
        }
    }
    Ok(())
}

/// The stop signal received so far (SIGTERM or SIGINT), if any.
#[inline]
pub fn stop_requested() -> Option<i32> {
    match STOP_SIGNAL.load(Ordering::Relaxed) {
        0 => None,
        s => Some(s),
    }
}

/// Asks the process to stop as if a signal had arrived (for internal shutdown paths).
pub fn request_stop(sig: i32) {
    STOP_SIGNAL.store(sig, Ordering::SeqCst);
}
