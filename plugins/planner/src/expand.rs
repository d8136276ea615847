//! What both planners share: FootGen over a polygon's edges, the finite list of variants of
//! each candidate foot, and MakePolygon + FindPose + ConsViolation for one new foot. A search
//! first runs as the paper's (FootGen at L_nom, FindPose to L_nom); when that is exhausted it
//! is widened ([`Expander::widen`]) to the other reaches of [`Adapt`] and to poses fitted off
//! violated margins, and every polygon's candidates are tried again. The start and goal polygons are
//! searched in [`crate::stand`].

use std::collections::HashMap;
use std::time::Instant;

use glam::{DVec2, DVec3};
use vtt_robot::constraints::{geometric_margins, ForceState, Margin, StaticsOracle, StaticsQuery};

use crate::fit::fit_margins;
use crate::polygon::{ccw, find_pose, foot_candidate, rolling_node};
use crate::refusals::Refusals;
use crate::{Plan, PlanError, Polygon, Validity};
use vtt_robot::constraints::touches;

/// Distortion directions of a candidate's variants besides no distortion: this many, evenly
/// spaced, the first pointing away from the rolled edge.
pub const OFFSET_DIRECTIONS: usize = 6;
/// Variants of one reach: no distortion, then each direction.
const VARIANTS_PER_REACH: usize = OFFSET_DIRECTIONS + 1;

/// How polygons adapt to the ground (the planners' `adaptive`, `reach_step`, `reach_count`).
#[derive(Debug, Clone, PartialEq)]
pub struct Adapt {
    /// Off: the paper's FootGen at L_nom only and FindPose to L_nom only, one start pose.
    pub enabled: bool,
    /// FootGen reaches tried, metres: L_nom first, then L_nom -/+ k step.
    pub reaches: Vec<f64>,
}

/// Default spacing of the reaches besides L_nom, metres (`reach_step`).
pub const DEFAULT_REACH_STEP: f64 = 0.3;
/// Default number of reaches on each side of L_nom (`reach_count`).
pub const DEFAULT_REACH_COUNT: u32 = 2;

impl Adapt {
    /// Reaches L_nom, L_nom - step, L_nom + step, ... (`count` each side) kept 0.05 m inside
    /// [l_min, l_max]; just L_nom when `enabled` is false.
    pub fn new(enabled: bool, l_nom: f64, step: f64, count: u32, l_min: f64, l_max: f64) -> Self {
        let mut reaches = vec![l_nom];
        if enabled {
            for k in 1..=count {
                for sign in [-1.0, 1.0] {
                    let r = l_nom + sign * step * k as f64;
                    if r >= l_min + 0.05 && r <= l_max - 0.05 {
                        reaches.push(r);
                    }
                }
            }
        }
        Self { enabled, reaches }
    }
}

/// A foot FootGen found for one edge of one polygon, with the finite list of variants still
/// to try there (every reach, each undistorted and distorted in every direction).
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// Polygon it grows from.
    pub parent: u32,
    /// Edge of the parent it rolls over.
    pub edge: usize,
    /// The foot at the first reach that meets the terrain (L_nom where it does).
    pub foot: DVec3,
    /// The node that lands on it.
    pub node: usize,
    /// Distortions toward objective points tried so far (PRT).
    pub attempts: u32,
    /// Next variant: reach index * (1 + [`OFFSET_DIRECTIONS`]) + offset index.
    pub next_variant: usize,
    /// FootGen foot per reach, `None` until computed.
    reach_feet: Vec<Option<Option<DVec3>>>,
}

/// Why one expansion produced no polygon (counted, not fatal).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Rejection {
    /// The foot is off the terrain or on excluded ground.
    Ground,
    /// A polygon of the tree already stands (nearly) there.
    Duplicate,
    /// The nominal pose violates a constraint.
    Constraint,
}

/// An expander's state at one moment of a search ([`Expander::marks`]).
#[derive(Debug, Clone, Copy)]
pub struct Marks {
    recorded: usize,
    widened: bool,
}

/// The search state both planners build on.
pub struct Expander<'a> {
    /// Validity checking.
    pub validity: Validity<'a>,
    /// Statics.
    pub statics: &'a mut dyn StaticsOracle,
    /// Statics questions asked (one per geometrically valid pose).
    pub statics_calls: u64,
    /// Polygons whose centroids lie closer than this to an existing one are duplicates, m.
    pub duplicate_radius: f64,
    /// How polygons adapt to the ground.
    pub adapt: Adapt,
    /// The search has been widened to every reach and to fitted poses (after the paper's
    /// L_nom-only search was exhausted).
    pub widened: bool,
    /// The steps MPT refused, and the accepted part of the sequence in force.
    pub refusals: Refusals,
    /// Algorithm 1 as the paper writes it ([`Self::as_paper`]).
    pub paper: bool,
    /// The polygon the search starts from instead of one around the start point: where the
    /// robot stands when it replans after a terrain change ([`Self::start`] takes it).
    pub root: Option<Polygon>,
    /// The search started from [`Self::root`].
    pub(crate) from_stance: bool,
    /// Ids of the polygons shortcuts made ([`crate::shortcut`]).
    pub(crate) shortcut_made: Vec<u32>,
    cells: HashMap<(i64, i64), Vec<DVec3>>,
    /// The cell of each polygon recorded, in order.
    recorded: Vec<(i64, i64)>,
    started: Instant,
}

impl<'a> Expander<'a> {
    /// A new search state.
    pub fn new(
        validity: Validity<'a>,
        statics: &'a mut dyn StaticsOracle,
        duplicate_radius: f64,
        adapt: Adapt,
    ) -> Self {
        Self {
            validity,
            statics,
            statics_calls: 0,
            duplicate_radius: duplicate_radius.max(1e-6),
            adapt,
            widened: false,
            refusals: Refusals::default(),
            paper: false,
            root: None,
            from_stance: false,
            shortcut_made: Vec::new(),
            cells: HashMap::new(),
            recorded: Vec::new(),
            started: Instant::now(),
        }
    }

    /// Makes polygons as the paper's Algorithm 1 does: FootGen and FindPose at L_nom only (no
    /// other reaches, no fitted poses, never widened), the whole friction cone usable, no
    /// duplicate check and no four-foot stance rule, the goal not checked before the search.
    /// A roll MPT refused is still not made again from the same parent (the loop is vtt's).
    pub fn as_paper(&mut self) {
        let cons = self.validity.cons;
        let l_nom = self.validity.robot.config.l_nom;
        self.adapt = Adapt::new(false, l_nom, 0.0, 0, cons.l_min, cons.l_max);
        self.validity.friction_limit = 1.0;
        self.paper = true;
    }

    /// The plan that ends at polygon `last` of `tree` (which holds the goal): the root path
    /// to it, or after a refusal the accepted part and the route on ([`Refusals::route`]).
    pub fn reached(&self, tree: Vec<Polygon>, last: u32, iterations: u64) -> Plan {
        let sequence = if self.refusals.is_empty() {
            extract_sequence(&tree, last)
        } else {
            self.refusals.route(&tree, last).unwrap_or_default()
        };
        Plan {
            sequence,
            tree,
            iterations,
            statics_calls: self.statics_calls,
        }
    }

    /// True when polygon `p` of `tree` ends a search for `goal`: it contains the goal and,
    /// after a refusal, a route to it from where the robot stands takes no refused step.
    pub fn is_goal(&self, tree: &[Polygon], p: &Polygon, goal: DVec2) -> bool {
        p.contains_xy(goal)
            && (self.refusals.is_empty() || self.refusals.route(tree, p.id).is_some())
    }

    /// Records MPT's refusal of step `step` of `sequence` (ids of `tree`: the roll from
    /// `sequence[step]` onto the next, the polygons up to `step` accepted;
    /// [`Refusals::refuse`]); the dead polygons are forgotten for duplicate detection. Only
    /// between searches (nothing guessed ahead outstanding).
    pub fn refuse(
        &mut self,
        tree: &[Polygon],
        sequence: &[u32],
        step: usize,
    ) -> Result<(), PlanError> {
        let (Some(&from), Some(&to)) = (sequence.get(step), sequence.get(step + 1)) else {
            let len = sequence.len();
            let why = format!("refused step {step} is no step of a sequence of {len} polygons");
            return Err(PlanError::Refusal(why));
        };
        let accepted = sequence[..=step].to_vec();
        let dead = (self.refusals.refuse(tree, from, to, accepted)).map_err(PlanError::Refusal)?;
        for id in dead {
            self.forget(tree[id as usize].centroid());
        }
        Ok(())
    }

    /// The end of a search that did not reach `goal`: exhausted (every successor tried) or
    /// its budget spent ([`PlanError::unreached`]).
    pub fn unreached(&self, exhausted: bool, tree: &[Polygon], goal: DVec2, it: u64) -> PlanError {
        let from = match self.refusals.is_empty() && !self.from_stance {
            true => "the start",
            false => "where the robot stands",
        };
        PlanError::unreached((exhausted, from), tree, goal, it, self.elapsed())
    }

    /// Seconds since the search started.
    pub fn elapsed(&self) -> f64 {
        self.started.elapsed().as_secs_f64()
    }

    fn cell(&self, p: DVec3) -> (i64, i64) {
        let r = self.duplicate_radius;
        ((p.x / r).floor() as i64, (p.y / r).floor() as i64)
    }

    fn is_duplicate(&self, c: DVec3) -> bool {
        let (i, j) = self.cell(c);
        (-1..=1).any(|di| {
            (-1..=1).any(|dj| {
                self.cells.get(&(i + di, j + dj)).is_some_and(|v| {
                    v.iter()
                        .any(|q| q.truncate().distance(c.truncate()) < self.duplicate_radius)
                })
            })
        })
    }

    /// What a search taken back restores ([`Self::restore`]): how many polygons were
    /// recorded for duplicate detection and whether the search was widened.
    pub fn marks(&self) -> Marks {
        Marks {
            recorded: self.recorded.len(),
            widened: self.widened,
        }
    }

    /// Takes the expander back to `marks`: the polygons recorded since are forgotten.
    pub fn restore(&mut self, marks: Marks) {
        while self.recorded.len() > marks.recorded {
            let key = self.recorded.pop().expect("longer than marks");
            self.cells.get_mut(&key).and_then(Vec::pop);
        }
        self.widened = marks.widened;
    }

    /// Forgets the polygon with centroid `c` for duplicate detection (a search's later marks
    /// stay valid: it and its record are older than any of them).
    fn forget(&mut self, c: DVec3) {
        let key = self.cell(c);
        let Some(cell) = self.cells.get_mut(&key) else {
            return;
        };
        let Some(k) = cell.iter().position(|q| *q == c) else {
            return;
        };
        cell.remove(k);
        if let Some(r) = self.recorded.iter().rposition(|k| *k == key) {
            self.recorded.remove(r);
        }
    }

    /// Records an added polygon for duplicate detection.
    pub fn record(&mut self, p: &Polygon) {
        let c = p.centroid();
        let key = self.cell(c);
        self.cells.entry(key).or_default().push(c);
        self.recorded.push(key);
    }

    /// FindPose + ConsViolation: the pose fitted to L_nom on `feet` and its violations; with
    /// `fit`, a pose whose geometric violations the free nodes can change is moved off them
    /// ([`fit_margins`]) and checked again. Counts the statics questions asked.
    pub fn pose_and_violations(
        &mut self,
        feet: &[DVec3; 3],
        nodes: &[usize; 3],
        fit: bool,
    ) -> Result<(Vec<DVec3>, Vec<Margin>), PlanError> {
        let (pose, geometry) = self.fitted_pose(feet, nodes, fit);
        let bad = match geometry {
            Err(bad) => bad,
            Ok(normals) => self.force_violations(&pose, nodes, &normals)?,
        };
        Ok((pose, bad))
    }

    /// FindPose and the geometric half of ConsViolation ([`Validity::geometry`]), with the
    /// fitting of [`Self::pose_and_violations`].
    fn fitted_pose(
        &self,
        feet: &[DVec3; 3],
        nodes: &[usize; 3],
        fit: bool,
    ) -> (Vec<DVec3>, Result<Vec<DVec3>, Vec<Margin>>) {
        let v = &self.validity;
        let pose = find_pose(v.robot, feet, nodes);
        let geometry = v.geometry(&pose, nodes);
        if let (true, Err(bad)) = (fit, &geometry) {
            let fitted = fit_margins(v.robot, v.cons, v.terrain, &pose, nodes, bad);
            if fitted != pose {
                let geometry = v.geometry(&fitted, nodes);
                return (fitted, geometry);
            }
        }
        (pose, geometry)
    }

    /// Widens the search to every reach and to fitted poses, once, when adaptation is on;
    /// false when there is nothing left to widen.
    pub fn widen(&mut self) -> bool {
        let wider = self.adapt.enabled && !self.widened;
        self.widened |= wider;
        wider
    }

    /// Reaches in use: L_nom alone until the search is widened.
    pub fn reach_count(&self) -> usize {
        if self.widened {
            self.adapt.reaches.len()
        } else {
            1
        }
    }

    /// FootGen: the candidate feet of every edge of `p` except the one toward its parent and
    /// those rolling onto a face the nominal shape cannot stand on.
    pub fn candidates(&self, p: &Polygon) -> Vec<Candidate> {
        (0..3)
            .filter(|&k| Some(k) != p.parent_edge)
            .filter_map(|k| {
                let node = self.landing_node(p, k)?;
                let mut cand = Candidate {
                    parent: p.id,
                    edge: k,
                    foot: DVec3::ZERO,
                    node,
                    attempts: 0,
                    next_variant: 0,
                    reach_feet: vec![None; self.adapt.reaches.len()],
                };
                cand.foot =
                    (0..self.adapt.reaches.len()).find_map(|r| self.reach_foot(&mut cand, p, r))?;
                Some(cand)
            })
            .collect()
    }

    /// The node that lands when `p` rolls over its `edge`, unless the face it lands on is one
    /// the nominal shape cannot stand on (no support polygon).
    pub fn landing_node(&self, p: &Polygon, edge: usize) -> Option<usize> {
        let (a, b, c) = (edge, (edge + 1) % 3, (edge + 2) % 3);
        let robot = self.validity.robot;
        let node = rolling_node(robot, p.nodes[a], p.nodes[b], p.nodes[c])?;
        let face = [p.nodes[a], p.nodes[b], node];
        (robot.nominal_margin(face) >= self.validity.cons.stability_margin).then_some(node)
    }

    /// The FootGen foot of `c` at reach index `r` (computed once).
    pub fn reach_foot(&self, c: &mut Candidate, parent: &Polygon, r: usize) -> Option<DVec3> {
        if c.reach_feet[r].is_none() {
            let (a, b, o) = (c.edge, (c.edge + 1) % 3, (c.edge + 2) % 3);
            let f = &parent.feet;
            let l = self.adapt.reaches[r];
            c.reach_feet[r] = Some(foot_candidate(self.validity.terrain, f[a], f[b], f[o], l));
        }
        c.reach_feet[r].flatten()
    }

    /// The next untried variant of `c` that lands on standable ground, or `None` when every
    /// variant has been tried. Offsets are `margin` long.
    pub fn next_variant(&self, c: &mut Candidate, parent: &Polygon, margin: f64) -> Option<DVec3> {
        let total = self.reach_count() * VARIANTS_PER_REACH;
        while c.next_variant < total {
            let (r, o) = (
                c.next_variant / VARIANTS_PER_REACH,
                c.next_variant % VARIANTS_PER_REACH,
            );
            c.next_variant += 1;
            let Some(foot) = self.reach_foot(c, parent, r) else {
                c.next_variant = (r + 1) * VARIANTS_PER_REACH;
                continue;
            };
            let target = if o == 0 {
                foot.truncate()
            } else {
                let (a, b) = (parent.feet[c.edge], parent.feet[(c.edge + 1) % 3]);
                let out = (foot - (a + b) / 2.0).truncate().normalize_or_zero();
                let turn = std::f64::consts::TAU * (o - 1) as f64 / OFFSET_DIRECTIONS as f64;
                foot.truncate() + DVec2::from_angle(turn).rotate(out) * margin
            };
            if let Some(f) = self.distort(foot, target, margin) {
                return Some(f);
            }
        }
        None
    }

    /// `foot` moved `margin` metres toward `target` in the ground plane and put back on the
    /// terrain; `None` off the terrain or on excluded ground.
    pub fn distort(&self, foot: DVec3, target: DVec2, margin: f64) -> Option<DVec3> {
        let d = target - foot.truncate();
        let len = d.length();
        let q = if len > 1e-12 {
            foot.truncate() + d * (margin.min(len) / len)
        } else {
            foot.truncate()
        };
        let s = self.validity.terrain.surface_at(q.x, q.y)?;
        s.class.is_standable().then(|| DVec3::from_array(s.p))
    }

    /// True when the roll from `parent` onto `foot` (node `node`) passes a stance no motion
    /// can make valid: with four feet down (the primitive's transient phase) a margin among
    /// the feet alone is violated, such as the angle at a pivot between the members to the
    /// old and the new foot (on a stair, the new foot a tread higher). Neither polygon's own
    /// pose shows it, and MPT's revision moves only the free nodes.
    fn stance_blocked(&self, parent: &Polygon, node: usize, foot: DVec3) -> bool {
        let v = &self.validity;
        let mut stance = parent.pose.clone();
        stance[node] = foot;
        let mut ground = parent.nodes.to_vec();
        ground.push(node);
        let free: Vec<usize> = (0..v.robot.n()).filter(|i| !ground.contains(i)).collect();
        geometric_margins(v.robot, v.cons, &stance, &ground, None)
            .iter()
            .any(|m| m.violated() && !touches(m, &free, v.robot.n()))
    }

    /// MakePolygon + FindPose + ConsViolation: the polygon with id `id` rolling from `parent`
    /// over `edge` onto `foot` (node `node`), or why not.
    pub fn make(
        &mut self,
        parent: &Polygon,
        edge: usize,
        foot: DVec3,
        node: usize,
        id: u32,
    ) -> Result<Result<Polygon, Rejection>, PlanError> {
        let shaped = self.shape(parent, edge, foot, node);
        self.stand(shaped, parent, edge, id)
    }

    /// [`Self::make`] of the roll `(edge, foot, node)` where a polygon of the tree may already
    /// stand (no duplicate check): a shortcut lands on ground the tree has
    /// ([`crate::shortcut`]).
    pub fn make_anywhere(
        &mut self,
        parent: &Polygon,
        (edge, foot, node): (usize, DVec3, usize),
        id: u32,
    ) -> Result<Result<Polygon, Rejection>, PlanError> {
        let shaped = self.shape_with(parent, edge, foot, node, false);
        self.stand(shaped, parent, edge, id)
    }

    /// The statics half of [`Self::make`]: the polygon `shaped` makes when it stands.
    fn stand(
        &mut self,
        shaped: Result<Shaped, Rejection>,
        parent: &Polygon,
        edge: usize,
        id: u32,
    ) -> Result<Result<Polygon, Rejection>, PlanError> {
        let s = match shaped {
            Ok(s) => s,
            Err(r) => return Ok(Err(r)),
        };
        if !self
            .force_violations(&s.pose, &s.nodes, &s.normals)?
            .is_empty()
        {
            return Ok(Err(Rejection::Constraint));
        }
        Ok(Ok(s.polygon(parent, edge, id)))
    }

    /// ConsViolation of polygon `p` as it is (its feet and pose) on this terrain: the violated
    /// margins, none when it still stands.
    pub fn violations_of(&mut self, p: &Polygon) -> Result<Vec<Margin>, PlanError> {
        match self.validity.geometry(&p.pose, &p.nodes) {
            Err(bad) => Ok(bad),
            Ok(normals) => self.force_violations(&p.pose, &p.nodes, &normals),
        }
    }

    /// The statics half of ConsViolation for `pose` on `ground` (normals `normals` under it),
    /// asked alone and counted.
    fn force_violations(
        &mut self,
        pose: &[DVec3],
        ground: &[usize],
        normals: &[DVec3],
    ) -> Result<Vec<Margin>, PlanError> {
        self.statics_calls += 1;
        let state = self
            .statics
            .forces(pose, ground, normals)
            .map_err(PlanError::Statics)?;
        Ok(self.validity.force_violations(&state))
    }

    /// [`Self::make`] for each `(edge, foot, node)` of `tries` from `parent`, in order: the
    /// polygons made, ids counting up from `next_id`, each recorded ([`Self::record`]), the
    /// same as made one by one. Their statics is asked in batches: a try near an earlier one
    /// of its batch (a duplicate once that one is made) waits for the next, which is asked
    /// only if that one was not made.
    pub fn make_many(
        &mut self,
        parent: &Polygon,
        tries: &[(usize, DVec3, usize)],
        next_id: usize,
    ) -> Result<Vec<Polygon>, PlanError> {
        let shaped: Vec<(usize, Shaped)> = tries
            .iter()
            .filter_map(|&(edge, foot, node)| {
                Some((edge, self.shape(parent, edge, foot, node).ok()?))
            })
            .collect();
        let mut answers: Vec<Option<ForceState>> = vec![None; shaped.len()];
        let mut out = Vec::new();
        let mut next = 0;
        while next < shaped.len() {
            self.ask_unshadowed(&shaped[next..], &mut answers[next..])?;
            while let Some((edge, s)) = shaped.get(next) {
                if !self.is_duplicate(s.centroid()) {
                    let Some(state) = &answers[next] else { break };
                    if self.validity.force_violations(state).is_empty() {
                        let p = s.polygon(parent, *edge, (next_id + out.len()) as u32);
                        self.record(&p);
                        out.push(p);
                    }
                }
                next += 1;
            }
        }
        Ok(out)
    }

    /// Asks, in one batch, the statics of each of `shaped` that is not yet answered, not a
    /// duplicate already, and not near an earlier one asked in this batch.
    fn ask_unshadowed(
        &mut self,
        shaped: &[(usize, Shaped)],
        answers: &mut [Option<ForceState>],
    ) -> Result<(), PlanError> {
        let mut asked: Vec<usize> = Vec::new();
        for (k, (_, s)) in shaped.iter().enumerate() {
            let c = s.centroid().truncate();
            let near =
                |&j: &usize| shaped[j].1.centroid().truncate().distance(c) < self.duplicate_radius;
            if answers[k].is_none() && !self.is_duplicate(s.centroid()) && !asked.iter().any(near) {
                asked.push(k);
            }
        }
        let mu = self.statics.mu();
        let queries: Vec<StaticsQuery> = asked.iter().map(|&k| shaped[k].1.query(mu)).collect();
        for (k, state) in asked.into_iter().zip(self.ask(&queries)?) {
            answers[k] = Some(state);
        }
        Ok(())
    }

    /// The answers to `queries`, asked in one batch (none for none) and counted in
    /// [`Self::statics_calls`]; an oracle that answers fewer or more is an error.
    pub fn ask(&mut self, queries: &[StaticsQuery]) -> Result<Vec<ForceState>, PlanError> {
        if queries.is_empty() {
            return Ok(Vec::new());
        }
        self.statics_calls += queries.len() as u64;
        let states = self
            .statics
            .forces_many(queries)
            .map_err(PlanError::Statics)?;
        if states.len() != queries.len() {
            let (a, q) = (states.len(), queries.len());
            return Err(PlanError::Statics(format!(
                "{a} statics answers to {q} questions"
            )));
        }
        Ok(states)
    }

    /// MakePolygon, FindPose and the geometric half of ConsViolation for the roll from
    /// `parent` over `edge` onto `foot` (node `node`): the polygon still to be asked its
    /// statics, or why not.
    pub fn shape(
        &self,
        parent: &Polygon,
        edge: usize,
        foot: DVec3,
        node: usize,
    ) -> Result<Shaped, Rejection> {
        self.shape_with(parent, edge, foot, node, !self.paper)
    }

    /// [`Self::shape`], the duplicate check made only when `dedup`.
    fn shape_with(
        &self,
        parent: &Polygon,
        edge: usize,
        foot: DVec3,
        node: usize,
        dedup: bool,
    ) -> Result<Shaped, Rejection> {
        let t = self.validity.terrain;
        match t.surface_at(foot.x, foot.y) {
            Some(s) if s.class.is_standable() => {}
            _ => return Err(Rejection::Ground),
        }
        let (a, b) = (edge, (edge + 1) % 3);
        let (feet, nodes) = ccw(
            [parent.feet[a], parent.feet[b], foot],
            [parent.nodes[a], parent.nodes[b], node],
        );
        let centroid = (feet[0] + feet[1] + feet[2]) / 3.0;
        let refused = (self.refusals).blocks(parent.id, centroid, self.duplicate_radius)
            || (self.refusals).blocks_roll(parent.centroid(), centroid);
        if refused || (dedup && self.is_duplicate(centroid)) {
            return Err(Rejection::Duplicate);
        }
        if !self.paper && self.stance_blocked(parent, node, foot) {
            return Err(Rejection::Constraint);
        }
        match self.fitted_pose(&feet, &nodes, self.widened) {
            (pose, Ok(normals)) => Ok(Shaped {
                feet,
                nodes,
                pose,
                normals,
            }),
            (_, Err(_)) => Err(Rejection::Constraint),
        }
    }
}

/// A polygon whose geometry holds, its statics still to be asked ([`Expander::shape`]).
pub struct Shaped {
    feet: [DVec3; 3],
    nodes: [usize; 3],
    pose: Vec<DVec3>,
    /// Unit terrain normals under `nodes`.
    normals: Vec<DVec3>,
}

impl Shaped {
    fn centroid(&self) -> DVec3 {
        (self.feet[0] + self.feet[1] + self.feet[2]) / 3.0
    }

    /// Its statics question at friction `mu`.
    pub fn query(&self, mu: f64) -> StaticsQuery {
        StaticsQuery {
            pose: self.pose.clone(),
            ground: self.nodes.to_vec(),
            normals: self.normals.clone(),
            mu,
        }
    }

    /// The polygon with id `id`, rolled from `parent` over its `edge`.
    pub fn polygon(&self, parent: &Polygon, edge: usize, id: u32) -> Polygon {
        let (a, b) = (parent.nodes[edge], parent.nodes[(edge + 1) % 3]);
        let nodes = self.nodes;
        let parent_edge = (0..3).find(|&k| {
            let e = [nodes[k], nodes[(k + 1) % 3]];
            e.contains(&a) && e.contains(&b)
        });
        Polygon {
            id,
            parent: Some(parent.id),
            feet: self.feet,
            nodes,
            parent_edge,
            pose: self.pose.clone(),
        }
    }
}

/// ExtractSequence: ids from the root to `last`.
pub fn extract_sequence(tree: &[Polygon], last: u32) -> Vec<u32> {
    let mut seq = vec![last];
    let mut cur = last;
    while let Some(p) = tree[cur as usize].parent {
        seq.push(p);
        cur = p;
    }
    seq.reverse();
    seq
}
