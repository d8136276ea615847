//! Independent statics for the tests: the truss equations solved by nalgebra.

use glam::DVec3;
use nalgebra::{DMatrix, DVector};
use vtt_robot::Robot;

/// Member forces (tension positive) solving node equilibrium under the lumped weights (node
/// mass, half of each member's) and the given reactions at `ground`: least squares.
pub fn truss_forces(r: &Robot, p: &[DVec3], ground: &[usize], reactions: &[DVec3]) -> Vec<f64> {
    let (n, members) = (r.n(), &r.topology.members);
    let g = r.config.gravity;
    let mut a = DMatrix::zeros(3 * n, members.len());
    let mut b = DVector::zeros(3 * n);
    for node in 0..n {
        let mut load = DVec3::new(0.0, 0.0, -g * r.config.node_mass);
        for (m, &[i, j]) in members.iter().enumerate() {
            if i == node || j == node {
                let other = if i == node { j } else { i };
                let u = (p[other] - p[node]).normalize();
                for k in 0..3 {
                    a[(3 * node + k, m)] = u[k];
                }
                load.z -= g * r.config.member_mass / 2.0;
            }
        }
        if let Some(k) = ground.iter().position(|&q| q == node) {
            load += reactions[k];
        }
        for k in 0..3 {
            b[3 * node + k] = -load[k];
        }
    }
    let t = a.clone().svd(true, true).solve(&b, 1e-12).unwrap();
    assert!((a * &t - b).amax() < 1e-9, "consistent equations");
    t.iter().copied().collect()
}
