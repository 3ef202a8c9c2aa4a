//! `dem._dem`, the extension behind the Python package `dem`: runs one `dem-cli` command line
//! in process through `dem_cli::app`, so the flags, validation and messages are the CLI's own.
//!
//! The command runs on a Rust thread with the GIL released; the calling thread wakes every
//! 0.1 s to write the progress lines to Python's `sys.stderr` (a notebook shows them there,
//! not on the process's stderr) and to let Python see Ctrl-C. On KeyboardInterrupt it asks the
//! run to stop as the CLI's first Ctrl-C does (checkpoint written, resumable), waits for it,
//! and hands the interruption back to Python. A panic stays on the Rust side: it comes back as
//! exit code 101 and its message, never across the boundary.

use pyo3::exceptions::PyKeyboardInterrupt;
use pyo3::prelude::*;
use std::sync::mpsc::{self, RecvTimeoutError};
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// How often the calling thread wakes to write progress and check for Ctrl-C.
const POLL: Duration = Duration::from_millis(100);

/// One run at a time per process: the progress sink and the stop request are process-wide.
static RUNNING: Mutex<()> = Mutex::new(());

/// Runs `dem-cli ARGV...` in process. Returns `(code, message, interrupted)`: the CLI's exit
/// code, the text it would print for it (the error line, or clap's usage or help text), and
/// whether Ctrl-C stopped it (the run then checkpointed, the code 130 or, if it had just
/// finished, 0).
#[pyfunction]
fn run(py: Python<'_>, argv: Vec<String>) -> PyResult<(u8, String, bool)> {
    let _one = RUNNING.try_lock().map_err(|_| {
        pyo3::exceptions::PyRuntimeError::new_err(
            "a dem run is already going on in this process (one at a time)",
        )
    })?;
    // Ctrl-C belongs to Python here: the CLI's handler, which exits on a second Ctrl-C, would
    // take the user's interpreter with it.
    dem_cli::interrupt::embedded();
    dem_cli::interrupt::clear();
    let lines: Arc<Mutex<Vec<String>>> = Arc::default();
    let sink = Arc::clone(&lines);
    dem_cli::progress::set_sink(Some(Arc::new(move |l: &str| {
        sink.lock()
            .unwrap_or_else(|p| p.into_inner())
            .push(l.to_string())
    })));
    let (tx, rx) = mpsc::channel();
    let mut args = vec!["dem-cli".to_string()];
    args.extend(argv);
    let worker = std::thread::Builder::new()
        .name("dem-run".into())
        .spawn(move || {
            let done = std::panic::catch_unwind(|| {
                let o = dem_cli::app::run_args(args);
                (o.code(), o.message())
            })
            .unwrap_or_else(|p| {
                let what = p
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| p.downcast_ref::<String>().cloned())
                    .unwrap_or_default();
                (
                    101,
                    format!("error: internal error (a panic in dem): {what}"),
                )
            });
            let _ = tx.send(done);
        })
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(format!("cannot start: {e}")))?;
    // Behind a mutex only to be Sync, as the closure run without the GIL must be.
    let rx = Mutex::new(rx);
    let mut interrupted = false;
    let stop = |interrupted: &mut bool| {
        if !*interrupted {
            dem_cli::interrupt::request();
            *interrupted = true;
        }
    };
    let (code, message) = loop {
        let got = py.detach(|| {
            rx.lock()
                .unwrap_or_else(|p| p.into_inner())
                .recv_timeout(POLL)
        });
        if flush(py, &lines) {
            stop(&mut interrupted);
        }
        match got {
            Ok(done) => break done,
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => {
                break (
                    101,
                    "error: internal error: the run ended without a result".into(),
                )
            }
        }
        // After the first Ctrl-C, keep waiting: the checkpoint is being written.
        if py.check_signals().is_err() {
            stop(&mut interrupted);
        }
    };
    let _ = worker.join();
    dem_cli::progress::set_sink(None);
    dem_cli::interrupt::clear();
    if flush(py, &lines) {
        interrupted = true;
    }
    Ok((code, message, interrupted))
}

/// Writes the progress lines gathered so far to `sys.stderr` (with the GIL held). Returns
/// whether Ctrl-C came meanwhile: `sys.stderr` may be Python code (a notebook's stream), and
/// Python raises KeyboardInterrupt inside whatever Python code runs when the signal arrives,
/// so it must count as the user's stop, not pass unseen. Any other failure to write is
/// dropped: progress must not fail a run.
fn flush(py: Python<'_>, lines: &Mutex<Vec<String>>) -> bool {
    let batch = std::mem::take(&mut *lines.lock().unwrap_or_else(|p| p.into_inner()));
    if batch.is_empty() {
        return false;
    }
    let written = (|| -> PyResult<()> {
        let err = py.import("sys")?.getattr("stderr")?;
        for l in batch {
            err.call_method1("write", (format!("{l}\n"),))?;
        }
        err.call_method0("flush")?;
        Ok(())
    })();
    matches!(written, Err(e) if e.is_instance_of::<PyKeyboardInterrupt>(py))
}

/// The module `dem._dem`.
#[pymodule]
fn _dem(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", dem_cli::app::VERSION)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    Ok(())
}
