//! The truss as data: nodes, members, triangular faces, and the eight convex deltahedra by
//! name.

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

/// The names `[robot] topology` takes: the eight convex deltahedra (every face an equilateral
/// triangle, every member the same nominal length), fewest nodes first.
pub const NAMED: [&str; 8] = [
    "tetrahedron",
    "triangular-bipyramid",
    "octahedron",
    "pentagonal-bipyramid",
    "snub-disphenoid",
    "triaugmented-triangular-prism",
    "gyroelongated-square-bipyramid",
    "icosahedron",
];

/// Node count and members (sorted pairs) of a named topology. The labelling puts a face on
/// which the nominal shape stands with the largest centre-of-mass margin at (0, 1, 2),
/// counter-clockwise seen from above, then the other nodes by height above it; the
/// octahedron's is REFERENCE.md's (top node i+3 opposite bottom node i). Derived from the
/// constructions in REFERENCE.md (pairs at L_nom); `vtt-robot`'s tests check them against it.
pub fn named(name: &str) -> Option<(usize, Vec<[usize; 2]>)> {
    // Row i: the nodes j > i joined to node i.
    let above: &[&[usize]] = match name {
        "octahedron" => return Some((6, octahedron_members())),
        "tetrahedron" => &[&[1, 2, 3], &[2, 3], &[3]],
        "triangular-bipyramid" => &[&[1, 2, 4], &[2, 3, 4], &[3, 4], &[4]],
        "pentagonal-bipyramid" => &[
            &[1, 2, 3, 4, 6],
            &[2, 4, 5],
            &[3, 5],
            &[5, 6],
            &[5, 6],
            &[6],
        ],
        "snub-disphenoid" => &[
            &[1, 2, 3, 4, 5],
            &[2, 4, 6],
            &[3, 6],
            &[5, 6, 7],
            &[5, 6, 7],
            &[7],
            &[7],
        ],
        "triaugmented-triangular-prism" => &[
            &[1, 2, 3, 4, 6],
            &[2, 4, 5, 7],
            &[3, 5, 8],
            &[6, 8],
            &[6, 7],
            &[7, 8],
            &[7, 8],
            &[8],
        ],
        "gyroelongated-square-bipyramid" => &[
            &[1, 2, 3, 4, 7],
            &[2, 3, 5, 8],
            &[4, 5, 6],
            &[7, 8],
            &[6, 7, 9],
            &[6, 8, 9],
            &[9],
            &[8, 9],
            &[9],
        ],
        "icosahedron" => &[
            &[1, 2, 3, 4, 6],
            &[2, 4, 5, 7],
            &[3, 5, 8],
            &[6, 8, 9],
            &[6, 7, 10],
            &[7, 8, 11],
            &[9, 10],
            &[10, 11],
            &[9, 11],
            &[10, 11],
            &[11],
        ],
        _ => return None,
    };
    let members: Vec<[usize; 2]> = (above.iter().enumerate())
        .flat_map(|(i, js)| js.iter().map(move |&j| [i, j]))
        .collect();
    Some((above.len() + 1, members))
}

/// A triangulated truss.
#[derive(Debug, Clone, PartialEq)]
pub struct Topology {
    /// Number of nodes.
    pub node_count: usize,
    /// Members as (first, second) node pairs; member order is the order of L in eq. (3).
    pub members: Vec<[usize; 2]>,
    /// The faces a truss can stand on: triangles of three mutually connected nodes whose
    /// removal leaves the other nodes connected (a triangle that separates the truss, such
    /// as the triangular bipyramid's waist, bounds no face), ascending.
    pub faces: Vec<[usize; 3]>,
}

impl Topology {
    /// The topology of `[robot]`: the named one, else `node_count` and `members`, else the
    /// octahedron.
    pub fn from_config(cfg: &RobotConfig) -> Result<Self, String> {
        if let Some(name) = &cfg.topology {
            return Self::from_name(cfg, name);
        }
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

    fn from_name(cfg: &RobotConfig, name: &str) -> Result<Self, String> {
        let (nodes, members) = named(name)
            .ok_or_else(|| format!("`topology` = {name:?} is none of {}", NAMED.join(", ")))?;
        if !cfg.members.is_empty() {
            return Err("give either `topology` or `members`, not both".into());
        }
        if cfg.node_count != nodes && cfg.node_count != RobotConfig::default().node_count {
            return Err(format!(
                "`node_count` = {} but the {name} has {nodes} nodes (leave `node_count` out)",
                cfg.node_count
            ));
        }
        Self::new(nodes, members)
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
                    let triangle = connected(a, b) && connected(b, c) && connected(a, c);
                    if triangle && !separates(node_count, &members, [a, b, c]) {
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

    /// The node that lands when the truss rolls over edge (`a`, `b`) of face (`a`, `b`, `c`):
    /// the third node of the other face on that edge.
    pub fn across(&self, a: usize, b: usize, c: usize) -> Option<usize> {
        self.faces
            .iter()
            .filter(|f| f.contains(&a) && f.contains(&b) && !f.contains(&c))
            .find_map(|f| f.iter().copied().find(|&n| n != a && n != b))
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

/// True when removing the nodes of `triangle` leaves the other nodes in more than one piece.
fn separates(node_count: usize, members: &[[usize; 2]], triangle: [usize; 3]) -> bool {
    let rest: Vec<usize> = (0..node_count).filter(|n| !triangle.contains(n)).collect();
    let Some(&first) = rest.first() else {
        return false;
    };
    let mut reached = vec![first];
    let mut k = 0;
    while k < reached.len() {
        let n = reached[k];
        for &[a, b] in members {
            let other = if a == n {
                b
            } else if b == n {
                a
            } else {
                continue;
            };
            if !triangle.contains(&other) && !reached.contains(&other) {
                reached.push(other);
            }
        }
        k += 1;
    }
    reached.len() < rest.len()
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
        assert!(Topology::new(13, vec![]).is_err(), "beyond the wire");
        // A tetrahedron is a fine truss.
        let tet = Topology::new(4, vec![[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]]).unwrap();
        assert_eq!(tet.faces.len(), 4);
    }

    #[test]
    fn the_named_deltahedra_have_3v_minus_6_members_and_2v_minus_4_faces() {
        for name in NAMED {
            let cfg = RobotConfig {
                topology: Some(name.into()),
                ..RobotConfig::default()
            };
            let t = Topology::from_config(&cfg).unwrap();
            let v = t.node_count;
            assert_eq!(t.members.len(), 3 * v - 6, "{name}");
            assert_eq!(t.faces.len(), 2 * v - 4, "{name}");
            assert_eq!(t.faces[0], [0, 1, 2], "{name}");
            // Every edge bounds exactly two faces.
            for &[a, b] in &t.members {
                let on = t.faces.iter().filter(|f| f.contains(&a) && f.contains(&b));
                assert_eq!(on.count(), 2, "{name}: member [{a}, {b}]");
            }
        }
        // The bipyramid's waist is a seventh triangle of members but no face.
        let (n, m) = named("triangular-bipyramid").unwrap();
        let t = Topology::new(n, m).unwrap();
        let joined = |a, b| t.member_between(a, b).is_some();
        let triangles = (0..n)
            .flat_map(|a| (a + 1..n).flat_map(move |b| (b + 1..n).map(move |c| (a, b, c))))
            .filter(|&(a, b, c)| joined(a, b) && joined(b, c) && joined(a, c))
            .count();
        assert_eq!((triangles, t.faces.len()), (7, 6));
    }

    #[test]
    fn a_named_topology_excludes_members_and_a_different_node_count() {
        let with = |f: &dyn Fn(&mut RobotConfig)| {
            let mut c = RobotConfig {
                topology: Some("icosahedron".into()),
                ..RobotConfig::default()
            };
            f(&mut c);
            Topology::from_config(&c)
        };
        assert_eq!(with(&|_| {}).unwrap().node_count, 12);
        assert!(with(&|c| c.node_count = 12).is_ok());
        let e = with(&|c| c.node_count = 7).unwrap_err();
        assert!(e.contains("node_count") && e.contains("12"), "{e}");
        assert!(with(&|c| c.members = vec![[0, 1]])
            .unwrap_err()
            .contains("either"));
        let e = with(&|c| c.topology = Some("cube".into())).unwrap_err();
        assert!(e.contains("\"cube\"") && e.contains("icosahedron"), "{e}");
    }
}
