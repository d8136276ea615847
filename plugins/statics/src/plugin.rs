//! The statics server process (`statics-socp`, `statics-pyramid`) and the client that PRT and
//! MPT use to ask it.

use std::time::Duration;

use glam::DVec3;
use vtt_node::{Client, Lifetime, NodeContext, ParamDecl, PluginDescriptor, PortDecl, SdkError};
use vtt_robot::{ConstraintsConfig, Robot, RobotConfig};
use vtt_schemas::{wire_type_name, StaticsRequest, StaticsResponse};

use crate::{wire, Formulation, FrictionModel, StaticsSolver};

/// The request-response port of every statics plugin (an output of the server, an input of
/// its clients).
pub const PORT: &str = "statics";

fn port_doc() -> PortDecl {
    PortDecl::service(
        PORT,
        wire_type_name::<StaticsRequest>(),
        "statics requests (vtt::StaticsRequest) answered with vtt::StaticsResponse",
    )
}

/// Descriptor of `statics-socp` (pyramid = false) or `statics-pyramid`.
pub fn descriptor(pyramid: bool) -> PluginDescriptor {
    let (name, summary, params) = if pyramid {
        (
            "statics-pyramid",
            "statics (eq. 4) with the friction cone replaced by an inscribed pyramid: a QP, slightly conservative",
            vec![
                ParamDecl::int("facets", 8, 3, 64, "faces of the inscribed friction pyramid"),
                formulation_param(),
            ],
        )
    } else {
        (
            "statics-socp",
            "statics (eq. 4) as a second-order cone program with exact friction cones (Clarabel)",
            vec![formulation_param()],
        )
    };
    PluginDescriptor {
        name: name.into(),
        kind: "statics".into(),
        summary: summary.into(),
        lifetime: Lifetime::Service,
        inputs: vec![],
        outputs: vec![port_doc()],
        params,
    }
}

fn formulation_param() -> ParamDecl {
    ParamDecl::string(
        "formulation",
        "reduced",
        &["reduced", "full"],
        "unknowns of the program: one per member (reduced) or eq. 4's six per member (full); same answers",
    )
}

/// The `formulation` param of a statics plugin's parameter map.
pub fn formulation(
    params: &std::collections::BTreeMap<String, serde_json::Value>,
) -> Result<Formulation, vtt_node::SdkError> {
    Ok(
        match vtt_node::param_from::<String>(params, "formulation")?.as_str() {
            "full" => Formulation::Full,
            _ => Formulation::Reduced,
        },
    )
}

/// The declaration of the statics port on the client side (for planner descriptors).
pub fn client_port() -> PortDecl {
    port_doc()
}

/// The server process body.
pub fn run(ctx: &mut NodeContext, pyramid: bool) -> Result<(), Box<dyn std::error::Error>> {
    let robot = Robot::new(&ctx.section::<RobotConfig>("robot")?)?;
    let limits: ConstraintsConfig = ctx.section("constraints")?;
    let model = if pyramid {
        FrictionModel::Pyramid {
            facets: ctx.param::<i64>("facets")? as usize,
        }
    } else {
        FrictionModel::Cone
    };
    let solver =
        StaticsSolver::new(robot, limits, model).with_formulation(formulation(&ctx.spec().params)?);
    let server = ctx.server::<StaticsRequest, StaticsResponse>(PORT)?;
    ctx.ready();
    let mut served = 0u64;
    server.serve(ctx, |req| {
        served += 1;
        wire::answer(&solver, req)
    })?;
    ctx.info(&format!("statics: served {served} requests"));
    Ok(())
}

/// A statics client: numbered requests, answers checked against their request.
pub struct StaticsClient {
    client: Client<StaticsRequest, StaticsResponse>,
    next_id: u64,
    mu: f64,
    timeout: Duration,
}

impl StaticsClient {
    /// Opens the client on the node's `statics` input.
    pub fn open(ctx: &NodeContext, mu: f64, timeout: Duration) -> Result<Self, SdkError> {
        Ok(Self {
            client: ctx.client(PORT)?,
            next_id: 1,
            mu,
            timeout,
        })
    }

    /// Asks whether `pose` stands on `ground` (with terrain `normals` under them).
    pub fn check(
        &mut self,
        ctx: &NodeContext,
        pose: &[DVec3],
        ground: &[usize],
        normals: &[DVec3],
    ) -> Result<StaticsResponse, SdkError> {
        let mu = self.mu;
        self.check_with_mu(ctx, pose, ground, normals, mu)
    }

    /// As [`Self::check`] with friction coefficient `mu`.
    pub fn check_with_mu(
        &mut self,
        ctx: &NodeContext,
        pose: &[DVec3],
        ground: &[usize],
        normals: &[DVec3],
        mu: f64,
    ) -> Result<StaticsResponse, SdkError> {
        let id = self.next_id;
        self.next_id += 1;
        let req = wire::request(id, pose, ground, normals, mu);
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

/// A [`StaticsClient`] bound to its node, usable wherever the in-process solver is.
pub struct RemoteStatics<'a> {
    /// The client.
    pub client: &'a mut StaticsClient,
    /// The node it runs in (for stop requests while waiting).
    pub ctx: &'a NodeContext,
}

impl vtt_robot::constraints::StaticsOracle for RemoteStatics<'_> {
    fn mu(&self) -> f64 {
        self.client.mu
    }

    fn forces_with_mu(
        &mut self,
        pose: &[DVec3],
        ground: &[usize],
        normals: &[DVec3],
        mu: f64,
    ) -> Result<vtt_robot::constraints::ForceState, String> {
        let r = self
            .client
            .check_with_mu(self.ctx, pose, ground, normals, mu)
            .map_err(|e| format!("statics: {e}"))?;
        wire::force_state(&r)
    }
}
