//! The MCAP record of a run, opened and logged to the same way by every command: [`create`]
//! makes `run.mcap` in the output directory with its clock and the resolved configuration as
//! metadata; [`RunLog`] is its `/log` channel (Foxglove `Log` messages stamped on the record's
//! clock). Channels of a command's own (flight state, fluid diagnostics) are added to the
//! recorder between the two; `McapRecorder::finish` closes it (a `record::Error` converts
//! into [`SimError::Output`] with `?`).

use paradyn_record::mcap::foxglove::{self, Log, LogLevel};
use paradyn_record::mcap::{ns_from_secs, ChannelId, McapRecorder};

use crate::{RunContext, SimError};

/// Create `run.mcap` in `ctx.out_dir`: its clock starts at `epoch_s` (Unix seconds; `None`:
/// 0, simulated time as it is), and it holds `resolved_toml` as its `paradyn.config` metadata.
pub fn create(
    ctx: &RunContext,
    resolved_toml: &str,
    epoch_s: Option<u64>,
) -> Result<McapRecorder, SimError> {
    let mut rec = McapRecorder::create(ctx.path("run.mcap"))?;
    if let Some(e) = epoch_s {
        rec.set_epoch(e)?;
    }
    rec.config_toml(resolved_toml)?;
    Ok(rec)
}

/// The `/log` channel of a record and the source its messages name.
#[derive(Debug, Clone, Copy)]
pub struct RunLog {
    channel: ChannelId,
    source: &'static str,
}

impl RunLog {
    /// Add `/log` to `rec`; messages name `source` (`paradyn.fluid`, ...).
    pub fn open(rec: &mut McapRecorder, source: &'static str) -> Result<Self, SimError> {
        Ok(Self {
            channel: rec.add_foxglove_channel("/log", foxglove::LOG)?,
            source,
        })
    }

    /// The `/log` channel already in a record, for messages naming `source`.
    pub fn shared(channel: ChannelId, source: &'static str) -> Self {
        Self { channel, source }
    }

    /// The channel.
    pub fn channel(&self) -> ChannelId {
        self.channel
    }

    /// Write a message at simulated time `t` (s). A log line that cannot be written is
    /// dropped: the record's own error surfaces at its next data write or at `finish`.
    pub fn write(&self, rec: &mut McapRecorder, t: f64, level: LogLevel, msg: &str) {
        let _ = rec.write(
            self.channel,
            ns_from_secs(t),
            &Log::new(rec.stamp(t), level, self.source, msg),
        );
    }
}
