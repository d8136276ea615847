//! The per-process node context: spec, parameters, ports, logging and stop handling.

use std::fmt::Debug;
use std::path::PathBuf;
use std::rc::Rc;
use std::time::{Duration, Instant};

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::prelude::*;
use iceoryx2::waitset::WaitSetRunResult;
use serde::de::DeserializeOwned;
use vtt_schemas::{LogLevel, NodeEvent, NodeEventKind};

use crate::ports::{Counters, Qos, Wakeable};
use crate::transport::{self, Svc};
use crate::{
    Client, Input, NodeSpec, Output, PluginDescriptor, SdkError, Server, SliceInput, SliceOutput,
};

/// Parameter `name` of a node's parameter map, deserialised (used by plugins and by tools
/// that run a plugin's algorithm in-process with the same parameters).
pub fn param_from<T: DeserializeOwned>(params: &crate::Params, name: &str) -> Result<T, SdkError> {
    let v = params.get(name).ok_or_else(|| SdkError::Param {
        name: name.into(),
        reason: "missing".into(),
    })?;
    serde_json::from_value(v.clone()).map_err(|e| SdkError::Param {
        name: name.into(),
        reason: e.to_string(),
    })
}

/// Why [`NodeContext::wait`] returned.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wake {
    /// At least one of the inputs announced data.
    Data,
    /// The timeout passed without data.
    Timeout,
}

/// A running node: its spec, its iceoryx2 node and its link to the launcher.
pub struct NodeContext {
    /// What keeps every output opened so far alive until the node ends (first field: it is
    /// dropped before the iceoryx2 node).
    outputs: std::cell::RefCell<Vec<Box<dyn std::any::Any>>>,
    /// The `Ready` event has been sent.
    ready_sent: std::cell::Cell<bool>,
    spec: NodeSpec,
    node: Node<Svc>,
    status: Publisher<Svc, NodeEvent, ()>,
    status_notifier: Notifier<Svc>,
    control: Listener<Svc>,
    counters: Rc<Counters>,
    /// What the node counts of its own work ([`Self::set_count`]), sent with `done`.
    counts: std::cell::RefCell<std::collections::BTreeMap<String, u64>>,
    /// Latched once a stop was seen (the signal flag is consumed when read).
    stopped: std::cell::Cell<bool>,
    /// When [`Self::stop_requested`] last drained the control listener.
    last_poll: std::cell::Cell<Instant>,
}

/// Longest a stop request goes unseen by [`NodeContext::stop_requested`]: it drains the
/// control listener at most this often (a drain costs a few microseconds: 14 % of a trench
/// search of 159 000 iterations that polled every iteration).
const STOP_POLL: Duration = Duration::from_millis(1);

/// True once SIGINT or SIGTERM has reached this process. iceoryx2's flag is consumed when
/// read; it is latched here so that every part of the SDK that asks (the context, a writer
/// waiting for its readers) sees it.
pub(crate) fn termination_signalled() -> bool {
    use std::sync::atomic::{AtomicBool, Ordering};
    static SEEN: AtomicBool = AtomicBool::new(false);
    if iceoryx2_bb_posix::signal::SignalHandler::termination_requested() {
        SEEN.store(true, Ordering::Relaxed);
    }
    SEEN.load(Ordering::Relaxed)
}

/// How long an ending node waits for the launcher to confirm its final status event.
const ACK_WAIT: Duration = Duration::from_secs(1);

impl NodeContext {
    /// Builds the context from the spec file named by [`crate::NODE_SPEC_ENV`].
    pub fn from_env(descriptor: &PluginDescriptor) -> Result<Self, SdkError> {
        let path = std::env::var(crate::NODE_SPEC_ENV).map_err(|_| SdkError::NoSpec)?;
        let text = std::fs::read_to_string(&path).map_err(|e| SdkError::BadSpec {
            path: path.clone(),
            reason: e.to_string(),
        })?;
        let spec: NodeSpec = serde_json::from_str(&text).map_err(|e| SdkError::BadSpec {
            path: path.clone(),
            reason: e.to_string(),
        })?;
        if spec.plugin != descriptor.name {
            return Err(SdkError::BadSpec {
                path,
                reason: format!(
                    "spec is for plugin {:?}, this is {:?}",
                    spec.plugin, descriptor.name
                ),
            });
        }
        Self::new(spec)
    }

    /// Builds the context from a spec (used by [`Self::from_env`] and by in-process tests).
    pub fn new(spec: NodeSpec) -> Result<Self, SdkError> {
        set_log_level(LogLevel::Warn.into_iox());
        // iceoryx2 installs its SIGINT/SIGTERM handler on first use; use it now, so that a
        // stop during any part of the body (not only inside a wait) is a clean stop rather
        // than the signal's default action.
        let signalled = termination_signalled();
        let node = transport::create_node(&spec.iox_prefix, &spec.iox_root, &spec.id)?;
        let status = transport::open_status(&node)?
            .publisher_builder()
            .create()
            .map_err(|e| SdkError::transport("create status publisher", e))?;
        let status_notifier = transport::open_event(&node, transport::STATUS_SERVICE)?
            .notifier_builder()
            .create()
            .map_err(|e| SdkError::transport("create status notifier", e))?;
        let control = transport::open_event(&node, transport::CONTROL_SERVICE)?
            .listener_builder()
            .create()
            .map_err(|e| SdkError::transport("create control listener", e))?;
        Ok(Self {
            outputs: Default::default(),
            ready_sent: std::cell::Cell::new(false),
            spec,
            node,
            status,
            status_notifier,
            control,
            counters: Rc::new(Counters::default()),
            counts: Default::default(),
            stopped: std::cell::Cell::new(signalled),
            last_poll: std::cell::Cell::new(Instant::now()),
        })
    }

    /// Payload bytes this node's slice ports have copied so far (the copying `send` and
    /// `try_recv`; loaned sends and borrowed receives copy nothing).
    pub fn payload_bytes_copied(&self) -> u64 {
        self.counters.bytes_copied.get()
    }

    /// The node's spec.
    pub fn spec(&self) -> &NodeSpec {
        &self.spec
    }

    /// The node's id in the graph.
    pub fn id(&self) -> &str {
        &self.spec.id
    }

    /// The launch's output directory.
    pub fn out_dir(&self) -> PathBuf {
        PathBuf::from(&self.spec.out_dir)
    }

    /// Parameter `name`, deserialised (the launcher has filled in declared defaults).
    pub fn param<T: DeserializeOwned>(&self, name: &str) -> Result<T, SdkError> {
        param_from(&self.spec.params, name)
    }

    /// Shared graph section `name` (`robot`, `constraints`, `terrain`, `plan`), deserialised.
    pub fn section<T: DeserializeOwned>(&self, name: &str) -> Result<T, SdkError> {
        let v = self
            .spec
            .graph
            .get(name)
            .cloned()
            .unwrap_or(serde_json::Value::Object(Default::default()));
        serde_json::from_value(v).map_err(|e| SdkError::Param {
            name: format!("[{name}]"),
            reason: e.to_string(),
        })
    }

    fn service_of(&self, port: &str, output: bool) -> Result<String, SdkError> {
        let map = if output {
            &self.spec.outputs
        } else {
            &self.spec.inputs
        };
        map.get(port)
            .cloned()
            .ok_or_else(|| SdkError::UnknownPort(port.into()))
    }

    fn readers_of(&self, port: &str) -> usize {
        self.spec.readers.get(port).copied().unwrap_or(0)
    }

    /// Opens output port `port` for single messages.
    pub fn output<T: Debug + ZeroCopySend + Copy + 'static>(
        &self,
        port: &str,
        qos: Qos,
    ) -> Result<Output<T>, SdkError> {
        let svc = self.service_of(port, true)?;
        let out = Output::open(
            &self.node,
            port,
            &svc,
            qos,
            self.readers_of(port),
            self.counters.clone(),
        )?;
        self.outputs.borrow_mut().push(out.keep_alive());
        Ok(out)
    }

    /// Opens input port `port` for single messages.
    pub fn input<T: Debug + ZeroCopySend + Copy + 'static>(
        &self,
        port: &str,
        qos: Qos,
    ) -> Result<Input<T>, SdkError> {
        let svc = self.service_of(port, false)?;
        Input::open(&self.node, port, &svc, qos, self.counters.clone())
    }

    /// Opens output port `port` for slices with a header.
    pub fn slice_output<
        T: Debug + ZeroCopySend + Copy + 'static,
        H: Debug + ZeroCopySend + Copy + Default + 'static,
    >(
        &self,
        port: &str,
        qos: Qos,
    ) -> Result<SliceOutput<T, H>, SdkError> {
        let svc = self.service_of(port, true)?;
        let out = SliceOutput::open(
            &self.node,
            port,
            &svc,
            qos,
            self.readers_of(port),
            self.counters.clone(),
        )?;
        self.outputs.borrow_mut().push(out.keep_alive());
        Ok(out)
    }

    /// Opens input port `port` for slices with a header.
    pub fn slice_input<
        T: Debug + ZeroCopySend + Copy + 'static,
        H: Debug + ZeroCopySend + Copy + Default + 'static,
    >(
        &self,
        port: &str,
        qos: Qos,
    ) -> Result<SliceInput<T, H>, SdkError> {
        let svc = self.service_of(port, false)?;
        SliceInput::open(&self.node, port, &svc, qos, self.counters.clone())
    }

    /// Opens the serving side of request-response port `port` (an output of the plugin).
    pub fn server<
        Req: Debug + ZeroCopySend + Copy + 'static,
        Resp: Debug + ZeroCopySend + Copy + 'static,
    >(
        &self,
        port: &str,
    ) -> Result<Server<Req, Resp>, SdkError> {
        let svc = self.service_of(port, true)?;
        Server::open(&self.node, port, &svc, self.counters.clone())
    }

    /// Opens the calling side of request-response port `port` (an input of the plugin).
    pub fn client<
        Req: Debug + ZeroCopySend + Copy + 'static,
        Resp: Debug + ZeroCopySend + Copy + 'static,
    >(
        &self,
        port: &str,
    ) -> Result<Client<Req, Resp>, SdkError> {
        let svc = self.service_of(port, false)?;
        Client::open(&self.node, port, &svc, self.counters.clone())
    }

    /// Sleeps until one of `inputs` announces data, the timeout passes, or a stop is requested
    /// (launcher control event, SIGINT or SIGTERM: then `Err(StopRequested)`).
    pub fn wait(
        &self,
        inputs: &[&dyn Wakeable],
        timeout: Option<Duration>,
    ) -> Result<Wake, SdkError> {
        if self.stopped.get() {
            return Err(SdkError::StopRequested);
        }
        let waitset = WaitSetBuilder::new()
            .signal_handling_mode(SignalHandlingMode::HandleTerminationRequests)
            .create::<Svc>()
            .map_err(|e| SdkError::transport("create waitset", e))?;
        let control_guard = waitset
            .attach_notification(&self.control)
            .map_err(|e| SdkError::transport("attach control", e))?;
        let mut guards = Vec::with_capacity(inputs.len());
        for i in inputs {
            guards.push(
                waitset
                    .attach_notification(i.listener())
                    .map_err(|e| SdkError::transport(&format!("attach {}", i.port()), e))?,
            );
        }
        let mut stop = false;
        let mut data = false;
        let on_event = |id: WaitSetAttachmentId<Svc>| {
            if id.has_event_from(&control_guard) {
                stop |= drain(&self.control);
            }
            for (g, i) in guards.iter().zip(inputs) {
                if id.has_event_from(g) {
                    drain(i.listener());
                    data = true;
                }
            }
            CallbackProgression::Continue
        };
        let result = match timeout {
            Some(t) => waitset.wait_and_process_once_with_timeout(on_event, t),
            None => waitset.wait_and_process_once(on_event),
        }
        .map_err(|e| SdkError::transport("wait", e))?;
        let stop = stop
            || matches!(
                result,
                WaitSetRunResult::TerminationRequest | WaitSetRunResult::Interrupt
            );
        if stop {
            self.stopped.set(true);
        }
        match result {
            _ if stop => Err(SdkError::StopRequested),
            _ if data => Ok(Wake::Data),
            _ => Ok(Wake::Timeout),
        }
    }

    /// The listener of the launcher's stop event (for loops that keep their own WaitSet).
    pub(crate) fn control_listener(&self) -> &Listener<Svc> {
        &self.control
    }

    /// True when a stop has been seen (no polling).
    pub(crate) fn stop_latched(&self) -> bool {
        self.stopped.get()
    }

    /// Records that a stop was seen elsewhere (a loop with its own WaitSet).
    pub(crate) fn latch_stop(&self) {
        self.stopped.set(true);
    }

    /// True when a stop has been requested (non-blocking; for long computations to poll
    /// between iterations). A request is seen within [`STOP_POLL`] (1 ms) of arriving.
    pub fn stop_requested(&self) -> bool {
        if !self.stopped.get() && self.last_poll.get().elapsed() >= STOP_POLL {
            self.poll_stop();
        }
        self.stopped.get()
    }

    /// Like [`Self::stop_requested`] but always looks (for loops about to sleep).
    pub(crate) fn poll_stop(&self) -> bool {
        // No syscall: the control listener is drained and iceoryx2's signal flag read.
        self.last_poll.set(Instant::now());
        if !self.stopped.get() && (drain(&self.control) || termination_signalled()) {
            self.stopped.set(true);
        }
        self.stopped.get()
    }

    /// Serves until the launcher asks the node to stop, handing the history of `outputs` to
    /// every reader that joins meanwhile (a restarted node, say).
    pub fn serve_history(&self, outputs: &[&dyn crate::ports::Refresh]) -> Result<(), SdkError> {
        self.ready();
        let wakeables: Vec<&dyn Wakeable> = outputs.iter().map(|o| o.as_wakeable()).collect();
        loop {
            match self.wait(&wakeables, None) {
                Err(SdkError::StopRequested) => return Ok(()),
                Err(e) => return Err(e),
                Ok(_) => outputs.iter().for_each(|o| o.refresh()),
            }
        }
    }

    fn event(&self, kind: NodeEventKind, level: LogLevel, text: &str) {
        let mut e = NodeEvent::new(kind, level, text).with_node_id(&self.spec.id);
        e.msgs_in = self.counters.msgs_in.get();
        e.msgs_out = self.counters.msgs_out.get();
        // Reporting must never take a node down: a launcher that has gone away is noticed
        // through the parent-death signal, not here.
        if self.status.send_copy(e).is_ok() {
            let _ = self.status_notifier.notify();
        }
    }

    /// Logs `text` at `level` to stderr (the node's log file) and to the launcher.
    pub fn log(&self, level: LogLevel, text: &str) {
        eprintln!("[{}] {}", level.name(), text);
        self.event(NodeEventKind::Log, level, text);
    }

    /// Logs at info level.
    pub fn info(&self, text: &str) {
        self.log(LogLevel::Info, text);
    }

    /// Logs at warn level.
    pub fn warn(&self, text: &str) {
        self.log(LogLevel::Warn, text);
    }

    /// Tells the launcher this node's products are published. A service need not call it:
    /// the SDK does when the node starts serving ([`Self::serve_history`],
    /// [`crate::Server::serve`]); a node that is ready earlier may say so.
    pub fn ready(&self) {
        if !self.ready_sent.replace(true) {
            self.event(NodeEventKind::Ready, LogLevel::Info, "ready");
        }
    }

    /// The end of a task's body ([`crate::run`]): a task that opened outputs reports its work
    /// done and stays up, its publishers with it (a slow reader may not have taken every
    /// sample yet), until the launcher stops the graph.
    pub(crate) fn hold_outputs(&self) -> Result<(), SdkError> {
        if self.outputs.borrow().is_empty() || self.stopped.get() {
            return Ok(());
        }
        self.done();
        self.wait_for_stop()
    }

    /// For task nodes that serve people after their work (a viewer's server): reports the
    /// work done and that the node lingers, then sleeps until `for_at_most` has passed (`None`:
    /// forever) or a stop is requested. The launcher counts the node as done, keeps the
    /// launch up meanwhile, and an interrupt then ends the launch as completed.
    pub fn linger(&self, for_at_most: Option<Duration>) -> Result<(), SdkError> {
        self.event(NodeEventKind::Linger, LogLevel::Info, "lingering");
        let deadline = for_at_most.map(|d| std::time::Instant::now() + d);
        loop {
            let left = deadline.map(|d| d.saturating_duration_since(std::time::Instant::now()));
            if left == Some(Duration::ZERO) {
                return Ok(());
            }
            match self.wait(&[], left) {
                Err(SdkError::StopRequested) => return Ok(()),
                Err(e) => return Err(e),
                Ok(_) => {}
            }
        }
    }

    /// For task nodes that answer their readers after their work (a planner that replans
    /// when MPT refuses a step): reports the work done, as a task that holds its outputs
    /// does, and returns, so that the node goes on reading its inputs until a stop is
    /// requested. The launcher counts the node done; a failure later still fails the launch.
    pub fn report_done(&self) {
        self.done();
    }

    /// Sleeps until a stop is requested.
    pub fn wait_for_stop(&self) -> Result<(), SdkError> {
        loop {
            match self.wait(&[], None) {
                Err(SdkError::StopRequested) => return Ok(()),
                Err(e) => return Err(e),
                Ok(_) => {}
            }
        }
    }

    /// Sends `done`; its text is the node's counts as a JSON object when it keeps any
    /// ([`Self::set_count`]), else "done".
    pub(crate) fn done(&self) {
        let counts = self.counts.borrow();
        let text = match counts.is_empty() {
            true => "done".to_string(),
            false => serde_json::json!({ "counts": *counts }).to_string(),
        };
        self.event(NodeEventKind::Done, LogLevel::Info, &text);
    }

    /// Sets a count of the node's own work (`name`: `refusals`, `replans`, ...) that the
    /// launcher puts in `summary.json` under the node's `counts`, as of its last `done`.
    pub fn set_count(&self, name: &str, n: u64) {
        self.counts.borrow_mut().insert(name.to_string(), n);
    }

    /// The last event of a node that ends: `done`, or `failed` with the reason.
    pub(crate) fn finish(&self, failure: Option<&str>) {
        self.acknowledged(|| match failure {
            None => self.done(),
            Some(why) => {
                eprintln!("[ERROR] {why}");
                self.event(NodeEventKind::Failed, LogLevel::Error, why);
            }
        });
    }

    /// Sends an event with `send` and waits, up to [`ACK_WAIT`], until the launcher says it
    /// has read it. A status publisher that goes away before the launcher's subscriber has
    /// connected to it takes its samples with it: a node that ends within milliseconds of its
    /// start lost its final event (and with it the failure reason and message counts).
    fn acknowledged(&self, send: impl FnOnce()) {
        let ack = transport::open_event(&self.node, transport::ACK_SERVICE)
            .and_then(|s| {
                s.listener_builder()
                    .create()
                    .map_err(|e| SdkError::transport("create ack listener", e))
            })
            .ok();
        send();
        let Some(ack) = ack else { return };
        let deadline = std::time::Instant::now() + ACK_WAIT;
        let mut confirmed = false;
        while !confirmed {
            let left = deadline.saturating_duration_since(std::time::Instant::now());
            if left.is_zero() {
                return;
            }
            if ack
                .timed_wait(|a| confirmed |= a.id.as_value() == self.spec.index, left)
                .is_err()
            {
                return;
            }
        }
    }
}

/// Empties a listener's pending events; true when a stop event was among them.
pub(crate) fn drain(listener: &Listener<Svc>) -> bool {
    let mut stop = false;
    let _ = listener.try_wait(|a| stop |= a.id.as_value() == transport::STOP_EVENT);
    stop
}

trait IntoIox {
    fn into_iox(self) -> iceoryx2::prelude::LogLevel;
}

impl IntoIox for LogLevel {
    fn into_iox(self) -> iceoryx2::prelude::LogLevel {
        match self {
            LogLevel::Debug => iceoryx2::prelude::LogLevel::Debug,
            LogLevel::Info => iceoryx2::prelude::LogLevel::Info,
            LogLevel::Warn => iceoryx2::prelude::LogLevel::Warn,
            LogLevel::Error => iceoryx2::prelude::LogLevel::Error,
        }
    }
}
