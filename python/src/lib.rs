//! The native half of the `paradyn` Python package: one function that runs a command of the
//! simulator with the GIL released. The Python half (`paradyn/__init__.py`) builds the
//! arguments, raises the exceptions and reads the outputs into NumPy arrays.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::sync::Arc;
use std::time::Duration;

use paradyn_sim::{api, ConfigSource, SimError};
use pyo3::prelude::*;

/// How often the waiting thread looks for a pending Python signal (Ctrl-C), s.
const SIGNAL_POLL: Duration = Duration::from_millis(100);

/// Run `command` (`drop`, `dispersion`, `carp`, `stability`, `coeffs`, `inflate`, `fluid`,
/// `mesh`) with the config file `config` (None: the built-in default) and the `--set`
/// overrides `sets` into the new or empty directory `out_dir`.
///
/// Returns `(status, text, key)`: status 0 with `summary.json`'s text; 2 (bad input) with the
/// message and the key it names; 3 (diverged or no physical result, outputs finalised) or 1
/// (an output could not be written) with the message. A Ctrl-C while the run goes on stops it
/// as the command line's does (outputs finalised) and raises `KeyboardInterrupt`.
#[pyfunction]
#[pyo3(signature = (command, out_dir, config=None, sets=Vec::new()))]
fn run(
    py: Python<'_>,
    command: String,
    out_dir: PathBuf,
    config: Option<PathBuf>,
    sets: Vec<String>,
) -> PyResult<(i32, String, Option<String>)> {
    let src = ConfigSource { file: config, sets };
    let stop = Arc::new(AtomicBool::new(false));
    let (tx, rx) = mpsc::channel();
    let worker = {
        let stop = stop.clone();
        std::thread::Builder::new()
            .name(format!("paradyn-{command}"))
            .spawn(move || {
                let _ = tx.send(api::run_command(&command, &src, &out_dir, stop));
            })
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?
    };
    let mut interrupted: Option<PyErr> = None;
    let mut rx = rx;
    let result = loop {
        // The receiver moves into the GIL-free closure and back (it is Send, not Sync).
        let (got, back) = py.detach(move || (rx.recv_timeout(SIGNAL_POLL), rx));
        rx = back;
        match got {
            Ok(r) => break r,
            Err(RecvTimeoutError::Timeout) => {
                if interrupted.is_none() {
                    if let Err(e) = py.check_signals() {
                        stop.store(true, Ordering::SeqCst);
                        interrupted = Some(e);
                    }
                }
            }
            Err(RecvTimeoutError::Disconnected) => {
                let _ = worker.join();
                return Err(pyo3::exceptions::PyRuntimeError::new_err(
                    "the paradyn run panicked (see the message above)",
                ));
            }
        }
    };
    let _ = worker.join();
    if let Some(e) = interrupted {
        return Err(e);
    }
    Ok(match result {
        Ok(summary) => (0, summary.to_string(), None),
        Err(SimError::Input(e)) => (2, e.to_string(), Some(e.key)),
        Err(e) => (e.exit_code(), e.to_string(), None),
    })
}

/// The commands `run` accepts.
#[pyfunction]
fn commands() -> Vec<&'static str> {
    api::commands()
}

#[pymodule]
fn _paradyn(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(commands, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
