//! The conformance suite: every planner of `vtt_planner::PLANNERS` and the template
//! `planner-greedy` (examples/), on the same problems, in process with the real statics solver
//! (Clarabel) and real terrain queries (parry3d). A planner registered in `PLANNERS` is run
//! here as soon as it is added; a planner in a crate of its own adds one line to `planners()`.

#[path = "planning/common/mod.rs"]
mod common;

use std::cell::Cell;

use common::{setup, setup_mesh, Setup};
use vtt_planner::registry::{Hooks, Planner, Problem};
use vtt_planner::{Plan, PlanError, PLANNERS};

/// The planners under test.
fn planners() -> Vec<&'static dyn Planner> {
    let mut all = PLANNERS.to_vec();
    all.push(&planner_greedy::Greedy);
    all
}
use vtt_robot::PlanConfig;

/// The planner's declared params, defaults filled in, with `overrides` applied.
fn params(p: &dyn Planner, overrides: &[(&str, serde_json::Value)]) -> vtt_node::Params {
    let mut map: vtt_node::Params = vtt_planner::plugin::descriptor(p)
        .params
        .into_iter()
        .map(|d| (d.name, d.default))
        .collect();
    for (k, v) in overrides {
        map.insert(k.to_string(), v.clone());
    }
    map
}

/// The problem of `s`: its start, goal and seed.
fn problem(s: &Setup) -> Problem {
    let (start, goal) = s.start_goal();
    Problem {
        start,
        goal,
        seed: s.plan.seed,
    }
}

/// Solves `s`'s plan with `p`; returns the result and the polygons `on_add` saw.
fn solve(
    p: &dyn Planner,
    s: &Setup,
    params: &vtt_node::Params,
    stop: &dyn Fn() -> bool,
) -> (Result<Plan, PlanError>, Vec<u32>) {
    let mut statics = s.statics.clone();
    let mut ex = s.expander(&mut statics);
    let problem = problem(s);
    let mut added = Vec::new();
    let mut on_add = |q: &vtt_planner::Polygon| added.push(q.id);
    let mut hooks = Hooks {
        on_add: &mut on_add,
        stop,
    };
    let r = p.solve(&mut ex, &problem, params, &mut hooks);
    (r, added)
}

/// 14 m x 10 m of flat ground cut by a 3 m wide, 3 m deep trench at x = 6..9: the far side
/// cannot be reached.
fn moat() -> Setup {
    let mesh = common::trench_mesh(57, 41, 6.0..=9.0);
    let plan = PlanConfig {
        start: [2.5, 5.0],
        goal: [11.5, 5.0],
        seed: 1,
    };
    setup_mesh(mesh, true, plan)
}

#[test]
fn every_planner_plans_valid_sequences_on_the_same_problems() {
    // A diagonal on flat ground (no axis the code could be aligned with) and the paper's
    // holes environment.
    let flat = PlanConfig {
        start: [4.0, 4.5],
        goal: [23.5, 15.0],
        seed: 3,
    };
    let cases = [
        setup("flat", 2, true, flat),
        setup("holes", 1, true, PlanConfig::default()),
    ];
    for p in planners() {
        for s in &cases {
            let (r, added) = solve(p, s, &params(p, &[]), &|| false);
            let plan = r.unwrap_or_else(|e| panic!("{}: {e}", p.name()));
            s.assert_valid(&plan);
            let ids: Vec<u32> = plan.tree.iter().map(|q| q.id).collect();
            assert_eq!(
                added,
                ids,
                "{}: on_add saw every polygon, in order",
                p.name()
            );
            assert!(
                plan.iterations > 0 && plan.statics_calls > 0,
                "{}",
                p.name()
            );
        }
    }
}

#[test]
fn every_planner_gives_the_same_plan_for_the_same_problem() {
    let s = setup("hills", 2, true, PlanConfig::default());
    for p in planners() {
        let feet = |r: Result<Plan, PlanError>| -> Vec<_> {
            let plan = r.unwrap_or_else(|e| panic!("{}: {e}", p.name()));
            plan.sequence_polygons().iter().map(|q| q.feet).collect()
        };
        let a = feet(solve(p, &s, &params(p, &[]), &|| false).0);
        let b = feet(solve(p, &s, &params(p, &[]), &|| false).0);
        assert_eq!(a, b, "{}", p.name());
    }
}

#[test]
fn every_planner_names_why_it_failed() {
    let s = moat();
    for p in planners() {
        let name = p.name();
        let (r, added) = solve(p, &s, &params(p, &[]), &|| false);
        match r {
            Err(PlanError::Exhausted {
                tree, nearest_m, ..
            }) => {
                assert_eq!(tree, added.len(), "{name}");
                assert!(
                    nearest_m > 2.5,
                    "{name}: nothing crossed the trench: {nearest_m}"
                );
            }
            other => panic!("{name}: expected exhaustion, got {other:?}"),
        }
        let small = params(p, &[("max_iterations", 3.into())]);
        let (r, _) = solve(p, &s, &small, &|| false);
        assert!(
            matches!(r, Err(PlanError::Budget { iterations: 3, .. })),
            "{name}: {r:?}"
        );
        let polls = Cell::new(0);
        let stop = || {
            polls.set(polls.get() + 1);
            polls.get() > 5
        };
        let (r, _) = solve(p, &s, &params(p, &[]), &stop);
        assert_eq!(r.unwrap_err(), PlanError::Stopped, "{name}");
        let bad = params(p, &[("max_iterations", "many".into())]);
        let e = solve(p, &s, &bad, &|| false).0.unwrap_err();
        assert!(
            matches!(e, PlanError::Params(_)) && e.to_string().contains("max_iterations"),
            "{name}: {e}"
        );
    }
}

#[test]
fn every_planner_refuses_a_goal_off_the_terrain() {
    let plan = PlanConfig {
        start: [5.0, 10.0],
        goal: [45.0, 10.0],
        seed: 1,
    };
    let s = setup("flat", 1, true, plan);
    for p in planners() {
        let (r, _) = solve(p, &s, &params(p, &[]), &|| false);
        assert_eq!(
            r.unwrap_err(),
            PlanError::GoalOutside([45.0, 10.0]),
            "{}",
            p.name()
        );
    }
}

/// The sequence after MPT refused `step` of `first`, and the one after that with the same
/// refusal made again from scratch (determinism).
fn replanned(p: &dyn Planner, s: &Setup, step: usize) -> (Plan, Plan, Plan) {
    let run = || {
        let mut statics = s.statics.clone();
        let mut ex = s.expander(&mut statics);
        let problem = problem(s);
        let mut on_add = |_: &vtt_planner::Polygon| {};
        let mut hooks = Hooks {
            on_add: &mut on_add,
            stop: &|| false,
        };
        let params = params(p, &[]);
        let mut search = p.search(&mut ex, &problem, &params, &mut hooks).unwrap();
        let first = search.next(&mut ex, &mut hooks).unwrap();
        ex.refuse(search.tree(), &first.sequence, step).unwrap();
        let second = search.next(&mut ex, &mut hooks).unwrap();
        (first, second)
    };
    let (first, second) = run();
    let (_, again) = run();
    (first, second, again)
}

/// Every planner of `PLANNERS` replans around a refused transition: the new sequence keeps
/// the accepted part, walks the tree (each pair a parent and its child), reaches the goal,
/// never takes the refused transition nor rolls from the same polygon onto the refused place
/// again; the loop is deterministic for a fixed seed.
#[test]
fn every_planner_replans_around_a_refused_step() {
    let s = setup("holes", 1, true, PlanConfig::default());
    for p in PLANNERS {
        for step in [0, 4] {
            let (first, second, again) = replanned(*p, &s, step);
            let name = p.name();
            assert_eq!(second.sequence, again.sequence, "{name}: deterministic");
            let seq = &second.sequence;
            assert_eq!(
                seq[..=step],
                first.sequence[..=step],
                "{name}: accepted part kept"
            );
            let tree = &second.tree;
            let (from, to) = (first.sequence[step], first.sequence[step + 1]);
            let refused = tree[to as usize].centroid().truncate();
            for w in seq.windows(2) {
                let (a, b) = (&tree[w[0] as usize], &tree[w[1] as usize]);
                assert!(
                    a.parent == Some(b.id) || b.parent == Some(a.id),
                    "{name}: {w:?}"
                );
                assert_ne!((w[0], w[1]), (from, to), "{name}: refused step sent again");
                let again = b.centroid().truncate().distance(refused) < 0.25;
                assert!(!(w[0] == from && again), "{name}: the refused place again");
            }
            let last = &tree[*seq.last().unwrap() as usize];
            assert!(
                last.contains_xy(s.start_goal().1),
                "{name}: reaches the goal"
            );
            assert!(
                second.tree.len() >= first.tree.len(),
                "{name}: the tree is kept"
            );
        }
    }
}
