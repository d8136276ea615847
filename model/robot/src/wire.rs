//! The robot model on the wire: statics requests built from poses, answers read back as
//! [`ForceState`], and [`RemoteStatics`], the statics service as a [`StaticsOracle`].

use glam::DVec3;
use vtt_schemas::{
    Pose, StaticsReason, StaticsRequest, StaticsResponse, StaticsStatus, MAX_MEMBERS, MAX_NODES,
    SCHEMA_VERSION,
};

use crate::constraints::{ForceState, StaticsOracle, StaticsQuery};

/// Builds request `id` for `pose` standing on `ground` with the terrain normals under them
/// (friction coefficient `mu`). The SDK's statics client numbers requests itself and
/// overwrites `id`.
pub fn request(
    id: u64,
    pose: &[DVec3],
    ground: &[usize],
    normals: &[DVec3],
    mu: f64,
) -> StaticsRequest {
    let mut r = StaticsRequest {
        schema_version: SCHEMA_VERSION,
        request_id: id,
        mu,
        pose: wire_pose(pose),
        ..Default::default()
    };
    for (g, n) in ground.iter().zip(normals) {
        if *g < MAX_NODES {
            r.ground_mask |= 1 << g;
            r.normals[*g] = n.to_array();
        }
    }
    r
}

/// What the force constraints need of a response for a truss of `members` members (the wire's
/// slots past them are not forces); an invalid-request answer is an error.
pub fn force_state(r: &StaticsResponse, members: usize) -> Result<ForceState, String> {
    let status =
        StaticsStatus::from_u32(r.status).ok_or_else(|| format!("unknown status {}", r.status))?;
    if status == StaticsStatus::InvalidRequest {
        return Err(format!("request refused: {}", r.text()));
    }
    let solved = !matches!(
        StaticsReason::from_u32(r.reason),
        Some(StaticsReason::Friction) | Some(StaticsReason::Solver)
    );
    Ok(ForceState {
        member_forces: solved.then(|| r.member_forces[..members.min(MAX_MEMBERS)].to_vec()),
        max_friction_ratio: r.max_friction_ratio,
    })
}

/// The wire form of node positions (metres, world frame); nodes beyond [`MAX_NODES`] are
/// left out.
pub fn wire_pose(nodes: &[DVec3]) -> Pose {
    let mut pose = Pose::default();
    for (slot, p) in pose.nodes.iter_mut().zip(nodes) {
        *slot = p.to_array();
    }
    pose
}

/// Node positions of a wire pose.
pub fn pose_nodes(p: &Pose, n: usize) -> Vec<DVec3> {
    p.nodes[..n.min(MAX_NODES)]
        .iter()
        .map(|&q| DVec3::from_array(q))
        .collect()
}

/// The statics service as an oracle: `ask(requests, meanwhile)` sends requests, runs
/// `meanwhile` while they are answered, and returns their answers in order (or why there
/// are none); the planners and MPT wrap their SDK client in it
/// (`StaticsClient::ask_many_while`, which batches and pipelines).
pub struct RemoteStatics<F> {
    mu: f64,
    members: usize,
    ask: F,
}

impl<F: FnMut(&[StaticsRequest], &mut dyn FnMut()) -> Result<Vec<StaticsResponse>, String>>
    RemoteStatics<F>
{
    /// An oracle for a truss of `members` members, with friction coefficient `mu` by
    /// default.
    pub fn new(mu: f64, members: usize, ask: F) -> Self {
        Self { mu, members, ask }
    }
}

impl<F: FnMut(&[StaticsRequest], &mut dyn FnMut()) -> Result<Vec<StaticsResponse>, String>>
    StaticsOracle for RemoteStatics<F>
{
    fn mu(&self) -> f64 {
        self.mu
    }

    fn forces_with_mu(
        &mut self,
        pose: &[DVec3],
        ground: &[usize],
        normals: &[DVec3],
        mu: f64,
    ) -> Result<ForceState, String> {
        let r = (self.ask)(&[request(0, pose, ground, normals, mu)], &mut || {})?;
        let first = r.first().ok_or("no answer to a statics request")?;
        force_state(first, self.members)
    }

    fn forces_many(&mut self, queries: &[StaticsQuery]) -> Result<Vec<ForceState>, String> {
        self.forces_many_while(queries, &mut || {})
    }

    fn forces_many_while(
        &mut self,
        queries: &[StaticsQuery],
        meanwhile: &mut dyn FnMut(),
    ) -> Result<Vec<ForceState>, String> {
        let reqs: Vec<StaticsRequest> = queries
            .iter()
            .map(|q| request(0, &q.pose, &q.ground, &q.normals, q.mu))
            .collect();
        let answers = (self.ask)(&reqs, meanwhile)?;
        if answers.len() != reqs.len() {
            return Err(format!(
                "{} statics answers to {} questions",
                answers.len(),
                reqs.len()
            ));
        }
        (answers.iter())
            .map(|a| force_state(a, self.members))
            .collect()
    }
}
