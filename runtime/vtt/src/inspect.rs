//! `vtt record inspect FILE`: what a recording holds (channels, their types, producers,
//! message counts and bytes, time span, attachments), read record by record, so a recording
//! cut off by a kill is read up to its last whole chunk and said to be cut off.

use std::collections::BTreeMap;
use std::fmt;
use std::path::Path;

use mcap::read::{ChunkFlattener, Options};
use mcap::records::Record;
use serde::Serialize;

/// One channel of a recording.
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct ChannelSummary {
    /// Topic (the service, `<node>/<port>`).
    pub topic: String,
    /// Schema name (the wire type; `[]` marks a slice topic).
    pub schema: String,
    /// The node that wrote it.
    pub producer: String,
    /// Messages.
    pub messages: u64,
    /// Message bytes.
    pub bytes: u64,
    /// Log time of the first and the last message, ns since the Unix epoch.
    pub span_ns: Option<(u64, u64)>,
}

/// What a recording holds (`vtt record inspect --json` prints it).
#[derive(Debug, Clone, Default, PartialEq, Eq, Serialize)]
pub struct Inspection {
    /// By channel id.
    pub channels: BTreeMap<u16, ChannelSummary>,
    /// Attachments: name and bytes.
    pub attachments: Vec<(String, usize)>,
    /// Why reading stopped before the file's end (a recording cut off by a kill), if it did.
    pub cut_off: Option<String>,
}

impl Inspection {
    /// Messages in all channels.
    pub fn messages(&self) -> u64 {
        self.channels.values().map(|c| c.messages).sum()
    }

    /// First and last log time over all channels, ns.
    pub fn span_ns(&self) -> Option<(u64, u64)> {
        let spans = self.channels.values().filter_map(|c| c.span_ns);
        spans.reduce(|a, b| (a.0.min(b.0), a.1.max(b.1)))
    }

    fn add(&mut self, record: Record<'_>, schemas: &mut BTreeMap<u16, String>) {
        match record {
            Record::Schema { header, .. } => {
                schemas.insert(header.id, header.name);
            }
            Record::Channel(c) => {
                let entry = self.channels.entry(c.id).or_default();
                entry.topic = c.topic;
                entry.schema = schemas.get(&c.schema_id).cloned().unwrap_or_default();
                entry.producer = c.metadata.get("producer").cloned().unwrap_or_default();
            }
            Record::Message { header, data } => {
                let c = self.channels.entry(header.channel_id).or_default();
                c.messages += 1;
                c.bytes += data.len() as u64;
                let t = header.log_time;
                c.span_ns = Some(c.span_ns.map_or((t, t), |(a, b)| (a.min(t), b.max(t))));
            }
            Record::Attachment { header, data, .. } => {
                self.attachments.push((header.name, data.len()));
            }
            _ => {}
        }
    }
}

/// Reads the recording at `path`.
pub fn inspect(path: &Path) -> Result<Inspection, String> {
    let bytes = std::fs::read(path).map_err(|e| e.to_string())?;
    inspect_bytes(&bytes)
}

/// Hands every whole record of a recording to `each`, chunks unpacked, in file order; the
/// reason reading stopped before the footer, if it did (a recording cut off by a kill).
pub fn each_record<'a>(
    bytes: &'a [u8],
    mut each: impl FnMut(Record<'a>),
) -> Result<Option<String>, String> {
    let records = ChunkFlattener::new_with_options(bytes, Options::IgnoreEndMagic.into())
        .map_err(|e| format!("not an MCAP file: {e}"))?;
    for r in records {
        match r {
            Ok(Record::Footer(_)) => return Ok(None),
            Ok(r) => each(r),
            Err(e) => return Ok(Some(e.to_string())),
        }
    }
    Ok(Some("the file ends before its footer".into()))
}

/// Reads a recording from its bytes.
pub fn inspect_bytes(bytes: &[u8]) -> Result<Inspection, String> {
    let mut out = Inspection::default();
    let mut schemas = BTreeMap::new();
    out.cut_off = each_record(bytes, |r| out.add(r, &mut schemas))?;
    Ok(out)
}

impl fmt::Display for Inspection {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let seconds = |(a, b): (u64, u64)| (b - a) as f64 * 1e-9;
        writeln!(
            f,
            "{} messages in {} channels, over {:.3} s",
            self.messages(),
            self.channels.len(),
            self.span_ns().map_or(0.0, seconds)
        )?;
        writeln!(
            f,
            "{:<24} {:<26} {:<10} {:>9} {:>12}",
            "channel", "type", "producer", "messages", "bytes"
        )?;
        for c in self.channels.values() {
            writeln!(
                f,
                "{:<24} {:<26} {:<10} {:>9} {:>12}",
                c.topic, c.schema, c.producer, c.messages, c.bytes
            )?;
        }
        for (name, size) in &self.attachments {
            writeln!(f, "attachment {name} ({size} bytes)")?;
        }
        match &self.cut_off {
            Some(why) => writeln!(f, "cut off: {why} (what is above was read)"),
            None => writeln!(f, "complete"),
        }
    }
}
