//! The planner node's loop over terrain versions. A session plans on one terrain version: a
//! search from the graph's start (the first) or from the polygon the robot will stand on
//! (after a terrain change), whose sequences are sent and whose refusals are answered, until
//! a newer terrain version comes. Then the part of S not yet executed is checked on the new
//! terrain; it is sent again when every polygon of it still holds, else a new search starts
//! from the robot's stance, and MPT's refusals of either are answered the same way.
//!
//! Ids on the wire are unique over the run: the first session's ids are its tree's; a later
//! session's root (the stance polygon) keeps the id it had, and its tree polygon `i > 0` is
//! sent as `base + i - 1`, `base` the first id no session has used.

use vtt_ground::TerrainQuery;
use vtt_node::mesh::MeshInputs;
use vtt_node::{Event, Input, NodeContext, Output, SdkError};
use vtt_robot::constraints::describe;
use vtt_schemas::{RobotState, StepRefusal, SupportPolygon};

use crate::plugin::{to_wire, NodeParams};
use crate::registry::{Hooks, Planner, Problem};
use crate::{PlanError, Polygon};

/// A terrain version and its mesh.
pub type Ground = (u32, TerrainQuery);

/// Everything the sessions share: ports, the problem, and what was sent.
pub struct Shared<'a> {
    /// The node.
    pub ctx: &'a NodeContext,
    /// The planner.
    pub planner: &'a dyn Planner,
    /// The node's params.
    pub node: &'a NodeParams,
    /// The robot.
    pub robot: &'a vtt_robot::Robot,
    /// Table I limits and margins.
    pub cons: &'a vtt_robot::ConstraintsConfig,
    /// The graph's problem.
    pub problem: Problem,
    /// Where every tree polygon goes.
    pub tree_out: &'a Output<SupportPolygon>,
    /// Where each sequence version goes.
    pub seq_out: &'a Output<SupportPolygon>,
    /// MPT's refusals.
    pub refusal_in: &'a Input<StepRefusal>,
    /// The mesh, watched for newer versions when the graph has an executor.
    pub mesh_in: &'a MeshInputs,
    /// The executor's state (`None`: no executor, the terrain does not change).
    pub state_in: Option<&'a Input<RobotState>>,
    /// Every refusal, in order.
    pub refused: Vec<StepRefusal>,
    /// Refusals that came before their sequence version's turn.
    pub early: Vec<StepRefusal>,
    /// The last sequence sent (wire ids) and its version.
    pub sent: (Vec<Polygon>, u32),
    /// The next free wire id.
    pub next_id: u32,
    /// Seconds of search, the waits left out.
    pub seconds: f64,
    /// Statics round trips of the client, for `sequence.json`.
    pub round_trips: &'a dyn Fn() -> u64,
}

/// Where a session starts.
#[derive(Debug, Clone, Default)]
pub struct Origin {
    /// S_0..S_k-1 of the sequence before (wire ids).
    pub prefix: Vec<Polygon>,
    /// S_k, where the robot stands; `None`: the graph's start.
    pub root: Option<Polygon>,
    /// The rest of the sequence before, sent again if it still holds.
    pub keep: Vec<Polygon>,
    /// Polygons the search must not make again (a refused child of the root).
    pub banned: Vec<Polygon>,
    /// What the session answers: `None` for the first, else the terrain change (version,
    /// robot time) it replans after.
    pub change: Option<(u32, f64)>,
}

/// Why a session ended.
pub enum Next {
    /// A newer terrain version came; the executor's state says where the robot will stand.
    Changed(Box<(Ground, RobotState)>),
    /// MPT refused step `step` of a sequence sent again whole (no search to answer it).
    KeptRefused(usize),
}

/// What a wait brought.
enum Woke {
    Refusal(Box<StepRefusal>),
    Mesh(Box<Ground>),
}

impl Shared<'_> {
    /// Runs one session on `ground` from `origin`.
    pub fn session(
        &mut self,
        ground: &Ground,
        origin: &Origin,
        statics: &mut dyn vtt_robot::constraints::StaticsOracle,
    ) -> Result<Next, Box<dyn std::error::Error>> {
        let mut ex = self
            .node
            .expander(self.robot, self.cons, &ground.1, statics);
        if origin.root.is_some() && !origin.keep.is_empty() {
            if let Some(next) = self.send_kept(&mut ex, ground, origin)? {
                return Ok(next);
            }
        }
        self.search(&mut ex, ground, origin)
    }

    /// Sends the sequence before again when every polygon not yet executed still holds on
    /// the new terrain, and serves it; `None` when one does not (a search must replan).
    fn send_kept(
        &mut self,
        ex: &mut crate::expand::Expander,
        ground: &Ground,
        origin: &Origin,
    ) -> Result<Option<Next>, Box<dyn std::error::Error>> {
        for (i, p) in origin.keep.iter().enumerate() {
            let v = ex.violations_of(p).map_err(|e| self.failure(origin, e))?;
            if !v.is_empty() {
                let k = origin.prefix.len() + 1 + i;
                self.ctx.info(&format!(
                    "{}: polygon {k} of S ({}) no longer holds on terrain version {}: {}; replanning",
                    self.ctx.spec().plugin, p.id, ground.0, describe(&v)
                ));
                return Ok(None);
            }
        }
        let root = origin.root.clone().expect("a kept sequence has a root");
        let seq: Vec<Polygon> = (origin.prefix.iter().cloned())
            .chain([root])
            .chain(origin.keep.iter().cloned())
            .collect();
        self.publish(seq, (0, 0, 0), (ground.0, true), origin)?;
        match self.wait(ground.0)? {
            Woke::Refusal(r) => {
                let step = self.refused_step(&r)?;
                self.refused.push(*r);
                Ok(Some(Next::KeptRefused(step)))
            }
            Woke::Mesh(g) => self.stance(*g).map(|s| Some(Next::Changed(Box::new(s)))),
        }
    }

    /// Searches from `origin` and serves the sequences it finds until a newer terrain.
    fn search(
        &mut self,
        ex: &mut crate::expand::Expander,
        ground: &Ground,
        origin: &Origin,
    ) -> Result<Next, Box<dyn std::error::Error>> {
        let base = self.next_id;
        let root_id = origin.root.as_ref().map(|r| r.id);
        let wire_id = move |i: u32| match (root_id, i) {
            (Some(r), 0) => r,
            (Some(_), i) => base + i - 1,
            (None, i) => base + i,
        };
        let rename = move |p: &Polygon| Polygon {
            id: wire_id(p.id),
            parent: p.parent.map(wire_id),
            ..p.clone()
        };
        ex.root = origin.root.clone().map(|r| Polygon {
            id: 0,
            parent: None,
            parent_edge: None,
            ..r
        });
        for b in &origin.banned {
            ex.record(b);
        }
        let send_error = std::cell::Cell::new(None);
        let tree_out = self.tree_out;
        let mut on_add = |p: &Polygon| {
            if let Err(e) = tree_out.send(&to_wire(&rename(p), None)) {
                let first = send_error.take().unwrap_or(e);
                send_error.set(Some(first));
            }
        };
        let ctx = self.ctx;
        let stop = || ctx.stop_requested();
        let mut hooks = Hooks {
            on_add: &mut on_add,
            stop: &stop,
        };
        let params = &ctx.spec().params;
        let mut t = std::time::Instant::now();
        let planner = self.planner;
        let mut search = (planner.search(ex, &self.problem, params, &mut hooks))
            .map_err(|e| self.failure(origin, e))?;
        // The first sequence after a terrain change replaces the steps from the stance on;
        // the answers to refusals keep what MPT made.
        let mut online = origin.change.is_some() && origin.banned.is_empty();
        loop {
            let result = search.next(ex, &mut hooks);
            self.seconds += t.elapsed().as_secs_f64();
            if let Some(e) = send_error.take() {
                return Err(e.into());
            }
            self.tiles_hold(&ground.1)?;
            let plan = result.map_err(|e| self.failure(origin, e))?;
            let tree = search.tree();
            self.next_id = self
                .next_id
                .max(tree.iter().map(|p| wire_id(p.id) + 1).max().unwrap_or(0));
            let found: Vec<Polygon> = plan.sequence_polygons().into_iter().map(rename).collect();
            let seq: Vec<Polygon> = origin.prefix.iter().cloned().chain(found).collect();
            let counts = (plan.tree.len(), plan.iterations, plan.statics_calls);
            self.publish(seq, counts, (ground.0, online), origin)?;
            online = false;
            let r = match self.wait(ground.0)? {
                Woke::Refusal(r) => r,
                Woke::Mesh(g) => return self.stance(*g).map(|s| Next::Changed(Box::new(s))),
            };
            t = std::time::Instant::now();
            let step = self.refused_step(&r)?;
            let local = step.checked_sub(origin.prefix.len()).ok_or_else(|| {
                format!("MPT refused step {step}, which the robot has already made")
            })?;
            (ex.refuse(search.tree(), &plan.sequence, local))
                .map_err(|e| self.failure(origin, e))?;
            self.refused.push(*r);
        }
    }
}

impl Shared<'_> {
    /// Of a tiled map: logs what its tiles have cost so far, and fails with the fault of a
    /// triangle read that broke the wire contract (the true cause of a search that failed).
    fn tiles_hold(&self, terrain: &TerrainQuery) -> Result<(), vtt_ground::TerrainError> {
        if let Some(note) = terrain.tiles_note() {
            self.ctx
                .info(&format!("{}: {note}", self.ctx.spec().plugin));
        }
        terrain.check()
    }

    /// Sends `seq` (wire ids) as the next version, checked on terrain version `terrain`;
    /// `counts`: tree size, iterations and statics calls of the search that found it;
    /// `online`: it replaces the steps from `origin`'s root on after a terrain change.
    fn publish(
        &mut self,
        seq: Vec<Polygon>,
        (tree, iterations, statics_calls): (usize, u64, u64),
        (terrain, online): (u32, bool),
        origin: &Origin,
    ) -> Result<(), Box<dyn std::error::Error>> {
        let version = self.sent.1 + 1;
        let stance = origin.prefix.len() as u32;
        for (i, p) in seq.iter().enumerate() {
            let mut m = to_wire(p, Some((i, seq.len(), tree, self.seconds, version)));
            m.terrain_version = terrain;
            (m.online, m.stance_index) = if online { (1, stance) } else { (0, 0) };
            self.seq_out.send(&m)?;
        }
        let ctx = self.ctx;
        ctx.set_count("replans", (version - 1) as u64);
        ctx.info(&format!(
            "{}: sequence {version} of {} polygons{} ({} refusals before it), tree of {tree}, {iterations} iterations, {statics_calls} statics calls, {:.3} s",
            ctx.spec().plugin,
            seq.len(),
            match online {
                true => format!(" from polygon {stance} on terrain version {terrain}"),
                false => String::new(),
            },
            self.refused.len(),
            self.seconds
        ));
        let doc = (tree, iterations, statics_calls, (self.round_trips)());
        crate::plugin::write_sequence(ctx, &seq, doc, self.seconds, &self.refused, version)?;
        self.sent = (seq, version);
        Ok(())
    }

    /// Reports the node done, then waits for MPT's refusal of the version sent or, with an
    /// executor, a terrain version newer than `terrain`; `Err` on stop.
    fn wait(&mut self, terrain: u32) -> Result<Woke, Box<dyn std::error::Error>> {
        let version = self.sent.1;
        let input = self.refusal_in;
        while let Some(r) = input.try_recv()? {
            self.early.push(r);
        }
        // Done unless a refusal of this version is already here (a replay plays them early).
        if !self.early.iter().any(|r| r.sequence_version == version) {
            self.ctx.report_done();
        }
        let [v, t] = self.mesh_in.wakeables();
        let mut wake: Vec<&dyn vtt_node::Wakeable> = vec![input];
        if self.state_in.is_some() {
            wake.extend([v, t]);
        }
        let (early, mesh_in, watch) = (&mut self.early, self.mesh_in, self.state_in.is_some());
        self.ctx.wait_for(
            &wake,
            None,
            |event| -> Result<Option<Woke>, Box<dyn std::error::Error>> {
                if event == Event::Stop {
                    return Err(SdkError::StopRequested.into());
                }
                while let Some(r) = input.try_recv()? {
                    early.push(r);
                }
                early.retain(|r| r.sequence_version >= version);
                if let Some(k) = early.iter().position(|r| r.sequence_version == version) {
                    return Ok(Some(Woke::Refusal(Box::new(early.remove(k)))));
                }
                let Some(m) = watch
                    .then(|| mesh_in.poll_newer(terrain))
                    .transpose()?
                    .flatten()
                else {
                    return Ok(None);
                };
                let version = m.version();
                let mesh = m.into_built(|w| TerrainQuery::from_slices(w, mesh_in.tile_cache()))?;
                Ok(Some(Woke::Mesh(Box::new((version, mesh)))))
            },
        )
    }

    /// Waits for the executor's state that knows terrain version `ground.0`: where the robot
    /// will stand.
    fn stance(
        &mut self,
        ground: Ground,
    ) -> Result<(Ground, RobotState), Box<dyn std::error::Error>> {
        let input = self
            .state_in
            .expect("a terrain change is watched only with an executor");
        let state = self.ctx.wait_for(&[input], None, |event| {
            if event == Event::Stop {
                return Err(SdkError::StopRequested);
            }
            let mut found = None;
            while let Some(s) = input.try_recv()? {
                if s.terrain_version >= ground.0 {
                    found = Some(s);
                }
            }
            Ok(found)
        })?;
        Ok((ground, state))
    }

    /// The step of the sequence sent that `r` refuses, when `r` names it by its polygons as
    /// they are in that sequence.
    fn refused_step(&self, r: &StepRefusal) -> Result<usize, PlanError> {
        let k = r.step as usize;
        let s = &self.sent.0;
        let id = |i: usize| s.get(i).map(|p| p.id);
        if id(k) == Some(r.from_id) && id(k + 1) == Some(r.to_id) {
            return Ok(k);
        }
        Err(PlanError::Refusal(format!(
            "MPT refused step {k} ({} -> {}), which is not a step of sequence {}",
            r.from_id, r.to_id, r.sequence_version
        )))
    }

    /// Why the planner ends: the search's error, after the refusals that led to it, and after
    /// a terrain change where the robot stopped.
    pub fn failure(&self, origin: &Origin, e: PlanError) -> Box<dyn std::error::Error> {
        let name = &self.ctx.spec().plugin;
        let why = match e {
            PlanError::Stopped => return vtt_node::SdkError::StopRequested.into(),
            e if self.refused.is_empty() => format!("{name}: {e}"),
            e => {
                let list = vtt_schemas::describe_refusals(&self.refused);
                format!("{list}; the planner found no other sequence: {e}")
            }
        };
        match (&origin.change, &origin.root) {
            (Some((version, t)), Some(root)) => format!(
                "stopped at step {} on polygon {}: goal unreachable after the change at t={t:.2} s (terrain version {version}): {why}",
                origin.prefix.len(),
                root.id
            )
            .into(),
            _ => why.into(),
        }
    }
}

/// The origin of the session after `next`, from the sequence `sent` (wire ids).
pub fn origin_after(next: &Next, sent: &[Polygon], change: Option<(u32, f64)>) -> Origin {
    let (k, banned) = match next {
        Next::Changed(c) => (c.1.hold_index as usize, None),
        Next::KeptRefused(j) => (*j, sent.get(j + 1).cloned()),
    };
    let k = k.min(sent.len().saturating_sub(1));
    Origin {
        prefix: sent[..k].to_vec(),
        root: Some(sent[k].clone()),
        keep: match banned {
            Some(_) => Vec::new(),
            None => sent[k + 1..].to_vec(),
        },
        banned: banned.into_iter().collect(),
        change,
    }
}
