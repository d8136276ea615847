//! Eqs. (8)-(9): the transformed primitive starts and ends exactly on the sequence's poses.

use glam::DVec3;
use vtt_mpt::transform::remap;
use vtt_mpt::{Primitive, PrimitiveParams};
use vtt_robot::{ConstraintsConfig, Robot, RobotConfig};

#[test]
fn remap_hits_both_end_poses_exactly() {
    let robot = Robot::new(&RobotConfig::default()).unwrap();
    let prim = Primitive::generate(
        &robot,
        &ConstraintsConfig::default(),
        &PrimitiveParams::default(),
    )
    .unwrap();
    let start: Vec<DVec3> = prim
        .first()
        .iter()
        .map(|p| *p + DVec3::new(3.0, -1.0, 0.2))
        .collect();
    let end: Vec<DVec3> = prim
        .last()
        .iter()
        .enumerate()
        .map(|(i, p)| *p + DVec3::new(3.1, -0.9, 0.1 * i as f64))
        .collect();
    let out = remap(&prim.frames, &start, &end);
    for i in 0..6 {
        assert!(out[0].nodes[i].distance(start[i]) < 1e-12);
        assert!(out.last().unwrap().nodes[i].distance(end[i]) < 1e-12);
    }
    // Pivot nodes 1 and 2 do not move in the primitive: linear blend, still exact at the ends.
    assert!(out[out.len() / 2].nodes[1].distance(start[1]) <= start[1].distance(end[1]));
}

#[test]
fn a_primitive_mapped_onto_itself_is_unchanged() {
    let robot = Robot::new(&RobotConfig::default()).unwrap();
    let prim = Primitive::generate(
        &robot,
        &ConstraintsConfig::default(),
        &PrimitiveParams::default(),
    )
    .unwrap();
    let out = remap(&prim.frames, prim.first(), prim.last());
    for (a, b) in out.iter().zip(&prim.frames) {
        for i in 0..6 {
            assert!(a.nodes[i].distance(b.nodes[i]) < 1e-12);
        }
    }
}
