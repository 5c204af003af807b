//! Reading MCAP files back: channel summaries and decoded JSON messages (for tests and
//! checks; the files are read whole into memory).

use std::collections::BTreeMap;
use std::path::Path;

use crate::OutputError;

/// One channel of an MCAP file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelSummary {
    /// Channel id.
    pub id: u16,
    /// Topic name.
    pub topic: String,
    /// Name of the channel's schema (empty if it has none).
    pub schema_name: String,
    /// Encoding of the schema, e.g. `jsonschema`.
    pub schema_encoding: String,
    /// Encoding of the messages, e.g. `json`.
    pub message_encoding: String,
    /// Number of messages on the channel.
    pub message_count: u64,
}

/// One schema of an MCAP file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SchemaSummary {
    /// Schema id.
    pub id: u16,
    /// Schema name.
    pub name: String,
    /// Schema encoding.
    pub encoding: String,
    /// Schema data (lossily decoded as UTF-8).
    pub data: String,
}

/// What an MCAP file holds.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct McapSummary {
    /// Channels, by id.
    pub channels: Vec<ChannelSummary>,
    /// Schemas, by id.
    pub schemas: Vec<SchemaSummary>,
    /// Total number of messages.
    pub message_count: u64,
    /// Smallest and largest log time (ns), if there is a message.
    pub time_range: Option<(u64, u64)>,
    /// Whether the file has a summary section (this crate always writes one).
    pub has_summary: bool,
}

impl McapSummary {
    /// The channel of `topic` (the first, if several share it).
    pub fn channel(&self, topic: &str) -> Option<&ChannelSummary> {
        self.channels.iter().find(|c| c.topic == topic)
    }
}

/// A decoded JSON message.
#[derive(Debug, Clone, PartialEq)]
pub struct JsonMessage {
    /// Log time (ns).
    pub log_time: u64,
    /// Publish time (ns).
    pub publish_time: u64,
    /// Sequence number within the channel.
    pub sequence: u32,
    /// The message.
    pub value: serde_json::Value,
}

fn read_bytes(path: &Path) -> Result<Vec<u8>, OutputError> {
    std::fs::read(path).map_err(|e| OutputError::io("read", path, e))
}

fn mcap_err(path: &Path) -> impl Fn(::mcap::McapError) -> OutputError + '_ {
    move |source| OutputError::Mcap {
        path: path.to_path_buf(),
        source,
    }
}

/// Records a channel (and its schema) the first time it is seen.
fn note(
    ch: &::mcap::Channel<'_>,
    channels: &mut BTreeMap<u16, ChannelSummary>,
    schemas: &mut BTreeMap<u16, SchemaSummary>,
) {
    let schema = ch.schema.as_deref();
    if let Some(s) = schema {
        schemas.entry(s.id).or_insert_with(|| SchemaSummary {
            id: s.id,
            name: s.name.clone(),
            encoding: s.encoding.clone(),
            data: String::from_utf8_lossy(&s.data).into_owned(),
        });
    }
    channels.entry(ch.id).or_insert_with(|| ChannelSummary {
        id: ch.id,
        topic: ch.topic.clone(),
        schema_name: schema.map(|s| s.name.clone()).unwrap_or_default(),
        schema_encoding: schema.map(|s| s.encoding.clone()).unwrap_or_default(),
        message_encoding: ch.message_encoding.clone(),
        message_count: 0,
    });
}

/// Reads the channels, schemas and message counts of an MCAP file. Every message is
/// read (so a corrupt file is an error), not only the summary section.
pub fn read_summary(path: impl AsRef<Path>) -> Result<McapSummary, OutputError> {
    let path = path.as_ref();
    let bytes = read_bytes(path)?;
    let mut channels: BTreeMap<u16, ChannelSummary> = BTreeMap::new();
    let mut schemas: BTreeMap<u16, SchemaSummary> = BTreeMap::new();
    let summary = ::mcap::Summary::read(&bytes).map_err(mcap_err(path))?;
    if let Some(s) = &summary {
        for ch in s.channels.values() {
            note(ch, &mut channels, &mut schemas);
        }
    }
    let mut message_count = 0;
    let mut time_range: Option<(u64, u64)> = None;
    for m in ::mcap::MessageStream::new(&bytes).map_err(mcap_err(path))? {
        let m = m.map_err(mcap_err(path))?;
        note(&m.channel, &mut channels, &mut schemas);
        channels
            .get_mut(&m.channel.id)
            .expect("noted")
            .message_count += 1;
        message_count += 1;
        time_range = Some(match time_range {
            None => (m.log_time, m.log_time),
            Some((a, b)) => (a.min(m.log_time), b.max(m.log_time)),
        });
    }
    Ok(McapSummary {
        channels: channels.into_values().collect(),
        schemas: schemas.into_values().collect(),
        message_count,
        time_range,
        has_summary: summary.is_some(),
    })
}

/// Reads and decodes the JSON messages of `topic`, in file order. A message that is not
/// valid JSON, or on a channel whose encoding is not `json`, is an error.
pub fn read_json_messages(
    path: impl AsRef<Path>,
    topic: &str,
) -> Result<Vec<JsonMessage>, OutputError> {
    let path = path.as_ref();
    let bytes = read_bytes(path)?;
    let mut out = Vec::new();
    for m in ::mcap::MessageStream::new(&bytes).map_err(mcap_err(path))? {
        let m = m.map_err(mcap_err(path))?;
        if m.channel.topic != topic {
            continue;
        }
        if m.channel.message_encoding != super::MESSAGE_ENCODING {
            return Err(OutputError::Format {
                path: path.to_path_buf(),
                reason: format!(
                    "topic {topic} has message encoding {:?}, not json",
                    m.channel.message_encoding
                ),
            });
        }
        let value = serde_json::from_slice(&m.data).map_err(|source| OutputError::Json {
            path: path.to_path_buf(),
            source,
        })?;
        out.push(JsonMessage {
            log_time: m.log_time,
            publish_time: m.publish_time,
            sequence: m.sequence,
            value,
        });
    }
    Ok(out)
}
