//! The judge's own geometry and statics (`vtt_tools::verify::{geometry, statics}`) against the
//! robot model's margins and the statics plugin's solver, frame by frame, on a real holes plan
//! made in-process and on the same frames disturbed: where the two implementations disagree,
//! one of them is wrong.

use std::collections::BTreeMap;
use std::path::Path;

use glam::DVec3;
use rand_chacha::ChaCha8Rng;
use rand_core::{Rng, SeedableRng};
use vtt_mpt::plan_file::PlanFile;
use vtt_robot::constraints::geometric_margins;
use vtt_robot::{ConstraintsConfig, Robot};
use vtt_statics::{Formulation, FrictionModel, StaticsSolver};
use vtt_terrain::TerrainQuery;
use vtt_tools::verify::geometry::{margins, Model, Surface};

/// A holes plan (seed 1), made in this process, and its terrain. The graph check asks the
/// built plugin executables (`cargo build --release --workspace --bins`) for their ports.
fn holes_plan() -> (PlanFile, vtt_terrain::TerrainMesh, ConstraintsConfig, Robot) {
    let exe = std::env::current_exe().unwrap();
    let release = exe.parent().and_then(Path::parent).unwrap();
    std::env::set_var(vtt::registry::PLUGIN_DIR_ENV, release);
    let g = vtt::graph::Graph::load(Path::new("../graphs/holes.toml"), &[]).unwrap();
    let cg = vtt::check::check(g).map_err(|e| format!("{e:?}")).unwrap();
    let out = std::env::temp_dir().join(format!("vtt-judge-agrees-{}", std::process::id()));
    let (_, plan) = vtt_tools::bench::in_process(&cg, &out).unwrap();
    std::fs::remove_dir_all(&out).unwrap();
    let f = &cg.graph.file;
    let mesh = vtt_terrain::plugin::build(&f.terrain, &f.plan, &cg.graph.dir()).unwrap();
    (
        plan,
        mesh,
        f.constraints.clone(),
        Robot::new(&f.robot).unwrap(),
    )
}

/// The frames of `plan` every `stride`, each as it is, with its free nodes moved by up to
/// `reach` and by up to `3 reach` metres (seeded), with one free node sunk by `reach`, and
/// with a ground node lifted 2 cm, as (nodes, ground nodes).
fn frames(plan: &PlanFile, stride: usize, reach: f64) -> Vec<(Vec<DVec3>, Vec<usize>)> {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut unit = move || (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0;
    let mut out = Vec::new();
    for f in plan.trajectory.frames.iter().step_by(stride) {
        let nodes: Vec<DVec3> = f.nodes.iter().map(|&q| DVec3::from_array(q)).collect();
        let mut moved = |by: f64| {
            let mut out = nodes.clone();
            for (i, q) in out.iter_mut().enumerate() {
                if !f.ground_nodes.contains(&i) {
                    *q += DVec3::new(unit(), unit(), unit()) * by;
                }
            }
            out
        };
        let (near, far) = (moved(reach), moved(3.0 * reach));
        let mut lifted = nodes.clone();
        lifted[f.ground_nodes[0]].z += 0.02;
        let mut sunk = nodes.clone();
        if let Some(i) = (0..nodes.len()).find(|i| !f.ground_nodes.contains(i)) {
            sunk[i].z -= reach;
        }
        for p in [nodes, near, far, sunk, lifted] {
            out.push((p, f.ground_nodes.clone()));
        }
    }
    out
}

/// The smallest margin of each kind.
fn least(ms: impl IntoIterator<Item = (&'static str, f64)>) -> BTreeMap<&'static str, f64> {
    let mut out = BTreeMap::new();
    for (k, m) in ms {
        let e = out.entry(k).or_insert(f64::INFINITY);
        *e = f64::min(*e, m);
    }
    out
}

#[test]
fn the_judge_and_the_planners_agree_on_every_margin_and_force() {
    let (plan, mesh, cons, robot) = holes_plan();
    let model = Model::new(&robot.config, robot.topology.members.clone());
    let surface = Surface::new(&mesh).unwrap();
    let terrain = TerrainQuery::new(mesh).unwrap();
    let mut cones = StaticsSolver::new(robot.clone(), cons.clone(), FrictionModel::Cone)
        .with_formulation(Formulation::Full)
        .with_closed_form(false);
    let reduced = StaticsSolver::new(robot.clone(), cons.clone(), FrictionModel::Cone);
    let radius = robot.config.member_diameter / 2.0;
    let (mut compared, mut violated, mut solved) = (0, 0, 0);
    let mut kinds = std::collections::BTreeSet::new();
    for (k, (p, ground)) in frames(&plan, 23, 0.5).into_iter().enumerate() {
        let judge = least(margins(&model, &cons, &surface, &p, &ground));
        let model_margins = geometric_margins(&robot, &cons, &p, &ground, Some(&terrain));
        let planner = least(model_margins.iter().map(|m| (m.kind.name(), m.value)));
        for (kind, &j) in &judge {
            let m = planner[kind];
            if *kind == "member_clearance" {
                // The judge's margin is capped at the radius (clear is clear): compare the
                // verdicts, outside a 2 mm band where the two depth searches may differ.
                if m.min(radius) < -2e-3 || j < -2e-3 {
                    assert!(m < 0.0 && j < 0.0, "frame {k}: {kind} judge {j}, model {m}");
                }
            } else {
                assert!(
                    (j - m).abs() < 1e-9,
                    "frame {k}: {kind} judge {j}, model {m}"
                );
            }
            if j < 0.0 {
                violated += 1;
                kinds.insert(*kind);
            }
        }
        assert_eq!(
            judge.len(),
            planner.len(),
            "frame {k}: {judge:?} {planner:?}"
        );
        compared += 1;
        let normals = terrain.normals_under(&p, &ground).unwrap();
        let theirs = reduced.solve(&vtt_statics::StaticsProblem {
            pose: p.clone(),
            ground: ground.clone(),
            normals,
            mu: cons.mu,
        });
        let mine =
            vtt_tools::verify::statics::solve(&model, &surface, cons.mu, &mut cones, &p, &ground);
        match (mine, theirs.ok().and_then(|r| r.member_forces)) {
            (Ok((forces, _)), Some(other)) => {
                for (a, b) in forces.iter().zip(&other) {
                    assert!(
                        (a - b).abs() < 1e-4 * (1.0 + robot.weight()),
                        "frame {k}: {a} vs {b}"
                    );
                }
                solved += 1;
            }
            (Err(kind), None) => assert!(kind == "friction" || kind == "statics_infeasible"),
            (mine, other) => panic!("frame {k}: judge {mine:?}, plugin {other:?}"),
        }
    }
    eprintln!("{compared} frames compared, {violated} violated kinds, {solved} statics");
    assert!(compared > 600, "{compared} frames compared");
    assert!(
        violated > 300,
        "only {violated} violated margins: the disturbance is too small"
    );
    assert!(solved > 300, "{solved} statics compared");
    assert_eq!(
        kinds.len(),
        10,
        "every geometric kind violated somewhere: {kinds:?}"
    );
}
