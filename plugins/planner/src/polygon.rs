//! FootGen and the start polygon (paper Sec. III-C); the polygon and FindPose are the robot
//! model's ([`vtt_robot::polygon`]). World frame, metres, z up.

use glam::{DQuat, DVec2, DVec3};
use vtt_ground::TerrainQuery;
use vtt_robot::Robot;

pub use vtt_robot::polygon::{find_pose, lm_trial, Polygon};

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
/// ground node `c`: the third node of the other face on that edge.
pub fn rolling_node(robot: &Robot, a: usize, b: usize, c: usize) -> Option<usize> {
    robot.topology.across(a, b, c)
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

/// The start polygon's feet: the nominal pose's rest face (c, a, b) around `start`, turned
/// so that its edge (a, b) faces the goal, each foot dropped onto the terrain.
pub fn start_feet(
    robot: &Robot,
    terrain: &TerrainQuery,
    start: DVec2,
    goal: DVec2,
) -> Option<([DVec3; 3], [usize; 3])> {
    let dir = goal - start;
    feet_around(robot, terrain, start, dir.y.atan2(dir.x), 1.0)
}

/// The nominal pose's rest face (c, a, b) scaled by `scale` about its centroid, centred at
/// `centre` with its edge (a, b) facing `heading` (radians from +x), each foot dropped onto
/// the terrain; `None` when a foot is off the terrain.
pub fn feet_around(
    robot: &Robot,
    terrain: &TerrainQuery,
    centre: DVec2,
    heading: f64,
    scale: f64,
) -> Option<([DVec3; 3], [usize; 3])> {
    let nominal = robot.nominal_pose();
    let rest = robot.rest_face();
    // In the nominal pose edge (a, b) faces -y (270 degrees).
    let q = DQuat::from_rotation_z(heading - 270f64.to_radians());
    let mut feet = [DVec3::ZERO; 3];
    for (k, f) in feet.iter_mut().enumerate() {
        let p = q * (nominal[rest[k]] * scale) + centre.extend(0.0);
        let s = terrain.surface_at(p.x, p.y)?;
        *f = DVec3::from_array(s.p);
    }
    Some(ccw(feet, rest))
}

#[cfg(test)]
mod tests {
    use super::*;
    use vtt_ground::TerrainMesh;
    use vtt_robot::RobotConfig;

    /// Flat ground at z = 0, 30 m x 30 m on a 0.25 m grid.
    fn flat() -> TerrainQuery {
        let n = 121;
        let mesh = TerrainMesh::from_heightmap(n, n, 0.25, [0.0, 0.0], &vec![0.0; n * n]);
        TerrainQuery::new(mesh.unwrap()).unwrap()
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
        let nominal = robot.nominal_pose();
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
