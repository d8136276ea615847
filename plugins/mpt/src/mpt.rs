//! Algorithm 2: the node trajectory along the sequence S.
//!
//! For each pair (S_i, S_i+1): MatchNode, pre-alignment and Transform ([`crate::transform`]),
//! then every frame is checked against every constraint (geometry with the terrain, statics
//! through the statics oracle). While a frame violates one, Revision (eq. 10): the worst frame
//! (largest norm of its violated margins) has its controlled nodes stepped along the summed
//! gradients of its violated margins (analytic for geometry, central differences of the
//! statics for forces and friction) until it satisfies every constraint; then the parts
//! before and after it are re-mapped with eqs. (8)-(9) to meet it. A step whose revisions
//! run out fails with the step, the frame and the constraints still violated.

use glam::DVec3;
use nalgebra::DVector;
use vtt_ground::TerrainQuery;
use vtt_robot::constraints::{
    force_margins, geometric_margins, ForceState, Kind, Margin, StaticsOracle, StaticsQuery,
};
use vtt_robot::kinematics::{from_x, to_x};
use vtt_robot::{ConstraintsConfig, Robot};
use vtt_schemas::Phase;

use crate::back_roll::{self, MadeStep};
use crate::plan_file::{PlanRefusal, PlanViolation};
use crate::primitive::Frame;
use crate::rolls::Primitives;
use crate::transform::NoStep;
use crate::transform::{remap, transform};
use vtt_robot::polygon::Polygon;

/// Revision parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct MptParams {
    /// Revisions allowed per step.
    pub max_revisions: usize,
    /// Gradient steps allowed per revised frame.
    pub max_revision_iterations: usize,
    /// Length of one gradient step of eq. (10) (the constant k, normalised), metres.
    pub revision_step: f64,
    /// Finite-difference step for force gradients, metres.
    pub fd_step: f64,
}

impl Default for MptParams {
    fn default() -> Self {
        Self {
            max_revisions: 20,
            max_revision_iterations: 200,
            revision_step: 0.01,
            fd_step: 1e-4,
        }
    }
}

/// One frame of the finished trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct TrajFrame {
    /// Seconds from the start.
    pub t: f64,
    /// Step (pair S_i, S_i+1) it belongs to.
    pub step: usize,
    /// Phase of the primitive.
    pub phase: Phase,
    /// Ground nodes.
    pub ground: Vec<usize>,
    /// Node positions, metres.
    pub nodes: Vec<DVec3>,
    /// Member lengths, metres.
    pub lengths: Vec<f64>,
    /// Member axial forces, newtons, tension positive.
    pub member_forces: Vec<f64>,
    /// Largest friction ratio at the contacts.
    pub max_friction_ratio: f64,
}

/// The trajectory and what it cost.
#[derive(Debug, Clone, PartialEq)]
pub struct MptResult {
    /// Frames `dt` apart.
    pub frames: Vec<TrajFrame>,
    /// Seconds between frames.
    pub dt: f64,
    /// Revisions performed over all steps.
    pub revisions: usize,
    /// Statics questions asked.
    pub statics_calls: u64,
    /// Steps made as a roll back along frames made forward ([`crate::back_roll`]).
    pub rolled_back: usize,
}

/// Why no trajectory was produced.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MptError {
    /// Two consecutive polygons share no edge.
    #[error("step {step}: polygons {from} and {to} share no edge")]
    Match {
        /// Step index.
        step: usize,
        /// Polygon ids.
        from: u32,
        /// Polygon ids.
        to: u32,
    },
    /// The roll between two polygons has no primitive (its class cannot roll).
    #[error("step {step}: polygons {from} and {to}: no primitive for the roll {why}")]
    Unrollable {
        /// Step index.
        step: usize,
        /// Polygon ids.
        from: u32,
        /// Polygon ids.
        to: u32,
        /// Why its class has none.
        why: String,
    },
    /// The revision budget ran out.
    #[error("step {step}: frame {frame} still violates {constraints} after {revisions} revisions")]
    Revision {
        /// Step index.
        step: usize,
        /// Frame index within the step.
        frame: usize,
        /// The violated constraints.
        constraints: String,
        /// Revisions done.
        revisions: usize,
        /// Each violated kind with its worst margin, worst first.
        worst: Vec<(Kind, f64)>,
    },
    /// Statics could not be asked.
    #[error("{0}")]
    Statics(String),
    /// The sequence has fewer than two polygons.
    #[error("the sequence has {0} polygons; a trajectory needs at least 2")]
    TooShort(usize),
    /// A stop was requested.
    #[error("stopped")]
    Stopped,
}

impl MptError {
    /// The refusal this error is, when it refuses one step of `seq` (version `version`) that
    /// another sequence could avoid: revisions run out, two polygons that share no edge, or a
    /// roll with no primitive;
    /// `t_s`: seconds since MPT started.
    pub fn refusal(&self, seq: &[Polygon], version: u32, t_s: f64) -> Option<PlanRefusal> {
        let (step, frame, kinds, revisions) = match self {
            MptError::Revision {
                step,
                frame,
                revisions,
                worst,
                ..
            } => {
                let kinds = worst.iter().map(|&(k, m)| violation(k.name(), m)).collect();
                (*step, *frame, kinds, *revisions)
            }
            MptError::Match { step, .. } => (*step, 0, vec![violation("no_shared_edge", -1.0)], 0),
            MptError::Unrollable { step, .. } => (*step, 0, vec![violation("unrollable", -1.0)], 0),
            _ => return None,
        };
        let feet = |p: &Polygon| p.feet.iter().map(|f| f.to_array()).collect();
        let (from, to) = (seq.get(step)?, seq.get(step + 1)?);
        Some(PlanRefusal {
            sequence_version: version,
            step,
            polygons: [from.id, to.id],
            feet: [feet(from), feet(to)],
            frame,
            kinds,
            revisions,
            t_s,
        })
    }
}

fn violation(kind: &str, margin: f64) -> PlanViolation {
    PlanViolation {
        kind: kind.into(),
        margin,
    }
}

/// Checks poses against every constraint.
pub struct Checker<'a> {
    /// The robot.
    pub robot: &'a Robot,
    /// Limits.
    pub cons: &'a ConstraintsConfig,
    /// The terrain.
    pub terrain: &'a TerrainQuery,
    /// Statics.
    pub statics: &'a mut dyn StaticsOracle,
    /// Statics questions asked.
    pub statics_calls: u64,
}

/// The violated margins of a pose and its statics (`None` when a ground node is off the
/// terrain).
pub type Check = (Vec<Margin>, Option<ForceState>);

impl Checker<'_> {
    /// The answers to `queries` (one batch for the oracle), counted; `meanwhile` runs while
    /// the oracle answers.
    fn ask(
        &mut self,
        queries: &[StaticsQuery],
        meanwhile: &mut dyn FnMut(),
    ) -> Result<Vec<ForceState>, MptError> {
        if queries.is_empty() {
            meanwhile();
            return Ok(Vec::new());
        }
        self.statics_calls += queries.len() as u64;
        self.statics
            .forces_many_while(queries, meanwhile)
            .map_err(MptError::Statics)
    }

    /// The statics question of a pose at friction `mu`; `None` when a ground node is off the
    /// terrain.
    fn query(&self, nodes: &[DVec3], ground: &[usize], mu: f64) -> Option<StaticsQuery> {
        let normals = self.terrain.normals_under(nodes, ground)?;
        Some(StaticsQuery {
            pose: nodes.to_vec(),
            ground: ground.to_vec(),
            normals,
            mu,
        })
    }

    /// Statics of each pose (`None` when a ground node is off the terrain), all asked at once.
    fn forces_all(
        &mut self,
        poses: &[(&[DVec3], &[usize])],
    ) -> Result<Vec<Option<ForceState>>, MptError> {
        let mu = self.statics.mu();
        self.forces_all_at(poses, mu)
    }

    /// Violated margins of a pose and its statics (when the ground nodes are on the terrain).
    pub fn check(&mut self, nodes: &[DVec3], ground: &[usize]) -> Result<Check, MptError> {
        Ok(self.check_all(&[(nodes, ground)])?.remove(0))
    }

    /// [`Self::check`] of every pose: their statics asked in batches, the geometric margins
    /// computed while the server solves.
    pub fn check_all(&mut self, poses: &[(&[DVec3], &[usize])]) -> Result<Vec<Check>, MptError> {
        let (robot, cons, terrain) = (self.robot, self.cons, self.terrain);
        let mut geometric = Vec::new();
        let mut geometry = || {
            geometric = poses
                .iter()
                .map(|(nodes, ground)| violated_geometry(robot, cons, terrain, nodes, ground))
                .collect();
        };
        let mu = self.statics.mu();
        let states = self.forces_all_while(poses, mu, &mut geometry)?;
        Ok(geometric
            .into_iter()
            .zip(states)
            .map(|(v, s)| self.with_forces(v, s))
            .collect())
    }

    /// A pose's geometric violations `v` completed with those of its statics.
    fn with_forces(&self, mut v: Vec<Margin>, state: Option<ForceState>) -> Check {
        match &state {
            Some(s) => v.extend(
                force_margins(self.cons, self.robot.n(), s)
                    .into_iter()
                    .filter(Margin::violated),
            ),
            None => v.push(Margin {
                kind: vtt_robot::constraints::Kind::GroundContact,
                index: 0,
                value: -1.0,
                grad: DVector::zeros(3 * self.robot.n()),
            }),
        }
        (v, state)
    }

    /// Eq. (10) on one frame: steps its controlled nodes along the summed gradients of its
    /// violated margins until none is violated; `Err` names what is left.
    ///
    /// While only geometric margins are violated a step needs no statics, so the steps are
    /// taken ahead on geometry alone (a chain of up to [`Self::CHAIN`] poses) and the chain's
    /// statics asked in one batch; from the first pose whose statics adds a violation the
    /// step is taken again with it. Every step is the one a pose-by-pose loop would take.
    pub fn revise(
        &mut self,
        f: &Frame,
        params: &MptParams,
    ) -> Result<Result<Vec<DVec3>, Vec<Margin>>, MptError> {
        let n = self.robot.n();
        let free = |i: usize| !f.ground.contains(&(i % n));
        let mut x = to_x(&f.nodes);
        let mut it = 0;
        loop {
            let chain = self.geometric_chain(
                &x,
                &f.ground,
                params,
                &free,
                params.max_revision_iterations - it,
            );
            let poses: Vec<Vec<DVec3>> = chain.iter().map(|(xj, _)| from_x(xj)).collect();
            let asked: Vec<(&[DVec3], &[usize])> =
                poses.iter().map(|p| (&p[..], &f.ground[..])).collect();
            let states = self.forces_all(&asked)?;
            let last = chain.len() - 1;
            for (j, ((xj, geometric), state)) in chain.into_iter().zip(states).enumerate() {
                let geometric_only = geometric.len();
                let (v, _) = self.with_forces(geometric, state);
                let added_by_statics = v.len() > geometric_only;
                if v.is_empty() {
                    return Ok(Ok(from_x(&xj)));
                }
                if it == params.max_revision_iterations {
                    return Ok(Err(v));
                }
                let mut g = summed_gradient(&v, 3 * n);
                if added_by_statics {
                    g += self.force_gradient(&xj, &f.ground, &v, params, &free)?;
                }
                let Some(next) = step(&xj, g, params.revision_step, &free) else {
                    return Ok(Err(v));
                };
                it += 1;
                if added_by_statics || j == last {
                    x = next;
                    break;
                }
            }
        }
    }

    /// Poses taken ahead by geometric steps from `x` (itself first), each with its violated
    /// geometric margins: up to `left` steps (and [`Self::CHAIN`]), ending at a pose whose
    /// geometry is satisfied or gives no direction.
    fn geometric_chain(
        &self,
        x: &DVector<f64>,
        ground: &[usize],
        params: &MptParams,
        free: &dyn Fn(usize) -> bool,
        left: usize,
    ) -> Vec<(DVector<f64>, Vec<Margin>)> {
        let mut chain = Vec::new();
        let mut xj = x.clone();
        for _ in 0..=left.min(Self::CHAIN) {
            let v = violated_geometry(self.robot, self.cons, self.terrain, &from_x(&xj), ground);
            let next = (!v.is_empty())
                .then(|| {
                    step(
                        &xj,
                        summed_gradient(&v, xj.len()),
                        params.revision_step,
                        free,
                    )
                })
                .flatten();
            chain.push((xj, v));
            match next {
                Some(x1) => xj = x1,
                None => break,
            }
        }
        chain
    }
}

/// Violated geometric margins of a pose.
fn violated_geometry(
    robot: &Robot,
    cons: &ConstraintsConfig,
    terrain: &TerrainQuery,
    nodes: &[DVec3],
    ground: &[usize],
) -> Vec<Margin> {
    geometric_margins(robot, cons, nodes, ground, Some(terrain))
        .into_iter()
        .filter(Margin::violated)
        .collect()
}

/// The sum of the gradients of `v`, of length `len`.
fn summed_gradient(v: &[Margin], len: usize) -> DVector<f64> {
    let mut g = DVector::zeros(len);
    for m in v {
        g += &m.grad;
    }
    g
}

/// One step of eq. (10): `x` moved by `length` along `g` over the controlled coordinates
/// (`None` when `g` has no length there).
fn step(
    x: &DVector<f64>,
    mut g: DVector<f64>,
    length: f64,
    free: &dyn Fn(usize) -> bool,
) -> Option<DVector<f64>> {
    for i in 0..g.len() {
        if !free(i) {
            g[i] = 0.0;
        }
    }
    let norm = g.norm();
    (norm >= 1e-12).then(|| x + g * (length / norm))
}

/// Inserts linearly interpolated frames wherever a node would move more than `max_step`
/// metres between two frames (a revision can compress a segment); `None` when none is needed.
/// New frames take the earlier frame's phase and the contacts common to both.
pub fn subdivide(frames: &[Frame], max_step: f64) -> Option<Vec<Frame>> {
    let step = |a: &Frame, b: &Frame| {
        a.nodes
            .iter()
            .zip(&b.nodes)
            .map(|(p, q)| p.distance(*q))
            .fold(0.0, f64::max)
    };
    if frames.windows(2).all(|w| step(&w[0], &w[1]) <= max_step) {
        return None;
    }
    let mut out = vec![frames[0].clone()];
    for w in frames.windows(2) {
        let parts = (step(&w[0], &w[1]) / (0.9 * max_step)).ceil().max(1.0) as usize;
        for j in 1..parts {
            let s = j as f64 / parts as f64;
            out.push(Frame {
                phase: w[0].phase,
                ground: w[0]
                    .ground
                    .iter()
                    .copied()
                    .filter(|g| w[1].ground.contains(g))
                    .collect(),
                nodes: w[0]
                    .nodes
                    .iter()
                    .zip(&w[1].nodes)
                    .map(|(p, q)| p.lerp(*q, s))
                    .collect(),
            });
        }
        out.push(w[1].clone());
    }
    Some(out)
}

impl Checker<'_> {
    /// Longest chain of geometric steps [`Self::revise`] takes ahead of the statics.
    const CHAIN: usize = 32;
    /// Friction coefficients, as multiples of mu, tried to measure how far from standing a
    /// pose is whose statics has no solution.
    const MU_SCALES: [f64; 5] = [1.5, 2.0, 3.0, 5.0, 10.0];
    /// The friction ratio below which a solution at k mu is inside its cones. At the smallest
    /// k that merely stands, the least-norm solution sits on a cone's edge (ratio 1) and
    /// stays there as the pose moves: its gradient is zero and shows no way out.
    const INTERIOR_RATIO: f64 = 0.9;

    /// Central-difference gradient of the sum of the violated force margins in `v` over the
    /// controlled coordinates. When statics has no solution at all, the margin used instead is
    /// 1 - k r, r the largest friction ratio at friction k mu for a k in [`Self::MU_SCALES`]
    /// that stands: how much more friction the pose would need, which is
    /// continuous where "infeasible" is not. The k used is the smallest whose solution is
    /// inside its cones ([`Self::INTERIOR_RATIO`]), else the largest that stands.
    fn force_gradient(
        &mut self,
        x: &DVector<f64>,
        ground: &[usize],
        v: &[Margin],
        params: &MptParams,
        free: &dyn Fn(usize) -> bool,
    ) -> Result<DVector<f64>, MptError> {
        use vtt_robot::constraints::Kind;
        let n = self.robot.n();
        let selected: Vec<_> = v.iter().map(|m| (m.kind, m.index)).collect();
        let infeasible = selected.iter().any(|(k, _)| *k == Kind::StaticsInfeasible);
        let nodes = from_x(x);
        let mu = self.statics.mu();
        if self.terrain.normals_under(&nodes, ground).is_none() {
            return Ok(DVector::zeros(3 * n));
        }
        let scale = if infeasible {
            match self.friction_scale(&nodes, ground, mu)? {
                Some(k) => Some(k),
                // Nothing stands at any friction tried: no gradient to follow.
                None => return Ok(DVector::zeros(3 * n)),
            }
        } else {
            None
        };
        // Central differences over the controlled coordinates, every perturbed pose asked in
        // one batch.
        let h = params.fd_step;
        let coords: Vec<usize> = (0..x.len()).filter(|&i| free(i)).collect();
        let points: Vec<Vec<DVec3>> = coords
            .iter()
            .flat_map(|&i| {
                let (mut xp, mut xm) = (x.clone(), x.clone());
                xp[i] += h;
                xm[i] -= h;
                [from_x(&xp), from_x(&xm)]
            })
            .collect();
        let poses: Vec<(&[DVec3], &[usize])> = points.iter().map(|p| (&p[..], ground)).collect();
        let states = match scale {
            Some(k) => self.forces_all_at(&poses, k * mu)?,
            None => self.forces_all(&poses)?,
        };
        let cons = self.cons;
        let value = |s: Option<ForceState>| match (s, scale) {
            (None, _) => -1.0,
            (Some(s), Some(k)) => 1.0 - k * s.max_friction_ratio,
            (Some(s), None) => force_margins(cons, n, &s)
                .iter()
                .filter(|m| selected.contains(&(m.kind, m.index)))
                .map(|m| m.value)
                .sum(),
        };
        let values: Vec<f64> = states.into_iter().map(value).collect();
        let mut g = DVector::zeros(x.len());
        for (j, &i) in coords.iter().enumerate() {
            g[i] = (values[2 * j] - values[2 * j + 1]) / (2.0 * h);
        }
        Ok(g)
    }

    /// The friction multiple of [`Self::MU_SCALES`] at which an infeasible pose is measured:
    /// the smallest whose solution is inside its cones, else the largest that stands (`None`
    /// when none does). Every multiple is asked in one batch.
    fn friction_scale(
        &mut self,
        nodes: &[DVec3],
        ground: &[usize],
        mu: f64,
    ) -> Result<Option<f64>, MptError> {
        let Some(q) = self.query(nodes, ground, mu) else {
            return Ok(None);
        };
        let queries: Vec<StaticsQuery> = Self::MU_SCALES
            .iter()
            .map(|k| StaticsQuery {
                mu: k * mu,
                ..q.clone()
            })
            .collect();
        let answers = self.ask(&queries, &mut || {})?;
        let stands = |s: &ForceState| s.member_forces.is_some();
        let scaled = || Self::MU_SCALES.iter().zip(&answers);
        let inside =
            scaled().find(|(_, s)| stands(s) && s.max_friction_ratio < Self::INTERIOR_RATIO);
        let last = scaled().rev().find(|(_, s)| stands(s));
        Ok(inside.or(last).map(|(k, _)| *k))
    }

    /// [`Self::forces_all`] at friction coefficient `mu`.
    fn forces_all_at(
        &mut self,
        poses: &[(&[DVec3], &[usize])],
        mu: f64,
    ) -> Result<Vec<Option<ForceState>>, MptError> {
        self.forces_all_while(poses, mu, &mut || {})
    }

    /// [`Self::forces_all_at`], running `meanwhile` while the oracle answers.
    fn forces_all_while(
        &mut self,
        poses: &[(&[DVec3], &[usize])],
        mu: f64,
        meanwhile: &mut dyn FnMut(),
    ) -> Result<Vec<Option<ForceState>>, MptError> {
        let queries: Vec<Option<StaticsQuery>> =
            poses.iter().map(|(n, g)| self.query(n, g, mu)).collect();
        let asked: Vec<StaticsQuery> = queries.iter().flatten().cloned().collect();
        let mut answers = self.ask(&asked, meanwhile)?.into_iter();
        Ok(queries
            .iter()
            .map(|q| q.as_ref().and_then(|_| answers.next()))
            .collect())
    }
}

fn describe(v: &[Margin]) -> String {
    vtt_robot::constraints::describe(v)
}

/// Each kind violated in `v` with its worst margin, worst first.
fn worst_kinds(v: &[Margin]) -> Vec<(Kind, f64)> {
    let mut worst: Vec<(Kind, f64)> = Vec::new();
    for m in v.iter().filter(|m| m.violated()) {
        match worst.iter_mut().find(|(k, _)| *k == m.kind) {
            Some(w) => w.1 = w.1.min(m.value),
            None => worst.push((m.kind, m.value)),
        }
    }
    worst.sort_by(|a, b| a.1.total_cmp(&b.1));
    worst
}

fn amount(v: &[Margin]) -> f64 {
    v.iter().map(|m| m.value * m.value).sum::<f64>().sqrt()
}

/// Runs Algorithm 2 over `seq`. `on_step` sees each finished step's frames.
pub fn run(
    checker: &mut Checker,
    prims: &Primitives,
    seq: &[Polygon],
    params: &MptParams,
    on_step: &mut dyn FnMut(&[TrajFrame]),
    stop: &dyn Fn() -> bool,
) -> Result<MptResult, MptError> {
    let mut traj = Trajectory::default();
    traj.extend(checker, prims, seq, params, on_step, stop)?;
    Ok(traj.result(checker, prims))
}

/// A trajectory made step by step along a sequence whose steps not yet made may change (a
/// refused step answered by a new sequence with the same first polygons).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trajectory {
    /// Frames of the steps made, `dt` apart.
    pub frames: Vec<TrajFrame>,
    /// Steps made.
    pub steps: usize,
    /// Revisions performed over those steps.
    pub revisions: usize,
    /// The steps made on the terrain in force, whose frames a roll back may reuse.
    pub made: Vec<MadeStep>,
    /// Steps made as a roll back along frames made forward.
    pub rolled_back: usize,
}

impl Trajectory {
    /// Makes the steps of `seq` from the first not yet made; `on_step` sees each finished
    /// step's frames. A failed step leaves the steps before it as they were.
    pub fn extend(
        &mut self,
        checker: &mut Checker,
        prims: &Primitives,
        seq: &[Polygon],
        params: &MptParams,
        on_step: &mut dyn FnMut(&[TrajFrame]),
        stop: &dyn Fn() -> bool,
    ) -> Result<(), MptError> {
        if seq.len() < 2 {
            return Err(MptError::TooShort(seq.len()));
        }
        while self.steps + 1 < seq.len() {
            if stop() {
                return Err(MptError::Stopped);
            }
            let start = self.frames.len();
            self.step(checker, prims, &seq[self.steps..self.steps + 2], params)?;
            on_step(&self.frames[start..]);
        }
        Ok(())
    }

    /// Drops the steps from `step` on (a new sequence version takes over from polygon
    /// `step`, where the robot will stand); the steps before it stay as they were made.
    pub fn truncate(&mut self, step: usize) {
        let step = step.min(self.steps);
        self.frames.retain(|f| f.step < step);
        self.made.retain(|m| m.step < step);
        self.steps = step;
    }

    /// Forgets which steps a roll back may reuse (their frames were checked on a terrain no
    /// longer in force).
    pub fn forget_made(&mut self) {
        self.made.clear();
    }

    /// The finished trajectory.
    pub fn result(self, checker: &Checker, prims: &Primitives) -> MptResult {
        MptResult {
            frames: self.frames,
            dt: prims.dt,
            revisions: self.revisions,
            statics_calls: checker.statics_calls,
            rolled_back: self.rolled_back,
        }
    }

    /// Step `self.steps` from `pair[0]` to `pair[1]`: transformed, checked and revised until
    /// every frame holds, its frames appended.
    fn step(
        &mut self,
        checker: &mut Checker,
        prims: &Primitives,
        pair: &[Polygon],
        params: &MptParams,
    ) -> Result<(), MptError> {
        let step = self.steps;
        let (from, to) = (pair[0].id, pair[1].id);
        let first = self.frames.len().saturating_sub(1);
        if let Some(back) = back_roll::reversed(&self.frames, &self.made, from, to) {
            for f in back {
                let t = self.frames.len() as f64 * prims.dt;
                self.frames.push(TrajFrame { t, step, ..f });
            }
            self.rolled_back += 1;
            self.made_step(from, to, first);
            return Ok(());
        }
        let frames = transform(checker.robot, prims, &pair[0], &pair[1]).map_err(|e| match e {
            NoStep::NoSharedEdge => MptError::Match { step, from, to },
            NoStep::Unrollable(why) => MptError::Unrollable {
                step,
                from,
                to,
                why,
            },
        })?;
        let (frames, states, revisions) = revised(checker, frames, step, params)?;
        let skip = if step == 0 { 0 } else { 1 };
        for (f, s) in frames.iter().zip(states).skip(skip) {
            let forces = s
                .as_ref()
                .and_then(|s| s.member_forces.clone())
                .unwrap_or_default();
            self.frames.push(TrajFrame {
                t: self.frames.len() as f64 * prims.dt,
                step,
                phase: f.phase,
                ground: f.ground.clone(),
                lengths: checker.robot.lengths(&f.nodes),
                member_forces: forces,
                max_friction_ratio: s.map_or(f64::NAN, |s| s.max_friction_ratio),
                nodes: f.nodes.clone(),
            });
        }
        self.revisions += revisions;
        self.made_step(from, to, first);
        Ok(())
    }

    /// Records the step just made, from polygon `from` onto `to`, its start pose at frame
    /// `first`.
    fn made_step(&mut self, from: u32, to: u32, first: usize) {
        let step = self.steps;
        let frames = first..self.frames.len();
        self.made.push(MadeStep {
            from,
            to,
            step,
            frames,
        });
        self.steps += 1;
    }
}

/// A step's frames, their statics and the revisions they took.
type Revised = (Vec<Frame>, Vec<Option<ForceState>>, usize);

/// The frames of step `step` checked, and revised (eq. 10) while one violates a constraint,
/// subdivided where a node moves more than `max_frame_step`: the frames, their statics and
/// the revisions it took.
pub(crate) fn revised(
    checker: &mut Checker,
    mut frames: Vec<Frame>,
    step: usize,
    params: &MptParams,
) -> Result<Revised, MptError> {
    let mut revisions = 0;
    loop {
        let mut worst = (0.0, 0usize, Vec::new());
        let mut states = Vec::with_capacity(frames.len());
        let poses: Vec<(&[DVec3], &[usize])> = frames
            .iter()
            .map(|f| (&f.nodes[..], &f.ground[..]))
            .collect();
        for (k, (v, s)) in checker.check_all(&poses)?.into_iter().enumerate() {
            let a = amount(&v);
            if a > worst.0 {
                worst = (a, k, v);
            }
            states.push(s);
        }
        if worst.2.is_empty() {
            match subdivide(&frames, checker.cons.max_frame_step) {
                Some(finer) => {
                    frames = finer;
                    continue;
                }
                None => return Ok((frames, states, revisions)),
            }
        }
        let (_, r, v) = worst;
        let last = frames.len() - 1;
        let fail = |v: &[Margin], revisions| MptError::Revision {
            step,
            frame: r,
            constraints: describe(v),
            revisions,
            worst: worst_kinds(v),
        };
        if revisions >= params.max_revisions || r == 0 || r == last {
            return Err(fail(&v, revisions));
        }
        let revised = checker
            .revise(&frames[r], params)?
            .map_err(|c| fail(&c, revisions))?;
        let mut before = remap(&frames[..=r], &frames[0].nodes, &revised);
        let after = remap(&frames[r..], &revised, &frames[last].nodes);
        before.pop();
        before.extend(after);
        frames = before;
        revisions += 1;
    }
}
