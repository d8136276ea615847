//! The Polygon-based Random Tree search (paper Algorithm 1).
//!
//! Each iteration draws Obj_Point (uniform over the terrain, or the goal with probability
//! `mixing_factor`), takes the candidate foot nearest to it (FindNextFoot), moves it the
//! distortion margin toward Obj_Point and back onto the terrain, skips it on excluded ground,
//! and adds the polygon it makes (MakePolygon, FindPose) if its nominal pose violates no
//! constraint (ConsViolation). The search ends when a polygon contains the goal
//! (ExtractSequence), when the budget runs out ([`PlanError::Budget`]), or when every
//! successor of every polygon in the tree has been tried ([`PlanError::Exhausted`]).
//!
//! How this differs from the literal loop, giving the same kind of tree:
//! - FootGen runs once per polygon, when it is added, not over the whole tree every
//!   iteration: a polygon's candidate feet never change, so the candidate set is kept and
//!   updated incrementally (its new edges added, the used edge removed).
//! - A candidate that produced a polygon is set aside (that edge now has a child, whose own
//!   candidates take over). One that failed is retried with other Obj_Points (other
//!   distortions) `max_candidate_attempts` times, then works through its finite list of
//!   variants (every reach of FootGen, undistorted and distorted in six directions) one per
//!   selection, and is dropped when none is left. When no live candidate is left, the set-aside
//!   ones come back with their remaining variants. When those are spent too, the search is
//!   widened once (adaptation on): every polygon's candidates are made again with every reach
//!   and with fitted poses. When the widened candidates are spent, the search is exhausted.
//! - A polygon whose centroid lies within `duplicate_radius` of one already in the tree is
//!   not added (rolling around a node comes back to the same place).

use glam::DVec2;
use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};

use vtt_node::{ParamDecl, Params};

use crate::expand::{extract_sequence, Candidate, Expander};
use crate::registry::{Hooks, Planner, Problem, SearchParams};
use crate::{Plan, PlanError, Polygon};

vtt_node::params! {
    /// PRT's own parameters (the budget and distortion are [`SearchParams`]).
    pub struct PrtParams {
        /// probability that the objective point is the goal
        pub mixing_factor: f64 = 0.1, range(0.0, 1.0);
        /// distortions toward objective points a candidate foot gets before its fixed variants (other reaches and directions)
        pub max_candidate_attempts: u32 = 3, range(1, 1000);
    }
}

/// `planner-prt`: Algorithm 1 as a [`Planner`].
pub struct Prt;

impl Planner for Prt {
    fn name(&self) -> &'static str {
        "planner-prt"
    }

    fn summary(&self) -> &'static str {
        "Polygon-based Random Tree search for irregular terrain (paper Algorithm 1)"
    }

    fn params(&self) -> Vec<ParamDecl> {
        PrtParams::decls()
    }

    fn solve(
        &self,
        ex: &mut Expander,
        problem: &Problem,
        params: &Params,
        hooks: &mut Hooks,
    ) -> Result<Plan, PlanError> {
        let bad = |e: vtt_node::SdkError| PlanError::Params(e.to_string());
        let p = PrtParams::from_params(params).map_err(bad)?;
        let search = SearchParams::from_params(params).map_err(bad)?;
        let Problem { start, goal, seed } = *problem;
        plan(ex, start, goal, seed, &p, &search, hooks)
    }
}

fn unit(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Runs PRT from `start` to `goal`. `hooks.on_add` sees every polygon as it is added (the
/// start first); `hooks.stop` is polled every iteration.
pub fn plan(
    ex: &mut Expander,
    start: DVec2,
    goal: DVec2,
    seed: u64,
    params: &PrtParams,
    search: &SearchParams,
    hooks: &mut Hooks,
) -> Result<Plan, PlanError> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let root = ex.start(start, goal)?;
    (hooks.on_add)(&root);
    let (lo, hi) = ex.validity.terrain.mesh().bounds();
    let mut cands = Candidates::from(ex.candidates(&root));
    let mut used = Candidates::default();
    let mut tree = vec![root];
    let mut iterations = 0u64;
    let done = |tree: &Vec<Polygon>, last: u32, iterations, ex: &Expander| Plan {
        sequence: extract_sequence(tree, last),
        tree: tree.clone(),
        iterations,
        statics_calls: ex.statics_calls,
    };
    if tree[0].contains_xy(goal) {
        return Ok(done(&tree, 0, 0, ex));
    }
    loop {
        if cands.is_empty() {
            cands = std::mem::take(&mut used);
        }
        if cands.is_empty() && ex.widen() {
            cands = Candidates::from(
                tree.iter()
                    .flat_map(|p| ex.candidates(p))
                    .collect::<Vec<_>>(),
            );
        }
        let spent = search.spent(iterations, ex);
        if spent || cands.is_empty() {
            let exhausted = !spent;
            return Err(ex.unreached(exhausted, &tree, goal, iterations));
        }
        if (hooks.stop)() {
            return Err(PlanError::Stopped);
        }
        iterations += 1;
        let obj = if unit(&mut rng) >= params.mixing_factor {
            DVec2::new(
                lo[0] + unit(&mut rng) * (hi[0] - lo[0]),
                lo[1] + unit(&mut rng) * (hi[1] - lo[1]),
            )
        } else {
            goal
        };
        let ci = cands.nearest(obj);
        let c = &mut cands.items[ci];
        let parent = &tree[c.parent as usize];
        let foot = if c.attempts < params.max_candidate_attempts {
            c.attempts += 1;
            ex.distort(c.foot, obj, search.distortion_margin)
        } else {
            match ex.next_variant(c, parent, search.distortion_margin) {
                Some(f) => Some(f),
                None => {
                    cands.remove(ci);
                    continue;
                }
            }
        };
        let (edge, node) = (cands.items[ci].edge, cands.items[ci].node);
        let made = match foot {
            Some(foot) => ex.make(parent, edge, foot, node, tree.len() as u32)?,
            None => Err(crate::expand::Rejection::Ground),
        };
        if let Ok(p) = made {
            used.push(cands.remove(ci));
            ex.record(&p);
            (hooks.on_add)(&p);
            cands.extend(ex.candidates(&p));
            let reached = p.contains_xy(goal);
            tree.push(p);
            if reached {
                return Ok(done(&tree, tree.len() as u32 - 1, iterations, ex));
            }
        }
    }
}

/// The live candidates, with their feet in a plain array beside them: FindNextFoot scans
/// every candidate every iteration, and the scan is the planner's hottest loop.
#[derive(Default)]
struct Candidates {
    items: Vec<Candidate>,
    /// `items[i].foot` in the ground plane.
    feet: Vec<DVec2>,
}

impl From<Vec<Candidate>> for Candidates {
    fn from(items: Vec<Candidate>) -> Self {
        let feet = items.iter().map(|c| c.foot.truncate()).collect();
        Self { items, feet }
    }
}

impl Candidates {
    fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    fn remove(&mut self, i: usize) -> Candidate {
        self.feet.remove(i);
        self.items.remove(i)
    }

    fn push(&mut self, c: Candidate) {
        self.feet.push(c.foot.truncate());
        self.items.push(c);
    }

    fn extend(&mut self, cs: Vec<Candidate>) {
        cs.into_iter().for_each(|c| self.push(c));
    }

    /// FindNextFoot: the candidate nearest `obj` (the first of equals, for determinism).
    fn nearest(&self, obj: DVec2) -> usize {
        let mut best = (0, f64::INFINITY);
        for (i, f) in self.feet.iter().enumerate() {
            let d = f.distance_squared(obj);
            if d < best.1 {
                best = (i, d);
            }
        }
        best.0
    }
}
