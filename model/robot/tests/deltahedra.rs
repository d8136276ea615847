//! The eight convex deltahedra against shared/REFERENCE.md ("The eight convex deltahedra as
//! trusses"): the nominal shape the model finds from the members alone, its centre-of-mass
//! margin and height on each class of faces, the extreme singular values of R over the free
//! nodes, and Table I standing on the rest face of flat ground.

use glam::DVec3;
use std::f64::consts::{FRAC_1_SQRT_2, SQRT_2};
use vtt_robot::constraints::{geometric_margins, Ground, Kind};
use vtt_robot::shape::worst_length_error;
use vtt_robot::topology::NAMED;
use vtt_robot::{ConstraintsConfig, Robot, RobotConfig};

/// REFERENCE.md for one topology.
struct Row {
    name: &'static str,
    /// The face classes: (faces, COM margin in metres).
    classes: &'static [(usize, f64)],
    /// On the rest face (the widest stance): COM height, metres, and the extreme singular
    /// values of R over the free nodes.
    height: f64,
    sigma: (f64, f64),
}

const fn row(
    name: &'static str,
    classes: &'static [(usize, f64)],
    height: f64,
    sigma: (f64, f64),
) -> Row {
    Row {
        name,
        classes,
        height,
        sigma,
    }
}

const REFERENCE: [Row; 8] = [
    // The tetrahedron's singular values are 1/sqrt(2) and sqrt(2) (0.7071 / 1.4142).
    row(
        "tetrahedron",
        &[(4, 0.5774)],
        0.4082,
        (FRAC_1_SQRT_2, SQRT_2),
    ),
    row(
        "triangular-bipyramid",
        &[(6, 0.1925)],
        0.5443,
        (0.4057, 1.6680),
    ),
    row("octahedron", &[(8, 0.5774)], 0.8165, (0.4370, 1.8113)),
    row(
        "pentagonal-bipyramid",
        &[(10, 0.3192)],
        0.8355,
        (0.3199, 1.8523),
    ),
    row(
        "snub-disphenoid",
        &[(8, 0.1076), (4, 0.3425)],
        1.1670,
        (0.2650, 1.9284),
    ),
    row(
        "triaugmented-triangular-prism",
        &[(12, 0.1059), (2, 0.5774)],
        1.0000,
        (0.2582, 1.8783),
    ),
    row(
        "gyroelongated-square-bipyramid",
        &[(8, -0.1092), (8, 0.5774)],
        1.1721,
        (0.2275, 1.9176),
    ),
    row("icosahedron", &[(20, 0.5774)], 1.5115, (0.1781, 1.8486)),
];

fn robot(name: &str) -> Robot {
    Robot::new(&RobotConfig {
        topology: Some(name.into()),
        ..RobotConfig::default()
    })
    .unwrap()
}

struct Flat;
impl Ground for Flat {
    fn surface(&self, _: f64, _: f64) -> Option<(f64, DVec3)> {
        Some((0.0, DVec3::Z))
    }
}

#[test]
fn every_member_of_every_nominal_shape_is_at_l_nom() {
    for name in NAMED {
        let r = robot(name);
        let error = worst_length_error(&r.topology, r.shape(), r.config.l_nom);
        assert!(error < 1e-9, "{name}: {error}");
        let pose = r.nominal_pose();
        assert!(worst_length_error(&r.topology, &pose, 2.0) < 1e-9, "{name}");
        for &g in &r.rest_face() {
            assert!(pose[g].z.abs() < 1e-12, "{name}: node {g} at {}", pose[g].z);
        }
        assert!((0..r.n()).all(|i| pose[i].z > -1e-12), "{name}: body above");
    }
}

#[test]
fn face_classes_com_heights_and_manipulability_match_the_reference() {
    for Row {
        name,
        classes,
        height,
        sigma: (smin, smax),
    } in REFERENCE
    {
        let r = robot(name);
        assert_eq!(r.rest_face(), [0, 1, 2], "{name}");
        let mut margins: Vec<f64> = (r.topology.faces.iter())
            .map(|&f| r.face_margin(&r.standing_on(f), f))
            .collect();
        margins.sort_by(f64::total_cmp);
        let mut expected = Vec::new();
        for &(count, m) in classes {
            expected.extend(std::iter::repeat_n(m, count));
        }
        expected.sort_by(f64::total_cmp);
        for (got, want) in margins.iter().zip(&expected) {
            assert!((got - want).abs() < 1e-4, "{name}: {margins:?}");
        }
        assert_eq!(margins.len(), expected.len(), "{name}");
        let pose = r.nominal_pose();
        assert!((r.com(&pose).z - height).abs() < 1e-4, "{name}: COM height");
        let sv = r.ik_jacobian_free(&pose, &[0, 1, 2]).singular_values();
        let (lo, hi) = (sv.min(), sv.max());
        assert!(
            (lo - smin).abs() < 1e-4 && (hi - smax).abs() < 1e-4,
            "{name}: {lo} {hi}"
        );
    }
}

#[test]
fn every_named_truss_stands_within_table_i_on_its_rest_face() {
    for name in NAMED {
        let r = robot(name);
        let violated: Vec<Kind> = geometric_margins(
            &r,
            &ConstraintsConfig::default(),
            &r.nominal_pose(),
            &[0, 1, 2],
            Some(&Flat),
        )
        .into_iter()
        .filter(|m| m.violated())
        .map(|m| m.kind)
        .collect();
        // REFERENCE.md: the icosahedron's smallest singular value is 0.178, below the paper's
        // kappa_min of 0.2 for the octahedron; every other bound holds.
        let expect: &[Kind] = match name {
            "icosahedron" => &[Kind::Manipulability],
            _ => &[],
        };
        assert_eq!(violated, expect, "{name}");
    }
}

#[test]
fn a_topology_given_by_its_members_finds_the_same_shape_as_its_name() {
    for name in NAMED {
        let named = robot(name);
        let given = Robot::new(&RobotConfig {
            node_count: named.n(),
            members: named.topology.members.clone(),
            ..RobotConfig::default()
        })
        .unwrap();
        let (a, b) = (named.shape(), given.shape());
        for i in 0..named.n() {
            for j in 0..named.n() {
                let d = a[i].distance(a[j]) - b[i].distance(b[j]);
                assert!(d.abs() < 1e-9, "{name}: nodes {i}, {j}");
            }
        }
        assert_eq!(named.rest_face(), given.rest_face(), "{name}");
    }
}

#[test]
fn only_the_tetrahedron_and_the_triangular_bipyramid_cannot_roll() {
    let cons = ConstraintsConfig::default();
    for name in NAMED {
        let why = vtt_robot::rolls::refusal(&robot(name), &cons);
        match name {
            "tetrahedron" => {
                let why = why.expect("the tetrahedron cannot roll");
                assert!(why.contains("no free node is left"), "{why}");
            }
            "triangular-bipyramid" => {
                let why = why.expect("the triangular bipyramid can but rock");
                assert!(
                    why.contains("cannot travel") && why.contains("length_max"),
                    "{why}"
                );
            }
            _ => assert_eq!(why, None, "{name}"),
        }
    }
}
