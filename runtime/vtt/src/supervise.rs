//! The supervision of one launch: write each node's spec, start the processes, follow their
//! status events and exits (restarts, timeouts, failures), let lingering nodes linger, stop
//! everything in order (stop event + SIGINT, then SIGTERM, then SIGKILL) and report.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufRead, BufReader};
use std::os::unix::process::{CommandExt, ExitStatusExt};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::waitset::WaitSetRunResult;
use vtt_node::transport::{self, Svc};
use vtt_node::{NodeSpec, SdkError, NODE_SPEC_ENV};
use vtt_schemas::{LogLevel, NodeEvent, NodeEventKind};

use crate::bridge::{Bridge, Part};
use crate::check::{CheckedGraph, CheckedNode};
use crate::cleanup::LaunchNamespace;
use crate::graph::Restart;
use crate::launch::{
    io_err, LaunchError, LaunchOptions, LaunchReport, NodeReport, PeakRss, STOP_GRACE,
};
use crate::record::{Recorder, Wire, RECORD_FILE};
use crate::replay::Player;
use vtt_node::tap::Tap;

/// How often the launcher looks at its children between status events.
const REAP_PERIOD: Duration = Duration::from_millis(20);
/// The messaging pattern of topic ports in descriptors.
const TOPIC_PATTERN: &str = "publish-subscribe";
/// Log lines kept in the report of each node.
const LOG_TAIL: usize = 12;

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
    /// The counts the node reported with its last `done`.
    counts: std::collections::BTreeMap<String, u64>,
    /// Largest peak resident set of its runs that ended, KiB.
    peak_rss_kib: Option<u64>,
}

impl<'a> Proc<'a> {
    fn new(node: &'a CheckedNode, spec_path: PathBuf, log_path: PathBuf) -> Self {
        Self {
            node,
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
            counts: Default::default(),
            peak_rss_kib: None,
        }
    }

    /// Records the process's exit if it has exited since the last look (waits for it when
    /// `block`); its status then.
    fn reap_or_wait(&mut self, block: bool) -> Option<ExitStatus> {
        let (st, rss) = wait_child(self.child.as_ref()?, block)?;
        (self.child, self.status, self.ended) = (None, Some(st), Some(Instant::now()));
        self.peak_rss_kib = self.peak_rss_kib.max(Some(rss));
        Some(st)
    }

    /// [`Proc::reap_or_wait`] without waiting.
    fn reap(&mut self) -> Option<ExitStatus> {
        self.reap_or_wait(false)
    }

    /// This node's part of the launch report.
    fn report(&self) -> NodeReport {
        let end = self.ended.unwrap_or_else(Instant::now);
        NodeReport {
            plugin: self.node.descriptor.name.clone(),
            status: self
                .status
                .as_ref()
                .map_or("running".into(), describe_status),
            exit_code: self.status.and_then(|s| s.code()),
            signal: self.status.and_then(|s| s.signal()),
            wall_s: end.duration_since(self.first_start).as_secs_f64(),
            restarts: self.restarts,
            msgs_in: self.msgs_in,
            msgs_out: self.msgs_out,
            counts: self.counts.clone(),
            peak_rss_kib: self.peak_rss_kib,
            ready: self.ready,
            failure: self.failure.clone(),
            last_log: tail(&self.log_path, LOG_TAIL),
            log_file: self.log_path.display().to_string(),
        }
    }
}

/// Reaps `child` if it has ended (waits for it when `block`): its exit status and its peak
/// resident set size, KiB (the kernel's `ru_maxrss` of the process).
fn wait_child(child: &Child, block: bool) -> Option<(ExitStatus, u64)> {
    let flags = if block { 0 } else { libc::WNOHANG };
    let mut status = 0;
    // SAFETY: `rusage` is plain data that `wait4` fills; `child` is ours and not yet reaped.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let pid = loop {
        let pid = unsafe { libc::wait4(child.id() as i32, &mut status, flags, &mut usage) };
        let interrupted = std::io::Error::last_os_error().kind() == std::io::ErrorKind::Interrupted;
        if pid >= 0 || !interrupted {
            break pid;
        }
    };
    (pid > 0).then(|| (ExitStatus::from_raw(status), usage.ru_maxrss.max(0) as u64))
}

enum Outcome {
    Completed,
    Failed {
        node: String,
        reason: String,
    },
    Interrupted,
    /// The launcher's own part (the replay's player) failed; the reason follows.
    Aborted(String),
    /// Another host of a split graph was lost or failed, or never came: the reason.
    Hosts(String),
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
            if let Some(counts) = reported_counts(&e.text()) {
                p.counts = counts;
            }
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

/// The counts a `done` event's text carries (`{"counts": {name: n}}`), if it carries any.
fn reported_counts(text: &str) -> Option<std::collections::BTreeMap<String, u64>> {
    let v: serde_json::Value = serde_json::from_str(text).ok()?;
    serde_json::from_value(v.get("counts")?.clone()).ok()
}

/// The launcher's iceoryx2 ports: node status in, stop requests and acknowledgements out.
struct Ports {
    _node: Node<Svc>,
    status: Subscriber<Svc, NodeEvent, ()>,
    status_listener: Listener<Svc>,
    control: Notifier<Svc>,
    ack: Notifier<Svc>,
}

impl Ports {
    fn open(ns: &LaunchNamespace) -> Result<Self, SdkError> {
        let root = ns.root.display().to_string();
        let node = transport::create_supervisor_node(&ns.prefix, &root, "vtt-launcher")?;
        let event = |name: &str| transport::open_event(&node, name);
        Ok(Self {
            status: transport::open_status(&node)?
                .subscriber_builder()
                .create()
                .map_err(|e| SdkError::transport("status subscriber", e))?,
            status_listener: event(transport::STATUS_SERVICE)?
                .listener_builder()
                .create()
                .map_err(|e| SdkError::transport("status listener", e))?,
            control: event(transport::CONTROL_SERVICE)?
                .notifier_builder()
                .create()
                .map_err(|e| SdkError::transport("control notifier", e))?,
            ack: event(transport::ACK_SERVICE)?
                .notifier_builder()
                .create()
                .map_err(|e| SdkError::transport("ack notifier", e))?,
            _node: node,
        })
    }

    /// Applies every queued status event, acknowledging final ones.
    fn read_status(&self, procs: &mut [Proc], echo: bool) {
        let _ = self.status_listener.try_wait(|_| {});
        while let Ok(Some(s)) = self.status.receive() {
            if let Some(index) = handle_event(procs, s.payload(), echo) {
                let _ = self.ack.notify_with_custom_event_id(EventId::new(index));
            }
        }
    }
}

/// Runs the graph of `cg` in namespace `ns` (node specs written into `specs`, logs into
/// `logs`) to its end and reports it.
pub(crate) fn supervise(
    cg: &CheckedGraph,
    opts: &LaunchOptions,
    ns: &LaunchNamespace,
    specs: &Path,
    logs: &Path,
    t0: Instant,
) -> Result<LaunchReport, LaunchError> {
    let part = (opts.host.as_deref())
        .map(|h| Part::of(cg, h))
        .transpose()
        .map_err(LaunchError::Hosts)?;
    let ports = Ports::open(ns)?;
    let mut procs = prepare(cg, opts, ns, specs, logs, part.as_ref())?;
    let waitset = WaitSetBuilder::new()
        .signal_handling_mode(SignalHandlingMode::HandleTerminationRequests)
        .create::<Svc>()
        .map_err(|e| SdkError::transport("launcher waitset", e))?;
    let _guard = waitset
        .attach_notification(&ports.status_listener)
        .map_err(|e| SdkError::transport("attach status", e))?;
    let recorder = start_recorder(cg, opts, ns, part.as_ref())?;
    let player = (opts.replay.clone())
        .map(|rec| Player::start(&ns.prefix, &ns.root, rec, cg))
        .transpose()
        .map_err(io_err(&opts.out_dir))?;
    let root = ns.root.display().to_string();
    let bridge = (part.map(|p| Bridge::start(&ns.prefix, &root, p, cg)))
        .transpose()
        .map_err(LaunchError::Hosts)?;
    let came = (bridge.as_ref()).map_or(Ok(()), |b| b.await_peers(&|| wait_interrupted(&waitset)));
    let mut outcome = match (came, start_all(&mut procs)) {
        (Err(why), _) => Outcome::Hosts(why),
        (Ok(()), Some(failed)) => failed,
        (Ok(()), None) => {
            let links = Links {
                player: player.as_ref(),
                bridge: bridge.as_ref(),
            };
            follow(&ports, &waitset, &mut procs, opts.echo, links)
        }
    };
    if let (Outcome::Completed, Some(b)) = (&outcome, &bridge) {
        outcome = await_hosts(&ports, &waitset, &mut procs, opts.echo, b);
    }
    if matches!(outcome, Outcome::Completed) {
        linger(&ports, &waitset, &mut procs, opts.echo);
    }
    if let (Some(b), (false, Some(why), _)) = (&bridge, describe(&procs, &outcome)) {
        b.say(&why);
    }
    let record = recorder.map(Recorder::finish);
    let replay = player.map(Player::finish);
    if let Outcome::Aborted(why) = &mut outcome {
        let error = replay.as_ref().and_then(|r| r.error.as_deref());
        *why = format!(
            "the playback stopped early: {}",
            error.unwrap_or("no reason given")
        );
    }
    stop_all(&ports, &mut procs, &outcome, opts.echo);
    let mut report = report(cg, ns, &procs, outcome, t0);
    (report.record, report.replay) = (record, replay);
    report.bridge = bridge.map(Bridge::finish);
    Ok(report)
}

/// Every topic output of the graph (of this host's nodes), as the recorder taps it.
fn topic_wires(cg: &CheckedGraph, part: Option<&Part>) -> Vec<Wire> {
    let mut wires = Vec::new();
    for n in cg.nodes.iter().filter(|n| runs_here(part, n)) {
        for p in (n.descriptor.outputs.iter()).filter(|p| p.pattern == TOPIC_PATTERN) {
            wires.push(Wire {
                service: n.outputs[&p.name].clone(),
                producer: n.entry.id.clone(),
                port: p.name.clone(),
                message: p.message.clone(),
            });
        }
    }
    wires
}

/// The recorder of the launch when it records (before any node starts, so that it is
/// among the readers every writer waits for).
fn start_recorder(
    cg: &CheckedGraph,
    opts: &LaunchOptions,
    ns: &LaunchNamespace,
    part: Option<&Part>,
) -> Result<Option<Recorder>, LaunchError> {
    if !opts.record {
        return Ok(None);
    }
    // The graph as it runs, as `launch` wrote it: the recording's attachment is that file.
    let graph_file = opts.out_dir.join("graph.toml");
    let graph = std::fs::read_to_string(&graph_file).map_err(io_err(&graph_file))?;
    let path = opts.out_dir.join(RECORD_FILE);
    Recorder::start(
        &ns.prefix,
        &ns.root,
        topic_wires(cg, part),
        path.clone(),
        graph,
    )
    .map(Some)
    .map_err(io_err(&path))
}

/// The graph's shared sections as every node receives them.
fn sections(cg: &CheckedGraph) -> BTreeMap<String, serde_json::Value> {
    let f = &cg.graph.file;
    [
        ("robot", serde_json::to_value(&f.robot)),
        ("constraints", serde_json::to_value(&f.constraints)),
        ("terrain", serde_json::to_value(&f.terrain)),
        ("plan", serde_json::to_value(&f.plan)),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v.expect("sections serialise")))
    .collect()
}

/// True when node `n` runs in this launch: every node, or this host's part's.
fn runs_here(part: Option<&Part>, n: &CheckedNode) -> bool {
    part.is_none_or(|p| p.local.contains(&n.entry.id))
}

/// Readers of service `svc` in this launch, the recorder's and the bridge's taps counted.
fn readers(cg: &CheckedGraph, part: Option<&Part>, svc: &str, recorded: bool) -> usize {
    let graph = part.map_or_else(|| cg.readers_of(svc), |p| p.readers(cg, svc));
    graph + usize::from(recorded)
}

/// Writes the spec of every node of this launch and returns the processes, not yet started.
fn prepare<'a>(
    cg: &'a CheckedGraph,
    opts: &LaunchOptions,
    ns: &LaunchNamespace,
    specs: &Path,
    logs: &Path,
    part: Option<&Part>,
) -> Result<Vec<Proc<'a>>, LaunchError> {
    let out_dir = std::fs::canonicalize(&opts.out_dir).map_err(io_err(&opts.out_dir))?;
    let graph_dir = std::fs::canonicalize(cg.graph.dir()).unwrap_or_else(|_| cg.graph.dir());
    let sections = sections(cg);
    let mut procs = Vec::with_capacity(cg.nodes.len());
    let here = cg.nodes.iter().filter(|n| runs_here(part, n));
    for (index, n) in here.enumerate() {
        let spec = NodeSpec {
            id: n.entry.id.clone(),
            plugin: n.descriptor.name.clone(),
            iox_prefix: ns.prefix.clone(),
            iox_root: ns.root.display().to_string(),
            out_dir: out_dir.display().to_string(),
            params: n.params.clone(),
            graph: sections.clone(),
            inputs: n.inputs.clone(),
            outputs: n.outputs.clone(),
            readers: (n.descriptor.outputs.iter())
                .map(|p| {
                    let recorded =
                        opts.record && p.pattern == TOPIC_PATTERN && Tap::reads(&p.message);
                    let svc = &n.outputs[&p.name];
                    (p.name.clone(), readers(cg, part, svc, recorded))
                })
                .collect(),
            graph_dir: graph_dir.display().to_string(),
            index,
        };
        let spec_path = specs.join(format!("{}.json", n.entry.id));
        let json = serde_json::to_vec_pretty(&spec).expect("spec serialises");
        std::fs::write(&spec_path, json).map_err(io_err(&spec_path))?;
        let log_path = logs.join(format!("{}.log", n.entry.id));
        let _ = std::fs::remove_file(&log_path);
        procs.push(Proc::new(n, spec_path, log_path));
    }
    Ok(procs)
}

/// Starts every process in graph order; the failure if one cannot start.
fn start_all(procs: &mut [Proc]) -> Option<Outcome> {
    for p in procs.iter_mut() {
        p.first_start = Instant::now();
        if let Err(e) = spawn(p) {
            return Some(Outcome::Failed {
                node: p.node.entry.id.clone(),
                reason: format!("cannot start {}: {e}", p.node.exe.display()),
            });
        }
    }
    None
}

/// True when the wait ended because the launcher was interrupted (Ctrl-C, SIGTERM).
fn wait_interrupted(waitset: &WaitSet<Svc>) -> bool {
    let r =
        waitset.wait_and_process_once_with_timeout(|_| CallbackProgression::Continue, REAP_PERIOD);
    matches!(
        r,
        Ok(WaitSetRunResult::Interrupt) | Ok(WaitSetRunResult::TerminationRequest)
    )
}

/// The launcher's threads that a launch may depend on.
#[derive(Clone, Copy)]
struct Links<'a> {
    /// The replay's player.
    player: Option<&'a Player>,
    /// The link to the other hosts.
    bridge: Option<&'a Bridge>,
}

/// Follows status events and exits until the graph completes, a node fails, the replay's
/// player fails, another host is lost or fails, or the launcher is interrupted.
fn follow(
    ports: &Ports,
    waitset: &WaitSet<Svc>,
    procs: &mut [Proc],
    echo: bool,
    links: Links,
) -> Outcome {
    loop {
        if wait_interrupted(waitset) {
            return Outcome::Interrupted;
        }
        if links.player.is_some_and(Player::stopped_early) {
            return Outcome::Aborted(String::new());
        }
        if let Some(why) = links.bridge.and_then(Bridge::trouble) {
            return Outcome::Hosts(why);
        }
        ports.read_status(procs, echo);
        if let Some(failed) = procs.iter_mut().find_map(check) {
            return failed;
        }
        let finished = procs.iter().all(|p| {
            let exited_ok = p.status.is_some_and(|s| s.success()) && p.child.is_none();
            let up = if p.node.is_service() { p.ready } else { p.done };
            up || exited_ok
        });
        if finished && links.player.is_none_or(Player::sent_all) {
            return Outcome::Completed;
        }
    }
}

/// Reaps `p` if it exited (restarting it when its policy allows) and checks its timeout;
/// the failure, if it failed.
fn check(p: &mut Proc) -> Option<Outcome> {
    let id = p.node.entry.id.clone();
    let failed = |reason| {
        Some(Outcome::Failed {
            node: id.clone(),
            reason,
        })
    };
    if let Some(st) = p.reap() {
        if st.success() {
            return None;
        }
        let entry = &p.node.entry;
        if entry.restart == Restart::OnFailure && p.restarts < entry.max_restarts {
            p.restarts += 1;
            let (n, max) = (p.restarts, entry.max_restarts);
            eprintln!(
                "vtt: node `{id}` {}; restarting ({n} of {max})",
                describe_status(&st)
            );
            return spawn(p)
                .err()
                .and_then(|e| failed(format!("restart failed: {e}")));
        }
        let reported = p
            .failure
            .as_ref()
            .map(|f| format!(": {f}"))
            .unwrap_or_default();
        return failed(format!("{}{reported}", describe_status(&st)));
    }
    let limit = p.node.entry.timeout?;
    (p.child.is_some() && p.first_start.elapsed().as_secs_f64() > limit)
        .then(|| failed(format!("exceeded its timeout of {limit} s")))
        .flatten()
}

/// After this host's part completed: says so, and waits (its nodes still serving) until
/// every other host has said so too, one is lost or fails, a node here fails, or the
/// launcher is interrupted.
fn await_hosts(
    ports: &Ports,
    waitset: &WaitSet<Svc>,
    procs: &mut [Proc],
    echo: bool,
    bridge: &Bridge,
) -> Outcome {
    bridge.say("done");
    loop {
        if bridge.peers_done() {
            return Outcome::Completed;
        }
        if wait_interrupted(waitset) {
            return Outcome::Interrupted;
        }
        if let Some(why) = bridge.trouble() {
            return Outcome::Hosts(why);
        }
        ports.read_status(procs, echo);
        if let Some(failed) = procs.iter_mut().find_map(check) {
            return failed;
        }
    }
}

/// After a completed graph: waits until every lingering node has exited, or the launcher
/// is interrupted.
fn linger(ports: &Ports, waitset: &WaitSet<Svc>, procs: &mut [Proc], echo: bool) {
    let lingering: Vec<String> = (procs.iter())
        .filter(|p| p.lingering && p.child.is_some())
        .map(|p| format!("`{}`", p.node.entry.id))
        .collect();
    if !lingering.is_empty() {
        let who = lingering.join(", ");
        eprintln!("vtt: the graph is done; {who} stays up (Ctrl-C ends the launch)");
    }
    while procs.iter().any(|p| p.lingering && p.child.is_some()) {
        if wait_interrupted(waitset) {
            break;
        }
        ports.read_status(procs, echo);
        for p in procs.iter_mut().filter(|p| p.lingering) {
            p.reap();
        }
    }
}

/// Stops whatever still runs: the stop event (and, unless the graph completed, SIGINT),
/// then SIGTERM, then SIGKILL, [`STOP_GRACE`] apart; reads the last status events.
fn stop_all(ports: &Ports, procs: &mut [Proc], outcome: &Outcome, echo: bool) {
    let _ = (ports.control).notify_with_custom_event_id(EventId::new(transport::STOP_EVENT));
    let completed = matches!(outcome, Outcome::Completed);
    for (step, sig) in [libc::SIGINT, libc::SIGTERM, libc::SIGKILL]
        .into_iter()
        .enumerate()
    {
        let running: Vec<&Child> = procs.iter().filter_map(|p| p.child.as_ref()).collect();
        if running.is_empty() {
            break;
        }
        if step > 0 || !completed {
            running.iter().for_each(|c| signal(c, sig));
        }
        let until = Instant::now() + STOP_GRACE;
        loop {
            ports.read_status(procs, echo);
            let mut running = 0;
            for p in procs.iter_mut() {
                p.reap();
                running += p.child.is_some() as usize;
            }
            if running == 0 || Instant::now() >= until {
                break;
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }
    for p in procs.iter_mut() {
        if let Some(c) = p.child.as_mut() {
            let _ = c.kill();
            p.reap_or_wait(true);
        }
    }
    ports.read_status(procs, echo);
}

/// The launch report of `procs` ending with `outcome`.
fn report(
    cg: &CheckedGraph,
    ns: &LaunchNamespace,
    procs: &[Proc],
    outcome: Outcome,
    t0: Instant,
) -> LaunchReport {
    let (success, error, failed_node) = describe(procs, &outcome);
    LaunchReport {
        graph: cg.graph.path.display().to_string(),
        success,
        error,
        failed_node,
        wall_s: t0.elapsed().as_secs_f64(),
        iox_prefix: ns.prefix.clone(),
        leftovers: vec![],
        record: None,
        replay: None,
        bridge: None,
        peak_rss: PeakRss::of(procs.iter().filter_map(|p| p.peak_rss_kib)),
        nodes: procs
            .iter()
            .map(|p| (p.node.entry.id.clone(), p.report()))
            .collect(),
    }
}

/// Success, the error and the failed node of a launch of `procs` that ends with `outcome`.
fn describe(procs: &[Proc], outcome: &Outcome) -> (bool, Option<String>, Option<String>) {
    match outcome {
        Outcome::Completed => (true, None, None),
        Outcome::Interrupted => (
            false,
            Some("interrupted: the graph was stopped".into()),
            None,
        ),
        Outcome::Aborted(why) | Outcome::Hosts(why) => (false, Some(why.clone()), None),
        Outcome::Failed { node, reason } => {
            let plugin = (procs.iter())
                .find(|p| p.node.entry.id == *node)
                .map(|p| p.node.descriptor.name.clone())
                .unwrap_or_default();
            let error = format!("node `{node}` ({plugin}) failed: {reason}");
            (false, Some(error), Some(node.clone()))
        }
    }
}
