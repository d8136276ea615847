//! `vtt launch`: starts every node of a checked graph as its own process in a private iceoryx2
//! namespace, supervises them, stops them in order, and writes `graph.toml` (the graph as run) and
//! `summary.json`.
//!
//! Supervision rules:
//! - the graph is done when every task node has reported done (it may hold its publishers
//!   until stopped, so that readers miss nothing) or exited 0, and every service node has
//!   reported ready (or exited 0); then everything still running is stopped;
//! - a task node that reported `linger` (done, and serving people: a viewer's server) keeps
//!   the completed graph up until it exits or the launcher is interrupted, which then ends
//!   the launch as completed, not as interrupted;
//! - a node that crashes or exits non-zero is named with its last log lines, the others are
//!   stopped and the launch fails, unless the node has `restart = "on-failure"` and restarts
//!   left; a node past its `timeout` fails the launch the same way;
//! - stopping is: a stop event on the control service and SIGINT, then SIGTERM, then SIGKILL,
//!   each after a grace period;
//! - SIGINT or SIGTERM to the launcher stops the graph the same way; SIGKILL of the launcher
//!   takes every child down through the parent-death signal (children run in their own process
//!   groups, so a terminal's Ctrl-C reaches only the launcher, which then stops them in order);
//! - afterwards nothing of the launch remains in /dev/shm or its iceoryx2 root, and stale files
//!   of earlier launches whose launcher died are removed at start (by prefix: the launcher's
//!   own iceoryx2 node never runs iceoryx2's blocking dead-node cleanup, which can wait
//!   forever on a service a killed node was half-way through creating).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use serde::Serialize;
use thiserror::Error;

use crate::check::CheckedGraph;
use crate::cleanup::{self, LaunchNamespace};
use crate::record::RecordReport;
use crate::replay::{PlayReport, Recorded};
use crate::supervise::supervise;

/// Time between the stop steps (stop event + SIGINT, SIGTERM, SIGKILL).
pub const STOP_GRACE: Duration = Duration::from_millis(1500);

/// Options of one launch.
#[derive(Debug, Clone)]
pub struct LaunchOptions {
    /// Output directory (created).
    pub out_dir: PathBuf,
    /// Print node log events to stdout as they arrive.
    pub echo: bool,
    /// Record every topic message into `messages.mcap` in the out dir ([`crate::record`]).
    pub record: bool,
    /// Play this recording's topics that no node of the graph writes ([`crate::replay`]).
    pub replay: Option<std::sync::Arc<Recorded>>,
    /// Run only this `[hosts.<name>]`'s part of a split graph, linked to the other hosts
    /// ([`crate::bridge`]); `None` runs the whole graph here.
    pub host: Option<String>,
}

/// What became of one node.
#[derive(Debug, Clone, Serialize)]
pub struct NodeReport {
    /// Plugin name.
    pub plugin: String,
    /// `exited 0`, `exit code N`, `signal N`, or `running` if it never ended (should not be).
    pub status: String,
    /// Exit code when it exited.
    pub exit_code: Option<i32>,
    /// Signal that ended it, if any.
    pub signal: Option<i32>,
    /// Wall time from first start to end, seconds.
    pub wall_s: f64,
    /// Restarts performed.
    pub restarts: u32,
    /// Messages received, as last reported by the node.
    pub msgs_in: u64,
    /// Messages sent, as last reported by the node.
    pub msgs_out: u64,
    /// Counts of its own work the node reported with its last `done` (MPT's `refusals`, the
    /// planner's `replans`); absent when it reported none.
    #[serde(skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub counts: std::collections::BTreeMap<String, u64>,
    /// Peak resident set size of the process, KiB (the kernel's `ru_maxrss`; over restarts,
    /// the largest); absent if it never ended.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub peak_rss_kib: Option<u64>,
    /// Whether it reported ready (services).
    pub ready: bool,
    /// The failure it reported, if any.
    pub failure: Option<String>,
    /// Last lines of its log file.
    pub last_log: Vec<String>,
    /// Its log file.
    pub log_file: String,
}

/// The outcome of a launch (written as `summary.json`).
#[derive(Debug, Clone, Serialize)]
pub struct LaunchReport {
    /// The graph file.
    pub graph: String,
    /// True when every node finished as it should.
    pub success: bool,
    /// Why not, naming the node.
    pub error: Option<String>,
    /// The node that failed, if one did.
    pub failed_node: Option<String>,
    /// Wall time of the whole launch, seconds.
    pub wall_s: f64,
    /// iceoryx2 prefix used.
    pub iox_prefix: String,
    /// Files of the launch left after cleanup (empty unless something is badly wrong).
    pub leftovers: Vec<String>,
    /// The recording, when the launch recorded.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub record: Option<RecordReport>,
    /// What was played back, when the launch replayed a recording.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub replay: Option<PlayReport>,
    /// What crossed to and from the other hosts, when the launch ran one host's part.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bridge: Option<crate::bridge::BridgeReport>,
    /// Peak resident set sizes of the launch.
    pub peak_rss: PeakRss,
    /// Per node.
    pub nodes: BTreeMap<String, NodeReport>,
}

/// Peak resident set sizes of a launch, KiB (the kernel's `ru_maxrss`).
#[derive(Debug, Clone, Serialize)]
pub struct PeakRss {
    /// The launcher's own (`vtt`: supervisor, recorder, bridge), when the report was made.
    pub launcher_kib: u64,
    /// The launcher's and every node's peak added: an upper bound of the whole graph's
    /// resident set at any one time (the peaks need not coincide).
    pub graph_kib: u64,
}

impl PeakRss {
    /// The launcher's peak so far and the sum of it and the nodes' `peaks`.
    pub fn of(peaks: impl Iterator<Item = u64>) -> PeakRss {
        // SAFETY: `rusage` is plain data that `getrusage` fills.
        let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
        let launcher_kib = match unsafe { libc::getrusage(libc::RUSAGE_SELF, &mut usage) } {
            0 => usage.ru_maxrss.max(0) as u64,
            _ => 0,
        };
        PeakRss {
            launcher_kib,
            graph_kib: launcher_kib + peaks.sum::<u64>(),
        }
    }
}

/// A launch that could not even start.
#[derive(Debug, Error)]
pub enum LaunchError {
    /// The output directory or a spec file could not be written.
    #[error("{path}: {source}")]
    Io {
        /// Path.
        path: String,
        /// OS error.
        source: std::io::Error,
    },
    /// The launcher's own iceoryx2 ports could not be created.
    #[error("transport: {0}")]
    Transport(#[from] vtt_node::SdkError),
    /// This host's part of a split graph could not start (an unknown host, a Zenoh
    /// endpoint that cannot be opened).
    #[error("{0}")]
    Hosts(String),
}

pub(crate) fn io_err(path: &Path) -> impl Fn(std::io::Error) -> LaunchError + '_ {
    move |e| LaunchError::Io {
        path: path.display().to_string(),
        source: e,
    }
}

/// Runs the graph to its end. Node failures are reported in the [`LaunchReport`]
/// (`success = false`); only a launch that cannot start is an `Err`.
pub fn launch(cg: &CheckedGraph, opts: &LaunchOptions) -> Result<LaunchReport, LaunchError> {
    let t0 = Instant::now();
    cleanup::remove_stale();
    let logs = opts.out_dir.join("logs");
    std::fs::create_dir_all(&logs).map_err(io_err(&logs))?;
    let graph = opts.out_dir.join("graph.toml");
    let text = cg
        .graph
        .effective_toml()
        .expect("a loaded graph serialises");
    vtt_node::files::write_atomic(&graph, text.as_bytes()).map_err(io_err(&graph))?;
    let ns = LaunchNamespace::new();
    let specs = ns.root.join("specs");
    std::fs::create_dir_all(&specs).map_err(io_err(&specs))?;
    let result = supervise(cg, opts, &ns, &specs, &logs, t0);
    let leftovers = ns.remove();
    let mut report = result?;
    report.leftovers = leftovers.iter().map(|p| p.display().to_string()).collect();
    report.wall_s = t0.elapsed().as_secs_f64();
    let path = opts.out_dir.join("summary.json");
    let json = serde_json::to_string_pretty(&report).expect("report serialises");
    vtt_node::files::write_atomic(&path, json.as_bytes()).map_err(io_err(&path))?;
    Ok(report)
}
