//! PRT (Algorithm 1) in-process with the real statics solver.

#[path = "planning/common/mod.rs"]
mod common;

use common::*;
use vtt_planner::prt::{plan, PrtParams};
use vtt_planner::registry::{Hooks, SearchParams};
use vtt_planner::PlanError;
use vtt_robot::PlanConfig;

fn run(s: &Setup, seed: u64, search: &SearchParams) -> Result<vtt_planner::Plan, PlanError> {
    run_with(s, seed, search, &PrtParams::default())
}

fn run_with(
    s: &Setup,
    seed: u64,
    search: &SearchParams,
    params: &PrtParams,
) -> Result<vtt_planner::Plan, PlanError> {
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
        search,
        &mut Hooks {
            on_add: &mut |_| added += 1,
            stop: &|| false,
        },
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
    let p = run(&s, 1, &SearchParams::default()).unwrap();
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
    let a = run(&s, 7, &SearchParams::default()).unwrap();
    let b = run(&s, 7, &SearchParams::default()).unwrap();
    assert_eq!(a, b);
}

#[test]
fn seeded_environments_with_and_without_tc() {
    for env in ["holes", "spikes", "hills"] {
        for tc in [true, false] {
            let s = setup(env, 1, tc, PlanConfig::default());
            let t = std::time::Instant::now();
            let p = run(&s, 1, &SearchParams::default())
                .unwrap_or_else(|e| panic!("{env} tc={tc}: {e}"));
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
    common::trench_mesh(121, 81, 13.0..=17.0)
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
        run(&s, 1, &SearchParams::default()).unwrap_err(),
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
        run(&s, 1, &SearchParams::default()).unwrap_err(),
        PlanError::GoalExcluded([12.9, 10.0])
    );
    // A start straddling the trench edge: the nominal face there cannot stand, so the start
    // polygon is searched; without adaptation (the paper's behaviour) it is refused, naming
    // the best try.
    let s = setup_mesh(
        trench(),
        true,
        PlanConfig {
            start: [12.5, 10.0],
            goal: [5.0, 10.0],
            seed: 1,
        },
    );
    let (start, goal) = s.start_goal();
    let mut statics = s.statics.clone();
    let mut fixed = s.expander(&mut statics);
    fixed.adapt = vtt_planner::expand::Adapt::new(false, 2.0, 0.3, 2, 1.1, 3.25);
    let e = fixed.start(start, goal).unwrap_err();
    assert!(matches!(e, PlanError::StartInfeasible(_)), "{e}");
    assert!(
        e.to_string()
            .contains("tried 1 polygons around (12.50, 10.00); the best"),
        "{e}"
    );
    let mut statics = s.statics.clone();
    let root = s.expander(&mut statics).start(start, goal).unwrap();
    assert!(root.contains_xy(start));
    s.assert_pose_valid(&root, &mut s.statics.clone());
    assert!(root.feet.iter().all(|f| f.x < 12.75), "{:?}", root.feet);
}

#[test]
fn an_unreachable_goal_is_refused_as_exhausted() {
    let s = setup_mesh(
        trench(),
        true,
        PlanConfig {
            start: [5.0, 10.0],
            goal: [25.0, 10.0],
            seed: 1,
        },
    );
    let e = run(&s, 1, &SearchParams::default()).unwrap_err();
    match e {
        PlanError::Exhausted {
            tree, nearest_m, ..
        } => {
            assert!(tree > 50, "the tree covered the near side: {tree}");
            assert!(nearest_m > 8.0, "nothing crossed the trench: {nearest_m}");
        }
        ref e => panic!("{e}"),
    }
    assert!(e
        .to_string()
        .starts_with("exhausted: every polygon reachable from the start was tried"));
    // A budget that runs out first is reported as the budget, not as exhaustion.
    let small = SearchParams {
        max_iterations: 50,
        ..SearchParams::default()
    };
    let e = run(&s, 1, &small).unwrap_err();
    assert!(matches!(e, PlanError::Budget { iterations: 50, .. }), "{e}");
    assert!(e.to_string().starts_with("budget spent"), "{e}");
}

#[test]
fn astar_reaches_the_goal_on_every_environment() {
    for env in ["flat", "holes", "spikes", "hills"] {
        let s = setup(env, 1, true, PlanConfig::default());
        let p = s.astar().unwrap_or_else(|e| panic!("{env}: {e}"));
        eprintln!("astar {env}: tree {}, S {}", p.tree.len(), p.sequence.len());
        s.assert_valid(&p);
        let again = s.astar().unwrap();
        assert_eq!(p, again, "deterministic");
    }
}

fn paper() -> PrtParams {
    PrtParams {
        mode: "paper".into(),
        ..PrtParams::default()
    }
}

/// `mode = "paper"` is Algorithm 1 as written: on the paper's environments it plans valid,
/// seeded sequences, and its tree shows what vtt's PRT leaves out: the same edge rolled over
/// more than once (a used foot stays in Foot_set), polygons within vtt's 0.25 m duplicate
/// radius of each other, and every foot FootGen made at L_nom from its parent's edge, moved
/// at most the distortion margin.
#[test]
fn the_paper_mode_plans_as_algorithm_1_is_written() {
    let search = SearchParams::default();
    let (mut repeated_edges, mut near_pairs) = (0, 0);
    for env in ["holes", "spikes", "hills"] {
        let s = setup(env, 1, true, PlanConfig::default());
        let p = run_with(&s, 3, &search, &paper()).unwrap_or_else(|e| panic!("{env}: {e}"));
        s.assert_valid(&p);
        assert_eq!(
            p,
            run_with(&s, 3, &search, &paper()).unwrap(),
            "{env}: seeded"
        );
        let l_nom = s.robot.config.l_nom;
        for q in &p.tree[1..] {
            let parent = &p.tree[q.parent.unwrap() as usize];
            let new = (0..3).find(|&k| !parent.feet.contains(&q.feet[k])).unwrap();
            let old: Vec<_> = (0..3).filter(|&k| k != new).collect();
            for k in old {
                let reach = q.feet[k].truncate().distance(q.feet[new].truncate());
                let most = l_nom + search.distortion_margin + 1e-9;
                assert!(reach <= most, "{env}: polygon {} reaches {reach} m", q.id);
            }
        }
        let mut edges: Vec<(u32, [u64; 2])> = (p.tree[1..].iter())
            .map(|q| {
                let parent = &p.tree[q.parent.unwrap() as usize];
                let mut shared: Vec<u64> = (q.feet.iter())
                    .filter(|f| parent.feet.contains(f))
                    .map(|f| f.x.to_bits() ^ f.y.to_bits())
                    .collect();
                shared.sort_unstable();
                (parent.id, [shared[0], shared[1]])
            })
            .collect();
        let n = edges.len();
        edges.sort_unstable();
        edges.dedup();
        repeated_edges += n - edges.len();
        for (i, a) in p.tree.iter().enumerate() {
            near_pairs += (p.tree[i + 1..].iter())
                .filter(|b| a.centroid().truncate().distance(b.centroid().truncate()) < 0.25)
                .count();
        }
    }
    assert!(repeated_edges > 0, "a used foot stays in Foot_set");
    assert!(near_pairs > 0, "no duplicate check");
}

/// vtt's PRT on the same problems never rolls the same edge twice and keeps polygons apart:
/// the counterpart of the paper mode's test, so that one cannot pass for the other.
#[test]
fn the_vtt_mode_sets_used_feet_aside_and_refuses_duplicates() {
    for env in ["holes", "spikes", "hills"] {
        let s = setup(env, 1, true, PlanConfig::default());
        let p = run(&s, 3, &SearchParams::default()).unwrap();
        for (i, a) in p.tree.iter().enumerate() {
            for b in &p.tree[i + 1..] {
                let d = a.centroid().truncate().distance(b.centroid().truncate());
                assert!(
                    d >= 0.25,
                    "{env}: polygons {} and {} {d} m apart",
                    a.id,
                    b.id
                );
            }
        }
    }
}

#[test]
fn an_unknown_mode_is_refused_by_name() {
    let s = setup("flat", 1, true, PlanConfig::default());
    let bad = PrtParams {
        mode: "literal".into(),
        ..PrtParams::default()
    };
    let e = run_with(&s, 1, &SearchParams::default(), &bad).unwrap_err();
    assert!(e.to_string().contains("\"literal\" is neither"), "{e}");
}
