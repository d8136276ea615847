//! `planner-prt` with `mode = "paper"`: Algorithm 1 line by line, beside vtt's PRT
//! ([`crate::prt`]) so that what each of vtt's departures buys can be measured.
//!
//! Every iteration draws Obj_Point (uniform over the terrain, or the goal with probability
//! `mixing_factor`), takes the foot of Foot_set nearest to it (FindNextFoot) and moves it the
//! distortion margin toward Obj_Point; a foot on excluded ground (or off the terrain) ends the
//! iteration; otherwise MakePolygon, FindPose and ConsViolation decide whether the polygon is
//! added, and a polygon holding the goal ends the search. As the paper writes it: Foot_set is
//! FootGen at L_nom over the whole tree (kept as the tree grows, which gives the same set),
//! a foot that made a polygon stays in it, no polygon is a duplicate of another, the nominal
//! pose may use the whole friction cone, no four-foot stance rule, no fitted poses, the start
//! is the nominal face around the start point and the goal is not checked before the search
//! ([`Expander::as_paper`]). The loop `while Reach_Goal == False` has no other end: the search
//! ends when the budget is spent, or when Foot_set is empty (a start with no foot at all).
//!
//! After MPT refuses a step, the search goes on as vtt's does (the feet of dead polygons
//! dropped, the route from where the robot stands): the paper plans once.

use glam::DVec2;
use rand_chacha::ChaCha8Rng;
use rand_core::SeedableRng;

use crate::expand::Expander;
use crate::prt::{objective, Candidates, PrtParams};
use crate::registry::{self, Hooks, Problem, SearchParams};
use crate::{Plan, PlanError, Polygon};

/// Algorithm 1's state between sequences.
pub struct PaperSearch {
    rng: ChaCha8Rng,
    /// Foot_set: FootGen of every polygon in the tree.
    feet: Candidates,
    tree: Vec<Polygon>,
    iterations: u64,
    goal: DVec2,
    /// The terrain's bounds, where Obj_Point is drawn.
    bounds: ([f64; 3], [f64; 3]),
    mixing_factor: f64,
    search: SearchParams,
}

impl PaperSearch {
    /// InitTree: the start polygon, with the expander switched to the paper's rules.
    pub fn new(
        ex: &mut Expander,
        problem: &Problem,
        params: PrtParams,
        search: SearchParams,
        hooks: &mut Hooks,
    ) -> Result<Self, PlanError> {
        ex.as_paper();
        let root = ex.start(problem.start, problem.goal)?;
        (hooks.on_add)(&root);
        Ok(Self {
            rng: ChaCha8Rng::seed_from_u64(problem.seed),
            feet: Candidates::from(ex.candidates(&root)),
            tree: vec![root],
            iterations: 0,
            goal: problem.goal,
            bounds: ex.validity.terrain.bounds(),
            mixing_factor: params.mixing_factor,
            search,
        })
    }

    /// One pass of the loop's body; `Some` when the search ends.
    fn iterate(&mut self, ex: &mut Expander, hooks: &mut Hooks) -> Option<Result<Plan, PlanError>> {
        let spent = self.search.spent(self.iterations, ex);
        if spent || self.feet.is_empty() {
            return Some(Err(ex.unreached(
                !spent,
                &self.tree,
                self.goal,
                self.iterations,
            )));
        }
        if (hooks.stop)() {
            return Some(Err(PlanError::Stopped));
        }
        self.iterations += 1;
        let obj = objective(&mut self.rng, self.bounds, self.goal, self.mixing_factor);
        let c = &self.feet.items[self.feet.nearest(obj)];
        let foot = ex.distort(c.foot, obj, self.search.distortion_margin)?;
        let parent = &self.tree[c.parent as usize];
        let id = self.tree.len() as u32;
        let p = match ex.make(parent, c.edge, foot, c.node, id) {
            Err(e) => return Some(Err(e)),
            Ok(made) => made.ok()?,
        };
        (hooks.on_add)(&p);
        self.feet.extend(ex.candidates(&p));
        self.tree.push(p);
        let last = &self.tree[id as usize];
        let reached = ex.is_goal(&self.tree, last, self.goal);
        reached.then(|| Ok(ex.reached(self.tree.clone(), id, self.iterations)))
    }
}

impl registry::Search for PaperSearch {
    fn tree(&self) -> &[Polygon] {
        &self.tree
    }

    fn next(&mut self, ex: &mut Expander, hooks: &mut Hooks) -> Result<Plan, PlanError> {
        self.feet.retain_alive(ex);
        loop {
            if let Some(end) = self.iterate(ex, hooks) {
                return end;
            }
        }
    }
}
