//! Shortcuts along a found route. A tree search's route wanders: PRT grows toward random
//! points and A* keeps the first polygon made at a place, so the way to the goal takes
//! detours the ground does not need (on stairs, three times the rolls a straight crossing
//! takes). Once a search has found its sequence, the rolls from where the robot stands are
//! made again along the route's own footholds (the feet of its first polygon, then the foot
//! each next polygon adds, in order): depth first from the stance, each polygon rolls over any
//! of its edges onto the foothold farthest along the route that passes every check a search's
//! roll passes (standable ground, the four-foot stance rule, FindPose and ConsViolation with
//! statics), with both new ground members no shorter and no longer than the route's own rolls
//! made them (a shortcut's rolls are as far inside Table I as the search's). Those rolls become
//! a branch of the tree from the stance, and the route, when they reach the goal in fewer
//! rolls; else the route stays as found. The branch stands on ground the route stood on, so
//! it often makes a roll the route made: a refusal of one refuses every copy
//! ([`crate::refusals::Refusals::blocks_roll`]), and a shortcut makes no roll from and to
//! within `duplicate_radius` of a refused one (near a roll MPT could not make, a search's
//! own rolls are the ones to try).

use std::collections::HashSet;

use glam::DVec3;

use crate::expand::Expander;
use crate::registry::{Hooks, SearchParams};
use crate::{Plan, PlanError, Polygon};

/// `plan` (its `tree` the search's) with its route from the robot's stance replaced by
/// [`shorter`]'s branch where that takes fewer rolls: the branch's polygons are appended to
/// `plan.tree` (the search's own tree takes them from there), recorded for duplicate
/// detection and published through `hooks.on_add`; `plan.statics_calls` counts the
/// shortcut's questions. `shortcut` off, the paper's rules, or a route that does not wander
/// ([`WANDERS`]): the plan as it is.
pub fn shorten(
    ex: &mut Expander,
    mut plan: Plan,
    goal: glam::DVec2,
    search: &SearchParams,
    hooks: &mut Hooks,
) -> Result<Plan, PlanError> {
    let stance = ex.refusals.accepted.len().saturating_sub(1);
    let route = plan.sequence.get(stance..).unwrap_or_default();
    let refused = (ex.refusals.refused.iter())
        .filter(|(_, to)| ex.shortcut_made.contains(to))
        .count();
    let off = !search.shortcut || ex.paper || refused >= MOST_REFUSED;
    if off || route.len() < 3 || !wanders(ex, &plan.tree, route, goal) {
        return Ok(plan);
    }
    let branch = shorter(ex, &plan.tree, route, goal, hooks.stop)?;
    plan.statics_calls = ex.statics_calls;
    let Some(branch) = branch else {
        return Ok(plan);
    };
    plan.sequence.truncate(stance + 1);
    for p in branch {
        ex.record(&p);
        ex.shortcut_made.push(p.id);
        (hooks.on_add)(&p);
        plan.sequence.push(p.id);
        plan.tree.push(p);
    }
    Ok(plan)
}

/// True when `route` takes more than [`WANDERS`] times the rolls a straight line from its
/// first polygon's centroid to `goal` would (one per L_nom / sqrt(3), the distance between
/// two adjacent nominal faces' centroids).
fn wanders(ex: &Expander, tree: &[Polygon], route: &[u32], goal: glam::DVec2) -> bool {
    let step = ex.validity.robot.config.l_nom / 3f64.sqrt();
    let straight = tree[route[0] as usize].centroid().truncate().distance(goal) / step;
    (route.len() - 1) as f64 > WANDERS * straight.max(1.0)
}

/// A route of up to this many times the straight line's rolls is taken as it is (holes: 1.3;
/// stairs: 2 to 4).
const WANDERS: f64 = 1.5;

/// Rolls of shortcuts MPT may refuse before a search offers no more shortcuts: where the
/// ground refuses many rolls (a ditch with vertical walls), each shortcut's new rolls would be
/// refused in turn.
const MOST_REFUSED: usize = 2;

/// Rolls tried per polygon of the route before a shortcut is given up (each a FindPose and,
/// when its geometry holds, a statics question).
const TRIES_PER_STEP: usize = 2;

/// A branch from `route[0]` (ids of `tree`) to a polygon that contains `goal`, ids counting
/// on from the tree's end, in fewer rolls than `route`; `None` when none is found. Depth
/// first, the farthest foothold first, each set of three footholds stood on once.
pub fn shorter(
    ex: &mut Expander,
    tree: &[Polygon],
    route: &[u32],
    goal: glam::DVec2,
    stop: &dyn Fn() -> bool,
) -> Result<Option<Vec<Polygon>>, PlanError> {
    let (holds, band) = footholds(tree, route);
    let mut dfs = Dfs {
        holds,
        band,
        goal,
        stop,
        rolls: route.len() - 2,
        tries: TRIES_PER_STEP * route.len(),
        seen: HashSet::new(),
        first_id: tree.len() as u32,
    };
    let mut branch = Vec::new();
    let found = dfs.extend(ex, &tree[route[0] as usize], [0, 1, 2], &mut branch)?;
    Ok(found.then_some(branch))
}

/// The search for a shortcut.
struct Dfs<'a> {
    /// The route's footholds in order, metres, world frame.
    holds: Vec<DVec3>,
    goal: glam::DVec2,
    /// The route's shortest and longest new ground member, metres.
    band: [f64; 2],
    stop: &'a dyn Fn() -> bool,
    /// Most rolls a branch may take.
    rolls: usize,
    /// Rolls left to try.
    tries: usize,
    /// Sets of footholds stood on (sorted indices into `holds`).
    seen: HashSet<[usize; 3]>,
    /// Id of the branch's first polygon.
    first_id: u32,
}

impl Dfs<'_> {
    /// True when `branch`, which ends at `cur` (standing on footholds `on`, one per foot),
    /// extends to the goal; `branch` is then the whole shortcut.
    fn extend(
        &mut self,
        ex: &mut Expander,
        cur: &Polygon,
        on: [usize; 3],
        branch: &mut Vec<Polygon>,
    ) -> Result<bool, PlanError> {
        if !branch.is_empty() && cur.contains_xy(self.goal) {
            return Ok(true);
        }
        if branch.len() >= self.rolls || self.tries == 0 {
            return Ok(false);
        }
        if (self.stop)() {
            return Err(PlanError::Stopped);
        }
        let at = on.into_iter().max().expect("three feet");
        for t in (at + 1..self.holds.len()).rev() {
            for edge in 0..3 {
                let (a, b) = (edge, (edge + 1) % 3);
                let mut key = [on[a], on[b], t];
                key.sort_unstable();
                if self.tries == 0 {
                    return Ok(false);
                }
                if self.seen.contains(&key) {
                    continue;
                }
                let id = self.first_id + branch.len() as u32;
                let Some(p) = self.roll(ex, cur, edge, self.holds[t], id)? else {
                    continue;
                };
                self.seen.insert(key);
                let next = p.feet.map(|f| match f {
                    f if f == self.holds[t] => t,
                    f if f == cur.feet[a] => on[a],
                    _ => on[b],
                });
                branch.push(p.clone());
                if self.extend(ex, &p, next, branch)? {
                    return Ok(true);
                }
                branch.pop();
            }
        }
        Ok(false)
    }

    /// The polygon (id `id`) rolling `cur` over `edge` onto `foot`, when it holds; a try spent
    /// when its feet span the roll.
    fn roll(
        &mut self,
        ex: &mut Expander,
        cur: &Polygon,
        edge: usize,
        foot: DVec3,
        id: u32,
    ) -> Result<Option<Polygon>, PlanError> {
        let (a, b, c) = (edge, (edge + 1) % 3, (edge + 2) % 3);
        if !spans([cur.feet[a], cur.feet[b], cur.feet[c]], foot, self.band) {
            return Ok(None);
        }
        let Some(node) = ex.landing_node(cur, edge) else {
            return Ok(None);
        };
        let to = (cur.feet[a] + cur.feet[b] + foot) / 3.0;
        if (ex.refusals).near_refused(cur.centroid(), to, ex.duplicate_radius) {
            return Ok(None);
        }
        self.tries -= 1;
        Ok(ex.make_anywhere(cur, (edge, foot, node), id)?.ok())
    }
}

/// The feet of `route[0]`, then the foot each next polygon of `route` adds; and the
/// shortest and longest ground member a roll of `route` made (new foot to the edge's feet),
/// metres.
fn footholds(tree: &[Polygon], route: &[u32]) -> (Vec<DVec3>, [f64; 2]) {
    let mut holds = tree[route[0] as usize].feet.to_vec();
    let mut band = [f64::INFINITY, 0.0];
    for w in route.windows(2) {
        let (from, to) = (&tree[w[0] as usize], &tree[w[1] as usize]);
        let Some(&new) = to.feet.iter().find(|f| !from.feet.contains(f)) else {
            continue;
        };
        for l in to
            .feet
            .iter()
            .filter(|&&f| f != new)
            .map(|f| f.distance(new))
        {
            band = [band[0].min(l), band[1].max(l)];
        }
        holds.push(new);
    }
    (holds, band)
}

/// True when foot `f` can land rolling over edge `a`-`b` away from `c` as the route's rolls
/// land: across the edge in the ground plane, its two new ground members (`f` to `a`, `f` to
/// `b`) within `band` (metres, the route's own shortest and longest).
fn spans([a, b, c]: [DVec3; 3], f: DVec3, band: [f64; 2]) -> bool {
    let e = (b - a).truncate();
    let side = |p: DVec3| e.perp_dot((p - a).truncate());
    let fits = |l: f64| l >= band[0] && l <= band[1];
    side(c) * side(f) < 0.0 && fits(f.distance(a)) && fits(f.distance(b))
}
