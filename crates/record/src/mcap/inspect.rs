//! Reading a run record back: `paradyn inspect` and CSV export of a topic.

use crate::{Error, Result};
use ::mcap::read::{ChunkFlattener, Options};
use ::mcap::records::Record;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

/// One channel of an MCAP file, as [`inspect`] reports it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ChannelSummary {
    pub id: u16,
    pub topic: String,
    /// Schema name, empty if the channel has no schema.
    pub schema_name: String,
    pub schema_encoding: String,
    pub message_encoding: String,
    pub message_count: u64,
    /// First and last log time of the channel's messages, ns; `None` without messages.
    pub first_log_time_ns: Option<u64>,
    pub last_log_time_ns: Option<u64>,
}

/// What [`inspect`] found in an MCAP file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Summary {
    pub path: PathBuf,
    /// Channels sorted by topic, then id.
    pub channels: Vec<ChannelSummary>,
    pub message_count: u64,
    /// Earliest and latest message log time over all channels, ns.
    pub start_ns: Option<u64>,
    pub end_ns: Option<u64>,
    /// Metadata records in file order: name and entries.
    pub metadata: Vec<(String, BTreeMap<String, String>)>,
    /// Attachment names in file order.
    pub attachments: Vec<String>,
    /// The file ends in a summary section and footer (it was finished).
    pub finished: bool,
    /// When the data section could not be read to its end (a truncated file from a killed
    /// run), why; everything before that point is reported above.
    pub truncated: Option<String>,
}

impl Summary {
    /// The file is damaged (a CRC mismatch, or an unreadable record in a finished file), not
    /// merely cut short by a killed run.
    pub fn is_corrupt(&self) -> bool {
        self.truncated.as_deref().is_some_and(is_corrupt)
    }

    /// Names of the metadata records.
    pub fn metadata_names(&self) -> Vec<&str> {
        self.metadata.iter().map(|(n, _)| n.as_str()).collect()
    }

    /// The channel with `topic`, if any.
    pub fn channel(&self, topic: &str) -> Option<&ChannelSummary> {
        self.channels.iter().find(|c| c.topic == topic)
    }

    /// The record's clock epoch (ns since the Unix epoch) from its [`super::TIME_METADATA`]
    /// record; 0 without one.
    pub fn epoch_ns(&self) -> u64 {
        epoch_of(self.metadata.iter().map(|(n, e)| (n.as_str(), e)))
    }

    /// Duration between first and last message, seconds.
    pub fn duration_s(&self) -> f64 {
        match (self.start_ns, self.end_ns) {
            (Some(a), Some(b)) => (b - a) as f64 * 1e-9,
            _ => 0.0,
        }
    }
}

impl std::fmt::Display for Summary {
    /// The report `paradyn inspect` prints.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "file: {}", self.path.display())?;
        let state = match (&self.truncated, self.finished) {
            (Some(why), _) if is_corrupt(why) => why.clone(),
            (Some(why), _) => format!("truncated ({why})"),
            (None, true) => "finished (summary, indexes, CRCs)".to_string(),
            (None, false) => "not finished (no summary section)".to_string(),
        };
        writeln!(f, "state: {state}")?;
        writeln!(f, "messages: {}", self.message_count)?;
        let epoch = self.epoch_ns();
        if epoch > 0 {
            writeln!(
                f,
                "release time: {} (times below are since release)",
                crate::rundir::rfc3339_utc(epoch / 1_000_000_000)
            )?;
        }
        match (self.start_ns, self.end_ns) {
            (Some(a), Some(b)) => writeln!(
                f,
                "time: {:.6} s .. {:.6} s ({:.6} s)",
                a.saturating_sub(epoch) as f64 * 1e-9,
                b.saturating_sub(epoch) as f64 * 1e-9,
                self.duration_s()
            )?,
            _ => writeln!(f, "time: no messages")?,
        }
        writeln!(f, "channels: {}", self.channels.len())?;
        for c in &self.channels {
            writeln!(
                f,
                "  {:<24} {:>8} msgs  {} ({}, {})",
                c.topic, c.message_count, c.schema_name, c.message_encoding, c.schema_encoding
            )?;
        }
        writeln!(f, "metadata: {}", self.metadata_names().join(", "))?;
        if !self.attachments.is_empty() {
            writeln!(f, "attachments: {}", self.attachments.join(", "))?;
        }
        Ok(())
    }
}

fn read_file(path: &Path) -> Result<Vec<u8>> {
    let bytes = std::fs::read(path).map_err(Error::io(path))?;
    if !bytes.starts_with(::mcap::MAGIC) {
        return Err(Error::NotMcap {
            path: path.to_path_buf(),
            reason: "the file does not start with the MCAP magic bytes".into(),
        });
    }
    Ok(bytes)
}

/// Walks the data section, handing every record (chunk contents flattened) to `visit`.
/// Returns `(finished, truncated)`: whether a summary/footer is present, and the reason the
/// walk stopped early if it did. Chunk CRCs are checked.
fn walk<'a>(
    path: &Path,
    bytes: &'a [u8],
    mut visit: impl FnMut(Record<'a>) -> Result<()>,
) -> Result<(bool, Option<String>)> {
    let finished = bytes.len() >= 2 * ::mcap::MAGIC.len()
        && bytes.ends_with(::mcap::MAGIC)
        && matches!(::mcap::Summary::read(bytes), Ok(Some(_)));
    let options = Options::IgnoreEndMagic | Options::ValidateChunkCrcs;
    let reader = ChunkFlattener::new_with_options(bytes, options).map_err(|e| Error::NotMcap {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    for record in reader {
        match record {
            Ok(Record::DataEnd(_)) => return Ok((finished, None)),
            Ok(r) => visit(r)?,
            Err(e) => {
                // A CRC mismatch is damage; so is any error in a file that was finished (it
                // cannot have been cut short by a killed run).
                let crc = matches!(
                    e,
                    ::mcap::McapError::BadChunkCrc { .. }
                        | ::mcap::McapError::BadDataCrc { .. }
                        | ::mcap::McapError::BadAttachmentCrc { .. }
                        | ::mcap::McapError::BadSummaryCrc { .. }
                );
                let why = if crc || finished {
                    format!("{CORRUPT}: {e}")
                } else {
                    e.to_string()
                };
                return Ok((finished, Some(why)));
            }
        }
    }
    Ok((finished, None))
}

/// How [`walk`] starts the reason of a damaged (not merely cut short) file.
const CORRUPT: &str = "corrupt";

/// Whether a reason from [`walk`] is damage (a CRC mismatch, or an unreadable record in a
/// finished file) rather than the end of a file cut short.
pub fn is_corrupt(reason: &str) -> bool {
    reason.starts_with(CORRUPT)
}

/// Hand the first `n` messages of the MCAP file at `path` to `visit` (topic, log time,
/// data), in the order they were written, without copying them (a file cut short by a
/// killed run is read up to its last complete chunk). Fewer than `n` is [`Error::NotMcap`]
/// naming how many there were.
pub(crate) fn for_each_message(
    path: &Path,
    n: u64,
    mut visit: impl FnMut(&str, u64, &[u8]) -> Result<()>,
) -> Result<()> {
    let bytes = read_file(path)?;
    let mut topics: BTreeMap<u16, String> = BTreeMap::new();
    let mut seen = 0u64;
    walk(path, &bytes, |record| {
        match record {
            Record::Channel(ch) => {
                topics.insert(ch.id, ch.topic);
            }
            Record::Message { header, data } if seen < n => {
                let topic = topics
                    .get(&header.channel_id)
                    .ok_or_else(|| Error::NotMcap {
                        path: path.to_path_buf(),
                        reason: format!("message on unknown channel {}", header.channel_id),
                    })?;
                visit(topic, header.log_time, &data)?;
                seen += 1;
            }
            _ => {}
        }
        Ok(())
    })?;
    if seen < n {
        return Err(Error::NotMcap {
            path: path.to_path_buf(),
            reason: format!("holds {seen} messages, {n} expected"),
        });
    }
    Ok(())
}

/// Summarises the MCAP file at `path`. A missing file is [`Error::Io`]; a file that is not
/// MCAP is [`Error::NotMcap`]. A file cut short (a killed run) is reported with
/// [`Summary::truncated`] set, not as an error, so its contents can still be inspected.
pub fn inspect(path: impl AsRef<Path>) -> Result<Summary> {
    let path = path.as_ref();
    let bytes = read_file(path)?;
    let mut schemas: BTreeMap<u16, (String, String)> = BTreeMap::new();
    let mut channels: BTreeMap<u16, ChannelSummary> = BTreeMap::new();
    let mut metadata = Vec::new();
    let mut attachments = Vec::new();
    let mut saw_header = false;
    let (finished, truncated) = walk(path, &bytes, |record| {
        match record {
            Record::Header(_) => saw_header = true,
            Record::Schema { header, .. } => {
                schemas.insert(header.id, (header.name, header.encoding));
            }
            Record::Channel(ch) => {
                let (schema_name, schema_encoding) =
                    schemas.get(&ch.schema_id).cloned().unwrap_or_default();
                channels.entry(ch.id).or_insert(ChannelSummary {
                    id: ch.id,
                    topic: ch.topic,
                    schema_name,
                    schema_encoding,
                    message_encoding: ch.message_encoding,
                    message_count: 0,
                    first_log_time_ns: None,
                    last_log_time_ns: None,
                });
            }
            Record::Message { header, .. } => {
                let ch = channels
                    .get_mut(&header.channel_id)
                    .ok_or_else(|| Error::NotMcap {
                        path: path.to_path_buf(),
                        reason: format!("message on unknown channel {}", header.channel_id),
                    })?;
                ch.message_count += 1;
                let t = header.log_time;
                ch.first_log_time_ns = Some(ch.first_log_time_ns.map_or(t, |f| f.min(t)));
                ch.last_log_time_ns = Some(ch.last_log_time_ns.map_or(t, |l| l.max(t)));
            }
            Record::Metadata(m) => metadata.push((m.name, m.metadata)),
            Record::Attachment { header, .. } => attachments.push(header.name),
            _ => {}
        }
        Ok(())
    })?;
    if !saw_header {
        return Err(Error::NotMcap {
            path: path.to_path_buf(),
            reason: truncated.unwrap_or_else(|| "no header record".into()),
        });
    }
    let mut channels: Vec<ChannelSummary> = channels.into_values().collect();
    channels.sort_by(|a, b| a.topic.cmp(&b.topic).then(a.id.cmp(&b.id)));
    let message_count = channels.iter().map(|c| c.message_count).sum();
    let start_ns = channels.iter().filter_map(|c| c.first_log_time_ns).min();
    let end_ns = channels.iter().filter_map(|c| c.last_log_time_ns).max();
    Ok(Summary {
        path: path.to_path_buf(),
        channels,
        message_count,
        start_ns,
        end_ns,
        metadata,
        attachments,
        finished,
        truncated,
    })
}

/// The entries of the first metadata record called `name` (e.g. `"config"`), if any.
pub fn read_metadata(
    path: impl AsRef<Path>,
    name: &str,
) -> Result<Option<BTreeMap<String, String>>> {
    Ok(inspect(path)?
        .metadata
        .into_iter()
        .find(|(n, _)| n == name)
        .map(|(_, m)| m))
}

/// The data of the last attachment called `name` (e.g. a checkpoint), if any.
pub fn read_attachment(path: impl AsRef<Path>, name: &str) -> Result<Option<Vec<u8>>> {
    let path = path.as_ref();
    let bytes = read_file(path)?;
    let mut found = None;
    walk(path, &bytes, |record| {
        if let Record::Attachment { header, data, .. } = record {
            if header.name == name {
                found = Some(data.into_owned());
            }
        }
        Ok(())
    })?;
    Ok(found)
}

/// A JSON value that keeps object keys in file order (serde_json's `Value` sorts them unless
/// its `preserve_order` feature is on, which would change every crate's JSON maps).
enum Json {
    Null,
    Bool(bool),
    Num(String),
    Str(String),
    Arr(Vec<Json>),
    Obj(Vec<(String, Json)>),
}

impl<'de> serde::Deserialize<'de> for Json {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = Json;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("any JSON value")
            }
            fn visit_unit<E>(self) -> std::result::Result<Json, E> {
                Ok(Json::Null)
            }
            fn visit_none<E>(self) -> std::result::Result<Json, E> {
                Ok(Json::Null)
            }
            fn visit_bool<E>(self, b: bool) -> std::result::Result<Json, E> {
                Ok(Json::Bool(b))
            }
            fn visit_i64<E>(self, n: i64) -> std::result::Result<Json, E> {
                Ok(Json::Num(n.to_string()))
            }
            fn visit_u64<E>(self, n: u64) -> std::result::Result<Json, E> {
                Ok(Json::Num(n.to_string()))
            }
            fn visit_f64<E>(self, x: f64) -> std::result::Result<Json, E> {
                // Shortest round-trip text, as in the CSV writer.
                Ok(Json::Num(crate::csv::format_f64(x)))
            }
            fn visit_str<E>(self, s: &str) -> std::result::Result<Json, E> {
                Ok(Json::Str(s.to_string()))
            }
            fn visit_string<E>(self, s: String) -> std::result::Result<Json, E> {
                Ok(Json::Str(s))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> std::result::Result<Json, A::Error> {
                let mut v = Vec::new();
                while let Some(x) = seq.next_element()? {
                    v.push(x);
                }
                Ok(Json::Arr(v))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut map: A,
            ) -> std::result::Result<Json, A::Error> {
                let mut v = Vec::new();
                while let Some((k, x)) = map.next_entry::<String, Json>()? {
                    v.push((k, x));
                }
                Ok(Json::Obj(v))
            }
        }
        d.deserialize_any(V)
    }
}

/// Flattens a JSON value into `(column, cell)` pairs in message order: nested objects as
/// `a.b`, arrays as `a[0]`, `a[1]`, ...; strings unquoted, `null` empty.
fn flatten(prefix: &str, v: &Json, out: &mut Vec<(String, String)>) {
    match v {
        Json::Obj(o) => {
            for (k, v) in o {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&key, v, out);
            }
        }
        Json::Arr(a) => {
            for (i, v) in a.iter().enumerate() {
                flatten(&format!("{prefix}[{i}]"), v, out);
            }
        }
        Json::Null => out.push((prefix.to_string(), String::new())),
        Json::Bool(b) => out.push((prefix.to_string(), b.to_string())),
        Json::Num(n) => out.push((prefix.to_string(), n.clone())),
        Json::Str(s) => out.push((prefix.to_string(), s.clone())),
    }
}

/// The epoch of the first [`super::TIME_METADATA`] record among `records` (0: none).
fn epoch_of<'a>(mut records: impl Iterator<Item = (&'a str, &'a BTreeMap<String, String>)>) -> u64 {
    records
        .find(|(n, _)| *n == super::TIME_METADATA)
        .and_then(|(_, e)| e.get("epoch_ns")?.parse().ok())
        .unwrap_or(0)
}

/// Writes the messages of `topic` as CSV to `out`: a `log_time_s` column (seconds since the
/// record's epoch, i.e. since release, when it has one), then one column per
/// flattened JSON field. The header comes from the first message; a later message's field
/// missing from it is left empty and fields not in the header are dropped. Returns the number
/// of rows written. An unknown topic is [`Error::UnknownTopic`], listing the topics present.
///
/// A damaged file ([`is_corrupt`]) is an error (after the rows before the damage were written);
/// so is a file cut short before any row. [`export_topic_csv_lenient`] accepts both.
pub fn export_topic_csv(path: impl AsRef<Path>, topic: &str, out: impl Write) -> Result<u64> {
    let path = path.as_ref();
    let (rows, damage) = export_topic_csv_lenient(path, topic, out)?;
    match damage {
        Some(why) if rows == 0 || is_corrupt(&why) => Err(Error::NotMcap {
            path: path.to_path_buf(),
            reason: format!("{why} (after {rows} rows)"),
        }),
        _ => Ok(rows),
    }
}

/// [`export_topic_csv`] that writes what can be read of a damaged or truncated file and
/// returns, with the row count, why the file could not be read to its end.
pub fn export_topic_csv_lenient(
    path: impl AsRef<Path>,
    topic: &str,
    out: impl Write,
) -> Result<(u64, Option<String>)> {
    let path = path.as_ref();
    let bytes = read_file(path)?;
    let mut out = std::io::BufWriter::new(out);
    let mut topics: BTreeMap<u16, String> = BTreeMap::new();
    let mut wanted: Vec<u16> = Vec::new();
    let mut header: Option<Vec<String>> = None;
    let mut rows = 0u64;
    let mut row: Vec<(String, String)> = Vec::new();
    let mut epoch = 0u64;
    // A message that does not decode is damage found before its chunk's CRC was checked (the
    // reader hands a chunk's records over as it reads them): stop there, as at a bad CRC.
    let mut undecodable: Option<String> = None;
    let walked = walk(path, &bytes, |record| {
        match record {
            Record::Metadata(m) if m.name == super::TIME_METADATA => {
                epoch = epoch_of(std::iter::once((m.name.as_str(), &m.metadata)));
            }
            Record::Channel(ch) => {
                if ch.topic == topic && !wanted.contains(&ch.id) {
                    wanted.push(ch.id);
                }
                topics.insert(ch.id, ch.topic);
            }
            Record::Message { header: mh, data } if wanted.contains(&mh.channel_id) => {
                let value: Json = serde_json::from_slice(&data).map_err(|e| {
                    let why = format!("message {} on `{topic}` is not JSON: {e}", mh.sequence);
                    undecodable = Some(format!("{CORRUPT}: {why}"));
                    Error::NotMcap {
                        path: path.to_path_buf(),
                        reason: why,
                    }
                })?;
                row.clear();
                flatten("", &value, &mut row);
                let cols = header.get_or_insert_with(|| {
                    let mut h = vec!["log_time_s".to_string()];
                    h.extend(row.iter().map(|(k, _)| k.clone()));
                    h
                });
                if rows == 0 {
                    crate::csv::write_record(&mut out, cols.iter().map(String::as_str))?;
                }
                let time = crate::csv::format_f64(mh.log_time.saturating_sub(epoch) as f64 * 1e-9);
                let lookup: BTreeMap<&str, &str> =
                    row.iter().map(|(k, v)| (k.as_str(), v.as_str())).collect();
                let cells = std::iter::once(time.as_str()).chain(
                    cols[1..]
                        .iter()
                        .map(|c| lookup.get(c.as_str()).copied().unwrap_or("")),
                );
                crate::csv::write_record(&mut out, cells)?;
                rows += 1;
            }
            _ => {}
        }
        Ok(())
    });
    let truncated = match (walked, undecodable) {
        (_, Some(why)) => Some(why),
        (Ok((_, truncated)), None) => truncated,
        (Err(e), None) => return Err(e),
    };
    if wanted.is_empty() {
        let mut available: Vec<&str> = topics.values().map(String::as_str).collect();
        available.sort_unstable();
        available.dedup();
        return Err(Error::UnknownTopic {
            path: path.to_path_buf(),
            topic: topic.to_string(),
            available: if available.is_empty() {
                "none".into()
            } else {
                available.join(", ")
            },
        });
    }
    out.flush()?;
    Ok((rows, truncated))
}
