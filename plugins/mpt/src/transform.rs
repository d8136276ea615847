//! MatchNode and Transform (paper Algorithm 2, eqs. 8-9).
//!
//! Rigid pre-alignment: the primitive is generated around the origin rolling toward -y,
//! while S_i stands anywhere, turned any way. Eq. (8) maps each node's displacement from the
//! primitive's first pose by A_n, a rank-one correction of the identity along that node's net
//! displacement (eq. 9); it cannot turn the whole motion. So before eq. (8) the matched
//! primitive is moved rigidly: turned about z and shifted so that its first ground triangle
//! lies on S_i's feet in the least-squares sense in the ground plane (2-D Procrustes), and
//! lifted to their mean height. Then every A_n is close to the identity and eq. (8) only
//! bends the motion to the terrain.
//!
//! A node that does not move over the primitive (the two nodes of the edge rolled over) has
//! no direction for eq. (9); its displacement from S_i.Pose is then blended in linearly over
//! the segment (zero for a pivot node, whose foot S_i and S_i+1 share).

use glam::{DQuat, DVec3};

use crate::primitive::{Frame, Primitive, FRONT};
use vtt_robot::polygon::Polygon;

/// Below this net displacement (metres) a node counts as not moving.
const STILL: f64 = 1e-9;

/// MatchNode: `perm[j]` is the robot node playing primitive node j when rolling from `from`
/// to `to` (their shared edge is the primitive's edge (1, 2)). `None` if they share no edge.
pub fn match_nodes(robot: &vtt_robot::Robot, from: &Polygon, to: &Polygon) -> Option<[usize; 6]> {
    let k = (0..3).find(|&k| {
        to.nodes.contains(&from.nodes[k]) && to.nodes.contains(&from.nodes[(k + 1) % 3])
    })?;
    let (a, b, c) = (
        from.nodes[k],
        from.nodes[(k + 1) % 3],
        from.nodes[(k + 2) % 3],
    );
    let front = *to.nodes.iter().find(|n| !from.nodes.contains(n))?;
    let t = &robot.topology;
    let opposite = |x: usize| (0..robot.n()).find(|&y| y != x && t.member_between(x, y).is_none());
    let perm = [c, a, b, front, opposite(a)?, opposite(b)?];
    debug_assert_eq!(perm[FRONT], front);
    let mut seen = perm.to_vec();
    seen.sort_unstable();
    seen.dedup();
    (seen.len() == 6).then_some(perm)
}

/// The primitive relabelled by `perm` (frame poses indexed by robot node).
pub fn relabel(prim: &Primitive, perm: &[usize; 6]) -> Vec<Frame> {
    prim.frames
        .iter()
        .map(|f| {
            let mut nodes = vec![DVec3::ZERO; 6];
            for (j, &p) in perm.iter().enumerate() {
                nodes[p] = f.nodes[j];
            }
            Frame {
                phase: f.phase,
                ground: f.ground.iter().map(|&g| perm[g]).collect(),
                nodes,
            }
        })
        .collect()
}

/// The rigid pre-alignment: rotation about z and translation putting the matched primitive's
/// first ground nodes onto `feet` (least squares in the ground plane, mean height).
pub fn pre_align(frames: &mut [Frame], ground: &[usize; 3], feet: &[DVec3; 3]) {
    let src: Vec<DVec3> = ground.iter().map(|&g| frames[0].nodes[g]).collect();
    let cs = (src[0] + src[1] + src[2]) / 3.0;
    let cd = (feet[0] + feet[1] + feet[2]) / 3.0;
    let (mut sxx, mut sxy) = (0.0, 0.0);
    for (s, d) in src.iter().zip(feet) {
        let (a, b) = ((*s - cs).truncate(), (*d - cd).truncate());
        sxx += a.dot(b);
        sxy += a.perp_dot(b);
    }
    let q = DQuat::from_rotation_z(sxy.atan2(sxx));
    for f in frames.iter_mut() {
        for p in f.nodes.iter_mut() {
            *p = q * (*p - cs) + cd;
        }
    }
}

/// Eqs. (8)-(9): maps `frames` so the first becomes `start` and the last `end`, each node by
/// its own A_n = I + (dP~ - dP) dP^T / |dP|^2 applied to its displacement from the first
/// frame (the linear blend described above for nodes that do not move).
pub fn remap(frames: &[Frame], start: &[DVec3], end: &[DVec3]) -> Vec<Frame> {
    let last = frames.len() - 1;
    let n = start.len();
    let first = &frames[0].nodes;
    let fin = &frames[last].nodes;
    frames
        .iter()
        .enumerate()
        .map(|(k, f)| {
            let s = if last == 0 {
                1.0
            } else {
                k as f64 / last as f64
            };
            let nodes = (0..n)
                .map(|i| {
                    let dp = fin[i] - first[i];
                    let dpt = end[i] - start[i];
                    let d = f.nodes[i] - first[i];
                    let l2 = dp.length_squared();
                    if l2 < STILL * STILL {
                        start[i] + d + dpt * s
                    } else {
                        // A_n d = d + (dP~ - dP) (dP . d) / |dP|^2
                        start[i] + d + (dpt - dp) * (dp.dot(d) / l2)
                    }
                })
                .collect();
            Frame {
                phase: f.phase,
                ground: f.ground.clone(),
                nodes,
            }
        })
        .collect()
}

/// MatchNode + pre-alignment + Transform for one step from `from` to `to`.
pub fn transform(
    robot: &vtt_robot::Robot,
    prim: &Primitive,
    from: &Polygon,
    to: &Polygon,
) -> Option<Vec<Frame>> {
    let perm = match_nodes(robot, from, to)?;
    let mut frames = relabel(prim, &perm);
    let ground = [perm[0], perm[1], perm[2]];
    let feet = ground.map(|g| {
        from.feet[from
            .nodes
            .iter()
            .position(|&n| n == g)
            .expect("ground node")]
    });
    pre_align(&mut frames, &ground, &feet);
    Some(remap(&frames, &from.pose, &to.pose))
}
