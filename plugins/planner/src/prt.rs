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

use std::rc::Rc;

use glam::DVec2;
use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};

use vtt_node::{ParamDecl, Params};

use crate::expand::{Candidate, Expander, Marks};
use crate::lookahead::Ahead;
use crate::paper::PaperSearch;
use crate::registry::{self, Hooks, Planner, Problem, SearchParams};
use crate::shortcut;
use crate::{Plan, PlanError, Polygon};

vtt_node::params! {
    /// PRT's own parameters (the budget and distortion are [`SearchParams`]).
    pub struct PrtParams {
        /// probability that the objective point is the goal
        pub mixing_factor: f64 = 0.1, range(0.0, 1.0);
        /// distortions toward objective points a candidate foot gets before its fixed variants (other reaches and directions)
        pub max_candidate_attempts: u32 = 3, range(1, 1000);
        /// most statics questions guessed to stand before they are asked in one batch (1: each asked before the search goes on; the plan is the same)
        pub statics_lookahead: u32 = 8, range(1, 128);
        /// "vtt": the search with vtt's departures from the paper (docs/choices.md); "paper": Algorithm 1 as written (crate::paper)
        pub mode: String = String::from("vtt"), choices["vtt", "paper"];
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
        self.search(ex, problem, params, hooks)?.next(ex, hooks)
    }

    fn search<'a>(
        &'a self,
        ex: &mut Expander,
        problem: &Problem,
        params: &Params,
        hooks: &mut Hooks,
    ) -> Result<Box<dyn registry::Search + 'a>, PlanError> {
        let bad = |e: vtt_node::SdkError| PlanError::Params(e.to_string());
        let p = PrtParams::from_params(params).map_err(bad)?;
        let search = SearchParams::from_params(params).map_err(bad)?;
        searcher(ex, problem, p, search, hooks)
    }
}

/// The search `params.mode` names: vtt's PRT or the paper's.
fn searcher(
    ex: &mut Expander,
    problem: &Problem,
    params: PrtParams,
    search: SearchParams,
    hooks: &mut Hooks,
) -> Result<Box<dyn registry::Search>, PlanError> {
    match params.mode.as_str() {
        "vtt" => Ok(Box::new(PrtSearch::new(
            ex, problem, params, search, hooks,
        )?)),
        "paper" => Ok(Box::new(PaperSearch::new(
            ex, problem, params, search, hooks,
        )?)),
        other => Err(PlanError::Params(format!(
            "mode: {other:?} is neither \"vtt\" nor \"paper\""
        ))),
    }
}

fn unit(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Runs PRT (in `params.mode`) from `start` to `goal` to its first sequence. `hooks.on_add` sees every polygon
/// as it is added (the start first); `hooks.stop` is polled every iteration. Statics is asked
/// ahead of need ([`crate::lookahead`]): the tree, sequence and iterations are those of asking
/// one by one.
pub fn plan(
    ex: &mut Expander,
    start: DVec2,
    goal: DVec2,
    seed: u64,
    params: &PrtParams,
    search: &SearchParams,
    hooks: &mut Hooks,
) -> Result<Plan, PlanError> {
    let problem = Problem { start, goal, seed };
    searcher(ex, &problem, params.clone(), search.clone(), hooks)?.next(ex, hooks)
}

/// PRT between sequences: the search state and what no iteration changes.
struct PrtSearch {
    s: Search,
    goal: DVec2,
    /// The terrain's bounds, where Obj_Point is drawn.
    bounds: ([f64; 3], [f64; 3]),
    params: PrtParams,
    search: SearchParams,
    /// No sequence has been asked for yet.
    first: bool,
}

impl PrtSearch {
    fn new(
        ex: &mut Expander,
        problem: &Problem,
        params: PrtParams,
        search: SearchParams,
        hooks: &mut Hooks,
    ) -> Result<Self, PlanError> {
        let root = ex.start(problem.start, problem.goal)?;
        (hooks.on_add)(&root);
        let s = Search {
            rng: ChaCha8Rng::seed_from_u64(problem.seed),
            cands: Candidates::from(ex.candidates(&root)),
            used: Candidates::default(),
            tree: vec![root],
            iterations: 0,
        };
        Ok(Self {
            s,
            goal: problem.goal,
            bounds: ex.validity.terrain.bounds(),
            params,
            search,
            first: true,
        })
    }
}

impl registry::Search for PrtSearch {
    fn tree(&self) -> &[Polygon] {
        &self.s.tree
    }

    fn next(&mut self, ex: &mut Expander, hooks: &mut Hooks) -> Result<Plan, PlanError> {
        let plan = self.find(ex, hooks)?;
        let plan = shortcut::shorten(ex, plan, self.goal, &self.search, hooks)?;
        let s = &mut self.s;
        // The branch's polygons are the tree's like any other: their candidates too.
        for p in &plan.tree[s.tree.len()..] {
            s.cands.extend(ex.candidates(p));
            s.tree.push(p.clone());
        }
        Ok(plan)
    }
}

impl PrtSearch {
    /// Searches on to the next sequence, as the tree has it.
    fn find(&mut self, ex: &mut Expander, hooks: &mut Hooks) -> Result<Plan, PlanError> {
        let s = &mut self.s;
        if std::mem::take(&mut self.first) && ex.is_goal(&s.tree, &s.tree[0], self.goal) {
            return Ok(ex.reached(s.tree.clone(), 0, 0));
        }
        s.cands.retain_alive(ex);
        s.used.retain_alive(ex);
        let run = Run {
            goal: self.goal,
            bounds: self.bounds,
            params: &self.params,
            search: &self.search,
        };
        let mut ahead = Ahead::default();
        // Guesses per batch: halved after a wrong one, doubled after a batch that held, up to
        // `statics_lookahead`, so that ground where many poses fail wastes few questions.
        let most = self.params.statics_lookahead.max(1) as usize;
        let mut window = most;
        loop {
            let end = run.iterate(s, ex, &mut ahead, hooks);
            if matches!(end, Some(Err(PlanError::Stopped))) {
                return Err(PlanError::Stopped);
            }
            if ahead.outstanding() == 0 {
                match end {
                    Some(end) => return end,
                    None => continue,
                }
            }
            if end.is_none() && ahead.outstanding() < window {
                continue;
            }
            match ahead.settle(ex, hooks.on_add)? {
                Some(back) => {
                    s.go_back(back, ex);
                    window = (window / 2).max(1);
                }
                None => {
                    window = (window * 2).min(most);
                    if let Some(end) = end {
                        return end.map(|plan| Plan {
                            statics_calls: ex.statics_calls,
                            ..plan
                        });
                    }
                }
            }
        }
    }
}

/// Everything one iteration changes.
struct Search {
    rng: ChaCha8Rng,
    /// Live candidates.
    cands: Candidates,
    /// Candidates set aside after making a polygon.
    used: Candidates,
    tree: Vec<Polygon>,
    iterations: u64,
}

/// The search at the start of an iteration, to go back to (the tree only grows: its length).
struct Back {
    rng: ChaCha8Rng,
    cands: Candidates,
    used: Candidates,
    tree_len: usize,
    iterations: u64,
    marks: Marks,
}

/// What an iteration keeps of the search as it found it, to make a [`Back`] only when asked.
struct Start {
    rng: ChaCha8Rng,
    iterations: u64,
    marks: Marks,
    /// All candidates, when the iteration is to refill them.
    whole: Option<(Candidates, Candidates)>,
}

impl Start {
    /// The search before the iteration, from `s` as it is now: the candidates copied, with
    /// candidate `ci` as it was (`unchanged`), or all of them as they were when refilled.
    fn back(self, s: &Search, ci: usize, unchanged: Rc<Candidate>) -> Back {
        let (cands, used) = self.whole.unwrap_or_else(|| {
            let mut cands = s.cands.clone();
            cands.items[ci] = unchanged;
            (cands, s.used.clone())
        });
        Back {
            rng: self.rng,
            cands,
            used,
            tree_len: s.tree.len(),
            iterations: self.iterations,
            marks: self.marks,
        }
    }
}

impl Search {
    /// When no candidate is live: the set-aside ones come back, and when those are spent
    /// too, the search is widened (once) to every polygon's candidates again.
    fn refill(&mut self, ex: &mut Expander) {
        if self.cands.is_empty() {
            self.cands = std::mem::take(&mut self.used);
        }
        if self.cands.is_empty() && ex.widen() {
            let all: Vec<Candidate> = (self.tree.iter())
                .filter(|p| !ex.refusals.is_dead(p.id))
                .flat_map(|p| ex.candidates(p))
                .collect();
            self.cands = Candidates::from(all);
        }
    }

    fn go_back(&mut self, back: Back, ex: &mut Expander) {
        self.rng = back.rng;
        self.cands = back.cands;
        self.used = back.used;
        self.tree.truncate(back.tree_len);
        self.iterations = back.iterations;
        ex.restore(back.marks);
    }
}

/// What no iteration changes.
struct Run<'a> {
    goal: DVec2,
    /// The terrain's bounds, where Obj_Point is drawn.
    bounds: ([f64; 3], [f64; 3]),
    params: &'a PrtParams,
    search: &'a SearchParams,
}

impl Run<'_> {
    /// One iteration of Algorithm 1 on `s`; `Some` when the search ends. A statics answer
    /// `ahead` does not know is guessed, with the search as it was before this iteration to
    /// go back to ([`Start::back`], copied only then).
    fn iterate(
        &self,
        s: &mut Search,
        ex: &mut Expander,
        ahead: &mut Ahead<Back>,
        hooks: &mut Hooks,
    ) -> Option<Result<Plan, PlanError>> {
        let start = Start {
            rng: s.rng.clone(),
            iterations: s.iterations,
            marks: ex.marks(),
            whole: s
                .cands
                .is_empty()
                .then(|| (s.cands.clone(), s.used.clone())),
        };
        s.refill(ex);
        let spent = self.search.spent(s.iterations, ex);
        if spent || s.cands.is_empty() {
            return Some(Err(ex.unreached(!spent, &s.tree, self.goal, s.iterations)));
        }
        if (hooks.stop)() {
            return Some(Err(PlanError::Stopped));
        }
        s.iterations += 1;
        let obj = self.objective(&mut s.rng);
        let ci = s.cands.nearest(obj);
        let unchanged = Rc::clone(&s.cands.items[ci]);
        let c = Rc::make_mut(&mut s.cands.items[ci]);
        let parent = &s.tree[c.parent as usize];
        let margin = self.search.distortion_margin;
        let foot = if c.attempts < self.params.max_candidate_attempts {
            c.attempts += 1;
            ex.distort(c.foot, obj, margin)
        } else {
            let Some(f) = ex.next_variant(c, parent, margin) else {
                s.cands.remove(ci);
                return None;
            };
            Some(f)
        };
        let (edge, node) = (c.edge, c.node);
        let shaped = foot.and_then(|foot| ex.shape(parent, edge, foot, node).ok())?;
        let q = shaped.query(ex.statics.mu());
        if !ahead.stands(ex, q, || start.back(s, ci, unchanged)) {
            return None;
        }
        let p = shaped.polygon(parent, edge, s.tree.len() as u32);
        s.used.push(s.cands.remove(ci));
        ex.record(&p);
        ahead.add(&p, hooks.on_add);
        s.cands.extend(ex.candidates(&p));
        s.tree.push(p);
        let last = s.tree.len() - 1;
        let reached = ex.is_goal(&s.tree, &s.tree[last], self.goal);
        reached.then(|| Ok(ex.reached(s.tree.clone(), last as u32, s.iterations)))
    }

    fn objective(&self, rng: &mut ChaCha8Rng) -> DVec2 {
        objective(rng, self.bounds, self.goal, self.params.mixing_factor)
    }
}

/// Obj_Point: uniform over the terrain's `bounds`, or `goal` with probability `mixing`.
pub(crate) fn objective(
    rng: &mut ChaCha8Rng,
    (lo, hi): ([f64; 3], [f64; 3]),
    goal: DVec2,
    mixing: f64,
) -> DVec2 {
    if unit(rng) >= mixing {
        DVec2::new(
            lo[0] + unit(rng) * (hi[0] - lo[0]),
            lo[1] + unit(rng) * (hi[1] - lo[1]),
        )
    } else {
        goal
    }
}

/// The live candidates, with their feet in a plain array beside them: FindNextFoot scans
/// every candidate every iteration, and the scan is the planner's hottest loop. Shared, so
/// that a copy kept to go back to ([`Back`]) costs no candidate copies; one is copied when
/// it changes while shared.
#[derive(Default, Clone)]
pub(crate) struct Candidates {
    pub(crate) items: Vec<Rc<Candidate>>,
    /// `items[i].foot` in the ground plane.
    feet: Vec<DVec2>,
}

impl From<Vec<Candidate>> for Candidates {
    fn from(items: Vec<Candidate>) -> Self {
        let feet = items.iter().map(|c| c.foot.truncate()).collect();
        let items = items.into_iter().map(Rc::new).collect();
        Self { items, feet }
    }
}

impl Candidates {
    pub(crate) fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// Drops the candidates of polygons a refusal made dead.
    pub(crate) fn retain_alive(&mut self, ex: &Expander) {
        let alive: Vec<bool> = (self.items.iter())
            .map(|c| !ex.refusals.is_dead(c.parent))
            .collect();
        let mut k = alive.iter();
        self.items.retain(|_| *k.next().expect("one per item"));
        let mut k = alive.iter();
        self.feet.retain(|_| *k.next().expect("one per foot"));
    }

    fn remove(&mut self, i: usize) -> Rc<Candidate> {
        self.feet.remove(i);
        self.items.remove(i)
    }

    fn push(&mut self, c: Rc<Candidate>) {
        self.feet.push(c.foot.truncate());
        self.items.push(c);
    }

    pub(crate) fn extend(&mut self, cs: Vec<Candidate>) {
        cs.into_iter().for_each(|c| self.push(Rc::new(c)));
    }

    /// FindNextFoot: the candidate nearest `obj` (the first of equals, for determinism).
    pub(crate) fn nearest(&self, obj: DVec2) -> usize {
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
