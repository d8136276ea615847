//! `vtt launch`: starts every node of a checked graph as its own process in a private iceoryx2
//! namespace, supervises them, stops them in order, and writes `summary.json`.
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
use std::fs::File;
use std::io::{BufRead, BufReader};
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use iceoryx2::prelude::*;
use iceoryx2::waitset::WaitSetRunResult;
use serde::Serialize;
use thiserror::Error;
use vtt_node::transport::{self, Svc};
use vtt_node::{NodeSpec, NODE_SPEC_ENV};
use vtt_schemas::{LogLevel, NodeEvent, NodeEventKind};

use crate::check::{CheckedGraph, CheckedNode};
use crate::cleanup::{self, LaunchNamespace};
use crate::graph::Restart;

/// Time between the stop steps (stop event + SIGINT, SIGTERM, SIGKILL).
pub const STOP_GRACE: Duration = Duration::from_millis(1500);
/// How often children are reaped while no status event arrives.
const REAP_PERIOD: Duration = Duration::from_millis(20);
/// Log lines kept per node in `summary.json` and failure messages.
const LOG_TAIL: usize = 12;

/// Options of one launch.
#[derive(Debug, Clone)]
pub struct LaunchOptions {
    /// Output directory (created).
    pub out_dir: PathBuf,
    /// Print node log events to stdout as they arrive.
    pub echo: bool,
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
    /// Per node.
    pub nodes: BTreeMap<String, NodeReport>,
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
}

struct Proc<'a> {
    node: &'a CheckedNode,
    child: Option<Child>,
    spec_path: PathBuf,
    log_path: PathBuf,
    first_start: Instant,
    ended: Option<Instant>,
    status: Option<ExitStatus>,
    restarts: u32,
    ready: bool,
    done: bool,
    lingering: bool,
    failure: Option<String>,
    msgs_in: u64,
    msgs_out: u64,
}

enum Outcome {
    Completed,
    Failed { node: String, reason: String },
    Interrupted,
}

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> LaunchError + '_ {
    move |e| LaunchError::Io {
        path: path.display().to_string(),
        source: e,
    }
}

fn spawn(p: &mut Proc) -> std::io::Result<()> {
    let log = File::options()
        .create(true)
        .append(true)
        .open(&p.log_path)?;
    let mut cmd = Command::new(&p.node.exe);
    cmd.env(NODE_SPEC_ENV, &p.spec_path)
        .stdin(Stdio::null())
        .stdout(log.try_clone()?)
        .stderr(log)
        .process_group(0);
    // SAFETY: prctl is async-signal-safe; it only asks the kernel to SIGKILL this child when
    // the launcher thread that forked it dies.
    unsafe {
        cmd.pre_exec(|| {
            if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL, 0, 0, 0) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            // The launcher may have died between fork and prctl.
            if libc::getppid() == 1 {
                libc::_exit(1);
            }
            Ok(())
        });
    }
    p.child = Some(cmd.spawn()?);
    p.status = None;
    p.ended = None;
    Ok(())
}

fn describe_status(s: &ExitStatus) -> String {
    match (s.code(), s.signal()) {
        (Some(0), _) => "exited 0".into(),
        (Some(c), _) => format!("exit code {c}"),
        (None, Some(sig)) => format!("signal {sig}"),
        _ => "unknown".into(),
    }
}

fn tail(path: &Path, n: usize) -> Vec<String> {
    let Ok(f) = File::open(path) else {
        return vec![];
    };
    let lines: Vec<String> = BufReader::new(f).lines().map_while(Result::ok).collect();
    lines[lines.len().saturating_sub(n)..].to_vec()
}

fn signal(child: &Child, sig: i32) {
    // SAFETY: sending a signal to our own child's pid.
    unsafe {
        libc::kill(child.id() as i32, sig);
    }
}

/// Runs the graph to its end. Node failures are reported in the [`LaunchReport`]
/// (`success = false`); only a launch that cannot start is an `Err`.
pub fn launch(cg: &CheckedGraph, opts: &LaunchOptions) -> Result<LaunchReport, LaunchError> {
    let t0 = Instant::now();
    cleanup::remove_stale();
    let ns = LaunchNamespace::new();
    let logs = opts.out_dir.join("logs");
    std::fs::create_dir_all(&logs).map_err(io_err(&logs))?;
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

fn supervise(
    cg: &CheckedGraph,
    opts: &LaunchOptions,
    ns: &LaunchNamespace,
    specs: &Path,
    logs: &Path,
    t0: Instant,
) -> Result<LaunchReport, LaunchError> {
    let root = ns.root.display().to_string();
    let sections: BTreeMap<String, serde_json::Value> = [
        ("robot", serde_json::to_value(&cg.graph.file.robot)),
        (
            "constraints",
            serde_json::to_value(&cg.graph.file.constraints),
        ),
        ("terrain", serde_json::to_value(&cg.graph.file.terrain)),
        ("plan", serde_json::to_value(&cg.graph.file.plan)),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v.expect("sections serialise")))
    .collect();
    let out_dir = std::fs::canonicalize(&opts.out_dir).map_err(io_err(&opts.out_dir))?;
    let graph_dir = std::fs::canonicalize(cg.graph.dir()).unwrap_or_else(|_| cg.graph.dir());

    let iox = transport::create_supervisor_node(&ns.prefix, &root, "vtt-launcher")?;
    let status = transport::open_status(&iox)?
        .subscriber_builder()
        .create()
        .map_err(|e| vtt_node::SdkError::transport("status subscriber", e))?;
    let status_listener = transport::open_event(&iox, transport::STATUS_SERVICE)?
        .listener_builder()
        .create()
        .map_err(|e| vtt_node::SdkError::transport("status listener", e))?;
    let control = transport::open_event(&iox, transport::CONTROL_SERVICE)?
        .notifier_builder()
        .create()
        .map_err(|e| vtt_node::SdkError::transport("control notifier", e))?;

    let ack = transport::open_event(&iox, transport::ACK_SERVICE)?
        .notifier_builder()
        .create()
        .map_err(|e| vtt_node::SdkError::transport("ack notifier", e))?;

    let mut procs = Vec::with_capacity(cg.nodes.len());
    for (index, n) in cg.nodes.iter().enumerate() {
        let spec = NodeSpec {
            id: n.entry.id.clone(),
            plugin: n.descriptor.name.clone(),
            iox_prefix: ns.prefix.clone(),
            iox_root: root.clone(),
            out_dir: out_dir.display().to_string(),
            params: n.params.clone(),
            graph: sections.clone(),
            inputs: n.inputs.clone(),
            outputs: n.outputs.clone(),
            readers: n
                .outputs
                .iter()
                .map(|(port, svc)| (port.clone(), cg.readers_of(svc)))
                .collect(),
            graph_dir: graph_dir.display().to_string(),
            index,
        };
        let spec_path = specs.join(format!("{}.json", n.entry.id));
        let json = serde_json::to_vec_pretty(&spec).expect("spec serialises");
        std::fs::write(&spec_path, json).map_err(io_err(&spec_path))?;
        let log_path = logs.join(format!("{}.log", n.entry.id));
        let _ = std::fs::remove_file(&log_path);
        procs.push(Proc {
            node: n,
            child: None,
            spec_path,
            log_path,
            first_start: Instant::now(),
            ended: None,
            status: None,
            restarts: 0,
            ready: false,
            done: false,
            lingering: false,
            failure: None,
            msgs_in: 0,
            msgs_out: 0,
        });
    }

    let mut outcome = None;
    for p in procs.iter_mut() {
        p.first_start = Instant::now();
        if let Err(e) = spawn(p) {
            outcome = Some(Outcome::Failed {
                node: p.node.entry.id.clone(),
                reason: format!("cannot start {}: {e}", p.node.exe.display()),
            });
            break;
        }
    }

    let waitset = WaitSetBuilder::new()
        .signal_handling_mode(SignalHandlingMode::HandleTerminationRequests)
        .create::<Svc>()
        .map_err(|e| vtt_node::SdkError::transport("launcher waitset", e))?;
    let _guard = waitset
        .attach_notification(&status_listener)
        .map_err(|e| vtt_node::SdkError::transport("attach status", e))?;

    let read_status = |procs: &mut Vec<Proc>| {
        let _ = status_listener.try_wait(|_| {});
        while let Ok(Some(s)) = status.receive() {
            if let Some(index) = handle_event(procs, s.payload(), opts.echo) {
                let _ = ack.notify_with_custom_event_id(EventId::new(index));
            }
        }
    };

    while outcome.is_none() {
        let r = waitset
            .wait_and_process_once_with_timeout(|_| CallbackProgression::Continue, REAP_PERIOD);
        if matches!(
            r,
            Ok(WaitSetRunResult::Interrupt) | Ok(WaitSetRunResult::TerminationRequest)
        ) {
            outcome = Some(Outcome::Interrupted);
            break;
        }
        read_status(&mut procs);
        for p in procs.iter_mut() {
            let Some(child) = p.child.as_mut() else {
                continue;
            };
            if let Ok(Some(st)) = child.try_wait() {
                p.child = None;
                p.status = Some(st);
                p.ended = Some(Instant::now());
                if st.success() {
                    continue;
                }
                let id = &p.node.entry.id;
                if p.node.entry.restart == Restart::OnFailure
                    && p.restarts < p.node.entry.max_restarts
                {
                    p.restarts += 1;
                    eprintln!(
                        "vtt: node `{id}` {}; restarting ({} of {})",
                        describe_status(&st),
                        p.restarts,
                        p.node.entry.max_restarts
                    );
                    if let Err(e) = spawn(p) {
                        outcome = Some(Outcome::Failed {
                            node: id.clone(),
                            reason: format!("restart failed: {e}"),
                        });
                        break;
                    }
                    continue;
                }
                let reported = p
                    .failure
                    .clone()
                    .map(|f| format!(": {f}"))
                    .unwrap_or_default();
                outcome = Some(Outcome::Failed {
                    node: id.clone(),
                    reason: format!("{}{reported}", describe_status(&st)),
                });
                break;
            }
            if let (Some(limit), None) = (p.node.entry.timeout, &outcome) {
                if p.first_start.elapsed().as_secs_f64() > limit {
                    outcome = Some(Outcome::Failed {
                        node: p.node.entry.id.clone(),
                        reason: format!("exceeded its timeout of {limit} s"),
                    });
                    break;
                }
            }
        }
        if outcome.is_none() {
            let finished = procs.iter().all(|p| {
                let exited_ok = p.status.is_some_and(|s| s.success()) && p.child.is_none();
                if p.node.is_service() {
                    p.ready || exited_ok
                } else {
                    p.done || exited_ok
                }
            });
            if finished {
                outcome = Some(Outcome::Completed);
            }
        }
    }

    if matches!(outcome, Some(Outcome::Completed)) {
        let lingering: Vec<String> = procs
            .iter()
            .filter(|p| p.lingering && p.child.is_some())
            .map(|p| format!("`{}`", p.node.entry.id))
            .collect();
        if !lingering.is_empty() {
            eprintln!(
                "vtt: the graph is done; {} stays up (Ctrl-C ends the launch)",
                lingering.join(", ")
            );
        }
        // Until every lingering node has exited, or the launcher is interrupted.
        while procs.iter().any(|p| p.lingering && p.child.is_some()) {
            let r = waitset
                .wait_and_process_once_with_timeout(|_| CallbackProgression::Continue, REAP_PERIOD);
            if matches!(
                r,
                Ok(WaitSetRunResult::Interrupt) | Ok(WaitSetRunResult::TerminationRequest)
            ) {
                break;
            }
            read_status(&mut procs);
            for p in procs.iter_mut().filter(|p| p.lingering) {
                if let Some(Ok(Some(st))) = p.child.as_mut().map(Child::try_wait) {
                    (p.child, p.status, p.ended) = (None, Some(st), Some(Instant::now()));
                }
            }
        }
    }

    // Stop whatever still runs: stop event + SIGINT, then SIGTERM, then SIGKILL.
    let _ = control.notify_with_custom_event_id(EventId::new(transport::STOP_EVENT));
    for (step, sig) in [libc::SIGINT, libc::SIGTERM, libc::SIGKILL]
        .into_iter()
        .enumerate()
    {
        let running: Vec<&Child> = procs.iter().filter_map(|p| p.child.as_ref()).collect();
        if running.is_empty() {
            break;
        }
        if step > 0 || !matches!(outcome, Some(Outcome::Completed)) {
            for c in &running {
                signal(c, sig);
            }
        }
        let until = Instant::now() + STOP_GRACE;
        loop {
            read_status(&mut procs);
            let mut any = false;
            for p in procs.iter_mut() {
                if let Some(child) = p.child.as_mut() {
                    match child.try_wait() {
                        Ok(Some(st)) => {
                            p.child = None;
                            p.status = Some(st);
                            p.ended = Some(Instant::now());
                        }
                        _ => any = true,
                    }
                }
            }
            if !any || Instant::now() >= until {
                break;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }
    for p in procs.iter_mut() {
        if let Some(mut c) = p.child.take() {
            let _ = c.kill();
            p.status = c.wait().ok();
            p.ended = Some(Instant::now());
        }
    }
    read_status(&mut procs);

    let (success, error, failed_node) = match outcome.unwrap_or(Outcome::Interrupted) {
        Outcome::Completed => (true, None, None),
        Outcome::Interrupted => (
            false,
            Some("interrupted: the graph was stopped".to_string()),
            None,
        ),
        Outcome::Failed { node, reason } => {
            let plugin = procs
                .iter()
                .find(|p| p.node.entry.id == node)
                .map(|p| p.node.descriptor.name.clone())
                .unwrap_or_default();
            (
                false,
                Some(format!("node `{node}` ({plugin}) failed: {reason}")),
                Some(node),
            )
        }
    };
    let nodes = procs
        .iter()
        .map(|p| {
            let end = p.ended.unwrap_or_else(Instant::now);
            (
                p.node.entry.id.clone(),
                NodeReport {
                    plugin: p.node.descriptor.name.clone(),
                    status: p.status.as_ref().map_or("running".into(), describe_status),
                    exit_code: p.status.and_then(|s| s.code()),
                    signal: p.status.and_then(|s| s.signal()),
                    wall_s: end.duration_since(p.first_start).as_secs_f64(),
                    restarts: p.restarts,
                    msgs_in: p.msgs_in,
                    msgs_out: p.msgs_out,
                    ready: p.ready,
                    failure: p.failure.clone(),
                    last_log: tail(&p.log_path, LOG_TAIL),
                    log_file: p.log_path.display().to_string(),
                },
            )
        })
        .collect();
    Ok(LaunchReport {
        graph: cg.graph.path.display().to_string(),
        success,
        error,
        failed_node,
        wall_s: t0.elapsed().as_secs_f64(),
        iox_prefix: ns.prefix.clone(),
        leftovers: vec![],
        nodes,
    })
}

/// Applies one status event; returns the sender's index in the graph when the event is one a
/// node may end with (`done`, `failed`), which the launcher then acknowledges.
fn handle_event(procs: &mut [Proc], e: &NodeEvent, echo: bool) -> Option<usize> {
    let id = e.node_id();
    let Some(index) = procs.iter().position(|p| p.node.entry.id == id) else {
        eprintln!("vtt: status event from unknown node {id:?} ignored");
        return None;
    };
    if e.schema_version != vtt_schemas::SCHEMA_VERSION {
        eprintln!(
            "vtt: node `{id}` sent schema version {} (expected {}); event ignored",
            e.schema_version,
            vtt_schemas::SCHEMA_VERSION
        );
        return None;
    }
    let p = &mut procs[index];
    p.msgs_in = p.msgs_in.max(e.msgs_in);
    p.msgs_out = p.msgs_out.max(e.msgs_out);
    match NodeEventKind::from_u32(e.kind) {
        Some(NodeEventKind::Ready) => p.ready = true,
        Some(NodeEventKind::Failed) => {
            p.failure = Some(e.text());
            return Some(index);
        }
        Some(NodeEventKind::Log) => {
            let level = LogLevel::from_u32(e.level);
            if echo && level >= LogLevel::Info {
                println!("[{id}] {}", e.text());
            }
        }
        Some(NodeEventKind::Done) => {
            p.done = true;
            return Some(index);
        }
        Some(NodeEventKind::Linger) => {
            p.done = true;
            p.lingering = true;
            return Some(index);
        }
        None => {}
    }
    None
}
