//! Eq. (4) for the eight convex deltahedra standing on flat ground, against shared/REFERENCE.md
//! ("The eight convex deltahedra as trusses"): the normal reactions (fixed by the load alone:
//! three contacts on a plane), and the member forces of the node equilibrium equations with
//! vertical reactions, computed here by least squares, independent of the plugin.

use glam::DVec3;
use vtt_robot::{ConstraintsConfig, Robot, RobotConfig};
use vtt_statics::{FrictionModel, StaticsProblem, StaticsSolver};

mod common;
use common::truss_forces;

/// REFERENCE.md on the rest face (the widest stance): sorted normal reactions, N.
const REST_REACTIONS: [(&str, [f64; 3]); 8] = [
    ("tetrahedron", [52.320, 52.320, 52.320]),
    ("triangular-bipyramid", [25.070, 100.280, 100.280]),
    ("octahedron", [98.100, 98.100, 98.100]),
    ("pentagonal-bipyramid", [66.882, 66.882, 229.207]),
    ("snub-disphenoid", [85.349, 85.349, 260.942]),
    ("triaugmented-triangular-prism", [166.770, 166.770, 166.770]),
    (
        "gyroelongated-square-bipyramid",
        [189.660, 189.660, 189.660],
    ),
    ("icosahedron", [235.440, 235.440, 235.440]),
];

fn robot(name: &str) -> Robot {
    Robot::new(&RobotConfig {
        topology: Some(name.into()),
        ..RobotConfig::default()
    })
    .unwrap()
}

fn solve(r: &Robot, pose: Vec<DVec3>, ground: [usize; 3]) -> vtt_statics::solve::StaticsResult {
    let solver = StaticsSolver::new(r.clone(), ConstraintsConfig::default(), FrictionModel::Cone);
    let p = StaticsProblem {
        pose,
        ground: ground.to_vec(),
        normals: vec![DVec3::Z; 3],
        mu: 0.5,
    };
    solver.solve(&p).unwrap()
}

fn sorted_normals(reactions: &[DVec3]) -> Vec<f64> {
    let mut z: Vec<f64> = reactions.iter().map(|r| r.z).collect();
    z.sort_by(f64::total_cmp);
    z
}

#[test]
fn every_deltahedron_on_its_rest_face_has_the_reference_reactions() {
    for (name, expect) in REST_REACTIONS {
        let r = robot(name);
        let s = solve(&r, r.nominal_pose(), r.rest_face());
        assert!(s.feasible() && s.residual < 1e-8, "{name}: {s:?}");
        for (got, want) in sorted_normals(&s.reactions).iter().zip(expect) {
            assert!((got - want).abs() < 1e-3, "{name}: {:?}", s.reactions);
        }
        // The plugin's forces balance every node with its own reactions.
        let forces = s.member_forces.clone().unwrap();
        let truss = truss_forces(&r, &r.nominal_pose(), &r.rest_face(), &s.reactions);
        for (f, t) in forces.iter().zip(&truss) {
            assert!((f - t).abs() < 1e-6, "{name}: {f} vs {t}");
        }
    }
}

#[test]
fn the_snub_disphenoid_on_both_face_classes_matches_the_reference() {
    let r = robot("snub-disphenoid");
    // (margin of the class, sorted normal reactions, member force range with vertical
    // reactions), REFERENCE.md.
    let classes = [
        (0.1076, [26.818, 202.411, 202.411], (-100.989, 48.493)),
        (0.3425, [85.349, 85.349, 260.942], (-100.923, 54.770)),
    ];
    for (margin, reactions, (lo, hi)) in classes {
        let face = *r
            .topology
            .faces
            .iter()
            .find(|&&f| (r.nominal_margin(f) - margin).abs() < 1e-3)
            .unwrap();
        let pose = r.standing_on(face);
        let s = solve(&r, pose.clone(), face);
        let normals = sorted_normals(&s.reactions);
        for (got, want) in normals.iter().zip(reactions) {
            assert!((got - want).abs() < 1e-3, "{face:?}: {normals:?}");
        }
        // Two of the three normal reactions are equal: the face's mirror symmetry.
        assert!((normals[0] - normals[1]).abs() < 1e-6 || (normals[1] - normals[2]).abs() < 1e-6);
        let vertical: Vec<DVec3> = (s.reactions.iter()).map(|q| DVec3::Z * q.z).collect();
        let t = truss_forces(&r, &pose, &face, &vertical);
        let (min, max) = t
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &f| (a.min(f), b.max(f)));
        assert!(
            (min - lo).abs() < 1e-3 && (max - hi).abs() < 1e-3,
            "{min} .. {max}"
        );
    }
}
