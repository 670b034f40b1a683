//! What a scenario needs from its caller: where to write, how to report progress, and whether
//! the user asked to stop. The binary implements [`Progress`] with a terminal progress bar.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use paradyn_core::InputError;

/// How a scenario failed. The binary maps each kind to the exit code of the contract.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// Bad input (config, table, mesh): exit code 2, no output directory.
    #[error("{0}")]
    Input(#[from] InputError),
    /// The solver diverged; outputs were finalised. Exit code 3.
    #[error("solver diverged: {0}")]
    Diverged(String),
    /// The run ended without a physical result (a drop that did not land, or landed inverted;
    /// a dispersion with too many such runs); outputs were finalised. Exit code 3.
    #[error("run failed: {0}")]
    Failed(String),
    /// SIGINT; outputs were finalised. Exit code 130.
    #[error("interrupted")]
    Interrupted,
    /// Writing outputs failed. Exit code 1.
    #[error("output error: {0}")]
    Output(String),
}

/// A record (MCAP, CSV, VTK, plot) that cannot be written: [`SimError::Output`].
impl From<paradyn_record::Error> for SimError {
    fn from(e: paradyn_record::Error) -> Self {
        SimError::Output(e.to_string())
    }
}

impl SimError {
    /// The process exit code of the command-line contract.
    pub fn exit_code(&self) -> i32 {
        match self {
            SimError::Input(_) => 2,
            SimError::Diverged(_) | SimError::Failed(_) => 3,
            SimError::Interrupted => 130,
            SimError::Output(_) => 1,
        }
    }
}

/// Progress reporting; every method has a silent default.
pub trait Progress: Send + Sync {
    /// A phase with `total` units of work (e.g. seconds of simulated time or metres of descent).
    fn start(&self, _label: &str, _total: f64) {}
    /// Work done so far in the phase, with a short status message.
    fn update(&self, _done: f64, _msg: &str) {}
    /// The phase is over.
    fn finish(&self) {}
}

/// A progress sink that shows nothing.
pub struct Silent;
impl Progress for Silent {}

/// The caller's side of a run.
#[derive(Clone)]
pub struct RunContext {
    /// Output directory (created by the caller after the config validated).
    pub out_dir: PathBuf,
    /// Set by the SIGINT handler; scenarios poll it and finalise their outputs.
    pub interrupt: Arc<AtomicBool>,
    /// Progress sink.
    pub progress: Arc<dyn Progress>,
    /// Pause at the first sample at or after this simulated time: write a checkpoint and stop
    /// as an interruption does (`--stop-after`; resumable scenarios only).
    pub stop_after_s: Option<f64>,
    /// The checkpoint to continue from (`paradyn resume`).
    pub resume: Option<Arc<crate::checkpoint::Envelope>>,
}

impl RunContext {
    /// A context writing into `out_dir` with no progress display and no interrupt source.
    pub fn quiet(out_dir: impl Into<PathBuf>) -> Self {
        Self {
            out_dir: out_dir.into(),
            interrupt: Arc::new(AtomicBool::new(false)),
            progress: Arc::new(Silent),
            stop_after_s: None,
            resume: None,
        }
    }

    /// Whether the user asked to stop.
    pub fn interrupted(&self) -> bool {
        self.interrupt.load(Ordering::Relaxed)
    }

    /// Path of a file in the output directory.
    pub fn path(&self, name: &str) -> PathBuf {
        self.out_dir.join(name)
    }

    /// Write `v` as pretty JSON to `name` in the output directory (atomically).
    pub fn write_json(&self, name: &str, v: &impl serde::Serialize) -> Result<(), SimError> {
        paradyn_record::rundir::write_atomic(
            &self.path(name),
            serde_json::to_string_pretty(v)
                .expect("serialises")
                .as_bytes(),
        )
        .map_err(|e| SimError::Output(e.to_string()))
    }
}
