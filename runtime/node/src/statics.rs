//! The client side of the statics service, for any node that asks whether a pose stands:
//! the ports every statics plugin serves (single questions on [`PORT`], batches of up to
//! [`STATICS_BATCH_CAPACITY`] on [`BATCH_PORT`]) and a client that numbers its requests and
//! checks that each answer is for the question asked.

use std::cell::Cell;
use std::time::Duration;

use vtt_schemas::{
    wire_type_name, StaticsBatchRequest, StaticsBatchResponse, StaticsRequest, StaticsResponse,
    SCHEMA_VERSION, STATICS_BATCH_CAPACITY,
};

use crate::{Client, NodeContext, PortDecl, SdkError};

/// The request-response port of the statics service (an output of the server, an input of
/// its clients).
pub const PORT: &str = "statics";

/// The declaration of [`PORT`], the same on both sides.
pub fn port() -> PortDecl {
    PortDecl::service(
        PORT,
        wire_type_name::<StaticsRequest>(),
        "statics requests (vtt::StaticsRequest) answered with vtt::StaticsResponse",
    )
}

/// The request-response port of batched statics questions.
pub const BATCH_PORT: &str = "statics_batch";

/// The declaration of [`BATCH_PORT`], the same on both sides.
pub fn batch_port() -> PortDecl {
    PortDecl::service(
        BATCH_PORT,
        wire_type_name::<StaticsBatchRequest>(),
        "batched statics requests (vtt::StaticsBatchRequest) answered in order with vtt::StaticsBatchResponse",
    )
}

/// Both statics ports: a server declares them as outputs, a client that asks in batches as
/// inputs.
pub fn ports() -> Vec<PortDecl> {
    vec![port(), batch_port()]
}

/// A statics client: numbered requests, answers checked against their request.
pub struct StaticsClient {
    client: Client<StaticsRequest, StaticsResponse>,
    /// Present when the node declares [`BATCH_PORT`].
    batch: Option<Client<StaticsBatchRequest, StaticsBatchResponse>>,
    next_id: Cell<u64>,
    timeout: Duration,
    round_trips: Cell<u64>,
}

crate::params! {
    /// The params every node that asks the statics service declares.
    pub struct ClientParams {
        /// deadline of one statics request, s
        pub statics_timeout_s: f64 = 5.0, range(0.01, 600.0);
    }
}

/// Answers to a list of requests, in order, with `meanwhile` run while they are answered;
/// an error is said in words (the form `vtt_robot::wire::RemoteStatics` wraps).
pub type Ask<'a> = Box<
    dyn FnMut(&[StaticsRequest], &mut dyn FnMut()) -> Result<Vec<StaticsResponse>, String> + 'a,
>;

impl StaticsClient {
    /// Opens the client on the node's [`PORT`] input; each attempt of a call waits up to
    /// `timeout`.
    pub fn open(ctx: &NodeContext, timeout: Duration) -> Result<Self, SdkError> {
        let batch = match ctx.client(BATCH_PORT) {
            Ok(c) => Some(c),
            Err(SdkError::UnknownPort(_)) => None,
            Err(e) => return Err(e),
        };
        Ok(Self {
            client: ctx.client(PORT)?,
            batch,
            next_id: Cell::new(1),
            timeout,
            round_trips: Cell::new(0),
        })
    }

    /// [`Self::open`] with the deadline of the node's [`ClientParams`].
    pub fn from_params(ctx: &NodeContext) -> Result<Self, SdkError> {
        let p = ClientParams::from_params(&ctx.spec().params)?;
        Self::open(ctx, Duration::from_secs_f64(p.statics_timeout_s))
    }

    /// [`Self::ask_many_while`] as a closure on `ctx`, its errors prefixed `statics: `.
    pub fn asker<'a>(&'a self, ctx: &'a NodeContext) -> Ask<'a> {
        Box::new(move |reqs, meanwhile| {
            self.ask_many_while(ctx, reqs, meanwhile)
                .map_err(|e| format!("statics: {e}"))
        })
    }

    fn take_ids(&self, n: usize) -> u64 {
        let first = self.next_id.get();
        self.next_id.set(first + n as u64);
        first
    }

    /// Requests sent and answered so far (a batch counts once).
    pub fn round_trips(&self) -> u64 {
        self.round_trips.get()
    }

    /// Answers to `reqs`, in order: in batches of up to [`STATICS_BATCH_CAPACITY`] when the
    /// node declares [`BATCH_PORT`], else one by one. Each request gets the next id; an
    /// answer to another request, or a batch answered short, is an error.
    pub fn ask_many(
        &self,
        ctx: &NodeContext,
        reqs: &[StaticsRequest],
    ) -> Result<Vec<StaticsResponse>, SdkError> {
        self.ask_many_while(ctx, reqs, &mut || {})
    }

    /// [`Self::ask_many`], with the batches sent before `meanwhile` runs and their answers
    /// awaited after it (up to [`crate::rpc::MAX_ACTIVE_REQUESTS`] batches in flight), so
    /// that the caller's own work overlaps the server's.
    pub fn ask_many_while(
        &self,
        ctx: &NodeContext,
        reqs: &[StaticsRequest],
        meanwhile: &mut dyn FnMut(),
    ) -> Result<Vec<StaticsResponse>, SdkError> {
        let Some(batch) = self.batch.as_ref().filter(|_| reqs.len() > 1) else {
            meanwhile();
            return reqs.iter().map(|r| self.ask(ctx, *r)).collect();
        };
        let first = self.take_ids(reqs.len());
        let batches: Vec<StaticsBatchRequest> = reqs
            .chunks(STATICS_BATCH_CAPACITY)
            .enumerate()
            .map(|(k, chunk)| numbered(chunk, first + (k * STATICS_BATCH_CAPACITY) as u64))
            .collect();
        let answers = batch.call_many(ctx, &batches, self.timeout, meanwhile)?;
        self.round_trips
            .set(self.round_trips() + answers.len() as u64);
        let mut out = Vec::with_capacity(reqs.len());
        for (b, a) in batches.iter().zip(&answers) {
            out.extend_from_slice(checked(b, a)?);
        }
        Ok(out)
    }

    /// Sends `req` under the next request id and returns its answer; an answer to another
    /// request is an error.
    pub fn ask(
        &self,
        ctx: &NodeContext,
        mut req: StaticsRequest,
    ) -> Result<StaticsResponse, SdkError> {
        let id = self.take_ids(1);
        req.request_id = id;
        let resp = self.client.call(ctx, &req, self.timeout)?;
        self.round_trips.set(self.round_trips() + 1);
        if resp.request_id != id {
            return Err(SdkError::BadMessage {
                port: PORT.into(),
                reason: format!(
                    "response for request {} arrived for request {id}",
                    resp.request_id
                ),
            });
        }
        Ok(resp)
    }
}

/// `chunk` as a batch whose items are numbered from `first` (the batch id).
fn numbered(chunk: &[StaticsRequest], first: u64) -> StaticsBatchRequest {
    let mut batch = StaticsBatchRequest {
        schema_version: SCHEMA_VERSION,
        count: chunk.len() as u32,
        batch_id: first,
        ..Default::default()
    };
    for (i, (slot, r)) in batch.items.iter_mut().zip(chunk).enumerate() {
        *slot = *r;
        slot.request_id = first + i as u64;
    }
    batch
}

/// The answers of `resp` when it answers batch `b` item for item.
fn checked<'a>(
    b: &StaticsBatchRequest,
    resp: &'a StaticsBatchResponse,
) -> Result<&'a [StaticsResponse], SdkError> {
    let bad = |reason: String| SdkError::BadMessage {
        port: BATCH_PORT.into(),
        reason,
    };
    if resp.batch_id != b.batch_id || resp.count != b.count {
        return Err(bad(format!(
            "batch {} of {} questions answered as batch {} of {}",
            b.batch_id, b.count, resp.batch_id, resp.count
        )));
    }
    let answers = &resp.items[..b.count as usize];
    for (a, q) in answers.iter().zip(&b.items) {
        if a.request_id != q.request_id {
            return Err(bad(format!(
                "request {} of batch {} answered as request {}",
                q.request_id, b.batch_id, a.request_id
            )));
        }
    }
    Ok(answers)
}
