//! The planner process shared by `planner-prt` and `planner-astar`: receive the terrain, plan
//! with the statics plugin as the statics oracle, publish every polygon as it is added on
//! `tree` and the sequence S on `sequence`, and write `sequence.json`. Then it stays in the
//! loop: each [`StepRefusal`] MPT sends on `refusal` is recorded in the search
//! ([`Expander::refuse`]), which goes on from the tree it has to the next sequence version,
//! until the launcher stops the node.

use std::time::Duration;

use glam::DVec2;
use vtt_ground::TerrainQuery;
use vtt_node::mesh::MeshInputs;
use vtt_node::statics::{self, StaticsClient};
use vtt_node::topics;
use vtt_node::{Lifetime, NodeContext, PluginDescriptor};
use vtt_robot::constraints::StaticsOracle;
use vtt_robot::wire::RemoteStatics;
use vtt_robot::{ConstraintsConfig, PlanConfig, Robot, RobotConfig};
use vtt_schemas::{StepRefusal, SupportPolygon, NO_ID, SCHEMA_VERSION};

use crate::expand::{Adapt, Expander};
use crate::registry::{self, Planner, Problem, SearchParams};
use crate::session::{origin_after, Ground, Next, Origin, Shared};
use crate::{Polygon, Validity};

vtt_node::params! {
    /// The params of the planner process itself, the same for every planner.
    pub struct NodeParams {
        /// polygons with centroids closer than this to one in the tree are not added, m
        pub duplicate_radius: f64 = 0.25, range(0.001, 2.0);
        /// largest friction ratio |f|/(mu N) a polygon's nominal pose may use; the rest is kept for the rolling step into it
        pub friction_limit: f64 = crate::DEFAULT_FRICTION_LIMIT, range(0.05, 1.0);
        /// polygons adapt to the ground: FootGen tries other reaches, FindPose moves the free nodes off violated margins, start and goal polygons are searched; false keeps the paper's L_nom-only behaviour
        pub adaptive: bool = true;
        /// spacing of the FootGen reaches tried besides L_nom, m
        pub reach_step: f64 = crate::expand::DEFAULT_REACH_STEP, range(0.01, 2.0);
        /// reaches tried on each side of L_nom (L_nom -/+ k reach_step, inside [l_min, l_max])
        pub reach_count: u32 = crate::expand::DEFAULT_REACH_COUNT, range(0, 10);
    }
}

impl NodeParams {
    /// How polygons adapt, with the graph's robot and limits.
    pub fn adapt(&self, robot: &Robot, cons: &ConstraintsConfig) -> Adapt {
        let (l_nom, l_min, l_max) = (robot.config.l_nom, cons.l_min, cons.l_max);
        Adapt::new(
            self.adaptive,
            l_nom,
            self.reach_step,
            self.reach_count,
            l_min,
            l_max,
        )
    }

    /// The search state these params give on `terrain`, asking `statics` whether poses stand.
    pub fn expander<'a>(
        &self,
        robot: &'a Robot,
        cons: &'a ConstraintsConfig,
        terrain: &'a TerrainQuery,
        statics: &'a mut dyn StaticsOracle,
    ) -> Expander<'a> {
        let validity = Validity {
            robot,
            cons,
            terrain,
            friction_limit: self.friction_limit,
        };
        Expander::new(
            validity,
            statics,
            self.duplicate_radius,
            self.adapt(robot, cons),
        )
    }
}

/// Descriptor of planner `p`: its own params and the ones every planner shares.
pub fn descriptor(p: &dyn Planner) -> PluginDescriptor {
    let mut params = p.params();
    params.extend(SearchParams::decls());
    params.extend(NodeParams::decls());
    params.extend(statics::ClientParams::decls());
    params.extend(vtt_node::mesh::MeshParams::decls());
    PluginDescriptor {
        name: p.name().into(),
        kind: "planner".into(),
        summary: p.summary().into(),
        lifetime: Lifetime::Task,
        inputs: vtt_node::mesh::ports()
            .into_iter()
            .chain(statics::ports())
            .chain([topics::REFUSAL.decl(), topics::STATE.decl().optional()])
            .collect(),
        outputs: vec![topics::TREE.decl(), topics::SEQUENCE.decl()],
        params,
    }
}

pub use vtt_node::Params;

/// Where a polygon of S stands in it: index, length of S, tree size, planner seconds and
/// the sequence version.
pub type InSequence = (usize, usize, usize, f64, u32);

/// The wire form of a polygon; `sequence` for the polygons of S. A planner that sends it
/// replans on refusal (`replans` 1).
pub fn to_wire(p: &Polygon, sequence: Option<InSequence>) -> SupportPolygon {
    let pose = vtt_robot::wire::wire_pose(&p.pose);
    SupportPolygon {
        schema_version: SCHEMA_VERSION,
        id: p.id,
        parent_id: p.parent.unwrap_or(NO_ID),
        in_sequence: sequence.is_some() as u32,
        sequence_index: sequence.map_or(0, |s| s.0 as u32),
        sequence_len: sequence.map_or(0, |s| s.1 as u32),
        feet: p.feet.map(|f| f.to_array()),
        node_ids: p.nodes.map(|n| n as u32),
        tree_size: sequence.map_or(0, |s| s.2 as u32),
        planner_s: sequence.map_or(0.0, |s| s.3),
        pose,
        sequence_version: sequence.map_or(0, |s| s.4),
        replans: 1,
        terrain_version: 0,
        online: 0,
        stance_index: 0,
        reserved: 0,
    }
}

/// The process body. Every port is opened first, so that connections are made while the
/// terrain is being built.
pub fn run(ctx: &mut NodeContext, planner: &dyn Planner) -> Result<(), Box<dyn std::error::Error>> {
    let cons: ConstraintsConfig = ctx.section("constraints")?;
    let mesh_in = MeshInputs::open(ctx)?;
    let tree_out = ctx.open_output(&topics::TREE)?;
    let seq_out = ctx.open_output(&topics::SEQUENCE)?;
    let refusal_in = ctx.open_input(&topics::REFUSAL)?;
    let state_in = ctx.open_optional_input(&topics::STATE)?;
    let node = NodeParams::from_params(&ctx.spec().params)?;
    let client = StaticsClient::from_params(ctx)?;
    let robot = Robot::new(&ctx.section::<RobotConfig>("robot")?)?;
    // A truss that cannot roll on any ground is refused before the search (MPT says the same).
    if let Some(why) = vtt_robot::rolls::refusal(&robot, &cons) {
        return Err(format!("{}: {why}", ctx.spec().plugin).into());
    }
    let plan_cfg: PlanConfig = ctx.section("plan")?;
    let terrain_cfg: vtt_schemas::config::TerrainConfig = ctx.section("terrain")?;
    let mesh = mesh_in.receive(ctx, Duration::from_secs(30))?;
    let tiles = mesh_in.tile_cache();
    let mut ground: Ground = (
        mesh.version(),
        mesh.into_built(|w| TerrainQuery::from_slices(w, tiles))?,
    );
    let ctx_ref: &NodeContext = ctx;
    let mut oracle =
        RemoteStatics::new(cons.mu, robot.topology.members.len(), client.asker(ctx_ref));
    let round_trips = || client.round_trips();
    let mut shared = Shared {
        ctx: ctx_ref,
        planner,
        node: &node,
        robot: &robot,
        cons: &cons,
        problem: Problem {
            start: DVec2::from_array(plan_cfg.start),
            goal: DVec2::from_array(plan_cfg.goal),
            seed: plan_cfg.seed,
        },
        tree_out: &tree_out,
        seq_out: &seq_out,
        refusal_in: &refusal_in,
        mesh_in: &mesh_in,
        state_in: state_in.as_ref(),
        refused: Vec::new(),
        early: Vec::new(),
        sent: (Vec::new(), 0),
        next_id: 0,
        seconds: 0.0,
        round_trips: &round_trips,
    };
    let mut origin = Origin::default();
    loop {
        let next = shared.session(&ground, &origin, &mut oracle)?;
        let change = match &next {
            Next::Changed(c) => Some((c.0 .0, change_time(&terrain_cfg, c.0 .0, c.1.t))),
            Next::KeptRefused(_) => origin.change,
        };
        origin = origin_after(&next, &shared.sent.0, change);
        if let Next::Changed(c) = next {
            let (g, state) = *c;
            ctx_ref.info(&format!(
                "{}: terrain version {} (the change at t = {:.2} s) came with the robot at t = {:.2} s; it will stand on polygon {} of S",
                planner.name(),
                g.0,
                change.map_or(state.t, |c| c.1),
                state.t,
                state.hold_index
            ));
            ground = g;
        }
    }
}

/// The robot time of the change that made terrain version `version` (`[[terrain.change]]`
/// k is version k + 2 when no file is watched), else `seen`: when the robot learnt of it.
fn change_time(cfg: &vtt_schemas::config::TerrainConfig, version: u32, seen: f64) -> f64 {
    let k = (version as usize).checked_sub(2).filter(|_| !cfg.watch);
    k.and_then(|k| cfg.change.get(k)).map_or(seen, |c| c.at_s)
}

/// `sequence.json` of sequence `version` (wire ids); `counts`: tree size, iterations,
/// statics calls and the messages to the statics server.
pub fn write_sequence(
    ctx: &NodeContext,
    seq: &[Polygon],
    (tree, iterations, statics_calls, round_trips): (usize, u64, u64, u64),
    seconds: f64,
    refused: &[StepRefusal],
    version: u32,
) -> std::io::Result<()> {
    let sequence: Vec<serde_json::Value> = seq
        .iter()
        .map(|p| {
            serde_json::json!({
                "id": p.id,
                "feet": p.feet.map(|f| f.to_array()),
                "ground_nodes": p.nodes,
                "pose": p.pose.iter().map(|q| q.to_array()).collect::<Vec<_>>(),
            })
        })
        .collect();
    let doc = serde_json::json!({
        "planner": ctx.spec().plugin,
        "planner_s": seconds,
        "tree_size": tree,
        "iterations": iterations,
        "statics_calls": statics_calls,
        "statics_round_trips": round_trips,
        "sequence_version": version,
        "refusals": refused.iter().map(StepRefusal::describe).collect::<Vec<_>>(),
        "sequence": sequence,
    });
    let json = serde_json::to_string_pretty(&doc).map_err(std::io::Error::other)?;
    vtt_node::files::write_atomic(&ctx.out_dir().join("sequence.json"), json.as_bytes())
}

/// The `main` of a planner binary: runs `planner` as a graph node.
pub fn serve(planner: &dyn Planner) -> std::process::ExitCode {
    vtt_node::run(descriptor(planner), |ctx| run(ctx, planner))
}

/// The `main` of a planner binary of this crate: [`serve`]s the planner of
/// [`registry::PLANNERS`] called `name` (the binary's own name).
pub fn main(name: &str) -> std::process::ExitCode {
    match registry::find(name) {
        Some(p) => serve(p),
        None => {
            eprintln!("{name}: no such planner in vtt_planner::registry::PLANNERS");
            std::process::ExitCode::FAILURE
        }
    }
}
