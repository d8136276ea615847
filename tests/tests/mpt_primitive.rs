//! The motion primitive on flat ground: closure and feasibility of every frame.

use glam::DVec3;
use vtt_mpt::{Primitive, PrimitiveParams};
use vtt_robot::constraints::{force_margins, geometric_margins, Ground, StaticsOracle};
use vtt_robot::{ConstraintsConfig, Robot, RobotConfig};
use vtt_statics::{FrictionModel, StaticsSolver};

struct Flat;
impl Ground for Flat {
    fn surface(&self, _: f64, _: f64) -> Option<(f64, DVec3)> {
        Some((0.0, DVec3::Z))
    }
}

#[test]
fn every_frame_is_feasible_on_flat_ground() {
    let robot = Robot::new(&RobotConfig::default()).unwrap();
    let cons = ConstraintsConfig::default();
    let prim = Primitive::generate(&robot, &cons, &PrimitiveParams::default()).unwrap();
    let mut statics = StaticsSolver::new(robot.clone(), cons.clone(), FrictionModel::Cone);
    let mut phases = std::collections::BTreeMap::new();
    for (k, f) in prim.frames.iter().enumerate() {
        *phases.entry(f.phase as u32).or_insert(0) += 1;
        let m = geometric_margins(&robot, &cons, &f.nodes, &f.ground, Some(&Flat));
        let bad: Vec<_> = m
            .iter()
            .filter(|m| m.violated())
            .map(|m| (m.kind, m.index, m.value))
            .collect();
        assert!(bad.is_empty(), "frame {k} ({:?}): {bad:?}", f.phase);
        let s = statics
            .forces(&f.nodes, &f.ground, &vec![DVec3::Z; f.ground.len()])
            .unwrap();
        let bad: Vec<_> = force_margins(&cons, 6, &s)
            .into_iter()
            .filter(|m| m.violated())
            .collect();
        assert!(bad.is_empty(), "frame {k} ({:?}): {bad:?}", f.phase);
    }
    assert_eq!(phases.len(), 4, "all four phases: {phases:?}");
    eprintln!("primitive: {} frames {phases:?}", prim.frames.len());
}

#[test]
fn first_and_last_pose_chain() {
    let robot = Robot::new(&RobotConfig::default()).unwrap();
    let prim = Primitive::generate(
        &robot,
        &ConstraintsConfig::default(),
        &PrimitiveParams::default(),
    )
    .unwrap();
    let (a, b) = (prim.first(), prim.last());
    // Relabel 0 <-> 3: the distance matrices agree, so the poses differ by a rigid motion.
    let sigma = [3, 1, 2, 0, 4, 5];
    for i in 0..6 {
        for j in 0..6 {
            let da = a[i].distance(a[j]);
            let db = b[sigma[i]].distance(b[sigma[j]]);
            assert!((da - db).abs() < 1e-6, "{i}-{j}: {da} vs {db}");
        }
    }
    // Node 3 landed on the mirror of node 0 across edge (1, 2), and 1, 2 never moved.
    assert!(b[3].distance(a[1] + a[2] - a[0]) < 1e-9);
    for f in &prim.frames {
        assert_eq!(f.nodes[1], a[1]);
        assert_eq!(f.nodes[2], a[2]);
    }
}

#[test]
fn no_node_jumps_between_frames() {
    let robot = Robot::new(&RobotConfig::default()).unwrap();
    let cons = ConstraintsConfig::default();
    let prim = Primitive::generate(&robot, &cons, &PrimitiveParams::default()).unwrap();
    // Within the bound `vtt verify` applies, with room for the transform to stretch steps.
    for (k, w) in prim.frames.windows(2).enumerate() {
        for i in 0..6 {
            let d = w[0].nodes[i].distance(w[1].nodes[i]);
            assert!(
                d <= 0.7 * cons.max_frame_step,
                "frame {k} node {i} moves {d}"
            );
        }
    }
}

#[test]
fn every_class_primitive_holds_on_flat_ground_once_revised() {
    let cons = ConstraintsConfig::default();
    let terrain = vtt_mpt::flat::flat_ground();
    let params = (vtt_mpt::plugin::NodeParams::default().flat()).expect("on by default");
    for name in vtt_robot::topology::NAMED {
        let robot = Robot::new(&RobotConfig {
            topology: Some(name.into()),
            ..RobotConfig::default()
        })
        .unwrap();
        // The icosahedron at Table I's fraction of its nominal manipulability (trusses.md).
        let cons = match name {
            "icosahedron" => ConstraintsConfig {
                kappa_min: 0.08,
                ..cons.clone()
            },
            _ => cons.clone(),
        };
        let Ok(mut prims) = vtt_mpt::Primitives::generate(&robot, &cons, &Default::default())
        else {
            continue; // refused up front (tetrahedron, triangular bipyramid)
        };
        let generated = prims.clone();
        let mut statics = StaticsSolver::new(robot.clone(), cons.clone(), FrictionModel::Cone);
        let flat = prims
            .revise_on_flat(&robot, &cons, &mut statics, &params)
            .unwrap();
        let mut statics = StaticsSolver::new(robot.clone(), cons.clone(), FrictionModel::Cone);
        let mut checker = vtt_mpt::mpt::Checker {
            robot: &robot,
            cons: &cons,
            terrain: &terrain,
            statics: &mut statics,
            statics_calls: 0,
        };
        for (c, before) in prims.classes.iter().zip(&generated.classes) {
            let (Ok(p), Ok(b)) = (&c.primitive, &before.primitive) else {
                continue;
            };
            // The ends are kept, so primitives still chain.
            assert_eq!(p.frames[0], b.frames[0], "{name} {}", c.roll);
            assert_eq!(p.frames.last(), b.frames.last(), "{name} {}", c.roll);
            let kept = (flat.notes.iter())
                .any(|n| n.starts_with(&c.roll.to_string()) && n.contains("kept as generated"));
            // A foot on the ground in two frames in a row stays where it is.
            for (k, w) in p.frames.windows(2).enumerate() {
                for g in w[1].ground.iter().filter(|g| w[0].ground.contains(g)) {
                    let moved = w[0].nodes[*g].distance(w[1].nodes[*g]);
                    assert!(
                        moved <= 1e-9,
                        "{name} {} frame {k} foot {g} moved {moved} m",
                        c.roll
                    );
                }
            }
            for (k, f) in p.frames.iter().enumerate() {
                let (v, _) = checker.check(&f.nodes, &f.ground).unwrap();
                assert!(kept || v.is_empty(), "{name} {} frame {k}: {v:?}", c.roll);
            }
        }
        if name == "octahedron" {
            assert!(flat.notes.is_empty(), "{:?}", flat.notes);
            assert_eq!(
                prims, generated,
                "the octahedron's primitive is left as it was"
            );
        }
        eprintln!("{name}: {:?}", flat.notes);
    }
}
