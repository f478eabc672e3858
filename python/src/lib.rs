//! polypack's Python extension: the host's command line in-process, so `polypack.pack` runs
//! the very code (and gives the very bits) of `host run`. The arrays are read back by the
//! pure-Python layer from the packing's `packing.npz`.

use polypack_host::protocol::interrupt;
use pyo3::prelude::*;
use std::sync::mpsc;
use std::time::Duration;

/// How often a running command looks for Ctrl-C.
const SIGNAL_POLL: Duration = Duration::from_millis(100);

/// Runs `host ARGS...` (without the program name) and returns its exit code, stdout and
/// stderr. Progress goes to the process's stderr as the CLI's does. Ctrl-C asks the packings
/// to stop at their next check (a checkpoint is written, so a rerun resumes), then raises
/// `KeyboardInterrupt`.
#[pyfunction]
fn execute(py: Python<'_>, args: Vec<String>) -> PyResult<(u8, String, String)> {
    interrupt::clear();
    let (tx, mut rx) = mpsc::channel();
    let worker = std::thread::spawn(move || {
        let mut argv = vec!["host".to_string()];
        argv.extend(args);
        let _ = tx.send(polypack_host::cli::execute(argv));
    });
    loop {
        // The receiver moves in and out: it may be used from the detached thread, not shared.
        let (received, back) = py.detach(move || (rx.recv_timeout(SIGNAL_POLL), rx));
        rx = back;
        match received {
            Ok(outcome) => {
                let _ = worker.join();
                return Ok((outcome.code, outcome.stdout, outcome.stderr));
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                let _ = worker.join();
                return Err(pyo3::exceptions::PyRuntimeError::new_err(
                    "polypack: the command ended without an outcome (it panicked)",
                ));
            }
            Err(mpsc::RecvTimeoutError::Timeout) => {
                if let Err(interrupted) = py.check_signals() {
                    interrupt::request_stop();
                    let _ = py.detach(move || rx.recv());
                    let _ = worker.join();
                    interrupt::clear();
                    return Err(interrupted);
                }
            }
        }
    }
}

/// The extension module `polypack._native`.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(execute, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
