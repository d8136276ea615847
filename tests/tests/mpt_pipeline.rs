//! Algorithm 2 in-process on planned sequences, with the real statics solver.

use glam::{DVec2, DVec3};
use vtt_mpt::mpt::{run, Checker, MptParams};
use vtt_mpt::{PrimitiveParams, Primitives};
use vtt_planner::plugin::NodeParams;
use vtt_planner::prt::{plan, PrtParams};
use vtt_planner::registry::{Hooks, SearchParams};
use vtt_robot::constraints::StaticsOracle;
use vtt_robot::{ConstraintsConfig, PlanConfig, Robot, RobotConfig};
use vtt_statics::{FrictionModel, StaticsSolver};
use vtt_terrain::classify::{characterize, SlopeRule};
use vtt_terrain::{TerrainConfig, TerrainQuery};

fn terrain(env: &str, tc: bool) -> TerrainQuery {
    seeded_terrain(env, 1, tc)
}

fn seeded_terrain(env: &str, seed: u64, tc: bool) -> TerrainQuery {
    let plan = PlanConfig::default();
    let cfg = TerrainConfig {
        generator: Some(env.into()),
        seed,
        ..TerrainConfig::default()
    };
    let mut mesh = vtt_terrain::plugin::build(&cfg, &plan, std::path::Path::new(".")).unwrap();
    if tc {
        characterize(
            &mut mesh,
            &SlopeRule {
                mu: 0.5,
                h: 3f64.sqrt(),
                keep_band_fraction: 0.25,
                keep_radius_fraction: 1.0,
            },
        );
    }
    TerrainQuery::new(mesh).unwrap()
}

/// S planned in-process by PRT from (3, 10) to (27, 10) with planner seed `seed`.
fn plan_sequence(
    robot: &Robot,
    cons: &ConstraintsConfig,
    t: &TerrainQuery,
    statics: &mut StaticsSolver,
    seed: u64,
    friction_limit: f64,
) -> Vec<vtt_planner::Polygon> {
    let mut ex = NodeParams {
        friction_limit,
        ..NodeParams::default()
    }
    .expander(robot, cons, t, statics);
    let p = plan(
        &mut ex,
        DVec2::new(3.0, 10.0),
        DVec2::new(27.0, 10.0),
        seed,
        &PrtParams::default(),
        &SearchParams::default(),
        &mut Hooks {
            on_add: &mut |_| {},
            stop: &|| false,
        },
    )
    .unwrap();
    p.sequence_polygons().into_iter().cloned().collect()
}

#[test]
fn trajectories_on_every_environment_satisfy_every_constraint() {
    let robot = Robot::new(&RobotConfig::default()).unwrap();
    let cons = ConstraintsConfig::default();
    let prim = Primitives::generate(&robot, &cons, &PrimitiveParams::default()).unwrap();
    for env in ["flat", "holes", "spikes", "hills"] {
        for tc in [true, false] {
            let t = terrain(env, tc);
            let mut statics = StaticsSolver::new(robot.clone(), cons.clone(), FrictionModel::Cone);
            let seq = plan_sequence(
                &robot,
                &cons,
                &t,
                &mut statics,
                1,
                vtt_planner::DEFAULT_FRICTION_LIMIT,
            );
            let mut checker = Checker {
                robot: &robot,
                cons: &cons,
                terrain: &t,
                statics: &mut statics,
                statics_calls: 0,
            };
            let clock = std::time::Instant::now();
            let r = run(
                &mut checker,
                &prim,
                &seq,
                &MptParams::default(),
                &mut |_| {},
                &|| false,
            )
            .unwrap_or_else(|e| panic!("{env} tc={tc}: {e}"));
            eprintln!(
                "{env} tc={tc}: {} steps, {} frames, {} revisions, {} statics, {:.2} s",
                seq.len() - 1,
                r.frames.len(),
                r.revisions,
                r.statics_calls,
                clock.elapsed().as_secs_f64()
            );
            // Every frame re-checked from scratch.
            let mut fresh = StaticsSolver::new(robot.clone(), cons.clone(), FrictionModel::Cone);
            let mut check = Checker {
                robot: &robot,
                cons: &cons,
                terrain: &t,
                statics: &mut fresh,
                statics_calls: 0,
            };
            for (k, f) in r.frames.iter().enumerate() {
                let (v, _) = check.check(&f.nodes, &f.ground).unwrap();
                assert!(v.is_empty(), "{env} tc={tc} frame {k}: {v:?}");
            }
            // Ends on the sequence's poses; ground nodes fixed while in contact.
            assert_eq!(r.frames[0].nodes, seq[0].pose);
            assert_eq!(r.frames.last().unwrap().nodes, seq.last().unwrap().pose);
            for w in r.frames.windows(2) {
                for g in w[0].ground.iter().filter(|g| w[1].ground.contains(g)) {
                    assert!(
                        w[0].nodes[*g].distance(w[1].nodes[*g]) < 1e-9,
                        "{env}: ground node {g} slid"
                    );
                }
            }
        }
    }
}

#[test]
fn revision_fixes_a_planted_violation() {
    let robot = Robot::new(&RobotConfig::default()).unwrap();
    let cons = ConstraintsConfig::default();
    let prim = vtt_mpt::Primitive::generate(&robot, &cons, &PrimitiveParams::default()).unwrap();
    let t = terrain("flat", true);
    let mut statics = StaticsSolver::new(robot.clone(), cons.clone(), FrictionModel::Cone);
    let mut checker = Checker {
        robot: &robot,
        cons: &cons,
        terrain: &t,
        statics: &mut statics,
        statics_calls: 0,
    };
    let mut f = prim.frames[prim.frames.len() / 2].clone();
    for p in f.nodes.iter_mut() {
        *p += DVec3::new(10.0, 10.0, 0.0);
    }
    for g in &f.ground.clone() {
        f.nodes[*g].z = t.surface_at(f.nodes[*g].x, f.nodes[*g].y).unwrap().p[2];
    }
    let free = (0..6).find(|i| !f.ground.contains(i)).unwrap();
    f.nodes[free] += DVec3::new(0.0, 0.0, 1.6);
    let (v, _) = checker.check(&f.nodes, &f.ground).unwrap();
    assert!(
        v.iter()
            .any(|m| m.kind == vtt_robot::constraints::Kind::LengthMax),
        "planted: {v:?}"
    );
    let fixed = checker.revise(&f, &MptParams::default()).unwrap().unwrap();
    let (v, _) = checker.check(&fixed, &f.ground).unwrap();
    assert!(v.is_empty(), "{v:?}");
    for g in &f.ground {
        assert_eq!(fixed[*g], f.nodes[*g], "ground nodes stay");
    }
}

/// Spikes, terrain and planner seed 8, terrain characterization on (a bench case): the tree
/// reaches a foot on a 50-degree flank kept near a spike's base whose nominal pose uses its
/// whole friction cone. Planned with the default friction reserve, every frame of every raw
/// (unrevised) step stands; planned without one (limit 1), a step has frames no reaction can
/// hold.
#[test]
fn the_friction_reserve_keeps_every_step_standing() {
    let robot = Robot::new(&RobotConfig::default()).unwrap();
    let cons = ConstraintsConfig::default();
    let prim = Primitives::generate(&robot, &cons, &PrimitiveParams::default()).unwrap();
    let t = seeded_terrain("spikes", 8, true);
    let infeasible_frames = |friction_limit: f64| {
        let mut statics = StaticsSolver::new(robot.clone(), cons.clone(), FrictionModel::Cone);
        let seq = plan_sequence(&robot, &cons, &t, &mut statics, 8, friction_limit);
        let mut count = 0;
        for w in seq.windows(2) {
            for f in vtt_mpt::transform::transform(&robot, &prim, &w[0], &w[1]).unwrap() {
                let normals = t.normals_under(&f.nodes, &f.ground).unwrap();
                let s = statics.forces(&f.nodes, &f.ground, &normals).unwrap();
                count += s.member_forces.is_none() as usize;
            }
        }
        count
    };
    assert_eq!(infeasible_frames(vtt_planner::DEFAULT_FRICTION_LIMIT), 0);
    assert!(
        infeasible_frames(1.0) > 0,
        "the case no longer exercises the reserve"
    );
}
