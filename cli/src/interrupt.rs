//! Ctrl-C: the first SIGINT asks the running command to checkpoint and stop (exit 130); a
//! second one exits at once, which is safe because every file is written by atomic rename.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::OnceLock;

static REQUESTED: AtomicBool = AtomicBool::new(false);
static INSTALLED: OnceLock<bool> = OnceLock::new();

/// Installs the SIGINT handler (once per process; later calls do nothing). Returns whether
/// Ctrl-C is handled: false if another handler was installed first, in which case Ctrl-C
/// keeps its default effect and the last checkpoint is still there to resume from.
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

/// Whether the user has asked the run to stop.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::Relaxed)
}
