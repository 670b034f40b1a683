//! The shape every command's scenario has: a typed configuration, a `prepare` step that reads
//! and checks every input (tables, meshes) before any output exists, and a `run` step.

use paradyn_core::InputError;
use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::{Loaded, RunContext, SimError, Validate};

/// One command's scenario.
pub trait Scenario {
    /// The configuration sections this command reads.
    type Config: DeserializeOwned + Serialize + Validate + Default;
    /// Everything the run needs, read and checked.
    type Prepared;

    /// Read and check every input. No file is written here.
    fn prepare(loaded: &Loaded<Self::Config>) -> Result<Self::Prepared, InputError>;

    /// Run and write the outputs into `ctx.out_dir`; returns `summary.json`'s content.
    fn run(
        prepared: Self::Prepared,
        loaded: &Loaded<Self::Config>,
        ctx: &RunContext,
    ) -> Result<serde_json::Value, SimError>;

    /// Whether a run of this config writes checkpoints (and so can pause at `--stop-after`
    /// and be resumed). Default: no.
    fn checkpoints(_config: &Self::Config) -> bool {
        false
    }

    /// A few lines for a person at a terminal, from the summary.
    fn describe(summary: &serde_json::Value) -> String;
}
