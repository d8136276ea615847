//! A deterministic best-first (A*) baseline over the same successors as PRT.
//!
//! A successor of a polygon rolls over one of its edges (not the one toward its parent) onto
//! the FootGen foot moved by each of a few distortion offsets: none, toward the goal, and
//! sideways either way, each `distortion_margin` long. Cost g is the number of steps;
//! the heuristic is the remaining ground distance from the polygon's centroid to the goal
//! divided by the nominal step length L_nom / sqrt(3) (the distance between the centroids of
//! two adjacent nominal faces), scaled by `heuristic_weight` (1 keeps it admissible on flat
//! ground; larger values search greedier). Ties break by insertion order, so the search is
//! deterministic.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use glam::DVec2;

use crate::expand::{extract_sequence, Expander};
use crate::{Plan, PlanError, Polygon};

/// A* parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct AstarParams {
    /// Length of each distortion offset, metres.
    pub distortion_margin: f64,
    /// Weight of the heuristic.
    pub heuristic_weight: f64,
    /// Expansion budget.
    pub max_iterations: u64,
    /// Wall-clock budget, seconds.
    pub max_seconds: f64,
}

impl Default for AstarParams {
    fn default() -> Self {
        Self {
            distortion_margin: 0.2,
            heuristic_weight: 1.5,
            max_iterations: 200_000,
            max_seconds: 60.0,
        }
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
    on_add: &mut dyn FnMut(&Polygon),
    stop: &dyn Fn() -> bool,
) -> Result<Plan, PlanError> {
    let step = ex.validity.robot.config.l_nom / 3f64.sqrt();
    let h = |p: &Polygon| p.centroid().truncate().distance(goal) / step * params.heuristic_weight;
    let root = ex.start(start, goal)?;
    on_add(&root);
    let mut open = BinaryHeap::new();
    let mut order = 0u64;
    open.push(Entry {
        f: h(&root),
        order,
        id: 0,
        g: 0,
    });
    let mut tree = vec![root];
    let mut iterations = 0u64;
    while let Some(e) = open.pop() {
        let cur = tree[e.id as usize].clone();
        if cur.contains_xy(goal) {
            return Ok(Plan {
                sequence: extract_sequence(&tree, cur.id),
                tree,
                iterations,
                statics_calls: ex.statics_calls,
            });
        }
        if iterations >= params.max_iterations || ex.elapsed() >= params.max_seconds {
            break;
        }
        if stop() {
            return Err(PlanError::Stopped);
        }
        iterations += 1;
        for c in ex.candidates(&cur) {
            let to_goal = (goal - c.foot.truncate()).normalize_or_zero();
            let side = to_goal.perp();
            let d = params.distortion_margin;
            for off in [DVec2::ZERO, to_goal * d, side * d, -side * d] {
                let target = c.foot.truncate() + off;
                let Some(foot) = ex.distort(c.foot, target, d) else {
                    continue;
                };
                if let Ok(p) = ex.make(&cur, c.edge, foot, c.node, tree.len() as u32)? {
                    ex.record(&p);
                    on_add(&p);
                    order += 1;
                    open.push(Entry {
                        f: (e.g + 1) as f64 + h(&p),
                        order,
                        id: p.id,
                        g: e.g + 1,
                    });
                    tree.push(p);
                }
            }
        }
    }
    let nearest_m = tree
        .iter()
        .map(|p| p.centroid().truncate().distance(goal))
        .fold(f64::INFINITY, f64::min);
    Err(PlanError::Budget {
        iterations,
        seconds: ex.elapsed(),
        tree: tree.len(),
        nearest_m,
    })
}
