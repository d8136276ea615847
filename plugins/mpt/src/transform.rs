//! MatchNode and Transform (paper Algorithm 2, eqs. 8-9).
//!
//! MatchNode is the symmetry of the truss that carries the primitive's roll onto the step's
//! ([`crate::rolls`]).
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

use crate::primitive::{Frame, Primitive};
use crate::rolls::Primitives;
use vtt_robot::polygon::{procrustes, Polygon};
use vtt_robot::rolls::Roll;

/// Below this net displacement (metres) a node counts as not moving.
const STILL: f64 = 1e-9;

/// The roll from `from` to `to`: from's face ordered (c, a, b) with (a, b) the edge they
/// share, and the node of `to` not on `from`. `None` if they share no edge.
pub fn step_roll(from: &Polygon, to: &Polygon) -> Option<Roll> {
    let k = (0..3).find(|&k| {
        to.nodes.contains(&from.nodes[k]) && to.nodes.contains(&from.nodes[(k + 1) % 3])
    })?;
    let (a, b, c) = (
        from.nodes[k],
        from.nodes[(k + 1) % 3],
        from.nodes[(k + 2) % 3],
    );
    let front = *to.nodes.iter().find(|n| !from.nodes.contains(n))?;
    Some(Roll {
        start: [c, a, b],
        front,
    })
}

/// The primitive relabelled by `perm` (frame poses indexed by robot node).
pub fn relabel(prim: &Primitive, perm: &[usize]) -> Vec<Frame> {
    prim.frames
        .iter()
        .map(|f| {
            let mut nodes = vec![DVec3::ZERO; perm.len()];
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
    let (cs, turn) = procrustes(ground.map(|g| frames[0].nodes[g]), feet);
    let cd = (feet[0] + feet[1] + feet[2]) / 3.0;
    let q = DQuat::from_rotation_z(turn);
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

/// Why a step has no frames.
#[derive(Debug, Clone, PartialEq)]
pub enum NoStep {
    /// The polygons share no edge.
    NoSharedEdge,
    /// The roll's class has no primitive; the reason.
    Unrollable(String),
}

/// MatchNode + pre-alignment + Transform for one step from `from` to `to`.
pub fn transform(
    robot: &vtt_robot::Robot,
    prims: &Primitives,
    from: &Polygon,
    to: &Polygon,
) -> Result<Vec<Frame>, NoStep> {
    let roll = step_roll(from, to).ok_or(NoStep::NoSharedEdge)?;
    let (prim, perm) = prims
        .matching(robot, roll)
        .ok_or(NoStep::NoSharedEdge)?
        .map_err(NoStep::Unrollable)?;
    let mut frames = relabel(prim, &perm);
    let ground = prim.roll.start.map(|g| perm[g]);
    let feet = ground.map(|g| {
        from.feet[from
            .nodes
            .iter()
            .position(|&n| n == g)
            .expect("ground node")]
    });
    pre_align(&mut frames, &ground, &feet);
    Ok(remap(&frames, &from.pose, &to.pose))
}
