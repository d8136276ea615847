//! Request-response ports: an iceoryx2 request-response service plus two event services
//! (`<service>/requests`, `<service>/responses`) so that both sides sleep until there is
//! something to do.

use std::fmt::Debug;
use std::rc::Rc;
use std::time::{Duration, Instant};

use iceoryx2::port::client::Client as IoxClient;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::server::Server as IoxServer;
use iceoryx2::prelude::*;
use iceoryx2::waitset::WaitSetRunResult;

use crate::ports::{Counters, Wakeable};
use crate::transport::{self, Svc, MAX_GRAPH_NODES};
use crate::{NodeContext, SdkError};

/// Requests one client may have in flight.
pub const MAX_ACTIVE_REQUESTS: usize = 4;
/// Attempts of one call before it fails.
pub const CALL_ATTEMPTS: usize = 3;
/// Slice of a blocking wait after which a waiting client checks for a stop request.
const STOP_CHECK: Duration = Duration::from_millis(50);
/// How long each side polls for the other before it sleeps on the event. A wake-up through
/// the event costs two context switches (~100 us round trip on a 2-core VM); a statics answer
/// or the next request of a client mid-trajectory usually comes sooner than this.
const SPIN: Duration = Duration::from_micros(300);

/// Polls `ready` until it is true or [`SPIN`] has passed; true when it became ready. Each
/// poll yields the CPU, so a poller never starves the process it waits for on a busy machine.
fn spin_until(mut ready: impl FnMut() -> bool) -> bool {
    let start = Instant::now();
    while start.elapsed() < SPIN {
        if ready() {
            return true;
        }
        std::thread::yield_now();
    }
    false
}

macro_rules! open_rr {
    ($node:expr, $name:expr, $req:ty, $resp:ty) => {{
        let service = transport::service_name($name)?;
        let verifier = transport::schema_verifier()?;
        transport::reopen(|| {
            $node
                .service_builder(&service)
                .request_response::<$req, $resp>()
                .max_clients(MAX_GRAPH_NODES)
                .max_servers(4)
                .max_nodes(MAX_GRAPH_NODES)
                .max_active_requests_per_client(MAX_ACTIVE_REQUESTS)
                .max_response_buffer_size(2)
                .open_or_create_with_attributes(&verifier)
        })
        .map_err(|e| SdkError::transport(&format!("open request-response {:?}", $name), e))?
    }};
}

fn notifier(node: &Node<Svc>, name: &str) -> Result<Notifier<Svc>, SdkError> {
    transport::open_event(node, name)?
        .notifier_builder()
        .create()
        .map_err(|e| SdkError::transport("create notifier", e))
}

fn listener(node: &Node<Svc>, name: &str) -> Result<Listener<Svc>, SdkError> {
    transport::open_event(node, name)?
        .listener_builder()
        .create()
        .map_err(|e| SdkError::transport("create listener", e))
}

type Pending<Req, Resp> = iceoryx2::pending_response::PendingResponse<Svc, Req, (), Resp, ()>;

/// The calling side of a request-response port.
pub struct Client<
    Req: Debug + ZeroCopySend + Copy + 'static,
    Resp: Debug + ZeroCopySend + Copy + 'static,
> {
    port: String,
    client: IoxClient<Svc, Req, (), Resp, ()>,
    requests: Notifier<Svc>,
    responses: Listener<Svc>,
    counters: Rc<Counters>,
}

impl<Req: Debug + ZeroCopySend + Copy + 'static, Resp: Debug + ZeroCopySend + Copy + 'static>
    Client<Req, Resp>
{
    pub(crate) fn open(
        node: &Node<Svc>,
        port: &str,
        service: &str,
        counters: Rc<Counters>,
    ) -> Result<Self, SdkError> {
        let svc = open_rr!(node, service, Req, Resp);
        let client = svc
            .client_builder()
            .create()
            .map_err(|e| SdkError::transport("create client", e))?;
        Ok(Self {
            port: port.into(),
            client,
            requests: notifier(node, &format!("{service}/requests"))?,
            responses: listener(node, &format!("{service}/responses"))?,
            counters,
        })
    }

    /// Sends `req` and waits up to `timeout` for its response, and so up to
    /// [`CALL_ATTEMPTS`] times: a request whose server went away unanswered, or that got no
    /// answer in time (the server was killed and restarted, say), is sent again. A stop request
    /// interrupts the wait (`Err(StopRequested)`); no answer after the last attempt is
    /// `Err(Timeout)` naming the port.
    pub fn call(&self, ctx: &NodeContext, req: &Req, timeout: Duration) -> Result<Resp, SdkError> {
        for _ in 0..CALL_ATTEMPTS {
            match self.attempt(ctx, req, Instant::now() + timeout) {
                Err(None) => continue,
                Err(Some(e)) => return Err(e),
                Ok(r) => return Ok(r),
            }
        }
        Err(SdkError::Timeout {
            port: self.port.clone(),
            seconds: timeout.as_secs_f64() * CALL_ATTEMPTS as f64,
        })
    }

    /// Answers to `reqs`, in order, with up to [`MAX_ACTIVE_REQUESTS`] of them in flight:
    /// the first ones are sent, `meanwhile` runs (the caller's own work, overlapping the
    /// server's), then each answer is awaited and the next request sent in its place. A
    /// request that got no answer in time is asked again as [`Self::call`] asks.
    pub fn call_many(
        &self,
        ctx: &NodeContext,
        reqs: &[Req],
        timeout: Duration,
        meanwhile: &mut dyn FnMut(),
    ) -> Result<Vec<Resp>, SdkError> {
        let send = |i: usize| {
            let deadline = Instant::now() + timeout;
            (i, deadline, self.send_one(ctx, &reqs[i], deadline))
        };
        let first = reqs.len().min(MAX_ACTIVE_REQUESTS);
        let mut in_flight: std::collections::VecDeque<_> = (0..first).map(send).collect();
        let mut sent = first;
        meanwhile();
        let mut out = Vec::with_capacity(reqs.len());
        while let Some((i, deadline, pending)) = in_flight.pop_front() {
            let answer =
                pending.and_then(|mut p| self.receive_one(ctx, &mut p, &reqs[i], deadline));
            out.push(match answer {
                Ok(r) => r,
                Err(None) => self.call(ctx, &reqs[i], timeout)?,
                Err(Some(e)) => return Err(e),
            });
            if sent < reqs.len() {
                in_flight.push_back(send(sent));
                sent += 1;
            }
        }
        Ok(out)
    }

    /// One attempt of [`Self::call`]; `Err(None)` when its deadline passed.
    fn attempt(
        &self,
        ctx: &NodeContext,
        req: &Req,
        deadline: Instant,
    ) -> Result<Resp, Option<SdkError>> {
        let mut pending = self.send_one(ctx, req, deadline)?;
        self.receive_one(ctx, &mut pending, req, deadline)
    }

    fn transport_error(&self, what: &str, e: &dyn Debug) -> Option<SdkError> {
        Some(SdkError::transport(&format!("{what} on {}", self.port), e))
    }

    /// Sends `req` to a connected server. A request sent while no server is connected is
    /// lost: this waits for one (servers announce themselves on the responses event when
    /// they start).
    fn send_one(
        &self,
        ctx: &NodeContext,
        req: &Req,
        deadline: Instant,
    ) -> Result<Pending<Req, Resp>, Option<SdkError>> {
        loop {
            let pending = self
                .client
                .send_copy(*req)
                .map_err(|e| self.transport_error("request", &e))?;
            if pending.number_of_server_connections() > 0 {
                self.requests
                    .notify()
                    .map_err(|e| self.transport_error("notify", &e))?;
                self.counters.msgs_out.set(self.counters.msgs_out.get() + 1);
                return Ok(pending);
            }
            drop(pending);
            self.sleep_until_response(ctx, deadline)?;
        }
    }

    /// Waits for the answer to `pending` (the request `req`); a request whose server let go
    /// of it unanswered (it died) is sent again.
    fn receive_one(
        &self,
        ctx: &NodeContext,
        pending: &mut Pending<Req, Resp>,
        req: &Req,
        deadline: Instant,
    ) -> Result<Resp, Option<SdkError>> {
        loop {
            let connected = pending.is_connected();
            // The server lets go of a request only after answering it: read after the check.
            if let Some(r) = pending
                .receive()
                .map_err(|e| self.transport_error("response", &e))?
            {
                self.counters.msgs_in.set(self.counters.msgs_in.get() + 1);
                return Ok(*r.payload());
            }
            if !connected {
                *pending = self.send_one(ctx, req, deadline)?;
                continue;
            }
            if !spin_until(|| pending.has_response()) {
                self.sleep_until_response(ctx, deadline)?;
            }
        }
    }

    /// Sleeps until a responses event, the deadline (`Err(None)`) or a stop request.
    fn sleep_until_response(
        &self,
        ctx: &NodeContext,
        deadline: Instant,
    ) -> Result<(), Option<SdkError>> {
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return Err(None);
        }
        if ctx.poll_stop() {
            return Err(Some(SdkError::StopRequested));
        }
        self.responses
            .timed_wait(|_| {}, left.min(STOP_CHECK))
            .map(|_| ())
            .map_err(|e| Some(SdkError::transport("wait for response", e)))
    }
}

/// The serving side of a request-response port.
pub struct Server<
    Req: Debug + ZeroCopySend + Copy + 'static,
    Resp: Debug + ZeroCopySend + Copy + 'static,
> {
    port: String,
    server: IoxServer<Svc, Req, (), Resp, ()>,
    requests: Listener<Svc>,
    responses: Notifier<Svc>,
    counters: Rc<Counters>,
}

impl<Req: Debug + ZeroCopySend + Copy + 'static, Resp: Debug + ZeroCopySend + Copy + 'static>
    Server<Req, Resp>
{
    pub(crate) fn open(
        node: &Node<Svc>,
        port: &str,
        service: &str,
        counters: Rc<Counters>,
    ) -> Result<Self, SdkError> {
        let svc = open_rr!(node, service, Req, Resp);
        let server = svc
            .server_builder()
            .create()
            .map_err(|e| SdkError::transport("create server", e))?;
        Ok(Self {
            port: port.into(),
            server,
            requests: listener(node, &format!("{service}/requests"))?,
            responses: notifier(node, &format!("{service}/responses"))?,
            counters,
        })
    }

    /// Answers requests with `handler` until a stop is requested (then `Ok`).
    pub fn serve(
        &self,
        ctx: &NodeContext,
        handler: impl FnMut(&Req) -> Resp,
    ) -> Result<(), SdkError> {
        serve_all(ctx, &[&self.with(handler)])
    }

    /// This server answering with `handler`, one of the ports of [`serve_all`].
    pub fn with<F: FnMut(&Req) -> Resp>(&self, handler: F) -> Handled<'_, Req, Resp, F> {
        Handled {
            server: self,
            handler: std::cell::RefCell::new(handler),
        }
    }
}

/// A server and the handler that answers its requests (see [`Server::with`]).
pub struct Handled<'s, Req, Resp, F>
where
    Req: Debug + ZeroCopySend + Copy + 'static,
    Resp: Debug + ZeroCopySend + Copy + 'static,
{
    server: &'s Server<Req, Resp>,
    handler: std::cell::RefCell<F>,
}

/// One port a [`serve_all`] loop answers.
pub trait Answering {
    /// The event that announces its requests.
    fn requests(&self) -> &Listener<Svc>;
    /// True when a request is waiting.
    fn has_requests(&self) -> bool;
    /// Answers every waiting request and wakes the clients; true when it answered any.
    fn answer_waiting(&self) -> Result<bool, SdkError>;
    /// Tells clients waiting for a server that this one is up.
    fn announce(&self);
}

impl<Req, Resp, F> Answering for Handled<'_, Req, Resp, F>
where
    Req: Debug + ZeroCopySend + Copy + 'static,
    Resp: Debug + ZeroCopySend + Copy + 'static,
    F: FnMut(&Req) -> Resp,
{
    fn requests(&self) -> &Listener<Svc> {
        &self.server.requests
    }

    fn has_requests(&self) -> bool {
        self.server.server.has_requests().unwrap_or(true)
    }

    fn answer_waiting(&self) -> Result<bool, SdkError> {
        let s = self.server;
        let _ = s.requests.try_wait(|_| {});
        let mut answered = false;
        while let Some(active) = s
            .server
            .receive()
            .map_err(|e| SdkError::transport(&format!("receive on {}", s.port), e))?
        {
            s.counters.msgs_in.set(s.counters.msgs_in.get() + 1);
            let resp = (self.handler.borrow_mut())(active.payload());
            // A client that went away is its own problem; the server keeps serving.
            if active.send_copy(resp).is_ok() {
                s.counters.msgs_out.set(s.counters.msgs_out.get() + 1);
            }
            answered = true;
        }
        if answered {
            let _ = s.responses.notify();
        }
        Ok(answered)
    }

    fn announce(&self) {
        let _ = self.server.responses.notify();
    }
}

/// Answers the requests of every port in `ports` until a stop is requested (then `Ok`): one
/// loop, one WaitSet, so a node serves several request-response ports (the single and the
/// batched statics questions, say) from one thread.
pub fn serve_all(ctx: &NodeContext, ports: &[&dyn Answering]) -> Result<(), SdkError> {
    let waitset = WaitSetBuilder::new()
        .signal_handling_mode(SignalHandlingMode::HandleTerminationRequests)
        .create::<Svc>()
        .map_err(|e| SdkError::transport("create waitset", e))?;
    let mut guards = Vec::with_capacity(ports.len() + 1);
    for p in ports.iter() {
        guards.push(
            waitset
                .attach_notification(p.requests())
                .map_err(|e| SdkError::transport("attach requests", e))?,
        );
    }
    guards.push(
        waitset
            .attach_notification(ctx.control_listener())
            .map_err(|e| SdkError::transport("attach control", e))?,
    );
    ctx.ready();
    ports.iter().for_each(|p| p.announce());
    loop {
        for p in ports {
            p.answer_waiting()?;
        }
        if ctx.poll_stop() {
            return Ok(());
        }
        if spin_until(|| ports.iter().any(|p| p.has_requests())) {
            continue;
        }
        match waitset.wait_and_process_once(|_| CallbackProgression::Continue) {
            Ok(WaitSetRunResult::TerminationRequest) | Ok(WaitSetRunResult::Interrupt) => {
                ctx.latch_stop();
                return Ok(());
            }
            Ok(_) => {}
            Err(e) => return Err(SdkError::transport("wait for requests", e)),
        }
    }
}

impl<Req: Debug + ZeroCopySend + Copy + 'static, Resp: Debug + ZeroCopySend + Copy + 'static>
    Wakeable for Server<Req, Resp>
{
    fn port(&self) -> &str {
        &self.port
    }
    fn listener(&self) -> &Listener<Svc> {
        &self.requests
    }
}
