//! The `mpt-primitive` process: generate the primitive, receive the terrain and the sequence
//! S, run Algorithm 2 with the statics plugin, publish the trajectory step by step and write
//! `plan.json` and `lengths.csv`.

use std::time::{Duration, Instant};

use glam::DVec3;
use vtt_ground::{TerrainMesh, TerrainQuery};
use vtt_node::mesh::MeshInputs;
use vtt_node::statics::{self, StaticsClient};
use vtt_node::topics;
use vtt_node::{Event, Flow, Input, Lifetime, NodeContext, PluginDescriptor, SdkError};
use vtt_robot::polygon::Polygon;
use vtt_robot::wire::RemoteStatics;
use vtt_robot::{ConstraintsConfig, PlanConfig, Robot, RobotConfig};
use vtt_schemas::{Pose, SupportPolygon, TrajectoryFrame, SCHEMA_VERSION};

use crate::mpt::{run as mpt, Checker, MptParams, TrajFrame};
use crate::plan_file::{PlanFile, PlanSource};
use crate::{Primitive, PrimitiveParams};
use vtt_schemas::config::TerrainConfig;

vtt_node::params! {
    /// The params of `mpt-primitive`; defaults are the algorithm's ([`PrimitiveParams`],
    /// [`MptParams`]).
    pub struct NodeParams {
        /// primitive integration step, s
        pub dt: f64 = PrimitiveParams::default().dt, range(0.001, 10.0);
        /// centre of mass speed (moving, transient), m/s
        pub com_speed: f64 = PrimitiveParams::default().com_speed, range(0.001, 10.0);
        /// largest node speed (landing, returning), m/s
        pub node_speed: f64 = PrimitiveParams::default().node_speed, range(0.001, 10.0);
        /// gain of the length-restoring term of eq. (5), 1/s
        pub shape_gain: f64 = PrimitiveParams::default().shape_gain, range(0.0, 100.0);
        /// distance beyond the stability margin at which phases end, m
        pub margin_buffer: f64 = PrimitiveParams::default().margin_buffer, range(0.0, 1.0);
        /// revisions allowed per step
        pub max_revisions: usize = MptParams::default().max_revisions, range(0, 100_000);
        /// gradient steps per revised frame
        pub max_revision_iterations: usize = MptParams::default().max_revision_iterations, range(1, 100_000);
        /// length of one eq. (10) step, m
        pub revision_step: f64 = MptParams::default().revision_step, range(1e-6, 1.0);
        /// deadline of one statics request, s
        pub statics_timeout_s: f64 = 5.0, range(0.01, 600.0);
    }
}

impl NodeParams {
    /// The primitive's params.
    pub fn primitive(&self) -> PrimitiveParams {
        PrimitiveParams {
            dt: self.dt,
            com_speed: self.com_speed,
            node_speed: self.node_speed,
            shape_gain: self.shape_gain,
            margin_buffer: self.margin_buffer,
            ..PrimitiveParams::default()
        }
    }

    /// The revision's params.
    pub fn mpt(&self) -> MptParams {
        MptParams {
            max_revisions: self.max_revisions,
            max_revision_iterations: self.max_revision_iterations,
            revision_step: self.revision_step,
            ..MptParams::default()
        }
    }
}

/// Descriptor of `mpt-primitive`.
pub fn descriptor() -> PluginDescriptor {
    PluginDescriptor {
        name: "mpt-primitive".into(),
        kind: "mpt".into(),
        summary: "motion primitive transformation along the polygon sequence (paper Algorithm 2, eqs. 5, 8-10)".into(),
        lifetime: Lifetime::Task,
        inputs: [topics::SEQUENCE.decl()]
            .into_iter()
            .chain(vtt_node::mesh::ports())
            .chain(statics::ports())
            .collect(),
        outputs: vec![topics::TRAJECTORY.decl()],
        params: NodeParams::decls(),
    }
}

fn bad(reason: String) -> SdkError {
    SdkError::BadMessage {
        port: "sequence".into(),
        reason,
    }
}

/// Decodes one sequence polygon for a robot of `n` nodes, refusing malformed messages.
pub fn from_wire(m: &SupportPolygon, n: usize) -> Result<Polygon, SdkError> {
    if let Some(why) = m.problem(n) {
        return Err(bad(why));
    }
    Ok(Polygon {
        id: m.id,
        parent: (m.parent_id != vtt_schemas::NO_ID).then_some(m.parent_id),
        feet: m.feet.map(DVec3::from_array),
        nodes: m.node_ids.map(|i| i as usize),
        parent_edge: None,
        pose: m.pose.nodes[..n]
            .iter()
            .map(|&p| DVec3::from_array(p))
            .collect(),
    })
}

/// Waits for the whole sequence S; returns it with the planner's tree size and seconds.
fn receive_sequence(
    ctx: &NodeContext,
    input: &Input<SupportPolygon>,
    n: usize,
) -> Result<(Vec<Polygon>, usize, f64), SdkError> {
    let mut got: Vec<Option<Polygon>> = Vec::new();
    let mut meta = (0, 0.0);
    ctx.events(&[input], None, |event| {
        if event == Event::Stop {
            return Err(SdkError::StopRequested);
        }
        while let Some(m) = input.try_recv()? {
            if m.in_sequence != 1 || m.sequence_len == 0 || m.sequence_index >= m.sequence_len {
                return Err(bad(format!(
                    "polygon {} is not a valid sequence entry",
                    m.id
                )));
            }
            let len = m.sequence_len as usize;
            if got.is_empty() {
                got = vec![None; len];
            } else if got.len() != len {
                return Err(bad(format!(
                    "sequence length changed from {} to {len}",
                    got.len()
                )));
            }
            meta = (m.tree_size as usize, m.planner_s);
            got[m.sequence_index as usize] = Some(from_wire(&m, n)?);
        }
        let complete = !got.is_empty() && got.iter().all(Option::is_some);
        Ok(if complete {
            Flow::Break
        } else {
            Flow::Continue
        })
    })?;
    Ok((got.into_iter().flatten().collect(), meta.0, meta.1))
}

/// The wire form of a trajectory frame; `last` marks the final frame of the trajectory.
pub fn wire_frame(f: &TrajFrame, last: bool) -> TrajectoryFrame {
    let mut pose = Pose::default();
    for (i, p) in f.nodes.iter().take(pose.nodes.len()).enumerate() {
        pose.nodes[i] = p.to_array();
    }
    let mut out = TrajectoryFrame {
        schema_version: SCHEMA_VERSION,
        step: f.step as u32,
        phase: f.phase as u32,
        ground_mask: f.ground.iter().fold(0, |m, g| m | (1 << g)),
        t: f.t,
        pose,
        last: last as u32,
        max_friction_ratio: f.max_friction_ratio,
        ..Default::default()
    };
    for (d, s) in out.lengths.iter_mut().zip(&f.lengths) {
        *d = *s;
    }
    for (d, s) in out.member_forces.iter_mut().zip(&f.member_forces) {
        *d = *s;
    }
    out
}

/// The process body. Every port is opened first, so that connections are made while the
/// terrain and the sequence are being made.
pub fn run(ctx: &mut NodeContext) -> Result<(), Box<dyn std::error::Error>> {
    let cons: ConstraintsConfig = ctx.section("constraints")?;
    let mesh_in = MeshInputs::open(ctx)?;
    let seq_in = ctx.open_input(&topics::SEQUENCE)?;
    let traj_out = ctx.open_output(&topics::TRAJECTORY)?;
    let node = NodeParams::from_params(&ctx.spec().params)?;
    let timeout = Duration::from_secs_f64(node.statics_timeout_s);
    let mut client = StaticsClient::open(ctx, timeout)?;
    let robot = Robot::new(&ctx.section::<RobotConfig>("robot")?)?;
    let plan_cfg: PlanConfig = ctx.section("plan")?;
    let (pp, params) = (node.primitive(), node.mpt());
    let prim = Primitive::generate(&robot, &cons, &pp)?;
    let terrain = TerrainQuery::new(TerrainMesh::receive(
        &mesh_in,
        ctx,
        Duration::from_secs(30),
    )?)?;
    let (seq, tree_size, prt_s) = receive_sequence(ctx, &seq_in, robot.n())?;
    let ctx_ref: &NodeContext = ctx;
    let mut oracle = RemoteStatics::new(cons.mu, |reqs: &[_], meanwhile: &mut dyn FnMut()| {
        client
            .ask_many_while(ctx_ref, reqs, meanwhile)
            .map_err(|e| format!("statics: {e}"))
    });
    let mut checker = Checker {
        robot: &robot,
        cons: &cons,
        terrain: &terrain,
        statics: &mut oracle,
        statics_calls: 0,
    };
    let clock = Instant::now();
    let mut send_err = None;
    let steps = seq.len().saturating_sub(1);
    let mut on_step = |frames: &[TrajFrame]| {
        for f in frames {
            let last = f.step + 1 == steps && std::ptr::eq(f, frames.last().expect("non-empty"));
            if let Err(e) = traj_out.send(&wire_frame(f, last)) {
                send_err.get_or_insert(e);
            }
        }
    };
    let stop = || ctx_ref.stop_requested();
    let result = match mpt(&mut checker, &prim, &seq, &params, &mut on_step, &stop) {
        Ok(r) => r,
        Err(crate::mpt::MptError::Stopped) => return Err(SdkError::StopRequested.into()),
        Err(e) => return Err(format!("mpt-primitive: {e}").into()),
    };
    let mpt_s = clock.elapsed().as_secs_f64();
    if let Some(e) = send_err {
        return Err(e.into());
    }
    let mut plan = PlanFile::assemble(
        &robot,
        &cons,
        (plan_cfg.start, plan_cfg.goal),
        &seq,
        &result,
        (prt_s, mpt_s, tree_size),
    );
    plan.stats.statics_round_trips = client.round_trips();
    let terrain_cfg: TerrainConfig = ctx_ref.section("terrain")?;
    let graph_dir = std::path::Path::new(&ctx_ref.spec().graph_dir);
    plan.source = Some(PlanSource::of(&terrain_cfg, graph_dir)?);
    plan.write(&ctx_ref.out_dir())?;
    ctx_ref.info(&format!(
        "mpt-primitive: {steps} steps, {} frames, {} revisions, {} statics calls in {} round trips, {mpt_s:.3} s",
        result.frames.len(),
        result.revisions,
        result.statics_calls,
        plan.stats.statics_round_trips
    ));
    Ok(())
}
