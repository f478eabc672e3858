//! SIGINT and SIGTERM ask a run to stop at its next check, after writing a checkpoint, so an
//! interrupted packing resumes where it stopped; a second signal ends the process at once.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

/// Set by the signal handlers once [`install`] has run.
static REQUESTED: OnceLock<Arc<AtomicBool>> = OnceLock::new();

/// Whether a stop was requested.
pub fn requested() -> bool {
    REQUESTED.get().is_some_and(|f| f.load(Ordering::Relaxed))
}

/// Asks the running packings to stop at their next check, as a signal does (for a host
/// that handles signals itself, as the Python package does with Ctrl-C).
pub fn request_stop() {
    REQUESTED
        .get_or_init(|| Arc::new(AtomicBool::new(false)))
        .store(true, Ordering::Relaxed);
}

/// Withdraws a stop request, so that the next command runs.
pub fn clear() {
    if let Some(flag) = REQUESTED.get() {
        flag.store(false, Ordering::Relaxed);
    }
}

/// Installs the handlers (the `host` binary does, before it runs a command). Without them,
/// as in tests that call `cli::execute` directly, signals keep their default action.
pub fn install() -> std::io::Result<()> {
    let flag = Arc::clone(REQUESTED.get_or_init(|| Arc::new(AtomicBool::new(false))));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        // A second signal while the first is pending ends the process (exit code 130).
        signal_hook::flag::register_conditional_shutdown(signal, 130, Arc::clone(&flag))?;
        signal_hook::flag::register(signal, Arc::clone(&flag))?;
    }
    Ok(())
}
