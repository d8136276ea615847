//! The truss as data: nodes, members, triangular faces.

use super::RobotConfig;

/// Members of the default octahedron: every pair of its six nodes except the opposite pairs
/// (0,3), (1,4), (2,5).
pub fn octahedron_members() -> Vec<[usize; 2]> {
    let mut m = Vec::with_capacity(12);
    for i in 0..6 {
        for j in i + 1..6 {
            if j != i + 3 {
                m.push([i, j]);
            }
        }
    }
    m
}

/// A triangulated truss.
#[derive(Debug, Clone, PartialEq)]
pub struct Topology {
    /// Number of nodes.
    pub node_count: usize,
    /// Members as (first, second) node pairs; member order is the order of L in eq. (3).
    pub members: Vec<[usize; 2]>,
    /// Triangles of three mutually connected nodes (the faces a truss can stand on).
    pub faces: Vec<[usize; 3]>,
}

impl Topology {
    /// The topology of `[robot]`; the octahedron when `members` is empty.
    pub fn from_config(cfg: &RobotConfig) -> Result<Self, String> {
        let members = if cfg.members.is_empty() {
            if cfg.node_count != 6 {
                return Err("`members` must be given when `node_count` is not 6".into());
            }
            octahedron_members()
        } else {
            cfg.members.clone()
        };
        Self::new(cfg.node_count, members)
    }

    /// Validates a topology: indices in range, no self or duplicate members, at most the wire
    /// capacity, every node in at least one face.
    pub fn new(node_count: usize, members: Vec<[usize; 2]>) -> Result<Self, String> {
        if node_count > crate::MAX_NODES || members.len() > crate::MAX_MEMBERS {
            return Err(format!(
                "at most {} nodes and {} members travel on the wire",
                crate::MAX_NODES,
                crate::MAX_MEMBERS
            ));
        }
        let mut seen = std::collections::BTreeSet::new();
        for &[a, b] in &members {
            if a >= node_count || b >= node_count || a == b {
                return Err(format!(
                    "member [{a}, {b}] is not a pair of distinct nodes < {node_count}"
                ));
            }
            if !seen.insert((a.min(b), a.max(b))) {
                return Err(format!("member [{a}, {b}] is given twice"));
            }
        }
        let connected = |a: usize, b: usize| seen.contains(&(a.min(b), a.max(b)));
        let mut faces = Vec::new();
        for a in 0..node_count {
            for b in a + 1..node_count {
                for c in b + 1..node_count {
                    if connected(a, b) && connected(b, c) && connected(a, c) {
                        faces.push([a, b, c]);
                    }
                }
            }
        }
        if let Some(n) = (0..node_count).find(|n| !faces.iter().any(|f| f.contains(n))) {
            return Err(format!("node {n} is in no triangular face"));
        }
        Ok(Self {
            node_count,
            members,
            faces,
        })
    }

    /// Index of the member joining `a` and `b`, if any.
    pub fn member_between(&self, a: usize, b: usize) -> Option<usize> {
        self.members
            .iter()
            .position(|&[i, j]| (i == a && j == b) || (i == b && j == a))
    }

    /// Members meeting at node `n`, each with the node at its other end.
    pub fn members_at(&self, n: usize) -> Vec<(usize, usize)> {
        self.members
            .iter()
            .enumerate()
            .filter_map(|(m, &[a, b])| {
                if a == n {
                    Some((m, b))
                } else if b == n {
                    Some((m, a))
                } else {
                    None
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn octahedron_has_twelve_members_and_eight_faces() {
        let t = Topology::from_config(&RobotConfig::default()).unwrap();
        assert_eq!(t.members.len(), 12);
        assert_eq!(t.faces.len(), 8);
        for n in 0..6 {
            assert_eq!(t.members_at(n).len(), 4);
        }
        assert!(t.member_between(0, 3).is_none());
        assert!(t.member_between(4, 0).is_some());
    }

    #[test]
    fn bad_topologies_are_refused() {
        assert!(Topology::new(6, vec![[0, 0]]).is_err());
        assert!(Topology::new(4, vec![[0, 1], [1, 2], [0, 2], [0, 1]]).is_err());
        assert!(
            Topology::new(4, vec![[0, 1], [1, 2], [0, 2]]).is_err(),
            "node 3 floats"
        );
        // A tetrahedron is a fine truss.
        let tet = Topology::new(4, vec![[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]]).unwrap();
        assert_eq!(tet.faces.len(), 4);
    }
}
