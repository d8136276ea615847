//! Statics asked in batches gives the search that asks one by one, with the real statics
//! solver: several successors of one polygon made at once (same polygons, ids and
//! duplicates), and PRT asking ahead of need (same plan, polygons published in order).

#[path = "planning/common/mod.rs"]
mod common;

use common::*;
use glam::{DVec2, DVec3};
use vtt_planner::expand::Expander;
use vtt_planner::prt::PrtParams;
use vtt_planner::registry::{Hooks, SearchParams};
use vtt_planner::Polygon;
use vtt_robot::constraints::{ForceState, StaticsOracle, StaticsQuery};
use vtt_robot::PlanConfig;
use vtt_statics::StaticsSolver;

/// Which poses a [`Rigged`] oracle calls unable to stand, by pose and ground nodes.
type Refusal = Box<dyn Fn(&[DVec3], &[usize]) -> bool>;

/// The real solver, counting its batches, that calls a pose `refuse` picks unable to stand
/// (friction ratio 5).
struct Rigged {
    solver: StaticsSolver,
    refuse: Refusal,
    /// Sizes of the batches asked ([`StaticsOracle::forces_many`]).
    batches: Vec<usize>,
    /// Questions asked alone.
    singles: usize,
}

impl Rigged {
    fn new(solver: &StaticsSolver, refuse: impl Fn(&[DVec3], &[usize]) -> bool + 'static) -> Self {
        Self {
            solver: solver.clone(),
            refuse: Box::new(refuse),
            batches: Vec::new(),
            singles: 0,
        }
    }

    fn rig(&self, pose: &[DVec3], ground: &[usize], mut s: ForceState) -> ForceState {
        if (self.refuse)(pose, ground) {
            s.max_friction_ratio = 5.0;
        }
        s
    }
}

/// Refuses a pose with a foot at `at`.
fn foot_at(at: DVec3) -> impl Fn(&[DVec3], &[usize]) -> bool {
    move |pose, ground| ground.iter().any(|&g| pose[g] == at)
}

impl StaticsOracle for Rigged {
    fn mu(&self) -> f64 {
        self.solver.mu()
    }

    fn forces_with_mu(
        &mut self,
        pose: &[DVec3],
        ground: &[usize],
        normals: &[DVec3],
        mu: f64,
    ) -> Result<ForceState, String> {
        self.singles += 1;
        let s = self.solver.forces_with_mu(pose, ground, normals, mu)?;
        Ok(self.rig(pose, ground, s))
    }

    fn forces_many(&mut self, queries: &[StaticsQuery]) -> Result<Vec<ForceState>, String> {
        self.batches.push(queries.len());
        let answers = self.solver.forces_many(queries)?;
        let rigged = queries.iter().zip(answers);
        Ok(rigged
            .map(|(q, s)| self.rig(&q.pose, &q.ground, s))
            .collect())
    }
}

/// Tries from the start polygon of hills: each candidate's foot, then feet 3 cm and 6 cm
/// beside the first (duplicates of whichever of them is made first), one off the terrain.
fn tries(ex: &mut Expander, root: &vtt_planner::Polygon) -> Vec<(usize, DVec3, usize)> {
    let mut out = Vec::new();
    for c in ex.candidates(root) {
        out.push((c.edge, c.foot, c.node));
        if out.len() == 1 {
            for d in [0.03, 0.06] {
                let moved = ex.distort(c.foot, c.foot.truncate() + DVec2::new(0.0, d), d);
                out.push((c.edge, moved.expect("hills is standable there"), c.node));
            }
        }
    }
    let (e, n) = (out[0].0, out[0].2);
    out.push((e, DVec3::new(-1e3, -1e3, 0.0), n));
    out
}

#[test]
fn successors_made_at_once_are_those_made_one_by_one() {
    let s = setup("hills", 1, true, PlanConfig::default());
    let (start, goal) = s.start_goal();
    let (first_foot, feet) = {
        let mut oracle = s.statics.clone();
        let mut ex = s.expander(&mut oracle);
        let root = ex.start(start, goal).unwrap();
        (tries(&mut ex, &root)[0].1, ex.candidates(&root).len())
    };
    assert_eq!(feet, 3, "the start polygon rolls over each of its edges");
    // Unrigged, then with the first try refused: the tries beside it are asked again.
    for refused in [DVec3::splat(f64::NAN), first_foot] {
        let mut one = Rigged::new(&s.statics, foot_at(refused));
        let mut many = Rigged::new(&s.statics, foot_at(refused));
        let (by_one, at_once) = {
            let mut ex = s.expander(&mut one);
            let root = ex.start(start, goal).unwrap();
            ex.record(&root);
            let t = tries(&mut ex, &root);
            let mut made = Vec::new();
            for &(edge, foot, node) in &t {
                if let Ok(p) = ex
                    .make(&root, edge, foot, node, 1 + made.len() as u32)
                    .unwrap()
                {
                    ex.record(&p);
                    made.push(p);
                }
            }
            let mut ex = s.expander(&mut many);
            let root = ex.start(start, goal).unwrap();
            ex.record(&root);
            (made, ex.make_many(&root, &t, 1).unwrap())
        };
        assert_eq!(
            by_one.len(),
            feet,
            "refused {refused}: one polygon per edge"
        );
        assert_eq!(by_one, at_once, "refused {refused}");
        assert!(one.batches.is_empty(), "one by one asks no batch");
        if refused.is_nan() {
            // Each candidate's foot in one batch; the feet beside the first are duplicates.
            assert_eq!(many.batches, [feet]);
        } else {
            // The first refused: the foot 3 cm beside it is asked next, and made.
            assert!(at_once.iter().all(|p| !p.feet.contains(&refused)));
            assert_eq!(many.batches, [feet, 1]);
        }
    }
}

/// PRT on `s` from seed 1 with `lookahead` and the statics of `oracle`: the plan and every
/// polygon published, in order.
fn prt(s: &Setup, oracle: &mut Rigged, lookahead: u32) -> (vtt_planner::Plan, Vec<Polygon>) {
    let (start, goal) = s.start_goal();
    let params = PrtParams {
        statics_lookahead: lookahead,
        ..PrtParams::default()
    };
    let mut published = Vec::new();
    let mut ex = s.expander(oracle);
    let plan = vtt_planner::prt::plan(
        &mut ex,
        start,
        goal,
        1,
        &params,
        &SearchParams::default(),
        &mut Hooks {
            on_add: &mut |p| published.push(p.clone()),
            stop: &|| false,
        },
    )
    .unwrap();
    (plan, published)
}

/// PRT with lookahead 1, 3, 8 and 32 on `env`, poses refused by `refuse` (besides the
/// solver's own refusals): the plan and the polygons published are those of asking one by
/// one, and every question is counted. Returns the batches asked at lookahead 8 and one by
/// one.
fn same_plan_asking_ahead(env: &str, refuse: fn(&[DVec3], &[usize]) -> bool) -> (usize, usize) {
    let s = setup(env, 1, true, PlanConfig::default());
    let mut by_one = Rigged::new(&s.statics, refuse);
    let (reference, published) = prt(&s, &mut by_one, 1);
    assert_eq!(
        published, reference.tree,
        "{env}: every polygon published once, in order"
    );
    assert!(by_one.batches.iter().all(|&n| n == 1), "{env}");
    let mut at_eight = 0;
    for lookahead in [3, 8, 32] {
        let mut ahead = Rigged::new(&s.statics, refuse);
        let (plan, published) = prt(&s, &mut ahead, lookahead);
        let same = vtt_planner::Plan {
            statics_calls: reference.statics_calls,
            ..plan.clone()
        };
        assert_eq!(same, reference, "{env}, lookahead {lookahead}");
        assert_eq!(published, reference.tree, "{env}, lookahead {lookahead}");
        // The start polygon's search asks alone.
        assert_eq!(
            ahead.singles, by_one.singles,
            "{env}: the same start search"
        );
        let asked = ahead.batches.iter().sum::<usize>() + ahead.singles;
        assert_eq!(
            asked as u64, plan.statics_calls,
            "{env}: every question counted"
        );
        eprintln!(
            "{env} lookahead {lookahead}: {} batches, {asked} questions (one by one: {})",
            ahead.batches.len(),
            by_one.batches.len()
        );
        if lookahead == 8 {
            at_eight = ahead.batches.len();
        }
    }
    (at_eight, by_one.batches.len())
}

#[test]
fn prt_asking_ahead_makes_the_plan_of_asking_one_by_one() {
    for env in ["holes", "hills", "fbm"] {
        // The solver's answers alone: few guesses are wrong, and batches are few.
        let (ahead, by_one) = same_plan_asking_ahead(env, |_, _| false);
        assert!(
            3 * ahead < by_one,
            "{env}: {ahead} batches against {by_one}"
        );
        // One pose in five refused by its first foot's bits: many guesses are wrong.
        let (ahead, by_one) =
            same_plan_asking_ahead(env, |pose, ground| pose[ground[0]].x.to_bits() % 5 == 0);
        assert!(ahead < by_one, "{env}: {ahead} batches against {by_one}");
    }
}
