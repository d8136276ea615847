//! A deterministic best-first (A*) baseline over the same successors as PRT.
//!
//! A successor of a polygon rolls over one of its edges (not the one toward its parent) onto
//! the FootGen foot moved by each of a few distortion offsets: none, toward the goal, and
//! sideways either way, each `distortion_margin` long; when no offset at L_nom gives a new
//! polygon, the other reaches of FootGen are tried in turn (once the search is widened). The
//! search runs first as the paper's (L_nom only); when its open list runs empty it is widened
//! once (adaptation on) and every polygon is expanded again; it is exhausted when the open
//! list runs empty after that. Cost g is the number of steps;
//! the heuristic is the remaining ground distance from the polygon's centroid to the goal
//! divided by the nominal step length L_nom / sqrt(3) (the distance between the centroids of
//! two adjacent nominal faces), scaled by `heuristic_weight` (1 keeps it admissible on flat
//! ground; larger values search greedier). Ties break by insertion order, so the search is
//! deterministic.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use glam::{DVec2, DVec3};

use vtt_node::{ParamDecl, Params};

use crate::expand::{Candidate, Expander};
use crate::registry::{Hooks, Planner, Problem, Search, SearchParams};
use crate::shortcut;
use crate::{Plan, PlanError, Polygon};

vtt_node::params! {
    /// A*'s own parameters (the budget and distortion are [`SearchParams`]).
    pub struct AstarParams {
        /// weight of remaining distance / step length
        pub heuristic_weight: f64 = 1.5, range(0.0, 100.0);
    }
}

/// `planner-astar`: the best-first baseline as a [`Planner`].
pub struct Astar;

impl Planner for Astar {
    fn name(&self) -> &'static str {
        "planner-astar"
    }

    fn summary(&self) -> &'static str {
        "deterministic best-first search over the same successors (baseline)"
    }

    fn params(&self) -> Vec<ParamDecl> {
        AstarParams::decls()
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
    ) -> Result<Box<dyn Search + 'a>, PlanError> {
        let bad = |e: vtt_node::SdkError| PlanError::Params(e.to_string());
        let p = AstarParams::from_params(params).map_err(bad)?;
        let search = SearchParams::from_params(params).map_err(bad)?;
        let s = AstarSearch::new(ex, problem.start, problem.goal, p, search, hooks)?;
        Ok(Box::new(s))
    }
}

#[derive(PartialEq)]
struct Entry {
    f: f64,
    order: u64,
    id: u32,
    g: u32,
}

impl Eq for Entry {}

impl Ord for Entry {
    fn cmp(&self, o: &Self) -> Ordering {
        // Smallest f first, then oldest.
        o.f.total_cmp(&self.f).then(o.order.cmp(&self.order))
    }
}

impl PartialOrd for Entry {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

/// Runs the best-first search from `start` to `goal` to its first sequence.
pub fn plan(
    ex: &mut Expander,
    start: DVec2,
    goal: DVec2,
    params: &AstarParams,
    search: &SearchParams,
    hooks: &mut Hooks,
) -> Result<Plan, PlanError> {
    AstarSearch::new(ex, start, goal, params.clone(), search.clone(), hooks)?.next(ex, hooks)
}

/// The search between sequences: its open list and tree.
struct AstarSearch {
    open: BinaryHeap<Entry>,
    order: u64,
    tree: Vec<Polygon>,
    g_of: Vec<u32>,
    iterations: u64,
    goal: DVec2,
    /// The nominal step between centroids, metres.
    step: f64,
    params: AstarParams,
    search: SearchParams,
}

impl AstarSearch {
    fn new(
        ex: &mut Expander,
        start: DVec2,
        goal: DVec2,
        params: AstarParams,
        search: SearchParams,
        hooks: &mut Hooks,
    ) -> Result<Self, PlanError> {
        let root = ex.start(start, goal)?;
        (hooks.on_add)(&root);
        let mut s = Self {
            open: BinaryHeap::new(),
            order: 0,
            tree: Vec::new(),
            g_of: vec![0],
            iterations: 0,
            goal,
            step: ex.validity.robot.config.l_nom / 3f64.sqrt(),
            params,
            search,
        };
        s.open.push(Entry {
            f: s.h(&root),
            order: 0,
            id: 0,
            g: 0,
        });
        s.tree.push(root);
        Ok(s)
    }

    /// The heuristic: remaining ground distance in nominal steps, weighted.
    fn h(&self, p: &Polygon) -> f64 {
        p.centroid().truncate().distance(self.goal) / self.step * self.params.heuristic_weight
    }

    /// Widened: every live polygon is expanded again with every reach and fitted poses.
    fn reopen(&mut self, ex: &Expander) {
        for (id, p) in self.tree.iter().enumerate() {
            if ex.refusals.is_dead(id as u32) {
                continue;
            }
            self.order += 1;
            let g = self.g_of[id];
            self.open.push(Entry {
                f: g as f64 + self.h(p),
                order: self.order,
                id: id as u32,
                g,
            });
        }
    }
}

impl AstarSearch {
    /// `plan` shortened ([`shortcut::shorten`]), its branch taken into the tree and the open
    /// list.
    fn shorten(
        &mut self,
        ex: &mut Expander,
        plan: Plan,
        hooks: &mut Hooks,
    ) -> Result<Plan, PlanError> {
        let plan = shortcut::shorten(ex, plan, self.goal, &self.search, hooks)?;
        for p in &plan.tree[self.tree.len()..] {
            let g = self.g_of[p.parent.expect("a branch polygon has a parent") as usize] + 1;
            self.order += 1;
            self.open.push(Entry {
                f: g as f64 + self.h(p),
                order: self.order,
                id: p.id,
                g,
            });
            self.g_of.push(g);
            self.tree.push(p.clone());
        }
        Ok(plan)
    }
}

impl Search for AstarSearch {
    fn tree(&self) -> &[Polygon] {
        &self.tree
    }

    fn next(&mut self, ex: &mut Expander, hooks: &mut Hooks) -> Result<Plan, PlanError> {
        let goal = self.goal;
        loop {
            let Some(e) = self.open.pop() else {
                if !ex.widen() {
                    break;
                }
                self.reopen(ex);
                continue;
            };
            if ex.refusals.is_dead(e.id) {
                continue;
            }
            let cur = self.tree[e.id as usize].clone();
            if ex.is_goal(&self.tree, &cur, goal) {
                let plan = ex.reached(self.tree.clone(), cur.id, self.iterations);
                return self.shorten(ex, plan, hooks);
            }
            if self.search.spent(self.iterations, ex) {
                return Err(ex.unreached(false, &self.tree, goal, self.iterations));
            }
            if (hooks.stop)() {
                return Err(PlanError::Stopped);
            }
            self.iterations += 1;
            let cands = ex.candidates(&cur);
            let d = self.search.distortion_margin;
            for p in successors(ex, &cur, cands, goal, d, self.tree.len())? {
                (hooks.on_add)(&p);
                self.order += 1;
                self.open.push(Entry {
                    f: (e.g + 1) as f64 + self.h(&p),
                    order: self.order,
                    id: p.id,
                    g: e.g + 1,
                });
                self.g_of.push(e.g + 1);
                self.tree.push(p);
            }
        }
        Err(ex.unreached(true, &self.tree, goal, self.iterations))
    }
}

/// The new polygons rolling from `cur` over the edges of `cands`, in their order; for each,
/// the four offsets at each reach in turn, stopping at the first reach that gives one. Ids
/// count up from `next_id`. At L_nom alone (the search not widened) every candidate's
/// offsets are one batch of statics questions; widened, each reach of each candidate is.
fn successors(
    ex: &mut Expander,
    cur: &Polygon,
    mut cands: Vec<Candidate>,
    goal: DVec2,
    d: f64,
    next_id: usize,
) -> Result<Vec<Polygon>, PlanError> {
    if ex.reach_count() == 1 {
        let tries: Vec<_> = cands
            .iter_mut()
            .flat_map(|c| offsets(ex, cur, c, 0, goal, d))
            .collect();
        return ex.make_many(cur, &tries, next_id);
    }
    let mut out = Vec::new();
    for c in &mut cands {
        for r in 0..ex.reach_count() {
            let tries = offsets(ex, cur, c, r, goal, d);
            let made = ex.make_many(cur, &tries, next_id + out.len())?;
            if !made.is_empty() {
                out.extend(made);
                break;
            }
        }
    }
    Ok(out)
}

/// The `(edge, foot, node)` tries of candidate `c` at reach index `r`: its FootGen foot moved
/// `d` toward the goal, sideways either way, or not at all, each back on standable ground.
fn offsets(
    ex: &Expander,
    cur: &Polygon,
    c: &mut Candidate,
    r: usize,
    goal: DVec2,
    d: f64,
) -> Vec<(usize, DVec3, usize)> {
    let Some(foot) = ex.reach_foot(c, cur, r) else {
        return Vec::new();
    };
    let to_goal = (goal - foot.truncate()).normalize_or_zero();
    let side = to_goal.perp();
    [DVec2::ZERO, to_goal * d, side * d, -side * d]
        .into_iter()
        .filter_map(|off| ex.distort(foot, foot.truncate() + off, d))
        .map(|f| (c.edge, f, c.node))
        .collect()
}
