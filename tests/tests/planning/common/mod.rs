//! Shared set-up of the planner tests: terrains, the in-process statics solver, checks of a
//! plan's validity.

#![allow(dead_code)]

use glam::{DVec2, DVec3};
use vtt_planner::expand::Expander;
use vtt_planner::plugin::NodeParams;
use vtt_planner::{Plan, Polygon};
use vtt_robot::constraints::{force_margins, geometric_margins, StaticsOracle};
use vtt_robot::{ConstraintsConfig, PlanConfig, Robot, RobotConfig};
use vtt_statics::{FrictionModel, StaticsSolver};
use vtt_terrain::classify::{characterize, SlopeRule};
use vtt_terrain::{TerrainConfig, TerrainMesh, TerrainQuery};

pub struct Setup {
    pub robot: Robot,
    pub cons: ConstraintsConfig,
    pub terrain: TerrainQuery,
    pub statics: StaticsSolver,
    pub plan: PlanConfig,
}

pub fn setup(generator: &str, seed: u64, tc: bool, plan: PlanConfig) -> Setup {
    let cfg = TerrainConfig {
        generator: Some(generator.into()),
        seed,
        ..TerrainConfig::default()
    };
    let mesh = vtt_terrain::plugin::build(&cfg, &plan, std::path::Path::new(".")).unwrap();
    setup_mesh(mesh, tc, plan)
}

/// `nx` x `ny` samples of flat ground 0.25 m apart with a 3 m deep trench across it where
/// x is in `cut` (metres).
pub fn trench_mesh(nx: usize, ny: usize, cut: std::ops::RangeInclusive<f64>) -> TerrainMesh {
    let res = 0.25;
    let h: Vec<f64> = (0..nx * ny)
        .map(|k| {
            if cut.contains(&((k % nx) as f64 * res)) {
                -3.0
            } else {
                0.0
            }
        })
        .collect();
    TerrainMesh::from_heightmap(nx, ny, res, [0.0, 0.0], &h).unwrap()
}

pub fn setup_mesh(mut mesh: TerrainMesh, tc: bool, plan: PlanConfig) -> Setup {
    let robot = Robot::new(&RobotConfig::default()).unwrap();
    let cons = ConstraintsConfig::default();
    if tc {
        characterize(
            &mut mesh,
            &SlopeRule {
                mu: cons.mu,
                h: robot.config.support_height(),
                keep_band_fraction: 0.25,
                keep_radius_fraction: 1.0,
            },
        );
    }
    let statics = StaticsSolver::new(robot.clone(), cons.clone(), FrictionModel::Cone);
    Setup {
        robot,
        cons,
        terrain: TerrainQuery::new(mesh).unwrap(),
        statics,
        plan,
    }
}

impl Setup {
    pub fn expander<'a>(&'a self, statics: &'a mut dyn StaticsOracle) -> Expander<'a> {
        NodeParams::default().expander(&self.robot, &self.cons, &self.terrain, statics)
    }

    /// The best-first baseline from the plan's start to its goal, default params.
    pub fn astar(&self) -> Result<Plan, vtt_planner::PlanError> {
        let mut statics = self.statics.clone();
        let (start, goal) = self.start_goal();
        vtt_planner::astar::plan(
            &mut self.expander(&mut statics),
            start,
            goal,
            &vtt_planner::astar::AstarParams::default(),
            &vtt_planner::registry::SearchParams::default(),
            &mut vtt_planner::registry::Hooks {
                on_add: &mut |_| {},
                stop: &|| false,
            },
        )
    }

    pub fn start_goal(&self) -> (DVec2, DVec2) {
        (
            DVec2::from_array(self.plan.start),
            DVec2::from_array(self.plan.goal),
        )
    }

    /// Asserts what every plan must satisfy: S starts at the start polygon, ends in one that
    /// holds the goal, consecutive polygons share an edge (two feet and their nodes), every foot
    /// is on the terrain and standable, and every pose satisfies every constraint.
    pub fn assert_valid(&self, plan: &Plan) {
        let s = plan.sequence_polygons();
        assert_eq!(s[0].id, 0);
        assert!(s.last().unwrap().contains_xy(self.start_goal().1));
        for w in s.windows(2) {
            let shared: Vec<_> = (0..3)
                .filter(|&k| {
                    (0..3).any(|j| w[1].nodes[j] == w[0].nodes[k] && w[1].feet[j] == w[0].feet[k])
                })
                .collect();
            assert_eq!(
                shared.len(),
                2,
                "polygon {} shares an edge with its parent {}",
                w[1].id,
                w[0].id
            );
            assert_eq!(w[1].parent, Some(w[0].id));
        }
        let mut statics = self.statics.clone();
        for p in &s {
            self.assert_pose_valid(p, &mut statics);
        }
    }

    pub fn assert_pose_valid(&self, p: &Polygon, statics: &mut StaticsSolver) {
        for f in &p.feet {
            let surf = self
                .terrain
                .surface_at(f.x, f.y)
                .expect("foot above the terrain");
            assert!((surf.p[2] - f.z).abs() < 1e-9, "foot on the terrain");
            assert!(surf.class.is_standable(), "foot on excluded ground");
        }
        let ground = p.nodes.to_vec();
        let geo = geometric_margins(
            &self.robot,
            &self.cons,
            &p.pose,
            &ground,
            Some(&self.terrain),
        );
        let bad: Vec<_> = geo.iter().filter(|m| m.violated()).collect();
        assert!(bad.is_empty(), "polygon {}: {bad:?}", p.id);
        let normals: Vec<DVec3> = ground
            .iter()
            .map(|&g| {
                DVec3::from_array(
                    self.terrain
                        .surface_at(p.pose[g].x, p.pose[g].y)
                        .unwrap()
                        .normal,
                )
            })
            .collect();
        let state = statics.forces(&p.pose, &ground, &normals).unwrap();
        assert!(
            force_margins(&self.cons, 6, &state)
                .iter()
                .all(|m| !m.violated()),
            "polygon {}: {state:?}",
            p.id
        );
        assert!(
            state.max_friction_ratio <= vtt_planner::DEFAULT_FRICTION_LIMIT,
            "polygon {} uses {:.3} of its friction, above the planner's reserve",
            p.id,
            state.max_friction_ratio
        );
    }
}
