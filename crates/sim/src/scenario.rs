//! The shape every command's scenario has: a typed configuration, a `prepare` step that reads
//! and checks every input (tables, meshes) before any output exists, a `run` step that returns
//! a typed summary, and [`launch`], the one sequence that runs a scenario for the binary, the
//! Python bindings and `paradyn resume` alike.

use paradyn_core::InputError;
use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::{config, ConfigSource, Loaded, RunContext, SimError, Validate};

/// One command's scenario.
pub trait Scenario {
    /// The command's name on the command line (`paradyn <NAME>`).
    const NAME: &'static str;
    /// One line of help for `paradyn --help`.
    const ABOUT: &'static str;
    /// Whether its runs can write checkpoints that `paradyn resume` continues (with
    /// [`Scenario::checkpoints`] saying which configurations do). Default: no.
    const RESUMABLE: bool = false;
    /// The configuration sections this command reads.
    type Config: DeserializeOwned + Serialize + Validate + Default;
    /// Everything the run needs, read and checked.
    type Prepared;
    /// `summary.json`: the run's figures (docs/outputs.md lists the keys).
    type Summary: Serialize;

    /// Read and check every input. No file is written here.
    fn prepare(loaded: &Loaded<Self::Config>) -> Result<Self::Prepared, InputError>;

    /// Run and write the outputs (and `summary.json`) into `ctx.out_dir`; returns the summary.
    fn run(
        prepared: Self::Prepared,
        loaded: &Loaded<Self::Config>,
        ctx: &RunContext,
    ) -> Result<Self::Summary, SimError>;

    /// Whether a run of this config writes checkpoints (and so can pause at `--stop-after`
    /// and be resumed). Default: no.
    fn checkpoints(_config: &Self::Config) -> bool {
        false
    }

    /// A few lines for a person at a terminal, from the summary.
    fn describe(summary: &Self::Summary) -> String;
}

/// Where a run's outputs go: the caller of [`launch`] (the binary, the Python bindings,
/// `resume`) decides, once the inputs are read and checked and before anything is written.
pub trait Host {
    /// Create (or reopen) the output directory, write `config.toml` (`resolved_toml`, the
    /// resolved configuration) unless resuming, and return the run's context. `checkpoints`:
    /// whether this configuration writes checkpoints.
    fn open(
        &mut self,
        command: &'static str,
        resolved_toml: &str,
        checkpoints: bool,
    ) -> Result<RunContext, SimError>;
}

/// A finished run, for its caller.
#[derive(Debug, Clone)]
pub struct Finished {
    /// `summary.json`'s content.
    pub summary: serde_json::Value,
    /// [`Scenario::describe`] of the summary.
    pub description: String,
}

/// Run scenario `S` with the configuration `src`: load and validate it, read the inputs
/// (input errors here, before anything is written), let `host` open the outputs, run, and
/// write `report.html`.
pub fn launch<S: Scenario>(src: &ConfigSource, host: &mut dyn Host) -> Result<Finished, SimError> {
    let loaded = config::load::<S::Config>(src)?;
    let prepared = S::prepare(&loaded)?;
    let ctx = host.open(
        S::NAME,
        &loaded.resolved_toml,
        S::checkpoints(&loaded.config),
    )?;
    let result = S::run(prepared, &loaded, &ctx);
    ctx.progress.finish();
    let summary = result?;
    let value = serde_json::to_value(&summary)
        .map_err(|e| SimError::Output(format!("summary.json: {e}")))?;
    crate::api::write_report(&ctx.out_dir, S::NAME, &value, &loaded.resolved_toml)?;
    Ok(Finished {
        description: S::describe(&summary),
        summary: value,
    })
}
