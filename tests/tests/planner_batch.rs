//! Several successors of one polygon made at once (their statics in batches) are the ones
//! made one by one: same polygons, same ids, same duplicates, with the real statics solver.

#[path = "planning/common/mod.rs"]
mod common;

use common::*;
use glam::{DVec2, DVec3};
use vtt_planner::expand::Expander;
use vtt_robot::constraints::{ForceState, StaticsOracle, StaticsQuery};
use vtt_robot::PlanConfig;
use vtt_statics::StaticsSolver;

/// The real solver, counting its batches, that calls a pose with a foot at `refused` unable
/// to stand (friction ratio 5).
struct Rigged {
    solver: StaticsSolver,
    refused: DVec3,
    /// Sizes of the batches asked ([`StaticsOracle::forces_many`]).
    batches: Vec<usize>,
}

impl Rigged {
    fn rig(&self, pose: &[DVec3], ground: &[usize], mut s: ForceState) -> ForceState {
        if ground.iter().any(|&g| pose[g] == self.refused) {
            s.max_friction_ratio = 5.0;
        }
        s
    }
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
        let mut one = Rigged {
            solver: s.statics.clone(),
            refused,
            batches: Vec::new(),
        };
        let mut many = Rigged {
            solver: s.statics.clone(),
            refused,
            batches: Vec::new(),
        };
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
