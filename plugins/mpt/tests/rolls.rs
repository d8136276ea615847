//! The primitives of every named topology: how their rolls fall into classes, MatchNode as a
//! symmetry of the body, and the truss that cannot roll refused before any search.

use vtt_mpt::{PrimitiveParams, Primitives, Roll};
use vtt_robot::rolls::{rolls, symmetry};
use vtt_robot::topology::NAMED;
use vtt_robot::{ConstraintsConfig, Robot, RobotConfig};

fn robot(name: &str, kappa_min: f64) -> (Robot, ConstraintsConfig) {
    let r = Robot::new(&RobotConfig {
        topology: Some(name.into()),
        ..RobotConfig::default()
    })
    .unwrap();
    let cons = ConstraintsConfig {
        kappa_min,
        ..ConstraintsConfig::default()
    };
    (r, cons)
}

#[test]
fn every_face_rolls_over_each_of_its_edges_and_face_transitive_trusses_have_one_class() {
    for name in NAMED {
        let (r, cons) = robot(name, 0.15);
        let all = rolls(&r);
        assert_eq!(all.len(), 3 * r.topology.faces.len(), "{name}");
        // Refused before any search (their own tests below).
        if ["tetrahedron", "triangular-bipyramid"].contains(&name) {
            continue;
        }
        let p = Primitives::generate(&r, &cons, &PrimitiveParams::default()).unwrap();
        let counted: usize = p.classes.iter().map(|c| c.members).sum();
        assert_eq!(counted, all.len(), "{name}");
        let transitive = ["octahedron", "icosahedron"].contains(&name);
        assert_eq!(
            p.classes.len() == 1,
            transitive,
            "{name}: {}",
            p.classes.len()
        );
        // Each class's first roll matches itself by the identity.
        for c in &p.classes {
            let id: Vec<usize> = (0..r.n()).collect();
            assert_eq!(symmetry(&r, c.roll, c.roll), Some(id), "{name}");
        }
    }
}

#[test]
fn the_octahedrons_match_is_its_old_permutation() {
    // Before any other topology, MatchNode was [c, a, b, front, opposite(a), opposite(b)].
    let (r, _) = robot("octahedron", 0.2);
    let opposite = |x: usize| (x + 3) % 6;
    let first = Roll {
        start: [0, 1, 2],
        front: 3,
    };
    for roll in rolls(&r) {
        let [c, a, b] = roll.start;
        let perm = symmetry(&r, first, roll).unwrap();
        assert_eq!(perm, vec![c, a, b, roll.front, opposite(a), opposite(b)]);
    }
}

#[test]
fn the_gyroelongated_bipyramid_never_rolls_onto_a_face_it_cannot_stand_on() {
    let (r, cons) = robot("gyroelongated-square-bipyramid", 0.2);
    let p = Primitives::generate(&r, &cons, &PrimitiveParams::default()).unwrap();
    for roll in rolls(&r) {
        let standable = |f: [usize; 3]| r.face_margin(&r.standing_on(f), f) >= 0.1;
        let got = p.matching(&r, roll).unwrap();
        if !standable(roll.start) || !standable(roll.end()) {
            let why = got.expect_err("no primitive onto or from a face that tips");
            assert!(why.contains("stability margin"), "{why}");
        }
    }
}

#[test]
fn the_tetrahedron_is_refused_before_any_search_with_the_reason() {
    let (r, cons) = robot("tetrahedron", 0.2);
    let e = Primitives::generate(&r, &cons, &PrimitiveParams::default()).unwrap_err();
    let e = e.to_string();
    assert!(
        e.contains("tetrahedron: no roll") && e.contains("no free node"),
        "{e}"
    );
}

#[test]
fn the_triangular_bipyramid_is_refused_because_it_can_only_rock() {
    let (r, cons) = robot("triangular-bipyramid", 0.2);
    let e = Primitives::generate(&r, &cons, &PrimitiveParams::default()).unwrap_err();
    let e = e.to_string();
    assert!(e.contains("triangular-bipyramid: cannot travel"), "{e}");
    // The rolls over an apex edge land a node joined to the lifted one: the stance of four
    // feet stretches that member beyond l_max.
    assert!(e.contains("length_max"), "{e}");
}
