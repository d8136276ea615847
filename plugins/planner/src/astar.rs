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
use crate::registry::{Hooks, Planner, Problem, SearchParams};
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
        let bad = |e: vtt_node::SdkError| PlanError::Params(e.to_string());
        let p = AstarParams::from_params(params).map_err(bad)?;
        let search = SearchParams::from_params(params).map_err(bad)?;
        plan(ex, problem.start, problem.goal, &p, &search, hooks)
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

/// Runs the best-first search from `start` to `goal`.
pub fn plan(
    ex: &mut Expander,
    start: DVec2,
    goal: DVec2,
    params: &AstarParams,
    search: &SearchParams,
    hooks: &mut Hooks,
) -> Result<Plan, PlanError> {
    let step = ex.validity.robot.config.l_nom / 3f64.sqrt();
    let h = |p: &Polygon| p.centroid().truncate().distance(goal) / step * params.heuristic_weight;
    let root = ex.start(start, goal)?;
    (hooks.on_add)(&root);
    let mut open = BinaryHeap::new();
    let mut order = 0u64;
    open.push(Entry {
        f: h(&root),
        order,
        id: 0,
        g: 0,
    });
    let mut tree = vec![root];
    let mut g_of = vec![0u32];
    let mut iterations = 0u64;
    loop {
        let Some(e) = open.pop() else {
            if !ex.widen() {
                break;
            }
            // Widened: every polygon is expanded again with every reach and fitted poses.
            for (id, p) in tree.iter().enumerate() {
                order += 1;
                let g = g_of[id];
                open.push(Entry {
                    f: g as f64 + h(p),
                    order,
                    id: id as u32,
                    g,
                });
            }
            continue;
        };
        let cur = tree[e.id as usize].clone();
        if cur.contains_xy(goal) {
            return Ok(ex.reached(tree, cur.id, iterations));
        }
        if search.spent(iterations, ex) {
            return Err(ex.unreached(false, &tree, goal, iterations));
        }
        if (hooks.stop)() {
            return Err(PlanError::Stopped);
        }
        iterations += 1;
        let cands = ex.candidates(&cur);
        for p in successors(ex, &cur, cands, goal, search.distortion_margin, tree.len())? {
            (hooks.on_add)(&p);
            order += 1;
            open.push(Entry {
                f: (e.g + 1) as f64 + h(&p),
                order,
                id: p.id,
                g: e.g + 1,
            });
            g_of.push(e.g + 1);
            tree.push(p);
        }
    }
    Err(ex.unreached(true, &tree, goal, iterations))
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
