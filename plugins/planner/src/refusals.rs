//! The steps MPT refused, and the routes a replanning search may still send.
//!
//! A refused step S_k -> S_k+1 is a tree transition. When S_k+1 is the child of S_k, its whole
//! subtree is dead: no candidate of a dead polygon is extended, dead polygons are forgotten for
//! duplicate detection (another parent may reach the same ground), and a new child of S_k
//! within `duplicate_radius` of the refused one is not made. When S_k+1 is the parent of S_k
//! (a step back up the tree, which a route after a refusal may take), only that direction is
//! forbidden.
//!
//! A roll the tree holds twice (a shortcut's branch stands where the route stood,
//! [`crate::shortcut`]) is one roll: refusing one refuses every copy, by the centroids of its
//! two polygons ([`SAME_ROLL`]).
//!
//! The robot stands on S_k when the planner replans: the new sequence is the accepted part
//! S_0..S_k followed by the tree path from S_k to the new goal polygon, up to the lowest common
//! ancestor (rolling back over edges it rolled forward) and down ([`Refusals::route`]).

use glam::DVec3;

use crate::Polygon;

/// Two rolls whose polygons' centroids lie this close are the same roll, metres.
pub const SAME_ROLL: f64 = 1e-3;

/// True when centroids `a` and `b` lie within `radius` of each other in the ground plane.
fn near(a: DVec3, b: DVec3, radius: f64) -> bool {
    a.truncate().distance(b.truncate()) < radius
}

/// What MPT refused so far.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Refusals {
    /// Refused transitions (from, to), tree ids, in the order refused.
    pub refused: Vec<(u32, u32)>,
    /// `dead[i]`: polygon i lies in the subtree of a refused child (ids past the end: alive).
    dead: Vec<bool>,
    /// Refused children as (parent id, centroid).
    children: Vec<(u32, DVec3)>,
    /// Every refused roll as (from, to) centroids.
    rolls: Vec<(DVec3, DVec3)>,
    /// The part of the sequence in force MPT accepted, ids, start first: the robot stands on
    /// its last polygon.
    pub accepted: Vec<u32>,
}

impl Refusals {
    /// True before the first refusal.
    pub fn is_empty(&self) -> bool {
        self.refused.is_empty()
    }

    /// True when polygon `id` lies in a refused child's subtree.
    pub fn is_dead(&self, id: u32) -> bool {
        self.dead.get(id as usize).copied().unwrap_or(false)
    }

    /// True when a child of `parent` with centroid `c` would be a refused one again (within
    /// `radius`, metres, in the ground plane).
    pub fn blocks(&self, parent: u32, c: DVec3, radius: f64) -> bool {
        self.children
            .iter()
            .any(|&(p, q)| p == parent && q.truncate().distance(c.truncate()) < radius)
    }

    /// True when the roll from a polygon with centroid `from` onto one with centroid `to` is
    /// one refused already, wherever in the tree it was made (both centroids within
    /// [`SAME_ROLL`]): the tree holds the same roll twice where a shortcut
    /// ([`crate::shortcut`]) made its polygons again.
    pub fn blocks_roll(&self, from: DVec3, to: DVec3) -> bool {
        self.near_refused(from, to, SAME_ROLL)
    }

    /// True when a refused roll went from within `radius` of centroid `from` to within
    /// `radius` of centroid `to` (metres, in the ground plane).
    pub fn near_refused(&self, from: DVec3, to: DVec3, radius: f64) -> bool {
        (self.rolls.iter()).any(|&(f, t)| near(f, from, radius) && near(t, to, radius))
    }

    /// Records the refusal of `from -> to` of `tree`, with `accepted` the accepted part of the
    /// sequence (ending with `from`); the polygons that became dead, or why the transition is
    /// not one of the tree's.
    pub fn refuse(
        &mut self,
        tree: &[Polygon],
        from: u32,
        to: u32,
        accepted: Vec<u32>,
    ) -> Result<Vec<u32>, String> {
        let parent_of = |id: u32| tree.get(id as usize).and_then(|p| p.parent);
        if tree.get(from as usize).is_none() || tree.get(to as usize).is_none() {
            return Err(format!(
                "refused step {from} -> {to} names no polygon of the tree"
            ));
        }
        let roll = (tree[from as usize].centroid(), tree[to as usize].centroid());
        self.refused.push((from, to));
        self.rolls.push(roll);
        self.accepted = accepted;
        if parent_of(from) == Some(to) {
            return Ok(Vec::new());
        }
        if parent_of(to) != Some(from) {
            return Err(format!(
                "refused step {from} -> {to} is no transition of the tree"
            ));
        }
        self.dead.resize(tree.len(), false);
        let same = |a, b| near(a, b, SAME_ROLL);
        let mut newly = Vec::new();
        // The refused child and every copy of it (the same roll from a copy of `from`, as a
        // shortcut makes them) die with their subtrees. Ids grow from parent to child, so one
        // pass in id order finds every subtree.
        for p in tree {
            let Some(q) = p.parent else { continue };
            let c = p.centroid();
            let copy = p.id == to || same(tree[q as usize].centroid(), roll.0) && same(c, roll.1);
            if copy {
                self.children.push((q, c));
            }
            let in_subtree = copy || self.dead[q as usize];
            if in_subtree && !self.dead[p.id as usize] {
                self.dead[p.id as usize] = true;
                newly.push(p.id);
            }
        }
        Ok(newly)
    }

    /// The sequence to polygon `goal` of `tree`: the accepted part, then the tree path from
    /// its last polygon to `goal`; `None` when that path takes a refused transition or a dead
    /// polygon. Before any refusal, the path from the root.
    pub fn route(&self, tree: &[Polygon], goal: u32) -> Option<Vec<u32>> {
        let stance = self.accepted.last().copied().unwrap_or(0);
        let up = |mut id: u32| {
            let mut path = vec![id];
            while let Some(p) = tree[id as usize].parent {
                path.push(p);
                id = p;
            }
            path
        };
        let (from_stance, from_goal) = (up(stance), up(goal));
        let (i, j) = from_stance
            .iter()
            .enumerate()
            .find_map(|(i, a)| from_goal.iter().position(|b| b == a).map(|j| (i, j)))?;
        let mut path: Vec<u32> = from_stance[..=i].to_vec();
        path.extend(from_goal[..j].iter().rev());
        let centroid = |id: u32| tree[id as usize].centroid();
        let refused = path.windows(2).any(|w| {
            self.refused.contains(&(w[0], w[1])) || self.blocks_roll(centroid(w[0]), centroid(w[1]))
        });
        if refused || path.iter().any(|&id| self.is_dead(id)) {
            return None;
        }
        let mut seq = self.accepted.clone();
        seq.pop();
        seq.extend(path);
        Some(seq)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A tree of polygons by parent: centroids spread along x so none coincide.
    fn tree(parents: &[Option<u32>]) -> Vec<Polygon> {
        parents
            .iter()
            .enumerate()
            .map(|(i, &parent)| {
                let x = i as f64;
                Polygon {
                    id: i as u32,
                    parent,
                    feet: [
                        DVec3::new(x, 0.0, 0.0),
                        DVec3::new(x + 1.0, 0.0, 0.0),
                        DVec3::new(x, 1.0, 0.0),
                    ],
                    nodes: [0, 1, 2],
                    parent_edge: None,
                    pose: Vec::new(),
                }
            })
            .collect()
    }

    //      0
    //     / \
    //    1   4
    //   / \
    //  2   3
    //  |
    //  5
    fn sample() -> Vec<Polygon> {
        tree(&[None, Some(0), Some(1), Some(1), Some(0), Some(2)])
    }

    #[test]
    fn a_refused_child_takes_its_subtree_with_it() {
        let t = sample();
        let mut r = Refusals::default();
        assert_eq!(r.route(&t, 5), Some(vec![0, 1, 2, 5]));
        let dead = r.refuse(&t, 1, 2, vec![0, 1]).unwrap();
        assert_eq!(dead, vec![2, 5]);
        assert!(r.is_dead(5) && !r.is_dead(3) && !r.is_dead(4));
        assert_eq!(r.route(&t, 5), None);
        // Down a sibling branch from the stance, or back up and down another.
        assert_eq!(r.route(&t, 3), Some(vec![0, 1, 3]));
        assert_eq!(r.route(&t, 4), Some(vec![0, 1, 0, 4]));
        assert!(r.blocks(1, t[2].centroid(), 0.25));
        assert!(!r.blocks(0, t[2].centroid(), 0.25));
        assert!(r.blocks_roll(t[1].centroid(), t[2].centroid()));
        assert!(!r.blocks_roll(t[2].centroid(), t[1].centroid()));
    }

    #[test]
    fn a_refused_roll_dies_wherever_the_tree_holds_it() {
        // 6 under 4 stands where 1 does, 7 under 6 where 2 does: the roll 1 -> 2 again.
        let mut t = sample();
        for (id, parent, like) in [(6, 4, 1), (7, 6, 2)] {
            t.push(Polygon {
                id,
                parent: Some(parent),
                ..t[like].clone()
            });
        }
        let mut r = Refusals::default();
        assert_eq!(r.route(&t, 7), Some(vec![0, 4, 6, 7]));
        let dead = r.refuse(&t, 1, 2, vec![0, 1]).unwrap();
        assert_eq!(dead, vec![2, 5, 7]);
        assert!(!r.is_dead(6));
        assert!(r.blocks(6, t[2].centroid(), 0.25));
        assert_eq!(r.route(&t, 7), None);
        assert_eq!(r.route(&t, 6), Some(vec![0, 1, 0, 4, 6]));
    }

    #[test]
    fn a_refused_step_back_up_forbids_that_direction_only() {
        let t = sample();
        let mut r = Refusals::default();
        r.refuse(&t, 1, 2, vec![0, 1]).unwrap();
        // The route 0 1 | 1 0 4 was sent; MPT refused 1 -> 0 (step 2 of it).
        assert!(r.refuse(&t, 1, 0, vec![0, 1]).unwrap().is_empty());
        assert_eq!(r.route(&t, 4), None);
        assert_eq!(r.route(&t, 3), Some(vec![0, 1, 3]));
        assert!(
            r.refuse(&t, 3, 4, vec![0, 1, 3]).is_err(),
            "not a tree edge"
        );
    }
}
