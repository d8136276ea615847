//! Statics against cases with known answers (shared/REFERENCE.md), for both friction models.

use glam::{DQuat, DVec3};
use vtt_robot::{ConstraintsConfig, Robot, RobotConfig};
use vtt_statics::solve::Infeasibility;
use vtt_statics::{FrictionModel, StaticsProblem, StaticsSolver};

mod common;
use common::truss_forces;

const W: f64 = 294.3;

fn solver(model: FrictionModel) -> StaticsSolver {
    let robot = Robot::new(&RobotConfig::default()).unwrap();
    StaticsSolver::new(robot, ConstraintsConfig::default(), model)
}

fn nominal() -> Vec<DVec3> {
    Robot::new(&RobotConfig::default()).unwrap().nominal_pose()
}

/// The nominal pose with its bottom face on a plane tilted by `deg` about the x axis.
fn on_slope(deg: f64) -> StaticsProblem {
    let q = DQuat::from_rotation_x(deg.to_radians());
    StaticsProblem {
        pose: nominal().into_iter().map(|p| q * p).collect(),
        ground: vec![0, 1, 2],
        normals: vec![q * DVec3::Z; 3],
        mu: 0.5,
    }
}

/// Member axial forces of the octahedron (internally determinate) under node weights, half
/// of each member's weight at each end, and the given reactions.
fn determinate_truss(p: &[DVec3], ground: &[usize], reactions: &[DVec3]) -> Vec<f64> {
    let r = Robot::new(&RobotConfig::default()).unwrap();
    truss_forces(&r, p, ground, reactions)
}

#[test]
fn nominal_octahedron_on_flat_ground() {
    for model in [FrictionModel::Cone, FrictionModel::Pyramid { facets: 8 }] {
        let p = on_slope(0.0);
        let r = solver(model).solve(&p).unwrap();
        assert!(r.feasible(), "{model:?}: {:?}", r.infeasible);
        assert!(r.residual < 1e-8, "{model:?}: residual {}", r.residual);
        for reaction in &r.reactions {
            assert!((reaction.z - W / 3.0).abs() < 1e-6, "{model:?}: {reaction}");
        }
        let forces = r.member_forces.clone().unwrap();
        let truss = determinate_truss(&p.pose, &p.ground, &r.reactions);
        for (f, t) in forces.iter().zip(&truss) {
            assert!((f - t).abs() < 1e-6, "{model:?}: {f} vs {t}");
        }
        // The min-norm solution adds small symmetric tangential reactions, which only shift
        // the bottom-face members; top-face and side members keep the reference values.
        let robot = Robot::new(&RobotConfig::default()).unwrap();
        let bottom: Vec<f64> = robot
            .topology
            .members
            .iter()
            .zip(&forces)
            .filter(|(&[a, b], _)| a < 3 && b < 3)
            .map(|(_, &f)| f)
            .collect();
        assert!(
            bottom.iter().all(|f| (f - bottom[0]).abs() < 1e-6),
            "symmetric: {bottom:?}"
        );
        for (m, &[a, b]) in robot.topology.members.iter().enumerate() {
            let side = (a < 3) != (b < 3);
            if a >= 3 || side {
                let expect = if side { -30.037 } else { 10.012 };
                assert!(
                    (forces[m] - expect).abs() < 1e-3,
                    "{model:?} member {m}: {}",
                    forces[m]
                );
            }
        }
    }
}

#[test]
fn the_independent_truss_reproduces_the_reference() {
    // With the reference's vertical reactions W/3, node equilibrium alone gives +10.012 N in
    // the face members and -30.037 N in the side members.
    let p = nominal();
    let t = determinate_truss(&p, &[0, 1, 2], &[DVec3::new(0.0, 0.0, W / 3.0); 3]);
    let robot = Robot::new(&RobotConfig::default()).unwrap();
    for (m, &[a, b]) in robot.topology.members.iter().enumerate() {
        let expect = if (a < 3) != (b < 3) { -30.037 } else { 10.012 };
        assert!((t[m] - expect).abs() < 1e-3, "member {m}: {}", t[m]);
    }
}

#[test]
fn twenty_degrees_stands_with_the_friction_it_needs() {
    let p = on_slope(20.0);
    let r = solver(FrictionModel::Cone).solve(&p).unwrap();
    assert!(r.feasible(), "{:?}", r.infeasible);
    assert!(r.residual < 1e-8);
    let n = p.normals[0];
    let down = (DVec3::NEG_Z - n * n.dot(DVec3::NEG_Z)).normalize();
    let total: DVec3 = r.reactions.iter().copied().sum();
    let a = 20f64.to_radians();
    assert!((total.dot(n) - W * a.cos()).abs() < 1e-6);
    // The reactions hold the robot against sliding down the slope.
    assert!((total.dot(down) + W * a.sin()).abs() < 1e-6);
    assert!(r.max_friction_ratio() >= a.tan() / 0.5 - 1e-9);
    assert!(r.max_friction_ratio() <= 1.0 + 1e-6);
}

#[test]
fn thirty_degrees_slips() {
    for model in [FrictionModel::Cone, FrictionModel::Pyramid { facets: 8 }] {
        let r = solver(model).solve(&on_slope(30.0)).unwrap();
        assert_eq!(r.infeasible, Some(Infeasibility::Friction), "{model:?}");
    }
}

#[test]
fn the_pyramid_is_conservative() {
    // tan 25 = 0.466 < mu = 0.5, but > mu cos(pi/8) = 0.462, the inscribed pyramid's reach.
    let p = on_slope(25.0);
    assert!(solver(FrictionModel::Cone).solve(&p).unwrap().feasible());
    let r = solver(FrictionModel::Pyramid { facets: 8 })
        .solve(&p)
        .unwrap();
    assert_eq!(r.infeasible, Some(Infeasibility::Friction));
}

#[test]
fn four_ground_nodes_the_indeterminate_case() {
    // Node 3 (adjacent to 1 and 2) brought down to the mirror image of node 0 across edge 1-2.
    let mut pose = nominal();
    pose[3] = DVec3::new(0.0, -2.0 * 1.1547005383792515, 0.0);
    let p = StaticsProblem {
        pose,
        ground: vec![0, 1, 2, 3],
        normals: vec![DVec3::Z; 4],
        mu: 0.5,
    };
    let r = solver(FrictionModel::Cone).solve(&p).unwrap();
    assert!(r.member_forces.is_some());
    assert!(r.residual < 1e-8, "residual {}", r.residual);
    let total: DVec3 = r.reactions.iter().copied().sum();
    assert!((total.z - W).abs() < 1e-6 && total.truncate().length() < 1e-6);
    let truss = determinate_truss(&p.pose, &p.ground, &r.reactions);
    for (f, t) in r.member_forces.unwrap().iter().zip(&truss) {
        assert!((f - t).abs() < 1e-6);
    }
}

#[test]
fn member_force_limits_are_enforced() {
    let robot = Robot::new(&RobotConfig::default()).unwrap();
    let limits = ConstraintsConfig {
        f_comp: 20.0,
        ..ConstraintsConfig::default()
    };
    let s = StaticsSolver::new(robot, limits, FrictionModel::Cone);
    let r = s.solve(&on_slope(0.0)).unwrap();
    assert!(
        matches!(r.infeasible, Some(Infeasibility::MemberCompression(_))),
        "{:?}",
        r.infeasible
    );
}

#[test]
fn malformed_problems_are_refused() {
    let s = solver(FrictionModel::Cone);
    let mut p = on_slope(0.0);
    p.pose[4].x = f64::NAN;
    assert!(s.solve(&p).is_err());
    let mut p = on_slope(0.0);
    p.ground = vec![0, 1, 7];
    assert!(s.solve(&p).is_err());
    let mut p = on_slope(0.0);
    p.pose[1] = p.pose[0];
    assert!(s.solve(&p).is_err());
    let mut p = on_slope(0.0);
    p.normals[0] = DVec3::ZERO;
    assert!(s.solve(&p).is_err());
    let mut p = on_slope(0.0);
    p.mu = -1.0;
    assert!(s.solve(&p).is_err());
}

/// The reduced program (one unknown per member) and eq. (4) as written give the same member
/// forces, reactions and verdicts over tilted and distorted poses, three and four contacts.
#[test]
fn the_reduced_program_equals_the_full_one() {
    use vtt_statics::Formulation;
    let mut compared = 0;
    for model in [FrictionModel::Cone, FrictionModel::Pyramid { facets: 8 }] {
        let full = solver(model).with_formulation(Formulation::Full);
        let reduced = solver(model).with_formulation(Formulation::Reduced);
        for case in 0..40 {
            let mut p = on_slope(-30.0 + 1.6 * case as f64);
            for (i, q) in p.pose.iter_mut().enumerate().skip(3) {
                let t = (case * 7 + i * 3) as f64;
                *q += DVec3::new(0.3 * t.sin(), 0.3 * (1.3 * t).cos(), 0.2 * (0.7 * t).sin());
            }
            if case % 4 == 0 {
                // the fourth node down onto the plane of the first three
                let n = p.normals[0];
                let d = (p.pose[3] - p.pose[0]).dot(n);
                p.pose[3] -= n * d;
                p.ground.push(3);
                p.normals.push(n);
            }
            let a = full.solve(&p).unwrap();
            let b = reduced.solve(&p).unwrap();
            assert_eq!(a.infeasible, b.infeasible, "case {case}");
            assert!(
                b.residual.is_nan() || b.residual < 1e-7,
                "residual {}",
                b.residual
            );
            if let (Some(fa), Some(fb)) = (&a.member_forces, &b.member_forces) {
                for (x, y) in fa.iter().zip(fb) {
                    assert!((x - y).abs() < 1e-5, "case {case}: member force {x} vs {y}");
                }
                for (x, y) in a.reactions.iter().zip(&b.reactions) {
                    assert!(x.distance(*y) < 1e-5, "case {case}: reaction {x} vs {y}");
                }
                compared += 1;
            }
        }
    }
    assert!(compared > 30, "only {compared} solved cases compared");
}

#[test]
fn the_answer_does_not_depend_on_the_order_the_ground_nodes_are_listed_in() {
    // An uneven stance (slope and a displaced top) so that every reaction differs.
    let mut p = on_slope(12.0);
    p.pose[4] += DVec3::new(0.25, -0.1, 0.05);
    p.normals = vec![
        DVec3::new(0.1, 0.0, 1.0).normalize(),
        DVec3::new(0.0, -0.15, 1.0).normalize(),
        DVec3::Z,
    ];
    let s = solver(FrictionModel::Cone);
    let listed = s.solve(&p).unwrap();
    let order = [2, 0, 1];
    let shuffled = StaticsProblem {
        ground: order.iter().map(|&k| p.ground[k]).collect(),
        normals: order.iter().map(|&k| p.normals[k]).collect(),
        ..p.clone()
    };
    let other = s.solve(&shuffled).unwrap();
    assert_eq!(listed.member_forces, other.member_forces, "bit for bit");
    for (j, &k) in order.iter().enumerate() {
        assert_eq!(
            other.reactions[j], listed.reactions[k],
            "reaction of node {}",
            p.ground[k]
        );
        assert_eq!(other.friction_ratio[j], listed.friction_ratio[k]);
    }
    assert!(listed.reactions[0].distance(listed.reactions[1]) > 1.0);
}

/// The closed form (no cone active) and Clarabel give the same verdicts, forces and reactions
/// over tilted, distorted poses on uneven normals, and both paths are taken.
#[test]
fn the_closed_form_equals_the_cone_program() {
    use vtt_statics::solve::CLOSED_FORM;
    use vtt_statics::Formulation;
    let (mut closed, mut coned) = (0, 0);
    for model in [FrictionModel::Cone, FrictionModel::Pyramid { facets: 8 }] {
        for formulation in [Formulation::Reduced, Formulation::Full] {
            let fast = solver(model).with_formulation(formulation);
            let ipm = solver(model)
                .with_formulation(formulation)
                .with_closed_form(false);
            for case in 0..60 {
                let mut p = on_slope(-33.0 + 1.1 * case as f64);
                for (i, q) in p.pose.iter_mut().enumerate().skip(3) {
                    let t = (case * 5 + i * 11) as f64;
                    *q += DVec3::new(0.25 * t.cos(), 0.3 * (1.7 * t).sin(), 0.2 * t.sin());
                }
                for (k, n) in p.normals.iter_mut().enumerate() {
                    let t = (case * 3 + k) as f64;
                    *n = (*n + DVec3::new(0.2 * t.sin(), 0.2 * (2.1 * t).cos(), 0.0)).normalize();
                }
                let a = fast.solve(&p).unwrap();
                let b = ipm.solve(&p).unwrap();
                assert_ne!(b.solver_status, CLOSED_FORM);
                assert_eq!(a.infeasible, b.infeasible, "case {case}: {p:?}");
                if a.solver_status == CLOSED_FORM {
                    closed += 1;
                    assert!(a.residual < 1e-9, "residual {}", a.residual);
                    assert!(a.max_friction_ratio() <= 1.0);
                } else {
                    coned += 1;
                }
                if let (Some(fa), Some(fb)) = (&a.member_forces, &b.member_forces) {
                    for (x, y) in fa.iter().zip(fb) {
                        assert!((x - y).abs() < 1e-5, "case {case}: member force {x} vs {y}");
                    }
                    for (x, y) in a.reactions.iter().zip(&b.reactions) {
                        assert!(x.distance(*y) < 1e-5, "case {case}: reaction {x} vs {y}");
                    }
                }
            }
        }
    }
    assert!(
        closed > 60 && coned > 60,
        "closed form {closed}, Clarabel {coned}"
    );
}
