//! The logging code against a memory sink: real terrain, a real PRT plan and a real MPT
//! trajectory go in; the chunks are decoded and their paths, row counts and values compared
//! with what went in.

use glam::DVec2;
use vtt_mpt::mpt::{run, Checker, MptParams};
use vtt_mpt::{PrimitiveParams, Primitives};
use vtt_planner::plugin::NodeParams;
use vtt_planner::prt::{plan, PrtParams};
use vtt_planner::registry::{Hooks, SearchParams};
use vtt_robot::{ConstraintsConfig, PlanConfig, Robot, RobotConfig};
use vtt_schemas::TrajectoryFrame;
use vtt_statics::{FrictionModel, StaticsSolver};
use vtt_terrain::classify::{characterize, SlopeRule};
use vtt_terrain::{TerrainConfig, TerrainQuery};
use vtt_viz::inspect::Recording;
use vtt_viz::scene::Scene;

#[test]
fn a_plan_logged_to_memory_reads_back_whole() {
    let robot = Robot::new(&RobotConfig::default()).unwrap();
    let cons = ConstraintsConfig::default();
    let cfg = TerrainConfig {
        generator: Some("holes".into()),
        ..TerrainConfig::default()
    };
    let mut mesh =
        vtt_terrain::plugin::build(&cfg, &PlanConfig::default(), std::path::Path::new("."))
            .unwrap();
    characterize(
        &mut mesh,
        &SlopeRule {
            mu: cons.mu,
            h: RobotConfig::default().support_height(),
            keep_band_fraction: 0.25,
            keep_radius_fraction: 1.0,
        },
    );
    let (_, excluded, kept) = mesh.class_counts();
    assert!(excluded > 0 && kept > 0, "holes terrain has every class");
    let (rec, storage) = vtt_viz::rerun::RecordingStreamBuilder::new("vtt-test")
        .memory()
        .unwrap();
    let scene = Scene::new(rec, robot.clone(), cons.clone());
    scene.terrain(&mesh).unwrap();
    let triangles = mesh.triangles.len();
    let terrain = TerrainQuery::new(mesh).unwrap();
    scene
        .plan_ends([3.0, 10.0, 0.0], [27.0, 10.0, 0.0])
        .unwrap();

    let mut statics = StaticsSolver::new(robot.clone(), cons.clone(), FrictionModel::Cone);
    let mut added = Vec::new();
    let p = {
        let mut ex = NodeParams::default().expander(&robot, &cons, &terrain, &mut statics);
        plan(
            &mut ex,
            DVec2::new(3.0, 10.0),
            DVec2::new(27.0, 10.0),
            1,
            &PrtParams::default(),
            &SearchParams::default(),
            &mut Hooks {
                on_add: &mut |poly| added.push(vtt_planner::plugin::to_wire(poly, None)),
                stop: &|| false,
            },
        )
        .unwrap()
    };
    for w in &added {
        scene.tree_polygon(w).unwrap();
    }
    let seq: Vec<_> = p.sequence_polygons().into_iter().cloned().collect();
    let wire_seq: Vec<_> = seq
        .iter()
        .enumerate()
        .map(|(i, q)| vtt_planner::plugin::to_wire(q, Some((i, seq.len(), p.tree.len(), 0.0, 1))))
        .collect();
    scene.sequence(&wire_seq).unwrap();

    // The first four steps of the trajectory are plenty for the plots.
    let prim = Primitives::generate(&robot, &cons, &PrimitiveParams::default()).unwrap();
    let mut checker = Checker {
        robot: &robot,
        cons: &cons,
        terrain: &terrain,
        statics: &mut statics,
        statics_calls: 0,
    };
    let traj = run(
        &mut checker,
        &prim,
        &seq[..5],
        &MptParams::default(),
        &mut |_| {},
        &|| false,
    )
    .unwrap();
    let frames: Vec<TrajectoryFrame> = traj
        .frames
        .iter()
        .enumerate()
        .map(|(k, f)| vtt_mpt::plugin::wire_frame(f, k + 1 == traj.frames.len(), (1, 1)))
        .collect();
    for f in &frames {
        scene.frame(f).unwrap();
    }
    scene.recording().flush_blocking().unwrap();
    let r = Recording::from_messages(storage.take()).unwrap();

    assert!(r.is_static("terrain"));
    assert_eq!(r.mesh_triangles("terrain"), vec![triangles]);
    for end in ["plan/start", "plan/goal"] {
        assert!(r.is_static(end));
        assert_eq!(r.rows(end), 1);
    }
    assert_eq!(r.entities_under("prt/tree").len(), p.tree.len());
    assert_eq!(added.len(), p.tree.len());
    assert_eq!(r.strips("prt/sequence"), vec![seq.len()]);
    assert_eq!(r.rows("robot/members"), frames.len());
    assert_eq!(r.strips("robot/members"), vec![12; frames.len()]);
    assert_eq!(r.rows("robot/nodes"), frames.len());
    for m in [0, 5, 11] {
        let s = r.series(&format!("plots/member_force/{m}"));
        assert_eq!(s.len(), frames.len());
        for ((t, v), f) in s.iter().zip(&frames) {
            assert!((t - f.t).abs() < 1e-6, "time {t} vs {}", f.t);
            assert_eq!(*v, f.member_forces[m]);
            assert!(*v <= cons.f_tens && -*v <= cons.f_comp);
        }
        let l = r.series(&format!("plots/member_length/{m}"));
        assert!(l.iter().all(|(_, v)| (cons.l_min..=cons.l_max).contains(v)));
    }
    // Physics in the plots: every frame stands with friction to spare and the centre of mass
    // at least the stability margin inside the support polygon.
    let friction = r.series("plots/friction_ratio");
    assert_eq!(friction.len(), frames.len());
    assert!(friction.iter().all(|(_, v)| *v <= 1.0 + 1e-6));
    let stability = r.series("plots/stability_margin");
    assert_eq!(stability.len(), frames.len());
    assert!(
        stability
            .iter()
            .all(|(_, v)| *v >= cons.stability_margin - 1e-6),
        "{stability:?}"
    );
}
