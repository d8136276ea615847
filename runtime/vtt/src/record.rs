//! `vtt launch --record`: every publish-subscribe message that crosses the graph, into
//! `<out>/messages.mcap` ([MCAP](https://mcap.dev), the robotics log format).
//!
//! The recorder is a thread of the launcher with its own iceoryx2 node. It taps every
//! topic output of the graph ([`vtt_node::tap::Tap`]); the launcher counts it as one more
//! reader of each, so a writer waits for it before its first message and nothing is missed
//! at the start. It never slows a writer: topics overflow safely, and a tap whose buffer was
//! full is reported (`possibly_lost`) rather than silent.
//!
//! The file: one channel per service (topic `<node>/<port>`, metadata `producer`, `port`,
//! `history`, `buffer`), its schema named for the wire type, encoding [`SCHEMA_ENCODING`]
//! (the JSON of [`vtt_schemas::layout::Layout`]: size, alignment, field names, offsets and
//! types; a slice topic's schema adds its header's layout); messages are the bytes as in
//! shared memory ([`MESSAGE_ENCODING`]: C layout, the host's byte order; a slice message is
//! its header's bytes followed by its items'), with log and publish time the nanoseconds
//! since the Unix epoch at which the recorder took them (iceoryx2 samples carry no time).
//! The effective graph (after `--set`) is the attachment `graph.toml`. Chunks are written as
//! they fill, and at least once a second, uncompressed, so a recording cut off by a kill is
//! readable up to its last whole chunk.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use mcap::records::MessageHeader;
use serde::Serialize;
use vtt_node::tap::{Tap, TopicLayout};
use vtt_node::transport;

use crate::background::Background;

/// The recording's file name in the out dir.
pub const RECORD_FILE: &str = "messages.mcap";
/// Schema encoding of every channel: the JSON of the wire type's layout.
pub const SCHEMA_ENCODING: &str = "vtt.layout+json";
/// Message encoding of every channel: the bytes of the C-layout wire type.
pub const MESSAGE_ENCODING: &str = "vtt.repr-c";
/// Name of the attachment that holds the effective graph.
pub const GRAPH_ATTACHMENT: &str = "graph.toml";

/// The byte order of the messages (the host's), in every channel's metadata.
const BYTE_ORDER: &str = if cfg!(target_endian = "little") {
    "little"
} else {
    "big"
};
/// MCAP chunk size, bytes: a chunk is written once it holds this much.
const CHUNK_BYTES: u64 = 256 * 1024;
/// Longest time a taken message waits in an unwritten chunk.
const FLUSH_PERIOD: Duration = Duration::from_secs(1);
/// Sleep between two rounds over the taps while a topic is not open yet: a writer waits for
/// the recorder to join before its first message.
const POLL_JOINING: Duration = Duration::from_millis(1);
/// Sleep between two rounds once every tap is open (a topic's buffer holds 4 096 messages,
/// seconds of the fastest stream).
const POLL_OPEN: Duration = Duration::from_millis(10);

/// The recording's writer.
type Sink = mcap::Writer<BufWriter<File>>;
/// Bytes gathered before a write to the file.
const WRITE_BUFFER: usize = 64 * 1024;

/// One topic the recorder taps.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Wire {
    /// Service name (`<node>/<port>`).
    pub service: String,
    /// The node that writes it.
    pub producer: String,
    /// Its output port.
    pub port: String,
    /// Wire type name (a slice topic's item type).
    pub message: String,
}

/// What the recording holds (in `summary.json` as `record`).
#[derive(Debug, Clone, Default, Serialize)]
pub struct RecordReport {
    /// The MCAP file.
    pub file: String,
    /// Messages written.
    pub messages: u64,
    /// Message bytes written.
    pub bytes: u64,
    /// Messages per service (0: never written).
    pub channels: BTreeMap<String, u64>,
    /// Services whose tap found its buffer full: the writer may have overwritten messages
    /// the recorder had not taken.
    pub possibly_lost: Vec<String>,
    /// Services of a type the recorder cannot read (a plugin's own message type): not
    /// recorded, and their writers do not wait for the recorder.
    pub unrecorded: Vec<String>,
    /// Why the recording stopped early, if it did.
    pub error: Option<String>,
}

/// A running recorder.
pub struct Recorder(Background<RecordReport>);

fn now_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

impl Recorder {
    /// Starts recording `wires` of the launch namespace (`prefix`, `root`) into `path`, the
    /// effective graph `graph_toml` attached.
    pub fn start(
        prefix: &str,
        root: &Path,
        wires: Vec<Wire>,
        path: PathBuf,
        graph_toml: String,
    ) -> std::io::Result<Self> {
        let file = File::create(&path)?;
        let (prefix, root) = (prefix.to_string(), root.display().to_string());
        let (wires, unread): (Vec<Wire>, Vec<Wire>) =
            wires.into_iter().partition(|w| Tap::reads(&w.message));
        let work = move |stop: &AtomicBool| {
            let mut report = RecordReport {
                file: path.display().to_string(),
                channels: wires.iter().map(|w| (w.service.clone(), 0)).collect(),
                unrecorded: unread.into_iter().map(|w| w.service).collect(),
                ..RecordReport::default()
            };
            let result = record(&prefix, &root, wires, file, &graph_toml, stop, &mut report);
            report.error = result.err();
            report
        };
        Background::spawn("vtt-recorder", work).map(Self)
    }

    /// Takes what is still queued, closes the file and reports.
    pub fn finish(self) -> RecordReport {
        self.0.finish().unwrap_or_else(|| RecordReport {
            error: Some("the recorder thread panicked".into()),
            ..RecordReport::default()
        })
    }
}

/// A tapped topic and its channel in the file.
struct Open {
    wire: Wire,
    tap: Tap,
    channel: u16,
    sequence: u32,
}

/// The recorder's loop: opens taps as their topics appear, writes what they take, until
/// `stop` (then one last round).
fn record(
    prefix: &str,
    root: &str,
    mut pending: Vec<Wire>,
    file: File,
    graph_toml: &str,
    stop: &AtomicBool,
    report: &mut RecordReport,
) -> Result<(), String> {
    let node = transport::create_supervisor_node(prefix, root, "vtt-recorder")
        .map_err(|e| e.to_string())?;
    let mut w = mcap::WriteOptions::new()
        .compression(None)
        .chunk_size(Some(CHUNK_BYTES))
        .profile("vtt")
        .library(concat!("vtt ", env!("CARGO_PKG_VERSION")))
        // Buffered: without a compressor, mcap writes each record's fields to its writer
        // one by one, which on the bare file was several write calls per message.
        .create(BufWriter::with_capacity(WRITE_BUFFER, file))
        .map_err(|e| e.to_string())?;
    w.attach(&mcap::Attachment {
        log_time: now_ns(),
        create_time: now_ns(),
        name: GRAPH_ATTACHMENT.into(),
        media_type: "application/toml".into(),
        data: graph_toml.as_bytes().into(),
    })
    .map_err(|e| e.to_string())?;
    let mut open: Vec<Open> = Vec::new();
    let mut flushed = Instant::now();
    loop {
        let last = stop.load(Ordering::Acquire);
        open_taps(&node, &mut pending, &mut open, &mut w)?;
        for o in &mut open {
            take(o, &mut w, report)?;
        }
        if last {
            break;
        }
        if flushed.elapsed() >= FLUSH_PERIOD {
            w.flush().map_err(|e| e.to_string())?;
            flushed = Instant::now();
        }
        std::thread::sleep(if pending.is_empty() {
            POLL_OPEN
        } else {
            POLL_JOINING
        });
    }
    w.finish().map_err(|e| e.to_string())?;
    Ok(())
}

/// Opens the taps of `pending` whose topics exist now, each with its schema and channel.
fn open_taps(
    node: &iceoryx2::node::Node<transport::Svc>,
    pending: &mut Vec<Wire>,
    open: &mut Vec<Open>,
    w: &mut Sink,
) -> Result<(), String> {
    let mut still = Vec::new();
    for wire in pending.drain(..) {
        let tap = match Tap::open(node, &wire.service, &wire.message) {
            Ok(Some(t)) => t,
            Ok(None) => {
                still.push(wire);
                continue;
            }
            Err(e) => return Err(e.to_string()),
        };
        let channel = add_channel(w, &wire, &tap).map_err(|e| e.to_string())?;
        open.push(Open {
            wire,
            tap,
            channel,
            sequence: 0,
        });
    }
    *pending = still;
    Ok(())
}

/// The schema JSON of a topic: its item layout, and its header's for a slice.
pub fn schema_json(l: &TopicLayout) -> String {
    let mut v = serde_json::to_value(&l.item).expect("layouts serialise");
    if let Some(h) = &l.header {
        v["header"] = serde_json::to_value(h).expect("layouts serialise");
    }
    v.to_string()
}

fn add_channel(w: &mut Sink, wire: &Wire, tap: &Tap) -> mcap::McapResult<u16> {
    let l = tap.layout();
    let name = match &l.header {
        Some(_) => format!("{}[]", l.item.type_name),
        None => l.item.type_name.to_string(),
    };
    let schema = w.add_schema(&name, SCHEMA_ENCODING, schema_json(l).as_bytes())?;
    let qos = tap.qos();
    let metadata = BTreeMap::from([
        ("producer".to_string(), wire.producer.clone()),
        ("port".to_string(), wire.port.clone()),
        ("history".to_string(), qos.history.to_string()),
        ("buffer".to_string(), qos.buffer.to_string()),
        ("byte_order".to_string(), BYTE_ORDER.to_string()),
    ]);
    w.add_channel(schema, &wire.service, MESSAGE_ENCODING, &metadata)
}

/// Writes every message `o`'s tap has queued.
fn take(o: &mut Open, w: &mut Sink, report: &mut RecordReport) -> Result<(), String> {
    let mut failed = None;
    let drained = o
        .tap
        .drain(&mut |bytes| {
            if failed.is_some() {
                return;
            }
            let t = now_ns();
            let header = MessageHeader {
                channel_id: o.channel,
                sequence: o.sequence,
                log_time: t,
                publish_time: t,
            };
            o.sequence += 1;
            report.messages += 1;
            report.bytes += bytes.len() as u64;
            failed = w.write_to_known_channel(&header, bytes).err();
        })
        .map_err(|e| e.to_string())?;
    if let Some(e) = failed {
        return Err(e.to_string());
    }
    report
        .channels
        .insert(o.wire.service.clone(), u64::from(o.sequence));
    if drained.full && !report.possibly_lost.contains(&o.wire.service) {
        report.possibly_lost.push(o.wire.service.clone());
    }
    Ok(())
}
