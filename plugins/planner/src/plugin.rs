//! The planner process shared by `planner-prt` and `planner-astar`: receive the terrain, plan
//! with the statics plugin as the statics oracle, publish every polygon as it is added on
//! `tree` and the sequence S on `sequence`, and write `sequence.json`. Then it stays in the
//! loop: each [`StepRefusal`] MPT sends on `refusal` is recorded in the search
//! ([`Expander::refuse`]), which goes on from the tree it has to the next sequence version,
//! until the launcher stops the node.

use std::time::Duration;

use glam::DVec2;
use vtt_ground::{TerrainMesh, TerrainQuery};
use vtt_node::mesh::MeshInputs;
use vtt_node::statics::{self, StaticsClient};
use vtt_node::topics;
use vtt_node::{Lifetime, NodeContext, PluginDescriptor};
use vtt_robot::constraints::StaticsOracle;
use vtt_robot::wire::RemoteStatics;
use vtt_robot::{ConstraintsConfig, PlanConfig, Robot, RobotConfig};
use vtt_schemas::{StepRefusal, SupportPolygon, NO_ID, SCHEMA_VERSION};

use crate::expand::{Adapt, Expander};
use crate::registry::{self, Hooks, Planner, Problem, SearchParams};
use crate::{Plan, PlanError, Polygon, Validity};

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
    PluginDescriptor {
        name: p.name().into(),
        kind: "planner".into(),
        summary: p.summary().into(),
        lifetime: Lifetime::Task,
        inputs: vtt_node::mesh::ports()
            .into_iter()
            .chain(statics::ports())
            .chain([topics::REFUSAL.decl()])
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
    let node = NodeParams::from_params(&ctx.spec().params)?;
    let client = StaticsClient::from_params(ctx)?;
    let robot = Robot::new(&ctx.section::<RobotConfig>("robot")?)?;
    // A truss that cannot roll on any ground is refused before the search (MPT says the same).
    if let Some(why) = vtt_robot::rolls::refusal(&robot, &cons) {
        return Err(format!("{}: {why}", ctx.spec().plugin).into());
    }
    let plan_cfg: PlanConfig = ctx.section("plan")?;
    let mesh = mesh_in.receive_as(ctx, Duration::from_secs(30), TerrainMesh::from_wire)?;
    let terrain = TerrainQuery::new(mesh)?;
    let ctx_ref: &NodeContext = ctx;
    let mut oracle =
        RemoteStatics::new(cons.mu, robot.topology.members.len(), client.asker(ctx_ref));
    let mut ex = node.expander(&robot, &cons, &terrain, &mut oracle);
    let problem = Problem {
        start: DVec2::from_array(plan_cfg.start),
        goal: DVec2::from_array(plan_cfg.goal),
        seed: plan_cfg.seed,
    };
    let send_error = std::cell::Cell::new(None);
    let mut on_add = |p: &Polygon| {
        if let Err(e) = tree_out.send(&to_wire(p, None)) {
            let first = send_error.take().unwrap_or(e);
            send_error.set(Some(first));
        }
    };
    let stop = || ctx_ref.stop_requested();
    let mut hooks = Hooks {
        on_add: &mut on_add,
        stop: &stop,
    };
    let name = &ctx_ref.spec().plugin;
    let mut t = std::time::Instant::now();
    let params = &ctx_ref.spec().params;
    let mut search = planner
        .search(&mut ex, &problem, params, &mut hooks)
        .map_err(|e| failure(name, &[], e))?;
    let mut refused: Vec<StepRefusal> = Vec::new();
    let mut early = Vec::new();
    // Seconds of search, the waits for MPT left out.
    let mut seconds = 0.0;
    loop {
        let result = search.next(&mut ex, &mut hooks);
        seconds += t.elapsed().as_secs_f64();
        if let Some(e) = send_error.take() {
            return Err(e.into());
        }
        let plan = result.map_err(|e| failure(name, &refused, e))?;
        let version = refused.len() as u32 + 1;
        ctx_ref.set_count("replans", refused.len() as u64);
        publish(ctx_ref, &seq_out, &plan, (version, seconds), &refused)?;
        write_sequence(ctx_ref, &plan, seconds, client.round_trips(), &refused)?;
        let r = next_refusal(ctx_ref, &refusal_in, version, &mut early)?;
        t = std::time::Instant::now();
        let step = refused_step(&plan, &r).map_err(|e| failure(name, &refused, e))?;
        (ex.refuse(search.tree(), &plan.sequence, step)).map_err(|e| failure(name, &refused, e))?;
        refused.push(r);
    }
}

/// Why the planner ends: the search's error, after the refusals that led to it.
fn failure(name: &str, refused: &[StepRefusal], e: PlanError) -> Box<dyn std::error::Error> {
    match e {
        PlanError::Stopped => vtt_node::SdkError::StopRequested.into(),
        e if refused.is_empty() => format!("{name}: {e}").into(),
        e => {
            let list = vtt_schemas::describe_refusals(refused);
            format!("{list}; the planner found no other sequence: {e}").into()
        }
    }
}

/// Sends `plan`'s sequence as version `version` (`seconds` of search) and logs it.
fn publish(
    ctx: &NodeContext,
    out: &vtt_node::Output<SupportPolygon>,
    plan: &Plan,
    (version, seconds): (u32, f64),
    refused: &[StepRefusal],
) -> Result<(), vtt_node::SdkError> {
    let seq = plan.sequence_polygons();
    for (i, p) in seq.iter().enumerate() {
        out.send(&to_wire(
            p,
            Some((i, seq.len(), plan.tree.len(), seconds, version)),
        ))?;
    }
    ctx.info(&format!(
        "{}: sequence {version} of {} polygons ({} refusals before it), tree of {}, {} iterations, {} statics calls, {seconds:.3} s",
        ctx.spec().plugin,
        seq.len(),
        refused.len(),
        plan.tree.len(),
        plan.iterations,
        plan.statics_calls
    ));
    Ok(())
}

/// Reports the node done, then waits for MPT's refusal of sequence `version`, keeping in
/// `early` the ones of later versions that came first (a replay plays them all at once: with
/// one of this version already here the node is not done); `Err` on stop.
fn next_refusal(
    ctx: &NodeContext,
    input: &vtt_node::Input<StepRefusal>,
    version: u32,
    early: &mut Vec<StepRefusal>,
) -> Result<StepRefusal, vtt_node::SdkError> {
    // Done unless a refusal of this version is already here (a replay plays them early).
    while let Some(r) = input.try_recv()? {
        early.push(r);
    }
    if !early.iter().any(|r| r.sequence_version == version) {
        ctx.report_done();
    }
    let mut found = None;
    ctx.events(&[input], None, |event| {
        if event == vtt_node::Event::Stop {
            return Err(vtt_node::SdkError::StopRequested);
        }
        while let Some(r) = input.try_recv()? {
            early.push(r);
        }
        early.retain(|r| r.sequence_version >= version);
        found = (early.iter().position(|r| r.sequence_version == version)).map(|k| early.remove(k));
        Ok(if found.is_some() {
            vtt_node::Flow::Break
        } else {
            vtt_node::Flow::Continue
        })
    })?;
    found.ok_or(vtt_node::SdkError::StopRequested)
}

/// The step of `plan`'s sequence that `r` refuses, when `r` names it by its polygons as they
/// are in the sequence.
fn refused_step(plan: &Plan, r: &StepRefusal) -> Result<usize, PlanError> {
    let k = r.step as usize;
    let s = &plan.sequence;
    if s.get(k) == Some(&r.from_id) && s.get(k + 1) == Some(&r.to_id) {
        return Ok(k);
    }
    Err(PlanError::Refusal(format!(
        "MPT refused step {k} ({} -> {}), which is not a step of sequence {}",
        r.from_id, r.to_id, r.sequence_version
    )))
}

/// `sequence.json`; `round_trips`: messages to the statics server.
fn write_sequence(
    ctx: &NodeContext,
    plan: &Plan,
    seconds: f64,
    round_trips: u64,
    refused: &[StepRefusal],
) -> std::io::Result<()> {
    let sequence: Vec<serde_json::Value> = plan
        .sequence_polygons()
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
        "tree_size": plan.tree.len(),
        "iterations": plan.iterations,
        "statics_calls": plan.statics_calls,
        "statics_round_trips": round_trips,
        "sequence_version": refused.len() + 1,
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
