//! `vtt replay FILE`: a graph run with the named nodes live and every other node's topic
//! outputs played back from a recording (`vtt launch --record`), in the order recorded.
//!
//! The player is a thread of the launcher with its own iceoryx2 node: for each recorded topic
//! that a live node reads and no live node writes, it opens a writer ([`vtt_node::tap::Plug`])
//! with the recorded history and buffer, waits like any writer for the live readers, sends
//! the messages in their recorded order, and keeps them readable until the graph is stopped.
//! Statics servers (nodes with a request-response output) always run live: they answer
//! questions, which a recording cannot.
//!
//! [`Pace`]: a recording of an offline run is played as fast as the readers take it (each
//! node's output depends only on what it read, which comes in order); one with a robot
//! (`vtt::RobotState` recorded) is played with the recorded time between messages, since a
//! replanning node acts on the robot's state at the moment a terrain version comes.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use mcap::records::Record;
use serde::Serialize;
use vtt_node::tap::Plug;
use vtt_node::{transport, Qos};
use vtt_schemas::{wire_type_name, RobotState};

use crate::background::Background;
use crate::check::CheckedGraph;
use crate::inspect::each_record;
use crate::record::GRAPH_ATTACHMENT;

/// One recorded topic.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecordedTopic {
    /// Service name.
    pub service: String,
    /// Wire type name (a slice topic's item type).
    pub message: String,
    /// The node that wrote it.
    pub producer: String,
    /// Its history and buffer.
    pub qos: Qos,
}

/// One recorded message.
pub struct RecordedMessage {
    /// Its channel id.
    pub channel: u16,
    /// When the recorder took it, nanoseconds (MCAP `log_time`).
    pub log_ns: u64,
    /// Its bytes as in shared memory.
    pub bytes: Vec<u8>,
}

/// How the player spaces the messages it sends (`vtt replay --pace`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Pace {
    /// `recorded` when the recording holds a robot's state (an online run), else `order`.
    #[default]
    Auto,
    /// Each message no sooner after the one before than it was recorded.
    Recorded,
    /// In recorded order, as fast as the readers take them.
    Order,
}

impl Pace {
    /// `Auto` resolved for `recorded`.
    pub fn resolve(self, recorded: &Recorded) -> Pace {
        let robot = wire_type_name::<RobotState>();
        match self {
            Pace::Auto if recorded.topics.values().any(|t| t.message == robot) => Pace::Recorded,
            Pace::Auto => Pace::Order,
            other => other,
        }
    }
}

/// A recording, read into memory.
#[derive(Default)]
pub struct Recorded {
    /// Topics by channel id.
    pub topics: BTreeMap<u16, RecordedTopic>,
    /// Messages in recorded order.
    pub messages: Vec<RecordedMessage>,
    /// The effective graph it was recorded with.
    pub graph: Option<String>,
    /// How to play it (resolved: never `Auto` once [`read`] returned).
    pub pace: Pace,
}

impl std::fmt::Debug for Recorded {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "Recorded({} topics, {} messages)",
            self.topics.len(),
            self.messages.len()
        )
    }
}

/// The wire type a channel's schema (the JSON of its layout) names.
fn schema_type(data: &[u8]) -> Option<String> {
    let v: serde_json::Value = serde_json::from_slice(data).ok()?;
    v["type_name"].as_str().map(str::to_string)
}

/// A channel's topic from its record, with the schema's type.
fn topic_of(
    c: &mcap::records::Channel,
    types: &BTreeMap<u16, String>,
) -> Result<RecordedTopic, String> {
    let meta = |k: &str| c.metadata.get(k).cloned().unwrap_or_default();
    let number = |k: &str| {
        meta(k)
            .parse::<usize>()
            .map_err(|_| format!("channel {}: no `{k}`", c.topic))
    };
    Ok(RecordedTopic {
        service: c.topic.clone(),
        message: (types.get(&c.schema_id).cloned())
            .ok_or(format!("channel {}: no vtt schema", c.topic))?,
        producer: meta("producer"),
        qos: Qos {
            history: number("history")?,
            buffer: number("buffer")?,
        },
    })
}

/// Reads a recording (one cut off by a kill, up to its last whole chunk), to be played
/// with `pace`.
pub fn read(path: &Path, pace: Pace) -> Result<Recorded, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut out = Recorded::default();
    let mut types = BTreeMap::new();
    let mut bad_channel = None;
    each_record(&bytes, |r| match r {
        Record::Schema { header, data } => {
            if let Some(t) = schema_type(&data) {
                types.insert(header.id, t);
            }
        }
        Record::Channel(c) => match topic_of(&c, &types) {
            Ok(t) => {
                out.topics.insert(c.id, t);
            }
            Err(e) => {
                bad_channel.get_or_insert(e);
            }
        },
        Record::Message { header, data } => out.messages.push(RecordedMessage {
            channel: header.channel_id,
            log_ns: header.log_time,
            bytes: data.into_owned(),
        }),
        Record::Attachment { header, data, .. } if header.name == GRAPH_ATTACHMENT => {
            out.graph = Some(String::from_utf8_lossy(&data).into_owned());
        }
        _ => {}
    })
    .map_err(|e| format!("{}: {e}", path.display()))?;
    out.pace = pace.resolve(&out);
    match bad_channel {
        Some(e) => Err(e),
        None => Ok(out),
    }
}

/// `cg` with only the nodes that run live: those named in `live` and every statics server;
/// an error names an unknown id, or a live node's input that the recording cannot feed.
pub fn live_graph(
    mut cg: CheckedGraph,
    recorded: &Recorded,
    live: &[String],
) -> Result<CheckedGraph, String> {
    let ids: BTreeSet<&str> = cg.nodes.iter().map(|n| n.entry.id.as_str()).collect();
    if let Some(unknown) = live.iter().find(|id| !ids.contains(id.as_str())) {
        return Err(format!(
            "--live {unknown}: the graph has no node `{unknown}` (it has: {})",
            ids.into_iter().collect::<Vec<_>>().join(", ")
        ));
    }
    let serves = |n: &crate::check::CheckedNode| {
        n.descriptor
            .outputs
            .iter()
            .any(|p| p.pattern == "request-response")
    };
    cg.nodes.retain(|n| live.contains(&n.entry.id) || serves(n));
    let written: BTreeSet<&String> = cg.nodes.iter().flat_map(|n| n.outputs.values()).collect();
    let recorded_services: BTreeSet<&String> =
        recorded.topics.values().map(|t| &t.service).collect();
    for n in &cg.nodes {
        for (port, svc) in &n.inputs {
            if !written.contains(svc) && !recorded_services.contains(svc) {
                return Err(format!(
                    "node `{}` reads `{svc}` on `{port}`, which the recording does not hold and no live node writes (add its writer to --live)",
                    n.entry.id
                ));
            }
        }
    }
    Ok(cg)
}

/// What the player sent (in `summary.json` as `replay`).
#[derive(Debug, Clone, Default, Serialize)]
pub struct PlayReport {
    /// How the messages were spaced.
    pub pace: Pace,
    /// Messages sent per service.
    pub played: BTreeMap<String, u64>,
    /// Why it stopped early, if it did.
    pub error: Option<String>,
}

/// A running player.
pub struct Player {
    work: Background<PlayReport>,
    /// Set once every message has been sent.
    sent: Arc<AtomicBool>,
}

impl Player {
    /// Starts playing the topics of `recorded` that `cg`'s live nodes read and none writes,
    /// in the launch namespace (`prefix`, `root`).
    pub fn start(
        prefix: &str,
        root: &Path,
        recorded: Arc<Recorded>,
        cg: &CheckedGraph,
    ) -> std::io::Result<Self> {
        let written: BTreeSet<&String> = cg.nodes.iter().flat_map(|n| n.outputs.values()).collect();
        let readers: BTreeMap<u16, usize> = (recorded.topics.iter())
            .filter(|(_, t)| !written.contains(&t.service))
            .map(|(&id, t)| (id, cg.readers_of(&t.service)))
            .filter(|&(_, r)| r > 0)
            .collect();
        let (prefix, root) = (prefix.to_string(), root.display().to_string());
        let sent = Arc::new(AtomicBool::new(false));
        let all_sent = sent.clone();
        let work = move |stop: &AtomicBool| {
            let mut report = PlayReport {
                pace: recorded.pace,
                ..PlayReport::default()
            };
            let flags = (stop, all_sent.as_ref());
            report.error = play(&prefix, &root, &recorded, &readers, flags, &mut report).err();
            report
        };
        let work = Background::spawn("vtt-player", work)?;
        Ok(Self { work, sent })
    }

    /// True when the player stopped before it was told to: it holds its messages until
    /// then, so it can only have failed (its error is in [`Self::finish`]'s report).
    pub fn stopped_early(&self) -> bool {
        self.work.ended()
    }

    /// True once every recorded message to play has been sent: a replay is not over before
    /// (at `--pace recorded` it lasts as long as the recorded run).
    pub fn sent_all(&self) -> bool {
        self.sent.load(Ordering::Acquire)
    }

    /// Stops holding the played messages and reports.
    pub fn finish(self) -> PlayReport {
        self.work.finish().unwrap_or_else(|| PlayReport {
            error: Some("the player thread panicked".into()),
            ..PlayReport::default()
        })
    }
}

/// Sends the messages of the channels in `readers`, sets `sent`, then holds them until
/// `stop`.
fn play(
    prefix: &str,
    root: &str,
    recorded: &Recorded,
    readers: &BTreeMap<u16, usize>,
    (stop, sent): (&AtomicBool, &AtomicBool),
    report: &mut PlayReport,
) -> Result<(), String> {
    let node =
        transport::create_supervisor_node(prefix, root, "vtt-player").map_err(|e| e.to_string())?;
    let mut plugs = BTreeMap::new();
    for (&id, &count) in readers {
        let t = &recorded.topics[&id];
        let plug =
            Plug::open(&node, &t.service, &t.message, t.qos, count).map_err(|e| e.to_string())?;
        plugs.insert(id, (plug, &t.service));
    }
    let mut last: Option<(u64, Instant)> = None;
    for m in &recorded.messages {
        let Some((plug, service)) = plugs.get(&m.channel) else {
            continue;
        };
        if recorded.pace == Pace::Recorded {
            if let Some((log_ns, sent)) = last {
                let gap = Duration::from_nanos(m.log_ns.saturating_sub(log_ns));
                sleep_until(sent + gap, stop);
            }
            last = Some((m.log_ns, Instant::now()));
        }
        if stop.load(Ordering::Acquire) {
            return Ok(());
        }
        let played = report.played.entry((*service).clone()).or_default();
        plug.send(&m.bytes)
            .map_err(|e| format!("recorded message {} of `{service}`: {e}", *played + 1))?;
        *played += 1;
    }
    sent.store(true, Ordering::Release);
    while !stop.load(Ordering::Acquire) {
        std::thread::sleep(Duration::from_millis(5));
    }
    Ok(())
}

/// Sleeps until `until` or until `stop` is set, whichever comes first.
fn sleep_until(until: Instant, stop: &AtomicBool) {
    while !stop.load(Ordering::Acquire) {
        let left = until.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return;
        }
        std::thread::sleep(left.min(Duration::from_millis(5)));
    }
}
