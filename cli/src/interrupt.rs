//! Ctrl-C: the first SIGINT asks the running command to checkpoint and stop (exit 130); a
//! second one exits at once, which is safe because every file is written by atomic rename.
//!
//! An embedder that owns Ctrl-C itself (the Python package, where SIGINT is Python's
//! KeyboardInterrupt and exiting the interpreter would lose the user's session) calls
//! [`embedded`] first, so the handler is never installed, and asks for the stop with
//! [`request`].

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::OnceLock;

static REQUESTED: AtomicBool = AtomicBool::new(false);
static INSTALLED: OnceLock<bool> = OnceLock::new();

/// Installs the SIGINT handler (once per process; later calls do nothing). Returns whether
/// Ctrl-C is handled here: false if another handler was installed first, or after
/// [`embedded`], in which case Ctrl-C keeps its other owner's effect and the last checkpoint
/// is still there to resume from.
pub fn install() -> bool {
    *INSTALLED.get_or_init(|| {
        ctrlc::set_handler(|| {
            if REQUESTED.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
        })
        .is_ok()
    })
}

/// Never installs the SIGINT handler in this process: the embedder handles Ctrl-C and calls
/// [`request`]. Returns false if the handler was already installed (too late to prevent).
pub fn embedded() -> bool {
    INSTALLED.set(false).is_ok()
}

/// Asks the running command to checkpoint and stop, as the first Ctrl-C does.
pub fn request() {
    REQUESTED.store(true, Ordering::SeqCst);
}

/// Forgets a stop request, so that an embedder's next run starts afresh.
pub fn clear() {
    REQUESTED.store(false, Ordering::SeqCst);
}

/// Whether the user has asked the run to stop.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}
