//! Support polygons and FindPose (paper Sec. III-C): what a planner hands MPT, part of the
//! robot model because every stage that reads a sequence needs it. World frame, metres, z up.

use glam::{DVec2, DVec3};
use nalgebra::{DMatrix, DVector};

use crate::kinematics::length_jacobian;
use crate::Robot;

/// A support polygon: three feet on the terrain (eq. 7), the robot nodes standing on them,
/// its place in the tree and its nominal pose.
#[derive(Debug, Clone, PartialEq)]
pub struct Polygon {
    /// Id in the tree (index of addition; 0 is the start).
    pub id: u32,
    /// Parent id; `None` for the start.
    pub parent: Option<u32>,
    /// Feet, counter-clockwise seen from above.
    pub feet: [DVec3; 3],
    /// Robot node on each foot.
    pub nodes: [usize; 3],
    /// Edge k joins feet k and k+1 (mod 3); the one shared with the parent, if any.
    pub parent_edge: Option<usize>,
    /// Nominal pose standing on this polygon.
    pub pose: Vec<DVec3>,
}

impl Polygon {
    /// Centroid of the feet.
    pub fn centroid(&self) -> DVec3 {
        (self.feet[0] + self.feet[1] + self.feet[2]) / 3.0
    }

    /// True when `q` lies inside the polygon's ground projection (edges included).
    pub fn contains_xy(&self, q: DVec2) -> bool {
        (0..3).all(|k| {
            let a = self.feet[k].truncate();
            let b = self.feet[(k + 1) % 3].truncate();
            (b - a).perp_dot(q - a) >= -1e-12
        })
    }
}

/// FindPose: the nominal pose standing on `feet` (nodes `nodes`). As in the paper, the polygon
/// is projected onto a horizontal plane, here the one at the feet's mean height, the member
/// length deviations from L_nom are minimised over the free nodes (Levenberg-Marquardt), and
/// the ground nodes are then put back on the real feet.
pub fn find_pose(robot: &Robot, feet: &[DVec3; 3], nodes: &[usize; 3]) -> Vec<DVec3> {
    let n = robot.n();
    let l_nom = robot.config.l_nom;
    let zbar = (feet[0].z + feet[1].z + feet[2].z) / 3.0;
    let flat: [DVec3; 3] = feet.map(|f| DVec3::new(f.x, f.y, zbar));
    let mut p = initial_guess(robot, &flat, nodes);
    let topo = &robot.topology;
    let free: Vec<usize> = (0..n).filter(|i| !nodes.contains(i)).collect();
    let members: Vec<[usize; 2]> = topo
        .members
        .iter()
        .copied()
        .filter(|[a, b]| free.contains(a) || free.contains(b))
        .collect();
    let col = |node: usize, k: usize| free.iter().position(|&f| f == node).map(|i| 3 * i + k);
    let cost = |p: &[DVec3]| {
        members
            .iter()
            .map(|&[a, b]| (p[a].distance(p[b]) - l_nom).powi(2))
            .sum::<f64>()
    };
    let mut lambda = 1e-3;
    let mut c = cost(&p);
    for _ in 0..100 {
        let d: Vec<DVec3> = members.iter().map(|&[a, b]| p[b] - p[a]).collect();
        let units: Vec<DVec3> = d.iter().map(|d| *d / d.length()).collect();
        let j = length_jacobian(&members, &units, 3 * free.len(), col);
        let r = DVector::from_iterator(members.len(), d.iter().map(|d| d.length() - l_nom));
        if (j.transpose() * &r).amax() < 1e-12 {
            break;
        }
        let Some(trial) = lm_trial(&j, &r, lambda, &free, &p) else {
            lambda *= 10.0;
            continue;
        };
        let ct = cost(&trial);
        if ct < c {
            p = trial;
            let done = c - ct < 1e-16;
            c = ct;
            lambda = (lambda * 0.3).max(1e-9);
            if done {
                break;
            }
        } else {
            lambda *= 10.0;
            if lambda > 1e9 {
                break;
            }
        }
    }
    for (k, &g) in nodes.iter().enumerate() {
        p[g] = feet[k];
    }
    p
}

/// FindPose's starting point on the level feet `flat`. The octahedron: each free node at the
/// nominal height above the mirror, through the feet's centroid, of the ground node it does
/// not touch. Any other truss: its nominal shape standing on `nodes`, turned about z and
/// moved so that those nodes fit `flat` in the least-squares sense (2-D Procrustes).
fn initial_guess(robot: &Robot, flat: &[DVec3; 3], nodes: &[usize; 3]) -> Vec<DVec3> {
    let n = robot.n();
    let centre = (flat[0] + flat[1] + flat[2]) / 3.0;
    if !robot.is_octahedron() {
        let shape = robot.standing_on(*nodes);
        let (cs, turn) = procrustes(nodes.map(|g| shape[g]), flat);
        let q = glam::DQuat::from_rotation_z(turn);
        return shape.iter().map(|s| q * (*s - cs) + centre).collect();
    }
    let height = robot.config.l_nom * (2.0f64 / 3.0).sqrt();
    let topo = &robot.topology;
    let mut p = vec![centre + DVec3::Z * height; n];
    for (k, &g) in nodes.iter().enumerate() {
        p[g] = flat[k];
    }
    for f in (0..n).filter(|i| !nodes.contains(i)) {
        if let Some(k) = (0..3).find(|&k| topo.member_between(f, nodes[k]).is_none()) {
            let mirror = centre * 2.0 - flat[k];
            p[f] = DVec3::new(mirror.x, mirror.y, flat[0].z + height);
        }
    }
    p
}

/// The turn about z (radians) that best maps `src`, about its centroid, onto `dst` about
/// theirs in the ground plane (least squares), with `src`'s centroid.
pub fn procrustes(src: [DVec3; 3], dst: &[DVec3; 3]) -> (DVec3, f64) {
    let cs = (src[0] + src[1] + src[2]) / 3.0;
    let cd = (dst[0] + dst[1] + dst[2]) / 3.0;
    let (mut sxx, mut sxy) = (0.0, 0.0);
    for (s, d) in src.iter().zip(dst) {
        let (a, b) = ((*s - cs).truncate(), (*d - cd).truncate());
        sxx += a.dot(b);
        sxy += a.perp_dot(b);
    }
    (cs, sxy.atan2(sxx))
}

/// A Levenberg-Marquardt trial: `p` with its `free` nodes moved by the step that solves
/// (J^T J + lambda diag(J^T J)) step = -J^T r (columns 3i..3i+2: free node i's x, y, z);
/// `None` when that system is singular.
pub fn lm_trial(
    j: &DMatrix<f64>,
    r: &DVector<f64>,
    lambda: f64,
    free: &[usize],
    p: &[DVec3],
) -> Option<Vec<DVec3>> {
    let jt = j.transpose();
    let mut h = &jt * j;
    for d in 0..h.nrows() {
        h[(d, d)] *= 1.0 + lambda;
        h[(d, d)] += 1e-12;
    }
    let step = h.cholesky()?.solve(&(-(&jt * r)));
    let mut trial = p.to_vec();
    for (i, &f) in free.iter().enumerate() {
        trial[f] += DVec3::new(step[3 * i], step[3 * i + 1], step[3 * i + 2]);
    }
    Some(trial)
}
