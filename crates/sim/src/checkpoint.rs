//! Checkpoints of a run and `paradyn resume` (issue 12).
//!
//! A run directory holds at most one checkpoint, `checkpoint.bin`: the latest, replaced
//! atomically (written to a temporary name, then renamed) so a crash never leaves a
//! half-written one. Its container is [`paradyn_record::checkpoint`] (magic, format version,
//! length, CRC-32, bincode 2); inside is an [`Envelope`]: the command, the CRC-32 of the run's
//! `config.toml` (a resumed run refuses an edited config), the simulated time and the
//! scenario's own state, itself a checkpoint container of the scenario's type.
//!
//! When checkpoints are written: every `output.checkpoint_interval_s` of simulated time, on
//! SIGINT / SIGTERM / SIGHUP, and at `--stop-after` (a deliberate pause); the latest stays
//! when a run diverges. A run that finishes removes its checkpoint. Which commands write
//! them: [`crate::commands::resumable`].

use std::path::Path;

use paradyn_core::InputError;
use paradyn_record::checkpoint::{crc32, decode_checkpoint, encode_checkpoint};
use serde::{de::DeserializeOwned, Deserialize, Serialize};

use crate::{RunContext, SimError};

/// File name of a run's checkpoint.
pub const FILE: &str = "checkpoint.bin";

/// What `checkpoint.bin` holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Envelope {
    /// The command of the run (`drop`).
    pub command: String,
    /// CRC-32 of the run's `config.toml` when the checkpoint was written.
    pub config_crc: u32,
    /// Simulated time of the checkpoint, s.
    pub t_s: f64,
    /// The scenario's state: a checkpoint container of the scenario's own type.
    pub payload: Vec<u8>,
}

/// Write the checkpoint of `command` at simulated time `t_s` with the scenario's `state`
/// into the run directory of `ctx` (replacing the previous one atomically).
pub fn write(
    ctx: &RunContext,
    command: &str,
    config_toml: &str,
    t_s: f64,
    state: &impl Serialize,
) -> Result<(), SimError> {
    write_envelope(ctx, &envelope(command, config_toml, t_s, state)?)
}

/// The checkpoint of `state` at `t_s`, in memory (kept, for example, as the last state
/// before a fault, and written with [`write_envelope`] if one comes).
pub fn envelope(
    command: &str,
    config_toml: &str,
    t_s: f64,
    state: &impl Serialize,
) -> Result<Envelope, SimError> {
    Ok(Envelope {
        command: command.to_string(),
        config_crc: crc32(config_toml.as_bytes()),
        t_s,
        payload: encode_checkpoint(state)?,
    })
}

/// Write a checkpoint made by [`envelope`] as the run's checkpoint (atomically).
pub fn write_envelope(ctx: &RunContext, env: &Envelope) -> Result<(), SimError> {
    paradyn_record::checkpoint::write_checkpoint(ctx.path(FILE), env).map_err(SimError::from)
}

/// Remove the checkpoint of a finished run (none is fine).
pub fn remove(ctx: &RunContext) -> Result<(), SimError> {
    match std::fs::remove_file(ctx.path(FILE)) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(SimError::Output(format!(
            "cannot remove {}: {e}",
            ctx.path(FILE).display()
        ))),
        _ => Ok(()),
    }
}

/// Read and check the checkpoint of the run directory `dir` against its `config.toml`
/// (`config_toml`): a missing, foreign, truncated or corrupted file, a command that does not
/// resume (not in `resumable`), or an edited config is an input error naming the file.
pub fn read(dir: &Path, config_toml: &str, resumable: &[&str]) -> Result<Envelope, InputError> {
    let path = dir.join(FILE);
    let name = path.display().to_string();
    let bytes = std::fs::read(&path).map_err(|e| {
        InputError::new(
            &name,
            if e.kind() == std::io::ErrorKind::NotFound {
                "no checkpoint: the run finished, or was killed before its first checkpoint"
                    .to_string()
            } else {
                format!("cannot read: {e}")
            },
        )
    })?;
    let env: Envelope = decode_checkpoint(&bytes, &path).map_err(|e| plain(&name, e))?;
    if !resumable.contains(&env.command.as_str()) {
        return Err(InputError::new(
            &name,
            format!(
                "a checkpoint of `{}`, which does not resume (resumable: {})",
                env.command,
                resumable.join(", ")
            ),
        ));
    }
    if env.config_crc != crc32(config_toml.as_bytes()) {
        return Err(InputError::new(
            &name,
            "the run's config.toml has changed since the checkpoint; a resumed run must use \
             the config it started with",
        ));
    }
    Ok(env)
}

/// The scenario state of an envelope read by [`read`] from `dir`.
pub fn state<T: DeserializeOwned>(env: &Envelope, dir: &Path) -> Result<T, InputError> {
    let path = dir.join(FILE);
    decode_checkpoint(&env.payload, &path).map_err(|e| plain(&path.display().to_string(), e))
}

/// The record error's message without its path (the key names the file already).
fn plain(name: &str, e: paradyn_record::Error) -> InputError {
    let msg = e.to_string();
    let msg = msg
        .strip_prefix(name)
        .map(|m| m.trim_start_matches([':', ' ']).to_string())
        .unwrap_or(msg);
    InputError::new(name, msg)
}
