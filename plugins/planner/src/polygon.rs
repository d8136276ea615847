//! Polygons, FootGen and FindPose (paper Sec. III-C). World frame, metres, z up.

use glam::{DQuat, DVec2, DVec3};
use nalgebra::{DMatrix, DVector};
use vtt_robot::Robot;
use vtt_terrain::TerrainQuery;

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

/// Orders three feet (with their nodes) counter-clockwise seen from above.
pub fn ccw(feet: [DVec3; 3], nodes: [usize; 3]) -> ([DVec3; 3], [usize; 3]) {
    let (a, b, c) = (feet[0].truncate(), feet[1].truncate(), feet[2].truncate());
    if (b - a).perp_dot(c - a) >= 0.0 {
        (feet, nodes)
    } else {
        ([feet[0], feet[2], feet[1]], [nodes[0], nodes[2], nodes[1]])
    }
}

/// The node that lands when the robot rolls over the edge of ground nodes `a`, `b` away from
/// ground node `c`: their common neighbour other than `c`.
pub fn rolling_node(robot: &Robot, a: usize, b: usize, c: usize) -> Option<usize> {
    let t = &robot.topology;
    (0..robot.n()).find(|&n| {
        n != a
            && n != b
            && n != c
            && t.member_between(n, a).is_some()
            && t.member_between(n, b).is_some()
    })
}

/// Angles (radians) scanned on the FootGen circle, from 75 degrees above the outward
/// horizontal down to straight below the edge.
const SCAN_FROM: f64 = 75.0;
const SCAN_TO: f64 = -90.0;
const SCAN_STEPS: usize = 66;

/// FootGen for one edge: the point on the terrain at distance `l` from both `a` and `b`, on
/// the far side of the edge from `c`. The points at distance `l` from both ends form a circle
/// around the edge; it is scanned from above the outward horizontal downward and the first
/// crossing of the terrain surface is refined by [`crossing`]. `None` when the
/// circle does not meet the terrain on that side (outside the terrain, or a wall too close).
pub fn foot_candidate(
    terrain: &TerrainQuery,
    a: DVec3,
    b: DVec3,
    c: DVec3,
    l: f64,
) -> Option<DVec3> {
    let ab = b - a;
    let half = ab.length() / 2.0;
    if half >= l {
        return None;
    }
    let r = (l * l - half * half).sqrt();
    let axis = ab.normalize();
    let m = (a + b) / 2.0;
    // Outward horizontal direction, perpendicular to the edge.
    let away = (m - c).truncate();
    let mut out = DVec3::new(ab.y, -ab.x, 0.0).normalize();
    if out.truncate().dot(away) < 0.0 {
        out = -out;
    }
    let w = (out - axis * axis.dot(out)).normalize();
    let up = axis.cross(w);
    let up = if up.z < 0.0 { -up } else { up };
    let point = |phi: f64| m + (w * phi.cos() + up * phi.sin()) * r;
    let height = |phi: f64| terrain.height_above(point(phi).to_array());
    let mut prev = (SCAN_FROM.to_radians(), height(SCAN_FROM.to_radians())?);
    if prev.1 < 0.0 {
        return None;
    }
    for k in 1..=SCAN_STEPS {
        let phi = (SCAN_FROM + (SCAN_TO - SCAN_FROM) * k as f64 / SCAN_STEPS as f64).to_radians();
        let h = height(phi)?;
        if h <= 0.0 {
            let phi = crossing(&height, prev, (phi, h))?;
            let q = point(phi);
            let s = terrain.surface_at(q.x, q.y)?;
            return Some(DVec3::from_array(s.p));
        }
        prev = (phi, h);
    }
    None
}

/// The angle between `above` (height >= 0) and `below` (height <= 0), each given with its
/// height in metres, where `height` crosses zero: the Illinois variant of false position,
/// to 1e-9 m of height or 1e-9 rad (a handful of evaluations on ground that is smooth at
/// the scale of the bracket, never more than 60). `None` where `height` is.
fn crossing(
    height: &dyn Fn(f64) -> Option<f64>,
    above: (f64, f64),
    below: (f64, f64),
) -> Option<f64> {
    let ((mut hi, mut h_hi), (mut lo, mut h_lo)) = (above, below);
    let mut last_above = None;
    for _ in 0..60 {
        let phi = if h_hi > h_lo {
            hi + h_hi * (lo - hi) / (h_hi - h_lo)
        } else {
            0.5 * (hi + lo)
        };
        let v = height(phi)?;
        if v.abs() < 1e-9 || (hi - lo).abs() < 1e-9 {
            return Some(phi);
        }
        // Illinois: an end kept twice running has its height halved, so it moves too.
        if v > 0.0 {
            (hi, h_hi) = (phi, v);
            if last_above == Some(true) {
                h_lo *= 0.5;
            }
        } else {
            (lo, h_lo) = (phi, v);
            if last_above == Some(false) {
                h_hi *= 0.5;
            }
        }
        last_above = Some(v > 0.0);
    }
    Some(0.5 * (hi + lo))
}

/// The start polygon's feet: the nominal octahedron's bottom face around `start`, turned so
/// that its edge (1, 2) faces the goal, each foot dropped onto the terrain.
pub fn start_feet(
    robot: &Robot,
    terrain: &TerrainQuery,
    start: DVec2,
    goal: DVec2,
) -> Option<([DVec3; 3], [usize; 3])> {
    let dir = goal - start;
    feet_around(robot, terrain, start, dir.y.atan2(dir.x), 1.0)
}

/// The nominal octahedron's bottom face scaled by `scale` about its centroid, centred at
/// `centre` with its edge (1, 2) facing `heading` (radians from +x), each foot dropped onto
/// the terrain; `None` when a foot is off the terrain.
pub fn feet_around(
    robot: &Robot,
    terrain: &TerrainQuery,
    centre: DVec2,
    heading: f64,
    scale: f64,
) -> Option<([DVec3; 3], [usize; 3])> {
    let nominal = robot.nominal_octahedron().ok()?;
    // In the nominal pose edge (1, 2) faces -y (270 degrees).
    let q = DQuat::from_rotation_z(heading - 270f64.to_radians());
    let mut feet = [DVec3::ZERO; 3];
    for (k, f) in feet.iter_mut().enumerate() {
        let p = q * (nominal[k] * scale) + centre.extend(0.0);
        let s = terrain.surface_at(p.x, p.y)?;
        *f = DVec3::from_array(s.p);
    }
    Some(ccw(feet, [0, 1, 2]))
}

/// FindPose: the nominal pose standing on `feet` (nodes `nodes`). As in the paper, the polygon
/// is projected onto a horizontal plane, here the one at the feet's mean height, the member
/// length deviations from L_nom are minimised over the free nodes (Levenberg-Marquardt), and
/// the ground nodes are then put back on the real feet.
pub fn find_pose(robot: &Robot, feet: &[DVec3; 3], nodes: &[usize; 3]) -> Vec<DVec3> {
    let n = robot.n();
    let l_nom = robot.config.l_nom;
    let zbar = (feet[0].z + feet[1].z + feet[2].z) / 3.0;
    let flat: Vec<DVec3> = feet.iter().map(|f| DVec3::new(f.x, f.y, zbar)).collect();
    let centre = (flat[0] + flat[1] + flat[2]) / 3.0;
    let height = l_nom * (2.0f64 / 3.0).sqrt();
    let topo = &robot.topology;
    let mut p = vec![centre + DVec3::Z * height; n];
    for (k, &g) in nodes.iter().enumerate() {
        p[g] = flat[k];
    }
    // Initial guess: each free node above the mirror of the ground node it does not touch.
    let free: Vec<usize> = (0..n).filter(|i| !nodes.contains(i)).collect();
    for &f in &free {
        if let Some(k) = (0..3).find(|&k| topo.member_between(f, nodes[k]).is_none()) {
            let mirror = centre * 2.0 - flat[k];
            p[f] = DVec3::new(mirror.x, mirror.y, zbar + height);
        }
    }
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
        let mut j = DMatrix::zeros(members.len(), 3 * free.len());
        let mut r = DVector::zeros(members.len());
        for (row, &[a, b]) in members.iter().enumerate() {
            let d = p[b] - p[a];
            let len = d.length();
            let u = d / len;
            r[row] = len - l_nom;
            for k in 0..3 {
                if let Some(cb) = col(b, k) {
                    j[(row, cb)] = u[k];
                }
                if let Some(ca) = col(a, k) {
                    j[(row, ca)] = -u[k];
                }
            }
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use vtt_robot::RobotConfig;
    use vtt_terrain::{generate::generate, TerrainConfig};

    fn flat() -> TerrainQuery {
        let cfg = TerrainConfig {
            generator: Some("flat".into()),
            roughness: 0.0,
            ..TerrainConfig::default()
        };
        TerrainQuery::new(generate(&cfg, &[]).unwrap()).unwrap()
    }

    /// `crossing` finds the root of a smooth and of a kinked height, in a few evaluations.
    #[test]
    fn crossing_finds_the_root_in_few_evaluations() {
        let calls = std::cell::Cell::new(0);
        let smooth = |phi: f64| {
            calls.set(calls.get() + 1);
            Some(0.3 - phi.sin())
        };
        let root = crossing(&smooth, (0.0, 0.3), (0.5, 0.3 - 0.5f64.sin())).unwrap();
        assert!((root - 0.3f64.asin()).abs() < 1e-8, "{root}");
        assert!(calls.get() <= 10, "{} evaluations", calls.get());
        // Piecewise linear, as heights over a mesh are: a kink between the ends.
        calls.set(0);
        let kinked = |phi: f64| {
            calls.set(calls.get() + 1);
            Some(if phi < 0.1 {
                1.0 - 5.0 * phi
            } else {
                0.5 - 0.1 * (phi - 0.1) * 50.0
            })
        };
        let root = crossing(&kinked, (0.0, 1.0), (0.3, kinked(0.3).unwrap())).unwrap();
        assert!((root - 0.2).abs() < 1e-8, "{root}");
        assert!(calls.get() <= 20, "{} evaluations", calls.get());
        // Both ends at zero height: the bracket's middle, no division by zero.
        assert_eq!(crossing(&|_| Some(0.0), (0.0, 0.0), (1.0, 0.0)), Some(0.5));
        assert_eq!(crossing(&|_| None, (0.0, 1.0), (1.0, -1.0)), None);
    }

    #[test]
    fn find_pose_on_a_regular_triangle_is_the_regular_octahedron() {
        let robot = Robot::new(&RobotConfig::default()).unwrap();
        let nominal = robot.nominal_octahedron().unwrap();
        let shift = DVec3::new(5.0, 5.0, 0.0);
        let feet = [nominal[0] + shift, nominal[1] + shift, nominal[2] + shift];
        let p = find_pose(&robot, &feet, &[0, 1, 2]);
        for l in robot.lengths(&p) {
            assert!((l - 2.0).abs() < 1e-8, "{l}");
        }
        for (q, e) in p.iter().zip(&nominal) {
            assert!(q.distance(*e + shift) < 1e-6);
        }
    }

    #[test]
    fn foot_gen_on_flat_ground_mirrors_the_third_foot() {
        let t = flat();
        let robot = Robot::new(&RobotConfig::default()).unwrap();
        let (feet, _) =
            start_feet(&robot, &t, DVec2::new(10.0, 10.0), DVec2::new(20.0, 10.0)).unwrap();
        let (a, b, c) = (feet[0], feet[1], feet[2]);
        let f = foot_candidate(&t, a, b, c, 2.0).unwrap();
        assert!((f.distance(a) - 2.0).abs() < 1e-6 && (f.distance(b) - 2.0).abs() < 1e-6);
        let mirror = a + b - c;
        assert!(f.distance(mirror) < 1e-6, "{f} vs {mirror}");
        assert!(f.z.abs() < 1e-12);
        // Rolling over edge (1, 2) brings node 3 down (shared/REFERENCE.md).
        assert_eq!(rolling_node(&robot, 1, 2, 0), Some(3));
    }

    #[test]
    fn start_polygon_faces_the_goal() {
        let t = flat();
        let robot = Robot::new(&RobotConfig::default()).unwrap();
        let (feet, nodes) =
            start_feet(&robot, &t, DVec2::new(10.0, 10.0), DVec2::new(20.0, 10.0)).unwrap();
        let k1 = nodes.iter().position(|&n| n == 1).unwrap();
        let k2 = nodes.iter().position(|&n| n == 2).unwrap();
        let mid = (feet[k1] + feet[k2]) / 2.0;
        assert!(mid.x > 10.5 && (mid.y - 10.0).abs() < 1e-9, "{mid}");
    }
}
