//! The client side of the statics service, for any node that asks whether a pose stands:
//! the port every statics plugin serves and a client that numbers its requests and checks
//! that each answer is for the question asked.

use std::time::Duration;

use vtt_schemas::{wire_type_name, StaticsRequest, StaticsResponse};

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

/// A statics client: numbered requests, answers checked against their request.
pub struct StaticsClient {
    client: Client<StaticsRequest, StaticsResponse>,
    next_id: u64,
    timeout: Duration,
}

impl StaticsClient {
    /// Opens the client on the node's [`PORT`] input; each attempt of a call waits up to
    /// `timeout`.
    pub fn open(ctx: &NodeContext, timeout: Duration) -> Result<Self, SdkError> {
        Ok(Self {
            client: ctx.client(PORT)?,
            next_id: 1,
            timeout,
        })
    }

    /// Sends `req` under the next request id and returns its answer; an answer to another
    /// request is an error.
    pub fn ask(
        &mut self,
        ctx: &NodeContext,
        mut req: StaticsRequest,
    ) -> Result<StaticsResponse, SdkError> {
        let id = self.next_id;
        self.next_id += 1;
        req.request_id = id;
        let resp = self.client.call(ctx, &req, self.timeout)?;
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
