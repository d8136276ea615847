//! `planner-greedy`: depth-first toward the goal. From the newest polygon, roll onto the
//! successor (any edge, reach L_nom, no distortion) whose centroid is nearest the goal;
//! when a polygon has no new successor, back up to its parent.
use vtt_node::Params;
use vtt_planner::expand::Expander;
use vtt_planner::registry::{Hooks, Planner, Problem, SearchParams};
use vtt_planner::{Plan, PlanError, Polygon};

/// The planner. It declares no params of its own and reads the shared `max_iterations`.
pub struct Greedy;

impl Planner for Greedy {
    fn name(&self) -> &'static str {
        "planner-greedy"
    }

    fn summary(&self) -> &'static str {
        "template: depth-first greedy descent toward the goal, backing up at dead ends"
    }

    fn solve(
        &self,
        ex: &mut Expander,
        problem: &Problem,
        params: &Params,
        hooks: &mut Hooks,
    ) -> Result<Plan, PlanError> {
        let search =
            SearchParams::from_params(params).map_err(|e| PlanError::Params(e.to_string()))?;
        let budget = search.max_iterations;
        let goal = problem.goal;
        let root = ex.start(problem.start, goal)?;
        (hooks.on_add)(&root);
        let (mut tree, mut path, mut iterations) = (vec![root], vec![0usize], 0u64);
        while let Some(&top) = path.last() {
            let cur = tree[top].clone();
            if cur.contains_xy(goal) {
                return Ok(ex.reached(tree, cur.id, iterations));
            }
            if iterations >= budget {
                return Err(ex.unreached(false, &tree, goal, iterations));
            }
            if (hooks.stop)() {
                return Err(PlanError::Stopped);
            }
            iterations += 1;
            let mut best: Option<Polygon> = None;
            for mut c in ex.candidates(&cur) {
                let Some(foot) = ex.reach_foot(&mut c, &cur, 0) else {
                    continue;
                };
                let Ok(p) = ex.make(&cur, c.edge, foot, c.node, tree.len() as u32)? else {
                    continue;
                };
                let d = |q: &Polygon| q.centroid().truncate().distance(goal);
                if best.as_ref().is_none_or(|b| d(&p) < d(b)) {
                    best = Some(p);
                }
            }
            match best {
                Some(p) => {
                    ex.record(&p);
                    (hooks.on_add)(&p);
                    path.push(tree.len());
                    tree.push(p);
                }
                None => _ = path.pop(),
            }
        }
        Err(ex.unreached(true, &tree, goal, iterations))
    }
}
