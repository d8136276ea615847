//! The hot kernels of a plan: FindPose, one constraint check, one statics solve (both
//! friction models; closed form and Clarabel) and one primitive transform; and one statics
//! solve of each convex deltahedron on its rest face (4 to 12 nodes, 6 to 30 members).
//! `cargo bench -p vtt-tests --bench kernels`.

use criterion::{criterion_group, criterion_main, Criterion};
use glam::{DVec2, DVec3};
use std::hint::black_box;
use vtt_mpt::transform::transform;
use vtt_mpt::{PrimitiveParams, Primitives};
use vtt_planner::plugin::NodeParams;
use vtt_planner::polygon::find_pose;
use vtt_planner::prt::{plan, PrtParams};
use vtt_planner::registry::{Hooks, SearchParams};
use vtt_robot::constraints::geometric_margins;
use vtt_robot::{ConstraintsConfig, PlanConfig, Robot, RobotConfig};
use vtt_statics::{Formulation, FrictionModel, StaticsProblem, StaticsSolver};
use vtt_terrain::{TerrainConfig, TerrainQuery};

fn kernels(c: &mut Criterion) {
    let robot = Robot::new(&RobotConfig::default()).unwrap();
    let cons = ConstraintsConfig::default();
    let cfg = TerrainConfig {
        generator: Some("holes".into()),
        ..TerrainConfig::default()
    };
    let mesh = vtt_terrain::plugin::build(&cfg, &PlanConfig::default(), std::path::Path::new("."))
        .unwrap();
    let terrain = TerrainQuery::new(mesh).unwrap();
    let mut solver = StaticsSolver::new(robot.clone(), cons.clone(), FrictionModel::Cone);
    let seq = {
        let mut ex = NodeParams::default().expander(&robot, &cons, &terrain, &mut solver);
        let p = plan(
            &mut ex,
            DVec2::new(3.0, 10.0),
            DVec2::new(27.0, 10.0),
            1,
            &PrtParams::default(),
            &SearchParams::default(),
            &mut Hooks {
                on_add: &mut |_| {},
                stop: &|| false,
            },
        )
        .unwrap();
        p.sequence_polygons()
            .into_iter()
            .cloned()
            .collect::<Vec<_>>()
    };
    let poly = &seq[5];
    c.bench_function("find_pose", |b| {
        b.iter(|| find_pose(&robot, black_box(&poly.feet), &poly.nodes))
    });
    c.bench_function("constraint_check", |b| {
        b.iter(|| {
            geometric_margins(
                &robot,
                &cons,
                black_box(&poly.pose),
                &poly.nodes,
                Some(&terrain),
            )
        })
    });
    let problem = StaticsProblem {
        pose: poly.pose.clone(),
        ground: poly.nodes.to_vec(),
        normals: vec![DVec3::Z; 3],
        mu: cons.mu,
    };
    c.bench_function("statics_socp", |b| {
        b.iter(|| solver.solve(black_box(&problem)).unwrap())
    });
    // The same question to Clarabel, as every question goes where a friction cone binds.
    let clarabel = StaticsSolver::new(robot.clone(), cons.clone(), FrictionModel::Cone)
        .with_closed_form(false);
    c.bench_function("statics_socp_clarabel", |b| {
        b.iter(|| clarabel.solve(black_box(&problem)).unwrap())
    });
    let full = StaticsSolver::new(robot.clone(), cons.clone(), FrictionModel::Cone)
        .with_formulation(Formulation::Full);
    c.bench_function("statics_socp_full", |b| {
        b.iter(|| full.solve(black_box(&problem)).unwrap())
    });
    let pyramid = StaticsSolver::new(
        robot.clone(),
        cons.clone(),
        FrictionModel::Pyramid { facets: 8 },
    );
    c.bench_function("statics_pyramid", |b| {
        b.iter(|| pyramid.solve(black_box(&problem)).unwrap())
    });
    let prim = Primitives::generate(&robot, &cons, &PrimitiveParams::default()).unwrap();
    c.bench_function("primitive_transform", |b| {
        b.iter(|| transform(&robot, &prim, black_box(&seq[5]), &seq[6]).unwrap())
    });
}

/// Eq. (4) for each named truss standing on its rest face on flat ground, closed form and
/// Clarabel: the cost of a statics question against the member count.
fn statics_by_topology(c: &mut Criterion) {
    let cons = ConstraintsConfig::default();
    for name in vtt_robot::topology::NAMED {
        let robot = Robot::new(&RobotConfig {
            topology: Some(name.into()),
            ..RobotConfig::default()
        })
        .unwrap();
        let problem = StaticsProblem {
            pose: robot.nominal_pose(),
            ground: robot.rest_face().to_vec(),
            normals: vec![DVec3::Z; 3],
            mu: cons.mu,
        };
        let m = robot.topology.members.len();
        let closed = StaticsSolver::new(robot.clone(), cons.clone(), FrictionModel::Cone);
        c.bench_function(&format!("statics_closed_form/{m}_members_{name}"), |b| {
            b.iter(|| closed.solve(black_box(&problem)).unwrap())
        });
        let clarabel = closed.clone().with_closed_form(false);
        c.bench_function(&format!("statics_clarabel/{m}_members_{name}"), |b| {
            b.iter(|| clarabel.solve(black_box(&problem)).unwrap())
        });
    }
}

criterion_group!(benches, kernels, statics_by_topology);
criterion_main!(benches);
