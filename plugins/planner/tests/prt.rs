//! PRT (Algorithm 1) in-process with the real statics solver.

mod common;

use common::*;
use vtt_planner::prt::{plan, PrtParams};
use vtt_planner::PlanError;
use vtt_robot::PlanConfig;

fn run(s: &Setup, seed: u64, params: &PrtParams) -> Result<vtt_planner::Plan, PlanError> {
    let mut statics = s.statics.clone();
    let mut ex = s.expander(&mut statics);
    let (start, goal) = s.start_goal();
    let mut added = 0;
    let r = plan(
        &mut ex,
        start,
        goal,
        seed,
        params,
        &mut |_| added += 1,
        &|| false,
    );
    if let Ok(p) = &r {
        assert_eq!(added, p.tree.len(), "every added polygon was published");
    }
    r
}

#[test]
fn flat_ground_twenty_metres() {
    let s = setup(
        "flat",
        1,
        true,
        PlanConfig {
            start: [5.0, 10.0],
            goal: [25.0, 10.0],
            seed: 1,
        },
    );
    let t = std::time::Instant::now();
    let p = run(&s, 1, &PrtParams::default()).unwrap();
    eprintln!(
        "flat: {} polygons in tree, {} in S, {} iterations, {:.2} s",
        p.tree.len(),
        p.sequence.len(),
        p.iterations,
        t.elapsed().as_secs_f64()
    );
    s.assert_valid(&p);
    assert!(
        p.sequence.len() >= 12,
        "a 20 m roll takes a dozen steps or more"
    );
}

#[test]
fn same_seed_same_plan() {
    let s = setup("holes", 1, true, PlanConfig::default());
    let a = run(&s, 7, &PrtParams::default()).unwrap();
    let b = run(&s, 7, &PrtParams::default()).unwrap();
    assert_eq!(a, b);
}

#[test]
fn seeded_environments_with_and_without_tc() {
    for env in ["holes", "spikes", "hills"] {
        for tc in [true, false] {
            let s = setup(env, 1, tc, PlanConfig::default());
            let t = std::time::Instant::now();
            let p =
                run(&s, 1, &PrtParams::default()).unwrap_or_else(|e| panic!("{env} tc={tc}: {e}"));
            eprintln!(
                "{env} tc={tc}: tree {}, S {}, {} iterations, {} statics, {:.2} s",
                p.tree.len(),
                p.sequence.len(),
                p.iterations,
                p.statics_calls,
                t.elapsed().as_secs_f64()
            );
            s.assert_valid(&p);
        }
    }
}

/// 30 m x 20 m of flat ground with a 4 m wide, 3 m deep trench across it at x = 13..17.
fn trench() -> vtt_terrain::TerrainMesh {
    let (nx, ny, res) = (121, 81, 0.25);
    let h: Vec<f64> = (0..nx * ny)
        .map(|k| {
            let x = (k % nx) as f64 * res;
            if (13.0..=17.0).contains(&x) {
                -3.0
            } else {
                0.0
            }
        })
        .collect();
    vtt_terrain::TerrainMesh::from_heightmap(nx, ny, res, [0.0, 0.0], &h).unwrap()
}

#[test]
fn failures_are_named() {
    let plan = PlanConfig {
        start: [5.0, 10.0],
        goal: [45.0, 10.0],
        seed: 1,
    };
    let s = setup("flat", 1, true, plan);
    assert_eq!(
        run(&s, 1, &PrtParams::default()).unwrap_err(),
        PlanError::GoalOutside([45.0, 10.0])
    );
    // The goal on a trench wall (excluded with terrain characterization).
    let s = setup_mesh(
        trench(),
        true,
        PlanConfig {
            start: [5.0, 10.0],
            goal: [12.9, 10.0],
            seed: 1,
        },
    );
    assert_eq!(
        run(&s, 1, &PrtParams::default()).unwrap_err(),
        PlanError::GoalExcluded([12.9, 10.0])
    );
    // A start pose straddling the trench edge cannot stand.
    let s = setup_mesh(
        trench(),
        true,
        PlanConfig {
            start: [12.5, 10.0],
            goal: [25.0, 10.0],
            seed: 1,
        },
    );
    let e = run(&s, 1, &PrtParams::default()).unwrap_err();
    assert!(matches!(e, PlanError::StartInfeasible(_)), "{e}");
}

#[test]
fn an_unreachable_goal_fails_within_the_budget() {
    let s = setup_mesh(
        trench(),
        true,
        PlanConfig {
            start: [5.0, 10.0],
            goal: [25.0, 10.0],
            seed: 1,
        },
    );
    let params = PrtParams {
        max_seconds: 10.0,
        ..PrtParams::default()
    };
    let t = std::time::Instant::now();
    let e = run(&s, 1, &params).unwrap_err();
    assert!(t.elapsed().as_secs_f64() < 12.0);
    match e {
        PlanError::Budget {
            tree, nearest_m, ..
        } => {
            assert!(tree > 10, "the tree grew on the near side");
            assert!(nearest_m > 8.0, "nothing crossed the trench: {nearest_m}");
        }
        e => panic!("{e}"),
    }
    assert!(e
        .to_string()
        .contains("no polygon reached the goal within the budget"));
}

#[test]
fn astar_reaches_the_goal_on_every_environment() {
    use vtt_planner::astar::{plan as astar, AstarParams};
    for env in ["flat", "holes", "spikes", "hills"] {
        let s = setup(env, 1, true, PlanConfig::default());
        let mut statics = s.statics.clone();
        let mut ex = s.expander(&mut statics);
        let (start, goal) = s.start_goal();
        let t = std::time::Instant::now();
        let p = astar(
            &mut ex,
            start,
            goal,
            &AstarParams::default(),
            &mut |_| {},
            &|| false,
        )
        .unwrap_or_else(|e| panic!("{env}: {e}"));
        eprintln!(
            "astar {env}: tree {}, S {}, {:.2} s",
            p.tree.len(),
            p.sequence.len(),
            t.elapsed().as_secs_f64()
        );
        s.assert_valid(&p);
        let again = astar(
            &mut s.expander(&mut s.statics.clone()),
            start,
            goal,
            &AstarParams::default(),
            &mut |_| {},
            &|| false,
        )
        .unwrap();
        assert_eq!(p, again, "deterministic");
    }
}
