//! FindPose's second stage on ground that curves: when the pose fitted to L_nom
//! ([`crate::polygon::find_pose`]) violates a geometric constraint that the free nodes can
//! change (a member through a bump, an angle, manipulability), the free nodes are moved to
//! the member lengths closest to L_nom that keep every such margin at least [`TARGET`]:
//! Levenberg-Marquardt on the residuals (L - L_nom) of the members that touch a free node
//! plus sqrt([`WEIGHT`]) (margin - TARGET) of each margin below TARGET, with the margins'
//! analytic gradients. Ground nodes never move: a pose with a violation only they could fix
//! is returned as it is, for ConsViolation to report. World frame, metres, z up.

use glam::DVec3;
use nalgebra::{DMatrix, DVector};

use crate::polygon::lm_trial;
use vtt_robot::constraints::{geometric_margins, touches, Ground, Margin};
use vtt_robot::kinematics::xi;
use vtt_robot::{ConstraintsConfig, Robot};

/// Margin every fitted constraint is pushed to (metres, radians or dimensionless).
pub const TARGET: f64 = 0.01;
/// Weight of a margin residual against a length residual.
pub const WEIGHT: f64 = 100.0;
/// Levenberg-Marquardt iterations at most.
const ITERATIONS: usize = 20;

/// `pose` standing on `ground`, whose violated margins are `violated` (as ConsViolation found
/// them), moved (free nodes only) until every geometric margin the free nodes influence is
/// at least [`TARGET`], staying as close to L_nom as that allows. Returns `pose` unchanged
/// when nothing is violated or a violated margin cannot be fitted.
pub fn fit_margins(
    robot: &Robot,
    cons: &ConstraintsConfig,
    terrain: &dyn Ground,
    pose: &[DVec3],
    ground: &[usize],
    violated: &[Margin],
) -> Vec<DVec3> {
    let free: Vec<usize> = (0..robot.n()).filter(|i| !ground.contains(i)).collect();
    if !fixable(violated, &free, robot.n()) {
        return pose.to_vec();
    }
    let members: Vec<[usize; 2]> = robot
        .topology
        .members
        .iter()
        .copied()
        .filter(|[a, b]| free.contains(a) || free.contains(b))
        .collect();
    let fit = Fit {
        robot,
        cons,
        terrain,
        ground,
        free: &free,
        members: &members,
    };
    let mut p = pose.to_vec();
    let (mut r, mut j) = fit.residuals(&p);
    let mut c = r.norm_squared();
    let mut lambda = 1e-2;
    for _ in 0..ITERATIONS {
        if r.len() == members.len() {
            break;
        }
        let Some(trial) = lm_trial(&j, &r, lambda, &free, &p) else {
            lambda *= 10.0;
            continue;
        };
        let (rt, jt) = fit.residuals(&trial);
        let ct = rt.norm_squared();
        if ct < c {
            (p, c, r, j) = (trial, ct, rt, jt);
            lambda = (lambda * 0.3).max(1e-9);
        } else {
            lambda *= 10.0;
            if lambda > 1e8 {
                break;
            }
        }
    }
    p
}

/// The least-squares problem of [`fit_margins`]: its free nodes and the members that touch
/// them.
struct Fit<'a> {
    robot: &'a Robot,
    cons: &'a ConstraintsConfig,
    terrain: &'a dyn Ground,
    ground: &'a [usize],
    free: &'a [usize],
    members: &'a [[usize; 2]],
}

impl Fit<'_> {
    /// Residuals at `p` (member lengths minus L_nom, then sqrt(WEIGHT) (margin - TARGET) of
    /// each margin below TARGET) and their Jacobian in the free nodes' coordinates.
    fn residuals(&self, p: &[DVec3]) -> (DVector<f64>, DMatrix<f64>) {
        let (n, free, members) = (self.robot.n(), self.free, self.members);
        let low: Vec<Margin> =
            geometric_margins(self.robot, self.cons, p, self.ground, Some(self.terrain))
                .into_iter()
                .filter(|m| m.value < TARGET && touches(m, free, n))
                .collect();
        let rows = members.len() + low.len();
        let mut r = DVector::zeros(rows);
        let mut j = DMatrix::zeros(rows, 3 * free.len());
        for (row, &[a, b]) in members.iter().enumerate() {
            let d = p[b] - p[a];
            let u = d / d.length();
            r[row] = d.length() - self.robot.config.l_nom;
            for (i, &f) in free.iter().enumerate() {
                let sign = if f == b {
                    1.0
                } else if f == a {
                    -1.0
                } else {
                    0.0
                };
                for k in 0..3 {
                    j[(row, 3 * i + k)] = sign * u[k];
                }
            }
        }
        let w = WEIGHT.sqrt();
        for (row, m) in low.iter().enumerate() {
            let row = members.len() + row;
            r[row] = w * (m.value - TARGET);
            for (i, &f) in free.iter().enumerate() {
                for k in 0..3 {
                    j[(row, 3 * i + k)] = w * m.grad[xi(n, f, k)];
                }
            }
        }
        (r, j)
    }
}

/// True when some margin is violated and the free nodes can change every violated one (a
/// member between two feet through the ground or a foot off the surface cannot be fitted
/// away here).
fn fixable(violated: &[Margin], free: &[usize], n: usize) -> bool {
    !violated.is_empty() && violated.iter().all(|m| touches(m, free, n))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::polygon::find_pose;
    use vtt_robot::RobotConfig;

    /// A narrow Gaussian spike (1 m high, sigma 0.1 m) under the middle of the side member
    /// from foot 0 to node 4 of the L_nom pose (0.82 m up there); the feet and ground members
    /// stay on level ground (the spike is 0.015 m high at the nearest ground member).
    struct Spike;
    impl Ground for Spike {
        fn surface(&self, x: f64, y: f64) -> Option<(f64, DVec3)> {
            let (h, s2, c) = (1.0, 0.01, [0.5, 0.866]);
            let (dx, dy) = (x - c[0], y - c[1]);
            let z = h * (-(dx * dx + dy * dy) / (2.0 * s2)).exp();
            Some((z, DVec3::new(dx * z / s2, dy * z / s2, 1.0).normalize()))
        }
    }

    #[test]
    fn a_pose_violating_clearance_is_moved_clear_and_stays_near_l_nom() {
        let robot = Robot::new(&RobotConfig::default()).unwrap();
        let cons = ConstraintsConfig::default();
        let feet: [DVec3; 3] = std::array::from_fn(|k| robot.nominal_pose()[k]);
        let ground = [0, 1, 2];
        let before = find_pose(&robot, &feet, &ground);
        let low = |p: &[DVec3]| {
            geometric_margins(&robot, &cons, p, &ground, Some(&Spike))
                .into_iter()
                .filter(Margin::violated)
                .count()
        };
        assert!(low(&before) > 0, "the test needs a violated pose");
        let violated: Vec<Margin> =
            geometric_margins(&robot, &cons, &before, &ground, Some(&Spike))
                .into_iter()
                .filter(Margin::violated)
                .collect();
        assert!(fixable(&violated, &[3, 4, 5], 6));
        let after = fit_margins(&robot, &cons, &Spike, &before, &ground, &violated);
        assert_eq!(low(&after), 0);
        for (k, g) in ground.iter().enumerate() {
            assert_eq!(after[*g], feet[k], "ground nodes stay");
        }
        let worst = robot
            .lengths(&after)
            .iter()
            .map(|l| (l - 2.0).abs())
            .fold(0.0, f64::max);
        assert!(
            worst < 0.6,
            "lengths stay near L_nom: worst deviation {worst}"
        );
    }

    #[test]
    fn a_valid_pose_is_left_as_it_is() {
        let robot = Robot::new(&RobotConfig::default()).unwrap();
        let p = robot.nominal_pose();
        struct Flat;
        impl Ground for Flat {
            fn surface(&self, _: f64, _: f64) -> Option<(f64, DVec3)> {
                Some((0.0, DVec3::Z))
            }
        }
        let cons = ConstraintsConfig::default();
        assert_eq!(fit_margins(&robot, &cons, &Flat, &p, &[0, 1, 2], &[]), p);
    }
}
