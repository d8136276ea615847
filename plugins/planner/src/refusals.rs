//! The steps MPT refused, and the routes a replanning search may still send.
//!
//! A refused step S_k -> S_k+1 is a tree transition. When S_k+1 is the child of S_k, its whole
//! subtree is dead: no candidate of a dead polygon is extended, dead polygons are forgotten for
//! duplicate detection (another parent may reach the same ground), and a new child of S_k
//! within `duplicate_radius` of the refused one is not made. When S_k+1 is the parent of S_k
//! (a step back up the tree, which a route after a refusal may take), only that direction is
//! forbidden.
//!
//! The robot stands on S_k when the planner replans: the new sequence is the accepted part
//! S_0..S_k followed by the tree path from S_k to the new goal polygon, up to the lowest common
//! ancestor (rolling back over edges it rolled forward) and down ([`Refusals::route`]).

use glam::DVec3;

use crate::Polygon;

/// What MPT refused so far.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Refusals {
    /// Refused transitions (from, to), tree ids, in the order refused.
    pub refused: Vec<(u32, u32)>,
    /// `dead[i]`: polygon i lies in the subtree of a refused child (ids past the end: alive).
    dead: Vec<bool>,
    /// Refused children as (parent id, centroid).
    children: Vec<(u32, DVec3)>,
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
        self.refused.push((from, to));
        self.accepted = accepted;
        if parent_of(from) == Some(to) {
            return Ok(Vec::new());
        }
        if parent_of(to) != Some(from) {
            return Err(format!(
                "refused step {from} -> {to} is no transition of the tree"
            ));
        }
        self.children.push((from, tree[to as usize].centroid()));
        self.dead.resize(tree.len(), false);
        let mut newly = Vec::new();
        // Ids grow from parent to child, so one pass in id order finds the whole subtree.
        for p in &tree[to as usize..] {
            let in_subtree = p.id == to || p.parent.is_some_and(|q| self.dead[q as usize]);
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
        let refused = path
            .windows(2)
            .any(|w| self.refused.contains(&(w[0], w[1])));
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
