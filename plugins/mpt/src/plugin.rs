//! The `mpt-primitive` process: generate the primitive, receive the terrain and the sequence
//! S, run Algorithm 2 with the statics plugin, publish the trajectory step by step and write
//! `plan.json` and `lengths.csv`. A step it cannot make goes back to the planner as a
//! [`StepRefusal`] on `refusal`; the steps made stay, and MPT goes on from the last accepted
//! polygon along the planner's next sequence version (up to `max_replans` times).

use std::time::{Duration, Instant};

use glam::DVec3;
use vtt_ground::TerrainQuery;
use vtt_node::mesh::MeshInputs;
use vtt_node::statics::{self, StaticsClient};
use vtt_node::topics;
use vtt_node::{Event, Flow, Input, Lifetime, NodeContext, Output, PluginDescriptor, SdkError};
use vtt_robot::polygon::Polygon;
use vtt_robot::wire::RemoteStatics;
use vtt_robot::{ConstraintsConfig, PlanConfig, Robot, RobotConfig};
use vtt_schemas::{
    StepRefusal, SupportPolygon, TrajectoryFrame, REFUSAL_KINDS, REFUSAL_KIND_NAMES, SCHEMA_VERSION,
};

use crate::mpt::{Checker, MptError, MptParams, MptResult, TrajFrame, Trajectory};
use crate::plan_file::{PlanFile, PlanRefusal, PlanSource};
use crate::{PrimitiveParams, Primitives};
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
        /// refused steps answered by a new sequence before MPT gives up
        pub max_replans: usize = 20, range(0, 100_000);
        /// revisions allowed per roll class's primitive on flat ground before the first step (0: none)
        pub flat_revisions: usize = 100, range(0, 100_000);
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

    /// The params of the revision of each class's primitive on flat ground, `None` when
    /// `flat_revisions` is 0.
    pub fn flat(&self) -> Option<MptParams> {
        (self.flat_revisions > 0).then(|| MptParams {
            max_revisions: self.flat_revisions,
            ..self.mpt()
        })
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
        outputs: vec![topics::TRAJECTORY.decl(), topics::REFUSAL.decl()],
        params: [
            NodeParams::decls(),
            statics::ClientParams::decls(),
            vtt_node::mesh::MeshParams::decls(),
        ]
        .concat(),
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

/// A whole sequence S as the planner sent it.
#[derive(Debug, Clone, PartialEq)]
pub struct Received {
    /// Its polygons, start first.
    pub polygons: Vec<Polygon>,
    /// Its version (0 from a planner that numbers none).
    pub version: u32,
    /// The planner's tree size and seconds.
    pub tree_size: usize,
    /// Planner seconds.
    pub planner_s: f64,
    /// The planner answers a refusal with a new version.
    pub replans: bool,
    /// After a terrain change: the polygon from which this version replaces the steps made
    /// (`None`: it keeps them).
    pub stance_index: Option<usize>,
    /// The terrain version the planner checked it on.
    pub terrain_version: u32,
}

/// Sequence polygons by version as they arrive: a new version may come while an older one is
/// transformed, and a replay sends them all at once.
#[derive(Debug, Default)]
pub struct Inbox {
    versions: std::collections::BTreeMap<u32, (Vec<Option<Polygon>>, SupportPolygon)>,
}

impl Inbox {
    /// Files one sequence message for a robot of `n` nodes, refusing malformed ones.
    pub fn file(&mut self, m: &SupportPolygon, n: usize) -> Result<(), SdkError> {
        if m.in_sequence != 1 || m.sequence_len == 0 || m.sequence_index >= m.sequence_len {
            return Err(bad(format!(
                "polygon {} is not a valid sequence entry",
                m.id
            )));
        }
        let len = m.sequence_len as usize;
        let (got, last) =
            (self.versions.entry(m.sequence_version)).or_insert_with(|| (vec![None; len], *m));
        if got.len() != len {
            return Err(bad(format!(
                "sequence {}: length changed from {} to {len}",
                m.sequence_version,
                got.len()
            )));
        }
        got[m.sequence_index as usize] = Some(from_wire(m, n)?);
        *last = *m;
        Ok(())
    }

    /// The lowest complete version from `min` on, taken out (older versions dropped).
    pub fn complete(&mut self, min: u32) -> Option<Received> {
        self.versions.retain(|&v, _| v >= min);
        let version = *self
            .versions
            .iter()
            .find(|(_, (got, _))| got.iter().all(Option::is_some))?
            .0;
        let (got, last) = self.versions.remove(&version)?;
        Some(Received {
            polygons: got.into_iter().flatten().collect(),
            version,
            tree_size: last.tree_size as usize,
            planner_s: last.planner_s,
            replans: last.replans == 1,
            stance_index: (last.online == 1).then_some(last.stance_index as usize),
            terrain_version: last.terrain_version,
        })
    }

    /// Waits for a whole sequence of version `min` or later.
    pub fn receive(
        &mut self,
        ctx: &NodeContext,
        input: &Input<SupportPolygon>,
        n: usize,
        min: u32,
    ) -> Result<Received, SdkError> {
        let mut done = self.complete(min);
        if let Some(r) = done.take() {
            return Ok(r);
        }
        ctx.events(&[input], None, |event| {
            if event == Event::Stop {
                return Err(SdkError::StopRequested);
            }
            while let Some(m) = input.try_recv()? {
                self.file(&m, n)?;
            }
            done = self.complete(min);
            Ok(if done.is_some() {
                Flow::Break
            } else {
                Flow::Continue
            })
        })?;
        done.ok_or(SdkError::StopRequested)
    }
}

/// Why `next` cannot follow `prev` after MPT refused step `step` of it: its first `step + 1`
/// polygons must be the ones MPT made.
fn check_prefix(prev: &Received, next: &Received, step: usize) -> Result<(), SdkError> {
    let same = |a: &Polygon, b: &Polygon| a.id == b.id && a.feet == b.feet && a.nodes == b.nodes;
    let kept = next.polygons.len() > step + 1
        && (prev.polygons[..=step].iter())
            .zip(&next.polygons)
            .all(|(a, b)| same(a, b));
    if kept {
        return Ok(());
    }
    Err(bad(format!(
        "sequence {} does not start with the {} polygons of sequence {} that MPT accepted",
        next.version,
        step + 1,
        prev.version
    )))
}

/// The wire form of refusal number `seq`.
pub fn wire_refusal(r: &PlanRefusal, seq: u32) -> StepRefusal {
    let feet = |f: &[[f64; 3]]| std::array::from_fn(|k| f.get(k).copied().unwrap_or_default());
    let mut out = StepRefusal {
        schema_version: SCHEMA_VERSION,
        seq,
        sequence_version: r.sequence_version,
        step: r.step as u32,
        from_id: r.polygons[0],
        to_id: r.polygons[1],
        from_feet: feet(&r.feet[0]),
        to_feet: feet(&r.feet[1]),
        frame: r.frame as u32,
        kind_count: r.kinds.len().min(REFUSAL_KINDS) as u32,
        revisions: r.revisions as u32,
        t: r.t_s,
        ..Default::default()
    };
    for (k, v) in r.kinds.iter().take(REFUSAL_KINDS).enumerate() {
        let code = REFUSAL_KIND_NAMES.iter().position(|n| *n == v.kind);
        out.kinds[k] = code.unwrap_or(REFUSAL_KIND_NAMES.len()) as u32;
        out.margins[k] = v.margin;
    }
    out
}

/// One refusal as [`StepRefusal::describe`] gives it.
pub fn describe_refusal(r: &PlanRefusal) -> String {
    wire_refusal(r, 0).describe()
}

/// The way back to the planner: where refusals go and new sequence versions come from.
struct Feedback<'a> {
    ctx: &'a NodeContext,
    inbox: Inbox,
    seq_in: &'a Input<SupportPolygon>,
    refusal_out: &'a Output<StepRefusal>,
    /// Robot nodes.
    n: usize,
    max_replans: usize,
}

impl<'a> Feedback<'a> {
    /// For a robot of `n` nodes, giving up after `max_replans` refusals.
    fn new(
        ctx: &'a NodeContext,
        inbox: Inbox,
        (seq_in, refusal_out): (&'a Input<SupportPolygon>, &'a Output<StepRefusal>),
        (n, max_replans): (usize, usize),
    ) -> Self {
        Self {
            ctx,
            inbox,
            seq_in,
            refusal_out,
            n,
            max_replans,
        }
    }

    /// Answers MPT's failure `e` on `seq` (`t_s` seconds in): a refusal sent to the planner
    /// and recorded in `refusals`, then the next sequence version, which must keep the
    /// accepted polygons; `Err` when `e` refuses no step, the planner does not replan, or
    /// `max_replans` is spent.
    fn refuse(
        &mut self,
        e: &MptError,
        seq: &Received,
        t_s: f64,
        refusals: &mut Vec<PlanRefusal>,
    ) -> Result<Received, Box<dyn std::error::Error>> {
        let Some(refusal) = e.refusal(&seq.polygons, seq.version, t_s) else {
            return Err(format!("mpt-primitive: {}", not_refusable(e, refusals)).into());
        };
        if !seq.replans {
            return Err(format!("mpt-primitive: {e} (the planner does not replan)").into());
        }
        if refusals.len() >= self.max_replans {
            refusals.push(refusal);
            let why = replans_spent(refusals, self.max_replans);
            return Err(format!("mpt-primitive: {why}").into());
        }
        self.ctx.info(&format!(
            "mpt-primitive: refused {}; waiting for sequence {}",
            describe_refusal(&refusal),
            seq.version + 1
        ));
        (self.refusal_out).send(&wire_refusal(&refusal, refusals.len() as u32 + 1))?;
        let step = refusal.step;
        refusals.push(refusal);
        self.ctx.set_count("refusals", refusals.len() as u64);
        let next = (self.inbox).receive(self.ctx, self.seq_in, self.n, seq.version + 1)?;
        if next.stance_index.is_none() {
            check_prefix(seq, &next, step)?;
        }
        Ok(next)
    }
}

/// Why MPT gives up on `e`, which refuses no step another sequence could avoid (statics
/// unanswered, a sequence too short), after `refusals`.
pub fn not_refusable(e: &MptError, refusals: &[PlanRefusal]) -> String {
    match refusals.is_empty() {
        true => e.to_string(),
        false => format!("{e} (after {})", refusal_list(refusals)),
    }
}

/// Why MPT gives up when `max_replans` is spent: every refusal, the one that spent it last.
pub fn replans_spent(refusals: &[PlanRefusal], max_replans: usize) -> String {
    format!(
        "{}; max_replans ({max_replans}) reached",
        refusal_list(refusals)
    )
}

/// The refusals as [`vtt_schemas::describe_refusals`] gives them.
pub fn refusal_list(refusals: &[PlanRefusal]) -> String {
    let wire: Vec<StepRefusal> = (refusals.iter().zip(1..))
        .map(|(r, k)| wire_refusal(r, k))
        .collect();
    vtt_schemas::describe_refusals(&wire)
}

/// The wire form of a trajectory frame of sequence `version` checked on terrain `terrain`;
/// `last` marks the final frame of the trajectory.
pub fn wire_frame(f: &TrajFrame, last: bool, (version, terrain): (u32, u32)) -> TrajectoryFrame {
    let pose = vtt_robot::wire::wire_pose(&f.nodes);
    let mut out = TrajectoryFrame {
        schema_version: SCHEMA_VERSION,
        step: f.step as u32,
        phase: f.phase as u32,
        ground_mask: f.ground.iter().fold(0, |m, g| m | (1 << g)),
        t: f.t,
        pose,
        last: last as u32,
        sequence_version: version,
        max_friction_ratio: f.max_friction_ratio,
        terrain_version: terrain,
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

/// One line on the truss and its primitives: the topology, how far the nominal shape's
/// members are from L_nom, and each class of rolls.
fn rolls_summary(robot: &Robot, prims: &Primitives) -> String {
    let t = &robot.topology;
    let error = vtt_robot::shape::worst_length_error(t, robot.shape(), robot.config.l_nom);
    let classes: Vec<String> = prims
        .classes
        .iter()
        .map(|c| format!("{} rolls {}", c.members, c.describe()))
        .collect();
    format!(
        "mpt-primitive: {} ({} nodes, {} members, {} faces; nominal members within {error:.1e} m \
         of l_nom), {} roll classes: {}",
        robot.topology_name(),
        robot.n(),
        t.members.len(),
        t.faces.len(),
        prims.classes.len(),
        classes.join("; ")
    )
}

/// Revises each roll class's primitive on flat ground ([`Primitives::revise_on_flat`]) while
/// the planner searches, before the first sequence; logs what it did and its time. A stop
/// meanwhile ends the node as stopped.
fn revise_on_flat(
    ctx: &NodeContext,
    prims: &mut Primitives,
    (robot, cons): (&Robot, &ConstraintsConfig),
    oracle: &mut dyn vtt_robot::constraints::StaticsOracle,
    params: &MptParams,
) -> Result<(), Box<dyn std::error::Error>> {
    let t0 = Instant::now();
    let flat = match prims.revise_on_flat(robot, cons, oracle, params) {
        Err(_) if ctx.stop_requested() => return Err(SdkError::StopRequested.into()),
        r => r?,
    };
    for note in &flat.notes {
        ctx.info(&format!("mpt-primitive: {note}"));
    }
    ctx.info(&format!(
        "mpt-primitive: primitives checked on flat ground in {:.3} s ({} statics questions)",
        t0.elapsed().as_secs_f64(),
        flat.statics_calls
    ));
    Ok(())
}

/// The terrain MPT transforms on: its version and the mesh.
type Ground = (u32, TerrainQuery);

/// The first terrain to come (within 30 s), built.
fn first_ground(ctx: &NodeContext, mesh_in: &MeshInputs) -> Result<Ground, SdkError> {
    let mesh = mesh_in.receive(ctx, Duration::from_secs(30))?;
    let tiles = mesh_in.tile_cache();
    let version = mesh.version();
    Ok((
        version,
        mesh.into_built(|w| TerrainQuery::from_slices(w, tiles))?,
    ))
}

/// The newest whole mesh of `mesh_in` after version `after`, built, if one has come.
fn newer_ground(
    mesh_in: &MeshInputs,
    after: u32,
) -> Result<Option<Ground>, Box<dyn std::error::Error>> {
    match mesh_in.poll_newer(after)? {
        None => Ok(None),
        Some(m) => Ok(Some((
            m.version(),
            m.into_built(|w| TerrainQuery::from_slices(w, mesh_in.tile_cache()))?,
        ))),
    }
}

/// What MPT has made, over every sequence version.
#[derive(Default)]
struct Made {
    traj: Trajectory,
    refusals: Vec<PlanRefusal>,
    /// Sequence versions taken after a terrain change.
    online_replans: usize,
    /// The terrain versions frames were made against, in order.
    terrain_versions: Vec<u32>,
    statics_calls: u64,
}

/// One pass of the transformation: the robot, the primitives and the ports it uses.
struct Pass<'a> {
    ctx: &'a NodeContext,
    robot: &'a Robot,
    cons: &'a ConstraintsConfig,
    prims: &'a Primitives,
    params: MptParams,
    traj_out: &'a Output<TrajectoryFrame>,
}

impl Pass<'_> {
    /// Makes the steps of `seq` not yet made on `ground`, each sent as it is made; a refused
    /// step goes back to the planner through `feedback`, and its answer is followed. Returns
    /// the sequence the trajectory ends with.
    fn transform(
        &self,
        made: &mut Made,
        feedback: &mut Feedback,
        (ground, statics): (&Ground, &mut dyn vtt_robot::constraints::StaticsOracle),
        mut seq: Received,
        clock: Instant,
    ) -> Result<Received, Box<dyn std::error::Error>> {
        let mut checker = Checker {
            robot: self.robot,
            cons: self.cons,
            terrain: &ground.1,
            statics,
            statics_calls: 0,
        };
        let mut send_err = None;
        // The sequence in force: its version and steps, for the frames sent.
        let in_force = std::cell::Cell::new((seq.version, seq.polygons.len().saturating_sub(1)));
        let mut on_step = |frames: &[TrajFrame]| {
            let (version, steps) = in_force.get();
            for f in frames {
                let last =
                    f.step + 1 == steps && std::ptr::eq(f, frames.last().expect("non-empty"));
                if let Err(e) = self
                    .traj_out
                    .send(&wire_frame(f, last, (version, ground.0)))
                {
                    send_err.get_or_insert(e);
                }
            }
        };
        let stop = || self.ctx.stop_requested();
        if made.terrain_versions.last() != Some(&ground.0) {
            made.terrain_versions.push(ground.0);
        }
        let prims = self.prims;
        loop {
            let e = match made.traj.extend(
                &mut checker,
                prims,
                &seq.polygons,
                &self.params,
                &mut on_step,
                &stop,
            ) {
                Ok(()) => break,
                Err(MptError::Stopped) => return Err(SdkError::StopRequested.into()),
                Err(e) => e,
            };
            let t_s = clock.elapsed().as_secs_f64();
            seq = feedback.refuse(&e, &seq, t_s, &mut made.refusals)?;
            if let Some(stance) = seq.stance_index {
                // A terrain change came before the planner's answer.
                made.traj.truncate(stance);
                made.online_replans += 1;
            }
            in_force.set((seq.version, seq.polygons.len() - 1));
        }
        made.statics_calls += checker.statics_calls;
        if let Some(e) = send_err {
            return Err(e.into());
        }
        Ok(seq)
    }
}

/// The process body. Every port is opened first, so that connections are made while the
/// terrain and the sequence are being made. After the first trajectory MPT stays in the
/// loop: a sequence version sent after a terrain change (its `stance_index`) replaces the
/// steps from that polygon on, transformed on the newest terrain, and `plan.json` is
/// written again.
pub fn run(ctx: &mut NodeContext) -> Result<(), Box<dyn std::error::Error>> {
    let cons: ConstraintsConfig = ctx.section("constraints")?;
    let mesh_in = MeshInputs::open(ctx)?;
    let seq_in = ctx.open_input(&topics::SEQUENCE)?;
    let traj_out = ctx.open_output(&topics::TRAJECTORY)?;
    let refusal_out = ctx.open_output(&topics::REFUSAL)?;
    let node = NodeParams::from_params(&ctx.spec().params)?;
    let client = StaticsClient::from_params(ctx)?;
    let robot = Robot::new(&ctx.section::<RobotConfig>("robot")?)?;
    let pp = node.primitive();
    let mut prims = Primitives::generate(&robot, &cons, &pp)?;
    ctx.info(&rolls_summary(&robot, &prims));
    let mut ground = first_ground(ctx, &mesh_in)?;
    let ctx_ref: &NodeContext = ctx;
    let mut oracle =
        RemoteStatics::new(cons.mu, robot.topology.members.len(), client.asker(ctx_ref));
    if let Some(params) = node.flat() {
        revise_on_flat(ctx_ref, &mut prims, (&robot, &cons), &mut oracle, &params)?;
    }
    let mut inbox = Inbox::default();
    let mut seq = inbox.receive(ctx_ref, &seq_in, robot.n(), 0)?;
    let clock = Instant::now();
    let pass = Pass {
        ctx: ctx_ref,
        robot: &robot,
        cons: &cons,
        prims: &prims,
        params: node.mpt(),
        traj_out: &traj_out,
    };
    let bounds = (robot.n(), node.max_replans);
    let mut feedback = Feedback::new(ctx_ref, inbox, (&seq_in, &refusal_out), bounds);
    let mut made = Made::default();
    loop {
        let made_now = pass.transform(&mut made, &mut feedback, (&ground, &mut oracle), seq, clock);
        ground.1.check()?;
        seq = made_now?;
        let mpt_s = clock.elapsed().as_secs_f64();
        let result = MptResult {
            frames: made.traj.frames.clone(),
            dt: prims.dt,
            revisions: made.traj.revisions,
            statics_calls: made.statics_calls,
            rolled_back: made.traj.rolled_back,
        };
        let mut plan = assemble(ctx_ref, (&robot, &cons), &seq, &result, mpt_s)?;
        plan.stats.statics_round_trips = client.round_trips();
        plan.stats.replans = made.refusals.len() + made.online_replans;
        plan.stats.online_replans = made.online_replans;
        if made.terrain_versions != [1] {
            plan.stats.terrain_versions = made.terrain_versions.clone();
        }
        plan.refusals = made.refusals.clone();
        write_plan(ctx_ref, plan, &result)?;
        if let Some(note) = ground.1.tiles_note() {
            ctx_ref.info(&format!("mpt-primitive: {note}"));
        }
        ctx_ref.report_done();
        let (next, newer) = next_online(&mut feedback, &mesh_in, seq.version, ground.0)?;
        if let Some(g) = newer {
            ground = g;
            made.traj.forget_made();
        }
        let Some(stance) = next.stance_index else {
            return Err(bad(format!(
                "sequence {} came unasked, not after a terrain change",
                next.version
            ))
            .into());
        };
        made.traj.truncate(stance);
        made.online_replans += 1;
        ctx_ref.info(&format!(
            "mpt-primitive: sequence {} from polygon {stance} of S on terrain version {}",
            next.version, ground.0
        ));
        seq = next;
    }
}

/// Waits for a sequence version after `version` sent after a terrain change (MPT has made
/// every step of `version`), taking the newest terrain after `terrain` that came meanwhile;
/// `Err` on stop.
fn next_online(
    feedback: &mut Feedback,
    mesh_in: &MeshInputs,
    version: u32,
    terrain: u32,
) -> Result<(Received, Option<Ground>), Box<dyn std::error::Error>> {
    let [v, t] = mesh_in.wakeables();
    let mut newest: Option<Ground> = None;
    let newest_version = |g: &Option<Ground>| g.as_ref().map_or(terrain, |g| g.0);
    let (ctx, seq_in, n) = (feedback.ctx, feedback.seq_in, feedback.n);
    let inbox = &mut feedback.inbox;
    let next = ctx.wait_for(
        &[seq_in, v, t],
        None,
        |event| -> Result<_, Box<dyn std::error::Error>> {
            if event == Event::Stop {
                return Err(SdkError::StopRequested.into());
            }
            if let Some(g) = newer_ground(mesh_in, newest_version(&newest))? {
                newest = Some(g);
            }
            while let Some(m) = seq_in.try_recv()? {
                inbox.file(&m, n)?;
            }
            Ok(inbox.complete(version + 1))
        },
    )?;
    // The terrain the planner checked this version on, if it has not come yet.
    let needed = next.terrain_version;
    if newest_version(&newest) < needed {
        let late = format!(
            "mpt-primitive: sequence {} was checked on terrain version {needed}, which did not come within {MESH_WAIT:?}",
            next.version
        );
        ctx.wait_for(
            &[v, t],
            Some(MESH_WAIT),
            |event| -> Result<_, Box<dyn std::error::Error>> {
                if let Some(g) = newer_ground(mesh_in, newest_version(&newest))? {
                    newest = Some(g);
                }
                match (event, newest_version(&newest) >= needed) {
                    (_, true) => Ok(Some(())),
                    (Event::Stop, false) => Err(SdkError::StopRequested.into()),
                    (Event::Timeout, false) => Err(late.clone().into()),
                    (Event::Data(_), false) => Ok(None),
                }
            },
        )?;
    }
    Ok((next, newest))
}

/// How long MPT waits for the terrain version a sequence was checked on.
const MESH_WAIT: Duration = Duration::from_secs(10);

/// `plan.json` of the trajectory `result` along `seq`, made in `mpt_s` seconds, for the
/// graph's start and goal.
fn assemble(
    ctx: &NodeContext,
    (robot, cons): (&Robot, &ConstraintsConfig),
    seq: &Received,
    result: &MptResult,
    mpt_s: f64,
) -> Result<PlanFile, SdkError> {
    let plan_cfg: PlanConfig = ctx.section("plan")?;
    Ok(PlanFile::assemble(
        robot,
        cons,
        (plan_cfg.start, plan_cfg.goal),
        &seq.polygons,
        result,
        (seq.planner_s, mpt_s, seq.tree_size),
    ))
}

/// Writes `plan` (its source filled in) and logs what it took.
fn write_plan(
    ctx: &NodeContext,
    mut plan: PlanFile,
    result: &MptResult,
) -> Result<(), Box<dyn std::error::Error>> {
    let terrain_cfg: TerrainConfig = ctx.section("terrain")?;
    let graph_dir = std::path::Path::new(&ctx.spec().graph_dir);
    plan.source = Some(PlanSource::of(&terrain_cfg, graph_dir)?);
    plan.write(&ctx.out_dir())?;
    let s = &plan.stats;
    ctx.info(&format!(
        "mpt-primitive: {} steps, {} frames, {} revisions, {} replans, {} statics calls in {} round trips, {:.3} s; {} steps rolled back along frames made forward",
        s.steps, s.frames, s.revisions, s.replans, result.statics_calls, s.statics_round_trips, s.mpt_s, result.rolled_back
    ));
    Ok(())
}
