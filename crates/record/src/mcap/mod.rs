//! The run record: an MCAP file with JSON-encoded channels.
//!
//! Every channel has `message_encoding = "json"` and a schema with encoding `jsonschema`, so
//! Foxglove and the Python `mcap` reader open the file without paradyn. Foxglove well-known
//! types are in [`foxglove`]; plain numeric time series use [`schema_for_numbers`] or
//! [`schema_from_example`]. The resolved configuration goes in as MCAP metadata (by
//! convention name `"config"`, key `"toml"`).
//!
//! Log times are nanoseconds of simulated time since the start of the run (see
//! [`ns_from_secs`]), not wall-clock time.
//!
//! The file is written without compression (the workspace builds `mcap` without its
//! compression crates), in chunks of about 1 MiB with chunk, data and summary CRCs and the full
//! set of indexes. [`McapRecorder`] finishes the file (summary section, footer) in
//! [`McapRecorder::finish`] or, failing that, when it is dropped, so a run that returns early
//! with an error or unwinds from a panic still leaves a complete file. A process killed outright
//! (SIGKILL, power loss) leaves the chunks written so far; [`McapRecorder::flush`] bounds
//! what such a crash loses, and [`inspect`] still reads such a file.

pub mod foxglove;
mod inspect;

pub use inspect::{
    export_topic_csv, export_topic_csv_lenient, inspect, is_corrupt, read_attachment,
    read_metadata, ChannelSummary, Summary,
};

use crate::{Error, Result};
use ::mcap::records::{MessageHeader, Metadata};
use serde::Serialize;
use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Message encoding of every paradyn channel.
pub const MESSAGE_ENCODING: &str = "json";
/// Schema encoding of every paradyn channel.
pub const SCHEMA_ENCODING: &str = "jsonschema";
/// MCAP metadata record name under which the resolved config is stored (key [`CONFIG_KEY`]).
pub const CONFIG_METADATA: &str = "config";
/// Metadata record of the record's clock ([`McapRecorder::set_epoch`]).
pub const TIME_METADATA: &str = "paradyn.time";
/// Key of the TOML text in the [`CONFIG_METADATA`] record.
pub const CONFIG_KEY: &str = "toml";

/// Nanoseconds from seconds of simulated time, rounded to the nearest nanosecond.
/// Negative or NaN times map to 0 and times past `u64::MAX` ns saturate (MCAP log times are
/// unsigned).
pub fn ns_from_secs(t: f64) -> u64 {
    if t.is_nan() || t <= 0.0 {
        0
    } else {
        // `as` saturates for floats out of range.
        (t * 1e9).round() as u64
    }
}

/// A channel registered with [`McapRecorder::add_channel`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ChannelId(u16);

impl ChannelId {
    /// The MCAP channel id.
    pub fn raw(self) -> u16 {
        self.0
    }
}

/// Writes `run.mcap`. `Send`, so a recorder thread may own it.
pub struct McapRecorder {
    writer: Option<::mcap::Writer<BufWriter<File>>>,
    path: PathBuf,
    /// Next sequence number per channel (MCAP sequence numbers are per channel by convention).
    sequence: HashMap<u16, u32>,
    /// Reused serialisation buffer, so steady-state writes do not allocate.
    buf: Vec<u8>,
    /// Channel id per topic.
    topics: HashMap<String, u16>,
    /// Messages written so far.
    messages: u64,
    /// Added to every log time ([`Self::set_epoch`]), ns since the Unix epoch.
    epoch_ns: u64,
}

impl std::fmt::Debug for McapRecorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("McapRecorder")
            .field("path", &self.path)
            .field("finished", &self.writer.is_none())
            .finish_non_exhaustive()
    }
}

impl McapRecorder {
    /// Starts the file `path` and writes the MCAP header. The record goes to `path.partial`
    /// ([`crate::rundir::partial_path`]) until [`finish`](Self::finish) (also run on drop)
    /// renames it to `path`: a file under its final name is always a finished MCAP.
    pub fn create(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref().to_path_buf();
        let partial = crate::rundir::partial_path(&path);
        let file = File::create(&partial).map_err(Error::io(&partial))?;
        let options = ::mcap::WriteOptions::new()
            .compression(None)
            .profile("")
            .library(concat!("paradyn-record ", env!("CARGO_PKG_VERSION")));
        let writer = options
            .create(BufWriter::new(file))
            .map_err(|source| Error::McapWrite {
                path: path.clone(),
                source,
            })?;
        Ok(McapRecorder {
            writer: Some(writer),
            path,
            sequence: HashMap::new(),
            buf: Vec::with_capacity(4096),
            topics: HashMap::new(),
            messages: 0,
            epoch_ns: 0,
        })
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    fn mcap_err(&self) -> impl FnOnce(::mcap::McapError) -> Error + '_ {
        move |source| Error::McapWrite {
            path: self.path.clone(),
            source,
        }
    }

    fn writer(&mut self) -> Result<&mut ::mcap::Writer<BufWriter<File>>> {
        match self.writer.as_mut() {
            Some(w) => Ok(w),
            None => Err(Error::Finished {
                path: self.path.clone(),
            }),
        }
    }

    /// Registers a JSON channel on `topic` with schema `schema_name` (e.g.
    /// `foxglove.FrameTransform` or `paradyn.Payload`) described by `json_schema`.
    /// The schema text must be valid JSON. Registering the same topic and schema twice returns
    /// the same id.
    pub fn add_channel(
        &mut self,
        topic: &str,
        schema_name: &str,
        json_schema: &str,
    ) -> Result<ChannelId> {
        if topic.is_empty() || schema_name.is_empty() {
            return Err(Error::InvalidInput(format!(
                "channel topic `{topic}` and schema name `{schema_name}` must be non-empty"
            )));
        }
        if let Err(e) = serde_json::from_str::<serde_json::Value>(json_schema) {
            return Err(Error::InvalidInput(format!(
                "schema `{schema_name}` for topic `{topic}` is not valid JSON: {e}"
            )));
        }
        let path = self.path.clone();
        let err = move |source| Error::McapWrite { path, source };
        let w = self.writer()?;
        let schema_id = w
            .add_schema(schema_name, SCHEMA_ENCODING, json_schema.as_bytes())
            .map_err(err.clone())?;
        let id = w
            .add_channel(schema_id, topic, MESSAGE_ENCODING, &BTreeMap::new())
            .map_err(err)?;
        self.topics.insert(topic.to_string(), id);
        Ok(ChannelId(id))
    }

    /// Registers a channel with one of the [`foxglove`] schemas.
    pub fn add_foxglove_channel(
        &mut self,
        topic: &str,
        schema: foxglove::SchemaDef,
    ) -> Result<ChannelId> {
        self.add_channel(topic, schema.name, schema.json_schema)
    }

    /// Serialises `message` as JSON and writes it at `log_time_ns` (also used as publish
    /// time). Non-finite floats become JSON `null` (serde_json's rule), which Foxglove plots
    /// as a gap.
    pub fn write<T: Serialize + ?Sized>(
        &mut self,
        channel: ChannelId,
        log_time_ns: u64,
        message: &T,
    ) -> Result<()> {
        let mut buf = std::mem::take(&mut self.buf);
        buf.clear();
        let res = serde_json::to_writer(&mut buf, message)
            .map_err(Error::from)
            .and_then(|()| self.write_json_bytes(channel, log_time_ns, &buf));
        self.buf = buf;
        res
    }

    /// Put the record on a real clock: every later log time (simulated time since release)
    /// is written `epoch_s` seconds after the Unix epoch, so Foxglove shows the release time
    /// instead of 1970. Writes the metadata record [`TIME_METADATA`] (`epoch_ns`,
    /// `release_time_utc`), which the CSV export reads to give times since release again.
    /// Call it before the first message.
    pub fn set_epoch(&mut self, epoch_s: u64) -> Result<()> {
        self.epoch_ns = epoch_s.saturating_mul(1_000_000_000);
        let mut entries = BTreeMap::new();
        entries.insert("epoch_ns".to_string(), self.epoch_ns.to_string());
        entries.insert(
            "release_time_utc".to_string(),
            crate::rundir::rfc3339_utc(epoch_s),
        );
        self.metadata(TIME_METADATA, entries)
    }

    /// The epoch of the record's clock, ns since the Unix epoch (0 unless set).
    pub fn epoch_ns(&self) -> u64 {
        self.epoch_ns
    }

    /// A Foxglove timestamp on the record's clock for simulated time `t_s`.
    pub fn stamp(&self, t_s: f64) -> foxglove::Time {
        foxglove::Time::from_ns(self.epoch_ns + ns_from_secs(t_s))
    }

    /// Writes an already serialised JSON message at `log_time_ns` after the epoch.
    pub fn write_json_bytes(
        &mut self,
        channel: ChannelId,
        log_time_ns: u64,
        json: &[u8],
    ) -> Result<()> {
        self.write_raw(channel, self.epoch_ns + log_time_ns, json)
    }

    fn write_raw(&mut self, channel: ChannelId, log_time_ns: u64, json: &[u8]) -> Result<()> {
        let seq = self.sequence.entry(channel.0).or_insert(0);
        let header = MessageHeader {
            channel_id: channel.0,
            sequence: *seq,
            log_time: log_time_ns,
            publish_time: log_time_ns,
        };
        *seq = seq.wrapping_add(1);
        self.messages += 1;
        let path = self.path.clone();
        self.writer()?
            .write_to_known_channel(&header, json)
            .map_err(|source| Error::McapWrite { path, source })
    }

    /// Messages written so far (a checkpoint stores it, see [`Self::copy_messages`]).
    pub fn messages_written(&self) -> u64 {
        self.messages
    }

    /// Write the first `n` messages of the MCAP file `from` again, in order, with their log
    /// times, each on this recorder's channel of the same topic (registered beforehand): a
    /// resumed run rebuilds its record up to its checkpoint, so the record has no gap and no
    /// duplicate. The per-channel sequence numbers come out as the first run wrote them.
    pub fn copy_messages(&mut self, from: &Path, n: u64) -> Result<()> {
        inspect::for_each_message(from, n, |topic, log_time_ns, data| {
            let Some(&id) = self.topics.get(topic) else {
                return Err(Error::InvalidInput(format!(
                    "{}: topic `{topic}` has no channel in the new record",
                    from.display()
                )));
            };
            // The stored log times are already on the record's clock.
            self.write_raw(ChannelId(id), log_time_ns, data)
        })
    }

    /// Writes a metadata record `name` with string entries (the config: name
    /// [`CONFIG_METADATA`], key [`CONFIG_KEY`]).
    pub fn metadata(&mut self, name: &str, entries: BTreeMap<String, String>) -> Result<()> {
        let record = Metadata {
            name: name.to_string(),
            metadata: entries,
        };
        let path = self.path.clone();
        self.writer()?
            .write_metadata(&record)
            .map_err(|source| Error::McapWrite { path, source })
    }

    /// Stores the resolved configuration TOML as metadata `config` / `toml`.
    pub fn config_toml(&mut self, toml_text: &str) -> Result<()> {
        let mut entries = BTreeMap::new();
        entries.insert(CONFIG_KEY.to_string(), toml_text.to_string());
        self.metadata(CONFIG_METADATA, entries)
    }

    /// Writes an attachment (e.g. a bincode checkpoint, media type
    /// `application/x-paradyn-checkpoint`).
    pub fn attach(
        &mut self,
        name: &str,
        media_type: &str,
        log_time_ns: u64,
        data: &[u8],
    ) -> Result<()> {
        let attachment = ::mcap::Attachment {
            log_time: log_time_ns,
            create_time: log_time_ns,
            name: name.to_string(),
            media_type: media_type.to_string(),
            data: std::borrow::Cow::Borrowed(data),
        };
        let path = self.path.clone();
        self.writer()?
            .attach(&attachment)
            .map_err(|source| Error::McapWrite { path, source })
    }

    /// Closes the current chunk and flushes it to the OS, so a later crash loses nothing
    /// written before this call (the file then lacks only its summary).
    pub fn flush(&mut self) -> Result<()> {
        let path = self.path.clone();
        self.writer()?
            .flush()
            .map_err(|source| Error::McapWrite { path, source })
    }

    /// Writes the summary section (schemas, channels, statistics, chunk/metadata/attachment
    /// indexes, summary offsets), the footer and the closing magic, then flushes the file.
    /// Idempotent: a second call does nothing. Afterwards writes fail with
    /// [`Error::Finished`].
    pub fn finish(&mut self) -> Result<()> {
        let Some(mut writer) = self.writer.take() else {
            return Ok(());
        };
        writer.finish().map_err(self.mcap_err())?;
        let mut buffered = writer.into_inner();
        buffered.flush().map_err(Error::io(&self.path))?;
        let file = buffered
            .into_inner()
            .map_err(|e| Error::io(&self.path)(e.into_error()))?;
        // Not sync_all: durability against power loss is not worth an fsync per run here.
        drop(file);
        let partial = crate::rundir::partial_path(&self.path);
        std::fs::rename(&partial, &self.path).map_err(Error::io(&self.path))
    }

    /// True once [`finish`](Self::finish) has run.
    pub fn is_finished(&self) -> bool {
        self.writer.is_none()
    }
}

impl Drop for McapRecorder {
    /// Finishes the file if the owner did not, so early returns, `?` and panics that unwind
    /// still leave a valid MCAP. Errors cannot be reported from here; call `finish` to see them.
    fn drop(&mut self) {
        let _ = self.finish();
    }
}

/// A JSON Schema for a flat object of numbers: `{"title": title, "type": "object",
/// "properties": {field: {"type": "number"}}}`. A field name ending in `[]` (e.g.
/// `"position_m[]"`) is an array of numbers named without the brackets.
pub fn schema_for_numbers(title: &str, fields: &[&str]) -> String {
    let mut props = serde_json::Map::new();
    for f in fields {
        let (name, schema) = match f.strip_suffix("[]") {
            Some(name) => (
                name,
                serde_json::json!({"type": "array", "items": {"type": "number"}}),
            ),
            None => (*f, serde_json::json!({"type": "number"})),
        };
        props.insert(name.to_string(), schema);
    }
    serde_json::json!({"title": title, "type": "object", "properties": props}).to_string()
}

/// A JSON Schema derived from an example message: numbers become `number` (`integer` for
/// integers), strings `string`, booleans `boolean`, arrays take the schema of their first
/// element, objects recurse; `null` (e.g. a NaN float) becomes `number`, since paradyn's
/// nulls are non-finite floats.
pub fn schema_from_example<T: Serialize + ?Sized>(title: &str, example: &T) -> Result<String> {
    fn schema(v: &serde_json::Value) -> serde_json::Value {
        use serde_json::{json, Value};
        match v {
            Value::Null => json!({"type": "number"}),
            Value::Bool(_) => json!({"type": "boolean"}),
            Value::Number(n) if n.is_f64() => json!({"type": "number"}),
            Value::Number(_) => json!({"type": "integer"}),
            Value::String(_) => json!({"type": "string"}),
            Value::Array(a) => match a.first() {
                Some(first) => json!({"type": "array", "items": schema(first)}),
                None => json!({"type": "array"}),
            },
            Value::Object(o) => {
                let props: serde_json::Map<String, Value> =
                    o.iter().map(|(k, v)| (k.clone(), schema(v))).collect();
                json!({"type": "object", "properties": props})
            }
        }
    }
    let value = serde_json::to_value(example)?;
    let mut s = schema(&value);
    if let Some(obj) = s.as_object_mut() {
        obj.insert("title".into(), serde_json::Value::String(title.to_string()));
    }
    Ok(s.to_string())
}

#[cfg(test)]
mod tests;
